//! The measures of `carbody compare` (`carbody::cli::compare`): the
//! least-squares fit of the fundamental, half the peak-to-peak range, the
//! wrapped phase, and the wheelset mean as the bogie input.

use std::f64::consts::PI;

use carbody::cli::compare::{bogie_input, fundamental, half_range, wrap_deg, BogieInput};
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
