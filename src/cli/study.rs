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
//!   `no_threshold_below_m`, `outcome`, `reason`, and (method floquet,
//!   else `null`) `orbit_residual` and `orbit_relative_residual`: the
//!   shooting residual of the orbit at the threshold, as in `carbody
//!   threshold`'s `floquet` object;
//! - `study.csv` (`--format csv`): the parameter's name, then
//!   `k_z,frequency_hz,bounce_frequency_hz,sway_frequency_hz,sway_radius_m,threshold_amplitude_m,outcome,reason`;
//! - `study.svg`, `study.png`: the threshold (mm) against the parameter
//!   (left out, with a note, when no point has a threshold).

use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};
use model_core::number::Shortest;
use model_core::{Model, ParamInfo};
use serde::Serialize;

use super::common::{
    count_in, csv_text, input_index, json_text, parse_range, three_dof, Built, Excited, ModelArgs,
    ModelName, MAX_POINTS, MAX_THREADS,
};
use super::error::CliError;
use super::sway_args::{SearchArgs, SwayMethodArgs};
use crate::figures::{Figure, LinePlot, Series, SeriesStyle};
use crate::models::ThreeDof;
use crate::output::write_atomic;
use crate::sway::{
    self, kind_name, GenericStudyPoint, NamedValues, StudyFrequency, StudyPoint, ThresholdMethod,
    ThresholdRequest, ThresholdSettings,
};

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
    pub(crate) model: ModelArgs,
    /// The parameter and its values, NAME=FROM:TO:N (SI), e.g. c_z=5e3:2e4:7; N at most 10 000.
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
    /// Worker threads (0: rayon's default, all cores or RAYON_NUM_THREADS), at most 1024.
    #[arg(long, value_name = "N", default_value_t = 0)]
    threads: usize,
    /// The excited input of a model other than the paper's (default: its
    /// first input); the others stay at rest.
    #[arg(long, value_name = "NAME")]
    input: Option<String>,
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
    let values = parse_range(range, "--vary")?;
    count_in("--vary", values.len(), 1, MAX_POINTS)?;
    Ok((name.to_owned(), values))
}

fn write_file(path: &Path, text: &str) -> Result<(), CliError> {
    write_atomic(path, text.as_bytes())
        .map_err(|e| CliError::Failed(format!("cannot write `{}`: {e}", path.display())))
}

pub fn run(a: &StudyArgs) -> Result<(), CliError> {
    let (name, values) = parse_vary(&a.vary)?;
    if a.model.builtin()? == ModelName::TenDof {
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
    if a.input.is_some() {
        return Err(CliError::BadInput(
            "`--input` names the excited input of a model other than the paper's; the 3-DOF \
             study drives z0"
                .into(),
        ));
    }
    let base = three_dof(&a.model)?;
    let method: ThresholdMethod = a.method.into();
    let mut template = ThresholdRequest::new(method, 1.0);
    a.search.apply(&mut template)?;
    a.sway.apply(&mut template, a.search.scan_points)?;
    let retune = a.model.preset == "tuned" && !a.hold_kz;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(count_in("--threads", a.threads, 0, MAX_THREADS)?)
        .build()
        .map_err(|e| CliError::Failed(format!("cannot start worker threads: {e}")))?;
    let points = model_core::parallel::install(&pool, || {
        sway::study(&base, &name, &values, frequency, retune, &template)
    })?;

    let table = match a.format {
        StudyFormat::Json => {
            let v = ThreeDofStudy {
                model: ThreeDof::NAME,
                preset: &a.model.preset,
                params: sway::param_values(&base)?,
                vary: Vary {
                    name: &name,
                    unit: info.unit,
                    values: &values,
                },
                method: method.name(),
                frequency: StudyFrequencyJson::of(frequency),
                kz: if retune && name != "k_z" {
                    "retuned"
                } else {
                    "held"
                },
                sway: kind_name(template.sway),
                settings: ThresholdSettings::from(&template),
                points: &points,
            };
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
            StudyFrequency::Fixed(f) => format!(", f = {} Hz", Shortest(f)),
            _ => ", f = 2 f_sway".to_owned(),
        }
    );
    let figure = sway::study_figure(&title, &format!("{name}{unit}"), &points);
    let mut written = vec![a.output.join(table.0)];
    let figure_files = [a.output.join("study.svg"), a.output.join("study.png")];
    let existed = figure_files.clone().map(|f| f.exists());
    write_file(&a.output.join(table.0), &table.1)?;
    if points.iter().any(|p| p.threshold_amplitude_m.is_some()) {
        let [svg, png] = figure.write(&a.output.join("study")).map_err(|e| {
            // A failed run leaves no file of its own behind: the table
            // just written, and a figure file this run created.
            let _ = std::fs::remove_file(a.output.join(table.0));
            for (f, was) in figure_files.iter().zip(existed) {
                if !was {
                    let _ = std::fs::remove_file(f);
                }
            }
            CliError::Failed(e.to_string())
        })?;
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

/// The `study.json` of the 3-DOF.
#[derive(Debug, Serialize)]
struct ThreeDofStudy<'a> {
    model: &'a str,
    preset: &'a str,
    params: NamedValues,
    vary: Vary<'a>,
    method: &'static str,
    frequency: StudyFrequencyJson,
    kz: &'static str,
    sway: &'static str,
    settings: ThresholdSettings,
    points: &'a [StudyPoint],
}

/// The `study.json` of a generic model.
#[derive(Debug, Serialize)]
struct GenericStudy<'a> {
    model: &'a str,
    preset: &'a str,
    params: NamedValues,
    excitation: Excited<'a>,
    vary: Vary<'a>,
    method: &'static str,
    frequency: StudyFrequencyJson,
    sway: &'static str,
    settings: ThresholdSettings,
    points: &'a [GenericStudyPoint],
}

#[derive(Debug, Serialize)]
struct Vary<'a> {
    name: &'a str,
    unit: &'a str,
    values: &'a [f64],
}

#[derive(Debug, Serialize)]
struct StudyFrequencyJson {
    mode: &'static str,
    frequency_hz: Option<f64>,
}

impl StudyFrequencyJson {
    fn of(frequency: StudyFrequency) -> Self {
        match frequency {
            StudyFrequency::Fixed(f) => Self {
                mode: "fixed",
                frequency_hz: Some(f),
            },
            _ => Self {
                mode: "at-resonance",
                frequency_hz: None,
            },
        }
    }
}

/// The CSV of a generic study: the parameter, then
/// `frequency_hz,bounce_frequency_hz,sway_frequency_hz,sway_radius_m,threshold_amplitude,no_threshold_below,outcome,reason`.
fn generic_study_csv(name: &str, points: &[GenericStudyPoint]) -> Result<String, CliError> {
    let header = [
        name,
        "frequency_hz",
        "bounce_frequency_hz",
        "sway_frequency_hz",
        "sway_radius_m",
        "threshold_amplitude",
        "no_threshold_below",
        "outcome",
        "reason",
    ]
    .map(String::from);
    let opt = |v: Option<f64>| v.map(|v| Shortest(v).to_string()).unwrap_or_default();
    let records = points.iter().map(|p| {
        vec![
            Shortest(p.value).to_string(),
            opt(p.frequency_hz),
            opt(p.bounce_frequency_hz),
            opt(p.sway_frequency_hz),
            opt(p.sway_radius_m),
            opt(p.threshold_amplitude),
            opt(p.no_threshold_below),
            p.outcome.clone(),
            p.reason.clone().unwrap_or_default(),
        ]
    });
    csv_text("the study table", &header, records)
}

/// `study` for any registered model: the Floquet or numerical threshold
/// of `u = A cos(2 pi f t)` on `--input` against one parameter.
pub(super) fn run_model<M, const NQ: usize, const NX: usize, const NU: usize>(
    b: &Built<M>,
    a: &StudyArgs,
) -> Result<(), CliError>
where
    M: Model<NQ, NX, NU> + Clone + Sync,
{
    let setup = generic_study_setup(a, M::PARAMS, &b.name)?;
    let input = input_index::<M, NQ, NX, NU>(a.input.as_deref())?;
    let (template, pool) = generic_study_request(a, setup.method)?;
    let points = model_core::parallel::install(&pool, || {
        sway::generic_study(
            &b.model,
            input,
            &setup.name,
            &setup.values,
            setup.frequency,
            &template,
        )
    })?;
    let params = match a.format {
        StudyFormat::Json => Some(sway::param_values(&b.model)?),
        StudyFormat::Csv => None,
    };
    write_generic_study(
        a,
        &b.name,
        &b.preset,
        &setup,
        M::INPUT_NAMES[input],
        &template,
        params,
        &points,
    )
}

/// What a generic study reads from its arguments before the model runs.
struct GenericStudySetup {
    name: String,
    values: Vec<f64>,
    unit: &'static str,
    method: ThresholdMethod,
    frequency: StudyFrequency,
}

/// `--vary` against the model's declared parameters, `--hold-kz`,
/// `--method` and the frequency flags of a generic study.
fn generic_study_setup(
    a: &StudyArgs,
    params: &'static [ParamInfo],
    model: &str,
) -> Result<GenericStudySetup, CliError> {
    let (name, values) = parse_vary(&a.vary)?;
    let Some(info) = params.iter().find(|p| p.name == name) else {
        let valid: Vec<String> = params.iter().map(|p| format!("`{}`", p.name)).collect();
        return Err(CliError::BadInput(format!(
            "unknown parameter `{name}` in `--vary`; declared: {}",
            valid.join(", ")
        )));
    };
    if a.hold_kz {
        return Err(CliError::BadInput(format!(
            "`--hold-kz` is for the built-in `three-dof` `tuned` preset; `{model}` is never \
             re-tuned along a study (use `tune` to solve a parameter first)"
        )));
    }
    let method: ThresholdMethod = a.method.into();
    let frequency = match (a.frequency_hz, a.at_resonance) {
        (Some(f), false) => StudyFrequency::Fixed(f),
        (None, true) => StudyFrequency::AtResonance,
        _ => {
            return Err(CliError::BadInput(
                "give exactly one of `--frequency-hz` and `--at-resonance`".into(),
            ))
        }
    };
    Ok(GenericStudySetup {
        name,
        values,
        unit: info.unit,
        method,
        frequency,
    })
}

/// The search settings and the worker threads of a generic study.
fn generic_study_request(
    a: &StudyArgs,
    method: ThresholdMethod,
) -> Result<(ThresholdRequest, rayon::ThreadPool), CliError> {
    let mut template = ThresholdRequest::new(method, 1.0);
    a.search.apply(&mut template)?;
    a.sway.apply(&mut template, a.search.scan_points)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(count_in("--threads", a.threads, 0, MAX_THREADS)?)
        .build()
        .map_err(|e| CliError::Failed(format!("cannot start worker threads: {e}")))?;
    Ok((template, pool))
}

/// The table, the figure and the report of a generic study.
#[allow(clippy::too_many_arguments)]
fn write_generic_study(
    a: &StudyArgs,
    model: &str,
    preset: &str,
    setup: &GenericStudySetup,
    input_name: &str,
    template: &ThresholdRequest,
    params: Option<NamedValues>,
    points: &[GenericStudyPoint],
) -> Result<(), CliError> {
    let GenericStudySetup {
        name,
        values,
        unit,
        method,
        frequency,
    } = setup;
    let (name, unit, method, frequency) = (name.as_str(), *unit, *method, *frequency);
    let table = match params {
        Some(params) => {
            let v = GenericStudy {
                model,
                preset,
                params,
                excitation: Excited::of(input_name),
                vary: Vary { name, unit, values },
                method: method.name(),
                frequency: StudyFrequencyJson::of(frequency),
                sway: kind_name(template.sway),
                settings: ThresholdSettings::from(template),
                points,
            };
            ("study.json", json_text(&v)?)
        }
        None => ("study.csv", generic_study_csv(name, points)?),
    };
    let unit = if unit.is_empty() {
        String::new()
    } else {
        format!(" [{unit}]")
    };
    let title = format!(
        "{model} (preset {preset}): {} threshold against {name}{}",
        method.name(),
        match frequency {
            StudyFrequency::Fixed(f) => format!(", f = {} Hz", Shortest(f)),
            _ => ", f = 2 f_sway".to_owned(),
        }
    );
    let pts: Vec<(f64, f64)> = points
        .iter()
        .filter_map(|p| p.threshold_amplitude.map(|t| (p.value, t)))
        .collect();
    let found = pts.len();
    let figure = LinePlot::new(
        title,
        format!("{name}{unit}"),
        format!("threshold amplitude of {input_name}"),
    )
    .series(Series::points("threshold", pts).style(SeriesStyle::LinePoints));
    let mut written = vec![a.output.join(table.0)];
    write_file(&a.output.join(table.0), &table.1)?;
    if found > 0 {
        let [svg, png] = figure
            .write(&a.output.join("study"))
            .map_err(|e| CliError::Failed(e.to_string()))?;
        written.push(svg);
        written.push(png);
    } else {
        eprintln!("note: no point has a threshold; no figure written");
    }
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
