//! Where the measured data sets are: the one lookup of `../shared/data/` for the library, the
//! report and the tests (a data set is a directory with a `manifest.ron`; see the
//! `bearing-datasets` crate for its content).

use std::ffi::OsStr;
use std::path::{Path, PathBuf};

/// Environment variable that switches every lookup of `../shared` off (set to anything but ""
/// or "0").
pub const NO_SHARED_ENV: &str = "BEARING_NO_SHARED";

/// Environment variable that points the recordings lookup at another directory.
pub const RECORDINGS_DIR_ENV: &str = "BEARING_RECORDINGS_DIR";

/// Where a measured data set (a directory with `manifest.ron`) was found, or why it was not.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum DataDir {
    /// The directory exists and holds `manifest.ron`.
    Found(PathBuf),
    /// Not available; the text says why and where it was looked for.
    Absent(String),
}

impl DataDir {
    /// The directory, when found.
    pub fn path(&self) -> Option<&Path> {
        match self {
            DataDir::Found(p) => Some(p),
            DataDir::Absent(_) => None,
        }
    }
    /// The directory, or the reason it is absent.
    pub fn found(&self) -> Result<&Path, &str> {
        match self {
            DataDir::Found(p) => Ok(p),
            DataDir::Absent(r) => Err(r),
        }
    }
}

/// The lookup of a data set of `../shared/data/` as a pure function of its inputs: `no_shared` is
/// the value of [`NO_SHARED_ENV`], `override_dir` that of the data set's own variable, `default`
/// the directory under `../shared`.
pub fn lookup_data_dir(
    no_shared: Option<&OsStr>,
    override_var: &str,
    override_dir: Option<&OsStr>,
    default: &Path,
) -> DataDir {
    if no_shared.is_some_and(|v| !v.is_empty() && v != "0") {
        return DataDir::Absent(format!(
            "{NO_SHARED_ENV} is set: measured data outside the repository is switched off"
        ));
    }
    let dir = match override_dir {
        Some(p) if !p.is_empty() => PathBuf::from(p),
        _ => default.to_path_buf(),
    };
    if dir.join("manifest.ron").is_file() {
        DataDir::Found(dir)
    } else {
        DataDir::Absent(format!(
            "no manifest.ron in {} (set {override_var})",
            dir.display()
        ))
    }
}

/// The one lookup of `../shared` of the project: the data set `<workspace>/../shared/data/<name>`,
/// or `$<override_var>`; absent when [`NO_SHARED_ENV`] is set.
pub fn shared_data_dir(workspace_root: &Path, name: &str, override_var: &str) -> DataDir {
    lookup_data_dir(
        std::env::var_os(NO_SHARED_ENV).as_deref(),
        override_var,
        std::env::var_os(override_var).as_deref(),
        &workspace_root.join("../shared/data").join(name),
    )
}

/// The measured recordings: `$BEARING_RECORDINGS_DIR`, else
/// `<workspace>/../shared/data/bearing-recordings`; absent when `BEARING_NO_SHARED` is set.
pub fn default_recordings_dir(workspace_root: &Path) -> DataDir {
    shared_data_dir(workspace_root, "bearing-recordings", RECORDINGS_DIR_ENV)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_shared_makes_the_data_absent_whatever_the_override() {
        let fixtures = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/recordings");
        let var = RECORDINGS_DIR_ENV;
        let over = Some(fixtures.as_os_str());
        let nowhere = Path::new("/nonexistent/bearing-recordings");
        // The override is used when BEARING_NO_SHARED is unset, empty or 0.
        for off in [None, Some(OsStr::new("")), Some(OsStr::new("0"))] {
            assert_eq!(
                lookup_data_dir(off, var, over, nowhere),
                DataDir::Found(fixtures.clone())
            );
        }
        // Any other value switches it off, override or not.
        let on = Some(OsStr::new("1"));
        let absent = lookup_data_dir(on, var, over, &fixtures);
        assert!(
            matches!(&absent, DataDir::Absent(r) if r.contains(NO_SHARED_ENV)),
            "{absent:?}"
        );
        assert_eq!(absent.path(), None);
        // A directory without manifest.ron is absent, and the reason names it and the variable.
        let missing = lookup_data_dir(None, var, None, nowhere);
        let reason = missing.found().unwrap_err();
        assert!(
            reason.contains("/nonexistent/bearing-recordings") && reason.contains(var),
            "{reason}"
        );
    }
}
