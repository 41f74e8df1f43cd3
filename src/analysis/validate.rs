//! Validation scores of a simulated signal `c` against a measured `m` on
//! the same times (docs/model.md §9):
//!
//! - NRMSE `= RMS(m − c)/RMS(m)` and Pearson's correlation;
//! - Sprague & Geers (Schwer 2007, "Validation metrics for response
//!   histories"): with `I_mm = Σm²`, `I_cc = Σc²`, `I_mc = Σmc`, the
//!   magnitude error `M = √(I_cc/I_mm) − 1`, the phase error
//!   `P = arccos(I_mc/√(I_mm·I_cc))/π` and `C = √(M² + P²)`;
//! - Russell (1997, "Error measures for comparing transient data"): with
//!   `m_r = (I_cc − I_mm)/√(I_mm·I_cc)`, `RM = sign(m_r)·log10(1 + |m_r|)`,
//!   `RP = arccos(I_mc/√(I_mm·I_cc))/π`, `RC = √(π/4·(RM² + RP²))`;
//! - Theil's inequality coefficient (Theil 1966, *Applied Economic
//!   Forecasting*) `U = RMS(c − m)/(RMS(c) + RMS(m))` with the mean-square
//!   error's bias, variance and covariance proportions
//!   `U^M = (c̄ − m̄)²/MSE`, `U^S = (σ_c − σ_m)²/MSE`,
//!   `U^C = 2(1 − ρ)σ_cσ_m/MSE` (σ with `1/n`), which sum to 1.
//!
//! Sums run over the samples of the window; both signals are taken as they
//! are (a high-passed displacement has no mean to remove).

use serde::Serialize;

/// Sprague & Geers' magnitude, phase and comprehensive errors.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[allow(non_snake_case)]
pub struct SpragueGeers {
    /// Magnitude error `√(I_cc/I_mm) − 1`.
    pub M: f64,
    /// Phase error `arccos(I_mc/√(I_mm·I_cc))/π`, 0 to 1.
    pub P: f64,
    /// Comprehensive error `√(M² + P²)`.
    pub C: f64,
}

/// Russell's magnitude, phase and comprehensive errors.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[allow(non_snake_case)]
pub struct Russell {
    /// Magnitude error `sign(m_r)·log10(1 + |m_r|)`.
    pub RM: f64,
    /// Phase error, as Sprague & Geers' `P`.
    pub RP: f64,
    /// Comprehensive error `√(π/4·(RM² + RP²))`.
    pub RC: f64,
}

/// Theil's inequality coefficient and the proportions of the mean-square
/// error.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[allow(non_snake_case)]
pub struct Theil {
    /// `RMS(c − m)/(RMS(c) + RMS(m))`: 0 a perfect fit, 1 the worst.
    pub U: f64,
    /// Bias proportion.
    pub UM: f64,
    /// Variance proportion.
    pub US: f64,
    /// Covariance proportion.
    pub UC: f64,
}

/// Every score of one signal in one window.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Scores {
    /// `RMS(m − c)/RMS(m)`.
    pub nrmse: f64,
    /// Pearson's correlation.
    pub correlation: f64,
    /// Sprague & Geers.
    pub sprague_geers: SpragueGeers,
    /// Russell.
    pub russell: Russell,
    /// Theil.
    pub theil: Theil,
}

/// The sums the scores are made of.
struct Sums {
    n: f64,
    mm: f64,
    cc: f64,
    mc: f64,
    dd: f64,
    m: f64,
    c: f64,
}

fn sums(m: &[f64], c: &[f64]) -> Sums {
    let mut s = Sums {
        n: m.len().min(c.len()) as f64,
        mm: 0.0,
        cc: 0.0,
        mc: 0.0,
        dd: 0.0,
        m: 0.0,
        c: 0.0,
    };
    for (a, b) in m.iter().zip(c) {
        s.mm += a * a;
        s.cc += b * b;
        s.mc += a * b;
        s.dd += (a - b) * (a - b);
        s.m += a;
        s.c += b;
    }
    s
}

/// `arccos` of the normalised cross product, divided by π; the argument is
/// clamped to [−1, 1] against rounding.
fn phase_error(s: &Sums) -> f64 {
    (s.mc / (s.mm * s.cc).sqrt()).clamp(-1.0, 1.0).acos() / std::f64::consts::PI
}

fn sprague_geers(s: &Sums) -> SpragueGeers {
    let m = (s.cc / s.mm).sqrt() - 1.0;
    let p = phase_error(s);
    SpragueGeers {
        M: m,
        P: p,
        C: m.hypot(p),
    }
}

fn russell(s: &Sums) -> Russell {
    let mr = (s.cc - s.mm) / (s.mm * s.cc).sqrt();
    let rm = mr.signum() * (1.0 + mr.abs()).log10();
    let rp = phase_error(s);
    Russell {
        RM: rm,
        RP: rp,
        RC: (std::f64::consts::FRAC_PI_4 * (rm * rm + rp * rp)).sqrt(),
    }
}

fn theil(s: &Sums) -> Theil {
    let n = s.n;
    let mse = s.dd / n;
    let (mean_m, mean_c) = (s.m / n, s.c / n);
    let var_m = (s.mm / n - mean_m * mean_m).max(0.0);
    let var_c = (s.cc / n - mean_c * mean_c).max(0.0);
    let cov = s.mc / n - mean_m * mean_c;
    let (sd_m, sd_c) = (var_m.sqrt(), var_c.sqrt());
    let rho = cov / (sd_m * sd_c);
    Theil {
        U: mse.sqrt() / ((s.cc / n).sqrt() + (s.mm / n).sqrt()),
        UM: (mean_c - mean_m).powi(2) / mse,
        US: (sd_c - sd_m).powi(2) / mse,
        UC: 2.0 * (1.0 - rho) * sd_c * sd_m / mse,
    }
}

/// Every score of `simulated` against `measured` (the same length).
pub fn scores(measured: &[f64], simulated: &[f64]) -> Scores {
    let s = sums(measured, simulated);
    let n = s.n;
    let (mean_m, mean_c) = (s.m / n, s.c / n);
    let cov = s.mc / n - mean_m * mean_c;
    let var_m = s.mm / n - mean_m * mean_m;
    let var_c = s.cc / n - mean_c * mean_c;
    Scores {
        nrmse: (s.dd / s.mm).sqrt(),
        correlation: cov / (var_m * var_c).sqrt(),
        sprague_geers: sprague_geers(&s),
        russell: russell(&s),
        theil: theil(&s),
    }
}

/// The windows a run is scored in: `whole` (the spin start to the end
/// margin), `runup` (the spin start to the steady window) and `steady`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Windows {
    /// The spin start to the end margin, s.
    pub whole: [f64; 2],
    /// The spin start to the steady window, s.
    pub runup: [f64; 2],
    /// The steady window, s.
    pub steady: [f64; 2],
}

/// The scores of a signal in a window, and of its rest (the signal with
/// its 1× order taken out: the suspension's own motion).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WindowScores {
    /// The signal as it is.
    #[serde(flatten)]
    pub signal: Scores,
    /// Its rest.
    pub rest: Scores,
}

/// One signal's scores in each window; `None` for a window under 1 s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SignalValidation {
    /// The whole run.
    pub whole: Option<WindowScores>,
    /// The run-up.
    pub runup: Option<WindowScores>,
    /// The steady window.
    pub steady: Option<WindowScores>,
}

/// The scores of one signal and its rest in each window.
pub fn validate_signal(
    t: &[f64],
    measured: (&[f64], &[f64]),
    simulated: (&[f64], &[f64]),
    fs: f64,
    w: &Windows,
) -> SignalValidation {
    let score = |[a, b]: [f64; 2]| {
        let (lo, hi) = super::statistics::index_range(t, a, b);
        ((hi - lo) as f64 >= fs).then(|| WindowScores {
            signal: scores(&measured.0[lo..hi], &simulated.0[lo..hi]),
            rest: scores(&measured.1[lo..hi], &simulated.1[lo..hi]),
        })
    };
    SignalValidation {
        whole: score(w.whole),
        runup: score(w.runup),
        steady: score(w.steady),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tone(n: usize, amp: f64, phase: f64) -> Vec<f64> {
        (0..n)
            .map(|i| amp * (2.0 * std::f64::consts::PI * 10.0 * i as f64 / n as f64 + phase).sin())
            .collect()
    }

    /// The analytic values: a copy scores zero; a copy at 1.2 times the
    /// amplitude has M = 0.2, P = 0, Theil U = 0.2/2.2, all of it
    /// variance; a quarter-period shift has P = 1/2 and correlation 0.
    #[test]
    fn scores_of_scaled_and_shifted_copies() {
        let m = tone(1000, 1.0, 0.0);
        let same = scores(&m, &m);
        assert!(same.nrmse.abs() < 1e-15 && same.sprague_geers.C.abs() < 1e-7);
        let big = scores(&m, &tone(1000, 1.2, 0.0));
        assert!((big.sprague_geers.M - 0.2).abs() < 1e-12);
        assert!(big.sprague_geers.P.abs() < 1e-6);
        assert!((big.nrmse - 0.2).abs() < 1e-12);
        assert!((big.theil.U - 0.2 / 2.2).abs() < 1e-12);
        assert!((big.theil.US - 1.0).abs() < 1e-9, "{:?}", big.theil);
        let mr: f64 = (1.44 - 1.0) / 1.2;
        assert!((big.russell.RM - (1.0 + mr).log10()).abs() < 1e-12);
        let quarter = scores(&m, &tone(1000, 1.0, std::f64::consts::FRAC_PI_2));
        assert!((quarter.sprague_geers.P - 0.5).abs() < 1e-9);
        assert!(quarter.correlation.abs() < 1e-9);
        assert!((quarter.theil.UC - 1.0).abs() < 1e-9);
    }

    /// A constant offset is all bias: U^M = 1.
    #[test]
    fn an_offset_is_bias() {
        let m = tone(1000, 1.0, 0.0);
        let c: Vec<f64> = m.iter().map(|v| v + 0.3).collect();
        let s = scores(&m, &c);
        assert!((s.theil.UM - 1.0).abs() < 1e-9, "{:?}", s.theil);
        let sum = s.theil.UM + s.theil.US + s.theil.UC;
        assert!((sum - 1.0).abs() < 1e-12);
    }
}
