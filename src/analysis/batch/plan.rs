//! A batch's run list ([`Plan`]): the runs of files or of a manifest's
//! rows, each with its options, and the fingerprints of the list and the
//! options; a shard `K/N` of it ([`Shard`]); and what `batch.json` records
//! of a part ([`PartInfo`]), by which the merge checks its parts.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::analysis::analyze::AnalyzeOptions;
use crate::analysis::manifest::{Manifest, ManifestRow};
use crate::error::{AnalysisError, ConfigError, Result};

/// Unique run names from file stems, in order: a repeated stem gets `_2`,
/// `_3`, ...
fn run_names<'a>(files: impl IntoIterator<Item = &'a Path>) -> Vec<String> {
    let mut seen = std::collections::HashMap::new();
    files
        .into_iter()
        .map(|f| {
            let stem = f
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .filter(|s| !s.is_empty())
                .unwrap_or_else(|| "run".into());
            let n = seen.entry(stem.clone()).or_insert(0usize);
            *n += 1;
            if *n == 1 {
                stem
            } else {
                format!("{stem}_{n}")
            }
        })
        .collect()
}

/// One part of a batch split `N` ways: the `K`-th, from 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// Which part, `1..=n`.
    pub k: usize,
    /// Of how many.
    pub n: usize,
}

impl Shard {
    /// The whole batch: part 1 of 1.
    pub const WHOLE: Shard = Shard { k: 1, n: 1 };

    /// Whether the run at `index` (from 1) of the run list is in this part.
    pub fn holds(&self, index: usize) -> bool {
        (index - 1) % self.n == self.k - 1
    }

    /// How many of a batch of `total` runs this part holds.
    pub fn count(&self, total: usize) -> usize {
        (1..=total).filter(|&i| self.holds(i)).count()
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

impl std::str::FromStr for Shard {
    type Err = AnalysisError;

    /// `K/N` with `1 ≤ K ≤ N`.
    fn from_str(s: &str) -> std::result::Result<Self, Self::Err> {
        let bad = || AnalysisError::Options(format!("shard '{s}': expected K/N with 1 <= K <= N"));
        let (k, n) = s.trim().split_once('/').ok_or_else(bad)?;
        let k: usize = k.trim().parse().map_err(|_| bad())?;
        let n: usize = n.trim().parse().map_err(|_| bad())?;
        if k == 0 || k > n {
            return Err(bad());
        }
        Ok(Shard { k, n })
    }
}

/// One run of a batch: what to analyze and how.
#[derive(Debug)]
pub struct Run {
    /// Its position in the run list, from 1.
    pub index: usize,
    /// Its name, unique in the batch: the report's directory.
    pub name: String,
    /// The log.
    pub input: PathBuf,
    /// The machine label.
    pub machine: Option<String>,
    /// The run's options, or why it cannot run (a manifest row's problem,
    /// a per-run config that cannot be read).
    pub options: std::result::Result<Arc<AnalyzeOptions>, ConfigError>,
}

/// A batch's run list and the fingerprints that identify it.
#[derive(Debug)]
pub struct Plan {
    /// The runs, in order.
    pub runs: Vec<Run>,
    /// The run list's fingerprint: the manifest's normalized content (or
    /// the inputs) and the run names.
    pub fingerprint: String,
    /// The options' fingerprint: the batch's analysis options and those of
    /// every per-run config.
    pub options_fingerprint: String,
}

/// 64-bit FNV-1a, fixed across machines and Rust versions (unlike the
/// standard library's hasher), over `parts`, each ended by a separator.
pub fn fingerprint<'a>(parts: impl IntoIterator<Item = &'a str>) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for p in parts {
        for b in p.bytes().chain([0x1e]) {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    format!("fnv1a64:{h:016x}")
}

/// The options' fingerprint: their full debug form (every field, numbers
/// exactly).
fn options_fingerprint<'a>(opts: impl IntoIterator<Item = &'a AnalyzeOptions>) -> String {
    let forms: Vec<String> = opts.into_iter().map(|o| format!("{o:?}")).collect();
    fingerprint(forms.iter().map(String::as_str))
}

impl Plan {
    /// The runs of files (as [`super::inputs::expand_inputs`] lists them), all with the
    /// same options.
    pub fn of_files(files: &[PathBuf], opts: &AnalyzeOptions) -> Self {
        let names = run_names(files.iter().map(PathBuf::as_path));
        let opts = Arc::new(opts.clone());
        let runs: Vec<Run> = files
            .iter()
            .zip(names)
            .enumerate()
            .map(|(i, (f, name))| Run {
                index: i + 1,
                name,
                input: f.clone(),
                machine: None,
                options: Ok(opts.clone()),
            })
            .collect();
        let listed: Vec<String> = runs
            .iter()
            .map(|r| format!("{}\u{1f}{}", r.name, r.input.display()))
            .collect();
        let fp = fingerprint(std::iter::once("inputs").chain(listed.iter().map(String::as_str)));
        Plan {
            runs,
            fingerprint: fp,
            options_fingerprint: options_fingerprint([opts.as_ref()]),
        }
    }

    /// The runs of a manifest, each with the batch's options or its own
    /// config's (`per_run` makes them), and the row's values over them.
    pub fn of_manifest(
        m: &Manifest,
        opts: &AnalyzeOptions,
        per_run: &dyn Fn(&Path) -> Result<AnalyzeOptions>,
    ) -> Self {
        let names = run_names(m.rows.iter().map(|r| Path::new(&r.file_cell)));
        let mut configs: BTreeMap<PathBuf, std::result::Result<AnalyzeOptions, String>> =
            BTreeMap::new();
        for c in m.rows.iter().filter_map(|r| r.config.as_ref()) {
            if !configs.contains_key(c) {
                configs.insert(c.clone(), per_run(c).map_err(|e| e.to_string()));
            }
        }
        let runs = m
            .rows
            .iter()
            .zip(names)
            .enumerate()
            .map(|(i, (row, name))| Run {
                index: i + 1,
                name,
                input: row
                    .file
                    .clone()
                    .unwrap_or_else(|| PathBuf::from(&row.file_cell)),
                machine: row.machine.clone(),
                options: row_options(m, row, opts, &configs),
            })
            .collect::<Vec<Run>>();
        let listed: Vec<String> = runs.iter().map(|r| r.name.clone()).collect();
        let content = std::iter::once("manifest")
            .chain(m.normalized.iter().map(String::as_str))
            .chain(listed.iter().map(String::as_str));
        let config_opts = configs.values().filter_map(|c| c.as_ref().ok());
        Plan {
            runs,
            fingerprint: fingerprint(content),
            options_fingerprint: options_fingerprint(std::iter::once(opts).chain(config_opts)),
        }
    }

    /// The runs of one shard.
    pub fn shard(&self, shard: Shard) -> Vec<&Run> {
        self.runs.iter().filter(|r| shard.holds(r.index)).collect()
    }

    /// What `batch.json` records of this plan's part `shard`.
    pub fn part_info(&self, shard: Shard) -> PartInfo {
        PartInfo {
            format: PART_FORMAT,
            fingerprint: self.fingerprint.clone(),
            options_fingerprint: self.options_fingerprint.clone(),
            shard,
            runs_in_batch: self.runs.len(),
            runs_in_part: shard.count(self.runs.len()),
        }
    }
}

/// A manifest row's options: its config's (or the batch's) with the row's
/// values over them, or the row's problem.
fn row_options(
    m: &Manifest,
    row: &ManifestRow,
    opts: &AnalyzeOptions,
    configs: &BTreeMap<PathBuf, std::result::Result<AnalyzeOptions, String>>,
) -> std::result::Result<Arc<AnalyzeOptions>, ConfigError> {
    if let Some(e) = m.row_error(row) {
        return Err(e);
    }
    let mut o = match row.config.as_ref().map(|c| (c, &configs[c])) {
        None => opts.clone(),
        Some((_, Ok(c))) => c.clone(),
        Some((c, Err(e))) => {
            return Err(ConfigError::new(
                &m.path,
                format!("row {}, column config: {}: {e}", row.row, c.display()),
            ))
        }
    };
    row.values.apply(&mut o);
    Ok(Arc::new(o))
}

/// The version of `batch.json`'s layout.
pub const PART_FORMAT: u32 = 1;

/// `batch.json`: which part of which batch a directory holds.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct PartInfo {
    /// The layout's version ([`PART_FORMAT`]).
    pub format: u32,
    /// The run list's fingerprint ([`Plan::fingerprint`]).
    pub fingerprint: String,
    /// The options' fingerprint ([`Plan::options_fingerprint`]).
    pub options_fingerprint: String,
    /// The part: `k` of `n` (1 of 1 for a whole batch).
    pub shard: Shard,
    /// Runs in the whole batch.
    pub runs_in_batch: usize,
    /// Runs in this part.
    pub runs_in_part: usize,
}
