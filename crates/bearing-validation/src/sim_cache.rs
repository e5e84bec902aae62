//! A shared cache so a simulation used by several experiments is run once.

use crate::simulation::{self, SimError, SimKey, SimResult, Simulation};
use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

type Slot = Arc<OnceLock<Result<Arc<SimResult>, SimError>>>;

/// Thread-safe memo of simulations keyed by [`Simulation::key`] (the scenario, not its label).
#[derive(Debug, Clone, Default)]
pub struct SimCache {
    slots: Arc<Mutex<HashMap<SimKey, Slot>>>,
}

impl SimCache {
    /// Returns the cached result or simulates (once, even under concurrent requests). A failed
    /// simulation is cached too: asking again returns the same error.
    pub fn get(&self, sim: &Simulation) -> Result<Arc<SimResult>, SimError> {
        let key = sim.key()?;
        let slot = {
            let mut m = self.slots.lock().unwrap_or_else(|p| p.into_inner());
            m.entry(key).or_default().clone()
        };
        slot.get_or_init(|| simulation::run(sim).map(Arc::new))
            .clone()
    }
    /// Number of distinct simulations held.
    pub fn len(&self) -> usize {
        self.slots.lock().map(|m| m.len()).unwrap_or(0)
    }
    /// True when nothing is cached.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Drops everything.
    pub fn clear(&self) {
        if let Ok(mut m) = self.slots.lock() {
            m.clear();
        }
    }
}
