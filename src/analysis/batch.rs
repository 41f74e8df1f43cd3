//! `drumval batch`: many runs in parallel, a summary, and the paper's claim
//! that the alpha bias follows the tub direction (Discussion 2; Conclusion
//! 3), tested with the strength of the evidence.
//!
//! The test: a 2×2 table of tub direction (ccw, cw) against the sign of the
//! measured bias, over the reliable runs, and Fisher's exact test
//! (two-sided) of independence. The flip is supported when p < 0.05 and the
//! two directions' mean biases have opposite signs; not supported when
//! p ≥ 0.05; undecided (`null`) when either direction has fewer than two
//! runs. The model is checked the same way on the simulated biases, and
//! again with the bias torque off (`B = 0`), which asks whether the
//! suspension's nonlinearity alone flips the sign (docs/model.md §5: it does, by
//! about 2.5e-4 rad on Table I).

use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::Serialize;
use serde_json::json;

use crate::analysis::analyze::{Analysis, AnalyzeOptions};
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

/// One run's outcome.
#[derive(Debug, Clone, Serialize)]
pub struct RunRow {
    pub run: String,
    pub input: String,
    pub status: &'static str,
    pub error: String,
    pub reliable: bool,
    pub direction: Option<&'static str>,
    pub direction_source: String,
    pub orbit_direction: Option<&'static str>,
    pub speed_rpm: Option<f64>,
    pub alpha_bias_measured_rad: Option<f64>,
    pub alpha_bias_ci95_rad: Option<[f64; 2]>,
    pub alpha_bias_simulated_rad: Option<f64>,
    pub alpha_bias_simulated_no_bias_torque_rad: Option<f64>,
    pub y_rms_m: Option<f64>,
    pub z_rms_m: Option<f64>,
    pub alpha_rms_rad: Option<f64>,
    pub y_nrmse: Option<f64>,
    pub z_nrmse: Option<f64>,
    pub alpha_nrmse: Option<f64>,
}

impl RunRow {
    fn failed(run: String, input: &Path, e: &Error) -> Self {
        Self {
            run,
            input: input.display().to_string(),
            status: "error",
            error: e.to_string(),
            reliable: false,
            direction: None,
            direction_source: String::new(),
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
        let m = &a.metrics["measured"];
        Self {
            run,
            input: a.input.display().to_string(),
            status: "ok",
            error: String::new(),
            reliable: a.reliable,
            direction: Some(a.direction.value.name()),
            direction_source: a.direction.source.clone(),
            orbit_direction: Some(a.orbit.0.name()),
            speed_rpm: Some(a.speed_rpm.value),
            alpha_bias_measured_rad: a.bias.map(|b| b.value_rad),
            alpha_bias_ci95_rad: a.bias.map(|b| b.ci95_rad),
            alpha_bias_simulated_rad: Some(a.bias_simulated),
            alpha_bias_simulated_no_bias_torque_rad: no_b,
            y_rms_m: m["y_rms_m"].as_f64(),
            z_rms_m: m["z_rms_m"].as_f64(),
            alpha_rms_rad: m["alpha_rms_rad"].as_f64(),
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
    let al = tr.alpha();
    let (lo, hi) = crate::analysis::reconstruct::index_range(&a.t, a.steady.0, a.steady.1);
    let (rl, rh) = crate::analysis::reconstruct::index_range(&a.t, a.rest.0, a.rest.1);
    let rest = if rh > rl {
        al[rl..rh].iter().sum::<f64>() / (rh - rl) as f64
    } else {
        0.0
    };
    Ok(crate::analysis::reconstruct::hann_mean(&al, lo, hi) - rest)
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

fn ln_factorial(n: usize) -> f64 {
    (1..=n).map(|k| (k as f64).ln()).sum()
}

/// Fisher's exact test, two-sided, for the table `[[a, b], [c, d]]`: the sum
/// of the probabilities of every table with the same margins that is no more
/// likely than the observed one.
pub fn fisher_exact(a: usize, b: usize, c: usize, d: usize) -> f64 {
    let (r1, r2, c1) = (a + b, c + d, a + c);
    let n = r1 + r2;
    let lp = |x: usize| -> f64 {
        ln_factorial(r1) + ln_factorial(r2) + ln_factorial(c1) + ln_factorial(n - c1)
            - ln_factorial(n)
            - ln_factorial(x)
            - ln_factorial(r1 - x)
            - ln_factorial(c1 - x)
            - ln_factorial(r2 + x - c1)
    };
    let lo = c1.saturating_sub(r2);
    let hi = r1.min(c1);
    let p_obs = lp(a).exp();
    let mut p = 0.0;
    for x in lo..=hi {
        let px = lp(x).exp();
        if px <= p_obs * (1.0 + 1e-9) {
            p += px;
        }
    }
    p.min(1.0)
}

/// Student-t 97.5 % quantile for `df` degrees of freedom (table, then the
/// normal value).
fn t975(df: usize) -> f64 {
    const T: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
        2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
        2.052, 2.048, 2.045, 2.042,
    ];
    if df == 0 {
        f64::NAN
    } else if df <= 30 {
        T[df - 1]
    } else {
        1.96
    }
}

fn group(rows: &[&RunRow], d: &str, get: impl Fn(&RunRow) -> Option<f64>) -> serde_json::Value {
    let v: Vec<f64> = rows
        .iter()
        .filter(|r| r.direction == Some(d))
        .filter_map(|r| get(r))
        .collect();
    let n = v.len();
    let mean = if n > 0 {
        v.iter().sum::<f64>() / n as f64
    } else {
        f64::NAN
    };
    let ci = if n >= 2 {
        let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
        let h = t975(n - 1) * sd / (n as f64).sqrt();
        json!([mean - h, mean + h])
    } else {
        serde_json::Value::Null
    };
    json!({
        "n": n,
        "bias_mean_rad": if n > 0 { json!(mean) } else { serde_json::Value::Null },
        "bias_ci95_rad": ci,
        "positive": v.iter().filter(|x| **x > 0.0).count(),
        "negative": v.iter().filter(|x| **x < 0.0).count(),
    })
}

/// Whether a set of biases flips sign with direction: `Some(true/false)`,
/// `None` with fewer than two runs a direction.
fn flips(rows: &[&RunRow], get: &dyn Fn(&RunRow) -> Option<f64>) -> (Option<bool>, Option<f64>) {
    let ccw: Vec<f64> = rows
        .iter()
        .filter(|r| r.direction == Some("ccw"))
        .filter_map(|r| get(r))
        .collect();
    let cw: Vec<f64> = rows
        .iter()
        .filter(|r| r.direction == Some("cw"))
        .filter_map(|r| get(r))
        .collect();
    if ccw.len() < 2 || cw.len() < 2 {
        return (None, None);
    }
    let a = ccw.iter().filter(|x| **x > 0.0).count();
    let b = ccw.len() - a;
    let c = cw.iter().filter(|x| **x > 0.0).count();
    let d = cw.len() - c;
    let p = fisher_exact(a, b, c, d);
    let mc = ccw.iter().sum::<f64>() / ccw.len() as f64;
    let mw = cw.iter().sum::<f64>() / cw.len() as f64;
    (Some(p < 0.05 && mc.signum() != mw.signum()), Some(p))
}

/// `claim.json`: the evidence that the alpha bias follows the tub direction.
pub fn claim(rows: &[RunRow]) -> serde_json::Value {
    let ok: Vec<&RunRow> = rows.iter().filter(|r| r.status == "ok").collect();
    let reliable: Vec<&RunRow> = ok
        .iter()
        .copied()
        .filter(|r| r.reliable && r.alpha_bias_measured_rad.is_some())
        .collect();
    let meas = |r: &RunRow| r.alpha_bias_measured_rad;
    let sim = |r: &RunRow| r.alpha_bias_simulated_rad;
    let sim0 = |r: &RunRow| r.alpha_bias_simulated_no_bias_torque_rad;
    let (supported, p) = flips(&reliable, &meas);
    let (model, _) = flips(&reliable, &sim);
    let (model0, _) = flips(&reliable, &sim0);
    let labelled: Vec<&&RunRow> = ok
        .iter()
        .filter(|r| !r.direction_source.starts_with("estimated"))
        .collect();
    let agree = labelled
        .iter()
        .filter(|r| r.direction == r.orbit_direction)
        .count();
    let mut notes = Vec::new();
    let excluded = ok.len() - reliable.len();
    if excluded > 0 {
        notes.push(format!("{excluded} run(s) left out of the test: clipped (unreliable) or without a measured bias"));
    }
    let failed = rows.len() - ok.len();
    if failed > 0 {
        notes.push(format!("{failed} run(s) failed and are not counted"));
    }
    let n_ccw = reliable
        .iter()
        .filter(|r| r.direction == Some("ccw"))
        .count();
    let n_cw = reliable
        .iter()
        .filter(|r| r.direction == Some("cw"))
        .count();
    if supported.is_none() {
        notes.push(format!(
            "too little evidence to test the claim: {n_ccw} ccw and {n_cw} cw reliable run(s); at least two of each are needed"
        ));
    }
    if ok
        .iter()
        .any(|r| r.direction_source.starts_with("estimated"))
    {
        notes.push("some directions were estimated from the orbit, not given: their agreement is not evidence".into());
    }
    notes.push("the measured bias depends on the assumed torque only through the comparison; a torque fitted to the log makes the simulated bias no independent test".into());
    json!({
        "runs": rows.len(),
        "runs_ok": ok.len(),
        "runs_in_test": reliable.len(),
        "ccw": group(&reliable, "ccw", meas),
        "cw": group(&reliable, "cw", meas),
        "sign_flip_supported": supported,
        "p_value": p,
        "method": "Fisher's exact test (two-sided) of tub direction against the sign of the measured alpha bias, reliable runs only; supported when p < 0.05 and the mean biases of the two directions have opposite signs",
        "model_reproduces": model,
        "model_reproduces_without_bias_torque": model0,
        "simulated": {"ccw": group(&reliable, "ccw", sim), "cw": group(&reliable, "cw", sim)},
        "simulated_without_bias_torque": {"ccw": group(&reliable, "ccw", sim0), "cw": group(&reliable, "cw", sim0)},
        "direction_label_agreement": {"labelled": labelled.len(), "agree": agree, "disagree": labelled.len() - agree},
        "notes": notes,
    })
}

/// The verdict in words.
pub fn verdict(c: &serde_json::Value) -> String {
    let p = c["p_value"].as_f64();
    match (c["sign_flip_supported"].as_bool(), p) {
        (Some(true), Some(p)) => format!(
            "Supported: the alpha bias has opposite signs for the two tub directions (ccw mean {:.3e} rad, cw mean {:.3e} rad; Fisher's exact test p = {p:.3e}). The model {} the flip{}.",
            c["ccw"]["bias_mean_rad"].as_f64().unwrap_or(f64::NAN),
            c["cw"]["bias_mean_rad"].as_f64().unwrap_or(f64::NAN),
            if c["model_reproduces"].as_bool() == Some(true) { "reproduces" } else { "does not reproduce" },
            if c["model_reproduces_without_bias_torque"].as_bool() == Some(true) { ", even without the bias torque (the suspension's nonlinearity alone)" } else { "" }
        ),
        (Some(false), Some(p)) => format!("Not supported by these runs: the sign of the bias does not separate the directions (Fisher's exact test p = {p:.3e})."),
        _ => "Undecided: too little evidence (at least two reliable runs of each direction are needed).".to_string(),
    }
}

/// Direction name helper for callers.
pub fn direction_name(d: Direction) -> &'static str {
    d.name()
}
