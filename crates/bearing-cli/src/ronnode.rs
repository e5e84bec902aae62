//! The RON document tree that keeps struct and enum-variant names: it lives with the sweep library
//! ([`bearing_sweep::node`]) and is re-exported here for the CLI's report writers.

pub use bearing_sweep::node::*;
