//! The 3-DOF drum model (docs/model.md §1–§6): parameters ([`params`],
//! Table I, checked by [`Params::validate`]), geometry ([`geometry`], §2),
//! the exact planar dynamics ([`dynamics`], §3), the paper's trigonometric
//! form as a cross-check ([`paper_form`], §4), the excitation
//! ([`excitation`], §5), runs of the model ([`simulate`](mod@simulate)), its
//! linear modes ([`modes`]), and the MPU6050 on the drum ([`sensor`], §6).
//! The solvers are in [`crate::ode`].
//!
//! # Example
//!
//! Five seconds of Table I from rest at the static state, the tub starting
//! at `t0 = 0` counterclockwise, without the Eq. 47 motor torque (whose
//! printed 300 N·m is implausible for this drum, docs/model.md §5): the
//! unbalance alone shakes the drum as the tub runs up (Eq. 48).
//!
//! ```
//! use drumval::model::{simulate, Direction, Params, SolverOptions};
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let mut p = Params::paper();
//! p.T_amp = 0.0; // N·m
//! p.T_bias = 0.0; // N·m
//! let times: Vec<f64> = (0..=5000).map(|i| i as f64 * 1e-3).collect(); // s
//! let run = simulate(&p, Direction::Ccw, &times, &SolverOptions::default())?;
//! let peak = run.y().iter().fold(0.0f64, |m, v| m.max(v.abs()));
//! println!("peak |y| over 5 s: {:.2} mm", peak * 1e3);
//! assert!((1e-3..0.05).contains(&peak), "{peak} m");
//! # Ok(())
//! # }
//! ```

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
mod validate;

pub use crate::error::ModelError;
pub use crate::ode::{Method, SolverOptions};
pub use dynamics::Drum;
pub use excitation::Direction;
pub use params::Params;
pub use simulate::{simulate, Trajectory};
