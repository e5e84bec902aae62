//! bearing-faults (work in progress).
#![warn(missing_docs)]
