//! `drumval batch`: many runs in parallel, each into its own report, and a
//! row of numbers a run for the summary and the claim ([`super::claim`]).
//! Each run is simulated once more with the bias torque off (`B = 0`), for
//! the claim's question whether the suspension alone flips the bias.

use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::Serialize;

use super::analyze::{Analysis, AnalyzeOptions};
use super::source::Source;
use crate::error::{AnalysisError, Error, Result};
use crate::model::Direction;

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

crate::error::choice! {
    /// Whether a run of a batch was analysed.
    pub enum RunStatus("run status") {
        /// Analysed and reported.
        Ok = "ok",
        /// Failed; the row holds the error.
        Error = "error",
    }
}

/// One run's outcome: a row of `summary.csv`.
#[derive(Debug, Clone, Serialize)]
pub struct RunRow {
    /// The run's name (its file stem, made unique).
    pub run: String,
    /// The log.
    pub input: String,
    /// Whether it was analysed.
    pub status: RunStatus,
    /// The error of a failed run.
    pub error: String,
    /// False when the sensor clipped beyond what de-clipping rebuilds, or
    /// the alpha bias rests on clipped samples: such a run stays out of the
    /// claim.
    pub reliable: bool,
    /// The tub direction the model ran with.
    pub direction: Option<Direction>,
    /// Where it came from.
    pub direction_source: Option<Source>,
    /// The measured orbit's sense.
    pub orbit_direction: Option<Direction>,
    /// The plateau speed, rpm.
    pub speed_rpm: Option<f64>,
    /// The measured alpha bias, rad.
    pub alpha_bias_measured_rad: Option<f64>,
    /// Its 95 % interval, rad.
    pub alpha_bias_ci95_rad: Option<[f64; 2]>,
    /// The simulated alpha bias, rad.
    pub alpha_bias_simulated_rad: Option<f64>,
    /// The simulated alpha bias with the bias torque off (`B = 0`), rad.
    pub alpha_bias_simulated_no_bias_torque_rad: Option<f64>,
    /// Measured y RMS in the steady window, m.
    pub y_rms_m: Option<f64>,
    /// Measured z RMS in the steady window, m.
    pub z_rms_m: Option<f64>,
    /// Measured alpha RMS in the steady window, rad.
    pub alpha_rms_rad: Option<f64>,
    /// y's NRMSE in the steady window.
    pub y_nrmse: Option<f64>,
    /// z's NRMSE in the steady window.
    pub z_nrmse: Option<f64>,
    /// alpha's NRMSE in the steady window.
    pub alpha_nrmse: Option<f64>,
}

impl RunRow {
    fn failed(run: String, input: &Path, e: &Error) -> Self {
        Self {
            run,
            input: input.display().to_string(),
            status: RunStatus::Error,
            error: e.to_string(),
            reliable: false,
            direction: None,
            direction_source: None,
            orbit_direction: None,
            speed_rpm: None,
            alpha_bias_measured_rad: None,
            alpha_bias_ci95_rad: None,
            alpha_bias_simulated_rad: None,
            alpha_bias_simulated_no_bias_torque_rad: None,
            y_rms_m: None,
            z_rms_m: None,
            alpha_rms_rad: None,
            y_nrmse: None,
            z_nrmse: None,
            alpha_nrmse: None,
        }
    }

    fn from_analysis(run: String, a: &Analysis, no_b: Option<f64>) -> Self {
        let m = a.metrics().measured;
        Self {
            run,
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
            alpha_rms_rad: Some(m.alpha_rms_rad),
            y_nrmse: Some(a.comparison[0].nrmse),
            z_nrmse: Some(a.comparison[1].nrmse),
            alpha_nrmse: Some(a.comparison[2].nrmse),
        }
    }

    /// Whether the run was analysed.
    pub fn is_ok(&self) -> bool {
        self.status == RunStatus::Ok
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

/// Unique run names from file stems.
fn run_names(files: &[PathBuf]) -> Vec<String> {
    let mut seen = std::collections::HashMap::new();
    files
        .iter()
        .map(|f| {
            let stem = f
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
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

/// What writes one run's report into its directory (the report layer's
/// writer, handed down so that this layer does not depend on it).
pub type WriteRun = dyn Fn(&Analysis, &Path) -> Result<()> + Sync;

/// Analyze every file into `out/<run>/` with `write`, in parallel; `progress` is called
/// after each run.
pub fn run_all(
    files: &[PathBuf],
    opts: &AnalyzeOptions,
    out: &Path,
    jobs: usize,
    write: &WriteRun,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<RunRow>> {
    std::fs::create_dir_all(out).map_err(|source| Error::Output {
        path: out.to_path_buf(),
        source,
    })?;
    let names = run_names(files);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .map_err(|e| Error::Internal(format!("thread pool: {e}")))?;
    let rows = pool.install(|| {
        files
            .par_iter()
            .zip(names.par_iter())
            .map(|(f, name)| {
                let done = crate::analysis::analyze(f, opts)
                    .and_then(|a| write(&a, &out.join(name)).map(|()| a));
                let row = match done {
                    Ok(a) => {
                        let nb = bias_without_torque(&a, opts.rtol).ok();
                        RunRow::from_analysis(name.clone(), &a, nb)
                    }
                    Err(e) => RunRow::failed(name.clone(), f, &e),
                };
                progress();
                row
            })
            .collect::<Vec<RunRow>>()
    });
    Ok(rows)
}
