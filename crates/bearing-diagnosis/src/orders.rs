//! Diagnosis of a record whose speed changes: the chain of [`crate::diagnose`] run in the
//! order domain (issue 25).
//!
//! The design (Borghesani, Ricci, Chatterton, Pennacchi, MSSP 38 (2013) 23–35): the
//! demodulation band is chosen on the time record (the resonance the impacts excite is fixed in
//! Hz whatever the speed), the squared envelope is computed in time in that band, then
//! resampled at S samples per revolution of the shaft ([`bearing_signal::orders`]), and the
//! fault-band, metrics and decision chain of the constant-speed diagnosis runs unchanged on the
//! spectrum of that angular record, read as a record at fs = S "Hz" of a machine at 60 rpm: its
//! shaft is at 1, and every fault frequency becomes its fault order (BPFO / f_r, …), so the
//! bands, slips and the stated statistical test carry over. Mains lines are fixed in Hz, not in
//! orders: they smear over the order spectrum and are not known lines there.
//!
//! **Resolution.** The order spectrum's bin is 1/revolutions: a record of R revolutions
//! resolves what a constant-speed record of R shaft periods resolves.
//!
//! **S.** By default the smallest power of two ≥ 64 at which the envelope's bandwidth B (the
//! band's width) stays below the anti-alias corner 0.4 S f_min at the lowest speed, so no
//! envelope content is filtered or folded; the highest order analysed is then
//! B / f_max (what the envelope holds at the highest speed), as `max_modulation_hz` is B at
//! constant speed.

use crate::band_select::select_band_with_kurtogram;
use crate::error::{DiagnosisError, Result};
use crate::machine::Machine;
use crate::options::{DiagnosisOptions, EnvelopeKind};
use crate::tacholess::FaultLock;
use crate::{fast_fft_len, preprocess_in_place, Diagnosis, RecordInfo};
use bearing_signal::orders::ANTI_ALIAS_FRACTION;
use bearing_signal::{
    OrderOptions, OrderRecord, ShaftAngle, SpectrumAnalyzer, SpectrumOptions, TachoOptions,
    TrackOptions, Window,
};
use serde::Serialize;

/// Largest S the automatic choice takes.
pub const MAX_AUTO_SAMPLES_PER_REV: usize = 4096;

/// How the speed of a record is known.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SpeedSource {
    /// One speed given for the whole record (`--speed RPM`).
    Constant,
    /// A speed profile given as a table (`--speed-profile FILE`).
    Profile,
    /// A tachometer channel (`--tacho COLUMN --ppr N`).
    Tachometer,
    /// Estimated from the record (`--speed auto`).
    Tracked,
}

/// How the speed varied over the record, and what the order tracking did.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpeedReport {
    /// Where the speed came from.
    pub source: SpeedSource,
    /// Lowest speed over the record, rpm.
    pub speed_min_rpm: f64,
    /// Highest speed over the record, rpm.
    pub speed_max_rpm: f64,
    /// Mean speed (revolutions over duration), rpm.
    pub speed_mean_rpm: f64,
    /// One standard deviation of the speed, rpm, when it was estimated (tacholess).
    pub uncertainty_rpm: Option<f64>,
    /// Tachometer pulses used, judged missing, judged spurious (tachometer only).
    pub tacho_pulses: Option<[usize; 3]>,
    /// The angular resampling (`None` when the chain ran in time: a constant speed).
    pub resampling: Option<OrderRecord>,
    /// Whether the verdicts are in orders (true) or in Hz (a constant speed).
    pub order_domain: bool,
    /// The fault family whose impulse train set a tacholess speed, and its search
    /// ([`crate::tacholess`]; `None`: the speed did not come from a family).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fault_lock: Option<FaultLock>,
}

/// A diagnosis with the speed it was made at. Serialised as the [`Diagnosis`]'s fields plus
/// `speed`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpeedDiagnosis {
    /// The diagnosis; in the order domain every frequency of it (record rate, bins, fault
    /// frequencies, bands, measured lines) is in orders of the shaft, and the band in Hz.
    #[serde(flatten)]
    pub diagnosis: Diagnosis,
    /// How the speed varied and was tracked.
    pub speed: SpeedReport,
}

/// The S of the automatic choice (module docs) for a band of width `bandwidth_hz` and a lowest
/// shaft rate `min_rate_hz`.
pub fn auto_samples_per_rev(bandwidth_hz: f64, min_rate_hz: f64) -> usize {
    let need = bandwidth_hz / (ANTI_ALIAS_FRACTION * min_rate_hz);
    let mut s = 64usize;
    while (s as f64) < need && s < MAX_AUTO_SAMPLES_PER_REV {
        s *= 2;
    }
    s
}

/// Diagnoses `record` sampled at `fs_hz` (first sample at t = 0 of `angle`) from `machine`
/// (its `speed_rpm` is not used: the speed is `angle`'s) in the order domain (module docs).
/// `samples_per_rev`: S, or `None` for the automatic choice.
///
/// # Errors
/// As [`crate::diagnose`]; [`DiagnosisError::InvalidParameter`] naming `samples_per_rev`
/// (outside 4..=65536) or `revolutions` (fewer than [`crate::MIN_SAMPLES`] angular samples).
pub fn diagnose_in_orders(
    record: &[f64],
    fs_hz: f64,
    machine: &Machine,
    angle: &ShaftAngle,
    options: &DiagnosisOptions,
    samples_per_rev: Option<usize>,
) -> Result<(Diagnosis, OrderRecord)> {
    options.check()?;
    if options.speed_tolerance > 0.0 {
        return Err(DiagnosisError::InvalidParameter {
            field: "options.speed_tolerance",
            value: options.speed_tolerance,
            reason: "applies to a constant speed only (a varying speed is measured or tracked, \
                     with its own uncertainty)",
        });
    }
    machine.check()?;
    let statistics = crate::check_record(record, fs_hz)?;
    let span = tracing::info_span!("diagnose_in_orders", samples = record.len(), fs_hz);
    let _g = span.enter();
    let mut x = record[..fast_fft_len(record.len())].to_vec();
    let t_end = (x.len() - 1) as f64 / fs_hz;
    let (w_min, w_max) = angle.rate_range_hz(0.0, t_end);
    // The band must hold the fault lines at the highest speed.
    let fastest = Machine {
        speed_rpm: 60.0 * w_max,
        ..*machine
    };
    let families_hz = fastest.fault_families()?;
    // The raw record too, where the verdicts read a pre-whitened squared envelope: an "absent"
    // its raw envelope contradicts is inconclusive, as at constant speed.
    let mut raw = (options.prewhiten == crate::Prewhiten::Cepstrum
        && options.envelope == EnvelopeKind::Squared)
        .then(|| x.clone());
    if let Some(r) = raw.as_mut() {
        preprocess_in_place(r, crate::Prewhiten::None, &mut SpectrumAnalyzer::new())?;
    }
    preprocess_in_place(
        &mut x,
        options.prewhiten,
        &mut SpectrumAnalyzer::without_plan_cache(),
    )?;
    let (band, kurtogram) = select_band_with_kurtogram(&x, fs_hz, &families_hz, options)?;
    let bandwidth_hz = band.high_hz - band.low_hz;
    let s = samples_per_rev.unwrap_or_else(|| auto_samples_per_rev(bandwidth_hz, w_min));
    let (spectrum, resampling) = order_envelope(x, fs_hz, &band, angle, s, options.envelope)?;
    let raw_spectrum = match raw {
        Some(r) => Some(raw_order_envelope(&r, fs_hz, &band, angle, s)?),
        None => None,
    };
    let max_order = (bandwidth_hz / w_max).min(resampling.max_order);
    let diagnosis = decide_in_orders(DecideInputs {
        machine,
        options,
        spectrum,
        raw_spectrum,
        max_order,
        band,
        kurtogram,
        statistics,
        samples: record.len(),
        fs_hz,
    })?;
    Ok((diagnosis, resampling))
}

/// The squared (or plain) envelope of the pre-processed record `x` in `band`, resampled at `s`
/// samples per revolution of `angle`, and its amplitude spectrum (Hann, mean removed; its axis
/// in orders). The squared envelope is taken at four times the band's own rate
/// ([`SpectrumAnalyzer::band_squared_envelope`]: the full-rate one at its instants, for one FFT
/// of the record instead of three and a shorter resampling input); the plain envelope |z|, not
/// band limited, at the record's rate.
fn order_envelope(
    x: Vec<f64>,
    fs_hz: f64,
    band: &crate::BandReport,
    angle: &ShaftAngle,
    s: usize,
    kind: EnvelopeKind,
) -> Result<(bearing_signal::AmplitudeSpectrum, OrderRecord)> {
    let mut analyzer = SpectrumAnalyzer::without_plan_cache();
    let (env, rate) = match kind {
        EnvelopeKind::Squared => analyzer
            .band_squared_envelope(&x, fs_hz, &band.band())
            .map_err(DiagnosisError::signal("envelope"))?,
        EnvelopeKind::Plain => (
            analyzer
                .envelope(&x, fs_hz, Some(&band.band()))
                .map_err(DiagnosisError::signal("envelope"))?,
            fs_hz,
        ),
    };
    drop(x);
    in_orders(&mut analyzer, &env, rate, angle, s)
}

/// The envelope `env` (at `rate`, first sample at t = 0 of `angle`) resampled at `s` samples
/// per revolution and its amplitude spectrum (Hann, mean removed; its axis in orders).
fn in_orders(
    analyzer: &mut SpectrumAnalyzer,
    env: &[f64],
    rate: f64,
    angle: &ShaftAngle,
    s: usize,
) -> Result<(bearing_signal::AmplitudeSpectrum, OrderRecord)> {
    let order_options = OrderOptions {
        samples_per_rev: s,
        anti_alias: true,
    };
    let mut angular = Vec::new();
    let resampling = analyzer
        .order_resample_into(env, rate, 0.0, angle, &order_options, &mut angular)
        .map_err(|e| {
            keep_parameter(e, |source| DiagnosisError::Signal {
                step: "angular resampling",
                source,
            })
        })?;
    if angular.len() < crate::MIN_SAMPLES {
        return Err(DiagnosisError::InvalidParameter {
            field: "revolutions",
            value: resampling.revolutions,
            reason: "too few revolutions for the order domain: fewer than 1024 angular samples",
        });
    }
    angular.truncate(fast_fft_len(angular.len()));
    let spectrum = analyzer
        .amplitude_spectrum_of(
            angular,
            s as f64,
            &SpectrumOptions {
                window: Window::Hann,
                n_fft: None,
                remove_mean: true,
            },
        )
        .map_err(DiagnosisError::signal("order envelope spectrum"))?;
    Ok((spectrum, resampling))
}

/// The raw record's (mean removed) squared envelope in `band` ([`order_envelope`]) resampled
/// at `s` samples per revolution of `angle`, and its amplitude spectrum: what the detection
/// limits and the check of an "absent" against the raw envelope read.
fn raw_order_envelope(
    raw: &[f64],
    fs_hz: f64,
    band: &crate::BandReport,
    angle: &ShaftAngle,
    s: usize,
) -> Result<bearing_signal::AmplitudeSpectrum> {
    let mut analyzer = SpectrumAnalyzer::without_plan_cache();
    let (env, rate) = analyzer
        .band_squared_envelope(raw, fs_hz, &band.band())
        .map_err(DiagnosisError::signal("raw envelope"))?;
    Ok(in_orders(&mut analyzer, &env, rate, angle, s)?.0)
}

/// What [`decide_in_orders`] reads.
struct DecideInputs<'a> {
    machine: &'a Machine,
    options: &'a DiagnosisOptions,
    spectrum: bearing_signal::AmplitudeSpectrum,
    /// The raw record's order envelope spectrum ([`raw_order_envelope`]; `None` unless the
    /// verdicts read a pre-whitened squared envelope).
    raw_spectrum: Option<bearing_signal::AmplitudeSpectrum>,
    max_order: f64,
    band: crate::BandReport,
    kurtogram: Option<bearing_signal::Kurtogram>,
    statistics: bearing_signal::Statistics,
    samples: usize,
    fs_hz: f64,
}

/// The fault bands, metrics and decision of the constant-speed chain on the order envelope
/// spectrum, the machine at 60 rpm (shaft = order 1) and no mains lines: one spectrum, as the
/// plain-envelope chain reads it (no band search), and the raw record's for the detection
/// limits and the check of an "absent" against the raw envelope.
fn decide_in_orders(inp: DecideInputs<'_>) -> Result<Diagnosis> {
    let order_machine = Machine {
        speed_rpm: 60.0,
        mains_hz: None,
        ..*inp.machine
    };
    let families = order_machine.fault_families()?;
    let chain = crate::search::Chain {
        machine: &order_machine,
        families: &families,
        options: inp.options,
        fs_hz: inp.spectrum.axis.sample_rate_hz,
        orders: true,
    };
    let source = match inp.options.prewhiten {
        crate::Prewhiten::Cepstrum => crate::EnvelopeSource::Prewhitened,
        crate::Prewhiten::None => crate::EnvelopeSource::Raw,
    };
    // The band "in orders" whose modulation range is the orders analysed.
    let order_band = bearing_signal::Band {
        low_hz: 0.0,
        high_hz: inp.max_order,
    };
    let primary = chain.evaluate_spectrum(inp.spectrum, order_band, source);
    let raw = inp
        .raw_spectrum
        .map(|r| chain.evaluate_spectrum(r, order_band, crate::EnvelopeSource::Raw));
    let chosen = primary.candidates.clone();
    // The order envelope's mean is not kept: no train share is stated in orders.
    let raw_candidates = raw.as_ref().map(|r| (r.candidates.as_slice(), f64::NAN));
    let parts = crate::Parts::of(&primary, chosen, raw_candidates, primary.max_hz);
    let verdicts = crate::decide_with_limits(&chain, parts, &inp.statistics, &inp.band);
    let spectrum = primary.spectrum;
    Ok(Diagnosis {
        verdicts,
        band: inp.band,
        statistics: inp.statistics,
        record: RecordInfo {
            samples: inp.samples,
            samples_analysed: spectrum.n_signal,
            sample_rate_hz: spectrum.axis.sample_rate_hz,
            duration_s: inp.samples as f64 / inp.fs_hz,
            bin_hz: spectrum.axis.bin_width_hz(),
            resolution_hz: spectrum.resolution_hz(),
        },
        frequencies: order_machine.frequencies()?,
        options: *inp.options,
        spectra_searched: 1,
        envelope_spectrum: spectrum,
        known_lines: primary.known,
        kurtogram: inp.kurtogram,
        speed_estimate: None,
    })
}

/// The speed report of a diagnosis in orders.
pub fn speed_report(
    source: SpeedSource,
    resampling: OrderRecord,
    duration_s: f64,
    uncertainty_rpm: Option<f64>,
    tacho_pulses: Option<[usize; 3]>,
) -> SpeedReport {
    SpeedReport {
        source,
        speed_min_rpm: resampling.speed_min_rpm,
        speed_max_rpm: resampling.speed_max_rpm,
        speed_mean_rpm: 60.0 * resampling.revolutions / duration_s,
        uncertainty_rpm,
        tacho_pulses,
        resampling: Some(resampling),
        order_domain: true,
        fault_lock: None,
    }
}

/// The speed of a record as the user has it: the four sources of `bearing diagnose` (and of the
/// Python `diagnose`), resolved by [`resolve_speed`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SpeedInput<'a> {
    /// One speed for the whole record, rpm (> 0).
    Constant(f64),
    /// A `(time_s, speed_rpm)` table, times strictly increasing, speeds > 0, linear between
    /// points; time 0 is the record's first sample.
    Profile(&'a [(f64, f64)]),
    /// A tachometer channel sampled with the record (same first sample), at `fs_hz`.
    Tachometer {
        /// The channel's samples.
        samples: &'a [f64],
        /// Its sample rate, Hz.
        fs_hz: f64,
        /// Pulses per revolution, trigger level, hysteresis.
        options: TachoOptions,
    },
    /// Estimated from the record itself ([`bearing_signal::speed_track`]).
    Tracked(TrackOptions),
}

/// A speed resolved by [`resolve_speed`]: one value, or an angle to track orders with.
#[derive(Debug, Clone, PartialEq)]
pub enum ResolvedSpeed {
    /// A constant speed: the constant-speed chain applies.
    Constant {
        /// The speed, rpm.
        rpm: f64,
        /// [`SpeedSource::Constant`], or [`SpeedSource::Profile`] for a table whose every point
        /// has the same speed.
        source: SpeedSource,
    },
    /// A varying speed: the chain runs in orders ([`diagnose_varying`]).
    Varying(Box<VaryingSpeed>),
}

/// A varying speed: the shaft angle over the record and what its source said.
#[derive(Debug, Clone, PartialEq)]
pub struct VaryingSpeed {
    /// The shaft angle, t = 0 at the record's first sample.
    pub angle: ShaftAngle,
    /// Where it came from.
    pub source: SpeedSource,
    /// One standard deviation of the speed, rpm (tacholess only).
    pub uncertainty_rpm: Option<f64>,
    /// Tachometer pulses used, judged missing, judged spurious (tachometer only).
    pub tacho_pulses: Option<[usize; 3]>,
    /// The fault family whose impulse train set a tacholess speed ([`crate::tacholess`]); its
    /// verdict then states the search's false-alarm bound.
    pub fault_lock: Option<FaultLock>,
    /// The envelope's family search, whether or not it set the speed (tacholess with a
    /// machine: [`resolve_speed_for_machine`]).
    pub search: Option<bearing_signal::EnvelopeLock>,
}

/// A signal error as a diagnosis error: a parameter out of range keeps its field's name,
/// anything else becomes `other(e)`.
fn keep_parameter(
    e: bearing_signal::SignalError,
    other: impl FnOnce(bearing_signal::SignalError) -> DiagnosisError,
) -> DiagnosisError {
    match e {
        bearing_signal::SignalError::InvalidParameter {
            field,
            value,
            reason,
        } => DiagnosisError::InvalidParameter {
            field,
            value,
            reason,
        },
        e => other(e),
    }
}

/// The error of a speed source: a parameter out of range keeps its field's name, anything else
/// is the source's own failure (a constant tachometer channel, no ridge in the record).
pub(crate) fn speed_error(
    source: &'static str,
) -> impl Fn(bearing_signal::SignalError) -> DiagnosisError {
    move |e| {
        keep_parameter(e, |error| DiagnosisError::Speed {
            from: source,
            error,
        })
    }
}

/// Resolves a speed source for `record` sampled at `fs_hz` (the record is read only by
/// [`SpeedInput::Tracked`]). A table whose every point has the same speed is that constant
/// speed, so that the constant-speed chain runs on it bit for bit.
///
/// # Errors
/// [`DiagnosisError::InvalidParameter`] naming the field out of range (`speed_rpm`,
/// `speed_table.time_s`, `pulses_per_rev`, `min_rpm`, …), [`DiagnosisError::Speed`] when the
/// source yields no speed (a tachometer channel without pulses, a record without a ridge).
pub fn resolve_speed(input: &SpeedInput<'_>, record: &[f64], fs_hz: f64) -> Result<ResolvedSpeed> {
    let varying = |angle, source, uncertainty_rpm, tacho_pulses| {
        ResolvedSpeed::Varying(Box::new(VaryingSpeed {
            angle,
            source,
            uncertainty_rpm,
            tacho_pulses,
            fault_lock: None,
            search: None,
        }))
    };
    match *input {
        SpeedInput::Constant(rpm) => {
            crate::error::check_positive("speed_rpm", rpm)?;
            Ok(ResolvedSpeed::Constant {
                rpm,
                source: SpeedSource::Constant,
            })
        }
        SpeedInput::Profile(table) => {
            let angle =
                ShaftAngle::from_speed_table(table).map_err(speed_error("speed profile"))?;
            if table.iter().all(|p| p.1 == table[0].1) {
                return Ok(ResolvedSpeed::Constant {
                    rpm: table[0].1,
                    source: SpeedSource::Profile,
                });
            }
            Ok(varying(angle, SpeedSource::Profile, None, None))
        }
        SpeedInput::Tachometer {
            samples,
            fs_hz,
            options,
        } => {
            let t = bearing_signal::tacho_angle(samples, fs_hz, &options)
                .map_err(speed_error("tachometer"))?;
            let pulses = [t.pulses, t.missing_pulses, t.rejected_pulses];
            Ok(varying(
                t.angle,
                SpeedSource::Tachometer,
                None,
                Some(pulses),
            ))
        }
        SpeedInput::Tracked(options) => {
            let t = SpectrumAnalyzer::new()
                .track_speed(record, fs_hz, &options)
                .map_err(speed_error("tacholess speed"))?;
            let u = Some(t.uncertainty_rpm);
            Ok(varying(t.angle, SpeedSource::Tracked, u, None))
        }
    }
}

/// [`resolve_speed`] with the bearing's own impulse trains for a tacholess speed: a
/// [`SpeedInput::Tracked`] source is tracked by [`crate::tacholess::track_speed_by_faults`]
/// (`machine`'s race fault orders, `options`' harmonics, slip and fault false-alarm
/// probability), every other source as [`resolve_speed`] does.
///
/// # Errors
/// As [`resolve_speed`], and [`DiagnosisError::InvalidParameter`] for `options` or `machine`
/// out of range (tacholess only).
pub fn resolve_speed_for_machine(
    input: &SpeedInput<'_>,
    record: &[f64],
    fs_hz: f64,
    machine: &Machine,
    options: &DiagnosisOptions,
) -> Result<ResolvedSpeed> {
    let SpeedInput::Tracked(track) = *input else {
        return resolve_speed(input, record, fs_hz);
    };
    let t = crate::tacholess::track_speed_by_faults(record, fs_hz, machine, &track, options)?;
    Ok(ResolvedSpeed::Varying(Box::new(VaryingSpeed {
        angle: t.tracked.angle,
        source: SpeedSource::Tracked,
        uncertainty_rpm: Some(t.tracked.uncertainty_rpm),
        tacho_pulses: None,
        fault_lock: t.lock,
        search: t.tracked.envelope,
    })))
}

/// The machine of a record of varying speed as the reports state it: `machine` at the middle
/// of the speed range over `duration_s` (its fault frequencies are never used in orders).
pub fn machine_at_mid_speed(machine: &Machine, angle: &ShaftAngle, duration_s: f64) -> Machine {
    let (lo, hi) = angle.rate_range_hz(0.0, duration_s);
    Machine {
        speed_rpm: 30.0 * (lo + hi),
        ..*machine
    }
}

/// [`diagnose_in_orders`] through a varying speed, with its [`SpeedReport`]: what `bearing
/// diagnose` and the Python `diagnose` run for a tachometer, a varying profile or a tracked
/// speed. `machine`'s speed is not used.
///
/// # Errors
/// As [`diagnose_in_orders`].
pub fn diagnose_varying(
    record: &[f64],
    fs_hz: f64,
    machine: &Machine,
    speed: &VaryingSpeed,
    options: &DiagnosisOptions,
    samples_per_rev: Option<usize>,
) -> Result<SpeedDiagnosis> {
    let duration_s = record.len() as f64 / fs_hz;
    crate::error::check_positive("duration_s", duration_s)?;
    let m = machine_at_mid_speed(machine, &speed.angle, duration_s);
    let (mut diagnosis, resampling) =
        diagnose_in_orders(record, fs_hz, &m, &speed.angle, options, samples_per_rev)?;
    if let Some(lock) = &speed.fault_lock {
        crate::tacholess::account_for_search(&mut diagnosis, lock);
    }
    let fault_lock = speed.fault_lock;
    let mut speed = speed_report(
        speed.source,
        resampling,
        duration_s,
        speed.uncertainty_rpm,
        speed.tacho_pulses,
    );
    speed.fault_lock = fault_lock;
    Ok(SpeedDiagnosis { diagnosis, speed })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{FaultKind, Status};
    use bearing_kinematics::Geometry;
    use std::f64::consts::TAU;

    use bearing_testkit::lcg_uniform as uniform;

    /// A 2:1 run-up (900 -> 1800 rpm over 4 s at 12 kHz) with impacts at the outer-race fault
    /// order of the CWRU 6205 (each 0.5 % early or late), ringing at 3 kHz, in noise.
    fn run_up(fault: bool) -> (Vec<f64>, ShaftAngle, f64) {
        let fs = 12_000.0;
        let angle = ShaftAngle::from_speed_table(&[(0.0, 900.0), (4.0, 1800.0)]).unwrap();
        let m = Machine::inner_rotating(Geometry::cwru_6205(), 60.0);
        let order = m.frequencies().unwrap().bpfo_hz;
        let mut seed = 3u64;
        let mut x: Vec<f64> = (0..48_000).map(|_| 0.3 * uniform(&mut seed)).collect();
        if fault {
            let revs = angle.turns_at(4.0);
            let mut k = 0usize;
            let mut tk = 0.0;
            while (k as f64 + 1.0) / order < revs {
                let target = (k as f64 + 0.01 * uniform(&mut seed)) / order;
                // Time of the impact: bisection on the angle.
                let (mut a, mut b) = (tk, 4.0);
                for _ in 0..60 {
                    let c = 0.5 * (a + b);
                    if angle.turns_at(c) < target {
                        a = c;
                    } else {
                        b = c;
                    }
                }
                tk = a;
                for i in (tk * fs).ceil() as usize..((tk + 0.006) * fs) as usize {
                    let dt = i as f64 / fs - tk;
                    if let Some(v) = x.get_mut(i) {
                        *v += (-dt * 800.0).exp() * (TAU * 3000.0 * dt).sin();
                    }
                }
                k += 1;
            }
        }
        (x, angle, fs)
    }

    #[test]
    fn outer_race_fault_found_through_a_run_up_that_the_constant_speed_chain_misses() {
        let (x, angle, fs) = run_up(true);
        let machine = Machine::inner_rotating(Geometry::cwru_6205(), 1350.0);
        let o = DiagnosisOptions::default();
        let (d, r) = diagnose_in_orders(&x, fs, &machine, &angle, &o, None).unwrap();
        let v = d.verdict(FaultKind::OuterRace).unwrap();
        assert_eq!(v.status, Status::Present, "{}", v.reason);
        // The reason speaks of orders, not Hz: the orders analysed are B / f_max, the band's
        // width over the highest rate (30 Hz).
        let top = (d.band.high_hz - d.band.low_hz) / 30.0;
        let tail = v
            .reason
            .split("order envelope spectrum, orders 0.0–")
            .nth(1)
            .unwrap_or_else(|| panic!("{}", v.reason));
        let (stated, rest) = tail.split_once(' ').unwrap();
        let stated: f64 = stated.parse().unwrap();
        assert!((stated / top - 1.0).abs() < 0.01, "{stated} vs {top}");
        assert!(rest.starts_with("(× shaft speed)"), "{}", v.reason);
        assert!(!v.reason.contains("Hz"), "{}", v.reason);
        assert_eq!(d.present(), vec![FaultKind::OuterRace]);
        // The fault order measured within the slip of the impacts' spread.
        let bpfo = d.frequencies.bpfo_hz;
        assert!((v.measured_hz.unwrap() / bpfo - 1.0).abs() < 0.005);
        assert!((r.speed_min_rpm - 900.0).abs() < 1e-6);
        // At the mean speed in time, the smeared lines are not found.
        let c = crate::diagnose(&x, fs, &machine, &o).unwrap();
        assert_ne!(
            c.verdict(FaultKind::OuterRace).unwrap().status,
            Status::Present
        );
    }

    #[test]
    fn healthy_run_up_shows_no_fault() {
        let (x, angle, fs) = run_up(false);
        let machine = Machine::inner_rotating(Geometry::cwru_6205(), 1350.0);
        let (d, _) =
            diagnose_in_orders(&x, fs, &machine, &angle, &DiagnosisOptions::default(), None)
                .unwrap();
        assert!(d.present().is_empty(), "{:?}", d.present());
    }

    #[test]
    fn too_few_revolutions_are_refused() {
        let (x, _, fs) = run_up(false);
        // 0.6 rpm: 0.04 revolutions in 4 s.
        let slow = ShaftAngle::constant(0.6).unwrap();
        let machine = Machine::inner_rotating(Geometry::cwru_6205(), 1350.0);
        let e = diagnose_in_orders(&x, fs, &machine, &slow, &DiagnosisOptions::default(), None);
        assert!(e.is_err());
    }

    #[test]
    fn auto_samples_per_rev_keeps_the_band_below_the_corner() {
        // B = 3 kHz at 15 Hz: 3000 / (0.4 · 15) = 500 -> 512.
        assert_eq!(auto_samples_per_rev(3000.0, 15.0), 512);
        assert_eq!(auto_samples_per_rev(100.0, 50.0), 64);
        assert_eq!(auto_samples_per_rev(1e9, 1.0), MAX_AUTO_SAMPLES_PER_REV);
    }
}
