//! The project's one place for file output, used by the command line (`bearing-cli`) and the
//! report (`runner`, [`crate::report`], `cargo xtask`):
//!
//! * [`atomic`] — temporary files beside their destinations, renamed into place together
//!   ([`AtomicFiles`], [`write_atomic`]); a failed run leaves the old outputs intact. Every live
//!   temporary file is registered, so a signal handler (the CLI's) can remove them all
//!   ([`remove_all_temps`]).
//! * [`signal`] — signals as numpy `.npy` (float64, C order) or CSV tables ([`Table`],
//!   [`npy_bytes`], [`csv_bytes`], the streaming [`SignalWriter`]) and CSV fields
//!   ([`csv_field`], [`format_f64`]).
//!
//! Errors are [`OutputError`]s that name the file and what went wrong.
//!
//! # Example
//!
//! ```
//! use bearing_validation::io::{table_bytes, write_atomic, Table};
//!
//! let dir = tempfile::tempdir()?;
//! let path = dir.path().join("signal.csv");
//! let t = Table { names: vec!["t".into(), "ax".into()], columns: vec![vec![0.0, 1e-6], vec![0.5, -1.0]] };
//! write_atomic(&path, &table_bytes(&t, &path)?)?;
//! assert_eq!(std::fs::read_to_string(&path)?, "t,ax\n0,0.5\n0.000001,-1\n");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod atomic;
pub mod signal;

use std::path::PathBuf;

pub use atomic::{
    parent_dir, remove_all_temps, write_atomic, write_atomic_creating_dirs, AtomicFiles, TempFile,
};
pub use signal::{
    csv_bytes, csv_field, format_f64, npy_bytes, table_bytes, SignalFormat, SignalWriter, Table,
};

/// What can go wrong while writing an output.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The destination's directory does not exist (outputs never create directories the user did
    /// not ask for; see [`write_atomic_creating_dirs`] for the report's).
    #[error("cannot write {}: directory {} does not exist", .dest.display(), .dir.display())]
    NoDirectory {
        /// The destination.
        dest: PathBuf,
        /// Its missing directory.
        dir: PathBuf,
    },
    /// A directory could not be created.
    #[error("cannot create the directory {}", .dir.display())]
    CreateDir {
        /// The directory.
        dir: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// No temporary file could be created in the destination's directory.
    #[error("cannot create a temporary file in {}", .dir.display())]
    TempFile {
        /// The directory.
        dir: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// Writing the content failed.
    #[error("cannot write {}", .path.display())]
    Write {
        /// The destination.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A directory stands where the file should go.
    #[error("cannot write {}: it is a directory", .path.display())]
    IsDirectory {
        /// The destination.
        path: PathBuf,
    },
    /// The old destination could not be moved aside before the commit.
    #[error("cannot move the old {} aside", .path.display())]
    MoveAside {
        /// The destination.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The new file could not be renamed into place.
    #[error("cannot move the output into {}", .path.display())]
    Persist {
        /// The destination.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A signal file name without a known extension.
    #[error("{}: unknown file type (expected a .npy or .csv extension)", .path.display())]
    UnknownFormat {
        /// The file name.
        path: PathBuf,
    },
    /// A streamed signal did not have the length announced in its header.
    #[error("{produced} samples were produced, the plan announced {announced}")]
    RowCount {
        /// Rows pushed.
        produced: u64,
        /// Rows announced.
        announced: u64,
    },
    /// Encoding or writing a signal stream failed.
    #[error(transparent)]
    Stream(#[from] std::io::Error),
}
