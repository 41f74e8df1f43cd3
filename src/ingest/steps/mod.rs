//! What the time base and the resampling share (docs/model.md §7.2): the
//! steps of a clock, read in the pool's spans (the median positive step,
//! a steady clock's period; the 2 % quantile, its quantum; counts of steps),
//! and the type both return, every column on a uniform grid. Beneath them,
//! exact quantiles of many values in linear time ([`quantile`]).

mod quantile;

use rayon::prelude::*;

use crate::ingest::spec::TimeBaseInfo;
pub(super) use quantile::{quantiles, span_size, spans, step_quantiles};

/// The time base, every column on it, and the time-base statistics.
pub type OnGrid = (Vec<f64>, Vec<Vec<f64>>, TimeBaseInfo);

/// The median positive step of `s`.
pub(super) fn median_positive_step(s: &[f64]) -> f64 {
    step_quantiles(s, |d| d > 0.0, [0.5])[0]
}

/// The 2 % and 50 % quantiles of a clock's positive steps: its quantum
/// and, on a clock that resolves single samples, its period.
pub(super) type PositiveSteps = [f64; 2];

/// The [`PositiveSteps`] of the stamps `s`.
pub(super) fn positive_steps(s: &[f64]) -> PositiveSteps {
    step_quantiles(s, |d| d > 0.0, [0.02, 0.5])
}

/// How many steps of `s` (each stamp and the one after it) are `counted`,
/// read in the pool's spans (an integer sum: any split gives the same).
pub(super) fn count_steps(s: &[f64], counted: impl Fn(f64, f64) -> bool + Sync) -> usize {
    spans(s.len().saturating_sub(1))
        .into_par_iter()
        .map(|r| r.filter(|&i| counted(s[i], s[i + 1])).count())
        .sum()
}

/// The rows `i` whose stamp is below the one before, ascending.
pub(super) fn backward_steps(s: &[f64]) -> Vec<usize> {
    let found: Vec<Vec<usize>> = spans(s.len().saturating_sub(1))
        .into_par_iter()
        .map(|r| r.map(|i| i + 1).filter(|&i| s[i] < s[i - 1]).collect())
        .collect();
    found.concat()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ingest::uniform;

    /// Dropping duplicated rows (zero steps, either zero) leaves the
    /// positive steps' quantiles as they were, bit for bit, as the time
    /// base assumes when it finds them once.
    #[test]
    fn duplicates_leave_the_positive_steps() {
        let mut next = uniform(17);
        for n in [10, 1000, 100_000] {
            let mut s = vec![-0.0];
            let mut kept = vec![-0.0];
            for _ in 1..n {
                let last = *s.last().unwrap_or(&0.0);
                if next() < 0.2 {
                    // A duplicate: the same stamp, or the other zero.
                    s.push(if last == 0.0 { 0.0 } else { last });
                } else {
                    let t = last + 0.005 * (1.0 + 0.3 * (next() - 0.5));
                    s.push(t);
                    kept.push(t);
                }
            }
            let bits = |q: PositiveSteps| q.map(f64::to_bits);
            assert_eq!(bits(positive_steps(&s)), bits(positive_steps(&kept)), "{n}");
        }
    }
}
