//! The [`Experiment`] trait, its output, the run [`Config`], and the registry.

use crate::claims::Claim;
use crate::error::ValidationError;
use crate::golden::GoldenData;
use crate::plot::Figure;
use crate::sim::SimCache;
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
    /// Directory of the measured recordings (manifest.ron + .npy).
    pub recordings_dir: PathBuf,
    /// `fixtures/` of the workspace (scenarios, goldens).
    pub fixtures_dir: PathBuf,
    /// Factor applied to the outer-race mass of every simulated scenario (1.0 = the paper).
    /// Only for demonstrating that goldens catch a model change.
    pub mass_factor: f64,
    /// Shared simulation cache (scenarios used by several experiments are simulated once).
    pub cache: SimCache,
}

/// Default location of the measured recordings: `$BEARING_RECORDINGS_DIR`, else
/// `<workspace>/../shared/data/bearing-recordings`.
pub fn default_recordings_dir(workspace_root: &Path) -> PathBuf {
    match std::env::var_os("BEARING_RECORDINGS_DIR") {
        Some(p) if !p.is_empty() => PathBuf::from(p),
        _ => workspace_root.join("../shared/data/bearing-recordings"),
    }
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
    fn prefetch(&self, _cfg: &Config) -> Vec<crate::sim::SimRequest> {
        Vec::new()
    }
    /// Runs the experiment.
    fn run(&self, cfg: &Config) -> Result<ExperimentOutput, ValidationError>;
}

/// All experiments, in report order.
pub fn registry() -> Vec<Box<dyn Experiment>> {
    crate::experiments::all()
}

/// Ids of all experiments, in report order.
pub fn experiment_ids() -> Vec<&'static str> {
    registry().iter().map(|e| e.id()).collect()
}

/// The experiments selected by `only` (all when empty); unknown ids are an error.
pub fn select(only: &[String]) -> Result<Vec<Box<dyn Experiment>>, ValidationError> {
    let all = registry();
    if only.is_empty() {
        return Ok(all);
    }
    let known = experiment_ids().join(", ");
    for id in only {
        if !all.iter().any(|e| e.id() == id) {
            return Err(ValidationError::UnknownExperiment(id.clone(), known));
        }
    }
    Ok(all
        .into_iter()
        .filter(|e| only.iter().any(|o| o == e.id()))
        .collect())
}
