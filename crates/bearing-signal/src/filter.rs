//! Butterworth filters as second-order sections, zero-phase (forward–backward) filtering, and
//! decimation with an anti-alias filter.
//!
//! Design (Oppenheim & Schafer, "Discrete-Time Signal Processing", 3rd ed., §7.1–7.2): analog
//! Butterworth prototype poles `p_k = exp(jπ(2k + N + 1)/(2N))`, k = 0..N−1; band edges pre-warped
//! `Ω = 2 fs tan(π f / fs)`; low-pass `s → s/Ω_c`; band-pass `s → (s² + Ω_0²)/(B s)` with
//! `Ω_0 = √(Ω_1 Ω_2)`, `B = Ω_2 − Ω_1`; bilinear transform `z = (1 + s/2fs)/(1 − s/2fs)`. Each
//! section is normalised to unit gain at DC (low-pass) or at the digital centre
//! `2 atan(Ω_0 / 2fs)` (band-pass).
//!
//! Single-pass magnitude responses (exact, in terms of `Ω(f) = 2 fs tan(π f/fs)`):
//! low-pass `|H|² = 1/(1 + (Ω/Ω_c)^{2N})`; band-pass `|H|² = 1/(1 + ((Ω² − Ω_0²)/(B Ω))^{2N})`.
//! [`SosFilter::filtfilt`] runs the sections forward and backward: zero phase, magnitude `|H|²`
//! (−6 dB at the band edges, twice the single-pass attenuation in dB elsewhere).
//!
//! [`SosFilter::sdof_transmissibility`] is one structural mode: the absolute-acceleration
//! transmissibility of a base-excited single-degree-of-freedom resonator,
//! `H(s) = (2ζω_n s + ω_n²)/(s² + 2ζω_n s + ω_n²)` (S. S. Rao, "Mechanical Vibrations", base
//! excitation; N. Sawalhi, R. B. Randall, MSSP 22 (2008) 1924–1951 model the measurement point of
//! a bearing as such a resonator), discretised by the same bilinear transform with the
//! pre-warping at ω_n. [`SosStream`] runs a filter causally one sample at a time.

use crate::envelope::Band;
use crate::error::SignalError;
use crate::error::{check_frequency, check_positive, check_sample_rate, check_signal, Result};
use realfft::num_complex::Complex64;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// One second-order section `H(z) = (b0 + b1 z⁻¹ + b2 z⁻²)/(1 + a1 z⁻¹ + a2 z⁻²)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Biquad {
    /// Numerator coefficients `[b0, b1, b2]`.
    pub b: [f64; 3],
    /// Denominator coefficients `[a1, a2]` (a0 = 1).
    pub a: [f64; 2],
}

impl Biquad {
    fn response(&self, omega: f64) -> Complex64 {
        let z1 = Complex64::from_polar(1.0, -omega);
        let z2 = z1 * z1;
        (self.b[0] + z1 * self.b[1] + z2 * self.b[2]) / (1.0 + z1 * self.a[0] + z2 * self.a[1])
    }
    /// Steady-state direct-form-II-transposed state for a constant unit input.
    fn zi(&self) -> [f64; 2] {
        let g = (self.b[0] + self.b[1] + self.b[2]) / (1.0 + self.a[0] + self.a[1]);
        [g - self.b[0], self.b[2] - self.a[1] * g]
    }
    fn dc_gain(&self) -> f64 {
        (self.b[0] + self.b[1] + self.b[2]) / (1.0 + self.a[0] + self.a[1])
    }
}

/// A cascade of second-order sections at a given sample rate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SosFilter {
    /// The sections, applied in order.
    pub sections: Vec<Biquad>,
    /// Sample rate the filter was designed for, Hz.
    pub sample_rate_hz: f64,
}

fn check_order(order: usize) -> Result<()> {
    if order == 0 || order > 20 {
        return Err(SignalError::InvalidParameter {
            field: "order",
            value: order as f64,
            reason: "Butterworth order must be in 1..=20",
        });
    }
    Ok(())
}

fn prototype_poles(order: usize) -> Vec<Complex64> {
    let n = order as f64;
    (0..order)
        .map(|k| Complex64::from_polar(1.0, PI * (2.0 * k as f64 + n + 1.0) / (2.0 * n)))
        .collect()
}

fn bilinear(s: Complex64, fs: f64) -> Complex64 {
    let t = s / (2.0 * fs);
    (1.0 + t) / (1.0 - t)
}

fn section_from_poles(z1: Complex64, z2: Complex64, b: [f64; 3]) -> Biquad {
    let sum = z1 + z2;
    let prod = z1 * z2;
    Biquad {
        b,
        a: [-sum.re, prod.re],
    }
}

impl SosFilter {
    /// Butterworth low-pass of order `order` with −3 dB (single pass) cutoff `cutoff_hz`.
    pub fn butterworth_lowpass(order: usize, cutoff_hz: f64, sample_rate_hz: f64) -> Result<Self> {
        check_order(order)?;
        check_sample_rate(sample_rate_hz)?;
        check_positive("cutoff_hz", cutoff_hz)?;
        check_frequency("cutoff_hz", cutoff_hz, sample_rate_hz)?;
        if cutoff_hz >= 0.5 * sample_rate_hz {
            return Err(SignalError::AboveNyquist {
                field: "cutoff_hz",
                value_hz: cutoff_hz,
                nyquist_hz: 0.5 * sample_rate_hz,
            });
        }
        let fs = sample_rate_hz;
        let wc = 2.0 * fs * (PI * cutoff_hz / fs).tan();
        let mut sections = Vec::new();
        for p in prototype_poles(order) {
            if p.im > 1e-12 {
                let z = bilinear(p * wc, fs);
                sections.push(section_from_poles(z, z.conj(), [1.0, 2.0, 1.0]));
            } else if p.im.abs() <= 1e-12 {
                let z = bilinear(p * wc, fs).re;
                sections.push(Biquad {
                    b: [1.0, 1.0, 0.0],
                    a: [-z, 0.0],
                });
            }
        }
        for s in &mut sections {
            let g = s.dc_gain();
            for b in &mut s.b {
                *b /= g;
            }
        }
        Ok(Self {
            sections,
            sample_rate_hz,
        })
    }

    /// Butterworth band-pass from a prototype of order `order` (filter order 2·order, `order`
    /// sections), −3 dB (single pass) at the band edges.
    pub fn butterworth_bandpass(order: usize, band: &Band, sample_rate_hz: f64) -> Result<Self> {
        check_order(order)?;
        check_sample_rate(sample_rate_hz)?;
        band.check(sample_rate_hz)?;
        if band.low_hz <= 0.0 {
            return Err(SignalError::InvalidParameter {
                field: "band.low_hz",
                value: band.low_hz,
                reason: "a band-pass needs a lower edge > 0 Hz (use a low-pass)",
            });
        }
        if band.high_hz >= 0.5 * sample_rate_hz {
            return Err(SignalError::AboveNyquist {
                field: "band.high_hz",
                value_hz: band.high_hz,
                nyquist_hz: 0.5 * sample_rate_hz,
            });
        }
        let fs = sample_rate_hz;
        let w1 = 2.0 * fs * (PI * band.low_hz / fs).tan();
        let w2 = 2.0 * fs * (PI * band.high_hz / fs).tan();
        let w0 = (w1 * w2).sqrt();
        let bw = w2 - w1;
        let omega_c = 2.0 * (w0 / (2.0 * fs)).atan();
        let mut sections = Vec::new();
        for p in prototype_poles(order) {
            if p.im < -1e-12 {
                continue; // its conjugate partner produces the same sections
            }
            // s² − p B s + Ω0² = 0
            let pb = p * bw;
            let disc = (pb * pb - 4.0 * w0 * w0).sqrt();
            let s1 = (pb + disc) * 0.5;
            let s2 = (pb - disc) * 0.5;
            let (z1, z2) = (bilinear(s1, fs), bilinear(s2, fs));
            if p.im > 1e-12 {
                sections.push(section_from_poles(z1, z1.conj(), [1.0, 0.0, -1.0]));
                sections.push(section_from_poles(z2, z2.conj(), [1.0, 0.0, -1.0]));
            } else {
                // real prototype pole: s1, s2 are a conjugate pair or both real
                sections.push(section_from_poles(z1, z2, [1.0, 0.0, -1.0]));
            }
        }
        for s in &mut sections {
            let g = s.response(omega_c).norm();
            for b in &mut s.b {
                *b /= g;
            }
        }
        Ok(Self {
            sections,
            sample_rate_hz,
        })
    }

    /// One structural mode as a single section: the absolute-acceleration transmissibility of a
    /// base-excited single-degree-of-freedom resonator of natural frequency f_n =
    /// `natural_hz` and damping ratio ζ = `damping_ratio`,
    ///
    /// ```text
    /// H(s) = (2ζω_a s + ω_a²)/(s² + 2ζω_a s + ω_a²),   ω_a = 2 fs tan(π f_n / fs)
    /// ```
    ///
    /// (Rao, "Mechanical Vibrations", base excitation; Sawalhi & Randall, MSSP 22 (2008)
    /// 1924–1951), discretised by the bilinear transform `s = 2 fs (1 − z⁻¹)/(1 + z⁻¹)` with the
    /// resonance pre-warped (ω_a instead of ω_n = 2π f_n; Oppenheim & Schafer §7.1.2), so the
    /// digital response at f is exactly `H(jΩ(f))`, `Ω(f) = 2 fs tan(π f/fs)`: unit gain at DC,
    /// `|H| = √(1 + 4ζ²)/(2ζ)` at f_n exactly, falling as `2ζ f_n / f` well above it. With
    /// `t = tan(π f_n/fs)` the section is
    /// `b = [2ζt + t², 2t², t² − 2ζt] / a0`, `a = [2(t² − 1), 1 − 2ζt + t²] / a0`,
    /// `a0 = 1 + 2ζt + t²`.
    ///
    /// # Errors
    /// [`SignalError::NonFinite`] / [`SignalError::InvalidParameter`] naming `sample_rate_hz`,
    /// `natural_hz` (must satisfy 0 < f_n < 0.45 fs: nearer the Nyquist frequency the bilinear
    /// map compresses the mode's bandwidth) or `damping_ratio` (0 < ζ < 1: an underdamped mode).
    pub fn sdof_transmissibility(
        natural_hz: f64,
        damping_ratio: f64,
        sample_rate_hz: f64,
    ) -> Result<Self> {
        check_sample_rate(sample_rate_hz)?;
        check_positive("natural_hz", natural_hz)?;
        if natural_hz >= SDOF_MAX_NATURAL_FRACTION * sample_rate_hz {
            return Err(SignalError::InvalidParameter {
                field: "natural_hz",
                value: natural_hz,
                reason: "a mode must lie below 0.45 × sample_rate_hz",
            });
        }
        check_positive("damping_ratio", damping_ratio)?;
        if damping_ratio >= 1.0 {
            return Err(SignalError::InvalidParameter {
                field: "damping_ratio",
                value: damping_ratio,
                reason: "a resonant mode needs 0 < damping_ratio < 1",
            });
        }
        let t = (PI * natural_hz / sample_rate_hz).tan();
        let (t2, zt) = (t * t, 2.0 * damping_ratio * t);
        let a0 = 1.0 + zt + t2;
        let section = Biquad {
            b: [(zt + t2) / a0, 2.0 * t2 / a0, (t2 - zt) / a0],
            a: [2.0 * (t2 - 1.0) / a0, (1.0 - zt + t2) / a0],
        };
        Ok(Self {
            sections: vec![section],
            sample_rate_hz,
        })
    }

    /// A causal streaming runner of this filter, starting from rest: [`SosStream::push`] gives
    /// the same bits as [`SosFilter::filter`] sample by sample, without a buffer.
    pub fn stream(&self) -> SosStream<'_> {
        SosStream {
            filter: self,
            state: vec![[0.0; 2]; self.sections.len()],
        }
    }

    /// Complex single-pass frequency response at `f_hz`.
    pub fn frequency_response(&self, f_hz: f64) -> Complex64 {
        let omega = 2.0 * PI * f_hz / self.sample_rate_hz;
        self.sections
            .iter()
            .fold(Complex64::new(1.0, 0.0), |acc, s| acc * s.response(omega))
    }

    /// Causal filtering (direct form II transposed) in place, starting from state `zi` scaled by
    /// `x0` (steady state for a constant input `x0`) or from rest (`None`).
    fn run(&self, segments: &mut [&mut [f64]], reverse: bool, x0: Option<f64>) {
        match self.sections.len() {
            1 => self.run_cascade::<1>(segments, reverse, x0),
            2 => self.run_cascade::<2>(segments, reverse, x0),
            3 => self.run_cascade::<3>(segments, reverse, x0),
            4 => self.run_cascade::<4>(segments, reverse, x0),
            5 => self.run_cascade::<5>(segments, reverse, x0),
            6 => self.run_cascade::<6>(segments, reverse, x0),
            7 => self.run_cascade::<7>(segments, reverse, x0),
            8 => self.run_cascade::<8>(segments, reverse, x0),
            _ => {
                let mut state = vec![[0.0; 2]; self.sections.len()];
                self.initial_state(&mut state, x0);
                let mut step = |v: &mut f64| *v = cascade_step(&self.sections, &mut state, *v);
                for_each_sample(segments, reverse, &mut step);
            }
        }
    }

    /// [`Self::run`] of a cascade of `N` sections, its state held in registers.
    fn run_cascade<const N: usize>(
        &self,
        segments: &mut [&mut [f64]],
        reverse: bool,
        x0: Option<f64>,
    ) {
        let Ok(sections) = <&[Biquad; N]>::try_from(&self.sections[..]) else {
            return;
        };
        let mut state = [[0.0; 2]; N];
        self.initial_state(&mut state, x0);
        // Coefficients and states as separate scalars (not pairs), so that the compiler keeps
        // the recursions in scalar registers instead of packing them with shuffles.
        let (b0, b1, b2) = (
            sections.map(|s| s.b[0]),
            sections.map(|s| s.b[1]),
            sections.map(|s| s.b[2]),
        );
        let (a1, a2) = (sections.map(|s| s.a[0]), sections.map(|s| s.a[1]));
        let (mut z0, mut z1) = (state.map(|z| z[0]), state.map(|z| z[1]));
        let mut step = |v: &mut f64| {
            let mut u = *v;
            for k in 0..N {
                let y = b0[k] * u + z0[k];
                z0[k] = b1[k] * u - a1[k] * y + z1[k];
                z1[k] = b2[k] * u - a2[k] * y;
                u = y;
            }
            *v = u;
        };
        for_each_sample(segments, reverse, &mut step);
    }

    /// Each section's state for the steady state of a constant input `x0` (its `zi` scaled by
    /// `x0` and the DC gain of the sections before it), or rest for `None`.
    fn initial_state(&self, state: &mut [[f64; 2]], x0: Option<f64>) {
        let Some(v) = x0 else {
            state.fill([0.0; 2]);
            return;
        };
        let mut scale = 1.0;
        for (s, z) in self.sections.iter().zip(state.iter_mut()) {
            let zi = s.zi();
            *z = [zi[0] * v * scale, zi[1] * v * scale];
            scale *= s.dc_gain();
        }
    }

    /// Causal single-pass filtering from rest.
    pub fn filter(&self, x: &[f64]) -> Result<Vec<f64>> {
        check_signal("signal", x, 1)?;
        let mut y = x.to_vec();
        self.run(&mut [&mut y], false, None);
        Ok(y)
    }

    /// Zero-phase forward–backward filtering (as `scipy.signal.sosfiltfilt`): the signal is
    /// extended at both ends by odd reflection over `3·(2·sections + 1)` samples (at most n − 1),
    /// each pass starts from the steady state for its first sample, and the extension is
    /// removed. Magnitude response `|H(f)|²`, phase 0.
    pub fn filtfilt(&self, x: &[f64]) -> Result<Vec<f64>> {
        check_signal("signal", x, 2)?;
        let n = x.len();
        let pad = (3 * (2 * self.sections.len() + 1)).min(n - 1);
        let (first, last) = (x[0], x[n - 1]);
        // The extended signal as three pieces (no copy of the record into a longer buffer).
        let mut front: Vec<f64> = (1..=pad).rev().map(|i| 2.0 * first - x[i]).collect();
        let mut y = x.to_vec();
        let mut back: Vec<f64> = (1..=pad).map(|i| 2.0 * last - x[n - 1 - i]).collect();
        let e0 = front.first().copied().unwrap_or(first);
        self.run(&mut [&mut front, &mut y, &mut back], false, Some(e0));
        let e_last = back.last().copied().unwrap_or(y[n - 1]);
        self.run(&mut [&mut front, &mut y, &mut back], true, Some(e_last));
        Ok(y)
    }
}

/// Calls `step` on every sample of `segments` (one signal in pieces), in order or in reverse.
#[inline(always)]
fn for_each_sample(segments: &mut [&mut [f64]], reverse: bool, step: &mut impl FnMut(&mut f64)) {
    if reverse {
        for seg in segments.iter_mut().rev() {
            seg.iter_mut().rev().for_each(&mut *step);
        }
    } else {
        for seg in segments.iter_mut() {
            seg.iter_mut().for_each(&mut *step);
        }
    }
}

/// One sample `x` through every section of a cascade in turn (direct form II transposed), the
/// sections' states updated: the arithmetic of a section-by-section pass, operation for
/// operation, so the same bits, but sample-major, so that the sections' recursions overlap in
/// the CPU instead of running one after another.
#[inline(always)]
fn cascade_step(sections: &[Biquad], state: &mut [[f64; 2]], x: f64) -> f64 {
    let mut v = x;
    for (s, z) in sections.iter().zip(state.iter_mut()) {
        let [b0, b1, b2] = s.b;
        let [a1, a2] = s.a;
        let y = b0 * v + z[0];
        z[0] = b1 * v - a1 * y + z[1];
        z[1] = b2 * v - a2 * y;
        v = y;
    }
    v
}

/// Largest natural frequency of [`SosFilter::sdof_transmissibility`] as a fraction of the sample
/// rate (exclusive).
pub const SDOF_MAX_NATURAL_FRACTION: f64 = 0.45;

/// A [`SosFilter`] run causally one sample at a time (direct form II transposed, from rest), e.g.
/// several filters side by side over one record without intermediate buffers.
#[derive(Debug, Clone)]
pub struct SosStream<'a> {
    filter: &'a SosFilter,
    state: Vec<[f64; 2]>,
}

impl SosStream<'_> {
    /// Filters one sample through every section in turn and returns the output. The arithmetic
    /// is that of [`SosFilter::filter`] (same operations in the same order): the same bits.
    #[inline]
    pub fn push(&mut self, x: f64) -> f64 {
        cascade_step(&self.filter.sections, &mut self.state, x)
    }
}

/// Zero-phase Butterworth band-pass (`order` prototype order, forward–backward).
pub fn bandpass_zero_phase(
    x: &[f64],
    sample_rate_hz: f64,
    band: &Band,
    order: usize,
) -> Result<Vec<f64>> {
    SosFilter::butterworth_bandpass(order, band, sample_rate_hz)?.filtfilt(x)
}

/// A decimated signal and its new sample rate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Decimated {
    /// The samples `y[i] = filtered[i·factor]`.
    pub signal: Vec<f64>,
    /// `sample_rate_hz / factor`.
    pub sample_rate_hz: f64,
}

/// Butterworth order of the anti-alias filter of [`decimate`].
pub const DECIMATION_FILTER_ORDER: usize = 10;
/// Cutoff of the anti-alias filter of [`decimate`] as a fraction of the new Nyquist frequency.
pub const DECIMATION_CUTOFF_FRACTION: f64 = 0.8;

/// Decimates by an integer `factor`: zero-phase order-10 Butterworth low-pass at 0.8 × the new
/// Nyquist frequency f_N' (forward–backward, amplitude response `1/(1 + (Ω/Ω_c)^{20})`): −6 dB at
/// 0.8 f_N', loss < 1e-4 below 0.5 f_N'; a component that would alias below 0.8 f_N' comes from
/// above 1.2 f_N' and is attenuated by ≥ 35 dB (≥ 60 dB from 1.6 f_N' up). Then every
/// `factor`-th sample from the first is kept. `factor = 1` returns a copy.
pub fn decimate(x: &[f64], sample_rate_hz: f64, factor: usize) -> Result<Decimated> {
    check_signal("signal", x, 2)?;
    check_sample_rate(sample_rate_hz)?;
    if factor == 0 {
        return Err(SignalError::InvalidParameter {
            field: "factor",
            value: 0.0,
            reason: "decimation factor must be >= 1",
        });
    }
    if factor == 1 {
        return Ok(Decimated {
            signal: x.to_vec(),
            sample_rate_hz,
        });
    }
    let new_fs = sample_rate_hz / factor as f64;
    let cutoff = DECIMATION_CUTOFF_FRACTION * 0.5 * new_fs;
    let lp = SosFilter::butterworth_lowpass(DECIMATION_FILTER_ORDER, cutoff, sample_rate_hz)?;
    let y = lp.filtfilt(x)?;
    Ok(Decimated {
        signal: y.iter().step_by(factor).copied().collect(),
        sample_rate_hz: new_fs,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The section-by-section pass of the textbook (each section over the whole signal in
    /// turn), the reference the sample-major cascade must match bit for bit.
    fn naive_run(f: &SosFilter, x: &mut [f64], x0: Option<f64>) {
        let mut scale = 1.0;
        for s in &f.sections {
            let (mut z0, mut z1) = match x0 {
                Some(v) => (s.zi()[0] * v * scale, s.zi()[1] * v * scale),
                None => (0.0, 0.0),
            };
            scale *= s.dc_gain();
            for v in x.iter_mut() {
                let xi = *v;
                let y = s.b[0] * xi + z0;
                z0 = s.b[1] * xi - s.a[0] * y + z1;
                z1 = s.b[2] * xi - s.a[1] * y;
                *v = y;
            }
        }
    }

    fn naive_filtfilt(f: &SosFilter, x: &[f64]) -> Vec<f64> {
        let n = x.len();
        let pad = (3 * (2 * f.sections.len() + 1)).min(n - 1);
        let mut ext: Vec<f64> = (1..=pad).rev().map(|i| 2.0 * x[0] - x[i]).collect();
        ext.extend_from_slice(x);
        ext.extend((1..=pad).map(|i| 2.0 * x[n - 1] - x[n - 1 - i]));
        let e0 = ext[0];
        naive_run(f, &mut ext, Some(e0));
        ext.reverse();
        let e0 = ext[0];
        naive_run(f, &mut ext, Some(e0));
        ext.reverse();
        ext[pad..pad + n].to_vec()
    }

    /// Every cascade length (1 to 20 sections: the fixed-size and the general path) filters,
    /// forward–backward and causally, to the same bits as the section-by-section reference.
    #[test]
    fn sample_major_cascade_matches_the_section_by_section_pass_bit_for_bit() {
        let fs = 10_000.0;
        let x: Vec<f64> = (0..3000)
            .map(|i| (i as f64 * 0.731).sin() + 0.3 * (i as f64 * 2.1).cos() + 0.5)
            .collect();
        let mut filters: Vec<SosFilter> = (1..=20)
            .map(|o| SosFilter::butterworth_lowpass(o, 1200.0, fs).unwrap())
            .collect();
        filters.extend((1..=20).map(|o| {
            SosFilter::butterworth_bandpass(o, &Band::new(800.0, 2500.0).unwrap(), fs).unwrap()
        }));
        let mut lengths = std::collections::BTreeSet::new();
        for f in &filters {
            lengths.insert(f.sections.len());
            let fast = f.filtfilt(&x).unwrap();
            let slow = naive_filtfilt(f, &x);
            assert!(fast
                .iter()
                .zip(&slow)
                .all(|(a, b)| a.to_bits() == b.to_bits()));
            let mut causal = x.clone();
            naive_run(f, &mut causal, None);
            assert_eq!(f.filter(&x).unwrap(), causal);
            let mut stream = f.stream();
            let streamed: Vec<f64> = x.iter().map(|&v| stream.push(v)).collect();
            assert_eq!(streamed, causal);
        }
        assert_eq!(lengths.len(), 20, "{lengths:?}");
    }
}
