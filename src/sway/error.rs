//! Errors of the sway analyses, the checks of their settings, and the names of the analysis enums in outputs.

use super::*;

/// Largest initial roll (rad) a numerical run accepts: the perturbation
/// must stay in the linear range of the sway.
pub const MAX_INITIAL_ROLL_RAD: f64 = 1e-2;

/// A numerical run's roll envelope below this fraction of the initial
/// roll is not fitted: the sway has decayed. Far below it the roll is
/// lost in the rounding of the air spring deflections
/// `z_c +/- b theta_c - z_b` (their last bit, about `1e-16` of the
/// vertical deflection, is about `1e-18` rad of roll at a centimetre of
/// bounce), the roll stiffness of the springs vanishes from the computed
/// forces and the envelope stops falling at that level.
pub const DECAYED_ROLL_FRACTION: f64 = 1e-9;

/// A sway computation could not be done.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SwayError {
    /// A setting is out of range.
    #[error("invalid setting `{name}` = {value}: {reason}")]
    InvalidSetting {
        /// Setting name, as the command line spells it.
        name: &'static str,
        /// The rejected value.
        value: f64,
        /// Why it is rejected.
        reason: String,
    },
    /// The model has no sway mode of the kind asked for.
    #[error("no {kind} sway mode in the modal analysis{detail}")]
    NoSwayMode {
        /// `lower-centre` or `upper-centre`.
        kind: &'static str,
        /// Further detail (starts with `: ` when not empty).
        detail: String,
    },
    /// A parameter name or value was rejected.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// A preset could not be built or re-tuned.
    #[error(transparent)]
    Preset(#[from] PresetError),
    /// An analysis failed.
    #[error(transparent)]
    Analysis(#[from] AnalysisError),
    /// The method does not apply to the model.
    #[error("{reason}")]
    MethodNotApplicable {
        /// The method, as the command line spells it.
        method: &'static str,
        /// Why, and which methods apply.
        reason: String,
    },
}

impl SwayError {
    /// True when the error is caused by the input (a setting, a parameter
    /// name or value), not by the computation.
    pub fn is_bad_input(&self) -> bool {
        match self {
            Self::InvalidSetting { .. } | Self::Param(_) | Self::MethodNotApplicable { .. } => true,
            Self::Preset(e) => matches!(e, PresetError::Unknown { .. }),
            Self::Analysis(e) => matches!(
                e,
                AnalysisError::InvalidSetting { .. } | AnalysisError::UnknownDof { .. }
            ),
            Self::NoSwayMode { .. } => false,
        }
    }
}

pub(super) fn invalid(name: &'static str, value: f64, reason: impl Into<String>) -> SwayError {
    SwayError::InvalidSetting {
        name,
        value,
        reason: reason.into(),
    }
}

pub(super) fn check_positive(name: &'static str, v: f64) -> Result<f64, SwayError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(invalid(name, v, "must be finite and positive"))
    }
}

pub(super) fn check_non_negative(name: &'static str, v: f64) -> Result<f64, SwayError> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(invalid(name, v, "must be finite and not negative"))
    }
}

/// `lower-centre` or `upper-centre`.
pub fn kind_name(kind: SwayKind) -> &'static str {
    match kind {
        SwayKind::LowerCentre => "lower-centre",
        SwayKind::UpperCentre => "upper-centre",
    }
}

/// `exact` or `literal`.
pub fn projection_name(p: Projection) -> &'static str {
    match p {
        Projection::Literal => "literal",
        _ => "exact",
    }
}

/// `consistent` or `literal`.
pub fn detuning_name(d: Detuning) -> &'static str {
    match d {
        Detuning::Literal => "literal",
        _ => "consistent",
    }
}

/// `up` or `down`.
pub fn direction_name(d: SweepDirection) -> &'static str {
    match d {
        SweepDirection::Up => "up",
        SweepDirection::Down => "down",
    }
}
