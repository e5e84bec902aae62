//! Glue between Python values and the library types: input arrays, library errors, serde values.

use std::cell::Cell;
use std::time::Instant;

use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1, PyUntypedArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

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
            E::Scenario(_) => PyValueError::new_err(self.to_string()),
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
pub fn from_python<T: serde::de::DeserializeOwned>(value: &Bound<'_, PyAny>) -> PyResult<T> {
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
