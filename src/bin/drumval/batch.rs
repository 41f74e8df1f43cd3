//! `drumval batch`: many logs in parallel, the summary, the claim.

use std::io::IsTerminal;
use std::process::ExitCode;

use drumval::analysis::batch;
use drumval::error::EXIT_SOME_FAILED;

use crate::args::BatchArgs;
use crate::exit::Usage;

/// Analyze every log of the inputs, then write `summary.csv`, `claim.json`
/// and `index.html`. Exit 3 when some runs failed, 2 when all did.
pub fn run(args: BatchArgs) -> anyhow::Result<ExitCode> {
    let opts = crate::options::analyze(&args.model, None, None)?;
    let files = batch::expand_inputs(&args.inputs)?;
    if files.is_empty() {
        return Err(Usage("batch: no log files in the inputs".into()).into());
    }
    let bar = indicatif::ProgressBar::new(files.len() as u64);
    if args.quiet || !std::io::stderr().is_terminal() {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    let jobs = args.jobs.map_or_else(
        || std::thread::available_parallelism().map_or(1, |n| n.get()),
        usize::from,
    );
    let write = |a: &drumval::analysis::Analysis, dir: &std::path::Path| {
        drumval::report::write_report(a, dir).map(|_| ())
    };
    let rows = batch::run_all(&files, &opts, &args.out, jobs, &write, &|| bar.inc(1))?;
    bar.finish_and_clear();
    let claim = drumval::analysis::claim::claim(&rows);
    drumval::report::batch::write_outputs(&args.out, &rows, &claim)?;
    let failed: Vec<_> = rows.iter().filter(|r| !r.is_ok()).collect();
    println!(
        "{} runs, {} ok, {} failed; {}",
        rows.len(),
        rows.len() - failed.len(),
        failed.len(),
        drumval::analysis::claim::verdict(&claim)
    );
    for r in &failed {
        eprintln!("drumval: {}: {}", r.run, r.error);
    }
    if failed.len() == rows.len() {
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
