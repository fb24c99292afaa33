//! The generated 3-DOF equations against the paper's hand-written ones.

use crate::common::{eq13_rhs, eq8_12_rhs};
use approx::assert_relative_eq;
use carbody::model_core::nalgebra::{SMatrix, SVector};
use carbody::model_core::{InputSample, Model};
use carbody::models::{ThreeDof, ThreeDofParams};
use proptest::prelude::*;

/// A parameter set around the paper's values, each within a factor ~3.
fn params() -> impl Strategy<Value = ThreeDofParams> {
    (
        (2e4f64..1e5, 5e4f64..3e5, 0.2f64..1.5, 0.5f64..1.5),
        (5e4f64..1e6, -1e7f64..1e7, 0.0f64..5e4, 1e4f64..5e5),
        (0.0f64..3e4, 0.0f64..5e6, 9.0f64..10.0),
    )
        .prop_map(
            |((m_c, j_cx, h, b), (k_z, a, c_z, k_y), (c_y, k_arb, g))| ThreeDofParams {
                m_c,
                j_cx,
                h,
                b,
                k_z,
                a,
                c_z,
                k_y,
                c_y,
                k_arb,
                g,
            },
        )
}

fn state() -> impl Strategy<Value = [f64; 6]> {
    [
        -0.05f64..0.05,
        -0.05f64..0.05,
        -0.05f64..0.05,
        -0.5f64..0.5,
        -0.5f64..0.5,
        -0.5f64..0.5,
    ]
}

fn close(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(scale)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1000, ..ProptestConfig::default() })]

    #[test]
    fn generated_rhs_equals_eq13(p in params(), x in state(), z0 in -0.03f64..0.03, z0d in -0.3f64..0.3) {
        let model = ThreeDof::new(p);
        let u = InputSample::new(SVector::from([z0]), SVector::from([z0d]));
        let got = model.rhs(&SVector::from(x), &u);
        let want = eq13_rhs(&p, &x, z0, z0d);
        // Scale for entries that cancel to ~0: the size of the largest term.
        let scale = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for i in 0..6 {
            prop_assert!(close(got[i], want[i], 1e-3 * scale), "row {i}: {} vs {}", got[i], want[i]);
        }
    }

    #[test]
    fn eq13_equals_the_element_form_of_eqs_8_12(p in params(), x in state(), z0 in -0.03f64..0.03, z0d in -0.3f64..0.3) {
        let a = eq13_rhs(&p, &x, z0, z0d);
        let b = eq8_12_rhs(&p, &x, z0, z0d);
        let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for i in 0..6 {
            prop_assert!((a[i] - b[i]).abs() <= 1e-12 * scale.max(1.0), "row {i}: {} vs {}", a[i], b[i]);
        }
    }

    #[test]
    fn jacobian_equals_central_differences(p in params(), x in state(), z0 in -0.03f64..0.03, z0d in -0.3f64..0.3) {
        let model = ThreeDof::new(p);
        let u = InputSample::new(SVector::from([z0]), SVector::from([z0d]));
        let x = SVector::from(x);
        let j = model.jacobian(&x, &u);
        let fd = central_jacobian(&model, &x, &u);
        // The rhs is quadratic in the state: central differences are exact
        // up to rounding, O(eps |f| / h).
        let scale = fd.abs().max();
        prop_assert!((j - fd).abs().max() <= 1e-6 * scale.max(1.0), "{j} vs {fd}");
    }

    #[test]
    fn input_jacobian_equals_central_differences(p in params(), x in state(), z0 in -0.03f64..0.03, z0d in -0.3f64..0.3) {
        let model = ThreeDof::new(p);
        let x = SVector::from(x);
        let u = InputSample::new(SVector::from([z0]), SVector::from([z0d]));
        let ju = model.input_jacobian(&x, &u);
        let h = 1e-6;
        let up = InputSample::new(SVector::from([z0 + h]), SVector::from([z0d]));
        let um = InputSample::new(SVector::from([z0 - h]), SVector::from([z0d]));
        let fdv = (model.rhs(&x, &up) - model.rhs(&x, &um)) / (2.0 * h);
        let up = InputSample::new(SVector::from([z0]), SVector::from([z0d + h]));
        let um = InputSample::new(SVector::from([z0]), SVector::from([z0d - h]));
        let fdr = (model.rhs(&x, &up) - model.rhs(&x, &um)) / (2.0 * h);
        let scale = fdv.abs().max().max(fdr.abs().max()).max(1.0);
        prop_assert!((ju.value.column(0) - fdv).abs().max() <= 1e-6 * scale);
        prop_assert!((ju.rate.column(0) - fdr).abs().max() <= 1e-6 * scale);
    }
}

fn central_jacobian(
    model: &ThreeDof,
    x: &SVector<f64, 6>,
    u: &InputSample<1>,
) -> SMatrix<f64, 6, 6> {
    let mut j = SMatrix::<f64, 6, 6>::zeros();
    for c in 0..6 {
        let h = 1e-6 * x[c].abs().max(1e-3);
        let mut xp = *x;
        xp[c] += h;
        let mut xm = *x;
        xm[c] -= h;
        let col = (model.rhs(&xp, u) - model.rhs(&xm, u)) / (2.0 * h);
        j.set_column(c, &col);
    }
    j
}

#[test]
fn linear_matrices_are_those_of_eq13() {
    let p = ThreeDofParams::default();
    let model = ThreeDof::new(p);
    let mck = model.linear_mck(&SVector::zeros(), &InputSample::zero());
    let (mc, j, h, b) = (p.m_c, p.j_cx, p.h, p.b);
    #[rustfmt::skip]
    let k = SMatrix::<f64, 3, 3>::new(
        4.0 * p.k_z, 0.0, 0.0,
        0.0, 4.0 * p.k_y, -4.0 * p.k_y * h,
        0.0, -4.0 * p.k_y * h, 4.0 * p.k_z * b * b + 4.0 * p.k_y * h * h - mc * p.g * h + 2.0 * p.k_arb,
    );
    #[rustfmt::skip]
    let c = SMatrix::<f64, 3, 3>::new(
        4.0 * p.c_z, 0.0, 0.0,
        0.0, 4.0 * p.c_y, -4.0 * p.c_y * h,
        0.0, -4.0 * p.c_y * h, 4.0 * p.c_z * b * b + 4.0 * p.c_y * h * h,
    );
    assert_relative_eq!(mck.K, k, max_relative = 1e-14);
    assert_relative_eq!(mck.C, c, max_relative = 1e-14);
    assert_relative_eq!(
        mck.M,
        SMatrix::<f64, 3, 3>::from_diagonal(&SVector::from([mc, mc, j]))
    );
    assert_eq!(model.mass_matrix(&SVector::zeros()), mck.M);
}

#[test]
fn names_and_sizes() {
    assert_eq!(ThreeDof::DOF_NAMES, ["z_c", "y_c", "theta_c"]);
    assert_eq!(
        ThreeDof::STATE_NAMES,
        ["z_c", "y_c", "theta_c", "z_c_dot", "y_c_dot", "theta_c_dot"]
    );
    assert_eq!(ThreeDof::INPUT_NAMES, ["z0"]);
    assert_eq!(ThreeDof::NX, 6);
    assert_eq!(ThreeDof::ELEMENT_NAMES.len(), 7);
    assert_eq!(ThreeDof::ELEMENT_NAMES[0], "air_spring[side=-1]");
    let info = ThreeDof::PARAMS
        .iter()
        .find(|p| p.name == "k_z")
        .map(|p| p.unit);
    assert_eq!(info, Some("N/m"));
}

#[test]
fn params_by_name() {
    let mut m = ThreeDof::default();
    assert_eq!(m.param("k_z"), Ok(2.526e5));
    m.set_param("a", 4.13e6).expect("known");
    assert_eq!(m.params.a, 4.13e6);
    let err = m.set_param("k_zz", 1.0).expect_err("unknown");
    assert!(
        err.to_string().contains("unknown parameter `k_zz`"),
        "{err}"
    );
    assert!(m.set_param("a", f64::NAN).is_err());
    // An inertia must stay positive; the rejected value is not kept.
    for (name, value) in [("m_c", 0.0), ("j_cx", -1.0e5)] {
        let before = m.params;
        let err = m.set_param(name, value).expect_err("non-positive inertia");
        assert!(
            matches!(err, carbody::model_core::ParamError::Invalid { .. }),
            "{err}"
        );
        assert!(
            err.to_string().contains("inertias must be positive"),
            "{err}"
        );
        assert_eq!(m.params, before);
    }
    m.set_param("m_c", 40_000.0).expect("positive");
    assert_eq!(m.params.m_c, 40_000.0);
}

#[test]
fn stiffness_gradient_is_the_quadratic_coupling_of_eq13() {
    // From Eq. 13: K_zz = 4 k_z + 8 a z, K_z theta = K_theta z = 8 a b^2 theta,
    // K_theta theta = ... + 8 a b^2 z (z = z_c - z0).
    let p = ThreeDofParams {
        a: 4.13e6,
        ..ThreeDofParams::default()
    };
    let m = ThreeDof::new(p);
    let x = SVector::from([0.01, -0.02, 0.003, 0.1, 0.2, -0.3]);
    let u = InputSample::new(SVector::from([0.002]), SVector::from([0.01]));
    let dk = m.stiffness_gradient(&x, &u);
    let c = 8.0 * p.a * p.b * p.b;
    let mut want = [SMatrix::<f64, 3, 3>::zeros(); 3];
    want[0][(0, 0)] = 8.0 * p.a;
    want[0][(2, 2)] = c;
    want[2][(0, 2)] = c;
    want[2][(2, 0)] = c;
    for k in 0..3 {
        assert_relative_eq!(dk[k], want[k], max_relative = 1e-13);
        // And central differences of the generated K.
        let h = 1e-6;
        let mut xp = x;
        xp[k] += h;
        let mut xm = x;
        xm[k] -= h;
        let fd = (m.linear_mck(&xp, &u).K - m.linear_mck(&xm, &u).K) / (2.0 * h);
        assert!((dk[k] - fd).abs().max() <= 1e-6 * c);
    }
}
