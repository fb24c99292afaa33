//! The natural frequencies of `carbody modes --model ten-dof` against an
//! eigen-solve written here of the hand-written 10-DOF (the resolved
//! Eqs. 42-57 in `tests/suite/common/ten_dof.rs`, not the model language):
//! `M^-1 K` is minus the acceleration block of the hand-written Jacobian
//! at rest, `M` the diagonal of the declared inertias, and the symmetric
//! `S = M^1/2 (M^-1 K) M^-1/2 = M^-1/2 K M^-1/2` is diagonalized by cyclic
//! Jacobi rotations (Golub & Van Loan, Matrix Computations, 4th ed.,
//! Sec. 8.5), both in `tests/suite/common/ten_dof.rs`.

use crate::common::ten_dof as hand;

use std::process::Command;

use hand::{jacobi_eigenvalues, natural_frequencies_hz, NQ};

#[test]
fn jacobi_finds_the_eigenvalues_of_a_known_matrix() {
    // diag(1..10) turned by a rotation in the (0, 9) and (2, 5) planes:
    // the eigenvalues stay 1..10.
    let mut a = [[0.0; NQ]; NQ];
    for (i, row) in a.iter_mut().enumerate() {
        row[i] = (i + 1) as f64;
    }
    for (p, q, angle) in [(0, 9, 0.3_f64), (2, 5, 1.1)] {
        let (c, s) = (angle.cos(), angle.sin());
        let mut b = a;
        for k in 0..NQ {
            b[k][p] = c * a[k][p] - s * a[k][q];
            b[k][q] = s * a[k][p] + c * a[k][q];
        }
        a = b;
        for k in 0..NQ {
            b[p][k] = c * a[p][k] - s * a[q][k];
            b[q][k] = s * a[p][k] + c * a[q][k];
        }
        a = b;
    }
    let ev = jacobi_eigenvalues(a);
    for (i, v) in ev.iter().enumerate() {
        assert!((v - (i + 1) as f64).abs() <= 1e-13, "{ev:?}");
    }
}

#[test]
fn ten_dof_natural_frequencies_match_a_hand_written_eigen_solve() {
    let model = carbody::presets::ten_dof("paper").expect("preset");
    let want = natural_frequencies_hz(&model.params);

    let out = Command::new(env!("CARGO_BIN_EXE_carbody"))
        .args([
            "modes", "--model", "ten-dof", "--preset", "paper", "--format", "json",
        ])
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    let mut got: Vec<f64> = v["modes"]
        .as_array()
        .expect("modes")
        .iter()
        .map(|m| m["frequency_hz"].as_f64().expect("frequency"))
        .collect();
    got.sort_by(f64::total_cmp);
    assert_eq!(got.len(), NQ);
    // Both are eigenvalues of the same symmetric matrix: a backward stable
    // solver errs by about eps |S| = 2.2e-16 x (2 pi 18.4 Hz)^2 = 3e-12 in
    // w^2, which at the lowest mode (w^2 = (2 pi 0.47)^2 = 8.9) is 3e-13
    // relative, half that in the frequency. 1e-9 leaves a wide margin and
    // is far below what a different reading of one stiffness or lever
    // would move (1e-3 and more).
    for (g, w) in got.iter().zip(&want) {
        assert!((g - w).abs() <= 1e-9 * w, "modes {got:?}\nby hand {want:?}");
    }
}
