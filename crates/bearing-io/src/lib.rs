//! The file formats of bearing-dynamics, in one crate: signals as numpy `.npy` and CSV tables
//! (read and written), atomic multi-file commits, and bounded reads of untrusted inputs. It
//! depends on no other crate of the workspace; the command line, the report, the sweeps and the
//! Python package all read and write through it.
//!
//! # Guide
//!
//! * Reading: [`read_table`] reads a `.npy` (1-D or 2-D, float or integer, either byte order,
//!   C or Fortran order; every size checked against the file before anything is allocated,
//!   [`npy`]) or a CSV table with a header line ([`csv_table`]: line length and total size
//!   bounded, a missing cell is an error with its line and column). [`read_text_bounded`] reads
//!   the small text inputs (scenario, geometry, sweep, sidecar). Inputs must be regular files:
//!   a FIFO, socket or device is refused before it is opened ([`input`]), so nothing blocks or
//!   reads without end. [`Sidecar`] reads the `OUT.meta.ron` beside a signal and checks it
//!   against the signal (sample count, channels, a plausible sample rate).
//! * Writing: [`Table`] encoded by [`npy_bytes`] / [`csv_bytes`] or streamed by
//!   [`SignalWriter`] with identical bytes ([`write`]); every output goes through [`atomic`]:
//!   temporary files beside their destinations renamed into place together ([`AtomicFiles`],
//!   [`write_atomic`]), the old set restored on failure. Only what is ours is replaced: an
//!   existing file keeps its mode, a symbolic link is followed, a character device is written in
//!   place and never renamed over, other special files are refused ([`output_target`]).
//!
//! * RON files ([`ron_text`]): [`read_ron_file`] and [`from_ron_str`] (a text that is not RON
//!   refused unquoted, parse errors with file, line, column and a sanitised message),
//!   [`to_ron`] / [`to_ron_pretty`].
//! * Speed profiles: [`read_speed_table`] reads a (time_s, speed_rpm) table from CSV or RON
//!   ([`speed_table`]), every point checked, errors naming the file, row and field.
//! * Finding data: [`data_dir`] is the one lookup of the measured data sets in `../shared/data`
//!   (`BEARING_RECORDINGS_DIR`, switched off by `BEARING_NO_SHARED`).
//!
//! Errors are typed: [`ReadError`] (naming the input and what is wrong, with [`NpyError`] and
//! [`CsvError`] inside) and [`OutputError`] (naming the output).
//!
//! # Example
//!
//! ```
//! use bearing_io::{read_table, table_bytes, write_atomic, Table};
//!
//! let dir = tempfile::tempdir()?;
//! let path = dir.path().join("signal.csv");
//! let t = Table { names: vec!["t".into(), "ax".into()], columns: vec![vec![0.0, 1e-6], vec![0.5, -1.0]] };
//! write_atomic(&path, &table_bytes(&t, &path)?)?;
//! assert_eq!(std::fs::read_to_string(&path)?, "t,ax\n0,0.5\n0.000001,-1\n");
//! assert_eq!(read_table(&path)?, t);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod atomic;
pub mod csv_table;
pub mod data_dir;
pub mod input;
pub mod npy;
pub mod ron_text;
pub mod sidecar;
pub mod speed_table;
pub mod write;

use std::path::{Path, PathBuf};

pub use atomic::{
    output_target, parent_dir, remove_all_temps, write_atomic, write_atomic_creating_dirs,
    AtomicFiles, Target, TempFile,
};
pub use csv_table::{read_csv, read_csv_with, CsvError, CsvLimits};
pub use input::{
    excerpt, open_regular, read_text_bounded, strip_bom, FileKind, InputProblem, ReadError,
    MAX_EXCERPT_CHARS, MAX_TEXT_BYTES,
};
pub use npy::{read_columns, NpyError};
pub use ron_text::{
    from_ron_str, read_ron_file, to_ron, to_ron_pretty, RonEncodeError, RonFileError, RonParseError,
};
pub use sidecar::{Sidecar, SidecarError};
pub use speed_table::{read_speed_table, SpeedTableError, MAX_SPEED_POINTS};
pub use write::{
    csv_bytes, csv_field, format_f64, npy_bytes, npy_vector_bytes, table_bytes, SignalFormat,
    SignalWriter, Table,
};

/// Reads a signal table from a `.npy` (1-D or 2-D float or integer array; columns named
/// `col0`, `col1`, …) or `.csv` file (the header names the columns), in a stream: the memory is
/// the record as f64 columns, once. The file must be a regular file.
pub fn read_table(path: &Path) -> Result<Table, ReadError> {
    let format = SignalFormat::from_path(path).map_err(|_| ReadError::UnknownFormat {
        path: path.to_path_buf(),
    })?;
    let (file, len) = open_regular(path)?;
    let reader = std::io::BufReader::with_capacity(1 << 16, file);
    match format {
        SignalFormat::Npy => {
            let columns = read_columns(reader, Some(len)).map_err(|problem| ReadError::Npy {
                path: path.to_path_buf(),
                problem,
            })?;
            let names = (0..columns.len()).map(|c| format!("col{c}")).collect();
            Ok(Table { names, columns })
        }
        SignalFormat::Csv => read_csv(reader).map_err(|problem| ReadError::Csv {
            path: path.to_path_buf(),
            problem,
        }),
    }
}

/// The metadata sidecar of a signal file: `OUT.npy` → `OUT.meta.ron`.
pub fn meta_path(signal: &Path) -> PathBuf {
    signal.with_extension("meta.ron")
}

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
    /// The output is (resolves to, or is a hard link of) one of the command's inputs
    /// ([`atomic::refuse_overwriting_inputs`]).
    #[error(
        "the output {} is the input {}: refusing to overwrite an input (choose another output \
         path)",
        .output.display(),
        .input.display()
    )]
    OverwritesInput {
        /// The output.
        output: PathBuf,
        /// The input it would overwrite.
        input: PathBuf,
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
    /// What stands at the destination could not be examined.
    #[error("cannot write {}: {source}", .path.display())]
    Inspect {
        /// The destination.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The destination is a symbolic link to nothing.
    #[error(
        "cannot write {}: it is a symbolic link to a file that does not exist (outputs follow \
         links; create the target or remove the link)",
        .path.display()
    )]
    DanglingSymlink {
        /// The link.
        path: PathBuf,
    },
    /// The destination is a special file that an output never replaces.
    #[error(
        "cannot write {}: it is {}; outputs are regular files, or written in place into a \
         character device such as /dev/null",
        .path.display(), .kind.describe()
    )]
    NotRegular {
        /// The destination.
        path: PathBuf,
        /// What it is.
        kind: FileKind,
    },
    /// A streamed output cannot go to a device.
    #[error(
        "cannot write {}: it is a character device, and this output is streamed into a file \
         renamed into place; give a regular file path",
        .path.display()
    )]
    NeedsRegularFile {
        /// The device.
        path: PathBuf,
    },
    /// A device in a set of several files.
    #[error(
        "cannot write {}: it is a character device, and this command writes it together with \
         {}; give a regular file path",
        .device.display(), .other.display()
    )]
    DeviceInSet {
        /// The device.
        device: PathBuf,
        /// Another file of the set.
        other: PathBuf,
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
