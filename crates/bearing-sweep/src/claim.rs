//! Exclusive OS locks on a sweep's output directory (`flock` through `std::fs::File::lock`; the
//! kernel releases a lock when its holder dies, so a killed sweep never leaves a stale lock).
//!
//! - `OUT/.bearing-sweep.lock` is held exclusively for a moment while a process claims the
//!   directory: `OUT/sweep-claim.ron` records the definition digest of the sweep that owns it.
//! - `OUT/.bearing-lock.shard-K-of-N` is held exclusively for the whole run of shard K of N; it
//!   holds the holder's pid, host and start time, which the error of a second process quotes.
//!
//! Shards of one sweep run side by side in one directory (the cluster layout); a second process
//! of the same shard is refused, and so is a different sweep definition, whether the directory's
//! sweep is running (the error names its holder) or finished (the error names who claimed it):
//! results of two definitions never share a directory.
//!
//! ```
//! use bearing_sweep::claim::{acquire, holder_text, Claim};
//! use bearing_sweep::shard::Shard;
//! let dir = tempfile::tempdir()?;
//! let claim = Claim { sweep_digest: "ab".into(), n_cases: 4, holder: holder_text() };
//! let held = acquire(dir.path(), Shard::WHOLE, &claim)?;
//! assert!(acquire(dir.path(), Shard::WHOLE, &claim).is_err()); // the shard is running
//! drop(held);
//! let other = Claim { sweep_digest: "cd".into(), ..claim };
//! assert!(acquire(dir.path(), Shard::WHOLE, &other).is_err()); // another sweep's directory
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::fs::{File, OpenOptions};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::DirectoryError;
use crate::shard::Shard;
use bearing_io::excerpt;

type Result<T> = std::result::Result<T, DirectoryError>;

fn io_error(action: &'static str, path: &Path) -> impl FnOnce(std::io::Error) -> DirectoryError {
    let path = path.to_path_buf();
    move |source| DirectoryError::Io {
        action,
        path,
        source,
    }
}

/// Who claimed an output directory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Claim {
    /// Digest of the whole sweep definition.
    pub sweep_digest: String,
    /// Number of cases of the sweep.
    pub n_cases: usize,
    /// Who wrote the claim: `pid P on host H at T`.
    pub holder: String,
}

/// The held lock of one shard; released on drop (and by the kernel if the process dies).
#[derive(Debug)]
pub struct ShardLock {
    _file: File,
}

/// `pid P on host H, started at UNIX time T s`.
pub fn holder_text() -> String {
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .or_else(|_| std::fs::read_to_string("/etc/hostname"))
        .ok()
        .map(|h| h.trim().to_owned())
        .filter(|h| !h.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok())
        .unwrap_or_else(|| "unknown".into());
    let t = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    format!(
        "pid {} on host {}, started at UNIX time {t} s",
        std::process::id(),
        excerpt(&host)
    )
}

fn open_lock(path: &Path) -> Result<File> {
    OpenOptions::new()
        .create(true)
        .truncate(false)
        .read(true)
        .write(true)
        .open(path)
        .map_err(io_error("open the lock file", path))
}

fn read_holder(file: &mut File) -> String {
    let mut s = String::new();
    let _ = file.take(512).read_to_string(&mut s);
    let s = s.trim();
    if s.is_empty() {
        "a process that has not written its name yet".into()
    } else {
        excerpt(s)
    }
}

/// Tries to lock `path` exclusively: `Ok(Some(file))` when locked, `Ok(None)` when another
/// process holds it.
fn try_lock(path: &Path) -> Result<Option<File>> {
    let file = open_lock(path)?;
    match file.try_lock() {
        Ok(()) => Ok(Some(file)),
        Err(std::fs::TryLockError::WouldBlock) => Ok(None),
        Err(std::fs::TryLockError::Error(e)) => Err(io_error("lock", path)(e)),
    }
}

/// The lock file of shard K of N: `OUT/.bearing-lock.shard-K-of-N`.
pub fn shard_lock_path(out: &Path, shard: Shard) -> PathBuf {
    out.join(format!(
        ".bearing-lock.shard-{}-of-{}",
        shard.index, shard.count
    ))
}

/// A running holder of any shard lock in `out` other than `mine`: its text.
fn running_holder(out: &Path, mine: &Path) -> Result<Option<String>> {
    let rd = std::fs::read_dir(out).map_err(io_error("read", out))?;
    for entry in rd {
        let p = entry.map_err(io_error("read", out))?.path();
        let is_lock = p
            .file_name()
            .and_then(|n| n.to_str())
            .is_some_and(|n| n.starts_with(".bearing-lock.shard-"));
        if !is_lock || p == mine {
            continue;
        }
        if try_lock(&p)?.is_none() {
            let mut f = open_lock(&p)?;
            return Ok(Some(read_holder(&mut f)));
        }
    }
    Ok(None)
}

/// Refuses an output directory that holds files of someone else: it must not exist yet, be
/// empty (but for the `.bearing-*` lock files a sweep creates just before its claim), or carry
/// this project's claim (`sweep-claim.ron`, the marker every sweep writes first). `force`
/// accepts any directory (an older version's output without a claim needs it). Refused as
/// well: an output that is not a directory.
pub fn check_output_dir(out: &Path, force: bool) -> Result<()> {
    let meta = match std::fs::metadata(out) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(io_error("use the output directory", out)(e)),
    };
    if !meta.is_dir() {
        return Err(DirectoryError::NotADirectory {
            path: out.to_path_buf(),
        });
    }
    if force || out.join("sweep-claim.ron").is_file() {
        return Ok(());
    }
    let rd = std::fs::read_dir(out).map_err(io_error("read", out))?;
    let mut foreign = Vec::new();
    for entry in rd {
        let name = entry
            .map_err(io_error("read", out))?
            .file_name()
            .to_string_lossy()
            .into_owned();
        if !name.starts_with(".bearing-") {
            foreign.push(excerpt(&name));
        }
    }
    if foreign.is_empty() {
        return Ok(());
    }
    foreign.sort();
    Err(DirectoryError::ForeignFiles {
        dir: out.to_path_buf(),
        files: foreign,
    })
}

/// Claims `out` for the sweep `claim` and locks `shard` in it (see the module documentation).
pub fn acquire(out: &Path, shard: Shard, claim: &Claim) -> Result<ShardLock> {
    std::fs::create_dir_all(out).map_err(io_error("create", out))?;
    let dir_lock_path = out.join(".bearing-sweep.lock");
    let dir_lock = open_lock(&dir_lock_path)?;
    dir_lock.lock().map_err(io_error("lock", &dir_lock_path))?;
    let mine = shard_lock_path(out, shard);
    let claim_path = out.join("sweep-claim.ron");
    let old: Option<Claim> = if claim_path.exists() {
        let text = bearing_io::read_text_bounded(&claim_path, bearing_io::MAX_TEXT_BYTES).map_err(
            |source| DirectoryError::Claim {
                path: claim_path.clone(),
                source,
            },
        )?;
        bearing_io::from_ron_str(&text, &claim_path).ok()
    } else {
        None
    };
    let Some(mut file) = try_lock(&mine)? else {
        let mut f = open_lock(&mine)?;
        return Err(DirectoryError::ShardRunning {
            dir: out.to_path_buf(),
            shard,
            holder: read_holder(&mut f),
        });
    };
    let same = old
        .as_ref()
        .is_some_and(|o| o.sweep_digest == claim.sweep_digest);
    if !same {
        if let Some(holder) = running_holder(out, &mine)? {
            return Err(DirectoryError::OtherSweepRunning {
                dir: out.to_path_buf(),
                holder,
                theirs: old.map(|o| o.sweep_digest),
                ours: claim.sweep_digest.clone(),
            });
        }
        if let Some(o) = old {
            return Err(DirectoryError::OtherSweepClaimed {
                dir: out.to_path_buf(),
                theirs: o.sweep_digest,
                holder: o.holder,
                ours: claim.sweep_digest.clone(),
            });
        }
        let text = bearing_io::to_ron(claim)?;
        bearing_io::write_atomic(&claim_path, text.as_bytes())?;
    }
    file.set_len(0)
        .and_then(|()| writeln!(file, "{}, sweep {}", claim.holder, claim.sweep_digest))
        .and_then(|()| file.flush())
        .map_err(io_error("write", &mine))?;
    drop(dir_lock);
    tracing::debug!(lock = %mine.display(), "shard locked");
    Ok(ShardLock { _file: file })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn claim(d: &str) -> Claim {
        Claim {
            sweep_digest: d.into(),
            n_cases: 8,
            holder: holder_text(),
        }
    }

    #[test]
    fn a_second_holder_is_refused_naming_the_directory_and_the_holder() {
        let dir = tempfile::tempdir().unwrap();
        let s0 = Shard { index: 0, count: 1 };
        let held = acquire(dir.path(), s0, &claim("aaaa")).unwrap();
        // The same shard of the same sweep: refused, naming the holder (this process).
        let e = acquire(dir.path(), s0, &claim("aaaa"))
            .unwrap_err()
            .to_string();
        let pid = format!("pid {}", std::process::id());
        assert!(
            e.contains(&dir.path().display().to_string()) && e.contains(&pid),
            "{e}"
        );
        // Another shard of the same sweep may run beside it.
        let s1 = Shard { index: 1, count: 2 };
        let other = acquire(dir.path(), s1, &claim("aaaa")).unwrap();
        drop(other);
        // A different sweep is refused while one runs, naming the holder...
        let e = acquire(dir.path(), s1, &claim("bbbb"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("different sweep") && e.contains(&pid), "{e}");
        // ... and after it finished, naming who claimed the directory.
        drop(held);
        let e = acquire(dir.path(), s0, &claim("bbbb"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("different sweep definition") && e.contains("aaaa"),
            "{e}"
        );
        acquire(dir.path(), s0, &claim("aaaa")).unwrap();
    }
}
