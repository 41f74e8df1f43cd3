//! The exact planar rigid-body dynamics (docs/model.md §3), the default form.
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

use super::excitation::Excitation;
use super::geometry::{Geometry, IS_SPRING};
use super::params::{Params, GRAVITY};
use crate::ode::elementary::{atan_nonneg, sin_cos};

/// State `(y, z, α, y', z', α')`: m, m, rad, m/s, m/s, rad/s, about the
/// static state (docs/model.md §1).
pub type State = [f64; 6];

/// Per-element quantities at a state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Elements {
    /// Element length `l_i = |A_i − P_i|`, m.
    pub length: [f64; 4],
    /// Rate of change of the length `l_i' = u_i·A_i'`, m/s.
    pub rate: [f64; 4],
    /// Tension `T_i`, N (positive pulls the drum towards `P_i`; a spring's
    /// includes its preload).
    pub tension: [f64; 4],
    /// Inclination from the horizontal, `atan(|e_z| / |e_y|)`, rad (Fig. 27).
    pub theta: [f64; 4],
}

/// An element's inclination from the horizontal, `atan(|e_z| / |e_y|)`
/// (`atan2` of the two, through the inlined `atan`: a quarter of the time).
#[inline]
fn inclination(e: [f64; 2]) -> f64 {
    let (ey, ez) = (e[0].abs(), e[1].abs());
    if ey == 0.0 && ez == 0.0 {
        return 0.0;
    }
    atan_nonneg(ez / ey)
}

/// The four elements' constants, one array per quantity.
#[derive(Debug, Clone, Copy)]
struct Lanes {
    rx: [f64; 4],
    rz: [f64; 4],
    py: [f64; 4],
    pz: [f64; 4],
    l0: [f64; 4],
    /// Spring rate (0 for a damper), preload, damping (0 for a spring).
    k: [f64; 4],
    t0: [f64; 4],
    c: [f64; 4],
}

impl Lanes {
    fn new(q: &Params, g: &Geometry, preload: &[f64; 4]) -> Self {
        let each = |f: &dyn Fn(usize) -> f64| std::array::from_fn(f);
        Self {
            rx: each(&|i| g.r[i][0]),
            rz: each(&|i| g.r[i][1]),
            py: each(&|i| g.p[i][0]),
            pz: each(&|i| g.p[i][1]),
            l0: g.l0,
            k: each(&|i| if IS_SPRING[i] { q.k } else { 0.0 }),
            t0: *preload,
            c: each(&|i| if IS_SPRING[i] { 0.0 } else { q.c }),
        }
    }
}

/// The sum over the elements plus `extra`: the springs' shares and
/// `extra` first, the dampers' last (they wait on the stage's velocities,
/// the newest inputs), so that they are two additions from the total.
#[inline(always)]
fn sum_lanes(v: [f64; 4], extra: f64) -> f64 {
    ((v[0] + v[1]) + extra) + (v[2] + v[3])
}

/// The drum model, ready to evaluate: parameters, geometry, preload, direction.
#[derive(Debug, Clone, Copy)]
pub struct Drum {
    /// The parameters it was built from.
    pub params: Params,
    /// The elements' geometry from `params` (docs/model.md §2).
    pub geometry: Geometry,
    /// Static preload per element, N (springs only, with gravity on;
    /// docs/model.md §3).
    pub preload: [f64; 4],
    /// Direction sign `s`: +1 counterclockwise, −1 clockwise
    /// (docs/model.md §1).
    pub s: f64,
    /// Excitation on (false: free response, for modes and energy checks).
    pub forced: bool,
    /// The excitation, planned (Eqs. 47–48).
    excitation: Excitation,
    /// The elements as lanes, for [`Drum::forces`].
    lanes: Lanes,
    /// `1/M` and `1/I`, so that no division waits on the forces.
    inv_mass: f64,
    inv_inertia: f64,
}

impl Drum {
    /// The drum for `params`, turning in the direction `s` (+1
    /// counterclockwise, −1 clockwise), forced; with gravity on, the springs
    /// carry the weight as preload (docs/model.md §3).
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
            excitation: Excitation::new(&params, s),
            lanes: Lanes::new(&params, &geometry, &preload),
            inv_mass: 1.0 / params.M,
            inv_inertia: 1.0 / params.I,
        }
    }

    /// Element lengths, rates, tensions and angles, and the generalised
    /// suspension force `(F_y, F_z, τ)` at a state.
    #[inline]
    pub fn suspension(&self, x: &State) -> ([f64; 3], Elements) {
        let (y, z, al, yd, zd, ald) = (x[0], x[1], x[2], x[3], x[4], x[5]);
        let (sa, ca) = sin_cos(al);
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
            el.theta[i] = inclination(e);
        }
        (f, el)
    }

    /// The generalised suspension force `(F_y, F_z, τ)` alone: the same
    /// sums as [`Drum::suspension`] without the per-element record (whose
    /// four `atan2` for the inclinations cost more than the forces), for
    /// the solver's hot loop.
    ///
    /// The four elements run as four lanes of one form, `T_i = k_i (l_i −
    /// L_i) + T0_i + c_i (e_i·A_i')/l_i` with `k_i = 0` for a damper and
    /// `c_i = 0` for a spring, so that their square roots and divisions go
    /// several to an instruction. Written for latency, since each stage of a
    /// step waits on the one before: a damper's share, the one that waits
    /// on the stage's velocities, is a dot product and two products.
    #[inline(always)]
    pub fn forces(&self, x: &State) -> [f64; 3] {
        self.forces_plus(x, &[0.0; 3])
    }

    /// [`Drum::forces`] plus `extra` (the excitation), added before the
    /// dampers' shares: those wait on the stage's velocities, the last
    /// inputs to arrive, so they come last.
    #[inline(always)]
    fn forces_plus(&self, x: &State, extra: &[f64; 3]) -> [f64; 3] {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has just been checked for AVX2.
            return unsafe { self.forces_avx2(x, extra) };
        }
        self.forces_lanes(x, extra)
    }

    /// [`Drum::forces_plus`], one lane at a time: the definition the AVX2
    /// form follows operation for operation.
    ///
    /// With `R r` the turned attachment and `e` the element vector,
    /// `(R r) × e = ry·(z − Pz) − rz·(y − Py)` (the `R r × R r` part
    /// cancels), which gives both the torque `τ = s·(R r) × e` and the
    /// rate `e·A' = e·(y', z') + α'·(R r) × e` from the positions alone.
    #[inline(always)]
    fn forces_lanes(&self, x: &State, extra: &[f64; 3]) -> [f64; 3] {
        let (y, z, al, yd, zd, ald) = (x[0], x[1], x[2], x[3], x[4], x[5]);
        let (sa, ca) = sin_cos(al);
        let l = &self.lanes;
        let (mut fy, mut fz, mut tq) = ([0.0; 4], [0.0; 4], [0.0; 4]);
        for i in 0..4 {
            let (ry, rz) = (ca * l.rx[i] - sa * l.rz[i], sa * l.rx[i] + ca * l.rz[i]);
            let (ey, ez) = (y + ry - l.py[i], z + rz - l.pz[i]);
            let cross = ry * (z - l.pz[i]) - rz * (y - l.py[i]);
            let l2 = ey * ey + ez * ez;
            // 1/l² and l side by side, then 1/l = l·(1/l²): no division
            // waits on the square root.
            let (inv2, len) = (1.0 / l2, l2.sqrt());
            let inv = len * inv2;
            // F = −T·u = −(T/l)·e, T = k(l − L) + T0 + c·(e·A')/l: the
            // spring's share and the damper's factor c/l² from positions.
            let spring = -(l.k[i] * (len - l.l0[i]) + l.t0[i]) * inv;
            let damper = l.c[i] * inv2;
            let dot = (ey * yd + ez * zd) + ald * cross;
            let s = spring - damper * dot;
            fy[i] = s * ey;
            fz[i] = s * ez;
            tq[i] = s * cross;
        }
        [
            sum_lanes(fy, extra[0]),
            sum_lanes(fz, extra[1]),
            sum_lanes(tq, extra[2]),
        ]
    }

    /// [`Drum::forces_lanes`] with the four lanes in one AVX register: the
    /// same operations in the same order (no fused multiply–add), so the
    /// same bits, in a third of the instructions.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[inline]
    fn forces_avx2(&self, x: &State, extra: &[f64; 3]) -> [f64; 3] {
        use std::arch::x86_64::*;
        let (sa, ca) = sin_cos(x[2]);
        let l = &self.lanes;
        let v = |a: &[f64; 4]| unsafe { _mm256_loadu_pd(a.as_ptr()) };
        let b = _mm256_set1_pd;
        let (mul, add, sub) = (_mm256_mul_pd, _mm256_add_pd, _mm256_sub_pd);
        let (rx, rz0, py, pz) = (v(&l.rx), v(&l.rz), v(&l.py), v(&l.pz));
        let ry = sub(mul(b(ca), rx), mul(b(sa), rz0));
        let rz = add(mul(b(sa), rx), mul(b(ca), rz0));
        let ey = sub(add(b(x[0]), ry), py);
        let ez = sub(add(b(x[1]), rz), pz);
        let cross = sub(mul(ry, sub(b(x[1]), pz)), mul(rz, sub(b(x[0]), py)));
        let l2 = add(mul(ey, ey), mul(ez, ez));
        let inv2 = _mm256_div_pd(b(1.0), l2);
        let len = _mm256_sqrt_pd(l2);
        let inv = mul(len, inv2);
        let tension = add(mul(v(&l.k), sub(len, v(&l.l0))), v(&l.t0));
        let spring = mul(_mm256_xor_pd(tension, b(-0.0)), inv);
        let damper = mul(v(&l.c), inv2);
        let dot = add(add(mul(ey, b(x[3])), mul(ez, b(x[4]))), mul(b(x[5]), cross));
        let s = sub(spring, mul(damper, dot));
        let lanes = |r: __m256d| {
            let mut o = [0.0; 4];
            unsafe { _mm256_storeu_pd(o.as_mut_ptr(), r) };
            o
        };
        [
            sum_lanes(lanes(mul(s, ey)), extra[0]),
            sum_lanes(lanes(mul(s, ez)), extra[1]),
            sum_lanes(lanes(mul(s, cross)), extra[2]),
        ]
    }

    /// The times where the right-hand side jumps: the drive's breaks (the
    /// tub start, and the run-down's start where there is one).
    pub fn breaks(&self) -> Vec<f64> {
        self.excitation.drive().breaks()
    }

    /// The right-hand side `x' = f(t, x)`.
    #[inline(always)]
    pub fn rhs(&self, t: f64, x: &State, dx: &mut State) {
        let drive = if self.forced {
            self.excitation.at(t)
        } else {
            [0.0; 3]
        };
        self.rhs_driven(x, &drive, dx);
    }

    /// The right-hand side with the excitation `(F_ub,y, F_ub,z, T_exc)`
    /// given.
    #[inline(always)]
    fn rhs_driven(&self, x: &State, drive: &[f64; 3], dx: &mut State) {
        let q = &self.params;
        let grav = if q.gravity { q.M * GRAVITY } else { 0.0 };
        let f = self.forces_plus(x, &[drive[0], drive[1] - grav, drive[2]]);
        dx[0] = x[3];
        dx[1] = x[4];
        dx[2] = x[5];
        dx[3] = f[0] * self.inv_mass;
        dx[4] = f[1] * self.inv_mass;
        dx[5] = f[2] * self.inv_inertia;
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

impl crate::ode::OdeSystem<6> for Drum {
    type Drive = [f64; 3];
    type Carry = super::excitation::Carry;
    #[inline(always)]
    fn carry(&self, t: f64) -> Self::Carry {
        if self.forced {
            self.excitation.carry(t)
        } else {
            Self::Carry::default()
        }
    }
    #[inline(always)]
    fn drive_after(&self, carry: &Self::Carry, t: f64, h: f64) -> ([f64; 3], Self::Carry) {
        if self.forced {
            self.excitation.step(carry, t, h)
        } else {
            ([0.0; 3], *carry)
        }
    }
    #[inline(always)]
    fn drive(&self, t: f64, dt: &[f64], out: &mut [[f64; 3]]) {
        if self.forced {
            self.excitation.at_offsets(t, dt, out);
        } else {
            out.fill([0.0; 3]);
        }
    }
    #[inline(always)]
    fn rhs_driven(&self, _t: f64, x: &State, drive: &[f64; 3], dx: &mut State) {
        Drum::rhs_driven(self, x, drive, dx)
    }
    #[inline(always)]
    fn rhs(&self, t: f64, x: &State, dx: &mut State) {
        Drum::rhs(self, t, x, dx)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ode::OdeSystem;

    fn lcg(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }

    /// The hot-loop forces (one form over four lanes, 1/l from 1/l²)
    /// against the element-by-element reference of `suspension`, over
    /// random states well past the drum's usual swing: 1e-13 of the
    /// largest force.
    #[test]
    fn forces_match_the_element_by_element_form() {
        let mut st = 3u64;
        for gravity in [true, false] {
            let mut p = Params::paper();
            p.gravity = gravity;
            let d = Drum::new(p, 1.0);
            for _ in 0..20_000 {
                let x: State = [
                    0.04 * lcg(&mut st),
                    0.04 * lcg(&mut st),
                    2.0 * lcg(&mut st),
                    lcg(&mut st),
                    lcg(&mut st),
                    10.0 * lcg(&mut st),
                ];
                let (r, _) = d.suspension(&x);
                let f = d.forces(&x);
                let size = r.iter().fold(1.0f64, |m, v| m.max(v.abs()));
                for j in 0..3 {
                    assert!((r[j] - f[j]).abs() < 1e-13 * size, "{x:?}: {r:?} vs {f:?}");
                }
            }
        }
    }

    /// The AVX2 form gives the lane form's bits.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn avx2_forces_are_the_lane_forms_bits() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            eprintln!("no AVX2 here: nothing to compare");
            return;
        }
        let mut st = 5u64;
        let d = Drum::new(Params::paper(), 1.0);
        for _ in 0..20_000 {
            let x: State = std::array::from_fn(|_| 0.05 * lcg(&mut st));
            // SAFETY: checked for AVX2 above.
            let extra = [lcg(&mut st), lcg(&mut st), lcg(&mut st)];
            let a = unsafe { d.forces_avx2(&x, &extra) };
            assert_eq!(a, d.forces_lanes(&x, &extra), "{x:?}");
        }
    }

    /// The solver's stage form (the excitation worked out for a step's
    /// offsets at once) against the one-time right-hand side.
    #[test]
    fn stage_right_hand_sides_match_the_one_time_form() {
        let mut p = Params::paper();
        p.T_amp = 300.0;
        let d = Drum::new(p, -1.0);
        let x: State = [1e-3, -2e-3, 0.01, 0.02, -0.01, 0.3];
        for i in 0..600 {
            let t = i as f64 * 0.1;
            let dt = [0.0, 1e-4, 1.3e-3, 4e-3];
            let mut drive = [[0.0; 3]; 4];
            d.drive(t, &dt, &mut drive);
            for (j, &h) in dt.iter().enumerate() {
                let (mut a, mut b) = ([0.0; 6], [0.0; 6]);
                OdeSystem::rhs_driven(&d, t + h, &x, &drive[j], &mut a);
                Drum::rhs(&d, t + h, &x, &mut b);
                // The scale: the unbalance force over the mass (60 m/s²
                // at speed). The floor is the tub angle's rounding: at
                // 4000 rad an ulp is 5e-13 rad, and the two forms round it
                // apart by a few.
                let size = b.iter().fold(1.0f64, |m, v| m.max(v.abs()));
                for k in 0..6 {
                    let d = (a[k] - b[k]).abs();
                    assert!(d <= 2e-11 * size, "t {t}+{h}: {d:e} of {size}");
                }
            }
        }
    }

    #[test]
    fn inclination_is_atan2_to_a_few_ulp() {
        let mut st = 7u64;
        let mut worst = 0.0f64;
        for _ in 0..100_000 {
            let e = [lcg(&mut st) * 2.0, lcg(&mut st) * 2.0];
            let want = e[1].abs().atan2(e[0].abs());
            worst =
                worst.max((inclination(e) - want).abs() / f64::EPSILON.max(want * f64::EPSILON));
        }
        assert_eq!(inclination([0.0, 0.0]), 0.0);
        assert_eq!(inclination([0.0, 1.0]), std::f64::consts::FRAC_PI_2);
        println!("inclination: worst {worst:.2} ulp against atan2");
        assert!(worst <= 2.0, "{worst} ulp");
    }
}
