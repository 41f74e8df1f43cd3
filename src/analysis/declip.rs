//! De-clipping (docs/model.md §7.6): the MPU6050's default range is ±2 g,
//! and a drum at spin reaches ±6 g, so a log's accelerometer often sits on
//! its rail for most of each revolution. Each clipped span is rebuilt from
//! the unclipped samples around it by a local least-squares fit of an
//! offset, a slow trend and the 1×–3× harmonics of the tone, with the
//! tone's local frequency from its zero crossings. The fit is constrained
//! to lie beyond the rail where the sensor clipped: a clipped sample that
//! the fit leaves inside the rail joins the fit at the rail, and the fit is
//! made again (an active set, a few rounds).

use crate::processing::ProcessingLog;

/// The fraction of the rail a sample must reach to count as clipped.
const AT_RAIL: f64 = 0.999;

/// Rounds of the constraint's active set.
const ROUNDS: usize = 6;

/// What de-clipping did to one signal.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Declipped {
    /// Samples rebuilt.
    pub samples: usize,
    /// Spans rebuilt.
    pub spans: usize,
    /// Spans left as they were (too few samples around them).
    pub left: usize,
}

/// What a sample tells the fit.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Sample {
    /// A reading inside the rails: an observation.
    Free(f64),
    /// A reading on the rail `r` (or beyond it): the truth lies beyond `r`.
    Rail(f64),
    /// A value the log did not hold (a dropped row filled at ingest).
    Unknown,
}

/// Each sample of `x` as the fit sees it, with the rails at `±rail` and the
/// index ranges `unknown` filled at ingest.
fn classify(x: &[f64], rail: f64, unknown: &[(usize, usize)]) -> Vec<Sample> {
    let mut out: Vec<Sample> = x
        .iter()
        .map(|&v| {
            if v >= AT_RAIL * rail {
                Sample::Rail(rail)
            } else if v <= -AT_RAIL * rail {
                Sample::Rail(-rail)
            } else {
                Sample::Free(v)
            }
        })
        .collect();
    for &(a, b) in unknown {
        out[a.min(x.len())..b.min(x.len())].fill(Sample::Unknown);
    }
    out
}

/// The tone's frequency in `x[lo..hi]` (cycles per sample) from the spacing
/// of its upward crossings of the level midway between its extremes (a
/// clipped tone's median sits on a rail); `None` with fewer than two.
fn crossing_frequency(x: &[f64], lo: usize, hi: usize) -> Option<f64> {
    let (a, b) = x[lo..hi]
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let mid = 0.5 * (a + b);
    let ups: Vec<f64> = (lo + 1..hi)
        .filter(|&i| x[i - 1] < mid && x[i] >= mid)
        .map(|i| (i - 1) as f64 + (mid - x[i - 1]) / (x[i] - x[i - 1]))
        .collect();
    (ups.len() >= 2).then(|| (ups.len() - 1) as f64 / (ups[ups.len() - 1] - ups[0]))
}

/// The least-squares fit of an offset, a trend and `harmonics` (cycles per
/// sample, about sample `c`) to `(index, value)` observations.
fn fit(obs: &[(usize, f64)], harmonics: &[f64], c: f64) -> Option<Vec<f64>> {
    let p = 2 + 2 * harmonics.len();
    if obs.len() < 2 * p {
        return None;
    }
    let mut ata = nalgebra::DMatrix::<f64>::zeros(p, p);
    let mut atb = nalgebra::DVector::<f64>::zeros(p);
    let mut r = vec![0.0; p];
    for &(i, v) in obs {
        row(i as f64 - c, harmonics, &mut r);
        for a in 0..p {
            atb[a] += r[a] * v;
            for b in 0..p {
                ata[(a, b)] += r[a] * r[b];
            }
        }
    }
    Some(ata.cholesky()?.solve(&atb).iter().copied().collect())
}

fn row(k: f64, harmonics: &[f64], out: &mut [f64]) {
    out[0] = 1.0;
    out[1] = k;
    for (j, &f) in harmonics.iter().enumerate() {
        let (s, c) = (2.0 * std::f64::consts::PI * f * k).sin_cos();
        out[2 + 2 * j] = c;
        out[3 + 2 * j] = s;
    }
}

fn value(coef: &[f64], k: f64, harmonics: &[f64]) -> f64 {
    let mut r = vec![0.0; coef.len()];
    row(k, harmonics, &mut r);
    r.iter().zip(coef).map(|(a, b)| a * b).sum()
}

/// The residual sum of squares of a fit at the observations.
fn rss(coef: &[f64], obs: &[(usize, f64)], harmonics: &[f64], c: f64) -> f64 {
    obs.iter()
        .map(|&(i, v)| (value(coef, i as f64 - c, harmonics) - v).powi(2))
        .sum()
}

/// The tone's frequency near `f` that a single harmonic with an offset and a
/// trend fits best at the unclipped samples: grids of ±2 %, ±0.2 % and
/// ±0.02 % about the best so far.
fn refine(free: &[(usize, f64)], f: f64, c: f64) -> f64 {
    let mut g = f;
    for step in [2e-3, 2e-4, 2e-5] {
        g = (-10..=10)
            .map(|k| g * (1.0 + step * k as f64))
            .filter_map(|h| fit(free, &[h], c).map(|coef| (h, rss(&coef, free, &[h], c))))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map_or(g, |(h, _)| h);
    }
    g
}

/// The harmonics the window's unclipped samples support: the 1×, and the
/// 2× and 3× only where each quarters the residual of the fit before it
/// (near its zero crossings a clipped tone says little of its harmonics,
/// and a fit that chases them overshoots the rail).
fn harmonics(free: &[(usize, f64)], f: f64, c: f64) -> Vec<f64> {
    let mut h = vec![f];
    let mut best = fit(free, &h, c).map_or(f64::INFINITY, |coef| rss(&coef, free, &h, c));
    for k in [2.0, 3.0] {
        if k * f >= 0.45 {
            break;
        }
        let mut more = h.clone();
        more.push(k * f);
        let Some(coef) = fit(free, &more, c) else {
            break;
        };
        let r = rss(&coef, free, &more, c);
        if r > 0.25 * best {
            break;
        }
        (h, best) = (more, r);
    }
    h
}

/// Rebuild the span `[start, end)` from the window `[lo, hi)` around it;
/// `None` when the fit cannot be made.
fn rebuild(
    samples: &[Sample],
    (lo, hi): (usize, usize),
    (start, end): (usize, usize),
    f: f64,
) -> Option<Vec<f64>> {
    let c = 0.5 * (start + end) as f64;
    let pick = |rail: bool| -> Vec<(usize, f64)> {
        (lo..hi)
            .filter_map(|i| match samples[i] {
                Sample::Free(v) if !rail => Some((i, v)),
                Sample::Rail(r) if rail => Some((i, r)),
                _ => None,
            })
            .collect()
    };
    let (free, clipped) = (pick(false), pick(true));
    let harmonics = harmonics(&free, refine(&free, f, c), c);
    let mut active: Vec<(usize, f64)> = Vec::new();
    let mut coef = fit(&free, &harmonics, c)?;
    for _ in 0..ROUNDS {
        let inside: Vec<(usize, f64)> = clipped
            .iter()
            .copied()
            .filter(|&(i, r)| {
                let v = value(&coef, i as f64 - c, &harmonics);
                (r > 0.0 && v < r) || (r < 0.0 && v > r)
            })
            .filter(|p| !active.contains(p))
            .collect();
        if inside.is_empty() {
            break;
        }
        active.extend(inside);
        let obs: Vec<(usize, f64)> = free.iter().chain(&active).copied().collect();
        coef = fit(&obs, &harmonics, c)?;
    }
    Some(
        (start..end)
            .map(|i| {
                let v = value(&coef, i as f64 - c, &harmonics);
                match samples[i] {
                    Sample::Rail(r) if r > 0.0 => v.max(r),
                    Sample::Rail(r) => v.min(r),
                    Sample::Free(x) => x,
                    Sample::Unknown => v,
                }
            })
            .collect(),
    )
}

/// The window around a span for its fit: two periods of `f` each side,
/// widened by a period until it holds 24 unclipped samples (three for each
/// of the fit's eight unknowns), at most twelve periods or 400 samples.
fn window(samples: &[Sample], (start, end): (usize, usize), f: f64) -> (usize, usize) {
    let period = (1.0 / f).ceil() as usize;
    let mut side = 2 * period;
    loop {
        let (lo, hi) = (start.saturating_sub(side), (end + side).min(samples.len()));
        let free = samples[lo..hi]
            .iter()
            .filter(|s| matches!(s, Sample::Free(_)))
            .count();
        if free >= 24 || side >= (12 * period).min(400) {
            return (lo, hi);
        }
        side += period;
    }
}

/// The spans `[start, end)` of samples not observed (on a rail, or filled)
/// that hold at least one on a rail.
fn spans(samples: &[Sample]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < samples.len() {
        if matches!(samples[i], Sample::Free(_)) {
            i += 1;
            continue;
        }
        let s = i;
        while i < samples.len() && !matches!(samples[i], Sample::Free(_)) {
            i += 1;
        }
        if samples[s..i].iter().any(|v| matches!(v, Sample::Rail(_))) {
            out.push((s, i));
        }
    }
    out
}

/// Rebuild every span of `x` that sits on the full scale `rail` (±, in
/// `x`'s unit), in place. The index ranges `unknown` (`[start, end)`) hold
/// values filled at ingest, not read: the fit neither uses nor trusts them,
/// and rebuilds those that touch a clipped span.
pub fn declip(x: &mut [f64], rail: f64, unknown: &[(usize, usize)]) -> Declipped {
    let samples = classify(x, rail.abs(), unknown);
    let original = x.to_vec();
    let mut out = Declipped::default();
    for (start, end) in spans(&samples) {
        // The tone's frequency over about 0.5 s around the span.
        let wide = (start.saturating_sub(50), (end + 50).min(x.len()));
        let rebuilt = crossing_frequency(&original, wide.0, wide.1).and_then(|f| {
            let window = window(&samples, (start, end), f);
            rebuild(&samples, window, (start, end), f)
        });
        match rebuilt {
            Some(v) => {
                x[start..end].copy_from_slice(&v);
                out.samples += end - start;
                out.spans += 1;
            }
            None => out.left += 1,
        }
    }
    out
}

/// The indices of the samples of `x` on the full scale `rail` (±).
pub fn clipped_samples(x: &[f64], rail: f64) -> Vec<usize> {
    let r = AT_RAIL * rail.abs();
    (0..x.len()).filter(|&i| x[i].abs() >= r).collect()
}

/// Log what de-clipping did to a signal named `name`.
pub fn record(name: &str, d: Declipped, log: &mut ProcessingLog) {
    if d.samples == 0 && d.left == 0 {
        return;
    }
    log.repair(
        "analyze",
        format!(
            "de-clipped '{name}': {} sample(s) in {} span(s) rebuilt by a local least-squares fit of an offset, a trend and the 1x-3x harmonics of the tone (its frequency from its zero crossings), held beyond the rail{}",
            d.samples,
            d.spans,
            if d.left > 0 {
                format!("; {} span(s) left on the rail (too few samples around them)", d.left)
            } else {
                String::new()
            }
        ),
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 6 g tone with a 1 g offset and a 2× of 0.3 g, clipped at ±2 g
    /// (three quarters of each period on a rail), comes back to 2.5 % of
    /// its amplitude.
    #[test]
    fn rebuilds_a_tone_clipped_at_a_third_of_its_amplitude() {
        let fs = 200.0;
        let truth: Vec<f64> = (0..4000)
            .map(|i| {
                let t = i as f64 / fs;
                1.0 + 6.0 * (2.0 * std::f64::consts::PI * 17.55 * t).sin()
                    + 0.3 * (2.0 * std::f64::consts::PI * 35.1 * t + 0.4).sin()
            })
            .collect();
        let mut x: Vec<f64> = truth.iter().map(|v| v.clamp(-2.0, 2.0)).collect();
        let clipped = x.iter().filter(|v| v.abs() >= 2.0).count();
        assert!(clipped > 2000, "{clipped}");
        let d = declip(&mut x, 2.0, &[]);
        assert_eq!(d.left, 0);
        let err = truth[200..3800]
            .iter()
            .zip(&x[200..3800])
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            / 3600.0;
        assert!(err.sqrt() < 0.15, "RMS error {} of a 6 g tone", err.sqrt());
    }
}
