//! bearing-integrators (work in progress).
#![warn(missing_docs)]
