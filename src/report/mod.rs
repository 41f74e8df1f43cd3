//! Report: writers for CSV, JSON, plots and HTML. Every writer writes to a
//! temporary path beside the target and renames it into place, so a failure
//! never leaves a half-written file.

pub mod analysis;
pub mod atomic;
pub mod batch;
pub mod plots;

pub use atomic::{write_atomic, write_csv};
