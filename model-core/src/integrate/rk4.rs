//! The classic fixed-step fourth-order Runge-Kutta method.
//!
//! Kutta (1901); Hairer, Norsett & Wanner, *Solving Ordinary Differential
//! Equations I*, 2nd ed., Springer 1993, Sec. II.1. Butcher tableau:
//!
//! ```text
//!   0   |
//!   1/2 | 1/2
//!   1/2 | 0    1/2
//!   1   | 0    0    1
//!  -----+--------------------
//!       | 1/6  1/3  1/3  1/6
//! ```
//!
//! One step of size `h` from `(t, x)`, with `u(t)` the excitation:
//!
//! ```text
//! k1 = f(x,            u(t))
//! k2 = f(x + h/2 k1,   u(t + h/2))
//! k3 = f(x + h/2 k2,   u(t + h/2))
//! k4 = f(x + h k3,     u(t + h))
//! x' = x + h/6 (k1 + 2 k2 + 2 k3 + k4)
//! ```
//!
//! The global error is `O(h^4)`: halving `h` divides it by about 16.

use nalgebra::{SMatrix, SVector};

use super::stepper::{check_limit, finite_augmented, Stepper};
use super::trajectory::{Outcome, Stats, Trajectory};
use super::validate::{at_least_one, finite_positive, finite_state, require, span};
use crate::error::IntegrationError;
use crate::excitation::{two_sum, Excitation, HarmonicForm};
use crate::model::{InputSample, Model};

/// Right-hand-side evaluations of one RK4 step.
const RHS_PER_STEP: usize = 4;

/// Slack, in steps, that keeps a rounding error in `(t_end - t0) / dt`
/// from adding a sliver step at the end.
const GRID_SLACK: f64 = 1e-9;

/// The most samples an integration stores in a [`Trajectory`]: 10^8 (some
/// 8 GB for a 10-state model). A request for more is
/// [`IntegrationError::InvalidSetting`] before any step is taken.
pub const MAX_SAMPLES: usize = 100_000_000;

/// The state at the end of an integration that stored no samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FinalState<const NX: usize> {
    /// Time the integration stopped at (s): `t_end`, or earlier when a
    /// step limit was reached.
    pub t: f64,
    /// State at `t`.
    pub x: SVector<f64, NX>,
    /// How the integration ended.
    pub outcome: Outcome,
    /// Work counters.
    pub stats: Stats,
}

/// Fixed-step classic RK4 integrator.
///
/// ```
/// # use model_core::integrate::Rk4;
/// let rk4 = Rk4::new(1e-3).with_every(10); // 1 ms steps, a sample every 10 ms
/// assert_eq!(rk4.dt, 1e-3);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rk4 {
    /// Step size (s). The last step is shortened to land on `t_end`.
    pub dt: f64,
    /// Store a sample every `every` steps (the first sample is the initial
    /// state, the last one the state at `t_end`). `usize::MAX` stores only
    /// those two.
    pub every: usize,
}

impl Default for Rk4 {
    /// 1 ms steps, a sample after every step.
    fn default() -> Self {
        Self { dt: 1e-3, every: 1 }
    }
}

impl Rk4 {
    /// RK4 with step size `dt` (s), storing every step.
    pub fn new(dt: f64) -> Self {
        Self { dt, every: 1 }
    }

    /// Sets the step size (s).
    #[must_use]
    pub fn with_dt(mut self, dt: f64) -> Self {
        self.dt = dt;
        self
    }

    /// Stores a sample every `every` steps.
    #[must_use]
    pub fn with_every(mut self, every: usize) -> Self {
        self.every = every;
        self
    }

    /// Integrates `model` driven by `excitation` from `x0` at `t0` to
    /// `t_end` (s) and returns the sampled trajectory.
    ///
    /// Samples are the initial state, the state after every `every`-th
    /// step, and always the state at `t_end`. Sample times are
    /// `t0 + i dt` (not accumulated sums), and exactly `t_end` for the last.
    ///
    /// # Errors
    /// [`IntegrationError::InvalidSetting`] when `dt` is not finite and
    /// positive, `every` is zero, `t0` or `t_end` is not finite,
    /// `t_end < t0`, or the run would store more than [`MAX_SAMPLES`]
    /// samples (`every`); [`IntegrationError::NonFinite`] when the state becomes
    /// NaN or infinite (checked for `x0` and after each step).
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
        at_least_one("every", self.every)?;
        let n = self.step_count(t0, t_end)?;
        let every = self.every;
        require(
            n / every <= MAX_SAMPLES - 2,
            "every",
            every as f64,
            "stores more than MAX_SAMPLES = 1e8 samples; raise it or use integrate_final",
        )?;
        let mut traj = Trajectory::new(M::STATE_NAMES);
        // Bounded so a huge step count cannot request a huge buffer up front.
        let expected = (n / every).saturating_add(2).min(1 << 20);
        traj.t.reserve(expected);
        traj.x.reserve(expected);
        // A counter rather than `i % every`: no division in the loop.
        let mut next = every;
        let end = self.run(model, excitation, t0, x0, t_end, n, |i, t, x| {
            if i == next || i == n || i == 0 {
                traj.push(t, *x);
                if i == next {
                    next = next.saturating_add(every);
                }
            }
        })?;
        traj.outcome = end.outcome;
        traj.stats = end.stats;
        Ok(traj)
    }

    /// Like [`Rk4::integrate`] but stores nothing and returns only the
    /// state at `t_end`; never allocates.
    ///
    /// # Errors
    /// As [`Rk4::integrate`] (`every` is ignored).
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
        let n = self.step_count(t0, t_end)?;
        self.run(model, excitation, t0, x0, t_end, n, |_, _, _| {})
    }

    /// Like [`Rk4::integrate_final`], calling `observe(t, &x)` with the
    /// initial state and the state after every step (`every` is ignored).
    /// For sweeps that reduce the response on the fly (peak amplitude over
    /// the last periods, ...) without storing it.
    ///
    /// # Errors
    /// As [`Rk4::integrate`].
    pub fn integrate_observe<M, E, F, const NQ: usize, const NX: usize, const NU: usize>(
        &self,
        model: &M,
        excitation: &E,
        t0: f64,
        x0: SVector<f64, NX>,
        t_end: f64,
        mut observe: F,
    ) -> Result<FinalState<NX>, IntegrationError>
    where
        M: Model<NQ, NX, NU>,
        E: Excitation<NU>,
        F: FnMut(f64, &SVector<f64, NX>),
    {
        let n = self.step_count(t0, t_end)?;
        self.run(model, excitation, t0, x0, t_end, n, |_, t, x| observe(t, x))
    }

    /// Validates the settings and the time span and returns the number of
    /// steps from `t0` to `t_end`.
    fn step_count(&self, t0: f64, t_end: f64) -> Result<usize, IntegrationError> {
        finite_positive("dt", self.dt)?;
        span(t0, t_end)?;
        grid_intervals(t0, t_end, self.dt, "dt")
    }

    /// The stepping loop: `n` steps, `on_sample(i, t, x)` after step `i`
    /// (and for `i = 0` with the initial state).
    ///
    /// An excitation sample at the end of a step is the next step's first
    /// when the two times are the same number (always on a grid from
    /// `t0 = 0`), so a step samples the excitation twice, not three times,
    /// with the same result. An excitation with a
    /// [`Excitation::recurrence`] is evaluated by [`run_recurrent`].
    #[allow(clippy::too_many_arguments)]
    fn run<M, E, F, const NQ: usize, const NX: usize, const NU: usize>(
        &self,
        model: &M,
        excitation: &E,
        t0: f64,
        x0: SVector<f64, NX>,
        t_end: f64,
        n: usize,
        mut on_sample: F,
    ) -> Result<FinalState<NX>, IntegrationError>
    where
        M: Model<NQ, NX, NU>,
        E: Excitation<NU>,
        F: FnMut(usize, f64, &SVector<f64, NX>),
    {
        finite_state(&M::STATE_NAMES, t0, &x0)?;
        let x = if let Some(form) = excitation.recurrence().filter(|_| n > 1) {
            let grid = Grid {
                t0,
                t_end,
                dt: self.dt,
                n,
            };
            run_recurrent(model, &form, &grid, x0, on_sample)?
        } else {
            let mut x = x0;
            let mut t = t0;
            on_sample(0, t, &x);
            let mut u0 = excitation.sample(t);
            for i in 1..=n {
                // Times from the index, not by summation, so they do not drift.
                let t_next = grid_time(t0, t_end, self.dt, i, n);
                let h = t_next - t;
                let t_mid = t + 0.5 * h;
                let t_one = t + h;
                let u_mid = excitation.sample(t_mid);
                let u1 = excitation.sample(t_one);
                rk4_stages(model, &mut x, h, &u0, &u_mid, &u1);
                t = t_next;
                finite_state(&M::STATE_NAMES, t, &x)?;
                on_sample(i, t, &x);
                u0 = if t_one == t_next {
                    u1
                } else {
                    excitation.sample(t_next)
                };
            }
            x
        };
        Ok(FinalState {
            t: if n == 0 { t0 } else { t_end },
            x,
            outcome: Outcome::Reached,
            stats: Stats {
                steps: n,
                rhs_evals: n.saturating_mul(RHS_PER_STEP),
                ..Stats::default()
            },
        })
    }
}

/// Half steps in a block of the rotation recurrence: a block of 128 RK4
/// steps starts from `sin`/`cos` of its first time.
const BLOCK_HALF_STEPS: usize = 256;

/// The time grid of a run: `n` steps of `dt` from `t0`, the last one
/// ending exactly at `t_end`.
#[derive(Debug, Clone, Copy)]
struct Grid {
    t0: f64,
    t_end: f64,
    dt: f64,
    n: usize,
}

impl Grid {
    fn time(&self, i: usize) -> f64 {
        grid_time(self.t0, self.t_end, self.dt, i, self.n)
    }

    /// `t0 + i dt` exactly, as a number and a correction below its last
    /// place (`i < 2^53`: the conversion is exact; the product's error by
    /// a fused multiply-add, the sum's by two-sum).
    fn exact_time(&self, i: usize) -> (f64, f64) {
        let k = i as f64;
        let q = k * self.dt;
        let q_err = k.mul_add(self.dt, -q);
        let (hi, sum_err) = two_sum(self.t0, q);
        (hi, q_err + sum_err)
    }
}

/// `(sin, cos)` of `omega m dt / 2` for `m = 0 ..= BLOCK_HALF_STEPS`.
struct RotationTable {
    sc: [(f64, f64); BLOCK_HALF_STEPS + 1],
}

impl RotationTable {
    fn new(omega: f64, dt: f64) -> Self {
        let half = 0.5 * dt;
        let mut sc = [(0.0, 1.0); BLOCK_HALF_STEPS + 1];
        for (m, v) in sc.iter_mut().enumerate() {
            *v = (omega * (m as f64 * half)).sin_cos();
        }
        Self { sc }
    }

    /// The phases `sc0` advanced by `m` half steps:
    /// `sin(a + b) = sin a cos b + cos a sin b`,
    /// `cos(a + b) = cos a cos b - sin a sin b`.
    #[inline(always)]
    fn advance<const NU: usize>(&self, sc0: &[(f64, f64); NU], m: usize) -> [(f64, f64); NU] {
        let (sb, cb) = self.sc[m];
        core::array::from_fn(|k| {
            let (sa, ca) = sc0[k];
            (sa * cb + ca * sb, ca * cb - sa * sb)
        })
    }
}

/// The stepping loop of [`Rk4::run`] for an excitation with harmonic
/// forms ([`crate::Recurrent`]): the stage times of each block of
/// `BLOCK_HALF_STEPS / 2` steps are reached from `sin`/`cos` of the exact
/// argument at the block's first time by one rotation each, through a
/// table of `omega m dt / 2` (each value within a few ulp of the exact
/// sine and cosine, without drift along the run). Every step but the last
/// is of the size `dt` (the exact grid `t0 + i dt`, where the plain loop
/// steps between its times rounded to numbers); the last one, which may
/// be shortened, ends exactly at `t_end` and samples the excitation
/// directly. The samples passed to `on_sample` carry the plain loop's
/// times.
fn run_recurrent<M, F, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
    form: &HarmonicForm<NU>,
    grid: &Grid,
    x0: SVector<f64, NX>,
    mut on_sample: F,
) -> Result<SVector<f64, NX>, IntegrationError>
where
    M: Model<NQ, NX, NU>,
    F: FnMut(usize, f64, &SVector<f64, NX>),
{
    let table = RotationTable::new(form.omega, grid.dt);
    let n = grid.n;
    let dt = grid.dt;
    let mut x = x0;
    on_sample(0, grid.t0, &x);
    let mut i = 0;
    while i < n {
        // The block's first time t0 + i dt, exactly, as a number and a
        // correction below its last place (i < 2^53: exact conversion).
        let (t_hi, t_lo) = grid.exact_time(i);
        let anchor = form.phases_accurate(t_hi, t_lo);
        let mut u0 = form.from_phases(&anchor);
        let steps = (BLOCK_HALF_STEPS / 2).min(n - i);
        for m in 1..=steps {
            let idx = i + m;
            if idx < n {
                let u_mid = form.from_phases(&table.advance(&anchor, 2 * m - 1));
                let u1 = form.from_phases(&table.advance(&anchor, 2 * m));
                rk4_stages(model, &mut x, dt, &u0, &u_mid, &u1);
                let t = grid.time(idx);
                finite_state(&M::STATE_NAMES, t, &x)?;
                on_sample(idx, t, &x);
                u0 = u1;
            } else {
                // The last step, from the exact t0 + (n - 1) dt, ends
                // exactly at t_end (t_end - t_hi is exact: Sterbenz).
                let (t_hi, t_lo) = grid.exact_time(idx - 1);
                let h = (grid.t_end - t_hi) - t_lo;
                let (mid_hi, mid_err) = two_sum(t_hi, 0.5 * h);
                let u_mid = form.from_phases(&form.phases_accurate(mid_hi, mid_err + t_lo));
                let u1 = form.from_phases(&form.phases_accurate(grid.t_end, 0.0));
                rk4_stages(model, &mut x, h, &u0, &u_mid, &u1);
                finite_state(&M::STATE_NAMES, grid.t_end, &x)?;
                on_sample(idx, grid.t_end, &x);
            }
        }
        i += steps;
    }
    Ok(x)
}

/// One classic RK4 step of size `h` (s) from state `x` at time `t` (s);
/// returns the state at `t + h`.
///
/// Evaluates the right-hand side four times and the excitation three times
/// (the two midpoint stages share one sample). Allocation-free; does not
/// check the result for finiteness.
pub fn rk4_step<M, E, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
    excitation: &E,
    t: f64,
    x: &SVector<f64, NX>,
    h: f64,
) -> SVector<f64, NX>
where
    M: Model<NQ, NX, NU>,
    E: Excitation<NU>,
{
    let mut y = *x;
    rk4_step_inplace(model, excitation, t, &mut y, h);
    y
}

/// One classic RK4 step of size `h` (s) from time `t` (s), overwriting `x`
/// with the state at `t + h`. See [`rk4_step`].
pub fn rk4_step_inplace<M, E, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
    excitation: &E,
    t: f64,
    x: &mut SVector<f64, NX>,
    h: f64,
) where
    M: Model<NQ, NX, NU>,
    E: Excitation<NU>,
{
    let half = 0.5 * h;
    let u0 = excitation.sample(t);
    let u_mid = excitation.sample(t + half);
    let u1 = excitation.sample(t + h);
    rk4_stages(model, x, h, &u0, &u_mid, &u1);
}

/// The stages and the combination of one RK4 step of size `h` from `x`,
/// in place, given the input samples at the step's start, midpoint and
/// end.
#[inline(always)]
fn rk4_stages<M, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
    x: &mut SVector<f64, NX>,
    h: f64,
    u0: &InputSample<NU>,
    u_mid: &InputSample<NU>,
    u1: &InputSample<NU>,
) where
    M: Model<NQ, NX, NU>,
{
    let half = 0.5 * h;
    // Component loops rather than vector expressions: the same
    // arithmetic, which the compiler keeps in registers for small NX.
    let stage = |k: &SVector<f64, NX>, c: f64| SVector::<f64, NX>::from_fn(|j, _| x[j] + c * k[j]);
    let k1 = model.rhs(x, u0);
    let k2 = model.rhs(&stage(&k1, half), u_mid);
    let k3 = model.rhs(&stage(&k2, half), u_mid);
    let k4 = model.rhs(&stage(&k3, h), u1);
    let sixth = h / 6.0;
    for j in 0..NX {
        x[j] += (k1[j] + (k2[j] + k3[j]) * 2.0 + k4[j]) * sixth;
    }
}

/// Number of intervals of a grid of spacing `dt` from `t0` to `t_end`
/// (validated): `ceil((t_end - t0) / dt - 1e-9)`, at least 1 for a
/// non-empty span. `name` is the setting reported when `dt` is too small
/// for the span.
pub(super) fn grid_intervals(
    t0: f64,
    t_end: f64,
    dt: f64,
    name: &'static str,
) -> Result<usize, IntegrationError> {
    if t_end == t0 {
        return Ok(0);
    }
    let ratio = (t_end - t0) / dt;
    // Beyond 2^53 intervals the grid times are no longer distinct; a NaN
    // ratio fails the comparison too.
    require(
        ratio < 9.007_199_254_740_992e15,
        name,
        dt,
        "too small for the time span",
    )?;
    // In range by the check above; the cast cannot truncate.
    Ok(((ratio - GRID_SLACK).ceil() as usize).max(1))
}

/// Time of point `i` of a grid of `n` intervals: `t0 + i dt`, and exactly
/// `t_end` for `i = n`.
pub(super) fn grid_time(t0: f64, t_end: f64, dt: f64, i: usize, n: usize) -> f64 {
    if i >= n {
        t_end
    } else {
        // i < 2^53, so the conversion is exact.
        t0 + i as f64 * dt
    }
}

/// The [`Stepper::Work`] of [`Rk4`]: the grid the steps are on and the
/// work counters.
///
/// Step `i` of a grid that starts at `origin` begins at `origin + i dt`
/// (times from the index, not accumulated sums, so a long run keeps its
/// phase); a step that starts anywhere else starts a new grid there.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Rk4Work {
    origin: f64,
    index: usize,
    started: bool,
    stats: Stats,
}

impl Rk4Work {
    /// The work counters so far.
    pub fn stats(&self) -> Stats {
        self.stats
    }
}

impl Rk4 {
    /// The size of the step from `*t` towards `t_limit` on the grid of
    /// `work`, and the time it ends at. A grid point within `1e-9 dt` of
    /// `t_limit` counts as `t_limit`: the step keeps the full `dt` and ends
    /// exactly there.
    fn grid_step(&self, t: f64, t_limit: f64, work: &mut Rk4Work) -> (f64, f64) {
        let on_grid = work.started && work.origin + work.index as f64 * self.dt == t;
        if !on_grid {
            work.origin = t;
            work.index = 0;
            work.started = true;
        }
        let next = work.origin + (work.index + 1) as f64 * self.dt;
        work.index += 1;
        if next >= t_limit - GRID_SLACK * self.dt {
            // Within the slack: the full step, landing on t_limit; beyond
            // it, the step is cut to end there.
            let h = if next <= t_limit + GRID_SLACK * self.dt {
                self.dt
            } else {
                t_limit - t
            };
            work.started = false;
            (h, t_limit)
        } else {
            (self.dt, next)
        }
    }
}

impl<const NX: usize> Stepper<NX> for Rk4 {
    type Work = Rk4Work;

    fn work(&self) -> Rk4Work {
        Rk4Work::default()
    }

    fn stats(work: &Rk4Work) -> Stats {
        work.stats
    }

    fn fixed_step(&self) -> Option<f64> {
        Some(self.dt)
    }

    fn validate(&self) -> Result<(), IntegrationError> {
        finite_positive("dt", self.dt)
    }

    fn step_inplace<M, E, const NQ: usize, const NU: usize>(
        &self,
        model: &M,
        excitation: &E,
        t: &mut f64,
        x: &mut SVector<f64, NX>,
        t_limit: f64,
        work: &mut Rk4Work,
    ) -> Result<(), IntegrationError>
    where
        M: Model<NQ, NX, NU>,
        E: Excitation<NU>,
    {
        if *t >= t_limit {
            return Ok(());
        }
        let start = *t;
        let (h, t_new) = self.grid_step(start, t_limit, work);
        let mut y = *x;
        rk4_step_inplace(model, excitation, start, &mut y, h);
        work.stats.steps += 1;
        work.stats.rhs_evals += RHS_PER_STEP;
        finite_augmented(&M::STATE_NAMES, start + h, &y, None)?;
        *x = y;
        *t = t_new;
        Ok(())
    }

    fn variational_step_inplace<M, E, const NQ: usize, const NU: usize>(
        &self,
        model: &M,
        excitation: &E,
        t: &mut f64,
        x: &mut SVector<f64, NX>,
        phi: &mut SMatrix<f64, NX, NX>,
        t_limit: f64,
        work: &mut Rk4Work,
    ) -> Result<(), IntegrationError>
    where
        M: Model<NQ, NX, NU>,
        E: Excitation<NU>,
    {
        if *t >= t_limit {
            return Ok(());
        }
        let start = *t;
        let (h, t_new) = self.grid_step(start, t_limit, work);
        let (mut y, mut p) = (*x, *phi);
        rk4_variational_step_inplace(model, excitation, start, &mut y, &mut p, h);
        work.stats.steps += 1;
        work.stats.rhs_evals += RHS_PER_STEP;
        finite_augmented(&M::STATE_NAMES, start + h, &y, Some(&p))?;
        *x = y;
        *phi = p;
        *t = t_new;
        Ok(())
    }

    /// [`Stepper::step_inplace`] until `t_limit`, with the excitation
    /// sample at a step's end taken as the next step's first where the two
    /// times are the same number: the same steps bit for bit, with two
    /// excitation samples a step where the grid allows it instead of three.
    fn advance_inplace<M, E, const NQ: usize, const NU: usize>(
        &self,
        model: &M,
        excitation: &E,
        t: &mut f64,
        x: &mut SVector<f64, NX>,
        t_limit: f64,
        work: &mut Rk4Work,
    ) -> Result<(), IntegrationError>
    where
        M: Model<NQ, NX, NU>,
        E: Excitation<NU>,
    {
        self.advance_with(excitation, t, t_limit, work, |start, h, u0, u_mid, u1| {
            let mut y = *x;
            rk4_stages(model, &mut y, h, u0, u_mid, u1);
            finite_augmented(&M::STATE_NAMES, start + h, &y, None)?;
            *x = y;
            Ok(())
        })
    }

    /// [`Stepper::variational_step_inplace`] until `t_limit`, reusing the
    /// end sample as [`Rk4`]'s `advance_inplace` does.
    fn advance_variational_inplace<M, E, const NQ: usize, const NU: usize>(
        &self,
        model: &M,
        excitation: &E,
        t: &mut f64,
        x: &mut SVector<f64, NX>,
        phi: &mut SMatrix<f64, NX, NX>,
        t_limit: f64,
        work: &mut Rk4Work,
    ) -> Result<(), IntegrationError>
    where
        M: Model<NQ, NX, NU>,
        E: Excitation<NU>,
    {
        self.advance_with(excitation, t, t_limit, work, |start, h, u1, u2, u4| {
            let (mut y, mut p) = (*x, *phi);
            rk4_variational_stages(model, &mut y, &mut p, h, u1, u2, u4);
            finite_augmented(&M::STATE_NAMES, start + h, &y, Some(&p))?;
            *x = y;
            *phi = p;
            Ok(())
        })
    }
}

impl Rk4 {
    /// The grid stepping shared by `advance_inplace` and
    /// `advance_variational_inplace`: from `*t` to `t_limit` on the grid,
    /// the end sample of a step carried as the next one's first when the
    /// times are the same number; `step(start, h, u_start, u_mid, u_end)`
    /// takes the step itself and checks it.
    #[inline(always)]
    fn advance_with<E, F, const NU: usize>(
        &self,
        excitation: &E,
        t: &mut f64,
        t_limit: f64,
        work: &mut Rk4Work,
        mut step: F,
    ) -> Result<(), IntegrationError>
    where
        E: Excitation<NU>,
        F: FnMut(
            f64,
            f64,
            &InputSample<NU>,
            &InputSample<NU>,
            &InputSample<NU>,
        ) -> Result<(), IntegrationError>,
    {
        check_limit(*t, t_limit)?;
        let mut carried = EndSample::None;
        while *t < t_limit {
            let start = *t;
            let (h, t_new) = self.grid_step(start, t_limit, work);
            let (u0, u_mid, t_one, u1) = carried.samples(excitation, start, h);
            work.stats.steps += 1;
            work.stats.rhs_evals += RHS_PER_STEP;
            step(start, h, &u0, &u_mid, &u1)?;
            *t = t_new;
            carried = EndSample::At(t_one, u1);
        }
        Ok(())
    }
}

/// The excitation sample at the end of the previous step, if any.
enum EndSample<const NU: usize> {
    None,
    At(f64, InputSample<NU>),
}

impl<const NU: usize> EndSample<NU> {
    /// The samples of a step of size `h` from `start`, at the start, the
    /// midpoint and the end, with the end's time: the start's is the
    /// carried one when its time is `start` exactly.
    #[inline(always)]
    fn samples<E: Excitation<NU>>(
        self,
        excitation: &E,
        start: f64,
        h: f64,
    ) -> (InputSample<NU>, InputSample<NU>, f64, InputSample<NU>) {
        let first = match self {
            EndSample::At(t, u) if t == start => u,
            _ => excitation.sample(start),
        };
        let t_one = start + h;
        (
            first,
            excitation.sample(start + 0.5 * h),
            t_one,
            excitation.sample(t_one),
        )
    }
}

/// One classic RK4 step of size `h` (s) from time `t` (s) of the state `x`
/// and its variational matrix `phi` (`X' = J(x, u) X`), in place.
///
/// The stages of `X` use `J` at the stages of `x`, so the new `X` is the
/// exact derivative of the discrete step map: Newton on a period map built
/// from these steps converges quadratically to its discrete fixed point.
pub fn rk4_variational_step_inplace<M, E, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
    excitation: &E,
    t: f64,
    x: &mut SVector<f64, NX>,
    phi: &mut SMatrix<f64, NX, NX>,
    h: f64,
) where
    M: Model<NQ, NX, NU>,
    E: Excitation<NU>,
{
    let half = 0.5 * h;
    let u1 = excitation.sample(t);
    let u2 = excitation.sample(t + half);
    let u4 = excitation.sample(t + h);
    rk4_variational_stages(model, x, phi, h, &u1, &u2, &u4);
}

/// The stages and the combination of one variational RK4 step of size `h`
/// from `(x, phi)`, in place, given the input samples at the step's
/// start, midpoint and end.
#[inline(always)]
fn rk4_variational_stages<M, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
    x: &mut SVector<f64, NX>,
    phi: &mut SMatrix<f64, NX, NX>,
    h: f64,
    u1: &InputSample<NU>,
    u2: &InputSample<NU>,
    u4: &InputSample<NU>,
) where
    M: Model<NQ, NX, NU>,
{
    let half = 0.5 * h;
    let sixth = h / 6.0;
    // Component loops rather than vector and matrix expressions: the same
    // arithmetic in the same order (bit for bit), without the temporaries.
    // The products with the Jacobian are the model's `jacobian_mul`, which
    // for a generated model skips the Jacobian's structural zeros.
    let x_stage = |k: &SVector<f64, NX>, c: f64| {
        let mut y = *x;
        for j in 0..NX {
            y[j] += k[j] * c;
        }
        y
    };
    let phi_stage = |p: &SMatrix<f64, NX, NX>, c: f64| {
        let mut m = *phi;
        for j in 0..NX * NX {
            m[j] += p[j] * c;
        }
        m
    };
    let k1 = model.rhs(x, u1);
    let p1 = model.jacobian_mul(x, u1, phi);
    let x2 = x_stage(&k1, half);
    let k2 = model.rhs(&x2, u2);
    let p2 = model.jacobian_mul(&x2, u2, &phi_stage(&p1, half));
    let x3 = x_stage(&k2, half);
    let k3 = model.rhs(&x3, u2);
    let p3 = model.jacobian_mul(&x3, u2, &phi_stage(&p2, half));
    let x4 = x_stage(&k3, h);
    let k4 = model.rhs(&x4, u4);
    let p4 = model.jacobian_mul(&x4, u4, &phi_stage(&p3, h));
    for j in 0..NX {
        x[j] += (k1[j] + (k2[j] + k3[j]) * 2.0 + k4[j]) * sixth;
    }
    for j in 0..NX * NX {
        phi[j] += (p1[j] + (p2[j] + p3[j]) * 2.0 + p4[j]) * sixth;
    }
}
