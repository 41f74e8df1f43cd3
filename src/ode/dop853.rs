//! DOP853: the explicit Runge–Kutta method of order 8 with 5th- and
//! 3rd-order error estimates and a 7th-order dense output (Hairer, Nørsett
//! & Wanner, *Solving ODEs I*, II.10; code dop853.f), as SciPy's
//! `solve_ivp(method='DOP853')` runs it: the same tableau, the same error
//! norm `|h|·‖e5‖² / √((‖e5‖² + 0.01‖e3‖²)·n)`, the same step control
//! (safety 0.9, factors 0.2..10, exponent −1/8).
//!
//! Twelve stages a step, plus three more only for a step that holds an
//! output time. At tight tolerances (rtol 1e-9) it takes about a fifth of
//! the steps of Dormand–Prince 5(4) (`dp54.rs`); both are checked
//! against the same references. Fixed-size
//! arrays only: the stepping loop allocates nothing.

use super::step::{clip_step, first_step, serve_outputs, Run};
use super::system::{OdeSystem, SolverStats};
use crate::error::OdeError;

#[rustfmt::skip]
mod coefficients {
    // Generated from SciPy 1.17.1 scipy/integrate/_ivp/dop853_coefficients.py
    // (Hairer's dop853.f), printed with round-trip precision.
    pub(super) const N_STAGES: usize = 12;
    pub(super) const N_EXT: usize = 16;
    pub(super) const C: [f64; 16] = [0.0, 0.05260015195876773, 0.0789002279381516, 0.1183503419072274, 0.2816496580927726, 0.3333333333333333, 0.25, 0.3076923076923077, 0.6512820512820513, 0.6, 0.8571428571428571, 1.0, 1.0, 0.1, 0.2, 0.7777777777777778];
    pub(super) const A: [[f64; 16]; 16] = [
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.05260015195876773, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.0197250569845379, 0.0591751709536137, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.02958758547680685, 0.0, 0.08876275643042054, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.2413651341592667, 0.0, -0.8845494793282861, 0.924834003261792, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.037037037037037035, 0.0, 0.0, 0.17082860872947386, 0.12546768756682242, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.037109375, 0.0, 0.0, 0.17025221101954405, 0.06021653898045596, -0.017578125, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.03709200011850479, 0.0, 0.0, 0.17038392571223998, 0.10726203044637328, -0.015319437748624402, 0.008273789163814023, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.6241109587160757, 0.0, 0.0, -3.3608926294469414, -0.868219346841726, 27.59209969944671, 20.154067550477894, -43.48988418106996, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.47766253643826434, 0.0, 0.0, -2.4881146199716677, -0.590290826836843, 21.230051448181193, 15.279233632882423, -33.28821096898486, -0.020331201708508627, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [-0.9371424300859873, 0.0, 0.0, 5.186372428844064, 1.0914373489967295, -8.149787010746927, -18.52006565999696, 22.739487099350505, 2.4936055526796523, -3.0467644718982196, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [2.273310147516538, 0.0, 0.0, -10.53449546673725, -2.0008720582248625, -17.9589318631188, 27.94888452941996, -2.8589982771350235, -8.87285693353063, 12.360567175794303, 0.6433927460157636, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.054293734116568765, 0.0, 0.0, 0.0, 0.0, 4.450312892752409, 1.8915178993145003, -5.801203960010585, 0.3111643669578199, -0.1521609496625161, 0.20136540080403034, 0.04471061572777259, 0.0, 0.0, 0.0, 0.0],
        [0.056167502283047954, 0.0, 0.0, 0.0, 0.0, 0.0, 0.25350021021662483, -0.2462390374708025, -0.12419142326381637, 0.15329179827876568, 0.00820105229563469, 0.007567897660545699, -0.008298, 0.0, 0.0, 0.0],
        [0.03183464816350214, 0.0, 0.0, 0.0, 0.0, 0.028300909672366776, 0.053541988307438566, -0.05492374857139099, 0.0, 0.0, -0.00010834732869724932, 0.0003825710908356584, -0.00034046500868740456, 0.1413124436746325, 0.0, 0.0],
        [-0.42889630158379194, 0.0, 0.0, 0.0, 0.0, -4.697621415361164, 7.683421196062599, 4.06898981839711, 0.3567271874552811, 0.0, 0.0, 0.0, -0.0013990241651590145, 2.9475147891527724, -9.15095847217987, 0.0],
    ];
    pub(super) const B: [f64; 12] = [0.054293734116568765, 0.0, 0.0, 0.0, 0.0, 4.450312892752409, 1.8915178993145003, -5.801203960010585, 0.3111643669578199, -0.1521609496625161, 0.20136540080403034, 0.04471061572777259];
    pub(super) const E3: [f64; 13] = [-0.18980075407240762, 0.0, 0.0, 0.0, 0.0, 4.450312892752409, 1.8915178993145003, -5.801203960010585, -0.4226823213237919, -0.1521609496625161, 0.20136540080403034, 0.02265179219836082, 0.0];
    pub(super) const E5: [f64; 13] = [0.01312004499419488, 0.0, 0.0, 0.0, 0.0, -1.2251564463762044, -0.4957589496572502, 1.6643771824549864, -0.35032884874997366, 0.3341791187130175, 0.08192320648511571, -0.022355307863886294, 0.0];
    pub(super) const D: [[f64; 16]; 4] = [
        [-8.428938276109013, 0.0, 0.0, 0.0, 0.0, 0.5667149535193777, -3.0689499459498917, 2.38466765651207, 2.117034582445028, -0.871391583777973, 2.2404374302607883, 0.6315787787694688, -0.08899033645133331, 18.148505520854727, -9.194632392478356, -4.436036387594894],
        [10.427508642579134, 0.0, 0.0, 0.0, 0.0, 242.28349177525817, 165.20045171727028, -374.5467547226902, -22.113666853125306, 7.733432668472264, -30.674084731089398, -9.332130526430229, 15.697238121770845, -31.139403219565178, -9.35292435884448, 35.81684148639408],
        [19.985053242002433, 0.0, 0.0, 0.0, 0.0, -387.0373087493518, -189.17813819516758, 527.8081592054236, -11.57390253995963, 6.8812326946963, -1.0006050966910838, 0.7777137798053443, -2.778205752353508, -60.19669523126412, 84.32040550667716, 11.99229113618279],
        [-25.69393346270375, 0.0, 0.0, 0.0, 0.0, -154.18974869023643, -231.5293791760455, 357.6391179106141, 93.40532418362432, -37.45832313645163, 104.0996495089623, 29.8402934266605, -43.53345659001114, 96.32455395918828, -39.17726167561544, -149.72683625798564],
    ];
}
use coefficients::{A, B, C, D, E3, E5, N_EXT, N_STAGES};

/// `B` as a row of the extended tableau.
const B_EXT: [f64; N_EXT] = {
    let mut b = [0.0; N_EXT];
    let mut j = 0;
    while j < N_STAGES {
        b[j] = B[j];
        j += 1;
    }
    b
};

const SAFETY: f64 = 0.9;
const MIN_FACTOR: f64 = 0.2;
const MAX_FACTOR: f64 = 10.0;
/// `err^(−1/8)`, the step factor's power (−1/(estimator order + 1)), as
/// three square roots: a tenth of `powf`'s time, on the path from one
/// step to the next.
#[inline(always)]
fn step_power(err: f64) -> f64 {
    1.0 / err.sqrt().sqrt().sqrt()
}

/// `y + h·Σ_j a[j]·k[j]` over the first `S` stages. `S` is a constant and
/// `a` a row of the constant tableau, so once inlined the sum is unrolled
/// and its zero terms are gone.
#[inline(always)]
fn stage_state<const N: usize, const S: usize>(
    y: &[f64; N],
    h: f64,
    a: &[f64; N_EXT],
    k: &[[f64; N]; N_EXT],
) -> [f64; N] {
    // The stages before the last first, so that the newest stage (the one
    // the others wait for) is one multiply and one add from the result.
    let mut acc = [0.0; N];
    for j in 0..S - 1 {
        let c = a[j];
        if c != 0.0 {
            for i in 0..N {
                acc[i] += c * k[j][i];
            }
        }
    }
    let hl = h * a[S - 1];
    let mut out = [0.0; N];
    for i in 0..N {
        out[i] = (y[i] + h * acc[i]) + hl * k[S - 1][i];
    }
    out
}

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
    let mut k = [[0.0; N]; N_EXT];
    let (mut h, h_max) = first_step(sys, t, &y, t_end, h_prev, 8, run, &mut k[0]);
    let (times, opts) = (run.times, run.opts);
    let (next, stats) = (&mut run.next, &mut run.stats);
    let mut rejected_before = false;
    loop {
        let (tn, last) = clip_step(stats, opts, t, &mut h, t_end)?;
        let yn = stages(sys, t, h, tn, &y, &mut k);
        stats.evaluations += N_STAGES;
        let err = error_norm(h, &y, &yn, &k, opts.atol, opts.rtol);
        if !err.is_finite() {
            stats.rejected += 1;
            h *= MIN_FACTOR;
            rejected_before = true;
            continue;
        }
        if err >= 1.0 {
            stats.rejected += 1;
            h *= MIN_FACTOR.max(SAFETY * step_power(err));
            rejected_before = true;
            continue;
        }
        stats.steps += 1;
        let factor = accepted_factor(err, rejected_before);
        rejected_before = false;
        if *next < times.len() && times[*next] <= tn {
            dense(sys, t, &y, h, &mut k, stats);
            let f = interpolant(&y, &yn, h, &k);
            serve_outputs(times, next, t, h, tn, &yn, |x| evaluate(&f, &y, x), out);
        }
        k[0] = k[N_STAGES];
        y = yn;
        t = tn;
        if last {
            return Ok((y, h));
        }
        h = (h * factor).min(h_max);
    }
}

/// The eleven stages after `k[0]` of a step of `h` from `(t, y)` to `tn`,
/// and the FSAL stage at the new solution, into `k[1..=N_STAGES]`; returns
/// the 8th-order solution at `tn`.
#[inline(always)]
fn stages<const N: usize, S: OdeSystem<N>>(
    sys: &S,
    t: f64,
    h: f64,
    tn: f64,
    y: &[f64; N],
    k: &mut [[f64; N]; N_EXT],
) -> [f64; N] {
    let mut dt = [0.0; N_STAGES + 1];
    for s in 1..N_STAGES {
        dt[s] = C[s] * h;
    }
    dt[N_STAGES] = tn - t;
    let mut drive = [S::Drive::default(); N_STAGES + 1];
    sys.drive(t, &dt[1..], &mut drive[1..]);
    macro_rules! stages {
        ($($s:literal)*) => {$(
            let ys = stage_state::<N, $s>(y, h, &A[$s], k);
            sys.rhs_driven(t + dt[$s], &ys, &drive[$s], &mut k[$s]);
        )*};
    }
    stages!(1 2 3 4 5 6 7 8 9 10 11);
    let yn = stage_state::<N, N_STAGES>(y, h, &B_EXT, k);
    sys.rhs_driven(tn, &yn, &drive[N_STAGES], &mut k[N_STAGES]);
    yn
}

/// The error norm of SciPy's DOP853, from the stages of a step of `h`
/// from `y` to `yn`.
#[inline(always)]
fn error_norm<const N: usize>(
    h: f64,
    y: &[f64; N],
    yn: &[f64; N],
    k: &[[f64; N]; N_EXT],
    atol: f64,
    rtol: f64,
) -> f64 {
    let (mut e5, mut e3) = ([0.0; N], [0.0; N]);
    for j in 0..=N_STAGES {
        for i in 0..N {
            e5[i] += E5[j] * k[j][i];
            e3[i] += E3[j] * k[j][i];
        }
    }
    let (mut e5n, mut e3n) = (0.0, 0.0);
    for i in 0..N {
        let sc = atol + rtol * y[i].abs().max(yn[i].abs());
        e5n += (e5[i] / sc) * (e5[i] / sc);
        e3n += (e3[i] / sc) * (e3[i] / sc);
    }
    if e5n == 0.0 && e3n == 0.0 {
        0.0
    } else {
        h.abs() * e5n / ((e5n + 0.01 * e3n) * N as f64).sqrt()
    }
}

/// The factor on the next step after one accepted with error `err < 1`:
/// at most [`MAX_FACTOR`], and no growth right after a rejection.
#[inline(always)]
fn accepted_factor(err: f64, rejected_before: bool) -> f64 {
    let factor = if err == 0.0 {
        MAX_FACTOR
    } else {
        MAX_FACTOR.min(SAFETY * step_power(err))
    };
    if rejected_before {
        factor.min(1.0)
    } else {
        factor
    }
}

/// The three extra stages of the dense output.
#[inline(always)]
fn dense<const N: usize, S: OdeSystem<N>>(
    sys: &S,
    t: f64,
    y: &[f64; N],
    h: f64,
    k: &mut [[f64; N]; N_EXT],
    stats: &mut SolverStats,
) {
    let dt = [
        C[N_STAGES + 1] * h,
        C[N_STAGES + 2] * h,
        C[N_STAGES + 3] * h,
    ];
    let mut drive = [S::Drive::default(); 3];
    sys.drive(t, &dt, &mut drive);
    let ys = stage_state::<N, 13>(y, h, &A[13], k);
    sys.rhs_driven(t + dt[0], &ys, &drive[0], &mut k[13]);
    let ys = stage_state::<N, 14>(y, h, &A[14], k);
    sys.rhs_driven(t + dt[1], &ys, &drive[1], &mut k[14]);
    let ys = stage_state::<N, 15>(y, h, &A[15], k);
    sys.rhs_driven(t + dt[2], &ys, &drive[2], &mut k[15]);
    stats.evaluations += N_EXT - N_STAGES - 1;
}

/// The seven coefficient vectors `F` of the 7th-order interpolant.
#[inline(always)]
fn interpolant<const N: usize>(
    y: &[f64; N],
    yn: &[f64; N],
    h: f64,
    k: &[[f64; N]; N_EXT],
) -> [[f64; N]; 7] {
    let mut f = [[0.0; N]; 7];
    for i in 0..N {
        let dy = yn[i] - y[i];
        f[0][i] = dy;
        f[1][i] = h * k[0][i] - dy;
        f[2][i] = 2.0 * dy - h * (k[N_STAGES][i] + k[0][i]);
    }
    for (r, d) in D.iter().enumerate() {
        let mut acc = [0.0; N];
        for j in 0..N_EXT {
            if d[j] != 0.0 {
                for i in 0..N {
                    acc[i] += d[j] * k[j][i];
                }
            }
        }
        for i in 0..N {
            f[3 + r][i] = h * acc[i];
        }
    }
    f
}

/// The interpolant at `x = (t − t_old)/h`: nested in `x` and `1 − x`
/// alternately, from the last coefficient (as SciPy's `Dop853DenseOutput`).
#[inline(always)]
fn evaluate<const N: usize>(f: &[[f64; N]; 7], y: &[f64; N], x: f64) -> [f64; N] {
    let mut v = [0.0; N];
    for (r, fr) in f.iter().rev().enumerate() {
        let w = if r % 2 == 0 { x } else { 1.0 - x };
        for i in 0..N {
            v[i] = (v[i] + fr[i]) * w;
        }
    }
    for i in 0..N {
        v[i] += y[i];
    }
    v
}
