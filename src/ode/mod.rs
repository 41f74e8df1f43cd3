//! ODE solvers for `x' = f(t, x)` with dense output, one method a file:
//! Dormand–Prince 5(4) (`dp54.rs`), DOP853 (`dop853.rs`) and
//! Adams–Bashforth–Moulton PECE (`adams.rs`, its AVX2 rows in `rows.rs`),
//! driven by [`solve_at`] (`solve.rs`), which integrates across the
//! right-hand side's breaks and serves the states at requested times. The
//! methods stand on `system.rs` (the system trait, the options and
//! counters) and `step.rs` (the step helpers they share); the driver
//! dispatches to them from above. The crate-internal `elementary` holds the
//! inlined `sin_cos` and `atan` that the drum's right-hand side runs on
//! (docs/model.md §3, §5).
//!
//! This layer knows nothing of the drum: a system implements [`OdeSystem`]
//! (or [`Rhs`]). Every buffer is a fixed-size array; the stepping loops
//! allocate nothing.

// The stage and history loops index several parallel arrays (stages,
// coefficients, differences); an index reads more plainly than a zip.
#![allow(clippy::needless_range_loop)]

mod adams;
mod dop853;
mod dp54;
pub(crate) mod elementary;
mod rows;
mod solve;
mod step;
mod system;

pub use solve::solve_at;
pub use system::{Method, OdeSystem, Rhs, SolverOptions, SolverStats, MIN_RTOL};
