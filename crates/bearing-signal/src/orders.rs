//! Computed order tracking: the shaft angle of a record ([`ShaftAngle`]), the record resampled
//! at uniform shaft angle ([`SpectrumAnalyzer::order_resample`]), the **order spectrum** and the
//! **order envelope spectrum**.
//!
//! **The angle.** A [`ShaftAngle`] is the shaft's angle in turns, θ(t), as a piecewise cubic
//! Hermite function of record time through knots (tᵢ, θᵢ, ωᵢ), ωᵢ = dθ/dt in turns/s (Hz).
//! A speed table (tᵢ, rpmᵢ) with the speed linear between points integrates to a piecewise
//! quadratic angle, which the cubic Hermite through (tᵢ, ∫ω, ωᵢ) reproduces exactly
//! ([`ShaftAngle::from_speed_table`]); tachometer pulses give θ at the pulse times
//! ([`crate::tacho`]); a ridge of the time–frequency map gives it tacholess
//! ([`crate::speed_track`]). The derivatives are limited as Fritsch & Carlson (SIAM J. Numer.
//! Anal. 17 (1980) 238–246) prescribe, so θ is strictly increasing: the inverse t(θ) exists.
//!
//! **Resampling** (Fyfe & Munck, "Analysis of computed order tracking", MSSP 11 (1997)
//! 187–205): the times t_j of the angles θ(t₀) + j/S, S samples per revolution, are found by a
//! safeguarded Newton iteration per sample, and the record is interpolated there by Keys' cubic
//! convolution (a = −½; IEEE Trans. ASSP 29 (1981) 1153–1160), whose passband error is below
//! 1 % up to fs/10 and 0.1 % up to fs/20 (its error is O(h³)), the regime Fyfe & Munck found
//! sufficient with enough oversampling. **Bandwidth honesty**: the angle-domain Nyquist rate at
//! time t is S f_r(t)/2 Hz, lowest at the lowest speed f_min. Before resampling the record is
//! low-passed (ideal, in the DFT domain: no pass-band ripple, no phase) at
//! f_c = [`ANTI_ALIAS_FRACTION`] · S f_min when that lies below fs/2, and the result states the
//! highest order free of both aliasing and the filter at every speed of the record:
//! `max_order` = min(S/2, f_c / f_max).
//!
//! **Order envelope spectrum** (Borghesani, Ricci, Chatterton, Pennacchi, "A new procedure for
//! using envelope analysis for rolling element bearing diagnostics in variable operating
//! conditions", MSSP 38 (2013) 23–35): the (squared) envelope is computed in time in the
//! demodulation band, where the resonance the impacts excite stays fixed whatever the speed,
//! and only then resampled in angle, where the fault's rate is a fixed order.
//!
//! ```
//! use bearing_signal::{ShaftAngle, SpectrumAnalyzer, OrderOptions};
//! use std::f64::consts::TAU;
//! // A 2:1 run-up, 900 -> 1800 rpm over 4 s, and a tone at order 7 of the shaft.
//! let fs = 8_000.0;
//! let angle = ShaftAngle::from_speed_table(&[(0.0, 900.0), (4.0, 1800.0)])?;
//! let x: Vec<f64> = (0..32_000).map(|i| (TAU * 7.0 * angle.turns_at(i as f64 / fs)).cos()).collect();
//! let mut a = SpectrumAnalyzer::new();
//! let s = a.order_spectrum(&x, fs, &angle, &OrderOptions::default())?;
//! let (order, amplitude) = s.spectrum.peak_in(1.0, 30.0).unwrap();
//! assert!((order - 7.0).abs() < 0.02 && (amplitude - 1.0).abs() < 0.02);
//! # Ok::<(), bearing_signal::SignalError>(())
//! ```

use crate::envelope::Band;
use crate::error::{check_positive, check_sample_rate, check_signal, Result, SignalError};
use crate::spectrum::{AmplitudeSpectrum, SpectrumAnalyzer, SpectrumOptions};
use crate::window::Window;
use realfft::num_complex::Complex64;
use serde::{Deserialize, Serialize};

/// Largest number of knots of a [`ShaftAngle`] (a tachometer of 60 pulses/rev on a shaft at
/// 3000 rpm for an hour).
pub const MAX_ANGLE_KNOTS: usize = 20_000_000;

/// Largest number of samples a resampled record may have (2²⁸: 2 GiB of f64).
pub const MAX_ORDER_SAMPLES: usize = 1 << 28;

/// The anti-alias filter's corner as a fraction of the angular sample rate at the lowest speed:
/// f_c = 0.4 S f_min, below the angular Nyquist rate 0.5 S f_min with a guard of 20 %.
pub const ANTI_ALIAS_FRACTION: f64 = 0.4;

/// Shaft angle θ(t) in turns: a monotone piecewise cubic Hermite function (module docs).
/// Beyond the knots the angle continues at the first or last knot's rate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShaftAngle {
    time_s: Vec<f64>,
    turns: Vec<f64>,
    rate_hz: Vec<f64>,
}

fn not_increasing(field: &'static str, index: usize, value: f64) -> SignalError {
    SignalError::InvalidParameter {
        field,
        value,
        reason: if index == 0 {
            "must be finite"
        } else {
            "must increase strictly from one point to the next"
        },
    }
}

impl ShaftAngle {
    /// The angle through knots `(time_s, turns, rate_hz)`: times strictly increasing, turns
    /// strictly increasing, rates > 0 (turns/s). The rates are limited (Fritsch–Carlson) so that
    /// the angle is monotone; a rate that needs no limiting is kept bit for bit.
    ///
    /// # Errors
    /// [`SignalError::TooShort`] for fewer than 2 knots or lists of unequal length,
    /// [`SignalError::InvalidParameter`] for more than [`MAX_ANGLE_KNOTS`], a time or angle not
    /// increasing, a rate not finite and > 0.
    pub fn from_knots(time_s: Vec<f64>, turns: Vec<f64>, mut rate_hz: Vec<f64>) -> Result<Self> {
        let n = time_s.len();
        if n < 2 || turns.len() != n || rate_hz.len() != n {
            return Err(SignalError::TooShort {
                field: "knots",
                len: n.min(turns.len()).min(rate_hz.len()),
                min: 2,
            });
        }
        if n > MAX_ANGLE_KNOTS {
            return Err(SignalError::InvalidParameter {
                field: "knots",
                value: n as f64,
                reason: "more than 2e7 knots",
            });
        }
        for i in 0..n {
            if !time_s[i].is_finite() || (i > 0 && time_s[i] <= time_s[i - 1]) {
                return Err(not_increasing("time_s", i, time_s[i]));
            }
            if !turns[i].is_finite() || (i > 0 && turns[i] <= turns[i - 1]) {
                return Err(not_increasing("turns", i, turns[i]));
            }
            check_positive("rate_hz", rate_hz[i])?;
        }
        // Fritsch–Carlson: with α = m_i/Δ, β = m_{i+1}/Δ (Δ the secant), α² + β² ≤ 9 keeps the
        // cubic monotone; scale both by 3/√(α²+β²) when not.
        for i in 0..n - 1 {
            let secant = (turns[i + 1] - turns[i]) / (time_s[i + 1] - time_s[i]);
            let (a, b) = (rate_hz[i] / secant, rate_hz[i + 1] / secant);
            let r2 = a * a + b * b;
            if r2 > 9.0 {
                let tau = 3.0 / r2.sqrt();
                rate_hz[i] = tau * a * secant;
                rate_hz[i + 1] = tau * b * secant;
            }
        }
        Ok(Self {
            time_s,
            turns,
            rate_hz,
        })
    }

    /// The angle of a speed table: `(time_s, speed_rpm)` points, times strictly increasing,
    /// speeds > 0, linear between points and constant outside; θ = 0 at the first point. The
    /// angle is exact (the integral of a linear speed is the quadratic the Hermite cubic
    /// reproduces). A single point is a constant speed.
    ///
    /// # Errors
    /// As [`Self::from_knots`], naming `speed_table`.
    pub fn from_speed_table(points: &[(f64, f64)]) -> Result<Self> {
        if points.is_empty() {
            return Err(SignalError::TooShort {
                field: "speed_table",
                len: 0,
                min: 1,
            });
        }
        if points.len() > MAX_ANGLE_KNOTS {
            return Err(SignalError::InvalidParameter {
                field: "speed_table",
                value: points.len() as f64,
                reason: "more than 2e7 points",
            });
        }
        let mut pts = points.to_vec();
        if pts.len() == 1 {
            pts.push((pts[0].0 + 1.0, pts[0].1));
        }
        let mut t = Vec::with_capacity(pts.len());
        let mut th = Vec::with_capacity(pts.len());
        let mut w = Vec::with_capacity(pts.len());
        for (i, &(ti, rpm)) in pts.iter().enumerate() {
            if !ti.is_finite() || (i > 0 && ti <= pts[i - 1].0) {
                return Err(not_increasing("speed_table.time_s", i, ti));
            }
            check_positive("speed_table.speed_rpm", rpm)?;
            let hz = rpm / 60.0;
            let turns = match (th.last(), w.last(), t.last()) {
                (Some(&p), Some(&wp), Some(&tp)) => p + 0.5 * (wp + hz) * (ti - tp),
                _ => 0.0,
            };
            t.push(ti);
            th.push(turns);
            w.push(hz);
        }
        Self::from_knots(t, th, w)
    }

    /// A constant speed `speed_rpm` (> 0), θ = 0 at t = 0.
    ///
    /// # Errors
    /// As [`Self::from_speed_table`].
    pub fn constant(speed_rpm: f64) -> Result<Self> {
        Self::from_speed_table(&[(0.0, speed_rpm)])
    }

    /// Knot times, s.
    pub fn knot_times_s(&self) -> &[f64] {
        &self.time_s
    }

    /// The interval index k with t_k ≤ t < t_{k+1}, clamped to the knot range.
    fn interval(&self, t_s: f64) -> usize {
        let n = self.time_s.len();
        self.time_s.partition_point(|&v| v <= t_s).clamp(1, n - 1) - 1
    }

    /// θ and dθ/dt on interval k at time t (inside or, at the ends, extrapolated linearly).
    fn eval(&self, k: usize, t_s: f64) -> (f64, f64) {
        let last = self.time_s.len() - 1;
        if t_s < self.time_s[0] {
            let w = self.rate_hz[0];
            return (self.turns[0] + w * (t_s - self.time_s[0]), w);
        }
        if t_s > self.time_s[last] {
            let w = self.rate_hz[last];
            return (self.turns[last] + w * (t_s - self.time_s[last]), w);
        }
        let (t0, t1) = (self.time_s[k], self.time_s[k + 1]);
        let h = t1 - t0;
        let s = (t_s - t0) / h;
        let (p0, p1) = (self.turns[k], self.turns[k + 1]);
        let (m0, m1) = (self.rate_hz[k] * h, self.rate_hz[k + 1] * h);
        let s2 = s * s;
        let s3 = s2 * s;
        let value = (2.0 * s3 - 3.0 * s2 + 1.0) * p0
            + (s3 - 2.0 * s2 + s) * m0
            + (-2.0 * s3 + 3.0 * s2) * p1
            + (s3 - s2) * m1;
        let d = (6.0 * s2 - 6.0 * s) * p0
            + (3.0 * s2 - 4.0 * s + 1.0) * m0
            + (-6.0 * s2 + 6.0 * s) * p1
            + (3.0 * s2 - 2.0 * s) * m1;
        (value, d / h)
    }

    /// The angle at `t_s`, turns.
    pub fn turns_at(&self, t_s: f64) -> f64 {
        self.eval(self.interval(t_s), t_s).0
    }

    /// The shaft rate at `t_s`, Hz (turns/s).
    pub fn rate_hz_at(&self, t_s: f64) -> f64 {
        self.eval(self.interval(t_s), t_s).1
    }

    /// The speed at `t_s`, rpm.
    pub fn speed_rpm_at(&self, t_s: f64) -> f64 {
        60.0 * self.rate_hz_at(t_s)
    }

    /// The smallest and largest rate over `[t0_s, t1_s]`, Hz: the rate is quadratic on each
    /// interval, so its extremes lie at the ends, the knots, or one stationary point per interval.
    pub fn rate_range_hz(&self, t0_s: f64, t1_s: f64) -> (f64, f64) {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let mut take = |t: f64| {
            let w = self.rate_hz_at(t);
            lo = lo.min(w);
            hi = hi.max(w);
        };
        take(t0_s);
        take(t1_s);
        for k in 0..self.time_s.len() - 1 {
            let (a, b) = (self.time_s[k], self.time_s[k + 1]);
            if b < t0_s || a > t1_s {
                continue;
            }
            for t in [a, b, self.stationary_point(k)] {
                if (t0_s..=t1_s).contains(&t) {
                    take(t);
                }
            }
        }
        (lo, hi)
    }

    /// The time where the rate of interval k is stationary (the vertex of the quadratic), or
    /// the interval's start when it has none inside.
    fn stationary_point(&self, k: usize) -> f64 {
        let (t0, t1) = (self.time_s[k], self.time_s[k + 1]);
        let h = t1 - t0;
        let (p0, p1) = (self.turns[k], self.turns[k + 1]);
        let (m0, m1) = (self.rate_hz[k] * h, self.rate_hz[k + 1] * h);
        // d²θ/ds² = (12s − 6)(p0 − p1) + (6s − 4) m0 + (6s − 2) m1 = 0.
        let a = 12.0 * (p0 - p1) + 6.0 * (m0 + m1);
        let b = -6.0 * (p0 - p1) - 4.0 * m0 - 2.0 * m1;
        if a == 0.0 {
            return t0;
        }
        let s = -b / a;
        if (0.0..=1.0).contains(&s) {
            t0 + s * h
        } else {
            t0
        }
    }

    /// The time at which the angle is `turns`, starting the search at interval `k` (returned
    /// updated: the searches of increasing angles march forward). Safeguarded Newton on the
    /// cubic: bisection whenever a Newton step leaves the bracket.
    #[cfg(test)]
    fn time_of(&self, turns: f64, k: &mut usize) -> f64 {
        self.time_of_near(turns, k, None).0
    }

    /// [`Self::time_of`] with a first guess (used when it lies inside the interval): the
    /// resampling passes the previous sample's time advanced at its rate, a guess within
    /// O(Δt²) of the root, so that Newton converges in one or two steps. Also returns the rate
    /// at the last Newton iterate (a guess's rate, not exact at the returned time).
    fn time_of_near(&self, turns: f64, k: &mut usize, guess: Option<f64>) -> (f64, f64) {
        let last = self.time_s.len() - 1;
        if turns <= self.turns[0] {
            let w = self.rate_hz[0];
            return (self.time_s[0] + (turns - self.turns[0]) / w, w);
        }
        if turns >= self.turns[last] {
            let w = self.rate_hz[last];
            return (self.time_s[last] + (turns - self.turns[last]) / w, w);
        }
        while *k + 1 < last && self.turns[*k + 1] < turns {
            *k += 1;
        }
        let (mut a, mut b) = (self.time_s[*k], self.time_s[*k + 1]);
        let (p0, p1) = (self.turns[*k], self.turns[*k + 1]);
        let mut t = match guess {
            Some(g) if g > a && g < b => g,
            _ => a + (turns - p0) / (p1 - p0) * (b - a),
        };
        let mut rate = self.rate_hz[*k];
        for _ in 0..60 {
            let (v, d) = self.eval(*k, t);
            rate = d;
            let f = v - turns;
            if f > 0.0 {
                b = t;
            } else {
                a = t;
            }
            let next = t - f / d;
            let next = if d > 0.0 && next > a && next < b {
                next
            } else {
                0.5 * (a + b)
            };
            if (next - t).abs() <= 1e-15 * t.abs().max(1e-300)
                || b - a <= 4.0 * f64::EPSILON * b.abs()
            {
                return (next, rate);
            }
            t = next;
        }
        (t, rate)
    }
}

/// Options of the order tracking functions.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OrderOptions {
    /// S, samples per revolution of the resampled record (≥ 4; default 256).
    pub samples_per_rev: usize,
    /// Low-pass the record at [`ANTI_ALIAS_FRACTION`] · S f_min before resampling when that lies
    /// below its Nyquist frequency (default true).
    pub anti_alias: bool,
}

impl Default for OrderOptions {
    fn default() -> Self {
        Self {
            samples_per_rev: 256,
            anti_alias: true,
        }
    }
}

/// A record resampled at uniform shaft angle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OrderRecord {
    /// The samples, one every 1/S revolution from `start_turns`.
    #[serde(skip)]
    pub samples: Vec<f64>,
    /// S, samples per revolution.
    pub samples_per_rev: usize,
    /// The shaft angle of the first sample, turns.
    pub start_turns: f64,
    /// Revolutions covered.
    pub revolutions: f64,
    /// Corner of the anti-alias low-pass applied, Hz (`None`: none was needed or asked for).
    pub lowpass_hz: Option<f64>,
    /// Highest order free of aliasing and of the low-pass at every speed of the record.
    pub max_order: f64,
    /// Lowest and highest speed over the record, rpm.
    pub speed_min_rpm: f64,
    /// Highest speed over the record, rpm.
    pub speed_max_rpm: f64,
}

/// An order spectrum: an [`AmplitudeSpectrum`] whose "Hz" axis is in orders (its sample rate is
/// S samples per revolution; shaft = order 1), and the resampling behind it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OrderSpectrum {
    /// The spectrum; frequencies read as orders.
    pub spectrum: AmplitudeSpectrum,
    /// How the record was resampled (its samples dropped).
    pub resampling: OrderRecord,
}

fn check_order_options(o: &OrderOptions) -> Result<()> {
    if !(4..=1 << 16).contains(&o.samples_per_rev) {
        return Err(SignalError::InvalidParameter {
            field: "samples_per_rev",
            value: o.samples_per_rev as f64,
            reason: "must be in 4..=65536",
        });
    }
    Ok(())
}

/// Keys' cubic convolution kernel (a = −½) weights for fractional offset `u` ∈ [0, 1) of the
/// samples at −1, 0, 1, 2.
#[inline]
fn keys_weights(u: f64) -> [f64; 4] {
    let u2 = u * u;
    let u3 = u2 * u;
    [
        -0.5 * u3 + u2 - 0.5 * u,
        1.5 * u3 - 2.5 * u2 + 1.0,
        -1.5 * u3 + 2.0 * u2 + 0.5 * u,
        0.5 * u3 - 0.5 * u2,
    ]
}

/// The record interpolated at fractional sample position `p` (0 ≤ p ≤ n − 1), the samples
/// beyond the ends taken equal to the end samples.
#[inline]
fn interpolate(x: &[f64], p: f64) -> f64 {
    let n = x.len();
    // p ≥ 0: truncation is the floor (without a call to libm's floor).
    let i = (p as usize).min(n - 1);
    let u = p - i as f64;
    let w = keys_weights(u);
    let at = |j: isize| x[(i as isize + j).clamp(0, n as isize - 1) as usize];
    w[0] * at(-1) + w[1] * at(0) + w[2] * at(1) + w[3] * at(2)
}

impl SpectrumAnalyzer {
    /// `x` (sampled at `fs_hz`, first sample at record time `t0_s`) resampled at S samples per
    /// revolution of `angle` into `out` (cleared first; its capacity is reused: the loop over
    /// the samples allocates nothing). See the module docs for the interpolation and the
    /// anti-alias filter.
    ///
    /// # Errors
    /// [`SignalError`] naming `signal` (fewer than 4 samples, not finite), `sample_rate_hz`,
    /// `samples_per_rev`, or `revolutions` (the record covers less than 4 samples' worth of
    /// angle, or the result would exceed [`MAX_ORDER_SAMPLES`]).
    pub fn order_resample_into(
        &mut self,
        x: &[f64],
        fs_hz: f64,
        t0_s: f64,
        angle: &ShaftAngle,
        options: &OrderOptions,
        out: &mut Vec<f64>,
    ) -> Result<OrderRecord> {
        check_signal("signal", x, 4)?;
        check_sample_rate(fs_hz)?;
        check_order_options(options)?;
        let t_end = t0_s + (x.len() - 1) as f64 / fs_hz;
        let (w_min, w_max) = angle.rate_range_hz(t0_s, t_end);
        let s = options.samples_per_rev as f64;
        let cutoff = ANTI_ALIAS_FRACTION * s * w_min;
        let lowpass_hz = (options.anti_alias && cutoff < 0.5 * fs_hz).then_some(cutoff);
        let start_turns = angle.turns_at(t0_s);
        let revolutions = angle.turns_at(t_end) - start_turns;
        let m = (revolutions * s).floor() + 1.0;
        if !(m >= 4.0 && m <= MAX_ORDER_SAMPLES as f64) {
            return Err(SignalError::InvalidParameter {
                field: "revolutions",
                value: revolutions,
                reason: "the record must cover at least 4 angular samples and at most 2^28",
            });
        }
        let filtered;
        let src: &[f64] = match lowpass_hz {
            Some(fc) => {
                filtered = self.ideal_lowpass(x, fs_hz, fc)?;
                &filtered
            }
            None => x,
        };
        resample_loop(src, fs_hz, t0_s, angle, start_turns, s, m as usize, out);
        let band_limit = lowpass_hz.map_or(f64::INFINITY, |fc| fc / w_max);
        Ok(OrderRecord {
            samples: Vec::new(),
            samples_per_rev: options.samples_per_rev,
            start_turns,
            revolutions,
            lowpass_hz,
            max_order: (0.5 * s).min(band_limit),
            speed_min_rpm: 60.0 * w_min,
            speed_max_rpm: 60.0 * w_max,
        })
    }

    /// [`Self::order_resample_into`] into a new buffer, returned in `samples`.
    ///
    /// # Errors
    /// As [`Self::order_resample_into`].
    pub fn order_resample(
        &mut self,
        x: &[f64],
        fs_hz: f64,
        angle: &ShaftAngle,
        options: &OrderOptions,
    ) -> Result<OrderRecord> {
        let mut out = Vec::new();
        let mut r = self.order_resample_into(x, fs_hz, 0.0, angle, options, &mut out)?;
        r.samples = out;
        Ok(r)
    }

    /// `x` low-passed at `cutoff_hz` by the ideal (brick-wall, zero-phase) filter of its DFT.
    fn ideal_lowpass(&mut self, x: &[f64], fs_hz: f64, cutoff_hz: f64) -> Result<Vec<f64>> {
        let n = x.len();
        let mut y = x.to_vec();
        self.forward_of(&mut y)?;
        let mut spec = std::mem::take(&mut self.spec_buf);
        let keep = (cutoff_hz / fs_hz * n as f64).floor() as usize;
        let inv_n = 1.0 / n as f64;
        for (k, c) in spec.iter_mut().enumerate() {
            *c = if k <= keep {
                *c * inv_n
            } else {
                Complex64::new(0.0, 0.0)
            };
        }
        let r = self.inverse_of(&mut spec, &mut y);
        self.spec_buf = spec;
        r.map(|()| y)
    }

    /// The order spectrum of `x` (first sample at t = 0 of `angle`): the record resampled at
    /// uniform angle, mean removed, Hann window, amplitude-scaled; its axis is in orders.
    ///
    /// # Errors
    /// As [`Self::order_resample_into`].
    pub fn order_spectrum(
        &mut self,
        x: &[f64],
        fs_hz: f64,
        angle: &ShaftAngle,
        options: &OrderOptions,
    ) -> Result<OrderSpectrum> {
        let mut r = self.order_resample(x, fs_hz, angle, options)?;
        let samples = std::mem::take(&mut r.samples);
        let spectrum = self.amplitude_spectrum_of(
            samples,
            options.samples_per_rev as f64,
            &SpectrumOptions {
                window: Window::Hann,
                n_fft: None,
                remove_mean: true,
            },
        )?;
        Ok(OrderSpectrum {
            spectrum,
            resampling: r,
        })
    }

    /// The order envelope spectrum (Borghesani et al. 2013): the envelope of `x` in `band`
    /// (squared when `squared`) computed in time, resampled at uniform angle, mean removed,
    /// Hann window, amplitude-scaled; its axis is in orders.
    ///
    /// # Errors
    /// As [`Self::order_resample_into`]; the band as [`SpectrumAnalyzer::envelope`].
    pub fn order_envelope_spectrum(
        &mut self,
        x: &[f64],
        fs_hz: f64,
        angle: &ShaftAngle,
        band: &Band,
        squared: bool,
        options: &OrderOptions,
    ) -> Result<OrderSpectrum> {
        let mut env = self.envelope(x, fs_hz, Some(band))?;
        if squared {
            for v in &mut env {
                *v *= *v;
            }
        }
        self.order_spectrum(&env, fs_hz, angle, options)
    }
}

/// The resampling loop: sample j at angle `start + j/s`, for j < m, into `out`.
#[allow(clippy::too_many_arguments)]
fn resample_loop(
    x: &[f64],
    fs_hz: f64,
    t0_s: f64,
    angle: &ShaftAngle,
    start_turns: f64,
    s: f64,
    m: usize,
    out: &mut Vec<f64>,
) {
    out.clear();
    out.reserve(m);
    let mut k = angle.interval(t0_s);
    let last = (x.len() - 1) as f64;
    let mut guess = None;
    for j in 0..m {
        let (t, rate) = angle.time_of_near(start_turns + j as f64 / s, &mut k, guess);
        let p = ((t - t0_s) * fs_hz).clamp(0.0, last);
        out.push(interpolate(x, p));
        // The next sample's time at this one's rate: 1/S turn later.
        guess = (rate > 0.0).then(|| t + 1.0 / (s * rate));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    #[test]
    fn speed_table_angle_is_the_exact_integral() {
        // 600 -> 1200 rpm over 2 s, constant after: θ(t) = 10 t + 2.5 t² turns on [0, 2].
        let a = ShaftAngle::from_speed_table(&[(0.0, 600.0), (2.0, 1200.0)]).unwrap();
        for &t in &[0.0, 0.3, 1.0, 1.7, 2.0] {
            let truth = 10.0 * t + 2.5 * t * t;
            assert!((a.turns_at(t) - truth).abs() < 1e-12, "t {t}");
            assert!((a.rate_hz_at(t) - (10.0 + 5.0 * t)).abs() < 1e-12);
        }
        // Beyond the table: 20 turns/s from θ(2) = 30.
        assert!((a.turns_at(3.0) - 50.0).abs() < 1e-12);
        let mut k = 0;
        let t = a.time_of(12.5, &mut k);
        // 2.5 t² + 10 t − 12.5 = 0 → t = 1.
        assert!((t - 1.0).abs() < 1e-12, "{t}");
        let (lo, hi) = a.rate_range_hz(0.5, 1.5);
        assert!((lo - 12.5).abs() < 1e-12 && (hi - 17.5).abs() < 1e-12);
    }

    #[test]
    fn refuses_bad_tables() {
        assert!(ShaftAngle::from_speed_table(&[]).is_err());
        assert!(ShaftAngle::from_speed_table(&[(0.0, 100.0), (0.0, 200.0)]).is_err());
        assert!(ShaftAngle::from_speed_table(&[(0.0, 100.0), (1.0, -5.0)]).is_err());
        assert!(ShaftAngle::from_speed_table(&[(f64::NAN, 100.0)]).is_err());
    }

    #[test]
    fn chirped_tone_gives_one_line_at_its_order() {
        // Run-up 600 -> 1800 rpm (3:1) over 3 s at fs 5 kHz; a tone at order 4.5 and its
        // constant-speed spectrum smeared over 45–135 Hz; in orders a single line of amplitude 1.
        let fs = 5_000.0;
        let a = ShaftAngle::from_speed_table(&[(0.0, 600.0), (3.0, 1800.0)]).unwrap();
        let x: Vec<f64> = (0..15_000)
            .map(|i| (TAU * 4.5 * a.turns_at(i as f64 / fs) + 0.3).cos())
            .collect();
        let mut an = SpectrumAnalyzer::new();
        let s = an
            .order_spectrum(&x, fs, &a, &OrderOptions::default())
            .unwrap();
        let (o, amp) = s.spectrum.peak_in(0.5, 50.0).unwrap();
        assert!(
            (o - 4.5).abs() < 0.5 * s.spectrum.axis.bin_width_hz() + 1e-9,
            "{o}"
        );
        // Hann scalloping at most 15 %; the line falls on a bin when 4.5 × revolutions is whole.
        assert!(amp > 0.84 && amp < 1.01, "{amp}");
        // Nothing else: every bin more than 3 bins off the line is below 1 % of it.
        let bin = s.spectrum.axis.bin_width_hz();
        for (k, &v) in s.spectrum.amplitude.iter().enumerate() {
            let f = k as f64 * bin;
            if (f - 4.5).abs() > 3.0 * bin && f < s.resampling.max_order {
                assert!(v < 0.01, "order {f}: {v}");
            }
        }
        // The same record at constant-speed analysis: no line reaches a third of it.
        let cs = an
            .amplitude_spectrum(&x, fs, &SpectrumOptions::default())
            .unwrap();
        assert!(cs.peak_in(1.0, 2000.0).unwrap().1 < 0.35);
        assert!((s.resampling.speed_min_rpm - 600.0).abs() < 1e-9);
        // The last sample is at (n − 1)/fs: 600 + 400 · 2.9998 rpm.
        assert!((s.resampling.speed_max_rpm - (600.0 + 400.0 * 14_999.0 / fs)).abs() < 1e-6);
        // The low-pass at 0.4 S f_min = 0.4 × 256 × 10 Hz = 1024 Hz (below fs/2); max order
        // 1024 Hz over the highest rate.
        assert_eq!(s.resampling.lowpass_hz, Some(1024.0));
        assert!(
            (s.resampling.max_order - 1024.0 / (10.0 + 20.0 / 3.0 * 14_999.0 / fs)).abs() < 1e-9
        );
    }

    #[test]
    fn anti_alias_filter_removes_what_would_fold() {
        // S = 16 at 600–1200 rpm: angular Nyquist 80 Hz at the lowest speed. A tone at 2 kHz
        // fixed in Hz would fold; the filter (0.4·16·10 = 64 Hz) removes it, and max_order is
        // 64 Hz over the highest rate (20 Hz at the last sample): 3.2.
        let fs = 10_000.0;
        let a = ShaftAngle::from_speed_table(&[(0.0, 600.0), (2.0, 1200.0)]).unwrap();
        let x: Vec<f64> = (0..20_000)
            .map(|i| {
                let t = i as f64 / fs;
                (TAU * 2.0 * a.turns_at(t)).cos() + (TAU * 2000.0 * t).cos()
            })
            .collect();
        let o = OrderOptions {
            samples_per_rev: 16,
            anti_alias: true,
        };
        let mut an = SpectrumAnalyzer::new();
        let s = an.order_spectrum(&x, fs, &a, &o).unwrap();
        assert_eq!(s.resampling.lowpass_hz, Some(64.0));
        let w_max = 10.0 + 5.0 * 19_999.0 / fs;
        assert!((s.resampling.max_order - 64.0 / w_max).abs() < 1e-9);
        let (f, amp) = s.spectrum.peak_in(0.5, 8.0).unwrap();
        assert!((f - 2.0).abs() < 0.1 && amp > 0.84, "{f} {amp}");
        let rest = s.spectrum.peak_in(2.5, 8.0).unwrap().1;
        assert!(rest < 0.02, "{rest}");
        // Without the filter the 2 kHz tone aliases into the order spectrum.
        let o2 = OrderOptions {
            anti_alias: false,
            ..o
        };
        let s2 = an.order_spectrum(&x, fs, &a, &o2).unwrap();
        assert!(s2.spectrum.peak_in(2.5, 8.0).unwrap().1 > 0.05);
    }

    #[test]
    fn keys_interpolation_is_exact_on_cubics_of_degree_two() {
        // Keys' kernel reproduces quadratics exactly.
        let x: Vec<f64> = (0..10)
            .map(|i| (i as f64).powi(2) - 3.0 * i as f64)
            .collect();
        let p = 4.37;
        assert!((interpolate(&x, p) - (p * p - 3.0 * p)).abs() < 1e-12);
    }
}
