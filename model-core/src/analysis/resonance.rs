//! A finder of 2:1 internal and parametric resonances of any
//! [`crate::Model`]: the quadratic modal couplings, the mode pairs near
//! `w_a = 2 w_b`, and the first-order multiple-scales threshold of each
//! pair in physical input amplitude (the one-pair generalization of the
//! paper's Eqs. 16-39, see [`super::mms`]).
//!
//! # Quadratic modal equations
//! About a point `(x*, u*)` (a static equilibrium, or the rest state of a
//! model whose deflections are measured from it) write `q = q* + dq`,
//! `u = u* + du`. To second order the generalized forces are
//!
//! ```text
//! Q = Q* - K dq - C dq' + B du + B_rate du'
//!       - 1/2 sum_jk H_ijk dq_j dq_k - sum_jl G_ijl dq_j du_l
//! H_ijk = -d^2 Q_i / dq_j dq_k = (dK/dq_k)_ij   (Model::stiffness_gradient)
//! G_ijl = -d^2 Q_i / dq_j du_l = (dK/du_l)_ij   (central differences of K over u)
//! ```
//!
//! `H` is symmetric in `(j, k)` (mixed partials commute); `G` is the
//! stiffness modulated by the inputs, non-zero when an input enters a
//! nonlinear element (the bogie bounce `z0` of Eq. 13 in the absolute
//! coordinate `z_c`: the air spring deflection is `z_c - z0 +- b theta`).
//! `B = M (d rhs / d u)` and `B_rate = M (d rhs / d u')` are the input
//! rows of the model's input Jacobian times the mass matrix.
//!
//! With the undamped modes `K phi_r = w_r^2 M phi_r`, mass-normalized
//! (`phi_r^T M phi_s = delta_rs`, [`super::undamped_modes`]), put
//! `dq = sum_r eta_r phi_r` and premultiply by `phi_r^T`:
//!
//! ```text
//! eta_r'' + mu_r eta_r' + w_r^2 eta_r + 1/2 sum_st Gamma_rst eta_s eta_t
//!         + sum_s g_rs(t) eta_s = f_r(t)
//! Gamma_rst = sum_ijk phi_r,i H_ijk phi_s,j phi_t,k = phi_r^T (dK/d phi_t) phi_s
//! g_rs(t)   = sum_l phi_r^T G_l phi_s du_l(t)
//! f_r(t)    = phi_r^T (B du + B_rate du')
//! mu_r      = phi_r^T C phi_r   (1/s; 2 zeta_r w_r for light damping)
//! ```
//!
//! `Gamma` is symmetric in `(s, t)`; it is symmetric in all three indices
//! when the forces derive from a potential. The damping couplings
//! `phi_r^T C phi_s` (`r != s`) are left out, as in the paper's
//! projection.
//!
//! # The one-pair model (Eq. 16)
//! Keep only a driver mode `a` (near the excitation frequency `w`) and a
//! parametric mode `b` (near `w / 2`). Collecting the quadratic terms of
//! the two equations, with `Gamma_rst = Gamma_rts`:
//!
//! ```text
//! eta_a'' + mu_a eta_a' + w_a^2 eta_a + alpha1 eta_a^2 + alpha2 eta_b^2
//!         + Gamma_aab eta_a eta_b = f_a
//! eta_b'' + mu_b eta_b' + w_b^2 eta_b + alpha3 eta_a eta_b + g_bb(t) eta_b
//!         + 1/2 Gamma_baa eta_a^2 + 1/2 Gamma_bbb eta_b^2 = f_b
//! alpha1 = Gamma_aaa / 2,  alpha2 = Gamma_abb / 2,  alpha3 = Gamma_bab (= Gamma_bba)
//! ```
//!
//! (`alpha3` carries no `1/2`: `eta_a eta_b` appears twice in the double
//! sum.) With `eta_a ~ cos(w t)` and `eta_b ~ cos(w t / 2)` the terms
//! `Gamma_aab eta_a eta_b` (frequencies `w / 2`, `3 w / 2`), `Gamma_baa`
//! (0, `2 w`), `Gamma_bbb` (0, `w`) and `f_b` (`w`) are not resonant and
//! drop out of the first-order solvability conditions, as `alpha1` does
//! (Eqs. 24-25). What remains is Eq. 16 in modal coordinates plus the
//! input modulation `g_bb`.
//!
//! For the 3-DOF car body (`M_c, J_cx`; `phi_a = e_z / sqrt(M_c)`, the sway
//! mode `phi_b = (rho, 1) / sqrt(I)` in `(y, theta)`, `I = J_cx + M_c rho^2`)
//! the only second derivatives are `H_zzz = 8 a`, `H_z theta theta =
//! H_theta z theta = H_theta theta z = 8 a b^2`, so
//! `alpha2 = 4 a b^2 / (sqrt(M_c) I)` and `alpha3 = 8 a b^2 / (sqrt(M_c) I)`.
//! In Eq. 16's coordinates `z = eta_a phi_a,z` and
//! `theta = eta_b phi_b,theta` this is `alpha2_16 = alpha2 phi_a,z /
//! phi_b,theta^2 = 4 a b^2 / M_c` and `alpha3_16 = alpha3 / phi_a,z =
//! 8 a b^2 / I`: the exact projection of [`super::mms`].
//!
//! # Threshold
//! Let every input be `du_l = Re(A W_l e^(i w t))`: a real amplitude `A`
//! (input units, m) times the phasors `W_l` of an [`InputPattern`]. The
//! single-mode response of the driver is, to first order (Eq. 29),
//!
//! ```text
//! eta_a = Re(A X_a e^(i w t)),  X_a = F_a / D_a,
//! F_a = phi_a^T (B + i w B_rate) W,   D_a = w_a (i mu_a - 2 sigma1),   sigma1 = w - w_a
//! ```
//!
//! (`w_a^2 - w^2 + i w mu_a` to first order in `sigma1` and `mu_a`). It
//! modulates the stiffness of mode `b` by `Re(A p e^(i w t))` with
//!
//! ```text
//! p = alpha3 X_a + gamma_b,   gamma_b = sum_l W_l phi_b^T G_l phi_b
//! ```
//!
//! Averaging `eta_b'' + mu_b eta_b' + w_b^2 eta_b + Re(A p e^(i w t)) eta_b
//! = 0` with `eta_b = Re(B e^(i w t / 2))` gives
//! `B' = (-mu_b / 2 - i S / 2) B + i A p conj(B) / (4 w_b)`,
//! `S = w - 2 w_b = sigma1 + sigma2`, `sigma2 = w_a - 2 w_b`: the
//! exponents `-mu_b / 2 +- sqrt(|A p|^2 / (16 w_b^2) - S^2 / 4)`. The
//! single-mode response loses stability, and the sway grows, when
//!
//! ```text
//! A |p| > 2 w_b sqrt(mu_b^2 + S^2),   A_c = 2 w_b sqrt(mu_b^2 + S^2) |D_a| / |alpha3 F_a + gamma_b D_a|
//! ```
//!
//! Without input modulation (`gamma_b = 0`) this is the threshold of
//! [`super::mms_threshold`], `|F_a| A_c = F_c =
//! (2 w_a w_b / |alpha3|) sqrt(mu_b^2 + S^2) sqrt(mu_a^2 + 4 sigma1^2)`
//! (Eq. 39 at `sigma1 = sigma2 = 0`). Only `alpha3` and `gamma_b` enter
//! the onset; `alpha2` sets the saturation above it (Eq. 35; with
//! `alpha2 = 0` the first-order sway grows without bound). A pair has no
//! threshold ([`NoThreshold`]) when `alpha3 = 0` (no quadratic coupling:
//! the driver plays no part, and a modulation by the inputs alone is a
//! resonance of `b` by itself, reported by [`ParametricResonance`]), when
//! the inputs do not reach the driver, or when the two modulations
//! cancel.
//!
//! ## Absolute and relative coordinates
//! The paper writes Eq. 16 in the relative bounce `z = z_c - z0`, forced
//! by the inertia `F = A w^2`. A model in the absolute `z_c` is forced by
//! the suspension, `F_a = A (w1^2 + i w mu1) sqrt(M_c)`, and the air spring
//! modulates the sway through `z_c - z0`, i.e. `gamma_b = -alpha3_16 =
//! -8 a b^2 / I` (with `alpha3 X_a = alpha3_16 Z_a`, `Z_a` the bounce
//! amplitude, `D = w1 (i mu1 - 2 sigma1)`). Both are first-order forms of the same equations: their
//! modulations are `alpha3_16 A w^2 / D` and
//! `alpha3_16 A (w1^2 + 2 w1 sigma1 + i sigma1 mu1) / D`; since
//! `w^2 = w1^2 + 2 w1 sigma1 + sigma1^2` the thresholds are equal at
//! `w = w1` and differ by the second-order `sigma1^2 - i sigma1 mu1`
//! elsewhere.
//!
//! ## The full linear response
//! [`ParametricResonance`] replaces `alpha3 X_a` by the modulation of
//! mode `b` by the whole linear response `dq = A Q e^(i w t)`,
//! `Q = (i w I - A_ss)^-1 (B + i w B_rate) W` ([`super::phasor_response`]):
//! `p_full = sum_k Q_k phi_b^T (dK/dq_k) phi_b + gamma_b`. It includes every
//! mode's share (non-resonant ones too) and the exact linear response of
//! the driver; where it differs much from the pair's `p`, the one-pair
//! model is not adequate.
//!
//! # Scope
//! Modes of equal frequency (the two bogies of a symmetric vehicle) have
//! shapes that are any basis of their eigenspace; the coefficients of
//! their pairs depend on that choice, their thresholds are indicative.
//! Only stiffness nonlinearities enter (`dC/dq` and a configuration
//! dependent mass are not modelled); internal states of stateful
//! elements are held at their values in `x*` in the modal equations
//! (they enter the full linear response). The threshold is that of the
//! first-order multiple-scales analysis: the neglected second-order
//! terms (the backbone bent by `alpha1`, the mean bounce that detunes
//! the sway) shift it by up to some 10 % for the paper's tuned car body,
//! whose `alpha1 a1 / w1^2` is about 0.25 at the saturated bounce.

use nalgebra::{Complex, DMatrix, DVector, SMatrix, SVector};
use serde::Serialize;

use super::linear::{linearize, StateSpace};
use super::modes::{modal_analysis_of, ModalOptions};
use super::response::phasor_response;
use super::{non_negative, AnalysisError};
use crate::model::{InputSample, LinearMck, Model};

/// Relative step of the central differences of `K` over the inputs.
const INPUT_STEP: f64 = 1e-6;

/// The relative phasors `W_l` of harmonic inputs
/// `u_l = u*_l + Re(A W_l e^(i w t))`: input `l` moves with amplitude
/// `A |W_l|` and phase `arg W_l`. With unit weights, `A` is every input's
/// amplitude (m for displacement inputs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InputPattern<const NU: usize> {
    weights: SVector<Complex<f64>, NU>,
}

impl<const NU: usize> InputPattern<NU> {
    /// Only input `index`, with unit weight.
    ///
    /// # Errors
    /// [`AnalysisError::InvalidSetting`] when `index >= NU`.
    pub fn single(index: usize) -> Result<Self, AnalysisError> {
        if index >= NU {
            return Err(AnalysisError::InvalidSetting {
                name: "input index",
                value: index as f64,
                reason: "no input with this index",
            });
        }
        let mut weights = SVector::zeros();
        weights[index] = Complex::new(1.0, 0.0);
        Ok(Self { weights })
    }

    /// Only the input called `name` of `names` (a model's `INPUT_NAMES`),
    /// with unit weight.
    ///
    /// # Errors
    /// [`AnalysisError::UnknownName`] when no input has that name.
    pub fn named(names: &[&str; NU], name: &str) -> Result<Self, AnalysisError> {
        let index =
            names
                .iter()
                .position(|n| *n == name)
                .ok_or_else(|| AnalysisError::UnknownName {
                    kind: "input",
                    name: name.to_owned(),
                    valid: names.join(", "),
                })?;
        Self::single(index)
    }

    /// Every input with unit weight, in phase.
    pub fn in_phase() -> Self {
        Self {
            weights: SVector::from_element(Complex::new(1.0, 0.0)),
        }
    }

    /// `u_l = A amplitudes[l] cos(w t + phases[l])` (phases in rad), the
    /// convention of [`crate::PhasedHarmonic`]. A track input that lags by
    /// `beta_l` has the phase `-beta_l`.
    ///
    /// # Errors
    /// [`AnalysisError::InvalidSetting`] for a non-finite amplitude or
    /// phase.
    pub fn phased(amplitudes: [f64; NU], phases: [f64; NU]) -> Result<Self, AnalysisError> {
        for (name, values) in [("input amplitude", &amplitudes), ("input phase", &phases)] {
            if let Some(v) = values.iter().find(|v| !v.is_finite()) {
                return Err(AnalysisError::InvalidSetting {
                    name,
                    value: *v,
                    reason: "must be finite",
                });
            }
        }
        Ok(Self {
            weights: SVector::from_fn(|l, _| Complex::from_polar(amplitudes[l], phases[l])),
        })
    }

    /// The pattern with these phasors.
    ///
    /// # Errors
    /// [`AnalysisError::NonFinite`] for a non-finite phasor.
    pub fn from_phasors(weights: SVector<Complex<f64>, NU>) -> Result<Self, AnalysisError> {
        if weights.iter().all(|w| w.re.is_finite() && w.im.is_finite()) {
            Ok(Self { weights })
        } else {
            Err(AnalysisError::NonFinite {
                context: "input phasors",
            })
        }
    }

    /// The phasors `W_l`.
    pub fn weights(&self) -> &SVector<Complex<f64>, NU> {
        &self.weights
    }

    fn check_excites(&self) -> Result<(), AnalysisError> {
        if self.weights.iter().any(|w| w.norm() > 0.0) {
            Ok(())
        } else {
            Err(AnalysisError::InvalidSetting {
                name: "input pattern",
                value: 0.0,
                reason: "no input is excited (every weight is zero)",
            })
        }
    }
}

/// Settings of the resonance search.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ResonanceOptions {
    /// Internal resonances: pairs with `|w_a / w_b - 2|` below this
    /// (default 0.15).
    pub ratio_tolerance: f64,
    /// At an excitation frequency `w`: parametric modes with
    /// `|w_b - w / 2| <= tol w / 2` and drivers with `|w_a - w| <= tol w`
    /// (default 0.15).
    pub frequency_tolerance: f64,
    /// A stiffness modulation counts as zero when it changes the modal
    /// stiffness `w_b^2` of the parametric mode by at most this fraction
    /// per unit input amplitude, or per unit of the driver's largest shape
    /// component (1 m or 1 rad) for `alpha3` (default `1e-9`: above the
    /// rounding of finite-difference stiffness gradients, far below any
    /// physical coupling).
    pub coupling_floor: f64,
}

impl Default for ResonanceOptions {
    fn default() -> Self {
        Self {
            ratio_tolerance: 0.15,
            frequency_tolerance: 0.15,
            coupling_floor: 1e-9,
        }
    }
}

impl ResonanceOptions {
    /// Sets [`Self::ratio_tolerance`].
    #[must_use]
    pub fn ratio_tolerance(mut self, tol: f64) -> Self {
        self.ratio_tolerance = tol;
        self
    }

    /// Sets [`Self::frequency_tolerance`].
    #[must_use]
    pub fn frequency_tolerance(mut self, tol: f64) -> Self {
        self.frequency_tolerance = tol;
        self
    }

    /// Sets [`Self::coupling_floor`].
    #[must_use]
    pub fn coupling_floor(mut self, floor: f64) -> Self {
        self.coupling_floor = floor;
        self
    }

    fn validate(&self) -> Result<(), AnalysisError> {
        for (name, value) in [
            ("ratio_tolerance", self.ratio_tolerance),
            ("frequency_tolerance", self.frequency_tolerance),
            ("coupling_floor", self.coupling_floor),
        ] {
            non_negative(name, value)?;
        }
        Ok(())
    }
}

/// One undamped mode as the resonance analysis sees it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResonanceMode {
    /// Index in [`ModalQuadratics::modes`] (increasing frequency).
    pub index: usize,
    /// Label from the DOF roles, e.g. `"car body lower-centre sway"`.
    pub label: String,
    /// The DOF with the largest kinetic-energy share.
    pub dominant_dof: String,
    /// Undamped natural frequency (Hz).
    pub frequency_hz: f64,
    /// Undamped natural circular frequency `w_r = 2 pi frequency_hz`
    /// (rad/s); 0 for a mode with `w_r^2 <= 0` of a model without
    /// internal states, which takes part in no pair.
    pub omega: f64,
    /// Modal damping `mu_r = phi_r^T C phi_r` (1/s).
    pub modal_damping: f64,
    /// Damping ratio of the matched eigenvalue of the state matrix.
    pub damping_ratio: f64,
    /// Mass-normalized shape `phi_r` (DOF units per sqrt(kg)).
    pub mass_normalized_shape: Vec<f64>,
}

impl ResonanceMode {
    fn oscillates(&self) -> bool {
        self.omega > 0.0
    }
}

/// The quadratic coefficients of one mode pair in the mass-normalized
/// modal coordinates `eta` (sqrt(kg) m for a translation, sqrt(kg m^2) rad
/// for a rotation), so that `alpha eta^2` has the units of `eta''`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PairCoefficients {
    /// `Gamma_aaa`.
    pub gamma_aaa: f64,
    /// `Gamma_abb`: forcing of the driver by the parametric mode squared.
    pub gamma_abb: f64,
    /// `Gamma_bab`: modulation of the parametric mode by the driver.
    pub gamma_bab: f64,
    /// `Gamma_bba`; equals `gamma_bab` up to rounding.
    pub gamma_bba: f64,
    /// `alpha1 = Gamma_aaa / 2` (Eq. 16's `alpha1` analogue).
    pub alpha1: f64,
    /// `alpha2 = Gamma_abb / 2` (Eq. 16's `alpha2` analogue).
    pub alpha2: f64,
    /// `alpha3 = (Gamma_bab + Gamma_bba) / 2` (Eq. 16's `alpha3` analogue).
    pub alpha3: f64,
}

/// Why a pair or a mode has no threshold.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[non_exhaustive]
pub enum NoThreshold {
    /// No quadratic coupling of the pair: `alpha3 = 0` (`Gamma_bab = 0`),
    /// the driver does not modulate the parametric mode, whatever the
    /// amplitude. (A modulation by the inputs themselves does not need
    /// the driver: see [`ParametricResonance`].)
    NoQuadraticCoupling,
    /// The pair is coupled, but the inputs do not reach the driver
    /// (`F_a = 0`).
    DriverNotExcited,
    /// The modulation through the driver and that of the inputs cancel.
    Cancelled,
    /// The full linear response and the inputs do not modulate the
    /// parametric mode's stiffness.
    NotModulated,
    /// The linear response is unbounded: `w` is an undamped natural
    /// frequency.
    UnboundedResponse,
}

/// One mode pair: the driver `a`, the parametric mode `b`, and the
/// first-order threshold of the sway of `b` (module docs).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResonancePair {
    /// The driver `a` (near the excitation frequency).
    pub driver: ResonanceMode,
    /// The parametric mode `b` (near half the excitation frequency).
    pub parametric: ResonanceMode,
    /// Excitation frequency `w` (rad/s).
    pub omega: f64,
    /// Excitation frequency (Hz).
    pub frequency_hz: f64,
    /// `w_a / w_b`.
    pub frequency_ratio: f64,
    /// `sigma2 = w_a - 2 w_b` (rad/s).
    pub internal_detuning: f64,
    /// `sigma1 = w - w_a` (rad/s).
    pub external_detuning: f64,
    /// `S = w - 2 w_b = sigma1 + sigma2` (rad/s).
    pub detuning_sum: f64,
    /// The quadratic coefficients.
    pub coefficients: PairCoefficients,
    /// `F_a = phi_a^T (B + i w B_rate) W` per unit input amplitude,
    /// `[re, im]`.
    pub modal_forcing: [f64; 2],
    /// `gamma_b = sum_l W_l phi_b^T G_l phi_b` per unit input amplitude
    /// (1/s^2 per input unit), `[re, im]`.
    pub direct_modulation: [f64; 2],
    /// `p = alpha3 X_a + gamma_b` per unit input amplitude (1/s^2 per
    /// input unit), `[re, im]`.
    pub modulation: [f64; 2],
    /// `2 w_b sqrt(mu_b^2 + S^2)` (1/s^2): the modulation amplitude at
    /// which the parametric mode starts to grow.
    pub required_modulation: f64,
    /// Threshold input amplitude `A_c` (input units, m); `None` without
    /// modulation (see [`Self::no_threshold`]).
    pub threshold: Option<f64>,
    /// `|F_a| A_c`, the modal forcing at the threshold: Eq. 39's `F_c`
    /// in modal units when the inputs do not modulate `b` directly.
    pub threshold_forcing: Option<f64>,
    /// Why there is no threshold.
    pub no_threshold: Option<NoThreshold>,
}

/// The principal parametric resonance of one mode `b` at `w ~ 2 w_b`,
/// modulated by the full linear response (module docs).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParametricResonance {
    /// The parametric mode.
    pub mode: ResonanceMode,
    /// `S = w - 2 w_b` (rad/s).
    pub detuning_sum: f64,
    /// `gamma_b` per unit input amplitude, `[re, im]` (1/s^2 per input unit).
    pub direct_modulation: [f64; 2],
    /// `p_full` per unit input amplitude, `[re, im]` (1/s^2 per input unit).
    pub modulation: [f64; 2],
    /// `2 w_b sqrt(mu_b^2 + S^2)` (1/s^2).
    pub required_modulation: f64,
    /// Threshold input amplitude `2 w_b sqrt(mu_b^2 + S^2) / |p_full|`
    /// (input units, m); `None` when not modulated, or when the linear
    /// response is unbounded (an undamped resonance at `w`).
    pub threshold: Option<f64>,
    /// Why there is no threshold.
    pub no_threshold: Option<NoThreshold>,
}

/// The ranked result of a resonance search.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResonanceTable {
    /// Model name.
    pub model: String,
    /// Input names.
    pub input_names: Vec<String>,
    /// The input phasors `W_l`, `[re, im]`.
    pub input_weights: Vec<[f64; 2]>,
    /// The excitation frequency searched at (rad/s); `None` for the
    /// internal resonances, each pair evaluated at its `w = w_a`.
    pub omega: Option<f64>,
    /// The settings used.
    pub options: ResonanceOptions,
    /// Largest real part of the state eigenvalues (1/s); the thresholds
    /// assume a stable linearization (negative).
    pub max_real_part: f64,
    /// Every mode, by increasing frequency.
    pub modes: Vec<ResonanceMode>,
    /// The candidate pairs by increasing threshold (pairs without a
    /// threshold last, then by `|S|`).
    pub pairs: Vec<ResonancePair>,
    /// At an excitation frequency: the modes near `w / 2` with the
    /// threshold from the full linear response, ranked the same way;
    /// empty for the internal resonances.
    pub parametric: Vec<ParametricResonance>,
}

/// The modes of a linearization with the quadratic terms of the
/// generalized forces, from [`modal_quadratics`].
#[derive(Debug, Clone)]
pub struct ModalQuadratics<const NQ: usize, const NX: usize, const NU: usize> {
    /// Model name.
    pub model: String,
    /// DOF names.
    pub dof_names: Vec<String>,
    /// Input names.
    pub input_names: Vec<String>,
    /// The undamped modes, by increasing frequency.
    pub modes: Vec<ResonanceMode>,
    /// Largest real part of the state eigenvalues (1/s).
    pub max_real_part: f64,
    /// Column `r` is the mass-normalized shape `phi_r`.
    pub shapes: SMatrix<f64, NQ, NQ>,
    /// `M, C, K` at the point.
    pub mck: LinearMck<NQ>,
    /// The state-space matrices at the point.
    pub state_space: StateSpace<NX, NU>,
    /// `B = dQ/du` (generalized force per input unit).
    pub input_force: SMatrix<f64, NQ, NU>,
    /// `B_rate = dQ/du'`.
    pub input_force_rate: SMatrix<f64, NQ, NU>,
    /// `dK/dq_k` ([`Model::stiffness_gradient`]).
    pub stiffness_gradient: [SMatrix<f64, NQ, NQ>; NQ],
    /// `dK/du_l` (central differences of [`Model::linear_mck`]).
    pub input_stiffness_gradient: [SMatrix<f64, NQ, NQ>; NU],
}

/// The modes and quadratic couplings of `model` linearized at `(x, u)`
/// (typically a static equilibrium, [`super::static_equilibrium`], or the
/// rest state); `options` label the modes.
///
/// # Errors
/// Those of [`super::linearize`] and [`super::modal_analysis_of`];
/// [`AnalysisError::NonFinite`] for a non-finite stiffness gradient.
pub fn modal_quadratics<Mo, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    x: &SVector<f64, NX>,
    u: &InputSample<NU>,
    options: &ModalOptions<'_>,
) -> Result<ModalQuadratics<NQ, NX, NU>, AnalysisError>
where
    Mo: Model<NQ, NX, NU>,
{
    let lin = linearize(model, x, u)?;
    let mck = lin.mck();
    let modal = modal_analysis_of(&Mo::DOF_NAMES, &mck, &lin.state_space.A, options)?;
    let mut shapes = SMatrix::<f64, NQ, NQ>::zeros();
    let mut modes = Vec::with_capacity(NQ);
    for (r, mode) in modal.modes.iter().enumerate() {
        let phi = SVector::<f64, NQ>::from_iterator(mode.mass_normalized_shape.iter().copied());
        shapes.set_column(r, &phi);
        // The mode's natural frequency: `(M, K)`'s, or the state matrix's
        // for a model with internal states (see `Mode::frequency_hz`).
        let omega = if NX > 2 * NQ {
            2.0 * std::f64::consts::PI * mode.frequency_hz
        } else if mode.omega_squared > 0.0 {
            mode.omega_squared.sqrt()
        } else {
            0.0
        };
        modes.push(ResonanceMode {
            index: r,
            label: mode.label.clone(),
            dominant_dof: mode.dominant_dof.clone(),
            frequency_hz: mode.frequency_hz,
            omega,
            modal_damping: phi.dot(&(mck.C * phi)),
            damping_ratio: mode.damping_ratio,
            mass_normalized_shape: mode.mass_normalized_shape.clone(),
        });
    }

    let stiffness_gradient = model.stiffness_gradient(x, u);
    let input_stiffness_gradient: [SMatrix<f64, NQ, NQ>; NU] = core::array::from_fn(|l| {
        let h = INPUT_STEP * u.value[l].abs().max(1.0);
        let mut up = *u;
        up.value[l] += h;
        let mut um = *u;
        um.value[l] -= h;
        (model.linear_mck(x, &up).K - model.linear_mck(x, &um).K) / (2.0 * h)
    });
    if stiffness_gradient
        .iter()
        .chain(input_stiffness_gradient.iter())
        .any(|m| m.iter().any(|v| !v.is_finite()))
    {
        return Err(AnalysisError::NonFinite {
            context: "stiffness gradient",
        });
    }
    let acc = |b: &SMatrix<f64, NX, NU>| -> SMatrix<f64, NQ, NU> {
        mck.M * SMatrix::<f64, NQ, NU>::from_fn(|i, l| b[(NQ + i, l)])
    };
    Ok(ModalQuadratics {
        model: Mo::NAME.to_owned(),
        dof_names: Mo::DOF_NAMES.iter().map(|s| (*s).to_owned()).collect(),
        input_names: Mo::INPUT_NAMES.iter().map(|s| (*s).to_owned()).collect(),
        modes,
        max_real_part: modal.max_real_part,
        shapes,
        mck,
        input_force: acc(&lin.state_space.B),
        input_force_rate: acc(&lin.state_space.B_rate),
        state_space: lin.state_space,
        stiffness_gradient,
        input_stiffness_gradient,
    })
}

/// `dK/dq_k` from central differences of the analytic Jacobian: the
/// acceleration rows of [`Model::jacobian`] are `-M^-1 K`, so
/// `dK/dq_k = -M (d A_(q'', q) / dq_k)` with the mass matrix at `x`
/// (constant mass). Step `1e-6 max(1, |q_k|)`. A check of
/// [`Model::stiffness_gradient`] against the first derivatives.
///
/// # Errors
/// [`AnalysisError::NonFinite`] for a non-finite Jacobian or mass matrix.
pub fn stiffness_gradient_from_jacobian<Mo, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    x: &SVector<f64, NX>,
    u: &InputSample<NU>,
) -> Result<[SMatrix<f64, NQ, NQ>; NQ], AnalysisError>
where
    Mo: Model<NQ, NX, NU>,
{
    let m = model.mass_matrix(x);
    let out: [SMatrix<f64, NQ, NQ>; NQ] = core::array::from_fn(|k| {
        let h = 1e-6 * x[k].abs().max(1.0);
        let mut xp = *x;
        xp[k] += h;
        let mut xm = *x;
        xm[k] -= h;
        let (jp, jm) = (model.jacobian(&xp, u), model.jacobian(&xm, u));
        let da =
            SMatrix::<f64, NQ, NQ>::from_fn(|i, j| (jp[(NQ + i, j)] - jm[(NQ + i, j)]) / (2.0 * h));
        -(m * da)
    });
    if m.iter().any(|v| !v.is_finite()) || out.iter().any(|d| d.iter().any(|v| !v.is_finite())) {
        return Err(AnalysisError::NonFinite {
            context: "jacobian or mass matrix",
        });
    }
    Ok(out)
}

fn pair_of(c: Complex<f64>) -> [f64; 2] {
    [c.re, c.im]
}

fn check_omega(omega: f64) -> Result<(), AnalysisError> {
    if omega.is_finite() && omega > 0.0 {
        Ok(())
    } else {
        Err(AnalysisError::InvalidSetting {
            name: "omega",
            value: omega,
            reason: "must be finite and positive (rad/s)",
        })
    }
}

/// Thresholds first (ascending), then those without one; ties by `|S|`.
fn rank(threshold: Option<f64>, s: f64) -> (bool, f64, f64) {
    (threshold.is_none(), threshold.unwrap_or(0.0), s.abs())
}

fn by_rank(p: (bool, f64, f64), q: (bool, f64, f64)) -> core::cmp::Ordering {
    p.0.cmp(&q.0)
        .then(p.1.total_cmp(&q.1))
        .then(p.2.total_cmp(&q.2))
}

impl<const NQ: usize, const NX: usize, const NU: usize> ModalQuadratics<NQ, NX, NU> {
    fn mode(&self, r: usize) -> Result<&ResonanceMode, AnalysisError> {
        self.modes.get(r).ok_or(AnalysisError::InvalidSetting {
            name: "mode index",
            value: r as f64,
            reason: "no mode with this index",
        })
    }

    fn phi(&self, r: usize) -> SVector<f64, NQ> {
        self.shapes.column(r).into_owned()
    }

    /// `dK / d phi_t = sum_k phi_t,k dK/dq_k`.
    fn directional_gradient(&self, t: usize) -> SMatrix<f64, NQ, NQ> {
        let phi = self.phi(t);
        let mut out = SMatrix::<f64, NQ, NQ>::zeros();
        for (k, dk) in self.stiffness_gradient.iter().enumerate() {
            out += dk * phi[k];
        }
        out
    }

    /// `Gamma_rst = phi_r^T (dK / d phi_t) phi_s` (module docs); `None`
    /// for an index out of range.
    pub fn gamma(&self, r: usize, s: usize, t: usize) -> Option<f64> {
        if r >= NQ || s >= NQ || t >= NQ {
            return None;
        }
        Some(
            self.phi(r)
                .dot(&(self.directional_gradient(t) * self.phi(s))),
        )
    }

    /// The quadratic coefficients of the pair (driver `a`, parametric `b`).
    ///
    /// # Errors
    /// [`AnalysisError::InvalidSetting`] for a mode index out of range.
    pub fn pair_coefficients(&self, a: usize, b: usize) -> Result<PairCoefficients, AnalysisError> {
        self.mode(a)?;
        self.mode(b)?;
        let (pa, pb) = (self.phi(a), self.phi(b));
        let (da, db) = (self.directional_gradient(a), self.directional_gradient(b));
        let gamma_aaa = pa.dot(&(da * pa));
        let gamma_abb = pa.dot(&(db * pb));
        let gamma_bab = pb.dot(&(db * pa));
        let gamma_bba = pb.dot(&(da * pb));
        Ok(PairCoefficients {
            gamma_aaa,
            gamma_abb,
            gamma_bab,
            gamma_bba,
            alpha1: 0.5 * gamma_aaa,
            alpha2: 0.5 * gamma_abb,
            alpha3: 0.5 * (gamma_bab + gamma_bba),
        })
    }

    /// `F_r = phi_r^T (B + i w B_rate) W` (generalized force per sqrt(kg)
    /// per unit input amplitude) at `omega` (rad/s).
    ///
    /// # Errors
    /// [`AnalysisError::InvalidSetting`] for a mode index out of range.
    pub fn modal_forcing(
        &self,
        r: usize,
        omega: f64,
        pattern: &InputPattern<NU>,
    ) -> Result<Complex<f64>, AnalysisError> {
        self.mode(r)?;
        Ok(modal_forcing_dense(
            self.phi(r).as_slice(),
            &super::to_dynamic(&self.input_force),
            &super::to_dynamic(&self.input_force_rate),
            omega,
            pattern.weights.as_slice(),
        ))
    }

    /// `gamma_r = sum_l W_l phi_r^T (dK/du_l) phi_r` (1/s^2 per unit input
    /// amplitude): the direct modulation of mode `r`'s stiffness by the
    /// inputs.
    ///
    /// # Errors
    /// [`AnalysisError::InvalidSetting`] for a mode index out of range.
    pub fn direct_modulation(
        &self,
        r: usize,
        pattern: &InputPattern<NU>,
    ) -> Result<Complex<f64>, AnalysisError> {
        self.mode(r)?;
        let phi = self.phi(r);
        Ok(self
            .input_stiffness_gradient
            .iter()
            .zip(pattern.weights.iter())
            .map(|(g, w)| w * phi.dot(&(g * phi)))
            .sum())
    }

    /// The modulation `p_full` of mode `b`'s stiffness by the full linear
    /// response at `omega` (rad/s), per unit input amplitude (module
    /// docs); `None` when the response is unbounded (undamped resonance).
    ///
    /// # Errors
    /// [`AnalysisError::InvalidSetting`] for a mode index out of range or
    /// a bad `omega`; [`AnalysisError::NonFinite`] from the response.
    pub fn full_modulation(
        &self,
        b: usize,
        omega: f64,
        pattern: &InputPattern<NU>,
    ) -> Result<Option<Complex<f64>>, AnalysisError> {
        self.mode(b)?;
        check_omega(omega)?;
        let x = match phasor_response(&self.state_space, omega, &pattern.weights) {
            Ok(x) => x,
            Err(AnalysisError::SingularMatrix { .. }) => return Ok(None),
            Err(e) => return Err(e),
        };
        let phi = self.phi(b);
        let through_q: Complex<f64> = self
            .stiffness_gradient
            .iter()
            .enumerate()
            .map(|(k, dk)| x[k] * phi.dot(&(dk * phi)))
            .sum();
        Ok(Some(through_q + self.direct_modulation(b, pattern)?))
    }

    /// [`Self::pair`] at the excitation frequency `frequency_hz` (Hz).
    ///
    /// # Errors
    /// Those of [`Self::pair`].
    pub fn pair_hz(
        &self,
        a: usize,
        b: usize,
        frequency_hz: f64,
        pattern: &InputPattern<NU>,
        options: &ResonanceOptions,
    ) -> Result<ResonancePair, AnalysisError> {
        self.pair(
            a,
            b,
            2.0 * std::f64::consts::PI * frequency_hz,
            pattern,
            options,
        )
    }

    /// The pair (driver `a`, parametric `b`) at excitation frequency
    /// `omega` (rad/s; [`Self::pair_hz`] takes Hz): detunings, coefficients and the first-order
    /// threshold (module docs).
    ///
    /// # Errors
    /// [`AnalysisError::InvalidSetting`] for a mode index out of range,
    /// `a == b`, a mode that does not oscillate (`w^2 <= 0`), a bad
    /// `omega` or invalid options; [`AnalysisError::InvalidSetting`] for
    /// an input pattern with no excited input.
    pub fn pair(
        &self,
        a: usize,
        b: usize,
        omega: f64,
        pattern: &InputPattern<NU>,
        options: &ResonanceOptions,
    ) -> Result<ResonancePair, AnalysisError> {
        options.validate()?;
        check_omega(omega)?;
        pattern.check_excites()?;
        let (ma, mb) = (self.mode(a)?, self.mode(b)?);
        if a == b {
            return Err(AnalysisError::InvalidSetting {
                name: "mode index",
                value: b as f64,
                reason: "the driver and the parametric mode must differ",
            });
        }
        for m in [ma, mb] {
            if !m.oscillates() {
                return Err(AnalysisError::InvalidSetting {
                    name: "mode index",
                    value: m.index as f64,
                    reason: "the mode does not oscillate (w^2 <= 0)",
                });
            }
        }
        let (wa, wb) = (ma.omega, mb.omega);
        let (mu_a, mu_b) = (ma.modal_damping, mb.modal_damping);
        let sigma1 = omega - wa;
        let s = omega - 2.0 * wb;
        let coefficients = self.pair_coefficients(a, b)?;
        let alpha3 = coefficients.alpha3;
        let forcing = self.modal_forcing(a, omega, pattern)?;
        let direct = self.direct_modulation(b, pattern)?;
        let d = Complex::new(-2.0 * wa * sigma1, wa * mu_a);
        let required = 2.0 * wb * mu_b.hypot(s);

        // Dimensionless sizes of the modulations (options docs).
        let stiffness = wb * wb;
        let largest = ma
            .mass_normalized_shape
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        let floor = options.coupling_floor;
        let coupled = largest > 0.0 && alpha3.abs() / (largest * stiffness) > floor;
        let (modulation, threshold, no_threshold) = if !coupled {
            (direct, None, Some(NoThreshold::NoQuadraticCoupling))
        } else if d.norm() == 0.0 {
            // Undamped and exactly tuned: the first-order response of the
            // driver is unbounded, any forcing of it excites `b`.
            if forcing.norm() > 0.0 {
                (Complex::new(f64::INFINITY, 0.0), Some(0.0), None)
            } else {
                (direct, None, Some(NoThreshold::DriverNotExcited))
            }
        } else {
            let through = forcing * alpha3 / d;
            let p = through + direct;
            if through.norm() / stiffness <= floor {
                (p, None, Some(NoThreshold::DriverNotExcited))
            } else if p.norm() / stiffness <= floor {
                (p, None, Some(NoThreshold::Cancelled))
            } else {
                (p, Some(required / p.norm()), None)
            }
        };
        Ok(ResonancePair {
            driver: ma.clone(),
            parametric: mb.clone(),
            omega,
            frequency_hz: omega / (2.0 * std::f64::consts::PI),
            frequency_ratio: wa / wb,
            internal_detuning: wa - 2.0 * wb,
            external_detuning: sigma1,
            detuning_sum: s,
            coefficients,
            modal_forcing: pair_of(forcing),
            direct_modulation: pair_of(direct),
            modulation: pair_of(modulation),
            required_modulation: required,
            threshold,
            threshold_forcing: threshold.map(|a| a * forcing.norm()),
            no_threshold,
        })
    }

    /// The principal parametric resonance of mode `b` at `omega` (rad/s)
    /// under the full linear response (module docs).
    ///
    /// # Errors
    /// As [`Self::pair`].
    pub fn parametric(
        &self,
        b: usize,
        omega: f64,
        pattern: &InputPattern<NU>,
        options: &ResonanceOptions,
    ) -> Result<ParametricResonance, AnalysisError> {
        options.validate()?;
        check_omega(omega)?;
        pattern.check_excites()?;
        let mb = self.mode(b)?;
        if !mb.oscillates() {
            return Err(AnalysisError::InvalidSetting {
                name: "mode index",
                value: b as f64,
                reason: "the mode does not oscillate (w^2 <= 0)",
            });
        }
        let wb = mb.omega;
        let s = omega - 2.0 * wb;
        let required = 2.0 * wb * mb.modal_damping.hypot(s);
        let direct = self.direct_modulation(b, pattern)?;
        let full = self.full_modulation(b, omega, pattern)?;
        let (modulation, threshold, no_threshold) = match full {
            None => (
                Complex::new(f64::INFINITY, 0.0),
                None,
                Some(NoThreshold::UnboundedResponse),
            ),
            Some(p) if p.norm() / (wb * wb) > options.coupling_floor => {
                (p, Some(required / p.norm()), None)
            }
            Some(p) => (p, None, Some(NoThreshold::NotModulated)),
        };
        Ok(ParametricResonance {
            mode: mb.clone(),
            detuning_sum: s,
            direct_modulation: pair_of(direct),
            modulation: pair_of(modulation),
            required_modulation: required,
            threshold,
            no_threshold,
        })
    }

    fn table(
        &self,
        omega: Option<f64>,
        pattern: &InputPattern<NU>,
        options: &ResonanceOptions,
        mut pairs: Vec<ResonancePair>,
        mut parametric: Vec<ParametricResonance>,
    ) -> ResonanceTable {
        crate::order::sort_by(&mut pairs, |p, q| {
            by_rank(
                rank(p.threshold, p.detuning_sum),
                rank(q.threshold, q.detuning_sum),
            )
        });
        crate::order::sort_by(&mut parametric, |p, q| {
            by_rank(
                rank(p.threshold, p.detuning_sum),
                rank(q.threshold, q.detuning_sum),
            )
        });
        ResonanceTable {
            model: self.model.clone(),
            input_names: self.input_names.clone(),
            input_weights: pattern.weights.iter().map(|w| pair_of(*w)).collect(),
            omega,
            options: *options,
            max_real_part: self.max_real_part,
            modes: self.modes.clone(),
            pairs,
            parametric,
        }
    }

    /// Every pair near the 2:1 internal resonance, `|w_a / w_b - 2| <
    /// ratio_tolerance`, each evaluated at the excitation frequency
    /// `w = w_a` (`sigma1 = 0`, `S = sigma2`), ranked by threshold.
    ///
    /// # Errors
    /// [`AnalysisError::InvalidSetting`] for invalid options or an input
    /// pattern with no excited input.
    pub fn internal_resonances(
        &self,
        pattern: &InputPattern<NU>,
        options: &ResonanceOptions,
    ) -> Result<ResonanceTable, AnalysisError> {
        options.validate()?;
        pattern.check_excites()?;
        let mut pairs = Vec::new();
        for ma in self.modes.iter().filter(|m| m.oscillates()) {
            for mb in self.modes.iter().filter(|m| m.oscillates()) {
                if ma.index != mb.index
                    && (ma.omega / mb.omega - 2.0).abs() < options.ratio_tolerance
                {
                    pairs.push(self.pair(ma.index, mb.index, ma.omega, pattern, options)?);
                }
            }
        }
        Ok(self.table(None, pattern, options, pairs, Vec::new()))
    }

    /// [`Self::resonances_at`] at the excitation frequency `frequency_hz`
    /// (Hz).
    ///
    /// # Errors
    /// Those of [`Self::resonances_at`].
    pub fn resonances_at_hz(
        &self,
        frequency_hz: f64,
        pattern: &InputPattern<NU>,
        options: &ResonanceOptions,
    ) -> Result<ResonanceTable, AnalysisError> {
        self.resonances_at(2.0 * std::f64::consts::PI * frequency_hz, pattern, options)
    }

    /// The resonances at the excitation frequency `omega` (rad/s;
    /// [`Self::resonances_at_hz`] takes Hz): every
    /// pair of a driver with `|w_a - w| <= tol w` and a parametric mode
    /// with `|w_b - w / 2| <= tol w / 2` (`tol` the frequency tolerance),
    /// and every such parametric mode under the full linear response,
    /// each ranked by threshold.
    ///
    /// # Errors
    /// [`AnalysisError::InvalidSetting`] for a bad `omega`, invalid
    /// options or an input pattern with no excited input;
    /// [`AnalysisError::NonFinite`] from the linear response.
    pub fn resonances_at(
        &self,
        omega: f64,
        pattern: &InputPattern<NU>,
        options: &ResonanceOptions,
    ) -> Result<ResonanceTable, AnalysisError> {
        options.validate()?;
        check_omega(omega)?;
        pattern.check_excites()?;
        let tol = options.frequency_tolerance;
        let near_half = |m: &&ResonanceMode| {
            m.oscillates() && (m.omega - 0.5 * omega).abs() <= tol * 0.5 * omega
        };
        let near_full =
            |m: &&ResonanceMode| m.oscillates() && (m.omega - omega).abs() <= tol * omega;
        let mut pairs = Vec::new();
        let mut parametric = Vec::new();
        for mb in self.modes.iter().filter(near_half) {
            parametric.push(self.parametric(mb.index, omega, pattern, options)?);
            for ma in self.modes.iter().filter(near_full) {
                if ma.index != mb.index {
                    pairs.push(self.pair(ma.index, mb.index, omega, pattern, options)?);
                }
            }
        }
        Ok(self.table(Some(omega), pattern, options, pairs, parametric))
    }
}

/// `phi^T (B + i w B_rate) W` on dense matrices (compiled once, not per
/// model size): [`ModalQuadratics::modal_forcing`].
fn modal_forcing_dense(
    phi: &[f64],
    b: &DMatrix<f64>,
    b_rate: &DMatrix<f64>,
    omega: f64,
    weights: &[Complex<f64>],
) -> Complex<f64> {
    let phi = DVector::from_iterator(phi.len(), phi.iter().map(|v| Complex::new(*v, 0.0)));
    let b = b.map(|v| Complex::new(v, 0.0)) + b_rate.map(|v| Complex::new(0.0, omega * v));
    phi.dot(&(b * DVector::from_column_slice(weights)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::test_models::{Chain2, Mathieu};

    fn ok<T>(r: Result<T, AnalysisError>) -> T {
        match r {
            Ok(v) => v,
            Err(e) => panic!("{e}"),
        }
    }

    /// The damped Mathieu oscillator `x'' + 2 zeta w0 x' + w0^2 (1 + u) x = 0`:
    /// the principal parametric resonance needs `|u| > 4 zeta` at `w = 2 w0`
    /// (Nayfeh & Mook 1979, Sec. 5.2), and `2 sqrt(mu^2 + S^2) / w0` off it.
    #[test]
    fn mathieu_threshold_is_the_classical_one() {
        let model = Mathieu {
            w0: 3.0,
            zeta: 0.02,
        };
        let mq = ok(modal_quadratics(
            &model,
            &SVector::zeros(),
            &InputSample::zero(),
            &ModalOptions::default(),
        ));
        let pattern = InputPattern::in_phase();
        let options = ResonanceOptions::default();
        for s in [0.0, 0.05, -0.1] {
            let omega = 2.0 * model.w0 + s;
            let t = ok(mq.resonances_at(omega, &pattern, &options));
            assert!(t.pairs.is_empty(), "one mode: no pairs");
            assert_eq!(t.parametric.len(), 1);
            let p = &t.parametric[0];
            let mu = 2.0 * model.zeta * model.w0;
            let expected = 2.0 * mu.hypot(s) / model.w0;
            let got = p.threshold.unwrap_or(f64::NAN);
            assert!(
                (got - expected).abs() < 1e-8 * expected,
                "{got} vs {expected}"
            );
            // The modulation is the input's only: w0^2 per unit u.
            assert!((p.direct_modulation[0] - 9.0).abs() < 1e-6);
        }
    }

    #[test]
    fn a_linear_model_has_no_coupling_and_bad_settings_are_errors() {
        let model = Chain2::default();
        let mq = ok(modal_quadratics(
            &model,
            &SVector::zeros(),
            &InputSample::zero(),
            &ModalOptions::default(),
        ));
        // No inputs at all: nothing can be excited.
        let pattern = InputPattern::<0>::in_phase();
        assert!(matches!(
            mq.internal_resonances(&pattern, &ResonanceOptions::default()),
            Err(AnalysisError::InvalidSetting {
                name: "input pattern",
                ..
            })
        ));
        for (r, s, t) in [(0, 0, 0), (0, 1, 1), (1, 0, 1)] {
            assert_eq!(mq.gamma(r, s, t), Some(0.0));
        }
        assert!(mq.gamma(2, 0, 0).is_none());
        assert!(mq.pair_coefficients(0, 5).is_err());
        assert!(ResonanceOptions::default()
            .coupling_floor(-1.0)
            .validate()
            .is_err());
        assert!(InputPattern::<1>::single(1).is_err());
        assert!(InputPattern::<1>::phased([1.0], [f64::NAN]).is_err());
        assert!(matches!(
            InputPattern::named(&["z0"], "z1"),
            Err(AnalysisError::UnknownName { .. })
        ));
    }
}
