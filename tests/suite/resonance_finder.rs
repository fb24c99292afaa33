//! The 2:1 resonance finder on the generated models: the 3-DOF presets
//! (the tuned one against the multiple-scales threshold of Eq. 39) and the
//! 10-DOF vehicle. Run with `--nocapture` to see the tables.

use carbody::model_core::analysis::{
    mms_threshold, modal_quadratics, stiffness_gradient_from_jacobian, AnalysisError, Detuning,
    InputPattern, MmsCoefficients, ModalOptions, ModalQuadratics, ParametricResonance, Projection,
    ResonanceOptions, ResonancePair, ResonanceTable, SwayKind, SwayShape,
};
use carbody::model_core::nalgebra::SVector;
use carbody::model_core::{InputSample, Model};
use carbody::models::{TenDof, ThreeDof};
use carbody::presets;
use carbody::sway::CarBodyParams;

use crate::common::ten_dof as hand;

fn ok<T>(r: Result<T, AnalysisError>) -> T {
    match r {
        Ok(v) => v,
        Err(e) => panic!("{e}"),
    }
}

fn three_dof(name: &str) -> ThreeDof {
    match presets::three_dof(name) {
        Ok(m) => m,
        Err(e) => panic!("{e}"),
    }
}

fn ten_dof(name: &str) -> TenDof {
    match presets::ten_dof(name) {
        Ok(m) => m,
        Err(e) => panic!("{e}"),
    }
}

fn at_rest<Mo, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
) -> ModalQuadratics<NQ, NX, NU>
where
    Mo: Model<NQ, NX, NU>,
{
    ok(modal_quadratics(
        model,
        &SVector::zeros(),
        &InputSample::zero(),
        &ModalOptions::default(),
    ))
}

/// The generated second derivatives against central differences of the
/// generated first derivatives, at a state away from rest; returns the
/// largest error relative to the largest entry.
fn gradient_error<Mo, const NQ: usize, const NX: usize, const NU: usize>(model: &Mo) -> f64
where
    Mo: Model<NQ, NX, NU>,
{
    let x = SVector::<f64, NX>::from_fn(|i, _| 1e-3 * ((i as f64 * 1.7).sin() + 0.3));
    let u = InputSample::new(
        SVector::from_fn(|l, _| 2e-3 * (l as f64 + 1.0).cos()),
        SVector::zeros(),
    );
    let fd = ok(stiffness_gradient_from_jacobian(model, &x, &u));
    let analytic = model.stiffness_gradient(&x, &u);
    let scale = analytic.iter().map(|m| m.amax()).fold(0.0, f64::max);
    let err = fd
        .iter()
        .zip(&analytic)
        .map(|(f, a)| (f - a).amax())
        .fold(0.0, f64::max);
    assert!(scale > 0.0, "no quadratic terms at all");
    err / scale
}

fn threshold_text(threshold: Option<f64>, why: impl std::fmt::Debug) -> String {
    match threshold {
        Some(a) if a < 1.0 => format!("{:.4} mm", a * 1e3),
        Some(a) => format!("{a:.4} m"),
        None => format!("none ({why:?})"),
    }
}

fn print_pair(p: &ResonancePair) {
    println!(
        "  {:<36} {:>7.4} Hz | {:<36} {:>7.4} Hz | w_a/w_b {:.4} | sigma2 {:+.4} rad/s | \
         S {:+.4} rad/s | alpha2 {:+.3e} alpha3 {:+.3e} | threshold {}",
        p.driver.label,
        p.driver.frequency_hz,
        p.parametric.label,
        p.parametric.frequency_hz,
        p.frequency_ratio,
        p.internal_detuning,
        p.detuning_sum,
        p.coefficients.alpha2,
        p.coefficients.alpha3,
        threshold_text(p.threshold, p.no_threshold)
    );
}

fn print_parametric(r: &ParametricResonance) {
    println!(
        "  full response: {:<36} {:>7.4} Hz | S {:+.4} rad/s | threshold {}",
        r.mode.label,
        r.mode.frequency_hz,
        r.detuning_sum,
        threshold_text(r.threshold, r.no_threshold)
    );
}

fn print_table(title: &str, t: &ResonanceTable, rows: usize) {
    match t.omega {
        Some(w) => println!(
            "{title} at {:.4} Hz ({} pairs):",
            w / (2.0 * std::f64::consts::PI),
            t.pairs.len()
        ),
        None => println!(
            "{title}, internal 2:1 pairs at w = w_a ({}):",
            t.pairs.len()
        ),
    }
    t.pairs.iter().take(rows).for_each(print_pair);
    t.parametric.iter().take(rows).for_each(print_parametric);
}

fn print_modes<const NQ: usize, const NX: usize, const NU: usize>(
    mq: &ModalQuadratics<NQ, NX, NU>,
) {
    for m in &mq.modes {
        println!(
            "  mode {}: {:<40} {:>8.4} Hz  mu = {:.4} 1/s  zeta = {:.4}",
            m.index, m.label, m.frequency_hz, m.modal_damping, m.damping_ratio
        );
    }
}

fn mode_index<const NQ: usize, const NX: usize, const NU: usize>(
    mq: &ModalQuadratics<NQ, NX, NU>,
    text: &str,
) -> usize {
    match mq.modes.iter().find(|m| m.label.contains(text)) {
        Some(m) => m.index,
        None => panic!("no `{text}` mode"),
    }
}

#[test]
fn three_dof_stiffness_gradient_matches_the_jacobian() {
    for name in ["paper", "tuned"] {
        let e = gradient_error(&three_dof(name));
        println!("3-DOF {name}: stiffness gradient vs FD of the jacobian: {e:.2e}");
        assert!(e < 1e-8, "{e}");
    }
}

/// The tuned 3-DOF: bounce / lower-centre sway first, with the threshold
/// of `mms_threshold` (exact projection) at the bounce frequency.
#[test]
fn three_dof_tuned_ranks_bounce_and_lower_sway_first() {
    let model = three_dof("tuned");
    let mq = at_rest(&model);
    println!("3-DOF tuned:");
    print_modes(&mq);
    let pattern = ok(InputPattern::named(&ThreeDof::INPUT_NAMES, "z0"));
    let options = ResonanceOptions::default();
    let internal = ok(mq.internal_resonances(&pattern, &options));
    print_table("3-DOF tuned", &internal, 10);
    let bounce = mode_index(&mq, "bounce");
    let lower = mode_index(&mq, "lower-centre sway");
    let w1 = mq.modes[bounce].omega;
    let at = ok(mq.resonances_at(w1, &pattern, &options));
    print_table("3-DOF tuned", &at, 10);

    for t in [&internal, &at] {
        let top = &t.pairs[0];
        assert_eq!((top.driver.index, top.parametric.index), (bounce, lower));
    }
    let params = CarBodyParams::from(&model.params);
    let phi = &mq.modes[lower].mass_normalized_shape;
    let c =
        ok(params.mms_coefficients(ok(SwayShape::from_rho(phi[1] / phi[2])), Projection::Exact));
    let mms = ok(mms_threshold(&c, w1, Detuning::Consistent)).map_or(f64::NAN, |t| t.a0);
    let found = at.pairs[0].threshold.unwrap_or(f64::NAN);
    println!(
        "threshold: finder {:.6} mm, mms_threshold {:.6} mm",
        found * 1e3,
        mms * 1e3
    );
    assert!((found - mms).abs() <= 1e-8 * mms, "{found} vs {mms}");
}

/// Eq. 16's coefficients from the mass-normalized modes of the generated
/// 3-DOF (`MmsCoefficients::from_modal_pair`) against the car body's
/// exact projection with the closed-form sway radius, for Table 2 and the
/// tuned preset and both sways: every coefficient, and the threshold in
/// base amplitude at the bounce frequency and off it, agree to 1e-12
/// relative (the modal route rounds differently: an eigensolver instead
/// of the closed-form roots).
#[test]
fn three_dof_modal_route_is_the_exact_projection() {
    for preset in ["paper", "tuned"] {
        let model = three_dof(preset);
        let mq = at_rest(&model);
        let params = CarBodyParams::from(&model.params);
        let bounce = mode_index(&mq, "bounce");
        for (label, kind) in [
            ("lower-centre sway", SwayKind::LowerCentre),
            ("upper-centre sway", SwayKind::UpperCentre),
        ] {
            let sway = mode_index(&mq, label);
            let modal = ok(MmsCoefficients::from_modal_pair(
                &mq,
                bounce,
                sway,
                &ThreeDof::ROLES,
            ));
            let exact = ok(params.mms_coefficients(ok(params.sway_shape(kind)), Projection::Exact));
            let pairs = [
                ("rho", modal.sway.rho_m, exact.sway.rho_m),
                ("modal inertia", modal.modal_inertia, exact.modal_inertia),
                ("mu1", modal.mu1, exact.mu1),
                ("omega1^2", modal.omega1_sq, exact.omega1_sq),
                ("alpha1", modal.alpha1, exact.alpha1),
                ("alpha2", modal.alpha2, exact.alpha2),
                ("mu2", modal.mu2, exact.mu2),
                ("omega2^2", modal.omega2_sq, exact.omega2_sq),
                ("alpha3", modal.alpha3, exact.alpha3),
            ];
            let mut worst = 0.0f64;
            for (name, m, e) in pairs {
                let rel = (m - e).abs() / e.abs();
                worst = worst.max(rel);
                assert!(
                    rel <= 1e-12,
                    "{preset} {label} {name}: {m:e} vs {e:e} ({rel:.2e})"
                );
            }
            assert_eq!(modal.sway.kind, kind);
            assert!(modal.lever_m.is_nan());
            let w1 = exact.omega1();
            for factor in [0.97, 1.0, 1.03] {
                let w = factor * w1;
                let t = |c: &MmsCoefficients| {
                    ok(mms_threshold(c, w, Detuning::Consistent)).map_or(f64::NAN, |t| t.a0)
                };
                let (a, b) = (t(&modal), t(&exact));
                let rel = (a - b).abs() / b;
                worst = worst.max(rel);
                assert!(
                    rel <= 1e-12,
                    "{preset} {label} w/w1 = {factor}: {a:e} vs {b:e}"
                );
            }
            println!("{preset}, {label}: largest relative difference {worst:.2e}");
        }
    }
}

#[test]
fn three_dof_paper_has_no_near_two_to_one_coupled_pair() {
    let model = three_dof("paper");
    let mq = at_rest(&model);
    println!("3-DOF paper:");
    print_modes(&mq);
    let pattern = InputPattern::in_phase();
    let options = ResonanceOptions::default();
    let internal = ok(mq.internal_resonances(&pattern, &options));
    print_table("3-DOF paper", &internal, 10);
    assert!(internal.pairs.iter().all(|p| p.threshold.is_none()));
    let bounce = mode_index(&mq, "bounce");
    let w1 = mq.modes[bounce].omega;
    let wide = options.frequency_tolerance(1.0);
    let at = ok(mq.resonances_at(w1, &pattern, &wide));
    print_table("3-DOF paper (frequency tolerance 1)", &at, 10);
    let top = &at.pairs[0];
    assert_eq!(top.driver.index, bounce);
    assert!(top.threshold.is_some_and(|a| a > 1.0), "{top:?}");
}

#[test]
fn ten_dof_stiffness_gradient_matches_the_jacobian() {
    for name in ["paper", "tuned"] {
        let e = gradient_error(&ten_dof(name));
        println!("10-DOF {name}: stiffness gradient vs FD of the jacobian: {e:.2e}");
        assert!(e < 1e-7, "{e}");
    }
}

/// The 10-DOF runs and reports its pairs: all four wheelsets in phase
/// (bounce) and the two bogies in anti-phase (pitch).
#[test]
fn ten_dof_reports_its_top_pairs() {
    for name in ["paper", "tuned"] {
        let model = ten_dof(name);
        let mq = at_rest(&model);
        println!("10-DOF {name}:");
        print_modes(&mq);
        let options = ResonanceOptions::default();
        let patterns = [
            ("in phase", InputPattern::in_phase()),
            (
                "bogies in anti-phase",
                ok(InputPattern::phased(
                    [1.0; 4],
                    [0.0, 0.0, std::f64::consts::PI, std::f64::consts::PI],
                )),
            ),
        ];
        for (label, pattern) in &patterns {
            let internal = ok(mq.internal_resonances(pattern, &options));
            print_table(&format!("10-DOF {name}, {label}"), &internal, 8);
            let ranked: Vec<Option<f64>> = internal.pairs.iter().map(|p| p.threshold).collect();
            assert!(ranked.windows(2).all(|w| match (w[0], w[1]) {
                (Some(x), Some(y)) => x <= y,
                (None, Some(_)) => false,
                _ => true,
            }));
            assert!(internal.pairs.iter().all(|p| {
                (p.frequency_ratio - 2.0).abs() < options.ratio_tolerance
                    && match p.threshold {
                        Some(a) => a.is_finite() && a >= 0.0,
                        None => p.no_threshold.is_some(),
                    }
            }));
            // The pairs are every pair of natural frequencies near 2:1:
            // against the frequencies of an eigen-solve of the hand-written
            // equations (`tests/suite/common/ten_dof.rs`), each matched to 1e-9
            // relative (both solve the same symmetric problem to some
            // 1e-13; the closest two modes, the bogies' 9.354 Hz pair, are
            // 2e-6 apart).
            let hand_hz = hand::natural_frequencies_hz(&model.params);
            let index = |f: f64| {
                hand_hz
                    .iter()
                    .position(|g| (g - f).abs() <= 1e-9 * g)
                    .unwrap_or_else(|| panic!("{f} Hz is no natural frequency: {hand_hz:?}"))
            };
            let reported: std::collections::BTreeSet<(usize, usize)> = internal
                .pairs
                .iter()
                .map(|p| {
                    (
                        index(p.driver.frequency_hz),
                        index(p.parametric.frequency_hz),
                    )
                })
                .collect();
            assert_eq!(reported.len(), internal.pairs.len(), "a pair twice");
            let want: std::collections::BTreeSet<(usize, usize)> = (0..hand_hz.len())
                .flat_map(|a| (0..hand_hz.len()).map(move |b| (a, b)))
                .filter(|&(a, b)| (hand_hz[a] / hand_hz[b] - 2.0).abs() < options.ratio_tolerance)
                .collect();
            assert!(!want.is_empty());
            assert_eq!(reported, want, "pairs near 2:1 of {hand_hz:?}");
            let bounce = mode_index(&mq, "car body bounce");
            let w = mq.modes[bounce].omega;
            let at = ok(mq.resonances_at(w, pattern, &options));
            print_table(&format!("10-DOF {name}, {label}"), &at, 8);
            // The lowest internal threshold, at its driver's frequency: the
            // pair against the full linear response.
            if let Some(top) = internal.pairs.first().filter(|p| p.threshold.is_some()) {
                let at = ok(mq.resonances_at(top.driver.omega, pattern, &options));
                print_table(&format!("10-DOF {name}, {label}"), &at, 8);
                let full = at
                    .parametric
                    .iter()
                    .find(|r| r.mode.index == top.parametric.index);
                assert!(full.is_some_and(|r| r.threshold.is_some()), "{at:#?}");
            }
        }
    }
}
