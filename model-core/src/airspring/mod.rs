//! The thermodynamic air spring of the paper's Sec. 2.1 (Eqs. 1-7,
//! Table 1): a main chamber, an auxiliary reservoir and the throttle
//! orifice between them; its dynamic stiffness under an imposed
//! displacement, the sweeps of Figs. 2-3 and the quadratic fit of Fig. 4 /
//! Eq. 7.
//!
//! ```
//! use model_core::airspring::{AirSpring, AirSpringParams};
//! use model_core::{InputSample, Model};
//!
//! let spring = AirSpring::new(AirSpringParams::default())?;
//! let x0 = spring.static_state();
//! let u0 = InputSample::zero();
//! // At rest the gauge pressure carries the static load, 56 t g / 4.
//! assert!((spring.force(&x0, &u0) - 56_000.0 * 9.81 / 4.0).abs() < 1e-6);
//! // and nothing moves.
//! assert!(spring.rhs(&x0, &u0).abs().max() < 1e-12);
//! # Ok::<(), model_core::airspring::AirSpringError>(())
//! ```
//!
//! # Formulation
//!
//! The printed Eqs. 1-2 divide by `V^n` and are not dimensionally
//! consistent with `pV = mRT`. This module uses the mass and energy
//! balance of each chamber instead, for an ideal gas with constant
//! specific heats `c_v = R / (mu - 1)`, `c_p = mu c_v` (`mu` = 1.4 the
//! ratio of specific heats of Eqs. 4-5):
//!
//! ```text
//! states  x = [m_b, T_b, m_f, T_f]   gas mass (kg) and temperature (K)
//!                                    of the main chamber (b) and the
//!                                    reservoir (f)
//! input   u = z, u' = z'             spring deflection, compression
//!                                    positive (m), and its rate (m/s)
//!
//! A(z)   = A_0 + (dA/dz) z                       effective area
//! V_b(z) = V_b0 - A_0 z - (dA/dz) z^2 / 2        so dV_b/dz = -A(z)
//! p_b    = m_b R T_b / V_b,  p_f = m_f R T_f / V_f
//! Q      = Q(p_b, T_b, p_f, T_f)                 orifice mass flow b -> f
//!
//! m_b' = -Q,   m_f' = Q
//! m_b c_v T_b' = -Q (c_p T_s - c_v T_b) - p_b V_b' + h S_b (T_amb - T_b)
//! m_f c_v T_f' =  Q (c_p T_s - c_v T_f)            + h S_f (T_amb - T_f)
//!
//! F = A(z) (p_b - p_atm)                         force on the car body
//! ```
//!
//! `T_s` is the temperature of the upstream chamber (the gas carries its
//! enthalpy `c_p T_s` through the orifice), `V_b' = -A(z) z'`, `h` the heat
//! transfer coefficient and `S_b`, `S_f` the heat-exchange areas. The
//! energy equations are `dU/dt = c_p T_s m_in' - p V' + heat` with
//! `U = m c_v T` rearranged for `T'`.
//!
//! With [`GasModel::Polytropic`] the energy equations are replaced by a
//! polytropic change of each chamber's specific state, `p / rho^n`
//! constant, i.e. `T' / T = (n - 1) (m'/m - V'/V)`, with Table 1's
//! `n = 1.32` and no heat transfer term (it is contained in `n`).
//!
//! The orifice flow is Eqs. 4-5 with the flow coefficient of Eq. 6
//! (coefficient `4.6001` for the garbled `4.60010.8415`), evaluated at the
//! actual pressure ratio `r = p_d / p_u` in both regimes (see
//! [`flow_coefficient`] and [`FlowLaw`]).
//!
//! # Choices not in the paper, and why
//!
//! - **Energy balance with heat transfer** by default: Table 1 gives both
//!   a heat transfer coefficient and a polytropic exponent; using both
//!   would count heat exchange twice. The energy balance is the physical
//!   model (isothermal at low, adiabatic at high frequency); the
//!   polytropic model is kept as [`GasModel::Polytropic`] for comparison.
//! - **Static pressure** `p_0 = p_atm + F_static / A_0` in both chambers,
//!   with `F_static = 56 000 kg * 9.81 m/s^2 / 4` (one of four springs) and
//!   the gas at `T_amb`: **gauge pressure carries the load** (Eq. 3 writes
//!   `p_b`; the atmosphere acts on the outside of the bellows, so only
//!   `p_b - p_atm` pushes on the car body).
//! - **`z` is the compression** of the spring (positive when the car body
//!   moves towards the bogie) and the force is positive pushing the two
//!   apart, so the stiffness `dF/dz` is positive. `dA/dz = +0.06 m^2/m`
//!   is read as the area *growing under compression*, the usual behaviour
//!   of a railway bellows on its pedestal; a negative value gives the
//!   other reading. The main volume changes by `dV_b = -A(z) dz` (the
//!   exact volume of a piston of area `A(z)`), which makes `F dz` exactly
//!   the work done on the gas less the atmosphere's.
//! - **Heat-exchange areas** from the volumes as closed cylinders with
//!   height equal to diameter, `S = 6 pi (V / 2 pi)^(2/3)`: 0.801 m^2 for
//!   55 L, 2.017 m^2 for 220 L (air spring bellows and reservoirs are short
//!   cylinders; a cylinder of the effective area and height `V_b0 / A_0`
//!   would give 0.84 m^2 for the main chamber, 5 % more). Constant, i.e.
//!   not following the small change of `V_b`.
//! - **The pipe** (d 0.055 m, l 0.065 m) is in series with the orifice.
//!   Its area is 15.4 times the orifice's, so the orifice governs the flow
//!   resistance (the pipe's friction, about `0.02 l/d` = 0.024 velocity
//!   heads at its own 15 times lower velocity, is below 1e-4 of the
//!   orifice loss) and it enters neither the flow law nor the volumes (its
//!   0.15 L is 0.07 % of the reservoir). Its air inertia is neglected: the
//!   Helmholtz resonance of the pipe's air column between the two
//!   chambers, [`AirSpringParams::pipe_helmholtz_hz`], is about 50 Hz
//!   (with an orifice end correction about 25 Hz), above the 0.05-10 Hz
//!   of interest and heavily damped by the orifice.
//! - **Flow direction** follows the pressure difference; the upstream
//!   chamber provides `p_u`, `T_u` and the enthalpy.
//! - **Regularization near `p_d / p_u = 1`**: Eq. 5 behaves as
//!   `Q ~ C_q A sqrt(2 rho_u dp)`, whose slope is infinite at `dp = 0`, so
//!   Newton iterations and Jacobians break down. For
//!   `1 - r < epsilon` (`epsilon` = [`AirSpringParams::flow_linear_band`],
//!   default `1e-5`, i.e. 7.9 Pa at the static pressure) the flow function is
//!   replaced by the odd cubic `a s + b s^3` in `s = 1 - r` that matches
//!   Eq. 5's value and slope at `s = epsilon`: linear (laminar-like) at
//!   small differences, continuous with a continuous slope at the band
//!   edge. The slope at `dp = 0` differs between the two flow directions
//!   only by the ratio `sqrt(T_u)` of the chambers (a kink of about
//!   `dT / 2T`, below 1e-3). The tests bound the effect on the dynamic
//!   stiffness: from `1e-5` to `1e-6` it moves by less than 1e-4 relative
//!   and the loss angle by less than 0.01 deg for amplitudes from 1 mm; the
//!   step count hardly changes.
//! - **Eq. 4 at the critical ratio 0.546** differs from Eq. 5 there by
//!   0.06 % (0.546 is not the critical ratio 0.528 of `mu = 1.4`); both are
//!   kept as printed. The stiffness runs never come near choking.
//! - **No mechanical DOF** (`NQ = 0`): the deflection is imposed.
//!
//! # Dynamic stiffness and the force law of the vehicle model
//!
//! [`dynamic_stiffness`] imposes `z = X sin(w t)` and reports the first
//! harmonic of the force after the transient, `F_1 = K X` with the complex
//! stiffness `K = |K| e^(i delta)` (`delta` the loss angle, force leading
//! displacement). [`fit_quadratic`] fits `K(X) = c_0 + c_1 X + c_2 X^2` at
//! one frequency, the form of Eq. 7 (`a0 + k_z x + a x^2`).
//!
//! A stiffness that depends on the *amplitude* is not the quadratic force
//! law `F = k d + a d^2` of the vehicle model (Eq. 8 and the notes), and
//! the two must not be mixed up. For a symmetric cycle `d = X sin(theta)`
//! the first harmonics of the odd and even terms are
//!
//! ```text
//! d        -> X sin                        (stiffness 1)
//! |d| d    -> (8 / 3 pi) X^2 sin + 0 cos   (stiffness 8 X / 3 pi)
//! d^3      -> (3 / 4) X^3 sin              (stiffness 3 X^2 / 4)
//! d^2      -> X^2 / 2 - (X^2 / 2) cos(2 theta)   (no first harmonic)
//! ```
//!
//! so (describing-function argument)
//!
//! - the quadratic term `a d^2` contributes **nothing** to the
//!   first-harmonic stiffness; it produces a mean force `a X^2 / 2` and a
//!   second harmonic `-(a X^2 / 2) cos(2 theta)`. Its meaning is an
//!   asymmetric tangent stiffness `dF/dd = k + 2 a d` (stiffer in
//!   compression than in extension); in the vehicle model it is what
//!   modulates the roll stiffness with the bounce and so drives the
//!   parametric resonance. The fitted `K(X)` says nothing about it;
//!   [`DynamicStiffness::quadratic_coefficient`] measures it instead from
//!   the second harmonic, `a = -2 F_2c / X^2` with `F_2c` the
//!   `cos(2 theta)` part of the force, and
//!   [`AirSpringParams::quasi_static_quadratic`] gives the closed-chamber
//!   value `a = (1/2) d^2F/dz^2`.
//! - the force law whose first-harmonic stiffness is exactly
//!   `K(X) = c_0 + c_1 X + c_2 X^2` is the odd law
//!   `F(d) = c_0 d + (3 pi / 8) c_1 |d| d + (4 / 3) c_2 d^3`
//!   ([`QuadraticFit::odd_force`]); its tangent stiffness at `d = 0` is
//!   `c_0`, so **`k_z = c_0`**, the small-amplitude dynamic stiffness.
//! - Reading `K(X)` as a secant stiffness, `F = K(|d|) d`, gives the
//!   first-harmonic stiffness `c_0 + (8 / 3 pi) c_1 X + (3/4) c_2 X^2`, not
//!   `K(X)`.
//!
//! The vehicle model's `k_z` is therefore the fit's `c_0` (or the dynamic
//! stiffness at the working amplitude), and its `a` is the *quadratic
//! asymmetry* from the second harmonic, not the fit's `c_2`.
//!
//! Signs: here `z` is the compression and `F` pushes car body and bogie
//! apart. The vehicle model measures the deflection as an extension
//! (`d = z_c + ... - z_b`, the car body above the bogie) with the force
//! positive in tension (`m_c z_c'' = -sum F`), so `d = -z`,
//! `F_vehicle = -(F - F_static)`, and `k_z = K` but
//! `a_vehicle = -a`: a gas spring stiffens in compression, so in the
//! vehicle's convention its quadratic coefficient is negative.
//!
//! # Results with the defaults
//!
//! (`examples/airspring_stiffness.rs`, RODAS4 at `rtol = 1e-8`, stiffness
//! converged to `1e-5`.) `|K|` in kN/m and the loss angle, `X = 10 mm`:
//!
//! ```text
//! f [Hz]   0.05   0.1    0.3    0.5    1.0    1.5    2.0    3.0    10
//! |K|      181    195    221    298    557    693    755    803    841
//! angle    7.7°   7.4°   19.0°  32.6°  33.7°  25.7°  20.1°  13.8°  4.2°
//! ```
//!
//! between the isothermal combined-volume value (156 kN/m) at low and the
//! adiabatic closed-chamber value (844 kN/m) at high frequency. At 1 Hz
//! `|K|` grows from 225 kN/m at 1 mm to 677 kN/m at 20 mm; at 2 Hz from
//! 372 to 800 kN/m, a concave curve that a quadratic fits with
//! `c_2 < 0`, unlike Eq. 7.

mod element;
mod fit;
mod stiffness;
mod thermo;

pub use element::AirSpringElement;
pub use fit::{fit_quadratic, Eq7Reading, QuadraticFit, EQ7_PAPER};
pub use stiffness::{
    amplitude_sweep, dynamic_stiffness, frequency_sweep, log_space, DynamicStiffness,
    StiffnessOptions,
};
pub use thermo::{flow_coefficient, AirSpring, FlowLaw, MassFlow};

use thiserror::Error;

use crate::error::{IntegrationError, ParamError};

/// Gravitational acceleration used for the static load (m/s^2).
pub const G: f64 = 9.81;
/// Car body mass of Table 2 (kg), carried by four air springs.
#[deprecated(
    since = "0.1.0",
    note = "model-core holds no vehicle parameters: set `AirSpringParams::static_load` from \
            the vehicle's own mass (the default is `DEFAULT_STATIC_LOAD`)"
)]
pub const CAR_BODY_MASS: f64 = 56_000.0;

/// The default static load of one air spring (N): 137 340 N, a quarter
/// of a 56 t car body's weight at `g = 9.81 m/s^2` (the paper's Table 2
/// vehicle on four springs). A spring of another vehicle sets
/// [`AirSpringParams::static_load`] from that vehicle's mass.
pub const DEFAULT_STATIC_LOAD: f64 = 137_340.0;

/// How the gas state of each chamber evolves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum GasModel {
    /// Mass and energy balance with heat transfer to the ambient through
    /// `heat_transfer_coefficient` (the default).
    #[default]
    EnergyBalance,
    /// Polytropic change of each chamber's specific state with
    /// `polytropic_exponent`; no separate heat transfer.
    Polytropic,
}

/// Parameters of the air spring, SI units, defaults from Table 1 and the
/// choices documented in the [module docs](self).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AirSpringParams {
    /// Main chamber volume at zero deflection `V_b0` (m^3). Table 1: 55 L.
    pub volume_main: f64,
    /// Auxiliary reservoir volume `V_f` (m^3). Table 1: 220 L.
    pub volume_reservoir: f64,
    /// Effective area at zero deflection `A_0` (m^2). Table 1: 0.2 m^2.
    pub area: f64,
    /// Rate of change of the effective area with compression `dA/dz`
    /// (m^2/m). Table 1: 0.06 m^2/m.
    pub area_rate: f64,
    /// Connecting pipe diameter (m). Table 1: 0.055 m. Enters only
    /// [`AirSpringParams::pipe_helmholtz_hz`].
    pub pipe_diameter: f64,
    /// Connecting pipe length (m). Table 1: 0.065 m.
    pub pipe_length: f64,
    /// Throttle orifice diameter (m); `0` closes the orifice. Table 1:
    /// 0.014 m.
    pub orifice_diameter: f64,
    /// Ambient temperature `T_amb` (K), also the initial gas temperature.
    /// Table 1: 293 K.
    pub ambient_temperature: f64,
    /// Heat transfer coefficient `h` (W/(m^2 K)). Table 1: 200.
    pub heat_transfer_coefficient: f64,
    /// Heat-exchange area of the main chamber `S_b` (m^2). Default:
    /// [`AirSpringParams::cylinder_area`] of 55 L = 0.801 m^2.
    pub heat_area_main: f64,
    /// Heat-exchange area of the reservoir `S_f` (m^2). Default:
    /// [`AirSpringParams::cylinder_area`] of 220 L = 2.017 m^2.
    pub heat_area_reservoir: f64,
    /// Polytropic exponent `n` (dimensionless), used by
    /// [`GasModel::Polytropic`]. Table 1: 1.32.
    pub polytropic_exponent: f64,
    /// Specific gas constant `R` (J/(kg K)). Not in the paper: 287.
    pub gas_constant: f64,
    /// Ratio of specific heats `mu` of Eqs. 4-5 (dimensionless). Not in the
    /// paper: 1.4.
    pub heat_capacity_ratio: f64,
    /// Static load per spring (N), default [`DEFAULT_STATIC_LOAD`]
    /// (`56 000 * 9.81 / 4` = 137 340 N).
    pub static_load: f64,
    /// Atmospheric pressure `p_atm` (Pa): 101 325 Pa.
    pub atmospheric_pressure: f64,
    /// Width `epsilon` of the linearized band of the flow law in
    /// `1 - p_d / p_u` (dimensionless, `0 < epsilon <= 0.1`): `1e-5`.
    pub flow_linear_band: f64,
    /// Gas model: energy balance with heat transfer, or polytropic.
    pub gas: GasModel,
}

impl Default for AirSpringParams {
    fn default() -> Self {
        Self {
            volume_main: 0.055,
            volume_reservoir: 0.220,
            area: 0.2,
            area_rate: 0.06,
            pipe_diameter: 0.055,
            pipe_length: 0.065,
            orifice_diameter: 0.014,
            ambient_temperature: 293.0,
            heat_transfer_coefficient: 200.0,
            heat_area_main: Self::cylinder_area(0.055),
            heat_area_reservoir: Self::cylinder_area(0.220),
            polytropic_exponent: 1.32,
            gas_constant: 287.0,
            heat_capacity_ratio: 1.4,
            static_load: DEFAULT_STATIC_LOAD,
            atmospheric_pressure: 101_325.0,
            flow_linear_band: 1e-5,
            gas: GasModel::EnergyBalance,
        }
    }
}

/// Names, units and docs of the `f64` parameters, in field order.
pub(crate) const PARAM_INFO: &[crate::model::ParamInfo] = &{
    use crate::model::ParamInfo as P;
    const fn p(name: &'static str, unit: &'static str, doc: &'static str, default: f64) -> P {
        P {
            name,
            unit,
            doc,
            default,
        }
    }
    [
        p(
            "volume_main",
            "m^3",
            "main chamber volume at zero deflection",
            0.055,
        ),
        p(
            "volume_reservoir",
            "m^3",
            "auxiliary reservoir volume",
            0.220,
        ),
        p("area", "m^2", "effective area at zero deflection", 0.2),
        p(
            "area_rate",
            "m^2/m",
            "rate of change of the effective area with compression",
            0.06,
        ),
        p("pipe_diameter", "m", "connecting pipe diameter", 0.055),
        p("pipe_length", "m", "connecting pipe length", 0.065),
        p(
            "orifice_diameter",
            "m",
            "throttle orifice diameter (0: closed)",
            0.014,
        ),
        p(
            "ambient_temperature",
            "K",
            "ambient and initial gas temperature",
            293.0,
        ),
        p(
            "heat_transfer_coefficient",
            "W/(m^2 K)",
            "heat transfer coefficient",
            200.0,
        ),
        p(
            "heat_area_main",
            "m^2",
            "heat-exchange area of the main chamber",
            0.800_613_674_947_981_6,
        ),
        p(
            "heat_area_reservoir",
            "m^2",
            "heat-exchange area of the reservoir",
            2.017_420_043_801_307,
        ),
        p(
            "polytropic_exponent",
            "",
            "polytropic exponent (polytropic gas model)",
            1.32,
        ),
        p("gas_constant", "J/(kg K)", "specific gas constant", 287.0),
        p("heat_capacity_ratio", "", "ratio of specific heats mu", 1.4),
        p("static_load", "N", "static load per spring", 137_340.0),
        p(
            "atmospheric_pressure",
            "Pa",
            "atmospheric pressure",
            101_325.0,
        ),
        p(
            "flow_linear_band",
            "",
            "linearized band of the flow law in 1 - p_d/p_u",
            1e-5,
        ),
    ]
};

impl AirSpringParams {
    /// Surface (m^2) of a closed cylinder of volume `volume` (m^3) whose
    /// height equals its diameter: `6 pi (V / 2 pi)^(2/3)`.
    pub fn cylinder_area(volume: f64) -> f64 {
        let r = (volume / (2.0 * std::f64::consts::PI)).cbrt();
        6.0 * std::f64::consts::PI * r * r
    }

    /// Absolute static pressure `p_atm + F_static / A_0` (Pa).
    pub fn static_pressure(&self) -> f64 {
        self.atmospheric_pressure + self.static_load / self.area
    }

    /// Orifice flow area `pi d^2 / 4` (m^2).
    pub fn orifice_area(&self) -> f64 {
        0.25 * std::f64::consts::PI * self.orifice_diameter * self.orifice_diameter
    }

    /// Pipe cross-section `pi d^2 / 4` (m^2).
    pub fn pipe_area(&self) -> f64 {
        0.25 * std::f64::consts::PI * self.pipe_diameter * self.pipe_diameter
    }

    /// Specific heat at constant volume `R / (mu - 1)` (J/(kg K)).
    pub fn cv(&self) -> f64 {
        self.gas_constant / (self.heat_capacity_ratio - 1.0)
    }

    /// Helmholtz frequency (Hz) of the pipe's air column oscillating
    /// between the two chambers, without the orifice:
    /// `(c / 2 pi) sqrt(A_pipe (1/V_b0 + 1/V_f) / l)` with the speed of
    /// sound `c = sqrt(mu R T_amb)`. Used to justify neglecting the air
    /// inertia.
    pub fn pipe_helmholtz_hz(&self) -> f64 {
        let c = (self.heat_capacity_ratio * self.gas_constant * self.ambient_temperature).sqrt();
        let s = self.pipe_area() * (1.0 / self.volume_main + 1.0 / self.volume_reservoir)
            / self.pipe_length;
        c * s.sqrt() / (2.0 * std::f64::consts::PI)
    }

    /// Small-amplitude stiffness (N/m) of a closed gas volume `volume`
    /// (m^3) under the effective area, the gas changing with exponent `n`
    /// (`mu` adiabatic, `1` isothermal, `1.32` polytropic):
    /// `n p_0 A_0^2 / V + (p_0 - p_atm) dA/dz`.
    ///
    /// From `F = A(z) (p - p_atm)`, `p V^n = const`, `dV/dz = -A`:
    /// `dF/dz = (dA/dz)(p - p_atm) + A n p A / V`.
    pub fn gas_stiffness(&self, n: f64, volume: f64) -> f64 {
        let p0 = self.static_pressure();
        n * p0 * self.area * self.area / volume + (p0 - self.atmospheric_pressure) * self.area_rate
    }

    /// [`AirSpringParams::gas_stiffness`] of the main chamber alone (the
    /// orifice closed or the frequency high) (N/m).
    pub fn closed_chamber_stiffness(&self, n: f64) -> f64 {
        self.gas_stiffness(n, self.volume_main)
    }

    /// [`AirSpringParams::gas_stiffness`] of main chamber and reservoir
    /// together (a very large orifice or a low frequency) (N/m).
    pub fn combined_volume_stiffness(&self, n: f64) -> f64 {
        self.gas_stiffness(n, self.volume_main + self.volume_reservoir)
    }

    /// Quadratic coefficient `a = (1/2) d^2F/dz^2` at `z = 0` (N/m^2) of a
    /// closed gas volume `volume` (m^3) with exponent `n`: the `a` of a
    /// force law `k d + a d^2` that is exact to second order in a
    /// quasi-static closed-volume compression,
    /// `a = (n p_0 A_0 / 2 V) (3 dA/dz + (n + 1) A_0^2 / V)`.
    ///
    /// From `d^2p/dz^2 = (n p / V) ((n + 1) A^2 / V + dA/dz)` and
    /// `d^2F/dz^2 = 2 (dA/dz) dp/dz + A d^2p/dz^2` (A linear in z).
    pub fn quasi_static_quadratic(&self, n: f64, volume: f64) -> f64 {
        let p0 = self.static_pressure();
        let a = self.area;
        0.5 * n * p0 * a / volume * (3.0 * self.area_rate + (n + 1.0) * a * a / volume)
    }

    /// Checks every parameter.
    ///
    /// # Errors
    /// [`ParamError::NonFinite`] for a NaN or infinite value,
    /// [`ParamError::Invalid`] for a value outside its physical range.
    pub fn validate(&self) -> Result<(), ParamError> {
        let v = self.values();
        for (info, value) in PARAM_INFO.iter().zip(v) {
            check_param(info.name, value)?;
        }
        Ok(())
    }

    /// The `f64` parameters in the order of [`AirSpring`]'s `PARAMS`.
    pub(crate) fn values(&self) -> [f64; 17] {
        [
            self.volume_main,
            self.volume_reservoir,
            self.area,
            self.area_rate,
            self.pipe_diameter,
            self.pipe_length,
            self.orifice_diameter,
            self.ambient_temperature,
            self.heat_transfer_coefficient,
            self.heat_area_main,
            self.heat_area_reservoir,
            self.polytropic_exponent,
            self.gas_constant,
            self.heat_capacity_ratio,
            self.static_load,
            self.atmospheric_pressure,
            self.flow_linear_band,
        ]
    }

    /// Mutable reference to the `f64` parameter called `name`.
    pub(crate) fn field_mut(&mut self, name: &str) -> Option<&mut f64> {
        Some(match name {
            "volume_main" => &mut self.volume_main,
            "volume_reservoir" => &mut self.volume_reservoir,
            "area" => &mut self.area,
            "area_rate" => &mut self.area_rate,
            "pipe_diameter" => &mut self.pipe_diameter,
            "pipe_length" => &mut self.pipe_length,
            "orifice_diameter" => &mut self.orifice_diameter,
            "ambient_temperature" => &mut self.ambient_temperature,
            "heat_transfer_coefficient" => &mut self.heat_transfer_coefficient,
            "heat_area_main" => &mut self.heat_area_main,
            "heat_area_reservoir" => &mut self.heat_area_reservoir,
            "polytropic_exponent" => &mut self.polytropic_exponent,
            "gas_constant" => &mut self.gas_constant,
            "heat_capacity_ratio" => &mut self.heat_capacity_ratio,
            "static_load" => &mut self.static_load,
            "atmospheric_pressure" => &mut self.atmospheric_pressure,
            "flow_linear_band" => &mut self.flow_linear_band,
            _ => return None,
        })
    }
}

/// Range check of one parameter by name.
pub(crate) fn check_param(name: &str, value: f64) -> Result<(), ParamError> {
    if !value.is_finite() {
        return Err(ParamError::NonFinite {
            name: name.to_owned(),
            value,
        });
    }
    let invalid = |reason: &str| {
        Err(ParamError::Invalid {
            name: name.to_owned(),
            value,
            reason: reason.to_owned(),
        })
    };
    match name {
        "volume_main"
        | "volume_reservoir"
        | "area"
        | "pipe_diameter"
        | "pipe_length"
        | "ambient_temperature"
        | "gas_constant"
            if value <= 0.0 =>
        {
            invalid("must be > 0")
        }
        "orifice_diameter"
        | "heat_transfer_coefficient"
        | "heat_area_main"
        | "heat_area_reservoir"
        | "static_load"
        | "atmospheric_pressure"
            if value < 0.0 =>
        {
            invalid("must be >= 0")
        }
        "polytropic_exponent" if value < 1.0 => invalid("must be >= 1"),
        "heat_capacity_ratio" if value <= 1.0 => invalid("must be > 1"),
        "flow_linear_band" if !(value > 0.0 && value <= 0.1) => invalid("must be in (0, 0.1]"),
        _ => Ok(()),
    }
}

/// Why an air spring computation failed.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum AirSpringError {
    /// A parameter is invalid.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// The time integration failed.
    #[error(transparent)]
    Integration(#[from] IntegrationError),
    /// An argument of the analysis is invalid.
    #[error("invalid `{name}` = {value}: {reason}")]
    InvalidInput {
        /// Argument name.
        name: &'static str,
        /// The rejected value.
        value: f64,
        /// Why it is rejected.
        reason: &'static str,
    },
    /// The integrator's step limit was reached before the stiffness
    /// converged.
    #[error("step limit reached at {frequency_hz} Hz, amplitude {amplitude} m")]
    StepLimit {
        /// Excitation frequency (Hz).
        frequency_hz: f64,
        /// Excitation amplitude (m).
        amplitude: f64,
    },
}
