//! Numerical steady-state amplitudes of any [`Model`] under a periodic
//! excitation, extracted from time histories; envelope growth rates; and
//! sweeps over the excitation frequency or amplitude that show jumps and
//! hysteresis.
//!
//! # Windows and amplitudes
//! The response is integrated window by window; a window is
//! [`SteadyOptions::window_periods`] excitation periods (default 2: the
//! sway of a 2:1 resonance responds at `w / 2`, so one window holds a
//! whole sway period). In every window each [`Probe`] (a state component,
//! or a state component minus an input, e.g. the relative bounce
//! `z_c - z0`) is sampled on a uniform grid of `N` points per period and
//! reduced to a [`WindowAmplitude`]:
//!
//! ```text
//! half peak-to-peak  (max_j x_j - min_j x_j) / 2
//! mean               1/n sum_j x_j
//! harmonic k         |2/n sum_j x_j exp(-i k 2 pi j / N)|,  k = 1 (at w), 1/2 (at w / 2)
//! ```
//!
//! (`n` samples in the window). Over a whole number of periods of every
//! harmonic present, the rectangle sums are exact for trigonometric
//! polynomials of degree below `n / 2`; the half harmonic is exact only
//! for an even number of periods per window.
//!
//! - [`StepMethod::Rk4`]: classic RK4 (see [`crate::integrate::Rk4`]); the
//!   step is shortened to `T / ceil(T / dt)` so that every period holds a
//!   whole number of steps; the samples are the step points.
//! - [`StepMethod::Dopri5`]: the adaptive Dormand-Prince 5(4)
//!   ([`crate::integrate::Dopri5`]), restarted at every window; samples by
//!   its dense output on `samples_per_period` points per period.
//!
//! # Convergence
//! The measured amplitude ([`SteadyOptions::measure`]) of a probe has
//! settled in a window when `|A_k - A_(k-1)| <= rel_tol max(A_k, A_(k-1))`,
//! or when both are at most the probe's absolute floor
//! ([`Probe::floor`]: a component that decays to zero). The response has
//! converged when every probe settles in
//! [`SteadyOptions::consecutive`] windows in a row (after
//! [`SteadyOptions::min_time`]). Reaching [`SteadyOptions::max_time`]
//! first is reported as [`Convergence::NotConverged`] with the last
//! amplitudes; so is a response that escapes (non-finite state, step size
//! collapse) or a step limit of the adaptive method.
//!
//! A relative change per window is not the remaining error: an amplitude
//! that relaxes at rate `lambda` changes by about `lambda W` times its
//! remaining error per window of length `W`, so the error at convergence
//! is about `rel_tol / (lambda W)`. Choose `rel_tol` from the slowest
//! relaxation expected (for a lightly damped sway, `lambda` is of the
//! order of its `zeta w`).
//!
//! # Growth rate
//! [`SteadyResponse::growth_rate`] fits `ln A_k = c + lambda t_k` by least
//! squares over the last windows (`t_k` the window midpoints):
//! `lambda > 0` a growing envelope (the response is above a stability
//! threshold), `lambda < 0` a decaying one. [`envelope_growth`]
//! integrates a fixed time without stopping at convergence.
//!
//! # Sweeps
//! [`steady_sweep`] visits the values of a parameter (frequency or
//! amplitude) up (ascending) and/or down (descending); within a direction
//! each point starts from the final state of the previous point, so
//! jumps and hysteresis show. Every point starts at `t = 0`; as windows
//! are whole periods, the previous final state is at a whole number of
//! periods, and the forcing phase is continuous when every excitation of
//! the family has the same phase at `t = 0` (e.g. [`crate::Harmonic`] with
//! a fixed phase). After a point that escaped, the next starts again from
//! the initial state.
//!
//! A manifold such as the car body's `theta = y = 0` is invariant: a
//! sway that has collapsed onto it never grows again, whatever the
//! forcing. With a [`Reseed`], every point whose start has all listed
//! components at most [`Reseed::below`] in magnitude (default 0: exactly
//! collapsed) gets those components set to the seed values before it is
//! integrated; the point records it ([`SweepPoint::reseeded`]). A sway
//! that has decayed but is not zero still carries its perturbation and is
//! left alone.
//!
//! Directions, and the points of [`steady_responses`], run in parallel
//! (rayon); each is sequential and results are collected by index, so
//! they are the same whatever the number of threads.

use nalgebra::SVector;
use serde::Serialize;

use super::{non_negative, AnalysisError};
use crate::error::IntegrationError;
use crate::excitation::Excitation;
use crate::integrate::{rk4_step_inplace, Dopri5, Stepper};
use crate::model::Model;

/// How the response is integrated.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum StepMethod {
    /// Classic RK4 with step `dt` (s), shortened to fit a whole number of
    /// steps in a period.
    Rk4 {
        /// Largest step (s).
        dt: f64,
    },
    /// Adaptive Dormand-Prince 5(4), sampled by dense output.
    Dopri5 {
        /// The integrator and its tolerances.
        integrator: Dopri5,
        /// Samples per excitation period (at least 4).
        samples_per_period: usize,
    },
}

impl Default for StepMethod {
    /// RK4 with 2 ms steps.
    fn default() -> Self {
        Self::Rk4 { dt: 2e-3 }
    }
}

/// Which per-window amplitude the convergence test and the growth rate use.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
#[non_exhaustive]
pub enum AmplitudeMeasure {
    /// Half the peak-to-peak value.
    #[default]
    HalfPeakToPeak,
    /// The amplitude of the harmonic at the excitation frequency.
    FirstHarmonic,
    /// The amplitude of the harmonic at half the excitation frequency.
    HalfHarmonic,
}

/// What a probe measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[non_exhaustive]
pub enum ProbeKind {
    /// State component `x[i]`.
    State(usize),
    /// `x[state] - u[input]`: a deflection relative to a prescribed input.
    Relative {
        /// State index.
        state: usize,
        /// Input index.
        input: usize,
    },
}

/// A measured quantity and its absolute amplitude floor.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Probe {
    /// What is measured.
    pub kind: ProbeKind,
    /// Amplitudes at or below this count as decayed (units of the
    /// quantity; default 0).
    pub floor: f64,
}

impl Probe {
    /// State component `index`.
    pub fn state(index: usize) -> Self {
        Self {
            kind: ProbeKind::State(index),
            floor: 0.0,
        }
    }

    /// State component `state` minus input `input`.
    pub fn relative(state: usize, input: usize) -> Self {
        Self {
            kind: ProbeKind::Relative { state, input },
            floor: 0.0,
        }
    }

    /// The state component called `name` of model `Mo`.
    ///
    /// # Errors
    /// [`AnalysisError::UnknownName`] when the model has no such state.
    pub fn named<Mo, const NQ: usize, const NX: usize, const NU: usize>(
        name: &str,
    ) -> Result<Self, AnalysisError>
    where
        Mo: Model<NQ, NX, NU>,
    {
        Ok(Self::state(state_index::<Mo, NQ, NX, NU>(name)?))
    }

    /// The state component `state` minus the input `input` of model `Mo`,
    /// by name (e.g. `"z_c"`, `"z0"`).
    ///
    /// # Errors
    /// [`AnalysisError::UnknownName`] for an unknown state or input.
    pub fn relative_named<Mo, const NQ: usize, const NX: usize, const NU: usize>(
        state: &str,
        input: &str,
    ) -> Result<Self, AnalysisError>
    where
        Mo: Model<NQ, NX, NU>,
    {
        let s = state_index::<Mo, NQ, NX, NU>(state)?;
        let i = Mo::INPUT_NAMES
            .iter()
            .position(|n| *n == input)
            .ok_or_else(|| unknown("input", input, &Mo::INPUT_NAMES))?;
        Ok(Self::relative(s, i))
    }

    /// Sets [`Self::floor`].
    #[must_use]
    pub fn with_floor(mut self, floor: f64) -> Self {
        self.floor = floor;
        self
    }

    fn value<const NX: usize, const NU: usize, E: Excitation<NU>>(
        &self,
        excitation: &E,
        t: f64,
        x: &SVector<f64, NX>,
    ) -> f64 {
        match self.kind {
            ProbeKind::State(i) => x[i],
            ProbeKind::Relative { state, input } => x[state] - excitation.sample(t).value[input],
        }
    }
}

fn unknown(kind: &'static str, name: &str, valid: &[&str]) -> AnalysisError {
    AnalysisError::UnknownName {
        kind,
        name: name.to_owned(),
        valid: valid
            .iter()
            .map(|n| format!("`{n}`"))
            .collect::<Vec<_>>()
            .join(", "),
    }
}

fn state_index<Mo, const NQ: usize, const NX: usize, const NU: usize>(
    name: &str,
) -> Result<usize, AnalysisError>
where
    Mo: Model<NQ, NX, NU>,
{
    Mo::state_index(name).ok_or_else(|| unknown("state", name, &Mo::STATE_NAMES))
}

/// Settings of the steady-state extraction.
#[derive(Debug, Clone, PartialEq)]
pub struct SteadyOptions {
    /// The integrator (default RK4, 2 ms).
    pub method: StepMethod,
    /// Excitation periods per window (default 2).
    pub window_periods: usize,
    /// The amplitude tested for convergence (default half peak-to-peak).
    pub measure: AmplitudeMeasure,
    /// Largest relative change of an amplitude between successive windows
    /// (default `1e-4`).
    pub rel_tol: f64,
    /// Windows in a row that must settle (default 3).
    pub consecutive: usize,
    /// No convergence is declared before this time from the start (s,
    /// default 0).
    pub min_time: f64,
    /// Longest integration from the start (s, default 600).
    pub max_time: f64,
}

impl Default for SteadyOptions {
    fn default() -> Self {
        Self {
            method: StepMethod::default(),
            window_periods: 2,
            measure: AmplitudeMeasure::default(),
            rel_tol: 1e-4,
            consecutive: 3,
            min_time: 0.0,
            max_time: 600.0,
        }
    }
}

impl SteadyOptions {
    /// Sets [`Self::method`].
    #[must_use]
    pub fn method(mut self, method: StepMethod) -> Self {
        self.method = method;
        self
    }

    /// RK4 with step `dt` (s).
    #[must_use]
    pub fn rk4(mut self, dt: f64) -> Self {
        self.method = StepMethod::Rk4 { dt };
        self
    }

    /// Sets [`Self::window_periods`].
    #[must_use]
    pub fn window_periods(mut self, n: usize) -> Self {
        self.window_periods = n;
        self
    }

    /// Sets [`Self::measure`].
    #[must_use]
    pub fn measure(mut self, measure: AmplitudeMeasure) -> Self {
        self.measure = measure;
        self
    }

    /// Sets [`Self::rel_tol`].
    #[must_use]
    pub fn rel_tol(mut self, tol: f64) -> Self {
        self.rel_tol = tol;
        self
    }

    /// Sets [`Self::consecutive`].
    #[must_use]
    pub fn consecutive(mut self, k: usize) -> Self {
        self.consecutive = k;
        self
    }

    /// Sets [`Self::min_time`] (s).
    #[must_use]
    pub fn min_time(mut self, t: f64) -> Self {
        self.min_time = t;
        self
    }

    /// Sets [`Self::max_time`] (s).
    #[must_use]
    pub fn max_time(mut self, t: f64) -> Self {
        self.max_time = t;
        self
    }

    fn validate(&self) -> Result<(), AnalysisError> {
        let invalid = |name, value, reason| {
            Err(AnalysisError::InvalidSetting {
                name,
                value,
                reason,
            })
        };
        match &self.method {
            StepMethod::Rk4 { dt } => {
                if !(dt.is_finite() && *dt > 0.0) {
                    return invalid("dt", *dt, "must be finite and positive (s)");
                }
            }
            StepMethod::Dopri5 {
                samples_per_period, ..
            } => {
                if *samples_per_period < 4 {
                    return invalid(
                        "samples_per_period",
                        *samples_per_period as f64,
                        "must be at least 4",
                    );
                }
            }
        }
        if self.window_periods == 0 {
            return invalid("window_periods", 0.0, "must be at least 1");
        }
        if self.consecutive == 0 {
            return invalid("consecutive", 0.0, "must be at least 1");
        }
        if !(self.rel_tol.is_finite() && self.rel_tol > 0.0) {
            return invalid("rel_tol", self.rel_tol, "must be finite and positive");
        }
        if !(self.min_time.is_finite() && self.min_time >= 0.0) {
            return invalid(
                "min_time",
                self.min_time,
                "must be finite and non-negative (s)",
            );
        }
        if !(self.max_time.is_finite() && self.max_time > 0.0) {
            return invalid("max_time", self.max_time, "must be finite and positive (s)");
        }
        Ok(())
    }
}

/// The amplitudes of one probe over one window (units of the probe).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct WindowAmplitude {
    /// Half the peak-to-peak value.
    pub half_peak_to_peak: f64,
    /// Mean value.
    pub mean: f64,
    /// Amplitude of the harmonic at the excitation frequency.
    pub first_harmonic: f64,
    /// Amplitude of the harmonic at half the excitation frequency.
    pub half_harmonic: f64,
}

impl WindowAmplitude {
    /// The amplitude chosen by `measure`.
    pub fn get(&self, measure: AmplitudeMeasure) -> f64 {
        match measure {
            AmplitudeMeasure::HalfPeakToPeak => self.half_peak_to_peak,
            AmplitudeMeasure::FirstHarmonic => self.first_harmonic,
            AmplitudeMeasure::HalfHarmonic => self.half_harmonic,
        }
    }
}

/// Why a response has not converged. Each is a result, not an error.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub enum NotConverged {
    /// [`SteadyOptions::max_time`] was reached first.
    MaxTime,
    /// The adaptive method reached its step limit in a window starting
    /// at `t` (s).
    StepLimit {
        /// Start of the window (s).
        t: f64,
    },
    /// The response escaped (non-finite state or step size collapse) in
    /// the window starting at `t` (s).
    Escaped {
        /// Start of the window (s).
        t: f64,
        /// The failure, as text.
        reason: String,
    },
}

/// Whether the amplitudes settled.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub enum Convergence {
    /// Every probe settled for the required windows in a row.
    Converged,
    /// They did not (the last amplitudes are still reported).
    NotConverged {
        /// Why.
        reason: NotConverged,
    },
}

/// The result of a steady-state extraction.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SteadyResponse<const NX: usize> {
    /// The excitation period (s).
    pub period: f64,
    /// The measure used for convergence and growth.
    pub measure: AmplitudeMeasure,
    /// Converged, or why not.
    pub status: Convergence,
    /// Amplitudes of the last complete window, one per probe (empty when
    /// no window completed).
    pub last: Vec<WindowAmplitude>,
    /// The measured amplitude of every complete window, per probe
    /// (`history[probe][window]`).
    pub history: Vec<Vec<f64>>,
    /// Start time of every complete window (s).
    pub window_start: Vec<f64>,
    /// Window length (s).
    pub window_length: f64,
    /// Time at the end (s): the end of the last complete window.
    pub t_end: f64,
    /// State at `t_end`.
    pub x_end: SVector<f64, NX>,
}

impl<const NX: usize> SteadyResponse<NX> {
    /// True when converged.
    pub fn is_converged(&self) -> bool {
        self.status == Convergence::Converged
    }

    /// The converged amplitude of `probe` (index into the probes given);
    /// `None` when not converged.
    pub fn amplitude(&self, probe: usize) -> Option<f64> {
        if self.is_converged() {
            self.last.get(probe).map(|w| w.get(self.measure))
        } else {
            None
        }
    }

    /// The slope (1/s) of `ln A` against time over the last `windows`
    /// complete windows of `probe`, by least squares; `None` with fewer
    /// than 2 windows or a non-positive amplitude among them.
    pub fn growth_rate(&self, probe: usize, windows: usize) -> Option<f64> {
        let h = self.history.get(probe)?;
        let n = windows.min(h.len());
        if n < 2 {
            return None;
        }
        let first = h.len() - n;
        let mut pts = Vec::with_capacity(n);
        for (a, start) in h.iter().zip(&self.window_start).skip(first) {
            if !(*a > 0.0 && a.is_finite()) {
                return None;
            }
            pts.push((start + 0.5 * self.window_length, a.ln()));
        }
        let nf = n as f64;
        let tm = pts.iter().map(|p| p.0).sum::<f64>() / nf;
        let ym = pts.iter().map(|p| p.1).sum::<f64>() / nf;
        let sxy: f64 = pts.iter().map(|p| (p.0 - tm) * (p.1 - ym)).sum();
        let sxx: f64 = pts.iter().map(|p| (p.0 - tm).powi(2)).sum();
        (sxx > 0.0).then(|| sxy / sxx)
    }
}

/// Running sums of one probe over a window.
#[derive(Debug, Clone, Copy)]
struct Accumulator {
    min: f64,
    max: f64,
    sum: f64,
    c1: f64,
    s1: f64,
    ch: f64,
    sh: f64,
    n: usize,
}

impl Accumulator {
    fn new() -> Self {
        Self {
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
            sum: 0.0,
            c1: 0.0,
            s1: 0.0,
            ch: 0.0,
            sh: 0.0,
            n: 0,
        }
    }

    /// Adds sample `j` of `per_period` per period.
    fn add(&mut self, v: f64, j: usize, per_period: usize) {
        self.min = self.min.min(v);
        self.max = self.max.max(v);
        self.sum += v;
        // Angles from the sample index: exact phases, no drift with t.
        let theta = 2.0 * std::f64::consts::PI * (j % (2 * per_period)) as f64 / per_period as f64;
        let (s, c) = theta.sin_cos();
        let (sh, ch) = (0.5 * theta).sin_cos();
        self.c1 += v * c;
        self.s1 += v * s;
        self.ch += v * ch;
        self.sh += v * sh;
        self.n += 1;
    }

    fn finish(&self) -> WindowAmplitude {
        let n = self.n.max(1) as f64;
        WindowAmplitude {
            half_peak_to_peak: 0.5 * (self.max - self.min),
            mean: self.sum / n,
            first_harmonic: 2.0 / n * self.c1.hypot(self.s1),
            half_harmonic: 2.0 / n * self.ch.hypot(self.sh),
        }
    }
}

/// A periodic excitation with its period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeriodicForcing<E> {
    /// The excitation.
    pub excitation: E,
    /// Its period (s).
    pub period: f64,
}

impl<E> PeriodicForcing<E> {
    /// An excitation of period `period` (s).
    pub fn new(excitation: E, period: f64) -> Self {
        Self { excitation, period }
    }
}

fn check_probes<const NX: usize, const NU: usize>(probes: &[Probe]) -> Result<(), AnalysisError> {
    if probes.is_empty() {
        return Err(AnalysisError::InvalidSetting {
            name: "probes",
            value: 0.0,
            reason: "at least one probe is needed",
        });
    }
    for p in probes {
        let (state, input) = match p.kind {
            ProbeKind::State(i) => (i, None),
            ProbeKind::Relative { state, input } => (state, Some(input)),
        };
        if state >= NX {
            return Err(AnalysisError::InvalidSetting {
                name: "probe.state",
                value: state as f64,
                reason: "state index out of range",
            });
        }
        if input.is_some_and(|i| i >= NU) {
            return Err(AnalysisError::InvalidSetting {
                name: "probe.input",
                value: input.unwrap_or(0) as f64,
                reason: "input index out of range",
            });
        }
        non_negative("probe.floor", p.floor)?;
    }
    Ok(())
}

/// One window from `(t, x)`: its amplitudes and final state, or why it
/// could not be completed.
enum WindowEnd<const NX: usize> {
    Done(SVector<f64, NX>),
    StepLimit,
    Escaped(String),
}

#[allow(clippy::too_many_arguments)]
fn integrate_window<Mo, E, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    excitation: &E,
    method: &StepMethod,
    period: f64,
    periods: usize,
    t: f64,
    x: &SVector<f64, NX>,
    probes: &[Probe],
    acc: &mut [Accumulator],
) -> Result<WindowEnd<NX>, AnalysisError>
where
    Mo: Model<NQ, NX, NU>,
    E: Excitation<NU>,
{
    for a in acc.iter_mut() {
        *a = Accumulator::new();
    }
    match method {
        StepMethod::Rk4 { dt } => {
            let per_period = steps_per_period(period, *dt)?;
            let h = period / per_period as f64;
            let n = per_period * periods;
            let mut y = *x;
            for j in 0..n {
                let tj = t + j as f64 * h;
                for (p, a) in probes.iter().zip(acc.iter_mut()) {
                    a.add(p.value(excitation, tj, &y), j, per_period);
                }
                rk4_step_inplace(model, excitation, tj, &mut y, h);
                if let Some(i) = y.iter().position(|v| !v.is_finite()) {
                    return Ok(WindowEnd::Escaped(
                        IntegrationError::NonFinite {
                            t: tj + h,
                            component: Mo::STATE_NAMES[i],
                        }
                        .to_string(),
                    ));
                }
            }
            Ok(WindowEnd::Done(y))
        }
        StepMethod::Dopri5 {
            integrator,
            samples_per_period,
        } => {
            let per_period = *samples_per_period;
            let n = per_period * periods;
            let dts = period / per_period as f64;
            let t_end = t + period * periods as f64;
            let mut next = 0;
            let result = integrator.integrate_observe(model, excitation, t, *x, t_end, |s| {
                while next < n && t + next as f64 * dts <= s.t_end() {
                    let tj = t + next as f64 * dts;
                    let y = s.at(tj);
                    for (p, a) in probes.iter().zip(acc.iter_mut()) {
                        a.add(p.value(excitation, tj, &y), next, per_period);
                    }
                    next += 1;
                }
            });
            match result {
                Ok(end) => Ok(WindowEnd::Done(end.x)),
                Err(IntegrationError::StepLimit { .. }) => Ok(WindowEnd::StepLimit),
                Err(
                    e @ (IntegrationError::NonFinite { .. }
                    | IntegrationError::StepSizeTooSmall { .. }),
                ) => Ok(WindowEnd::Escaped(e.to_string())),
                Err(e) => Err(e.into()),
            }
        }
    }
}

/// One window from `(t, x)` with a generic stepper, sampled at
/// `samples_per_period` points per period: the stepper steps to each
/// sample time in turn (its controller kept across the window).
#[allow(clippy::too_many_arguments)]
fn integrate_window_with<Mo, E, S, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    excitation: &E,
    stepper: &S,
    samples_per_period: usize,
    period: f64,
    periods: usize,
    t: f64,
    x: &SVector<f64, NX>,
    probes: &[Probe],
    acc: &mut [Accumulator],
) -> Result<WindowEnd<NX>, AnalysisError>
where
    Mo: Model<NQ, NX, NU>,
    E: Excitation<NU>,
    S: Stepper<NX>,
{
    for a in acc.iter_mut() {
        *a = Accumulator::new();
    }
    let n = samples_per_period * periods;
    let dts = period / samples_per_period as f64;
    let mut work = stepper.work();
    let (mut tj, mut y) = (t, *x);
    for j in 0..n {
        for (p, a) in probes.iter().zip(acc.iter_mut()) {
            a.add(p.value(excitation, tj, &y), j, samples_per_period);
        }
        // Sample times from the index: no drift; the last is the window end.
        let next = if j + 1 == n {
            t + period * periods as f64
        } else {
            t + (j + 1) as f64 * dts
        };
        match stepper.advance_inplace(model, excitation, &mut tj, &mut y, next, &mut work) {
            Ok(()) => {}
            Err(IntegrationError::StepLimit { .. }) => return Ok(WindowEnd::StepLimit),
            Err(
                e
                @ (IntegrationError::NonFinite { .. } | IntegrationError::StepSizeTooSmall { .. }),
            ) => return Ok(WindowEnd::Escaped(e.to_string())),
            Err(e) => return Err(e.into()),
        }
    }
    Ok(WindowEnd::Done(y))
}

fn steps_per_period(period: f64, dt: f64) -> Result<usize, AnalysisError> {
    let n = (period / dt - 1e-9).ceil();
    if !(1.0..1e12).contains(&n) {
        return Err(AnalysisError::InvalidSetting {
            name: "dt",
            value: dt,
            reason: "gives no usable number of steps per period",
        });
    }
    Ok(n as usize)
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

/// One window from `(start, x)` into the probes' accumulators.
type Window<'a, const NX: usize> = dyn FnMut(f64, &SVector<f64, NX>, &mut [Accumulator]) -> Result<WindowEnd<NX>, AnalysisError>
    + 'a;

#[allow(clippy::too_many_arguments)]
fn run<Mo, E, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    forcing: &PeriodicForcing<E>,
    t0: f64,
    x0: &SVector<f64, NX>,
    probes: &[Probe],
    options: &SteadyOptions,
    stop_on_convergence: bool,
) -> Result<SteadyResponse<NX>, AnalysisError>
where
    Mo: Model<NQ, NX, NU>,
    E: Excitation<NU>,
{
    let period = forcing.period;
    let mut window = |start: f64, x: &SVector<f64, NX>, acc: &mut [Accumulator]| {
        integrate_window(
            model,
            &forcing.excitation,
            &options.method,
            period,
            options.window_periods,
            start,
            x,
            probes,
            acc,
        )
    };
    run_windows(
        forcing,
        t0,
        x0,
        probes,
        options,
        stop_on_convergence,
        &mut window,
    )
}

#[allow(clippy::too_many_arguments)]
fn run_windows<E, const NX: usize, const NU: usize>(
    forcing: &PeriodicForcing<E>,
    t0: f64,
    x0: &SVector<f64, NX>,
    probes: &[Probe],
    options: &SteadyOptions,
    stop_on_convergence: bool,
    integrate: &mut Window<'_, NX>,
) -> Result<SteadyResponse<NX>, AnalysisError>
where
    E: Excitation<NU>,
{
    options.validate()?;
    check_period(forcing.period)?;
    check_probes::<NX, NU>(probes)?;
    if !t0.is_finite() {
        return Err(AnalysisError::InvalidSetting {
            name: "t0",
            value: t0,
            reason: "must be finite (s)",
        });
    }
    if x0.iter().any(|v| !v.is_finite()) {
        return Err(AnalysisError::NonFinite {
            context: "initial state",
        });
    }
    let period = forcing.period;
    let window = period * options.window_periods as f64;
    let mut acc = vec![Accumulator::new(); probes.len()];
    let mut response = SteadyResponse {
        period,
        measure: options.measure,
        status: Convergence::NotConverged {
            reason: NotConverged::MaxTime,
        },
        last: Vec::new(),
        history: vec![Vec::new(); probes.len()],
        window_start: Vec::new(),
        window_length: window,
        t_end: t0,
        x_end: *x0,
    };
    let mut streak = 0;
    let mut k: usize = 0;
    loop {
        // Window start times from the index: no drift.
        let start = t0 + k as f64 * window;
        if start - t0 + window > options.max_time * (1.0 + 1e-12) {
            return Ok(response);
        }
        let end = integrate(start, &response.x_end, &mut acc)?;
        let x = match end {
            WindowEnd::Done(x) => x,
            WindowEnd::StepLimit => {
                response.status = Convergence::NotConverged {
                    reason: NotConverged::StepLimit { t: start },
                };
                return Ok(response);
            }
            WindowEnd::Escaped(reason) => {
                response.status = Convergence::NotConverged {
                    reason: NotConverged::Escaped { t: start, reason },
                };
                return Ok(response);
            }
        };
        let amps: Vec<WindowAmplitude> = acc.iter().map(Accumulator::finish).collect();
        let settled = k > 0
            && probes.iter().enumerate().all(|(i, p)| {
                let a = amps[i].get(options.measure);
                let b = response.history[i][k - 1];
                (a <= p.floor && b <= p.floor) || (a - b).abs() <= options.rel_tol * a.max(b)
            });
        for (i, a) in amps.iter().enumerate() {
            response.history[i].push(a.get(options.measure));
        }
        response.window_start.push(start);
        response.last = amps;
        response.x_end = x;
        response.t_end = start + window;
        k += 1;
        let counted = settled && response.t_end - t0 >= options.min_time;
        streak = if counted { streak + 1 } else { 0 };
        // Without stopping, the status says whether the last windows settled.
        response.status = if streak >= options.consecutive {
            Convergence::Converged
        } else {
            Convergence::NotConverged {
                reason: NotConverged::MaxTime,
            }
        };
        if stop_on_convergence && streak >= options.consecutive {
            return Ok(response);
        }
    }
}

/// Integrates `model` under `forcing` from `x0` at `t0` (s) window by
/// window until the amplitudes of `probes` settle (module docs), or
/// [`SteadyOptions::max_time`] passes.
///
/// # Errors
/// [`AnalysisError::InvalidSetting`] for invalid options, period, `t0`
/// or probes (empty, index out of range, negative floor);
/// [`AnalysisError::NonFinite`] for a non-finite `x0`;
/// [`AnalysisError::Integration`] for an invalid integrator setting. An
/// escaping response is [`NotConverged::Escaped`], not an error.
pub fn steady_response<Mo, E, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    forcing: &PeriodicForcing<E>,
    t0: f64,
    x0: &SVector<f64, NX>,
    probes: &[Probe],
    options: &SteadyOptions,
) -> Result<SteadyResponse<NX>, AnalysisError>
where
    Mo: Model<NQ, NX, NU>,
    E: Excitation<NU>,
{
    run(model, forcing, t0, x0, probes, options, true)
}

/// [`steady_response`] with any [`Stepper`] in place of
/// [`SteadyOptions::method`] (e.g. [`crate::integrate::Rodas4`] for a
/// stiff model): the probes are sampled at `samples_per_period` points
/// per period (at least 4), the stepper landing on each.
///
/// # Errors
/// Those of [`steady_response`]; [`AnalysisError::InvalidSetting`] for
/// fewer than 4 samples per period, [`AnalysisError::Integration`] for an
/// invalid stepper setting. The stepper's step limit is
/// [`NotConverged::StepLimit`].
#[allow(clippy::too_many_arguments)]
pub fn steady_response_with<Mo, E, S, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    forcing: &PeriodicForcing<E>,
    t0: f64,
    x0: &SVector<f64, NX>,
    probes: &[Probe],
    options: &SteadyOptions,
    stepper: &S,
    samples_per_period: usize,
) -> Result<SteadyResponse<NX>, AnalysisError>
where
    Mo: Model<NQ, NX, NU>,
    E: Excitation<NU>,
    S: Stepper<NX>,
{
    run_with(
        model,
        forcing,
        t0,
        x0,
        probes,
        options,
        true,
        stepper,
        samples_per_period,
    )
}

#[allow(clippy::too_many_arguments)]
fn run_with<Mo, E, S, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    forcing: &PeriodicForcing<E>,
    t0: f64,
    x0: &SVector<f64, NX>,
    probes: &[Probe],
    options: &SteadyOptions,
    stop_on_convergence: bool,
    stepper: &S,
    samples_per_period: usize,
) -> Result<SteadyResponse<NX>, AnalysisError>
where
    Mo: Model<NQ, NX, NU>,
    E: Excitation<NU>,
    S: Stepper<NX>,
{
    if samples_per_period < 4 {
        return Err(AnalysisError::InvalidSetting {
            name: "samples_per_period",
            value: samples_per_period as f64,
            reason: "must be at least 4",
        });
    }
    stepper.validate()?;
    let period = forcing.period;
    let mut window = |start: f64, x: &SVector<f64, NX>, acc: &mut [Accumulator]| {
        integrate_window_with(
            model,
            &forcing.excitation,
            stepper,
            samples_per_period,
            period,
            options.window_periods,
            start,
            x,
            probes,
            acc,
        )
    };
    run_windows(
        forcing,
        t0,
        x0,
        probes,
        options,
        stop_on_convergence,
        &mut window,
    )
}

/// [`steady_response`] from each of `starts`, in parallel (rayon); the
/// results in the order of `starts`.
///
/// # Errors
/// Those of [`steady_response`], the first in the order of `starts`.
pub fn steady_responses<Mo, E, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    forcing: &PeriodicForcing<E>,
    starts: &[SVector<f64, NX>],
    probes: &[Probe],
    options: &SteadyOptions,
) -> Result<Vec<SteadyResponse<NX>>, AnalysisError>
where
    Mo: Model<NQ, NX, NU>,
    E: Excitation<NU>,
{
    crate::parallel::try_map_slice(starts, |x0| {
        steady_response(model, forcing, 0.0, x0, probes, options)
    })
}

/// The envelope growth of one probe over a fixed time.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EnvelopeGrowth<const NX: usize> {
    /// Least-squares slope of `ln A` over the fitted windows (1/s);
    /// `None` when it cannot be fitted (fewer than 2 windows, a zero
    /// amplitude, or an escape before).
    pub rate: Option<f64>,
    /// Windows fitted.
    pub fitted_windows: usize,
    /// The full response (its status says whether the amplitudes also
    /// settled).
    pub response: SteadyResponse<NX>,
}

/// Integrates `duration` (s) from `x0` without stopping at convergence
/// and fits the growth rate of probe `probe`'s envelope over the last
/// `fit_windows` windows (module docs). `options.max_time` is replaced
/// by `duration`.
///
/// # Errors
/// Those of [`steady_response`]; [`AnalysisError::InvalidSetting`] for a
/// probe index out of range.
#[allow(clippy::too_many_arguments)]
pub fn envelope_growth<Mo, E, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    forcing: &PeriodicForcing<E>,
    x0: &SVector<f64, NX>,
    probes: &[Probe],
    probe: usize,
    duration: f64,
    fit_windows: usize,
    options: &SteadyOptions,
) -> Result<EnvelopeGrowth<NX>, AnalysisError>
where
    Mo: Model<NQ, NX, NU>,
    E: Excitation<NU>,
{
    if probe >= probes.len() {
        return Err(AnalysisError::InvalidSetting {
            name: "probe",
            value: probe as f64,
            reason: "probe index out of range",
        });
    }
    let options = options.clone().max_time(duration);
    let response = run(model, forcing, 0.0, x0, probes, &options, false)?;
    let fitted = fit_windows.min(response.window_start.len());
    Ok(EnvelopeGrowth {
        rate: response.growth_rate(probe, fit_windows),
        fitted_windows: fitted,
        response,
    })
}

/// [`envelope_growth`] with any [`Stepper`], sampled as in
/// [`steady_response_with`].
///
/// # Errors
/// Those of [`envelope_growth`] and [`steady_response_with`].
#[allow(clippy::too_many_arguments)]
pub fn envelope_growth_with<Mo, E, S, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    forcing: &PeriodicForcing<E>,
    x0: &SVector<f64, NX>,
    probes: &[Probe],
    probe: usize,
    duration: f64,
    fit_windows: usize,
    options: &SteadyOptions,
    stepper: &S,
    samples_per_period: usize,
) -> Result<EnvelopeGrowth<NX>, AnalysisError>
where
    Mo: Model<NQ, NX, NU>,
    E: Excitation<NU>,
    S: Stepper<NX>,
{
    if probe >= probes.len() {
        return Err(AnalysisError::InvalidSetting {
            name: "probe",
            value: probe as f64,
            reason: "probe index out of range",
        });
    }
    let options = options.clone().max_time(duration);
    let response = run_with(
        model,
        forcing,
        0.0,
        x0,
        probes,
        &options,
        false,
        stepper,
        samples_per_period,
    )?;
    let fitted = fit_windows.min(response.window_start.len());
    Ok(EnvelopeGrowth {
        rate: response.growth_rate(probe, fit_windows),
        fitted_windows: fitted,
        response,
    })
}

/// Direction of a sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum SweepDirection {
    /// Ascending values.
    Up,
    /// Descending values.
    Down,
}

/// Re-seeding of a collapsed invariant manifold (module docs).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Reseed {
    /// `(state index, seed value)` of every component of the manifold's
    /// complement (for the car body: `y_c`, `theta_c` and their rates).
    pub components: Vec<(usize, f64)>,
    /// A start is re-seeded when every listed component is at most this
    /// in magnitude (default 0: exactly collapsed).
    pub below: f64,
}

impl Reseed {
    /// Re-seeds the listed components with their values when all are
    /// exactly zero.
    pub fn new(components: Vec<(usize, f64)>) -> Self {
        Self {
            components,
            below: 0.0,
        }
    }

    /// Sets [`Self::below`].
    #[must_use]
    pub fn below(mut self, level: f64) -> Self {
        self.below = level;
        self
    }

    fn apply<const NX: usize>(&self, x: &mut SVector<f64, NX>) -> bool {
        let collapsed = self
            .components
            .iter()
            .all(|(i, _)| x.get(*i).is_some_and(|v| v.abs() <= self.below));
        if collapsed {
            for (i, v) in &self.components {
                if let Some(slot) = x.get_mut(*i) {
                    *slot = *v;
                }
            }
        }
        collapsed
    }

    fn validate<const NX: usize>(&self) -> Result<(), AnalysisError> {
        if self.components.is_empty() {
            return Err(AnalysisError::InvalidSetting {
                name: "reseed.components",
                value: 0.0,
                reason: "at least one component is needed",
            });
        }
        for (i, v) in &self.components {
            if *i >= NX {
                return Err(AnalysisError::InvalidSetting {
                    name: "reseed.component",
                    value: *i as f64,
                    reason: "state index out of range",
                });
            }
            if !v.is_finite() {
                return Err(AnalysisError::InvalidSetting {
                    name: "reseed.value",
                    value: *v,
                    reason: "must be finite",
                });
            }
        }
        non_negative("reseed.below", self.below)?;
        Ok(())
    }
}

/// One point of a sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepPoint<const NX: usize> {
    /// The swept parameter's value.
    pub value: f64,
    /// True when the start was re-seeded ([`Reseed`]).
    pub reseeded: bool,
    /// The steady-state extraction at this value.
    pub response: SteadyResponse<NX>,
}

/// The points of one sweep direction, in the order visited.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepBranch<const NX: usize> {
    /// The direction.
    pub direction: SweepDirection,
    /// Points in the order visited.
    pub points: Vec<SweepPoint<NX>>,
}

/// Sweeps `values` of a parameter in each of `directions` (module docs):
/// `family(v)` builds the forcing at value `v` (a frequency, an
/// amplitude, ...). Each direction starts from `x0`; directions run in
/// parallel, the points of a direction in sequence.
///
/// # Errors
/// [`AnalysisError::InvalidSetting`] for a non-finite value or an invalid
/// [`Reseed`]; those of [`steady_response`], the first direction's first.
#[allow(clippy::too_many_arguments)]
pub fn steady_sweep<Mo, E, F, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    values: &[f64],
    family: F,
    x0: &SVector<f64, NX>,
    probes: &[Probe],
    options: &SteadyOptions,
    directions: &[SweepDirection],
    reseed: Option<&Reseed>,
) -> Result<Vec<SweepBranch<NX>>, AnalysisError>
where
    Mo: Model<NQ, NX, NU>,
    E: Excitation<NU>,
    F: Fn(f64) -> PeriodicForcing<E> + Sync,
{
    for &v in values {
        if !v.is_finite() {
            return Err(AnalysisError::InvalidSetting {
                name: "value",
                value: v,
                reason: "sweep values must be finite",
            });
        }
    }
    if let Some(r) = reseed {
        r.validate::<NX>()?;
    }
    let mut ascending = values.to_vec();
    ascending.sort_by(f64::total_cmp);
    crate::parallel::try_map_slice(directions, |&direction| {
        let order: Vec<f64> = match direction {
            SweepDirection::Up => ascending.clone(),
            SweepDirection::Down => ascending.iter().rev().copied().collect(),
        };
        let mut x = *x0;
        let mut points = Vec::with_capacity(order.len());
        for v in order {
            let reseeded = reseed.is_some_and(|r| r.apply(&mut x));
            let forcing = family(v);
            let response = steady_response(model, &forcing, 0.0, &x, probes, options)?;
            x = match &response.status {
                Convergence::NotConverged {
                    reason: NotConverged::Escaped { .. },
                } => *x0,
                _ => response.x_end,
            };
            points.push(SweepPoint {
                value: v,
                reseeded,
                response,
            });
        }
        Ok(SweepBranch { direction, points })
    })
}

#[cfg(test)]
mod tests {
    use std::f64::consts::PI;

    use super::*;
    use crate::analysis::test_models::{Chain2, Mathieu};
    use crate::excitation::Harmonic;

    fn ok<T>(r: Result<T, AnalysisError>) -> T {
        match r {
            Ok(v) => v,
            Err(e) => panic!("{e}"),
        }
    }

    /// A damped Mathieu oscillator below and above its principal tongue:
    /// the envelope decays or grows at the rate `ln |mu|max / T` of its
    /// largest Floquet multiplier (about `-zeta w0 + eps w0 / 4` at
    /// `w = 2 w0`). The fit starts after 60 s, when the other exponent's
    /// share has fallen below `exp(-2 q 60 s)`, a few per cent.
    #[test]
    fn envelope_growth_matches_the_floquet_exponent() {
        let (w0, zeta) = (2.0 * PI, 0.01);
        let model = Mathieu { w0, zeta };
        let omega = 2.0 * w0;
        let period = 2.0 * PI / omega;
        let probes = [Probe::state(0)];
        let options = SteadyOptions::default().rk4(period / 64.0);
        for eps in [0.02, 0.08] {
            let forcing = PeriodicForcing::new(
                Harmonic {
                    amplitude: eps,
                    omega,
                    phase: 0.0,
                },
                period,
            );
            let g = ok(envelope_growth(
                &model,
                &forcing,
                &SVector::from([1e-3, 0.0]),
                &probes,
                0,
                100.0,
                40,
                &options,
            ));
            let fl = ok(crate::analysis::floquet(
                &model,
                &forcing.excitation,
                period,
                &SVector::zeros(),
                &crate::analysis::FloquetOptions::default(),
            ));
            let rate = g.rate.unwrap_or(f64::NAN);
            let first_order = -zeta * w0 + eps * w0 / 4.0;
            println!(
                "mathieu eps = {eps}: envelope growth {rate:.5} 1/s, floquet {:.5}, \
                 first order {first_order:.5}",
                fl.growth_rate
            );
            assert!((rate - fl.growth_rate).abs() < 2e-3, "{rate}");
        }
    }

    /// A linear oscillator driven at its base: the steady amplitude is the
    /// transmissibility times the input; harmonic and peak measures agree.
    #[test]
    fn linear_response_converges_to_the_harmonic_solution() {
        let model = crate::analysis::test_models::ThreeDof::paper();
        let f_hz = 1.3;
        let forcing = PeriodicForcing::new(Harmonic::from_hz(0.01, f_hz), 1.0 / f_hz);
        let probes = [Probe::state(0), Probe::relative(0, 0)];
        let r = ok(steady_response(
            &model,
            &forcing,
            0.0,
            &SVector::zeros(),
            &probes,
            &SteadyOptions::default().rel_tol(1e-7).max_time(200.0),
        ));
        assert!(r.is_converged(), "{:?}", r.status);
        let w = 2.0 * PI * f_hz;
        let num = nalgebra::Complex::new(4.0 * model.kz, 4.0 * model.cz * w);
        let den = nalgebra::Complex::new(4.0 * model.kz - model.mc * w * w, 4.0 * model.cz * w);
        let abs_amp = (num / den).norm() * 0.01;
        let rel_amp = (num / den - 1.0).norm() * 0.01;
        let a = r.amplitude(0).unwrap_or(f64::NAN);
        let b = r.amplitude(1).unwrap_or(f64::NAN);
        println!("transmissibility: {a:.8} vs {abs_amp:.8}; relative {b:.8} vs {rel_amp:.8}");
        // Peaks sampled every h miss the crest by up to (w h)^2 / 8.
        let sampling = (w * 2e-3).powi(2) / 8.0;
        assert!((a - abs_amp).abs() < (sampling + 1e-6) * abs_amp);
        assert!((b - rel_amp).abs() < (sampling + 1e-6) * rel_amp);
        assert!((r.last[0].first_harmonic - abs_amp).abs() < 1e-6 * abs_amp);
        assert!(r.last[0].half_harmonic < 1e-6 * abs_amp);
        // Dopri5 gives the same.
        let dp = SteadyOptions::default()
            .rel_tol(1e-7)
            .max_time(200.0)
            .measure(AmplitudeMeasure::FirstHarmonic)
            .method(StepMethod::Dopri5 {
                integrator: Dopri5::default().with_rtol(1e-9).with_atol(1e-12),
                samples_per_period: 128,
            });
        let r2 = ok(steady_response(
            &model,
            &forcing,
            0.0,
            &SVector::zeros(),
            &probes,
            &dp,
        ));
        assert!(r2.is_converged());
        let a2 = r2.amplitude(0).unwrap_or(f64::NAN);
        assert!((a2 - abs_amp).abs() < 1e-6 * abs_amp, "{a2} vs {abs_amp}");
        // So does every generic stepper, RODAS4 included, sampled on the
        // same 128 points a period (the first harmonic of the samples is
        // exact for the harmonic solution; the tolerances leave 1e-6).
        let first = dp.clone();
        let tol = crate::integrate::Tolerances::new(1e-9, 1e-12);
        let with = |r: Result<SteadyResponse<6>, AnalysisError>| {
            let r = ok(r);
            assert!(r.is_converged(), "{:?}", r.status);
            r.amplitude(0).unwrap_or(f64::NAN)
        };
        let x0 = SVector::zeros();
        let a_rk4 = with(steady_response_with(
            &model,
            &forcing,
            0.0,
            &x0,
            &probes,
            &first,
            &crate::integrate::Rk4::new(1.0 / f_hz / 512.0),
            128,
        ));
        let a_dopri = with(steady_response_with(
            &model,
            &forcing,
            0.0,
            &x0,
            &probes,
            &first,
            &Dopri5::new(tol),
            128,
        ));
        let a_rodas = with(steady_response_with(
            &model,
            &forcing,
            0.0,
            &x0,
            &probes,
            &first,
            &crate::integrate::Rodas4::new(tol),
            128,
        ));
        println!("generic steppers: rk4 {a_rk4:.10}, dopri5 {a_dopri:.10}, rodas4 {a_rodas:.10}");
        for a in [a_rk4, a_dopri, a_rodas] {
            assert!((a - abs_amp).abs() < 1e-6 * abs_amp, "{a} vs {abs_amp}");
        }
    }

    #[test]
    fn the_step_limit_of_a_generic_stepper_is_not_converged() {
        let model = crate::analysis::test_models::ThreeDof::paper();
        let forcing = PeriodicForcing::new(Harmonic::from_hz(0.01, 1.3), 1.0 / 1.3);
        let r = ok(steady_response_with(
            &model,
            &forcing,
            0.0,
            &SVector::zeros(),
            &[Probe::state(0)],
            &SteadyOptions::default(),
            &crate::integrate::Rodas4::default().with_max_steps(20),
            16,
        ));
        assert!(
            matches!(
                r.status,
                Convergence::NotConverged {
                    reason: NotConverged::StepLimit { t: 0.0 }
                }
            ),
            "{:?}",
            r.status
        );
    }

    #[test]
    fn unconverged_and_escaped_are_reported() {
        // Undamped Mathieu inside the tongue: grows for ever.
        let model = Mathieu {
            w0: 2.0 * PI,
            zeta: 0.0,
        };
        let omega = 4.0 * PI;
        let forcing = PeriodicForcing::new(
            Harmonic {
                amplitude: 0.5,
                omega,
                phase: 0.0,
            },
            0.5,
        );
        let probes = [Probe::state(0)];
        let r = ok(steady_response(
            &model,
            &forcing,
            0.0,
            &SVector::from([1e-3, 0.0]),
            &probes,
            &SteadyOptions::default().max_time(10.0).rk4(0.01),
        ));
        assert_eq!(
            r.status,
            Convergence::NotConverged {
                reason: NotConverged::MaxTime
            }
        );
        assert_eq!(r.amplitude(0), None);
        assert!(r.last[0].half_peak_to_peak > 1e-3);
        assert!(r.growth_rate(0, 5).is_some_and(|g| g > 0.0));
        let r = ok(steady_response(
            &model,
            &forcing,
            0.0,
            &SVector::from([1e-3, 0.0]),
            &probes,
            &SteadyOptions::default().max_time(2000.0).rk4(0.01),
        ));
        assert!(
            matches!(
                r.status,
                Convergence::NotConverged {
                    reason: NotConverged::Escaped { .. }
                }
            ),
            "{:?}",
            r.status
        );
        assert!(r.x_end.iter().all(|v| v.is_finite()));
    }

    #[test]
    fn invalid_settings_are_errors() {
        let model = Chain2::default();
        let forcing = PeriodicForcing::new(crate::excitation::Rest, 1.0);
        let x0 = SVector::from([0.0, 0.0, 1.0, 0.0]);
        let run = |probes: &[Probe], o: &SteadyOptions| {
            steady_response(&model, &forcing, 0.0, &x0, probes, o)
        };
        let d = SteadyOptions::default();
        assert!(run(&[], &d).is_err());
        assert!(run(&[Probe::state(4)], &d).is_err());
        assert!(run(&[Probe::relative(0, 0)], &d).is_err());
        assert!(run(&[Probe::state(0).with_floor(-1.0)], &d).is_err());
        assert!(run(&[Probe::state(0)], &d.clone().rk4(0.0)).is_err());
        assert!(run(&[Probe::state(0)], &d.clone().window_periods(0)).is_err());
        assert!(run(&[Probe::state(0)], &d.clone().rel_tol(f64::NAN)).is_err());
        match Probe::named::<Chain2, 2, 4, 0>("x_3") {
            Err(AnalysisError::UnknownName { kind, name, valid }) => {
                assert_eq!((kind, name.as_str()), ("state", "x_3"));
                assert_eq!(valid, "`x_1`, `x_2`, `x_1_dot`, `x_2_dot`");
            }
            other => panic!("{other:?}"),
        }
        // A free decay converges onto the floor.
        let damped = Chain2 {
            c1: 20.0,
            c2: 5.0,
            ..Chain2::default()
        };
        let r = ok(steady_response(
            &damped,
            &forcing,
            0.0,
            &x0,
            &[
                Probe::state(0).with_floor(1e-9),
                Probe::state(1).with_floor(1e-9),
            ],
            &SteadyOptions::default().max_time(100.0),
        ));
        assert!(r.is_converged(), "{:?}", r.status);
        assert!(r.last[0].half_peak_to_peak <= 1e-9);
    }

    #[test]
    fn sweeps_are_deterministic_and_reseed_only_collapsed_starts() {
        let (w0, zeta) = (2.0 * PI, 0.01);
        let model = Mathieu { w0, zeta };
        let family = |eps: f64| {
            PeriodicForcing::new(
                Harmonic {
                    amplitude: eps,
                    omega: 2.0 * w0,
                    phase: 0.0,
                },
                0.5,
            )
        };
        let probes = [Probe::state(0).with_floor(1e-8)];
        let options = SteadyOptions::default().max_time(20.0).rk4(0.005);
        let reseed = Reseed::new(vec![(0, 1e-6)]);
        let values = [0.01, 0.02, 0.03];
        let run = |threads: usize| {
            let pool = match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
                Ok(p) => p,
                Err(e) => panic!("{e}"),
            };
            ok(pool.install(|| {
                steady_sweep(
                    &model,
                    &values,
                    family,
                    &SVector::zeros(),
                    &probes,
                    &options,
                    &[SweepDirection::Up, SweepDirection::Down],
                    Some(&reseed),
                )
            }))
        };
        let one = run(1);
        let two = run(2);
        assert_eq!(one, two);
        assert_eq!(one[0].direction, SweepDirection::Up);
        let up: Vec<f64> = one[0].points.iter().map(|p| p.value).collect();
        assert_eq!(up, vec![0.01, 0.02, 0.03]);
        let down: Vec<f64> = one[1].points.iter().map(|p| p.value).collect();
        assert_eq!(down, vec![0.03, 0.02, 0.01]);
        // The first point of each direction starts exactly on x = 0.
        assert!(one[0].points[0].reseeded && one[1].points[0].reseeded);
        // Later points start from a decayed but non-zero state.
        assert!(!one[0].points[1].reseeded);
    }
}
