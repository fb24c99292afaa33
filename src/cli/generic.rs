//! The subcommands of any registered model: each module's `run_model`
//! on the model that the registry built from `--model`, `--preset`,
//! `--params` and `--set`.

use model_core::nalgebra::{Const, DimMin};
use model_core::Model;

use super::commands::{run_tool, ModelCommand};
use super::common::Built;
use super::common::ModelArgs;
use super::error::CliError;
use super::{
    chart, continuation, modes, params, resonances, response, simulate, study, sweep, threshold,
    tune,
};

/// Runs `cmd` on the model built by `build`.
pub(super) fn run<M, F, const NQ: usize, const NX: usize, const NU: usize>(
    cmd: &ModelCommand,
    build: F,
) -> Result<(), CliError>
where
    M: Model<NQ, NX, NU> + Clone + Default + Send + 'static,
    Const<NX>: DimMin<Const<NX>, Output = Const<NX>>,
    F: Fn(&ModelArgs) -> Result<Built<M>, CliError>,
{
    match cmd {
        ModelCommand::Params(a) => params::run_model(&build(&a.model)?, a),
        ModelCommand::Modes(a) => modes::run_model(&build(&a.model)?, a),
        ModelCommand::Response(a) => response::run_model(&build(&a.model)?, a),
        ModelCommand::Resonances(a) => resonances::run_model(&build(&a.model)?, a),
        ModelCommand::Tune(a) => tune::run_model(&build(&a.model)?, a),
        ModelCommand::Continue(a) => continuation::run_model(&build(&a.model)?, a),
        ModelCommand::Simulate(a) => simulate::run_model(&build(&a.model)?, a),
        ModelCommand::Threshold(a) => threshold::run_model(&build(&a.model)?, a),
        ModelCommand::Chart(a) => chart::run_model(&build(&a.model)?, a),
        ModelCommand::Sweep(a) => sweep::run_model(&build(&a.model)?, a),
        ModelCommand::Study(a) => study::run_model(&build(&a.model)?, a),
        ModelCommand::Merge(_) => run_tool(cmd),
    }
}
