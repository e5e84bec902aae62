//! `bearing sweep merge`: join shard tables into the table an unsharded run writes, and, for a
//! sweep with `records: true`, the shards' record manifests into the `records/manifest.ron` an
//! unsharded run writes (byte for byte), beside the merged table.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};

use super::TableMeta;
use crate::cli::MergeArgs;
use crate::io;

fn shard_tables(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut found = Vec::new();
    for entry in std::fs::read_dir(dir).with_context(|| format!("cannot read {}", dir.display()))? {
        let path = entry?.path();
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
            bail!(
                "{} holds no shard tables (results.shard-K-of-N.csv) and no results.csv",
                dir.display()
            );
        }
    }
    Ok(found)
}

fn read_meta(table: &Path) -> Result<TableMeta> {
    let path = io::meta_path(table);
    let text = io::read_text(&path, "table metadata").with_context(|| {
        format!(
            "the sidecar of {} (was the table written by `bearing sweep`?)",
            table.display()
        )
    })?;
    ron::from_str(&text)
        .map_err(|e| io::ron_error(&path, &e))
        .context("invalid table metadata")
}

/// Reads a shard table and verifies it against its sidecar: the text's digest, the header, and
/// that its rows are exactly the sidecar's cases, each with the header's number of fields.
fn read_verified(table: &Path, meta: &TableMeta) -> Result<String> {
    let text = io::read_text(table, "shard table")?;
    if meta.table_digest.is_empty() {
        bail!(
            "{}: its sidecar has no table_digest (written by an older bearing); rerun that shard",
            table.display()
        );
    }
    if super::digest(&[&text]) != meta.table_digest {
        bail!(
            "{}: the table does not match the digest in its sidecar (edited or damaged); rerun \
             that shard",
            table.display()
        );
    }
    let header = text.lines().next().unwrap_or("");
    if header != meta.header {
        bail!(
            "{}: the header does not match its metadata",
            table.display()
        );
    }
    let n_fields = super::csv_fields(header);
    let ids: Vec<Option<usize>> = text
        .lines()
        .skip(1)
        .map(|l| {
            (super::csv_fields(l) == n_fields)
                .then(|| l.split(',').next().and_then(|s| s.parse().ok()))
                .flatten()
        })
        .collect();
    if ids.iter().any(Option::is_none) || ids.iter().flatten().ne(meta.cases.iter()) {
        bail!(
            "{}: its rows are not the cases its sidecar lists, with {n_fields} fields each",
            table.display()
        );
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
            bail!("{} does not exist", input.display());
        }
    }
    Ok(tables)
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
            .with_context(|| format!("{}: line {}: no case id", table.display(), i + 2))?;
        if id >= meta.n_cases {
            bail!(
                "{}: line {}: case {id} is outside 0..{}",
                table.display(),
                i + 2,
                meta.n_cases
            );
        }
        match rows.get(&id) {
            Some((other, from)) if other != line => bail!(
                "case {id} differs between {} and {}",
                from.display(),
                table.display()
            ),
            Some(_) => {}
            None => {
                rows.insert(id, (line.to_owned(), table.to_path_buf()));
            }
        }
    }
    Ok(())
}

/// Reads and cross-checks every table: the metadata of the first and all rows.
fn collect(tables: &[PathBuf]) -> Result<(TableMeta, Rows)> {
    let mut reference: Option<(PathBuf, TableMeta)> = None;
    let mut rows = Rows::new();
    for table in tables {
        let meta = read_meta(table)?;
        if let Some((first, r)) = &reference {
            if r.records != meta.records {
                bail!(
                    "{} and {} differ in `records` (one shard wrote labelled records, the other \
                     did not); rerun the shard without records with the same definition",
                    first.display(),
                    table.display()
                );
            }
            if r.sweep_digest != meta.sweep_digest
                || r.n_cases != meta.n_cases
                || r.header != meta.header
            {
                bail!(
                    "{} and {} come from different sweeps (definition digest, number of cases or \
                     columns differ)",
                    first.display(),
                    table.display()
                );
            }
        }
        let text = read_verified(table, &meta)?;
        add_rows(table, &text, &meta, &mut rows)?;
        if reference.is_none() {
            reference = Some((table.clone(), meta));
        }
    }
    let Some((_, meta)) = reference else {
        bail!("nothing to merge");
    };
    let missing: Vec<usize> = (0..meta.n_cases)
        .filter(|i| !rows.contains_key(i))
        .collect();
    if !missing.is_empty() {
        let list: Vec<String> = missing.iter().take(10).map(usize::to_string).collect();
        bail!(
            "{} of {} case(s) are missing (cases {}{}); run or finish the missing shards first",
            missing.len(),
            meta.n_cases,
            list.join(", "),
            if missing.len() > 10 { ", ..." } else { "" }
        );
    }
    Ok((meta, rows))
}

/// Runs `bearing sweep merge`.
pub fn run(args: &MergeArgs) -> Result<()> {
    let tables = input_tables(&args.inputs)?;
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
        table_digest: super::digest(&[&out]),
        records: meta.records,
    };
    let target = match &args.output {
        Some(p) => p.clone(),
        None => {
            let first = &args.inputs[0];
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
        .flat_map(|t| [t.clone(), io::meta_path(t)])
        .collect();
    let mut outputs = vec![target.clone(), io::meta_path(&target)];
    let records = if meta.records {
        let manifests = shard_manifests(&tables)?;
        inputs.extend(manifests.iter().cloned());
        let dir = super::records_dir(bearing_io::parent_dir(&target));
        outputs.push(dir.join("manifest.ron"));
        Some((merged_entries(&manifests, &meta, &dir)?, dir))
    } else {
        None
    };
    crate::atomic::refuse_overwriting_inputs(&outputs, &inputs)?;
    super::write_table_at(&target, &out, &merged)?;
    if let Some((entries, dir)) = records {
        bearing_datasets::synthetic::write_manifest(&dir, &entries)?;
    }
    eprintln!(
        "merge: {} table(s), {} cases -> {}",
        tables.len(),
        meta.n_cases,
        target.display()
    );
    Ok(())
}

/// The record manifest of each table: `records/manifest[.shard-K-of-N].ron` beside it.
fn shard_manifests(tables: &[PathBuf]) -> Result<Vec<PathBuf>> {
    tables
        .iter()
        .map(|t| {
            let meta = read_meta(t)?;
            let stem = super::Shard {
                index: meta.shard,
                count: meta.shards,
            }
            .table_stem();
            Ok(super::records_dir(bearing_io::parent_dir(t)).join(super::manifest_name(&stem)))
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
        let text =
            bearing_io::read_text_bounded(path, bearing_datasets::manifest::MAX_MANIFEST_BYTES)
                .context(
                    "the records manifest of a shard (was the shard run with `records: true`?)",
                )?;
        let entries = bearing_datasets::parse_manifest(bearing_io::strip_bom(&text), path)?;
        for e in entries {
            let case = e
                .truth
                .as_ref()
                .map(|t| t.case)
                .filter(|c| *c < meta.n_cases);
            let Some(case) = case.filter(|c| {
                e.id == bearing_sweep::records::record_file_name(*c).trim_end_matches(".npy")
            }) else {
                bail!(
                    "{}: entry `{}` is not a record of this sweep's cases 0..{}",
                    path.display(),
                    io::excerpt(&e.id),
                    meta.n_cases
                );
            };
            match by_case.get(&case) {
                Some((other, from)) if other != &e => bail!(
                    "the record entry of case {case} differs between {} and {}",
                    from.display(),
                    path.display()
                ),
                Some(_) => {}
                None => {
                    by_case.insert(case, (e, path.clone()));
                }
            }
        }
    }
    if let Some(missing) = (0..meta.n_cases).find(|c| !by_case.contains_key(c)) {
        bail!(
            "no records manifest lists case {missing} ({} of {} cases listed); rerun its shard",
            by_case.len(),
            meta.n_cases
        );
    }
    for (e, _) in by_case.values() {
        let file = dir.join(&e.file);
        if bearing_sweep::records::record_samples(&file) != Some(e.samples) {
            bail!(
                "{} is missing or does not hold the {} samples its manifest states: the records \
                 of all shards must be in {} (shards in separate directories: copy their \
                 records/*.npy there first)",
                file.display(),
                e.samples,
                dir.display()
            );
        }
    }
    Ok(by_case.into_values().map(|(e, _)| e).collect())
}
