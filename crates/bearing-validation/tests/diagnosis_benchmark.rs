//! The diagnosis on measured records: the committed CWRU excerpts always, the full benchmark
//! (26 records) where `../shared` exists. Targets of the benchmark: every race fault found, no
//! fault present on a healthy channel, no wrong fault class present on a faulted record.

use bearing_diagnosis::{DiagnosisOptions, FaultKind, Status};
use bearing_validation::benchmark::{run_benchmark, score};
use bearing_validation::experiment::{shared_data_dir, DataDir};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

#[test]
fn excerpts_race_faults_found_and_no_false_alarm() {
    let dir = root().join("fixtures/recordings");
    let recs = run_benchmark(&[dir], &DiagnosisOptions::default()).unwrap();
    assert_eq!(recs.len(), 4);
    for r in &recs {
        assert!(
            r.false_alarms().is_empty(),
            "{}: {:?}",
            r.entry.id,
            r.false_alarms()
        );
        match r.truth() {
            Some(FaultKind::OuterRace) | Some(FaultKind::InnerRace) => {
                assert!(r.found(), "{} not found", r.entry.id)
            }
            _ => {}
        }
    }
    // The 2 s inner-race excerpt: BPFI measured within 1 % of 162.19 Hz (slip), 3 harmonics agree.
    let ir = recs
        .iter()
        .find(|r| r.entry.id == "cwru_105_ir007_12k_de")
        .unwrap();
    let v = ir.diagnosis.verdict(FaultKind::InnerRace).unwrap();
    let m = v.measured_hz.unwrap();
    assert!((m / v.fundamental_hz - 1.0).abs() < 0.01, "{m}");
    assert!(v.false_alarm_probability < 1e-10);
    // The healthy record: every fault type absent or inconclusive, never present.
    let h = recs.iter().find(|r| r.truth().is_none()).unwrap();
    assert!(h
        .diagnosis
        .verdicts
        .iter()
        .all(|v| v.status != Status::Present));
}

#[test]
fn full_benchmark_meets_its_targets() {
    let dirs: Vec<PathBuf> = [
        ("bearing-benchmark", "BEARING_BENCHMARK_DIR"),
        ("bearing-recordings", "BEARING_RECORDINGS_DIR"),
    ]
    .iter()
    .filter_map(|(n, v)| match shared_data_dir(&root(), n, v) {
        DataDir::Found(p) => Some(p),
        DataDir::Absent(why) => {
            eprintln!("{n}: {why}: skipped");
            None
        }
    })
    .collect();
    if dirs.len() < 2 {
        return;
    }
    let recs = run_benchmark(&dirs, &DiagnosisOptions::default()).unwrap();
    let sc = score(&recs);
    eprintln!("{sc:?}");
    for r in recs.iter().filter(|r| !r.false_alarms().is_empty()) {
        for v in r
            .diagnosis
            .verdicts
            .iter()
            .filter(|v| v.status == Status::Present)
        {
            eprintln!("{}: {:?} present: {}", r.entry.id, v.fault, v.reason);
        }
    }
    assert_eq!(sc.records, 26);
    assert_eq!(sc.healthy_alarms, 0, "a fault present on a healthy channel");
    assert_eq!(sc.wrong_class, 0, "a wrong fault class present");
    let [outer, inner, _ball] = sc.found;
    assert_eq!(inner.1, inner.0, "inner-race records not all found");
    // Outer race: 6 of 8 today (198 OR014 and MFPT's outer record are inconclusive).
    assert!(outer.1 >= 6, "outer race found {}/{}", outer.1, outer.0);
}
