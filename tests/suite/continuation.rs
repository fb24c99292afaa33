//! Continuation of the tuned 3-DOF car body's periodic responses against
//! the other methods of the project:
//!
//! - the period doubling of the amplitude response at the bounce
//!   frequency against the Floquet threshold of `carbody threshold
//!   --method floquet` (the same search, with its bisection tightened);
//! - the two period-doubling edges of the 2:1 tongue at 8 mm against the
//!   `|mu| = 1` crossing of the Floquet multipliers by bisection in
//!   frequency (what the stability chart resolves on its grid);
//! - the swaying branch after switching at the period doubling against
//!   the multiple-scales coupled solution and the RK4 steady state.

use std::f64::consts::PI;

use carbody::model_core::analysis::{
    continue_bifurcation, continue_orbits, floquet, mms_steady_states, orbit_at, steady_response,
    switch_at_period_doubling, threshold_amplitude, BifurcationKind, ContinuationOptions, Detuning,
    FloquetOptions, Forcing, Parameter, PeriodicForcing, Probe, Projection, SteadyOptions,
    StopReason, SwayKind, Threshold, ThresholdOptions,
};
use carbody::model_core::Harmonic;
use carbody::presets::three_dof;
use carbody::sway::{
    mms_coefficients, rolled_equilibrium, seeded_state, sway_mode, threshold, ThresholdMethod,
    ThresholdRequest,
};

/// The tuned bounce frequency (Hz), as `carbody modes --preset tuned`
/// prints it.
const F_BOUNCE: f64 = 1.0194130127711776;

fn ok<T, E: std::fmt::Display>(r: Result<T, E>) -> T {
    match r {
        Ok(v) => v,
        Err(e) => panic!("{e}"),
    }
}

fn harmonic(frequency_hz: f64, amplitude: f64) -> Harmonic {
    Harmonic::from_hz(amplitude, frequency_hz)
}

/// State indices of the 3-DOF.
const Z_C: usize = 0;
const Y_C: usize = 1;
const THETA_C: usize = 2;

#[test]
fn bounce_frequency_is_the_tuned_presets() {
    let model = ok(three_dof("tuned"));
    let sway = ok(sway_mode(&model, SwayKind::LowerCentre));
    assert!((sway.bounce_frequency_hz - F_BOUNCE).abs() < 1e-9 * F_BOUNCE);
}

/// Amplitude continuation at the bounce frequency: one period doubling,
/// at the Floquet threshold to `1e-6` relative. The threshold search
/// bisects to `1e-9` here (its default `1e-4` is the CLI's), with the
/// same RK4 of 256 steps per period, so the two differ only by their
/// stopping tolerances. Then the switch onto the period-2T branch: its
/// roll and lateral amplitudes at 10 mm against the RK4 steady state
/// (tolerance `1e-4` relative: the steady state is converged to `1e-7`
/// per window) and against the first-order multiple scales (a
/// first-order theory: the difference is reported, and bounded by 30 %
/// only as a check that the two describe the same coupled solution).
#[test]
fn amplitude_response_period_doubling_and_swaying_branch() {
    let model = ok(three_dof("tuned"));
    let guess = ok(rolled_equilibrium(&model, 1e-4));
    let options = ContinuationOptions::default();
    let started = std::time::Instant::now();
    let branch = ok(continue_orbits(
        &model,
        harmonic,
        Forcing::new(F_BOUNCE, 0.001),
        &Parameter::Amplitude,
        0.001,
        0.012,
        &guess,
        &options,
    ));
    let t_branch = started.elapsed();
    assert!(
        matches!(branch.stop, StopReason::RangeLeft { bound, .. } if bound == 0.012),
        "{:?}",
        branch.stop
    );
    let pds: Vec<_> = branch.of_kind(BifurcationKind::PeriodDoubling).collect();
    assert_eq!(pds.len(), 1, "{:?}", branch.bifurcations);
    let pd = pds[0];
    assert!(pd.located);
    assert!((pd.critical.re + 1.0).abs() < 1e-6 && pd.critical.im == 0.0);
    // On the invariant manifold theta = y = 0.
    assert!(pd.state[THETA_C].abs() < 1e-12 && pd.state[Y_C].abs() < 1e-12);

    let mut request = ThresholdRequest::new(ThresholdMethod::Floquet, F_BOUNCE);
    request.floquet = ThresholdOptions::default().relative_tolerance(1e-9);
    let floquet_threshold = ok(threshold(&model, &request))
        .threshold_amplitude_m
        .unwrap_or(f64::NAN);
    let sway = ok(sway_mode(&model, SwayKind::LowerCentre));
    let coefficients = ok(mms_coefficients(&model, &sway, Projection::Exact));
    let omega = 2.0 * PI * F_BOUNCE;
    let mms_threshold = ok(carbody::model_core::analysis::mms_threshold(
        &coefficients,
        omega,
        Detuning::Consistent,
    ))
    .map_or(f64::NAN, |t| t.a0);
    let rel = (pd.parameter - floquet_threshold) / floquet_threshold;
    println!(
        "3-DOF tuned at {F_BOUNCE} Hz: period doubling at {:.12} m, floquet threshold {:.12} m \
         (relative {rel:.2e}), multiple scales {:.6} m; {} points in {t_branch:?}",
        pd.parameter,
        floquet_threshold,
        mms_threshold,
        branch.points.len()
    );
    assert!(rel.abs() < 1e-6);
    // Stable below, unstable above.
    for p in &branch.points {
        assert_eq!(p.stable, p.parameter < pd.parameter, "{}", p.parameter);
    }

    // The swaying branch.
    let started = std::time::Instant::now();
    let swaying = ok(switch_at_period_doubling(
        &model, harmonic, &branch, pd, &options,
    ));
    let t_switch = started.elapsed();
    assert_eq!(swaying.period_multiple, 2);
    assert!(
        matches!(swaying.stop, StopReason::RangeLeft { bound, .. } if bound == 0.012),
        "{:?}",
        swaying.stop
    );
    let a = 0.010;
    let orbit = ok(orbit_at(&model, harmonic, &swaying, a, &options));
    assert!(orbit.stable, "{:?}", orbit.multipliers);
    let roll = orbit.measures[THETA_C].half_harmonic;
    let lateral = orbit.measures[Y_C].half_harmonic;
    let bounce = orbit.measures[Z_C].first_harmonic;
    assert!(roll > 1e-4, "{roll}");

    let states = ok(mms_steady_states(
        &coefficients,
        omega,
        a,
        Detuning::Consistent,
    ));
    let coupled = states
        .coupled
        .iter()
        .find(|s| s.is_stable())
        .cloned()
        .unwrap_or_else(|| panic!("no stable coupled solution at {a} m: {states:?}"));

    let forcing = PeriodicForcing::new(Harmonic::from_hz(a, F_BOUNCE), 1.0 / F_BOUNCE);
    let probes = [Probe::state(THETA_C), Probe::state(Y_C)];
    let steady = ok(steady_response(
        &model,
        &forcing,
        0.0,
        &seeded_state(&sway, 1e-4),
        &probes,
        &SteadyOptions::default()
            .rk4(2e-3)
            .rel_tol(1e-7)
            .consecutive(3)
            .min_time(200.0)
            .max_time(6000.0),
    ));
    assert!(steady.is_converged(), "{:?}", steady.status);
    let rk4_roll = steady.last[0].half_harmonic;
    let rk4_lateral = steady.last[1].half_harmonic;
    let d = |x: f64, y: f64| (x - y) / y;
    println!(
        "swaying branch at {a} m ({} points in {t_switch:?}): continuation roll {roll:.8e} rad, \
         lateral {lateral:.8e} m, bounce z_c {bounce:.6e} m; RK4 steady state roll \
         {rk4_roll:.8e} ({:+.2e}), lateral {rk4_lateral:.8e} ({:+.2e}) after {} s; multiple \
         scales roll {:.6e} ({:+.2e}), lateral {:.6e} ({:+.2e})",
        swaying.points.len(),
        d(rk4_roll, roll),
        d(rk4_lateral, lateral),
        steady.t_end,
        coupled.a2,
        d(coupled.a2, roll),
        coupled.lateral,
        d(coupled.lateral, lateral),
    );
    assert!(d(rk4_roll, roll).abs() < 1e-4);
    assert!(d(rk4_lateral, lateral).abs() < 1e-4);
    assert!(d(coupled.a2, roll).abs() < 0.3);
    assert!(d(coupled.lateral, lateral).abs() < 0.3);
}

/// Frequency continuation at 8 mm over 0.98-1.06 Hz: two period
/// doublings, the edges of the 2:1 tongue, where the largest Floquet
/// multiplier crosses 1. The crossing is bisected in frequency with
/// [`floquet`] to `1e-11` Hz (the same RK4 discretization): tolerance
/// `1e-8` relative.
#[test]
fn frequency_response_finds_both_tongue_edges() {
    let model = ok(three_dof("tuned"));
    let guess = ok(rolled_equilibrium(&model, 1e-4));
    let a = 0.008;
    let options = ContinuationOptions::default();
    let started = std::time::Instant::now();
    let branch = ok(continue_orbits(
        &model,
        harmonic,
        Forcing::new(0.98, a),
        &Parameter::Frequency,
        0.98,
        1.06,
        &guess,
        &options,
    ));
    let elapsed = started.elapsed();
    assert!(
        matches!(branch.stop, StopReason::RangeLeft { bound, .. } if bound == 1.06),
        "{:?}",
        branch.stop
    );
    let pds: Vec<_> = branch.of_kind(BifurcationKind::PeriodDoubling).collect();
    assert_eq!(pds.len(), 2, "{:?}", branch.bifurcations);
    let unstable = |f: f64| -> bool {
        let fl = ok(floquet(
            &model,
            &harmonic(f, a),
            1.0 / f,
            &guess,
            &FloquetOptions::default(),
        ));
        fl.max_modulus > 1.0
    };
    let centre = 0.5 * (pds[0].parameter + pds[1].parameter);
    assert!(unstable(centre));
    let bisect = |mut inside: f64, mut outside: f64| {
        assert!(unstable(inside) && !unstable(outside));
        while (inside - outside).abs() > 1e-11 {
            let mid = 0.5 * (inside + outside);
            if unstable(mid) {
                inside = mid;
            } else {
                outside = mid;
            }
        }
        0.5 * (inside + outside)
    };
    let edges = [bisect(centre, 0.98), bisect(centre, 1.06)];
    for (pd, edge) in pds.iter().zip(edges) {
        let rel = (pd.parameter - edge) / edge;
        println!(
            "8 mm tongue edge: period doubling at {:.12} Hz, floquet |mu| = 1 at {edge:.12} Hz \
             (relative {rel:.2e})",
            pd.parameter
        );
        assert!(rel.abs() < 1e-8);
        assert!((pd.critical.re + 1.0).abs() < 1e-6);
    }
    for p in &branch.points {
        let inside = p.parameter > pds[0].parameter && p.parameter < pds[1].parameter;
        assert_eq!(p.stable, !inside, "{} Hz", p.parameter);
    }
    println!(
        "8 mm frequency response: {} points, {} bifurcations in {elapsed:?}",
        branch.points.len(),
        branch.bifurcations.len()
    );
    // The swaying branches from both edges.
    for pd in &pds {
        let started = std::time::Instant::now();
        let swaying = ok(switch_at_period_doubling(
            &model, harmonic, &branch, pd, &options,
        ));
        let roll_max = swaying
            .points
            .iter()
            .map(|p| p.measures[THETA_C].half_harmonic)
            .fold(0.0, f64::max);
        let stable = swaying.points.iter().filter(|p| p.stable).count();
        println!(
            "swaying branch from {:.9} Hz: {} points ({stable} stable), largest roll {roll_max:.4e} \
             rad, bifurcations {:?}, stop {:?}, {:?}",
            pd.parameter,
            swaying.points.len(),
            swaying
                .bifurcations
                .iter()
                .map(|b| (b.kind, b.parameter))
                .collect::<Vec<_>>(),
            swaying.stop,
            started.elapsed()
        );
        match swaying.stop {
            StopReason::RangeLeft { .. } => {}
            // Back on the forced response at its other period doubling.
            // The rejoining point is a branch point of the period-2T
            // problem, where the corrector is singular and the parameter
            // quadratic in the arclength: it is an estimate, used here
            // only to tell which period doubling (they are 6e-3 apart).
            StopReason::Rejoined { parameter } => {
                let other = pds
                    .iter()
                    .find(|p| (p.parameter - pd.parameter).abs() > 1e-6);
                let other = other.map_or(f64::NAN, |p| p.parameter);
                println!(
                    "  rejoined at {parameter:.9} Hz, the other period doubling at {other:.9} Hz"
                );
                assert!(
                    (parameter - other).abs() < 1e-5 * other,
                    "rejoined at {parameter} Hz"
                );
            }
            ref other => panic!("{other:?}"),
        }
        assert!(roll_max > 1e-3);
    }
}

/// The 2:1 tongue as a curve: the period doubling of the amplitude
/// response at the bounce frequency continued in amplitude and frequency
/// (0.98-1.06 Hz, up to 12 mm). Every point of the curve lies on the
/// Floquet threshold at its frequency (the search of `carbody threshold
/// --method floquet`, bisected to `1e-9`): tolerance `1e-6` relative, as
/// for the single threshold.
#[test]
fn tongue_boundary_by_two_parameter_continuation() {
    let model = ok(three_dof("tuned"));
    let guess = ok(rolled_equilibrium(&model, 1e-4));
    let options = ContinuationOptions::default();
    let started = std::time::Instant::now();
    let branch = ok(continue_orbits(
        &model,
        harmonic,
        Forcing::new(F_BOUNCE, 0.001),
        &Parameter::Amplitude,
        0.001,
        0.012,
        &guess,
        &options,
    ));
    let pd = branch
        .of_kind(BifurcationKind::PeriodDoubling)
        .next()
        .cloned()
        .unwrap_or_else(|| panic!("no period doubling: {:?}", branch.bifurcations));
    let curve = ok(continue_bifurcation(
        &model,
        harmonic,
        &branch,
        &pd,
        &Parameter::Frequency,
        0.98,
        1.06,
        &options,
    ));
    let elapsed = started.elapsed();
    for stop in &curve.stops {
        assert!(matches!(stop, StopReason::RangeLeft { .. }), "{stop:?}");
    }
    let threshold_options = ThresholdOptions::default().relative_tolerance(1e-9);
    let mut worst = 0.0f64;
    let lowest = curve
        .points
        .iter()
        .min_by(|a, b| a.first.total_cmp(&b.first))
        .cloned()
        .unwrap_or_else(|| panic!("empty curve"));
    for p in &curve.points {
        let (a, f) = (p.first, p.second);
        assert!((p.critical.re + 1.0).abs() < 1e-6, "{:?}", p.critical);
        let t = ok(threshold_amplitude(
            &model,
            |x| harmonic(f, x),
            1.0 / f,
            &guess,
            0.0,
            0.05,
            &threshold_options,
        ));
        let Threshold::Found { amplitude, .. } = t else {
            panic!("{f} Hz: {t:?}");
        };
        let rel = (a - amplitude) / amplitude;
        worst = worst.max(rel.abs());
        assert!(
            rel.abs() < 1e-6,
            "{f} Hz: curve {a} m, floquet {amplitude} m"
        );
    }
    println!(
        "3-DOF tongue: {} points, from ({:.6} Hz, {:.4} m) to ({:.6} Hz, {:.4} m), lowest \
         {:.6} m at {:.6} Hz; largest relative difference to the floquet threshold {worst:.2e}; \
         stops {:?}; {elapsed:?}",
        curve.points.len(),
        curve.points[0].second,
        curve.points[0].first,
        curve.points[curve.points.len() - 1].second,
        curve.points[curve.points.len() - 1].first,
        lowest.first,
        lowest.second,
        curve.stops
    );
}
