//! End-to-end tests of `bearing freqs`, `simulate` and `analyze`, and of the error handling:
//! each runs the built binary.

mod common;

use common::*;
use std::f64::consts::PI;
use std::path::Path;

fn csv_field<'a>(header: &[String], row: &'a [String], name: &str) -> &'a str {
    let i = header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name}"));
    &row[i]
}

fn num(s: &str) -> f64 {
    s.parse()
        .unwrap_or_else(|_| panic!("{s:?} is not a number"))
}

// ---------------------------------------------------------------- freqs

#[test]
fn freqs_reproduce_published_cwru_6205_multipliers() {
    let out = ok(&[
        "freqs",
        s(&data("cwru_6205.ron")),
        "--speed",
        "1797",
        "--format",
        "csv",
    ]);
    let (h, rows) = read_csv(&out);
    let get = |line: &str| {
        let r = rows
            .iter()
            .find(|r| r[0] == line)
            .unwrap_or_else(|| panic!("{line}"));
        (
            num(csv_field(&h, r, "hz")),
            num(csv_field(&h, r, "multiple")),
        )
    };
    // CWRU Bearing Data Center, 6205-2RS JEM: BPFI 5.4152, BPFO 3.5848, FTF 0.39828, BSF 4.7135.
    for (line, published) in [
        ("BPFI", 5.4152),
        ("BPFO", 3.5848),
        ("FTF", 0.39828),
        ("BSF2", 4.7135),
    ] {
        let (hz, m) = get(line);
        assert!((m - published).abs() < 1e-4, "{line}: {m} vs {published}");
        assert!(
            (hz - m * 1797.0 / 60.0).abs() < 1e-9,
            "{line}: Hz = multiple x shaft rate"
        );
    }
}

#[test]
fn freqs_reproduce_the_paper_table_2_and_all_formats_agree() {
    let g = data("paper_mb_er_16k.ron");
    let args = ["freqs", s(&g), "--speed", "3600", "--rotating", "outer"];
    let table = ok(&args);
    assert!(
        table.contains("FTF") && table.contains("36.0580"),
        "{table}"
    );
    let json = ok(&[&args[..], &["--format", "json"]].concat());
    // model.md §2: f_c = 36.058 Hz, f_b = 142.506 Hz, f_VC = 324.52 Hz at 3600 rpm.
    assert!(json.contains("\"hz\": 36.05798"), "{json}");
    assert!(json.contains("\"hz\": 142.5062"), "{json}");
    assert!(json.contains("\"hz\": 324.521"), "{json}");
    assert!(json.trim_start().starts_with('{') && json.trim_end().ends_with('}'));
    let ron_text = ok(&[&args[..], &["--format", "ron"]].concat());
    assert!(ron_text.contains("multiple: 2.3751"), "{ron_text}");
}

// ---------------------------------------------------------------- simulate

/// A scenario with a `measurement` writes the measured record: t and `measured` at the DAQ
/// rate, the same numbers as the library's `simulate_measured`, and the sidecar says so.
#[test]
fn simulate_writes_the_measured_record_of_a_scenario_with_a_measurement() {
    let dir = tempfile::tempdir().unwrap();
    let scen = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/scenarios/measured_outer_race.ron");
    let npy = dir.path().join("m.npy");
    simulate(&scen, &npy, &["--duration", "0.1", "-q"]);
    let (shape, v) = read_npy(&npy);
    assert_eq!(shape, vec![1200, 2]);
    let mut sc = bearing_dynamics::Scenario::from_ron_file(&scen).unwrap();
    sc.duration_s = 0.1;
    let lib = bearing_dynamics::simulate_measured(&sc).unwrap();
    for (i, x) in lib.record.signal.iter().enumerate() {
        assert_eq!(v[2 * i + 1].to_bits(), x.to_bits(), "sample {i}");
    }
    assert!((v[2] - v[0] - 1.0 / 12_000.0).abs() < 1e-12);
    let meta = std::fs::read_to_string(dir.path().join("m.meta.ron")).unwrap();
    assert!(meta.contains("sample_rate_hz: 12000.0"), "{meta}");
    assert!(
        meta.contains("(name: \"measured\", unit: \"m/s^2\""),
        "{meta}"
    );
    // --channels does not apply to a measured record.
    let out = common::bearing()
        .args([
            "simulate",
            s(&scen),
            "-o",
            s(&npy),
            "--channels",
            "t,ay",
            "-q",
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--channels does not apply"));
}

#[test]
fn simulate_writes_npy_csv_and_metadata() {
    let dir = tempfile::tempdir().unwrap();
    let scen = data("short_light_load.ron");
    let npy = dir.path().join("out.npy");
    ok(&["simulate", s(&scen), "-o", s(&npy), "-q"]);
    let (shape, v) = read_npy(&npy);
    // 20 ms at 100 kHz after a 5 ms transient; default channels t, ax, ay.
    assert_eq!(shape, vec![2000, 3]);
    assert!((v[0] - 0.005).abs() < 1e-12 && (v[3] - v[0] - 1e-5).abs() < 1e-12);
    let meta = std::fs::read_to_string(dir.path().join("out.meta.ron")).unwrap();
    for needle in [
        "sample_rate_hz: 100000.0",
        "(name: \"ax\", unit: \"m/s^2\"",
        "bearing_cli: \"0.1.0\"",
        "scenario: (",
        "CageFriction(",
    ] {
        assert!(meta.contains(needle), "{needle} missing in\n{meta}");
    }
    // The same run as CSV, with a ball force and the integrator named explicitly: identical numbers.
    let csv = dir.path().join("out.csv");
    simulate(
        &scen,
        &csv,
        &["--channels", "t,ax,q2", "--integrator", "newmark", "-q"],
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let (h, rows) = read_csv(&text);
    assert_eq!(h, vec!["t", "ax", "q2"]);
    assert_eq!(rows.len(), 2000);
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(
            num(&r[1]).to_bits(),
            v[3 * i + 1].to_bits(),
            "row {i}: CSV round trip is exact"
        );
        assert!(num(&r[2]) >= 0.0, "contact forces push, never pull");
    }
}

#[test]
fn simulate_rk45_and_newmark_agree_and_duration_override_applies() {
    let dir = tempfile::tempdir().unwrap();
    let scen = data("short_light_load.ron");
    let a = dir.path().join("nm.npy");
    let b = dir.path().join("rk.npy");
    simulate(
        &scen,
        &a,
        &["--channels", "x,y", "--duration", "0.01", "-q"],
    );
    simulate(
        &scen,
        &b,
        &[
            "--channels",
            "x,y",
            "--duration",
            "0.01",
            "--integrator",
            "rk45",
            "-q",
        ],
    );
    let (sa, va) = read_npy(&a);
    let (sb, vb) = read_npy(&b);
    assert_eq!(sa, vec![1000, 2]);
    assert_eq!(sb, sa);
    // Two independent integrators of the same system: displacements agree to well below
    // their size (~µm).
    let scale = va.iter().map(|v| v.abs()).fold(0.0, f64::max);
    let diff = va
        .iter()
        .zip(&vb)
        .map(|(p, q)| (p - q).abs())
        .fold(0.0, f64::max);
    assert!(scale > 1e-7, "{scale}");
    assert!(
        diff < 1e-3 * scale,
        "max |x_newmark - x_rk45| = {diff:e}, scale {scale:e}"
    );
}

// ---------------------------------------------------------------- analyze

fn write_am_signal(path: &Path, fs: f64, n: usize) {
    // (1 + 0.3 cos 2π 50 t) cos 2π 2000 t: envelope 1 + 0.3 cos 2π 50 t, a 0.3 line at 50 Hz.
    let mut text = String::from("t,acc\n");
    for i in 0..n {
        let t = i as f64 / fs;
        let x = (1.0 + 0.3 * (2.0 * PI * 50.0 * t).cos()) * (2.0 * PI * 2000.0 * t).cos();
        text.push_str(&format!("{t},{x}\n"));
    }
    std::fs::write(path, text).unwrap();
}

#[test]
fn analyze_reads_the_known_am_line_with_both_estimators() {
    let dir = tempfile::tempdir().unwrap();
    let sig = dir.path().join("am.csv");
    write_am_signal(&sig, 10_000.0, 10_000);
    for est in ["ls", "peak"] {
        let out = ok(&[
            "analyze",
            s(&sig),
            "--fs",
            "10000",
            "--column",
            "acc",
            "--lines",
            "fm=50,f2=120",
            "--band",
            "1000:3000",
            "--estimator",
            est,
            "--format",
            "csv",
        ]);
        let (h, rows) = read_csv(&out);
        let fm = rows
            .iter()
            .find(|r| r[0] == "line" && r[1] == "fm")
            .expect("fm row");
        let a = num(csv_field(&h, fm, "value"));
        assert!((a - 0.3).abs() < 1e-3, "{est}: A(50 Hz) = {a}");
        let f2 = rows
            .iter()
            .find(|r| r[0] == "line" && r[1] == "f2")
            .expect("f2 row");
        assert!(
            num(csv_field(&h, f2, "value")) < 1e-3,
            "{est}: no line at 120 Hz"
        );
        let rms = rows
            .iter()
            .find(|r| r[0] == "stat" && r[1] == "rms")
            .unwrap();
        // RMS of the AM signal: sqrt((1 + 0.3²/2) / 2).
        let want = ((1.0 + 0.045) / 2.0f64).sqrt();
        assert!((num(csv_field(&h, rms, "value")) - want).abs() < 1e-6);
    }
}

#[test]
fn analyze_finds_the_fault_line_in_measured_records() {
    // The CWRU excerpts always; the MFPT records (not excerpted: CC BY-NC-SA) where ../shared is.
    let mut cases = vec![
        (
            excerpts().join("cwru_105_ir007_12k_de.npy"),
            "12000",
            "cwru_6205.ron",
            "1797",
            "BPFI",
        ),
        (
            excerpts().join("cwru_130_or007_12k_de.npy"),
            "12000",
            "cwru_6205.ron",
            "1796",
            "BPFO",
        ),
    ];
    if let Some(rec) = shared_recordings("the MFPT cases of analyze_finds_the_fault_line") {
        cases.push((
            rec.join("mfpt_outer_vload_1.npy"),
            "48828",
            "mfpt_nice.ron",
            "1500",
            "BPFO",
        ));
        cases.push((
            rec.join("mfpt_inner_vload_1.npy"),
            "48828",
            "mfpt_nice.ron",
            "1500",
            "BPFI",
        ));
    }
    for (file, fs, geom, rpm, fault) in cases {
        let file = s(&file);
        let out = ok(&[
            "analyze",
            file,
            "--fs",
            fs,
            "--bearing",
            s(&data(geom)),
            "--speed",
            rpm,
            "--format",
            "csv",
        ]);
        let (h, rows) = read_csv(&out);
        let lines: Vec<&Vec<String>> = rows.iter().filter(|r| r[0] == "line").collect();
        assert_eq!(lines.len(), 6, "{file}");
        let ptm = |r: &Vec<String>| num(csv_field(&h, r, "peak_to_median"));
        let best = lines
            .iter()
            .filter(|r| r[1] != "FVC") // FVC = BPFO with the outer race fixed
            .max_by(|a, b| ptm(a).total_cmp(&ptm(b)))
            .unwrap();
        assert_eq!(best[1], fault, "{file}: strongest line\n{out}");
        assert!(ptm(best) > 5.0, "{file}: {fault} peak/median {}", ptm(best));
        // Slip: the found line sits within 2 % of the kinematic one.
        let (f0, f1) = (
            num(csv_field(&h, best, "frequency_hz")),
            num(csv_field(&h, best, "measured_hz")),
        );
        assert!((f1 - f0).abs() <= 0.02 * f0 + 1e-9, "{file}: {f1} vs {f0}");
        assert!(
            rows.iter().any(|r| r[0] == "R_L" && r[1] == "BSF1±FTF"),
            "{file}"
        );
    }
}

#[test]
fn analyze_table_json_ron_and_plot() {
    let dir = tempfile::tempdir().unwrap();
    let rec = excerpts().join("cwru_105_ir007_12k_de.npy");
    let g = data("cwru_6205.ron");
    let base = [
        "analyze",
        s(&rec),
        "--fs",
        "12000",
        "--bearing",
        s(&g),
        "--speed",
        "1797",
    ];
    let svg = dir.path().join("env.svg");
    let table = ok(&[&base[..], &["--plot", s(&svg)]].concat());
    for needle in [
        "kurtogram",
        "BPFI",
        "peak/median",
        "BSF1±FTF",
        "R_L",
        "peak-search",
    ] {
        assert!(table.contains(needle), "{needle} missing in\n{table}");
    }
    let svg_text = std::fs::read_to_string(&svg).unwrap();
    assert!(
        svg_text.contains("<svg") && svg_text.contains("BPFI"),
        "svg"
    );
    let json = ok(&[&base[..], &["--format", "json", "--band", "2000:5000"]].concat());
    assert!(
        json.contains("\"chosen_by\": \"--band\"") && json.contains("\"low_hz\": 2000.0"),
        "{json}"
    );
    let ron_text = ok(&[&base[..], &["--format", "ron", "--estimator", "ls"]].concat());
    assert!(
        ron_text.contains("estimator: \"least-squares(Hann-weighted)\""),
        "{ron_text}"
    );
    let ron_text = ok(&[&base[..], &["--format", "ron", "--estimator", "ls-plain"]].concat());
    assert!(
        ron_text.contains("estimator: \"least-squares\""),
        "{ron_text}"
    );
}

#[test]
fn analyze_reads_a_simulate_output_with_its_sidecar() {
    let dir = tempfile::tempdir().unwrap();
    let npy = dir.path().join("sim.npy");
    simulate(&data("short_light_load.ron"), &npy, &["-q"]);
    // No --fs: the sample rate and the channel names come from sim.meta.ron; column ax by default.
    let out = ok(&[
        "analyze",
        s(&npy),
        "--lines",
        "fc=36.058,fb=142.506",
        "--band",
        "500:20000",
    ]);
    assert!(out.contains("[ax]") && out.contains("100000 Hz"), "{out}");
    // 20 ms cannot resolve f_c from f_b ± ... : lines 36 Hz apart need > 3·1.5·50 Hz.
    assert!(out.contains("NO"), "{out}");
    let full = ok(&[
        "analyze",
        s(&npy),
        "--lines",
        "fb=142.506",
        "--band",
        "full",
        "--format",
        "json",
    ]);
    assert!(
        full.contains("\"chosen_by\": \"--band full\"") && full.contains("\"high_hz\": 50000.0"),
        "{full}"
    );
}

// ---------------------------------------------------------------- errors

fn assert_fails(args: &[&str], needles: &[&str], must_not_exist: &[&Path]) {
    let (code, out, err) = run(args);
    assert_ne!(code, 0, "bearing {args:?} should fail");
    assert_ne!(code, 101, "bearing {args:?} panicked: {err}");
    for n in needles {
        assert!(
            err.contains(n),
            "bearing {args:?}: {n:?} missing in stderr:\n{err}"
        );
    }
    assert!(
        !err.contains("panicked") && !err.contains("RUST_BACKTRACE"),
        "{err}"
    );
    assert_eq!(
        err.lines().filter(|l| l.starts_with("error")).count(),
        1,
        "one message:\n{err}"
    );
    assert!(out.is_empty(), "nothing on stdout: {out}");
    for p in must_not_exist {
        assert!(!p.exists(), "{} must not exist", p.display());
    }
}

#[test]
fn bad_scenarios_give_one_clear_message_and_no_output() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o.npy");
    let meta = dir.path().join("o.meta.ron");
    let write = |name: &str, text: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    // Missing file.
    let missing = dir.path().join("nope.ron");
    assert_fails(
        &["simulate", s(&missing), "-o", s(&out)],
        &["nope.ron", "cannot read"],
        &[&out, &meta],
    );
    // Syntax error: a missing comma on line 3.
    let syn = write(
        "syntax.ron",
        "(\n    name: \"x\",\n    duration_s: 0.01\n    mass_kg: 0.5,\n)\n",
    );
    assert_fails(
        &["simulate", s(&syn), "-o", s(&out)],
        &["syntax.ron", "line 4", "column"],
        &[&out, &meta],
    );
    // Unknown field.
    let unk = write("unknown.ron", "(name: \"x\", mass_kgs: 0.5)\n");
    assert_fails(
        &["simulate", s(&unk), "-o", s(&out)],
        &["mass_kgs", "unknown field"],
        &[&out, &meta],
    );
    // Invalid value.
    let inv = write(
        "invalid.ron",
        "(name: \"x\", mass_kg: -0.5, duration_s: 0.01)\n",
    );
    assert_fails(
        &["simulate", s(&inv), "-o", s(&out)],
        &["mass_kg"],
        &[&out, &meta],
    );
    // Invalid override.
    let good = data("short_light_load.ron");
    assert_fails(
        &["simulate", s(&good), "-o", s(&out), "--duration", "-1"],
        &["duration_s"],
        &[&out, &meta],
    );
    // Unknown channel.
    assert_fails(
        &["simulate", s(&good), "-o", s(&out), "--channels", "t,az"],
        &["az", "known:"],
        &[&out, &meta],
    );
    // Unsupported output type.
    let txt = dir.path().join("o.txt");
    assert_fails(
        &["simulate", s(&good), "-o", s(&txt)],
        &[".npy or .csv"],
        &[&txt],
    );
    // Output directory missing: no partial file anywhere.
    let deep = dir.path().join("no/such/dir/o.npy");
    assert_fails(
        &["simulate", s(&good), "-o", s(&deep)],
        &["does not exist"],
        &[&deep],
    );
    assert_eq!(
        list(dir.path())
            .iter()
            .filter(|n| n.contains("bearing-tmp"))
            .count(),
        0
    );
}

#[test]
fn bad_signals_and_geometries_give_one_clear_message() {
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("p.svg");
    // A signal with a NaN.
    let nan = dir.path().join("nan.csv");
    let mut text = String::from("acc\n");
    for i in 0..1000 {
        text.push_str(if i == 417 { "nan\n" } else { "0.5\n" });
    }
    std::fs::write(&nan, text).unwrap();
    assert_fails(
        &[
            "analyze",
            s(&nan),
            "--fs",
            "1000",
            "--lines",
            "a=10",
            "--plot",
            s(&svg),
        ],
        &["non-finite", "sample 417"],
        &[&svg],
    );
    // A CSV cell that is not a number names line and column.
    let bad = dir.path().join("bad.csv");
    std::fs::write(&bad, "a,b\n1,2\n3,x\n").unwrap();
    assert_fails(
        &["analyze", s(&bad), "--fs", "1000", "--column", "b"],
        &["line 3", "\"x\""],
        &[],
    );
    // Missing signal file.
    assert_fails(
        &["analyze", s(&dir.path().join("none.npy")), "--fs", "1000"],
        &["none.npy"],
        &[],
    );
    // Bad band and a line above Nyquist.
    let rec = excerpts().join("cwru_105_ir007_12k_de.npy");
    assert_fails(
        &[
            "analyze",
            s(&rec),
            "--fs",
            "12000",
            "--band",
            "5000:9000",
            "--lines",
            "a=100",
        ],
        &["--band", "Nyquist"],
        &[],
    );
    assert_fails(
        &["analyze", s(&rec), "--fs", "12000", "--lines", "a=7000"],
        &["Nyquist"],
        &[],
    );
    // Geometry: syntax error, unknown field, invalid value.
    let g1 = dir.path().join("g1.ron");
    std::fs::write(
        &g1,
        "(n_balls: 9, ball_diameter_m: 0.008\n pitch_diameter_m: 0.04)",
    )
    .unwrap();
    assert_fails(
        &["freqs", s(&g1), "--speed", "100"],
        &["g1.ron", "line 2, column"],
        &[],
    );
    let g2 = dir.path().join("g2.ron");
    std::fs::write(
        &g2,
        "(n_balls: 9, ball_diameter_m: 0.008, pitch_diameter_m: 0.04, colour: 1)",
    )
    .unwrap();
    assert_fails(&["freqs", s(&g2), "--speed", "100"], &["colour"], &[]);
    let g3 = dir.path().join("g3.ron");
    std::fs::write(
        &g3,
        "(n_balls: 9, ball_diameter_m: 0.08, pitch_diameter_m: 0.04, contact_angle_deg: 0.0)",
    )
    .unwrap();
    assert_fails(
        &["freqs", s(&g3), "--speed", "100"],
        &["ball_diameter_m", "pitch_diameter_m"],
        &[],
    );
    assert_fails(
        &["freqs", s(&data("cwru_6205.ron")), "--speed", "-5"],
        &["--speed"],
        &[],
    );
}

#[test]
fn usage_errors_exit_2_and_help_has_examples() {
    let (code, _, err) = run(&["simulate", "--bogus"]);
    assert_eq!(code, 2, "{err}");
    for sub in ["simulate", "analyze", "freqs", "sweep", "severity", "trend"] {
        let out = ok(&[sub, "--help"]);
        assert!(
            out.contains("Examples:") && out.contains(&format!("bearing {sub}")),
            "{sub}: {out}"
        );
    }
}

#[test]
fn verbosity_flags_control_the_log() {
    let dir = tempfile::tempdir().unwrap();
    let npy = dir.path().join("v.npy");
    let scen = data("short_light_load.ron");
    let (_, _, loud) = run(&[
        "simulate",
        s(&scen),
        "-o",
        s(&npy),
        "--duration",
        "0.002",
        "-v",
    ]);
    assert!(
        loud.contains("INFO") && loud.contains("simulate done"),
        "{loud}"
    );
    let (_, _, quiet) = run(&[
        "simulate",
        s(&scen),
        "-o",
        s(&npy),
        "--duration",
        "0.002",
        "-q",
    ]);
    assert!(quiet.is_empty(), "{quiet}");
    let (_, _, dbg) = run(&["freqs", s(&data("cwru_6205.ron")), "--speed", "1797", "-vv"]);
    assert!(!dbg.contains("ERROR"), "{dbg}");
}

#[test]
fn version_lists_the_crate_versions() {
    let v = env!("CARGO_PKG_VERSION");
    let out = ok(&["--version"]);
    let mut lines = out.lines();
    assert_eq!(lines.next(), Some(format!("bearing {v}").as_str()), "{out}");
    let crates: Vec<(String, String)> = lines
        .map(|l| {
            let mut w = l.split_whitespace();
            (w.next().unwrap().to_owned(), w.next().unwrap().to_owned())
        })
        .collect();
    let names: Vec<&str> = crates.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        names,
        [
            "bearing-kinematics",
            "bearing-contact",
            "bearing-integrators",
            "bearing-faults",
            "bearing-dynamics",
            "bearing-signal",
            "bearing-monitor",
            "bearing-cli"
        ],
        "{out}"
    );
    // The workspace shares one version today; each line is the crate's own CARGO_PKG_VERSION.
    assert!(crates.iter().all(|(_, ver)| ver == v), "{out}");
    // -V stays short.
    assert_eq!(ok(&["-V"]).trim(), format!("bearing {v}"));
}
