//! The sweep's error type.

use std::path::PathBuf;

/// What can go wrong in a sweep; every message names the field, parameter or case at fault.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// The definition is invalid: it does not parse, a grid axis or the analysis is wrong, or a
    /// case's scenario does not validate (the message says which and why).
    #[error("{0}")]
    Definition(String),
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
    /// A definition error from any message.
    pub fn definition(message: impl std::fmt::Display) -> Self {
        Self::Definition(message.to_string())
    }

    /// Whether the error is the input's fault (the definition, a file, a case's settings, the
    /// number of jobs) rather than a failed computation or thread start.
    pub fn is_input(&self) -> bool {
        match self {
            Self::Definition(_) | Self::Read { .. } | Self::NoJobs | Self::Limit(_) => true,
            Self::Case { cause, .. } => *cause == CaseCause::Input,
            Self::Threads(_) | Self::Cancelled => false,
        }
    }
}

/// Result alias of the sweep.
pub type Result<T> = std::result::Result<T, SweepError>;
