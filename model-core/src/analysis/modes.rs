//! Modal analysis: undamped natural frequencies and mode shapes from
//! `(M, K)`, damped frequencies and damping ratios from the state matrix
//! `A`, labels from DOF names, and the sway radius of lateral-roll modes.
//!
//! # Method
//! - Undamped modes solve `K phi = w^2 M phi`. When `M` and `K` are
//!   symmetric (to [`ModalOptions::symmetry_tolerance`]), the problem is
//!   reduced with the Cholesky factor `M = L L^T` to the symmetric
//!   `L^-1 K L^-T v = w^2 v`, `phi = L^-T v` (Golub & Van Loan, *Matrix
//!   Computations*, 4th ed., Sec. 8.7.2), so `phi^T M phi = 1`. Otherwise
//!   the eigenvalues of `M^-1 K` come from the real Schur form and each
//!   eigenvector from the null space of `M^-1 K - w^2 I`; complex
//!   eigenvalues and the imaginary parts of the shapes are reported, not
//!   dropped.
//! - Damped modes are the eigenvalues `lambda` of `A` (Schur form after
//!   balancing). Each undamped mode is matched to the eigenvalue, one of
//!   each conjugate pair, whose eigenvector's `q` part has the largest
//!   mass-weighted modal assurance criterion
//!   `MAC = |phi^T M psi|^2 / ((phi^T M phi) (psi^H M psi))` (Allemang &
//!   Brown, 1982) with the undamped shape, greedily from the best pair
//!   down; ties go to the eigenvalue whose modulus is closest to `w`.
//!   Then `damped_frequency_hz = |Im lambda| / 2 pi` and
//!   `damping_ratio = -Re lambda / |lambda|`.
//! - The kinetic-energy share of DOF `i` in a mode is
//!   `phi_i (M phi)_i / (phi^T M phi)` (it sums to 1; unit independent,
//!   unlike the raw components, which mix m and rad). The dominant DOF is
//!   the one with the largest share; the label names the DOFs whose share
//!   is at least [`ModalOptions::participation`]. A body whose lateral or
//!   roll DOF takes part sways when its other DOF of the pair has a share
//!   of at least [`ModalOptions::coupling`]: for the Table 2 car body the
//!   upper-centre sway is 98 % roll, yet a coupled lateral-roll mode.
//!
//! # Models with internal states
//! A model whose state holds more than `[q, q']` (`NX > 2 NQ`: the gas
//! masses and temperatures of thermodynamic air springs) has a `K` that
//! holds the internal states frozen: the `(M, K)` frequency is that of
//! a spring whose gas neither flows nor exchanges heat, not a natural
//! frequency of the model (for the 3-DOF on air springs the bounce is
//! 1.054 Hz frozen, 0.605 Hz from the state matrix). For such a model
//! [`Mode::frequency_hz`] is the undamped frequency `|lambda| / 2 pi` of
//! the matched state eigenvalue, the modes are ordered by it, and the
//! frozen value is kept as [`Mode::frozen_frequency_hz`]. Shapes, labels,
//! sway radii and the matching stay those of `(M, K)`. For a model
//! without internal states nothing changes: `frequency_hz` is
//! `sqrt(w^2) / 2 pi` and `frozen_frequency_hz` is absent.
//!
//! # Sway radius
//! For a lateral-roll mode of a body (by default the car body pair
//! `y_c`, `theta_c`), `rho = y / theta` of the undamped shape. With the
//! sign convention that a point at height `eta` above the centre of
//! gravity moves laterally by `y + theta eta`, the mode rotates about the
//! point `eta = -rho`: `rho > 0` (lateral and roll in phase, centre below
//! the centre of gravity) is the lower-centre sway with `R1 = rho`;
//! `rho < 0` (anti-phase, centre above) the upper-centre sway with
//! `R2 = |rho|`.

use std::fmt;

use nalgebra::{Cholesky, Complex, DMatrix, DVector, SMatrix, SVector, SymmetricEigen};
use serde::Serialize;

use super::linear::linearize;
use super::{dense_eigenvalues, non_negative, null_vector, to_dynamic, AnalysisError};
use crate::model::{InputSample, LinearMck, Model};

/// The kind of motion of a DOF, for labels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[non_exhaustive]
pub enum Motion {
    /// Vertical translation.
    Bounce,
    /// Lateral translation.
    Lateral,
    /// Longitudinal translation.
    Longitudinal,
    /// Rotation about the longitudinal axis.
    Roll,
    /// Rotation about the lateral axis.
    Pitch,
    /// Rotation about the vertical axis.
    Yaw,
}

impl Motion {
    /// Lowercase name used in labels (`"bounce"`, `"roll"`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Self::Bounce => "bounce",
            Self::Lateral => "lateral",
            Self::Longitudinal => "longitudinal",
            Self::Roll => "roll",
            Self::Pitch => "pitch",
            Self::Yaw => "yaw",
        }
    }
}

/// What a DOF is: which body, which motion.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct DofRole {
    /// Body name as it should appear in labels (e.g. `"car body"`).
    pub body: String,
    /// The motion of that body the DOF describes.
    pub motion: Motion,
}

impl DofRole {
    /// A role from a body name and a motion.
    pub fn new(body: impl Into<String>, motion: Motion) -> Self {
        Self {
            body: body.into(),
            motion,
        }
    }
}

/// Maps DOF names to their roles, for mode labels.
///
/// Implemented by [`RailwayNames`] (the default) and by any closure
/// `Fn(&str) -> Option<DofRole>`. A DOF without a role appears in labels
/// under its own name.
pub trait LabelRule {
    /// The role of the DOF called `dof`, if the rule knows it.
    fn role(&self, dof: &str) -> Option<DofRole>;
}

impl<F> LabelRule for F
where
    F: Fn(&str) -> Option<DofRole>,
{
    fn role(&self, dof: &str) -> Option<DofRole> {
        self(dof)
    }
}

/// The default [`LabelRule`]: railway DOF names `<motion>_<body>`.
///
/// Motion prefixes: `z` bounce, `y` lateral, `x` longitudinal, `theta`
/// roll, `phi` pitch, `psi` yaw (the project's convention: the car body's
/// `phi_c` is pitch and `theta_c` roll, a bogie's `phi_b1` is pitch).
/// Body suffixes: `c` car body, `b<n>` bogie n, `w<n>` wheelset n; a
/// DOF with any other name has no role and is labelled by its own name
/// (a quarter car's `z_s` is "z_s", not a body "s"). So `y_b2` is
/// "bogie 2 lateral".
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RailwayNames;

impl LabelRule for RailwayNames {
    fn role(&self, dof: &str) -> Option<DofRole> {
        let (prefix, suffix) = dof.split_once('_')?;
        let motion = match prefix {
            "z" => Motion::Bounce,
            "y" => Motion::Lateral,
            "x" => Motion::Longitudinal,
            "theta" => Motion::Roll,
            "phi" => Motion::Pitch,
            "psi" => Motion::Yaw,
            _ => return None,
        };
        if suffix.is_empty() {
            return None;
        }
        let numbered = |tag: &str, name: &str| -> Option<String> {
            let rest = suffix.strip_prefix(tag)?;
            if rest.is_empty() {
                Some(name.to_owned())
            } else if rest.chars().all(|c| c.is_ascii_digit()) {
                Some(format!("{name} {rest}"))
            } else {
                None
            }
        };
        let body = if suffix == "c" {
            "car body".to_owned()
        } else if let Some(b) = numbered("b", "bogie") {
            b
        } else {
            // Not a railway body: the DOF is labelled by its own name.
            numbered("w", "wheelset")?
        };
        Some(DofRole { body, motion })
    }
}

/// Which (lateral, roll) DOF pair defines the sway radius.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
#[non_exhaustive]
pub enum SwayPair {
    /// `y_c` and `theta_c` when the model has both, else no sway radius.
    #[default]
    CarBody,
    /// These DOFs (an error if the model lacks one).
    Named {
        /// Lateral DOF (m).
        lateral: String,
        /// Roll DOF (rad).
        roll: String,
    },
    /// No sway radius.
    Off,
}

/// Settings of [`modal_analysis`].
#[derive(Clone)]
pub struct ModalOptions<'r> {
    /// Maps DOF names to roles for labels (default [`RailwayNames`]).
    pub label_rule: &'r dyn LabelRule,
    /// The DOF pair of the sway radius (default [`SwayPair::CarBody`]).
    pub sway_pair: SwayPair,
    /// Smallest kinetic-energy share (0..1) of a DOF that enters a mode's
    /// label, and of the sway pair for a sway radius (default 0.15).
    pub participation: f64,
    /// Smallest energy share of the second DOF of a body's lateral-roll
    /// pair for a mode of that body to be labelled a sway (default 1e-3).
    pub coupling: f64,
    /// `M` and `K` count as symmetric when `max |X_ij - X_ji|` is at most
    /// this times `max |X_ij|` (default `1e-9`).
    pub symmetry_tolerance: f64,
}

impl fmt::Debug for ModalOptions<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("ModalOptions")
            .field("label_rule", &"..")
            .field("sway_pair", &self.sway_pair)
            .field("participation", &self.participation)
            .field("coupling", &self.coupling)
            .field("symmetry_tolerance", &self.symmetry_tolerance)
            .finish()
    }
}

impl Default for ModalOptions<'static> {
    fn default() -> Self {
        Self {
            label_rule: &RailwayNames,
            sway_pair: SwayPair::CarBody,
            participation: 0.15,
            coupling: 1e-3,
            symmetry_tolerance: 1e-9,
        }
    }
}

impl<'r> ModalOptions<'r> {
    /// Uses another [`LabelRule`].
    #[must_use]
    pub fn label_rule<'s>(self, rule: &'s dyn LabelRule) -> ModalOptions<'s> {
        ModalOptions {
            label_rule: rule,
            sway_pair: self.sway_pair,
            participation: self.participation,
            coupling: self.coupling,
            symmetry_tolerance: self.symmetry_tolerance,
        }
    }

    /// Sets [`Self::sway_pair`].
    #[must_use]
    pub fn sway_pair(mut self, pair: SwayPair) -> Self {
        self.sway_pair = pair;
        self
    }

    /// Sets [`Self::participation`].
    #[must_use]
    pub fn participation(mut self, share: f64) -> Self {
        self.participation = share;
        self
    }

    /// Sets [`Self::coupling`].
    #[must_use]
    pub fn coupling(mut self, share: f64) -> Self {
        self.coupling = share;
        self
    }

    /// Sets [`Self::symmetry_tolerance`].
    #[must_use]
    pub fn symmetry_tolerance(mut self, tol: f64) -> Self {
        self.symmetry_tolerance = tol;
        self
    }

    fn validate(&self) -> Result<(), AnalysisError> {
        for (name, value) in [
            ("participation", self.participation),
            ("coupling", self.coupling),
        ] {
            if !(0.0..=1.0).contains(&value) {
                return Err(AnalysisError::InvalidSetting {
                    name,
                    value,
                    reason: "must be a share between 0 and 1",
                });
            }
        }
        non_negative("symmetry_tolerance", self.symmetry_tolerance)?;
        Ok(())
    }
}

/// One solution of `K phi = w^2 M phi`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct UndampedMode {
    /// Real part of the eigenvalue `w^2` (rad^2/s^2); negative for a
    /// statically unstable (divergent) mode.
    pub omega_squared: f64,
    /// Imaginary part of `w^2` (rad^2/s^2); zero when `M`, `K` are
    /// symmetric.
    pub omega_squared_imag: f64,
    /// Natural frequency `Re sqrt(w^2) / 2 pi` (Hz); 0 for a real
    /// negative `w^2`.
    pub frequency_hz: f64,
    /// Mode shape, scaled so that its largest `|component|` is 1 and that
    /// component positive (real part when complex).
    pub shape: Vec<f64>,
    /// Imaginary part of the shape in the same scaling (zeros when `M`,
    /// `K` are symmetric).
    pub shape_imag: Vec<f64>,
    /// `shape` scaled to `phi^T M phi = 1` (DOF units per sqrt(kg)).
    pub mass_normalized: Vec<f64>,
}

/// Largest `|X_ij - X_ji|` relative to the largest `|X_ij|` (0 for a zero
/// matrix).
fn asymmetry(x: &DMatrix<f64>) -> f64 {
    let scale = x.amax();
    if scale == 0.0 {
        return 0.0;
    }
    (x - x.transpose()).amax() / scale
}

/// Divides a complex vector by its largest-modulus component, so that
/// component becomes exactly `1`.
fn normalize_complex(v: &DVector<Complex<f64>>) -> DVector<Complex<f64>> {
    let mut best = 0;
    for i in 0..v.len() {
        if v[i].norm() > v[best].norm() {
            best = i;
        }
    }
    let pivot = v.get(best).copied().unwrap_or(Complex::new(1.0, 0.0));
    if pivot.norm() == 0.0 {
        return v.clone();
    }
    v.map(|c| c / pivot)
}

/// Scales a real vector so that its largest `|component|` is `+1`.
fn normalize_real(v: &DVector<f64>) -> DVector<f64> {
    let mut best = 0;
    for i in 0..v.len() {
        if v[i].abs() > v[best].abs() {
            best = i;
        }
    }
    // `+ 0.0` turns the -0.0 of exactly zero components into 0.0.
    match v.get(best) {
        Some(p) if *p != 0.0 => v.map(|c| c / *p + 0.0),
        _ => v.clone(),
    }
}

/// Undamped natural frequencies and mode shapes of `K phi = w^2 M phi`,
/// sorted by increasing `w^2` (see the module docs for the method).
///
/// `M` in kg (kg m^2), `K` in N/m (N m/rad); frequencies in Hz.
///
/// # Errors
/// [`AnalysisError::NonFinite`] for a NaN or infinite entry;
/// [`AnalysisError::MassNotPositiveDefinite`] when `M` is symmetric but
/// not positive definite, or when the shapes of the general path have no
/// positive modal mass; [`AnalysisError::SingularMatrix`] for a singular
/// `M` on the general path; [`AnalysisError::EigenNotConverged`] when an
/// eigenvalue iteration fails; [`AnalysisError::InvalidSetting`] for a
/// negative or NaN tolerance.
#[allow(non_snake_case)]
pub fn undamped_modes<const NQ: usize>(
    M: &SMatrix<f64, NQ, NQ>,
    K: &SMatrix<f64, NQ, NQ>,
    symmetry_tolerance: f64,
) -> Result<Vec<UndampedMode>, AnalysisError> {
    undamped_modes_dense(&to_dynamic(M), &to_dynamic(K), symmetry_tolerance)
}

/// [`undamped_modes`] on dense matrices (compiled once, not per size).
fn undamped_modes_dense(
    m: &DMatrix<f64>,
    k: &DMatrix<f64>,
    symmetry_tolerance: f64,
) -> Result<Vec<UndampedMode>, AnalysisError> {
    non_negative("symmetry_tolerance", symmetry_tolerance)?;
    if m.iter().chain(k.iter()).any(|v| !v.is_finite()) {
        return Err(AnalysisError::NonFinite {
            context: "mass or stiffness matrix",
        });
    }
    let (m, k) = (m.clone(), k.clone());
    let m_asym = asymmetry(&m);
    let mut modes = if m_asym <= symmetry_tolerance && asymmetry(&k) <= symmetry_tolerance {
        symmetric_modes(&m, &k, m_asym)?
    } else {
        general_modes(&m, &k)?
    };
    crate::order::sort_by(&mut modes, |a, b| {
        a.omega_squared
            .total_cmp(&b.omega_squared)
            .then(a.omega_squared_imag.total_cmp(&b.omega_squared_imag))
    });
    Ok(modes)
}

fn frequency_hz(omega_squared: Complex<f64>) -> f64 {
    omega_squared.sqrt().re.abs() / (2.0 * std::f64::consts::PI)
}

fn symmetric_modes(
    m: &DMatrix<f64>,
    k: &DMatrix<f64>,
    m_asym: f64,
) -> Result<Vec<UndampedMode>, AnalysisError> {
    let n = m.nrows();
    let m_sym = (m + m.transpose()) * 0.5;
    let k_sym = (k + k.transpose()) * 0.5;
    let l = Cholesky::new(m_sym)
        .ok_or(AnalysisError::MassNotPositiveDefinite { asymmetry: m_asym })?
        .l();
    let singular = AnalysisError::SingularMatrix {
        context: "cholesky factor of the mass matrix",
    };
    // S = L^-1 K L^-T, formed by two triangular solves.
    let y = l.solve_lower_triangular(&k_sym).ok_or(singular.clone())?;
    let s = l
        .solve_lower_triangular(&y.transpose())
        .ok_or(singular.clone())?;
    let s = (&s + s.transpose()) * 0.5;
    let eig = SymmetricEigen::try_new(s, f64::EPSILON, 100 * n * n + 1000).ok_or(
        AnalysisError::EigenNotConverged {
            context: "reduced stiffness matrix",
        },
    )?;
    let phi = l
        .transpose()
        .solve_upper_triangular(&eig.eigenvectors)
        .ok_or(singular)?;
    let mut modes = Vec::with_capacity(n);
    for (i, w2) in eig.eigenvalues.iter().enumerate() {
        let col: DVector<f64> = phi.column(i).into_owned();
        let shape = normalize_real(&col);
        // Same sign as `shape`, unit modal mass (phi^T M phi = v^T v = 1).
        let sign = if col.dot(&shape) < 0.0 { -1.0 } else { 1.0 };
        modes.push(UndampedMode {
            omega_squared: *w2,
            omega_squared_imag: 0.0,
            frequency_hz: frequency_hz(Complex::new(*w2, 0.0)),
            shape: shape.iter().copied().collect(),
            shape_imag: vec![0.0; n],
            mass_normalized: col.iter().map(|c| c * sign + 0.0).collect(),
        });
    }
    Ok(modes)
}

fn general_modes(m: &DMatrix<f64>, k: &DMatrix<f64>) -> Result<Vec<UndampedMode>, AnalysisError> {
    let n = m.nrows();
    let a = m
        .clone()
        .lu()
        .solve(k)
        .filter(|a| a.iter().all(|v| v.is_finite()))
        .ok_or(AnalysisError::SingularMatrix {
            context: "mass matrix",
        })?;
    let m_sym = (m + m.transpose()) * 0.5;
    let lambdas = dense_eigenvalues(&a, "mass-normalized stiffness matrix")?;
    let mut modes = Vec::with_capacity(n);
    for lambda in lambdas {
        let v = normalize_complex(&null_vector(&a, lambda, "undamped mode shape")?);
        let re: DVector<f64> = v.map(|c| c.re);
        let im: DVector<f64> = v.map(|c| c.im);
        let modal_mass = re.dot(&(&m_sym * &re));
        if !(modal_mass.is_finite() && modal_mass > 0.0) {
            return Err(AnalysisError::MassNotPositiveDefinite {
                asymmetry: asymmetry(m),
            });
        }
        modes.push(UndampedMode {
            omega_squared: lambda.re,
            omega_squared_imag: lambda.im,
            frequency_hz: frequency_hz(lambda),
            shape: re.iter().copied().collect(),
            shape_imag: im.iter().copied().collect(),
            mass_normalized: (re / modal_mass.sqrt()).iter().copied().collect(),
        });
    }
    Ok(modes)
}

/// Eigenvalues of a state matrix `A` (1/s), sorted by increasing modulus,
/// conjugate pairs adjacent (positive imaginary part first).
///
/// # Errors
/// [`AnalysisError::NonFinite`] for a NaN or infinite entry,
/// [`AnalysisError::EigenNotConverged`] when the QR iteration fails.
#[allow(non_snake_case)]
pub fn state_space_eigenvalues<const NX: usize>(
    A: &SMatrix<f64, NX, NX>,
) -> Result<Vec<Complex<f64>>, AnalysisError> {
    state_space_eigenvalues_dense(&to_dynamic(A))
}

/// [`state_space_eigenvalues`] of a dense matrix.
fn state_space_eigenvalues_dense(a: &DMatrix<f64>) -> Result<Vec<Complex<f64>>, AnalysisError> {
    let mut l = dense_eigenvalues(a, "state matrix")?;
    crate::order::sort_by(&mut l, |a, b| {
        a.norm()
            .total_cmp(&b.norm())
            .then(b.im.total_cmp(&a.im))
            .then(a.re.total_cmp(&b.re))
    });
    Ok(l)
}

/// The kind of a lateral-roll (sway) mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum SwayKind {
    /// Lateral and roll in phase (`rho > 0`): rotation centre below the
    /// centre of gravity; `R1 = rho`.
    LowerCentre,
    /// Lateral and roll in anti-phase (`rho < 0`): rotation centre above
    /// the centre of gravity; `R2 = |rho|`.
    UpperCentre,
}

/// The sway radius of a lateral-roll mode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sway {
    /// Lateral DOF of the pair.
    pub lateral_dof: String,
    /// Roll DOF of the pair.
    pub roll_dof: String,
    /// `rho = y / theta` of the undamped shape (m/rad).
    pub rho_m: f64,
    /// Lower- or upper-centre sway, from the sign of `rho`.
    pub kind: SwayKind,
    /// The sway radius `|rho|` (m): `R1` or `R2` of the paper.
    pub radius_m: f64,
}

/// One mode: undamped frequency and shape, with the matched damped
/// eigenvalue of the state matrix.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Mode {
    /// Undamped natural frequency (Hz): `sqrt(w^2) / 2 pi` of `(M, K)`
    /// for a model whose state is `[q, q']`; for a model with internal
    /// states (`NX > 2 NQ`), `|lambda| / 2 pi` of the matched state
    /// eigenvalue (see the module docs, "Models with internal states").
    pub frequency_hz: f64,
    /// For a model with internal states only: the undamped frequency of
    /// the frozen-state `(M, K)` (Hz), which holds the internal states
    /// fixed and is not a natural frequency of the model. Left out of
    /// the serialized form otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frozen_frequency_hz: Option<f64>,
    /// Undamped eigenvalue `w^2` (rad^2/s^2) of `(M, K)`, real part.
    pub omega_squared: f64,
    /// Imaginary part of `w^2` (non-symmetric `K` only).
    pub omega_squared_imag: f64,
    /// Damped frequency `|Im lambda| / 2 pi` of the matched state
    /// eigenvalue (Hz); 0 when that eigenvalue is real.
    pub damped_frequency_hz: f64,
    /// `-Re lambda / |lambda|` of the matched eigenvalue; 1 for a real
    /// negative eigenvalue (over- or critically damped), negative for a
    /// growing mode.
    pub damping_ratio: f64,
    /// The matched eigenvalue `lambda` of `A` as `[re, im]` (1/s).
    pub eigenvalue: [f64; 2],
    /// Mass-weighted MAC between the undamped shape and the `q` part of
    /// the matched eigenvector (1 for proportional damping).
    pub match_quality: f64,
    /// Undamped shape, largest `|component|` 1 and positive.
    pub shape: Vec<f64>,
    /// Imaginary part of the shape (non-symmetric `K` only).
    pub shape_imag: Vec<f64>,
    /// Shape scaled to unit modal mass.
    pub mass_normalized_shape: Vec<f64>,
    /// Kinetic-energy share of each DOF (sums to 1).
    pub energy_share: Vec<f64>,
    /// Name of the DOF with the largest energy share.
    pub dominant_dof: String,
    /// Label built from the participating DOFs' roles, e.g.
    /// `"car body lower-centre sway"`.
    pub label: String,
    /// Sway radius, when the sway pair takes part in the mode.
    pub sway: Option<Sway>,
}

/// Result of [`modal_analysis`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModalAnalysis {
    /// Model name, when analysed through [`modal_analysis`].
    pub model: Option<String>,
    /// DOF names, in the order of the shape components.
    pub dof_names: Vec<String>,
    /// Modes by increasing undamped frequency ([`Mode::frequency_hz`]).
    pub modes: Vec<Mode>,
    /// State eigenvalues (`[re, im]`, one of each conjugate pair) matched
    /// to no undamped mode: internal states, and the second real root of
    /// an overdamped mode.
    pub unmatched_eigenvalues: Vec<[f64; 2]>,
    /// Largest real part of all state eigenvalues (1/s); positive means
    /// the linearization is unstable.
    pub max_real_part: f64,
}

impl ModalAnalysis {
    /// The first mode whose label contains `text`.
    pub fn find(&self, text: &str) -> Option<&Mode> {
        self.modes.iter().find(|m| m.label.contains(text))
    }
}

/// Modal analysis of `model` linearized at `(x, u)` (typically a static
/// equilibrium from [`super::static_equilibrium`]); see the module docs
/// for the methods.
///
/// # Errors
/// Those of [`super::linearize`] and [`modal_analysis_of`].
pub fn modal_analysis<Mo, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    x: &SVector<f64, NX>,
    u: &InputSample<NU>,
    options: &ModalOptions<'_>,
) -> Result<ModalAnalysis, AnalysisError>
where
    Mo: Model<NQ, NX, NU>,
{
    let lin = linearize(model, x, u)?;
    let roles = Mo::ROLES;
    let mut result = if roles.is_empty() {
        modal_analysis_of(&Mo::DOF_NAMES, &lin.mck(), &lin.state_space.A, options)?
    } else {
        // The declared roles name the car body's DOFs (labels, and the
        // sway pair unless the options name another); the options' rule
        // labels the other DOFs.
        let names = Mo::DOF_NAMES;
        let base = options.label_rule;
        let rule = move |dof: &str| -> Option<DofRole> {
            let by_role = names
                .iter()
                .position(|n| *n == dof)
                .and_then(|i| roles.role_of(i))
                .map(|role| {
                    let motion = match role {
                        "bounce" => Motion::Bounce,
                        "lateral" => Motion::Lateral,
                        "roll" => Motion::Roll,
                        "pitch" => Motion::Pitch,
                        _ => Motion::Yaw,
                    };
                    DofRole::new("car body", motion)
                });
            by_role.or_else(|| base.role(dof))
        };
        let mut opts = options.clone().label_rule(&rule);
        if opts.sway_pair == SwayPair::CarBody {
            if let Some((l, r)) = roles.sway_pair() {
                opts.sway_pair = SwayPair::Named {
                    lateral: names[l].to_owned(),
                    roll: names[r].to_owned(),
                };
            }
        }
        modal_analysis_of(&Mo::DOF_NAMES, &lin.mck(), &lin.state_space.A, &opts)?
    };
    result.model = Some(Mo::NAME.to_owned());
    Ok(result)
}

/// Modal analysis from matrices: `mck` gives the undamped modes, the
/// state matrix `a` (state `[q, q', internal]`) the damped eigenvalues.
///
/// # Errors
/// Those of [`undamped_modes`] and [`state_space_eigenvalues`];
/// [`AnalysisError::UnknownDof`] when a [`SwayPair::Named`] DOF is not in
/// `dof_names`; [`AnalysisError::InvalidSetting`] for an invalid option or
/// when `NX < 2 NQ`.
pub fn modal_analysis_of<const NQ: usize, const NX: usize>(
    dof_names: &[&str; NQ],
    mck: &LinearMck<NQ>,
    a: &SMatrix<f64, NX, NX>,
    options: &ModalOptions<'_>,
) -> Result<ModalAnalysis, AnalysisError> {
    options.validate()?;
    if NX < 2 * NQ {
        return Err(AnalysisError::InvalidSetting {
            name: "NX",
            value: NX as f64,
            reason: "the state must hold the coordinates and their rates",
        });
    }
    modal_analysis_dense(
        dof_names,
        &to_dynamic(&mck.M),
        &to_dynamic(&mck.K),
        &to_dynamic(a),
        options,
    )
}

/// [`modal_analysis_of`] on dense matrices: `m`, `k` (`nq x nq`) and the
/// state matrix `a` (`nx x nx`), compiled once rather than per size.
fn modal_analysis_dense(
    dof_names: &[&str],
    m: &DMatrix<f64>,
    k: &DMatrix<f64>,
    a_dyn: &DMatrix<f64>,
    options: &ModalOptions<'_>,
) -> Result<ModalAnalysis, AnalysisError> {
    let nq = m.nrows();
    let nx = a_dyn.nrows();
    let sway_pair = resolve_sway_pair(dof_names, &options.sway_pair)?;
    let undamped = undamped_modes_dense(m, k, options.symmetry_tolerance)?;
    let m_sym = (m + m.transpose()) * 0.5;

    let all = state_space_eigenvalues_dense(a_dyn)?;
    let max_real_part = all.iter().map(|l| l.re).fold(f64::NEG_INFINITY, f64::max);
    let candidates: Vec<Complex<f64>> = all.into_iter().filter(|l| l.im >= 0.0).collect();
    let mut q_parts = Vec::with_capacity(candidates.len());
    for l in &candidates {
        let v = null_vector(a_dyn, *l, "state eigenvector")?;
        q_parts.push(DVector::from_iterator(nq, v.iter().take(nq).copied()));
    }

    // Mass-weighted MAC of every (undamped mode, candidate) pair.
    let mut pairs = Vec::with_capacity(undamped.len() * candidates.len());
    for (i, mode) in undamped.iter().enumerate() {
        let phi = DVector::from_iterator(nq, mode.shape.iter().map(|v| Complex::new(*v, 0.0)));
        let m_c = m_sym.map(|v| Complex::new(v, 0.0));
        let mphi = &m_c * &phi;
        let phi_m_phi = phi.dotc(&mphi).re;
        let omega = Complex::new(mode.omega_squared, mode.omega_squared_imag)
            .sqrt()
            .norm();
        for (j, psi) in q_parts.iter().enumerate() {
            let psi_m_psi = psi.dotc(&(&m_c * psi)).re;
            let cross = mphi.dotc(psi).norm_sqr();
            let mac = if phi_m_phi > 0.0 && psi_m_psi > 0.0 {
                cross / (phi_m_phi * psi_m_psi)
            } else {
                0.0
            };
            let modulus = candidates[j].norm();
            let distance = if omega > 0.0 && modulus > 0.0 {
                (modulus / omega).ln().abs()
            } else {
                (modulus - omega).abs()
            };
            pairs.push((i, j, mac, distance));
        }
    }
    // MACs within 1e-6 count as equal; the closer modulus wins.
    crate::order::sort_by(&mut pairs, |p, q| {
        let (mp, mq) = ((p.2 * 1e6).round(), (q.2 * 1e6).round());
        mq.total_cmp(&mp).then(p.3.total_cmp(&q.3))
    });
    let mut mode_match: Vec<Option<(usize, f64)>> = vec![None; undamped.len()];
    let mut taken = vec![false; candidates.len()];
    for (i, j, mac, _) in pairs {
        if mode_match[i].is_none() && !taken[j] {
            mode_match[i] = Some((j, mac));
            taken[j] = true;
        }
    }

    let mut modes = Vec::with_capacity(undamped.len());
    for (mode, matched) in undamped.into_iter().zip(mode_match) {
        let (j, mac) = matched.ok_or(AnalysisError::EigenNotConverged {
            context: "matching of damped to undamped modes",
        })?;
        let lambda = candidates[j];
        let modulus = lambda.norm();
        let shape = DVector::from_column_slice(&mode.shape);
        let mshape = &m_sym * &shape;
        let total = shape.dot(&mshape);
        let share: Vec<f64> = (0..nq)
            .map(|i| {
                if total != 0.0 {
                    shape[i] * mshape[i] / total
                } else {
                    0.0
                }
            })
            .collect();
        let dominant = (0..nq)
            .max_by(|p, q| share[*p].total_cmp(&share[*q]))
            .unwrap_or(0);
        let label = label_mode(dof_names, &mode.shape, &share, options);
        let sway = sway_pair.and_then(|(iy, it)| {
            sway_of(
                dof_names,
                &mode.shape,
                &share,
                iy,
                it,
                options.participation,
            )
        });
        // With internal states, `K` holds them frozen (an air spring's
        // gas at constant mass and temperature): the natural frequency is
        // that of the state-space eigenvalue.
        let (frequency_hz, frozen_frequency_hz) = if nx > 2 * nq {
            (
                modulus / (2.0 * std::f64::consts::PI),
                Some(mode.frequency_hz),
            )
        } else {
            (mode.frequency_hz, None)
        };
        modes.push(Mode {
            frequency_hz,
            frozen_frequency_hz,
            omega_squared: mode.omega_squared,
            omega_squared_imag: mode.omega_squared_imag,
            damped_frequency_hz: lambda.im.abs() / (2.0 * std::f64::consts::PI),
            damping_ratio: if modulus > 0.0 {
                -lambda.re / modulus
            } else {
                0.0
            },
            eigenvalue: [lambda.re, lambda.im],
            match_quality: mac,
            shape: mode.shape,
            shape_imag: mode.shape_imag,
            mass_normalized_shape: mode.mass_normalized,
            energy_share: share,
            dominant_dof: dof_names.get(dominant).copied().unwrap_or("").to_owned(),
            label,
            sway,
        });
    }
    if nx > 2 * nq {
        // By increasing frequency, as for a model without internal states
        // (a stable sort: equal frequencies keep the `(M, K)` order).
        modes.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
    }
    let unmatched_eigenvalues = candidates
        .iter()
        .zip(&taken)
        .filter(|(_, t)| !**t)
        .map(|(l, _)| [l.re, l.im])
        .collect();
    Ok(ModalAnalysis {
        model: None,
        dof_names: dof_names.iter().map(|s| (*s).to_owned()).collect(),
        modes,
        unmatched_eigenvalues,
        max_real_part,
    })
}

fn resolve_sway_pair(
    names: &[&str],
    pair: &SwayPair,
) -> Result<Option<(usize, usize)>, AnalysisError> {
    let index = |n: &str| names.iter().position(|d| *d == n);
    match pair {
        SwayPair::Off => Ok(None),
        SwayPair::CarBody => Ok(index("y_c").zip(index("theta_c"))),
        SwayPair::Named { lateral, roll } => {
            let find = |n: &str| {
                index(n).ok_or_else(|| AnalysisError::UnknownDof {
                    name: n.to_owned(),
                    valid: names
                        .iter()
                        .map(|d| format!("`{d}`"))
                        .collect::<Vec<_>>()
                        .join(", "),
                })
            };
            Ok(Some((find(lateral)?, find(roll)?)))
        }
    }
}

/// Roll components below this fraction of the largest shape component
/// count as zero: `y / theta` would only measure rounding.
const ROLL_FLOOR: f64 = 1e-6;

fn sway_of(
    names: &[&str],
    shape: &[f64],
    share: &[f64],
    lateral: usize,
    roll: usize,
    participation: f64,
) -> Option<Sway> {
    let (y, theta) = (*shape.get(lateral)?, *shape.get(roll)?);
    if share[lateral] + share[roll] < participation || theta.abs() < ROLL_FLOOR {
        return None;
    }
    let rho = y / theta;
    Some(Sway {
        lateral_dof: names[lateral].to_owned(),
        roll_dof: names[roll].to_owned(),
        rho_m: rho,
        kind: if rho > 0.0 {
            SwayKind::LowerCentre
        } else {
            SwayKind::UpperCentre
        },
        radius_m: rho.abs(),
    })
}

/// The label of a mode from the roles of its participating DOFs, in
/// order of decreasing energy share and grouped by body; a body whose
/// lateral or roll DOF takes part, with the other DOF of the pair coupled
/// (share at least `coupling`), sways: lower- or upper-centre by the sign
/// of lateral/roll.
fn label_mode(names: &[&str], shape: &[f64], share: &[f64], options: &ModalOptions<'_>) -> String {
    let roles: Vec<Option<DofRole>> = names.iter().map(|n| options.label_rule.role(n)).collect();
    let mut order: Vec<usize> = (0..names.len()).collect();
    order.sort_by(|p, q| share[*q].total_cmp(&share[*p]).then(p.cmp(q)));
    let mut taking_part: Vec<usize> = order
        .iter()
        .copied()
        .filter(|i| share[*i] >= options.participation)
        .collect();
    if taking_part.is_empty() {
        taking_part.extend(order.first().copied());
    }
    // The first DOF of a body with a given motion.
    let find = |body: &str, motion: Motion| {
        roles.iter().position(|r| {
            r.as_ref()
                .is_some_and(|r| r.body == body && r.motion == motion)
        })
    };

    // (body, motion words) in order of first appearance.
    let mut groups: Vec<(String, Vec<&'static str>)> = Vec::new();
    for i in taking_part {
        let Some(role) = &roles[i] else {
            groups.push((names[i].to_owned(), Vec::new()));
            continue;
        };
        let word = match role.motion {
            Motion::Lateral | Motion::Roll => {
                match (
                    find(&role.body, Motion::Lateral),
                    find(&role.body, Motion::Roll),
                ) {
                    (Some(iy), Some(it))
                        if share[iy].min(share[it]) >= options.coupling
                            && shape[iy] * shape[it] != 0.0 =>
                    {
                        if shape[iy] * shape[it] > 0.0 {
                            "lower-centre sway"
                        } else {
                            "upper-centre sway"
                        }
                    }
                    _ => role.motion.name(),
                }
            }
            other => other.name(),
        };
        match groups.iter_mut().find(|(b, _)| *b == role.body) {
            Some((_, words)) => {
                if !words.contains(&word) {
                    words.push(word);
                }
            }
            None => groups.push((role.body.clone(), vec![word])),
        }
    }
    groups
        .into_iter()
        .map(|(body, words)| {
            if words.is_empty() {
                body
            } else {
                format!("{body} {}", words.join(" + "))
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::test_models::{Chain2, ThreeDof};

    fn ok<T>(r: Result<T, AnalysisError>) -> T {
        match r {
            Ok(v) => v,
            Err(e) => panic!("{e}"),
        }
    }

    #[test]
    fn chain_frequencies_and_shapes_match_closed_form() {
        let model = Chain2::default();
        let (m1, m2, k1, k2) = (model.m1, model.m2, model.k1, model.k2);
        // det(K - w^2 M) = m1 m2 w^4 - (m1 k2 + m2 (k1 + k2)) w^2 + k1 k2.
        let b = m1 * k2 + m2 * (k1 + k2);
        let disc = (b * b - 4.0 * m1 * m2 * k1 * k2).sqrt();
        let w2 = [(b - disc) / (2.0 * m1 * m2), (b + disc) / (2.0 * m1 * m2)];
        let result = ok(modal_analysis(
            &model,
            &SVector::zeros(),
            &InputSample::zero(),
            &ModalOptions::default(),
        ));
        assert_eq!(result.modes.len(), 2);
        for (mode, w2) in result.modes.iter().zip(w2) {
            let f = w2.sqrt() / (2.0 * std::f64::consts::PI);
            println!(
                "chain: closed form {f:.9} Hz, computed {:.9} Hz",
                mode.frequency_hz
            );
            assert!((mode.frequency_hz - f).abs() <= 1e-12 * f);
            // x2 / x1 = (k1 + k2 - m1 w^2) / k2.
            let ratio = (k1 + k2 - m1 * w2) / k2;
            let expected = if ratio.abs() > 1.0 {
                [1.0 / ratio, 1.0]
            } else {
                [1.0, ratio]
            };
            for (computed, expected) in mode.shape.iter().zip(expected) {
                assert!((computed - expected).abs() < 1e-12, "{:?}", mode.shape);
            }
            // Unit modal mass, and phi^T K phi = w^2.
            let p = &mode.mass_normalized_shape;
            let mm = m1 * p[0] * p[0] + m2 * p[1] * p[1];
            let kk = (k1 + k2) * p[0] * p[0] - 2.0 * k2 * p[0] * p[1] + k2 * p[1] * p[1];
            assert!((mm - 1.0).abs() < 1e-12);
            assert!((kk - w2).abs() < 1e-9 * w2);
            // Undamped model: damped eigenvalue is i w.
            assert!(mode.damping_ratio.abs() < 1e-9);
            assert!((mode.damped_frequency_hz - f).abs() < 1e-9 * f);
            assert!(mode.match_quality > 1.0 - 1e-9);
        }
        assert!(result.unmatched_eigenvalues.is_empty());
    }

    #[test]
    fn proportional_damping_gives_closed_form_ratios() {
        // C = alpha K: zeta_i = alpha w_i / 2, w_d = w_i sqrt(1 - zeta_i^2).
        let alpha = 2e-3;
        let mut model = Chain2::default();
        model.c1 = alpha * model.k1;
        model.c2 = alpha * model.k2;
        let result = ok(modal_analysis(
            &model,
            &SVector::zeros(),
            &InputSample::zero(),
            &ModalOptions::default(),
        ));
        for mode in &result.modes {
            let w = mode.omega_squared.sqrt();
            let zeta = alpha * w / 2.0;
            let fd = w * (1.0 - zeta * zeta).sqrt() / (2.0 * std::f64::consts::PI);
            assert!((mode.damping_ratio - zeta).abs() < 1e-10, "{mode:?}");
            assert!((mode.damped_frequency_hz - fd).abs() < 1e-9 * fd);
            assert!(mode.match_quality > 1.0 - 1e-9);
        }
    }

    #[test]
    fn custom_label_rule_names_the_masses() {
        let rule = |dof: &str| -> Option<DofRole> {
            let n = dof.strip_prefix("x_")?;
            Some(DofRole::new(format!("mass {n}"), Motion::Longitudinal))
        };
        let options = ModalOptions::default().label_rule(&rule);
        let model = Chain2::default();
        let result = ok(modal_analysis(
            &model,
            &SVector::zeros(),
            &InputSample::zero(),
            &options,
        ));
        // Default chain: mode 1 is mostly mass 2, mode 2 mostly mass 1.
        assert_eq!(result.modes[0].dominant_dof, "x_2");
        assert_eq!(
            result.modes[0].label,
            "mass 2 longitudinal, mass 1 longitudinal"
        );
        assert_eq!(result.modes[1].dominant_dof, "x_1");
        // Without roles, labels are the DOF names.
        let bare = |_: &str| -> Option<DofRole> { None };
        let result = ok(modal_analysis(
            &model,
            &SVector::zeros(),
            &InputSample::zero(),
            &ModalOptions::default().label_rule(&bare),
        ));
        assert_eq!(result.modes[0].label, "x_2, x_1");
    }

    #[test]
    fn railway_names_know_the_ten_dof_model() {
        let expect = [
            ("z_b1", "bogie 1", Motion::Bounce),
            ("y_b1", "bogie 1", Motion::Lateral),
            ("phi_b1", "bogie 1", Motion::Pitch),
            ("z_b2", "bogie 2", Motion::Bounce),
            ("y_b2", "bogie 2", Motion::Lateral),
            ("phi_b2", "bogie 2", Motion::Pitch),
            ("z_c", "car body", Motion::Bounce),
            ("y_c", "car body", Motion::Lateral),
            ("phi_c", "car body", Motion::Pitch),
            ("theta_c", "car body", Motion::Roll),
            ("psi_w3", "wheelset 3", Motion::Yaw),
        ];
        for (name, body, motion) in expect {
            assert_eq!(
                RailwayNames.role(name),
                Some(DofRole::new(body, motion)),
                "{name}"
            );
        }
        assert_eq!(RailwayNames.role("q"), None);
        assert_eq!(RailwayNames.role("alpha_c"), None);
        assert_eq!(RailwayNames.role("z_"), None);
    }

    /// Eq. 13 linearized with Table 2: modes against a direct symmetric
    /// eigen-solution of `M^-1/2 K M^-1/2`, and the sway radii.
    #[test]
    #[allow(non_snake_case)]
    fn three_dof_modes_match_direct_eigensolution() {
        let model = ThreeDof::paper();
        let mck = model.mck();
        let result = ok(modal_analysis(
            &model,
            &SVector::zeros(),
            &InputSample::zero(),
            &ModalOptions::default(),
        ));
        assert_eq!(result.model.as_deref(), Some("ThreeDofLinear"));

        let m_half_inv =
            nalgebra::Matrix3::from_diagonal(&mck.M.diagonal().map(|m| 1.0 / m.sqrt()));
        let s = m_half_inv * mck.K * m_half_inv;
        let eig = nalgebra::SymmetricEigen::new(s);
        let mut order: Vec<usize> = (0..3).collect();
        order.sort_by(|a, b| eig.eigenvalues[*a].total_cmp(&eig.eigenvalues[*b]));
        for (mode, &k) in result.modes.iter().zip(&order) {
            let f = eig.eigenvalues[k].sqrt() / (2.0 * std::f64::consts::PI);
            assert!((mode.frequency_hz - f).abs() <= 1e-10 * f);
            let phi = m_half_inv * eig.eigenvectors.column(k);
            let phi = normalize_real(&DVector::from_column_slice(phi.as_slice()));
            for i in 0..3 {
                assert!(
                    (mode.shape[i] - phi[i]).abs() < 1e-9,
                    "{:?} vs {phi}",
                    mode.shape
                );
            }
            println!(
                "3-DOF: {:<28} f = {:.6} Hz, f_d = {:.6} Hz, zeta = {:.6}, \
                 shape = {:?}, sway = {:?}",
                mode.label,
                mode.frequency_hz,
                mode.damped_frequency_hz,
                mode.damping_ratio,
                mode.shape,
                mode.sway.as_ref().map(|s| s.rho_m)
            );
        }

        // Bounce decouples: w^2 = 4 kz / Mc, zeta = 4 cz / (2 sqrt(4 kz Mc)).
        let bounce = result.find("bounce");
        let bounce = bounce.map(|m| (m.frequency_hz, m.damping_ratio, m.dominant_dof.as_str()));
        let w1 = (4.0 * model.kz / model.mc).sqrt();
        let zeta1 = 4.0 * model.cz / (2.0 * (4.0 * model.kz * model.mc).sqrt());
        let (f, z, dof) = bounce.unwrap_or((0.0, 0.0, ""));
        assert_eq!(dof, "z_c");
        assert!((f - w1 / (2.0 * std::f64::consts::PI)).abs() < 1e-12);
        assert!((z - zeta1).abs() < 1e-9, "{z} vs {zeta1}");

        // One lower-centre (rho > 0) and one upper-centre (rho < 0) sway.
        let lower = result
            .find("lower-centre sway")
            .and_then(|m| m.sway.clone());
        let upper = result
            .find("upper-centre sway")
            .and_then(|m| m.sway.clone());
        let (Some(lower), Some(upper)) = (lower, upper) else {
            panic!("sway modes missing: {result:#?}");
        };
        assert_eq!(lower.kind, SwayKind::LowerCentre);
        assert!(lower.rho_m > 0.0 && lower.radius_m == lower.rho_m);
        assert_eq!(upper.kind, SwayKind::UpperCentre);
        assert!(upper.rho_m < 0.0 && upper.radius_m == -upper.rho_m);
        // The y-theta block is 2x2: with K_yy = 4 ky, K_yt = -4 ky h,
        // each rho solves (4 ky - Mc w^2) rho = 4 ky h, and the two shapes
        // are M-orthogonal: Mc rho1 rho2 + Jcx = 0.
        let product = lower.rho_m * upper.rho_m;
        assert!((product + model.jcx / model.mc).abs() < 1e-9);
        for m in &result.modes {
            if let Some(s) = &m.sway {
                let rho = s.rho_m;
                let lhs = (4.0 * model.ky - model.mc * m.omega_squared) * rho;
                assert!((lhs - 4.0 * model.ky * model.h).abs() < 1e-6 * 4.0 * model.ky);
            }
        }
        // Damped eigenvalues are those of A.
        let direct = ok(state_space_eigenvalues(
            &model.jacobian(&SVector::zeros(), &InputSample::zero()),
        ));
        for m in &result.modes {
            let l = Complex::new(m.eigenvalue[0], m.eigenvalue[1]);
            assert!(direct.iter().any(|d| (d - l).norm() < 1e-9 * l.norm()));
        }
        assert!(result.max_real_part < 0.0);
    }

    #[test]
    fn explicit_sway_pair_must_exist() {
        let model = ThreeDof::paper();
        let options = ModalOptions::default().sway_pair(SwayPair::Named {
            lateral: "y_c".into(),
            roll: "theta_cc".into(),
        });
        let r = modal_analysis(&model, &SVector::zeros(), &InputSample::zero(), &options);
        match r {
            Err(AnalysisError::UnknownDof { name, valid }) => {
                assert_eq!(name, "theta_cc");
                assert_eq!(valid, "`z_c`, `y_c`, `theta_c`");
            }
            other => panic!("{other:?}"),
        }
        let off = ModalOptions::default().sway_pair(SwayPair::Off);
        let r = ok(modal_analysis(
            &model,
            &SVector::zeros(),
            &InputSample::zero(),
            &off,
        ));
        assert!(r.modes.iter().all(|m| m.sway.is_none()));
    }

    #[test]
    #[allow(non_snake_case)]
    fn nonsymmetric_stiffness_uses_general_solver() {
        let M = SMatrix::<f64, 2, 2>::identity();
        // Real eigenvalues (5 -+ sqrt 3) / 2.
        let K = SMatrix::<f64, 2, 2>::new(2.0, 1.0, 0.5, 3.0);
        let modes = ok(undamped_modes(&M, &K, 1e-9));
        let expected = [(5.0 - 3f64.sqrt()) / 2.0, (5.0 + 3f64.sqrt()) / 2.0];
        for (mode, w2) in modes.iter().zip(expected) {
            assert!((mode.omega_squared - w2).abs() < 1e-12);
            assert_eq!(mode.omega_squared_imag, 0.0);
            let phi = SVector::<f64, 2>::from_column_slice(&mode.shape);
            assert!((K * phi - phi * w2).amax() < 1e-12);
            assert!(mode.shape_imag.iter().all(|v| v.abs() < 1e-12));
        }
        // Circulatory coupling: w^2 = 2 -+ i, reported with complex parts.
        let K = SMatrix::<f64, 2, 2>::new(2.0, 1.0, -1.0, 2.0);
        let modes = ok(undamped_modes(&M, &K, 1e-9));
        assert_eq!(modes.len(), 2);
        for mode in &modes {
            assert!((mode.omega_squared - 2.0).abs() < 1e-12);
            assert!((mode.omega_squared_imag.abs() - 1.0).abs() < 1e-12);
            assert!(mode.shape_imag.iter().any(|v| v.abs() > 0.5));
            let expected =
                Complex::new(2.0, mode.omega_squared_imag).sqrt().re / (2.0 * std::f64::consts::PI);
            assert!((mode.frequency_hz - expected).abs() < 1e-12);
        }
    }

    #[test]
    #[allow(non_snake_case)]
    fn indefinite_mass_is_an_error() {
        let M = SMatrix::<f64, 2, 2>::new(1.0, 0.0, 0.0, -1.0);
        let K = SMatrix::<f64, 2, 2>::identity();
        assert!(matches!(
            undamped_modes(&M, &K, 1e-9),
            Err(AnalysisError::MassNotPositiveDefinite { .. })
        ));
        let K = SMatrix::<f64, 2, 2>::new(1.0, f64::NAN, 0.0, 1.0);
        assert!(matches!(
            undamped_modes(&SMatrix::identity(), &K, 1e-9),
            Err(AnalysisError::NonFinite { .. })
        ));
    }

    #[test]
    fn modal_results_serialize() {
        let model = ThreeDof::paper();
        let result = ok(modal_analysis(
            &model,
            &SVector::zeros(),
            &InputSample::zero(),
            &ModalOptions::default(),
        ));
        fn assert_serialize<T: Serialize>(_: &T) {}
        assert_serialize(&result);
    }
}
