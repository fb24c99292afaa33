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
//! is to be stored.

mod dopri5;
mod rk4;
mod rosenbrock;
mod trajectory;
mod validate;

pub use dopri5::{DenseSolution, DenseStep, Dopri5, DopriOutput, StepControl, Tolerances};
pub use rk4::{rk4_step, rk4_step_inplace, FinalState, Rk4};
pub use rosenbrock::{Rodas4, Rodas4Stepper};
pub use trajectory::{Outcome, Stats, Trajectory};
