//! Calibration (docs/model.md §10): the suspension parameters that explain
//! the logs. Each log is analysed once ([`analyze()`]): its drive,
//! windows, alignment and reconstruction are kept, and the model is seen
//! like the log again for each trial set of parameters
//! ([`super::analyze::Replay`]). The objective is the like-with-like
//! residual over the whole run (the spin start to the end margin): y and z,
//! and α where a gyro is logged, each divided by its noise (its RMS in the
//! rest window). Several logs are fitted jointly: the model's parameters and
//! the mount are shared, each run keeps its own drive, direction and speed,
//! and `t0` (the spin start) is fitted per run.
//!
//! The solver is Levenberg–Marquardt with bounds ([`super::fit`], the
//! `levenberg-marquardt` crate: MINPACK's `lmder`, on nalgebra, which the
//! crate already uses), the Jacobian by central differences in parallel.
//! The 95 % intervals come from the HAC sandwich covariance
//! ([`super::hac`]), which holds for the strongly correlated residuals of a
//! filtered, integrated signal.

use std::path::{Path, PathBuf};
use std::time::Instant;

use rayon::prelude::*;
use serde::Serialize;

use super::analyze::{analyze, Analysis, AnalyzeOptions};
use super::fit::{least_squares, Bounds, Fit, FitOptions};
use super::statistics::index_range;
use super::validate::scores;
use crate::error::{AnalysisError, Result, Shown};
use crate::model::params::KEYS;

/// What to fit, within which bounds, and on which runs to check it.
#[derive(Debug, Clone)]
pub struct CalibrateOptions {
    /// How each log is analysed, the initial parameters included.
    pub analyze: AnalyzeOptions,
    /// The parameters to fit: Table I keys, `t0` (each run's spin start),
    /// `lag` (each run's alignment), `sensor_y`, `sensor_z` (the mount
    /// point, m). Each run's phase, `lag` and `tau` are always fitted with
    /// them.
    pub fit: Vec<String>,
    /// Bounds given, `(name, lo, hi)`.
    pub bounds: Vec<(String, f64, f64)>,
    /// Held-out logs to score the initial and the calibrated model on.
    pub validate: Vec<PathBuf>,
    /// Initial points tried (the given one first, then each parameter
    /// scaled by 0.8, 1.25, 0.67, 1.5 in turn); the best fit is kept.
    pub starts: usize,
}

impl Default for CalibrateOptions {
    fn default() -> Self {
        Self {
            analyze: AnalyzeOptions::default(),
            fit: ["k", "c", "m_u"].map(String::from).to_vec(),
            bounds: Vec::new(),
            validate: Vec::new(),
            starts: 1,
        }
    }
}

/// Each run's nuisances, fitted with any set: the unbalance's phase, the
/// alignment shift and the drive's time constant. The analysis estimated
/// them with the initial model and the log's clock, whose errors they would
/// carry into the parameters (docs/model.md §10).
const NUISANCES: [&str; 3] = ["phase", "lag", "tau"];

/// The covariance's bandwidth, s: several times the residuals'
/// correlation time (the 1 Hz high-pass's, and the modes' ring-down in the
/// run-up).
const BANDWIDTH_S: f64 = 2.0;

/// Where a fitted value goes.
#[derive(Debug, Clone, PartialEq)]
enum Target {
    /// A Table I key, shared by the runs.
    Model(String),
    /// Run `i`'s spin start.
    SpinStart(usize),
    /// Run `i`'s unbalance phase: its angle at the start `p0` plus the
    /// turn the alignment shift adds at the plateau, `p0 + s·Ω·lag`. With
    /// `p0` and `lag` as they are, the steady window sees only their sum
    /// (correlation −0.997) and the fit stalls along it; in these
    /// coordinates the two are apart.
    UnbalanceAngle(usize),
    /// Run `i`'s alignment shift, s.
    Lag(usize),
    /// Run `i`'s drive time constant (Eq. 48), s.
    DriveTau(usize),
    /// The mount point's coordinate (0: y, 1: z), shared.
    Mount(usize),
}

/// One fitted parameter.
#[derive(Debug, Clone, Serialize)]
pub struct Parameter {
    /// `k`, `c`, `t0[run3]`, `sensor_y`, …
    pub name: String,
    /// The value the fit started from.
    pub initial: f64,
    /// The value found.
    pub value: f64,
    /// Its 95 % interval (HAC).
    pub ci95: [f64; 2],
    /// Its unit.
    pub unit: &'static str,
    /// Its bounds (`null` for none).
    pub bounds: [Option<f64>; 2],
    #[serde(skip)]
    target: Target,
    #[serde(skip)]
    limits: Bounds,
}

/// The parameters' correlation matrix.
#[derive(Debug, Clone, Serialize)]
pub struct Correlation {
    /// The parameters, in order.
    pub names: Vec<String>,
    /// `corr[i][j]`.
    pub matrix: Vec<Vec<f64>>,
}

/// A signal's residual before and after the fit, over the whole run.
#[derive(Debug, Clone, Serialize)]
pub struct Residual {
    /// The run.
    pub run: String,
    /// `y`, `z` or `alpha`.
    pub signal: &'static str,
    /// RMS of measured − simulated, with the initial and the fitted model.
    pub rms: [f64; 2],
    /// Sprague–Geers comprehensive error C, initial and fitted.
    pub sprague_geers_c: [f64; 2],
}

/// A held-out run's whole-run scores with the initial and the calibrated
/// model.
#[derive(Debug, Clone, Serialize)]
pub struct Held {
    /// The log.
    pub run: String,
    /// `y`, `z` or `alpha`.
    pub signal: &'static str,
    /// NRMSE, initial and calibrated.
    pub nrmse: [f64; 2],
    /// Sprague–Geers C, initial and calibrated.
    pub sprague_geers_c: [f64; 2],
}

/// The outcome of a calibration (`calibration.json`).
#[derive(Debug, Clone, Serialize)]
pub struct Calibration {
    /// The fitted parameters.
    pub parameters: Vec<Parameter>,
    /// Their correlation.
    pub correlation: Correlation,
    /// Each run's residuals before and after.
    pub residual: Vec<Residual>,
    /// Solver iterations (residual evaluations of the solver's own).
    pub iterations: usize,
    /// Simulations run, the Jacobians' included.
    pub evaluations: usize,
    /// Wall time, s.
    pub elapsed_s: f64,
    /// Whether the solver converged.
    pub converged: bool,
    /// The solver's reason for stopping.
    pub termination: String,
    /// The logs fitted.
    pub runs: Vec<String>,
    /// The held-out runs' scores.
    pub validation: Vec<Held>,
    /// Parameters not pinned down, fits on a bound, no convergence.
    pub warnings: Vec<String>,
    /// The model parameters with the fitted values, for `calibrated.toml`.
    #[serde(skip)]
    pub model: Vec<(String, f64)>,
}

/// The unit of a parameter.
fn unit(name: &str) -> &'static str {
    match name {
        "M" | "m_u" => "kg",
        "I" => "kg m^2",
        "k" => "N/m",
        "c" => "N s/m",
        "tau" | "t0" | "t_down" | "tau_down" => "s",
        "T_amp" | "T_bias" => "N m",
        "T_omega" => "rad/s",
        "N_rpm" => "rpm",
        "p0" | "phase" => "rad",
        "lag" => "s",
        _ => "m",
    }
}

/// Keys whose value must stay positive (a mass, a stiffness, a length, a
/// time constant) or non-negative (a damping, an unbalance, a speed).
fn physical_lower(name: &str) -> Option<f64> {
    match name {
        "M" | "I" | "a" | "k" | "V1" | "H1" | "V2" | "H2" | "tau" | "tau_down" | "abar"
        | "N_rpm" | "m_u" | "c" | "d1" | "d2" | "d3" | "d4" => Some(0.0),
        _ => None,
    }
}

fn bad(detail: String) -> crate::error::Error {
    AnalysisError::Options(detail).into()
}

/// Refuse a log given twice among the fitted ones (its residuals would
/// count twice, and the intervals shrink as if there were more data), or
/// one both fitted and held out (a held-out score on the fit's own data).
fn check_distinct(logs: &[PathBuf], held: &[PathBuf]) -> Result<()> {
    let key = super::manifest::log_key;
    for (i, p) in logs.iter().enumerate() {
        if let Some(q) = logs[..i].iter().find(|q| key(q) == key(p)) {
            return Err(bad(format!(
                "{} is {} again: each log is fitted once; give it once",
                p.display(),
                q.display()
            )));
        }
    }
    for h in held {
        if let Some(q) = logs.iter().find(|q| key(q) == key(h)) {
            return Err(bad(format!(
                "{} is held out for validation and also fitted (as {}): a held-out log \
                 must be one the fit has not seen",
                h.display(),
                q.display()
            )));
        }
    }
    Ok(())
}

/// The initial value of `target` over the runs.
fn initial(target: &Target, runs: &[Analysis]) -> f64 {
    match target {
        Target::Model(k) => runs[0].params.get(k).unwrap_or(f64::NAN),
        Target::SpinStart(i) => runs[*i].params.t0,
        Target::UnbalanceAngle(i) => {
            let a = &runs[*i];
            a.params.p0 + turn(&a.params, a, a.replay.lag)
        }
        Target::Lag(i) => runs[*i].replay.lag,
        Target::DriveTau(i) => runs[*i].params.tau,
        Target::Mount(j) => runs[0].replay.recon.sensor_position_m[*j],
    }
}

/// The bounds of `name`: the ones given (checked against the physics and
/// the initial value `x0`), else the physical ones.
fn limits(name: &str, key: &str, x0: f64, given: &[(String, f64, f64)]) -> Result<Bounds> {
    let floor = physical_lower(key);
    let Some(&(_, lo, hi)) = given.iter().find(|(n, _, _)| n == key || n == name) else {
        return Ok(floor.map_or(Bounds::FREE, |lo| Bounds {
            lo,
            hi: f64::INFINITY,
        }));
    };
    if lo.partial_cmp(&hi) != Some(std::cmp::Ordering::Less) {
        return Err(bad(format!(
            "bounds {key}={}:{}: expected LO < HI",
            Shown(lo),
            Shown(hi)
        )));
    }
    if let Some(f) = floor.filter(|f| lo < *f) {
        return Err(bad(format!("bounds {key}={}:{}: {key} cannot be below {} (it is a mass, a stiffness, a damping, a length or a time constant)", Shown(lo), Shown(hi), Shown(f))));
    }
    if !(lo..=hi).contains(&x0) {
        return Err(bad(format!(
            "bounds {key}={}:{} exclude the initial value {}; widen them or set {key} inside them",
            Shown(lo),
            Shown(hi),
            Shown(x0)
        )));
    }
    Ok(Bounds { lo, hi })
}

/// The fitted parameters from their names; an unknown name, or a bound
/// that is unphysical or excludes the initial value, is an error.
fn parameters(opts: &CalibrateOptions, runs: &[Analysis]) -> Result<Vec<Parameter>> {
    // `phase` is another name of `p0`.
    let fitted = opts
        .fit
        .iter()
        .map(|k| if k == "phase" { "p0" } else { k.as_str() });
    if let Some(k) = twice(fitted) {
        return Err(bad(format!(
            "'{k}' is named twice in the parameters to fit"
        )));
    }
    if let Some(k) = twice(opts.bounds.iter().map(|(n, _, _)| n.as_str())) {
        return Err(bad(format!("bounds for '{k}' are given twice")));
    }
    let mut out = Vec::new();
    let mut keys = opts.fit.clone();
    for n in NUISANCES {
        // A fitted spin start already moves the run in time.
        let given = |name: &str| keys.iter().any(|k| k == name);
        if !(given(n) || (n == "lag" && given("t0"))) {
            keys.push(n.into());
        }
    }
    for key in &keys {
        let per_run = |f: fn(usize) -> Target| {
            (0..runs.len())
                .map(|i| (format!("{key}[{}]", stem(&runs[i].input)), f(i)))
                .collect()
        };
        let targets: Vec<(String, Target)> = match key.as_str() {
            "t0" => per_run(Target::SpinStart),
            "phase" | "p0" => per_run(Target::UnbalanceAngle),
            "lag" => per_run(Target::Lag),
            "tau" => per_run(Target::DriveTau),
            "sensor_y" => vec![(key.clone(), Target::Mount(0))],
            "sensor_z" => vec![(key.clone(), Target::Mount(1))],
            k if KEYS.contains(&k) && k != "gravity" => vec![(key.clone(), Target::Model(key.clone()))],
            _ => {
                return Err(bad(format!(
                    "unknown parameter '{key}' to fit; expected Table I keys ({}), t0, sensor_y or sensor_z",
                    KEYS.iter().filter(|k| **k != "gravity").copied().collect::<Vec<_>>().join(", ")
                )))
            }
        };
        for (name, target) in targets {
            let x0 = initial(&target, runs);
            let limits = limits(&name, key, x0, &opts.bounds)?;
            out.push(Parameter {
                name,
                initial: x0,
                value: x0,
                ci95: [f64::NAN; 2],
                unit: unit(key),
                bounds: [limits.lo, limits.hi].map(|b| b.is_finite().then_some(b)),
                target,
                limits,
            });
        }
    }
    if let Some((n, _, _)) = opts
        .bounds
        .iter()
        .find(|(n, _, _)| !opts.fit.iter().any(|f| f == n))
    {
        return Err(bad(format!("bounds for '{n}', which is not fitted")));
    }
    Ok(out)
}

/// The first name that `names` holds twice.
fn twice<'a>(names: impl Iterator<Item = &'a str>) -> Option<&'a str> {
    let mut seen = std::collections::HashSet::new();
    names.into_iter().find(|n| !seen.insert(*n))
}

/// A run's name: its log's file stem.
pub fn stem(p: &Path) -> String {
    p.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// One run's part of the objective.
struct RunFit<'a> {
    a: &'a Analysis,
    /// The whole run, as indices.
    span: (usize, usize),
    /// The signals fitted (y, z, and α with a gyro).
    signals: Vec<usize>,
    /// Each signal's noise: its RMS in the rest window.
    sigma: [f64; 3],
}

impl<'a> RunFit<'a> {
    fn new(a: &'a Analysis) -> Self {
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
    let whole = super::statistics::rms_about_mean(&x[span.0..span.1]).max(f64::MIN_POSITIVE);
    let at_rest = if rest.1 >= rest.0 + 16 {
        super::statistics::rms_about_mean(&x[rest.0..rest.1])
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
fn apply(
    params: &[Parameter],
    x: &[f64],
    i: usize,
    a: &Analysis,
) -> (crate::model::Params, super::analyze::Replay) {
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

/// The unbalance's turn at the plateau speed over the shift `lag`, rad.
fn turn(p: &crate::model::Params, a: &Analysis, lag: f64) -> f64 {
    a.direction.value.sign() * p.N_rpm * std::f64::consts::PI / 30.0 * lag
}

/// Each run's model seen like its log with the values `x`.
fn seen_all(runs: &[RunFit], params: &[Parameter], x: &[f64]) -> Option<Vec<[Vec<f64>; 3]>> {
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
fn segments(runs: &[RunFit]) -> Vec<(usize, usize)> {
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
fn solve(runs: &[RunFit], params: &[Parameter], starts: usize) -> Option<(Fit, usize)> {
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

/// Set each parameter's value and 95 % interval from the fit and the HAC
/// covariance; the correlation matrix (NaN where it cannot be had).
fn intervals(
    params: &mut [Parameter],
    fit: &Fit,
    segments: &[(usize, usize)],
    bandwidth: usize,
) -> Correlation {
    let n = params.len();
    let cov = super::hac::covariance(&fit.jacobian, &fit.residuals, segments, bandwidth);
    let sd: Vec<f64> = (0..n)
        .map(|i| cov.as_ref().map_or(f64::NAN, |c| c[(i, i)].max(0.0).sqrt()))
        .collect();
    for (i, p) in params.iter_mut().enumerate() {
        p.value = fit.x[i];
        p.ci95 = [fit.x[i] - 1.96 * sd[i], fit.x[i] + 1.96 * sd[i]];
    }
    let matrix = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| {
                    cov.as_ref()
                        .map_or(f64::NAN, |c| c[(i, j)] / (sd[i] * sd[j]))
                })
                .collect()
        })
        .collect();
    Correlation {
        names: params.iter().map(|p| p.name.clone()).collect(),
        matrix,
    }
}

/// What limits the result: parameters not pinned down (an interval wider
/// than ±50 %, or a correlation beyond 0.95), values on a bound, and a fit
/// that did not converge.
fn warnings(params: &[Parameter], corr: &Correlation, fit: &Fit) -> Vec<String> {
    let mut w = Vec::new();
    let nuisance = |p: &Parameter| {
        matches!(
            p.target,
            Target::UnbalanceAngle(_) | Target::Lag(_) | Target::SpinStart(_) | Target::DriveTau(_)
        )
    };
    for (i, p) in params.iter().enumerate() {
        let half = 0.5 * (p.ci95[1] - p.ci95[0]);
        // A NaN half-width (no covariance) is not identifiable either.
        let pinned = half
            .partial_cmp(&(0.5 * p.value.abs()))
            .is_some_and(|o| o.is_le());
        if !nuisance(p) && !pinned {
            w.push(format!("{} is not identifiable from these runs: its 95 % interval ±{half:.3e} {} is wider than ±50 % of {:.4e}", p.name, p.unit, p.value));
        }
        for (q, r) in params.iter().zip(&corr.matrix[i]).skip(i + 1) {
            if r.abs() > 0.95 && !(nuisance(p) && nuisance(q)) {
                w.push(format!(
                    "{} and {} are not separately identifiable: their correlation is {r:+.3}",
                    p.name, q.name
                ));
            }
        }
        if p.limits.touches(p.value, 1e-6) {
            w.push(format!(
                "{} ended on a bound ({:.4e} {}): the fit may want it beyond",
                p.name, p.value, p.unit
            ));
        }
    }
    if !fit.converged {
        w.push(format!("the fit did not converge ({})", fit.termination));
    }
    w
}

/// RMS and Sprague–Geers C of each run's signals with the initial
/// simulation and with `fitted`.
fn residual_table(runs: &[RunFit], fitted: &[[Vec<f64>; 3]]) -> Vec<Residual> {
    let mut out = Vec::new();
    for (r, after) in runs.iter().zip(fitted) {
        for &j in &r.signals {
            let (lo, hi) = r.span;
            let m = &r.a.measured[j][lo..hi];
            let score = |c: &[f64]| {
                let rms = (m.iter().zip(c).map(|(a, b)| (a - b).powi(2)).sum::<f64>()
                    / m.len() as f64)
                    .sqrt();
                (rms, scores(m, c).sprague_geers.C)
            };
            let (b, a) = (score(&r.a.simulated[j][lo..hi]), score(&after[j][lo..hi]));
            out.push(Residual {
                run: stem(&r.a.input),
                signal: ["y", "z", "alpha"][j],
                rms: [b.0, a.0],
                sprague_geers_c: [b.1, a.1],
            });
        }
    }
    out
}

/// The analysis options with the calibrated values: the model's keys and
/// the mount (a run's own spin start is not carried over).
pub fn calibrated_options(opts: &AnalyzeOptions, cal: &Calibration) -> AnalyzeOptions {
    let mut o = opts.clone();
    for (k, v) in &cal.model {
        match k.as_str() {
            "sensor_y" => o.recon.sensor_position_m[0] = *v,
            "sensor_z" => o.recon.sensor_position_m[1] = *v,
            key => {
                o.params.set_value(key, *v);
            }
        }
    }
    if cal.model.iter().any(|(k, _)| k.starts_with("sensor_")) {
        o.sensor_position_given = true;
    }
    o
}

/// The held-out runs' whole-run NRMSE and Sprague–Geers C with the initial
/// and the calibrated model (each run's own notebook still gives its
/// unbalance, speed and spin start).
fn held_out(
    paths: &[PathBuf],
    initial: &AnalyzeOptions,
    calibrated: &AnalyzeOptions,
) -> Result<Vec<Held>> {
    let mut out = Vec::new();
    for p in paths {
        let (b, a) = (analyze(p, initial)?, analyze(p, calibrated)?);
        let signals = if a.replay.gyro { 3 } else { 2 };
        for j in 0..signals {
            let pick = |x: &Analysis| {
                let v = [x.validation.y, x.validation.z, x.validation.alpha][j];
                v.whole.map_or([f64::NAN; 2], |w| {
                    [w.signal.nrmse, w.signal.sprague_geers.C]
                })
            };
            let (sb, sa) = (pick(&b), pick(&a));
            out.push(Held {
                run: stem(p),
                signal: ["y", "z", "alpha"][j],
                nrmse: [sb[0], sa[0]],
                sprague_geers_c: [sb[1], sa[1]],
            });
        }
    }
    Ok(out)
}

/// Calibrate the model to `logs` jointly: the fitted parameters with their
/// intervals and the runs' residuals, and each log's analysis with the
/// initial parameters.
pub fn calibrate(
    logs: &[PathBuf],
    opts: &CalibrateOptions,
) -> Result<(Calibration, Vec<Analysis>)> {
    let clock = Instant::now();
    if logs.is_empty() {
        return Err(bad("no log to calibrate on".into()));
    }
    check_distinct(logs, &opts.validate)?;
    let before: Vec<Analysis> = logs
        .par_iter()
        .map(|p| analyze(p, &opts.analyze))
        .collect::<Result<_>>()?;
    let mut params = parameters(opts, &before)?;
    let runs: Vec<RunFit> = before.iter().map(RunFit::new).collect();
    let (fit, evaluations) = solve(&runs, &params, opts.starts).ok_or_else(|| {
        bad("the model cannot be simulated at the initial parameters (are they physical?)".into())
    })?;
    // A bandwidth of BANDWIDTH_S at the slowest log's rate.
    let fs = before
        .iter()
        .map(|a| a.replay.fs)
        .fold(f64::INFINITY, f64::min);
    let bandwidth = ((BANDWIDTH_S * fs).round() as usize).max(1);
    let correlation = intervals(&mut params, &fit, &segments(&runs), bandwidth);
    let warnings = warnings(&params, &correlation, &fit);
    let fitted = seen_all(&runs, &params, &fit.x).unwrap_or_default();
    let residual = residual_table(&runs, &fitted);
    let model = params
        .iter()
        .filter_map(|p| match &p.target {
            Target::Model(_) | Target::Mount(_) => Some((p.name.clone(), p.value)),
            Target::SpinStart(_)
            | Target::UnbalanceAngle(_)
            | Target::Lag(_)
            | Target::DriveTau(_) => None,
        })
        .collect();
    let mut cal = Calibration {
        parameters: params,
        correlation,
        residual,
        iterations: fit.iterations,
        evaluations,
        elapsed_s: 0.0,
        converged: fit.converged,
        termination: fit.termination.clone(),
        runs: logs.iter().map(|p| p.display().to_string()).collect(),
        validation: Vec::new(),
        warnings,
        model,
    };
    let calibrated = calibrated_options(&opts.analyze, &cal);
    cal.validation = held_out(&opts.validate, &opts.analyze, &calibrated)?;
    cal.elapsed_s = clock.elapsed().as_secs_f64();
    Ok((cal, before))
}

/// Each log analysed with the calibrated values (a fitted unbalance over
/// the notebook's, since it was fitted to these very runs).
pub fn after(logs: &[PathBuf], opts: &AnalyzeOptions, cal: &Calibration) -> Result<Vec<Analysis>> {
    let mut o = calibrated_options(opts, cal);
    if let Some((_, v)) = cal.model.iter().find(|(k, _)| k == "m_u") {
        o.overrides.unbalance_kg = Some(super::source::Sourced::new(
            *v,
            super::source::Source::Fitted("calibrate"),
        ));
    }
    logs.par_iter().map(|p| analyze(p, &o)).collect()
}

/// `calibrated.toml`: a config whose `[model]` holds the fitted values
/// (and `[sensor] position_m` where the mount was fitted), for `analyze
/// --config` and `batch --config`.
pub fn calibrated_toml(cal: &Calibration, base: &crate::model::Params) -> String {
    use std::fmt::Write;
    let mut s = String::from(
        "# drumval config written by drumval calibrate: the fitted values over the initial ones.\n",
    );
    let _ = writeln!(s, "# runs: {}", cal.runs.join(", "));
    s.push_str("\n[model]\n");
    for (k, v) in cal.model.iter().filter(|(k, _)| !k.starts_with("sensor_")) {
        let _ = writeln!(
            s,
            "{k} = {v:?}   # was {:?}",
            base.get(k).unwrap_or(f64::NAN)
        );
    }
    let mount: Vec<f64> = ["sensor_y", "sensor_z"]
        .iter()
        .filter_map(|n| cal.model.iter().find(|(k, _)| k == n).map(|(_, v)| *v))
        .collect();
    if mount.len() == 2 {
        let _ = write!(
            s,
            "\n[sensor]\nposition_m = [{:?}, {:?}]\n",
            mount[0], mount[1]
        );
    }
    s
}
