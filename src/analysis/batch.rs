//! `drumval batch`: many runs in parallel, each into its own report, and a
//! row of numbers a run for the summary ([`super::summary`]) and the claim
//! ([`super::claim`]). Each run is simulated once more with the bias torque
//! off (`B = 0`), for the claim's question whether the suspension alone
//! flips the bias.
//!
//! The runs come from inputs (files, folders, globs) or from a run manifest
//! ([`super::manifest`]), in the order given, which is the batch's run
//! list: [`Plan`]. A shard `K/N` takes the runs whose position `i` (from 1)
//! has `(i − 1) mod N = K − 1`, so the parts depend on the run list alone,
//! never on the machine or the thread count, and `N` parts cover the batch
//! once. Every batch records in `batch.json` ([`PartInfo`]) the shard and
//! the fingerprints of its run list and its options, by which the merge
//! ([`super::merge`]) checks that its parts belong together.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::analyze::{Analysis, AnalyzeOptions};
use super::manifest::Manifest;
use crate::error::{AnalysisError, ConfigError, Error, Result};

pub use super::summary::row::{RunRow, RunStatus};

/// Log file extensions a directory is searched for.
pub const LOG_EXTENSIONS: &[&str] = &["csv", "txt", "log", "xlsx", "xlsm", "xls", "ods"];

fn is_log(p: &Path) -> bool {
    let name = p
        .file_name()
        .map(|s| s.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    if name.starts_with('.') || name.ends_with(".truth.csv") {
        return false;
    }
    p.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| LOG_EXTENSIONS.contains(&e.to_ascii_lowercase().as_str()))
}

/// `*` and `?` in one path component.
fn wildcard(pat: &str, name: &str) -> bool {
    let (p, n): (Vec<char>, Vec<char>) = (pat.chars().collect(), name.chars().collect());
    let (mut pi, mut ni, mut star, mut mark) = (0, 0, None, 0);
    while ni < n.len() {
        if pi < p.len() && (p[pi] == '?' || p[pi] == n[ni]) {
            pi += 1;
            ni += 1;
        } else if pi < p.len() && p[pi] == '*' {
            star = Some(pi);
            mark = ni;
            pi += 1;
        } else if let Some(s) = star {
            pi = s + 1;
            mark += 1;
            ni = mark;
        } else {
            return false;
        }
    }
    while pi < p.len() && p[pi] == '*' {
        pi += 1;
    }
    pi == p.len()
}

/// Expand files, directories (every log inside, sorted) and globs (`*`, `?`
/// in the file name). An input that matches nothing is a usage error.
pub fn expand_inputs(inputs: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for inp in inputs {
        let s = inp.to_string_lossy();
        if inp.is_dir() {
            let mut v: Vec<PathBuf> = std::fs::read_dir(inp)
                .map_err(|e| AnalysisError::Inputs(format!("{}: {e}", inp.display())))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.is_file() && is_log(p))
                .collect();
            v.sort();
            out.extend(v);
        } else if s.contains('*') || s.contains('?') {
            let dir = inp
                .parent()
                .filter(|p| !p.as_os_str().is_empty())
                .unwrap_or(Path::new("."));
            let pat = inp
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
                .map_err(|e| AnalysisError::Inputs(format!("{}: {e}", dir.display())))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| {
                    p.is_file()
                        && wildcard(&pat, &p.file_name().unwrap_or_default().to_string_lossy())
                })
                .collect();
            v.sort();
            if v.is_empty() {
                return Err(AnalysisError::Inputs(format!("'{s}' matches no file")).into());
            }
            out.extend(v);
        } else {
            out.push(inp.clone());
        }
    }
    Ok(out)
}

/// `files` with each file kept once, at its first place, the same file
/// being the same canonical path (`run1.csv`, `./run1.csv`, a folder and a
/// file in it); and each one left out, with the one it repeats. A path that
/// cannot be resolved is kept as given (its run then fails on its own).
pub fn distinct_files(files: Vec<PathBuf>) -> (Vec<PathBuf>, Vec<(PathBuf, PathBuf)>) {
    let mut first: std::collections::HashMap<PathBuf, usize> = std::collections::HashMap::new();
    let (mut kept, mut repeats): (Vec<PathBuf>, _) = (Vec::new(), Vec::new());
    for f in files {
        let key = super::manifest::log_key(&f);
        match first.get(&key) {
            Some(&i) => repeats.push((f, kept[i].clone())),
            None => {
                first.insert(key, kept.len());
                kept.push(f);
            }
        }
    }
    (kept, repeats)
}

impl RunRow {
    fn failed(run: &Run, e: &Error) -> Self {
        Self {
            index: run.index,
            run: run.name.clone(),
            machine: run.machine.clone(),
            input: run.input.display().to_string(),
            status: RunStatus::Error,
            error: e.to_string(),
            ..RunRow::empty()
        }
    }

    fn from_analysis(run: &Run, a: &Analysis, no_b: Option<f64>) -> Self {
        let m = a.metrics().measured;
        Self {
            index: run.index,
            run: run.name.clone(),
            machine: run.machine.clone(),
            input: a.input.display().to_string(),
            status: RunStatus::Ok,
            error: String::new(),
            reliable: a.reliable && a.alpha_bias_reliable,
            direction: Some(a.direction.value),
            direction_source: Some(a.direction.source),
            orbit_direction: Some(a.orbit.0),
            speed_rpm: Some(a.speed_rpm.value),
            alpha_bias_measured_rad: a.bias.map(|b| b.value_rad),
            alpha_bias_ci95_rad: a.bias.map(|b| b.ci95_rad),
            alpha_bias_simulated_rad: Some(a.bias_simulated),
            alpha_bias_simulated_no_bias_torque_rad: no_b,
            y_rms_m: Some(m.y_rms_m),
            z_rms_m: Some(m.z_rms_m),
            alpha_rms_rad: m.alpha_rms_rad,
            y_nrmse: Some(a.comparison[0].nrmse),
            z_nrmse: Some(a.comparison[1].nrmse),
            alpha_nrmse: Some(a.comparison[2].nrmse),
        }
    }
}

/// The simulated steady-state bias of the same run with `B = 0`.
fn bias_without_torque(a: &Analysis, rtol: f64) -> Result<f64> {
    let mut p = a.params;
    p.T_bias = 0.0;
    let opts = crate::model::SolverOptions {
        rtol,
        atol: rtol * 1e-3,
        ..Default::default()
    };
    let tr = crate::model::simulate(&p, a.direction.value, &a.t, &opts)?;
    Ok(super::analyze::simulated_bias(
        &a.t,
        &tr.alpha(),
        a.rest,
        a.steady,
    ))
}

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
    /// The runs of files (as [`expand_inputs`] lists them), all with the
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
    row: &super::manifest::ManifestRow,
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

/// What writes one run's report into its directory (the report layer's
/// writer, handed down so that this layer does not depend on it).
pub type WriteRun = dyn Fn(&Analysis, &Path) -> Result<()> + Sync;

/// One run analysed and written into `out/<name>/`, or its failure.
fn run_one(run: &Run, out: &Path, write: &WriteRun) -> RunRow {
    let opts = match &run.options {
        Ok(o) => o,
        Err(e) => {
            let e = Error::Config(ConfigError::new(&e.path, e.detail.clone()));
            return RunRow::failed(run, &e);
        }
    };
    let done = crate::analysis::analyze(&run.input, opts)
        .and_then(|a| write(&a, &out.join(&run.name)).map(|()| a));
    match done {
        Ok(a) => {
            let nb = bias_without_torque(&a, opts.rtol).ok();
            RunRow::from_analysis(run, &a, nb)
        }
        Err(e) => RunRow::failed(run, &e),
    }
}

/// The files a batch writes at the top of its directory.
const BATCH_FILES: [&str; 6] = [
    "summary.csv",
    "summary.parquet",
    "claim.json",
    "batch.json",
    "index.html",
    "bias.svg",
];

/// Refuse a batch directory `out` that holds what a batch did not write:
/// its own files are replaced, so a folder of the user's (or of the logs)
/// could lose a `summary.csv` of theirs. Allowed: nothing there, or only
/// [`BATCH_FILES`], report directories drumval wrote, and hidden names.
fn check_batch_dir(out: &Path) -> Result<()> {
    let Ok(entries) = std::fs::read_dir(out) else {
        return Ok(());
    };
    let others: Vec<String> = entries
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            let report = e.path().join(crate::output::DIR_MARKER).is_file();
            let ours = name.starts_with('.') || BATCH_FILES.contains(&name.as_str()) || report;
            (!ours).then_some(name)
        })
        .collect();
    if others.is_empty() {
        return Ok(());
    }
    Err(Error::Refused {
        path: out.to_path_buf(),
        reason: format!(
            "it holds files a batch did not write ({}), and the batch's summary.csv, \
             claim.json and index.html would replace any of those names: name a new or an \
             empty directory",
            crate::output::first_names(others)
        ),
    })
}

/// Analyze every run into `out/<name>/` with `write`, `jobs` at a time;
/// `progress` is called after each run. The rows come back in the runs'
/// order.
pub fn run_plan(
    runs: &[&Run],
    out: &Path,
    jobs: usize,
    write: &WriteRun,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<RunRow>> {
    if out.exists() && !out.is_dir() {
        return Err(Error::Refused {
            path: out.to_path_buf(),
            reason: "it is a file; a batch writes a directory of reports: name a new directory or one of earlier reports".into(),
        });
    }
    check_batch_dir(out)?;
    std::fs::create_dir_all(out).map_err(|source| Error::Output {
        path: out.to_path_buf(),
        source,
    })?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .map_err(|e| Error::Internal(format!("thread pool: {e}")))?;
    let rows = pool.install(|| {
        runs.par_iter()
            .map(|run| {
                let row = run_one(run, out, write);
                progress();
                row
            })
            .collect::<Vec<RunRow>>()
    });
    Ok(rows)
}

/// Analyze every file into `out/<run>/` with `write`, in parallel, all
/// with `opts` (a whole batch of inputs; [`Plan`] and [`run_plan`] for a
/// manifest or a shard).
pub fn run_all(
    files: &[PathBuf],
    opts: &AnalyzeOptions,
    out: &Path,
    jobs: usize,
    write: &WriteRun,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<RunRow>> {
    let plan = Plan::of_files(files, opts);
    let runs: Vec<&Run> = plan.runs.iter().collect();
    run_plan(&runs, out, jobs, write, progress)
}
