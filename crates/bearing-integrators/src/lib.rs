//! bearing-integrators (work in progress).
#![warn(missing_docs)]

pub mod problem;
pub use problem::{FirstOrderSystem, SecondOrderSystem};
