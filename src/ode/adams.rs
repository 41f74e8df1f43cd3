//! Adams–Bashforth–Moulton in PECE mode with variable step size, the
//! divided-difference form of Krogh and of Shampine & Gordon (Hairer,
//! Nørsett & Wanner, *Solving ODEs I*, III.5, Eqs. 5.5–5.9).
//!
//! With `Φ*_j(n) = Π_{i<j}(t_{n+1} − t_{n−i})·f[t_n, …, t_{n−j}]`, a step of
//! order `k` from `t_n` to `t_{n+1} = t_n + h` is
//!
//! - predict: `p = y_n + h Σ_{j<k} g_j Φ*_j(n)` (explicit Adams, order `k`);
//! - evaluate `f(t_{n+1}, p)`, then `Φ^p_k = f(t_{n+1}, p) − Σ_{j<k} Φ*_j(n)`;
//! - correct: `y_{n+1} = p + h g_k Φ^p_k` (implicit Adams, order `k + 1`);
//! - estimate the error of order `k`: `h (g_k − g_{k−1}) Φ^p_k`, in SciPy's
//!   norm (the RMS of `e_i / (atol + rtol·max(|y_n,i|, |y_{n+1},i|))`);
//! - evaluate `f(t_{n+1}, y_{n+1})` and update the differences:
//!   `Φ_{j+1}(n+1) = Φ_j(n+1) − Φ*_j(n)`, `Φ_0(n+1) = f_{n+1}`, kept as
//!   `Φ_j(n+1) = f_{n+1} − P_j` with the prefix sums `P_j = Σ_{i<j} Φ*_i(n)`,
//!   so that the predictor `y_n + h (G f_n − Σ_j g_j β_j P_j)`,
//!   `G = Σ_j g_j β_j`, waits on the newest evaluation by one multiply.
//!
//! Here `g_j = ∫_0^1 B_j(s) ds` with `B_j(s) = Π_{i<j}(α_i s + 1 − α_i)`,
//! `α_i = h/(t_{n+1} − t_{n−i})`, and `Φ*_j = β_j Φ_j` with
//! `β_j = Π_{i<j}(t_{n+1} − t_{n−i})/(t_n − t_{n−i−1})`. While the step size
//! stays the same the coefficients stay the same and are not recomputed,
//! so the step controller keeps `h` unless the error asks for a change:
//! down (to an estimate of 0.4) when the estimate passes 0.5, which keeps a
//! step held by stability close to its limit, doubled when doubling would still
//! leave it below a quarter.
//!
//! Two evaluations a step whatever the order, against twelve of DOP853: at
//! tight tolerances on a smooth, non-stiff forcing such as the drum's
//! run-up and spin this is the cheapest of the three methods. Its region
//! of stability is small (|hλ| ≲ 0.08 at order 11), so at loose tolerances
//! the drum's step is held by the 7.8 Hz mode and hardly grows as the
//! tolerance loosens (it still takes fewer evaluations than DOP853 there);
//! at 1e-9 the tolerance holds it about as much (docs/design.md, "The
//! solvers"; docs/benchmarks.md gives the step counts). The run
//! starts at order 1 and rises by one a step to [`MAX_ORDER`], doubling
//! the step while the error allows (Shampine & Gordon's start). The dense
//! output is the corrector's own polynomial, integrated to `θh`:
//! `y(t_n + θh) = y_n + h (Σ_{j<k} G_j(θ) Φ*_j + G_k(θ) Φ^p_k)` with
//! `G_j(θ) = ∫_0^θ B_j`, continuous at both ends of the step. Fixed-size
//! arrays only: the stepping loop allocates nothing.

use super::step::{clip_step, first_step, serve_outputs, Run};
use super::system::{OdeSystem, SolverStats};
use crate::error::OdeError;

/// The predictor's highest order; the corrector is one higher. Order 11
/// is where PECE's region of stability still holds the drum's third mode
/// (7.8 Hz, ζ 0.18) at the steps rtol 1e-9 asks for: at order 12 the region
/// shrinks to |hλ| ≈ 0.05 and the steps with it, and at order 10 the error
/// asks for more steps; 11 takes the fewest on the drum (docs/benchmarks.md
/// gives the step count by order).
pub const MAX_ORDER: usize = 11;
/// Differences kept: `Φ_0 … Φ_{MAX_ORDER}`.
const KS: usize = MAX_ORDER + 1;

/// `1/(m + 1)`, `m = 0..=KS`.
const INV: [f64; KS + 1] = {
    let mut v = [0.0; KS + 1];
    let mut m = 0;
    while m <= KS {
        v[m] = 1.0 / (m as f64 + 1.0);
        m += 1;
    }
    v
};

/// `2^{k+1}`, `k = 0..KS`.
const DOUBLING: [f64; KS] = {
    let mut v = [0.0; KS];
    let mut k = 0;
    let mut p = 2.0;
    while k < KS {
        v[k] = p;
        p *= 2.0;
        k += 1;
    }
    v
};

/// The coefficients of one step: they depend on the order, the step and
/// the `k − 1` steps before it, and nothing else. Every array has its
/// full length, zero past the order, so that the step's loops have a fixed
/// length and the compiler unrolls them.
#[derive(Clone, Copy)]
struct Coefficients {
    /// The order and step they were computed for, and whether the steps
    /// before were all `h` (then they serve again while the step stays).
    k: usize,
    h: f64,
    uniform: bool,
    /// `b[j][m]`: the coefficient of `s^m` in `B_j(s)`, `j ≤ k`.
    b: [[f64; KS + 1]; KS],
    /// `bt[m][j] = b[j][m]/(m + 1)`, so that `G_j(θ) = Σ_m θ^{m+1} bt[m][j]`
    /// is a sum of rows.
    bt: [[f64; KS]; KS + 1],
    /// `g_j`, `j ≤ k`.
    g: [f64; KS],
    /// `β_j`, `j < k`.
    beta: [f64; KS],
    /// `g_j β_j`, `j < k`.
    gb: [f64; KS],
    /// `G = Σ_j g_j β_j` and `B = Σ_j β_j`, the weights of `f_n` in the
    /// predictor and in `Σ Φ*_j`.
    gsum: f64,
    bsum: f64,
}

impl Coefficients {
    fn empty() -> Self {
        Self {
            k: 0,
            h: f64::NAN,
            uniform: false,
            b: [[0.0; KS + 1]; KS],
            bt: [[0.0; KS]; KS + 1],
            g: [0.0; KS],
            beta: [0.0; KS],
            gb: [0.0; KS],
            gsum: 0.0,
            bsum: 0.0,
        }
    }

    /// Make them those of order `k`, step `h` after the steps `past` (the
    /// newest first), computing them only where they may differ.
    #[inline(always)]
    fn update(&mut self, k: usize, h: f64, past: &[f64; KS]) {
        // Every step of another size recomputes them, so if they were
        // computed for this order and size after steps of this size, every
        // step since was this size too.
        if !(self.uniform && self.k == k && self.h == h) {
            self.compute(k, h, past);
        }
    }

    /// Compute them for order `k`, step `h` after the steps `past` (the
    /// newest first).
    fn compute(&mut self, k: usize, h: f64, past: &[f64; KS]) {
        *self = Self::empty();
        self.k = k;
        self.h = h;
        self.uniform = past[..k - 1].iter().all(|&p| p == h);
        // psi = t_{n+1} − t_{n−j}, psi_old = t_n − t_{n−j−1}.
        let (mut psi, mut psi_old) = (h, 0.0);
        self.b[0][0] = 1.0;
        self.beta[0] = 1.0;
        for j in 0..k {
            // B_{j+1}(s) = B_j(s)·(α_j s + 1 − α_j), with 1 − α_j formed as
            // (psi − h)/psi so that it is exact for the first step.
            let (alpha, rest) = (h / psi, (psi - h) / psi);
            for m in 0..=j {
                let bm = self.b[j][m];
                self.b[j + 1][m] += rest * bm;
                self.b[j + 1][m + 1] += alpha * bm;
            }
            if j + 1 < k {
                psi_old += past[j];
                self.beta[j + 1] = self.beta[j] * psi / psi_old;
                psi += past[j];
            }
        }
        for j in 0..=k {
            for m in 0..=j {
                self.bt[m][j] = self.b[j][m] * INV[m];
            }
            self.g[j] = (0..=j).map(|m| self.bt[m][j]).sum();
        }
        for j in (0..MAX_ORDER).rev() {
            self.gb[j] = self.g[j] * self.beta[j];
            self.gsum += self.gb[j];
            self.bsum += self.beta[j];
        }
    }
}

/// `a·x`.
#[inline(always)]
fn scaled<const N: usize>(a: f64, x: &[f64; N]) -> [f64; N] {
    std::array::from_fn(|i| a * x[i])
}

/// `acc += a·x`.
#[inline(always)]
fn axpy<const N: usize>(acc: &mut [f64; N], a: f64, x: &[f64; N]) {
    for i in 0..N {
        acc[i] += a * x[i];
    }
}

/// `acc += x`.
#[inline(always)]
fn add<const N: usize>(acc: &mut [f64; N], x: &[f64; N]) {
    for i in 0..N {
        acc[i] += x[i];
    }
}

/// `acc −= x`.
#[inline(always)]
fn sub<const N: usize>(acc: &mut [f64; N], x: &[f64; N]) {
    for i in 0..N {
        acc[i] -= x[i];
    }
}

/// One segment without a break inside, as [`super::solve_at`]'s.
/// Each segment starts afresh at order 1, since the differences do not
/// carry across a break of the right-hand side.
#[inline(always)]
pub(super) fn segment<const N: usize, S: OdeSystem<N>, const V: bool>(
    sys: &S,
    t: f64,
    y: [f64; N],
    t_end: f64,
    _h_prev: f64,
    run: &mut Run,
    out: &mut impl FnMut(usize, &[f64; N]),
) -> Result<([f64; N], f64), OdeError> {
    segment_to_order::<N, S, V>(sys, t, y, t_end, MAX_ORDER, run, out)
}

/// [`segment`] with the order capped at `max_order` (≤ [`MAX_ORDER`]): the
/// tests measure the method's convergence at low orders, where the error
/// stays above rounding.
#[inline(always)]
fn segment_to_order<const N: usize, S: OdeSystem<N>, const V: bool>(
    sys: &S,
    t: f64,
    y: [f64; N],
    t_end: f64,
    max_order: usize,
    run: &mut Run,
    out: &mut impl FnMut(usize, &[f64; N]),
) -> Result<([f64; N], f64), OdeError> {
    if N <= 4 {
        segment_rows::<N, 4, S, V>(sys, t, y, t_end, max_order, run, out)
    } else if N <= 8 {
        segment_rows::<N, 8, S, V>(sys, t, y, t_end, max_order, run, out)
    } else {
        segment_rows::<N, N, S, V>(sys, t, y, t_end, max_order, run, out)
    }
}

/// `x` in a row of `W ≥ N` lanes, zero past `N`.
#[inline(always)]
fn pad<const N: usize, const W: usize>(x: &[f64; N]) -> [f64; W] {
    std::array::from_fn(|i| if i < N { x[i] } else { 0.0 })
}

/// The state in the first `N` lanes of a row.
#[inline(always)]
fn unpad<const N: usize, const W: usize>(r: &[f64; W]) -> [f64; N] {
    std::array::from_fn(|i| if i < W { r[i] } else { 0.0 })
}

/// [`segment_to_order`] with the state in rows of `W ≥ N` lanes (two
/// whole AVX registers for the drum's six, so no row is split in three).
#[inline(always)]
fn segment_rows<const N: usize, const W: usize, S: OdeSystem<N>, const V: bool>(
    sys: &S,
    mut t: f64,
    y0: [f64; N],
    t_end: f64,
    max_order: usize,
    run: &mut Run,
    out: &mut impl FnMut(usize, &[f64; N]),
) -> Result<([f64; N], f64), OdeError> {
    let (pad, unpad) = (pad::<N, W>, unpad::<N, W>);
    let mut y: [f64; W] = pad(&y0);
    let max_order = max_order.clamp(1, MAX_ORDER);
    // f_n = Φ_0(n); the prefix sums `P_j = Σ_{i<j} Φ*_i(n−1)` (so that
    // Φ_j(n) = f_n − P_j; P_0 = 0); Φ*_j(n) (zero for j ≥ k); and the
    // steps before this one, the newest first.
    let mut prefix = [[0.0; W]; KS];
    let mut star = [[0.0; W]; KS];
    let mut past = [0.0; KS];
    // f(t, y) into a local of N lanes, then padded into its row.
    let mut f0 = [0.0; N];
    let (mut h, h_max) = first_step(sys, t, &y0, t_end, 0.0, 1, run, &mut f0);
    let mut f: [f64; W] = pad(&f0);
    let (times, opts) = (run.times, run.opts);
    let (next, stats) = (&mut run.next, &mut run.stats);
    // The order, and the rejections in a row.
    let (mut k, mut fails) = (1, 0);
    let mut co = Coefficients::empty();
    // The drive's state at t, stepped with the solution.
    let mut carry = sys.carry(t);
    loop {
        let (tn, last) = clip_step(stats, opts, t, &mut h, t_end)?;
        co.update(k, h, &past);
        let (p, sum) = predict::<W, V>(&co, &f, &prefix, &y, h);
        let (drive, carry_next) = sys.drive_after(&carry, t, tn - t);
        let fp = pad(&evaluate(sys, tn, &unpad(&p), &drive, stats));
        let (top, yn, err) = correct::<N, W>(&co, k, h, &y, &p, &fp, &sum, opts.atol, opts.rtol);
        let power = 1.0 / (k as f64 + 1.0);
        if err.is_nan() || err > 1.0 {
            stats.rejected += 1;
            fails += 1;
            (h, k) = after_rejection(h, k, fails, err, power);
            continue;
        }
        fails = 0;
        stats.steps += 1;
        let fnew = evaluate(sys, tn, &unpad(&yn), &drive, stats);
        carry = carry_next;
        differences::<W, V>(&co, &f, &mut prefix, &mut star);
        if *next < times.len() && times[*next] <= tn {
            let at = |theta: f64| unpad(&dense_at(&co, k, &top, &star, &y, h, theta));
            serve_outputs(times, next, t, h, tn, &unpad(&yn), at, out);
        }
        past.copy_within(0..KS - 1, 1);
        past[0] = h;
        t = tn;
        y = yn;
        f = pad(&fnew);
        if last {
            return Ok((unpad(&y), h));
        }
        h = accepted_step(h, err, k, power).min(h_max);
        if k < max_order {
            k += 1;
        }
    }
}

/// Predict from `f_n` and the prefix sums `P_j`: with `Φ_j(n) = f_n − P_j`,
/// `p = y_n + h (G f_n − Σ_j g_j β_j P_j)` and
/// `Σ_j Φ*_j = B f_n − Σ_j β_j P_j`. The sums over `P` do not wait on
/// `f_n`, so the step's chain from one evaluation to the next is a
/// multiply and a subtraction long. Returns the predictor and `Σ Φ*_j`.
#[inline(always)]
fn predict<const N: usize, const V: bool>(
    co: &Coefficients,
    f: &[f64; N],
    prefix: &[[f64; N]; KS],
    y: &[f64; N],
    h: f64,
) -> ([f64; N], [f64; N]) {
    #[cfg(target_arch = "x86_64")]
    if V && N % 4 == 0 {
        // SAFETY: `V` is set in the solver's AVX2 build alone, which runs
        // after the CPU is checked for AVX2; `N` is a multiple of four.
        let (g, b) = (co.gsum, co.bsum);
        return unsafe { super::rows::predict(&co.gb, &co.beta, g, b, prefix, f, y, h) };
    }
    // P_0 = 0; the smallest terms first.
    let (mut q, mut r) = ([0.0; N], [0.0; N]);
    for j in (1..MAX_ORDER).rev() {
        axpy(&mut q, co.gb[j], &prefix[j]);
        axpy(&mut r, co.beta[j], &prefix[j]);
    }
    let (mut p, mut sum) = ([0.0; N], [0.0; N]);
    for i in 0..N {
        p[i] = y[i] + h * (co.gsum * f[i] - q[i]);
        sum[i] = co.bsum * f[i] - r[i];
    }
    (p, sum)
}

/// Correct at order `k` from the predictor `p` and `fp = f(t_{n+1}, p)`:
/// returns `Φ^p_k`, `y_{n+1}` and the error estimate in SciPy's norm.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn correct<const N: usize, const W: usize>(
    co: &Coefficients,
    k: usize,
    h: f64,
    y: &[f64; W],
    p: &[f64; W],
    fp: &[f64; W],
    sum: &[f64; W],
    atol: f64,
    rtol: f64,
) -> ([f64; W], [f64; W], f64) {
    // Correct: Φ^p_k = f(p) − Σ_{j<k} Φ*_j, y_{n+1} = p + h g_k Φ^p_k, in
    // every lane (zero past N); the error over the N states.
    let (mut top, mut yn) = ([0.0; W], [0.0; W]);
    let (hg, he) = (h * co.g[k], h * (co.g[k] - co.g[k - 1]));
    for i in 0..W {
        top[i] = fp[i] - sum[i];
        yn[i] = p[i] + hg * top[i];
    }
    // The padding lanes hold zeros and add zero; summed all the same, so
    // that every lane of a row is live and the rows stay whole registers.
    let mut err = 0.0;
    for i in 0..W {
        let (a, b) = (y[i].abs(), yn[i].abs());
        let sc = if i < N {
            atol + rtol * if a > b { a } else { b }
        } else {
            1.0
        };
        let e = he * top[i] / sc;
        err += e * e;
    }
    (top, yn, (err / N as f64).sqrt())
}

/// The step and order after the `fails`-th rejection in a row of a step
/// `h` at order `k`, with error `err` (NaN or above 1) and
/// `power = 1/(k + 1)`.
#[inline(always)]
fn after_rejection(h: f64, k: usize, fails: u32, err: f64, power: f64) -> (f64, usize) {
    let r = if err.is_finite() {
        (0.2 / err).powf(power).clamp(0.25, 0.9)
    } else {
        0.25
    };
    // Repeated failure: the differences mislead; start again from the
    // first order on what is known.
    (h * r, if fails >= 3 { 1 } else { k })
}

/// `f(t, x)` with the drive at `t` given, counted.
#[inline(always)]
fn evaluate<const N: usize, S: OdeSystem<N>>(
    sys: &S,
    t: f64,
    x: &[f64; N],
    drive: &S::Drive,
    stats: &mut SolverStats,
) -> [f64; N] {
    let mut dx = [0.0; N];
    sys.rhs_driven(t, x, drive, &mut dx);
    stats.evaluations += 1;
    dx
}

/// The step after an accepted step `h` with error `err` at order `k`
/// (`power = 1/(k + 1)`): kept, doubled or shrunk, before the step limit.
#[inline(always)]
fn accepted_step(mut h: f64, err: f64, k: usize, power: f64) -> f64 {
    // Doubling multiplies the error by about 2^{k+1}.
    if err * DOUBLING[k] <= 0.25 {
        h *= 2.0;
    } else if err > 0.5 {
        h *= (0.4 / err).powf(power).max(0.5);
    }
    h
}

/// The dense output at `θ` in the step of `h` from `y_n`: the corrector's
/// polynomial integrated to `θh`.
#[inline(always)]
fn dense_at<const N: usize>(
    co: &Coefficients,
    k: usize,
    top: &[f64; N],
    star: &[[f64; N]; KS],
    y: &[f64; N],
    h: f64,
    theta: f64,
) -> [f64; N] {
    // y_n + h (Σ_{j<k} G_j(θ) Φ*_j + G_k(θ) Φ^p_k); the Φ*_j are
    // zero from k on, and so is G_j past k.
    let (mut big, mut x) = ([0.0; KS], theta);
    for m in 0..=KS {
        axpy(&mut big, x, &co.bt[m]);
        x *= theta;
    }
    let mut v = scaled(big[k], top);
    for j in (0..MAX_ORDER).rev() {
        axpy(&mut v, big[j], &star[j]);
    }
    for i in 0..N {
        v[i] = y[i] + h * v[i];
    }
    v
}

/// After an accepted step from `t_n`: `Φ*_j(n) = β_j (f_n − P_j)` into
/// `star` (for the dense output), and the prefix sums of the next step,
/// `P_{j+1} = Σ_{i≤j} Φ*_i(n)`, so that `Φ_j(n+1) = f_{n+1} − P_j` is the
/// recurrence `Φ_{j+1}(n+1) = Φ_j(n+1) − Φ*_j(n)`, `Φ_0(n+1) = f_{n+1}`.
#[inline(always)]
fn differences<const N: usize, const V: bool>(
    co: &Coefficients,
    f: &[f64; N],
    prefix: &mut [[f64; N]; KS],
    star: &mut [[f64; N]; KS],
) {
    #[cfg(target_arch = "x86_64")]
    if V && N % 4 == 0 {
        // SAFETY: as in `predict`.
        return unsafe { super::rows::differences(&co.beta, f, prefix, star) };
    }
    for j in 0..MAX_ORDER {
        let mut d = *f;
        sub(&mut d, &prefix[j]);
        star[j] = scaled(co.beta[j], &d);
    }
    let mut acc = [0.0; N];
    for j in 0..KS - 1 {
        add(&mut acc, &star[j]);
        prefix[j + 1] = acc;
    }
}

#[cfg(test)]
mod tests {
    use super::super::system::{Rhs, SolverOptions};
    use super::*;

    /// `x'' + 2ζw x' + w² x = F sin(wf t)` from rest.
    struct Forced;
    const W: f64 = 3.0;
    const ZETA: f64 = 0.1;
    const WF: f64 = 5.0;
    impl Rhs<2> for Forced {
        fn rhs(&self, t: f64, x: &[f64; 2], dx: &mut [f64; 2]) {
            dx[0] = x[1];
            dx[1] = -W * W * x[0] - 2.0 * ZETA * W * x[1] + (WF * t).sin();
        }
    }

    /// The exact solution of [`Forced`] from rest.
    fn exact(t: f64) -> f64 {
        // Particular part A sin + B cos, then the homogeneous part matching
        // x(0) = x'(0) = 0.
        let d = (W * W - WF * WF).powi(2) + (2.0 * ZETA * W * WF).powi(2);
        let a = (W * W - WF * WF) / d;
        let b = -2.0 * ZETA * W * WF / d;
        let wd = W * (1.0 - ZETA * ZETA).sqrt();
        let c1 = -b;
        let c2 = (-(a * WF) + ZETA * W * c1) / wd;
        a * (WF * t).sin()
            + b * (WF * t).cos()
            + (-ZETA * W * t).exp() * (c1 * (wd * t).cos() + c2 * (wd * t).sin())
    }

    /// The error at `t = 2` with every step `h` (the tolerance too loose to
    /// matter, so the step is `h_max` once the start has doubled up to it),
    /// at order `k`.
    fn error_at(k: usize, h: f64) -> f64 {
        let opts = SolverOptions {
            rtol: 1e3,
            atol: 1e3,
            h_max: h,
            ..Default::default()
        };
        let times = [2.0];
        let mut run = Run::new(&times, &opts);
        let mut got = 0.0;
        segment_to_order::<2, _, false>(&Forced, 0.0, [0.0, 0.0], 2.0, k, &mut run, &mut |_, x| {
            got = x[0]
        })
        .unwrap();
        (got - exact(2.0)).abs()
    }

    #[test]
    fn converges_at_one_order_above_the_predictor() {
        // PECE with the corrector one order up: global order k + 1. (From
        // order 7 on, the start's own error, unchecked at this tolerance,
        // floors the error near 1e-11 before the order shows; at rtol 1e-9
        // the same run at h = 0.005 is within 3e-15.)
        for (k, h) in [(3, 0.02), (5, 0.02)] {
            let (e1, e2) = (error_at(k, h), error_at(k, h / 2.0));
            let order = (e1 / e2).log2();
            println!("adams order {k}: errors {e1:.3e}, {e2:.3e}: observed order {order:.2}");
            assert!(
                (order - (k as f64 + 1.0)).abs() < 0.4,
                "order {k}: observed {order}"
            );
        }
    }

    #[test]
    fn integrates_a_polynomial_exactly_on_uneven_steps() {
        // x' = 5 t^4 with x(0) = 0: order 5 and up integrates it exactly
        // whatever the steps, so the start's doubling steps and the
        // variable-step coefficients are checked to rounding.
        struct Quartic;
        impl Rhs<1> for Quartic {
            fn rhs(&self, t: f64, _x: &[f64; 1], dx: &mut [f64; 1]) {
                dx[0] = 5.0 * t.powi(4);
            }
        }
        let opts = SolverOptions {
            rtol: 1e-12,
            atol: 1e-12,
            ..Default::default()
        };
        let times: Vec<f64> = (1..=40).map(|i| i as f64 * 0.05).collect();
        let mut run = Run::new(&times, &opts);
        let mut worst = 0.0f64;
        segment::<1, _, false>(&Quartic, 0.0, [0.0], 2.0, 0.0, &mut run, &mut |i, x| {
            worst = worst.max((x[0] - times[i].powi(5)).abs() / 32.0)
        })
        .unwrap();
        println!(
            "quartic: worst error {worst:.2e} of 32 over {} steps",
            run.stats.steps
        );
        assert!(worst < 1e-13, "{worst:e}");
        assert_eq!(run.next, times.len());
    }

    #[test]
    fn coefficients_of_even_steps_are_the_adams_ones() {
        // After k equal steps, g_j are the explicit Adams γ_j of the
        // backward-difference form: 1, 1/2, 5/12, 3/8, 251/720, 95/288.
        let mut co = Coefficients::empty();
        let h = 0.1;
        co.compute(5, h, &[h; KS]);
        let want = [1.0, 0.5, 5.0 / 12.0, 3.0 / 8.0, 251.0 / 720.0, 95.0 / 288.0];
        for j in 0..=5 {
            assert!((co.g[j] - want[j]).abs() < 1e-15, "g_{j} = {}", co.g[j]);
            if j < 5 {
                assert!(
                    (co.beta[j] - 1.0).abs() < 1e-15,
                    "beta_{j} = {}",
                    co.beta[j]
                );
            }
        }
        assert!(co.uniform);
    }

    /// Three coupled, damped, nonlinear oscillators, one forced: six states,
    /// so rows of eight lanes, as the drum's.
    struct Chain;
    impl Rhs<6> for Chain {
        fn rhs(&self, t: f64, x: &[f64; 6], dx: &mut [f64; 6]) {
            dx[..3].copy_from_slice(&x[3..]);
            dx[3] = -4.0 * x[0] + 0.5 * (x[1] - x[0]) - 0.1 * x[3] + (3.0 * t).sin();
            dx[4] = -9.0 * x[1].sin() + 0.5 * (x[0] - 2.0 * x[1] + x[2]) - 0.2 * x[4];
            dx[5] = -x[2] * x[2] * x[2] - 0.3 * x[5] + 0.5 * (x[1] - x[2]);
        }
    }

    /// Every output's bits and the step count of a solve of `sys` over
    /// 20 s at rtol 1e-10, with the AVX rows (`V`) or without.
    fn outputs<const N: usize, S: OdeSystem<N>, const V: bool>(sys: &S) -> (Vec<u64>, usize) {
        let opts = SolverOptions {
            rtol: 1e-10,
            atol: 1e-13,
            ..Default::default()
        };
        let times: Vec<f64> = (1..=400).map(|i| i as f64 * 0.05).collect();
        let mut run = Run::new(&times, &opts);
        let mut bits = Vec::new();
        let mut y0 = [0.0; N];
        y0[0] = 0.5;
        segment::<N, S, V>(sys, 0.0, y0, 20.0, 0.0, &mut run, &mut |_, x| {
            bits.extend(x.iter().map(|v| v.to_bits()))
        })
        .unwrap();
        assert_eq!(run.next, times.len());
        (bits, run.stats.steps)
    }

    /// [`outputs`] with the AVX rows, compiled for AVX2 as the solver's
    /// AVX2 build is.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn outputs_avx2<const N: usize, S: OdeSystem<N>>(sys: &S) -> (Vec<u64>, usize) {
        outputs::<N, S, true>(sys)
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn avx_rows_give_the_baseline_bits() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            eprintln!("no AVX2 here: nothing to compare");
            return;
        }
        // Rows of eight lanes (six states) and of four (two).
        let (plain, steps) = outputs::<6, _, false>(&Chain);
        // SAFETY: checked for AVX2 above.
        let (avx, avx_steps) = unsafe { outputs_avx2::<6, _>(&Chain) };
        assert!(steps > 500, "{steps} steps");
        assert_eq!(steps, avx_steps);
        assert!(plain == avx, "the AVX rows change the six-state solve");
        let (plain, _) = outputs::<2, _, false>(&Forced);
        // SAFETY: as above.
        let (avx, _) = unsafe { outputs_avx2::<2, _>(&Forced) };
        assert!(plain == avx, "the AVX rows change the two-state solve");
    }
}
