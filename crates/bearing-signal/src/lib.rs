//! bearing-signal (work in progress).
#![warn(missing_docs)]
