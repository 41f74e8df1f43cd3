//! The vocabulary every ODE method and the driver share: the system
//! trait ([`OdeSystem`], or [`Rhs`] for a system without a forcing), the
//! method choice ([`Method`]), the tolerances and limits
//! ([`SolverOptions`], floored at [`MIN_RTOL`]) and the counters of a solve
//! ([`SolverStats`]).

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
