//! The 2:1 resonance finder on the hand-written 3-DOF car body of Eq. 13:
//! the stiffness gradient against finite differences of the Jacobian,
//! the modal coefficients against Eq. 16 of the exact projection, the
//! ranking and the threshold against `mms_threshold`, and a model without
//! quadratic terms.

use model_core::analysis::{
    mms_threshold, modal_quadratics, stiffness_gradient_from_jacobian, Detuning, InputPattern,
    MmsCoefficients, ModalOptions, ModalQuadratics, NoThreshold, Projection, ResonanceOptions,
    ResonancePair, SwayKind, SwayShape,
};
use model_core::nalgebra::{SMatrix, SVector};
use model_core::{InputSample, Model, Roles};

use crate::common::{ok, table2, tune_kz, CarBody, Eq13};

/// The Table 2 car body tuned to 2:1 on its lower-centre sway.
fn tuned() -> CarBody {
    tune_kz(table2(), SwayKind::LowerCentre)
}

fn quadratics(p: CarBody) -> ModalQuadratics<3, 6, 1> {
    ok(modal_quadratics(
        &Eq13 { p },
        &SVector::zeros(),
        &InputSample::zero(),
        &ModalOptions::default(),
    ))
}

fn z0() -> InputPattern<1> {
    ok(InputPattern::named(&Eq13::INPUT_NAMES, "z0"))
}

/// Index of the first mode whose label contains `text`.
fn mode(mq: &ModalQuadratics<3, 6, 1>, text: &str) -> usize {
    match mq.modes.iter().find(|m| m.label.contains(text)) {
        Some(m) => m.index,
        None => panic!("no `{text}` mode: {:#?}", mq.modes),
    }
}

/// The Eq. 16 coefficients of the exact projection on the sway mode `b`
/// of the finder's modes.
fn exact_projection(mq: &ModalQuadratics<3, 6, 1>, p: &CarBody, b: usize) -> MmsCoefficients {
    let phi = &mq.modes[b].mass_normalized_shape;
    let shape = ok(SwayShape::from_rho(phi[1] / phi[2]));
    ok(p.coefficients(shape, Projection::Exact))
}

fn print_pair(p: &ResonancePair) {
    println!(
        "  {:<28} {:>7.4} Hz  x  {:<28} {:>7.4} Hz  ratio {:.4}  sigma2 {:+.4} rad/s  \
         alpha2 {:.4e}  alpha3 {:.4e}  threshold {}",
        p.driver.label,
        p.driver.frequency_hz,
        p.parametric.label,
        p.parametric.frequency_hz,
        p.frequency_ratio,
        p.internal_detuning,
        p.coefficients.alpha2,
        p.coefficients.alpha3,
        match (p.threshold, p.no_threshold) {
            (Some(a), _) => format!("{:.4} mm", a * 1e3),
            (None, why) => format!("none ({why:?})"),
        }
    );
}

// ---------------------------------------------------------------------------
// Tests
// ---------------------------------------------------------------------------

/// [`Eq13`] without its analytic `stiffness_gradient`, so that the
/// trait's default (central differences of `linear_mck`) runs.
struct DefaultGradient(Eq13);

impl Model<3, 6, 1> for DefaultGradient {
    type Params = <Eq13 as Model<3, 6, 1>>::Params;
    const NAME: &'static str = "Eq13 with the default stiffness gradient";
    const DOF_NAMES: [&'static str; 3] = Eq13::DOF_NAMES;
    const STATE_NAMES: [&'static str; 6] = Eq13::STATE_NAMES;
    const INPUT_NAMES: [&'static str; 1] = Eq13::INPUT_NAMES;
    const PARAMS: &'static [model_core::ParamInfo] = Eq13::PARAMS;

    fn params(&self) -> &Self::Params {
        self.0.params()
    }
    fn params_mut(&mut self) -> &mut Self::Params {
        self.0.params_mut()
    }
    fn param(&self, name: &str) -> Result<f64, model_core::ParamError> {
        self.0.param(name)
    }
    fn set_param(&mut self, name: &str, value: f64) -> Result<(), model_core::ParamError> {
        self.0.set_param(name, value)
    }
    fn rhs(&self, x: &SVector<f64, 6>, u: &InputSample<1>) -> SVector<f64, 6> {
        self.0.rhs(x, u)
    }
    fn jacobian(&self, x: &SVector<f64, 6>, u: &InputSample<1>) -> SMatrix<f64, 6, 6> {
        self.0.jacobian(x, u)
    }
    fn input_jacobian(
        &self,
        x: &SVector<f64, 6>,
        u: &InputSample<1>,
    ) -> model_core::InputJacobian<6, 1> {
        self.0.input_jacobian(x, u)
    }
    fn mass_matrix(&self, x: &SVector<f64, 6>) -> SMatrix<f64, 3, 3> {
        self.0.mass_matrix(x)
    }
    fn linear_mck(&self, x: &SVector<f64, 6>, u: &InputSample<1>) -> model_core::LinearMck<3> {
        self.0.linear_mck(x, u)
    }
    fn energy(&self, x: &SVector<f64, 6>, u: &InputSample<1>) -> f64 {
        self.0.energy(x, u)
    }
}

/// The trait's default `stiffness_gradient` against the closed form of
/// Eq. 13 (`dK/dz`: `K_zz = 8 a`, `K_theta theta = 8 a b^2`; `dK/dtheta`:
/// `K_z theta = K_theta z = 8 a b^2`; `dK/dy = 0`), written here from the
/// equation, at a state away from rest.
#[test]
fn the_default_stiffness_gradient_matches_the_closed_form() {
    let p = tuned();
    let model = DefaultGradient(Eq13 { p });
    let x = SVector::from([0.012, -0.03, 0.004, 0.1, -0.2, 0.05]);
    let u = InputSample::new(SVector::from([0.003]), SVector::from([0.02]));
    let got = model.stiffness_gradient(&x, &u);
    let ab2 = 8.0 * p.a * p.b * p.b;
    let mut want = [SMatrix::<f64, 3, 3>::zeros(); 3];
    want[0][(0, 0)] = 8.0 * p.a;
    want[0][(2, 2)] = ab2;
    want[2][(0, 2)] = ab2;
    want[2][(2, 0)] = ab2;
    // K is linear in q, so the central difference is exact but for
    // rounding: |K| ~ 4 k_z b^2 ~ 2e6 N/m rounded to 2.2e-16 relative and
    // divided by 2 h = 2e-6 gives some 1e-3, against entries of
    // 8 a b^2 ~ 3e7: 1e-9 of the scale bounds it with a margin of 100.
    let scale = ab2;
    for k in 0..3 {
        let err = (got[k] - want[k]).amax();
        assert!(err <= 1e-9 * scale, "dK/dq_{k}: {} vs {}", got[k], want[k]);
    }
    // The resonance finder's coefficients follow the default gradient too.
    let mq = ok(modal_quadratics(&model, &x, &u, &ModalOptions::default()));
    for (g, w) in mq.stiffness_gradient.iter().zip(&want) {
        assert!((g - w).amax() <= 1e-9 * scale, "{g} vs {w}");
    }
}

/// The analytic second derivatives against central differences of the
/// analytic first derivatives (the Jacobian), away from rest.
#[test]
fn stiffness_gradient_matches_finite_differences_of_the_jacobian() {
    let model = Eq13 { p: tuned() };
    let x = SVector::from([0.012, -0.03, 0.004, 0.1, -0.2, 0.05]);
    let u = InputSample::new(SVector::from([0.003]), SVector::from([0.02]));
    let fd = ok(stiffness_gradient_from_jacobian(&model, &x, &u));
    let analytic = model.stiffness_gradient(&x, &u);
    let scale = 8.0 * model.p.a * model.p.b * model.p.b;
    for k in 0..3 {
        let err = (fd[k] - analytic[k]).amax();
        println!("dK/dq_{k}: max |FD - analytic| = {err:.3e} (scale {scale:.3e})");
        assert!(
            err <= 1e-7 * scale,
            "dK/dq_{k}: {} vs {}",
            fd[k],
            analytic[k]
        );
    }
    // The resonance finder takes the model's own gradient.
    let mq = ok(modal_quadratics(&model, &x, &u, &ModalOptions::default()));
    assert_eq!(mq.stiffness_gradient, analytic);
    // dK/dz0 = -dK/dz: the air spring sees z_c - z0.
    let g = mq.input_stiffness_gradient[0];
    assert!((g + analytic[0]).amax() <= 1e-6 * scale, "{g}");
}

/// The tuned car body at the bounce frequency: the bounce / lower-centre
/// sway pair ranks first, with the threshold of `mms_threshold` for the
/// exact projection (the same physics in absolute coordinates; module
/// docs of the finder), and Eq. 16's coefficients after normalization.
#[test]
fn tuned_bounce_and_lower_sway_rank_first_with_the_mms_threshold() {
    let p = tuned();
    let mq = quadratics(p);
    let (bounce, lower) = (mode(&mq, "bounce"), mode(&mq, "lower-centre sway"));
    let c = exact_projection(&mq, &p, lower);
    let w1 = c.omega1();
    assert!(c.internal_detuning().abs() < 1e-9 * w1);
    let options = ResonanceOptions::default();

    let at = ok(mq.resonances_at(w1, &z0(), &options));
    println!("Eq. 13 tuned at w1 = {w1:.6} rad/s:");
    at.pairs.iter().for_each(print_pair);
    let top = &at.pairs[0];
    assert_eq!((top.driver.index, top.parametric.index), (bounce, lower));
    let mms = ok(mms_threshold(&c, w1, Detuning::Consistent)).map_or(f64::NAN, |t| t.a0);
    let found = top.threshold.unwrap_or(f64::NAN);
    println!(
        "finder {:.9} mm, mms_threshold {:.9} mm, relative difference {:.2e}",
        found * 1e3,
        mms * 1e3,
        (found - mms).abs() / mms
    );
    assert!((found - mms).abs() <= 1e-9 * mms, "{found} vs {mms}");
    // The internal-resonance list evaluates the pair at w = w_a = w1 too.
    let internal = ok(mq.internal_resonances(&z0(), &options));
    let first = &internal.pairs[0];
    assert_eq!(
        (first.driver.index, first.parametric.index),
        (bounce, lower)
    );
    assert!((first.threshold.unwrap_or(f64::NAN) - mms).abs() <= 1e-9 * mms);
    // At w1 the full linear response of the relative bounce is the
    // first-order one exactly: the same threshold.
    let full = at
        .parametric
        .iter()
        .find(|r| r.mode.index == lower)
        .and_then(|r| r.threshold)
        .unwrap_or(f64::NAN);
    assert!((full - mms).abs() <= 1e-9 * mms, "{full} vs {mms}");

    // Coefficients: with z = eta_a phi_a,z and theta = eta_b phi_b,theta,
    // alpha2_16 = alpha2 phi_a,z / phi_b,theta^2, alpha3_16 = alpha3 / phi_a,z.
    let k = &top.coefficients;
    let phi_az = top.driver.mass_normalized_shape[0];
    let phi_bt = top.parametric.mass_normalized_shape[2];
    let alpha2_16 = k.alpha2 * phi_az / (phi_bt * phi_bt);
    let alpha3_16 = k.alpha3 / phi_az;
    println!(
        "alpha2: {alpha2_16:.9e} vs {:.9e}; alpha3: {alpha3_16:.9e} vs {:.9e}",
        c.alpha2, c.alpha3
    );
    assert!((alpha2_16 - c.alpha2).abs() <= 1e-10 * c.alpha2);
    assert!((alpha3_16 - c.alpha3).abs() <= 1e-10 * c.alpha3);
    // Forces from a potential: Gamma is fully symmetric, alpha3 = 2 alpha2.
    assert!((k.gamma_bab - k.gamma_abb).abs() <= 1e-12 * k.gamma_abb.abs());
    assert!((k.gamma_bba - k.gamma_bab).abs() <= 1e-12 * k.gamma_bab.abs());
    // Modal damping and frequencies are those of the projection.
    assert!((top.driver.modal_damping - c.mu1).abs() <= 1e-12 * c.mu1);
    assert!((top.parametric.modal_damping - c.mu2).abs() <= 1e-10 * c.mu2);
    assert!((top.parametric.omega - c.omega2()).abs() <= 1e-10 * c.omega2());
    // The input modulates the sway directly (the air spring sees
    // z_c - z0): gamma_b = -alpha3_16.
    let direct = top.direct_modulation;
    assert!((direct[0] + c.alpha3).abs() <= 1e-6 * c.alpha3 && direct[1] == 0.0);
    // Eq. 39's F_c = A_c w1^2 is the inertial forcing of the relative
    // bounce; the absolute bounce is forced by the suspension,
    // |F_a| phi_a,z = A (w1^2 + i w1 mu1).
    let f_c = ok(mms_threshold(&c, w1, Detuning::Consistent)).map_or(f64::NAN, |t| t.forcing);
    let suspension = top.threshold_forcing.unwrap_or(f64::NAN) * phi_az;
    let expected = f_c * w1.hypot(c.mu1) / w1;
    println!("F_c = {f_c:.6} m/s^2, suspension forcing at the threshold {suspension:.6} m/s^2");
    assert!((suspension - expected).abs() <= 1e-9 * expected);
}

/// `MmsCoefficients::from_modal_pair` (Eq. 16 from the mass-normalized
/// modes, scaled to the bounce and roll DOFs) against the hand-written
/// exact projection with the closed-form sway radius: Table 2 and the
/// tuned car body, both sways, every coefficient and the threshold in base
/// amplitude to 1e-12 relative.
#[test]
fn the_modal_route_is_the_exact_projection() {
    let roles = Roles {
        bounce: Some(0),
        lateral: Some(1),
        roll: Some(2),
        ..Roles::NONE
    };
    for (name, p) in [("table 2", table2()), ("tuned", tuned())] {
        let mq = quadratics(p);
        let bounce = mode(&mq, "bounce");
        for (label, kind) in [
            ("lower-centre sway", SwayKind::LowerCentre),
            ("upper-centre sway", SwayKind::UpperCentre),
        ] {
            let b = mode(&mq, label);
            let modal = ok(MmsCoefficients::from_modal_pair(&mq, bounce, b, &roles));
            let exact = ok(p.coefficients(ok(p.sway_shape(kind)), Projection::Exact));
            let w1 = exact.omega1();
            let threshold = |c: &MmsCoefficients, w: f64| {
                ok(mms_threshold(c, w, Detuning::Consistent)).map_or(f64::NAN, |t| t.a0)
            };
            let mut worst = 0.0f64;
            for (what, m, e) in [
                ("rho", modal.sway.rho_m, exact.sway.rho_m),
                ("inertia", modal.modal_inertia, exact.modal_inertia),
                ("mu1", modal.mu1, exact.mu1),
                ("w1^2", modal.omega1_sq, exact.omega1_sq),
                ("alpha1", modal.alpha1, exact.alpha1),
                ("alpha2", modal.alpha2, exact.alpha2),
                ("mu2", modal.mu2, exact.mu2),
                ("w2^2", modal.omega2_sq, exact.omega2_sq),
                ("alpha3", modal.alpha3, exact.alpha3),
                ("A0 at w1", threshold(&modal, w1), threshold(&exact, w1)),
                (
                    "A0 at 1.02 w1",
                    threshold(&modal, 1.02 * w1),
                    threshold(&exact, 1.02 * w1),
                ),
            ] {
                let rel = (m - e).abs() / e.abs();
                worst = worst.max(rel);
                assert!(rel <= 1e-12, "{name}, {label}, {what}: {m:e} vs {e:e}");
            }
            assert_eq!(modal.sway.kind, kind);
            println!("{name}, {label}: largest relative difference {worst:.2e}");
        }
    }
    // Without the roles of Eq. 16's coordinates there is no projection.
    let mq = quadratics(tuned());
    let r = MmsCoefficients::from_modal_pair(&mq, 0, 1, &Roles::NONE);
    assert!(r.is_err());
}

/// Off the bounce frequency the two first-order forms differ by the
/// second-order terms: finder / mms = w^2 / |w^2 - sigma1^2 + i sigma1 mu1|.
#[test]
fn off_resonance_difference_is_second_order() {
    let p = tuned();
    let mq = quadratics(p);
    let (bounce, lower) = (mode(&mq, "bounce"), mode(&mq, "lower-centre sway"));
    let c = exact_projection(&mq, &p, lower);
    let w1 = c.omega1();
    for factor in [0.97, 0.99, 1.0, 1.01, 1.03, 1.1] {
        let w = factor * w1;
        let pair = ok(mq.pair(bounce, lower, w, &z0(), &ResonanceOptions::default()));
        let found = pair.threshold.unwrap_or(f64::NAN);
        let mms = ok(mms_threshold(&c, w, Detuning::Consistent)).map_or(f64::NAN, |t| t.a0);
        let s1 = w - w1;
        let ratio = w * w / (w * w - s1 * s1).hypot(s1 * c.mu1);
        println!(
            "w / w1 = {factor}: finder {:.6} mm, mms {:.6} mm, ratio {:.6}, expected {ratio:.6}",
            found * 1e3,
            mms * 1e3,
            found / mms
        );
        assert!((found / mms - ratio).abs() <= 1e-9 * ratio);
    }
}

/// `a = 0`: no quadratic terms, no threshold, and the reason says so.
#[test]
fn no_quadratic_terms_no_threshold() {
    let mut p = tuned();
    p.a = 0.0;
    let mq = quadratics(p);
    let bounce = mode(&mq, "bounce");
    let options = ResonanceOptions::default();
    let internal = ok(mq.internal_resonances(&z0(), &options));
    let at = ok(mq.resonances_at(mq.modes[bounce].omega, &z0(), &options));
    assert!(!internal.pairs.is_empty() && !at.pairs.is_empty());
    for pair in internal.pairs.iter().chain(&at.pairs) {
        assert_eq!(pair.threshold, None);
        assert_eq!(pair.threshold_forcing, None);
        assert_eq!(pair.no_threshold, Some(NoThreshold::NoQuadraticCoupling));
        assert_eq!(pair.coefficients.alpha3, 0.0);
        assert_eq!(pair.coefficients.alpha2, 0.0);
    }
    assert!(!at.parametric.is_empty());
    for r in &at.parametric {
        assert_eq!(r.threshold, None);
        assert_eq!(r.no_threshold, Some(NoThreshold::NotModulated));
    }
    fn serializes<T: serde::Serialize>(_: &T) {}
    serializes(&at);
}

/// The paper's Table 2 as printed (`a = 4.13e4 N/m^2`) is far from 2:1:
/// at the default tolerance the only internal pair is the two sway modes
/// (ratio 2.11), which Eq. 13 does not couple quadratically; the bounce /
/// lower-centre sway pair (ratio 1.34) needs tens of metres.
#[test]
fn paper_parameters_are_far_from_two_to_one() {
    let mut p = table2();
    p.a = 4.13e4;
    let mq = quadratics(p);
    for m in &mq.modes {
        println!(
            "  {:<28} {:.4} Hz, mu = {:.4} 1/s",
            m.label, m.frequency_hz, m.modal_damping
        );
    }
    let options = ResonanceOptions::default();
    let internal = ok(mq.internal_resonances(&z0(), &options));
    println!("internal pairs: {}", internal.pairs.len());
    internal.pairs.iter().for_each(print_pair);
    let wide = ok(mq.internal_resonances(&z0(), &options.ratio_tolerance(1.0)));
    println!("within |ratio - 2| < 1:");
    wide.pairs.iter().for_each(print_pair);
    let bounce = mode(&mq, "bounce");
    let at = ok(mq.resonances_at(
        mq.modes[bounce].omega,
        &z0(),
        &options.frequency_tolerance(1.0),
    ));
    println!("at the bounce frequency (frequency tolerance 1):");
    at.pairs.iter().for_each(print_pair);
    for r in &at.parametric {
        println!(
            "  full response: {:<28} threshold {:?} m",
            r.mode.label, r.threshold
        );
    }
    assert_eq!(internal.pairs.len(), 1);
    assert!(internal.pairs[0]
        .parametric
        .label
        .contains("lower-centre sway"));
    assert_eq!(
        internal.pairs[0].no_threshold,
        Some(NoThreshold::NoQuadraticCoupling)
    );
    let first = &wide.pairs[0];
    assert!(first.driver.label.contains("bounce"));
    assert!(first.threshold.is_some_and(|a| a > 10.0), "{first:?}");
    // Ranked: thresholds ascending, the pairs without one last.
    let t: Vec<Option<f64>> = wide.pairs.iter().map(|p| p.threshold).collect();
    assert!(t.windows(2).all(|w| match (w[0], w[1]) {
        (Some(x), Some(y)) => x <= y,
        (None, Some(_)) => false,
        _ => true,
    }));
}
