//! Typed errors of the runtime.

use thiserror::Error;

use crate::number::Shortest;

/// A parameter could not be read or set.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ParamError {
    /// No parameter has this name.
    #[error("unknown parameter `{name}`; valid: {valid}")]
    Unknown {
        /// The name asked for.
        name: String,
        /// The declared names, comma separated.
        valid: String,
    },
    /// The value is NaN or infinite.
    #[error("parameter `{name}` must be finite, got {}", Shortest(*value))]
    NonFinite {
        /// Parameter name.
        name: String,
        /// The rejected value.
        value: f64,
    },
    /// The value is outside the physically meaningful range.
    #[error("parameter `{name}` = {} is invalid: {reason}", Shortest(*value))]
    Invalid {
        /// Parameter name.
        name: String,
        /// The rejected value.
        value: f64,
        /// Why it is rejected.
        reason: String,
    },
}

impl ParamError {
    /// An [`ParamError::Unknown`] error listing the valid names.
    pub fn unknown(name: &str, valid: &[&str]) -> Self {
        Self::Unknown {
            name: name.to_owned(),
            valid: valid.join(", "),
        }
    }
}

/// An integration could not be carried to its end.
///
/// Reaching `t_end` is a result, not an error. Running out of step
/// attempts is an error ([`IntegrationError::StepLimit`]): a run that
/// stopped early is never returned as if it were complete.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum IntegrationError {
    /// The state became NaN or infinite (the response diverged).
    #[error("non-finite state at t = {} s (component `{component}`)", Shortest(*t))]
    NonFinite {
        /// Time of the step that produced it (s).
        t: f64,
        /// Name of the first non-finite state component.
        component: &'static str,
    },
    /// The adaptive step size fell below its minimum.
    #[error("step size {} s below the minimum at t = {} s", Shortest(*h), Shortest(*t))]
    StepSizeTooSmall {
        /// Time at which the step failed (s).
        t: f64,
        /// The rejected step size (s).
        h: f64,
    },
    /// A setting of the integration is invalid.
    #[error("invalid integration setting `{name}` = {}: {reason}", Shortest(*value))]
    InvalidSetting {
        /// Setting name.
        name: &'static str,
        /// The rejected value.
        value: f64,
        /// Why it is rejected.
        reason: &'static str,
    },
    /// The adaptive method used up its step attempts (accepted plus
    /// rejected) before reaching the end time.
    #[error("step limit `max_steps` = {max_steps} reached at t = {} s before the end time", Shortest(*t))]
    StepLimit {
        /// The limit on step attempts.
        max_steps: usize,
        /// Time of the last accepted step (s).
        t: f64,
    },
    /// A linear solve inside an implicit method failed.
    #[error("singular iteration matrix at t = {} s", Shortest(*t))]
    SingularMatrix {
        /// Time of the failed step (s).
        t: f64,
    },
}
