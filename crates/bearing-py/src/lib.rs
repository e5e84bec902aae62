//! Python bindings of the bearing-dynamics workspace: `import bearing_dynamics`.
//!
//! # Guide
//!
//! This crate is the extension module `bearing_dynamics._core` of the Python distribution
//! `bearing-dynamics` (built by maturin from `pyproject.toml` beside this file; the Python
//! package in `python/bearing_dynamics/` re-exports it and ships the type stubs). It has no
//! numerics of its own: every function converts its arguments, calls the library crate that
//! owns the concept, and converts the result.
//!
//! | Python | library call |
//! |---|---|
//! | `simulate(scenario, *, duration_s, integrator, channels, max_steps, max_bytes)` | [`bearing_dynamics::limits::check`], [`bearing_dynamics::simulate_channels_cancellable`] |
//! | `frequencies(geometry, rpm, rotating)` | [`bearing_kinematics::Geometry::frequencies`] |
//! | `spectrum`, `envelope_spectrum`, `welch_psd` | [`bearing_signal::amplitude_spectrum`], [`bearing_signal::envelope_spectrum`], [`bearing_signal::welch_psd`] |
//! | `kurtogram(x, fs, max_level)` | [`bearing_signal::fast_kurtogram`] |
//! | `bandpass(x, fs, lo, hi, order)` | [`bearing_signal::bandpass_zero_phase`] |
//! | `diagnose(x, fs, geometry, rpm, *, speed, tacho, ppr, speed_profile, **options)` | [`bearing_diagnosis::diagnose`]; a varying speed: [`bearing_diagnosis::resolve_speed`], [`bearing_diagnosis::diagnose_varying`] |
//! | `sweep(definition, *, jobs, max_steps, max_bytes)` | [`bearing_sweep::run_with`] |
//!
//! Conventions: input signals that are float64, 1-D and C-contiguous are borrowed without a copy
//! (others are converted by `numpy.ascontiguousarray(x, dtype=float64)`; a non-real dtype is a
//! `TypeError`, another shape a `ValueError`); output arrays take over the library's buffers
//! (no copy); the GIL is released while the library works; library errors become `ValueError`
//! (bad input) or `RuntimeError` (the computation failed) with the library's message.
//!
//! Hostile input: numbers are refused when they are bools (`TypeError`), speeds and rates when
//! not finite and > 0, sizes taken from keywords (`n_fft`, `segment_len`, `max_level`, `order`,
//! `jobs`, …) outside their range (`ValueError` naming the keyword); `simulate` and `sweep` plan
//! their work first and refuse what is beyond `max_steps` / `max_bytes` (the CLI's planner and
//! defaults, [`bearing_dynamics::limits`]). `simulate` and `sweep` run on a worker thread while
//! the calling thread looks for signals every 20 ms: Ctrl-C raises `KeyboardInterrupt` promptly.
//!
//! While a call runs with the GIL released, another Python thread must not write into the
//! input array (it is read in place).
//!
//! # Example (Python)
//!
//! ```text
//! import numpy as np, bearing_dynamics as bd
//! fs = 10_000.0
//! t = np.arange(10_000) / fs
//! x = (1 + 0.3 * np.cos(2 * np.pi * 50 * t)) * np.cos(2 * np.pi * 2000 * t)
//! f, a = bd.envelope_spectrum(x, fs)
//! assert abs(f[a.argmax()] - 50.0) < 1e-9 and abs(a.max() - 0.3) < 1e-9
//! ```
//!
//! The pytest suite in `tests/` runs this and checks every function against the CLI and
//! independent numpy computations (`.ci/python-test`).

mod convert;
mod diag;
mod kin;
mod monitor;
mod signal;
mod sim;
mod sweep;

use pyo3::prelude::*;

/// The extension module `bearing_dynamics._core`.
#[pymodule]
#[pyo3(name = "_core")]
fn bearing_py(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // numpy's C API now, at import, where a failure is an ImportError: rust-numpy loads it
    // lazily at the first array otherwise, and panics if that import fails (a pending
    // KeyboardInterrupt, say).
    m.py().import("numpy")?;
    let _ = numpy::PyArray1::<f64>::zeros(m.py(), 0, false);
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(sim::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(kin::frequencies, m)?)?;
    m.add_function(wrap_pyfunction!(diag::diagnose, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(monitor::severity, m)?)?;
    m.add_function(wrap_pyfunction!(monitor::trend, m)?)?;
    m.add_function(wrap_pyfunction!(signal::spectrum, m)?)?;
    m.add_function(wrap_pyfunction!(signal::envelope_spectrum, m)?)?;
    m.add_function(wrap_pyfunction!(signal::welch_psd, m)?)?;
    m.add_function(wrap_pyfunction!(signal::kurtogram, m)?)?;
    m.add_function(wrap_pyfunction!(signal::bandpass, m)?)?;
    m.add_function(wrap_pyfunction!(convert::_last_core_seconds, m)?)?;
    Ok(())
}
