//! The 3-DOF car body on thermodynamic air springs
//! ([`ThreeDofAirSpring`], 14 states) against the 3-DOF on quadratic
//! springs ([`ThreeDof`], Eq. 13): modes, the sway threshold of the
//! parametric (2:1) resonance, and the steady response.
//!
//! ```no_run
//! use carbody::airspring_vehicle::{compare, ComparisonOptions};
//! use carbody::models::ThreeDofAirSpring;
//! use carbody::presets;
//!
//! let quadratic = [("tuned", presets::three_dof("tuned")?)];
//! let c = compare(&ThreeDofAirSpring::default(), &quadratic, &ComparisonOptions::quick())?;
//! println!("air spring: lower-centre sway {:.4} Hz", c.air.lower_sway_hz);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # Which frequencies
//!
//! The frozen-state stiffness of [`Model::linear_mck`] is the tangent
//! stiffness with the gas masses and temperatures held: the closed main
//! chamber at constant temperature, `p_0 A_0^2 / V_b0 + p_g dA/dz`
//! (614 kN/m per spring for Table 1), two to three times the dynamic
//! stiffness of the spring below 0.5 Hz. Its undamped "modes" are reported
//! ([`AirVehicleModes::frozen`]) but not used. The frequencies that are
//! used come from the eigenvalues `lambda` of the full 14 x 14 state
//! matrix at rest, gas states included ([`air_vehicle_modes`]): a
//! mechanical mode's frequency is `|lambda| / 2 pi` (the undamped
//! frequency of a damped oscillator), identified by its eigenvector
//! (bounce: `z_c` dominates the kinetic energy; sway: the sign of
//! `Re(y_c / theta_c)`). At rest the pressures of main chamber and
//! reservoir are equal, where the orifice law is linearized
//! (`flow_linear_band`): the linearization is the limit of vanishing
//! amplitude, in which the orifice is wide open (its eigenvalues are
//! about -476 1/s), so the spring acts as main chamber plus reservoir
//! (`M_c w_b^2 / 4` = 202 kN/m against the adiabatic combined-volume
//! value 201.7 kN/m). Two eigenvalues are exactly zero: the gas mass of
//! each side is conserved.
//!
//! For the quadratic-spring 3-DOF the frequencies are the undamped modal
//! frequencies ([`crate::presets::car_body_bounce_and_lower_sway_hz`]),
//! as in the rest of the crate.
//!
//! # Thresholds
//!
//! The excitation is the bogie frame bounce `z0 = A cos(2 pi f t)`, the
//! threshold the smallest `A` at which the periodic response on the
//! invariant manifold `theta_c = y_c = 0` loses stability
//! ([`model_core::analysis::threshold_amplitude`]: shooting with fixed-step
//! RK4 and the variational equations, Floquet multipliers). The orifice
//! makes the air-spring model moderately stiff: its largest |lambda|,
//! about 480 1/s, is that of the linearized orifice, met where the
//! pressure difference crosses zero. The default 256 RK4 steps per
//! period put `h |lambda|` near 1.8 at 1 Hz, inside RK4's stability
//! interval (2.78); 2048 steps change the multipliers by less than
//! 2e-4 and the threshold by about 0.02 mm (of 46 mm). (The step rule
//! `h |lambda| <= 0.5` looks at the Jacobian at the start of the orbit,
//! where the pressures differ, and does not raise the count.)
//!
//! Conserved gas masses give two Floquet multipliers exactly 1, which
//! make the shooting's Newton matrix `X(T) - I` singular and the
//! stability test ambiguous. The Floquet analysis here runs on
//! [`ReducedAirSpringVehicle`], the same model with each reservoir's
//! gas mass eliminated (12 states); the generic analyses of the full
//! model find the two masses as linear invariants
//! (`model_core::analysis::LinearInvariants`) and shoot on their level
//! set, with the same orbits, multipliers and thresholds (a test
//! compares the two). The RK4 cross-checks run the full 14-state model.
//!
//! The air spring's sway frequency rises with the bounce amplitude (its
//! stiffness does), so the parametric tongue of the air-spring model
//! leans to higher frequencies: besides `2 f_sway` and `f_bounce`, the
//! threshold is searched over a scan of frequencies around `2 f_sway`
//! ([`ComparisonOptions::tongue_ratios`]) and the lowest reported.
//!
//! # Cross-check and steady response
//!
//! At amplitudes below and above each model's lowest threshold, the
//! roll envelope of an RK4 run from rest with a small roll
//! (`model_core::analysis::envelope_growth`) grows at the rate
//! `ln |mu|max / T` of the Floquet analysis. Steady responses
//! (`model_core::analysis::steady_response`, half peak-to-peak
//! amplitudes of the relative bounce `z_c - z0`, `y_c` and `theta_c`)
//! start from rest with the roll
//! [`ComparisonOptions::steady_initial_roll_rad`].

use std::f64::consts::PI;

use model_core::analysis::{
    envelope_growth, floquet, state_space_eigenvalues, steady_response, threshold_amplitude,
    undamped_modes, AnalysisError, Convergence, FloquetOptions, NotConverged, PeriodicForcing,
    Probe, SteadyOptions, Threshold, ThresholdOptions,
};
use model_core::integrate::rk4_step;
use model_core::nalgebra::{Complex, DMatrix, SMatrix, SVector, SVD};
use model_core::{Harmonic, InputJacobian, InputSample, LinearMck, Model, ParamError, ParamInfo};
use rayon::prelude::*;
use serde::Serialize;

use crate::models::{ThreeDof, ThreeDofAirSpring, ThreeDofAirSpringParams};
use crate::presets::{car_body_bounce_and_lower_sway_hz, rest_modes, PresetError};

/// Full state indices of the reduced states.
const KEEP: [usize; 12] = [0, 1, 2, 3, 4, 5, 6, 7, 9, 10, 11, 13];
/// Full state indices of (main chamber gas mass, reservoir gas mass) of
/// each side.
const MASSES: [(usize, usize); 2] = [(6, 8), (10, 12)];

/// State indices shared by both 3-DOF models, as generated.
const Z_C: usize = ThreeDof::Z_C;
const Y_C: usize = ThreeDof::Y_C;
const THETA_C: usize = ThreeDof::THETA_C;
const _: () = assert!(
    Z_C == ThreeDofAirSpring::Z_C
        && Y_C == ThreeDofAirSpring::Y_C
        && THETA_C == ThreeDofAirSpring::THETA_C
);

/// Why a comparison failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum VehicleError {
    /// An analysis failed.
    #[error(transparent)]
    Analysis(#[from] AnalysisError),
    /// A preset or its modal analysis failed.
    #[error(transparent)]
    Preset(#[from] PresetError),
    /// A mode the comparison needs was not found.
    #[error("{model}: no {mode} mode found")]
    NoMode {
        /// The model.
        model: String,
        /// The mode looked for (`"bounce"`, `"lower-centre sway"`).
        mode: &'static str,
    },
    /// An option is invalid.
    #[error("invalid `{name}` = {value}: {reason}")]
    InvalidOption {
        /// Option name.
        name: &'static str,
        /// The rejected value.
        value: f64,
        /// Why it is rejected.
        reason: &'static str,
    },
}

/// [`ThreeDofAirSpring`] with the reservoir gas mass of each side
/// eliminated through the conserved gas mass of that side,
/// `m_res = m_side - m_main`: 12 states, `[z_c, y_c, theta_c`, their
/// rates, then per side `m_main (kg), t_main (K), t_res (K)]`.
///
/// Without the two conserved quantities its monodromy matrices have no
/// multiplier fixed at 1, so shooting and Floquet stability are well
/// posed. Parameters, mass matrix, energy and the frozen-state
/// `linear_mck` are the full model's at the expanded state.
#[derive(Debug, Clone)]
pub struct ReducedAirSpringVehicle {
    /// The full model.
    pub full: ThreeDofAirSpring,
    /// Gas mass of each side (main chamber plus reservoir, kg), in the
    /// order of the full model's `air_spring` instances.
    pub side_mass: [f64; 2],
}

impl ReducedAirSpringVehicle {
    /// The reduced model of `full` with the gas masses of its rest state.
    pub fn new(full: ThreeDofAirSpring) -> Self {
        let x = full.rest_state();
        let side_mass = MASSES.map(|(b, f)| x[b] + x[f]);
        Self { full, side_mass }
    }

    /// The full state of a reduced state.
    pub fn expand(&self, x: &SVector<f64, 12>) -> SVector<f64, 14> {
        let mut full = SVector::<f64, 14>::zeros();
        for (r, &i) in KEEP.iter().enumerate() {
            full[i] = x[r];
        }
        for (s, &(b, f)) in MASSES.iter().enumerate() {
            full[f] = self.side_mass[s] - full[b];
        }
        full
    }

    /// The reduced state of a full state (the reservoir masses are
    /// dropped, not checked against [`Self::side_mass`]).
    pub fn reduce(x: &SVector<f64, 14>) -> SVector<f64, 12> {
        SVector::from_fn(|r, _| x[KEEP[r]])
    }
}

type Full = ThreeDofAirSpring;

impl Model<3, 12, 1> for ReducedAirSpringVehicle {
    type Params = ThreeDofAirSpringParams;

    const NAME: &'static str = "ThreeDofAirSpringReduced";
    const DOF_NAMES: [&'static str; 3] = <Full as Model<3, 14, 1>>::DOF_NAMES;
    const STATE_NAMES: [&'static str; 12] = {
        let f = <Full as Model<3, 14, 1>>::STATE_NAMES;
        [
            f[0], f[1], f[2], f[3], f[4], f[5], f[6], f[7], f[9], f[10], f[11], f[13],
        ]
    };
    const INPUT_NAMES: [&'static str; 1] = <Full as Model<3, 14, 1>>::INPUT_NAMES;
    const PARAMS: &'static [ParamInfo] = <Full as Model<3, 14, 1>>::PARAMS;

    fn params(&self) -> &Self::Params {
        self.full.params()
    }

    fn params_mut(&mut self) -> &mut Self::Params {
        self.full.params_mut()
    }

    fn param(&self, name: &str) -> Result<f64, ParamError> {
        self.full.param(name)
    }

    fn set_param(&mut self, name: &str, value: f64) -> Result<(), ParamError> {
        self.full.set_param(name, value)
    }

    fn rhs(&self, x: &SVector<f64, 12>, u: &InputSample<1>) -> SVector<f64, 12> {
        Self::reduce(&self.full.rhs(&self.expand(x), u))
    }

    fn jacobian(&self, x: &SVector<f64, 12>, u: &InputSample<1>) -> SMatrix<f64, 12, 12> {
        let j = self.full.jacobian(&self.expand(x), u);
        // Chain rule through m_res = m_side - m_main.
        SMatrix::from_fn(|r, c| {
            let (fr, fc) = (KEEP[r], KEEP[c]);
            let mut v = j[(fr, fc)];
            for &(b, f) in &MASSES {
                if fc == b {
                    v -= j[(fr, f)];
                }
            }
            v
        })
    }

    fn input_jacobian(&self, x: &SVector<f64, 12>, u: &InputSample<1>) -> InputJacobian<12, 1> {
        let ju = self.full.input_jacobian(&self.expand(x), u);
        InputJacobian {
            value: SMatrix::from_fn(|r, c| ju.value[(KEEP[r], c)]),
            rate: SMatrix::from_fn(|r, c| ju.rate[(KEEP[r], c)]),
        }
    }

    fn mass_matrix(&self, x: &SVector<f64, 12>) -> SMatrix<f64, 3, 3> {
        self.full.mass_matrix(&self.expand(x))
    }

    fn linear_mck(&self, x: &SVector<f64, 12>, u: &InputSample<1>) -> LinearMck<3> {
        self.full.linear_mck(&self.expand(x), u)
    }

    fn energy(&self, x: &SVector<f64, 12>, u: &InputSample<1>) -> f64 {
        self.full.energy(&self.expand(x), u)
    }

    fn rest_state(&self) -> SVector<f64, 12> {
        Self::reduce(&self.full.rest_state())
    }
}

/// A mechanical mode of the air-spring model from the state matrix.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MechanicalMode {
    /// `"bounce"`, `"lower-centre sway"` or `"upper-centre sway"`.
    pub label: String,
    /// The eigenvalue `[re, im]` (1/s), `im > 0`.
    pub eigenvalue: [f64; 2],
    /// `|lambda| / 2 pi` (Hz).
    pub frequency_hz: f64,
    /// `Im lambda / 2 pi` (Hz).
    pub damped_frequency_hz: f64,
    /// `-Re lambda / |lambda|`.
    pub damping_ratio: f64,
    /// `Re(y_c / theta_c)` of the eigenvector (m/rad) for a sway mode.
    pub sway_radius_m: Option<f64>,
}

/// What a real eigenvalue of the gas states stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum GasModeKind {
    /// A zero eigenvalue: the gas mass of one side is conserved.
    ConservedMass,
    /// Pressure equalization through the orifice (time constant below a
    /// tenth of the shortest thermal one).
    OrificeFlow,
    /// Heat exchange with the ambient.
    HeatExchange,
}

/// A real eigenvalue of the air-spring model.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GasMode {
    /// What it stands for.
    pub kind: GasModeKind,
    /// The eigenvalue (1/s).
    pub eigenvalue: f64,
    /// `-1 / lambda` (s); infinite for a zero eigenvalue.
    pub time_constant_s: f64,
}

/// An undamped mode of the frozen-state `(M, K)`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrozenMode {
    /// `"bounce"`, `"lower-centre sway"` or `"upper-centre sway"`.
    pub label: String,
    /// Frequency (Hz).
    pub frequency_hz: f64,
}

/// Modes of the air-spring model about its rest state.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AirVehicleModes {
    /// The oscillatory eigenvalues (one of each pair), by frequency.
    pub mechanical: Vec<MechanicalMode>,
    /// The real eigenvalues, by decreasing `lambda`.
    pub gas: Vec<GasMode>,
    /// Every eigenvalue `[re, im]` (1/s), by increasing modulus.
    pub eigenvalues: Vec<[f64; 2]>,
    /// Undamped modes of the frozen-state `linear_mck` (not used).
    pub frozen: Vec<FrozenMode>,
    /// Vertical stiffness of one spring in the frozen `K`,
    /// `K_zz / 4` (N/m).
    pub frozen_spring_stiffness_n_per_m: f64,
    /// `M_c w_bounce^2 / 4` (N/m): the stiffness per spring that the
    /// state-space bounce frequency implies.
    pub equivalent_spring_stiffness_n_per_m: f64,
}

impl AirVehicleModes {
    /// The mode labelled `label`.
    pub fn mode(&self, label: &str) -> Option<&MechanicalMode> {
        self.mechanical.iter().find(|m| m.label == label)
    }
}

/// A unit vector spanning (approximately) the null space of
/// `a - lambda I`: the right singular vector of the smallest singular
/// value (complex SVD).
fn null_vector(a: &DMatrix<f64>, lambda: Complex<f64>) -> Option<Vec<Complex<f64>>> {
    let n = a.nrows();
    let mut shifted: DMatrix<Complex<f64>> = a.map(|v| Complex::new(v, 0.0));
    for i in 0..n {
        shifted[(i, i)] -= lambda;
    }
    let svd = SVD::try_new(shifted, false, true, f64::EPSILON, 100 * n * n + 1000)?;
    let v_t = svd.v_t?;
    let (smallest, _) = svd
        .singular_values
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))?;
    Some(v_t.row(smallest).iter().map(|c| c.conj()).collect())
}

/// Labels a mechanical eigenvector by its car body components: bounce
/// when `z_c` holds most of the kinetic energy, else lower- or
/// upper-centre sway by the sign of `Re(y_c / theta_c)`.
fn mechanical_label(v: &[Complex<f64>], m_c: f64, j_cx: f64) -> (&'static str, Option<f64>) {
    let ez = m_c * v[Z_C].norm_sqr();
    let ey = m_c * v[Y_C].norm_sqr();
    let et = j_cx * v[THETA_C].norm_sqr();
    if ez >= ey + et {
        return ("bounce", None);
    }
    let rho = (v[Y_C] / v[THETA_C]).re;
    if rho > 0.0 {
        ("lower-centre sway", Some(rho))
    } else {
        ("upper-centre sway", Some(rho))
    }
}

/// The modes of the air-spring model about its rest state: the
/// eigenvalues of the 14 x 14 state matrix, oscillatory ones identified by
/// their eigenvectors, real ones (all taken as gas modes: no mechanical
/// mode is overdamped for Table 2) by their time constants; and the
/// undamped modes of the frozen-state `(M, K)` for comparison (see the
/// [module docs](self)).
///
/// # Errors
/// [`VehicleError::Analysis`] when an eigenvalue problem fails.
pub fn air_vehicle_modes(model: &ThreeDofAirSpring) -> Result<AirVehicleModes, VehicleError> {
    let x = model.rest_state();
    let u = InputSample::zero();
    let a = model.jacobian(&x, &u);
    let lambdas = state_space_eigenvalues(&a)?;
    let ad = DMatrix::from_column_slice(14, 14, a.as_slice());
    let p = model.params;
    let (tau_b, tau_f) = model.air.spring().thermal_time_constants();
    let tau_thermal = tau_b.min(tau_f);
    let scale = lambdas.iter().map(|l| l.norm()).fold(0.0, f64::max);
    let mut mechanical = Vec::new();
    let mut gas = Vec::new();
    for l in &lambdas {
        if l.im > 0.0 {
            let v = null_vector(&ad, *l).ok_or(AnalysisError::EigenNotConverged {
                context: "air-spring eigenvector",
            })?;
            let (label, rho) = mechanical_label(&v, p.m_c, p.j_cx);
            mechanical.push(MechanicalMode {
                label: label.to_owned(),
                eigenvalue: [l.re, l.im],
                frequency_hz: l.norm() / (2.0 * PI),
                damped_frequency_hz: l.im / (2.0 * PI),
                damping_ratio: -l.re / l.norm(),
                sway_radius_m: rho,
            });
        } else if l.im == 0.0 {
            let kind = if l.re.abs() <= 1e-10 * scale {
                GasModeKind::ConservedMass
            } else if -1.0 / l.re < 0.1 * tau_thermal {
                GasModeKind::OrificeFlow
            } else {
                GasModeKind::HeatExchange
            };
            gas.push(GasMode {
                kind,
                eigenvalue: l.re,
                time_constant_s: if kind == GasModeKind::ConservedMass {
                    f64::INFINITY
                } else {
                    -1.0 / l.re
                },
            });
        }
    }
    mechanical.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
    gas.sort_by(|a, b| b.eigenvalue.total_cmp(&a.eigenvalue));
    let mck = model.linear_mck(&x, &u);
    let frozen = undamped_modes(&mck.M, &mck.K, 1e-9)?
        .into_iter()
        .map(|m| {
            let v: Vec<Complex<f64>> = m.shape.iter().map(|&s| Complex::new(s, 0.0)).collect();
            FrozenMode {
                label: mechanical_label(&v, p.m_c, p.j_cx).0.to_owned(),
                frequency_hz: m.frequency_hz,
            }
        })
        .collect();
    let bounce_hz = mechanical
        .iter()
        .find(|m| m.label == "bounce")
        .map_or(f64::NAN, |m| m.frequency_hz);
    let wb = 2.0 * PI * bounce_hz;
    Ok(AirVehicleModes {
        mechanical,
        gas,
        eigenvalues: lambdas.iter().map(|l| [l.re, l.im]).collect(),
        frozen,
        frozen_spring_stiffness_n_per_m: mck.K[(Z_C, Z_C)] / 4.0,
        equivalent_spring_stiffness_n_per_m: p.m_c * wb * wb / 4.0,
    })
}

/// Settings of [`compare`].
#[derive(Debug, Clone, PartialEq)]
pub struct ComparisonOptions {
    /// Largest bogie frame bounce amplitude of the threshold searches (m).
    /// Default 0.06.
    pub max_amplitude_m: f64,
    /// Amplitudes scanned before bisecting (at least 2). Default 9.
    pub scan_points: usize,
    /// Relative bracket width at which bisection stops. Default `1e-3`.
    pub relative_tolerance: f64,
    /// Minimum RK4 steps per excitation period of the Floquet analyses.
    /// Default 256.
    pub steps_per_period: usize,
    /// Roll of the shooting's first guess and of the RK4 cross-checks
    /// (rad). Default `1e-4`.
    pub initial_roll_rad: f64,
    /// Excitation frequencies of the air-spring model's tongue scan, as
    /// multiples of its `2 f_sway`. Default 0.99 to 1.04 in steps of
    /// 0.0025.
    pub tongue_ratios: Vec<f64>,
    /// Duration of each RK4 growth cross-check (s). Default 400.
    pub cross_check_duration_s: f64,
    /// Amplitudes of the cross-checks as multiples of the lowest
    /// threshold. Default `[0.85, 1.15]`.
    pub cross_check_ratios: Vec<f64>,
    /// Bogie frame bounce amplitudes of the steady responses (m), the
    /// same for every model. Default 2, 5, 10, 30 and 50 mm.
    pub steady_amplitudes_m: Vec<f64>,
    /// Roll at the start of the steady runs (rad). Default `1e-3`.
    pub steady_initial_roll_rad: f64,
    /// Longest steady run (s). Default 3000.
    pub steady_max_time_s: f64,
    /// Relative change per window at which a steady amplitude has
    /// settled. Default `1e-3`.
    pub steady_rel_tol: f64,
}

impl Default for ComparisonOptions {
    fn default() -> Self {
        Self {
            max_amplitude_m: 0.06,
            scan_points: 9,
            relative_tolerance: 1e-3,
            steps_per_period: 256,
            initial_roll_rad: 1e-4,
            tongue_ratios: (0..=20).map(|k| 0.99 + 0.0025 * f64::from(k)).collect(),
            cross_check_duration_s: 400.0,
            cross_check_ratios: vec![0.85, 1.15],
            steady_amplitudes_m: vec![0.002, 0.005, 0.01, 0.03, 0.05],
            steady_initial_roll_rad: 1e-3,
            steady_max_time_s: 3000.0,
            steady_rel_tol: 1e-3,
        }
    }
}

impl ComparisonOptions {
    /// CI-sized settings: three tongue frequencies, a coarser bisection,
    /// shorter runs, two steady amplitudes (5 and 50 mm).
    pub fn quick() -> Self {
        Self {
            relative_tolerance: 1e-2,
            tongue_ratios: vec![1.0, 1.01, 1.015],
            cross_check_duration_s: 250.0,
            steady_amplitudes_m: vec![0.005, 0.05],
            steady_max_time_s: 1500.0,
            ..Self::default()
        }
    }

    fn validate(&self) -> Result<(), VehicleError> {
        let invalid = |name, value, reason| {
            Err(VehicleError::InvalidOption {
                name,
                value,
                reason,
            })
        };
        if !(self.max_amplitude_m.is_finite() && self.max_amplitude_m > 0.0) {
            return invalid("max_amplitude_m", self.max_amplitude_m, "must be > 0");
        }
        if !(self.cross_check_duration_s.is_finite() && self.cross_check_duration_s > 0.0) {
            return invalid(
                "cross_check_duration_s",
                self.cross_check_duration_s,
                "must be > 0 (s)",
            );
        }
        if !self.initial_roll_rad.is_finite() || !self.steady_initial_roll_rad.is_finite() {
            return invalid("initial_roll_rad", f64::NAN, "must be finite");
        }
        if let Some(r) = self
            .tongue_ratios
            .iter()
            .chain(&self.cross_check_ratios)
            .chain(&self.steady_amplitudes_m)
            .find(|r| !(r.is_finite() && **r > 0.0))
        {
            return invalid("ratio", *r, "frequency and amplitude ratios must be > 0");
        }
        Ok(())
    }

    fn threshold_options(&self) -> ThresholdOptions {
        ThresholdOptions::default()
            .floquet(self.floquet_options())
            .scan_points(self.scan_points)
            .relative_tolerance(self.relative_tolerance)
    }

    fn floquet_options(&self) -> FloquetOptions {
        FloquetOptions::default().steps_per_period(self.steps_per_period)
    }
}

/// The threshold search at one excitation frequency.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ThresholdPoint {
    /// Why this frequency: `"2 f_sway"`, `"f_bounce"` or `"scan"`.
    pub at: String,
    /// Excitation frequency (Hz).
    pub frequency_hz: f64,
    /// The outcome of the search.
    pub outcome: Threshold,
    /// Half peak-to-peak relative bounce `z_c - z0` (m) of the periodic
    /// response at the largest stable amplitude of a found threshold.
    pub relative_bounce_m: Option<f64>,
}

impl ThresholdPoint {
    /// The threshold amplitude (m) when one was found.
    pub fn amplitude(&self) -> Option<f64> {
        match self.outcome {
            Threshold::Found { amplitude, .. } => Some(amplitude),
            _ => None,
        }
    }

    /// A short text of the outcome, amplitudes in mm.
    pub fn describe(&self) -> String {
        match &self.outcome {
            Threshold::Found { amplitude, .. } => format!("{:.2} mm", 1e3 * amplitude),
            Threshold::NoneBelow {
                max_amplitude,
                max_modulus,
            } => format!(
                "none up to {:.0} mm (largest |multiplier| {max_modulus:.4})",
                1e3 * max_amplitude
            ),
            Threshold::UnstableAtMin { amplitude, .. } => {
                format!("unstable already at {:.2} mm", 1e3 * amplitude)
            }
            Threshold::ResponseEscapes { amplitude, .. } => {
                format!("the response escapes at {:.2} mm", 1e3 * amplitude)
            }
            _ => "no result".to_owned(),
        }
    }
}

/// A Floquet growth rate against the envelope growth of an RK4 run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GrowthCheck {
    /// Excitation frequency (Hz).
    pub frequency_hz: f64,
    /// Bogie frame bounce amplitude (m).
    pub amplitude_m: f64,
    /// Largest Floquet multiplier modulus.
    pub max_modulus: f64,
    /// `ln |mu|max / T` (1/s).
    pub floquet_growth_per_s: f64,
    /// Fitted growth rate of the roll envelope over the last part of the
    /// RK4 run (1/s), when it could be fitted.
    pub rk4_growth_per_s: Option<f64>,
    /// Duration of the RK4 run (s).
    pub duration_s: f64,
}

/// One steady response.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SteadyPoint {
    /// Excitation frequency (Hz).
    pub frequency_hz: f64,
    /// Bogie frame bounce amplitude (m).
    pub amplitude_m: f64,
    /// True when every amplitude settled.
    pub converged: bool,
    /// `"converged"`, `"max-time"` (still changing at
    /// [`ComparisonOptions::steady_max_time_s`]), `"escaped"` (the
    /// response diverged; the amplitudes are those of the last complete
    /// window, NaN without one) or `"step-limit"`.
    pub outcome: String,
    /// Time at the end of the run (s).
    pub t_end_s: f64,
    /// Half peak-to-peak `z_c - z0` over the last window (m).
    pub relative_bounce_m: f64,
    /// Half peak-to-peak `y_c` (m).
    pub lateral_m: f64,
    /// Half peak-to-peak `theta_c` (rad).
    pub roll_rad: f64,
}

/// Everything computed for one model.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelSummary {
    /// Which model (`"air spring"`, `"quadratic paper"`, ...).
    pub name: String,
    /// Bounce frequency (Hz), see the [module docs](self).
    pub bounce_hz: f64,
    /// Lower-centre sway frequency (Hz).
    pub lower_sway_hz: f64,
    /// The threshold searches, `2 f_sway` first, then `f_bounce`, then
    /// any scan.
    pub thresholds: Vec<ThresholdPoint>,
    /// The cross-checks at the lowest threshold's frequency (none
    /// without a threshold).
    pub cross_checks: Vec<GrowthCheck>,
    /// The steady responses at the lowest threshold's frequency, or at
    /// `2 f_sway` without a threshold.
    pub steady: Vec<SteadyPoint>,
}

impl ModelSummary {
    /// The search with the lowest threshold found.
    pub fn lowest(&self) -> Option<&ThresholdPoint> {
        self.thresholds
            .iter()
            .filter(|t| t.amplitude().is_some())
            .min_by(|a, b| {
                a.amplitude()
                    .unwrap_or(f64::INFINITY)
                    .total_cmp(&b.amplitude().unwrap_or(f64::INFINITY))
            })
    }

    /// The search labelled `at`.
    pub fn at(&self, at: &str) -> Option<&ThresholdPoint> {
        self.thresholds.iter().find(|t| t.at == at)
    }
}

/// The air-spring model against the quadratic-spring 3-DOF.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Comparison {
    /// The air-spring model's modes.
    pub air_modes: AirVehicleModes,
    /// The air-spring model.
    pub air: ModelSummary,
    /// The quadratic-spring models, in the order given.
    pub quadratic: Vec<ModelSummary>,
}

/// The rest state with the roll `roll` (rad).
fn rolled<M, const NX: usize>(model: &M, roll: f64) -> SVector<f64, NX>
where
    M: Model<3, NX, 1>,
{
    let mut x = model.rest_state();
    x[THETA_C] = roll;
    x
}

/// Half peak-to-peak of `z_c - z0` over one period of the orbit from
/// `x0`, by RK4 with `steps` steps.
fn orbit_relative_bounce<M, const NX: usize>(
    model: &M,
    excitation: &Harmonic,
    x0: &SVector<f64, NX>,
    steps: usize,
) -> f64
where
    M: Model<3, NX, 1>,
{
    let h = excitation.period() / steps as f64;
    let mut x = *x0;
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for n in 0..steps {
        let t = n as f64 * h;
        let d = x[Z_C] - excitation.value_rate(t).0;
        lo = lo.min(d);
        hi = hi.max(d);
        x = rk4_step(model, excitation, t, &x, h);
    }
    0.5 * (hi - lo)
}

/// The Floquet analysis of the periodic response to
/// `z0 = a cos(2 pi f t)`, continued in amplitude from the rolled rest
/// state over steps of at most `max_amplitude_m / (scan_points - 1)`
/// (the spacing of the threshold scans), each starting from the last
/// orbit: a large-amplitude orbit is far from rest.
fn continued_floquet<M, const NX: usize>(
    model: &M,
    frequency_hz: f64,
    amplitude_m: f64,
    options: &ComparisonOptions,
) -> Result<model_core::analysis::FloquetAnalysis<NX>, VehicleError>
where
    M: Model<3, NX, 1>,
{
    let step = options.max_amplitude_m / (options.scan_points.max(2) - 1) as f64;
    let n = (amplitude_m / step).ceil().max(1.0) as usize;
    let mut guess = rolled(model, options.initial_roll_rad);
    let mut last = None;
    for k in 1..=n {
        let a = amplitude_m * k as f64 / n as f64;
        let fl = floquet(
            model,
            &Harmonic::from_hz(a, frequency_hz),
            1.0 / frequency_hz,
            &guess,
            &options.floquet_options(),
        )?;
        guess = fl.orbit.x0;
        last = Some(fl);
    }
    last.ok_or(VehicleError::InvalidOption {
        name: "amplitude_m",
        value: amplitude_m,
        reason: "must be > 0",
    })
}

/// The sway threshold of `model` under `z0 = A cos(2 pi f t)` for `A` in
/// `[0, max_amplitude_m]` (see the [module docs](self)), with the
/// relative bounce of the periodic response at the largest stable
/// amplitude when a threshold is found.
///
/// # Errors
/// [`VehicleError::Analysis`] for an analysis error that is not an
/// outcome of the search.
pub fn sway_threshold<M, const NX: usize>(
    model: &M,
    at: &str,
    frequency_hz: f64,
    options: &ComparisonOptions,
) -> Result<ThresholdPoint, VehicleError>
where
    M: Model<3, NX, 1>,
{
    options.validate()?;
    let guess = rolled(model, options.initial_roll_rad);
    let period = 1.0 / frequency_hz;
    let outcome = threshold_amplitude(
        model,
        |a| Harmonic::from_hz(a, frequency_hz),
        period,
        &guess,
        0.0,
        options.max_amplitude_m,
        &options.threshold_options(),
    )?;
    let relative_bounce_m = match outcome {
        Threshold::Found { lower, .. } if lower > 0.0 => {
            let exc = Harmonic::from_hz(lower, frequency_hz);
            let fl = continued_floquet(model, frequency_hz, lower, options)?;
            Some(orbit_relative_bounce(
                model,
                &exc,
                &fl.orbit.x0,
                fl.orbit.steps_per_period,
            ))
        }
        _ => None,
    };
    Ok(ThresholdPoint {
        at: at.to_owned(),
        frequency_hz,
        outcome,
        relative_bounce_m,
    })
}

/// The Floquet growth rate of `analysed` against the roll envelope of an
/// RK4 run of `simulated` (the same vehicle, possibly with more states)
/// from rest with the roll [`ComparisonOptions::initial_roll_rad`].
///
/// # Errors
/// [`VehicleError::Analysis`] when the Floquet analysis or the run fails.
pub fn growth_check<A, S, const NA: usize, const NS: usize>(
    analysed: &A,
    simulated: &S,
    frequency_hz: f64,
    amplitude_m: f64,
    options: &ComparisonOptions,
) -> Result<GrowthCheck, VehicleError>
where
    A: Model<3, NA, 1>,
    S: Model<3, NS, 1>,
{
    options.validate()?;
    let exc = Harmonic::from_hz(amplitude_m, frequency_hz);
    let period = 1.0 / frequency_hz;
    let fl = continued_floquet(analysed, frequency_hz, amplitude_m, options)?;
    let probes = [Probe::state(THETA_C)];
    let steady = SteadyOptions::default().rk4(period / options.steps_per_period as f64);
    let duration = options.cross_check_duration_s;
    // Fit the last 40 % of the run: the bounce and thermal transients
    // (time constants up to 5 s) are gone by then.
    let windows = (0.4 * duration / (2.0 * period)).floor().max(2.0) as usize;
    let eg = envelope_growth(
        simulated,
        &PeriodicForcing::new(exc, period),
        &rolled(simulated, options.initial_roll_rad),
        &probes,
        0,
        duration,
        windows,
        &steady,
    )?;
    Ok(GrowthCheck {
        frequency_hz,
        amplitude_m,
        max_modulus: fl.max_modulus,
        floquet_growth_per_s: fl.growth_rate,
        rk4_growth_per_s: eg.rate,
        duration_s: duration,
    })
}

/// Steady responses of `model` at `frequency_hz` for each amplitude (m),
/// in parallel, in the order given (see the [module docs](self)).
///
/// # Errors
/// [`VehicleError::Analysis`] for invalid settings.
pub fn steady_points<M, const NX: usize>(
    model: &M,
    frequency_hz: f64,
    amplitudes_m: &[f64],
    options: &ComparisonOptions,
) -> Result<Vec<SteadyPoint>, VehicleError>
where
    M: Model<3, NX, 1>,
{
    options.validate()?;
    let period = 1.0 / frequency_hz;
    let probes = [
        Probe::relative(Z_C, 0),
        Probe::state(Y_C).with_floor(1e-7),
        Probe::state(THETA_C).with_floor(1e-8),
    ];
    let steady = SteadyOptions::default()
        .rk4(period / options.steps_per_period as f64)
        .rel_tol(options.steady_rel_tol)
        .max_time(options.steady_max_time_s);
    let x0 = rolled(model, options.steady_initial_roll_rad);
    amplitudes_m
        .par_iter()
        .map(|&a| {
            let forcing = PeriodicForcing::new(Harmonic::from_hz(a, frequency_hz), period);
            let r = steady_response(model, &forcing, 0.0, &x0, &probes, &steady)?;
            let amp = |i: usize| r.last.get(i).map_or(f64::NAN, |w| w.half_peak_to_peak);
            let outcome = match &r.status {
                Convergence::Converged => "converged",
                Convergence::NotConverged { reason } => match reason {
                    NotConverged::MaxTime => "max-time",
                    NotConverged::Escaped { .. } => "escaped",
                    _ => "step-limit",
                },
                _ => "unknown",
            };
            Ok(SteadyPoint {
                frequency_hz,
                amplitude_m: a,
                converged: r.status == Convergence::Converged,
                outcome: outcome.to_owned(),
                t_end_s: r.t_end,
                relative_bounce_m: amp(0),
                lateral_m: amp(1),
                roll_rad: amp(2),
            })
        })
        .collect()
}

/// Thresholds at `(label, frequency)` pairs in parallel, in order.
fn thresholds<M, const NX: usize>(
    model: &M,
    at: &[(&str, f64)],
    options: &ComparisonOptions,
) -> Result<Vec<ThresholdPoint>, VehicleError>
where
    M: Model<3, NX, 1>,
{
    at.par_iter()
        .map(|(label, f)| sway_threshold(model, label, *f, options))
        .collect()
}

/// Cross-checks around the lowest threshold of a summary (none without
/// a threshold) and the steady responses at its frequency (at
/// `2 f_sway` without a threshold), filled in place.
fn around_lowest<A, S, const NA: usize, const NS: usize>(
    summary: &mut ModelSummary,
    analysed: &A,
    simulated: &S,
    options: &ComparisonOptions,
) -> Result<(), VehicleError>
where
    A: Model<3, NA, 1>,
    S: Model<3, NS, 1>,
{
    let lowest = summary
        .lowest()
        .and_then(|t| t.amplitude().map(|a| (t.frequency_hz, a)));
    if let Some((f, a)) = lowest {
        summary.cross_checks = options
            .cross_check_ratios
            .par_iter()
            .map(|r| growth_check(analysed, simulated, f, r * a, options))
            .collect::<Result<_, _>>()?;
    }
    let f = lowest.map_or(2.0 * summary.lower_sway_hz, |l| l.0);
    summary.steady = steady_points(simulated, f, &options.steady_amplitudes_m, options)?;
    Ok(())
}

/// The comparison: the air-spring model's modes, and for it and each
/// named quadratic-spring 3-DOF the threshold at `2 f_sway` and at
/// `f_bounce` (for the air-spring model also over
/// [`ComparisonOptions::tongue_ratios`]), the RK4 cross-checks at the
/// lowest threshold and the steady responses at its frequency.
///
/// # Errors
/// [`VehicleError::NoMode`] when a model lacks a bounce or lower-centre
/// sway mode; [`VehicleError::InvalidOption`]; the analyses' errors.
pub fn compare(
    air: &ThreeDofAirSpring,
    quadratic: &[(&str, ThreeDof)],
    options: &ComparisonOptions,
) -> Result<Comparison, VehicleError> {
    options.validate()?;
    let air_modes = air_vehicle_modes(air)?;
    let name = "air spring".to_owned();
    let missing = |mode| VehicleError::NoMode {
        model: name.clone(),
        mode,
    };
    let fb = air_modes.mode("bounce").ok_or_else(|| missing("bounce"))?;
    let fs = air_modes
        .mode("lower-centre sway")
        .ok_or_else(|| missing("lower-centre sway"))?;
    let (bounce_hz, lower_sway_hz) = (fb.frequency_hz, fs.frequency_hz);
    let reduced = ReducedAirSpringVehicle::new(air.clone());
    let mut at = vec![("2 f_sway", 2.0 * lower_sway_hz), ("f_bounce", bounce_hz)];
    for r in &options.tongue_ratios {
        if (r - 1.0).abs() > 1e-12 {
            at.push(("scan", r * 2.0 * lower_sway_hz));
        }
    }
    let mut air_summary = ModelSummary {
        name,
        bounce_hz,
        lower_sway_hz,
        thresholds: thresholds(&reduced, &at, options)?,
        cross_checks: Vec::new(),
        steady: Vec::new(),
    };
    around_lowest(&mut air_summary, &reduced, air, options)?;
    let mut quads = Vec::new();
    for (preset, model) in quadratic {
        let name = format!("quadratic {preset}");
        let modal = rest_modes(model)?;
        let (bounce_hz, lower_sway_hz) =
            car_body_bounce_and_lower_sway_hz(&modal).ok_or_else(|| VehicleError::NoMode {
                model: name.clone(),
                mode: "bounce or lower-centre sway",
            })?;
        let at = [("2 f_sway", 2.0 * lower_sway_hz), ("f_bounce", bounce_hz)];
        let mut s = ModelSummary {
            name,
            bounce_hz,
            lower_sway_hz,
            thresholds: thresholds(model, &at, options)?,
            cross_checks: Vec::new(),
            steady: Vec::new(),
        };
        around_lowest(&mut s, model, model, options)?;
        quads.push(s);
    }
    Ok(Comparison {
        air_modes,
        air: air_summary,
        quadratic: quads,
    })
}
