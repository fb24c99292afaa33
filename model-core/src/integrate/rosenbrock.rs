//! RODAS4: an L-stable, stiffly accurate Rosenbrock method of order 4
//! with an embedded order-3 error estimate, for stiff models.
//!
//! Source: E. Hairer and G. Wanner, *Solving Ordinary Differential
//! Equations II. Stiff and Differential-Algebraic Problems*, 2nd ed.,
//! Springer 1996, Sec. VI.4 (method RODAS, coefficient set `METH = 1` of
//! their code `rodas.f`). Per step: six stages with six right-hand-side
//! evaluations, one Jacobian and one LU factorization.
//!
//! # The method
//!
//! For `x' = f(t, x)` with `J = df/dx` and `f_t = df/dt` at `(t_n, x_n)`
//! and `W = I / (h gamma) - J`, stage `i = 1..6` solves
//!
//! ```text
//! W k_i = f(t_n + c_i h, x_n + sum_{j<i} a_ij k_j)
//!         + (1/h) sum_{j<i} C_ij k_j + h d_i f_t
//! ```
//!
//! and the step is `x_{n+1} = x_n + sum_{j<6} a_6j k_j + k_6` with
//! `a_6j = a_5j` for `j < 5`, `a_65 = 1` (stiffly accurate: the last stage
//! *is* the solution), while the order-3 embedded solution stops before
//! `k_6`, so the local error estimate is `k_6` itself. Coefficients
//! (transformed form, `gamma = 0.25`):
//!
//! ```text
//! c2 = 0.386   c3 = 0.21   c4 = 0.63   c5 = c6 = 1
//! d1 = 0.25    d2 = -0.1043   d3 = 0.1035   d4 = -0.0362   d5 = d6 = 0
//!
//! a21 =  1.544
//! a31 =  0.9466785280815826   a32 =  0.2557011698983284
//! a41 =  3.314825187068521    a42 =  2.896124015972201
//! a43 =  0.9986419139977817
//! a51 =  1.221224509226641    a52 =  6.019134481288629
//! a53 = 12.53708332932087     a54 = -0.6878860361058950
//! a6j =  a5j (j < 5),         a65 =  1
//!
//! C21 =  -5.6688
//! C31 =  -2.430093356833875   C32 =  -0.2063599157091915
//! C41 =  -0.1073529058151375  C42 =  -9.594562251023355
//! C43 = -20.47028614809616
//! C51 =   7.496443313967647   C52 = -10.24680431464352
//! C53 = -33.99990352819905    C54 =  11.70890893206160
//! C61 =   8.083246795921522   C62 =  -7.981132988064893
//! C63 = -31.52159432874371    C64 =  16.31930543123136
//! C65 =  -6.058818238834054
//! ```
//!
//! # Non-autonomous inputs
//!
//! A model sees time only through its inputs: `f(t, x) = rhs(x, u(t))`.
//! The `f_t` term is therefore `(d rhs/d u) u'(t) + (d rhs/d u') u''(t)`,
//! from [`Model::input_jacobian`] and the excitation's rate. An
//! [`Excitation`] supplies values and rates but no second derivative, so
//! `u''` is a central difference of the excitation's *rates* about `t_n`
//! with half-width `delta = max(1e-4 h, 1e3 eps max(|t_n|, 1))`: the
//! difference is exact for polynomial inputs up to degree 3 and for a
//! harmonic input resolved by the step its relative error is
//! `(w delta)^2 / 6 < 2e-9`. Models without inputs (`NU = 0`) skip it.
//!
//! # Step control
//!
//! The error of a step is the RMS norm of `k_6` weighted by
//! `atol + rtol max(|x_n|, |x_{n+1}|)` per component; a step is accepted
//! when it is at most 1. The next step size is `h / fac` with
//! `fac = clamp(err^(1/4) / 0.9, 1/6, 5)` and, after an accepted step,
//! Gustafsson's predictive factor
//! `(h_old / h) (err^2 / err_old)^(1/4) / 0.9` when that is larger (as in
//! `rodas.f`); after a rejection the step does not grow. A step that
//! produces a NaN or infinite value is rejected and retried with a quarter
//! of its size. Steps are clipped to land exactly on requested output
//! times; a clipped step does not shrink the steps after it.
//!
//! The Jacobian and `f_t` are evaluated once per accepted point and
//! reused for rejected attempts; every attempt factorizes `W` once.

use nalgebra::{Const, DimMin, SMatrix, SVector};

use super::stepper::{Stepper, Tolerances};
use super::validate::{at_least_one, finite, finite_state, is_finite_non_negative, require};
use crate::error::IntegrationError;
use crate::excitation::Excitation;
use crate::integrate::{Outcome, Stats, Trajectory};
use crate::model::Model;

const GAMMA: f64 = 0.25;
const C2: f64 = 0.386;
const C3: f64 = 0.21;
const C4: f64 = 0.63;
const D1: f64 = 0.25;
const D2: f64 = -0.1043;
const D3: f64 = 0.1035;
const D4: f64 = -0.036_200_000_000_000_23;
const A21: f64 = 1.544;
const A31: f64 = 0.946_678_528_081_582_6;
const A32: f64 = 0.255_701_169_898_328_4;
const A41: f64 = 3.314_825_187_068_521;
const A42: f64 = 2.896_124_015_972_201;
const A43: f64 = 0.998_641_913_997_781_7;
const A51: f64 = 1.221_224_509_226_641;
const A52: f64 = 6.019_134_481_288_629;
const A53: f64 = 12.537_083_329_320_87;
const A54: f64 = -0.687_886_036_105_895;
const C21: f64 = -5.6688;
const C31: f64 = -2.430_093_356_833_875;
const C32: f64 = -0.206_359_915_709_191_5;
const C41: f64 = -0.107_352_905_815_137_5;
const C42: f64 = -9.594_562_251_023_355;
const C43: f64 = -20.470_286_148_096_16;
const C51: f64 = 7.496_443_313_967_647;
const C52: f64 = -10.246_804_314_643_52;
const C53: f64 = -33.999_903_528_199_05;
const C54: f64 = 11.708_908_932_061_6;
const C61: f64 = 8.083_246_795_921_522;
const C62: f64 = -7.981_132_988_064_893;
const C63: f64 = -31.521_594_328_743_71;
const C64: f64 = 16.319_305_431_231_36;
const C65: f64 = -6.058_818_238_834_054;

/// Safety factor of the step size controller.
const SAFETY: f64 = 0.9;
/// Largest growth of the step size from one step to the next.
const FAC_GROW: f64 = 5.0;
/// Largest shrink (`h_new >= h / FAC_SHRINK`).
const FAC_SHRINK: f64 = 6.0;

/// Settings of RODAS4, the L-stable, stiffly accurate Rosenbrock method of
/// order 4 with an embedded order-3 error estimate of Hairer and Wanner
/// (*Solving ODEs II*, 2nd ed., Springer 1996, Sec. VI.4; `rodas.f`,
/// `METH = 1`), for stiff models.
///
/// Each step evaluates the model's analytic [`Model::jacobian`] once, its
/// right-hand side six times and factorizes `I / (h gamma) - J`
/// (`gamma = 1/4`) once by LU. Inputs enter through
/// [`Model::input_jacobian`]: `df/dt = (df/du) u' + (df/du') u''`, with
/// `u''` a central difference of the excitation's rates. The step size
/// follows the RMS error norm with weights `atol + rtol |x|`
/// (Gustafsson's predictive controller); NaN or infinite stages shrink the
/// step. The stage equations and the coefficients are listed in the
/// module source.
///
/// `Const<NX>: DimMin<Const<NX>, Output = Const<NX>>` is the bound
/// nalgebra's LU needs; every concrete size up to 127 meets it.
///
/// All fields are public; the builder-style setters return the changed
/// settings. Settings are checked when an integration starts.
///
/// ```
/// use model_core::integrate::Rodas4;
/// let method = Rodas4::default().with_rtol(1e-8).with_atol(1e-10).with_max_steps(10_000);
/// assert_eq!(method.tol.rtol, 1e-8);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rodas4 {
    /// Error tolerances (shared with [`super::Dopri5`]). Default
    /// `rtol = 1e-6`, `atol = 1e-9`.
    pub tol: Tolerances,
    /// First step size (s); `0` picks one from the tolerances. Default `0`.
    pub h_init: f64,
    /// Smallest step size (s) before
    /// [`IntegrationError::StepSizeTooSmall`]; the floor is never below
    /// `64 eps |t|`. Default `0`.
    pub h_min: f64,
    /// Largest step size (s), `> 0`. Default infinite.
    pub h_max: f64,
    /// Step attempts (accepted plus rejected), at least 1; reaching them
    /// before the end time is the error [`IntegrationError::StepLimit`].
    /// Default `100_000`.
    pub max_steps: usize,
}

impl Default for Rodas4 {
    fn default() -> Self {
        Self {
            tol: Tolerances::default(),
            h_init: 0.0,
            h_min: 0.0,
            h_max: f64::INFINITY,
            max_steps: 100_000,
        }
    }
}

impl Rodas4 {
    /// RODAS4 with these tolerances and the other settings by default.
    pub fn new(tol: Tolerances) -> Self {
        Self {
            tol,
            ..Self::default()
        }
    }

    /// Sets the tolerances.
    #[must_use]
    pub fn with_tolerances(mut self, tol: Tolerances) -> Self {
        self.tol = tol;
        self
    }

    /// Sets the relative tolerance.
    #[must_use]
    pub fn with_rtol(mut self, rtol: f64) -> Self {
        self.tol.rtol = rtol;
        self
    }

    /// Sets the absolute tolerance (units of the states).
    #[must_use]
    pub fn with_atol(mut self, atol: f64) -> Self {
        self.tol.atol = atol;
        self
    }

    /// Sets the first step size (s); `0` chooses it automatically.
    #[must_use]
    pub fn with_h_init(mut self, h: f64) -> Self {
        self.h_init = h;
        self
    }

    /// Sets the smallest step size (s).
    #[must_use]
    pub fn with_h_min(mut self, h: f64) -> Self {
        self.h_min = h;
        self
    }

    /// Sets the largest step size (s).
    #[must_use]
    pub fn with_h_max(mut self, h: f64) -> Self {
        self.h_max = h;
        self
    }

    /// Sets the limit on step attempts.
    #[must_use]
    pub fn with_max_steps(mut self, n: usize) -> Self {
        self.max_steps = n;
        self
    }

    /// Checks the settings.
    ///
    /// # Errors
    /// [`IntegrationError::InvalidSetting`] naming the first bad setting.
    pub fn validate(&self) -> Result<(), IntegrationError> {
        let non_negative = |name, value| {
            require(
                is_finite_non_negative(value),
                name,
                value,
                "must be finite and >= 0",
            )
        };
        self.tol.validate()?;
        non_negative("h_init", self.h_init)?;
        non_negative("h_min", self.h_min)?;
        require(
            self.h_max > 0.0 && self.h_max >= self.h_min,
            "h_max",
            self.h_max,
            "must be > 0 and >= h_min",
        )?;
        at_least_one("max_steps", self.max_steps)
    }

    /// A stepper at `(t0, x0)` that integrates `model` driven by
    /// `excitation` step by step.
    ///
    /// # Errors
    /// [`IntegrationError::InvalidSetting`] for bad settings or a
    /// non-finite `t0`; [`IntegrationError::NonFinite`] for a non-finite
    /// `x0`.
    pub fn stepper<'a, M, E, const NQ: usize, const NX: usize, const NU: usize>(
        &self,
        model: &'a M,
        excitation: &'a E,
        t0: f64,
        x0: SVector<f64, NX>,
    ) -> Result<Rodas4Stepper<'a, M, E, NQ, NX, NU>, IntegrationError>
    where
        M: Model<NQ, NX, NU>,
        E: Excitation<NU>,
        Const<NX>: DimMin<Const<NX>, Output = Const<NX>>,
    {
        self.validate()?;
        finite("t0", t0)?;
        finite_state(&M::STATE_NAMES, t0, &x0)?;
        Ok(Rodas4Stepper {
            method: *self,
            model,
            excitation,
            t: t0,
            x: x0,
            work: Rodas4Work::new(self),
        })
    }

    /// Integrates from `(t0, x0)` to `t_end`, recording the start and every
    /// accepted step.
    ///
    /// # Errors
    /// Those of [`Rodas4::stepper`], [`IntegrationError::InvalidSetting`]
    /// for `t_end < t0` or a non-finite `t_end`, and those of
    /// [`Rodas4Stepper::step`], among them [`IntegrationError::StepLimit`].
    pub fn integrate<M, E, const NQ: usize, const NX: usize, const NU: usize>(
        &self,
        model: &M,
        excitation: &E,
        t0: f64,
        x0: SVector<f64, NX>,
        t_end: f64,
    ) -> Result<Trajectory<NX>, IntegrationError>
    where
        M: Model<NQ, NX, NU>,
        E: Excitation<NU>,
        Const<NX>: DimMin<Const<NX>, Output = Const<NX>>,
    {
        let mut stepper = self.stepper(model, excitation, t0, x0)?;
        check_end(t0, t_end)?;
        let mut traj = Trajectory::new(M::STATE_NAMES);
        traj.push(t0, x0);
        while stepper.t < t_end {
            stepper.step(t_end)?;
            traj.push(stepper.t, stepper.x);
        }
        traj.stats = stepper.work.stats;
        Ok(traj)
    }

    /// Integrates from `times[0]` with the state `x0` and records the state
    /// exactly at every time in `times` (s, non-decreasing), the steps
    /// landing on them.
    ///
    /// # Errors
    /// [`IntegrationError::InvalidSetting`] for an empty, non-finite or
    /// decreasing `times`, plus those of [`Rodas4::integrate`].
    pub fn integrate_at<M, E, const NQ: usize, const NX: usize, const NU: usize>(
        &self,
        model: &M,
        excitation: &E,
        x0: SVector<f64, NX>,
        times: &[f64],
    ) -> Result<Trajectory<NX>, IntegrationError>
    where
        M: Model<NQ, NX, NU>,
        E: Excitation<NU>,
        Const<NX>: DimMin<Const<NX>, Output = Const<NX>>,
    {
        let Some((&t0, rest)) = times.split_first() else {
            return Err(IntegrationError::InvalidSetting {
                name: "times",
                value: 0.0,
                reason: "needs at least one time",
            });
        };
        let mut stepper = self.stepper(model, excitation, t0, x0)?;
        let mut prev = t0;
        for &t in rest {
            check_end(prev, t)?;
            prev = t;
        }
        let mut traj = Trajectory::new(M::STATE_NAMES);
        traj.push(t0, x0);
        for &t in rest {
            stepper.advance_to(t)?;
            traj.push(stepper.t, stepper.x);
        }
        traj.stats = stepper.work.stats;
        Ok(traj)
    }
}

/// Checks that `t_end` is finite and not before `t0` (the start time or
/// the current time of a stepper).
fn check_end(t0: f64, t_end: f64) -> Result<(), IntegrationError> {
    require(
        t_end.is_finite() && t_end >= t0,
        "t_end",
        t_end,
        "must be finite and not before the start time",
    )
}

/// Jacobian, `f` and `f_t` at the current point, reused by rejected attempts.
#[derive(Debug, Clone, Copy, PartialEq)]
struct PointCache<const NX: usize> {
    t: f64,
    x: SVector<f64, NX>,
    f0: SVector<f64, NX>,
    jac: SMatrix<f64, NX, NX>,
    f_t: SVector<f64, NX>,
}

/// What one step attempt produced.
enum Attempt<const NX: usize> {
    /// A finite new state and its weighted error norm.
    Done { x_new: SVector<f64, NX>, err: f64 },
    /// A stage or the new state was NaN or infinite, at this component.
    NonFinite(usize),
}

/// The [`Stepper::Work`] of [`Rodas4`]: the proposed step size, the
/// controller's memory, the Jacobian of the current point (reused by
/// rejected attempts) and the work counters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rodas4Work<const NX: usize> {
    h: f64,
    h_old: f64,
    err_old: f64,
    first: bool,
    rejected_last: bool,
    cache: Option<PointCache<NX>>,
    stats: Stats,
}

impl<const NX: usize> Rodas4Work<NX> {
    /// The work counters so far.
    pub fn stats(&self) -> Stats {
        self.stats
    }

    fn new(method: &Rodas4) -> Self {
        Self {
            h: method.h_init.min(method.h_max),
            h_old: 0.0,
            err_old: 1.0,
            first: true,
            rejected_last: false,
            cache: None,
            stats: Stats::default(),
        }
    }
}

/// An integration in progress: the current time, state, proposed step size
/// and work counters. Created by [`Rodas4::stepper`].
pub struct Rodas4Stepper<'a, M, E, const NQ: usize, const NX: usize, const NU: usize> {
    method: Rodas4,
    model: &'a M,
    excitation: &'a E,
    t: f64,
    x: SVector<f64, NX>,
    work: Rodas4Work<NX>,
}

impl<M, E, const NQ: usize, const NX: usize, const NU: usize> core::fmt::Debug
    for Rodas4Stepper<'_, M, E, NQ, NX, NU>
{
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Rodas4Stepper")
            .field("method", &self.method)
            .field("t", &self.t)
            .field("x", &self.x)
            .field("h", &self.work.h)
            .field("stats", &self.work.stats)
            .finish_non_exhaustive()
    }
}

impl<M, E, const NQ: usize, const NX: usize, const NU: usize> Rodas4Stepper<'_, M, E, NQ, NX, NU>
where
    M: Model<NQ, NX, NU>,
    E: Excitation<NU>,
    Const<NX>: DimMin<Const<NX>, Output = Const<NX>>,
{
    /// Current time (s).
    pub fn t(&self) -> f64 {
        self.t
    }

    /// Current state.
    pub fn x(&self) -> &SVector<f64, NX> {
        &self.x
    }

    /// Step size (s) the controller proposes for the next step (`0` before
    /// the first step when it is chosen automatically).
    pub fn step_size(&self) -> f64 {
        self.work.h
    }

    /// Work counters so far.
    pub fn stats(&self) -> Stats {
        self.work.stats
    }

    /// Steps until the time is exactly `t_target` (s); returns
    /// [`Outcome::Reached`].
    ///
    /// # Errors
    /// [`IntegrationError::InvalidSetting`] when `t_target` is before the
    /// current time or not finite, and those of [`Rodas4Stepper::step`]
    /// (the stepper then stays at the last accepted step).
    pub fn advance_to(&mut self, t_target: f64) -> Result<Outcome, IntegrationError> {
        check_end(self.t, t_target)?;
        while self.t < t_target {
            self.step(t_target)?;
        }
        Ok(Outcome::Reached)
    }

    /// Takes one accepted step, never beyond `t_limit` (s); a step that
    /// would pass it is shortened to end on it exactly. Returns
    /// [`Outcome::Reached`] when a step was accepted (or the time already
    /// is `t_limit`).
    ///
    /// # Errors
    /// [`IntegrationError::StepLimit`] when the step attempts ran out (the
    /// state is then unchanged), [`IntegrationError::StepSizeTooSmall`]
    /// when the step size falls below its floor,
    /// [`IntegrationError::NonFinite`] when even the smallest step gives a
    /// NaN or infinite state, [`IntegrationError::SingularMatrix`] when
    /// `I / (h gamma) - J` is singular, [`IntegrationError::InvalidSetting`]
    /// for a `t_limit` before the current time.
    pub fn step(&mut self, t_limit: f64) -> Result<Outcome, IntegrationError> {
        check_end(self.t, t_limit)?;
        let (model, excitation) = (self.model, self.excitation);
        self.method.step_core(
            model,
            excitation,
            &mut self.t,
            &mut self.x,
            None,
            t_limit,
            &mut self.work,
        )?;
        Ok(Outcome::Reached)
    }
}

impl Rodas4 {
    /// One accepted step of the state (and of `phi`, when given, by the
    /// same stages: see [`Rodas4::attempt_variational`]) from `*t`
    /// towards `t_limit`.
    #[allow(clippy::too_many_arguments)]
    fn step_core<M, E, const NQ: usize, const NX: usize, const NU: usize>(
        &self,
        model: &M,
        excitation: &E,
        t: &mut f64,
        x: &mut SVector<f64, NX>,
        mut phi: Option<&mut SMatrix<f64, NX, NX>>,
        t_limit: f64,
        work: &mut Rodas4Work<NX>,
    ) -> Result<(), IntegrationError>
    where
        M: Model<NQ, NX, NU>,
        E: Excitation<NU>,
        Const<NX>: DimMin<Const<NX>, Output = Const<NX>>,
    {
        if *t >= t_limit {
            return Ok(());
        }
        let cache = match work.cache {
            Some(c) if c.t == *t && c.x == *x => c,
            _ => {
                let c = evaluate_point(model, excitation, *t, x, work);
                work.cache = Some(c);
                c
            }
        };
        if work.h <= 0.0 {
            work.h = self.initial_step(x, &cache.f0, t_limit - *t);
        }
        loop {
            if work.stats.steps + work.stats.rejected >= self.max_steps {
                return Err(IntegrationError::StepLimit {
                    max_steps: self.max_steps,
                    t: *t,
                });
            }
            let remaining = t_limit - *t;
            let h_floor = self.h_min.max(64.0 * f64::EPSILON * t.abs());
            // Land on t_limit when the step would reach it or stop just short.
            let clipped = work.h >= remaining * (1.0 - 1e-12);
            let h = if clipped { remaining } else { work.h };
            if h < h_floor && !clipped {
                return Err(IntegrationError::StepSizeTooSmall { t: *t, h });
            }
            let attempt = match phi.as_deref() {
                None => self.attempt(model, excitation, &cache, h, &mut work.stats)?,
                Some(p) => {
                    self.attempt_variational(model, excitation, &cache, p, h, &mut work.stats)?
                }
            };
            let (x_new, phi_new, err) = match attempt {
                (Attempt::NonFinite(i), _) => {
                    work.stats.rejected += 1;
                    work.rejected_last = true;
                    if h <= h_floor {
                        return Err(IntegrationError::NonFinite {
                            t: *t + h,
                            component: M::STATE_NAMES[i],
                        });
                    }
                    work.h = 0.25 * h;
                    continue;
                }
                (Attempt::Done { x_new, err }, phi_new) => (x_new, phi_new, err),
            };
            if err <= 1.0 {
                let mut fac = (err.powf(0.25) / SAFETY).clamp(1.0 / FAC_GROW, FAC_SHRINK);
                if !work.first {
                    let pred = (work.h_old / h) * (err * err / work.err_old).powf(0.25) / SAFETY;
                    fac = fac.max(pred.clamp(1.0 / FAC_GROW, FAC_SHRINK));
                }
                let mut h_next = h / fac;
                if work.rejected_last {
                    h_next = h_next.min(h);
                }
                if clipped {
                    // The controller approved work.h before the clip.
                    h_next = h_next.max(work.h);
                }
                work.first = false;
                work.h_old = h;
                work.err_old = err.max(1e-2);
                work.rejected_last = false;
                work.h = h_next.min(self.h_max);
                *t = if clipped { t_limit } else { *t + h };
                *x = x_new;
                if let (Some(p), Some(p_new)) = (phi.as_deref_mut(), phi_new) {
                    *p = p_new;
                }
                work.cache = None;
                work.stats.steps += 1;
                return Ok(());
            }
            work.stats.rejected += 1;
            work.rejected_last = true;
            let fac = if err.is_finite() {
                (err.powf(0.25) / SAFETY).clamp(1.0 / FAC_GROW, FAC_SHRINK)
            } else {
                FAC_SHRINK
            };
            if h <= h_floor {
                return Err(IntegrationError::StepSizeTooSmall { t: *t, h });
            }
            work.h = h / fac;
        }
    }

    /// Hairer and Wanner's first-step heuristic `0.01 |x| / |f|` in the
    /// weighted norm, bounded by the span and `h_max`.
    fn initial_step<const NX: usize>(
        &self,
        x: &SVector<f64, NX>,
        f0: &SVector<f64, NX>,
        span: f64,
    ) -> f64 {
        let mut d0 = 0.0;
        let mut d1 = 0.0;
        for i in 0..NX {
            let sc = self.tol.atol + self.tol.rtol * x[i].abs();
            d0 += (x[i] / sc).powi(2);
            d1 += (f0[i] / sc).powi(2);
        }
        let n = NX.max(1) as f64;
        let (d0, d1) = ((d0 / n).sqrt(), (d1 / n).sqrt());
        let h = if d0 < 1e-5 || d1 < 1e-5 {
            1e-6
        } else {
            0.01 * d0 / d1
        };
        h.min(span).min(self.h_max).max(self.h_min)
    }

    /// The state stages of one attempt of size `h` from the cached point.
    fn attempt<M, E, const NQ: usize, const NX: usize, const NU: usize>(
        &self,
        model: &M,
        excitation: &E,
        cache: &PointCache<NX>,
        h: f64,
        stats: &mut Stats,
    ) -> Result<(Attempt<NX>, Option<SMatrix<f64, NX, NX>>), IntegrationError>
    where
        M: Model<NQ, NX, NU>,
        E: Excitation<NU>,
        Const<NX>: DimMin<Const<NX>, Output = Const<NX>>,
    {
        let t = cache.t;
        let x = cache.x;
        let w = SMatrix::<f64, NX, NX>::identity() * (1.0 / (h * GAMMA)) - cache.jac;
        let lu = w.lu();
        stats.factorizations += 1;
        if !lu.is_invertible() {
            return Err(IntegrationError::SingularMatrix { t });
        }
        let solve =
            |b: SVector<f64, NX>| lu.solve(&b).ok_or(IntegrationError::SingularMatrix { t });
        let mut f = |tt: f64, y: &SVector<f64, NX>| {
            stats.rhs_evals += 1;
            model.rhs(y, &excitation.sample(tt))
        };
        let inv_h = 1.0 / h;
        let ft = &cache.f_t;

        let k1 = solve(cache.f0 + ft * (h * D1))?;
        let f2 = f(t + C2 * h, &(x + k1 * A21));
        let k2 = solve(f2 + k1 * (C21 * inv_h) + ft * (h * D2))?;
        let f3 = f(t + C3 * h, &(x + k1 * A31 + k2 * A32));
        let k3 = solve(f3 + (k1 * C31 + k2 * C32) * inv_h + ft * (h * D3))?;
        let f4 = f(t + C4 * h, &(x + k1 * A41 + k2 * A42 + k3 * A43));
        let k4 = solve(f4 + (k1 * C41 + k2 * C42 + k3 * C43) * inv_h + ft * (h * D4))?;
        let y5 = x + k1 * A51 + k2 * A52 + k3 * A53 + k4 * A54;
        let f5 = f(t + h, &y5);
        let k5 = solve(f5 + (k1 * C51 + k2 * C52 + k3 * C53 + k4 * C54) * inv_h)?;
        let y6 = y5 + k5;
        let f6 = f(t + h, &y6);
        let k6 = solve(f6 + (k1 * C61 + k2 * C62 + k3 * C63 + k4 * C64 + k5 * C65) * inv_h)?;
        let x_new = y6 + k6;

        if let Some(i) = x_new.iter().position(|v| !v.is_finite()) {
            return Ok((Attempt::NonFinite(i), None));
        }
        let mut sum = 0.0;
        for i in 0..NX {
            sum += (k6[i] / self.tol.scale(x[i], x_new[i])).powi(2);
        }
        let err = if NX == 0 {
            0.0
        } else {
            (sum / NX as f64).sqrt()
        };
        Ok((Attempt::Done { x_new, err }, None))
    }

    /// One attempt on the augmented system `z = (x, X)`,
    /// `z' = F(z) = (f(x, u), J(x, u) X)`: RODAS4 with the exact Jacobian
    /// of `F`,
    ///
    /// ```text
    /// dF/dz = | J   0 |      G v = (dJ/dx . v) X_n,
    ///         | G   J |
    /// ```
    ///
    /// so `I / (h gamma) - dF/dz` is block lower triangular and each stage
    /// solves with the LU of the state's `W` twice: `W k_i = r_i`, then
    /// `W K_i = R_i + G k_i`. The directional derivative `dJ/dx . k_i` and
    /// the time derivative of `J` at fixed `x` (the `f_t` of the `X`
    /// block) are central differences of the analytic Jacobian (relative
    /// step `eps^(1/3)`, error `O(eps^(2/3))`, about `4e-11` relative; exact
    /// where `J` is linear in `x`). The error norm covers `x` and `X`.
    #[allow(clippy::too_many_arguments)]
    fn attempt_variational<M, E, const NQ: usize, const NX: usize, const NU: usize>(
        &self,
        model: &M,
        excitation: &E,
        cache: &PointCache<NX>,
        phi: &SMatrix<f64, NX, NX>,
        h: f64,
        stats: &mut Stats,
    ) -> Result<(Attempt<NX>, Option<SMatrix<f64, NX, NX>>), IntegrationError>
    where
        M: Model<NQ, NX, NU>,
        E: Excitation<NU>,
        Const<NX>: DimMin<Const<NX>, Output = Const<NX>>,
    {
        let t = cache.t;
        let x = cache.x;
        let u_n = excitation.sample(t);
        let w = SMatrix::<f64, NX, NX>::identity() * (1.0 / (h * GAMMA)) - cache.jac;
        let lu = w.lu();
        stats.factorizations += 1;
        if !lu.is_invertible() {
            return Err(IntegrationError::SingularMatrix { t });
        }
        let solve =
            |b: SVector<f64, NX>| lu.solve(&b).ok_or(IntegrationError::SingularMatrix { t });
        let solve_m =
            |b: SMatrix<f64, NX, NX>| lu.solve(&b).ok_or(IntegrationError::SingularMatrix { t });
        let cbrt_eps = f64::EPSILON.cbrt();
        let x_scale = 1.0 + x.amax();
        // G k = (dJ/dx . k) X_n by a central difference along k.
        let couple = |k: &SVector<f64, NX>| {
            let kn = k.amax();
            if kn == 0.0 || !kn.is_finite() {
                return SMatrix::<f64, NX, NX>::zeros();
            }
            let eps = cbrt_eps * x_scale / kn;
            let jp = model.jacobian(&(x + k * eps), &u_n);
            let jm = model.jacobian(&(x - k * eps), &u_n);
            (jp - jm) * (0.5 / eps) * phi
        };
        // d/dt of J(x_n, u(t)) X_n at fixed x: the f_t of the X block.
        let j_t = if NU == 0 {
            SMatrix::<f64, NX, NX>::zeros()
        } else {
            let delta = cbrt_eps * t.abs().max(h).max(1e-3);
            let jp = model.jacobian(&x, &excitation.sample(t + delta));
            let jm = model.jacobian(&x, &excitation.sample(t - delta));
            (jp - jm) * (0.5 / delta) * phi
        };
        let stage = |tt: f64, y: &SVector<f64, NX>, yp: &SMatrix<f64, NX, NX>| {
            let u = excitation.sample(tt);
            (model.rhs(y, &u), model.jacobian_mul(y, &u, yp))
        };
        let inv_h = 1.0 / h;
        let ft = &cache.f_t;
        let p0 = *phi;

        let k1 = solve(cache.f0 + ft * (h * D1))?;
        let q1 = solve_m(cache.jac * p0 + j_t * (h * D1) + couple(&k1))?;
        let (f2, g2) = stage(t + C2 * h, &(x + k1 * A21), &(p0 + q1 * A21));
        let k2 = solve(f2 + k1 * (C21 * inv_h) + ft * (h * D2))?;
        let q2 = solve_m(g2 + q1 * (C21 * inv_h) + j_t * (h * D2) + couple(&k2))?;
        let (f3, g3) = stage(
            t + C3 * h,
            &(x + k1 * A31 + k2 * A32),
            &(p0 + q1 * A31 + q2 * A32),
        );
        let k3 = solve(f3 + (k1 * C31 + k2 * C32) * inv_h + ft * (h * D3))?;
        let q3 = solve_m(g3 + (q1 * C31 + q2 * C32) * inv_h + j_t * (h * D3) + couple(&k3))?;
        let (f4, g4) = stage(
            t + C4 * h,
            &(x + k1 * A41 + k2 * A42 + k3 * A43),
            &(p0 + q1 * A41 + q2 * A42 + q3 * A43),
        );
        let k4 = solve(f4 + (k1 * C41 + k2 * C42 + k3 * C43) * inv_h + ft * (h * D4))?;
        let q4 =
            solve_m(g4 + (q1 * C41 + q2 * C42 + q3 * C43) * inv_h + j_t * (h * D4) + couple(&k4))?;
        let y5 = x + k1 * A51 + k2 * A52 + k3 * A53 + k4 * A54;
        let z5 = p0 + q1 * A51 + q2 * A52 + q3 * A53 + q4 * A54;
        let (f5, g5) = stage(t + h, &y5, &z5);
        let k5 = solve(f5 + (k1 * C51 + k2 * C52 + k3 * C53 + k4 * C54) * inv_h)?;
        let q5 = solve_m(g5 + (q1 * C51 + q2 * C52 + q3 * C53 + q4 * C54) * inv_h + couple(&k5))?;
        let y6 = y5 + k5;
        let z6 = z5 + q5;
        let (f6, g6) = stage(t + h, &y6, &z6);
        let k6 = solve(f6 + (k1 * C61 + k2 * C62 + k3 * C63 + k4 * C64 + k5 * C65) * inv_h)?;
        let q6 = solve_m(
            g6 + (q1 * C61 + q2 * C62 + q3 * C63 + q4 * C64 + q5 * C65) * inv_h + couple(&k6),
        )?;
        let x_new = y6 + k6;
        let phi_new = z6 + q6;
        // Five stage Jacobians and rhs, two per directional difference
        // (six), two for the time difference.
        stats.rhs_evals += 5;
        stats.jacobian_evals += 5 + 12 + if NU == 0 { 0 } else { 2 };

        if let Some(i) = x_new.iter().position(|v| !v.is_finite()) {
            return Ok((Attempt::NonFinite(i), None));
        }
        if let Some(c) = phi_new
            .column_iter()
            .position(|c| c.iter().any(|v| !v.is_finite()))
        {
            return Ok((Attempt::NonFinite(c), None));
        }
        let mut sum = 0.0;
        for i in 0..NX {
            sum += (k6[i] / self.tol.scale(x[i], x_new[i])).powi(2);
        }
        for i in 0..NX * NX {
            sum += (q6[i] / self.tol.scale(p0[i], phi_new[i])).powi(2);
        }
        let n = (NX + NX * NX).max(1) as f64;
        let err = (sum / n).sqrt();
        Ok((Attempt::Done { x_new, err }, Some(phi_new)))
    }
}

impl<const NX: usize> Stepper<NX> for Rodas4
where
    Const<NX>: DimMin<Const<NX>, Output = Const<NX>>,
{
    type Work = Rodas4Work<NX>;

    fn work(&self) -> Rodas4Work<NX> {
        Rodas4Work::new(self)
    }

    fn stats(work: &Rodas4Work<NX>) -> Stats {
        work.stats
    }

    fn validate(&self) -> Result<(), IntegrationError> {
        Rodas4::validate(self)
    }

    fn step_inplace<M, E, const NQ: usize, const NU: usize>(
        &self,
        model: &M,
        excitation: &E,
        t: &mut f64,
        x: &mut SVector<f64, NX>,
        t_limit: f64,
        work: &mut Rodas4Work<NX>,
    ) -> Result<(), IntegrationError>
    where
        M: Model<NQ, NX, NU>,
        E: Excitation<NU>,
    {
        self.step_core(model, excitation, t, x, None, t_limit, work)
    }

    fn variational_step_inplace<M, E, const NQ: usize, const NU: usize>(
        &self,
        model: &M,
        excitation: &E,
        t: &mut f64,
        x: &mut SVector<f64, NX>,
        phi: &mut SMatrix<f64, NX, NX>,
        t_limit: f64,
        work: &mut Rodas4Work<NX>,
    ) -> Result<(), IntegrationError>
    where
        M: Model<NQ, NX, NU>,
        E: Excitation<NU>,
    {
        self.step_core(model, excitation, t, x, Some(phi), t_limit, work)
    }
}

/// The derivative, Jacobian and `f_t` at `(t, x)` (see the module docs,
/// "Non-autonomous inputs"); `work.h` sets the width of the difference.
fn evaluate_point<M, E, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
    excitation: &E,
    t: f64,
    x: &SVector<f64, NX>,
    work: &mut Rodas4Work<NX>,
) -> PointCache<NX>
where
    M: Model<NQ, NX, NU>,
    E: Excitation<NU>,
{
    let u = excitation.sample(t);
    let f0 = model.rhs(x, &u);
    work.stats.rhs_evals += 1;
    let jac = model.jacobian(x, &u);
    work.stats.jacobian_evals += 1;
    let f_t = if NU == 0 {
        SVector::zeros()
    } else {
        let ij = model.input_jacobian(x, &u);
        let h_ref = if work.h > 0.0 { work.h } else { 1.0 };
        let delta = (1e-4 * h_ref).max(1e3 * f64::EPSILON * t.abs().max(1.0));
        let accel =
            (excitation.sample(t + delta).rate - excitation.sample(t - delta).rate) / (2.0 * delta);
        ij.value * u.rate + ij.rate * accel
    };
    PointCache {
        t,
        x: *x,
        f0,
        jac,
        f_t,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::ParamError;
    use crate::excitation::{FnExcitation, Rest};
    use crate::model::{InputJacobian, InputSample, LinearMck, ParamInfo};

    /// The boilerplate of a hand-written test model with one parameter.
    macro_rules! one_param_model {
        ($ty:ident, $nq:literal, $nx:literal, $nu:literal, $name:literal,
         dofs: $dofs:expr, states: $states:expr, inputs: $inputs:expr) => {
            const PARAMS: &'static [ParamInfo] = &[ParamInfo {
                name: $name,
                unit: "",
                doc: "test parameter",
                default: 0.0,
            }];
            type Params = f64;
            const NAME: &'static str = stringify!($ty);
            const DOF_NAMES: [&'static str; $nq] = $dofs;
            const STATE_NAMES: [&'static str; $nx] = $states;
            const INPUT_NAMES: [&'static str; $nu] = $inputs;
            fn params(&self) -> &f64 {
                &self.0
            }
            fn params_mut(&mut self) -> &mut f64 {
                &mut self.0
            }
            fn param(&self, name: &str) -> Result<f64, ParamError> {
                if name == $name {
                    Ok(self.0)
                } else {
                    Err(ParamError::unknown(name, &[$name]))
                }
            }
            fn set_param(&mut self, name: &str, value: f64) -> Result<(), ParamError> {
                if name != $name {
                    return Err(ParamError::unknown(name, &[$name]));
                }
                if !value.is_finite() {
                    return Err(ParamError::NonFinite {
                        name: name.to_owned(),
                        value,
                    });
                }
                self.0 = value;
                Ok(())
            }
        };
    }

    /// Van der Pol in the scaled form of the IVP test set (problem VDPOL):
    /// `y1' = y2`, `eps y2' = (1 - y1^2) y2 - y1`, which is the `mu = 1000`
    /// oscillator with time divided by `mu` and `eps = 1 / mu^2`.
    struct VanDerPol(f64);

    impl Model<1, 2, 0> for VanDerPol {
        one_param_model!(VanDerPol, 1, 2, 0, "eps",
            dofs: ["y1"], states: ["y1", "y1_dot"], inputs: []);

        fn rhs(&self, x: &SVector<f64, 2>, _u: &InputSample<0>) -> SVector<f64, 2> {
            SVector::from([x[1], ((1.0 - x[0] * x[0]) * x[1] - x[0]) / self.0])
        }
        fn jacobian(&self, x: &SVector<f64, 2>, _u: &InputSample<0>) -> SMatrix<f64, 2, 2> {
            SMatrix::<f64, 2, 2>::new(
                0.0,
                1.0,
                (-2.0 * x[0] * x[1] - 1.0) / self.0,
                (1.0 - x[0] * x[0]) / self.0,
            )
        }
        fn input_jacobian(&self, _x: &SVector<f64, 2>, _u: &InputSample<0>) -> InputJacobian<2, 0> {
            InputJacobian {
                value: SMatrix::zeros(),
                rate: SMatrix::zeros(),
            }
        }
        fn mass_matrix(&self, _x: &SVector<f64, 2>) -> SMatrix<f64, 1, 1> {
            SMatrix::from([[self.0]])
        }
        fn linear_mck(&self, x: &SVector<f64, 2>, _u: &InputSample<0>) -> LinearMck<1> {
            LinearMck {
                M: SMatrix::from([[self.0]]),
                C: SMatrix::from([[x[0] * x[0] - 1.0]]),
                K: SMatrix::from([[1.0 + 2.0 * x[0] * x[1]]]),
            }
        }
        fn energy(&self, x: &SVector<f64, 2>, _u: &InputSample<0>) -> f64 {
            0.5 * self.0 * x[1] * x[1] + 0.5 * x[0] * x[0]
        }
    }

    /// Robertson's chemical kinetics: three internal states, no DOF.
    struct Robertson(f64);

    impl Model<0, 3, 0> for Robertson {
        one_param_model!(Robertson, 0, 3, 0, "k3",
            dofs: [], states: ["y1", "y2", "y3"], inputs: []);

        fn rhs(&self, x: &SVector<f64, 3>, _u: &InputSample<0>) -> SVector<f64, 3> {
            let r1 = 0.04 * x[0];
            let r2 = 1e4 * x[1] * x[2];
            let r3 = self.0 * x[1] * x[1];
            SVector::from([-r1 + r2, r1 - r2 - r3, r3])
        }
        fn jacobian(&self, x: &SVector<f64, 3>, _u: &InputSample<0>) -> SMatrix<f64, 3, 3> {
            let k3 = self.0;
            SMatrix::<f64, 3, 3>::new(
                -0.04,
                1e4 * x[2],
                1e4 * x[1],
                0.04,
                -1e4 * x[2] - 2.0 * k3 * x[1],
                -1e4 * x[1],
                0.0,
                2.0 * k3 * x[1],
                0.0,
            )
        }
        fn input_jacobian(&self, _x: &SVector<f64, 3>, _u: &InputSample<0>) -> InputJacobian<3, 0> {
            InputJacobian {
                value: SMatrix::zeros(),
                rate: SMatrix::zeros(),
            }
        }
        fn mass_matrix(&self, _x: &SVector<f64, 3>) -> SMatrix<f64, 0, 0> {
            SMatrix::zeros()
        }
        fn linear_mck(&self, _x: &SVector<f64, 3>, _u: &InputSample<0>) -> LinearMck<0> {
            LinearMck {
                M: SMatrix::zeros(),
                C: SMatrix::zeros(),
                K: SMatrix::zeros(),
            }
        }
        fn energy(&self, _x: &SVector<f64, 3>, _u: &InputSample<0>) -> f64 {
            0.0
        }
    }

    /// Prothero-Robinson driven by an input: `x' = lambda (x - u) + u'`,
    /// whose solution from `x(0) = u(0)` is `x = u` for any `lambda`.
    struct Tracker(f64);

    impl Model<0, 1, 1> for Tracker {
        one_param_model!(Tracker, 0, 1, 1, "lambda",
            dofs: [], states: ["x"], inputs: ["u"]);

        fn rhs(&self, x: &SVector<f64, 1>, u: &InputSample<1>) -> SVector<f64, 1> {
            SVector::from([self.0 * (x[0] - u.value[0]) + u.rate[0]])
        }
        fn jacobian(&self, _x: &SVector<f64, 1>, _u: &InputSample<1>) -> SMatrix<f64, 1, 1> {
            SMatrix::from([[self.0]])
        }
        fn input_jacobian(&self, _x: &SVector<f64, 1>, _u: &InputSample<1>) -> InputJacobian<1, 1> {
            InputJacobian {
                value: SMatrix::from([[-self.0]]),
                rate: SMatrix::from([[1.0]]),
            }
        }
        fn mass_matrix(&self, _x: &SVector<f64, 1>) -> SMatrix<f64, 0, 0> {
            SMatrix::zeros()
        }
        fn linear_mck(&self, _x: &SVector<f64, 1>, _u: &InputSample<1>) -> LinearMck<0> {
            LinearMck {
                M: SMatrix::zeros(),
                C: SMatrix::zeros(),
                K: SMatrix::zeros(),
            }
        }
        fn energy(&self, _x: &SVector<f64, 1>, _u: &InputSample<1>) -> f64 {
            0.0
        }
    }

    /// `x' = c x^p`: growth (`p = 1`) or blow-up in finite time (`p = 2`).
    struct Power(f64, i32);

    impl Model<0, 1, 0> for Power {
        const PARAMS: &'static [ParamInfo] = &[];
        type Params = f64;
        const NAME: &'static str = "Power";
        const DOF_NAMES: [&'static str; 0] = [];
        const STATE_NAMES: [&'static str; 1] = ["x"];
        const INPUT_NAMES: [&'static str; 0] = [];
        fn params(&self) -> &f64 {
            &self.0
        }
        fn params_mut(&mut self) -> &mut f64 {
            &mut self.0
        }
        fn param(&self, name: &str) -> Result<f64, ParamError> {
            Err(ParamError::unknown(name, &[]))
        }
        fn set_param(&mut self, name: &str, _value: f64) -> Result<(), ParamError> {
            Err(ParamError::unknown(name, &[]))
        }
        fn rhs(&self, x: &SVector<f64, 1>, _u: &InputSample<0>) -> SVector<f64, 1> {
            SVector::from([self.0 * x[0].powi(self.1)])
        }
        fn jacobian(&self, x: &SVector<f64, 1>, _u: &InputSample<0>) -> SMatrix<f64, 1, 1> {
            SMatrix::from([[self.0 * f64::from(self.1) * x[0].powi(self.1 - 1)]])
        }
        fn input_jacobian(&self, _x: &SVector<f64, 1>, _u: &InputSample<0>) -> InputJacobian<1, 0> {
            InputJacobian {
                value: SMatrix::zeros(),
                rate: SMatrix::zeros(),
            }
        }
        fn mass_matrix(&self, _x: &SVector<f64, 1>) -> SMatrix<f64, 0, 0> {
            SMatrix::zeros()
        }
        fn linear_mck(&self, _x: &SVector<f64, 1>, _u: &InputSample<0>) -> LinearMck<0> {
            LinearMck {
                M: SMatrix::zeros(),
                C: SMatrix::zeros(),
                K: SMatrix::zeros(),
            }
        }
        fn energy(&self, _x: &SVector<f64, 1>, _u: &InputSample<0>) -> f64 {
            0.0
        }
    }

    /// IVP test set (Mazzia and Magherini, Bari), problem VDPOL at t = 2,
    /// computed there with RADAU5 at rtol = atol = 1.1e-18 in extended
    /// precision.
    const VDPOL_PUBLISHED: [f64; 2] = [1.706_167_732_170_483, -0.892_809_701_024_797_5];

    /// Hairer and Wanner (1996), Sec. IV.1 / IVP test set, problem ROBER:
    /// y(40), published to 10 digits.
    const ROBER_40_PUBLISHED: [f64; 3] = [0.715_827_068_7, 9.185_534_764e-6, 0.284_163_745_7];

    fn vdpol_run(rtol: f64, atol: f64) -> Trajectory<2> {
        let m = VanDerPol(1e-6);
        let r = Rodas4::default()
            .with_rtol(rtol)
            .with_atol(atol)
            .with_max_steps(1_000_000);
        match r.integrate(&m, &Rest, 0.0, SVector::from([2.0, 0.0]), 2.0) {
            Ok(t) => t,
            Err(e) => panic!("vdpol failed: {e}"),
        }
    }

    #[test]
    fn van_der_pol_mu_1000_own_reference_matches_the_published_value() {
        let tr = vdpol_run(1e-12, 1e-12);
        assert_eq!(tr.outcome, Outcome::Reached);
        let Some((t, y)) = tr.last() else {
            panic!("empty trajectory")
        };
        assert_eq!(t, 2.0);
        let e0 = (y[0] - VDPOL_PUBLISHED[0]).abs();
        let e1 = (y[1] - VDPOL_PUBLISHED[1]).abs();
        println!(
            "vdpol own reference (rtol = atol = 1e-12): y = [{:.16}, {:.16}], \
             |diff| to published = [{e0:.2e}, {e1:.2e}], steps {}, rejected {}",
            y[0], y[1], tr.stats.steps, tr.stats.rejected
        );
        assert!(e0 < 1e-9 && e1 < 1e-8, "{e0:e} {e1:e}");
    }

    #[test]
    fn van_der_pol_mu_1000_at_moderate_tolerance_with_few_steps() {
        let reference = vdpol_run(1e-12, 1e-12);
        let Some((_, yr)) = reference.last() else {
            panic!("empty trajectory")
        };
        let yr = *yr;
        for (tol, bound) in [(1e-4, 2e-2), (1e-6, 2e-4), (1e-8, 2e-6)] {
            let tr = vdpol_run(tol, tol);
            let Some((_, y)) = tr.last() else {
                panic!("empty trajectory")
            };
            let err = (y - yr).abs().max();
            let s = tr.stats;
            println!(
                "vdpol rtol = atol = {tol:e}: max error {err:.2e}, steps {}, rejected {}, \
                 rhs {}, jacobians {}, LU {}",
                s.steps, s.rejected, s.rhs_evals, s.jacobian_evals, s.factorizations
            );
            assert!(err < bound, "tol {tol:e}: error {err:e}");
            assert_eq!(s.rhs_evals, 6 * s.steps + 5 * s.rejected);
            assert_eq!(s.jacobian_evals, s.steps);
            assert_eq!(s.factorizations, s.steps + s.rejected);
        }
        // The largest |eigenvalue| of the Jacobian along the orbit bounds any
        // explicit method: the real stability interval of classic RK4 and of
        // DOPRI5 is shorter than 3.3, so h <= 3.3 / |lambda|.
        let m = VanDerPol(1e-6);
        let mut explicit_steps = 0.0;
        for w in reference.t.windows(2).zip(&reference.x) {
            let ([t0, t1], x) = (w.0, w.1) else { continue };
            let jac = m.jacobian(x, &InputSample::zero());
            let lam = jac
                .complex_eigenvalues()
                .iter()
                .map(|l| l.norm())
                .fold(0.0, f64::max);
            explicit_steps += (t1 - t0) * lam / 3.3;
        }
        let tr = vdpol_run(1e-6, 1e-6);
        println!(
            "vdpol: an explicit RK needs at least {explicit_steps:.3e} steps for stability; \
             RODAS4 at 1e-6 took {}",
            tr.stats.steps
        );
        assert!(tr.stats.steps < 2_000);
        assert!(explicit_steps > 1e5);
    }

    #[test]
    fn robertson_matches_the_published_values_at_t_40() {
        let m = Robertson(3e7);
        let y0 = SVector::from([1.0, 0.0, 0.0]);
        let reference = Rodas4::default()
            .with_rtol(1e-12)
            .with_atol(1e-18)
            .with_max_steps(1_000_000);
        let Ok(tr) = reference.integrate_at(&m, &Rest, y0, &[0.0, 40.0]) else {
            panic!("robertson reference failed")
        };
        let yr = tr.x[1];
        println!(
            "robertson own reference y(40) = [{:.12}, {:.12e}, {:.12}], steps {}",
            yr[0], yr[1], yr[2], tr.stats.steps
        );
        assert!((yr[0] - ROBER_40_PUBLISHED[0]).abs() < 2e-10);
        assert!((yr[1] - ROBER_40_PUBLISHED[1]).abs() < 2e-15);
        assert!((yr[2] - ROBER_40_PUBLISHED[2]).abs() < 2e-10);
        // Rosenbrock methods keep linear invariants: y1 + y2 + y3 = 1.
        let drift = (yr.sum() - 1.0).abs();
        println!(
            "robertson: |y1 + y2 + y3 - 1| = {drift:.1e} after {} steps",
            tr.stats.steps
        );
        assert!(drift < 1e-11);

        let Ok(tr) = Rodas4::default()
            .with_rtol(1e-6)
            .with_atol(1e-12)
            .integrate(&m, &Rest, 0.0, y0, 40.0)
        else {
            panic!("robertson failed")
        };
        let Some((_, y)) = tr.last() else {
            panic!("empty trajectory")
        };
        let rel = ((y - yr).component_div(&yr)).abs().max();
        println!(
            "robertson rtol 1e-6: max relative error {rel:.2e}, steps {}, rejected {}",
            tr.stats.steps, tr.stats.rejected
        );
        assert!(rel < 1e-4);
        assert!(tr.stats.steps < 200);
    }

    #[test]
    fn robertson_reaches_the_test_set_value_at_t_1e11() {
        // IVP test set, problem ROBER, t = 1e11.
        let published = [
            0.208_334_014_970_125_5e-7,
            0.833_336_077_033_471_3e-13,
            0.999_999_979_166_505,
        ];
        let m = Robertson(3e7);
        let tr = match Rodas4::default()
            .with_rtol(1e-7)
            .with_atol(1e-20)
            .integrate_at(&m, &Rest, SVector::from([1.0, 0.0, 0.0]), &[0.0, 1e11])
        {
            Ok(tr) => tr,
            Err(e) => panic!("robertson failed: {e}"),
        };
        let y = tr.x[1];
        for i in 0..3 {
            let rel = (y[i] - published[i]).abs() / published[i];
            println!("robertson y{}(1e11): relative error {rel:.1e}", i + 1);
            assert!(
                rel < 1e-6,
                "component {i}: {:e} vs {:e}",
                y[i],
                published[i]
            );
        }
        println!("robertson to 1e11: steps {}", tr.stats.steps);
        assert!(tr.stats.steps < 2_000);
    }

    #[test]
    fn stiff_tracking_of_an_input_uses_its_time_derivative() {
        // lambda = -1e6: the solution follows u = sin(5 t) exactly; a wrong
        // f_t term shows as an O(h) error after every step.
        let m = Tracker(-1e6);
        let w = 5.0;
        let exc = FnExcitation(move |t: f64| {
            InputSample::new(
                SVector::from([(w * t).sin()]),
                SVector::from([w * (w * t).cos()]),
            )
        });
        let times: Vec<f64> = (0..=40).map(|k| 0.05 * f64::from(k)).collect();
        let Ok(tr) = Rodas4::default()
            .with_rtol(1e-6)
            .with_atol(1e-9)
            .integrate_at(&m, &exc, SVector::from([0.0]), &times)
        else {
            panic!("tracker failed")
        };
        let mut worst: f64 = 0.0;
        for (t, x) in tr.t.iter().zip(&tr.x) {
            worst = worst.max((x[0] - (w * t).sin()).abs());
        }
        println!("tracker: max error {worst:.2e}, steps {}", tr.stats.steps);
        assert!(worst < 1e-7, "{worst:e}");
        assert_eq!(tr.t, times);
    }

    #[test]
    fn order_four_on_linear_growth() {
        // Fixed step sizes through h_init = h_max and loose tolerances.
        let m = Power(1.0, 1);
        let err = |n: u32| {
            let h = 1.0 / f64::from(n);
            let r = Rodas4::default()
                .with_rtol(1.0)
                .with_atol(1.0)
                .with_h_init(h)
                .with_h_max(h);
            match r.integrate(&m, &Rest, 0.0, SVector::from([1.0]), 1.0) {
                Ok(tr) => (tr.x[tr.len() - 1][0] - 1f64.exp()).abs(),
                Err(e) => panic!("{e}"),
            }
        };
        let ratio = err(10) / err(20);
        assert!(ratio > 13.0 && ratio < 20.0, "error ratio {ratio}");
    }

    #[test]
    fn a_singular_iteration_matrix_is_an_error() {
        // x' = x with h = 4: I / (h gamma) - J = 1 - 1 = 0.
        let m = Power(1.0, 1);
        let r = Rodas4::default().with_h_init(4.0);
        let res = r.integrate(&m, &Rest, 0.0, SVector::from([1.0]), 10.0);
        assert_eq!(res, Err(IntegrationError::SingularMatrix { t: 0.0 }));
    }

    #[test]
    fn blow_up_is_an_error_not_a_result() {
        // x' = x^2 from 1 reaches infinity at t = 1.
        let m = Power(1.0, 2);
        let res = Rodas4::default().integrate(&m, &Rest, 0.0, SVector::from([1.0]), 2.0);
        assert!(
            matches!(
                res,
                Err(IntegrationError::StepSizeTooSmall { .. } | IntegrationError::NonFinite { .. })
            ),
            "{res:?}"
        );
    }

    #[test]
    fn the_step_limit_is_an_error_in_every_entry_point() {
        let m = VanDerPol(1e-6);
        let x0 = SVector::from([2.0, 0.0]);
        let method = Rodas4::default().with_max_steps(5);
        let limit = |r: Result<Outcome, IntegrationError>| match r {
            Err(IntegrationError::StepLimit { max_steps: 5, t }) => t,
            other => panic!("expected the step limit, got {other:?}"),
        };
        let t_traj = limit(
            method
                .integrate(&m, &Rest, 0.0, x0, 2.0)
                .map(|tr| tr.outcome),
        );
        assert!(t_traj > 0.0 && t_traj < 2.0, "{t_traj}");
        let t_at = limit(
            method
                .integrate_at(&m, &Rest, x0, &[0.0, 1.0, 2.0])
                .map(|tr| tr.outcome),
        );
        assert_eq!(t_at, t_traj);
        // The hand stepper stops at its last accepted step, state unchanged.
        let Ok(mut stepper) = method.stepper(&m, &Rest, 0.0, x0) else {
            panic!("stepper")
        };
        let t_stepper = limit(stepper.advance_to(2.0));
        assert_eq!(t_stepper, t_traj);
        assert_eq!(stepper.t(), t_traj);
        assert_eq!(stepper.stats().steps + stepper.stats().rejected, 5);
        // And the generic stepper.
        let mut work = Stepper::<2>::work(&method);
        let (mut t, mut x) = (0.0, x0);
        let r = method.advance_inplace(&m, &Rest, &mut t, &mut x, 2.0, &mut work);
        assert_eq!(limit(r.map(|()| Outcome::Reached)), t_traj);
        assert_eq!(t, t_traj);
    }

    #[test]
    fn bad_settings_are_rejected() {
        let m = Power(-1.0, 1);
        let x0 = SVector::from([1.0]);
        let bad = |r: Rodas4| r.integrate(&m, &Rest, 0.0, x0, 1.0).err();
        assert!(matches!(
            bad(Rodas4::default().with_rtol(-1.0)),
            Some(IntegrationError::InvalidSetting { name: "rtol", .. })
        ));
        assert!(matches!(
            bad(Rodas4::default().with_rtol(0.0).with_atol(0.0)),
            Some(IntegrationError::InvalidSetting { name: "atol", .. })
        ));
        assert!(matches!(
            bad(Rodas4::default().with_max_steps(0)),
            Some(IntegrationError::InvalidSetting {
                name: "max_steps",
                ..
            })
        ));
        let back = Rodas4::default().integrate(&m, &Rest, 1.0, x0, 0.0);
        assert!(matches!(
            back,
            Err(IntegrationError::InvalidSetting { name: "t_end", .. })
        ));
        let nan = Rodas4::default().integrate(&m, &Rest, 0.0, SVector::from([f64::NAN]), 1.0);
        assert!(matches!(
            nan,
            Err(IntegrationError::NonFinite { component: "x", .. })
        ));
        let times = Rodas4::default().integrate_at(&m, &Rest, x0, &[0.0, 1.0, 0.5]);
        assert!(matches!(
            times,
            Err(IntegrationError::InvalidSetting { .. })
        ));
    }
}
