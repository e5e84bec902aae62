//! Labelled records of a sweep run in memory (`run_with` with `records`): the records are the
//! cases' measured signals in g, the manifest holds the truth of the grid.

use std::path::Path;

use bearing_datasets::synthetic::STANDARD_GRAVITY_M_S2;
use bearing_datasets::{load_samples, read_manifest, RecordFault};
use bearing_sweep::{run_with, Grid, RunOptions, SimAnalysis, SweepFile};

/// Two cases of `fixtures/scenarios/lab_spall_12k.ron` (0.1 s, 48 kHz RK45 output measured at
/// 12 kHz with noise at 10 dB): a defect of depth 0 (healthy) and an outer-race spall of 10 µm
/// over 0.6°.
fn sweep() -> String {
    let base = bearing_testkit::fixtures_dir().join("scenarios/lab_spall_12k.ron");
    format!(
        r#"(
    base: File("{}"),
    grid: [(name: "depth_m", path: "faults.1.depth_m", values: [0.0, 1e-5])],
    records: true,
)"#,
        base.display()
    )
}

fn options(jobs: usize, dir: &Path) -> RunOptions<'_> {
    RunOptions {
        jobs: Some(jobs),
        records: Some(dir),
        ..RunOptions::default()
    }
}

#[test]
fn records_and_manifest_carry_the_grid_and_the_measured_signals() {
    let file = SweepFile::from_ron_str(&sweep()).unwrap();
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let here = Path::new(".");
    let table = run_with(&file, here, &options(1, a.path())).unwrap();
    assert_eq!(table.cases, [0, 1]);
    let entries = read_manifest(a.path()).unwrap();
    let ids: Vec<&str> = entries.iter().map(|e| e.id.as_str()).collect();
    assert_eq!(ids, ["case-000000", "case-000001"]);
    assert_eq!(entries[0].fault, RecordFault::Healthy);
    assert_eq!(entries[1].fault, RecordFault::OuterRace);
    // 0.6° on the outer raceway of radius (D + D_b)/2.
    let radius = 0.5 * (0.0390398 + 0.00794004);
    let length = 0.6f64.to_radians() * radius;
    let cases = Grid::build(&file, here)
        .unwrap()
        .cases(&SimAnalysis::new(&file.analysis).unwrap())
        .unwrap();
    for (i, e) in entries.iter().enumerate() {
        let t = e.truth.as_ref().unwrap();
        assert_eq!((t.case, t.seed, t.snr_db), (i, 7, 10.0));
        assert_eq!((t.resonance_hz, e.sample_rate_hz), (3000.0, 12_000.0));
        assert_eq!((e.shaft_speed_rpm, e.units.as_str()), (1797.0, "g"));
        let want = if i == 0 { 0.0 } else { length };
        assert!((t.defect_length_m - want).abs() <= 1e-12 * want, "{i}");
        assert_eq!(t.defect_depth_m, [0.0, 1e-5][i]);
        // 0.1 s at 12 kHz, and the samples are the measured signal in g.
        assert_eq!(e.samples, 1200);
        let x = load_samples(a.path(), e).unwrap();
        let m = bearing_dynamics::simulate_measured(&cases[i].scenario).unwrap();
        assert_eq!(x.len(), m.record.signal.len());
        assert!(x
            .iter()
            .zip(&m.record.signal)
            .all(|(g, a)| g.to_bits() == (a / STANDARD_GRAVITY_M_S2).to_bits()));
    }
    // The same bytes on two threads.
    let table2 = run_with(&file, here, &options(2, b.path())).unwrap();
    assert_eq!(table2, table);
    for name in ["manifest.ron", "case-000000.npy", "case-000001.npy"] {
        let (x, y) = (a.path().join(name), b.path().join(name));
        assert_eq!(
            std::fs::read(x).unwrap(),
            std::fs::read(y).unwrap(),
            "{name}"
        );
    }
    // The table is the one without records.
    let mut plain = SweepFile::from_ron_str(&sweep()).unwrap();
    plain.records = false;
    let t3 = run_with(&plain, here, &RunOptions::default()).unwrap();
    assert_eq!(t3.to_csv(), table.to_csv());
}

#[test]
fn records_need_a_directory_and_a_flag_and_a_labellable_scenario() {
    let file = SweepFile::from_ron_str(&sweep()).unwrap();
    let here = Path::new(".");
    let e = run_with(&file, here, &RunOptions::default()).unwrap_err();
    assert!(
        e.is_input() && e.to_string().starts_with("records: "),
        "{e}"
    );
    let mut plain = SweepFile::from_ron_str(&sweep()).unwrap();
    plain.records = false;
    let dir = tempfile::tempdir().unwrap();
    let e = run_with(&plain, here, &options(1, dir.path())).unwrap_err();
    assert!(e.to_string().contains("add `records: true`"), "{e}");
    // A case at 0 rpm cannot be a record of the benchmark: refused before anything runs.
    let still = sweep().replace(
        r#"values: [0.0, 1e-5])]"#,
        r#"values: [0.0, 1e-5]), (name: "rpm", path: "speed.inner_rpm", values: [0.0])]"#,
    );
    let still = SweepFile::from_ron_str(&still).unwrap();
    let e = run_with(&still, here, &options(1, dir.path())).unwrap_err();
    let text = e.to_string();
    assert!(
        text.starts_with("records: case 0 (depth_m=0, rpm=0)") && text.contains("shaft_speed_rpm"),
        "{text}"
    );
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    // A wrong type is refused in one line naming the field.
    let e = SweepFile::from_ron_str(&sweep().replace("records: true", "records: 3")).unwrap_err();
    let text = e.to_string();
    assert!(
        text.contains("`records` must be true or false") && !text.contains('\n'),
        "{text}"
    );
}
