//! bearing-contact (work in progress).
#![warn(missing_docs)]
