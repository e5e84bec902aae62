//! Models shared by the criterion benchmarks in `benches/` and by tests, so both measure the same
//! problems.
#![warn(missing_docs)]

pub mod integrator_models;
