//! The least-squares time line `t = a + b·k` through the stamps of rising
//! sample indices, and the stamps' distance from it, the jitter (p50 and
//! p99, in ms; docs/model.md §7.2). `Σk` is summed in integers where that
//! is exact, so that the line is the same, bit for bit, whether the indices
//! are listed or are `0..n`.

use crate::ingest::steps::quantiles;

/// Least-squares line `s = a + b·k`.
pub fn fit_line(k: &[i64], s: &[f64]) -> (f64, f64) {
    fit_line_with_sum(k, s, index_sum(k))
}

/// [`fit_line`] of indices that start at 0 and rise by at least one: `Σk`
/// without a read where they are `0..n` (the last is n − 1) and the sum
/// `n(n − 1)/2` is below 2^53, so that it is what [`index_sum`] gives.
pub(super) fn fit_rising_line(k: &[i64], s: &[f64]) -> (f64, f64) {
    let n = k.len() as u64;
    let iota = k
        .last()
        .is_some_and(|&l| u64::try_from(l).is_ok_and(|l| l + 1 == n));
    let sum = if iota {
        iota_sum(k.len())
    } else {
        index_sum(k)
    };
    fit_line_with_sum(k, s, sum)
}

/// [`index_sum`] of `0..n`: `n(n − 1)/2` where `n²` is below 2^53 (then
/// it is what the sum gives), else the sum.
pub(super) fn iota_sum(n: usize) -> f64 {
    let m = n as u64;
    if m.checked_mul(m).is_some_and(|q| q < 1 << 53) {
        (m * m.saturating_sub(1) / 2) as f64
    } else {
        index_sum_of(0..n as i64, n)
    }
}

/// [`fit_line`] with `Σk` (as [`index_sum`] gives it) known.
fn fit_line_with_sum(k: &[i64], s: &[f64], sum_k: f64) -> (f64, f64) {
    fit_indices(k.iter().copied(), k.len(), s, sum_k)
}

/// [`fit_line_with_sum`] of the `n` indices `k`.
#[inline(always)]
pub(super) fn fit_indices(
    k: impl Iterator<Item = i64>,
    n: usize,
    s: &[f64],
    sum_k: f64,
) -> (f64, f64) {
    let n = n as f64;
    let mk = sum_k / n;
    let ms = s.iter().sum::<f64>() / n;
    let (mut sxx, mut sxy) = (0.0, 0.0);
    for (ki, &si) in k.zip(s) {
        let dk = ki as f64 - mk;
        sxx += dk * dk;
        sxy += dk * (si - ms);
    }
    let b = if sxx > 0.0 { sxy / sxx } else { 0.0 };
    (ms - b * mk, b)
}

/// `Σ k` as f64 summed in order, the same value: in integers where
/// `max |k| · len` stays below 2^53 (then every partial sum, in integers or
/// in f64, is exact); both passes vectorise.
fn index_sum(k: &[i64]) -> f64 {
    index_sum_of(k.iter().copied(), k.len())
}

/// [`index_sum`] of the `n` indices `k`.
fn index_sum_of(k: impl Iterator<Item = i64> + Clone, n: usize) -> f64 {
    let largest = k.clone().map(|x| x.unsigned_abs()).max().unwrap_or(0);
    if u128::from(largest) * (n as u128) < 1 << 53 {
        k.sum::<i64>() as f64
    } else {
        k.map(|x| x as f64).sum()
    }
}

/// p50 and p99 of |stamp − (a + b·k)|, in ms.
pub(super) fn jitter(stamps: &[f64], k: &[i64], a: f64, b: f64) -> [f64; 2] {
    let [p50, p99, _] = residual_quantiles(stamps, k, a, b);
    [p50, p99]
}

/// p50, p99 and the largest of |stamp − (a + b·k)|, in ms (each rank's
/// value is the same whichever other ranks are asked for).
pub(super) fn residual_quantiles(stamps: &[f64], k: &[i64], a: f64, b: f64) -> [f64; 3] {
    let n = stamps.len().min(k.len());
    residual_quantiles_of(stamps, n, |r| k[r].iter().copied(), a, b)
}

/// [`residual_quantiles`] of the first `n` stamps, the indices of the
/// rows `r` from `k(r)`.
pub(super) fn residual_quantiles_of<I: Iterator<Item = i64>>(
    stamps: &[f64],
    n: usize,
    k: impl Fn(std::ops::Range<usize>) -> I + Sync,
    a: f64,
    b: f64,
) -> [f64; 3] {
    let residuals = |r: std::ops::Range<usize>| {
        stamps[r.clone()]
            .iter()
            .zip(k(r))
            .map(move |(s, kk)| ((s - (a + b * kk as f64)) * 1e3).abs())
    };
    quantiles(n, residuals, [0.5, 0.99, 1.0])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ingest::uniform;

    #[test]
    fn index_sum_is_the_f64_sum_in_order() {
        let small: Vec<i64> = (0..100_000).map(|i| i * 3 - 7).collect();
        let large = [1i64 << 52, 3, 1 << 52, -5];
        for k in [&small[..], &large[..], &[5][..]] {
            let in_order: f64 = k.iter().map(|&x| x as f64).sum();
            assert_eq!(index_sum(k).to_bits(), in_order.to_bits());
        }
    }

    /// The line through rising indices is [`fit_line`]'s, bit for bit,
    /// where they are `0..n` (the sum taken without a read) and where they
    /// are not.
    #[test]
    fn a_rising_line_is_the_fitted_line() {
        let mut next = uniform(5);
        for n in [1usize, 2, 3, 17, 1000, 100_003] {
            let iota: Vec<i64> = (0..n as i64).collect();
            let mut gapped = iota.clone();
            for (i, x) in gapped.iter_mut().enumerate().skip(n / 2) {
                *x += 1 + i as i64 % 3;
            }
            let s: Vec<f64> = (0..n)
                .map(|i| 3.0 + 0.005 * i as f64 + 1e-4 * next())
                .collect();
            for k in [&iota, &gapped] {
                let (a, b) = fit_rising_line(k, &s);
                let (a0, b0) = fit_line(k, &s);
                assert_eq!(
                    (a.to_bits(), b.to_bits()),
                    (a0.to_bits(), b0.to_bits()),
                    "n {n}"
                );
            }
        }
    }
}
