//! The crate-wide error type and the exit-code contract.
//!
//! Each pipeline stage has its own `thiserror` enum with the context a user
//! needs (file, line or cell, what was expected and what was found). This
//! module gathers them into [`Error`] and maps each class to the documented
//! exit code: 2 for bad input or usage, 1 for an internal failure.

use std::path::PathBuf;

/// Exit code for bad input, an impossible configuration or a usage error.
pub const EXIT_BAD_INPUT: i32 = 2;
/// Exit code for an internal failure (a bug, or an I/O failure on output).
pub const EXIT_INTERNAL: i32 = 1;
/// Exit code of `batch` when some, but not all, runs failed.
pub const EXIT_SOME_FAILED: i32 = 3;

/// Any drumval library error.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Ingest(#[from] crate::ingest::IngestError),
    #[error(transparent)]
    Config(#[from] crate::config::ConfigError),
    #[error(transparent)]
    Signal(#[from] crate::signal::SignalError),
    #[error(transparent)]
    Model(#[from] crate::model::ModelError),
    /// The log cannot be analyzed as asked (no spin, no steady window, a
    /// missing axis): bad input, not a bug.
    #[error("{0}")]
    Analysis(String),
    #[error("cannot write {path}: {source}")]
    Output {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{0}")]
    Internal(String),
}

impl Error {
    /// The process exit code this error maps to.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Ingest(_)
            | Error::Config(_)
            | Error::Signal(_)
            | Error::Model(_)
            | Error::Analysis(_) => EXIT_BAD_INPUT,
            Error::Output { .. } | Error::Internal(_) => EXIT_INTERNAL,
        }
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;
