//! The files of a sweep's output directory `OUT` and their checks: the case files that make a
//! sweep resumable, the paths of signals and records, and the results table with its sidecar.
//!
//! * `OUT/cases/case-NNNNNN.ron`: one [`CaseRecord`] per finished case (written atomically): the
//!   digest of the case's definition, its parameters, its row of the results table and a digest
//!   of all of these (`check`). A case file *verifies* ([`case_state`]) when it parses, its
//!   definition digest and parameters are those of this sweep's case, its row has the table's
//!   number of fields and starts with the case id and parameters, and `check` matches its
//!   content.
//! * `OUT/signals/case-NNNNNN.npy` ([`signal_file`]) and `OUT/records/case-NNNNNN.npy`
//!   ([`record_file`]).
//! * `OUT/results.csv` or `OUT/results.shard-K-of-N.csv` with its `.meta.ron` sidecar
//!   ([`TableMeta`], [`write_table_at`], [`read_table_meta`]); the sidecar holds the digest of
//!   the table's text, which `merge` verifies. The digests are FNV-1a ([`digest`]): they detect
//!   accidental edits and mix-ups, they do not authenticate.
//!
//! ```
//! use bearing_sweep::store::{csv_fields, CaseRecord};
//! let mut rec = CaseRecord {
//!     case: 3, digest: "d".into(), params: vec!["0.1".into()], row: "3,0.1,2.5".into(),
//!     seconds: 0.01, check: String::new(),
//! };
//! rec.check = rec.content_digest();
//! assert_eq!(csv_fields(&rec.row), 3);
//! assert_eq!(csv_fields("1,\"a,b\",2"), 3);
//! ```

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::DirectoryError;
use crate::{digest, Case};

/// One finished case as stored in `OUT/cases/case-NNNNNN.ron`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseRecord {
    /// Case id (grid order, 0-based).
    pub case: usize,
    /// Digest of the case's full definition (scenario text, analysis, table header, version).
    pub digest: String,
    /// Parameter values, as in the table.
    pub params: Vec<String>,
    /// The case's row of the results table, without the line end.
    pub row: String,
    /// Wall time of the case, s (not part of the table).
    pub seconds: f64,
    /// Digest of `case`, `digest`, `params` and `row` (see [`CaseRecord::content_digest`]).
    pub check: String,
}

/// Why a case file does not verify against this sweep's case.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CaseFileProblem {
    /// The file cannot be read.
    #[error("{0}")]
    Unreadable(String),
    /// The text is not a case record.
    #[error("it does not parse as a case record")]
    Unparsable,
    /// Another case, or the same case of another definition.
    #[error("written by a different sweep definition")]
    Foreign,
    /// `check` does not match the content.
    #[error("its content does not match its digest (edited or damaged)")]
    Damaged,
    /// The row does not fit the table.
    #[error(
        "its row does not have the table's {n_fields} fields led by the case id and parameters"
    )]
    Row {
        /// The table's number of fields.
        n_fields: usize,
    },
}

impl CaseRecord {
    /// The digest of the record's content that `check` must equal.
    pub fn content_digest(&self) -> String {
        let id = self.case.to_string();
        let mut parts: Vec<&str> = vec!["case-record", &id, &self.digest];
        parts.extend(self.params.iter().map(String::as_str));
        parts.push(&self.row);
        digest(&parts)
    }

    /// Whether the record verifies as case `case` of a table with `n_fields` columns.
    pub fn verify(&self, case: &Case, n_fields: usize) -> Result<(), CaseFileProblem> {
        if self.case != case.id || self.digest != case.digest || self.params != case.params {
            return Err(CaseFileProblem::Foreign);
        }
        if self.check != self.content_digest() {
            return Err(CaseFileProblem::Damaged);
        }
        let mut prefix = vec![case.id.to_string()];
        prefix.extend(case.params.iter().cloned());
        let prefix = prefix.join(",") + ",";
        if !self.row.starts_with(&prefix) || csv_fields(&self.row) != n_fields {
            return Err(CaseFileProblem::Row { n_fields });
        }
        Ok(())
    }
}

/// Number of fields of a CSV line (double quotes respected).
pub fn csv_fields(line: &str) -> usize {
    let mut n = 1;
    let mut quoted = false;
    for c in line.chars() {
        match c {
            '"' => quoted = !quoted,
            ',' if !quoted => n += 1,
            _ => {}
        }
    }
    n
}

/// The sidecar of a results table: what merge needs to check shards against each other.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableMeta {
    /// Number of cases in the whole grid.
    pub n_cases: usize,
    /// Shard index K (0-based).
    pub shard: usize,
    /// Number of shards N.
    pub shards: usize,
    /// Digest of the whole sweep (all case digests in order).
    pub sweep_digest: String,
    /// Case ids in this table.
    pub cases: Vec<usize>,
    /// The table header.
    pub header: String,
    /// Digest of the table's text (header and rows); empty in tables of older versions.
    #[serde(default)]
    pub table_digest: String,
    /// Whether the sweep wrote labelled records (`records: true`): the shard's manifest is
    /// `records/manifest[.shard-K-of-N].ron` beside the table (left out when false).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub records: bool,
}

/// Path of a case's file: `OUT/cases/case-NNNNNN.ron`.
pub fn case_file(out: &Path, id: usize) -> PathBuf {
    cases_dir(out).join(format!("case-{id:06}.ron"))
}

/// The case files' directory: `OUT/cases`.
pub fn cases_dir(out: &Path) -> PathBuf {
    out.join("cases")
}

/// The saved signals' directory: `OUT/signals`.
pub fn signals_dir(out: &Path) -> PathBuf {
    out.join("signals")
}

/// Path of a case's saved signal: `OUT/signals/case-NNNNNN.npy`.
pub fn signal_file(out: &Path, id: usize) -> PathBuf {
    signals_dir(out).join(format!("case-{id:06}.npy"))
}

/// The records directory of an output directory: `OUT/records`.
pub fn records_dir(out: &Path) -> PathBuf {
    out.join(crate::records::RECORDS_DIR)
}

/// Path of a case's labelled record.
pub fn record_file(out: &Path, id: usize) -> PathBuf {
    records_dir(out).join(crate::records::record_file_name(id))
}

/// A case file's state against this sweep.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CaseState {
    /// Verified: its row.
    Done(String),
    /// No file.
    Missing,
    /// A file that does not verify, and why.
    Invalid(CaseFileProblem),
}

/// Reads and verifies the file of `case` in `out` (a table of `n_fields` columns).
pub fn case_state(out: &Path, case: &Case, n_fields: usize) -> CaseState {
    let path = case_file(out, case.id);
    if !path.exists() {
        return CaseState::Missing;
    }
    let text = match bearing_io::read_text_bounded(&path, bearing_io::MAX_TEXT_BYTES) {
        Ok(t) => t,
        Err(e) => {
            let why = format!("cannot read the case file {}: {e}", path.display());
            return CaseState::Invalid(CaseFileProblem::Unreadable(why));
        }
    };
    let rec: CaseRecord = match bearing_io::from_ron_str(&text, &path) {
        Ok(r) => r,
        Err(_) => return CaseState::Invalid(CaseFileProblem::Unparsable),
    };
    match rec.verify(case, n_fields) {
        Ok(()) => CaseState::Done(rec.row),
        Err(why) => CaseState::Invalid(why),
    }
}

/// Writes the case record of `case` (its row, wall time and digests) to its case file.
pub fn write_case_file(
    out: &Path,
    case: &Case,
    row: String,
    seconds: f64,
) -> Result<(), DirectoryError> {
    let mut rec = CaseRecord {
        case: case.id,
        digest: case.digest.clone(),
        params: case.params.clone(),
        row,
        seconds,
        check: String::new(),
    };
    rec.check = rec.content_digest();
    let text = bearing_io::to_ron(&rec)?;
    bearing_io::write_atomic(&case_file(out, case.id), text.as_bytes())?;
    Ok(())
}

/// Writes a table and its `.meta.ron` sidecar atomically (both or neither).
pub fn write_table_at(path: &Path, table: &str, meta: &TableMeta) -> Result<(), DirectoryError> {
    let meta_text = bearing_io::to_ron_pretty(meta)?;
    let mut files = bearing_io::AtomicFiles::new();
    files.stage(path, table.as_bytes())?;
    files.stage(&bearing_io::meta_path(path), meta_text.as_bytes())?;
    Ok(files.commit()?)
}

/// Reads the `.meta.ron` sidecar of the table `table`.
pub fn read_table_meta(table: &Path) -> Result<TableMeta, DirectoryError> {
    let path = bearing_io::meta_path(table);
    bearing_io::read_ron_file(&path).map_err(|source| DirectoryError::TableMeta {
        table: table.to_path_buf(),
        source,
    })
}
