//! The drumval command line: parse, dispatch to the subcommand, and exit
//! with the documented code (README): 0 success, 1 internal failure, 2 bad
//! input or usage, 3 some batch runs failed, 4 a fit that did not
//! converge, 128 plus the signal for a run stopped by one.

mod analyze;
mod args;
mod batch;
mod calibrate;
mod config;
mod exit;
mod filter;
mod inspect;
mod integrate;
mod merge;
mod modes;
mod options;
mod signals;
mod simulate;
mod synth;

use std::process::ExitCode;

use clap::Parser;

use args::{Cli, Command};

/// Large blocks on huge pages where Linux offers them (see the module).
#[global_allocator]
static ALLOC: drumval::alloc::LargePages = drumval::alloc::LargePages;

fn main() -> ExitCode {
    signals::stop_cleanly();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Analyze(a) => analyze::run(a),
        Command::Batch(a) => batch::run(a),
        Command::Calibrate(a) => calibrate::run(a),
        Command::Merge(a) => merge::run(a),
        Command::Config(a) => config::run(a),
        Command::Inspect(a) => inspect::run(a),
        Command::Filter(a) => filter::run(a),
        Command::Integrate(a) => integrate::run(a),
        Command::Simulate(a) => simulate::run(a),
        Command::Synth(a) => synth::run(a),
        Command::Modes(a) => modes::run(a),
    };
    result.unwrap_or_else(|e| exit::report(&e))
}
