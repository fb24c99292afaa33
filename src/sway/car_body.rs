//! The car body of Eq. 13 as the multiple-scales analysis sees it: its
//! physical parameters ([`CarBodyParams`]), the closed-form sway modes of
//! its lateral-roll block, and the projection of Eq. 13 on one sway mode,
//! exact or as the paper prints it (Eqs. 14/15), that gives the
//! coefficients of Eq. 16 ([`CarBodyParams::mms_coefficients`]). The
//! multiple-scales theory of Eq. 16 itself (steady states, slow flow,
//! threshold) is model-free and lives in `model_core::analysis::mms`.
//!
//! # The model (Eq. 13)
//! With the relative bounce `z = z_c - z0` and the bogie frame bounce
//! `z0 = A0 cos(w t)`, Eq. 13 reads
//!
//! ```text
//! M z'' + 4 c_z z' + 4 k_z z + 4 a z^2 + 4 a b^2 theta^2 = -M z0'' = M A0 w^2 cos(w t)
//! M y'' + 4 c_y (y' - h theta') + 4 k_y (y - h theta) = 0
//! J theta'' + (4 c_z b^2 + 4 c_y h^2) theta' + (4 k_z b^2 + 4 k_y h^2 - M g h + 2K) theta
//!           + 8 a b^2 z theta - 4 k_y h y - 4 c_y h y' = 0
//! ```
//!
//! (`M = M_c`, `J = J_cx`, `K` the anti-roll bar stiffness `k_arb`). The
//! lateral-roll block `q = (y, theta)` is `M_L q'' + C_L q' + K_L q + N = 0`
//! with `M_L = diag(M, J)`,
//!
//! ```text
//! K_L = [ 4 k_y       -4 k_y h                              ]
//!       [ -4 k_y h    4 k_z b^2 + 4 k_y h^2 - M g h + 2K    ]
//! C_L = [ 4 c_y       -4 c_y h                              ]
//!       [ -4 c_y h    4 c_z b^2 + 4 c_y h^2                 ]
//! N   = (0, 8 a b^2 z theta)
//! ```
//!
//! # The exact one-mode projection ([`Projection::Exact`])
//! Let `phi = (rho, 1)` be an undamped mode of `(K_L, M_L)`: `y = rho theta`,
//! `rho` the sway radius of the modal analysis (`rho > 0` lower-centre,
//! `rho < 0` upper-centre sway). Put `q = phi theta` and project the two
//! lateral-roll equations on `phi` (premultiply by `phi^T`; by the
//! `M_L`- and `K_L`-orthogonality of the two modes this is the exact
//! equation of the modal coordinate when the other mode is not excited):
//!
//! ```text
//! phi^T M_L phi = M rho^2 + J
//! phi^T K_L phi = 4 k_y rho^2 - 8 k_y h rho + 4 k_y h^2 + 4 k_z b^2 - M g h + 2K
//!               = 4 k_y (rho - h)^2 + 4 k_z b^2 - M g h + 2K
//! phi^T C_L phi = 4 c_y (rho - h)^2 + 4 c_z b^2
//! phi^T N       = 8 a b^2 z theta
//! ```
//!
//! so the lever of the lateral suspension is `(rho - h)`, the distance
//! from the centre of rotation `eta = -rho` to the suspension `eta = -h`,
//! and the modal inertia `J + M rho^2`. Because `phi` is an eigenvector,
//! `w2^2 = phi^T K_L phi / phi^T M_L phi` is its eigenvalue exactly. What
//! the projection leaves out: the damping coupling `phi^T C_L psi` to the
//! other sway mode `psi`, and its parametric forcing `8 a b^2 z psi_theta`
//! (not resonant unless `w` is near `w_phi + w_psi` or `2 w_psi`).
//!
//! The two projected equations, the bounce row and the sway row, are the
//! model-free [`PairEquations`]:
//!
//! ```text
//! m_a = M,  c_a = 4 c_z,  k_a = 4 k_z,  n_aa = 4 a,  n_ab = 4 a b^2
//! m_b = J + M rho^2,  c_b = phi^T C_L phi,  k_b = phi^T K_L phi,  n_ba = 8 a b^2
//! ```
//!
//! and [`MmsCoefficients::from_pair`] divides each row by its mass
//! (Eq. 16's `mu1 = 4 c_z / M`, ..., `alpha3 = 8 a b^2 / I`). The same
//! coefficients follow from the mass-normalized modes of any model of
//! Eq. 13 through `MmsCoefficients::from_modal_pair` (the scaling between
//! the modal and the physical coordinates is in the docs of
//! `model_core::analysis::mms`).
//!
//! # The printed projection ([`Projection::Literal`])
//! The paper's Eqs. 14 and 15 print the levers `(R1 + h)` for the
//! lower-centre sway (`rho = R1`) and `(R2 - h)` for the upper-centre sway
//! (`rho = -R2`); the exact levers are `(R1 - h)` and `(R2 + h)`: the
//! signs are swapped. [`Projection::Literal`] uses the printed forms for
//! comparison, with the modal inertia `J + M R^2`, `R = |rho|`. (Eq. 16's
//! coefficient list, written with `(R2 - h)` for the lower-centre sway
//! "as an example", coincides with the exact projection when `R2` is read
//! as `R1`.)

use super::*;

/// Physical parameters of a 3-DOF car body on its secondary suspension
/// (Eq. 13), SI units. Four air springs, four lateral elements, the
/// anti-roll bar acting as `2 k_arb`. The same quantities as
/// [`ThreeDofParams`] (`CarBodyParams::from(&params)`).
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

impl CarBodyParams {
    /// The same parameters as model-core's deprecated car body, for the
    /// deprecated paths that still return it.
    #[allow(deprecated)]
    pub(crate) fn deprecated_form(&self) -> model_core::analysis::CarBodyParams {
        model_core::analysis::CarBodyParams {
            m_c: self.m_c,
            j_cx: self.j_cx,
            h: self.h,
            b: self.b,
            k_z: self.k_z,
            a: self.a,
            c_z: self.c_z,
            k_y: self.k_y,
            c_y: self.c_y,
            k_arb: self.k_arb,
            g: self.g,
        }
    }
}

impl From<&ThreeDofParams> for CarBodyParams {
    fn from(p: &ThreeDofParams) -> Self {
        Self {
            m_c: p.m_c,
            j_cx: p.j_cx,
            h: p.h,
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
}

impl CarBodyParams {
    /// Checks that every parameter is finite, `m_c`, `j_cx`, `k_z` are
    /// positive and `c_z`, `c_y`, `k_y` are not negative.
    ///
    /// # Errors
    /// [`AnalysisError::InvalidSetting`] naming the first offending
    /// parameter.
    pub fn validate(&self) -> Result<(), AnalysisError> {
        model_core::analysis::check_values(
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
    /// The same mode as `model_core::analysis::modal_analysis` finds for a
    /// model of Eq. 13 (the bounce is uncoupled in the linearization).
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

    /// The projection of Eq. 13 on the sway mode `sway` (module docs): the
    /// two projected equations and the lever of the lateral suspension
    /// (m), `rho - h` (exact), `R1 + h` or `R2 - h` (literal).
    ///
    /// # Errors
    /// [`AnalysisError::InvalidSetting`] for invalid parameters, a sway
    /// radius that is zero, not finite or of the wrong sign for its kind,
    /// or a projected sway stiffness that is not positive.
    pub fn pair_equations(
        &self,
        sway: SwayShape,
        projection: Projection,
    ) -> Result<(PairEquations, f64), AnalysisError> {
        self.validate()?;
        sway.check()?;
        let p = self;
        let rho = sway.rho_m;
        let (lever, radius) = match projection {
            Projection::Literal => {
                let r = rho.abs();
                match sway.kind {
                    SwayKind::LowerCentre => (r + p.h, r),
                    SwayKind::UpperCentre => (r - p.h, r),
                }
            }
            Projection::Exact => (rho - p.h, rho),
            _ => {
                return Err(AnalysisError::InvalidSetting {
                    name: "projection",
                    value: f64::NAN,
                    reason: "the car body knows the exact and the literal projection only",
                })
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
        Ok((equations, lever))
    }

    /// The coefficients of Eq. 16 for the sway mode `sway` in the
    /// projection `projection` (module docs): [`Self::pair_equations`]
    /// through [`MmsCoefficients::from_pair`].
    ///
    /// # Errors
    /// Those of [`Self::pair_equations`] and [`MmsCoefficients::from_pair`].
    pub fn mms_coefficients(
        &self,
        sway: SwayShape,
        projection: Projection,
    ) -> Result<MmsCoefficients, AnalysisError> {
        let (equations, lever) = self.pair_equations(sway, projection)?;
        MmsCoefficients::from_pair(&equations, sway, projection, lever)
    }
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

    /// Table 2 with `a = 4.13e6 N/m^2` and a `k_z` near the 2:1 tuning.
    fn params() -> CarBodyParams {
        CarBodyParams {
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
        }
    }

    #[test]
    fn exact_projection_frequency_is_the_eigenvalue() {
        let p = params();
        for kind in [SwayKind::LowerCentre, SwayKind::UpperCentre] {
            let shape = ok(p.sway_shape(kind));
            let c = ok(p.mms_coefficients(shape, Projection::Exact));
            // det(K_L - w^2 M_L) = 0 at w2^2.
            let w2 = c.omega2_sq;
            let kyy = 4.0 * p.k_y;
            let kyt = -4.0 * p.k_y * p.h;
            let ktt = p.roll_stiffness();
            let det = (kyy - p.m_c * w2) * (ktt - p.j_cx * w2) - kyt * kyt;
            assert!(det.abs() < 1e-9 * kyy * ktt, "{kind:?}: {det}");
        }
    }

    #[test]
    fn literal_levers_are_the_printed_ones() {
        let p = params();
        let lo = ok(p.sway_shape(SwayKind::LowerCentre));
        let up = ok(p.sway_shape(SwayKind::UpperCentre));
        let c = ok(p.mms_coefficients(lo, Projection::Literal));
        assert_eq!(c.lever_m, lo.rho_m + p.h);
        let c = ok(p.mms_coefficients(up, Projection::Literal));
        assert_eq!(c.lever_m, -up.rho_m - p.h);
        let e = ok(p.mms_coefficients(up, Projection::Exact));
        assert_eq!(e.lever_m, up.rho_m - p.h);
        // Wrong sign for the kind is rejected.
        let bad = SwayShape {
            kind: SwayKind::LowerCentre,
            rho_m: -1.0,
        };
        assert!(p.mms_coefficients(bad, Projection::Exact).is_err());
    }

    /// The facade's projection is the one model-core's deprecated
    /// `MmsCoefficients::new` computes, bit for bit, and its errors too.
    #[test]
    #[allow(deprecated)]
    fn the_projection_is_that_of_the_deprecated_constructor() {
        let mut cases = vec![params()];
        let mut weak = params();
        weak.k_arb = -5e5;
        cases.push(weak);
        for p in cases {
            let old = p.deprecated_form();
            for kind in [SwayKind::LowerCentre, SwayKind::UpperCentre] {
                assert_eq!(p.sway_shape(kind), old.sway_shape(kind));
                let Ok(shape) = p.sway_shape(kind) else {
                    continue;
                };
                for projection in [Projection::Exact, Projection::Literal] {
                    assert_eq!(
                        p.mms_coefficients(shape, projection),
                        MmsCoefficients::new(&old, shape, projection),
                        "{kind:?} {projection:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn invalid_parameters_are_errors() {
        let mut p = params();
        p.m_c = 0.0;
        assert!(p.sway_shape(SwayKind::LowerCentre).is_err());
        p = params();
        p.h = 0.0;
        assert!(p.sway_shape(SwayKind::LowerCentre).is_err());
        p = params();
        p.c_y = f64::NAN;
        assert!(p.validate().is_err());
    }
}
