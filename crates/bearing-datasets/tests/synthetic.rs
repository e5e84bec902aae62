//! Synthetic sets: deterministic cases, a written set read back by the manifest reader, and
//! scoring that does not depend on the number of threads.

use bearing_datasets::closed_loop::{score_set, Calibration};
use bearing_datasets::synthetic::{synthesize, write_set, SyntheticSpec};
use bearing_datasets::{load_samples, read_manifest, RecordFault};
use bearing_diagnosis::DiagnosisOptions;

/// Five short records: two healthy, one per fault type at one size.
fn tiny() -> SyntheticSpec {
    SyntheticSpec {
        name: "tiny".into(),
        healthy_records: 2,
        records_per_cell: 1,
        defect_lengths_m: vec![0.014 * 0.0254],
        snr_db: vec![10.0],
        duration_s: 0.3,
        ..SyntheticSpec::default()
    }
}

#[test]
fn a_case_is_the_same_whichever_way_it_is_asked_for() {
    let spec = tiny();
    let all = spec.cases().unwrap();
    assert_eq!(all.len(), 5);
    for (i, c) in all.iter().enumerate() {
        let one = spec.case(i).unwrap();
        assert_eq!(one.scenario, c.scenario);
        assert_eq!(one.entry, c.entry);
    }
    // Healthy first, then outer, inner, ball; the truth says what was simulated.
    let faults: Vec<RecordFault> = all.iter().map(|c| c.entry.fault).collect();
    use RecordFault::*;
    assert_eq!(faults, [Healthy, Healthy, OuterRace, InnerRace, Ball]);
    let t = all[2].entry.truth.as_ref().unwrap();
    assert!((t.defect_length_m - 0.014 * 0.0254).abs() < 1e-15);
    assert!(t.defect_depth_m > 0.0 && t.defect_depth_m < 1e-5);
    assert_eq!(t.snr_db, 10.0);
    // Different seeds give different records; the same case gives the same bits.
    let x0 = synthesize(&all[0]).unwrap();
    let other = SyntheticSpec { seed: 2, ..tiny() };
    let y0 = synthesize(&other.case(0).unwrap()).unwrap();
    assert_eq!(x0.len(), all[0].entry.samples);
    assert_ne!(x0, y0);
    assert_eq!(x0, synthesize(&all[0]).unwrap());
}

/// The written set reads back through the manifest reader, bit for bit.
#[test]
fn a_written_set_reads_back_with_its_truth() {
    let spec = SyntheticSpec {
        healthy_records: 1,
        faults: vec![RecordFault::InnerRace],
        ..tiny()
    };
    let dir = tempfile::tempdir().unwrap();
    let written = write_set(&spec, dir.path(), |_, _| {}).unwrap();
    let read = read_manifest(dir.path()).unwrap();
    assert_eq!(read, written);
    for (i, e) in read.iter().enumerate() {
        let x = load_samples(dir.path(), e).unwrap();
        assert_eq!(x, synthesize(&spec.case(i).unwrap()).unwrap());
    }
}

/// One thread or two: the same verdicts, in case order.
#[test]
fn scoring_does_not_depend_on_the_thread_count() {
    let spec = tiny();
    let o = DiagnosisOptions::default();
    let a = score_set(&spec, &o, 1, &|_, _| {}).unwrap();
    let b = score_set(&spec, &o, 2, &|_, _| {}).unwrap();
    assert_eq!(a.len(), 5);
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.entry, y.entry);
        assert_eq!(x.verdicts, y.verdicts);
    }
    let cal = Calibration::of(&a, &o);
    assert_eq!(cal.records, 2);
    assert!(cal.tests <= 6);
}

#[test]
fn a_bad_spec_names_the_field() {
    let spec = SyntheticSpec {
        speeds_rpm: vec![-5.0],
        ..tiny()
    };
    let e = spec.cases().unwrap_err().to_string();
    assert!(e.contains("speeds_rpm"), "{e}");
    let spec = SyntheticSpec {
        faults: vec![RecordFault::Healthy],
        ..tiny()
    };
    assert!(spec.case(0).unwrap_err().to_string().contains("`faults`"));
}

/// Two outer-race records of the default set on which the inner race used to be called present
/// too: 2·BPFI lies 0.7 % from 3·BPFO on the 6205 and the speed fluctuation smears both, so the
/// line is the outer race's (it lies in the search band of its third harmonic). The outer race
/// stays present, the inner race is not.
#[test]
fn a_line_shared_by_two_faults_is_the_stronger_faults() {
    use bearing_diagnosis::{FaultKind, Status};
    let spec = SyntheticSpec::default();
    let o = DiagnosisOptions::default();
    for i in [2022, 2072] {
        let r = bearing_datasets::closed_loop::score_case(&spec, i, &o).unwrap();
        assert_eq!(r.entry.fault, RecordFault::OuterRace);
        let status = |k| r.verdicts.iter().find(|v| v.fault == k).unwrap().status;
        assert_eq!(status(FaultKind::OuterRace), Status::Present, "case {i}");
        assert_ne!(status(FaultKind::InnerRace), Status::Present, "case {i}");
    }
}

/// The simulator's own spalls (issue 24): outer race, inner race and ball defects of 0.007 and
/// 0.021 in, simulated through the closed loop's measurement chain (a sensor resonance, shaft
/// lines, a speed fluctuation of up to 1 %, rolling elements that slip by 1–2 %), in noise at
/// 10 dB and at 0 dB (noise as strong as the signal), three records of 2 s per cell with their
/// own seeds: each is found present with the right class, and no other class is, with the raw
/// record's envelope coherence read too or not. (At 1 s, one
/// 0.021 in inner-race record at 0 dB of the twelve is missed: the closed loop's power table puts
/// that size's 90 % point at -0.5 dB for 1 s records.)
#[test]
fn simulated_spalls_are_found_with_the_right_class() {
    let found = spall_verdicts((0.01, 0.02), &DiagnosisOptions::default());
    assert!(found.iter().all(|&(_, f, wrong)| f && !wrong), "{found:?}");
    // The raw record's envelope coherence read too changes none of them.
    let coherence = DiagnosisOptions {
        raw_envelope: true,
        ..DiagnosisOptions::default()
    };
    let with = spall_verdicts((0.01, 0.02), &coherence);
    assert!(with.iter().all(|&(_, f, wrong)| f && !wrong), "{with:?}");
}

/// The same spalls on balls that do not slip: cepstrum pre-whitening removes a strictly periodic
/// impulse train, so by default they are not all found (28 of 36 when written; issue 24, item 3,
/// not met), but a wrong class is never called, and a missed one is inconclusive, never "absent"
/// (its raw envelope holds the train); with the raw record's envelope coherence read
/// too (`raw_envelope`: in the band where the raw record is most impulsive) all 36, never a
/// wrong class (read in the kurtogram's band of the pre-whitened record, which no longer holds
/// the train, it found 34); without pre-whitening every one is found.
#[test]
fn spalls_without_slip_never_give_a_wrong_class() {
    let records = spall_records((0.0, 0.0), &DiagnosisOptions::default());
    // Where the pre-whitened envelope misses a spall, its raw envelope holds the strictly
    // periodic train: the verdict is inconclusive, never "absent".
    for (i, r) in records.iter().enumerate() {
        let truth = bearing_datasets::benchmark::truth_kind(r.entry.fault).unwrap();
        let v = r.verdicts.iter().find(|v| v.fault == truth).unwrap();
        assert_ne!(
            v.status,
            bearing_diagnosis::Status::Absent,
            "case {i}: {}",
            v.reason
        );
    }
    let default: Vec<(usize, bool, bool)> = records
        .iter()
        .enumerate()
        .map(|(i, r)| (i, r.found(), r.wrong_class()))
        .collect();
    assert!(default.iter().all(|&(_, _, wrong)| !wrong), "{default:?}");
    let found = default.iter().filter(|r| r.1).count();
    let missed: Vec<usize> = default.iter().filter(|r| !r.1).map(|r| r.0).collect();
    eprintln!(
        "no slip, default options: {found} of {} found; missed cases {missed:?}",
        default.len()
    );
    let coherence = DiagnosisOptions {
        raw_envelope: true,
        ..DiagnosisOptions::default()
    };
    let with = spall_verdicts((0.0, 0.0), &coherence);
    assert!(with.iter().all(|&(_, _, wrong)| !wrong), "{with:?}");
    let found_with = with.iter().filter(|r| r.1).count();
    let missed_with: Vec<usize> = with.iter().filter(|r| !r.1).map(|r| r.0).collect();
    eprintln!("no slip, raw envelope coherence: {found_with} of 36 found; missed {missed_with:?}");
    assert_eq!(found_with, 36, "missed {missed_with:?}");
    let raw = DiagnosisOptions {
        prewhiten: bearing_diagnosis::Prewhiten::None,
        ..DiagnosisOptions::default()
    };
    let plain = spall_verdicts((0.0, 0.0), &raw);
    assert!(plain.iter().all(|&(_, f, wrong)| f && !wrong), "{plain:?}");
}

/// The raw record's envelope coherence tests phase locking, and a healthy bearing's own
/// ball-pass vibration (its varying compliance, strictly periodic at BPFO) locks the phases of
/// its lines too: on five of the 2000 healthy simulated records, all at 20 dB, it gives two or
/// three BPFO harmonics in 1000–2000 Hz (here three of them, P = 3e-12 … 6e-18) and would call
/// an outer-race fault, seven in all with the two whose band is mildly impulsive, where the
/// calibration allows two. Their band, the most impulsive of the raw record, is not impulsive
/// enough (its spectral kurtosis 0.7 to 2.6 null standard deviations from a Gaussian's, under
/// 3.09), so the coherence may not call; the verdict is inconclusive and says why.
#[test]
fn a_smooth_periodic_vibration_at_bpfo_is_not_called_an_outer_race_fault() {
    use bearing_diagnosis::{FaultKind, Status};
    let spec = SyntheticSpec::default();
    let o = DiagnosisOptions {
        raw_envelope: true,
        ..DiagnosisOptions::default()
    };
    for i in [1379, 1494, 1819] {
        let r = bearing_datasets::closed_loop::score_case(&spec, i, &o).unwrap();
        assert_eq!(r.entry.fault, RecordFault::Healthy);
        let v = r
            .verdicts
            .iter()
            .find(|v| v.fault == FaultKind::OuterRace)
            .unwrap();
        assert_eq!(v.status, Status::Inconclusive, "case {i}: {}", v.reason);
        assert!(v.reason.contains("not impulsive"), "case {i}: {}", v.reason);
        assert!(v.false_alarm_log10 < -11.0, "case {i}: {}", v.reason);
    }
}

/// (case, true fault present, another fault present) of the 36 spall records at `slip`.
fn spall_verdicts(slip: (f64, f64), o: &DiagnosisOptions) -> Vec<(usize, bool, bool)> {
    spall_records(slip, o)
        .iter()
        .enumerate()
        .map(|(i, r)| (i, r.found(), r.wrong_class()))
        .collect()
}

/// The 36 spall records at `slip`, scored with `o`.
fn spall_records(
    slip: (f64, f64),
    o: &DiagnosisOptions,
) -> Vec<bearing_datasets::closed_loop::ScoredRecord> {
    let spec = SyntheticSpec {
        name: "spalls".into(),
        healthy_records: 0,
        records_per_cell: 3,
        defect_lengths_m: vec![0.007 * 0.0254, 0.021 * 0.0254],
        snr_db: vec![10.0, 0.0],
        duration_s: 2.0,
        variation: bearing_datasets::synthetic::Variation {
            slip_fraction: slip,
            ..Default::default()
        },
        ..SyntheticSpec::default()
    };
    let n = spec.cases().unwrap().len();
    assert_eq!(n, 36);
    (0..n)
        .map(|i| {
            let r = bearing_datasets::closed_loop::score_case(&spec, i, o).unwrap();
            assert_ne!(r.entry.fault, RecordFault::Healthy);
            r
        })
        .collect()
}
