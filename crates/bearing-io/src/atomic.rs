//! Atomic output: temporary files beside their destinations, renamed into place together.
//!
//! # What is written, and what is never replaced
//!
//! Only what is ours is replaced. Each destination is looked at first ([`output_target`]):
//! * nothing there: a new regular file (mode 0644);
//! * a regular file: replaced by a rename, keeping its permission bits (a private 0600 output
//!   stays 0600); hard links to the old file keep the old content, as with `sed -i` or rsync;
//! * a symbolic link: followed, like the shell's `>` and `cp`: the file it points to is replaced
//!   and the link stays; a dangling link is refused;
//! * a character device (`/dev/null`, a terminal): written in place, never renamed over, and only
//!   as a set's single file (a set such as `OUT.npy` + `OUT.meta.ron` would create files beside
//!   the device); streamed signals ([`crate::SignalWriter`]) need a regular file;
//! * a directory, FIFO, socket or block device: refused.
//!
//! # Commit order of a multi-file output
//!
//! [`AtomicFiles::commit`] first checks every destination (no directory in the way), then moves
//! each existing destination aside to a backup name (`.bearing-old-*`, same directory), then
//! renames the new files into place in staging order — the data first, a sidecar such as the
//! CLI's `.meta.ron` last, so the sidecar is the commit marker — and finally deletes the backups.
//! When any step fails, the new files already placed are removed and the backups are renamed
//! back: an error leaves the complete old set. Only a crash (power loss, SIGKILL) between the
//! first and the last rename can leave a mixed set.
//!
//! # Signals
//!
//! Every live [`TempFile`] is registered; [`remove_all_temps`] deletes them (the CLI's SIGINT /
//! SIGTERM handler calls it before exiting).

use std::collections::BTreeSet;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

use crate::input::FileKind;
use crate::OutputError;

static TEMPS: Mutex<BTreeSet<PathBuf>> = Mutex::new(BTreeSet::new());

fn temps() -> MutexGuard<'static, BTreeSet<PathBuf>> {
    TEMPS
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Deletes every registered temporary file; returns how many were removed.
pub fn remove_all_temps() -> usize {
    let mut set = temps();
    let mut n = 0;
    for p in set.iter() {
        if fs::remove_file(p).is_ok() {
            n += 1;
        }
    }
    set.clear();
    n
}

/// A temporary file in a destination's directory, registered for removal on a signal and deleted
/// on drop unless persisted.
pub struct TempFile {
    inner: Option<tempfile::NamedTempFile>,
    path: PathBuf,
}

impl TempFile {
    /// Creates `.bearing-tmp-*` in the directory of `dest` (which must exist), for a regular
    /// file output: `dest` after symbolic links are followed must be nothing yet or a regular
    /// file (see [`output_target`]).
    pub fn beside(dest: &Path) -> Result<TempFile, OutputError> {
        match output_target(dest)? {
            Target::File { path, .. } => Self::in_dir_of(&path),
            Target::Device { path } => Err(OutputError::NeedsRegularFile { path }),
        }
    }

    fn in_dir_of(dest: &Path) -> Result<TempFile, OutputError> {
        let dir = parent_dir(dest);
        if !dir.is_dir() {
            return Err(OutputError::NoDirectory {
                dest: dest.to_path_buf(),
                dir: dir.to_path_buf(),
            });
        }
        let mut set = temps();
        let tmp = tempfile::Builder::new()
            .prefix(".bearing-tmp-")
            .tempfile_in(dir)
            .map_err(|source| OutputError::TempFile {
                dir: dir.to_path_buf(),
                source,
            })?;
        let path = tmp.path().to_path_buf();
        set.insert(path.clone());
        Ok(TempFile {
            inner: Some(tmp),
            path,
        })
    }

    /// The open file.
    pub fn file(&self) -> &fs::File {
        self.inner.as_ref().map(|t| t.as_file()).expect("live temp")
    }

    /// Its path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Makes the content durable and readable (0644), ready to be renamed.
    pub fn finish(&self) -> std::io::Result<()> {
        set_readable(self.file())?;
        self.file().sync_all()
    }

    fn persist(mut self, dest: &Path) -> Result<(), OutputError> {
        let tmp = self.inner.take().expect("live temp");
        let r = tmp.persist(dest);
        temps().remove(&self.path);
        match r {
            Ok(_) => Ok(()),
            Err(e) => {
                let _ = fs::remove_file(&self.path);
                Err(OutputError::Persist {
                    path: dest.to_path_buf(),
                    source: e.error,
                })
            }
        }
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        if let Some(t) = self.inner.take() {
            drop(t); // deletes the file
            temps().remove(&self.path);
        }
    }
}

/// Where an output goes, once the destination has been looked at.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Target {
    /// A regular file to create or replace by a rename.
    File {
        /// The file replaced (a symbolic link's final target) or created.
        path: PathBuf,
        /// Permission bits of the file replaced (kept), `None` for a new file.
        mode: Option<u32>,
    },
    /// A character device, written in place.
    Device {
        /// The device.
        path: PathBuf,
    },
}

/// Looks at what stands at `dest` and says how an output may go there (see the module
/// documentation): symbolic links followed, devices written in place, other special files and
/// directories refused.
pub fn output_target(dest: &Path) -> Result<Target, OutputError> {
    let meta = match fs::symlink_metadata(dest) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Ok(Target::File {
                path: dest.to_path_buf(),
                mode: None,
            })
        }
        Err(source) => {
            return Err(OutputError::Inspect {
                path: dest.to_path_buf(),
                source,
            })
        }
    };
    match FileKind::of(&meta) {
        FileKind::Regular => Ok(Target::File {
            path: dest.to_path_buf(),
            mode: Some(mode_of(&meta)),
        }),
        FileKind::Symlink => match fs::canonicalize(dest) {
            Ok(real) if fs::symlink_metadata(&real).is_ok_and(|m| !m.file_type().is_symlink()) => {
                output_target(&real)
            }
            _ => Err(OutputError::DanglingSymlink {
                path: dest.to_path_buf(),
            }),
        },
        FileKind::Directory => Err(OutputError::IsDirectory {
            path: dest.to_path_buf(),
        }),
        FileKind::CharDevice => Ok(Target::Device {
            path: dest.to_path_buf(),
        }),
        kind => Err(OutputError::NotRegular {
            path: dest.to_path_buf(),
            kind,
        }),
    }
}

/// One staged output.
enum Staged {
    /// A finished temporary file and the regular file it replaces.
    File {
        tmp: TempFile,
        dest: PathBuf,
        target: PathBuf,
        mode: Option<u32>,
    },
    /// Bytes for a character device.
    Device { bytes: Vec<u8>, path: PathBuf },
}

/// A set of output files committed together (see the module documentation for the order).
/// Dropping the set without committing deletes the temporaries.
#[derive(Default)]
pub struct AtomicFiles {
    staged: Vec<Staged>,
}

impl AtomicFiles {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// Stages `bytes` for `path`.
    pub fn stage(&mut self, path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
        let (target, mode) = match output_target(path)? {
            Target::Device { path: dev } => {
                self.check_no_device_in_set(&dev, true)?;
                self.staged.push(Staged::Device {
                    bytes: bytes.to_vec(),
                    path: dev,
                });
                return Ok(());
            }
            Target::File { path: t, mode } => (t, mode),
        };
        self.check_no_device_in_set(path, false)?;
        let tmp = TempFile::in_dir_of(&target)?;
        let mut f = tmp.file();
        f.write_all(bytes)
            .and_then(|()| tmp.finish())
            .map_err(|source| OutputError::Write {
                path: path.to_path_buf(),
                source,
            })?;
        self.staged.push(Staged::File {
            tmp,
            dest: path.to_path_buf(),
            target,
            mode,
        });
        Ok(())
    }

    /// A device may only be a set's single file.
    fn check_no_device_in_set(&self, new: &Path, new_is_device: bool) -> Result<(), OutputError> {
        let device = self.staged.iter().find_map(|s| match s {
            Staged::Device { path, .. } => Some(path.clone()),
            Staged::File { .. } => None,
        });
        match device {
            Some(d) => Err(OutputError::DeviceInSet {
                device: d,
                other: new.to_path_buf(),
            }),
            None if new_is_device && !self.staged.is_empty() => Err(OutputError::DeviceInSet {
                device: new.to_path_buf(),
                other: self.staged_dest(0),
            }),
            None => Ok(()),
        }
    }

    fn staged_dest(&self, i: usize) -> PathBuf {
        match &self.staged[i] {
            Staged::File { dest, .. } => dest.clone(),
            Staged::Device { path, .. } => path.clone(),
        }
    }

    /// Stages an already written (and [`TempFile::finish`]ed) temporary file for `path`; the
    /// temporary file was made by [`TempFile::beside`]`(path)`, so `path` is a regular file
    /// output.
    pub fn stage_file(&mut self, tmp: TempFile, path: &Path) {
        let (target, mode) = match output_target(path) {
            Ok(Target::File { path: t, mode }) => (t, mode),
            _ => (path.to_path_buf(), None),
        };
        self.staged.push(Staged::File {
            tmp,
            dest: path.to_path_buf(),
            target,
            mode,
        });
    }

    /// Writes the device, then renames every staged file into place, in staging order, or
    /// leaves the old set.
    pub fn commit(self) -> Result<(), OutputError> {
        let mut files = Vec::new();
        for s in self.staged {
            match s {
                Staged::Device { bytes, path } => write_device(&path, &bytes)?,
                Staged::File {
                    tmp,
                    dest,
                    target,
                    mode,
                } => files.push((tmp, dest, target, mode)),
            }
        }
        commit_files(files)
    }
}

/// Writes `bytes` into an existing character device, in place.
fn write_device(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    let failed = |source| OutputError::Write {
        path: path.to_path_buf(),
        source,
    };
    let mut f = fs::OpenOptions::new()
        .write(true)
        .open(path)
        .map_err(failed)?;
    f.write_all(bytes).and_then(|()| f.flush()).map_err(failed)
}

type StagedFile = (TempFile, PathBuf, PathBuf, Option<u32>);

/// The rename phase of [`AtomicFiles::commit`] (see the module documentation for the order).
fn commit_files(files: Vec<StagedFile>) -> Result<(), OutputError> {
    for (_, dest, target, _) in &files {
        if target.is_dir() {
            return Err(OutputError::IsDirectory { path: dest.clone() });
        }
    }
    // Move the old files aside.
    let mut backups: Vec<(PathBuf, PathBuf)> = Vec::new();
    for (_, dest, target, _) in &files {
        if fs::symlink_metadata(target).is_ok() {
            let backup = backup_name(target);
            if let Err(source) = fs::rename(target, &backup) {
                restore(&backups, &[]);
                return Err(OutputError::MoveAside {
                    path: dest.clone(),
                    source,
                });
            }
            backups.push((backup, target.clone()));
        }
    }
    let mut placed: Vec<PathBuf> = Vec::new();
    for (tmp, _, target, mode) in files {
        let r = match mode {
            Some(m) => set_mode(tmp.path(), m).map_err(|source| OutputError::Write {
                path: target.clone(),
                source,
            }),
            None => Ok(()),
        };
        if let Err(e) = r.and_then(|()| tmp.persist(&target)) {
            restore(&backups, &placed);
            return Err(e);
        }
        placed.push(target);
    }
    for (backup, _) in &backups {
        let _ = fs::remove_file(backup);
    }
    Ok(())
}

fn backup_name(dest: &Path) -> PathBuf {
    let name = dest
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    parent_dir(dest).join(format!(".bearing-old-{}-{name}", std::process::id()))
}

/// Undoes a partial commit: removes the new files placed and puts the backups back.
fn restore(backups: &[(PathBuf, PathBuf)], placed: &[PathBuf]) {
    for p in placed {
        if !backups.iter().any(|(_, d)| d == p) {
            let _ = fs::remove_file(p);
        }
    }
    for (backup, dest) in backups {
        let _ = fs::rename(backup, dest);
    }
}

/// Writes one file atomically (temporary file + rename); its directory must exist.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    let mut files = AtomicFiles::new();
    files.stage(path, bytes)?;
    files.commit()
}

/// [`write_atomic`] after creating the missing directories of `path` (the report's layout).
pub fn write_atomic_creating_dirs(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    let dir = parent_dir(path);
    fs::create_dir_all(dir).map_err(|source| OutputError::CreateDir {
        dir: dir.to_path_buf(),
        source,
    })?;
    write_atomic(path, bytes)
}

/// Temporary files are created private (0600); new outputs get the usual 0644 (a replaced
/// file's own mode is restored at the commit).
#[cfg(unix)]
fn set_readable(f: &fs::File) -> std::io::Result<()> {
    use std::os::unix::fs::PermissionsExt;
    f.set_permissions(fs::Permissions::from_mode(0o644))
}

#[cfg(not(unix))]
fn set_readable(_f: &fs::File) -> std::io::Result<()> {
    Ok(())
}

/// The permission bits of a file.
#[cfg(unix)]
fn mode_of(meta: &fs::Metadata) -> u32 {
    use std::os::unix::fs::PermissionsExt;
    meta.permissions().mode() & 0o7777
}

#[cfg(not(unix))]
fn mode_of(_meta: &fs::Metadata) -> u32 {
    0o644
}

#[cfg(unix)]
fn set_mode(path: &Path, mode: u32) -> std::io::Result<()> {
    use std::os::unix::fs::PermissionsExt;
    fs::set_permissions(path, fs::Permissions::from_mode(mode))
}

#[cfg(not(unix))]
fn set_mode(_path: &Path, _mode: u32) -> std::io::Result<()> {
    Ok(())
}

/// Refuses an output that is (resolves to, or is a hard link of) one of the inputs.
pub fn refuse_overwriting_inputs(
    outputs: &[PathBuf],
    inputs: &[PathBuf],
) -> Result<(), OutputError> {
    for out in outputs {
        let o = resolve(out);
        for inp in inputs {
            let same = match (&o, resolve(inp)) {
                (Some(a), Some(b)) => *a == b || same_file(out, inp),
                _ => false,
            };
            if same {
                return Err(OutputError::OverwritesInput {
                    output: out.clone(),
                    input: inp.clone(),
                });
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

/// The directory of `path` (`.` for a bare file name).
pub fn parent_dir(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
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

    #[test]
    fn a_failed_commit_leaves_the_complete_old_set() {
        let dir = tempfile::tempdir().unwrap();
        let data = dir.path().join("out.npy");
        let sub = dir.path().join("sub");
        fs::create_dir(&sub).unwrap();
        let meta = sub.join("out.meta.ron");
        fs::write(&data, "old data").unwrap();
        fs::write(&meta, "old meta").unwrap();
        let mut files = AtomicFiles::new();
        files.stage(&data, b"new data").unwrap();
        files.stage(&meta, b"new meta").unwrap();
        // The sidecar cannot be renamed (its directory vanished after staging), after the data
        // was: the commit must put the old data back.
        fs::remove_dir_all(&sub).unwrap();
        assert!(files.commit().is_err());
        assert_eq!(fs::read_to_string(&data).unwrap(), "old data");
        let names: Vec<String> = fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(
            names,
            vec!["out.npy".to_owned()],
            "no temporary or backup left"
        );
        // A directory in the way fails before anything moves.
        let blocker = dir.path().join("blocker");
        let mut files = AtomicFiles::new();
        files.stage(&data, b"new data").unwrap();
        files.stage(&blocker, b"no").unwrap();
        fs::create_dir(&blocker).unwrap();
        let e = files.commit().unwrap_err().to_string();
        assert!(e.ends_with("blocker: it is a directory"), "{e}");
        assert_eq!(fs::read_to_string(&data).unwrap(), "old data");
        // And a good commit replaces both.
        fs::create_dir(&sub).unwrap();
        let mut files = AtomicFiles::new();
        files.stage(&data, b"new data").unwrap();
        files.stage(&meta, b"new meta").unwrap();
        files.commit().unwrap();
        assert_eq!(fs::read_to_string(&data).unwrap(), "new data");
        assert_eq!(fs::read_to_string(&meta).unwrap(), "new meta");
    }

    #[test]
    fn directories_are_created_only_when_asked_for() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("sub/a.txt");
        let e = write_atomic(&p, b"one").unwrap_err();
        assert!(matches!(e, OutputError::NoDirectory { .. }), "{e}");
        write_atomic_creating_dirs(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(fs::read_to_string(&p).unwrap(), "two");
        let n = fs::read_dir(p.parent().unwrap()).unwrap().count();
        assert_eq!(n, 1, "no temporary file left");
    }
}
