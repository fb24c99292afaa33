//! Force elements with internal states, for models declared with
//! `vehicle_model!`'s `externals` section and `stateful(..)` elements.
//!
//! An element acts on a deflection `d` (m or rad, extension positive) with
//! rate `v`, and carries `NS` internal states `s` (gas masses and
//! temperatures of an air spring, say):
//!
//! ```text
//! s' = g(s, d, v)        f = f(s, d, v)        Q_i = -n f dd/dq_i
//! ```
//!
//! `f` has the sign convention of a spring: positive when it pulls an
//! extended element back. The generated model integrates `s` with the
//! mechanical state and assembles its analytic Jacobian from the partial
//! derivatives below by the chain rule.

use nalgebra::{SMatrix, SVector};

/// Partial derivatives of an element's force.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForcePartials<const NS: usize> {
    /// `df/ds`.
    pub ds: SVector<f64, NS>,
    /// `df/dd`.
    pub dd: f64,
    /// `df/dv`.
    pub dv: f64,
}

/// Partial derivatives of an element's state rates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StatePartials<const NS: usize> {
    /// `dg/ds`.
    pub ds: SMatrix<f64, NS, NS>,
    /// `dg/dd`.
    pub dd: SVector<f64, NS>,
    /// `dg/dv`.
    pub dv: SVector<f64, NS>,
}

/// A force element with `NS` internal states.
pub trait StatefulElement<const NS: usize>: Sync {
    /// Internal state at rest at zero deflection.
    fn rest_state(&self) -> SVector<f64, NS>;
    /// Force along the deflection (N or N m), spring sign convention.
    fn force(&self, s: &SVector<f64, NS>, d: f64, v: f64) -> f64;
    /// Partial derivatives of [`StatefulElement::force`].
    fn force_partials(&self, s: &SVector<f64, NS>, d: f64, v: f64) -> ForcePartials<NS>;
    /// Rates of the internal states.
    fn state_rate(&self, s: &SVector<f64, NS>, d: f64, v: f64) -> SVector<f64, NS>;
    /// Partial derivatives of [`StatefulElement::state_rate`].
    fn state_partials(&self, s: &SVector<f64, NS>, d: f64, v: f64) -> StatePartials<NS>;
}
