//! Atomic output (owned by [`bearing_io::atomic`], shared with the report) and what only the
//! command line adds: SIGINT / SIGTERM remove the temporary files, and an output never
//! overwrites an input.
//!
//! # Signals
//!
//! [`install_signal_handlers`] starts a thread that waits for SIGINT or SIGTERM, deletes every
//! registered temporary file (see [`TempFile`]) and exits with 130 (SIGINT) or 143 (SIGTERM).

use std::path::Path;

use anyhow::{Context, Result};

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

pub use bearing_io::atomic::refuse_overwriting_inputs;
