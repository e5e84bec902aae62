//! Shard tables joined into the table an unsharded run writes, and, for a sweep with
//! `records: true`, the shards' record manifests into the `records/manifest.ron` an unsharded
//! run writes (byte for byte), beside the merged table (`bearing sweep merge`). Every table is
//! verified against its sidecar (digest, header, its cases), the tables against each other (one
//! sweep, the same rows where they overlap), and every case must be present.
//!
//! ```no_run
//! let merged = bearing_sweep::merge::merge(&["out".into()], None)?;
//! println!("{} table(s), {} cases -> {}", merged.tables, merged.n_cases, merged.target.display());
//! # Ok::<(), bearing_sweep::MergeError>(())
//! ```

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::error::MergeError;
use crate::shard::{manifest_name, Shard};
use crate::store::{csv_fields, read_table_meta, records_dir, write_table_at, TableMeta};

type Result<T> = std::result::Result<T, MergeError>;

/// What [`merge`] wrote.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Merged {
    /// Number of tables merged.
    pub tables: usize,
    /// Cases of the grid (all present).
    pub n_cases: usize,
    /// The merged table.
    pub target: PathBuf,
}

fn shard_tables(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut found = Vec::new();
    let io = |source| crate::DirectoryError::Io {
        action: "read",
        path: dir.to_path_buf(),
        source,
    };
    for entry in std::fs::read_dir(dir).map_err(io)? {
        let path = entry.map_err(io)?.path();
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if name.starts_with("results.shard-") && name.ends_with(".csv") {
            found.push(path);
        }
    }
    found.sort();
    if found.is_empty() {
        let whole = dir.join("results.csv");
        if whole.is_file() {
            found.push(whole);
        } else {
            return Err(MergeError::NoTables {
                dir: dir.to_path_buf(),
            });
        }
    }
    Ok(found)
}

/// Reads a shard table and verifies it against its sidecar: the text's digest, the header, and
/// that its rows are exactly the sidecar's cases, each with the header's number of fields.
fn read_verified(table: &Path, meta: &TableMeta) -> Result<String> {
    let text =
        bearing_io::read_text_bounded(table, bearing_io::MAX_TEXT_BYTES).map_err(|source| {
            MergeError::Read {
                table: table.to_path_buf(),
                source,
            }
        })?;
    let table = table.to_path_buf();
    if meta.table_digest.is_empty() {
        return Err(MergeError::NoTableDigest { table });
    }
    if crate::digest(&[&text]) != meta.table_digest {
        return Err(MergeError::Digest { table });
    }
    let header = text.lines().next().unwrap_or("");
    if header != meta.header {
        return Err(MergeError::Header { table });
    }
    let n_fields = csv_fields(header);
    let ids: Vec<Option<usize>> = text
        .lines()
        .skip(1)
        .map(|l| {
            (csv_fields(l) == n_fields)
                .then(|| l.split(',').next().and_then(|s| s.parse().ok()))
                .flatten()
        })
        .collect();
    if ids.iter().any(Option::is_none) || ids.iter().flatten().ne(meta.cases.iter()) {
        return Err(MergeError::Rows { table, n_fields });
    }
    Ok(text)
}

/// The tables named by the inputs (directories give their shard tables).
fn input_tables(inputs: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut tables = Vec::new();
    for input in inputs {
        if input.is_dir() {
            tables.extend(shard_tables(input)?);
        } else if input.is_file() {
            tables.push(input.clone());
        } else {
            return Err(MergeError::NoInput {
                path: input.clone(),
            });
        }
    }
    Ok(tables)
}

/// Inserts `value`, read from `source`, under `key`; a key already present must hold the same
/// value. On a conflict: the sources of the two values, nothing inserted.
fn insert_agreeing<V: PartialEq>(
    map: &mut BTreeMap<usize, (V, PathBuf)>,
    key: usize,
    value: V,
    source: &Path,
) -> Option<(PathBuf, PathBuf)> {
    match map.get(&key) {
        Some((other, from)) if *other != value => Some((from.clone(), source.to_path_buf())),
        Some(_) => None,
        None => {
            map.insert(key, (value, source.to_path_buf()));
            None
        }
    }
}

/// Rows by case id, each with the table it came from.
type Rows = BTreeMap<usize, (String, PathBuf)>;

/// Adds the verified rows of `table` to `rows`; a case present twice must be identical.
fn add_rows(table: &Path, text: &str, meta: &TableMeta, rows: &mut Rows) -> Result<()> {
    for (i, line) in text.lines().skip(1).enumerate() {
        let id: usize = line
            .split(',')
            .next()
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| MergeError::NoCaseId {
                table: table.to_path_buf(),
                line: i + 2,
            })?;
        if id >= meta.n_cases {
            return Err(MergeError::CaseOutside {
                table: table.to_path_buf(),
                line: i + 2,
                id,
                n_cases: meta.n_cases,
            });
        }
        if let Some((first, second)) = insert_agreeing(rows, id, line.to_owned(), table) {
            return Err(MergeError::CaseDiffers { id, first, second });
        }
    }
    Ok(())
}

/// Reads and cross-checks every table: the metadata of the first and all rows.
fn collect(tables: &[PathBuf]) -> Result<(TableMeta, Rows)> {
    let mut reference: Option<(PathBuf, TableMeta)> = None;
    let mut rows = Rows::new();
    for table in tables {
        let meta = read_table_meta(table)?;
        if let Some((first, r)) = &reference {
            let pair = || (first.clone(), table.clone());
            if r.records != meta.records {
                let (first, second) = pair();
                return Err(MergeError::RecordsDiffer { first, second });
            }
            if r.sweep_digest != meta.sweep_digest
                || r.n_cases != meta.n_cases
                || r.header != meta.header
            {
                let (first, second) = pair();
                return Err(MergeError::DifferentSweeps { first, second });
            }
        }
        let text = read_verified(table, &meta)?;
        add_rows(table, &text, &meta, &mut rows)?;
        if reference.is_none() {
            reference = Some((table.clone(), meta));
        }
    }
    let Some((_, meta)) = reference else {
        return Err(MergeError::Nothing);
    };
    let missing: Vec<usize> = (0..meta.n_cases)
        .filter(|i| !rows.contains_key(i))
        .collect();
    if !missing.is_empty() {
        return Err(MergeError::MissingCases {
            missing,
            n_cases: meta.n_cases,
        });
    }
    Ok((meta, rows))
}

/// Merges the tables `inputs` names (a directory gives its shard tables, or its `results.csv`)
/// into `output` (default: `results.csv` in the first input's directory), with the records
/// manifest when the sweep wrote records. Refuses an output that is one of the inputs; writes
/// the table and its sidecar together.
pub fn merge(inputs: &[PathBuf], output: Option<&Path>) -> Result<Merged> {
    let tables = input_tables(inputs)?;
    let (meta, rows) = collect(&tables)?;
    let mut out = String::with_capacity(64 * (rows.len() + 1));
    out.push_str(&meta.header);
    out.push('\n');
    for (row, _) in rows.values() {
        out.push_str(row);
        out.push('\n');
    }
    let merged = TableMeta {
        n_cases: meta.n_cases,
        shard: 0,
        shards: 1,
        sweep_digest: meta.sweep_digest.clone(),
        cases: rows.keys().copied().collect(),
        header: meta.header.clone(),
        table_digest: crate::digest(&[&out]),
        records: meta.records,
    };
    let target = match output {
        Some(p) => p.to_path_buf(),
        None => {
            let Some(first) = inputs.first() else {
                return Err(MergeError::Nothing);
            };
            let dir = if first.is_dir() {
                first.clone()
            } else {
                first.parent().map(Path::to_path_buf).unwrap_or_default()
            };
            dir.join("results.csv")
        }
    };
    let mut inputs: Vec<PathBuf> = tables
        .iter()
        .flat_map(|t| [t.clone(), bearing_io::meta_path(t)])
        .collect();
    let mut outputs = vec![target.clone(), bearing_io::meta_path(&target)];
    let records = if meta.records {
        let manifests = shard_manifests(&tables)?;
        inputs.extend(manifests.iter().cloned());
        let dir = records_dir(bearing_io::parent_dir(&target));
        outputs.push(dir.join("manifest.ron"));
        Some((merged_entries(&manifests, &meta, &dir)?, dir))
    } else {
        None
    };
    bearing_io::atomic::refuse_overwriting_inputs(&outputs, &inputs)?;
    write_table_at(&target, &out, &merged)?;
    if let Some((entries, dir)) = records {
        bearing_datasets::synthetic::write_manifest(&dir, &entries)
            .map_err(|e| MergeError::Directory(crate::DirectoryError::Records(Box::new(e))))?;
    }
    Ok(Merged {
        tables: tables.len(),
        n_cases: meta.n_cases,
        target,
    })
}

/// The record manifest of each table: `records/manifest[.shard-K-of-N].ron` beside it.
fn shard_manifests(tables: &[PathBuf]) -> Result<Vec<PathBuf>> {
    tables
        .iter()
        .map(|t| {
            let meta = read_table_meta(t)?;
            let stem = Shard {
                index: meta.shard,
                count: meta.shards,
            }
            .table_stem();
            Ok(records_dir(bearing_io::parent_dir(t)).join(manifest_name(&stem)))
        })
        .collect()
}

/// The entries of every shard manifest, one per case in case order (a case in two manifests
/// must have the same entry), each record present in `dir` with the stated number of samples.
fn merged_entries(
    manifests: &[PathBuf],
    meta: &TableMeta,
    dir: &Path,
) -> Result<Vec<bearing_datasets::RecordEntry>> {
    let mut by_case: BTreeMap<usize, (bearing_datasets::RecordEntry, PathBuf)> = BTreeMap::new();
    for path in manifests {
        let manifest = |e: bearing_datasets::DatasetError| MergeError::Manifest {
            source: Box::new(e),
        };
        let text =
            bearing_io::read_text_bounded(path, bearing_datasets::manifest::MAX_MANIFEST_BYTES)
                .map_err(|e| manifest(e.into()))?;
        let entries = bearing_datasets::parse_manifest(bearing_io::strip_bom(&text), path)
            .map_err(manifest)?;
        for e in entries {
            let case = e
                .truth
                .as_ref()
                .map(|t| t.case)
                .filter(|c| *c < meta.n_cases);
            let Some(case) = case
                .filter(|c| e.id == crate::records::record_file_name(*c).trim_end_matches(".npy"))
            else {
                return Err(MergeError::ForeignEntry {
                    manifest: path.clone(),
                    entry: e.id,
                    n_cases: meta.n_cases,
                });
            };
            if let Some((first, second)) = insert_agreeing(&mut by_case, case, e, path) {
                return Err(MergeError::EntryDiffers {
                    case,
                    first,
                    second,
                });
            }
        }
    }
    if let Some(missing) = (0..meta.n_cases).find(|c| !by_case.contains_key(c)) {
        return Err(MergeError::Unlisted {
            case: missing,
            listed: by_case.len(),
            n_cases: meta.n_cases,
        });
    }
    for (e, _) in by_case.values() {
        let file = dir.join(&e.file);
        if crate::records::record_samples(&file) != Some(e.samples) {
            return Err(MergeError::Record {
                file,
                samples: e.samples,
                dir: dir.to_path_buf(),
            });
        }
    }
    Ok(by_case.into_values().map(|(e, _)| e).collect())
}
