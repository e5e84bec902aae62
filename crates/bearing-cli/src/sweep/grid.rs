//! The SWEEP.ron format and the expansion of its grid into cases.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use bearing_dynamics::Scenario;
use serde::Deserialize;

use super::runner::{AnalysisSpec, CaseRunner};
use crate::ronnode::{to_node, Leaf, Node};

/// A sweep definition (see `tests/data/sweep_example.ron`).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepFile {
    /// The base scenario: `File("path.ron")` (relative to the sweep file) or `Inline(...)`.
    pub base: Base,
    /// Output directory, relative to the sweep file (overridden by `-o`).
    #[serde(default)]
    pub output: Option<PathBuf>,
    /// The grid axes; cases are their Cartesian product, the first axis varying slowest.
    #[serde(default)]
    pub grid: Vec<Param>,
    /// What to compute per case.
    #[serde(default)]
    pub analysis: AnalysisSpec,
    /// Write each case's signal to OUT/signals/ (also `--save-signals`).
    #[serde(default)]
    pub save_signals: bool,
    /// Channels of the saved signals (default t, ax, ay).
    #[serde(default = "default_signal_channels")]
    pub signal_channels: Vec<String>,
}

fn default_signal_channels() -> Vec<String> {
    vec!["t".into(), "ax".into(), "ay".into()]
}

/// Where the base scenario comes from.
#[derive(Debug, Deserialize)]
pub enum Base {
    /// A scenario file, relative to the sweep file.
    File(PathBuf),
    /// A scenario written inside the sweep file.
    Inline(Box<Scenario>),
}

/// One grid axis.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Param {
    /// Column name in the results table.
    pub name: String,
    /// Dotted path of the scenario field, e.g. `faults.0.stiffness_change` (list items by index,
    /// enum variants entered transparently).
    pub path: String,
    /// Explicit values (numbers, booleans, or strings for names/unit variants).
    #[serde(default)]
    pub values: Vec<ron::Value>,
    /// Or `linspace: (start: A, stop: B, n: N)`: N evenly spaced values, both ends included.
    #[serde(default)]
    pub linspace: Option<Spacing>,
    /// Or `logspace: (start: A, stop: B, n: N)`: N log-spaced values from A to B (A, B > 0).
    #[serde(default)]
    pub logspace: Option<Spacing>,
}

/// Evenly (or log-evenly) spaced values.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spacing {
    /// First value.
    pub start: f64,
    /// Last value.
    pub stop: f64,
    /// Number of values (≥ 1).
    pub n: usize,
}

/// Largest number of cases of a sweep (the cases are expanded and validated before anything
/// runs, about 2 kB each in memory).
pub const MAX_CASES: usize = 1_000_000;

impl SweepFile {
    /// Reads a sweep file (ron extensions `implicit_some` and `unwrap_variant_newtypes` on;
    /// at most [`crate::io::MAX_TEXT_BYTES`] are read).
    pub fn load(path: &Path) -> Result<SweepFile> {
        let opts = ron::Options::default()
            .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
            .with_default_extension(ron::extensions::Extensions::UNWRAP_VARIANT_NEWTYPES);
        crate::io::ron_file(path, "sweep file", &opts).context("invalid sweep file")
    }

    /// Parses a sweep definition from text (for tests and fuzzing; `load` reads a file).
    pub fn from_ron_str(text: &str) -> Result<SweepFile> {
        bearing_dynamics::error::check_looks_like_ron(text)?;
        let opts = ron::Options::default()
            .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
            .with_default_extension(ron::extensions::Extensions::UNWRAP_VARIANT_NEWTYPES);
        opts.from_str(text).map_err(|e| {
            anyhow::anyhow!(
                "line {}, column {}: {}",
                e.span.start.line,
                e.span.start.col,
                bearing_dynamics::error::sanitize_message(&e.code.to_string())
            )
        })
    }
}

impl Param {
    fn leaves(&self) -> Result<Vec<Leaf>> {
        let given = usize::from(!self.values.is_empty())
            + usize::from(self.linspace.is_some())
            + usize::from(self.logspace.is_some());
        if given != 1 {
            bail!(
                "grid parameter {:?}: give exactly one of `values`, `linspace`, `logspace`",
                self.name
            );
        }
        if self.values.len() > MAX_CASES {
            bail!(
                "grid parameter {:?}: {} values, more than the {MAX_CASES} cases a sweep may have",
                self.name,
                self.values.len()
            );
        }
        if let Some(s) = self.linspace.or(self.logspace) {
            if s.n > MAX_CASES {
                bail!(
                    "grid parameter {:?}: n = {} values, more than the {MAX_CASES} cases a sweep \
                     may have",
                    self.name,
                    s.n
                );
            }
            if s.n == 0 || !s.start.is_finite() || !s.stop.is_finite() {
                bail!(
                    "grid parameter {:?}: start and stop must be finite and n >= 1",
                    self.name
                );
            }
            let log = self.logspace.is_some();
            if log && !(s.start > 0.0 && s.stop > 0.0) {
                bail!(
                    "grid parameter {:?}: logspace needs start, stop > 0",
                    self.name
                );
            }
            let (a, b) = if log {
                (s.start.ln(), s.stop.ln())
            } else {
                (s.start, s.stop)
            };
            return Ok((0..s.n)
                .map(|i| {
                    let u = if s.n == 1 {
                        a
                    } else if i + 1 == s.n {
                        b
                    } else {
                        a + (b - a) * i as f64 / (s.n - 1) as f64
                    };
                    Leaf::Number(if log {
                        if i == 0 {
                            s.start
                        } else if i + 1 == s.n {
                            s.stop
                        } else {
                            u.exp()
                        }
                    } else {
                        u
                    })
                })
                .collect());
        }
        self.values
            .iter()
            .map(|v| match v {
                ron::Value::Number(n) => {
                    let x = n.into_f64();
                    if x.is_finite() {
                        Ok(Leaf::Number(x))
                    } else {
                        bail!("grid parameter {:?}: value {x} is not finite", self.name)
                    }
                }
                ron::Value::Bool(b) => Ok(Leaf::Bool(*b)),
                ron::Value::String(s) => Ok(Leaf::Name(s.clone())),
                other => bail!(
                    "grid parameter {:?}: value {other:?} is not a number, boolean or string",
                    self.name
                ),
            })
            .collect()
    }
}

/// The expanded grid definition.
pub struct Grid {
    base: Node,
    names: Vec<String>,
    paths: Vec<String>,
    axes: Vec<Vec<Leaf>>,
}

/// One case of the grid.
#[derive(Debug, Clone)]
pub struct Case {
    /// Case id: position in grid order (first parameter slowest), 0-based.
    pub id: usize,
    /// Parameter values as written in the table.
    pub params: Vec<String>,
    /// Parameter names.
    pub names: Vec<String>,
    /// The case's validated scenario.
    pub scenario: Scenario,
    /// Digest of everything that determines the case's row.
    pub digest: String,
}

impl Case {
    /// `name=value, ...` for messages.
    pub fn describe(&self) -> String {
        self.names
            .iter()
            .zip(&self.params)
            .map(|(n, v)| format!("{n}={v}"))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

const RESERVED: &[&str] = &["case"];

impl Grid {
    /// Loads the base scenario and checks the axes.
    pub fn build(file: &SweepFile, sweep_path: &Path) -> Result<Grid> {
        let scenario = match &file.base {
            Base::File(p) => {
                let p = if p.is_absolute() {
                    p.clone()
                } else {
                    sweep_path
                        .parent()
                        .unwrap_or_else(|| Path::new("."))
                        .join(p)
                };
                Scenario::from_ron_file(&p).context("base scenario of the sweep")?
            }
            Base::Inline(s) => {
                s.validate().context("inline base scenario of the sweep")?;
                (**s).clone()
            }
        };
        let base = to_node(&scenario)
            .map_err(|e| anyhow::anyhow!("cannot capture the base scenario: {e}"))?;
        let mut names = Vec::new();
        let mut paths = Vec::new();
        let mut axes: Vec<Vec<Leaf>> = Vec::new();
        for p in &file.grid {
            if p.name.is_empty()
                || p.name.contains([',', '"', '\n', '\r'])
                || RESERVED.contains(&p.name.as_str())
            {
                bail!(
                    "grid parameter name {:?} is not allowed (it must be non-empty, without \
                     commas or quotes, and not `case`)",
                    crate::io::excerpt(&p.name)
                );
            }
            if names.contains(&p.name) {
                bail!("grid parameter {:?} appears twice", p.name);
            }
            let leaves = p.leaves()?;
            let so_far = axes
                .iter()
                .map(Vec::len)
                .try_fold(leaves.len(), |acc: usize, n| acc.checked_mul(n));
            if so_far.is_none_or(|n| n > MAX_CASES) {
                bail!(
                    "the grid has more than {MAX_CASES} cases (after parameter {:?}); split it \
                     into several sweeps",
                    p.name
                );
            }
            names.push(p.name.clone());
            paths.push(p.path.clone());
            axes.push(leaves);
        }
        // Check each path and value on the base scenario now, before anything runs.
        for ((name, path), leaves) in names.iter().zip(&paths).zip(&axes) {
            for leaf in leaves {
                let mut probe = base.clone();
                probe
                    .set_path(path, leaf)
                    .map_err(|e| anyhow::anyhow!("grid parameter {name:?}: {e}"))?;
            }
        }
        Ok(Grid {
            base,
            names,
            paths,
            axes,
        })
    }

    /// Number of cases (the product of the axis lengths, checked: `None` on overflow).
    pub fn n_cases(&self) -> Option<usize> {
        self.axes
            .iter()
            .try_fold(1usize, |acc, a| acc.checked_mul(a.len()))
    }

    /// Checks the number of cases against [`MAX_CASES`] before anything is expanded.
    fn checked_len(&self) -> Result<usize> {
        let sizes: Vec<String> = self.axes.iter().map(|a| a.len().to_string()).collect();
        match self.n_cases() {
            Some(n) if n <= MAX_CASES => Ok(n),
            Some(n) => bail!(
                "the grid has {n} cases ({}), more than the {MAX_CASES} a sweep may have; \
                 split it into several sweeps",
                sizes.join(" x ")
            ),
            None => bail!(
                "the grid has more cases than this machine can count ({}); a sweep may have \
                 at most {MAX_CASES}",
                sizes.join(" x ")
            ),
        }
    }

    /// The table header: `case`, the parameter names, the runner's columns.
    pub fn header(&self, runner: &dyn CaseRunner) -> String {
        let mut cols = vec!["case".to_owned()];
        cols.extend(self.names.iter().cloned());
        cols.extend(runner.columns());
        cols.join(",")
    }

    /// Every case, validated (an invalid value fails here, before any case runs).
    pub fn cases(&self, runner: &dyn CaseRunner) -> Result<Vec<Case>> {
        let n = self.checked_len()?;
        let header = self.header(runner);
        let analysis = runner.definition();
        let mut out = Vec::with_capacity(n);
        for id in 0..n {
            // Mixed-radix digits, the last axis fastest.
            let mut rem = id;
            let mut idx = vec![0; self.axes.len()];
            for (k, axis) in self.axes.iter().enumerate().rev() {
                idx[k] = rem % axis.len();
                rem /= axis.len();
            }
            let mut node = self.base.clone();
            let mut params = Vec::with_capacity(self.axes.len());
            for (k, &i) in idx.iter().enumerate() {
                let leaf = &self.axes[k][i];
                node.set_path(&self.paths[k], leaf)
                    .map_err(|e| anyhow::anyhow!("grid parameter {:?}: {e}", self.names[k]))?;
                params.push(crate::output::csv_field(&leaf.to_string()));
            }
            let text = node.to_ron_unwrapped();
            let describe = self
                .names
                .iter()
                .zip(&params)
                .map(|(n, v)| format!("{n}={v}"))
                .collect::<Vec<_>>()
                .join(", ");
            let scenario = Scenario::from_ron_str(&text)
                .with_context(|| format!("case {id} ({describe}) is invalid"))?;
            let digest = super::digest(&[env!("CARGO_PKG_VERSION"), &text, &analysis, &header]);
            out.push(Case {
                id,
                params,
                names: self.names.clone(),
                scenario,
                digest,
            });
        }
        Ok(out)
    }

    /// Digest of the whole sweep.
    pub fn sweep_digest(&self, cases: &[Case]) -> String {
        let n = cases.len().to_string();
        let mut parts: Vec<&str> = vec![&n];
        parts.extend(cases.iter().map(|c| c.digest.as_str()));
        super::digest(&parts)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The sweep edits scenarios through [`Node`]: every scenario the project ships must survive
    /// capture and re-printing unchanged.
    #[test]
    fn every_fixture_scenario_round_trips_through_the_node_tree() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let mut files: Vec<PathBuf> = std::fs::read_dir(root.join("../../fixtures/scenarios"))
            .map(|rd| rd.filter_map(|e| e.ok()).map(|e| e.path()).collect())
            .unwrap_or_default();
        files.push(root.join("tests/data/short_light_load.ron"));
        let mut n = 0;
        for f in files
            .iter()
            .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        {
            let s = Scenario::from_ron_file(f).unwrap();
            let text = to_node(&s).unwrap().to_ron_unwrapped();
            let back = Scenario::from_ron_str(&text)
                .unwrap_or_else(|e| panic!("{}: {e}\n{text}", f.display()));
            assert_eq!(back, s, "{}", f.display());
            n += 1;
        }
        assert!(n >= 1);
    }

    #[test]
    fn linspace_and_logspace_hit_their_ends_exactly() {
        let p = |lin: bool| Param {
            name: "a".into(),
            path: "mass_kg".into(),
            values: vec![],
            linspace: lin.then_some(Spacing {
                start: 0.1,
                stop: 0.3,
                n: 3,
            }),
            logspace: (!lin).then_some(Spacing {
                start: 1.0,
                stop: 100.0,
                n: 3,
            }),
        };
        assert_eq!(
            p(true).leaves().unwrap(),
            vec![Leaf::Number(0.1), Leaf::Number(0.2), Leaf::Number(0.3)]
        );
        let log = p(false).leaves().unwrap();
        assert_eq!(log[0], Leaf::Number(1.0));
        assert_eq!(log[2], Leaf::Number(100.0));
        let Leaf::Number(mid) = log[1] else { panic!() };
        assert!((mid - 10.0).abs() < 1e-12);
    }
}
