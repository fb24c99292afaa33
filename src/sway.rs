//! Car body sway of the 3-DOF model (paper Secs. 3-4): the threshold
//! bogie frame bounce amplitude by three methods, numerical sweeps over
//! frequency or amplitude beside the multiple-scales curves, time
//! histories, and parameter studies of the threshold.
//!
//! The excitation is always the bogie frame bounce `z0 = A cos(2 pi f t)`
//! of the [`ThreeDof`] (input `z0`), `A` in m, `f` in Hz. The Floquet and
//! numerical searches themselves take any model and any family of
//! excitations of one period indexed by their amplitude;
//! [`crate::track_sway`] runs them on the 10-DOF over a sine track.
//!
//! # Threshold methods ([`threshold`])
//! - [`ThresholdMethod::Mms`]: the first-order multiple-scales threshold
//!   of `model_core::analysis::mms` (Eq. 39 generalized to any detuning),
//!   from the model's parameters ([`car_body_params`]) and the sway radius
//!   of its modal analysis ([`sway_mode`]). The exact one-mode projection
//!   by default, the paper's printed Eqs. 14/15 with
//!   [`Projection::Literal`]; the consistent detuning `sigma1 + sigma2` by
//!   default, the printed `sigma1 - sigma2` with [`Detuning::Literal`].
//!   Every run also lists the four readings side by side
//!   ([`MmsDetails::readings`]).
//! - [`ThresholdMethod::Floquet`]: the largest Floquet multiplier of the
//!   periodic response crosses 1 ([`model_core::analysis::threshold_amplitude`]:
//!   a scan over the amplitude range, then bisection). On the periodic
//!   response `theta_c = y_c = 0` the monodromy matrix splits into a
//!   bounce block `(z_c, z_c')` and a sway block; the block that leaves
//!   the unit circle is reported, and a bounce block first (the forced
//!   bounce itself loses stability, as it does near 26 mm for the `tuned`
//!   preset) is [`Outcome::BounceUnstable`], not a sway threshold.
//! - [`ThresholdMethod::Numerical`]: the zero crossing of the growth rate
//!   of the roll envelope in long RK4 runs ([`NumericalSettings`]). Each
//!   run starts at rest with a small sway along the mode shape,
//!   `theta_c = theta_s` (`initial_roll_rad`, default `1e-4` rad) and
//!   `y_c = rho theta_s`, and lasts `duration_s` (default 1200 s) with
//!   steps of `dt_s` (default 1 ms, shortened to a whole number of steps
//!   per period). The roll envelope is half the peak-to-peak `theta_c`
//!   over each window of two excitation periods (one sway period: the
//!   parametric resonance responds at `f / 2`); its growth rate is the
//!   least-squares slope of `ln` envelope against time over the windows
//!   after `fit_from_s` (default 700 s: the decaying partner of the sway
//!   exponent, rate about `-mu2`, has then fallen by `e^-11` for the
//!   `tuned` preset). A run whose envelope exceeds `cap_factor` times the
//!   initial roll is stopped there and counts as growing (its rate is
//!   fitted over the second half of the windows before the cap). Windows
//!   whose envelope has fallen below [`DECAYED_ROLL_FRACTION`] (`1e-9`)
//!   of the initial roll are not fitted: that sway has decayed, and the
//!   envelope of a roll near the rounding of the deflections stops
//!   falling without growing; a run without 3 windows left has no rate
//!   and does not grow. The amplitudes of a scan over the range are run
//!   first (in parallel); the bracket of the first sign change is then
//!   refined `refine_rounds` times with `refine_points` amplitudes inside
//!   it, and the threshold is the linear interpolation of the rate
//!   between the final bracket's ends.
//!
//! The invariant manifold `theta_c = y_c = 0` (no sway) would hide the
//! instability from a time integration: numerical runs always carry the
//! initial roll, and every output states it.
//!
//! # Sweeps ([`sweep`])
//! The steady amplitudes at a sequence of frequencies or amplitudes, up
//! and/or down; within a direction each point starts from the final
//! state of the previous one, so jumps and hysteresis show. A point whose
//! sway has fallen below the initial perturbation (`|theta_c| <= theta_s`
//! and `|y_c| <= |rho| theta_s`) is re-seeded with it before it is run:
//! the perturbation stands for the imperfections that are always present.

use std::f64::consts::PI;

use model_core::analysis::{
    floquet, mms_steady_states, mms_threshold, modal_analysis, static_equilibrium, steady_response,
    threshold_amplitude, AnalysisError, CarBodyParams, CoupledExistence, Detuning,
    EquilibriumOptions, LabelRule, MmsCoefficients, MmsSteadyState, ModalOptions, Motion,
    PeriodicForcing, Probe, Projection, RailwayNames, SteadyOptions, SwayKind, SwayShape,
    SweepDirection, Threshold, ThresholdOptions,
};
use model_core::integrate::rk4_step_inplace;
use model_core::nalgebra::{DMatrix, SMatrix, SVector};
use model_core::{Excitation, Harmonic, InputSample, Model, ParamError, Roles};
use rayon::prelude::*;
use serde::Serialize;
use serde_json::{json, Value};

use crate::figures::{LinePlot, Series, SeriesStyle};
use crate::format::sig;
use crate::models::{ThreeDof, ThreeDofParams};
use crate::presets::{self, PresetError};

/// State indices of [`ThreeDof`], as generated from its declaration.
const Z_C: usize = ThreeDof::Z_C;
const Y_C: usize = ThreeDof::Y_C;
const THETA_C: usize = ThreeDof::THETA_C;
const Y_C_DOT: usize = ThreeDof::Y_C_DOT;
const THETA_C_DOT: usize = ThreeDof::THETA_C_DOT;

/// Largest initial roll (rad) a numerical run accepts: the perturbation
/// must stay in the linear range of the sway.
pub const MAX_INITIAL_ROLL_RAD: f64 = 1e-2;

/// A numerical run's roll envelope below this fraction of the initial
/// roll is not fitted: the sway has decayed. Far below it the roll is
/// lost in the rounding of the air spring deflections
/// `z_c +/- b theta_c - z_b` (their last bit, about `1e-16` of the
/// vertical deflection, is about `1e-18` rad of roll at a centimetre of
/// bounce), the roll stiffness of the springs vanishes from the computed
/// forces and the envelope stops falling at that level.
pub const DECAYED_ROLL_FRACTION: f64 = 1e-9;

/// A sway computation could not be done.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SwayError {
    /// A setting is out of range.
    #[error("invalid setting `{name}` = {value}: {reason}")]
    InvalidSetting {
        /// Setting name, as the command line spells it.
        name: &'static str,
        /// The rejected value.
        value: f64,
        /// Why it is rejected.
        reason: String,
    },
    /// The model has no sway mode of the kind asked for.
    #[error("no {kind} sway mode in the modal analysis{detail}")]
    NoSwayMode {
        /// `lower-centre` or `upper-centre`.
        kind: &'static str,
        /// Further detail (starts with `: ` when not empty).
        detail: String,
    },
    /// A parameter name or value was rejected.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// A preset could not be built or re-tuned.
    #[error(transparent)]
    Preset(#[from] PresetError),
    /// An analysis failed.
    #[error(transparent)]
    Analysis(#[from] AnalysisError),
    /// The method does not apply to the model.
    #[error("{reason}")]
    MethodNotApplicable {
        /// The method, as the command line spells it.
        method: &'static str,
        /// Why, and which methods apply.
        reason: String,
    },
}

impl SwayError {
    /// True when the error is caused by the input (a setting, a parameter
    /// name or value), not by the computation.
    pub fn is_bad_input(&self) -> bool {
        match self {
            Self::InvalidSetting { .. } | Self::Param(_) | Self::MethodNotApplicable { .. } => true,
            Self::Preset(e) => matches!(e, PresetError::Unknown { .. }),
            Self::Analysis(e) => matches!(
                e,
                AnalysisError::InvalidSetting { .. } | AnalysisError::UnknownDof { .. }
            ),
            Self::NoSwayMode { .. } => false,
        }
    }
}

fn invalid(name: &'static str, value: f64, reason: impl Into<String>) -> SwayError {
    SwayError::InvalidSetting {
        name,
        value,
        reason: reason.into(),
    }
}

fn check_positive(name: &'static str, v: f64) -> Result<f64, SwayError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(invalid(name, v, "must be finite and positive"))
    }
}

fn check_non_negative(name: &'static str, v: f64) -> Result<f64, SwayError> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(invalid(name, v, "must be finite and not negative"))
    }
}

/// `lower-centre` or `upper-centre`.
pub fn kind_name(kind: SwayKind) -> &'static str {
    match kind {
        SwayKind::LowerCentre => "lower-centre",
        SwayKind::UpperCentre => "upper-centre",
    }
}

/// `exact` or `literal`.
pub fn projection_name(p: Projection) -> &'static str {
    match p {
        Projection::Literal => "literal",
        _ => "exact",
    }
}

/// `consistent` or `literal`.
pub fn detuning_name(d: Detuning) -> &'static str {
    match d {
        Detuning::Literal => "literal",
        _ => "consistent",
    }
}

/// `up` or `down`.
pub fn direction_name(d: SweepDirection) -> &'static str {
    match d {
        SweepDirection::Up => "up",
        SweepDirection::Down => "down",
    }
}

// ---------------------------------------------------------------------------
// Parameters and the sway mode
// ---------------------------------------------------------------------------

/// The parameters of the multiple-scales analysis of a [`ThreeDof`]: the
/// same quantities, the same SI units (Eq. 13).
pub fn car_body_params(p: &ThreeDofParams) -> CarBodyParams {
    CarBodyParams {
        m_c: p.m_c,
        j_cx: p.j_cx,
        h: p.h,
        b: p.b,
        k_z: p.k_z,
        a: p.a,
        c_z: p.c_z,
        k_y: p.k_y,
        c_y: p.c_y,
        k_arb: p.k_arb,
        g: p.g,
    }
}

/// A sway mode of a linearized model about its rest state, with the car
/// body bounce frequency beside it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SwayMode {
    /// Lower-centre (`rho > 0`) or upper-centre (`rho < 0`) sway.
    pub kind: SwayKind,
    /// Sway radius `rho = y_c / theta_c` of the undamped mode shape (m/rad).
    pub rho_m: f64,
    /// Undamped natural frequency of the sway mode (Hz).
    pub frequency_hz: f64,
    /// Undamped natural frequency of the bounce mode (Hz).
    pub bounce_frequency_hz: f64,
}

impl SwayMode {
    /// The shape for [`MmsCoefficients::new`].
    pub fn shape(&self) -> SwayShape {
        SwayShape {
            kind: self.kind,
            rho_m: self.rho_m,
        }
    }

    /// `2 f_sway` (Hz): the excitation frequency of the principal
    /// parametric resonance of this sway.
    pub fn resonance_hz(&self) -> f64 {
        2.0 * self.frequency_hz
    }
}

/// The sway mode of `kind` from the modal analysis of `model` (any model
/// with the car body DOFs `z_c`, `y_c` and `theta_c`) about its rest
/// state (the static equilibrium: deflections are measured from it).
///
/// Bounce is the mode with the largest kinetic-energy share of `z_c`;
/// among the other modes whose car body sway radius `y_c / theta_c` has
/// the sign of `kind`, the one with the largest share of `y_c` plus
/// `theta_c`.
///
/// # Errors
/// [`SwayError::Analysis`] when the modal analysis fails,
/// [`SwayError::NoSwayMode`] when no mode of that kind exists.
pub fn sway_mode<M, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
    kind: SwayKind,
) -> Result<SwayMode, SwayError>
where
    M: Model<NQ, NX, NU>,
{
    let modal = modal_analysis(
        model,
        &model.rest_state(),
        &InputSample::zero(),
        &ModalOptions::default(),
    )?;
    let missing = |detail: &str| SwayError::NoSwayMode {
        kind: kind_name(kind),
        detail: detail.to_owned(),
    };
    let roles = roles_of::<M, NQ, NX, NU>();
    let (Some(iz), Some(iy), Some(it)) = (roles.bounce, roles.lateral, roles.roll) else {
        return Err(missing(
            ": the model declares no bounce, lateral and roll roles (`roles { bounce: .., lateral: .., roll: .. }`)",
        ));
    };
    let bounce = modal
        .modes
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.energy_share[iz].total_cmp(&b.1.energy_share[iz]))
        .ok_or_else(|| missing(": no modes"))?;
    let share = |m: &model_core::analysis::Mode| m.energy_share[iy] + m.energy_share[it];
    let sway = modal
        .modes
        .iter()
        .enumerate()
        .filter(|(i, m)| *i != bounce.0 && m.sway.as_ref().is_some_and(|s| s.kind == kind))
        .max_by(|a, b| share(a.1).total_cmp(&share(b.1)))
        .ok_or_else(|| missing(""))?;
    let rho_m = sway
        .1
        .sway
        .as_ref()
        .map(|s| s.rho_m)
        .ok_or_else(|| missing(""))?;
    Ok(SwayMode {
        kind,
        rho_m,
        frequency_hz: sway.1.frequency_hz,
        bounce_frequency_hz: bounce.1.frequency_hz,
    })
}

/// The roles of a model's DOFs, as its declaration gives them
/// (`roles { .. }`); none for a model that declares none.
pub fn roles_of<M, const NQ: usize, const NX: usize, const NU: usize>() -> Roles
where
    M: Model<NQ, NX, NU>,
{
    M::ROLES
}

/// The coefficients of Eq. 16 for `model` and its sway mode `sway`.
///
/// # Errors
/// Those of [`MmsCoefficients::new`] (e.g. a projected sway stiffness
/// that is not positive under the literal projection).
pub fn mms_coefficients(
    model: &ThreeDof,
    sway: &SwayMode,
    projection: Projection,
) -> Result<MmsCoefficients, SwayError> {
    Ok(MmsCoefficients::new(
        &car_body_params(&model.params),
        sway.shape(),
        projection,
    )?)
}

/// The rest state with a sway of roll `roll` (rad) along the mode shape:
/// `theta_c = roll`, `y_c = rho roll`, rates zero.
pub fn seeded_state(sway: &SwayMode, roll: f64) -> SVector<f64, 6> {
    let mut x = SVector::zeros();
    x[THETA_C] = roll;
    x[Y_C] = sway.rho_m * roll;
    x
}

/// [`seeded_state`] for any model with the car body DOFs `y_c` and
/// `theta_c`: its rest state with `theta_c = roll` (rad) and
/// `y_c = rho roll`, the other coordinates and rates at rest.
///
/// # Errors
/// [`SwayError::NoSwayMode`] when the model lacks `y_c` or `theta_c`.
pub fn seeded_rest_state<M, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
    sway: &SwayMode,
    roll: f64,
) -> Result<SVector<f64, NX>, SwayError>
where
    M: Model<NQ, NX, NU>,
{
    let Some((iy, it)) = roles_of::<M, NQ, NX, NU>().sway_pair() else {
        return Err(SwayError::NoSwayMode {
            kind: kind_name(sway.kind),
            detail: ": the model declares no lateral and roll roles".into(),
        });
    };
    let mut x = model.rest_state();
    x[it] = roll;
    x[iy] = sway.rho_m * roll;
    Ok(x)
}

/// The static equilibrium of `model` at zero input, searched from the
/// zero state: the state about which the modal, frequency-response and
/// Floquet analyses linearise or start.
///
/// # Errors
/// [`AnalysisError`] when the static equilibrium is not found.
pub fn zero_input_equilibrium<M, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
) -> Result<SVector<f64, NX>, AnalysisError>
where
    M: Model<NQ, NX, NU>,
{
    let eq = static_equilibrium(
        model,
        &SVector::zeros(),
        &SVector::zeros(),
        &EquilibriumOptions::default(),
    )?;
    Ok(eq.x)
}

/// The static equilibrium of `model` at zero input with `theta_c` (when
/// the model has a car body roll DOF) raised by `roll` (rad): the initial
/// guess of the Floquet analyses. `theta_c = y_c = 0` is invariant; the
/// roll lets a guess off it show a sway that grows.
///
/// # Errors
/// [`SwayError::Analysis`] when the static equilibrium is not found.
pub fn rolled_equilibrium<M, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
    roll: f64,
) -> Result<SVector<f64, NX>, SwayError>
where
    M: Model<NQ, NX, NU>,
{
    let mut x = zero_input_equilibrium(model)?;
    if let Some(i) = roles_of::<M, NQ, NX, NU>().roll {
        x[i] += roll;
    }
    Ok(x)
}

// ---------------------------------------------------------------------------
// Thresholds
// ---------------------------------------------------------------------------

/// How the threshold is computed (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum ThresholdMethod {
    /// First-order multiple scales.
    Mms,
    /// Floquet multipliers of the periodic response.
    Floquet,
    /// Growth of the roll envelope in long RK4 runs.
    Numerical,
}

impl ThresholdMethod {
    /// `mms`, `floquet` or `numerical`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Mms => "mms",
            Self::Floquet => "floquet",
            Self::Numerical => "numerical",
        }
    }
}

/// What a threshold search found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum Outcome {
    /// A threshold.
    Found,
    /// The response stays stable (the sway decays) up to the largest
    /// amplitude searched.
    StableUpToMax,
    /// Already unstable at the smallest amplitude searched.
    UnstableAtMin,
    /// The forced response itself escapes before any sway instability.
    ResponseEscapes,
    /// No quadratic coupling (`a = 0`): the sway is never excited (MMS).
    NoCoupling,
    /// The forced bounce response itself loses stability (a bounce
    /// multiplier leaves the unit circle, the sway's stay inside) before
    /// the sway does (floquet): no sway threshold below that amplitude.
    BounceUnstable,
}

impl Outcome {
    /// The kebab-case name used in the JSON and CSV outputs.
    pub fn name(self) -> &'static str {
        match self {
            Self::Found => "found",
            Self::StableUpToMax => "stable-up-to-max",
            Self::UnstableAtMin => "unstable-at-min",
            Self::ResponseEscapes => "response-escapes",
            Self::NoCoupling => "no-coupling",
            Self::BounceUnstable => "bounce-unstable",
        }
    }
}

/// Settings of the numerical threshold (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct NumericalSettings {
    /// Largest RK4 step (s), default `1e-3`.
    pub dt_s: f64,
    /// Length of each run (s), default 1200.
    pub duration_s: f64,
    /// Start of the fitted windows (s), default 700.
    pub fit_from_s: f64,
    /// Amplitudes of the first scan over the range, ends included
    /// (default 9, at least 2).
    pub scan_points: usize,
    /// Refinements of the bracket (default 2).
    pub refine_rounds: usize,
    /// Amplitudes inside the bracket per refinement (default 4, at least 1).
    pub refine_points: usize,
    /// A run stops as growing when its roll envelope exceeds this times the
    /// initial roll (default 10).
    pub cap_factor: f64,
}

impl Default for NumericalSettings {
    fn default() -> Self {
        Self {
            dt_s: 1e-3,
            duration_s: 1200.0,
            fit_from_s: 700.0,
            scan_points: 9,
            refine_rounds: 2,
            refine_points: 4,
            cap_factor: 10.0,
        }
    }
}

impl NumericalSettings {
    fn validate(&self) -> Result<(), SwayError> {
        check_positive("--dt-s", self.dt_s)?;
        check_positive("--duration-s", self.duration_s)?;
        check_non_negative("--fit-from-s", self.fit_from_s)?;
        if self.fit_from_s >= self.duration_s {
            return Err(invalid(
                "--fit-from-s",
                self.fit_from_s,
                format!("must be below `--duration-s` ({})", self.duration_s),
            ));
        }
        if self.scan_points < 2 {
            return Err(invalid(
                "--scan-points",
                self.scan_points as f64,
                "must be at least 2",
            ));
        }
        if self.refine_points == 0 {
            return Err(invalid("--refine-points", 0.0, "must be at least 1"));
        }
        if !(self.cap_factor.is_finite() && self.cap_factor > 1.0) {
            return Err(invalid("cap_factor", self.cap_factor, "must be above 1"));
        }
        Ok(())
    }
}

/// What to compute: one threshold at one frequency.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThresholdRequest {
    /// The method.
    pub method: ThresholdMethod,
    /// Excitation frequency `f` (Hz).
    pub frequency_hz: f64,
    /// The sway mode (MMS projection; the numerical runs' initial shape).
    pub sway: SwayKind,
    /// Smallest amplitude searched (m; floquet, numerical).
    pub amplitude_min_m: f64,
    /// Largest amplitude searched (m; floquet, numerical).
    pub amplitude_max_m: f64,
    /// Initial roll (rad): the shooting's start (floquet), the
    /// perturbation whose growth is measured (numerical).
    pub initial_roll_rad: f64,
    /// The MMS projection.
    pub projection: Projection,
    /// The MMS detuning.
    pub detuning: Detuning,
    /// Floquet settings.
    pub floquet: ThresholdOptions,
    /// Numerical settings.
    pub numerical: NumericalSettings,
}

impl ThresholdRequest {
    /// Method `method` at `frequency_hz` (Hz) with the defaults: lower-centre
    /// sway, amplitudes 0 to 0.05 m, initial roll `1e-4` rad, exact
    /// projection, consistent detuning, default Floquet and numerical
    /// settings.
    pub fn new(method: ThresholdMethod, frequency_hz: f64) -> Self {
        Self {
            method,
            frequency_hz,
            sway: SwayKind::LowerCentre,
            amplitude_min_m: 0.0,
            amplitude_max_m: 0.05,
            initial_roll_rad: 1e-4,
            projection: Projection::Exact,
            detuning: Detuning::Consistent,
            floquet: ThresholdOptions::default(),
            numerical: NumericalSettings::default(),
        }
    }

    pub(crate) fn validate(&self) -> Result<(), SwayError> {
        check_positive("--frequency-hz", self.frequency_hz)?;
        check_non_negative("--amplitude-min-m", self.amplitude_min_m)?;
        check_positive("--amplitude-max-m", self.amplitude_max_m)?;
        if self.amplitude_max_m <= self.amplitude_min_m {
            return Err(invalid(
                "--amplitude-max-m",
                self.amplitude_max_m,
                format!(
                    "must be above `--amplitude-min-m` ({})",
                    self.amplitude_min_m
                ),
            ));
        }
        if !self.initial_roll_rad.is_finite() {
            return Err(invalid(
                "--initial-roll-rad",
                self.initial_roll_rad,
                "must be finite",
            ));
        }
        match self.method {
            ThresholdMethod::Numerical => {
                check_initial_roll(self.initial_roll_rad)?;
                self.numerical.validate()?;
            }
            ThresholdMethod::Floquet => {
                if self.floquet.floquet.steps_per_period == 0 {
                    return Err(invalid("--steps-per-period", 0.0, "must be at least 1"));
                }
                if self.floquet.scan_points < 2 {
                    return Err(invalid(
                        "--scan-points",
                        self.floquet.scan_points as f64,
                        "must be at least 2",
                    ));
                }
                check_positive("--relative-tolerance", self.floquet.relative_tolerance)?;
            }
            ThresholdMethod::Mms => {}
        }
        Ok(())
    }
}

fn check_initial_roll(roll: f64) -> Result<(), SwayError> {
    if roll.is_finite() && roll != 0.0 && roll.abs() <= MAX_INITIAL_ROLL_RAD {
        Ok(())
    } else {
        Err(invalid(
            "--initial-roll-rad",
            roll,
            format!(
                "numerical runs need a non-zero initial roll of at most {MAX_INITIAL_ROLL_RAD} rad \
                 in magnitude (theta_c = y_c = 0 is invariant: without it the sway never grows)"
            ),
        ))
    }
}

/// One reading of the MMS threshold.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MmsReading {
    /// `exact` or `literal`.
    pub projection: &'static str,
    /// `consistent` or `literal`.
    pub detuning: &'static str,
    /// The threshold (m), `None` when there is none or the reading fails.
    pub threshold_amplitude_m: Option<f64>,
    /// Why there is none.
    pub reason: Option<String>,
}

/// Details of an MMS threshold.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MmsDetails {
    /// `exact` or `literal`.
    pub projection: &'static str,
    /// `consistent` or `literal`.
    pub detuning: &'static str,
    /// The threshold forcing `F_c = A_c w^2` (m/s^2).
    pub threshold_forcing_m_s2: Option<f64>,
    /// The saturated relative bounce amplitude of the coupled branch (m).
    pub saturated_relative_bounce_m: Option<f64>,
    /// The fold of a subcritical onset (m): the sway, once excited,
    /// persists down to it; `None` when supercritical.
    pub fold_amplitude_m: Option<f64>,
    /// `sigma1 = w - w1` (rad/s).
    pub sigma1_rad_s: f64,
    /// `sigma2 = w1 - 2 w2` (rad/s).
    pub sigma2_rad_s: f64,
    /// The detuning `S` used (rad/s).
    pub detuning_sum_rad_s: f64,
    /// The coefficients of Eq. 16 (physical units).
    pub coefficients: MmsCoefficients,
    /// All four readings (exact/literal projection x consistent/literal detuning).
    pub readings: Vec<MmsReading>,
}

/// Details of a Floquet threshold.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FloquetDetails {
    /// Largest `|multiplier|` at the largest stable amplitude.
    pub max_multiplier_below: Option<f64>,
    /// The same at the smallest unstable amplitude.
    pub max_multiplier_above: Option<f64>,
    /// Where the forced response escaped (m).
    pub escape_amplitude_m: Option<f64>,
    /// The largest stable amplitude below an escape (m).
    pub last_stable_amplitude_m: Option<f64>,
    /// Floquet analyses performed (the two that classify the instability
    /// included).
    pub evaluations: Option<usize>,
    /// Which block of the monodromy matrix leaves the unit circle at the
    /// smallest unstable amplitude: `sway` (`y_c, theta_c` and rates) or
    /// `bounce` (`z_c, z_c'`). On the periodic response `theta_c = y_c = 0`
    /// the two blocks are uncoupled.
    pub unstable_block: Option<&'static str>,
    /// Largest `|multiplier|` of the sway block at the largest stable and
    /// the smallest unstable amplitude.
    pub sway_multipliers: Option<[f64; 2]>,
    /// Largest `|multiplier|` of the bounce block at the same two amplitudes.
    pub bounce_multipliers: Option<[f64; 2]>,
    /// Settings used.
    pub steps_per_period: usize,
    /// `h |lambda|max` limit of the step.
    pub max_h_lambda: f64,
    /// Shooting tolerance.
    pub shooting_tolerance: f64,
    /// Scan points.
    pub scan_points: usize,
    /// Bisection tolerance (relative).
    pub relative_tolerance: f64,
}

/// One numerical run of [`ThresholdMethod::Numerical`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GrowthSample {
    /// Excitation amplitude (m).
    pub amplitude_m: f64,
    /// Growth rate of the roll envelope (1/s); `None` when it cannot be
    /// fitted (an escape, or fewer than 3 windows, not counting those
    /// where the envelope has decayed below [`DECAYED_ROLL_FRACTION`] of
    /// the initial roll).
    pub growth_rate_per_s: Option<f64>,
    /// True when the sway grows: a positive rate, or the envelope reached
    /// the cap.
    pub grows: bool,
    /// Time the envelope reached the cap (s), if it did.
    pub cap_reached_s: Option<f64>,
    /// Roll envelope of the last window (rad).
    pub final_roll_rad: f64,
    /// Time integrated (s).
    pub t_end_s: f64,
    /// Why the run escaped (non-finite state), if it did.
    pub escaped: Option<String>,
}

/// Details of a numerical threshold.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NumericalDetails {
    /// The settings.
    pub settings: NumericalSettings,
    /// Initial roll (rad), along the sway mode (`y_c = rho theta_c`).
    pub initial_roll_rad: f64,
    /// Every run, by increasing amplitude.
    pub samples: Vec<GrowthSample>,
    /// `linear` (the rate between the bracket's ends) or `midpoint` (an end
    /// without a fitted rate).
    pub interpolation: Option<&'static str>,
    /// Where the forced response escaped (m).
    pub escape_amplitude_m: Option<f64>,
    /// The largest amplitude whose sway decayed below an escape (m).
    pub last_stable_amplitude_m: Option<f64>,
}

/// Method-specific details of a threshold.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum ThresholdDetails {
    /// MMS.
    Mms(MmsDetails),
    /// Floquet.
    Floquet(FloquetDetails),
    /// Numerical.
    Numerical(NumericalDetails),
}

/// The threshold at one frequency, whatever the method.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ThresholdReport {
    /// The method.
    pub method: ThresholdMethod,
    /// Excitation frequency (Hz).
    pub frequency_hz: f64,
    /// The threshold bogie frame bounce amplitude (m), `None` when there is
    /// none (see `reason`).
    pub threshold_amplitude_m: Option<f64>,
    /// What the search found.
    pub outcome: Outcome,
    /// Why there is no threshold.
    pub reason: Option<String>,
    /// `[largest stable, smallest unstable]` amplitude (m) of the final
    /// bracket (floquet, numerical).
    pub bracket_m: Option<[f64; 2]>,
    /// The sway mode.
    pub sway: SwayMode,
    /// Method-specific details.
    pub details: ThresholdDetails,
}

/// The threshold of `model` by `request.method` (module docs).
///
/// # Errors
/// [`SwayError::InvalidSetting`] for invalid settings; the errors of the
/// modal analysis, [`MmsCoefficients::new`] and the Floquet analysis that
/// do not mean an escaping response.
pub fn threshold(
    model: &ThreeDof,
    request: &ThresholdRequest,
) -> Result<ThresholdReport, SwayError> {
    request.validate()?;
    let sway = sway_mode(model, request.sway)?;
    let f = request.frequency_hz;
    let family = move |a: f64| Harmonic::from_hz(a, f);
    match request.method {
        ThresholdMethod::Mms => mms_method(model, request, sway),
        ThresholdMethod::Floquet => floquet_search(model, family, 1.0 / f, request, sway),
        ThresholdMethod::Numerical => numerical_search(model, family, 1.0 / f, request, sway),
    }
}

/// The Floquet or numerical threshold of any model under
/// `u = A cos(2 pi f t)` on its input `input` (the others at rest), `A`
/// in that input's unit. The sway mode is the model's (by its roles); a
/// model without bounce, lateral and roll roles reports no sway mode
/// (`NaN` fields, `null` in JSON) and its instability is not classified
/// by blocks.
///
/// # Errors
/// As [`threshold`]; [`SwayError::InvalidSetting`] for method `mms`.
pub fn generic_threshold<M, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
    input: usize,
    request: &ThresholdRequest,
) -> Result<ThresholdReport, SwayError>
where
    M: Model<NQ, NX, NU>,
{
    request.validate()?;
    let sway = match sway_mode(model, request.sway) {
        Ok(s) => s,
        Err(SwayError::NoSwayMode { .. }) => SwayMode {
            kind: request.sway,
            rho_m: f64::NAN,
            frequency_hz: f64::NAN,
            bounce_frequency_hz: f64::NAN,
        },
        Err(e) => return Err(e),
    };
    let f = request.frequency_hz;
    let family = move |a: f64| Harmonic::from_hz(a, f).on_input::<NU>(input);
    match request.method {
        ThresholdMethod::Floquet => floquet_search(model, family, 1.0 / f, request, sway),
        ThresholdMethod::Numerical => numerical_search(model, family, 1.0 / f, request, sway),
        ThresholdMethod::Mms => Err(invalid(
            "method",
            f64::NAN,
            "mms is the 3-DOF car body's theory; use floquet or numerical",
        )),
    }
}

/// The threshold JSON of [`generic_threshold`] (the contract of
/// `carbody threshold`).
///
/// # Errors
/// [`SwayError::Param`] (not expected).
pub fn generic_threshold_json<M, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
    preset: &str,
    input: usize,
    request: &ThresholdRequest,
    report: &ThresholdReport,
) -> Result<Value, SwayError>
where
    M: Model<NQ, NX, NU>,
{
    let name = M::INPUT_NAMES.get(input).copied().unwrap_or("?");
    let head = ThresholdHead {
        model: M::NAME,
        preset,
        params: params_json(model)?,
        excitation: json!({"input": name, "form": format!("{name} = A cos(2 pi f t)")}),
        extra: Vec::new(),
    };
    Ok(threshold_json_of(head, request, report))
}

fn mms_method(
    model: &ThreeDof,
    r: &ThresholdRequest,
    sway: SwayMode,
) -> Result<ThresholdReport, SwayError> {
    let omega = 2.0 * PI * r.frequency_hz;
    let c = mms_coefficients(model, &sway, r.projection)?;
    let t = mms_threshold(&c, omega, r.detuning)?;
    let mut readings = Vec::with_capacity(4);
    for projection in [Projection::Exact, Projection::Literal] {
        for detuning in [Detuning::Consistent, Detuning::Literal] {
            let (a, reason) = match mms_coefficients(model, &sway, projection)
                .and_then(|c| Ok(mms_threshold(&c, omega, detuning)?))
            {
                Ok(Some(t)) => (Some(t.a0), None),
                Ok(None) => (None, Some("no quadratic coupling (a = 0)".to_owned())),
                Err(e) => (None, Some(e.to_string())),
            };
            readings.push(MmsReading {
                projection: projection_name(projection),
                detuning: detuning_name(detuning),
                threshold_amplitude_m: a,
                reason,
            });
        }
    }
    let sigma1 = omega - c.omega1();
    let details = MmsDetails {
        projection: projection_name(r.projection),
        detuning: detuning_name(r.detuning),
        threshold_forcing_m_s2: t.map(|t| t.forcing),
        saturated_relative_bounce_m: t.map(|t| t.saturated_a1),
        fold_amplitude_m: t.and_then(|t| t.fold.map(|f| f.a0)),
        sigma1_rad_s: sigma1,
        sigma2_rad_s: c.internal_detuning(),
        detuning_sum_rad_s: c.detuning_sum(omega, r.detuning),
        coefficients: c,
        readings,
    };
    let (threshold, outcome, reason) = match t {
        Some(t) => (Some(t.a0), Outcome::Found, None),
        None => (
            None,
            Outcome::NoCoupling,
            Some("no quadratic coupling (a = 0): the multiple-scales sway is never excited".into()),
        ),
    };
    Ok(ThresholdReport {
        method: ThresholdMethod::Mms,
        frequency_hz: r.frequency_hz,
        threshold_amplitude_m: threshold,
        outcome,
        reason,
        bracket_m: None,
        sway,
        details: ThresholdDetails::Mms(details),
    })
}

/// Largest multiplier moduli of the bounce and sway blocks.
#[derive(Debug, Clone, Copy)]
struct BlockModuli {
    bounce: f64,
    sway: f64,
}

/// True for the states of the sway block of a model: its lateral, roll
/// and yaw DOFs (by [`RailwayNames`]) and their rates. The rest (bounce,
/// pitch, longitudinal DOFs, their rates and any internal state) is the
/// bounce block: `(z_c, z_c')` for the 3-DOF, the vertical motions of the
/// car body and bogies for the 10-DOF.
fn sway_states<M, const NQ: usize, const NX: usize, const NU: usize>() -> [bool; NX]
where
    M: Model<NQ, NX, NU>,
{
    let roles = M::ROLES;
    // The declared lateral, roll and yaw roles, and the other bodies'
    // lateral, roll and yaw DOFs of the railway naming (a bogie's `y_b1`
    // sways with the car body).
    let swaying = |dof: usize| {
        [roles.lateral, roles.roll, roles.yaw].contains(&Some(dof))
            || RailwayNames
                .role(M::DOF_NAMES[dof])
                .is_some_and(|r| matches!(r.motion, Motion::Lateral | Motion::Roll | Motion::Yaw))
    };
    core::array::from_fn(|i| {
        let dof = if i < NQ { i } else { i.wrapping_sub(NQ) };
        dof < NQ && i < 2 * NQ && swaying(dof)
    })
}

/// The block moduli of a monodromy matrix on the invariant manifold of no
/// sway ([`sway_states`]): there the coupling blocks are proportional to
/// the sway (the roll moment of the air springs `a (d_r^2 - d_l^2)` to
/// `theta_c`) and vanish.
fn block_moduli<M, const NQ: usize, const NX: usize, const NU: usize>(
    m: &SMatrix<f64, NX, NX>,
) -> BlockModuli
where
    M: Model<NQ, NX, NU>,
{
    let sway = sway_states::<M, NQ, NX, NU>();
    let largest = |keep: bool| {
        let idx: Vec<usize> = (0..NX).filter(|&i| sway[i] == keep).collect();
        if idx.is_empty() {
            return 0.0;
        }
        let block = DMatrix::from_fn(idx.len(), idx.len(), |i, j| m[(idx[i], idx[j])]);
        block
            .complex_eigenvalues()
            .iter()
            .map(|c| c.norm())
            .fold(0.0f64, f64::max)
    };
    BlockModuli {
        bounce: largest(false),
        sway: largest(true),
    }
}

/// Which block loses stability between `lower` (stable) and `upper`
/// (unstable) under `family`: the periodic orbit is found again at
/// `lower` from `guess` and at `upper` from it. `None` when either
/// shooting escapes.
#[allow(clippy::too_many_arguments)]
fn classify_instability<M, E, F, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
    family: &F,
    period: f64,
    lower: f64,
    upper: f64,
    guess: &SVector<f64, NX>,
    options: &model_core::analysis::FloquetOptions,
) -> Result<Option<(BlockModuli, BlockModuli)>, SwayError>
where
    M: Model<NQ, NX, NU>,
    E: Excitation<NU>,
    F: Fn(f64) -> E,
{
    let run = |a: f64, g: &SVector<f64, NX>| match floquet(model, &family(a), period, g, options) {
        Ok(fl) => Ok(Some(fl)),
        Err(e) if e.is_escape() => Ok(None),
        Err(e) => Err(SwayError::from(e)),
    };
    let Some(lo) = run(lower, guess)? else {
        return Ok(None);
    };
    let Some(hi) = run(upper, &lo.orbit.x0)? else {
        return Ok(None);
    };
    Ok(Some((
        block_moduli::<M, NQ, NX, NU>(&lo.orbit.monodromy),
        block_moduli::<M, NQ, NX, NU>(&hi.orbit.monodromy),
    )))
}

/// The Floquet threshold (module docs) of `model` under the excitations
/// `family(A)` of period `period` (s), from [`rolled_equilibrium`] with
/// `r.initial_roll_rad`, over `r`'s amplitude range; the report carries
/// `r.frequency_hz` and `sway`.
pub(crate) fn floquet_search<M, E, F, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
    family: F,
    period: f64,
    r: &ThresholdRequest,
    sway: SwayMode,
) -> Result<ThresholdReport, SwayError>
where
    M: Model<NQ, NX, NU>,
    E: Excitation<NU>,
    F: Fn(f64) -> E,
{
    let guess = rolled_equilibrium(model, r.initial_roll_rad)?;
    let t = threshold_amplitude(
        model,
        &family,
        period,
        &guess,
        r.amplitude_min_m,
        r.amplitude_max_m,
        &r.floquet,
    )?;
    let o = &r.floquet;
    let mut d = FloquetDetails {
        max_multiplier_below: None,
        max_multiplier_above: None,
        escape_amplitude_m: None,
        last_stable_amplitude_m: None,
        evaluations: None,
        unstable_block: None,
        sway_multipliers: None,
        bounce_multipliers: None,
        steps_per_period: o.floquet.steps_per_period,
        max_h_lambda: o.floquet.max_h_lambda,
        shooting_tolerance: o.floquet.tolerance,
        scan_points: o.scan_points,
        relative_tolerance: o.relative_tolerance,
    };
    let (threshold, outcome, reason, bracket) = match t {
        Threshold::Found {
            amplitude,
            lower,
            upper,
            max_modulus_lower,
            max_modulus_upper,
            evaluations,
        } => {
            d.max_multiplier_below = Some(max_modulus_lower);
            d.max_multiplier_above = Some(max_modulus_upper);
            d.evaluations = Some(evaluations);
            // A model without sway states has no blocks to tell apart.
            let classified = if sway_states::<M, NQ, NX, NU>().contains(&true) {
                classify_instability(model, &family, period, lower, upper, &guess, &o.floquet)?
            } else {
                None
            };
            match classified {
                Some((below, above)) => {
                    d.evaluations = Some(evaluations + 2);
                    d.sway_multipliers = Some([below.sway, above.sway]);
                    d.bounce_multipliers = Some([below.bounce, above.bounce]);
                    if above.sway > 1.0 || above.sway >= above.bounce {
                        d.unstable_block = Some("sway");
                        (Some(amplitude), Outcome::Found, None, Some([lower, upper]))
                    } else {
                        d.unstable_block = Some("bounce");
                        (
                            None,
                            Outcome::BounceUnstable,
                            Some(format!(
                                "the forced bounce response loses stability at {} mm \
                                 (bounce |multiplier| {:.6}, sway {:.6}) before the sway does: \
                                 no sway threshold below it",
                                sig(1e3 * amplitude, 4),
                                above.bounce,
                                above.sway
                            )),
                            Some([lower, upper]),
                        )
                    }
                }
                // Not classified (the orbit could not be found again): the
                // loss of stability as found.
                None => (Some(amplitude), Outcome::Found, None, Some([lower, upper])),
            }
        }
        Threshold::NoneBelow {
            max_amplitude,
            max_modulus,
        } => {
            d.max_multiplier_below = Some(max_modulus);
            (
                None,
                Outcome::StableUpToMax,
                Some(format!(
                    "no instability up to the largest amplitude {max_amplitude} m \
                     (max |multiplier| {max_modulus:.6} there); raise --amplitude-max-m"
                )),
                None,
            )
        }
        Threshold::UnstableAtMin {
            amplitude,
            max_modulus,
        } => {
            d.max_multiplier_above = Some(max_modulus);
            (
                None,
                Outcome::UnstableAtMin,
                Some(format!(
                    "already unstable at the smallest amplitude {amplitude} m \
                     (max |multiplier| {max_modulus:.6}); lower --amplitude-min-m"
                )),
                None,
            )
        }
        Threshold::ResponseEscapes {
            amplitude,
            last_stable,
            reason,
        } => {
            d.escape_amplitude_m = Some(amplitude);
            d.last_stable_amplitude_m = last_stable;
            (
                None,
                Outcome::ResponseEscapes,
                Some(format!(
                    "the forced response escapes at {amplitude} m before any loss of \
                     stability was seen: {reason}"
                )),
                None,
            )
        }
        other => (
            None,
            Outcome::ResponseEscapes,
            Some(format!("unrecognised outcome {other:?}")),
            None,
        ),
    };
    Ok(ThresholdReport {
        method: ThresholdMethod::Floquet,
        frequency_hz: r.frequency_hz,
        threshold_amplitude_m: threshold,
        outcome,
        reason,
        bracket_m: bracket,
        sway,
        details: ThresholdDetails::Floquet(d),
    })
}

/// `n >= 2` equally spaced values from `lo` to `hi`, ends exact.
fn linspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let m = (n.max(2) - 1) as f64;
    (0..n.max(2))
        .map(|i| match i {
            0 => lo,
            _ if i + 1 == n.max(2) => hi,
            _ => (lo * (m - i as f64) + hi * i as f64) / m,
        })
        .collect()
}

/// Least-squares slope of `ln a` against `t` over `pts` (`(t, a)`, every
/// `a > 0`); `None` with fewer than 3 points.
fn log_slope(pts: &[(f64, f64)]) -> Option<f64> {
    if pts.len() < 3 || pts.iter().any(|p| !(p.1 > 0.0 && p.1.is_finite())) {
        return None;
    }
    let n = pts.len() as f64;
    let tm = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let ym = pts.iter().map(|p| p.1.ln()).sum::<f64>() / n;
    let sxy: f64 = pts.iter().map(|p| (p.0 - tm) * (p.1.ln() - ym)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - tm).powi(2)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// Steps per period `ceil(T / dt)` and the step `T / n` (s).
fn period_steps(period: f64, dt: f64) -> Result<(usize, f64), SwayError> {
    let n = (period / dt - 1e-9).ceil();
    if !(1.0..1e9).contains(&n) {
        return Err(invalid(
            "--dt-s",
            dt,
            format!("gives no usable number of steps in the period {period} s"),
        ));
    }
    Ok((n as usize, period / n))
}

/// One numerical run of the threshold method under `excitation` of
/// period `period` (s) from `x0`: the envelope of the roll (state
/// `roll`) per window of two periods, its growth rate (module docs).
#[allow(clippy::too_many_arguments)]
fn growth_sample<M, E, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
    excitation: &E,
    period: f64,
    amplitude: f64,
    x0: &SVector<f64, NX>,
    roll: usize,
    roll0: f64,
    s: &NumericalSettings,
) -> Result<GrowthSample, SwayError>
where
    M: Model<NQ, NX, NU>,
    E: Excitation<NU>,
{
    let (n, h) = period_steps(period, s.dt_s)?;
    let per_window = 2 * n;
    let window = 2.0 * period;
    let windows = (s.duration_s / window + 1e-9).floor() as usize;
    let cap = s.cap_factor * roll0.abs();
    let floor = DECAYED_ROLL_FRACTION * roll0.abs();
    let mut x = *x0;
    let mut envelope: Vec<(f64, f64)> = Vec::with_capacity(windows);
    let mut cap_reached = None;
    let mut escaped = None;
    let mut t_end = 0.0;
    'windows: for k in 0..windows {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let first = k * per_window;
        for j in 0..per_window {
            let t = (first + j) as f64 * h;
            let th = x[roll];
            lo = lo.min(th);
            hi = hi.max(th);
            rk4_step_inplace(model, excitation, t, &mut x, h);
        }
        t_end = (first + per_window) as f64 * h;
        if x.iter().any(|v| !v.is_finite()) {
            escaped = Some(format!("non-finite state before t = {t_end} s"));
            break 'windows;
        }
        let amp = 0.5 * (hi - lo);
        envelope.push((k as f64 * window + 0.5 * window, amp));
        if amp > cap {
            cap_reached = Some(t_end);
            break;
        }
    }
    let rate = if escaped.is_some() {
        None
    } else if let Some(tc) = cap_reached {
        let pts: Vec<(f64, f64)> = envelope
            .iter()
            .copied()
            .filter(|p| p.0 >= 0.5 * tc)
            .collect();
        log_slope(&pts)
    } else {
        let pts: Vec<(f64, f64)> = envelope
            .iter()
            .copied()
            .filter(|p| p.0 >= s.fit_from_s && p.1 > floor)
            .collect();
        log_slope(&pts)
    };
    let grows = escaped.is_none() && (cap_reached.is_some() || rate.is_some_and(|r| r > 0.0));
    Ok(GrowthSample {
        amplitude_m: amplitude,
        growth_rate_per_s: rate,
        grows,
        cap_reached_s: cap_reached,
        final_roll_rad: envelope.last().map_or(f64::NAN, |p| p.1),
        t_end_s: t_end,
        escaped,
    })
}

/// The runs of a numerical search (in parallel) at `amplitudes`.
fn growth_samples<M, E, F, const NQ: usize, const NX: usize, const NU: usize>(
    drive: &Drive<'_, M, F, NX>,
    r: &ThresholdRequest,
    amplitudes: &[f64],
) -> Result<Vec<GrowthSample>, SwayError>
where
    M: Model<NQ, NX, NU>,
    E: Excitation<NU>,
    F: Fn(f64) -> E + Sync,
{
    amplitudes
        .par_iter()
        .map(|&a| {
            growth_sample(
                drive.model,
                &(drive.family)(a),
                drive.period,
                a,
                &drive.x0,
                drive.roll,
                r.initial_roll_rad,
                &r.numerical,
            )
        })
        .collect()
}

/// What the runs of a numerical search integrate: `model` under
/// `family(A)` of period `period` (s) from `x0`, the roll being state
/// `roll`.
struct Drive<'m, M, F, const NX: usize> {
    model: &'m M,
    family: F,
    period: f64,
    x0: SVector<f64, NX>,
    roll: usize,
}

/// The first sample in amplitude order that grows or escapes.
fn first_change(samples: &[GrowthSample]) -> Option<usize> {
    samples.iter().position(|s| s.grows || s.escaped.is_some())
}

/// The numerical threshold (module docs) of `model` under the excitations
/// `family(A)` of period `period` (s), each run from
/// [`seeded_rest_state`] with `r.initial_roll_rad` along `sway`; the
/// report carries `r.frequency_hz`.
pub(crate) fn numerical_search<M, E, F, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
    family: F,
    period: f64,
    r: &ThresholdRequest,
    sway: SwayMode,
) -> Result<ThresholdReport, SwayError>
where
    M: Model<NQ, NX, NU>,
    E: Excitation<NU>,
    F: Fn(f64) -> E + Sync,
{
    let s = r.numerical;
    let window = 2.0 * period;
    if s.duration_s - s.fit_from_s < 3.0 * window {
        return Err(invalid(
            "--duration-s",
            s.duration_s,
            format!(
                "leaves fewer than 3 windows of two excitation periods ({window} s each) after \
                 `--fit-from-s` ({} s) to fit the growth rate",
                s.fit_from_s
            ),
        ));
    }
    let x0 = seeded_rest_state(model, &sway, r.initial_roll_rad)?;
    let roll = M::state_index("theta_c").ok_or_else(|| SwayError::NoSwayMode {
        kind: kind_name(sway.kind),
        detail: ": the model lacks `theta_c`".into(),
    })?;
    let drive = Drive {
        model,
        family,
        period,
        x0,
        roll,
    };
    let scan = linspace(r.amplitude_min_m, r.amplitude_max_m, s.scan_points);
    let mut all = growth_samples(&drive, r, &scan)?;
    let mut current = all.clone();
    let mut details = NumericalDetails {
        settings: s,
        initial_roll_rad: r.initial_roll_rad,
        samples: Vec::new(),
        interpolation: None,
        escape_amplitude_m: None,
        last_stable_amplitude_m: None,
    };
    let report = |threshold,
                  outcome,
                  reason,
                  bracket,
                  mut details: NumericalDetails,
                  mut all: Vec<GrowthSample>| {
        all.sort_by(|a: &GrowthSample, b: &GrowthSample| a.amplitude_m.total_cmp(&b.amplitude_m));
        details.samples = all;
        ThresholdReport {
            method: ThresholdMethod::Numerical,
            frequency_hz: r.frequency_hz,
            threshold_amplitude_m: threshold,
            outcome,
            reason,
            bracket_m: bracket,
            sway,
            details: ThresholdDetails::Numerical(details),
        }
    };
    let escape = |k: usize, set: &[GrowthSample], mut details: NumericalDetails| {
        let amplitude = set[k].amplitude_m;
        details.escape_amplitude_m = Some(amplitude);
        details.last_stable_amplitude_m = k.checked_sub(1).map(|i| set[i].amplitude_m);
        let why = set[k].escaped.clone().unwrap_or_default();
        (
            Some(format!(
                "the forced response escapes at {amplitude} m before any growth of the sway \
                 was seen: {why}"
            )),
            details,
        )
    };
    let Some(k) = first_change(&current) else {
        let last = current.last().map_or(f64::NAN, |c| c.amplitude_m);
        let reason = format!(
            "the sway decays at every amplitude up to the largest {last} m; raise --amplitude-max-m"
        );
        return Ok(report(
            None,
            Outcome::StableUpToMax,
            Some(reason),
            None,
            details,
            all,
        ));
    };
    if current[k].escaped.is_some() {
        let (reason, details) = escape(k, &current, details);
        return Ok(report(
            None,
            Outcome::ResponseEscapes,
            reason,
            None,
            details,
            all,
        ));
    }
    if k == 0 {
        let reason = format!(
            "the sway already grows at the smallest amplitude {} m; lower --amplitude-min-m",
            current[0].amplitude_m
        );
        return Ok(report(
            None,
            Outcome::UnstableAtMin,
            Some(reason),
            None,
            details,
            all,
        ));
    }
    let (mut lo, mut hi) = (current[k - 1].clone(), current[k].clone());
    for _ in 0..s.refine_rounds {
        let inner: Vec<f64> = (1..=s.refine_points)
            .map(|j| {
                lo.amplitude_m
                    + (hi.amplitude_m - lo.amplitude_m) * j as f64 / (s.refine_points + 1) as f64
            })
            .collect();
        let fresh = growth_samples(&drive, r, &inner)?;
        all.extend(fresh.iter().cloned());
        current = std::iter::once(lo.clone())
            .chain(fresh)
            .chain(std::iter::once(hi.clone()))
            .collect();
        // `lo` neither grows nor escapes, `hi` grows: a change exists.
        let k = first_change(&current).unwrap_or(current.len() - 1);
        if current[k].escaped.is_some() {
            let (reason, details) = escape(k, &current, details);
            return Ok(report(
                None,
                Outcome::ResponseEscapes,
                reason,
                None,
                details,
                all,
            ));
        }
        let k = k.max(1);
        lo = current[k - 1].clone();
        hi = current[k].clone();
    }
    let (a_lo, a_hi) = (lo.amplitude_m, hi.amplitude_m);
    let estimate = match (lo.growth_rate_per_s, hi.growth_rate_per_s, hi.cap_reached_s) {
        (Some(r_lo), Some(r_hi), None) if r_lo <= 0.0 && r_hi > 0.0 => {
            details.interpolation = Some("linear");
            a_lo - r_lo * (a_hi - a_lo) / (r_hi - r_lo)
        }
        _ => {
            details.interpolation = Some("midpoint");
            0.5 * (a_lo + a_hi)
        }
    };
    Ok(report(
        Some(estimate),
        Outcome::Found,
        None,
        Some([a_lo, a_hi]),
        details,
        all,
    ))
}

/// The excitation text of the JSON outputs.
fn excitation_json() -> Value {
    let input = ThreeDof::INPUT_NAMES[0];
    json!({"input": input, "form": format!("{input} = A cos(2 pi f t)")})
}

/// The sway mode as JSON.
pub fn sway_json(s: &SwayMode) -> Value {
    json!({
        "kind": kind_name(s.kind),
        "rho_m": s.rho_m,
        "radius_m": s.rho_m.abs(),
        "frequency_hz": s.frequency_hz,
        "bounce_frequency_hz": s.bounce_frequency_hz,
        "frequency_ratio": s.bounce_frequency_hz / s.frequency_hz,
    })
}

/// The resolved parameters of a model as a JSON object, name -> SI value.
///
/// # Errors
/// [`SwayError::Param`] (not expected: the names are the model's own).
pub fn params_json<M, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
) -> Result<Value, SwayError>
where
    M: Model<NQ, NX, NU>,
{
    let mut map = serde_json::Map::new();
    for p in M::PARAMS {
        map.insert(p.name.to_owned(), json!(model.param(p.name)?));
    }
    Ok(Value::Object(map))
}

/// The `settings` object of the threshold JSON for `request`'s method:
/// every key present, `null` where it does not apply to the method.
pub fn settings_json(request: &ThresholdRequest) -> Value {
    let method = request.method;
    let o = &request.floquet;
    let n = &request.numerical;
    let only = |m: ThresholdMethod, v: Value| if method == m { v } else { Value::Null };
    let floquet = |v| only(ThresholdMethod::Floquet, v);
    let numerical = |v| only(ThresholdMethod::Numerical, v);
    let mms = |v| only(ThresholdMethod::Mms, v);
    json!({
        "steps_per_period": floquet(json!(o.floquet.steps_per_period)),
        "max_h_lambda": floquet(json!(o.floquet.max_h_lambda)),
        "shooting_tolerance": floquet(json!(o.floquet.tolerance)),
        "scan_points": match method {
            ThresholdMethod::Floquet => json!(o.scan_points),
            ThresholdMethod::Numerical => json!(n.scan_points),
            _ => Value::Null,
        },
        "relative_tolerance": floquet(json!(o.relative_tolerance)),
        "projection": mms(json!(projection_name(request.projection))),
        "detuning": mms(json!(detuning_name(request.detuning))),
        "dt_s": numerical(json!(n.dt_s)),
        "duration_s": numerical(json!(n.duration_s)),
        "fit_from_s": numerical(json!(n.fit_from_s)),
        "refine_rounds": numerical(json!(n.refine_rounds)),
        "refine_points": numerical(json!(n.refine_points)),
        "cap_factor": numerical(json!(n.cap_factor)),
    })
}

/// The JSON of `carbody threshold` (one contract for every method; see
/// the command's docs): every key is present for every method, `null`
/// where it does not apply.
///
/// # Errors
/// [`SwayError::Param`] (not expected).
pub fn threshold_json(
    model: &ThreeDof,
    preset: &str,
    request: &ThresholdRequest,
    report: &ThresholdReport,
) -> Result<Value, SwayError> {
    let head = ThresholdHead {
        model: ThreeDof::NAME,
        preset,
        params: params_json(model)?,
        excitation: excitation_json(),
        extra: Vec::new(),
    };
    Ok(threshold_json_of(head, request, report))
}

/// What the threshold JSON says about the model and its excitation.
pub(crate) struct ThresholdHead<'a> {
    /// Model name.
    pub model: &'static str,
    /// Preset name.
    pub preset: &'a str,
    /// Resolved parameters.
    pub params: Value,
    /// The `excitation` object.
    pub excitation: Value,
    /// Further fields of this kind of excitation, placed after
    /// `frequency_hz`.
    pub extra: Vec<(&'static str, Value)>,
}

/// The threshold JSON of [`threshold_json`] for any model and excitation.
pub(crate) fn threshold_json_of(
    head: ThresholdHead<'_>,
    request: &ThresholdRequest,
    report: &ThresholdReport,
) -> Value {
    let null = Value::Null;
    let (mut below, mut above, mut escape, mut last_stable, mut evaluations) = (
        null.clone(),
        null.clone(),
        null.clone(),
        null.clone(),
        null.clone(),
    );
    let (mut mms, mut numerical, mut floquet_json) = (null.clone(), null.clone(), null.clone());
    let method = report.method;
    match &report.details {
        ThresholdDetails::Floquet(d) => {
            below = json!(d.max_multiplier_below);
            above = json!(d.max_multiplier_above);
            escape = json!(d.escape_amplitude_m);
            last_stable = json!(d.last_stable_amplitude_m);
            evaluations = json!(d.evaluations);
            floquet_json = json!({
                "unstable_block": d.unstable_block,
                "sway_multipliers": d.sway_multipliers,
                "bounce_multipliers": d.bounce_multipliers,
            });
        }
        ThresholdDetails::Numerical(d) => {
            escape = json!(d.escape_amplitude_m);
            last_stable = json!(d.last_stable_amplitude_m);
            evaluations = json!(d.samples.len());
            numerical = json!({
                "samples": d.samples,
                "interpolation": d.interpolation,
                "initial_state": "rest with theta_c = initial_roll_rad and y_c = rho initial_roll_rad (along the sway mode)",
                "envelope": "half peak-to-peak theta_c over windows of two excitation periods",
            });
        }
        ThresholdDetails::Mms(d) => {
            mms = json!({
                "threshold_forcing_m_s2": d.threshold_forcing_m_s2,
                "saturated_relative_bounce_m": d.saturated_relative_bounce_m,
                "fold_amplitude_m": d.fold_amplitude_m,
                "sigma1_rad_s": d.sigma1_rad_s,
                "sigma2_rad_s": d.sigma2_rad_s,
                "detuning_sum_rad_s": d.detuning_sum_rad_s,
                "coefficients": {
                    "lever_m": d.coefficients.lever_m,
                    "modal_inertia_kg_m2": d.coefficients.modal_inertia,
                    "mu1_per_s": d.coefficients.mu1,
                    "omega1_rad_s": d.coefficients.omega1(),
                    "alpha2": d.coefficients.alpha2,
                    "mu2_per_s": d.coefficients.mu2,
                    "omega2_rad_s": d.coefficients.omega2(),
                    "alpha3": d.coefficients.alpha3,
                },
                "readings": d.readings,
            });
        }
    }
    let initial_roll = if method == ThresholdMethod::Mms {
        null.clone()
    } else {
        json!(request.initial_roll_rad)
    };
    let mut out = serde_json::Map::new();
    out.insert("model".into(), json!(head.model));
    out.insert("preset".into(), json!(head.preset));
    out.insert("params".into(), head.params);
    out.insert("method".into(), json!(method.name()));
    out.insert("frequency_hz".into(), json!(report.frequency_hz));
    for (k, v) in head.extra {
        out.insert(k.into(), v);
    }
    out.insert("excitation".into(), head.excitation);
    let rest = json!({
        "amplitude_min_m": request.amplitude_min_m,
        "amplitude_max_m": request.amplitude_max_m,
        "initial_roll_rad": initial_roll,
        "threshold_amplitude_m": report.threshold_amplitude_m,
        "bracket_m": report.bracket_m,
        "outcome": report.outcome.name(),
        "reason": report.reason,
        "max_multiplier_below": below,
        "max_multiplier_above": above,
        "escape_amplitude_m": escape,
        "last_stable_amplitude_m": last_stable,
        "evaluations": evaluations,
        "settings": settings_json(request),
        "sway": sway_json(&report.sway),
        "floquet": floquet_json,
        "mms": mms,
        "numerical": numerical,
    });
    if let Value::Object(rest) = rest {
        out.extend(rest);
    }
    Value::Object(out)
}

// ---------------------------------------------------------------------------
// Sweeps
// ---------------------------------------------------------------------------

/// What a sweep varies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum SweepOver {
    /// The excitation frequency (Hz), at a fixed amplitude.
    Frequency,
    /// The excitation amplitude (m), at a fixed frequency.
    Amplitude,
}

impl SweepOver {
    /// `(frequency_hz, amplitude_m)` of the point with swept value `v`
    /// and fixed value `fixed`.
    pub fn point(self, v: f64, fixed: f64) -> (f64, f64) {
        match self {
            Self::Frequency => (v, fixed),
            Self::Amplitude => (fixed, v),
        }
    }
}

/// Settings of a numerical sweep.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SweepSettings {
    /// Largest RK4 step (s), default `2e-3`.
    pub dt_s: f64,
    /// Longest run of one point (s), default 1500.
    pub max_time_s: f64,
    /// No point converges before this time (s), default 100: long enough
    /// for a slowly growing sway to show.
    pub min_time_s: f64,
    /// Largest relative change per window of two periods of every
    /// amplitude for convergence (default `1e-4`).
    pub rel_tol: f64,
    /// Windows in a row that must settle (default 3).
    pub consecutive: usize,
    /// Initial roll `theta_s` (rad) along the sway mode, and the re-seed
    /// level (module docs), default `1e-4`.
    pub initial_roll_rad: f64,
}

impl Default for SweepSettings {
    fn default() -> Self {
        Self {
            dt_s: 2e-3,
            max_time_s: 1500.0,
            min_time_s: 100.0,
            rel_tol: 1e-4,
            consecutive: 3,
            initial_roll_rad: 1e-4,
        }
    }
}

impl SweepSettings {
    fn validate(&self) -> Result<(), SwayError> {
        check_positive("--dt-s", self.dt_s)?;
        check_positive("--max-time-s", self.max_time_s)?;
        check_non_negative("--min-time-s", self.min_time_s)?;
        if self.min_time_s >= self.max_time_s {
            return Err(invalid(
                "--min-time-s",
                self.min_time_s,
                format!("must be below `--max-time-s` ({})", self.max_time_s),
            ));
        }
        check_positive("--rel-tol", self.rel_tol)?;
        if self.consecutive == 0 {
            return Err(invalid("consecutive", 0.0, "must be at least 1"));
        }
        check_initial_roll(self.initial_roll_rad)
    }
}

/// One point of a numerical sweep: amplitudes of the last window of two
/// excitation periods.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepRow {
    /// `up` or `down`.
    pub direction: &'static str,
    /// Excitation frequency (Hz).
    pub frequency_hz: f64,
    /// Excitation amplitude (m).
    pub amplitude_m: f64,
    /// Amplitude of the harmonic at `f` of `z_c - z0` (m).
    pub relative_bounce_m: f64,
    /// Amplitude of the harmonic at `f` of `z_c` (m).
    pub bounce_m: f64,
    /// Amplitude of the harmonic at `f / 2` of `theta_c` (rad).
    pub roll_rad: f64,
    /// Amplitude of the harmonic at `f / 2` of `y_c` (m).
    pub lateral_m: f64,
    /// Half peak-to-peak `z_c - z0` (m).
    pub relative_bounce_hpp_m: f64,
    /// Half peak-to-peak `theta_c` (rad).
    pub roll_hpp_rad: f64,
    /// Half peak-to-peak `y_c` (m).
    pub lateral_hpp_m: f64,
    /// True when every amplitude settled.
    pub converged: bool,
    /// True when the start was re-seeded with the initial roll.
    pub reseeded: bool,
    /// Time integrated (s).
    pub t_end_s: f64,
}

/// Probes of the sweeps: relative bounce, bounce, roll, lateral.
fn sweep_probes(sway: &SwayMode, seed: f64) -> [Probe; 4] {
    let floor = 0.5 * seed.abs();
    [
        Probe::relative(Z_C, 0).with_floor(1e-9),
        Probe::state(Z_C).with_floor(1e-9),
        Probe::state(THETA_C).with_floor(floor),
        Probe::state(Y_C).with_floor(floor * sway.rho_m.abs()),
    ]
}

/// Re-seeds a collapsed sway (module docs); true when it did.
fn reseed(x: &mut SVector<f64, 6>, sway: &SwayMode, seed: f64) -> bool {
    let level = seed.abs();
    if x[THETA_C].abs() <= level && x[Y_C].abs() <= level * sway.rho_m.abs() {
        x[THETA_C] = seed;
        x[Y_C] = sway.rho_m * seed;
        x[THETA_C_DOT] = 0.0;
        x[Y_C_DOT] = 0.0;
        true
    } else {
        false
    }
}

/// A numerical sweep of `values` (Hz for [`SweepOver::Frequency`], m for
/// [`SweepOver::Amplitude`]) at the fixed amplitude (m) or frequency (Hz)
/// `fixed`, in each of `directions` (module docs). The directions run in
/// parallel, each point in sequence; `on_point` is called after each
/// point (for a progress bar). Rows: every direction in the order of
/// `directions`, its points in the order visited.
///
/// # Errors
/// [`SwayError::InvalidSetting`] for an empty or non-finite sweep, a
/// non-positive frequency or a negative amplitude, or invalid settings;
/// [`SwayError::NoSwayMode`] and the errors of the steady-state runs.
#[allow(clippy::too_many_arguments)]
pub fn sweep(
    model: &ThreeDof,
    over: SweepOver,
    values: &[f64],
    fixed: f64,
    directions: &[SweepDirection],
    kind: SwayKind,
    settings: &SweepSettings,
    on_point: &(dyn Fn() + Sync),
) -> Result<Vec<SweepRow>, SwayError> {
    settings.validate()?;
    if values.is_empty() {
        return Err(invalid("--steps", 0.0, "a sweep needs at least one value"));
    }
    for &v in values {
        let (f, a) = over.point(v, fixed);
        check_positive("--frequency-hz", f)?;
        check_non_negative("--amplitude-m", a)?;
    }
    let sway = sway_mode(model, kind)?;
    let seed = settings.initial_roll_rad;
    let probes = sweep_probes(&sway, seed);
    let options = SteadyOptions::default()
        .rk4(settings.dt_s)
        .rel_tol(settings.rel_tol)
        .consecutive(settings.consecutive)
        .min_time(settings.min_time_s)
        .max_time(settings.max_time_s);
    let mut ascending = values.to_vec();
    ascending.sort_by(f64::total_cmp);
    let branches: Vec<Vec<SweepRow>> = directions
        .par_iter()
        .map(|&direction| {
            let order: Vec<f64> = match direction {
                SweepDirection::Up => ascending.clone(),
                SweepDirection::Down => ascending.iter().rev().copied().collect(),
            };
            let start = seeded_state(&sway, seed);
            let mut x = start;
            let mut rows = Vec::with_capacity(order.len());
            for v in order {
                let (f, a) = over.point(v, fixed);
                let reseeded = reseed(&mut x, &sway, seed);
                let forcing = PeriodicForcing::new(Harmonic::from_hz(a, f), 1.0 / f);
                let r = steady_response(model, &forcing, 0.0, &x, &probes, &options)?;
                let escaped = matches!(
                    &r.status,
                    model_core::analysis::Convergence::NotConverged {
                        reason: model_core::analysis::NotConverged::Escaped { .. }
                    }
                );
                x = if escaped { start } else { r.x_end };
                let w = |i: usize| r.last.get(i).copied().unwrap_or_default();
                rows.push(SweepRow {
                    direction: direction_name(direction),
                    frequency_hz: f,
                    amplitude_m: a,
                    relative_bounce_m: w(0).first_harmonic,
                    bounce_m: w(1).first_harmonic,
                    roll_rad: w(2).half_harmonic,
                    lateral_m: w(3).half_harmonic,
                    relative_bounce_hpp_m: w(0).half_peak_to_peak,
                    roll_hpp_rad: w(2).half_peak_to_peak,
                    lateral_hpp_m: w(3).half_peak_to_peak,
                    converged: r.is_converged(),
                    reseeded,
                    t_end_s: r.t_end,
                });
                on_point();
            }
            Ok::<_, SwayError>(rows)
        })
        .collect::<Result<_, _>>()?;
    Ok(branches.into_iter().flatten().collect())
}

/// The header of [`sweep_csv`].
pub const SWEEP_CSV_HEADER: &str = "direction,frequency_hz,amplitude_m,relative_bounce_m,bounce_m,roll_rad,lateral_m,relative_bounce_hpp_m,roll_hpp_rad,lateral_hpp_m,converged,reseeded,t_end_s,initial_roll_rad";

/// The rows of a sweep as CSV ([`SWEEP_CSV_HEADER`]; SI units; harmonic
/// amplitudes and half peak-to-peak values of the last window).
pub fn sweep_csv(rows: &[SweepRow], initial_roll_rad: f64) -> String {
    let mut s = String::from(SWEEP_CSV_HEADER);
    s.push('\n');
    for r in rows {
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
            r.direction,
            r.frequency_hz,
            r.amplitude_m,
            r.relative_bounce_m,
            r.bounce_m,
            r.roll_rad,
            r.lateral_m,
            r.relative_bounce_hpp_m,
            r.roll_hpp_rad,
            r.lateral_hpp_m,
            r.converged,
            r.reseeded,
            r.t_end_s,
            initial_roll_rad
        ));
    }
    s
}

// ---------------------------------------------------------------------------
// Multiple-scales curves
// ---------------------------------------------------------------------------

/// Amplitudes of one MMS branch.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BranchAmplitudes {
    /// Relative bounce `a1` (m).
    pub relative_bounce_m: f64,
    /// Roll `a2` (rad).
    pub roll_rad: f64,
    /// Lateral `|rho| a2` (m).
    pub lateral_m: f64,
    /// Slow-flow stability.
    pub stable: bool,
}

impl From<&MmsSteadyState> for BranchAmplitudes {
    fn from(s: &MmsSteadyState) -> Self {
        Self {
            relative_bounce_m: s.a1,
            roll_rad: s.a2,
            lateral_m: s.lateral,
            stable: s.is_stable(),
        }
    }
}

/// The first-order steady states at one excitation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MmsRow {
    /// Excitation frequency (Hz).
    pub frequency_hz: f64,
    /// Excitation amplitude (m).
    pub amplitude_m: f64,
    /// The threshold at this frequency (m).
    pub threshold_amplitude_m: Option<f64>,
    /// Number of coupled solutions.
    pub coupled_solutions: usize,
    /// The single-mode branch (no sway).
    pub single: BranchAmplitudes,
    /// The `+` coupled branch.
    pub plus: Option<BranchAmplitudes>,
    /// The `-` coupled branch (a saddle).
    pub minus: Option<BranchAmplitudes>,
}

/// The MMS steady states along a sweep (the analytical curves beside
/// [`sweep`]).
///
/// # Errors
/// Those of [`sway_mode`], [`MmsCoefficients::new`] and
/// [`mms_steady_states`] (invalid frequencies or amplitudes).
pub fn mms_curve(
    model: &ThreeDof,
    kind: SwayKind,
    projection: Projection,
    detuning: Detuning,
    over: SweepOver,
    values: &[f64],
    fixed: f64,
) -> Result<Vec<MmsRow>, SwayError> {
    let sway = sway_mode(model, kind)?;
    let c = mms_coefficients(model, &sway, projection)?;
    let mut ascending = values.to_vec();
    ascending.sort_by(f64::total_cmp);
    ascending
        .iter()
        .map(|&v| {
            let (f, a) = over.point(v, fixed);
            let omega = 2.0 * PI * f;
            let st = mms_steady_states(&c, omega, a, detuning)?;
            let t = mms_threshold(&c, omega, detuning)?;
            Ok(MmsRow {
                frequency_hz: f,
                amplitude_m: a,
                threshold_amplitude_m: t.map(|t| t.a0),
                coupled_solutions: match st.existence {
                    CoupledExistence::None => 0,
                    CoupledExistence::One => 1,
                    _ => 2,
                },
                single: BranchAmplitudes::from(&st.single),
                plus: st.coupled.first().map(BranchAmplitudes::from),
                minus: st.coupled.get(1).map(BranchAmplitudes::from),
            })
        })
        .collect()
}

/// The header of [`mms_csv`].
pub const MMS_CSV_HEADER: &str = "frequency_hz,amplitude_m,threshold_amplitude_m,coupled_solutions,single_relative_bounce_m,single_stable,plus_relative_bounce_m,plus_roll_rad,plus_lateral_m,plus_stable,minus_relative_bounce_m,minus_roll_rad,minus_lateral_m,minus_stable";

/// MMS rows as CSV ([`MMS_CSV_HEADER`], SI units; empty cells where a
/// branch does not exist).
pub fn mms_csv(rows: &[MmsRow]) -> String {
    let mut s = String::from(MMS_CSV_HEADER);
    s.push('\n');
    let opt = |v: Option<f64>| v.map(|v| v.to_string()).unwrap_or_default();
    let branch = |b: &Option<BranchAmplitudes>| match b {
        Some(b) => format!(
            "{},{},{},{}",
            b.relative_bounce_m, b.roll_rad, b.lateral_m, b.stable
        ),
        None => ",,,".to_owned(),
    };
    for r in rows {
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{}\n",
            r.frequency_hz,
            r.amplitude_m,
            opt(r.threshold_amplitude_m),
            r.coupled_solutions,
            r.single.relative_bounce_m,
            r.single.stable,
            branch(&r.plus),
            branch(&r.minus)
        ));
    }
    s
}

// ---------------------------------------------------------------------------
// Time histories
// ---------------------------------------------------------------------------

/// The envelope over one window of two excitation periods (half
/// peak-to-peak values).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EnvelopePoint {
    /// Window midpoint (s).
    pub t_s: f64,
    /// `z_c - z0` (m).
    pub relative_bounce_m: f64,
    /// `theta_c` (rad).
    pub roll_rad: f64,
    /// `y_c` (m).
    pub lateral_m: f64,
    /// Smallest and largest `z_c - z0` in the window (m).
    pub relative_bounce_range_m: [f64; 2],
    /// Smallest and largest `theta_c` (rad).
    pub roll_range_rad: [f64; 2],
    /// Smallest and largest `y_c` (m).
    pub lateral_range_m: [f64; 2],
}

/// A time history of the 3-DOF under `z0 = A cos(2 pi f t)`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TimeHistory {
    /// Excitation amplitude (m).
    pub amplitude_m: f64,
    /// Excitation frequency (Hz).
    pub frequency_hz: f64,
    /// Initial roll (rad) along the sway mode.
    pub initial_roll_rad: f64,
    /// RK4 step (s).
    pub dt_s: f64,
    /// Sample times (s).
    pub t_s: Vec<f64>,
    /// `z0` (m).
    pub z0_m: Vec<f64>,
    /// `z_c` (m).
    pub bounce_m: Vec<f64>,
    /// `z_c - z0` (m).
    pub relative_bounce_m: Vec<f64>,
    /// `theta_c` (rad).
    pub roll_rad: Vec<f64>,
    /// `y_c` (m).
    pub lateral_m: Vec<f64>,
    /// The envelope, one point per window of two periods.
    pub envelope: Vec<EnvelopePoint>,
}

/// Integrates the 3-DOF from rest with the initial roll `initial_roll_rad`
/// (rad) along the sway mode of `kind` for `duration_s` (s) with RK4
/// steps of at most `dt_s` (s, shortened to a whole number per period),
/// sampling every `sample_every` steps and recording the envelope of
/// every window of two periods.
///
/// # Errors
/// [`SwayError::InvalidSetting`] for invalid values; those of
/// [`sway_mode`]. A diverging run stops at the first non-finite state
/// (the history ends there).
#[allow(clippy::too_many_arguments)]
pub fn time_history(
    model: &ThreeDof,
    amplitude_m: f64,
    frequency_hz: f64,
    duration_s: f64,
    dt_s: f64,
    sample_every: usize,
    kind: SwayKind,
    initial_roll_rad: f64,
) -> Result<TimeHistory, SwayError> {
    check_non_negative("--amplitude-m", amplitude_m)?;
    check_positive("--frequency-hz", frequency_hz)?;
    check_positive("--duration-s", duration_s)?;
    check_positive("--dt-s", dt_s)?;
    check_initial_roll(initial_roll_rad)?;
    let every = sample_every.max(1);
    let sway = sway_mode(model, kind)?;
    let period = 1.0 / frequency_hz;
    let (n, h) = period_steps(period, dt_s)?;
    let per_window = 2 * n;
    let windows = (duration_s / (2.0 * period) + 1e-9).floor().max(1.0) as usize;
    let exc = Harmonic::from_hz(amplitude_m, frequency_hz);
    let mut x = seeded_state(&sway, initial_roll_rad);
    let cap = windows * per_window / every + 2;
    let mut out = TimeHistory {
        amplitude_m,
        frequency_hz,
        initial_roll_rad,
        dt_s: h,
        t_s: Vec::with_capacity(cap),
        z0_m: Vec::with_capacity(cap),
        bounce_m: Vec::with_capacity(cap),
        relative_bounce_m: Vec::with_capacity(cap),
        roll_rad: Vec::with_capacity(cap),
        lateral_m: Vec::with_capacity(cap),
        envelope: Vec::with_capacity(windows),
    };
    let mut step = 0usize;
    for k in 0..windows {
        let mut ext = [(f64::INFINITY, f64::NEG_INFINITY); 3];
        for _ in 0..per_window {
            let t = step as f64 * h;
            let (z0, _) = exc.value_rate(t);
            let vals = [x[Z_C] - z0, x[THETA_C], x[Y_C]];
            for (e, v) in ext.iter_mut().zip(vals) {
                e.0 = e.0.min(v);
                e.1 = e.1.max(v);
            }
            if step % every == 0 {
                out.t_s.push(t);
                out.z0_m.push(z0);
                out.bounce_m.push(x[Z_C]);
                out.relative_bounce_m.push(vals[0]);
                out.roll_rad.push(vals[1]);
                out.lateral_m.push(vals[2]);
            }
            rk4_step_inplace(model, &exc, t, &mut x, h);
            step += 1;
        }
        if x.iter().any(|v| !v.is_finite()) {
            break;
        }
        let hpp = |e: (f64, f64)| 0.5 * (e.1 - e.0);
        out.envelope.push(EnvelopePoint {
            t_s: (k as f64 + 0.5) * 2.0 * period,
            relative_bounce_m: hpp(ext[0]),
            roll_rad: hpp(ext[1]),
            lateral_m: hpp(ext[2]),
            relative_bounce_range_m: [ext[0].0, ext[0].1],
            roll_range_rad: [ext[1].0, ext[1].1],
            lateral_range_m: [ext[2].0, ext[2].1],
        });
    }
    Ok(out)
}

impl TimeHistory {
    /// Growth rate (1/s) of the roll envelope over the windows whose
    /// midpoints lie in `[from_s, to_s]`: the least-squares slope of
    /// `ln` envelope against time; `None` with fewer than 3 windows.
    pub fn roll_growth_rate(&self, from_s: f64, to_s: f64) -> Option<f64> {
        let pts: Vec<(f64, f64)> = self
            .envelope
            .iter()
            .filter(|e| e.t_s >= from_s && e.t_s <= to_s)
            .map(|e| (e.t_s, e.roll_rad))
            .collect();
        log_slope(&pts)
    }

    /// The samples as CSV: `t_s,z0_m,z_c_m,relative_bounce_m,theta_c_rad,y_c_m`.
    pub fn csv(&self) -> String {
        let mut s = String::from("t_s,z0_m,z_c_m,relative_bounce_m,theta_c_rad,y_c_m\n");
        for i in 0..self.t_s.len() {
            s.push_str(&format!(
                "{},{},{},{},{},{}\n",
                self.t_s[i],
                self.z0_m[i],
                self.bounce_m[i],
                self.relative_bounce_m[i],
                self.roll_rad[i],
                self.lateral_m[i]
            ));
        }
        s
    }

    /// The envelope as CSV, one line per window of two periods:
    /// `t_s,relative_bounce_m,theta_c_rad,y_c_m` (half peak-to-peak), then
    /// the smallest and largest value of each (`_min`, `_max`).
    pub fn envelope_csv(&self) -> String {
        let mut s = String::from(
            "t_s,relative_bounce_m,theta_c_rad,y_c_m,relative_bounce_min_m,relative_bounce_max_m,theta_c_min_rad,theta_c_max_rad,y_c_min_m,y_c_max_m\n",
        );
        for e in &self.envelope {
            s.push_str(&format!(
                "{},{},{},{},{},{},{},{},{},{}\n",
                e.t_s,
                e.relative_bounce_m,
                e.roll_rad,
                e.lateral_m,
                e.relative_bounce_range_m[0],
                e.relative_bounce_range_m[1],
                e.roll_range_rad[0],
                e.roll_range_rad[1],
                e.lateral_range_m[0],
                e.lateral_range_m[1]
            ));
        }
        s
    }
}

// ---------------------------------------------------------------------------
// Parameter studies
// ---------------------------------------------------------------------------

/// The excitation frequency of each point of a study.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum StudyFrequency {
    /// The same frequency (Hz) at every point.
    Fixed(f64),
    /// Twice the sway frequency of each point (the principal parametric
    /// resonance, moving with the parameter).
    AtResonance,
}

/// One point of a parameter study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StudyPoint {
    /// The parameter's value (SI).
    pub value: f64,
    /// `k_z` used (N/m): re-solved for 2:1 when the study re-tunes.
    pub k_z: f64,
    /// Excitation frequency (Hz).
    pub frequency_hz: Option<f64>,
    /// Bounce natural frequency (Hz).
    pub bounce_frequency_hz: Option<f64>,
    /// Sway natural frequency (Hz).
    pub sway_frequency_hz: Option<f64>,
    /// Sway radius (m/rad).
    pub sway_radius_m: Option<f64>,
    /// The threshold (m).
    pub threshold_amplitude_m: Option<f64>,
    /// Without a threshold: the sway is stable at every amplitude searched
    /// up to this one (m; the largest amplitude, or where the bounce
    /// response lost stability first), so a threshold, if any, lies above.
    pub no_threshold_below_m: Option<f64>,
    /// `found`, another [`Outcome`] name, or `failed`.
    pub outcome: String,
    /// Why there is no threshold.
    pub reason: Option<String>,
}

/// The threshold of `base` with parameter `name` set to each of `values`
/// (SI), in parallel (rayon; the points in the order of `values`, the
/// same whatever the number of threads). With `retune`, `k_z` is solved
/// again for the 2:1 condition at every point (unless `name` is `k_z`).
/// `template` gives the method and its settings; its frequency is
/// replaced by `frequency`. A point whose analysis fails (no sway mode, no
/// tuning) is recorded with outcome `failed` and the reason.
///
/// # Errors
/// [`SwayError::Param`] for an unknown parameter or a non-finite value,
/// [`SwayError::InvalidSetting`] for an empty study or invalid settings.
pub fn study(
    base: &ThreeDof,
    name: &str,
    values: &[f64],
    frequency: StudyFrequency,
    retune: bool,
    template: &ThresholdRequest,
) -> Result<Vec<StudyPoint>, SwayError> {
    if values.is_empty() {
        return Err(invalid("--vary", 0.0, "a study needs at least one value"));
    }
    if let StudyFrequency::Fixed(f) = frequency {
        check_positive("--frequency-hz", f)?;
    }
    // Unknown names and non-finite values are input errors, found before
    // any work.
    let mut probe = *base;
    for &v in values {
        probe.set_param(name, v)?;
    }
    let mut check = *template;
    check.frequency_hz = 1.0;
    check.validate()?;
    let retune = retune && name != "k_z";
    Ok(values
        .par_iter()
        .map(|&v| study_point(base, name, v, frequency, retune, template))
        .collect())
}

fn study_point(
    base: &ThreeDof,
    name: &str,
    value: f64,
    frequency: StudyFrequency,
    retune: bool,
    template: &ThresholdRequest,
) -> StudyPoint {
    let mut model = *base;
    let mut point = StudyPoint {
        value,
        k_z: model.params.k_z,
        frequency_hz: None,
        bounce_frequency_hz: None,
        sway_frequency_hz: None,
        sway_radius_m: None,
        threshold_amplitude_m: None,
        no_threshold_below_m: None,
        outcome: "failed".into(),
        reason: None,
    };
    let result = (|| -> Result<ThresholdReport, SwayError> {
        model.set_param(name, value)?;
        if retune {
            presets::retune(&mut model)?;
        }
        point.k_z = model.params.k_z;
        let sway = sway_mode(&model, template.sway)?;
        point.bounce_frequency_hz = Some(sway.bounce_frequency_hz);
        point.sway_frequency_hz = Some(sway.frequency_hz);
        point.sway_radius_m = Some(sway.rho_m);
        let f = match frequency {
            StudyFrequency::Fixed(f) => f,
            StudyFrequency::AtResonance => sway.resonance_hz(),
        };
        point.frequency_hz = Some(f);
        let mut request = *template;
        request.frequency_hz = f;
        threshold(&model, &request)
    })();
    match result {
        Ok(r) => {
            point.threshold_amplitude_m = r.threshold_amplitude_m;
            point.no_threshold_below_m = match r.outcome {
                Outcome::StableUpToMax => Some(template.amplitude_max_m),
                Outcome::BounceUnstable => r.bracket_m.map(|b| b[1]),
                _ => None,
            };
            point.outcome = r.outcome.name().into();
            point.reason = r.reason;
        }
        Err(e) => point.reason = Some(e.to_string()),
    }
    point
}

/// The header of [`study_csv`] after the parameter's column.
pub const STUDY_CSV_COLUMNS: &str = "k_z,frequency_hz,bounce_frequency_hz,sway_frequency_hz,sway_radius_m,threshold_amplitude_m,no_threshold_below_m,outcome,reason";

/// A study as CSV: the parameter's name, then [`STUDY_CSV_COLUMNS`] (SI;
/// empty cells for missing values; the reason quoted).
pub fn study_csv(name: &str, points: &[StudyPoint]) -> String {
    let mut s = format!("{name},{STUDY_CSV_COLUMNS}\n");
    let opt = |v: Option<f64>| v.map(|v| v.to_string()).unwrap_or_default();
    for p in points {
        let reason = p
            .reason
            .as_deref()
            .map(|r| format!("\"{}\"", r.replace('"', "\"\"")))
            .unwrap_or_default();
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{}\n",
            p.value,
            p.k_z,
            opt(p.frequency_hz),
            opt(p.bounce_frequency_hz),
            opt(p.sway_frequency_hz),
            opt(p.sway_radius_m),
            opt(p.threshold_amplitude_m),
            opt(p.no_threshold_below_m),
            p.outcome,
            reason
        ));
    }
    s
}

// ---------------------------------------------------------------------------
// Figures
// ---------------------------------------------------------------------------

/// Which amplitude a figure shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Quantity {
    /// Relative bounce `z_c - z0`, in mm.
    RelativeBounce,
    /// Roll `theta_c`, in mrad.
    Roll,
    /// Lateral `y_c`, in mm.
    Lateral,
}

impl Quantity {
    /// All three, in the order of the paper's panels.
    pub const ALL: [Quantity; 3] = [Self::RelativeBounce, Self::Roll, Self::Lateral];

    /// File stem suffix.
    pub fn stem(self) -> &'static str {
        match self {
            Self::RelativeBounce => "relative_bounce",
            Self::Roll => "roll",
            Self::Lateral => "lateral",
        }
    }

    /// Axis text with the unit.
    pub fn label(self) -> &'static str {
        match self {
            Self::RelativeBounce => "relative bounce z_c - z0 [mm]",
            Self::Roll => "roll theta_c [mrad]",
            Self::Lateral => "lateral y_c [mm]",
        }
    }

    fn of_row(self, r: &SweepRow) -> f64 {
        1e3 * match self {
            Self::RelativeBounce => r.relative_bounce_m,
            Self::Roll => r.roll_rad,
            Self::Lateral => r.lateral_m,
        }
    }

    fn of_branch(self, b: &BranchAmplitudes) -> f64 {
        1e3 * match self {
            Self::RelativeBounce => b.relative_bounce_m,
            Self::Roll => b.roll_rad,
            Self::Lateral => b.lateral_m,
        }
    }
}

/// The response figure of one quantity against the swept value (Hz, or
/// mm for amplitudes): the numerical points of each direction and the
/// MMS branches (stable as lines, unstable as markers).
pub fn sweep_figure(
    title: &str,
    over: SweepOver,
    quantity: Quantity,
    rows: &[SweepRow],
    mms: &[MmsRow],
) -> LinePlot {
    let x_of = |f: f64, a: f64| match over {
        SweepOver::Frequency => f,
        SweepOver::Amplitude => 1e3 * a,
    };
    let x_label = match over {
        SweepOver::Frequency => "excitation frequency f [Hz]",
        SweepOver::Amplitude => "bogie frame bounce amplitude A [mm]",
    };
    let mut plot = LinePlot::new(title, x_label, quantity.label());
    let mms_series = |label: &str, pick: &dyn Fn(&MmsRow) -> Option<BranchAmplitudes>| {
        let (mut stable, mut unstable) = (Vec::new(), Vec::new());
        for r in mms {
            let x = x_of(r.frequency_hz, r.amplitude_m);
            match pick(r) {
                Some(b) if b.stable => {
                    stable.push((x, quantity.of_branch(&b)));
                    unstable.push((x, f64::NAN));
                }
                Some(b) => {
                    stable.push((x, f64::NAN));
                    unstable.push((x, quantity.of_branch(&b)));
                }
                None => {
                    stable.push((x, f64::NAN));
                    unstable.push((x, f64::NAN));
                }
            }
        }
        (
            Series::line(format!("MMS {label}, stable"), stable),
            Series::points(format!("MMS {label}, unstable"), unstable),
        )
    };
    let mut add = Vec::new();
    if !mms.is_empty() {
        let (s, u) = mms_series("single-mode", &|r| Some(r.single));
        add.push(s);
        add.push(u);
        let (s, u) = mms_series("coupled", &|r| r.plus);
        add.push(s);
        add.push(u);
        if mms.iter().any(|r| r.minus.is_some()) {
            let (_, u) = mms_series("coupled (-)", &|r| r.minus);
            add.push(u);
        }
    }
    for s in add {
        if s.points.iter().any(|p| p.1.is_finite()) {
            plot = plot.series(s);
        }
    }
    for dir in ["up", "down"] {
        let pts: Vec<(f64, f64)> = rows
            .iter()
            .filter(|r| r.direction == dir)
            .map(|r| (x_of(r.frequency_hz, r.amplitude_m), quantity.of_row(r)))
            .collect();
        if !pts.is_empty() {
            plot = plot.series(
                Series::points(format!("RK4 sweep {dir}"), pts).style(SeriesStyle::LinePoints),
            );
        }
    }
    plot
}

/// The MMS response figure of one quantity against the excitation
/// amplitude or frequency (Fig. 6), without numerical points.
pub fn mms_figure(title: &str, over: SweepOver, quantity: Quantity, mms: &[MmsRow]) -> LinePlot {
    sweep_figure(title, over, quantity, &[], mms)
}

/// A time history figure of one quantity (mm or mrad against s).
///
/// Over thousands of periods a sampled oscillation cannot be drawn
/// legibly, so the figure shows its envelope: the largest and smallest
/// value in each window of two excitation periods (the samples are in the
/// CSV).
pub fn history_figure(title: &str, quantity: Quantity, h: &TimeHistory) -> LinePlot {
    let range = |e: &EnvelopePoint| match quantity {
        Quantity::RelativeBounce => e.relative_bounce_range_m,
        Quantity::Roll => e.roll_range_rad,
        Quantity::Lateral => e.lateral_range_m,
    };
    let side = |k: usize| -> Vec<(f64, f64)> {
        h.envelope
            .iter()
            .map(|e| (e.t_s, 1e3 * range(e)[k]))
            .collect()
    };
    LinePlot::new(title, "time t [s]", quantity.label())
        .series(Series::line("largest value per two periods", side(1)))
        .series(Series::line("smallest value per two periods", side(0)))
}

/// The threshold (mm) against the varied parameter; `x_label` names it
/// with its unit.
pub fn study_figure(title: &str, x_label: &str, points: &[StudyPoint]) -> LinePlot {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .map(|p| {
            (
                p.value,
                p.threshold_amplitude_m.map_or(f64::NAN, |a| 1e3 * a),
            )
        })
        .collect();
    LinePlot::new(title, x_label, "threshold amplitude A_c [mm]")
        .series(Series::points("threshold", pts).style(SeriesStyle::LinePoints))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ok<T>(r: Result<T, SwayError>) -> T {
        match r {
            Ok(v) => v,
            Err(e) => panic!("{e}"),
        }
    }

    fn tuned() -> ThreeDof {
        match presets::three_dof("tuned") {
            Ok(m) => m,
            Err(e) => panic!("{e}"),
        }
    }

    #[test]
    fn state_indices_are_the_models() {
        assert_eq!(ThreeDof::STATE_NAMES[Z_C], "z_c");
        assert_eq!(ThreeDof::STATE_NAMES[Y_C], "y_c");
        assert_eq!(ThreeDof::STATE_NAMES[THETA_C], "theta_c");
        assert_eq!(ThreeDof::STATE_NAMES[Y_C_DOT], "y_c_dot");
        assert_eq!(ThreeDof::STATE_NAMES[THETA_C_DOT], "theta_c_dot");
        assert_eq!(ThreeDof::INPUT_NAMES, ["z0"]);
    }

    #[test]
    fn the_modal_sway_mode_is_the_closed_form_one() {
        let m = tuned();
        let p = car_body_params(&m.params);
        for kind in [SwayKind::LowerCentre, SwayKind::UpperCentre] {
            let modal = ok(sway_mode(&m, kind));
            let closed = match p.sway_shape(kind) {
                Ok(s) => s,
                Err(e) => panic!("{e}"),
            };
            assert_eq!(modal.kind, kind);
            assert!((modal.rho_m - closed.rho_m).abs() < 1e-9 * closed.rho_m.abs());
            let c = ok(mms_coefficients(&m, &modal, Projection::Exact));
            let f = c.omega2() / (2.0 * PI);
            assert!(
                (f - modal.frequency_hz).abs() < 1e-9 * f,
                "{f} vs {modal:?}"
            );
        }
        // The tuned preset meets 2:1 for the lower-centre sway.
        let s = ok(sway_mode(&m, SwayKind::LowerCentre));
        assert!((s.bounce_frequency_hz / s.frequency_hz - 2.0).abs() < 1e-9);
    }

    /// The known first-order numbers of the tuned preset at its bounce
    /// frequency (model-core's tests): 3.990 mm exact, about 142 mm
    /// literal.
    #[test]
    fn mms_thresholds_of_the_tuned_preset() {
        let m = tuned();
        let f = ok(sway_mode(&m, SwayKind::LowerCentre)).bounce_frequency_hz;
        let mut r = ThresholdRequest::new(ThresholdMethod::Mms, f);
        let exact = ok(threshold(&m, &r));
        r.projection = Projection::Literal;
        let literal = ok(threshold(&m, &r));
        let a = exact.threshold_amplitude_m.unwrap_or(f64::NAN);
        let b = literal.threshold_amplitude_m.unwrap_or(f64::NAN);
        assert!((a - 3.990e-3).abs() < 0.001e-3, "{a}");
        assert!((b / 0.142 - 1.0).abs() < 0.01, "{b}");
        assert_eq!(exact.outcome, Outcome::Found);
        let ThresholdDetails::Mms(d) = &exact.details else {
            panic!("details");
        };
        assert_eq!(d.readings.len(), 4);
        assert_eq!(d.readings[0].threshold_amplitude_m, Some(a));
        // At exact 2:1 tuning and sigma1 = 0 the two detunings agree.
        let lit = d.readings[1].threshold_amplitude_m.unwrap_or(f64::NAN);
        assert!((lit - a).abs() < 1e-6 * a);
    }

    #[test]
    fn bad_settings_are_input_errors() {
        let m = tuned();
        let mut r = ThresholdRequest::new(ThresholdMethod::Numerical, 1.0);
        r.initial_roll_rad = 0.0;
        let e = threshold(&m, &r).expect_err("zero roll");
        assert!(e.is_bad_input(), "{e}");
        r.initial_roll_rad = 1e-4;
        r.numerical.fit_from_s = 2000.0;
        assert!(threshold(&m, &r).is_err_and(|e| e.is_bad_input()));
        let r = ThresholdRequest::new(ThresholdMethod::Mms, -1.0);
        assert!(threshold(&m, &r).is_err_and(|e| e.is_bad_input()));
        let e = study(
            &m,
            "k_q",
            &[1.0],
            StudyFrequency::AtResonance,
            false,
            &ThresholdRequest::new(ThresholdMethod::Mms, 1.0),
        )
        .expect_err("unknown");
        assert!(e.is_bad_input() && e.to_string().contains("k_q"), "{e}");
    }

    #[test]
    fn log_slope_of_an_exponential() {
        let pts: Vec<(f64, f64)> = (0..10)
            .map(|k| (k as f64, 2.0 * (0.1 * k as f64).exp()))
            .collect();
        let s = log_slope(&pts).unwrap_or(f64::NAN);
        assert!((s - 0.1).abs() < 1e-12);
        assert_eq!(log_slope(&pts[..2]), None);
    }

    #[test]
    fn studies_are_deterministic_whatever_the_threads() {
        let m = tuned();
        let template = ThresholdRequest::new(ThresholdMethod::Mms, 1.0);
        let values = [5e3, 1e4, 2e4];
        let run = |threads: usize| {
            let pool = match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
                Ok(p) => p,
                Err(e) => panic!("{e}"),
            };
            ok(pool.install(|| {
                study(
                    &m,
                    "c_z",
                    &values,
                    StudyFrequency::AtResonance,
                    true,
                    &template,
                )
            }))
        };
        let one = run(1);
        assert_eq!(one, run(2));
        let t: Vec<f64> = one
            .iter()
            .map(|p| p.threshold_amplitude_m.unwrap_or(f64::NAN))
            .collect();
        // At 2:1 and resonance A_c = mu1 mu2 / alpha3 grows with c_z.
        assert!(t[0] < t[1] && t[1] < t[2], "{t:?}");
    }
}
