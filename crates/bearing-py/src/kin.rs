//! Bearing geometry arguments and the characteristic frequencies of bearing-kinematics.

use bearing_kinematics::{Geometry, GeometryFile, RaceSpeeds, RotatingRace};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

use crate::convert::{existing_file, from_python, number, py_result, to_python};

/// RON text, a path or a dict: which one a `str`/path argument is.
pub enum Source {
    /// Text read from this file.
    File(std::path::PathBuf, String),
    /// RON text given inline.
    Text(String),
}

/// Classifies a `str` / `os.PathLike` argument: an existing file, else RON text (anything with
/// a parenthesis), else an error naming the missing file.
pub fn source(value: &Bound<'_, PyAny>, what: &str) -> PyResult<Source> {
    if let Some(path) = existing_file(value)? {
        let text = std::fs::read_to_string(&path).map_err(|e| {
            PyValueError::new_err(format!("cannot read {what} {}: {e}", path.display()))
        })?;
        return Ok(Source::File(path, text));
    }
    if value.cast::<PyString>().is_ok() {
        let s: String = value.extract()?;
        if s.contains('(') {
            return Ok(Source::Text(s));
        }
    }
    let shown = value.str()?.to_string();
    Err(PyValueError::new_err(format!(
        "{what} {shown:?} is neither an existing file nor RON text nor a dict"
    )))
}

/// A bearing from a dict with the fields of `GEOMETRY.ron` (n_balls, ball_diameter_m,
/// pitch_diameter_m, contact_angle_deg — optional in a dict only, 0° when left out —,
/// radial_clearance_m, name), a path to such a file, or its RON text (every field given).
pub fn geometry(value: &Bound<'_, PyAny>) -> PyResult<(GeometryFile, Geometry)> {
    let file: GeometryFile = if value.cast::<PyDict>().is_ok() {
        from_python(value)?
    } else {
        let (origin, text) = match source(value, "geometry")? {
            Source::File(p, t) => (format!("{}: ", p.display()), t),
            Source::Text(t) => (String::new(), t),
        };
        // A geometry file or its text must give every field, the contact angle too, as the
        // CLI's `--bearing FILE` requires (`StrictGeometryFile`); a dict may leave
        // `contact_angle_deg` out (0°, a deep-groove ball bearing), as documented.
        let strict: bearing_kinematics::StrictGeometryFile =
            ron::from_str(bearing_io::strip_bom(&text)).map_err(|e| {
                PyValueError::new_err(format!(
                    "{origin}line {}, column {}: {}",
                    e.span.start.line, e.span.start.col, e.code
                ))
            })?;
        strict.into()
    };
    let g = py_result(file.geometry())?;
    Ok((file, g))
}

/// The race named `name` ("inner" or "outer", case-insensitive).
pub fn rotating(name: &str) -> PyResult<RotatingRace> {
    RotatingRace::from_name(name).ok_or_else(|| {
        PyValueError::new_err(format!(
            "rotating = {name:?}: expected \"inner\" or \"outer\""
        ))
    })
}

/// Kinematic (no-slip) characteristic frequencies of a bearing.
///
/// Formulas (Harris & Kotzalas, Rolling Bearing Analysis, ch. 8), γ = (D_b/D) cos α, the
/// `rotating` race at rpm/60 Hz and the other fixed: cage f_c = ½[f_i(1 − γ) + f_o(1 + γ)],
/// ball spin f_b = (D/2D_b)(1 − γ²)|f_o − f_i|, BPFO = N|f_c − f_o|, BPFI = N|f_c − f_i|,
/// varying compliance N|f_c| (load fixed).
///
/// Args:
///     geometry: dict with n_balls, ball_diameter_m, pitch_diameter_m and optionally
///         contact_angle_deg, radial_clearance_m, name; or a path to a GEOMETRY.ron file; or
///         its RON text.
///     rpm: speed of the rotating race, rpm (finite, > 0; a bool is refused).
///     rotating: "inner" (shaft turns the inner race: CWRU, MFPT) or "outer" (the paper).
///
/// Returns:
///     dict with cage_hz, ball_spin_hz, ball_spin_twice_hz (CWRU's "BSF"), bpfo_hz, bpfi_hz,
///     varying_compliance_hz, reference_hz (the rotating race's rate), "multiples" (each line
///     over reference_hz), speed_rpm, rotating and "bearing" (the geometry as given).
///
/// Raises:
///     ValueError: an invalid geometry (naming the field), rpm <= 0 or not finite, an unknown
///         race.
///     TypeError: a bool or a non-number where a number is expected (naming the field).
#[pyfunction]
#[pyo3(signature = (geometry, rpm, rotating="inner"))]
pub fn frequencies<'py>(
    py: Python<'py>,
    geometry: &Bound<'py, PyAny>,
    rpm: &Bound<'py, PyAny>,
    rotating: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let rpm = number(rpm, "rpm")?;
    let (file, g) = self::geometry(geometry)?;
    let race = self::rotating(rotating)?;
    let speeds = py_result(RaceSpeeds::from_rpm(race, rpm))?;
    if rpm <= 0.0 {
        return Err(PyValueError::new_err(format!(
            "rpm (speed_rpm) must be > 0, got {rpm}: the speed of the rotating race"
        )));
    }
    let f = g.frequencies(&speeds);
    let out = to_python(py, &f)?;
    out.set_item("multiples", to_python(py, &f.multiples())?)?;
    out.set_item("speed_rpm", rpm)?;
    out.set_item("rotating", rotating.to_ascii_lowercase())?;
    out.set_item("bearing", to_python(py, &file)?)?;
    Ok(out)
}
