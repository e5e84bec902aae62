//! bearing-kinematics (work in progress).
#![warn(missing_docs)]
