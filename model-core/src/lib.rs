//! Runtime of carbody: the [`Model`] trait implemented by models that
//! `vehicle_model!` generates, excitations, integrators and the analyses
//! built on them. model-core never knows which models exist; everything
//! here is generic over [`Model`].

pub mod airspring;
pub mod analysis;
pub mod error;
pub mod excitation;
pub mod integrate;
pub mod model;

pub use error::{IntegrationError, ParamError};
pub use excitation::{Excitation, FnExcitation, Harmonic, PhasedHarmonic, Rest};
pub use model::{InputJacobian, InputSample, LinearMck, Model, ParamInfo};
pub use nalgebra;

/// Items used by generated code; not a public API.
#[doc(hidden)]
pub mod __private {
    pub use serde;
}
