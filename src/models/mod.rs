//! The models of the paper, declared with [`crate::vehicle_model!`].

pub mod ten_dof;
pub mod three_dof;
pub mod three_dof_air;
pub mod three_dof_stops;

pub use ten_dof::{TenDof, TenDofParams};
pub use three_dof::{ThreeDof, ThreeDofParams};
pub use three_dof_air::{ThreeDofAirSpring, ThreeDofAirSpringParams};
pub use three_dof_stops::{ThreeDofBumpStops, ThreeDofBumpStopsParams};
