//! The multiple-scales analysis of the 2:1 bounce-sway resonance against
//! the 3-DOF car body of Eq. 13 integrated numerically: the projection,
//! the steady states, the threshold (also against Floquet), and which of
//! several coexisting solutions a run reaches.
//!
//! The first-order MMS neglects terms of second order. For this car body
//! the largest are those of the quadratic air spring in the bounce
//! (`alpha1 z^2`, absent from the first-order results): the bounce
//! backbone bends, `w_nl = w1 - 5 alpha1^2 a1^2 / (12 w1^3)` (Nayfeh &
//! Mook, *Nonlinear Oscillations*, 1979, Ch. 4), and the mean bounce
//! `z_dc = -(alpha1 a1^2 + alpha2 a2^2) / (2 w1^2)` shifts the sway
//! frequency by `alpha3 z_dc / (2 w2)`. With the lower-centre sway radius
//! of 14 m, `alpha1 a1 / w1^2` is about 0.25 at the saturated bounce, so
//! these corrections are of the order of 10 %, not the 1 % that
//! `eps = 0.1` suggests. The tolerances below are built from these
//! estimates, computed for each case ([`SecondOrder`]).

use std::f64::consts::PI;

use model_core::analysis::{
    envelope_growth, floquet, mms_steady_states, mms_threshold, modal_analysis, steady_response,
    steady_sweep, threshold_amplitude, CoupledExistence, Detuning, FloquetOptions, MmsCoefficients,
    MmsSteadyState, ModalOptions, PeriodicForcing, Probe, Projection, Reseed, SlowFlowStability,
    SteadyOptions, SteadyResponse, SwayBranch, SwayKind, SwayShape, SweepDirection, SweepPoint,
    Threshold, ThresholdOptions,
};
use model_core::nalgebra::SVector;
use model_core::{Harmonic, InputSample, Model};
use rayon::prelude::*;

use crate::common::{ok, table2, tune_kz, CarBody, Eq13};

fn coefficients(p: &CarBody, kind: SwayKind, projection: Projection) -> MmsCoefficients {
    let shape = ok(p.sway_shape(kind));
    ok(p.coefficients(shape, projection))
}

fn forcing(a0: f64, omega: f64) -> PeriodicForcing<Harmonic> {
    PeriodicForcing::new(
        Harmonic {
            amplitude: a0,
            omega,
            phase: 0.0,
        },
        2.0 * PI / omega,
    )
}

/// The state at `t = 0` of a first-order MMS solution, the lateral motion
/// along the sway mode (`y = rho theta`), plus `extra_roll` (rad) in phase
/// with the sway.
fn start_from(
    s: &MmsSteadyState,
    c: &MmsCoefficients,
    a0: f64,
    omega: f64,
    roll_scale: f64,
    extra_roll: f64,
) -> SVector<f64, 6> {
    let [z, zd, th, thd] = s.motion_at(omega, 0.0);
    let th = th * roll_scale + extra_roll;
    let thd = thd * roll_scale;
    let rho = c.sway.rho_m;
    // z0(0) = A0, z0'(0) = 0.
    SVector::from([a0 + z, rho * th, th, zd, rho * thd, thd])
}

/// Probes: relative bounce `z_c - z0`, roll, lateral.
fn probes() -> [Probe; 3] {
    [
        Probe::relative(0, 0).with_floor(1e-9),
        Probe::state(2).with_floor(1e-9),
        Probe::state(1).with_floor(1e-8),
    ]
}

/// Numerical amplitudes: the harmonic at `w` of the relative bounce, the
/// harmonic at `w / 2` of roll and lateral.
fn numerical(r: &SteadyResponse<6>) -> (f64, f64, f64) {
    (
        r.last[0].first_harmonic,
        r.last[1].half_harmonic,
        r.last[2].half_harmonic,
    )
}

/// Estimates of the leading neglected (second-order) effects at an MMS
/// solution (module docs): the bent bounce backbone and the mean bounce
/// that detunes the sway.
struct SecondOrder {
    /// Relative change of the threshold forcing.
    threshold: f64,
    /// Relative change of the saturated `a1`.
    a1: f64,
}

fn second_order(c: &MmsCoefficients, omega: f64, a1: f64, a2: f64) -> SecondOrder {
    let (w1, w2) = (c.omega1(), c.omega2());
    let s = c.detuning_sum(omega, Detuning::Consistent);
    let sigma1 = omega - w1;
    let z_dc = -(c.alpha1 * a1 * a1 + c.alpha2 * a2 * a2) / (2.0 * w1 * w1);
    let s_eff = s - c.alpha3 * z_dc / w2;
    let sigma1_eff = sigma1 + 5.0 * c.alpha1.powi(2) * a1 * a1 / (12.0 * w1.powi(3));
    let sat = |s: f64| c.mu2.hypot(s);
    let bounce = |sg: f64| c.mu1.hypot(2.0 * sg);
    SecondOrder {
        threshold: (sat(s_eff) * bounce(sigma1_eff)) / (sat(s) * bounce(sigma1)) - 1.0,
        a1: sat(s_eff) / sat(s) - 1.0,
    }
}

fn tuned() -> CarBody {
    tune_kz(table2(), SwayKind::LowerCentre)
}

// ---------------------------------------------------------------------------
// (a) The projection
// ---------------------------------------------------------------------------

#[test]
fn exact_projection_frequency_is_the_modal_frequency() {
    for p in [table2(), tuned()] {
        let model = Eq13 { p };
        let modes = ok(modal_analysis(
            &model,
            &SVector::zeros(),
            &InputSample::zero(),
            &ModalOptions::default(),
        ));
        for (label, kind) in [
            ("lower-centre sway", SwayKind::LowerCentre),
            ("upper-centre sway", SwayKind::UpperCentre),
        ] {
            let Some(mode) = modes.find(label) else {
                panic!("no {label}: {modes:#?}");
            };
            let Some(sway) = mode.sway.as_ref() else {
                panic!("no sway radius");
            };
            let exact = ok(p.coefficients(SwayShape::from(sway), Projection::Exact));
            let literal = ok(p.coefficients(SwayShape::from(sway), Projection::Literal));
            let f_modal = mode.frequency_hz;
            let f_exact = exact.omega2() / (2.0 * PI);
            let f_literal = literal.omega2() / (2.0 * PI);
            println!(
                "k_z = {:.6e} N/m, {label}: rho = {:.6} m, modal {f_modal:.12} Hz, exact \
                 projection {f_exact:.12} Hz, literal (Eqs. 14/15) {f_literal:.6} Hz",
                p.k_z, sway.rho_m
            );
            assert!((f_exact - f_modal).abs() <= 1e-12 * f_modal);
            // The closed-form sway radius is the modal analysis's.
            let shape = ok(p.sway_shape(kind));
            assert!((shape.rho_m - sway.rho_m).abs() <= 1e-9 * sway.rho_m.abs());
            // The printed lever detunes the projected frequency.
            assert!((f_literal - f_modal).abs() > 1e-3 * f_modal);
        }
        // The bounce decouples: w1^2 = 4 k_z / M_c.
        let c = coefficients(&p, SwayKind::LowerCentre, Projection::Exact);
        let bounce = modes.find("bounce").map_or(f64::NAN, |m| m.frequency_hz);
        assert!((c.omega1() / (2.0 * PI) - bounce).abs() < 1e-12 * bounce);
    }
    let p = tuned();
    let c = coefficients(&p, SwayKind::LowerCentre, Projection::Exact);
    assert!(c.internal_detuning().abs() < 1e-9 * c.omega1());
}

#[test]
fn hand_written_jacobians_match_finite_differences() {
    let model = Eq13 { p: tuned() };
    let x = SVector::from([0.012, 0.05, 0.004, -0.03, 0.1, 0.02]);
    let u = InputSample::new(SVector::from([0.003]), SVector::from([0.02]));
    let j = model.jacobian(&x, &u);
    let ju = model.input_jacobian(&x, &u);
    for k in 0..6 {
        let h = 1e-7 * (1.0 + x[k].abs());
        let (mut xp, mut xm) = (x, x);
        xp[k] += h;
        xm[k] -= h;
        let fd = (model.rhs(&xp, &u) - model.rhs(&xm, &u)) / (2.0 * h);
        for i in 0..6 {
            assert!(
                (fd[i] - j[(i, k)]).abs() < 1e-6 * (1.0 + j[(i, k)].abs()),
                "({i},{k})"
            );
        }
    }
    let h = 1e-7;
    let up = InputSample::new(u.value.add_scalar(h), u.rate);
    let um = InputSample::new(u.value.add_scalar(-h), u.rate);
    let fd = (model.rhs(&x, &up) - model.rhs(&x, &um)) / (2.0 * h);
    assert!((fd - ju.value.column(0)).amax() < 1e-5);
    let up = InputSample::new(u.value, u.rate.add_scalar(h));
    let um = InputSample::new(u.value, u.rate.add_scalar(-h));
    let fd = (model.rhs(&x, &up) - model.rhs(&x, &um)) / (2.0 * h);
    assert!((fd - ju.rate.column(0)).amax() < 1e-5);
    // The energy's gradient is the stiffness force: dE/dq = -Q_spring.
    let e = |x: &SVector<f64, 6>| model.energy(x, &u);
    let mut v0 = x;
    v0[3] = 0.0;
    v0[4] = 0.0;
    v0[5] = 0.0;
    let acc = model.rhs(&v0, &InputSample::new(u.value, SVector::zeros()));
    let m = [model.p.m_c, model.p.m_c, model.p.j_cx];
    for k in 0..3 {
        let (mut xp, mut xm) = (v0, v0);
        xp[k] += h;
        xm[k] -= h;
        let grad = (e(&xp) - e(&xm)) / (2.0 * h);
        assert!(
            (grad + m[k] * acc[3 + k]).abs() < 1e-4 * (1.0 + grad.abs()),
            "{k}"
        );
    }
}

// ---------------------------------------------------------------------------
// (b) Steady states against RK4, (c) decay below the threshold
// ---------------------------------------------------------------------------

#[test]
fn mms_steady_states_match_rk4_at_the_bounce_frequency() {
    let p = tuned();
    let c = coefficients(&p, SwayKind::LowerCentre, Projection::Exact);
    let omega = c.omega1();
    for projection in [Projection::Exact, Projection::Literal] {
        let cc = coefficients(&p, SwayKind::LowerCentre, projection);
        for detuning in [Detuning::Consistent, Detuning::Literal] {
            let t = ok(mms_threshold(&cc, omega, detuning)).map_or(f64::NAN, |t| t.a0);
            println!(
                "MMS threshold, {projection:?} projection, {detuning:?} detuning: A0 = {:.4} mm",
                t * 1e3
            );
        }
    }
    let Some(threshold) = ok(mms_threshold(&c, omega, Detuning::Consistent)) else {
        panic!("no threshold");
    };
    let a0s = [
        1.2 * threshold.a0,
        2.0 * threshold.a0,
        3.0 * threshold.a0,
        0.008,
    ];
    let model = Eq13 { p };
    let options = SteadyOptions::default()
        .rk4(2e-3)
        .rel_tol(2e-6)
        .consecutive(5)
        .max_time(12000.0);
    let runs: Vec<_> = a0s
        .par_iter()
        .map(|&a0| {
            let st = ok(mms_steady_states(&c, omega, a0, Detuning::Consistent));
            let Some(coupled) = st.coupled.first().cloned() else {
                panic!("no coupled branch above the threshold");
            };
            // From the MMS state with the roll halved: the sway must grow
            // back to the steady state.
            let x0 = start_from(&coupled, &c, a0, omega, 0.5, 0.0);
            let r = ok(steady_response(
                &model,
                &forcing(a0, omega),
                0.0,
                &x0,
                &probes(),
                &options,
            ));
            (a0, st, coupled, r)
        })
        .collect();
    for (a0, st, mms, r) in &runs {
        assert!(r.is_converged(), "A0 = {a0}: {:?}", r.status);
        let (a1, a2, lat) = numerical(r);
        let est = second_order(&c, omega, mms.a1, mms.a2);
        println!(
            "A0 = {:.3} mm ({:.2} x threshold): MMS a1 = {:.3} mm, a2 = {:.5} rad, lateral = {:.1} mm \
             ({:?}, {:?}); RK4 a1 = {:.3} mm, a2 = {:.5} rad, lateral = {:.1} mm \
             (half peak-to-peak {:.3} mm, {:.5} rad, {:.1} mm; mean z {:.3} mm) after {:.0} s; \
             second-order estimates: a1 {:+.1} %, threshold {:+.1} %",
            a0 * 1e3,
            a0 / threshold.a0,
            mms.a1 * 1e3,
            mms.a2,
            mms.lateral * 1e3,
            mms.branch,
            mms.stability,
            a1 * 1e3,
            a2,
            lat * 1e3,
            r.last[0].half_peak_to_peak * 1e3,
            r.last[1].half_peak_to_peak,
            r.last[2].half_peak_to_peak * 1e3,
            r.last[0].mean * 1e3,
            r.t_end,
            100.0 * est.a1,
            100.0 * est.threshold,
        );
        assert_eq!(st.existence, CoupledExistence::One);
        assert!(mms.is_stable());
        // a1 saturates at (2 w2 / alpha3) sqrt(mu2^2 + S^2); the mean
        // bounce detunes the sway by est.a1 (second order).
        let tol_a1 = 1.5 * est.a1.abs() + 0.02;
        assert!((a1 / mms.a1 - 1.0).abs() < tol_a1, "a1: {a1} vs {}", mms.a1);
        // a2^2 grows with F - F_c: a relative error d of F_c gives about
        // d F_c / (2 (F - F_c)) in a2.
        let excess = a0 / threshold.a0 - 1.0;
        let tol_a2 = 1.5 * est.threshold.abs() / (2.0 * excess) + 0.03;
        assert!((a2 / mms.a2 - 1.0).abs() < tol_a2, "a2: {a2} vs {}", mms.a2);
        // The lateral motion follows the sway mode.
        assert!(
            (lat / (c.sway.rho_m * a2) - 1.0).abs() < 0.02,
            "{lat} vs rho a2"
        );
    }
    // The relative bounce saturates: from 1.2 to 3 times the threshold the
    // single-mode a1 would grow 2.5 times; the coupled a1 is constant at
    // first order and drifts only with the second-order detuning by the
    // mean bounce.
    let a1s: Vec<f64> = runs.iter().map(|r| numerical(&r.3).0).collect();
    let spread = a1s.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
        / a1s.iter().cloned().fold(f64::INFINITY, f64::min);
    let drift: Vec<f64> = runs
        .iter()
        .map(|r| second_order(&c, omega, r.2.a1, r.2.a2).a1)
        .collect();
    let expected = drift.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
        - drift.iter().cloned().fold(f64::INFINITY, f64::min);
    println!(
        "numerical coupled a1: max / min = {spread:.4} over a forcing ratio of 2.5 \
         (second-order estimate of the drift {:.1} %)",
        100.0 * expected
    );
    assert!(spread - 1.0 < 1.5 * expected + 0.02);
    assert!(spread < 1.3);
}

#[test]
fn below_the_threshold_the_roll_decays() {
    let p = tuned();
    let c = coefficients(&p, SwayKind::LowerCentre, Projection::Exact);
    let omega = c.omega1();
    let Some(threshold) = ok(mms_threshold(&c, omega, Detuning::Consistent)) else {
        panic!("no threshold");
    };
    let a0 = 0.8 * threshold.a0;
    let st = ok(mms_steady_states(&c, omega, a0, Detuning::Consistent));
    assert_eq!(st.existence, CoupledExistence::None);
    assert!(st.single.is_stable());
    let model = Eq13 { p };
    // On the single-mode response, with a small roll along the sway mode.
    let x0 = start_from(&st.single, &c, a0, omega, 1.0, 1e-3);
    let g = ok(envelope_growth(
        &model,
        &forcing(a0, omega),
        &x0,
        &probes(),
        1,
        600.0,
        100,
        &SteadyOptions::default().rk4(2e-3),
    ));
    let fl = ok(floquet(
        &model,
        &forcing(a0, omega).excitation,
        2.0 * PI / omega,
        &SVector::zeros(),
        &FloquetOptions::default(),
    ));
    let rate = g.rate.unwrap_or(f64::NAN);
    let mms_rate = st.single.max_real_part;
    let h = &g.response.history[1];
    println!(
        "A0 = {:.3} mm (0.8 x MMS threshold): roll envelope growth {rate:.6} 1/s \
         (Floquet {:.6} 1/s, MMS slow flow {mms_rate:.6} 1/s); roll amplitude {:.2e} -> {:.2e} rad",
        a0 * 1e3,
        fl.growth_rate,
        h[0],
        h[h.len() - 1]
    );
    assert!(rate < 0.0);
    assert!(h[h.len() - 1] < 0.5 * h[0]);
    // The envelope decays at the rate of the largest Floquet multiplier
    // (the fitted window starts after 400 s, when the faster sway
    // exponent has died out).
    assert!(
        (rate - fl.growth_rate).abs() < 2e-4,
        "{rate} vs {}",
        fl.growth_rate
    );
    // And the bounce is the single-mode one, within the second-order
    // backbone correction.
    let est = second_order(&c, omega, st.single.a1, 0.0);
    let a1 = g.response.last[0].first_harmonic;
    println!(
        "  single-mode a1: MMS {:.3} mm, RK4 {:.3} mm",
        st.single.a1 * 1e3,
        a1 * 1e3
    );
    assert!((a1 / st.single.a1 - 1.0).abs() < 1.5 * est.threshold.abs() + 0.02);
}

// ---------------------------------------------------------------------------
// (d) MMS threshold against Floquet
// ---------------------------------------------------------------------------

#[test]
fn mms_threshold_agrees_with_floquet() {
    let p = tuned();
    let c = coefficients(&p, SwayKind::LowerCentre, Projection::Exact);
    let model = Eq13 { p };
    let omega = c.omega1();
    let Some(mms) = ok(mms_threshold(&c, omega, Detuning::Consistent)) else {
        panic!("no threshold");
    };
    let t = ok(threshold_amplitude(
        &model,
        |a0| Harmonic {
            amplitude: a0,
            omega,
            phase: 0.0,
        },
        2.0 * PI / omega,
        &SVector::zeros(),
        0.5 * mms.a0,
        2.0 * mms.a0,
        &ThresholdOptions::default().relative_tolerance(1e-5),
    ));
    let Threshold::Found { amplitude, .. } = t else {
        panic!("{t:?}");
    };
    let est = second_order(&c, omega, mms.saturated_a1, 0.0);
    let corrected = mms.a0 * (1.0 + est.threshold);
    println!(
        "threshold at the bounce frequency: MMS {:.4} mm, Floquet {:.4} mm ({:+.2} %); \
         MMS with the second-order estimate {:.4} mm ({:+.2} %)",
        mms.a0 * 1e3,
        amplitude * 1e3,
        100.0 * (amplitude / mms.a0 - 1.0),
        corrected * 1e3,
        100.0 * (amplitude / corrected - 1.0),
    );
    // First order: within the leading second-order correction (times 1.5)
    // plus 2 %.
    assert!((amplitude / mms.a0 - 1.0).abs() < 1.5 * est.threshold.abs() + 0.02);
    // The correction explains most of the difference.
    assert!((amplitude / corrected - 1.0).abs() < (amplitude / mms.a0 - 1.0).abs());
}

// ---------------------------------------------------------------------------
// (e) Several coupled solutions: which one a run reaches
// ---------------------------------------------------------------------------

/// A weakly nonlinear case with a subcritical onset: half the span
/// (`b = 0.5 m`), an eighth of the vertical damping, `k_z` tuned so that
/// the bounce is twice the *upper*-centre sway (sway radius ~0.1 m, so
/// `alpha1 a1 / w1^2` stays near 0.03), excited 0.1 rad/s above the
/// bounce frequency, where `2 sigma1 S > mu1 mu2` (`P1 < 0`). On the
/// coupled branch `alpha2 a2^2 / (w1^2 a1) ~ 4 sigma1 / w1 = 0.02`.
fn subcritical() -> (CarBody, MmsCoefficients, f64) {
    let mut p = table2();
    p.b = 0.5;
    p.c_z = 1.25e3;
    let p = tune_kz(p, SwayKind::UpperCentre);
    let c = coefficients(&p, SwayKind::UpperCentre, Projection::Exact);
    let omega = c.omega1() + 0.1;
    (p, c, omega)
}

#[test]
fn coexisting_solutions_are_reached_as_their_stability_says() {
    let (p, c, omega) = subcritical();
    let Some(t) = ok(mms_threshold(&c, omega, Detuning::Consistent)) else {
        panic!("no threshold");
    };
    let Some(fold) = t.fold else {
        panic!("supercritical: {t:?}");
    };
    let a0 = (fold.a0 * t.a0).sqrt();
    let st = ok(mms_steady_states(&c, omega, a0, Detuning::Consistent));
    println!(
        "k_z = {:.4e} N/m, rho = {:.4} m, w1 = {:.4} rad/s, w = {omega:.4} rad/s; fold A0 = {:.3} mm, \
         threshold A0 = {:.3} mm; at A0 = {:.3} mm:",
        p.k_z,
        c.sway.rho_m,
        c.omega1(),
        fold.a0 * 1e3,
        t.a0 * 1e3,
        a0 * 1e3
    );
    for s in st.all() {
        println!(
            "  {:?}: a1 = {:.3} mm, a2 = {:.5} rad, {:?}, eigenvalues {:?}",
            s.branch,
            s.a1 * 1e3,
            s.a2,
            s.stability,
            s.eigenvalues
        );
    }
    assert_eq!(st.existence, CoupledExistence::Two);
    let plus = &st.coupled[0];
    let minus = &st.coupled[1];
    assert_eq!(plus.branch, SwayBranch::CoupledPlus);
    assert!(st.single.is_stable() && plus.is_stable());
    assert_eq!(minus.stability, SlowFlowStability::UnstableReal);
    let est = second_order(&c, omega, plus.a1, plus.a2);
    println!(
        "  second-order estimates at the + branch: a1 {:+.2} %",
        100.0 * est.a1
    );

    let model = Eq13 { p };
    let options = SteadyOptions::default()
        .rk4(2e-3)
        .rel_tol(2e-6)
        .consecutive(5)
        .max_time(4000.0);
    // Starts: the single-mode response with a small roll; the + solution;
    // the - solution (a saddle: left for either attractor), with 30 % more
    // roll (towards +) and 30 % less (towards the single-mode response).
    let starts = [
        (
            "single-mode + 1e-3 rad",
            start_from(&st.single, &c, a0, omega, 1.0, 1e-3),
        ),
        ("+ branch", start_from(plus, &c, a0, omega, 1.0, 0.0)),
        ("- branch", start_from(minus, &c, a0, omega, 1.0, 0.0)),
        (
            "- branch, roll x 1.3",
            start_from(minus, &c, a0, omega, 1.3, 0.0),
        ),
        (
            "- branch, roll x 0.7",
            start_from(minus, &c, a0, omega, 0.7, 0.0),
        ),
    ];
    let runs: Vec<(&str, SteadyResponse<6>)> = starts
        .par_iter()
        .map(|(name, x0)| {
            (
                *name,
                ok(steady_response(
                    &model,
                    &forcing(a0, omega),
                    0.0,
                    x0,
                    &probes(),
                    &options,
                )),
            )
        })
        .collect();
    let mut reached = Vec::new();
    for (name, r) in &runs {
        let (a1, a2, _) = numerical(r);
        // Which solution: nearest in (a1, a2), scaled by the + branch.
        let distance = |s: &MmsSteadyState| ((a1 - s.a1) / plus.a1).hypot((a2 - s.a2) / plus.a2);
        let nearest = st
            .all()
            .min_by(|x, y| distance(x).total_cmp(&distance(y)))
            .map(|s| s.branch);
        println!(
            "  from {name}: a1 = {:.3} mm, a2 = {:.5} rad after {:.0} s ({:?}) -> {nearest:?}",
            a1 * 1e3,
            a2,
            r.t_end,
            r.status
        );
        assert!(r.is_converged(), "{name}: {:?}", r.status);
        reached.push(nearest);
    }
    use SwayBranch::{CoupledMinus, CoupledPlus, SingleMode};
    assert_eq!(reached[0], Some(SingleMode));
    assert_eq!(reached[1], Some(CoupledPlus));
    assert_ne!(reached[2], Some(CoupledMinus));
    assert_eq!(reached[3], Some(CoupledPlus));
    assert_eq!(reached[4], Some(SingleMode));
    // The single-mode run has lost its roll; the + run holds the MMS
    // amplitudes within the second-order estimate.
    let (_, a2_single, _) = numerical(&runs[0].1);
    assert!(a2_single < 1e-6, "{a2_single}");
    let (a1, a2, _) = numerical(&runs[1].1);
    assert!(
        (a1 / plus.a1 - 1.0).abs() < 1.5 * est.a1.abs() + 0.02,
        "{a1}"
    );
    assert!((a2 / plus.a2 - 1.0).abs() < 0.1, "{a2}");
}

/// Amplitude sweeps up and down through the subcritical onset of
/// [`subcritical`]: going up, the single-mode response holds until the
/// threshold and then jumps to the sway; going down, the sway holds
/// below the threshold down to the fold and then drops: at an amplitude
/// between fold and threshold the two directions end on different
/// branches.
#[test]
fn amplitude_sweeps_show_the_hysteresis() {
    let (p, c, omega) = subcritical();
    let Some(t) = ok(mms_threshold(&c, omega, Detuning::Consistent)) else {
        panic!("no threshold");
    };
    let Some(fold) = t.fold else {
        panic!("supercritical");
    };
    let between = (fold.a0 * t.a0).sqrt();
    let values = [0.6 * fold.a0, between, 1.5 * t.a0];
    let model = Eq13 { p };
    let options = SteadyOptions::default()
        .rk4(2e-3)
        .rel_tol(1e-5)
        .consecutive(5)
        .max_time(6000.0);
    // Theta = y = 0 is invariant: the first point starts from rest with
    // the sway exactly zero and is re-seeded with a small roll along the
    // sway mode; later points keep what the previous one left.
    let rho = c.sway.rho_m;
    let reseed = Reseed::new(vec![(1, rho * 1e-4), (2, 1e-4), (4, 0.0), (5, 0.0)]);
    let branches = ok(steady_sweep(
        &model,
        &values,
        |a0| forcing(a0, omega),
        &SVector::zeros(),
        &probes(),
        &options,
        &[SweepDirection::Up, SweepDirection::Down],
        Some(&reseed),
    ));
    let roll = |pt: &SweepPoint<6>| pt.response.last[1].half_harmonic;
    for b in &branches {
        for pt in &b.points {
            println!(
                "{:?} A0 = {:.3} mm: a1 = {:.3} mm, a2 = {:.5} rad ({:?}{})",
                b.direction,
                pt.value * 1e3,
                pt.response.last[0].first_harmonic * 1e3,
                roll(pt),
                pt.response.status,
                if pt.reseeded { ", re-seeded" } else { "" }
            );
            assert!(pt.response.is_converged());
        }
    }
    let up = &branches[0].points;
    let down = &branches[1].points;
    assert!(up[0].reseeded && !up[1].reseeded && !up[2].reseeded);
    // Up: no sway, no sway, sway. Down: sway, sway, no sway.
    let swaying = |pt: &SweepPoint<6>| roll(pt) > 1e-3;
    assert_eq!(
        up.iter().map(swaying).collect::<Vec<_>>(),
        [false, false, true]
    );
    assert_eq!(
        down.iter().map(swaying).collect::<Vec<_>>(),
        [true, true, false]
    );
    // Same amplitude, different branches: the hysteresis.
    assert_eq!(up[1].value, down[1].value);
    assert!(roll(&down[1]) > 100.0 * roll(&up[1]).max(1e-12));
}
