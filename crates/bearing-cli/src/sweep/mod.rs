//! `bearing sweep`: a parameter grid over a base scenario, run in parallel, resumable and
//! shardable; `bearing sweep merge` joins shard tables.
//!
//! Layout of an output directory `OUT`:
//!
//! * `OUT/cases/case-NNNNNN.ron`: one file per finished case (written atomically): the digest of
//!   the case's definition, its parameters, its row of the results table and a digest of all of
//!   these (`check`). A case file *verifies* when it parses, its definition digest and parameters
//!   are those of this sweep's case, its row has the table's number of fields and starts with the
//!   case id and parameters, and `check` matches its content. A rerun skips every case whose file
//!   verifies; a case file that does not (edited, damaged, or left by another definition) is
//!   recomputed and replaced, with a warning. The table is built only from case files that
//!   verify.
//! * `OUT/sweep-claim.ron`, `OUT/.bearing-sweep.lock`, `OUT/.bearing-lock.shard-K-of-N`: the
//!   directory's owner and the OS locks (module `lock`): a second process of the same shard, or a
//!   different sweep while one runs, is refused with the holder's pid and host.
//! * `OUT/signals/case-NNNNNN.npy`: the case's signal, on request (written before the case file).
//! * `OUT/records/case-NNNNNN.npy` with `records: true` in SWEEP.ron: the case's measured record
//!   in g (bearing-sweep's `records` module; written before the case file, and, like a signal, a
//!   verified case whose record is missing or unreadable is run again, a finished one is never
//!   rewritten). After the table, `OUT/records/manifest.ron` (unsharded) or
//!   `OUT/records/manifest.shard-K-of-N.ron` (shard K of N; `merge` joins them into
//!   `records/manifest.ron` beside the merged table): one entry per case in case order, with
//!   the truth of each record, the set `cargo xtask diagnose-benchmark --dir OUT/records`
//!   scores.
//! * `OUT/results.csv` (+ `results.meta.ron`) for an unsharded run, or
//!   `OUT/results.shard-K-of-N.csv` (+ `.meta.ron`) for shard K of N: the table assembled from the
//!   case files in case order, written atomically at the end. The sidecar holds the digest of the
//!   table's text (`table_digest`), which `merge` verifies. The digests are FNV-1a: they detect
//!   accidental edits and mix-ups, they do not authenticate.

mod lock;
mod merge;
mod runner;
mod slurm;

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::cli::{SweepAction, SweepArgs};
use crate::io;
pub use bearing_diagnosis::measure::context_without;
pub use bearing_sweep::{digest, Case, CaseRunner, Grid, SweepFile, MAX_CASES};
pub use runner::SimRunner;

/// Runs `bearing sweep` or `bearing sweep merge`.
pub fn run(args: &SweepArgs, quiet: bool) -> Result<()> {
    if let Some(SweepAction::Merge(m)) = &args.action {
        return merge::run(m);
    }
    let Some(sweep_path) = &args.sweep else {
        bail!("give a sweep file: bearing sweep SWEEP.ron -o OUT");
    };
    let file = SweepFile::load(sweep_path)?;
    let out_dir = output_dir(args, &file, sweep_path)?;
    lock::check_output_dir(&out_dir, args.force)?;
    let shard = Shard::resolve(args.shard.as_deref())?;
    let table_path = out_dir.join(format!("{}.csv", shard.table_stem()));
    crate::atomic::refuse_overwriting_inputs(
        &[
            io::meta_path(&table_path),
            table_path,
            out_dir.join("sweep-claim.ron"),
            records_dir(&out_dir).join(manifest_name(&shard.table_stem())),
        ],
        std::slice::from_ref(sweep_path),
    )?;
    let runner = runner::SimRunner::new(&file, args.save_signals || file.save_signals)?;
    let grid = Grid::build(&file, sweep_path.parent().unwrap_or_else(|| Path::new(".")))?;
    let cases = grid.cases(&runner)?;
    if runner.writes_records() {
        bearing_sweep::records::check(&cases)?;
    }
    let progress = !(quiet || args.budget.no_progress);
    let mine = cases.iter().filter(|c| shard.owns(c.id)).count();
    let pool = {
        let mut b = rayon::ThreadPoolBuilder::new();
        if let Some(j) = args.jobs {
            b = b.num_threads(capped_jobs(j, mine)?);
        }
        b.build().context("cannot start the worker threads")?
    };
    let limits = args.budget.limits();
    pool.install(|| execute(&runner, &grid, &cases, &out_dir, shard, progress, &limits))
}

/// The output directory: `-o`, else the sweep file's `output`, which must stay below the sweep
/// file's directory (a relative path without `..`; a path elsewhere must be given with `-o`).
fn output_dir(args: &SweepArgs, file: &SweepFile, sweep_path: &Path) -> Result<PathBuf> {
    use std::path::Component;
    let o = match (&args.output, &file.output) {
        (Some(o), _) => return Ok(o.clone()),
        (None, Some(o)) => o,
        (None, None) => bail!(
            "no output directory: give -o DIR or `output: \"DIR\"` in {}",
            sweep_path.display()
        ),
    };
    let below =
        !o.as_os_str().is_empty() && o.components().all(|c| matches!(c, Component::Normal(_)));
    if !below {
        bail!(
            "{}: `output: {:?}` must name a directory below the sweep file's directory (a \
             relative path without `..` or `.`); give any other directory with -o",
            sweep_path.display(),
            io::excerpt(&o.display().to_string())
        );
    }
    Ok(sweep_path
        .parent()
        .unwrap_or_else(|| Path::new("."))
        .join(o))
}

/// Largest number of worker threads per core (`--jobs` is capped there: more threads than
/// that only add switching, the work is CPU-bound).
pub const MAX_JOBS_PER_CORE: usize = 4;

/// `--jobs j` for `cases` cases: at least 1, at most the number of cases and
/// [`MAX_JOBS_PER_CORE`] per core (a note says when it is capped).
fn capped_jobs(j: usize, cases: usize) -> Result<usize> {
    if j == 0 {
        bail!("--jobs must be at least 1");
    }
    let cores = std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get);
    let cap = cases.max(1).min(MAX_JOBS_PER_CORE * cores);
    if j > cap {
        tracing::info!(
            "--jobs {j} capped at {cap} ({cases} case(s) to run, {cores} core(s), at most \
             {MAX_JOBS_PER_CORE} threads per core)"
        );
    }
    Ok(j.min(cap))
}

/// Which part of the grid this process runs: cases i with i % count == index.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// K, 0-based.
    pub index: usize,
    /// N ≥ 1.
    pub count: usize,
}

impl Shard {
    /// `--shard K/N`, else (SLURM_ARRAY_TASK_ID − SLURM_ARRAY_TASK_MIN) / SLURM_ARRAY_TASK_STEP
    /// over SLURM_ARRAY_TASK_COUNT (rules in `sweep/slurm.rs`), else 0/1.
    pub fn resolve(arg: Option<&str>) -> Result<Shard> {
        if let Some(s) = arg {
            return Self::parse(s).with_context(|| format!("invalid --shard {s:?}"));
        }
        let env = |k: &str| std::env::var(k).ok().filter(|v| !v.trim().is_empty());
        if let Some(shard) = slurm::shard_from_env(env)? {
            tracing::info!(shard.index, shard.count, "shard from SLURM_ARRAY_TASK_*");
            return Ok(shard);
        }
        Ok(Shard { index: 0, count: 1 })
    }

    fn parse(s: &str) -> Result<Shard> {
        let (k, n) = s
            .split_once('/')
            .context("expected K/N, e.g. 0/4 (K is 0-based)")?;
        let index: usize = k
            .trim()
            .parse()
            .context("K is not a non-negative integer")?;
        let count: usize = n.trim().parse().context("N is not a positive integer")?;
        let shard = Shard { index, count };
        shard.check()?;
        Ok(shard)
    }

    fn check(&self) -> Result<()> {
        if self.count == 0 {
            bail!("the number of shards N must be at least 1");
        }
        if self.index >= self.count {
            bail!(
                "shard index K = {} must be below N = {} (K is 0-based)",
                self.index,
                self.count
            );
        }
        Ok(())
    }

    /// Does this shard run case `id`?
    pub fn owns(&self, id: usize) -> bool {
        id % self.count == self.index
    }

    /// File stem of this shard's table: `results` or `results.shard-K-of-N`.
    pub fn table_stem(&self) -> String {
        if self.count == 1 {
            "results".to_owned()
        } else {
            format!("results.shard-{}-of-{}", self.index, self.count)
        }
    }
}

/// One finished case as stored in `OUT/cases/case-NNNNNN.ron`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseRecord {
    /// Case id (grid order, 0-based).
    pub case: usize,
    /// Digest of the case's full definition (scenario text, analysis, table header, version).
    pub digest: String,
    /// Parameter values, as in the table.
    pub params: Vec<String>,
    /// The case's row of the results table, without the line end.
    pub row: String,
    /// Wall time of the case, s (not part of the table).
    pub seconds: f64,
    /// Digest of `case`, `digest`, `params` and `row` (see [`CaseRecord::content_digest`]).
    pub check: String,
}

impl CaseRecord {
    /// The digest of the record's content that `check` must equal.
    pub fn content_digest(&self) -> String {
        let id = self.case.to_string();
        let mut parts: Vec<&str> = vec!["case-record", &id, &self.digest];
        parts.extend(self.params.iter().map(String::as_str));
        parts.push(&self.row);
        digest(&parts)
    }

    /// Whether the record verifies as case `case` of a table with `n_fields` columns.
    pub fn verify(&self, case: &Case, n_fields: usize) -> std::result::Result<(), String> {
        if self.case != case.id || self.digest != case.digest || self.params != case.params {
            return Err(FOREIGN.into());
        }
        if self.check != self.content_digest() {
            return Err("its content does not match its digest (edited or damaged)".into());
        }
        let mut prefix = vec![case.id.to_string()];
        prefix.extend(case.params.iter().cloned());
        let prefix = prefix.join(",") + ",";
        if !self.row.starts_with(&prefix) || csv_fields(&self.row) != n_fields {
            return Err(format!(
                "its row does not have the table's {n_fields} fields led by the case id and \
                 parameters"
            ));
        }
        Ok(())
    }
}

/// Number of fields of a CSV line (double quotes respected).
pub fn csv_fields(line: &str) -> usize {
    let mut n = 1;
    let mut quoted = false;
    for c in line.chars() {
        match c {
            '"' => quoted = !quoted,
            ',' if !quoted => n += 1,
            _ => {}
        }
    }
    n
}

/// The sidecar of a results table: what merge needs to check shards against each other.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableMeta {
    /// Number of cases in the whole grid.
    pub n_cases: usize,
    /// Shard index K (0-based).
    pub shard: usize,
    /// Number of shards N.
    pub shards: usize,
    /// Digest of the whole sweep (all case digests in order).
    pub sweep_digest: String,
    /// Case ids in this table.
    pub cases: Vec<usize>,
    /// The table header.
    pub header: String,
    /// Digest of the table's text (header and rows); empty in tables of older versions.
    #[serde(default)]
    pub table_digest: String,
    /// Whether the sweep wrote labelled records (`records: true`): the shard's manifest is
    /// `records/manifest[.shard-K-of-N].ron` beside the table (left out when false).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub records: bool,
}

fn case_file(out: &Path, id: usize) -> PathBuf {
    out.join("cases").join(format!("case-{id:06}.ron"))
}

/// Path of a case's saved signal.
pub fn signal_file(out: &Path, id: usize) -> PathBuf {
    out.join("signals").join(format!("case-{id:06}.npy"))
}

/// The records directory of an output directory: `OUT/records`.
pub fn records_dir(out: &Path) -> PathBuf {
    out.join(bearing_sweep::records::RECORDS_DIR)
}

/// Path of a case's labelled record.
pub fn record_file(out: &Path, id: usize) -> PathBuf {
    records_dir(out).join(bearing_sweep::records::record_file_name(id))
}

/// File name of the records manifest of the table `stem`: `manifest.ron` for `results`,
/// `manifest.shard-K-of-N.ron` for `results.shard-K-of-N`.
pub fn manifest_name(stem: &str) -> String {
    match stem.strip_prefix("results") {
        Some(rest) => format!("manifest{rest}.ron"),
        None => format!("manifest.{stem}.ron"),
    }
}

/// A case file's state against this sweep.
enum CaseState {
    /// Verified: its row.
    Done(String),
    /// No file.
    Missing,
    /// A file that does not verify, and why.
    Invalid(String),
}

/// Reads and verifies the file of `case`.
fn case_state(out: &Path, case: &Case, n_fields: usize) -> CaseState {
    let path = case_file(out, case.id);
    if !path.exists() {
        return CaseState::Missing;
    }
    let text = match io::read_text(&path, "the case file") {
        Ok(t) => t,
        Err(e) => return CaseState::Invalid(format!("{e:#}")),
    };
    let rec: CaseRecord = match ron::from_str(&text) {
        Ok(r) => r,
        Err(_) => return CaseState::Invalid("it does not parse as a case record".into()),
    };
    match rec.verify(case, n_fields) {
        Ok(()) => CaseState::Done(rec.row),
        Err(why) => CaseState::Invalid(why),
    }
}

/// Cases to run: no case file, a case file that does not verify (edited, damaged, copied from
/// another case, or left by another definition in a directory this sweep has claimed:
/// recomputed with a warning, as the README says), or a verified case whose signal is wanted
/// (`signals`) but missing, or whose record is wanted (`records`) but missing or unreadable.
fn to_run<'c>(
    out: &Path,
    cases: &[&'c Case],
    n_fields: usize,
    (signals, records): (bool, bool),
) -> Result<Vec<&'c Case>> {
    let mut pending = Vec::new();
    let mut invalid = Vec::new();
    let no_record = |id| bearing_sweep::records::record_samples(&record_file(out, id)).is_none();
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
    Ok(pending)
}

const FOREIGN: &str = "written by a different sweep definition";

/// Runs `pending` in parallel; the error lists the first failures.
fn run_all(
    runner: &runner::SimRunner,
    pending: &[&Case],
    out: &Path,
    progress: bool,
) -> Result<()> {
    let bar = if progress && !pending.is_empty() {
        let pb = indicatif::ProgressBar::new(pending.len() as u64);
        pb.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} sweep [{bar:40}] {pos}/{len} cases, {elapsed} elapsed, eta {eta}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        pb
    } else {
        indicatif::ProgressBar::hidden()
    };
    let failures: Vec<(usize, anyhow::Error)> = pending
        .par_iter()
        .filter_map(|c| {
            let r = run_case(runner, c, out);
            bar.inc(1);
            r.err().map(|e| (c.id, e))
        })
        .collect();
    bar.finish_and_clear();
    if failures.is_empty() {
        return Ok(());
    }
    let mut failures = failures;
    failures.sort_by_key(|(id, _)| *id);
    let n = failures.len();
    let list: Vec<String> = failures
        .iter()
        .take(5)
        .map(|(id, e)| format!("case {id}: {e:#}"))
        .collect();
    bail!(
        "{n} case(s) failed (the others are saved; rerun to retry): {}{}",
        list.join("; "),
        if n > 5 { "; ..." } else { "" }
    )
}

/// The shard's table from verified case files; cases whose file does not verify (changed
/// while the sweep ran) are recomputed once.
fn assemble(
    runner: &runner::SimRunner,
    mine: &[&Case],
    out: &Path,
    header: &str,
) -> Result<String> {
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
        run_all(runner, &redo, out, false)?;
    }
    bail!(
        "case files in {} keep changing under this sweep (is another program writing there?)",
        out.join("cases").display()
    )
}

/// Checks this shard's planned work (total steps, bytes of saved signals) against the limits.
fn check_limits(
    runner: &runner::SimRunner,
    mine: &[&Case],
    limits: &crate::plan::Limits,
) -> Result<()> {
    let (mut steps, mut bytes, mut seconds, mut exact) = (0u64, 0u64, 0.0f64, true);
    for c in mine {
        let plan = c.scenario.plan()?;
        let cost = crate::plan::cost(&c.scenario, &plan);
        steps = steps.saturating_add(cost.steps);
        exact &= cost.steps_exact;
        seconds += cost.seconds.unwrap_or(0.0);
        if runner.saves_signals() {
            bytes = bytes.saturating_add(crate::plan::signal_bytes(
                cost.samples,
                runner.signal_channel_count() as u64,
                false,
            ));
        }
        bytes = bytes.saturating_add(1024);
        if runner.writes_records() {
            // At most one float64 per simulated sample (fewer after decimation).
            bytes = bytes.saturating_add(crate::plan::signal_bytes(cost.samples, 1, false));
        }
        // Each case holds its analysed record in memory (the analysis needs all of it).
        let memory = crate::plan::signal_bytes(
            cost.samples,
            1 + runner.signal_channel_count() as u64,
            false,
        );
        if memory > limits.max_bytes {
            bail!(
                "case {} ({}) would hold {} of record in memory, above the limit of {}; shorten \
                 duration_s, lower output_rate_hz, or raise the limit with --max-bytes {memory}",
                c.id,
                c.describe(),
                crate::plan::human_bytes(memory),
                crate::plan::human_bytes(limits.max_bytes)
            );
        }
    }
    crate::plan::check(
        "this shard of the sweep",
        steps,
        exact,
        (seconds > 0.0).then_some(seconds),
        bytes,
        limits,
    )
}

fn execute(
    runner: &runner::SimRunner,
    grid: &Grid,
    cases: &[Case],
    out: &Path,
    shard: Shard,
    progress: bool,
    limits: &crate::plan::Limits,
) -> Result<()> {
    let started = Instant::now();
    let header = grid.header(runner);
    let n_fields = csv_fields(&header);
    let mine: Vec<&Case> = cases.iter().filter(|c| shard.owns(c.id)).collect();
    check_limits(runner, &mine, limits)?;
    let sweep_digest = grid.sweep_digest(cases);
    let claim = lock::Claim {
        sweep_digest: sweep_digest.clone(),
        n_cases: cases.len(),
        holder: lock::holder_text(),
    };
    let _lock = lock::acquire(out, shard, &claim)?;
    std::fs::create_dir_all(out.join("cases"))
        .with_context(|| format!("cannot create {}", out.join("cases").display()))?;
    for (wanted, dir) in [
        (runner.saves_signals(), out.join("signals")),
        (runner.writes_records(), records_dir(out)),
    ] {
        if wanted {
            std::fs::create_dir_all(&dir)
                .with_context(|| format!("cannot create {}", dir.display()))?;
        }
    }
    let wanted = (runner.saves_signals(), runner.writes_records());
    let pending = to_run(out, &mine, n_fields, wanted)?;
    let skipped = mine.len() - pending.len();
    tracing::info!(
        total = cases.len(),
        shard = %format!("{}/{}", shard.index, shard.count),
        to_run = pending.len(),
        already_done = skipped,
        "sweep"
    );
    run_all(runner, &pending, out, progress)?;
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
    write_table(out, &shard.table_stem(), &table, &meta)?;
    if runner.writes_records() {
        write_records_manifest(&mine, out, &shard.table_stem())?;
    }
    let table_path = out.join(format!("{}.csv", shard.table_stem()));
    eprintln!(
        "sweep: {} case(s) in this shard ({} run, {} already done) in {:.2} s -> {}",
        mine.len(),
        pending.len(),
        skipped,
        started.elapsed().as_secs_f64(),
        table_path.display()
    );
    Ok(())
}

/// Writes `OUT/STEM.csv` and `OUT/STEM.meta.ron` atomically.
pub fn write_table(out: &Path, stem: &str, table: &str, meta: &TableMeta) -> Result<()> {
    write_table_at(&out.join(format!("{stem}.csv")), table, meta)
}

/// Writes a table and its `.meta.ron` sidecar atomically.
pub fn write_table_at(path: &Path, table: &str, meta: &TableMeta) -> Result<()> {
    let meta_text = ron::ser::to_string_pretty(meta, ron::ser::PrettyConfig::default())
        .context("cannot encode the table metadata")?;
    let mut files = io::AtomicFiles::new();
    files.stage(path, table.as_bytes())?;
    files.stage(&io::meta_path(path), meta_text.as_bytes())?;
    files.commit()
}

/// Writes the manifest of this shard's records (`records/manifest[.shard-K-of-N].ron`), the
/// sample counts read from the records on disk, after the table.
fn write_records_manifest(mine: &[&Case], out: &Path, stem: &str) -> Result<()> {
    let dir = records_dir(out);
    let entries = bearing_sweep::records::entries_on_disk(mine.iter().copied(), &dir)?;
    bearing_datasets::synthetic::write_manifest_file(&dir.join(manifest_name(stem)), &entries)?;
    Ok(())
}

fn run_case(runner: &runner::SimRunner, case: &Case, out: &Path) -> Result<()> {
    let t0 = Instant::now();
    let signal_path = runner.saves_signals().then(|| signal_file(out, case.id));
    let values = runner
        .run(case, signal_path.as_deref())
        .with_context(|| format!("parameters {}", case.describe()))?;
    if runner.writes_records() {
        bearing_sweep::records::write_record(case, &records_dir(out))
            .map_err(|e| match e {
                bearing_sweep::SweepError::Case { message, .. } => anyhow::anyhow!(message),
                other => other.into(),
            })
            .with_context(|| format!("parameters {}", case.describe()))?;
    }
    let mut rec = CaseRecord {
        case: case.id,
        digest: case.digest.clone(),
        params: case.params.clone(),
        row: bearing_sweep::table::row_text(case.id, &case.params, &values),
        seconds: t0.elapsed().as_secs_f64(),
        check: String::new(),
    };
    rec.check = rec.content_digest();
    let text = ron::to_string(&rec).context("cannot encode the case record")?;
    io::write_atomic(&case_file(out, case.id), text.as_bytes())?;
    tracing::debug!(case = case.id, seconds = rec.seconds, "case done");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn manifest_names_follow_the_table_stem() {
        assert_eq!(manifest_name("results"), "manifest.ron");
        let stem = Shard { index: 2, count: 4 }.table_stem();
        assert_eq!(manifest_name(&stem), "manifest.shard-2-of-4.ron");
    }

    #[test]
    fn shard_parsing() {
        assert_eq!(Shard::parse("2/3").unwrap(), Shard { index: 2, count: 3 });
        assert!(Shard::parse("3/3").is_err());
        assert!(Shard::parse("0/0").is_err());
        assert!(Shard::parse("x").is_err());
        let s = Shard { index: 1, count: 3 };
        let owned: Vec<usize> = (0..8).filter(|&i| s.owns(i)).collect();
        assert_eq!(owned, vec![1, 4, 7]);
    }
}
