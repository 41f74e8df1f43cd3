//! The 3-DOF drum model (MODEL.md §1–§5): parameters ([`params`], Table I),
//! geometry ([`geometry`], §2), the exact planar dynamics ([`dynamics`],
//! §3), the paper's trigonometric form as a cross-check ([`paper_form`],
//! §4), the excitation ([`excitation`], §5), a Dormand–Prince 5(4) solver
//! with dense output ([`solver`]), DOP853 ([`dop853`]) and
//! Adams–Bashforth–Moulton ([`adams`]), runs
//! ([`simulate`](mod@simulate)) and linear modes ([`modes`]); [`elementary`]
//! has the inlined `sin_cos` the right-hand side runs on.

// The element loops index several parallel per-element arrays (geometry,
// preload, kind, sign); an index reads more plainly than a zip of five.
#![allow(clippy::needless_range_loop)]

pub mod adams;
pub mod dop853;
pub mod dynamics;
pub mod elementary;
pub mod excitation;
pub mod geometry;
pub mod modes;
pub mod paper_form;
pub mod params;
pub mod simulate;
pub mod solver;

pub use dynamics::Drum;
pub use excitation::Direction;
pub use params::Params;
pub use simulate::{simulate, Trajectory};
pub use solver::{Method, SolverOptions};

/// Errors from the model stage.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ModelError {
    /// An unknown key or an impossible value.
    #[error("model parameter: {0}")]
    Param(String),
    #[error("solver: {0}")]
    Solver(String),
    #[error("{path}: {detail}")]
    Config { path: String, detail: String },
}
