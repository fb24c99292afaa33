//! Least-squares quadratic fit of the stiffness against the amplitude
//! (the paper's Fig. 4 and Eq. 7), and its readings in the paper's units.

use crate::number::Shortest;
use std::f64::consts::PI;
use std::fmt::Write as _;

use nalgebra::{SMatrix, SVector};

use super::AirSpringError;

/// Eq. 7 as printed, `[a0, k_z, a]` of `a x^2 + k_z x + a0`, units not
/// stated (the stiffness in MN/m, judging by `a0`).
pub const EQ7_PAPER: [f64; 3] = [0.2526, -0.0008, 0.0413];

/// A unit convention for Eq. 7: the stiffness in MN/m, the amplitude in
/// the variant's length unit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Eq7Reading {
    /// Amplitude in m.
    Metres,
    /// Amplitude in cm.
    Centimetres,
    /// Amplitude in mm.
    Millimetres,
}

impl Eq7Reading {
    /// All readings.
    pub const ALL: [Eq7Reading; 3] = [Self::Metres, Self::Centimetres, Self::Millimetres];

    /// Metres per unit of the amplitude.
    pub fn metres_per_unit(self) -> f64 {
        match self {
            Self::Metres => 1.0,
            Self::Centimetres => 1e-2,
            Self::Millimetres => 1e-3,
        }
    }

    /// Name of the length unit.
    pub fn unit(self) -> &'static str {
        match self {
            Self::Metres => "m",
            Self::Centimetres => "cm",
            Self::Millimetres => "mm",
        }
    }

    /// The paper's Eq. 7 in this reading at the amplitude `x` (m), in N/m.
    pub fn paper_stiffness(self, x: f64) -> f64 {
        let u = x / self.metres_per_unit();
        let [a0, kz, a] = EQ7_PAPER;
        1e6 * (a0 + kz * u + a * u * u)
    }
}

/// `K(X) = c0 + c1 X + c2 X^2` fitted by least squares.
#[derive(Debug, Clone, PartialEq)]
pub struct QuadraticFit {
    /// Constant term (N/m): the small-amplitude stiffness, Eq. 7's `a0`.
    pub c0: f64,
    /// Linear term (N/m^2): Eq. 7's `k_z`.
    pub c1: f64,
    /// Quadratic term (N/m^3): Eq. 7's `a`.
    pub c2: f64,
    /// Amplitudes fitted (m).
    pub x: Vec<f64>,
    /// Stiffness data fitted (N/m).
    pub k: Vec<f64>,
    /// Residuals `K_i - fit(X_i)` (N/m).
    pub residuals: Vec<f64>,
}

impl QuadraticFit {
    /// The fitted stiffness at the amplitude `x` (m), in N/m.
    pub fn eval(&self, x: f64) -> f64 {
        self.c0 + x * (self.c1 + x * self.c2)
    }

    /// RMS of the residuals (N/m).
    pub fn rms_residual(&self) -> f64 {
        let n = self.residuals.len().max(1) as f64;
        (self.residuals.iter().map(|r| r * r).sum::<f64>() / n).sqrt()
    }

    /// Coefficient of determination `1 - SS_res / SS_tot` (1 for constant
    /// data fitted exactly).
    pub fn r_squared(&self) -> f64 {
        let n = self.k.len().max(1) as f64;
        let mean = self.k.iter().sum::<f64>() / n;
        let ss_tot: f64 = self.k.iter().map(|k| (k - mean).powi(2)).sum();
        let ss_res: f64 = self.residuals.iter().map(|r| r * r).sum();
        if ss_tot == 0.0 {
            1.0
        } else {
            1.0 - ss_res / ss_tot
        }
    }

    /// `[a0, k_z, a]` of Eq. 7 in the reading `r`: the stiffness in MN/m,
    /// the amplitude in `r`'s unit.
    pub fn in_reading(&self, r: Eq7Reading) -> [f64; 3] {
        let l = r.metres_per_unit();
        [self.c0 * 1e-6, self.c1 * l * 1e-6, self.c2 * l * l * 1e-6]
    }

    /// RMS difference (N/m) over the fitted amplitudes between the paper's
    /// Eq. 7 in reading `r` and this fit.
    pub fn rms_difference_to_paper(&self, r: Eq7Reading) -> f64 {
        let n = self.x.len().max(1) as f64;
        let s: f64 = self
            .x
            .iter()
            .map(|&x| (r.paper_stiffness(x) - self.eval(x)).powi(2))
            .sum();
        (s / n).sqrt()
    }

    /// The reading in which Eq. 7 comes closest to this fit, with the RMS
    /// difference (N/m).
    pub fn closest_reading(&self) -> (Eq7Reading, f64) {
        let mut best = (Eq7Reading::Metres, f64::INFINITY);
        for r in Eq7Reading::ALL {
            let d = self.rms_difference_to_paper(r);
            if d < best.1 {
                best = (r, d);
            }
        }
        best
    }

    /// Coefficients `[k, beta, gamma]` of the odd force law
    /// `F(d) = k d + beta |d| d + gamma d^3` (N/m, N/m^2, N/m^3) whose
    /// first-harmonic stiffness under `d = X sin(w t)` is exactly this fit:
    /// `k = c0`, `beta = 3 pi c1 / 8`, `gamma = 4 c2 / 3`.
    pub fn odd_force_coefficients(&self) -> [f64; 3] {
        [self.c0, 3.0 * PI * self.c1 / 8.0, 4.0 * self.c2 / 3.0]
    }

    /// The odd force law of [`QuadraticFit::odd_force_coefficients`] at the
    /// deflection `d` (m), in N (relative to the static load).
    pub fn odd_force(&self, d: f64) -> f64 {
        let [k, beta, gamma] = self.odd_force_coefficients();
        k * d + beta * d.abs() * d + gamma * d * d * d
    }

    /// A text report: the fit in SI, in every Eq. 7 reading next to the
    /// paper's numbers, the residuals and the equivalent odd force law.
    pub fn report(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "K(X) = {} N/m^3 X^2 + {} N/m^2 X + {} N/m   (X in m)",
            Shortest(self.c2),
            Shortest(self.c1),
            Shortest(self.c0)
        );
        let _ = writeln!(
            s,
            "RMS residual {} N/m, R^2 = {}",
            Shortest(self.rms_residual()),
            Shortest(self.r_squared())
        );
        let [pa0, pkz, pa] = EQ7_PAPER;
        let _ = writeln!(
            s,
            "Eq. 7 reading          {:>22}  {:>22}  {:>22}  {:>22}",
            "a [MN/m/unit^2]", "k_z [MN/m/unit]", "a0 [MN/m]", "RMS diff [N/m]"
        );
        for r in Eq7Reading::ALL {
            let [a0, kz, a] = self.in_reading(r);
            let _ = writeln!(
                s,
                "  X in {:<3}, K in MN/m  {:>22}  {:>22}  {:>22}  {:>22}",
                r.unit(),
                Shortest(a).to_string(),
                Shortest(kz).to_string(),
                Shortest(a0).to_string(),
                Shortest(self.rms_difference_to_paper(r)).to_string()
            );
        }
        let _ = writeln!(
            s,
            "  paper (Eq. 7)        {:>22}  {:>22}  {:>22}",
            Shortest(pa).to_string(),
            Shortest(pkz).to_string(),
            Shortest(pa0).to_string()
        );
        let [k, beta, gamma] = self.odd_force_coefficients();
        let _ = writeln!(
            s,
            "Odd force law with this first-harmonic stiffness: \
             F(d) = {} N/m d + {} N/m^2 |d| d + {} N/m^3 d^3",
            Shortest(k),
            Shortest(beta),
            Shortest(gamma)
        );
        s
    }
}

/// Least-squares fit of `K(X) = c0 + c1 X + c2 X^2` to amplitudes `x` (m)
/// and stiffnesses `k` (N/m).
///
/// The amplitudes are scaled by their largest magnitude before the 3x3
/// normal equations are solved, which keeps them well conditioned.
///
/// # Errors
/// [`AirSpringError::InvalidInput`] when the slices differ in length, hold
/// fewer than three distinct amplitudes, or hold a non-finite value.
pub fn fit_quadratic(x: &[f64], k: &[f64]) -> Result<QuadraticFit, AirSpringError> {
    let invalid = |name, value, reason| {
        Err(AirSpringError::InvalidInput {
            name,
            value,
            reason,
        })
    };
    if x.len() != k.len() {
        return invalid("k", k.len() as f64, "needs one stiffness per amplitude");
    }
    if let Some(v) = x.iter().chain(k).find(|v| !v.is_finite()) {
        return invalid("x", *v, "amplitudes and stiffnesses must be finite");
    }
    let mut distinct: Vec<f64> = x.to_vec();
    distinct.sort_by(f64::total_cmp);
    distinct.dedup();
    if distinct.len() < 3 {
        return invalid(
            "x",
            distinct.len() as f64,
            "needs at least three distinct amplitudes",
        );
    }
    let scale = x.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let mut ata = SMatrix::<f64, 3, 3>::zeros();
    let mut atb = SVector::<f64, 3>::zeros();
    for (&xi, &ki) in x.iter().zip(k) {
        let s = xi / scale;
        let row = SVector::<f64, 3>::from([1.0, s, s * s]);
        ata += row * row.transpose();
        atb += row * ki;
    }
    let Some(beta) = ata.lu().solve(&atb) else {
        return invalid("x", scale, "amplitudes too close to fit a quadratic");
    };
    let c0 = beta[0];
    let c1 = beta[1] / scale;
    let c2 = beta[2] / (scale * scale);
    let residuals = x
        .iter()
        .zip(k)
        .map(|(&xi, &ki)| ki - (c0 + xi * (c1 + xi * c2)))
        .collect();
    Ok(QuadraticFit {
        c0,
        c1,
        c2,
        x: x.to_vec(),
        k: k.to_vec(),
        residuals,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_an_exact_quadratic() {
        let x: Vec<f64> = (1..=8).map(|i| 0.002 * f64::from(i)).collect();
        let k: Vec<f64> = x.iter().map(|x| 2.5e5 - 8e5 * x + 4.1e8 * x * x).collect();
        let fit = fit_quadratic(&x, &k).unwrap_or_else(|e| panic!("{e}"));
        assert!((fit.c0 - 2.5e5).abs() < 1e-6);
        assert!((fit.c1 + 8e5).abs() < 1e-3);
        assert!((fit.c2 - 4.1e8).abs() < 1e-1);
        assert!(fit.rms_residual() < 1e-6);
        // 4.1e8 N/m^3 is 0.041 MN/m per cm^2.
        let [a0, kz, a] = fit.in_reading(Eq7Reading::Centimetres);
        assert!(
            (a0 - 0.25).abs() < 1e-12 && (kz + 0.008).abs() < 1e-12 && (a - 0.041).abs() < 1e-9
        );
    }

    #[test]
    fn the_paper_fit_is_closest_in_its_own_reading() {
        for r in Eq7Reading::ALL {
            let x: Vec<f64> = (1..=6)
                .map(|i| 5.0 * r.metres_per_unit() * f64::from(i))
                .collect();
            let k: Vec<f64> = x.iter().map(|&x| r.paper_stiffness(x)).collect();
            let fit = fit_quadratic(&x, &k).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(fit.closest_reading().0, r);
            let got = fit.in_reading(r);
            for (g, p) in got.iter().zip(EQ7_PAPER) {
                assert!((g - p).abs() < 1e-9, "{got:?}");
            }
        }
    }

    #[test]
    fn the_odd_force_law_has_the_fitted_first_harmonic_stiffness() {
        let fit = QuadraticFit {
            c0: 2.5e5,
            c1: 3e6,
            c2: 4e8,
            x: vec![],
            k: vec![],
            residuals: vec![],
        };
        for x in [0.002, 0.01, 0.03] {
            // First harmonic of F(X sin th) by a fine periodic rule.
            let n = 4096;
            let mut s1 = 0.0;
            for j in 0..n {
                let th = 2.0 * PI * f64::from(j) / f64::from(n);
                s1 += fit.odd_force(x * th.sin()) * th.sin();
            }
            let k1 = 2.0 * s1 / f64::from(n) / x;
            assert!(
                (k1 - fit.eval(x)).abs() < 1e-9 * fit.eval(x),
                "{k1} vs {}",
                fit.eval(x)
            );
        }
    }

    #[test]
    fn bad_data_is_rejected() {
        assert!(fit_quadratic(&[0.01, 0.02], &[1.0, 2.0]).is_err());
        assert!(fit_quadratic(&[0.01, 0.01, 0.01], &[1.0, 2.0, 3.0]).is_err());
        assert!(fit_quadratic(&[0.01, 0.02, 0.03], &[1.0, 2.0]).is_err());
        assert!(fit_quadratic(&[0.01, 0.02, f64::NAN], &[1.0, 2.0, 3.0]).is_err());
    }
}
