//! One module per figure group of the paper.

use crate::experiment::Experiment;

pub mod common;
pub mod fig06_07;
pub mod load_case;
pub mod table2;

/// All experiments in report order.
pub fn all() -> Vec<Box<dyn Experiment>> {
    vec![
        Box::new(table2::Table2),
        Box::new(fig06_07::Fig06_07),
        Box::new(load_case::Fig08_09),
        Box::new(load_case::Fig10_11),
    ]
}
