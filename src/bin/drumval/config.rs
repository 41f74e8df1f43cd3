//! `drumval config --print-default`: the commented default `drumval.toml`.

use std::process::ExitCode;

use crate::args::ConfigArgs;

/// Print the default configuration.
pub fn run(_args: ConfigArgs) -> anyhow::Result<ExitCode> {
    print!("{}", drumval::analysis::config::default_toml());
    Ok(ExitCode::SUCCESS)
}
