//! carbody: declare a railway vehicle model once, get generated equations
//! of motion with analytic Jacobians, and run the analyses of nonlinear
//! car body sway on it.
//!
//! ```
//! use carbody::model_core::{Model, InputSample};
//! use carbody::model_core::nalgebra::SVector;
//!
//! carbody::vehicle_model! {
//!     /// A mass on a spring and a damper, driven through its base.
//!     pub struct Oscillator {
//!         params {
//!             /// mass [kg]
//!             m: f64 = 2.0,
//!             /// stiffness [N/m]
//!             k: f64 = 800.0,
//!             /// damping [N s/m]
//!             c: f64 = 4.0,
//!         }
//!         inputs { /// base displacement [m]
//!             base }
//!         dofs { /// mass displacement [m]
//!             x: m }
//!         elements {
//!             suspension: spring_damper(k, c, x - base),
//!         }
//!     }
//! }
//!
//! let model = Oscillator::default();
//! let state = SVector::<f64, 2>::new(0.01, 0.0);
//! let dx = model.rhs(&state, &InputSample::zero());
//! assert_eq!(dx[1], -800.0 * 0.01 / 2.0);
//! ```

pub use model_core;
pub use model_macros;

pub mod airspring_vehicle;
pub mod cli;
pub mod continuation_cli;
pub mod figures;
pub mod format;
pub mod models;
pub mod output;
pub mod presets;
pub mod reproduce;
pub mod sway;
pub mod track_sway;

/// Declares a vehicle model; see the crate documentation and
/// `ARCHITECTURE.md` for the language.
///
/// This forwards to [`model_macros::vehicle_model!`] with the generated
/// code pointed at carbody's re-export of model-core, so that a crate
/// depending on carbody alone can declare models.
#[macro_export]
macro_rules! vehicle_model {
    ($($body:tt)*) => {
        $crate::model_macros::vehicle_model! { crate = $crate::model_core; $($body)* }
    };
}

/// The README's examples, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
