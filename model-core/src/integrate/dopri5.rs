//! The adaptive Dormand-Prince 5(4) method with dense output.
//!
//! Dormand & Prince, "A family of embedded Runge-Kutta formulae",
//! *J. Comput. Appl. Math.* 6 (1980) 19-26; Hairer, Norsett & Wanner,
//! *Solving Ordinary Differential Equations I*, 2nd ed., Springer 1993,
//! Sec. II.4 (step size control, starting step size), II.5 (Table 5.2, the
//! tableau) and II.6 (dense output); the code `DOPRI5` of Hairer & Wanner
//! (version of 1996) for the step size controller and the dense output
//! coefficients.
//!
//! Butcher tableau (`b` is the 5th-order solution that is propagated,
//! `b^` the embedded 4th-order one used for the error estimate only):
//!
//! ```text
//!   0    |
//!   1/5  | 1/5
//!   3/10 | 3/40        9/40
//!   4/5  | 44/45      -56/15       32/9
//!   8/9  | 19372/6561 -25360/2187  64448/6561  -212/729
//!   1    | 9017/3168  -355/33      46732/5247   49/176   -5103/18656
//!   1    | 35/384      0           500/1113     125/192  -2187/6784     11/84
//!  ------+------------------------------------------------------------------------
//!   b    | 35/384      0           500/1113     125/192  -2187/6784     11/84     0
//!   b^   | 5179/57600  0           7571/16695   393/640  -92097/339200  187/2100  1/40
//! ```
//!
//! The last stage is evaluated at the new solution (first same as last,
//! FSAL), so an accepted step costs six right-hand-side evaluations.
//!
//! **Error norm** (II.4, Eq. 4.11), with `e = b - b^` and `x1` the new state:
//!
//! ```text
//! err = sqrt( 1/n sum_i ( h sum_j e_j k_j,i / sc_i )^2 ),
//! sc_i = atol + rtol max(|x0_i|, |x1_i|)
//! ```
//!
//! A step is accepted when `err <= 1`.
//!
//! **Step size controller** (the PI controller of `DOPRI5`, II.4 and
//! Hairer & Wanner, *Solving ODEs II*, IV.2): after an accepted step
//!
//! ```text
//! h_new = h clamp( safety err^(-(1/5 - 3 beta / 4)) err_prev^beta, fac_min, fac_max )
//! ```
//!
//! (`err_prev` the error of the previous accepted step, at least 1e-4;
//! `h_new <= h` right after a rejection); after a rejection
//! `h_new = h max(fac_min, safety err^(-(1/5 - 3 beta / 4)))`.
//!
//! **Dense output** (II.6; Shampine's 4th-order continuous extension as
//! coded in `DOPRI5`): with `theta = (t - t_n) / h`, `D = x_{n+1} - x_n`
//! and `B = h k1 - D`,
//!
//! ```text
//! x(t_n + theta h) = x_n + theta ( D + (1 - theta) ( B + theta ( D - h k7 - B
//!                    + (1 - theta) h (d1 k1 + d3 k3 + d4 k4 + d5 k5 + d6 k6 + d7 k7) ) ) )
//!
//! d1 = -12715105075/11282082432   d3 =  87487479700/32700410799
//! d4 = -10690763975/1880347072    d5 = 701980252875/199316789632
//! d6 =  -1453857185/822651844     d7 =     69997945/29380423
//! ```

use nalgebra::{SMatrix, SVector};

use super::rk4::{grid_intervals, grid_time, FinalState, MAX_SAMPLES};
use super::stepper::{finite_augmented, Stepper, Tolerances};
use super::trajectory::{Outcome, Stats, Trajectory};
use super::validate::{
    at_least_one, finite_positive, finite_state, is_finite_non_negative, require, span,
};
use crate::error::IntegrationError;
use crate::excitation::Excitation;
use crate::model::Model;

// Nodes.
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;

// Coupling coefficients.
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;

// Error coefficients e = b - b^.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

// Dense output.
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// The reason given for a negative or non-finite `rtol` or `h_min`.
const NON_NEGATIVE: &str = "must be finite and non-negative";

/// Order of the error estimator plus one: the exponent in `err^(-1/5)`.
const ESTIMATOR_ORDER: f64 = 5.0;

/// Parameters of the step size controller (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepControl {
    /// Safety factor on the optimal step (dimensionless, in (0, 1]).
    pub safety: f64,
    /// Smallest ratio of a new step to the last one (in (0, 1]).
    pub fac_min: f64,
    /// Largest ratio of a new step to the last one (>= 1).
    pub fac_max: f64,
    /// PI stabilization exponent `beta` (in [0, 0.2); 0 is the classic
    /// `err^(-1/5)` controller).
    pub beta: f64,
}

impl Default for StepControl {
    /// The defaults of `DOPRI5`: safety 0.9, factors 0.2 and 10, beta 0.04.
    fn default() -> Self {
        Self {
            safety: 0.9,
            fac_min: 0.2,
            fac_max: 10.0,
            beta: 0.04,
        }
    }
}

impl StepControl {
    /// Sets the safety factor.
    #[must_use]
    pub fn with_safety(mut self, safety: f64) -> Self {
        self.safety = safety;
        self
    }

    /// Sets the smallest and largest step ratios.
    #[must_use]
    pub fn with_factors(mut self, fac_min: f64, fac_max: f64) -> Self {
        self.fac_min = fac_min;
        self.fac_max = fac_max;
        self
    }

    /// Sets the PI exponent `beta`.
    #[must_use]
    pub fn with_beta(mut self, beta: f64) -> Self {
        self.beta = beta;
        self
    }

    fn validate(&self) -> Result<(), IntegrationError> {
        let checks = [
            (
                "control.safety",
                self.safety,
                self.safety > 0.0 && self.safety <= 1.0,
                "must be in (0, 1]",
            ),
            (
                "control.fac_min",
                self.fac_min,
                self.fac_min > 0.0 && self.fac_min <= 1.0,
                "must be in (0, 1]",
            ),
            (
                "control.fac_max",
                self.fac_max,
                self.fac_max >= 1.0 && self.fac_max.is_finite(),
                "must be finite and at least 1",
            ),
            (
                "control.beta",
                self.beta,
                self.beta >= 0.0 && self.beta < 0.2,
                "must be in [0, 0.2)",
            ),
        ];
        for (name, value, ok, reason) in checks {
            require(ok, name, value, reason)?;
        }
        Ok(())
    }
}

/// Which samples [`Dopri5::integrate`] stores.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum DopriOutput {
    /// The initial state and the state after every accepted step.
    #[default]
    Steps,
    /// A uniform grid `t0, t0 + dt, t0 + 2 dt, ...` and always `t_end`,
    /// by dense output. `dt` in s; the grid is built like the steps of
    /// [`super::Rk4`] (no sliver interval at the end).
    Grid {
        /// Grid spacing (s).
        dt: f64,
    },
    /// The given times (s), by dense output: non-decreasing, finite and
    /// within `[t0, t_end]`.
    Times(Vec<f64>),
}

/// Adaptive Dormand-Prince 5(4) integrator with dense output.
///
/// ```
/// # use model_core::integrate::{Dopri5, DopriOutput};
/// let dp = Dopri5::default()
///     .with_rtol(1e-8)
///     .with_atol(1e-10)
///     .with_output(DopriOutput::Grid { dt: 0.01 });
/// assert_eq!(dp.tol.rtol, 1e-8);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Dopri5 {
    /// Error tolerances.
    pub tol: Tolerances,
    /// Initial step size (s); `None` estimates it (HNW I, II.4).
    pub h0: Option<f64>,
    /// Smallest step size (s); a smaller one fails with
    /// [`IntegrationError::StepSizeTooSmall`]. The final step may be
    /// shorter to land on `t_end`.
    pub h_min: f64,
    /// Largest step size (s); may be infinite.
    pub h_max: f64,
    /// Largest number of step attempts (accepted plus rejected), at least
    /// 1; reaching it before `t_end` is the error
    /// [`IntegrationError::StepLimit`].
    pub max_steps: usize,
    /// Step size controller.
    pub control: StepControl,
    /// Samples stored by [`Dopri5::integrate`].
    pub output: DopriOutput,
}

impl Default for Dopri5 {
    /// Default tolerances and controller, automatic initial step, no step
    /// size bounds, 100 000 step attempts, every accepted step stored.
    fn default() -> Self {
        Self {
            tol: Tolerances::default(),
            h0: None,
            h_min: 0.0,
            h_max: f64::INFINITY,
            max_steps: 100_000,
            control: StepControl::default(),
            output: DopriOutput::Steps,
        }
    }
}

/// The data of one accepted step that interpolates the solution inside it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DenseStep<const NX: usize> {
    t: f64,
    // Kept, not recomputed as t + h: the last step must end on t_end exactly.
    t1: f64,
    h: f64,
    x0: SVector<f64, NX>,
    x1: SVector<f64, NX>,
    diff: SVector<f64, NX>,
    r3: SVector<f64, NX>,
    r4: SVector<f64, NX>,
    r5: SVector<f64, NX>,
}

impl<const NX: usize> DenseStep<NX> {
    /// Time at the start of the step (s).
    pub fn t_start(&self) -> f64 {
        self.t
    }

    /// Time at the end of the step (s).
    pub fn t_end(&self) -> f64 {
        self.t1
    }

    /// Step size (s).
    pub fn h(&self) -> f64 {
        self.h
    }

    /// State at the start of the step.
    pub fn x_start(&self) -> &SVector<f64, NX> {
        &self.x0
    }

    /// State at the end of the step.
    pub fn x_end(&self) -> &SVector<f64, NX> {
        &self.x1
    }

    /// The 4th-order interpolated state at time `t` (s), meant for `t` in
    /// `[t_start, t_end]` (outside, the polynomial extrapolates). Exact
    /// step states at both ends.
    pub fn at(&self, t: f64) -> SVector<f64, NX> {
        if t == self.t {
            return self.x0;
        }
        if t == self.t1 {
            return self.x1;
        }
        let s = (t - self.t) / self.h;
        let s1 = 1.0 - s;
        self.x0 + (self.diff + (self.r3 + (self.r4 + self.r5 * s1) * s) * s1) * s
    }
}

/// The whole solution of an integration as piecewise polynomials.
#[derive(Debug, Clone, PartialEq)]
pub struct DenseSolution<const NX: usize> {
    /// Name of each state component (the model's `STATE_NAMES`).
    pub names: [&'static str; NX],
    /// Start time (s).
    pub t0: f64,
    /// Initial state.
    pub x0: SVector<f64, NX>,
    /// The accepted steps in time order.
    pub steps: Vec<DenseStep<NX>>,
    /// How the integration ended.
    pub outcome: Outcome,
    /// Work counters.
    pub stats: Stats,
}

impl<const NX: usize> DenseSolution<NX> {
    /// Last time covered (s): `t_end`, or earlier after a step limit.
    pub fn t_last(&self) -> f64 {
        self.steps.last().map_or(self.t0, DenseStep::t_end)
    }

    /// The state at time `t` (s), interpolated in the step containing it;
    /// `None` when `t` is outside `[t0, t_last]` or NaN.
    pub fn at(&self, t: f64) -> Option<SVector<f64, NX>> {
        if !(t >= self.t0 && t <= self.t_last()) {
            return None;
        }
        let i = self.steps.partition_point(|s| s.t_end() < t);
        Some(self.steps.get(i).map_or(self.x0, |s| s.at(t)))
    }
}

impl Dopri5 {
    /// Dopri5 with these tolerances and the other settings by default.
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

    /// Sets the absolute tolerance.
    #[must_use]
    pub fn with_atol(mut self, atol: f64) -> Self {
        self.tol.atol = atol;
        self
    }

    /// Sets the initial step size (s).
    #[must_use]
    pub fn with_h0(mut self, h0: f64) -> Self {
        self.h0 = Some(h0);
        self
    }

    /// Sets the smallest step size (s).
    #[must_use]
    pub fn with_h_min(mut self, h_min: f64) -> Self {
        self.h_min = h_min;
        self
    }

    /// Sets the largest step size (s).
    #[must_use]
    pub fn with_h_max(mut self, h_max: f64) -> Self {
        self.h_max = h_max;
        self
    }

    /// Sets the largest number of step attempts.
    #[must_use]
    pub fn with_max_steps(mut self, max_steps: usize) -> Self {
        self.max_steps = max_steps;
        self
    }

    /// Sets the step size controller.
    #[must_use]
    pub fn with_control(mut self, control: StepControl) -> Self {
        self.control = control;
        self
    }

    /// Sets which samples [`Dopri5::integrate`] stores.
    #[must_use]
    pub fn with_output(mut self, output: DopriOutput) -> Self {
        self.output = output;
        self
    }

    /// Integrates `model` driven by `excitation` from `x0` at `t0` to
    /// `t_end` (s) and returns the samples chosen by [`Dopri5::output`].
    ///
    /// # Errors
    /// [`IntegrationError::InvalidSetting`] for an invalid setting (non-
    /// finite or non-positive `atol`, negative `rtol`, `h0` not finite and
    /// positive, `h_min` negative or above `h_max`, an invalid controller,
    /// grid spacing or sample time) or time span (`t0`, `t_end` not
    /// finite, `t_end < t0`); [`IntegrationError::NonFinite`] when the state
    /// or its derivative is NaN or infinite at an accepted state;
    /// [`IntegrationError::StepSizeTooSmall`] when the step size falls
    /// below `h_min` or below the resolution of `t`;
    /// [`IntegrationError::StepLimit`] when [`Dopri5::max_steps`] attempts
    /// do not reach `t_end` (a zero `max_steps` is an invalid setting); an
    /// output grid of more than [`super::MAX_SAMPLES`] points is an invalid
    /// `output.dt`.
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
    {
        let mut traj = Trajectory::new(M::STATE_NAMES);
        let end = match &self.output {
            DopriOutput::Steps => {
                self.validate(t0, t_end)?;
                traj.push(t0, x0);
                self.run(model, excitation, t0, x0, t_end, true, |s| {
                    traj.push(s.t_end(), s.x1);
                })?
            }
            DopriOutput::Grid { dt } => {
                let dt = *dt;
                finite_positive("output.dt", dt)?;
                self.validate(t0, t_end)?;
                let n = grid_intervals(t0, t_end, dt, "output.dt")?;
                require(
                    n < MAX_SAMPLES,
                    "output.dt",
                    dt,
                    "stores more than MAX_SAMPLES = 1e8 samples",
                )?;
                let time = |i: usize| grid_time(t0, t_end, dt, i, n);
                self.sampled(model, excitation, t0, x0, t_end, n + 1, time, &mut traj)?
            }
            DopriOutput::Times(times) => {
                self.validate(t0, t_end)?;
                check_times(times, t0, t_end)?;
                let time = |i: usize| times[i];
                self.sampled(
                    model,
                    excitation,
                    t0,
                    x0,
                    t_end,
                    times.len(),
                    time,
                    &mut traj,
                )?
            }
        };
        traj.outcome = end.outcome;
        traj.stats = end.stats;
        Ok(traj)
    }

    /// Like [`Dopri5::integrate`] but stores nothing and returns only the
    /// final state ([`Dopri5::output`] is ignored); never allocates.
    ///
    /// # Errors
    /// As [`Dopri5::integrate`].
    pub fn integrate_final<M, E, const NQ: usize, const NX: usize, const NU: usize>(
        &self,
        model: &M,
        excitation: &E,
        t0: f64,
        x0: SVector<f64, NX>,
        t_end: f64,
    ) -> Result<FinalState<NX>, IntegrationError>
    where
        M: Model<NQ, NX, NU>,
        E: Excitation<NU>,
    {
        self.validate(t0, t_end)?;
        self.run(model, excitation, t0, x0, t_end, false, |_| {})
    }

    /// Like [`Dopri5::integrate_final`], calling `observe` with every
    /// accepted step; the [`DenseStep`] interpolates inside the step.
    /// For sweeps that reduce the response on the fly without storing it.
    ///
    /// # Errors
    /// As [`Dopri5::integrate`].
    pub fn integrate_observe<M, E, F, const NQ: usize, const NX: usize, const NU: usize>(
        &self,
        model: &M,
        excitation: &E,
        t0: f64,
        x0: SVector<f64, NX>,
        t_end: f64,
        observe: F,
    ) -> Result<FinalState<NX>, IntegrationError>
    where
        M: Model<NQ, NX, NU>,
        E: Excitation<NU>,
        F: FnMut(&DenseStep<NX>),
    {
        self.validate(t0, t_end)?;
        self.run(model, excitation, t0, x0, t_end, true, observe)
    }

    /// Integrates like [`Dopri5::integrate`] and keeps the interpolation
    /// data of every step, so the solution can be evaluated anywhere in
    /// `[t0, t_end]` afterwards ([`Dopri5::output`] is ignored).
    ///
    /// # Errors
    /// As [`Dopri5::integrate`].
    pub fn integrate_dense<M, E, const NQ: usize, const NX: usize, const NU: usize>(
        &self,
        model: &M,
        excitation: &E,
        t0: f64,
        x0: SVector<f64, NX>,
        t_end: f64,
    ) -> Result<DenseSolution<NX>, IntegrationError>
    where
        M: Model<NQ, NX, NU>,
        E: Excitation<NU>,
    {
        self.validate(t0, t_end)?;
        let mut steps = Vec::new();
        let end = self.run(model, excitation, t0, x0, t_end, true, |s| steps.push(*s))?;
        Ok(DenseSolution {
            names: M::STATE_NAMES,
            t0,
            x0,
            steps,
            outcome: end.outcome,
            stats: end.stats,
        })
    }

    /// Stores the `count` samples at `time(0) <= time(1) <= ...` (all in
    /// `[t0, t_end]`) by dense output.
    #[allow(clippy::too_many_arguments)]
    fn sampled<M, E, T, const NQ: usize, const NX: usize, const NU: usize>(
        &self,
        model: &M,
        excitation: &E,
        t0: f64,
        x0: SVector<f64, NX>,
        t_end: f64,
        count: usize,
        time: T,
        traj: &mut Trajectory<NX>,
    ) -> Result<FinalState<NX>, IntegrationError>
    where
        M: Model<NQ, NX, NU>,
        E: Excitation<NU>,
        T: Fn(usize) -> f64,
    {
        let reserve = count.min(1 << 20);
        traj.t.reserve(reserve);
        traj.x.reserve(reserve);
        let mut next = 0;
        while next < count && time(next) == t0 {
            traj.push(t0, x0);
            next += 1;
        }
        self.run(model, excitation, t0, x0, t_end, true, |s| {
            while next < count && time(next) <= s.t_end() {
                let t = time(next);
                traj.push(t, s.at(t));
                next += 1;
            }
        })
    }

    /// Validates the settings and the time span.
    fn validate(&self, t0: f64, t_end: f64) -> Result<(), IntegrationError> {
        self.validate_settings()?;
        span(t0, t_end)
    }

    /// Validates the settings.
    fn validate_settings(&self) -> Result<(), IntegrationError> {
        self.tol.validate()?;
        self.control.validate()?;
        if let Some(h0) = self.h0 {
            finite_positive("h0", h0)?;
        }
        let (h_min, h_max) = (self.h_min, self.h_max);
        require(is_finite_non_negative(h_min), "h_min", h_min, NON_NEGATIVE)?;
        // The comparisons are false for NaN, which they reject with the rest.
        require(h_max > 0.0, "h_max", h_max, "must be positive")?;
        require(h_min <= h_max, "h_min", h_min, "must not exceed h_max")?;
        at_least_one("max_steps", self.max_steps)
    }

    /// The stepping loop (settings already validated). Calls `on_step`
    /// with every accepted step when `dense`; otherwise skips building the
    /// interpolation data.
    #[allow(clippy::too_many_arguments)]
    fn run<M, E, F, const NQ: usize, const NX: usize, const NU: usize>(
        &self,
        model: &M,
        excitation: &E,
        t0: f64,
        x0: SVector<f64, NX>,
        t_end: f64,
        dense: bool,
        mut on_step: F,
    ) -> Result<FinalState<NX>, IntegrationError>
    where
        M: Model<NQ, NX, NU>,
        E: Excitation<NU>,
        F: FnMut(&DenseStep<NX>),
    {
        finite_state(&M::STATE_NAMES, t0, &x0)?;
        let mut work = DopriWork::new(t_end - t0);
        let mut t = t0;
        let mut x = x0;
        while t < t_end {
            self.step_state(
                model,
                excitation,
                &mut t,
                &mut x,
                t_end,
                &mut work,
                dense,
                &mut on_step,
            )?;
        }
        Ok(FinalState {
            t,
            x,
            outcome: Outcome::Reached,
            stats: work.stats,
        })
    }

    /// `f(x, u(t))` for the state at `(t, x)`: the cached last stage of the
    /// previous step when it was taken there (first same as last), else a
    /// fresh evaluation, checked for finiteness.
    fn start_derivative<M, E, const NQ: usize, const NX: usize, const NU: usize>(
        model: &M,
        excitation: &E,
        t: f64,
        x: &SVector<f64, NX>,
        work: &mut DopriWork<NX>,
    ) -> Result<SVector<f64, NX>, IntegrationError>
    where
        M: Model<NQ, NX, NU>,
        E: Excitation<NU>,
    {
        if let Some((tc, xc, k)) = work.fsal {
            if tc == t && xc == *x {
                return Ok(k);
            }
        }
        let k1 = model.rhs(x, &excitation.sample(t));
        work.stats.rhs_evals += 1;
        // No step size can cure a non-finite derivative at an accepted state.
        finite_state(&M::STATE_NAMES, t, &k1)?;
        work.fsal = Some((t, *x, k1));
        Ok(k1)
    }

    /// The step size to try from `t` towards `t_limit`: the controller's
    /// proposal, or on the first step `h0` or the estimate of HNW I, II.4;
    /// whether it is the last one, its size and end time. Errors when it
    /// is too small or the attempts are used up.
    #[allow(clippy::too_many_arguments)]
    fn next_attempt<M, E, const NQ: usize, const NX: usize, const NU: usize>(
        &self,
        model: &M,
        excitation: &E,
        t: f64,
        x: &SVector<f64, NX>,
        k1: &SVector<f64, NX>,
        t_limit: f64,
        work: &mut DopriWork<NX>,
    ) -> Result<(bool, f64, f64), IntegrationError>
    where
        M: Model<NQ, NX, NU>,
        E: Excitation<NU>,
    {
        let h_max = self.h_max.min(work.span);
        if work.h.is_nan() {
            work.h = match self.h0 {
                Some(h0) => h0,
                None => initial_step(model, excitation, t, x, k1, self.tol, &mut work.stats),
            }
            // Not `clamp`: h_min may exceed a short span, and h_max wins then.
            .max(self.h_min)
            .min(h_max.min(t_limit - t));
        }
        if work.attempts >= self.max_steps {
            return Err(IntegrationError::StepLimit {
                max_steps: self.max_steps,
                t,
            });
        }
        let h = work.h;
        // Stretch to t_limit rather than leave a sliver step for later.
        let last = t + 1.01 * h >= t_limit;
        // Hairer's test: a step under ten ulps of t no longer moves t.
        // The last step is exempt from h_min: it is cut to fit t_limit.
        if (!last && h < self.h_min) || 0.1 * h <= t.abs() * f64::EPSILON {
            return Err(IntegrationError::StepSizeTooSmall { t, h });
        }
        work.attempts += 1;
        let h_step = if last { t_limit - t } else { h };
        let t_new = if last { t_limit } else { t + h_step };
        Ok((last, h_step, t_new))
    }

    /// Updates the controller after an attempt of size `h_step` with
    /// error norm `err` (see the module docs), accepted when `accepted`.
    fn control<const NX: usize>(
        &self,
        work: &mut DopriWork<NX>,
        accepted: bool,
        h_step: f64,
        err: f64,
    ) {
        let ctl = self.control;
        let fac_err = err.powf(1.0 / ESTIMATOR_ORDER - 0.75 * ctl.beta);
        if accepted {
            // fac_err = 0 (err = 0) gives inf, clamped to fac_max.
            let mut factor = (ctl.safety * work.err_prev.powf(ctl.beta) / fac_err)
                .clamp(ctl.fac_min, ctl.fac_max);
            if work.rejected_last {
                factor = factor.min(1.0);
            }
            work.err_prev = err.max(1e-4);
            work.rejected_last = false;
            work.h = (h_step * factor).min(self.h_max.min(work.span));
        } else {
            work.stats.rejected += 1;
            // f64::max ignores a NaN factor: NaN errors shrink by fac_min.
            let factor = (ctl.safety / fac_err).max(ctl.fac_min).min(1.0);
            work.rejected_last = true;
            work.h = h_step * factor;
        }
    }

    /// One accepted step of the state from `*t` towards `t_limit`;
    /// `on_step` sees its interpolation data when `dense`.
    #[allow(clippy::too_many_arguments)]
    fn step_state<M, E, F, const NQ: usize, const NX: usize, const NU: usize>(
        &self,
        model: &M,
        excitation: &E,
        t: &mut f64,
        x: &mut SVector<f64, NX>,
        t_limit: f64,
        work: &mut DopriWork<NX>,
        dense: bool,
        on_step: &mut F,
    ) -> Result<(), IntegrationError>
    where
        M: Model<NQ, NX, NU>,
        E: Excitation<NU>,
        F: FnMut(&DenseStep<NX>),
    {
        let names = &M::STATE_NAMES;
        let k1 = Self::start_derivative(model, excitation, *t, x, work)?;
        let tol = self.tol;
        // The stages are fixed-size vectors on the stack: a step never
        // touches the heap; only what `on_step` stores grows.
        loop {
            let (last, h_step, t_new) =
                self.next_attempt(model, excitation, *t, x, &k1, t_limit, work)?;
            let x0 = *x;
            let tc = *t;
            let k2 = model.rhs(
                &(x0 + k1 * (h_step * A21)),
                &excitation.sample(tc + C2 * h_step),
            );
            let k3 = model.rhs(
                &(x0 + (k1 * A31 + k2 * A32) * h_step),
                &excitation.sample(tc + C3 * h_step),
            );
            let k4 = model.rhs(
                &(x0 + (k1 * A41 + k2 * A42 + k3 * A43) * h_step),
                &excitation.sample(tc + C4 * h_step),
            );
            let k5 = model.rhs(
                &(x0 + (k1 * A51 + k2 * A52 + k3 * A53 + k4 * A54) * h_step),
                &excitation.sample(tc + C5 * h_step),
            );
            let u_new = excitation.sample(t_new);
            let k6 = model.rhs(
                &(x0 + (k1 * A61 + k2 * A62 + k3 * A63 + k4 * A64 + k5 * A65) * h_step),
                &u_new,
            );
            let x_new = x0 + (k1 * A71 + k3 * A73 + k4 * A74 + k5 * A75 + k6 * A76) * h_step;
            let k7 = model.rhs(&x_new, &u_new);
            work.stats.rhs_evals += 6;

            let err_vec = (k1 * E1 + k3 * E3 + k4 * E4 + k5 * E5 + k6 * E6 + k7 * E7) * h_step;
            let err = error_norm(&err_vec, &x0, &x_new, tol);

            // `err <= 1` is false for NaN: a non-finite trial is rejected.
            if err <= 1.0 {
                work.stats.steps += 1;
                finite_state(names, t_new, &x_new)?;
                finite_state(names, t_new, &k7)?;
                if dense {
                    let diff = x_new - x0;
                    let bspl = k1 * h_step - diff;
                    let step = DenseStep {
                        t: tc,
                        t1: t_new,
                        h: h_step,
                        x0,
                        x1: x_new,
                        diff,
                        r3: bspl,
                        r4: diff - k7 * h_step - bspl,
                        r5: (k1 * D1 + k3 * D3 + k4 * D4 + k5 * D5 + k6 * D6 + k7 * D7) * h_step,
                    };
                    on_step(&step);
                }
                *t = t_new;
                *x = x_new;
                work.fsal = Some((t_new, x_new, k7));
                if !last {
                    self.control(work, true, h_step, err);
                }
                return Ok(());
            }
            self.control(work, false, h_step, err);
        }
    }

    /// One accepted step of the state and its variational matrix (the
    /// stages of `X` use `J` at the stages of `x`; the error norm covers
    /// both).
    #[allow(clippy::too_many_arguments)]
    fn step_variational<M, E, const NQ: usize, const NX: usize, const NU: usize>(
        &self,
        model: &M,
        excitation: &E,
        t: &mut f64,
        x: &mut SVector<f64, NX>,
        phi: &mut SMatrix<f64, NX, NX>,
        t_limit: f64,
        work: &mut DopriWork<NX>,
    ) -> Result<(), IntegrationError>
    where
        M: Model<NQ, NX, NU>,
        E: Excitation<NU>,
    {
        let names = &M::STATE_NAMES;
        let k1 = Self::start_derivative(model, excitation, *t, x, work)?;
        let p1 = model.jacobian_mul(x, &excitation.sample(*t), phi);
        let tol = self.tol;
        loop {
            let (last, h, t_new) =
                self.next_attempt(model, excitation, *t, x, &k1, t_limit, work)?;
            let (x0, f0, tc) = (*x, *phi, *t);
            // Stage i: (y_i, Y_i) = (x, X) + h sum_j a_ij (k_j, P_j),
            // k_i = f(y_i, u_i), P_i = J(y_i, u_i) Y_i.
            let stage = |y: SVector<f64, NX>, yp: SMatrix<f64, NX, NX>, tt: f64| {
                let u = excitation.sample(tt);
                (model.rhs(&y, &u), model.jacobian_mul(&y, &u, &yp))
            };
            let (k2, p2) = stage(x0 + k1 * (h * A21), f0 + p1 * (h * A21), tc + C2 * h);
            let (k3, p3) = stage(
                x0 + (k1 * A31 + k2 * A32) * h,
                f0 + (p1 * A31 + p2 * A32) * h,
                tc + C3 * h,
            );
            let (k4, p4) = stage(
                x0 + (k1 * A41 + k2 * A42 + k3 * A43) * h,
                f0 + (p1 * A41 + p2 * A42 + p3 * A43) * h,
                tc + C4 * h,
            );
            let (k5, p5) = stage(
                x0 + (k1 * A51 + k2 * A52 + k3 * A53 + k4 * A54) * h,
                f0 + (p1 * A51 + p2 * A52 + p3 * A53 + p4 * A54) * h,
                tc + C5 * h,
            );
            let (k6, p6) = stage(
                x0 + (k1 * A61 + k2 * A62 + k3 * A63 + k4 * A64 + k5 * A65) * h,
                f0 + (p1 * A61 + p2 * A62 + p3 * A63 + p4 * A64 + p5 * A65) * h,
                t_new,
            );
            let x_new = x0 + (k1 * A71 + k3 * A73 + k4 * A74 + k5 * A75 + k6 * A76) * h;
            let phi_new = f0 + (p1 * A71 + p3 * A73 + p4 * A74 + p5 * A75 + p6 * A76) * h;
            let (k7, p7) = stage(x_new, phi_new, t_new);
            work.stats.rhs_evals += 6;
            work.stats.jacobian_evals += 6;

            let err_x = (k1 * E1 + k3 * E3 + k4 * E4 + k5 * E5 + k6 * E6 + k7 * E7) * h;
            let err_p = (p1 * E1 + p3 * E3 + p4 * E4 + p5 * E5 + p6 * E6 + p7 * E7) * h;
            let mut sum = 0.0;
            for i in 0..NX {
                sum += (err_x[i] / tol.scale(x0[i], x_new[i])).powi(2);
            }
            for i in 0..NX * NX {
                sum += (err_p[i] / tol.scale(f0[i], phi_new[i])).powi(2);
            }
            let n = (NX + NX * NX).max(1) as f64;
            let err = (sum / n).sqrt();
            if err <= 1.0 {
                work.stats.steps += 1;
                finite_augmented(names, t_new, &x_new, Some(&phi_new))?;
                finite_state(names, t_new, &k7)?;
                *t = t_new;
                *x = x_new;
                *phi = phi_new;
                work.fsal = Some((t_new, x_new, k7));
                if !last {
                    self.control(work, true, h, err);
                }
                return Ok(());
            }
            self.control(work, false, h, err);
        }
    }
}

/// The [`Stepper::Work`] of [`Dopri5`]: the controller's memory, the
/// last stage of the last step (first same as last) and the counters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DopriWork<const NX: usize> {
    /// Proposed step size (s); NaN before the first step.
    h: f64,
    /// Upper bound on the step size from the span of [`Dopri5::integrate`].
    span: f64,
    err_prev: f64,
    rejected_last: bool,
    attempts: usize,
    fsal: Option<(f64, SVector<f64, NX>, SVector<f64, NX>)>,
    stats: Stats,
}

impl<const NX: usize> DopriWork<NX> {
    /// The work counters so far.
    pub fn stats(&self) -> Stats {
        self.stats
    }

    fn new(span: f64) -> Self {
        Self {
            h: f64::NAN,
            span,
            err_prev: 1e-4,
            rejected_last: false,
            attempts: 0,
            fsal: None,
            stats: Stats::default(),
        }
    }
}

impl<const NX: usize> Stepper<NX> for Dopri5 {
    type Work = DopriWork<NX>;

    fn work(&self) -> DopriWork<NX> {
        DopriWork::new(f64::INFINITY)
    }

    fn stats(work: &DopriWork<NX>) -> Stats {
        work.stats
    }

    fn validate(&self) -> Result<(), IntegrationError> {
        self.validate_settings()
    }

    fn step_inplace<M, E, const NQ: usize, const NU: usize>(
        &self,
        model: &M,
        excitation: &E,
        t: &mut f64,
        x: &mut SVector<f64, NX>,
        t_limit: f64,
        work: &mut DopriWork<NX>,
    ) -> Result<(), IntegrationError>
    where
        M: Model<NQ, NX, NU>,
        E: Excitation<NU>,
    {
        if *t >= t_limit {
            return Ok(());
        }
        self.step_state(model, excitation, t, x, t_limit, work, false, &mut |_| {})
    }

    fn variational_step_inplace<M, E, const NQ: usize, const NU: usize>(
        &self,
        model: &M,
        excitation: &E,
        t: &mut f64,
        x: &mut SVector<f64, NX>,
        phi: &mut SMatrix<f64, NX, NX>,
        t_limit: f64,
        work: &mut DopriWork<NX>,
    ) -> Result<(), IntegrationError>
    where
        M: Model<NQ, NX, NU>,
        E: Excitation<NU>,
    {
        if *t >= t_limit {
            return Ok(());
        }
        self.step_variational(model, excitation, t, x, phi, t_limit, work)
    }
}

/// The RMS error norm of `err` scaled by `atol + rtol max(|x_i|, |x_new_i|)`.
fn error_norm<const NX: usize>(
    err: &SVector<f64, NX>,
    x: &SVector<f64, NX>,
    x_new: &SVector<f64, NX>,
    tol: Tolerances,
) -> f64 {
    if NX == 0 {
        return 0.0;
    }
    let mut sum = 0.0;
    for i in 0..NX {
        let r = err[i] / tol.scale(x[i], x_new[i]);
        sum += r * r;
    }
    (sum / NX as f64).sqrt()
}

/// RMS norm of `v` scaled by `atol + rtol |x_i|`.
fn scaled_norm<const NX: usize>(
    v: &SVector<f64, NX>,
    x: &SVector<f64, NX>,
    tol: Tolerances,
) -> f64 {
    error_norm(v, x, x, tol)
}

/// The starting step size of HNW I, II.4 ("Starting Step Size", a-f):
/// an explicit Euler step probes the second derivative so that
/// `h^5 max(|f|, |f'|) = 0.01` in the error norm. One right-hand-side
/// evaluation.
fn initial_step<M, E, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
    excitation: &E,
    t: f64,
    x: &SVector<f64, NX>,
    f0: &SVector<f64, NX>,
    tol: Tolerances,
    stats: &mut Stats,
) -> f64
where
    M: Model<NQ, NX, NU>,
    E: Excitation<NU>,
{
    let d0 = scaled_norm(x, x, tol);
    let d1 = scaled_norm(f0, x, tol);
    let h0 = if d0 < 1e-5 || d1 < 1e-5 {
        1e-6
    } else {
        0.01 * d0 / d1
    };
    let x1 = x + f0 * h0;
    let f1 = model.rhs(&x1, &excitation.sample(t + h0));
    stats.rhs_evals += 1;
    let d2 = scaled_norm(&(f1 - f0), x, tol) / h0;
    let d12 = d1.max(d2);
    // A NaN d2 (non-finite probe) falls back to the smallest guess.
    let h1 = if d12 <= 1e-15 || d12.is_nan() {
        (h0 * 1e-3).max(1e-6)
    } else {
        (0.01 / d12).powf(1.0 / ESTIMATOR_ORDER)
    };
    (100.0 * h0).min(h1)
}

/// Checks the sample times of [`DopriOutput::Times`].
fn check_times(times: &[f64], t0: f64, t_end: f64) -> Result<(), IntegrationError> {
    let mut prev = t0;
    for &t in times {
        let name = "output.times";
        let within = t >= t0 && t <= t_end;
        require(
            within,
            name,
            t,
            "sample times must be finite and within [t0, t_end]",
        )?;
        require(t >= prev, name, t, "sample times must be non-decreasing")?;
        prev = t;
    }
    Ok(())
}
