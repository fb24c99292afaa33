//! Dynamics of the generated 3-DOF: energy balance, integration.

use crate::common::eq13_jacobian;
use carbody::model_core::integrate::{Dopri5, Rk4};
use carbody::model_core::nalgebra::{SMatrix, SVector};
use carbody::model_core::{InputSample, Model, Rest};
use carbody::models::{ThreeDof, ThreeDofParams};

fn undamped() -> ThreeDof {
    ThreeDof::new(ThreeDofParams {
        c_z: 0.0,
        c_y: 0.0,
        a: 4.13e6,
        ..ThreeDofParams::default()
    })
}

/// Gradient of the energy by central differences.
fn energy_gradient(m: &ThreeDof, x: &SVector<f64, 6>) -> SVector<f64, 6> {
    let u = InputSample::zero();
    SVector::from_fn(|i, _| {
        let h = 1e-7;
        let mut xp = *x;
        xp[i] += h;
        let mut xm = *x;
        xm[i] -= h;
        (m.energy(&xp, &u) - m.energy(&xm, &u)) / (2.0 * h)
    })
}

#[test]
fn energy_is_a_first_integral_of_the_undamped_rhs() {
    // dE/dt = grad E . f = 0 pointwise, independently of any integrator.
    let m = undamped();
    let u = InputSample::zero();
    for k in 0..50 {
        let s = f64::from(k) * 0.37;
        let x = SVector::<f64, 6>::from([
            0.01 * s.sin(),
            0.02 * (1.3 * s).cos(),
            0.01 * (0.7 * s).sin(),
            0.1 * (2.1 * s).cos(),
            0.05 * s.sin(),
            0.03 * (0.3 * s).cos(),
        ]);
        let f = m.rhs(&x, &u);
        let g = energy_gradient(&m, &x);
        let rate = g.dot(&f);
        let scale = g.abs().dot(&f.abs());
        assert!(rate.abs() <= 1e-6 * scale, "dE/dt = {rate} (scale {scale})");
    }
}

#[test]
fn damping_dissipates_energy() {
    let m = ThreeDof::default();
    let u = InputSample::zero();
    let x = SVector::<f64, 6>::from([0.01, 0.02, 0.01, 0.1, -0.05, 0.03]);
    let rate = energy_gradient(&m, &x).dot(&m.rhs(&x, &u));
    // Dissipation of Eq. 13's dampers: 4 c_z (z'^2 + b^2 theta'^2) + 4 c_y (y' - h theta')^2.
    let p = m.params;
    let want = -(4.0 * p.c_z * (x[3] * x[3] + p.b * p.b * x[5] * x[5])
        + 4.0 * p.c_y * (x[4] - p.h * x[5]).powi(2));
    assert!((rate - want).abs() <= 1e-6 * want.abs(), "{rate} vs {want}");
}

#[test]
fn undamped_unforced_run_conserves_energy() {
    let m = undamped();
    let x0 = SVector::<f64, 6>::from([0.02, 0.01, 0.005, 0.0, 0.0, 0.0]);
    let u = InputSample::zero();
    let e0 = m.energy(&x0, &u);
    // RK4 at 1 ms over 20 s: highest frequency ~1.2 Hz, (w h)^4 ~ 3e-9, so
    // the relative drift stays well below 1e-7.
    let traj = Rk4::new(1e-3)
        .with_every(100)
        .integrate(&m, &Rest, 0.0, x0, 20.0)
        .expect("integrates");
    let drift = traj
        .x
        .iter()
        .map(|x| ((m.energy(x, &u) - e0) / e0).abs())
        .fold(0.0, f64::max);
    assert!(drift < 1e-7, "RK4 relative energy drift {drift}");
    let traj = Dopri5::default()
        .with_rtol(1e-10)
        .with_atol(1e-13)
        .integrate(&m, &Rest, 0.0, x0, 20.0)
        .expect("integrates");
    let drift = traj
        .x
        .iter()
        .map(|x| ((m.energy(x, &u) - e0) / e0).abs())
        .fold(0.0, f64::max);
    assert!(drift < 1e-7, "DP5 relative energy drift {drift}");
}

#[test]
fn generated_jacobian_equals_the_hand_written_one() {
    let p = ThreeDofParams {
        a: 4.13e6,
        ..ThreeDofParams::default()
    };
    let m = ThreeDof::new(p);
    let xs = [0.011, -0.02, 0.013, 0.2, -0.1, 0.05];
    let u = InputSample::new(SVector::from([0.004]), SVector::from([0.03]));
    let got = m.jacobian(&SVector::from(xs), &u);
    let want = eq13_jacobian(&p, &xs, 0.004);
    let want = SMatrix::<f64, 6, 6>::from_fn(|r, c| want[r][c]);
    let err = (got - want).abs().max();
    assert!(err <= 1e-12 * want.abs().max(), "{got} vs {want}");
}
