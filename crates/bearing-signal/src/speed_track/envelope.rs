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
//!    Scanning every slope costs one FFT of the record per slope, harmonic and family, a work
//!    that grows as the square of the duration; a larger search is **coarse-to-fine**: a
//!    semi-coherent Hough sum over short segments finds each family's neighbourhood, the
//!    segments' spectra stitched coherently pick the best fine slope there, and only those
//!    slopes are scanned exactly (`family_search` module: the same cells and statistic, at most
//!    a weak train's loss of sensitivity, never a smaller stated probability).
//! 3. **Test.** The largest S found over the M cells of the grid (every grid point of every
//!    family) is chosen; its false-alarm probability is the union bound M · Q_H(S), valid whatever the
//!    cells' correlation. Only when it is at most `false_alarm` does the family set the speed:
//!    a speed chosen to maximise a family's energy makes a later test of that family at that
//!    speed biased toward "present", and the bound is the honest probability that noise alone
//!    would have produced it. Otherwise the speed is the shaft line's
//!    ([`SpectrumAnalyzer::track_speed`]), independent of the envelope.
//! 4. **Refinement.** From the best cell, the coordinate scans of the whole-record fit maximise
//!    Σ_h |Σ_j e_j e^{−j2π h O θ(t_j)}|² over quadratic speeds.
//! 5. **Which family.** Family O at speed f_r(t) and family O' at f_r(t) · O / O' hold exactly
//!    the same lines: the envelope cannot tell them apart. Of these equivalent speeds within the
//!    range, the shaft line decides: the one whose 1× (the tracked order) has the largest
//!    coherent power over its local floor, S (exponential of mean 1 in noise), kept only when
//!    K · e^{−S} ≤ `shaft_false_alarm` for the K candidates (the chance that noise alone makes
//!    one of them win is at most that). Otherwise the family is ambiguous and the shaft line's
//!    own speed is kept, as when no family stands out. The candidates are fixed by the envelope
//!    before the shaft line is read: K hypotheses, not a search.
//!
//! **Uncertainty.** The Cramér–Rao bound of the family's fundamental over the record (module
//! docs of [`crate::speed_track`], at order O), and the orders' own uncertainty: a fault's
//! order is known only to within its slip (`order_tolerance`, relative), which scales the whole
//! speed; taken uniform in ± `order_tolerance`, its standard deviation is
//! `order_tolerance` / √3 of the speed. The two are added in quadrature.

use super::family_search::{family_search, floor_allowance, median, NOISE_BLOCK};
use super::{
    check_options, dechirp_into, invalid, solve, summarise, PolySpeed, TrackOptions, TrackedSpeed,
    AVERAGING_PERIODS, GRID_STEP, MAX_CHIRP_SLOPES,
};
use crate::error::{check_sample_rate, check_signal, Result};
use crate::spectrum::SpectrumAnalyzer;
use realfft::num_complex::Complex64;
use serde::Serialize;

/// Impulse trains of the envelope to track the speed by, for
/// [`SpectrumAnalyzer::track_speed_with_envelope`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnvelopeOrders<'a> {
    /// The (squared) envelope of the record (e.g. of its resonance band), from the same first
    /// sample, at the record's rate or lower: its samples span the record, at the rate
    /// f_s · `envelope.len()` / the record's length (e.g.
    /// [`SpectrumAnalyzer::band_squared_envelope`], at the band's own rate).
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
    /// Modulation order of each family's lines (its sidebands' spacing × shaft speed; 0 or
    /// missing: not modulated), for step 5.
    pub modulation: &'a [f64],
    /// Sidebands per side of each modulated family's lines (0..=10), for step 5.
    pub sidebands: u32,
    /// The single-line false-alarm probability of step 5 (in (0, 1)): the chosen family's
    /// evidence must exceed the next one's by 1 / this, and a shaft line that is significant
    /// at its own speed contradicts a family's speed where its line is weaker than this.
    pub shaft_false_alarm: f64,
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
    /// Cells searched, every family's (the fine grid's, whether every slope was scanned or
    /// only the neighbourhoods the coarse stage found).
    pub cells: f64,
    /// Segments of the search's coarse stage (0: every slope of the fine grid was scanned; see
    /// the module docs, step 2).
    pub coarse_segments: usize,
    /// log₁₀ of the union bound M · Q_H(S) (capped at 0).
    pub false_alarm_log10: f64,
    /// Whether the family set the speed (false: the shaft line's speed was kept).
    pub accepted: bool,
    /// Equivalent speeds within the range (every family's lattice scaling of the best cell,
    /// step 5).
    pub candidates: usize,
    /// log₁₀ of the evidence ratio of the chosen speed over the next candidate (step 5; `None`
    /// with one candidate).
    pub margin_log10: Option<f64>,
    /// The shaft line's S at the chosen speed (step 5).
    pub shaft_statistic: Option<f64>,
    /// Whether the shaft line, significant at its own speed, contradicted the family's (step 5).
    pub conflict: bool,
}

fn check_envelope(e: &EnvelopeOrders<'_>, n: usize, fs_hz: f64, o: &TrackOptions) -> Result<()> {
    check_signal("envelope", e.envelope, 64)?;
    if e.envelope.len() > n {
        return Err(invalid(
            "envelope",
            e.envelope.len() as f64,
            "must have at most as many samples as the record (it spans the record)",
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
    if e.sidebands > 10 {
        return Err(invalid(
            "sidebands",
            f64::from(e.sidebands),
            "must be in 0..=10",
        ));
    }
    if let Some(&bad) = e.modulation.iter().find(|v| !(v.is_finite() && **v >= 0.0)) {
        return Err(invalid("modulation", bad, "each must be finite and >= 0"));
    }
    if !(e.shaft_false_alarm > 0.0 && e.shaft_false_alarm < 1.0) {
        return Err(invalid(
            "shaft_false_alarm",
            e.shaft_false_alarm,
            "must lie in (0, 1)",
        ));
    }
    if !(e.order_tolerance >= 0.0 && e.order_tolerance < 0.2) {
        return Err(invalid(
            "order_tolerance",
            e.order_tolerance,
            "must lie in [0, 0.2)",
        ));
    }
    let fs_env = fs_hz * e.envelope.len() as f64 / n as f64;
    super::check_below_nyquist(top_hz(e, o), fs_env)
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
    /// [`SignalError`](crate::SignalError) naming `envelope` (longer than `x`, not finite), `orders`,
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
        let fs_env = fs_hz * envelope.envelope.len() as f64 / x.len() as f64;
        let (y, fs_e) = self.detrended_envelope(envelope.envelope, fs_env, envelope, options)?;
        let duration = y.len() as f64 / fs_e;
        let mut found = search_families(&y, fs_e, options, envelope);
        // The shaft band, for the shaft line's own speed and for the family choice (step 5).
        let (ys, fs_s) = self.shaft_band(x, fs_hz, options)?;
        let shaft = self.track_speed_in_shaft_band(&ys, fs_s, x.len(), fs_hz, options);
        if let Some(f) = found.as_mut().filter(|f| f.lock.accepted) {
            let o = TrackOptions {
                order: f.lock.order,
                harmonics: envelope.harmonics,
                ..*options
            };
            // Refined on the envelope low-passed above this family's top line (the others'
            // bands hold none of its lines; fewer samples for the scans).
            let top = 1.2 * f64::from(envelope.harmonics) * f.lock.order * options.max_rpm / 60.0;
            let (yf, fs_f) = self.spectral_decimate(&y, fs_e, top)?;
            let poly = PolySpeed {
                c: [f.c[0], f.c[1], 0.0],
                duration_s: duration,
            }
            .refine(&yf, fs_f, &o, REFINE_ROUNDS);
            let records = Records {
                y: &y,
                fs_e,
                ys: &ys,
                fs_s,
            };
            let mut lines = Lines::new();
            let choice = choose_family(
                &mut lines,
                &records,
                options,
                envelope,
                &poly,
                f.lock.family,
            );
            f.lock.candidates = choice.candidates;
            f.lock.margin_log10 = choice.margin_log10;
            f.lock.shaft_statistic = Some(choice.shaft_statistic);
            f.lock.conflict = shaft.as_ref().is_ok_and(|t| {
                let s_env = choice.shaft_statistic;
                shaft_contradicts(&mut lines, &ys, fs_s, options, envelope, t, s_env)
            });
            let decisive = choice
                .margin_log10
                .is_none_or(|m| m >= -envelope.shaft_false_alarm.log10());
            if decisive && !f.lock.conflict {
                f.lock.family = choice.family;
                f.lock.order = envelope.orders[choice.family];
                let o = TrackOptions {
                    order: f.lock.order,
                    ..o
                };
                return envelope_speed(&choice.poly, &y, fs_e, &o, envelope, f.lock);
            }
            f.lock.accepted = false;
        }
        let mut t = shaft?;
        t.envelope = found.map(|f| f.lock);
        Ok(t)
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

/// The speed of a family's fit `poly` (order `o.order`), with its uncertainty (module docs).
fn envelope_speed(
    poly: &PolySpeed,
    y: &[f64],
    fs_e: f64,
    o: &TrackOptions,
    env: &EnvelopeOrders<'_>,
    lock: EnvelopeLock,
) -> Result<TrackedSpeed> {
    let duration = poly.duration_s;
    let angle = poly.angle(duration)?;
    let (lo, _) = angle.rate_range_hz(0.0, duration);
    let crb = poly.uncertainty_rpm(y, fs_e, o, duration);
    let mean_rpm = 60.0 * angle.turns_at(duration) / duration;
    let sys = env.order_tolerance / 3f64.sqrt() * mean_rpm;
    let t = summarise(angle, duration, 0.0, o.order, AVERAGING_PERIODS / lo);
    Ok(TrackedSpeed {
        uncertainty_rpm: crb.hypot(sys),
        envelope: Some(lock),
        ..t
    })
}

/// Rounds of the coordinate scans that refine a family's speed from the search's best cell
/// (within half a fine step of the optimum): the last step is 1/160 of a main lobe, some
/// 0.005 % of the speed on a 2 s record, far below its Cramér–Rao bound at the statistics a
/// family needs to set the speed.
const REFINE_ROUNDS: usize = 3;

/// The decimated envelope and record.
struct Records<'a> {
    y: &'a [f64],
    fs_e: f64,
    ys: &'a [f64],
    fs_s: f64,
}

/// The outcome of [`choose_family`].
struct Choice {
    poly: PolySpeed,
    family: usize,
    candidates: usize,
    margin_log10: Option<f64>,
    shaft_statistic: f64,
}

/// Of the speeds at which some family's lattice holds the lines found (module docs, step 5),
/// the one of strongest joint evidence: the smallest ln Q_L(Σ S_q) + ln e^{−S_shaft} (the
/// envelope's lattice of L lines and the shaft line, independent in noise).
fn choose_family(
    lines: &mut Lines,
    r: &Records<'_>,
    o: &TrackOptions,
    env: &EnvelopeOrders<'_>,
    poly: &PolySpeed,
    family: usize,
) -> Choice {
    let (lo, hi) = (o.min_rpm / 60.0, o.max_rpm / 60.0);
    let of = env.orders[family];
    let mut scored: Vec<(f64, PolySpeed, usize, f64)> = Vec::new();
    for (g, &og) in env.orders.iter().enumerate() {
        let m = env.modulation.get(g).copied().unwrap_or(0.0);
        let n_sb = if m > 0.0 { i64::from(env.sidebands) } else { 0 };
        for n in -n_sb..=n_sb {
            let q = og + n as f64 * m;
            if q <= 0.0 {
                continue;
            }
            let mut c = poly.clone();
            c.c.iter_mut().for_each(|v| *v *= of / q);
            let (a, b) = (c.rate(0.0), c.rate(c.duration_s));
            if a.min(b) < lo || a.max(b) > hi {
                continue;
            }
            let shaft = lines.statistic(r.ys, r.fs_s, o.order, &c);
            let ln_p = lattice_ln_p(lines, r.y, r.fs_e, &c, og, m, env) - shaft;
            scored.push((ln_p, c, g, shaft));
        }
    }
    scored.sort_by(|a, b| a.0.total_cmp(&b.0));
    let k = scored.len();
    let margin_log10 = (k > 1).then(|| (scored[1].0 - scored[0].0) / std::f64::consts::LN_10);
    match scored.into_iter().next() {
        Some((_, poly, family, shaft)) => Choice {
            poly,
            family,
            candidates: k,
            margin_log10,
            shaft_statistic: shaft,
        },
        None => Choice {
            poly: poly.clone(),
            family,
            candidates: 1,
            margin_log10: None,
            shaft_statistic: lines.statistic(r.ys, r.fs_s, o.order, poly),
        },
    }
}

/// ln Q_L(Σ S_q) of family (order `og`, modulation `m`) along `poly`: its L lines
/// q = h·og + n·m (h = 1..=H, |n| ≤ sidebands when modulated, q > 0), each's S (as
/// [`Lines::statistic`]) on the envelope.
fn lattice_ln_p(
    lines_work: &mut Lines,
    y: &[f64],
    fs_e: f64,
    poly: &PolySpeed,
    og: f64,
    m: f64,
    env: &EnvelopeOrders<'_>,
) -> f64 {
    let n_sb = if m > 0.0 { i64::from(env.sidebands) } else { 0 };
    let mut sum = 0.0;
    let mut lines = 0u32;
    for h in 1..=env.harmonics {
        for n in -n_sb..=n_sb {
            let q = f64::from(h) * og + n as f64 * m;
            if q > 0.0 {
                sum += lines_work.statistic(y, fs_e, q, poly);
                lines += 1;
            }
        }
    }
    ln_gamma_tail(lines.max(1), sum)
}

/// Whether the shaft line contradicts the envelope's speed: significant at the shaft line's
/// own speed `t` after the union bound of its search (cells as in the chirp search) at
/// `false_alarm`, yet not even a single line's `shaft_false_alarm` at the envelope's speed
/// (statistic `s_env`).
fn shaft_contradicts(
    lines: &mut Lines,
    ys: &[f64],
    fs_s: f64,
    o: &TrackOptions,
    env: &EnvelopeOrders<'_>,
    t: &TrackedSpeed,
    s_env: f64,
) -> bool {
    let duration = ys.len() as f64 / fs_s;
    let at = |u: f64| t.angle.speed_rpm_at(0.5 * duration * (u + 1.0)) / 60.0;
    let (r0, rm, r1) = (at(-1.0), at(0.0), at(1.0));
    let poly = PolySpeed {
        c: [rm, 0.5 * (r1 - r0), 0.5 * (r0 + r1) - rm],
        duration_s: duration,
    };
    let s = lines.statistic(ys, fs_s, o.order, &poly);
    let cells = shaft_search_cells(o, duration, fs_s, ys.len(), rm);
    let significant = cells.ln() - s <= env.false_alarm.ln();
    significant && s_env < -env.shaft_false_alarm.ln()
}

/// Hypotheses of the shaft line's own search ([`SpectrumAnalyzer::track_speed`]) on `n`
/// samples at `fs`, mean speed `c0` Hz: the chirp search's grid cells and the ridge start's
/// grid (41 × 41, [`PolySpeed::grid`]), each times the curvature's resolution cells that the
/// refinement scans (± the span of [`PolySpeed::maximise`], in main lobes 1/(o T)).
fn shaft_search_cells(o: &TrackOptions, duration: f64, fs: f64, n: usize, c0: f64) -> f64 {
    let lobe = 1.0 / (duration * o.order);
    let span = (3.0 * GRID_STEP * c0).max(2.0 * lobe);
    let curvature_cells = (2.0 * span / lobe).ceil() + 1.0;
    (chirp_cells(o, duration, fs, n) + 41.0 * 41.0) * curvature_cells
}

/// Cells of the shaft line's chirp search ([`PolySpeed::chirp_search`]) on `n` samples at
/// `fs`.
fn chirp_cells(o: &TrackOptions, duration: f64, fs: f64, n: usize) -> f64 {
    let (lo, hi) = (o.min_rpm / 60.0, o.max_rpm / 60.0);
    let reach = (0.5 * (hi - lo)).min(0.5 * o.max_change_per_s * duration * hi);
    let step = (1.0 / (o.order * duration)).max(2.0 * reach / MAX_CHIRP_SLOPES as f64);
    let n_slopes = (reach / step).floor() as i64;
    let bin = fs / (4 * n).next_power_of_two() as f64 / o.order;
    (-n_slopes..=n_slopes)
        .map(|i| {
            let c1 = (i as f64 * step).abs();
            (((hi - c1) / bin).floor() - ((lo + c1) / bin).ceil() + 1.0).max(0.0)
        })
        .sum::<f64>()
        .max(1.0)
}

/// The work space of [`Lines::statistic`]: its FFT plans (one per record length) and buffers.
struct Lines {
    planner: rustfft::FftPlanner<f64>,
    buf: Vec<Complex64>,
    scratch: Vec<Complex64>,
    power: Vec<f64>,
}

impl Lines {
    fn new() -> Self {
        Self {
            planner: rustfft::FftPlanner::new(),
            buf: Vec::new(),
            scratch: Vec::new(),
            power: Vec::new(),
        }
    }

    /// S = J / σ² of order `q` along `poly` on `y`: J its coherent power over the record, σ²
    /// the median over ln 2 of the record's power, dechirped at `poly`'s slope, in the
    /// [`NOISE_BLOCK`] / 4 = 256 independent bins around the line (fewer in a short record;
    /// one FFT of the record padded to the next power of two), times the allowance for the
    /// median's own error ([`floor_allowance`]): exponential of mean at most 1 in noise. 0
    /// above the record's band.
    fn statistic(&mut self, y: &[f64], fs: f64, q: f64, poly: &PolySpeed) -> f64 {
        let len = y.len().next_power_of_two();
        let half = len / 2;
        let centre = (q * poly.c[0] / (fs / len as f64)).round() as usize;
        let per_bin = len as f64 / y.len() as f64;
        let block = (((NOISE_BLOCK / 4) as f64 * per_bin).round() as usize).min(half - 1);
        if centre >= half || block < 16 {
            return 0.0;
        }
        let fft = crate::plan_cache::complex_forward(&mut self.planner, len);
        self.buf.resize(len, Complex64::new(0.0, 0.0));
        self.scratch
            .resize(fft.get_inplace_scratch_len(), Complex64::new(0.0, 0.0));
        dechirp_into(y, fs, q * poly.c[1], poly.duration_s, &mut self.buf);
        fft.process_with_scratch(&mut self.buf, &mut self.scratch);
        let a = centre.saturating_sub(block / 2).clamp(1, half - block);
        self.power.clear();
        let powers = self.buf[a..a + block].iter().map(|z| z.norm_sqr());
        self.power.extend(powers);
        let independent = (block as f64 / per_bin).round() as usize;
        let floor = median(&mut self.power) / std::f64::consts::LN_2 * floor_allowance(independent);
        let o = TrackOptions {
            order: q,
            harmonics: 1,
            ..TrackOptions::default()
        };
        if floor > 0.0 {
            poly.objective(y, fs, &o) / floor
        } else {
            0.0
        }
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

/// The family search (module docs, steps 2–3; [`family_search`]): the best cell over every
/// family, with its statistic and union bound. `None` when the record or the range leaves
/// nothing to scan.
fn search_families(
    y: &[f64],
    fs_e: f64,
    o: &TrackOptions,
    env: &EnvelopeOrders<'_>,
) -> Option<Found> {
    let best = family_search(y, fs_e, o, env.orders, env.harmonics)?;
    let ln_p = (best.cells.ln() + ln_gamma_tail(env.harmonics, best.statistic)).min(0.0);
    Some(Found {
        c: best.c,
        lock: EnvelopeLock {
            family: best.family,
            order: env.orders[best.family],
            statistic: best.statistic,
            cells: best.cells,
            coarse_segments: best.segments,
            false_alarm_log10: ln_p / std::f64::consts::LN_10,
            accepted: ln_p <= env.false_alarm.ln(),
            candidates: 0,
            margin_log10: None,
            shaft_statistic: None,
            conflict: false,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::envelope::Band;
    use crate::error::SignalError;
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
            modulation: &[0.0, 1.0],
            sidebands: 2,
            shaft_false_alarm: 1e-3,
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
    fn refuses_an_envelope_longer_than_the_record_and_orders_out_of_range() {
        let (x, fs) = record(1.0, 0.0, 1);
        let e = vec![0.0; x.len() + 1];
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
