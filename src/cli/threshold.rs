//! `carbody threshold`: the bogie frame bounce amplitude `A` of
//! `z0 = A cos(2 pi f t)` at which the periodic response at frequency `f`
//! loses stability (the sway starts to grow).
//!
//! JSON (`--format json`); every method fills the same fields, `null`
//! where a field does not apply to it:
//! ```text
//! { "model", "preset", "params", "method": "floquet",
//!   "frequency_hz", "excitation": {"input", "form"},
//!   "amplitude_min_m", "amplitude_max_m", "initial_roll_rad",
//!   "threshold_amplitude_m": number or null,
//!   "bracket_m": [stable, unstable] or null,
//!   "outcome": "found" | "stable-up-to-max" | "unstable-at-min" | "response-escapes",
//!   "reason": null or why there is no threshold,
//!   "max_multiplier_below": largest |multiplier| at the largest stable amplitude, or null,
//!   "max_multiplier_above": the same at the smallest unstable amplitude, or null,
//!   "escape_amplitude_m", "last_stable_amplitude_m": for "response-escapes", else null,
//!   "evaluations": analyses performed, or null,
//!   "settings": {..} }
//! ```
//! Method `floquet`: the largest Floquet multiplier modulus of the
//! periodic response (shooting with RK4 and the variational equations)
//! is scanned over `scan_points` amplitudes from `amplitude_min_m` to
//! `amplitude_max_m`, and its crossing of 1 bisected to the relative
//! tolerance. `theta_c = y_c = 0` is an invariant manifold; the shooting
//! starts from the static equilibrium with the roll `initial_roll_rad`
//! and converges onto the periodic response, whose multipliers tell
//! whether a small sway grows.

use clap::{Args, ValueEnum};
use model_core::analysis::{
    static_equilibrium, threshold_amplitude, EquilibriumOptions, FloquetOptions, Threshold,
    ThresholdOptions,
};
use model_core::nalgebra::SVector;
use model_core::{Harmonic, Model};
use serde_json::{json, Value};

use super::common::{
    emit, json_text, non_negative, params_json, positive, three_dof, ModelArgs, ModelName,
};
use super::CliError;

/// How the threshold is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ThresholdMethod {
    /// Floquet multipliers of the periodic response.
    Floquet,
    /// The multiple-scales formulas of the paper (Eqs. 29-39).
    Mms,
    /// Growth of the sway envelope in long time integrations.
    Numerical,
}

impl ThresholdMethod {
    fn name(self) -> &'static str {
        match self {
            Self::Floquet => "floquet",
            Self::Mms => "mms",
            Self::Numerical => "numerical",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum ThresholdFormat {
    /// A short readable summary.
    Text,
    /// One JSON object (see the module docs of `carbody threshold`).
    Json,
}

#[derive(Debug, Args)]
pub struct ThresholdArgs {
    #[command(flatten)]
    model: ModelArgs,
    /// Excitation frequency f of z0 = A cos(2 pi f t) [Hz].
    #[arg(long, value_name = "F", allow_hyphen_values = true)]
    frequency_hz: f64,
    /// Method.
    #[arg(long, value_enum, default_value = "floquet")]
    method: ThresholdMethod,
    /// Smallest amplitude searched [m].
    #[arg(
        long,
        value_name = "A",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    amplitude_min_m: f64,
    /// Largest amplitude searched [m].
    #[arg(
        long,
        value_name = "A",
        default_value_t = 0.05,
        allow_hyphen_values = true
    )]
    amplitude_max_m: f64,
    /// Roll of the initial state [rad]: the start of the shooting (floquet)
    /// or the perturbation whose growth is measured (numerical).
    #[arg(
        long,
        value_name = "RAD",
        default_value_t = 1e-4,
        allow_hyphen_values = true
    )]
    initial_roll_rad: f64,
    /// Minimum RK4 steps per excitation period (floquet).
    #[arg(long, value_name = "N", default_value_t = 256)]
    steps_per_period: usize,
    /// Equally spaced amplitudes scanned before bisecting (floquet), at least 2.
    #[arg(long, value_name = "N", default_value_t = 9)]
    scan_points: usize,
    /// Bisection stops when the bracket is below this fraction of the amplitude.
    #[arg(long, value_name = "TOL", default_value_t = 1e-4)]
    relative_tolerance: f64,
    /// Output format.
    #[arg(long, value_enum, default_value = "text")]
    format: ThresholdFormat,
}

/// The validated settings of a threshold search.
#[derive(Debug, Clone, Copy)]
struct Search {
    frequency_hz: f64,
    amplitude_min_m: f64,
    amplitude_max_m: f64,
    initial_roll_rad: f64,
    options: ThresholdOptions,
}

pub fn run(a: &ThresholdArgs) -> Result<(), CliError> {
    if a.method != ThresholdMethod::Floquet {
        return Err(CliError::BadInput(format!(
            "`--method {}` is not implemented yet; use `--method floquet`",
            a.method.name()
        )));
    }
    let frequency_hz = positive("--frequency-hz", a.frequency_hz)?;
    let amplitude_min_m = non_negative("--amplitude-min-m", a.amplitude_min_m)?;
    let amplitude_max_m = positive("--amplitude-max-m", a.amplitude_max_m)?;
    if amplitude_max_m <= amplitude_min_m {
        return Err(CliError::BadInput(format!(
            "`--amplitude-max-m` ({amplitude_max_m}) must be above `--amplitude-min-m` \
             ({amplitude_min_m})"
        )));
    }
    if !a.initial_roll_rad.is_finite() {
        return Err(CliError::BadInput(
            "`--initial-roll-rad` must be finite".into(),
        ));
    }
    if a.steps_per_period == 0 {
        return Err(CliError::BadInput(
            "`--steps-per-period` must be at least 1".into(),
        ));
    }
    if a.scan_points < 2 {
        return Err(CliError::BadInput(
            "`--scan-points` must be at least 2".into(),
        ));
    }
    positive("--relative-tolerance", a.relative_tolerance)?;
    let search = Search {
        frequency_hz,
        amplitude_min_m,
        amplitude_max_m,
        initial_roll_rad: a.initial_roll_rad,
        options: ThresholdOptions::default()
            .floquet(FloquetOptions::default().steps_per_period(a.steps_per_period))
            .scan_points(a.scan_points)
            .relative_tolerance(a.relative_tolerance),
    };
    match a.model.model {
        ModelName::ThreeDof => {
            let model = three_dof(&a.model)?;
            let report = floquet_threshold(&model, &a.model.preset, &search)?;
            let text = match a.format {
                ThresholdFormat::Json => json_text(&report)?,
                ThresholdFormat::Text => summary(&report),
            };
            emit(&text, None)
        }
        ModelName::TenDof => Err(CliError::BadInput(
            "`threshold` drives one input with A cos(2 pi f t); `--model ten-dof` has four \
             wheelset inputs and needs the speed x wavelength track excitation, not \
             implemented yet (use `compare` or `simulate` for it)"
                .into(),
        )),
    }
}

/// The static equilibrium at zero input with `theta_c` set to `roll`
/// (when the model has a car body roll DOF).
pub(crate) fn rolled_equilibrium<M, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
    roll: f64,
) -> Result<SVector<f64, NX>, CliError>
where
    M: Model<NQ, NX, NU>,
{
    let eq = static_equilibrium(
        model,
        &SVector::zeros(),
        &SVector::zeros(),
        &EquilibriumOptions::default(),
    )?;
    let mut x = eq.x;
    if let Some(i) = M::state_index("theta_c") {
        x[i] += roll;
    }
    Ok(x)
}

fn floquet_threshold<M, const NQ: usize, const NX: usize>(
    model: &M,
    preset: &str,
    s: &Search,
) -> Result<Value, CliError>
where
    M: Model<NQ, NX, 1>,
{
    let guess = rolled_equilibrium(model, s.initial_roll_rad)?;
    let f = s.frequency_hz;
    let t = threshold_amplitude(
        model,
        |a| Harmonic::from_hz(a, f),
        1.0 / f,
        &guess,
        s.amplitude_min_m,
        s.amplitude_max_m,
        &s.options,
    )?;
    let (lo, hi) = (s.amplitude_min_m, s.amplitude_max_m);
    let none = Value::Null;
    let (outcome, threshold, bracket, reason, below, above, escape, last_stable, evaluations) =
        match t {
            Threshold::Found {
                amplitude,
                lower,
                upper,
                max_modulus_lower,
                max_modulus_upper,
                evaluations,
            } => (
                "found",
                json!(amplitude),
                json!([lower, upper]),
                none.clone(),
                json!(max_modulus_lower),
                json!(max_modulus_upper),
                none.clone(),
                none.clone(),
                json!(evaluations),
            ),
            Threshold::NoneBelow {
                max_amplitude,
                max_modulus,
            } => (
                "stable-up-to-max",
                none.clone(),
                none.clone(),
                json!(format!(
                    "no instability up to the largest amplitude {max_amplitude} m \
                     (max |multiplier| {max_modulus:.6} there); raise --amplitude-max-m"
                )),
                json!(max_modulus),
                none.clone(),
                none.clone(),
                none.clone(),
                none.clone(),
            ),
            Threshold::UnstableAtMin {
                amplitude,
                max_modulus,
            } => (
                "unstable-at-min",
                none.clone(),
                none.clone(),
                json!(format!(
                    "already unstable at the smallest amplitude {amplitude} m \
                     (max |multiplier| {max_modulus:.6}); lower --amplitude-min-m"
                )),
                none.clone(),
                json!(max_modulus),
                none.clone(),
                none.clone(),
                none.clone(),
            ),
            Threshold::ResponseEscapes {
                amplitude,
                last_stable,
                reason,
            } => (
                "response-escapes",
                none.clone(),
                none.clone(),
                json!(format!(
                    "the forced response escapes at {amplitude} m before any loss of \
                     stability was seen: {reason}"
                )),
                none.clone(),
                none.clone(),
                json!(amplitude),
                json!(last_stable),
                none.clone(),
            ),
            other => (
                "unknown",
                none.clone(),
                none.clone(),
                json!(format!("unrecognised outcome {other:?}")),
                none.clone(),
                none.clone(),
                none.clone(),
                none.clone(),
                none.clone(),
            ),
        };
    let input = M::INPUT_NAMES.first().copied().unwrap_or("u");
    Ok(json!({
        "model": M::NAME,
        "preset": preset,
        "params": params_json(model)?,
        "method": ThresholdMethod::Floquet.name(),
        "frequency_hz": f,
        "excitation": {"input": input, "form": format!("{input} = A cos(2 pi f t)")},
        "amplitude_min_m": lo,
        "amplitude_max_m": hi,
        "initial_roll_rad": s.initial_roll_rad,
        "threshold_amplitude_m": threshold,
        "bracket_m": bracket,
        "outcome": outcome,
        "reason": reason,
        "max_multiplier_below": below,
        "max_multiplier_above": above,
        "escape_amplitude_m": escape,
        "last_stable_amplitude_m": last_stable,
        "evaluations": evaluations,
        "settings": {
            "steps_per_period": s.options.floquet.steps_per_period,
            "max_h_lambda": s.options.floquet.max_h_lambda,
            "shooting_tolerance": s.options.floquet.tolerance,
            "scan_points": s.options.scan_points,
            "relative_tolerance": s.options.relative_tolerance,
        },
    }))
}

fn summary(r: &Value) -> String {
    let f = r["frequency_hz"].as_f64().unwrap_or(f64::NAN);
    let head = format!(
        "{} (preset `{}`), {} at {f} Hz, method {}:",
        r["model"].as_str().unwrap_or("?"),
        r["preset"].as_str().unwrap_or("?"),
        r["excitation"]["form"].as_str().unwrap_or("?"),
        r["method"].as_str().unwrap_or("?"),
    );
    match r["threshold_amplitude_m"].as_f64() {
        Some(a) => format!(
            "{head}\n  threshold amplitude {a:.6e} m (bracket {} .. {} m; \
             max |multiplier| {:.6} below, {:.6} above; initial roll {} rad)\n",
            r["bracket_m"][0].as_f64().unwrap_or(f64::NAN),
            r["bracket_m"][1].as_f64().unwrap_or(f64::NAN),
            r["max_multiplier_below"].as_f64().unwrap_or(f64::NAN),
            r["max_multiplier_above"].as_f64().unwrap_or(f64::NAN),
            r["initial_roll_rad"].as_f64().unwrap_or(f64::NAN),
        ),
        None => format!(
            "{head}\n  no threshold: {}\n",
            r["reason"].as_str().unwrap_or("?")
        ),
    }
}
