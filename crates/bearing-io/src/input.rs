//! Bounded reading of untrusted inputs: only regular files are read (a FIFO, socket or device
//! cannot be bounded and a FIFO without a writer would block forever), text inputs have a size
//! limit, and every error names the file.
//!
//! The type of an input is checked before it is opened (symlinks followed), so opening a FIFO
//! never blocks, and again on the open file, so a file swapped between the two checks is caught.

use std::fs;
use std::io::Read;
use std::path::{Path, PathBuf};

/// Largest text input read by default (scenario, geometry, sweep, sidecar and case files), bytes.
pub const MAX_TEXT_BYTES: u64 = 16 << 20;

/// Longest excerpt of an input that an error message quotes, characters.
pub const MAX_EXCERPT_CHARS: usize = 40;

/// What kind of file system object a path is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileKind {
    /// A regular file.
    Regular,
    /// A directory.
    Directory,
    /// A named pipe (FIFO).
    Fifo,
    /// A Unix domain socket.
    Socket,
    /// A character device (`/dev/null`, a terminal).
    CharDevice,
    /// A block device (a disk).
    BlockDevice,
    /// A symbolic link (only from `symlink_metadata`).
    Symlink,
    /// Anything else.
    Other,
}

impl FileKind {
    /// The kind of the object `meta` describes.
    pub fn of(meta: &fs::Metadata) -> FileKind {
        let t = meta.file_type();
        if t.is_file() {
            return FileKind::Regular;
        }
        if t.is_dir() {
            return FileKind::Directory;
        }
        if t.is_symlink() {
            return FileKind::Symlink;
        }
        Self::special(&t)
    }

    #[cfg(unix)]
    fn special(t: &fs::FileType) -> FileKind {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            FileKind::Fifo
        } else if t.is_socket() {
            FileKind::Socket
        } else if t.is_char_device() {
            FileKind::CharDevice
        } else if t.is_block_device() {
            FileKind::BlockDevice
        } else {
            FileKind::Other
        }
    }

    #[cfg(not(unix))]
    fn special(_t: &fs::FileType) -> FileKind {
        FileKind::Other
    }

    /// The kind in words, with its article ("a FIFO").
    pub fn describe(self) -> &'static str {
        match self {
            FileKind::Regular => "a regular file",
            FileKind::Directory => "a directory",
            FileKind::Fifo => "a FIFO (named pipe)",
            FileKind::Socket => "a socket",
            FileKind::CharDevice => "a character device",
            FileKind::BlockDevice => "a block device",
            FileKind::Symlink => "a symbolic link",
            FileKind::Other => "a special file",
        }
    }
}

/// Why an input could not be read (the path is in [`ReadError::Input`]).
#[derive(Debug, thiserror::Error)]
pub enum InputProblem {
    /// The file could not be opened or examined.
    #[error("{0}")]
    Open(std::io::Error),
    /// The input is not a regular file.
    #[error(
        "it is {}, not a regular file (inputs are read from regular files only, whose size \
         bounds the work; copy the data to a file first)",
        .0.describe()
    )]
    NotRegular(FileKind),
    /// The input is larger than the limit for its kind.
    #[error("larger than {limit} bytes ({what})")]
    TooLarge {
        /// The limit, bytes.
        limit: u64,
        /// Which inputs the limit is for and what to do.
        what: &'static str,
    },
    /// A text input is not UTF-8.
    #[error("not UTF-8 text (invalid byte at offset {offset})")]
    NotUtf8 {
        /// Offset of the first invalid byte.
        offset: usize,
    },
    /// Reading failed after the file was opened.
    #[error("{0}")]
    Read(std::io::Error),
}

/// What can go wrong while reading an input.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// The input cannot be opened or read, or is not what an input may be.
    #[error("cannot read {}: {problem}", .path.display())]
    Input {
        /// The input.
        path: PathBuf,
        /// What is wrong.
        problem: InputProblem,
    },
    /// A signal file name without a known extension.
    #[error("{}: unknown file type (expected a .npy or .csv extension)", .path.display())]
    UnknownFormat {
        /// The file name.
        path: PathBuf,
    },
    /// A `.npy` file that cannot be read.
    #[error("{}: not a valid .npy file: {problem}", .path.display())]
    Npy {
        /// The input.
        path: PathBuf,
        /// What is wrong.
        problem: crate::npy::NpyError,
    },
    /// A CSV file that cannot be read.
    #[error("{}: not a valid CSV table: {problem}", .path.display())]
    Csv {
        /// The input.
        path: PathBuf,
        /// What is wrong.
        problem: crate::csv_table::CsvError,
    },
}

impl ReadError {
    /// What is wrong, without the input's path (for a caller whose message names the input
    /// itself: `cannot read the sweep file PATH: WHAT`).
    pub fn without_path(&self) -> String {
        match self {
            ReadError::Input { problem, .. } => problem.to_string(),
            other => other.to_string(),
        }
    }
}

/// Opens `path` for reading after checking that it is a regular file (symlinks followed);
/// returns the file and its length in bytes.
pub fn open_regular(path: &Path) -> Result<(fs::File, u64), ReadError> {
    let fail = |problem| ReadError::Input {
        path: path.to_path_buf(),
        problem,
    };
    let open_err = |e| fail(InputProblem::Open(e));
    check_regular(&fs::metadata(path).map_err(open_err)?).map_err(fail)?;
    let file = fs::File::open(path).map_err(open_err)?;
    let meta = file.metadata().map_err(open_err)?;
    check_regular(&meta).map_err(fail)?;
    Ok((file, meta.len()))
}

fn check_regular(meta: &fs::Metadata) -> Result<(), InputProblem> {
    match FileKind::of(meta) {
        FileKind::Regular => Ok(()),
        kind => Err(InputProblem::NotRegular(kind)),
    }
}

/// Reads a UTF-8 text file of at most `limit` bytes (a leading byte-order mark is kept; see
/// [`strip_bom`]). Refuses non-regular files before opening them.
pub fn read_text_bounded(path: &Path, limit: u64) -> Result<String, ReadError> {
    let fail = |problem| ReadError::Input {
        path: path.to_path_buf(),
        problem,
    };
    let too_large = InputProblem::TooLarge {
        limit,
        what: "not a scenario, geometry, sweep or sidecar file",
    };
    let (file, len) = open_regular(path)?;
    if len > limit {
        return Err(fail(too_large));
    }
    let mut bytes = Vec::new();
    file.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| fail(InputProblem::Read(e)))?;
    if bytes.len() as u64 > limit {
        return Err(fail(too_large));
    }
    String::from_utf8(bytes).map_err(|e| {
        fail(InputProblem::NotUtf8 {
            offset: e.utf8_error().valid_up_to(),
        })
    })
}

/// The text without a leading UTF-8 byte-order mark (editors on Windows write one).
pub fn strip_bom(text: &str) -> &str {
    text.strip_prefix('\u{feff}').unwrap_or(text)
}

/// A short, escaped excerpt of an input for an error message (at most [`MAX_EXCERPT_CHARS`]
/// characters, then `...`), so that a message never echoes a long or hostile input: control
/// characters, `"` and `\` escaped as in Rust, `'` kept.
pub fn excerpt(s: &str) -> String {
    let mut out = String::new();
    for c in s.chars().take(MAX_EXCERPT_CHARS) {
        if c == '\'' {
            out.push(c);
        } else {
            out.extend(c.escape_debug());
        }
    }
    if s.chars().count() > MAX_EXCERPT_CHARS {
        out.push_str("...");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_read_up_to_the_limit_and_not_beyond() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("a.ron");
        fs::write(&p, "\u{feff}(x: 1)").unwrap();
        let t = read_text_bounded(&p, 9).unwrap();
        assert_eq!(strip_bom(&t), "(x: 1)");
        let e = read_text_bounded(&p, 8).unwrap_err();
        assert!(
            matches!(
                e,
                ReadError::Input {
                    problem: InputProblem::TooLarge { limit: 8, .. },
                    ..
                }
            ),
            "{e}"
        );
        fs::write(&p, b"ok\xff").unwrap();
        let e = read_text_bounded(&p, 100).unwrap_err();
        assert!(
            matches!(
                e,
                ReadError::Input {
                    problem: InputProblem::NotUtf8 { offset: 2 },
                    ..
                }
            ),
            "{e}"
        );
        let e = read_text_bounded(d.path(), 100).unwrap_err();
        assert!(
            matches!(
                e,
                ReadError::Input {
                    problem: InputProblem::NotRegular(FileKind::Directory),
                    ..
                }
            ),
            "{e}"
        );
    }

    #[test]
    fn excerpts_are_short_and_escaped() {
        assert_eq!(excerpt("a\nb"), "a\\nb");
        let long = "9".repeat(300);
        assert_eq!(excerpt(&long), format!("{}...", "9".repeat(40)));
    }
}
