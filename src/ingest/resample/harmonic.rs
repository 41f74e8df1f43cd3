//! Resampling through the tone (docs/model.md §7.2). A drum's
//! acceleration is mostly its tone: the 1×–3× harmonics of the tub speed.
//! At 4–5 samples a revolution (17.5 Hz logged at 77 Hz), a cubic spline
//! through irregular samples misses that tone by several per cent, and its
//! error has a mean that reads as a tilt. Here each channel is split into
//! the local tone model of [`super::retime`] (an offset, a trend, the
//! harmonics of the tone's local frequency and a slow change of the 1×),
//! fitted block by block at the samples' own times by least squares, and a
//! residual. The model is evaluated on the grid exactly; only the residual
//! goes through the natural cubic spline. Where no tone is found the
//! channel is the spline alone.

use super::retime::{basis, crossing_frequency};
use super::spline::{spline_onto, spread};
use crate::ingest::steps::median_positive_step;
use nalgebra::{DMatrix, DVector};

/// The highest harmonic fitted, in cycles per median sample period. Fitted
/// at irregular times, a harmonic up to just below the mean rate's Nyquist
/// frequency is told from its alias (the 2× of 17.5 Hz at 77 Hz is 0.46).
const MAX_CYCLES: f64 = 0.49;

/// The tone's local frequency against time, from one lead channel.
#[derive(Debug, Clone, Default)]
pub(crate) struct ToneTrack {
    /// Start time of each block, s, increasing.
    starts: Vec<f64>,
    /// The tone's frequency from that start, Hz (`NaN` where none).
    freqs: Vec<f64>,
}

impl ToneTrack {
    /// The track of the lead channel `x` sampled at `t` (s, increasing),
    /// block by block of eight samples over a window of 88.
    pub(crate) fn from_lead(t: &[f64], x: &[f64]) -> ToneTrack {
        let b = median_positive_step(t);
        let mut track = ToneTrack::default();
        for i0 in (0..t.len()).step_by(8) {
            let (lo, hi) = (i0.saturating_sub(40), (i0 + 48).min(t.len()));
            let f = crossing_frequency(&t[lo..hi], &x[lo..hi]).filter(|f| *f > 0.0 && f * b < 0.45);
            track.starts.push(t[i0]);
            track.freqs.push(f.unwrap_or(f64::NAN));
        }
        track
    }

    /// The tone's frequency at `tau` (s); `None` where none was found.
    pub(crate) fn at(&self, tau: f64) -> Option<f64> {
        let i = self.starts.partition_point(|s| *s <= tau).saturating_sub(1);
        self.freqs.get(i).copied().filter(|f| f.is_finite())
    }
}

/// One block's fitted tone: its centre, frequency, harmonics and
/// coefficients.
struct Block {
    centre: f64,
    f: f64,
    harmonics: usize,
    coef: DVector<f64>,
}

impl Block {
    fn eval(&self, tau: f64, row: &mut [f64], drow: &mut [f64]) -> f64 {
        basis(tau - self.centre, self.f, self.harmonics, row, drow);
        row.iter().zip(self.coef.iter()).map(|(a, c)| a * c).sum()
    }
}

/// The least-squares tone of `x[lo..hi]` at times `t`, centred at `centre`.
fn fit(
    t: &[f64],
    x: &[f64],
    (lo, hi): (usize, usize),
    centre: f64,
    f: f64,
    harmonics: usize,
) -> Option<Block> {
    let p = 4 + 2 * harmonics;
    let n = hi - lo;
    if n < 2 * p {
        return None;
    }
    let mut a = DMatrix::<f64>::zeros(n, p);
    let (mut row, mut drow) = (vec![0.0; p], vec![0.0; p]);
    for i in 0..n {
        basis(t[lo + i] - centre, f, harmonics, &mut row, &mut drow);
        for j in 0..p {
            a[(i, j)] = row[j];
        }
    }
    let chol = (a.transpose() * &a).cholesky()?;
    let coef = chol.solve(&(a.transpose() * DVector::from_column_slice(&x[lo..hi])));
    Some(Block {
        centre,
        f,
        harmonics,
        coef,
    })
}

/// The channel `x` sampled at `t` (s, increasing, every value finite)
/// resampled at `at` (increasing) through the tone of `track`, and the
/// RMS of the residual that the spline carries relative to the RMS of
/// `x` about its mean; `None` with fewer than two samples.
pub(crate) fn onto(track: &ToneTrack, t: &[f64], x: &[f64], at: &[f64]) -> Option<(Vec<f64>, f64)> {
    if t.len() < 2 || x.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let b = median_positive_step(t);
    let mut residual = x.to_vec();
    // Each block: the index of its first sample and its fit.
    let mut blocks: Vec<(usize, Option<Block>)> = Vec::new();
    let mut i0 = 0;
    while i0 < t.len() {
        let Some(f) = track.at(t[i0]).filter(|f| f * b < MAX_CYCLES) else {
            blocks.push((i0, None));
            i0 += 8;
            continue;
        };
        let per = ((1.0 / (f * b)).ceil() as usize).max(4);
        let i1 = (i0 + per).min(t.len());
        let (lo, hi) = (i0.saturating_sub(3 * per), (i1 + 3 * per).min(t.len()));
        let harmonics = (1..=3)
            .take_while(|&k| k as f64 * f * b < MAX_CYCLES)
            .count();
        let block = fit(t, x, (lo, hi), t[i0], f, harmonics);
        if let Some(bl) = &block {
            let p = 4 + 2 * harmonics;
            let (mut row, mut drow) = (vec![0.0; p], vec![0.0; p]);
            for i in i0..i1 {
                residual[i] -= bl.eval(t[i], &mut row, &mut drow);
            }
        }
        blocks.push((i0, block));
        i0 = i1;
    }
    let mut out = spline_onto(t, &residual, at)?;
    let (mut row, mut drow) = (vec![0.0; 10], vec![0.0; 10]);
    let mut k = 0;
    for (j, tau) in at.iter().enumerate() {
        while k + 1 < blocks.len() && t[blocks[k + 1].0] <= *tau {
            k += 1;
        }
        if let Some(bl) = &blocks[k].1 {
            out[j] += bl.eval(*tau, &mut row, &mut drow);
        }
    }
    Some((out, spread(&residual) / spread(x).max(f64::MIN_POSITIVE)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 17.5 Hz tone with its 2× harmonic and an offset, sampled 4.4
    /// times a revolution by a wandering loop, comes back on the grid ten
    /// times closer than by the spline alone, and its mean to 1e-4.
    #[test]
    fn a_tone_at_four_samples_a_revolution_comes_back_through_its_model() {
        let mut state = 3u64;
        let mut uniform = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut t, mut d, mut off) = (Vec::new(), 0.0, 0.0f64);
        while d < 20.0 {
            t.push(d);
            off = (off + 0.0005 * (2.0 * uniform() - 1.0)).clamp(-0.0025, 0.0025);
            d += 0.0125 + off;
        }
        let w = 2.0 * std::f64::consts::PI * 17.5;
        let f = |s: f64| 0.05 + 6.0 * (w * s).sin() + 0.8 * (2.0 * w * s + 0.3).cos();
        let x: Vec<f64> = t.iter().map(|&s| f(s)).collect();
        let at = super::super::spline::grid(t[0], t[t.len() - 1], median_positive_step(&t));
        let track = ToneTrack::from_lead(&t, &x);
        let (got, carried) = onto(&track, &t, &x, &at).unwrap();
        let plain = spline_onto(&t, &x, &at).unwrap();
        let err = |g: &[f64]| {
            (g.iter()
                .zip(&at)
                .map(|(g, &s)| (g - f(s)).powi(2))
                .sum::<f64>()
                / at.len() as f64)
                .sqrt()
        };
        let mean = |g: &[f64]| g.iter().sum::<f64>() / g.len() as f64;
        let truth_mean = mean(&at.iter().map(|&s| f(s)).collect::<Vec<_>>());
        assert!(
            err(&got) < err(&plain) / 10.0,
            "through the tone {:.3e}, spline {:.3e}",
            err(&got),
            err(&plain)
        );
        assert!(
            (mean(&got) - truth_mean).abs() < 1e-4,
            "mean {} vs {truth_mean}",
            mean(&got)
        );
        assert!(carried < 1e-3, "{carried}");
    }
}
