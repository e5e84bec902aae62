//! A sweep run in an output directory, resumable and shardable: the library part of
//! `bearing sweep SWEEP.ron -o OUT` (the command line adds its arguments, the worker pool and
//! the progress bar).
//!
//! [`run_in_directory`] claims the directory for the sweep and locks the shard
//! ([`claim`](crate::claim)), checks the shard's planned work against the limits, runs in
//! parallel (on the caller's rayon pool) every case of the shard whose case file does not
//! verify ([`store`](crate::store)) — a missing file, or one that is edited, damaged or left by
//! another definition, recomputed with a warning — or whose wanted signal or record is missing,
//! then assembles the shard's table from the verified case files in case order and writes it
//! with its sidecar (and, with `records: true`, the records manifest). A rerun skips every case
//! whose file verifies; a killed run loses at most the cases that were running.
//!
//! ```
//! use bearing_sweep::directory::{run_in_directory, DirectoryOptions, DirectoryRunner};
//! use bearing_sweep::{shard::Shard, Grid, SweepFile};
//! let def = SweepFile::from_ron_str(r#"(
//!     base: Inline(name: "x", faults: [CageFriction(balls: [2, 4])], transient_s: 0.002,
//!                  duration_s: 0.01, output_rate_hz: 20000.0),
//!     grid: [(name: "xi", path: "faults.0.stiffness_change", values: [-0.1, 0.1])],
//! )"#)?;
//! let runner = DirectoryRunner::new(&def, false)?;
//! let grid = Grid::build(&def, std::path::Path::new("."))?;
//! let cases = grid.cases(&runner)?;
//! let out = tempfile::tempdir()?;
//! let options = DirectoryOptions::default();
//! let first = run_in_directory(&runner, &grid, &cases, out.path(), Shard::WHOLE, &options)?;
//! assert_eq!((first.ran, first.already_done), (2, 0));
//! let again = run_in_directory(&runner, &grid, &cases, out.path(), Shard::WHOLE, &options)?;
//! assert_eq!((again.ran, again.already_done), (0, 2));
//! assert!(std::fs::read_to_string(&again.table)?.starts_with("case,xi,rms,"));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use bearing_dynamics::limits::{array_bytes, check, cost, Limits, Spelling, Work};
use rayon::prelude::*;

use crate::claim::{acquire, holder_text, Claim};
use crate::error::{DirectoryError, SweepError};
use crate::shard::{manifest_name, Shard};
use crate::store::{
    case_file, case_state, cases_dir, csv_fields, record_file, records_dir, signal_file,
    signals_dir, write_case_file, write_table_at, CaseState, TableMeta,
};
use crate::{digest, Case, CaseRunner, Grid, SimAnalysis, SweepFile, Value};

/// [`SimAnalysis`] plus what a run in a directory writes beside each case: the saved signal
/// (`signal_channels` of SWEEP.ron, on request) and, with `records: true`, the labelled record.
#[derive(Debug)]
pub struct DirectoryRunner {
    analysis: SimAnalysis,
    save_signals: bool,
    records: bool,
    signal_channels: Vec<String>,
    failed_estimates: AtomicUsize,
}

impl DirectoryRunner {
    /// From a sweep file; `save_signals` saves every case's signal (as `save_signals: true` in
    /// the file does).
    pub fn new(file: &SweepFile, save_signals: bool) -> crate::Result<Self> {
        Ok(Self {
            analysis: SimAnalysis::new(&file.analysis)?,
            save_signals: save_signals || file.save_signals,
            records: file.records,
            signal_channels: file.signal_channels.clone(),
            failed_estimates: AtomicUsize::new(0),
        })
    }

    /// Number of cases in which a line or sideband estimate failed (its cells are `nan`).
    pub fn failed_estimates(&self) -> usize {
        self.failed_estimates.load(Ordering::Relaxed)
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
    pub fn run(&self, case: &Case, signal_path: Option<&Path>) -> crate::Result<Vec<Value>> {
        let keep: &[String] = if signal_path.is_some() {
            &self.signal_channels
        } else {
            &[]
        };
        let out = self.analysis.run(case, keep)?;
        if let Some(p) = signal_path {
            let (names, columns) = out.channels.into_iter().unzip();
            let sub = bearing_io::Table { names, columns };
            let write =
                bearing_io::npy_bytes(&sub).and_then(|bytes| bearing_io::write_atomic(p, &bytes));
            write.map_err(|e| SweepError::from(DirectoryError::from(e)))?;
        }
        if out.failed_estimate {
            self.failed_estimates.fetch_add(1, Ordering::Relaxed);
        }
        Ok(out.values)
    }
}

impl CaseRunner for DirectoryRunner {
    fn columns(&self) -> Vec<String> {
        self.analysis.columns()
    }

    /// The analysis alone, as [`SimAnalysis`] gives it (so the command line and the Python
    /// package give the same digests): saving signals changes no result, so a rerun with or
    /// without saved signals continues the same sweep (a case whose signal is wanted but
    /// missing is run again).
    fn definition(&self) -> String {
        self.analysis.definition()
    }
}

/// What the caller reports progress through: [`Progress::start`] with the number of cases to
/// run, then [`Progress::case_done`] once per case (from the worker threads), then
/// [`Progress::finish`].
pub trait Progress: Sync {
    /// `cases` cases are about to run.
    fn start(&self, cases: usize) {
        let _ = cases;
    }
    /// One case finished (or failed).
    fn case_done(&self) {}
    /// The last case finished.
    fn finish(&self) {}
}

/// No progress report.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoProgress;

impl Progress for NoProgress {}

/// How [`run_in_directory`] bounds and reports its work.
pub struct DirectoryOptions<'a> {
    /// The limits of the shard's planned work (steps, bytes written, bytes per case).
    pub limits: Limits,
    /// How the caller spells the limits in the messages.
    pub spelling: Spelling,
    /// Progress of the cases run.
    pub progress: &'a dyn Progress,
}

impl Default for DirectoryOptions<'_> {
    fn default() -> Self {
        Self {
            limits: Limits::default(),
            spelling: Spelling {
                max_steps: "max_steps=",
                max_bytes: "max_bytes=",
                bytes_verb: "write",
            },
            progress: &NoProgress,
        }
    }
}

/// What [`run_in_directory`] did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DirectoryRun {
    /// Cases of the shard.
    pub cases: usize,
    /// Cases run now.
    pub ran: usize,
    /// Cases whose verified case files were kept.
    pub already_done: usize,
    /// The shard's table.
    pub table: PathBuf,
}

/// Runs shard `shard` of the sweep (`grid`, its `cases`) in `out`, as the module says.
///
/// # Errors
/// [`SweepError::Directory`] naming the directory or file (claimed by another sweep, a shard
/// running, a case over the memory limit, failed cases), [`SweepError::Limit`].
pub fn run_in_directory(
    runner: &DirectoryRunner,
    grid: &Grid,
    cases: &[Case],
    out: &Path,
    shard: Shard,
    options: &DirectoryOptions<'_>,
) -> crate::Result<DirectoryRun> {
    let header = grid.header(runner);
    let n_fields = csv_fields(&header);
    let mine: Vec<&Case> = cases.iter().filter(|c| shard.owns(c.id)).collect();
    check_shard_limits(runner, &mine, &options.limits, &options.spelling)?;
    let sweep_digest = grid.sweep_digest(cases);
    let claim = Claim {
        sweep_digest: sweep_digest.clone(),
        n_cases: cases.len(),
        holder: holder_text(),
    };
    let _lock = acquire(out, shard, &claim)?;
    create_dirs(runner, out)?;
    let wanted = (runner.saves_signals(), runner.writes_records());
    let pending = to_run(out, &mine, n_fields, wanted);
    let skipped = mine.len() - pending.len();
    tracing::info!(
        total = cases.len(),
        shard = %format!("{}/{}", shard.index, shard.count),
        to_run = pending.len(),
        already_done = skipped,
        "sweep"
    );
    run_all(runner, &pending, out, options.progress)?;
    let bad = runner.failed_estimates();
    if bad > 0 {
        tracing::warn!(
            "{bad} case(s) have line or sideband estimates the record cannot separate (nan in \
             the table; -vv shows why): record longer (duration_s) or use a PeakSearch estimator"
        );
    }
    let table = assemble(runner, &mine, out, &header)?;
    let meta = TableMeta {
        n_cases: cases.len(),
        shard: shard.index,
        shards: shard.count,
        sweep_digest,
        cases: mine.iter().map(|c| c.id).collect(),
        header: header.clone(),
        table_digest: digest(&[&table]),
        records: runner.writes_records(),
    };
    let table_path = out.join(format!("{}.csv", shard.table_stem()));
    write_table_at(&table_path, &table, &meta)?;
    if runner.writes_records() {
        write_records_manifest(&mine, out, &shard.table_stem())?;
    }
    Ok(DirectoryRun {
        cases: mine.len(),
        ran: pending.len(),
        already_done: skipped,
        table: table_path,
    })
}

/// Creates `OUT/cases` and, when wanted, `OUT/signals` and `OUT/records`.
fn create_dirs(runner: &DirectoryRunner, out: &Path) -> Result<(), DirectoryError> {
    for (wanted, dir) in [
        (true, cases_dir(out)),
        (runner.saves_signals(), signals_dir(out)),
        (runner.writes_records(), records_dir(out)),
    ] {
        if wanted {
            std::fs::create_dir_all(&dir).map_err(|source| DirectoryError::Io {
                action: "create",
                path: dir.clone(),
                source,
            })?;
        }
    }
    Ok(())
}

/// Cases to run: no case file, a case file that does not verify (edited, damaged, copied from
/// another case, or left by another definition in a directory this sweep has claimed:
/// recomputed with a warning), or a verified case whose signal is wanted (`signals`) but
/// missing, or whose record is wanted (`records`) but missing or unreadable.
fn to_run<'c>(
    out: &Path,
    cases: &[&'c Case],
    n_fields: usize,
    (signals, records): (bool, bool),
) -> Vec<&'c Case> {
    let mut pending = Vec::new();
    let mut invalid = Vec::new();
    let no_record = |id| crate::records::record_samples(&record_file(out, id)).is_none();
    for c in cases {
        match case_state(out, c, n_fields) {
            CaseState::Done(_) if signals && !signal_file(out, c.id).is_file() => pending.push(*c),
            CaseState::Done(_) if records && no_record(c.id) => pending.push(*c),
            CaseState::Done(_) => {}
            CaseState::Missing => pending.push(*c),
            CaseState::Invalid(why) => {
                invalid.push(format!("{}: {why}", case_file(out, c.id).display()));
                pending.push(*c);
            }
        }
    }
    if !invalid.is_empty() {
        tracing::warn!(
            "{} case file(s) do not verify against this sweep and are recomputed: {}{}",
            invalid.len(),
            invalid[..invalid.len().min(3)].join("; "),
            if invalid.len() > 3 { "; ..." } else { "" }
        );
    }
    pending
}

/// Runs `pending` in parallel; the error lists the failures in case order.
fn run_all(
    runner: &DirectoryRunner,
    pending: &[&Case],
    out: &Path,
    progress: &dyn Progress,
) -> Result<(), DirectoryError> {
    progress.start(pending.len());
    let mut failures: Vec<(usize, String)> = pending
        .par_iter()
        .filter_map(|c| {
            let r = run_case(runner, c, out);
            progress.case_done();
            r.err().map(|e| (c.id, e))
        })
        .collect();
    progress.finish();
    if failures.is_empty() {
        return Ok(());
    }
    failures.sort_by_key(|(id, _)| *id);
    Err(DirectoryError::CasesFailed { failures })
}

/// Runs one case and writes its signal, record and case file; the error names the parameters.
fn run_case(runner: &DirectoryRunner, case: &Case, out: &Path) -> Result<(), String> {
    let t0 = Instant::now();
    let failed = |e: SweepError| {
        // The caller names the case; keep only what went wrong.
        let message = match e {
            SweepError::Case { message, .. } => message,
            other => other.to_string(),
        };
        format!("parameters {}: {message}", case.describe())
    };
    let signal_path = runner.saves_signals().then(|| signal_file(out, case.id));
    let values = runner.run(case, signal_path.as_deref()).map_err(failed)?;
    if runner.writes_records() {
        crate::records::write_record(case, &records_dir(out)).map_err(failed)?;
    }
    let row = crate::table::row_text(case.id, &case.params, &values);
    let seconds = t0.elapsed().as_secs_f64();
    write_case_file(out, case, row, seconds).map_err(|e| e.to_string())?;
    tracing::debug!(case = case.id, seconds, "case done");
    Ok(())
}

/// The shard's table from verified case files; cases whose file does not verify (changed
/// while the sweep ran) are recomputed once.
fn assemble(
    runner: &DirectoryRunner,
    mine: &[&Case],
    out: &Path,
    header: &str,
) -> Result<String, DirectoryError> {
    let n_fields = csv_fields(header);
    for attempt in 0..2 {
        let mut table = String::with_capacity(64 * (mine.len() + 1));
        table.push_str(header);
        table.push('\n');
        let mut redo = Vec::new();
        for c in mine {
            match case_state(out, c, n_fields) {
                CaseState::Done(row) => {
                    table.push_str(&row);
                    table.push('\n');
                }
                CaseState::Missing | CaseState::Invalid(_) => redo.push(*c),
            }
        }
        if redo.is_empty() {
            return Ok(table);
        }
        if attempt == 1 {
            break;
        }
        tracing::warn!(
            "{} case file(s) changed while the sweep ran; recomputing them",
            redo.len()
        );
        run_all(runner, &redo, out, &NoProgress)?;
    }
    Err(DirectoryError::KeepsChanging {
        dir: cases_dir(out),
    })
}

/// Bytes of a saved `.npy` of `samples` × `channels` (the header's 128 bytes included).
fn npy_file_bytes(samples: u64, channels: u64) -> u64 {
    array_bytes(samples, channels).saturating_add(128)
}

/// Checks this shard's planned work (total steps, bytes written: case files, saved signals,
/// records) against the limits, and that no case holds more record in memory than the byte
/// limit.
pub fn check_shard_limits(
    runner: &DirectoryRunner,
    mine: &[&Case],
    limits: &Limits,
    spelling: &Spelling,
) -> crate::Result<()> {
    let (mut steps, mut bytes, mut seconds, mut exact) = (0u64, 0u64, 0.0f64, true);
    let channels = runner.signal_channel_count() as u64;
    for c in mine {
        let plan = c.scenario.plan().map_err(|e| SweepError::Case {
            id: c.id,
            params: c.describe(),
            message: e.to_string(),
            cause: crate::CaseCause::Input,
        })?;
        let cost = cost(&c.scenario, &plan);
        steps = steps.saturating_add(cost.steps);
        exact &= cost.steps_exact;
        seconds += cost.seconds.unwrap_or(0.0);
        if runner.saves_signals() {
            bytes = bytes.saturating_add(npy_file_bytes(cost.samples, channels));
        }
        bytes = bytes.saturating_add(1024);
        if runner.writes_records() {
            // At most one float64 per simulated sample (fewer after decimation).
            bytes = bytes.saturating_add(npy_file_bytes(cost.samples, 1));
        }
        // Each case holds its analysed record in memory (the analysis needs all of it).
        let memory = npy_file_bytes(cost.samples, 1 + channels);
        if memory > limits.max_bytes {
            return Err(DirectoryError::CaseMemory {
                id: c.id,
                params: c.describe(),
                bytes: memory,
                limit: limits.max_bytes,
                flag: spelling.max_bytes,
            }
            .into());
        }
    }
    let work = Work {
        what: "this shard of the sweep".to_string(),
        steps,
        steps_exact: exact,
        seconds: (seconds > 0.0).then_some(seconds),
        bytes,
    };
    Ok(check(&work, limits, spelling)?)
}

/// Writes the manifest of this shard's records (`records/manifest[.shard-K-of-N].ron`), the
/// sample counts read from the records on disk, after the table.
fn write_records_manifest(mine: &[&Case], out: &Path, stem: &str) -> crate::Result<()> {
    let dir = records_dir(out);
    let entries = crate::records::entries_on_disk(mine.iter().copied(), &dir)?;
    bearing_datasets::synthetic::write_manifest_file(&dir.join(manifest_name(stem)), &entries)
        .map_err(|e| DirectoryError::Records(Box::new(e)))?;
    Ok(())
}
