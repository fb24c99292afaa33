//! The method of multiple scales for a 2:1 resonance between a forced
//! driver mode and a parametrically excited sway mode (paper Eqs. 16-39),
//! in physical units. The method is that of Nayfeh & Mook, *Nonlinear
//! Oscillations*, Wiley 1979, Ch. 6 (two-degree-of-freedom systems with
//! quadratic nonlinearities and a 2:1 internal resonance, the higher mode
//! excited).
//!
//! Everything here starts from the coefficients of Eq. 16
//! ([`MmsCoefficients`]) and knows no vehicle. They come from the two
//! projected equations of a mode pair ([`PairEquations`],
//! [`MmsCoefficients::from_pair`]) or from the mass-normalized modes of
//! any model ([`MmsCoefficients::from_modal_pair`], below). The paper's
//! 3-DOF car body (Eq. 13), its closed-form sway modes and its two
//! projections on one sway mode (the exact one, [`Projection::Exact`],
//! and the printed Eqs. 14/15, [`Projection::Literal`]) live with the
//! paper's models, in the facade (`carbody::sway::CarBodyParams`); the
//! deprecated [`CarBodyParams`] and [`MmsCoefficients::new`] here compute
//! the same numbers.
//!
//! # Eq. 16
//!
//! ```text
//! z'' + mu1 z' + w1^2 z + alpha1 z^2 + alpha2 theta^2 = F cos(w t)
//! theta'' + mu2 theta' + w2^2 theta + alpha3 theta z = 0
//! ```
//!
//! `z` is the driver coordinate (for the car body the relative bounce
//! `z = z_c - z0`, m) and `theta` the sway coordinate (the roll, rad).
//! `F = A0 w^2` is the inertial forcing of a base moving as
//! `A0 cos(w t)` under a driver measured from it, so the thresholds are
//! base amplitudes `A0` (m). For the car body's exact projection
//! (`M = M_c`, `J = J_cx`, `rho` the sway radius, `I = J + M rho^2`)
//!
//! ```text
//! mu1 = 4 c_z / M,  w1^2 = 4 k_z / M,  alpha1 = 4 a / M,  alpha2 = 4 a b^2 / M
//! mu2 = (4 c_y (rho - h)^2 + 4 c_z b^2) / I,  alpha3 = 8 a b^2 / I
//! w2^2 = (4 k_y (rho - h)^2 + 4 k_z b^2 - M g h + 2 k_arb) / I
//! ```
//!
//! # The exact projection from the modes
//! [`super::resonance`] writes any model about a rest point in its
//! mass-normalized modal coordinates `eta_r` (`phi_r^T M phi_r = 1`;
//! `eta` in sqrt(kg) m for a translation, sqrt(kg m^2) rad for a
//! rotation):
//!
//! ```text
//! eta_a'' + mu_a eta_a' + w_a^2 eta_a + A1 eta_a^2 + A2 eta_b^2 = f_a
//! eta_b'' + mu_b eta_b' + w_b^2 eta_b + A3 eta_a eta_b = 0
//! A1 = Gamma_aaa / 2,  A2 = Gamma_abb / 2,  A3 = (Gamma_bab + Gamma_bba) / 2
//! ```
//!
//! ([`super::PairCoefficients`], the non-resonant terms left out). Eq. 16's
//! coordinates are the DOFs of the driver's bounce and of the sway's roll,
//! `z = s_a eta_a` and `theta = s_b eta_b` with `s_a = phi_a,z` (m per
//! sqrt(kg) m) and `s_b = phi_b,theta` (rad per sqrt(kg m^2) rad). Put
//! them in and multiply the driver's row by `s_a`, the sway's by `s_b`:
//!
//! ```text
//! mu1 = mu_a,  w1^2 = w_a^2,  alpha1 = A1 / s_a,  alpha2 = A2 s_a / s_b^2
//! mu2 = mu_b,  w2^2 = w_b^2,  alpha3 = A3 / s_a,  modal inertia 1 / s_b^2
//! rho = phi_b,y / phi_b,theta
//! ```
//!
//! Each coefficient is even in the signs of `phi_a` and `phi_b`. The sway
//! mode scaled to a unit roll, `psi = phi_b / s_b`, has the modal mass
//! `psi^T M psi = 1 / s_b^2`: for the car body `psi = (rho, 1)` in
//! `(y, theta)` and `1 / s_b^2 = J + M rho^2`, the exact projection's
//! modal inertia; its `mu_b = psi^T C psi / psi^T M psi` and
//! `w_b^2 = psi^T K psi / psi^T M psi` are the exact projection's `mu2`
//! and `w2^2`. With the car body's only second derivatives
//! `H_zzz = 8 a`, `H_z theta theta = 8 a b^2` and `phi_a = e_z / sqrt(M)`
//! (`s_a = 1 / sqrt(M)`), `A2 = 4 a b^2 s_a s_b^2` and
//! `A3 = 8 a b^2 s_a s_b^2`, so `alpha2 = 4 a b^2 / M` and
//! `alpha3 = 8 a b^2 / I`: the same coefficients, so the same thresholds
//! in base amplitude. The quadratics of a model in absolute coordinates
//! (`z_c`, with the air spring seeing `z_c - z0`) are those of the
//! relative ones: the second derivatives in `z_c` at fixed `z0` are
//! those in `z`.
//!
//! # The scalings
//! The paper scales `F = eps^2 f`, `mu = eps mu_s` (Eq. 19),
//! `w = w1 + eps s1`, `w1 = 2 w2 + eps s2` (Eq. 31) and expands
//! `z = eps z11 + ...`, `theta = eps theta21 + ...` with `T1 = eps t`.
//! Every term of the solvability conditions Eqs. 32-33 carries the same
//! power `eps^2` once written with the physical `A_i = eps a_i`,
//! `mu_i = eps mu_s,i`, `sigma_i = eps s_i`, `F = eps^2 f` and
//! `d/dt = eps d/dT1`; e.g. `eps^2 (2 w1 da1/dT1 + mu_s1 a1 w1 - f sin g1)
//! = 2 w1 dA1/dt + mu1 A1 w1 - F sin g1`. So `eps` cancels: the
//! results below are the paper's formulas with every quantity physical,
//! and `eps = 0.1` (Eq. 19) changes nothing. (The code evaluates the
//! branch formulas in the scaled variables with [`PAPER_EPS`] and scales
//! back; the tests check that the result does not depend on `eps`.)
//!
//! # The slow flow (Eqs. 32-33) in Cartesian form
//! With `z = a1 cos(w t - g1)`, `theta = a2 cos(w t / 2 - (g1 + g2) / 2)`
//! (Eq. 38; `g1 = sigma1 t - beta1`, `g2 = sigma2 t + beta1 - 2 beta2`),
//! the complex amplitudes `A1 = a1 e^(i g1) = u1 + i v1` and
//! `A2 = a2 e^(i (g1 + g2) / 2) = u2 + i v2`, so that
//! `z = u1 cos(w t) + v1 sin(w t)` and
//! `theta = u2 cos(w t / 2) + v2 sin(w t / 2)`, turn Eqs. 32-33 into
//!
//! ```text
//! A1' = (-mu1 / 2 + i sigma1) A1 + i F / (2 w1) - i alpha2 / (4 w1) A2^2
//! A2' = (-mu2 / 2 + i S / 2) A2 - i alpha3 / (4 w2) A1 conj(A2),    S = sigma1 + sigma2
//! ```
//!
//! which is smooth at `a2 = 0` (the polar form is singular there), so one
//! Jacobian serves both branches. It is the first-order averaged equation
//! of Eq. 16 with `w` and `w / 2` replaced by `w1` and `w2` in the
//! denominators (the same to first order). [`SlowFlow`] evaluates it and
//! its Jacobian.
//!
//! # Steady states
//! `A1' = A2' = 0`, i.e. `da_i/dt = 0`, `dg_i/dt = 0`, so `beta1' = sigma1`
//! and `beta2' = S / 2`.
//!
//! - Single-mode branch (Eqs. 29-30), `a2 = 0`:
//!   `a1 = F / (w1 sqrt(4 sigma1^2 + mu1^2))`, `g1 = atan2(mu1, -2 sigma1)`.
//!   The paper's `g1 = -arctan(mu1 / (2 sigma1))` is the same motion
//!   (it differs by `pi` for `sigma1 > 0`, with `a1 -> -a1`).
//! - Coupled branch (Eqs. 35-37), `a2 > 0`: the `a2` equations give
//!   `sin g2 = -2 mu2 w2 / (alpha3 a1)` and `cos g2 = 2 w2 S / (alpha3 a1)`,
//!   hence `a1 = (2 w2 / |alpha3|) sqrt(mu2^2 + S^2)`, independent of `F`
//!   (the saturation). Eliminating `g1` from the `a1` equations,
//!   `F sin g1 = mu1 w1 a1 - X sin g2`, `F cos g1 = X cos g2 - 2 w1 a1 sigma1`
//!   with `X = alpha2 a2^2 / 2`, gives `X^2 + 2 p1 X + p1^2 + p2^2 - F^2 = 0`,
//!   `p1 = (2 w1 w2 / alpha3) (mu1 mu2 - 2 sigma1 S)`,
//!   `p2 = (2 w1 w2 / alpha3) (mu1 S + 2 sigma1 mu2)`, so
//!   `a2^2 = -P1 +- sqrt((2F / alpha2)^2 - P2^2)`, `P_i = 2 p_i / alpha2`:
//!
//!   ```text
//!   P1 = 4 w1 w2 / (alpha2 alpha3) (mu1 mu2 - 2 sigma1 S)
//!   P2 = 4 w1 w2 / (alpha2 alpha3) (mu1 S + 2 sigma1 mu2)
//!   ```
//!
//! The paper prints `(sigma1 - sigma2)` where `S = sigma1 + sigma2`
//! follows from its own Eq. 31 (`w ~ 2 w2 + sigma1 + sigma2`, and the roll
//! responds at `w / 2`). [`Detuning::Consistent`] uses `S`;
//! [`Detuning::Literal`] uses `sigma1 - sigma2` everywhere, which is the
//! consistent result for the opposite sign convention
//! `w1 = 2 w2 - sigma2`; its slow flow is evaluated that way.
//!
//! # Existence (the paper's conditions after Eq. 38 are garbled)
//! `a2^2` must be real and positive for each sign:
//!
//! - real: `(2F / alpha2)^2 >= P2^2`, i.e. `F >= F_sn = |alpha2 P2| / 2`;
//! - `+` root: `sqrt(..) > P1`: always when `P1 < 0`; when `P1 >= 0` only
//!   for `F > F_c = |alpha2| sqrt(P1^2 + P2^2) / 2`;
//! - `-` root: `P1 < 0` and `sqrt(..) < -P1`, i.e. `F < F_c`.
//!
//! So: `F < F_sn`, or `P1 >= 0` and `F <= F_c`: only the single-mode
//! branch (the paper's "unique" case, with `|P2|` for its `P2`);
//! `F > F_c`: one coupled solution besides the single-mode one (the paper
//! prints `f < ..` for this case); `P1 < 0` and `F_sn <= F < F_c`: two
//! coupled solutions, three in all (as printed).
//!
//! # Stability
//! From the eigenvalues of the 4x4 Jacobian of the slow flow at each
//! fixed point (1/s). On the single-mode branch it is block diagonal: the
//! bounce block has `-mu1 / 2 +- i sigma1`, the sway block has trace
//! `-mu2` and determinant `(mu2^2 + S^2) / 4 - (alpha3 a1 / (4 w2))^2`,
//! so the single-mode response loses stability exactly where its `a1`
//! reaches the coupled-branch `a1`, i.e. at `F = F_c`. Since
//! `F_c^2 = (alpha2 / 2)^2 (P1^2 + P2^2)`
//! `= (2 w1 w2 / alpha3)^2 (mu2^2 + S^2) (mu1^2 + 4 sigma1^2)`, this is also
//! where a coupled branch leaves `a2 = 0`. On the coupled branches the
//! eigenvalues are computed numerically: the `-` root is a saddle
//! ([`SlowFlowStability::UnstableReal`]); the `+` root is stable in the
//! cases tested, and where it is not, a complex pair
//! ([`SlowFlowStability::UnstableComplex`]) means an amplitude-modulated
//! response (Nayfeh & Mook, Ch. 6).
//!
//! # Threshold (Eq. 39)
//! The minimum forcing at which the sway grows from the single-mode
//! response is `F_c`; in base amplitude `A0_c = F_c / w^2`. At
//! `sigma1 = sigma2 = 0` it is Eq. 39, `F_c = 2 w1 w2 mu1 mu2 / alpha3`.
//! When `P1 < 0` the onset is subcritical: a coupled solution exists down
//! to `F_sn < F_c`, so the sway, once excited, persists below `F_c`
//! (hysteresis); see [`SwayThreshold::fold`].

use nalgebra::{DMatrix, Matrix4, Vector4};
use serde::Serialize;

use super::modes::{Sway, SwayKind};
use super::{dense_eigenvalues, AnalysisError, ModalQuadratics};
use crate::Roles;

/// The small parameter of the paper (Eq. 19). The results do not depend
/// on it (see the module docs).
pub const PAPER_EPS: f64 = 0.1;

/// Physical parameters of a 3-DOF car body on its secondary suspension
/// (Eq. 13), SI units. Four air springs, four lateral elements, the
/// anti-roll bar acting as `2 k_arb`.
///
/// Deprecated: model-core knows no vehicle. The car body and its
/// projections (exact and the paper's Eqs. 14/15) live in the facade,
/// `carbody::sway::CarBodyParams`; a model-free route to the coefficients
/// is [`MmsCoefficients::from_pair`] (the two projected equations) or
/// [`MmsCoefficients::from_modal_pair`] (the modes of any model).
#[deprecated(
    since = "0.1.0",
    note = "model-core holds no car-body parameters: use `carbody::sway::CarBodyParams` \
            (its `sway_shape` and `mms_coefficients`), or the model-free \
            `MmsCoefficients::from_pair` / `MmsCoefficients::from_modal_pair`"
)]
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CarBodyParams {
    /// Car body mass `M_c` (kg).
    pub m_c: f64,
    /// Roll moment of inertia `J_cx` (kg m^2).
    pub j_cx: f64,
    /// Height of the centre of gravity above the secondary suspension `h` (m).
    pub h: f64,
    /// Half lateral span of the secondary suspension `b` (m).
    pub b: f64,
    /// Linear vertical stiffness of one air spring `k_z` (N/m).
    pub k_z: f64,
    /// Quadratic coefficient of one air spring's force `a` (N/m^2).
    pub a: f64,
    /// Vertical damping of one secondary damper `c_z` (N s/m).
    pub c_z: f64,
    /// Lateral stiffness of one air spring `k_y` (N/m).
    pub k_y: f64,
    /// Lateral damping of one lateral element `c_y` (N s/m).
    pub c_y: f64,
    /// Anti-roll bar stiffness `K` (N m/rad; it acts as `2K`).
    pub k_arb: f64,
    /// Gravitational acceleration `g` (m/s^2).
    pub g: f64,
}

#[allow(deprecated)]
impl CarBodyParams {
    /// Checks that every parameter is finite, `m_c`, `j_cx`, `k_z` are
    /// positive and `c_z`, `c_y`, `k_y` are not negative.
    ///
    /// # Errors
    /// [`AnalysisError::InvalidSetting`] naming the first offending
    /// parameter.
    pub fn validate(&self) -> Result<(), AnalysisError> {
        super::check_values(
            &[
                ("m_c", self.m_c),
                ("j_cx", self.j_cx),
                ("h", self.h),
                ("b", self.b),
                ("k_z", self.k_z),
                ("a", self.a),
                ("c_z", self.c_z),
                ("k_y", self.k_y),
                ("c_y", self.c_y),
                ("k_arb", self.k_arb),
                ("g", self.g),
            ],
            &[("m_c", self.m_c), ("j_cx", self.j_cx), ("k_z", self.k_z)],
            &[("c_z", self.c_z), ("k_y", self.k_y), ("c_y", self.c_y)],
        )?;
        Ok(())
    }

    /// Roll stiffness of Eq. 13 about the centre of gravity,
    /// `4 k_z b^2 + 4 k_y h^2 - M_c g h + 2K` (N m/rad).
    fn roll_stiffness(&self) -> f64 {
        4.0 * self.k_z * self.b * self.b + 4.0 * self.k_y * self.h * self.h
            - self.m_c * self.g * self.h
            + 2.0 * self.k_arb
    }

    /// The undamped sway mode of the given kind of the lateral-roll block
    /// of Eq. 13 in closed form: the roots `w^2` of
    /// `det(K_L - w^2 M_L) = 0` and `rho = y / theta = 4 k_y h / (4 k_y - M_c w^2)`.
    ///
    /// The same mode as [`super::modal_analysis`] finds for a model of
    /// Eq. 13 (the bounce is uncoupled in the linearization).
    ///
    /// # Errors
    /// [`AnalysisError::InvalidSetting`] for invalid parameters, or when
    /// lateral and roll are uncoupled (`k_y h = 0`) or the lateral-roll
    /// block is not positive definite (a statically unstable sway).
    pub fn sway_shape(&self, kind: SwayKind) -> Result<SwayShape, AnalysisError> {
        self.validate()?;
        let kyy = 4.0 * self.k_y;
        let kyt = -4.0 * self.k_y * self.h;
        let ktt = self.roll_stiffness();
        if kyt == 0.0 {
            return Err(AnalysisError::InvalidSetting {
                name: "k_y",
                value: self.k_y,
                reason: "lateral and roll are uncoupled (k_y h = 0): no sway mode",
            });
        }
        // m j l^2 - (kyy j + ktt m) l + (kyy ktt - kyt^2) = 0.
        let (m, j) = (self.m_c, self.j_cx);
        let p = kyy * j + ktt * m;
        let q = kyy * ktt - kyt * kyt;
        if !(q > 0.0 && p > 0.0) {
            return Err(AnalysisError::InvalidSetting {
                name: "k_arb",
                value: self.k_arb,
                reason: "the lateral-roll stiffness is not positive definite",
            });
        }
        let disc = (p * p - 4.0 * m * j * q).max(0.0).sqrt();
        // Stable root formulas: the large root first, the small one from
        // the product of the roots.
        let large = (p + disc) / (2.0 * m * j);
        let small = q / (m * j * large);
        let rho = [small, large].map(|w2| -kyt / (kyy - m * w2));
        let wanted = rho
            .into_iter()
            .find(|r| match kind {
                SwayKind::LowerCentre => *r > 0.0,
                SwayKind::UpperCentre => *r < 0.0,
            })
            .ok_or(AnalysisError::InvalidSetting {
                name: "h",
                value: self.h,
                reason: "no sway mode of the requested kind",
            })?;
        SwayShape::from_rho(wanted)
    }
}

/// A chosen sway mode: its kind and sway radius `rho = y / theta`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SwayShape {
    /// Lower-centre (`rho > 0`) or upper-centre (`rho < 0`) sway.
    pub kind: SwayKind,
    /// `rho = y / theta` of the undamped mode shape (m/rad).
    pub rho_m: f64,
}

impl SwayShape {
    /// The sway mode with radius `rho` (m/rad); its kind from the sign.
    ///
    /// # Errors
    /// [`AnalysisError::InvalidSetting`] for a zero or non-finite `rho`.
    pub fn from_rho(rho_m: f64) -> Result<Self, AnalysisError> {
        if !(rho_m.is_finite() && rho_m != 0.0) {
            return Err(AnalysisError::InvalidSetting {
                name: "rho",
                value: rho_m,
                reason: "the sway radius must be finite and non-zero",
            });
        }
        let kind = if rho_m > 0.0 {
            SwayKind::LowerCentre
        } else {
            SwayKind::UpperCentre
        };
        Ok(Self { kind, rho_m })
    }
}

impl SwayShape {
    /// Checks that `rho_m` is finite, non-zero and has the sign of `kind`
    /// (lower-centre: `rho > 0`, upper-centre: `rho < 0`).
    ///
    /// # Errors
    /// [`AnalysisError::InvalidSetting`] naming `rho`.
    pub fn check(&self) -> Result<(), AnalysisError> {
        let checked = Self::from_rho(self.rho_m)?;
        if checked.kind != self.kind {
            return Err(AnalysisError::InvalidSetting {
                name: "rho",
                value: self.rho_m,
                reason: "the sign of the sway radius does not match the sway kind \
                         (lower-centre: rho > 0, upper-centre: rho < 0)",
            });
        }
        Ok(())
    }
}

impl From<&Sway> for SwayShape {
    fn from(s: &Sway) -> Self {
        Self {
            kind: s.kind,
            rho_m: s.rho_m,
        }
    }
}

/// How the equations of motion were reduced to the one-mode Eq. 16 (a
/// description the coefficients carry; the car body's two readings are
/// in the facade, `carbody::sway::CarBodyParams::mms_coefficients`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
#[non_exhaustive]
pub enum Projection {
    /// The exact projection on the sway mode (for the car body: lever
    /// `(rho - h)`, modal inertia `J_cx + M_c rho^2`); that of
    /// [`MmsCoefficients::from_modal_pair`] (module docs).
    #[default]
    Exact,
    /// The paper's Eqs. 14/15 as printed: lever `(R1 + h)` for the
    /// lower-centre sway, `(R2 - h)` for the upper-centre sway, modal
    /// inertia `J_cx + M_c R^2`, `R = |rho|`.
    Literal,
}

/// Which detuning enters the coupled branch (Eqs. 35-37).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
#[non_exhaustive]
pub enum Detuning {
    /// `S = sigma1 + sigma2`, consistent with Eq. 31.
    #[default]
    Consistent,
    /// `S = sigma1 - sigma2` as printed.
    Literal,
}

/// The two equations of a mode pair projected on the coordinates of
/// Eq. 16, before their modal masses are divided out: the driver
/// coordinate `z` (the bounce, m) and the sway coordinate `theta` (rad),
///
/// ```text
/// m_a z''     + c_a z'     + k_a z     + n_aa z^2 + n_ab theta^2 = m_a F cos(w t)
/// m_b theta'' + c_b theta' + k_b theta + n_ba z theta            = 0
/// ```
///
/// Each row in its own force units (N and N m for a car body: `m_a` in
/// kg, `m_b` in kg m^2). The forcing `F = A0 w^2` is the inertial force
/// per unit mass of a base moving as `A0 cos(w t)` under a driver
/// coordinate measured from it (Eq. 13's `z = z_c - z0`), so that the
/// thresholds of [`mms_threshold`] are base amplitudes `A0` (m).
/// [`MmsCoefficients::from_pair`] divides each row by its mass.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PairEquations {
    /// `m_a`, the driver's modal mass in `z`.
    pub driver_mass: f64,
    /// `c_a`, the driver's modal damping.
    pub driver_damping: f64,
    /// `k_a`, the driver's modal stiffness.
    pub driver_stiffness: f64,
    /// `n_aa`, the coefficient of `z^2` in the driver's row.
    pub driver_quadratic: f64,
    /// `n_ab`, the coefficient of `theta^2` in the driver's row.
    pub driver_sway_quadratic: f64,
    /// `m_b`, the sway's modal inertia in `theta` (the mode scaled to a
    /// unit roll: `J_cx + M_c rho^2` for a car body).
    pub sway_mass: f64,
    /// `c_b`, the sway's modal damping.
    pub sway_damping: f64,
    /// `k_b`, the sway's modal stiffness.
    pub sway_stiffness: f64,
    /// `n_ba`, the coefficient of `z theta` in the sway's row: the
    /// parametric modulation of the sway by the driver.
    pub sway_coupling: f64,
}

/// The coefficients of Eq. 16, physical units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MmsCoefficients {
    /// The projection used.
    pub projection: Projection,
    /// The sway mode projected on.
    pub sway: SwayShape,
    /// Lever of the lateral suspension in the projection (m): for the car
    /// body `rho - h` (exact), `R1 + h` or `R2 - h` (literal); NaN from
    /// [`MmsCoefficients::from_modal_pair`].
    pub lever_m: f64,
    /// Modal roll inertia `J_cx + M_c rho^2` (kg m^2).
    pub modal_inertia: f64,
    /// Bounce damping `mu1 = 4 c_z / M_c` (1/s).
    pub mu1: f64,
    /// Bounce natural frequency squared `w1^2 = 4 k_z / M_c` (rad^2/s^2).
    pub omega1_sq: f64,
    /// `alpha1 = 4 a / M_c` (1/(m s^2)); it does not enter the
    /// first-order results.
    pub alpha1: f64,
    /// `alpha2 = 4 a b^2 / M_c` (m/(s^2 rad^2)).
    pub alpha2: f64,
    /// Sway damping `mu2` (1/s).
    pub mu2: f64,
    /// Sway natural frequency squared `w2^2` (rad^2/s^2).
    pub omega2_sq: f64,
    /// `alpha3 = 8 a b^2 / (J_cx + M_c rho^2)` (1/(m s^2)).
    pub alpha3: f64,
}

impl MmsCoefficients {
    /// The coefficients of Eq. 16 from the two projected equations of a
    /// mode pair ([`PairEquations`]): each row divided by its mass,
    ///
    /// ```text
    /// mu1 = c_a / m_a,  w1^2 = k_a / m_a,  alpha1 = n_aa / m_a,  alpha2 = n_ab / m_a
    /// mu2 = c_b / m_b,  w2^2 = k_b / m_b,  alpha3 = n_ba / m_b,  modal inertia m_b
    /// ```
    ///
    /// `sway` is the mode projected on, `projection` how the equations were
    /// obtained and `lever_m` the lever of the lateral suspension in that
    /// projection (m); neither enters the theory, they describe it.
    ///
    /// # Errors
    /// [`AnalysisError::InvalidSetting`] for a value that is not finite, a
    /// mass or stiffness that is not positive, a negative damping, or a
    /// sway radius that is zero, not finite or of the wrong sign for its
    /// kind.
    pub fn from_pair(
        equations: &PairEquations,
        sway: SwayShape,
        projection: Projection,
        lever_m: f64,
    ) -> Result<Self, AnalysisError> {
        let e = equations;
        super::check_values(
            &[
                ("driver_mass", e.driver_mass),
                ("driver_damping", e.driver_damping),
                ("driver_stiffness", e.driver_stiffness),
                ("driver_quadratic", e.driver_quadratic),
                ("driver_sway_quadratic", e.driver_sway_quadratic),
                ("sway_mass", e.sway_mass),
                ("sway_damping", e.sway_damping),
                ("sway_stiffness", e.sway_stiffness),
                ("sway_coupling", e.sway_coupling),
            ],
            &[
                ("driver_mass", e.driver_mass),
                ("driver_stiffness", e.driver_stiffness),
                ("sway_mass", e.sway_mass),
                ("sway_stiffness", e.sway_stiffness),
            ],
            &[
                ("driver_damping", e.driver_damping),
                ("sway_damping", e.sway_damping),
            ],
        )?;
        sway.check()?;
        Ok(Self {
            projection,
            sway,
            lever_m,
            modal_inertia: e.sway_mass,
            mu1: e.driver_damping / e.driver_mass,
            omega1_sq: e.driver_stiffness / e.driver_mass,
            alpha1: e.driver_quadratic / e.driver_mass,
            alpha2: e.driver_sway_quadratic / e.driver_mass,
            mu2: e.sway_damping / e.sway_mass,
            omega2_sq: e.sway_stiffness / e.sway_mass,
            alpha3: e.sway_coupling / e.sway_mass,
        })
    }

    /// The coefficients of Eq. 16 of the mode pair (driver `driver`,
    /// sway `sway`, indices into [`ModalQuadratics::modes`]) of any model:
    /// the exact one-mode projection of the module docs, from the
    /// mass-normalized modes (module docs, "The exact projection from the
    /// modes"). `roles` names the DOFs of Eq. 16's `z` (bounce) and
    /// `theta` (roll), and the lateral one of the sway radius.
    ///
    /// The result's `projection` is [`Projection::Exact`]; its `lever_m`
    /// is NaN (the lever belongs to a car body's suspension layout, which
    /// the modes do not give).
    ///
    /// # Errors
    /// [`AnalysisError::InvalidSetting`] for a mode index out of range,
    /// roles without bounce, lateral and roll, a driver without bounce or
    /// a sway without roll, and the errors of [`Self::from_pair`]'s checks
    /// (a mode that does not oscillate, a sway radius of zero).
    pub fn from_modal_pair<const NQ: usize, const NX: usize, const NU: usize>(
        quadratics: &ModalQuadratics<NQ, NX, NU>,
        driver: usize,
        sway: usize,
        roles: &Roles,
    ) -> Result<Self, AnalysisError> {
        let k = quadratics.pair_coefficients(driver, sway)?;
        let (Some(iz), Some((iy, it))) = (roles.bounce, roles.sway_pair()) else {
            return Err(AnalysisError::InvalidSetting {
                name: "roles",
                value: f64::NAN,
                reason: "the projection needs the bounce, lateral and roll roles",
            });
        };
        let (a, b) = (&quadratics.modes[driver], &quadratics.modes[sway]);
        let component = |m: &super::ResonanceMode, i: usize| {
            m.mass_normalized_shape.get(i).copied().unwrap_or(f64::NAN)
        };
        let s_a = component(a, iz);
        let s_b = component(b, it);
        if !(s_a.is_finite() && s_a != 0.0) {
            return Err(AnalysisError::InvalidSetting {
                name: "driver",
                value: s_a,
                reason: "the driver mode has no bounce component",
            });
        }
        if !(s_b.is_finite() && s_b != 0.0) {
            return Err(AnalysisError::InvalidSetting {
                name: "sway",
                value: s_b,
                reason: "the sway mode has no roll component",
            });
        }
        let shape = SwayShape::from_rho(component(b, iy) / s_b)?;
        // z = s_a eta_a, theta = s_b eta_b (module docs).
        let c = Self {
            projection: Projection::Exact,
            sway: shape,
            lever_m: f64::NAN,
            modal_inertia: 1.0 / (s_b * s_b),
            mu1: a.modal_damping,
            omega1_sq: a.omega * a.omega,
            alpha1: k.alpha1 / s_a,
            alpha2: k.alpha2 * s_a / (s_b * s_b),
            mu2: b.modal_damping,
            omega2_sq: b.omega * b.omega,
            alpha3: k.alpha3 / s_a,
        };
        for (name, value) in [("omega1_sq", c.omega1_sq), ("omega2_sq", c.omega2_sq)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(AnalysisError::InvalidSetting {
                    name,
                    value,
                    reason: "the mode does not oscillate",
                });
            }
        }
        Ok(c)
    }

    /// The coefficients of Eq. 16 for `params` and the sway mode `sway`
    /// (module docs for the two projections): the car body's
    /// [`PairEquations`] through [`Self::from_pair`].
    ///
    /// # Errors
    /// [`AnalysisError::InvalidSetting`] for invalid parameters, a sway
    /// radius that is zero, not finite or of the wrong sign for its kind,
    /// or a projected sway stiffness that is not positive.
    #[deprecated(
        since = "0.1.0",
        note = "model-core holds no car-body parameters: use \
                `carbody::sway::CarBodyParams::mms_coefficients`, or the model-free \
                `MmsCoefficients::from_pair` / `MmsCoefficients::from_modal_pair`"
    )]
    #[allow(deprecated)]
    pub fn new(
        params: &CarBodyParams,
        sway: SwayShape,
        projection: Projection,
    ) -> Result<Self, AnalysisError> {
        params.validate()?;
        sway.check()?;
        let p = params;
        let rho = sway.rho_m;
        let (lever, radius) = match projection {
            Projection::Exact => (rho - p.h, rho),
            Projection::Literal => {
                let r = rho.abs();
                match sway.kind {
                    SwayKind::LowerCentre => (r + p.h, r),
                    SwayKind::UpperCentre => (r - p.h, r),
                }
            }
        };
        let inertia = p.j_cx + p.m_c * radius * radius;
        let b2 = p.b * p.b;
        let stiffness =
            4.0 * p.k_z * b2 + 4.0 * p.k_y * lever * lever - p.m_c * p.g * p.h + 2.0 * p.k_arb;
        if stiffness.is_nan() || stiffness <= 0.0 {
            return Err(AnalysisError::InvalidSetting {
                name: "k_arb",
                value: p.k_arb,
                reason: "the projected sway stiffness is not positive",
            });
        }
        let equations = PairEquations {
            driver_mass: p.m_c,
            driver_damping: 4.0 * p.c_z,
            driver_stiffness: 4.0 * p.k_z,
            driver_quadratic: 4.0 * p.a,
            driver_sway_quadratic: 4.0 * p.a * b2,
            sway_mass: inertia,
            sway_damping: 4.0 * p.c_z * b2 + 4.0 * p.c_y * lever * lever,
            sway_stiffness: stiffness,
            sway_coupling: 8.0 * p.a * b2,
        };
        Self::from_pair(&equations, sway, projection, lever)
    }

    /// Bounce natural frequency `w1` (rad/s).
    pub fn omega1(&self) -> f64 {
        self.omega1_sq.sqrt()
    }

    /// Sway natural frequency `w2` (rad/s).
    pub fn omega2(&self) -> f64 {
        self.omega2_sq.sqrt()
    }

    /// The internal detuning `sigma2 = w1 - 2 w2` of Eq. 31 (rad/s).
    pub fn internal_detuning(&self) -> f64 {
        self.omega1() - 2.0 * self.omega2()
    }

    /// The forcing amplitude of Eq. 16, `F = A0 w^2` (m/s^2), for the base
    /// amplitude `a0` (m) at `omega` (rad/s).
    pub fn forcing(a0: f64, omega: f64) -> f64 {
        a0 * omega * omega
    }

    /// The lateral amplitude `|rho| a2` (m) of a roll amplitude `a2` (rad).
    pub fn lateral_amplitude(&self, a2: f64) -> f64 {
        self.sway.rho_m.abs() * a2
    }

    /// The detuning sum `S` (rad/s) that enters the coupled branch at
    /// excitation frequency `omega` (rad/s).
    pub fn detuning_sum(&self, omega: f64, detuning: Detuning) -> f64 {
        let sigma1 = omega - self.omega1();
        let sigma2 = self.internal_detuning();
        match detuning {
            Detuning::Consistent => sigma1 + sigma2,
            Detuning::Literal => sigma1 - sigma2,
        }
    }

    /// `(P1, P2)` of Eqs. 36-37 (rad^2), physical units; `None` without
    /// coupling (`a = 0`).
    fn p1_p2(&self, sigma1: f64, s: f64) -> Option<(f64, f64)> {
        let denominator = self.alpha2 * self.alpha3;
        if denominator == 0.0 {
            return None;
        }
        let scale = 4.0 * self.omega1() * self.omega2() / denominator;
        Some((
            scale * (self.mu1 * self.mu2 - 2.0 * sigma1 * s),
            scale * (self.mu1 * s + 2.0 * sigma1 * self.mu2),
        ))
    }
}

/// The first-order slow flow (modulation equations, Eqs. 32-33) in
/// Cartesian form (module docs), physical units.
///
/// State `s = (u1, v1, u2, v2)`: `z = u1 cos(w t) + v1 sin(w t)` (m),
/// `theta = u2 cos(w t / 2) + v2 sin(w t / 2)` (rad); `s'` in m/s and
/// rad/s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SlowFlow {
    /// `w1` (rad/s).
    pub omega1: f64,
    /// `w2` (rad/s).
    pub omega2: f64,
    /// `mu1` (1/s).
    pub mu1: f64,
    /// `mu2` (1/s).
    pub mu2: f64,
    /// `alpha2` of Eq. 16.
    pub alpha2: f64,
    /// `alpha3` of Eq. 16.
    pub alpha3: f64,
    /// `sigma1 = w - w1` (rad/s).
    pub sigma1: f64,
    /// `S`, the detuning of the half-frequency roll times 2 (rad/s).
    pub detuning_sum: f64,
    /// `F = A0 w^2` (m/s^2).
    pub forcing: f64,
}

impl SlowFlow {
    /// The slow flow of `coefficients` at excitation frequency `omega`
    /// (rad/s) and forcing `F` (m/s^2). With [`Detuning::Literal`] it is
    /// the flow whose fixed points are the printed formulas (`sigma2`
    /// with the opposite sign).
    pub fn new(
        coefficients: &MmsCoefficients,
        omega: f64,
        forcing: f64,
        detuning: Detuning,
    ) -> Self {
        Self {
            omega1: coefficients.omega1(),
            omega2: coefficients.omega2(),
            mu1: coefficients.mu1,
            mu2: coefficients.mu2,
            alpha2: coefficients.alpha2,
            alpha3: coefficients.alpha3,
            sigma1: omega - coefficients.omega1(),
            detuning_sum: coefficients.detuning_sum(omega, detuning),
            forcing,
        }
    }

    /// `s'` at `s = (u1, v1, u2, v2)`.
    pub fn rhs(&self, s: &Vector4<f64>) -> Vector4<f64> {
        let (u1, v1, u2, v2) = (s[0], s[1], s[2], s[3]);
        let c1 = self.alpha2 / (4.0 * self.omega1);
        let c2 = self.alpha3 / (4.0 * self.omega2);
        let half_s = 0.5 * self.detuning_sum;
        Vector4::new(
            -0.5 * self.mu1 * u1 - self.sigma1 * v1 + 2.0 * c1 * u2 * v2,
            self.sigma1 * u1 - 0.5 * self.mu1 * v1 - c1 * (u2 * u2 - v2 * v2)
                + self.forcing / (2.0 * self.omega1),
            -0.5 * self.mu2 * u2 - half_s * v2 + c2 * (v1 * u2 - u1 * v2),
            half_s * u2 - 0.5 * self.mu2 * v2 - c2 * (u1 * u2 + v1 * v2),
        )
    }

    /// `d s' / d s` at `s` (1/s).
    pub fn jacobian(&self, s: &Vector4<f64>) -> Matrix4<f64> {
        let (u1, v1, u2, v2) = (s[0], s[1], s[2], s[3]);
        let c1 = self.alpha2 / (4.0 * self.omega1);
        let c2 = self.alpha3 / (4.0 * self.omega2);
        let (hm1, hm2) = (0.5 * self.mu1, 0.5 * self.mu2);
        let half_s = 0.5 * self.detuning_sum;
        Matrix4::new(
            -hm1,
            -self.sigma1,
            2.0 * c1 * v2,
            2.0 * c1 * u2,
            self.sigma1,
            -hm1,
            -2.0 * c1 * u2,
            2.0 * c1 * v2,
            -c2 * v2,
            c2 * u2,
            -hm2 + c2 * v1,
            -half_s - c2 * u1,
            -c2 * u2,
            -c2 * v2,
            half_s - c2 * u1,
            -hm2 - c2 * v1,
        )
    }
}

/// Which steady-state solution.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[non_exhaustive]
pub enum SwayBranch {
    /// Unexcited sway, `a2 = 0` (Eqs. 29-30).
    SingleMode,
    /// Coupled, `a2^2 = -P1 + sqrt((2F / alpha2)^2 - P2^2)` (Eq. 35, `+`).
    CoupledPlus,
    /// Coupled, `a2^2 = -P1 - sqrt((2F / alpha2)^2 - P2^2)` (Eq. 35, `-`).
    CoupledMinus,
}

/// Linear stability of a fixed point of the slow flow.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[non_exhaustive]
pub enum SlowFlowStability {
    /// Every eigenvalue has a negative real part.
    Stable,
    /// A real eigenvalue is positive (a saddle).
    UnstableReal,
    /// Only complex eigenvalues have positive real parts: the amplitudes
    /// oscillate (an amplitude-modulated response).
    UnstableComplex,
    /// The largest real part is zero (a bifurcation point).
    Marginal,
}

/// One steady-state solution of the first-order multiple-scales analysis.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MmsSteadyState {
    /// Which branch.
    pub branch: SwayBranch,
    /// Relative bounce amplitude `a1` of `z = z_c - z0` (m).
    pub a1: f64,
    /// Roll amplitude `a2` (rad).
    pub a2: f64,
    /// Lateral amplitude `|rho| a2` (m).
    pub lateral: f64,
    /// Phase `g1` (rad): `z = a1 cos(w t - g1)`.
    pub gamma1: f64,
    /// Phase `g2` (rad) of the coupled branches:
    /// `theta = a2 cos(w t / 2 - (g1 + g2) / 2)`; `None` when `a2 = 0`.
    pub gamma2: Option<f64>,
    /// The fixed point `(u1, v1, u2, v2)` of the [`SlowFlow`] (m, m, rad, rad).
    pub slow_state: [f64; 4],
    /// Eigenvalues of the slow-flow Jacobian, `[re, im]` (1/s).
    pub eigenvalues: Vec<[f64; 2]>,
    /// The largest real part of the eigenvalues (1/s).
    pub max_real_part: f64,
    /// Stability from the eigenvalues.
    pub stability: SlowFlowStability,
}

impl MmsSteadyState {
    /// True when the fixed point is asymptotically stable.
    pub fn is_stable(&self) -> bool {
        self.stability == SlowFlowStability::Stable
    }

    /// The first-order motion at time `t` (s) under excitation frequency
    /// `omega` (rad/s): `[z, z', theta, theta']` (m, m/s, rad, rad/s).
    pub fn motion_at(&self, omega: f64, t: f64) -> [f64; 4] {
        let [u1, v1, u2, v2] = self.slow_state;
        let (s1, c1) = (omega * t).sin_cos();
        let half = 0.5 * omega;
        let (s2, c2) = (half * t).sin_cos();
        [
            u1 * c1 + v1 * s1,
            omega * (-u1 * s1 + v1 * c1),
            u2 * c2 + v2 * s2,
            half * (-u2 * s2 + v2 * c2),
        ]
    }
}

/// How many coupled solutions exist (module docs, "Existence").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[non_exhaustive]
pub enum CoupledExistence {
    /// None: only the single-mode branch.
    None,
    /// One coupled solution (`+`) besides the single-mode branch.
    One,
    /// Two coupled solutions (`+` and `-`), three in all.
    Two,
}

/// All first-order steady states at one excitation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MmsSteadyStates {
    /// Excitation frequency `w` (rad/s).
    pub omega: f64,
    /// Base amplitude `A0` (m).
    pub a0: f64,
    /// Forcing `F = A0 w^2` (m/s^2).
    pub forcing: f64,
    /// `sigma1 = w - w1` (rad/s).
    pub sigma1: f64,
    /// `sigma2 = w1 - 2 w2` (rad/s).
    pub sigma2: f64,
    /// The detuning `S` used (rad/s): `sigma1 + sigma2` or the literal
    /// `sigma1 - sigma2`.
    pub detuning_sum: f64,
    /// The detuning reading.
    pub detuning: Detuning,
    /// `P1` of Eq. 36 (rad^2); `None` without coupling (`a = 0`).
    pub p1: Option<f64>,
    /// `P2` of Eq. 37 (rad^2); `None` without coupling.
    pub p2: Option<f64>,
    /// How many coupled solutions exist.
    pub existence: CoupledExistence,
    /// The single-mode branch (always exists).
    pub single: MmsSteadyState,
    /// The coupled solutions, `+` first.
    pub coupled: Vec<MmsSteadyState>,
}

impl MmsSteadyStates {
    /// Every solution, single-mode first.
    pub fn all(&self) -> impl Iterator<Item = &MmsSteadyState> {
        std::iter::once(&self.single).chain(self.coupled.iter())
    }

    /// The stable solutions.
    pub fn stable(&self) -> impl Iterator<Item = &MmsSteadyState> {
        self.all().filter(|s| s.is_stable())
    }
}

fn check_excitation(omega: f64, a0: f64) -> Result<(), AnalysisError> {
    if !(omega.is_finite() && omega > 0.0) {
        return Err(AnalysisError::InvalidSetting {
            name: "omega",
            value: omega,
            reason: "must be finite and positive (rad/s)",
        });
    }
    if !(a0.is_finite() && a0 >= 0.0) {
        return Err(AnalysisError::InvalidSetting {
            name: "a0",
            value: a0,
            reason: "must be finite and non-negative (m)",
        });
    }
    Ok(())
}

/// Branch amplitudes evaluated the paper's way, in the scaled variables
/// of Eqs. 19-31 with small parameter `eps`, and scaled back to physical
/// units: `(single a1, coupled a1, [a2 for + and -])`, each `a2` only
/// where `a2^2 > 0`.
struct Amplitudes {
    single_a1: f64,
    coupled_a1: f64,
    a2: [Option<f64>; 2],
}

fn amplitudes_scaled(
    c: &MmsCoefficients,
    sigma1: f64,
    s: f64,
    forcing: f64,
    eps: f64,
) -> Amplitudes {
    let (w1, w2) = (c.omega1(), c.omega2());
    let f = forcing / (eps * eps);
    let (mu1, mu2) = (c.mu1 / eps, c.mu2 / eps);
    let (s1, ss) = (sigma1 / eps, s / eps);
    let single_a1 = eps * f / (w1 * (4.0 * s1 * s1 + mu1 * mu1).sqrt());
    let mut out = Amplitudes {
        single_a1,
        coupled_a1: f64::NAN,
        a2: [None, None],
    };
    if c.alpha2 * c.alpha3 == 0.0 {
        return out;
    }
    out.coupled_a1 = eps * 2.0 * w2 / c.alpha3.abs() * (mu2 * mu2 + ss * ss).sqrt();
    let scale = 4.0 * w1 * w2 / (c.alpha2 * c.alpha3);
    let p1 = scale * (mu1 * mu2 - 2.0 * s1 * ss);
    let p2 = scale * (mu1 * ss + 2.0 * s1 * mu2);
    let g = 2.0 * f / c.alpha2;
    let disc = g * g - p2 * p2;
    if disc >= 0.0 {
        let root = disc.sqrt();
        for (k, sign) in [1.0, -1.0].into_iter().enumerate() {
            let a2_sq = -p1 + sign * root;
            if a2_sq > 0.0 {
                out.a2[k] = Some(eps * a2_sq.sqrt());
            }
        }
    }
    out
}

fn classify(eigenvalues: &[[f64; 2]]) -> (f64, SlowFlowStability) {
    let max_re = eigenvalues
        .iter()
        .map(|l| l[0])
        .fold(f64::NEG_INFINITY, f64::max);
    let stability = if max_re < 0.0 {
        SlowFlowStability::Stable
    } else if max_re == 0.0 {
        SlowFlowStability::Marginal
    } else if eigenvalues.iter().any(|l| l[0] > 0.0 && l[1] == 0.0) {
        SlowFlowStability::UnstableReal
    } else {
        SlowFlowStability::UnstableComplex
    };
    (max_re, stability)
}

fn fixed_point(
    flow: &SlowFlow,
    branch: SwayBranch,
    a1: f64,
    a2: f64,
    gamma1: f64,
    gamma2: Option<f64>,
    lateral: f64,
) -> Result<MmsSteadyState, AnalysisError> {
    let half = 0.5 * (gamma1 + gamma2.unwrap_or(0.0));
    let slow = Vector4::new(
        a1 * gamma1.cos(),
        a1 * gamma1.sin(),
        a2 * half.cos(),
        a2 * half.sin(),
    );
    let j = flow.jacobian(&slow);
    let eigen = dense_eigenvalues(
        &DMatrix::from_column_slice(4, 4, j.as_slice()),
        "slow-flow jacobian",
    )?;
    let mut eigenvalues: Vec<[f64; 2]> = eigen.iter().map(|l| [l.re, l.im]).collect();
    eigenvalues.sort_by(|p, q| q[0].total_cmp(&p[0]).then(q[1].total_cmp(&p[1])));
    let (max_real_part, stability) = classify(&eigenvalues);
    Ok(MmsSteadyState {
        branch,
        a1,
        a2,
        lateral,
        gamma1,
        gamma2,
        slow_state: [slow[0], slow[1], slow[2], slow[3]],
        eigenvalues,
        max_real_part,
        stability,
    })
}

fn steady_states_with_eps(
    c: &MmsCoefficients,
    omega: f64,
    a0: f64,
    detuning: Detuning,
    eps: f64,
) -> Result<MmsSteadyStates, AnalysisError> {
    check_excitation(omega, a0)?;
    let forcing = MmsCoefficients::forcing(a0, omega);
    let sigma1 = omega - c.omega1();
    let sigma2 = c.internal_detuning();
    let s = c.detuning_sum(omega, detuning);
    let flow = SlowFlow::new(c, omega, forcing, detuning);
    let amps = amplitudes_scaled(c, sigma1, s, forcing, eps);
    let w1 = c.omega1();

    let gamma1 = c.mu1.atan2(-2.0 * sigma1);
    let single = fixed_point(
        &flow,
        SwayBranch::SingleMode,
        amps.single_a1,
        0.0,
        gamma1,
        None,
        0.0,
    )?;

    let mut coupled = Vec::with_capacity(2);
    let a1 = amps.coupled_a1;
    for (branch, a2) in [SwayBranch::CoupledPlus, SwayBranch::CoupledMinus]
        .into_iter()
        .zip(amps.a2)
    {
        let Some(a2) = a2 else { continue };
        // sin g2 = -2 mu2 w2 / (alpha3 a1), cos g2 = 2 w2 S / (alpha3 a1),
        // with alpha3 a1 = sgn(alpha3) 2 w2 sqrt(mu2^2 + S^2).
        let sgn = c.alpha3.signum();
        let gamma2 = (-sgn * c.mu2).atan2(sgn * s);
        let x = 0.5 * c.alpha2 * a2 * a2;
        let f_sin = c.mu1 * w1 * a1 - x * gamma2.sin();
        let f_cos = x * gamma2.cos() - 2.0 * w1 * a1 * sigma1;
        let gamma1 = f_sin.atan2(f_cos);
        coupled.push(fixed_point(
            &flow,
            branch,
            a1,
            a2,
            gamma1,
            Some(gamma2),
            c.lateral_amplitude(a2),
        )?);
    }
    let existence = match coupled.len() {
        0 => CoupledExistence::None,
        1 => CoupledExistence::One,
        _ => CoupledExistence::Two,
    };
    let pp = c.p1_p2(sigma1, s);
    Ok(MmsSteadyStates {
        omega,
        a0,
        forcing,
        sigma1,
        sigma2,
        detuning_sum: s,
        detuning,
        p1: pp.map(|p| p.0),
        p2: pp.map(|p| p.1),
        existence,
        single,
        coupled,
    })
}

/// Every first-order steady state (single-mode and coupled branches) at
/// excitation frequency `omega` (rad/s) and base amplitude `a0` (m), with
/// its stability (module docs for the formulas and conditions).
///
/// # Errors
/// [`AnalysisError::InvalidSetting`] for a non-positive or non-finite
/// `omega`, or a negative or non-finite `a0`;
/// [`AnalysisError::EigenNotConverged`] or [`AnalysisError::NonFinite`]
/// when the eigenvalues of a slow-flow Jacobian cannot be computed.
pub fn mms_steady_states(
    coefficients: &MmsCoefficients,
    omega: f64,
    a0: f64,
    detuning: Detuning,
) -> Result<MmsSteadyStates, AnalysisError> {
    steady_states_with_eps(coefficients, omega, a0, detuning, PAPER_EPS)
}

/// The saddle-node (fold) of a subcritical onset.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SwayFold {
    /// `F_sn = |alpha2 P2| / 2` (m/s^2): the lowest forcing with a coupled
    /// solution.
    pub forcing: f64,
    /// `A0 = F_sn / w^2` (m).
    pub a0: f64,
}

/// The onset of the sway at one excitation frequency (Eq. 39 generalized).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SwayThreshold {
    /// Excitation frequency `w` (rad/s).
    pub omega: f64,
    /// The detuning `S` used (rad/s).
    pub detuning_sum: f64,
    /// `F_c = (2 w1 w2 / |alpha3|) sqrt(mu2^2 + S^2) sqrt(mu1^2 + 4 sigma1^2)`
    /// (m/s^2): the single-mode response loses stability above it.
    pub forcing: f64,
    /// `A0_c = F_c / w^2` (m).
    pub a0: f64,
    /// The coupled-branch relative bounce amplitude
    /// `(2 w2 / |alpha3|) sqrt(mu2^2 + S^2)` (m), independent of the
    /// forcing: the saturation.
    pub saturated_a1: f64,
    /// When `P1 < 0` the onset is subcritical and the coupled branches
    /// reach down to this fold (hysteresis); `None` when supercritical.
    pub fold: Option<SwayFold>,
}

/// The minimum forcing, and base amplitude, at which the sway is excited
/// at excitation frequency `omega` (rad/s), and the saturated bounce
/// amplitude; `None` without coupling (`a = 0`).
///
/// # Errors
/// [`AnalysisError::InvalidSetting`] for a non-positive or non-finite
/// `omega`.
pub fn mms_threshold(
    coefficients: &MmsCoefficients,
    omega: f64,
    detuning: Detuning,
) -> Result<Option<SwayThreshold>, AnalysisError> {
    check_excitation(omega, 0.0)?;
    let c = coefficients;
    let sigma1 = omega - c.omega1();
    let s = c.detuning_sum(omega, detuning);
    let Some((p1, p2)) = c.p1_p2(sigma1, s) else {
        return Ok(None);
    };
    let half_alpha2 = 0.5 * c.alpha2.abs();
    let forcing = half_alpha2 * p1.hypot(p2);
    let w2 = omega * omega;
    let fold = (p1 < 0.0).then(|| {
        let f = half_alpha2 * p2.abs();
        SwayFold {
            forcing: f,
            a0: f / w2,
        }
    });
    Ok(Some(SwayThreshold {
        omega,
        detuning_sum: s,
        forcing,
        a0: forcing / w2,
        saturated_a1: 2.0 * c.omega2() / c.alpha3.abs() * c.mu2.hypot(s),
        fold,
    }))
}

/// Steady states against the base amplitude (Fig. 6): one
/// [`MmsSteadyStates`] per `a0` (m) at `omega` (rad/s).
///
/// # Errors
/// Those of [`mms_steady_states`].
pub fn mms_amplitude_response(
    coefficients: &MmsCoefficients,
    omega: f64,
    a0: &[f64],
    detuning: Detuning,
) -> Result<Vec<MmsSteadyStates>, AnalysisError> {
    a0.iter()
        .map(|&a| mms_steady_states(coefficients, omega, a, detuning))
        .collect()
}

/// Steady states against the excitation frequency (Fig. 7): one
/// [`MmsSteadyStates`] per `omega` (rad/s) at base amplitude `a0` (m).
///
/// # Errors
/// Those of [`mms_steady_states`].
pub fn mms_frequency_response(
    coefficients: &MmsCoefficients,
    a0: f64,
    omega: &[f64],
    detuning: Detuning,
) -> Result<Vec<MmsSteadyStates>, AnalysisError> {
    omega
        .iter()
        .map(|&w| mms_steady_states(coefficients, w, a0, detuning))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ok<T>(r: Result<T, AnalysisError>) -> T {
        match r {
            Ok(v) => v,
            Err(e) => panic!("{e}"),
        }
    }

    /// A hand-written car body of Eq. 13: Table 2 with
    /// `a = 4.13e6 N/m^2`, `k_z` given (5.74e5 N/m is near the 2:1 tuning).
    /// Its lower-centre sway mode in closed form and Eq. 16 of the exact
    /// projection on it (lever `rho - h`, modal inertia `J + M rho^2`).
    fn body(k_z: f64, a: f64) -> (PairEquations, SwayShape, f64) {
        let (m, j, h, b, c_z, k_y, c_y, k_arb, g) = (
            56_000.0, 110_000.0, 0.6, 1.0, 10e3, 0.15e6, 200.0, 2e6, 9.81,
        );
        let kyy = 4.0 * k_y;
        let kyt = -4.0 * k_y * h;
        let ktt = 4.0 * k_z * b * b + 4.0 * k_y * h * h - m * g * h + 2.0 * k_arb;
        let (tr, det) = (kyy * j + ktt * m, kyy * ktt - kyt * kyt);
        let hi = (tr + (tr * tr - 4.0 * m * j * det).sqrt()) / (2.0 * m * j);
        let lo = det / (m * j * hi);
        let rho = [lo, hi]
            .map(|w2| -kyt / (kyy - m * w2))
            .into_iter()
            .find(|r| *r > 0.0)
            .unwrap_or(f64::NAN);
        let lever = rho - h;
        let eq = PairEquations {
            driver_mass: m,
            driver_damping: 4.0 * c_z,
            driver_stiffness: 4.0 * k_z,
            driver_quadratic: 4.0 * a,
            driver_sway_quadratic: 4.0 * a * b * b,
            sway_mass: j + m * rho * rho,
            sway_damping: 4.0 * c_y * lever * lever + 4.0 * c_z * b * b,
            sway_stiffness: 4.0 * k_y * lever * lever + 4.0 * k_z * b * b - m * g * h + 2.0 * k_arb,
            sway_coupling: 8.0 * a * b * b,
        };
        (eq, ok(SwayShape::from_rho(rho)), lever)
    }

    fn lower_with(k_z: f64, a: f64) -> MmsCoefficients {
        let (eq, shape, lever) = body(k_z, a);
        ok(MmsCoefficients::from_pair(
            &eq,
            shape,
            Projection::Exact,
            lever,
        ))
    }

    fn lower() -> MmsCoefficients {
        lower_with(5.74e5, 4.13e6)
    }

    #[test]
    fn from_pair_divides_each_row_by_its_mass() {
        let (eq, shape, lever) = body(5.74e5, 4.13e6);
        let c = lower();
        assert_eq!(c.mu1, eq.driver_damping / eq.driver_mass);
        assert_eq!(c.omega1_sq, eq.driver_stiffness / eq.driver_mass);
        assert_eq!(c.alpha1, eq.driver_quadratic / eq.driver_mass);
        assert_eq!(c.alpha2, eq.driver_sway_quadratic / eq.driver_mass);
        assert_eq!(c.mu2, eq.sway_damping / eq.sway_mass);
        assert_eq!(c.omega2_sq, eq.sway_stiffness / eq.sway_mass);
        assert_eq!(c.alpha3, eq.sway_coupling / eq.sway_mass);
        assert_eq!(c.modal_inertia, eq.sway_mass);
        assert_eq!((c.sway, c.lever_m), (shape, lever));
        // The exact projection's frequency is the eigenvalue of the
        // lateral-roll block: det(K_L - w^2 M_L) = 0.
        let (m, j, h, k_y) = (56_000.0, 110_000.0, 0.6, 0.15e6);
        let ktt = 4.0 * 5.74e5 + 4.0 * k_y * h * h - m * 9.81 * h + 4e6;
        let (kyy, kyt) = (4.0 * k_y, -4.0 * k_y * h);
        let w2 = c.omega2_sq;
        let det = (kyy - m * w2) * (ktt - j * w2) - kyt * kyt;
        assert!(det.abs() < 1e-9 * kyy * ktt, "{det}");
        // Bad equations and a sway radius of the wrong sign are errors.
        for bad in [
            PairEquations {
                driver_mass: 0.0,
                ..eq
            },
            PairEquations {
                sway_stiffness: -1.0,
                ..eq
            },
            PairEquations {
                sway_damping: -1.0,
                ..eq
            },
            PairEquations {
                sway_coupling: f64::NAN,
                ..eq
            },
        ] {
            assert!(MmsCoefficients::from_pair(&bad, shape, Projection::Exact, lever).is_err());
        }
        let wrong = SwayShape {
            kind: SwayKind::UpperCentre,
            rho_m: shape.rho_m,
        };
        assert!(MmsCoefficients::from_pair(&eq, wrong, Projection::Exact, lever).is_err());
    }

    /// The deprecated car-body constructor keeps working: its coefficients
    /// are the hand-written projection's, bit for bit.
    #[test]
    #[allow(deprecated)]
    fn the_deprecated_car_body_constructor_still_works() {
        let p = CarBodyParams {
            m_c: 56_000.0,
            j_cx: 110_000.0,
            h: 0.6,
            b: 1.0,
            k_z: 5.74e5,
            a: 4.13e6,
            c_z: 10e3,
            k_y: 0.15e6,
            c_y: 200.0,
            k_arb: 2e6,
            g: 9.81,
        };
        let shape = ok(p.sway_shape(SwayKind::LowerCentre));
        let c = ok(MmsCoefficients::new(&p, shape, Projection::Exact));
        let reference = lower();
        assert!((shape.rho_m - reference.sway.rho_m).abs() <= 1e-12 * shape.rho_m);
        let again = ok(MmsCoefficients::new(&p, reference.sway, Projection::Exact));
        assert_eq!(again, reference);
        assert!((c.omega2_sq - reference.omega2_sq).abs() <= 1e-12 * c.omega2_sq);
        let literal = ok(MmsCoefficients::new(&p, shape, Projection::Literal));
        assert_eq!(literal.lever_m, shape.rho_m + p.h);
        let mut bad = p;
        bad.m_c = 0.0;
        assert!(bad.sway_shape(SwayKind::LowerCentre).is_err());
        bad = p;
        bad.h = 0.0;
        assert!(bad.sway_shape(SwayKind::LowerCentre).is_err());
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let c = lower();
        let flow = SlowFlow::new(&c, 1.02 * c.omega1(), 0.3, Detuning::Consistent);
        let s = Vector4::new(0.01, -0.02, 0.03, 0.015);
        let j = flow.jacobian(&s);
        for k in 0..4 {
            let h = 1e-7;
            let mut sp = s;
            let mut sm = s;
            sp[k] += h;
            sm[k] -= h;
            let fd = (flow.rhs(&sp) - flow.rhs(&sm)) / (2.0 * h);
            for i in 0..4 {
                assert!(
                    (fd[i] - j[(i, k)]).abs() < 1e-7 * (1.0 + j[(i, k)].abs()),
                    "({i}, {k}): {} vs {}",
                    fd[i],
                    j[(i, k)]
                );
            }
        }
    }

    #[test]
    fn closed_form_fixed_points_zero_the_slow_flow() {
        let c = lower();
        for (dw, a0) in [(0.0, 0.008), (0.25, 0.006), (-0.3, 0.012), (0.1, 0.002)] {
            for detuning in [Detuning::Consistent, Detuning::Literal] {
                let omega = c.omega1() + dw;
                let st = ok(mms_steady_states(&c, omega, a0, detuning));
                let flow = SlowFlow::new(&c, omega, st.forcing, detuning);
                for s in st.all() {
                    let r = flow.rhs(&Vector4::from(s.slow_state));
                    let scale = st.forcing / c.omega1();
                    assert!(r.amax() < 1e-12 * scale, "{s:?}: {r}");
                }
            }
        }
    }

    #[test]
    fn eps_cancels() {
        let c = lower();
        let omega = c.omega1() + 0.2;
        let s = c.detuning_sum(omega, Detuning::Consistent);
        let sigma1 = omega - c.omega1();
        let reference = amplitudes_scaled(&c, sigma1, s, 0.4, 1.0);
        for eps in [0.1, 0.01, 0.5] {
            let a = amplitudes_scaled(&c, sigma1, s, 0.4, eps);
            let close = |x: f64, y: f64| (x - y).abs() <= 1e-13 * y.abs();
            assert!(close(a.single_a1, reference.single_a1));
            assert!(close(a.coupled_a1, reference.coupled_a1));
            for k in 0..2 {
                match (a.a2[k], reference.a2[k]) {
                    (Some(x), Some(y)) => assert!(close(x, y)),
                    (None, None) => {}
                    other => panic!("{other:?}"),
                }
            }
        }
    }

    /// Counts the fixed points of the slow flow by Newton from a grid of
    /// starts and compares them with the closed-form solutions: the
    /// existence conditions against numerical solutions.
    #[test]
    fn existence_conditions_match_newton_fixed_points() {
        let c = lower();
        // Every regime: below and above a supercritical onset (sigma1 = 0,
        // P1 > 0), and below the fold, between fold and threshold (three
        // solutions) and above a subcritical onset (sigma1 S large, P1 < 0).
        let mut cases = Vec::new();
        for dw in [0.0, 0.15, -0.15] {
            let Some(t) = ok(mms_threshold(&c, c.omega1() + dw, Detuning::Consistent)) else {
                panic!("no threshold");
            };
            let low = t.fold.map_or(0.5 * t.a0, |f| f.a0);
            cases.push((dw, 0.9 * low));
            cases.push((dw, 0.5 * (low + t.a0)));
            cases.push((dw, 1.5 * t.a0));
        }
        let mut seen = Vec::new();
        for (dw, a0) in cases {
            let omega = c.omega1() + dw;
            let st = ok(mms_steady_states(&c, omega, a0, Detuning::Consistent));
            let flow = SlowFlow::new(&c, omega, st.forcing, Detuning::Consistent);
            // Distinct fixed points with a2 >= 0 (theta -> -theta symmetry).
            let mut found: Vec<(f64, f64)> = Vec::new();
            let scale1 = 0.3;
            let scale2 = 0.3;
            for i in 0..9 {
                for k in 0..9 {
                    let r1 = scale1 * (i as f64 + 0.5) / 9.0;
                    let r2 = scale2 * (k as f64) / 8.0;
                    for (g1, g2) in [(0.3, 0.7), (2.0, -1.0), (-2.0, 2.5)] {
                        let mut s = Vector4::new(
                            r1 * f64::cos(g1),
                            r1 * f64::sin(g1),
                            r2 * f64::cos(g2),
                            r2 * f64::sin(g2),
                        );
                        let mut converged = false;
                        for _ in 0..100 {
                            let r = flow.rhs(&s);
                            if r.amax() < 1e-14 {
                                converged = true;
                                break;
                            }
                            let Some(step) = flow.jacobian(&s).lu().solve(&(-r)) else {
                                break;
                            };
                            s += step;
                            if !s.iter().all(|v| v.is_finite()) || s.amax() > 10.0 {
                                break;
                            }
                        }
                        if !converged {
                            continue;
                        }
                        let a1 = s[0].hypot(s[1]);
                        let a2 = s[2].hypot(s[3]);
                        if !found
                            .iter()
                            .any(|(b1, b2)| (b1 - a1).abs() < 1e-9 && (b2 - a2).abs() < 1e-9)
                        {
                            found.push((a1, a2));
                        }
                    }
                }
            }
            found.sort_by(|p, q| p.1.total_cmp(&q.1));
            let mut expected: Vec<(f64, f64)> = st.all().map(|s| (s.a1, s.a2)).collect();
            expected.sort_by(|p, q| p.1.total_cmp(&q.1));
            println!(
                "dw = {dw}, A0 = {a0}: P1 = {:?}, existence {:?}, newton {found:?}",
                st.p1, st.existence
            );
            seen.push(st.existence);
            assert_eq!(found.len(), expected.len(), "{found:?} vs {expected:?}");
            for (f, e) in found.iter().zip(&expected) {
                assert!((f.0 - e.0).abs() < 1e-9 && (f.1 - e.1).abs() < 1e-9);
            }
        }
        for e in [
            CoupledExistence::None,
            CoupledExistence::One,
            CoupledExistence::Two,
        ] {
            assert!(seen.contains(&e), "{e:?} not covered");
        }
    }

    #[test]
    fn single_mode_loses_stability_at_the_threshold() {
        let c = lower();
        for dw in [0.0, 0.2, -0.2] {
            let omega = c.omega1() + dw;
            let Some(t) = ok(mms_threshold(&c, omega, Detuning::Consistent)) else {
                panic!("no threshold");
            };
            let below = ok(mms_steady_states(
                &c,
                omega,
                0.999 * t.a0,
                Detuning::Consistent,
            ));
            let above = ok(mms_steady_states(
                &c,
                omega,
                1.001 * t.a0,
                Detuning::Consistent,
            ));
            assert!(below.single.is_stable(), "{below:?}");
            assert_eq!(above.single.stability, SlowFlowStability::UnstableReal);
            // The single-mode a1 equals the saturated a1 at the threshold.
            let at = ok(mms_steady_states(&c, omega, t.a0, Detuning::Consistent));
            assert!((at.single.a1 - t.saturated_a1).abs() < 1e-12 * t.saturated_a1);
            // Above the threshold exactly one coupled solution (+).
            assert_eq!(above.existence, CoupledExistence::One);
            assert_eq!(above.coupled[0].branch, SwayBranch::CoupledPlus);
            assert!((above.coupled[0].a1 - t.saturated_a1).abs() < 1e-12);
            match t.fold {
                Some(fold) => {
                    assert!(fold.a0 < t.a0);
                    let mid = ok(mms_steady_states(
                        &c,
                        omega,
                        0.5 * (fold.a0 + t.a0),
                        Detuning::Consistent,
                    ));
                    assert_eq!(mid.existence, CoupledExistence::Two);
                    // The `-` root is a saddle.
                    assert_eq!(mid.coupled[1].stability, SlowFlowStability::UnstableReal);
                    let under = ok(mms_steady_states(
                        &c,
                        omega,
                        0.99 * fold.a0,
                        Detuning::Consistent,
                    ));
                    assert_eq!(under.existence, CoupledExistence::None);
                }
                None => assert_eq!(below.existence, CoupledExistence::None),
            }
        }
        // Eq. 39 at sigma1 = sigma2 = 0: F = 2 w1 w2 mu1 mu2 / alpha3.
        let mut k_z = 5.74e5;
        let mut c = lower();
        // Tune k_z to 2:1 by a few fixed-point steps on w1 = 2 w2.
        for _ in 0..60 {
            k_z *= (2.0 * c.omega2() / c.omega1()).powi(2);
            c = lower_with(k_z, 4.13e6);
        }
        assert!(c.internal_detuning().abs() < 1e-9);
        let t = ok(mms_threshold(&c, c.omega1(), Detuning::Consistent));
        let eq39 = 2.0 * c.omega1() * c.omega2() * c.mu1 * c.mu2 / c.alpha3;
        let f = t.map(|t| t.forcing).unwrap_or(f64::NAN);
        assert!((f - eq39).abs() < 1e-8 * eq39, "{f} vs {eq39}");
    }

    /// Fig. 7: against frequency the coupled branch exists exactly where
    /// the forcing exceeds the threshold of that frequency (or the fold of
    /// a subcritical onset), and the curves are those of single points.
    #[test]
    fn response_curves_follow_the_threshold() {
        let c = lower();
        let a0 = 0.008;
        let omegas: Vec<f64> = (0..=60)
            .map(|k| c.omega1() * (0.97 + 0.001 * k as f64))
            .collect();
        let curve = ok(mms_frequency_response(
            &c,
            a0,
            &omegas,
            Detuning::Consistent,
        ));
        assert_eq!(curve.len(), omegas.len());
        let mut coupled_somewhere = false;
        for (st, &w) in curve.iter().zip(&omegas) {
            let Some(t) = ok(mms_threshold(&c, w, Detuning::Consistent)) else {
                panic!("no threshold");
            };
            let f = st.forcing;
            let expected = if f > t.forcing {
                CoupledExistence::One
            } else if t.fold.is_some_and(|fold| f >= fold.forcing) {
                CoupledExistence::Two
            } else {
                CoupledExistence::None
            };
            assert_eq!(st.existence, expected, "w = {w}");
            coupled_somewhere |= expected != CoupledExistence::None;
            // The single-mode branch is stable exactly below the threshold.
            assert_eq!(st.single.is_stable(), f < t.forcing, "w = {w}");
            assert_eq!(st, &ok(mms_steady_states(&c, w, a0, Detuning::Consistent)));
        }
        assert!(coupled_somewhere);
        // Far from the resonance only the single-mode branch remains.
        assert_eq!(curve[0].existence, CoupledExistence::None);
        assert_eq!(curve[60].existence, CoupledExistence::None);
        // Fig. 6: against amplitude, a2 grows and a1 stays saturated.
        let amps = [0.005, 0.008, 0.012];
        let curve = ok(mms_amplitude_response(
            &c,
            c.omega1(),
            &amps,
            Detuning::Consistent,
        ));
        let a2: Vec<f64> = curve.iter().map(|s| s.coupled[0].a2).collect();
        assert!(a2[0] < a2[1] && a2[1] < a2[2]);
        for s in &curve {
            assert!((s.coupled[0].a1 - curve[0].coupled[0].a1).abs() < 1e-15);
            assert_eq!(s.coupled[0].lateral, c.lateral_amplitude(s.coupled[0].a2));
        }
    }

    #[test]
    fn no_coupling_without_the_quadratic_term() {
        let c = lower_with(5.74e5, 0.0);
        assert_eq!(
            ok(mms_threshold(&c, c.omega1(), Detuning::Consistent)),
            None
        );
        let st = ok(mms_steady_states(
            &c,
            c.omega1(),
            0.01,
            Detuning::Consistent,
        ));
        assert_eq!(st.existence, CoupledExistence::None);
        assert!(st.single.is_stable());
    }

    #[test]
    fn invalid_input_is_an_error() {
        let c = lower();
        assert!(mms_steady_states(&c, -1.0, 0.01, Detuning::Consistent).is_err());
        assert!(mms_steady_states(&c, 6.0, f64::NAN, Detuning::Consistent).is_err());
        assert!(SwayShape::from_rho(0.0).is_err());
    }
}
