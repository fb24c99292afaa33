//! Hill's determinant of the damped Mathieu oscillator
//! `x'' + 2 zeta w0 x' + w0^2 (1 + eps cos w t) x = 0`: the boundary of
//! its principal instability tongue, independent of any integration.

use model_core::nalgebra::DMatrix;

/// Odd harmonics of `nu = w / 2` in Hill's determinant.
const HILL_HARMONICS: usize = 12;

/// Hill's determinant of the principal tongue: the `T`-antiperiodic
/// solutions (multiplier -1) are `x = sum_(k odd) a_k cos k nu t +
/// b_k sin k nu t`, `nu = w / 2`. With `cos 2 nu t cos k nu t =
/// (cos (k+2) + cos (k-2)) / 2` (and `cos(-nu t) = cos nu t`,
/// `sin(-nu t) = -sin nu t` folding `k = 1` onto itself), the balance of
/// `cos k nu t` and `sin k nu t`, divided by `w0^2`, is
///
/// ```text
/// (1 - (k nu / w0)^2) a_k + 2 zeta k nu / w0 b_k + eps / 2 (a_(k-2) + a_(k+2)) [+ eps / 2 a_1 at k = 1] = 0
/// (1 - (k nu / w0)^2) b_k - 2 zeta k nu / w0 a_k + eps / 2 (b_(k-2) + b_(k+2)) [- eps / 2 b_1 at k = 1] = 0
/// ```
///
/// truncated after `HILL_HARMONICS` odd harmonics.
pub fn hill_determinant(w0: f64, zeta: f64, omega: f64, eps: f64) -> f64 {
    let n = HILL_HARMONICS;
    let nu = omega / 2.0;
    let mut h = DMatrix::<f64>::zeros(2 * n, 2 * n);
    for i in 0..n {
        let k = (2 * i + 1) as f64;
        let r = k * nu / w0;
        let (a, b) = (2 * i, 2 * i + 1);
        h[(a, a)] = 1.0 - r * r;
        h[(a, b)] = 2.0 * zeta * r;
        h[(b, b)] = 1.0 - r * r;
        h[(b, a)] = -2.0 * zeta * r;
        if i > 0 {
            h[(a, 2 * (i - 1))] += eps / 2.0;
            h[(b, 2 * (i - 1) + 1)] += eps / 2.0;
        } else {
            h[(a, a)] += eps / 2.0;
            h[(b, b)] -= eps / 2.0;
        }
        if i + 1 < n {
            h[(a, 2 * (i + 1))] += eps / 2.0;
            h[(b, 2 * (i + 1) + 1)] += eps / 2.0;
        }
    }
    h.determinant()
}

/// The smallest `eps > 0` where Hill's determinant changes sign at
/// `omega`: a scan, then bisection to `1e-14`.
pub fn hill_boundary(w0: f64, zeta: f64, omega: f64, eps_max: f64) -> f64 {
    let scan = 2000;
    let d = |e: f64| hill_determinant(w0, zeta, omega, e);
    let mut lo = 0.0;
    let mut d_lo = d(lo);
    for i in 1..=scan {
        let hi = eps_max * i as f64 / scan as f64;
        let d_hi = d(hi);
        if d_hi.signum() != d_lo.signum() {
            let (mut a, mut b) = (lo, hi);
            while b - a > 1e-14 {
                let m = 0.5 * (a + b);
                if d(m).signum() == d_lo.signum() {
                    a = m;
                } else {
                    b = m;
                }
            }
            return 0.5 * (a + b);
        }
        lo = hi;
        d_lo = d_hi;
    }
    panic!("no tongue boundary below eps = {eps_max} at omega = {omega}");
}
