//! Errors of scenario loading and simulation.

use std::path::Path;

use bearing_faults::FaultError;
use bearing_integrators::IntegrationError;

use crate::equilibrium::EquilibriumError;

/// A scenario could not be read or is invalid. Every variant says where and what.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    /// RON syntax or type error at a position (1-based line and column).
    #[error("{}line {line}, column {column}: {message}", file_prefix(file))]
    Syntax {
        /// File, if read from one.
        file: Option<String>,
        /// Line, 1-based.
        line: usize,
        /// Column, 1-based.
        column: usize,
        /// The parser's message.
        message: String,
    },
    /// A field name that the scenario format does not know.
    #[error(
        "{}line {line}, column {column}: unknown field `{field}`{}; expected one of: {expected}",
        file_prefix(file),
        outer.as_ref().map(|o| format!(" in `{o}`")).unwrap_or_default()
    )]
    UnknownField {
        /// File, if read from one.
        file: Option<String>,
        /// The unknown field.
        field: String,
        /// The struct it appeared in, if known.
        outer: Option<String>,
        /// The accepted fields.
        expected: String,
        /// Line, 1-based.
        line: usize,
        /// Column, 1-based.
        column: usize,
    },
    /// A field has an invalid value.
    #[error("{}invalid `{field}`: {message}", file_prefix(file))]
    Invalid {
        /// File, if read from one.
        file: Option<String>,
        /// Path of the field, e.g. `mass_kg`, `faults[0].balls`, `integrator.dt`.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// The file could not be read.
    #[error("cannot read scenario file {path}: {message}")]
    Io {
        /// The path.
        path: String,
        /// The OS error.
        message: String,
    },
}

/// Longest excerpt of an input that an error message quotes, characters (owned by bearing-io).
pub const MAX_EXCERPT_CHARS: usize = bearing_io::MAX_EXCERPT_CHARS;

/// A piece of user text (a name, a path, a value) as messages quote it: control characters
/// escaped and cut to [`MAX_EXCERPT_CHARS`] characters, `...` marking the cut. The one excerpt
/// rule of the workspace, owned by [`bearing_io::excerpt`] (`'` is kept, `"` and `\` escaped);
/// re-exported here for the crates above that report scenario errors.
pub fn excerpt(s: &str) -> String {
    bearing_io::excerpt(s)
}

/// A parser message made safe to print: control characters escaped, every excerpt between
/// backticks or double quotes cut to [`MAX_EXCERPT_CHARS`] characters, the whole message to 240.
pub fn sanitize_message(message: &str) -> String {
    bearing_io::ron_text::sanitize_message(message)
}

/// `text` without a leading UTF-8 byte-order mark (U+FEFF), which ron does not accept: every RON
/// reading entry point (scenarios, sweep definitions) calls it first, so that a file saved "with
/// BOM" reads like the same file without it.
pub fn strip_bom(text: &str) -> &str {
    bearing_io::strip_bom(text)
}

/// Refuses a text that cannot be a RON value: after whitespace and comments it must open with
/// `(`, `#![enable(...)]` or a struct name followed by `(`. The error quotes nothing of the
/// input (a file given by mistake, say `/etc/shadow`, is not echoed).
pub fn check_looks_like_ron(text: &str) -> Result<(), ScenarioError> {
    match bearing_io::ron_text::not_ron_at(text) {
        None => Ok(()),
        Some((line, column)) => Err(ScenarioError::Syntax {
            file: None,
            line,
            column,
            message: bearing_io::ron_text::NOT_RON_MESSAGE.into(),
        }),
    }
}

/// How a field check run while deserialising (the scenario's geometry) words its error, so that
/// [`ScenarioError::from_ron`] turns it into [`ScenarioError::Invalid`] naming the field:
/// ``invalid `FIELD`: MESSAGE``.
pub(crate) const FIELD_ERROR_PREFIX: &str = "invalid `";

fn file_prefix(file: &Option<String>) -> String {
    file.as_ref().map(|f| format!("{f}: ")).unwrap_or_default()
}

impl ScenarioError {
    pub(crate) fn invalid(field: impl Into<String>, message: impl Into<String>) -> Self {
        ScenarioError::Invalid {
            file: None,
            field: field.into(),
            message: message.into(),
        }
    }

    pub(crate) fn from_fault(e: FaultError) -> Self {
        match e {
            FaultError::InvalidField { field, message } => ScenarioError::invalid(field, message),
        }
    }

    pub(crate) fn from_integrator(e: &IntegrationError) -> Self {
        match e {
            IntegrationError::InvalidSetting { field, reason } => {
                ScenarioError::invalid(format!("integrator.{field}"), reason.clone())
            }
            other => ScenarioError::invalid("integrator", other.to_string()),
        }
    }

    pub(crate) fn from_ron(e: ron::error::SpannedError) -> Self {
        let line = e.span.start.line;
        let column = e.span.start.col;
        match e.code {
            ron::Error::NoSuchStructField {
                expected,
                found,
                outer,
            } => ScenarioError::UnknownField {
                file: None,
                field: sanitize_message(&found),
                outer,
                expected: expected.join(", "),
                line,
                column,
            },
            ron::Error::Message(m) if m.starts_with(FIELD_ERROR_PREFIX) => {
                let rest = &m[FIELD_ERROR_PREFIX.len()..];
                match rest.split_once("`: ") {
                    Some((field, message)) => ScenarioError::invalid(field, message),
                    None => ScenarioError::invalid("scenario", sanitize_message(&m)),
                }
            }
            code => ScenarioError::Syntax {
                file: None,
                line,
                column,
                message: sanitize_message(&code.to_string()),
            },
        }
    }

    pub(crate) fn in_file(self, path: &Path) -> Self {
        let p = Some(path.display().to_string());
        match self {
            ScenarioError::Syntax {
                line,
                column,
                message,
                ..
            } => ScenarioError::Syntax {
                file: p,
                line,
                column,
                message,
            },
            ScenarioError::UnknownField {
                field,
                outer,
                expected,
                line,
                column,
                ..
            } => ScenarioError::UnknownField {
                file: p,
                field,
                outer,
                expected,
                line,
                column,
            },
            ScenarioError::Invalid { field, message, .. } => ScenarioError::Invalid {
                file: p,
                field,
                message,
            },
            io @ ScenarioError::Io { .. } => io,
        }
    }
}

/// A simulation failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimulationError {
    /// The scenario is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// No static equilibrium for the initial state.
    #[error(transparent)]
    Equilibrium(#[from] EquilibriumError),
    /// The integrator failed. (Not a `source`: the message already includes it, so an error
    /// chain printed with its causes does not repeat it.)
    #[error("integration failed: {0}")]
    Integration(IntegrationError),
    /// The measurement chain refused the record.
    #[error(transparent)]
    Measurement(Box<crate::measurement::MeasurementError>),
}

impl From<IntegrationError> for SimulationError {
    fn from(e: IntegrationError) -> Self {
        SimulationError::Integration(e)
    }
}
