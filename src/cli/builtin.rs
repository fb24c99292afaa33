//! The paper's models, registered with the `carbody` [`App`]. Their
//! subcommands keep the paper's excitations (the bogie frame bounce of
//! the 3-DOF, the sine track of the 10-DOF) and JSON contracts; `tune`
//! and every subcommand of `three-dof-air` are the generic ones.

use std::sync::Arc;

use super::app::{App, ModelSpec};
use super::commands::ModelCommand;
use super::error::CliError;
use super::{chart, modes, params, resonances, response, simulate, study, sweep, threshold};
use crate::models::{TenDof, ThreeDof, ThreeDofAirSpring};
use crate::presets;

/// The subcommands the paper's models implement themselves.
fn paper_commands(cmd: &ModelCommand) -> Option<Result<(), CliError>> {
    Some(match cmd {
        ModelCommand::Simulate(a) => simulate::run(a),
        ModelCommand::Params(a) => params::run(a),
        ModelCommand::Modes(a) => modes::run(a),
        ModelCommand::Response(a) => response::run(a),
        ModelCommand::Threshold(a) => threshold::run(a),
        ModelCommand::Chart(a) => chart::run(a),
        ModelCommand::Resonances(a) => resonances::run(a),
        ModelCommand::Sweep(a) => sweep::run(a),
        ModelCommand::Study(a) => study::run(a),
        ModelCommand::Tune(_) | ModelCommand::Continue(_) | ModelCommand::Merge(_) => return None,
    })
}

impl App {
    /// The `carbody` command: the paper's models (`three-dof`, `ten-dof`,
    /// `three-dof-air`) and the paper's own subcommands (`reproduce`,
    /// `compare`, `airspring`).
    pub fn carbody() -> Self {
        let mut app = Self::new("carbody");
        app.paper = true;
        app.default_preset = "paper".into();
        register(app)
    }
}

/// Registers `three-dof`, `ten-dof` and `three-dof-air`.
fn register(app: App) -> App {
    let three = ModelSpec::<ThreeDof>::new()
        .about("the 3-DOF car body of the paper (Eqs. 8-13), input z0")
        .preset("paper", || {
            presets::three_dof("paper").map_err(|e| e.to_string())
        })
        .preset("tuned", || {
            presets::three_dof("tuned").map_err(|e| e.to_string())
        })
        .after_overrides(|m, preset, ov| {
            if preset == "tuned" && !ov.is_empty() && !ov.iter().any(|(k, _)| k == "k_z") {
                presets::retune(m).map_err(|e| e.to_string())?;
            }
            Ok(())
        })
        .special(Arc::new(paper_commands));
    let ten = ModelSpec::<TenDof>::new()
        .about("the 10-DOF vehicle of the paper (Eqs. 40-57), four wheelset inputs")
        .preset("paper", || {
            presets::ten_dof("paper").map_err(|e| e.to_string())
        })
        .preset("tuned", || {
            presets::ten_dof("tuned").map_err(|e| e.to_string())
        })
        .special(Arc::new(paper_commands));
    let air = ModelSpec::<ThreeDofAirSpring>::new()
        .about("the 3-DOF car body on thermodynamic air springs (Sec. 2.1), input z0")
        .preset("paper", || Ok(ThreeDofAirSpring::default()));
    app.model_with("three-dof", three)
        .model_with("ten-dof", ten)
        .model_with("three-dof-air", air)
}
