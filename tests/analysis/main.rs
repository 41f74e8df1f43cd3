//! Integration tests of the analysis stage: reconstruction and analyze
//! against synth's truth, batches and the claim (a manifest, shards and
//! their merge), and synth itself.

#[path = "../common/mod.rs"]
mod common;

mod analyze;
mod batch;
mod calibrate;
mod fleet;
mod names;
mod reconstruct;
mod synth;
mod validation;
