//! Linear and stability analyses of any [`crate::Model`].
//!
//! - [`linear`](mod@linear): static equilibrium under constant inputs (Newton), the
//!   state-space matrices `A = d rhs / d x`, `B = d rhs / d u` at a point,
//!   and the second-order `M, C, K`.
//! - [`modes`](mod@modes): undamped natural frequencies and mass-normalized mode
//!   shapes from `(M, K)`, damped frequencies and damping ratios from the
//!   eigenvalues of `A`, mode labels built from DOF names, and the sway
//!   radius of a lateral-roll mode.
//! - [`floquet`](mod@floquet): periodic steady states under a periodic excitation
//!   (shooting), the monodromy matrix and its eigenvalues (the Floquet
//!   multipliers), the excitation amplitude at which a periodic response
//!   loses stability, and stability charts over a frequency x amplitude
//!   grid.
//! - [`invariants`](mod@invariants): a model's linear first integrals
//!   (`w^T f = 0` for every state and input, e.g. the gas mass of an air
//!   spring exchanged between bag and reservoir), detected from the left
//!   null space of the state Jacobian, which the Floquet analysis shoots
//!   on and judges stability without.
//! - [`continuation`](mod@continuation): periodic orbits of the forced
//!   system followed by pseudo-arclength continuation in the excitation
//!   frequency, amplitude or a model parameter (single and multiple
//!   shooting), with their Floquet multipliers, folds, period doublings
//!   and Neimark-Sacker points located, branch switching onto the
//!   period-doubled branch, and two-parameter curves of folds and period
//!   doublings.
//! - [`response`](mod@response): the linear frequency response
//!   `H(i w) = (i w I - A)^-1 (B + i w B_rate)` from every input (value and
//!   rate) to every state, and the response to several phased inputs.
//! - [`mms`](mod@mms): the method of multiple scales for the 2:1
//!   bounce-sway resonance of a 3-DOF car body (Eqs. 13-39): the
//!   coefficients of Eq. 16, steady states with their existence and
//!   slow-flow stability, the sway threshold and response curves.
//! - [`resonance`](mod@resonance): 2:1 internal and parametric resonances
//!   of any model: quadratic modal couplings from the stiffness gradient,
//!   the mode pairs near `w_a = 2 w_b` or an excitation frequency, and
//!   their first-order threshold input amplitudes, ranked.
//! - [`steady`](mod@steady): numerical steady-state amplitudes from time
//!   histories under a periodic excitation, envelope growth rates, and
//!   up/down sweeps that show jumps and hysteresis.
//!
//! Everything is generic over the model; sizes stay the model's const
//! generics on the hot paths (time stepping), and the dense eigenvalue
//! problems, off the hot path, use dynamically sized `nalgebra` matrices.

use nalgebra::{Complex, DMatrix, DVector, Schur, SVD};
use thiserror::Error;

use crate::error::IntegrationError;

pub mod continuation;
pub mod floquet;
pub mod invariants;
pub mod linear;
pub mod mms;
pub mod modes;
pub mod resonance;
pub mod response;
pub mod steady;
pub mod tune;

#[cfg(test)]
mod test_models;

pub use continuation::{
    continue_bifurcation, continue_orbits, orbit_at, switch_at_period_doubling, Bifurcation,
    BifurcationCurve, BifurcationKind, Branch, ContinuationError, ContinuationOptions,
    ContinuationPoint, CurvePoint, Detect, Forcing, Parameter, StateMeasure, StopReason,
};
pub use floquet::{
    floquet, floquet_from_neighbour, floquet_grid_rows, floquet_multipliers, floquet_refining,
    floquet_with, monodromy, monodromy_with, periodic_orbit, periodic_orbit_with, stability_chart,
    stability_chart_with, threshold_amplitude, threshold_amplitude_with, threshold_search,
    threshold_search_with, CellOutcome, ChartCell, EscapeRetry, FloquetAnalysis, FloquetOptions,
    GridOutcome, Monodromy, Multiplier, Neighbour, PeriodStepper, PeriodicOrbit, SpectralRk4,
    StabilityChart, Threshold, ThresholdOptions, ThresholdSearch, MAX_CHART_CELLS,
    MAX_RETRY_REFINEMENTS, MAX_SCAN_POINTS,
};
pub use invariants::{LinearInvariants, INVARIANT_TOLERANCE};
pub use linear::{
    linearize, second_order, state_space, static_equilibrium, Equilibrium, EquilibriumOptions,
    Linearization, StateSpace,
};
#[allow(deprecated)]
pub use mms::CarBodyParams;
pub use mms::{
    mms_amplitude_response, mms_frequency_response, mms_steady_states, mms_threshold,
    CoupledExistence, Detuning, MmsCoefficients, MmsSteadyState, MmsSteadyStates, PairEquations,
    Projection, SlowFlow, SlowFlowStability, SwayBranch, SwayFold, SwayShape, SwayThreshold,
};
pub use modes::{
    modal_analysis, modal_analysis_of, state_space_eigenvalues, undamped_modes, DofRole, LabelRule,
    ModalAnalysis, ModalOptions, Mode, Motion, RailwayNames, Sway, SwayKind, SwayPair,
    UndampedMode,
};
pub use resonance::{
    modal_quadratics, stiffness_gradient_from_jacobian, InputPattern, ModalQuadratics, NoThreshold,
    PairCoefficients, ParametricResonance, ResonanceMode, ResonanceOptions, ResonancePair,
    ResonanceTable,
};
pub use response::{frequency_response, phasor_response, transfer_matrix, FrequencyResponse};
pub use steady::{
    envelope_growth, envelope_growth_with, steady_response, steady_response_with, steady_responses,
    steady_sweep, AmplitudeMeasure, Convergence, EnvelopeGrowth, NotConverged, PeriodicForcing,
    Probe, ProbeKind, Reseed, SteadyOptions, SteadyResponse, StepMethod, SweepBranch,
    SweepDirection, SweepPoint, WindowAmplitude,
};
pub use tune::{select_mode, tune_frequency_ratio, ModeSelector, TuneOptions, TunedMode, Tuning};

/// An analysis could not produce its result.
///
/// A periodic response that becomes unstable, or escapes, while an
/// amplitude is varied is a result (see [`Threshold`]), not an error.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum AnalysisError {
    /// Newton's method found no static equilibrium.
    #[error(
        "static equilibrium not found after {iterations} newton iterations \
         (residual {residual:e}, tolerance {tolerance:e})"
    )]
    EquilibriumNotConverged {
        /// Newton iterations performed.
        iterations: usize,
        /// Final max-norm of the residual (units of the state rates).
        residual: f64,
        /// The residual tolerance asked for.
        tolerance: f64,
    },
    /// The shooting method found no periodic steady state.
    #[error(
        "periodic steady state not found after {iterations} shooting iterations \
         (residual {residual:e}, tolerance {tolerance:e})"
    )]
    ShootingNotConverged {
        /// Newton iterations performed.
        iterations: usize,
        /// Final max-norm of `x(T) - x(0)` (state units).
        residual: f64,
        /// The tolerance asked for (relative to `|x(0)|max`).
        tolerance: f64,
    },
    /// A linear system that the method must solve is singular.
    #[error("singular matrix in {context}")]
    SingularMatrix {
        /// Which solve failed (e.g. `"shooting"`).
        context: &'static str,
    },
    /// A matrix or vector that the method needs is NaN or infinite.
    #[error("non-finite value in {context}")]
    NonFinite {
        /// Where it appeared (e.g. `"mass matrix"`).
        context: &'static str,
    },
    /// The mass matrix is not symmetric positive definite.
    #[error("mass matrix is not symmetric positive definite (asymmetry {asymmetry:e})")]
    MassNotPositiveDefinite {
        /// Largest `|M_ij - M_ji|` relative to the largest `|M_ij|`.
        asymmetry: f64,
    },
    /// An eigenvalue or singular value iteration did not converge.
    #[error("eigenvalue iteration for {context} did not converge")]
    EigenNotConverged {
        /// Which matrix (e.g. `"state matrix"`).
        context: &'static str,
    },
    /// A DOF name given in the options is not a DOF of the model.
    #[error("unknown degree of freedom `{name}`; declared: {valid}")]
    UnknownDof {
        /// The name asked for.
        name: String,
        /// The declared DOF names, comma separated.
        valid: String,
    },
    /// A state or input name given to an analysis is not the model's.
    #[error("unknown {kind} `{name}`; declared: {valid}")]
    UnknownName {
        /// What was looked up (`"state"`, `"input"`).
        kind: &'static str,
        /// The name asked for.
        name: String,
        /// The declared names, comma separated.
        valid: String,
    },
    /// A setting of the analysis is invalid.
    #[error("invalid analysis setting `{name}` = {value}: {reason}")]
    InvalidSetting {
        /// Setting name.
        name: &'static str,
        /// The rejected value.
        value: f64,
        /// Why it is rejected.
        reason: &'static str,
    },
    /// The fixed-step integrator would need more steps per period than
    /// allowed to resolve the fastest eigenvalue of the Jacobian.
    #[error(
        "{required} rk4 steps per period needed to resolve the fastest eigenvalue \
         ({spectral_radius:e} 1/s), more than the limit {limit}; raise \
         `max_steps_per_period` or use a larger `max_h_lambda`"
    )]
    TooManySteps {
        /// Steps per period the rule `h |lambda|max <= max_h_lambda` asks for.
        required: usize,
        /// The configured limit.
        limit: usize,
        /// Largest eigenvalue modulus of the Jacobian at the start (1/s).
        spectral_radius: f64,
    },
    /// The time integration failed (typically: the response diverged).
    #[error(transparent)]
    Integration(#[from] IntegrationError),
    /// No mode matches a mode selector.
    #[error("no mode matches `{selector}`; modes: {available}")]
    ModeNotFound {
        /// The selector as given.
        selector: String,
        /// The modes' labels in frequency order, numbered from 1.
        available: String,
    },
    /// A parameter tuning has no solution in its search range.
    #[error("cannot tune `{param}`: {reason}")]
    TuningFailed {
        /// The tuned parameter.
        param: String,
        /// Why.
        reason: String,
    },
    /// A parameter name is not one of the model's.
    #[error(transparent)]
    Param(#[from] crate::ParamError),
}

/// `InvalidSetting` unless `value` is finite and non-negative.
pub(crate) fn non_negative(name: &'static str, value: f64) -> Result<(), AnalysisError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(AnalysisError::InvalidSetting {
            name,
            value,
            reason: "must be finite and non-negative",
        })
    }
}

/// A value with its name, as [`check_values`] reports it.
pub type Named = (&'static str, f64);

/// Checks named values in three passes, each in the given order: every
/// one of `finite` is finite, every one of `positive` is above zero and
/// every one of `non_negative` is not below zero. The first offender is
/// the error ([`AnalysisError::InvalidSetting`] with the reason "must be
/// finite", "must be positive" or "must not be negative").
///
/// # Errors
/// [`AnalysisError::InvalidSetting`] naming the first offending value.
pub fn check_values(
    finite: &[Named],
    positive: &[Named],
    non_negative: &[Named],
) -> Result<(), AnalysisError> {
    pass(finite, f64::is_finite, "must be finite")?;
    pass(positive, |v| v > 0.0, "must be positive")?;
    pass(non_negative, |v| v >= 0.0, "must not be negative")
}

/// The first of `values` for which `holds` is false, as the error.
fn pass(
    values: &[Named],
    holds: fn(f64) -> bool,
    reason: &'static str,
) -> Result<(), AnalysisError> {
    match values.iter().find(|(_, v)| !holds(*v)) {
        Some(&(name, value)) => Err(AnalysisError::InvalidSetting {
            name,
            value,
            reason,
        }),
        None => Ok(()),
    }
}

impl AnalysisError {
    /// True when the error means that the forced response left every
    /// neighbourhood of a periodic orbit: the integration produced a
    /// non-finite state, or shooting failed to converge or met a singular
    /// Jacobian.
    pub fn is_escape(&self) -> bool {
        matches!(
            self,
            Self::Integration(
                IntegrationError::NonFinite { .. } | IntegrationError::StepSizeTooSmall { .. }
            ) | Self::ShootingNotConverged { .. }
                | Self::SingularMatrix {
                    context: floquet::SHOOTING
                }
                | Self::NonFinite {
                    context: floquet::SHOOTING
                }
        )
    }
}

/// Iteration cap of the dense eigenvalue and singular value iterations,
/// per unit of matrix dimension squared.
const EIGEN_ITERATIONS_PER_N2: usize = 100;

/// Eigenvalues of a dense real matrix: Parlett-Reinsch balancing, then the
/// real Schur form by Francis' double-shift QR (Golub & Van Loan, *Matrix
/// Computations*, 4th ed., Alg. 7.5.2), as nalgebra implements it.
pub(crate) fn dense_eigenvalues(
    a: &DMatrix<f64>,
    context: &'static str,
) -> Result<Vec<Complex<f64>>, AnalysisError> {
    let n = a.nrows();
    if n == 0 {
        return Ok(Vec::new());
    }
    if a.iter().any(|v| !v.is_finite()) {
        return Err(AnalysisError::NonFinite { context });
    }
    if n == 1 {
        return Ok(vec![Complex::new(a[(0, 0)], 0.0)]);
    }
    let mut balanced = a.clone();
    // Balancing is a diagonal similarity: eigenvalues unchanged, rounding
    // errors of badly scaled models (stiffness/mass ratios of 1e3 next to
    // the identity block) much smaller.
    nalgebra::linalg::balancing::balance_parlett_reinsch(&mut balanced);
    let schur = Schur::try_new(
        balanced,
        f64::EPSILON,
        EIGEN_ITERATIONS_PER_N2 * n * n + 1000,
    )
    .ok_or(AnalysisError::EigenNotConverged { context })?;
    Ok(schur.complex_eigenvalues().iter().copied().collect())
}

/// A unit vector spanning (approximately) the null space of `a - lambda I`:
/// the right singular vector of the smallest singular value, by complex
/// SVD (Golub & Van Loan, Sec. 8.6). For a simple eigenvalue this is its
/// eigenvector.
pub(crate) fn null_vector(
    a: &DMatrix<f64>,
    lambda: Complex<f64>,
    context: &'static str,
) -> Result<DVector<Complex<f64>>, AnalysisError> {
    let n = a.nrows();
    let mut shifted: DMatrix<Complex<f64>> = a.map(|v| Complex::new(v, 0.0));
    for i in 0..n {
        shifted[(i, i)] -= lambda;
    }
    let svd = SVD::try_new(
        shifted,
        false,
        true,
        f64::EPSILON,
        EIGEN_ITERATIONS_PER_N2 * n * n + 1000,
    )
    .ok_or(AnalysisError::EigenNotConverged { context })?;
    let v_t = svd
        .v_t
        .as_ref()
        .ok_or(AnalysisError::EigenNotConverged { context })?;
    let mut smallest = 0;
    for (i, s) in svd.singular_values.iter().enumerate() {
        if *s < svd.singular_values[smallest] {
            smallest = i;
        }
    }
    // Rows of `V^H` are the conjugated right singular vectors.
    Ok(v_t.row(smallest).transpose().map(|c| c.conj()))
}

/// Copies a statically sized matrix into a dynamic one.
pub(crate) fn to_dynamic<const R: usize, const C: usize>(
    m: &nalgebra::SMatrix<f64, R, C>,
) -> DMatrix<f64> {
    DMatrix::from_column_slice(R, C, m.as_slice())
}
