//! The crate's error type.

use std::path::PathBuf;

/// Everything that can go wrong while running experiments and writing their outputs.
#[derive(Debug, thiserror::Error)]
pub enum ValidationError {
    /// Reading or writing a file failed.
    #[error("i/o on {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// Writing an output failed.
    #[error(transparent)]
    Output(#[from] crate::io::OutputError),
    /// An input could not be read (it names the file and what is wrong).
    #[error(transparent)]
    Read(#[from] bearing_io::ReadError),
    /// A RON document did not parse.
    #[error("parsing {path}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// What the parser said.
        message: String,
    },
    /// Serialising a value failed.
    #[error("serialising {what}: {message}")]
    Serialize {
        /// What was serialised.
        what: String,
        /// What the serialiser said.
        message: String,
    },
    /// A set of records (manifest, record file) is not valid.
    #[error(transparent)]
    Dataset(#[from] bearing_datasets::DatasetError),
    /// Rendering a figure failed.
    #[error("rendering a figure: {0}")]
    Plot(#[from] bearing_plot::PlotError),
    /// A simulation failed.
    #[error(transparent)]
    Simulation(#[from] crate::simulate::SimError),
    /// A signal-analysis step failed.
    #[error("analysis `{step}`: {message}")]
    Analysis {
        /// The step.
        step: String,
        /// What went wrong.
        message: String,
    },
    /// A configuration value is invalid.
    #[error("configuration field `{field}`: {message}")]
    Config {
        /// The field.
        field: String,
        /// What is wrong with it.
        message: String,
    },
    /// An experiment id given by the user does not exist.
    #[error("unknown experiment `{0}` (known: {1})")]
    UnknownExperiment(String, String),
    /// A measured recording could not be loaded.
    #[error("recording `{id}`: {message}")]
    Recording {
        /// Record id from the manifest.
        id: String,
        /// What went wrong.
        message: String,
    },
}

impl ValidationError {
    /// Shorthand for an analysis error.
    pub fn analysis(step: impl Into<String>, e: impl std::fmt::Display) -> Self {
        Self::Analysis {
            step: step.into(),
            message: e.to_string(),
        }
    }
}
