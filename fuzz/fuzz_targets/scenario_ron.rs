//! Scenario RON parser and validation (`Scenario::from_ron_str` runs `validate`: the model's
//! physical fields and faults, and the plan): any text is a scenario or a typed error; a valid
//! one has a bounded plan, and its own RON text reads back to the same scenario.
#![no_main]
use bearing_dynamics::Scenario;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    if let Ok(s) = Scenario::from_ron_str(&text) {
        let plan = s.plan().expect("a validated scenario has a plan");
        assert!(plan.samples >= 1);
        assert!(plan.steps <= bearing_dynamics::scenario::MAX_PLANNED_STEPS);
        assert!(s.geometry.n_balls() <= bearing_dynamics::scenario::MAX_BALLS);
        s.model().expect("a validated scenario has a model");
        let written = s.to_ron_string().expect("a valid scenario serialises");
        let back = Scenario::from_ron_str(&written).expect("a written scenario reads back");
        assert_eq!(back, s, "the RON text of a scenario reads back to it");
    }
});
