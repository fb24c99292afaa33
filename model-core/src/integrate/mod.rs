//! Time integrators generic over any [`crate::Model`].
//!
//! - [`Rk4`]: fixed-step classic Runge-Kutta, and the allocation-free
//!   single steps [`rk4_step`] / [`rk4_step_inplace`] for tight loops.
//! - [`Dopri5`]: adaptive Dormand-Prince 5(4) with dense output
//!   ([`DenseSolution`], [`DenseStep`]).
//! - [`Rodas4`]: adaptive L-stable Rosenbrock 4(3) for stiff models, with
//!   the model's analytic Jacobian ([`Rodas4Stepper`] steps it by hand).
//!
//! Each integrator returns a [`Trajectory`] of stored samples, or only a
//! [`FinalState`] (`integrate_final`, `integrate_observe`) when nothing
//! is to be stored. Running out of step attempts is the error
//! [`crate::IntegrationError::StepLimit`].
//!
//! All three implement [`Stepper`], the one stepping interface the
//! analyses are written against: an allocation-free in-place step of the
//! state, or of the state with its variational matrix, with the
//! per-integration [`Stepper::Work`] owned by the caller. The adaptive
//! methods share [`Tolerances`].

mod dopri5;
mod rk4;
mod rosenbrock;
mod stepper;
mod trajectory;
mod validate;

pub use dopri5::{DenseSolution, DenseStep, Dopri5, DopriOutput, DopriWork, StepControl};
pub use rk4::{
    rk4_step, rk4_step_inplace, rk4_variational_step_inplace, FinalState, Rk4, Rk4Work, MAX_SAMPLES,
};
pub use rosenbrock::{Rodas4, Rodas4Stepper, Rodas4Work};
pub use stepper::{Stepper, Tolerances};
pub use trajectory::{Outcome, Stats, Trajectory};
