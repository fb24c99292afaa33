//! The measures of `carbody compare` (`carbody::cli::compare`): the
//! least-squares fit of the fundamental, half the peak-to-peak range, the
//! wrapped phase, and the wheelset mean as the bogie input; the typed
//! report: its JSON keys, its window and its ratios.

use std::f64::consts::PI;

use carbody::cli::compare::{
    bogie_input, compare_report, fundamental, half_range, wrap_deg, BogieInput, CompareArgs,
};
use carbody::model_core::{Excitation, WheelsetTrack};

#[test]
fn the_fundamental_fit_recovers_amplitude_and_phase() {
    let w = 2.0 * PI * 2.5;
    let t: Vec<f64> = (0..4001).map(|i| f64::from(i) * 1e-3).collect();
    let x: Vec<f64> = t.iter().map(|t| 0.3 + 0.02 * (w * t - 1.1).cos()).collect();
    let (a, p) = fundamental(&t, &x, 0.0, 4.0, w).expect("fit");
    assert!(
        (a - 0.02).abs() < 1e-12 && (p + 1.1).abs() < 1e-10,
        "{a} {p}"
    );
    assert!((half_range(&t, &x, 0.0, 4.0) - 0.02).abs() < 1e-6);
    assert_eq!(wrap_deg(-0.5 * PI), 270.0);
}

#[test]
fn the_wheelset_mean_is_the_mean_of_the_two_front_inputs() {
    let tr = WheelsetTrack::from_frequency(250.0 / 3.6, 0.02, 2.5, [0.0, 2.5, 18.0, 20.5])
        .expect("track");
    let z0 = bogie_input(&tr, BogieInput::WheelsetMean);
    for i in 0..50 {
        let t = 0.013 * f64::from(i);
        let s = tr.sample(t);
        let (v, r) = z0.value_rate(t);
        assert!((v - 0.5 * (s.value[0] + s.value[1])).abs() < 1e-15);
        assert!((r - 0.5 * (s.rate[0] + s.rate[1])).abs() < 1e-13);
    }
    assert_eq!(bogie_input(&tr, BogieInput::Paper).value_rate(0.0).0, 0.02);
}

#[test]
fn the_typed_compare_report_has_the_json_keys_window_and_ratios() {
    let args = CompareArgs::new(250.0, Some(2.5), None, 0.02, 8.0, "paper");
    let report = compare_report(&args, None).expect("report");
    let value = serde_json::to_value(&report).expect("to_value");
    let keys: Vec<&str> = value
        .as_object()
        .expect("object")
        .keys()
        .map(String::as_str)
        .collect();
    assert_eq!(
        keys,
        [
            "excitation",
            "run",
            "preset",
            "three_dof",
            "ten_dof",
            "ten_over_three"
        ]
    );
    assert_eq!(report.preset, "paper");
    assert_eq!(report.excitation.frequency_hz, 2.5);
    assert_eq!(report.run.steady_window_periods, 10);
    assert_eq!(report.run.steady_window_s, [4.0, 8.0]);
    let (z3, z10) = (
        report.three_dof.car_body_bounce_m.amplitude,
        report.ten_dof.car_body_bounce_m.amplitude,
    );
    assert!(z3 > 0.0 && z10 > 0.0, "{z3} {z10}");
    assert_eq!(report.ten_over_three.car_body_bounce, Some(z10 / z3));
    assert!(report.three_dof.car_body_lateral_m.trend.is_some());
    assert!(report.ten_dof.modes.car_body_bounce_hz.is_some());
}
