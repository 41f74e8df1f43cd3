//! Simulating a run: the drum from rest at its static state, the tub
//! starting at `t0` (a break for the solver), output at any requested times
//! (for example the log's own timestamps), with the rates, accelerations and
//! each element's length, tension and inclination.

use serde::Serialize;

use super::dynamics::{Drum, Elements, State};
use super::excitation::Direction;
use super::params::Params;
use super::ModelError;
use crate::error::OdeError;
use crate::ode::{solve_at, SolverOptions, SolverStats};

/// Model output at each requested time.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Trajectory {
    /// The requested times, s.
    pub t: Vec<f64>,
    /// `(y, z, α, y', z', α')` at each time: m, m, rad, m/s, m/s, rad/s.
    #[serde(skip)]
    pub states: Vec<State>,
    /// `(y'', z'', α'')` at each time: m/s², m/s², rad/s².
    #[serde(skip)]
    pub accel: Vec<[f64; 3]>,
    /// Each element's length, rate, tension and inclination at each time.
    #[serde(skip)]
    pub elements: Vec<Elements>,
    /// The solve's counters.
    pub stats: SolverStatsOut,
}

/// Solver counters, serialisable.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct SolverStatsOut {
    /// Accepted steps.
    pub steps: usize,
    /// Rejected steps.
    pub rejected: usize,
    /// Evaluations of the right-hand side.
    pub evaluations: usize,
}

impl From<SolverStats> for SolverStatsOut {
    fn from(s: SolverStats) -> Self {
        Self {
            steps: s.steps,
            rejected: s.rejected,
            evaluations: s.evaluations,
        }
    }
}

impl Trajectory {
    /// State component `j` (0–5, in the order of `states`) at every time.
    pub fn column(&self, j: usize) -> Vec<f64> {
        self.states.iter().map(|s| s[j]).collect()
    }
    /// Horizontal displacement `y`, m.
    pub fn y(&self) -> Vec<f64> {
        self.column(0)
    }
    /// Vertical displacement `z`, m.
    pub fn z(&self) -> Vec<f64> {
        self.column(1)
    }
    /// Drum rotation `α`, rad, counterclockwise positive.
    pub fn alpha(&self) -> Vec<f64> {
        self.column(2)
    }
}

/// Simulate from rest at `times` (ascending; the run starts at `times[0]`
/// or at 0, whichever is earlier).
pub fn simulate(
    params: &Params,
    direction: Direction,
    times: &[f64],
    opts: &SolverOptions,
) -> Result<Trajectory, ModelError> {
    params.validate()?;
    let drum = Drum::new(*params, direction.sign());
    simulate_drum(&drum, [0.0; 6], times, opts)
}

/// Simulate a prepared drum from the state `x0` at `times`.
pub fn simulate_drum(
    drum: &Drum,
    x0: State,
    times: &[f64],
    opts: &SolverOptions,
) -> Result<Trajectory, ModelError> {
    let n = times.len();
    let mut tr = Trajectory {
        t: times.to_vec(),
        states: vec![[0.0; 6]; n],
        accel: vec![[0.0; 3]; n],
        elements: vec![Elements::default(); n],
        stats: SolverStatsOut::default(),
    };
    if n == 0 {
        return Ok(tr);
    }
    let stats = states_into(drum, x0, times, opts, &mut tr.states)?;
    tr.stats = stats.into();
    for i in 0..n {
        let mut dx = [0.0; 6];
        drum.rhs(times[i], &tr.states[i], &mut dx);
        tr.accel[i] = [dx[3], dx[4], dx[5]];
        tr.elements[i] = drum.suspension(&tr.states[i]).1;
        if tr.states[i].iter().any(|v| !v.is_finite()) {
            return Err(ModelError::Solver(OdeError::NotFinite { t: times[i] }));
        }
    }
    Ok(tr)
}

/// The states alone at `times` (ascending), into `states` (as long as
/// `times`), from `x0` at `times[0]` or 0, whichever is earlier: the solve
/// without the accelerations and element records of [`simulate_drum`].
pub fn states_into(
    drum: &Drum,
    x0: State,
    times: &[f64],
    opts: &SolverOptions,
    states: &mut [State],
) -> Result<SolverStats, ModelError> {
    let Some(&first) = times.first() else {
        return Ok(SolverStats::default());
    };
    let start = first.min(0.0);
    Ok(solve_at(
        drum,
        start,
        x0,
        times,
        &drum.breaks(),
        opts,
        |i, x| states[i] = *x,
    )?)
}

/// Uniform times `0, 1/fs, …` up to `duration`.
pub fn uniform_times(duration: f64, fs: f64) -> Result<Vec<f64>, ModelError> {
    if !(duration.is_finite() && duration > 0.0 && fs.is_finite() && fs > 0.0) {
        return Err(ModelError::Param(format!(
            "duration {duration} s at {fs} Hz: expected a positive duration and rate"
        )));
    }
    let n = (duration * fs).round() as usize + 1;
    Ok((0..n).map(|i| i as f64 / fs).collect())
}
