//! The checks shared by the integrators: settings, time spans and states.
//!
//! Each check names the setting it rejects; the messages are those the
//! integrators document, so one check serves every place it applies.

use nalgebra::SVector;

use crate::error::IntegrationError;

/// `Ok` when `ok`, else [`IntegrationError::InvalidSetting`] with this
/// name, value and reason.
pub(super) fn require(
    ok: bool,
    name: &'static str,
    value: f64,
    reason: &'static str,
) -> Result<(), IntegrationError> {
    if ok {
        Ok(())
    } else {
        Err(IntegrationError::InvalidSetting {
            name,
            value,
            reason,
        })
    }
}

/// Whether `value` is finite and `>= 0`.
pub(super) fn is_finite_non_negative(value: f64) -> bool {
    value.is_finite() && value >= 0.0
}

/// A step size, tolerance or spacing that must be finite and positive.
pub(super) fn finite_positive(name: &'static str, value: f64) -> Result<(), IntegrationError> {
    require(
        value.is_finite() && value > 0.0,
        name,
        value,
        "must be finite and positive",
    )
}

/// A time that must be finite.
pub(super) fn finite(name: &'static str, value: f64) -> Result<(), IntegrationError> {
    require(value.is_finite(), name, value, "must be finite")
}

/// A count that must be at least 1 (reported as the value 0).
pub(super) fn at_least_one(name: &'static str, count: usize) -> Result<(), IntegrationError> {
    require(count >= 1, name, 0.0, "must be at least 1")
}

/// Checks that `t0` and `t_end` are finite and `t_end >= t0`.
pub(super) fn span(t0: f64, t_end: f64) -> Result<(), IntegrationError> {
    finite("t0", t0)?;
    finite("t_end", t_end)?;
    require(t_end >= t0, "t_end", t_end, "must not be before t0")
}

/// [`IntegrationError::NonFinite`] at time `t` naming the first
/// non-finite component of `v`.
pub(super) fn finite_state<const NX: usize>(
    names: &[&'static str; NX],
    t: f64,
    v: &SVector<f64, NX>,
) -> Result<(), IntegrationError> {
    match v.iter().position(|c| !c.is_finite()) {
        None => Ok(()),
        Some(i) => Err(IntegrationError::NonFinite {
            t,
            component: names[i],
        }),
    }
}
