//! Test models for the integrator benchmarks (filled in by the integrators issue).
