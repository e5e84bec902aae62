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
    #[error("parsing {}: {source}", .path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// What the parser said (line, column and message).
        source: Box<ron::error::SpannedError>,
    },
    /// Serialising a value failed.
    #[error("serialising {what}: {source}")]
    Serialize {
        /// What was serialised.
        what: String,
        /// What the serialiser said.
        source: Box<ron::Error>,
    },
    /// A set of records (manifest, record file) is not valid.
    #[error(transparent)]
    Dataset(#[from] bearing_datasets::DatasetError),
    /// Rendering a figure failed.
    #[error("rendering a figure: {0}")]
    Plot(#[from] bearing_plot::PlotError),
    /// A simulation failed.
    #[error(transparent)]
    Simulation(#[from] crate::simulation::SimError),
    /// A signal-analysis step failed.
    #[error("analysis `{step}`: {cause}")]
    Analysis {
        /// The step.
        step: &'static str,
        /// What went wrong.
        cause: AnalysisCause,
    },
    /// `bless` refused to write an experiment's golden.
    #[error("experiment `{experiment}`: golden not written: {reason}")]
    Bless {
        /// The experiment.
        experiment: String,
        /// Why.
        reason: BlessRefusal,
    },
    /// An experiment id given by the user does not exist.
    #[error("unknown experiment `{0}` (known: {1})")]
    UnknownExperiment(String, String),
}

/// Why an analysis step failed.
#[derive(Debug, thiserror::Error)]
pub enum AnalysisCause {
    /// The diagnosis crate's measurement refused its input.
    #[error(transparent)]
    Diagnosis(#[from] bearing_diagnosis::DiagnosisError),
    /// Race speeds could not be formed.
    #[error(transparent)]
    Speed(#[from] bearing_kinematics::SpeedError),
    /// The demodulation returned no envelope spectrum.
    #[error("no envelope spectrum")]
    NoEnvelopeSpectrum,
}

/// Why `bless` refused to write a golden.
#[derive(Debug, thiserror::Error)]
pub enum BlessRefusal {
    /// The experiment ran without the measured data it needs (its golden would lose it).
    #[error("measured data absent ({0}); bless the other experiments with --only")]
    DataAbsent(String),
    /// The experiment failed.
    #[error("the experiment failed: {0}")]
    Failed(String),
}

impl ValidationError {
    /// An analysis error of `step`.
    pub fn analysis(step: &'static str, cause: impl Into<AnalysisCause>) -> Self {
        Self::Analysis {
            step,
            cause: cause.into(),
        }
    }
}
