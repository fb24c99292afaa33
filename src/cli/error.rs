//! The failure of a command and its exit code.

use model_core::analysis::AnalysisError;
use model_core::{IntegrationError, ParamError, TrackError};

use crate::presets::PresetError;

/// A failure of a command, with its exit code.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CliError {
    /// The input is invalid (exit code 2).
    #[error("{0}")]
    BadInput(String),
    /// The run failed (exit code 1).
    #[error("{0}")]
    Failed(String),
}

impl CliError {
    /// The process exit code for this error.
    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::BadInput(_) => 2,
            CliError::Failed(_) => 1,
        }
    }
}

impl From<ParamError> for CliError {
    fn from(e: ParamError) -> Self {
        CliError::BadInput(e.to_string())
    }
}

impl From<PresetError> for CliError {
    fn from(e: PresetError) -> Self {
        match e {
            PresetError::Unknown { .. } => CliError::BadInput(e.to_string()),
            _ => CliError::Failed(e.to_string()),
        }
    }
}

impl From<IntegrationError> for CliError {
    fn from(e: IntegrationError) -> Self {
        match e {
            IntegrationError::InvalidSetting { .. } => CliError::BadInput(e.to_string()),
            _ => CliError::Failed(format!("integration failed: {e}")),
        }
    }
}

impl From<TrackError> for CliError {
    fn from(e: TrackError) -> Self {
        CliError::BadInput(e.to_string())
    }
}

impl From<AnalysisError> for CliError {
    fn from(e: AnalysisError) -> Self {
        match e {
            AnalysisError::InvalidSetting { .. } | AnalysisError::UnknownDof { .. } => {
                CliError::BadInput(e.to_string())
            }
            _ => CliError::Failed(format!("analysis failed: {e}")),
        }
    }
}
