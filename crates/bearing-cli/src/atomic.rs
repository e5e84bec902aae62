//! Atomic output (owned by [`bearing_io::atomic`], shared with the report) and what only the
//! command line adds: SIGINT / SIGTERM remove the temporary files, and an output never
//! overwrites an input.
//!
//! # Signals
//!
//! [`install_signal_handlers`] starts a thread that waits for SIGINT or SIGTERM, deletes every
//! registered temporary file (see [`TempFile`]) and exits with 130 (SIGINT) or 143 (SIGTERM).

use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};

use bearing_io::atomic as shared;
pub use bearing_io::atomic::{parent_dir, remove_all_temps, write_atomic, TempFile};

/// [`bearing_io::AtomicFiles`] with the command line's error type (anyhow), so a
/// subcommand can end in `files.commit()`; see there for the commit order.
#[derive(Default)]
pub struct AtomicFiles(shared::AtomicFiles);

impl AtomicFiles {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// Stages `bytes` for `path`.
    pub fn stage(&mut self, path: &Path, bytes: &[u8]) -> Result<()> {
        Ok(self.0.stage(path, bytes)?)
    }

    /// Stages an already written (and [`TempFile::finish`]ed) temporary file for `path`.
    pub fn stage_file(&mut self, tmp: TempFile, path: &Path) {
        self.0.stage_file(tmp, path);
    }

    /// Renames every staged file into place, in staging order, or leaves the old set.
    pub fn commit(self) -> Result<()> {
        Ok(self.0.commit()?)
    }
}

/// Starts the SIGINT / SIGTERM handler thread (once per process).
pub fn install_signal_handlers() -> Result<()> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM])
        .context("cannot install the signal handlers")?;
    std::thread::Builder::new()
        .name("signals".into())
        .spawn(move || {
            if let Some(sig) = signals.forever().next() {
                let removed = remove_all_temps();
                let name = if sig == SIGINT { "SIGINT" } else { "SIGTERM" };
                eprintln!(
                    "error: interrupted by {name}; removed {removed} temporary file(s), the \
                     previous outputs are unchanged"
                );
                std::process::exit(128 + sig);
            }
        })
        .context("cannot start the signal thread")?;
    Ok(())
}

/// Refuses an output that is (resolves to, or is a hard link of) one of the inputs.
pub fn refuse_overwriting_inputs(outputs: &[PathBuf], inputs: &[PathBuf]) -> Result<()> {
    for out in outputs {
        let o = resolve(out);
        for inp in inputs {
            let same = match (&o, resolve(inp)) {
                (Some(a), Some(b)) => *a == b || same_file(out, inp),
                _ => false,
            };
            if same {
                bail!(
                    "the output {} is the input {}: refusing to overwrite an input (choose \
                     another output path)",
                    out.display(),
                    inp.display()
                );
            }
        }
    }
    Ok(())
}

/// The canonical path of `p`, or of its directory joined with its name when it does not exist.
fn resolve(p: &Path) -> Option<PathBuf> {
    if let Ok(c) = fs::canonicalize(p) {
        return Some(c);
    }
    let dir = fs::canonicalize(parent_dir(p)).ok()?;
    Some(dir.join(p.file_name()?))
}

#[cfg(unix)]
fn same_file(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (fs::metadata(a), fs::metadata(b)) {
        (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
        _ => false,
    }
}

#[cfg(not(unix))]
fn same_file(_a: &Path, _b: &Path) -> bool {
    false
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outputs_that_resolve_to_inputs_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a.csv");
        fs::write(&a, "t\n1\n").unwrap();
        let via_dot = dir.path().join(".").join("a.csv");
        assert!(refuse_overwriting_inputs(&[via_dot], std::slice::from_ref(&a)).is_err());
        let link = dir.path().join("l.csv");
        fs::hard_link(&a, &link).unwrap();
        assert!(refuse_overwriting_inputs(&[link], std::slice::from_ref(&a)).is_err());
        let other = dir.path().join("b.csv");
        refuse_overwriting_inputs(&[other], &[a]).unwrap();
    }
}
