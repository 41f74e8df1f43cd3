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
//!
//! The inputs are expanded in [`inputs`], the run list and its shards are
//! [`plan`]'s; this file runs a plan and makes each run's row.

pub mod inputs;
pub mod plan;

use std::path::{Path, PathBuf};

use rayon::prelude::*;

use super::analyze::{Analysis, AnalyzeOptions};
use crate::error::{ConfigError, Error, Result};

pub use super::summary::row::{RunRow, RunStatus};
pub use inputs::{distinct_files, expand_inputs, LOG_EXTENSIONS};
pub use plan::{fingerprint, PartInfo, Plan, Run, Shard, PART_FORMAT};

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

/// The simulated steady-state bias of the same run with `B = 0`, solved
/// with the run's tolerance `rtol`. The bias is alpha's mean at rest and in
/// the steady window, so the run is solved up to the steady window's end
/// only, for its states alone (no accelerations or element records).
pub fn bias_without_torque(a: &Analysis, rtol: f64) -> Result<f64> {
    let mut p = a.params;
    p.T_bias = 0.0;
    p.validate()?;
    let opts = crate::model::SolverOptions {
        rtol,
        atol: rtol * 1e-3,
        ..Default::default()
    };
    let n = (a.t.partition_point(|&t| t < a.steady.1) + 1).min(a.t.len());
    let times = &a.t[..n];
    let drum = crate::model::Drum::new(p, a.direction.value.sign());
    let mut states = vec![[0.0; 6]; n];
    crate::model::simulate::states_into(&drum, [0.0; 6], times, &opts, &mut states)?;
    let alpha: Vec<f64> = states.iter().map(|s| s[2]).collect();
    Ok(super::analyze::simulated_bias(
        times, &alpha, a.rest, a.steady,
    ))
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The bias without the torque, solved to the steady window's end,
    /// is the one of the whole run simulated (within 1e-9 of it).
    #[test]
    fn the_bias_without_torque_needs_the_run_up_to_the_steady_window_only() {
        let log = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/run1.csv");
        let opts = AnalyzeOptions::default();
        let a = crate::analysis::analyze(&log, &opts).unwrap();
        assert!(a.steady.1 < a.t[a.t.len() - 1] - 1.0, "{:?}", a.steady);
        let mut p = a.params;
        p.T_bias = 0.0;
        let solver = crate::model::SolverOptions {
            rtol: opts.rtol,
            atol: opts.rtol * 1e-3,
            ..Default::default()
        };
        let whole = crate::model::simulate(&p, a.direction.value, &a.t, &solver).unwrap();
        let want = super::super::analyze::simulated_bias(&a.t, &whole.alpha(), a.rest, a.steady);
        let got = bias_without_torque(&a, opts.rtol).unwrap();
        assert!(want.abs() > 1e-5, "{want}");
        assert!(
            (got - want).abs() <= 1e-9 * want.abs(),
            "{got} against {want}"
        );
    }
}
