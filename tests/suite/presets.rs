//! The vehicle presets (`carbody::presets`): the tuned 3-DOF meets 2:1
//! against the closed-form bounce, the 10-DOF presets take the 3-DOF's
//! air spring, and unknown names are errors.

use carbody::presets::{
    bounce_and_lower_sway, car_body_bounce_and_lower_sway_hz, rest_modes, ten_dof, three_dof,
};

#[test]
fn tuned_meets_two_to_one() {
    let m = three_dof("tuned").expect("tunes");
    let (wb, ws) = bounce_and_lower_sway(&m).expect("modes");
    assert!((wb / ws - 2.0).abs() < 1e-10, "{wb} {ws}");
    // Bounce is uncoupled in the linear model: w_b^2 = 4 k_z / M_c.
    let wb_closed = (4.0 * m.params.k_z / m.params.m_c).sqrt();
    assert!((wb - wb_closed).abs() < 1e-9 * wb_closed);
}

#[test]
fn ten_dof_presets_take_the_three_dof_air_spring() {
    let paper = ten_dof("paper").expect("paper");
    assert_eq!(paper.params.k_z, 2.526e5);
    assert_eq!(paper.params.a, 4.13e4);
    assert_eq!(paper.params.c_y, 15.0e3);
    let tuned = ten_dof("tuned").expect("tuned");
    let three = three_dof("tuned").expect("tuned");
    assert_eq!(tuned.params.k_z, three.params.k_z);
    assert_eq!(tuned.params.a, 4.13e6);
    let modal = rest_modes(&paper).expect("modes");
    let (fb, fs) = car_body_bounce_and_lower_sway_hz(&modal).expect("both");
    assert!(fb > 0.0 && fs > 0.0, "{fb} {fs}");
    assert!(ten_dof("tunde").is_err());
}

#[test]
fn unknown_preset_is_an_error() {
    let e = three_dof("tunde").expect_err("unknown");
    assert!(e.to_string().contains("default, paper, tuned"), "{e}");
}

/// `default`, which `--help` offers for every model, is the declared
/// values: for the paper's models, Tables 2 and 3 as printed.
#[test]
fn the_default_preset_is_the_declared_values() {
    assert_eq!(
        three_dof("default").expect("default").params,
        carbody::models::ThreeDof::default().params
    );
    assert_eq!(
        three_dof("default").expect("default").params,
        three_dof("paper").expect("paper").params
    );
    assert_eq!(
        ten_dof("default").expect("default").params,
        carbody::models::TenDof::default().params
    );
    assert_eq!(
        ten_dof("default").expect("default").params,
        ten_dof("paper").expect("paper").params
    );
}
