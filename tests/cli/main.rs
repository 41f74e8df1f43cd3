//! The binary end to end: modes, simulate, filter and integrate against
//! the references, error exits, and no partial outputs when killed.

#[path = "../common/mod.rs"]
mod common;

mod help;
mod model_cli;
mod no_partial_outputs;
mod report_html;
mod signal_cli;
mod user_files;
