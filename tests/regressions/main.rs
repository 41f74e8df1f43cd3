//! Regressions: the inputs fuzzing found, and property tests of the
//! hardening (time-base repair, ring buffers, solver finiteness).

#[path = "../common/mod.rs"]
mod common;

mod architecture;
mod fuzz;
mod props;
