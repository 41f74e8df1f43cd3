//! The ODE driver shared by every method: the system trait ([`OdeSystem`],
//! [`Rhs`]), the method choice and tolerances, and [`solve_at`], which
//! integrates across the right-hand side's breaks (the tub start) and
//! serves the states at requested output times from each method's dense
//! output. The methods are one file each: `dp54.rs` (Dormand–Prince
//! 5(4)), `dop853.rs` and `adams.rs`.

use crate::error::OdeError;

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
    /// `dx = f(t, x)`.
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

crate::error::choice! {
    /// The integration method.
    #[derive(Default)]
    pub enum Method("solver method") {
        /// Dormand–Prince 5(4) (`dp54.rs`).
        Dp54 = "dp54" | "dopri5" | "rk45",
        /// DOP853 (`dop853.rs`): order 8, fewer steps at tight
        /// tolerances.
        Dop853 = "dop853",
        /// Adams–Bashforth–Moulton PECE of variable step, order 11
        /// predicting and 12 correcting (`adams.rs`): two evaluations
        /// a step.
        #[default]
        Adams = "adams" | "abm",
    }
}

/// The smallest relative tolerance: 100 ε (2.2204e-14, where SciPy's
/// `solve_ivp` floors it) down to the 2.2e-14 that the messages and the
/// README give; below it the error estimate is rounding and no step passes.
pub const MIN_RTOL: f64 = 2.2e-14;

/// Tolerances and limits. The default is Adams PECE at rtol 1e-9, atol
/// 1e-12, no step limit and a budget of 5·10^7 steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverOptions {
    /// The integration method.
    pub method: Method,
    /// Relative tolerance of the local error estimate, per state (at least
    /// [`MIN_RTOL`]).
    pub rtol: f64,
    /// Absolute tolerance of the local error estimate, per state, in each
    /// state's unit (≥ 0). A state's error is scaled by
    /// `atol + rtol·max(|x_n|, |x_n+1|)` over the step.
    pub atol: f64,
    /// Largest step, s; 0 for none.
    pub h_max: f64,
    /// Give up after this many attempted (accepted or rejected) steps.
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
            method: Method::Adams,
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
    /// Accepted steps.
    pub steps: usize,
    /// Rejected steps (error estimate above tolerance).
    pub rejected: usize,
    /// Evaluations of the right-hand side.
    pub evaluations: usize,
}

/// `y + h·Σ c_j·k_j`: one stage of an explicit method.
#[inline]
pub(super) fn combo<const N: usize>(y: &[f64; N], h: f64, terms: &[(f64, &[f64; N])]) -> [f64; N] {
    let mut out = *y;
    for (c, k) in terms {
        let ch = c * h;
        for i in 0..N {
            out[i] += ch * k[i];
        }
    }
    out
}

/// The checks before every attempted step of a stretch to `t_end`, shared
/// by every method: the step budget, and a step that has shrunk to nothing.
pub(super) fn check_step(
    stats: &SolverStats,
    opts: &SolverOptions,
    t: f64,
    h: f64,
    t_end: f64,
) -> Result<(), OdeError> {
    if stats.steps + stats.rejected >= opts.max_steps {
        return Err(OdeError::TooManySteps {
            max_steps: opts.max_steps,
            t,
            t_end,
            h,
        });
    }
    if h.is_nan() || h <= 1e-14 * t.abs().max(1.0) {
        return Err(OdeError::StepUnderflow { t });
    }
    Ok(())
}

/// The start of a segment from `(t, y)` to `t_end`: `f(t, y)` into `f0`,
/// and the first step (`h_prev` where the segment before left one, else
/// Hairer's guess for a method of order `order`) within the step limit,
/// and the limit.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn first_step<const N: usize, S: OdeSystem<N>>(
    sys: &S,
    t: f64,
    y: &[f64; N],
    t_end: f64,
    h_prev: f64,
    order: i32,
    run: &mut Run,
    f0: &mut [f64; N],
) -> (f64, f64) {
    sys.rhs(t, y, f0);
    run.stats.evaluations += 1;
    let span = t_end - t;
    let h_max = run.opts.step_limit(span);
    let h = if h_prev > 0.0 {
        h_prev
    } else {
        initial_step(sys, t, y, f0, run.opts, order, &mut run.stats)
    };
    (h.min(h_max).min(span), h_max)
}

/// The step `h` from `t`, cut to end on `t_end` where it would reach it,
/// then checked ([`check_step`]): the step's end, and whether it is the
/// segment's last.
#[inline(always)]
pub(super) fn clip_step(
    stats: &SolverStats,
    opts: &SolverOptions,
    t: f64,
    h: &mut f64,
    t_end: f64,
) -> Result<(f64, bool), OdeError> {
    let last = t + *h >= t_end;
    if last {
        *h = t_end - t;
    }
    check_step(stats, opts, t, *h, t_end)?;
    Ok((if last { t_end } else { t + *h }, last))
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
) -> Result<SolverStats, OdeError> {
    if !(opts.rtol >= MIN_RTOL && opts.atol >= 0.0) {
        return Err(OdeError::Tolerance {
            rtol: opts.rtol,
            atol: opts.atol,
        });
    }
    if times.windows(2).any(|w| w[1] < w[0]) || times.first().is_some_and(|&t| t < t_start) {
        return Err(OdeError::OutputTimes);
    }
    let Some(&t_end) = times.last() else {
        return Ok(SolverStats::default());
    };
    let mut next = 0;
    while next < times.len() && times[next] == t_start {
        out(next, &y0);
        next += 1;
    }
    if next == times.len() {
        // Every output is at the start: nothing to integrate.
        return Ok(SolverStats::default());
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
            segments::<$m, N, S, false>(sys, t_start, y0, &segs, &mut run, &mut out)?;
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
fn segments<const M: u8, const N: usize, S: OdeSystem<N>, const V: bool>(
    sys: &S,
    mut t: f64,
    mut y: [f64; N],
    segs: &[f64],
    run: &mut Run,
    out: &mut impl FnMut(usize, &[f64; N]),
) -> Result<(), OdeError> {
    let mut h = 0.0;
    for &seg_end in segs {
        let (ny, nh) = match M {
            0 => super::dp54::segment(sys, t, y, seg_end, h, run, out)?,
            1 => super::dop853::segment(sys, t, y, seg_end, h, run, out)?,
            _ => super::adams::segment::<N, S, V>(sys, t, y, seg_end, h, run, out)?,
        };
        y = ny;
        h = nh;
        t = seg_end;
    }
    Ok(())
}

/// [`segments`] compiled for AVX2: the stage sums of the 6-state drum run
/// four lanes wide, and the Adams rows through the intrinsics of
/// `rows.rs`. Only the instruction selection changes: Rust fuses no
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
) -> Result<(), OdeError> {
    segments::<M, N, S, true>(sys, t, y, segs, run, out)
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

    /// A run longer than the step budget says where it stood, how much was
    /// left, and what to do, not only that the model may be unstable.
    #[test]
    fn a_spent_step_budget_says_how_much_of_the_run_was_left() {
        let s = Osc {
            w: 2.0,
            zeta: 0.0,
            f: 0.0,
            wf: 0.0,
        };
        for method in [Method::Dp54, Method::Dop853, Method::Adams] {
            let opts = SolverOptions {
                method,
                max_steps: 50,
                ..Default::default()
            };
            let e =
                solve_at(&s, 0.0, [1.0, 0.0], &[0.0, 100.0], &[], &opts, |_, _| {}).unwrap_err();
            let OdeError::TooManySteps { t, t_end, h, .. } = e else {
                panic!("{e}");
            };
            assert_eq!(t_end, 100.0);
            let more = ((t_end - t) / h).ceil();
            assert!(more > 100.0, "{method:?}: {more}");
            assert_eq!(
                e.to_string(),
                format!(
                    "gave up after 50 steps at t = {t} s of a stretch to 100 s (step {h:e} s; the rest would take about {} more at that step): split the run into shorter parts, or, if that step is far too small for the model, these parameters may make the run unstable",
                    crate::error::Shown(more)
                )
            );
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

    #[test]
    fn a_tolerance_below_rounding_is_refused_before_any_step() {
        let s = Osc {
            w: 2.0,
            zeta: 0.0,
            f: 0.0,
            wf: 0.0,
        };
        for (rtol, ok) in [
            (1e-20, false),
            (0.0, false),
            (2.19e-14, false),
            (2.2e-14, true),
        ] {
            let opts = SolverOptions {
                rtol,
                atol: 1e-15,
                ..Default::default()
            };
            let r = solve_at(&s, 0.0, [1.0, 0.0], &[0.1], &[], &opts, |_, _| {});
            match r {
                Ok(_) => assert!(ok, "rtol {rtol} passed"),
                Err(e) => {
                    assert!(!ok, "rtol {rtol}: {e}");
                    assert!(e.to_string().contains("expected rtol ≥ 2.2e-14"), "{e}");
                }
            }
        }
    }

    #[test]
    fn outputs_only_at_the_start_take_no_step() {
        // A run shorter than half a sample period has its one sample at
        // the start: the initial state, by every method, with no step.
        let s = Osc {
            w: 2.0,
            zeta: 0.1,
            f: 1.0,
            wf: 3.0,
        };
        for method in [Method::Dp54, Method::Dop853, Method::Adams] {
            let mut got = Vec::new();
            let opts = SolverOptions {
                method,
                ..Default::default()
            };
            let stats = solve_at(&s, 0.5, [1.0, -2.0], &[0.5, 0.5], &[0.7], &opts, |i, x| {
                got.push((i, *x))
            })
            .unwrap();
            assert_eq!(got, vec![(0, [1.0, -2.0]), (1, [1.0, -2.0])], "{method:?}");
            assert_eq!((stats.steps, stats.evaluations), (0, 0), "{method:?}");
        }
    }
}
