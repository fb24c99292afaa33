//! The integration tests of model-core, in one test binary: each file is
//! a module; `common` holds the hand-written paper equations they share.

mod common;

mod airspring;
mod continuation;
mod integrators;
mod invariants;
mod mms;
mod neighbour;
mod recurrence;
mod resonance;
mod threshold;
