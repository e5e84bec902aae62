//! Band selection by spectral kurtosis: the STFT spectral kurtosis and Antoni's fast kurtogram.
//!
//! **Fast kurtogram** (J. Antoni, "Fast computation of the kurtogram for the detection of
//! transient faults", Mech. Syst. Signal Process. 21 (2007) 108–124; follows the structure of his
//! reference implementation `Fast_Kurtogram.m`): a 1/3-binary tree of quasi-analytic filter banks.
//! At every node the (complex, decimated) band signal is split
//! * in two by `h(n) = h_0(n) e^{jπn/4}` (band [0, ¼] of the node rate) and
//!   `g(n) = h(15 − n)(−1)^{n+1}` (band [¼, ½]), each followed by decimation by 2 (the high branch is
//!   then multiplied by (−1)^m so that both children again occupy [0, ½] of their rate), where
//!   h_0 is the 17-tap Hamming-windowed low-pass `fir1(16, 0.4)`;
//! * and in three by `h_1(n) = h_{10}(n) e^{j2πn/12}`, `h_2 = h_1 e^{j2πn/6}`, `h_3 = h_1 e^{j2πn/3}`
//!   (bands [0, ⅙], [⅙, ⅓], [⅓, ½]), each followed by decimation by 3, with h_{10} = `fir1(24, 0.8/3)`.
//!
//! Levels are 0, 1, 1.585, 2, 2.585, …, L−1, L−0.415, L (2L rows); at level ℓ the bands have width
//! `fs / 2^{ℓ+1}` and band i covers `[i, i+1]·fs/2^{ℓ+1}`. The value of a band is the kurtosis of
//! its complex envelope `c`: `K = E|c − E c|⁴ / (E|c − E c|²)² − 2` (0 for a complex Gaussian), and at
//! level 0 the real signal's excess kurtosis `m4/m2² − 3`; the first `filter length − 1` samples of
//! every band signal (filter transient) are skipped.
//!
//! **One band of a record** ([`SpectrumAnalyzer::band_kurtosis`]): the same kurtosis of the
//! band's complex envelope, formed from the record's DFT bins in the band (exact, circular), with
//! its spread under the Gaussian null: for a circular complex Gaussian band signal of normalised
//! autocorrelation ρ, the delta method gives `Var K = 4 · mean_{i,j} |ρ_ij|⁴`, which by Parseval
//! is `4 Σ_l W(l)² / (Σ_k P_k)⁴` with `P_k = |X_k|²` the band's bins and `W(l) = Σ_k P_k P_{k+l}`
//! (`4/N` for N independent samples; the periodogram stands in for the spectrum).
//!
//! **STFT spectral kurtosis** (Antoni 2006, MSSP 20, 282–307): `SK(f) = ⟨|X(t,f)|⁴⟩/⟨|X(t,f)|²⟩² − 2`
//! over Hann-windowed segments (`− 3` at the real DC and Nyquist bins), 0 for Gaussian noise.

use crate::decimating_fir::{filter_decimate_chunked, Polyphase, Signal};
use crate::envelope::Band;
use crate::error::{check_sample_rate, check_signal, Result, SignalError};
use crate::spectrum::{FrequencyAxis, SpectrumAnalyzer};
use crate::window::Window;
use realfft::num_complex::Complex64;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Options of [`fast_kurtogram`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct KurtogramOptions {
    /// Deepest level L (integer, ≥ 1, ≤ log2(n) − 7).
    pub max_level: usize,
    /// Levels below this are computed but not eligible as the best band (e.g. 1.0 excludes the
    /// whole-band level 0).
    pub min_level: f64,
    /// Exclude the lowest band of every level (the one that contains DC and the shaft harmonics)
    /// from the choice of the best band.
    pub exclude_lowest_band: bool,
}

impl KurtogramOptions {
    /// All levels 0..=max_level eligible, no band excluded.
    pub fn new(max_level: usize) -> Self {
        Self {
            max_level,
            min_level: 0.0,
            exclude_lowest_band: false,
        }
    }
}

/// One cell of the kurtogram.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct KurtogramBand {
    /// Level (0, 1, 1.585, 2, …).
    pub level: f64,
    /// Row of the level in [`Kurtogram::kurtosis`].
    pub row: usize,
    /// Band index within the level (0 = lowest frequency).
    pub band_index: usize,
    /// Centre frequency, Hz.
    pub centre_hz: f64,
    /// Bandwidth `fs / 2^{level+1}`, Hz.
    pub bandwidth_hz: f64,
    /// Spectral kurtosis of the band (see the module docs).
    pub kurtosis: f64,
}

impl KurtogramBand {
    /// The band as a demodulation [`Band`] (`[centre − bw/2, centre + bw/2]`).
    pub fn band(&self) -> Band {
        Band {
            low_hz: self.centre_hz - 0.5 * self.bandwidth_hz,
            high_hz: self.centre_hz + 0.5 * self.bandwidth_hz,
        }
    }
}

/// A fast kurtogram.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Kurtogram {
    /// Sample rate of the analysed signal, Hz.
    pub sample_rate_hz: f64,
    /// Options used.
    pub options: KurtogramOptions,
    /// Level of each row.
    pub levels: Vec<f64>,
    /// Kurtosis per row and band (row r has `3·2^L / columns_per_band` bands, lowest first).
    pub kurtosis: Vec<Vec<f64>>,
    /// The eligible band with the largest kurtosis.
    pub best: KurtogramBand,
}

impl Kurtogram {
    /// The cell of row `row`, band `band_index` (`None` if out of range).
    pub fn cell(&self, row: usize, band_index: usize) -> Option<KurtogramBand> {
        let level = *self.levels.get(row)?;
        let kurtosis = *self.kurtosis.get(row)?.get(band_index)?;
        let bandwidth_hz = self.sample_rate_hz / 2f64.powf(level + 1.0);
        Some(KurtogramBand {
            level,
            row,
            band_index,
            centre_hz: (band_index as f64 + 0.5) * bandwidth_hz,
            bandwidth_hz,
            kurtosis,
        })
    }

    /// The kurtogram as a rectangular matrix for plotting: `2L` rows (levels) × `3·2^L` columns
    /// (equal frequency cells of width `fs / (3·2^{L+1})`), every band repeated over its columns.
    pub fn matrix(&self) -> Vec<Vec<f64>> {
        let cols = 3usize << self.options.max_level;
        self.kurtosis
            .iter()
            .map(|row| {
                let rep = cols / row.len().max(1);
                row.iter()
                    .flat_map(|&v| std::iter::repeat_n(v, rep))
                    .collect()
            })
            .collect()
    }
}

/// `fir1(order, wn)` with a Hamming window, normalised to unit DC gain.
fn fir1_hamming(order: usize, wn: f64) -> Vec<f64> {
    let nf = order as f64;
    let mut h: Vec<f64> = (0..=order)
        .map(|i| {
            let t = i as f64 - 0.5 * nf;
            let ideal = if t.abs() < 1e-12 {
                wn
            } else {
                (PI * wn * t).sin() / (PI * t)
            };
            let w = 0.54 - 0.46 * (2.0 * PI * i as f64 / nf).cos();
            ideal * w
        })
        .collect();
    let s: f64 = h.iter().sum();
    for v in &mut h {
        *v /= s;
    }
    h
}

struct Filters {
    h: Vec<Complex64>,
    g: Vec<Complex64>,
    h3: [Vec<Complex64>; 3],
}

impl Filters {
    fn new() -> Self {
        let h0 = fir1_hamming(16, 0.4);
        let h: Vec<Complex64> = h0
            .iter()
            .enumerate()
            .map(|(n, &v)| Complex64::from_polar(v, 2.0 * PI * n as f64 * 0.125))
            .collect();
        let g: Vec<Complex64> = (0..16)
            .map(|i| h[15 - i] * if i % 2 == 0 { -1.0 } else { 1.0 })
            .collect();
        let h10 = fir1_hamming(24, 2.0 / 3.0 * 0.4);
        let mk = |shift: f64| -> Vec<Complex64> {
            h10.iter()
                .enumerate()
                .map(|(n, &v)| Complex64::from_polar(v, 2.0 * PI * n as f64 * (0.25 / 3.0 + shift)))
                .collect()
        };
        let h3 = [mk(0.0), mk(1.0 / 6.0), mk(1.0 / 3.0)];
        Self { h, g, h3 }
    }
}

/// Kurtosis of a complex band signal (K − 2) after skipping `skip` samples; 0 if degenerate.
fn complex_kurtosis(c: &[Complex64], skip: usize) -> f64 {
    let c = if skip < c.len() { &c[skip..] } else { &[][..] };
    if c.len() < 2 {
        return 0.0;
    }
    let n = c.len() as f64;
    let mean = c.iter().sum::<Complex64>() / n;
    let (mut m2, mut m4) = (0.0, 0.0);
    for v in c {
        let p = (v - mean).norm_sqr();
        m2 += p;
        m4 += p * p;
    }
    m2 /= n;
    m4 /= n;
    if m2 <= f64::EPSILON * f64::EPSILON {
        return 0.0;
    }
    m4 / (m2 * m2) - 2.0
}

/// Excess kurtosis of the real signal `x[i] − mean0` (the centred record, read without a copy).
fn real_excess_kurtosis(x: &[f64], mean0: f64) -> f64 {
    let n = x.len() as f64;
    let mean = x.iter().map(|v| v - mean0).sum::<f64>() / n;
    let (mut m2, mut m4) = (0.0, 0.0);
    for v in x {
        let v = v - mean0;
        let d = (v - mean) * (v - mean);
        m2 += d;
        m4 += d * d;
    }
    m2 /= n;
    m4 /= n;
    if m2 <= 0.0 {
        return 0.0;
    }
    m4 / (m2 * m2) - 3.0
}

fn row_of_integer_level(level: usize) -> usize {
    if level == 0 {
        0
    } else {
        2 * level - 1
    }
}

struct Tree<'a> {
    f: &'a Filters,
    max_level: usize,
    rows: Vec<Vec<f64>>,
    /// A window of the current node's signal in polyphase form ([`filter_decimate_chunked`]).
    poly: Polyphase,
    /// `bufs[d]`: the band signal a node at depth `d` computes for its children, one child at a
    /// time. The walk is depth first, so it holds one band signal per level: n/2 + n/4 + … complex
    /// samples, twice the record's f64 bytes, the bound of the kurtogram's memory.
    bufs: Vec<Vec<Complex64>>,
}

impl Tree<'_> {
    /// Visits a node at integer `depth`, band `band`, with its full (untrimmed) signal `s`.
    fn visit(&mut self, s: Signal<'_>, depth: usize, band: usize) {
        if depth >= self.max_level {
            return;
        }
        let f = self.f;
        let mut buf = std::mem::take(&mut self.bufs[depth]);
        if depth + 2 <= self.max_level {
            let row = 2 * depth + 2;
            for (i, h) in f.h3.iter().enumerate() {
                filter_decimate_chunked(&mut self.poly, s, 3, h, 2, &mut buf);
                self.rows[row][3 * band + i] = complex_kurtosis(&buf, h.len() - 1);
            }
        }
        let child_row = row_of_integer_level(depth + 1);
        filter_decimate_chunked(&mut self.poly, s, 2, &f.h, 1, &mut buf);
        self.rows[child_row][2 * band] = complex_kurtosis(&buf, f.h.len() - 1);
        self.visit(Signal::Complex(&buf), depth + 1, 2 * band);
        filter_decimate_chunked(&mut self.poly, s, 2, &f.g, 1, &mut buf);
        for (m, v) in buf.iter_mut().enumerate() {
            if m % 2 == 0 {
                *v = -*v;
            }
        }
        self.rows[child_row][2 * band + 1] = complex_kurtosis(&buf, f.g.len() - 1);
        self.visit(Signal::Complex(&buf), depth + 1, 2 * band + 1);
        self.bufs[depth] = buf;
    }
}

/// The levels of the rows of a fast kurtogram of depth `max_level`.
pub fn kurtogram_levels(max_level: usize) -> Vec<f64> {
    let mut v = vec![0.0];
    for k in 1..max_level {
        v.push(k as f64);
        v.push(k as f64 + 3f64.log2() - 1.0);
    }
    if max_level >= 1 {
        v.push(max_level as f64);
    }
    v
}

/// Antoni's fast kurtogram of `x` (mean removed) to depth `options.max_level`.
///
/// Memory besides `x`: one band signal per level of the tree (n/2 + n/4 + … complex samples,
/// about twice the bytes of `x`) and a window of a few hundred kB; no copy of `x` is made.
pub fn fast_kurtogram(
    x: &[f64],
    sample_rate_hz: f64,
    options: &KurtogramOptions,
) -> Result<Kurtogram> {
    check_sample_rate(sample_rate_hz)?;
    check_signal("signal", x, 256)?;
    let n = x.len();
    check_levels(options, n)?;
    let levels = kurtogram_levels(options.max_level);
    let rows: Vec<Vec<f64>> = levels
        .iter()
        .map(|&l| {
            let nb = (2f64.powf(l)).round() as usize;
            vec![0.0; nb.max(1)]
        })
        .collect();
    let mean = x.iter().sum::<f64>() / n as f64;
    let filters = Filters::new();
    let mut tree = Tree {
        f: &filters,
        max_level: options.max_level,
        rows,
        poly: Polyphase::default(),
        bufs: vec![Vec::new(); options.max_level],
    };
    // The root is the record minus its mean, read as such (no centred copy).
    tree.rows[0][0] = real_excess_kurtosis(x, mean);
    tree.visit(Signal::Centred(x, mean), 0, 0);
    let rows = tree.rows;
    let mut kg = Kurtogram {
        sample_rate_hz,
        options: *options,
        levels,
        kurtosis: rows,
        best: KurtogramBand {
            level: 0.0,
            row: 0,
            band_index: 0,
            centre_hz: 0.25 * sample_rate_hz,
            bandwidth_hz: 0.5 * sample_rate_hz,
            kurtosis: f64::NEG_INFINITY,
        },
    };
    match best_eligible_band(&kg, options) {
        Some(b) => kg.best = b,
        None => {
            return Err(SignalError::InvalidParameter {
                field: "min_level",
                value: options.min_level,
                reason: "no band of the kurtogram is eligible",
            })
        }
    }
    Ok(kg)
}

/// `max_level` within what a record of `n` samples allows, `min_level` finite and not above it.
fn check_levels(options: &KurtogramOptions, n: usize) -> Result<()> {
    let max_allowed = (n as f64).log2().floor() as usize - 7;
    if options.max_level < 1 || options.max_level > max_allowed {
        return Err(SignalError::InvalidParameter {
            field: "max_level",
            value: options.max_level as f64,
            reason: "must be in 1..=floor(log2(signal length)) - 7",
        });
    }
    if !options.min_level.is_finite() || options.min_level > options.max_level as f64 {
        return Err(SignalError::InvalidParameter {
            field: "min_level",
            value: options.min_level,
            reason: "must be finite and <= max_level",
        });
    }
    Ok(())
}

/// The cell of largest kurtosis among those at `min_level` or finer (and not the lowest band
/// when `exclude_lowest_band`); the first such cell on ties. `None` when no cell is eligible.
fn best_eligible_band(kg: &Kurtogram, options: &KurtogramOptions) -> Option<KurtogramBand> {
    let mut best: Option<KurtogramBand> = None;
    for (r, row) in kg.kurtosis.iter().enumerate() {
        if kg.levels[r] < options.min_level - 1e-9 {
            continue;
        }
        for (b, &k) in row.iter().enumerate() {
            if options.exclude_lowest_band && b == 0 {
                continue;
            }
            if best.is_none_or(|bb| k > bb.kurtosis) {
                best = kg.cell(r, b);
            }
        }
    }
    best
}

/// STFT spectral kurtosis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SpectralKurtosis {
    /// Frequency axis (n_fft = segment length).
    pub axis: FrequencyAxis,
    /// Number of segments averaged.
    pub n_segments: usize,
    /// `SK(f_k) = ⟨|X|⁴⟩/⟨|X|²⟩² − 2` per bin (0 where the band has no energy).
    pub sk: Vec<f64>,
}

/// The spectral kurtosis of one band of a record and its spread under the Gaussian null
/// ([`SpectrumAnalyzer::band_kurtosis`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BandKurtosis {
    /// `E|z|⁴ / (E|z|²)² − 2` of the band's complex envelope z: 0 for Gaussian noise, −1 for a
    /// tone, about `1/duty` for a train of short bursts.
    pub kurtosis: f64,
    /// Its standard deviation for Gaussian noise of the band's spectrum (module docs).
    pub null_std: f64,
}

impl BandKurtosis {
    /// The kurtosis in units of its null spread (0 where the spread is not finite and positive).
    pub fn z_score(&self) -> f64 {
        if self.null_std.is_finite() && self.null_std > 0.0 {
            self.kurtosis / self.null_std
        } else {
            0.0
        }
    }
}

impl SpectrumAnalyzer {
    /// The kurtosis of the complex envelope of `band` of the record of `spectrum` and its null
    /// spread (module docs). One inverse FFT of the band's length and one lag product of its
    /// powers.
    ///
    /// # Errors
    /// A band outside the record's range or holding no DFT bin.
    pub fn band_kurtosis(
        &mut self,
        spectrum: &crate::RecordSpectrum,
        band: &Band,
    ) -> Result<BandKurtosis> {
        Ok(BandKurtosis {
            kurtosis: self.band_envelope_kurtosis(spectrum, band)?,
            null_std: self.band_kurtosis_null_std(spectrum, band)?,
        })
    }

    /// The null spread alone of [`Self::band_kurtosis`] (one lag product of the band's powers):
    /// `2 √(Σ_l W(l)²) / (Σ_k P_k)²`, module docs.
    ///
    /// # Errors
    /// A band outside the record's range or holding no DFT bin.
    pub fn band_kurtosis_null_std(
        &mut self,
        spectrum: &crate::RecordSpectrum,
        band: &Band,
    ) -> Result<f64> {
        let (lo, hi) = self.band_bins(spectrum.samples, spectrum.sample_rate_hz, band)?;
        let powers = &spectrum.bins[lo..=hi];
        let total: f64 = powers.iter().map(|b| b.norm_sqr()).sum();
        let len = crate::band_envelope::next_fast_len(2 * powers.len());
        let w = self.lag_products(powers.iter().map(|b| b.norm_sqr().into()), len)?;
        let width = powers.len().min(w.len());
        let sum_w2 = w[0].re * w[0].re + 2.0 * w[1..width].iter().map(|l| l.re * l.re).sum::<f64>();
        Ok(2.0 * sum_w2.sqrt() / (total * total))
    }

    /// The kurtosis alone of [`Self::band_kurtosis`] (one inverse FFT of the band's length): to
    /// rank bands by impulsiveness before the spread of the chosen one is computed
    /// ([`Self::band_kurtosis_null_std`]).
    ///
    /// # Errors
    /// A band outside the record's range or holding no DFT bin.
    pub fn band_envelope_kurtosis(
        &mut self,
        spectrum: &crate::RecordSpectrum,
        band: &Band,
    ) -> Result<f64> {
        let n = spectrum.samples;
        let (lo, hi) = self.band_bins(n, spectrum.sample_rate_hz, band)?;
        self.band_baseband(&spectrum.bins, n, (lo, hi), Window::Rectangular);
        let mut z = std::mem::take(&mut self.complex_buf);
        self.complex_inverse_in_place(&mut z);
        let (mut m2, mut m4) = (0.0, 0.0);
        for c in &z {
            let p = c.norm_sqr();
            m2 += p;
            m4 += p * p;
        }
        let m = z.len() as f64;
        self.complex_buf = z;
        let (m2, m4) = (m2 / m, m4 / m);
        Ok(if m2 > 0.0 { m4 / (m2 * m2) - 2.0 } else { 0.0 })
    }

    /// STFT spectral kurtosis with Hann segments of `segment_len` and 75 % overlap.
    pub fn spectral_kurtosis(
        &mut self,
        x: &[f64],
        sample_rate_hz: f64,
        segment_len: usize,
    ) -> Result<SpectralKurtosis> {
        check_sample_rate(sample_rate_hz)?;
        if segment_len < 4 {
            return Err(SignalError::InvalidParameter {
                field: "segment_len",
                value: segment_len as f64,
                reason: "must be >= 4",
            });
        }
        check_signal("signal", x, segment_len)?;
        let hop = (segment_len / 4).max(1);
        let n_segments = (x.len() - segment_len) / hop + 1;
        let w = crate::spectrum::window_coefficients(Window::Hann, segment_len);
        let nb = segment_len / 2 + 1;
        let (mut s2, mut s4) = (vec![0.0; nb], vec![0.0; nb]);
        for s in 0..n_segments {
            let seg = &x[s * hop..s * hop + segment_len];
            let m = seg.iter().sum::<f64>() / segment_len as f64;
            self.real_buf.clear();
            self.real_buf
                .extend(seg.iter().zip(w.iter()).map(|(v, wi)| (v - m) * wi));
            self.forward_in_place(segment_len)?;
            for k in 0..nb {
                let p = self.spec_buf[k].norm_sqr();
                s2[k] += p;
                s4[k] += p * p;
            }
        }
        let ns = n_segments as f64;
        let sk = s2
            .iter()
            .zip(&s4)
            .enumerate()
            .map(|(k, (&a, &b))| {
                let a = a / ns;
                // DC and Nyquist bins are real: Gaussian reference 3 instead of 2.
                let real_bin = k == 0 || (segment_len.is_multiple_of(2) && k == segment_len / 2);
                if a <= 0.0 {
                    0.0
                } else {
                    (b / ns) / (a * a) - if real_bin { 3.0 } else { 2.0 }
                }
            })
            .collect();
        Ok(SpectralKurtosis {
            axis: FrequencyAxis {
                sample_rate_hz,
                n_fft: segment_len,
            },
            n_segments,
            sk,
        })
    }
}
