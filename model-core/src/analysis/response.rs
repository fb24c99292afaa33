//! Linear frequency response: receptances and transmissibilities of any
//! [`crate::Model`] linearized about a point.
//!
//! # Method
//! About a point `(x*, u*)` the model is `dx' = A dx + B du + B_rate du'`
//! ([`super::state_space`]). A harmonic input `du = U e^{i w t}` enters
//! through its value and its rate `du' = i w U e^{i w t}`, so the steady
//! state is `dx = X e^{i w t}` with
//!
//! ```text
//!   (i w I - A) X = (B + i w B_rate) U,   H(i w) = (i w I - A)^-1 (B + i w B_rate)
//! ```
//!
//! Column `k` of `H` is the response of every state component to a unit
//! phasor of input `k`: for a displacement input and a displacement DOF a
//! transmissibility (m/m, rad/m), for a force input a receptance (m/N).
//! The rows of the rates are `i w` times those of their DOFs; internal
//! states (an air spring's pressures, ...) have rows of their own.
//! Several inputs at once (wheelsets on one track, each delayed by its
//! distance behind the first) superpose: `X = H U` with the complex input
//! phasors `U_k = A_k e^{-i beta_k}` ([`phasor_response`]).
//!
//! Each frequency is one dense complex LU solve with partial pivoting
//! (Golub & Van Loan, *Matrix Computations*, 4th ed., Sec. 3.4). The
//! matrix is singular exactly at an undamped natural frequency (and at
//! `w = 0` for a free rigid-body mode); that is an error, not an infinity.

use nalgebra::{Complex, DMatrix, DVector, SMatrix, SVector};
use serde::Serialize;

use super::linear::{state_space, StateSpace};
use super::{non_negative, to_dynamic, AnalysisError};
use crate::model::{InputSample, Model};

/// Context of the singular-matrix error of a frequency response solve.
const SOLVE: &str = "frequency response (i w I - A)";

fn check_omega(omega: f64) -> Result<(), AnalysisError> {
    if omega.is_finite() && omega >= 0.0 {
        Ok(())
    } else {
        Err(AnalysisError::InvalidSetting {
            name: "omega",
            value: omega,
            reason: "must be finite and non-negative (rad/s)",
        })
    }
}

/// The frequency response matrix `H(i w) = (i w I - A)^-1 (B + i w B_rate)`
/// of a linearization at the circular frequency `omega` (rad/s): entry
/// `(i, k)` is the complex amplitude of state component `i` per unit
/// amplitude of input `k`.
///
/// # Errors
/// [`AnalysisError::InvalidSetting`] for a negative or non-finite
/// `omega`; [`AnalysisError::NonFinite`] for a non-finite matrix entry;
/// [`AnalysisError::SingularMatrix`] when `i w` is an eigenvalue of `A`
/// (an undamped resonance).
#[allow(non_snake_case)]
pub fn transfer_matrix<const NX: usize, const NU: usize>(
    ss: &StateSpace<NX, NU>,
    omega: f64,
) -> Result<SMatrix<Complex<f64>, NX, NU>, AnalysisError> {
    let h = transfer_of(ss, omega)?;
    Ok(SMatrix::from_fn(|i, k| h[(i, k)]))
}

/// `H(i w)` of `ss` as a dense matrix.
fn transfer_of<const NX: usize, const NU: usize>(
    ss: &StateSpace<NX, NU>,
    omega: f64,
) -> Result<DMatrix<Complex<f64>>, AnalysisError> {
    transfer_dense(
        &to_dynamic(&ss.A),
        &to_dynamic(&ss.B),
        &to_dynamic(&ss.B_rate),
        omega,
    )
}

/// [`transfer_matrix`] of dense state-space matrices `a` (`nx x nx`), `b`
/// and `b_rate` (`nx x nu`): compiled once, not per model size.
fn transfer_dense(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    b_rate: &DMatrix<f64>,
    omega: f64,
) -> Result<DMatrix<Complex<f64>>, AnalysisError> {
    check_omega(omega)?;
    if a.iter()
        .chain(b.iter())
        .chain(b_rate.iter())
        .any(|v| !v.is_finite())
    {
        return Err(AnalysisError::NonFinite {
            context: "state-space matrices",
        });
    }
    let (nx, nu) = b.shape();
    let iw = Complex::new(0.0, omega);
    let mut lhs = DMatrix::<Complex<f64>>::from_fn(nx, nx, |i, j| -Complex::new(a[(i, j)], 0.0));
    for i in 0..nx {
        lhs[(i, i)] += iw;
    }
    let rhs = DMatrix::<Complex<f64>>::from_fn(nx, nu, |i, k| {
        Complex::new(b[(i, k)], 0.0) + iw * b_rate[(i, k)]
    });
    crate::dense::solve_complex(lhs, &rhs)
        .filter(|h| h.iter().all(|c| c.re.is_finite() && c.im.is_finite()))
        .ok_or(AnalysisError::SingularMatrix { context: SOLVE })
}

/// The steady-state complex amplitudes `X = H(i w) U` of every state
/// component under all inputs at once, each input `k` the phasor `U_k`
/// (`u_k = Re(U_k e^{i w t})`, so `U_k = A_k e^{i phi_k}` for
/// `A_k cos(w t + phi_k)`); `omega` in rad/s.
///
/// # Errors
/// Those of [`transfer_matrix`]; [`AnalysisError::NonFinite`] for a
/// non-finite phasor.
pub fn phasor_response<const NX: usize, const NU: usize>(
    ss: &StateSpace<NX, NU>,
    omega: f64,
    inputs: &SVector<Complex<f64>, NU>,
) -> Result<SVector<Complex<f64>, NX>, AnalysisError> {
    if inputs
        .iter()
        .any(|c| !(c.re.is_finite() && c.im.is_finite()))
    {
        return Err(AnalysisError::NonFinite {
            context: "input phasors",
        });
    }
    let h = transfer_of(ss, omega)?;
    let x = times_phasors(&h, inputs.as_slice());
    Ok(SVector::from_column_slice(x.as_slice()))
}

/// `h u` for the phasors `u`.
fn times_phasors(h: &DMatrix<Complex<f64>>, u: &[Complex<f64>]) -> DVector<Complex<f64>> {
    h * DVector::from_column_slice(u)
}

/// The frequency response of a model over a list of frequencies, from
/// [`frequency_response`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrequencyResponse<const NX: usize, const NU: usize> {
    /// Model name.
    pub model: String,
    /// Names of the state components (rows of each `H`).
    pub state_names: Vec<String>,
    /// Names of the inputs (columns of each `H`).
    pub input_names: Vec<String>,
    /// The state linearized about.
    pub x: SVector<f64, NX>,
    /// The input values linearized about.
    pub u: SVector<f64, NU>,
    /// Frequencies (Hz).
    pub frequencies_hz: Vec<f64>,
    /// `H(i 2 pi f)` at each frequency, in the order of `frequencies_hz`.
    #[serde(skip)]
    pub transfer: Vec<SMatrix<Complex<f64>, NX, NU>>,
}

impl<const NX: usize, const NU: usize> FrequencyResponse<NX, NU> {
    /// `H_{state, input}` at frequency index `n`, if all indices exist.
    pub fn entry(&self, n: usize, state: usize, input: usize) -> Option<Complex<f64>> {
        if state >= NX || input >= NU {
            return None;
        }
        self.transfer.get(n).map(|h| h[(state, input)])
    }

    /// `|H_{state, input}|` over all frequencies (state units per input
    /// unit), empty for an index out of range.
    pub fn magnitude(&self, state: usize, input: usize) -> Vec<f64> {
        self.series(state, input, |c| c.norm())
    }

    /// `arg H_{state, input}` over all frequencies (rad, in `(-pi, pi]`,
    /// not unwrapped; positive when the state leads the input), empty for
    /// an index out of range.
    pub fn phase(&self, state: usize, input: usize) -> Vec<f64> {
        self.series(state, input, |c| c.arg())
    }

    fn series(&self, state: usize, input: usize, f: impl Fn(Complex<f64>) -> f64) -> Vec<f64> {
        (0..self.transfer.len())
            .filter_map(|n| self.entry(n, state, input).map(&f))
            .collect()
    }
}

/// `H(i w)` ([`transfer_matrix`]) of `model` linearized at `(x, u)`, at
/// each frequency of `frequencies_hz` (Hz, `w = 2 pi f`). Typically `x` is
/// a static equilibrium ([`super::static_equilibrium`]) and `u` its
/// constant inputs at rest.
///
/// # Errors
/// Those of [`super::state_space`] and [`transfer_matrix`] (the first
/// failing frequency in list order).
pub fn frequency_response<Mo, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    x: &SVector<f64, NX>,
    u: &InputSample<NU>,
    frequencies_hz: &[f64],
) -> Result<FrequencyResponse<NX, NU>, AnalysisError>
where
    Mo: Model<NQ, NX, NU>,
{
    let ss = state_space(model, x, u)?;
    let mut transfer = Vec::with_capacity(frequencies_hz.len());
    for &f in frequencies_hz {
        non_negative("frequency_hz", f)?;
        transfer.push(transfer_matrix(&ss, 2.0 * std::f64::consts::PI * f)?);
    }
    Ok(FrequencyResponse {
        model: Mo::NAME.to_owned(),
        state_names: Mo::STATE_NAMES.iter().map(|s| (*s).to_owned()).collect(),
        input_names: Mo::INPUT_NAMES.iter().map(|s| (*s).to_owned()).collect(),
        x: *x,
        u: u.value,
        frequencies_hz: frequencies_hz.to_vec(),
        transfer,
    })
}

#[cfg(test)]
mod tests {
    use std::f64::consts::PI;

    use super::*;
    use crate::analysis::test_models::{Maxwell, ThreeDof};
    use crate::error::ParamError;
    use crate::excitation::PhasedHarmonic;
    use crate::integrate::Rk4;
    use crate::model::{InputJacobian, LinearMck, ParamInfo};

    fn ok<T>(r: Result<T, AnalysisError>) -> T {
        match r {
            Ok(v) => v,
            Err(e) => panic!("{e}"),
        }
    }

    fn close(a: Complex<f64>, b: Complex<f64>, rel: f64) -> bool {
        (a - b).norm() <= rel * b.norm().max(1e-300)
    }

    #[test]
    fn three_dof_bounce_transmissibility_matches_closed_form() {
        let model = ThreeDof::paper();
        let freqs = [0.0, 0.3, 0.97, 1.5, 4.0];
        let r = ok(frequency_response(
            &model,
            &SVector::zeros(),
            &InputSample::zero(),
            &freqs,
        ));
        for (n, f) in freqs.iter().enumerate() {
            let w = 2.0 * PI * f;
            // M z'' + 4 c_z (z' - z0') + 4 k_z (z - z0) = 0.
            let num = Complex::new(4.0 * model.kz, 4.0 * model.cz * w);
            let den = Complex::new(4.0 * model.kz - model.mc * w * w, 4.0 * model.cz * w);
            let expected = num / den;
            let z = r.entry(n, 0, 0).unwrap_or_default();
            assert!(close(z, expected, 1e-12), "{f} Hz: {z} vs {expected}");
            // The rate row is i w times the displacement row.
            let zd = r.entry(n, 3, 0).unwrap_or_default();
            assert!(close(zd, Complex::new(0.0, w) * expected, 1e-12) || w == 0.0);
            // The bounce input does not reach the sway DOFs of the linear model.
            for i in [1, 2, 4, 5] {
                assert!(r.entry(n, i, 0).is_some_and(|c| c.norm() < 1e-15));
            }
        }
        let mag = r.magnitude(0, 0);
        assert_eq!(mag.len(), freqs.len());
        assert!((mag[0] - 1.0).abs() < 1e-14, "static transmissibility 1");
        assert!(r.phase(0, 0)[4] < 0.0, "the body lags above resonance");
        assert!(r.magnitude(0, 1).is_empty() && r.entry(9, 0, 0).is_none());
    }

    #[test]
    fn internal_states_have_their_own_rows() {
        // m q'' = F - k1 q - k2 (q - s), c s' = k2 (q - s): with
        // S = k2 Q / (k2 + i w c), Q / F = 1 / (k1 + k2 - m w^2 - k2^2 / (k2 + i w c)).
        let model = Maxwell::default();
        let w = 1.3;
        let ss = ok(state_space(&model, &SVector::zeros(), &InputSample::zero()));
        let h = ok(transfer_matrix(&ss, w));
        let (m, k1, k2, c) = (model.m, model.k1, model.k2, model.c);
        let k2c = Complex::new(k2, 0.0);
        let damper = Complex::new(k2, w * c);
        let q =
            Complex::new(1.0, 0.0) / (Complex::new(k1 + k2 - m * w * w, 0.0) - k2c * k2c / damper);
        let s = k2c * q / damper;
        assert!(close(h[(0, 0)], q, 1e-12), "{} vs {q}", h[(0, 0)]);
        assert!(close(h[(2, 0)], s, 1e-12), "{} vs {s}", h[(2, 0)]);
    }

    /// A mass between two moving supports: `m q'' = -k1 (q - u1) - c1 (q' - u1') - k2 (q - u2)`.
    #[derive(Debug, Clone)]
    struct TwoSupports {
        m: f64,
        k1: f64,
        c1: f64,
        k2: f64,
    }

    impl TwoSupports {
        #[allow(non_snake_case)]
        fn mck(&self) -> LinearMck<1> {
            LinearMck {
                M: SMatrix::from([[self.m]]),
                C: SMatrix::from([[self.c1]]),
                K: SMatrix::from([[self.k1 + self.k2]]),
            }
        }
    }

    impl Model<1, 2, 2> for TwoSupports {
        type Params = TwoSupports;
        const NAME: &'static str = "TwoSupports";
        const DOF_NAMES: [&'static str; 1] = ["z_m"];
        const STATE_NAMES: [&'static str; 2] = ["z_m", "z_m_dot"];
        const INPUT_NAMES: [&'static str; 2] = ["u1", "u2"];
        const PARAMS: &'static [ParamInfo] = &[];

        fn params(&self) -> &Self::Params {
            self
        }
        fn params_mut(&mut self) -> &mut Self::Params {
            self
        }
        fn param(&self, name: &str) -> Result<f64, ParamError> {
            Err(ParamError::unknown(name, &[]))
        }
        fn set_param(&mut self, name: &str, _value: f64) -> Result<(), ParamError> {
            Err(ParamError::unknown(name, &[]))
        }
        fn rhs(&self, x: &SVector<f64, 2>, u: &InputSample<2>) -> SVector<f64, 2> {
            let f = -self.k1 * (x[0] - u.value[0])
                - self.c1 * (x[1] - u.rate[0])
                - self.k2 * (x[0] - u.value[1]);
            SVector::from([x[1], f / self.m])
        }
        fn jacobian(&self, _x: &SVector<f64, 2>, _u: &InputSample<2>) -> SMatrix<f64, 2, 2> {
            SMatrix::<f64, 2, 2>::new(0.0, 1.0, -(self.k1 + self.k2) / self.m, -self.c1 / self.m)
        }
        fn input_jacobian(&self, _x: &SVector<f64, 2>, _u: &InputSample<2>) -> InputJacobian<2, 2> {
            InputJacobian {
                value: SMatrix::<f64, 2, 2>::new(0.0, 0.0, self.k1 / self.m, self.k2 / self.m),
                rate: SMatrix::<f64, 2, 2>::new(0.0, 0.0, self.c1 / self.m, 0.0),
            }
        }
        fn mass_matrix(&self, _x: &SVector<f64, 2>) -> SMatrix<f64, 1, 1> {
            self.mck().M
        }
        fn linear_mck(&self, _x: &SVector<f64, 2>, _u: &InputSample<2>) -> LinearMck<1> {
            self.mck()
        }
        fn energy(&self, x: &SVector<f64, 2>, _u: &InputSample<2>) -> f64 {
            0.5 * self.m * x[1] * x[1] + 0.5 * (self.k1 + self.k2) * x[0] * x[0]
        }
    }

    /// Two inputs with a phase lag: the phasor response equals the closed
    /// form and the steady state of a long time integration.
    #[test]
    fn phased_inputs_superpose_and_match_the_time_domain() {
        let model = TwoSupports {
            m: 10.0,
            k1: 4000.0,
            c1: 60.0,
            k2: 1500.0,
        };
        let w = 2.0 * PI * 2.2;
        let (a1, a2, lag) = (0.01, 0.004, 1.1);
        let ss = ok(state_space(&model, &SVector::zeros(), &InputSample::zero()));
        // u1 = a1 cos(w t), u2 = a2 cos(w t - lag).
        let phasors = SVector::from([Complex::new(a1, 0.0), Complex::from_polar(a2, -lag)]);
        let x = ok(phasor_response(&ss, w, &phasors));
        let den = Complex::new(model.k1 + model.k2 - model.m * w * w, model.c1 * w);
        let expected =
            (Complex::new(model.k1, model.c1 * w) * phasors[0] + model.k2 * phasors[1]) / den;
        assert!(close(x[0], expected, 1e-12), "{} vs {expected}", x[0]);

        let excitation = PhasedHarmonic {
            amplitude: [a1, a2],
            omega: w,
            phase: [0.0, -lag],
        };
        // 60 s is over 100 decay times (m / (c1 / 2) = 0.33 s).
        let t_end = 60.0;
        let end =
            match Rk4::new(1e-4).integrate_final(&model, &excitation, 0.0, SVector::zeros(), t_end)
            {
                Ok(e) => e,
                Err(e) => panic!("{e}"),
            };
        let rotation = Complex::from_polar(1.0, w * end.t);
        let z = (x[0] * rotation).re;
        let zd = (x[1] * rotation).re;
        assert!((end.x[0] - z).abs() < 1e-9, "{} vs {z}", end.x[0]);
        assert!((end.x[1] - zd).abs() < 1e-7, "{} vs {zd}", end.x[1]);
    }

    #[test]
    fn undamped_resonance_and_bad_frequencies_are_errors() {
        let model = TwoSupports {
            m: 1.0,
            k1: 4.0,
            c1: 0.0,
            k2: 0.0,
        };
        let ss = ok(state_space(&model, &SVector::zeros(), &InputSample::zero()));
        assert!(matches!(
            transfer_matrix(&ss, 2.0),
            Err(AnalysisError::SingularMatrix { .. })
        ));
        for w in [-1.0, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                transfer_matrix(&ss, w),
                Err(AnalysisError::InvalidSetting { name: "omega", .. })
            ));
        }
        let bad = SVector::from([Complex::new(f64::NAN, 0.0), Complex::new(0.0, 0.0)]);
        assert!(matches!(
            phasor_response(&ss, 1.0, &bad),
            Err(AnalysisError::NonFinite { .. })
        ));
        assert!(matches!(
            frequency_response(
                &model,
                &SVector::zeros(),
                &InputSample::zero(),
                &[1.0, -2.0]
            ),
            Err(AnalysisError::InvalidSetting {
                name: "frequency_hz",
                ..
            })
        ));
    }
}
