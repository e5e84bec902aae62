//! Golden spectra: reference results of the `--quick` configuration, one RON file per experiment
//! in `fixtures/golden/<experiment>.ron`.
//!
//! # Format (version 1)
//!
//! ```text
//! GoldenFile(
//!     format: 1,
//!     experiment: "fig08_09",
//!     configuration: "quick",          // goldens are always of the --quick configuration
//!     tolerances: (line_rel: 1e-6, spectrum_rel_of_max: 1e-6, scalar_rel: 1e-6, abs_floor: 1e-12),
//!     data: (
//!         spectra: [ (name: "light_100N", lines: [(label: "f_b", freq_hz: 142.5, amplitude: 0.12)],
//!                     decimated: (f_start_hz: 0.0, df_hz: 5.0, values: [...])) ],
//!         scalars: [ (name: "rms_m_s2", value: 1.23) ],
//!     ),
//! )
//! ```
//!
//! * `lines`: envelope-spectrum line amplitudes read by the experiment's estimator at the named
//!   frequencies; compared with relative tolerance `line_rel`:
//!   |a − e| ≤ line_rel·max(|e|, largest line of the spectrum) + abs_floor.
//! * `decimated`: the envelope spectrum reduced to blocks of width `df_hz` (maximum of each block,
//!   so peaks survive); compared with `|a − e| ≤ spectrum_rel_of_max · max|e| + abs_floor`.
//! * `scalars`: other numbers (RMS, sideband ratios …), relative tolerance `scalar_rel`.
//!
//! Frequencies must match to `line_rel` relative as well. Structural differences (a spectrum or
//! line present in one side only, a different length) are reported as such.
//! The tolerances are tight on purpose: the simulation is deterministic, so a golden difference
//! means the model, the integrator or the analysis changed. Rewrite goldens with `cargo xtask bless`.

use crate::error::ValidationError;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::Path;

/// Current file format version.
pub const FORMAT_VERSION: u32 = 1;

/// Tolerances of a comparison.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Tolerances {
    /// Relative tolerance on line frequencies and amplitudes.
    pub line_rel: f64,
    /// Tolerance on decimated spectrum values, relative to the spectrum's maximum.
    pub spectrum_rel_of_max: f64,
    /// Relative tolerance on scalars.
    pub scalar_rel: f64,
    /// Absolute floor added to every tolerance.
    pub abs_floor: f64,
}

impl Default for Tolerances {
    fn default() -> Self {
        Self {
            line_rel: 1e-6,
            spectrum_rel_of_max: 1e-6,
            scalar_rel: 1e-6,
            abs_floor: 1e-12,
        }
    }
}

/// One spectral line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GoldenLine {
    /// Label, e.g. `f_b - 2f_c`.
    pub label: String,
    /// Frequency (Hz).
    pub freq_hz: f64,
    /// Amplitude (unit of the spectrum).
    pub amplitude: f64,
}

/// A spectrum reduced to block maxima.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DecimatedSpectrum {
    /// Start of the first block (Hz).
    pub f_start_hz: f64,
    /// Block width (Hz).
    pub df_hz: f64,
    /// Block maxima.
    pub values: Vec<f64>,
}

impl DecimatedSpectrum {
    /// Reduces a spectrum (`amp[k]` at `k·df_in`) to `n_blocks` blocks covering `[0, f_max_hz)`.
    pub fn from_spectrum(df_in_hz: f64, amp: &[f64], f_max_hz: f64, n_blocks: usize) -> Self {
        let n_blocks = n_blocks.max(1);
        let df = f_max_hz / n_blocks as f64;
        let mut values = vec![0.0f64; n_blocks];
        for (k, &a) in amp.iter().enumerate() {
            let f = k as f64 * df_in_hz;
            if f >= f_max_hz {
                break;
            }
            let b = ((f / df) as usize).min(n_blocks - 1);
            values[b] = values[b].max(a);
        }
        Self {
            f_start_hz: 0.0,
            df_hz: df,
            values,
        }
    }
}

/// One named spectrum of an experiment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GoldenSpectrum {
    /// Name (scenario label).
    pub name: String,
    /// Line amplitudes.
    pub lines: Vec<GoldenLine>,
    /// Decimated spectrum.
    pub decimated: DecimatedSpectrum,
}

/// A named number.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GoldenScalar {
    /// Name, with unit where it has one.
    pub name: String,
    /// Value.
    pub value: f64,
}

/// The data an experiment contributes to its golden file.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct GoldenData {
    /// Spectra.
    pub spectra: Vec<GoldenSpectrum>,
    /// Scalars.
    pub scalars: Vec<GoldenScalar>,
}

impl GoldenData {
    /// Adds a scalar.
    pub fn scalar(&mut self, name: impl Into<String>, value: f64) {
        self.scalars.push(GoldenScalar {
            name: name.into(),
            value,
        });
    }
    /// True when there is nothing to compare.
    pub fn is_empty(&self) -> bool {
        self.spectra.is_empty() && self.scalars.is_empty()
    }
}

/// A golden file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GoldenFile {
    /// Format version ([`FORMAT_VERSION`]).
    pub format: u32,
    /// Experiment id.
    pub experiment: String,
    /// Configuration the data were produced with (`quick`).
    pub configuration: String,
    /// Tolerances used when comparing against this file.
    pub tolerances: Tolerances,
    /// The data.
    pub data: GoldenData,
}

impl GoldenFile {
    /// Wraps data with the default tolerances.
    pub fn new(experiment: &str, configuration: &str, data: GoldenData) -> Self {
        Self {
            format: FORMAT_VERSION,
            experiment: experiment.into(),
            configuration: configuration.into(),
            tolerances: Tolerances::default(),
            data,
        }
    }
    /// Serialises to pretty RON with a header comment.
    pub fn to_ron(&self) -> Result<String, ValidationError> {
        let body = ron::ser::to_string_pretty(self, ron::ser::PrettyConfig::new().depth_limit(5))
            .map_err(|e| ValidationError::Serialize {
            what: format!("golden {}", self.experiment),
            source: Box::new(e),
        })?;
        Ok(format!(
            "// Golden results of experiment `{}` ({} configuration). Written by `cargo xtask bless`;\n\
             // compared by `cargo xtask reproduce --check` and crates/bearing-validation/tests.\n\
             // Format: see bearing_validation::golden.\n{body}\n",
            self.experiment, self.configuration
        ))
    }
    /// Reads a golden file.
    pub fn read(path: &Path) -> Result<Self, ValidationError> {
        let text = std::fs::read_to_string(path).map_err(|e| ValidationError::Io {
            path: path.to_path_buf(),
            source: e,
        })?;
        ron::from_str(&text).map_err(|e| ValidationError::Parse {
            path: path.to_path_buf(),
            source: Box::new(e),
        })
    }
}

/// One difference found by [`compare`].
#[derive(Debug, Clone, PartialEq)]
pub enum Difference {
    /// A value differs beyond tolerance.
    Value {
        /// Where, e.g. `spectra["light"].lines["f_b"].amplitude`.
        path: String,
        /// Golden value.
        expected: f64,
        /// Value of this run.
        actual: f64,
        /// Allowed absolute difference.
        allowed: f64,
    },
    /// Present in the golden file only.
    Missing(String),
    /// Present in this run only.
    Extra(String),
    /// Lengths differ.
    Length {
        /// Where.
        path: String,
        /// Golden length.
        expected: usize,
        /// Length in this run.
        actual: usize,
    },
    /// Metadata (format, configuration) differ.
    Meta(String),
}

impl fmt::Display for Difference {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Difference::Value {
                path,
                expected,
                actual,
                allowed,
            } => {
                let rel = if *expected != 0.0 {
                    (actual - expected) / expected.abs()
                } else {
                    f64::INFINITY
                };
                write!(
                    f,
                    "{path}: golden {expected:.9e}, now {actual:.9e} (diff {:.3e}, rel {rel:+.3e}, allowed ±{allowed:.3e})",
                    actual - expected
                )
            }
            Difference::Missing(p) => write!(f, "{p}: in the golden file, missing from this run"),
            Difference::Extra(p) => write!(f, "{p}: new in this run, not in the golden file"),
            Difference::Length {
                path,
                expected,
                actual,
            } => {
                write!(f, "{path}: golden has {expected} values, this run {actual}")
            }
            Difference::Meta(m) => write!(f, "{m}"),
        }
    }
}

fn check(out: &mut Vec<Difference>, path: String, e: f64, a: f64, allowed: f64) {
    let same = (e.is_nan() && a.is_nan()) || e == a || (a - e).abs() <= allowed;
    if !same {
        out.push(Difference::Value {
            path,
            expected: e,
            actual: a,
            allowed,
        });
    }
}

/// Compares a run's data against a golden file; empty result = equal within tolerance.
pub fn compare(golden: &GoldenFile, actual: &GoldenData) -> Vec<Difference> {
    let t = golden.tolerances;
    let mut out = Vec::new();
    if golden.format != FORMAT_VERSION {
        out.push(Difference::Meta(format!(
            "golden format {} (this build writes {FORMAT_VERSION})",
            golden.format
        )));
    }
    for g in &golden.data.spectra {
        let Some(a) = actual.spectra.iter().find(|s| s.name == g.name) else {
            out.push(Difference::Missing(format!("spectra[\"{}\"]", g.name)));
            continue;
        };
        compare_lines(&mut out, &t, g, a);
        compare_decimated(&mut out, &t, g, a);
    }
    for a in &actual.spectra {
        if !golden.data.spectra.iter().any(|s| s.name == a.name) {
            out.push(Difference::Extra(format!("spectra[\"{}\"]", a.name)));
        }
    }
    compare_scalars(&mut out, &t, &golden.data.scalars, &actual.scalars);
    out
}

/// The lines of spectrum `a` against those of its golden `g`: amplitudes relative to the line,
/// with a floor relative to the spectrum's largest line (tiny lines carry round-off of the large
/// ones).
fn compare_lines(
    out: &mut Vec<Difference>,
    t: &Tolerances,
    g: &GoldenSpectrum,
    a: &GoldenSpectrum,
) {
    let line_max = g.lines.iter().fold(0.0f64, |m, l| m.max(l.amplitude.abs()));
    for gl in &g.lines {
        let p = format!("spectra[\"{}\"].lines[\"{}\"]", g.name, gl.label);
        match a.lines.iter().find(|l| l.label == gl.label) {
            None => out.push(Difference::Missing(p)),
            Some(al) => {
                check(
                    out,
                    format!("{p}.freq_hz"),
                    gl.freq_hz,
                    al.freq_hz,
                    t.line_rel * gl.freq_hz.abs() + t.abs_floor,
                );
                check(
                    out,
                    format!("{p}.amplitude"),
                    gl.amplitude,
                    al.amplitude,
                    t.line_rel * gl.amplitude.abs().max(line_max) + t.abs_floor,
                );
            }
        }
    }
    for al in &a.lines {
        if !g.lines.iter().any(|l| l.label == al.label) {
            out.push(Difference::Extra(format!(
                "spectra[\"{}\"].lines[\"{}\"]",
                g.name, al.label
            )));
        }
    }
}

/// The decimated spectrum of `a` against that of its golden `g`, relative to the golden's largest
/// value.
fn compare_decimated(
    out: &mut Vec<Difference>,
    t: &Tolerances,
    g: &GoldenSpectrum,
    a: &GoldenSpectrum,
) {
    let (gd, ad) = (&g.decimated, &a.decimated);
    let p = format!("spectra[\"{}\"].decimated", g.name);
    check(
        out,
        format!("{p}.df_hz"),
        gd.df_hz,
        ad.df_hz,
        t.line_rel * gd.df_hz.abs() + t.abs_floor,
    );
    if gd.values.len() != ad.values.len() {
        out.push(Difference::Length {
            path: format!("{p}.values"),
            expected: gd.values.len(),
            actual: ad.values.len(),
        });
        return;
    }
    let max = gd.values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let allowed = t.spectrum_rel_of_max * max + t.abs_floor;
    for (i, (e, a)) in gd.values.iter().zip(&ad.values).enumerate() {
        check(
            out,
            format!(
                "{p}.values[{i}] ({:.1} Hz)",
                gd.f_start_hz + (i as f64 + 0.5) * gd.df_hz
            ),
            *e,
            *a,
            allowed,
        );
    }
}

/// The scalars of a run against the golden ones, each relative to its golden value.
fn compare_scalars(
    out: &mut Vec<Difference>,
    t: &Tolerances,
    golden: &[GoldenScalar],
    actual: &[GoldenScalar],
) {
    for g in golden {
        let p = format!("scalars[\"{}\"]", g.name);
        match actual.iter().find(|s| s.name == g.name) {
            None => out.push(Difference::Missing(p)),
            Some(a) => check(
                out,
                p,
                g.value,
                a.value,
                t.scalar_rel * g.value.abs() + t.abs_floor,
            ),
        }
    }
    for a in actual {
        if !golden.iter().any(|s| s.name == a.name) {
            out.push(Difference::Extra(format!("scalars[\"{}\"]", a.name)));
        }
    }
}

/// Renders differences as a readable diff (at most `max_lines` entries, then a count).
pub fn render_diff(experiment: &str, diffs: &[Difference], max_lines: usize) -> String {
    let mut s = format!(
        "golden mismatch in `{experiment}`: {} difference(s)\n",
        diffs.len()
    );
    for d in diffs.iter().take(max_lines) {
        s.push_str("  - ");
        s.push_str(&d.to_string());
        s.push('\n');
    }
    if diffs.len() > max_lines {
        s.push_str(&format!("  … and {} more\n", diffs.len() - max_lines));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> GoldenData {
        GoldenData {
            spectra: vec![GoldenSpectrum {
                name: "s".into(),
                lines: vec![GoldenLine {
                    label: "f_b".into(),
                    freq_hz: 142.5,
                    amplitude: 0.25,
                }],
                decimated: DecimatedSpectrum::from_spectrum(
                    0.5,
                    &[0.0, 1.0, 0.2, 0.1, 3.0, 0.0],
                    3.0,
                    3,
                ),
            }],
            scalars: vec![GoldenScalar {
                name: "rms".into(),
                value: 2.0,
            }],
        }
    }

    #[test]
    fn decimation_keeps_block_maxima() {
        let d = DecimatedSpectrum::from_spectrum(0.5, &[0.0, 1.0, 0.2, 0.1, 3.0, 0.0], 3.0, 3);
        assert_eq!(d.df_hz, 1.0);
        assert_eq!(d.values, vec![1.0, 0.2, 3.0]);
    }

    #[test]
    fn equal_data_has_no_difference_and_round_trips() {
        let g = GoldenFile::new("x", "quick", sample());
        let text = g.to_ron().unwrap();
        let back: GoldenFile = ron::from_str(&text).unwrap();
        assert_eq!(back, g);
        assert!(compare(&back, &sample()).is_empty());
    }

    #[test]
    fn perturbation_beyond_tolerance_is_reported_readably() {
        let g = GoldenFile::new("x", "quick", sample());
        let mut a = sample();
        a.spectra[0].lines[0].amplitude *= 1.0 + 2e-6;
        a.scalars[0].value *= 1.0 + 5e-7; // within 1e-6
        a.scalars.push(GoldenScalar {
            name: "new".into(),
            value: 1.0,
        });
        let d = compare(&g, &a);
        assert_eq!(d.len(), 2, "{d:?}");
        let txt = render_diff("x", &d, 10);
        assert!(txt.contains("spectra[\"s\"].lines[\"f_b\"].amplitude"));
        assert!(txt.contains("new in this run"));
    }
}
