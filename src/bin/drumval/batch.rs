//! `drumval batch`: many logs (inputs or a run manifest) in parallel, or one
//! shard of them, each into a report of `--outputs` (lean by default), then
//! the summary, the claim, `index.html` and the part's `batch.json`.

use std::io::IsTerminal;
use std::process::ExitCode;

use drumval::analysis::batch::{self, Plan, RunRow, Shard};
use drumval::analysis::{claim, manifest, summary::Summary};
use drumval::error::EXIT_SOME_FAILED;

use crate::args::BatchArgs;
use crate::exit::Usage;

/// The run list: the manifest's rows, or the inputs' logs.
fn plan(args: &BatchArgs) -> anyhow::Result<Plan> {
    let opts = crate::options::analyze(&args.model, None, None)?;
    match &args.manifest {
        Some(path) => {
            let m = manifest::load(path)?;
            if m.rows.is_empty() {
                return Err(Usage(format!("batch: {} lists no runs", path.display())).into());
            }
            let per_run = |c: &std::path::Path| {
                manifest::options_for_config(c, &args.model.preset, &args.model.sets)
            };
            Ok(Plan::of_manifest(&m, &opts, &per_run))
        }
        None => {
            let (files, repeats) = batch::distinct_files(batch::expand_inputs(&args.inputs)?);
            for (again, first) in repeats {
                eprintln!(
                    "drumval: warning: {} is {} again; it is analysed once",
                    again.display(),
                    first.display()
                );
            }
            if files.is_empty() {
                return Err(Usage("batch: no log files in the inputs".into()).into());
            }
            Ok(Plan::of_files(&files, &opts))
        }
    }
}

/// Analyze every run of the inputs or the manifest (or of the shard), then
/// write `summary.csv`, `summary.parquet`, `claim.json`, `index.html` and
/// `batch.json`. Exit 3 when some runs failed, 2 when all did.
pub fn run(args: BatchArgs) -> anyhow::Result<ExitCode> {
    let plan = plan(&args)?;
    let shard = args.shard.unwrap_or(Shard::WHOLE);
    let runs = plan.shard(shard);
    let bar = indicatif::ProgressBar::new(runs.len() as u64);
    if args.quiet || !std::io::stderr().is_terminal() {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    let jobs = args.jobs.map_or_else(
        || std::thread::available_parallelism().map_or(1, |n| n.get()),
        usize::from,
    );
    let (format, outputs) = (args.format, args.outputs);
    let write = move |a: &drumval::analysis::Analysis, dir: &std::path::Path| {
        drumval::report::batch::write_run(a, dir, format, outputs)
    };
    let rows = batch::run_plan(&runs, &args.out, jobs, &write, &|| bar.inc(1))?;
    bar.finish_and_clear();
    let summary = Summary::from_rows(&rows)?;
    let claim = claim::claim(&summary)?;
    let part = plan.part_info(shard);
    drumval::report::batch::write_outputs(&args.out, &summary, &claim, &part, &|r| r.run.clone())?;
    if shard.n > 1 {
        println!(
            "part {shard} of a batch of {} runs ({}): merge the parts with drumval merge for the batch's claim",
            part.runs_in_batch, part.fingerprint
        );
    }
    finish(&rows, &claim)
}

/// The closing line, each failure on stderr, and the exit code.
pub fn finish(rows: &[RunRow], claim: &claim::Claim) -> anyhow::Result<ExitCode> {
    let failed: Vec<_> = rows.iter().filter(|r| !r.is_ok()).collect();
    println!(
        "{} runs, {} ok, {} failed; {}",
        rows.len(),
        rows.len() - failed.len(),
        failed.len(),
        claim::verdict(claim)
    );
    for r in &failed {
        eprintln!("drumval: {}: {}", r.run, r.error);
    }
    if !rows.is_empty() && failed.len() == rows.len() {
        return Err(Usage("batch: every run failed".into()).into());
    }
    if !failed.is_empty() {
        eprintln!(
            "drumval: error: {} run(s) failed; see summary.csv",
            failed.len()
        );
        return Ok(ExitCode::from(EXIT_SOME_FAILED as u8));
    }
    Ok(ExitCode::SUCCESS)
}
