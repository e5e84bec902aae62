//! bearing-dynamics (work in progress).
#![warn(missing_docs)]
