//! Excitation (MODEL.md §5): the tub speed of Eq. 48 from `t0` with a
//! direction `s = ±1`, the unbalance force, and the Eq. 47 torque with a
//! direction-coupled bias.
//!
//! - `p'(t) = s·W·(1 − e^{−(t−t0)/τ})`, `W = 2πN/60`;
//!   `p(t) = s·W·((t−t0) − τ(1 − e^{−(t−t0)/τ}))`; `p'' = s·(W/τ)·e^{−(t−t0)/τ}`.
//! - `F_ub,y = m_u·ā·(p'²·cos p + p''·sin p)`,
//!   `F_ub,z = m_u·ā·(p'²·sin p − p''·cos p)`.
//! - `T_exc = A·sin(Ω(t − t0)) + s·B`. All zero before `t0`.

use serde::{Deserialize, Serialize};

use super::params::Params;

/// Tub direction seen from the front: counterclockwise is `s = +1` (MODEL.md §1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Direction {
    Ccw,
    Cw,
}

impl Direction {
    pub fn sign(self) -> f64 {
        match self {
            Direction::Ccw => 1.0,
            Direction::Cw => -1.0,
        }
    }
    pub fn parse(s: &str) -> Option<Self> {
        match s.trim().to_ascii_lowercase().as_str() {
            "ccw" | "counterclockwise" | "anticlockwise" | "+1" | "1" => Some(Direction::Ccw),
            "cw" | "clockwise" | "-1" => Some(Direction::Cw),
            _ => None,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Direction::Ccw => "ccw",
            Direction::Cw => "cw",
        }
    }
}

/// Tub angle, speed and acceleration at `t`: `(p, p', p'')`.
#[inline]
pub fn tub_motion(q: &Params, s: f64, t: f64) -> (f64, f64, f64) {
    if t < q.t0 {
        return (0.0, 0.0, 0.0);
    }
    let w = q.omega_w();
    let dt = t - q.t0;
    let e = (-dt / q.tau).exp();
    (
        s * w * (dt - q.tau * (1.0 - e)),
        s * w * (1.0 - e),
        s * (w / q.tau) * e,
    )
}

/// Tub speed in rpm at `t` (signed by direction).
pub fn tub_speed_rpm(q: &Params, s: f64, t: f64) -> f64 {
    tub_motion(q, s, t).1 * 60.0 / (2.0 * std::f64::consts::PI)
}

/// The excitation at `t`: unbalance force `(F_y, F_z)` and torque `T_exc`.
#[inline]
pub fn excitation(q: &Params, s: f64, t: f64) -> (f64, f64, f64) {
    if t < q.t0 {
        return (0.0, 0.0, 0.0);
    }
    let (p, pd, pdd) = tub_motion(q, s, t);
    let (sp, cp) = p.sin_cos();
    let mr = q.m_u * q.abar;
    let fy = mr * (pd * pd * cp + pdd * sp);
    let fz = mr * (pd * pd * sp - pdd * cp);
    let torque = q.T_amp * (q.T_omega * (t - q.t0)).sin() + s * q.T_bias;
    (fy, fz, torque)
}
