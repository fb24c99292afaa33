//! Time integrators generic over any [`crate::Model`].
