//! The generated 10-DOF equations against the hand-written resolved
//! Eqs. 42-57, its reduction to Eq. 13 with the bogies held still, and
//! the track excitation of its wheelsets (Eqs. 40-41).

use std::f64::consts::PI;

use crate::common::eq13_rhs;
use crate::common::ten_dof::{ten_dof_jacobian, ten_dof_rhs, NX};
use approx::assert_relative_eq;
use carbody::model_core::integrate::Rk4;
use carbody::model_core::nalgebra::{SMatrix, SVector};
use carbody::model_core::{
    two_bogie_distances, Excitation, InputSample, Model, ProfileTrack, TrackProfile, WheelsetTrack,
};
use carbody::models::{TenDof, TenDofParams, ThreeDof, ThreeDofParams};
use proptest::prelude::*;

/// A parameter set around Table 3, each within a factor ~3 (heights
/// varied so that every lever changes).
fn params() -> impl Strategy<Value = TenDofParams> {
    let masses = (
        1e3f64..9e3,
        2e4f64..1e5,
        1e3f64..8e3,
        5e4f64..3e5,
        1e5f64..9e5,
    );
    let heights = (
        1.2f64..1.8,
        0.7f64..1.1,
        0.3f64..0.6,
        0.4f64..0.7,
        0.6f64..0.9,
        0.5f64..1.5,
        4.0f64..12.0,
        0.8f64..2.0,
    );
    let secondary = (
        5e4f64..1e6,
        -1e7f64..1e7,
        0.0f64..3e4,
        5e4f64..5e5,
        0.0f64..5e4,
        5e4f64..5e5,
        0.0f64..1e4,
    );
    let primary = (
        4e5f64..4e6,
        0.0f64..5e4,
        3e6f64..3e7,
        0.0f64..5e4,
        3e6f64..3e7,
        0.0f64..5e4,
        0.0f64..5e6,
        9.0f64..10.0,
    );
    (masses, heights, secondary, primary).prop_map(
        |(
            (m_b, m_c, j_by, j_cx, j_cy),
            (h_1, h_2, h_3, h_4, h_5, b, l_c, l_b),
            (k_z, a, c_z, k_y, c_y, k_x, c_x),
            (k_pz, c_pz, k_py, c_py, k_px, c_px, k_arb, g),
        )| TenDofParams {
            m_b,
            m_c,
            j_by,
            j_cx,
            j_cy,
            h_1,
            h_2,
            h_3,
            h_4,
            h_5,
            b,
            l_c,
            l_b,
            k_z,
            a,
            c_z,
            k_y,
            c_y,
            k_x,
            c_x,
            k_pz,
            c_pz,
            k_py,
            c_py,
            k_px,
            c_px,
            k_arb,
            g,
        },
    )
}

/// Displacements up to 5 cm / 0.05 rad, rates up to 0.5 m/s / 0.5 rad/s.
fn state() -> impl Strategy<Value = [f64; NX]> {
    (
        proptest::array::uniform10(-0.05f64..0.05),
        proptest::array::uniform10(-0.5f64..0.5),
    )
        .prop_map(|(q, v)| {
            let mut x = [0.0; NX];
            x[..10].copy_from_slice(&q);
            x[10..].copy_from_slice(&v);
            x
        })
}

fn inputs() -> impl Strategy<Value = ([f64; 4], [f64; 4])> {
    (
        proptest::array::uniform4(-0.03f64..0.03),
        proptest::array::uniform4(-0.3f64..0.3),
    )
}

fn sample(u: &[f64; 4], ud: &[f64; 4]) -> InputSample<4> {
    InputSample::new(SVector::from(*u), SVector::from(*ud))
}

fn close(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(scale)
}

fn central_jacobian(
    model: &TenDof,
    x: &SVector<f64, NX>,
    u: &InputSample<4>,
) -> SMatrix<f64, NX, NX> {
    let mut j = SMatrix::<f64, NX, NX>::zeros();
    for c in 0..NX {
        let h = 1e-6 * x[c].abs().max(1e-3);
        let (mut xp, mut xm) = (*x, *x);
        xp[c] += h;
        xm[c] -= h;
        j.set_column(c, &((model.rhs(&xp, u) - model.rhs(&xm, u)) / (2.0 * h)));
    }
    j
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1000, ..ProptestConfig::default() })]

    #[test]
    fn generated_rhs_equals_the_resolved_eqs_42_57(p in params(), x in state(), (u, ud) in inputs()) {
        let model = TenDof::new(p);
        let got = model.rhs(&SVector::from(x), &sample(&u, &ud));
        let want = ten_dof_rhs(&p, &x, &u, &ud);
        // Scale for entries that cancel to ~0: the size of the largest
        // acceleration of the same kind (translations and rotations apart
        // would be finer; the largest term bounds both).
        let scale = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for i in 0..NX {
            prop_assert!(close(got[i], want[i], 1e-3 * scale), "row {i}: {} vs {}", got[i], want[i]);
        }
    }

    #[test]
    fn generated_jacobian_equals_the_hand_written_one(p in params(), x in state(), (u, ud) in inputs()) {
        let model = TenDof::new(p);
        let got = model.jacobian(&SVector::from(x), &sample(&u, &ud));
        let want = ten_dof_jacobian(&p, &x);
        let scale = want.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
        for r in 0..NX {
            for c in 0..NX {
                prop_assert!(close(got[(r, c)], want[r][c], 1e-3 * scale), "({r}, {c}): {} vs {}", got[(r, c)], want[r][c]);
            }
        }
    }

    #[test]
    fn jacobian_equals_central_differences(p in params(), x in state(), (u, ud) in inputs()) {
        let model = TenDof::new(p);
        let x = SVector::from(x);
        let u = sample(&u, &ud);
        let j = model.jacobian(&x, &u);
        let fd = central_jacobian(&model, &x, &u);
        // Quadratic in the state: central differences are exact up to
        // rounding, O(eps |f| / h).
        let scale = fd.abs().max();
        prop_assert!((j - fd).abs().max() <= 1e-6 * scale.max(1.0), "{j} vs {fd}");
    }

    #[test]
    fn input_jacobian_equals_central_differences(p in params(), x in state(), (u, ud) in inputs()) {
        let model = TenDof::new(p);
        let x = SVector::from(x);
        let ju = model.input_jacobian(&x, &sample(&u, &ud));
        let h = 1e-6;
        for k in 0..4 {
            let (mut up, mut um) = (u, u);
            up[k] += h;
            um[k] -= h;
            let fdv = (model.rhs(&x, &sample(&up, &ud)) - model.rhs(&x, &sample(&um, &ud))) / (2.0 * h);
            let (mut vp, mut vm) = (ud, ud);
            vp[k] += h;
            vm[k] -= h;
            let fdr = (model.rhs(&x, &sample(&u, &vp)) - model.rhs(&x, &sample(&u, &vm))) / (2.0 * h);
            let scale = fdv.abs().max().max(fdr.abs().max()).max(1.0);
            prop_assert!((ju.value.column(k) - fdv).abs().max() <= 1e-6 * scale);
            prop_assert!((ju.rate.column(k) - fdr).abs().max() <= 1e-6 * scale);
        }
    }

    /// `K = sum n (k + 2 a d) g g^T` over elements with constant
    /// deflection gradients `g`: symmetric at every state, not only at rest.
    #[test]
    fn stiffness_and_damping_are_symmetric(p in params(), x in state(), (u, ud) in inputs()) {
        let model = TenDof::new(p);
        let mck = model.linear_mck(&SVector::from(x), &sample(&u, &ud));
        prop_assert!((mck.K - mck.K.transpose()).abs().max() <= 1e-12 * mck.K.abs().max());
        prop_assert!((mck.C - mck.C.transpose()).abs().max() <= 1e-12 * mck.C.abs().max());
    }

    /// With the bogies held still at a common bounce `z0` (all other bogie
    /// states zero) and no car body pitch, the car body rows are Eq. 13 of
    /// the 3-DOF with `h = e = H1 - H3` and the same per-element
    /// parameters: the four air springs and dampers (one per side per
    /// bogie) are the 3-DOF's four (two per side), and the two lateral
    /// elements of each bogie are the 3-DOF's four lateral elements. The
    /// pitch row vanishes there, so `phi_c = 0` stays invariant.
    #[test]
    fn car_body_rows_with_the_bogies_held_are_eq13_with_h_equal_e(
        p in params(),
        x in state(),
        z0 in -0.03f64..0.03,
        z0d in -0.3f64..0.3,
        (u, ud) in inputs(),
    ) {
        let mut x10 = [0.0; NX];
        for (i, j) in [(6, 0), (7, 1), (9, 2)] {
            x10[i] = x[j];
            x10[10 + i] = x[10 + j];
        }
        x10[0] = z0;
        x10[3] = z0;
        x10[10] = z0d;
        x10[13] = z0d;
        let got = TenDof::new(p).rhs(&SVector::from(x10), &sample(&u, &ud));
        let three = three_dof_of(&p);
        let x3 = [x10[6], x10[7], x10[9], x10[16], x10[17], x10[19]];
        let want = eq13_rhs(&three, &x3, z0, z0d);
        let scale = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (row10, row3) in [(16, 3), (17, 4), (19, 5)] {
            prop_assert!(close(got[row10], want[row3], 1e-3 * scale), "row {row10}: {} vs {}", got[row10], want[row3]);
        }
        prop_assert!(got[18].abs() <= 1e-12 * scale.max(1.0), "pitch row {}", got[18]);
    }
}

/// The 3-DOF that the 10-DOF car body reduces to: `h = e`, the same
/// per-element parameters.
fn three_dof_of(p: &TenDofParams) -> ThreeDofParams {
    ThreeDofParams {
        m_c: p.m_c,
        j_cx: p.j_cx,
        h: p.h_1 - p.h_3,
        b: p.b,
        k_z: p.k_z,
        a: p.a,
        c_z: p.c_z,
        k_y: p.k_y,
        c_y: p.c_y,
        k_arb: p.k_arb,
        g: p.g,
    }
}

/// The car body block (z_c, y_c, theta_c) of the 10-DOF's linear M, C, K
/// at rest is the 3-DOF's matrices with `h = e`.
#[test]
fn car_body_block_of_the_linear_matrices_is_the_three_dof() {
    let p = TenDofParams::default();
    let mck10 = TenDof::new(p).linear_mck(&SVector::zeros(), &InputSample::zero());
    let mck3 = ThreeDof::new(three_dof_of(&p)).linear_mck(&SVector::zeros(), &InputSample::zero());
    let idx = [6, 7, 9];
    for (a, &i) in idx.iter().enumerate() {
        for (b, &j) in idx.iter().enumerate() {
            assert_relative_eq!(mck10.M[(i, j)], mck3.M[(a, b)], max_relative = 1e-14);
            assert_relative_eq!(mck10.C[(i, j)], mck3.C[(a, b)], max_relative = 1e-14);
            assert_relative_eq!(mck10.K[(i, j)], mck3.K[(a, b)], max_relative = 1e-14);
        }
    }
}

#[test]
fn names_and_sizes() {
    assert_eq!(
        TenDof::DOF_NAMES,
        ["z_b1", "y_b1", "phi_b1", "z_b2", "y_b2", "phi_b2", "z_c", "y_c", "phi_c", "theta_c"]
    );
    assert_eq!(TenDof::INPUT_NAMES, ["z_t1", "z_t2", "z_t3", "z_t4"]);
    assert_eq!(TenDof::NX, 20);
    assert_eq!(TenDof::STATE_NAMES[10], "z_b1_dot");
    // 4 primary vertical, 2 + 2 primary lateral and longitudinal, 4 air
    // springs with their dampers, 2 + 2 secondary lateral and longitudinal,
    // the anti-roll bar, 2 bogie pitch gravity, car body pitch and roll gravity.
    assert_eq!(TenDof::ELEMENT_NAMES.len(), 21);
    let p = TenDofParams::default();
    assert_eq!((p.l_b, p.l_c, p.c_y), (1.25, 9.0, 15.0e3));
}

/// Eq. 41 worked by hand at 250 km/h and 2.5 Hz: `L_r = v / f`,
/// `beta_1 = 4 pi l_b / L_r`, `beta_2 = 4 pi l_c / L_r`,
/// `beta_3 = 4 pi (l_b + l_c) / L_r`.
#[test]
fn phase_lags_are_eq41_by_hand() {
    let v: f64 = 250.0 / 3.6; // 69.444 m/s
    let l_r = v / 2.5; // 27.778 m, not the printed 28.74 m
    assert!((l_r - 27.78).abs() < 5e-3);
    let p = TenDofParams::default();
    let track =
        WheelsetTrack::from_frequency(v, 0.02, 2.5, two_bogie_distances(p.l_b, p.l_c)).expect("ok");
    let beta = track.phase_lags();
    // 4 pi 1.25 / 27.778 = 0.5655, 4 pi 9 / 27.778 = 4.0715,
    // 4 pi 10.25 / 27.778 = 4.6370 rad.
    let by_hand = [0.0, 0.5655, 4.0715, 4.6370];
    for k in 0..4 {
        assert!((beta[k] - by_hand[k]).abs() < 1e-4, "{k}: {}", beta[k]);
    }
    assert_relative_eq!(beta[1], 4.0 * PI * p.l_b / l_r, max_relative = 1e-14);
    assert_relative_eq!(beta[2], 4.0 * PI * p.l_c / l_r, max_relative = 1e-14);
    assert_relative_eq!(
        beta[3],
        4.0 * PI * (p.l_b + p.l_c) / l_r,
        max_relative = 1e-14
    );
    assert_relative_eq!(track.omega(), 2.0 * PI * 2.5, max_relative = 1e-14);
    // z_t3 = A0 sin(w t - beta_2)
    let t = 0.123;
    let s = track.sample(t);
    assert_relative_eq!(
        s.value[2],
        0.02 * (5.0 * PI * t - beta[2]).sin(),
        epsilon = 1e-16
    );
}

/// A sine track sampled every `ds` and interpolated linearly reproduces
/// the closed-form inputs within the interpolation error: value
/// `A k^2 ds^2 / 8`, rate `v A k^2 ds` (`k = 2 pi / L`). A model driven by
/// either follows the same trajectory.
#[test]
fn a_sampled_sine_profile_reproduces_the_sine_track() {
    let (v, a, l) = (250.0 / 3.6, 0.02, 27.78);
    let d = two_bogie_distances(1.25, 9.0);
    let k = 2.0 * PI / l;
    let ds = 0.05;
    let duration = 2.0;
    let profile = TrackProfile::from_fn(|s| a * (k * s).sin(), -d[3], v * duration + 1.0, ds)
        .expect("profile");
    // Through the CSV reader too.
    let mut csv = String::from("distance_m,irregularity_m\n");
    for (s, r) in profile.distances_m().iter().zip(profile.irregularities_m()) {
        csv.push_str(&format!("{s},{r}\n"));
    }
    let profile = TrackProfile::from_csv_str(&csv).expect("csv");
    let sampled = ProfileTrack::new(profile, v, d)
        .and_then(|t| t.with_start(0.0))
        .expect("track");
    sampled.ensure_covers(0.0, duration).expect("covers");
    let sine = WheelsetTrack::from_wavelength(v, a, l, d).expect("sine");
    let (ev, er) = (a * k * k * ds * ds / 8.0, v * a * k * k * ds);
    for i in 0..=2000 {
        let t = duration * f64::from(i) / 2000.0;
        let (x, y) = (sampled.sample(t), sine.sample(t));
        for w in 0..4 {
            assert!(
                (x.value[w] - y.value[w]).abs() <= ev * 1.0001 + 1e-15,
                "t {t} w {w}"
            );
            assert!(
                (x.rate[w] - y.rate[w]).abs() <= er * 1.0001 + 1e-12,
                "t {t} w {w}"
            );
        }
    }
    let model = TenDof::default();
    let x0 = SVector::<f64, NX>::zeros();
    let r1 = Rk4::new(1e-3)
        .integrate(&model, &sampled, 0.0, x0, duration)
        .expect("runs");
    let r2 = Rk4::new(1e-3)
        .integrate(&model, &sine, 0.0, x0, duration)
        .expect("runs");
    let (x1, x2) = (r1.last().expect("end").1, r2.last().expect("end").1);
    let scale = x2.abs().max();
    assert!((x1 - x2).abs().max() <= 1e-2 * scale, "{x1} vs {x2}");
}
