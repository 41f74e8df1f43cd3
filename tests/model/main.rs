//! Integration tests of the model stage: Table I modes, the reference
//! traces, the paper form, energy, solver order, and diffsol as an oracle.

#[path = "../common/mod.rs"]
mod common;

mod diffsol_oracle;
mod dynamics;
