//! The [`Experiment`] trait, its output, the run [`Config`], and the registry.

use crate::claims::Claim;
use crate::error::ValidationError;
use crate::golden::GoldenData;
use crate::plot::Figure;
use crate::sim::SimCache;
use crate::simulate::Simulation;
use crate::table::Table;
use std::ffi::OsStr;
use std::path::{Path, PathBuf};

/// Which configuration a run uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Profile {
    /// Records of model.md §6 (≥ 4 s after a 0.2 s transient): the paper reproduction.
    Full,
    /// Short records (0.5 s) for tests and goldens; sideband lines are then *not* resolved and the
    /// estimators say so.
    Quick,
}

impl Profile {
    /// `full` / `quick`.
    pub fn name(self) -> &'static str {
        match self {
            Profile::Full => "full",
            Profile::Quick => "quick",
        }
    }
}

/// Run configuration shared by all experiments.
#[derive(Debug, Clone)]
pub struct Config {
    /// Full or quick.
    pub profile: Profile,
    /// Discarded start of every simulation (s).
    pub transient_s: f64,
    /// Recorded length for spectral work (s).
    pub record_s: f64,
    /// Recorded length where only waveforms / forces / load regions are needed (s).
    pub short_record_s: f64,
    /// Directory of the full measured recordings (manifest.ron + .npy), or why it is absent.
    pub recordings_dir: DataDir,
    /// `fixtures/` of the workspace (scenarios, goldens).
    pub fixtures_dir: PathBuf,
    /// Factor applied to the outer-race mass of every simulated scenario (1.0 = the paper).
    /// Only for demonstrating that goldens catch a model change.
    pub mass_factor: f64,
    /// Shared simulation cache (scenarios used by several experiments are simulated once).
    pub cache: SimCache,
}

/// Environment variable that makes every lookup of `../shared` behave as absent (set to anything
/// but `""` or `0`). CI runs the test suite a second time with `BEARING_NO_SHARED=1` to prove that a
/// clone without `../shared` passes; it wins over `BEARING_RECORDINGS_DIR`.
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

/// The one lookup of `../shared` in this crate: the data set `<workspace>/../shared/data/<name>`,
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

impl Config {
    /// The configuration of `profile` for the workspace at `workspace_root`.
    pub fn new(profile: Profile, workspace_root: &Path) -> Self {
        let (transient_s, record_s, short_record_s) = match profile {
            Profile::Full => (0.2, 4.0, 1.0),
            Profile::Quick => (0.05, 0.5, 0.25),
        };
        Self {
            profile,
            transient_s,
            record_s,
            short_record_s,
            recordings_dir: default_recordings_dir(workspace_root),
            fixtures_dir: workspace_root.join("fixtures"),
            mass_factor: 1.0,
            cache: SimCache::default(),
        }
    }
    /// The short CWRU excerpts committed in `fixtures/recordings/` (same manifest format).
    pub fn excerpts_dir(&self) -> PathBuf {
        self.fixtures_dir.join("recordings")
    }
    /// True for the quick profile.
    pub fn quick(&self) -> bool {
        self.profile == Profile::Quick
    }
}

/// What one experiment produces.
#[derive(Debug, Clone, Default)]
pub struct ExperimentOutput {
    /// Figures (SVG + CSV each).
    pub figures: Vec<Figure>,
    /// Tables.
    pub tables: Vec<Table>,
    /// Checked claims.
    pub claims: Vec<Claim>,
    /// Data for the golden file.
    pub golden: GoldenData,
    /// Free-text notes for the report (choices made, caveats).
    pub notes: Vec<String>,
}

/// One reproducible figure group of the paper.
pub trait Experiment: Send + Sync {
    /// Identifier (file stem of its outputs and golden file), e.g. `fig08_09`.
    fn id(&self) -> &'static str;
    /// Title for the report.
    fn title(&self) -> &'static str;
    /// Which figures/tables of the paper it covers, e.g. "Figs. 8–9".
    fn paper_figures(&self) -> &'static str;
    /// What the paper shows there, in our words.
    fn paper_shows(&self) -> &'static str;
    /// Simulations the experiment will request (so the runner can run them in parallel up front).
    fn prefetch(&self, _cfg: &Config) -> Vec<Simulation> {
        Vec::new()
    }
    /// True when the output depends on the full measured recordings ([`Config::recordings_dir`]):
    /// without them its claims are not evaluated (or evaluated on less data) and its golden data
    /// cannot be compared or blessed.
    fn uses_recordings(&self) -> bool {
        false
    }
    /// Runs the experiment.
    fn run(&self, cfg: &Config) -> Result<ExperimentOutput, ValidationError>;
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
