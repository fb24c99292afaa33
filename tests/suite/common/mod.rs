//! Hand-written equations of the paper, written from the printed
//! equations (not from the model language), for comparison with the
//! generated code.
#![allow(dead_code, non_snake_case)]

pub mod ten_dof;

use carbody::models::ThreeDofParams;

/// Paper Eq. 13, solved for the accelerations.
/// State `[z_c, y_c, theta_c, z_c', y_c', theta_c']`, input `z0`, `z0'`.
pub fn eq13_rhs(p: &ThreeDofParams, x: &[f64; 6], z0: f64, z0d: f64) -> [f64; 6] {
    let [zc, yc, th, zcd, ycd, thd] = *x;
    let (mc, j, h, b) = (p.m_c, p.j_cx, p.h, p.b);
    let (kz, a, cz, ky, cy, k, g) = (p.k_z, p.a, p.c_z, p.k_y, p.c_y, p.k_arb, p.g);
    let z = zc - z0;
    let zd = zcd - z0d;
    let zdd = -(4.0 * cz * zd + 4.0 * kz * z + 4.0 * a * z * z + 4.0 * a * b * b * th * th) / mc;
    let ydd = -(4.0 * cy * (ycd - thd * h) + 4.0 * ky * (yc - th * h)) / mc;
    let thdd = -((4.0 * cz * b * b + 4.0 * cy * h * h) * thd
        + (4.0 * kz * b * b + 4.0 * ky * h * h - mc * g * h + 2.0 * k) * th
        + 8.0 * a * b * b * z * th
        - 4.0 * ky * h * yc
        - 4.0 * cy * h * ycd)
        / j;
    [zcd, ycd, thd, zdd, ydd, thdd]
}

/// Paper Eqs. 8-12: the force elements and the equations of motion
/// before substitution.
pub fn eq8_12_rhs(p: &ThreeDofParams, x: &[f64; 6], z0: f64, z0d: f64) -> [f64; 6] {
    let [zc, yc, th, zcd, ycd, thd] = *x;
    let (mc, j, h, b) = (p.m_c, p.j_cx, p.h, p.b);
    let (kz, a, cz, ky, cy, k, g) = (p.k_z, p.a, p.c_z, p.k_y, p.c_y, p.k_arb, p.g);
    let dl = zc - z0 - th * b;
    let dr = zc - z0 + th * b;
    let f_zl = kz * dl + a * dl * dl + cz * (zcd - z0d - thd * b);
    let f_zr = kz * dr + a * dr * dr + cz * (zcd - z0d + thd * b);
    let f_y = ky * (yc - th * h) + cy * (ycd - thd * h);
    let zdd = -(2.0 * f_zl + 2.0 * f_zr) / mc;
    let ydd = -(4.0 * f_y) / mc;
    let thdd =
        -(-2.0 * f_zl * b + 2.0 * f_zr * b - 4.0 * f_y * h - mc * g * th * h + 2.0 * k * th) / j;
    [zcd, ycd, thd, zdd, ydd, thdd]
}

/// Hand-written Jacobian of Eq. 13, `d rhs / d x`, row-major 6 x 6.
pub fn eq13_jacobian(p: &ThreeDofParams, x: &[f64; 6], z0: f64) -> [[f64; 6]; 6] {
    let [zc, _yc, th, _zcd, _ycd, _thd] = *x;
    let (mc, j, h, b) = (p.m_c, p.j_cx, p.h, p.b);
    let (kz, a, cz, ky, cy, k, g) = (p.k_z, p.a, p.c_z, p.k_y, p.c_y, p.k_arb, p.g);
    let z = zc - z0;
    let mut jac = [[0.0; 6]; 6];
    jac[0][3] = 1.0;
    jac[1][4] = 1.0;
    jac[2][5] = 1.0;
    // z'' row
    jac[3][0] = -(4.0 * kz + 8.0 * a * z) / mc;
    jac[3][2] = -(8.0 * a * b * b * th) / mc;
    jac[3][3] = -(4.0 * cz) / mc;
    // y'' row
    jac[4][1] = -(4.0 * ky) / mc;
    jac[4][2] = (4.0 * ky * h) / mc;
    jac[4][4] = -(4.0 * cy) / mc;
    jac[4][5] = (4.0 * cy * h) / mc;
    // theta'' row
    jac[5][0] = -(8.0 * a * b * b * th) / j;
    jac[5][1] = (4.0 * ky * h) / j;
    jac[5][2] =
        -(4.0 * kz * b * b + 4.0 * ky * h * h - mc * g * h + 2.0 * k + 8.0 * a * b * b * z) / j;
    jac[5][4] = (4.0 * cy * h) / j;
    jac[5][5] = -(4.0 * cz * b * b + 4.0 * cy * h * h) / j;
    jac
}

/// The lower-centre sway radius `rho = y / theta` (m/rad) of the undamped
/// lateral-roll block of Eq. 13, `K - lambda M` singular for the smaller
/// root `lambda` of `m J l^2 - (k11 J + k22 m) l + k11 k22 - k12^2 = 0`.
pub fn lower_sway_radius(p: &ThreeDofParams) -> f64 {
    let k11 = 4.0 * p.k_y;
    let k12 = -4.0 * p.k_y * p.h;
    let k22 = 4.0 * p.k_z * p.b * p.b + 4.0 * p.k_y * p.h * p.h - p.m_c * p.g * p.h + 2.0 * p.k_arb;
    let (a, b, c) = (
        p.m_c * p.j_cx,
        -(k11 * p.j_cx + k22 * p.m_c),
        k11 * k22 - k12 * k12,
    );
    let lambda = (-b - (b * b - 4.0 * a * c).sqrt()) / (2.0 * a);
    -k12 / (k11 - lambda * p.m_c)
}
