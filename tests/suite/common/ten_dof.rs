//! The 10-DOF vehicle by hand, written from the resolved equations of the
//! paper reading (Eqs. 42-57 with the signs from virtual work), not from
//! the model language: the force of each element, then each equation of
//! motion as the printed sum of forces.
//!
//! State `x = [q, q']` with
//! `q = [z_b1, y_b1, phi_b1, z_b2, y_b2, phi_b2, z_c, y_c, phi_c, theta_c]`;
//! inputs `u = [z_t1, z_t2, z_t3, z_t4]` and their rates `ud`.
#![allow(dead_code, non_snake_case)]

use carbody::models::TenDofParams;

/// Number of DOFs and of states.
pub const NQ: usize = 10;
pub const NX: usize = 20;

// Indices of the DOFs in q.
const ZB: [usize; 2] = [0, 3];
const YB: [usize; 2] = [1, 4];
const PB: [usize; 2] = [2, 5];
const ZC: usize = 6;
const YC: usize = 7;
const PC: usize = 8;
const TC: usize = 9;

/// Sign of the wheelset's lever on its bogie: the front wheelset (1, 3)
/// at `-l_b`, the rear one (2, 4) at `+l_b`.
fn end(k: usize) -> f64 {
    if k % 2 == 0 {
        -1.0
    } else {
        1.0
    }
}

/// Sign of a bogie's lever on the car body: bogie 1 at `-l_c`
/// (`d_r1 = ... - l_c phi_c ...`), bogie 2 at `+l_c`.
fn bogie_end(i: usize) -> f64 {
    if i == 0 {
        -1.0
    } else {
        1.0
    }
}

/// All element forces of the resolved Eqs. 42-47 at one state.
#[derive(Debug, Clone, Copy)]
pub struct Forces {
    /// `F_pk`, primary vertical of wheelset k (one of its two springs).
    pub f_p: [f64; 4],
    /// `F_pyi`, primary lateral of bogie i (one of four).
    pub f_py: [f64; 2],
    /// `F_pxi = (k_px phi_bi + c_px phi_bi') d5` (one of four).
    pub f_px: [f64; 2],
    /// `F_ri`, right air spring and damper of bogie i.
    pub f_r: [f64; 2],
    /// `F_li`, left air spring and damper of bogie i.
    pub f_l: [f64; 2],
    /// `F_yi`, secondary lateral of bogie i (one of two).
    pub f_y: [f64; 2],
    /// `F_xi`, secondary longitudinal of bogie i (one of two).
    pub f_x: [f64; 2],
}

/// The lever arms `e = H1 - H3`, `e_b = H2 - H4`, `d5 = H5 - H2`.
pub fn levers(p: &TenDofParams) -> (f64, f64, f64) {
    (p.h_1 - p.h_3, p.h_2 - p.h_4, p.h_5 - p.h_2)
}

/// Eqs. 42-47 as resolved.
pub fn forces(p: &TenDofParams, x: &[f64; NX], u: &[f64; 4], ud: &[f64; 4]) -> Forces {
    let (q, v) = (&x[..NQ], &x[NQ..]);
    let (e, eb, d5) = levers(p);
    let mut f = Forces {
        f_p: [0.0; 4],
        f_py: [0.0; 2],
        f_px: [0.0; 2],
        f_r: [0.0; 2],
        f_l: [0.0; 2],
        f_y: [0.0; 2],
        f_x: [0.0; 2],
    };
    for k in 0..4 {
        let i = k / 2;
        let s = end(k);
        // F_pk = k_pz (z_bi -/+ l_b phi_bi - z_tk) + c_pz (rates)
        f.f_p[k] = p.k_pz * (q[ZB[i]] + s * p.l_b * q[PB[i]] - u[k])
            + p.c_pz * (v[ZB[i]] + s * p.l_b * v[PB[i]] - ud[k]);
    }
    for i in 0..2 {
        f.f_py[i] = p.k_py * q[YB[i]] + p.c_py * v[YB[i]];
        f.f_px[i] = (p.k_px * q[PB[i]] + p.c_px * v[PB[i]]) * d5;
        let le = bogie_end(i);
        for side in [1.0, -1.0] {
            // d = z_c +/- b theta_c -/+ l_c phi_c - z_bi
            let d = q[ZC] + side * p.b * q[TC] + le * p.l_c * q[PC] - q[ZB[i]];
            let dd = v[ZC] + side * p.b * v[TC] + le * p.l_c * v[PC] - v[ZB[i]];
            let force = p.k_z * d + p.a * d * d + p.c_z * dd;
            if side > 0.0 {
                f.f_r[i] = force;
            } else {
                f.f_l[i] = force;
            }
        }
        f.f_y[i] = p.k_y * (q[YC] - e * q[TC] - q[YB[i]]) + p.c_y * (v[YC] - e * v[TC] - v[YB[i]]);
        f.f_x[i] = p.k_x * (e * q[PC] - eb * q[PB[i]]) + p.c_x * (e * v[PC] - eb * v[PB[i]]);
    }
    f
}

/// Eqs. 48-57 as resolved, solved for the accelerations: `x' = [q', q'']`.
pub fn ten_dof_rhs(p: &TenDofParams, x: &[f64; NX], u: &[f64; 4], ud: &[f64; 4]) -> [f64; NX] {
    let f = forces(p, x, u, ud);
    let q = &x[..NQ];
    let (e, eb, d5) = levers(p);
    let mut out = [0.0; NX];
    out[..NQ].copy_from_slice(&x[NQ..]);
    let acc = &mut out[NQ..];
    for i in 0..2 {
        let (front, rear) = (f.f_p[2 * i], f.f_p[2 * i + 1]);
        // m_b z_bi'' = -2F_p(front) - 2F_p(rear) + F_ri + F_li
        acc[ZB[i]] = (-2.0 * front - 2.0 * rear + f.f_r[i] + f.f_l[i]) / p.m_b;
        // m_b y_bi'' = -4F_pyi + 2F_yi
        acc[YB[i]] = (-4.0 * f.f_py[i] + 2.0 * f.f_y[i]) / p.m_b;
        // J_by phi_bi'' = 2 l_b (F_p(front) - F_p(rear)) - (4F_pxi + m_b g phi_bi) d5 + 2F_xi e_b
        acc[PB[i]] = (2.0 * p.l_b * (front - rear)
            - (4.0 * f.f_px[i] + p.m_b * p.g * q[PB[i]]) * d5
            + 2.0 * f.f_x[i] * eb)
            / p.j_by;
    }
    let (fr, fl) = (f.f_r, f.f_l);
    // m_c z_c'' = -(F_r1 + F_l1 + F_r2 + F_l2)
    acc[ZC] = -(fr[0] + fl[0] + fr[1] + fl[1]) / p.m_c;
    // m_c y_c'' = -2(F_y1 + F_y2)
    acc[YC] = -2.0 * (f.f_y[0] + f.f_y[1]) / p.m_c;
    // J_cy phi_c'' = l_c (F_r1 + F_l1 - F_r2 - F_l2) - (2F_x1 + 2F_x2 - m_c g phi_c) e
    acc[PC] = (p.l_c * (fr[0] + fl[0] - fr[1] - fl[1])
        - (2.0 * f.f_x[0] + 2.0 * f.f_x[1] - p.m_c * p.g * q[PC]) * e)
        / p.j_cy;
    // J_cx theta_c'' = -b (F_r1 - F_l1 + F_r2 - F_l2) + (2F_y1 + 2F_y2 + m_c g theta_c) e - 2K theta_c
    acc[TC] = (-p.b * (fr[0] - fl[0] + fr[1] - fl[1])
        + (2.0 * f.f_y[0] + 2.0 * f.f_y[1] + p.m_c * p.g * q[TC]) * e
        - 2.0 * p.k_arb * q[TC])
        / p.j_cx;
    out
}

/// Gradients `d F / d x` of the element forces (each a row of 20).
struct Gradients {
    f_p: [[f64; NX]; 4],
    f_py: [[f64; NX]; 2],
    f_px: [[f64; NX]; 2],
    f_r: [[f64; NX]; 2],
    f_l: [[f64; NX]; 2],
    f_y: [[f64; NX]; 2],
    f_x: [[f64; NX]; 2],
}

fn gradients(p: &TenDofParams, x: &[f64; NX]) -> Gradients {
    let q = &x[..NQ];
    let (e, eb, d5) = levers(p);
    let z = [0.0; NX];
    let mut g = Gradients {
        f_p: [z; 4],
        f_py: [z; 2],
        f_px: [z; 2],
        f_r: [z; 2],
        f_l: [z; 2],
        f_y: [z; 2],
        f_x: [z; 2],
    };
    for k in 0..4 {
        let i = k / 2;
        let s = end(k);
        let r = &mut g.f_p[k];
        r[ZB[i]] = p.k_pz;
        r[PB[i]] = s * p.l_b * p.k_pz;
        r[NQ + ZB[i]] = p.c_pz;
        r[NQ + PB[i]] = s * p.l_b * p.c_pz;
    }
    for i in 0..2 {
        g.f_py[i][YB[i]] = p.k_py;
        g.f_py[i][NQ + YB[i]] = p.c_py;
        g.f_px[i][PB[i]] = p.k_px * d5;
        g.f_px[i][NQ + PB[i]] = p.c_px * d5;
        let le = bogie_end(i);
        for side in [1.0, -1.0] {
            let d = q[ZC] + side * p.b * q[TC] + le * p.l_c * q[PC] - q[ZB[i]];
            // dF/dd = k_z + 2 a d on the displacements, c_z on the rates.
            let kd = p.k_z + 2.0 * p.a * d;
            let r = if side > 0.0 {
                &mut g.f_r[i]
            } else {
                &mut g.f_l[i]
            };
            for (off, c) in [(0, kd), (NQ, p.c_z)] {
                r[off + ZC] = c;
                r[off + TC] = side * p.b * c;
                r[off + PC] = le * p.l_c * c;
                r[off + ZB[i]] = -c;
            }
        }
        for (off, c) in [(0, p.k_y), (NQ, p.c_y)] {
            g.f_y[i][off + YC] = c;
            g.f_y[i][off + TC] = -e * c;
            g.f_y[i][off + YB[i]] = -c;
        }
        for (off, c) in [(0, p.k_x), (NQ, p.c_x)] {
            g.f_x[i][off + PC] = e * c;
            g.f_x[i][off + PB[i]] = -eb * c;
        }
    }
    g
}

/// `row += c * grad`.
fn axpy(row: &mut [f64; NX], c: f64, grad: &[f64; NX]) {
    for (r, g) in row.iter_mut().zip(grad) {
        *r += c * g;
    }
}

/// The analytic Jacobian `d rhs / d x` of [`ten_dof_rhs`], row-major:
/// each acceleration row is the same sum of element forces as in the
/// equations of motion, with each force replaced by its gradient.
pub fn ten_dof_jacobian(p: &TenDofParams, x: &[f64; NX]) -> [[f64; NX]; NX] {
    let g = gradients(p, x);
    let (e, eb, d5) = levers(p);
    let mut j = [[0.0; NX]; NX];
    for (i, row) in j.iter_mut().enumerate().take(NQ) {
        row[NQ + i] = 1.0;
    }
    for i in 0..2 {
        let (front, rear) = (&g.f_p[2 * i], &g.f_p[2 * i + 1]);
        let r = &mut j[NQ + ZB[i]];
        axpy(r, -2.0 / p.m_b, front);
        axpy(r, -2.0 / p.m_b, rear);
        axpy(r, 1.0 / p.m_b, &g.f_r[i]);
        axpy(r, 1.0 / p.m_b, &g.f_l[i]);

        let r = &mut j[NQ + YB[i]];
        axpy(r, -4.0 / p.m_b, &g.f_py[i]);
        axpy(r, 2.0 / p.m_b, &g.f_y[i]);

        let r = &mut j[NQ + PB[i]];
        axpy(r, 2.0 * p.l_b / p.j_by, front);
        axpy(r, -2.0 * p.l_b / p.j_by, rear);
        axpy(r, -4.0 * d5 / p.j_by, &g.f_px[i]);
        axpy(r, 2.0 * eb / p.j_by, &g.f_x[i]);
        r[PB[i]] -= p.m_b * p.g * d5 / p.j_by;
    }
    let r = &mut j[NQ + ZC];
    for i in 0..2 {
        axpy(r, -1.0 / p.m_c, &g.f_r[i]);
        axpy(r, -1.0 / p.m_c, &g.f_l[i]);
    }
    let r = &mut j[NQ + YC];
    for i in 0..2 {
        axpy(r, -2.0 / p.m_c, &g.f_y[i]);
    }
    let r = &mut j[NQ + PC];
    for (i, s) in [(0, 1.0), (1, -1.0)] {
        axpy(r, s * p.l_c / p.j_cy, &g.f_r[i]);
        axpy(r, s * p.l_c / p.j_cy, &g.f_l[i]);
        axpy(r, -2.0 * e / p.j_cy, &g.f_x[i]);
    }
    r[PC] += p.m_c * p.g * e / p.j_cy;
    let r = &mut j[NQ + TC];
    for i in 0..2 {
        axpy(r, -p.b / p.j_cx, &g.f_r[i]);
        axpy(r, p.b / p.j_cx, &g.f_l[i]);
        axpy(r, 2.0 * e / p.j_cx, &g.f_y[i]);
    }
    r[TC] += (p.m_c * p.g * e - 2.0 * p.k_arb) / p.j_cx;
    j
}

/// A Jacobian of [`ten_dof_rhs`] by central finite differences, for
/// comparison only (steps `1e-6 max(|x_c|, 1e-3)`).
pub fn ten_dof_jacobian_fd(
    p: &TenDofParams,
    x: &[f64; NX],
    u: &[f64; 4],
    ud: &[f64; 4],
) -> [[f64; NX]; NX] {
    let mut j = [[0.0; NX]; NX];
    for c in 0..NX {
        let h = 1e-6 * x[c].abs().max(1e-3);
        let (mut xp, mut xm) = (*x, *x);
        xp[c] += h;
        xm[c] -= h;
        let (fp, fm) = (ten_dof_rhs(p, &xp, u, ud), ten_dof_rhs(p, &xm, u, ud));
        for r in 0..NX {
            j[r][c] = (fp[r] - fm[r]) / (2.0 * h);
        }
    }
    j
}

/// The eigenvalues of the symmetric `a`, ascending, by cyclic Jacobi
/// rotations until every off-diagonal entry is below `1e-15` of the
/// largest diagonal one.
pub fn jacobi_eigenvalues(mut a: [[f64; NQ]; NQ]) -> Vec<f64> {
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

/// The undamped natural frequencies (Hz, ascending) of the hand-written
/// equations at rest: `M^-1 K` is minus the acceleration block of
/// [`ten_dof_jacobian`] at `x = 0`, `M` the diagonal of the declared
/// inertias, and the symmetric `S = M^1/2 (M^-1 K) M^-1/2 = M^-1/2 K M^-1/2`
/// goes to [`jacobi_eigenvalues`]. Panics unless `S` is symmetric (a
/// conservative linear stiffness), a check of the equations themselves.
pub fn natural_frequencies_hz(p: &TenDofParams) -> Vec<f64> {
    let jac = ten_dof_jacobian(p, &[0.0; NX]);
    // The inertias of the declaration's `dofs` section, in the order of q.
    let m = [
        p.m_b, p.m_b, p.j_by, p.m_b, p.m_b, p.j_by, p.m_c, p.m_c, p.j_cy, p.j_cx,
    ];
    let mut s = [[0.0; NQ]; NQ];
    for i in 0..NQ {
        for j in 0..NQ {
            // M^-1 K = -d(q'')/dq.
            s[i][j] = (m[i] / m[j]).sqrt() * -jac[NQ + i][j];
        }
    }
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
    jacobi_eigenvalues(s)
        .iter()
        .map(|w2| w2.sqrt() / (2.0 * std::f64::consts::PI))
        .collect()
}
