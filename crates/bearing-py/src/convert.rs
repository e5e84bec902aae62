//! Glue between Python values and the library types: input arrays, library errors, serde values.

use std::cell::Cell;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1, PyUntypedArrayMethods};
use pyo3::exceptions::{PyOverflowError, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyTuple};

thread_local! {
    /// Seconds spent in the last library call of this thread (see `_last_core_seconds`).
    static LAST_CORE_S: Cell<f64> = const { Cell::new(f64::NAN) };
}

/// Runs `work` with the GIL released and records its duration for `_last_core_seconds`.
pub fn core<T, F>(py: Python<'_>, work: F) -> T
where
    F: FnOnce() -> T + Send,
    T: Send,
{
    py.detach(|| {
        let started = Instant::now();
        let out = work();
        LAST_CORE_S.with(|c| c.set(started.elapsed().as_secs_f64()));
        out
    })
}

/// How often a long call looks for signals (Ctrl-C) while it waits for its worker thread.
const SIGNAL_POLL: Duration = Duration::from_millis(20);

/// Stack of the worker thread of [`core_interruptible`] (that of a main thread).
const WORKER_STACK_BYTES: usize = 8 << 20;

/// Runs `work` on a worker thread with the GIL released, and while it runs looks for signals
/// every 20 ms on the calling thread (the GIL taken back briefly): when a handler raises (Ctrl-C:
/// `KeyboardInterrupt`), `work`'s cancellation flag is set, the worker is waited for (it polls
/// the flag every few thousand steps) and the handler's exception is returned. A panic of the
/// worker becomes a `RuntimeError`. Records the duration for `_last_core_seconds`.
pub fn core_interruptible<T, F>(py: Python<'_>, work: F) -> PyResult<T>
where
    F: FnOnce(&AtomicBool) -> T + Send,
    T: Send,
{
    let cancel = AtomicBool::new(false);
    let started = Instant::now();
    let out = std::thread::scope(|scope| {
        let (tx, rx) = std::sync::mpsc::channel::<()>();
        let flag = &cancel;
        let worker = std::thread::Builder::new()
            .name("bearing-core".into())
            .stack_size(WORKER_STACK_BYTES)
            .spawn_scoped(scope, move || {
                let out = work(flag);
                // The receiver may be gone; nothing to tell then.
                let _ = tx.send(());
                out
            })
            .map_err(|e| PyRuntimeError::new_err(format!("cannot start a worker thread: {e}")))?;
        let mut interrupted = None;
        let mut rx = rx;
        loop {
            // The receiver moves into the GIL-free closure and back (it is Send, not Sync).
            let (back, got) = py.detach(move || {
                let got = rx.recv_timeout(SIGNAL_POLL);
                (rx, got)
            });
            rx = back;
            // `Err(Timeout)` only: a sent value or a hung-up sender (a panic) both mean done.
            if !matches!(got, Err(std::sync::mpsc::RecvTimeoutError::Timeout)) {
                break;
            }
            if let Err(e) = py.check_signals() {
                cancel.store(true, Ordering::Relaxed);
                interrupted = Some(e);
                break;
            }
        }
        let joined = py.detach(|| worker.join());
        if let Some(e) = interrupted {
            return Err(e);
        }
        joined.map_err(|_| {
            PyRuntimeError::new_err("the computation panicked (a bug: please report it)")
        })
    });
    LAST_CORE_S.with(|c| c.set(started.elapsed().as_secs_f64()));
    out
}

/// Duration of the last library call of the calling thread, s (NaN before the first call).
#[pyfunction]
pub fn _last_core_seconds() -> f64 {
    LAST_CORE_S.with(Cell::get)
}

/// A 1-D signal as a read-only float64 view. A C-contiguous float64 ndarray is borrowed as it is
/// (no copy); anything else numpy can read as real numbers (other dtypes, lists, strided views)
/// is converted to a new C-contiguous float64 array first.
pub fn signal<'py>(x: &Bound<'py, PyAny>, name: &str) -> PyResult<PyReadonlyArray1<'py, f64>> {
    if let Ok(a) = x.cast::<PyArray1<f64>>() {
        if a.is_c_contiguous() {
            return Ok(a.readonly());
        }
    }
    let py = x.py();
    let np = py.import("numpy")?;
    let a = np.call_method1("asarray", (x,))?;
    let dtype = a.getattr("dtype")?;
    let kind: String = dtype.getattr("kind")?.extract()?;
    if !matches!(kind.as_str(), "b" | "i" | "u" | "f") {
        return Err(PyTypeError::new_err(format!(
            "`{name}` must hold real numbers, got dtype {}",
            dtype.str()?
        )));
    }
    let ndim: usize = a.getattr("ndim")?.extract()?;
    if ndim != 1 {
        let shape = a.getattr("shape")?.str()?.to_string();
        return Err(PyValueError::new_err(format!(
            "`{name}` must be a 1-D array, got shape {shape}"
        )));
    }
    let kwargs = PyDict::new(py);
    kwargs.set_item("dtype", np.getattr("float64")?)?;
    let c = np.call_method("ascontiguousarray", (a,), Some(&kwargs))?;
    Ok(c.cast_into::<PyArray1<f64>>()?.readonly())
}

/// Whether `v` is a Python or numpy bool.
fn is_bool(v: &Bound<'_, PyAny>) -> bool {
    v.is_instance_of::<PyBool>()
        || v.get_type()
            .name()
            .is_ok_and(|n| n == "bool" || n == "bool_")
}

/// A real-number argument `name`: an int or float (or numpy scalar), not a bool (`TypeError`).
pub fn number(v: &Bound<'_, PyAny>, name: &str) -> PyResult<f64> {
    if is_bool(v) {
        return Err(PyTypeError::new_err(format!(
            "{name} must be a number, got a bool ({})",
            v.repr()?
        )));
    }
    v.extract::<f64>().map_err(|_| {
        let t = v
            .get_type()
            .name()
            .map_or_else(|_| "?".to_string(), |n| n.to_string());
        PyTypeError::new_err(format!("{name} must be a number, got {t}"))
    })
}

/// A finite real-number argument `name` (`ValueError` for NaN and ±inf).
pub fn finite(v: &Bound<'_, PyAny>, name: &str) -> PyResult<f64> {
    let x = number(v, name)?;
    if !x.is_finite() {
        return Err(PyValueError::new_err(format!(
            "{name} must be finite, got {x}"
        )));
    }
    Ok(x)
}

/// A finite, strictly positive argument `name` (a speed or a rate).
pub fn positive(v: &Bound<'_, PyAny>, name: &str) -> PyResult<f64> {
    let x = finite(v, name)?;
    if x <= 0.0 {
        return Err(PyValueError::new_err(format!(
            "{name} must be > 0, got {x}"
        )));
    }
    Ok(x)
}

/// A whole-number argument `name` in `min..=max`: an int (or numpy integer), not a bool or a
/// float (`TypeError`); outside the range a `ValueError` naming the keyword and the bound.
pub fn count(v: &Bound<'_, PyAny>, name: &str, min: u64, max: u64) -> PyResult<u64> {
    if is_bool(v) || v.is_instance_of::<PyFloat>() {
        let t = v
            .get_type()
            .name()
            .map_or_else(|_| "?".to_string(), |n| n.to_string());
        return Err(PyTypeError::new_err(format!(
            "{name} must be an int, got {t} {}",
            v.repr()?
        )));
    }
    let shown = || v.repr().map_or_else(|_| "?".to_string(), |r| r.to_string());
    let n: i128 = match v.extract::<i128>() {
        Ok(n) => n,
        Err(e) if e.is_instance_of::<PyOverflowError>(v.py()) => {
            return Err(PyValueError::new_err(format!(
                "{name} = {} is out of range {min}..={max}",
                shown()
            )))
        }
        Err(_) => {
            let t = v
                .get_type()
                .name()
                .map_or_else(|_| "?".to_string(), |n| n.to_string());
            return Err(PyTypeError::new_err(format!(
                "{name} must be an int, got {t}"
            )));
        }
    };
    if n < i128::from(min) {
        return Err(PyValueError::new_err(format!(
            "{name} must be at least {min}, got {n}"
        )));
    }
    if n > i128::from(max) {
        return Err(PyValueError::new_err(format!(
            "{name} = {n} is above the limit of {max}"
        )));
    }
    Ok(n as u64)
}

/// [`count`] as a `usize`.
pub fn size(v: &Bound<'_, PyAny>, name: &str, min: usize, max: usize) -> PyResult<usize> {
    // usize is at most 64 bits on every target the package builds for.
    Ok(count(v, name, min as u64, max as u64)? as usize)
}

/// An optional [`size`] (`None` stays `None`).
pub fn size_opt(
    v: Option<&Bound<'_, PyAny>>,
    name: &str,
    min: usize,
    max: usize,
) -> PyResult<Option<usize>> {
    v.filter(|v| !v.is_none())
        .map(|v| size(v, name, min, max))
        .transpose()
}

/// Largest `segment_len` / `overlap` a keyword may give: 2^28 points (each float64 buffer of
/// that length is 2 GB; the library also bounds a segment by the record's length).
pub const MAX_FFT_LEN: usize = 1 << 28;

/// A library error as `ValueError` (the input is wrong) or `RuntimeError` (the computation
/// failed), with the library's message.
pub trait ToPyErr {
    /// The Python exception.
    fn to_py(&self) -> PyErr;
}

impl ToPyErr for bearing_signal::SignalError {
    fn to_py(&self) -> PyErr {
        use bearing_signal::SignalError as E;
        match self {
            E::SingularFit { .. } | E::Fft(_) => PyRuntimeError::new_err(self.to_string()),
            _ => PyValueError::new_err(self.to_string()),
        }
    }
}

impl ToPyErr for bearing_dynamics::ScenarioError {
    fn to_py(&self) -> PyErr {
        PyValueError::new_err(self.to_string())
    }
}

impl ToPyErr for bearing_dynamics::SimulationError {
    fn to_py(&self) -> PyErr {
        use bearing_dynamics::SimulationError as E;
        match self {
            E::Scenario(_) | E::Measurement(_) => PyValueError::new_err(self.to_string()),
            E::Equilibrium(_) | E::Integration(_) => PyRuntimeError::new_err(self.to_string()),
        }
    }
}

impl ToPyErr for bearing_dynamics::ChannelError {
    fn to_py(&self) -> PyErr {
        PyValueError::new_err(self.to_string())
    }
}

impl ToPyErr for bearing_kinematics::GeometryError {
    fn to_py(&self) -> PyErr {
        PyValueError::new_err(format!("invalid bearing geometry: {self}"))
    }
}

impl ToPyErr for bearing_kinematics::SpeedError {
    fn to_py(&self) -> PyErr {
        PyValueError::new_err(self.to_string())
    }
}

/// `result.map_err(ToPyErr::to_py)`.
pub fn py_result<T, E: ToPyErr>(r: Result<T, E>) -> PyResult<T> {
    r.map_err(|e| e.to_py())
}

/// A serde value as plain Python objects (dicts, lists, floats, ints, strings, None).
pub fn to_python<'py, T: serde::Serialize + ?Sized>(
    py: Python<'py>,
    value: &T,
) -> PyResult<Bound<'py, PyAny>> {
    pythonize::pythonize(py, value).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// A Python value (dict, list, …) as a serde-deserialisable library type; errors name the path
/// of the offending field (`faults[0].CageFriction.balls: …`).
///
/// A bool where the type has a number (`n_balls=True`) is a `TypeError` naming the field: the
/// parsed value is turned back into Python and every bool given is compared with what it became.
pub fn from_python<T: serde::de::DeserializeOwned + serde::Serialize>(
    value: &Bound<'_, PyAny>,
) -> PyResult<T> {
    let parsed: T = deserialize(value)?;
    refuse_bool_numbers(value, &to_python(value.py(), &parsed)?, "")?;
    Ok(parsed)
}

/// [`from_python`] for a type that cannot be turned back into Python (no bool check: the caller
/// checks the parts it can with [`refuse_bool_numbers`]).
pub fn deserialize<T: serde::de::DeserializeOwned>(value: &Bound<'_, PyAny>) -> PyResult<T> {
    let mut de = pythonize::Depythonizer::from_object(value);
    serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        let msg = inner.to_string();
        PyValueError::new_err(if path == "." {
            msg
        } else {
            format!("{path}: {msg}")
        })
    })
}

/// `TypeError` where `given` holds a bool and `parsed` (the same value after the library read
/// it) a number at the same place; `path` is the place so far (`faults[0].ConstantLoad`).
pub fn refuse_bool_numbers(
    given: &Bound<'_, PyAny>,
    parsed: &Bound<'_, PyAny>,
    path: &str,
) -> PyResult<()> {
    if is_bool(given) {
        if !is_bool(parsed)
            && (parsed.is_instance_of::<PyInt>() || parsed.is_instance_of::<PyFloat>())
        {
            let at = if path.is_empty() { "the value" } else { path };
            return Err(PyTypeError::new_err(format!(
                "{at} must be a number, got a bool ({})",
                given.repr()?
            )));
        }
        return Ok(());
    }
    if let (Ok(g), Ok(p)) = (given.cast::<PyDict>(), parsed.cast::<PyDict>()) {
        for (k, gv) in g.iter() {
            if let Some(pv) = p.get_item(&k)? {
                let key = k.str()?.to_string();
                let sub = if path.is_empty() {
                    key
                } else {
                    format!("{path}.{key}")
                };
                refuse_bool_numbers(&gv, &pv, &sub)?;
            }
        }
        return Ok(());
    }
    let seq = |v: &Bound<'_, PyAny>| v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>();
    if seq(given) && seq(parsed) && given.len()? == parsed.len()? {
        for (i, (gv, pv)) in given.try_iter()?.zip(parsed.try_iter()?).enumerate() {
            refuse_bool_numbers(&gv?, &pv?, &format!("{path}[{i}]"))?;
        }
    }
    Ok(())
}

/// A `Vec<f64>` as a numpy array that takes the vector's buffer over (no copy).
pub fn array<'py>(py: Python<'py>, v: Vec<f64>) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_vec(py, v)
}

/// Reads a path argument (`str` or `os.PathLike`) if it names an existing file.
pub fn existing_file(value: &Bound<'_, PyAny>) -> PyResult<Option<std::path::PathBuf>> {
    let Ok(path) = value.extract::<std::path::PathBuf>() else {
        return Ok(None);
    };
    Ok(path.is_file().then_some(path))
}
