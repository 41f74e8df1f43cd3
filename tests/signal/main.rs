//! Integration tests of the signal stage: SciPy reference vectors, the
//! parallel sweeps against the serial recursions, and properties.

#[path = "../common/mod.rs"]
mod common;

mod parallel;
mod props;
mod reference;
