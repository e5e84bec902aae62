//! The lines and sidebands of a known line family in a record, with a fixed demodulation band:
//! the measurement `bearing sweep` and the validation report make on simulated responses.
//!
//! [`diagnose`](crate::diagnose) asks *whether* a fault is there, choosing its band and reading
//! fault bands against a noise floor. This module asks *how large* the lines of a family known to
//! be there are — the family of the paper's cage fault (model.md §7; Chen et al. 2022, §4):
//! carriers `m·f_b` (ball spin) with sidebands `m·f_b ± k·f_c` (cage), the cage harmonics `k·f_c`
//! and the varying-compliance line `f_VC` ([`LineFamily`]). One chain, each step public:
//!
//! 1. [`demodulate`]: mean removal; Hilbert envelope of the full band (model.md §7) or of a fixed
//!    [`Band`]; optionally the envelope's mean removed and the envelope decimated to about
//!    [`DemodulationOptions::envelope_rate_hz`] (zero-phase anti-alias filter of
//!    `bearing_signal::decimate`, flat to < 1e-4 below a quarter of the new rate), and the Hann
//!    envelope spectrum of the record (`bearing_signal::envelope_spectrum`).
//! 2. [`context_lines`]: the other known lines the estimate models (least squares) or guards
//!    against (peak search): the lattice `|m f_b + n f_c|` ([`Context::Lattice`]) or the family's
//!    own lines ([`Context::Family`]).
//! 3. [`measure_lines`], [`measure_sidebands`]: amplitudes by one of bearing-signal's
//!    [`Estimator`]s, each line with its resolution flag. A peak search reads the stored envelope
//!    spectrum when its window is the estimator's, otherwise the spectrum of the envelope signal;
//!    a peak-search line is also flagged unresolved when its search window holds another known
//!    line, since the search may then return that line's peak.
//!
//! ```
//! use bearing_diagnosis::measure::{
//!     demodulate, measure_sidebands, Context, DemodulationOptions, FitOptions, LineFamily,
//! };
//! use bearing_signal::{Estimator, SpectrumAnalyzer};
//! // 2 s at 20 kHz: a 5 kHz carrier amplitude-modulated at f_b = 142.5 Hz and its lower
//! // sidebands f_b − f_c, f_b − 2 f_c (f_c = 36 Hz).
//! let (fs, fb, fc) = (20_000.0, 142.5, 36.0);
//! let x: Vec<f64> = (0..40_000)
//!     .map(|i| {
//!         let t = i as f64 / fs;
//!         let m = 1.0
//!             + 0.02 * (2.0 * std::f64::consts::PI * fb * t).cos()
//!             + 0.05 * (2.0 * std::f64::consts::PI * (fb - fc) * t).cos()
//!             + 0.10 * (2.0 * std::f64::consts::PI * (fb - 2.0 * fc) * t).cos();
//!         m * (2.0 * std::f64::consts::PI * 5000.0 * t).cos()
//!     })
//!     .collect();
//! let mut an = SpectrumAnalyzer::new();
//! let env = demodulate(&x, fs, &DemodulationOptions::default(), &mut an)?;
//! let family = LineFamily::new(fb, fc, None)?;
//! let fit = FitOptions { context: Context::Family, estimator: Estimator::LeastSquares };
//! let f = measure_sidebands(&env.view(), &family, 1, 2, &fit, &mut an)?;
//! assert!((f.lower[0].amplitude - 0.05).abs() < 1e-3 && (f.lower[1].amplitude - 0.10).abs() < 1e-3);
//! assert!(f.upper[0].amplitude < 1e-3);
//! # Ok::<(), bearing_diagnosis::DiagnosisError>(())
//! ```

use crate::error::{check_positive, DiagnosisError, Result};
use bearing_kinematics::CharacteristicFrequencies;
use bearing_signal::{
    same_line, AmplitudeSpectrum, Band, EnvelopeOptions, Estimator, LineEstimate, LineFit,
    SidebandFamily, SpectrumAnalyzer,
};

/// Envelope rate of the validation report's least-squares fits, Hz.
pub const REPORT_ENVELOPE_RATE_HZ: f64 = 5000.0;
/// Largest |m| of the report's lattice `m f_b + n f_c`.
pub const REPORT_LATTICE_MAX_M: u32 = 4;
/// Highest frequency of the report's lattice, Hz.
pub const REPORT_LATTICE_MAX_HZ: f64 = 800.0;

/// The lines of the family (model.md §7): ball spin `f_b`, cage `f_c`, and `f_VC` when known.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineFamily {
    /// Ball-spin frequency f_b: the carriers are its multiples, Hz.
    pub ball_spin_hz: f64,
    /// Cage frequency f_c: the sideband spacing, Hz.
    pub cage_hz: f64,
    /// Varying-compliance frequency f_VC, Hz (a line of [`Context::Family`] when given).
    pub varying_compliance_hz: Option<f64>,
}

impl LineFamily {
    /// A family from its frequencies.
    ///
    /// # Errors
    /// [`DiagnosisError::InvalidParameter`] when a frequency is not finite and > 0.
    pub fn new(
        ball_spin_hz: f64,
        cage_hz: f64,
        varying_compliance_hz: Option<f64>,
    ) -> Result<Self> {
        check_positive("ball_spin_hz", ball_spin_hz)?;
        check_positive("cage_hz", cage_hz)?;
        if let Some(f) = varying_compliance_hz {
            check_positive("varying_compliance_hz", f)?;
        }
        Ok(Self {
            ball_spin_hz,
            cage_hz,
            varying_compliance_hz,
        })
    }

    /// The family of a bearing's kinematic lines.
    ///
    /// # Errors
    /// As [`LineFamily::new`].
    pub fn of(f: &CharacteristicFrequencies) -> Result<Self> {
        Self::new(f.ball_spin_hz, f.cage_hz, Some(f.varying_compliance_hz))
    }
}

/// How the record is demodulated.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DemodulationOptions {
    /// Fixed demodulation band; `None`: the full-band envelope of model.md §7.
    pub band: Option<Band>,
    /// Decimate the (mean-removed) envelope by `round(fs / rate)` before the fits; `None`: keep
    /// the record's rate and the envelope's mean.
    pub envelope_rate_hz: Option<f64>,
    /// Also compute the Hann envelope spectrum of the record (for plots and peak searches).
    pub spectrum: bool,
}

impl DemodulationOptions {
    /// The validation report's: full band, envelope at [`REPORT_ENVELOPE_RATE_HZ`], spectrum.
    pub fn report() -> Self {
        Self {
            band: None,
            envelope_rate_hz: Some(REPORT_ENVELOPE_RATE_HZ),
            spectrum: true,
        }
    }
}

/// The demodulated record.
#[derive(Debug, Clone, PartialEq)]
pub struct Envelope {
    /// The envelope signal (decimated and mean-removed when asked for).
    pub signal: Vec<f64>,
    /// Its sample rate, Hz.
    pub sample_rate_hz: f64,
    /// The Hann envelope spectrum of the full-rate record, when asked for.
    pub spectrum: Option<AmplitudeSpectrum>,
    /// Record length, s.
    pub duration_s: f64,
}

impl Envelope {
    /// A borrowed view for the estimates.
    pub fn view(&self) -> EnvelopeView<'_> {
        EnvelopeView {
            signal: &self.signal,
            sample_rate_hz: self.sample_rate_hz,
            spectrum: self.spectrum.as_ref(),
        }
    }
}

/// A borrowed envelope: what [`measure_lines`] and [`measure_sidebands`] read.
#[derive(Debug, Clone, Copy)]
pub struct EnvelopeView<'a> {
    /// The envelope signal.
    pub signal: &'a [f64],
    /// Its sample rate, Hz.
    pub sample_rate_hz: f64,
    /// An envelope spectrum a peak search may read (see the module docs).
    pub spectrum: Option<&'a AmplitudeSpectrum>,
}

/// Step 1: the envelope of `x` sampled at `fs_hz` (see the module docs).
///
/// # Errors
/// fs ≤ 0, a rate ≤ 0, a record too short or non-finite, a band outside the record's range.
pub fn demodulate(
    x: &[f64],
    fs_hz: f64,
    options: &DemodulationOptions,
    analyzer: &mut SpectrumAnalyzer,
) -> Result<Envelope> {
    check_positive("fs_hz", fs_hz)?;
    if let Some(rate) = options.envelope_rate_hz {
        check_positive("envelope_rate_hz", rate)?;
    }
    let spectrum = if options.spectrum {
        let opts = EnvelopeOptions {
            band: options.band,
            ..EnvelopeOptions::default()
        };
        let es = analyzer
            .envelope_spectrum(x, fs_hz, &opts)
            .map_err(DiagnosisError::signal("envelope spectrum"))?;
        Some(es.spectrum)
    } else {
        None
    };
    let mean = x.iter().sum::<f64>() / x.len().max(1) as f64;
    let centred: Vec<f64> = x.iter().map(|v| v - mean).collect();
    let mut env = analyzer
        .envelope(&centred, fs_hz, options.band.as_ref())
        .map_err(DiagnosisError::signal("envelope"))?;
    let (signal, sample_rate_hz) = match options.envelope_rate_hz {
        None => (env, fs_hz),
        Some(rate) => {
            let em = env.iter().sum::<f64>() / env.len().max(1) as f64;
            env.iter_mut().for_each(|v| *v -= em);
            let factor = ((fs_hz / rate).round() as usize).max(1);
            let d = bearing_signal::decimate(&env, fs_hz, factor)
                .map_err(DiagnosisError::signal("decimate the envelope"))?;
            (d.signal, d.sample_rate_hz)
        }
    };
    Ok(Envelope {
        signal,
        sample_rate_hz,
        spectrum,
        duration_s: x.len() as f64 / fs_hz,
    })
}

/// Which other known lines an estimate models or guards against.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Context {
    /// The lattice `|m f_b + n f_c|`, |m| ≤ `max_m`, 0 < f ≤ `max_hz` ([`lattice`]): every line
    /// in the model, so none leaks into another (the report's, on records of ≥ 0.5 s).
    Lattice {
        /// Largest |m|.
        max_m: u32,
        /// Highest frequency, Hz.
        max_hz: f64,
    },
    /// The family's own lines ([`family_lines`]). A least-squares fit leaves out of its model
    /// the lines closer than its resolution limit to a target or to each other
    /// ([`context_without`]), so that a short record stays solvable (the sweep's).
    Family,
}

impl Context {
    /// The validation report's lattice (|m| ≤ 4, up to 800 Hz).
    pub fn report() -> Self {
        Context::Lattice {
            max_m: REPORT_LATTICE_MAX_M,
            max_hz: REPORT_LATTICE_MAX_HZ,
        }
    }
}

/// How the lines are estimated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitOptions {
    /// The other known lines.
    pub context: Context,
    /// The estimator.
    pub estimator: Estimator,
}

/// Distinct positive frequencies |m f_b + n f_c| ≤ `max_hz`, |m| ≤ `max_m`, sorted.
pub fn lattice(f_b: f64, f_c: f64, max_m: u32, max_hz: f64) -> Vec<f64> {
    let max_m = i64::from(max_m);
    let mut v: Vec<f64> = Vec::new();
    let n_max = ((max_hz + max_m as f64 * f_b) / f_c + 1.0).ceil() as i64;
    for m in -max_m..=max_m {
        for n in -n_max..=n_max {
            let f = m as f64 * f_b + n as f64 * f_c;
            if f > 1e-6 && f <= max_hz && !v.iter().any(|g| (g - f).abs() < 1e-6) {
                v.push(f);
            }
        }
    }
    v.sort_by(|a, b| a.total_cmp(b));
    v
}

/// The family's own lines: `k f_c` (k = 1..4), `f_VC`, `m f_b + k f_c` (m = 1..3, |k| ≤ 2),
/// those in (0, `nyquist_hz`), in that order.
pub fn family_lines(family: &LineFamily, nyquist_hz: f64) -> Vec<f64> {
    let (fb, fc) = (family.ball_spin_hz, family.cage_hz);
    let mut known: Vec<f64> = (1..=4).map(|k| k as f64 * fc).collect();
    known.extend(family.varying_compliance_hz);
    for m in 1..=3 {
        for k in -2i32..=2 {
            known.push(m as f64 * fb + f64::from(k) * fc);
        }
    }
    known.retain(|f| *f > 0.0 && *f < nyquist_hz);
    known
}

/// Step 2: the context lines of `context` below `nyquist_hz`.
pub fn context_lines(family: &LineFamily, context: &Context, nyquist_hz: f64) -> Vec<f64> {
    match *context {
        Context::Lattice { max_m, max_hz } => {
            let mut v = lattice(family.ball_spin_hz, family.cage_hz, max_m, max_hz);
            v.retain(|f| *f < nyquist_hz);
            v
        }
        Context::Family => family_lines(family, nyquist_hz),
    }
}

/// `context` without the lines that lie within `min_gap_hz` of one of `lines` or of a context
/// line kept before them, and without lines ≤ 0 (a duplicate or an unresolvable neighbour makes
/// the least-squares model singular; such a neighbour still shows up as the estimate's
/// unresolved flag when it is a target).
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

/// The distinct lines of `lines` (by [`same_line`]), in the order of their first occurrence:
/// each is estimated once (f_VC coincides with BPFO or BPFI when one race is fixed).
pub fn unique_lines(lines: &[f64]) -> Vec<f64> {
    let mut uniq: Vec<f64> = Vec::new();
    for &f in lines {
        if !uniq.iter().any(|&u| same_line(u, f)) {
            uniq.push(f);
        }
    }
    uniq
}

/// Short name of an estimator, as the analysis report and the sweep table print it (its
/// search width in Hz).
pub fn estimator_name(e: &Estimator) -> String {
    estimator_name_in(e, "Hz")
}

/// [`estimator_name`] with the search width in `unit`, the unit of the envelope's axis: "Hz",
/// or "orders" for an analysis through a varying speed (whose lines are orders of the shaft).
pub fn estimator_name_in(e: &Estimator, unit: &str) -> String {
    match e {
        Estimator::LeastSquares => "least-squares".into(),
        Estimator::WeightedLeastSquares { window } => format!("least-squares({window:?}-weighted)"),
        Estimator::PeakSearch {
            window,
            search_half_width_hz,
            resolution_factor,
        } => {
            format!(
                "peak-search({window:?} +-{search_half_width_hz:.3} {unit} k={resolution_factor})"
            )
        }
    }
}

/// The context an estimate of `targets` uses (see [`Context`]).
fn model_context(
    env: &EnvelopeView<'_>,
    family: &LineFamily,
    targets: &[f64],
    options: &FitOptions,
) -> Vec<f64> {
    let all = context_lines(family, &options.context, 0.5 * env.sample_rate_hz);
    match options.context {
        Context::Lattice { .. } => all,
        Context::Family => {
            let gap = match options.estimator {
                Estimator::LeastSquares | Estimator::WeightedLeastSquares { .. } => options
                    .estimator
                    .resolution_limit_hz(env.signal.len(), env.sample_rate_hz),
                Estimator::PeakSearch { .. } => 0.0,
            };
            context_without(&all, targets, gap)
        }
    }
}

/// Estimates `lines` against `context` (module docs, step 3).
fn estimate(
    env: &EnvelopeView<'_>,
    lines: &[f64],
    context: &[f64],
    estimator: &Estimator,
    analyzer: &mut SpectrumAnalyzer,
) -> Result<LineFit> {
    let Estimator::PeakSearch {
        window,
        search_half_width_hz: half,
        resolution_factor,
    } = *estimator
    else {
        return analyzer
            .estimate_lines(env.signal, env.sample_rate_hz, lines, context, estimator)
            .map_err(DiagnosisError::signal("least-squares line fit"));
    };
    let mut fit = match env.spectrum.filter(|s| s.window == window) {
        Some(s) => bearing_signal::peak_search_lines(s, lines, context, half, resolution_factor),
        None => analyzer.estimate_lines(env.signal, env.sample_rate_hz, lines, context, estimator),
    }
    .map_err(DiagnosisError::signal("peak search"))?;
    for l in fit.lines.iter_mut() {
        let crowded = context
            .iter()
            .chain(lines)
            .any(|&g| (g - l.nominal_hz).abs() > 1e-9 && (g - l.nominal_hz).abs() <= half);
        if crowded {
            l.resolved = false;
        }
    }
    fit.all_resolved = fit.lines.iter().all(|l| l.resolved);
    Ok(fit)
}

/// Step 3: the amplitudes of `targets` in the envelope. Targets may repeat (f_VC = f_b on some
/// bearings): each distinct line is estimated once, and the fit has one estimate per target, in
/// the order given.
///
/// # Errors
/// A target outside (0, Nyquist), a record too short for the model, a singular fit.
pub fn measure_lines(
    env: &EnvelopeView<'_>,
    family: &LineFamily,
    targets: &[f64],
    options: &FitOptions,
    analyzer: &mut SpectrumAnalyzer,
) -> Result<LineFit> {
    let uniq = unique_lines(targets);
    let context = model_context(env, family, &uniq, options);
    let mut fit = estimate(env, &uniq, &context, &options.estimator, analyzer)?;
    let by_target: Option<Vec<LineEstimate>> = targets
        .iter()
        .map(|&f| {
            fit.lines
                .iter()
                .find(|l| same_line(l.nominal_hz, f))
                .cloned()
        })
        .collect();
    fit.lines = by_target.ok_or(DiagnosisError::InvalidParameter {
        field: "targets",
        value: f64::NAN,
        reason: "a target has no estimate (bug)",
    })?;
    Ok(fit)
}

/// Step 3: the sideband family around the carrier `harmonic · f_b`, spacing `f_c`, orders
/// 1..=`orders`.
///
/// # Errors
/// `harmonic` or `orders` 0, a lowest sideband ≤ 0 Hz, and the errors of [`measure_lines`].
pub fn measure_sidebands(
    env: &EnvelopeView<'_>,
    family: &LineFamily,
    harmonic: u32,
    orders: usize,
    options: &FitOptions,
    analyzer: &mut SpectrumAnalyzer,
) -> Result<SidebandFamily> {
    let carrier_hz = f64::from(harmonic) * family.ball_spin_hz;
    let spacing_hz = family.cage_hz;
    let bad = |field, value, reason| DiagnosisError::InvalidParameter {
        field,
        value,
        reason,
    };
    if harmonic == 0 {
        return Err(bad("harmonic", 0.0, "must be >= 1"));
    }
    if orders == 0 {
        return Err(bad("orders", 0.0, "must be >= 1"));
    }
    if carrier_hz - orders as f64 * spacing_hz <= 0.0 {
        return Err(bad(
            "orders",
            orders as f64,
            "carrier − orders·f_c must be > 0 Hz",
        ));
    }
    let lines = SidebandFamily::nominal_lines_hz(carrier_hz, spacing_hz, orders);
    let context = model_context(env, family, &lines, options);
    let fit = estimate(env, &lines, &context, &options.estimator, analyzer)?;
    SidebandFamily::from_fit(carrier_hz, spacing_hz, orders, fit, options.estimator).ok_or(bad(
        "lines",
        0.0,
        "no carrier estimate (bug)",
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// The paper's lines at 3600 rpm (Table 2): f_b − 2 f_c lies 1.73 Hz from 2 f_c.
    const FB: f64 = 142.506;
    const FC: f64 = 36.058;

    fn tones(fs: f64, n: usize, lines: &[(f64, f64)]) -> Vec<f64> {
        (0..n)
            .map(|i| {
                let t = i as f64 / fs;
                lines
                    .iter()
                    .map(|(f, a)| a * (2.0 * PI * f * t).cos())
                    .sum::<f64>()
            })
            .collect()
    }

    fn view(x: &[f64], fs: f64) -> EnvelopeView<'_> {
        EnvelopeView {
            signal: x,
            sample_rate_hz: fs,
            spectrum: None,
        }
    }

    #[test]
    fn lattice_is_the_naive_set_of_combinations() {
        let l = lattice(FB, FC, 2, 300.0);
        let mut naive: Vec<f64> = Vec::new();
        for m in -2..=2 {
            for n in -40..=40 {
                let f = f64::from(m) * FB + f64::from(n) * FC;
                if f > 1e-6 && f <= 300.0 && !naive.iter().any(|g| (g - f).abs() < 1e-6) {
                    naive.push(f);
                }
            }
        }
        naive.sort_by(|a, b| a.total_cmp(b));
        assert_eq!(l, naive);
        assert!(l.iter().any(|f| (f - (FB - 2.0 * FC)).abs() < 1e-9));
        assert!(l.iter().any(|f| (f - (4.0 * FC - FB)).abs() < 1e-9));
    }

    #[test]
    fn family_lines_are_those_below_nyquist() {
        let fam = LineFamily::new(FB, FC, Some(324.5)).unwrap();
        let l = family_lines(&fam, 200.0);
        assert_eq!(l[..4], [FC, 2.0 * FC, 3.0 * FC, 4.0 * FC]);
        assert!(l.iter().all(|f| *f > 0.0 && *f < 200.0));
        // 4 cage harmonics, f_b + k f_c for k = -2..=1 (f_b + 2 f_c = 214.6 and f_VC above).
        assert_eq!(l.len(), 8, "{l:?}");
    }

    #[test]
    fn context_without_drops_duplicates_and_close_neighbours() {
        let c = context_without(&[10.0, 20.0, 20.5, 30.0, 0.0, 41.0], &[20.0, 40.0], 1.5);
        assert_eq!(c, vec![10.0, 30.0]);
    }

    #[test]
    fn least_squares_reads_exact_lines_with_the_family_context() {
        // Every line of the model present with a known amplitude, 2 s at 5 kHz: exact recovery.
        let fs = 5000.0;
        let fam = LineFamily::new(FB, FC, None).unwrap();
        let truth: Vec<(f64, f64)> = family_lines(&fam, 0.5 * fs)
            .iter()
            .enumerate()
            .map(|(i, &f)| (f, 0.01 * (i + 1) as f64))
            .collect();
        let x = tones(fs, 10_000, &truth);
        let opts = FitOptions {
            context: Context::Family,
            estimator: Estimator::LeastSquares,
        };
        let mut an = SpectrumAnalyzer::new();
        let f = measure_sidebands(&view(&x, fs), &fam, 1, 2, &opts, &mut an).unwrap();
        let want = |g: f64| truth.iter().find(|(h, _)| same_line(*h, g)).unwrap().1;
        assert!((f.carrier.amplitude - want(FB)).abs() < 1e-9);
        for k in 0..2 {
            let s = (k + 1) as f64 * FC;
            assert!((f.lower[k].amplitude - want(FB - s)).abs() < 1e-9, "{f:?}");
            assert!((f.upper[k].amplitude - want(FB + s)).abs() < 1e-9, "{f:?}");
        }
        assert!(f.all_resolved);
        // Repeated targets: one estimate each, in the order given.
        let l = measure_lines(&view(&x, fs), &fam, &[FC, FB, FC], &opts, &mut an).unwrap();
        assert_eq!(l.lines.len(), 3);
        assert_eq!(l.lines[0], l.lines[2]);
        assert!((l.lines[1].amplitude - want(FB)).abs() < 1e-9);
    }

    #[test]
    fn a_short_record_stays_solvable_with_the_family_context() {
        // 0.5 s: f_b − 2 f_c and 2 f_c (1.73 Hz apart) are closer than 1/T = 2 Hz, so the
        // family context leaves 2 f_c out of the model and flags nothing it cannot see; the
        // lattice keeps it and flags the sideband unresolved.
        let fs = 5000.0;
        let fam = LineFamily::new(FB, FC, None).unwrap();
        let x = tones(
            fs,
            2500,
            &[(FB, 1.0), (FB - 2.0 * FC, 0.5), (2.0 * FC, 0.3)],
        );
        let mut an = SpectrumAnalyzer::new();
        for context in [Context::Family, Context::report()] {
            let opts = FitOptions {
                context,
                estimator: Estimator::LeastSquares,
            };
            let f = measure_sidebands(&view(&x, fs), &fam, 1, 2, &opts, &mut an).unwrap();
            assert!(f.carrier.amplitude.is_finite());
            if context == Context::Family {
                assert!(f.lower[1].resolved, "{:?}", f.lower[1]);
            } else {
                assert!(!f.lower[1].resolved, "{:?}", f.lower[1]);
            }
        }
    }

    #[test]
    fn a_peak_search_window_holding_another_known_line_is_unresolved() {
        // 8 s at 2 kHz: the peak search's own criterion (3 · 1.5 · fs/n = 0.56 Hz) separates
        // f_b + 2 f_c from 2 f_b − 2 f_c (1.73 Hz away), but a ±2 Hz search window holds both and
        // reads the larger one's peak for both: flagged unresolved.
        let fs = 2000.0;
        let fam = LineFamily::new(FB, FC, None).unwrap();
        let (a, b) = (FB + 2.0 * FC, 2.0 * FB - 2.0 * FC);
        let x = tones(fs, 16_000, &[(FB, 1.0), (a, 0.1), (b, 0.4)]);
        let opts = FitOptions {
            context: Context::Family,
            estimator: Estimator::hann_peak_search(2.0),
        };
        let mut an = SpectrumAnalyzer::new();
        let f = measure_sidebands(&view(&x, fs), &fam, 1, 2, &opts, &mut an).unwrap();
        let plain = bearing_signal::sideband_family(
            &x,
            fs,
            FB,
            FC,
            2,
            &context_without(&family_lines(&fam, 1000.0), &[a], 0.0),
            &opts.estimator,
        )
        .unwrap();
        assert!(plain.upper[1].resolved, "bearing-signal's criterion alone");
        assert!(
            (plain.upper[1].amplitude - 0.4).abs() < 0.02,
            "reads the neighbour"
        );
        assert!(!f.upper[1].resolved && !f.all_resolved);
        assert_eq!(f.upper[1].amplitude, plain.upper[1].amplitude);
        // f_b + f_c has no other known line within ±2 Hz; the carrier has 4 f_c (1.73 Hz away).
        assert!(f.upper[0].resolved && !f.carrier.resolved);
    }

    #[test]
    fn decimated_envelope_keeps_the_modulation() {
        // 1 s at 50 kHz, 10 kHz carrier, 10 % AM at 37 Hz: the envelope at 5 kHz, mean removed,
        // holds the 0.1 line (Hilbert envelope of (1 + 0.1 cos) cos = 1 + 0.1 cos).
        let fs = 50_000.0;
        let x: Vec<f64> = (0..50_000)
            .map(|i| {
                let t = i as f64 / fs;
                (1.0 + 0.1 * (2.0 * PI * 37.0 * t).cos()) * (2.0 * PI * 10_000.0 * t).cos()
            })
            .collect();
        let mut an = SpectrumAnalyzer::new();
        let env = demodulate(&x, fs, &DemodulationOptions::report(), &mut an).unwrap();
        assert_eq!(env.sample_rate_hz, 5000.0);
        assert_eq!(env.signal.len(), 5000);
        assert!(env.signal.iter().sum::<f64>().abs() / 5000.0 < 1e-3);
        let s = env.spectrum.as_ref().unwrap();
        assert_eq!(s.axis.sample_rate_hz, fs);
        let fam = LineFamily::new(37.0 * 4.0, 37.0, None).unwrap();
        let opts = FitOptions {
            context: Context::Family,
            estimator: Estimator::LeastSquares,
        };
        let l = measure_lines(&env.view(), &fam, &[37.0], &opts, &mut an).unwrap();
        assert!(
            (l.lines[0].amplitude - 0.1).abs() < 1e-3,
            "{:?}",
            l.lines[0]
        );
        assert!((env.duration_s - 1.0).abs() < 1e-12);
    }

    #[test]
    fn bad_input_is_one_clear_error() {
        let mut an = SpectrumAnalyzer::new();
        let x = vec![0.0; 100];
        let o = DemodulationOptions::default();
        assert!(demodulate(&x, 0.0, &o, &mut an).is_err());
        let bad_rate = DemodulationOptions {
            envelope_rate_hz: Some(-1.0),
            ..o
        };
        assert!(demodulate(&x, 1000.0, &bad_rate, &mut an).is_err());
        assert!(demodulate(&[], 1000.0, &o, &mut an).is_err());
        assert!(LineFamily::new(f64::NAN, 1.0, None).is_err());
        assert!(LineFamily::new(1.0, 1.0, Some(0.0)).is_err());
        let fam = LineFamily::new(10.0, 6.0, None).unwrap();
        let opts = FitOptions {
            context: Context::Family,
            estimator: Estimator::LeastSquares,
        };
        let e = measure_sidebands(&view(&x, 1000.0), &fam, 1, 2, &opts, &mut an).unwrap_err();
        assert!(e.to_string().contains("orders"), "{e}");
        assert!(measure_sidebands(&view(&x, 1000.0), &fam, 0, 1, &opts, &mut an).is_err());
    }
}
