//! Dynamic stiffness under an imposed harmonic displacement, and the
//! frequency and amplitude sweeps of the paper's Figs. 2-3.

use std::f64::consts::PI;

use rayon::prelude::*;

use super::{AirSpring, AirSpringError};
use crate::error::IntegrationError;
use crate::excitation::{Excitation, Harmonic};
use crate::integrate::{Rodas4, Stats};
use crate::model::Model;

/// Settings of a dynamic stiffness computation.
///
/// ```
/// use model_core::airspring::StiffnessOptions;
/// let opts = StiffnessOptions::default().with_tolerance(1e-3).with_max_periods(50);
/// assert_eq!(opts.max_periods, 50);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StiffnessOptions {
    /// Force samples per period for the Fourier projection (the integrator
    /// lands on each). Default 64: the periodic rectangle rule is exact for
    /// harmonics below 63.
    pub samples_per_period: usize,
    /// Periods always run before convergence is judged. Default 2.
    pub min_periods: usize,
    /// Largest number of periods; the result is then marked not
    /// converged. Default 400.
    pub max_periods: usize,
    /// Relative tolerance on the first-harmonic stiffness between
    /// successive periods and on the extrapolated remaining change (see
    /// [`dynamic_stiffness`]). Default `1e-4`.
    pub tolerance: f64,
    /// The stiff integrator. Default RODAS4 with `rtol = 1e-8`,
    /// `atol = 1e-10` (kg and K) and 10^7 step attempts.
    pub integrator: Rodas4,
}

impl Default for StiffnessOptions {
    fn default() -> Self {
        Self {
            samples_per_period: 64,
            min_periods: 2,
            max_periods: 400,
            tolerance: 1e-4,
            integrator: Rodas4::default()
                .with_rtol(1e-8)
                .with_atol(1e-10)
                .with_max_steps(10_000_000),
        }
    }
}

impl StiffnessOptions {
    /// Sets the samples per period.
    #[must_use]
    pub fn with_samples_per_period(mut self, n: usize) -> Self {
        self.samples_per_period = n;
        self
    }

    /// Sets the minimum number of periods.
    #[must_use]
    pub fn with_min_periods(mut self, n: usize) -> Self {
        self.min_periods = n;
        self
    }

    /// Sets the maximum number of periods.
    #[must_use]
    pub fn with_max_periods(mut self, n: usize) -> Self {
        self.max_periods = n;
        self
    }

    /// Sets the convergence tolerance (relative).
    #[must_use]
    pub fn with_tolerance(mut self, tol: f64) -> Self {
        self.tolerance = tol;
        self
    }

    /// Sets the integrator.
    #[must_use]
    pub fn with_integrator(mut self, integrator: Rodas4) -> Self {
        self.integrator = integrator;
        self
    }
}

/// The first-harmonic (complex) dynamic stiffness at one frequency and
/// amplitude, with the mean and second-harmonic force of the same period.
///
/// For `z = X sin(w t)` the force over the last period is
/// `F ~ F_mean + X (K' sin + K'' cos) + F2s sin 2wt + F2c cos 2wt + ...`,
/// so `K = K' + i K''` is the force's first harmonic per unit displacement,
/// leading the displacement by the loss angle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DynamicStiffness {
    /// Excitation frequency (Hz).
    pub frequency_hz: f64,
    /// Displacement amplitude `X` (m).
    pub amplitude: f64,
    /// Storage stiffness `K'`, in phase with the displacement (N/m).
    pub storage: f64,
    /// Loss stiffness `K''`, in phase with the velocity (N/m).
    pub loss: f64,
    /// Mean force over the last period minus the static load (N).
    pub mean_force_change: f64,
    /// Second-harmonic force, `sin(2 w t)` part (N).
    pub second_sin: f64,
    /// Second-harmonic force, `cos(2 w t)` part (N).
    pub second_cos: f64,
    /// Periods integrated.
    pub periods: usize,
    /// True when the convergence test passed before `max_periods`.
    pub converged: bool,
    /// Last estimate of the remaining relative change of `K`.
    pub residual_change: f64,
    /// Integrator work.
    pub stats: Stats,
}

impl DynamicStiffness {
    /// `|K|` (N/m).
    pub fn magnitude(&self) -> f64 {
        self.storage.hypot(self.loss)
    }

    /// Loss angle `atan2(K'', K')` (degrees).
    pub fn loss_angle_deg(&self) -> f64 {
        self.loss.atan2(self.storage).to_degrees()
    }

    /// Coefficient `a` (N/m^2) of a quasi-static law `F = k d + a d^2`
    /// with the same in-phase second harmonic: `a d^2` with
    /// `d = X sin(w t)` gives `-(a X^2 / 2) cos(2 w t)`, so
    /// `a = -2 F2c / X^2`. See the [module docs](super).
    pub fn quadratic_coefficient(&self) -> f64 {
        -2.0 * self.second_cos / (self.amplitude * self.amplitude)
    }
}

/// Successive periods that must pass the convergence test: a transient
/// whose change passes near zero (the stiffness turning back) must not
/// end the run.
const CONFIRMATIONS: usize = 3;

/// Harmonic coefficients of one period.
#[derive(Debug, Clone, Copy)]
struct PeriodHarmonics {
    mean: f64,
    s1: f64,
    c1: f64,
    s2: f64,
    c2: f64,
}

/// Dynamic stiffness of `spring` under `z = X sin(2 pi f t)`, starting
/// from the static state at `t = 0`.
///
/// Each period is integrated with RODAS4 landing on
/// `samples_per_period` equally spaced times, where the force is sampled;
/// the Fourier coefficients follow from the periodic rectangle rule.
/// After period `k` the change `d_k = |K_k - K_(k-1)|` and the ratio
/// `rho`, the larger of `d_k / d_(k-1)` and `d_(k-1) / d_(k-2)`, give the
/// extrapolated remaining change of a geometric transient,
/// `max(d_k, d_k rho / (1 - rho))`; the stiffness has converged when that
/// is within `tolerance |K|` (or `d_k` is below `tolerance |K| / 100`, the
/// integration noise floor, whatever `rho`) in three successive periods. The slowest transient is the thermal one (time constant
/// `m c_v / (h S)`, 2.3 s for the main chamber), so high frequencies need
/// many periods.
///
/// # Errors
/// [`AirSpringError::InvalidInput`] for a non-positive or non-finite
/// amplitude or frequency, an amplitude of a quarter of `V_b0 / A_0` or
/// more, or bad options; [`AirSpringError::StepLimit`] when the
/// integrator's step limit is reached; [`AirSpringError::Integration`] when
/// the integration fails.
pub fn dynamic_stiffness(
    spring: &AirSpring,
    amplitude: f64,
    frequency_hz: f64,
    opts: &StiffnessOptions,
) -> Result<DynamicStiffness, AirSpringError> {
    check_inputs(spring, amplitude, frequency_hz, opts)?;
    let p = spring.params();
    let omega = 2.0 * PI * frequency_hz;
    let excitation = Harmonic {
        amplitude,
        omega,
        phase: -0.5 * PI,
    };
    let period = 1.0 / frequency_hz;
    let n = opts.samples_per_period;
    let mut stepper = opts
        .integrator
        .stepper(spring, &excitation, 0.0, spring.static_state())?;
    // sin and cos of (j / n) 2 pi and 2 (j / n) 2 pi: the phase within a
    // period is exact whatever the period count.
    let trig: Vec<(f64, f64, f64, f64)> = (1..=n)
        .map(|j| {
            let th = 2.0 * PI * j as f64 / n as f64;
            (th.sin(), th.cos(), (2.0 * th).sin(), (2.0 * th).cos())
        })
        .collect();

    let tau = spring.slowest_thermal_time_constant();
    let rho_slow = if tau > 0.0 {
        (-period / tau).exp()
    } else {
        0.0
    };
    let mut history: Vec<(f64, f64)> = Vec::new();
    // Changes |K_k - K_(k-1)| of the periods so far.
    let mut changes: Vec<f64> = Vec::new();
    let mut result = None;
    let mut passed = 0;
    for k in 0..opts.max_periods {
        let mut h = PeriodHarmonics {
            mean: 0.0,
            s1: 0.0,
            c1: 0.0,
            s2: 0.0,
            c2: 0.0,
        };
        for (j, &(s1, c1, s2, c2)) in trig.iter().enumerate() {
            let t = period * ((k * n + j + 1) as f64) / n as f64;
            match stepper.advance_to(t) {
                Ok(_) => {}
                Err(IntegrationError::StepLimit { .. }) => {
                    return Err(AirSpringError::StepLimit {
                        frequency_hz,
                        amplitude,
                    })
                }
                Err(e) => return Err(e.into()),
            }
            let f = spring.force(stepper.x(), &excitation.sample(t));
            h.mean += f;
            h.s1 += f * s1;
            h.c1 += f * c1;
            h.s2 += f * s2;
            h.c2 += f * c2;
        }
        let w = 2.0 / n as f64;
        let h = PeriodHarmonics {
            mean: h.mean / n as f64,
            s1: h.s1 * w,
            c1: h.c1 * w,
            s2: h.s2 * w,
            c2: h.c2 * w,
        };
        let kk = (h.s1 / amplitude, h.c1 / amplitude);
        let mag = kk.0.hypot(kk.1);
        if let Some(&(k_re, k_im)) = history.last() {
            changes.push((kk.0 - k_re).hypot(kk.1 - k_im));
        }
        let remaining = remaining_change(&changes, rho_slow, 0.01 * opts.tolerance * mag);
        passed = if remaining <= opts.tolerance * mag {
            passed + 1
        } else {
            0
        };
        let converged = k + 1 >= opts.min_periods && passed >= CONFIRMATIONS;
        history.push(kk);
        result = Some(DynamicStiffness {
            frequency_hz,
            amplitude,
            storage: kk.0,
            loss: kk.1,
            mean_force_change: h.mean - p.static_load,
            second_sin: h.s2,
            second_cos: h.c2,
            periods: k + 1,
            converged,
            residual_change: remaining / mag,
            stats: stepper.stats(),
        });
        if converged {
            break;
        }
    }
    result.ok_or(AirSpringError::InvalidInput {
        name: "max_periods",
        value: 0.0,
        reason: "must be at least 1",
    })
}

/// Extrapolated remaining change of a geometrically converging sequence
/// from its successive changes: `d max(1, rho / (1 - rho))` with `d` the
/// last change and `rho` the larger of the last two ratios of changes and
/// of `rho_slow`, the decay per period of the slowest known mode (the
/// thermal one), so that a fast transient dying out does not hide a slow
/// one. When the last change is at or below `noise` the measured ratios
/// are noise and only `rho_slow` counts. Fewer than three changes, or a
/// ratio of 1 or more, give infinity.
fn remaining_change(changes: &[f64], rho_slow: f64, noise: f64) -> f64 {
    let n = changes.len();
    if n < 3 {
        return f64::INFINITY;
    }
    let d = changes[n - 1];
    let ratio = |a: f64, b: f64| if a > 0.0 { b / a } else { f64::INFINITY };
    let rho = if d <= noise {
        rho_slow
    } else {
        ratio(changes[n - 2], d)
            .max(ratio(changes[n - 3], changes[n - 2]))
            .max(rho_slow)
    };
    if rho < 1.0 {
        d * (rho / (1.0 - rho)).max(1.0)
    } else {
        f64::INFINITY
    }
}

fn check_inputs(
    spring: &AirSpring,
    amplitude: f64,
    frequency_hz: f64,
    opts: &StiffnessOptions,
) -> Result<(), AirSpringError> {
    let p = spring.params();
    let invalid = |name, value, reason| {
        Err(AirSpringError::InvalidInput {
            name,
            value,
            reason,
        })
    };
    if !(amplitude.is_finite() && amplitude > 0.0) {
        return invalid("amplitude", amplitude, "must be finite and > 0");
    }
    if amplitude >= 0.25 * p.volume_main / p.area {
        return invalid("amplitude", amplitude, "must be below V_b0 / (4 A_0)");
    }
    if !(frequency_hz.is_finite() && frequency_hz > 0.0) {
        return invalid("frequency_hz", frequency_hz, "must be finite and > 0");
    }
    if opts.samples_per_period < 8 {
        return invalid(
            "samples_per_period",
            opts.samples_per_period as f64,
            "must be at least 8",
        );
    }
    if opts.max_periods == 0 || opts.max_periods < opts.min_periods {
        return invalid(
            "max_periods",
            opts.max_periods as f64,
            "must be at least 1 and at least min_periods",
        );
    }
    if !(opts.tolerance.is_finite() && opts.tolerance > 0.0) {
        return invalid("tolerance", opts.tolerance, "must be finite and > 0");
    }
    Ok(())
}

/// [`dynamic_stiffness`] at each frequency (Hz) for one amplitude (m), in
/// parallel; the results are in the order of `frequencies_hz` and do not
/// depend on the thread count.
///
/// # Errors
/// The first error of [`dynamic_stiffness`] in frequency order.
pub fn frequency_sweep(
    spring: &AirSpring,
    amplitude: f64,
    frequencies_hz: &[f64],
    opts: &StiffnessOptions,
) -> Result<Vec<DynamicStiffness>, AirSpringError> {
    frequencies_hz
        .par_iter()
        .map(|&f| dynamic_stiffness(spring, amplitude, f, opts))
        .collect::<Vec<_>>()
        .into_iter()
        .collect()
}

/// [`dynamic_stiffness`] at each amplitude (m) for one frequency (Hz), in
/// parallel, in the order of `amplitudes`.
///
/// # Errors
/// The first error of [`dynamic_stiffness`] in amplitude order.
pub fn amplitude_sweep(
    spring: &AirSpring,
    frequency_hz: f64,
    amplitudes: &[f64],
    opts: &StiffnessOptions,
) -> Result<Vec<DynamicStiffness>, AirSpringError> {
    amplitudes
        .par_iter()
        .map(|&x| dynamic_stiffness(spring, x, frequency_hz, opts))
        .collect::<Vec<_>>()
        .into_iter()
        .collect()
}

/// `n` logarithmically spaced values from `lo` to `hi` inclusive (both
/// > 0); `[lo]` when `n == 1`, empty when `n == 0`.
pub fn log_space(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    match n {
        0 => Vec::new(),
        1 => vec![lo],
        _ => {
            let (a, b) = (lo.ln(), hi.ln());
            (0..n)
                .map(|i| (a + (b - a) * i as f64 / (n - 1) as f64).exp())
                .collect()
        }
    }
}
