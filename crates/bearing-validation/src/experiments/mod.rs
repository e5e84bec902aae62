//! One module per figure group of the paper.

use crate::error::ValidationError;
use crate::experiment::Experiment;

pub mod common;
pub mod fce_sweep;
pub mod fig06_07;
pub mod fig12_15;
pub mod forces;
pub mod load_case;
pub mod readings;
pub mod recordings;
pub mod scenarios;
pub mod sim_to_real;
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
        Box::new(sim_to_real::SimToReal),
    ]
}

/// All experiments, in report order.
pub fn registry() -> Vec<Box<dyn Experiment>> {
    all()
}

/// Ids of all experiments, in report order.
pub fn experiment_ids() -> Vec<&'static str> {
    registry().iter().map(|e| e.id()).collect()
}

/// The experiments selected by `only` (all when empty); unknown ids are an error.
pub fn select(only: &[String]) -> Result<Vec<Box<dyn Experiment>>, ValidationError> {
    let all = registry();
    if only.is_empty() {
        return Ok(all);
    }
    let known = experiment_ids().join(", ");
    for id in only {
        if !all.iter().any(|e| e.id() == id) {
            return Err(ValidationError::UnknownExperiment(id.clone(), known));
        }
    }
    Ok(all
        .into_iter()
        .filter(|e| only.iter().any(|o| o == e.id()))
        .collect())
}
