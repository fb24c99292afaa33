//! `carbody resonances`: mode pairs near 2:1 and the modes at half an
//! excitation frequency, with their quadratic couplings and multiple-scales
//! thresholds, for any model.

use clap::{Args, ValueEnum};
use model_core::analysis::{
    modal_quadratics, InputPattern, ModalOptions, ResonanceOptions, ResonanceTable,
};
use model_core::number::Shortest;
use model_core::Model;

use super::common::{emit, json_text, positive, ten_dof, three_dof, ModelArgs, ModelName};
use super::error::CliError;

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Format {
    /// A ranked table for reading.
    Text,
    /// One JSON object.
    Json,
}

#[derive(Debug, Args)]
pub struct ResonancesArgs {
    #[command(flatten)]
    pub(crate) model: ModelArgs,
    /// Also search the modes excited at this frequency [Hz] (drivers near
    /// it, parametric modes near half of it).
    #[arg(long, value_name = "F", allow_hyphen_values = true)]
    frequency_hz: Option<f64>,
    /// Largest |w_a / w_b - 2| of an internal pair.
    #[arg(long, default_value_t = 0.15, allow_hyphen_values = true)]
    ratio_tolerance: f64,
    /// Largest relative distance of a mode from the excitation (or half of it).
    #[arg(long, default_value_t = 0.15, allow_hyphen_values = true)]
    frequency_tolerance: f64,
    /// Output format.
    #[arg(long, value_enum, default_value = "text")]
    format: Format,
}

/// Runs `resonances`.
///
/// # Errors
/// [`CliError::BadInput`] for bad settings, [`CliError::Failed`] when the
/// analysis fails.
pub fn run(a: &ResonancesArgs) -> Result<(), CliError> {
    let options = options(a)?;
    let (internal, at) = match a.model.builtin()? {
        ModelName::ThreeDof => tables(&three_dof(&a.model)?, a.frequency_hz, &options)?,
        ModelName::TenDof => tables(&ten_dof(&a.model)?, a.frequency_hz, &options)?,
    };
    report(a, &a.model.model, &a.model.preset, &internal, at.as_ref())
}

fn options(a: &ResonancesArgs) -> Result<ResonanceOptions, CliError> {
    positive("--ratio-tolerance", a.ratio_tolerance)?;
    positive("--frequency-tolerance", a.frequency_tolerance)?;
    if let Some(f) = a.frequency_hz {
        positive("--frequency-hz", f)?;
    }
    Ok(ResonanceOptions {
        ratio_tolerance: a.ratio_tolerance,
        frequency_tolerance: a.frequency_tolerance,
        ..ResonanceOptions::default()
    })
}

/// `resonances` for any registered model.
pub(super) fn run_model<M, const NQ: usize, const NX: usize, const NU: usize>(
    b: &super::common::Built<M>,
    a: &ResonancesArgs,
) -> Result<(), CliError>
where
    M: Model<NQ, NX, NU>,
{
    let options = options(a)?;
    let (internal, at) = tables(&b.model, a.frequency_hz, &options)?;
    report(a, &b.name, &b.preset, &internal, at.as_ref())
}

/// The JSON of `resonances`.
#[derive(Debug, serde::Serialize)]
struct ResonancesReport<'a> {
    model: &'a str,
    preset: &'a str,
    /// The internal 2:1 pairs.
    internal: &'a ResonanceTable,
    /// The pairs resonant at `--frequency-hz`, when given.
    at_frequency: Option<&'a ResonanceTable>,
}

fn report(
    a: &ResonancesArgs,
    model: &str,
    preset: &str,
    internal: &ResonanceTable,
    at: Option<&ResonanceTable>,
) -> Result<(), CliError> {
    match a.format {
        Format::Json => emit(
            &json_text(&ResonancesReport {
                model,
                preset,
                internal,
                at_frequency: at,
            })?,
            None,
        ),
        Format::Text => {
            let mut s = table_text("internal 2:1 pairs (each at w = w_a)", internal);
            if let Some(t) = at {
                s.push_str(&table_text(
                    &format!("at {} Hz", Shortest(a.frequency_hz.unwrap_or_default())),
                    t,
                ));
            }
            emit(&s, None)
        }
    }
}

type Tables = (ResonanceTable, Option<ResonanceTable>);

fn tables<M, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
    frequency_hz: Option<f64>,
    options: &ResonanceOptions,
) -> Result<Tables, CliError>
where
    M: Model<NQ, NX, NU>,
{
    let x = model.rest_state();
    let mq = modal_quadratics(model, &x, &Default::default(), &ModalOptions::default())
        .map_err(|e| CliError::Failed(e.to_string()))?;
    // All inputs in phase: the bogie bounce of the 3-DOF, and the
    // infinite-wavelength limit of the 10-DOF's wheelsets.
    let pattern = InputPattern::in_phase();
    let internal = mq
        .internal_resonances(&pattern, options)
        .map_err(|e| CliError::Failed(e.to_string()))?;
    let at = match frequency_hz {
        Some(f) => Some(
            mq.resonances_at_hz(f, &pattern, options)
                .map_err(|e| CliError::Failed(e.to_string()))?,
        ),
        None => None,
    };
    Ok((internal, at))
}

fn table_text(title: &str, t: &ResonanceTable) -> String {
    let mut s = format!("{title}:\n");
    if t.pairs.is_empty() {
        s.push_str("  (none)\n");
    }
    for p in &t.pairs {
        let threshold = match (p.threshold, &p.no_threshold) {
            (Some(a), _) => format!("{} m", Shortest(a)),
            (None, Some(why)) => format!("none ({why:?})"),
            (None, None) => "none".to_owned(),
        };
        s.push_str(&format!(
            "  {} {} Hz  x  {} {} Hz   ratio {}   threshold {}\n",
            p.driver.label,
            Shortest(p.driver.frequency_hz),
            p.parametric.label,
            Shortest(p.parametric.frequency_hz),
            Shortest(p.frequency_ratio),
            threshold
        ));
    }
    s
}
