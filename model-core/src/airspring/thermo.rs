//! The gas dynamics: the orifice flow law (Eqs. 4-6) and the air spring as
//! a [`Model`] with analytic Jacobians.

use nalgebra::{SMatrix, SVector};

use super::{check_param, AirSpringError, AirSpringParams, GasModel, PARAM_INFO};
use crate::error::ParamError;
use crate::model::{InputJacobian, InputSample, LinearMck, Model, ParamInfo};

/// Flow coefficient `C_q(r)` of Eq. 6 at the pressure ratio
/// `r = p_d / p_u` (dimensionless), with the garbled fifth coefficient read
/// as `4.6001`:
///
/// ```text
/// C_q = 0.8414 - 0.1002 r + 0.8415 r^2 - 3.9 r^3 + 4.6001 r^4 - 1.6827 r^5
/// ```
///
/// `C_q(1) = 0.6001`, `C_q(0.546) = 0.7299`.
pub fn flow_coefficient(r: f64) -> f64 {
    flow_coefficient_with_slope(r).0
}

/// `C_q(r)` and `dC_q/dr`.
fn flow_coefficient_with_slope(r: f64) -> (f64, f64) {
    const C: [f64; 6] = [0.8414, -0.1002, 0.8415, -3.9, 4.6001, -1.6827];
    let mut value = 0.0;
    let mut slope = 0.0;
    for c in C.iter().rev() {
        slope = slope * r + value;
        value = value * r + c;
    }
    (value, slope)
}

/// The orifice's dimensionless flow function `Psi(r)`, `r = p_d / p_u`, with
/// `Q = A p_u Psi(r) / sqrt(R T_u)`:
///
/// ```text
/// r <= 0.546:         Psi = C_q(r) sqrt(mu (2 / (mu + 1))^((mu + 1)/(mu - 1)))   (Eq. 4)
/// 0.546 < r <= 1 - e: Psi = C_q(r) sqrt(2 mu / (mu - 1) (r^(2/mu) - r^((mu+1)/mu)))  (Eq. 5)
/// 1 - e < r <= 1:     Psi = a s + b s^3,  s = 1 - r                 (regularized)
/// ```
///
/// `a`, `b` match Eq. 5's value and slope at `s = e` (the band
/// `e` = `flow_linear_band`): with `P = Psi(1 - e)` and `S = -Psi'(1 - e)`,
/// `a = (3 P / e - S) / 2`, `b = (S - P / e) / (2 e^2)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlowLaw {
    mu: f64,
    band: f64,
    psi_choked: f64,
    k: f64,
    a: f64,
    b: f64,
}

/// An orifice mass flow and its partial derivatives.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MassFlow {
    /// Mass flow from the main chamber to the reservoir (kg/s).
    pub q: f64,
    /// `dQ / dp_b` (kg/(s Pa)).
    pub dq_dp_main: f64,
    /// `dQ / dp_f` (kg/(s Pa)).
    pub dq_dp_res: f64,
    /// `dQ / dT_b` (kg/(s K)).
    pub dq_dt_main: f64,
    /// `dQ / dT_f` (kg/(s K)).
    pub dq_dt_res: f64,
    /// True when the main chamber is upstream (`p_b >= p_f`).
    pub from_main: bool,
}

impl FlowLaw {
    /// The critical pressure ratio of Eqs. 4-5 (dimensionless).
    pub const CRITICAL_RATIO: f64 = 0.546;

    /// The flow law for the ratio of specific heats `mu` (> 1) and the
    /// regularization band `band` (in `(0, 0.1]`).
    ///
    /// # Errors
    /// [`ParamError::Invalid`] or [`ParamError::NonFinite`] when either is
    /// out of range.
    pub fn new(mu: f64, band: f64) -> Result<Self, ParamError> {
        check_param("heat_capacity_ratio", mu)?;
        check_param("flow_linear_band", band)?;
        Ok(Self::new_unchecked(mu, band))
    }

    fn new_unchecked(mu: f64, band: f64) -> Self {
        let psi_choked = (mu * (2.0 / (mu + 1.0)).powf((mu + 1.0) / (mu - 1.0))).sqrt();
        let mut law = Self {
            mu,
            band,
            psi_choked,
            k: 2.0 * mu / (mu - 1.0),
            a: 0.0,
            b: 0.0,
        };
        let (p, dp_dr) = law.psi_unregularized(1.0 - band);
        let s = -dp_dr;
        law.a = 0.5 * (3.0 * p / band - s);
        law.b = (s - p / band) / (2.0 * band * band);
        law
    }

    /// `Psi` of Eqs. 4-5 without the regularization, and `dPsi/dr`.
    fn psi_unregularized(&self, r: f64) -> (f64, f64) {
        let (cq, dcq) = flow_coefficient_with_slope(r);
        if r <= Self::CRITICAL_RATIO {
            return (cq * self.psi_choked, dcq * self.psi_choked);
        }
        let e1 = 2.0 / self.mu;
        let e2 = (self.mu + 1.0) / self.mu;
        let phi = r.powf(e1) - r.powf(e2);
        let dphi = e1 * r.powf(e1 - 1.0) - e2 * r.powf(e2 - 1.0);
        let root = (self.k * phi).max(0.0).sqrt();
        if root == 0.0 {
            return (0.0, 0.0);
        }
        (cq * root, dcq * root + cq * self.k * dphi / (2.0 * root))
    }

    /// `Psi(r)` and `dPsi/dr` for `r` in `[0, 1]` (clamped).
    pub fn psi(&self, r: f64) -> (f64, f64) {
        let r = r.clamp(0.0, 1.0);
        let s = 1.0 - r;
        if s < self.band {
            (
                self.a * s + self.b * s * s * s,
                -(self.a + 3.0 * self.b * s * s),
            )
        } else {
            self.psi_unregularized(r)
        }
    }

    /// Mass flow (kg/s) through an orifice of area `area` (m^2) from the
    /// main chamber at `p_b` (Pa), `t_b` (K) to the reservoir at `p_f`,
    /// `t_f`, negative when the reservoir is upstream, with its partial
    /// derivatives. Non-physical states (a pressure or temperature not
    /// positive upstream) give no flow.
    pub fn mass_flow(
        &self,
        area: f64,
        gas_constant: f64,
        p_b: f64,
        t_b: f64,
        p_f: f64,
        t_f: f64,
    ) -> MassFlow {
        let from_main = p_b >= p_f;
        let (p_u, t_u, p_d) = if from_main {
            (p_b, t_b, p_f)
        } else {
            (p_f, t_f, p_b)
        };
        if area <= 0.0 || p_u <= 0.0 || t_u <= 0.0 {
            return MassFlow {
                from_main,
                ..MassFlow::default()
            };
        }
        let r = p_d / p_u;
        let (psi, dpsi) = self.psi(r);
        let (dpsi_r, in_range) = if (0.0..=1.0).contains(&r) {
            (dpsi, true)
        } else {
            (0.0, false)
        };
        let g = area / (gas_constant * t_u).sqrt();
        let q = g * p_u * psi;
        let dq_dpu = g * (psi - if in_range { r * dpsi_r } else { 0.0 });
        let dq_dpd = g * dpsi_r;
        let dq_dtu = -0.5 * q / t_u;
        if from_main {
            MassFlow {
                q,
                dq_dp_main: dq_dpu,
                dq_dp_res: dq_dpd,
                dq_dt_main: dq_dtu,
                dq_dt_res: 0.0,
                from_main,
            }
        } else {
            MassFlow {
                q: -q,
                dq_dp_main: -dq_dpd,
                dq_dp_res: -dq_dpu,
                dq_dt_main: 0.0,
                dq_dt_res: -dq_dtu,
                from_main,
            }
        }
    }
}

/// The thermodynamic air spring as a [`Model`]`<0, 4, 1>`: states
/// `[m_main (kg), T_main (K), m_res (kg), T_res (K)]`, input the
/// compression `z` (m) with its rate. Equations and choices in the
/// [module docs](super).
///
/// [`Model::jacobian`] and [`Model::input_jacobian`] are analytic (checked
/// against finite differences in the tests). Valid for deflections with
/// a positive main volume, `|z| < V_b0 / A_0` (0.275 m by default).
///
/// The named parameters (`PARAMS`, [`Model::param`]) are the `f64` fields
/// of [`AirSpringParams`]; the gas model is chosen through the parameter
/// struct.
#[derive(Debug, Clone, PartialEq)]
pub struct AirSpring {
    params: AirSpringParams,
}

/// Intermediate quantities of one evaluation.
struct Eval {
    rhs: SVector<f64, 4>,
    jac: SMatrix<f64, 4, 4>,
    du: SVector<f64, 4>,
    du_rate: SVector<f64, 4>,
}

impl Default for AirSpring {
    /// Table 1's air spring (the defaults are valid by construction).
    fn default() -> Self {
        Self {
            params: AirSpringParams::default(),
        }
    }
}

impl AirSpring {
    /// An air spring with checked parameters.
    ///
    /// # Errors
    /// [`AirSpringError::Param`] for a parameter out of range (see
    /// [`AirSpringParams::validate`]).
    pub fn new(params: AirSpringParams) -> Result<Self, AirSpringError> {
        params.validate()?;
        Ok(Self { params })
    }

    /// The equilibrium at zero deflection: both chambers at the static
    /// pressure and the ambient temperature, `m = p_0 V / (R T_amb)`.
    pub fn static_state(&self) -> SVector<f64, 4> {
        let p = &self.params;
        let p0 = p.static_pressure();
        let t0 = p.ambient_temperature;
        let rt = p.gas_constant * t0;
        SVector::from([
            p0 * p.volume_main / rt,
            t0,
            p0 * p.volume_reservoir / rt,
            t0,
        ])
    }

    /// Effective area `A(z)` (m^2) at the compression `z` (m).
    pub fn effective_area(&self, z: f64) -> f64 {
        self.params.area + self.params.area_rate * z
    }

    /// Main chamber volume `V_b(z) = V_b0 - A_0 z - (dA/dz) z^2 / 2` (m^3).
    pub fn volume_main(&self, z: f64) -> f64 {
        let p = &self.params;
        p.volume_main - p.area * z - 0.5 * p.area_rate * z * z
    }

    /// Absolute pressures `(p_b, p_f)` (Pa) of the state `x` at the
    /// compression `z` (m).
    pub fn pressures(&self, x: &SVector<f64, 4>, z: f64) -> (f64, f64) {
        let r = self.params.gas_constant;
        (
            x[0] * r * x[1] / self.volume_main(z),
            x[2] * r * x[3] / self.params.volume_reservoir,
        )
    }

    /// Force on the car body `F = A(z) (p_b - p_atm)` (N, positive pushing
    /// car body and bogie apart) of the state `x` with input `u`.
    pub fn force(&self, x: &SVector<f64, 4>, u: &InputSample<1>) -> f64 {
        let z = u.value[0];
        let (p_b, _) = self.pressures(x, z);
        self.effective_area(z) * (p_b - self.params.atmospheric_pressure)
    }

    /// Orifice mass flow from the main chamber to the reservoir (kg/s) of
    /// the state `x` at the compression `z` (m), with its derivatives.
    pub fn mass_flow(&self, x: &SVector<f64, 4>, z: f64) -> MassFlow {
        let p = &self.params;
        let (p_b, p_f) = self.pressures(x, z);
        FlowLaw::new_unchecked(p.heat_capacity_ratio, p.flow_linear_band).mass_flow(
            p.orifice_area(),
            p.gas_constant,
            p_b,
            x[1],
            p_f,
            x[3],
        )
    }

    /// Thermal time constants `m c_v / (h S)` (s) of the main chamber and
    /// the reservoir at the static state: 2.3 s and 3.7 s by default.
    /// Infinite without heat transfer (`h S = 0`) and with
    /// [`GasModel::Polytropic`], which has no thermal state.
    pub fn thermal_time_constants(&self) -> (f64, f64) {
        let p = &self.params;
        if p.gas == GasModel::Polytropic {
            return (f64::INFINITY, f64::INFINITY);
        }
        let x = self.static_state();
        let tau = |m: f64, s: f64| {
            let hs = p.heat_transfer_coefficient * s;
            if hs > 0.0 {
                m * p.cv() / hs
            } else {
                f64::INFINITY
            }
        };
        (
            tau(x[0], p.heat_area_main),
            tau(x[2], p.heat_area_reservoir),
        )
    }

    /// The larger finite one of [`AirSpring::thermal_time_constants`] (s),
    /// `0` when neither is finite.
    pub fn slowest_thermal_time_constant(&self) -> f64 {
        let (a, b) = self.thermal_time_constants();
        [a, b]
            .into_iter()
            .filter(|t| t.is_finite())
            .fold(0.0, f64::max)
    }

    /// Total gas mass `m_b + m_f` (kg).
    pub fn gas_mass(x: &SVector<f64, 4>) -> f64 {
        x[0] + x[2]
    }

    fn eval(&self, x: &SVector<f64, 4>, u: &InputSample<1>) -> Eval {
        let p = &self.params;
        let (m_b, t_b, m_f, t_f) = (x[0], x[1], x[2], x[3]);
        let z = u.value[0];
        let zd = u.rate[0];
        let cv = p.cv();
        let cp = p.heat_capacity_ratio * cv;
        let a_z = self.effective_area(z);
        let v_b = self.volume_main(z);
        let vd_b = -a_z * zd;
        let (p_b, p_f) = self.pressures(x, z);
        let flow = self.mass_flow(x, z);
        let q = flow.q;

        // Gradients with respect to [m_b, T_b, m_f, T_f] and z.
        let dpb = SVector::<f64, 4>::from([p_b / m_b, p_b / t_b, 0.0, 0.0]);
        let dpf = SVector::<f64, 4>::from([0.0, 0.0, p_f / m_f, p_f / t_f]);
        let dpb_dz = p_b * a_z / v_b;
        let dq = dpb * flow.dq_dp_main
            + dpf * flow.dq_dp_res
            + SVector::<f64, 4>::from([0.0, flow.dq_dt_main, 0.0, flow.dq_dt_res]);
        let dq_dz = flow.dq_dp_main * dpb_dz;
        let e = |i: usize| SVector::<f64, 4>::from_fn(|k, _| if k == i { 1.0 } else { 0.0 });

        let mut rhs = SVector::<f64, 4>::zeros();
        let mut jac = SMatrix::<f64, 4, 4>::zeros();
        let mut du = SVector::<f64, 4>::zeros();
        let mut du_rate = SVector::<f64, 4>::zeros();

        rhs[0] = -q;
        rhs[2] = q;
        jac.set_row(0, &(-dq).transpose());
        jac.set_row(2, &dq.transpose());
        du[0] = -dq_dz;
        du[2] = dq_dz;

        match p.gas {
            GasModel::EnergyBalance => {
                let (t_s, dts) = if flow.from_main {
                    (t_b, e(1))
                } else {
                    (t_f, e(3))
                };
                let hb = p.heat_transfer_coefficient * p.heat_area_main;
                let hf = p.heat_transfer_coefficient * p.heat_area_reservoir;
                let t_amb = p.ambient_temperature;

                let n_b = -q * (cp * t_s - cv * t_b) - p_b * vd_b + hb * (t_amb - t_b);
                let dn_b = -dq * (cp * t_s - cv * t_b)
                    - (dts * cp - e(1) * cv) * q
                    - dpb * vd_b
                    - e(1) * hb;
                let n_f = q * (cp * t_s - cv * t_f) + hf * (t_amb - t_f);
                let dn_f = dq * (cp * t_s - cv * t_f) + (dts * cp - e(3) * cv) * q - e(3) * hf;

                rhs[1] = n_b / (m_b * cv);
                rhs[3] = n_f / (m_f * cv);
                jac.set_row(1, &(dn_b / (m_b * cv) - e(0) * (rhs[1] / m_b)).transpose());
                jac.set_row(3, &(dn_f / (m_f * cv) - e(2) * (rhs[3] / m_f)).transpose());

                // dV_b'/dz = -(dA/dz) z', dV_b'/dz' = -A(z).
                let dn_b_dz =
                    -dq_dz * (cp * t_s - cv * t_b) - dpb_dz * vd_b + p_b * p.area_rate * zd;
                let dn_f_dz = dq_dz * (cp * t_s - cv * t_f);
                du[1] = dn_b_dz / (m_b * cv);
                du[3] = dn_f_dz / (m_f * cv);
                du_rate[1] = p_b * a_z / (m_b * cv);
            }
            GasModel::Polytropic => {
                let n1 = p.polytropic_exponent - 1.0;
                let g_b = -q / m_b - vd_b / v_b;
                let dg_b = -dq / m_b + e(0) * (q / (m_b * m_b));
                let g_f = q / m_f;
                let dg_f = dq / m_f - e(2) * (q / (m_f * m_f));
                rhs[1] = n1 * t_b * g_b;
                rhs[3] = n1 * t_f * g_f;
                jac.set_row(1, &((e(1) * g_b + dg_b * t_b) * n1).transpose());
                jac.set_row(3, &((e(3) * g_f + dg_f * t_f) * n1).transpose());

                // dV_b/dz = -A(z).
                let dg_b_dz = -dq_dz / m_b + p.area_rate * zd / v_b - vd_b * a_z / (v_b * v_b);
                du[1] = n1 * t_b * dg_b_dz;
                du[3] = n1 * t_f * dq_dz / m_f;
                du_rate[1] = n1 * t_b * a_z / v_b;
            }
        }
        Eval {
            rhs,
            jac,
            du,
            du_rate,
        }
    }
}

impl Model<0, 4, 1> for AirSpring {
    type Params = AirSpringParams;

    const NAME: &'static str = "AirSpring";
    const DOF_NAMES: [&'static str; 0] = [];
    const STATE_NAMES: [&'static str; 4] = ["m_main", "T_main", "m_res", "T_res"];
    const INPUT_NAMES: [&'static str; 1] = ["z"];
    const PARAMS: &'static [ParamInfo] = PARAM_INFO;

    fn params(&self) -> &AirSpringParams {
        &self.params
    }

    /// Mutable parameters. Values set through this reference are not
    /// checked; [`Model::set_param`] and [`AirSpring::new`] check them.
    fn params_mut(&mut self) -> &mut AirSpringParams {
        &mut self.params
    }

    fn param(&self, name: &str) -> Result<f64, ParamError> {
        PARAM_INFO
            .iter()
            .position(|i| i.name == name)
            .map(|k| self.params.values()[k])
            .ok_or_else(|| ParamError::unknown(name, &param_names()))
    }

    fn set_param(&mut self, name: &str, value: f64) -> Result<(), ParamError> {
        if !PARAM_INFO.iter().any(|i| i.name == name) {
            return Err(ParamError::unknown(name, &param_names()));
        }
        check_param(name, value)?;
        if let Some(field) = self.params.field_mut(name) {
            *field = value;
        }
        Ok(())
    }

    fn rhs(&self, x: &SVector<f64, 4>, u: &InputSample<1>) -> SVector<f64, 4> {
        self.eval(x, u).rhs
    }

    fn jacobian(&self, x: &SVector<f64, 4>, u: &InputSample<1>) -> SMatrix<f64, 4, 4> {
        self.eval(x, u).jac
    }

    fn input_jacobian(&self, x: &SVector<f64, 4>, u: &InputSample<1>) -> InputJacobian<4, 1> {
        let e = self.eval(x, u);
        InputJacobian {
            value: e.du,
            rate: e.du_rate,
        }
    }

    /// No mechanical DOF: an empty matrix.
    fn mass_matrix(&self, _x: &SVector<f64, 4>) -> SMatrix<f64, 0, 0> {
        SMatrix::zeros()
    }

    /// No mechanical DOF: empty matrices.
    fn linear_mck(&self, _x: &SVector<f64, 4>, _u: &InputSample<1>) -> LinearMck<0> {
        LinearMck {
            M: SMatrix::zeros(),
            C: SMatrix::zeros(),
            K: SMatrix::zeros(),
        }
    }

    /// Internal energy of the gas `c_v (m_b T_b + m_f T_f)` (J), the air
    /// spring's stored energy up to a constant.
    fn energy(&self, x: &SVector<f64, 4>, _u: &InputSample<1>) -> f64 {
        self.params.cv() * (x[0] * x[1] + x[2] * x[3])
    }
}

fn param_names() -> Vec<&'static str> {
    PARAM_INFO.iter().map(|i| i.name).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs().max(1e-300)
    }

    #[test]
    fn eq6_flow_coefficient_values() {
        assert!((flow_coefficient(1.0) - 0.6001).abs() < 1e-12);
        assert!((flow_coefficient(0.0) - 0.8414).abs() < 1e-12);
        let r: f64 = 0.546;
        let direct = 0.8414 - 0.1002 * r + 0.8415 * r.powi(2) - 3.9 * r.powi(3)
            + 4.6001 * r.powi(4)
            - 1.6827 * r.powi(5);
        assert!((flow_coefficient(r) - direct).abs() < 1e-14);
        let h = 1e-6;
        let (_, slope) = flow_coefficient_with_slope(0.7);
        let fd = (flow_coefficient(0.7 + h) - flow_coefficient(0.7 - h)) / (2.0 * h);
        assert!((slope - fd).abs() < 1e-8);
    }

    #[test]
    fn flow_function_is_continuous_with_a_continuous_slope_at_the_band_edge() {
        let law = FlowLaw::new(1.4, 1e-4).unwrap_or_else(|e| panic!("{e}"));
        let r = 1.0 - 1e-4;
        let inner = (law.a * 1e-4 + law.b * 1e-12, -(law.a + 3.0 * law.b * 1e-8));
        let outer = law.psi_unregularized(r);
        assert!(rel(inner.0, outer.0) < 1e-12);
        assert!(rel(inner.1, outer.1) < 1e-9);
        // Monotone and zero at r = 1.
        assert_eq!(law.psi(1.0).0, 0.0);
        assert!(law.psi(1.0).1 < 0.0);
        // Close to the incompressible limit C_q sqrt(2 s) outside the band.
        let s: f64 = 1e-3;
        let psi = law.psi(1.0 - s).0;
        assert!(rel(psi, flow_coefficient(1.0 - s) * (2.0 * s).sqrt()) < 2e-3);
    }

    #[test]
    fn flow_derivatives_match_finite_differences() {
        let law = FlowLaw::new(1.4, 1e-4).unwrap_or_else(|e| panic!("{e}"));
        let area = 1.5e-4;
        for &(pb, tb, pf, tf) in &[
            (8.0e5, 295.0, 7.7e5, 290.0),
            (7.7e5, 295.0, 8.0e5, 290.0),
            (7.88e5, 293.0, 7.8799e5, 293.5),
            (3.0e5, 300.0, 8.0e5, 290.0),
        ] {
            let f = law.mass_flow(area, 287.0, pb, tb, pf, tf);
            let q = |pb, tb, pf, tf| law.mass_flow(area, 287.0, pb, tb, pf, tf).q;
            let hp = 1e-3;
            let ht = 1e-5;
            let fd = [
                (q(pb + hp, tb, pf, tf) - q(pb - hp, tb, pf, tf)) / (2.0 * hp),
                (q(pb, tb, pf + hp, tf) - q(pb, tb, pf - hp, tf)) / (2.0 * hp),
                (q(pb, tb + ht, pf, tf) - q(pb, tb - ht, pf, tf)) / (2.0 * ht),
                (q(pb, tb, pf, tf + ht) - q(pb, tb, pf, tf - ht)) / (2.0 * ht),
            ];
            let an = [f.dq_dp_main, f.dq_dp_res, f.dq_dt_main, f.dq_dt_res];
            for (a, d) in an.iter().zip(fd) {
                assert!((a - d).abs() <= 1e-6 * a.abs().max(1e-12), "{a:e} vs {d:e}");
            }
        }
    }

    fn check_jacobians(spring: &AirSpring, x: SVector<f64, 4>, u: InputSample<1>) {
        let j = spring.jacobian(&x, &u);
        let ij = spring.input_jacobian(&x, &u);
        for k in 0..4 {
            let h = 1e-7 * x[k].abs();
            let mut xp = x;
            let mut xm = x;
            xp[k] += h;
            xm[k] -= h;
            let fd = (spring.rhs(&xp, &u) - spring.rhs(&xm, &u)) / (2.0 * h);
            for i in 0..4 {
                let scale = j.column(k).abs().max().max(1e-9);
                assert!(
                    (j[(i, k)] - fd[i]).abs() < 1e-5 * scale,
                    "d f{i} / d x{k}: {} vs {}",
                    j[(i, k)],
                    fd[i]
                );
            }
        }
        let h = 1e-7;
        let shift = |dz: f64, dzd: f64| {
            let mut v = u;
            v.value[0] += dz;
            v.rate[0] += dzd;
            spring.rhs(&x, &v)
        };
        let fd_z = (shift(h, 0.0) - shift(-h, 0.0)) / (2.0 * h);
        let fd_zd = (shift(0.0, h) - shift(0.0, -h)) / (2.0 * h);
        for i in 0..4 {
            let s1 = ij.value.abs().max().max(1e-9);
            let s2 = ij.rate.abs().max().max(1e-9);
            assert!((ij.value[i] - fd_z[i]).abs() < 1e-5 * s1, "d f{i}/dz");
            assert!((ij.rate[i] - fd_zd[i]).abs() < 1e-5 * s2, "d f{i}/dz'");
        }
    }

    #[test]
    fn analytic_jacobians_match_finite_differences() {
        for gas in [GasModel::EnergyBalance, GasModel::Polytropic] {
            let spring = AirSpring::new(AirSpringParams {
                gas,
                ..AirSpringParams::default()
            })
            .unwrap_or_else(|e| panic!("{e}"));
            let x0 = spring.static_state();
            // Main chamber above, then below the reservoir pressure; and one
            // state inside the linearized band.
            for (dm, dt, z, zd) in [
                (0.01, 3.0, 0.01, 0.1),
                (-0.01, -2.0, -0.015, -0.2),
                (5e-5, 0.0, 0.0, 0.05),
            ] {
                let x = SVector::from([x0[0] * (1.0 + dm), x0[1] + dt, x0[2], x0[3] - 0.5 * dt]);
                check_jacobians(&spring, x, InputSample::new([z].into(), [zd].into()));
            }
        }
    }

    #[test]
    fn parameters_by_name() {
        let mut spring =
            AirSpring::new(AirSpringParams::default()).unwrap_or_else(|e| panic!("{e}"));
        let d = AirSpringParams::default();
        for (info, v) in PARAM_INFO.iter().zip(d.values()) {
            assert_eq!(spring.param(info.name), Ok(v), "{}", info.name);
            assert!(rel(info.default, v) < 1e-12, "{}", info.name);
        }
        assert_eq!(spring.set_param("orifice_diameter", 0.02), Ok(()));
        assert_eq!(spring.params().orifice_diameter, 0.02);
        assert!(matches!(
            spring.set_param("area", -1.0),
            Err(ParamError::Invalid { .. })
        ));
        assert!(matches!(
            spring.set_param("area", f64::NAN),
            Err(ParamError::NonFinite { .. })
        ));
        assert!(matches!(
            spring.param("volume"),
            Err(ParamError::Unknown { .. })
        ));
        assert!(AirSpring::new(AirSpringParams {
            flow_linear_band: 0.5,
            ..d
        })
        .is_err());
    }
}
