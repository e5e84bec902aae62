//! The command line's case runner: bearing-sweep's [`SimAnalysis`] (simulate, statistics,
//! lines and sideband ratios of one channel) plus the saved signal of each case (and, with
//! `records: true`, its labelled record: `super::run_case`).

use std::path::Path;

use anyhow::Result;
use bearing_sweep::{Case, CaseRunner, SimAnalysis, SweepError, SweepFile, Value};

use crate::io;

/// The simulation runner.
pub struct SimRunner {
    analysis: SimAnalysis,
    save_signals: bool,
    records: bool,
    signal_channels: Vec<String>,
    /// Cases in which an estimate failed (written as `nan`).
    failed_estimates: std::sync::atomic::AtomicUsize,
}

impl SimRunner {
    /// From a sweep file.
    pub fn new(file: &SweepFile, save_signals: bool) -> Result<Self> {
        Ok(Self {
            analysis: SimAnalysis::new(&file.analysis)?,
            save_signals,
            records: file.records,
            signal_channels: file.signal_channels.clone(),
            failed_estimates: std::sync::atomic::AtomicUsize::new(0),
        })
    }

    /// Number of cases in which a line or sideband estimate failed (its cells are `nan`).
    pub fn failed_estimates(&self) -> usize {
        self.failed_estimates
            .load(std::sync::atomic::Ordering::Relaxed)
    }

    /// Does it write signals?
    pub fn saves_signals(&self) -> bool {
        self.save_signals
    }

    /// Does it write labelled records (`records: true`)?
    pub fn writes_records(&self) -> bool {
        self.records
    }

    /// Number of channels of a saved signal.
    pub fn signal_channel_count(&self) -> usize {
        self.signal_channels.len()
    }

    /// Runs one case; writes its signal to `signal_path` if given; the row's cells after the
    /// case id and parameters.
    pub fn run(&self, case: &Case, signal_path: Option<&Path>) -> Result<Vec<Value>> {
        let keep: &[String] = if signal_path.is_some() {
            &self.signal_channels
        } else {
            &[]
        };
        // The caller names the case; keep only what went wrong.
        let out = self.analysis.run(case, keep).map_err(|e| match e {
            SweepError::Case { message, .. } => anyhow::anyhow!(message),
            other => other.into(),
        })?;
        if let Some(p) = signal_path {
            let (names, columns) = out.channels.into_iter().unzip();
            let sub = io::Table { names, columns };
            io::write_atomic(p, &io::npy_bytes(&sub)?)?;
        }
        if out.failed_estimate {
            self.failed_estimates
                .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        }
        Ok(out.values)
    }
}

impl CaseRunner for SimRunner {
    fn columns(&self) -> Vec<String> {
        self.analysis.columns()
    }

    /// The analysis alone, as [`SimAnalysis`] gives it (so the command line and the Python
    /// package give the same digests): saving signals changes no result, so a rerun with or
    /// without `--save-signals` continues the same sweep (a case whose signal is wanted but
    /// missing is run again, see `sweep::to_run`).
    fn definition(&self) -> String {
        self.analysis.definition()
    }
}
