//! Runtime of carbody: the [`Model`] trait implemented by models that
//! `vehicle_model!` generates, excitations, integrators and the analyses
//! built on them. model-core never knows which models exist; everything
//! here is generic over [`Model`].
//!
//! ```
//! use model_core::integrate::Rk4;
//! use model_core::nalgebra::SVector;
//! use model_core::{Harmonic, Model};
//!
//! model_macros::vehicle_model! {
//!     /// A mass on a spring-damper, driven through its base.
//!     pub struct Oscillator {
//!         params { /// mass [kg]
//!             m: f64 = 1.0, /// stiffness [N/m]
//!             k: f64 = 400.0, /// damping [N s/m]
//!             c: f64 = 2.0 }
//!         inputs { /// base displacement [m]
//!             base }
//!         dofs { /// displacement [m]
//!             x: m }
//!         elements { suspension: spring_damper(k, c, x - base) }
//!     }
//! }
//!
//! let model = Oscillator::default();
//! let run = Rk4::new(1e-3)
//!     .integrate(&model, &Harmonic::from_hz(0.01, 2.0), 0.0, SVector::zeros(), 1.0)
//!     .expect("integrates");
//! assert_eq!(run.names, ["x", "x_dot"]);
//! assert_eq!(model.mass_matrix(&SVector::zeros())[(0, 0)], 1.0);
//! ```

pub mod airspring;
pub mod analysis;
pub mod dense;
pub mod element;
pub mod error;
pub mod excitation;
pub mod integrate;
pub mod model;
pub mod number;
pub mod order;
pub mod parallel;
pub mod registry;
pub mod roles;
pub mod track;

pub use element::{ForcePartials, StatePartials, StatefulElement};
pub use error::{IntegrationError, ParamError};
pub use excitation::{
    Excitation, FnExcitation, GridSamples, Harmonic, HarmonicExcitation, HarmonicForm,
    InputHarmonic, PhasedHarmonic, Recurrent, Rest,
};
pub use model::{InputJacobian, InputSample, LinearMck, Model, ParamInfo};
pub use nalgebra;
pub use registry::{DeclaredModel, ModelVisitor};
pub use roles::Roles;
pub use track::{
    two_bogie_distances, ProfileTrack, TrackError, TrackGeometry, TrackProfile, WheelsetTrack,
};

/// Items used by generated code; not a public API.
#[doc(hidden)]
pub mod __private {
    pub use serde;
}
