//! The exact planar rigid-body dynamics (MODEL.md §3), the default form.
//!
//! With `R(α)` the rotation and `J·r = (−r_z, r_y)`:
//! `A_i = C + R r_i`, `A_i' = C' + α'·J R r_i`, `e_i = A_i − P_i`,
//! `l_i = |e_i|`, `u_i = e_i/l_i`, `l_i' = u_i·A_i'`; spring tension
//! `T_i = k(l_i − L_i) + T0_i`, damper `T_i = c·l_i'`; force on the drum
//! `F_i = −T_i u_i`, torque `τ_i = (R r_i) × F_i`; and
//! `M y'' = ΣF_iy + F_ub,y`, `M z'' = ΣF_iz + F_ub,z − M g`,
//! `I α'' = Στ_i + T_exc`. With gravity on, the springs carry the weight as
//! the preload `T0 = M g / (−(u_1z + u_2z))` so the static state is an
//! equilibrium (Table I: 119.8307 N).

use super::excitation::excitation;
use super::geometry::{Geometry, IS_SPRING};
use super::params::{Params, GRAVITY};

/// State `(y, z, α, y', z', α')`.
pub type State = [f64; 6];

/// Per-element quantities at a state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Elements {
    pub length: [f64; 4],
    pub rate: [f64; 4],
    pub tension: [f64; 4],
    /// Inclination from the horizontal, `atan(|e_z| / |e_y|)`, rad (Fig. 27).
    pub theta: [f64; 4],
}

/// The drum model, ready to evaluate: parameters, geometry, preload, direction.
#[derive(Debug, Clone, Copy)]
pub struct Drum {
    pub params: Params,
    pub geometry: Geometry,
    /// Static preload per element (springs only, with gravity on).
    pub preload: [f64; 4],
    /// Direction sign `s`.
    pub s: f64,
    /// Excitation on (false: free response, for modes and energy checks).
    pub forced: bool,
}

impl Drum {
    pub fn new(params: Params, s: f64) -> Self {
        let geometry = Geometry::new(&params);
        let mut preload = [0.0; 4];
        if params.gravity {
            let uz = |i: usize| (geometry.r[i][1] - geometry.p[i][1]) / geometry.l0[i];
            let t0 = params.M * GRAVITY / (-(uz(0) + uz(1)));
            preload[0] = t0;
            preload[1] = t0;
        }
        Self {
            params,
            geometry,
            preload,
            s,
            forced: true,
        }
    }

    /// Element lengths, rates, tensions and angles, and the generalised
    /// suspension force `(F_y, F_z, τ)` at a state.
    #[inline]
    pub fn suspension(&self, x: &State) -> ([f64; 3], Elements) {
        let (y, z, al, yd, zd, ald) = (x[0], x[1], x[2], x[3], x[4], x[5]);
        let (sa, ca) = al.sin_cos();
        let g = &self.geometry;
        let q = &self.params;
        let mut f = [0.0; 3];
        let mut el = Elements::default();
        for i in 0..4 {
            let [rx, rz] = g.r[i];
            let rr = [ca * rx - sa * rz, sa * rx + ca * rz];
            let e = [y + rr[0] - g.p[i][0], z + rr[1] - g.p[i][1]];
            let l = (e[0] * e[0] + e[1] * e[1]).sqrt();
            let u = [e[0] / l, e[1] / l];
            let ad = [yd - ald * rr[1], zd + ald * rr[0]];
            let ld = u[0] * ad[0] + u[1] * ad[1];
            let t = if IS_SPRING[i] {
                q.k * (l - g.l0[i]) + self.preload[i]
            } else {
                q.c * ld
            };
            let fy = -t * u[0];
            let fz = -t * u[1];
            f[0] += fy;
            f[1] += fz;
            f[2] += rr[0] * fz - rr[1] * fy;
            el.length[i] = l;
            el.rate[i] = ld;
            el.tension[i] = t;
            el.theta[i] = e[1].abs().atan2(e[0].abs());
        }
        (f, el)
    }

    /// The generalised suspension force `(F_y, F_z, τ)` alone: the same
    /// sums as [`Drum::suspension`] without the per-element record (whose
    /// four `atan2` for the inclinations cost more than the forces), for
    /// the solver's hot loop.
    #[inline]
    pub fn forces(&self, x: &State) -> [f64; 3] {
        let (y, z, al, yd, zd, ald) = (x[0], x[1], x[2], x[3], x[4], x[5]);
        let (sa, ca) = al.sin_cos();
        let g = &self.geometry;
        let q = &self.params;
        let mut f = [0.0; 3];
        for i in 0..4 {
            let [rx, rz] = g.r[i];
            let rr = [ca * rx - sa * rz, sa * rx + ca * rz];
            let e = [y + rr[0] - g.p[i][0], z + rr[1] - g.p[i][1]];
            let l = (e[0] * e[0] + e[1] * e[1]).sqrt();
            let t = if IS_SPRING[i] {
                q.k * (l - g.l0[i]) + self.preload[i]
            } else {
                let ad = [yd - ald * rr[1], zd + ald * rr[0]];
                q.c * (e[0] * ad[0] + e[1] * ad[1]) / l
            };
            // F = −T·u = −(T/l)·e.
            let s = -t / l;
            let (fy, fz) = (s * e[0], s * e[1]);
            f[0] += fy;
            f[1] += fz;
            f[2] += rr[0] * fz - rr[1] * fy;
        }
        f
    }

    /// The right-hand side `x' = f(t, x)`.
    #[inline]
    pub fn rhs(&self, t: f64, x: &State, dx: &mut State) {
        let f = self.forces(x);
        let q = &self.params;
        let (fy, fz, tq) = if self.forced {
            excitation(q, self.s, t)
        } else {
            (0.0, 0.0, 0.0)
        };
        let grav = if q.gravity { q.M * GRAVITY } else { 0.0 };
        dx[0] = x[3];
        dx[1] = x[4];
        dx[2] = x[5];
        dx[3] = (f[0] + fy) / q.M;
        dx[4] = (f[1] + fz - grav) / q.M;
        dx[5] = (f[2] + tq) / q.I;
    }

    /// Total mechanical energy: kinetic + spring (with preload) + gravity.
    /// Conserved when `c = 0` and the excitation is off.
    pub fn energy(&self, x: &State) -> f64 {
        let q = &self.params;
        let (_, el) = self.suspension(x);
        let mut e = 0.5 * q.M * (x[3] * x[3] + x[4] * x[4]) + 0.5 * q.I * x[5] * x[5];
        for i in 0..2 {
            let dl = el.length[i] - self.geometry.l0[i];
            e += 0.5 * q.k * dl * dl + self.preload[i] * dl;
        }
        if q.gravity {
            e += q.M * GRAVITY * x[1];
        }
        e
    }
}

impl super::solver::OdeSystem<6> for Drum {
    #[inline]
    fn rhs(&self, t: f64, x: &State, dx: &mut State) {
        Drum::rhs(self, t, x, dx)
    }
}
