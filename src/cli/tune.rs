//! `carbody tune`: solve one parameter so that two modes stand in a given
//! frequency ratio, e.g. the 2:1 bounce / lower-centre sway condition:
//! `tune --param k_z --ratio 2 --mode bounce --mode lower-sway`.
//!
//! Modes are named by their label (`bounce` matches the lowest mode whose
//! label holds the word, e.g. `car body bounce`), by `lower-sway` /
//! `upper-sway`, or by their number in frequency order from 1 (the `#`
//! of `carbody modes`). The search is
//! [`model_core::analysis::tune_frequency_ratio`].
//!
//! JSON (`--format json`):
//! ```text
//! { "model", "preset", "param", "unit", "initial_value", "value",
//!   "target_ratio", "ratio", "modes": [{"selector", "label", "frequency_hz"}; 2],
//!   "evaluations", "params": {name: SI value, with the solved one} }
//! ```

use clap::{Args, ValueEnum};
use model_core::analysis::{
    tune_frequency_ratio, AnalysisError, ModeSelector, TuneOptions, Tuning,
};
use model_core::number::Shortest;
use model_core::{Model, ParamInfo};
use serde::Serialize;

use super::common::Built;
use super::common::{emit, json_text, positive, ModelArgs};
use super::error::CliError;
use crate::sway::{param_values, NamedValues};

/// The output of `tune --format json` (the module docs).
#[derive(Debug, Serialize)]
struct TuneReport<'a> {
    model: &'a str,
    preset: &'a str,
    param: &'a str,
    unit: &'a str,
    initial_value: f64,
    value: f64,
    target_ratio: f64,
    ratio: f64,
    modes: &'a [model_core::analysis::TunedMode; 2],
    evaluations: usize,
    params: NamedValues,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum TuneFormat {
    /// A short readable summary.
    Text,
    /// One JSON object (see the module docs of `carbody tune`).
    Json,
}

#[derive(Debug, Args)]
pub struct TuneArgs {
    #[command(flatten)]
    pub(crate) model: ModelArgs,
    /// The parameter to solve (positive; the search is on its logarithm).
    #[arg(long, value_name = "NAME")]
    param: String,
    /// The frequency ratio f_a / f_b of the two modes.
    #[arg(long, value_name = "R", allow_hyphen_values = true)]
    ratio: f64,
    /// The two modes, a then b: a label (or words of it), `lower-sway`,
    /// `upper-sway`, or a number from 1 in frequency order; given twice.
    #[arg(long = "mode", value_name = "MODE", num_args = 1, required = true)]
    modes: Vec<String>,
    /// Search range as factors of the parameter's current value.
    #[arg(long, value_name = "LOW:HIGH", default_value = "0.001:1000")]
    range_factor: String,
    /// Output format.
    #[arg(long, value_enum, default_value = "text")]
    format: TuneFormat,
}

fn range(s: &str) -> Result<[f64; 2], CliError> {
    let bad = || {
        CliError::BadInput(format!(
            "`--range-factor` `{s}`: expected LOW:HIGH with 0 < LOW <= 1 <= HIGH, e.g. 0.001:1000"
        ))
    };
    let (lo, hi) = s.split_once(':').ok_or_else(bad)?;
    let lo: f64 = lo.trim().parse().map_err(|_| bad())?;
    let hi: f64 = hi.trim().parse().map_err(|_| bad())?;
    if lo.is_finite() && hi.is_finite() && lo > 0.0 && lo <= 1.0 && hi >= 1.0 {
        Ok([lo, hi])
    } else {
        Err(bad())
    }
}

/// `tune` for any registered model.
pub(super) fn run_model<M, const NQ: usize, const NX: usize, const NU: usize>(
    b: &Built<M>,
    a: &TuneArgs,
) -> Result<(), CliError>
where
    M: Model<NQ, NX, NU> + Clone,
{
    let (ma, mb, options, unit) = tune_setup(a, M::PARAMS)?;
    let mut model = b.model.clone();
    let t = tune_frequency_ratio(&mut model, &a.param, a.ratio, &ma, &mb, &options)
        .map_err(tune_error)?;
    let params = match a.format {
        TuneFormat::Json => Some(param_values(&model)?),
        TuneFormat::Text => None,
    };
    print_tuning(&b.name, &b.preset, unit, &t, params)
}

/// The checked `--ratio`, `--mode` pair, `--range-factor` and the unit of
/// `--param` among the model's declared parameters.
fn tune_setup(
    a: &TuneArgs,
    params: &'static [ParamInfo],
) -> Result<(ModeSelector, ModeSelector, TuneOptions, &'static str), CliError> {
    positive("--ratio", a.ratio)?;
    let [ma, mb] = a.modes.as_slice() else {
        return Err(CliError::BadInput(format!(
            "`--mode` must be given exactly twice (mode a, then mode b); got {}",
            a.modes.len()
        )));
    };
    let options = TuneOptions {
        range_factor: range(&a.range_factor)?,
        ..TuneOptions::default()
    };
    let unit = params
        .iter()
        .find(|p| p.name == a.param)
        .map(|p| p.unit)
        .ok_or_else(|| {
            CliError::BadInput(format!(
                "unknown parameter `{}`; declared: {}",
                a.param,
                params.iter().map(|p| p.name).collect::<Vec<_>>().join(", ")
            ))
        })?;
    Ok((
        ModeSelector::parse(ma),
        ModeSelector::parse(mb),
        options,
        unit,
    ))
}

/// A mode that is not found is bad input.
fn tune_error(e: AnalysisError) -> CliError {
    match e {
        AnalysisError::ModeNotFound { .. } => CliError::BadInput(e.to_string()),
        other => CliError::from(other),
    }
}

/// The JSON (with the tuned parameters) or the line of a tuning.
fn print_tuning(
    name: &str,
    preset: &str,
    unit: &str,
    t: &Tuning,
    params: Option<NamedValues>,
) -> Result<(), CliError> {
    let text = match params {
        Some(params) => json_text(&TuneReport {
            model: name,
            preset,
            param: &t.param,
            unit,
            initial_value: t.initial_value,
            value: t.value,
            target_ratio: t.target_ratio,
            ratio: t.ratio,
            modes: &t.modes,
            evaluations: t.evaluations,
            params,
        })?,
        None => format!(
            "{} (preset `{}`): {} = {} {unit} (was {}) gives {} / {} = {} / {} Hz = {} (target {})\n",
            name,
            preset,
            t.param,
            Shortest(t.value),
            Shortest(t.initial_value),
            t.modes[0].label,
            t.modes[1].label,
            Shortest(t.modes[0].frequency_hz),
            Shortest(t.modes[1].frequency_hz),
            Shortest(t.ratio),
            Shortest(t.target_ratio)
        ),
    };
    emit(&text, None)
}
