//! One module per figure group of the paper.

use crate::experiment::Experiment;

pub mod table2;

/// All experiments in report order.
pub fn all() -> Vec<Box<dyn Experiment>> {
    vec![Box::new(table2::Table2)]
}
