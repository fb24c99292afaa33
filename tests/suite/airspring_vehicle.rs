//! The 3-DOF car body on thermodynamic air springs against the 3-DOF on
//! quadratic springs, CI-sized: modes with the gas states, the reduced
//! model for Floquet analysis, the sway threshold against RK4 runs, and
//! the comparison end to end.

use carbody::airspring_vehicle::{
    air_vehicle_modes, compare, growth_check, sway_threshold, ComparisonOptions, GasModeKind,
    ReducedAirSpringVehicle,
};
use carbody::model_core::analysis::{
    continue_orbits, floquet, state_space_eigenvalues, threshold_amplitude, BifurcationKind,
    ContinuationOptions, FloquetOptions, Forcing, Parameter, StopReason, Threshold,
    ThresholdOptions,
};
use carbody::model_core::nalgebra::SVector;
use carbody::model_core::{Harmonic, InputSample, Model};
use carbody::models::ThreeDofAirSpring;
use carbody::presets;

fn ok<T, E: std::fmt::Display>(r: Result<T, E>) -> T {
    r.unwrap_or_else(|e| panic!("{e}"))
}

/// The excitation frequency near the tip of the air-spring model's
/// parametric tongue (Hz), 1.01 x twice its lower-centre sway frequency.
fn tongue_hz(model: &ThreeDofAirSpring) -> f64 {
    let modes = ok(air_vehicle_modes(model));
    let sway = modes.mode("lower-centre sway").expect("sway mode");
    1.01 * 2.0 * sway.frequency_hz
}

#[test]
fn modes_include_the_gas_states_and_match_the_closed_form_limits() {
    let model = ThreeDofAirSpring::default();
    let m = ok(air_vehicle_modes(&model));
    assert_eq!(m.eigenvalues.len(), 14);
    let count = |k: GasModeKind| m.gas.iter().filter(|g| g.kind == k).count();
    assert_eq!(count(GasModeKind::ConservedMass), 2);
    assert_eq!(count(GasModeKind::OrificeFlow), 2);
    assert_eq!(count(GasModeKind::HeatExchange), 4);
    let labels: Vec<&str> = m.mechanical.iter().map(|x| x.label.as_str()).collect();
    assert_eq!(
        labels,
        ["lower-centre sway", "bounce", "upper-centre sway"],
        "{m:?}"
    );
    for x in &m.mechanical {
        println!(
            "{}: {:.4} Hz, zeta {:.4}, rho {:?}",
            x.label, x.frequency_hz, x.damping_ratio, x.sway_radius_m
        );
    }

    // Independent limits from the air spring's parameters.
    let p = model.air.spring().params();
    let p0 = p.atmospheric_pressure + p.static_load / p.area;
    let gauge_area = (p0 - p.atmospheric_pressure) * p.area_rate;
    // Frozen gas states: closed main chamber at constant temperature.
    let frozen = p0 * p.area * p.area / p.volume_main + gauge_area;
    assert!((m.frozen_spring_stiffness_n_per_m - frozen).abs() < 1e-9 * frozen);
    // At rest the linearized orifice is wide open: the bounce sees main
    // chamber plus reservoir, nearly adiabatic at 0.6 Hz (thermal time
    // constants of seconds).
    let v = p.volume_main + p.volume_reservoir;
    let adiabatic = p.heat_capacity_ratio * p0 * p.area * p.area / v + gauge_area;
    let k_eq = m.equivalent_spring_stiffness_n_per_m;
    println!(
        "equivalent spring {k_eq:.0} N/m, combined adiabatic {adiabatic:.0} N/m, frozen {frozen:.0} N/m"
    );
    assert!((k_eq - adiabatic).abs() < 0.02 * adiabatic);
    // The frozen bounce frequency is far above the dynamic one.
    let bounce = m.mode("bounce").expect("bounce");
    let frozen_bounce = m
        .frozen
        .iter()
        .find(|f| f.label == "bounce")
        .expect("frozen bounce");
    assert!(frozen_bounce.frequency_hz > 1.5 * bounce.frequency_hz);
}

#[test]
fn the_reduced_model_has_no_neutral_multiplier_and_finds_the_tongue() {
    let full = ThreeDofAirSpring::default();
    let f = tongue_hz(&full);
    let reduced = ReducedAirSpringVehicle::new(full);
    let mut guess = reduced.rest_state();
    guess[2] = 1e-4;
    let opts = FloquetOptions::default();
    let below = ok(floquet(
        &reduced,
        &Harmonic::from_hz(0.03, f),
        1.0 / f,
        &guess,
        &opts,
    ));
    println!(
        "{f:.4} Hz, 30 mm: largest |multiplier| {:.6}",
        below.max_modulus
    );
    assert!(below.is_stable());
    // No multiplier is held at 1 by a conserved quantity.
    assert!(below
        .multipliers
        .iter()
        .all(|m| (m.modulus - 1.0).abs() > 1e-3));
    // The orbit stays on the invariant manifold theta = y = 0.
    assert!(below.orbit.x0[1].abs() < 1e-9 && below.orbit.x0[2].abs() < 1e-9);
}

#[test]
fn the_floquet_threshold_agrees_with_rk4_runs_of_the_full_model() {
    let full = ThreeDofAirSpring::default();
    let f = tongue_hz(&full);
    let reduced = ReducedAirSpringVehicle::new(full.clone());
    let opts = ComparisonOptions {
        relative_tolerance: 1e-2,
        cross_check_duration_s: 150.0,
        ..ComparisonOptions::quick()
    };
    let t = ok(sway_threshold(&reduced, "test", f, &opts));
    let Threshold::Found {
        amplitude,
        lower,
        upper,
        ..
    } = t.outcome
    else {
        panic!("{t:?}");
    };
    println!(
        "air-spring threshold at {f:.4} Hz: {:.2} mm, relative bounce {:?} m",
        1e3 * amplitude,
        t.relative_bounce_m
    );
    assert!((0.035..0.055).contains(&amplitude), "{amplitude}");
    // The threshold needs a large secondary deflection.
    assert!(t.relative_bounce_m.is_some_and(|d| d > 0.1));
    for a in [0.9 * lower, 1.15 * upper] {
        let g = ok(growth_check(&reduced, &full, f, a, &opts));
        let rk4 = g.rk4_growth_per_s.expect("fitted");
        println!(
            "{:.2} mm: Floquet {:+.6}/s, RK4 {rk4:+.6}/s",
            1e3 * a,
            g.floquet_growth_per_s
        );
        assert_eq!(rk4 > 0.0, a > amplitude);
        assert!((rk4 - g.floquet_growth_per_s).abs() < 0.05 * g.floquet_growth_per_s.abs() + 1e-4);
    }
}

#[test]
fn the_quadratic_tuned_model_is_far_more_sensitive() {
    let tuned = ok(presets::three_dof("tuned"));
    let (_, ws) = presets::bounce_and_lower_sway(&tuned).expect("modes");
    let f = 2.0 * ws / (2.0 * std::f64::consts::PI);
    let t = ok(sway_threshold(
        &tuned,
        "2 f_sway",
        f,
        &ComparisonOptions::quick(),
    ));
    let a = t.amplitude().expect("found");
    println!("quadratic tuned threshold at {f:.4} Hz: {:.3} mm", 1e3 * a);
    assert!((0.003..0.006).contains(&a), "{a}");
}

#[test]
fn the_comparison_runs_end_to_end() {
    let opts = ComparisonOptions {
        tongue_ratios: vec![1.01],
        cross_check_ratios: vec![1.15],
        cross_check_duration_s: 100.0,
        steady_amplitudes_m: vec![0.01],
        steady_max_time_s: 200.0,
        relative_tolerance: 2e-2,
        ..ComparisonOptions::quick()
    };
    let quadratic = [("paper", ok(presets::three_dof("paper")))];
    let c = ok(compare(&ThreeDofAirSpring::default(), &quadratic, &opts));
    assert_eq!(c.air.name, "air spring");
    let at: Vec<&str> = c.air.thresholds.iter().map(|t| t.at.as_str()).collect();
    assert_eq!(at, ["2 f_sway", "f_bounce", "scan"]);
    assert!((c.air.thresholds[0].frequency_hz - 2.0 * c.air.lower_sway_hz).abs() < 1e-12);
    // At exactly 2 f_sway (rest) nothing is unstable up to 60 mm; at
    // 1.01 x that, it is.
    assert!(matches!(
        c.air.thresholds[0].outcome,
        Threshold::NoneBelow { .. }
    ));
    assert!(c.air.lowest().is_some_and(|t| t.at == "scan"));
    assert_eq!(c.air.cross_checks.len(), 1);
    assert_eq!(c.air.steady.len(), 1);
    let s = &c.air.steady[0];
    // 10 mm: the sway decays, the bounce is amplified.
    assert!(s.lateral_m < 1e-6 && s.relative_bounce_m > 0.01, "{s:?}");
    // The `paper` quadratic preset has no threshold in range either.
    assert!(c.quadratic[0].lowest().is_none());
    assert!(c.quadratic[0].cross_checks.is_empty());
    assert_eq!(c.quadratic[0].steady.len(), 1);
    let json = serde_json::to_value(&c).expect("serializes");
    assert!(json["air_modes"]["mechanical"].is_array());
}

/// The air spring's default static load is a quarter of the paper's car
/// body weight (Table 2), which model-core no longer names.
#[test]
fn the_default_static_load_is_a_quarter_of_the_car_body_weight() {
    let p = presets::three_dof("paper").expect("paper preset").params;
    let load = carbody::model_core::airspring::AirSpringParams::default().static_load;
    assert_eq!(load, p.m_c * p.g / 4.0, "{load} vs {}", p.m_c * p.g / 4.0);
}

/// The generic `modes` of `three-dof-air` linearises the full 14-state
/// model about its rest state (gas masses and temperatures at their rest
/// values: a search from the zero state would divide by zero gas mass).
/// Its damped mechanical modes must be those of `air_vehicle_modes`,
/// which classifies the eigenvectors of the same model's state matrix by
/// their gas and mechanical parts: the damped frequency `Im lambda / 2 pi`
/// and the damping ratio `-Re lambda / |lambda|`. Both solve the same
/// 14 x 14 eigenproblem, so 1e-9 relative covers the rounding of the two
/// paths. The generic `frequency_hz` of this model with internal states
/// is the undamped frequency `|lambda| / 2 pi` of the same eigenvalue
/// (the frozen-gas `(M, K)` frequency, which leaves the gas states'
/// stiffness out, is kept apart as `frozen_frequency_hz`, equal to the
/// reference's frozen modes), and the 2:1 check uses it.
#[test]
fn the_generic_modes_of_three_dof_air_are_its_state_matrix_modes() {
    let generic = crate::cli_support::json(&[
        "modes",
        "--model",
        "three-dof-air",
        "--preset",
        "paper",
        "--format",
        "json",
    ]);
    let reference = ok(air_vehicle_modes(&ThreeDofAirSpring::default()));
    let modes = generic["modes"].as_array().expect("modes");
    assert_eq!(modes.len(), reference.mechanical.len());
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs();
    for m in &reference.mechanical {
        let g = modes
            .iter()
            .find(|g| {
                g["damped_frequency_hz"]
                    .as_f64()
                    .is_some_and(|fd| close(fd, m.damped_frequency_hz))
            })
            .unwrap_or_else(|| panic!("{} not among {modes:?}", m.label));
        let zeta = g["damping_ratio"].as_f64().expect("zeta");
        assert!(
            close(zeta, m.damping_ratio),
            "{}: {zeta} vs {}",
            m.label,
            m.damping_ratio
        );
        assert!(
            g["label"].as_str().is_some_and(|l| l.ends_with(&m.label)),
            "{} labelled {}",
            m.label,
            g["label"]
        );
        let f = g["frequency_hz"].as_f64().expect("frequency");
        let [re, im] = m.eigenvalue;
        let undamped = re.hypot(im) / (2.0 * std::f64::consts::PI);
        assert!(
            close(f, undamped),
            "{}: {f} vs |lambda| / 2 pi {undamped}",
            m.label
        );
        assert!(close(f, m.frequency_hz));
        let frozen = g["frozen_frequency_hz"].as_f64().expect("frozen frequency");
        let expected = reference
            .frozen
            .iter()
            .find(|z| z.label == m.label)
            .map(|z| z.frequency_hz)
            .expect("a frozen mode of that label");
        assert!(
            close(frozen, expected),
            "{}: {frozen} vs {expected}",
            m.label
        );
    }
    let frequencies: Vec<f64> = modes
        .iter()
        .map(|g| g["frequency_hz"].as_f64().expect("f"))
        .collect();
    assert!(
        frequencies.windows(2).all(|w| w[0] <= w[1]),
        "{frequencies:?}"
    );
    let two = &generic["two_to_one"];
    let bounce = reference.mode("bounce").expect("bounce").frequency_hz;
    let sway = reference
        .mode("lower-centre sway")
        .expect("sway")
        .frequency_hz;
    assert!(
        close(two["bounce_hz"].as_f64().expect("bounce"), bounce),
        "{two}"
    );
    assert!(
        close(two["ratio"].as_f64().expect("ratio"), bounce / sway),
        "{two}"
    );
}

#[test]
fn the_reduction_keeps_the_dynamics_and_drops_the_conserved_masses() {
    let full = ThreeDofAirSpring::default();
    let red = ReducedAirSpringVehicle::new(full.clone());
    let mut x = full.rest_state();
    x[0] = 0.01;
    x[2] = 0.003;
    x[6] *= 1.001;
    x[8] -= x[6] - full.rest_state()[6];
    x[9] += 2.0;
    let u = InputSample::new(SVector::from([0.004]), SVector::from([0.02]));
    let xr = ReducedAirSpringVehicle::reduce(&x);
    let back = red.expand(&xr);
    assert!((back - x).amax() < 1e-15);
    let f = full.rhs(&x, &u);
    assert_eq!(red.rhs(&xr, &u), ReducedAirSpringVehicle::reduce(&f));
    // The Jacobian against central differences of the reduced rhs.
    let j = red.jacobian(&xr, &u);
    for c in 0..12 {
        let h = 1e-7 * xr[c].abs().max(1e-2);
        let mut p = xr;
        p[c] += h;
        let mut m = xr;
        m[c] -= h;
        let fd = (red.rhs(&p, &u) - red.rhs(&m, &u)) / (2.0 * h);
        let scale = fd.amax().max(j.column(c).amax()).max(1e-9);
        for r in 0..12 {
            assert!(
                (j[(r, c)] - fd[r]).abs() <= 1e-5 * scale,
                "({r}, {c}): {} vs {}",
                j[(r, c)],
                fd[r]
            );
        }
    }
    assert_eq!(
        <ReducedAirSpringVehicle as Model<3, 12, 1>>::STATE_NAMES[8],
        "air_spring.0.t_res"
    );
    // No zero eigenvalue is left at rest.
    let l = state_space_eigenvalues(&red.jacobian(&red.rest_state(), &InputSample::zero()))
        .unwrap_or_default();
    assert_eq!(l.len(), 12);
    assert!(l.iter().all(|l| l.norm() > 1e-3), "{l:?}");
}

/// The 14-state model's Floquet analysis, which finds its two conserved
/// gas masses as linear invariants, against that of
/// [`ReducedAirSpringVehicle`], where the reservoir masses are eliminated
/// by hand (12 states, no invariant): the same periodic orbit, the same
/// 12 multipliers (the two exactly 1 of the conserved masses reported
/// apart) and the same sway threshold. Both integrate the same discrete
/// RK4 map (a linear elimination commutes with the Runge-Kutta stages),
/// so the agreement is to the rounding and the shooting tolerance.
#[test]
fn the_floquet_analysis_of_three_dof_air_is_that_of_its_reduction() {
    let full = ThreeDofAirSpring::default();
    let reduced = ReducedAirSpringVehicle::new(full.clone());
    let frequency_hz = 1.0202;
    let period = 1.0 / frequency_hz;
    let mut guess = full.rest_state();
    guess[2] += 1e-4;
    let options = FloquetOptions::default();
    let excitation = Harmonic::from_hz(0.03, frequency_hz);
    let a = ok(floquet(&full, &excitation, period, &guess, &options));
    let b = ok(floquet(
        &reduced,
        &excitation,
        period,
        &ReducedAirSpringVehicle::reduce(&guess),
        &options,
    ));
    assert_eq!(a.orbit.steps_per_period, b.orbit.steps_per_period);
    assert_eq!(a.invariants.len(), 2);
    assert!(b.invariants.is_empty());
    let orbit = reduced.expand(&b.orbit.x0);
    assert!(
        (a.orbit.x0 - orbit).amax() <= 1e-9 * orbit.amax(),
        "{:?}",
        a.orbit.x0 - orbit
    );
    assert_eq!(a.multipliers.len(), 12);
    for (p, q) in a.multipliers.iter().zip(&b.multipliers) {
        assert!((p.modulus - q.modulus).abs() < 1e-9, "{p:?} vs {q:?}");
    }
    assert!((a.max_modulus - b.max_modulus).abs() < 1e-12 + 1e-9);
    assert!(a.is_stable(), "{}", a.max_modulus);
    for t in &a.trivial_multipliers {
        assert!((t.re - 1.0).abs() < 1e-10 && t.im.abs() < 1e-10, "{t:?}");
    }

    let options = ThresholdOptions::default();
    let family = |amplitude: f64| Harmonic::from_hz(amplitude, frequency_hz);
    let found = |t: Threshold| match t {
        Threshold::Found { amplitude, .. } => amplitude,
        other => panic!("{other:?}"),
    };
    let t_full = found(ok(threshold_amplitude(
        &full, family, period, &guess, 0.0, 0.049, &options,
    )));
    let t_reduced = found(ok(threshold_amplitude(
        &reduced,
        family,
        period,
        &ReducedAirSpringVehicle::reduce(&guess),
        0.0,
        0.049,
        &options,
    )));
    println!(
        "three-dof-air at {frequency_hz} Hz: threshold {t_full} m (14 states), {t_reduced} m (12)"
    );
    assert!(
        (t_full - t_reduced).abs() <= 1e-9 * t_reduced,
        "{t_full} vs {t_reduced}"
    );
}

/// Continuation in the amplitude at 1.0202 Hz across the sway threshold:
/// the shooting keeps the two gas masses on their levels, the multipliers
/// are those of the invariant subspace (the two of the masses, 1, apart),
/// no fold shows, and the period doubling is where the Floquet analysis
/// of the same discrete map has the multiplier -1 (to `1e-8`), at 256
/// and at 512 RK4 steps per period,, within
/// `0.5 %` of the Floquet threshold found by bisection. That tolerance is
/// the model's, not the location's: the largest multiplier modulus is
/// not monotonic in the amplitude near the threshold (steps of a few
/// `1e-4` between amplitudes `2e-5` m apart, at 256 to 1024 RK4 steps per
/// period, from the kink of the orifice-flow regularisation), so
/// `|mu| = 1` is crossed several times within about 0.1 mm; the
/// continuation locates one crossing, the bisection another.
#[test]
fn continuation_of_three_dof_air_finds_the_floquet_threshold() {
    let full = ThreeDofAirSpring::default();
    let frequency_hz = 1.0202;
    let mut guess = full.rest_state();
    guess[2] += 1e-4;
    let family = |f: f64, a: f64| Harmonic::from_hz(a, f);
    for steps in [256, 512] {
        check_continuation_of_three_dof_air(&full, family, frequency_hz, &guess, steps);
    }
}

fn check_continuation_of_three_dof_air(
    full: &ThreeDofAirSpring,
    family: impl Fn(f64, f64) -> Harmonic + Copy,
    frequency_hz: f64,
    guess: &SVector<f64, 14>,
    steps: usize,
) {
    let period = 1.0 / frequency_hz;
    let started = std::time::Instant::now();
    let branch = ok(continue_orbits(
        full,
        family,
        Forcing::new(frequency_hz, 0.03),
        &Parameter::Amplitude,
        0.03,
        0.06,
        guess,
        &ContinuationOptions::default().steps_per_period(steps),
    ));
    let elapsed = started.elapsed();
    assert!(
        matches!(&branch.stop, StopReason::RangeLeft { bound, .. } if *bound == 0.06),
        "{:?}",
        branch.stop
    );
    assert_eq!(
        branch.of_kind(BifurcationKind::Fold).count(),
        0,
        "{:?}",
        branch.bifurcations
    );
    // Each spring's gas mass, bag plus reservoir.
    let names = <ThreeDofAirSpring as Model<3, 14, 1>>::STATE_NAMES;
    let masses: Vec<usize> = (0..14)
        .filter(|&i| names[i].ends_with(".m_main") || names[i].ends_with(".m_res"))
        .collect();
    assert_eq!(masses.len(), 4, "{names:?}");
    let levels = |x: &[f64]| [x[masses[0]] + x[masses[1]], x[masses[2]] + x[masses[3]]];
    let start = levels(guess.as_slice());
    for p in &branch.points {
        assert_eq!(p.multipliers.len(), 12);
        assert_eq!(p.trivial_multipliers.len(), 2);
        for t in &p.trivial_multipliers {
            assert!((t.re - 1.0).abs() < 1e-10 && t.im.abs() < 1e-10, "{t:?}");
        }
        let l = levels(&p.state);
        for k in 0..2 {
            assert!(
                (l[k] - start[k]).abs() < 1e-12 * start[k],
                "{l:?} vs {start:?}"
            );
        }
    }
    let pd = branch
        .of_kind(BifurcationKind::PeriodDoubling)
        .next()
        .expect("a period doubling");
    assert!(pd.located);
    assert!((pd.critical.re + 1.0).abs() < 1e-6, "{:?}", pd.critical);
    let floquet_options = FloquetOptions::default().steps_per_period(steps);
    let there = ok(floquet(
        full,
        &Harmonic::from_hz(pd.parameter, frequency_hz),
        period,
        guess,
        &floquet_options,
    ));
    assert!(
        (there.max_modulus - 1.0).abs() < 1e-8,
        "{:?}",
        there.multipliers[0]
    );
    assert!((there.orbit.x0 - SVector::<f64, 14>::from_column_slice(&pd.state)).amax() < 1e-6);
    let threshold = match ok(threshold_amplitude(
        full,
        |amplitude: f64| Harmonic::from_hz(amplitude, frequency_hz),
        period,
        guess,
        0.0,
        0.049,
        &ThresholdOptions::default().floquet(floquet_options),
    )) {
        Threshold::Found { amplitude, .. } => amplitude,
        other => panic!("{other:?}"),
    };
    println!(
        "three-dof-air at {frequency_hz} Hz, {steps} steps per period: period doubling at {:.6} mm (multiplier {:.12}, \
         floquet there {:.12}), floquet threshold {:.6} mm; {} points, {elapsed:?}",
        1e3 * pd.parameter,
        pd.critical.re,
        there.multipliers[0].re,
        1e3 * threshold,
        branch.points.len()
    );
    assert!(
        (pd.parameter - threshold).abs() < 5e-3 * threshold,
        "{} vs {threshold}",
        pd.parameter
    );
}
