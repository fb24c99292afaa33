//! Time integrators generic over any [`crate::Model`].

mod trajectory;

pub use trajectory::{Outcome, Stats, Trajectory};
