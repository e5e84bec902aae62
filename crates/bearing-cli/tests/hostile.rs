//! Regression tests of issue 14: each hostile input of the report gets one clear error (exit 1,
//! one `error:` line, no panic or abort), nothing is lost, nothing is mixed.

mod common;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use common::npy::npy_v1;
use common::{bearing, data, is_char_device, list, make_char_device, make_fifo, run, s};

use common::read;

/// A clean failure: see [`common::refused_with`] (messages of at most 2000 bytes).
fn refused(args: &[&str], needles: &[&str]) -> String {
    common::refused_with(args, needles, &[], 2000)
}

use common::write_file as scenario;

const SHORT: &str = "transient_s: 0.0, duration_s: 0.002, output_rate_hz: 1e5";

#[test]
fn crashes_of_item_3_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    // A .npy whose shape overflows when multiplied.
    let npy = dir.path().join("overflow.npy");
    std::fs::write(
        &npy,
        npy_v1(
            "{'descr': '<f8', 'fortran_order': False, 'shape': (4294967296, 4294967297), }",
            &[0u8; 64],
        ),
    )
    .unwrap();
    refused(&["analyze", s(&npy), "--fs", "1000"], &["overflows"]);
    // A shape that does not overflow but is larger than the file.
    std::fs::write(
        &npy,
        npy_v1(
            "{'descr': '<f8', 'fortran_order': False, 'shape': (100000000000, 2), }",
            &[0u8; 64],
        ),
    )
    .unwrap();
    refused(&["analyze", s(&npy), "--fs", "1000"], &["needs", "bytes"]);
    // n_balls = 2^64 - 1 and 10^9.
    for n in ["18446744073709551615", "1000000000", "1000000"] {
        let p = scenario(
            dir.path(),
            "balls.ron",
            &format!(
                "(geometry: (n_balls: {n}, ball_diameter_m: 1e-9, pitch_diameter_m: 0.04), {SHORT})"
            ),
        );
        let out = dir.path().join("o.npy");
        refused(
            &["simulate", s(&p), "-o", s(&out)],
            &["geometry.n_balls", "at most 1000"],
        );
        assert!(!out.exists());
    }
    // Sweep grids of 4 x 100000 values and of 4 x 65536 values (2^64 cases).
    let base = data("short_light_load.ron");
    for n in [100_000, 65_536] {
        let axes: Vec<String> = (0..4)
            .map(|i| {
                format!("(name: \"p{i}\", path: \"mass_kg\", linspace: (start: 0.1, stop: 1.0, n: {n}))")
            })
            .collect();
        let p = scenario(
            dir.path(),
            "grid.ron",
            &format!("(base: File({:?}), grid: [{}])", s(&base), axes.join(", ")),
        );
        let out = dir.path().join("grid-out");
        refused(&["sweep", s(&p), "-o", s(&out)], &["cases"]);
        assert!(!out.exists(), "nothing written");
    }
}

#[test]
fn hangs_of_item_5_are_refused_with_the_plan() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o.npy");
    let p = scenario(dir.path(), "dt.ron", "(integrator: Newmark(dt: 1e-15))");
    refused(
        &["simulate", s(&p), "-o", s(&out)],
        &["1.200e15 integration steps", "years", "--max-steps"],
    );
    // Raising the limit lets the plan through (it is then refused on bytes only if asked).
    refused(
        &[
            "simulate",
            s(&p),
            "-o",
            s(&out),
            "--max-steps",
            "2e15",
            "--max-bytes",
            "1000",
        ],
        &["--max-bytes"],
    );
    // The bytes of a 2000 s record at 1 MHz.
    let p = scenario(dir.path(), "long.ron", "(duration_s: 2000.0)");
    refused(
        &["simulate", s(&p), "-o", s(&out)],
        &["48.0 GB", "--max-bytes"],
    );
    // A linspace of 10^8 values.
    let base = data("short_light_load.ron");
    let sweep = scenario(
        dir.path(),
        "lin.ron",
        &format!(
            "(base: File({:?}), grid: [(name: \"m\", path: \"mass_kg\", linspace: (start: 0.1, stop: 1.0, n: 100000000))])",
            s(&base)
        ),
    );
    refused(
        &["sweep", s(&sweep), "-o", s(&dir.path().join("lin-out"))],
        &["100000000", "1000000"],
    );
    assert!(!out.exists());
}

#[test]
fn inputs_are_never_overwritten() {
    let dir = tempfile::tempdir().unwrap();
    let scen = scenario(dir.path(), "s.csv", &format!("({SHORT})"));
    refused(
        &["simulate", s(&scen), "-o", s(&scen)],
        &["refusing to overwrite an input"],
    );
    assert_eq!(read(&scen), format!("({SHORT})"));
    // The sidecar of the output is the input.
    let meta = scenario(dir.path(), "run.meta.ron", &format!("({SHORT})"));
    refused(
        &["simulate", s(&meta), "-o", s(&dir.path().join("run.npy"))],
        &["refusing to overwrite an input"],
    );
    assert_eq!(read(&meta), format!("({SHORT})"));
    assert!(!dir.path().join("run.npy").exists());
    // analyze v.npy --plot v.npy.
    let good = scenario(dir.path(), "g.ron", &format!("({SHORT})"));
    let v = dir.path().join("v.npy");
    common::ok(&["simulate", s(&good), "-o", s(&v), "--channels", "ax"]);
    let before = std::fs::read(&v).unwrap();
    refused(
        &["analyze", s(&v), "--plot", s(&v), "--lines", "a=100"],
        &["refusing to overwrite an input"],
    );
    assert_eq!(std::fs::read(&v).unwrap(), before);
}

#[test]
fn messages_of_item_8() {
    let dir = tempfile::tempdir().unwrap();
    // A CSV without a header.
    let csv = dir.path().join("nohead.csv");
    std::fs::write(&csv, "0.0,1.0\n1.0,2.0\n").unwrap();
    refused(&["analyze", s(&csv), "--fs", "1000"], &["header"]);
    // A sample of 1e308 is named as too large, not reported as NaN.
    let big = dir.path().join("big.csv");
    let mut text = "ax\n".to_owned();
    for i in 0..300 {
        text.push_str(if i == 7 { "1e308\n" } else { "0.5\n" });
    }
    std::fs::write(&big, text).unwrap();
    let e = refused(
        &["analyze", s(&big), "--fs", "1000", "--lines", "a=10"],
        &["sample 7", "1e308"],
    );
    assert!(!e.contains("NaN"), "{e}");
    // A file that is not RON is not echoed (the first token of /etc/shadow).
    let shadow = scenario(
        dir.path(),
        "shadow.ron",
        "root:$6$saltsalt$secrethash:19000:0:99999:7:::\n",
    );
    let e = refused(
        &["simulate", s(&shadow), "-o", s(&dir.path().join("x.npy"))],
        &["not a RON value"],
    );
    assert!(!e.contains("root") && !e.contains("secret"), "{e}");
    let e = refused(
        &["freqs", s(&shadow), "--speed", "1000"],
        &["not a RON value"],
    );
    assert!(!e.contains("root"), "{e}");
    // A sweep whose base is a FIFO is refused before it is opened (it would block).
    let fifo = dir.path().join("base.fifo");
    if make_fifo(&fifo) {
        let text = format!("(base: File({:?}))", fifo.display().to_string());
        let sweep = scenario(dir.path(), "zero.ron", &text);
        refused(
            &["sweep", s(&sweep), "-o", s(&dir.path().join("z"))],
            &["base.fifo", "FIFO", "not a regular file"],
        );
    }
    // A 1 x N array is one signal, and a many-column error lists only a few names.
    let row = dir.path().join("row.npy");
    let n = 30_000usize;
    let data: Vec<u8> = (0..n)
        .flat_map(|i| ((i as f64 * 0.01).sin()).to_le_bytes())
        .collect();
    std::fs::write(
        &row,
        npy_v1(
            &format!("{{'descr': '<f8', 'fortran_order': False, 'shape': (1, {n}), }}"),
            &data,
        ),
    )
    .unwrap();
    let (code, _, err) = run(&["analyze", s(&row), "--fs", "1000", "--lines", "a=10", "-q"]);
    assert_eq!(code, 0, "{err}");
    let wide = dir.path().join("wide.npy");
    let data: Vec<u8> = (0..2 * 3000)
        .flat_map(|i| (i as f64).to_le_bytes())
        .collect();
    std::fs::write(
        &wide,
        npy_v1(
            "{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3000), }",
            &data,
        ),
    )
    .unwrap();
    refused(&["analyze", s(&wide), "--fs", "1000"], &["more"]);
    // An RK45 failure is printed once.
    let rk = scenario(
        dir.path(),
        "rk.ron",
        &format!("(integrator: Rk45(max_steps: 3), {SHORT})"),
    );
    let e = refused(
        &["simulate", s(&rk), "-o", s(&dir.path().join("rk.npy"))],
        &["maximum number of steps"],
    );
    assert_eq!(e.matches("maximum number of steps").count(), 1, "{e}");
    // Large clearance: the equilibrium error says why.
    let cl = scenario(
        dir.path(),
        "cl.ron",
        &format!(
            "(geometry: (n_balls: 9, ball_diameter_m: 7.94e-3, pitch_diameter_m: 39.32e-3, radial_clearance_m: 1e-2), {SHORT})"
        ),
    );
    let (code, _, err) = run(&["simulate", s(&cl), "-o", s(&dir.path().join("cl.npy"))]);
    if code != 0 {
        assert!(
            err.contains("clearance") && err.lines().count() <= 2,
            "{err}"
        );
    }
}

#[test]
fn implausible_results_warn_on_stderr_and_in_the_sidecar() {
    let dir = tempfile::tempdir().unwrap();
    let p = scenario(
        dir.path(),
        "soft.ron",
        &format!("(contact: (load_deflection_factor: 1e-30), {SHORT})"),
    );
    let out = dir.path().join("soft.npy");
    let (code, _, err) = run(&["simulate", s(&p), "-o", s(&out), "--channels", "x"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("deflection") && err.contains("ball diameter"),
        "{err}"
    );
    let meta = read(&dir.path().join("soft.meta.ron"));
    assert!(
        meta.contains("warnings: [\n        \"largest ball deflection"),
        "{meta}"
    );
    // A plausible run has an empty list.
    let p = scenario(dir.path(), "ok.ron", &format!("({SHORT})"));
    let out = dir.path().join("ok.npy");
    let (code, _, err) = run(&["simulate", s(&p), "-o", s(&out)]);
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("implausible"), "{err}");
    assert!(read(&dir.path().join("ok.meta.ron")).contains("warnings: [\n    ],"));
}

#[test]
fn sigint_and_sigterm_remove_the_temporary_files() {
    let dir = tempfile::tempdir().unwrap();
    // 2 s of record at 1 MHz: long enough to be interrupted while writing.
    let p = scenario(
        dir.path(),
        "long.ron",
        "(transient_s: 0.0, duration_s: 5.0)",
    );
    for (sig, code) in [("INT", 130), ("TERM", 143)] {
        let out = dir.path().join(format!("{sig}.npy"));
        let mut child = bearing()
            .args(["simulate", s(&p), "-o", s(&out), "-q"])
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        let deadline = Instant::now() + Duration::from_secs(60);
        while !list(dir.path())
            .iter()
            .any(|n| n.starts_with(".bearing-tmp-"))
        {
            assert!(Instant::now() < deadline, "no temporary file appeared");
            assert!(child.try_wait().unwrap().is_none(), "finished too early");
            std::thread::sleep(Duration::from_millis(5));
        }
        let kill = std::process::Command::new("kill")
            .args([&format!("-{sig}"), &child.id().to_string()])
            .status()
            .unwrap();
        assert!(kill.success());
        let status = child.wait().unwrap();
        assert_eq!(status.code(), Some(code), "SIG{sig}");
        let left: Vec<String> = list(dir.path())
            .into_iter()
            .filter(|n| n.starts_with(".bearing"))
            .collect();
        assert!(left.is_empty(), "SIG{sig} left {left:?}");
        assert!(!out.exists());
    }
}

fn sweep_file(dir: &Path, name: &str, damping: f64, duration: f64) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(
        &p,
        format!(
            r#"(
    base: Inline(
        name: "lock",
        faults: [CageFriction(balls: [2, 4]), OutOfBalance(amplitude_n: 10.0)],
        damping_n_s_per_m: {damping:?},
        transient_s: 0.002,
        duration_s: {duration:?},
        output_rate_hz: 1e5,
    ),
    grid: [
        (name: "f_ce_n", path: "faults.1.amplitude_n", values: [1.0, 10.0, 100.0, 300.0]),
        (name: "xi", path: "faults.0.stiffness_change", values: [0.08, 0.1]),
    ],
    analysis: (carriers: [1]),
)
"#
        ),
    )
    .unwrap();
    p
}

#[test]
fn two_sweeps_do_not_mix_and_results_are_verified() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    // About 8 x 0.15 s of work in one thread (dev profile): the window for the checks below.
    let a = sweep_file(dir.path(), "a.ron", 200.0, 3.0);
    let b = sweep_file(dir.path(), "b.ron", 300.0, 3.0);
    let mut first = bearing()
        .args(["sweep", s(&a), "-o", s(&out), "--jobs", "1", "-q"])
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(60);
    while !out.join("sweep-claim.ron").exists() {
        assert!(Instant::now() < deadline);
        std::thread::sleep(Duration::from_millis(2));
    }
    // While the first runs: a different definition, and the same one again, are refused.
    let pid = format!("pid {}", first.id());
    let (code, _, err) = run(&["sweep", s(&b), "-o", s(&out), "-q"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains(s(&out)) && err.contains(&pid), "{err}");
    let (code, _, err) = run(&["sweep", s(&a), "-o", s(&out), "-q"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("locked") && err.contains(&pid), "{err}");
    assert!(
        first.try_wait().unwrap().is_none(),
        "the first sweep finished before the checks (too fast a machine for this test)"
    );
    assert!(first.wait().unwrap().success());
    let table = read(&out.join("results.csv"));
    // The same definition in a fresh directory gives the same table: nothing was mixed in.
    let fresh = dir.path().join("fresh");
    common::ok(&["sweep", s(&a), "-o", s(&fresh), "-q"]);
    assert_eq!(read(&fresh.join("results.csv")), table);
    // After the first finished, the other definition is still refused (the directory is its).
    let (code, _, err) = run(&["sweep", s(&b), "-o", s(&out), "-q"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("different sweep definition"), "{err}");

    // An edited row (digest kept) does not verify: the case is recomputed, the table is right.
    let case3 = out.join("cases").join("case-000003.ron");
    let text = read(&case3);
    let row = text
        .split("row:\"")
        .nth(1)
        .unwrap()
        .split('"')
        .next()
        .unwrap();
    std::fs::write(&case3, text.replace(row, "3,x,y")).unwrap();
    let (code, _, err) = run(&["sweep", s(&a), "-o", s(&out)]);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("1 run, 7 already done") && err.contains("recomputed"),
        "{err}"
    );
    assert_eq!(read(&out.join("results.csv")), table);

    // merge verifies shard content: an edited shard row is refused.
    let shards = dir.path().join("shards");
    for k in 0..2 {
        common::ok(&[
            "sweep",
            s(&a),
            "-o",
            s(&shards),
            "--shard",
            &format!("{k}/2"),
            "-q",
        ]);
    }
    let t1 = shards.join("results.shard-1-of-2.csv");
    let text = read(&t1);
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    lines[1] = lines[1].replacen(",0.", ",9.", 1);
    std::fs::write(&t1, lines.join("\n") + "\n").unwrap();
    refused(
        &["sweep", "merge", s(&shards)],
        &["results.shard-1-of-2.csv", "digest"],
    );
    assert!(!shards.join("results.csv").exists());
}

// ---- Issue 27: hostile inputs, second round -------------------------------------------------

/// A short healthy CSV record at 12 kHz (analyze/diagnose input) in `dir`.
fn small_record(dir: &Path) -> PathBuf {
    let p = dir.join("rec.csv");
    let mut text = String::from("ax\n");
    for i in 0..4096 {
        let t = i as f64 / 12000.0;
        text.push_str(&format!(
            "{}\n",
            (2.0 * std::f64::consts::PI * 157.0 * t).sin() + 0.1 * ((i * 7919) % 13) as f64
        ));
    }
    std::fs::write(&p, text).unwrap();
    p
}

/// `bearing diagnose SIGNAL` of a 12 kHz record of the CWRU 6205 (`geometry`) at 1797 rpm.
fn diagnose_args<'a>(signal: &'a Path, geometry: &'a Path) -> [&'a str; 8] {
    let (sig, geo) = (s(signal), s(geometry));
    [
        "diagnose",
        sig,
        "--fs",
        "12000",
        "--bearing",
        geo,
        "--speed",
        "1797",
    ]
}

/// Names left in `dir` that an interrupted or refused run might have left.
fn temporaries(dir: &Path) -> Vec<String> {
    list(dir)
        .into_iter()
        .filter(|n| n.starts_with(".bearing-tmp") || n.starts_with(".bearing-old"))
        .collect()
}

#[test]
fn devices_and_fifos_are_never_replaced() {
    let geometry = data("cwru_6205.ron");
    let dir = tempfile::tempdir().unwrap();
    let rec = small_record(dir.path());
    let null = dir.path().join("null.csv");
    let full = dir.path().join("full");
    if make_char_device(&null, 1, 3) && make_char_device(&full, 1, 7) {
        // A plot into a null device is written in place: the device stays a device.
        common::ok(&["analyze", s(&rec), "--fs", "12000", "--plot", s(&null)]);
        assert!(is_char_device(&null), "the device was replaced");
        common::ok(&[&diagnose_args(&rec, &geometry)[..], &["--plot", s(&null)]].concat());
        assert!(is_char_device(&null));
        // A full device fails the write, and stays a device.
        refused(
            &["analyze", s(&rec), "--fs", "12000", "--plot", s(&full)],
            &["cannot write", "No space left"],
        );
        assert!(is_char_device(&full));
        // A simulation streams into a file renamed into place: a device is refused up front.
        let sc = scenario(dir.path(), "s.ron", &format!("({SHORT})"));
        refused(
            &["simulate", s(&sc), "-o", s(&null)],
            &["character device", "regular file"],
        );
        assert!(is_char_device(&null));
        assert!(
            !dir.path().join("null.meta.ron").exists(),
            "no sidecar beside the device"
        );
        assert_eq!(temporaries(dir.path()), Vec::<String>::new());
    }
    let fifo = dir.path().join("out.fifo");
    if make_fifo(&fifo) {
        // An output FIFO is refused at once (never blocked on, never replaced).
        refused(
            &["analyze", s(&rec), "--fs", "12000", "--plot", s(&fifo)],
            &["FIFO"],
        );
        let sc = scenario(dir.path(), "s2.ron", &format!("({SHORT})"));
        let fifo_csv = dir.path().join("o.csv");
        assert!(make_fifo(&fifo_csv));
        refused(&["simulate", s(&sc), "-o", s(&fifo_csv)], &["FIFO"]);
        // An input FIFO without a writer is refused before it is opened (it would block).
        let in_fifo = dir.path().join("in.csv");
        assert!(make_fifo(&in_fifo));
        refused(
            &diagnose_args(&in_fifo, &geometry),
            &["FIFO", "not a regular file"],
        );
        let geo = dir.path().join("geo.ron");
        assert!(make_fifo(&geo));
        refused(&diagnose_args(&rec, &geo), &["geo.ron", "FIFO"]);
    }
}

#[test]
fn symlinks_are_followed_and_modes_kept() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario(dir.path(), "s.ron", &format!("({SHORT})"));
    let real = dir.path().join("real.csv");
    std::fs::write(&real, "old").unwrap();
    std::fs::set_permissions(&real, std::fs::Permissions::from_mode(0o600)).unwrap();
    let link = dir.path().join("link.csv");
    std::os::unix::fs::symlink("real.csv", &link).unwrap();
    common::ok(&["simulate", s(&sc), "-o", s(&link), "-q"]);
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink(),
        "the link stays"
    );
    assert!(
        read(&real).starts_with("t,"),
        "the link's target holds the output"
    );
    let mode = std::fs::metadata(&real).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode, 0o600, "the replaced file keeps its mode");
    // A dangling link is refused.
    let dangling = dir.path().join("dangling.csv");
    std::os::unix::fs::symlink("nowhere/x.csv", &dangling).unwrap();
    refused(
        &["simulate", s(&sc), "-o", s(&dangling)],
        &["symbolic link"],
    );
}

#[test]
fn inputs_that_cannot_be_bounded_are_refused() {
    let geometry = data("cwru_6205.ron");
    let dir = tempfile::tempdir().unwrap();
    // A CSV that is a symlink to a zero device.
    let zero = dir.path().join("zero");
    if make_char_device(&zero, 1, 5) {
        let link = dir.path().join("z.csv");
        std::os::unix::fs::symlink(&zero, &link).unwrap();
        refused(
            &diagnose_args(&link, &geometry),
            &["character device", "not a regular file"],
        );
    }
    // A 6 GB sparse CSV (one endless line of NUL bytes) stops at the line limit, at once.
    let sparse = dir.path().join("sparse.csv");
    std::fs::File::create(&sparse)
        .unwrap()
        .set_len(6_000_000_000)
        .unwrap();
    refused(
        &diagnose_args(&sparse, &geometry),
        &["line 1 is longer than 1048576 bytes"],
    );
    // An empty cell, and an empty line in a one-column CSV, are errors with their place.
    let gap = dir.path().join("gap.csv");
    std::fs::write(&gap, "ax\n1\n\n2\n").unwrap();
    refused(&["analyze", s(&gap), "--fs", "1000"], &["line 3 is empty"]);
    std::fs::write(&gap, "t,ax\n0,1\n1,\n").unwrap();
    refused(
        &["analyze", s(&gap), "--fs", "1000"],
        &["line 3, column 2 (ax): the cell is empty"],
    );
}

#[test]
fn a_sidecar_that_does_not_match_its_signal_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let sig = dir.path().join("r.npy");
    let data: Vec<u8> = (0..30000)
        .flat_map(|i| ((i as f64 * 0.37).sin()).to_le_bytes())
        .collect();
    std::fs::write(
        &sig,
        npy_v1(
            "{'descr': '<f8', 'fortran_order': False, 'shape': (30000,), }",
            &data,
        ),
    )
    .unwrap();
    let meta = dir.path().join("r.meta.ron");
    std::fs::write(
        &meta,
        "(sample_rate_hz: 50000.0, samples: 50000, channels: [(name: \"ax\")])",
    )
    .unwrap();
    refused(
        &["analyze", s(&sig)],
        &["r.meta.ron", "`samples: 50000`", "holds 30000 samples"],
    );
    std::fs::write(
        &meta,
        "(sample_rate_hz: 0.0, samples: 30000, channels: [(name: \"ax\")])",
    )
    .unwrap();
    let e = refused(
        &["analyze", s(&sig)],
        &["r.meta.ron", "`sample_rate_hz: 0e0`"],
    );
    assert!(!e.contains("--fs 0"), "{e}");
    // With --fs the user's rate wins and the mismatch is a warning.
    std::fs::write(
        &meta,
        "(sample_rate_hz: 50000.0, samples: 50000, channels: [(name: \"ax\")])",
    )
    .unwrap();
    let (code, _, err) = run(&["analyze", s(&sig), "--fs", "50000"]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("ignored"), "{err}");
}

#[test]
fn sweeps_write_only_into_their_own_directories() {
    let dir = tempfile::tempdir().unwrap();
    let a = sweep_file(dir.path(), "a.ron", 200.0, 0.01);
    // A directory with the user's own results is refused; the files are untouched.
    let user = dir.path().join("user");
    std::fs::create_dir(&user).unwrap();
    std::fs::write(user.join("results.csv"), "mine").unwrap();
    std::fs::write(user.join("results.meta.ron"), "mine too").unwrap();
    refused(
        &["sweep", s(&a), "-o", s(&user), "-q"],
        &["no sweep wrote", "results.csv", "--force"],
    );
    assert_eq!(read(&user.join("results.csv")), "mine");
    assert_eq!(read(&user.join("results.meta.ron")), "mine too");
    common::ok(&["sweep", s(&a), "-o", s(&user), "-q", "--force"]);
    assert!(read(&user.join("results.csv")).starts_with("case,"));
    // Its own directory is accepted again (the claim is the marker).
    common::ok(&["sweep", s(&a), "-o", s(&user), "-q"]);
    // `output:` in the file may not leave the sweep file's directory.
    for bad in ["../../../x", ".", "", "/tmp/x"] {
        let text = read(&a).replacen("(\n", &format!("(\n    output: {bad:?},\n"), 1);
        let p = dir.path().join("bad.ron");
        std::fs::write(&p, text).unwrap();
        let (code, _, err) = run(&["sweep", s(&p), "-q"]);
        assert_eq!(code, 1, "{bad}: {err}");
        assert!(err.contains("output"), "{bad}: {err}");
    }
    // --jobs far beyond the cases is capped: 8 cases with 100000 requested run as 8 threads.
    let many = dir.path().join("many");
    let mut child = bearing()
        .args(["sweep", s(&a), "-o", s(&many), "--jobs", "100000", "-q"])
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(120);
    let status = loop {
        if let Some(st) = child.try_wait().unwrap() {
            break st;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            panic!("--jobs 100000 did not finish in 120 s");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    assert!(status.success());
    assert_eq!(
        read(&many.join("results.csv")),
        read(&user.join("results.csv"))
    );
}

#[test]
fn reruns_continue_and_misplaced_case_files_are_recomputed() {
    let dir = tempfile::tempdir().unwrap();
    let a = sweep_file(dir.path(), "a.ron", 200.0, 0.01);
    let out = dir.path().join("out");
    common::ok(&["sweep", s(&a), "-o", s(&out), "-q", "--save-signals"]);
    let table = read(&out.join("results.csv"));
    // A rerun without --save-signals continues the same sweep: nothing to run.
    let (code, _, err) = run(&["sweep", s(&a), "-o", s(&out)]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("0 run, 8 already done"), "{err}");
    // A case file copied over another is recomputed (as the README says), not refused.
    let cases = out.join("cases");
    std::fs::copy(cases.join("case-000001.ron"), cases.join("case-000005.ron")).unwrap();
    let (code, _, err) = run(&["sweep", s(&a), "-o", s(&out)]);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("1 run, 7 already done") && err.contains("recomputed"),
        "{err}"
    );
    assert_eq!(read(&out.join("results.csv")), table);
    // A signal asked for but missing is made again.
    std::fs::remove_file(out.join("signals").join("case-000002.npy")).unwrap();
    let (code, _, err) = run(&["sweep", s(&a), "-o", s(&out), "--save-signals"]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("1 run, 7 already done"), "{err}");
    assert!(out.join("signals").join("case-000002.npy").is_file());
}
