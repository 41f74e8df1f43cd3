//! `drumval analyze`: the main job, one log into its report directory
//! (lean by default, `--outputs full` for every series and figure).

use std::process::ExitCode;

use crate::args::AnalyzeArgs;

/// Analyze the log, write the report, print the summary.
pub fn run(args: AnalyzeArgs) -> anyhow::Result<ExitCode> {
    let opts = crate::options::analyze(&args.model, Some(&args.ingest), Some(&args.flags))?;
    let out = args
        .out
        .unwrap_or_else(|| drumval::report::default_report_dir(&args.file));
    let a = drumval::analysis::analyze(&args.file, &opts)?;
    let files = drumval::report::write_report_with(&a, &out, args.outputs)?;
    print!("{}", drumval::report::summary_text(&a));
    eprintln!("wrote {} ({} files)", out.display(), files.len());
    Ok(ExitCode::SUCCESS)
}
