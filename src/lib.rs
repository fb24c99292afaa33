//! carbody facade.
pub use model_core;
pub use model_macros;
