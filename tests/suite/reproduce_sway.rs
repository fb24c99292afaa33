//! The reproduction's sway section (`carbody::reproduce::sway`): the
//! amplitude tags of its file names, and the quick grids against the full
//! ones.

use carbody::reproduce::sway::{linspace, tag, Grids, FIG_MAX_AMPLITUDE_M, LARGE_AMPLITUDE_M};

#[test]
fn tags_and_grids() {
    assert_eq!(tag(4.5e-3), "4_5mm");
    assert_eq!(tag(8e-3), "8mm");
    let q = Grids::new(true);
    let f = Grids::new(false);
    assert!(q.fig7_points < f.fig7_points && q.sweep.max_time_s < f.sweep.max_time_s);
    // Both grids contain the 8 mm point of Fig. 8.
    for g in [&q, &f] {
        let a = linspace(0.0, FIG_MAX_AMPLITUDE_M, g.fig8_points);
        assert!(a.iter().any(|x| (x - LARGE_AMPLITUDE_M).abs() < 1e-12));
    }
}
