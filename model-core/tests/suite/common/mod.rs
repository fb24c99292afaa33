//! The 3-DOF car body of Eq. 13 written by hand, shared by the
//! multiple-scales and resonance-finder tests as their independent
//! reference: its parameters ([`CarBody`]), its equations ([`Eq13`]), its
//! closed-form sway modes and its projections on one sway mode (the exact
//! one and the paper's printed Eqs. 14/15), with the Table 2 parameter
//! set.
#![allow(dead_code)]

pub mod hill;
pub mod mathieu;

use model_core::analysis::{
    AnalysisError, MmsCoefficients, PairEquations, Projection, SwayKind, SwayShape,
};
use model_core::nalgebra::{SMatrix, SVector};
use model_core::{InputJacobian, InputSample, LinearMck, Model, ParamError, ParamInfo};

// ---------------------------------------------------------------------------
// The car body's parameters and its projections, written by hand
// ---------------------------------------------------------------------------

/// Physical parameters of the 3-DOF car body of Eq. 13, SI units: four air
/// springs, four lateral elements, the anti-roll bar acting as `2 k_arb`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CarBody {
    /// Car body mass `M_c` (kg).
    pub m_c: f64,
    /// Roll moment of inertia `J_cx` (kg m^2).
    pub j_cx: f64,
    /// Height of the centre of gravity above the secondary suspension (m).
    pub h: f64,
    /// Half lateral span of the secondary suspension (m).
    pub b: f64,
    /// Linear vertical stiffness of one air spring (N/m).
    pub k_z: f64,
    /// Quadratic coefficient of one air spring's force (N/m^2).
    pub a: f64,
    /// Vertical damping of one secondary damper (N s/m).
    pub c_z: f64,
    /// Lateral stiffness of one air spring (N/m).
    pub k_y: f64,
    /// Lateral damping of one lateral element (N s/m).
    pub c_y: f64,
    /// Anti-roll bar stiffness (N m/rad).
    pub k_arb: f64,
    /// Gravitational acceleration (m/s^2).
    pub g: f64,
}

impl CarBody {
    /// The sway mode of `kind` of the lateral-roll block in closed form
    /// ([`lateral_roll_modes`]).
    pub fn sway_shape(&self, kind: SwayKind) -> Result<SwayShape, AnalysisError> {
        let rho = lateral_roll_modes(self)
            .into_iter()
            .map(|m| m.1)
            .find(|r| match kind {
                SwayKind::LowerCentre => *r > 0.0,
                SwayKind::UpperCentre => *r < 0.0,
            })
            .unwrap_or(f64::NAN);
        SwayShape::from_rho(rho)
    }

    /// Eq. 16 of the projection of Eq. 13 on the sway mode `sway`: with
    /// `phi = (rho, 1)` the exact lever is `rho - h` and the modal inertia
    /// `J + M rho^2`; the paper's Eqs. 14/15 print the levers `R1 + h`
    /// (lower-centre, `rho = R1`) and `R2 - h` (upper-centre, `rho = -R2`)
    /// with the inertia `J + M R^2`.
    pub fn coefficients(
        &self,
        sway: SwayShape,
        projection: Projection,
    ) -> Result<MmsCoefficients, AnalysisError> {
        let p = self;
        let rho = sway.rho_m;
        let (lever, radius) = match (projection, sway.kind) {
            (Projection::Literal, SwayKind::LowerCentre) => (rho.abs() + p.h, rho.abs()),
            (Projection::Literal, _) => (rho.abs() - p.h, rho.abs()),
            _ => (rho - p.h, rho),
        };
        let b2 = p.b * p.b;
        let equations = PairEquations {
            driver_mass: p.m_c,
            driver_damping: 4.0 * p.c_z,
            driver_stiffness: 4.0 * p.k_z,
            driver_quadratic: 4.0 * p.a,
            driver_sway_quadratic: 4.0 * p.a * b2,
            sway_mass: p.j_cx + p.m_c * radius * radius,
            sway_damping: 4.0 * p.c_z * b2 + 4.0 * p.c_y * lever * lever,
            sway_stiffness: 4.0 * p.k_z * b2 + 4.0 * p.k_y * lever * lever - p.m_c * p.g * p.h
                + 2.0 * p.k_arb,
            sway_coupling: 8.0 * p.a * b2,
        };
        MmsCoefficients::from_pair(&equations, sway, projection, lever)
    }
}

// ---------------------------------------------------------------------------
// Eq. 13, written by hand
// ---------------------------------------------------------------------------

/// The 3-DOF car body of Eq. 13 with the quadratic air springs: DOFs
/// `z_c, y_c, theta_c`, input the bogie frame bounce `z0`.
#[derive(Debug, Clone)]
pub struct Eq13 {
    pub p: CarBody,
}

const NAMES: [&str; 11] = [
    "m_c", "j_cx", "h", "b", "k_z", "a", "c_z", "k_y", "c_y", "k_arb", "g",
];

impl Eq13 {
    fn slot(&mut self, name: &str) -> Option<&mut f64> {
        let p = &mut self.p;
        Some(match name {
            "m_c" => &mut p.m_c,
            "j_cx" => &mut p.j_cx,
            "h" => &mut p.h,
            "b" => &mut p.b,
            "k_z" => &mut p.k_z,
            "a" => &mut p.a,
            "c_z" => &mut p.c_z,
            "k_y" => &mut p.k_y,
            "c_y" => &mut p.c_y,
            "k_arb" => &mut p.k_arb,
            "g" => &mut p.g,
            _ => return None,
        })
    }

    fn roll_stiffness(&self) -> f64 {
        let p = &self.p;
        4.0 * p.k_z * p.b * p.b + 4.0 * p.k_y * p.h * p.h - p.m_c * p.g * p.h + 2.0 * p.k_arb
    }

    fn roll_damping(&self) -> f64 {
        let p = &self.p;
        4.0 * p.c_z * p.b * p.b + 4.0 * p.c_y * p.h * p.h
    }

    /// `M, C, K` about the state: `K = -dQ/dq`, `C = -dQ/dq'`.
    #[allow(non_snake_case)]
    fn mck_at(&self, x: &SVector<f64, 6>, u: &InputSample<1>) -> LinearMck<3> {
        let p = &self.p;
        let (z, th) = (x[0] - u.value[0], x[2]);
        let ab2 = p.a * p.b * p.b;
        let M = SMatrix::<f64, 3, 3>::from_diagonal(&SVector::from([p.m_c, p.m_c, p.j_cx]));
        let K = SMatrix::<f64, 3, 3>::new(
            4.0 * p.k_z + 8.0 * p.a * z,
            0.0,
            8.0 * ab2 * th,
            0.0,
            4.0 * p.k_y,
            -4.0 * p.k_y * p.h,
            8.0 * ab2 * th,
            -4.0 * p.k_y * p.h,
            self.roll_stiffness() + 8.0 * ab2 * z,
        );
        let C = SMatrix::<f64, 3, 3>::new(
            4.0 * p.c_z,
            0.0,
            0.0,
            0.0,
            4.0 * p.c_y,
            -4.0 * p.c_y * p.h,
            0.0,
            -4.0 * p.c_y * p.h,
            self.roll_damping(),
        );
        LinearMck { M, C, K }
    }
}

impl Model<3, 6, 1> for Eq13 {
    type Params = CarBody;
    const NAME: &'static str = "Eq13";
    const DOF_NAMES: [&'static str; 3] = ["z_c", "y_c", "theta_c"];
    const STATE_NAMES: [&'static str; 6] =
        ["z_c", "y_c", "theta_c", "z_c_dot", "y_c_dot", "theta_c_dot"];
    const INPUT_NAMES: [&'static str; 1] = ["z0"];
    const PARAMS: &'static [ParamInfo] = &[];

    fn params(&self) -> &CarBody {
        &self.p
    }
    fn params_mut(&mut self) -> &mut CarBody {
        &mut self.p
    }
    fn param(&self, name: &str) -> Result<f64, ParamError> {
        let p = &self.p;
        let values = [
            p.m_c, p.j_cx, p.h, p.b, p.k_z, p.a, p.c_z, p.k_y, p.c_y, p.k_arb, p.g,
        ];
        NAMES
            .iter()
            .position(|n| *n == name)
            .map(|i| values[i])
            .ok_or_else(|| ParamError::unknown(name, &NAMES))
    }
    fn set_param(&mut self, name: &str, value: f64) -> Result<(), ParamError> {
        if !value.is_finite() {
            return Err(ParamError::NonFinite {
                name: name.to_owned(),
                value,
            });
        }
        let slot = self
            .slot(name)
            .ok_or_else(|| ParamError::unknown(name, &NAMES))?;
        *slot = value;
        Ok(())
    }

    fn rhs(&self, x: &SVector<f64, 6>, u: &InputSample<1>) -> SVector<f64, 6> {
        let p = &self.p;
        let (y, th, zcd, yd, thd) = (x[1], x[2], x[3], x[4], x[5]);
        let z = x[0] - u.value[0];
        let zd = zcd - u.rate[0];
        let ab2 = p.a * p.b * p.b;
        let zdd =
            -(4.0 * p.c_z * zd + 4.0 * p.k_z * z + 4.0 * p.a * z * z + 4.0 * ab2 * th * th) / p.m_c;
        let ydd = -(4.0 * p.c_y * (yd - thd * p.h) + 4.0 * p.k_y * (y - th * p.h)) / p.m_c;
        let thdd = -(self.roll_damping() * thd + self.roll_stiffness() * th + 8.0 * ab2 * z * th
            - 4.0 * p.k_y * p.h * y
            - 4.0 * p.c_y * p.h * yd)
            / p.j_cx;
        SVector::from([zcd, yd, thd, zdd, ydd, thdd])
    }

    fn jacobian(&self, x: &SVector<f64, 6>, u: &InputSample<1>) -> SMatrix<f64, 6, 6> {
        let mck = self.mck_at(x, u);
        let minv = SMatrix::<f64, 3, 3>::from_diagonal(&mck.M.diagonal().map(|m| 1.0 / m));
        let mut j = SMatrix::<f64, 6, 6>::zeros();
        for i in 0..3 {
            j[(i, 3 + i)] = 1.0;
        }
        j.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-minv * mck.K));
        j.fixed_view_mut::<3, 3>(3, 3).copy_from(&(-minv * mck.C));
        j
    }

    fn input_jacobian(&self, x: &SVector<f64, 6>, u: &InputSample<1>) -> InputJacobian<6, 1> {
        let p = &self.p;
        let z = x[0] - u.value[0];
        let ab2 = p.a * p.b * p.b;
        let mut value = SMatrix::<f64, 6, 1>::zeros();
        let mut rate = SMatrix::<f64, 6, 1>::zeros();
        value[3] = (4.0 * p.k_z + 8.0 * p.a * z) / p.m_c;
        value[5] = 8.0 * ab2 * x[2] / p.j_cx;
        rate[3] = 4.0 * p.c_z / p.m_c;
        InputJacobian { value, rate }
    }

    fn mass_matrix(&self, _x: &SVector<f64, 6>) -> SMatrix<f64, 3, 3> {
        SMatrix::from_diagonal(&SVector::from([self.p.m_c, self.p.m_c, self.p.j_cx]))
    }

    fn linear_mck(&self, x: &SVector<f64, 6>, u: &InputSample<1>) -> LinearMck<3> {
        self.mck_at(x, u)
    }

    /// Analytic: `dK/dz` has `K_zz: 8 a`, `K_theta theta: 8 a b^2`;
    /// `dK/dtheta` has `K_z theta = K_theta z = 8 a b^2`; `dK/dy = 0`.
    fn stiffness_gradient(
        &self,
        _x: &SVector<f64, 6>,
        _u: &InputSample<1>,
    ) -> [SMatrix<f64, 3, 3>; 3] {
        let p = &self.p;
        let ab2 = 8.0 * p.a * p.b * p.b;
        let mut dk = [SMatrix::<f64, 3, 3>::zeros(); 3];
        dk[0][(0, 0)] = 8.0 * p.a;
        dk[0][(2, 2)] = ab2;
        dk[2][(0, 2)] = ab2;
        dk[2][(2, 0)] = ab2;
        dk
    }

    fn energy(&self, x: &SVector<f64, 6>, u: &InputSample<1>) -> f64 {
        let p = &self.p;
        let z = x[0] - u.value[0];
        let (y, th) = (x[1], x[2]);
        let kinetic = 0.5 * (p.m_c * (x[3] * x[3] + x[4] * x[4]) + p.j_cx * x[5] * x[5]);
        let spring = |d: f64| 0.5 * p.k_z * d * d + p.a * d * d * d / 3.0;
        let air = 2.0 * (spring(z - p.b * th) + spring(z + p.b * th));
        let lateral = 2.0 * p.k_y * (y - p.h * th).powi(2);
        let roll = (p.k_arb - 0.5 * p.m_c * p.g * p.h) * th * th;
        kinetic + air + lateral + roll
    }
}

// ---------------------------------------------------------------------------
// Parameter sets
// ---------------------------------------------------------------------------

/// Table 2 with `c_y = 0.2 kN s/m`, `a = 4.13e6 N/m^2` and `k_z` to be tuned.
pub fn table2() -> CarBody {
    CarBody {
        m_c: 56_000.0,
        j_cx: 110_000.0,
        h: 0.6,
        b: 1.0,
        k_z: 2.526e5,
        a: 4.13e6,
        c_z: 10e3,
        k_y: 0.15e6,
        c_y: 200.0,
        k_arb: 2e6,
        g: 9.81,
    }
}

/// The undamped lateral-roll modes of Eq. 13 in closed form:
/// `(w^2, rho)` from `det(K_L - w^2 M_L) = 0`, `rho = 4 k_y h / (4 k_y - M_c w^2)`.
pub fn lateral_roll_modes(p: &CarBody) -> [(f64, f64); 2] {
    let kyy = 4.0 * p.k_y;
    let kyt = -4.0 * p.k_y * p.h;
    let ktt = 4.0 * p.k_z * p.b * p.b + 4.0 * p.k_y * p.h * p.h - p.m_c * p.g * p.h + 2.0 * p.k_arb;
    let (m, j) = (p.m_c, p.j_cx);
    let tr = kyy * j + ktt * m;
    let det = kyy * ktt - kyt * kyt;
    let disc = (tr * tr - 4.0 * m * j * det).sqrt();
    let hi = (tr + disc) / (2.0 * m * j);
    let lo = det / (m * j * hi);
    [lo, hi].map(|w2| (w2, -kyt / (kyy - m * w2)))
}

/// Unwraps an analysis result in a test.
pub fn ok<T>(r: Result<T, AnalysisError>) -> T {
    match r {
        Ok(v) => v,
        Err(e) => panic!("{e}"),
    }
}

/// `k_z` such that the bounce `w1^2 = 4 k_z / M_c` equals `4 w_sway^2` of
/// the sway mode of `kind` of the 2x2 lateral-roll block: bisection on
/// `ln k_z` over [1e3, 1e9] N/m of `w1 - 2 w_sway`.
pub fn tune_kz(mut p: CarBody, kind: SwayKind) -> CarBody {
    let residual = |p: &CarBody| {
        let sway = lateral_roll_modes(p)
            .into_iter()
            .find(|m| match kind {
                SwayKind::LowerCentre => m.1 > 0.0,
                SwayKind::UpperCentre => m.1 < 0.0,
            })
            .map_or(f64::NAN, |m| m.0);
        (4.0 * p.k_z / p.m_c).sqrt() - 2.0 * sway.sqrt()
    };
    let (mut lo, mut hi) = (1e3f64.ln(), 1e9f64.ln());
    p.k_z = lo.exp();
    let r_lo = residual(&p);
    p.k_z = hi.exp();
    assert!(r_lo * residual(&p) < 0.0, "2:1 not bracketed");
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        p.k_z = mid.exp();
        if residual(&p).signum() == r_lo.signum() {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    p.k_z = (0.5 * (lo + hi)).exp();
    p
}
