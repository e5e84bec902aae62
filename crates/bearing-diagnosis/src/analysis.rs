//! The analysis of one record `bearing analyze` reports: statistics, the envelope spectrum in a
//! given or kurtogram-chosen band, the characteristic lines with amplitudes and peak-to-median
//! ratios, and the sideband families `carrier ± k spacing`, k = 1, 2, with their ratios.
//!
//! The set of known lines ([`KnownSet`]) decides which other lines a least-squares fit models
//! ([`measure::context_without`](crate::measure::context_without), the rule of the sweep and the
//! report) and how far a peak-search window may reach. [`analyze_record`] runs the whole chain;
//! the command line only reads the record, calls it and formats the [`AnalyzeReport`].

use bearing_signal::{
    same_line, sideband_family_in_spectrum, AmplitudeSpectrum, Band, EnvelopeOptions,
    EnvelopeSpectrum, Estimator, LineEstimate, SignalError, SpectrumAnalyzer, SpectrumOptions,
    Window,
};
use serde::Serialize;
use thiserror::Error;

use crate::measure::{context_without, estimator_name_in, unique_lines};
use crate::{
    BandChoice, BandPlan, DiagnosisError, DiagnosisOptions, FaultFamily, FaultKind, LineSource,
    Machine, Prewhiten,
};

/// What went wrong in [`analyze_record`]: the step, and the error of that step as its source.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum AnalysisError {
    /// A parameter of the request is out of its valid range.
    #[error("{0}")]
    Invalid(DiagnosisError),
    /// A step of bearing-diagnosis failed (pre-processing, the demodulation band, the families).
    #[error("{step}")]
    Diagnosis {
        /// The step.
        step: &'static str,
        /// Its error.
        #[source]
        source: DiagnosisError,
    },
    /// A signal-processing step failed.
    #[error("{step}")]
    Signal {
        /// The step.
        step: &'static str,
        /// Its error.
        #[source]
        source: SignalError,
    },
    /// The estimate of a sideband family failed.
    #[error("sideband family {family}")]
    Sideband {
        /// The family's name (`CARRIER±SPACING`).
        family: String,
        /// Its error.
        #[source]
        source: SignalError,
    },
}

/// Result alias of this module.
pub type AnalysisResult<T> = std::result::Result<T, AnalysisError>;

fn signal_step(step: &'static str) -> impl Fn(SignalError) -> AnalysisError {
    move |source| AnalysisError::Signal { step, source }
}

fn diagnosis_step(step: &'static str) -> impl Fn(DiagnosisError) -> AnalysisError {
    move |source| AnalysisError::Diagnosis { step, source }
}

/// A named frequency (a characteristic line, or a line of `--lines`).
#[derive(Debug, Clone, PartialEq)]
pub struct NamedLine {
    /// Name (BPFO, ...).
    pub name: String,
    /// Frequency, Hz.
    pub hz: f64,
}

/// A sideband family to read: `carrier ± k spacing`, k = 1, 2.
#[derive(Debug, Clone, PartialEq)]
pub struct SidebandSpec {
    /// `CARRIER±SPACING`.
    pub name: String,
    /// Carrier, Hz.
    pub carrier_hz: f64,
    /// Spacing, Hz.
    pub spacing_hz: f64,
}

/// How the line amplitudes are estimated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LineEstimator {
    /// Least-squares fit of the lines and the known lines the record can separate, weighted by
    /// a Hann window (lines outside the model do not leak in through rectangular side lobes).
    WeightedLeastSquares,
    /// The same fit unweighted (plain least squares).
    LeastSquares,
    /// Hann peak search in the envelope's amplitude spectrum, windows bounded by the slip and
    /// half the distance to the nearest other known line.
    PeakSearch,
}

impl LineEstimator {
    /// The bearing-signal estimator of a least-squares variant (`None` for the peak search).
    pub fn fit(self) -> Option<Estimator> {
        match self {
            LineEstimator::WeightedLeastSquares => Some(Estimator::WeightedLeastSquares {
                window: Window::Hann,
            }),
            LineEstimator::LeastSquares => Some(Estimator::LeastSquares),
            LineEstimator::PeakSearch => None,
        }
    }
}

/// What to analyse in a record.
#[derive(Debug, Clone, Copy)]
pub struct AnalysisRequest<'a> {
    /// The lines to read.
    pub lines: &'a [NamedLine],
    /// The sideband families to read.
    pub families: &'a [SidebandSpec],
    /// The machine, when the lines are its characteristic lines (its shaft and fault-family
    /// harmonics then enter the known-line set and size the kurtogram's bands).
    pub machine: Option<&'a Machine>,
    /// The estimator.
    pub estimator: LineEstimator,
    /// Relative slip of the peak-search windows, in [0, 0.5).
    pub slip: f64,
    /// The demodulation band: kurtogram-chosen or fixed.
    pub band: BandChoice,
    /// Pre-whitening before the band choice and the envelope.
    pub prewhiten: Prewhiten,
}

/// The record analysed.
#[derive(Debug, Clone)]
pub struct RecordInput {
    /// The input's name (a file path).
    pub signal: String,
    /// The column analysed.
    pub column: String,
    /// The samples (finite).
    pub samples: Vec<f64>,
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
}

/// Statistics of the signal (units of the signal).
#[derive(Debug, Clone, Serialize)]
pub struct StatsReport {
    /// Mean.
    pub mean: f64,
    /// Root mean square (mean included).
    pub rms: f64,
    /// Largest absolute value.
    pub peak: f64,
    /// Peak / RMS.
    pub crest_factor: Option<f64>,
    /// Kurtosis (non-excess: 3 for a Gaussian).
    pub kurtosis: Option<f64>,
}

/// The demodulation band and how it was chosen.
#[derive(Debug, Clone, Serialize)]
pub struct BandReport {
    /// Lower edge, Hz.
    pub low_hz: f64,
    /// Upper edge, Hz.
    pub high_hz: f64,
    /// `"--band"`, `"kurtogram"` or `"full band"` (the caller may rename a fixed band).
    pub chosen_by: String,
    /// Kurtogram level of the band (kurtogram only).
    pub kurtogram_level: Option<f64>,
    /// Spectral kurtosis of the band (kurtogram only).
    pub kurtogram_kurtosis: Option<f64>,
    /// Why this band ([`select_band`](crate::select_band)).
    pub reason: String,
}

/// One characteristic line in the envelope.
#[derive(Debug, Clone, Serialize)]
pub struct LineReport {
    /// Name (BPFO, ...).
    pub name: String,
    /// Nominal (kinematic) frequency, Hz.
    pub nominal_hz: f64,
    /// Frequency of the estimate, Hz (peak search: the interpolated peak).
    pub measured_hz: f64,
    /// Amplitude in the envelope, units of the signal.
    pub amplitude: f64,
    /// Largest envelope-spectrum bin within the search window over the median of the bins in
    /// [0.5 f, 1.5 f].
    pub peak_to_median: Option<f64>,
    /// Whether the nearest other known line lies beyond the resolution limit.
    pub resolved: bool,
    /// The nearest other known line, Hz.
    pub nearest_neighbour_hz: Option<f64>,
    /// The resolution limit applied, Hz.
    pub resolution_limit_hz: f64,
    /// The estimator that produced the amplitude.
    pub estimator: String,
}

/// One sideband family `carrier ± k spacing`, k = 1, 2.
#[derive(Debug, Clone, Serialize)]
pub struct SidebandReport {
    /// `CARRIER±SPACING`.
    pub name: String,
    /// Carrier, Hz.
    pub carrier_hz: f64,
    /// Spacing, Hz.
    pub spacing_hz: f64,
    /// Carrier amplitude.
    pub carrier_amplitude: f64,
    /// A(c − s), A(c − 2s).
    pub lower_amplitudes: [f64; 2],
    /// A(c + s), A(c + 2s).
    pub upper_amplitudes: [f64; 2],
    /// R_L = A(c − 2s) / A(c − s).
    pub r_lower: Option<f64>,
    /// R_U = A(c + 2s) / A(c + s).
    pub r_upper: Option<f64>,
    /// All four sidebands resolved.
    pub resolved: bool,
    /// Lines that failed the resolution guard: (line, neighbour, limit) in Hz.
    pub unresolved: Vec<(f64, f64, f64)>,
    /// The estimator.
    pub estimator: String,
}

/// Everything `bearing analyze` reports.
#[derive(Debug, Clone, Serialize)]
pub struct AnalyzeReport {
    /// The input file.
    pub signal: String,
    /// The column analysed.
    pub column: String,
    /// Number of samples.
    pub samples: usize,
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Record length, s.
    pub duration_s: f64,
    /// Resolution of the envelope spectrum (ENBW · fs / n, Hann), Hz.
    pub envelope_resolution_hz: f64,
    /// Statistics of the raw signal.
    pub statistics: StatsReport,
    /// The demodulation band.
    pub band: BandReport,
    /// The characteristic lines.
    pub lines: Vec<LineReport>,
    /// The sideband families.
    pub sidebands: Vec<SidebandReport>,
    /// Through a varying speed ([`analyze_record_in_orders`]): the speed and the resampling;
    /// the envelope resolution, the lines and the sideband families are then in orders of the
    /// shaft (the band in Hz). Absent at a constant speed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub speed: Option<crate::SpeedReport>,
}

/// A report and the envelope spectrum it read (for a plot).
#[derive(Debug, Clone)]
pub struct Analysis {
    /// The report.
    pub report: AnalyzeReport,
    /// The envelope spectrum of the demodulation band.
    pub spectrum: EnvelopeSpectrum,
}

/// The known lines of an analysis. The characteristic lines are read against each other and the
/// cage/shaft harmonics; a sideband family against every known line (also all families'
/// members). A peak search window never reaches past half the distance to the nearest other
/// known line; the least-squares model includes the known lines the record can separate.
#[derive(Debug, Clone, PartialEq)]
pub struct KnownSet {
    /// The characteristic lines' unique frequencies (f_VC coincides with BPFO or BPFI when one
    /// race is fixed), as [`measure::measure_lines`](crate::measure::measure_lines) reads them.
    pub uniq: Vec<f64>,
    /// `uniq` and the context lines (shaft and mains harmonics, the fault families' lines).
    pub line_set: Vec<f64>,
    /// `line_set` and every sideband family's members `carrier ± k spacing`, |k| ≤ 2.
    pub known: Vec<f64>,
}

impl KnownSet {
    /// The set of `lines` and `families`; `context(top_hz)` gives the context lines up to the
    /// highest line `top_hz`.
    pub fn new(
        lines: &[NamedLine],
        families: &[SidebandSpec],
        context: impl Fn(f64) -> Vec<f64>,
    ) -> Self {
        let hz: Vec<f64> = lines.iter().map(|l| l.hz).collect();
        let uniq = unique_lines(&hz);
        let top_hz = uniq
            .iter()
            .copied()
            .chain(families.iter().map(|f| f.carrier_hz + 2.0 * f.spacing_hz))
            .fold(0.0, f64::max);
        let mut line_set: Vec<f64> = uniq.clone();
        for f in context(top_hz) {
            if !line_set.iter().any(|&u| same_line(u, f)) {
                line_set.push(f);
            }
        }
        let mut known: Vec<f64> = line_set.clone();
        for fam in families {
            for k in -2i32..=2 {
                let f = fam.carrier_hz + f64::from(k) * fam.spacing_hz;
                if f > 0.0 && !known.iter().any(|&u| same_line(u, f)) {
                    known.push(f);
                }
            }
        }
        Self {
            uniq,
            line_set,
            known,
        }
    }
}

/// The families [`select_band`](crate::select_band) sizes its bands by: the machine's fault
/// families, or without one each line and each sideband family (only their frequencies matter to
/// the band width).
///
/// # Errors
/// The machine's fault families cannot be computed.
pub fn band_families(
    machine: Option<&Machine>,
    lines: &[NamedLine],
    families: &[SidebandSpec],
) -> crate::Result<Vec<FaultFamily>> {
    if let Some(m) = machine {
        return Ok(m.fault_families()?.to_vec());
    }
    let fam = |fundamental_hz, modulation_hz| FaultFamily {
        fault: FaultKind::OuterRace,
        fundamental_hz,
        modulation_hz,
    };
    Ok(lines
        .iter()
        .map(|l| fam(l.hz, None))
        .chain(
            families
                .iter()
                .map(|f| fam(f.carrier_hz, Some(f.spacing_hz))),
        )
        .collect())
}

/// Known non-target lines up to 1.5 × the highest line analysed `top_hz`: with a machine, the
/// lines of [`known_lines`](crate::known_lines) that limit a fault band in
/// [`fault_bands`](crate::fault_bands) (every shaft harmonic, every harmonic of the fault families
/// and the cage harmonics; not the families' sidebands, which are only there when that fault is);
/// without one, none.
pub fn analysis_context_lines(
    machine: Option<&Machine>,
    families: &[FaultFamily],
    top_hz: f64,
    fs: f64,
    resolution_hz: f64,
    bin_hz: f64,
) -> Vec<f64> {
    let Some(m) = machine else {
        return Vec::new();
    };
    let d = DiagnosisOptions::default();
    let plan = BandPlan {
        harmonics: d.harmonics,
        sidebands: d.sidebands,
        slip: d.slip,
        resolution_hz,
        bin_hz,
        shaft_hz: m.shaft_hz(),
        mains_hz: m.mains_hz,
    };
    crate::known_lines(families, &plan, (1.5 * top_hz).min(0.5 * fs))
        .into_iter()
        .filter(|l| !matches!(l.source, LineSource::Fault { sideband, .. } if sideband != 0))
        .map(|l| l.hz)
        .filter(|&f| f > 0.0 && f < 0.5 * fs)
        .collect()
}

/// The search half width and resolution factor of the Hann peak search of half width `hw`
/// (those of `Estimator::hann_peak_search(hw)`).
fn peak_search_of(hw: f64) -> (f64, f64) {
    (hw, Window::Hann.default_resolution_factor())
}

/// What the line and sideband estimates of one analysis share.
#[derive(Debug, Clone, Copy)]
pub struct LineContext<'a> {
    /// The estimator.
    pub estimator: LineEstimator,
    /// The envelope of the demodulation band.
    pub env: &'a [f64],
    /// Sample rate of the envelope, Hz.
    pub fs: f64,
    /// The known lines.
    pub set: &'a KnownSet,
    /// Resolution limit of the least-squares fit, Hz.
    pub ls_gap: f64,
    /// Relative slip of the search windows.
    pub slip: f64,
    /// Resolution of the envelope spectrum, Hz.
    pub resolution: f64,
    /// The envelope's amplitude spectrum (Hann, mean removed) the peak search reads; `None` for
    /// the least-squares fit.
    pub env_spectrum: Option<&'a AmplitudeSpectrum>,
    /// The unit of the envelope's axis in the reports' labels: "Hz", or "orders" through a
    /// varying speed.
    pub axis_unit: &'static str,
}

impl LineContext<'_> {
    /// Half-width of a peak-search window around `targets`: the slip, at most half the distance
    /// to the nearest other line of `set`, at least half the resolution.
    pub fn half_width(&self, targets: &[f64], set: &[f64]) -> f64 {
        targets
            .iter()
            .map(|&f| {
                let gap = set
                    .iter()
                    .filter(|&&g| !targets.iter().any(|&h| same_line(h, g)))
                    .map(|&g| (g - f).abs())
                    .fold(f64::INFINITY, f64::min);
                (self.slip * f).min(0.5 * gap)
            })
            .fold(f64::INFINITY, f64::min)
            .max(0.5 * self.resolution)
    }

    /// The estimate of each unique characteristic line (`None`: not estimated).
    ///
    /// # Errors
    /// The least-squares fit or the peak search fails.
    pub fn line_estimates(
        &self,
        analyzer: &mut SpectrumAnalyzer,
    ) -> AnalysisResult<Vec<Option<LineEstimate>>> {
        let (env, fs, set) = (self.env, self.fs, self.set);
        match (self.estimator.fit(), self.env_spectrum) {
            (Some(estimator), _) => {
                let context = context_without(&set.known, &set.uniq, self.ls_gap);
                let fit = analyzer
                    .estimate_lines(env, fs, &set.uniq, &context, &estimator)
                    .map_err(signal_step("least-squares line fit (try --estimator peak)"))?;
                Ok(set
                    .uniq
                    .iter()
                    .map(|f| {
                        fit.lines
                            .iter()
                            .find(|l| same_line(l.nominal_hz, *f))
                            .cloned()
                    })
                    .collect())
            }
            (None, Some(spectrum)) => set
                .uniq
                .iter()
                .map(|&f| {
                    let others: Vec<f64> = set
                        .line_set
                        .iter()
                        .copied()
                        .filter(|&o| !same_line(o, f))
                        .collect();
                    let (hw, rf) = peak_search_of(self.half_width(&[f], &set.line_set));
                    bearing_signal::peak_search_lines(spectrum, &[f], &others, hw, rf)
                        .map(|fit| fit.lines.into_iter().next())
                })
                .collect::<Result<Vec<_>, _>>()
                .map_err(signal_step("peak search")),
            (None, None) => Err(AnalysisError::Invalid(DiagnosisError::InvalidParameter {
                field: "env_spectrum",
                value: f64::NAN,
                reason: "a peak search needs the envelope's spectrum",
            })),
        }
    }

    /// The report of each characteristic line that has an estimate.
    pub fn line_reports(
        &self,
        lines: &[NamedLine],
        estimates: &[Option<LineEstimate>],
        es: &EnvelopeSpectrum,
    ) -> Vec<LineReport> {
        let mut line_reports = Vec::with_capacity(lines.len());
        for l in lines {
            let i = self
                .set
                .uniq
                .iter()
                .position(|&u| same_line(u, l.hz))
                .unwrap_or(0);
            let Some(e) = estimates[i].clone() else {
                continue;
            };
            let half = self.half_width(&[l.hz], &self.set.line_set);
            let peak = es
                .spectrum
                .peak_in(l.hz - half, l.hz + half)
                .map(|(_, a)| a);
            let median = es.spectrum.median_in(0.5 * l.hz, 1.5 * l.hz);
            let ptm = match (peak, median) {
                (Some(p), Some(m)) if m > 0.0 => Some(p / m),
                _ => None,
            };
            line_reports.push(LineReport {
                name: l.name.clone(),
                nominal_hz: l.hz,
                measured_hz: e.measured_hz,
                amplitude: e.amplitude,
                peak_to_median: ptm,
                resolved: e.resolved,
                nearest_neighbour_hz: e.nearest_neighbour_hz,
                resolution_limit_hz: e.resolution_limit_hz,
                estimator: estimator_name_in(&e.estimator, self.axis_unit),
            });
        }
        line_reports
    }

    /// The report of each sideband family inside (0, Nyquist).
    ///
    /// # Errors
    /// The estimate of a family fails.
    pub fn sideband_reports(
        &self,
        analyzer: &mut SpectrumAnalyzer,
        families: &[SidebandSpec],
    ) -> AnalysisResult<Vec<SidebandReport>> {
        let mut sidebands = Vec::new();
        for fam in families {
            let (c, sp) = (fam.carrier_hz, fam.spacing_hz);
            if c - 2.0 * sp <= 0.0 || c + 2.0 * sp >= 0.5 * self.fs {
                tracing::warn!(family = %fam.name, "sideband family skipped: carrier ± 2 spacing leaves (0, Nyquist)");
                continue;
            }
            sidebands.push(self.sideband_report(analyzer, fam)?);
        }
        Ok(sidebands)
    }

    /// The report of the family `carrier ± k spacing`, k = 1, 2.
    ///
    /// # Errors
    /// The estimate fails or yields no ratio.
    pub fn sideband_report(
        &self,
        analyzer: &mut SpectrumAnalyzer,
        family: &SidebandSpec,
    ) -> AnalysisResult<SidebandReport> {
        let (carrier, spacing) = (family.carrier_hz, family.spacing_hz);
        let known = &self.set.known;
        let members: Vec<f64> = (-2i32..=2)
            .map(|k| carrier + f64::from(k) * spacing)
            .collect();
        let context: Vec<f64> = known
            .iter()
            .copied()
            .filter(|&g| !members.iter().any(|&m| same_line(m, g)))
            .collect();
        let fam = match (self.estimator, self.env_spectrum) {
            (LineEstimator::PeakSearch, Some(spectrum)) => {
                let (hw, rf) = peak_search_of(self.half_width(&members, known));
                sideband_family_in_spectrum(spectrum, carrier, spacing, 2, &context, hw, rf)
            }
            _ => analyzer.sideband_family(
                self.env,
                self.fs,
                carrier,
                spacing,
                2,
                &context_without(&context, &members, self.ls_gap),
                &self.estimator.fit().unwrap_or(Estimator::LeastSquares),
            ),
        };
        let (f, r) = fam
            .and_then(|f| f.ratio().map(|r| (f, r)))
            .map_err(|source| AnalysisError::Sideband {
                family: family.name.clone(),
                source,
            })?;
        Ok(SidebandReport {
            name: family.name.clone(),
            carrier_hz: carrier,
            spacing_hz: spacing,
            carrier_amplitude: f.carrier.amplitude,
            lower_amplitudes: r.lower_amplitudes,
            upper_amplitudes: r.upper_amplitudes,
            r_lower: r.lower,
            r_upper: r.upper,
            resolved: r.resolved && f.carrier.resolved,
            unresolved: r
                .unresolved
                .iter()
                .map(|u| (u.line_hz, u.neighbour_hz, u.resolution_limit_hz))
                .collect(),
            estimator: estimator_name_in(&r.estimator, self.axis_unit),
        })
    }
}

/// Checks the request against the record's rate: slip in [0, 0.5), lines below Nyquist.
fn check_request(request: &AnalysisRequest<'_>, fs: f64) -> AnalysisResult<()> {
    let bad = |field, value, reason| {
        AnalysisError::Invalid(DiagnosisError::InvalidParameter {
            field,
            value,
            reason,
        })
    };
    if !(request.slip.is_finite() && (0.0..0.5).contains(&request.slip)) {
        return Err(bad("slip", request.slip, "must lie in [0, 0.5)"));
    }
    crate::error::check_positive("sample_rate_hz", fs).map_err(AnalysisError::Invalid)?;
    if let Some(l) = request.lines.iter().find(|l| l.hz >= 0.5 * fs) {
        return Err(bad(
            "lines",
            l.hz,
            "a line lies above the Nyquist frequency",
        ));
    }
    Ok(())
}

/// The demodulation band from [`select_band`](crate::select_band) on the pre-processed record.
fn demodulation_band(
    xc: &[f64],
    fs: f64,
    families: &[FaultFamily],
    band: BandChoice,
) -> AnalysisResult<BandReport> {
    let options = DiagnosisOptions {
        band,
        ..DiagnosisOptions::default()
    };
    let r = crate::select_band(xc, fs, families, &options)
        .map_err(diagnosis_step("demodulation band"))?;
    Ok(BandReport {
        low_hz: r.low_hz,
        high_hz: r.high_hz,
        chosen_by: r.chosen_by,
        kurtogram_level: r.level,
        kurtogram_kurtosis: r.kurtosis,
        reason: r.reason,
    })
}

/// The envelope's amplitude spectrum a peak search reads (Hann, mean removed); `None` for the
/// least-squares fit.
fn peak_spectrum(
    estimator: LineEstimator,
    env: &[f64],
    fs: f64,
) -> AnalysisResult<Option<AmplitudeSpectrum>> {
    if estimator.fit().is_some() {
        return Ok(None);
    }
    let options = SpectrumOptions {
        window: Window::Hann,
        n_fft: None,
        remove_mean: true,
    };
    SpectrumAnalyzer::without_plan_cache()
        .amplitude_spectrum_of(env.to_vec(), fs, &options)
        .map(Some)
        .map_err(signal_step("peak search"))
}

/// Analyses `record` as [`request`](AnalysisRequest) asks: statistics of the record as given;
/// then its buffer is pre-processed in place (mean removed, pre-whitened when asked) and becomes
/// the work space of the envelope (memory about 4.5x the record); the band, the envelope and
/// its spectrum, the lines and the sideband families.
///
/// # Errors
/// A request out of range ([`AnalysisError::Invalid`]), and the error of the failing step.
pub fn analyze_record(
    record: RecordInput,
    request: &AnalysisRequest<'_>,
) -> AnalysisResult<Analysis> {
    let fs = record.sample_rate_hz;
    check_request(request, fs)?;
    let st = bearing_signal::statistics(&record.samples).map_err(signal_step("statistics"))?;
    let mut xc = record.samples;
    crate::preprocess_in_place(
        &mut xc,
        request.prewhiten,
        &mut SpectrumAnalyzer::without_plan_cache(),
    )
    .map_err(diagnosis_step("pre-processing"))?;
    let n = xc.len();
    let (lines, families) = (request.lines, request.families);
    let fault_families = band_families(request.machine, lines, families)
        .map_err(diagnosis_step("fault families"))?;
    let band = demodulation_band(&xc, fs, &fault_families, request.band)?;
    let b = Band::new(band.low_hz, band.high_hz).map_err(signal_step("demodulation band"))?;
    // The Hilbert envelope (the lines are read in it) and the envelope spectrum from one FFT of
    // the record, in its buffer.
    let (env, es) = SpectrumAnalyzer::without_plan_cache()
        .envelope_and_spectrum_of(xc, fs, &b, &EnvelopeOptions::default())
        .map_err(signal_step("envelope spectrum"))?;
    let front = Front {
        signal: record.signal,
        column: record.column,
        statistics: st,
        samples: n,
        sample_rate_hz: fs,
        band,
        fault_families,
        axis_unit: "Hz",
    };
    read_lines(front, &env, es, fs, request)
}

/// What the first half of an analysis found: the record, its statistics, the band, and the
/// fault families in the units of the envelope's axis.
struct Front {
    signal: String,
    column: String,
    statistics: bearing_signal::Statistics,
    samples: usize,
    sample_rate_hz: f64,
    band: BandReport,
    fault_families: Vec<FaultFamily>,
    /// "Hz", or "orders" through a varying speed.
    axis_unit: &'static str,
}

/// The second half of an analysis: the lines and sideband families read in the envelope `env`
/// (at `fs`, Hz or samples per revolution) and its spectrum `es`.
fn read_lines(
    front: Front,
    env: &[f64],
    es: EnvelopeSpectrum,
    fs: f64,
    request: &AnalysisRequest<'_>,
) -> AnalysisResult<Analysis> {
    let (lines, families) = (request.lines, request.families);
    let fault_families = &front.fault_families;
    let st = front.statistics;
    let n_env = env.len();
    let env_spectrum = peak_spectrum(request.estimator, env, fs)?;
    let resolution = es.spectrum.resolution_hz();
    let bin_hz = es.spectrum.axis.bin_width_hz();
    let set = KnownSet::new(lines, families, |top_hz| {
        analysis_context_lines(
            request.machine,
            fault_families,
            top_hz,
            fs,
            resolution,
            bin_hz,
        )
    });
    let cx = LineContext {
        estimator: request.estimator,
        env,
        fs,
        set: &set,
        ls_gap: request
            .estimator
            .fit()
            .unwrap_or(Estimator::LeastSquares)
            .resolution_limit_hz(n_env, fs),
        slip: request.slip,
        resolution,
        env_spectrum: env_spectrum.as_ref(),
        axis_unit: front.axis_unit,
    };
    let mut analyzer = SpectrumAnalyzer::new();
    let estimates = cx.line_estimates(&mut analyzer)?;
    let line_reports = cx.line_reports(lines, &estimates, &es);
    let sidebands = cx.sideband_reports(&mut analyzer, families)?;
    let report = AnalyzeReport {
        signal: front.signal,
        column: front.column,
        samples: front.samples,
        sample_rate_hz: front.sample_rate_hz,
        duration_s: front.samples as f64 / front.sample_rate_hz,
        envelope_resolution_hz: resolution,
        statistics: StatsReport {
            mean: st.mean,
            rms: st.rms,
            peak: st.peak,
            crest_factor: st.crest_factor,
            kurtosis: st.kurtosis,
        },
        band: front.band,
        lines: line_reports,
        sidebands,
        speed: None,
    };
    Ok(Analysis {
        report,
        spectrum: es,
    })
}

/// The request's lines, families and machine at the shaft rate `rate_hz`: in orders, they are
/// scaled to Hz there (the band must hold them at the highest speed).
fn families_at_rate(
    request: &AnalysisRequest<'_>,
    rate_hz: f64,
) -> crate::Result<Vec<FaultFamily>> {
    let machine = request.machine.map(|m| Machine {
        speed_rpm: 60.0 * rate_hz,
        ..*m
    });
    let lines: Vec<NamedLine> = request
        .lines
        .iter()
        .map(|l| NamedLine {
            name: l.name.clone(),
            hz: l.hz * rate_hz,
        })
        .collect();
    let families: Vec<SidebandSpec> = request
        .families
        .iter()
        .map(|f| SidebandSpec {
            name: f.name.clone(),
            carrier_hz: f.carrier_hz * rate_hz,
            spacing_hz: f.spacing_hz * rate_hz,
        })
        .collect();
    band_families(machine.as_ref(), &lines, &families)
}

/// The envelope spectrum of the angular envelope `angular` (S = `s` samples per revolution):
/// Hann, mean removed, amplitude-scaled, as at constant speed; its axis in orders.
fn order_envelope_spectrum(
    analyzer: &mut SpectrumAnalyzer,
    angular: &[f64],
    s: f64,
) -> AnalysisResult<EnvelopeSpectrum> {
    let options = EnvelopeOptions::default();
    let spectrum = analyzer
        .amplitude_spectrum_of(
            angular.to_vec(),
            s,
            &SpectrumOptions {
                window: options.window,
                n_fft: None,
                remove_mean: true,
            },
        )
        .map_err(signal_step("order envelope spectrum"))?;
    let envelope_mean = angular.iter().sum::<f64>() / angular.len().max(1) as f64;
    Ok(EnvelopeSpectrum {
        spectrum,
        options,
        envelope_mean,
    })
}

/// [`analyze_record`] through a varying speed, in the order domain (the design of
/// [`crate::orders`]): the request's lines and sideband families are **orders** of the shaft
/// and its machine is at 60 rpm (shaft = order 1); the band is chosen on the time record for the
/// lines at the highest speed, the Hilbert envelope is computed in time in that band, resampled
/// at S samples per revolution of `speed.angle` (`samples_per_rev`, or the automatic S of
/// [`crate::orders::auto_samples_per_rev`]), and the lines are read in it and its spectrum as
/// at constant speed. The report's `speed` states the source and the resampling.
///
/// # Errors
/// As [`analyze_record`]; a line above the orders the resampled envelope holds
/// ([`AnalysisError::Invalid`] naming `lines`), and the resampling's errors.
pub fn analyze_record_in_orders(
    record: RecordInput,
    request: &AnalysisRequest<'_>,
    speed: &crate::VaryingSpeed,
    samples_per_rev: Option<usize>,
) -> AnalysisResult<Analysis> {
    let fs = record.sample_rate_hz;
    check_request(request, fs)?;
    let n = record.samples.len();
    let duration_s = n as f64 / fs;
    let (w_min, w_max) = speed.angle.rate_range_hz(0.0, (n.max(1) - 1) as f64 / fs);
    let st = bearing_signal::statistics(&record.samples).map_err(signal_step("statistics"))?;
    let mut xc = record.samples;
    let mut analyzer = SpectrumAnalyzer::without_plan_cache();
    crate::preprocess_in_place(&mut xc, request.prewhiten, &mut analyzer)
        .map_err(diagnosis_step("pre-processing"))?;
    let fast = families_at_rate(request, w_max).map_err(diagnosis_step("fault families"))?;
    let band = demodulation_band(&xc, fs, &fast, request.band)?;
    let b = Band::new(band.low_hz, band.high_hz).map_err(signal_step("demodulation band"))?;
    let env = analyzer
        .envelope(&xc, fs, Some(&b))
        .map_err(signal_step("envelope"))?;
    drop(xc);
    let s = samples_per_rev
        .unwrap_or_else(|| crate::orders::auto_samples_per_rev(b.high_hz - b.low_hz, w_min));
    let order_options = bearing_signal::OrderOptions {
        samples_per_rev: s,
        anti_alias: true,
    };
    let mut angular = Vec::new();
    let resampling = analyzer
        .order_resample_into(&env, fs, 0.0, &speed.angle, &order_options, &mut angular)
        .map_err(signal_step("angular resampling"))?;
    drop(env);
    check_request(request, s as f64)?;
    let es = order_envelope_spectrum(&mut analyzer, &angular, s as f64)?;
    let front = Front {
        signal: record.signal,
        column: record.column,
        statistics: st,
        samples: n,
        sample_rate_hz: fs,
        band,
        fault_families: band_families(request.machine, request.lines, request.families)
            .map_err(diagnosis_step("fault families"))?,
        axis_unit: "orders",
    };
    let mut a = read_lines(front, &angular, es, s as f64, request)?;
    a.report.speed = Some(crate::orders::speed_report(
        speed.source,
        resampling,
        duration_s,
        speed.uncertainty_rpm,
        speed.tacho_pulses,
    ));
    Ok(a)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn line(name: &str, hz: f64) -> NamedLine {
        NamedLine {
            name: name.into(),
            hz,
        }
    }

    /// 1 s at 10 kHz: (1 + 0.3 cos 2π 50 t) cos 2π 2000 t, a 0.3 envelope line at 50 Hz.
    fn am_record() -> RecordInput {
        let fs = 10_000.0;
        let samples = (0..10_000)
            .map(|i| {
                let t = i as f64 / fs;
                (1.0 + 0.3 * (2.0 * PI * 50.0 * t).cos()) * (2.0 * PI * 2000.0 * t).cos()
            })
            .collect();
        RecordInput {
            signal: "am".into(),
            column: "acc".into(),
            samples,
            sample_rate_hz: fs,
        }
    }

    fn request<'a>(
        lines: &'a [NamedLine],
        families: &'a [SidebandSpec],
        estimator: LineEstimator,
    ) -> AnalysisRequest<'a> {
        AnalysisRequest {
            lines,
            families,
            machine: None,
            estimator,
            slip: 0.02,
            band: BandChoice::Fixed {
                low_hz: 1000.0,
                high_hz: 3000.0,
            },
            prewhiten: Prewhiten::None,
        }
    }

    #[test]
    fn known_set_reads_each_line_once_and_holds_the_family_members() {
        let lines = [line("a", 50.0), line("b", 120.0), line("c", 50.0)];
        let fam = [SidebandSpec {
            name: "b±5".into(),
            carrier_hz: 120.0,
            spacing_hz: 5.0,
        }];
        let set = KnownSet::new(&lines, &fam, |top| {
            assert_eq!(top, 130.0);
            vec![25.0, 50.0]
        });
        assert_eq!(set.uniq, vec![50.0, 120.0]);
        assert_eq!(set.line_set, vec![50.0, 120.0, 25.0]);
        assert_eq!(
            set.known,
            vec![50.0, 120.0, 25.0, 110.0, 115.0, 125.0, 130.0]
        );
    }

    #[test]
    fn both_estimators_read_the_am_line() {
        let lines = [line("fm", 50.0), line("f2", 120.0)];
        let fam = [SidebandSpec {
            name: "fm±5".into(),
            carrier_hz: 50.0,
            spacing_hz: 5.0,
        }];
        for est in [LineEstimator::LeastSquares, LineEstimator::PeakSearch] {
            let a = analyze_record(am_record(), &request(&lines, &fam, est)).unwrap();
            let r = &a.report;
            assert_eq!(
                (r.samples, r.band.low_hz, r.band.high_hz),
                (10_000, 1000.0, 3000.0)
            );
            assert!(
                (r.lines[0].amplitude - 0.3).abs() < 1e-3,
                "{est:?}: {:?}",
                r.lines
            );
            assert!(r.lines[1].amplitude < 1e-3, "{est:?}");
            assert_eq!(r.sidebands.len(), 1);
            assert!((r.sidebands[0].carrier_amplitude - 0.3).abs() < 1e-3);
        }
    }

    #[test]
    fn a_bad_request_is_a_typed_error() {
        let lines = [line("hi", 6000.0)];
        let e = analyze_record(
            am_record(),
            &request(&lines, &[], LineEstimator::LeastSquares),
        )
        .unwrap_err();
        assert!(
            matches!(
                e,
                AnalysisError::Invalid(DiagnosisError::InvalidParameter { field: "lines", .. })
            ),
            "{e}"
        );
        let ok = [line("fm", 50.0)];
        let mut r = request(&ok, &[], LineEstimator::PeakSearch);
        r.slip = 0.5;
        let e = analyze_record(am_record(), &r).unwrap_err();
        assert!(e.to_string().contains("slip"), "{e}");
    }
}
