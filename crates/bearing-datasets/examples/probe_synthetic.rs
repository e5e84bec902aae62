//! Prints the verdicts of chosen cases of the quick synthetic set (a probe for developers).
use bearing_datasets::closed_loop::score_case;
use bearing_datasets::synthetic::SyntheticSpec;
fn main() {
    let spec = SyntheticSpec::quick();
    let opts = bearing_diagnosis::DiagnosisOptions::default();
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    for i in args {
        let r = score_case(&spec, i, &opts).unwrap();
        println!("case {i}: {} rpm {}", r.entry.id, r.entry.shaft_speed_rpm);
        for v in &r.verdicts {
            println!(
                "  {:?} {:?} P={:.2e} f0={:.2}: {}",
                v.fault, v.status, v.false_alarm_probability, v.fundamental_hz, v.reason
            );
            if v.fault == bearing_diagnosis::FaultKind::OuterRace {
                for h in &v.harmonics {
                    println!(
                        "    h{} nominal {:.2} band {:?} masked {:?} peak {:?} p {:.2e}",
                        h.line.harmonic,
                        h.line.nominal_hz,
                        h.line.band_hz,
                        h.line.masked_by,
                        h.line.metrics.and_then(|m| m.peak_hz),
                        h.line.metrics.map_or(1.0, |m| m.false_alarm_probability)
                    );
                }
            }
        }
    }
}
