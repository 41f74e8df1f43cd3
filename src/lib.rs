//! drumval: validate a 3-DOF suspended-drum vibration model against sensor
//! logs.
//!
//! The pipeline reads top-down, one module a stage:
//! [`ingest`] (logs → [`ingest::Recording`]) → [`signal`] (filters,
//! integration, spectra). Every repair, filter and estimate is recorded in a
//! [`processing::ProcessingLog`].

// Errors carry their context (file, line or cell, found, expected) by value;
// they are built once per failed run, never in a hot loop.
#![allow(clippy::result_large_err)]

pub mod analyze;
pub mod batch;
pub mod commands;
pub mod compare;
pub mod config;
pub mod error;
pub mod ingest;
pub mod model;
pub mod processing;
pub mod reconstruct;
pub mod report;
pub mod sensor;
pub mod sidecar;
pub mod signal;
pub mod synth;

pub use error::{Error, Result};
pub use ingest::{load, IngestOptions, Recording};
