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
pub mod chart;
mod common;
pub mod compare;
mod merge;
mod modes;
mod params;
mod reproduce;
mod resonances;
mod response;
mod simulate;
mod study;
mod sweep;
pub mod threshold;
mod track;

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
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Integrate a model under a harmonic input (3-DOF) or on a track (10-DOF) and write the time history as CSV.
    Simulate(simulate::SimulateArgs),
    /// Print the resolved parameters of a model and preset.
    Params(params::ParamsArgs),
    /// Run the 3-DOF and the 10-DOF under the same track excitation (Fig. 11): amplitudes, bogie phases, figures.
    Compare(compare::CompareArgs),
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
    /// Every result of the paper into one directory: CSV, figures, report.md and summary.json.
    Reproduce(reproduce::ReproduceArgs),
    /// The thermodynamic air spring alone: dynamic stiffness sweeps (Figs. 2-3) and the quadratic fit (Fig. 4, Eq. 7).
    Airspring(airspring::AirspringArgs),
    /// Steady amplitudes along a frequency or amplitude sweep, up and down, beside the multiple-scales curves.
    Sweep(sweep::SweepArgs),
    /// The sway threshold against one parameter (mms, floquet or numerical), CSV or JSON and a figure.
    Study(study::StudyArgs),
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
        Command::Compare(a) => compare::run(&a),
        Command::Modes(a) => modes::run(&a),
        Command::Response(a) => response::run(&a),
        Command::Threshold(a) => threshold::run(&a),
        Command::Chart(a) => chart::run(&a),
        Command::Merge(a) => merge::run(&a),
        Command::Reproduce(a) => reproduce::run(&a),
        Command::Resonances(a) => resonances::run(&a),
        Command::Airspring(a) => airspring::run(&a),
        Command::Sweep(a) => sweep::run(&a),
        Command::Study(a) => study::run(&a),
    }
}
