//! Numerical continuation of the periodic responses of a forced model and
//! of their bifurcations.
//!
//! # The problem
//! For `x' = f(x, u(t); p)` with the excitation `u` of a family
//! `(frequency_hz, amplitude) -> Excitation` of fundamental period
//! `T = 1 / f`, an orbit of period `q T` (`q` the period multiple: 1 for
//! the forced response, 2 after a period doubling) is cut into `m` equal
//! segments (multiple shooting; `m = 1` is single shooting) with nodes
//! `x_0 .. x_(m-1)` at `t_i = i q T / m`, and solves
//!
//! ```text
//! G_i(X, p) = phi_i(x_i; p) - x_((i + 1) mod m) = 0,   i = 0 .. m-1
//! ```
//!
//! where `phi_i` is the flow over segment `i`. `dphi_i / dx_i` is the
//! variational matrix of the segment (the model's analytic Jacobian
//! integrated with the state, [`super::monodromy`]), and the monodromy
//! matrix of the orbit is the product `Phi_(m-1) ... Phi_0`; its
//! eigenvalues are the Floquet multipliers. The parameter `p` is the
//! excitation frequency (Hz), the excitation amplitude, or any model
//! parameter by name ([`crate::Model::set_param`]). `dG / dp` is a central
//! difference of the state-only segment flows with the step
//! `delta = 1e-6 max(|p|, s_p)` (`s_p` the parameter scale): its error
//! `O(delta^2)` and rounding `O(eps / delta)` only slow Newton's
//! convergence, not its limit, because the residual itself is exact.
//!
//! # Discretization
//! Every flow is fixed-step classical RK4 with the same `N` steps per
//! excitation period along the whole branch, so that the discrete period
//! map is a smooth function of the unknowns and the parameter. `N` is
//! chosen at the first point by the rule of [`super::floquet()`]
//! (`N = max(steps_per_period, ceil(T rho / max_h_lambda))`, `rho` the
//! largest eigenvalue modulus of the Jacobian at the guess), rounded up to
//! a multiple of the segment count. With one segment the map is bit for
//! bit that of [`super::floquet()`].
//!
//! # Pseudo-arclength continuation
//! (Keller 1977; Seydel, *Practical Bifurcation and Stability Analysis*,
//! 3rd ed., Sec. 4.4; Doedel's AUTO manual, Ch. 3.) With `y = (X, p)`, the
//! weighted inner product `<a, b>_W = sum_x a b / (n s_x^2) + a_p b_p / s_p^2`
//! (`s_x` a state scale, `n = m NX`), a point `y_k` and its unit tangent
//! `t_k`, the predictor is `y_k + ds t_k` and the corrector solves by
//! Newton
//!
//! ```text
//! G(y) = 0,   <t_k, y - y_k - ds t_k>_W = 0
//! ```
//!
//! The next tangent solves `[dG/dy; (W t_k)^T] t = (0, 1)`, normalized,
//! so it keeps its orientation through folds. The step grows by
//! [`ContinuationOptions::growth`] after a corrector that needed at most
//! [`ContinuationOptions::quick_iterations`] iterations, halves after a
//! failed corrector or a turn of the tangent by more than
//! `acos(min_tangent_cosine)`, and stays in `[min_step, max_step]`. Every
//! stop is a [`StopReason`].
//!
//! # Bifurcations
//! Between consecutive points the sign of three test functions of the
//! monodromy matrix `M` is watched:
//!
//! ```text
//! fold (a multiplier through +1)          psi_F  = det(M - I)
//! period doubling (through -1)            psi_PD = det(M + I)
//! Neimark-Sacker (a complex pair through  psi_NS = prod_(i<j) (mu_i mu_j - 1)
//!   the unit circle)
//! ```
//!
//! (the last is the determinant of the bialternate product `M (.) M - I`,
//! Govaerts, *Numerical Methods for Bifurcations of Dynamical Equilibria*,
//! 2000, Ch. 4). A sign change is located on the arclength between the two
//! points by the Illinois variant of regula falsi, each trial a corrector
//! solve, to [`ContinuationOptions::location_tolerance`] in the scaled
//! arclength. A zero of `psi_NS` without a complex pair on the unit circle
//! (a neutral saddle, `mu_i mu_j = 1` with real multipliers) is not a
//! bifurcation and is dropped. Two crossings of the same test function
//! within one step cancel and are missed: bound the step
//! ([`ContinuationOptions::max_step`]) to resolve close bifurcations.
//!
//! # Linear invariants
//! A model whose flow conserves linear combinations `w^T x` of its state
//! (the gas mass of an air spring, [`LinearInvariants`]) has
//! `W^T G_i = W^T x_i - W^T x_(i+1)` for every segment, so
//! `sum_i W^T G_i = 0` whatever the nodes and the parameter: `r` rows of
//! the shooting Jacobian are dependent and the bordered corrector is
//! singular. The invariants are detected once per branch, at the start of
//! the first shooting (the state after the transient, which conserved
//! them) and again at the first orbit's state, whose levels
//! `c = W^T x_0` the branch keeps. In the last segment's block the rows
//! are rotated onto `[Q W]` (`Q` an orthonormal basis of the invariant
//! subspace, as in [`super::floquet()`]): its `Q^T G_(m-1)` rows stay, its
//! `W^T G_(m-1)` rows, which follow from the others, are replaced by the
//! constraints `W^T x_0 = c`. With one segment this is the projected
//! Newton step of the Floquet shooting. The tangent then has no component
//! that changes the levels (`W^T dx_0 = 0`), nor has the predictor, and
//! every point lies on the level set of the first. `M` maps the invariant
//! subspace into itself: the multipliers of a point are those of
//! `Q^T M Q` (the trivial ones, of `W^T M W`, 1 to rounding, apart, as in
//! [`crate::analysis::FloquetAnalysis`]), and the test functions, the
//! bordering of a two-parameter curve and the stability are those of
//! `Q^T M Q`: on `M` itself `det(M - I)` and the bialternate product
//! vanish at every point. A corrector has converged when the true
//! `|G|max` and the level defects meet the tolerance. For a model
//! without invariants nothing of this applies and every number is as
//! without it.
//!
//! # Branch switching at a period doubling
//! At a period doubling `M w = -w`. On the doubled period the orbit has the
//! multiplier `+1` along `w` and the period-`2 q T` branch crosses it
//! there (a pitchfork of the doubled map). [`switch_at_period_doubling`]
//! starts the doubled problem at the period-doubling orbit with the
//! tangent `(w propagated to the nodes, dp = 0)` and continues it.
//!
//! # Two-parameter continuation
//! A fold or period doubling is continued in two parameters by the
//! minimally augmented system (Govaerts 2000, Ch. 3; the MatCont
//! approach): with bordering vectors `b`, `c` (the left and right singular
//! vectors of the smallest singular value of `M - s I` at the last point,
//! `s = 1` for a fold, `s = -1` for a period doubling),
//!
//! ```text
//! [ M - s I   b ] [ v ]   [ 0 ]
//! [ c^T       0 ] [ g ] = [ 1 ]
//! ```
//!
//! defines a scalar `g(X, p1, p2)` that vanishes exactly when `M - s I` is
//! singular; `(G, g) = 0` is continued by pseudo-arclength in
//! `(X, p1, p2)`. The derivatives of `g` are central differences (steps
//! `1e-6 max(|x|, s_x)` per node component, as above per parameter); the
//! bordering vectors are renewed after every point.
//!
//! # Orbit measures
//! At every point the orbit is integrated over a window of an even number
//! of excitation periods (two orbit periods for an odd multiple, one for an
//! even one) and every state is reduced to its mean, its peak-to-peak
//! value and the amplitudes of its harmonics at the excitation frequency
//! and at half of it, `|2/n sum_j x_j exp(-i 2 pi k f t_j)|` over the `n`
//! RK4 step points (exact for the trigonometric polynomials the window
//! resolves).

use std::fmt;

use nalgebra::{Complex, DMatrix, DVector, SMatrix, SVector};
use serde::Serialize;
use thiserror::Error;

use super::floquet::{floquet_multipliers, monodromy, steps_per_period, Multiplier, SpectralRk4};
use super::invariants::LinearInvariants;
use super::{dense_eigenvalues, null_vector, to_dynamic, AnalysisError};
use crate::error::{IntegrationError, ParamError};
use crate::excitation::Excitation;
use crate::model::Model;

/// Largest number of shooting segments.
pub const MAX_SEGMENTS: usize = 64;
/// Largest number of points of one branch or curve.
pub const MAX_POINTS: usize = 100_000;
/// Largest number of Newton iterations of one corrector.
pub const MAX_NEWTON_ITERATIONS: usize = 100;
/// Largest number of trials when locating one bifurcation.
pub const MAX_LOCATION_ITERATIONS: usize = 200;
/// Largest number of transient periods before the first shooting.
pub const MAX_TRANSIENT_PERIODS: usize = 100_000;
/// Largest number of RK4 steps per excitation period.
pub const MAX_STEPS_PER_PERIOD: usize = 1_000_000;
/// Largest period multiple of an orbit (in excitation periods).
pub const MAX_PERIOD_MULTIPLE: usize = 64;

/// The continuation parameter.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Parameter {
    /// The excitation frequency (Hz).
    Frequency,
    /// The excitation amplitude (units of the input).
    Amplitude,
    /// A model parameter by its declared name.
    Model(String),
}

impl Parameter {
    /// `frequency`, `amplitude`, or a model parameter name.
    pub fn parse(name: &str) -> Self {
        match name {
            "frequency" => Self::Frequency,
            "amplitude" => Self::Amplitude,
            other => Self::Model(other.to_owned()),
        }
    }

    /// The name: `frequency`, `amplitude` or the model parameter's.
    pub fn name(&self) -> &str {
        match self {
            Self::Frequency => "frequency",
            Self::Amplitude => "amplitude",
            Self::Model(n) => n,
        }
    }
}

impl fmt::Display for Parameter {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The excitation of the family that the continuation parameter does not
/// replace.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Forcing {
    /// Excitation frequency (Hz).
    pub frequency_hz: f64,
    /// Excitation amplitude (units of the input).
    pub amplitude: f64,
}

impl Forcing {
    /// A forcing of `frequency_hz` (Hz) and `amplitude`.
    pub fn new(frequency_hz: f64, amplitude: f64) -> Self {
        Self {
            frequency_hz,
            amplitude,
        }
    }
}

/// Which bifurcations are detected and located.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Detect {
    /// Folds (a multiplier through +1).
    pub folds: bool,
    /// Period doublings (a multiplier through -1).
    pub period_doublings: bool,
    /// Neimark-Sacker points (a complex pair through the unit circle).
    pub neimark_sacker: bool,
}

impl Default for Detect {
    fn default() -> Self {
        Self {
            folds: true,
            period_doublings: true,
            neimark_sacker: true,
        }
    }
}

/// Settings of the continuation (module docs). Steps are in the scaled
/// arclength, where the parameter counts in units of
/// [`Self::parameter_scale`] and the states in units of
/// [`Self::state_scale`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ContinuationOptions {
    /// Minimum RK4 steps per excitation period (default 256).
    pub steps_per_period: usize,
    /// Largest `h |lambda|` for the fastest eigenvalue of the Jacobian at
    /// the guess (default 0.5).
    pub max_h_lambda: f64,
    /// Limit on the steps per excitation period (default 200 000, at most
    /// [`MAX_STEPS_PER_PERIOD`]).
    pub max_steps_per_period: usize,
    /// Shooting segments (default 1: single shooting; at most
    /// [`MAX_SEGMENTS`]).
    pub segments: usize,
    /// Periods of plain integration from the guess before the first
    /// shooting (default 3, at most [`MAX_TRANSIENT_PERIODS`]).
    pub transient_periods: usize,
    /// A corrector has converged when `|G|max <= tolerance (1 + |X|max)`
    /// (default `1e-10`).
    pub tolerance: f64,
    /// ... and, on a two-parameter curve, `|g| <= test_tolerance`
    /// (default `1e-10`).
    pub test_tolerance: f64,
    /// Newton iterations of one corrector (default 10, at most
    /// [`MAX_NEWTON_ITERATIONS`]).
    pub max_newton_iterations: usize,
    /// A corrector that converges in at most this many iterations lets
    /// the step grow (default 3).
    pub quick_iterations: usize,
    /// First step (default 0.01).
    pub initial_step: f64,
    /// Smallest step (default `1e-7`); below it the branch stops.
    pub min_step: f64,
    /// Largest step (default 0.05).
    pub max_step: f64,
    /// Step growth factor after a quick corrector (default 1.5, above 1).
    pub growth: f64,
    /// Largest `cos` of the turn between consecutive tangents that is
    /// accepted (default 0.8).
    pub min_tangent_cosine: f64,
    /// Largest number of points (default 2000, at most [`MAX_POINTS`]).
    pub max_points: usize,
    /// Parameter scale (default: the length of the parameter range).
    pub parameter_scale: Option<f64>,
    /// State scale (default: the largest node component of the first
    /// orbit, 1 when that is zero).
    pub state_scale: Option<f64>,
    /// A point with a node component above this is an escape (default
    /// `1e6`, state units).
    pub max_state: f64,
    /// Bifurcations are located to this width in the scaled arclength
    /// (default `1e-11`).
    pub location_tolerance: f64,
    /// Trials per location (default 60, at most
    /// [`MAX_LOCATION_ITERATIONS`]).
    pub max_location_iterations: usize,
    /// What is detected.
    pub detect: Detect,
}

impl Default for ContinuationOptions {
    fn default() -> Self {
        Self {
            steps_per_period: 256,
            max_h_lambda: 0.5,
            max_steps_per_period: 200_000,
            segments: 1,
            transient_periods: 3,
            tolerance: 1e-10,
            test_tolerance: 1e-10,
            max_newton_iterations: 10,
            quick_iterations: 3,
            initial_step: 0.01,
            min_step: 1e-7,
            max_step: 0.05,
            growth: 1.5,
            min_tangent_cosine: 0.8,
            max_points: 2000,
            parameter_scale: None,
            state_scale: None,
            max_state: 1e6,
            location_tolerance: 1e-11,
            max_location_iterations: 60,
            detect: Detect::default(),
        }
    }
}

macro_rules! setter {
    ($(#[$doc:meta] $name:ident: $ty:ty),* $(,)?) => {
        $(
            #[$doc]
            #[must_use]
            pub fn $name(mut self, value: $ty) -> Self {
                self.$name = value;
                self
            }
        )*
    };
}

impl ContinuationOptions {
    setter! {
        /// Sets [`Self::steps_per_period`].
        steps_per_period: usize,
        /// Sets [`Self::max_h_lambda`].
        max_h_lambda: f64,
        /// Sets [`Self::max_steps_per_period`].
        max_steps_per_period: usize,
        /// Sets [`Self::segments`].
        segments: usize,
        /// Sets [`Self::transient_periods`].
        transient_periods: usize,
        /// Sets [`Self::tolerance`].
        tolerance: f64,
        /// Sets [`Self::test_tolerance`].
        test_tolerance: f64,
        /// Sets [`Self::max_newton_iterations`].
        max_newton_iterations: usize,
        /// Sets [`Self::quick_iterations`].
        quick_iterations: usize,
        /// Sets [`Self::initial_step`].
        initial_step: f64,
        /// Sets [`Self::min_step`].
        min_step: f64,
        /// Sets [`Self::max_step`].
        max_step: f64,
        /// Sets [`Self::growth`].
        growth: f64,
        /// Sets [`Self::min_tangent_cosine`].
        min_tangent_cosine: f64,
        /// Sets [`Self::max_points`].
        max_points: usize,
        /// Sets [`Self::parameter_scale`].
        parameter_scale: Option<f64>,
        /// Sets [`Self::state_scale`].
        state_scale: Option<f64>,
        /// Sets [`Self::max_state`].
        max_state: f64,
        /// Sets [`Self::location_tolerance`].
        location_tolerance: f64,
        /// Sets [`Self::max_location_iterations`].
        max_location_iterations: usize,
        /// Sets [`Self::detect`].
        detect: Detect,
    }

    /// # Errors
    /// [`ContinuationError::InvalidSetting`] or
    /// [`ContinuationError::TooLarge`] for the first invalid setting.
    pub fn validate(&self) -> Result<(), ContinuationError> {
        let counts: [(&'static str, usize, usize, usize); 6] = [
            (
                "steps_per_period",
                self.steps_per_period,
                1,
                MAX_STEPS_PER_PERIOD,
            ),
            (
                "max_steps_per_period",
                self.max_steps_per_period,
                1,
                MAX_STEPS_PER_PERIOD,
            ),
            ("segments", self.segments, 1, MAX_SEGMENTS),
            (
                "max_newton_iterations",
                self.max_newton_iterations,
                1,
                MAX_NEWTON_ITERATIONS,
            ),
            ("max_points", self.max_points, 1, MAX_POINTS),
            (
                "max_location_iterations",
                self.max_location_iterations,
                1,
                MAX_LOCATION_ITERATIONS,
            ),
        ];
        for (name, value, min, limit) in counts {
            if value < min {
                return Err(ContinuationError::InvalidSetting {
                    name,
                    value: value as f64,
                    reason: "must be at least 1",
                });
            }
            if value > limit {
                return Err(ContinuationError::TooLarge { name, value, limit });
            }
        }
        if self.transient_periods > MAX_TRANSIENT_PERIODS {
            return Err(ContinuationError::TooLarge {
                name: "transient_periods",
                value: self.transient_periods,
                limit: MAX_TRANSIENT_PERIODS,
            });
        }
        let positive: [(&'static str, f64); 9] = [
            ("max_h_lambda", self.max_h_lambda),
            ("tolerance", self.tolerance),
            ("test_tolerance", self.test_tolerance),
            ("initial_step", self.initial_step),
            ("min_step", self.min_step),
            ("max_step", self.max_step),
            ("max_state", self.max_state),
            ("location_tolerance", self.location_tolerance),
            ("growth", self.growth),
        ];
        for (name, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(ContinuationError::InvalidSetting {
                    name,
                    value,
                    reason: "must be finite and positive",
                });
            }
        }
        for (name, value) in [
            ("parameter_scale", self.parameter_scale),
            ("state_scale", self.state_scale),
        ] {
            if let Some(v) = value {
                if !(v.is_finite() && v > 0.0) {
                    return Err(ContinuationError::InvalidSetting {
                        name,
                        value: v,
                        reason: "must be finite and positive",
                    });
                }
            }
        }
        if self.growth < 1.0 {
            return Err(ContinuationError::InvalidSetting {
                name: "growth",
                value: self.growth,
                reason: "must be at least 1",
            });
        }
        if !(self.min_step <= self.initial_step && self.initial_step <= self.max_step) {
            return Err(ContinuationError::InvalidSetting {
                name: "initial_step",
                value: self.initial_step,
                reason: "must lie in [min_step, max_step]",
            });
        }
        if !(self.min_tangent_cosine.is_finite()
            && self.min_tangent_cosine > -1.0
            && self.min_tangent_cosine < 1.0)
        {
            return Err(ContinuationError::InvalidSetting {
                name: "min_tangent_cosine",
                value: self.min_tangent_cosine,
                reason: "must lie in (-1, 1)",
            });
        }
        Ok(())
    }
}

/// A continuation could not start or was asked something invalid. What
/// happens along a branch (an escape, a step underflow) is a
/// [`StopReason`], not an error.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ContinuationError {
    /// A setting is invalid.
    #[error("invalid continuation setting `{name}` = {value}: {reason}")]
    InvalidSetting {
        /// Setting name.
        name: &'static str,
        /// The rejected value.
        value: f64,
        /// Why.
        reason: &'static str,
    },
    /// A count or size is above its documented limit.
    #[error("continuation setting `{name}` = {value} is above the limit {limit}")]
    TooLarge {
        /// Setting name.
        name: &'static str,
        /// The rejected value.
        value: usize,
        /// The limit.
        limit: usize,
    },
    /// A model parameter could not be read or set.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// No periodic orbit was found at the start.
    #[error("no periodic orbit at the start ({parameter} = {value}): {reason}")]
    StartNotConverged {
        /// The continuation parameter.
        parameter: String,
        /// Its value.
        value: f64,
        /// The failure, as text.
        reason: String,
    },
    /// A bifurcation of another kind was given.
    #[error("expected a {expected} bifurcation, got a {found}")]
    WrongKind {
        /// The kind needed.
        expected: BifurcationKind,
        /// The kind given.
        found: BifurcationKind,
    },
    /// The two parameters of a two-parameter continuation are the same.
    #[error("the second parameter `{name}` is the branch's own parameter")]
    SameParameters {
        /// The parameter.
        name: String,
    },
    /// An analysis failed outside the branch (e.g. the step-count rule).
    #[error(transparent)]
    Analysis(#[from] AnalysisError),
}

/// Why a branch or curve ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
#[non_exhaustive]
pub enum StopReason {
    /// The parameter left its range; the last point is on the bound.
    RangeLeft {
        /// The parameter that left.
        parameter: String,
        /// The bound.
        bound: f64,
    },
    /// The corrector failed down to the smallest step.
    StepUnderflow {
        /// Parameter value of the last point.
        parameter: f64,
        /// The step that failed.
        step: f64,
        /// The last failure, as text.
        reason: String,
    },
    /// The response escaped (non-finite integration down to the smallest
    /// step, or a state above [`ContinuationOptions::max_state`]).
    Escape {
        /// Parameter value of the last point.
        parameter: f64,
        /// What escaped, as text.
        reason: String,
    },
    /// [`ContinuationOptions::max_points`] points were computed.
    MaxPoints {
        /// The number of points.
        points: usize,
    },
    /// A period-doubled branch returned to the orbit of half its period
    /// (it ends at another period doubling of the primary branch, where
    /// the doubled map has the multiplier +1); the last point is there.
    Rejoined {
        /// The parameter value there.
        parameter: f64,
    },
}

/// Mean, peak-to-peak and harmonic amplitudes of one state along an orbit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StateMeasure {
    /// State name.
    pub name: &'static str,
    /// Mean value.
    pub mean: f64,
    /// `max - min`.
    pub peak_to_peak: f64,
    /// Amplitude of the harmonic at the excitation frequency.
    pub first_harmonic: f64,
    /// Amplitude of the harmonic at half the excitation frequency.
    pub half_harmonic: f64,
}

/// One periodic orbit of a branch.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ContinuationPoint<const NX: usize> {
    /// Value of the continuation parameter.
    pub parameter: f64,
    /// Excitation frequency at this point (Hz).
    pub frequency_hz: f64,
    /// Excitation amplitude at this point.
    pub amplitude: f64,
    /// Orbit period (s).
    pub period_s: f64,
    /// The state at `t = 0`.
    pub state: Vec<f64>,
    /// Floquet multipliers by decreasing modulus (for a model with linear
    /// invariants, those of the monodromy restricted to the invariant
    /// subspace).
    pub multipliers: Vec<Multiplier>,
    /// The multipliers along the model's linear invariants (1 each, to
    /// rounding), apart from [`Self::multipliers`] as in
    /// [`crate::analysis::FloquetAnalysis::trivial_multipliers`]; empty
    /// (and not serialized) for a model without invariants.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub trivial_multipliers: Vec<Multiplier>,
    /// The largest modulus.
    pub max_modulus: f64,
    /// True when every multiplier is inside the unit circle.
    pub stable: bool,
    /// Per state, in the model's order.
    pub measures: Vec<StateMeasure>,
    /// Scaled arclength from the first point.
    pub arclength: f64,
    /// Newton iterations of the corrector.
    pub iterations: usize,
    /// The shooting residual of the orbit: the largest
    /// `|x_i(segment end) - x_(i+1)|` over the segments and states, each
    /// segment integrated again from its node with the branch's RK4 grid.
    pub residual: f64,
    /// `residual / max(|x(0)|max, 1e-154)` (0 for a zero residual), as in
    /// [`crate::analysis::PeriodicOrbit::relative_residual`].
    pub relative_residual: f64,
    /// The shooting nodes (all segments).
    #[serde(skip)]
    pub nodes: Vec<SVector<f64, NX>>,
}

/// The kind of a bifurcation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum BifurcationKind {
    /// A multiplier through +1.
    Fold,
    /// A multiplier through -1.
    PeriodDoubling,
    /// A complex pair through the unit circle.
    NeimarkSacker,
}

impl BifurcationKind {
    /// `fold`, `period-doubling`, `neimark-sacker`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Fold => "fold",
            Self::PeriodDoubling => "period-doubling",
            Self::NeimarkSacker => "neimark-sacker",
        }
    }
}

impl fmt::Display for BifurcationKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A located bifurcation of a branch.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Bifurcation<const NX: usize> {
    /// Which.
    pub kind: BifurcationKind,
    /// Value of the continuation parameter.
    pub parameter: f64,
    /// Excitation frequency there (Hz).
    pub frequency_hz: f64,
    /// Excitation amplitude there.
    pub amplitude: f64,
    /// The state at `t = 0`.
    pub state: Vec<f64>,
    /// Floquet multipliers by decreasing modulus (restricted, as in
    /// [`ContinuationPoint::multipliers`]).
    pub multipliers: Vec<Multiplier>,
    /// The multipliers along the model's linear invariants (1 each, to
    /// rounding), apart from [`Self::multipliers`] as in
    /// [`crate::analysis::FloquetAnalysis::trivial_multipliers`]; empty
    /// (and not serialized) for a model without invariants.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub trivial_multipliers: Vec<Multiplier>,
    /// The multiplier on the unit circle (for a Neimark-Sacker point, the
    /// one with positive imaginary part).
    pub critical: Multiplier,
    /// Per state, in the model's order.
    pub measures: Vec<StateMeasure>,
    /// Index of the branch point before it.
    pub after_point: usize,
    /// True when located to [`ContinuationOptions::location_tolerance`].
    pub located: bool,
    /// Corrector solves spent locating it.
    pub iterations: usize,
    /// The shooting nodes.
    #[serde(skip)]
    pub nodes: Vec<SVector<f64, NX>>,
}

/// A branch of periodic orbits.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Branch<const NX: usize> {
    /// The continuation parameter.
    pub parameter: Parameter,
    /// Start of its range.
    pub from: f64,
    /// End of its range.
    pub to: f64,
    /// The forcing of the parameters that are not continued.
    pub forcing: Forcing,
    /// Orbit period in excitation periods.
    pub period_multiple: usize,
    /// RK4 steps per excitation period.
    pub steps_per_period: usize,
    /// Shooting segments.
    pub segments: usize,
    /// The parameter scale of the arclength.
    pub parameter_scale: f64,
    /// The state scale of the arclength.
    pub state_scale: f64,
    /// The points in the order computed.
    pub points: Vec<ContinuationPoint<NX>>,
    /// The bifurcations in the order found.
    pub bifurcations: Vec<Bifurcation<NX>>,
    /// Why it ended.
    pub stop: StopReason,
}

impl<const NX: usize> Branch<NX> {
    /// The branch without its shooting nodes, the only part of it that
    /// depends on the state size (so that its outputs can be written by code
    /// that is not generic over it).
    pub fn without_nodes(self) -> Branch<0> {
        let mut points = Vec::with_capacity(self.points.len());
        for p in self.points {
            points.push(ContinuationPoint {
                parameter: p.parameter,
                frequency_hz: p.frequency_hz,
                amplitude: p.amplitude,
                period_s: p.period_s,
                state: p.state,
                multipliers: p.multipliers,
                trivial_multipliers: p.trivial_multipliers,
                max_modulus: p.max_modulus,
                stable: p.stable,
                measures: p.measures,
                arclength: p.arclength,
                iterations: p.iterations,
                residual: p.residual,
                relative_residual: p.relative_residual,
                nodes: Vec::new(),
            });
        }
        let mut bifurcations = Vec::with_capacity(self.bifurcations.len());
        for b in self.bifurcations {
            bifurcations.push(Bifurcation {
                kind: b.kind,
                parameter: b.parameter,
                frequency_hz: b.frequency_hz,
                amplitude: b.amplitude,
                state: b.state,
                multipliers: b.multipliers,
                trivial_multipliers: b.trivial_multipliers,
                critical: b.critical,
                measures: b.measures,
                after_point: b.after_point,
                located: b.located,
                iterations: b.iterations,
                nodes: Vec::new(),
            });
        }
        Branch {
            parameter: self.parameter,
            from: self.from,
            to: self.to,
            forcing: self.forcing,
            period_multiple: self.period_multiple,
            steps_per_period: self.steps_per_period,
            segments: self.segments,
            parameter_scale: self.parameter_scale,
            state_scale: self.state_scale,
            points,
            bifurcations,
            stop: self.stop,
        }
    }

    /// The bifurcations of one kind.
    pub fn of_kind(&self, kind: BifurcationKind) -> impl Iterator<Item = &Bifurcation<NX>> {
        self.bifurcations.iter().filter(move |b| b.kind == kind)
    }
}

/// One point of a two-parameter curve of folds or period doublings.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CurvePoint {
    /// Value of the first parameter.
    pub first: f64,
    /// Value of the second parameter.
    pub second: f64,
    /// Excitation frequency (Hz).
    pub frequency_hz: f64,
    /// Excitation amplitude.
    pub amplitude: f64,
    /// The state at `t = 0`.
    pub state: Vec<f64>,
    /// Floquet multipliers by decreasing modulus (restricted, as in
    /// [`ContinuationPoint::multipliers`]).
    pub multipliers: Vec<Multiplier>,
    /// The multipliers along the model's linear invariants (1 each, to
    /// rounding), apart from [`Self::multipliers`] as in
    /// [`crate::analysis::FloquetAnalysis::trivial_multipliers`]; empty
    /// (and not serialized) for a model without invariants.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub trivial_multipliers: Vec<Multiplier>,
    /// The critical multiplier (+1 or -1).
    pub critical: Multiplier,
}

/// A curve of folds or period doublings in two parameters.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BifurcationCurve {
    /// What is continued.
    pub kind: BifurcationKind,
    /// The first parameter (the branch's).
    pub first: Parameter,
    /// The second parameter.
    pub second: Parameter,
    /// Orbit period in excitation periods.
    pub period_multiple: usize,
    /// The points, from one end of the curve to the other (the start in
    /// between).
    pub points: Vec<CurvePoint>,
    /// Index of the starting point in [`Self::points`].
    pub start: usize,
    /// Why each direction ended: toward the start of [`Self::points`],
    /// then toward its end.
    pub stops: [StopReason; 2],
}

// ---------------------------------------------------------------------------
// The shooting system
// ---------------------------------------------------------------------------

/// A corrector or evaluation that failed along the branch.
#[derive(Debug, Clone)]
enum Failure {
    Escape(String),
    Other(String),
}

impl Failure {
    fn from_analysis(e: &AnalysisError) -> Self {
        if matches!(
            e,
            AnalysisError::Integration(IntegrationError::NonFinite { .. })
        ) {
            Self::Escape(e.to_string())
        } else {
            Self::Other(e.to_string())
        }
    }

    fn text(&self) -> &str {
        match self {
            Self::Escape(s) | Self::Other(s) => s,
        }
    }
}

/// The monodromy at a point and the Jacobian rows of the shooting system.
#[derive(Debug, Clone)]
struct Eval<const NX: usize> {
    /// `G` (and `g` on a two-parameter curve).
    residual: DVector<f64>,
    /// Its Jacobian with respect to `(X, p...)`.
    jacobian: DMatrix<f64>,
    /// The segments' variational matrices.
    segments: Vec<SMatrix<f64, NX, NX>>,
    /// The monodromy matrix.
    monodromy: SMatrix<f64, NX, NX>,
    /// `|G|max` of the shooting system (with the level defects on a
    /// branch with linear invariants).
    defect: f64,
}

/// The bordering vectors of the test function `g`, of the dimension of
/// the monodromy the test sees (the restricted one on a branch with
/// linear invariants, module docs).
#[derive(Debug, Clone)]
struct Border {
    shift: f64,
    b: DVector<f64>,
    c: DVector<f64>,
}

impl Border {
    /// `b`, `c` from the singular vectors of `M + shift I` of its smallest
    /// singular value.
    fn at(monodromy: &DMatrix<f64>, shift: f64) -> Result<Self, Failure> {
        let d = monodromy.nrows();
        let a = monodromy + DMatrix::<f64>::identity(d, d) * shift;
        let svd = crate::dense::svd(a, true, true, 1000 * d * d + 1000)
            .ok_or_else(|| Failure::Other("singular value iteration did not converge".into()))?;
        let (Some(u), Some(v_t)) = (svd.u.as_ref(), svd.v_t.as_ref()) else {
            return Err(Failure::Other("no singular vectors".into()));
        };
        let mut k = 0;
        for (i, s) in svd.singular_values.iter().enumerate() {
            if *s < svd.singular_values[k] {
                k = i;
            }
        }
        Ok(Self {
            shift,
            b: DVector::from_fn(d, |i, _| u[(i, k)]),
            c: DVector::from_fn(d, |i, _| v_t[(k, i)]),
        })
    }

    /// `g` of the bordered system at `monodromy`.
    fn g(&self, monodromy: &DMatrix<f64>) -> Result<f64, Failure> {
        let d = monodromy.nrows();
        let mut a = DMatrix::<f64>::zeros(d + 1, d + 1);
        for i in 0..d {
            for j in 0..d {
                a[(i, j)] = monodromy[(i, j)];
            }
            a[(i, i)] += self.shift;
            a[(i, d)] = self.b[i];
            a[(d, i)] = self.c[i];
        }
        let mut rhs = DVector::<f64>::zeros(d + 1);
        rhs[d] = 1.0;
        crate::dense::solve_vector(a, &rhs)
            .filter(|s| s.iter().all(|v| v.is_finite()))
            .map(|s| s[d])
            .ok_or_else(|| Failure::Other("singular bordered system".into()))
    }
}

/// The linear invariants of a branch and their levels (module docs,
/// "Linear invariants"): `W` (`NX x r`), `Q` (`NX x (NX - r)`) and
/// `c = W^T x_0` of the first orbit. Empty for a model without.
#[derive(Debug, Clone)]
struct Levels<const NX: usize> {
    invariants: LinearInvariants<NX>,
    w: DMatrix<f64>,
    q: DMatrix<f64>,
    values: Vec<f64>,
}

impl<const NX: usize> Levels<NX> {
    fn none() -> Self {
        Self {
            invariants: LinearInvariants::none(),
            w: DMatrix::zeros(NX, 0),
            q: DMatrix::identity(NX, NX),
            values: Vec::new(),
        }
    }

    /// The invariants `invariants` on the level set through `x`.
    fn through(invariants: LinearInvariants<NX>, x: &SVector<f64, NX>) -> Self {
        if invariants.is_empty() {
            return Self::none();
        }
        Self {
            w: invariants.matrix(),
            q: invariants.complement(),
            values: invariants.values(x),
            invariants,
        }
    }

    /// The invariants of `model` detected at `x` with the inputs of
    /// `excitation` at `t = 0` ([`LinearInvariants::detect`]), on the level
    /// set through `x`.
    fn detect<Mo, E, const NQ: usize, const NU: usize>(
        model: &Mo,
        excitation: &E,
        x: &SVector<f64, NX>,
    ) -> Self
    where
        Mo: Model<NQ, NX, NU>,
        E: Excitation<NU>,
    {
        Self::through(
            LinearInvariants::detect(model, x, &excitation.sample(0.0)),
            x,
        )
    }

    fn is_empty(&self) -> bool {
        self.invariants.is_empty()
    }
}

/// The shooting problem of one branch or curve.
struct System<'a, Mo, F, const NX: usize> {
    model: &'a Mo,
    family: &'a F,
    forcing: Forcing,
    params: Vec<Parameter>,
    multiple: usize,
    segments: usize,
    /// RK4 steps per excitation period.
    steps: usize,
    /// Weights of the inner product, per unknown.
    weights: DVector<f64>,
    /// The linear invariants and their levels (none for most models).
    levels: Levels<NX>,
}

impl<'a, Mo, F, E, const NQ: usize, const NX: usize, const NU: usize> SystemOf<NQ, NX, NU>
    for System<'a, Mo, F, NX>
where
    Mo: Model<NQ, NX, NU> + Clone,
    E: Excitation<NU>,
    F: Fn(f64, f64) -> E,
{
    type Mo = Mo;
    type E = E;

    fn instance(&self, p: &[f64]) -> Result<(Mo, E, f64, Forcing), Failure> {
        let mut model = self.model.clone();
        let mut forcing = self.forcing;
        for (param, &v) in self.params.iter().zip(p) {
            match param {
                Parameter::Frequency => forcing.frequency_hz = v,
                Parameter::Amplitude => forcing.amplitude = v,
                Parameter::Model(name) => model
                    .set_param(name, v)
                    .map_err(|e| Failure::Other(e.to_string()))?,
            }
        }
        if !(forcing.frequency_hz.is_finite() && forcing.frequency_hz > 0.0) {
            return Err(Failure::Other(format!(
                "frequency {} Hz is not positive",
                forcing.frequency_hz
            )));
        }
        let excitation = (self.family)(forcing.frequency_hz, forcing.amplitude);
        Ok((
            model,
            excitation,
            self.multiple as f64 / forcing.frequency_hz,
            forcing,
        ))
    }

    fn segment_steps(&self) -> usize {
        self.steps * self.multiple / self.segments
    }

    fn n(&self) -> usize {
        self.segments * NX
    }

    fn weights(&self) -> &DVector<f64> {
        &self.weights
    }

    fn params(&self) -> &[Parameter] {
        &self.params
    }

    fn multiple(&self) -> usize {
        self.multiple
    }

    fn levels(&self) -> &Levels<NX> {
        &self.levels
    }
}

/// The operations of a shooting system, generic over the model sizes (a
/// trait so that the const generics need not be repeated on every helper).
trait SystemOf<const NQ: usize, const NX: usize, const NU: usize> {
    type Mo: Model<NQ, NX, NU>;
    type E: Excitation<NU>;

    fn instance(&self, p: &[f64]) -> Result<(Self::Mo, Self::E, f64, Forcing), Failure>;
    fn segment_steps(&self) -> usize;
    fn n(&self) -> usize;
    fn weights(&self) -> &DVector<f64>;
    fn params(&self) -> &[Parameter];
    fn levels(&self) -> &Levels<NX>;

    /// The monodromy the stability and the test functions see: `M`
    /// itself, or `Q^T M Q` on a branch with linear invariants.
    fn effective(&self, m: &SMatrix<f64, NX, NX>) -> DMatrix<f64> {
        let levels = self.levels();
        if levels.is_empty() {
            to_dynamic(m)
        } else {
            levels.q.transpose() * to_dynamic(m) * &levels.q
        }
    }

    /// The multipliers of `m`: all of them, or on a branch with linear
    /// invariants those of `Q^T M Q`, then the trivial ones apart
    /// ([`LinearInvariants::split_multipliers`]).
    fn split(
        &self,
        m: &SMatrix<f64, NX, NX>,
    ) -> Result<(Vec<Multiplier>, Vec<Multiplier>), Failure> {
        let levels = self.levels();
        if levels.is_empty() {
            Ok((multipliers_of(m)?, Vec::new()))
        } else {
            levels
                .invariants
                .split_multipliers(m)
                .map_err(|e| Failure::Other(e.to_string()))
        }
    }

    /// The test functions of `m` (of `Q^T M Q` on a branch with linear
    /// invariants, whose trivial multipliers 1 would make `det(M - I)`
    /// and the bialternate product vanish everywhere).
    fn tests(&self, m: &SMatrix<f64, NX, NX>) -> Result<[f64; 3], Failure> {
        if self.levels().is_empty() {
            test_functions(m)
        } else {
            restricted_test_functions(&self.effective(m))
        }
    }

    /// The nontrivial multipliers of `m` ([`Self::split`]).
    fn multipliers(&self, m: &SMatrix<f64, NX, NX>) -> Result<Vec<Multiplier>, Failure> {
        Ok(self.split(m)?.0)
    }

    fn nodes(&self, y: &DVector<f64>) -> Vec<SVector<f64, NX>> {
        (0..self.n() / NX)
            .map(|i| SVector::from_fn(|r, _| y[i * NX + r]))
            .collect()
    }

    /// Segment start times and length for an orbit of `period`.
    fn segment_time(&self, period: f64, i: usize) -> (f64, f64) {
        let m = (self.n() / NX) as f64;
        (i as f64 * period / m, period / m)
    }

    /// The state-only flows of every segment.
    fn flows(
        &self,
        p: &[f64],
        nodes: &[SVector<f64, NX>],
    ) -> Result<Vec<SVector<f64, NX>>, Failure> {
        let (model, exc, period, _) = self.instance(p)?;
        nodes
            .iter()
            .enumerate()
            .map(|(i, x)| {
                let (t0, len) = self.segment_time(period, i);
                rk4_flow(&model, &exc, t0, len, x, self.segment_steps(), None)
                    .map_err(|e| Failure::from_analysis(&e))
            })
            .collect()
    }

    /// The variational matrix of segment `i` from `x`.
    fn segment_matrix(
        &self,
        model: &Self::Mo,
        exc: &Self::E,
        period: f64,
        i: usize,
        x: &SVector<f64, NX>,
    ) -> Result<(SVector<f64, NX>, SMatrix<f64, NX, NX>), Failure> {
        let (t0, len) = self.segment_time(period, i);
        let m = monodromy(model, exc, t0, len, x, self.segment_steps())
            .map_err(|e| Failure::from_analysis(&e))?;
        Ok((m.x_end, m.matrix))
    }

    /// `G`, its Jacobian and the monodromy at `y = (X, p...)`.
    fn evaluate(&self, y: &DVector<f64>) -> Result<Eval<NX>, Failure> {
        let n = self.n();
        let k = self.params().len();
        let m = n / NX;
        let nodes = self.nodes(y);
        let p: Vec<f64> = (0..k).map(|j| y[n + j]).collect();
        let (model, exc, period, _) = self.instance(&p)?;
        let mut residual = DVector::<f64>::zeros(n);
        let mut jacobian = DMatrix::<f64>::zeros(n, n + k);
        let mut segments = Vec::with_capacity(m);
        for (i, x) in nodes.iter().enumerate() {
            let (x_end, phi) = self.segment_matrix(&model, &exc, period, i, x)?;
            let next = (i + 1) % m;
            for r in 0..NX {
                residual[i * NX + r] = x_end[r] - nodes[next][r];
                for c in 0..NX {
                    jacobian[(i * NX + r, i * NX + c)] += phi[(r, c)];
                }
                jacobian[(i * NX + r, next * NX + r)] -= 1.0;
            }
            segments.push(phi);
        }
        for j in 0..k {
            let column = self.parameter_derivative(&p, j, &nodes)?;
            for r in 0..n {
                jacobian[(r, n + j)] = column[r];
            }
        }
        let mut defect = residual.amax();
        let levels = self.levels();
        if !levels.is_empty() {
            // `sum_i W^T G_i = W^T x_0 - W^T x_0 = 0` whatever the nodes:
            // the last segment's rows along `W` are replaced by the
            // levels `W^T x_0 = c`, its other rows rotated onto `Q`.
            let r = levels.values.len();
            let last = (m - 1) * NX;
            let g_last = residual.rows(last, NX).clone_owned();
            let j_last = jacobian.rows(last, NX).clone_owned();
            let qt = levels.q.transpose();
            residual.rows_mut(last, NX - r).copy_from(&(&qt * g_last));
            jacobian.rows_mut(last, NX - r).copy_from(&(&qt * j_last));
            for (j, c) in levels.values.iter().enumerate() {
                let row = last + NX - r + j;
                let w = levels.w.column(j);
                let level = w.dot(&nodes[0]) - c;
                residual[row] = level;
                defect = defect.max(level.abs());
                jacobian.row_mut(row).fill(0.0);
                for i in 0..NX {
                    jacobian[(row, i)] = w[i];
                }
            }
        }
        let monodromy = product(&segments);
        Ok(Eval {
            residual,
            jacobian,
            segments,
            monodromy,
            defect,
        })
    }

    /// `dG / dp_j` by central differences (module docs), forward when the
    /// lower value is rejected by the model.
    fn parameter_derivative(
        &self,
        p: &[f64],
        j: usize,
        nodes: &[SVector<f64, NX>],
    ) -> Result<Vec<f64>, Failure> {
        let scale = self.weights()[self.n() + j].recip().sqrt();
        let delta = 1e-6 * p[j].abs().max(scale);
        let mut hi = p.to_vec();
        hi[j] += delta;
        let mut lo = p.to_vec();
        lo[j] -= delta;
        let up = self.flows(&hi, nodes)?;
        let (down, width) = match self.flows(&lo, nodes) {
            Ok(d) => (d, 2.0 * delta),
            Err(Failure::Other(_)) => (self.flows(p, nodes)?, delta),
            Err(e) => return Err(e),
        };
        let mut column = Vec::with_capacity(self.n());
        for (u, d) in up.iter().zip(&down) {
            for r in 0..NX {
                column.push((u[r] - d[r]) / width);
            }
        }
        Ok(column)
    }

    /// [`Self::evaluate`] with the row of the test function `g` appended.
    fn evaluate_bordered(&self, y: &DVector<f64>, border: &Border) -> Result<Eval<NX>, Failure> {
        let base = self.evaluate(y)?;
        let n = self.n();
        let k = self.params().len();
        let nodes = self.nodes(y);
        let p: Vec<f64> = (0..k).map(|j| y[n + j]).collect();
        let g0 = border.g(&self.effective(&base.monodromy))?;
        let mut row = DVector::<f64>::zeros(n + k);
        {
            let (model, exc, period, _) = self.instance(&p)?;
            let sx = self.weights()[0].recip().sqrt() / (n as f64).sqrt();
            for (i, x) in nodes.iter().enumerate() {
                for c in 0..NX {
                    let h = 1e-6 * x[c].abs().max(sx);
                    let mut g = [0.0; 2];
                    for (s, sign) in [1.0, -1.0].iter().enumerate() {
                        let mut xp = *x;
                        xp[c] += sign * h;
                        let (_, phi) = self.segment_matrix(&model, &exc, period, i, &xp)?;
                        let mut segs = base.segments.clone();
                        segs[i] = phi;
                        g[s] = border.g(&self.effective(&product(&segs)))?;
                    }
                    row[i * NX + c] = (g[0] - g[1]) / (2.0 * h);
                }
            }
        }
        for j in 0..k {
            let scale = self.weights()[n + j].recip().sqrt();
            let h = 1e-6 * p[j].abs().max(scale);
            let mut g = [0.0; 2];
            for (s, sign) in [1.0, -1.0].iter().enumerate() {
                let mut q = p.clone();
                q[j] += sign * h;
                let (model, exc, period, _) = self.instance(&q)?;
                let segs = nodes
                    .iter()
                    .enumerate()
                    .map(|(i, x)| self.segment_matrix(&model, &exc, period, i, x).map(|s| s.1))
                    .collect::<Result<Vec<_>, _>>()?;
                g[s] = border.g(&self.effective(&product(&segs)))?;
            }
            row[n + j] = (g[0] - g[1]) / (2.0 * h);
        }
        let mut residual = DVector::<f64>::zeros(n + 1);
        residual.rows_mut(0, n).copy_from(&base.residual);
        residual[n] = g0;
        let mut jacobian = DMatrix::<f64>::zeros(n + 1, n + k);
        jacobian.rows_mut(0, n).copy_from(&base.jacobian);
        jacobian.row_mut(n).copy_from(&row.transpose());
        Ok(Eval {
            residual,
            jacobian,
            segments: base.segments,
            monodromy: base.monodromy,
            defect: base.defect,
        })
    }

    /// Newton's method on `G = 0` (and `g = 0` with a border) with the
    /// linear constraint `row . (y - anchor) = 0`, from `anchor`.
    fn correct(
        &self,
        anchor: &DVector<f64>,
        row: &DVector<f64>,
        border: Option<&Border>,
        options: &ContinuationOptions,
    ) -> Result<(DVector<f64>, Eval<NX>, usize), Failure> {
        let n = self.n();
        let dim = anchor.len();
        let mut y = anchor.clone();
        let mut last = f64::INFINITY;
        for iteration in 0..=options.max_newton_iterations {
            let ev = match border {
                Some(b) => self.evaluate_bordered(&y, b)?,
                None => self.evaluate(&y)?,
            };
            let xmax = y.rows(0, n).amax();
            if xmax > options.max_state {
                return Err(Failure::Escape(format!(
                    "a state reached {xmax:e}, above max_state {:e}",
                    options.max_state
                )));
            }
            let g_norm = ev.defect;
            let test_ok = border.is_none() || ev.residual[n].abs() <= options.test_tolerance;
            let constraint = row.dot(&(&y - anchor));
            let constraint_ok = constraint.abs() <= 1e-12 * (1.0 + row.amax() * y.amax());
            if g_norm <= options.tolerance * (1.0 + xmax) && test_ok && constraint_ok {
                return Ok((y, ev, iteration));
            }
            if !g_norm.is_finite() {
                return Err(Failure::Escape("non-finite residual".into()));
            }
            if iteration == options.max_newton_iterations {
                break;
            }
            // Divergence: the residual grew by 100 over the last step.
            if g_norm > 100.0 * last && iteration > 1 {
                return Err(Failure::Other(format!(
                    "newton diverged (residual {g_norm:e})"
                )));
            }
            last = g_norm;
            let rows = ev.residual.len();
            let mut a = DMatrix::<f64>::zeros(rows + 1, dim);
            a.rows_mut(0, rows).copy_from(&ev.jacobian);
            a.row_mut(rows).copy_from(&row.transpose());
            let mut rhs = DVector::<f64>::zeros(rows + 1);
            rhs.rows_mut(0, rows).copy_from(&(-&ev.residual));
            rhs[rows] = -constraint;
            let dy = crate::dense::solve_vector(a, &rhs)
                .filter(|s| s.iter().all(|v| v.is_finite()))
                .ok_or_else(|| Failure::Other("singular corrector matrix".into()))?;
            y += dy;
        }
        Err(Failure::Other(format!(
            "corrector not converged in {} iterations",
            options.max_newton_iterations
        )))
    }

    /// The unit tangent at a converged point, oriented by `previous`
    /// (solves `[J; (W previous)^T] t = e_last`).
    fn tangent(&self, ev: &Eval<NX>, previous: &DVector<f64>) -> Result<DVector<f64>, Failure> {
        let rows = ev.jacobian.nrows();
        let dim = ev.jacobian.ncols();
        let mut a = DMatrix::<f64>::zeros(rows + 1, dim);
        a.rows_mut(0, rows).copy_from(&ev.jacobian);
        let wp = self.weights().component_mul(previous);
        a.row_mut(rows).copy_from(&wp.transpose());
        let mut rhs = DVector::<f64>::zeros(rows + 1);
        rhs[rows] = 1.0;
        let t = crate::dense::solve_vector(a, &rhs)
            .filter(|s| s.iter().all(|v| v.is_finite()))
            .ok_or_else(|| Failure::Other("singular tangent system".into()))?;
        Ok(self.normalize(t))
    }

    /// The null vector of the Jacobian (its smallest right singular
    /// vector), unit in the weighted norm.
    fn null_tangent(&self, ev: &Eval<NX>) -> Result<DVector<f64>, Failure> {
        let dim = ev.jacobian.ncols();
        let mut a = DMatrix::<f64>::zeros(dim, dim);
        a.rows_mut(0, ev.jacobian.nrows()).copy_from(&ev.jacobian);
        let svd = crate::dense::svd(a, false, true, 1000 * dim * dim + 1000)
            .ok_or_else(|| Failure::Other("singular value iteration did not converge".into()))?;
        let v_t = svd
            .v_t
            .as_ref()
            .ok_or_else(|| Failure::Other("no singular vectors".into()))?;
        let mut k = 0;
        for (i, s) in svd.singular_values.iter().enumerate() {
            if *s < svd.singular_values[k] {
                k = i;
            }
        }
        Ok(self.normalize(v_t.row(k).transpose()))
    }

    fn norm(&self, v: &DVector<f64>) -> f64 {
        v.iter()
            .zip(self.weights().iter())
            .map(|(a, w)| a * a * w)
            .sum::<f64>()
            .sqrt()
    }

    fn dot(&self, a: &DVector<f64>, b: &DVector<f64>) -> f64 {
        a.iter()
            .zip(b.iter())
            .zip(self.weights().iter())
            .map(|((a, b), w)| a * b * w)
            .sum()
    }

    fn normalize(&self, v: DVector<f64>) -> DVector<f64> {
        let n = self.norm(&v);
        v / n
    }

    /// The orbit measures from `x0` at `p` (module docs).
    fn measures(&self, p: &[f64], x0: &SVector<f64, NX>) -> Result<Vec<StateMeasure>, Failure> {
        let (model, exc, _, forcing) = self.instance(p)?;
        let steps_per_excitation = self.segment_steps() * (self.n() / NX) / self.multiple();
        let periods = if self.multiple() % 2 == 0 {
            self.multiple()
        } else {
            2 * self.multiple()
        };
        let total = steps_per_excitation * periods;
        let duration = periods as f64 / forcing.frequency_hz;
        let mut sums = [[Complex::new(0.0, 0.0); 2]; NX];
        let mut mean = [0.0; NX];
        let mut lo = [f64::INFINITY; NX];
        let mut hi = [f64::NEG_INFINITY; NX];
        let mut sample = |j: usize, x: &SVector<f64, NX>| {
            let phase = 2.0 * std::f64::consts::PI * j as f64 / steps_per_excitation as f64;
            let e1 = Complex::from_polar(1.0, -phase);
            let e2 = Complex::from_polar(1.0, -0.5 * phase);
            for r in 0..NX {
                sums[r][0] += e1 * x[r];
                sums[r][1] += e2 * x[r];
                mean[r] += x[r];
                lo[r] = lo[r].min(x[r]);
                hi[r] = hi[r].max(x[r]);
            }
        };
        rk4_flow(
            &model,
            &exc,
            0.0,
            duration,
            x0,
            total,
            Some(&mut sample as &mut dyn FnMut(usize, &SVector<f64, NX>)),
        )
        .map_err(|e| Failure::from_analysis(&e))?;
        let count = total as f64;
        Ok((0..NX)
            .map(|r| StateMeasure {
                name: <Self::Mo as Model<NQ, NX, NU>>::STATE_NAMES[r],
                mean: mean[r] / count,
                peak_to_peak: hi[r] - lo[r],
                first_harmonic: 2.0 * sums[r][0].norm() / count,
                half_harmonic: 2.0 * sums[r][1].norm() / count,
            })
            .collect())
    }

    fn multiple(&self) -> usize;

    /// `x(qT / 2) - x(0)` of the orbit at `y`: zero when an orbit of even
    /// period multiple has half its period.
    fn half_period_defect(&self, y: &DVector<f64>) -> Result<SVector<f64, NX>, Failure> {
        let n = self.n();
        let k = self.params().len();
        let p: Vec<f64> = (0..k).map(|j| y[n + j]).collect();
        let (model, exc, period, _) = self.instance(&p)?;
        let x0 = self.nodes(y)[0];
        let steps = self.segment_steps() * (n / NX) / 2;
        let half = rk4_flow(&model, &exc, 0.0, 0.5 * period, &x0, steps, None)
            .map_err(|e| Failure::from_analysis(&e))?;
        Ok(half - x0)
    }
}

/// A scalar test function of a corrected point and its monodromy.
type TestFn<'t, const NX: usize> = dyn Fn(&DVector<f64>, &SMatrix<f64, NX, NX>) -> Option<f64> + 't;

/// A callback that sees the state at the start of every RK4 step.
type Sampler<'s, const NX: usize> = &'s mut dyn FnMut(usize, &SVector<f64, NX>);

/// `Phi_(m-1) ... Phi_0`.
fn product<const NX: usize>(segments: &[SMatrix<f64, NX, NX>]) -> SMatrix<f64, NX, NX> {
    let mut m = SMatrix::<f64, NX, NX>::identity();
    for s in segments {
        m = s * m;
    }
    m
}

/// State-only RK4 over `steps` steps from `t0` over `len`; `sample`
/// sees the state at the start of every step.
fn rk4_flow<Mo, E, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    excitation: &E,
    t0: f64,
    len: f64,
    x0: &SVector<f64, NX>,
    steps: usize,
    mut sample: Option<Sampler<'_, NX>>,
) -> Result<SVector<f64, NX>, AnalysisError>
where
    Mo: Model<NQ, NX, NU>,
    E: Excitation<NU>,
{
    let h = len / steps as f64;
    let mut x = *x0;
    for n in 0..steps {
        if let Some(s) = sample.as_mut() {
            s(n, &x);
        }
        let t = t0 + n as f64 * h;
        let u1 = excitation.sample(t);
        let u2 = excitation.sample(t + 0.5 * h);
        let u4 = excitation.sample(t + h);
        let k1 = model.rhs(&x, &u1);
        let k2 = model.rhs(&(x + k1 * (0.5 * h)), &u2);
        let k3 = model.rhs(&(x + k2 * (0.5 * h)), &u2);
        let k4 = model.rhs(&(x + k3 * h), &u4);
        x += (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0);
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return Err(AnalysisError::Integration(IntegrationError::NonFinite {
                t: t + h,
                component: Mo::STATE_NAMES.get(i).copied().unwrap_or("?"),
            }));
        }
    }
    Ok(x)
}

// ---------------------------------------------------------------------------
// Following a curve
// ---------------------------------------------------------------------------

/// A converged point of a curve.
#[derive(Debug, Clone)]
struct Accepted<const NX: usize> {
    y: DVector<f64>,
    monodromy: SMatrix<f64, NX, NX>,
    tangent: DVector<f64>,
    iterations: usize,
    arclength: f64,
}

/// A located zero of a test function, before it becomes a [`Bifurcation`].
#[derive(Debug, Clone)]
struct Located<const NX: usize> {
    kind: BifurcationKind,
    y: DVector<f64>,
    monodromy: SMatrix<f64, NX, NX>,
    after: usize,
    located: bool,
    iterations: usize,
    sigma: f64,
}

/// The test functions `[psi_F, psi_PD, psi_NS]` of a monodromy matrix.
fn test_functions<const NX: usize>(m: &SMatrix<f64, NX, NX>) -> Result<[f64; 3], Failure> {
    restricted_test_functions(&to_dynamic(m))
}

/// [`test_functions`] of a dense monodromy, such as a restricted one
/// `Q^T M Q`.
fn restricted_test_functions(m: &DMatrix<f64>) -> Result<[f64; 3], Failure> {
    let d = m.nrows();
    let id = DMatrix::<f64>::identity(d, d);
    let fold = (m - &id).determinant();
    let pd = (m + &id).determinant();
    let mu = dense_eigenvalues(m, "monodromy matrix").map_err(|e| Failure::Other(e.to_string()))?;
    let mut ns = Complex::new(1.0, 0.0);
    for i in 0..mu.len() {
        for j in i + 1..mu.len() {
            ns *= mu[i] * mu[j] - 1.0;
        }
    }
    Ok([fold, pd, ns.re])
}

const KINDS: [BifurcationKind; 3] = [
    BifurcationKind::Fold,
    BifurcationKind::PeriodDoubling,
    BifurcationKind::NeimarkSacker,
];

fn enabled(detect: &Detect, kind: BifurcationKind) -> bool {
    match kind {
        BifurcationKind::Fold => detect.folds,
        BifurcationKind::PeriodDoubling => detect.period_doublings,
        BifurcationKind::NeimarkSacker => detect.neimark_sacker,
    }
}

/// The multiplier of `kind` on the unit circle: the real one nearest
/// `+1` or `-1`, or the complex one (positive imaginary part) of modulus
/// nearest one. `None` when a Neimark-Sacker candidate has no complex pair within
/// `1e-6` of the unit circle (a neutral saddle).
fn critical(kind: BifurcationKind, multipliers: &[Multiplier]) -> Option<Multiplier> {
    let nearest = |f: &dyn Fn(&Multiplier) -> f64| {
        multipliers
            .iter()
            .copied()
            .min_by(|a, b| f(a).total_cmp(&f(b)))
    };
    match kind {
        BifurcationKind::Fold => nearest(&|m| (m.re - 1.0).hypot(m.im)),
        BifurcationKind::PeriodDoubling => nearest(&|m| (m.re + 1.0).hypot(m.im)),
        BifurcationKind::NeimarkSacker => {
            let imag_floor = 1e-9;
            let m = multipliers
                .iter()
                .copied()
                .filter(|m| m.im > imag_floor)
                .min_by(|a, b| (a.modulus - 1.0).abs().total_cmp(&(b.modulus - 1.0).abs()))?;
            ((m.modulus - 1.0).abs() < 1e-6).then_some(m)
        }
    }
}

/// How a curve is followed.
struct Follow<'o, const NX: usize> {
    options: &'o ContinuationOptions,
    /// `[lo, hi]` of every parameter.
    ranges: Vec<(f64, f64)>,
    /// The shift of the test function `g` on a two-parameter curve.
    border_shift: Option<f64>,
    detect: bool,
    /// On a period-doubled branch: stop where it returns to the orbit of
    /// half its period.
    rejoin: bool,
}

struct Followed<const NX: usize> {
    points: Vec<Accepted<NX>>,
    found: Vec<Located<NX>>,
    stop: StopReason,
}

impl<const NX: usize> Follow<'_, NX> {
    /// Follows the curve from `start` (not included in the result) in the
    /// direction of its tangent; `index0` is the index of `start` in the
    /// caller's list.
    fn run<S, const NQ: usize, const NU: usize>(
        &self,
        sys: &S,
        start: Accepted<NX>,
        index0: usize,
    ) -> Followed<NX>
    where
        S: SystemOf<NQ, NX, NU>,
    {
        let o = self.options;
        let n = sys.n();
        let mut border = match self.border_shift {
            Some(shift) => match Border::at(&sys.effective(&start.monodromy), shift) {
                Ok(b) => Some(b),
                Err(f) => {
                    return Followed {
                        points: Vec::new(),
                        found: Vec::new(),
                        stop: StopReason::StepUnderflow {
                            parameter: start.y[n],
                            step: o.initial_step,
                            reason: f.text().to_owned(),
                        },
                    }
                }
            },
            None => None,
        };
        let mut points: Vec<Accepted<NX>> = Vec::new();
        let mut found = Vec::new();
        let mut current = start;
        let mut ds = o.initial_step;
        let mut last_failure: Option<Failure> = None;
        loop {
            if index0 + 1 + points.len() >= o.max_points {
                return Followed {
                    stop: StopReason::MaxPoints {
                        points: index0 + 1 + points.len(),
                    },
                    points,
                    found,
                };
            }
            if ds < o.min_step {
                let parameter = current.y[n];
                let stop = match last_failure {
                    Some(Failure::Escape(reason)) => StopReason::Escape { parameter, reason },
                    other => StopReason::StepUnderflow {
                        parameter,
                        step: ds,
                        reason: other.map_or_else(String::new, |f| f.text().to_owned()),
                    },
                };
                return Followed {
                    points,
                    found,
                    stop,
                };
            }
            let anchor = &current.y + &current.tangent * ds;
            let row = sys.weights().component_mul(&current.tangent);
            let trial = sys
                .correct(&anchor, &row, border.as_ref(), o)
                .and_then(|(y, ev, it)| {
                    let t = sys.tangent(&ev, &current.tangent)?;
                    let cos = sys.dot(&t, &current.tangent);
                    if cos < o.min_tangent_cosine {
                        return Err(Failure::Other(format!(
                            "the tangent turned too far (cos {})",
                            crate::number::Shortest(cos)
                        )));
                    }
                    Ok(Accepted {
                        arclength: current.arclength + ds,
                        y,
                        monodromy: ev.monodromy,
                        tangent: t,
                        iterations: it,
                    })
                });
            let next = match trial {
                Ok(p) => p,
                Err(f) => {
                    last_failure = Some(f);
                    ds *= 0.5;
                    continue;
                }
            };
            // A parameter that left its range: land on the bound.
            let left = (0..self.ranges.len()).find_map(|j| {
                let (lo, hi) = self.ranges[j];
                let v = next.y[n + j];
                if v > hi {
                    Some((j, hi))
                } else if v < lo {
                    Some((j, lo))
                } else {
                    None
                }
            });
            let index = index0 + points.len();
            if let Some((j, bound)) = left {
                let pa = current.y[n + j];
                let pb = next.y[n + j];
                let lambda = (bound - pa) / (pb - pa);
                let mut anchor = &current.y + (&next.y - &current.y) * lambda;
                anchor[n + j] = bound;
                let mut row = DVector::<f64>::zeros(anchor.len());
                row[n + j] = 1.0;
                match sys.correct(&anchor, &row, border.as_ref(), o) {
                    Ok((y, ev, it)) => {
                        if self.detect {
                            for l in self.detect_between(sys, &current, &next, index) {
                                let v = l.y[n];
                                if v >= self.ranges[0].0 && v <= self.ranges[0].1 {
                                    found.push(l);
                                }
                            }
                        }
                        let tangent = sys
                            .tangent(&ev, &current.tangent)
                            .unwrap_or_else(|_| current.tangent.clone());
                        let arclength = current.arclength + sys.norm(&(&y - &current.y));
                        points.push(Accepted {
                            y,
                            monodromy: ev.monodromy,
                            tangent,
                            iterations: it,
                            arclength,
                        });
                        return Followed {
                            points,
                            found,
                            stop: StopReason::RangeLeft {
                                parameter: sys.params()[j].name().to_owned(),
                                bound,
                            },
                        };
                    }
                    Err(f) => {
                        last_failure = Some(f);
                        ds *= 0.5;
                        continue;
                    }
                }
            }
            if next.y.rows(0, n).amax() > o.max_state {
                return Followed {
                    stop: StopReason::Escape {
                        parameter: next.y[n],
                        reason: format!("a state exceeded max_state {:e}", o.max_state),
                    },
                    points,
                    found,
                };
            }
            if self.detect {
                let located = self.detect_between(sys, &current, &next, index);
                if self.rejoin {
                    // Through the orbit of half its period the branch goes
                    // on as the half-period shift of itself: the defect
                    // `x(qT / 2) - x(0)` reverses. (The doubled map's
                    // multiplier only touches +1 there, so `det(M - I)`
                    // keeps its sign.)
                    if let Some(l) = self.rejoin_between(sys, &current, &next, index) {
                        found.extend(located.into_iter().filter(|x| x.sigma < l.sigma));
                        let arclength = current.arclength + l.sigma;
                        let parameter = l.y[n];
                        points.push(Accepted {
                            y: l.y,
                            monodromy: l.monodromy,
                            tangent: current.tangent.clone(),
                            iterations: 0,
                            arclength,
                        });
                        return Followed {
                            points,
                            found,
                            stop: StopReason::Rejoined { parameter },
                        };
                    }
                }
                found.extend(located);
            }
            if let Some(b) = border.as_mut() {
                if let Ok(nb) = Border::at(&sys.effective(&next.monodromy), b.shift) {
                    *b = nb;
                }
            }
            if next.iterations <= o.quick_iterations {
                ds = (ds * o.growth).min(o.max_step);
            }
            last_failure = None;
            points.push(next.clone());
            current = next;
        }
    }

    /// Sign changes of the test functions between `a` and `b`, located.
    fn detect_between<S, const NQ: usize, const NU: usize>(
        &self,
        sys: &S,
        a: &Accepted<NX>,
        b: &Accepted<NX>,
        after: usize,
    ) -> Vec<Located<NX>>
    where
        S: SystemOf<NQ, NX, NU>,
    {
        let (Ok(ta), Ok(tb)) = (sys.tests(&a.monodromy), sys.tests(&b.monodromy)) else {
            return Vec::new();
        };
        let mut out = Vec::new();
        for (k, kind) in KINDS.iter().enumerate() {
            if !enabled(&self.options.detect, *kind) {
                continue;
            }
            if ta[k] == 0.0 || tb[k] == 0.0 || ta[k].signum() == tb[k].signum() {
                continue;
            }
            if let Some(l) = self.locate(sys, a, b, k, ta[k], tb[k], after) {
                let keep = match sys.multipliers(&l.monodromy) {
                    Ok(m) => critical(*kind, &m).is_some(),
                    Err(_) => false,
                };
                if keep {
                    out.push(l);
                }
            }
        }
        crate::order::sort_by(&mut out, |x, y| x.sigma.total_cmp(&y.sigma));
        out
    }

    /// The point between `a` and `b` where the half-period defect
    /// reverses, located.
    fn rejoin_between<S, const NQ: usize, const NU: usize>(
        &self,
        sys: &S,
        a: &Accepted<NX>,
        b: &Accepted<NX>,
        after: usize,
    ) -> Option<Located<NX>>
    where
        S: SystemOf<NQ, NX, NU>,
    {
        let da = sys.half_period_defect(&a.y).ok()?;
        let db = sys.half_period_defect(&b.y).ok()?;
        let (fa, fb) = (da.dot(&da), da.dot(&db));
        if !(fa > 0.0 && fb < 0.0) {
            return None;
        }
        let test = |y: &DVector<f64>, _: &SMatrix<f64, NX, NX>| {
            sys.half_period_defect(y).ok().map(|d| da.dot(&d))
        };
        let l = self.locate_by(
            sys,
            a,
            b,
            BifurcationKind::PeriodDoubling,
            fa,
            fb,
            after,
            &test,
        )?;
        // A reversal through zero, not a turn of the defect.
        let dl = sys.half_period_defect(&l.y).ok()?;
        (dl.amax() <= 1e-3 * da.amax().max(db.amax())).then_some(l)
    }

    /// Illinois regula falsi on the arclength from `a` toward `b` on the
    /// test function `k`.
    #[allow(clippy::too_many_arguments)]
    fn locate<S, const NQ: usize, const NU: usize>(
        &self,
        sys: &S,
        a: &Accepted<NX>,
        b: &Accepted<NX>,
        k: usize,
        fa: f64,
        fb: f64,
        after: usize,
    ) -> Option<Located<NX>>
    where
        S: SystemOf<NQ, NX, NU>,
    {
        let test = |_: &DVector<f64>, m: &SMatrix<f64, NX, NX>| sys.tests(m).ok().map(|t| t[k]);
        self.locate_by(sys, a, b, KINDS[k], fa, fb, after, &test)
    }

    /// Illinois regula falsi on the arclength from `a` toward `b` on the
    /// scalar `test` of a corrected point and its monodromy.
    #[allow(clippy::too_many_arguments)]
    fn locate_by<S, const NQ: usize, const NU: usize>(
        &self,
        sys: &S,
        a: &Accepted<NX>,
        b: &Accepted<NX>,
        kind: BifurcationKind,
        fa: f64,
        fb: f64,
        after: usize,
        test: &TestFn<'_, NX>,
    ) -> Option<Located<NX>>
    where
        S: SystemOf<NQ, NX, NU>,
    {
        let o = self.options;
        let row = sys.weights().component_mul(&a.tangent);
        let (mut s0, mut f0) = (0.0, fa);
        let (mut s1, mut f1) = (sys.dot(&(&b.y - &a.y), &a.tangent), fb);
        let mut side = 0i8;
        let mut best: Option<(f64, f64, DVector<f64>, SMatrix<f64, NX, NX>)> = None;
        let mut iterations = 0;
        let mut located = false;
        for _ in 0..o.max_location_iterations {
            if (s1 - s0).abs() <= o.location_tolerance {
                located = true;
                break;
            }
            let mut s = (s0 * f1 - s1 * f0) / (f1 - f0);
            if !(s.is_finite() && (s - s0) * (s - s1) < 0.0) {
                s = 0.5 * (s0 + s1);
            }
            iterations += 1;
            let anchor = &a.y + &a.tangent * s;
            let Ok((y, ev, _)) = sys.correct(&anchor, &row, None, o) else {
                break;
            };
            let Some(f) = test(&y, &ev.monodromy) else {
                break;
            };
            if best.as_ref().map_or(true, |b| f.abs() <= b.1.abs()) {
                best = Some((s, f, y, ev.monodromy));
            }
            if f == 0.0 {
                located = true;
                break;
            }
            if f.signum() == f1.signum() {
                s1 = s;
                f1 = f;
                if side == -1 {
                    f0 *= 0.5;
                }
                side = -1;
            } else {
                s0 = s;
                f0 = f;
                if side == 1 {
                    f1 *= 0.5;
                }
                side = 1;
            }
        }
        let (sigma, _, y, monodromy) = best?;
        Some(Located {
            kind,
            y,
            monodromy,
            after,
            located,
            iterations,
            sigma,
        })
    }
}

fn multipliers_of<const NX: usize>(m: &SMatrix<f64, NX, NX>) -> Result<Vec<Multiplier>, Failure> {
    floquet_multipliers(m).map_err(|e| Failure::Other(e.to_string()))
}

fn max_modulus(m: &[Multiplier]) -> f64 {
    m.first().map_or(0.0, |m| m.modulus)
}

// ---------------------------------------------------------------------------
// Entry points
// ---------------------------------------------------------------------------

fn check_finite(name: &'static str, value: f64) -> Result<(), ContinuationError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ContinuationError::InvalidSetting {
            name,
            value,
            reason: "must be finite",
        })
    }
}

fn check_range(from: f64, to: f64) -> Result<(), ContinuationError> {
    check_finite("from", from)?;
    check_finite("to", to)?;
    if from == to {
        return Err(ContinuationError::InvalidSetting {
            name: "to",
            value: to,
            reason: "must differ from `from`",
        });
    }
    Ok(())
}

fn sorted(a: f64, b: f64) -> (f64, f64) {
    (a.min(b), a.max(b))
}

/// The value of `parameter` in `model` under `forcing`.
fn value_of<Mo, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    forcing: &Forcing,
    parameter: &Parameter,
) -> Result<f64, ContinuationError>
where
    Mo: Model<NQ, NX, NU>,
{
    Ok(match parameter {
        Parameter::Frequency => forcing.frequency_hz,
        Parameter::Amplitude => forcing.amplitude,
        Parameter::Model(name) => model.param(name)?,
    })
}

/// The RK4 steps per excitation period (module docs, "Discretization").
fn steps_rule<Mo, E, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    excitation: &E,
    period: f64,
    guess: &SVector<f64, NX>,
    options: &ContinuationOptions,
) -> Result<usize, ContinuationError>
where
    Mo: Model<NQ, NX, NU>,
    E: Excitation<NU>,
{
    // The rule of the Floquet analyses, so that one segment is the same
    // discrete map as theirs.
    let rule = SpectralRk4 {
        steps_per_period: options.steps_per_period,
        max_h_lambda: options.max_h_lambda,
        max_steps_per_period: options.max_steps_per_period,
    };
    let steps = steps_per_period(model, excitation, period, guess, &rule)?;
    Ok(steps.div_ceil(options.segments) * options.segments)
}

fn weights(n: usize, state_scale: f64, parameter_scales: &[f64]) -> DVector<f64> {
    let mut w = DVector::<f64>::from_element(
        n + parameter_scales.len(),
        1.0 / (n as f64 * state_scale * state_scale),
    );
    for (j, s) in parameter_scales.iter().enumerate() {
        w[n + j] = 1.0 / (s * s);
    }
    w
}

/// Nodes of the orbit through `x0` at `p`: `x0` and its flow to every
/// segment start.
fn chain<S, const NQ: usize, const NX: usize, const NU: usize>(
    sys: &S,
    p: &[f64],
    x0: &SVector<f64, NX>,
) -> Result<Vec<SVector<f64, NX>>, Failure>
where
    S: SystemOf<NQ, NX, NU>,
{
    let m = sys.n() / NX;
    let (model, exc, period, _) = sys.instance(p)?;
    let mut nodes = vec![*x0];
    for i in 0..m - 1 {
        let (t0, len) = sys.segment_time(period, i);
        let next = rk4_flow(&model, &exc, t0, len, &nodes[i], sys.segment_steps(), None)
            .map_err(|e| Failure::from_analysis(&e))?;
        nodes.push(next);
    }
    Ok(nodes)
}

fn stack<const NX: usize>(nodes: &[SVector<f64, NX>], p: &[f64]) -> DVector<f64> {
    let mut y = DVector::<f64>::zeros(nodes.len() * NX + p.len());
    for (i, x) in nodes.iter().enumerate() {
        for r in 0..NX {
            y[i * NX + r] = x[r];
        }
    }
    for (j, v) in p.iter().enumerate() {
        y[nodes.len() * NX + j] = *v;
    }
    y
}

/// A [`ContinuationPoint`] from a converged point of a one-parameter
/// system.
fn point_of<S, const NQ: usize, const NX: usize, const NU: usize>(
    sys: &S,
    a: &Accepted<NX>,
) -> Result<ContinuationPoint<NX>, Failure>
where
    S: SystemOf<NQ, NX, NU>,
{
    let n = sys.n();
    let p = [a.y[n]];
    let (_, _, period, forcing) = sys.instance(&p)?;
    let nodes = sys.nodes(&a.y);
    let (multipliers, trivial_multipliers) = sys.split(&a.monodromy)?;
    let max_modulus = max_modulus(&multipliers);
    let residual = shooting_residual(sys, &p, period, &nodes)?;
    let scale = nodes[0].amax().max(1.491_668_146_240_041_3e-154);
    Ok(ContinuationPoint {
        parameter: a.y[n],
        frequency_hz: forcing.frequency_hz,
        amplitude: forcing.amplitude,
        period_s: period,
        state: nodes[0].iter().copied().collect(),
        measures: sys.measures(&p, &nodes[0])?,
        multipliers,
        trivial_multipliers,
        max_modulus,
        stable: max_modulus < 1.0,
        arclength: a.arclength,
        iterations: a.iterations,
        residual,
        relative_residual: if residual == 0.0 {
            0.0
        } else {
            residual / scale
        },
        nodes,
    })
}

/// The largest defect `|flow(x_i) - x_(i+1)|` of the shooting nodes
/// (the last segment closing on the first node).
fn shooting_residual<S, const NQ: usize, const NX: usize, const NU: usize>(
    sys: &S,
    p: &[f64],
    period: f64,
    nodes: &[SVector<f64, NX>],
) -> Result<f64, Failure>
where
    S: SystemOf<NQ, NX, NU>,
{
    let (model, exc, _, _) = sys.instance(p)?;
    let m = nodes.len();
    let mut residual: f64 = 0.0;
    for (i, x) in nodes.iter().enumerate() {
        let (t0, len) = sys.segment_time(period, i);
        let end = rk4_flow(&model, &exc, t0, len, x, sys.segment_steps(), None)
            .map_err(|e| Failure::from_analysis(&e))?;
        residual = residual.max((end - nodes[(i + 1) % m]).amax());
    }
    Ok(residual)
}

fn bifurcation_of<S, const NQ: usize, const NX: usize, const NU: usize>(
    sys: &S,
    l: &Located<NX>,
) -> Result<Bifurcation<NX>, Failure>
where
    S: SystemOf<NQ, NX, NU>,
{
    let n = sys.n();
    let (_, _, _, forcing) = sys.instance(&[l.y[n]])?;
    let nodes = sys.nodes(&l.y);
    let (multipliers, trivial_multipliers) = sys.split(&l.monodromy)?;
    let critical = critical(l.kind, &multipliers)
        .ok_or_else(|| Failure::Other("no critical multiplier".into()))?;
    Ok(Bifurcation {
        kind: l.kind,
        parameter: l.y[n],
        frequency_hz: forcing.frequency_hz,
        amplitude: forcing.amplitude,
        state: nodes[0].iter().copied().collect(),
        measures: sys.measures(&[l.y[n]], &nodes[0])?,
        multipliers,
        trivial_multipliers,
        critical,
        after_point: l.after,
        located: l.located,
        iterations: l.iterations,
        nodes,
    })
}

/// Turns followed points into a branch's points and bifurcations; a
/// point whose measures fail ends the branch there as an escape.
fn assemble<S, const NQ: usize, const NX: usize, const NU: usize>(
    sys: &S,
    first: Vec<Accepted<NX>>,
    followed: Followed<NX>,
) -> (Vec<ContinuationPoint<NX>>, Vec<Bifurcation<NX>>, StopReason)
where
    S: SystemOf<NQ, NX, NU>,
{
    let mut stop = followed.stop;
    let mut points = Vec::new();
    for a in first.iter().chain(followed.points.iter()) {
        match point_of(sys, a) {
            Ok(p) => points.push(p),
            Err(f) => {
                stop = StopReason::Escape {
                    parameter: a.y[sys.n()],
                    reason: f.text().to_owned(),
                };
                break;
            }
        }
    }
    let bifurcations = followed
        .found
        .iter()
        .filter(|l| l.after + 1 < points.len())
        .filter_map(|l| bifurcation_of(sys, l).ok())
        .collect();
    (points, bifurcations, stop)
}

/// Continues the periodic orbits of `model` under the excitations
/// `family(frequency_hz, amplitude)` (period `1 / frequency_hz`) in
/// `parameter` from `from` to `to`, the other excitation parameter from
/// `forcing` (module docs).
///
/// The first orbit is found at `from` by shooting from the state after
/// [`ContinuationOptions::transient_periods`] periods of integration from
/// `guess`, or, when that fails, from `guess` itself. The branch starts in
/// the direction of `to` and ends with a [`StopReason`].
///
/// # Errors
/// [`ContinuationError::InvalidSetting`] or [`ContinuationError::TooLarge`]
/// for invalid options, range or forcing;
/// [`ContinuationError::Param`] for an unknown model parameter;
/// [`ContinuationError::Analysis`] when the step rule needs more steps
/// than allowed; [`ContinuationError::StartNotConverged`] when no first
/// orbit is found.
#[allow(clippy::too_many_arguments)]
pub fn continue_orbits<Mo, E, F, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    family: F,
    forcing: Forcing,
    parameter: &Parameter,
    from: f64,
    to: f64,
    guess: &SVector<f64, NX>,
    options: &ContinuationOptions,
) -> Result<Branch<NX>, ContinuationError>
where
    Mo: Model<NQ, NX, NU> + Clone,
    E: Excitation<NU>,
    F: Fn(f64, f64) -> E,
{
    options.validate()?;
    check_range(from, to)?;
    check_finite("frequency_hz", forcing.frequency_hz)?;
    check_finite("amplitude", forcing.amplitude)?;
    if guess.iter().any(|v| !v.is_finite()) {
        return Err(ContinuationError::InvalidSetting {
            name: "guess",
            value: f64::NAN,
            reason: "must be finite",
        });
    }
    value_of(model, &forcing, parameter)?;
    let n = options.segments * NX;
    let parameter_scale = options.parameter_scale.unwrap_or((to - from).abs());
    let mut sys = System {
        model,
        family: &family,
        forcing,
        params: vec![parameter.clone()],
        multiple: 1,
        segments: options.segments,
        steps: 1,
        weights: weights(n, 1.0, &[parameter_scale]),
        levels: Levels::none(),
    };
    let start_error = |reason: String| ContinuationError::StartNotConverged {
        parameter: parameter.name().to_owned(),
        value: from,
        reason,
    };
    let (m0, e0, period, _) = SystemOf::<NQ, NX, NU>::instance(&sys, &[from])
        .map_err(|f| start_error(f.text().into()))?;
    sys.steps = steps_rule(&m0, &e0, period, guess, options)?;
    if sys.steps > options.max_steps_per_period {
        return Err(ContinuationError::TooLarge {
            name: "steps_per_period",
            value: sys.steps,
            limit: options.max_steps_per_period,
        });
    }
    let mut starts = Vec::with_capacity(2);
    if options.transient_periods > 0 {
        if let Ok(x) = rk4_flow(
            &m0,
            &e0,
            0.0,
            period * options.transient_periods as f64,
            guess,
            sys.steps * options.transient_periods,
            None,
        ) {
            starts.push(x);
        }
    }
    starts.push(*guess);
    let mut row = DVector::<f64>::zeros(n + 1);
    row[n] = 1.0;
    let mut first_error = None;
    let mut start = None;
    for x in &starts {
        // The shooting keeps the levels of its start (which the transient
        // conserved).
        sys.levels = Levels::detect(&m0, &e0, x);
        let attempt = chain(&sys, &[from], x).and_then(|nodes| {
            let anchor = stack(&nodes, &[from]);
            sys.correct(&anchor, &row, None, options)
        });
        match attempt {
            Ok(s) => {
                start = Some(s);
                break;
            }
            Err(f) => {
                first_error.get_or_insert(f);
            }
        }
    }
    let Some((y0, ev0, it0)) = start else {
        return Err(start_error(
            first_error.map_or_else(String::new, |f| f.text().to_owned()),
        ));
    };
    let state_scale = options.state_scale.unwrap_or_else(|| {
        let s = y0.rows(0, n).amax();
        if s > 0.0 {
            s
        } else {
            1.0
        }
    });
    sys.weights = weights(n, state_scale, &[parameter_scale]);
    // The branch's invariants: detected once, at the first orbit's state.
    if !sys.levels.is_empty() {
        let x0 = SVector::<f64, NX>::from_fn(|r, _| y0[r]);
        sys.levels = Levels::detect(&m0, &e0, &x0);
    }
    let mut tangent = sys
        .null_tangent(&ev0)
        .map_err(|f| start_error(f.text().into()))?;
    if tangent[n] * (to - from) < 0.0 {
        tangent = -tangent;
    }
    let first = Accepted {
        y: y0,
        monodromy: ev0.monodromy,
        tangent,
        iterations: it0,
        arclength: 0.0,
    };
    let follow = Follow {
        options,
        ranges: vec![sorted(from, to)],
        border_shift: None,
        detect: true,
        rejoin: false,
    };
    let followed = follow.run(&sys, first.clone(), 0);
    let (points, bifurcations, stop) = assemble(&sys, vec![first], followed);
    if points.is_empty() {
        return Err(start_error("the first orbit's measures failed".into()));
    }
    Ok(Branch {
        parameter: parameter.clone(),
        from,
        to,
        forcing,
        period_multiple: 1,
        steps_per_period: sys.steps,
        segments: options.segments,
        parameter_scale,
        state_scale,
        points,
        bifurcations,
        stop,
    })
}

/// The one-parameter system of `branch` with the period multiple
/// `multiple`.
///
/// The linear invariants are detected again at the state of the branch's
/// first orbit, as [`continue_orbits`] did, on its level set.
fn branch_system<'a, Mo, E, F, const NQ: usize, const NX: usize, const NU: usize>(
    model: &'a Mo,
    family: &'a F,
    branch: &Branch<NX>,
    multiple: usize,
    params: Vec<Parameter>,
    scales: &[f64],
) -> System<'a, Mo, F, NX>
where
    Mo: Model<NQ, NX, NU> + Clone,
    E: Excitation<NU>,
    F: Fn(f64, f64) -> E,
{
    let n = branch.segments * NX;
    let mut sys = System {
        model,
        family,
        forcing: branch.forcing,
        params: vec![branch.parameter.clone()],
        multiple,
        segments: branch.segments,
        steps: branch.steps_per_period,
        weights: weights(n, branch.state_scale, scales),
        levels: Levels::none(),
    };
    if let Some(first) = branch.points.first() {
        if let (Some(x0), Ok((m, e, _, _))) = (
            first.nodes.first(),
            SystemOf::<NQ, NX, NU>::instance(&sys, &[first.parameter]),
        ) {
            sys.levels = Levels::detect(&m, &e, x0);
        }
    }
    sys.params = params;
    sys
}

/// A real unit vector spanning the null space of `M + I` (the
/// eigenvector of the multiplier -1), rotated so that its largest
/// component is real.
fn period_doubling_direction<const NX: usize>(
    m: &SMatrix<f64, NX, NX>,
) -> Result<SVector<f64, NX>, AnalysisError> {
    period_doubling_direction_dense(&to_dynamic(m))
        .map(|w| SVector::<f64, NX>::from_column_slice(w.as_slice()))
}

/// [`period_doubling_direction`] of a dense monodromy.
fn period_doubling_direction_dense(m: &DMatrix<f64>) -> Result<DVector<f64>, AnalysisError> {
    let v = null_vector(m, Complex::new(-1.0, 0.0), "period doubling")?;
    let mut k = 0;
    for i in 0..v.len() {
        if v[i].norm() > v[k].norm() {
            k = i;
        }
    }
    let phase = if v[k].norm() > 0.0 {
        v[k].conj() / v[k].norm()
    } else {
        Complex::new(1.0, 0.0)
    };
    let w = DVector::<f64>::from_fn(v.len(), |i, _| (v[i] * phase).re);
    let norm = w.norm();
    if !(norm > 0.0 && norm.is_finite()) {
        return Err(AnalysisError::NonFinite {
            context: "period doubling",
        });
    }
    Ok(w / norm)
}

/// Switches at the period doubling `bifurcation` of `branch` onto the
/// branch of period `2 q T` (`q T` the branch's period) and continues it
/// in the branch's parameter, within its range (module docs, "Branch
/// switching"). The first point is the period-doubling orbit itself; no
/// bifurcation is looked for between it and the second point (the doubled
/// map has the multiplier +1 there). Where the branch returns to the
/// orbit of half its period (where the half-period defect
/// `x(qT) - x(0)` reverses its direction between two points: another
/// period doubling of the primary branch), it ends there with
/// [`StopReason::Rejoined`]. That point is a branch point of the doubled
/// problem, where the corrector is singular: it is located on the
/// projection of the defect only until the corrector fails or the defect
/// is below `1e-3` of its neighbours', and since the parameter is
/// quadratic in the arclength there, its value is an estimate; the
/// period doubling of the primary branch gives it accurately.
///
/// # Errors
/// [`ContinuationError::WrongKind`] for another kind of bifurcation;
/// [`ContinuationError::TooLarge`] above [`MAX_PERIOD_MULTIPLE`];
/// [`ContinuationError::InvalidSetting`] for invalid options;
/// [`ContinuationError::Analysis`] when the direction of the doubling
/// cannot be computed; [`ContinuationError::StartNotConverged`] when the
/// period-doubling orbit cannot be evaluated.
pub fn switch_at_period_doubling<Mo, E, F, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    family: F,
    branch: &Branch<NX>,
    bifurcation: &Bifurcation<NX>,
    options: &ContinuationOptions,
) -> Result<Branch<NX>, ContinuationError>
where
    Mo: Model<NQ, NX, NU> + Clone,
    E: Excitation<NU>,
    F: Fn(f64, f64) -> E,
{
    options.validate()?;
    if bifurcation.kind != BifurcationKind::PeriodDoubling {
        return Err(ContinuationError::WrongKind {
            expected: BifurcationKind::PeriodDoubling,
            found: bifurcation.kind,
        });
    }
    let multiple = 2 * branch.period_multiple;
    if multiple > MAX_PERIOD_MULTIPLE {
        return Err(ContinuationError::TooLarge {
            name: "period_multiple",
            value: multiple,
            limit: MAX_PERIOD_MULTIPLE,
        });
    }
    let p = bifurcation.parameter;
    let start_error = |reason: String| ContinuationError::StartNotConverged {
        parameter: branch.parameter.name().to_owned(),
        value: p,
        reason,
    };
    let scales = [branch.parameter_scale];
    let single = branch_system(
        model,
        &family,
        branch,
        branch.period_multiple,
        vec![branch.parameter.clone()],
        &scales,
    );
    let x_pd = bifurcation
        .nodes
        .first()
        .copied()
        .ok_or_else(|| start_error("the bifurcation has no state".into()))?;
    let y1 = stack(&bifurcation.nodes, &[p]);
    let m1 = SystemOf::<NQ, NX, NU>::evaluate(&single, &y1)
        .map_err(|f| start_error(f.text().into()))?
        .monodromy;
    let w = period_doubling_direction(&m1)?;
    let sys = branch_system(
        model,
        &family,
        branch,
        multiple,
        vec![branch.parameter.clone()],
        &scales,
    );
    let n = sys.n();
    let nodes0 = chain(&sys, &[p], &x_pd).map_err(|f| start_error(f.text().into()))?;
    let delta = 1e-6 * branch.state_scale;
    let nodes_w =
        chain(&sys, &[p], &(x_pd + w * delta)).map_err(|f| start_error(f.text().into()))?;
    let y0 = stack(&nodes0, &[p]);
    let mut t0 = (stack(&nodes_w, &[p]) - &y0) / delta;
    t0[n] = 0.0;
    let t0 = SystemOf::<NQ, NX, NU>::normalize(&sys, t0);
    let ev0 =
        SystemOf::<NQ, NX, NU>::evaluate(&sys, &y0).map_err(|f| start_error(f.text().into()))?;
    let first = Accepted {
        y: y0,
        monodromy: ev0.monodromy,
        tangent: t0,
        iterations: 0,
        arclength: 0.0,
    };
    let follow = Follow {
        options,
        ranges: vec![sorted(branch.from, branch.to)],
        border_shift: None,
        detect: true,
        rejoin: multiple % 2 == 0,
    };
    // The first step, off the period-doubling orbit, without detection.
    let mut ds = options.initial_step;
    let mut second = None;
    let mut last = String::new();
    while ds >= options.min_step {
        let anchor = &first.y + &first.tangent * ds;
        let row = sys.weights().component_mul(&first.tangent);
        match sys
            .correct(&anchor, &row, None, options)
            .and_then(|(y, ev, it)| {
                let t = sys.tangent(&ev, &first.tangent)?;
                Ok(Accepted {
                    y,
                    monodromy: ev.monodromy,
                    tangent: t,
                    iterations: it,
                    arclength: ds,
                })
            }) {
            Ok(a) => {
                second = Some(a);
                break;
            }
            Err(f) => {
                last = f.text().to_owned();
                ds *= 0.5;
            }
        }
    }
    let (points, bifurcations, stop) = match second {
        Some(second) => {
            let followed = follow.run(&sys, second.clone(), 1);
            assemble(&sys, vec![first, second], followed)
        }
        None => assemble(
            &sys,
            vec![first],
            Followed {
                points: Vec::new(),
                found: Vec::new(),
                stop: StopReason::StepUnderflow {
                    parameter: p,
                    step: ds,
                    reason: last,
                },
            },
        ),
    };
    Ok(Branch {
        parameter: branch.parameter.clone(),
        from: branch.from,
        to: branch.to,
        forcing: branch.forcing,
        period_multiple: multiple,
        steps_per_period: branch.steps_per_period,
        segments: branch.segments,
        parameter_scale: branch.parameter_scale,
        state_scale: branch.state_scale,
        points,
        bifurcations,
        stop,
    })
}

/// The orbit of `branch` at the parameter value `value`: Newton with the
/// parameter fixed, from the interpolation of the two points of the
/// branch around it (the first such pair in the branch's order).
///
/// # Errors
/// [`ContinuationError::InvalidSetting`] when `value` is not between two
/// points of the branch; [`ContinuationError::StartNotConverged`] when
/// Newton fails there.
pub fn orbit_at<Mo, E, F, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    family: F,
    branch: &Branch<NX>,
    value: f64,
    options: &ContinuationOptions,
) -> Result<ContinuationPoint<NX>, ContinuationError>
where
    Mo: Model<NQ, NX, NU> + Clone,
    E: Excitation<NU>,
    F: Fn(f64, f64) -> E,
{
    options.validate()?;
    check_finite("value", value)?;
    let k = branch
        .points
        .windows(2)
        .position(|w| (w[0].parameter - value) * (w[1].parameter - value) <= 0.0)
        .ok_or(ContinuationError::InvalidSetting {
            name: "value",
            value,
            reason: "not between two points of the branch",
        })?;
    let (a, b) = (&branch.points[k], &branch.points[k + 1]);
    let sys = branch_system(
        model,
        &family,
        branch,
        branch.period_multiple,
        vec![branch.parameter.clone()],
        &[branch.parameter_scale],
    );
    let n = sys.n();
    let lambda = if b.parameter == a.parameter {
        0.0
    } else {
        (value - a.parameter) / (b.parameter - a.parameter)
    };
    let ya = stack(&a.nodes, &[a.parameter]);
    let yb = stack(&b.nodes, &[b.parameter]);
    let mut anchor = &ya + (&yb - &ya) * lambda;
    anchor[n] = value;
    let mut row = DVector::<f64>::zeros(n + 1);
    row[n] = 1.0;
    let fail = |f: Failure| ContinuationError::StartNotConverged {
        parameter: branch.parameter.name().to_owned(),
        value,
        reason: f.text().to_owned(),
    };
    let (y, ev, it) = sys.correct(&anchor, &row, None, options).map_err(fail)?;
    let accepted = Accepted {
        y,
        monodromy: ev.monodromy,
        tangent: DVector::zeros(n + 1),
        iterations: it,
        arclength: f64::NAN,
    };
    point_of(&sys, &accepted).map_err(fail)
}

/// Continues the fold or period doubling `bifurcation` of `branch` in
/// its parameter and `second`, `second` within `[second_from, second_to]`
/// and the first parameter within the branch's range, in both directions
/// from the bifurcation (module docs, "Two-parameter continuation").
///
/// # Errors
/// [`ContinuationError::WrongKind`] for a Neimark-Sacker point;
/// [`ContinuationError::SameParameters`] when `second` is the branch's
/// parameter; [`ContinuationError::InvalidSetting`] for an invalid range
/// or options, or when the second parameter's present value is outside
/// its range; [`ContinuationError::Param`] for an unknown model parameter;
/// [`ContinuationError::StartNotConverged`] when the bifurcation cannot
/// be corrected as the start of the curve.
#[allow(clippy::too_many_arguments)]
pub fn continue_bifurcation<Mo, E, F, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    family: F,
    branch: &Branch<NX>,
    bifurcation: &Bifurcation<NX>,
    second: &Parameter,
    second_from: f64,
    second_to: f64,
    options: &ContinuationOptions,
) -> Result<BifurcationCurve, ContinuationError>
where
    Mo: Model<NQ, NX, NU> + Clone,
    E: Excitation<NU>,
    F: Fn(f64, f64) -> E,
{
    options.validate()?;
    check_range(second_from, second_to)?;
    let shift = match bifurcation.kind {
        BifurcationKind::PeriodDoubling => 1.0,
        BifurcationKind::Fold => -1.0,
        found => {
            return Err(ContinuationError::WrongKind {
                expected: BifurcationKind::PeriodDoubling,
                found,
            })
        }
    };
    if *second == branch.parameter {
        return Err(ContinuationError::SameParameters {
            name: second.name().to_owned(),
        });
    }
    let p2 = value_of(model, &branch.forcing, second)?;
    let (lo2, hi2) = sorted(second_from, second_to);
    if !(lo2..=hi2).contains(&p2) {
        return Err(ContinuationError::InvalidSetting {
            name: "second_from",
            value: p2,
            reason: "the second parameter's value at the bifurcation is outside its range",
        });
    }
    let p1 = bifurcation.parameter;
    let start_error = |reason: String| ContinuationError::StartNotConverged {
        parameter: second.name().to_owned(),
        value: p2,
        reason,
    };
    let scales = [branch.parameter_scale, hi2 - lo2];
    let sys = branch_system(
        model,
        &family,
        branch,
        branch.period_multiple,
        vec![branch.parameter.clone(), second.clone()],
        &scales,
    );
    let n = sys.n();
    let anchor = stack(&bifurcation.nodes, &[p1, p2]);
    let m_bif = SystemOf::<NQ, NX, NU>::evaluate(&sys, &anchor)
        .map_err(|f| start_error(f.text().into()))?
        .monodromy;
    let border = Border::at(&SystemOf::<NQ, NX, NU>::effective(&sys, &m_bif), shift)
        .map_err(|f| start_error(f.text().into()))?;
    let mut row = DVector::<f64>::zeros(n + 2);
    row[n + 1] = 1.0;
    let (y0, ev0, it0) = sys
        .correct(&anchor, &row, Some(&border), options)
        .map_err(|f| start_error(f.text().into()))?;
    let t0 = sys
        .null_tangent(&ev0)
        .map_err(|f| start_error(f.text().into()))?;
    let follow = Follow {
        options,
        ranges: vec![sorted(branch.from, branch.to), (lo2, hi2)],
        border_shift: Some(shift),
        detect: false,
        rejoin: false,
    };
    let start = |t: DVector<f64>| Accepted {
        y: y0.clone(),
        monodromy: ev0.monodromy,
        tangent: t,
        iterations: it0,
        arclength: 0.0,
    };
    let backward = follow.run(&sys, start(-t0.clone()), 0);
    let forward = follow.run(&sys, start(t0.clone()), 0);
    let kind = bifurcation.kind;
    let curve_point = |a: &Accepted<NX>| -> Result<CurvePoint, Failure> {
        let q = [a.y[n], a.y[n + 1]];
        let (_, _, _, forcing) = sys.instance(&q)?;
        let (multipliers, trivial_multipliers) = sys.split(&a.monodromy)?;
        let critical = critical(kind, &multipliers)
            .ok_or_else(|| Failure::Other("no critical multiplier".into()))?;
        Ok(CurvePoint {
            first: q[0],
            second: q[1],
            frequency_hz: forcing.frequency_hz,
            amplitude: forcing.amplitude,
            state: (0..NX).map(|r| a.y[r]).collect(),
            multipliers,
            trivial_multipliers,
            critical,
        })
    };
    let mut points = Vec::new();
    for a in backward.points.iter().rev() {
        if let Ok(p) = curve_point(a) {
            points.push(p);
        }
    }
    let start_index = points.len();
    points.push(curve_point(&start(t0)).map_err(|f| start_error(f.text().into()))?);
    for a in &forward.points {
        if let Ok(p) = curve_point(a) {
            points.push(p);
        }
    }
    Ok(BifurcationCurve {
        kind,
        first: branch.parameter.clone(),
        second: second.clone(),
        period_multiple: branch.period_multiple,
        points,
        start: start_index,
        stops: [backward.stop, forward.stop],
    })
}
