//! The `vehicle_model!` procedural macro.
