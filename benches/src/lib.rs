//! Models shared by the criterion benchmarks in `benches/` and by tests, so both measure the same
//! problems.
#![warn(missing_docs)]

mod diagnosis_record;
pub mod integrator_models;
mod runup_record;
pub mod timing;

pub use diagnosis_record::diagnosis_record;
pub use runup_record::{runup_record, RUNUP_FS_HZ, RUNUP_SAMPLES};
