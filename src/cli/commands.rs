//! The subcommands: those of every registered model and the paper's own.

use clap::{Parser, Subcommand};

use super::common::ModelArgs;
use super::error::CliError;
use super::{
    airspring, chart, compare, continuation, merge, modes, params, reproduce, resonances, response,
    simulate, study, sweep, threshold, tune,
};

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
    pub(crate) fn model_args(&self) -> Option<&ModelArgs> {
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

/// The subcommands that work on no model.
pub(crate) fn run_tool(cmd: &ModelCommand) -> Result<(), CliError> {
    match cmd {
        ModelCommand::Merge(a) => merge::run(a),
        other => Err(CliError::BadInput(format!(
            "`{}` needs a model",
            other.name()
        ))),
    }
}

/// The paper's own subcommands.
pub(crate) fn run_paper(cmd: Command) -> Result<(), CliError> {
    match cmd {
        Command::Compare(a) => compare::run(&a),
        Command::Reproduce(a) => reproduce::run(&a),
        Command::Airspring(a) => airspring::run(&a),
        Command::Model(_) => Err(CliError::BadInput("not a paper subcommand".into())),
    }
}
