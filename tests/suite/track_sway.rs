//! The sway of the 10-DOF over a sine track (`carbody::track_sway`): the
//! track is the chart's and has an in-phase limit, a roll decayed to the
//! rounding is no growth, and the multiple-scales method is refused.

use carbody::model_core::WheelsetTrack;
use carbody::models::TenDof;
use carbody::presets;
use carbody::sway::{ThresholdMethod, ThresholdRequest};
use carbody::track_sway::{track_threshold, wheelset_distances, SineTrack, TrackPitch};

fn model(preset: &str) -> TenDof {
    match presets::ten_dof(preset) {
        Ok(m) => m,
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn the_track_is_the_chart_track_and_its_in_phase_limit() {
    let m = model("paper");
    let t = SineTrack::new(&m, 250.0, TrackPitch::WavelengthM(28.74), false).expect("valid");
    let direct = WheelsetTrack::from_wavelength(250.0 / 3.6, 0.01, 28.74, wheelset_distances(&m))
        .expect("valid");
    assert_eq!(t.at(0.01), direct);
    assert_eq!(t.period_s(), direct.period_s());
    let p = SineTrack::new(&m, 250.0, TrackPitch::WavelengthM(28.74), true).expect("valid");
    assert_eq!(p.phase_lags_rad(), [0.0; 4]);
    assert!((p.frequency_hz() - t.frequency_hz()).abs() < 1e-12);
    assert_eq!(p.wavelength_m(), 28.74);
    let f = SineTrack::new(&m, 250.0, TrackPitch::FrequencyHz(2.5), false).expect("valid");
    assert!((f.wavelength_m() - 250.0 / 3.6 / 2.5).abs() < 1e-12);
    for bad in [
        SineTrack::new(&m, -250.0, TrackPitch::WavelengthM(28.74), false),
        SineTrack::new(&m, 250.0, TrackPitch::WavelengthM(0.0), false),
        SineTrack::new(&m, 250.0, TrackPitch::FrequencyHz(f64::NAN), true),
    ] {
        assert!(bad.is_err(), "{bad:?}");
    }
}

/// In phase at 250 km/h on 28.74 m the tuned 10-DOF's sway decays by
/// 1e14 within 100 s, down to the rounding of the air spring
/// deflections, where its envelope stops falling: that is no growth.
#[test]
fn a_roll_decayed_to_the_rounding_is_no_growth() {
    let m = model("tuned");
    let t = SineTrack::new(&m, 250.0, TrackPitch::WavelengthM(28.74), true).expect("valid");
    let mut r = ThresholdRequest::new(ThresholdMethod::Numerical, 1.0);
    r.amplitude_min_m = 0.0284;
    r.amplitude_max_m = 0.0285;
    r.numerical.scan_points = 2;
    r.numerical.refine_rounds = 0;
    r.numerical.duration_s = 200.0;
    r.numerical.fit_from_s = 100.0;
    let report = match track_threshold(&m, &t, &r) {
        Ok(v) => v,
        Err(e) => panic!("{e}"),
    };
    let carbody::sway::ThresholdDetails::Numerical(d) = &report.details else {
        panic!("numerical details");
    };
    for s in &d.samples {
        assert!(s.final_roll_rad < 1e-15, "{s:?}");
        assert_eq!(s.growth_rate_per_s, None, "{s:?}");
        assert!(!s.grows, "{s:?}");
    }
    assert_eq!(report.outcome, carbody::sway::Outcome::StableUpToMax);
    assert_eq!(report.threshold_amplitude_m, None);
}

#[test]
fn mms_is_not_a_ten_dof_method() {
    let m = model("paper");
    let t = SineTrack::new(&m, 250.0, TrackPitch::FrequencyHz(2.5), false).expect("valid");
    let r = ThresholdRequest::new(ThresholdMethod::Mms, 2.5);
    let e = track_threshold(&m, &t, &r).expect_err("mms");
    assert!(e.is_bad_input(), "{e}");
    let text = e.to_string();
    assert!(
        text.contains("floquet") && text.contains("numerical"),
        "{text}"
    );
}
