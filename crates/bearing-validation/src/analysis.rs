//! Analysis helpers shared by the experiments: envelope spectra, sideband ratios by the two
//! estimators of `bearing-signal`, line lattices, RMS, and the figure/golden builders.
//!
//! The measurement itself is bearing-diagnosis's [`measure`] chain (one owner, shared with
//! `bearing sweep`), run with the report's settings:
//!
//! * Envelope spectrum (model.md §7): a = ẍ − mean; envelope |hilbert(a)| over the full band;
//!   its mean removed; Hann window; single-sided amplitude spectrum (bearing-signal's
//!   `envelope_spectrum`, tested there on a known AM signal).
//! * Primary estimator: joint least-squares fit weighted by a Hann window
//!   ([`primary_estimator`], `Estimator::WeightedLeastSquares`) of the envelope
//!   signal at every line of the lattice `m f_b + n f_c` (|m| ≤ [`LATTICE_MAX_M`], 0 < f ≤
//!   [`LATTICE_MAX_HZ`]): the lines f_b ± k f_c and their neighbours 1.73 Hz away are all in the
//!   model, so none leaks into another. The envelope is first decimated to
//!   [`ENVELOPE_RATE_HZ`] (zero-phase anti-alias filter, flat to < 1e-4 below 1.25 kHz).
//! * Contrast: interpolated Hann peak search within ±[`PEAK_SEARCH_HALF_WIDTH_HZ`] in the
//!   envelope spectrum (the naive reading model.md §7 warns about).
//! * Both report whether every line is resolved from its nearest known neighbour; the peak search
//!   is also flagged when its ±2 Hz window contains another known line.

use crate::error::ValidationError;
use crate::golden::{DecimatedSpectrum, GoldenLine, GoldenSpectrum};
use crate::plot::{LineChart, Series, VLine};
use bearing_diagnosis::measure::{
    self, Context, DemodulationOptions, EnvelopeView, FitOptions, LineFamily,
};
use bearing_signal::{AmplitudeSpectrum, Estimator, LineFit, SidebandFamily, SpectrumAnalyzer};

/// Sample rate of the envelope signal used by the least-squares fit (Hz).
pub const ENVELOPE_RATE_HZ: f64 = measure::REPORT_ENVELOPE_RATE_HZ;
/// Largest |m| of the lattice m f_b + n f_c.
pub const LATTICE_MAX_M: u32 = measure::REPORT_LATTICE_MAX_M;
/// Highest lattice frequency in the least-squares model (Hz).
pub const LATTICE_MAX_HZ: f64 = measure::REPORT_LATTICE_MAX_HZ;
/// Half width of the contrast peak search (Hz).
pub const PEAK_SEARCH_HALF_WIDTH_HZ: f64 = 2.0;
/// Upper end of plotted envelope spectra (Hz).
pub const PLOT_MAX_HZ: f64 = 1000.0;
/// Blocks of the decimated spectrum in goldens (over 0..PLOT_MAX_HZ).
pub const GOLDEN_BLOCKS: usize = 200;

/// The primary estimator of the report: the joint fit weighted by a Hann window (issue 24,
/// item 6: it agrees with an independent model within 0.2 % on the paper's sideband ratios,
/// where the unweighted fit is off by up to 3 %: rectangular side lobes let lines outside the
/// model leak in). One owner: every primary reading of the report goes through it.
pub fn primary_estimator() -> Estimator {
    Estimator::WeightedLeastSquares {
        window: bearing_signal::Window::Hann,
    }
}

/// Name of the primary estimator in reports.
pub const LSQ_NAME: &str =
    "Hann-weighted least-squares fit of the m·f_b + n·f_c lattice to the envelope";
/// Name of the contrast estimator in reports.
pub const PEAK_NAME: &str = "Hann peak search ±2 Hz in the envelope spectrum";

/// Envelope of one acceleration record with its spectrum.
#[derive(Debug, Clone)]
pub struct EnvelopeAnalysis {
    /// Envelope spectrum (Hann) of the full-rate record.
    pub spectrum: AmplitudeSpectrum,
    /// Mean-removed envelope, decimated to [`ENVELOPE_RATE_HZ`].
    pub envelope: Vec<f64>,
    /// Its sample rate (Hz).
    pub envelope_fs_hz: f64,
    /// Record length (s).
    pub duration_s: f64,
}

impl EnvelopeAnalysis {
    /// The view bearing-diagnosis's [`measure`] reads.
    pub fn view(&self) -> EnvelopeView<'_> {
        EnvelopeView {
            signal: &self.envelope,
            sample_rate_hz: self.envelope_fs_hz,
            spectrum: Some(&self.spectrum),
        }
    }
}

fn err(step: &'static str) -> impl Fn(bearing_diagnosis::DiagnosisError) -> ValidationError {
    move |e| ValidationError::analysis(step, e)
}

/// Envelope spectrum and decimated envelope of `x` sampled at `fs_hz`.
pub fn envelope_analysis(x: &[f64], fs_hz: f64) -> Result<EnvelopeAnalysis, ValidationError> {
    let mut an = SpectrumAnalyzer::new();
    let e = measure::demodulate(x, fs_hz, &DemodulationOptions::report(), &mut an)
        .map_err(err("envelope"))?;
    Ok(EnvelopeAnalysis {
        spectrum: e.spectrum.ok_or_else(|| {
            ValidationError::analysis("envelope", crate::error::AnalysisCause::NoEnvelopeSpectrum)
        })?,
        envelope: e.signal,
        envelope_fs_hz: e.sample_rate_hz,
        duration_s: e.duration_s,
    })
}

/// Distinct positive frequencies |m f_b + n f_c| ≤ `max_hz`, |m| ≤ `max_m`, sorted.
pub fn lattice(f_b: f64, f_c: f64, max_m: u32, max_hz: f64) -> Vec<f64> {
    measure::lattice(f_b, f_c, max_m, max_hz)
}

fn family(f_b: f64, f_c: f64) -> Result<LineFamily, ValidationError> {
    LineFamily::new(f_b, f_c, None).map_err(err("line family"))
}

/// The report's fit: the lattice context and `estimator`.
fn fit_options(estimator: &Estimator) -> FitOptions {
    FitOptions {
        context: Context::report(),
        estimator: *estimator,
    }
}

/// A sideband family around carrier `h·f_b` with spacing f_c, orders 1..=2, by `estimator`.
pub fn sideband_family(
    ea: &EnvelopeAnalysis,
    f_b: f64,
    f_c: f64,
    harmonic: u32,
    estimator: &Estimator,
) -> Result<SidebandFamily, ValidationError> {
    let mut an = SpectrumAnalyzer::new();
    let fam = family(f_b, f_c)?;
    measure::measure_sidebands(
        &ea.view(),
        &fam,
        harmonic,
        2,
        &fit_options(estimator),
        &mut an,
    )
    .map_err(err("sideband family"))
}

/// Least-squares amplitudes of `lines_hz` against the report's lattice of (f_b, f_c).
pub fn lattice_fit(
    ea: &EnvelopeAnalysis,
    f_b: f64,
    f_c: f64,
    lines_hz: &[f64],
) -> Result<LineFit, ValidationError> {
    let mut an = SpectrumAnalyzer::new();
    let opts = fit_options(&primary_estimator());
    measure::measure_lines(&ea.view(), &family(f_b, f_c)?, lines_hz, &opts, &mut an)
        .map_err(err("lattice line fit"))
}

/// The contrast estimator.
pub fn peak_estimator() -> Estimator {
    Estimator::hann_peak_search(PEAK_SEARCH_HALF_WIDTH_HZ)
}

/// Sideband amplitudes and ratios of one family, flattened for claims and tables.
#[derive(Debug, Clone, Copy)]
pub struct Ratios {
    /// A(f−f_c), A(f−2f_c).
    pub lower: [f64; 2],
    /// A(f+f_c), A(f+2f_c).
    pub upper: [f64; 2],
    /// Carrier amplitude.
    pub carrier: f64,
    /// R_L = A(f−2f_c)/A(f−f_c).
    pub r_l: f64,
    /// R_U = A(f+2f_c)/A(f+f_c).
    pub r_u: f64,
    /// Whether all five lines are resolved.
    pub resolved: bool,
}

impl Ratios {
    /// From a family.
    pub fn of(f: &SidebandFamily) -> Self {
        let lower = [f.lower[0].amplitude, f.lower[1].amplitude];
        let upper = [f.upper[0].amplitude, f.upper[1].amplitude];
        let div = |a: f64, b: f64| if b != 0.0 { a / b } else { f64::NAN };
        Self {
            lower,
            upper,
            carrier: f.carrier.amplitude,
            r_l: div(lower[1], lower[0]),
            r_u: div(upper[1], upper[0]),
            resolved: f.all_resolved,
        }
    }

    /// The five amplitudes in frequency order: A(f−2f_c), A(f−f_c), A(f), A(f+f_c), A(f+2f_c).
    pub fn amplitudes_in_order(&self) -> [f64; 5] {
        [
            self.lower[1],
            self.lower[0],
            self.carrier,
            self.upper[0],
            self.upper[1],
        ]
    }
}

/// Both estimators on one envelope, carrier f_b (1×).
#[derive(Debug, Clone, Copy)]
pub struct SidebandReadout {
    /// Primary (least squares).
    pub lsq: Ratios,
    /// Contrast (peak search).
    pub peak: Ratios,
}

/// Reads the 1× f_b sideband family by both estimators.
pub fn readout(
    ea: &EnvelopeAnalysis,
    f_b: f64,
    f_c: f64,
) -> Result<SidebandReadout, ValidationError> {
    let lsq = Ratios::of(&sideband_family(ea, f_b, f_c, 1, &primary_estimator())?);
    let peak = Ratios::of(&sideband_family(ea, f_b, f_c, 1, &peak_estimator())?);
    Ok(SidebandReadout { lsq, peak })
}

/// RMS of a record.
pub fn rms(x: &[f64]) -> f64 {
    let n = x.len().max(1) as f64;
    let m = x.iter().sum::<f64>() / n;
    (x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / n).sqrt()
}

/// The characteristic-frequency markers of the paper's envelope spectra.
pub fn markers(f_b: f64, f_c: f64, f_vc: f64, with_sidebands: bool) -> Vec<VLine> {
    let mut v = vec![
        VLine::new(f_c, "f_c"),
        VLine::new(2.0 * f_c, "2f_c"),
        VLine::new(f_b, "f_b"),
        VLine::new(2.0 * f_b, "2f_b"),
        VLine::new(3.0 * f_b, "3f_b"),
        VLine::new(f_vc, "f_VC"),
        VLine::new(2.0 * f_vc, "2f_VC"),
    ];
    if with_sidebands {
        v.push(VLine::new(f_b - 2.0 * f_c, "f_b−2f_c"));
        v.push(VLine::new(f_b - f_c, "f_b−f_c"));
        v.push(VLine::new(f_b + f_c, "f_b+f_c"));
        v.push(VLine::new(f_b + 2.0 * f_c, "f_b+2f_c"));
    }
    v.sort_by(|a, b| a.x.total_cmp(&b.x));
    v
}

/// Envelope-spectrum chart (0..`max_hz`, log-y) with markers.
pub fn envelope_chart(
    ea: &EnvelopeAnalysis,
    max_hz: f64,
    vlines: Vec<VLine>,
    name: &str,
) -> LineChart {
    crate::plot::spectrum::spectrum_chart(
        ea.spectrum.axis.bin_width_hz(),
        &ea.spectrum.amplitude,
        max_hz,
        name,
        &crate::plot::spectrum::envelope_y_label("m/s²"),
    )
    .with_vlines(vlines)
}

/// Waveform chart of the first `window_s` seconds of `x`.
pub fn waveform_chart(
    x: &[f64],
    fs_hz: f64,
    window_s: f64,
    y_label: &str,
    name: &str,
) -> LineChart {
    let n = ((window_s * fs_hz) as usize).min(x.len());
    let t: Vec<f64> = (0..n).map(|i| i as f64 / fs_hz).collect();
    LineChart::new("time since start of record (s)", y_label).with(Series::line(
        name,
        t,
        x[..n].to_vec(),
    ))
}

/// Golden spectrum: the 1× f_b family by least squares + the f_c, 2f_c, f_VC lines, and the
/// decimated envelope spectrum.
pub fn golden_spectrum(
    name: &str,
    ea: &EnvelopeAnalysis,
    f_b: f64,
    f_c: f64,
    f_vc: f64,
) -> Result<GoldenSpectrum, ValidationError> {
    let lines_hz = [
        ("f_c", f_c),
        ("2f_c", 2.0 * f_c),
        ("f_b-2f_c", f_b - 2.0 * f_c),
        ("f_b-f_c", f_b - f_c),
        ("f_b", f_b),
        ("f_b+f_c", f_b + f_c),
        ("f_b+2f_c", f_b + 2.0 * f_c),
        ("f_VC", f_vc),
    ];
    let freqs: Vec<f64> = lines_hz.iter().map(|l| l.1).collect();
    let fit = lattice_fit(ea, f_b, f_c, &freqs)?;
    let lines = lines_hz
        .iter()
        .zip(&fit.lines)
        .map(|((label, f), l)| GoldenLine {
            label: label.to_string(),
            freq_hz: *f,
            amplitude: l.amplitude,
        })
        .collect();
    Ok(GoldenSpectrum {
        name: name.to_string(),
        lines,
        decimated: DecimatedSpectrum::from_spectrum(
            ea.spectrum.axis.bin_width_hz(),
            &ea.spectrum.amplitude,
            PLOT_MAX_HZ,
            GOLDEN_BLOCKS,
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn lattice_contains_the_trap_pair_and_no_duplicates() {
        let (fb, fc) = (142.506, 36.058);
        let l = lattice(fb, fc, 4, 400.0);
        let has = |f: f64| l.iter().any(|g| (g - f).abs() < 1e-9);
        assert!(has(fb - 2.0 * fc) && has(2.0 * fc) && has(fb) && has(4.0 * fc - fb));
        for w in l.windows(2) {
            assert!(w[1] - w[0] > 0.1, "{w:?}");
        }
    }

    #[test]
    fn least_squares_family_reads_an_am_envelope_with_close_neighbours() {
        // Envelope-domain test: a carrier 20 kHz amplitude-modulated by lines at f_b − 2f_c and at
        // its trap neighbour 2f_c (1.73 Hz away): LSQ on a 4 s record separates them.
        let fs = 50_000.0;
        let (fb, fc) = (142.506, 36.058);
        let n = (4.0 * fs) as usize;
        let x: Vec<f64> = (0..n)
            .map(|i| {
                let t = i as f64 / fs;
                let m = 1.0
                    + 0.10 * (2.0 * PI * (fb - 2.0 * fc) * t).cos()
                    + 0.05 * (2.0 * PI * (fb - fc) * t).cos()
                    + 0.30 * (2.0 * PI * (2.0 * fc) * t).cos()
                    + 0.02 * (2.0 * PI * fb * t).cos();
                m * (2.0 * PI * 20_000.0 * t).cos()
            })
            .collect();
        let ea = envelope_analysis(&x, fs).unwrap();
        let r = readout(&ea, fb, fc).unwrap();
        assert!(r.lsq.resolved);
        assert!((r.lsq.lower[1] - 0.10).abs() < 2e-3, "{:?}", r.lsq);
        assert!((r.lsq.lower[0] - 0.05).abs() < 2e-3, "{:?}", r.lsq);
        assert!((r.lsq.r_l - 2.0).abs() < 0.1);
        // The ±2 Hz peak search reads the 0.30 neighbour instead of the 0.10 sideband.
        assert!(r.peak.lower[1] > 0.2, "{:?}", r.peak);
        // ... and is flagged: its ±2 Hz window contains the 2f_c line.
        assert!(!r.peak.resolved);
    }
}
