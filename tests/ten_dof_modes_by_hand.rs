//! The natural frequencies of `carbody modes --model ten-dof` against an
//! eigen-solve written here of the hand-written 10-DOF (the resolved
//! Eqs. 42-57 in `tests/common/ten_dof.rs`, not the model language):
//! `M^-1 K` is minus the acceleration block of the hand-written Jacobian
//! at rest, `M` the diagonal of the declared inertias, and the symmetric
//! `S = M^1/2 (M^-1 K) M^-1/2 = M^-1/2 K M^-1/2` is diagonalized by cyclic
//! Jacobi rotations (Golub & Van Loan, Matrix Computations, 4th ed.,
//! Sec. 8.5).

#[path = "common/ten_dof.rs"]
mod hand;

use std::f64::consts::PI;
use std::process::Command;

use hand::{ten_dof_jacobian, NQ, NX};

/// The eigenvalues of the symmetric `a`, ascending, by cyclic Jacobi
/// rotations until every off-diagonal entry is below `1e-15` of the
/// largest diagonal one.
fn jacobi_eigenvalues(mut a: [[f64; NQ]; NQ]) -> Vec<f64> {
    for _sweep in 0..100 {
        let scale = (0..NQ).map(|i| a[i][i].abs()).fold(0.0_f64, f64::max);
        let off = (0..NQ)
            .flat_map(|i| (0..NQ).filter(move |j| *j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[i][j].abs())
            .fold(0.0_f64, f64::max);
        if off <= 1e-15 * scale {
            break;
        }
        for p in 0..NQ {
            for q in p + 1..NQ {
                if a[p][q] == 0.0 {
                    continue;
                }
                // The rotation that zeroes a[p][q]: t = tan(angle), the
                // smaller root of t^2 + 2 theta t - 1 = 0.
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for row in a.iter_mut() {
                    let (akp, akq) = (row[p], row[q]);
                    row[p] = c * akp - s * akq;
                    row[q] = s * akp + c * akq;
                }
                let (rp, rq) = (a[p], a[q]);
                for k in 0..NQ {
                    a[p][k] = c * rp[k] - s * rq[k];
                    a[q][k] = s * rp[k] + c * rq[k];
                }
            }
        }
    }
    let mut ev: Vec<f64> = (0..NQ).map(|i| a[i][i]).collect();
    ev.sort_by(f64::total_cmp);
    ev
}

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
    let p = model.params;
    let jac = ten_dof_jacobian(&p, &[0.0; NX]);
    // The inertias of the declaration's `dofs` section, in the order of q.
    let m = [
        p.m_b, p.m_b, p.j_by, p.m_b, p.m_b, p.j_by, p.m_c, p.m_c, p.j_cy, p.j_cx,
    ];
    let mut s = [[0.0; NQ]; NQ];
    for i in 0..NQ {
        for j in 0..NQ {
            // M^-1 K = -d(q'')/dq.
            let d = -jac[NQ + i][j];
            s[i][j] = (m[i] / m[j]).sqrt() * d;
        }
    }
    // S must be symmetric for a conservative linear stiffness: a check of
    // the hand-written equations themselves.
    for i in 0..NQ {
        for j in 0..i {
            let scale = s[i][i].abs().max(s[j][j].abs());
            assert!(
                (s[i][j] - s[j][i]).abs() <= 1e-12 * scale,
                "S[{i}][{j}] = {} vs {}",
                s[i][j],
                s[j][i]
            );
        }
    }
    let want: Vec<f64> = jacobi_eigenvalues(s)
        .iter()
        .map(|w2| w2.sqrt() / (2.0 * PI))
        .collect();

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
