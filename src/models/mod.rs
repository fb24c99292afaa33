//! The models of the paper, declared with [`crate::vehicle_model!`].

pub mod three_dof;

pub use three_dof::{ThreeDof, ThreeDofParams};
