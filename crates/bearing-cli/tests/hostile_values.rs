//! Regression tests of the issue "Hostile inputs, second round" (silent nonsense and messages):
//! each hostile value is one clear `error:` line naming the field or file (exit 1), never a
//! silent result.

mod common;

use std::path::{Path, PathBuf};

use common::{data, ok, s};

/// A clean failure naming the field or file (messages of at most 1000 bytes).
fn refused(args: &[&str], needles: &[&str], absent: &[&str]) -> String {
    common::refused_with(args, needles, absent, 1000)
}

use common::write_file as write;

fn csv_of(dir: &Path, name: &str, values: impl Iterator<Item = f64>) -> PathBuf {
    let mut text = String::from("x\n");
    for v in values {
        text.push_str(&format!("{v:e}\n"));
    }
    write(dir, name, &text)
}

const SHORT: &str = "transient_s: 0.0, duration_s: 0.002, output_rate_hz: 1e5";

/// Item 1: a dead sensor (constant or all-zero record) is an error naming the file, from both
/// `diagnose` and `analyze`; a live record on a 1e12 offset is still diagnosed.
#[test]
fn a_record_with_no_signal_is_refused_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let bearing = data("cwru_6205.ron");
    for (name, value, what) in [
        ("zero.csv", 0.0, "every sample is 0"),
        ("const.csv", 3.0, "every sample is 3"),
    ] {
        let f = csv_of(dir.path(), name, std::iter::repeat_n(value, 12_000));
        let needles = [name, "no signal", what];
        refused(
            &[
                "diagnose",
                s(&f),
                "--fs",
                "12000",
                "--bearing",
                s(&bearing),
                "--speed",
                "1797",
            ],
            &needles,
            &["absent"],
        );
        refused(&["analyze", s(&f), "--fs", "12000"], &needles, &[]);
    }
    // A live (if dull) record far from zero is analysed.
    let live = csv_of(
        dir.path(),
        "live.csv",
        (0..12_000).map(|i| 1e12 + (i as f64 * 0.37).sin()),
    );
    let out = ok(&["analyze", s(&live), "--fs", "12000"]);
    assert!(out.contains("live.csv"), "{out}");
}

/// Item 5: an implausible sample rate and a mains frequency outside 15..=420 Hz.
#[test]
fn implausible_rates_and_mains_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let f = csv_of(
        dir.path(),
        "r.csv",
        (0..12_000).map(|i| (i as f64 * 0.37).sin()),
    );
    let bearing = data("cwru_6205.ron");
    refused(
        &["analyze", s(&f), "--fs", "1e300"],
        &["r.csv", "--fs", "1e300", "1e12 Hz"],
        &["0000000000"],
    );
    let diag = |extra: &[&'static str]| {
        let mut a: Vec<String> = [
            "diagnose",
            s(&f),
            "--bearing",
            s(&bearing),
            "--speed",
            "1797",
        ]
        .iter()
        .map(|x| (*x).to_owned())
        .collect();
        a.extend(extra.iter().map(|x| (*x).to_owned()));
        a
    };
    let args = diag(&["--fs", "1e300"]);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    refused(&args, &["--fs", "1e300"], &["0000000000"]);
    for mains in ["0.001", "1000"] {
        let args = diag(&["--fs", "12000", "--mains", mains]);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        refused(&args, &["--mains", "mains_hz", "15..=420"], &[]);
    }
}

/// Items 6 and 7: a geometry file without the contact angle, and balls that cannot fit.
#[test]
fn geometry_without_contact_angle_or_with_overlapping_balls_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let g = write(
        dir.path(),
        "g.ron",
        "(n_balls: 9, ball_diameter_m: 7.94e-3, pitch_diameter_m: 39.32e-3)",
    );
    refused(
        &["freqs", s(&g), "--speed", "1797"],
        &["g.ron", "contact_angle_deg"],
        &[],
    );
    for n in ["40", "1000"] {
        let g = write(
            dir.path(),
            "many.ron",
            &format!(
                "(n_balls: {n}, ball_diameter_m: 7.94e-3, pitch_diameter_m: 39.32e-3, \
                 contact_angle_deg: 0.0)"
            ),
        );
        refused(
            &["freqs", s(&g), "--speed", "1797"],
            &[
                &format!("n_balls = {n}"),
                "overlap",
                "0.00794",
                "0.03932",
                "at most 15",
            ],
            &[],
        );
        let sc = write(
            dir.path(),
            "many_sc.ron",
            &format!(
                "(geometry: (n_balls: {n}, ball_diameter_m: 7.94e-3, pitch_diameter_m: 39.32e-3), \
                 {SHORT})"
            ),
        );
        let out = dir.path().join("o.npy");
        refused(
            &["simulate", s(&sc), "-o", s(&out)],
            &["geometry.n_balls", "overlap"],
            &[],
        );
        assert!(!out.exists());
    }
}

/// Items 8 and 10: a 1 m defect depth, a long transient blamed on the right field, a huge value
/// echoed short, and a scenario with a byte-order mark.
#[test]
fn scenario_values_are_refused_naming_the_right_field() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o.npy");
    let deep = write(
        dir.path(),
        "deep.ron",
        &format!(
            "(faults: [LocalizedDefect(location: OuterRace, depth_m: 1.0, width: Deg(2.0))], \
             {SHORT})"
        ),
    );
    refused(
        &["simulate", s(&deep), "-o", s(&out)],
        &["faults[0].depth_m", "ball diameter"],
        &[],
    );
    let long = write(
        dir.path(),
        "long.ron",
        "(transient_s: 1e6, duration_s: 0.002, output_rate_hz: 1e5)",
    );
    refused(
        &["simulate", s(&long), "-o", s(&out)],
        &["transient_s"],
        &["duration_s`"],
    );
    let huge = write(
        dir.path(),
        "huge.ron",
        &format!("(mass_kg: -1{}.0, {SHORT})", "0".repeat(300)),
    );
    refused(
        &["simulate", s(&huge), "-o", s(&out)],
        &["mass_kg", "-1e300"],
        &["0000000000"],
    );
    let bom = write(dir.path(), "bom.ron", &format!("\u{feff}({SHORT})"));
    ok(&["simulate", s(&bom), "-o", s(&out)]);
    assert!(out.exists());
}

fn sweep_file(dir: &Path, name: &str, body: &str) -> PathBuf {
    let base = data("short_light_load.ron");
    write(dir, name, &format!("(base: File({:?}), {body})", s(&base)))
}

/// Items 2, 3, 4 and 10 for sweep definitions.
#[test]
fn hostile_sweep_definitions_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let cases: [(&str, &[&str]); 8] = [
        (
            "grid: [(name: \"a\", path: \"mass_kg\", values: [0.4]), \
             (name: \"b\", path: \"mass_kg\", values: [0.6])]",
            &["\"a\" and \"b\"", "same `path`"],
        ),
        (
            "grid: [(name: \"a\", path: \"mass_kg\", values: [])]",
            &["\"a\"", "`values` is an empty list"],
        ),
        ("analysis: (carriers: [1, 1])", &["analysis.carriers", "listed twice"]),
        (
            "analysis: (estimator: PeakSearch(window: Hann, search_half_width_hz: -2.0, \
             resolution_factor: 3.0))",
            &["estimator.search_half_width_hz"],
        ),
        (
            "analysis: (estimator: PeakSearch(window: Hann, search_half_width_hz: 1e300, \
             resolution_factor: 3.0))",
            &["estimator.search_half_width_hz", "1e300"],
        ),
        (
            "analysis: (estimator: PeakSearch(window: Hann, search_half_width_hz: 2.0, \
             resolution_factor: 0.0))",
            &["estimator.resolution_factor"],
        ),
        (
            "grid: [(name: \"a\", path: \"speed\", values: [1.0]), \
             (name: \"b\", path: \"speed.outer_rpm\", values: [600.0])]",
            &["overlapping paths"],
        ),
        (
            "grid: [(name: \"a\", path: \"mass_kg\", values: [-1000000000000000000000000000000000000000000000000000000000000.0])]",
            &["mass_kg"],
        ),
    ];
    for (body, needles) in cases {
        let p = sweep_file(dir.path(), "sweep.ron", body);
        refused(
            &["sweep", s(&p), "-o", s(&out)],
            needles,
            &["0000000000000000"],
        );
        assert!(!out.exists(), "nothing written for {body}");
    }
    // An empty output with no -o.
    let p = sweep_file(dir.path(), "empty_out.ron", "output: \"\"");
    refused(&["sweep", s(&p)], &["`output` is empty"], &["cannot read"]);
    // A byte-order mark is skipped: the definition reads (and fails only later, on -o's
    // absence, not on its first byte).
    let base = data("short_light_load.ron");
    let bom = write(
        dir.path(),
        "bom.ron",
        &format!("\u{feff}(base: File({:?}))", s(&base)),
    );
    refused(
        &["sweep", s(&bom)],
        &["no output directory"],
        &["Expected opening"],
    );
}

/// Item 10: a 300-digit value given on the command line is quoted back as a short excerpt.
#[test]
fn long_user_text_is_echoed_short() {
    let dir = tempfile::tempdir().unwrap();
    let f = csv_of(
        dir.path(),
        "r.csv",
        (0..12_000).map(|i| (i as f64 * 0.37).sin()),
    );
    let digits = format!("a=1{}x", "0".repeat(300));
    refused(
        &["analyze", s(&f), "--fs", "12000", "--lines", &digits],
        &["--lines", "is not a number", "..."],
        &["00000000000000000000000000000000000000000000"],
    );
    let band = format!("1{}:2000", "0".repeat(300));
    refused(
        &["analyze", s(&f), "--fs", "12000", "--band", &band],
        &["--band"],
        &["00000000000000000000000000000000000000000000"],
    );
}

/// Item 10: a negative or huge number given on the command line is echoed short.
#[test]
fn negative_or_huge_options_are_echoed_short() {
    let dir = tempfile::tempdir().unwrap();
    let f = csv_of(
        dir.path(),
        "r.csv",
        (0..12_000).map(|i| (i as f64 * 0.37).sin()),
    );
    // `--opt=VALUE`: clap reads a 301-character "-1000..." after a space as a flag.
    let huge = format!("-1{}", "0".repeat(300));
    refused(
        &["analyze", s(&f), &format!("--fs={huge}")],
        &["--fs -1e300", "positive"],
        &["0000000000"],
    );
    refused(
        &[
            "freqs",
            s(&data("cwru_6205.ron")),
            &format!("--speed={huge}"),
        ],
        &["--speed -1e300"],
        &["0000000000"],
    );
}
