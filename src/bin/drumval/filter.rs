//! `drumval filter`: one column through a Butterworth filter.

use std::process::ExitCode;

use drumval::analysis::column::{self, FilterJob};
use drumval::signal::Band;

use crate::args::FilterArgs;
use crate::exit::Usage;

/// Filter the column and write `t,filtered`.
pub fn run(args: FilterArgs) -> anyhow::Result<ExitCode> {
    let band = match (args.highpass, args.lowpass, args.bandpass) {
        (Some(f), None, None) => Band::Highpass(f),
        (None, Some(f), None) => Band::Lowpass(f),
        (None, None, Some([lo, hi])) => Band::Bandpass(lo, hi),
        _ => {
            return Err(
                Usage("give one of --highpass HZ, --lowpass HZ or --bandpass LO,HI".into()).into(),
            )
        }
    };
    let job = FilterJob {
        input: args.file,
        column: args.column,
        fs: args.fs,
        band,
        order: args.order as usize,
        causal: args.causal,
        out: args.out,
    };
    let col = column::filter(&job, &crate::options::ingest(&args.ingest)?)?;
    eprintln!(
        "wrote {} ({} samples at {} Hz)",
        job.out.display(),
        col.data.len(),
        col.fs
    );
    Ok(ExitCode::SUCCESS)
}
