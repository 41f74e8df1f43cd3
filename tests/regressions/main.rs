//! Regressions: the inputs fuzzing found, and property tests of the
//! hardening (time-base repair, ring buffers, solver finiteness), the
//! house rules (architecture) and the commands the README gives.

#[path = "../common/mod.rs"]
mod common;

mod architecture;
mod commands;
mod fuzz;
mod props;
