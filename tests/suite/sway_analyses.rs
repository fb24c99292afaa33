//! The sway analyses of the 3-DOF (`carbody::sway`): the modal sway mode
//! against the closed form, the multiple-scales thresholds of the tuned
//! preset, bad settings, the growth-rate fit, and parameter studies that
//! do not depend on the number of threads.

use std::f64::consts::PI;

use carbody::model_core::analysis::{Projection, SwayKind};
use carbody::model_core::Model;
use carbody::models::ThreeDof;
use carbody::presets;
use carbody::sway::{
    log_slope, mms_coefficients, study, sway_mode, threshold, CarBodyParams, Outcome,
    StudyFrequency, SwayError, ThresholdDetails, ThresholdMethod, ThresholdRequest,
};

fn ok<T>(r: Result<T, SwayError>) -> T {
    match r {
        Ok(v) => v,
        Err(e) => panic!("{e}"),
    }
}

fn tuned() -> ThreeDof {
    match presets::three_dof("tuned") {
        Ok(m) => m,
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn state_indices_are_the_models() {
    assert_eq!(ThreeDof::STATE_NAMES[ThreeDof::Z_C], "z_c");
    assert_eq!(ThreeDof::STATE_NAMES[ThreeDof::Y_C], "y_c");
    assert_eq!(ThreeDof::STATE_NAMES[ThreeDof::THETA_C], "theta_c");
    assert_eq!(ThreeDof::STATE_NAMES[ThreeDof::Y_C_DOT], "y_c_dot");
    assert_eq!(ThreeDof::STATE_NAMES[ThreeDof::THETA_C_DOT], "theta_c_dot");
    assert_eq!(ThreeDof::INPUT_NAMES, ["z0"]);
}

#[test]
fn the_modal_sway_mode_is_the_closed_form_one() {
    let m = tuned();
    let p = CarBodyParams::from(&m.params);
    for kind in [SwayKind::LowerCentre, SwayKind::UpperCentre] {
        let modal = ok(sway_mode(&m, kind));
        let closed = match p.sway_shape(kind) {
            Ok(s) => s,
            Err(e) => panic!("{e}"),
        };
        assert_eq!(modal.kind, kind);
        assert!((modal.rho_m - closed.rho_m).abs() < 1e-9 * closed.rho_m.abs());
        let c = ok(mms_coefficients(&m, &modal, Projection::Exact));
        let f = c.omega2() / (2.0 * PI);
        assert!(
            (f - modal.frequency_hz).abs() < 1e-9 * f,
            "{f} vs {modal:?}"
        );
    }
    // The tuned preset meets 2:1 for the lower-centre sway.
    let s = ok(sway_mode(&m, SwayKind::LowerCentre));
    assert!((s.bounce_frequency_hz / s.frequency_hz - 2.0).abs() < 1e-9);
}

/// The known first-order numbers of the tuned preset at its bounce
/// frequency (model-core's tests): 3.990 mm exact, about 142 mm
/// literal.
#[test]
fn mms_thresholds_of_the_tuned_preset() {
    let m = tuned();
    let f = ok(sway_mode(&m, SwayKind::LowerCentre)).bounce_frequency_hz;
    let mut r = ThresholdRequest::new(ThresholdMethod::Mms, f);
    let exact = ok(threshold(&m, &r));
    r.projection = Projection::Literal;
    let literal = ok(threshold(&m, &r));
    let a = exact.threshold_amplitude_m.unwrap_or(f64::NAN);
    let b = literal.threshold_amplitude_m.unwrap_or(f64::NAN);
    assert!((a - 3.990e-3).abs() < 0.001e-3, "{a}");
    assert!((b / 0.142 - 1.0).abs() < 0.01, "{b}");
    assert_eq!(exact.outcome, Outcome::Found);
    let ThresholdDetails::Mms(d) = &exact.details else {
        panic!("details");
    };
    assert_eq!(d.readings.len(), 4);
    assert_eq!(d.readings[0].threshold_amplitude_m, Some(a));
    // At exact 2:1 tuning and sigma1 = 0 the two detunings agree.
    let lit = d.readings[1].threshold_amplitude_m.unwrap_or(f64::NAN);
    assert!((lit - a).abs() < 1e-6 * a);
}

#[test]
fn bad_settings_are_input_errors() {
    let m = tuned();
    let mut r = ThresholdRequest::new(ThresholdMethod::Numerical, 1.0);
    r.initial_roll_rad = 0.0;
    let e = threshold(&m, &r).expect_err("zero roll");
    assert!(e.is_bad_input(), "{e}");
    r.initial_roll_rad = 1e-4;
    r.numerical.fit_from_s = 2000.0;
    assert!(threshold(&m, &r).is_err_and(|e| e.is_bad_input()));
    let r = ThresholdRequest::new(ThresholdMethod::Mms, -1.0);
    assert!(threshold(&m, &r).is_err_and(|e| e.is_bad_input()));
    let e = study(
        &m,
        "k_q",
        &[1.0],
        StudyFrequency::AtResonance,
        false,
        &ThresholdRequest::new(ThresholdMethod::Mms, 1.0),
    )
    .expect_err("unknown");
    assert!(e.is_bad_input() && e.to_string().contains("k_q"), "{e}");
}

#[test]
fn log_slope_of_an_exponential() {
    let pts: Vec<(f64, f64)> = (0..10)
        .map(|k| (k as f64, 2.0 * (0.1 * k as f64).exp()))
        .collect();
    let s = log_slope(&pts).unwrap_or(f64::NAN);
    assert!((s - 0.1).abs() < 1e-12);
    assert_eq!(log_slope(&pts[..2]), None);
}

#[test]
fn studies_are_deterministic_whatever_the_threads() {
    let m = tuned();
    let template = ThresholdRequest::new(ThresholdMethod::Mms, 1.0);
    let values = [5e3, 1e4, 2e4];
    let run = |threads: usize| {
        let pool = match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
            Ok(p) => p,
            Err(e) => panic!("{e}"),
        };
        ok(pool.install(|| {
            study(
                &m,
                "c_z",
                &values,
                StudyFrequency::AtResonance,
                true,
                &template,
            )
        }))
    };
    let one = run(1);
    assert_eq!(one, run(2));
    let t: Vec<f64> = one
        .iter()
        .map(|p| p.threshold_amplitude_m.unwrap_or(f64::NAN))
        .collect();
    // At 2:1 and resonance A_c = mu1 mu2 / alpha3 grows with c_z.
    assert!(t[0] < t[1] && t[1] < t[2], "{t:?}");
}
