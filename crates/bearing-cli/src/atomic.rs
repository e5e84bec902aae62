//! Atomic output: temporary files beside their destinations, renamed into place together, and
//! removed on SIGINT / SIGTERM.
//!
//! # Commit order of a multi-file output
//!
//! [`AtomicFiles::commit`] first checks every destination (no directory in the way), then moves
//! each existing destination aside to a backup name (`.bearing-old-*`, same directory), then
//! renames the new files into place in staging order — the data first, the `.meta.ron` sidecar
//! last, so the sidecar is the commit marker — and finally deletes the backups. When any step
//! fails, the new files already placed are removed and the backups are renamed back: an error
//! leaves the complete old set. Only a crash (power loss, SIGKILL) between the first and the last
//! rename can leave a mixed set; the sidecar of `bearing simulate` records the data's length
//! (`data_bytes`) so such a set is detectable, and the backup files show what was replaced.
//!
//! # Signals
//!
//! [`install_signal_handlers`] starts a thread that waits for SIGINT or SIGTERM, deletes every
//! registered temporary file (see [`TempFile`]) and exits with 130 (SIGINT) or 143 (SIGTERM).

use std::collections::BTreeSet;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

use anyhow::{bail, Context, Result};

static TEMPS: Mutex<BTreeSet<PathBuf>> = Mutex::new(BTreeSet::new());

fn temps() -> MutexGuard<'static, BTreeSet<PathBuf>> {
    TEMPS
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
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
    /// Creates `.bearing-tmp-*` in the directory of `dest` (which must exist).
    pub fn beside(dest: &Path) -> Result<TempFile> {
        let dir = parent_dir(dest);
        if !dir.is_dir() {
            bail!(
                "cannot write {}: directory {} does not exist",
                dest.display(),
                dir.display()
            );
        }
        let mut set = temps();
        let tmp = tempfile::Builder::new()
            .prefix(".bearing-tmp-")
            .tempfile_in(dir)
            .with_context(|| format!("cannot create a temporary file in {}", dir.display()))?;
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

    fn persist(mut self, dest: &Path) -> Result<()> {
        let tmp = self.inner.take().expect("live temp");
        let r = tmp.persist(dest);
        temps().remove(&self.path);
        match r {
            Ok(_) => Ok(()),
            Err(e) => {
                let _ = fs::remove_file(&self.path);
                Err(e.error)
                    .with_context(|| format!("cannot move the output into {}", dest.display()))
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

/// A set of output files committed together (see the module documentation for the order).
/// Dropping the set without committing deletes the temporaries.
#[derive(Default)]
pub struct AtomicFiles {
    staged: Vec<(TempFile, PathBuf)>,
}

impl AtomicFiles {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// Stages `bytes` for `path`.
    pub fn stage(&mut self, path: &Path, bytes: &[u8]) -> Result<()> {
        let tmp = TempFile::beside(path)?;
        let mut f = tmp.file();
        f.write_all(bytes)
            .and_then(|()| tmp.finish())
            .with_context(|| format!("cannot write {}", path.display()))?;
        self.staged.push((tmp, path.to_path_buf()));
        Ok(())
    }

    /// Stages an already written (and [`TempFile::finish`]ed) temporary file for `path`.
    pub fn stage_file(&mut self, tmp: TempFile, path: &Path) {
        self.staged.push((tmp, path.to_path_buf()));
    }

    /// Renames every staged file into place, in staging order, or leaves the old set.
    pub fn commit(self) -> Result<()> {
        for (_, dest) in &self.staged {
            if dest.is_dir() {
                bail!("cannot write {}: it is a directory", dest.display());
            }
        }
        // Move the old files aside.
        let mut backups: Vec<(PathBuf, PathBuf)> = Vec::new();
        for (_, dest) in &self.staged {
            if fs::symlink_metadata(dest).is_ok() {
                let backup = backup_name(dest);
                if let Err(e) = fs::rename(dest, &backup) {
                    restore(&backups, &[]);
                    return Err(e)
                        .with_context(|| format!("cannot move the old {} aside", dest.display()));
                }
                backups.push((backup, dest.clone()));
            }
        }
        let mut placed: Vec<PathBuf> = Vec::new();
        for (tmp, dest) in self.staged {
            if let Err(e) = tmp.persist(&dest) {
                restore(&backups, &placed);
                return Err(e);
            }
            placed.push(dest);
        }
        for (backup, _) in &backups {
            let _ = fs::remove_file(backup);
        }
        Ok(())
    }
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

/// Writes one file atomically (temporary file + rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut files = AtomicFiles::new();
    files.stage(path, bytes)?;
    files.commit()
}

/// Temporary files are created private (0600); outputs get the usual 0644.
#[cfg(unix)]
fn set_readable(f: &fs::File) -> std::io::Result<()> {
    use std::os::unix::fs::PermissionsExt;
    f.set_permissions(fs::Permissions::from_mode(0o644))
}

#[cfg(not(unix))]
fn set_readable(_f: &fs::File) -> std::io::Result<()> {
    Ok(())
}

/// The directory of `path` (`.` for a bare file name).
pub fn parent_dir(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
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
        assert!(files.commit().is_err());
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
