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
    #[error("cannot read {what} {}: {}", path.display(), source.without_path())]
    Read {
        /// What the file is (sweep file, base scenario).
        what: &'static str,
        /// The file.
        path: PathBuf,
        /// The cause.
        source: Box<bearing_io::ReadError>,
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
    /// A run in an output directory failed ([`directory`](crate::directory)): the directory is
    /// another sweep's or locked, a file cannot be read or written, cases failed.
    #[error(transparent)]
    Directory(Box<DirectoryError>),
    /// Shard tables cannot be merged ([`merge`](crate::merge)).
    #[error(transparent)]
    Merge(Box<MergeError>),
}

impl From<DirectoryError> for SweepError {
    fn from(e: DirectoryError) -> Self {
        Self::Directory(Box::new(e))
    }
}

impl From<MergeError> for SweepError {
    fn from(e: MergeError) -> Self {
        Self::Merge(Box::new(e))
    }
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
            Self::Directory(e) => e.is_input(),
            Self::Merge(_) => true,
            Self::Threads(_) | Self::Cancelled | Self::Records(_) => false,
        }
    }
}

/// Result alias of the sweep.
pub type Result<T> = std::result::Result<T, SweepError>;

/// What can go wrong in a sweep's output directory ([`store`](crate::store),
/// [`claim`](crate::claim), [`directory`](crate::directory)): each names the directory or file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DirectoryError {
    /// A file-system call failed.
    #[error("cannot {action} {}", .path.display())]
    Io {
        /// What was done: `create`, `read`, `lock`, `write`, `open the lock file`.
        action: &'static str,
        /// The file or directory.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// An output could not be written (atomically).
    #[error(transparent)]
    Output(#[from] bearing_io::OutputError),
    /// A value could not be encoded as RON.
    #[error(transparent)]
    Encode(#[from] bearing_io::RonEncodeError),
    /// The output exists and is not a directory.
    #[error("the output {} exists and is not a directory", .path.display())]
    NotADirectory {
        /// The output.
        path: PathBuf,
    },
    /// The directory holds files no sweep wrote, and no claim.
    #[error(
        "{} holds files that no sweep wrote ({}{}) and no sweep-claim.ron: refusing to write \
         there (use an empty or new directory, or --force)",
        .dir.display(),
        .files[..files.len().min(3)].join(", "),
        if .files.len() > 3 { ", ..." } else { "" }
    )]
    ForeignFiles {
        /// The directory.
        dir: PathBuf,
        /// The foreign file names (excerpts), sorted.
        files: Vec<String>,
    },
    /// The claim file cannot be read.
    #[error("cannot read the sweep claim {}: {source}", .path.display())]
    Claim {
        /// The claim file.
        path: PathBuf,
        /// The cause.
        source: bearing_io::ReadError,
    },
    /// The same shard of a sweep is running in the directory.
    #[error(
        "{} is locked: shard {}/{} of a sweep is running there ({holder}); wait for it, or use \
         another output directory",
        .dir.display(),
        .shard.index,
        .shard.count
    )]
    ShardRunning {
        /// The directory.
        dir: PathBuf,
        /// The shard.
        shard: crate::shard::Shard,
        /// The running holder: pid, host, start time.
        holder: String,
    },
    /// A different sweep definition is running in the directory.
    #[error(
        "{} is locked by a different sweep definition ({holder}; its digest is {}, this one's \
         is {ours}): use another output directory",
        .dir.display(),
        .theirs.as_deref().unwrap_or("unknown")
    )]
    OtherSweepRunning {
        /// The directory.
        dir: PathBuf,
        /// The running holder.
        holder: String,
        /// The digest of the directory's sweep, if its claim could be read.
        theirs: Option<String>,
        /// This sweep's digest.
        ours: String,
    },
    /// The directory holds the results of a different sweep definition.
    #[error(
        "{} holds the results of a different sweep definition (digest {theirs}, claimed by {}; \
         this one's is {ours}): use a new output directory or delete {}",
        .dir.display(),
        bearing_io::excerpt(.holder),
        .dir.display()
    )]
    OtherSweepClaimed {
        /// The directory.
        dir: PathBuf,
        /// The digest of the directory's sweep.
        theirs: String,
        /// Who claimed it.
        holder: String,
        /// This sweep's digest.
        ours: String,
    },
    /// The sidecar of a results table cannot be read or parsed.
    #[error("the sidecar of {} (was the table written by `bearing sweep`?): {source}", .table.display())]
    TableMeta {
        /// The table.
        table: PathBuf,
        /// The cause.
        source: bearing_io::RonFileError,
    },
    /// A case would hold more record in memory than the byte limit.
    #[error(
        "case {id} ({params}) would hold {} of record in memory, above the limit of {}; shorten \
         duration_s, lower output_rate_hz, or raise the limit with {flag}{bytes}",
        bearing_dynamics::limits::human_bytes(*.bytes),
        bearing_dynamics::limits::human_bytes(*.limit)
    )]
    CaseMemory {
        /// Case id.
        id: usize,
        /// `name=value, ...`.
        params: String,
        /// Bytes it would hold.
        bytes: u64,
        /// The limit.
        limit: u64,
        /// How the caller spells the limit (`--max-bytes `).
        flag: &'static str,
    },
    /// Cases failed (the others are saved).
    #[error(
        "{} case(s) failed (the others are saved; rerun to retry): {}{}",
        .failures.len(),
        .failures.iter().take(5).map(|(id, e)| format!("case {id}: {e}")).collect::<Vec<_>>().join("; "),
        if .failures.len() > 5 { "; ..." } else { "" }
    )]
    CasesFailed {
        /// Case id and message of every failure, in case order.
        failures: Vec<(usize, String)>,
    },
    /// Case files kept changing while the table was assembled.
    #[error(
        "case files in {} keep changing under this sweep (is another program writing there?)",
        .dir.display()
    )]
    KeepsChanging {
        /// The case files' directory.
        dir: PathBuf,
    },
    /// The records manifest could not be written.
    #[error("records: {0}")]
    Records(Box<bearing_datasets::DatasetError>),
}

impl DirectoryError {
    /// Whether the error is the input's fault (a directory of someone else, a shard running, a
    /// case over the limit) rather than a failed file operation or computation.
    pub fn is_input(&self) -> bool {
        matches!(
            self,
            Self::NotADirectory { .. }
                | Self::ForeignFiles { .. }
                | Self::ShardRunning { .. }
                | Self::OtherSweepRunning { .. }
                | Self::OtherSweepClaimed { .. }
                | Self::TableMeta { .. }
                | Self::CaseMemory { .. }
        )
    }
}

/// Why shard tables cannot be merged ([`merge`](crate::merge)): each names the table, manifest
/// or case at fault.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MergeError {
    /// An input does not exist.
    #[error("{} does not exist", .path.display())]
    NoInput {
        /// The input.
        path: PathBuf,
    },
    /// A directory without tables.
    #[error(
        "{} holds no shard tables (results.shard-K-of-N.csv) and no results.csv",
        .dir.display()
    )]
    NoTables {
        /// The directory.
        dir: PathBuf,
    },
    /// No tables at all.
    #[error("nothing to merge")]
    Nothing,
    /// A directory, table or sidecar cannot be read.
    #[error(transparent)]
    Directory(#[from] DirectoryError),
    /// A table cannot be read.
    #[error("cannot read shard table {}: {source}", .table.display())]
    Read {
        /// The table.
        table: PathBuf,
        /// The cause.
        source: bearing_io::ReadError,
    },
    /// A sidecar of an older version, without the table's digest.
    #[error(
        "{}: its sidecar has no table_digest (written by an older bearing); rerun that shard",
        .table.display()
    )]
    NoTableDigest {
        /// The table.
        table: PathBuf,
    },
    /// The table's text does not match its digest.
    #[error(
        "{}: the table does not match the digest in its sidecar (edited or damaged); rerun that \
         shard",
        .table.display()
    )]
    Digest {
        /// The table.
        table: PathBuf,
    },
    /// The header differs from the sidecar's.
    #[error("{}: the header does not match its metadata", .table.display())]
    Header {
        /// The table.
        table: PathBuf,
    },
    /// The rows are not the sidecar's cases.
    #[error(
        "{}: its rows are not the cases its sidecar lists, with {n_fields} fields each",
        .table.display()
    )]
    Rows {
        /// The table.
        table: PathBuf,
        /// The header's number of fields.
        n_fields: usize,
    },
    /// A row without a case id.
    #[error("{}: line {line}: no case id", .table.display())]
    NoCaseId {
        /// The table.
        table: PathBuf,
        /// Line, 1-based.
        line: usize,
    },
    /// A case id outside the grid.
    #[error("{}: line {line}: case {id} is outside 0..{n_cases}", .table.display())]
    CaseOutside {
        /// The table.
        table: PathBuf,
        /// Line, 1-based.
        line: usize,
        /// The case id.
        id: usize,
        /// Cases of the grid.
        n_cases: usize,
    },
    /// A case present in two tables with different rows.
    #[error("case {id} differs between {} and {}", .first.display(), .second.display())]
    CaseDiffers {
        /// The case.
        id: usize,
        /// The table that gave it first.
        first: PathBuf,
        /// The other.
        second: PathBuf,
    },
    /// One shard wrote records, the other did not.
    #[error(
        "{} and {} differ in `records` (one shard wrote labelled records, the other did not); \
         rerun the shard without records with the same definition",
        .first.display(),
        .second.display()
    )]
    RecordsDiffer {
        /// The first table.
        first: PathBuf,
        /// The other.
        second: PathBuf,
    },
    /// Tables of different sweeps.
    #[error(
        "{} and {} come from different sweeps (definition digest, number of cases or columns \
         differ)",
        .first.display(),
        .second.display()
    )]
    DifferentSweeps {
        /// The first table.
        first: PathBuf,
        /// The other.
        second: PathBuf,
    },
    /// Cases no table holds.
    #[error(
        "{} of {n_cases} case(s) are missing (cases {}{}); run or finish the missing shards first",
        .missing.len(),
        .missing.iter().take(10).map(usize::to_string).collect::<Vec<_>>().join(", "),
        if .missing.len() > 10 { ", ..." } else { "" }
    )]
    MissingCases {
        /// The missing case ids.
        missing: Vec<usize>,
        /// Cases of the grid.
        n_cases: usize,
    },
    /// A shard's records manifest cannot be read.
    #[error("the records manifest of a shard (was the shard run with `records: true`?): {source}")]
    Manifest {
        /// The cause.
        source: Box<bearing_datasets::DatasetError>,
    },
    /// A manifest entry that is not a record of this sweep.
    #[error(
        "{}: entry `{}` is not a record of this sweep's cases 0..{n_cases}",
        .manifest.display(),
        bearing_io::excerpt(.entry)
    )]
    ForeignEntry {
        /// The manifest.
        manifest: PathBuf,
        /// The entry's id.
        entry: String,
        /// Cases of the grid.
        n_cases: usize,
    },
    /// A case's record entry differs between two manifests.
    #[error(
        "the record entry of case {case} differs between {} and {}",
        .first.display(),
        .second.display()
    )]
    EntryDiffers {
        /// The case.
        case: usize,
        /// The manifest that gave it first.
        first: PathBuf,
        /// The other.
        second: PathBuf,
    },
    /// No manifest lists a case.
    #[error(
        "no records manifest lists case {case} ({listed} of {n_cases} cases listed); rerun its \
         shard"
    )]
    Unlisted {
        /// The case.
        case: usize,
        /// Cases listed.
        listed: usize,
        /// Cases of the grid.
        n_cases: usize,
    },
    /// A record is missing or has another length than its entry states.
    #[error(
        "{} is missing or does not hold the {samples} samples its manifest states: the records \
         of all shards must be in {} (shards in separate directories: copy their records/*.npy \
         there first)",
        .file.display(),
        .dir.display()
    )]
    Record {
        /// The record file.
        file: PathBuf,
        /// Samples stated.
        samples: usize,
        /// The records directory.
        dir: PathBuf,
    },
    /// The merged outputs would overwrite an input.
    #[error(transparent)]
    Output(#[from] bearing_io::OutputError),
}
