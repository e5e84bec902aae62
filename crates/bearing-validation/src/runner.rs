//! Runs experiments (in parallel with rayon) and writes their outputs.
//!
//! Output layout under the output directory:
//!
//! * `report.md`, `report.html` (self-contained, SVG inline), `claims.csv`
//! * `<experiment>/<figure>.svg` and `<figure>.csv` (the data behind the figure)
//! * `<experiment>/<table>.md` and `<table>.csv`
//! * `golden-run/<experiment>.ron`: this run's golden data (what `bless` would write)
//!
//! Determinism: every experiment is a pure function of the [`Config`]; results are collected in
//! registry order, so the output does not depend on the number of threads.

use crate::error::ValidationError;
use crate::experiment::{Config, Experiment, ExperimentOutput};
use crate::golden::{self, GoldenFile};
use crate::io::write_atomic_creating_dirs;
use crate::simulation::Simulation;
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// One experiment's run.
#[derive(Debug)]
pub struct ExperimentRun {
    /// Experiment id.
    pub id: &'static str,
    /// Title.
    pub title: &'static str,
    /// Figures of the paper it covers.
    pub paper_figures: &'static str,
    /// What the paper shows.
    pub paper_shows: &'static str,
    /// Output, or why the experiment failed.
    pub result: Result<ExperimentOutput, crate::ValidationError>,
    /// Wall time (s).
    pub wall_s: f64,
    /// Why the measured data this experiment needs is absent (`None`: present or not needed).
    /// Such an experiment is neither compared with nor blessed into its golden file.
    pub missing_data: Option<String>,
}

/// A whole run.
#[derive(Debug)]
pub struct RunSummary {
    /// Configuration profile name.
    pub profile: &'static str,
    /// The runs, in registry order.
    pub runs: Vec<ExperimentRun>,
    /// Wall time of the run (s).
    pub wall_s: f64,
    /// Number of distinct simulations.
    pub n_simulations: usize,
}

/// Progress events reported while running.
#[derive(Debug, Clone)]
pub enum Progress {
    /// A prefetched simulation finished.
    Simulation(String),
    /// An experiment finished.
    Experiment(&'static str),
}

/// Distinct simulations the experiments will prefetch, longest first (ties in key order). A
/// simulation without a key is left out here; the experiment that needs it reports the error.
pub fn planned_simulations(cfg: &Config, exps: &[Box<dyn Experiment>]) -> Vec<Simulation> {
    let mut seen = BTreeMap::new();
    for e in exps {
        for s in e.prefetch(cfg) {
            if let Ok(key) = s.key() {
                seen.entry(key).or_insert(s);
            }
        }
    }
    let mut v: Vec<Simulation> = seen.into_values().collect();
    // Longest first for load balance; the sort is stable, so ties keep the key order.
    v.sort_by(|a, b| b.simulated_s().total_cmp(&a.simulated_s()));
    v
}

/// Runs `exps` under `cfg`; `progress` is called from worker threads.
pub fn run(
    cfg: &Config,
    exps: &[Box<dyn Experiment>],
    progress: &(dyn Fn(Progress) + Sync),
) -> RunSummary {
    let t0 = Instant::now();
    let sims = planned_simulations(cfg, exps);
    sims.par_iter().with_max_len(1).for_each(|r| {
        if let Err(e) = cfg.cache.get(r) {
            tracing::warn!("simulation {} failed: {e}", r.label());
        }
        progress(Progress::Simulation(r.label().to_string()));
    });
    let runs: Vec<ExperimentRun> = exps
        .par_iter()
        .with_max_len(1)
        .map(|e| {
            let t = Instant::now();
            let result = e.run(cfg);
            if let Err(m) = &result {
                tracing::error!("experiment {} failed: {m}", e.id());
            }
            progress(Progress::Experiment(e.id()));
            ExperimentRun {
                id: e.id(),
                title: e.title(),
                paper_figures: e.paper_figures(),
                paper_shows: e.paper_shows(),
                result,
                wall_s: t.elapsed().as_secs_f64(),
                missing_data: if e.uses_recordings() {
                    cfg.recordings_dir.found().err().map(str::to_string)
                } else {
                    None
                },
            }
        })
        .collect();
    RunSummary {
        profile: cfg.profile.name(),
        runs,
        wall_s: t0.elapsed().as_secs_f64(),
        n_simulations: cfg.cache.len(),
    }
}

/// Result of comparing a run against the golden files.
#[derive(Debug, Default)]
pub struct CheckReport {
    /// Experiments that match their golden file.
    pub matching: Vec<String>,
    /// Readable diffs of experiments that do not.
    pub mismatches: Vec<String>,
    /// Experiments without a golden file (or that failed to run).
    pub missing: Vec<String>,
    /// Experiments not compared because their measured data is absent (not a failure).
    pub skipped: Vec<String>,
}

impl CheckReport {
    /// True when every experiment matched.
    pub fn ok(&self) -> bool {
        self.mismatches.is_empty() && self.missing.is_empty()
    }
}

/// Compares every experiment of `summary` with `golden_dir/<id>.ron`.
pub fn check(summary: &RunSummary, golden_dir: &Path) -> CheckReport {
    let mut rep = CheckReport::default();
    for r in &summary.runs {
        if let Some(why) = &r.missing_data {
            rep.skipped.push(format!("{}: {why}", r.id));
            continue;
        }
        let out = match &r.result {
            Ok(o) => o,
            Err(e) => {
                rep.missing.push(format!("{}: did not run ({e})", r.id));
                continue;
            }
        };
        let path = golden_dir.join(format!("{}.ron", r.id));
        let g = match GoldenFile::read(&path) {
            Ok(g) => g,
            Err(e) => {
                rep.missing.push(format!("{}: {e}", r.id));
                continue;
            }
        };
        if g.configuration != summary.profile {
            rep.mismatches.push(format!(
                "{}: golden file is of the `{}` configuration, this run is `{}` (goldens are for --quick)",
                r.id, g.configuration, summary.profile
            ));
            continue;
        }
        let d = golden::compare(&g, &out.golden);
        if d.is_empty() {
            rep.matching.push(r.id.to_string());
        } else {
            rep.mismatches.push(golden::render_diff(r.id, &d, 25));
        }
    }
    rep
}

/// Writes every experiment's golden data to `golden_dir/<id>.ron` (the `bless` command).
/// Refuses, before writing anything, when an experiment ran without the measured data it needs
/// (its golden file would lose that data).
pub fn bless(summary: &RunSummary, golden_dir: &Path) -> Result<Vec<PathBuf>, ValidationError> {
    if let Some(r) = summary.runs.iter().find(|r| r.missing_data.is_some()) {
        return Err(ValidationError::Bless {
            experiment: r.id.to_string(),
            reason: crate::error::BlessRefusal::DataAbsent(
                r.missing_data.clone().unwrap_or_default(),
            ),
        });
    }
    let mut v = Vec::new();
    for r in &summary.runs {
        let out = r.result.as_ref().map_err(|e| ValidationError::Bless {
            experiment: r.id.to_string(),
            reason: crate::error::BlessRefusal::Failed(e.to_string()),
        })?;
        let p = golden_dir.join(format!("{}.ron", r.id));
        write_atomic_creating_dirs(
            &p,
            GoldenFile::new(r.id, summary.profile, out.golden.clone())
                .to_ron()?
                .as_bytes(),
        )?;
        v.push(p);
    }
    Ok(v)
}
