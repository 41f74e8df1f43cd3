//! The integer sample index `k` of each stamp (docs/model.md §7.2): the
//! stamps are rounded against a line refitted up to three times, so that a
//! dropped row shows as a double step; on a clock coarser than the sample
//! period (many equal stamps), the rows are consecutive except across a step
//! larger than the clock's quantum plus 1.5 periods. The rounding needs no
//! libm and gives, bit for bit, what the division gives; a log whose every
//! step is one sample is indexed `0..n` without a list.

use rayon::prelude::*;

use super::line::{
    fit_indices, fit_rising_line, iota_sum, residual_quantiles, residual_quantiles_of,
};
use crate::ingest::steps::{
    count_steps, positive_steps, span_size, spans, step_quantiles, PositiveSteps,
};

/// `x.round() as i64`: half away from zero, saturating, NaN to 0; without
/// the call to libm's `round` (x86-64's baseline has no rounding
/// instruction). `x − trunc(x)` is exact for every finite `x`.
#[inline]
fn round_to_i64(x: f64) -> i64 {
    let t = x as i64;
    let frac = x - t as f64;
    if frac >= 0.5 {
        t.saturating_add(1)
    } else if frac <= -0.5 {
        t.saturating_sub(1)
    } else {
        t
    }
}

/// The next double above `x` (`f64::next_up`, which is newer than the
/// crate's minimum Rust).
fn next_up(x: f64) -> f64 {
    if x.is_nan() || x == f64::INFINITY {
        return x;
    }
    if x == 0.0 {
        return f64::from_bits(1);
    }
    let b = x.to_bits();
    f64::from_bits(if x > 0.0 { b + 1 } else { b - 1 })
}

/// The next double below `x` (`f64::next_down`).
fn next_down(x: f64) -> f64 {
    -next_up(-x)
}

/// The least step `d` that `round_to_i64(d / dt0).max(1)` counts as two
/// or more samples (`dt0` > 0): every smaller step, zero and negative ones
/// included, counts as one, so it needs no division. The quotient, rounded
/// once, never falls as `d` grows, so the boundary is one double, found
/// from `1.5·dt0` within a few ulps; `-inf` (every step is divided) where
/// it is not found.
fn first_step_of_two(dt0: f64) -> f64 {
    let counts_two = |d: f64| d / dt0 >= 1.5;
    let mut d = 1.5 * dt0;
    for _ in 0..16 {
        if !d.is_finite() {
            break;
        }
        match (counts_two(d), counts_two(next_down(d))) {
            (true, false) => return d,
            (true, true) => d = next_down(d),
            (false, _) => d = next_up(d),
        }
    }
    f64::NEG_INFINITY
}

/// `round_to_i64(x / b)`, with `inv` = 1/b: from the product `q = x·inv`
/// where `q` lies well inside an integer's rounding interval, else by the
/// division. Where `1/b` is a normal double, `q` is within 3.4e-16·|q|
/// of `x / b` (three roundings of 2^-53 each: `1/b`, the product, the
/// quotient); a subnormal `1/b` (`b` above 2^1022) adds at most 9e-16·|q|,
/// its spacing against its size. Either is far inside the guard: where `q`
/// is further than 1e-12·|q| from every half-integer, both round to the
/// same integer.
#[inline]
fn rounded_quotient(x: f64, b: f64, inv: f64) -> i64 {
    let q = x * inv;
    let r = round_to_i64(q);
    // Within this range `r` and `q − r` are exact doubles (a larger |q|
    // fails the guard in any case).
    if q.abs() < 4.5e15 && 0.5 - (q - r as f64).abs() > 1e-12 * q.abs() {
        r
    } else {
        round_to_i64(x / b)
    }
}

/// Integer sample index of each stamp (non-decreasing stamps), with gaps.
///
/// Where the clock resolves single samples, indices come from rounding the
/// stamps against a line refit three times (robust to jitter below half a
/// sample). Where the clock is coarser than the sample period (many equal
/// stamps), the rows are taken as consecutive except across a step larger
/// than the clock's quantum plus 1.5 periods.
pub fn sample_index(s: &[f64]) -> Vec<i64> {
    indexed(s, None).0.into_list()
}

/// The sample index of each kept row: `0..n` where every step is one
/// sample (a clean log: no list of 8 bytes a row), else the list.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum SampleIndex {
    /// Row `i` is sample `i`, `n` rows.
    Iota(usize),
    /// Each row's index.
    List(Vec<i64>),
}

impl SampleIndex {
    pub(super) fn len(&self) -> usize {
        match self {
            Self::Iota(n) => *n,
            Self::List(k) => k.len(),
        }
    }
    pub(super) fn last(&self) -> Option<i64> {
        match self {
            Self::Iota(n) => n.checked_sub(1).map(|l| l as i64),
            Self::List(k) => k.last().copied(),
        }
    }
    /// The indices as a list, made where they are `0..n`.
    pub(super) fn list(&mut self) -> &[i64] {
        if let Self::Iota(n) = *self {
            *self = Self::List((0..n as i64).collect());
        }
        match self {
            Self::List(k) => k,
            Self::Iota(_) => unreachable!("made a list above"),
        }
    }
    fn into_list(mut self) -> Vec<i64> {
        self.list();
        match self {
            Self::List(k) => k,
            Self::Iota(_) => unreachable!("made a list above"),
        }
    }
}

/// A line `s = a + b·k` fitted to the stamps, and the stamps' jitter about
/// it (p50 and p99, ms) where it was found on the way.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Fitted {
    pub(super) a: f64,
    pub(super) b: f64,
    pub(super) jitter: Option<[f64; 2]>,
}

/// [`sample_index`], with the line fitted to the indices where the last
/// refit already gave it (it left every index as it was); `steps` are the
/// stamps' [`PositiveSteps`] where they are known.
pub(super) fn indexed(s: &[f64], steps: Option<PositiveSteps>) -> (SampleIndex, Option<Fitted>) {
    let n = s.len();
    if n < 2 {
        return (SampleIndex::Iota(n), None);
    }
    let diffs = || s.windows(2).map(|w| w[1] - w[0]);
    let zero = count_steps(s, |before, after| after - before <= 0.0);
    let span = s[n - 1] - s[0];
    let coarse = zero * 100 > n;
    // With every step positive, the median step is the positives' one.
    let [quantum, pos_median] = steps.unwrap_or_else(|| positive_steps(s));
    let dt0 = if coarse || pos_median.is_nan() {
        span / (n - 1) as f64
    } else if zero == 0 {
        pos_median
    } else {
        step_quantiles(s, |_| true, [0.5])[0]
    };
    if dt0.is_nan() || dt0 <= 0.0 {
        return (SampleIndex::Iota(n), None);
    }
    if coarse {
        let mut k = Vec::with_capacity(n);
        k.push(0i64);
        for d in diffs() {
            let prev = *k.last().unwrap_or(&0);
            let step = if d > quantum + 1.5 * dt0 {
                round_to_i64((d - quantum) / dt0).max(1)
            } else {
                1
            };
            k.push(prev + step);
        }
        return (SampleIndex::List(k), None);
    }
    // A step below `two` counts as one sample (NaN does not).
    let two = first_step_of_two(dt0);
    let one = |d: f64| d < two;
    if count_steps(s, |before, after| !one(after - before)) == 0 {
        // Every step is one sample: what `refit` gives on `0..n`, where it
        // rests on its first line, without the list.
        if let Some(fit) = iota_fit(s) {
            return (SampleIndex::Iota(n), Some(fit));
        }
    }
    let mut k = index_by_steps(s, dt0);
    let fit = refit(s, &mut k);
    (SampleIndex::List(k), fit)
}

/// [`refit`] of the stamps `s` indexed `0..n`, where its first round rests
/// on the largest distance (every index surely stays): the same line and
/// jitter, bit for bit, read from the stamps alone. `None` where it does
/// not rest there, for `refit` on the list.
fn iota_fit(s: &[f64]) -> Option<Fitted> {
    let n = s.len();
    let (a, b) = fit_indices(0..n as i64, n, s, iota_sum(n));
    if b.is_nan() || b <= 0.0 {
        return None;
    }
    let [p50, p99, worst] = residual_quantiles_of(s, n, |r| r.map(|i| i as i64), a, b);
    let top = n.checked_sub(1).map(|l| l as i64);
    surely_rounds_as_before(s, top, (a, b), worst).then_some(Fitted {
        a,
        b,
        jitter: Some([p50, p99]),
    })
}

/// The index of each stamp of `s` from its steps at the period `dt0`:
/// `k[0] = 0`, and each step adds `round(d / dt0)`, at least 1. Each span
/// of the pool indexes its stamps from its own position, as if every step
/// before it were one, and is then moved on by how far the steps of the
/// spans before it went past one each (integer sums: any split gives the
/// same).
fn index_by_steps(s: &[f64], dt0: f64) -> Vec<i64> {
    let two = first_step_of_two(dt0);
    let step = |d: f64| {
        if d < two {
            1
        } else {
            round_to_i64(d / dt0).max(1)
        }
    };
    let mut k = vec![0i64; s.len()];
    if s.len() < 2 {
        return k;
    }
    // One chunk a span of the steps, the same chunks in both passes. Each
    // span counts on from the index it would start at if every step before
    // it were one, and says how far its own steps went past one each.
    let size = span_size(s.len() - 1);
    let excess: Vec<i64> = k[1..]
        .par_chunks_mut(size)
        .enumerate()
        .map(|(c, part)| {
            let first = c * size;
            let mut prev = first as i64;
            for (out, w) in part.iter_mut().zip(s[first..].windows(2)) {
                prev += step(w[1] - w[0]);
                *out = prev;
            }
            prev - (first + part.len()) as i64
        })
        .collect();
    // Then the spans after a longer step are moved on (none on a log
    // without drops).
    let mut behind = 0i64;
    let moves: Vec<i64> = excess
        .iter()
        .map(|e| {
            let o = behind;
            behind += e;
            o
        })
        .collect();
    k[1..]
        .par_chunks_mut(size)
        .zip(moves)
        .filter(|(_, o)| *o != 0)
        .for_each(|(part, o)| part.iter_mut().for_each(|x| *x += o));
    k
}

/// Refit the line and re-round the indices `k` (from 0, rising by at least
/// one) of the stamps `s` against it, up to three times; the line, where
/// the last refit left every index as it was (a further one would repeat
/// itself). The first refit's jitter comes with it: where its largest
/// distance shows that re-rounding keeps every index
/// ([`surely_rounds_as_before`]), that read of the stamps is the only one;
/// where it does not (a clock that jitters or drifts by nearly half a
/// period, or stamps beyond 10^13 periods), that read is spent and the
/// re-rounding and the jitter read the stamps again.
fn refit(s: &[f64], k: &mut [i64]) -> Option<Fitted> {
    for round in 0..3 {
        let (a, b) = fit_rising_line(k, s);
        if b.is_nan() || b <= 0.0 {
            return None;
        }
        if round == 0 {
            let [p50, p99, worst] = residual_quantiles(s, k, a, b);
            if surely_rounds_as_before(s, k.last().copied(), (a, b), worst) {
                return Some(Fitted {
                    a,
                    b,
                    jitter: Some([p50, p99]),
                });
            }
        }
        let inv = 1.0 / b;
        let k0 = rounded_quotient(s[0] - a, b, inv);
        let kept = rounds_as_before(s, k, |x| rounded_quotient(x - a, b, inv) - k0);
        if kept || !reround(s, k, (a, b)) {
            return Some(Fitted { a, b, jitter: None });
        }
    }
    None
}

/// Re-round the indices `k` of the stamps `s` against the line `(a, b)`,
/// in order: the first's quotient is 0, and each after it at least one
/// past the one before; whether any index changed.
fn reround(s: &[f64], k: &mut [i64], (a, b): (f64, f64)) -> bool {
    let inv = 1.0 / b;
    let k0 = rounded_quotient(s[0] - a, b, inv);
    let (mut prev, mut changed) = (i64::MIN, false);
    for (i, (si, ki)) in s.iter().zip(k.iter_mut()).enumerate() {
        let new = rounded_quotient(si - a, b, inv);
        let new = if i == 0 { new } else { new.max(prev + 1) };
        prev = new;
        changed |= *ki != new - k0;
        *ki = new - k0;
    }
    changed
}

/// Whether every index `k` (from 0, rising by at least one, the last
/// `top`) of the stamps `s` is surely the one that re-rounding against the line
/// `(a, b)` gives, from `worst`, the stamps' largest distance from the
/// line in ms. Where it is below 0.45·b, each `(s − a)/b` lies within 0.45
/// of its `k` but for rounding, and the rounding of the distance and of
/// the quotient adds at most about 16·2^-53 of the size in periods of the
/// stamps, `a` and the indices (the ends' stamps and the last index bound
/// every stamp's, given the distance); below 10^13 periods that is below
/// 0.018, so each quotient rounds to its own `k`, the first to 0, and
/// taking `max(new, previous + 1)` changes none. NaN and infinities say
/// no.
fn surely_rounds_as_before(s: &[f64], top: Option<i64>, (a, b): (f64, f64), worst: f64) -> bool {
    let (Some(first), Some(last), Some(top)) = (s.first(), s.last(), top) else {
        return false;
    };
    let size = (first.abs().max(last.abs()) + a.abs()) / b + top.unsigned_abs() as f64;
    worst * 1e-3 < 0.45 * b && size < 1e13
}

/// Whether re-rounding leaves every index `k` of the stamps `s` as it is:
/// `new(s)` of the first, and after it `max(new(s), previous + 1)`. Read
/// in spans of the pool, each starting from its first stamp's `new`; that
/// is its index where it is above the previous span's last one, and
/// where it is not, `false` sends the caller to the rounding in order.
fn rounds_as_before(s: &[f64], k: &[i64], new: impl Fn(f64) -> i64 + Sync) -> bool {
    let ends: Vec<Option<(i64, i64)>> = spans(s.len())
        .into_par_iter()
        .map(|r| {
            let first = new(s[r.start]);
            let mut prev = first;
            if k[r.start] != first {
                return None;
            }
            for i in r.start + 1..r.end {
                prev = new(s[i]).max(prev + 1);
                if k[i] != prev {
                    return None;
                }
            }
            Some((first, prev))
        })
        .collect();
    ends.windows(2).all(|w| match (w[0], w[1]) {
        (Some((_, last)), Some((first, _))) => first > last,
        _ => false,
    }) && ends.iter().all(Option::is_some)
}

#[cfg(test)]
mod tests {
    use super::super::line::{fit_line, jitter};
    use super::super::messy_stamps;
    use super::*;
    use crate::ingest::uniform;

    #[test]
    fn rounding_without_libm_is_round() {
        // Halves either side of zero, the last values below a half, the
        // integers past 2^52 and 2^63, the infinities and NaN.
        let mut xs = vec![
            0.5,
            -0.5,
            1.5,
            -2.5,
            0.49999999999999994,
            -0.49999999999999994,
            4503599627370495.5,
            4503599627370497.0,
            9.223372036854775e18,
            9.3e18,
            -9.3e18,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            -0.0,
        ];
        let mut s: u64 = 0x2545F4914F6CDD1D;
        for i in 0..200_000 {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            let u = (s >> 11) as f64 / (1u64 << 53) as f64;
            xs.push(match i % 3 {
                0 => (u - 0.5) * 2e6,
                // Exact halves.
                1 => ((s >> 40) as f64 - 8e6) + 0.5,
                _ => f64::from_bits(s),
            });
        }
        for x in xs {
            assert_eq!(round_to_i64(x), x.round() as i64, "{x:e}");
        }
    }

    /// The indices by steps, one span or many, are the running sum of the
    /// rounded steps taken in order.
    #[test]
    fn index_by_steps_is_the_running_sum() {
        for (n, seed) in [(2, 1), (1000, 2), (300_001, 3)] {
            let s = messy_stamps(n, 1e-3, seed);
            for dt0 in [0.005, 0.0049, 0.0123] {
                let two = first_step_of_two(dt0);
                let mut want = vec![0i64];
                for w in s.windows(2) {
                    let d = w[1] - w[0];
                    let step = if d < two {
                        1
                    } else {
                        round_to_i64(d / dt0).max(1)
                    };
                    want.push(want[want.len() - 1] + step);
                }
                assert_eq!(index_by_steps(&s, dt0), want, "{n} rows, {dt0}");
            }
        }
    }

    /// The parallel check says "as before" exactly where re-rounding in
    /// order leaves every index: on indices that round alike, on one
    /// index moved, and where rounding is pushed on by the one before
    /// across the spans' boundaries (a repeated stamp on each).
    #[test]
    fn rounds_as_before_where_rounding_in_order_does() {
        let in_order = |s: &[f64], k: &[i64], new: &dyn Fn(f64) -> i64| {
            let mut prev = i64::MIN;
            s.iter().zip(k).enumerate().all(|(i, (&x, &ki))| {
                let n = if i == 0 { new(x) } else { new(x).max(prev + 1) };
                prev = n;
                n == ki
            })
        };
        let n = 300_001;
        let mut s: Vec<f64> = (0..n).map(|i| i as f64 * 0.005).collect();
        let new = |x: f64| round_to_i64(x / 0.005);
        let k: Vec<i64> = (0..n as i64).collect();
        assert!(rounds_as_before(&s, &k, new) && in_order(&s, &k, &new));
        let mut moved = k.clone();
        moved[n / 2] += 1;
        assert!(!rounds_as_before(&s, &moved, new) && !in_order(&s, &moved, &new));
        // Each span's first stamp repeats the one before: in order it is
        // pushed to the next index, which the spans cannot see.
        for r in spans(n).iter().skip(1) {
            s[r.start] = s[r.start - 1];
        }
        let pushed: Vec<i64> = {
            let mut prev = i64::MIN;
            s.iter()
                .enumerate()
                .map(|(i, &x)| {
                    prev = if i == 0 { new(x) } else { new(x).max(prev + 1) };
                    prev
                })
                .collect()
        };
        assert!(in_order(&s, &pushed, &new));
        assert!(!rounds_as_before(&s, &pushed, new));
        // The indices each span gives from its own first stamp: alike
        // within every span, and only the spans' boundaries (a first index
        // not above the last before it) tell them from rounding in order.
        let by_span: Vec<i64> = {
            let mut k = pushed.clone();
            for r in spans(n).iter().skip(1) {
                k[r.start] = new(s[r.start]);
            }
            k
        };
        assert!(spans(n).len() > 1 && by_span != pushed);
        assert!(!in_order(&s, &by_span, &new));
        assert!(!rounds_as_before(&s, &by_span, new));
    }

    #[test]
    fn index_with_gap_and_jitter() {
        let mut s = Vec::new();
        for k in 0..1000i64 {
            if k == 500 {
                continue;
            }
            let jitter = ((k * 7919) % 11) as f64 * 1e-4 - 5e-4;
            s.push(0.005 * k as f64 + jitter);
        }
        let k = sample_index(&s);
        assert_eq!(k[499], 499);
        assert_eq!(k[500], 501);
        assert_eq!(*k.last().unwrap(), 999);
    }

    #[test]
    fn index_coarse_clock() {
        // 217 Hz sampled, stamped at 0.01 s resolution.
        let s: Vec<f64> = (0..2000)
            .map(|k| ((k as f64 / 217.0) * 100.0).floor() / 100.0)
            .collect();
        let k = sample_index(&s);
        assert_eq!(k, (0..2000).collect::<Vec<i64>>());
        let (_, b) = fit_line(&k, &s);
        assert!((1.0 / b - 217.0).abs() < 0.5, "{}", 1.0 / b);
    }

    /// The neighbours of a double, the values std's `next_up` and
    /// `next_down` give, across zero, subnormals and the largest values.
    #[test]
    fn next_doubles() {
        assert_eq!(next_up(1.0), 1.0 + f64::EPSILON);
        assert_eq!(next_down(1.0), 1.0 - f64::EPSILON / 2.0);
        assert_eq!(next_up(0.0).to_bits(), 1);
        assert_eq!(next_up(-0.0).to_bits(), 1);
        assert_eq!(next_down(0.0), -f64::from_bits(1));
        assert_eq!(next_up(-f64::from_bits(1)).to_bits(), (-0.0f64).to_bits());
        assert_eq!(next_up(f64::MAX), f64::INFINITY);
        assert_eq!(next_down(-f64::MAX), f64::NEG_INFINITY);
        assert_eq!(next_up(f64::INFINITY), f64::INFINITY);
        assert_eq!(next_down(f64::NEG_INFINITY), f64::NEG_INFINITY);
        assert!(next_up(f64::NAN).is_nan());
        assert_eq!(next_up(-1.5), -1.5 + f64::EPSILON);
    }

    /// On stamps whose every step is one sample the index is `0..n`, kept
    /// as such, with the line and jitter that [`refit`] gives on the list,
    /// bit for bit: on clocks from seconds to epoch seconds, jitter from
    /// none to a fifth of a period, logs of several spans; and where the
    /// first round does not rest on the largest distance (a drifting
    /// clock's ends near half a period off) or a step counts as two, the
    /// list is made as before.
    #[test]
    fn a_steady_clock_is_indexed_without_a_list_as_refit_indexes_it() {
        let mut next = uniform(9);
        let (mut iota, mut listed) = (0, 0);
        for case in 0..48 {
            let b = [0.005, 1.0, 1e-3, 0.04][case % 4];
            let t0 = [0.0, 12.5, 1.7e9, -3.0][(case / 4) % 4];
            let amp = [0.0, 0.01, 0.2, 0.3][(case / 16 + case) % 4];
            let drift = if case % 6 == 5 { 0.7 } else { 0.0 };
            let gap = case % 9 == 8;
            let n = if case % 7 == 0 {
                300_000
            } else {
                500 + case * 41
            };
            let half = n as f64 / 2.0;
            let s: Vec<f64> = (0..n)
                .map(|i| {
                    let at = i as f64 + if gap && i > n / 2 { 3.0 } else { 0.0 };
                    let bend = drift * ((i as f64 - half) / half).powi(2);
                    t0 + b * (at + bend + amp * (2.0 * next() - 1.0))
                })
                .collect();
            let (k, fit) = indexed(&s, None);
            let mut want_k = index_by_steps(&s, positive_steps(&s)[1]);
            let want = refit(&s, &mut want_k);
            let bits = |f: Option<Fitted>| {
                f.map(|f| {
                    (
                        f.a.to_bits(),
                        f.b.to_bits(),
                        f.jitter.map(|j| j.map(f64::to_bits)),
                    )
                })
            };
            assert_eq!(bits(fit), bits(want), "case {case}");
            match k {
                SampleIndex::Iota(m) => {
                    assert_eq!((0..m as i64).collect::<Vec<_>>(), want_k, "case {case}");
                    iota += 1;
                }
                SampleIndex::List(k) => {
                    assert_eq!(k, want_k, "case {case}");
                    listed += 1;
                }
            }
        }
        assert!(
            iota >= 20 && listed >= 8,
            "{iota} without a list, {listed} listed"
        );
    }

    /// [`refit`] as it was before its first round could rest on the
    /// jitter's largest distance or any round on the check that rounds in
    /// spans: every round re-rounds in order.
    fn refit_rounding_every_round(s: &[f64], k: &mut [i64]) -> Option<(f64, f64)> {
        for _ in 0..3 {
            let (a, b) = fit_line(k, s);
            if b.is_nan() || b <= 0.0 {
                return None;
            }
            if !reround(s, k, (a, b)) {
                return Some((a, b));
            }
        }
        None
    }

    /// On clocks from seconds to epoch milliseconds (up to 1.7e15
    /// periods), with dropped rows, jitter from none to 0.6 of a period,
    /// and a clock whose rate drifts so that its ends lie 0.47 to 0.63 of a
    /// period off the line through it (rounding moves them where the fit
    /// is worse than 0.5 there), some logs of several spans: the same line
    /// and indices, bit for bit, as when every round re-rounds, the jitter
    /// where it comes with the line the same as [`jitter`]'s, and both ways
    /// (resting on the largest distance, and re-rounding) taken.
    #[test]
    fn refit_resting_on_the_largest_distance_changes_nothing() {
        let mut next = uniform(21);
        let (mut rested, mut rounded) = (0, 0);
        for case in 0..120 {
            let b = [0.005, 1.0, 5.0, 1e-3, 0.04][case % 5];
            let t0 = [0.0, 12.5, 1.7e9, 1.7e12, -3.0][(case / 5) % 5];
            let amp = [0.0, 0.01, 0.2, 0.44, 0.47, 0.52, 0.6][(case / 25 + case) % 7];
            // Some of several spans of the pool.
            let n = if case % 11 == 0 {
                300_000
            } else {
                300 + case * 37
            };
            // A parabola's best line leaves its ends 2/3 of its height off.
            let drift = if case % 4 == 3 {
                0.7 + 0.25 * next()
            } else {
                0.0
            };
            let half = n as f64 / 2.0;
            let mut idx = 0i64;
            let s: Vec<f64> = (0..n)
                .map(|i| {
                    idx += if next() < 0.02 {
                        2 + (next() * 5.0) as i64
                    } else {
                        1
                    };
                    let bend = drift * ((i as f64 - half) / half).powi(2);
                    t0 + b * (idx as f64 + bend + amp * (2.0 * next() - 1.0))
                })
                .collect();
            let mut k = index_by_steps(&s, b);
            let mut want_k = k.clone();
            let want = refit_rounding_every_round(&s, &mut want_k);
            let got = refit(&s, &mut k);
            assert_eq!(k, want_k, "case {case}");
            let bits = |(a, b): (f64, f64)| (a.to_bits(), b.to_bits());
            assert_eq!(got.map(|f| bits((f.a, f.b))), want.map(bits), "case {case}");
            match got {
                Some(Fitted {
                    a,
                    b,
                    jitter: Some(j),
                }) => {
                    rested += 1;
                    let want = jitter(&s, &k, a, b).map(f64::to_bits);
                    assert_eq!(j.map(f64::to_bits), want, "case {case}");
                }
                _ => rounded += 1,
            }
        }
        assert!(
            rested > 25 && rounded > 20,
            "{rested} rested, {rounded} re-rounded"
        );
    }

    /// The quotient rounded from the product is the divided one: on
    /// random stamps, and an ulp or two either side of the half-integers.
    #[test]
    fn rounded_quotient_is_the_divided_one() {
        let mut next = uniform(9);
        let mut near = 0;
        for _ in 0..200_000 {
            let b = 10f64.powf(-6.0 + 8.0 * next());
            let inv = 1.0 / b;
            let k = (next() * 4e6) as i64 - 1_000_000;
            let mut x = (k as f64 + 0.5) * b;
            for _ in 0..(next() * 4.0) as usize {
                x = if next() < 0.5 {
                    next_up(x)
                } else {
                    next_down(x)
                };
            }
            for x in [
                x,
                next_up(x),
                next_down(x),
                b * k as f64 * (1.0 + 1e-9 * next()),
            ] {
                let want = round_to_i64(x / b);
                near += usize::from(x * inv != x / b);
                assert_eq!(rounded_quotient(x, b, inv), want, "{x} / {b}");
            }
        }
        assert!(near > 1000, "{near}");
        for x in [
            f64::NAN,
            f64::INFINITY,
            -f64::INFINITY,
            1e300,
            -1e300,
            0.0,
            -0.0,
        ] {
            assert_eq!(
                rounded_quotient(x, 3e-3, 1.0 / 3e-3),
                round_to_i64(x / 3e-3)
            );
        }
    }

    /// The boundary step counts steps exactly as the division does: at
    /// it, an ulp either side, and over random periods and steps.
    #[test]
    fn steps_below_the_boundary_are_one_sample() {
        let mut next = uniform(5);
        let by_division = |d: f64, dt0: f64| round_to_i64(d / dt0).max(1);
        for _ in 0..20_000 {
            let dt0 = 10f64.powf(-7.0 + 10.0 * next());
            let two = first_step_of_two(dt0);
            assert!(two.is_finite(), "{dt0}");
            assert_eq!(by_division(two, dt0), 2, "{dt0}");
            assert_eq!(by_division(next_down(two), dt0), 1, "{dt0}");
            for _ in 0..20 {
                let d = dt0 * 4.0 * (next() - 0.25);
                assert_eq!(d >= two, by_division(d, dt0) >= 2, "{d} / {dt0}");
            }
        }
        assert_eq!(first_step_of_two(f64::MAX), f64::NEG_INFINITY);
    }
}
