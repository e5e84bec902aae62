//! What a sweep computes for each case: simulate, then statistics, envelope lines and sideband
//! ratios of one channel.

use std::path::Path;

use anyhow::{Context, Result};
use bearing_signal::{same_line, Band, Estimator, SpectrumAnalyzer};
use serde::{Deserialize, Serialize};

use super::grid::{Case, SweepFile};
use crate::io::{self, format_f64};
use crate::simulate::{parse_channels, run_channels, Channel};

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
    /// Line estimator (bearing-signal's `Estimator`; default `LeastSquares`).
    pub estimator: Estimator,
}

impl Default for AnalysisSpec {
    fn default() -> Self {
        Self {
            channel: "ax".into(),
            band: None,
            carriers: vec![1, 2],
            estimator: Estimator::LeastSquares,
        }
    }
}

/// Something that turns a case into the values of its table row.
pub trait CaseRunner: Sync {
    /// Column names after `case` and the parameters.
    fn columns(&self) -> Vec<String>;
    /// A text that changes whenever the analysis changes (enters the case digest).
    fn definition(&self) -> String;
    /// Runs one case; writes its signal to `signal_path` if given.
    fn run(&self, case: &Case, signal_path: Option<&Path>) -> Result<Vec<String>>;
}

/// The simulation runner.
pub struct SimRunner {
    analysis: AnalysisSpec,
    save_signals: bool,
    signal_channels: Vec<String>,
    /// Cases in which an estimate failed (written as `nan`).
    failed_estimates: std::sync::atomic::AtomicUsize,
}

/// Short name of an estimator for the table.
pub fn estimator_name(e: &Estimator) -> String {
    match e {
        Estimator::LeastSquares => "least-squares".into(),
        Estimator::WeightedLeastSquares { window } => format!("least-squares({window:?}-weighted)"),
        Estimator::PeakSearch {
            window,
            search_half_width_hz,
            resolution_factor,
        } => {
            format!("peak-search({window:?} +-{search_half_width_hz:.3} Hz k={resolution_factor})")
        }
    }
}

impl SimRunner {
    /// From a sweep file.
    pub fn new(file: &SweepFile, save_signals: bool) -> Result<Self> {
        let a = &file.analysis;
        if let Some((lo, hi)) = a.band {
            Band::new(lo, hi).context("analysis.band")?;
        }
        if a.carriers.contains(&0) {
            anyhow::bail!("analysis.carriers: multiples of f_b must be >= 1");
        }
        Ok(Self {
            analysis: a.clone(),
            save_signals,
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

    /// Number of channels of a saved signal.
    pub fn signal_channel_count(&self) -> usize {
        self.signal_channels.len()
    }
}

/// `context` without the lines that lie within `min_gap_hz` of one of `lines` or of a context
/// line kept before them (a duplicate or an unresolvable neighbour makes the least-squares model
/// singular; such a neighbour still shows up as the estimate's unresolved flag when it is a target).
pub fn context_without(context: &[f64], lines: &[f64], min_gap_hz: f64) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::new();
    for &c in context {
        let clear = |l: &f64| !same_line(*l, c) && (l - c).abs() >= min_gap_hz;
        if c > 0.0 && lines.iter().all(clear) && out.iter().all(clear) {
            out.push(c);
        }
    }
    out
}

impl CaseRunner for SimRunner {
    fn columns(&self) -> Vec<String> {
        let mut c: Vec<String> = [
            "rms",
            "peak",
            "kurtosis",
            "A_fc",
            "A_fb",
            "A_2fb",
            "A_fvc",
            "lines_resolved",
        ]
        .iter()
        .map(|s| (*s).to_owned())
        .collect();
        for m in &self.analysis.carriers {
            let f = if *m == 1 {
                "fb".to_owned()
            } else {
                format!("{m}fb")
            };
            for suffix in ["-2fc", "-fc", "+fc", "+2fc"] {
                c.push(format!("A_{f}{suffix}"));
            }
            c.push(format!("R_L_{f}"));
            c.push(format!("R_U_{f}"));
            c.push(format!("resolved_{f}"));
        }
        c.push("estimator".into());
        c
    }

    fn definition(&self) -> String {
        format!(
            "{}|{:?}|{:?}",
            ron::to_string(&self.analysis).unwrap_or_default(),
            self.save_signals,
            self.signal_channels
        )
    }

    fn run(&self, case: &Case, signal_path: Option<&Path>) -> Result<Vec<String>> {
        let mut scenario = case.scenario.clone();
        let mut names = vec![self.analysis.channel.clone()];
        if signal_path.is_some() {
            names.extend(
                self.signal_channels
                    .iter()
                    .filter(|c| **c != self.analysis.channel)
                    .cloned(),
            );
        }
        let channels = parse_channels(&names, &mut scenario).context("analysis.channel")?;
        let (table, summary) = run_channels(&scenario, &channels, None)?;
        if let Some(p) = signal_path {
            let keep: Vec<Channel> = parse_channels(&self.signal_channels, &mut scenario.clone())?;
            let sub = io::Table {
                names: keep.iter().map(Channel::name).collect(),
                columns: keep
                    .iter()
                    .map(|k| {
                        let i = channels.iter().position(|c| c == k).unwrap_or(0);
                        table.columns[i].clone()
                    })
                    .collect(),
            };
            io::write_atomic(p, &io::npy_bytes(&sub)?)?;
        }
        let x = &table.columns[0];
        let fs = scenario.output_rate_hz;
        let st = bearing_signal::statistics(x).context("statistics of the signal")?;
        let mut out = vec![
            format_f64(st.rms),
            format_f64(st.peak),
            format_f64(st.kurtosis.unwrap_or(f64::NAN)),
        ];
        // Envelope of the mean-removed signal (model.md §7).
        let mean = st.mean;
        let centred: Vec<f64> = x.iter().map(|v| v - mean).collect();
        let band = match self.analysis.band {
            Some((lo, hi)) => Some(Band::new(lo, hi)?),
            None => None,
        };
        let mut analyzer = SpectrumAnalyzer::new();
        let env = analyzer
            .envelope(&centred, fs, band.as_ref())
            .context("envelope")?;
        let fr = summary.frequencies;
        let (fc, fb, fvc) = (fr.cage_hz, fr.ball_spin_hz, fr.varying_compliance_hz);
        let nyq = 0.5 * fs;
        // Context: cage harmonics, f_VC, the ball-spin harmonics and their first two sidebands.
        let mut known: Vec<f64> = (1..=4).map(|k| k as f64 * fc).collect();
        known.push(fvc);
        for m in 1..=3 {
            for k in -2i32..=2 {
                known.push(m as f64 * fb + f64::from(k) * fc);
            }
        }
        known.retain(|f| *f > 0.0 && *f < nyq);
        let est = &self.analysis.estimator;
        let mut failed = false;
        let gap = match est {
            Estimator::LeastSquares | Estimator::WeightedLeastSquares { .. } => {
                est.resolution_limit_hz(env.len(), fs)
            }
            Estimator::PeakSearch { .. } => 0.0,
        };
        let main = [fc, fb, 2.0 * fb, fvc];
        let mut uniq: Vec<f64> = Vec::new();
        for f in main {
            if !uniq.iter().any(|&u| same_line(u, f)) {
                uniq.push(f);
            }
        }
        match analyzer.estimate_lines(&env, fs, &uniq, &context_without(&known, &uniq, gap), est) {
            Ok(fit) => {
                for f in main {
                    let a = fit
                        .lines
                        .iter()
                        .find(|l| same_line(l.nominal_hz, f))
                        .map_or(f64::NAN, |l| l.amplitude);
                    out.push(format_f64(a));
                }
                out.push(fit.all_resolved.to_string());
            }
            Err(e) => {
                failed = true;
                tracing::debug!(case = case.id, error = %e, "line estimation failed");
                out.extend(std::iter::repeat_n("nan".to_owned(), 4));
                out.push("false".into());
            }
        }
        for &m in &self.analysis.carriers {
            let carrier = m as f64 * fb;
            let fam_lines: Vec<f64> = [-2.0, -1.0, 0.0, 1.0, 2.0]
                .iter()
                .map(|k| carrier + k * fc)
                .collect();
            let ctx = context_without(&known, &fam_lines, gap);
            let fam = analyzer
                .sideband_family(&env, fs, carrier, fc, 2, &ctx, est)
                .and_then(|f| f.ratio());
            match fam {
                Ok(r) => {
                    out.push(format_f64(r.lower_amplitudes[1]));
                    out.push(format_f64(r.lower_amplitudes[0]));
                    out.push(format_f64(r.upper_amplitudes[0]));
                    out.push(format_f64(r.upper_amplitudes[1]));
                    out.push(format_f64(r.lower.unwrap_or(f64::NAN)));
                    out.push(format_f64(r.upper.unwrap_or(f64::NAN)));
                    out.push(r.resolved.to_string());
                }
                Err(e) => {
                    failed = true;
                    tracing::debug!(case = case.id, carrier, error = %e, "sideband estimation failed");
                    out.extend(std::iter::repeat_n("nan".to_owned(), 6));
                    out.push("false".into());
                }
            }
        }
        out.push(estimator_name(est));
        if failed {
            self.failed_estimates
                .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        }
        Ok(out)
    }
}
