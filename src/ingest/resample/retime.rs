//! Sample times from the tone (docs/model.md §7.2). A logger with a
//! wandering loop stamps each sample by its `millis()`, rounded to 1 ms:
//! each sample is misplaced by up to a millisecond, 0.29 ms RMS. On a 6 g
//! tone at 17.5 Hz that is 1.3 m/s² of broadband noise, which the double
//! integration turns into millimetres of displacement below 3 Hz. The
//! drum's own tone says when each sample was taken: where the signal is
//! `m(t)`, a sample taken `δ` late reads `m(t) + m'(t)·δ`.
//!
//! Block by block (one period of the tone, fitted over three periods each
//! side), each channel is fitted by an offset, a trend, the 1×–3×
//! harmonics of the tone's local frequency (from its crossings) and a
//! slow change of the 1×'s amplitude and phase; each sample's shift is the
//! least-squares `δ` of its residuals `r = m'·δ` over the channels,
//! weighted by each channel's residual variance and shrunk towards zero by
//! the rounding's own spread `q/√12` (so that where the tone is absent, at
//! rest, nothing moves). A slow shift is a phase the fit cannot tell from
//! the signal's own, so each round keeps only the shifts' part faster than
//! nine samples; eight rounds, each shift held within the resolution.

use nalgebra::{DMatrix, DVector};

use crate::ingest::steps::median_positive_step;

/// Rounds of fit and shift.
const ROUNDS: usize = 8;
/// The moving average whose part of the shifts is left alone, samples.
const SLOW: usize = 9;

/// Sample times refined from the tone, and the RMS of the correction.
#[derive(Debug, Clone)]
pub(crate) struct Retimed {
    /// The refined times, s.
    pub times: Vec<f64>,
    /// RMS of the correction about its mean, s.
    pub shift_rms_s: f64,
}

/// The tone's frequency (Hz) in the samples `x` at times `t` from the
/// spacing of its upward crossings of the level midway between its
/// extremes; `None` with fewer than two.
pub(super) fn crossing_frequency(t: &[f64], x: &[f64]) -> Option<f64> {
    let (a, b) = x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let mid = 0.5 * (a + b);
    let ups: Vec<f64> = (1..x.len())
        .filter(|&i| x[i - 1] < mid && x[i] >= mid)
        .map(|i| t[i - 1] + (mid - x[i - 1]) / (x[i] - x[i - 1]) * (t[i] - t[i - 1]))
        .collect();
    (ups.len() >= 2).then(|| (ups.len() - 1) as f64 / (ups[ups.len() - 1] - ups[0]))
}

/// The basis at `T` (s from the block's centre) and its time derivative.
pub(super) fn basis(t: f64, f: f64, harmonics: usize, row: &mut [f64], drow: &mut [f64]) {
    let w = 2.0 * std::f64::consts::PI * f;
    row[0] = 1.0;
    drow[0] = 0.0;
    row[1] = t;
    drow[1] = 1.0;
    for k in 1..=harmonics {
        let wk = w * k as f64;
        let (s, c) = (wk * t).sin_cos();
        let j = 2 * k;
        row[j] = c;
        drow[j] = -wk * s;
        row[j + 1] = s;
        drow[j + 1] = wk * c;
    }
    let j = 2 + 2 * harmonics;
    let (s, c) = (w * t).sin_cos();
    row[j] = t * c;
    drow[j] = c - w * t * s;
    row[j + 1] = t * s;
    drow[j + 1] = s + w * t * c;
}

/// One block's least-squares shifts of the samples `[i0, i1)` from the fit
/// over `[lo, hi)` at times `t`; `None` where the fit cannot be made.
fn block_shifts(
    t: &[f64],
    channels: &[&[f64]],
    (lo, hi): (usize, usize),
    (i0, i1): (usize, usize),
    f: f64,
    harmonics: usize,
    prior: f64,
) -> Option<Vec<f64>> {
    let p = 4 + 2 * harmonics;
    let n = hi - lo;
    if n < 2 * p {
        return None;
    }
    let tc = t[i0];
    let mut a = DMatrix::<f64>::zeros(n, p);
    let mut d = DMatrix::<f64>::zeros(n, p);
    let (mut row, mut drow) = (vec![0.0; p], vec![0.0; p]);
    for i in 0..n {
        basis(t[lo + i] - tc, f, harmonics, &mut row, &mut drow);
        for j in 0..p {
            a[(i, j)] = row[j];
            d[(i, j)] = drow[j];
        }
    }
    let chol = (a.transpose() * &a).cholesky()?;
    let (mut num, mut den) = (vec![0.0; i1 - i0], vec![0.0; i1 - i0]);
    for x in channels {
        let y = DVector::from_column_slice(&x[lo..hi]);
        let coef = chol.solve(&(a.transpose() * &y));
        let r = &y - &a * &coef;
        let slope = &d * &coef;
        let var = r.norm_squared() / n as f64 + 1e-300;
        for i in i0..i1 {
            num[i - i0] += r[i - lo] * slope[i - lo] / var;
            den[i - i0] += slope[i - lo].powi(2) / var;
        }
    }
    Some(
        num.iter()
            .zip(&den)
            .map(|(a, b)| a / (b + 1.0 / prior))
            .collect(),
    )
}

/// One round: each block's shifts at the current times `t`.
fn round(t: &[f64], channels: &[&[f64]], b: f64, q: f64) -> Vec<f64> {
    let n = t.len();
    let lead = channels[0];
    let prior = q * q / 12.0;
    let mut shift = vec![0.0; n];
    let mut i0 = 0;
    while i0 < n {
        let (wl, wh) = (i0.saturating_sub(40), (i0 + 48).min(n));
        let f = crossing_frequency(&t[wl..wh], &lead[wl..wh]).filter(|f| f * b < 0.45 && *f > 0.0);
        let Some(f) = f else {
            i0 += 8;
            continue;
        };
        let per = (1.0 / (f * b)).ceil() as usize;
        let i1 = (i0 + per.max(4)).min(n);
        let (lo, hi) = (i0.saturating_sub(3 * per), (i1 + 3 * per).min(n));
        let harmonics = (1..=3).take_while(|&k| k as f64 * f * b < 0.45).count();
        if let Some(s) = block_shifts(t, channels, (lo, hi), (i0, i1), f, harmonics, prior) {
            shift[i0..i1].copy_from_slice(&s);
        }
        i0 = i1;
    }
    shift
}

/// The part of `v` faster than a [`SLOW`]-sample moving average.
fn fast_part(v: &[f64]) -> Vec<f64> {
    let h = SLOW / 2;
    (0..v.len())
        .map(|i| {
            let (a, b) = (i.saturating_sub(h), (i + h + 1).min(v.len()));
            v[i] - v[a..b].iter().sum::<f64>() / (b - a) as f64
        })
        .collect()
}

/// Refine the `stamps` (s, increasing, resolution `q`) of samples of
/// `channels` (the first leads the frequency) from the tone; `None` with
/// too few samples or no tone.
pub(crate) fn retime(stamps: &[f64], channels: &[&[f64]], q: f64) -> Option<Retimed> {
    if stamps.len() < 64
        || channels.is_empty()
        || channels
            .iter()
            .any(|c| c.len() != stamps.len() || c.iter().any(|v| !v.is_finite()))
    {
        return None;
    }
    let b = median_positive_step(stamps);
    let mut t = stamps.to_vec();
    for _ in 0..ROUNDS {
        let inc = fast_part(&round(&t, channels, b, q));
        let next: Vec<f64> = t
            .iter()
            .zip(&inc)
            .zip(stamps)
            .map(|((ti, d), s)| (ti + d).clamp(s - q, s + q))
            .collect();
        if next.windows(2).any(|w| w[1] <= w[0]) {
            break;
        }
        t = next;
    }
    let d: Vec<f64> = t.iter().zip(stamps).map(|(a, b)| a - b).collect();
    let m = d.iter().sum::<f64>() / d.len() as f64;
    let shift_rms_s = (d.iter().map(|x| (x - m).powi(2)).sum::<f64>() / d.len() as f64).sqrt();
    (shift_rms_s > 0.0).then_some(Retimed {
        times: t,
        shift_rms_s,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A two-axis 17.5 Hz tone sampled by a wandering loop and stamped in
    /// whole milliseconds: the refined times are five times closer to the
    /// true ones in their fast part.
    #[test]
    fn rounded_stamps_come_back_from_the_tone() {
        let mut state = 7u64;
        let mut uniform = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut d, mut off, mut truth) = (0.0, 0.0f64, Vec::new());
        while d < 20_000.0 {
            truth.push(d / 1000.0);
            off = (off + 0.5 * (2.0 * uniform() - 1.0)).clamp(-2.5, 2.5);
            d += 12.5 + off;
        }
        let stamps: Vec<f64> = truth
            .iter()
            .map(|t| (t * 1000.0).floor() / 1000.0)
            .collect();
        let w = 2.0 * std::f64::consts::PI * 17.5;
        let x: Vec<f64> = truth.iter().map(|t| 6.0 * (w * t).sin()).collect();
        let y: Vec<f64> = truth.iter().map(|t| 1.0 + 6.0 * (w * t).cos()).collect();
        let r = retime(&stamps, &[&x, &y], 1e-3).unwrap();
        let err = |t: &[f64]| {
            let e: Vec<f64> = t.iter().zip(&truth).map(|(a, b)| a - b).collect();
            let f = fast_part(&e);
            (f[100..f.len() - 100].iter().map(|v| v * v).sum::<f64>() / (f.len() - 200) as f64)
                .sqrt()
        };
        let (before, after) = (err(&stamps), err(&r.times));
        assert!(
            after < before / 5.0,
            "fast timing error {before:.2e} -> {after:.2e} s"
        );
    }
}
