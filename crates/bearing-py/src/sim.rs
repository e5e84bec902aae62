//! `simulate`: a bearing-dynamics scenario run, its channels as numpy arrays and its metadata.

use bearing_dynamics::limits::{self, Limits, Spelling, Work};
use bearing_dynamics::{
    simulate_channels_cancellable, Channel, ChannelRecord, IntegratorKind, Scenario,
};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::convert::{
    array, core_interruptible, count, from_python, positive, py_result, to_python,
};
use crate::kin::{source, Source};

/// The scenario of a `simulate` argument: RON text, a path to a RON file, or a dict.
fn scenario(value: &Bound<'_, PyAny>) -> PyResult<Scenario> {
    if value.cast::<PyDict>().is_ok() {
        let s: Scenario = from_python(value)?;
        py_result(s.validate())?;
        return Ok(s);
    }
    match source(value, "scenario")? {
        Source::File(path, _) => py_result(Scenario::from_ron_file(path)),
        Source::Text(text) => py_result(Scenario::from_ron_str(&text)),
    }
}

/// "newmark" or "rk45" (case-insensitive).
fn integrator_kind(name: &str) -> PyResult<IntegratorKind> {
    [IntegratorKind::Newmark, IntegratorKind::Rk45]
        .into_iter()
        .find(|k| format!("{k:?}").eq_ignore_ascii_case(name))
        .ok_or_else(|| {
            PyValueError::new_err(format!(
                "integrator = {name:?}: expected \"newmark\" or \"rk45\""
            ))
        })
}

/// The fields of the `OUT.meta.ron` sidecar of `bearing simulate` as a dict.
fn metadata<'py>(
    py: Python<'py>,
    scenario: &Scenario,
    record: &ChannelRecord,
    seconds: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let m = PyDict::new(py);
    let s = &record.summary;
    m.set_item("sample_rate_hz", scenario.output_rate_hz)?;
    m.set_item("samples", s.stats.samples)?;
    m.set_item("record_start_s", s.plan.record_start_s)?;
    m.set_item("record_end_s", s.plan.record_end_s)?;
    let channels = PyList::empty(py);
    for c in &record.channels {
        let d = PyDict::new(py);
        d.set_item("name", c.name())?;
        d.set_item("unit", c.unit())?;
        d.set_item("description", c.description())?;
        channels.append(d)?;
    }
    m.set_item("channels", channels)?;
    let f = &s.frequencies;
    let fr = PyDict::new(py);
    fr.set_item("cage", f.cage_hz)?;
    fr.set_item("ball_spin", f.ball_spin_hz)?;
    fr.set_item("ball_spin_twice", f.ball_spin_twice_hz)?;
    fr.set_item("bpfo", f.bpfo_hz)?;
    fr.set_item("bpfi", f.bpfi_hz)?;
    fr.set_item("varying_compliance", f.varying_compliance_hz)?;
    m.set_item("frequencies_hz", fr)?;
    let st = &s.stats;
    let run = PyDict::new(py);
    run.set_item("integrator", format!("{:?}", st.integrator))?;
    run.set_item("steps", st.steps)?;
    run.set_item("rejected_steps", st.rejected_steps)?;
    run.set_item("newton_iterations", st.newton_iterations)?;
    run.set_item("max_newton_iterations", st.max_newton_iterations)?;
    run.set_item("evaluations", st.evaluations)?;
    run.set_item("breakpoints", st.breakpoints)?;
    run.set_item("equilibrium_iterations", st.equilibrium_iterations)?;
    run.set_item("equilibrium_residual_n", st.equilibrium_residual_n)?;
    run.set_item("wall_time_s", seconds)?;
    m.set_item("run", run)?;
    m.set_item("initial_x_m", (s.initial_x_m[0], s.initial_x_m[1]))?;
    m.set_item("theta0_rad", s.theta0_rad)?;
    let v = env!("CARGO_PKG_VERSION");
    let versions = PyDict::new(py);
    for k in [
        "bearing_py",
        "bearing_dynamics",
        "bearing_signal",
        "bearing_kinematics",
    ] {
        versions.set_item(k, v)?;
    }
    m.set_item("versions", versions)?;
    m.set_item("scenario", to_python(py, scenario)?)?;
    Ok(m)
}

/// The limits of a call from its `max_steps` / `max_bytes` keywords (the CLI's defaults).
pub fn limits(
    max_steps: Option<&Bound<'_, PyAny>>,
    max_bytes: Option<&Bound<'_, PyAny>>,
) -> PyResult<Limits> {
    let d = Limits::default();
    let get = |v: Option<&Bound<'_, PyAny>>, name, default| {
        v.filter(|v| !v.is_none())
            .map_or(Ok(default), |v| count(v, name, 0, u64::MAX))
    };
    Ok(Limits {
        max_steps: get(max_steps, "max_steps", d.max_steps)?,
        max_bytes: get(max_bytes, "max_bytes", d.max_bytes)?,
    })
}

/// Refuses a run beyond `limits` before it starts: its planned steps, and the bytes of the
/// arrays it would return (samples × channels × 8).
fn check_plan(s: &Scenario, channels: usize, limits: &Limits) -> PyResult<()> {
    let plan = py_result(s.plan())?;
    let cost = limits::cost(s, &plan);
    let bytes = limits::array_bytes(cost.samples, channels as u64);
    let work = Work::new("the simulation", &cost, bytes);
    limits::check(&work, limits, &Spelling::PYTHON)
        .map_err(|e| PyValueError::new_err(e.to_string()))
}

/// Runs a bearing-dynamics scenario (the GIL is released while it runs; Ctrl-C stops it within
/// a few tens of ms with `KeyboardInterrupt`).
///
/// The work is planned before it starts, as `bearing simulate` does: a run that needs more than
/// `max_steps` integration steps, or whose returned arrays would take more than `max_bytes`
/// bytes of memory (samples × channels × 8; the CLI counts the bytes of its output file
/// instead), is refused with a ValueError giving the estimate and the keyword to raise.
///
/// Args:
///     scenario: RON text, a path to a scenario file (fixtures/scenarios/*.ron), or a dict with
///         the Scenario's fields (omitted fields take their defaults; enums as in RON, e.g.
///         {"integrator": {"Rk45": {}}, "faults": [{"ConstantLoad": {"fx_n": 5.0, "fy_n": 0.0}}]}).
///     duration_s: override the recorded duration, s (after the transient; > 0).
///     integrator: "newmark" or "rk45" to switch integrator (default settings of the new one).
///     channels: names to keep, in order: t, x, y, vx, vy, ax, ay, q1..qN (contact force of
///         ball j, turns on ball-force recording); default ["t", "ax", "ay"] as the CLI.
///     max_steps: largest number of integration steps (default 1e10, as `--max-steps`).
///     max_bytes: largest size of the returned arrays in memory, bytes (default 8e9, as
///         `--max-bytes`).
///
/// Returns:
///     dict with "signals" (channel name → float64 array) and the fields of the OUT.meta.ron
///     sidecar of `bearing simulate`: sample_rate_hz, samples, record_start_s, record_end_s,
///     channels (name, unit, description), frequencies_hz (cage, ball_spin, ball_spin_twice,
///     bpfo, bpfi, varying_compliance), run (integrator, steps, rejected_steps,
///     newton_iterations, …, wall_time_s of the Rust core), initial_x_m, theta0_rad, versions and
///     the effective scenario as a dict.
///
/// Raises:
///     ValueError: RON syntax (line, column), an unknown field, an invalid value (naming the
///         field), an unknown channel, work beyond max_steps / max_bytes.
///     TypeError: a bool or a non-number where a number is expected (naming the field).
///     RuntimeError: no static equilibrium, the integrator failed, or the run diverged.
///     KeyboardInterrupt: Ctrl-C during the run.
#[pyfunction]
#[pyo3(
    signature = (scenario, *, duration_s=None, integrator=None, channels=None, max_steps=None, max_bytes=None),
    text_signature = "(scenario, *, duration_s=None, integrator=None, channels=None, max_steps=10000000000, max_bytes=8000000000)"
)]
#[allow(clippy::too_many_arguments)]
pub fn simulate<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    duration_s: Option<&Bound<'py, PyAny>>,
    integrator: Option<&str>,
    channels: Option<Vec<String>>,
    max_steps: Option<&Bound<'py, PyAny>>,
    max_bytes: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let limits = self::limits(max_steps, max_bytes)?;
    let mut s = self::scenario(scenario)?;
    if let Some(d) = duration_s.filter(|d| !d.is_none()) {
        s.duration_s = positive(d, "duration_s")?;
    }
    if let Some(name) = integrator {
        s.set_integrator_kind(integrator_kind(name)?);
    }
    py_result(s.validate())?;
    let names = channels.unwrap_or_else(|| Channel::DEFAULT.iter().map(Channel::name).collect());
    let chosen = py_result(Channel::parse_list(&names, &mut s))?;
    check_plan(&s, chosen.len(), &limits)?;
    let started = std::time::Instant::now();
    let record = core_interruptible(py, |cancel| {
        simulate_channels_cancellable(&s, &chosen, |_| {}, cancel)
    })?;
    let record = py_result(record)?;
    let seconds = started.elapsed().as_secs_f64();
    if let Some((c, i, v)) = record.first_non_finite() {
        return Err(PyRuntimeError::new_err(format!(
            "the simulation diverged: channel {} is {v} at sample {i}",
            c.name()
        )));
    }
    let out = metadata(py, &s, &record, seconds)?;
    let signals = PyDict::new(py);
    for (c, col) in record.channels.iter().zip(record.columns) {
        signals.set_item(c.name(), array(py, col))?;
    }
    out.set_item("signals", signals)?;
    Ok(out)
}
