//! A whole sweep run in memory: every case in parallel, collected in case order.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

use bearing_dynamics::limits::{array_bytes, check, cost, Limits, Spelling, Work};

use rayon::prelude::*;

use super::case::{SimAnalysis, Value};
use super::definition::SweepFile;
use super::error::{DefinitionError, Result, SweepError};
use super::grid::{Case, CaseRunner, Grid};
use super::node::Leaf;
use super::records;

/// The results of a sweep: one row per case, in case order.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepTable {
    /// Parameter names (the grid axes, in order).
    pub parameters: Vec<String>,
    /// Result column names.
    pub columns: Vec<String>,
    /// Case ids, 0-based, in grid order.
    pub cases: Vec<usize>,
    /// Each case's parameter values.
    pub parameter_values: Vec<Vec<Leaf>>,
    /// Each case's parameter values as written in the table (CSV fields).
    pub parameter_text: Vec<Vec<String>>,
    /// Each case's result values, one per column.
    pub values: Vec<Vec<Value>>,
    /// Number of cases in which a line or sideband estimate failed (NaN cells).
    pub failed_estimates: usize,
}

/// One column of a [`SweepTable`], typed.
#[derive(Debug, Clone, PartialEq)]
pub enum Column {
    /// Numbers (NaN where an estimate failed).
    Numbers(Vec<f64>),
    /// Flags.
    Bools(Vec<bool>),
    /// Texts (a parameter column of mixed kinds is given as its texts).
    Texts(Vec<String>),
}

impl Column {
    fn of<'a>(cells: impl Iterator<Item = Cell<'a>> + Clone) -> Column {
        if let Some(v) = cells
            .clone()
            .map(Cell::number)
            .collect::<Option<Vec<f64>>>()
        {
            return Column::Numbers(v);
        }
        if let Some(v) = cells.clone().map(Cell::flag).collect::<Option<Vec<bool>>>() {
            return Column::Bools(v);
        }
        Column::Texts(cells.map(Cell::text).collect())
    }
}

#[derive(Clone, Copy)]
enum Cell<'a> {
    Leaf(&'a Leaf),
    Value(&'a Value),
}

impl Cell<'_> {
    fn number(self) -> Option<f64> {
        match self {
            Cell::Leaf(Leaf::Number(x)) | Cell::Value(Value::Number(x)) => Some(*x),
            _ => None,
        }
    }
    fn flag(self) -> Option<bool> {
        match self {
            Cell::Leaf(Leaf::Bool(b)) | Cell::Value(Value::Bool(b)) => Some(*b),
            _ => None,
        }
    }
    fn text(self) -> String {
        match self {
            Cell::Leaf(l) => l.to_string(),
            Cell::Value(Value::Text(s)) => s.clone(),
            Cell::Value(v) => v.to_csv(),
        }
    }
}

impl SweepTable {
    /// The header: `case`, the parameters, the result columns.
    pub fn header(&self) -> Vec<String> {
        let mut h = vec!["case".to_owned()];
        h.extend(self.parameters.iter().cloned());
        h.extend(self.columns.iter().cloned());
        h
    }

    /// A parameter or result column by name (`None` if there is none of that name).
    pub fn column(&self, name: &str) -> Option<Column> {
        if let Some(k) = self.parameters.iter().position(|p| p == name) {
            return Some(self.parameter_column(k));
        }
        let k = self.columns.iter().position(|c| c == name)?;
        Some(self.result_column(k))
    }

    /// Every column after `case`, in the header's order: the parameters, then the results.
    pub fn named_columns(&self) -> Vec<(&str, Column)> {
        let params = (0..self.parameters.len())
            .map(|k| (self.parameters[k].as_str(), self.parameter_column(k)));
        let results =
            (0..self.columns.len()).map(|k| (self.columns[k].as_str(), self.result_column(k)));
        params.chain(results).collect()
    }

    fn parameter_column(&self, k: usize) -> Column {
        Column::of(self.parameter_values.iter().map(move |r| Cell::Leaf(&r[k])))
    }

    fn result_column(&self, k: usize) -> Column {
        Column::of(self.values.iter().map(move |r| Cell::Value(&r[k])))
    }

    /// The table as `bearing sweep` writes `results.csv` (header and one line per case).
    pub fn to_csv(&self) -> String {
        let mut out = self.header().join(",");
        out.push('\n');
        for ((id, params), values) in self
            .cases
            .iter()
            .zip(&self.parameter_text)
            .zip(&self.values)
        {
            out.push_str(&row_text(*id, params, values));
            out.push('\n');
        }
        out
    }
}

/// A row of `results.csv`: case id, parameters, values.
pub fn row_text(id: usize, params: &[String], values: &[Value]) -> String {
    let mut row = Vec::with_capacity(1 + params.len() + values.len());
    row.push(id.to_string());
    row.extend(params.iter().cloned());
    row.extend(values.iter().map(Value::to_csv));
    row.join(",")
}

impl CaseRunner for SimAnalysis {
    fn columns(&self) -> Vec<String> {
        SimAnalysis::columns(self)
    }
    fn definition(&self) -> String {
        ron::to_string(self.spec()).unwrap_or_default()
    }
}

/// Runs every case of `file` (relative base paths relative to `base_dir`) on `jobs` threads
/// (`None`: one per core) and collects the rows in case order: the table is the same whatever
/// `jobs` is. Saved signals are not part of a table.
///
/// # Errors
/// [`SweepError::Definition`] for an invalid definition (found before any case runs),
/// [`SweepError::NoJobs`] for `jobs = Some(0)`, [`SweepError::Threads`] when the threads cannot
/// start, and the first failed case in case order ([`SweepError::Case`]).
pub fn run(file: &SweepFile, base_dir: &Path, jobs: Option<usize>) -> Result<SweepTable> {
    run_with(
        file,
        base_dir,
        &RunOptions {
            jobs,
            ..RunOptions::default()
        },
    )
}

/// The options of [`run_with`].
#[derive(Debug, Clone, Copy, Default)]
pub struct RunOptions<'a> {
    /// Worker threads (`None`: one per core).
    pub jobs: Option<usize>,
    /// Limits checked before any case runs ([`check_limits`]) and how the caller spells them;
    /// `None`: no check.
    pub limits: Option<(Limits, Spelling)>,
    /// Set from another thread to stop the sweep: polled before each case and inside each
    /// case's simulation.
    pub cancel: Option<&'a AtomicBool>,
    /// Where the labelled records of a definition with `records: true` go (the records, then
    /// `manifest.ron`; see the [`records`](mod@crate::records) module); required by such a definition, refused
    /// by any other.
    pub records: Option<&'a Path>,
}

/// Checks the planned work of `cases` against `limits`, as `bearing sweep` does: the sum of
/// their integration steps, and the record each case holds in memory while it is analysed (the
/// analysis channel as float64). Cases whose scenario cannot be planned are left to fail when
/// they run.
///
/// # Errors
/// [`SweepError::Limit`] naming the case or the sweep, the estimate and the way to raise the
/// limit.
pub fn check_limits(cases: &[Case], limits: &Limits, spelling: &Spelling) -> Result<()> {
    let (mut steps, mut exact, mut seconds) = (0u64, true, 0.0f64);
    for c in cases {
        let Ok(plan) = c.scenario.plan() else {
            continue;
        };
        let cost = cost(&c.scenario, &plan);
        steps = steps.saturating_add(cost.steps);
        exact &= cost.steps_exact;
        seconds += cost.seconds.unwrap_or(0.0);
        let record = Work {
            what: match c.describe() {
                d if d.is_empty() => format!("case {}", c.id),
                d => format!("case {} ({d})", c.id),
            },
            steps: 0,
            steps_exact: true,
            seconds: None,
            bytes: array_bytes(cost.samples, 1),
        };
        check(&record, limits, spelling)?;
    }
    let total = Work {
        what: "the sweep".to_string(),
        steps,
        steps_exact: exact,
        seconds: (seconds > 0.0).then_some(seconds),
        bytes: 0,
    };
    Ok(check(&total, limits, spelling)?)
}

/// [`run`] with its [`RunOptions`]: the limits are checked before any case runs, and a set
/// cancellation flag ends the sweep with [`SweepError::Cancelled`] (cases not yet started do
/// not start, running ones stop within a few thousand steps).
///
/// # Errors
/// Those of [`run`], [`SweepError::Limit`] and [`SweepError::Cancelled`].
pub fn run_with(file: &SweepFile, base_dir: &Path, options: &RunOptions<'_>) -> Result<SweepTable> {
    let analysis = SimAnalysis::new(&file.analysis)?;
    let grid = Grid::build(file, base_dir)?;
    let cases = grid.cases(&analysis)?;
    let records_dir = records_dir(file, options)?;
    if records_dir.is_some() {
        records::check(&cases)?;
    }
    if let Some((limits, spelling)) = &options.limits {
        check_limits(&cases, limits, spelling)?;
    }
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(j) = options.jobs {
        if j == 0 {
            return Err(SweepError::NoJobs);
        }
        b = b.num_threads(j);
    }
    let pool = b.build().map_err(|e| SweepError::Threads(e.to_string()))?;
    let cancel = options.cancel;
    let cancelled = || cancel.is_some_and(|c| c.load(Ordering::Relaxed));
    let outputs: Vec<Result<_>> = pool.install(|| {
        cases
            .par_iter()
            .map(|c| {
                if cancelled() {
                    return Err(SweepError::Cancelled);
                }
                let out = analysis.run_cancellable(c, &[], cancel)?;
                let entry = match records_dir {
                    Some(dir) if !cancelled() => Some(records::write_record(c, dir)?),
                    _ => None,
                };
                Ok((out, entry))
            })
            .collect()
    });
    if cancelled() {
        return Err(SweepError::Cancelled);
    }
    let mut values = Vec::with_capacity(cases.len());
    let mut entries = Vec::new();
    let mut failed_estimates = 0;
    for o in outputs {
        let (o, entry) = o?;
        failed_estimates += usize::from(o.failed_estimate);
        values.push(o.values);
        entries.extend(entry);
    }
    if let Some(dir) = records_dir {
        records::write_manifest(dir, &entries)?;
    }
    Ok(SweepTable {
        parameters: grid.names().to_vec(),
        columns: analysis.columns(),
        cases: cases.iter().map(|c| c.id).collect(),
        parameter_values: cases.iter().map(|c: &Case| c.values.clone()).collect(),
        parameter_text: cases.iter().map(|c| c.params.clone()).collect(),
        values,
        failed_estimates,
    })
}

/// The records directory of a run: `options.records` when the definition has `records: true`.
fn records_dir<'a>(file: &SweepFile, options: &RunOptions<'a>) -> Result<Option<&'a Path>> {
    let message = match (file.records, options.records) {
        (true, Some(dir)) => return Ok(Some(dir)),
        (false, None) => return Ok(None),
        (true, None) => {
            "records: the definition asks for labelled records (`records: true`) but \
                         no directory was given to write them to"
        }
        (false, Some(_)) => {
            "records: a records directory was given but the definition does not \
                          ask for records (add `records: true`)"
        }
    };
    Err(DefinitionError::Records {
        id: 0,
        message: message.to_owned(),
    }
    .into())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_are_checked_before_any_case_and_a_set_flag_cancels() {
        // Two cases of 0.02 s at 20 kHz with dt = 1 µs: 400 samples at stride 50, 20000 steps
        // each, 40000 in all; each holds a record of 400 * 8 = 3200 bytes.
        let file = SweepFile::from_ron_str(
            "(base: Inline(transient_s: 0.0, duration_s: 0.02, output_rate_hz: 2e4), \
             grid: [(name: \"c\", path: \"damping_n_s_per_m\", values: [100.0, 200.0])])",
        )
        .unwrap();
        let here = Path::new(".");
        let with = |max_steps, max_bytes, cancel| RunOptions {
            jobs: Some(1),
            limits: Some((
                Limits {
                    max_steps,
                    max_bytes,
                },
                Spelling::PYTHON,
            )),
            cancel,
            records: None,
        };
        let e = run_with(&file, here, &with(39_999, 3200, None)).unwrap_err();
        assert!(
            matches!(e, SweepError::Limit(_)) && e.to_string().contains("max_steps=40000"),
            "{e}"
        );
        let e = run_with(&file, here, &with(40_000, 3199, None)).unwrap_err();
        assert!(
            e.to_string().starts_with("case 0 (c=100) would ")
                && e.to_string().contains("max_bytes=3200"),
            "{e}"
        );
        let table = run_with(&file, here, &with(40_000, 3200, None)).unwrap();
        assert_eq!(table, run(&file, here, Some(1)).unwrap());
        let flag = AtomicBool::new(true);
        let e = run_with(&file, here, &with(40_000, 3200, Some(&flag))).unwrap_err();
        assert!(matches!(e, SweepError::Cancelled) && !e.is_input(), "{e}");
    }
}
