//! The SWEEP.ron format: the base scenario, the grid axes, the per-case analysis.

use bearing_dynamics::error::excerpt;
use std::path::{Path, PathBuf};

use bearing_dynamics::Scenario;
use bearing_signal::Estimator;
use serde::{Deserialize, Serialize};

use super::error::{self, DefinitionError, Result, SweepError};
use super::node::Leaf;

/// Per-case analysis settings (the `analysis:` field of SWEEP.ron).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AnalysisSpec {
    /// Channel analysed (default `ax`, the paper's vertical acceleration).
    pub channel: String,
    /// Demodulation band `(low_hz, high_hz)`; default none: the full-band envelope of model.md §7.
    pub band: Option<(f64, f64)>,
    /// Sideband families are read around these multiples m of the ball spin frequency f_b,
    /// spacing f_c, orders 1 and 2 (default [1, 2]).
    pub carriers: Vec<usize>,
    /// Line estimator (bearing-signal's `Estimator`; default `WeightedLeastSquares` with a Hann
    /// window, the accurate one; `LeastSquares`, the plain fit, stays an option).
    pub estimator: Estimator,
}

impl Default for AnalysisSpec {
    fn default() -> Self {
        Self {
            channel: "ax".into(),
            band: None,
            carriers: vec![1, 2],
            estimator: Estimator::WeightedLeastSquares {
                window: bearing_signal::Window::Hann,
            },
        }
    }
}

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
    /// Write a labelled data set (default false): each case's **measured** record (its
    /// scenario's `measurement` chain, in g; without one the raw ẍ at `output_rate_hz`) as
    /// `records/case-NNNNNN.npy`, and `records/manifest.ron` with the truth of every record, in
    /// the format `cargo xtask diagnose-benchmark --dir` scores (module
    /// [`records`](crate::records)). The table is unchanged.
    #[serde(default, deserialize_with = "records_flag")]
    pub records: bool,
}

/// `records: true | false`; anything else is refused naming the field.
fn records_flag<'de, D: serde::Deserializer<'de>>(d: D) -> std::result::Result<bool, D::Error> {
    use serde::de::Error;
    bool::deserialize(d).map_err(|e| {
        D::Error::custom(format!(
            "`records` must be true or false (write the labelled records or not): {e}"
        ))
    })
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
    /// Explicit values (numbers, booleans, or strings for names/unit variants); an empty list is
    /// refused.
    #[serde(default)]
    pub values: Option<Vec<ron::Value>>,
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

/// Largest sweep file or base scenario read, bytes.
pub const MAX_TEXT_BYTES: u64 = bearing_dynamics::scenario::MAX_SCENARIO_FILE_BYTES;

/// Largest number of cases of a sweep (the cases are expanded and validated before anything
/// runs, about 2 kB each in memory).
pub const MAX_CASES: usize = 1_000_000;

impl SweepFile {
    /// Reads a sweep file (ron extensions `implicit_some` and `unwrap_variant_newtypes` on;
    /// at most [`MAX_TEXT_BYTES`] are read).
    pub fn load(path: &Path) -> Result<SweepFile> {
        let text = bearing_io::read_text_bounded(path, MAX_TEXT_BYTES).map_err(|source| {
            SweepError::Read {
                what: "sweep file",
                path: path.to_path_buf(),
                source: Box::new(source),
            }
        })?;
        Self::parse(&text).map_err(|e| {
            DefinitionError::Syntax {
                path: Some(path.to_path_buf()),
                message: format!("invalid sweep file: {}: {e}", path.display()),
            }
            .into()
        })
    }

    /// Parses a sweep definition from text (relative paths in it are relative to the directory
    /// [`Grid::build`](super::Grid::build) is given).
    pub fn from_ron_str(text: &str) -> Result<SweepFile> {
        Self::parse(text).map_err(|message| {
            DefinitionError::Syntax {
                path: None,
                message,
            }
            .into()
        })
    }

    fn parse(text: &str) -> std::result::Result<SweepFile, String> {
        // A leading UTF-8 byte-order mark is skipped, as for scenarios.
        let text = bearing_dynamics::error::strip_bom(text);
        bearing_dynamics::error::check_looks_like_ron(text).map_err(|e| e.to_string())?;
        let opts = ron::Options::default()
            .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
            .with_default_extension(ron::extensions::Extensions::UNWRAP_VARIANT_NEWTYPES);
        let file: SweepFile = opts.from_str(text).map_err(|e| {
            format!(
                "line {}, column {}: {}",
                e.span.start.line,
                e.span.start.col,
                bearing_dynamics::error::sanitize_message(&e.code.to_string())
            )
        })?;
        file.check()?;
        Ok(file)
    }

    /// The checks of the file's own fields: `output`, if given, is not empty; no signal channel
    /// is listed twice (it would be two columns of one name in every saved signal).
    fn check(&self) -> std::result::Result<(), String> {
        let ch = &self.signal_channels;
        if let Some((i, c)) = ch.iter().enumerate().find(|(i, c)| ch[..*i].contains(c)) {
            return Err(format!(
                "signal_channels: \"{}\" is listed twice (entry {i})",
                excerpt(c)
            ));
        }
        if self
            .output
            .as_ref()
            .is_some_and(|o| o.as_os_str().is_empty())
        {
            return Err(
                "`output` is empty: give the output directory (`output: \"results\"`) or leave \
                 the field out and pass -o DIR"
                    .into(),
            );
        }
        Ok(())
    }
}

impl Param {
    /// The axis's values, checked.
    pub fn leaves(&self) -> Result<Vec<Leaf>> {
        let name = excerpt(&self.name);
        let given = usize::from(self.values.is_some())
            + usize::from(self.linspace.is_some())
            + usize::from(self.logspace.is_some());
        if given != 1 {
            return Err(error::parameter(
                &self.name,
                format!(
                "grid parameter \"{name}\": give exactly one of `values`, `linspace`, `logspace`"
            ),
            ));
        }
        let values = self.values.as_deref().unwrap_or_default();
        if self.values.is_some() && values.is_empty() {
            return Err(error::parameter(
                &self.name,
                format!(
                "grid parameter \"{name}\": `values` is an empty list (an axis needs at least one \
                 value)"
            ),
            ));
        }
        if values.len() > MAX_CASES {
            return Err(error::parameter(
                &self.name,
                format!(
                "grid parameter \"{name}\": {} values, more than the {MAX_CASES} cases a sweep may \
                 have",
                values.len()
            ),
            ));
        }
        if let Some(s) = self.linspace.or(self.logspace) {
            return self.spaced(s, &name);
        }
        values
            .iter()
            .map(|v| match v {
                ron::Value::Number(n) => {
                    let x = n.into_f64();
                    if x.is_finite() {
                        Ok(Leaf::Number(x))
                    } else {
                        Err(error::parameter(
                            &self.name,
                            format!("grid parameter \"{name}\": value {x} is not finite"),
                        ))
                    }
                }
                ron::Value::Bool(b) => Ok(Leaf::Bool(*b)),
                ron::Value::String(s) => Ok(Leaf::Name(s.clone())),
                other => Err(error::parameter(
                    &self.name,
                    format!(
                        "grid parameter \"{name}\": value {} is not a number, boolean or string",
                        excerpt(&format!("{other:?}"))
                    ),
                )),
            })
            .collect()
    }

    /// The values of a `linspace` or `logspace` axis, checked.
    fn spaced(&self, s: Spacing, name: &str) -> Result<Vec<Leaf>> {
        if s.n > MAX_CASES {
            return Err(error::parameter(
                &self.name,
                format!(
                    "grid parameter \"{name}\": n = {} values, more than the {MAX_CASES} cases a \
                 sweep may have",
                    s.n
                ),
            ));
        }
        if s.n == 0 || !s.start.is_finite() || !s.stop.is_finite() {
            return Err(error::parameter(
                &self.name,
                format!("grid parameter \"{name}\": start and stop must be finite and n >= 1"),
            ));
        }
        let log = self.logspace.is_some();
        if log && !(s.start > 0.0 && s.stop > 0.0) {
            return Err(error::parameter(
                &self.name,
                format!("grid parameter \"{name}\": logspace needs start, stop > 0"),
            ));
        }
        let (a, b) = if log {
            (s.start.ln(), s.stop.ln())
        } else {
            (s.start, s.stop)
        };
        Ok((0..s.n)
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
            .collect())
    }
}
