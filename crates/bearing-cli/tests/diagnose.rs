//! End-to-end tests of `bearing diagnose`: the JSON contract (README, section Diagnosis) on the
//! committed CWRU excerpts, the table, CSV and plot, and one clear error per bad input.

mod common;

use common::*;
use serde_json::Value;
use std::path::{Path, PathBuf};

/// CWRU Bearing Data Center, 6205-2RS JEM: BPFI = 5.4152 × shaft rate.
const BPFI_1797: f64 = 5.4152 * 1797.0 / 60.0;

fn excerpt(name: &str) -> PathBuf {
    excerpts().join(name)
}

fn diagnose_args<'a>(rec: &'a Path, fs: &'a str, speed: &'a str) -> Vec<&'a str> {
    vec![
        "diagnose",
        s(rec),
        "--fs",
        fs,
        "--bearing",
        GEOMETRY
            .get_or_init(|| data("cwru_6205.ron"))
            .to_str()
            .unwrap(),
        "--speed",
        speed,
    ]
}

static GEOMETRY: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();

fn json_of(rec: &Path, fs: &str, speed: &str) -> Value {
    let mut args = diagnose_args(rec, fs, speed);
    args.extend(["--format", "json"]);
    serde_json::from_str(&ok(&args)).expect("bearing diagnose --format json is valid JSON")
}

fn verdict<'a>(v: &'a Value, fault: &str) -> &'a Value {
    v["verdicts"]
        .as_array()
        .expect("verdicts is an array")
        .iter()
        .find(|x| x["fault"] == fault)
        .unwrap_or_else(|| panic!("no verdict for {fault}"))
}

fn is_num_or_null(v: &Value) -> bool {
    v.is_number() || v.is_null()
}

/// Every field of the documented contract, with its type.
fn check_contract(v: &Value) {
    let verdicts = v["verdicts"].as_array().expect("verdicts");
    let faults: Vec<&str> = verdicts
        .iter()
        .map(|x| x["fault"].as_str().expect("fault is a string"))
        .collect();
    assert_eq!(faults, ["outer_race", "inner_race", "ball", "cage"]);
    for x in verdicts {
        let status = x["status"].as_str().expect("status");
        assert!(
            ["present", "absent", "inconclusive"].contains(&status),
            "{status}"
        );
        assert!(x["fundamental_hz"].as_f64().expect("fundamental_hz") > 0.0);
        assert!(is_num_or_null(&x["measured_hz"]), "{x}");
        assert!(is_num_or_null(&x["snr_db"]), "{x}");
        let p = x["false_alarm_probability"].as_f64().expect("probability");
        assert!((0.0..=1.0).contains(&p), "{p}");
        assert!(!x["reason"].as_str().expect("reason").is_empty());
        let harmonics = x["harmonics"].as_array().expect("harmonics");
        assert_eq!(harmonics.len(), 3, "default: 3 harmonics");
        for (i, h) in harmonics.iter().enumerate() {
            assert_eq!(h["harmonic"].as_u64(), Some(i as u64 + 1));
            assert!(h["nominal_hz"].is_number() && h["detected"].is_boolean());
            assert!(h["agrees"].is_boolean() && h["sidebands"].is_array());
        }
        // A present fault has a measured line; an absent one has none agreeing.
        if status == "present" {
            assert!(x["measured_hz"].is_number());
        }
    }
    let band = &v["band"];
    let (lo, hi) = (
        band["low_hz"].as_f64().unwrap(),
        band["high_hz"].as_f64().unwrap(),
    );
    assert!(0.0 < lo && lo < hi, "{band}");
    assert!(band["chosen_by"].is_string() && band["reason"].is_string());
    let st = &v["statistics"];
    assert!(st["rms"].as_f64().unwrap() > 0.0 && st["kurtosis"].is_number());
    assert!(v["record"]["samples"].is_u64() && v["frequencies"]["bpfi_hz"].is_number());
}

#[test]
fn json_contract_inner_race_record_is_inner_race_present_at_bpfi() {
    let rec = excerpt("cwru_105_ir007_12k_de.npy");
    let v = json_of(&rec, "12000", "1797");
    check_contract(&v);
    let ir = verdict(&v, "inner_race");
    assert_eq!(ir["status"], "present", "{ir}");
    let f0 = ir["fundamental_hz"].as_f64().unwrap();
    assert!((f0 - BPFI_1797).abs() < 0.01, "nominal {f0} vs {BPFI_1797}");
    let m = ir["measured_hz"].as_f64().unwrap();
    assert!(
        (m / BPFI_1797 - 1.0).abs() < 0.01,
        "measured {m} Hz vs BPFI {BPFI_1797}"
    );
    assert!(ir["false_alarm_probability"].as_f64().unwrap() <= 1e-4);
    for other in ["outer_race", "ball", "cage"] {
        assert_ne!(verdict(&v, other)["status"], "present", "{other}");
    }
    assert_eq!(v["record"]["samples"].as_u64(), Some(24_000));
}

#[test]
fn json_contract_healthy_record_has_no_fault_present() {
    let rec = excerpt("cwru_97_normal_48k_de.npy");
    let v = json_of(&rec, "48000", "1796");
    check_contract(&v);
    for x in v["verdicts"].as_array().unwrap() {
        assert_ne!(x["status"], "present", "{x}");
    }
    assert!(v["band"]["high_hz"].as_f64().unwrap() < 24_000.0);
}

/// The band search's flags: on by default (every band of the kurtogram's tree, its calls off),
/// `--no-band-search` reads one spectrum, `--band-support` (alias `--band-search`) lets a
/// supported band call; the options in the JSON say which.
#[test]
fn band_search_flags_set_the_options_and_the_spectra_searched() {
    let rec = excerpt("cwru_105_ir007_12k_de.npy");
    let run = |extra: &[&str]| -> Value {
        let mut args = diagnose_args(&rec, "12000", "1797");
        args.extend(["--format", "json"]);
        args.extend(extra);
        serde_json::from_str(&ok(&args)).unwrap()
    };
    let searched = |v: &Value| {
        verdict(v, "inner_race")["spectra_searched"]
            .as_u64()
            .unwrap()
    };
    let d = run(&[]);
    assert_eq!(d["options"]["band_search"], true);
    assert_eq!(d["options"]["band_support"], false);
    assert!(searched(&d) > 1, "{}", searched(&d));
    let one = run(&["--no-band-search"]);
    assert_eq!(one["options"]["band_search"], false);
    assert_eq!(searched(&one), 1);
    // Half the budget at the kurtogram's band: the same lines, stated twice as likely.
    let (p, p1) = (
        verdict(&d, "inner_race")["false_alarm_log10"]
            .as_f64()
            .unwrap(),
        verdict(&one, "inner_race")["false_alarm_log10"]
            .as_f64()
            .unwrap(),
    );
    assert!((p - p1 - 2f64.log10()).abs() < 1e-9, "{p} vs {p1}");
    for flag in ["--band-support", "--band-search"] {
        let v = run(&[flag]);
        assert_eq!(v["options"]["band_support"], true, "{flag}");
        assert_eq!(v["options"]["band_search"], true, "{flag}");
    }
}

#[test]
fn table_csv_and_ron_agree_with_the_json() {
    let rec = excerpt("cwru_105_ir007_12k_de.npy");
    let v = json_of(&rec, "12000", "1797");
    let args = diagnose_args(&rec, "12000", "1797");
    let table = ok(&args);
    assert!(
        table.contains("band ") && table.contains("chosen by kurtogram"),
        "{table}"
    );
    for x in v["verdicts"].as_array().unwrap() {
        let fault = x["fault"].as_str().unwrap();
        let rows: Vec<&str> = table.lines().filter(|l| l.starts_with(fault)).collect();
        assert_eq!(rows.len(), 1, "one row per fault type:\n{table}");
        let status = x["status"].as_str().unwrap();
        let shown = if status == "present" {
            "PRESENT"
        } else {
            status
        };
        assert!(rows[0].contains(shown), "{}", rows[0]);
    }
    let ir_row = table.lines().find(|l| l.starts_with("inner_race")).unwrap();
    let m = verdict(&v, "inner_race")["measured_hz"].as_f64().unwrap();
    assert!(ir_row.contains(&format!("{m:.2} Hz")), "{ir_row}");

    let csv = ok(&[&args[..], &["--format", "csv"]].concat());
    let (h, rows) = read_csv(&csv);
    assert_eq!(h[0..2], ["fault", "status"]);
    assert_eq!(rows.len(), 4);
    for r in &rows {
        assert_eq!(verdict(&v, &r[0])["status"], r[1].as_str());
    }
    let ron_text = ok(&[&args[..], &["--format", "ron"]].concat());
    assert!(ron_text.contains("status: present"), "{ron_text}");
}

#[test]
fn plot_marks_the_fault_bands_and_the_present_fault() {
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("ses.svg");
    let rec = excerpt("cwru_105_ir007_12k_de.npy");
    let mut args = diagnose_args(&rec, "12000", "1797");
    args.extend(["--plot", s(&svg)]);
    ok(&args);
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(
        text.starts_with("<svg") || text.starts_with("<?xml"),
        "not an SVG"
    );
    for family in [
        "outer_race bands (absent)",
        "inner_race bands (present)",
        "cage bands",
    ] {
        assert!(text.contains(family), "legend {family}");
    }
    assert!(text.contains("1×BPFI PRESENT"), "present lines labelled");
    // Refuses to overwrite its input.
    let mut args = diagnose_args(&rec, "12000", "1797");
    args.extend(["--plot", s(&rec)]);
    let (code, _, err) = run(&args);
    assert_eq!(code, 1, "{err}");
}

/// Exit 1 and exactly one line on stderr, `error: ...` containing `needle`.
fn one_error(args: &[&str], needle: &str) {
    let (code, out, err) = run(args);
    assert_eq!(code, 1, "{args:?}: stdout {out} stderr {err}");
    assert!(out.is_empty(), "{out}");
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 1, "one line: {err}");
    assert!(lines[0].starts_with("error: "), "{err}");
    assert!(lines[0].contains(needle), "{needle:?} not in {err}");
}

fn write_npy(dir: &Path, name: &str, x: Vec<f64>) -> PathBuf {
    let t = bearing_cli::io::Table {
        names: vec!["a".into()],
        columns: vec![x],
    };
    let p = dir.join(name);
    std::fs::write(&p, bearing_cli::io::npy_bytes(&t).unwrap()).unwrap();
    p
}

#[test]
fn bad_input_gives_one_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let good: Vec<f64> = (0..4096).map(|i| (0.37 * i as f64).sin()).collect();
    let mut with_nan = good.clone();
    with_nan[100] = f64::NAN;
    let nan = write_npy(dir.path(), "nan.npy", with_nan);
    let empty = write_npy(dir.path(), "empty.npy", Vec::new());
    let short = write_npy(dir.path(), "short.npy", good[..500].to_vec());
    let rec = excerpt("cwru_105_ir007_12k_de.npy");
    one_error(&diagnose_args(&nan, "12000", "1797"), "non-finite");
    one_error(&diagnose_args(&empty, "12000", "1797"), "samples");
    one_error(&diagnose_args(&short, "12000", "1797"), "at least 1024");
    one_error(&diagnose_args(&rec, "0", "1797"), "--fs 0");
    one_error(&diagnose_args(&rec, "-12000", "1797"), "--fs -12000");
    one_error(&diagnose_args(&rec, "12000", "0"), "--speed 0");
    one_error(&diagnose_args(&rec, "12000", "-1797"), "--speed -1797");
    let with = |extra: &[&'static str]| {
        let mut a = diagnose_args(&rec, "12000", "1797");
        a.extend_from_slice(extra);
        a
    };
    one_error(&with(&["--band", "5000:7000"]), "Nyquist");
    // BPFI + 2 shaft sidebands = 222 Hz: a 100 Hz band cannot show it.
    one_error(&with(&["--band", "3000:3100"]), "narrower than");
    one_error(&with(&["--band", "3000"]), "LO:HI");
    one_error(&with(&["--mains", "0"]), "--mains");
}

#[test]
fn analyze_chooses_the_band_diagnose_chooses() {
    // Same chain, same defaults: with the same pre-whitening, `analyze` demodulates in the band
    // `diagnose` reports; without it (analyze's default) the band is chosen on the raw record.
    let rec = excerpt("cwru_105_ir007_12k_de.npy");
    let d = json_of(&rec, "12000", "1797");
    let mut args = diagnose_args(&rec, "12000", "1797");
    args[0] = "analyze";
    args.extend(["--format", "json", "--prewhiten", "cepstrum"]);
    let a: Value = serde_json::from_str(&ok(&args)).unwrap();
    for edge in ["low_hz", "high_hz"] {
        assert_eq!(a["band"][edge], d["band"][edge], "{edge}");
    }
    assert_eq!(a["band"]["chosen_by"], "kurtogram");
    assert_eq!(a["band"]["kurtogram_level"], d["band"]["level"]);
    // BPFI in the envelope of that band sits where diagnose measured it (same spectrum, peak
    // search against the same known lines).
    let bpfi = a["lines"]
        .as_array()
        .unwrap()
        .iter()
        .find(|l| l["name"] == "BPFI")
        .unwrap();
    let m = verdict(&d, "inner_race")["measured_hz"].as_f64().unwrap();
    let f = bpfi["measured_hz"].as_f64().unwrap();
    assert!((f - m).abs() < 0.75, "analyze {f} Hz vs diagnose {m} Hz");
}
