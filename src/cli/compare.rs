//! `carbody compare`: the 3-DOF and the 10-DOF under the same track
//! excitation (paper Section 5, Fig. 11).
//!
//! The 10-DOF runs on the sinusoidal track `z_tk = A0 sin(w t - beta_k)`
//! (Eqs. 40-41) at the given speed. The 3-DOF has one input, the bogie
//! frame bounce `z0`, derived from the same track by `--bogie-input`:
//! - `paper` (default): `z0 = A0 cos(w t)`, the input of the paper's
//!   3-DOF (Eq. 16) with the track amplitude; this is what the paper's
//!   Fig. 11 compares.
//! - `wheelset-mean`: `z0 = (z_t1 + z_t2) / 2 = A0 cos(beta_1 / 2)
//!   sin(w t - beta_1 / 2)`, the bounce of a bogie frame that follows
//!   its two wheelsets rigidly (the quasi-static limit of equal primary
//!   springs), which includes the wheelbase filter of the leading bogie.
//!
//! Both models start at rest with the roll `theta_c = 1e-4 rad` (the
//! plane `theta_c = y_c = 0` is invariant) and are integrated with RK4.
//! Steady amplitudes are half the peak-to-peak range over the last
//! `--periods` excitation periods; the trend is that amplitude divided
//! by the same over the periods just before (above 1: growing). Bogie
//! phases are those of the fundamental at the excitation frequency, from
//! a least-squares fit `c + a cos(w t) + b sin(w t)` over the same
//! window.
//!
//! The roll stiffness of both models is modulated by the mean deflection
//! of the air springs (`8 a b^2 delta theta_c` with `delta = z_c - z0` in
//! the 3-DOF, `delta = z_c - (z_b1 + z_b2) / 2` in the 10-DOF, where the
//! car body pitch cancels); its amplitude is reported as the parametric
//! excitation each model sees. `--in-phase` runs both models on the
//! in-phase limit of the same frequency (no wheelset lags), which
//! isolates the effect of the lags.
//!
//! Each model uses its own preset (`paper`: Table 2 for the 3-DOF, Table 3
//! for the 10-DOF; `tuned`: see `presets`), changed by
//! `--three-dof-set` / `--ten-dof-set`.

use model_core::number::Shortest;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};
use model_core::integrate::{Rk4, Trajectory};
use model_core::nalgebra::{Matrix3, SVector, Vector3};
use model_core::{Excitation, Harmonic, Model, WheelsetTrack};
use serde::Serialize;
use serde_json::Value;

use super::common::{
    bounded, emit, json_text, positive, ten_dof, three_dof, time_steps, ModelArgs, ModelName,
    MAX_ROWS,
};
use super::error::CliError;
use super::track::{describe, sine_track, PAPER_WAVELENGTH_M};
use crate::figures::{Figure, LinePlot, Series};
use crate::output::write_atomic;
use crate::presets::{car_body_bounce_and_lower_sway_hz, rest_modes};

/// How the 3-DOF's bogie frame bounce is derived from the track.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BogieInput {
    /// `z0 = A0 cos(w t)`, as the paper's 3-DOF (Eq. 16).
    Paper,
    /// `z0 = (z_t1 + z_t2) / 2`, a rigid bogie frame on its two wheelsets.
    WheelsetMean,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum CompareFormat {
    /// A table for reading.
    Text,
    /// One JSON object.
    Json,
}

#[derive(Debug, Args)]
pub struct CompareArgs {
    /// Vehicle speed v [km/h].
    #[arg(long, value_name = "V", allow_hyphen_values = true)]
    speed_kmh: f64,
    /// Excitation frequency f [Hz]; the wavelength is then L_r = v / f.
    #[arg(long, value_name = "F", allow_hyphen_values = true)]
    frequency_hz: Option<f64>,
    /// Track wavelength L_r [m], instead of `--frequency-hz`.
    #[arg(long, value_name = "L", allow_hyphen_values = true)]
    wavelength_m: Option<f64>,
    /// Track amplitude A0 [m].
    #[arg(long, value_name = "A", allow_hyphen_values = true)]
    amplitude_m: f64,
    /// Simulated time [s]; at most 1e9 steps of `--dt-s`, and with `--output` at most
    /// 1e6 rows (steps over `--every`).
    #[arg(long, value_name = "T", allow_hyphen_values = true)]
    duration_s: f64,
    /// RK4 time step [s].
    #[arg(
        long,
        value_name = "H",
        default_value_t = 1e-3,
        allow_hyphen_values = true
    )]
    dt_s: f64,
    /// Parameter preset of both models: `paper` or `tuned`.
    #[arg(long, default_value = "paper")]
    preset: String,
    /// Override a 3-DOF parameter (SI); repeatable.
    #[arg(long = "three-dof-set", value_name = "NAME=VALUE")]
    three_dof_set: Vec<String>,
    /// Override a 10-DOF parameter (SI); repeatable.
    #[arg(long = "ten-dof-set", value_name = "NAME=VALUE")]
    ten_dof_set: Vec<String>,
    /// How the 3-DOF's bogie frame bounce is derived from the track.
    #[arg(long, value_enum, default_value = "paper")]
    bogie_input: BogieInput,
    /// Drive both models with all wheelsets in phase at the same frequency
    /// (the limit of an infinite wavelength), to isolate the lags.
    #[arg(long)]
    in_phase: bool,
    /// Number of excitation periods at the end over which the steady
    /// amplitudes are measured.
    #[arg(long, value_name = "N", default_value_t = 10)]
    periods: usize,
    /// Report format on stdout.
    #[arg(long, value_enum, default_value = "text")]
    format: CompareFormat,
    /// Directory for `compare.json`, the time histories `three_dof.csv`
    /// and `ten_dof.csv`, and the Fig. 11 figures (SVG and PNG).
    #[arg(long, value_name = "DIR")]
    output: Option<PathBuf>,
    /// Write one CSV row every N steps (plus the last one).
    #[arg(long, value_name = "N", default_value_t = 10)]
    every: usize,
}

/// Smallest amplitude (m or rad) whose trend is reported.
const TREND_FLOOR: f64 = 1e-15;

/// Initial roll of both models (rad).
const INITIAL_ROLL: f64 = 1e-4;

/// The 3-DOF input derived from the track.
pub fn bogie_input(track: &WheelsetTrack<4>, how: BogieInput) -> Harmonic {
    match how {
        BogieInput::Paper => Harmonic {
            amplitude: track.amplitude_m(),
            omega: track.omega(),
            phase: 0.0,
        },
        BogieInput::WheelsetMean => {
            // (sin(wt) + sin(wt - b)) / 2 = cos(b/2) sin(wt - b/2)
            //                             = cos(b/2) cos(wt - b/2 - pi/2)
            let half = 0.5 * track.phase_lags()[1];
            Harmonic {
                amplitude: track.amplitude_m() * half.cos(),
                omega: track.omega(),
                phase: -half - 0.5 * PI,
            }
        }
    }
}

/// Half the peak-to-peak range of `x` over `t in [from, to]`. An
/// implementation detail of the measures; public for the crate's tests.
#[doc(hidden)]
pub fn half_range(t: &[f64], x: &[f64], from: f64, to: f64) -> f64 {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (ti, xi) in t.iter().zip(x) {
        if *ti >= from && *ti <= to {
            lo = lo.min(*xi);
            hi = hi.max(*xi);
        }
    }
    if hi >= lo {
        0.5 * (hi - lo)
    } else {
        0.0
    }
}

/// Amplitude and phase `(A, p)` of the fundamental `A cos(w t + p)` of
/// `x` over `t in [from, to]`, by least squares with a constant. An
/// implementation detail of the measures; public for the crate's tests.
#[doc(hidden)]
pub fn fundamental(t: &[f64], x: &[f64], from: f64, to: f64, omega: f64) -> Option<(f64, f64)> {
    let mut n = Matrix3::<f64>::zeros();
    let mut r = Vector3::<f64>::zeros();
    for (ti, xi) in t.iter().zip(x) {
        if *ti >= from && *ti <= to {
            let (s, c) = (omega * ti).sin_cos();
            let phi = Vector3::new(1.0, c, s);
            n += phi * phi.transpose();
            r += phi * *xi;
        }
    }
    let sol = n.lu().solve(&r)?;
    let (a, b) = (sol[1], sol[2]);
    // a cos + b sin = A cos(w t + p) with A cos p = a, -A sin p = b.
    Some((a.hypot(b), (-b).atan2(a)))
}

/// `x` wrapped into `[0, 360)` degrees. An implementation detail of the
/// measures; public for the crate's tests.
#[doc(hidden)]
pub fn wrap_deg(x: f64) -> f64 {
    let d = x.to_degrees().rem_euclid(360.0);
    if d >= 360.0 {
        0.0
    } else {
        d
    }
}

/// The steady amplitude and its trend of one response of a model: an
/// `{"amplitude", "trend"}` object of the report.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[non_exhaustive]
pub struct Measured {
    /// Half the peak-to-peak range over the steady window, in the unit
    /// of the response (m or rad, as the field holding it says).
    pub amplitude: f64,
    /// The amplitude over the steady window divided by the same over as
    /// many periods just before it (dimensionless; above 1: growing);
    /// `None` (`null`) where the run is too short for the earlier window
    /// or the earlier amplitude is below 1e-15 (rounding noise).
    pub trend: Option<f64>,
}

fn measure(t: &[f64], x: &[f64], window: (f64, f64), before: Option<(f64, f64)>) -> Measured {
    let amplitude = half_range(t, x, window.0, window.1);
    let trend = before.and_then(|(a, b)| {
        // Below this the signal is rounding noise and the ratio means nothing.
        let prev = half_range(t, x, a, b);
        (prev > TREND_FLOOR).then(|| amplitude / prev)
    });
    Measured { amplitude, trend }
}

fn column<const NX: usize>(traj: &Trajectory<NX>, name: &str) -> Result<Vec<f64>, CliError> {
    traj.column(name)
        .ok_or_else(|| CliError::Failed(format!("no state `{name}` in the trajectory")))
}

fn run_model<M, E, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
    exc: &E,
    duration: f64,
    dt: f64,
) -> Result<Trajectory<NX>, CliError>
where
    M: Model<NQ, NX, NU>,
    E: Excitation<NU>,
{
    let mut x0 = SVector::<f64, NX>::zeros();
    let roll = M::state_index("theta_c")
        .ok_or_else(|| CliError::Failed(format!("{} has no roll `theta_c`", M::NAME)))?;
    x0[roll] = INITIAL_ROLL;
    Ok(Rk4::new(dt).integrate(model, exc, 0.0, x0, duration)?)
}

/// The modal summary of a model in the report (the `modes` object):
/// car body bounce and sway frequencies at rest, `None` (`null`) where
/// the model has no such mode.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct CompareModes {
    /// Frequency of the car body bounce mode (Hz).
    pub car_body_bounce_hz: Option<f64>,
    /// Frequency of the lower-centre sway mode (Hz).
    pub lower_centre_sway_hz: Option<f64>,
    /// Frequency of the upper-centre sway mode (Hz).
    pub upper_centre_sway_hz: Option<f64>,
    /// Car body bounce frequency over lower-centre sway frequency
    /// (dimensionless; near 2: the 2:1 parametric resonance).
    pub bounce_over_lower_sway: Option<f64>,
    /// Twice the lower-centre sway frequency (Hz), the centre of its
    /// principal parametric resonance.
    pub twice_lower_sway_hz: Option<f64>,
    /// Twice the upper-centre sway frequency (Hz), the centre of its
    /// principal parametric resonance.
    pub twice_upper_sway_hz: Option<f64>,
}

/// The modal summary of a model: car body bounce and sway frequencies.
fn modes<M, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
) -> Result<CompareModes, CliError>
where
    M: Model<NQ, NX, NU>,
{
    let modal = rest_modes(model)?;
    let upper = modal
        .modes
        .iter()
        .filter(|m| {
            m.sway
                .as_ref()
                .is_some_and(|s| s.kind == model_core::analysis::SwayKind::UpperCentre)
        })
        .map(|m| m.frequency_hz)
        .next();
    let (bounce, lower) = car_body_bounce_and_lower_sway_hz(&modal).unzip();
    Ok(CompareModes {
        car_body_bounce_hz: bounce,
        lower_centre_sway_hz: lower,
        upper_centre_sway_hz: upper,
        bounce_over_lower_sway: bounce.zip(lower).map(|(b, s)| b / s),
        twice_lower_sway_hz: lower.map(|s| 2.0 * s),
        twice_upper_sway_hz: upper.map(|s| 2.0 * s),
    })
}

/// The `excitation` object of the report: the track, and the 3-DOF's
/// input derived from it.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct CompareExcitation {
    /// Vehicle speed v (km/h), as given.
    pub speed_kmh: f64,
    /// Vehicle speed v (m/s).
    pub speed_mps: Option<f64>,
    /// Excitation frequency f (Hz).
    pub frequency_hz: f64,
    /// Track amplitude A0 (m).
    pub amplitude_m: f64,
    /// Track wavelength L_r = v / f (m) of the sinusoidal track, also
    /// with `in_phase`.
    pub wavelength_m: f64,
    /// The wavelength the paper prints for 250 km/h and 2.5 Hz (m).
    pub paper_wavelength_m: f64,
    /// How the wavelength relates to the paper's (text).
    pub wavelength_note: String,
    /// Whether both models ran on the in-phase limit (no wheelset lags).
    pub in_phase: bool,
    /// Distances of the four wheelsets from the first (m).
    pub wheelset_distances_m: [f64; 4],
    /// Phase lags beta_k of the four wheelsets behind the first (rad)
    /// (all 0 with `in_phase`).
    pub phase_lags_rad: [f64; 4],
    /// How the 3-DOF's bogie frame bounce z0 is derived from the track
    /// (text: the `--bogie-input` value and its formula).
    pub bogie_input: String,
    /// Amplitude of the 3-DOF's bogie frame bounce input z0 (m).
    pub three_dof_input_amplitude_m: f64,
}

/// The `run` object of the report: the integration and the steady window.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct CompareRun {
    /// The integrator (`rk4`).
    pub integrator: String,
    /// Time step (s).
    pub dt_s: f64,
    /// Simulated time (s).
    pub duration_s: f64,
    /// The initial state of both models (text).
    pub initial_state: String,
    /// Number of excitation periods in the steady window.
    pub steady_window_periods: usize,
    /// Start and end of the steady window (s).
    pub steady_window_s: [f64; 2],
    /// How the amplitudes are measured (text).
    pub amplitude: String,
    /// How the trends are measured (text).
    pub trend: String,
}

/// The `three_dof` object of the report: the 3-DOF's modes and steady
/// response.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct ThreeDofSummary {
    /// Modes at rest.
    pub modes: CompareModes,
    /// Car body bounce z_c (m).
    pub car_body_bounce_m: Measured,
    /// Car body lateral displacement y_c (m).
    pub car_body_lateral_m: Measured,
    /// Car body roll theta_c (rad).
    pub car_body_roll_rad: Measured,
    /// Amplitude of the bogie frame bounce, the input z0 (m).
    pub bogie_bounce_m: f64,
    /// Mean air spring deflection z_c - z0 (m), which modulates the roll
    /// stiffness.
    pub mean_air_spring_deflection_m: Measured,
    /// Phase difference between the bogies (deg): 0, the model has one
    /// input.
    pub bogie_phase_difference_deg: f64,
}

/// The `ten_dof` object of the report: the 10-DOF's modes and steady
/// response.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct TenDofSummary {
    /// Modes at rest.
    pub modes: CompareModes,
    /// Car body bounce z_c (m).
    pub car_body_bounce_m: Measured,
    /// Car body lateral displacement y_c (m).
    pub car_body_lateral_m: Measured,
    /// Car body roll theta_c (rad).
    pub car_body_roll_rad: Measured,
    /// Car body pitch phi_c (rad).
    pub car_body_pitch_rad: Measured,
    /// Bounce of bogie frame 1 z_b1 (m).
    pub bogie_1_bounce_m: Measured,
    /// Bounce of bogie frame 2 z_b2 (m).
    pub bogie_2_bounce_m: Measured,
    /// Mean air spring deflection z_c - (z_b1 + z_b2) / 2 (m), which
    /// modulates the roll stiffness.
    pub mean_air_spring_deflection_m: Measured,
    /// Amplitude of the fundamental of z_b1 at the excitation frequency
    /// over the steady window (m).
    pub bogie_1_fundamental_m: f64,
    /// Amplitude of the fundamental of z_b2 at the excitation frequency
    /// over the steady window (m).
    pub bogie_2_fundamental_m: f64,
    /// Phase lag of the fundamental of z_b2 behind that of z_b1 (deg),
    /// in [0, 360).
    pub bogie_2_lag_behind_bogie_1_deg: f64,
    /// Phase lag of the track under wheelset 3 behind wheelset 1 (deg),
    /// in [0, 360).
    pub track_lag_of_wheelset_3_deg: f64,
}

/// The `ten_over_three` object of the report: 10-DOF over 3-DOF steady
/// amplitudes (dimensionless), `None` (`null`) where the 3-DOF's is zero.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct TenOverThree {
    /// Ratio of the car body bounce amplitudes.
    pub car_body_bounce: Option<f64>,
    /// Ratio of the car body lateral amplitudes.
    pub car_body_lateral: Option<f64>,
    /// Ratio of the car body roll amplitudes.
    pub car_body_roll: Option<f64>,
    /// Ratio of the mean air spring deflection amplitudes.
    pub mean_air_spring_deflection: Option<f64>,
}

/// The report of `compare` (`compare.json`, and stdout with `--format
/// json`); the JSON keys are the field names, in this order.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct CompareReport {
    /// The track excitation and the 3-DOF's input.
    pub excitation: CompareExcitation,
    /// The integration and the steady window.
    pub run: CompareRun,
    /// The parameter preset of both models (`paper` or `tuned`).
    pub preset: String,
    /// The 3-DOF's modes and steady response.
    pub three_dof: ThreeDofSummary,
    /// The 10-DOF's modes and steady response.
    pub ten_dof: TenDofSummary,
    /// 10-DOF over 3-DOF steady amplitudes.
    pub ten_over_three: TenOverThree,
}

impl CompareArgs {
    /// The comparison at speed `speed_kmh` and frequency `frequency_hz`
    /// (or wavelength `wavelength_m`) with track amplitude `amplitude_m`,
    /// for `duration_s`, preset `preset`; other settings as the command's
    /// defaults.
    pub fn new(
        speed_kmh: f64,
        frequency_hz: Option<f64>,
        wavelength_m: Option<f64>,
        amplitude_m: f64,
        duration_s: f64,
        preset: &str,
    ) -> Self {
        Self {
            speed_kmh,
            frequency_hz,
            wavelength_m,
            amplitude_m,
            duration_s,
            dt_s: 1e-3,
            preset: preset.to_owned(),
            three_dof_set: Vec::new(),
            ten_dof_set: Vec::new(),
            bogie_input: BogieInput::Paper,
            in_phase: false,
            periods: 10,
            format: CompareFormat::Text,
            output: None,
            every: 10,
        }
    }
}

/// Runs `compare` and prints its report.
///
/// # Errors
/// [`CliError`] for bad settings or a failed run.
pub fn run(a: &CompareArgs) -> Result<(), CliError> {
    let report = compare_report(a, a.output.as_deref())?;
    let text = match a.format {
        CompareFormat::Json => json_text(&report)?,
        CompareFormat::Text => table(&report),
    };
    emit(&text, None)
}

/// Runs both models under the same excitation, writes the files into
/// `output` when given, and returns the report as JSON (that of
/// `--format json`).
///
/// # Errors
/// [`CliError`] for bad settings or a failed run.
#[deprecated(note = "use compare_report: the typed report")]
pub fn compare(a: &CompareArgs, output: Option<&Path>) -> Result<Value, CliError> {
    let report = compare_report(a, output)?;
    serde_json::to_value(&report).map_err(|e| CliError::Failed(format!("cannot format JSON: {e}")))
}

/// Runs both models under the same excitation, writes the files into
/// `output` when given, and returns the report (whose JSON is that of
/// `--format json` and `compare.json`).
///
/// # Errors
/// [`CliError`] for bad settings or a failed run.
pub fn compare_report(a: &CompareArgs, output: Option<&Path>) -> Result<CompareReport, CliError> {
    let duration = positive("--duration-s", a.duration_s)?;
    let dt = positive("--dt-s", a.dt_s)?;
    let steps = time_steps("--duration-s", duration, "--dt-s", dt)?;
    if a.periods == 0 {
        return Err(CliError::BadInput("`--periods` must be at least 1".into()));
    }
    if a.every == 0 {
        return Err(CliError::BadInput("`--every` must be at least 1".into()));
    }
    if output.is_some() {
        // Two time histories of up to 10 DOFs and 4 inputs: some 500 bytes a row.
        bounded(
            "rows of the time histories (`--duration-s` / `--dt-s` / `--every`)",
            steps / a.every as f64,
            MAX_ROWS,
            500.0,
        )?;
    }
    let args = |model: ModelName, set: &[String]| ModelArgs {
        model: model.name().into(),
        preset: a.preset.clone(),
        params: None,
        set: set.to_vec(),
    };
    let three = three_dof(&args(ModelName::ThreeDof, &a.three_dof_set))?;
    let ten = ten_dof(&args(ModelName::TenDof, &a.ten_dof_set))?;
    let sine = sine_track(
        &ten,
        a.speed_kmh,
        a.frequency_hz,
        a.wavelength_m,
        a.amplitude_m,
    )?;
    let wavelength = sine
        .wavelength_m()
        .ok_or_else(|| CliError::Failed("the track has no wavelength".into()))?;
    let track = if a.in_phase {
        WheelsetTrack::in_phase(sine.amplitude_m(), sine.frequency_hz())?
    } else {
        sine
    };
    let z0 = bogie_input(&track, a.bogie_input);
    let period = track.period_s();
    let window_len = a.periods as f64 * period;
    if window_len > duration {
        return Err(CliError::BadInput(format!(
            "`--duration-s` {} s is shorter than the {} periods ({} s) of the steady window; \
             lengthen the run or lower `--periods`",
            Shortest(duration),
            a.periods,
            Shortest(window_len)
        )));
    }
    let window = (duration - window_len, duration);
    let before = (window.0 - window_len >= 0.0).then_some((window.0 - window_len, window.0));
    eprintln!("{}", describe(&track));
    eprintln!(
        "initial state: theta_c={INITIAL_ROLL} (all others 0) in both models; \
         steady window: the last {} periods, t in [{}, {}] s",
        a.periods,
        Shortest(window.0),
        Shortest(window.1)
    );

    let r3 = run_model(&three, &z0, duration, dt)?;
    let r10 = run_model(&ten, &track, duration, dt)?;

    let t3 = &r3.t;
    let t10 = &r10.t;
    let m = |t: &[f64], x: &[f64]| measure(t, x, window, before);
    let c3: Vec<Vec<f64>> = ["z_c", "y_c", "theta_c"]
        .iter()
        .map(|n| column(&r3, n))
        .collect::<Result<_, _>>()?;
    let c10: Vec<Vec<f64>> = ["z_c", "y_c", "theta_c", "phi_c", "z_b1", "z_b2"]
        .iter()
        .map(|n| column(&r10, n))
        .collect::<Result<_, _>>()?;
    let z0_hist: Vec<f64> = t3.iter().map(|t| z0.value_rate(*t).0).collect();
    let w = track.omega();
    let fit = |t: &[f64], x: &[f64]| {
        fundamental(t, x, window.0, window.1, w)
            .ok_or_else(|| CliError::Failed("cannot fit the bogie bounce fundamental".into()))
    };
    let (a1, p1) = fit(t10, &c10[4])?;
    let (a2, p2) = fit(t10, &c10[5])?;
    let lag_deg = wrap_deg(p1 - p2);
    let beta = track.phase_lags();
    let delta3: Vec<f64> = c3[0].iter().zip(&z0_hist).map(|(z, u)| z - u).collect();
    let delta10: Vec<f64> = (0..t10.len())
        .map(|i| c10[0][i] - 0.5 * (c10[4][i] + c10[5][i]))
        .collect();
    let (mod3, mod10) = (m(t3, &delta3), m(t10, &delta10));

    let three_amp = [m(t3, &c3[0]), m(t3, &c3[1]), m(t3, &c3[2])];
    let ten_amp = [
        m(t10, &c10[0]),
        m(t10, &c10[1]),
        m(t10, &c10[2]),
        m(t10, &c10[3]),
        m(t10, &c10[4]),
        m(t10, &c10[5]),
    ];
    let ratio = |k: usize| {
        let d = three_amp[k].amplitude;
        (d > 0.0).then(|| ten_amp[k].amplitude / d)
    };
    let report = CompareReport {
        excitation: CompareExcitation {
            speed_kmh: a.speed_kmh,
            speed_mps: sine.speed_mps(),
            frequency_hz: track.frequency_hz(),
            amplitude_m: track.amplitude_m(),
            wavelength_m: wavelength,
            paper_wavelength_m: PAPER_WAVELENGTH_M,
            wavelength_note: "L_r = v / f; the paper prints 28.74 m for 250 km/h and 2.5 Hz".into(),
            in_phase: a.in_phase,
            wheelset_distances_m: sine.distances_m(),
            phase_lags_rad: beta,
            bogie_input: match a.bogie_input {
                BogieInput::Paper => "paper: z0 = A0 cos(w t)",
                BogieInput::WheelsetMean => "wheelset-mean: z0 = (z_t1 + z_t2) / 2",
            }
            .into(),
            three_dof_input_amplitude_m: z0.amplitude,
        },
        run: CompareRun {
            integrator: "rk4".into(),
            dt_s: dt,
            duration_s: duration,
            initial_state: "theta_c = 1e-4 rad, all others 0, in both models".into(),
            steady_window_periods: a.periods,
            steady_window_s: [window.0, window.1],
            amplitude: "half the peak-to-peak range over the steady window".into(),
            trend: "amplitude over the steady window / over the same number of periods before it"
                .into(),
        },
        preset: a.preset.clone(),
        three_dof: ThreeDofSummary {
            modes: modes(&three)?,
            car_body_bounce_m: three_amp[0],
            car_body_lateral_m: three_amp[1],
            car_body_roll_rad: three_amp[2],
            bogie_bounce_m: z0.amplitude,
            mean_air_spring_deflection_m: mod3,
            bogie_phase_difference_deg: 0.0,
        },
        ten_dof: TenDofSummary {
            modes: modes(&ten)?,
            car_body_bounce_m: ten_amp[0],
            car_body_lateral_m: ten_amp[1],
            car_body_roll_rad: ten_amp[2],
            car_body_pitch_rad: ten_amp[3],
            bogie_1_bounce_m: ten_amp[4],
            bogie_2_bounce_m: ten_amp[5],
            mean_air_spring_deflection_m: mod10,
            bogie_1_fundamental_m: a1,
            bogie_2_fundamental_m: a2,
            bogie_2_lag_behind_bogie_1_deg: lag_deg,
            track_lag_of_wheelset_3_deg: wrap_deg(beta[2]),
        },
        ten_over_three: TenOverThree {
            car_body_bounce: ratio(0),
            car_body_lateral: ratio(1),
            car_body_roll: ratio(2),
            mean_air_spring_deflection: (mod3.amplitude > 0.0)
                .then(|| mod10.amplitude / mod3.amplitude),
        },
    };

    if let Some(dir) = output {
        std::fs::create_dir_all(dir)
            .map_err(|e| CliError::Failed(format!("cannot create `{}`: {e}", dir.display())))?;
        write_text(&dir.join("compare.json"), &json_text(&report)?)?;
        write_csv(&r3, a.every, &dir.join("three_dof.csv"))?;
        write_csv(&r10, a.every, &dir.join("ten_dof.csv"))?;
        let panels = Fig11 {
            t3,
            t10,
            three_z: &c3[0],
            three_y: &c3[1],
            ten_z: &c10[0],
            ten_y: &c10[1],
            z0: &z0_hist,
            zb1: &c10[4],
            zb2: &c10[5],
            bogie_from: duration - a.periods.min(4) as f64 * period,
            bogie_periods: a.periods.min(4),
        };
        write_fig11(dir, &panels)?;
    }
    Ok(report)
}

fn write_text(path: &Path, text: &str) -> Result<(), CliError> {
    write_atomic(path, text.as_bytes())
        .map_err(|e| CliError::Failed(format!("cannot write `{}`: {e}", path.display())))
}

fn write_csv<const NX: usize>(
    traj: &Trajectory<NX>,
    every: usize,
    path: &Path,
) -> Result<(), CliError> {
    let mut thin = Trajectory::new(traj.names);
    let n = traj.len();
    for i in (0..n).filter(|i| i % every == 0 || i + 1 == n) {
        thin.push(traj.t[i], traj.x[i]);
    }
    let mut buf = Vec::new();
    thin.write_csv(&mut buf)
        .map_err(|e| CliError::Failed(format!("cannot format CSV: {e}")))?;
    write_atomic(path, &buf)
        .map_err(|e| CliError::Failed(format!("cannot write `{}`: {e}", path.display())))
}

/// The time histories of Fig. 11 (m, s).
struct Fig11<'a> {
    t3: &'a [f64],
    t10: &'a [f64],
    three_z: &'a [f64],
    three_y: &'a [f64],
    ten_z: &'a [f64],
    ten_y: &'a [f64],
    z0: &'a [f64],
    zb1: &'a [f64],
    zb2: &'a [f64],
    /// Start of the bogie bounce panel (s): the last few periods, where
    /// the phase difference can be seen.
    bogie_from: f64,
    bogie_periods: usize,
}

/// At most ~8000 points of a history from `from` (s) on, in mm.
fn mm_points(t: &[f64], x: &[f64], from: f64) -> Vec<(f64, f64)> {
    let first = t.partition_point(|ti| *ti < from);
    let step = (t.len() - first).div_ceil(8000).max(1);
    t[first..]
        .iter()
        .zip(&x[first..])
        .step_by(step)
        .map(|(t, x)| (*t, 1e3 * x))
        .collect()
}

/// Fig. 11 as three figures: car body lateral and bounce of both models
/// over the whole run, and the bogie bounce of both over the last periods.
fn write_fig11(dir: &Path, f: &Fig11<'_>) -> Result<(), CliError> {
    let b = f.bogie_from;
    let bogie_title = format!("Bogie frame bounce, last {} periods", f.bogie_periods);
    let figures = [
        (
            "fig11_lateral",
            LinePlot::new("Car body lateral displacement", "time [s]", "y_c [mm]")
                .series(Series::line("3-DOF", mm_points(f.t3, f.three_y, 0.0)))
                .series(Series::line("10-DOF", mm_points(f.t10, f.ten_y, 0.0))),
        ),
        (
            "fig11_bounce",
            LinePlot::new("Car body bounce", "time [s]", "z_c [mm]")
                .series(Series::line("3-DOF", mm_points(f.t3, f.three_z, 0.0)))
                .series(Series::line("10-DOF", mm_points(f.t10, f.ten_z, 0.0))),
        ),
        (
            "fig11_bogie_bounce",
            LinePlot::new(bogie_title, "time [s]", "bounce [mm]")
                .series(Series::line("3-DOF input z0", mm_points(f.t3, f.z0, b)))
                .series(Series::line(
                    "10-DOF bogie 1 z_b1",
                    mm_points(f.t10, f.zb1, b),
                ))
                .series(Series::line(
                    "10-DOF bogie 2 z_b2",
                    mm_points(f.t10, f.zb2, b),
                )),
        ),
    ];
    for (stem, plot) in figures {
        plot.write(&dir.join(stem))
            .map_err(|e| CliError::Failed(e.to_string()))?;
    }
    Ok(())
}

/// A number of the report as the table prints it: scaled, with
/// `digits` decimals (or in exponent form where those would show only
/// zeros), `-` for `None` and for non-finite values (which the JSON
/// writes as `null`).
fn cell(x: Option<f64>, scale: f64, digits: usize) -> String {
    x.filter(|x| x.is_finite())
        .map(|x| {
            let y = x * scale;
            // Decayed amplitudes would print as 0.0000.
            if y != 0.0 && y.abs() < 10f64.powi(-(digits as i32)) {
                format!("{y:.2e}")
            } else {
                format!("{:.*}", digits, y)
            }
        })
        .unwrap_or_else(|| "-".to_owned())
}

/// The report as a table.
fn table(r: &CompareReport) -> String {
    let f = |x: f64, scale: f64, digits: usize| cell(Some(x), scale, digits);
    let e = &r.excitation;
    let (s3, s10) = (&r.three_dof, &r.ten_dof);
    let mut out = String::new();
    let lags: Vec<String> = e.phase_lags_rad.iter().map(|b| f(*b, 1.0, 4)).collect();
    out.push_str(&format!(
        "3-DOF vs 10-DOF at {} km/h ({} m/s), f = {} Hz, A0 = {} mm, preset `{}`\n",
        f(e.speed_kmh, 1.0, 1),
        cell(e.speed_mps, 1.0, 3),
        f(e.frequency_hz, 1.0, 4),
        f(e.amplitude_m, 1e3, 2),
        r.preset
    ));
    out.push_str(&format!(
        "wavelength L_r = v / f = {} m (the paper prints {} m); phase lags beta = [{}] rad\n",
        f(e.wavelength_m, 1.0, 3),
        f(e.paper_wavelength_m, 1.0, 2),
        lags.join(", ")
    ));
    if e.in_phase {
        out.push_str("both models driven IN PHASE (no wheelset lags) at this frequency\n");
    }
    out.push_str(&format!(
        "3-DOF bogie input: {} (amplitude {} mm)\n",
        e.bogie_input,
        f(e.three_dof_input_amplitude_m, 1e3, 3)
    ));
    let run = &r.run;
    out.push_str(&format!(
        "initial roll theta_c = 1e-4 rad in both; amplitudes: half peak-to-peak over the last {} periods \
         (t in [{}, {}] s); trend: / the {} periods before\n\n",
        run.steady_window_periods,
        f(run.steady_window_s[0], 1.0, 3),
        f(run.steady_window_s[1], 1.0, 3),
        run.steady_window_periods,
    ));
    out.push_str(&format!(
        "{:<30} {:>12} {:>8} {:>12} {:>8} {:>9}\n",
        "", "3-DOF", "trend", "10-DOF", "trend", "10/3"
    ));
    let ratios = &r.ten_over_three;
    let rows: [(&str, Measured, Measured, Option<f64>); 4] = [
        (
            "car body bounce z_c [mm]",
            s3.car_body_bounce_m,
            s10.car_body_bounce_m,
            ratios.car_body_bounce,
        ),
        (
            "car body lateral y_c [mm]",
            s3.car_body_lateral_m,
            s10.car_body_lateral_m,
            ratios.car_body_lateral,
        ),
        (
            "car body roll theta_c [mrad]",
            s3.car_body_roll_rad,
            s10.car_body_roll_rad,
            ratios.car_body_roll,
        ),
        (
            "mean air spring deflection [mm]",
            s3.mean_air_spring_deflection_m,
            s10.mean_air_spring_deflection_m,
            ratios.mean_air_spring_deflection,
        ),
    ];
    for (label, m3, m10, ratio) in rows {
        out.push_str(&format!(
            "{:<30} {:>12} {:>8} {:>12} {:>8} {:>9}\n",
            label,
            f(m3.amplitude, 1e3, 4),
            cell(m3.trend, 1.0, 3),
            f(m10.amplitude, 1e3, 4),
            cell(m10.trend, 1.0, 3),
            cell(ratio, 1.0, 3),
        ));
    }
    out.push_str(&format!(
        "{:<30} {:>12} {:>8} {:>12} {:>8}\n",
        "car body pitch phi_c [mrad]",
        "-",
        "",
        f(s10.car_body_pitch_rad.amplitude, 1e3, 4),
        cell(s10.car_body_pitch_rad.trend, 1.0, 3),
    ));
    for (label, m10) in [
        ("bogie 1 bounce [mm]", s10.bogie_1_bounce_m),
        ("bogie 2 bounce [mm]", s10.bogie_2_bounce_m),
    ] {
        out.push_str(&format!(
            "{:<30} {:>12} {:>8} {:>12} {:>8}\n",
            label,
            f(s3.bogie_bounce_m, 1e3, 4),
            "input",
            f(m10.amplitude, 1e3, 4),
            cell(m10.trend, 1.0, 3),
        ));
    }
    out.push_str(&format!(
        "{:<30} {:>12} {:>8} {:>12}   (track: wheelset 3 lags wheelset 1 by {} deg)\n\n",
        "bogie 2 lag behind 1 [deg]",
        "0",
        "",
        f(s10.bogie_2_lag_behind_bogie_1_deg, 1.0, 1),
        f(s10.track_lag_of_wheelset_3_deg, 1.0, 1),
    ));
    for (name, md) in [("3-DOF", &s3.modes), ("10-DOF", &s10.modes)] {
        out.push_str(&format!(
            "{name:<7} modes: car body bounce {} Hz, lower-centre sway {} Hz (x2 = {}), upper-centre sway {} Hz (x2 = {}); bounce / lower sway = {}\n",
            cell(md.car_body_bounce_hz, 1.0, 4),
            cell(md.lower_centre_sway_hz, 1.0, 4),
            cell(md.twice_lower_sway_hz, 1.0, 4),
            cell(md.upper_centre_sway_hz, 1.0, 4),
            cell(md.twice_upper_sway_hz, 1.0, 4),
            cell(md.bounce_over_lower_sway, 1.0, 4),
        ));
    }
    out
}
