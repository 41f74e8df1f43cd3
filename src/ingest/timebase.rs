//! One uniform time base for a log (docs/model.md §7.2).
//!
//! A clock column is chosen (device `millis`/`micros` first, then PLX-DAQ
//! `TIMER`, then a seconds column, then ISO-8601 stamps; a 1 s time-of-day
//! column only ever estimates a rate). Its stamps are repaired (a `ROW,SET`
//! ring buffer is put back in time order, a millis rollover or device reset
//! is unwrapped, duplicated rows are dropped), each row gets an integer
//! sample index `k` (a dropped row shows as a double step), and the times are
//! the least-squares line `t = a + b·k`. Raw stamps are never trusted one by
//! one: a millis stamp is quantised to 1 ms, which on a 6 g tone at 17.5 Hz
//! is broadband error that double integration amplifies.
//!
//! Where the log has both a device clock and TIMER, the index comes from the
//! device clock and the scale from TIMER: the PC's clock keeps better time
//! than the Arduino's resonator, whose rate error is reported in ppm.
//!
//! Dropped rows are filled from a local model of each channel: a
//! least-squares fit of an offset and the 1×–3× harmonics of the tone's
//! local frequency (searched from 0.2 to 1.1 times the channel's dominant
//! frequency, for a run-up) to the neighbouring samples (linear interpolation at
//! 100 Hz would put an impulse of up to the tone's amplitude into the
//! acceleration).

use std::path::Path;

use rayon::prelude::*;

use super::columns::{ColumnSpec, Role, TimeKind};
use super::quantile::{quantiles, span_size, spans, step_quantiles};
use super::{IngestError, IngestOptions, TimeBaseInfo};
use crate::error::Shown;
use crate::processing::ProcessingLog;

/// 2^32 ms: where an Arduino `millis()` rolls over, in seconds.
const MILLIS_WRAP_S: f64 = 4_294_967.296;

/// The median positive step of `s`.
pub(super) fn median_positive_step(s: &[f64]) -> f64 {
    step_quantiles(s, |d| d > 0.0, [0.5])[0]
}

/// Least-squares line `s = a + b·k`.
pub fn fit_line(k: &[i64], s: &[f64]) -> (f64, f64) {
    fit_line_with_sum(k, s, index_sum(k))
}

/// [`fit_line`] of indices that start at 0 and rise by at least one: `Σk`
/// without a read where they are `0..n` (the last is n − 1) and the sum
/// `n(n − 1)/2` is below 2^53, so that it is what [`index_sum`] gives.
fn fit_rising_line(k: &[i64], s: &[f64]) -> (f64, f64) {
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
fn iota_sum(n: usize) -> f64 {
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
fn fit_indices(k: impl Iterator<Item = i64>, n: usize, s: &[f64], sum_k: f64) -> (f64, f64) {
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
enum SampleIndex {
    /// Row `i` is sample `i`, `n` rows.
    Iota(usize),
    /// Each row's index.
    List(Vec<i64>),
}

impl SampleIndex {
    fn len(&self) -> usize {
        match self {
            Self::Iota(n) => *n,
            Self::List(k) => k.len(),
        }
    }
    fn last(&self) -> Option<i64> {
        match self {
            Self::Iota(n) => n.checked_sub(1).map(|l| l as i64),
            Self::List(k) => k.last().copied(),
        }
    }
    /// The indices as a list, made where they are `0..n`.
    fn list(&mut self) -> &[i64] {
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

/// The 2 % and 50 % quantiles of a clock's positive steps: its quantum
/// and, on a clock that resolves single samples, its period.
type PositiveSteps = [f64; 2];

/// The [`PositiveSteps`] of the stamps `s`.
fn positive_steps(s: &[f64]) -> PositiveSteps {
    step_quantiles(s, |d| d > 0.0, [0.02, 0.5])
}

/// A line `s = a + b·k` fitted to the stamps, and the stamps' jitter about
/// it (p50 and p99, ms) where it was found on the way.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Fitted {
    a: f64,
    b: f64,
    jitter: Option<[f64; 2]>,
}

/// [`sample_index`], with the line fitted to the indices where the last
/// refit already gave it (it left every index as it was); `steps` are the
/// stamps' [`PositiveSteps`] where they are known.
fn indexed(s: &[f64], steps: Option<PositiveSteps>) -> (SampleIndex, Option<Fitted>) {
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

/// How many steps of `s` (each stamp and the one after it) are `counted`,
/// read in the pool's spans (an integer sum: any split gives the same).
fn count_steps(s: &[f64], counted: impl Fn(f64, f64) -> bool + Sync) -> usize {
    spans(s.len().saturating_sub(1))
        .into_par_iter()
        .map(|r| r.filter(|&i| counted(s[i], s[i + 1])).count())
        .sum()
}

/// The rows `i` whose stamp is below the one before, ascending.
fn backward_steps(s: &[f64]) -> Vec<usize> {
    let found: Vec<Vec<usize>> = spans(s.len().saturating_sub(1))
        .into_par_iter()
        .map(|r| r.map(|i| i + 1).filter(|&i| s[i] < s[i - 1]).collect())
        .collect();
    found.concat()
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

/// Rows in time order: split at backward steps; segments that chain in time
/// (a PLX-DAQ ring buffer) are sorted; overlapping ones (a device reset, or
/// a millis rollover) are unwrapped. Returns (the row order where it is
/// not the file's, stamps, reordered rows, resets).
fn order_rows(
    s: Vec<f64>,
    millis: bool,
    log: &mut ProcessingLog,
) -> (Option<Vec<usize>>, Vec<f64>, usize, usize) {
    let n = s.len();
    let mut bounds = vec![0];
    bounds.extend(backward_steps(&s));
    bounds.push(n);
    let segs: Vec<(usize, usize)> = bounds.windows(2).map(|w| (w[0], w[1])).collect();
    if segs.len() == 1 {
        return (None, s, 0, 0);
    }
    let mut by_start = segs.clone();
    by_start.sort_by(|a, b| s[a.0].total_cmp(&s[b.0]));
    // A ring buffer's segments join seamlessly in time (the next one starts
    // about one sample period after the previous one ends); after a device
    // reset they do not.
    let dt = median_positive_step(&s);
    let chains = by_start.windows(2).all(|w| {
        let gap = s[w[1].0] - s[w[0].1 - 1];
        gap > 0.0 && gap <= 10.0 * dt
    });
    if chains {
        let order: Vec<usize> = by_start.iter().flat_map(|&(a, b)| a..b).collect();
        let moved = order.iter().enumerate().filter(|(i, r)| i != *r).count();
        let stamps = order.iter().map(|&i| s[i]).collect();
        log.repair(
            "ingest",
            format!(
                "reordered {moved} rows by time: the log is a PLX-DAQ ROW,SET ring buffer ({} segments in file order)",
                segs.len()
            ),
        );
        return (Some(order), stamps, moved, 0);
    }
    // Unwrap: each later segment continues after the previous one.
    let mut stamps = s.to_vec();
    let mut resets = 0;
    for w in segs.windows(2) {
        let (prev, cur) = (w[0], w[1]);
        let last = stamps[prev.1 - 1];
        let first_raw = s[cur.0];
        let shift = if millis && last > MILLIS_WRAP_S * 0.99 && first_raw < MILLIS_WRAP_S * 0.01 {
            log.repair(
                "ingest",
                format!("unwrapped a millis() rollover at row {}", cur.0 + 1),
            );
            MILLIS_WRAP_S
        } else {
            let seg = &s[prev.0..prev.1];
            let dt = if seg.len() > 1 {
                (seg[seg.len() - 1] - seg[0]) / (seg.len() - 1) as f64
            } else {
                0.0
            };
            resets += 1;
            log.warn(
                "ingest",
                format!(
                    "the clock stepped back from {last:.3} s to {first_raw:.3} s at data row {}: taken as a device reset, and the later rows are appended one sample period after the earlier",
                    cur.0 + 1
                ),
            );
            last + dt - first_raw
        };
        for v in &mut stamps[cur.0..cur.1] {
            *v += shift;
        }
    }
    (None, stamps, 0, resets)
}

/// The longest gap filled from the local model: longer ones are an
/// interrupted log, closed up to one sample period and reported.
pub const MAX_FILL_S: f64 = 1.0;

/// Close forward jumps of more than `max(MAX_FILL_S, 100 periods)`: the
/// later stamps are moved back to one sample period after the earlier ones.
/// A logger that stopped for minutes did not drop millions of rows, and
/// filling them would invent data (and memory). Returns how many were
/// closed, and the stamps' [`PositiveSteps`] where none was (a closed gap
/// changes a step).
fn close_long_gaps(stamps: &mut [f64], log: &mut ProcessingLog) -> (usize, Option<PositiveSteps>) {
    let n = stamps.len();
    if n < 3 {
        return (0, None);
    }
    let steps = positive_steps(stamps);
    let dt = steps[1];
    if dt.is_nan() || dt <= 0.0 {
        return (0, Some(steps));
    }
    let limit = MAX_FILL_S.max(100.0 * dt);
    // Before the first long gap nothing moves.
    let first = spans(n - 1).into_par_iter().find_map_first(|r| {
        r.map(|i| i + 1)
            .find(|&i| stamps[i] - stamps[i - 1] > limit)
    });
    let Some(first) = first else {
        return (0, Some(steps));
    };
    let mut closed = 0;
    let mut shift = 0.0;
    for i in first..n {
        // stamps[i - 1] is already moved; stamps[i] not yet.
        let d = stamps[i] - shift - stamps[i - 1];
        if d > limit {
            closed += 1;
            log.warn(
                "ingest",
                format!(
                    "the log was interrupted at data row {}: the clock jumps {d:.3} s ahead ({:.0} sample periods); the gap is closed to one period, not filled",
                    i + 1,
                    d / dt
                ),
            );
            shift += d - dt;
        }
        if shift != 0.0 {
            stamps[i] -= shift;
        }
    }
    (closed, (closed == 0).then_some(steps))
}

/// Fill missing samples `k` of `x` (known at `known_k`) on the grid 0..len.
fn fill_gaps(
    known_k: &[i64],
    x: &[f64],
    len: usize,
    f1_cycles_per_sample: Option<f64>,
) -> Vec<f64> {
    let mut out = vec![f64::NAN; len];
    for (&k, &v) in known_k.iter().zip(x) {
        out[k as usize] = v;
    }
    let mut i = 0;
    let mut pos = 0usize; // index into known_k of the first known sample after the gap
    while i < len {
        if !out[i].is_nan() {
            i += 1;
            continue;
        }
        let start = i;
        while i < len && out[i].is_nan() {
            i += 1;
        }
        let end = i; // [start, end) missing
        while pos < known_k.len() && (known_k[pos] as usize) < end {
            pos += 1;
        }
        let after = pos; // first known at or after end
        let before = after.saturating_sub(1); // last known before start
        let filled = f1_cycles_per_sample
            .and_then(|f| harmonic_fill(known_k, x, before, after, start, end, f));
        match filled {
            Some(vals) => out[start..end].copy_from_slice(&vals),
            None => {
                let (k0, v0) = (known_k[before] as f64, x[before]);
                let (k1, v1) = if after < known_k.len() {
                    (known_k[after] as f64, x[after])
                } else {
                    (k0 + 1.0, v0)
                };
                for (j, o) in out[start..end].iter_mut().enumerate() {
                    let kk = (start + j) as f64;
                    *o = v0 + (v1 - v0) * (kk - k0) / (k1 - k0);
                }
            }
        }
    }
    out
}

/// The known samples `lo..hi` around a gap, and the gap `[start, end)`.
struct Neighbourhood<'a> {
    k: &'a [i64],
    x: &'a [f64],
    lo: usize,
    hi: usize,
    start: usize,
    end: usize,
}

impl Neighbourhood<'_> {
    /// The least-squares fit of an offset and `harmonics` (cycles per
    /// sample) to the known samples: the coefficients and the residual sum
    /// of squares; `None` when under-determined.
    fn fit(&self, harmonics: &[f64]) -> Option<(nalgebra::DVector<f64>, f64)> {
        let p = 1 + 2 * harmonics.len();
        if self.hi - self.lo < 2 * p {
            return None;
        }
        let mut ata = nalgebra::DMatrix::<f64>::zeros(p, p);
        let mut atb = nalgebra::DVector::<f64>::zeros(p);
        let mut r = vec![0.0; p];
        let mut xx = 0.0;
        for idx in self.lo..self.hi {
            self.row(harmonics, self.k[idx] as f64, &mut r);
            let x = self.x[idx];
            xx += x * x;
            for a in 0..p {
                atb[a] += r[a] * x;
                for b in a..p {
                    ata[(a, b)] += r[a] * r[b];
                }
            }
        }
        for a in 0..p {
            for b in 0..a {
                ata[(a, b)] = ata[(b, a)];
            }
        }
        let coef = ata.cholesky()?.solve(&atb);
        // The least-squares residual: Σx² − cᵀAᵀx.
        let rss = (xx - coef.dot(&atb)).max(0.0);
        Some((coef, rss))
    }

    /// One row of the design: 1, then `cos`, `sin` of each harmonic, the
    /// harmonics `h·f` by angle multiplication from the first (they are the
    /// 1×, 2×, 3× of one tone).
    fn row(&self, harmonics: &[f64], k: f64, out: &mut [f64]) {
        out[0] = 1.0;
        let Some(&f) = harmonics.first() else {
            return;
        };
        let (s1, c1) = (2.0 * std::f64::consts::PI * f * (k - self.start as f64)).sin_cos();
        let (mut s, mut c) = (s1, c1);
        for j in 0..harmonics.len() {
            out[1 + 2 * j] = c;
            out[2 + 2 * j] = s;
            (s, c) = (s * c1 + c * s1, c * c1 - s * s1);
        }
    }

    /// The neighbourhood of two periods of `f` (cycles per sample) each
    /// side, at least 7 samples, at most 400.
    fn around(&self, f: f64, before: usize, after: usize) -> Self {
        let side = ((2.0 / f).ceil() as usize).clamp(7, 400);
        Neighbourhood {
            lo: (before + 1).saturating_sub(side),
            hi: (after + side).min(self.k.len()),
            ..*self
        }
    }

    /// The part of the neighbourhood's variance one harmonic of `f` leaves
    /// unexplained.
    fn unexplained(&self, f: f64) -> f64 {
        let n = (self.hi - self.lo) as f64;
        let xs = &self.x[self.lo..self.hi];
        let mean = xs.iter().sum::<f64>() / n;
        let var: f64 = xs.iter().map(|v| (v - mean).powi(2)).sum();
        self.fit(&[f])
            .map_or(f64::INFINITY, |(_, r)| r / var.max(1e-300))
    }
}

impl Clone for Neighbourhood<'_> {
    fn clone(&self) -> Self {
        *self
    }
}

impl Copy for Neighbourhood<'_> {}

/// The tone's local frequency near a gap: of 0.2–1.1 times the channel's
/// dominant `f` (a run-up's tone is slower than the plateau's), the one
/// whose single harmonic explains most of two of its periods each side: a
/// grid of 0.05·f, then of 0.005·f about its best.
fn local_frequency(hood: &Neighbourhood, f: f64, before: usize, after: usize) -> f64 {
    let best_of = |grid: &[f64]| -> f64 {
        grid.iter()
            .map(|&g| (g, hood.around(g, before, after).unexplained(g)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map_or(f, |(g, _)| g)
    };
    let coarse: Vec<f64> = (0..=18).map(|i| f * (0.2 + 0.05 * i as f64)).collect();
    let g = best_of(&coarse);
    let fine: Vec<f64> = (-10..=10).map(|i| g + f * 0.005 * i as f64).collect();
    best_of(&fine)
}

/// Least-squares fit of an offset and harmonics 1..=3 of the tone's local
/// frequency (near `f`, cycles per sample) to the known samples around a
/// gap; `None` when under-determined.
fn harmonic_fill(
    known_k: &[i64],
    x: &[f64],
    before: usize,
    after: usize,
    start: usize,
    end: usize,
    f: f64,
) -> Option<Vec<f64>> {
    if after == 0 || f <= 0.0 {
        return None;
    }
    let gap = Neighbourhood {
        k: known_k,
        x,
        lo: 0,
        hi: 0,
        start,
        end,
    };
    let f_local = local_frequency(&gap, f, before, after);
    let hood = gap.around(f_local, before, after);
    let harmonics: Vec<f64> = (1..=3)
        .map(|h| h as f64 * f_local)
        .filter(|&hf| hf < 0.45)
        .collect();
    if harmonics.is_empty() {
        return None;
    }
    let (coef, _) = hood.fit(&harmonics)?;
    let mut r = vec![0.0; coef.len()];
    Some(
        (hood.start..hood.end)
            .map(|k| {
                hood.row(&harmonics, k as f64, &mut r);
                r.iter().zip(coef.iter()).map(|(a, b)| a * b).sum()
            })
            .collect(),
    )
}

/// The time base, every column on it, and the time-base statistics.
pub type OnGrid = (Vec<f64>, Vec<Vec<f64>>, TimeBaseInfo);

/// The clock columns of a log.
struct Clocks {
    /// The sample clock: device `millis`/`micros` first, then PLX-DAQ
    /// `TIMER`, then a seconds column, then ISO-8601 stamps.
    clock: Option<(TimeKind, usize)>,
    /// PLX-DAQ `TIMER`, for the scale beside a device clock.
    timer: Option<usize>,
    /// A 1 s time-of-day column, which only ever estimates a rate.
    tod: Option<usize>,
}

/// Find the sample clock, TIMER and time-of-day columns among `cols`.
fn find_clocks(cols: &[ColumnSpec]) -> Clocks {
    let find = |kind: TimeKind| cols.iter().position(|c| c.role == Role::Time(kind));
    let clock = [
        TimeKind::Millis,
        TimeKind::Micros,
        TimeKind::Timer,
        TimeKind::Seconds,
        TimeKind::Iso,
    ]
    .into_iter()
    .find_map(|k| find(k).map(|i| (k, i)));
    Clocks {
        clock,
        timer: find(TimeKind::Timer),
        tod: find(TimeKind::TimeOfDay),
    }
}

/// A warning for each column given a clock's role (by the column roles,
/// not by detection) that the time base does not read: neither the sample
/// clock `clock` nor the TIMER scale `timer`.
fn unused_given_clocks(
    cols: &[ColumnSpec],
    clock: usize,
    timer: Option<usize>,
    log: &mut ProcessingLog,
) {
    for (i, c) in cols.iter().enumerate() {
        if matches!(c.role, Role::Time(_)) && c.source == "given" && i != clock && Some(i) != timer
        {
            log.warn(
                "ingest",
                format!(
                    "column '{}' was given the role {}, but the times come from '{}': it is not used",
                    c.name,
                    c.role.name(),
                    cols[clock].name
                ),
            );
        }
    }
}

/// Time-base statistics before anything is known: no source, no repairs.
fn empty_info() -> TimeBaseInfo {
    TimeBaseInfo {
        source: "none".into(),
        sample_rate_hz: None,
        duration_s: None,
        jitter_ms: None,
        gaps: Vec::new(),
        filled_rows: 0,
        filled_cells: 0,
        reordered_rows: 0,
        duplicate_rows: 0,
        stray_stamps: 0,
        resampled: false,
        resets: 0,
    }
}

/// Build the time base and put every column on it.
pub fn build(
    path: &Path,
    cols: &[ColumnSpec],
    mut data: Vec<Vec<f64>>,
    rows: usize,
    opts: &IngestOptions,
    log: &mut ProcessingLog,
) -> Result<OnGrid, IngestError> {
    let n = rows;
    let clocks = find_clocks(cols);
    let Some((kind, ci)) = clocks.clock else {
        // No sample clock.
        return build_without_clock(path, cols, data, n, clocks.tod, opts, log);
    };
    if let Some(r) = opts.rate_hz {
        log.warn(
            "ingest",
            format!(
                "a sample rate of {} Hz was given, but the log has a clock ('{}'): the times come from the clock and the rate given is not used",
                Shown(r),
                cols[ci].name
            ),
        );
    }
    unused_given_clocks(cols, ci, clocks.timer, log);
    let mut info = empty_info();
    let unstamped = drop_unstamped(cols, &mut data, ci, n, log);
    let n = n - unstamped;
    if n < 2 {
        return Err(IngestError::TimeBase {
            path: path.to_path_buf(),
            detail: format!(
                "the clock column '{}' has fewer than two stamps",
                cols[ci].name
            ),
        });
    }
    // Dropping a duplicate (a zero step) leaves the positive steps as they were.
    let (stamps, steps) = order_in_time(&mut data, kind, ci, n, &mut info, log);
    let Deduped {
        stamps,
        dup_stamps,
        dups,
    } = drop_duplicates(&mut data, stamps, n, &mut info, log);
    let m = stamps.len();
    if m < 2 || stamps[m - 1] <= stamps[0] {
        return Err(IngestError::TimeBase {
            path: path.to_path_buf(),
            detail: format!(
                "the clock column '{}' does not advance (first {}, last {}); expected increasing times",
                cols[ci].name, stamps[0], stamps[m - 1]
            ),
        });
    }
    if dup_stamps - dups > 0 {
        log.repair(
            "ingest",
            format!(
                "{} repeated stamp(s) in '{}' (a clock coarser than the sample period); times refit from the sample index",
                dup_stamps - dups,
                cols[ci].name
            ),
        );
    }
    let line = fit_time_line(cols, &data, (&stamps, steps), (kind, ci), clocks.timer, log);
    let (b, jit) = line.device;
    if let Some(why) = super::resample::irregular(kind, &stamps, jit[0] * 1e-3, b) {
        log.detect("ingest", why);
        let source = format!("{} ('{}')", kind_name(kind), cols[ci].name);
        let q = super::resample::resolution(kind, &stamps);
        return Ok(super::resample::resample(
            cols,
            data,
            &stamps,
            (source, jit),
            (info, q),
            log,
        ));
    }
    Ok(onto_grid(cols, (data, stamps), line, kind, opts, info, log))
}

/// The time base of a log without a sample clock: the rate as given, or
/// estimated from a time-of-day column, or unknown (times are row numbers).
fn build_without_clock(
    path: &Path,
    cols: &[ColumnSpec],
    mut data: Vec<Vec<f64>>,
    n: usize,
    tod: Option<usize>,
    opts: &IngestOptions,
    log: &mut ProcessingLog,
) -> Result<OnGrid, IngestError> {
    let mut info = empty_info();
    let rate = rate_without_clock(cols, &data, tod, opts, &mut info, log);
    let fs = rate.filter(|r| *r > 0.0 && r.is_finite());
    if let Some(r) = rate {
        if !(r > 0.0 && r.is_finite()) {
            return Err(IngestError::TimeBase {
                path: path.to_path_buf(),
                detail: format!("sample rate {r} Hz: expected a positive finite rate"),
            });
        }
    }
    let time: Vec<f64> = (0..n)
        .map(|i| fs.map_or(i as f64, |r| i as f64 / r))
        .collect();
    info.sample_rate_hz = fs;
    info.duration_s = fs.map(|r| (n - 1) as f64 / r);
    fill_columns(
        cols,
        &mut data,
        &mut SampleIndex::Iota(n),
        n,
        fs.unwrap_or(1.0),
        opts,
        &mut info,
        log,
    );
    Ok((time, data, info))
}

/// The sample rate of a log without a clock: as given, else estimated from
/// the time-of-day column `tod`, else `None`; the source goes into `info`.
fn rate_without_clock(
    cols: &[ColumnSpec],
    data: &[Vec<f64>],
    tod: Option<usize>,
    opts: &IngestOptions,
    info: &mut TimeBaseInfo,
    log: &mut ProcessingLog,
) -> Option<f64> {
    match (opts.rate_hz, tod) {
        (Some(r), _) => {
            info.source = "none (rate given)".into();
            log.detect(
                "ingest",
                format!("no clock column; sample rate {r} Hz as given"),
            );
            Some(r)
        }
        (None, Some(ti)) => {
            let est = rate_from_time_of_day(&data[ti]);
            if let Some(r) = est {
                info.source = format!("estimated from the time-of-day column '{}'", cols[ti].name);
                log.estimate(
                    "ingest",
                    format!("sample rate {r:.3} Hz, estimated from rows per second of the 1 s time-of-day column"),
                );
                log.warn(
                    "ingest",
                    format!(
                        "NO SAMPLE CLOCK: the rate {r:.3} Hz is an estimate from a 1 s time-of-day column and may be off by a few percent; give the sample rate for exact times"
                    ),
                );
            } else {
                log.warn(
                    "ingest",
                    format!(
                        "the time-of-day column '{}' does not advance through the log, so no rate comes from it: the sample rate is unknown (give it, or [sensor] sample_rate_hz in the config)",
                        cols[ti].name
                    ),
                );
            }
            est
        }
        (None, None) => {
            log.warn(
                "ingest",
                "no time column and no sample rate given: the sample rate is unknown (give it, or [sensor] sample_rate_hz in the config)",
            );
            None
        }
    }
}

/// Drop the rows without a stamp in clock column `ci` from every `n`-row
/// column (they cannot be placed in time); returns how many were dropped.
fn drop_unstamped(
    cols: &[ColumnSpec],
    data: &mut [Vec<f64>],
    ci: usize,
    n: usize,
    log: &mut ProcessingLog,
) -> usize {
    let unstamped = data[ci].iter().filter(|v| v.is_nan()).count();
    if unstamped > 0 {
        let keep: Vec<bool> = data[ci].iter().map(|v| !v.is_nan()).collect();
        for col in data.iter_mut() {
            if col.len() == n {
                let mut j = 0;
                col.retain(|_| {
                    j += 1;
                    keep[j - 1]
                });
            }
        }
        log.repair(
            "ingest",
            format!(
                "dropped {unstamped} row(s) with an empty '{}' stamp",
                cols[ci].name
            ),
        );
    }
    unstamped
}

/// The stamps of clock column `ci` in seconds and in time order (a ring
/// buffer sorted, a rollover or reset unwrapped, long gaps closed), with
/// the `n`-row columns of `data` put in the same order; and their
/// [`PositiveSteps`] where they were found on the final stamps.
fn order_in_time(
    data: &mut [Vec<f64>],
    kind: TimeKind,
    ci: usize,
    n: usize,
    info: &mut TimeBaseInfo,
    log: &mut ProcessingLog,
) -> (Vec<f64>, Option<PositiveSteps>) {
    let scale = match kind {
        TimeKind::Millis => 1e-3,
        TimeKind::Micros => 1e-6,
        _ => 1.0,
    };
    let origin = if kind == TimeKind::Iso {
        data[ci][0]
    } else {
        0.0
    };
    // The clock column becomes the stamps (times are not channels).
    let mut raw = std::mem::take(&mut data[ci]);
    if scale != 1.0 || origin != 0.0 {
        raw.iter_mut().for_each(|v| *v = (*v - origin) * scale);
    }
    info.stray_stamps = mend_stray_stamps(&mut raw, log);
    let (order, mut stamps, reordered, resets) = order_rows(raw, kind == TimeKind::Millis, log);
    let (interruptions, steps) = close_long_gaps(&mut stamps, log);
    info.reordered_rows = reordered;
    info.resets = resets + interruptions;
    if let Some(order) = order.filter(|_| reordered > 0) {
        for col in data.iter_mut() {
            if col.len() == n {
                *col = order.iter().map(|&i| col[i]).collect();
            }
        }
    }
    (stamps, steps)
}

/// Set each stray stamp of `s` (in seconds, in row order) midway between
/// its neighbours, and record them; how many there were. A stamp is stray
/// where it is back or equal to the one before it, or past the one after
/// it, while those two lie two sample periods apart (within half a
/// period, the period being the median positive step): one glitch of the
/// clock, which taken as it stands would be a device reset or a repeated
/// stamp and a gap, and rows made up to fill it. A reset, a ring buffer's
/// wrap, a dropped row and a duplicated row leave their neighbours
/// otherwise apart, and are left to the repairs after this one.
fn mend_stray_stamps(s: &mut [f64], log: &mut ProcessingLog) -> usize {
    let n = s.len();
    if n < 3 || count_steps(s, |before, after| after <= before) == 0 {
        return 0;
    }
    let period = median_positive_step(s);
    let stray = |s: &[f64], i: usize| {
        let (before, at, after) = (s[i - 1], s[i], s[i + 1]);
        ((after - before) - 2.0 * period).abs() <= 0.5 * period && (at <= before || at >= after)
    };
    let strays: Vec<usize> = (1..n - 1).filter(|&i| stray(s, i)).collect();
    let Some(&first) = strays.first() else {
        return 0;
    };
    let was = s[first];
    for &i in &strays {
        s[i] = 0.5 * (s[i - 1] + s[i + 1]);
    }
    log.repair(
        "ingest",
        format!(
            "{} stray stamp(s) set midway between their neighbours, which lie two sample periods apart (a clock glitch, not a reset or a gap); the first at data row {}: {} s between {} s and {} s",
            strays.len(),
            first + 1,
            Shown(was),
            Shown(s[first - 1]),
            Shown(s[first + 1])
        ),
    );
    strays.len()
}

/// The stamps left by [`drop_duplicates`], and what it counted.
struct Deduped {
    /// The stamps of the rows kept.
    stamps: Vec<f64>,
    /// Rows whose stamp equals the one before.
    dup_stamps: usize,
    /// Of those, the rows dropped as duplicates (same values too).
    dups: usize,
}

/// Drop duplicated rows (the same stamp and the same values as the row
/// before) from the `n`-row columns of `data` and from `stamps`.
fn drop_duplicates(
    data: &mut [Vec<f64>],
    mut stamps: Vec<f64>,
    n: usize,
    info: &mut TimeBaseInfo,
    log: &mut ProcessingLog,
) -> Deduped {
    let repeated = |s: &[f64], i: usize| s[i] == s[i - 1];
    let dup_stamps = count_steps(&stamps, |before, after| after == before);
    let keep: Vec<bool> = (0..n)
        .map(|i| {
            let same = || data.iter().all(|c| c.len() != n || c[i] == c[i - 1]);
            i == 0 || !(repeated(&stamps, i) && same())
        })
        .take(if dup_stamps == 0 { 0 } else { n })
        .collect();
    let dups = keep.iter().filter(|k| !**k).count();
    if dups > 0 {
        info.duplicate_rows = dups;
        log.repair(
            "ingest",
            format!("dropped {dups} duplicated row(s) (same stamp and values as the row before)"),
        );
        let retain = |col: &mut Vec<f64>| {
            let mut j = 0;
            col.retain(|_| {
                j += 1;
                keep[j - 1]
            });
        };
        data.iter_mut().filter(|c| c.len() == n).for_each(retain);
        retain(&mut stamps);
    }
    Deduped {
        stamps,
        dup_stamps,
        dups,
    }
}

/// The fitted time line `t = a + b·k` and where it came from.
struct TimeLine {
    /// Sample index of each kept row.
    k: SampleIndex,
    /// Time of sample 0, s.
    a: f64,
    /// Sample period, s.
    b: f64,
    /// |stamp − fitted time|, p50 and p99, in ms.
    jit: [f64; 2],
    /// The time-base source, for [`TimeBaseInfo::source`].
    source: String,
    /// The period (s) and the jitter (ms) of the clock's own line, before
    /// any scale from TIMER.
    device: (f64, [f64; 2]),
}

/// p50 and p99 of |stamp − (a + b·k)|, in ms.
fn jitter(stamps: &[f64], k: &[i64], a: f64, b: f64) -> [f64; 2] {
    let [p50, p99, _] = residual_quantiles(stamps, k, a, b);
    [p50, p99]
}

/// p50, p99 and the largest of |stamp − (a + b·k)|, in ms (each rank's
/// value is the same whichever other ranks are asked for).
fn residual_quantiles(stamps: &[f64], k: &[i64], a: f64, b: f64) -> [f64; 3] {
    let n = stamps.len().min(k.len());
    residual_quantiles_of(stamps, n, |r| k[r].iter().copied(), a, b)
}

/// [`residual_quantiles`] of the first `n` stamps, the indices of the
/// rows `r` from `k(r)`.
fn residual_quantiles_of<I: Iterator<Item = i64>>(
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

/// Index the stamps of the clock `(kind, ci)` and fit the time line; with
/// a device clock and a `timer` column, the scale comes from TIMER.
fn fit_time_line(
    cols: &[ColumnSpec],
    data: &[Vec<f64>],
    (stamps, steps): (&[f64], Option<PositiveSteps>),
    (kind, ci): (TimeKind, usize),
    timer: Option<usize>,
    log: &mut ProcessingLog,
) -> TimeLine {
    let (mut k, fit) = indexed(stamps, steps);
    let (a, b, jit) = match fit {
        Some(Fitted {
            a,
            b,
            jitter: Some(jit),
        }) => (a, b, jit),
        Some(Fitted { a, b, jitter: None }) => (a, b, jitter(stamps, k.list(), a, b)),
        None => {
            let (a, b) = fit_line(k.list(), stamps);
            (a, b, jitter(stamps, k.list(), a, b))
        }
    };
    let source = format!("{} ('{}')", kind_name(kind), cols[ci].name);
    if kind == TimeKind::Seconds {
        warn_seconds_like_a_counter(&cols[ci].name, stamps, b, log);
    }
    let mut line = TimeLine {
        k,
        a,
        b,
        jit,
        source,
        device: (b, jit),
    };
    // Scale from TIMER where the index comes from a device clock.
    if let (Some(ti), TimeKind::Millis | TimeKind::Micros) = (timer, kind) {
        // `data` is already in time order with duplicates dropped.
        let names = (cols[ci].name.as_str(), cols[ti].name.as_str());
        scale_from_timer(&mut line, &data[ti], stamps.len(), kind, names, log);
    }
    line
}

/// Warn where a column taken for seconds (by its name, without a unit)
/// gives a rate below 5 Hz in whole-number steps: the stamps of a device's
/// `millis()` or `micros()` read as seconds, which an accelerometer log at
/// that rate hardly is.
fn warn_seconds_like_a_counter(name: &str, stamps: &[f64], period: f64, log: &mut ProcessingLog) {
    let whole = stamps.iter().take(1000).all(|v| v.fract() == 0.0);
    if !(period >= 0.2 && whole) {
        return;
    }
    log.warn(
        "ingest",
        format!(
            "the time column '{name}' read as seconds gives {:.4} Hz, in whole-number steps of {period:.3} as device milliseconds or microseconds would be: if they are, give the unit in its header, e.g. '{name} (ms)'",
            1.0 / period
        ),
    );
}

/// Take `line`'s scale from the TIMER stamps `tstamps` where TIMER follows
/// the device clock (`m` kept rows; `names` of the clock and of TIMER).
fn scale_from_timer(
    line: &mut TimeLine,
    tstamps: &[f64],
    m: usize,
    kind: TimeKind,
    (clock_name, timer_name): (&str, &str),
    log: &mut ProcessingLog,
) {
    let (k, b) = (line.k.list(), line.b);
    // TIMER is taken where it follows the device clock: a line through
    // it leaves no stamp further off than 20 ms or five samples (a
    // RESETTIMER mid-log, or a stalled PC, fails this and is reported).
    let fit = (tstamps.len() == m).then(|| fit_line(k, tstamps));
    let worst = fit.map_or(f64::INFINITY, |(ta, tb)| {
        tstamps.iter().zip(k).fold(0.0f64, |w, (s, &kk)| {
            w.max((s - (ta + tb * kk as f64)).abs())
        })
    });
    if worst > (0.02f64).max(5.0 * b) {
        log.warn(
            "ingest",
            format!(
                "the TIMER column '{}' does not follow the device clock (a stamp {:.0} ms off the line through it); times are on the device clock",
                timer_name,
                worst * 1e3
            ),
        );
    } else if let Some((ta, tb)) = fit.filter(|(_, tb)| *tb > 0.0) {
        let ppm = (b / tb - 1.0) * 1e6;
        log.estimate(
            "ingest",
            format!(
                "device clock rate error {ppm:+.0} ppm against the PC TIMER; times are on the TIMER clock (sample index from '{}', scale from '{}')",
                clock_name, timer_name
            ),
        );
        line.jit = jitter(tstamps, k, ta, tb);
        line.a = ta;
        line.b = tb;
        line.source = format!(
            "{} ('{}'), scale from TIMER ('{}')",
            kind_name(kind),
            clock_name,
            timer_name
        );
    }
}

/// Put every column of `data` on the uniform grid of `line` (gaps
/// recorded and filled), report the time base, and finish `info`; the grid
/// is written into the memory of the `stamps`, which it replaces.
fn onto_grid(
    cols: &[ColumnSpec],
    (mut data, stamps): (Vec<Vec<f64>>, Vec<f64>),
    line: TimeLine,
    kind: TimeKind,
    opts: &IngestOptions,
    mut info: TimeBaseInfo,
    log: &mut ProcessingLog,
) -> OnGrid {
    let TimeLine {
        k,
        a,
        b,
        jit,
        source,
        ..
    } = line;
    let mut k = k;
    let m = k.len();
    let fs = 1.0 / b;
    let len = k.last().map_or(0, |l| l + 1) as usize;
    // The indices rise by at least one a row from 0, so they have no gap
    // exactly where the last is m − 1.
    if len != m {
        for w in k.list().windows(2) {
            let miss = (w[1] - w[0] - 1) as usize;
            if miss > 0 {
                info.gaps.push((a + b * (w[0] + 1) as f64, miss));
                info.filled_rows += miss;
            }
        }
    }
    fill_columns(cols, &mut data, &mut k, len, fs, opts, &mut info, log);
    // The grid takes the stamps' memory (it grows past it only where
    // dropped rows are filled).
    let mut time = stamps;
    time.clear();
    time.par_extend((0..len).into_par_iter().map(|i| a + b * i as f64));
    log.estimate(
        "ingest",
        format!(
            "time base from {source}: {fs:.4} Hz, {len} samples, stamp jitter p50 {:.3} ms, p99 {:.3} ms",
            jit[0], jit[1]
        ),
    );
    if jit[1] > 0.5e3 * b && kind != TimeKind::Seconds {
        log.warn(
            "ingest",
            format!(
                "stamps scatter beyond half a sample period (p99 {:.2} ms at {:.2} ms per sample); the fit assumes a steady sample clock",
                jit[1],
                b * 1e3
            ),
        );
    }
    info.source = source;
    info.sample_rate_hz = Some(fs);
    info.duration_s = Some(b * (len - 1) as f64);
    info.jitter_ms = Some(jit);
    (time, data, info)
}

/// Put every data column on the grid `0..len` (row `i` at `k[i]`), filling
/// dropped rows and empty cells from the local harmonic model.
#[allow(clippy::too_many_arguments)]
fn fill_columns(
    cols: &[ColumnSpec],
    data: &mut [Vec<f64>],
    k: &mut SampleIndex,
    len: usize,
    fs: f64,
    opts: &IngestOptions,
    info: &mut TimeBaseInfo,
    log: &mut ProcessingLog,
) {
    let dropped = info.filled_rows;
    let mut freqs = Vec::new();
    let mut empty_cells = Vec::new();
    for (col, spec) in data.iter_mut().zip(cols) {
        if col.len() != k.len() || matches!(spec.role, Role::Time(_) | Role::Text) {
            continue;
        }
        let empties = col.par_iter().filter(|v| v.is_nan()).count();
        if dropped == 0 && empties == 0 {
            continue;
        }
        let (kk, vv): (Vec<i64>, Vec<f64>) = k
            .list()
            .iter()
            .zip(col.iter())
            .filter(|(_, v)| !v.is_nan())
            .map(|(a, b)| (*a, *b))
            .unzip();
        if vv.is_empty() {
            continue;
        }
        let f1 = opts
            .fill_frequency_hz
            .or_else(|| crate::signal::spectrum::dominant_frequency(&vv, fs, 0.5));
        if let Some(f) = f1 {
            freqs.push(format!("{}: {:.3} Hz", spec.name, f));
        }
        if empties > 0 {
            empty_cells.push(format!("{} in '{}'", empties, spec.name));
            info.filled_cells += empties;
            warn_empty_cells(&spec.name, col, empties, fs, log);
        }
        *col = fill_gaps(&kk, &vv, len, f1.map(|f| f / fs));
    }
    let how = if freqs.is_empty() {
        "by linear interpolation (no dominant tone found)".to_string()
    } else {
        format!(
            "by a local least-squares fit of an offset and the 1x-3x harmonics of the tone's local frequency, searched below each channel's dominant frequency ({})",
            freqs.join(", ")
        )
    };
    if dropped > 0 {
        log.repair(
            "ingest",
            format!(
                "filled {dropped} dropped row(s) in {} gap(s) {how}",
                info.gaps.len()
            ),
        );
    }
    if !empty_cells.is_empty() {
        log.repair(
            "ingest",
            format!("filled empty cells ({}) {how}", empty_cells.join(", ")),
        );
    }
}

/// A warning for the empty cells of the column `name` (`col`, NaN where
/// empty, `empties` of them) about to be filled: how many, what share, and
/// the longest stretch in seconds at `fs`. Filling makes up data, so it is
/// never only a repair in the processing log.
fn warn_empty_cells(name: &str, col: &[f64], empties: usize, fs: f64, log: &mut ProcessingLog) {
    let (mut run, mut longest) = (0usize, 0usize);
    for v in col {
        run = if v.is_nan() { run + 1 } else { 0 };
        longest = longest.max(run);
    }
    let share = 100.0 * empties as f64 / col.len().max(1) as f64;
    let span = longest as f64 / fs;
    let judged = if span > MAX_FILL_S || share > 5.0 {
        "far more than a repair can make up: the values there are made up, not measured; trim the log to where the column was recorded"
    } else {
        "made up from the neighbouring samples"
    };
    log.warn(
        "ingest",
        format!(
            "'{name}': {empties} of {} cells ({share:.1} %) were empty and are filled, the longest stretch {longest} sample(s) ({span:.3} s): {judged}",
            col.len()
        ),
    );
}

fn kind_name(k: TimeKind) -> &'static str {
    match k {
        TimeKind::Millis => "device millis",
        TimeKind::Micros => "device micros",
        TimeKind::Timer => "PLX-DAQ TIMER",
        TimeKind::Seconds => "seconds column",
        TimeKind::Iso => "ISO-8601 stamps",
        TimeKind::TimeOfDay => "time of day",
    }
}

/// Rows per second between the first and the last change of a 1 s clock
/// (its stamped rows; a step back of more than twelve hours passes
/// midnight).
fn rate_from_time_of_day(tod: &[f64]) -> Option<f64> {
    let stamped: Vec<usize> = (0..tod.len()).filter(|&i| tod[i].is_finite()).collect();
    let changes: Vec<usize> = stamped
        .windows(2)
        .filter(|w| tod[w[1]] != tod[w[0]])
        .map(|w| w[1])
        .collect();
    let (&first, &last) = (changes.first()?, changes.last()?);
    // A step back of more than twelve hours is midnight passed.
    let secs: f64 = changes
        .windows(2)
        .map(|w| {
            let d = tod[w[1]] - tod[w[0]];
            if d < -43_200.0 {
                d + 86_400.0
            } else {
                d
            }
        })
        .sum();
    (secs > 0.0 && last > first).then(|| (last - first) as f64 / secs)
}

#[cfg(test)]
mod tests {
    use super::super::uniform;
    use super::*;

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

    #[test]
    fn index_sum_is_the_f64_sum_in_order() {
        let small: Vec<i64> = (0..100_000).map(|i| i * 3 - 7).collect();
        let large = [1i64 << 52, 3, 1 << 52, -5];
        for k in [&small[..], &large[..], &[5][..]] {
            let in_order: f64 = k.iter().map(|&x| x as f64).sum();
            assert_eq!(index_sum(k).to_bits(), in_order.to_bits());
        }
    }

    /// Stamps of a 200 Hz clock over `n` rows, rounded to `quantum` s, with
    /// jitter of a third of a period, a dropped row in 50, a repeat in 70
    /// and a step back in 40,000: every case the passes meet.
    fn messy_stamps(n: usize, quantum: f64, seed: u64) -> Vec<f64> {
        let mut next = uniform(seed);
        let (mut t, mut stamp) = (0.0, 0.0);
        (0..n)
            .map(|i| {
                let u = next();
                if u < 0.014 {
                    return stamp;
                }
                t += match i {
                    _ if u < 0.034 => 0.010,
                    _ if i % 40_000 == 39_999 => -0.3,
                    _ => 0.005,
                };
                stamp = ((t + 0.0017 * (next() - 0.5)) / quantum).round() * quantum;
                stamp
            })
            .collect()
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

    /// The backward steps found in spans are those found in order, and a
    /// long gap past the first span is closed as in order.
    #[test]
    fn backward_steps_and_long_gaps_across_spans() {
        let mut s = messy_stamps(300_001, 1e-3, 9);
        let want: Vec<usize> = (1..s.len()).filter(|&i| s[i] < s[i - 1]).collect();
        assert_eq!(backward_steps(&s), want);
        assert_eq!(want.len(), 7);
        // Sorted, with one jump of 5 s late in the log.
        s.sort_by(f64::total_cmp);
        let at = 250_000;
        s[at..].iter_mut().for_each(|t| *t += 5.0);
        let mut log = ProcessingLog::new();
        let mut closed = s.clone();
        let (count, steps) = close_long_gaps(&mut closed, &mut log);
        assert_eq!((count, steps), (1, None));
        let dt = positive_steps(&s)[1];
        let shift = s[at] - s[at - 1] - dt;
        for (i, (c, o)) in closed.iter().zip(&s).enumerate() {
            let want = if i < at { *o } else { o - shift };
            assert_eq!(c.to_bits(), want.to_bits(), "row {i}");
        }
        assert!(log
            .steps()
            .iter()
            .any(|e| e.message.contains(&format!("data row {}", at + 1))));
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

    #[test]
    fn harmonic_fill_recovers_a_tone() {
        let f = 17.55 / 100.0;
        let full: Vec<f64> = (0..400)
            .map(|k| 0.3 + (2.0 * std::f64::consts::PI * f * k as f64).sin())
            .collect();
        let known_k: Vec<i64> = (0..400).filter(|k| *k != 200 && *k != 201).collect();
        let x: Vec<f64> = known_k.iter().map(|&k| full[k as usize]).collect();
        let out = fill_gaps(&known_k, &x, 400, Some(f));
        assert!((out[200] - full[200]).abs() < 1e-9);
        assert!((out[201] - full[201]).abs() < 1e-9);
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
