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

use super::step::{check_step, combo, first_step, serve_outputs, Run};
use super::system::OdeSystem;
use crate::error::OdeError;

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

/// One segment without a break inside, as [`super::solve_at`]'s.
#[inline(always)]
pub(super) fn segment<const N: usize, S: OdeSystem<N>>(
    sys: &S,
    mut t: f64,
    mut y: [f64; N],
    t_end: f64,
    h_prev: f64,
    run: &mut Run,
    out: &mut impl FnMut(usize, &[f64; N]),
) -> Result<([f64; N], f64), OdeError> {
    // k[0] is k1, the FSAL stage, … k[6] is k7.
    let mut k = [[0.0; N]; 7];
    let (mut h, h_max) = first_step(sys, t, &y, t_end, h_prev, 5, run, &mut k[0]);
    let (times, opts) = (run.times, run.opts);
    let (next, stats) = (&mut run.next, &mut run.stats);
    let mut fac_old = 1e-4f64;
    let mut last = false;
    loop {
        if t + 1.1 * h >= t_end {
            h = t_end - t;
            last = true;
        }
        check_step(stats, opts, t, h, t_end)?;
        let tn = if last { t_end } else { t + h };
        let yn = stages(sys, t, h, tn, &y, &mut k);
        stats.evaluations += 6;
        let err = error_norm(h, &y, &yn, &k, opts.atol, opts.rtol);
        if !err.is_finite() {
            stats.rejected += 1;
            h *= 0.1;
            last = false;
            continue;
        }
        let (fac11, fac) = pi_factor(err, fac_old);
        if err <= 1.0 {
            fac_old = err.max(1e-4);
            stats.steps += 1;
            // Dense output over [t, tn].
            if *next < times.len() && times[*next] <= tn {
                let r = dense_coefficients(h, &y, &yn, &k);
                serve_outputs(times, next, t, h, tn, &yn, |th| dense_at(&r, th), out);
            }
            y = yn;
            k[0] = k[6];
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

/// The six stages after `k1` of a step of `h` from `(t, y)` to `tn`, into
/// `k[1..]`; returns the 5th-order solution at `tn`.
#[inline(always)]
fn stages<const N: usize, S: OdeSystem<N>>(
    sys: &S,
    t: f64,
    h: f64,
    tn: f64,
    y: &[f64; N],
    k: &mut [[f64; N]; 7],
) -> [f64; N] {
    let mut d = [S::Drive::default(); 5];
    sys.drive(t, &[C2 * h, C3 * h, C4 * h, C5 * h, tn - t], &mut d);
    let y2 = combo(y, h, &[(A21, &k[0])]);
    sys.rhs_driven(t + C2 * h, &y2, &d[0], &mut k[1]);
    let y3 = combo(y, h, &[(A31, &k[0]), (A32, &k[1])]);
    sys.rhs_driven(t + C3 * h, &y3, &d[1], &mut k[2]);
    let y4 = combo(y, h, &[(A41, &k[0]), (A42, &k[1]), (A43, &k[2])]);
    sys.rhs_driven(t + C4 * h, &y4, &d[2], &mut k[3]);
    let y5 = combo(
        y,
        h,
        &[(A51, &k[0]), (A52, &k[1]), (A53, &k[2]), (A54, &k[3])],
    );
    sys.rhs_driven(t + C5 * h, &y5, &d[3], &mut k[4]);
    let y6 = combo(
        y,
        h,
        &[
            (A61, &k[0]),
            (A62, &k[1]),
            (A63, &k[2]),
            (A64, &k[3]),
            (A65, &k[4]),
        ],
    );
    sys.rhs_driven(tn, &y6, &d[4], &mut k[5]);
    let yn = combo(
        y,
        h,
        &[
            (A71, &k[0]),
            (A73, &k[2]),
            (A74, &k[3]),
            (A75, &k[4]),
            (A76, &k[5]),
        ],
    );
    sys.rhs_driven(tn, &yn, &d[4], &mut k[6]);
    yn
}

/// The RMS of the 4th-order estimate's error, scaled per state by
/// `atol + rtol·max(|y|, |yn|)`.
#[inline(always)]
fn error_norm<const N: usize>(
    h: f64,
    y: &[f64; N],
    yn: &[f64; N],
    k: &[[f64; N]; 7],
    atol: f64,
    rtol: f64,
) -> f64 {
    let mut err = 0.0;
    for i in 0..N {
        let e = h
            * (E1 * k[0][i]
                + E3 * k[2][i]
                + E4 * k[3][i]
                + E5 * k[4][i]
                + E6 * k[5][i]
                + E7 * k[6][i]);
        let sc = atol + rtol * y[i].abs().max(yn[i].abs());
        err += (e / sc) * (e / sc);
    }
    (err / N as f64).sqrt()
}

/// Hairer's PI step control: `(fac11, fac)`, the error's own factor and
/// the step's divisor after an accepted step, from the error and the
/// previous accepted step's.
#[inline(always)]
fn pi_factor(err: f64, fac_old: f64) -> (f64, f64) {
    let fac11 = err.powf(0.2 - 0.04 * 0.75);
    let mut fac = fac11 / fac_old.powf(0.04) / 0.9;
    fac = fac.clamp(0.1, 5.0);
    (fac11, fac)
}

/// The continuous extension's `r1 … r5` over an accepted step.
#[inline(always)]
fn dense_coefficients<const N: usize>(
    h: f64,
    y: &[f64; N],
    yn: &[f64; N],
    k: &[[f64; N]; 7],
) -> [[f64; N]; 5] {
    let mut r = [[0.0; N]; 5];
    for i in 0..N {
        let ydiff = yn[i] - y[i];
        let bspl = h * k[0][i] - ydiff;
        r[0][i] = y[i];
        r[1][i] = ydiff;
        r[2][i] = bspl;
        r[3][i] = ydiff - h * k[6][i] - bspl;
        r[4][i] = h
            * (D1 * k[0][i]
                + D3 * k[2][i]
                + D4 * k[3][i]
                + D5 * k[4][i]
                + D6 * k[5][i]
                + D7 * k[6][i]);
    }
    r
}

/// The continuous extension at `θ` in the step.
#[inline(always)]
fn dense_at<const N: usize>(r: &[[f64; N]; 5], th: f64) -> [f64; N] {
    let th1 = 1.0 - th;
    let mut v = [0.0; N];
    for i in 0..N {
        v[i] = r[0][i] + th * (r[1][i] + th1 * (r[2][i] + th * (r[3][i] + th1 * r[4][i])));
    }
    v
}
