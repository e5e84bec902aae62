//! The expansion of a sweep's grid into validated cases, in grid order.

use std::path::Path;

use bearing_dynamics::Scenario;

use super::definition::{Base, SweepFile, MAX_CASES};
use super::error::{self, DefinitionError, Result};
use super::node::{to_node, Leaf, Node};
use bearing_dynamics::error::excerpt;
use bearing_io::csv_field;

/// Something that turns a case into the values of its table row.
pub trait CaseRunner: Sync {
    /// Column names after `case` and the parameters.
    fn columns(&self) -> Vec<String>;
    /// A text that changes whenever the analysis changes (enters the case digest).
    fn definition(&self) -> String;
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
    /// Parameter values as written in the table (CSV fields).
    pub params: Vec<String>,
    /// Parameter values.
    pub values: Vec<Leaf>,
    /// Parameter names.
    pub names: Vec<String>,
    /// The case's validated scenario.
    pub scenario: Scenario,
    /// Digest of everything that determines the case's row.
    pub digest: String,
}

impl Case {
    /// `name=value, ...` for messages: numbers short (`-1e60`, not 61 digits), names and text as
    /// short excerpts.
    pub fn describe(&self) -> String {
        describe_values(&self.names, &self.values)
    }
}

/// `name=value, ...` of a case for messages (see [`Case::describe`]).
fn describe_values(names: &[String], values: &[Leaf]) -> String {
    names
        .iter()
        .zip(values)
        .map(|(n, v)| {
            let v = match v {
                Leaf::Number(x) => bearing_kinematics::Num(*x).to_string(),
                other => excerpt(&other.to_string()),
            };
            format!("{}={v}", excerpt(n))
        })
        .collect::<Vec<_>>()
        .join(", ")
}

const RESERVED: &[&str] = &["case"];

/// Refuses an axis whose `path` is the path of an earlier axis (the later one would overwrite
/// it in every case: the first had no effect) or lies inside or around it (`speed` and
/// `speed.outer_rpm`: one overwrites part of the other).
fn check_distinct_path(
    names: &[String],
    paths: &[String],
    p: &super::definition::Param,
) -> Result<()> {
    let inside =
        |a: &str, b: &str| b.len() > a.len() && b.starts_with(a) && b[a.len()..].starts_with('.');
    for (name, path) in names.iter().zip(paths) {
        let what = if *path == p.path {
            "the same `path`"
        } else if inside(path, &p.path) || inside(&p.path, path) {
            "overlapping paths"
        } else {
            continue;
        };
        return Err(error::parameter(
            &p.name,
            format!(
            "grid parameters \"{}\" and \"{}\" set {what} (\"{}\" and \"{}\"): the later would \
             overwrite the earlier in every case; give each scenario field one axis",
            excerpt(name),
            excerpt(&p.name),
            excerpt(path),
            excerpt(&p.path)
        ),
        ));
    }
    Ok(())
}

impl Grid {
    /// Loads the base scenario (a relative `File` path is relative to `base_dir`, the sweep
    /// file's directory) and checks every axis value on it.
    pub fn build(file: &SweepFile, base_dir: &Path) -> Result<Grid> {
        let scenario = match &file.base {
            Base::File(p) => {
                let p = if p.is_absolute() {
                    p.clone()
                } else {
                    base_dir.join(p)
                };
                Scenario::from_ron_file(&p)
                    .map_err(|e| error::base(format!("base scenario of the sweep: {e}")))?
            }
            Base::Inline(s) => {
                s.validate()
                    .map_err(|e| error::base(format!("inline base scenario of the sweep: {e}")))?;
                (**s).clone()
            }
        };
        let base = to_node(&scenario)
            .map_err(|e| error::base(format!("cannot capture the base scenario: {e}")))?;
        let mut names = Vec::new();
        let mut paths = Vec::new();
        let mut axes: Vec<Vec<Leaf>> = Vec::new();
        for p in &file.grid {
            if p.name.is_empty()
                || p.name.contains([',', '"', '\n', '\r'])
                || RESERVED.contains(&p.name.as_str())
            {
                return Err(error::parameter(
                    &p.name,
                    format!(
                        "grid parameter name {:?} is not allowed (it must be non-empty, without \
                     commas or quotes, and not `case`)",
                        excerpt(&p.name)
                    ),
                ));
            }
            if names.contains(&p.name) {
                return Err(error::parameter(
                    &p.name,
                    format!("grid parameter \"{}\" appears twice", excerpt(&p.name)),
                ));
            }
            let leaves = p.leaves()?;
            let so_far = axes
                .iter()
                .map(Vec::len)
                .try_fold(leaves.len(), |acc: usize, n| acc.checked_mul(n));
            if so_far.is_none_or(|n| n > MAX_CASES) {
                return Err(error::too_many_cases(format!(
                    "the grid has more than {MAX_CASES} cases (after parameter {:?}); split it \
                     into several sweeps",
                    p.name
                )));
            }
            check_distinct_path(&names, &paths, p)?;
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
                    .map_err(|e| error::parameter(name, format!("grid parameter {name:?}: {e}")))?;
            }
        }
        Ok(Grid {
            base,
            names,
            paths,
            axes,
        })
    }

    /// The parameter names, in axis order.
    pub fn names(&self) -> &[String] {
        &self.names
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
            Some(n) => Err(error::too_many_cases(format!(
                "the grid has {n} cases ({}), more than the {MAX_CASES} a sweep may have; split \
                 it into several sweeps",
                sizes.join(" x ")
            ))),
            None => Err(error::too_many_cases(format!(
                "the grid has more cases than this machine can count ({}); a sweep may have at \
                 most {MAX_CASES}",
                sizes.join(" x ")
            ))),
        }
    }

    /// The table header: `case`, the parameter names, the runner's columns.
    pub fn header(&self, runner: &dyn CaseRunner) -> String {
        let mut cols = vec!["case".to_owned()];
        cols.extend(self.names.iter().cloned());
        cols.extend(runner.columns());
        cols.join(",")
    }

    /// Every case, validated (an invalid value fails here, before any case runs, as does a
    /// parameter named like one of the runner's columns).
    pub fn cases(&self, runner: &dyn CaseRunner) -> Result<Vec<Case>> {
        let n = self.checked_len()?;
        let columns = runner.columns();
        if let Some(clash) = self.names.iter().find(|n| columns.contains(n)) {
            return Err(error::parameter(
                clash,
                format!("grid parameter name {clash:?} is the name of a result column; rename it"),
            ));
        }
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
            let mut leaves = Vec::with_capacity(self.axes.len());
            for (k, &i) in idx.iter().enumerate() {
                let leaf = &self.axes[k][i];
                node.set_path(&self.paths[k], leaf).map_err(|e| {
                    error::parameter(
                        &self.names[k],
                        format!("grid parameter {:?}: {e}", self.names[k]),
                    )
                })?;
                params.push(csv_field(&leaf.to_string()));
                leaves.push(leaf.clone());
            }
            let text = node.to_ron_unwrapped();
            let describe = describe_values(&self.names, &leaves);
            let scenario = Scenario::from_ron_str(&text).map_err(|e| DefinitionError::Case {
                id,
                message: format!("case {id} ({describe}) is invalid: {e}"),
            })?;
            let digest = super::digest(&[env!("CARGO_PKG_VERSION"), &text, &analysis, &header]);
            out.push(Case {
                id,
                params,
                values: leaves,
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
    use crate::definition::{Param, Spacing};
    use std::path::PathBuf;

    /// The sweep edits scenarios through [`Node`]: every scenario the project ships must survive
    /// capture and re-printing unchanged.
    #[test]
    fn every_fixture_scenario_round_trips_through_the_node_tree() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../bearing-cli");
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
            values: None,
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

    fn definition_error(text: &str) -> String {
        let r = SweepFile::from_ron_str(text).and_then(|f| {
            Grid::build(&f, Path::new("."))?;
            super::super::case::SimAnalysis::new(&f.analysis)?;
            Ok(())
        });
        match r {
            Err(e) => e.to_string(),
            Ok(()) => panic!("accepted: {text}"),
        }
    }

    /// Issue "hostile inputs, second round", items 2, 3, 4 and 10 for sweep definitions.
    #[test]
    fn hostile_definitions_are_refused_with_what_is_wrong() {
        let axis =
            |name: &str, path: &str| format!("(name: \"{name}\", path: \"{path}\", values: [0.5])");
        let sweep = |grid: &[String], extra: &str| {
            format!(
                "(base: Inline(mass_kg: 0.5), grid: [{}]{extra})",
                grid.join(", ")
            )
        };
        // Two axes on one path: the first would have no effect.
        let e = definition_error(&sweep(&[axis("a", "mass_kg"), axis("b", "mass_kg")], ""));
        assert!(
            e.contains("\"a\" and \"b\"") && e.contains("same `path`"),
            "{e}"
        );
        // One path inside another.
        let e = definition_error(&sweep(
            &[axis("a", "speed"), axis("b", "speed.outer_rpm")],
            "",
        ));
        assert!(e.contains("overlapping paths"), "{e}");
        // Distinct paths sharing a prefix of characters are fine.
        let ok = sweep(
            &[axis("a", "speed.outer_rpm"), axis("b", "speed.inner_rpm")],
            "",
        );
        Grid::build(&SweepFile::from_ron_str(&ok).unwrap(), Path::new(".")).unwrap();
        // An empty list of values.
        let e = definition_error(
            "(base: Inline(mass_kg: 0.5), grid: [(name: \"m\", path: \"mass_kg\", values: [])])",
        );
        assert!(e.contains("`values` is an empty list"), "{e}");
        assert!(!e.contains("exactly one"), "{e}");
        // An empty output.
        let e = definition_error("(base: Inline(mass_kg: 0.5), output: \"\")");
        assert!(e.contains("`output` is empty"), "{e}");
        // Duplicate carriers.
        let e = definition_error("(base: Inline(mass_kg: 0.5), analysis: (carriers: [1, 1]))");
        assert!(
            e.contains("analysis.carriers") && e.contains("1 is listed twice"),
            "{e}"
        );
        // Invalid peak-search parameters.
        for (est, field) in [
            (
                "search_half_width_hz: -2.0, resolution_factor: 3.0",
                "search_half_width_hz",
            ),
            (
                "search_half_width_hz: 1e300, resolution_factor: 3.0",
                "search_half_width_hz",
            ),
            (
                "search_half_width_hz: 2.0, resolution_factor: 0.0",
                "resolution_factor",
            ),
        ] {
            let e = definition_error(&format!(
                "(base: Inline(mass_kg: 0.5), analysis: (estimator: PeakSearch(window: Hann, {est})))"
            ));
            assert!(
                e.contains(&format!("estimator.{field}")) && e.len() < 300,
                "{e}"
            );
        }
        // A signal channel listed twice.
        let e = definition_error(
            "(base: Inline(mass_kg: 0.5), signal_channels: [\"t\", \"ax\", \"t\"])",
        );
        assert!(
            e.contains("signal_channels") && e.contains("\"t\" is listed twice"),
            "{e}"
        );
        // A byte-order mark is skipped.
        SweepFile::from_ron_str("\u{feff}(base: Inline(mass_kg: 0.5))").unwrap();
        // A long name or path is quoted short.
        let long = "p".repeat(400);
        let e = definition_error(&sweep(&[axis("a", &long)], ""));
        assert!(e.len() < 400, "{} bytes: {e}", e.len());
    }
}
