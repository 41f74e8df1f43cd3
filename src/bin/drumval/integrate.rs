//! `drumval integrate`: one column through the paper's chain.

use std::process::ExitCode;

use drumval::analysis::column::{self, IntegrateJob};
use drumval::signal::ChainConfig;

use crate::args::IntegrateArgs;

/// Integrate the column and write `t,input,velocity[,displacement]`.
pub fn run(args: IntegrateArgs) -> anyhow::Result<ExitCode> {
    let chain = ChainConfig {
        order: args.order as usize,
        cutoff_hz: args.highpass,
        zero_phase: !args.causal,
        method: args.method,
        taper: args.taper,
        padlen: None,
    };
    let job = IntegrateJob {
        input: args.file,
        column: args.column,
        fs: args.fs,
        chain,
        times: args.times,
        out: args.out,
    };
    let col = column::integrate(&job, &crate::options::ingest(&args.ingest)?)?;
    eprintln!(
        "wrote {} ({} samples at {} Hz)",
        job.out.display(),
        col.data.len(),
        col.fs
    );
    Ok(ExitCode::SUCCESS)
}
