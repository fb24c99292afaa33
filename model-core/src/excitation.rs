//! Prescribed inputs of a model: harmonic, phased multi-input, closures.

use nalgebra::SVector;

use crate::model::InputSample;

/// A source of input values and rates over time.
pub trait Excitation<const NU: usize>: Sync {
    /// Input values and rates at time `t` (s).
    fn sample(&self, t: f64) -> InputSample<NU>;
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
