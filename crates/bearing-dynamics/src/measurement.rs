//! [`Measurement`]: the chain from the simulated source acceleration to what an accelerometer and
//! a DAQ record — a transmission path of structural modes, interference lines, white noise at a
//! stated SNR and the DAQ's sample rate — as a pure post-processing stage ([`measure`]).
//!
//! The chain, in this order:
//!
//! 1. **source channel** ẍ or ÿ ([`SensorAxis`]) at the simulator's `output_rate_hz`;
//! 2. **transmission**: `y = Σ_i gain_i · (H_i ∗ x)`, each H_i one [`Mode`] (the
//!    absolute-acceleration transmissibility of a base-excited SDOF resonator, Sawalhi & Randall,
//!    MSSP 22 (2008) 1924–1951; [`bearing_signal::SosFilter::sdof_transmissibility`]), filtered
//!    causally from rest at the source rate, the modes summed in list order. An empty list passes
//!    the source unchanged. Starting from rest, the first few time constants 1/(ζ ω_n) of the
//!    record (1.06 ms for the default mode) carry the filter's start-up transient: simulate that
//!    much longer and drop it, if it matters;
//! 3. **anti-alias decimation** to the DAQ rate `sample_rate_hz` by the integer factor
//!    `source rate / sample_rate_hz` with [`bearing_signal::decimate`] (zero-phase order-10
//!    Butterworth at 0.8 × the new Nyquist frequency, then every factor-th sample from the first,
//!    so output sample i lies at `t0_s + i / sample_rate_hz`);
//! 4. **+ interference** ([`Interference`]) evaluated at the output sample times: shaft orders and
//!    gear-mesh orders that follow the shaft angle given by the caller, mains lines at fixed
//!    frequencies;
//! 5. **+ noise** ([`Noise`]): white Gaussian noise at the stated SNR.
//!
//! The stage knows nothing of the speed model: the shaft angle is a closure `t ↦ φ(t)` in
//! revolutions, so the shaft and gear lines follow whatever speed profile produced it.
//!
//! ```
//! use bearing_dynamics::measurement::{measure, Measurement, Mode, Noise};
//!
//! // 0.1 s of a 3 kHz source at 1.2 MHz, one housing mode, recorded at 12 kHz with 20 dB SNR.
//! let fs = 1.2e6;
//! let x: Vec<f64> = (0..120_000)
//!     .map(|i| (std::f64::consts::TAU * 3000.0 * i as f64 / fs).sin())
//!     .collect();
//! let m = Measurement {
//!     transmission: vec![Mode::default()],
//!     noise: Some(Noise { snr_db: 20.0, seed: 1 }),
//!     sample_rate_hz: Some(12_000.0),
//!     ..Measurement::default()
//! };
//! let r = measure(&x, fs, 0.0, &|t| 10.0 * t, &m)?;
//! assert_eq!((r.signal.len(), r.sample_rate_hz), (1200, 12_000.0));
//! let snr = 20.0 * (r.signal_rms_m_s2 / r.noise_rms_m_s2).log10();
//! assert!((snr - 20.0).abs() < 1e-9);
//! # Ok::<(), bearing_dynamics::measurement::MeasurementError>(())
//! ```

use std::f64::consts::TAU;

use bearing_kinematics::random::standard_normal;
use bearing_signal::{decimate, SignalError, SosFilter, MAX_SAMPLE_RATE_HZ};
use serde::{Deserialize, Serialize};

use crate::simulate::Response;

/// Which acceleration of the outer race the accelerometer measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum SensorAxis {
    /// ẍ, vertical along gravity (the paper's "vertical acceleration"). Default.
    #[default]
    X,
    /// ÿ, horizontal.
    Y,
}

impl SensorAxis {
    /// The channel of this axis: `ax` for [`SensorAxis::X`], `ay` for [`SensorAxis::Y`].
    pub fn select<'a>(self, ax: &'a [f64], ay: &'a [f64]) -> &'a [f64] {
        match self {
            SensorAxis::X => ax,
            SensorAxis::Y => ay,
        }
    }
}

/// One structural mode of the transmission path: the absolute-acceleration transmissibility of a
/// base-excited single-degree-of-freedom resonator, `H(s) = (2ζω_n s + ω_n²)/(s² + 2ζω_n s +
/// ω_n²)` (Rao, "Mechanical Vibrations", base excitation; Sawalhi & Randall, MSSP 22 (2008)
/// 1924–1951), times `gain`. Unit gain at DC, peak `√(1 + 4ζ²)/(2ζ)` at f_n (10.05 for ζ = 0.05).
///
/// The default (3 kHz, ζ = 0.05) is a typical housing mode of a test rig: the dominant resonances
/// of the CWRU drive-end accelerometer lie around 2.5–4 kHz (W. A. Smith, R. B. Randall, "Rolling
/// element bearing diagnostics using the Case Western Reserve University data: A benchmark
/// study", MSSP 64–65 (2015) 100–131: the kurtogram bands of the drive-end records centre near
/// 3 kHz), and housing modes are damped by a few percent.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Mode {
    /// Natural frequency f_n, Hz (default 3000). Must be > 0 and below 0.45 × the source rate.
    pub natural_hz: f64,
    /// Damping ratio ζ, dimensionless (default 0.05). Must lie in (0, 1).
    pub damping_ratio: f64,
    /// Gain of this mode's path, dimensionless (default 1.0). Any finite value (negative: the
    /// mode is seen in antiphase).
    pub gain: f64,
}

impl Default for Mode {
    fn default() -> Self {
        Self {
            natural_hz: 3000.0,
            damping_ratio: 0.05,
            gain: 1.0,
        }
    }
}

/// A gear mesh: lines at the mesh orders `teeth × h`, h = 1..=harmonics, of the shaft.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GearMesh {
    /// Number of teeth of the gear on the shaft (required, ≥ 1).
    pub teeth: u32,
    /// Amplitude of every mesh harmonic, m/s² (required, finite, ≥ 0).
    pub amplitude_m_s2: f64,
    /// Number of mesh harmonics, 1..=[`MAX_LINES`] (default 3).
    #[serde(default = "default_gear_harmonics")]
    pub harmonics: u32,
}

fn default_gear_harmonics() -> u32 {
    3
}

/// Mains interference: lines at `h × frequency_hz`, h = 1, 2, …, at fixed frequencies.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Mains {
    /// Mains frequency, Hz (default 50; 60 in the Americas). Finite, > 0.
    pub frequency_hz: f64,
    /// Amplitudes of harmonics 1, 2, …, m/s² (default empty: no line). At most [`MAX_LINES`],
    /// each finite and ≥ 0.
    pub amplitudes_m_s2: Vec<f64>,
}

impl Default for Mains {
    fn default() -> Self {
        Self {
            frequency_hz: 50.0,
            amplitudes_m_s2: Vec::new(),
        }
    }
}

/// Deterministic interference lines added at the output sample times.
///
/// - shaft order k (1-based): `A_k cos(2π k φ(t) + 0.7 k)`;
/// - gear-mesh harmonic h: `A cos(2π teeth h φ(t) + 1.1 h)`;
/// - mains harmonic h: `A_h cos(2π h f_mains t + 0.3 h)`;
///
/// with φ(t) the shaft angle in revolutions given by the caller, t the absolute time of the
/// sample. The phases are fixed ([`SHAFT_PHASE_STEP_RAD`], [`GEAR_PHASE_STEP_RAD`],
/// [`MAINS_PHASE_STEP_RAD`]), not drawn from the noise seed, so a change of seed changes the noise
/// only. A line whose highest frequency over the record is at or above 0.45 × the output sample
/// rate is dropped whole: an anti-alias filter would have removed it (for the shaft-following
/// lines the highest frequency is the order times the largest shaft rate, estimated as the largest
/// increment of φ between consecutive output samples times the output rate).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Interference {
    /// Amplitudes A_k of shaft orders 1, 2, 3, …, m/s² (default empty). At most [`MAX_LINES`],
    /// each finite and ≥ 0.
    pub shaft_harmonics_m_s2: Vec<f64>,
    /// A gear mesh on the shaft (default none).
    pub gear_mesh: Option<GearMesh>,
    /// Mains interference (default none).
    pub mains: Option<Mains>,
}

/// White Gaussian noise at a stated signal-to-noise ratio.
///
/// **SNR definition**: `SNR_dB = 10 log10(P_s / P_n)`, P_s = mean square of the record before
/// noise (transmitted bearing signal plus interference) with its mean removed, P_n = variance of
/// the added noise sequence (about its own mean, divided by N). The noise is
/// `n_i = c · z_i`, `z_i = standard_normal(seed, NOISE_STREAM, i)`
/// ([`bearing_kinematics::random::standard_normal`], i = output sample index) and c is chosen so
/// that P_n = P_s · 10^(−snr_db/10) exactly: the stated SNR holds to round-off, and the same seed
/// gives the same bits on any thread.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Noise {
    /// Signal-to-noise ratio, dB (required; finite, within [`SNR_DB_RANGE`]).
    pub snr_db: f64,
    /// Seed of the noise (default 0).
    #[serde(default)]
    pub seed: u64,
}

/// The measurement chain from the source acceleration to the recorded signal (see the
/// [module](self) for the order of the stages). Every field has a default; the default chain
/// (no mode, no interference, no noise, the source rate) returns the source unchanged.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Measurement {
    /// Which acceleration is measured (default [`SensorAxis::X`], vertical ẍ).
    pub channel: SensorAxis,
    /// Structural modes of the transmission path, summed: `y = Σ_i gain_i H_i x` (default empty:
    /// the source passes unchanged). At most [`MAX_MODES`].
    pub transmission: Vec<Mode>,
    /// Interference lines (default none).
    pub interference: Interference,
    /// Additive white noise (default none).
    pub noise: Option<Noise>,
    /// DAQ sample rate, Hz, e.g. 12 000, 48 000, 51 200 (default none: the source rate). The
    /// source rate must be an integer multiple of it.
    pub sample_rate_hz: Option<f64>,
}

/// Counter stream of the measurement noise in [`bearing_kinematics::random`] ("NOISE").
pub const NOISE_STREAM: u64 = 0x4E_4F49_5345;
/// Phase step of the shaft orders: order k has phase `k × 0.7` rad.
pub const SHAFT_PHASE_STEP_RAD: f64 = 0.7;
/// Phase step of the gear-mesh harmonics: harmonic h has phase `h × 1.1` rad.
pub const GEAR_PHASE_STEP_RAD: f64 = 1.1;
/// Phase step of the mains harmonics: harmonic h has phase `h × 0.3` rad.
pub const MAINS_PHASE_STEP_RAD: f64 = 0.3;
/// Interference lines at or above this fraction of the output sample rate are dropped.
pub const MAX_LINE_FRACTION: f64 = 0.45;
/// Accepted range of [`Noise::snr_db`], dB.
pub const SNR_DB_RANGE: (f64, f64) = (-40.0, 120.0);
/// Largest number of lines in one interference list (shaft orders, mains harmonics, gear-mesh
/// harmonics): it bounds the work per sample.
pub const MAX_LINES: usize = 1000;
/// Largest decimation factor `source rate / sample_rate_hz` (10⁹: a DAQ rate a billion times
/// below the simulated rate is a unit error).
pub const MAX_DECIMATION_FACTOR: usize = 1_000_000_000;
/// Largest number of modes of a transmission path.
pub const MAX_MODES: usize = 100;

/// What [`measure`] returns.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MeasuredRecord {
    /// The recorded signal, m/s², sample i at `t0_s + i / sample_rate_hz`.
    pub signal: Vec<f64>,
    /// Its sample rate, Hz.
    pub sample_rate_hz: f64,
    /// RMS of the record before noise about its mean, √P_s, m/s².
    pub signal_rms_m_s2: f64,
    /// RMS of the added noise about its mean, √P_n, m/s² (0 without noise).
    pub noise_rms_m_s2: f64,
}

/// A measurement chain or its input is invalid, or signal processing failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeasurementError {
    /// A field or argument has an invalid value.
    #[error("invalid `{field}`: {message}")]
    Invalid {
        /// Path of the field, e.g. `measurement.transmission[0].damping_ratio`, or the argument
        /// (`source`, `source_rate_hz`, `t0_s`, `shaft_turns`).
        field: String,
        /// What is wrong (one line).
        message: String,
    },
    /// The signal-processing library refused its input.
    #[error("signal processing: {0}")]
    Signal(#[from] SignalError),
}

fn invalid(field: impl Into<String>, message: impl Into<String>) -> MeasurementError {
    MeasurementError::Invalid {
        field: field.into(),
        message: message.into(),
    }
}

fn check_finite(field: &str, v: f64) -> Result<(), MeasurementError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(invalid(field, format!("{v} is not finite")))
    }
}

/// Checks a list of amplitudes (at most [`MAX_LINES`], each finite and ≥ 0); the field path is
/// formatted only for an error.
fn check_amplitudes(field: &str, a: &[f64]) -> Result<(), MeasurementError> {
    if a.len() > MAX_LINES {
        return Err(invalid(
            field,
            format!("{} lines; at most {MAX_LINES} are accepted", a.len()),
        ));
    }
    match a.iter().position(|v| !(v.is_finite() && *v >= 0.0)) {
        Some(k) => Err(invalid(
            format!("{field}[{k}]"),
            format!("{} m/s² must be finite and ≥ 0", a[k]),
        )),
        None => Ok(()),
    }
}

impl Mode {
    /// Checks mode `index` of the transmission list (paths formatted only for an error).
    fn validate(&self, index: usize) -> Result<(), MeasurementError> {
        let path = |name: &str| format!("measurement.transmission[{index}].{name}");
        if !(self.natural_hz.is_finite() && self.natural_hz > 0.0) {
            return Err(invalid(
                path("natural_hz"),
                format!("{} Hz must be finite and > 0", self.natural_hz),
            ));
        }
        let z = self.damping_ratio;
        if !(z.is_finite() && z > 0.0 && z < 1.0) {
            return Err(invalid(
                path("damping_ratio"),
                format!("{z} must lie in (0, 1) (a resonant mode)"),
            ));
        }
        if !self.gain.is_finite() {
            return Err(invalid(
                path("gain"),
                format!("{} is not finite", self.gain),
            ));
        }
        Ok(())
    }
}

impl Interference {
    fn validate(&self) -> Result<(), MeasurementError> {
        const P: &str = "measurement.interference";
        check_amplitudes(
            "measurement.interference.shaft_harmonics_m_s2",
            &self.shaft_harmonics_m_s2,
        )?;
        if let Some(g) = &self.gear_mesh {
            if g.teeth == 0 {
                return Err(invalid(
                    format!("{P}.gear_mesh.teeth"),
                    "0 teeth; at least 1",
                ));
            }
            if g.harmonics == 0 || g.harmonics as usize > MAX_LINES {
                return Err(invalid(
                    format!("{P}.gear_mesh.harmonics"),
                    format!("{} must lie in 1..={MAX_LINES}", g.harmonics),
                ));
            }
            let a = g.amplitude_m_s2;
            if !(a.is_finite() && a >= 0.0) {
                return Err(invalid(
                    format!("{P}.gear_mesh.amplitude_m_s2"),
                    format!("{a} m/s² must be finite and ≥ 0"),
                ));
            }
        }
        if let Some(m) = &self.mains {
            if !(m.frequency_hz.is_finite() && m.frequency_hz > 0.0) {
                return Err(invalid(
                    format!("{P}.mains.frequency_hz"),
                    format!("{} Hz must be finite and > 0", m.frequency_hz),
                ));
            }
            check_amplitudes(
                "measurement.interference.mains.amplitudes_m_s2",
                &m.amplitudes_m_s2,
            )?;
        }
        Ok(())
    }

    fn is_empty(&self) -> bool {
        self.shaft_harmonics_m_s2.is_empty()
            && self.gear_mesh.is_none()
            && self
                .mains
                .as_ref()
                .is_none_or(|m| m.amplitudes_m_s2.is_empty())
    }
}

impl Measurement {
    /// Checks every field that does not depend on the source (the rate-dependent checks — a mode
    /// below 0.45 × the source rate, an integer decimation factor — are made by [`measure`]).
    ///
    /// # Errors
    /// [`MeasurementError::Invalid`] naming the field's path, e.g.
    /// `measurement.transmission[0].damping_ratio`.
    pub fn validate(&self) -> Result<(), MeasurementError> {
        if self.transmission.len() > MAX_MODES {
            return Err(invalid(
                "measurement.transmission",
                format!("{} modes; at most {MAX_MODES}", self.transmission.len()),
            ));
        }
        for (i, m) in self.transmission.iter().enumerate() {
            m.validate(i)?;
        }
        self.interference.validate()?;
        if let Some(n) = &self.noise {
            let f = "measurement.noise.snr_db";
            check_finite(f, n.snr_db)?;
            let (lo, hi) = SNR_DB_RANGE;
            if !(lo..=hi).contains(&n.snr_db) {
                return Err(invalid(
                    f,
                    format!("{} dB lies outside [{lo}, {hi}] dB", n.snr_db),
                ));
            }
        }
        if let Some(fs) = self.sample_rate_hz {
            check_rate("measurement.sample_rate_hz", fs)?;
        }
        Ok(())
    }

    /// Reads the chain from RON text (`deny_unknown_fields`: a misspelt field is refused) and
    /// validates it.
    ///
    /// # Errors
    /// [`MeasurementError::Invalid`] with field `measurement` for a syntax or unknown-field error
    /// (the parser's message, with line and column), or naming the invalid field.
    pub fn from_ron_str(text: &str) -> Result<Self, MeasurementError> {
        let m: Measurement = ron::Options::default()
            .from_str(text)
            .map_err(|e| invalid("measurement", e.to_string().replace('\n', " ")))?;
        m.validate()?;
        Ok(m)
    }
}

fn check_rate(field: &str, fs: f64) -> Result<(), MeasurementError> {
    check_finite(field, fs)?;
    if fs <= 0.0 || fs > MAX_SAMPLE_RATE_HZ {
        return Err(invalid(
            field,
            format!("{fs} Hz must lie in (0, {MAX_SAMPLE_RATE_HZ:e}] Hz"),
        ));
    }
    Ok(())
}

/// The integer decimation factor `source_rate_hz / target_hz`, refused unless the ratio is an
/// integer to 1e-9 of itself.
pub(crate) fn decimation_factor(
    source_rate_hz: f64,
    target_hz: f64,
) -> Result<usize, MeasurementError> {
    let field = "measurement.sample_rate_hz";
    let ratio = source_rate_hz / target_hz;
    if !ratio.is_finite() || ratio > MAX_DECIMATION_FACTOR as f64 {
        return Err(invalid(
            field,
            format!("{target_hz} Hz is more than {MAX_DECIMATION_FACTOR:e} times below the source rate {source_rate_hz} Hz"),
        ));
    }
    if ratio < 1.0 - 1e-9 {
        return Err(invalid(
            field,
            format!("{target_hz} Hz lies above the source rate {source_rate_hz} Hz"),
        ));
    }
    let k = ratio.round();
    if (ratio - k).abs() >= 1e-9 * ratio {
        let (lo, hi) = (ratio.floor().max(1.0), ratio.ceil());
        return Err(invalid(
            field,
            format!(
                "{target_hz} Hz does not divide the source rate {source_rate_hz} Hz (ratio {ratio:.6}); \
                 simulate at an integer multiple of it, e.g. output_rate_hz = {:e} or {:e}",
                lo * target_hz,
                hi * target_hz
            ),
        ));
    }
    Ok(k as usize)
}

fn check_source(source: &[f64], source_rate_hz: f64, t0_s: f64) -> Result<(), MeasurementError> {
    check_rate("source_rate_hz", source_rate_hz)?;
    check_finite("t0_s", t0_s)?;
    if source.is_empty() {
        return Err(invalid("source", "the record is empty"));
    }
    if let Some((i, v)) = source.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(invalid(
            format!("source[{i}]"),
            format!("{v} is not finite"),
        ));
    }
    Ok(())
}

/// Stage 2: `Σ_i gain_i H_i x`, causal from rest at the source rate; the source itself without
/// modes.
fn transmit(source: &[f64], fs: f64, modes: &[Mode]) -> Result<Vec<f64>, MeasurementError> {
    if modes.is_empty() {
        return Ok(source.to_vec());
    }
    let mut filters = Vec::with_capacity(modes.len());
    for (i, m) in modes.iter().enumerate() {
        if m.natural_hz >= bearing_signal::filter::SDOF_MAX_NATURAL_FRACTION * fs {
            return Err(invalid(
                format!("measurement.transmission[{i}].natural_hz"),
                format!(
                    "{} Hz must lie below 0.45 × the source rate {fs} Hz",
                    m.natural_hz
                ),
            ));
        }
        filters.push((
            m.gain,
            SosFilter::sdof_transmissibility(m.natural_hz, m.damping_ratio, fs)?,
        ));
    }
    let mut streams: Vec<_> = filters.iter().map(|(g, f)| (*g, f.stream())).collect();
    let out = source
        .iter()
        .map(|&x| {
            let mut y = 0.0;
            for (g, s) in streams.iter_mut() {
                y += *g * s.push(x);
            }
            y
        })
        .collect();
    Ok(out)
}

/// One interference line: amplitude, cycles per unit of its argument, phase.
#[derive(Debug, Clone, Copy)]
struct Line {
    amplitude: f64,
    /// Order (cycles per shaft revolution) or frequency (cycles per second).
    rate: f64,
    phase: f64,
}

impl Line {
    #[inline]
    fn value(&self, arg: f64) -> f64 {
        // reduce the cycle count to [0, 1) before multiplying by 2π: exact for large arguments
        let cycles = (self.rate * arg).rem_euclid(1.0);
        self.amplitude * (TAU * cycles + self.phase).cos()
    }
}

/// The kept lines of `amplitudes` at rates `rate_of(k)`, 1-based k, whose highest frequency
/// `rate · rate_to_hz` lies below the limit.
fn kept_lines(
    amplitudes: impl Iterator<Item = (usize, f64)>,
    rate_of: impl Fn(usize) -> f64,
    phase_step: f64,
    rate_to_hz: f64,
    limit_hz: f64,
) -> impl Iterator<Item = Line> {
    amplitudes
        .map(move |(k, a)| Line {
            amplitude: a,
            rate: rate_of(k),
            phase: phase_step * k as f64,
        })
        .filter(move |l| l.rate * rate_to_hz < limit_hz)
}

/// The shaft angle at every output time `t0 + i/fs` into `phi` (checked finite), and the largest
/// shaft rate, turns/s, from the increments between consecutive samples.
fn shaft_angles(
    n: usize,
    time: impl Fn(usize) -> f64,
    fs: f64,
    shaft_turns: &dyn Fn(f64) -> f64,
) -> Result<(Vec<f64>, f64), MeasurementError> {
    let mut phi: Vec<f64> = Vec::with_capacity(n);
    let mut max_rate = 0.0f64;
    for i in 0..n {
        let v = shaft_turns(time(i));
        if !v.is_finite() {
            return Err(invalid(
                "shaft_turns",
                format!("returned {v} at t = {} s", time(i)),
            ));
        }
        if let Some(&prev) = phi.last() {
            max_rate = max_rate.max((v - prev).abs() * fs);
        }
        phi.push(v);
    }
    Ok((phi, max_rate))
}

/// Stage 4: adds the interference at the output sample times `t0 + i/fs`.
fn add_interference(
    y: &mut [f64],
    fs: f64,
    t0_s: f64,
    shaft_turns: &dyn Fn(f64) -> f64,
    it: &Interference,
) -> Result<(), MeasurementError> {
    let time = |i: usize| t0_s + i as f64 / fs;
    let limit_hz = MAX_LINE_FRACTION * fs;
    if !it.shaft_harmonics_m_s2.is_empty() || it.gear_mesh.is_some() {
        let (phi, max_rate) = shaft_angles(y.len(), time, fs, shaft_turns)?;
        let shaft = it.shaft_harmonics_m_s2.iter().copied().enumerate();
        let mut lines: Vec<Line> = kept_lines(
            shaft.map(|(k, a)| (k + 1, a)),
            |k| k as f64,
            SHAFT_PHASE_STEP_RAD,
            max_rate,
            limit_hz,
        )
        .collect();
        if let Some(g) = &it.gear_mesh {
            let mesh = (1..=g.harmonics as usize).map(|h| (h, g.amplitude_m_s2));
            let teeth = f64::from(g.teeth);
            let order = move |h: usize| teeth * h as f64;
            lines.extend(kept_lines(
                mesh,
                order,
                GEAR_PHASE_STEP_RAD,
                max_rate,
                limit_hz,
            ));
        }
        if !lines.is_empty() {
            for (v, &p) in y.iter_mut().zip(&phi) {
                *v += lines.iter().map(|l| l.value(p)).sum::<f64>();
            }
        }
    }
    if let Some(m) = &it.mains {
        let mains = m.amplitudes_m_s2.iter().copied().enumerate();
        let f = m.frequency_hz;
        let order = move |h: usize| f * h as f64;
        let mains = mains.map(|(h, a)| (h + 1, a));
        let lines: Vec<Line> =
            kept_lines(mains, order, MAINS_PHASE_STEP_RAD, 1.0, limit_hz).collect();
        if !lines.is_empty() {
            for (i, v) in y.iter_mut().enumerate() {
                let t = time(i);
                *v += lines.iter().map(|l| l.value(t)).sum::<f64>();
            }
        }
    }
    Ok(())
}

/// Mean square about the mean (divided by N) of `n` values `value(i)`, by Welford's update
/// (B. P. Welford, Technometrics 4 (1962) 419–420).
fn variance(n: usize, value: impl Fn(usize) -> f64) -> f64 {
    let (mut mean, mut m2) = (0.0, 0.0);
    for i in 0..n {
        let x = value(i);
        let d = x - mean;
        mean += d / (i + 1) as f64;
        m2 += d * (x - mean);
    }
    m2 / n as f64
}

/// Stage 5: adds noise scaled to `P_n = P_s 10^(−snr/10)`; returns √P_n.
fn add_noise(y: &mut [f64], p_s: f64, noise: &Noise) -> Result<f64, MeasurementError> {
    if p_s <= 0.0 {
        return Err(invalid(
            "measurement.noise.snr_db",
            "the record before noise has no power (P_s = 0): a noise level relative to it is undefined",
        ));
    }
    let z = |i: usize| standard_normal(noise.seed, NOISE_STREAM, i as u64);
    let p_z = variance(y.len(), z);
    if y.len() < 2 || p_z <= 0.0 {
        return Err(invalid(
            "measurement.noise",
            "a noise record needs at least 2 samples",
        ));
    }
    let p_n = p_s * 10f64.powf(-noise.snr_db / 10.0);
    let c = (p_n / p_z).sqrt();
    for (i, v) in y.iter_mut().enumerate() {
        *v += c * z(i);
    }
    Ok(p_n.sqrt())
}

/// Runs the measurement chain on one source channel (see the [module](self) for the stages).
///
/// `source` holds the source acceleration at `source_rate_hz`, sample 0 at time `t0_s` (s);
/// `shaft_turns(t)` is the shaft angle at time t in revolutions (only called when there are
/// shaft or gear lines, once per output sample). The result is a pure function of the arguments.
///
/// # Errors
/// [`MeasurementError::Invalid`] naming the field (`measurement.…`) or argument (`source`,
/// `source_rate_hz`, `t0_s`, `shaft_turns`) at fault; [`MeasurementError::Signal`] if the
/// decimation refuses its input.
pub fn measure(
    source: &[f64],
    source_rate_hz: f64,
    t0_s: f64,
    shaft_turns: &dyn Fn(f64) -> f64,
    m: &Measurement,
) -> Result<MeasuredRecord, MeasurementError> {
    m.validate()?;
    check_source(source, source_rate_hz, t0_s)?;
    let factor = match m.sample_rate_hz {
        Some(target) => decimation_factor(source_rate_hz, target)?,
        None => 1,
    };
    if factor > 1 && source.len() <= factor {
        return Err(invalid(
            "source",
            format!(
                "{} samples give fewer than 2 samples after decimation by {factor}",
                source.len()
            ),
        ));
    }
    let transmitted = transmit(source, source_rate_hz, &m.transmission)?;
    let (mut y, fs) = if factor > 1 {
        let d = decimate(&transmitted, source_rate_hz, factor)?;
        (d.signal, d.sample_rate_hz)
    } else {
        (transmitted, source_rate_hz)
    };
    if !m.interference.is_empty() {
        add_interference(&mut y, fs, t0_s, shaft_turns, &m.interference)?;
    }
    let p_s = variance(y.len(), |i| y[i]);
    let noise_rms = match &m.noise {
        Some(n) => add_noise(&mut y, p_s, n)?,
        None => 0.0,
    };
    Ok(MeasuredRecord {
        signal: y,
        sample_rate_hz: fs,
        signal_rms_m_s2: p_s.sqrt(),
        noise_rms_m_s2: noise_rms,
    })
}

/// [`measure`] applied to a simulated [`Response`]: the channel chosen by `m.channel`, its rate
/// and the time of its first sample.
///
/// # Errors
/// As [`measure`]; an empty response is refused naming `source`.
pub fn measure_response(
    r: &Response,
    shaft_turns: &dyn Fn(f64) -> f64,
    m: &Measurement,
) -> Result<MeasuredRecord, MeasurementError> {
    let source = m.channel.select(&r.ax_m_s2, &r.ay_m_s2);
    let t0 = r.time_s.first().copied().unwrap_or(0.0);
    measure(source, r.sample_rate_hz, t0, shaft_turns, m)
}
