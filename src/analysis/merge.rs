//! The merge of a sharded batch: the parts' `batch.json` checked against
//! one another (the same run list, the same options, the same split, every
//! part there once, each holding the runs its shard should), then their
//! summaries stacked and sorted by `run_index` into the summary the whole
//! batch would have had ([`Summary::concat`]). The parts' summaries are
//! read from their `summary.parquet`, so the merge needs the `fleet`
//! feature; a build without it says so.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::batch::plan::{PartInfo, Shard, PART_FORMAT};
use super::summary::{without_fleet, Summary};
use crate::error::{AnalysisError, Result};

/// One part of a batch, as read from its directory.
#[derive(Debug, Clone)]
pub struct Part {
    /// The part's directory.
    pub dir: PathBuf,
    /// Its `batch.json`.
    pub info: PartInfo,
    /// Its `summary.parquet`.
    pub summary: Summary,
}

fn bad(msg: String) -> crate::error::Error {
    AnalysisError::Inputs(msg).into()
}

/// Read a part: `batch.json` and `summary.parquet` in `dir`. A build
/// without the `fleet` feature reads no Parquet: an error that says so.
pub fn read_part(dir: &Path) -> Result<Part> {
    if !cfg!(feature = "fleet") {
        return Err(without_fleet(
            "merging the parts of a sharded batch (drumval merge)",
        ));
    }
    let info_path = dir.join("batch.json");
    let text = std::fs::read_to_string(&info_path).map_err(|e| {
        bad(format!(
            "{}: not a finished batch part: cannot read batch.json ({e})",
            dir.display()
        ))
    })?;
    let info: PartInfo = serde_json::from_str(&text).map_err(|e| {
        bad(format!(
            "{}: not a drumval batch.json: {e}",
            info_path.display()
        ))
    })?;
    if info.format != PART_FORMAT {
        return Err(bad(format!(
            "{}: batch.json format {}; this drumval reads format {PART_FORMAT}",
            info_path.display(),
            info.format
        )));
    }
    let summary = read_summary(dir)?;
    Ok(Part {
        dir: dir.to_path_buf(),
        info,
        summary,
    })
}

/// A part's `summary.parquet`, checked to be a batch summary.
#[cfg(feature = "fleet")]
fn read_summary(dir: &Path) -> Result<Summary> {
    use polars::prelude::{ParquetReader, SerReader};
    let sp = dir.join("summary.parquet");
    let file = std::fs::File::open(&sp).map_err(|e| {
        bad(format!(
            "{}: not a finished batch part: cannot read summary.parquet ({e})",
            dir.display()
        ))
    })?;
    let frame = ParquetReader::new(file).finish().map_err(|e| {
        bad(format!(
            "{}: not a readable Parquet file: {e}",
            sp.display()
        ))
    })?;
    Summary::from_frame(frame, &sp)
}

/// Without the `fleet` feature, no Parquet is read.
#[cfg(not(feature = "fleet"))]
fn read_summary(_dir: &Path) -> Result<Summary> {
    Err(without_fleet("reading a part's summary.parquet"))
}

/// The directories of parts, for a message.
fn dirs(parts: &[&Part]) -> String {
    parts
        .iter()
        .map(|p| p.dir.display().to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

/// Parts grouped by a key, for the message that says which differ.
fn differ<'a>(parts: &'a [Part], key: impl Fn(&Part) -> String) -> Option<String> {
    let mut groups: BTreeMap<String, Vec<&'a Part>> = BTreeMap::new();
    for p in parts {
        groups.entry(key(p)).or_default().push(p);
    }
    (groups.len() > 1).then(|| {
        groups
            .iter()
            .map(|(k, ps)| format!("{} ({k})", dirs(ps)))
            .collect::<Vec<_>>()
            .join(" against ")
    })
}

/// Check that the parts make one whole batch: the same run list, options
/// and split, each part once and none missing.
fn check_set(parts: &[Part]) -> Result<(PartInfo, usize)> {
    let first = parts
        .first()
        .ok_or_else(|| bad("no parts to merge".into()))?;
    if let Some(d) = differ(parts, |p| p.info.fingerprint.clone()) {
        return Err(bad(format!(
            "the parts were run over different manifests or inputs (run-list fingerprints): {d}"
        )));
    }
    if let Some(d) = differ(parts, |p| p.info.options_fingerprint.clone()) {
        return Err(bad(format!(
            "the parts were run with different analysis options (config, preset or parameter overrides): {d}"
        )));
    }
    if let Some(d) = differ(parts, |p| {
        format!(
            "split {} ways, {} runs",
            p.info.shard.n, p.info.runs_in_batch
        )
    }) {
        return Err(bad(format!("the parts split the batch differently: {d}")));
    }
    let n = first.info.shard.n;
    let mut by_k: BTreeMap<usize, Vec<&Part>> = BTreeMap::new();
    for p in parts {
        by_k.entry(p.info.shard.k).or_default().push(p);
    }
    if let Some((k, ps)) = by_k.iter().find(|(_, ps)| ps.len() > 1) {
        return Err(bad(format!("part {k}/{n} is given twice: {}", dirs(ps))));
    }
    let missing: Vec<String> = (1..=n)
        .filter(|k| !by_k.contains_key(k))
        .map(|k| format!("{k}/{n}"))
        .collect();
    if !missing.is_empty() {
        return Err(bad(format!(
            "part {} of the batch (fingerprint {}) is missing; given: {}",
            missing.join(", "),
            first.info.fingerprint,
            parts
                .iter()
                .map(|p| format!("{} in {}", p.info.shard, p.dir.display()))
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    let mut whole = first.info.clone();
    whole.shard = Shard::WHOLE;
    whole.runs_in_part = whole.runs_in_batch;
    Ok((whole, first.info.runs_in_batch))
}

/// Check that a part's summary holds exactly its shard's runs.
fn check_rows(p: &Part, total: usize) -> Result<()> {
    let rows = p
        .summary
        .rows()
        .map_err(|e| bad(format!("{}: {e}", p.dir.display())))?;
    let want: Vec<usize> = (1..=total).filter(|&i| p.info.shard.holds(i)).collect();
    let have: Vec<usize> = rows.iter().map(|r| r.index).collect();
    if have != want {
        return Err(bad(format!(
            "{}: its summary holds {} run(s), not the {} of part {} of a batch of {total} runs",
            p.dir.display(),
            have.len(),
            want.len(),
            p.info.shard
        )));
    }
    Ok(())
}

/// Merge the parts into the summary of the whole batch and its
/// `batch.json` (part 1 of 1), or say which part is missing, doubled or
/// from another batch.
pub fn merge(parts: &[Part]) -> Result<(PartInfo, Summary)> {
    let (whole, total) = check_set(parts)?;
    for p in parts {
        check_rows(p, total)?;
    }
    let summaries: Vec<Summary> = parts.iter().map(|p| p.summary.clone()).collect();
    Ok((whole, Summary::concat(&summaries)?))
}
