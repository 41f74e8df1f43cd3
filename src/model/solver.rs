//! Dormand–Prince 5(4) with dense output (Dormand & Prince 1980; Hairer,
//! Nørsett & Wanner, *Solving ODEs I*, II.5, code DOPRI5).
//!
//! Seven stages with FSAL, the 5th-order solution propagated, the 4th-order
//! embedded one for the error estimate, and Hairer's 4th-order continuous
//! extension for output at any time inside a step:
//! `y(t_n + θh) = r1 + θ(r2 + (1−θ)(r3 + θ(r4 + (1−θ) r5)))`.
//! Step control is Hairer's PI controller (β = 0.04). Written here rather
//! than taken from a crate (ode_solvers 0.6.2's Dop853 reports
//! false stiffness on time-dependent systems and its dense output ends 1 %
//! off). Every buffer is a fixed-size array: the stepping loop allocates
//! nothing.

use super::ModelError;

/// A first-order system `x' = f(t, x)` of `N` states, whose right-hand
/// side may take part of its work from `t` alone (a forcing: the
/// [`Drive`](OdeSystem::Drive)). The solvers work that part out for all
/// the stage times of a step at once, before the stages, so that the
/// system can share work between them (the drum: one `exp` and one
/// `sin_cos` of the tub angle a step, and angle addition for the stages,
/// which needs no argument reduction). A system without a forcing
/// implements [`Rhs`] instead.
pub trait OdeSystem<const N: usize> {
    /// The time-only inputs of the right-hand side at one time.
    type Drive: Copy + Default;
    /// `out[j]` = the drive at `t + dt[j]`, for every `j`.
    fn drive(&self, t: f64, dt: &[f64], out: &mut [Self::Drive]);
    /// `x' = f(t, x)` with the drive at `t` given.
    fn rhs_driven(&self, t: f64, x: &[f64; N], drive: &Self::Drive, dx: &mut [f64; N]);
    /// What the drive carries from one time to the next along a solve
    /// that evaluates it at one time a step (Adams): the drum's tub angle
    /// and run-up, so that each step is angle addition, not an `exp` and a
    /// reduced `sin_cos`.
    type Carry: Copy + Default;
    /// The carry at `t`, worked out afresh.
    fn carry(&self, t: f64) -> Self::Carry;
    /// The drive at `t + h` and the carry there, from the carry at `t`.
    fn drive_after(&self, carry: &Self::Carry, t: f64, h: f64) -> (Self::Drive, Self::Carry);
    /// `x' = f(t, x)`.
    #[inline(always)]
    fn rhs(&self, t: f64, x: &[f64; N], dx: &mut [f64; N]) {
        let mut d = [Self::Drive::default()];
        self.drive(t, &[0.0], &mut d);
        self.rhs_driven(t, x, &d[0], dx);
    }
}

/// A plain system `x' = f(t, x)`, with nothing to share between stages.
pub trait Rhs<const N: usize> {
    fn rhs(&self, t: f64, x: &[f64; N], dx: &mut [f64; N]);
}

impl<const N: usize, T: Rhs<N>> OdeSystem<N> for T {
    type Drive = ();
    type Carry = ();
    #[inline(always)]
    fn drive(&self, _t: f64, _dt: &[f64], _out: &mut [()]) {}
    #[inline(always)]
    fn carry(&self, _t: f64) {}
    #[inline(always)]
    fn drive_after(&self, _carry: &(), _t: f64, _h: f64) -> ((), ()) {
        ((), ())
    }
    #[inline(always)]
    fn rhs_driven(&self, t: f64, x: &[f64; N], _drive: &(), dx: &mut [f64; N]) {
        Rhs::rhs(self, t, x, dx)
    }
}

/// The Runge–Kutta pair.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// Dormand–Prince 5(4), this module: the default.
    #[default]
    Dp54,
    /// DOP853 ([`super::dop853`]): fewer steps at tight tolerances.
    Dop853,
    /// Adams–Bashforth–Moulton PECE of variable step, order 11 predicting
    /// and 12 correcting ([`super::adams`]): two evaluations a step, the
    /// fewest at tight tolerances on a smooth forcing.
    Adams,
}

impl Method {
    pub fn parse(s: &str) -> Option<Self> {
        match s.trim().to_ascii_lowercase().as_str() {
            "dp54" | "dopri5" | "rk45" => Some(Method::Dp54),
            "dop853" => Some(Method::Dop853),
            "adams" | "abm" => Some(Method::Adams),
            _ => None,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Method::Dp54 => "dp54",
            Method::Dop853 => "dop853",
            Method::Adams => "adams",
        }
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Tolerances and limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverOptions {
    pub method: Method,
    pub rtol: f64,
    pub atol: f64,
    /// Largest step; 0 for none.
    pub h_max: f64,
    /// Give up after this many steps.
    pub max_steps: usize,
}

impl SolverOptions {
    /// The largest step in a segment of length `span`: `h_max`, or the
    /// whole segment where there is none.
    pub(super) fn step_limit(&self, span: f64) -> f64 {
        if self.h_max > 0.0 {
            self.h_max
        } else {
            span
        }
    }
}

impl Default for SolverOptions {
    fn default() -> Self {
        Self {
            method: Method::Dp54,
            rtol: 1e-9,
            atol: 1e-12,
            h_max: 0.0,
            max_steps: 50_000_000,
        }
    }
}

/// Counters of a solve.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SolverStats {
    pub steps: usize,
    pub rejected: usize,
    pub evaluations: usize,
}

const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

#[inline]
fn combo<const N: usize>(y: &[f64; N], h: f64, terms: &[(f64, &[f64; N])]) -> [f64; N] {
    let mut out = *y;
    for (c, k) in terms {
        let ch = c * h;
        for i in 0..N {
            out[i] += ch * k[i];
        }
    }
    out
}

/// The checks before every attempted step, shared by both methods: the
/// step budget, and a step that has shrunk to nothing.
pub(super) fn check_step(
    stats: &SolverStats,
    opts: &SolverOptions,
    t: f64,
    h: f64,
) -> Result<(), ModelError> {
    if stats.steps + stats.rejected >= opts.max_steps {
        return Err(ModelError::Solver(format!(
            "gave up after {} steps at t = {t} s (step {h:e} s); the run may be unstable for these parameters",
            opts.max_steps
        )));
    }
    if h.is_nan() || h <= 1e-14 * t.abs().max(1.0) {
        return Err(ModelError::Solver(format!(
            "step size underflow at t = {t} s"
        )));
    }
    Ok(())
}

/// Report every output time up to `tn` (the end of an accepted step from
/// `t` of size `h`): the step's end state exactly at `tn`, else the dense
/// output `at(θ)` with `θ = (t_out − t)/h`.
#[allow(clippy::too_many_arguments)]
pub(super) fn serve_outputs<const N: usize>(
    times: &[f64],
    next: &mut usize,
    t: f64,
    h: f64,
    tn: f64,
    yn: &[f64; N],
    at: impl Fn(f64) -> [f64; N],
    out: &mut impl FnMut(usize, &[f64; N]),
) {
    while *next < times.len() && times[*next] <= tn {
        let v = if times[*next] == tn {
            *yn
        } else {
            at((times[*next] - t) / h)
        };
        out(*next, &v);
        *next += 1;
    }
}

/// Integrate from `(t_start, y0)` and report the state at each of `times`
/// (ascending, ≥ `t_start`) through `out(index, state)`. `breaks` are times
/// where the right-hand side is discontinuous (the tub start): a step never
/// crosses one, and the method restarts there.
pub fn solve_at<const N: usize, S: OdeSystem<N>>(
    sys: &S,
    t_start: f64,
    y0: [f64; N],
    times: &[f64],
    breaks: &[f64],
    opts: &SolverOptions,
    mut out: impl FnMut(usize, &[f64; N]),
) -> Result<SolverStats, ModelError> {
    if !(opts.rtol > 0.0 && opts.atol >= 0.0) {
        return Err(ModelError::Solver(format!(
            "rtol {} / atol {}: expected rtol > 0 and atol ≥ 0",
            opts.rtol, opts.atol
        )));
    }
    if times.windows(2).any(|w| w[1] < w[0]) || times.first().is_some_and(|&t| t < t_start) {
        return Err(ModelError::Solver(
            "output times must ascend from the start time".into(),
        ));
    }
    let Some(&t_end) = times.last() else {
        return Ok(SolverStats::default());
    };
    let mut next = 0;
    while next < times.len() && times[next] == t_start {
        out(next, &y0);
        next += 1;
    }
    let mut segs: Vec<f64> = breaks
        .iter()
        .copied()
        .filter(|&b| b > t_start && b < t_end)
        .collect();
    segs.push(t_end);
    let mut run = Run::new(times, opts);
    run.next = next;
    // One function per method (the constant), so that each is compiled
    // and register-allocated on its own.
    macro_rules! dispatch {
        ($m:literal) => {{
            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU has just been checked for AVX2.
                unsafe { segments_avx2::<$m, N, S>(sys, t_start, y0, &segs, &mut run, &mut out)? };
                return Ok(run.stats);
            }
            segments::<$m, N, S>(sys, t_start, y0, &segs, &mut run, &mut out)?;
        }};
    }
    match opts.method {
        Method::Dp54 => dispatch!(0),
        Method::Dop853 => dispatch!(1),
        Method::Adams => dispatch!(2),
    }
    Ok(run.stats)
}

/// The output times, the next one due, the counters and the options of a
/// solve, handed down to its segments.
pub(super) struct Run<'a> {
    pub(super) times: &'a [f64],
    pub(super) next: usize,
    pub(super) stats: SolverStats,
    pub(super) opts: &'a SolverOptions,
}

impl<'a> Run<'a> {
    /// A solve of `times` with `opts`, from the first output on, no work
    /// done yet.
    pub(super) fn new(times: &'a [f64], opts: &'a SolverOptions) -> Self {
        Self {
            times,
            next: 0,
            stats: SolverStats::default(),
            opts,
        }
    }
}

/// The segments between breaks, one after another, by method `M`
/// (0: DP5(4), 1: DOP853, 2: Adams).
#[inline(always)]
fn segments<const M: u8, const N: usize, S: OdeSystem<N>>(
    sys: &S,
    mut t: f64,
    mut y: [f64; N],
    segs: &[f64],
    run: &mut Run,
    out: &mut impl FnMut(usize, &[f64; N]),
) -> Result<(), ModelError> {
    let mut h = 0.0;
    for &seg_end in segs {
        let (ny, nh) = match M {
            0 => segment(sys, t, y, seg_end, h, run, out)?,
            1 => super::dop853::segment(sys, t, y, seg_end, h, run, out)?,
            _ => super::adams::segment(sys, t, y, seg_end, h, run, out)?,
        };
        y = ny;
        h = nh;
        t = seg_end;
    }
    Ok(())
}

/// [`segments`] compiled for AVX2: the stage sums of the 6-state drum run
/// four lanes wide. Only the instruction selection changes: Rust fuses no
/// multiply–add by itself and the sums keep their order, so the results are
/// bit for bit those of the baseline build.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn segments_avx2<const M: u8, const N: usize, S: OdeSystem<N>>(
    sys: &S,
    t: f64,
    y: [f64; N],
    segs: &[f64],
    run: &mut Run,
    out: &mut impl FnMut(usize, &[f64; N]),
) -> Result<(), ModelError> {
    segments::<M, N, S>(sys, t, y, segs, run, out)
}

#[inline(always)]
fn segment<const N: usize, S: OdeSystem<N>>(
    sys: &S,
    mut t: f64,
    mut y: [f64; N],
    t_end: f64,
    h_prev: f64,
    run: &mut Run,
    out: &mut impl FnMut(usize, &[f64; N]),
) -> Result<([f64; N], f64), ModelError> {
    let (times, opts) = (run.times, run.opts);
    let (next, stats) = (&mut run.next, &mut run.stats);
    let mut k1 = [0.0; N];
    sys.rhs(t, &y, &mut k1);
    stats.evaluations += 1;
    let span = t_end - t;
    let h_max = opts.step_limit(span);
    let mut h = if h_prev > 0.0 {
        h_prev
    } else {
        initial_step(sys, t, &y, &k1, opts, 5, stats)
    };
    h = h.min(h_max).min(span);
    let mut fac_old = 1e-4f64;
    let (mut k2, mut k3, mut k4, mut k5, mut k6, mut k7) =
        ([0.0; N], [0.0; N], [0.0; N], [0.0; N], [0.0; N], [0.0; N]);
    let mut last = false;
    loop {
        if t + 1.1 * h >= t_end {
            h = t_end - t;
            last = true;
        }
        check_step(stats, opts, t, h)?;
        let tn = if last { t_end } else { t + h };
        let mut d = [S::Drive::default(); 5];
        sys.drive(t, &[C2 * h, C3 * h, C4 * h, C5 * h, tn - t], &mut d);
        let y2 = combo(&y, h, &[(A21, &k1)]);
        sys.rhs_driven(t + C2 * h, &y2, &d[0], &mut k2);
        let y3 = combo(&y, h, &[(A31, &k1), (A32, &k2)]);
        sys.rhs_driven(t + C3 * h, &y3, &d[1], &mut k3);
        let y4 = combo(&y, h, &[(A41, &k1), (A42, &k2), (A43, &k3)]);
        sys.rhs_driven(t + C4 * h, &y4, &d[2], &mut k4);
        let y5 = combo(&y, h, &[(A51, &k1), (A52, &k2), (A53, &k3), (A54, &k4)]);
        sys.rhs_driven(t + C5 * h, &y5, &d[3], &mut k5);
        let y6 = combo(
            &y,
            h,
            &[(A61, &k1), (A62, &k2), (A63, &k3), (A64, &k4), (A65, &k5)],
        );
        sys.rhs_driven(tn, &y6, &d[4], &mut k6);
        let yn = combo(
            &y,
            h,
            &[(A71, &k1), (A73, &k3), (A74, &k4), (A75, &k5), (A76, &k6)],
        );
        sys.rhs_driven(tn, &yn, &d[4], &mut k7);
        stats.evaluations += 6;
        let mut err = 0.0;
        for i in 0..N {
            let e =
                h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
            let sc = opts.atol + opts.rtol * y[i].abs().max(yn[i].abs());
            err += (e / sc) * (e / sc);
        }
        let err = (err / N as f64).sqrt();
        if !err.is_finite() {
            stats.rejected += 1;
            h *= 0.1;
            last = false;
            continue;
        }
        // Hairer's PI step control.
        let fac11 = err.powf(0.2 - 0.04 * 0.75);
        let mut fac = fac11 / fac_old.powf(0.04) / 0.9;
        fac = fac.clamp(0.1, 5.0);
        if err <= 1.0 {
            fac_old = err.max(1e-4);
            stats.steps += 1;
            // Dense output over [t, tn].
            if *next < times.len() && times[*next] <= tn {
                let mut r = [[0.0; N]; 5];
                for i in 0..N {
                    let ydiff = yn[i] - y[i];
                    let bspl = h * k1[i] - ydiff;
                    r[0][i] = y[i];
                    r[1][i] = ydiff;
                    r[2][i] = bspl;
                    r[3][i] = ydiff - h * k7[i] - bspl;
                    r[4][i] = h
                        * (D1 * k1[i]
                            + D3 * k3[i]
                            + D4 * k4[i]
                            + D5 * k5[i]
                            + D6 * k6[i]
                            + D7 * k7[i]);
                }
                let dense = |th: f64| {
                    let th1 = 1.0 - th;
                    let mut v = [0.0; N];
                    for i in 0..N {
                        v[i] = r[0][i]
                            + th * (r[1][i] + th1 * (r[2][i] + th * (r[3][i] + th1 * r[4][i])));
                    }
                    v
                };
                serve_outputs(times, next, t, h, tn, &yn, dense, out);
            }
            y = yn;
            k1 = k7;
            t = tn;
            if last {
                return Ok((y, h));
            }
            h = (h / fac).min(h_max);
        } else {
            stats.rejected += 1;
            h /= (fac11 / 0.9).min(5.0);
            last = false;
        }
    }
}

/// Hairer's initial step guess for a method of order `order`.
pub(super) fn initial_step<const N: usize, S: OdeSystem<N>>(
    sys: &S,
    t: f64,
    y: &[f64; N],
    f0: &[f64; N],
    opts: &SolverOptions,
    order: i32,
    stats: &mut SolverStats,
) -> f64 {
    let sc = |i: usize| opts.atol + opts.rtol * y[i].abs();
    let norm = |v: &[f64; N]| {
        (v.iter()
            .enumerate()
            .map(|(i, x)| (x / sc(i)).powi(2))
            .sum::<f64>()
            / N as f64)
            .sqrt()
    };
    let (d0, d1) = (norm(y), norm(f0));
    let h0 = if d0 < 1e-5 || d1 < 1e-5 {
        1e-6
    } else {
        0.01 * d0 / d1
    };
    let y1 = combo(y, h0, &[(1.0, f0)]);
    let mut f1 = [0.0; N];
    sys.rhs(t + h0, &y1, &mut f1);
    stats.evaluations += 1;
    let mut diff = [0.0; N];
    for i in 0..N {
        diff[i] = f1[i] - f0[i];
    }
    let d2 = norm(&diff) / h0;
    let h1 = if d1.max(d2) <= 1e-15 {
        (h0 * 1e-3).max(1e-6)
    } else {
        (0.01 / d1.max(d2)).powf(1.0 / (order as f64 + 1.0))
    };
    (100.0 * h0).min(h1)
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Osc {
        w: f64,
        zeta: f64,
        f: f64,
        wf: f64,
    }
    impl Rhs<2> for Osc {
        fn rhs(&self, t: f64, x: &[f64; 2], dx: &mut [f64; 2]) {
            dx[0] = x[1];
            dx[1] = -self.w * self.w * x[0] - 2.0 * self.zeta * self.w * x[1]
                + self.f * (self.wf * t).sin();
        }
    }

    #[test]
    fn undamped_oscillator_to_tolerance() {
        let s = Osc {
            w: 2.0,
            zeta: 0.0,
            f: 0.0,
            wf: 0.0,
        };
        let times: Vec<f64> = (0..=1000).map(|i| i as f64 * 0.01).collect();
        let mut maxe = 0.0f64;
        solve_at(
            &s,
            0.0,
            [1.0, 0.0],
            &times,
            &[],
            &SolverOptions {
                rtol: 1e-10,
                atol: 1e-12,
                ..Default::default()
            },
            |i, x| {
                maxe = maxe.max((x[0] - (2.0 * times[i]).cos()).abs());
            },
        )
        .unwrap();
        assert!(maxe < 1e-8, "{maxe}");
    }
}
