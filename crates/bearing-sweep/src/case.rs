//! One case of a sweep: simulate, then statistics, the main lines and the sideband families of
//! one channel, by bearing-diagnosis's `measure` chain.

use bearing_diagnosis::measure::{
    self, demodulate, measure_lines, measure_sidebands, DemodulationOptions, FitOptions, LineFamily,
};
use bearing_dynamics::{
    simulate_channels, simulate_channels_cancellable, Channel, SimulationError,
};
use bearing_kinematics::CharacteristicFrequencies;
use bearing_signal::{Band, SpectrumAnalyzer};
use std::sync::atomic::AtomicBool;

use super::definition::AnalysisSpec;
use super::error::{self, CaseCause, Result, SweepError};
use super::grid::Case;
use bearing_io::{csv_field, format_f64};

/// One cell of a result row.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// A number (NaN where an estimate failed).
    Number(f64),
    /// A flag (`resolved`).
    Bool(bool),
    /// A text (the estimator's name).
    Text(String),
}

impl Value {
    /// The cell as written in `results.csv`.
    pub fn to_csv(&self) -> String {
        match self {
            Value::Number(x) => format_f64(*x),
            Value::Bool(b) => b.to_string(),
            Value::Text(s) => csv_field(s),
        }
    }
}

/// What one case produced.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseOutput {
    /// The row's values, one per [`SimAnalysis::columns`] entry.
    pub values: Vec<Value>,
    /// The channels asked for besides the analysis (name, samples), in the order asked.
    pub channels: Vec<(String, Vec<f64>)>,
    /// Whether a line or sideband estimate failed (its cells are NaN).
    pub failed_estimate: bool,
}

/// Short name of an estimator for the table (owned by the diagnosis, which the analysis report
/// names it with too).
pub use bearing_diagnosis::measure::estimator_name;

/// The simulation and analysis of a case.
#[derive(Debug, Clone)]
pub struct SimAnalysis {
    analysis: AnalysisSpec,
    band: Option<Band>,
}

impl SimAnalysis {
    /// Checks the analysis settings.
    ///
    /// # Errors
    /// [`SweepError::Definition`] for an invalid `analysis.band`, a carrier multiple of 0 or one
    /// listed twice, or invalid estimator parameters ([`Estimator::validate`]).
    pub fn new(analysis: &AnalysisSpec) -> Result<Self> {
        let band = analysis
            .band
            .map(|(lo, hi)| Band::new(lo, hi))
            .transpose()
            .map_err(|e| error::analysis("analysis.band", format!("analysis.band: {e}")))?;
        if analysis.carriers.contains(&0) {
            return Err(error::analysis(
                "analysis.carriers",
                "analysis.carriers: multiples of f_b must be >= 1".to_owned(),
            ));
        }
        if analysis.carriers.iter().any(|m| u32::try_from(*m).is_err()) {
            return Err(error::analysis(
                "analysis.carriers",
                "analysis.carriers: multiples of f_b must be below 2^32".to_owned(),
            ));
        }
        if let Some((i, m)) = analysis
            .carriers
            .iter()
            .enumerate()
            .find(|(i, m)| analysis.carriers[..*i].contains(m))
        {
            return Err(error::analysis(
                "analysis.carriers",
                format!(
                "analysis.carriers: {m} is listed twice (entry {i}): each carrier gives its own \
                 columns, so a repeated one would repeat them"
            ),
            ));
        }
        analysis
            .estimator
            .validate()
            .map_err(|e| error::analysis("analysis", format!("analysis: {e}")))?;
        Ok(Self {
            analysis: analysis.clone(),
            band,
        })
    }

    /// The analysis settings.
    pub fn spec(&self) -> &AnalysisSpec {
        &self.analysis
    }

    /// Column names of the values, in order.
    pub fn columns(&self) -> Vec<String> {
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

    /// Runs `case`: simulates the analysis channel and `keep` (channel names), analyses the
    /// former.
    ///
    /// # Errors
    /// [`SweepError::Case`] with [`CaseCause::Input`] when a channel name is unknown, the
    /// scenario cannot be planned or the record cannot be demodulated, with
    /// [`CaseCause::Numerical`] when the simulation fails or diverges; a failed line estimate is
    /// a NaN cell instead.
    pub fn run(&self, case: &Case, keep: &[String]) -> Result<CaseOutput> {
        self.run_cancellable(case, keep, None)
    }

    /// [`run`](Self::run) whose simulation stops early when `cancel` is set (see
    /// [`simulate_channels_cancellable`]); not cancelled, the output is the same.
    pub fn run_cancellable(
        &self,
        case: &Case,
        keep: &[String],
        cancel: Option<&AtomicBool>,
    ) -> Result<CaseOutput> {
        let fail = |cause: CaseCause, message: String| SweepError::Case {
            id: case.id,
            params: case.describe(),
            message,
            cause,
        };
        let input = |message: String| fail(CaseCause::Input, message);
        let mut scenario = case.scenario.clone();
        let mut names = vec![self.analysis.channel.clone()];
        names.extend(
            keep.iter()
                .filter(|c| **c != self.analysis.channel)
                .cloned(),
        );
        let channels = Channel::parse_list(&names, &mut scenario)
            .map_err(|e| input(format!("analysis.channel: {e}")))?;
        scenario
            .plan()
            .map_err(|e| input(format!("invalid scenario: {e}")))?;
        let simulated = match cancel {
            Some(c) => simulate_channels_cancellable(&scenario, &channels, |_| {}, c),
            None => simulate_channels(&scenario, &channels, |_| {}),
        };
        let mut record = simulated.map_err(|e| {
            let cause = match e {
                SimulationError::Scenario(_) | SimulationError::Measurement(_) => CaseCause::Input,
                SimulationError::Equilibrium(_) | SimulationError::Integration(_) => {
                    CaseCause::Numerical
                }
            };
            fail(cause, format!("simulation failed: {e}"))
        })?;
        if let Some((c, i, v)) = record.first_non_finite() {
            return Err(fail(
                CaseCause::Numerical,
                format!(
                    "the simulation diverged: signal {} sample {i} is {v}",
                    c.name()
                ),
            ));
        }
        let kept_channels = if keep.is_empty() {
            Vec::new()
        } else {
            Channel::parse_list(keep, &mut scenario.clone()).map_err(|e| input(e.to_string()))?
        };
        let kept = kept_channels
            .iter()
            .map(|k| {
                let i = channels.iter().position(|c| c == k).unwrap_or(0);
                (k.name(), record.columns[i].clone())
            })
            .collect();
        let x = std::mem::take(&mut record.columns[0]);
        let fs = scenario.output_rate_hz;
        let mut values = self
            .statistics(&x)
            .map_err(|e| input(format!("statistics of the signal: {e}")))?;
        let failed_estimate = self
            .measure(&x, fs, &record.summary.frequencies, &mut values, case.id)
            .map_err(|e| input(e.to_string()))?;
        values.push(Value::Text(estimator_name(&self.analysis.estimator)));
        Ok(CaseOutput {
            values,
            channels: kept,
            failed_estimate,
        })
    }

    fn statistics(
        &self,
        x: &[f64],
    ) -> std::result::Result<Vec<Value>, bearing_signal::SignalError> {
        let st = bearing_signal::statistics(x)?;
        Ok(vec![
            Value::Number(st.rms),
            Value::Number(st.peak),
            Value::Number(st.kurtosis.unwrap_or(f64::NAN)),
        ])
    }

    /// Appends the line and sideband cells of record `x` (the family's own lines as context, the
    /// record's rate, the analysis band); whether an estimate failed (its cells are NaN).
    fn measure(
        &self,
        x: &[f64],
        fs: f64,
        frequencies: &CharacteristicFrequencies,
        out: &mut Vec<Value>,
        id: usize,
    ) -> std::result::Result<bool, bearing_diagnosis::DiagnosisError> {
        let demod = DemodulationOptions {
            band: self.band,
            envelope_rate_hz: None,
            spectrum: false,
        };
        let mut an = SpectrumAnalyzer::new();
        let env = demodulate(x, fs, &demod, &mut an)?;
        let family = LineFamily::of(frequencies)?;
        let fit = FitOptions {
            context: measure::Context::Family,
            estimator: self.analysis.estimator,
        };
        let (fb, fc) = (family.ball_spin_hz, family.cage_hz);
        let main = [fc, fb, 2.0 * fb, frequencies.varying_compliance_hz];
        let nan = |n: usize| std::iter::repeat_n(Value::Number(f64::NAN), n);
        let mut failed = false;
        match measure_lines(&env.view(), &family, &main, &fit, &mut an) {
            Ok(fit) => {
                out.extend(fit.lines.iter().map(|l| Value::Number(l.amplitude)));
                out.push(Value::Bool(fit.all_resolved));
            }
            Err(e) => {
                failed = true;
                tracing::debug!(case = id, error = %e, "line estimation failed");
                out.extend(nan(4));
                out.push(Value::Bool(false));
            }
        }
        for &m in &self.analysis.carriers {
            let harmonic = u32::try_from(m).unwrap_or(u32::MAX);
            let ratio = measure_sidebands(&env.view(), &family, harmonic, 2, &fit, &mut an)
                .and_then(|f| f.ratio().map_err(bearing_diagnosis::DiagnosisError::Record));
            match ratio {
                Ok(r) => {
                    out.extend(
                        [
                            r.lower_amplitudes[1],
                            r.lower_amplitudes[0],
                            r.upper_amplitudes[0],
                            r.upper_amplitudes[1],
                            r.lower.unwrap_or(f64::NAN),
                            r.upper.unwrap_or(f64::NAN),
                        ]
                        .map(Value::Number),
                    );
                    out.push(Value::Bool(r.resolved));
                }
                Err(e) => {
                    failed = true;
                    tracing::debug!(case = id, carrier = m, error = %e, "sideband estimation failed");
                    out.extend(nan(6));
                    out.push(Value::Bool(false));
                }
            }
        }
        Ok(failed)
    }
}
