//! The paper's trigonometric form (Eqs. 21–46 and the element rows of
//! Eqs. 51–52, on the geometry of Eqs. 18–20), corrected as docs/model.md
//! §4 says, kept as a separate implementation that cross-checks §3.
//!
//! Per element, with `C̄ = (y, z)`:
//! - `m̄_i = |C̄ − P_i|` (Eq. 20), `L̄_i = |C̄ + r_i − P_i|` (Eq. 19), and
//!   `θ̄_i` from Eq. 18;
//! - the angle at C, `u_i = acos((a² + m̄² − L̄²)/(2 a m̄))` (Eq. 41 read
//!   without its `π −` slip), and the angle at P,
//!   `t_i = acos((L̄² + m̄² − a²)/(2 L̄ m̄))` (Eq. 42);
//! - the 3-DOF length `L̿_i = sqrt(a² + m̄² − 2 a m̄ cos(u_i + σ_i α))` with
//!   `σ = (+1, −1, +1, −1)` (Eq. 40 corrected);
//! - `q_i = asin(a sin(u_i + σ_i α)/L̿_i) − t_i` (Eq. 44), the element's turn
//!   about P, and `θ̿_i = θ̄_i + q_i`;
//! - `cos β_i = m̄ sin(u_i + σ_i α)/L̿_i` (Eqs. 45–46);
//! - tension `k(L̿ − L) + T0` (springs) or `c·dL̿/dt` (dampers, Eq. 37's
//!   `C·a/dt`), the force on the drum along the element towards `P_i`
//!   (each component with the sign of `−e_i`, Eqs. 51–52 corrected), and
//!   the torque `−σ_i·T·cos β_i·a` (Eq. 37: tangential force times radius).
//!
//! `dL̿/dt` is carried exactly by forward-mode dual numbers. Where every
//! `|r_i| = a` this equals the exact form to rounding; on Table I the
//! dampers do not close (`|r_3| = 0.2769 m`), and `drumval modes` reports the
//! difference.

use std::ops::{Add, Div, Mul, Neg, Sub};

use super::dynamics::{Drum, State};

/// A value and its time derivative.
#[derive(Debug, Clone, Copy, PartialEq)]
struct D {
    v: f64,
    d: f64,
}

impl D {
    fn c(v: f64) -> Self {
        D { v, d: 0.0 }
    }
    fn sqrt(self) -> Self {
        let s = self.v.sqrt();
        D {
            v: s,
            d: self.d / (2.0 * s),
        }
    }
    fn cos(self) -> Self {
        D {
            v: self.v.cos(),
            d: -self.v.sin() * self.d,
        }
    }
    fn sin(self) -> Self {
        D {
            v: self.v.sin(),
            d: self.v.cos() * self.d,
        }
    }
    fn acos(self) -> Self {
        let x = self.v.clamp(-1.0, 1.0);
        D {
            v: x.acos(),
            d: -self.d / (1.0 - x * x).max(1e-300).sqrt(),
        }
    }
    fn asin(self) -> Self {
        let x = self.v.clamp(-1.0, 1.0);
        D {
            v: x.asin(),
            d: self.d / (1.0 - x * x).max(1e-300).sqrt(),
        }
    }
    fn atan2(self, x: D) -> Self {
        let r2 = self.v * self.v + x.v * x.v;
        D {
            v: self.v.atan2(x.v),
            d: (x.v * self.d - self.v * x.d) / r2,
        }
    }
}
impl Add for D {
    type Output = D;
    fn add(self, o: D) -> D {
        D {
            v: self.v + o.v,
            d: self.d + o.d,
        }
    }
}
impl Sub for D {
    type Output = D;
    fn sub(self, o: D) -> D {
        D {
            v: self.v - o.v,
            d: self.d - o.d,
        }
    }
}
impl Mul for D {
    type Output = D;
    fn mul(self, o: D) -> D {
        D {
            v: self.v * o.v,
            d: self.d * o.v + self.v * o.d,
        }
    }
}
impl Div for D {
    type Output = D;
    fn div(self, o: D) -> D {
        D {
            v: self.v / o.v,
            d: (self.d * o.v - self.v * o.d) / (o.v * o.v),
        }
    }
}
impl Neg for D {
    type Output = D;
    fn neg(self) -> D {
        D {
            v: -self.v,
            d: -self.d,
        }
    }
}

/// The rotation sign each element sees (docs/model.md §4).
pub const SIGMA: [f64; 4] = [1.0, -1.0, 1.0, -1.0];

/// Generalised suspension force `(F_y, F_z, τ)` by the paper's form.
pub fn suspension(drum: &Drum, x: &State) -> [f64; 3] {
    let q = &drum.params;
    let g = &drum.geometry;
    let y = D { v: x[0], d: x[3] };
    let z = D { v: x[1], d: x[4] };
    let al = D { v: x[2], d: x[5] };
    let a = D::c(q.a);
    let mut out = [0.0; 3];
    for i in 0..4 {
        let p = [D::c(g.p[i][0]), D::c(g.p[i][1])];
        let r = [D::c(g.r[i][0]), D::c(g.r[i][1])];
        // Eq. 20 and Eq. 19 (2-DOF lengths), Eq. 18 (2-DOF inclination).
        let cp = [y - p[0], z - p[1]];
        let mbar = (cp[0] * cp[0] + cp[1] * cp[1]).sqrt();
        let e2 = [y + r[0] - p[0], z + r[1] - p[1]];
        let lbar = (e2[0] * e2[0] + e2[1] * e2[1]).sqrt();
        let ey_sign = g.r[i][0] - g.p[i][0];
        let ez_sign = g.r[i][1] - g.p[i][1];
        let theta_bar = (e2[1] * D::c(ez_sign.signum())).atan2(e2[0] * D::c(ey_sign.signum()));
        // Eqs. 41, 42 (angles at C and at P of the triangle a, m̄, L̄).
        let u = ((a * a + mbar * mbar - lbar * lbar) / (D::c(2.0) * a * mbar)).acos();
        let t = ((lbar * lbar + mbar * mbar - a * a) / (D::c(2.0) * lbar * mbar)).acos();
        // Eq. 40 corrected.
        let ang = u + D::c(SIGMA[i]) * al;
        let lbb = (a * a + mbar * mbar - D::c(2.0) * a * mbar * ang.cos()).sqrt();
        // Eq. 44: the element's turn about P; Eq. 21: θ̿ = θ̄ + q.
        let qi = (a * ang.sin() / lbb).asin() - t;
        let theta = theta_bar + qi;
        // Eqs. 45–46: cos β = m̄ sin(u + σα)/L̿.
        let cos_beta = mbar.v * ang.v.sin() / lbb.v;
        let tension = if i < 2 {
            q.k * (lbb.v - g.l0[i]) + drum.preload[i]
        } else {
            q.c * lbb.d
        };
        // Eqs. 51–52 with the sign of −e_i.
        let fy = -tension * ey_sign.signum() * theta.v.cos();
        let fz = -tension * ez_sign.signum() * theta.v.sin();
        out[0] += fy;
        out[1] += fz;
        out[2] += -SIGMA[i] * tension * cos_beta * q.a;
    }
    out
}

/// Largest difference between the paper form and the exact form over
/// `states`, relative to the largest exact force component of each kind
/// (force and torque).
pub fn max_relative_difference(drum: &Drum, states: &[State]) -> f64 {
    let (mut dmax, mut fmax, mut tmax, mut dtmax) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for x in states {
        let exact = drum.suspension(x).0;
        let paper = suspension(drum, x);
        fmax = fmax.max(exact[0].abs()).max(exact[1].abs());
        tmax = tmax.max(exact[2].abs());
        dmax = dmax
            .max((paper[0] - exact[0]).abs())
            .max((paper[1] - exact[1]).abs());
        dtmax = dtmax.max((paper[2] - exact[2]).abs());
    }
    (dmax / fmax.max(1e-300)).max(dtmax / tmax.max(1e-300))
}
