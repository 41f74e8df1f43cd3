//! `drumval analyze`: the main job, one log into its report directory.

use std::process::ExitCode;

use crate::args::AnalyzeArgs;

/// Analyze the log, write the report, print the summary.
pub fn run(args: AnalyzeArgs) -> anyhow::Result<ExitCode> {
    let opts = crate::options::analyze(&args.model, Some(&args.ingest), Some(&args.flags))?;
    let out = args
        .out
        .unwrap_or_else(|| drumval::report::default_report_dir(&args.file));
    let (a, files) = drumval::report::analyze_to_dir(&args.file, &opts, &out)?;
    print!("{}", drumval::report::summary_text(&a));
    eprintln!("wrote {} ({} files)", out.display(), files.len());
    Ok(ExitCode::SUCCESS)
}
