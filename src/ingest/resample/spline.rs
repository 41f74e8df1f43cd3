//! The natural cubic spline onto a uniform grid (docs/model.md §7.2,
//! irregular sampling): the grid at a period, a channel resampled through
//! its finite samples, and the spline's error on a tone at `f` sampled at a
//! log's own stamps, which grows as `(2π f h)⁴` with the step `h`; and the
//! spread of a channel, by which the share of it that the spline carries is
//! measured.

use crate::signal::spline::CubicSpline;

/// The uniform grid from `first` to `last` at period `b`.
pub(crate) fn grid(first: f64, last: f64, b: f64) -> Vec<f64> {
    let n = ((last - first) / b + 1e-9).floor() as usize + 1;
    (0..n).map(|j| first + b * j as f64).collect()
}

/// `values` sampled at `stamps` (increasing), resampled at `at` by the
/// natural cubic spline through the finite samples; `None` with fewer than
/// two.
pub(crate) fn spline_onto(stamps: &[f64], values: &[f64], at: &[f64]) -> Option<Vec<f64>> {
    let (x, y): (Vec<f64>, Vec<f64>) = stamps
        .iter()
        .zip(values)
        .filter(|(s, v)| v.is_finite() && s.is_finite())
        .map(|(s, v)| (*s, *v))
        .unzip();
    Some(CubicSpline::natural(&x, &y)?.eval(at))
}

/// The spline's resampling error for a tone at `f` Hz sampled at
/// `stamps` and resampled at `at`: the RMS error of the spline of
/// `sin(2π f t)` and of `cos(2π f t)` against the tones themselves,
/// relative to their RMS (exact for a log whose content is that tone).
pub(crate) fn tone_error(stamps: &[f64], at: &[f64], f: f64) -> Option<f64> {
    let w = 2.0 * std::f64::consts::PI * f;
    let mut sum = 0.0;
    for phase in [0.0, std::f64::consts::FRAC_PI_2] {
        let v: Vec<f64> = stamps.iter().map(|&t| (w * t + phase).sin()).collect();
        let got = spline_onto(stamps, &v, at)?;
        sum += got
            .iter()
            .zip(at)
            .map(|(g, &t)| (g - (w * t + phase).sin()).powi(2))
            .sum::<f64>();
    }
    // Each tone's RMS is 1/√2.
    Some((sum / (2 * at.len()) as f64).sqrt() * std::f64::consts::SQRT_2)
}

/// The standard deviation of the finite values of `v`.
pub(in crate::ingest) fn spread(v: &[f64]) -> f64 {
    let f: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    let m = f.iter().sum::<f64>() / f.len().max(1) as f64;
    (f.iter().map(|x| (x - m).powi(2)).sum::<f64>() / f.len().max(1) as f64).sqrt()
}
