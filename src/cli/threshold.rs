//! `carbody threshold`: the bogie frame bounce amplitude `A` of
//! `z0 = A cos(2 pi f t)` at which the periodic response at frequency `f`
//! loses stability (the sway starts to grow); with `--model ten-dof` the
//! track amplitude `A` of the sine track `z_tk = A sin(2 pi f t - beta_k)`
//! run over at `--speed-kmh V` with `--wavelength-m L` or
//! `--frequency-hz F` (`f = v / L`, the lags `beta_k = 2 pi d_k / L` of
//! Eq. 41, none with `--in-phase`), see [`crate::track_sway`].
//!
//! JSON (`--format json`); every method fills the same fields, `null`
//! where a field does not apply to it:
//! ```text
//! { "model", "preset", "params", "method": "floquet",
//!   "frequency_hz", "excitation": {"input", "form"},
//!   "amplitude_min_m", "amplitude_max_m", "initial_roll_rad",
//!   "threshold_amplitude_m": number or null,
//!   "bracket_m": [stable, unstable] or null,
//!   "outcome": "found" | "stable-up-to-max" | "unstable-at-min" | "response-escapes"
//!              | "no-coupling" (mms, a = 0) | "bounce-unstable" (floquet),
//!   "reason": null or why there is no threshold,
//!   "max_multiplier_below": largest |multiplier| at the largest stable amplitude, or null,
//!   "max_multiplier_above": the same at the smallest unstable amplitude, or null,
//!   "escape_amplitude_m", "last_stable_amplitude_m": for "response-escapes", else null,
//!   "evaluations": analyses performed (floquet) or runs (numerical), or null,
//!   "settings": {..}: every key for every method, null where it does not apply,
//!   "sway": {"kind", "rho_m", "radius_m", "frequency_hz", "bounce_frequency_hz", "frequency_ratio"},
//!   "floquet": {"unstable_block", "sway_multipliers", "bounce_multipliers", "critical_dofs",
//!               "orbit_residual", "orbit_relative_residual",
//!               "retries": [{"amplitude_m", "reason", "attempts", "recovered_steps_per_period",
//!                            "retry_reason"}] only when an analysis was run again} or null,
//!   "mms": {"threshold_forcing_m_s2", "saturated_relative_bounce_m", "fold_amplitude_m",
//!           "sigma1_rad_s", "sigma2_rad_s", "detuning_sum_rad_s", "coefficients",
//!           "readings": [{projection, detuning, threshold_amplitude_m, reason}; 4]} or null,
//!   "numerical": {"samples": [{amplitude_m, growth_rate_per_s, grows, ..}], "interpolation",
//!                 "initial_state", "envelope"} or null }
//! ```
//! The 10-DOF adds `"speed_kmh"`, `"wavelength_m"` and `"in_phase"`
//! after `"frequency_hz"` (the track's `v / L`), and its `"excitation"`
//! has the `"wheelset_distances_m"` and `"phase_lags_rad"` of the track;
//! its `"sway"` is the car body sway mode of the 10-DOF, `"floquet"`'s
//! `bounce` block the vertical motions of the car body and both bogies.
//! `floquet.orbit_residual` is the shooting residual `|x(T) - x(0)|max`
//! of the periodic orbit at the smallest unstable amplitude (state units),
//! `orbit_relative_residual` the same over `|x(0)|max`: at most
//! `settings.shooting_tolerance` (relative `1e-12` by default).
//! `floquet.retries` lists the analyses whose periodic response was not
//! found (an escape) and that were run again from the same start, each
//! time with twice the steps per period (`--retry-refinements N` times at
//! most, 1 by default, 0 for none; the search's and the classification's
//! analyses alike): the amplitude, why the first failed, the analyses run
//! again, the steps per period of the one that found the orbit (`null`
//! when none did) and why the last failed (`null` when one found it). An
//! escape that no retry cures is `"response-escapes"`. The key is absent
//! when no analysis escaped, so such a search prints what it printed
//! before the retries; `"evaluations"` counts the analyses run again.
//! Methods `floquet` and `numerical` only: `mms` is the 3-DOF's
//! one-mode-pair theory (exit code 2).
//!
//! The methods are those of [`crate::sway`] (see its docs for the
//! formulas, the run length and the initial perturbation).
//! Method `floquet`: the largest Floquet multiplier modulus of the
//! periodic response (shooting with RK4 and the variational equations)
//! is scanned over `scan_points` amplitudes from `amplitude_min_m` to
//! `amplitude_max_m`, and its crossing of 1 bisected to the relative
//! tolerance. `theta_c = y_c = 0` is an invariant manifold; the shooting
//! starts from the static equilibrium with the roll `initial_roll_rad`
//! and converges onto the periodic response, whose multipliers tell
//! whether a small sway grows. The instability is classified by the
//! block of the monodromy matrix that leaves the unit circle: a bounce
//! block first is `bounce-unstable`, not a sway threshold.
//!
//! Method `mms`: the first-order multiple-scales threshold at `f`
//! (`--projection exact|literal`, `--detuning consistent|literal`); the
//! amplitude range is not used. Method `numerical`: the zero of the
//! growth rate of the roll envelope in RK4 runs of `--duration-s` from
//! rest with `theta_c = initial_roll_rad`, `y_c = rho theta_c`, fitted
//! after `--fit-from-s`, over a scan of the range refined
//! `--refine-rounds` times.

use clap::{Args, ValueEnum};
use model_core::number::Shortest;
use model_core::Model;

use super::common::{emit, json_text, positive, ten_dof, three_dof, ModelArgs, ModelName};
use super::error::CliError;
use super::sway_args::{SearchArgs, SwayMethodArgs};
use super::track::{sine_track_shape, SineTrackArgs};
use crate::sway;
use crate::sway::{MmsOutput, ThresholdOutput};
use crate::track_sway::{track_threshold, track_threshold_output};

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

impl From<ThresholdMethod> for sway::ThresholdMethod {
    fn from(m: ThresholdMethod) -> Self {
        match m {
            ThresholdMethod::Floquet => Self::Floquet,
            ThresholdMethod::Mms => Self::Mms,
            ThresholdMethod::Numerical => Self::Numerical,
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
    pub(crate) model: ModelArgs,
    #[command(flatten)]
    track: SineTrackArgs,
    /// All four wheelsets in phase at the frequency v / L, without the
    /// lags of Eq. 41 (10-DOF).
    #[arg(long)]
    in_phase: bool,
    /// The input moved by A cos(2 pi f t) (models other than ten-dof;
    /// default: the first input); the amplitudes are in its unit.
    #[arg(long, value_name = "NAME")]
    input: Option<String>,
    /// Method.
    #[arg(long, value_enum, default_value = "floquet")]
    method: ThresholdMethod,
    #[command(flatten)]
    search: SearchArgs,
    /// Output format.
    #[arg(long, value_enum, default_value = "text")]
    format: ThresholdFormat,
    #[command(flatten)]
    sway: SwayMethodArgs,
}

pub fn run(a: &ThresholdArgs) -> Result<(), CliError> {
    let report = match a.model.builtin()? {
        ModelName::ThreeDof => {
            for (given, flag) in [
                (a.track.speed_kmh.is_some(), "--speed-kmh"),
                (a.track.wavelength_m.is_some(), "--wavelength-m"),
                (a.in_phase, "--in-phase"),
            ] {
                if given {
                    return Err(CliError::BadInput(format!(
                        "`{flag}` is for the sine track of `--model ten-dof`; the 3-DOF takes \
                         `--frequency-hz F` of z0 = A cos(2 pi f t)"
                    )));
                }
            }
            let f = a.track.frequency_hz.ok_or_else(|| {
                CliError::BadInput("the 3-DOF threshold needs `--frequency-hz F`".into())
            })?;
            let request = request(a, positive("--frequency-hz", f)?)?;
            let model = three_dof(&a.model)?;
            let result = sway::threshold(&model, &request)?;
            sway::threshold_output(&model, &a.model.preset, &request, &result)?
        }
        ModelName::TenDof => {
            let speed = a.track.speed_kmh.ok_or_else(|| {
                CliError::BadInput(
                    "the 10-DOF threshold needs the track: `--speed-kmh V` with \
                     `--wavelength-m L` or `--frequency-hz F`"
                        .into(),
                )
            })?;
            let model = ten_dof(&a.model)?;
            let track = sine_track_shape(
                &model,
                speed,
                a.track.frequency_hz,
                a.track.wavelength_m,
                a.in_phase,
            )?;
            let request = request(a, track.frequency_hz())?;
            let result = track_threshold(&model, &track, &request)?;
            track_threshold_output(&model, &a.model.preset, &track, &request, &result)?
        }
    };
    let text = match a.format {
        ThresholdFormat::Json => json_text(&report)?,
        ThresholdFormat::Text => summary(&report),
    };
    emit(&text, None)
}

/// The threshold request of the command line at the excitation
/// frequency `frequency_hz` (Hz).
fn request(a: &ThresholdArgs, frequency_hz: f64) -> Result<sway::ThresholdRequest, CliError> {
    let mut request = sway::ThresholdRequest::new(a.method.into(), frequency_hz);
    a.search.apply(&mut request)?;
    a.sway.apply(&mut request, a.search.scan_points)?;
    Ok(request)
}

/// `threshold` for any registered model: the amplitude `A` of
/// `u = A cos(2 pi f t)` on `--input` at which the periodic response
/// loses stability (methods `floquet` and `numerical`).
pub(super) fn run_model<M, const NQ: usize, const NX: usize, const NU: usize>(
    b: &super::common::Built<M>,
    a: &ThresholdArgs,
) -> Result<(), CliError>
where
    M: Model<NQ, NX, NU>,
{
    super::common::no_track_flags(&[
        (a.track.speed_kmh.is_some(), "--speed-kmh"),
        (a.track.wavelength_m.is_some(), "--wavelength-m"),
        (a.in_phase, "--in-phase"),
    ])?;
    let f = a
        .track
        .frequency_hz
        .ok_or_else(|| CliError::BadInput("the threshold needs `--frequency-hz F`".into()))?;
    let input = super::common::input_index::<M, NQ, NX, NU>(a.input.as_deref())?;
    let request = request(a, positive("--frequency-hz", f)?)?;
    let report = sway::generic_threshold(&b.model, input, &request)?;
    let output = sway::generic_threshold_output(&b.model, &b.preset, input, &request, &report)?;
    print_output(a.format, &output)
}

/// Prints `output` in `format`.
fn print_output(format: ThresholdFormat, output: &ThresholdOutput) -> Result<(), CliError> {
    let text = match format {
        ThresholdFormat::Json => json_text(output)?,
        ThresholdFormat::Text => summary(output),
    };
    emit(&text, None)
}

fn summary(r: &ThresholdOutput) -> String {
    let mut text = outcome_summary(r);
    text.push_str(&retry_lines(r));
    text
}

/// One line per Floquet analysis that escaped and was found again with
/// more steps per period (those that were not are in the reason).
fn retry_lines(r: &ThresholdOutput) -> String {
    let Some(floquet) = &r.floquet else {
        return String::new();
    };
    floquet
        .retries
        .iter()
        .filter_map(|q| {
            q.recovered_steps_per_period.map(|n| {
                format!(
                    "  the analysis at {} m escaped ({}); run again with {n} steps per period, \
                     it found the periodic response\n",
                    Shortest(q.amplitude_m),
                    q.reason
                )
            })
        })
        .collect()
}

fn outcome_summary(r: &ThresholdOutput) -> String {
    let f = Shortest(r.frequency_hz);
    let track = match &r.track {
        Some(t) => format!(
            " (track at {} km/h, L = {} m, {})",
            Shortest(t.speed_kmh),
            Shortest(t.wavelength_m),
            if t.in_phase {
                "all wheelsets in phase"
            } else {
                "wheelsets lagging"
            }
        ),
        None => String::new(),
    };
    let head = format!(
        "{} (preset `{}`), {} at {f} Hz{track}, method {}:",
        r.model, r.preset, r.excitation.form, r.method,
    );
    let nan = |v: Option<f64>| v.unwrap_or(f64::NAN);
    let bracket = |k: usize| r.bracket_m.map_or(f64::NAN, |b| b[k]);
    let Some(a) = r.threshold_amplitude_m.map(Shortest) else {
        return format!(
            "{head}\n  no threshold: {}\n",
            r.reason.as_deref().unwrap_or("?")
        );
    };
    match (r.method, &r.mms) {
        ("mms", Some(MmsOutput::Resonance(d))) if d.theory == "pair" => format!(
            "{head}\n  threshold amplitude {a} (first-order theory of the 2:1 pair: driver \
             {}, parametric mode {})\n",
            d.pair.as_ref().map_or("?", |p| p.driver.label.as_str()),
            d.pair.as_ref().map_or("?", |p| p.parametric.label.as_str()),
        ),
        ("mms", Some(MmsOutput::Resonance(d))) if d.theory == "parametric" => format!(
            "{head}\n  threshold amplitude {a} (first-order theory of the parametric \
             resonance of mode {} under the full linear response)\n",
            d.parametric.as_ref().map_or("?", |p| p.mode.label.as_str()),
        ),
        ("mms", mms) => format!(
            "{head}\n  threshold amplitude {a} m ({} projection, {} detuning; saturated \
             relative bounce {} m; sway radius {} m)\n",
            r.settings.projection.unwrap_or("?"),
            r.settings.detuning.unwrap_or("?"),
            match mms {
                Some(MmsOutput::CarBody(m)) => Shortest(nan(m.saturated_relative_bounce_m)),
                _ => Shortest(f64::NAN),
            },
            Shortest(r.sway.rho_m),
        ),
        ("numerical", _) => format!(
            "{head}\n  threshold amplitude {a} m (bracket {} .. {} m, {} interpolation; \
             {} runs of {} s from an initial roll of {} rad along the sway mode)\n",
            Shortest(bracket(0)),
            Shortest(bracket(1)),
            r.numerical
                .as_ref()
                .and_then(|n| n.interpolation)
                .unwrap_or("?"),
            r.evaluations.unwrap_or(0),
            Shortest(nan(r.settings.duration_s)),
            Shortest(nan(r.initial_roll_rad)),
        ),
        _ => format!(
            "{head}\n  threshold amplitude {a} m (bracket {} .. {} m; \
             max |multiplier| {} below, {} above; initial roll {} rad)\n",
            Shortest(bracket(0)),
            Shortest(bracket(1)),
            Shortest(nan(r.max_multiplier_below)),
            Shortest(nan(r.max_multiplier_above)),
            Shortest(nan(r.initial_roll_rad)),
        ),
    }
}
