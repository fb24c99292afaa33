//! The rotation recurrence of a harmonic input in `Rk4` (`Recurrent`):
//! every input sample within a few ulp of the exact sine and cosine over
//! a long run (no drift), and runs equal to the sampled ones.

use std::f64::consts::PI;
use std::sync::{Arc, Mutex};

use model_core::integrate::Rk4;
use model_core::nalgebra::{SMatrix, SVector};
use model_core::{
    Excitation, Harmonic, HarmonicExcitation, InputJacobian, InputSample, LinearMck, Model,
    ParamError, ParamInfo, PhasedHarmonic, Recurrent,
};

/// The largest deviation of the inputs seen by [`Probe`] from the exact
/// ones, in units of each input's amplitude (value) and amplitude times
/// frequency (rate).
#[derive(Debug, Default)]
struct Seen {
    calls: usize,
    value_err: f64,
    rate_err: f64,
}

/// `x' = u_0 + u_1`, checking every input sample it is called with
/// against the exact harmonic at the stage time of that call (RK4 calls
/// the right-hand side at `t`, `t + h/2`, `t + h/2`, `t + h` in turn).
#[derive(Debug, Clone)]
struct Probe {
    amplitude: [f64; 2],
    omega: f64,
    phase: [f64; 2],
    dt: f64,
    seen: Arc<Mutex<Seen>>,
}

impl Model<0, 1, 2> for Probe {
    type Params = Self;
    const NAME: &'static str = "Probe";
    const DOF_NAMES: [&'static str; 0] = [];
    const STATE_NAMES: [&'static str; 1] = ["s"];
    const INPUT_NAMES: [&'static str; 2] = ["u0", "u1"];
    const PARAMS: &'static [ParamInfo] = &[];

    fn params(&self) -> &Self {
        self
    }
    fn params_mut(&mut self) -> &mut Self {
        self
    }
    fn param(&self, name: &str) -> Result<f64, ParamError> {
        Err(ParamError::unknown(name, &[]))
    }
    fn set_param(&mut self, name: &str, _value: f64) -> Result<(), ParamError> {
        Err(ParamError::unknown(name, &[]))
    }
    fn rhs(&self, _x: &SVector<f64, 1>, u: &InputSample<2>) -> SVector<f64, 1> {
        if let Ok(mut seen) = self.seen.lock() {
            let (step, stage) = (seen.calls / 4, seen.calls % 4);
            let half_steps = 2 * step + [0, 1, 1, 2][stage];
            // Exact in binary: the step is a power of two and the
            // frequency and phases have few bits.
            let t = half_steps as f64 * (0.5 * self.dt);
            for k in 0..2 {
                let (s, c) = (self.omega * t + self.phase[k]).sin_cos();
                let a = self.amplitude[k];
                seen.value_err = seen.value_err.max((u.value[k] - a * c).abs() / a);
                seen.rate_err = seen
                    .rate_err
                    .max((u.rate[k] + a * self.omega * s).abs() / (a * self.omega));
            }
            seen.calls += 1;
        }
        SVector::from([u.value[0] + u.value[1]])
    }
    fn jacobian(&self, _x: &SVector<f64, 1>, _u: &InputSample<2>) -> SMatrix<f64, 1, 1> {
        SMatrix::zeros()
    }
    fn input_jacobian(&self, _x: &SVector<f64, 1>, _u: &InputSample<2>) -> InputJacobian<1, 2> {
        InputJacobian {
            value: SMatrix::<f64, 1, 2>::new(1.0, 1.0),
            rate: SMatrix::zeros(),
        }
    }
    fn mass_matrix(&self, _x: &SVector<f64, 1>) -> SMatrix<f64, 0, 0> {
        SMatrix::zeros()
    }
    fn linear_mck(&self, _x: &SVector<f64, 1>, _u: &InputSample<2>) -> LinearMck<0> {
        LinearMck {
            M: SMatrix::zeros(),
            C: SMatrix::zeros(),
            K: SMatrix::zeros(),
        }
    }
    fn energy(&self, _x: &SVector<f64, 1>, _u: &InputSample<2>) -> f64 {
        0.0
    }
}

/// Over 400 000 steps (1.6 million input samples, 3125 blocks of the
/// recurrence, the argument up to 1.2e3 rad) every value and rate is
/// within 4 units of 2^-53 (relative to its amplitude) of the exact
/// sine and cosine: the anchor of each block is exact to an ulp, each
/// rotation adds two products and a sum (about 1.5 ulp) to a table entry
/// of one ulp. A recurrence that drifted (iterated rotations, about
/// `m` ulp after `m` of them) would leave this bound within a block.
#[test]
fn recurrent_inputs_stay_within_a_few_ulp_of_the_exact_harmonic() {
    let dt = 2f64.powi(-10);
    let omega = 3.0;
    let phase = [0.25, -0.5];
    let amplitude = [0.5, 0.02];
    let seen = Arc::new(Mutex::new(Seen::default()));
    let probe = Probe {
        amplitude,
        omega,
        phase,
        dt,
        seen: Arc::clone(&seen),
    };
    let exc = PhasedHarmonic {
        amplitude,
        omega,
        phase,
    };
    let steps = 400_000;
    let t_end = steps as f64 * dt;
    let end = Rk4::new(dt).integrate_final(&probe, &Recurrent(exc), 0.0, SVector::zeros(), t_end);
    assert!(end.is_ok(), "{end:?}");
    let seen = seen.lock().map(|s| (s.calls, s.value_err, s.rate_err));
    let Ok((calls, value_err, rate_err)) = seen else {
        panic!("poisoned");
    };
    assert_eq!(calls, 4 * steps);
    let bound = 4.0 * f64::EPSILON / 2.0;
    println!("value {value_err:.3e}, rate {rate_err:.3e}, bound {bound:.3e}");
    assert!(value_err <= bound, "value {value_err:e} > {bound:e}");
    assert!(rate_err <= bound, "rate {rate_err:e} > {bound:e}");
}

/// The same probe under the sampled excitation sees the same exact
/// values (its arguments are exact here), so the bound above is the
/// recurrence's own and not the test's reference rounding.
#[test]
fn sampled_inputs_meet_the_same_reference() {
    let dt = 2f64.powi(-10);
    let (omega, phase, amplitude) = (3.0, [0.25, -0.5], [0.5, 0.02]);
    let seen = Arc::new(Mutex::new(Seen::default()));
    let probe = Probe {
        amplitude,
        omega,
        phase,
        dt,
        seen: Arc::clone(&seen),
    };
    let exc = PhasedHarmonic {
        amplitude,
        omega,
        phase,
    };
    let end = Rk4::new(dt).integrate_final(&probe, &exc, 0.0, SVector::zeros(), 1000.0 * dt);
    assert!(end.is_ok());
    let Ok(s) = seen.lock() else {
        panic!("poisoned")
    };
    assert!(s.value_err <= f64::EPSILON && s.rate_err <= f64::EPSILON);
}

model_macros::vehicle_model! {
    crate = model_core;
    /// The tuned 3-DOF car body of Eq. 13 (`k_z` of the 2:1 tuning, `a`
    /// read with the deflection in cm).
    pub struct CarBody {
        params {
            m_c: f64 = 56_000.0,
            j_cx: f64 = 110_000.0,
            h: f64 = 0.6,
            b: f64 = 1.0,
            k_z: f64 = 574_365.199_674_654_9,
            a: f64 = 4.13e6,
            c_z: f64 = 10.0e3,
            k_y: f64 = 0.15e6,
            c_y: f64 = 0.2e3,
            k_arb: f64 = 2.0e6,
            g: f64 = 9.81,
        }
        inputs { z0, }
        dofs { z_c: m_c, y_c: m_c, theta_c: j_cx, }
        elements {
            air_spring[side = -1.0, 1.0] * 2: quadratic_spring(k_z, a, z_c - z0 + side * b * theta_c),
            vertical_damper[side = -1.0, 1.0] * 2: damper(c_z, z_c - z0 + side * b * theta_c),
            lateral * 4: spring_damper(k_y, c_y, y_c - h * theta_c),
            anti_roll_bar: torsion(2.0 * k_arb, theta_c),
            gravity_roll: torsion(-m_c * g * h, theta_c),
        }
    }
}

/// The car body swaying at its 2:1 resonance for 1e6 steps of 1 ms (the
/// sway grows from 1e-4 rad to its steady amplitude): the final state with
/// the recurrence equals the sampled run's within 1e-12 relative (the
/// largest component as the scale of each half of the state), and so
/// does a trajectory's every sample time.
#[test]
fn recurrent_run_equals_the_sampled_run() {
    let model = CarBody::default();
    let mut x0 = SVector::<f64, 6>::zeros();
    x0[1] = 1.404_340_956_165_231_6e-3;
    x0[2] = 1e-4;
    let h = Harmonic::from_hz(0.008, 1.019_413_012_771_177_6);
    let rk4 = Rk4::new(1e-3);
    let t_end = 1000.0;
    let plain = rk4.integrate_final(&model, &h, 0.0, x0, t_end);
    let rec = rk4.integrate_final(&model, &Recurrent(h), 0.0, x0, t_end);
    let (Ok(plain), Ok(rec)) = (plain, rec) else {
        panic!("a run failed");
    };
    assert_eq!(plain.t, rec.t);
    assert_eq!(plain.stats, rec.stats);
    // The sway has grown tenfold and more: the run is not trivially
    // near the invariant plane.
    let sway = plain.x[1].abs().max(plain.x[4].abs());
    assert!(sway > 10.0 * x0[1], "{sway}");
    for half in [0..3, 3..6] {
        let scale = half.clone().map(|j| plain.x[j].abs()).fold(0.0, f64::max);
        for j in half {
            let d = (plain.x[j] - rec.x[j]).abs();
            assert!(
                d <= 1e-12 * scale,
                "component {j}: {} vs {}",
                plain.x[j],
                rec.x[j]
            );
        }
    }
    // The sampled trajectory keeps its times and its sample count.
    let a = rk4.with_every(997).integrate(&model, &h, 0.0, x0, 10.0);
    let b = rk4
        .with_every(997)
        .integrate(&model, &Recurrent(h), 0.0, x0, 10.0);
    let (Ok(a), Ok(b)) = (a, b) else {
        panic!("a run failed");
    };
    assert_eq!(a.t, b.t);
    assert_eq!(a.len(), 12);
}

/// A run that diverges with the recurrence fails at the same step, naming
/// the same component, as the sampled run.
#[test]
fn a_diverging_recurrent_run_fails_where_the_sampled_one_does() {
    let mut model = CarBody::default();
    // No anti-roll bar and a tall car body: the roll is unstable.
    model.params.k_arb = 0.0;
    model.params.h = 3.0;
    let mut x0 = SVector::<f64, 6>::zeros();
    x0[2] = 1e-4;
    let h = Harmonic::from_hz(0.008, 1.0);
    let rk4 = Rk4::new(1e-2);
    let plain = rk4.integrate_final(&model, &h, 0.0, x0, 1e5);
    let rec = rk4.integrate_final(&model, &Recurrent(h), 0.0, x0, 1e5);
    assert!(plain.is_err(), "{plain:?}");
    assert_eq!(format!("{plain:?}"), format!("{rec:?}"));
}

/// The harmonic forms give each excitation's own samples.
#[test]
fn harmonic_forms_sample_as_their_excitations() {
    let h = Harmonic {
        amplitude: 0.01,
        omega: 2.0 * PI * 1.3,
        phase: 0.4,
    };
    let p = PhasedHarmonic {
        amplitude: [0.01, 0.02, 0.0],
        omega: 5.0,
        phase: [0.0, -1.0, 2.0],
    };
    let ih = h.on_input::<3>(1);
    for t in [0.0, 0.37, 12.5, 1e4 + 0.1] {
        assert_eq!(h.harmonic_form().sample(t), h.sample(t));
        assert_eq!(p.harmonic_form().sample(t), p.sample(t));
        assert_eq!(ih.harmonic_form().sample(t), ih.sample(t));
        assert_eq!(Recurrent(h).sample(t), h.sample(t));
    }
    assert!(h.recurrence().is_none());
    assert_eq!(Recurrent(h).recurrence(), Some(h.harmonic_form()));
}
