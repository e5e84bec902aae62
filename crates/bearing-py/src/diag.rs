//! `diagnose`: a record and a machine → a verdict per fault type (bearing-diagnosis).

use bearing_diagnosis::{
    diagnose as lib_diagnose, diagnose_varying, resolve_speed_for_machine, DiagnosisError,
    DiagnosisOptions, Machine, ResolvedSpeed, SpeedInput,
};
use bearing_monitor::{MachineClass, SeverityReport, VibrationUnit};
use bearing_signal::{TachoOptions, TrackOptions};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::convert::{
    array, core, count, from_python, number, py_result, signal, size, to_python, ToPyErr,
};
use crate::kin::{geometry, rotating};

impl ToPyErr for DiagnosisError {
    fn to_py(&self) -> PyErr {
        match self {
            DiagnosisError::Signal { .. } => PyRuntimeError::new_err(self.to_string()),
            _ => PyValueError::new_err(self.to_string()),
        }
    }
}

/// The options of `**options`: the fields of `DiagnosisOptions` (as in the RON/JSON form), with
/// `band=(low_hz, high_hz)` accepted for `band={"fixed": {"low_hz": …, "high_hz": …}}`.
fn options(kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<DiagnosisOptions> {
    let Some(kw) = kwargs else {
        return Ok(DiagnosisOptions::default());
    };
    let kw = kw.copy()?;
    if let Some(b) = kw.get_item("band")? {
        if b.cast::<PyTuple>().is_ok() || b.is_instance_of::<pyo3::types::PyList>() {
            let (lo, hi): (Bound<'_, PyAny>, Bound<'_, PyAny>) = b.extract()?;
            let (low_hz, high_hz) = (number(&lo, "band[0]")?, number(&hi, "band[1]")?);
            let fixed = PyDict::new(kw.py());
            let edges = PyDict::new(kw.py());
            edges.set_item("low_hz", low_hz)?;
            edges.set_item("high_hz", high_hz)?;
            fixed.set_item("fixed", edges)?;
            kw.set_item("band", fixed)?;
        }
    }
    from_python(kw.as_any())
}

/// The speed arguments of `diagnose` as Python gives them (converted, not yet resolved).
struct SpeedArgs<'py> {
    rpm: Option<Bound<'py, PyAny>>,
    speed: Option<Bound<'py, PyAny>>,
    tacho: Option<Bound<'py, PyAny>>,
    ppr: Bound<'py, PyAny>,
    tacho_level: Option<Bound<'py, PyAny>>,
    speed_profile: Option<Bound<'py, PyAny>>,
    speed_range: (Bound<'py, PyAny>, Bound<'py, PyAny>),
    track_order: Bound<'py, PyAny>,
}

/// A speed source's data, owned: what [`SpeedInput`] borrows.
enum SpeedData<'py> {
    Constant(f64),
    Profile(Vec<(f64, f64)>),
    Tacho(numpy::PyReadonlyArray1<'py, f64>, TachoOptions),
    Tracked(TrackOptions),
}

impl SpeedData<'_> {
    fn input(&self, fs_hz: f64) -> PyResult<SpeedInput<'_>> {
        Ok(match self {
            SpeedData::Constant(rpm) => SpeedInput::Constant(*rpm),
            SpeedData::Profile(t) => SpeedInput::Profile(t),
            SpeedData::Tacho(a, options) => SpeedInput::Tachometer {
                samples: a.as_slice()?,
                fs_hz,
                options: *options,
            },
            SpeedData::Tracked(o) => SpeedInput::Tracked(*o),
        })
    }
}

/// A speed profile: a path to a CSV/RON table (as `--speed-profile`), or `(t, rpm)` arrays.
fn profile(v: &Bound<'_, PyAny>) -> PyResult<Vec<(f64, f64)>> {
    if let Ok(path) = v.extract::<std::path::PathBuf>() {
        return bearing_io::read_speed_table(&path)
            .map_err(|e| PyValueError::new_err(format!("speed_profile: {e}")));
    }
    let (t, rpm): (Bound<'_, PyAny>, Bound<'_, PyAny>) = v.extract().map_err(|_| {
        pyo3::exceptions::PyTypeError::new_err(
            "speed_profile must be a path or a (time_s, speed_rpm) pair of arrays",
        )
    })?;
    let (t, rpm) = (
        signal(&t, "speed_profile[0]")?,
        signal(&rpm, "speed_profile[1]")?,
    );
    let (t, rpm) = (t.as_slice()?, rpm.as_slice()?);
    if t.len() != rpm.len() {
        return Err(PyValueError::new_err(format!(
            "speed_profile: {} times but {} speeds",
            t.len(),
            rpm.len()
        )));
    }
    Ok(t.iter().copied().zip(rpm.iter().copied()).collect())
}

/// Exactly one speed source of `rpm`, `speed` (a number or "auto"), `tacho`, `speed_profile`.
fn speed_data<'py>(a: &SpeedArgs<'py>) -> PyResult<SpeedData<'py>> {
    let given = |v: &Option<Bound<'py, PyAny>>| v.as_ref().filter(|v| !v.is_none()).cloned();
    let (rpm, speed) = (given(&a.rpm), given(&a.speed));
    let (tacho, table) = (given(&a.tacho), given(&a.speed_profile));
    let n = [&rpm, &speed, &tacho, &table]
        .iter()
        .filter(|v| v.is_some())
        .count();
    if n != 1 {
        return Err(PyValueError::new_err(format!(
            "give exactly one speed source: rpm, speed=RPM|\"auto\", tacho=ARRAY (with ppr) or \
             speed_profile=PATH|(t, rpm); got {n}"
        )));
    }
    if let Some(t) = tacho {
        let options = TachoOptions {
            pulses_per_rev: count(&a.ppr, "ppr", 1, 1 << 16)? as u32,
            trigger_level: given(&a.tacho_level)
                .map(|v| number(&v, "tacho_level"))
                .transpose()?,
            ..TachoOptions::default()
        };
        return Ok(SpeedData::Tacho(signal(&t, "tacho")?, options));
    }
    if let Some(p) = table {
        return Ok(SpeedData::Profile(profile(&p)?));
    }
    let v = rpm.or(speed).expect("one source is given");
    if v.extract::<String>()
        .is_ok_and(|s| s.eq_ignore_ascii_case("auto"))
    {
        return Ok(SpeedData::Tracked(TrackOptions {
            order: number(&a.track_order, "track_order")?,
            min_rpm: number(&a.speed_range.0, "speed_range[0]")?,
            max_rpm: number(&a.speed_range.1, "speed_range[1]")?,
            ..TrackOptions::default()
        }));
    }
    Ok(SpeedData::Constant(number(&v, "rpm")?))
}

/// Diagnoses a vibration record: a verdict per fault type (outer race, inner race, ball, cage),
/// "present", "absent" or "inconclusive", with the evidence behind it (bearing-diagnosis).
///
/// The chain: mean removal and cepstrum pre-whitening; a demodulation band from the fast
/// kurtogram among bands wide enough for the fault lines (or a fixed band); the squared envelope
/// spectrum; fault bands (harmonics with sidebands, trimmed against shaft and mains lines); band
/// metrics and a stated test with a false-alarm probability.
///
/// The speed: exactly one of `rpm` (constant), `speed` (a constant rpm, or "auto": tracked from
/// the record), `tacho` (a tachometer channel) or `speed_profile`, as `bearing diagnose --speed
/// RPM|auto`, `--tacho`, `--speed-profile` (bearing_diagnosis::resolve_speed). A varying speed
/// runs the chain in the order domain (bearing_diagnosis::diagnose_varying): every frequency of
/// the result is then in orders of the shaft (the band in Hz), and the dict gains "speed" (source,
/// speed_min_rpm, speed_max_rpm, speed_mean_rpm, uncertainty_rpm, tacho_pulses, resampling,
/// order_domain), as the JSON of `bearing diagnose`. A profile whose every speed is the same is
/// that constant speed (the constant-speed result, bit for bit).
///
/// Args:
///     x: the record (1-D, >= 1024 samples; float64 C-contiguous arrays are read without a copy).
///     fs: sample rate, Hz (> 0).
///     geometry: dict with the fields of GEOMETRY.ron, a path to such a file, or its RON text.
///     rpm: speed of the rotating race, rpm (> 0).
///     speed: a speed in rpm (as `rpm`) or "auto": tracked from the record within
///         `speed_range` (lo_rpm, hi_rpm), following shaft order `track_order` (default 1).
///     tacho: a tachometer channel sampled with `x` at `fs`; `ppr` pulses per revolution
///         (default 1), `tacho_level` the trigger level (default: midway between its extremes).
///     speed_profile: a path to a (time_s, speed_rpm) table (.csv or .ron, as
///         `--speed-profile`), or a (time_s, speed_rpm) pair of arrays; time 0 is x[0].
///     samples_per_rev: samples per revolution of the order-domain record (default: chosen so
///         that the demodulation band is neither filtered nor folded).
///     rotating: "inner" (the shaft turns the inner race: CWRU, MFPT) or "outer".
///     mains_hz: mains frequency whose harmonics are known non-fault lines; None: no mains lines.
///     units: "g", "m/s^2", "mm/s" or "m/s": the record's units, for the ISO severity under
///         "severity" (without them it is {"status": "not_computed", "reason": "units unknown: ..."}).
///     machine_group, support: the ISO 10816-3 class of the severity (2, "rigid" by default).
///     return_spectrum: also return the envelope spectrum the bands were read in, under
///         "envelope_spectrum" (frequencies_hz, or orders in the order domain, and amplitude
///         arrays); off by default so that the dict has exactly the fields of
///         `bearing diagnose --format json`.
///     **options: fields of DiagnosisOptions: prewhiten ("cepstrum" | "none"), band
///         ("kurtogram" or (low_hz, high_hz)), envelope ("squared" | "plain"), harmonics,
///         sidebands, slip, slip_consistency, min_band_multiple, kurtogram_max_level,
///         line_false_alarm, fault_false_alarm, min_harmonics, band_search (default True),
///         band_support, raw_envelope,
///         speed_tolerance (a constant speed known within this fraction: refined from the
///         record's shaft lines, or kept with the fault bands widened; the result then holds
///         "speed_estimate").
///
/// Returns:
///     dict with "verdicts" (fault, status, fundamental_hz, measured_hz, harmonics, snr_db,
///     false_alarm_probability, reason, …), "band", "statistics", "record", "frequencies",
///     "options", "severity" and, through a varying speed, "speed", as the JSON of
///     `bearing diagnose`.
///
/// Raises:
///     ValueError: NaN/inf samples, a short record, fs <= 0, rpm <= 0, mains_hz <= 0, an
///         invalid geometry, an unknown option, a band above Nyquist or narrower than the fault
///         lines; no or more than one speed source, a tachometer channel without pulses, a
///         profile that does not increase in time, a record without a ridge to track.
///     TypeError: a bool or a non-number where a number is expected (naming the field).
///     RuntimeError: a signal-processing step failed on valid input.
#[pyfunction]
#[pyo3(signature = (x, fs, geometry, rpm=None, *, speed=None, tacho=None, ppr=None, tacho_level=None, speed_profile=None, speed_range=None, track_order=None, samples_per_rev=None, rotating="inner", mains_hz=None, return_spectrum=false, units=None, machine_group=2, support="rigid", **options))]
#[allow(clippy::too_many_arguments)]
pub fn diagnose<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    fs: &Bound<'py, PyAny>,
    geometry: &Bound<'py, PyAny>,
    rpm: Option<Bound<'py, PyAny>>,
    speed: Option<Bound<'py, PyAny>>,
    tacho: Option<Bound<'py, PyAny>>,
    ppr: Option<Bound<'py, PyAny>>,
    tacho_level: Option<Bound<'py, PyAny>>,
    speed_profile: Option<Bound<'py, PyAny>>,
    speed_range: Option<(Bound<'py, PyAny>, Bound<'py, PyAny>)>,
    track_order: Option<Bound<'py, PyAny>>,
    samples_per_rev: Option<Bound<'py, PyAny>>,
    rotating: &str,
    mains_hz: Option<&Bound<'py, PyAny>>,
    return_spectrum: bool,
    units: Option<&str>,
    machine_group: u8,
    support: &str,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    let units = crate::monitor::units(units)?;
    let class = crate::monitor::class(machine_group, support)?;
    let fs = number(fs, "fs")?;
    let float = |v: f64| pyo3::types::PyFloat::new(py, v).into_any();
    let speed = speed_data(&SpeedArgs {
        rpm,
        speed,
        tacho,
        ppr: ppr.unwrap_or_else(|| pyo3::types::PyInt::new(py, 1).into_any()),
        tacho_level,
        speed_profile,
        speed_range: speed_range.unwrap_or_else(|| (float(60.0), float(6000.0))),
        track_order: track_order.unwrap_or_else(|| float(1.0)),
    })?;
    let samples_per_rev = samples_per_rev
        .filter(|v| !v.is_none())
        .map(|v| size(&v, "samples_per_rev", 4, 1 << 16))
        .transpose()?;
    let mains_hz = mains_hz
        .filter(|m| !m.is_none())
        .map(|m| number(m, "mains_hz"))
        .transpose()?;
    let x = signal(x, "x")?;
    let x = x.as_slice()?;
    let (_, g) = self::geometry(geometry)?;
    let machine = Machine {
        geometry: g,
        speed_rpm: 1.0,
        rotating: self::rotating(rotating)?,
        mains_hz,
    };
    let opts = self::options(options)?;
    let input = speed.input(fs)?;
    let outcome = py_result(core(py, || {
        diagnose_with(
            x,
            fs,
            machine,
            &input,
            &opts,
            samples_per_rev,
            (units, class),
        )
    }))?;
    outcome_dict(py, outcome, return_spectrum)
}

/// The dict of a diagnosis: its fields (and `speed` through a varying speed), `severity`, and
/// with `return_spectrum` the envelope spectrum (its axis `frequencies_hz`, or `orders`).
fn outcome_dict(
    py: Python<'_>,
    outcome: Outcome,
    return_spectrum: bool,
) -> PyResult<Bound<'_, PyAny>> {
    let (out, spectrum) = match outcome {
        Outcome::Constant(d, severity) => {
            let out = to_python(py, &d)?;
            out.set_item("severity", to_python(py, &severity)?)?;
            (out, (d.envelope_spectrum, "frequencies_hz"))
        }
        Outcome::Orders(sd, severity) => {
            let out = to_python(py, &sd)?;
            out.set_item("severity", to_python(py, &severity)?)?;
            (out, (sd.diagnosis.envelope_spectrum, "orders"))
        }
    };
    if return_spectrum {
        let (es, axis) = spectrum;
        let s = PyDict::new(py);
        s.set_item(axis, array(py, es.frequencies_hz()))?;
        s.set_item("amplitude", array(py, es.amplitude))?;
        out.set_item("envelope_spectrum", s)?;
    }
    Ok(out)
}

/// A diagnosis at a constant speed, or through a varying one; with its severity.
enum Outcome {
    Constant(Box<bearing_diagnosis::Diagnosis>, SeverityReport),
    Orders(Box<bearing_diagnosis::SpeedDiagnosis>, SeverityReport),
}

/// The speed resolved and the record diagnosed, as `bearing diagnose` does (no GIL).
fn diagnose_with(
    x: &[f64],
    fs: f64,
    machine: Machine,
    input: &SpeedInput<'_>,
    opts: &DiagnosisOptions,
    samples_per_rev: Option<usize>,
    (units, class): (Option<VibrationUnit>, MachineClass),
) -> Result<Outcome, DiagnosisError> {
    match resolve_speed_for_machine(input, x, fs, &machine, opts)? {
        ResolvedSpeed::Constant { rpm, .. } => {
            let machine = Machine {
                speed_rpm: rpm,
                ..machine
            };
            let severity = SeverityReport::of(x, fs, units, machine.shaft_hz() * 60.0, class);
            let d = lib_diagnose(x, fs, &machine, opts)?;
            Ok(Outcome::Constant(Box::new(d), severity))
        }
        ResolvedSpeed::Varying(v) => {
            let (lo, hi) = v.angle.rate_range_hz(0.0, x.len() as f64 / fs);
            let severity = SeverityReport::of(x, fs, units, 30.0 * (lo + hi), class);
            let sd = diagnose_varying(x, fs, &machine, &v, opts, samples_per_rev)?;
            Ok(Outcome::Orders(Box::new(sd), severity))
        }
    }
}
