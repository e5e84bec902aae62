//! Speed without a tachometer: the ridge of a shaft order tracked through the time–frequency
//! map, then refined by the phase of that order (as MATLAB's `rpmtrack` does, with a
//! phase-demodulation refinement after Bonnardot, Badaoui, Randall, Danière, Guillet, "Use of
//! the acceleration signal of a gearbox in order to perform angular resampling (with limited
//! speed fluctuation)", MSSP 19 (2005) 766–785).
//!
//! 1. **Decimation.** The record is low-passed in its DFT just above the highest frequency the
//!    ridge can reach (H harmonics of the tracked order at the top of the speed range) and
//!    resampled at that rate by the inverse DFT of the kept bins: all later steps are cheap.
//! 2. **Coarse ridge.** Hann-windowed frames (default length 3 periods of the tracked order at
//!    the lowest speed of the range, hop a quarter of it, zero-padded 4×); each frame scores a
//!    log-spaced grid of speeds (steps of 0.5 %) by the harmonic sum Σ_{h=1..H} |X(h·o·f_r)|
//!    (the sum peaks at the fundamental, not at a multiple or a sub-multiple); the ridge is the
//!    path of largest total log score whose speed changes by at most `max_change_per_s` of
//!    itself per second (Viterbi dynamic programming).
//! 3. **Whole-record fit** (the default estimate). The coherent power of the order over the
//!    whole record, |Σ_j y_j e^{−j2π o θ(t_j)}|², is maximised over quadratic speeds f_r(t)
//!    (a polynomial-phase maximum-likelihood estimate, which integrates over every revolution of
//!    the record: the whole record's processing gain, where the coarse ridge only has one
//!    frame's) from two starts, the better kept: the ridge's least-squares quadratic (a grid
//!    over its mean and slope, then coordinate scans), and the best **linear chirp** over the
//!    whole speed range (every slope on a grid of 1/(o T), the record dechirped and one FFT for
//!    every mean speed, then coordinate scans). The chirp search finds the order where it is
//!    buried in the noise frame by frame, so that the ridge wanders (a fault's broadband noise);
//!    the ridge's start helps where the speed curves. It suits run-ups and coast-downs.
//! 4. **Phase refinement** (`local_refinement`, instead of 3). The decimated record is
//!    heterodyned by the ridge's phase 2π o θ̂(t) and averaged over a Hann window of four periods of the lowest shaft rate, which
//!    rejects every other order of the shaft; the residual phase φ(t), unwrapped, corrects the
//!    angle: θ = θ̂ + φ / (2π o), combined over the H harmonics. Done three times. Speed
//!    variations much faster than the averaging (4 periods of the lowest shaft rate) are
//!    smoothed.
//!
//! **Uncertainty.** Of the whole-record fit: the Cramér–Rao bound of a tone's frequency in
//! white noise over the record, σ_f = √6 σ / (π A T √N) (Rife & Boorstyn, IEEE Trans. IT 20
//! (1974) 591–598), with the order's coherent amplitude A and the residual noise σ. Of the
//! local refinement: the averaged baseband z̄ is the order's phasor plus noise; its magnitude's
//! relative spread σ_|z̄| / mean |z̄| estimates the phase noise σ_φ (the noise's quadrature part
//! is as large as its in-phase part), and a rate measured over the averaging time T has
//! σ_f = √2 σ_φ / (2π o T). `uncertainty_rpm` is 60 σ_f (one standard deviation).

use crate::error::{check_sample_rate, check_signal, Result, SignalError};
use crate::orders::ShaftAngle;
use crate::spectrum::SpectrumAnalyzer;
use crate::window::Window;
use realfft::num_complex::Complex64;
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

mod envelope;
mod family_search;
pub use envelope::{EnvelopeLock, EnvelopeOrders};

/// Options of [`SpectrumAnalyzer::track_speed`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrackOptions {
    /// The shaft order whose ridge is tracked (1: the shaft rate; > 0; default 1).
    pub order: f64,
    /// Lowest speed searched, rpm (default 60).
    pub min_rpm: f64,
    /// Highest speed searched, rpm (default 6000).
    pub max_rpm: f64,
    /// Harmonics of the order in the coarse ridge's harmonic sum (1..=8; default 1: with
    /// more, a record whose harmonics are only noise gives a noisier ridge; keep the speed range
    /// free of twice the lowest speed instead).
    pub harmonics: u32,
    /// Largest relative speed change per second the ridge may make (default 1: ±100 %/s).
    pub max_change_per_s: f64,
    /// Frame length, s; `None`: 3 periods of the order at `min_rpm`, at most a quarter of the
    /// record.
    pub frame_s: Option<f64>,
    /// Follow the speed locally by the order's phase (step 4; default false): for fluctuations
    /// faster than a quadratic over the record can follow, when the order stands well above the
    /// noise. Off, the speed is the quadratic of step 3.
    pub local_refinement: bool,
}

impl Default for TrackOptions {
    fn default() -> Self {
        Self {
            order: 1.0,
            min_rpm: 60.0,
            max_rpm: 6000.0,
            harmonics: 1,
            max_change_per_s: 1.0,
            frame_s: None,
            local_refinement: false,
        }
    }
}

/// A speed estimated from the record.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrackedSpeed {
    /// The shaft angle (θ = 0 at t = 0 of the coarse ridge; its origin is arbitrary).
    #[serde(skip)]
    pub angle: ShaftAngle,
    /// Times of the speed samples, s.
    pub time_s: Vec<f64>,
    /// Speed at those times, rpm.
    pub speed_rpm: Vec<f64>,
    /// One standard deviation of a speed sample, rpm (module docs).
    pub uncertainty_rpm: f64,
    /// Lowest speed, rpm.
    pub speed_min_rpm: f64,
    /// Highest speed, rpm.
    pub speed_max_rpm: f64,
    /// The fault-family search of [`SpectrumAnalyzer::track_speed_with_envelope`] (`None`
    /// from [`SpectrumAnalyzer::track_speed`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub envelope: Option<EnvelopeLock>,
}

/// Length of the phase averaging in periods of the lowest shaft rate of the coarse ridge: long
/// enough that every other order falls beyond the Hann window's main lobe (half-width 2 / T).
const AVERAGING_PERIODS: f64 = 4.0;

/// The rate at a knot is the slope of the parabola through the knots this many strides (a
/// quarter of the averaging window each) on either side: ± half a window.
const RATE_SPREAD_KNOTS: usize = 4;

/// Degree of the polynomial speed model fitted to the whole record.
const POLY_DEGREE: usize = 2;

/// Samples per block of the objective's phasor recurrence (`PolySpeed::objective`).
const OBJECTIVE_BLOCK: usize = 256;

/// Grid step of the coarse ridge (relative).
pub(super) const GRID_STEP: f64 = 0.005;

fn invalid(field: &'static str, value: f64, reason: &'static str) -> SignalError {
    SignalError::InvalidParameter {
        field,
        value,
        reason,
    }
}

fn check_options(o: &TrackOptions, fs_hz: f64) -> Result<()> {
    if !(o.order.is_finite() && o.order > 0.0 && o.order <= 1000.0) {
        return Err(invalid("order", o.order, "must lie in (0, 1000]"));
    }
    if !(o.min_rpm.is_finite() && o.min_rpm > 0.0) {
        return Err(invalid("min_rpm", o.min_rpm, "must be > 0"));
    }
    if !(o.max_rpm.is_finite() && o.max_rpm > 1.05 * o.min_rpm) {
        return Err(invalid("max_rpm", o.max_rpm, "must exceed 1.05 min_rpm"));
    }
    if !(1..=8).contains(&o.harmonics) {
        return Err(invalid(
            "harmonics",
            f64::from(o.harmonics),
            "must be in 1..=8",
        ));
    }
    if !(o.max_change_per_s.is_finite() && o.max_change_per_s > 0.0) {
        return Err(invalid(
            "max_change_per_s",
            o.max_change_per_s,
            "must be > 0",
        ));
    }
    check_below_nyquist(f64::from(o.harmonics) * o.order * o.max_rpm / 60.0, fs_hz)
}

/// Refuses a highest searched line `top_hz` (at `max_rpm`) at or above the Nyquist frequency.
pub(crate) fn check_below_nyquist(top_hz: f64, fs_hz: f64) -> Result<()> {
    if top_hz >= 0.5 * fs_hz {
        return Err(SignalError::AboveNyquist {
            field: "max_rpm",
            value_hz: top_hz,
            nyquist_hz: 0.5 * fs_hz,
        });
    }
    Ok(())
}

/// The smallest 5-smooth number ≥ `n`.
fn smooth_ceil(n: usize) -> usize {
    let smooth = |mut m: usize| {
        for p in [2, 3, 5] {
            while m > 0 && m.is_multiple_of(p) {
                m /= p;
            }
        }
        m == 1
    };
    (n.max(1)..).find(|&m| smooth(m)).unwrap_or(n)
}

impl SpectrumAnalyzer {
    /// `x` low-passed at `keep_hz` and resampled at about 2.5 `keep_hz` (module docs, step 1):
    /// the samples and their rate. The record when it is not worth it.
    fn spectral_decimate(
        &mut self,
        x: &[f64],
        fs_hz: f64,
        keep_hz: f64,
    ) -> Result<(Vec<f64>, f64)> {
        let n = smooth_ceil(x.len());
        let m = smooth_ceil(((2.5 * keep_hz / fs_hz) * n as f64).ceil() as usize).max(16);
        if m >= n {
            return Ok((x.to_vec(), fs_hz));
        }
        let mut buf = x.to_vec();
        buf.resize(n, 0.0);
        self.forward_of(&mut buf)?;
        drop(buf);
        let keep = ((keep_hz / fs_hz) * n as f64).floor() as usize;
        let keep = keep.min(m / 2 - 1);
        let mut short = vec![Complex64::new(0.0, 0.0); m / 2 + 1];
        let scale = 1.0 / n as f64;
        for (d, &c) in short.iter_mut().zip(&self.spec_buf).take(keep + 1) {
            *d = c * scale;
        }
        let mut y = vec![0.0; m];
        self.inverse_of(&mut short, &mut y)?;
        let fs_d = fs_hz * m as f64 / n as f64;
        y.truncate(((x.len() as f64) * m as f64 / n as f64).floor() as usize);
        Ok((y, fs_d))
    }

    /// The speed of the shaft estimated from the record `x` alone (module docs).
    ///
    /// # Errors
    /// [`SignalError`] naming `signal` (shorter than 4 frames, not finite), `sample_rate_hz`,
    /// an option out of range, or `record` when the refined angle does not increase (no order
    /// ridge in the record).
    pub fn track_speed(
        &mut self,
        x: &[f64],
        fs_hz: f64,
        options: &TrackOptions,
    ) -> Result<TrackedSpeed> {
        check_signal("signal", x, 64)?;
        check_sample_rate(fs_hz)?;
        check_options(options, fs_hz)?;
        let (y, fs_d) = self.shaft_band(x, fs_hz, options)?;
        self.track_speed_in_shaft_band(&y, fs_d, x.len(), fs_hz, options)
    }

    /// The record, mean removed, decimated above the highest harmonic of the tracked order at
    /// `max_rpm` (module docs, step 1): samples and rate.
    fn shaft_band(&mut self, x: &[f64], fs_hz: f64, o: &TrackOptions) -> Result<(Vec<f64>, f64)> {
        let top_hz = f64::from(o.harmonics) * o.order * o.max_rpm / 60.0;
        let mean = x.iter().sum::<f64>() / x.len() as f64;
        let centred: Vec<f64> = x.iter().map(|v| v - mean).collect();
        self.spectral_decimate(&centred, fs_hz, 1.2 * top_hz)
    }

    /// [`Self::track_speed`] from the record's [`Self::shaft_band`] `y` at `fs_d` (the record:
    /// `n` samples at `fs_hz`).
    fn track_speed_in_shaft_band(
        &mut self,
        y: &[f64],
        fs_d: f64,
        n: usize,
        fs_hz: f64,
        o: &TrackOptions,
    ) -> Result<TrackedSpeed> {
        let duration = y.len() as f64 / fs_d;
        let frame_s = o
            .frame_s
            .unwrap_or(3.0 * 60.0 / (o.order * o.min_rpm))
            .min(0.25 * duration);
        let frame = (frame_s * fs_d).round() as usize;
        if frame < 16 {
            return Err(SignalError::TooShort {
                field: "signal",
                len: n,
                min: (16.0 * fs_hz / fs_d).ceil() as usize * 4,
            });
        }
        let ridge = self.coarse_ridge(y, fs_d, frame, o)?;
        let poly = best_fit(y, fs_d, o, &ridge, duration);
        let base = poly.angle(duration)?;
        let (lo, _) = base.rate_range_hz(0.0, duration);
        let avg_s = AVERAGING_PERIODS / lo;
        if !o.local_refinement {
            let t = summarise(base, duration, 0.0, o.order, avg_s);
            return Ok(TrackedSpeed {
                uncertainty_rpm: poly.uncertainty_rpm(y, fs_d, o, duration),
                ..t
            });
        }
        // From the ridge itself: a quadratic cannot follow what the refinement is for.
        let mut angle = ShaftAngle::from_speed_table(&ridge)?;
        let avg_s = AVERAGING_PERIODS / angle.rate_range_hz(0.0, duration).0;
        let mut sigma_phi = f64::INFINITY;
        for _ in 0..3 {
            let (a, s) = refine(y, fs_d, &angle, o, avg_s)?;
            angle = a;
            sigma_phi = s;
        }
        Ok(summarise(angle, duration, sigma_phi, o.order, avg_s))
    }

    /// The coarse ridge (step 2): (frame centre time, rpm) points.
    fn coarse_ridge(
        &mut self,
        y: &[f64],
        fs_d: f64,
        frame: usize,
        o: &TrackOptions,
    ) -> Result<Vec<(f64, f64)>> {
        let hop = (frame / 4).max(1);
        let n_frames = (y.len() - frame) / hop + 1;
        let nfft = (4 * frame).next_power_of_two();
        let grid: Vec<f64> = {
            let c = ((o.max_rpm / o.min_rpm).ln() / (1.0 + GRID_STEP).ln()).ceil() as usize + 1;
            (0..c)
                .map(|i| o.min_rpm * (1.0 + GRID_STEP).powi(i as i32) / 60.0)
                .collect()
        };
        let w = Window::Hann.coefficients(frame);
        let bin_per_hz = nfft as f64 / fs_d;
        let mut scores = vec![0.0; n_frames * grid.len()];
        let mut buf = vec![0.0; nfft];
        let mut mag = vec![0.0; nfft / 2 + 1];
        for f in 0..n_frames {
            buf.iter_mut().for_each(|v| *v = 0.0);
            for (i, b) in buf[..frame].iter_mut().enumerate() {
                *b = y[f * hop + i] * w[i];
            }
            self.forward_of(&mut buf)?;
            for (m, c) in mag.iter_mut().zip(&self.spec_buf) {
                *m = c.norm();
            }
            let floor = 1e-12 * mag.iter().fold(0.0f64, |a, &b| a.max(b)) + f64::MIN_POSITIVE;
            for (g, &fr) in grid.iter().enumerate() {
                let mut s = 0.0;
                for h in 1..=o.harmonics {
                    let p = f64::from(h) * o.order * fr * bin_per_hz;
                    let i = p.floor() as usize;
                    let u = p - i as f64;
                    s += mag[i] * (1.0 - u) + mag[(i + 1).min(mag.len() - 1)] * u;
                }
                scores[f * grid.len() + g] = (s + floor).ln();
            }
        }
        let hop_s = hop as f64 / fs_d;
        let jump =
            ((1.0 + o.max_change_per_s * hop_s).ln() / (1.0 + GRID_STEP).ln()).ceil() as usize;
        let path = viterbi(&scores, n_frames, grid.len(), jump.max(1));
        Ok(path
            .iter()
            .enumerate()
            .map(|(f, &g)| {
                (
                    ((f * hop) as f64 + 0.5 * frame as f64) / fs_d,
                    60.0 * grid[g],
                )
            })
            .collect())
    }
}

/// The path through `n_frames × n_grid` scores of largest sum whose index moves by at most
/// `jump` per frame.
fn viterbi(scores: &[f64], n_frames: usize, n_grid: usize, jump: usize) -> Vec<usize> {
    let mut acc = scores[..n_grid].to_vec();
    let mut next = vec![0.0; n_grid];
    let mut back = vec![0usize; n_frames * n_grid];
    for f in 1..n_frames {
        for g in 0..n_grid {
            let (lo, hi) = (g.saturating_sub(jump), (g + jump).min(n_grid - 1));
            let mut best = lo;
            for c in lo..=hi {
                if acc[c] > acc[best] {
                    best = c;
                }
            }
            next[g] = acc[best] + scores[f * n_grid + g];
            back[f * n_grid + g] = best;
        }
        std::mem::swap(&mut acc, &mut next);
    }
    let mut g = (0..n_grid).fold(0, |b, c| if acc[c] > acc[b] { c } else { b });
    let mut path = vec![0; n_frames];
    for f in (0..n_frames).rev() {
        path[f] = g;
        g = back[f * n_grid + g];
    }
    path
}

/// One phase refinement (step 4): the refined angle and the phase-noise estimate σ_φ of the
/// order. Each of the H harmonics h·o gives a residual angle arg(z̄_h)/(2π h o), its own phase
/// offset removed; they are combined with weights |z̄_h|² h² (the inverse of their variances
/// when each stands above the noise: keep `harmonics` to those that do). Knots where the averaging
/// window fits in the record; the angle over the first and last half window is the parabola
/// through the three knots nearest the end (exact on a ramp); the rate at a knot is the
/// central difference over ± half a window (exact on a ramp).
fn refine(
    y: &[f64],
    fs_d: f64,
    angle: &ShaftAngle,
    o: &TrackOptions,
    avg_s: f64,
) -> Result<(ShaftAngle, f64)> {
    let n = y.len();
    let base: Vec<f64> = (0..n).map(|j| angle.turns_at(j as f64 / fs_d)).collect();
    let half = ((0.5 * avg_s * fs_d).round() as usize).max(8);
    let stride = (half / 4).max(1);
    let no_ridge = |v: f64| {
        invalid(
            "record",
            v,
            "holds no ridge of the order: the tracked angle does not increase",
        )
    };
    if n < 2 * half + 3 * stride {
        return Err(no_ridge(n as f64));
    }
    let centres: Vec<usize> = (half..n - half).step_by(stride).collect();
    let (num, den, mags) = harmonic_residuals(y, &base, &centres, half, o);
    let mut t = vec![0.0];
    let mut th = vec![0.0];
    for (i, &c) in centres.iter().enumerate() {
        let d = if den[i] > 0.0 { num[i] / den[i] } else { 0.0 };
        t.push(c as f64 / fs_d);
        th.push(base[c] + d);
    }
    let t_end = (n - 1) as f64 / fs_d;
    let k = t.len();
    th[0] = parabola_at(&t[1..4], &th[1..4], 0.0);
    t.push(t_end);
    th.push(parabola_at(&t[k - 3..k], &th[k - 3..k], t_end));
    if th.windows(2).any(|p| p[1] <= p[0]) {
        return Err(no_ridge(th.len() as f64));
    }
    let rates = central_rates(&t, &th, RATE_SPREAD_KNOTS);
    if rates.iter().any(|r| !(r.is_finite() && *r > 0.0)) {
        return Err(no_ridge(0.0));
    }
    let mean = mags.iter().sum::<f64>() / mags.len() as f64;
    let var = mags.iter().map(|m| (m - mean).powi(2)).sum::<f64>() / mags.len() as f64;
    let sigma_phi = if mean > 0.0 {
        var.sqrt() / mean
    } else {
        f64::INFINITY
    };
    Ok((ShaftAngle::from_knots(t, th, rates)?, sigma_phi))
}

/// The residual angles of the H harmonics at `centres`, combined: Σ w_h d_h and Σ w_h per
/// centre, and the magnitudes of the first harmonic's averages (step 4).
fn harmonic_residuals(
    y: &[f64],
    base: &[f64],
    centres: &[usize],
    half: usize,
    o: &TrackOptions,
) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let n = y.len();
    let hs = o.harmonics as usize;
    let mut z = vec![Complex64::new(0.0, 0.0); n];
    let m = centres.len();
    let mut num = vec![0.0; m];
    let mut den = vec![0.0; m];
    let mut d = vec![0.0; m];
    let mut w = vec![0.0; m];
    let mut mags = Vec::with_capacity(m);
    for h in 1..=hs {
        let oh = h as f64 * o.order;
        for (zj, (&v, &b)) in z.iter_mut().zip(y.iter().zip(base)) {
            *zj = Complex64::from_polar(v, -TAU * oh * b);
        }
        let mut prev: Option<f64> = None;
        let mut unwrap = 0.0;
        for (i, &c) in centres.iter().enumerate() {
            let s = window_average(&z, c, half);
            let phi = s.arg();
            if let Some(p) = prev {
                unwrap -= TAU * ((phi - p) / TAU).round();
            }
            prev = Some(phi);
            d[i] = (phi + unwrap) / (TAU * oh);
            w[i] = s.norm_sqr() * (h * h) as f64;
            if h == 1 {
                mags.push(s.norm());
            }
        }
        // Each harmonic has its own phase at θ = 0: only its variation is the angle's.
        let offset = d.iter().zip(&w).map(|(a, b)| a * b).sum::<f64>()
            / w.iter().sum::<f64>().max(f64::MIN_POSITIVE);
        for i in 0..m {
            num[i] += w[i] * (d[i] - offset);
            den[i] += w[i];
        }
    }
    (num, den, mags)
}

/// Rates at the knots: the slope at knot i of the parabola through knots i − r, i, i + r,
/// r = min(q, i, k − 1 − i) (at the ends, through the end knot and the knots q and 2q in):
/// exact on a quadratic angle (a ramp) whatever the spacing, and averaging the angle's noise
/// over ± q knots.
fn central_rates(t: &[f64], th: &[f64], q: usize) -> Vec<f64> {
    let k = t.len();
    let q = q.min((k - 1) / 2).max(1);
    let slope = |i: [usize; 3], at: usize| {
        let tt = [t[i[0]], t[i[1]], t[i[2]]];
        let yy = [th[i[0]], th[i[1]], th[i[2]]];
        crate::tacho::parabola_slopes(&tt, &yy)[at]
    };
    (0..k)
        .map(|i| {
            if i == 0 {
                slope([0, q, 2 * q], 0)
            } else if i == k - 1 {
                slope([k - 1 - 2 * q, k - 1 - q, k - 1], 2)
            } else {
                let r = q.min(i).min(k - 1 - i);
                slope([i - r, i, i + r], 1)
            }
        })
        .collect()
}

/// The speed as a polynomial over the record: f_r(t) = Σ c_k u^k, u = 2t/T − 1 (module docs,
/// step 3): fitted to the coarse ridge by least squares, then moved to the maximum of the
/// coherent power of the order's harmonics over the whole record,
/// J(c) = Σ_h |Σ_j y_j e^{−j2π h o θ_c(t_j)}|² (the order spectrum's peaks as sharp as they
/// get: a polynomial-phase maximum-likelihood estimate in white noise).
#[derive(Debug, Clone)]
struct PolySpeed {
    c: [f64; POLY_DEGREE + 1],
    duration_s: f64,
}

impl PolySpeed {
    fn fit(ridge: &[(f64, f64)], duration_s: f64) -> Self {
        const M: usize = POLY_DEGREE + 1;
        let mut a = [[0.0; M]; M];
        let mut b = [0.0; M];
        let deg = POLY_DEGREE.min(ridge.len().saturating_sub(1));
        for &(t, rpm) in ridge {
            let u = 2.0 * t / duration_s - 1.0;
            let p: Vec<f64> = (0..=deg).map(|k| u.powi(k as i32)).collect();
            for i in 0..=deg {
                b[i] += p[i] * rpm / 60.0;
                for j in 0..=deg {
                    a[i][j] += p[i] * p[j];
                }
            }
        }
        let mut c = [0.0; M];
        c[..=deg].copy_from_slice(&solve(&mut a, &mut b, deg + 1)[..=deg]);
        if !c.iter().all(|v| v.is_finite()) || c[0] <= 0.0 {
            let mean = ridge.iter().map(|p| p.1).sum::<f64>() / ridge.len() as f64 / 60.0;
            c = [0.0; M];
            c[0] = mean;
        }
        Self { c, duration_s }
    }

    /// θ(t) in turns.
    fn turns(&self, t: f64) -> f64 {
        let h = 0.5 * self.duration_s;
        let u = t / h - 1.0;
        let mut s = 0.0;
        for (k, ck) in self.c.iter().enumerate() {
            let e = k as i32 + 1;
            s += ck * (u.powi(e) - (-1.0f64).powi(e)) / f64::from(e);
        }
        h * s
    }

    fn rate(&self, t: f64) -> f64 {
        let u = 2.0 * t / self.duration_s - 1.0;
        self.c.iter().rev().fold(0.0, |acc, ck| acc * u + ck)
    }

    /// θ and its first three derivatives at `t` (turns, turns/s, …): the angle is a cubic
    /// (the speed a quadratic), so its Taylor expansion at `t` to the third order is exact.
    fn taylor(&self, t: f64) -> [f64; 4] {
        const { assert!(POLY_DEGREE == 2, "taylor() expands a cubic angle") };
        let h = 0.5 * self.duration_s;
        let u = t / h - 1.0;
        let [c0, c1, c2] = self.c;
        [
            self.turns(t),
            c0 + u * (c1 + u * c2),
            (c1 + 2.0 * u * c2) / h,
            2.0 * c2 / (h * h),
        ]
    }

    /// J = Σ_h |Σ_j y_j e^{−j2π h o θ(t_j)}|² over the first `o.harmonics` harmonics. The
    /// phasor of each block of [`OBJECTIVE_BLOCK`] samples starts from the exact phase and
    /// advances by the cubic's forward differences (phasor products: no sine or cosine per
    /// sample); the rounding error restarts with every block (about 1e-13 of a turn).
    fn objective(&self, y: &[f64], fs_d: f64, o: &TrackOptions) -> f64 {
        let mut acc = [Complex64::new(0.0, 0.0); 8];
        let hs = o.harmonics as usize;
        let dt = 1.0 / fs_d;
        let cis = |phase_turns: f64| {
            let (sn, cs) = (-TAU * o.order * phase_turns).sin_cos();
            Complex64::new(cs, sn)
        };
        for (b, block) in y.chunks(OBJECTIVE_BLOCK).enumerate() {
            let [th, w1, w2, w3] = self.taylor((b * OBJECTIVE_BLOCK) as f64 * dt);
            // θ(t_b + k dt) − θ(t_b) = d1 k + d2 k² + d3 k³; its forward differences at k = 0.
            let (d1, d2, d3) = (w1 * dt, 0.5 * w2 * dt * dt, w3 * dt * dt * dt / 6.0);
            let mut z = cis(th);
            let mut r = cis(d1 + d2 + d3);
            let mut s = cis(2.0 * d2 + 6.0 * d3);
            let q = cis(6.0 * d3);
            for &v in block {
                let mut zh = z;
                for a in acc.iter_mut().take(hs) {
                    *a += zh * v;
                    zh *= z;
                }
                z *= r;
                r *= s;
                s *= q;
            }
        }
        acc.iter().take(hs).map(|a| a.norm_sqr()).sum()
    }

    /// Coordinate scans of the coefficients, 21 points each, the span shrinking fourfold per
    /// round: c₀ over ± 3 grid steps of the ridge (or ± 2 main lobes), the others over a
    /// fraction of c₀.
    fn maximise(mut self, y: &[f64], fs_d: f64, o: &TrackOptions) -> Self {
        // The tracked order alone: harmonics that are only noise would flatten the maximum.
        let o = &TrackOptions { harmonics: 1, ..*o };
        let lobe = 1.0 / (self.duration_s * o.order);
        let steps = self.grid(y, fs_d, o, lobe);
        let mut span = [0.0; POLY_DEGREE + 1];
        span[0] = 2.0 * steps[0];
        span[1] = 2.0 * steps[1];
        for s in span.iter_mut().skip(2) {
            *s = (3.0 * GRID_STEP * self.c[0]).max(2.0 * lobe);
        }
        self.scan(y, fs_d, o, span, SCAN_ROUNDS)
    }

    /// `rounds` rounds of coordinate scans, 21 points each over ± `span`, the span shrinking
    /// fourfold per round (the last step: `span` / (10 · 4^(rounds − 1))).
    fn scan(
        mut self,
        y: &[f64],
        fs_d: f64,
        o: &TrackOptions,
        mut span: [f64; 3],
        rounds: usize,
    ) -> Self {
        let mut best = self.objective(y, fs_d, o);
        for _round in 0..rounds {
            #[allow(clippy::needless_range_loop)]
            for k in 0..=POLY_DEGREE {
                let centre = self.c[k];
                let mut best_v = centre;
                for i in -10..=10 {
                    let v = centre + span[k] * f64::from(i) / 10.0;
                    self.c[k] = v;
                    if self.rate(0.0) <= 0.0 || self.rate(self.duration_s) <= 0.0 {
                        continue;
                    }
                    let j = self.objective(y, fs_d, o);
                    if j > best {
                        best = j;
                        best_v = v;
                    }
                }
                self.c[k] = best_v;
                span[k] *= 0.25;
            }
        }
        self
    }

    /// A grid over the mean speed c₀ (± 10 %) and the slope c₁ (± 60 % of c₀ across the
    /// record), at most 41 points each and no coarser than needed to land within the main lobe
    /// (half a lobe apart) when the record is short enough; moves to its best point and returns
    /// the two grid steps. The ridge of a short run-up is smeared over each frame, so its slope
    /// may be far off.
    fn grid(&mut self, y: &[f64], fs_d: f64, o: &TrackOptions, lobe: f64) -> [f64; 2] {
        let (c0, c1) = (self.c[0], self.c[1]);
        let r0 = 0.1 * c0;
        let r1 = 0.6 * c0;
        let n0 = ((2.0 * r0 / (0.5 * lobe)).ceil() as usize).clamp(2, 40);
        let n1 = ((2.0 * r1 / (2.0 * lobe)).ceil() as usize).clamp(2, 40);
        let (s0, s1) = (2.0 * r0 / n0 as f64, 2.0 * r1 / n1 as f64);
        let mut best = (self.objective(y, fs_d, o), c0, c1);
        for i in 0..=n0 {
            for k in 0..=n1 {
                self.c[0] = c0 - r0 + s0 * i as f64;
                self.c[1] = c1 - r1 + s1 * k as f64;
                if self.rate(0.0) <= 0.0 || self.rate(self.duration_s) <= 0.0 {
                    continue;
                }
                let j = self.objective(y, fs_d, o);
                if j > best.0 {
                    best = (j, self.c[0], self.c[1]);
                }
            }
        }
        self.c[0] = best.1;
        self.c[1] = best.2;
        [s0, s1]
    }

    /// The angle as knots every 1/64 of the record (θ and rate exact at them).
    fn angle(&self, duration_s: f64) -> Result<ShaftAngle> {
        let n = 65;
        let t: Vec<f64> = (0..n)
            .map(|i| duration_s * i as f64 / (n - 1) as f64)
            .collect();
        let th: Vec<f64> = t.iter().map(|&ti| self.turns(ti)).collect();
        let w: Vec<f64> = t.iter().map(|&ti| self.rate(ti)).collect();
        if w.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
            return Err(invalid(
                "record",
                0.0,
                "holds no ridge of the order: the fitted speed is not > 0",
            ));
        }
        ShaftAngle::from_knots(t, th, w)
    }

    /// One standard deviation of the mean speed of the fit, rpm: the Cramér–Rao bound of a
    /// tone's frequency over T in white noise, σ_f = √(6/(N (2π)² SNR T²))·…, evaluated with the
    /// order's coherent amplitude A and the residual noise variance: σ_f = √6 σ / (π A T √N).
    fn uncertainty_rpm(&self, y: &[f64], fs_d: f64, o: &TrackOptions, duration_s: f64) -> f64 {
        let n = y.len() as f64;
        let j = self.objective(y, fs_d, &TrackOptions { harmonics: 1, ..*o });
        let amp = 2.0 * j.sqrt() / n;
        let var = y.iter().map(|v| v * v).sum::<f64>() / n - 0.5 * amp * amp;
        let sigma = var.max(0.0).sqrt();
        60.0 * 6f64.sqrt() * sigma
            / (std::f64::consts::PI * amp.max(f64::MIN_POSITIVE) * duration_s * n.sqrt())
            / o.order
    }
}

/// The whole-record fit (step 3): of the two starting points, the ridge's least-squares
/// quadratic and the best linear chirp of the whole record ([`PolySpeed::chirp_search`]), each
/// refined by [`PolySpeed::maximise`], the one of larger coherent power. The ridge has one
/// frame's processing gain, the chirp search the whole record's: where the order is buried in
/// the noise frame by frame (a fault's broadband noise at 0 dB), the ridge wanders and only the
/// chirp search finds it; where the speed curves, the ridge's quadratic starts closer.
fn best_fit(
    y: &[f64],
    fs_d: f64,
    o: &TrackOptions,
    ridge: &[(f64, f64)],
    duration: f64,
) -> PolySpeed {
    let from_ridge = PolySpeed::fit(ridge, duration).maximise(y, fs_d, o);
    let Some(chirp) = PolySpeed::chirp_search(y, fs_d, o, duration) else {
        return from_ridge;
    };
    let one = TrackOptions { harmonics: 1, ..*o };
    let from_chirp = chirp.refine(y, fs_d, &one, SCAN_ROUNDS);
    if from_chirp.objective(y, fs_d, &one) > from_ridge.objective(y, fs_d, &one) {
        from_chirp
    } else {
        from_ridge
    }
}

/// Rounds of the whole-record fit's coordinate scans ([`PolySpeed::scan`]): the last step is
/// 1/2560 of the first span.
const SCAN_ROUNDS: usize = 5;

/// Most slopes the chirp search scans (its step is widened beyond that).
const MAX_CHIRP_SLOPES: usize = 1024;

impl PolySpeed {
    /// The linear speed f_r(t) = c₀ + c₁ u (u = 2t/T − 1) of largest coherent power of the
    /// order over the whole record, among those whose speed stays within the options' range and
    /// changes by at most `max_change_per_s`: for each slope c₁ on a grid of steps 1/(o T) (half
    /// a step leaves a quadratic phase error of at most π/4 peak to peak), the record is
    /// dechirped by c₁'s phase, 2π o c₁ (t²/T − t), and one zero-padded FFT gives the power at
    /// every mean speed c₀ (bins a quarter of the main lobe apart). `None` when the record or
    /// the range leaves nothing to scan.
    fn chirp_search(y: &[f64], fs_d: f64, o: &TrackOptions, duration: f64) -> Option<Self> {
        let (lo, hi) = (o.min_rpm / 60.0, o.max_rpm / 60.0);
        let reach = (0.5 * (hi - lo)).min(0.5 * o.max_change_per_s * duration * hi);
        let step = (1.0 / (o.order * duration)).max(2.0 * reach / MAX_CHIRP_SLOPES as f64);
        let n_slopes = (reach / step).floor() as usize;
        let len = (4 * y.len()).next_power_of_two();
        if y.len() < 16 || len > 1 << 24 {
            return None;
        }
        let fft = crate::plan_cache::complex_forward(&mut rustfft::FftPlanner::new(), len);
        let mut buf = vec![Complex64::new(0.0, 0.0); len];
        let mut scratch = vec![Complex64::new(0.0, 0.0); fft.get_inplace_scratch_len()];
        let bin_hz = fs_d / len as f64 / o.order;
        let mut best = (f64::NEG_INFINITY, 0.0, 0.0);
        for i in 0..=2 * n_slopes {
            let c1 = (i as f64 - n_slopes as f64) * step;
            dechirp_into(y, fs_d, o.order * c1, duration, &mut buf);
            fft.process_with_scratch(&mut buf, &mut scratch);
            // Mean speeds whose ends stay in [lo, hi]; bins of f = o c₀ below Nyquist.
            let k0 = ((lo + c1.abs()) / bin_hz).ceil() as usize;
            let k1 = (((hi - c1.abs()) / bin_hz).floor() as usize).min(len / 2);
            for (k, z) in buf.iter().enumerate().take(k1 + 1).skip(k0) {
                let p = z.norm_sqr();
                if p > best.0 {
                    best = (p, k as f64 * bin_hz, c1);
                }
            }
        }
        (best.0 > 0.0).then_some(Self {
            c: [best.1, best.2, 0.0],
            duration_s: duration,
        })
    }

    /// `rounds` rounds of coordinate scans (as [`Self::maximise`] after its grid) from a start
    /// within a main lobe and a slope step of the optimum: spans of a lobe, a slope step and
    /// the curvature's.
    fn refine(self, y: &[f64], fs_d: f64, o: &TrackOptions, rounds: usize) -> Self {
        let lobe = 1.0 / (self.duration_s * o.order);
        let span = [lobe, lobe, (3.0 * GRID_STEP * self.c[0]).max(2.0 * lobe)];
        self.scan(y, fs_d, o, span, rounds)
    }
}

/// `y` (at `fs_d`, zero-padded to `buf`'s length) times e^{−j2π a (t²/T − t)}, the phasor
/// advanced by its forward differences from the exact phase every [`OBJECTIVE_BLOCK`] samples.
fn dechirp_into(y: &[f64], fs_d: f64, a: f64, duration: f64, buf: &mut [Complex64]) {
    let dt = 1.0 / fs_d;
    let cis = |turns: f64| {
        let (sn, cs) = (-TAU * turns).sin_cos();
        Complex64::new(cs, sn)
    };
    for (b, (block, out)) in y
        .chunks(OBJECTIVE_BLOCK)
        .zip(buf.chunks_mut(OBJECTIVE_BLOCK))
        .enumerate()
    {
        let t = (b * OBJECTIVE_BLOCK) as f64 * dt;
        // a ((t + k dt)²/T − (t + k dt)) = phase(t) + d1 k + d2 k².
        let (d1, d2) = (a * (2.0 * t / duration - 1.0) * dt, a * dt * dt / duration);
        let mut z = cis(a * (t * t / duration - t));
        let mut r = cis(d1 + d2);
        let s = cis(2.0 * d2);
        for (o, &v) in out.iter_mut().zip(block) {
            *o = z * v;
            z *= r;
            r *= s;
        }
    }
    buf[y.len()..]
        .iter_mut()
        .for_each(|v| *v = Complex64::new(0.0, 0.0));
}

/// Solves the m × m system `a x = b` by Gaussian elimination with partial pivoting (NaN when
/// singular).
fn solve<const M: usize>(a: &mut [[f64; M]; M], b: &mut [f64; M], m: usize) -> [f64; M] {
    for col in 0..m {
        let piv = (col..m).fold(col, |p, r| {
            if a[r][col].abs() > a[p][col].abs() {
                r
            } else {
                p
            }
        });
        a.swap(col, piv);
        b.swap(col, piv);
        let d = a[col][col];
        for r in col + 1..m {
            let f = a[r][col] / d;
            let pivot_row = a[col];
            for (x, p) in a[r][col..m].iter_mut().zip(&pivot_row[col..m]) {
                *x -= f * p;
            }
            b[r] -= f * b[col];
        }
    }
    let mut x = [0.0; M];
    for r in (0..m).rev() {
        let s: f64 = (r + 1..m).map(|c| a[r][c] * x[c]).sum();
        x[r] = (b[r] - s) / a[r][r];
    }
    x
}

/// The value at `x` of the parabola through three points.
fn parabola_at(t: &[f64], y: &[f64], x: f64) -> f64 {
    let l =
        |i: usize, j: usize, k: usize| (x - t[j]) * (x - t[k]) / ((t[i] - t[j]) * (t[i] - t[k]));
    y[0] * l(0, 1, 2) + y[1] * l(1, 0, 2) + y[2] * l(2, 0, 1)
}

/// The Hann-weighted average of `z` over `c − half ..= c + half`. Allocates nothing.
fn window_average(z: &[Complex64], c: usize, half: usize) -> Complex64 {
    let mut s = Complex64::new(0.0, 0.0);
    let mut ws = 0.0;
    for (j, zj) in z.iter().enumerate().take(c + half + 1).skip(c - half) {
        let u = (j as f64 - c as f64) / half as f64;
        let w = 0.5 + 0.5 * (std::f64::consts::PI * u).cos();
        s += zj * w;
        ws += w;
    }
    s / ws
}

fn summarise(
    angle: ShaftAngle,
    duration: f64,
    sigma_phi: f64,
    order: f64,
    avg_s: f64,
) -> TrackedSpeed {
    let time_s: Vec<f64> = angle.knot_times_s().to_vec();
    let speed_rpm: Vec<f64> = time_s.iter().map(|&t| angle.speed_rpm_at(t)).collect();
    let (lo, hi) = angle.rate_range_hz(0.0, duration);
    let sigma_f = std::f64::consts::SQRT_2 * sigma_phi / (TAU * order * 0.5 * avg_s);
    TrackedSpeed {
        angle,
        time_s,
        speed_rpm,
        uncertainty_rpm: 60.0 * sigma_f,
        speed_min_rpm: 60.0 * lo,
        speed_max_rpm: 60.0 * hi,
        envelope: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn noise(seed: &mut u64) -> f64 {
        // Sum of 4 uniforms: roughly Gaussian, variance 1/3.
        (0..4).map(|_| bearing_testkit::lcg_uniform(seed)).sum()
    }

    /// Shaft harmonics 1–3 following `turns`, an impulsive fault train at order 3.58 ringing at
    /// 3 kHz, and noise.
    fn run_up_record(turns: &dyn Fn(f64) -> f64, fs: f64, n: usize) -> Vec<f64> {
        run_up_record_noise(turns, fs, n, 1.0)
    }

    fn run_up_record_noise(
        turns: &dyn Fn(f64) -> f64,
        fs: f64,
        n: usize,
        noise_gain: f64,
    ) -> Vec<f64> {
        let mut seed = 5u64;
        (0..n)
            .map(|i| {
                let t = i as f64 / fs;
                let th = turns(t);
                let shaft = 0.5 * (TAU * th).cos()
                    + 0.3 * (TAU * 2.0 * th + 1.0).cos()
                    + 0.2 * (TAU * 3.0 * th + 2.0).cos();
                let ph = (3.58 * th).fract();
                let imp = (-ph * 40.0).exp() * (TAU * 3000.0 * t).sin();
                shaft + imp + noise_gain * noise(&mut seed)
            })
            .collect()
    }

    fn worst_error(r: &TrackedSpeed, truth_rpm: &dyn Fn(f64) -> f64, t_end: f64) -> f64 {
        worst_error_in(r, truth_rpm, 0.0, t_end)
    }

    fn worst_error_in(r: &TrackedSpeed, truth_rpm: &dyn Fn(f64) -> f64, a: f64, b: f64) -> f64 {
        (0..=100)
            .map(|i| {
                let t = a + (b - a) * i as f64 / 100.0;
                (r.angle.speed_rpm_at(t) / truth_rpm(t) - 1.0).abs()
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn tracks_a_2_to_1_run_up_within_1_percent() {
        // 900 -> 1800 rpm over 2 s at 12 kHz.
        let fs = 12_000.0;
        let turns = |t: f64| 15.0 * t + 3.75 * t * t;
        let x = run_up_record(&turns, fs, 24_000);
        let o = TrackOptions {
            min_rpm: 600.0,
            max_rpm: 3000.0,
            ..TrackOptions::default()
        };
        let r = SpectrumAnalyzer::new().track_speed(&x, fs, &o).unwrap();
        let e = worst_error(&r, &|t| 900.0 + 450.0 * t, 2.0);
        eprintln!(
            "tacholess 2:1 run-up: worst relative speed error {e:.2e}, stated 1σ {} rpm",
            r.uncertainty_rpm
        );
        assert!(e < 0.01, "worst relative error {e}");
        assert!(
            r.uncertainty_rpm > 0.0 && r.uncertainty_rpm < 20.0,
            "{}",
            r.uncertainty_rpm
        );
        assert!((r.speed_min_rpm - 900.0).abs() < 18.0 && (r.speed_max_rpm - 1800.0).abs() < 36.0);
    }

    #[test]
    fn tracks_a_sinusoidal_fluctuation_within_1_percent() {
        // 1500 rpm ± 10 % at 0.5 Hz over 4 s: θ = 25 t − (2.5/(2π·0.5)) (cos(π t) − 1). (A
        // fluctuation much faster than the averaging, 4 periods of the lowest shaft rate, is
        // smoothed: at 2 Hz the error reaches 5 %.)
        let fs = 12_000.0;
        let turns = |t: f64| 25.0 * t - 2.5 / (TAU * 0.5) * ((TAU * 0.5 * t).cos() - 1.0);
        // Noise of rms 0.29 (the run-up test's half): the 1× line 2 dB above the broadband noise.
        let x = run_up_record_noise(&turns, fs, 48_000, 0.5);
        let o = TrackOptions {
            min_rpm: 600.0,
            max_rpm: 3000.0,
            local_refinement: true,
            harmonics: 3,
            max_change_per_s: 2.0,
            ..TrackOptions::default()
        };
        let r = SpectrumAnalyzer::new().track_speed(&x, fs, &o).unwrap();
        let truth = |t: f64| 1500.0 * (1.0 + 0.1 * (TAU * 0.5 * t).sin());
        // Inside: the averaging window (4 periods of 22.5 Hz = 0.18 s) fits; at the ends the
        // angle is a parabola's extrapolation over half a window.
        let e = worst_error_in(&r, &truth, 0.09, 3.91);
        assert!(e < 0.01, "worst relative error {e}");
        let e_all = worst_error(&r, &truth, 4.0);
        eprintln!(
            "tacholess ±10 %: worst relative speed error {e:.2e} inside, {e_all:.2e} overall"
        );
        assert!(e_all < 0.03, "worst relative error at the ends {e_all}");
    }

    #[test]
    fn objective_recurrence_is_the_direct_sum() {
        // A quadratic speed over 3.3 s at 97 Hz (not a whole number of blocks), harmonics 1–3.
        let fs = 97.0;
        let p = PolySpeed {
            c: [21.0, 6.5, -1.25],
            duration_s: 3.3,
        };
        let mut seed = 11u64;
        let y: Vec<f64> = (0..320).map(|_| noise(&mut seed)).collect();
        let o = TrackOptions {
            order: 1.5,
            harmonics: 3,
            ..TrackOptions::default()
        };
        let direct: f64 = (1..=3)
            .map(|h| {
                let z: Complex64 = y
                    .iter()
                    .enumerate()
                    .map(|(j, &v)| {
                        let ph = -TAU * f64::from(h) * 1.5 * p.turns(j as f64 / fs);
                        Complex64::new(ph.cos(), ph.sin()) * v
                    })
                    .sum();
                z.norm_sqr()
            })
            .sum();
        let fast = p.objective(&y, fs, &o);
        // Both round the phase of some 1000 turns: agreement to 1e-9.
        assert!((fast / direct - 1.0).abs() < 1e-9, "{fast} {direct}");
    }

    #[test]
    fn refuses_options_out_of_range() {
        let x = vec![0.0; 1000];
        let mut a = SpectrumAnalyzer::new();
        let o = TrackOptions {
            max_rpm: 50.0,
            ..TrackOptions::default()
        };
        assert!(matches!(
            a.track_speed(&x, 1000.0, &o),
            Err(SignalError::InvalidParameter {
                field: "max_rpm",
                ..
            })
        ));
    }
}
