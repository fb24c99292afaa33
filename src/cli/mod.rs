//! The `carbody` command line.
//!
//! Exit codes: 0 success, 1 a run that failed (a diverging integration,
//! an I/O error while writing), 2 bad input (unknown model, preset or
//! parameter; invalid numbers; unreadable or malformed files). Errors are
//! one line on stderr; no partial output file is ever left behind.

use clap::{Parser, Subcommand};
use model_core::{IntegrationError, ParamError};

use crate::presets::PresetError;

mod common;
mod params;
mod simulate;

pub use common::ModelName;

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
/// carbody: generated railway vehicle models and the analyses of car
/// body sway.
#[derive(Debug, Parser)]
#[command(name = "carbody", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Integrate a model under a harmonic input and write the time history as CSV.
    Simulate(simulate::SimulateArgs),
    /// Print the resolved parameters of a model and preset.
    Params(params::ParamsArgs),
}
/// Runs the command line and returns the process exit code.
pub fn main() -> i32 {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: {e}");
            e.exit_code()
        }
    }
}

fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Simulate(a) => simulate::run(&a),
        Command::Params(a) => params::run(&a),
    }
}
