//! One module per figure group of the paper.

use crate::experiment::Experiment;

pub mod common;
pub mod fce_sweep;
pub mod fig06_07;
pub mod fig12_15;
pub mod forces;
pub mod load_case;
pub mod readings;
pub mod recordings;
pub mod table2;

/// All experiments in report order.
pub fn all() -> Vec<Box<dyn Experiment>> {
    vec![
        Box::new(table2::Table2),
        Box::new(fig06_07::Fig06_07),
        Box::new(load_case::Fig08_09),
        Box::new(load_case::Fig10_11),
        Box::new(fig12_15::Fig12_15),
        Box::new(forces::Fig16_21),
        Box::new(forces::Fig22_26),
        Box::new(fce_sweep::Fig27_32),
        Box::new(fce_sweep::Fig33_34),
        Box::new(readings::Readings),
        Box::new(recordings::Recordings),
    ]
}
