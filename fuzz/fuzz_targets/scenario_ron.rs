//! Scenario RON parser and validation: any text is a scenario or a typed error; a valid one has a
//! bounded plan.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    if let Ok(s) = bearing_dynamics::Scenario::from_ron_str(&text) {
        let plan = s.plan().expect("a validated scenario has a plan");
        assert!(plan.samples >= 1);
        assert!(plan.steps <= bearing_dynamics::scenario::MAX_PLANNED_STEPS);
        assert!(s.geometry.n_balls() <= bearing_dynamics::scenario::MAX_BALLS);
    }
});
