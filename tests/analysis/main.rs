//! Integration tests of the analysis stage: reconstruction and analyze
//! against synth's truth, batches and the claim, and synth itself.

#[path = "../common/mod.rs"]
mod common;

mod analyze;
mod batch;
mod reconstruct;
mod synth;
mod validation;
