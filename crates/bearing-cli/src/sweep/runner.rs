//! What a sweep computes for each case: simulate, then statistics, envelope lines and sideband
//! ratios of one channel.

use std::path::Path;

use anyhow::{Context, Result};
use bearing_diagnosis::measure::{
    self, demodulate, measure_lines, measure_sidebands, DemodulationOptions, FitOptions, LineFamily,
};
use bearing_signal::{Band, Estimator, SpectrumAnalyzer};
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

    /// Appends the line and sideband cells of record `x` (bearing-diagnosis's `measure` chain:
    /// the family's own lines as context, the record's rate, the analysis band); whether an
    /// estimate failed (its cells are `nan`).
    fn measure(
        &self,
        x: &[f64],
        fs: f64,
        frequencies: &bearing_kinematics::CharacteristicFrequencies,
        out: &mut Vec<String>,
        case: &Case,
    ) -> Result<bool> {
        let demod = DemodulationOptions {
            band: self
                .analysis
                .band
                .map(|(lo, hi)| Band::new(lo, hi))
                .transpose()?,
            envelope_rate_hz: None,
            spectrum: false,
        };
        let mut an = SpectrumAnalyzer::new();
        let env = demodulate(x, fs, &demod, &mut an).context("envelope")?;
        let family = LineFamily::of(frequencies).context("the case's kinematic lines")?;
        let fit = FitOptions {
            context: measure::Context::Family,
            estimator: self.analysis.estimator,
        };
        let (fb, fc) = (family.ball_spin_hz, family.cage_hz);
        let main = [fc, fb, 2.0 * fb, frequencies.varying_compliance_hz];
        let mut failed = false;
        match measure_lines(&env.view(), &family, &main, &fit, &mut an) {
            Ok(fit) => {
                out.extend(fit.lines.iter().map(|l| format_f64(l.amplitude)));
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
            let fam = u32::try_from(m)
                .context("analysis.carriers")
                .and_then(|m| {
                    Ok(measure_sidebands(
                        &env.view(),
                        &family,
                        m,
                        2,
                        &fit,
                        &mut an,
                    )?)
                })
                .and_then(|f| Ok(f.ratio()?));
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
                    tracing::debug!(case = case.id, carrier = m, error = %e, "sideband estimation failed");
                    out.extend(std::iter::repeat_n("nan".to_owned(), 6));
                    out.push("false".into());
                }
            }
        }
        Ok(failed)
    }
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
        let st = bearing_signal::statistics(x).context("statistics of the signal")?;
        let mut out = vec![
            format_f64(st.rms),
            format_f64(st.peak),
            format_f64(st.kurtosis.unwrap_or(f64::NAN)),
        ];
        let failed = self.measure(
            x,
            scenario.output_rate_hz,
            &summary.frequencies,
            &mut out,
            case,
        )?;
        out.push(estimator_name(&self.analysis.estimator));
        if failed {
            self.failed_estimates
                .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        }
        Ok(out)
    }
}
