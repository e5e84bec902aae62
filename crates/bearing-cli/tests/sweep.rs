//! End-to-end tests of `bearing sweep`: grid order, resume, shards + merge (byte for byte),
//! a killed sweep, SLURM variables, saved signals and bad sweep files.

mod common;

use common::*;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use common::read;

fn example() -> PathBuf {
    data("sweep_example.ron")
}

#[test]
fn example_sweep_runs_in_grid_order_and_resumes() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let (code, _, err) = run(&["sweep", s(&example()), "-o", s(&out), "-q"]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("8 run, 0 already done"), "{err}");
    let table = read(&out.join("results.csv"));
    let (h, rows) = read_csv(&table);
    assert_eq!(&h[..4], &["case", "f_ce_n", "xi", "theta0_deg"]);
    assert!(h.contains(&"R_L_fb".to_owned()) && h.contains(&"estimator".to_owned()));
    assert_eq!(rows.len(), 8);
    // First axis slowest, last fastest.
    let params: Vec<String> = rows.iter().map(|r| r[1..4].join(" ")).collect();
    assert_eq!(
        params,
        [
            "1 -0.1 100",
            "1 -0.1 280",
            "1 0.1 100",
            "1 0.1 280",
            "100 -0.1 100",
            "100 -0.1 280",
            "100 0.1 100",
            "100 0.1 280"
        ]
    );
    assert_eq!(list(&out.join("cases")).len(), 8);
    // A rerun skips everything and writes the identical table.
    let (code, _, err) = run(&["sweep", s(&example()), "-o", s(&out), "-q"]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("0 run, 8 already done"), "{err}");
    assert_eq!(read(&out.join("results.csv")), table);
    // The same directory with a changed definition is refused, not mixed.
    let changed = dir.path().join("changed.ron");
    let text = read(&example())
        .replace(
            "base: File(\"short_light_load.ron\")",
            &format!("base: File({:?})", s(&data("short_light_load.ron"))),
        )
        .replace("carriers: [1, 2]", "carriers: [1]");
    std::fs::write(&changed, text).unwrap();
    let (code, _, err) = run(&["sweep", s(&changed), "-o", s(&out), "-q"]);
    assert_ne!(code, 0);
    assert!(err.contains("different sweep definition"), "{err}");
    assert_eq!(
        read(&out.join("results.csv")),
        table,
        "the old table is untouched"
    );
}

#[test]
fn sweep_rms_equals_the_rms_of_the_simulated_signal() {
    // Case 6 of the example is the base scenario itself (f_ce 100 N, xi 0.1, theta0 100 deg).
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    ok(&["sweep", s(&example()), "-o", s(&out), "-q"]);
    let (h, rows) = read_csv(&read(&out.join("results.csv")));
    let col = h.iter().position(|c| c == "rms").unwrap();
    let rms_table: f64 = rows[6][col].parse().unwrap();
    let npy = dir.path().join("base.npy");
    simulate(
        &data("short_light_load.ron"),
        &npy,
        &["--channels", "ax", "-q"],
    );
    let (_, ax) = read_npy(&npy);
    let naive = (ax.iter().map(|a| a * a).sum::<f64>() / ax.len() as f64).sqrt();
    assert!(
        (rms_table - naive).abs() <= 1e-12 * naive,
        "{rms_table} vs {naive}"
    );
    // f_ce = 100 N shakes the race far more than 1 N (model.md §8, Fig. 12-13 trend).
    let rms = |i: usize| rows[i][col].parse::<f64>().unwrap();
    assert!(rms(6) > 5.0 * rms(2), "{} vs {}", rms(6), rms(2));
}

#[test]
fn three_shards_merged_equal_the_unsharded_table_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("whole");
    ok(&["sweep", s(&example()), "-o", s(&whole), "--jobs", "1", "-q"]);
    let reference = read(&whole.join("results.csv"));
    // Shards in separate directories, with a different thread count.
    let mut dirs = Vec::new();
    for k in 0..3 {
        let d = dir.path().join(format!("shard{k}"));
        ok(&[
            "sweep",
            s(&example()),
            "-o",
            s(&d),
            "--shard",
            &format!("{k}/3"),
            "--jobs",
            "2",
            "-q",
        ]);
        let t = read(&d.join(format!("results.shard-{k}-of-3.csv")));
        let ids: Vec<String> = read_csv(&t).1.iter().map(|r| r[0].clone()).collect();
        let want: Vec<String> = (0..8)
            .filter(|i| i % 3 == k)
            .map(|i| i.to_string())
            .collect();
        assert_eq!(ids, want, "shard {k}/3 runs cases i with i % 3 == {k}");
        dirs.push(d);
    }
    // A missing shard is refused, naming the missing cases.
    let (code, _, err) = run(&[
        "sweep",
        "merge",
        s(&dirs[0]),
        s(&dirs[2]),
        "-o",
        s(&dir.path().join("partial.csv")),
    ]);
    assert_ne!(code, 0);
    assert!(
        err.contains("missing") && err.contains("cases 1, 4, 7"),
        "{err}"
    );
    assert!(!dir.path().join("partial.csv").exists());
    let merged = dir.path().join("merged.csv");
    ok(&[
        "sweep",
        "merge",
        s(&dirs[0]),
        s(&dirs[1]),
        s(&dirs[2]),
        "-o",
        s(&merged),
        "-q",
    ]);
    assert_eq!(
        read(&merged),
        reference,
        "merged table differs from the unsharded one"
    );
    // Shards sharing one directory (the cluster layout), selected by SLURM array variables.
    let shared = dir.path().join("shared");
    for id in 1..=3 {
        let (code, _, err) = run_cmd(
            bearing()
                .args(["sweep", s(&example()), "-o", s(&shared), "-q"])
                .env("SLURM_ARRAY_TASK_ID", id.to_string())
                .env("SLURM_ARRAY_TASK_MIN", "1")
                .env("SLURM_ARRAY_TASK_COUNT", "3"),
        );
        assert_eq!(code, 0, "{err}");
        assert!(shared
            .join(format!("results.shard-{}-of-3.csv", id - 1))
            .exists());
    }
    ok(&["sweep", "merge", s(&shared), "-q"]);
    assert_eq!(read(&shared.join("results.csv")), reference);
}

fn slow_sweep(dir: &Path) -> PathBuf {
    // 12 cases of 0.2 s each (Inline base), one thread: about a second in all (dev profile).
    let p = dir.join("slow.ron");
    std::fs::write(
        &p,
        r#"(
    base: Inline(
        name: "slow",
        faults: [CageFriction(balls: [2, 4]), OutOfBalance(amplitude_n: 10.0)],
        transient_s: 0.002,
        duration_s: 0.2,
        output_rate_hz: 1e5,
    ),
    grid: [
        (name: "f_ce_n", path: "faults.1.amplitude_n", logspace: (start: 1.0, stop: 100.0, n: 4)),
        (name: "xi", path: "faults.0.stiffness_change", values: [0.08, 0.1, 0.15]),
    ],
    analysis: (carriers: [1]),
)
"#,
    )
    .unwrap();
    p
}

#[test]
fn a_killed_sweep_resumes_to_the_uninterrupted_result() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = slow_sweep(dir.path());
    let clean = dir.path().join("clean");
    let t0 = Instant::now();
    ok(&["sweep", s(&sweep), "-o", s(&clean), "--jobs", "1", "-q"]);
    let full_s = t0.elapsed().as_secs_f64();
    let reference = read(&clean.join("results.csv"));
    assert_eq!(read_csv(&reference).1.len(), 12);

    let killed = dir.path().join("killed");
    let mut child = bearing()
        .args(["sweep", s(&sweep), "-o", s(&killed), "--jobs", "1", "-q"])
        .spawn()
        .unwrap();
    let cases = killed.join("cases");
    let done = |d: &Path| list(d).iter().filter(|n| n.ends_with(".ron")).count();
    let deadline = Instant::now() + Duration::from_secs(60);
    while done(&cases) < 2 {
        assert!(Instant::now() < deadline, "no case finished in 60 s");
        if let Some(status) = child.try_wait().unwrap() {
            panic!("the sweep ended ({status}) before it could be killed (full run {full_s:.2} s)");
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let finished = done(&cases);
    assert!(
        finished < 12,
        "killed too late: all {finished} cases done (full run {full_s:.2} s)"
    );
    assert!(
        !killed.join("results.csv").exists(),
        "no table from a killed run"
    );
    // Every case file present is complete (atomic writes): it parses and is one of the reference rows.
    for name in list(&cases).iter().filter(|n| n.ends_with(".ron")) {
        let text = read(&cases.join(name));
        let row = text
            .split("row:\"")
            .nth(1)
            .and_then(|r| r.split('"').next())
            .unwrap();
        assert!(reference.lines().any(|l| l == row), "{name}: {row}");
    }
    let (code, _, err) = run(&["sweep", s(&sweep), "-o", s(&killed), "--jobs", "2", "-q"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains(&format!("{} already done", finished)) || err.contains("already done"),
        "{err}"
    );
    assert_eq!(read(&killed.join("results.csv")), reference);
}

#[test]
fn saved_signals_are_the_simulated_channels() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    ok(&[
        "sweep",
        s(&example()),
        "-o",
        s(&out),
        "--save-signals",
        "--shard",
        "2/4",
        "-q",
    ]);
    // Shard 2 of 4 owns cases 2 and 6.
    assert_eq!(
        list(&out.join("signals")),
        ["case-000002.npy", "case-000006.npy"]
    );
    let (shape, sig) = read_npy(&out.join("signals/case-000006.npy"));
    assert_eq!(shape, vec![2000, 3]);
    let npy = dir.path().join("base.npy");
    simulate(&data("short_light_load.ron"), &npy, &["-q"]);
    let (_, direct) = read_npy(&npy);
    assert_eq!(
        sig, direct,
        "case 6 is the base scenario: same t, ax, ay bit for bit"
    );
}

#[test]
fn bad_sweep_files_fail_before_anything_runs() {
    let dir = tempfile::tempdir().unwrap();
    let base = data("short_light_load.ron");
    let write = |name: &str, grid: &str| {
        let p = dir.path().join(name);
        std::fs::write(
            &p,
            format!(
                "(\n    base: File({:?}),\n    grid: [{grid}],\n)\n",
                s(&base)
            ),
        )
        .unwrap();
        p
    };
    let cases: Vec<(PathBuf, Vec<&str>)> = vec![
        (write("path.ron", "(name: \"m\", path: \"mass\", values: [1.0])"), vec!["no field \"mass\"", "mass_kg"]),
        (write("type.ron", "(name: \"n\", path: \"geometry.n_balls\", values: [8.5])"), vec!["integer"]),
        (write("value.ron", "(name: \"m\", path: \"mass_kg\", values: [0.5, -1.0])"), vec!["case 1", "mass_kg"]),
        (write("both.ron", "(name: \"m\", path: \"mass_kg\", values: [1.0], linspace: (start: 1.0, stop: 2.0, n: 2))"), vec!["exactly one"]),
        (write("syntax.ron", "(name: \"m\" path: \"mass_kg\", values: [1.0])"), vec!["syntax.ron", "line 3, column"]),
        (write("unknown.ron", "(name: \"m\", path: \"mass_kg\", vals: [1.0])"), vec!["vals"]),
    ];
    for (file, needles) in cases {
        let out = dir.path().join("out");
        let (code, stdout, err) = run(&["sweep", s(&file), "-o", s(&out)]);
        assert_ne!(code, 0, "{}", file.display());
        assert!(stdout.is_empty());
        for n in needles {
            assert!(
                err.contains(n),
                "{}: {n:?} missing in {err}",
                file.display()
            );
        }
        assert_eq!(
            err.lines().filter(|l| l.starts_with("error")).count(),
            1,
            "{err}"
        );
        assert!(!out.exists(), "{}: nothing written", file.display());
    }
    let (code, _, err) = run(&[
        "sweep",
        s(&example()),
        "-o",
        s(&dir.path().join("x")),
        "--shard",
        "3/3",
    ]);
    assert_ne!(code, 0);
    assert!(err.contains("0-based"), "{err}");
}

#[test]
fn the_library_table_is_the_cli_table() {
    // bearing_sweep::run (what Python's sweep() calls) and `bearing sweep` write the
    // same text.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    ok(&["sweep", s(&example()), "-o", s(&out), "-q"]);
    let def = bearing_sweep::SweepFile::load(&example()).unwrap();
    let table = bearing_sweep::run(&def, example().parent().unwrap(), Some(2)).unwrap();
    assert_eq!(table.to_csv(), read(&out.join("results.csv")));
}
