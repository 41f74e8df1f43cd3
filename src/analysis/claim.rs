//! The paper's claim (Discussion 2; Conclusion 3) that the sign of the
//! alpha bias follows the tub direction, tested over a batch's runs with
//! the strength of the evidence (docs/model.md §8).
//!
//! The test: a 2×2 table of tub direction (ccw, cw) against the sign of the
//! measured bias, over the reliable runs, and Fisher's exact test
//! (two-sided) of independence. The flip is supported when p < 0.05 and the
//! two directions' mean biases have opposite signs; not supported when
//! p ≥ 0.05; undecided (`None`) when either direction has fewer than two
//! runs. The model is checked the same way on the simulated biases, and
//! again with the bias torque off (`B = 0`), which asks whether the
//! suspension's nonlinearity alone flips the sign (docs/model.md §5: it
//! does, by about 2.5e-4 rad on Table I).

use serde::Serialize;

use super::batch::RunRow;
use super::source::Source;
use super::statistics::{fisher_exact, t975};
use crate::model::Direction;

/// The biases of one direction's runs.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Group {
    /// Runs.
    pub n: usize,
    /// Their mean bias, rad.
    pub bias_mean_rad: Option<f64>,
    /// Its 95 % interval (Student's t), rad.
    pub bias_ci95_rad: Option<[f64; 2]>,
    /// Runs with a positive bias.
    pub positive: usize,
    /// Runs with a negative bias.
    pub negative: usize,
}

/// One value for each tub direction.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct ByDirection<T> {
    /// Counterclockwise runs.
    pub ccw: T,
    /// Clockwise runs.
    pub cw: T,
}

/// How often the given direction agrees with the orbit's sense.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct LabelAgreement {
    /// Runs whose direction was given, not estimated.
    pub labelled: usize,
    /// Of those, the runs whose orbit turns the same way.
    pub agree: usize,
    /// And the others.
    pub disagree: usize,
}

/// `claim.json`: the evidence that the alpha bias follows the tub direction.
#[derive(Debug, Clone, Serialize)]
pub struct Claim {
    /// Runs in the batch.
    pub runs: usize,
    /// Runs analysed.
    pub runs_ok: usize,
    /// Runs in the test: analysed, reliable, with a measured bias.
    pub runs_in_test: usize,
    /// The measured biases of the ccw runs.
    pub ccw: Group,
    /// The measured biases of the cw runs.
    pub cw: Group,
    /// `Some(true)` supported, `Some(false)` not, `None` too little evidence.
    pub sign_flip_supported: Option<bool>,
    /// Fisher's exact test's p-value.
    pub p_value: Option<f64>,
    /// How the test decides.
    pub method: &'static str,
    /// Whether the simulated biases flip too.
    pub model_reproduces: Option<bool>,
    /// Whether they flip with the bias torque off.
    pub model_reproduces_without_bias_torque: Option<bool>,
    /// The simulated biases by direction.
    pub simulated: ByDirection<Group>,
    /// The simulated biases with `B = 0`, by direction.
    pub simulated_without_bias_torque: ByDirection<Group>,
    /// The given directions against the orbits.
    pub direction_label_agreement: LabelAgreement,
    /// What limits the evidence.
    pub notes: Vec<String>,
}

/// A run's bias of one kind (measured, simulated, simulated with `B = 0`).
type BiasOf = dyn Fn(&RunRow) -> Option<f64>;

fn biases(rows: &[&RunRow], d: Direction, get: &BiasOf) -> Vec<f64> {
    rows.iter()
        .filter(|r| r.direction == Some(d))
        .filter_map(|r| get(r))
        .collect()
}

fn group(rows: &[&RunRow], d: Direction, get: &BiasOf) -> Group {
    let v = biases(rows, d, get);
    let n = v.len();
    let mean = v.iter().sum::<f64>() / n as f64;
    let ci = (n >= 2).then(|| {
        let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
        let h = t975(n - 1) * sd / (n as f64).sqrt();
        [mean - h, mean + h]
    });
    Group {
        n,
        bias_mean_rad: (n > 0).then_some(mean),
        bias_ci95_rad: ci,
        positive: v.iter().filter(|x| **x > 0.0).count(),
        negative: v.iter().filter(|x| **x < 0.0).count(),
    }
}

fn by_direction(rows: &[&RunRow], get: &BiasOf) -> ByDirection<Group> {
    ByDirection {
        ccw: group(rows, Direction::Ccw, get),
        cw: group(rows, Direction::Cw, get),
    }
}

/// Whether a set of biases flips sign with direction, and the p-value;
/// `None` with fewer than two runs a direction.
fn flips(rows: &[&RunRow], get: &BiasOf) -> (Option<bool>, Option<f64>) {
    let ccw = biases(rows, Direction::Ccw, get);
    let cw = biases(rows, Direction::Cw, get);
    if ccw.len() < 2 || cw.len() < 2 {
        return (None, None);
    }
    let a = ccw.iter().filter(|x| **x > 0.0).count();
    let c = cw.iter().filter(|x| **x > 0.0).count();
    let p = fisher_exact(a, ccw.len() - a, c, cw.len() - c);
    let mc = ccw.iter().sum::<f64>() / ccw.len() as f64;
    let mw = cw.iter().sum::<f64>() / cw.len() as f64;
    (Some(p < 0.05 && mc.signum() != mw.signum()), Some(p))
}

/// The notes that say what limits the evidence.
fn notes(
    rows: &[RunRow],
    ok: &[&RunRow],
    reliable: &[&RunRow],
    supported: Option<bool>,
) -> Vec<String> {
    let mut notes = Vec::new();
    let excluded = ok.len() - reliable.len();
    if excluded > 0 {
        notes.push(format!("{excluded} run(s) left out of the test: clipped (unreliable) or without a measured bias"));
    }
    let failed = rows.len() - ok.len();
    if failed > 0 {
        notes.push(format!("{failed} run(s) failed and are not counted"));
    }
    if supported.is_none() {
        let n = |d| reliable.iter().filter(|r| r.direction == Some(d)).count();
        notes.push(format!(
            "too little evidence to test the claim: {} ccw and {} cw reliable run(s); at least two of each are needed",
            n(Direction::Ccw),
            n(Direction::Cw)
        ));
    }
    if ok.iter().any(|r| estimated(r)) {
        notes.push("some directions were estimated from the orbit, not given: their agreement is not evidence".into());
    }
    notes.push("the measured bias depends on the assumed torque only through the comparison; a torque fitted to the log makes the simulated bias no independent test".into());
    notes
}

fn estimated(r: &RunRow) -> bool {
    matches!(r.direction_source, Some(Source::Estimated(_)))
}

/// The claim tested over a batch's rows.
pub fn claim(rows: &[RunRow]) -> Claim {
    let ok: Vec<&RunRow> = rows.iter().filter(|r| r.is_ok()).collect();
    let reliable: Vec<&RunRow> = ok
        .iter()
        .copied()
        .filter(|r| r.reliable && r.alpha_bias_measured_rad.is_some())
        .collect();
    let meas: &BiasOf = &|r| r.alpha_bias_measured_rad;
    let sim: &BiasOf = &|r| r.alpha_bias_simulated_rad;
    let sim0: &BiasOf = &|r| r.alpha_bias_simulated_no_bias_torque_rad;
    let (supported, p) = flips(&reliable, meas);
    let labelled: Vec<&&RunRow> = ok.iter().filter(|r| !estimated(r)).collect();
    let agree = labelled
        .iter()
        .filter(|r| r.direction == r.orbit_direction)
        .count();
    let measured = by_direction(&reliable, meas);
    Claim {
        runs: rows.len(),
        runs_ok: ok.len(),
        runs_in_test: reliable.len(),
        ccw: measured.ccw,
        cw: measured.cw,
        sign_flip_supported: supported,
        p_value: p,
        method: "Fisher's exact test (two-sided) of tub direction against the sign of the measured alpha bias, reliable runs only; supported when p < 0.05 and the mean biases of the two directions have opposite signs",
        model_reproduces: flips(&reliable, sim).0,
        model_reproduces_without_bias_torque: flips(&reliable, sim0).0,
        simulated: by_direction(&reliable, sim),
        simulated_without_bias_torque: by_direction(&reliable, sim0),
        direction_label_agreement: LabelAgreement {
            labelled: labelled.len(),
            agree,
            disagree: labelled.len() - agree,
        },
        notes: notes(rows, &ok, &reliable, supported),
    }
}

/// The verdict in words.
pub fn verdict(c: &Claim) -> String {
    match (c.sign_flip_supported, c.p_value) {
        (Some(true), Some(p)) => format!(
            "Supported: the alpha bias has opposite signs for the two tub directions (ccw mean {:.3e} rad, cw mean {:.3e} rad; Fisher's exact test p = {p:.3e}). The model {} the flip{}.",
            c.ccw.bias_mean_rad.unwrap_or(f64::NAN),
            c.cw.bias_mean_rad.unwrap_or(f64::NAN),
            if c.model_reproduces == Some(true) { "reproduces" } else { "does not reproduce" },
            if c.model_reproduces_without_bias_torque == Some(true) { ", even without the bias torque (the suspension's nonlinearity alone)" } else { "" }
        ),
        (Some(false), Some(p)) => format!("Not supported by these runs: the sign of the bias does not separate the directions (Fisher's exact test p = {p:.3e})."),
        _ => "Undecided: too little evidence (at least two reliable runs of each direction are needed).".to_string(),
    }
}
