//! The 3-DOF drum model (docs/model.md §1–§6): parameters ([`params`],
//! Table I), geometry ([`geometry`], §2), the exact planar dynamics
//! ([`dynamics`], §3), the paper's trigonometric form as a cross-check
//! ([`paper_form`], §4), the excitation ([`excitation`], §5), runs of the
//! model ([`simulate`](mod@simulate)), its linear modes ([`modes`]), and the
//! MPU6050 on the drum ([`sensor`], §6). The solvers are in [`crate::ode`].

// The element loops index several parallel per-element arrays (geometry,
// preload, kind, sign); an index reads more plainly than a zip of five.
#![allow(clippy::needless_range_loop)]

pub mod dynamics;
pub mod excitation;
pub mod geometry;
pub mod modes;
pub mod paper_form;
pub mod params;
pub mod sensor;
pub mod simulate;

pub use crate::error::ModelError;
pub use crate::ode::{Method, SolverOptions};
pub use dynamics::Drum;
pub use excitation::Direction;
pub use params::Params;
pub use simulate::{simulate, Trajectory};
