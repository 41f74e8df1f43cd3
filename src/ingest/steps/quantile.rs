//! Exact quantiles of many values in linear time, on every core of the
//! pool: the clock's period and quantum from its steps, and the stamps'
//! jitter about the time line (docs/model.md §7.2).
//!
//! A quantile at `p` of `n` values is the value at rank `round((n − 1)·p)`
//! in `f64::total_cmp` order, what indexing the sorted values gives. The
//! values come from a *source* of positions (a slice's steps, or its
//! residuals), each position giving at most one value; the source is read
//! in spans on the pool's threads. Counts are added across spans, and the
//! values near a rank are gathered from all of them in no set order: a
//! rank of the `total_cmp` order names one bit pattern, so any split gives
//! the same result.

use std::ops::Range;

use rayon::prelude::*;

/// The fewest positions of a span, but the last (a little shorter at
/// most) and a lone one.
const PAR_MIN: usize = crate::ingest::POOL_CHUNK;

/// The length of the spans of `0..n` (the last may be shorter): two for
/// each thread of the pool, up to 16, and at most one for each
/// [`PAR_MIN`] positions; `n` itself where that makes one span.
pub(in crate::ingest) fn span_size(n: usize) -> usize {
    let pieces = (2 * rayon::current_num_threads())
        .min(n / PAR_MIN)
        .clamp(1, 16);
    n.div_ceil(pieces).max(1)
}

/// `0..n` cut into consecutive spans of [`span_size`] for the pool (none
/// for `n` = 0).
pub(in crate::ingest) fn spans(n: usize) -> Vec<Range<usize>> {
    let size = span_size(n);
    (0..n).step_by(size).map(|a| a..(a + size).min(n)).collect()
}

/// The rank `round((n − 1)·p)` of `n` values.
fn rank(n: usize, p: f64) -> usize {
    (((n - 1) as f64 * p).round() as usize).min(n - 1)
}

/// The order key: increasing in `f64::total_cmp` order.
fn key(x: f64) -> u64 {
    let b = x.to_bits();
    if b >> 63 == 1 {
        !b
    } else {
        b | 1 << 63
    }
}

/// The histogram's buckets: the top bits of the order key.
const BUCKET_BITS: u32 = 16;
/// How many buckets; fewer positions than this are selected in a copy.
const BUCKETS: usize = 1 << BUCKET_BITS;

/// The histogram's bucket of `x`: the top [`BUCKET_BITS`] of its order key.
fn bucket(x: f64) -> usize {
    (key(x) >> (64 - BUCKET_BITS)) as usize
}

/// The quantiles `ps` of the values that `values(span)` yields over the
/// spans of `0..positions` (NaN where there are none). Found in O(n), and
/// for many values without a copy of them: they are counted by bucket, and
/// only the buckets that hold a rank are gathered, in a second read, and
/// selected in.
pub(in crate::ingest) fn quantiles<const N: usize, I>(
    positions: usize,
    values: impl Fn(Range<usize>) -> I + Sync,
    ps: [f64; N],
) -> [f64; N]
where
    I: Iterator<Item = f64>,
{
    if positions == 0 {
        return [f64::NAN; N];
    }
    if positions < BUCKETS {
        // Fewer values than buckets: selected in a copy.
        let mut v: Vec<f64> = values(0..positions).collect();
        if v.is_empty() {
            return [f64::NAN; N];
        }
        let n = v.len();
        return ps.map(|p| *v.select_nth_unstable_by(rank(n, p), f64::total_cmp).1);
    }
    let spans = spans(positions);
    let counts = spans
        .par_iter()
        .map(|r| {
            let mut c = vec![0usize; BUCKETS];
            values(r.clone()).for_each(|x| c[bucket(x)] += 1);
            c
        })
        .reduce_with(|mut a, b| {
            a.iter_mut().zip(&b).for_each(|(x, y)| *x += y);
            a
        })
        .unwrap_or_default();
    let n: usize = counts.iter().sum();
    if n == 0 {
        return [f64::NAN; N];
    }
    // Each rank's bucket and its rank within it.
    let at = ps.map(|p| {
        let r = rank(n, p);
        let (mut below, mut b) = (0, 0);
        while below + counts[b] <= r {
            below += counts[b];
            b += 1;
        }
        (b, r - below)
    });
    let mut chosen = vec![false; BUCKETS];
    for &(b, _) in &at {
        chosen[b] = true;
    }
    // The chosen buckets' values, in any order: a rank among them is a
    // rank of the total order, whose value's bits do not depend on it.
    let mut gathered: Vec<f64> = spans
        .par_iter()
        .flat_map_iter(|r| values(r.clone()).filter(|&x| chosen[bucket(x)]))
        .collect();
    // Buckets are ranges of the order, so in the gathered values a rank
    // lies past every value of the chosen buckets below its own.
    at.map(|(b, r)| {
        let before: usize = (0..b).filter(|&c| chosen[c]).map(|c| counts[c]).sum();
        *gathered
            .select_nth_unstable_by(before + r, f64::total_cmp)
            .1
    })
}

/// The most distinct values that [`count_distinct`] counts.
const MAX_DISTINCT: usize = 128;

/// The distinct values (by their bits) that `values(span)` yields over the
/// spans of `0..positions`, with their counts, in `f64::total_cmp` order;
/// `None` where there are more than [`MAX_DISTINCT`] of them.
pub(super) fn count_distinct<I>(
    positions: usize,
    values: impl Fn(Range<usize>) -> I + Sync,
) -> Option<Vec<(f64, usize)>>
where
    I: Iterator<Item = f64>,
{
    let parts: Option<Vec<Vec<(u64, usize)>>> = spans(positions)
        .into_par_iter()
        .map(|r| count_distinct_bits(values(r)))
        .collect();
    let mut all: Vec<(u64, usize)> = parts?.concat();
    all.sort_unstable_by_key(|c| c.0);
    let mut merged: Vec<(f64, usize)> = Vec::new();
    let mut last = None;
    for (bits, count) in all {
        match merged.last_mut() {
            Some(m) if last == Some(bits) => m.1 += count,
            _ => merged.push((f64::from_bits(bits), count)),
        }
        last = Some(bits);
    }
    if merged.len() > MAX_DISTINCT {
        return None;
    }
    merged.sort_by(|a, b| a.0.total_cmp(&b.0));
    Some(merged)
}

/// The distinct bit patterns of `v` with their counts, in no order, by
/// linear probing in a table twice their most; `None` past the most.
fn count_distinct_bits(v: impl Iterator<Item = f64>) -> Option<Vec<(u64, usize)>> {
    const SLOTS: usize = 2 * MAX_DISTINCT;
    let (mut keys, mut counts) = ([0u64; SLOTS], [0usize; SLOTS]);
    let mut distinct = 0;
    for x in v {
        let bits = x.to_bits();
        let mut h = ((bits ^ (bits >> 29)).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 56) as usize;
        while counts[h] != 0 && keys[h] != bits {
            h = (h + 1) % SLOTS;
        }
        if counts[h] == 0 {
            distinct += 1;
            if distinct > MAX_DISTINCT {
                return None;
            }
            keys[h] = bits;
        }
        counts[h] += 1;
    }
    Some(
        (0..SLOTS)
            .filter(|&h| counts[h] != 0)
            .map(|h| (keys[h], counts[h]))
            .collect(),
    )
}

/// The quantiles `ps` of the steps `d` of `s` that `keep(d)`. A clock's
/// steps are few distinct values (its period, give or take the rounding
/// of its stamps), and then they are counted in one read.
pub(in crate::ingest) fn step_quantiles<const N: usize>(
    s: &[f64],
    keep: impl Fn(f64) -> bool + Copy + Sync,
    ps: [f64; N],
) -> [f64; N] {
    let positions = s.len().saturating_sub(1);
    let steps = |r: Range<usize>| {
        s[r.start..r.end + 1]
            .windows(2)
            .map(|w| w[1] - w[0])
            .filter(move |d| keep(*d))
    };
    let Some(counted) = count_distinct(positions, steps) else {
        return quantiles(positions, steps, ps);
    };
    let n: usize = counted.iter().map(|c| c.1).sum();
    ps.map(|p| {
        if n == 0 {
            return f64::NAN;
        }
        let i = rank(n, p);
        let mut below = 0;
        counted
            .iter()
            .find(|c| {
                below += c.1;
                below > i
            })
            .map_or(f64::NAN, |c| c.0)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ingest::uniform;

    /// Spans cover `0..n` in order, without overlap, at every size, each
    /// of about [`PAR_MIN`] positions or more where there are several.
    #[test]
    fn spans_cover_the_positions() {
        for n in [0, 1, 2, PAR_MIN, 2 * PAR_MIN - 1, 2 * PAR_MIN, 1_000_003] {
            let s = spans(n);
            assert_eq!(s.first().map_or(0, |r| r.start), 0, "{n}");
            assert_eq!(s.last().map_or(0, |r| r.end), n, "{n}");
            assert!(s.windows(2).all(|w| w[0].end == w[1].start), "{n}");
            assert!(s.iter().all(|r| !r.is_empty()), "{n}");
            assert_eq!(s.len() > 1, n >= 2 * PAR_MIN, "{n}");
            if s.len() > 1 {
                assert!(s.iter().all(|r| r.len() >= PAR_MIN / 2), "{n}");
                assert!(
                    s[..s.len() - 1].iter().all(|r| r.len() == span_size(n)),
                    "{n}"
                );
            }
        }
    }

    /// The counted and the bucketed quantiles are the sorted values at
    /// the ranks, bit for bit, for steps with few and with many distinct
    /// values (zeros, negatives and repeats among them), in one span and
    /// in many.
    #[test]
    fn quantiles_are_the_sorted_values_at_the_ranks() {
        let mut next = uniform(11);
        let ps = [0.0, 0.02, 0.5, 0.99, 1.0];
        // A quantile's bits, with every NaN (no values) as one.
        let bits = |v: f64| if v.is_nan() { u64::MAX } else { v.to_bits() };
        for case in 0..6 {
            let n = [2, 3, 17, 1000, 100_000, 200_000][case];
            let s: Vec<f64> = (0..n)
                .scan(0.0, |t, i| {
                    let u = next();
                    *t += match case % 3 {
                        // A clock in whole ms with the odd repeat and gap.
                        0 => [0.0, 0.005, 0.005, 0.005, 0.010][(u * 5.0) as usize],
                        // Jitter: every step distinct, some backwards.
                        1 => 0.005 + 0.012 * (u - 0.6),
                        _ => [0.0, 0.0, 1e-3, 2e-3][i % 4] * u.round(),
                    };
                    Some(*t)
                })
                .collect();
            for keep in [|d: f64| d > 0.0, |_: f64| true] {
                let mut sorted: Vec<f64> = s
                    .windows(2)
                    .map(|w| w[1] - w[0])
                    .filter(|d| keep(*d))
                    .collect();
                sorted.sort_by(f64::total_cmp);
                let want = ps.map(|p| {
                    sorted
                        .get(((sorted.len().max(1) - 1) as f64 * p).round() as usize)
                        .map_or(u64::MAX, |v| v.to_bits())
                });
                let steps = |r: Range<usize>| {
                    s[r.start..r.end + 1]
                        .windows(2)
                        .map(|w| w[1] - w[0])
                        .filter(move |d| keep(*d))
                };
                let got = step_quantiles(&s, keep, ps).map(bits);
                assert_eq!(got, want, "case {case}, counted");
                let got = quantiles(n - 1, steps, ps).map(bits);
                assert_eq!(got, want, "case {case}, bucketed");
            }
            // Values at every position (as the jitter's residuals).
            let mut sorted: Vec<f64> = s.iter().map(|x| x * 3.0).collect();
            sorted.sort_by(f64::total_cmp);
            let want = ps.map(|p| bits(sorted[((sorted.len() - 1) as f64 * p).round() as usize]));
            let got = quantiles(n, |r| s[r].iter().map(|x| x * 3.0), ps).map(bits);
            assert_eq!(got, want, "case {case}, every position");
        }
        // Many positions, every value filtered out, and no positions: no
        // quantile.
        let none = quantiles(3 * PAR_MIN, |r| r.map(|i| i as f64).filter(|_| false), ps);
        assert!(none.iter().all(|q| q.is_nan()));
        assert!(quantiles(0, |r| r.map(|i| i as f64), ps)
            .iter()
            .all(|q| q.is_nan()));
    }

    /// Distinct values are counted across spans as in one: the same
    /// values and counts in order, and `None` from the 129th distinct
    /// value on, where every span holds them all and where each span holds
    /// few and only their union is too many.
    #[test]
    fn distinct_values_counted_across_spans() {
        let n = 4 * PAR_MIN + 7;
        let spans = spans(n);
        assert!(spans.len() >= 2);
        let span_of = |i: usize| spans.iter().position(|r| r.contains(&i)).unwrap();
        let later = spans.len() - 1;
        let cases = [1, 2, 127, 128, 129, 400].map(|d| (d, false));
        for (distinct, apart) in cases.into_iter().chain([(128, true), (129, true)]) {
            // Together: each value once near the end (in the last span),
            // the rest spread over every span. Apart: the first span holds
            // all but one value for each later span, which holds its own.
            // -0.0 and 0.0 are distinct.
            let value = |i: usize| {
                let v = match apart {
                    false if i + distinct >= n => i + distinct - n,
                    false => i % distinct,
                    true if span_of(i) == 0 => i % (distinct - later),
                    true => distinct - later + span_of(i) - 1,
                };
                if v == 0 {
                    -0.0
                } else {
                    v as f64 - 1.0
                }
            };
            let got = count_distinct(n, |r| r.map(value));
            if distinct > MAX_DISTINCT {
                assert!(got.is_none(), "{distinct}, {apart}");
                continue;
            }
            let mut want: Vec<(f64, usize)> = Vec::new();
            let mut all: Vec<f64> = (0..n).map(value).collect();
            all.sort_by(f64::total_cmp);
            for x in all {
                match want.last_mut() {
                    Some(w) if w.0.to_bits() == x.to_bits() => w.1 += 1,
                    _ => want.push((x, 1)),
                }
            }
            let bits =
                |v: &[(f64, usize)]| v.iter().map(|c| (c.0.to_bits(), c.1)).collect::<Vec<_>>();
            assert_eq!(want.len(), distinct, "{distinct}, {apart}");
            assert_eq!(bits(&got.unwrap()), bits(&want), "{distinct}, {apart}");
        }
    }
}
