//! `carbody response`: the linear frequency response about the static
//! equilibrium at zero input, `H(i w) = (i w I - A)^-1 (B + i w B_rate)`,
//! from each input to each DOF.
//!
//! CSV (`--format csv`, the default), one row per frequency, input and
//! DOF, in that nesting order:
//! ```text
//! frequency_hz,input,dof,magnitude,phase_rad,re,im
//! ```
//! `magnitude = |H|` in DOF units per input unit (m/m, rad/m for the
//! bounce input), `phase_rad = arg H` in `(-pi, pi]` (not unwrapped;
//! negative when the DOF lags the input), `re`, `im` the complex value.
//! Each input is applied alone (the columns of `H`); for the 10-DOF the
//! inputs are the four wheelsets' vertical track inputs `z_t1..z_t4`.
//! JSON (`--format json`):
//! `{"model", "preset", "params", "inputs", "dofs", "frequency_hz": [..],
//!   "response": {input: {dof: {"magnitude": [..], "phase_rad": [..]}}}}`.

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use model_core::analysis::{frequency_response, FrequencyResponse};
use model_core::nalgebra::Complex;
use model_core::number::Shortest;
use model_core::{InputSample, Model};
use serde::Serialize;

use super::common::{
    each, emit, json_text, non_negative, parse_range, ten_dof, three_dof, ModelArgs, ModelName,
};
use super::error::CliError;
use crate::sway::{param_values, zero_input_equilibrium, NamedValues};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum ResponseFormat {
    /// One row per frequency, input and DOF.
    Csv,
    /// One JSON object.
    Json,
}

#[derive(Debug, Args)]
pub struct ResponseArgs {
    #[command(flatten)]
    pub(crate) model: ModelArgs,
    /// Frequencies F0:F1:N [Hz]: N equally spaced values, both ends included.
    #[arg(long, value_name = "F0:F1:N", allow_hyphen_values = true)]
    frequency_hz: String,
    /// Output format.
    #[arg(long, value_enum, default_value = "csv")]
    format: ResponseFormat,
    /// Output file (written atomically); standard output without it.
    #[arg(long, value_name = "FILE")]
    output: Option<PathBuf>,
}

pub fn run(a: &ResponseArgs) -> Result<(), CliError> {
    let freqs = parse_range(&a.frequency_hz, "--frequency-hz")?;
    each(&freqs, |f| non_negative("--frequency-hz", f))?;
    let text = match a.model.builtin()? {
        ModelName::ThreeDof => {
            response_text(&three_dof(&a.model)?, &a.model.preset, &freqs, a.format)?
        }
        ModelName::TenDof => response_text(&ten_dof(&a.model)?, &a.model.preset, &freqs, a.format)?,
    };
    emit(&text, a.output.as_deref())
}

fn compute<M, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
    freqs: &[f64],
) -> Result<FrequencyResponse<NX, NU>, CliError>
where
    M: Model<NQ, NX, NU>,
{
    let x = zero_input_equilibrium(model)?;
    Ok(frequency_response(model, &x, &InputSample::zero(), freqs)?)
}

fn response_text<M, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
    preset: &str,
    freqs: &[f64],
    format: ResponseFormat,
) -> Result<String, CliError>
where
    M: Model<NQ, NX, NU>,
{
    let r = compute(model, freqs)?;
    let params = match format {
        ResponseFormat::Csv => None,
        ResponseFormat::Json => Some(param_values(model)?),
    };
    response_text_of(
        (M::NAME, preset),
        (&M::INPUT_NAMES, &M::DOF_NAMES),
        freqs,
        params,
        &|n, i, k| r.entry(n, i, k),
        &|i, k| ResponseEntry {
            magnitude: r.magnitude(i, k),
            phase_rad: r.phase(i, k),
        },
    )
}

/// [`response_text`] on the model's names, its parameters (`None` for
/// the CSV) and the entries of its response: `entry(n, dof, input)` at
/// frequency `n`, `series(dof, input)` over all frequencies.
fn response_text_of(
    (model, preset): (&str, &str),
    (inputs, dofs): (&[&str], &[&str]),
    freqs: &[f64],
    params: Option<NamedValues>,
    entry: &dyn Fn(usize, usize, usize) -> Option<Complex<f64>>,
    series: &dyn Fn(usize, usize) -> ResponseEntry,
) -> Result<String, CliError> {
    match params {
        None => {
            use std::fmt::Write;
            let mut s = String::from("frequency_hz,input,dof,magnitude,phase_rad,re,im\n");
            for (n, f) in freqs.iter().enumerate() {
                for (k, input) in inputs.iter().enumerate() {
                    for (i, dof) in dofs.iter().enumerate() {
                        let h = entry(n, i, k).unwrap_or_default();
                        let _ = writeln!(
                            s,
                            "{},{input},{dof},{},{},{},{}",
                            Shortest(*f),
                            Shortest(h.norm()),
                            Shortest(h.arg()),
                            Shortest(h.re),
                            Shortest(h.im)
                        );
                    }
                }
            }
            Ok(s)
        }
        Some(params) => {
            let response = Ordered(
                inputs
                    .iter()
                    .enumerate()
                    .map(|(k, input)| {
                        let by_dof = dofs
                            .iter()
                            .enumerate()
                            .map(|(i, dof)| (*dof, series(i, k)))
                            .collect();
                        (*input, Ordered(by_dof))
                    })
                    .collect(),
            );
            json_text(&ResponseReport {
                model,
                preset,
                params,
                inputs,
                dofs,
                frequency_hz: freqs,
                response,
            })
        }
    }
}

/// The JSON of `response`.
#[derive(Debug, Serialize)]
struct ResponseReport<'a, T: Serialize> {
    model: &'a str,
    preset: &'a str,
    params: NamedValues,
    inputs: &'a [&'a str],
    dofs: &'a [&'a str],
    frequency_hz: &'a [f64],
    /// Input name, then DOF name, then the entry.
    response: T,
}

/// One input-to-DOF transfer: the magnitude and phase at each frequency.
#[derive(Debug, Serialize)]
struct ResponseEntry {
    magnitude: Vec<f64>,
    phase_rad: Vec<f64>,
}

/// Named values serialized as a JSON object in their order.
#[derive(Debug)]
struct Ordered<'a, V>(Vec<(&'a str, V)>);

impl<V: Serialize> Serialize for Ordered<'_, V> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut map = s.serialize_map(Some(self.0.len()))?;
        for (name, value) in &self.0 {
            map.serialize_entry(name, value)?;
        }
        map.end()
    }
}

/// `response` for any registered model.
pub(super) fn run_model<M, const NQ: usize, const NX: usize, const NU: usize>(
    b: &super::common::Built<M>,
    a: &ResponseArgs,
) -> Result<(), CliError>
where
    M: Model<NQ, NX, NU>,
{
    let freqs = frequencies(a)?;
    let text = response_text(&b.model, &b.preset, &freqs, a.format)?;
    emit(&text, a.output.as_deref())
}

/// `--frequency-hz`, checked.
fn frequencies(a: &ResponseArgs) -> Result<Vec<f64>, CliError> {
    let freqs = parse_range(&a.frequency_hz, "--frequency-hz")?;
    each(&freqs, |f| non_negative("--frequency-hz", f))?;
    Ok(freqs)
}
