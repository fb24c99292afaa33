//! `carbody modes`: natural frequencies, damping, mode shapes and sway
//! radii about the static equilibrium at zero input.
//!
//! JSON (`--format json`):
//! ```text
//! { "model", "preset", "params": {name: SI value},
//!   "linearized_about": {"state": {name: value}, "inputs": {name: 0.0}},
//!   "dof_names": [..],
//!   "modes": [ { "frequency_hz", "damped_frequency_hz", "damping_ratio",
//!                "eigenvalue_per_s": [re, im], "label", "dominant_dof",
//!                "sway_radius_m": rho or null, "sway_kind": "lower-centre" |
//!                "upper-centre" | null, "shape": {dof: value},
//!                "energy_share": {dof: share} }, .. ],      by frequency
//!   "two_to_one": { "bounce_hz", "lower_centre_sway_hz", "ratio" } or null,
//!   "max_real_part_per_s", "unmatched_eigenvalues_per_s": [[re, im], ..] }
//! ```
//! `sway_radius_m` is the signed `rho = y / theta` of the undamped shape
//! (m/rad): positive for the lower-centre sway (rotation centre below the
//! centre of gravity, `R1 = rho`), negative for the upper-centre sway
//! (`R2 = |rho|`). `shape` is the undamped shape scaled so that its
//! largest component is +1 (m and rad mixed, as the DOFs are);
//! `energy_share` is each DOF's share of the modal kinetic energy.
//! `two_to_one.ratio` is the car body bounce frequency over the
//! lower-centre sway frequency (2 for the autoparametric resonance the
//! paper studies).
//!
//! `frequency_hz` is the undamped natural frequency: of `(M, K)` for a
//! model whose state is the DOFs and their rates, and `|lambda| / 2 pi`
//! of the mode's state eigenvalue for a model with internal states (the
//! gas states of `three-dof-air`), whose `(M, K)` holds them frozen; such
//! a model's modes also carry that frozen value as `frozen_frequency_hz`
//! (the key is absent for the others).

use clap::{Args, ValueEnum};
use model_core::analysis::{modal_analysis, ModalAnalysis, ModalOptions, Mode, SwayKind};
use model_core::nalgebra::SVector;
use model_core::number::{shortest, Shortest};
use model_core::{InputSample, Model};
use serde::Serialize;

use super::common::{emit, json_text, ten_dof, three_dof, ModelArgs, ModelName};
use super::error::CliError;
use crate::sway::{param_values, zero_input_equilibrium, NamedValues};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum ModesFormat {
    /// A readable table.
    Table,
    /// One JSON object (see the module docs of `carbody modes`).
    Json,
}

#[derive(Debug, Args)]
pub struct ModesArgs {
    #[command(flatten)]
    pub(crate) model: ModelArgs,
    /// Output format.
    #[arg(long, value_enum, default_value = "table")]
    format: ModesFormat,
}

pub fn run(a: &ModesArgs) -> Result<(), CliError> {
    match a.model.builtin()? {
        ModelName::ThreeDof => print_modes(&three_dof(&a.model)?, a),
        ModelName::TenDof => print_modes(&ten_dof(&a.model)?, a),
    }
}

fn print_modes<M, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
    a: &ModesArgs,
) -> Result<(), CliError>
where
    M: Model<NQ, NX, NU>,
{
    let report = modes_report(model, &a.model.preset)?;
    print_report(&report, a)
}

/// Prints `report` as `--format` asks.
fn print_report(report: &ModesReport, a: &ModesArgs) -> Result<(), CliError> {
    let text = match a.format {
        ModesFormat::Json => json_text(report)?,
        ModesFormat::Table => table(report),
    };
    emit(&text, None)
}

/// The modal analysis about the static equilibrium under zero inputs.
fn analyse<M, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
) -> Result<(SVector<f64, NX>, ModalAnalysis), CliError>
where
    M: Model<NQ, NX, NU>,
{
    let x = zero_input_equilibrium(model)?;
    let modal = modal_analysis(model, &x, &InputSample::zero(), &ModalOptions::default())?;
    Ok((x, modal))
}

fn sway_kind(mode: &Mode) -> Option<&'static str> {
    mode.sway.as_ref().map(|s| match s.kind {
        SwayKind::LowerCentre => "lower-centre",
        SwayKind::UpperCentre => "upper-centre",
    })
}

/// The output of `carbody modes` (the module docs).
#[derive(Debug, Serialize)]
struct ModesReport {
    model: &'static str,
    preset: String,
    params: NamedValues,
    linearized_about: LinearizedAbout,
    dof_names: Vec<String>,
    modes: Vec<ModeJson>,
    two_to_one: Option<TwoToOne>,
    max_real_part_per_s: f64,
    unmatched_eigenvalues_per_s: Vec<[f64; 2]>,
}

#[derive(Debug, Serialize)]
struct LinearizedAbout {
    state: NamedValues,
    inputs: NamedValues,
}

#[derive(Debug, Serialize)]
struct ModeJson {
    frequency_hz: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    frozen_frequency_hz: Option<f64>,
    damped_frequency_hz: f64,
    damping_ratio: f64,
    eigenvalue_per_s: [f64; 2],
    label: String,
    dominant_dof: String,
    sway_radius_m: Option<f64>,
    sway_kind: Option<&'static str>,
    shape: NamedValues,
    energy_share: NamedValues,
}

#[derive(Debug, Serialize)]
struct TwoToOne {
    bounce_hz: f64,
    lower_centre_sway_hz: f64,
    ratio: f64,
}

/// The car body bounce mode (or any bounce mode) and the lowest
/// lower-centre sway, with the ratio of their undamped frequencies.
fn two_to_one(modal: &ModalAnalysis) -> Option<TwoToOne> {
    let bounce = modal
        .modes
        .iter()
        .find(|m| m.label == "car body bounce")
        .or_else(|| modal.find("car body bounce"))
        .or_else(|| modal.find("bounce"));
    let sway = modal.modes.iter().find(|m| {
        m.sway
            .as_ref()
            .is_some_and(|s| s.kind == SwayKind::LowerCentre)
    });
    match (bounce, sway) {
        (Some(b), Some(s)) if s.frequency_hz > 0.0 => Some(TwoToOne {
            bounce_hz: b.frequency_hz,
            lower_centre_sway_hz: s.frequency_hz,
            ratio: b.frequency_hz / s.frequency_hz,
        }),
        _ => None,
    }
}

fn modes_report<M, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
    preset: &str,
) -> Result<ModesReport, CliError>
where
    M: Model<NQ, NX, NU>,
{
    let (x, modal) = analyse(model)?;
    let params = param_values(model)?;
    Ok(modes_report_of(
        (M::NAME, preset),
        params,
        (&M::STATE_NAMES, x.as_slice()),
        &M::INPUT_NAMES,
        &modal,
    ))
}

/// [`modes_report`] on the model's names, its parameters, the
/// equilibrium state and the modal analysis about it.
fn modes_report_of(
    (model, preset): (&'static str, &str),
    params: NamedValues,
    (state_names, x): (&[&str], &[f64]),
    input_names: &[&str],
    modal: &ModalAnalysis,
) -> ModesReport {
    let dofs = &modal.dof_names;
    let modes = modal
        .modes
        .iter()
        .map(|m| ModeJson {
            frequency_hz: m.frequency_hz,
            frozen_frequency_hz: m.frozen_frequency_hz,
            damped_frequency_hz: m.damped_frequency_hz,
            damping_ratio: m.damping_ratio,
            eigenvalue_per_s: m.eigenvalue,
            label: m.label.clone(),
            dominant_dof: m.dominant_dof.clone(),
            sway_radius_m: m.sway.as_ref().map(|s| s.rho_m),
            sway_kind: sway_kind(m),
            shape: NamedValues::zip(dofs, &m.shape),
            energy_share: NamedValues::zip(dofs, &m.energy_share),
        })
        .collect();
    ModesReport {
        model,
        preset: preset.to_owned(),
        params,
        linearized_about: LinearizedAbout {
            state: NamedValues::zip(state_names, x),
            inputs: NamedValues::zip(input_names, &vec![0.0; input_names.len()]),
        },
        dof_names: dofs.clone(),
        two_to_one: two_to_one(modal),
        modes,
        max_real_part_per_s: modal.max_real_part,
        unmatched_eigenvalues_per_s: modal.unmatched_eigenvalues.clone(),
    }
}

fn table(report: &ModesReport) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let dofs = &report.dof_names;
    let _ = writeln!(
        s,
        "{} (preset `{}`): modes about the static equilibrium at zero input",
        report.model, report.preset,
    );
    let _ = writeln!(
        s,
        "{:>3}  {:>22}  {:>22}  {:>22}  {:>22}  {:<14}  label",
        "#", "f [Hz]", "f_d [Hz]", "zeta", "rho [m]", "sway"
    );
    for (k, m) in report.modes.iter().enumerate() {
        let rho = m.sway_radius_m.map_or_else(|| "-".to_owned(), shortest);
        let _ = writeln!(
            s,
            "{:>3}  {:>22}  {:>22}  {:>22}  {:>22}  {:<14}  {}",
            k + 1,
            shortest(m.frequency_hz),
            shortest(m.damped_frequency_hz),
            shortest(m.damping_ratio),
            rho,
            m.sway_kind.unwrap_or("-"),
            m.label,
        );
    }
    let _ = writeln!(s, "\nmode shapes (largest component +1; m and rad):");
    let _ = write!(s, "{:>3}", "#");
    for d in dofs {
        let _ = write!(s, "  {d:>22}");
    }
    let _ = writeln!(s);
    for (k, m) in report.modes.iter().enumerate() {
        let _ = write!(s, "{:>3}", k + 1);
        for d in dofs {
            let v = shortest(m.shape.get(d).unwrap_or(f64::NAN));
            let _ = write!(s, "  {v:>22}");
        }
        let _ = writeln!(s);
    }
    if let Some(t) = &report.two_to_one {
        let _ = writeln!(
            s,
            "\n2:1 check: bounce {} Hz / lower-centre sway {} Hz = {}",
            Shortest(t.bounce_hz),
            Shortest(t.lower_centre_sway_hz),
            Shortest(t.ratio)
        );
    } else {
        let _ = writeln!(
            s,
            "\n2:1 check: no bounce or no lower-centre sway mode found"
        );
    }
    s
}

/// `modes` for any registered model.
pub(super) fn run_model<M, const NQ: usize, const NX: usize, const NU: usize>(
    b: &super::common::Built<M>,
    a: &ModesArgs,
) -> Result<(), CliError>
where
    M: Model<NQ, NX, NU>,
{
    print_modes(&b.model, a)
}
