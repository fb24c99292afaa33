//! Hand-written models for the analysis tests: small linear chains, the
//! linearized 3-DOF car body of Eq. 13, a damped Mathieu oscillator, and a
//! few models built to make an analysis fail in a known way.

use nalgebra::{SMatrix, SVector};

use crate::error::ParamError;
use crate::model::{InputJacobian, InputSample, LinearMck, Model, ParamInfo};

fn param_of(params: &[(&'static str, f64)], name: &str) -> Result<f64, ParamError> {
    params
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, v)| *v)
        .ok_or_else(|| {
            let names: Vec<&str> = params.iter().map(|(n, _)| *n).collect();
            ParamError::unknown(name, &names)
        })
}

fn check_finite(name: &str, value: f64) -> Result<(), ParamError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ParamError::NonFinite {
            name: name.to_owned(),
            value,
        })
    }
}

/// Second-order models `M q'' + C q' + K q = F u + G u'` with constant
/// matrices: rhs, Jacobians and energy follow from the matrices.
fn linear_rhs<const NQ: usize, const NX: usize, const NU: usize>(
    mck: &LinearMck<NQ>,
    f: &SMatrix<f64, NQ, NU>,
    g: &SMatrix<f64, NQ, NU>,
    x: &SVector<f64, NX>,
    u: &InputSample<NU>,
) -> SVector<f64, NX> {
    let q = x.fixed_rows::<NQ>(0).into_owned();
    let v = x.fixed_rows::<NQ>(NQ).into_owned();
    let minv = mck.M.try_inverse().unwrap_or_else(SMatrix::zeros);
    let acc = minv * (f * u.value + g * u.rate - mck.C * v - mck.K * q);
    let mut out = SVector::<f64, NX>::zeros();
    out.fixed_rows_mut::<NQ>(0).copy_from(&v);
    out.fixed_rows_mut::<NQ>(NQ).copy_from(&acc);
    out
}

fn linear_jacobian<const NQ: usize, const NX: usize>(mck: &LinearMck<NQ>) -> SMatrix<f64, NX, NX> {
    let minv = mck.M.try_inverse().unwrap_or_else(SMatrix::zeros);
    let mut j = SMatrix::<f64, NX, NX>::zeros();
    for i in 0..NQ {
        j[(i, NQ + i)] = 1.0;
    }
    j.fixed_view_mut::<NQ, NQ>(NQ, 0)
        .copy_from(&(-minv * mck.K));
    j.fixed_view_mut::<NQ, NQ>(NQ, NQ)
        .copy_from(&(-minv * mck.C));
    j
}

fn linear_input_jacobian<const NQ: usize, const NX: usize, const NU: usize>(
    mck: &LinearMck<NQ>,
    f: &SMatrix<f64, NQ, NU>,
    g: &SMatrix<f64, NQ, NU>,
) -> InputJacobian<NX, NU> {
    let minv = mck.M.try_inverse().unwrap_or_else(SMatrix::zeros);
    let mut value = SMatrix::<f64, NX, NU>::zeros();
    let mut rate = SMatrix::<f64, NX, NU>::zeros();
    value.fixed_view_mut::<NQ, NU>(NQ, 0).copy_from(&(minv * f));
    rate.fixed_view_mut::<NQ, NU>(NQ, 0).copy_from(&(minv * g));
    InputJacobian { value, rate }
}

fn linear_energy<const NQ: usize, const NX: usize>(
    mck: &LinearMck<NQ>,
    x: &SVector<f64, NX>,
) -> f64 {
    let q = x.fixed_rows::<NQ>(0).into_owned();
    let v = x.fixed_rows::<NQ>(NQ).into_owned();
    0.5 * (v.dot(&(mck.M * v)) + q.dot(&(mck.K * q)))
}

/// Two masses in a chain: `k1` (and `c1`) from ground to mass 1, `k2`
/// (and `c2`) between mass 1 and mass 2. No input.
#[derive(Debug, Clone)]
pub(crate) struct Chain2 {
    pub(crate) m1: f64,
    pub(crate) m2: f64,
    pub(crate) k1: f64,
    pub(crate) k2: f64,
    pub(crate) c1: f64,
    pub(crate) c2: f64,
}

impl Default for Chain2 {
    fn default() -> Self {
        Self {
            m1: 2.0,
            m2: 1.0,
            k1: 3000.0,
            k2: 1000.0,
            c1: 0.0,
            c2: 0.0,
        }
    }
}

impl Chain2 {
    fn pairs(&self) -> [(&'static str, f64); 6] {
        [
            ("m1", self.m1),
            ("m2", self.m2),
            ("k1", self.k1),
            ("k2", self.k2),
            ("c1", self.c1),
            ("c2", self.c2),
        ]
    }

    #[allow(non_snake_case)]
    fn mck(&self) -> LinearMck<2> {
        LinearMck {
            M: SMatrix::from([[self.m1, 0.0], [0.0, self.m2]]),
            C: SMatrix::from([[self.c1 + self.c2, -self.c2], [-self.c2, self.c2]]),
            K: SMatrix::from([[self.k1 + self.k2, -self.k2], [-self.k2, self.k2]]),
        }
    }
}

impl Model<2, 4, 0> for Chain2 {
    type Params = Chain2;
    const NAME: &'static str = "Chain2";
    const DOF_NAMES: [&'static str; 2] = ["x_1", "x_2"];
    const STATE_NAMES: [&'static str; 4] = ["x_1", "x_2", "x_1_dot", "x_2_dot"];
    const INPUT_NAMES: [&'static str; 0] = [];
    const PARAMS: &'static [ParamInfo] = &[];

    fn params(&self) -> &Self::Params {
        self
    }
    fn params_mut(&mut self) -> &mut Self::Params {
        self
    }
    fn param(&self, name: &str) -> Result<f64, ParamError> {
        param_of(&self.pairs(), name)
    }
    fn set_param(&mut self, name: &str, value: f64) -> Result<(), ParamError> {
        check_finite(name, value)?;
        let slot = match name {
            "m1" => &mut self.m1,
            "m2" => &mut self.m2,
            "k1" => &mut self.k1,
            "k2" => &mut self.k2,
            "c1" => &mut self.c1,
            "c2" => &mut self.c2,
            _ => {
                return Err(ParamError::unknown(
                    name,
                    &["m1", "m2", "k1", "k2", "c1", "c2"],
                ))
            }
        };
        *slot = value;
        Ok(())
    }
    fn rhs(&self, x: &SVector<f64, 4>, u: &InputSample<0>) -> SVector<f64, 4> {
        linear_rhs(&self.mck(), &SMatrix::zeros(), &SMatrix::zeros(), x, u)
    }
    fn jacobian(&self, _x: &SVector<f64, 4>, _u: &InputSample<0>) -> SMatrix<f64, 4, 4> {
        linear_jacobian(&self.mck())
    }
    fn input_jacobian(&self, _x: &SVector<f64, 4>, _u: &InputSample<0>) -> InputJacobian<4, 0> {
        linear_input_jacobian(&self.mck(), &SMatrix::zeros(), &SMatrix::zeros())
    }
    fn mass_matrix(&self, _x: &SVector<f64, 4>) -> SMatrix<f64, 2, 2> {
        self.mck().M
    }
    fn linear_mck(&self, _x: &SVector<f64, 4>, _u: &InputSample<0>) -> LinearMck<2> {
        self.mck()
    }
    fn energy(&self, x: &SVector<f64, 4>, _u: &InputSample<0>) -> f64 {
        linear_energy(&self.mck(), x)
    }
}

/// Eq. 13 of the paper with the quadratic air-spring terms dropped
/// (linear about `z - z0 = 0`): DOFs `z_c, y_c, theta_c`, input the
/// bogie frame bounce `z0`.
#[derive(Debug, Clone)]
pub(crate) struct ThreeDof {
    pub(crate) mc: f64,
    pub(crate) jcx: f64,
    pub(crate) h: f64,
    pub(crate) b: f64,
    pub(crate) kz: f64,
    pub(crate) ky: f64,
    pub(crate) cy: f64,
    pub(crate) cz: f64,
    pub(crate) k_roll: f64,
    pub(crate) g: f64,
}

impl ThreeDof {
    /// Table 2 with `k_z = 2.526e5 N/m`, `g = 9.81 m/s^2`.
    pub(crate) fn paper() -> Self {
        Self {
            mc: 56000.0,
            jcx: 110000.0,
            h: 0.6,
            b: 1.0,
            kz: 2.526e5,
            ky: 0.15e6,
            cy: 200.0,
            cz: 10e3,
            k_roll: 2e6,
            g: 9.81,
        }
    }

    fn pairs(&self) -> [(&'static str, f64); 10] {
        [
            ("m_c", self.mc),
            ("j_cx", self.jcx),
            ("h", self.h),
            ("b", self.b),
            ("k_z", self.kz),
            ("k_y", self.ky),
            ("c_y", self.cy),
            ("c_z", self.cz),
            ("k_roll", self.k_roll),
            ("g", self.g),
        ]
    }

    /// `M, C, K` of Eq. 13 (linear terms), written out term by term.
    #[allow(non_snake_case)]
    pub(crate) fn mck(&self) -> LinearMck<3> {
        let (h, b) = (self.h, self.b);
        let M = SMatrix::from([
            [self.mc, 0.0, 0.0],
            [0.0, self.mc, 0.0],
            [0.0, 0.0, self.jcx],
        ]);
        let K = SMatrix::from([
            [4.0 * self.kz, 0.0, 0.0],
            [0.0, 4.0 * self.ky, -4.0 * self.ky * h],
            [
                0.0,
                -4.0 * self.ky * h,
                4.0 * self.kz * b * b + 4.0 * self.ky * h * h - self.mc * self.g * h
                    + 2.0 * self.k_roll,
            ],
        ]);
        let C = SMatrix::from([
            [4.0 * self.cz, 0.0, 0.0],
            [0.0, 4.0 * self.cy, -4.0 * self.cy * h],
            [
                0.0,
                -4.0 * self.cy * h,
                4.0 * self.cz * b * b + 4.0 * self.cy * h * h,
            ],
        ]);
        LinearMck { M, C, K }
    }

    fn forcing(&self) -> (SMatrix<f64, 3, 1>, SMatrix<f64, 3, 1>) {
        (
            SVector::from([4.0 * self.kz, 0.0, 0.0]),
            SVector::from([4.0 * self.cz, 0.0, 0.0]),
        )
    }
}

impl Model<3, 6, 1> for ThreeDof {
    type Params = ThreeDof;
    const NAME: &'static str = "ThreeDofLinear";
    const DOF_NAMES: [&'static str; 3] = ["z_c", "y_c", "theta_c"];
    const STATE_NAMES: [&'static str; 6] =
        ["z_c", "y_c", "theta_c", "z_c_dot", "y_c_dot", "theta_c_dot"];
    const INPUT_NAMES: [&'static str; 1] = ["z0"];
    const PARAMS: &'static [ParamInfo] = &[];

    fn params(&self) -> &Self::Params {
        self
    }
    fn params_mut(&mut self) -> &mut Self::Params {
        self
    }
    fn param(&self, name: &str) -> Result<f64, ParamError> {
        param_of(&self.pairs(), name)
    }
    fn set_param(&mut self, name: &str, value: f64) -> Result<(), ParamError> {
        check_finite(name, value)?;
        let slot = match name {
            "m_c" => &mut self.mc,
            "j_cx" => &mut self.jcx,
            "h" => &mut self.h,
            "b" => &mut self.b,
            "k_z" => &mut self.kz,
            "k_y" => &mut self.ky,
            "c_y" => &mut self.cy,
            "c_z" => &mut self.cz,
            "k_roll" => &mut self.k_roll,
            "g" => &mut self.g,
            _ => {
                let names: Vec<&str> = self.pairs().iter().map(|(n, _)| *n).collect();
                return Err(ParamError::unknown(name, &names));
            }
        };
        *slot = value;
        Ok(())
    }
    fn rhs(&self, x: &SVector<f64, 6>, u: &InputSample<1>) -> SVector<f64, 6> {
        // Eq. 13 as printed, solved for the accelerations.
        let (z, y, th, zd, yd, thd) = (x[0], x[1], x[2], x[3], x[4], x[5]);
        let (z0, z0d) = (u.value[0], u.rate[0]);
        let (h, b) = (self.h, self.b);
        let zdd = -(4.0 * self.cz * (zd - z0d) + 4.0 * self.kz * (z - z0)) / self.mc;
        let ydd = -(4.0 * self.cy * (yd - thd * h) + 4.0 * self.ky * (y - th * h)) / self.mc;
        let thdd = -((4.0 * self.cz * b * b + 4.0 * self.cy * h * h) * thd
            + (4.0 * self.kz * b * b + 4.0 * self.ky * h * h - self.mc * self.g * h
                + 2.0 * self.k_roll)
                * th
            - 4.0 * self.ky * h * y
            - 4.0 * self.cy * h * yd)
            / self.jcx;
        SVector::from([zd, yd, thd, zdd, ydd, thdd])
    }
    fn jacobian(&self, _x: &SVector<f64, 6>, _u: &InputSample<1>) -> SMatrix<f64, 6, 6> {
        linear_jacobian(&self.mck())
    }
    fn input_jacobian(&self, _x: &SVector<f64, 6>, _u: &InputSample<1>) -> InputJacobian<6, 1> {
        let (f, g) = self.forcing();
        linear_input_jacobian(&self.mck(), &f, &g)
    }
    fn mass_matrix(&self, _x: &SVector<f64, 6>) -> SMatrix<f64, 3, 3> {
        self.mck().M
    }
    fn linear_mck(&self, _x: &SVector<f64, 6>, _u: &InputSample<1>) -> LinearMck<3> {
        self.mck()
    }
    fn energy(&self, x: &SVector<f64, 6>, _u: &InputSample<1>) -> f64 {
        linear_energy(&self.mck(), x)
    }
}

/// Damped Mathieu oscillator `x'' + 2 zeta w0 x' + w0^2 (1 + u) x = 0`;
/// the parametric modulation `u = eps cos(w t)` is the input.
#[derive(Debug, Clone)]
pub(crate) struct Mathieu {
    pub(crate) w0: f64,
    pub(crate) zeta: f64,
}

impl Model<1, 2, 1> for Mathieu {
    type Params = Mathieu;
    const NAME: &'static str = "Mathieu";
    const DOF_NAMES: [&'static str; 1] = ["x"];
    const STATE_NAMES: [&'static str; 2] = ["x", "x_dot"];
    const INPUT_NAMES: [&'static str; 1] = ["modulation"];
    const PARAMS: &'static [ParamInfo] = &[];

    fn params(&self) -> &Self::Params {
        self
    }
    fn params_mut(&mut self) -> &mut Self::Params {
        self
    }
    fn param(&self, name: &str) -> Result<f64, ParamError> {
        param_of(&[("w0", self.w0), ("zeta", self.zeta)], name)
    }
    fn set_param(&mut self, name: &str, value: f64) -> Result<(), ParamError> {
        check_finite(name, value)?;
        match name {
            "w0" => self.w0 = value,
            "zeta" => self.zeta = value,
            _ => return Err(ParamError::unknown(name, &["w0", "zeta"])),
        }
        Ok(())
    }
    fn rhs(&self, x: &SVector<f64, 2>, u: &InputSample<1>) -> SVector<f64, 2> {
        let w2 = self.w0 * self.w0;
        SVector::from([
            x[1],
            -2.0 * self.zeta * self.w0 * x[1] - w2 * (1.0 + u.value[0]) * x[0],
        ])
    }
    fn jacobian(&self, _x: &SVector<f64, 2>, u: &InputSample<1>) -> SMatrix<f64, 2, 2> {
        let w2 = self.w0 * self.w0;
        SMatrix::<f64, 2, 2>::new(
            0.0,
            1.0,
            -w2 * (1.0 + u.value[0]),
            -2.0 * self.zeta * self.w0,
        )
    }
    fn input_jacobian(&self, x: &SVector<f64, 2>, _u: &InputSample<1>) -> InputJacobian<2, 1> {
        InputJacobian {
            value: SVector::from([0.0, -self.w0 * self.w0 * x[0]]),
            rate: SMatrix::zeros(),
        }
    }
    fn mass_matrix(&self, _x: &SVector<f64, 2>) -> SMatrix<f64, 1, 1> {
        SMatrix::from([[1.0]])
    }
    #[allow(non_snake_case)]
    fn linear_mck(&self, _x: &SVector<f64, 2>, u: &InputSample<1>) -> LinearMck<1> {
        LinearMck {
            M: SMatrix::from([[1.0]]),
            C: SMatrix::from([[2.0 * self.zeta * self.w0]]),
            K: SMatrix::from([[self.w0 * self.w0 * (1.0 + u.value[0])]]),
        }
    }
    fn energy(&self, x: &SVector<f64, 2>, u: &InputSample<1>) -> f64 {
        0.5 * (x[1] * x[1] + self.w0 * self.w0 * (1.0 + u.value[0]) * x[0] * x[0])
    }
}

/// A mass on a hardening spring `k1 q + a q^3` to ground, and a Maxwell
/// element (spring `k2` in series with a damper `c`) whose damper
/// elongation `s` is an internal state; the input is a force `F` (N).
#[derive(Debug, Clone)]
pub(crate) struct Maxwell {
    pub(crate) m: f64,
    pub(crate) k1: f64,
    pub(crate) a: f64,
    pub(crate) k2: f64,
    pub(crate) c: f64,
}

impl Default for Maxwell {
    fn default() -> Self {
        Self {
            m: 2.0,
            k1: 1.0,
            a: 4.0,
            k2: 5.0,
            c: 0.5,
        }
    }
}

impl Model<1, 3, 1> for Maxwell {
    type Params = Maxwell;
    const NAME: &'static str = "Maxwell";
    const DOF_NAMES: [&'static str; 1] = ["x_m"];
    const STATE_NAMES: [&'static str; 3] = ["x_m", "x_m_dot", "s"];
    const INPUT_NAMES: [&'static str; 1] = ["force"];
    const PARAMS: &'static [ParamInfo] = &[];

    fn params(&self) -> &Self::Params {
        self
    }
    fn params_mut(&mut self) -> &mut Self::Params {
        self
    }
    fn param(&self, name: &str) -> Result<f64, ParamError> {
        param_of(
            &[
                ("m", self.m),
                ("k1", self.k1),
                ("a", self.a),
                ("k2", self.k2),
                ("c", self.c),
            ],
            name,
        )
    }
    fn set_param(&mut self, name: &str, value: f64) -> Result<(), ParamError> {
        check_finite(name, value)?;
        match name {
            "m" => self.m = value,
            "k1" => self.k1 = value,
            "a" => self.a = value,
            "k2" => self.k2 = value,
            "c" => self.c = value,
            _ => return Err(ParamError::unknown(name, &["m", "k1", "a", "k2", "c"])),
        }
        Ok(())
    }
    fn rhs(&self, x: &SVector<f64, 3>, u: &InputSample<1>) -> SVector<f64, 3> {
        let (q, v, s) = (x[0], x[1], x[2]);
        let spring = self.k1 * q + self.a * q * q * q;
        let series = self.k2 * (q - s);
        SVector::from([v, (u.value[0] - spring - series) / self.m, series / self.c])
    }
    fn jacobian(&self, x: &SVector<f64, 3>, _u: &InputSample<1>) -> SMatrix<f64, 3, 3> {
        let q = x[0];
        let dspring = self.k1 + 3.0 * self.a * q * q;
        SMatrix::<f64, 3, 3>::new(
            0.0,
            1.0,
            0.0,
            -(dspring + self.k2) / self.m,
            0.0,
            self.k2 / self.m,
            self.k2 / self.c,
            0.0,
            -self.k2 / self.c,
        )
    }
    fn input_jacobian(&self, _x: &SVector<f64, 3>, _u: &InputSample<1>) -> InputJacobian<3, 1> {
        InputJacobian {
            value: SVector::from([0.0, 1.0 / self.m, 0.0]),
            rate: SMatrix::zeros(),
        }
    }
    fn mass_matrix(&self, _x: &SVector<f64, 3>) -> SMatrix<f64, 1, 1> {
        SMatrix::from([[self.m]])
    }
    #[allow(non_snake_case)]
    fn linear_mck(&self, x: &SVector<f64, 3>, _u: &InputSample<1>) -> LinearMck<1> {
        let q = x[0];
        LinearMck {
            M: SMatrix::from([[self.m]]),
            C: SMatrix::zeros(),
            K: SMatrix::from([[self.k1 + 3.0 * self.a * q * q + self.k2]]),
        }
    }
    fn energy(&self, x: &SVector<f64, 3>, _u: &InputSample<1>) -> f64 {
        let (q, v, s) = (x[0], x[1], x[2]);
        0.5 * self.m * v * v
            + 0.5 * self.k1 * q * q
            + 0.25 * self.a * q.powi(4)
            + 0.5 * self.k2 * (q - s) * (q - s)
    }
}

/// `q'' = -atan(q) - 2`: the force never vanishes, so there is no
/// equilibrium anywhere.
#[derive(Debug, Clone, Copy)]
pub(crate) struct NoEquilibrium;

impl Model<1, 2, 0> for NoEquilibrium {
    type Params = NoEquilibrium;
    const NAME: &'static str = "NoEquilibrium";
    const DOF_NAMES: [&'static str; 1] = ["q"];
    const STATE_NAMES: [&'static str; 2] = ["q", "q_dot"];
    const INPUT_NAMES: [&'static str; 0] = [];
    const PARAMS: &'static [ParamInfo] = &[];

    fn params(&self) -> &Self::Params {
        self
    }
    fn params_mut(&mut self) -> &mut Self::Params {
        self
    }
    fn param(&self, name: &str) -> Result<f64, ParamError> {
        Err(ParamError::unknown(name, &[]))
    }
    fn set_param(&mut self, name: &str, _value: f64) -> Result<(), ParamError> {
        Err(ParamError::unknown(name, &[]))
    }
    fn rhs(&self, x: &SVector<f64, 2>, _u: &InputSample<0>) -> SVector<f64, 2> {
        SVector::from([x[1], -x[0].atan() - 2.0])
    }
    fn jacobian(&self, x: &SVector<f64, 2>, _u: &InputSample<0>) -> SMatrix<f64, 2, 2> {
        SMatrix::<f64, 2, 2>::new(0.0, 1.0, -1.0 / (1.0 + x[0] * x[0]), 0.0)
    }
    fn input_jacobian(&self, _x: &SVector<f64, 2>, _u: &InputSample<0>) -> InputJacobian<2, 0> {
        InputJacobian {
            value: SMatrix::zeros(),
            rate: SMatrix::zeros(),
        }
    }
    fn mass_matrix(&self, _x: &SVector<f64, 2>) -> SMatrix<f64, 1, 1> {
        SMatrix::from([[1.0]])
    }
    #[allow(non_snake_case)]
    fn linear_mck(&self, x: &SVector<f64, 2>, _u: &InputSample<0>) -> LinearMck<1> {
        LinearMck {
            M: SMatrix::from([[1.0]]),
            C: SMatrix::zeros(),
            K: SMatrix::from([[1.0 / (1.0 + x[0] * x[0])]]),
        }
    }
    fn energy(&self, x: &SVector<f64, 2>, _u: &InputSample<0>) -> f64 {
        0.5 * x[1] * x[1] + x[0] * x[0].atan() - 0.5 * (1.0 + x[0] * x[0]).ln() + 2.0 * x[0]
    }
}

/// `x'' + 0.2 x' + x = sqrt(1 - u^2)`: defined only while the input
/// stays within `|u| <= 1`; beyond, the right-hand side is NaN, which
/// stands for a forced response that leaves the model's range.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Fragile;

impl Model<1, 2, 1> for Fragile {
    type Params = Fragile;
    const NAME: &'static str = "Fragile";
    const DOF_NAMES: [&'static str; 1] = ["x"];
    const STATE_NAMES: [&'static str; 2] = ["x", "x_dot"];
    const INPUT_NAMES: [&'static str; 1] = ["u"];
    const PARAMS: &'static [ParamInfo] = &[];

    fn params(&self) -> &Self::Params {
        self
    }
    fn params_mut(&mut self) -> &mut Self::Params {
        self
    }
    fn param(&self, name: &str) -> Result<f64, ParamError> {
        Err(ParamError::unknown(name, &[]))
    }
    fn set_param(&mut self, name: &str, _value: f64) -> Result<(), ParamError> {
        Err(ParamError::unknown(name, &[]))
    }
    fn rhs(&self, x: &SVector<f64, 2>, u: &InputSample<1>) -> SVector<f64, 2> {
        let uu = u.value[0];
        SVector::from([x[1], -x[0] - 0.2 * x[1] + (1.0 - uu * uu).sqrt()])
    }
    fn jacobian(&self, _x: &SVector<f64, 2>, _u: &InputSample<1>) -> SMatrix<f64, 2, 2> {
        SMatrix::<f64, 2, 2>::new(0.0, 1.0, -1.0, -0.2)
    }
    fn input_jacobian(&self, _x: &SVector<f64, 2>, u: &InputSample<1>) -> InputJacobian<2, 1> {
        let uu = u.value[0];
        InputJacobian {
            value: SVector::from([0.0, -uu / (1.0 - uu * uu).sqrt()]),
            rate: SMatrix::zeros(),
        }
    }
    fn mass_matrix(&self, _x: &SVector<f64, 2>) -> SMatrix<f64, 1, 1> {
        SMatrix::from([[1.0]])
    }
    #[allow(non_snake_case)]
    fn linear_mck(&self, _x: &SVector<f64, 2>, _u: &InputSample<1>) -> LinearMck<1> {
        LinearMck {
            M: SMatrix::from([[1.0]]),
            C: SMatrix::from([[0.2]]),
            K: SMatrix::from([[1.0]]),
        }
    }
    fn energy(&self, x: &SVector<f64, 2>, _u: &InputSample<1>) -> f64 {
        0.5 * (x[1] * x[1] + x[0] * x[0])
    }
}

/// Bounce `z_c` driven by a force per unit mass `u` (m/s^2) and roll
/// `theta_c` excited only parametrically through `alpha3 z theta`, the
/// form of the paper's Eq. 16:
/// `z'' + 2 zeta1 w1 z' + w1^2 z + alpha1 z^2 + alpha2 theta^2 = u`,
/// `theta'' + 2 zeta2 w2 theta' + w2^2 theta + alpha3 z theta = 0`.
/// `theta = theta' = 0` is an invariant manifold.
#[derive(Debug, Clone)]
pub(crate) struct ParametricPair {
    pub(crate) w1: f64,
    pub(crate) zeta1: f64,
    pub(crate) w2: f64,
    pub(crate) zeta2: f64,
    pub(crate) alpha1: f64,
    pub(crate) alpha2: f64,
    pub(crate) alpha3: f64,
}

impl ParametricPair {
    fn pairs(&self) -> [(&'static str, f64); 7] {
        [
            ("w1", self.w1),
            ("zeta1", self.zeta1),
            ("w2", self.w2),
            ("zeta2", self.zeta2),
            ("alpha1", self.alpha1),
            ("alpha2", self.alpha2),
            ("alpha3", self.alpha3),
        ]
    }
}

impl Model<2, 4, 1> for ParametricPair {
    type Params = ParametricPair;
    const NAME: &'static str = "ParametricPair";
    const DOF_NAMES: [&'static str; 2] = ["z_c", "theta_c"];
    const STATE_NAMES: [&'static str; 4] = ["z_c", "theta_c", "z_c_dot", "theta_c_dot"];
    const INPUT_NAMES: [&'static str; 1] = ["force_per_mass"];
    const PARAMS: &'static [ParamInfo] = &[];

    fn params(&self) -> &Self::Params {
        self
    }
    fn params_mut(&mut self) -> &mut Self::Params {
        self
    }
    fn param(&self, name: &str) -> Result<f64, ParamError> {
        param_of(&self.pairs(), name)
    }
    fn set_param(&mut self, name: &str, value: f64) -> Result<(), ParamError> {
        check_finite(name, value)?;
        let slot = match name {
            "w1" => &mut self.w1,
            "zeta1" => &mut self.zeta1,
            "w2" => &mut self.w2,
            "zeta2" => &mut self.zeta2,
            "alpha1" => &mut self.alpha1,
            "alpha2" => &mut self.alpha2,
            "alpha3" => &mut self.alpha3,
            _ => {
                let names: Vec<&str> = self.pairs().iter().map(|(n, _)| *n).collect();
                return Err(ParamError::unknown(name, &names));
            }
        };
        *slot = value;
        Ok(())
    }
    fn rhs(&self, x: &SVector<f64, 4>, u: &InputSample<1>) -> SVector<f64, 4> {
        let (z, th, zd, thd) = (x[0], x[1], x[2], x[3]);
        let zdd = u.value[0]
            - 2.0 * self.zeta1 * self.w1 * zd
            - self.w1 * self.w1 * z
            - self.alpha1 * z * z
            - self.alpha2 * th * th;
        let thdd =
            -2.0 * self.zeta2 * self.w2 * thd - self.w2 * self.w2 * th - self.alpha3 * z * th;
        SVector::from([zd, thd, zdd, thdd])
    }
    fn jacobian(&self, x: &SVector<f64, 4>, _u: &InputSample<1>) -> SMatrix<f64, 4, 4> {
        let (z, th) = (x[0], x[1]);
        SMatrix::<f64, 4, 4>::new(
            0.0,
            0.0,
            1.0,
            0.0,
            0.0,
            0.0,
            0.0,
            1.0,
            -self.w1 * self.w1 - 2.0 * self.alpha1 * z,
            -2.0 * self.alpha2 * th,
            -2.0 * self.zeta1 * self.w1,
            0.0,
            -self.alpha3 * th,
            -self.w2 * self.w2 - self.alpha3 * z,
            0.0,
            -2.0 * self.zeta2 * self.w2,
        )
    }
    fn input_jacobian(&self, _x: &SVector<f64, 4>, _u: &InputSample<1>) -> InputJacobian<4, 1> {
        InputJacobian {
            value: SVector::from([0.0, 0.0, 1.0, 0.0]),
            rate: SMatrix::zeros(),
        }
    }
    fn mass_matrix(&self, _x: &SVector<f64, 4>) -> SMatrix<f64, 2, 2> {
        SMatrix::identity()
    }
    #[allow(non_snake_case)]
    fn linear_mck(&self, x: &SVector<f64, 4>, _u: &InputSample<1>) -> LinearMck<2> {
        let (z, th) = (x[0], x[1]);
        LinearMck {
            M: SMatrix::identity(),
            C: SMatrix::<f64, 2, 2>::new(
                2.0 * self.zeta1 * self.w1,
                0.0,
                0.0,
                2.0 * self.zeta2 * self.w2,
            ),
            K: SMatrix::<f64, 2, 2>::new(
                self.w1 * self.w1 + 2.0 * self.alpha1 * z,
                2.0 * self.alpha2 * th,
                self.alpha3 * th,
                self.w2 * self.w2 + self.alpha3 * z,
            ),
        }
    }
    fn energy(&self, x: &SVector<f64, 4>, _u: &InputSample<1>) -> f64 {
        let (z, th, zd, thd) = (x[0], x[1], x[2], x[3]);
        0.5 * (zd * zd + thd * thd + self.w1 * self.w1 * z * z + self.w2 * self.w2 * th * th)
    }
}
