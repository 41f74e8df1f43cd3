//! The step helpers every method takes: the stage combination `y + h·Σ c_j k_j`,
//! a segment's first step (Hairer's initial guess, Hairer, Nørsett &
//! Wanner, *Solving ODEs I*, II.4), the step clipped to a segment's end and
//! checked against the budget, the serving of output times from a step's
//! dense output, and the [`Run`] a solve hands down to its segments.

use super::system::{OdeSystem, SolverOptions, SolverStats};
use crate::error::OdeError;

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
