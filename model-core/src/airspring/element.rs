//! The thermodynamic air spring as a stateful force element of a vehicle
//! model (`vehicle_model!`'s `externals` and `stateful(..)`).
//!
//! The vehicle's deflection `d` is the extension of the spring (car body
//! up relative to the bogie) and deflections are counted from static
//! equilibrium, so the element's force is the change of the supporting
//! force from its static value, in the spring sign convention:
//!
//! ```text
//! z = -d,   f(s, d) = F_static - F(s, z),   F = A(z) (p_b - p_atm)
//! df/ds = -dF/ds,   df/dd = dF/dz,   s' = g(s, z, z') of the air spring
//! ```
//! with `dF/dm_b = A R T_b / V_b`, `dF/dT_b = A R m_b / V_b` and
//! `dF/dz = (dA/dz) (p_b - p_atm) + A p_b A / V_b` (since `dV_b/dz = -A`).
//! The internal states are those of [`AirSpring`]: `[m_b, T_b, m_f, T_f]`.

use nalgebra::{SMatrix, SVector};

use super::{AirSpring, AirSpringError, AirSpringParams};
use crate::element::{ForcePartials, StatePartials, StatefulElement};
use crate::model::{InputSample, Model};

/// A thermodynamic air spring acting on a vehicle deflection.
#[derive(Debug, Clone, PartialEq)]
pub struct AirSpringElement {
    spring: AirSpring,
    static_force: f64,
}

impl AirSpringElement {
    /// An element with checked parameters; the static force is that of
    /// the spring's static state (the static load it was sized for).
    ///
    /// # Errors
    /// [`AirSpringError::Param`] for a parameter out of range.
    pub fn new(params: AirSpringParams) -> Result<Self, AirSpringError> {
        let spring = AirSpring::new(params)?;
        Ok(Self::from_spring(spring))
    }

    fn from_spring(spring: AirSpring) -> Self {
        let static_force = spring.force(&spring.static_state(), &InputSample::zero());
        Self {
            spring,
            static_force,
        }
    }

    /// The air spring model.
    pub fn spring(&self) -> &AirSpring {
        &self.spring
    }

    /// The supporting force at rest (N).
    pub fn static_force(&self) -> f64 {
        self.static_force
    }

    fn input(d: f64, v: f64) -> InputSample<1> {
        InputSample::new(SVector::from([-d]), SVector::from([-v]))
    }
}

impl Default for AirSpringElement {
    /// Table 1's air spring.
    fn default() -> Self {
        Self::from_spring(AirSpring::default())
    }
}

impl StatefulElement<4> for AirSpringElement {
    fn rest_state(&self) -> SVector<f64, 4> {
        self.spring.static_state()
    }

    fn force(&self, s: &SVector<f64, 4>, d: f64, v: f64) -> f64 {
        self.static_force - self.spring.force(s, &Self::input(d, v))
    }

    fn force_partials(&self, s: &SVector<f64, 4>, d: f64, _v: f64) -> ForcePartials<4> {
        let p = self.spring.params();
        let z = -d;
        let a = self.spring.effective_area(z);
        let vol = self.spring.volume_main(z);
        let (p_b, _) = self.spring.pressures(s, z);
        let r = p.gas_constant;
        let df_dm = a * r * s[1] / vol;
        let df_dt = a * r * s[0] / vol;
        let df_dz = p.area_rate * (p_b - p.atmospheric_pressure) + a * p_b * a / vol;
        ForcePartials {
            ds: SVector::from([-df_dm, -df_dt, 0.0, 0.0]),
            dd: df_dz,
            dv: 0.0,
        }
    }

    fn state_rate(&self, s: &SVector<f64, 4>, d: f64, v: f64) -> SVector<f64, 4> {
        self.spring.rhs(s, &Self::input(d, v))
    }

    fn state_partials(&self, s: &SVector<f64, 4>, d: f64, v: f64) -> StatePartials<4> {
        let u = Self::input(d, v);
        let ju = self.spring.input_jacobian(s, &u);
        let ds: SMatrix<f64, 4, 4> = self.spring.jacobian(s, &u);
        StatePartials {
            ds,
            dd: -ju.value.column(0),
            dv: -ju.rate.column(0),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fd_check(el: &AirSpringElement, s: SVector<f64, 4>, d: f64, v: f64) {
        let fp = el.force_partials(&s, d, v);
        let gp = el.state_partials(&s, d, v);
        let hd = 1e-7;
        let f_d = (el.force(&s, d + hd, v) - el.force(&s, d - hd, v)) / (2.0 * hd);
        assert!(
            (fp.dd - f_d).abs() <= 1e-6 * f_d.abs(),
            "{} vs {f_d}",
            fp.dd
        );
        let g_d = (el.state_rate(&s, d + hd, v) - el.state_rate(&s, d - hd, v)) / (2.0 * hd);
        assert!((gp.dd - g_d).abs().max() <= 1e-5 * g_d.abs().max().max(1e-9));
        let g_v = (el.state_rate(&s, d, v + hd) - el.state_rate(&s, d, v - hd)) / (2.0 * hd);
        assert!((gp.dv - g_v).abs().max() <= 1e-5 * g_v.abs().max().max(1e-9));
        for k in 0..4 {
            let h = 1e-7 * s[k].abs();
            let mut sp = s;
            sp[k] += h;
            let mut sm = s;
            sm[k] -= h;
            let f_s = (el.force(&sp, d, v) - el.force(&sm, d, v)) / (2.0 * h);
            assert!(
                (fp.ds[k] - f_s).abs() <= 1e-6 * f_s.abs().max(1e-3),
                "ds[{k}]"
            );
        }
    }

    #[test]
    fn the_default_is_the_checked_table_1_spring() {
        let checked = AirSpringElement::new(AirSpringParams::default()).expect("valid");
        assert_eq!(checked, AirSpringElement::default());
    }

    #[test]
    fn at_rest_the_element_exerts_no_force_and_nothing_moves() {
        let el = AirSpringElement::default();
        let s = el.rest_state();
        assert!(el.force(&s, 0.0, 0.0).abs() < 1e-9 * el.static_force());
        assert!(el.state_rate(&s, 0.0, 0.0).abs().max() < 1e-12);
        // Extension lowers the pressure: the element pulls back.
        assert!(el.force(&s, 0.01, 0.0) > 0.0);
    }

    #[test]
    fn partials_match_central_differences() {
        let el = AirSpringElement::default();
        let mut s = el.rest_state();
        s[0] *= 1.01;
        s[1] += 3.0;
        s[3] -= 2.0;
        fd_check(&el, s, 0.012, -0.05);
        fd_check(&el, el.rest_state(), -0.02, 0.1);
    }

    #[test]
    fn the_instantaneous_stiffness_is_the_closed_chamber_one() {
        // With the internal states frozen (no time for flow or heat), the
        // stiffness is the closed-chamber value at constant gas mass and
        // temperature: p A^2 / V + p_g dA/dz (isothermal at frozen T).
        let el = AirSpringElement::default();
        let s = el.rest_state();
        let p = el.spring().params();
        let p0 = p.static_pressure();
        let want =
            p0 * p.area * p.area / p.volume_main + (p0 - p.atmospheric_pressure) * p.area_rate;
        let k = el.force_partials(&s, 0.0, 0.0).dd;
        assert!((k - want).abs() < 1e-9 * want, "{k} vs {want}");
    }
}
