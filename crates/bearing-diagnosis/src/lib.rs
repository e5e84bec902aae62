//! # bearing-diagnosis
//!
//! Record + machine → a verdict per fault type (outer race, inner race, ball, cage) —
//! **present**, **absent** or **inconclusive** — with the evidence behind it. One owner for the
//! chain that `bearing diagnose`, `bearing analyze`, `bearing sweep` and the validation report
//! run; every step is a public function of its own:
//!
//! | step | function | what |
//! |---|---|---|
//! | pre-processing | [`preprocess`] | mean removal; cepstrum pre-whitening ([`Prewhiten`], default on) |
//! | band choice | [`select_band`] | fast kurtogram among bands wide enough for the fault lines, away from DC and Nyquist; or a fixed band |
//! | envelope | [`envelope_spectrum`] | squared envelope spectrum (Hann) in that band |
//! | fault bands | [`known_lines`], [`fault_bands`] | harmonics with sidebands, trimmed against shaft, mains and the other families' lines |
//! | metrics | [`band_metrics`] | peak, band power, local noise floor, SNR, false-alarm probability |
//! | decision | [`diagnose`] | the stated test of [`decision`] |
//! | speed roughly known | [`estimate_speed`] | with [`DiagnosisOptions::speed_tolerance`]: the shaft speed refined from the record's shaft lines within the tolerance, or the fault bands widened by it ([`speed_refine`]) |
//! | speed that changes | [`diagnose_in_orders`] | the same chain on the order envelope spectrum ([`orders`]) |
//! | band search (default on) | [`search`] | every family's test in every band of the kurtogram's tree (and, opt-in, in the raw record's envelope coherence), the stated probability corrected for the spectra searched; evidence that keeps a fault from being called absent, a present verdict only with [`DiagnosisOptions::band_support`] |
//!
//! An **absent** verdict states its detection limit ([`DetectionLimit`]): the squared-envelope
//! line amplitude, in the record's units squared and relative to its mean square, at which two
//! harmonics would have been called present. A ball is never absent (its defect may leave the
//! rolling track for a whole record): without lines it is inconclusive, with that limit. No
//! stated probability is 0: smaller ones than
//! [`MIN_STATED_PROBABILITY`] print as that bound, with their exact size in
//! `Verdict::false_alarm_log10`.
//!
//! A second, smaller chain measures rather than decides: [`measure`] reads the amplitudes of the
//! lines and sidebands of a family known to be in a record (the paper's `m f_b ± k f_c`), with a
//! fixed band and a chosen line estimator. `bearing sweep` and the validation report run it on
//! simulated responses. [`analysis`] is the report `bearing analyze` prints: statistics, the
//! kurtogram-chosen or given band, the characteristic lines with peak-to-median ratios and the
//! sideband families, read against one known-line set with `measure`'s context rule
//! ([`measure::context_without`]) and estimator names ([`measure::estimator_name`]).
//!
//! **Why these defaults.** Cepstrum pre-whitening followed by the squared envelope spectrum is
//! the benchmark method of Randall & Antoni ("Rolling element bearing diagnostics — a tutorial",
//! MSSP 25 (2011) 485–520) and of Smith & Randall's study of the CWRU data (MSSP 64–65 (2015)
//! 100–131): it removes the discrete shaft lines that otherwise sit in the fault bands. The
//! decision asks for more than one harmonic with the same slip because a single line near a
//! nominal frequency is as often a coincidence (a shaft harmonic, the other bearing on the shaft)
//! as a fault; it is stated as a false-alarm probability under a noise model that holds for any
//! noise level (see [`metrics`]). The thresholds (`line_false_alarm` 1e-3 per harmonic,
//! `fault_false_alarm` 1e-4 per fault type, 2 harmonics, slips within 0.25 %) were fixed from
//! this reasoning and the six training records of `bearing-recordings`, then checked once on the
//! 20-record benchmark; they are not tuned per record.
//!
//! ```
//! use bearing_diagnosis::{diagnose, DiagnosisOptions, FaultKind, Machine, Status};
//! use bearing_kinematics::Geometry;
//! // 4 s at 12 kHz: a 3 kHz resonance struck at BPFO of the CWRU 6205 at 1797 rpm (each impact
//! // 0.5 % early or late at random, as slipping balls do), plus noise.
//! let machine = Machine::inner_rotating(Geometry::cwru_6205(), 1797.0);
//! let bpfo = machine.frequencies()?.bpfo_hz;
//! let fs = 12_000.0;
//! let mut seed = 7u64;
//! let mut uniform = || {
//!     seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
//!     (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
//! };
//! let mut x: Vec<f64> = (0..48_000).map(|_| 0.3 * uniform()).collect();
//! for k in 0..(4.0 * bpfo) as usize {
//!     let t0 = (k as f64 + 0.01 * uniform()) / bpfo;
//!     for i in (t0 * fs).ceil() as usize..((t0 + 0.008) * fs) as usize {
//!         let dt = i as f64 / fs - t0;
//!         if let Some(v) = x.get_mut(i) {
//!             *v += (-dt * 800.0).exp() * (2.0 * std::f64::consts::PI * 3000.0 * dt).sin();
//!         }
//!     }
//! }
//! let d = diagnose(&x, fs, &machine, &DiagnosisOptions::default())?;
//! let outer = d.verdict(FaultKind::OuterRace).unwrap();
//! assert_eq!(outer.status, Status::Present, "{}", outer.reason);
//! assert_eq!(d.present(), vec![FaultKind::OuterRace]);
//! # Ok::<(), bearing_diagnosis::DiagnosisError>(())
//! ```
#![warn(missing_docs)]

pub mod analysis;
pub mod band_select;
pub mod bands;
pub mod decision;
pub mod error;
pub mod machine;
pub mod measure;
pub mod metrics;
pub mod options;
pub mod orders;
pub mod search;
pub mod speed_refine;
pub mod tacholess;

pub use band_select::{min_bandwidth_hz, select_band, select_band_with_kurtogram, BandReport};
pub use bands::{fault_bands, known_lines, BandPlan, FaultBand, KnownLine, LineSource};
pub use decision::{
    format_probability, DetectionLimit, EnvelopeSource, HarmonicEvidence, LineEvidence, Status,
    Verdict, MIN_STATED_PROBABILITY,
};
pub use error::{DiagnosisError, Result};
pub use machine::{FaultFamily, FaultKind, Machine, MAX_MAINS_HZ, MIN_MAINS_HZ};
pub use metrics::{band_false_alarm, band_metrics, BandMetrics};
pub use options::{BandChoice, DiagnosisOptions, EnvelopeKind, Prewhiten};
pub use orders::{
    diagnose_in_orders, diagnose_varying, resolve_speed, resolve_speed_for_machine, ResolvedSpeed,
    SpeedDiagnosis, SpeedInput, SpeedReport, SpeedSource, VaryingSpeed,
};
pub use speed_refine::{estimate_speed, SpeedEstimate};
pub use tacholess::{track_speed_by_faults, FaultLock, FaultTrackedSpeed};

use bearing_signal::{AmplitudeSpectrum, EnvelopeOptions, SpectrumAnalyzer, Statistics, Window};
use serde::Serialize;

/// The diagnosis of one record.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Diagnosis {
    /// One verdict per fault type: outer race, inner race, ball, cage.
    pub verdicts: Vec<Verdict>,
    /// The demodulation band and why it was chosen.
    pub band: BandReport,
    /// Statistics of the record as given (mean removed for none of them but `mean`).
    pub statistics: Statistics,
    /// The record: samples, sample rate, duration, resolution.
    pub record: RecordInfo,
    /// The machine's kinematic lines, Hz.
    pub frequencies: bearing_kinematics::CharacteristicFrequencies,
    /// The options used.
    pub options: DiagnosisOptions,
    /// The most envelope spectra searched for one fault (bands × records, see [`search`]).
    pub spectra_searched: usize,
    /// The envelope spectrum of the primary band (the kurtogram's, of the pre-processed
    /// record): the spectrum a verdict reads unless its own band says otherwise (not
    /// serialised; large).
    #[serde(skip)]
    pub envelope_spectrum: AmplitudeSpectrum,
    /// The known lines up to the analysed range (not serialised).
    #[serde(skip)]
    pub known_lines: Vec<KnownLine>,
    /// The kurtogram the band was chosen from (`None` for a fixed band; not serialised).
    #[serde(skip)]
    pub kurtogram: Option<bearing_signal::Kurtogram>,
    /// With a speed only roughly known ([`DiagnosisOptions::speed_tolerance`] > 0): the speed
    /// refined from the record's shaft lines, or kept with the fault bands widened
    /// ([`speed_refine`]); absent from the JSON otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub speed_estimate: Option<SpeedEstimate>,
}

impl Diagnosis {
    /// The verdict of one fault type.
    pub fn verdict(&self, fault: FaultKind) -> Option<&Verdict> {
        self.verdicts.iter().find(|v| v.fault == fault)
    }

    /// The faults found present.
    pub fn present(&self) -> Vec<FaultKind> {
        present_faults(&self.verdicts)
    }
}

/// The fault types whose verdict among `verdicts` is present, in their order.
pub fn present_faults(verdicts: &[Verdict]) -> Vec<FaultKind> {
    verdicts
        .iter()
        .filter(|v| v.status == Status::Present)
        .map(|v| v.fault)
        .collect()
}

/// Facts of the record.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RecordInfo {
    /// Samples of the record.
    pub samples: usize,
    /// Samples analysed: the first [`fast_fft_len`]`(samples)`.
    pub samples_analysed: usize,
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Duration, s.
    pub duration_s: f64,
    /// Bin width of the envelope spectrum, Hz.
    pub bin_hz: f64,
    /// Resolution of the envelope spectrum (3 × ENBW × bin, the limit below which two lines are
    /// not told apart), Hz.
    pub resolution_hz: f64,
}

/// Smallest record accepted (samples).
pub const MIN_SAMPLES: usize = 1024;

/// The largest length ≤ `n` whose only prime factors are 2, 3 and 5 (FFTs of such lengths are
/// fast; a length with a large prime factor takes the slow Bluestein path). 5-smooth numbers are
/// dense: for n ≥ 10⁴ the result keeps more than 98 % of the samples.
pub fn fast_fft_len(n: usize) -> usize {
    let smooth = |mut m: usize| {
        for p in [2, 3, 5] {
            while m > 0 && m.is_multiple_of(p) {
                m /= p;
            }
        }
        m == 1
    };
    (1..=n).rev().find(|&m| smooth(m)).unwrap_or(n)
}

/// Mean removal and the chosen pre-whitening.
pub fn preprocess(
    x: &[f64],
    prewhiten: Prewhiten,
    analyzer: &mut SpectrumAnalyzer,
) -> Result<Vec<f64>> {
    let mut centred = x.to_vec();
    preprocess_in_place(&mut centred, prewhiten, analyzer)?;
    Ok(centred)
}

/// [`preprocess`] in place: `x` is replaced by the pre-processed record (the same bits), with no
/// second copy of it (the pre-whitening needs its spectrum, about `x`'s bytes, in `analyzer`).
pub fn preprocess_in_place(
    x: &mut [f64],
    prewhiten: Prewhiten,
    analyzer: &mut SpectrumAnalyzer,
) -> Result<()> {
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    for v in x.iter_mut() {
        *v -= mean;
    }
    match prewhiten {
        Prewhiten::None => Ok(()),
        Prewhiten::Cepstrum => analyzer
            .cepstrum_prewhiten_in_place(x)
            .map_err(DiagnosisError::signal("cepstrum pre-whitening")),
    }
}

/// The (squared) envelope spectrum of `x` in `band`, Hann window, no zero padding.
pub fn envelope_spectrum(
    x: &[f64],
    fs_hz: f64,
    band: &BandReport,
    kind: EnvelopeKind,
    analyzer: &mut SpectrumAnalyzer,
) -> Result<AmplitudeSpectrum> {
    Ok(analyzer
        .envelope_spectrum(x, fs_hz, &envelope_options(band, kind))
        .map_err(DiagnosisError::signal("envelope spectrum"))?
        .spectrum)
}

/// The envelope of the chain: in `band`, squared or not, Hann window, no zero padding.
fn envelope_options(band: &BandReport, kind: EnvelopeKind) -> EnvelopeOptions {
    EnvelopeOptions {
        band: Some(band.band()),
        squared: kind == EnvelopeKind::Squared,
        window: Window::Hann,
        n_fft: None,
    }
}

fn check_record(x: &[f64], fs_hz: f64) -> Result<Statistics> {
    error::check_positive("fs_hz", fs_hz)?;
    bearing_signal::check_sample_rate_named("fs_hz", fs_hz).map_err(DiagnosisError::Record)?;
    if x.len() < MIN_SAMPLES {
        return Err(DiagnosisError::Record(
            bearing_signal::SignalError::TooShort {
                field: "record",
                len: x.len(),
                min: MIN_SAMPLES,
            },
        ));
    }
    let statistics = bearing_signal::statistics(x).map_err(DiagnosisError::Record)?;
    // A dead sensor: four verdicts computed from round-off otherwise.
    bearing_signal::check_has_signal("record", x).map_err(DiagnosisError::Record)?;
    Ok(statistics)
}

/// Diagnoses `record` sampled at `fs_hz` from `machine` (see the crate docs for the chain).
///
/// Works on a copy of the record's analysed part; [`diagnose_record`] takes the record's buffer
/// instead and needs one record size less.
///
/// # Errors
/// [`DiagnosisError`] naming the field: an empty, short or non-finite record, a record with no
/// signal ([`bearing_signal::check_has_signal`]: constant, all zero, or spanning at most
/// [`bearing_signal::NO_SIGNAL_RELATIVE_RANGE`] of its magnitude), fs ≤ 0 or above
/// [`bearing_signal::MAX_SAMPLE_RATE_HZ`], speed ≤ 0, a mains frequency outside
/// [`MIN_MAINS_HZ`]..=[`MAX_MAINS_HZ`],
/// an option out of range, a fixed band above Nyquist or narrower than the fault lines.
pub fn diagnose(
    record: &[f64],
    fs_hz: f64,
    machine: &Machine,
    options: &DiagnosisOptions,
) -> Result<Diagnosis> {
    let statistics = check_inputs(record, fs_hz, machine, options)?;
    let used = record[..fast_fft_len(record.len())].to_vec();
    diagnose_analysed(used, record.len(), statistics, fs_hz, machine, options)
}

/// [`diagnose`] of a record it takes: the same diagnosis, the record's buffer used as the work
/// space of the chain. Memory at each stage, in record sizes: the pre-processed record and its
/// spectrum while pre-whitening (2); the record and the fast kurtogram's band signals (3,
/// [`bearing_signal::fast_kurtogram`]); the record's spectrum, `Re z` and `Im z` of the envelope
/// (3, [`SpectrumAnalyzer::envelope_spectrum_of`]); plus, during each FFT, its plan (about 1.5).
/// Measured peak: about 4.5 times the record's f64 bytes.
///
/// # Errors
/// As [`diagnose`].
pub fn diagnose_record(
    mut record: Vec<f64>,
    fs_hz: f64,
    machine: &Machine,
    options: &DiagnosisOptions,
) -> Result<Diagnosis> {
    let statistics = check_inputs(&record, fs_hz, machine, options)?;
    let samples = record.len();
    record.truncate(fast_fft_len(samples));
    diagnose_analysed(record, samples, statistics, fs_hz, machine, options)
}

/// The checks of [`diagnose`] before any work; the record's statistics.
fn check_inputs(
    record: &[f64],
    fs_hz: f64,
    machine: &Machine,
    options: &DiagnosisOptions,
) -> Result<Statistics> {
    options.check()?;
    machine.check()?;
    check_record(record, fs_hz)
}

/// The chain on `x`, the first [`fast_fft_len`] samples of a record of `samples` samples (every
/// FFT of the chain then avoids the slow prime-length path; ≥ 98 % of any record of 10⁴ samples
/// or more). `x` is pre-processed in place and ends as the envelope's work space.
fn diagnose_analysed(
    mut x: Vec<f64>,
    samples: usize,
    statistics: Statistics,
    fs_hz: f64,
    machine: &Machine,
    options: &DiagnosisOptions,
) -> Result<Diagnosis> {
    let span = tracing::info_span!("diagnose", samples, fs_hz);
    let _g = span.enter();
    let used = x.len();
    preprocess_in_place(&mut x, Prewhiten::None, &mut SpectrumAnalyzer::new())?;
    // The raw record's spectrum (the pre-whitened one follows from it without a transform).
    let raw = SpectrumAnalyzer::without_plan_cache()
        .record_spectrum(&x, fs_hz)
        .map_err(DiagnosisError::signal("record spectrum"))?;
    // A roughly known speed refined from the shaft lines (or the fault bands widened).
    let (refined_machine, refined_options, speed_estimate) =
        speed_refine::refined_inputs(&raw, machine, options)?;
    let user_options = options;
    let (machine, options) = (&refined_machine, &refined_options);
    let families = machine.fault_families()?;
    if options.prewhiten == Prewhiten::Cepstrum {
        preprocess_in_place(
            &mut x,
            options.prewhiten,
            &mut SpectrumAnalyzer::without_plan_cache(),
        )?;
    }
    let (band, kurtogram) = select_band_with_kurtogram(&x, fs_hz, &families, options)?;
    tracing::debug!(low = band.low_hz, high = band.high_hz, "demodulation band");
    let chain = search::Chain {
        machine,
        families: &families,
        options,
        fs_hz,
        orders: false,
    };
    let mut outcome = match options.envelope {
        EnvelopeKind::Squared => {
            drop(x);
            searched_outcome(&chain, &raw, &band, kurtogram.as_ref())?
        }
        EnvelopeKind::Plain => single_spectrum(&chain, x, &band, options)?,
    };
    let chosen = std::mem::take(&mut outcome.chosen);
    let raw_primary = outcome
        .raw_primary
        .as_ref()
        .map(|r| (r.candidates.as_slice(), r.envelope_mean));
    let parts = Parts::of(&outcome.primary, chosen, raw_primary, outcome.max_hz);
    let verdicts = decide_with_limits(&chain, parts, &statistics, &band);
    drop(raw);
    let primary = outcome.primary;
    let bin_hz = primary.spectrum.axis.bin_width_hz();
    let resolution_hz = primary.spectrum.resolution_hz();
    Ok(Diagnosis {
        verdicts,
        band,
        statistics,
        record: RecordInfo {
            samples,
            samples_analysed: used,
            sample_rate_hz: fs_hz,
            duration_s: samples as f64 / fs_hz,
            bin_hz,
            resolution_hz,
        },
        frequencies: machine.frequencies()?,
        options: *user_options,
        spectra_searched: outcome.spectra,
        envelope_spectrum: primary.spectrum,
        known_lines: primary.known,
        kurtogram,
        speed_estimate,
    })
}

/// The squared-envelope chain: the primary band of the default record, and with the options'
/// band search and raw envelope the other spectra of [`search`]; the raw record's primary band
/// is read in any case for the detection limits.
fn searched_outcome(
    chain: &search::Chain<'_>,
    raw: &bearing_signal::RecordSpectrum,
    band: &BandReport,
    kurtogram: Option<&bearing_signal::Kurtogram>,
) -> Result<search::Outcome> {
    let options = chain.options;
    let pw = (options.prewhiten == Prewhiten::Cepstrum).then(|| raw.prewhitened());
    let mut records: Vec<(EnvelopeSource, &bearing_signal::RecordSpectrum)> = Vec::new();
    if let Some(p) = &pw {
        records.push((EnvelopeSource::Prewhitened, p));
    }
    if pw.is_none() {
        records.push((EnvelopeSource::Raw, raw));
    } else if options.raw_envelope {
        records.push((EnvelopeSource::RawCoherence, raw));
    }
    let narrowest = chain
        .families
        .iter()
        .map(|f| min_bandwidth_hz(&[*f], options.sidebands, options.min_band_multiple))
        .fold(f64::INFINITY, f64::min);
    let tree = kurtogram.filter(|_| options.band_search);
    let bands = search::candidate_bands(band, tree, narrowest);
    let mut outcome = chain.search(&records, &bands)?;
    if outcome.raw_primary.is_none() {
        // Read for the detection limits only (in the record's units).
        let raw_band = chain.evaluate(
            &mut SpectrumAnalyzer::new(),
            raw,
            band.band(),
            EnvelopeSource::Raw,
        )?;
        outcome.raw_primary = Some(raw_band.into());
    }
    Ok(outcome)
}

/// The plain-envelope chain: one spectrum, the kurtogram's band of the pre-processed record.
fn single_spectrum(
    chain: &search::Chain<'_>,
    x: Vec<f64>,
    band: &BandReport,
    options: &DiagnosisOptions,
) -> Result<search::Outcome> {
    let spectrum = SpectrumAnalyzer::without_plan_cache()
        .envelope_spectrum_of(x, chain.fs_hz, &envelope_options(band, options.envelope))
        .map_err(DiagnosisError::signal("envelope spectrum"))?
        .spectrum;
    let source = match options.prewhiten {
        Prewhiten::Cepstrum => EnvelopeSource::Prewhitened,
        Prewhiten::None => EnvelopeSource::Raw,
    };
    let primary = chain.evaluate_spectrum(spectrum, band.band(), source);
    Ok(search::Outcome {
        chosen: primary.candidates.clone(),
        max_hz: primary.max_hz,
        raw_primary: None,
        primary,
        spectra: 1,
    })
}

/// What the cross-family decision reads of a search.
struct Parts<'a> {
    chosen: Vec<decision::Candidate>,
    /// The raw record's primary band: every family's evidence and its mean squared envelope
    /// (units²; NaN where not known, as in the order domain).
    raw_primary: Option<(&'a [decision::Candidate], f64)>,
    max_hz: f64,
    resolution_hz: f64,
    bin_hz: f64,
}

impl<'a> Parts<'a> {
    /// The parts of a search read in `primary`'s spectrum (its resolution and bin width).
    fn of(
        primary: &search::Searched,
        chosen: Vec<decision::Candidate>,
        raw_primary: Option<(&'a [decision::Candidate], f64)>,
        max_hz: f64,
    ) -> Self {
        Parts {
            chosen,
            raw_primary,
            max_hz,
            resolution_hz: primary.spectrum.resolution_hz(),
            bin_hz: primary.spectrum.axis.bin_width_hz(),
        }
    }
}

/// The verdicts from each family's chosen spectrum, and the detection limit of each absent one
/// (read in the raw record's primary band).
fn decide_with_limits(
    chain: &search::Chain<'_>,
    parts: Parts<'_>,
    statistics: &Statistics,
    band: &BandReport,
) -> Vec<Verdict> {
    let ctx = decision::Inputs {
        band_hz: [band.low_hz, band.high_hz],
        source: EnvelopeSource::Prewhitened,
        families: chain.families,
        bands: &[],
        metrics: &[],
        options: chain.options,
        bin_hz: parts.bin_hz,
        resolution_hz: parts.resolution_hz,
        max_hz: parts.max_hz,
        orders: chain.orders,
    };
    let mut verdicts = decision::decide_candidates(&ctx, parts.chosen);
    let mean_square = statistics.std_dev * statistics.std_dev;
    for (i, v) in verdicts.iter_mut().enumerate() {
        if v.status != Status::Absent {
            continue;
        }
        let Some((raw, envelope_mean)) = parts.raw_primary.and_then(|(r, m)| Some((r.get(i)?, m)))
        else {
            continue;
        };
        // The raw record's primary band at the primary spectrum's weight.
        let w = search::weight(true, v.spectra_searched);
        if let Some(reason) = raw_lines_contradict_absence(raw, w, band, chain.options) {
            v.status = Status::Inconclusive;
            v.reason = reason;
            continue;
        }
        let means = (mean_square, envelope_mean);
        v.detection_limit = search::detection_limit(raw, band.band(), w, means, chain.options);
        if let Some(l) = &v.detection_limit {
            v.reason.push_str(&limit_text(l));
            if l.train_fraction.is_some_and(|f| f >= 1.0) {
                v.status = Status::Inconclusive;
                v.reason.push_str(
                    ": more than any impulse train in this band can give, so the record could \
                     not have shown the fault",
                );
            }
        }
    }
    ball_absence_not_concluded(&mut verdicts);
    verdicts
}

/// The detection limit as an absent verdict's reason states it.
fn limit_text(l: &DetectionLimit) -> String {
    let share = match l.train_fraction {
        Some(f) => format!(
            ", lines a fault's impulse train gives only if it carries at least {} of the band's \
             envelope power",
            percent(f)
        ),
        None => String::new(),
    };
    format!(
        "; the test would have called lines of {:.2e} (units²; {:.1e} of the record's mean \
         square) in the raw envelope of {:.0}–{:.0} Hz, and lines of {:.2e} with probability \
         {}{share}",
        l.amplitude,
        l.relative_to_mean_square,
        l.band_hz[0],
        l.band_hz[1],
        l.amplitude_detected,
        search::DETECTION_PROBABILITY
    )
}

/// A fraction as a percentage with two significant digits (at least 0.01 %).
fn percent(f: f64) -> String {
    let p = 100.0 * f;
    if p >= 10.0 {
        format!("{p:.0} %")
    } else if p >= 1.0 {
        format!("{p:.1} %")
    } else {
        format!("{:.2} %", p.max(0.01))
    }
}

/// A ball the envelope finds no lines of is **inconclusive**, never absent: the detection limit
/// binds a defect that strikes the races once per spin, but a defect on a ball strikes only while
/// it lies on the ball's rolling track, and the track wanders with the ball's spin axis, so a
/// defective ball can leave a record without its lines (Smith & Randall, MSSP 64–65 (2015)
/// 100–131, found most of the CWRU ball faults undiagnosable; two training records, B007 at
/// 0 and 1 hp, show no ball line, no cage-rate line and no impulsiveness in any band). The
/// reason keeps the detection limit, and names the cage-rate modulation where the cage verdict
/// holds a detected line: a ball defect carried in and out of the load zone modulates the
/// envelope at that rate (Randall & Antoni, MSSP 25 (2011) 485–520, §2.2).
fn ball_absence_not_concluded(verdicts: &mut [Verdict]) {
    let cage = verdicts
        .iter()
        .find(|v| v.fault == FaultKind::Cage)
        .and_then(|c| {
            c.harmonics
                .iter()
                .filter(|h| h.line.detected && h.line.sideband == 0)
                .filter_map(|h| Some((h.line.harmonic, h.line.metrics?.false_alarm_probability)))
                .min_by(|a, b| a.1.total_cmp(&b.1))
        });
    let Some(ball) = verdicts
        .iter_mut()
        .find(|v| v.fault == FaultKind::Ball && v.status == Status::Absent)
    else {
        return;
    };
    ball.status = Status::Inconclusive;
    ball.reason.push_str(
        "; but a defect on a ball strikes the races only while it lies on the ball's rolling \
         track, which wanders with the spin axis, so the envelope cannot rule a ball defect out",
    );
    if let Some((h, p)) = cage {
        ball.reason.push_str(&format!(
            "; and the envelope is modulated at the cage rate (its harmonic {h} detected, \
             false-alarm probability {p:.1e}), as a ball defect carried in and out of the load \
             zone modulates it"
        ));
    }
}

/// Why a family the pre-whitened envelope calls absent is not: its lines stand in the raw
/// record's squared envelope spectrum of the same band (`raw`, read at the primary spectrum's
/// weight `w`) as the options would call a fault present there (at least `min_harmonics`
/// agreeing harmonics, false-alarm probability at most `fault_false_alarm`). "Absent" says the
/// record holds none of the fault's lines; these are lines the pre-whitening removed as strictly
/// periodic, either the train of a defect on elements that do not slip or discrete lines of the
/// machine at the fault's frequencies (race waviness, another source; their phases tell them
/// apart only over a broad band, [`EnvelopeSource::RawCoherence`]). Either way the record cannot
/// rule the fault out. `None` when the raw envelope holds no such lines.
fn raw_lines_contradict_absence(
    raw: &decision::Candidate,
    w: f64,
    band: &BandReport,
    options: &DiagnosisOptions,
) -> Option<String> {
    let log10 = (raw.verdict.false_alarm_log10 - w.log10()).min(0.0);
    let agreeing = raw.group.len();
    if agreeing < options.min_harmonics as usize || log10 > options.fault_false_alarm.log10() {
        return None;
    }
    let slip = raw.verdict.slip.unwrap_or(0.0);
    Some(format!(
        "no harmonic above the noise in the pre-whitened envelope, but the raw envelope of \
         {:.0}–{:.0} Hz holds {agreeing} agreeing harmonics at slip {:+.2} % (false-alarm \
         probability {}): a strictly periodic train (a defect on elements that do not slip) or \
         discrete lines of the machine at the fault's frequencies (race waviness, another \
         source); the record cannot rule the fault out",
        band.low_hz,
        band.high_hz,
        100.0 * slip,
        decision::format_probability(log10)
    ))
}

/// The plan of the fault bands and known lines for a spectrum of this resolution and bin width.
pub(crate) fn band_plan(
    machine: &Machine,
    options: &DiagnosisOptions,
    resolution_hz: f64,
    bin_hz: f64,
) -> BandPlan {
    BandPlan {
        harmonics: options.harmonics,
        sidebands: options.sidebands,
        slip: options.slip,
        resolution_hz,
        bin_hz,
        shaft_hz: machine.shaft_hz(),
        mains_hz: machine.mains_hz,
    }
}

/// The highest modulation frequency the envelope of `band` holds: the band width, and no more
/// than the band's upper edge or the Nyquist limit.
pub(crate) fn max_modulation_hz(band: &bearing_signal::Band, fs_hz: f64) -> f64 {
    band.high_hz
        .min(0.5 * fs_hz)
        .min(band.high_hz - band.low_hz)
}

/// The metrics of each fault band, measured around its family's fundamental (the band's
/// nominal frequency when the family is not found).
pub(crate) fn metrics_of_bands(
    families: &[FaultFamily],
    bands: &[FaultBand],
    spectrum: &AmplitudeSpectrum,
    known: &[KnownLine],
) -> Vec<Option<BandMetrics>> {
    let mut scratch = Vec::new();
    bands
        .iter()
        .map(|b| {
            let f0 = families
                .iter()
                .find(|f| f.fault == b.fault)
                .map_or(b.nominal_hz, |f| f.fundamental_hz);
            band_metrics(spectrum, b, f0, known, &mut scratch)
        })
        .collect()
}
