//! Helpers shared by the end-to-end tests: run the built `bearing` binary, locate fixtures.
#![allow(dead_code)]

pub mod npy;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The fixture directory of this crate.
pub fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests")
        .join("data")
        .join(name)
}

#[allow(unused_imports)]
pub use bearing_testkit::{excerpts_dir as excerpts, read, shared_recordings};

/// A `bearing` command with logging quiet unless asked for.
pub fn bearing() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_bearing"));
    c.env_remove("RUST_LOG")
        .env_remove("SLURM_ARRAY_TASK_ID")
        .env_remove("SLURM_ARRAY_TASK_COUNT")
        .env_remove("SLURM_ARRAY_TASK_MIN")
        .env_remove("SLURM_ARRAY_TASK_MAX")
        .env_remove("SLURM_ARRAY_TASK_STEP");
    c
}

/// Runs and returns (exit code, stdout, stderr).
pub fn run(args: &[&str]) -> (i32, String, String) {
    run_cmd(bearing().args(args))
}

/// Runs a prepared command.
pub fn run_cmd(cmd: &mut Command) -> (i32, String, String) {
    let Output {
        status,
        stdout,
        stderr,
    } = cmd.output().expect("the bearing binary runs");
    (
        status.code().unwrap_or(-1),
        String::from_utf8_lossy(&stdout).into_owned(),
        String::from_utf8_lossy(&stderr).into_owned(),
    )
}

/// Runs and asserts success; returns stdout.
pub fn ok(args: &[&str]) -> String {
    let (code, out, err) = run(args);
    assert_eq!(
        code, 0,
        "bearing {args:?} failed:\nstdout: {out}\nstderr: {err}"
    );
    out
}

/// Runs `bearing simulate SCENARIO -o OUT EXTRA...` and asserts success; returns stdout.
pub fn simulate(scenario: &Path, out: &Path, extra: &[&str]) -> String {
    ok(&[&["simulate", s(scenario), "-o", s(out)], extra].concat())
}

/// Path as &str.
pub fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// Reads a 2-D (or 1-D) float64 .npy into (shape, data in C order).
pub fn read_npy(path: &Path) -> (Vec<u64>, Vec<f64>) {
    let bytes = std::fs::read(path).expect("npy exists");
    let npy = npyz::NpyFile::new(&bytes[..]).expect("valid npy");
    let shape = npy.shape().to_vec();
    let data = npy.into_vec::<f64>().expect("float64");
    (shape, data)
}

/// Parses a CSV with a header into (header, rows of fields).
pub fn read_csv(text: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap_or("")
        .split(',')
        .map(str::to_owned)
        .collect();
    let rows = lines.map(split_csv_line).collect();
    (header, rows)
}

/// Splits one CSV line (handles double-quoted fields).
pub fn split_csv_line(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', false) => quoted = true,
            ('"', true) if chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            ('"', true) => quoted = false,
            (',', false) => out.push(std::mem::take(&mut cur)),
            (c, _) => cur.push(c),
        }
    }
    out.push(cur);
    out
}

/// Files in a directory (names), sorted.
pub fn list(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = match std::fs::read_dir(dir) {
        Ok(rd) => rd
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect(),
        Err(_) => Vec::new(),
    };
    v.sort();
    v
}

/// Makes a FIFO at `path` (`mkfifo`); false, with a note, where that is not possible.
pub fn make_fifo(path: &Path) -> bool {
    let ok = Command::new("mkfifo")
        .arg(path)
        .status()
        .is_ok_and(|s| s.success());
    if !ok {
        eprintln!("mkfifo {} failed: the FIFO case is skipped", path.display());
    }
    ok
}

/// Makes a private character device `major:minor` at `path` (`mknod`, needs root; 1:3 behaves
/// as /dev/null, 1:5 as /dev/zero, 1:7 as /dev/full) — never the machine's own /dev nodes.
/// False, with a note, where that is not permitted.
pub fn make_char_device(path: &Path, major: u32, minor: u32) -> bool {
    let ok = Command::new("mknod")
        .arg(path)
        .args(["c", &major.to_string(), &minor.to_string()])
        .status()
        .is_ok_and(|s| s.success());
    if !ok {
        eprintln!(
            "mknod {} c {major} {minor} is not permitted here: the device case is skipped",
            path.display()
        );
        return false;
    }
    // A file system mounted `nodev` makes the node but refuses to open it.
    if let Err(e) = std::fs::OpenOptions::new().read(true).open(path) {
        eprintln!(
            "{} cannot be opened ({e}; a nodev mount?): the device case is skipped",
            path.display()
        );
        let _ = std::fs::remove_file(path);
        return false;
    }
    true
}

/// Whether `path` is (still) a character device.
pub fn is_char_device(path: &Path) -> bool {
    use std::os::unix::fs::FileTypeExt;
    std::fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_char_device())
}

/// Asserts a clean failure of `bearing args`: exit code 1 (not a panic's 101 or an abort's
/// signal), nothing on stdout, exactly one `error:` line, every needle in stderr and none of
/// `absent`, and at most `max_len` bytes of message. Returns stderr.
pub fn refused_with(args: &[&str], needles: &[&str], absent: &[&str], max_len: usize) -> String {
    let (code, out, err) = run(args);
    assert_eq!(code, 1, "bearing {args:?}: exit {code}\n{out}\n{err}");
    assert!(out.is_empty(), "{out}");
    let errors: Vec<&str> = err.lines().filter(|l| l.starts_with("error")).collect();
    assert_eq!(errors.len(), 1, "{err}");
    assert!(err.len() < max_len, "{} bytes of error: {err}", err.len());
    for n in needles {
        assert!(err.contains(n), "bearing {args:?}: {n:?} missing in\n{err}");
    }
    for n in absent {
        assert!(
            !err.contains(n),
            "bearing {args:?}: {n:?} present in\n{err}"
        );
    }
    err
}

/// Writes `body` to `dir/name` and returns the path.
pub fn write_file(dir: &Path, name: &str, body: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, body).unwrap();
    p
}
