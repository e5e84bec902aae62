//! Prints the verdicts found present on chosen cases of the default synthetic set, with the
//! evidence of each harmonic (a probe for developers):
//! `cargo run --release -p bearing-datasets --example probe_synthetic -- 2016 2017`.
use bearing_datasets::closed_loop::score_case;
use bearing_datasets::synthetic::SyntheticSpec;
use bearing_diagnosis::Status;

fn main() {
    let spec = SyntheticSpec::default();
    let opts = bearing_diagnosis::DiagnosisOptions::default();
    let cases: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    for i in cases {
        let r = match score_case(&spec, i, &opts) {
            Ok(r) => r,
            Err(e) => {
                eprintln!("case {i}: {e}");
                continue;
            }
        };
        println!(
            "case {i}: {} at {} rpm",
            r.entry.id, r.entry.shaft_speed_rpm
        );
        for v in r.verdicts.iter().filter(|v| v.status == Status::Present) {
            println!(
                "  {:?} present, P = {:.1e}: {}",
                v.fault, v.false_alarm_probability, v.reason
            );
            for h in &v.harmonics {
                let l = &h.line;
                println!(
                    "    h{} nominal {:.2} Hz peak {:?} p {:.1e} masked {:?} agrees {}",
                    l.harmonic,
                    l.nominal_hz,
                    l.metrics.and_then(|m| m.peak_hz),
                    l.metrics.map_or(1.0, |m| m.false_alarm_probability),
                    l.masked_by,
                    h.agrees
                );
            }
        }
    }
}
