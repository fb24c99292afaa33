//! The `carbody` command line.
//!
//! Exit codes: 0 success, 1 a run that failed (a diverging integration,
//! an I/O error while writing), 2 bad input (unknown model, preset or
//! parameter; invalid numbers; unreadable or malformed files). Errors are
//! one line on stderr; no partial output file is ever left behind.

use clap::{Parser, Subcommand};
use model_core::analysis::AnalysisError;
use model_core::{IntegrationError, ParamError, TrackError};

use crate::presets::PresetError;

mod airspring;
mod app;
mod builtin;
pub mod chart;
mod common;
pub mod compare;
mod continuation;
mod generic;
mod merge;
mod modes;
mod params;
mod reproduce;
mod resonances;
mod response;
mod simulate;
mod study;
mod sway_args;
mod sweep;
pub mod threshold;
mod track;
mod tune;

pub use app::{App, ModelSpec};
pub use common::{parse_range, ModelName};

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
/// carbody: generated railway vehicle models and the analyses of car
/// body sway.
#[derive(Debug, Parser)]
#[command(name = "carbody", version, about, long_about = None)]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) command: Command,
}

/// The command line of an [`App`] without the paper's own subcommands.
#[derive(Debug, Parser)]
#[command(version, about = "Generated railway vehicle models and their analyses.", long_about = None)]
pub(crate) struct ModelCli {
    #[command(subcommand)]
    pub(crate) command: ModelCommand,
}

/// The `carbody` subcommands: those of every registered model, and the
/// paper's own.
#[derive(Debug, Subcommand)]
pub(crate) enum Command {
    #[command(flatten)]
    Model(ModelCommand),
    /// Run the 3-DOF and the 10-DOF under the same track excitation (Fig. 11): amplitudes, bogie phases, figures.
    Compare(compare::CompareArgs),
    /// Every result of the paper into one directory: CSV, figures, report.md and summary.json.
    Reproduce(reproduce::ReproduceArgs),
    /// The thermodynamic air spring alone: dynamic stiffness sweeps (Figs. 2-3) and the quadratic fit (Fig. 4, Eq. 7).
    Airspring(airspring::AirspringArgs),
}

/// The subcommands every registered model gets.
#[derive(Debug, Subcommand)]
pub(crate) enum ModelCommand {
    /// Integrate a model under a harmonic input (the 10-DOF: on a track) and write the time history as CSV.
    Simulate(simulate::SimulateArgs),
    /// Print the resolved parameters of a model and preset.
    Params(params::ParamsArgs),
    /// Natural frequencies, damping, mode shapes and sway radii about the static equilibrium.
    Modes(modes::ModesArgs),
    /// Linear frequency response (magnitude and phase) from each input to each DOF.
    Response(response::ResponseArgs),
    /// Excitation amplitude at which the periodic response loses stability.
    Threshold(threshold::ThresholdArgs),
    /// Stability chart: largest Floquet multiplier over frequency x amplitude, CSV and figures.
    Chart(chart::ChartArgs),
    /// Join the shards of a chart (`chart --shard K/N`) into one chart with its figures.
    Merge(merge::MergeArgs),
    /// Mode pairs near 2:1 and modes at half an excitation frequency, with their quadratic couplings and thresholds.
    Resonances(resonances::ResonancesArgs),
    /// Steady amplitudes along a frequency or amplitude sweep, up and down, beside the multiple-scales curves.
    Sweep(sweep::SweepArgs),
    /// The sway threshold against one parameter (mms, floquet or numerical), CSV or JSON and a figure.
    Study(study::StudyArgs),
    /// Solve one parameter so that two modes stand in a given frequency ratio.
    Tune(tune::TuneArgs),
    /// Numerical continuation of the periodic response in frequency, amplitude or a parameter, with its bifurcations.
    Continue(continuation::ContinueCmd),
}

impl ModelCommand {
    /// The model arguments of a subcommand that works on one model.
    pub(crate) fn model_args(&self) -> Option<&common::ModelArgs> {
        Some(match self {
            Self::Simulate(a) => &a.model,
            Self::Params(a) => &a.model,
            Self::Modes(a) => &a.model,
            Self::Response(a) => &a.model,
            Self::Threshold(a) => &a.model,
            Self::Chart(a) => &a.model,
            Self::Resonances(a) => &a.model,
            Self::Sweep(a) => &a.model,
            Self::Study(a) => &a.model,
            Self::Tune(a) => &a.model,
            Self::Continue(a) => &a.model,
            Self::Merge(_) => return None,
        })
    }

    /// The subcommand's name.
    pub(crate) fn name(&self) -> &'static str {
        match self {
            Self::Simulate(_) => "simulate",
            Self::Params(_) => "params",
            Self::Modes(_) => "modes",
            Self::Response(_) => "response",
            Self::Threshold(_) => "threshold",
            Self::Chart(_) => "chart",
            Self::Merge(_) => "merge",
            Self::Resonances(_) => "resonances",
            Self::Sweep(_) => "sweep",
            Self::Study(_) => "study",
            Self::Tune(_) => "tune",
            Self::Continue(_) => "continue",
        }
    }
}

/// Runs the `carbody` command line (`std::env::args`) and returns the
/// process exit code.
pub fn main() -> i32 {
    App::carbody().run_from(std::env::args_os())
}

/// The subcommands that work on no model.
fn run_tool(cmd: &ModelCommand) -> Result<(), CliError> {
    match cmd {
        ModelCommand::Merge(a) => merge::run(a),
        other => Err(CliError::BadInput(format!(
            "`{}` needs a model",
            other.name()
        ))),
    }
}

/// The paper's own subcommands.
fn run_paper(cmd: Command) -> Result<(), CliError> {
    match cmd {
        Command::Compare(a) => compare::run(&a),
        Command::Reproduce(a) => reproduce::run(&a),
        Command::Airspring(a) => airspring::run(&a),
        Command::Model(_) => Err(CliError::BadInput("not a paper subcommand".into())),
    }
}
