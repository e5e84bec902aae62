//! Shared models for the benchmarks (work in progress).
