//! The `bearing` command line (work in progress).
fn main() {}
