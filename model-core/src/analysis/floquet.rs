//! Periodic steady states under a periodic excitation and their Floquet
//! stability.
//!
//! # Method
//! For `x' = f(x, u(t))` with `u` of period `T`, a periodic response is a
//! fixed point of the period map `x(0) -> x(T)`. It is found by shooting
//! (Nayfeh & Balachandran, *Applied Nonlinear Dynamics*, 1995, Sec. 6.2;
//! Seydel, *Practical Bifurcation and Stability Analysis*, 3rd ed.,
//! Sec. 7.3): after a few periods of plain integration from the guess,
//! Newton's method on `G(x0) = x(T; x0) - x0 = 0` with
//! `dG/dx0 = X(T) - I`, where the monodromy matrix `X(T)` solves the
//! variational equations `X' = J(x(t), u(t)) X`, `X(0) = I`, with the
//! model's analytic Jacobian `J` ([`crate::Model::jacobian`]). The
//! eigenvalues of `X(T)` at the periodic orbit are its Floquet
//! multipliers; the orbit is asymptotically stable when all have modulus
//! below 1. Liouville's formula `det X(T) = exp(int_0^T tr J dt)` is a
//! check of the integration.
//!
//! The state and the variational equations are integrated together, as
//! the augmented state `(x, X)`, by any [`Stepper`]
//! ([`Stepper::variational_step_inplace`]); a [`PeriodStepper`] chooses
//! the stepper for one period of an orbit. The `_with` functions take it;
//! the others use the default, the classical fixed-step RK4 on a grid
//! chosen from the Jacobian ([`SpectralRk4`], from the grid settings of
//! [`FloquetOptions`]). With RK4 the stages of `X` use `J` at the stages
//! of `x`, so `X(T)` is the exact derivative of the discrete period map
//! and Newton converges quadratically to the discrete fixed point. With
//! an adaptive method ([`crate::integrate::Dopri5`], or
//! [`crate::integrate::Rodas4`] for a stiff model) the step sizes follow
//! the error of `(x, X)`; `X(T)` then differs from the derivative of the
//! discrete map by about the tolerance and Newton converges linearly at
//! that rate.
//!
//! # Step count of the default RK4
//! A period is cut into `N` equal steps, with
//! `N = max(steps_per_period, ceil(T rho / max_h_lambda))` and `rho` the
//! largest eigenvalue modulus of `J` at the start of the orbit: RK4 is
//! stable for `h |lambda| < 2.78` on the imaginary and negative real axes,
//! and `h |lambda| <= 0.5` keeps the relative error of each multiplier
//! near `(h |lambda|)^4 / 120` per step. The default 256 steps per period
//! resolve the excitation itself to about `1e-8` per period.
//!
//! # Linear invariants
//! A model whose flow conserves linear combinations `w^T x` of its state
//! (the gas mass of an air spring that bag and reservoir exchange through
//! the orifice) has `w^T X(T) = w^T` for every monodromy: a multiplier 1
//! per invariant, a singular Newton matrix `X(T) - I`, and a largest
//! modulus that never falls below 1. The invariants are detected at the
//! guess ([`LinearInvariants::detect`]; none for most models, and then
//! nothing below applies and every number is as without it). With `W`
//! their orthonormal basis and `Q` one of the invariant subspace
//! `{w^T dx = 0}`, the shooting solves the projected Newton system
//!
//! ```text
//! dx = Q y + W z,   z = W^T (x_guess - x),   (Q^T X(T) Q - I) y = -Q^T G - Q^T X(T) W z
//! ```
//!
//! (the rows of `(X(T) - I) dx = -G` along `W` are `0 = 0`; they are
//! replaced by the constraints `W^T x = W^T x_guess`), so the orbit is
//! found on the level set of the guess, which the transient conserves
//! too (a Runge-Kutta or Rosenbrock step conserves linear invariants up
//! to rounding). `X(T)` maps the invariant subspace into itself; the
//! multipliers that decide stability are the eigenvalues of `Q^T X(T) Q`
//! ([`FloquetAnalysis::multipliers`]), the others (those of `W^T X(T) W`,
//! 1 to rounding) are reported apart
//! ([`FloquetAnalysis::trivial_multipliers`]).
//!
//! # Invariant manifolds
//! Nothing here special-cases the car body: when `theta = y = 0` is
//! invariant (the sway DOFs are excited only parametrically), a guess on
//! it gives a periodic orbit with bounce only, and the multipliers of the
//! sway block of `X(T)` tell whether a small sway grows. Start such
//! analyses on the manifold; a guess off it is pulled back by Newton.

use nalgebra::{DMatrix, DVector, SMatrix, SVector};
use serde::Serialize;

use super::invariants::LinearInvariants;
use super::{dense_eigenvalues, non_negative, to_dynamic, AnalysisError};
use crate::excitation::{Excitation, GridSamples};
use crate::integrate::{Dopri5, Rk4, Rodas4, Stepper};
use crate::model::Model;

/// The orbit scale below which a state counts as rest in the shooting's
/// convergence test: `sqrt(f64::MIN_POSITIVE)`, about 1.5e-154.
const ZERO_SCALE: f64 = 1.491_668_146_240_041_3e-154;

/// The most cells a [`stability_chart`] holds: 10^7 (frequencies times
/// amplitudes). More is [`AnalysisError::InvalidSetting`] before any
/// analysis runs.
pub const MAX_CHART_CELLS: usize = 10_000_000;

/// The most scan points of a [`threshold_amplitude`] search: 10^6.
pub const MAX_SCAN_POINTS: usize = 1_000_000;

/// The most [`ThresholdOptions::retry_refinements`]: 16 (each one
/// doubles the steps of the analysis run again).
pub const MAX_RETRY_REFINEMENTS: usize = 16;

/// Context of the errors of the shooting iteration (see
/// [`AnalysisError::is_escape`]).
pub(crate) const SHOOTING: &str = "shooting";

/// Settings of the shooting method and of its fixed-step RK4.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FloquetOptions {
    /// Minimum RK4 steps per period (default 256).
    pub steps_per_period: usize,
    /// Largest `h |lambda|` allowed for the fastest eigenvalue of the
    /// Jacobian at the start (default 0.5).
    pub max_h_lambda: f64,
    /// Limit on the steps per period (default 200 000); more is an error.
    pub max_steps_per_period: usize,
    /// Periods of plain integration before shooting (default 3).
    pub transient_periods: usize,
    /// Maximum Newton iterations of the shooting (default 25).
    pub max_newton_iterations: usize,
    /// Converged when
    /// `|x(T) - x(0)|max <= tolerance max(|x(0)|max, 1e-154)`: relative to
    /// the orbit's scale (default `1e-12`); a state below 1e-154 (the
    /// square root of the smallest normal `f64`, where relative precision
    /// runs out) counts as rest. Tight enough that the end of a transient
    /// that still drifts is not taken for the orbit: the former default,
    /// `1e-10 (1 + |x(0)|max)`, accepted the end of a 2000 s transient of
    /// the 3-DOF with no Newton correction, leaving errors of 5e-10 of
    /// the amplitudes. The residual reached is reported in
    /// [`PeriodicOrbit::residual`] and [`PeriodicOrbit::relative_residual`].
    pub tolerance: f64,
}

impl Default for FloquetOptions {
    fn default() -> Self {
        Self {
            steps_per_period: 256,
            max_h_lambda: 0.5,
            max_steps_per_period: 200_000,
            transient_periods: 3,
            max_newton_iterations: 25,
            tolerance: 1e-12,
        }
    }
}

impl FloquetOptions {
    /// Sets [`Self::steps_per_period`].
    #[must_use]
    pub fn steps_per_period(mut self, n: usize) -> Self {
        self.steps_per_period = n;
        self
    }

    /// Sets [`Self::max_h_lambda`].
    #[must_use]
    pub fn max_h_lambda(mut self, v: f64) -> Self {
        self.max_h_lambda = v;
        self
    }

    /// Sets [`Self::max_steps_per_period`].
    #[must_use]
    pub fn max_steps_per_period(mut self, n: usize) -> Self {
        self.max_steps_per_period = n;
        self
    }

    /// Sets [`Self::transient_periods`].
    #[must_use]
    pub fn transient_periods(mut self, n: usize) -> Self {
        self.transient_periods = n;
        self
    }

    /// Sets [`Self::max_newton_iterations`].
    #[must_use]
    pub fn max_newton_iterations(mut self, n: usize) -> Self {
        self.max_newton_iterations = n;
        self
    }

    /// Sets [`Self::tolerance`].
    #[must_use]
    pub fn tolerance(mut self, tol: f64) -> Self {
        self.tolerance = tol;
        self
    }

    /// The default period stepper with the grid settings of these options.
    pub fn spectral_rk4(&self) -> SpectralRk4 {
        SpectralRk4 {
            steps_per_period: self.steps_per_period,
            max_h_lambda: self.max_h_lambda,
            max_steps_per_period: self.max_steps_per_period,
        }
    }

    fn validate(&self) -> Result<(), AnalysisError> {
        if self.steps_per_period == 0 {
            return Err(AnalysisError::InvalidSetting {
                name: "steps_per_period",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        if !(self.max_h_lambda.is_finite() && self.max_h_lambda > 0.0) {
            return Err(AnalysisError::InvalidSetting {
                name: "max_h_lambda",
                value: self.max_h_lambda,
                reason: "must be finite and positive",
            });
        }
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return Err(AnalysisError::InvalidSetting {
                name: "tolerance",
                value: self.tolerance,
                reason: "must be finite and positive",
            });
        }
        Ok(())
    }
}

fn check_period(period: f64) -> Result<(), AnalysisError> {
    if period.is_finite() && period > 0.0 {
        Ok(())
    } else {
        Err(AnalysisError::InvalidSetting {
            name: "period",
            value: period,
            reason: "must be finite and positive (s)",
        })
    }
}

/// The state at `t0 + period` and the monodromy matrix `X(t0 + period)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Monodromy<const NX: usize> {
    /// State after one period.
    pub x_end: SVector<f64, NX>,
    /// `dx(t0 + T) / dx(t0)`.
    pub matrix: SMatrix<f64, NX, NX>,
}

/// Integrates the state and the variational equations `X' = J X`,
/// `X(t0) = I`, over one period by fixed-step RK4 (see the module docs),
/// `steps` steps of `period / steps`.
///
/// # Errors
/// [`AnalysisError::Integration`] with
/// [`crate::IntegrationError::NonFinite`] when the state or `X` becomes NaN
/// or infinite (the response diverged); [`AnalysisError::InvalidSetting`]
/// for a non-positive period or zero steps.
pub fn monodromy<Mo, E, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    excitation: &E,
    t0: f64,
    period: f64,
    x0: &SVector<f64, NX>,
    steps: usize,
) -> Result<Monodromy<NX>, AnalysisError>
where
    Mo: Model<NQ, NX, NU>,
    E: Excitation<NU>,
{
    check_period(period)?;
    if steps == 0 {
        return Err(AnalysisError::InvalidSetting {
            name: "steps",
            value: 0.0,
            reason: "must be at least 1",
        });
    }
    monodromy_with(
        model,
        excitation,
        t0,
        period,
        x0,
        &Rk4::new(period / steps as f64),
    )
}

/// Integrates the state and the variational equations `X' = J X`,
/// `X(t0) = I`, from `t0` over one period (s) with `stepper`.
///
/// # Errors
/// [`AnalysisError::Integration`] with the stepper's error (a
/// [`crate::IntegrationError::NonFinite`] state or `X` when the response
/// diverged); [`AnalysisError::InvalidSetting`] for a non-positive period
/// or invalid stepper settings.
pub fn monodromy_with<Mo, E, S, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    excitation: &E,
    t0: f64,
    period: f64,
    x0: &SVector<f64, NX>,
    stepper: &S,
) -> Result<Monodromy<NX>, AnalysisError>
where
    Mo: Model<NQ, NX, NU>,
    E: Excitation<NU>,
    S: Stepper<NX>,
{
    check_period(period)?;
    stepper.validate()?;
    Ok(period_map(model, excitation, t0, period, x0, stepper)?.0)
}

/// The period map and its monodromy from `t0`, with the accepted steps.
fn period_map<Mo, E, S, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    excitation: &E,
    t0: f64,
    period: f64,
    x0: &SVector<f64, NX>,
    stepper: &S,
) -> Result<(Monodromy<NX>, usize), AnalysisError>
where
    Mo: Model<NQ, NX, NU>,
    E: Excitation<NU>,
    S: Stepper<NX>,
{
    let mut work = stepper.work();
    let mut t = t0;
    let mut x = *x0;
    let mut phi = SMatrix::<f64, NX, NX>::identity();
    stepper.advance_variational_inplace(
        model,
        excitation,
        &mut t,
        &mut x,
        &mut phi,
        t0 + period,
        &mut work,
    )?;
    Ok((
        Monodromy {
            x_end: x,
            matrix: phi,
        },
        S::stats(&work).steps,
    ))
}

/// How one period of a periodic orbit is integrated: the [`Stepper`] for
/// an orbit of period `period` (s) that starts near `x0`.
///
/// Implemented by [`SpectralRk4`] (the default: RK4 on a grid chosen from
/// the Jacobian), [`Rk4`] (its step size rounded down to divide the
/// period), and the adaptive [`Dopri5`] and [`Rodas4`] (used as they are).
pub trait PeriodStepper<const NX: usize>: Sync {
    /// The stepper this chooses.
    type Stepper: Stepper<NX>;

    /// The stepper for one period of the orbit near `x0`.
    ///
    /// # Errors
    /// [`AnalysisError::TooManySteps`] when a fixed grid would need more
    /// steps than allowed; [`AnalysisError::InvalidSetting`] for invalid
    /// settings.
    fn for_period<Mo, E, const NQ: usize, const NU: usize>(
        &self,
        model: &Mo,
        excitation: &E,
        period: f64,
        x0: &SVector<f64, NX>,
    ) -> Result<Self::Stepper, AnalysisError>
    where
        Mo: Model<NQ, NX, NU>,
        E: Excitation<NU>;

    /// The same method on a grid twice as fine, for an analysis run again
    /// after its shooting failed ([`ThresholdOptions::retry_refinements`]);
    /// `None` when there is none. [`SpectralRk4`] doubles its minimum
    /// steps per period and halves its `max_h_lambda` (twice the steps
    /// whichever of the two sets them; `None` when that minimum would
    /// exceed its step limit), [`Rk4`] halves its step; the default, for
    /// the adaptive methods, is `None` (their steps already follow the
    /// error).
    fn refined(&self) -> Option<Self>
    where
        Self: Sized,
    {
        None
    }
}

/// The default period stepper: classic RK4 with `N` equal steps per
/// period, `N = max(steps_per_period, ceil(T rho / max_h_lambda))` and
/// `rho` the spectral radius of the Jacobian at the start of the orbit
/// (see the module docs, "Step count of the default RK4").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpectralRk4 {
    /// Minimum steps per period.
    pub steps_per_period: usize,
    /// Largest `h |lambda|` for the fastest eigenvalue of the Jacobian.
    pub max_h_lambda: f64,
    /// Limit on the steps per period; more is
    /// [`AnalysisError::TooManySteps`].
    pub max_steps_per_period: usize,
}

impl<const NX: usize> PeriodStepper<NX> for SpectralRk4 {
    type Stepper = Rk4;

    fn for_period<Mo, E, const NQ: usize, const NU: usize>(
        &self,
        model: &Mo,
        excitation: &E,
        period: f64,
        x0: &SVector<f64, NX>,
    ) -> Result<Rk4, AnalysisError>
    where
        Mo: Model<NQ, NX, NU>,
        E: Excitation<NU>,
    {
        let steps = steps_per_period(model, excitation, period, x0, self)?;
        Ok(Rk4::new(period / steps as f64))
    }

    fn refined(&self) -> Option<Self> {
        let steps_per_period = self.steps_per_period.checked_mul(2)?;
        (steps_per_period <= self.max_steps_per_period).then_some(Self {
            steps_per_period,
            max_h_lambda: 0.5 * self.max_h_lambda,
            max_steps_per_period: self.max_steps_per_period,
        })
    }
}

impl<const NX: usize> PeriodStepper<NX> for Rk4 {
    type Stepper = Rk4;

    /// `ceil(T / dt)` equal steps per period.
    fn for_period<Mo, E, const NQ: usize, const NU: usize>(
        &self,
        _model: &Mo,
        _excitation: &E,
        period: f64,
        _x0: &SVector<f64, NX>,
    ) -> Result<Rk4, AnalysisError>
    where
        Mo: Model<NQ, NX, NU>,
        E: Excitation<NU>,
    {
        Stepper::<NX>::validate(self)?;
        let n = (period / self.dt - 1e-9).ceil().max(1.0);
        // Beyond 2^53 steps the grid times are no longer distinct.
        if n >= 9.007_199_254_740_992e15 {
            return Err(AnalysisError::InvalidSetting {
                name: "dt",
                value: self.dt,
                reason: "too small for the period",
            });
        }
        Ok(Rk4::new(period / n))
    }

    /// Half the step.
    fn refined(&self) -> Option<Self> {
        Some(Self {
            dt: 0.5 * self.dt,
            ..*self
        })
    }
}

impl<const NX: usize> PeriodStepper<NX> for Dopri5 {
    type Stepper = Dopri5;

    fn for_period<Mo, E, const NQ: usize, const NU: usize>(
        &self,
        _model: &Mo,
        _excitation: &E,
        _period: f64,
        _x0: &SVector<f64, NX>,
    ) -> Result<Dopri5, AnalysisError>
    where
        Mo: Model<NQ, NX, NU>,
        E: Excitation<NU>,
    {
        Ok(self.clone())
    }
}

impl<const NX: usize> PeriodStepper<NX> for Rodas4
where
    Rodas4: Stepper<NX>,
{
    type Stepper = Rodas4;

    fn for_period<Mo, E, const NQ: usize, const NU: usize>(
        &self,
        _model: &Mo,
        _excitation: &E,
        _period: f64,
        _x0: &SVector<f64, NX>,
    ) -> Result<Rodas4, AnalysisError>
    where
        Mo: Model<NQ, NX, NU>,
        E: Excitation<NU>,
    {
        Ok(*self)
    }
}

/// RK4 steps per period for `options` at the state `x0` (see the module
/// docs, "Step count of the default RK4"); a Jacobian whose spectral
/// radius is NaN is [`AnalysisError::TooManySteps`].
pub(crate) fn steps_per_period<Mo, E, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    excitation: &E,
    period: f64,
    x0: &SVector<f64, NX>,
    options: &SpectralRk4,
) -> Result<usize, AnalysisError>
where
    Mo: Model<NQ, NX, NU>,
    E: Excitation<NU>,
{
    let j = model.jacobian(x0, &excitation.sample(0.0));
    let rho = dense_eigenvalues(&to_dynamic(&j), "jacobian at the start of the orbit")?
        .iter()
        .map(|l| l.norm())
        .fold(0.0, f64::max);
    let needed = (period * rho / options.max_h_lambda).ceil();
    let limit = options.max_steps_per_period;
    if needed.is_nan() || needed > limit as f64 || options.steps_per_period > limit {
        return Err(AnalysisError::TooManySteps {
            required: if needed.is_finite() && needed < usize::MAX as f64 {
                (needed as usize).max(options.steps_per_period)
            } else {
                usize::MAX
            },
            limit,
            spectral_radius: rho,
        });
    }
    Ok(options.steps_per_period.max(needed as usize))
}

/// A periodic steady state found by [`periodic_orbit`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PeriodicOrbit<const NX: usize> {
    /// The state at `t = 0` (and every multiple of the period).
    pub x0: SVector<f64, NX>,
    /// The period (s).
    pub period: f64,
    /// The monodromy matrix at `x0`.
    pub monodromy: SMatrix<f64, NX, NX>,
    /// Newton iterations of the shooting.
    pub iterations: usize,
    /// `|x(T) - x(0)|max` at the result (state units).
    pub residual: f64,
    /// `residual / max(|x(0)|max, 1e-154)` (0 for a zero residual): the
    /// residual relative to the orbit's scale, at most
    /// [`FloquetOptions::tolerance`].
    pub relative_residual: f64,
    /// RK4 steps per period used.
    pub steps_per_period: usize,
}

impl<const NX: usize> PeriodicOrbit<NX> {
    /// The orbit from `x0` whose period map is `mono`, with its residual
    /// `|x(T) - x(0)|max` and that relative to the orbit's scale.
    fn new(
        x0: SVector<f64, NX>,
        period: f64,
        mono: Monodromy<NX>,
        iterations: usize,
        steps_per_period: usize,
    ) -> Self {
        let residual = (mono.x_end - x0).amax();
        Self {
            x0,
            period,
            monodromy: mono.matrix,
            iterations,
            residual,
            relative_residual: if residual == 0.0 {
                0.0
            } else {
                residual / x0.amax().max(ZERO_SCALE)
            },
            steps_per_period,
        }
    }
}

/// `(M - I)^-1`, `None` when `M` has a multiplier 1 (numerically).
fn inverse_minus_identity<const NX: usize>(m: &SMatrix<f64, NX, NX>) -> Option<DMatrix<f64>> {
    dense_inverse(to_dynamic(&(m - SMatrix::<f64, NX, NX>::identity())))
}

/// `b g` of the quasi-Newton inverse `b` (dense, compiled once).
fn times(b: &DMatrix<f64>, g: &[f64]) -> DVector<f64> {
    b * DVector::from_column_slice(g)
}

/// Broyden's update of the inverse `b` so that it maps `dg` to `dx`:
/// `b += (dx - b dg) (dx^T b) / denominator`, `b_dg = b dg`.
fn broyden_update(b: &mut DMatrix<f64>, dx: &[f64], b_dg: &DVector<f64>, denominator: f64) {
    let dx = DVector::from_column_slice(dx);
    let update = (&dx - b_dg) * (dx.transpose() * &*b) / denominator;
    *b += update;
}

/// The inverse of a square matrix, `None` when singular (compiled once,
/// here, not once per model).
fn dense_inverse(m: DMatrix<f64>) -> Option<DMatrix<f64>> {
    crate::dense::inverse(m)
}

/// The Newton step of the shooting on the level set `W^T x = level` of
/// the invariants `W` (orthonormal columns, `Q` an orthonormal basis of
/// the invariant subspace): `dx = Q y + W z` with `z = level - W^T x` and
///
/// ```text
/// (Q^T M Q - I) y = -Q^T G - Q^T M W z
/// ```
///
/// the rows of `(M - I) dx = -G` on the invariant subspace; the rows along
/// `W` read `0 = 0` (`W^T (M - I) = 0` and `W^T G = 0` up to rounding)
/// and are replaced by the constraints. `None` when `Q^T M Q - I` is
/// singular (a nontrivial multiplier 1) or the step is not finite.
fn projected_step<const NX: usize>(
    m: &SMatrix<f64, NX, NX>,
    g: &SVector<f64, NX>,
    x: &SVector<f64, NX>,
    level: &[f64],
    w: &DMatrix<f64>,
    q: &DMatrix<f64>,
) -> Option<SVector<f64, NX>> {
    projected_step_dense(&to_dynamic(m), g.as_slice(), x.as_slice(), level, w, q)
        .map(|dx| SVector::<f64, NX>::from_column_slice(dx.as_slice()))
}

/// [`projected_step`] on dense matrices.
fn projected_step_dense(
    m: &DMatrix<f64>,
    g: &[f64],
    x: &[f64],
    level: &[f64],
    w: &DMatrix<f64>,
    q: &DMatrix<f64>,
) -> Option<DMatrix<f64>> {
    let nx = m.nrows();
    let x = DMatrix::from_column_slice(nx, 1, x);
    let g = DMatrix::from_column_slice(nx, 1, g);
    let z = DMatrix::from_column_slice(level.len(), 1, level) - w.transpose() * &x;
    let reduced = q.transpose() * m * q - DMatrix::<f64>::identity(q.ncols(), q.ncols());
    let rhs = -(q.transpose() * &g) - q.transpose() * (m * (w * &z));
    let y = reduced.lu().solve(&rhs)?;
    let dx = q * y + w * z;
    dx.iter().all(|v| v.is_finite()).then_some(dx)
}

#[allow(clippy::too_many_arguments)]
fn shoot<Mo, E, S, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    excitation: &E,
    period: f64,
    start: &SVector<f64, NX>,
    stepper: &S,
    options: &FloquetOptions,
    invariants: &LinearInvariants<NX>,
) -> Result<PeriodicOrbit<NX>, AnalysisError>
where
    Mo: Model<NQ, NX, NU>,
    E: Excitation<NU>,
    S: Stepper<NX>,
{
    let level = invariants.values(start);
    let projection =
        (!invariants.is_empty()).then(|| (invariants.matrix(), invariants.complement()));
    let mut x = *start;
    let (mut mono, mut steps) = period_map(model, excitation, 0.0, period, &x, stepper)?;
    let mut residual = (mono.x_end - x).amax();
    for iteration in 0..=options.max_newton_iterations {
        if residual <= options.tolerance * x.amax().max(ZERO_SCALE) {
            return Ok(PeriodicOrbit::new(x, period, mono, iteration, steps));
        }
        if iteration == options.max_newton_iterations {
            break;
        }
        let g = mono.x_end - x;
        let step = match &projection {
            None => {
                let newton = to_dynamic(&(mono.matrix - SMatrix::<f64, NX, NX>::identity()));
                crate::dense::solve(newton, &DMatrix::from_column_slice(NX, 1, (-g).as_slice()))
                    .filter(|s| s.iter().all(|v| v.is_finite()))
                    .map(|s| SVector::<f64, NX>::from_column_slice(s.as_slice()))
            }
            Some((w, q)) => projected_step(&mono.matrix, &g, &x, &level, w, q),
        }
        .ok_or(AnalysisError::SingularMatrix { context: SHOOTING })?;
        // Halve the step until |G| decreases; a trial that diverges counts
        // as no decrease.
        let mut alpha = 1.0;
        let mut accepted = false;
        for _ in 0..12 {
            let trial = x + step * alpha;
            if let Ok((m, n)) = period_map(model, excitation, 0.0, period, &trial, stepper) {
                let r = (m.x_end - trial).amax();
                if r < residual {
                    x = trial;
                    mono = m;
                    steps = n;
                    residual = r;
                    accepted = true;
                    break;
                }
            }
            alpha *= 0.5;
        }
        if !accepted {
            return Err(AnalysisError::ShootingNotConverged {
                iterations: iteration + 1,
                residual,
                tolerance: options.tolerance,
            });
        }
    }
    Err(AnalysisError::ShootingNotConverged {
        iterations: options.max_newton_iterations,
        residual,
        tolerance: options.tolerance,
    })
}

/// The periodic steady state of `model` under `excitation` of period
/// `period` (s) near `guess`, by shooting (see the module docs), with the
/// default RK4 ([`FloquetOptions::spectral_rk4`]).
///
/// # Errors
/// Those of [`periodic_orbit_with`].
pub fn periodic_orbit<Mo, E, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    excitation: &E,
    period: f64,
    guess: &SVector<f64, NX>,
    options: &FloquetOptions,
) -> Result<PeriodicOrbit<NX>, AnalysisError>
where
    Mo: Model<NQ, NX, NU>,
    E: Excitation<NU>,
{
    periodic_orbit_with(
        model,
        excitation,
        period,
        guess,
        options,
        &options.spectral_rk4(),
    )
}

/// The periodic steady state of `model` under `excitation` of period
/// `period` (s) near `guess`, by shooting with the stepper `method`
/// chooses (see the module docs).
///
/// Shooting starts from the state after
/// [`FloquetOptions::transient_periods`] periods of integration from
/// `guess`; if that integration diverges or Newton fails from there, it
/// starts again from `guess` itself (an unstable orbit is not reached by
/// integrating, but Newton finds it from a nearby guess).
///
/// # Errors
/// [`AnalysisError::ShootingNotConverged`],
/// [`AnalysisError::SingularMatrix`] (a multiplier exactly 1) or
/// [`AnalysisError::Integration`] (the response diverged) when no start
/// leads to an orbit, the error of the first start reported;
/// [`AnalysisError::TooManySteps`] when the Jacobian is too stiff for the
/// step limit of the default RK4; [`AnalysisError::Integration`] with
/// [`crate::IntegrationError::StepLimit`] when an adaptive method runs out
/// of steps; [`AnalysisError::InvalidSetting`] for invalid options or
/// period; [`AnalysisError::NonFinite`] for a non-finite guess.
pub fn periodic_orbit_with<Mo, E, P, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    excitation: &E,
    period: f64,
    guess: &SVector<f64, NX>,
    options: &FloquetOptions,
    method: &P,
) -> Result<PeriodicOrbit<NX>, AnalysisError>
where
    Mo: Model<NQ, NX, NU>,
    E: Excitation<NU>,
    P: PeriodStepper<NX>,
{
    Ok(orbit_on_invariants(model, excitation, period, guess, options, method)?.0)
}

/// [`periodic_orbit_with`], with the linear invariants detected at
/// `guess` ([`LinearInvariants::detect`], inputs at `t = 0`) on whose
/// level set the orbit was found.
fn orbit_on_invariants<Mo, E, P, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    excitation: &E,
    period: f64,
    guess: &SVector<f64, NX>,
    options: &FloquetOptions,
    method: &P,
) -> Result<(PeriodicOrbit<NX>, LinearInvariants<NX>), AnalysisError>
where
    Mo: Model<NQ, NX, NU>,
    E: Excitation<NU>,
    P: PeriodStepper<NX>,
{
    options.validate()?;
    check_period(period)?;
    if guess.iter().any(|v| !v.is_finite()) {
        return Err(AnalysisError::NonFinite {
            context: "periodic orbit guess",
        });
    }
    let invariants = LinearInvariants::detect(model, guess, &excitation.sample(0.0));
    let stepper = method.for_period(model, excitation, period, guess)?;
    stepper.validate()?;
    let table = grid_samples(excitation, &stepper, period);
    let excitation = &table;
    let mut first_error = None;
    let mut starts = Vec::with_capacity(2);
    if options.transient_periods > 0 {
        let mut work = stepper.work();
        let (mut t, mut x) = (0.0, *guess);
        let t_end = period * options.transient_periods as f64;
        match stepper.advance_inplace(model, excitation, &mut t, &mut x, t_end, &mut work) {
            Ok(()) => starts.push(x),
            Err(e) => first_error = Some(AnalysisError::from(e)),
        }
    }
    starts.push(*guess);
    // Both starts lie on the level set of `guess`: the transient conserves
    // the invariants.
    for start in &starts {
        match shoot(
            model,
            excitation,
            period,
            start,
            &stepper,
            options,
            &invariants,
        ) {
            Ok(orbit) => return Ok((orbit, invariants)),
            Err(e) if e.is_escape() => {
                first_error.get_or_insert(e);
            }
            Err(e) => return Err(e),
        }
    }
    Err(first_error.unwrap_or(AnalysisError::ShootingNotConverged {
        iterations: 0,
        residual: f64::NAN,
        tolerance: options.tolerance,
    }))
}

/// The excitation tabulated on the fixed-step grid of one period of
/// `stepper` ([`GridSamples`]: every period map of a shooting samples the
/// same times), or passed through ([`GridSamples::direct`]) for an
/// adaptive stepper or a step that does not divide the period into at
/// most `MAX_TABLE_STEPS` steps.
fn grid_samples<'a, E, S, const NX: usize, const NU: usize>(
    excitation: &'a E,
    stepper: &S,
    period: f64,
) -> GridSamples<'a, E, NU>
where
    E: Excitation<NU>,
    S: Stepper<NX>,
{
    /// At most this many steps are tabulated (3 samples each).
    const MAX_TABLE_STEPS: f64 = 1e6;
    stepper
        .fixed_step()
        .and_then(|dt| {
            let n = (period / dt).round();
            (1.0..=MAX_TABLE_STEPS)
                .contains(&n)
                .then(|| GridSamples::new(excitation, dt, n as usize))
                .flatten()
        })
        .unwrap_or_else(|| GridSamples::direct(excitation))
}

/// The orbit start and monodromy of a converged neighbouring case (the
/// previous cell of a chart row, the previous point of a sweep): where
/// [`floquet_from_neighbour`] starts the analysis of a nearby case.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Neighbour<const NX: usize> {
    /// The neighbour's orbit start [`PeriodicOrbit::x0`].
    pub x0: SVector<f64, NX>,
    /// The neighbour's monodromy [`PeriodicOrbit::monodromy`].
    pub monodromy: SMatrix<f64, NX, NX>,
    /// The orbit starts of the cases before the neighbour, one and two
    /// grid steps further away, as far as they were solved: the start is
    /// then extrapolated, linearly (`2 x0 - x1`) from one, quadratically
    /// (`3 x0 - 3 x1 + x2`) from both.
    pub previous_x0: [Option<SVector<f64, NX>>; 2],
}

impl<const NX: usize> Neighbour<NX> {
    /// The start and monodromy of `analysis`, with no earlier case.
    pub fn of(analysis: &FloquetAnalysis<NX>) -> Self {
        Self {
            x0: analysis.orbit.x0,
            monodromy: analysis.orbit.monodromy,
            previous_x0: [None, None],
        }
    }

    /// The neighbour after `self` along an equally spaced line of cases:
    /// `analysis`, with `self`'s start as the one before it.
    #[must_use]
    pub fn then(&self, analysis: &FloquetAnalysis<NX>) -> Self {
        Self {
            previous_x0: [Some(self.x0), self.previous_x0[0]],
            ..Self::of(analysis)
        }
    }

    /// Where the iterations start: the start extrapolated from the
    /// earlier cases, else the neighbour's.
    fn start(&self) -> SVector<f64, NX> {
        match self.previous_x0 {
            [Some(x1), Some(x2)] => (self.x0 - x1) * 3.0 + x2,
            [Some(x1), None] => self.x0 * 2.0 - x1,
            _ => self.x0,
        }
    }
}

/// Quasi-Newton iterations of [`floquet_from_neighbour`] before it falls
/// back to [`floquet_with`].
const MAX_QUASI_NEWTON_ITERATIONS: usize = 12;

/// [`floquet_with`] for a case next to one already solved: the orbit is
/// continued from the neighbour's instead of found anew.
///
/// No transient: from the neighbour's start (extrapolated from the cases
/// before it when they are known, [`Neighbour::previous_x0`]), Broyden's
/// quasi-Newton iterations on `G(x) = P(x) - x` reach the tolerance of
/// [`FloquetOptions::tolerance`]. They start from the neighbour's
/// `(M - I)^-1` and update it by rank one from each step, and each needs
/// only a plain period map `P`, without the variational equations. One
/// variational period map at the result then gives the monodromy and the
/// multipliers and confirms the residual; when the contraction of the
/// iterations so far predicts that a step lands within a tenth of the
/// tolerance, that step's map is the variational one directly (and if
/// the prediction fails, its exact Jacobian replaces the update). A plain map costs a fraction
/// of a variational one (about `1 / (NX + 1)` of its products), so a
/// chart cell costs about one variational map instead of the transient
/// and two or three Newton iterations.
///
/// The orbit is the same as [`floquet_with`]'s when the periodic
/// response is unique near the neighbour's; where several coexist, this
/// follows the neighbour's branch. When the iterations fail to decrease
/// `|G|`, fail, escape, or need more than 12, the analysis falls back to
/// [`floquet_with`] from the neighbour's start, with its transient.
///
/// # Errors
/// Those of [`floquet_with`].
pub fn floquet_from_neighbour<Mo, E, P, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    excitation: &E,
    period: f64,
    neighbour: &Neighbour<NX>,
    options: &FloquetOptions,
    method: &P,
) -> Result<FloquetAnalysis<NX>, AnalysisError>
where
    Mo: Model<NQ, NX, NU>,
    E: Excitation<NU>,
    P: PeriodStepper<NX>,
{
    let cold = || floquet_with(model, excitation, period, &neighbour.x0, options, method);
    options.validate()?;
    check_period(period)?;
    let start = neighbour.start();
    if start.iter().any(|v| !v.is_finite()) || neighbour.monodromy.iter().any(|v| !v.is_finite()) {
        return cold();
    }
    let invariants = LinearInvariants::detect(model, &neighbour.x0, &excitation.sample(0.0));
    let stepper = method.for_period(model, excitation, period, &neighbour.x0)?;
    stepper.validate()?;
    let table = grid_samples(excitation, &stepper, period);
    if !invariants.is_empty() {
        // `M - I` is singular along the invariants, and so is every
        // quasi-Newton inverse built from it: the projected Newton of the
        // shooting instead, from the extrapolated start put back on the
        // neighbour's level set, without a transient.
        let mut start = start;
        for (w, c) in invariants
            .vectors()
            .iter()
            .zip(invariants.values(&neighbour.x0))
        {
            start += w * (c - w.dot(&start));
        }
        return match shoot(
            model,
            &table,
            period,
            &start,
            &stepper,
            options,
            &invariants,
        ) {
            Ok(orbit) => FloquetAnalysis::of(orbit, invariants),
            Err(_) => cold(),
        };
    }
    let excitation = &table;
    // `b` approximates `(dG/dx)^-1 = (M - I)^-1`.
    let Some(mut b) = inverse_minus_identity(&neighbour.monodromy) else {
        return cold();
    };
    let residual_of = |x: &SVector<f64, NX>| -> Option<SVector<f64, NX>> {
        let mut work = stepper.work();
        let (mut t, mut end) = (0.0, *x);
        stepper
            .advance_inplace(model, excitation, &mut t, &mut end, period, &mut work)
            .ok()
            .map(|()| end - x)
            .filter(|g| g.iter().all(|v| v.is_finite()))
    };
    let tolerance = |x: &SVector<f64, NX>| options.tolerance * x.amax().max(ZERO_SCALE);
    let mut x = start;
    let Some(mut g) = residual_of(&x) else {
        return cold();
    };
    let mut iterations = 0;
    // The last contraction |G_k| / |G_k-1|, once known.
    let mut contraction: Option<f64> = None;
    let (mono, steps) = loop {
        if g.amax() <= tolerance(&x) {
            // Converged on a plain map: the variational one at `x`.
            match period_map(model, excitation, 0.0, period, &x, &stepper) {
                Ok((m, n)) if (m.x_end - x).amax() <= tolerance(&x) => break (m, n),
                _ => return cold(),
            }
        }
        if iterations == MAX_QUASI_NEWTON_ITERATIONS {
            return cold();
        }
        let dx = -SVector::<f64, NX>::from_column_slice(times(&b, g.as_slice()).as_slice());
        let trial = x + dx;
        iterations += 1;
        // When the contraction so far predicts a residual below a tenth of
        // the tolerance at `trial`, its map is the variational one
        // directly: it ends the iterations, or gives the exact Jacobian to
        // go on with. Otherwise a plain map, and Broyden's inverse update:
        // the new `b` maps dg to dx exactly.
        let g_trial = if contraction.is_some_and(|q| g.amax() * q <= 0.1 * tolerance(&trial)) {
            let Ok((m, n)) = period_map(model, excitation, 0.0, period, &trial, &stepper) else {
                return cold();
            };
            let g_trial = m.x_end - trial;
            if g_trial.amax() <= tolerance(&trial) {
                x = trial;
                break (m, n);
            }
            let Some(exact) = inverse_minus_identity(&m.matrix) else {
                return cold();
            };
            b = exact;
            g_trial
        } else {
            let Some(g_trial) = residual_of(&trial) else {
                return cold();
            };
            let b_dg_dense = times(&b, (g_trial - g).as_slice());
            let b_dg = SVector::<f64, NX>::from_column_slice(b_dg_dense.as_slice());
            let denominator = dx.dot(&b_dg);
            if denominator.is_normal() {
                broyden_update(&mut b, dx.as_slice(), &b_dg_dense, denominator);
            }
            g_trial
        };
        if g_trial.amax() >= g.amax() {
            return cold();
        }
        contraction = Some(g_trial.amax() / g.amax());
        x = trial;
        g = g_trial;
    };
    FloquetAnalysis::of(
        PeriodicOrbit::new(x, period, mono, iterations, steps),
        LinearInvariants::none(),
    )
}

/// A Floquet multiplier, an eigenvalue of the monodromy matrix.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Multiplier {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
    /// Modulus; above 1 a perturbation along it grows by this factor per
    /// period.
    pub modulus: f64,
}

/// The eigenvalues of a monodromy matrix, by decreasing modulus.
///
/// # Errors
/// [`AnalysisError::NonFinite`] for a NaN or infinite entry,
/// [`AnalysisError::EigenNotConverged`] when the QR iteration fails.
pub fn floquet_multipliers<const NX: usize>(
    monodromy: &SMatrix<f64, NX, NX>,
) -> Result<Vec<Multiplier>, AnalysisError> {
    Ok(by_modulus(dense_eigenvalues(
        &to_dynamic(monodromy),
        "monodromy matrix",
    )?))
}

/// The multipliers of the eigenvalues `l`, by decreasing modulus (then
/// decreasing imaginary part).
fn by_modulus(l: Vec<nalgebra::Complex<f64>>) -> Vec<Multiplier> {
    let mut m: Vec<Multiplier> = l
        .into_iter()
        .map(|l| Multiplier {
            re: l.re,
            im: l.im,
            modulus: l.norm(),
        })
        .collect();
    m.sort_by(|a, b| b.modulus.total_cmp(&a.modulus).then(b.im.total_cmp(&a.im)));
    m
}

impl<const NX: usize> LinearInvariants<NX> {
    /// The multipliers of a monodromy matrix `m`, split: those of its
    /// restriction to the invariant subspace ([`Self::restrict`]), then
    /// the trivial ones, the eigenvalues of `W^T M W` (1 for an exact
    /// invariant, to the rounding of the integration), each by decreasing
    /// modulus. Without invariants, all of them and none.
    ///
    /// In the basis `[Q W]`, `M` is block upper triangular
    /// (`W^T M Q = W^T Q = 0`), so the two sets together are its
    /// eigenvalues.
    ///
    /// # Errors
    /// [`AnalysisError::NonFinite`] for a NaN or infinite entry,
    /// [`AnalysisError::EigenNotConverged`] when the QR iteration fails.
    pub fn split_multipliers(
        &self,
        m: &SMatrix<f64, NX, NX>,
    ) -> Result<(Vec<Multiplier>, Vec<Multiplier>), AnalysisError> {
        if self.is_empty() {
            return Ok((floquet_multipliers(m)?, Vec::new()));
        }
        let w = self.matrix();
        let nontrivial = by_modulus(dense_eigenvalues(&self.restrict(m), "monodromy matrix")?);
        let trivial = by_modulus(dense_eigenvalues(
            &super::invariants::restricted(&w, &to_dynamic(m)),
            "monodromy matrix",
        )?);
        Ok((nontrivial, trivial))
    }
}

/// A periodic orbit with its Floquet multipliers.
///
/// For a model with linear invariants ([`LinearInvariants`]), the orbit
/// lies on the level set of the guess, [`Self::multipliers`] are those of
/// the monodromy restricted to the invariant subspace
/// ([`LinearInvariants::split_multipliers`]), which decide stability, and
/// the multipliers of the invariants themselves (1, one per invariant)
/// are apart in [`Self::trivial_multipliers`]. For a model without, the
/// two extra fields are empty and left out of the serialized form.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FloquetAnalysis<const NX: usize> {
    /// The periodic steady state.
    pub orbit: PeriodicOrbit<NX>,
    /// Floquet multipliers by decreasing modulus: all eigenvalues of the
    /// monodromy, or for a model with linear invariants those of its
    /// restriction to the invariant subspace.
    pub multipliers: Vec<Multiplier>,
    /// The largest modulus of [`Self::multipliers`]: the orbit is
    /// asymptotically stable below 1 (on its invariant level set).
    pub max_modulus: f64,
    /// `ln(max_modulus) / T` (1/s): the growth rate of the least stable
    /// perturbation.
    pub growth_rate: f64,
    /// The multipliers along the model's linear invariants, 1 each to the
    /// rounding of the integration, by decreasing modulus; empty without
    /// invariants. They do not enter [`Self::max_modulus`]: a change of a
    /// conserved quantity neither grows nor decays, it selects another
    /// orbit.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub trivial_multipliers: Vec<Multiplier>,
    /// The linear invariants found at the guess; empty without.
    #[serde(skip_serializing_if = "LinearInvariants::is_empty")]
    pub invariants: LinearInvariants<NX>,
}

impl<const NX: usize> FloquetAnalysis<NX> {
    /// The multipliers of `orbit`'s monodromy on the invariant subspace
    /// of `invariants` (all of them without invariants), by decreasing
    /// modulus.
    ///
    /// # Errors
    /// Those of [`floquet_multipliers`].
    fn of(
        orbit: PeriodicOrbit<NX>,
        invariants: LinearInvariants<NX>,
    ) -> Result<Self, AnalysisError> {
        let (multipliers, trivial_multipliers) = invariants.split_multipliers(&orbit.monodromy)?;
        let max_modulus = multipliers.first().map_or(0.0, |m| m.modulus);
        let growth_rate = max_modulus.ln() / orbit.period;
        Ok(Self {
            orbit,
            multipliers,
            max_modulus,
            growth_rate,
            trivial_multipliers,
            invariants,
        })
    }

    /// True when every multiplier has modulus below 1.
    pub fn is_stable(&self) -> bool {
        self.max_modulus < 1.0
    }
}

/// [`periodic_orbit`], then [`floquet_multipliers`] of its monodromy,
/// with the default RK4 ([`FloquetOptions::spectral_rk4`]).
///
/// # Errors
/// Those of [`periodic_orbit`] and [`floquet_multipliers`].
pub fn floquet<Mo, E, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    excitation: &E,
    period: f64,
    guess: &SVector<f64, NX>,
    options: &FloquetOptions,
) -> Result<FloquetAnalysis<NX>, AnalysisError>
where
    Mo: Model<NQ, NX, NU>,
    E: Excitation<NU>,
{
    floquet_with(
        model,
        excitation,
        period,
        guess,
        options,
        &options.spectral_rk4(),
    )
}

/// [`periodic_orbit_with`], then [`floquet_multipliers`] of its
/// monodromy: the Floquet analysis with the stepper `method` chooses
/// (e.g. [`Rodas4`] for a stiff model).
///
/// # Errors
/// Those of [`periodic_orbit_with`] and [`floquet_multipliers`].
pub fn floquet_with<Mo, E, P, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    excitation: &E,
    period: f64,
    guess: &SVector<f64, NX>,
    options: &FloquetOptions,
    method: &P,
) -> Result<FloquetAnalysis<NX>, AnalysisError>
where
    Mo: Model<NQ, NX, NU>,
    E: Excitation<NU>,
    P: PeriodStepper<NX>,
{
    let (orbit, invariants) =
        orbit_on_invariants(model, excitation, period, guess, options, method)?;
    FloquetAnalysis::of(orbit, invariants)
}

/// Settings of [`threshold_amplitude`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThresholdOptions {
    /// Settings of each Floquet analysis.
    pub floquet: FloquetOptions,
    /// Equally spaced amplitudes, bounds included, scanned for the first
    /// loss of stability before bisecting (default 9, at least 2).
    pub scan_points: usize,
    /// Bisection stops when `upper - lower <= relative_tolerance * upper`
    /// (default `1e-4`).
    pub relative_tolerance: f64,
    /// Limit on bisection steps (default 100).
    pub max_bisections: usize,
    /// Times an analysis whose response escapes is run again, from the
    /// same start, each time on a grid twice as fine as the one before
    /// ([`PeriodStepper::refined`]; the default RK4: twice the steps per
    /// period), until one finds the periodic response (default 1; 0 runs
    /// none; at most [`MAX_RETRY_REFINEMENTS`]). A fixed grid can fail to
    /// resolve a feature much shorter than its steps, such as the flow
    /// reversal of an orifice with a regularised kink: its period map
    /// then has no fixed point near the orbit, and the shooting stalls
    /// where a finer grid converges. An escape that survives every retry
    /// is [`Threshold::ResponseEscapes`]; each retry is reported
    /// ([`ThresholdSearch::retries`]).
    pub retry_refinements: usize,
}

impl Default for ThresholdOptions {
    fn default() -> Self {
        Self {
            floquet: FloquetOptions::default(),
            scan_points: 9,
            relative_tolerance: 1e-4,
            max_bisections: 100,
            retry_refinements: 1,
        }
    }
}

impl ThresholdOptions {
    /// Sets [`Self::floquet`].
    #[must_use]
    pub fn floquet(mut self, options: FloquetOptions) -> Self {
        self.floquet = options;
        self
    }

    /// Sets [`Self::scan_points`].
    #[must_use]
    pub fn scan_points(mut self, n: usize) -> Self {
        self.scan_points = n;
        self
    }

    /// Sets [`Self::relative_tolerance`].
    #[must_use]
    pub fn relative_tolerance(mut self, tol: f64) -> Self {
        self.relative_tolerance = tol;
        self
    }

    /// Sets [`Self::max_bisections`].
    #[must_use]
    pub fn max_bisections(mut self, n: usize) -> Self {
        self.max_bisections = n;
        self
    }

    /// Sets [`Self::retry_refinements`].
    #[must_use]
    pub fn retry_refinements(mut self, n: usize) -> Self {
        self.retry_refinements = n;
        self
    }
}

/// Outcome of [`threshold_amplitude`]. Every variant is a measured fact;
/// none is an extrapolation.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub enum Threshold {
    /// The periodic response loses stability between `lower` (stable)
    /// and `upper` (unstable).
    Found {
        /// Midpoint of the final bracket.
        amplitude: f64,
        /// Largest amplitude found stable.
        lower: f64,
        /// Smallest amplitude found unstable.
        upper: f64,
        /// Largest multiplier modulus at `lower`.
        max_modulus_lower: f64,
        /// Largest multiplier modulus at `upper`.
        max_modulus_upper: f64,
        /// Floquet analyses performed, those run again after an escape
        /// ([`ThresholdOptions::retry_refinements`]) included.
        evaluations: usize,
    },
    /// Already unstable at the smallest amplitude.
    UnstableAtMin {
        /// The smallest amplitude.
        amplitude: f64,
        /// Largest multiplier modulus there.
        max_modulus: f64,
    },
    /// Stable at every amplitude evaluated up to the largest.
    NoneBelow {
        /// The largest amplitude.
        max_amplitude: f64,
        /// Largest multiplier modulus there.
        max_modulus: f64,
    },
    /// The forced response itself escapes (the integration diverges or no
    /// periodic orbit is found) at `amplitude`, before any loss of
    /// stability was seen, on every grid it was tried on
    /// ([`ThresholdOptions::retry_refinements`]).
    ResponseEscapes {
        /// The amplitude at which it escaped.
        amplitude: f64,
        /// Largest amplitude found stable below it, if any.
        last_stable: Option<f64>,
        /// The failure of the first analysis there, as text.
        reason: String,
    },
}

/// An analysis of a threshold search whose response escaped and that was
/// run again on finer grids ([`ThresholdOptions::retry_refinements`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct EscapeRetry {
    /// The amplitude analysed.
    pub amplitude: f64,
    /// The failure of the first analysis, as text.
    pub reason: String,
    /// Analyses run again, each on a grid twice as fine as the one before.
    pub attempts: usize,
    /// [`PeriodicOrbit::steps_per_period`] of the orbit that the last of
    /// them found; `None` when none found one (the escape stands).
    pub recovered_steps_per_period: Option<usize>,
    /// The failure of the last analysis run again, as text, when none
    /// found the orbit.
    pub retry_reason: Option<String>,
}

impl EscapeRetry {
    /// True when an analysis run again found the periodic response.
    pub fn recovered(&self) -> bool {
        self.recovered_steps_per_period.is_some()
    }
}

/// What a [`threshold_search`] found, and how.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct ThresholdSearch {
    /// The outcome.
    pub threshold: Threshold,
    /// Floquet analyses performed, those run again included.
    pub evaluations: usize,
    /// The analyses whose response escaped and that were run again, in
    /// the order of the search; empty when none escaped (or
    /// [`ThresholdOptions::retry_refinements`] is 0).
    pub retries: Vec<EscapeRetry>,
}

enum Evaluation<const NX: usize> {
    Done {
        max_modulus: f64,
        x0: SVector<f64, NX>,
    },
    Escaped(String),
}

/// [`floquet_with`] from `guess` on `method` and, when the response
/// escapes, again from `guess` on up to `refinements` grids, each twice
/// as fine as the one before ([`PeriodStepper::refined`]), until one
/// finds the orbit. A retry that fails with an error that is no escape
/// (e.g. more steps than allowed) ends the retries: the first escape
/// stands. Returns the result (the first analysis's error when no retry
/// found the orbit) and the number of analyses run; the retries, if any
/// ran, are recorded in `retries` under `amplitude`.
#[allow(clippy::too_many_arguments)]
pub fn floquet_refining<Mo, E, P, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    excitation: &E,
    period: f64,
    guess: &SVector<f64, NX>,
    options: &FloquetOptions,
    method: &P,
    refinements: usize,
    amplitude: f64,
    retries: &mut Vec<EscapeRetry>,
) -> (Result<FloquetAnalysis<NX>, AnalysisError>, usize)
where
    Mo: Model<NQ, NX, NU>,
    E: Excitation<NU>,
    P: PeriodStepper<NX>,
{
    let first = match floquet_with(model, excitation, period, guess, options, method) {
        Err(e) if e.is_escape() => e,
        done => return (done, 1),
    };
    let mut attempts = 0;
    let mut retry_reason = None;
    let mut finer = if refinements > 0 {
        method.refined()
    } else {
        None
    };
    let mut found = None;
    while let Some(m) = finer {
        attempts += 1;
        match floquet_with(model, excitation, period, guess, options, &m) {
            Ok(f) => {
                found = Some(f);
                break;
            }
            Err(e) => {
                let go_on = e.is_escape();
                retry_reason = Some(e.to_string());
                finer = if go_on && attempts < refinements {
                    m.refined()
                } else {
                    None
                };
            }
        }
    }
    if attempts > 0 {
        retries.push(EscapeRetry {
            amplitude,
            reason: first.to_string(),
            attempts,
            recovered_steps_per_period: found.as_ref().map(|f| f.orbit.steps_per_period),
            retry_reason: if found.is_some() { None } else { retry_reason },
        });
    }
    (found.ok_or(first), 1 + attempts)
}

/// One analysis of a threshold search ([`floquet_refining`]), counted in
/// `evaluations`.
#[allow(clippy::too_many_arguments)]
fn evaluate_retrying<Mo, E, P, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    excitation: &E,
    period: f64,
    guess: &SVector<f64, NX>,
    options: &FloquetOptions,
    method: &P,
    refinements: usize,
    amplitude: f64,
    evaluations: &mut usize,
    retries: &mut Vec<EscapeRetry>,
) -> Result<Evaluation<NX>, AnalysisError>
where
    Mo: Model<NQ, NX, NU>,
    E: Excitation<NU>,
    P: PeriodStepper<NX>,
{
    let (result, analyses) = floquet_refining(
        model,
        excitation,
        period,
        guess,
        options,
        method,
        refinements,
        amplitude,
        retries,
    );
    *evaluations += analyses;
    match result {
        Ok(f) => Ok(Evaluation::Done {
            max_modulus: f.max_modulus,
            x0: f.orbit.x0,
        }),
        Err(e) if e.is_escape() => Ok(Evaluation::Escaped(e.to_string())),
        Err(e) => Err(e),
    }
}

/// The smallest excitation amplitude in `[min_amplitude, max_amplitude]`
/// at which the periodic response loses stability (largest Floquet
/// multiplier modulus crosses 1).
///
/// `family` builds the excitation of period `period` (s) for an amplitude
/// (in the units of the input). The amplitudes of an equally spaced scan
/// ([`ThresholdOptions::scan_points`]) are analysed in increasing order
/// until one is unstable; the crossing is then bisected on
/// `max_modulus - 1` to the relative tolerance. Each analysis starts from
/// the orbit of the last stable amplitude (`guess` for the first), so the
/// search follows one branch of periodic responses. The first crossing
/// found by the scan is reported: a narrower unstable window between two
/// scan points can be missed. An analysis whose response escapes is run
/// again on finer grids ([`ThresholdOptions::retry_refinements`]) before
/// the escape is reported; [`threshold_search`] tells which were.
///
/// Uses the default RK4 ([`FloquetOptions::spectral_rk4`]);
/// [`threshold_amplitude_with`] takes any [`PeriodStepper`].
///
/// # Errors
/// [`AnalysisError::InvalidSetting`] for bounds that are not
/// `0 <= min < max` and finite, fewer than 2 or more than
/// [`MAX_SCAN_POINTS`] scan points, more than [`MAX_RETRY_REFINEMENTS`]
/// retries or a non-positive tolerance; the errors of [`floquet`] that do
/// not mean an escaping response (those are [`Threshold::ResponseEscapes`]).
#[allow(clippy::too_many_arguments)]
pub fn threshold_amplitude<Mo, E, F, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    family: F,
    period: f64,
    guess: &SVector<f64, NX>,
    min_amplitude: f64,
    max_amplitude: f64,
    options: &ThresholdOptions,
) -> Result<Threshold, AnalysisError>
where
    Mo: Model<NQ, NX, NU>,
    E: Excitation<NU>,
    F: Fn(f64) -> E,
{
    Ok(threshold_search(
        model,
        family,
        period,
        guess,
        min_amplitude,
        max_amplitude,
        options,
    )?
    .threshold)
}

/// [`threshold_amplitude`] with the stepper `method` chooses for each
/// Floquet analysis (e.g. [`Rodas4`] for a stiff model); the retries
/// after an escape use [`PeriodStepper::refined`] of `method` (none for
/// the adaptive methods).
///
/// # Errors
/// As [`threshold_amplitude`], with the errors of [`floquet_with`].
#[allow(clippy::too_many_arguments)]
pub fn threshold_amplitude_with<Mo, E, F, P, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    family: F,
    period: f64,
    guess: &SVector<f64, NX>,
    min_amplitude: f64,
    max_amplitude: f64,
    options: &ThresholdOptions,
    method: &P,
) -> Result<Threshold, AnalysisError>
where
    Mo: Model<NQ, NX, NU>,
    E: Excitation<NU>,
    F: Fn(f64) -> E,
    P: PeriodStepper<NX>,
{
    Ok(threshold_search_with(
        model,
        family,
        period,
        guess,
        min_amplitude,
        max_amplitude,
        options,
        method,
    )?
    .threshold)
}

/// [`threshold_amplitude`], with the count of the analyses and the
/// retries of those whose response escaped ([`ThresholdSearch`]).
///
/// # Errors
/// As [`threshold_amplitude`].
#[allow(clippy::too_many_arguments)]
pub fn threshold_search<Mo, E, F, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    family: F,
    period: f64,
    guess: &SVector<f64, NX>,
    min_amplitude: f64,
    max_amplitude: f64,
    options: &ThresholdOptions,
) -> Result<ThresholdSearch, AnalysisError>
where
    Mo: Model<NQ, NX, NU>,
    E: Excitation<NU>,
    F: Fn(f64) -> E,
{
    threshold_search_with(
        model,
        family,
        period,
        guess,
        min_amplitude,
        max_amplitude,
        options,
        &options.floquet.spectral_rk4(),
    )
}

/// [`threshold_amplitude_with`], with the count of the analyses and the
/// retries of those whose response escaped ([`ThresholdSearch`]).
///
/// # Errors
/// As [`threshold_amplitude_with`].
#[allow(clippy::too_many_arguments)]
pub fn threshold_search_with<Mo, E, F, P, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    family: F,
    period: f64,
    guess: &SVector<f64, NX>,
    min_amplitude: f64,
    max_amplitude: f64,
    options: &ThresholdOptions,
    method: &P,
) -> Result<ThresholdSearch, AnalysisError>
where
    Mo: Model<NQ, NX, NU>,
    E: Excitation<NU>,
    F: Fn(f64) -> E,
    P: PeriodStepper<NX>,
{
    non_negative("min_amplitude", min_amplitude)?;
    if !(max_amplitude.is_finite() && max_amplitude > min_amplitude) {
        return Err(AnalysisError::InvalidSetting {
            name: "max_amplitude",
            value: max_amplitude,
            reason: "must be finite and above min_amplitude",
        });
    }
    if options.scan_points < 2 || options.scan_points > MAX_SCAN_POINTS {
        return Err(AnalysisError::InvalidSetting {
            name: "scan_points",
            value: options.scan_points as f64,
            reason: "must be from 2 to MAX_SCAN_POINTS = 1e6",
        });
    }
    if !(options.relative_tolerance.is_finite() && options.relative_tolerance > 0.0) {
        return Err(AnalysisError::InvalidSetting {
            name: "relative_tolerance",
            value: options.relative_tolerance,
            reason: "must be finite and positive",
        });
    }
    if options.retry_refinements > MAX_RETRY_REFINEMENTS {
        return Err(AnalysisError::InvalidSetting {
            name: "retry_refinements",
            value: options.retry_refinements as f64,
            reason: "must be at most MAX_RETRY_REFINEMENTS = 16",
        });
    }
    let fo = &options.floquet;
    let mut evaluations = 0;
    let mut retries = Vec::new();
    let mut analyse = |a: f64, warm: &SVector<f64, NX>, evaluations: &mut usize| {
        evaluate_retrying(
            model,
            &family(a),
            period,
            warm,
            fo,
            method,
            options.retry_refinements,
            a,
            evaluations,
            &mut retries,
        )
    };
    let mut warm = *guess;
    let mut stable: Option<(f64, f64)> = None;
    let mut unstable: Option<(f64, f64)> = None;
    let mut escape = None;
    let n = options.scan_points;
    for k in 0..n {
        let a = if k + 1 == n {
            max_amplitude
        } else {
            min_amplitude + (max_amplitude - min_amplitude) * k as f64 / (n - 1) as f64
        };
        match analyse(a, &warm, &mut evaluations)? {
            Evaluation::Escaped(reason) => {
                escape = Some(Threshold::ResponseEscapes {
                    amplitude: a,
                    last_stable: stable.map(|s| s.0),
                    reason,
                });
                break;
            }
            Evaluation::Done { max_modulus, x0 } => {
                if max_modulus > 1.0 {
                    unstable = Some((a, max_modulus));
                    break;
                }
                stable = Some((a, max_modulus));
                warm = x0;
            }
        }
    }
    let threshold = 'search: {
        if let Some(escape) = escape {
            break 'search escape;
        }
        let (mut hi, mut mod_hi) = match unstable {
            Some(u) => u,
            None => {
                let max_modulus = stable.map_or(f64::NAN, |s| s.1);
                break 'search Threshold::NoneBelow {
                    max_amplitude,
                    max_modulus,
                };
            }
        };
        let Some((mut lo, mut mod_lo)) = stable else {
            break 'search Threshold::UnstableAtMin {
                amplitude: hi,
                max_modulus: mod_hi,
            };
        };
        for _ in 0..options.max_bisections {
            if hi - lo <= options.relative_tolerance * hi {
                break;
            }
            let mid = 0.5 * (lo + hi);
            match analyse(mid, &warm, &mut evaluations)? {
                Evaluation::Escaped(reason) => {
                    break 'search Threshold::ResponseEscapes {
                        amplitude: mid,
                        last_stable: Some(lo),
                        reason,
                    };
                }
                Evaluation::Done { max_modulus, x0 } => {
                    if max_modulus > 1.0 {
                        hi = mid;
                        mod_hi = max_modulus;
                    } else {
                        lo = mid;
                        mod_lo = max_modulus;
                        warm = x0;
                    }
                }
            }
        }
        Threshold::Found {
            amplitude: 0.5 * (lo + hi),
            lower: lo,
            upper: hi,
            max_modulus_lower: mod_lo,
            max_modulus_upper: mod_hi,
            evaluations,
        }
    };
    Ok(ThresholdSearch {
        threshold,
        evaluations,
        retries,
    })
}

/// What a stability chart found at one grid point.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub enum CellOutcome {
    /// A periodic response with these multipliers.
    Evaluated {
        /// Largest multiplier modulus (stable below 1).
        max_modulus: f64,
    },
    /// The forced response escaped (see [`Threshold::ResponseEscapes`]).
    Escapes {
        /// The failure, as text.
        reason: String,
    },
}

/// One grid point of a [`StabilityChart`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChartCell {
    /// Excitation frequency (Hz).
    pub frequency_hz: f64,
    /// Excitation amplitude (input units).
    pub amplitude: f64,
    /// The result there.
    pub outcome: CellOutcome,
}

impl ChartCell {
    /// The largest multiplier modulus, when a periodic response was found.
    pub fn max_modulus(&self) -> Option<f64> {
        match self.outcome {
            CellOutcome::Evaluated { max_modulus } => Some(max_modulus),
            CellOutcome::Escapes { .. } => None,
        }
    }
}

/// Largest Floquet multiplier modulus over a frequency x amplitude grid.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StabilityChart {
    /// Grid frequencies (Hz).
    pub frequencies_hz: Vec<f64>,
    /// Grid amplitudes (input units).
    pub amplitudes: Vec<f64>,
    /// Cells, frequency-major: cell `(i, j)` at `i * amplitudes.len() + j`.
    pub cells: Vec<ChartCell>,
}

impl StabilityChart {
    /// The cell at frequency index `i`, amplitude index `j`.
    pub fn cell(&self, i: usize, j: usize) -> Option<&ChartCell> {
        if j >= self.amplitudes.len() {
            return None;
        }
        self.cells.get(i * self.amplitudes.len() + j)
    }
}

/// Evaluates the largest Floquet multiplier modulus of the periodic
/// response over a grid: `excitation(f, a)` builds the excitation of
/// fundamental frequency `f` (Hz, period `1 / f`) and amplitude `a`.
///
/// Frequencies are processed in parallel (rayon), each one's amplitudes in
/// the given order. The first amplitude of a frequency, and any after an
/// escape, is analysed by [`floquet_with`] from `guess`; every other one
/// is continued from the orbit of the amplitude before it (extrapolated
/// from the two before it when both were solved) by
/// [`floquet_from_neighbour`]. Results are collected by index, so the
/// chart is the same whatever the number of threads.
///
/// Uses the default RK4 ([`FloquetOptions::spectral_rk4`]);
/// [`stability_chart_with`] takes any [`PeriodStepper`].
///
/// # Errors
/// [`AnalysisError::InvalidSetting`] for a non-positive or non-finite
/// frequency or more than [`MAX_CHART_CELLS`] cells; the errors of
/// [`floquet`] that do not mean an escaping response, that of the first
/// frequency (in grid order) reported.
pub fn stability_chart<Mo, E, F, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    frequencies_hz: &[f64],
    amplitudes: &[f64],
    excitation: F,
    guess: &SVector<f64, NX>,
    options: &FloquetOptions,
) -> Result<StabilityChart, AnalysisError>
where
    Mo: Model<NQ, NX, NU>,
    E: Excitation<NU>,
    F: Fn(f64, f64) -> E + Sync,
{
    stability_chart_with(
        model,
        frequencies_hz,
        amplitudes,
        excitation,
        guess,
        options,
        &options.spectral_rk4(),
    )
}

/// [`stability_chart`] with the stepper `method` chooses for each Floquet
/// analysis.
///
/// # Errors
/// As [`stability_chart`], with the errors of [`floquet_with`].
#[allow(clippy::too_many_arguments)]
pub fn stability_chart_with<Mo, E, F, P, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    frequencies_hz: &[f64],
    amplitudes: &[f64],
    excitation: F,
    guess: &SVector<f64, NX>,
    options: &FloquetOptions,
    method: &P,
) -> Result<StabilityChart, AnalysisError>
where
    Mo: Model<NQ, NX, NU>,
    E: Excitation<NU>,
    F: Fn(f64, f64) -> E + Sync,
    P: PeriodStepper<NX>,
{
    check_cell_count(
        frequencies_hz.len(),
        amplitudes.len(),
        "amplitudes",
        "frequencies x amplitudes above MAX_CHART_CELLS = 1e7 cells",
    )?;
    for &f in frequencies_hz {
        if !(f.is_finite() && f > 0.0) {
            return Err(AnalysisError::InvalidSetting {
                name: "frequency_hz",
                value: f,
                reason: "must be finite and positive",
            });
        }
    }
    let rows = floquet_grid_rows(
        model,
        frequencies_hz,
        amplitudes,
        &(0..frequencies_hz.len()).collect::<Vec<_>>(),
        |f, a| (excitation(f, a), 1.0 / f),
        guess,
        options,
        method,
        None,
        &|| {},
    )?;
    let cells = frequencies_hz
        .iter()
        .zip(rows)
        .flat_map(|(&f, row)| {
            amplitudes
                .iter()
                .zip(row)
                .map(move |(&a, outcome)| ChartCell {
                    frequency_hz: f,
                    amplitude: a,
                    outcome: match outcome {
                        GridOutcome::Periodic { max_modulus, .. } => {
                            CellOutcome::Evaluated { max_modulus }
                        }
                        GridOutcome::Escapes { reason } => CellOutcome::Escapes { reason },
                    },
                })
        })
        .collect();
    Ok(StabilityChart {
        frequencies_hz: frequencies_hz.to_vec(),
        amplitudes: amplitudes.to_vec(),
        cells,
    })
}

/// Refuses a grid of `rows x columns` cells above [`MAX_CHART_CELLS`]
/// (or whose count overflows) as the setting `name`, its value the
/// number of columns.
fn check_cell_count(
    rows: usize,
    columns: usize,
    name: &'static str,
    reason: &'static str,
) -> Result<(), AnalysisError> {
    match rows.checked_mul(columns) {
        Some(cells) if cells <= MAX_CHART_CELLS => Ok(()),
        _ => Err(AnalysisError::InvalidSetting {
            name,
            value: columns as f64,
            reason,
        }),
    }
}

/// What a [`floquet_grid_rows`] analysis found at one cell.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum GridOutcome {
    /// A periodic response was found.
    Periodic {
        /// Largest Floquet multiplier modulus (dimensionless; stable
        /// below 1).
        max_modulus: f64,
        /// `ln(max_modulus) / T` (1/s), `T` the cell's period (s): the
        /// growth rate of the least stable perturbation.
        growth_rate: f64,
    },
    /// The forced response escaped (an error for which
    /// [`AnalysisError::is_escape`] holds).
    Escapes {
        /// The failure, as text.
        reason: String,
    },
}

impl GridOutcome {
    /// The largest multiplier modulus (dimensionless), when a periodic
    /// response was found.
    pub fn max_modulus(&self) -> Option<f64> {
        match self {
            Self::Periodic { max_modulus, .. } => Some(*max_modulus),
            Self::Escapes { .. } => None,
        }
    }

    /// The growth rate `ln(max_modulus) / T` (1/s), when a periodic
    /// response was found.
    pub fn growth_rate(&self) -> Option<f64> {
        match self {
            Self::Periodic { growth_rate, .. } => Some(*growth_rate),
            Self::Escapes { .. } => None,
        }
    }
}

/// The Floquet analyses of the rows `rows` (indices into `row_values`, in
/// the given order) of a `row_values x column_values` grid:
/// `case(row value, column value)` gives a cell's excitation and its
/// period (s). The values are in whatever units `case` takes.
///
/// Rows are processed in parallel (rayon, [`crate::parallel`]), each
/// one's columns in the given order. The first column of a row, and any
/// after an escape, is analysed by [`floquet_with`] from `guess`; every
/// other one is continued from the orbit of the column before it
/// (extrapolated from the two before it when both were solved) by
/// [`floquet_from_neighbour`]. When a cell escapes and `retry` is given,
/// [`floquet_with`] is run again from `guess` with the options `retry`
/// (e.g. a longer transient, [`FloquetOptions::transient_periods`]) and
/// the same `method`; its result replaces the escape when it succeeds.
/// When that escapes too, it is run once more with the options `retry` on
/// the method's grid twice as fine ([`PeriodStepper::refined`], where the
/// method has one), and its result replaces the escape when it succeeds.
/// `progress` is called once per cell, from the worker threads, after
/// the cell is done.
///
/// Returns, for each entry of `rows` in order, its cells in column
/// order. A row's result does not depend on which other rows are
/// computed nor on the number of threads.
///
/// # Errors
/// [`AnalysisError::InvalidSetting`] for a row index outside
/// `row_values` or more than [`MAX_CHART_CELLS`] evaluated cells
/// (`rows.len() x column_values.len()`), before any analysis runs; the
/// errors of [`floquet_with`] and [`floquet_from_neighbour`] that do not
/// mean an escaping response (e.g. a period that is not finite and
/// positive), that of the first failing row in `rows` order reported.
#[allow(clippy::too_many_arguments)]
pub fn floquet_grid_rows<Mo, E, F, P, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    row_values: &[f64],
    column_values: &[f64],
    rows: &[usize],
    case: F,
    guess: &SVector<f64, NX>,
    options: &FloquetOptions,
    method: &P,
    retry: Option<&FloquetOptions>,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<Vec<GridOutcome>>, AnalysisError>
where
    Mo: Model<NQ, NX, NU>,
    E: Excitation<NU>,
    F: Fn(f64, f64) -> (E, f64) + Sync,
    P: PeriodStepper<NX>,
{
    check_cell_count(
        rows.len(),
        column_values.len(),
        "columns",
        "rows x columns above MAX_CHART_CELLS = 1e7 cells",
    )?;
    if let Some(&r) = rows.iter().find(|&&r| r >= row_values.len()) {
        return Err(AnalysisError::InvalidSetting {
            name: "row",
            value: r as f64,
            reason: "outside the grid",
        });
    }
    crate::parallel::try_map_slice(rows, |&r| {
        let row_value = row_values[r];
        // Each cell is continued from the previous one's orbit
        // (`floquet_from_neighbour`); the first, and any after an
        // escape, starts from `guess` with a transient.
        let mut neighbour: Option<Neighbour<NX>> = None;
        let mut cells = Vec::with_capacity(column_values.len());
        for &c in column_values {
            let (excitation, period) = case(row_value, c);
            let mut result = match &neighbour {
                Some(n) => floquet_from_neighbour(model, &excitation, period, n, options, method),
                None => floquet_with(model, &excitation, period, guess, options, method),
            };
            if let (Some(retry), Err(e)) = (retry, &result) {
                if e.is_escape() {
                    // The longer transient, then (the shooting of a
                    // discretised orbit can stall where the grid meets a
                    // kink of the flow, an orifice's flow reversal) once
                    // more on a grid twice as fine.
                    let (again, _) = floquet_refining(
                        model,
                        &excitation,
                        period,
                        guess,
                        retry,
                        method,
                        1,
                        c,
                        &mut Vec::new(),
                    );
                    if again.is_ok() {
                        result = again;
                    }
                }
            }
            let cell = match result {
                Ok(analysis) => {
                    neighbour = Some(match &neighbour {
                        Some(n) => n.then(&analysis),
                        None => Neighbour::of(&analysis),
                    });
                    GridOutcome::Periodic {
                        max_modulus: analysis.max_modulus,
                        growth_rate: analysis.growth_rate,
                    }
                }
                Err(e) if e.is_escape() => {
                    neighbour = None;
                    GridOutcome::Escapes {
                        reason: e.to_string(),
                    }
                }
                Err(e) => return Err(e),
            };
            cells.push(cell);
            progress();
        }
        Ok(cells)
    })
}

#[cfg(test)]
mod tests {
    use std::f64::consts::PI;

    use nalgebra::Complex;

    use super::*;
    use crate::analysis::test_models::{Fragile, Mathieu, Maxwell, ParametricPair, ThreeDof};
    use crate::excitation::Harmonic;
    use crate::integrate::Tolerances;
    use crate::model::InputSample;

    fn ok<T>(r: Result<T, AnalysisError>) -> T {
        match r {
            Ok(v) => v,
            Err(e) => panic!("{e}"),
        }
    }

    fn modulation(eps: f64, omega: f64) -> Harmonic {
        Harmonic {
            amplitude: eps,
            omega,
            phase: 0.0,
        }
    }

    /// First-order averaging of `x'' + 2 mu x' + w0^2 (1 + eps cos w t) x = 0`
    /// near `w = 2 w0` (Nayfeh & Mook, *Nonlinear Oscillations*, 1979,
    /// Sec. 5.4): with `x = A cos(nu t) + B sin(nu t)`, `nu = w / 2`,
    /// `A' = -mu A + (delta - q) B`, `B' = -(delta + q) A - mu B`, where
    /// `delta = (w0^2 - nu^2) / (2 nu)` and `q = eps w0^2 / (4 nu)`. The
    /// exponents are `-mu +- sqrt(q^2 - delta^2)`: unstable iff
    /// `q^2 > mu^2 + delta^2`, i.e.
    /// `eps > eps_c = (4 nu / w0^2) sqrt(mu^2 + delta^2)` (`= 4 zeta` at
    /// `w = 2 w0`), and undamped transition curves `w = 2 w0 -+ eps w0 / 2`.
    fn first_order_threshold(w0: f64, zeta: f64, omega: f64) -> f64 {
        let nu = omega / 2.0;
        let mu = zeta * w0;
        let delta = (w0 * w0 - nu * nu) / (2.0 * nu);
        4.0 * nu / (w0 * w0) * (mu * mu + delta * delta).sqrt()
    }

    #[test]
    fn undamped_mathieu_conserves_phase_volume_and_grows_at_the_tongue() {
        let w0 = 2.0 * PI;
        let model = Mathieu { w0, zeta: 0.0 };
        let eps = 0.05;
        let omega = 2.0 * w0;
        let period = 2.0 * PI / omega;
        let f = ok(floquet(
            &model,
            &modulation(eps, omega),
            period,
            &SVector::zeros(),
            &FloquetOptions::default(),
        ));
        // Liouville: tr J = 0, so det X(T) = 1.
        let det = f.orbit.monodromy.determinant();
        assert!((det - 1.0).abs() < 1e-8, "det = {det}");
        let product = f.multipliers[0].modulus * f.multipliers[1].modulus;
        assert!((product - 1.0).abs() < 1e-8);
        // At the tongue centre the first-order growth rate is q = eps w0 / 4.
        let expected = (eps * w0 / 4.0 * period).exp();
        println!(
            "undamped mathieu eps = {eps}: max |mu| = {:.8}, first order {expected:.8}",
            f.max_modulus
        );
        assert!((f.growth_rate - eps * w0 / 4.0).abs() < 0.02 * eps * w0 / 4.0);
        // The orbit is the trivial one.
        assert!(f.orbit.x0.amax() == 0.0);
    }

    #[test]
    fn damped_mathieu_determinant_is_exp_of_trace() {
        let (w0, zeta) = (3.0, 0.02);
        let model = Mathieu { w0, zeta };
        let omega = 1.7 * w0;
        let period = 2.0 * PI / omega;
        let m = ok(monodromy(
            &model,
            &modulation(0.3, omega),
            0.0,
            period,
            &SVector::from([0.1, -0.2]),
            512,
        ));
        let det = m.matrix.determinant();
        let expected = (-2.0 * zeta * w0 * period).exp();
        assert!((det - expected).abs() < 1e-9, "{det} vs {expected}");
    }

    /// Edges of the principal tongue, undamped: bisection in `w` on
    /// `max |mu| > 1`, against the first-order curves `2 w0 -+ eps w0 / 2`
    /// (error O(eps^2 w0)) and the classical expansion of the Mathieu
    /// characteristic values `a = 1 -+ q - q^2/8 +- q^3/64 - q^4/1536`
    /// (Abramowitz & Stegun 20.2.25) with `a = 4 w0^2 / w^2`,
    /// `q = a eps / 2` (error O(q^5)).
    #[test]
    fn undamped_transition_curves_match_theory() {
        let w0 = 1.0;
        let eps = 0.05;
        let model = Mathieu { w0, zeta: 0.0 };
        let options = FloquetOptions::default().transient_periods(0);
        let unstable = |omega: f64| -> bool {
            let f = ok(floquet(
                &model,
                &modulation(eps, omega),
                2.0 * PI / omega,
                &SVector::zeros(),
                &options,
            ));
            f.max_modulus > 1.0 + 1e-10
        };
        let edge = |mut inside: f64, mut outside: f64| {
            assert!(unstable(inside) && !unstable(outside));
            while (inside - outside).abs() > 1e-7 {
                let mid = 0.5 * (inside + outside);
                if unstable(mid) {
                    inside = mid;
                } else {
                    outside = mid;
                }
            }
            0.5 * (inside + outside)
        };
        let lower = edge(2.0 * w0, 2.0 * w0 - eps * w0);
        let upper = edge(2.0 * w0, 2.0 * w0 + eps * w0);
        // Classical expansion: solve a = a_edge(a eps / 2) by fixed point.
        let classical = |sign: f64| {
            let mut a: f64 = 1.0;
            for _ in 0..100 {
                let q = a * eps / 2.0;
                a = 1.0 + sign * q - q * q / 8.0 - sign * q.powi(3) / 64.0 - q.powi(4) / 1536.0;
            }
            2.0 * w0 / a.sqrt()
        };
        // a = 4 w0^2 / w^2 is larger on the lower edge in w.
        let (c_lower, c_upper) = (classical(1.0), classical(-1.0));
        let (f_lower, f_upper) = (2.0 * w0 - eps * w0 / 2.0, 2.0 * w0 + eps * w0 / 2.0);
        println!(
            "tongue eps = {eps}: computed [{lower:.7}, {upper:.7}], first order \
             [{f_lower:.7}, {f_upper:.7}], A&S 20.2.25 [{c_lower:.7}, {c_upper:.7}]"
        );
        assert!((lower - f_lower).abs() < eps * eps * w0);
        assert!((upper - f_upper).abs() < eps * eps * w0);
        assert!((lower - c_lower).abs() < 1e-5);
        assert!((upper - c_upper).abs() < 1e-5);
    }

    #[test]
    fn damped_threshold_matches_first_order_formula() {
        let w0 = 2.0 * PI;
        let zeta = 0.005;
        let model = Mathieu { w0, zeta };
        for omega in [2.0 * w0, 2.0 * w0 * 1.004] {
            let expected = first_order_threshold(w0, zeta, omega);
            let t = ok(threshold_amplitude(
                &model,
                |eps| modulation(eps, omega),
                2.0 * PI / omega,
                &SVector::zeros(),
                0.0,
                0.1,
                &ThresholdOptions::default(),
            ));
            let Threshold::Found {
                amplitude,
                lower,
                upper,
                max_modulus_lower,
                max_modulus_upper,
                ..
            } = t
            else {
                panic!("{t:?}");
            };
            println!(
                "damped mathieu zeta = {zeta}, w / 2 w0 = {:.4}: eps_c computed {amplitude:.6}, \
                 first order {expected:.6}",
                omega / (2.0 * w0)
            );
            assert!(max_modulus_lower <= 1.0 && max_modulus_upper > 1.0);
            assert!(upper - lower <= 1e-4 * upper);
            assert!((amplitude - expected).abs() < 0.01 * expected);
        }
        // At w = 2 w0 the formula is eps_c = 4 zeta.
        assert!((first_order_threshold(w0, zeta, 2.0 * w0) - 4.0 * zeta).abs() < 1e-15);
    }

    #[test]
    fn threshold_outcomes_without_a_crossing() {
        let w0 = 2.0 * PI;
        let model = Mathieu { w0, zeta: 0.005 };
        let omega = 2.0 * w0;
        let options = ThresholdOptions::default().scan_points(3);
        let below = ok(threshold_amplitude(
            &model,
            |eps| modulation(eps, omega),
            2.0 * PI / omega,
            &SVector::zeros(),
            0.0,
            0.015,
            &options,
        ));
        assert!(
            matches!(below, Threshold::NoneBelow { max_amplitude, max_modulus }
                if max_amplitude == 0.015 && max_modulus < 1.0),
            "{below:?}"
        );
        let above = ok(threshold_amplitude(
            &model,
            |eps| modulation(eps, omega),
            2.0 * PI / omega,
            &SVector::zeros(),
            0.03,
            0.05,
            &options,
        ));
        assert!(
            matches!(above, Threshold::UnstableAtMin { amplitude, .. } if amplitude == 0.03),
            "{above:?}"
        );
    }

    #[test]
    fn escaping_response_is_reported_not_extrapolated() {
        // The input leaves the model's range (|u| > 1) before anything
        // becomes unstable: the multipliers stay at exp(-0.1 T).
        let t = ok(threshold_amplitude(
            &Fragile,
            |a| modulation(a, 1.0),
            2.0 * PI,
            &SVector::zeros(),
            0.1,
            2.0,
            &ThresholdOptions::default(),
        ));
        match t {
            Threshold::ResponseEscapes {
                amplitude,
                last_stable,
                reason,
            } => {
                assert!((amplitude - 1.05).abs() < 1e-12, "{amplitude}");
                assert_eq!(last_stable.map(|a| (a * 1e4).round()), Some(8125.0));
                assert!(reason.contains("non-finite"), "{reason}");
            }
            other => panic!("{other:?}"),
        }
    }

    /// Eq. 16-like pair: on the invariant manifold `theta = 0` the bounce
    /// is the linear harmonic response `Z = F / |w1^2 - w^2 + 2 i zeta1 w1 w|`,
    /// and the roll block is a damped Mathieu equation with
    /// `eps = alpha3 Z / w2^2`; so the threshold force is
    /// `F_c = eps_c w2^2 / alpha3 |w1^2 - w^2 + 2 i zeta1 w1 w|`.
    #[test]
    fn sway_threshold_on_the_invariant_manifold() {
        let w2 = 2.0 * PI * 0.5;
        let model = ParametricPair {
            w1: 2.0 * w2,
            zeta1: 0.05,
            w2,
            zeta2: 0.01,
            alpha1: 0.0,
            alpha2: 3.0,
            alpha3: 20.0,
        };
        let omega = 2.0 * w2;
        let period = 2.0 * PI / omega;
        let force = |f: f64| modulation(f, omega);
        let eps_c = first_order_threshold(w2, model.zeta2, omega);
        let dyn_stiffness = Complex::new(
            model.w1 * model.w1 - omega * omega,
            2.0 * model.zeta1 * model.w1 * omega,
        )
        .norm();
        let expected = eps_c * w2 * w2 / model.alpha3 * dyn_stiffness;
        let t = ok(threshold_amplitude(
            &model,
            force,
            period,
            &SVector::zeros(),
            0.0,
            0.3,
            &ThresholdOptions::default(),
        ));
        let Threshold::Found { amplitude, .. } = t else {
            panic!("{t:?}");
        };
        println!("parametric pair: F_c computed {amplitude:.6}, first order {expected:.6} m/s^2");
        assert!((amplitude - expected).abs() < 0.01 * expected);

        // A guess off the manifold is pulled back onto it by Newton, also
        // where the sway is unstable.
        let guess = SVector::from([0.0, 1e-3, 0.0, 0.0]);
        let fl = ok(floquet(
            &model,
            &force(1.5 * expected),
            period,
            &guess,
            &FloquetOptions::default(),
        ));
        // To the shooting tolerance (1e-12 |x0|max).
        assert!(fl.orbit.x0[1].abs() < 1e-9 && fl.orbit.x0[3].abs() < 1e-9);
        assert!(fl.orbit.relative_residual <= 1e-12);
        assert!(fl.orbit.residual <= 1e-12 * fl.orbit.x0.amax());
        assert!(fl.max_modulus > 1.0);
        // The bounce block is block-diagonal in X(T): its multipliers are
        // those of the damped bounce, exp((-zeta1 w1 +- i w1 sqrt(1-zeta1^2)) T).
        let bounce = (-model.zeta1 * model.w1 * period).exp();
        let m = &fl.multipliers;
        assert!(
            m.iter()
                .filter(|m| (m.modulus - bounce).abs() < 1e-6)
                .count()
                == 2
        );
    }

    /// A linear time-invariant model has multipliers `exp(lambda T)`
    /// whatever the forcing; the forced orbit is the harmonic response.
    #[test]
    fn lti_multipliers_are_exponentials_of_eigenvalues() {
        let model = ThreeDof::paper();
        let (amp, f_hz) = (0.01, 1.5);
        let excitation = Harmonic::from_hz(amp, f_hz);
        let period = 1.0 / f_hz;
        let fl = ok(floquet(
            &model,
            &excitation,
            period,
            &SVector::zeros(),
            &FloquetOptions::default(),
        ));
        let a = model.jacobian(&SVector::zeros(), &InputSample::zero());
        let lambdas = ok(super::super::state_space_eigenvalues(&a));
        for l in &lambdas {
            let expected = (l * period).exp();
            let nearest = fl
                .multipliers
                .iter()
                .map(|m| (Complex::new(m.re, m.im) - expected).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(nearest < 1e-7, "{l}: {nearest:e}");
        }
        // Bounce: z(0) = Re(H(i w) A), H = (4kz + 4cz i w) / (4kz - Mc w^2 + 4cz i w).
        let w = 2.0 * PI * f_hz;
        let num = Complex::new(4.0 * model.kz, 4.0 * model.cz * w);
        let den = Complex::new(4.0 * model.kz - model.mc * w * w, 4.0 * model.cz * w);
        let z0 = (num / den).re * amp;
        assert!(
            (fl.orbit.x0[0] - z0).abs() < 1e-8 * amp,
            "{} vs {z0}",
            fl.orbit.x0[0]
        );
        assert!(fl.orbit.x0[1].abs() < 1e-15 && fl.orbit.x0[2].abs() < 1e-15);
        assert!(fl.is_stable());
        assert!(fl.orbit.iterations <= 2);
    }

    #[test]
    fn refined_period_steppers_take_twice_the_steps() {
        let model = ThreeDof::paper();
        let x0 = SVector::<f64, 6>::zeros();
        let steps = |p: &SpectralRk4, f: f64| {
            ok(steps_per_period(
                &model,
                &Harmonic::from_hz(0.01, f),
                1.0 / f,
                &x0,
                p,
            ))
        };
        let coarse = FloquetOptions::default().spectral_rk4();
        let Some(fine) = PeriodStepper::<6>::refined(&coarse) else {
            panic!("no refinement of {coarse:?}");
        };
        assert_eq!((fine.steps_per_period, fine.max_h_lambda), (512, 0.25));
        // Set by the minimum at 1 Hz, by the spectral radius at 0.01 Hz:
        // twice as many either way (to the rounding up of the latter).
        assert_eq!((steps(&coarse, 1.0), steps(&fine, 1.0)), (256, 512));
        let (n, n2) = (steps(&coarse, 0.01), steps(&fine, 0.01));
        assert!(n > 256 && (n2 == 2 * n || n2 + 1 == 2 * n), "{n} -> {n2}");
        // No refinement beyond the step limit.
        let limited = SpectralRk4 {
            steps_per_period: 200,
            max_steps_per_period: 300,
            ..coarse
        };
        assert_eq!(PeriodStepper::<6>::refined(&limited), None);
        let rk4 = Rk4::new(0.01).with_every(7);
        assert_eq!(
            PeriodStepper::<6>::refined(&rk4),
            Some(Rk4::new(0.005).with_every(7))
        );
        let dopri = Dopri5::new(Tolerances::default());
        assert!(PeriodStepper::<6>::refined(&dopri).is_none());
    }

    #[test]
    fn stiffness_beyond_step_limit_is_an_error() {
        let model = ThreeDof::paper();
        let r = floquet(
            &model,
            &Harmonic::from_hz(0.01, 0.01),
            100.0,
            &SVector::zeros(),
            &FloquetOptions::default().max_steps_per_period(1000),
        );
        assert!(
            matches!(r, Err(AnalysisError::TooManySteps { limit: 1000, required, .. }) if required > 1000),
            "{r:?}"
        );
        let r = floquet(
            &model,
            &Harmonic::from_hz(0.01, 1.0),
            -1.0,
            &SVector::zeros(),
            &FloquetOptions::default(),
        );
        assert!(matches!(
            r,
            Err(AnalysisError::InvalidSetting { name: "period", .. })
        ));
    }

    #[test]
    fn stability_chart_is_deterministic_and_matches_single_runs() {
        let w0 = 2.0 * PI;
        let model = Mathieu { w0, zeta: 0.005 };
        let freqs = [1.9, 2.0, 2.1];
        let amps = [0.01, 0.05, 0.15, 0.3];
        let options = FloquetOptions::default().steps_per_period(128);
        let run = |threads: usize| -> StabilityChart {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build();
            let pool = match pool {
                Ok(p) => p,
                Err(e) => panic!("{e}"),
            };
            ok(pool.install(|| {
                stability_chart(
                    &model,
                    &freqs,
                    &amps,
                    |f, a| modulation(a, 2.0 * PI * f),
                    &SVector::zeros(),
                    &options,
                )
            }))
        };
        let one = run(1);
        let three = run(3);
        assert_eq!(one, three);
        assert_eq!(one.cells.len(), 12);
        for (i, f) in freqs.iter().enumerate() {
            for (j, a) in amps.iter().enumerate() {
                let cell = one.cell(i, j).cloned();
                let single = ok(floquet(
                    &model,
                    &modulation(*a, 2.0 * PI * f),
                    1.0 / f,
                    &SVector::zeros(),
                    &options,
                ));
                assert_eq!(cell.and_then(|c| c.max_modulus()), Some(single.max_modulus));
                let eps_c = first_order_threshold(w0, 0.005, 2.0 * PI * f);
                // Away from the boundary, the classification follows eps_c.
                if (a - eps_c).abs() > 0.3 * eps_c {
                    assert_eq!(single.max_modulus > 1.0, *a > eps_c, "f = {f}, eps = {a}");
                }
            }
        }
        assert!(one.cell(3, 0).is_none() && one.cell(0, 4).is_none());
    }

    #[test]
    fn grid_rows_match_the_chart_on_a_subset_of_rows() {
        use std::sync::atomic::{AtomicUsize, Ordering};
        let model = Mathieu {
            w0: 2.0 * PI,
            zeta: 0.005,
        };
        let freqs = [1.9, 2.0, 2.1];
        let amps = [0.01, 0.05, 0.15, 0.3];
        let options = FloquetOptions::default().steps_per_period(128);
        let exc = |f: f64, a: f64| modulation(a, 2.0 * PI * f);
        let chart = ok(stability_chart(
            &model,
            &freqs,
            &amps,
            exc,
            &SVector::zeros(),
            &options,
        ));
        let ticks = AtomicUsize::new(0);
        let rows = ok(floquet_grid_rows(
            &model,
            &freqs,
            &amps,
            &[2, 0],
            |f, a| (exc(f, a), 1.0 / f),
            &SVector::zeros(),
            &options,
            &options.spectral_rk4(),
            Some(&options.transient_periods(10)),
            &|| {
                ticks.fetch_add(1, Ordering::Relaxed);
            },
        ));
        assert_eq!(ticks.load(Ordering::Relaxed), 8);
        assert_eq!(rows.len(), 2);
        for (row, i) in rows.iter().zip([2, 0]) {
            assert_eq!(row.len(), amps.len());
            for (j, cell) in row.iter().enumerate() {
                let chart_cell = chart.cell(i, j).and_then(ChartCell::max_modulus);
                assert_eq!(cell.max_modulus(), chart_cell);
                let rate = cell.max_modulus().map(|m| m.ln() / (1.0 / freqs[i]));
                assert_eq!(cell.growth_rate(), rate);
            }
        }
        let outside = floquet_grid_rows(
            &model,
            &freqs,
            &amps,
            &[3],
            |f, a| (exc(f, a), 1.0 / f),
            &SVector::zeros(),
            &options,
            &options.spectral_rk4(),
            None,
            &|| {},
        );
        assert!(matches!(
            outside,
            Err(AnalysisError::InvalidSetting { name: "row", .. })
        ));
    }

    /// Largest distance between two lists of multipliers (both sorted by
    /// decreasing modulus).
    fn multiplier_distance(a: &[Multiplier], b: &[Multiplier]) -> f64 {
        assert_eq!(a.len(), b.len());
        a.iter()
            .zip(b)
            .map(|(p, q)| Complex::new(p.re - q.re, p.im - q.im).norm())
            .fold(0.0, f64::max)
    }

    /// The Maxwell element with a damper of `c = k2 / 2000` makes the
    /// model stiff (an eigenvalue near -2000 1/s against oscillations near
    /// 1.7 rad/s); the cubic spring makes `J` depend on the state (the
    /// coupling `dJ/dx . k` of RODAS4's augmented stages) and the force
    /// makes it non-autonomous. The reference is the default RK4 with
    /// `h |lambda|max <= 0.5` (some 19 000 steps a period), whose error on
    /// the slow multipliers is of order `(h w)^4 ~ 1e-14` and on the fast
    /// one nil (both give `exp(-2000 T)`, which underflows to 0).
    /// RODAS4 at `rtol = 1e-10` keeps the local error of `(x, X)` near
    /// 1e-10 per step; over the few hundred steps of a period the global
    /// error stays below 1e-7, the tolerance of the comparison.
    #[test]
    fn rodas4_multipliers_of_a_stiff_model_agree_with_small_step_rk4() {
        let model = Maxwell {
            c: 5.0 / 2000.0,
            ..Maxwell::default()
        };
        let omega = 1.3;
        let period = 2.0 * PI / omega;
        let force = Harmonic {
            amplitude: 0.5,
            omega,
            phase: 0.0,
        };
        let opts = FloquetOptions::default();
        let guess = SVector::<f64, 3>::zeros();
        let rk4 = ok(floquet(&model, &force, period, &guess, &opts));
        let rodas4 = Rodas4::new(Tolerances::new(1e-10, 1e-12));
        let stiff = ok(floquet_with(&model, &force, period, &guess, &opts, &rodas4));
        let distance = multiplier_distance(&rk4.multipliers, &stiff.multipliers);
        println!(
            "stiff maxwell: rk4 {} steps/period {:?}; rodas4 {} steps/period {:?}; distance {distance:.2e}",
            rk4.orbit.steps_per_period,
            rk4.multipliers,
            stiff.orbit.steps_per_period,
            stiff.multipliers
        );
        assert!(distance < 1e-7, "{distance:e}");
        // The orbit itself: the shooting residual bounds each side's
        // fixed point, the integrators' errors their difference.
        assert!((rk4.orbit.x0 - stiff.orbit.x0).amax() < 1e-7);
        assert!(rk4.orbit.x0.amax() > 0.05, "a forced, non-trivial orbit");
        // RK4's steps are bound by stability, RODAS4's by accuracy: ten
        // times the stiffness leaves RODAS4's step count nearly unchanged
        // (where RK4's would grow tenfold).
        assert!(stiff.orbit.steps_per_period * 10 < rk4.orbit.steps_per_period);
        let stiffer = Maxwell {
            c: 5.0 / 20_000.0,
            ..Maxwell::default()
        };
        let s10 = ok(floquet_with(
            &stiffer, &force, period, &guess, &opts, &rodas4,
        ));
        println!(
            "ten times stiffer: rodas4 {} steps/period",
            s10.orbit.steps_per_period
        );
        assert!(s10.orbit.steps_per_period < 2 * stiff.orbit.steps_per_period);
    }

    /// A time-dependent Jacobian (the Mathieu modulation) through the
    /// adaptive steppers: DOPRI5 and RODAS4 against RK4 on 4096 steps a
    /// period (error `(h w)^4 / 120 ~ 1e-15` per step), in the tongue where
    /// the largest multiplier is above 1. The adaptive runs at
    /// `rtol = 1e-10` are held to 1e-7, as above.
    #[test]
    fn adaptive_steppers_agree_with_rk4_on_a_modulated_oscillator() {
        let (w0, zeta) = (2.0 * PI, 0.01);
        let model = Mathieu { w0, zeta };
        let omega = 2.0 * w0;
        let period = 2.0 * PI / omega;
        let excitation = modulation(0.2, omega);
        let opts = FloquetOptions::default().steps_per_period(4096);
        let guess = SVector::from([0.0, 0.0]);
        let rk4 = ok(floquet(&model, &excitation, period, &guess, &opts));
        assert!(rk4.max_modulus > 1.0);
        let tol = Tolerances::new(1e-10, 1e-12);
        let dopri = ok(floquet_with(
            &model,
            &excitation,
            period,
            &guess,
            &opts,
            &Dopri5::new(tol),
        ));
        let rodas = ok(floquet_with(
            &model,
            &excitation,
            period,
            &guess,
            &opts,
            &Rodas4::new(tol),
        ));
        let d_dopri = multiplier_distance(&rk4.multipliers, &dopri.multipliers);
        let d_rodas = multiplier_distance(&rk4.multipliers, &rodas.multipliers);
        println!("mathieu: dopri5 {d_dopri:.2e}, rodas4 {d_rodas:.2e}");
        assert!(d_dopri < 1e-7 && d_rodas < 1e-7);
        // Liouville holds for every method.
        let expected = (-2.0 * zeta * w0 * period).exp();
        for m in [&rk4, &dopri, &rodas] {
            assert!((m.orbit.monodromy.determinant() - expected).abs() < 1e-7);
        }
    }

    /// `monodromy` (RK4 on `steps` equal steps) is `monodromy_with` an
    /// `Rk4` of step `T / steps`, bit for bit.
    #[test]
    fn monodromy_is_the_rk4_stepper_bit_for_bit() {
        let model = Mathieu {
            w0: 3.0,
            zeta: 0.02,
        };
        let period = 2.0 * PI / 5.1;
        let x0 = SVector::from([0.1, -0.2]);
        let e = modulation(0.3, 5.1);
        let a = ok(monodromy(&model, &e, 0.0, period, &x0, 300));
        let b = ok(monodromy_with(
            &model,
            &e,
            0.0,
            period,
            &x0,
            &Rk4::new(period / 300.0),
        ));
        assert_eq!(a, b);
    }

    /// The bounce of the linearized 3-DOF under `z0 = A cos(w t)` settles
    /// slowly (damping ratio of a few percent): after the three transient
    /// periods the state is still off the orbit, and the default tolerance
    /// (1e-12 of the orbit's scale) makes the shooting correct it. The
    /// orbit at t = 0 is `z = A Re(H)`, `z' = A Re(i w H)` with
    /// `H = (4 k_z + 4 i c_z w) / (4 k_z - m_c w^2 + 4 i c_z w)`; RK4 on
    /// 256 steps a period (`h w = 2 pi / 256`) keeps the discrete orbit
    /// within `N (h w)^5 / 120 ~ 2e-8` of it, held to 1e-7 relative.
    #[test]
    fn the_default_tolerance_does_not_take_a_transient_for_the_orbit() {
        let model = ThreeDof::paper();
        let f_hz = 1.3;
        let w = 2.0 * PI * f_hz;
        let a = 0.01;
        let fl = ok(floquet(
            &model,
            &Harmonic::from_hz(a, f_hz),
            1.0 / f_hz,
            &SVector::zeros(),
            &FloquetOptions::default(),
        ));
        let h = Complex::new(4.0 * model.kz, 4.0 * model.cz * w)
            / Complex::new(4.0 * model.kz - model.mc * w * w, 4.0 * model.cz * w);
        let z = a * h.re;
        let v = a * (Complex::new(0.0, w) * h).re;
        println!(
            "orbit z {:.12e} vs {z:.12e}, z' {:.12e} vs {v:.12e}; {} newton iterations, relative residual {:.2e}",
            fl.orbit.x0[0], fl.orbit.x0[3], fl.orbit.iterations, fl.orbit.relative_residual
        );
        assert!(fl.orbit.iterations >= 1);
        assert!(fl.orbit.relative_residual <= 1e-12);
        assert!((fl.orbit.x0[0] - z).abs() < 1e-7 * z.abs());
        assert!((fl.orbit.x0[3] - v).abs() < 1e-7 * v.abs());
    }

    #[test]
    fn the_zero_scale_is_the_root_of_the_smallest_normal() {
        assert_eq!(ZERO_SCALE, f64::MIN_POSITIVE.sqrt());
    }

    /// Sizes asked for by the caller are refused before any analysis runs.
    #[test]
    fn chart_and_scan_sizes_are_bounded() {
        let model = Mathieu { w0: 1.0, zeta: 0.1 };
        let many = vec![0.1; 4000];
        let e = stability_chart(
            &model,
            &many,
            &many,
            |_, a| modulation(a, 2.0),
            &SVector::zeros(),
            &FloquetOptions::default(),
        );
        assert!(
            matches!(
                e,
                Err(AnalysisError::InvalidSetting {
                    name: "amplitudes",
                    ..
                })
            ),
            "{e:?}"
        );
        let e = threshold_amplitude(
            &model,
            |a| modulation(a, 2.0),
            PI,
            &SVector::zeros(),
            0.0,
            1.0,
            &ThresholdOptions::default().scan_points(MAX_SCAN_POINTS + 1),
        );
        assert!(
            matches!(
                e,
                Err(AnalysisError::InvalidSetting {
                    name: "scan_points",
                    ..
                })
            ),
            "{e:?}"
        );
    }
}
