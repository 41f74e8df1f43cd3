//! The calibration's objective: each run's model seen like its log again
//! ([`Replay`]) with trial values, its residuals over the whole run divided
//! by each signal's noise (its RMS at rest), and the bounded
//! Levenberg–Marquardt fit of them ([`crate::analysis::fit`]) from one or
//! several starts.

use rayon::prelude::*;

use super::parameters::{turn, Parameter, Target};
use crate::analysis::analyze::{Analysis, Replay};
use crate::analysis::fit::{least_squares, Bounds, Fit, FitOptions};
use crate::analysis::statistics::index_range;

/// One run's part of the objective.
pub(super) struct RunFit<'a> {
    pub(super) a: &'a Analysis,
    /// The whole run, as indices.
    pub(super) span: (usize, usize),
    /// The signals fitted (y, z, and α with a gyro).
    pub(super) signals: Vec<usize>,
    /// Each signal's noise: its RMS in the rest window.
    pub(super) sigma: [f64; 3],
}

impl<'a> RunFit<'a> {
    pub(super) fn new(a: &'a Analysis) -> Self {
        let span = index_range(&a.t, a.windows.whole[0], a.windows.whole[1]);
        let rest = index_range(&a.t, a.rest.0, a.rest.1);
        let signals = if a.replay.gyro {
            vec![0, 1, 2]
        } else {
            vec![0, 1]
        };
        let sigma = [0, 1, 2].map(|s| noise(&a.measured[s], rest, span));
        RunFit {
            a,
            span,
            signals,
            sigma,
        }
    }
}

/// A signal's noise: its RMS about the mean at rest, else (with under 16
/// rest samples, or none) a hundredth of its RMS over the run.
fn noise(x: &[f64], rest: (usize, usize), span: (usize, usize)) -> f64 {
    let whole =
        crate::analysis::statistics::rms_about_mean(&x[span.0..span.1]).max(f64::MIN_POSITIVE);
    let at_rest = if rest.1 >= rest.0 + 16 {
        crate::analysis::statistics::rms_about_mean(&x[rest.0..rest.1])
    } else {
        0.0
    };
    if at_rest.is_finite() && at_rest > 1e-9 * whole {
        at_rest
    } else {
        1e-2 * whole
    }
}

/// Run `i`'s parameters and replay with the values `x` in place.
pub(super) fn apply(
    params: &[Parameter],
    x: &[f64],
    i: usize,
    a: &Analysis,
) -> (crate::model::Params, Replay) {
    let (mut p, mut replay) = (a.params, a.replay.clone());
    let mut phase = None;
    for (q, v) in params.iter().zip(x) {
        match &q.target {
            Target::Model(k) => {
                p.set_value(k, *v);
            }
            Target::SpinStart(j) if *j == i => p.t0 = *v,
            Target::UnbalanceAngle(j) if *j == i => phase = Some(*v),
            Target::Lag(j) if *j == i => replay.lag = *v,
            Target::DriveTau(j) if *j == i => p.tau = *v,
            Target::SpinStart(_)
            | Target::UnbalanceAngle(_)
            | Target::Lag(_)
            | Target::DriveTau(_) => {}
            Target::Mount(j) => replay.recon.sensor_position_m[*j] = *v,
        }
    }
    if let Some(ph) = phase {
        p.p0 = ph - turn(&p, a, replay.lag);
    }
    (p, replay)
}

/// Each run's model seen like its log with the values `x`.
pub(super) fn seen_all(
    runs: &[RunFit],
    params: &[Parameter],
    x: &[f64],
) -> Option<Vec<[Vec<f64>; 3]>> {
    runs.par_iter()
        .enumerate()
        .map(|(i, r)| {
            let (p, replay) = apply(params, x, i, r.a);
            p.validate().ok()?;
            replay
                .seen(&p, r.a.direction.value, &r.a.t, (r.a.rest, r.a.steady))
                .ok()
        })
        .collect()
}

/// The weighted residuals of every run and signal over the whole run.
fn residuals(runs: &[RunFit], params: &[Parameter], x: &[f64]) -> Option<Vec<f64>> {
    let seen = seen_all(runs, params, x)?;
    let mut out = Vec::new();
    for (r, s) in runs.iter().zip(&seen) {
        for &j in &r.signals {
            let (m, c) = (&r.a.measured[j], &s[j]);
            out.extend((r.span.0..r.span.1).map(|i| (m[i] - c[i]) / r.sigma[j]));
        }
    }
    Some(out)
}

/// The index ranges of the residual vector, one a run and signal.
pub(super) fn segments(runs: &[RunFit]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut at = 0;
    for r in runs {
        for _ in &r.signals {
            let n = r.span.1 - r.span.0;
            out.push((at, at + n));
            at += n;
        }
    }
    out
}

/// Start `s`: the initial point, then one parameter at a time scaled by
/// 0.8, 1.25, 0.67 and 1.5, held within its bounds.
fn start_point(params: &[Parameter], s: usize) -> Vec<f64> {
    const FACTORS: [f64; 4] = [0.8, 1.25, 0.67, 1.5];
    let mut x: Vec<f64> = params.iter().map(|p| p.initial).collect();
    if s > 0 && !params.is_empty() {
        let (j, f) = (
            (s - 1) % params.len(),
            FACTORS[((s - 1) / params.len()) % FACTORS.len()],
        );
        let b = params[j].limits;
        x[j] = (x[j] * f).clamp(b.lo, b.hi);
    }
    x
}

/// The best of `starts` fits, and the simulations all of them took.
pub(super) fn solve(runs: &[RunFit], params: &[Parameter], starts: usize) -> Option<(Fit, usize)> {
    let f = |x: &[f64]| residuals(runs, params, x);
    let bounds: Vec<Bounds> = params.iter().map(|p| p.limits).collect();
    let scale: Vec<f64> = params.iter().map(|p| p.initial.abs().max(1e-3)).collect();
    let opts = FitOptions::default();
    let mut best: Option<Fit> = None;
    let mut evaluations = 0;
    for s in 0..starts.max(1) {
        let Some(fit) = least_squares(&f, &start_point(params, s), &bounds, &scale, &opts) else {
            continue;
        };
        evaluations += fit.evaluations;
        if best.as_ref().is_none_or(|b| fit.cost() < b.cost()) {
            best = Some(fit);
        }
    }
    best.map(|b| (b, evaluations * runs.len()))
}
