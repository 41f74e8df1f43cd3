//! The parameters a calibration fits (docs/model.md §10): the Table I keys
//! shared by the runs, the mount point, and each run's nuisances (spin
//! start, unbalance angle, alignment shift, drive time constant), each with
//! its initial value, unit and bounds (the ones given, checked against the
//! physics and the initial value).

use std::path::Path;

use serde::Serialize;

use crate::analysis::analyze::Analysis;
use crate::analysis::fit::Bounds;
use crate::error::{AnalysisError, Result, Shown};
use crate::model::params::KEYS;

/// Each run's nuisances, fitted with any set: the unbalance's phase, the
/// alignment shift and the drive's time constant. The analysis estimated
/// them with the initial model and the log's clock, whose errors they would
/// carry into the parameters (docs/model.md §10).
pub(super) const NUISANCES: [&str; 3] = ["phase", "lag", "tau"];

/// Where a fitted value goes.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Target {
    /// A Table I key, shared by the runs.
    Model(String),
    /// Run `i`'s spin start.
    SpinStart(usize),
    /// Run `i`'s unbalance phase: its angle at the start `p0` plus the
    /// turn the alignment shift adds at the plateau, `p0 + s·Ω·lag`. With
    /// `p0` and `lag` as they are, the steady window sees only their sum
    /// (the two correlate almost perfectly) and the fit stalls along it; in these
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
    pub(super) target: Target,
    #[serde(skip)]
    pub(super) limits: Bounds,
}

/// The unit of a parameter.
pub(super) fn unit(name: &str) -> &'static str {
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

pub(super) fn bad(detail: String) -> crate::error::Error {
    AnalysisError::Options(detail).into()
}

/// The initial value of `target` over the runs.
pub(super) fn initial(target: &Target, runs: &[Analysis]) -> f64 {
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

/// The fitted parameters from their names (`fit`) and the `bounds` given;
/// an unknown name, or a bound that is unphysical or excludes the initial
/// value, is an error.
pub(super) fn parameters(
    fit: &[String],
    bounds: &[(String, f64, f64)],
    runs: &[Analysis],
) -> Result<Vec<Parameter>> {
    // `phase` is another name of `p0`.
    let fitted = fit
        .iter()
        .map(|k| if k == "phase" { "p0" } else { k.as_str() });
    if let Some(k) = twice(fitted) {
        return Err(bad(format!(
            "'{k}' is named twice in the parameters to fit"
        )));
    }
    if let Some(k) = twice(bounds.iter().map(|(n, _, _)| n.as_str())) {
        return Err(bad(format!("bounds for '{k}' are given twice")));
    }
    let mut out = Vec::new();
    let mut keys = fit.to_vec();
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
            let limits = limits(&name, key, x0, bounds)?;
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
    if let Some((n, _, _)) = bounds.iter().find(|(n, _, _)| !fit.iter().any(|f| f == n)) {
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

/// The unbalance's turn at the plateau speed over the shift `lag`, rad.
pub(super) fn turn(p: &crate::model::Params, a: &Analysis, lag: f64) -> f64 {
    a.direction.value.sign() * p.N_rpm * std::f64::consts::PI / 30.0 * lag
}
