//! End-to-end tests of order tracking in `bearing diagnose` (issue 25): the constant-speed
//! regression on the committed CWRU excerpts, and the worked example of the README (a simulated
//! 2:1 run-up with a tachometer column).

mod common;

use common::*;
use serde_json::Value;
use std::path::{Path, PathBuf};

fn geometry() -> PathBuf {
    data("cwru_6205.ron")
}

fn statuses(v: &Value) -> Vec<(String, String)> {
    v["verdicts"]
        .as_array()
        .expect("verdicts")
        .iter()
        .map(|x| {
            (
                x["fault"].as_str().unwrap().to_owned(),
                x["status"].as_str().unwrap().to_owned(),
            )
        })
        .collect()
}

fn diagnose_json(rec: &Path, extra: &[&str]) -> Value {
    let g = geometry();
    let mut args = vec!["diagnose", s(rec), "--bearing", s(&g), "--format", "json"];
    args.extend_from_slice(extra);
    serde_json::from_str(&ok(&args)).expect("valid JSON")
}

/// Every verdict on the constant-speed excerpts is the same with `--speed-profile` of that
/// constant speed as with `--speed`; and the same again through the order domain, forced by a
/// profile that rises by 1e-6 rpm over 100 s (not constant, so resampled at uniform angle).
#[test]
fn constant_speed_profile_gives_the_verdicts_of_speed() {
    let dir = tempfile::tempdir().unwrap();
    for (name, fs, rpm) in [
        ("cwru_97_normal_48k_de.npy", "48000", "1796"),
        ("cwru_105_ir007_12k_de.npy", "12000", "1797"),
        ("cwru_130_or007_12k_de.npy", "12000", "1796"),
        ("cwru_118_b007_12k_de.npy", "12000", "1796"),
    ] {
        let rec = excerpts().join(name);
        let constant = dir.path().join("constant.csv");
        std::fs::write(&constant, format!("time_s,speed_rpm\n0,{rpm}\n10,{rpm}\n")).unwrap();
        let near = dir.path().join("near.ron");
        std::fs::write(&near, format!("[(0.0, {rpm}.0), (100.0, {rpm}.000001)]")).unwrap();
        let a = diagnose_json(&rec, &["--fs", fs, "--speed", rpm]);
        let b = diagnose_json(&rec, &["--fs", fs, "--speed-profile", s(&constant)]);
        let c = diagnose_json(&rec, &["--fs", fs, "--speed-profile", s(&near)]);
        assert_eq!(
            a, b,
            "{name}: a constant profile is the constant-speed chain, bit for bit"
        );
        assert_eq!(statuses(&a), statuses(&c), "{name}: order domain");
        assert_eq!(c["speed"]["order_domain"], true);
        assert_eq!(c["speed"]["source"], "profile");
    }
}

/// A speed only roughly known (issue 24, item 5): each excerpt given 2.5 % slow, the speed of a
/// nameplate, with --speed-tolerance 0.04: the speed is refined from the record's shaft lines to
/// within its stated uncertainty of CWRU's (which is itself within a few rpm), and every verdict
/// is the one at CWRU's speed; without the tolerance the same slow speed misses the race faults.
/// Without a tolerance the JSON has no `speed_estimate`; a varying speed refuses one.
#[test]
fn a_roughly_known_speed_is_refined_from_the_shaft_lines() {
    let mut missed = 0;
    for (name, fs, rpm) in [
        ("cwru_97_normal_48k_de.npy", "48000", 1796.0),
        ("cwru_105_ir007_12k_de.npy", "12000", 1797.0),
        ("cwru_130_or007_12k_de.npy", "12000", 1796.0),
        ("cwru_118_b007_12k_de.npy", "12000", 1796.0),
    ] {
        let rec = excerpts().join(name);
        let exact = diagnose_json(&rec, &["--fs", fs, "--speed", &rpm.to_string()]);
        assert!(exact.get("speed_estimate").is_none(), "{name}");
        let slow = (0.975 * rpm).to_string();
        let rough = diagnose_json(
            &rec,
            &["--fs", fs, "--speed", &slow, "--speed-tolerance", "0.04"],
        );
        let e = &rough["speed_estimate"];
        assert_eq!(e["refined"], true, "{name}: {e}");
        let (got, u) = (
            e["rpm"].as_f64().unwrap(),
            e["uncertainty_rpm"].as_f64().unwrap(),
        );
        // CWRU's nominal speeds are good to a few rpm (the 0.06 % slip of the IR record).
        assert!(
            (got - rpm).abs() <= u + 3.0,
            "{name}: {got} ± {u} against {rpm}"
        );
        assert_eq!(statuses(&rough), statuses(&exact), "{name}");
        assert_eq!(rough["options"]["speed_tolerance"], 0.04);
        let off = diagnose_json(&rec, &["--fs", fs, "--speed", &slow]);
        missed += usize::from(statuses(&off) != statuses(&exact));
    }
    // The IR and OR excerpts' faults are not present 2.5 % off their speed with a 2 % slip band.
    assert!(missed >= 2, "{missed}");
    let (_dir, run_up, _) = simulated_run_up();
    let g = geometry();
    refused_with(
        &[
            "diagnose",
            s(&run_up),
            "--column",
            "measured",
            "--tacho",
            "tacho",
            "--bearing",
            s(&g),
            "--speed-tolerance",
            "0.03",
        ],
        &["options.speed_tolerance", "constant speed only"],
        &[],
        400,
    );
}

/// The README's simulated run-up (`fixtures/scenarios/runup_outer_race.ron`) written by `bearing
/// simulate --tacho-ppr 1` as `runup.csv` in a fresh directory (kept alive by the returned
/// guard), with the repository root.
fn simulated_run_up() -> (tempfile::TempDir, PathBuf, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("runup.csv");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let scenario = root.join("fixtures/scenarios/runup_outer_race.ron");
    simulate(&scenario, &rec, &["--tacho-ppr", "1", "--no-progress"]);
    (dir, rec, root)
}

/// The README's worked example: the run-up's outer-race fault is present through the tachometer,
/// the speed profile and the tacholess estimate, and not at the mean speed in time.
#[test]
fn run_up_outer_race_is_found_in_orders_and_missed_at_constant_speed() {
    let (_dir, rec, root) = simulated_run_up();
    let profile = root.join("fixtures/scenarios/runup_profile.csv");
    let col = ["--column", "measured"];
    let t = diagnose_json(&rec, &[&col[..], &["--tacho", "tacho"]].concat());
    let p = diagnose_json(
        &rec,
        &[&col[..], &["--speed-profile", s(&profile)]].concat(),
    );
    let a = diagnose_json(
        &rec,
        &[&col[..], &["--speed", "auto", "--speed-range", "600:2400"]].concat(),
    );
    let c = diagnose_json(&rec, &[&col[..], &["--speed", "1350"]].concat());
    let present = |v: &Value| -> Vec<String> {
        statuses(v)
            .into_iter()
            .filter(|(_, st)| st == "present")
            .map(|(f, _)| f)
            .collect()
    };
    for (v, source) in [(&t, "tachometer"), (&p, "profile"), (&a, "tracked")] {
        assert_eq!(present(v), vec!["outer_race".to_string()], "{source}");
        assert_eq!(v["speed"]["source"], source);
        // The truth: 900 -> 1800 rpm.
        let lo = v["speed"]["speed_min_rpm"].as_f64().unwrap();
        let hi = v["speed"]["speed_max_rpm"].as_f64().unwrap();
        assert!(
            (lo / 900.0 - 1.0).abs() < 0.01 && (hi / 1800.0 - 1.0).abs() < 0.01,
            "{source}: {lo} {hi}"
        );
        // BPFO of the 6205 in orders: 3.5848.
        assert!((v["frequencies"]["bpfo_hz"].as_f64().unwrap() - 3.5848).abs() < 1e-3);
    }
    assert!(present(&c).is_empty(), "{:?}", present(&c));
    assert!(
        c.get("speed").is_none(),
        "the constant-speed JSON is unchanged"
    );
}

fn analyze_json(rec: &Path, extra: &[&str]) -> Value {
    let mut args = vec!["analyze", s(rec), "--format", "json"];
    args.extend_from_slice(extra);
    serde_json::from_str(&ok(&args)).expect("valid JSON")
}

fn line<'a>(v: &'a Value, name: &str) -> &'a Value {
    v["lines"]
        .as_array()
        .expect("lines")
        .iter()
        .find(|l| l["name"] == name)
        .unwrap_or_else(|| panic!("no line {name}: {v}"))
}

/// `bearing analyze` through the README's run-up: with the tachometer the speed is the
/// scenario's ramp (900 -> 1800 rpm over 2 s), the lines are fault orders and BPFO stands out
/// at 3.5848 x shaft; at the mean speed in time it is smeared; a constant profile is `--speed`.
#[test]
fn analyze_reads_the_run_up_in_orders() {
    let (dir, rec, _) = simulated_run_up();
    let g = geometry();
    let base = ["--column", "measured", "--bearing", s(&g)];
    let t = analyze_json(&rec, &[&base[..], &["--tacho", "tacho"]].concat());
    let sp = &t["speed"];
    assert_eq!(sp["source"], "tachometer");
    // The truth: 900 rpm at the first sample, 900 + 450 t at the last (t = 23 999 / 12 000 s).
    let lo = sp["speed_min_rpm"].as_f64().unwrap();
    let hi = sp["speed_max_rpm"].as_f64().unwrap();
    let t_end = 23_999.0 / 12_000.0;
    assert!((lo / 900.0 - 1.0).abs() < 2e-3, "{lo}");
    assert!((hi / (900.0 + 450.0 * t_end) - 1.0).abs() < 2e-3, "{hi}");
    let mean = sp["speed_mean_rpm"].as_f64().unwrap();
    assert!((mean / 1350.0 - 1.0).abs() < 2e-3, "{mean}");
    let bpfo = line(&t, "BPFO");
    assert!((bpfo["nominal_hz"].as_f64().unwrap() - 3.5848).abs() < 1e-3);
    let found = bpfo["measured_hz"].as_f64().unwrap();
    assert!((found / 3.5848 - 1.0).abs() < 0.01, "{found}");
    let ratio = bpfo["peak_to_median"].as_f64().unwrap();
    // At the mean speed in time, the same line is smeared over ±33 %.
    let c = analyze_json(&rec, &[&base[..], &["--speed", "1350"]].concat());
    assert!(
        c.get("speed").is_none(),
        "the constant-speed JSON is unchanged"
    );
    let ratio_c = line(&c, "BPFO")["peak_to_median"].as_f64().unwrap();
    assert!(
        ratio > 10.0 && ratio > 3.0 * ratio_c,
        "orders {ratio}, time {ratio_c}"
    );
    // The table, the estimator's search width and the plot's axis say orders.
    let svg = dir.path().join("orders.svg");
    let table = ok(&[
        &["analyze", s(&rec), "--plot", s(&svg)],
        &base[..],
        &["--tacho", "tacho"],
    ]
    .concat());
    assert!(table.contains("speed    from --tacho: 900."), "{table}");
    assert!(table.contains("nominal orders"), "{table}");
    let est = bpfo["estimator"].as_str().unwrap();
    assert!(est.contains(" orders k=") && !est.contains("Hz"), "{est}");
    let svg = read(&svg);
    assert!(svg.contains("order (× shaft speed)"), "the x axis");
    assert!(!svg.contains("frequency (Hz)"), "no Hz axis in orders");
    let est_c = line(&c, "BPFO")["estimator"].as_str().unwrap().to_owned();
    assert!(est_c.contains(" Hz k="), "{est_c}");
    // A constant profile is --speed, bit for bit.
    let constant = dir.path().join("constant.csv");
    std::fs::write(&constant, "time_s,speed_rpm\n0,1350\n5,1350\n").unwrap();
    let p = analyze_json(
        &rec,
        &[&base[..], &["--speed-profile", s(&constant)]].concat(),
    );
    assert_eq!(p, c);
}
