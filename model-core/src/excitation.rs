//! Prescribed inputs of a model: harmonic, phased multi-input, closures.

use nalgebra::SVector;

use crate::model::InputSample;

/// A source of input values and rates over time.
pub trait Excitation<const NU: usize>: Sync {
    /// Input values and rates at time `t` (s).
    fn sample(&self, t: f64) -> InputSample<NU>;

    /// The excitation as harmonic forms, when it allows a fixed-step
    /// integrator to evaluate it on its time grid by a rotation
    /// recurrence instead of `sin`/`cos` at every stage time (see
    /// [`Recurrent`]). `None`, the default: every sample is
    /// [`Excitation::sample`].
    fn recurrence(&self) -> Option<HarmonicForm<NU>> {
        None
    }
}

/// A harmonic excitation as linear forms in the sine and cosine of one
/// phase per input: with `theta_k = omega t + phase[k]`,
///
/// ```text
/// u_k  = value[k][0] sin(theta_k) + value[k][1] cos(theta_k)
/// u_k' = rate[k][0]  sin(theta_k) + rate[k][1]  cos(theta_k)
/// ```
///
/// The coefficients are those the excitation's own `sample` multiplies
/// with, so at the same phases [`HarmonicForm::from_phases`] gives its
/// values bit for bit (up to the sign of a zero).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HarmonicForm<const NU: usize> {
    /// Common circular frequency `omega` (rad/s).
    pub omega: f64,
    /// Phase offset of each input (rad).
    pub phase: [f64; NU],
    /// Coefficients of `(sin, cos)` in each input's value.
    pub value: [[f64; 2]; NU],
    /// Coefficients of `(sin, cos)` in each input's rate.
    pub rate: [[f64; 2]; NU],
}

impl<const NU: usize> HarmonicForm<NU> {
    /// `(sin theta_k, cos theta_k)` of every input at time `t` (s).
    pub fn phases(&self, t: f64) -> [(f64, f64); NU] {
        core::array::from_fn(|k| (self.omega * t + self.phase[k]).sin_cos())
    }

    /// `(sin theta_k, cos theta_k)` of every input at the time `t + t_lo`
    /// (s), where `t_lo` is a correction below the last place of `t` (0
    /// for a time that is a number), with the argument
    /// `omega (t + t_lo) + phase[k]` carried to twice the working
    /// precision: the rounding error of the product (exactly, by a fused
    /// multiply-add) and of the sum (exactly, by Knuth's two-sum) enter by
    /// `sin(a + e) = sin a + e cos a` (`|e|` of the order of an ulp of
    /// `a`, so the neglected `e^2` is far below an ulp). Each value is
    /// then within about one ulp of the sine and cosine of the exact
    /// argument, where [`HarmonicForm::phases`] is off by the rounding of
    /// its argument, about `1e-16 |omega t|`. Meant for a few calls per
    /// run (the fused multiply-add is in software where the target has
    /// none).
    pub fn phases_accurate(&self, t: f64, t_lo: f64) -> [(f64, f64); NU] {
        let p = self.omega * t;
        let p_err = self.omega.mul_add(t, -p) + self.omega * t_lo;
        core::array::from_fn(|k| {
            let phi = self.phase[k];
            let (a, sum_err) = two_sum(p, phi);
            let e = p_err + sum_err;
            let (s, c) = a.sin_cos();
            (s + e * c, c - e * s)
        })
    }

    /// The input sample at the phases `sc` (`(sin, cos)` of each input).
    #[inline]
    pub fn from_phases(&self, sc: &[(f64, f64); NU]) -> InputSample<NU> {
        let mut out = InputSample::zero();
        for (k, &(s, c)) in sc.iter().enumerate() {
            out.value[k] = self.value[k][0] * s + self.value[k][1] * c;
            out.rate[k] = self.rate[k][0] * s + self.rate[k][1] * c;
        }
        out
    }

    /// The input sample at time `t` (s).
    pub fn sample(&self, t: f64) -> InputSample<NU> {
        self.from_phases(&self.phases(t))
    }
}

/// Knuth's two-sum: `(s, e)` with `s = fl(a + b)` and `s + e = a + b`
/// exactly.
pub(crate) fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bp = s - a;
    (s, (a - (s - bp)) + (b - bp))
}

/// An excitation that is harmonic in time, one frequency for all inputs.
pub trait HarmonicExcitation<const NU: usize>: Excitation<NU> {
    /// Its harmonic forms: `self.harmonic_form().sample(t)` equals
    /// `self.sample(t)`.
    fn harmonic_form(&self) -> HarmonicForm<NU>;
}

/// A harmonic excitation that lets the fixed-step integrator
/// ([`crate::integrate::Rk4`]) evaluate it by a rotation recurrence on its
/// time grid instead of `sin`/`cos` at every stage time.
///
/// The steps are then those of the exact grid `t0 + i dt` (`dt` the step
/// as a number), each of the size `dt`, the last one ending at `t_end`.
/// Each block of 128 steps starts from the sine and cosine of the exact
/// argument at the block's first time ([`HarmonicForm::phases_accurate`])
/// and reaches the stage times of the block by one rotation each, through
/// a table of `(sin, cos)` of `omega m dt / 2` computed once per run. Each
/// value is within a few ulp of the sine and cosine of the exact argument,
/// without drift along the run (the recurrence restarts every block; the
/// table's own rounding is of one ulp). The sampled run instead steps
/// between the times `t0 + i dt` rounded to numbers and evaluates
/// [`Excitation::sample`] there, with the rounding of its argument
/// `omega t` (about `1e-16 |omega t|`, some `3e-12` rad after `1e4` s at
/// 1 Hz): the two runs differ by these roundings only.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Recurrent<E>(pub E);

impl<const NU: usize, E: HarmonicExcitation<NU>> Excitation<NU> for Recurrent<E> {
    #[inline]
    fn sample(&self, t: f64) -> InputSample<NU> {
        self.0.sample(t)
    }

    fn recurrence(&self) -> Option<HarmonicForm<NU>> {
        Some(self.0.harmonic_form())
    }
}

impl<const NU: usize, E: HarmonicExcitation<NU>> HarmonicExcitation<NU> for Recurrent<E> {
    fn harmonic_form(&self) -> HarmonicForm<NU> {
        self.0.harmonic_form()
    }
}

/// No excitation: every input at rest at zero.
#[derive(Debug, Clone, Copy, Default)]
pub struct Rest;

impl<const NU: usize> Excitation<NU> for Rest {
    fn sample(&self, _t: f64) -> InputSample<NU> {
        InputSample::zero()
    }
}

/// One harmonic input `A cos(w t + phi)`.
///
/// This is the paper's bogie frame bounce `z0 = A0 cos(w t)` (Eq. 16).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Harmonic {
    /// Amplitude A (m or rad).
    pub amplitude: f64,
    /// Circular frequency w (rad/s).
    pub omega: f64,
    /// Phase phi (rad).
    pub phase: f64,
}

impl Harmonic {
    /// `A cos(2 pi f t)` from an amplitude and a frequency in Hz.
    pub fn from_hz(amplitude: f64, frequency_hz: f64) -> Self {
        Self {
            amplitude,
            omega: 2.0 * std::f64::consts::PI * frequency_hz,
            phase: 0.0,
        }
    }

    /// `A cos(w t)` from an amplitude and a circular frequency in rad/s.
    pub fn from_rad_s(amplitude: f64, omega_rad_s: f64) -> Self {
        Self {
            amplitude,
            omega: omega_rad_s,
            phase: 0.0,
        }
    }

    /// The frequency `w / (2 pi)` (Hz).
    pub fn frequency_hz(&self) -> f64 {
        self.omega / (2.0 * std::f64::consts::PI)
    }

    /// This harmonic on input `input` of a model with `NU` inputs, the
    /// others at rest.
    pub fn on_input<const NU: usize>(self, input: usize) -> InputHarmonic<NU> {
        InputHarmonic {
            input,
            harmonic: self,
        }
    }

    /// Value and rate at time `t`.
    pub fn value_rate(&self, t: f64) -> (f64, f64) {
        let arg = self.omega * t + self.phase;
        let (s, c) = arg.sin_cos();
        (self.amplitude * c, -self.amplitude * self.omega * s)
    }

    /// Period `2 pi / w` (s).
    pub fn period(&self) -> f64 {
        2.0 * std::f64::consts::PI / self.omega
    }
}

impl Excitation<1> for Harmonic {
    fn sample(&self, t: f64) -> InputSample<1> {
        let (v, r) = self.value_rate(t);
        InputSample::new(SVector::from([v]), SVector::from([r]))
    }
}

impl Harmonic {
    /// `(sin, cos)` coefficients of the value and of the rate.
    fn coefficients(&self) -> ([f64; 2], [f64; 2]) {
        ([0.0, self.amplitude], [-self.amplitude * self.omega, 0.0])
    }
}

impl HarmonicExcitation<1> for Harmonic {
    fn harmonic_form(&self) -> HarmonicForm<1> {
        let (value, rate) = self.coefficients();
        HarmonicForm {
            omega: self.omega,
            phase: [self.phase],
            value: [value],
            rate: [rate],
        }
    }
}

/// One harmonic input of a model with several inputs, the others at
/// rest at zero. An `input` index outside the model's inputs moves none.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InputHarmonic<const NU: usize> {
    /// Index of the excited input.
    pub input: usize,
    /// Its motion.
    pub harmonic: Harmonic,
}

impl<const NU: usize> Excitation<NU> for InputHarmonic<NU> {
    #[inline]
    fn sample(&self, t: f64) -> InputSample<NU> {
        let mut s = InputSample::zero();
        if self.input < NU {
            let (v, r) = self.harmonic.value_rate(t);
            s.value[self.input] = v;
            s.rate[self.input] = r;
        }
        s
    }
}

impl<const NU: usize> HarmonicExcitation<NU> for InputHarmonic<NU> {
    fn harmonic_form(&self) -> HarmonicForm<NU> {
        let mut form = HarmonicForm {
            omega: self.harmonic.omega,
            phase: [0.0; NU],
            value: [[0.0; 2]; NU],
            rate: [[0.0; 2]; NU],
        };
        if self.input < NU {
            let (value, rate) = self.harmonic.coefficients();
            form.phase[self.input] = self.harmonic.phase;
            form.value[self.input] = value;
            form.rate[self.input] = rate;
        }
        form
    }
}

/// Several inputs of one frequency, each with its amplitude and phase:
/// `u_k = A_k cos(w t + phi_k)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhasedHarmonic<const NU: usize> {
    /// Amplitude of each input.
    pub amplitude: [f64; NU],
    /// Common circular frequency (rad/s).
    pub omega: f64,
    /// Phase of each input (rad).
    pub phase: [f64; NU],
}

impl<const NU: usize> Excitation<NU> for PhasedHarmonic<NU> {
    fn sample(&self, t: f64) -> InputSample<NU> {
        let mut s = InputSample::zero();
        for k in 0..NU {
            let h = Harmonic {
                amplitude: self.amplitude[k],
                omega: self.omega,
                phase: self.phase[k],
            };
            let (v, r) = h.value_rate(t);
            s.value[k] = v;
            s.rate[k] = r;
        }
        s
    }
}

impl<const NU: usize> HarmonicExcitation<NU> for PhasedHarmonic<NU> {
    fn harmonic_form(&self) -> HarmonicForm<NU> {
        let parts = |k: usize| {
            Harmonic {
                amplitude: self.amplitude[k],
                omega: self.omega,
                phase: self.phase[k],
            }
            .coefficients()
        };
        HarmonicForm {
            omega: self.omega,
            phase: self.phase,
            value: core::array::from_fn(|k| parts(k).0),
            rate: core::array::from_fn(|k| parts(k).1),
        }
    }
}

/// An excitation from a closure `t -> InputSample`.
#[derive(Clone, Copy)]
pub struct FnExcitation<F>(pub F);

impl<F> core::fmt::Debug for FnExcitation<F> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("FnExcitation(..)")
    }
}

impl<const NU: usize, F> Excitation<NU> for FnExcitation<F>
where
    F: Fn(f64) -> InputSample<NU> + Sync,
{
    fn sample(&self, t: f64) -> InputSample<NU> {
        (self.0)(t)
    }
}

impl<const NU: usize, E: Excitation<NU> + ?Sized> Excitation<NU> for &E {
    fn sample(&self, t: f64) -> InputSample<NU> {
        (**self).sample(t)
    }

    fn recurrence(&self) -> Option<HarmonicForm<NU>> {
        (**self).recurrence()
    }
}

impl<const NU: usize, E: HarmonicExcitation<NU> + ?Sized> HarmonicExcitation<NU> for &E {
    fn harmonic_form(&self) -> HarmonicForm<NU> {
        (**self).harmonic_form()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn harmonic_rate_is_derivative_of_value() {
        let h = Harmonic::from_hz(0.02, 2.5);
        let t = 0.37;
        let e = 1e-6;
        let (_, r) = h.value_rate(t);
        let fd = (h.value_rate(t + e).0 - h.value_rate(t - e).0) / (2.0 * e);
        assert!((r - fd).abs() < 1e-7 * h.omega * h.amplitude);
    }

    #[test]
    fn harmonic_starts_at_its_amplitude() {
        let h = Harmonic::from_hz(0.004, 1.0);
        assert_eq!(h.value_rate(0.0), (0.004, -0.0));
    }
}

/// An excitation's samples at the stage times of the fixed-step grid of
/// one interval `[0, n dt]` ([`crate::integrate::Stepper::fixed_step`]),
/// computed once: the period maps of one periodic orbit (the shooting
/// iterations, the continuation of a chart cell) sample the same times
/// again and again. A time of the grid (`i dt`, `i dt + dt / 2` or
/// `i dt + dt` as the stepper computes them, compared bit for bit) gets
/// its stored sample, any other time the excitation's own: the samples
/// are the excitation's at every time, so integrations with the table are
/// those without it bit for bit.
#[derive(Debug, Clone)]
pub struct GridSamples<'a, E, const NU: usize> {
    inner: &'a E,
    inverse_half_step: f64,
    /// At index `j`: the start of step `j / 2` (even `j`, and the end of
    /// the last step at `j = 2 n`) or its midpoint (odd `j`), with the
    /// time as computed.
    half_steps: Vec<(f64, InputSample<NU>)>,
    /// The end of step `i`, `i dt + dt`, where it differs from the start
    /// of step `i + 1`, `(i + 1) dt` (NaN where they are the same number).
    ends: Vec<(f64, InputSample<NU>)>,
}

impl<'a, E: Excitation<NU>, const NU: usize> GridSamples<'a, E, NU> {
    /// The largest number of steps tabulated: 10^7 (three samples each).
    pub const MAX_STEPS: usize = 10_000_000;

    /// The samples of `excitation` on the `steps` steps of size `dt` from
    /// time 0; `None` for a `dt` that is not finite and positive or more
    /// than [`Self::MAX_STEPS`] steps.
    pub fn new(excitation: &'a E, dt: f64, steps: usize) -> Option<Self> {
        if !(dt.is_finite() && dt > 0.0) || steps > Self::MAX_STEPS {
            return None;
        }
        // As the fixed-step grid computes them: the origin plus `i dt`,
        // then the half and the whole step from there.
        let start = |i: usize| if i == 0 { 0.0 } else { 0.0 + i as f64 * dt };
        let at = |t: f64| (t, excitation.sample(t));
        let none = (f64::NAN, InputSample::zero());
        let mut half_steps = Vec::with_capacity(2 * steps + 1);
        let mut ends = Vec::with_capacity(steps);
        for i in 0..steps {
            let t = start(i);
            half_steps.push(at(t));
            half_steps.push(at(t + 0.5 * dt));
            let end = t + dt;
            ends.push(if i + 1 < steps && end == start(i + 1) {
                none
            } else {
                at(end)
            });
        }
        half_steps.push(at(start(steps)));
        Some(Self {
            inner: excitation,
            inverse_half_step: 2.0 / dt,
            half_steps,
            ends,
        })
    }

    /// No table: every sample is the excitation's own.
    pub fn direct(excitation: &'a E) -> Self {
        Self {
            inner: excitation,
            inverse_half_step: 0.0,
            half_steps: Vec::new(),
            ends: Vec::new(),
        }
    }
}

impl<E: Excitation<NU>, const NU: usize> Excitation<NU> for GridSamples<'_, E, NU> {
    #[inline]
    fn sample(&self, t: f64) -> InputSample<NU> {
        // The nearest half step (a negative or NaN time casts to 0, and
        // fails the comparison below).
        let j = (t * self.inverse_half_step + 0.5) as usize;
        if let Some((time, sample)) = self.half_steps.get(j) {
            if *time == t {
                return *sample;
            }
        }
        if j % 2 == 0 {
            if let Some((time, sample)) = j.checked_sub(2).and_then(|k| self.ends.get(k / 2)) {
                if *time == t {
                    return *sample;
                }
            }
        }
        self.inner.sample(t)
    }

    fn recurrence(&self) -> Option<HarmonicForm<NU>> {
        self.inner.recurrence()
    }
}
