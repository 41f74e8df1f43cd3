//! `drumval inspect`: read a log and say what was found.

use std::process::ExitCode;

use anyhow::Context;

use crate::args::InspectArgs;

/// Describe a log: format, columns, units, time base, repairs.
pub fn run(args: InspectArgs) -> anyhow::Result<ExitCode> {
    let opts = crate::options::ingest(&args.ingest)?;
    let rec = drumval::ingest::load(&args.file, &opts)?;
    if args.json {
        let s =
            serde_json::to_string_pretty(&rec.summary_json()).context("serialising the summary")?;
        println!("{s}");
    } else {
        print!("{}", rec.summary_text());
    }
    Ok(ExitCode::SUCCESS)
}
