//! The damped Mathieu oscillator under a static load, written by hand,
//! shared by the invariant and threshold tests: its monodromy is the
//! Mathieu equation's whatever the load, so its threshold is Hill's
//! boundary ([`super::hill`]).

use model_core::nalgebra::{SMatrix, SVector};
use model_core::{InputJacobian, InputSample, LinearMck, Model, ParamError, ParamInfo};

/// `x'' + 2 zeta w0 x' + w0^2 (1 + u) x = w0^2 load`, defined for
/// `|u| <= u_max` (its right-hand side is NaN beyond; `f64::INFINITY`
/// for everywhere).
#[derive(Debug, Clone, Copy)]
pub struct LoadedMathieu {
    pub w0: f64,
    pub zeta: f64,
    pub load: f64,
    pub u_max: f64,
}

impl LoadedMathieu {
    /// `x''` at `(x, x', u)`.
    pub fn acceleration(&self, x: f64, v: f64, u: f64) -> f64 {
        let w2 = self.w0 * self.w0;
        w2 * self.load - 2.0 * self.zeta * self.w0 * v - w2 * (1.0 + u) * x
    }
}

impl Model<1, 2, 1> for LoadedMathieu {
    type Params = Self;
    const NAME: &'static str = "LoadedMathieu";
    const DOF_NAMES: [&'static str; 1] = ["x"];
    const STATE_NAMES: [&'static str; 2] = ["x", "x_dot"];
    const INPUT_NAMES: [&'static str; 1] = ["u"];
    const PARAMS: &'static [ParamInfo] = &[];

    fn params(&self) -> &Self {
        self
    }
    fn params_mut(&mut self) -> &mut Self {
        self
    }
    fn param(&self, name: &str) -> Result<f64, ParamError> {
        Err(ParamError::unknown(name, &[]))
    }
    fn set_param(&mut self, name: &str, _value: f64) -> Result<(), ParamError> {
        Err(ParamError::unknown(name, &[]))
    }
    fn rhs(&self, x: &SVector<f64, 2>, u: &InputSample<1>) -> SVector<f64, 2> {
        let u = u.value[0];
        if u.abs() > self.u_max {
            return SVector::from([f64::NAN, f64::NAN]);
        }
        SVector::from([x[1], self.acceleration(x[0], x[1], u)])
    }
    fn jacobian(&self, _x: &SVector<f64, 2>, u: &InputSample<1>) -> SMatrix<f64, 2, 2> {
        let w2 = self.w0 * self.w0;
        SMatrix::from_row_slice(&[
            0.0,
            1.0,
            -w2 * (1.0 + u.value[0]),
            -2.0 * self.zeta * self.w0,
        ])
    }
    fn input_jacobian(&self, x: &SVector<f64, 2>, _u: &InputSample<1>) -> InputJacobian<2, 1> {
        InputJacobian {
            value: SMatrix::from([[0.0, -self.w0 * self.w0 * x[0]]]),
            rate: SMatrix::zeros(),
        }
    }
    fn mass_matrix(&self, _x: &SVector<f64, 2>) -> SMatrix<f64, 1, 1> {
        SMatrix::identity()
    }
    #[allow(non_snake_case)]
    fn linear_mck(&self, _x: &SVector<f64, 2>, u: &InputSample<1>) -> LinearMck<1> {
        LinearMck {
            M: SMatrix::identity(),
            C: SMatrix::from([[2.0 * self.zeta * self.w0]]),
            K: SMatrix::from([[self.w0 * self.w0 * (1.0 + u.value[0])]]),
        }
    }
    fn energy(&self, x: &SVector<f64, 2>, _u: &InputSample<1>) -> f64 {
        0.5 * x[1] * x[1] + 0.5 * self.w0 * self.w0 * x[0] * x[0]
    }
}
