//! The continued branches of the reproduction
//! (`carbody::reproduce::continued`): the orbit amplitudes it reports
//! against the continuation's own measures.

use carbody::model_core::analysis::Parameter;
use carbody::models::ThreeDof;
use carbody::presets;
use carbody::reproduce::continued::response;

/// The measures of `reproduce::continued` against the continuation's own
/// (`StateMeasure`, the same formula over the same steps): the
/// roll and lateral harmonics at `f / 2`, and the harmonic at `f`
/// of `z_c` alone equal to that of `z_c - z0` plus the input's when
/// they are in phase or not (checked through the triangle
/// inequality on the amplitudes).
#[test]
fn orbit_amplitudes_match_the_continuation_measures() {
    let model = match presets::three_dof("tuned") {
        Ok(m) => m,
        Err(e) => panic!("{e}"),
    };
    let f_b = 1.0194130127711776;
    let r = match response(&model, Parameter::Amplitude, 0.004, 0.006, f_b, "test") {
        Ok(r) => r,
        Err(e) => panic!("{e}"),
    };
    let s = &r.swaying[0];
    for (p, m) in s.branch.points.iter().zip(&s.points) {
        let roll = p.measures[ThreeDof::THETA_C].half_harmonic;
        let lat = p.measures[ThreeDof::Y_C].half_harmonic;
        assert!((m.amplitudes.roll_rad - roll).abs() <= 1e-9 * roll.max(1e-12));
        assert!((m.amplitudes.lateral_m - lat).abs() <= 1e-9 * lat.max(1e-12));
        let zc = p.measures[ThreeDof::Z_C].first_harmonic;
        let rb = m.amplitudes.relative_bounce_m;
        assert!(rb <= zc + p.amplitude + 1e-12 && rb >= (zc - p.amplitude).abs() - 1e-12);
    }
}
