//! drumval: validate a 3-DOF suspended-drum vibration model against sensor
//! logs.
//!
//! The library reads top-down in one layer order, each layer using only
//! the layers below it:
//!
//! 1. [`error`] (every stage's errors and the exit codes), [`processing`]
//!    (the log of every repair, filter and estimate), [`output`] (atomic
//!    file writers) and [`alloc`] (the binary's allocator);
//! 2. [`signal`] (filters, integration, spectra), [`ode`] (the solvers) and
//!    [`sensor`] (units, full scales and scale factors);
//! 3. [`ingest`] (logs to a [`Recording`]) and [`model`] (the drum and the
//!    MPU6050 on it);
//! 4. [`analysis`] (reconstruction, comparison, batches and the claim) and
//!    [`synth`] (synthetic logs with known truth);
//! 5. [`report`] (metrics, plots and HTML).
//!
//! The `drumval` binary is a thin layer of flags over these. The model and
//! the reconstruction are specified in `docs/model.md`.

// Errors carry their context (file, line or cell, found, expected) by value;
// they are built once per failed run, never in a hot loop.
#![allow(clippy::result_large_err)]
// Every public item is documented.
#![deny(missing_docs)]

pub mod alloc;
pub mod analysis;
pub mod error;
pub mod ingest;
pub mod model;
pub mod ode;
pub mod output;
pub mod processing;
pub mod report;
pub mod sensor;
pub mod signal;
pub mod synth;

pub use error::{Error, Result};
pub use ingest::{load, IngestOptions, Recording};
