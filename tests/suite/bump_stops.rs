//! The 3-DOF car body with lateral bump stops (`ThreeDofBumpStops`)
//! against the plain 3-DOF (`ThreeDof`):
//!
//! - the stop force, by hand: the difference of the two models' right-hand
//!   sides is the force of two piecewise-linear stops on the lateral travel
//!   `d = y_c - h theta_c`, `f = 0` for `|d| <= gap`, `k (|d| - gap)
//!   sign(d)` beyond, entering `y_c''` as `-2 f / M_c` and `theta_c''` as
//!   `+2 h f / J_cx` (virtual work, `dd/dy_c = 1`, `dd/dtheta_c = -h`);
//!   the Jacobian difference is the stiffness `k` of each stop beyond
//!   the gap and zero inside;
//! - at 4.5 mm, where the swaying orbit without stops stays inside the
//!   gap, the two models give the same RK4 trajectory from that orbit,
//!   bit for bit (inside the gap the stop adds an exact zero);
//! - at 8 mm, from that orbit 0.37 m beyond the gap, the model with stops
//!   escapes through the end of the quadratic air springs' range.

use carbody::model_core::analysis::{
    continue_orbits, orbit_at, switch_at_period_doubling, BifurcationKind, ContinuationOptions,
    Forcing, Parameter,
};
use carbody::model_core::integrate::rk4_step_inplace;
use carbody::model_core::nalgebra::SVector;
use carbody::model_core::{Harmonic, InputSample, Model};
use carbody::models::{ThreeDof, ThreeDofBumpStops};
use carbody::presets::three_dof;
use carbody::sway::rolled_equilibrium;

/// The tuned bounce frequency (Hz), as `carbody modes --preset tuned`
/// prints it.
const F_BOUNCE: f64 = 1.0194130127711776;
const GAP: f64 = 0.04;
const K_STOP: f64 = 2.0e6;

fn ok<T, E: std::fmt::Display>(r: Result<T, E>) -> T {
    match r {
        Ok(v) => v,
        Err(e) => panic!("{e}"),
    }
}

fn harmonic(frequency_hz: f64, amplitude: f64) -> Harmonic {
    Harmonic::from_hz(amplitude, frequency_hz)
}

fn models() -> (ThreeDof, ThreeDofBumpStops) {
    let free = ok(three_dof("tuned"));
    let stops = ThreeDofBumpStops::with_car_body(&free.params, GAP, K_STOP);
    (free, stops)
}

#[test]
fn the_stops_add_a_piecewise_linear_force_on_the_lateral_travel() {
    let (free, stops) = models();
    let p = free.params;
    let s = InputSample {
        value: SVector::from([0.003]),
        rate: SVector::from([-0.01]),
    };
    let mut checked_beyond = 0;
    for k in 0..41 {
        // Lateral travels from -0.1 to 0.1 m, never exactly at a kink.
        let d = -0.1 + 0.005 * f64::from(k) + 1.3e-4;
        let theta = 0.01 * (0.3 * f64::from(k)).sin();
        let y = d + p.h * theta;
        let x = SVector::from([0.02, y, theta, 0.1, -0.3, 0.02]);
        let force = if d.abs() <= GAP {
            0.0
        } else {
            K_STOP * (d.abs() - GAP) * d.signum()
        };
        let stiffness = if d.abs() > GAP { K_STOP } else { 0.0 };
        let (rf, rs) = (free.rhs(&x, &s), stops.rhs(&x, &s));
        let want = [
            0.0,
            0.0,
            0.0,
            0.0,
            -2.0 * force / p.m_c,
            2.0 * p.h * force / p.j_cx,
        ];
        for i in 0..6 {
            let got = rs[i] - rf[i];
            assert!(
                (got - want[i]).abs() <= 1e-9 * (1.0 + rf[i].abs() + want[i].abs()),
                "d = {d}: state {i}: {got} vs {}",
                want[i]
            );
        }
        // d(y'')/dy and d(theta'')/dtheta of the two stops.
        let (jf, js) = (free.jacobian(&x, &s), stops.jacobian(&x, &s));
        let dy = js[(4, 1)] - jf[(4, 1)];
        let dtheta = js[(5, 2)] - jf[(5, 2)];
        assert!(
            (dy + 2.0 * stiffness / p.m_c).abs() <= 1e-9,
            "d = {d}: {dy}"
        );
        assert!(
            (dtheta + 2.0 * stiffness * p.h * p.h / p.j_cx).abs() <= 1e-9,
            "d = {d}: {dtheta}"
        );
        if d.abs() > GAP {
            checked_beyond += 1;
        }
    }
    assert!(checked_beyond >= 10);
}

/// The swaying orbit of the model without stops at `a` (m): amplitude
/// continuation at the bounce frequency and the switch at its period
/// doubling.
fn swaying_orbit(free: &ThreeDof, a: f64) -> SVector<f64, 6> {
    let guess = ok(rolled_equilibrium(free, 1e-4));
    let options = ContinuationOptions::default();
    let branch = ok(continue_orbits(
        free,
        harmonic,
        Forcing::new(F_BOUNCE, 0.001),
        &Parameter::Amplitude,
        0.001,
        0.009,
        &guess,
        &options,
    ));
    let pd = branch
        .of_kind(BifurcationKind::PeriodDoubling)
        .next()
        .cloned()
        .unwrap_or_else(|| panic!("no period doubling: {:?}", branch.bifurcations));
    let swaying = ok(switch_at_period_doubling(
        free, harmonic, &branch, &pd, &options,
    ));
    let orbit = ok(orbit_at(free, harmonic, &swaying, a, &options));
    SVector::from_iterator(orbit.state.iter().copied())
}

/// RK4 over `periods` excitation periods of `z0 = a cos(2 pi f t)`:
/// the end state and the largest lateral travel `|y_c - h theta_c|`.
fn run<M: Model<3, 6, 1>>(
    model: &M,
    a: f64,
    x0: &SVector<f64, 6>,
    periods: usize,
) -> (SVector<f64, 6>, f64) {
    let e = harmonic(F_BOUNCE, a);
    let n = 500;
    let dt = 1.0 / (F_BOUNCE * n as f64);
    let h = model.param("h").unwrap_or(f64::NAN);
    let mut x = *x0;
    let mut travel = 0.0f64;
    for j in 0..periods * n {
        travel = travel.max((x[1] - h * x[2]).abs());
        rk4_step_inplace(model, &e, j as f64 * dt, &mut x, dt);
    }
    (x, travel)
}

#[test]
fn inside_the_gap_the_models_agree_exactly() {
    let (free, stops) = models();
    let a = 0.0045;
    let x0 = swaying_orbit(&free, a);
    let (xf, travel) = run(&free, a, &x0, 20);
    let (xs, _) = run(&stops, a, &x0, 20);
    println!("4.5 mm: largest lateral travel {travel} m (gap {GAP} m)");
    assert!(travel > 0.5 * GAP && travel < GAP, "{travel}");
    assert_eq!(xf, xs);
    // Still the swaying orbit after 20 periods (it is stable).
    assert!((xf - x0).amax() < 1e-6, "{}", (xf - x0).amax());
}

/// From the swaying orbit without stops at 8 mm, 0.37 m beyond the gap,
/// the model with stops escapes, and the cause is the quadratic air
/// spring: one air spring's deflection `z_c - z0 + side b theta_c`
/// passes `-k_z / a`, where the spring force `k_z d + a d^2` is back to
/// zero and turns outward, while the state is still moderate (roll below
/// 1 rad, every component below 10 in SI units); with linear air springs
/// (`a = 0`) the same start stays bounded. (The reason `reproduce` starts
/// the runs with stops from inside the gap.)
#[test]
fn from_deep_inside_the_stops_an_air_spring_passes_the_end_of_its_range() {
    let (free, stops) = models();
    let p = free.params;
    let a = 0.008;
    let x0 = swaying_orbit(&free, a);
    let limit = -p.k_z / p.a;
    // (time the range end is passed, largest state component then,
    //  time the state leaves 1e3)
    let follow = |model: &ThreeDofBumpStops| {
        let e = harmonic(F_BOUNCE, a);
        let n = 500;
        let dt = 1.0 / (F_BOUNCE * n as f64);
        let mut x = x0;
        let mut passed: Option<(f64, f64)> = None;
        for j in 0..20 * n {
            let t = j as f64 * dt;
            let z0 = a * (2.0 * std::f64::consts::PI * F_BOUNCE * t).cos();
            let lowest = [-1.0, 1.0]
                .iter()
                .map(|side| x[0] - z0 + side * p.b * x[2])
                .fold(f64::INFINITY, f64::min);
            if passed.is_none() && lowest < limit {
                passed = Some((t, x.amax()));
            }
            rk4_step_inplace(model, &e, t, &mut x, dt);
            if !x.iter().all(|v| v.is_finite() && v.abs() < 1e3) {
                return (passed, Some(t));
            }
        }
        (passed, None)
    };
    let (passed, escaped) = follow(&stops);
    println!(
        "8 mm from the free orbit: air spring range end {limit} m passed at (t, largest |x|) = \
         {passed:?}, state above 1e3 at {escaped:?} s"
    );
    let (t_pass, size) = passed.unwrap_or_else(|| panic!("the range end is never passed"));
    let t_escape = escaped.unwrap_or_else(|| panic!("no escape"));
    assert!(
        t_pass < t_escape && size < 10.0,
        "{t_pass} {size} {t_escape}"
    );
    let mut linear = stops;
    linear.params.a = 0.0;
    let (_, escaped) = follow(&linear);
    assert!(escaped.is_none(), "{escaped:?}");
}
