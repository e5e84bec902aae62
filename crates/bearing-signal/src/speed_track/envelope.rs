//! Speed from the envelope's impulse trains: [`SpectrumAnalyzer::track_speed_with_envelope`].
//!
//! A machine's impacts (a spall struck by every rolling element) repeat at fixed **orders** of
//! the shaft: through a run-up their train is a chirp in the (squared) envelope, at h·O·f_r(t)
//! for its fundamental order O and harmonics h. Where the shaft line is buried in the noise (the
//! fault's own broadband noise at 0 dB), the train can stand well above the envelope's noise,
//! and its lines are O·h times finer in speed than the shaft line's. This module knows nothing
//! of bearings: the caller gives the envelope and the orders (`bearing_diagnosis` the fault
//! orders of its bearing).
//!
//! 1. **Decimation.** The envelope, its mean removed, is low-passed just above the highest line
//!    searched (harmonic H of the largest order at `max_rpm`) and resampled (as the record is in
//!    [`SpectrumAnalyzer::track_speed`]); a least-squares quadratic is removed (the envelope's
//!    level follows the speed, a trend whose leakage would raise the lowest orders' floor).
//! 2. **Search.** For every family O and every linear speed f_r = c₀ + c₁ u (u = 2t/T − 1) of
//!    the chirp search's grid (slopes 1/(O T) apart, mean speeds a quarter of a main lobe
//!    apart, both within the options' range and `max_change_per_s`), the statistic is
//!    S = Σ_{h=1..H} |Z_h|² / σ_h², Z_h the record dechirped at harmonic h's rate h·O·c₁ and
//!    read at h·O·c₀ (one FFT per slope and harmonic), σ_h² the median of |Z_h|² over the
//!    harmonic's searched bins divided by ln 2 (the median of an exponential). In Gaussian noise
//!    every |Z_h|²/σ_h² is exponential of mean 1 and S is Gamma(H, 1):
//!    P(S > s) = Q_H(s) = e^{−s} Σ_{k<H} s^k / k!.
//! 3. **Test.** The largest S over the M cells searched (every grid point of every family) is
//!    chosen; its false-alarm probability is the union bound M · Q_H(S), valid whatever the
//!    cells' correlation. Only when it is at most `false_alarm` does the family set the speed:
//!    a speed chosen to maximise a family's energy makes a later test of that family at that
//!    speed biased toward "present", and the bound is the honest probability that noise alone
//!    would have produced it. Otherwise the speed is the shaft line's
//!    ([`SpectrumAnalyzer::track_speed`]), independent of the envelope.
//! 4. **Refinement.** From the best cell, the coordinate scans of the whole-record fit maximise
//!    Σ_h |Σ_j e_j e^{−j2π h O θ(t_j)}|² over quadratic speeds.
//!
//! **Uncertainty.** The Cramér–Rao bound of the family's fundamental over the record (module
//! docs of [`crate::speed_track`], at order O), and the orders' own uncertainty: a fault's
//! order is known only to within its slip (`order_tolerance`, relative), which scales the whole
//! speed; taken uniform in ± `order_tolerance`, its standard deviation is
//! `order_tolerance` / √3 of the speed. The two are added in quadrature.

use super::{
    check_options, dechirp_into, invalid, solve, summarise, PolySpeed, TrackOptions, TrackedSpeed,
    AVERAGING_PERIODS, MAX_CHIRP_SLOPES,
};
use crate::error::{check_sample_rate, check_signal, Result, SignalError};
use crate::spectrum::SpectrumAnalyzer;
use realfft::num_complex::Complex64;
use serde::Serialize;

/// Impulse trains of the envelope to track the speed by, for
/// [`SpectrumAnalyzer::track_speed_with_envelope`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnvelopeOrders<'a> {
    /// The (squared) envelope of the record, same rate and first sample (e.g. of its
    /// resonance band).
    pub envelope: &'a [f64],
    /// Fundamental orders of the families (× shaft speed; each in (0, 1000]); family `i`'s lines
    /// are h · `orders[i]`, h = 1..=`harmonics`.
    pub orders: &'a [f64],
    /// Harmonics per family (1..=8).
    pub harmonics: u32,
    /// Largest false-alarm probability, after the union bound over every cell searched, at
    /// which a family sets the speed (in (0, 1)).
    pub false_alarm: f64,
    /// Relative uncertainty of the orders themselves (a fault's slip; in [0, 0.2)).
    pub order_tolerance: f64,
}

/// What the envelope's family search found.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EnvelopeLock {
    /// Index in [`EnvelopeOrders::orders`] of the family of largest statistic.
    pub family: usize,
    /// Its fundamental order.
    pub order: f64,
    /// Its statistic S at the best cell (module docs).
    pub statistic: f64,
    /// Cells searched, every family's.
    pub cells: f64,
    /// log₁₀ of the union bound M · Q_H(S) (capped at 0).
    pub false_alarm_log10: f64,
    /// Whether the family set the speed (false: the shaft line's speed was kept).
    pub accepted: bool,
}

fn check_envelope(e: &EnvelopeOrders<'_>, n: usize, fs_hz: f64, o: &TrackOptions) -> Result<()> {
    check_signal("envelope", e.envelope, 64)?;
    if e.envelope.len() != n {
        return Err(invalid(
            "envelope",
            e.envelope.len() as f64,
            "must have as many samples as the record",
        ));
    }
    if e.orders.is_empty() || e.orders.len() > 16 {
        return Err(invalid(
            "orders",
            e.orders.len() as f64,
            "needs 1..=16 orders",
        ));
    }
    if let Some(&bad) = e
        .orders
        .iter()
        .find(|v| !(v.is_finite() && **v > 0.0 && **v <= 1000.0))
    {
        return Err(invalid("orders", bad, "each must lie in (0, 1000]"));
    }
    if !(1..=8).contains(&e.harmonics) {
        return Err(invalid(
            "harmonics",
            f64::from(e.harmonics),
            "must be in 1..=8",
        ));
    }
    if !(e.false_alarm > 0.0 && e.false_alarm < 1.0) {
        return Err(invalid("false_alarm", e.false_alarm, "must lie in (0, 1)"));
    }
    if !(e.order_tolerance >= 0.0 && e.order_tolerance < 0.2) {
        return Err(invalid(
            "order_tolerance",
            e.order_tolerance,
            "must lie in [0, 0.2)",
        ));
    }
    let top = top_hz(e, o);
    if top >= 0.5 * fs_hz {
        return Err(SignalError::AboveNyquist {
            field: "max_rpm",
            value_hz: top,
            nyquist_hz: 0.5 * fs_hz,
        });
    }
    Ok(())
}

/// The highest line searched: harmonic H of the largest order at `max_rpm`, Hz.
fn top_hz(e: &EnvelopeOrders<'_>, o: &TrackOptions) -> f64 {
    let o_max = e.orders.iter().fold(0.0f64, |a, &b| a.max(b));
    f64::from(e.harmonics) * o_max * o.max_rpm / 60.0
}

/// The best cell of the family search (module docs, steps 2–3).
#[derive(Debug, Clone, Copy)]
struct Found {
    c: [f64; 2],
    lock: EnvelopeLock,
}

impl SpectrumAnalyzer {
    /// The shaft speed from the record `x` and the impulse trains of its envelope (module
    /// docs): the speed of the family of largest statistic when its false-alarm probability,
    /// after the union bound over every cell searched, is at most `envelope.false_alarm`; the
    /// shaft line's ([`Self::track_speed`]) otherwise. [`TrackedSpeed::envelope`] says which.
    ///
    /// # Errors
    /// As [`Self::track_speed`] (when the shaft line's speed is kept), and
    /// [`SignalError`] naming `envelope` (another length than `x`, not finite), `orders`,
    /// `harmonics`, `false_alarm` or `order_tolerance` out of range.
    pub fn track_speed_with_envelope(
        &mut self,
        x: &[f64],
        fs_hz: f64,
        options: &TrackOptions,
        envelope: &EnvelopeOrders<'_>,
    ) -> Result<TrackedSpeed> {
        check_signal("signal", x, 64)?;
        check_sample_rate(fs_hz)?;
        check_options(options, fs_hz)?;
        check_envelope(envelope, x.len(), fs_hz, options)?;
        let (y, fs_e) = self.detrended_envelope(envelope.envelope, fs_hz, envelope, options)?;
        let duration = y.len() as f64 / fs_e;
        let found = family_search(&y, fs_e, options, envelope, duration);
        match found {
            Some(f) if f.lock.accepted => {
                let o = TrackOptions {
                    order: f.lock.order,
                    harmonics: envelope.harmonics,
                    ..*options
                };
                let poly = PolySpeed {
                    c: [f.c[0], f.c[1], 0.0],
                    duration_s: duration,
                }
                .refine(&y, fs_e, &o);
                let angle = poly.angle(duration)?;
                let (lo, _) = angle.rate_range_hz(0.0, duration);
                let crb = poly.uncertainty_rpm(&y, fs_e, &o, duration);
                let mean_rpm = 60.0 * angle.turns_at(duration) / duration;
                let sys = envelope.order_tolerance / 3f64.sqrt() * mean_rpm;
                let t = summarise(angle, duration, 0.0, o.order, AVERAGING_PERIODS / lo);
                Ok(TrackedSpeed {
                    uncertainty_rpm: crb.hypot(sys),
                    envelope: Some(f.lock),
                    ..t
                })
            }
            f => {
                let mut t = self.track_speed(x, fs_hz, options)?;
                t.envelope = f.map(|f| f.lock);
                Ok(t)
            }
        }
    }

    /// The envelope, mean removed, decimated above the highest line searched, its quadratic
    /// trend removed (module docs, step 1): samples and rate.
    fn detrended_envelope(
        &mut self,
        e: &[f64],
        fs_hz: f64,
        env: &EnvelopeOrders<'_>,
        o: &TrackOptions,
    ) -> Result<(Vec<f64>, f64)> {
        let mean = e.iter().sum::<f64>() / e.len() as f64;
        let centred: Vec<f64> = e.iter().map(|v| v - mean).collect();
        let (mut y, fs_e) = self.spectral_decimate(&centred, fs_hz, 1.2 * top_hz(env, o))?;
        detrend_quadratic(&mut y);
        Ok((y, fs_e))
    }
}

/// Removes the least-squares quadratic in the sample index from `y`.
fn detrend_quadratic(y: &mut [f64]) {
    let n = y.len();
    if n < 3 {
        return;
    }
    let u = |j: usize| 2.0 * j as f64 / (n - 1) as f64 - 1.0;
    let mut a = [[0.0; 3]; 3];
    let mut b = [0.0; 3];
    for (j, &v) in y.iter().enumerate() {
        let p = [1.0, u(j), u(j) * u(j)];
        for r in 0..3 {
            b[r] += p[r] * v;
            for c in 0..3 {
                a[r][c] += p[r] * p[c];
            }
        }
    }
    let c = solve(&mut a, &mut b, 3);
    if c.iter().all(|v| v.is_finite()) {
        for (j, v) in y.iter_mut().enumerate() {
            *v -= c[0] + u(j) * (c[1] + u(j) * c[2]);
        }
    }
}

/// ln Q_H(s) = ln P(Gamma(H, 1) > s) = −s + ln Σ_{k<H} s^k / k!.
fn ln_gamma_tail(h: u32, s: f64) -> f64 {
    let s = s.max(0.0);
    let mut term = 1.0;
    let mut sum = 1.0;
    for k in 1..h {
        term *= s / f64::from(k);
        sum += term;
    }
    -s + sum.ln()
}

/// The median of `v` (reordered).
fn median(v: &mut [f64]) -> f64 {
    let m = v.len() / 2;
    *v.select_nth_unstable_by(m, f64::total_cmp).1
}

/// The family search (module docs, steps 2–3): the best cell over every family, with its
/// statistic and union bound. `None` when the record or the range leaves nothing to scan.
fn family_search(
    y: &[f64],
    fs_e: f64,
    o: &TrackOptions,
    env: &EnvelopeOrders<'_>,
    duration: f64,
) -> Option<Found> {
    let (lo, hi) = (o.min_rpm / 60.0, o.max_rpm / 60.0);
    let reach = (0.5 * (hi - lo)).min(0.5 * o.max_change_per_s * duration * hi);
    let len = (4 * y.len()).next_power_of_two();
    if y.len() < 16 || len > 1 << 24 {
        return None;
    }
    let fft = rustfft::FftPlanner::<f64>::new().plan_fft_forward(len);
    let mut buf = vec![Complex64::new(0.0, 0.0); len];
    let mut scratch = vec![Complex64::new(0.0, 0.0); fft.get_inplace_scratch_len()];
    let bin = fs_e / len as f64;
    let hs = env.harmonics as usize;
    let mut best = (f64::NEG_INFINITY, 0usize, 0.0, 0.0);
    let mut cells = 0.0;
    let mut acc = Vec::new();
    let mut seg = Vec::new();
    for (fam, &order) in env.orders.iter().enumerate() {
        let step = (1.0 / (order * duration)).max(2.0 * reach / MAX_CHIRP_SLOPES as f64);
        let n = (reach / step).floor() as i64;
        for i in -n..=n {
            let c1 = i as f64 * step;
            let k0 = (order * (lo + c1.abs()) / bin).ceil() as usize;
            let k1 = ((order * (hi - c1.abs()) / bin).floor() as usize).min(len / 2 / hs);
            if k1 < k0.max(1) {
                continue;
            }
            acc.clear();
            acc.resize(k1 - k0 + 1, 0.0);
            for h in 1..=hs {
                dechirp_into(y, fs_e, h as f64 * order * c1, duration, &mut buf);
                fft.process_with_scratch(&mut buf, &mut scratch);
                seg.clear();
                seg.extend(buf[h * k0..=h * k1].iter().map(|z| z.norm_sqr()));
                let sigma2 = median(&mut seg) / std::f64::consts::LN_2;
                if !(sigma2 > 0.0) {
                    continue;
                }
                for (a, k) in acc.iter_mut().zip(k0..=k1) {
                    *a += buf[h * k].norm_sqr() / sigma2;
                }
            }
            cells += acc.len() as f64;
            for (a, k) in acc.iter().zip(k0..) {
                if *a > best.0 {
                    best = (*a, fam, k as f64 * bin / order, c1);
                }
            }
        }
    }
    if !best.0.is_finite() {
        return None;
    }
    let ln_p = (cells.ln() + ln_gamma_tail(env.harmonics, best.0)).min(0.0);
    let false_alarm_log10 = ln_p / std::f64::consts::LN_10;
    Some(Found {
        c: [best.2, best.3],
        lock: EnvelopeLock {
            family: best.1,
            order: env.orders[best.1],
            statistic: best.0,
            cells,
            false_alarm_log10,
            accepted: ln_p <= env.false_alarm.ln(),
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::envelope::Band;
    use std::f64::consts::TAU;

    fn noise(seed: &mut u64) -> f64 {
        // Sum of 4 uniforms: roughly Gaussian, variance 1/3.
        (0..4).map(|_| bearing_testkit::lcg_uniform(seed)).sum()
    }

    /// 900 -> 1800 rpm over 2 s at 12 kHz: θ = 15 t + 3.75 t² turns; a 1× line of amplitude
    /// `shaft`, impacts at order 3.58 of amplitude `impacts` ringing at 3 kHz, unit noise.
    fn record(shaft: f64, impacts: f64, seed: u64) -> (Vec<f64>, f64) {
        let fs = 12_000.0;
        let mut s = seed;
        let x = (0..24_000)
            .map(|i| {
                let t = i as f64 / fs;
                let th = 15.0 * t + 3.75 * t * t;
                // Time since the last impact, from the phase of the train and the rate.
                let dt = (3.58 * th).fract() / (3.58 * (15.0 + 7.5 * t));
                shaft * (TAU * th).cos()
                    + impacts * (-dt * 800.0).exp() * (TAU * 3000.0 * dt).sin()
                    + noise(&mut s)
            })
            .collect();
        (x, fs)
    }

    fn squared_envelope(x: &[f64], fs: f64) -> Vec<f64> {
        let band = Band::new(2000.0, 4000.0).unwrap();
        let e = SpectrumAnalyzer::new()
            .envelope(x, fs, Some(&band))
            .unwrap();
        e.iter().map(|v| v * v).collect()
    }

    fn options() -> TrackOptions {
        TrackOptions {
            min_rpm: 600.0,
            max_rpm: 2400.0,
            ..TrackOptions::default()
        }
    }

    fn worst_error(t: &TrackedSpeed) -> f64 {
        (0..=100)
            .map(|i| {
                let t_s = 2.0 * f64::from(i) / 100.0;
                (t.angle.speed_rpm_at(t_s) / (900.0 + 450.0 * t_s) - 1.0).abs()
            })
            .fold(0.0, f64::max)
    }

    const ORDERS: [f64; 2] = [3.58, 5.42];

    fn orders(e: &[f64]) -> EnvelopeOrders<'_> {
        EnvelopeOrders {
            envelope: e,
            orders: &ORDERS,
            harmonics: 3,
            false_alarm: 1e-4,
            order_tolerance: 0.0,
        }
    }

    #[test]
    fn tracks_a_run_up_by_its_impulse_train_when_the_shaft_line_is_below_the_noise() {
        // The 1× line of amplitude 0.01 against noise of variance 1/3: over the whole record its
        // coherent power is 0.01² · 24 000 / (4/3) ≈ 1.8 times a bin's noise, far below what a
        // search over ~1e4 hypotheses needs; the impacts hold their band.
        let (x, fs) = record(0.01, 1.0, 7);
        let e = squared_envelope(&x, fs);
        let mut a = SpectrumAnalyzer::new();
        let shaft_only = a.track_speed(&x, fs, &options()).unwrap();
        let t = a
            .track_speed_with_envelope(&x, fs, &options(), &orders(&e))
            .unwrap();
        let lock = t.envelope.unwrap();
        let err = worst_error(&t);
        eprintln!(
            "envelope: {lock:?}, worst error {err:.2e} (shaft line alone {:.2e}), 1σ {} rpm",
            worst_error(&shaft_only),
            t.uncertainty_rpm
        );
        assert!(lock.accepted && lock.family == 0, "{lock:?}");
        assert!(lock.false_alarm_log10 < -4.0, "{lock:?}");
        assert!(err < 0.01, "worst relative error {err}");
        assert!(t.uncertainty_rpm > 0.0 && t.uncertainty_rpm < 5.0);
    }

    #[test]
    fn noise_alone_never_sets_the_speed_and_its_bound_is_not_optimistic() {
        // No impacts, a strong shaft line: the family search finds nothing (its union bound
        // stays near 1: the largest of M cells in noise is about ln M), the shaft line's speed is
        // kept.
        for seed in 1..=4 {
            let (x, fs) = record(1.0, 0.0, seed);
            let e = squared_envelope(&x, fs);
            let t = SpectrumAnalyzer::new()
                .track_speed_with_envelope(&x, fs, &options(), &orders(&e))
                .unwrap();
            let lock = t.envelope.unwrap();
            eprintln!("noise: {lock:?}");
            assert!(!lock.accepted, "{lock:?}");
            assert!(lock.false_alarm_log10 > -1.5, "{lock:?}");
            assert!(worst_error(&t) < 0.01, "{}", worst_error(&t));
        }
    }

    #[test]
    fn refuses_an_envelope_of_another_length_and_orders_out_of_range() {
        let (x, fs) = record(1.0, 0.0, 1);
        let e = vec![0.0; 100];
        let mut a = SpectrumAnalyzer::new();
        let r = a.track_speed_with_envelope(&x, fs, &options(), &orders(&e));
        assert!(matches!(
            r,
            Err(SignalError::InvalidParameter {
                field: "envelope",
                ..
            })
        ));
        let e = vec![0.0; x.len()];
        let bad = EnvelopeOrders {
            orders: &[f64::NAN],
            ..orders(&e)
        };
        let r = a.track_speed_with_envelope(&x, fs, &options(), &bad);
        assert!(matches!(
            r,
            Err(SignalError::InvalidParameter {
                field: "orders",
                ..
            })
        ));
    }

    #[test]
    fn gamma_tail_is_exact() {
        // Q_1(s) = e^{-s}; Q_3(2) = e^{-2} (1 + 2 + 2) = 5 e^{-2}.
        assert!((ln_gamma_tail(1, 3.0) + 3.0).abs() < 1e-12);
        assert!((ln_gamma_tail(3, 2.0) - (5f64.ln() - 2.0)).abs() < 1e-12);
    }
}
