//! Excitation (docs/model.md §5): the tub speed of Eq. 48 from `t0` with a
//! direction `s = ±1`, the unbalance force, and the Eq. 47 torque with a
//! direction-coupled bias.
//!
//! - `p'(t) = s·W·(1 − e^{−(t−t0)/τ})`, `W = 2πN/60`;
//!   `p(t) = p0 + s·W·((t−t0) − τ(1 − e^{−(t−t0)/τ}))`;
//!   `p'' = s·(W/τ)·e^{−(t−t0)/τ}`: the run-up of Eq. 48, from the angle `p0`.
//!   Where a run-down is set, from `t_down` the speed decays to rest as the
//!   same first-order lag with `tau_down` ([`Drive`]).
//! - `F_ub,y = m_u·ā·(p'²·cos p + p''·sin p)`,
//!   `F_ub,z = m_u·ā·(p'²·sin p − p''·cos p)`.
//! - `T_exc = A·sin(Ω(t − t0)) + s·B`. All zero before `t0`.
//!
//! [`Excitation`] is the same, planned once for a run, with a form for the
//! many nearby times of a solver step ([`Excitation::at_offsets`]): one
//! `exp` and one `sin_cos` of the tub angle at the step's start, and for
//! each stage `t + δ` the series of `1 − e^{−δ/τ}` and angle addition with
//! `sin_cos(Δp)`, `|Δp| ≤ π/4`, which needs no argument reduction.

use super::params::Params;
use crate::ode::elementary;

crate::error::choice! {
    /// Tub direction seen from the front: counterclockwise is `s = +1`
    /// (docs/model.md §1).
    pub enum Direction("tub direction") {
        /// Counterclockwise, `s = +1`: the direction the paper simulated.
        Ccw = "ccw" | "counterclockwise" | "anticlockwise" | "+1" | "1",
        /// Clockwise, `s = −1`.
        Cw = "cw" | "clockwise" | "-1",
    }
}

impl Direction {
    /// The sign `s`: +1 for ccw, −1 for cw.
    pub fn sign(self) -> f64 {
        match self {
            Direction::Ccw => 1.0,
            Direction::Cw => -1.0,
        }
    }
}

/// One stretch of the drive, from `start`: the tub speed approaches
/// `target` (signed) from its value at `start` as a first-order lag,
/// `p' = target − amp·e`, `p = p_start + target·d − amp·τ·(1 − e)`,
/// `p'' = (amp/τ)·e`, with `d = t − start` and `e = e^{−d/τ}`.
#[derive(Debug, Clone, Copy, Default)]
struct Segment {
    start: f64,
    p_start: f64,
    target: f64,
    amp: f64,
    tau: f64,
    inv_tau: f64,
    amp_tau: f64,
    /// The largest `|p'|` in the stretch, rad/s.
    rate: f64,
}

impl Segment {
    fn new(start: f64, p_start: f64, from: f64, target: f64, tau: f64) -> Self {
        let amp = target - from;
        Self {
            start,
            p_start,
            target,
            amp,
            tau,
            inv_tau: 1.0 / tau,
            amp_tau: amp / tau,
            rate: target.abs().max(from.abs()),
        }
    }

    /// `(p, p', p'')` at `d = t − start ≥ 0`, with the standard `exp`.
    fn motion(&self, d: f64) -> (f64, f64, f64) {
        let e = (-d * self.inv_tau).exp();
        (
            self.p_start + self.target * d - self.amp * self.tau * (1.0 - e),
            self.target - self.amp * e,
            self.amp_tau * e,
        )
    }
}

/// The tub's drive (docs/model.md §5): at rest at the angle `p0` until
/// `t0`, then a first-order lag (time constant τ) toward the set speed
/// `s·W` (Eq. 48), and, where a run-down is set, from `t_down` a lag
/// (`tau_down`) toward rest.
#[derive(Debug, Clone, Copy)]
pub struct Drive {
    seg: [Segment; 2],
    n: usize,
    t0: f64,
    p0: f64,
}

impl Drive {
    /// The drive of a run with direction sign `s`.
    pub fn new(q: &Params, s: f64) -> Self {
        let w = s * q.omega_w();
        let up = Segment::new(q.t0, q.p0, 0.0, w, q.tau);
        let mut seg = [up, up];
        let mut n = 1;
        if q.t_down.is_finite() {
            let (p, pd, _) = up.motion(q.t_down - q.t0);
            seg[1] = Segment::new(q.t_down, p, pd, 0.0, q.tau_down);
            n = 2;
        }
        Self {
            seg,
            n,
            t0: q.t0,
            p0: q.p0,
        }
    }

    /// The index of the stretch at `t ≥ t0`.
    #[inline(always)]
    fn index(&self, t: f64) -> usize {
        if self.n > 1 && t >= self.seg[1].start {
            1
        } else {
            0
        }
    }

    /// Tub angle, speed and acceleration at `t`: `(p, p', p'')`.
    pub fn motion(&self, t: f64) -> (f64, f64, f64) {
        if t < self.t0 {
            return (self.p0, 0.0, 0.0);
        }
        let g = &self.seg[self.index(t)];
        g.motion(t - g.start)
    }

    /// The times where the drive's acceleration jumps: the start, and the
    /// run-down's start where there is one (breaks for a solver).
    pub fn breaks(&self) -> Vec<f64> {
        self.seg[..self.n].iter().map(|g| g.start).collect()
    }
}

/// Tub angle, speed and acceleration at `t`: `(p, p', p'')`.
pub fn tub_motion(q: &Params, s: f64, t: f64) -> (f64, f64, f64) {
    Drive::new(q, s).motion(t)
}

/// Tub speed in rpm at `t` (signed by direction).
pub fn tub_speed_rpm(q: &Params, s: f64, t: f64) -> f64 {
    tub_motion(q, s, t).1 * 60.0 / (2.0 * std::f64::consts::PI)
}

/// The excitation at `t`: unbalance force `(F_y, F_z)` and torque `T_exc`.
/// The reference form, as the equations read, with the standard library's
/// functions; the model runs [`Excitation`], which is tested against it.
pub fn excitation(q: &Params, s: f64, t: f64) -> (f64, f64, f64) {
    if t < q.t0 {
        return (0.0, 0.0, 0.0);
    }
    let (p, pd, pdd) = tub_motion(q, s, t);
    let (sp, cp) = p.sin_cos();
    let mr = q.m_u * q.abar;
    let fy = mr * (pd * pd * cp + pdd * sp);
    let fz = mr * (pd * pd * sp - pdd * cp);
    let swing = if q.T_amp == 0.0 {
        0.0
    } else {
        q.T_amp * (q.T_omega * (t - q.t0)).sin()
    };
    let torque = swing + s * q.T_bias;
    (fy, fz, torque)
}

/// The excitation of one run (parameters and direction), ready to
/// evaluate; the hot-loop form of [`excitation`].
#[derive(Debug, Clone, Copy)]
pub struct Excitation {
    drive: Drive,
    /// `m_u·ā`.
    mr: f64,
    t_amp: f64,
    t_omega: f64,
    /// `s·B`.
    bias: f64,
}

/// `1 − e^{−x}` by its series for `0 ≤ x ≤ SERIES_MAX` (a solver step
/// is well below τ/16): ten terms, the first left out is below 5e-18
/// relative there.
const SERIES_MAX: f64 = 0.0625;

/// `(−1)^{n+1}/n!`, `n = 1..=10`.
const SERIES: [f64; 10] = [
    1.0,
    -0.5,
    1.0 / 6.0,
    -1.0 / 24.0,
    1.0 / 120.0,
    -1.0 / 720.0,
    1.0 / 5040.0,
    -1.0 / 40320.0,
    1.0 / 362880.0,
    -1.0 / 3628800.0,
];

#[inline(always)]
fn one_minus_exp_neg(x: f64) -> f64 {
    if !(0.0..=SERIES_MAX).contains(&x) {
        return -(-x).exp_m1();
    }
    series_one_minus_exp_neg(x)
}

/// The series alone, for `0 ≤ x ≤ SERIES_MAX`.
#[inline(always)]
fn series_one_minus_exp_neg(x: f64) -> f64 {
    let mut acc = 0.0;
    for c in SERIES.iter().rev() {
        acc = c + x * acc;
    }
    x * acc
}

/// The excitation's state at one time, for stepping it along a solve that
/// evaluates it at one time a step (Adams): `e^{−(t−t0)/τ}`, `sin p`,
/// `cos p`, the torque's `sin`, `cos`, and the steps since it was last
/// worked out afresh. Each step is then the series of `1 − e^{−h/τ}` and
/// angle addition by the quarter-turn kernel, as [`Excitation::at_offsets`]'
/// stages, instead of an `exp` and a reduced `sin_cos`; every
/// [`Carry::REFRESH`] steps it is worked out afresh, so the rounding of the
/// chain stays below 64 ulp.
#[derive(Debug, Clone, Copy, Default)]
pub struct Carry {
    e: f64,
    s: f64,
    c: f64,
    ts: f64,
    tc: f64,
    steps: u32,
    /// The drive's stretch.
    seg: u8,
    running: bool,
}

impl Carry {
    /// Steps between fresh evaluations.
    pub const REFRESH: u32 = 64;
}

impl Excitation {
    /// The excitation of a run with direction sign `s`.
    pub fn new(q: &Params, s: f64) -> Self {
        Self {
            drive: Drive::new(q, s),
            mr: q.m_u * q.abar,
            t_amp: q.T_amp,
            t_omega: q.T_omega,
            bias: s * q.T_bias,
        }
    }

    /// The drive.
    pub fn drive(&self) -> &Drive {
        &self.drive
    }

    /// The torque from the swing's sine.
    #[inline(always)]
    fn torque(&self, swing_sin: f64) -> f64 {
        if self.t_amp == 0.0 {
            self.bias
        } else {
            self.t_amp * swing_sin + self.bias
        }
    }

    /// `(F_ub,y, F_ub,z, T_exc)` at `t`.
    #[inline(always)]
    pub fn at(&self, t: f64) -> [f64; 3] {
        let k = self.carry(t);
        self.at_carry(&k)
    }

    /// `e` and the tub angle `p` at `t` in stretch `g` (Eq. 48 in the first).
    #[inline(always)]
    fn tub(g: &Segment, t: f64) -> (f64, f64) {
        let d = t - g.start;
        let e = (-d * g.inv_tau).exp();
        (e, g.p_start + g.target * d - g.amp * g.tau * (1.0 - e))
    }

    /// The unbalance force from `e` in stretch `g` and `sin p`, `cos p`.
    #[inline(always)]
    fn forces(&self, g: &Segment, e: f64, sp: f64, cp: f64, torque: f64) -> [f64; 3] {
        let pd = g.target - g.amp * e;
        let pdd = g.amp_tau * e;
        let pd2 = pd * pd;
        [
            self.mr * (pd2 * cp + pdd * sp),
            self.mr * (pd2 * sp - pdd * cp),
            torque,
        ]
    }

    /// The carry at `t`, worked out afresh.
    #[inline(always)]
    pub fn carry(&self, t: f64) -> Carry {
        let dr = &self.drive;
        if t < dr.t0 {
            return Carry::default();
        }
        let seg = dr.index(t);
        let (e, p) = Self::tub(&dr.seg[seg], t);
        let (s, c) = elementary::sin_cos(p);
        let (ts, tc) = if self.t_amp == 0.0 {
            (0.0, 1.0)
        } else {
            elementary::sin_cos(self.t_omega * (t - dr.t0))
        };
        Carry {
            e,
            s,
            c,
            ts,
            tc,
            steps: 0,
            seg: seg as u8,
            running: true,
        }
    }

    /// `(F_ub,y, F_ub,z, T_exc)` from a carry.
    #[inline(always)]
    fn at_carry(&self, k: &Carry) -> [f64; 3] {
        if !k.running {
            return [0.0; 3];
        }
        let g = &self.drive.seg[k.seg as usize];
        self.forces(g, k.e, k.s, k.c, self.torque(k.ts))
    }

    /// Whether offsets up to `h` from a time in stretch `g` are within the
    /// series' range and every angle step within ±π/4.
    #[inline(always)]
    fn in_range(&self, g: &Segment, h: f64) -> bool {
        let quarter = std::f64::consts::FRAC_PI_4;
        h * g.inv_tau <= SERIES_MAX && h * g.rate <= quarter && h * self.t_omega.abs() <= quarter
    }

    /// The excitation at `t + h` and the carry there, from the carry at
    /// `t` (`h ≥ 0`, no break between). Equal to [`Excitation::at`] to the
    /// rounding of the tub angle.
    #[inline(always)]
    pub fn step(&self, k: &Carry, t: f64, h: f64) -> ([f64; 3], Carry) {
        let g = &self.drive.seg[k.seg as usize];
        let same = self.drive.index(t + h) == k.seg as usize;
        if !k.running || k.steps >= Carry::REFRESH || !(h >= 0.0 && same && self.in_range(g, h)) {
            let next = self.carry(t + h);
            return (self.at_carry(&next), next);
        }
        let m = series_one_minus_exp_neg(h * g.inv_tau);
        let e = k.e - k.e * m;
        let (sd, cd) = elementary::sin_cos_quarter(g.target * h - g.amp * g.tau * k.e * m);
        let (ts, tc) = if self.t_amp == 0.0 {
            (0.0, 1.0)
        } else {
            let (sw, cw) = elementary::sin_cos_quarter(self.t_omega * h);
            (k.ts * cw + k.tc * sw, k.tc * cw - k.ts * sw)
        };
        let next = Carry {
            e,
            s: k.s * cd + k.c * sd,
            c: k.c * cd - k.s * sd,
            ts,
            tc,
            steps: k.steps + 1,
            seg: k.seg,
            running: true,
        };
        (self.at_carry(&next), next)
    }

    /// `out[j]` = the excitation at `t + dt[j]`, for `dt[j] ≥ 0` (a solver
    /// step's stages, all in the stretch of `t`: a step ends at a break, and
    /// its last stage takes the left limit there). Equal to
    /// [`Excitation::at`] to the rounding of the tub angle.
    #[inline(always)]
    pub fn at_offsets(&self, t: f64, dt: &[f64], out: &mut [[f64; 3]]) {
        if t < self.drive.t0 || dt == [0.0] {
            // Before the start, or `t` alone (a multistep method's one
            // evaluation time a step): what the stages give for δ = 0.
            for (o, &d) in out.iter_mut().zip(dt) {
                *o = self.at(t + d);
            }
            return;
        }
        // What the stages share: the excitation's state at the step's start.
        let base = self.carry(t);
        let g = &self.drive.seg[base.seg as usize];
        // A solver step: every δ ≥ 0 within the series' range and every
        // angle step within ±π/4, so the stages need no branch and the
        // loops run several stages to a vector.
        let (lo, hi) = dt.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &d| {
            (lo.min(d), hi.max(d))
        });
        let fast = lo >= 0.0 && self.in_range(g, hi);
        match (self.t_amp == 0.0, fast) {
            (true, true) => self.stages::<false, true>(&base, dt, out),
            (false, true) => self.stages::<true, true>(&base, dt, out),
            (true, false) => self.stages::<false, false>(&base, dt, out),
            (false, false) => self.stages::<true, false>(&base, dt, out),
        }
    }

    /// The stages of [`Excitation::at_offsets`]: `e(t+δ) = e0·e^{−δ/τ}`,
    /// `p(t+δ) − p(t) = target·δ − amp·τ·e0·(1 − e^{−δ/τ})` by angle
    /// addition, each quantity for all the stages in one loop over arrays.
    /// `SWING` when the torque has its sine; `FAST` when every offset is in
    /// range (checked there), so that the series and the quarter-turn
    /// kernels serve without a branch and the compiler runs several stages
    /// to a vector.
    #[inline(always)]
    fn stages<const SWING: bool, const FAST: bool>(
        &self,
        b: &Carry,
        dt: &[f64],
        out: &mut [[f64; 3]],
    ) {
        let g = &self.drive.seg[b.seg as usize];
        let turn = |x: f64| {
            if FAST {
                elementary::sin_cos_quarter(x)
            } else {
                elementary::sin_cos(x)
            }
        };
        const MAX: usize = 16;
        for (dt, out) in dt.chunks(MAX).zip(out.chunks_mut(MAX)) {
            let n = dt.len().min(out.len());
            let (mut e, mut arg, mut swing) = ([0.0; MAX], [0.0; MAX], [0.0; MAX]);
            for j in 0..n {
                let x = dt[j] * g.inv_tau;
                let m = if FAST {
                    series_one_minus_exp_neg(x)
                } else {
                    one_minus_exp_neg(x)
                };
                e[j] = b.e - b.e * m;
                arg[j] = g.target * dt[j] - g.amp * g.tau * b.e * m;
                swing[j] = self.t_omega * dt[j];
            }
            let (mut sp, mut cp, mut torque) = ([0.0; MAX], [0.0; MAX], [self.bias; MAX]);
            for j in 0..n {
                let (sd, cd) = turn(arg[j]);
                sp[j] = b.s * cd + b.c * sd;
                cp[j] = b.c * cd - b.s * sd;
            }
            if SWING {
                for j in 0..n {
                    let (sw, cw) = turn(swing[j]);
                    torque[j] = self.t_amp * (b.ts * cw + b.tc * sw) + self.bias;
                }
            }
            for j in 0..n {
                out[j] = self.forces(g, e[j], sp[j], cp[j], torque[j]);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Table I with the paper's torque, both directions, with and without a
    /// run-down (at 30 s, τ 4 s) and a start angle.
    fn drives() -> Vec<(Params, f64)> {
        let mut q = Params::paper();
        q.T_amp = 300.0;
        let mut down = q;
        down.t_down = 30.0;
        down.tau_down = 4.0;
        down.p0 = 0.7;
        [q, down]
            .into_iter()
            .flat_map(|q| [(q, 1.0), (q, -1.0)])
            .collect()
    }

    /// The planned forms against the reference formula, to 3e-12 of the
    /// force's size: the tub angle reaches 6600 rad in a minute, where its
    /// own rounding (an ulp is 9e-13 rad) is what the two forms differ by.
    #[test]
    fn planned_excitation_matches_the_formula() {
        for (q, s) in drives() {
            let ex = Excitation::new(&q, s);
            let size = q.m_u * q.abar * q.omega_w().powi(2) + q.T_amp.abs() + q.T_bias.abs();
            let mut worst = (0.0f64, 0.0f64);
            for i in 0..4000 {
                let t = i as f64 * 0.0151;
                let r = excitation(&q, s, t);
                let a = ex.at(t);
                for (x, y) in [(r.0, a[0]), (r.1, a[1]), (r.2, a[2])] {
                    worst.0 = worst.0.max((x - y).abs() / size);
                }
                // A solver step's offsets (the branch-free stages), and
                // offsets past their range (one at a time); a step never
                // crosses the run-down's start.
                let fast: &[f64] = &[0.0, 1e-5, 3e-4, 0.002, 0.004];
                for dt in [fast, &[0.02, 0.3]] {
                    let last = dt[dt.len() - 1];
                    if t < q.t_down && t + last >= q.t_down {
                        continue;
                    }
                    let mut out = [[0.0; 3]; 5];
                    ex.at_offsets(t, dt, &mut out);
                    for (j, &d) in dt.iter().enumerate() {
                        let r = excitation(&q, s, t + d);
                        for (x, y) in [(r.0, out[j][0]), (r.1, out[j][1]), (r.2, out[j][2])] {
                            worst.1 = worst.1.max((x - y).abs() / size);
                        }
                    }
                }
            }
            assert!(worst.0 < 3e-12, "single time: {:e}", worst.0);
            assert!(worst.1 < 3e-12, "offsets: {:e}", worst.1);
        }
    }

    #[test]
    fn series_of_one_minus_exp() {
        for i in 0..=1000 {
            let x = i as f64 * 1e-4;
            let r = -(-x).exp_m1();
            let got = one_minus_exp_neg(x);
            assert!(
                (got - r).abs() <= 2.0 * f64::EPSILON * r,
                "{x}: {got} vs {r}"
            );
        }
    }

    /// Stepping the excitation along a solve's steps, across the start at
    /// `t0` and through the refreshes, against the reference formula, to
    /// 6e-12 of the force's size: the carry moves by whole steps while the
    /// solver's `t += h` rounds at each, and 64 such roundings at t ≈ 60 s
    /// are about 3e-14 s, 3e-12 rad of the tub angle.
    #[test]
    fn stepped_excitation_matches_the_formula() {
        for (mut q, s) in drives() {
            q.t0 = 0.5;
            let ex = Excitation::new(&q, s);
            let size = q.m_u * q.abar * q.omega_w().powi(2) + q.T_amp.abs() + q.T_bias.abs();
            let mut worst = 0.0f64;
            // Up to t0, then 60 s in steps of 1.3 ms (the Adams step on the
            // drum) with a few longer ones that take the fresh path.
            let (mut t, mut k) = (0.0, ex.carry(0.0));
            let mut n = 0;
            while t < 60.0 {
                let h = if t < q.t0 {
                    (q.t0 - t).min(0.1)
                } else if n % 5000 == 0 {
                    0.01
                } else {
                    0.0013
                };
                let (f, next) = ex.step(&k, t, h);
                t += h;
                k = next;
                n += 1;
                let (fy, fz, tq) = excitation(&q, s, t);
                for (a, b) in f.iter().zip([fy, fz, tq]) {
                    worst = worst.max((a - b).abs() / size);
                }
            }
            println!("stepped excitation, s = {s}: worst {worst:.2e} of the size over {n} steps");
            assert!(worst < 6e-12, "{worst:e}");
        }
    }
}
