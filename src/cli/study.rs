//! `carbody study`: the sway threshold against one parameter of the 3-DOF
//! (`--vary NAME=FROM:TO:N`, SI values), at a fixed excitation frequency
//! or at twice the moving sway frequency (`--at-resonance`), by
//! multiple scales, Floquet multipliers or numerical growth rates (see
//! [`crate::sway`]). The points run in parallel (rayon) and do not depend
//! on the thread count.
//!
//! With the `tuned` preset `k_z` is solved again for the 2:1 condition at
//! every point (as `--set` does for every command) unless `--hold-kz` is
//! given or `k_z` itself is varied; the `k_z` used is in the output.
//!
//! # Files
//! In `--output DIR`:
//! - `study.json` (`--format json`): `model`, `preset`, `params` (before
//!   the variation), `vary {name, unit, values}`, `method`,
//!   `frequency {mode: "fixed" | "at-resonance", frequency_hz}`,
//!   `kz: "retuned" | "held"`, `sway`, `settings` (those of `carbody
//!   threshold`), `points`: one object per value with `value`, `k_z`,
//!   `frequency_hz`, `bounce_frequency_hz`, `sway_frequency_hz`,
//!   `sway_radius_m`, `threshold_amplitude_m` (m, `null` when none),
//!   `outcome` and `reason`;
//! - `study.csv` (`--format csv`): the parameter's name, then
//!   `k_z,frequency_hz,bounce_frequency_hz,sway_frequency_hz,sway_radius_m,threshold_amplitude_m,outcome,reason`;
//! - `study.svg`, `study.png`: the threshold (mm) against the parameter
//!   (left out, with a note, when no point has a threshold).
//!
//! This module also holds the settings shared by `threshold` and `study`
//! ([`SwayMethodArgs`]) and the conversion of [`SwayError`] into a
//! [`CliError`].

use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};
use model_core::analysis::{Detuning, Projection, SwayKind};
use model_core::Model;
use serde_json::json;

use super::common::{json_text, parse_range, three_dof, ModelArgs, ModelName};
use super::threshold::SearchArgs;
use super::CliError;
use crate::figures::Figure;
use crate::models::ThreeDof;
use crate::output::write_atomic;
use crate::sway::{
    self, kind_name, NumericalSettings, StudyFrequency, SwayError, ThresholdMethod,
    ThresholdRequest,
};

impl From<SwayError> for CliError {
    fn from(e: SwayError) -> Self {
        if e.is_bad_input() {
            CliError::BadInput(e.to_string())
        } else {
            CliError::Failed(e.to_string())
        }
    }
}

/// Which sway mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SwayArg {
    /// Lower-centre sway (lateral and roll in phase).
    Lower,
    /// Upper-centre sway (lateral and roll in anti-phase).
    Upper,
}

impl From<SwayArg> for SwayKind {
    fn from(s: SwayArg) -> Self {
        match s {
            SwayArg::Lower => SwayKind::LowerCentre,
            SwayArg::Upper => SwayKind::UpperCentre,
        }
    }
}

/// The one-mode projection of the multiple-scales analysis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ProjectionArg {
    /// Exact projection on the sway mode (lever `rho - h`).
    Exact,
    /// The paper's Eqs. 14/15 as printed.
    Literal,
}

impl From<ProjectionArg> for Projection {
    fn from(p: ProjectionArg) -> Self {
        match p {
            ProjectionArg::Exact => Projection::Exact,
            ProjectionArg::Literal => Projection::Literal,
        }
    }
}

/// The detuning of the coupled branch (Eqs. 35-37).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum DetuningArg {
    /// `sigma1 + sigma2`, consistent with Eq. 31.
    Consistent,
    /// `sigma1 - sigma2` as printed.
    Literal,
}

impl From<DetuningArg> for Detuning {
    fn from(d: DetuningArg) -> Self {
        match d {
            DetuningArg::Consistent => Detuning::Consistent,
            DetuningArg::Literal => Detuning::Literal,
        }
    }
}

/// The threshold methods of `study`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MethodArg {
    /// The multiple-scales formulas of the paper (Eqs. 29-39).
    Mms,
    /// Floquet multipliers of the periodic response.
    Floquet,
    /// Growth of the sway envelope in long time integrations.
    Numerical,
}

impl From<MethodArg> for ThresholdMethod {
    fn from(m: MethodArg) -> Self {
        match m {
            MethodArg::Mms => ThresholdMethod::Mms,
            MethodArg::Floquet => ThresholdMethod::Floquet,
            MethodArg::Numerical => ThresholdMethod::Numerical,
        }
    }
}

/// Settings of the multiple-scales and numerical thresholds (shared by
/// `threshold` and `study`).
#[derive(Debug, Clone, Args)]
pub struct SwayMethodArgs {
    /// Sway mode: the projection of `mms`, the initial shape of `numerical`.
    #[arg(long, value_enum, default_value = "lower")]
    pub sway: SwayArg,
    /// Projection of Eq. 13 on the sway mode (mms).
    #[arg(long, value_enum, default_value = "exact")]
    pub projection: ProjectionArg,
    /// Detuning of Eqs. 35-37 (mms).
    #[arg(long, value_enum, default_value = "consistent")]
    pub detuning: DetuningArg,
    /// Largest RK4 step of each run (numerical) [s].
    #[arg(
        long,
        value_name = "S",
        default_value_t = 1e-3,
        allow_hyphen_values = true
    )]
    pub dt_s: f64,
    /// Length of each run (numerical) [s].
    #[arg(
        long,
        value_name = "S",
        default_value_t = 1200.0,
        allow_hyphen_values = true
    )]
    pub duration_s: f64,
    /// Start of the windows whose roll envelope is fitted (numerical) [s].
    #[arg(
        long,
        value_name = "S",
        default_value_t = 700.0,
        allow_hyphen_values = true
    )]
    pub fit_from_s: f64,
    /// Refinements of the bracket of the first sign change (numerical).
    #[arg(long, value_name = "N", default_value_t = 2)]
    pub refine_rounds: usize,
    /// Amplitudes inside the bracket per refinement (numerical), at least 1.
    #[arg(long, value_name = "N", default_value_t = 4)]
    pub refine_points: usize,
}

impl SwayMethodArgs {
    /// Fills the multiple-scales and numerical settings of `r`;
    /// `scan_points` is the scan of the amplitude range (floquet and
    /// numerical).
    pub fn apply(&self, r: &mut ThresholdRequest, scan_points: usize) {
        r.sway = self.sway.into();
        r.projection = self.projection.into();
        r.detuning = self.detuning.into();
        r.numerical = NumericalSettings {
            dt_s: self.dt_s,
            duration_s: self.duration_s,
            fit_from_s: self.fit_from_s,
            scan_points,
            refine_rounds: self.refine_rounds,
            refine_points: self.refine_points,
            ..NumericalSettings::default()
        };
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum StudyFormat {
    /// `study.json`.
    Json,
    /// `study.csv`.
    Csv,
}

#[derive(Debug, Args)]
pub struct StudyArgs {
    #[command(flatten)]
    model: ModelArgs,
    /// The parameter and its values, NAME=FROM:TO:N (SI), e.g. c_z=5e3:2e4:7.
    #[arg(long, value_name = "NAME=FROM:TO:N")]
    vary: String,
    /// Excitation frequency f of z0 = A cos(2 pi f t) at every point [Hz].
    #[arg(
        long,
        value_name = "F",
        allow_hyphen_values = true,
        conflicts_with = "at_resonance",
        required_unless_present = "at_resonance"
    )]
    frequency_hz: Option<f64>,
    /// Excite each point at twice its own sway frequency.
    #[arg(long)]
    at_resonance: bool,
    /// Keep the preset's k_z instead of solving it again for 2:1 at each
    /// point (`tuned` only).
    #[arg(long)]
    hold_kz: bool,
    /// Method.
    #[arg(long, value_enum, default_value = "mms")]
    method: MethodArg,
    #[command(flatten)]
    sway: SwayMethodArgs,
    #[command(flatten)]
    search: SearchArgs,
    /// Output format of the table.
    #[arg(long, value_enum, default_value = "json")]
    format: StudyFormat,
    /// Output directory.
    #[arg(long, value_name = "DIR")]
    output: PathBuf,
    /// Worker threads (0: rayon's default, all cores or RAYON_NUM_THREADS).
    #[arg(long, value_name = "N", default_value_t = 0)]
    threads: usize,
}

/// Parses `NAME=FROM:TO:N`.
fn parse_vary(s: &str) -> Result<(String, Vec<f64>), CliError> {
    let Some((name, range)) = s.split_once('=') else {
        return Err(CliError::BadInput(format!(
            "malformed `--vary` `{s}`: expected NAME=FROM:TO:N, e.g. c_z=5e3:2e4:7"
        )));
    };
    let name = name.trim();
    if name.is_empty() {
        return Err(CliError::BadInput(format!(
            "malformed `--vary` `{s}`: the parameter name is empty"
        )));
    }
    Ok((name.to_owned(), parse_range(range, "--vary")?))
}

fn write_file(path: &Path, text: &str) -> Result<(), CliError> {
    write_atomic(path, text.as_bytes())
        .map_err(|e| CliError::Failed(format!("cannot write `{}`: {e}", path.display())))
}

pub fn run(a: &StudyArgs) -> Result<(), CliError> {
    let (name, values) = parse_vary(&a.vary)?;
    if a.model.model == ModelName::TenDof {
        return Err(CliError::BadInput(
            "`study` works on the 3-DOF car body (the multiple-scales analysis is of Eq. 13); \
             use `--model three-dof`"
                .into(),
        ));
    }
    let Some(info) = ThreeDof::PARAMS.iter().find(|p| p.name == name) else {
        let valid: Vec<String> = ThreeDof::PARAMS
            .iter()
            .map(|p| format!("`{}`", p.name))
            .collect();
        return Err(CliError::BadInput(format!(
            "unknown parameter `{name}` in `--vary`; declared: {}",
            valid.join(", ")
        )));
    };
    let frequency = match (a.frequency_hz, a.at_resonance) {
        (Some(f), false) => StudyFrequency::Fixed(f),
        (None, true) => StudyFrequency::AtResonance,
        _ => {
            return Err(CliError::BadInput(
                "give exactly one of `--frequency-hz` and `--at-resonance`".into(),
            ))
        }
    };
    let base = three_dof(&a.model)?;
    let method: ThresholdMethod = a.method.into();
    let mut template = ThresholdRequest::new(method, 1.0);
    a.search.apply(&mut template)?;
    a.sway.apply(&mut template, a.search.scan_points);
    let retune = a.model.preset == "tuned" && !a.hold_kz;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.threads)
        .build()
        .map_err(|e| CliError::Failed(format!("cannot start worker threads: {e}")))?;
    let points =
        pool.install(|| sway::study(&base, &name, &values, frequency, retune, &template))?;

    let table = match a.format {
        StudyFormat::Json => {
            let v = json!({
                "model": ThreeDof::NAME,
                "preset": a.model.preset,
                "params": sway::params_json(&base)?,
                "vary": {"name": name, "unit": info.unit, "values": values},
                "method": method.name(),
                "frequency": match frequency {
                    StudyFrequency::Fixed(f) => json!({"mode": "fixed", "frequency_hz": f}),
                    _ => json!({"mode": "at-resonance", "frequency_hz": null}),
                },
                "kz": if retune && name != "k_z" { "retuned" } else { "held" },
                "sway": kind_name(template.sway),
                "settings": sway::settings_json(&template),
                "points": points,
            });
            ("study.json", json_text(&v)?)
        }
        StudyFormat::Csv => ("study.csv", sway::study_csv(&name, &points)),
    };
    let unit = if info.unit.is_empty() {
        String::new()
    } else {
        format!(" [{}]", info.unit)
    };
    let title = format!(
        "3-DOF (preset {}): {} threshold against {name}{}",
        a.model.preset,
        method.name(),
        match frequency {
            StudyFrequency::Fixed(f) => format!(", f = {f} Hz"),
            _ => ", f = 2 f_sway".to_owned(),
        }
    );
    let figure = sway::study_figure(&title, &format!("{name}{unit}"), &points);
    let mut written = vec![a.output.join(table.0)];
    write_file(&a.output.join(table.0), &table.1)?;
    if points.iter().any(|p| p.threshold_amplitude_m.is_some()) {
        let [svg, png] = figure
            .write(&a.output.join("study"))
            .map_err(|e| CliError::Failed(e.to_string()))?;
        written.push(svg);
        written.push(png);
    } else {
        eprintln!("note: no point has a threshold; no figure written");
    }
    let found = points
        .iter()
        .filter(|p| p.threshold_amplitude_m.is_some())
        .count();
    eprintln!(
        "{} points ({found} with a threshold); wrote {}",
        points.len(),
        written
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(())
}
