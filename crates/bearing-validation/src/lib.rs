//! bearing-validation (work in progress).
#![warn(missing_docs)]
