//! The sweep's error type.

use std::path::PathBuf;

/// What can go wrong in a sweep; every message names the field, parameter or case at fault.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// The definition is invalid: it does not parse, a grid axis or the analysis is wrong, or a
    /// case's scenario does not validate ([`DefinitionError`] says which part and why).
    #[error(transparent)]
    Definition(#[from] DefinitionError),
    /// A file of the definition could not be read.
    #[error("cannot read {what} {}: {message}", path.display())]
    Read {
        /// What the file is (sweep file, base scenario).
        what: &'static str,
        /// The file.
        path: PathBuf,
        /// The cause.
        message: String,
    },
    /// A case failed while it ran.
    #[error("case {id} ({params}): {message}")]
    Case {
        /// Case id.
        id: usize,
        /// `name=value, ...`.
        params: String,
        /// What went wrong.
        message: String,
        /// Whether the case's settings were refused or the computation failed.
        cause: CaseCause,
    },
    /// The number of worker threads asked for is 0.
    #[error("jobs must be at least 1")]
    NoJobs,
    /// The worker threads could not be started.
    #[error("cannot start the worker threads: {0}")]
    Threads(String),
    /// The planned work is beyond the limits ([`run_with`](super::table::run_with)).
    #[error(transparent)]
    Limit(#[from] bearing_dynamics::limits::LimitError),
    /// The caller's cancellation flag was set while the sweep ran.
    #[error("the sweep was cancelled")]
    Cancelled,
    /// A labelled record or its manifest could not be written or read back
    /// ([`records`](crate::records)).
    #[error("records: {0}")]
    Records(Box<bearing_datasets::DatasetError>),
}

/// What is wrong with a sweep definition ([`SweepError::Definition`]): the variant names the
/// part of the definition at fault (and the field, parameter or case), `message` is the whole text
/// shown to the user.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum DefinitionError {
    /// The text is not a sweep definition: not RON, an unknown or missing field, a wrong type.
    #[error("{message}")]
    Syntax {
        /// The sweep file, when the text was read from one.
        path: Option<PathBuf>,
        /// The message.
        message: String,
    },
    /// The base scenario does not load or validate, or cannot be captured as a tree.
    #[error("{message}")]
    Base {
        /// The message.
        message: String,
    },
    /// A grid axis is invalid: its name, its values or spacing, or its path (on the base
    /// scenario or on another axis's path).
    #[error("{message}")]
    Parameter {
        /// The axis's name, as written.
        name: String,
        /// The message.
        message: String,
    },
    /// The grid has more cases than [`MAX_CASES`](crate::MAX_CASES).
    #[error("{message}")]
    TooManyCases {
        /// The message.
        message: String,
    },
    /// A field of `analysis` is invalid.
    #[error("{message}")]
    Analysis {
        /// The field: `analysis.band`, `analysis.carriers`, or `analysis` (the estimator's).
        field: &'static str,
        /// The message.
        message: String,
    },
    /// `records: true`, but a case's scenario cannot be labelled (its manifest entry is not
    /// valid), or there is no directory to write the records to.
    #[error("{message}")]
    Records {
        /// Case id (0 when no case is at fault).
        id: usize,
        /// The message (it starts with `records:`).
        message: String,
    },
    /// A case's scenario is invalid.
    #[error("{message}")]
    Case {
        /// Case id.
        id: usize,
        /// The message.
        message: String,
    },
}

impl DefinitionError {
    /// The message shown to the user (the same as `to_string()`).
    pub fn message(&self) -> &str {
        match self {
            Self::Syntax { message, .. }
            | Self::Base { message }
            | Self::Parameter { message, .. }
            | Self::TooManyCases { message }
            | Self::Analysis { message, .. }
            | Self::Records { message, .. }
            | Self::Case { message, .. } => message,
        }
    }
}

pub(crate) fn parameter(name: &str, message: String) -> SweepError {
    DefinitionError::Parameter {
        name: name.to_owned(),
        message,
    }
    .into()
}

pub(crate) fn analysis(field: &'static str, message: String) -> SweepError {
    DefinitionError::Analysis { field, message }.into()
}

pub(crate) fn base(message: String) -> SweepError {
    DefinitionError::Base { message }.into()
}

pub(crate) fn too_many_cases(message: String) -> SweepError {
    DefinitionError::TooManyCases { message }.into()
}

/// Why a case failed ([`SweepError::Case`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CaseCause {
    /// The case's settings are refused: an unknown channel, a scenario the simulator cannot
    /// plan, a record the analysis cannot take (too short for its band, say).
    Input,
    /// The computation failed: no static equilibrium, the integrator failed, the run diverged.
    Numerical,
}

impl SweepError {
    /// Whether the error is the input's fault (the definition, a file, a case's settings, the
    /// number of jobs) rather than a failed computation or thread start.
    pub fn is_input(&self) -> bool {
        match self {
            Self::Definition(_) | Self::Read { .. } | Self::NoJobs | Self::Limit(_) => true,
            Self::Case { cause, .. } => *cause == CaseCause::Input,
            Self::Threads(_) | Self::Cancelled | Self::Records(_) => false,
        }
    }
}

/// Result alias of the sweep.
pub type Result<T> = std::result::Result<T, SweepError>;
