//! The [`Experiment`] trait, its output, the run [`Config`], and the registry.

use crate::claims::Claim;
use crate::error::ValidationError;
use crate::golden::GoldenData;
use crate::plot::Figure;
use crate::sim_cache::SimCache;
use crate::simulation::Simulation;
use crate::table::Table;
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

/// The data-set lookup moved to `bearing-datasets` (these paths are kept for one release).
pub use bearing_datasets::lookup::{
    lookup_data_dir, shared_data_dir, DataDir, NO_SHARED_ENV, RECORDINGS_DIR_ENV,
};

/// The measured recordings: `$BEARING_RECORDINGS_DIR`, else
/// `<workspace>/../shared/data/bearing-recordings`; absent when `BEARING_NO_SHARED` is set.
pub fn default_recordings_dir(workspace_root: &Path) -> DataDir {
    bearing_datasets::lookup::default_recordings_dir(workspace_root)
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
