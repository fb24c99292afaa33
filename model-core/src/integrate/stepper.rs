//! One stepping interface for every integrator, and the tolerances the
//! adaptive ones share.
//!
//! An analysis written against [`Stepper`] runs with any method: the
//! fixed-step [`super::Rk4`], the explicit adaptive [`super::Dopri5`] or
//! the L-stable [`super::Rodas4`] for stiff models. A stepper's settings
//! are immutable and shared (across threads, too); everything that changes
//! during one integration (the proposed step size, the controller's
//! memory, cached stages, the work counters) lives in its
//! [`Stepper::Work`], which the caller owns. A step reads and writes the
//! caller's time and state in place and never touches the heap.
//!
//! Besides the state, a stepper advances the variational equations
//!
//! ```text
//! X' = J(x(t), u(t)) X,        J = d rhs / dx,
//! ```
//!
//! (the sensitivity `X = dx(t)/dx(t0)`) together with the state, as one
//! augmented system `(x, X)` integrated by the same method
//! ([`Stepper::variational_step_inplace`]); the monodromy matrix of a
//! periodic orbit is `X` after one period. The adaptive methods control
//! the error of the whole augmented state.

use nalgebra::{SMatrix, SVector};

use super::trajectory::Stats;
use super::validate::{finite_positive, is_finite_non_negative, require};
use crate::error::IntegrationError;
use crate::excitation::Excitation;
use crate::model::Model;

/// Error tolerances of an adaptive method.
///
/// A component's allowed local error is `atol + rtol |x_i|` (for the
/// variational matrix of [`Stepper::variational_step_inplace`], the same
/// weights on each entry of `X`, which is dimensionless up to the ratio of
/// the state units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    /// Relative tolerance (dimensionless, >= 0).
    pub rtol: f64,
    /// Absolute tolerance, in the units of each state component (> 0).
    pub atol: f64,
}

impl Default for Tolerances {
    /// `rtol = 1e-6`, `atol = 1e-9`.
    fn default() -> Self {
        Self {
            rtol: 1e-6,
            atol: 1e-9,
        }
    }
}

impl Tolerances {
    /// Tolerances from a relative and an absolute one.
    pub fn new(rtol: f64, atol: f64) -> Self {
        Self { rtol, atol }
    }

    /// Sets the relative tolerance.
    #[must_use]
    pub fn with_rtol(mut self, rtol: f64) -> Self {
        self.rtol = rtol;
        self
    }

    /// Sets the absolute tolerance.
    #[must_use]
    pub fn with_atol(mut self, atol: f64) -> Self {
        self.atol = atol;
        self
    }

    /// Checks the tolerances.
    ///
    /// # Errors
    /// [`IntegrationError::InvalidSetting`] for a negative or non-finite
    /// `rtol` (`"rtol"`) or a non-positive or non-finite `atol`
    /// (`"atol"`).
    pub fn validate(&self) -> Result<(), IntegrationError> {
        require(
            is_finite_non_negative(self.rtol),
            "rtol",
            self.rtol,
            "must be finite and non-negative",
        )?;
        // A zero atol divides by zero where a component and its update vanish.
        finite_positive("atol", self.atol)
    }

    /// The weight `atol + rtol max(|a|, |b|)` of a component that moves
    /// from `a` to `b` in a step.
    pub(super) fn scale(&self, a: f64, b: f64) -> f64 {
        self.atol + self.rtol * a.abs().max(b.abs())
    }
}

/// A time integration method that advances a model step by step, in
/// place and without allocation.
///
/// `NX` is the state size; the methods are generic over the model and the
/// excitation. A step never passes `t_limit`: the last step before it is
/// shortened (or, for a fixed grid, lands on it). The floquet and steady
/// analyses (`crate::analysis`) are written against this trait.
pub trait Stepper<const NX: usize>: Sync {
    /// What changes during one integration: proposed step size,
    /// controller memory, cached stages and the work counters. Make a
    /// fresh one with [`Stepper::work`] for each independent integration.
    type Work: Clone + Send + core::fmt::Debug;

    /// Fresh work for an integration.
    fn work(&self) -> Self::Work;

    /// The work counters accumulated in `work`.
    fn stats(work: &Self::Work) -> Stats;

    /// Checks the settings.
    ///
    /// # Errors
    /// [`IntegrationError::InvalidSetting`] naming the first bad setting.
    fn validate(&self) -> Result<(), IntegrationError>;

    /// The step size when the method steps on the fixed grid `t0 + i dt`
    /// from the start of each `advance` (the stage times `t0 + i dt`,
    /// `t0 + i dt + dt / 2` and `t0 + i dt + dt`, each rounded as
    /// computed), `None` for an adaptive method (the default). Lets a
    /// caller that integrates the same interval many times tabulate the
    /// excitation at those times once.
    fn fixed_step(&self) -> Option<f64> {
        None
    }

    /// Takes one accepted step of the state `x` from time `*t` (s)
    /// towards `t_limit` (s), updating both in place. Does nothing when
    /// `*t >= t_limit`.
    ///
    /// # Errors
    /// [`IntegrationError::NonFinite`] when the state becomes NaN or
    /// infinite; for adaptive methods also
    /// [`IntegrationError::StepLimit`] when the step attempts counted in
    /// `work` reach the method's limit, [`IntegrationError::StepSizeTooSmall`]
    /// and, for implicit ones, [`IntegrationError::SingularMatrix`]. On an
    /// error `*t` and `x` are left at the last accepted step.
    #[allow(clippy::too_many_arguments)]
    fn step_inplace<M, E, const NQ: usize, const NU: usize>(
        &self,
        model: &M,
        excitation: &E,
        t: &mut f64,
        x: &mut SVector<f64, NX>,
        t_limit: f64,
        work: &mut Self::Work,
    ) -> Result<(), IntegrationError>
    where
        M: Model<NQ, NX, NU>,
        E: Excitation<NU>;

    /// Like [`Stepper::step_inplace`] for the augmented state `(x, X)` of
    /// the state and its variational equations `X' = J(x, u) X` (see the
    /// module docs): one step of the same method on both, the adaptive
    /// methods controlling the error of both.
    ///
    /// # Errors
    /// As [`Stepper::step_inplace`]; a non-finite column of `X` is
    /// reported under the name of the state component of that column.
    #[allow(clippy::too_many_arguments)]
    fn variational_step_inplace<M, E, const NQ: usize, const NU: usize>(
        &self,
        model: &M,
        excitation: &E,
        t: &mut f64,
        x: &mut SVector<f64, NX>,
        phi: &mut SMatrix<f64, NX, NX>,
        t_limit: f64,
        work: &mut Self::Work,
    ) -> Result<(), IntegrationError>
    where
        M: Model<NQ, NX, NU>,
        E: Excitation<NU>;

    /// Steps until `*t == t_limit` (s).
    ///
    /// # Errors
    /// [`IntegrationError::InvalidSetting`] for a non-finite `t_limit` or
    /// one before `*t`, and those of [`Stepper::step_inplace`].
    fn advance_inplace<M, E, const NQ: usize, const NU: usize>(
        &self,
        model: &M,
        excitation: &E,
        t: &mut f64,
        x: &mut SVector<f64, NX>,
        t_limit: f64,
        work: &mut Self::Work,
    ) -> Result<(), IntegrationError>
    where
        M: Model<NQ, NX, NU>,
        E: Excitation<NU>,
    {
        check_limit(*t, t_limit)?;
        while *t < t_limit {
            self.step_inplace(model, excitation, t, x, t_limit, work)?;
        }
        Ok(())
    }

    /// Steps the augmented state `(x, X)` until `*t == t_limit` (s).
    ///
    /// # Errors
    /// As [`Stepper::advance_inplace`].
    #[allow(clippy::too_many_arguments)]
    fn advance_variational_inplace<M, E, const NQ: usize, const NU: usize>(
        &self,
        model: &M,
        excitation: &E,
        t: &mut f64,
        x: &mut SVector<f64, NX>,
        phi: &mut SMatrix<f64, NX, NX>,
        t_limit: f64,
        work: &mut Self::Work,
    ) -> Result<(), IntegrationError>
    where
        M: Model<NQ, NX, NU>,
        E: Excitation<NU>,
    {
        check_limit(*t, t_limit)?;
        while *t < t_limit {
            self.variational_step_inplace(model, excitation, t, x, phi, t_limit, work)?;
        }
        Ok(())
    }
}

/// Checks that `t_limit` is finite and not before `t`.
pub(super) fn check_limit(t: f64, t_limit: f64) -> Result<(), IntegrationError> {
    require(
        t_limit.is_finite() && t_limit >= t,
        "t_limit",
        t_limit,
        "must be finite and not before the current time",
    )
}

/// [`IntegrationError::NonFinite`] at `t` for the first non-finite
/// component of `x` or, failing that, the first column of `phi` with a
/// non-finite entry (named after the state component of the column).
pub(super) fn finite_augmented<const NX: usize>(
    names: &[&'static str; NX],
    t: f64,
    x: &SVector<f64, NX>,
    phi: Option<&SMatrix<f64, NX, NX>>,
) -> Result<(), IntegrationError> {
    let bad_state = x.iter().position(|v| !v.is_finite());
    let bad_column = || {
        phi.and_then(|p| {
            p.column_iter()
                .position(|c| c.iter().any(|v| !v.is_finite()))
        })
    };
    match bad_state.or_else(bad_column) {
        None => Ok(()),
        Some(i) => Err(IntegrationError::NonFinite {
            t,
            component: names[i],
        }),
    }
}
