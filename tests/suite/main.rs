//! The integration tests of the carbody crate, in one test binary so the
//! crate graph is linked once: each file is a module; `common` holds the
//! hand-written equations of the paper and `cli_support` runs the binary.
//! The library's unit tests are here too (it has no test harness of its
//! own), grouped by source module and written against the public API.

mod airspring_cli;
mod airspring_vehicle;
mod analysis_cli;
mod bump_stops;
mod cli;
mod cli_arguments;
mod cli_fuzz;
mod cli_support;
mod common;
mod compare_measures;
mod continuation;
mod continuation_cli;
mod ensemble_cli;
mod figure_files;
mod figures;
mod jacobian_product;
mod language;
mod output_atomic;
mod platform_cli;
mod presets;
mod reproduce_cli;
mod reproduce_continued;
mod reproduce_crash;
mod reproduce_modes;
mod reproduce_output;
mod reproduce_sway;
mod resonance_finder;
mod shortest_outputs;
mod steady_8mm;
mod sway_analyses;
mod sway_cli;
mod ten_dof_cli;
mod ten_dof_equations;
mod ten_dof_modes_by_hand;
mod ten_dof_threshold;
mod three_dof_air;
mod three_dof_dynamics;
mod three_dof_equations;
mod track_sway;
