//! `bearing sweep` with `records: true`: labelled records (the cases' measured signals in g)
//! plus a `records/manifest.ron` with the truth of the grid; resume, shards + merge give the
//! same bytes.

mod common;

use common::*;
use std::path::{Path, PathBuf};

use bearing_datasets::{load_samples, read_manifest, RecordFault};

/// 2 × 2 cases of `fixtures/scenarios/lab_spall_12k.ron` (0.1 s, RK45 output at 48 kHz
/// measured at 12 kHz, a 3 kHz sensor mode, noise at 10 dB): a defect of depth 0 (healthy) or an
/// outer-race spall of 10 µm over 0.6°, at 1797 or 1750 rpm.
fn sweep() -> String {
    let base = bearing_testkit::fixtures_dir().join("scenarios/lab_spall_12k.ron");
    format!(
        r#"(
    base: File("{}"),
    grid: [
        (name: "depth_m", path: "faults.1.depth_m", values: [0.0, 1e-5]),
        (name: "rpm", path: "speed.inner_rpm", values: [1797.0, 1750.0]),
    ],
    records: true,
)"#,
        base.display()
    )
}

fn sweep_file(dir: &Path, name: &str, text: &str) -> PathBuf {
    write_file(dir, name, text)
}

fn mtimes(dir: &Path) -> Vec<(String, std::time::SystemTime)> {
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            let t = e.metadata().unwrap().modified().unwrap();
            (e.file_name().to_string_lossy().into_owned(), t)
        })
        .collect();
    v.sort();
    v
}

#[test]
fn a_sweep_writes_labelled_records_that_read_back_with_the_grids_truth() {
    let dir = tempfile::tempdir().unwrap();
    let def = sweep_file(dir.path(), "lab.ron", &sweep());
    let whole = dir.path().join("whole");
    ok(&["sweep", s(&def), "-o", s(&whole), "--jobs", "2", "-q"]);
    let records = whole.join("records");
    let entries = read_manifest(&records).unwrap();
    let ids: Vec<&str> = entries.iter().map(|e| e.id.as_str()).collect();
    assert_eq!(
        ids,
        ["case-000000", "case-000001", "case-000002", "case-000003"]
    );
    // First axis slowest: depth 0, 0, 1e-5, 1e-5; rpm 1797, 1750, ...
    let radius = 0.5 * (0.0390398 + 0.00794004);
    let spall = 0.6f64.to_radians() * radius;
    let file = bearing_sweep::SweepFile::load(&def).unwrap();
    let analysis = bearing_sweep::SimAnalysis::new(&file.analysis).unwrap();
    let cases = bearing_sweep::Grid::build(&file, dir.path())
        .unwrap()
        .cases(&analysis)
        .unwrap();
    for (i, e) in entries.iter().enumerate() {
        let t = e.truth.as_ref().unwrap();
        let faulted = i >= 2;
        let fault = if faulted {
            RecordFault::OuterRace
        } else {
            RecordFault::Healthy
        };
        assert_eq!(e.fault, fault, "case {i}");
        let want_len = if faulted { spall } else { 0.0 };
        assert!(
            (t.defect_length_m - want_len).abs() <= 1e-12 * want_len,
            "case {i}"
        );
        assert_eq!(
            t.defect_depth_m,
            if faulted { 1e-5 } else { 0.0 },
            "case {i}"
        );
        assert_eq!(e.shaft_speed_rpm, [1797.0, 1750.0][i % 2], "case {i}");
        assert_eq!(
            (t.snr_db, t.seed, t.case, t.resonance_hz),
            (10.0, 7, i, 3000.0)
        );
        assert_eq!(
            (e.sample_rate_hz, e.units.as_str(), e.samples),
            (12_000.0, "g", 1200)
        );
        assert_eq!(e.file, format!("case-{i:06}.npy"));
        let x = load_samples(&records, e).unwrap();
        assert!(x.iter().all(|v| v.is_finite()), "case {i}");
        // The samples are the case's measured signal over g (the library's simulation).
        let want: Vec<f64> = bearing_dynamics::simulate_measured(&cases[i].scenario)
            .unwrap()
            .record
            .signal
            .iter()
            .map(|a| a / bearing_datasets::synthetic::STANDARD_GRAVITY_M_S2)
            .collect();
        assert!(
            x.iter().zip(&want).all(|(a, b)| a.to_bits() == b.to_bits()) && x.len() == want.len()
        );
    }
    // The table is the one of the same sweep without records, byte for byte.
    let plain_def = sweep_file(
        dir.path(),
        "plain.ron",
        &sweep().replace("    records: true,\n", ""),
    );
    let plain = dir.path().join("plain");
    ok(&["sweep", s(&plain_def), "-o", s(&plain), "--jobs", "1", "-q"]);
    assert_eq!(
        read(&whole.join("results.csv")),
        read(&plain.join("results.csv"))
    );
    assert!(!plain.join("records").exists());
    let plain_meta = read(&plain.join("results.meta.ron"));
    assert!(!plain_meta.contains("records"), "{plain_meta}");
    // A rerun rewrites nothing but the manifest (same bytes); a lost record is made again.
    let manifest = std::fs::read(records.join("manifest.ron")).unwrap();
    let record1 = std::fs::read(records.join("case-000001.npy")).unwrap();
    let record2 = std::fs::read(records.join("case-000002.npy")).unwrap();
    let before = mtimes(&records);
    std::thread::sleep(std::time::Duration::from_millis(20));
    ok(&["sweep", s(&def), "-o", s(&whole), "-q"]);
    let after = mtimes(&records);
    let npy = |v: &[(String, std::time::SystemTime)]| -> Vec<_> {
        v.iter()
            .filter(|(n, _)| n.ends_with(".npy"))
            .cloned()
            .collect()
    };
    assert_eq!(npy(&after), npy(&before), "finished records were rewritten");
    std::fs::remove_file(records.join("case-000001.npy")).unwrap();
    std::fs::write(records.join("case-000002.npy"), b"\x93NUMPY truncated").unwrap();
    ok(&["sweep", s(&def), "-o", s(&whole), "-q"]);
    assert_eq!(
        std::fs::read(records.join("case-000001.npy")).unwrap(),
        record1
    );
    assert_eq!(
        std::fs::read(records.join("case-000002.npy")).unwrap(),
        record2
    );
    assert_eq!(read_manifest(&records).unwrap(), entries);
    assert_eq!(
        std::fs::read(records.join("manifest.ron")).unwrap(),
        manifest
    );
}

#[test]
fn shards_write_their_records_and_merge_writes_the_unsharded_manifest() {
    let dir = tempfile::tempdir().unwrap();
    let def = sweep_file(dir.path(), "lab.ron", &sweep());
    let whole = dir.path().join("whole");
    ok(&["sweep", s(&def), "-o", s(&whole), "--jobs", "1", "-q"]);
    let shared = dir.path().join("shared");
    for k in 0..2 {
        let shard = format!("{k}/2");
        ok(&[
            "sweep",
            s(&def),
            "-o",
            s(&shared),
            "--shard",
            &shard,
            "--jobs",
            "2",
            "-q",
        ]);
        assert!(shared
            .join(format!("records/manifest.shard-{k}-of-2.ron"))
            .is_file());
    }
    assert!(
        !shared.join("records/manifest.ron").exists(),
        "only merge writes it"
    );
    ok(&["sweep", "merge", s(&shared), "-q"]);
    for name in ["results.csv", "results.meta.ron", "records/manifest.ron"] {
        assert_eq!(
            std::fs::read(shared.join(name)).unwrap(),
            std::fs::read(whole.join(name)).unwrap(),
            "{name}"
        );
    }
    for i in 0..4 {
        let name = format!("records/case-{i:06}.npy");
        assert_eq!(
            std::fs::read(shared.join(&name)).unwrap(),
            std::fs::read(whole.join(&name)).unwrap(),
            "{name}"
        );
    }
    // Shards in separate directories: the records are not beside the merged table.
    let mut dirs = Vec::new();
    for k in 0..2 {
        let d = dir.path().join(format!("shard{k}"));
        ok(&[
            "sweep",
            s(&def),
            "-o",
            s(&d),
            "--shard",
            &format!("{k}/2"),
            "-q",
        ]);
        dirs.push(d);
    }
    let target = dir.path().join("merged").join("results.csv");
    std::fs::create_dir_all(target.parent().unwrap()).unwrap();
    let (code, _, err) = run(&["sweep", "merge", s(&dirs[0]), s(&dirs[1]), "-o", s(&target)]);
    assert_ne!(code, 0);
    assert!(
        err.contains("copy their records/*.npy there first"),
        "{err}"
    );
    assert!(!target
        .parent()
        .unwrap()
        .join("records/manifest.ron")
        .exists());
    // Once copied, the merge writes the same manifest.
    let recs = target.parent().unwrap().join("records");
    std::fs::create_dir_all(&recs).unwrap();
    for i in 0..4 {
        let name = format!("case-{i:06}.npy");
        std::fs::copy(dirs[i % 2].join("records").join(&name), recs.join(&name)).unwrap();
    }
    ok(&[
        "sweep",
        "merge",
        s(&dirs[0]),
        s(&dirs[1]),
        "-o",
        s(&target),
        "-q",
    ]);
    assert_eq!(
        std::fs::read(recs.join("manifest.ron")).unwrap(),
        std::fs::read(whole.join("records/manifest.ron")).unwrap()
    );
}

#[test]
fn bad_records_settings_fail_in_one_line_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let bad = sweep_file(
        dir.path(),
        "bad.ron",
        &sweep().replace("records: true", "records: 1"),
    );
    let out = dir.path().join("out");
    let err = refused_with(&["sweep", s(&bad), "-o", s(&out)], &["`records`"], &[], 400);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(!out.exists());
    // A case at 0 rpm is not a record of the benchmark: refused before anything runs.
    let still = sweep().replace("values: [1797.0, 1750.0]", "values: [1797.0, 0.0]");
    let still = sweep_file(dir.path(), "still.ron", &still);
    let err = refused_with(
        &["sweep", s(&still), "-o", s(&out)],
        &["records: case 1 (depth_m=0, rpm=0)", "shaft_speed_rpm"],
        &[],
        400,
    );
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(!out.exists());
}
