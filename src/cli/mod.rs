//! The `carbody` command line.
//!
//! Exit codes: 0 success, 1 a run that failed (a diverging integration,
//! an I/O error while writing), 2 bad input (unknown model, preset or
//! parameter; invalid numbers; unreadable or malformed files). Errors are
//! one line on stderr; no partial output file is ever left behind.

mod airspring;
mod app;
mod builtin;
pub mod chart;
mod commands;
pub(crate) mod common;
pub mod compare;
mod continuation;
pub mod ensemble;
pub(crate) mod error;
mod generic;
mod merge;
mod modes;
mod params;
mod reproduce;
mod resonances;
mod response;
mod simulate;
mod study;
mod sway_args;
mod sweep;
pub mod threshold;
mod track;
mod tune;

pub use app::{App, ModelSpec};
pub use common::{parse_range, ModelName, MAX_RANGE_COUNT};
// Implementation details of the argument checks, public for the crate's
// tests.
#[doc(hidden)]
pub use airspring::values as airspring_values;
#[doc(hidden)]
pub use common::{bounded, positive, MAX_ROWS, MAX_STEPS};
pub use error::CliError;

/// Runs the `carbody` command line (`std::env::args`) and returns the
/// process exit code.
pub fn main() -> i32 {
    App::carbody().run_from(std::env::args_os())
}
