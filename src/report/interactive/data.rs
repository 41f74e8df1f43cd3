//! The interactive panels' data: columns that share one x (uPlot's aligned
//! data), decimated where they are long, and carried as base64 of
//! little-endian IEEE-754 `f32` (NaN where a series has no value there).
//!
//! Decimation keeps every peak: the samples are cut into `max_points / 2`
//! buckets of consecutive x (one per pixel column of a wide panel) and each
//! series keeps its minimum and its maximum in each, in the order they
//! occur, at the bucket's first and last x. Columns of at most `max_points`
//! samples are carried whole.

use base64::Engine as _;

/// The most points a series of a panel carries; longer ones are decimated.
pub const MAX_POINTS: usize = 4000;

/// Series sharing one ascending x.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Columns {
    /// The shared x.
    pub x: Vec<f64>,
    /// Each series' values at `x`, NaN where it has none.
    pub ys: Vec<Vec<f64>>,
}

/// The min and max of `y[lo..hi]` (NaN skipped) in the order they occur;
/// both NaN when it has no finite value.
fn min_max(y: &[f64]) -> (f64, f64) {
    let (mut imin, mut imax) = (None::<usize>, None::<usize>);
    for (i, v) in y.iter().enumerate().filter(|(_, v)| v.is_finite()) {
        if imin.is_none_or(|j| *v < y[j]) {
            imin = Some(i);
        }
        if imax.is_none_or(|j| *v > y[j]) {
            imax = Some(i);
        }
    }
    match (imin, imax) {
        (Some(a), Some(b)) if a <= b => (y[a], y[b]),
        (Some(a), Some(b)) => (y[b], y[a]),
        _ => (f64::NAN, f64::NAN),
    }
}

/// `ys` at `x`, decimated to at most `max_points` points (an even number,
/// at least 2) when longer: per bucket, its first and last x, and each
/// series' min and max in their order.
pub fn decimate(x: &[f64], ys: &[&[f64]], max_points: usize) -> Columns {
    let n = ys.iter().fold(x.len(), |n, y| n.min(y.len()));
    let buckets = (max_points / 2).max(1);
    if n <= max_points.max(2) {
        return Columns {
            x: x[..n].to_vec(),
            ys: ys.iter().map(|y| y[..n].to_vec()).collect(),
        };
    }
    let mut out = Columns {
        x: Vec::with_capacity(2 * buckets),
        ys: vec![Vec::with_capacity(2 * buckets); ys.len()],
    };
    for b in 0..buckets {
        let (lo, hi) = (b * n / buckets, ((b + 1) * n / buckets).min(n));
        if hi <= lo {
            continue;
        }
        out.x.extend([x[lo], x[hi - 1]]);
        for (col, y) in out.ys.iter_mut().zip(ys) {
            let (first, second) = min_max(&y[lo..hi]);
            col.extend([first, second]);
        }
    }
    out
}

/// Base64 (standard, padded) of the values as little-endian `f32`.
pub fn f32_base64(v: &[f64]) -> String {
    let bytes: Vec<u8> = v.iter().flat_map(|x| (*x as f32).to_le_bytes()).collect();
    base64::engine::general_purpose::STANDARD.encode(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_columns_are_carried_whole() {
        let x = [0.0, 1.0, 2.0];
        let c = decimate(&x, &[&[3.0, 4.0, 5.0]], 4000);
        assert_eq!(c.x, x);
        assert_eq!(c.ys, vec![vec![3.0, 4.0, 5.0]]);
    }

    /// Every peak survives: a spike of one sample in 10 000 is kept at its
    /// bucket, and the result has at most `max_points` points.
    #[test]
    fn decimation_keeps_every_peak_within_the_budget() {
        let n = 10_000;
        let x: Vec<f64> = (0..n).map(|i| i as f64 * 0.005).collect();
        let mut y: Vec<f64> = (0..n).map(|i| (i as f64 * 0.3).sin()).collect();
        y[7777] = 9.0;
        y[1234] = -7.0;
        let z: Vec<f64> = vec![f64::NAN; n];
        let c = decimate(&x, &[&y, &z], 400);
        assert_eq!(c.x.len(), 400);
        assert_eq!(c.ys[0].len(), 400);
        let max = c.ys[0].iter().copied().fold(f64::MIN, f64::max);
        let min = c.ys[0].iter().copied().fold(f64::MAX, f64::min);
        assert_eq!((max, min), (9.0, -7.0));
        let at = c.ys[0].iter().position(|&v| v == 9.0).unwrap();
        assert!((c.x[at] - x[7777]).abs() <= 25.0 * 0.005, "{}", c.x[at]);
        assert!(c.x.windows(2).all(|w| w[0] <= w[1]), "x ascends");
        assert!(
            c.ys[1].iter().all(|v| v.is_nan()),
            "an empty series stays empty"
        );
    }

    /// 1.0 is 0x3F800000, little-endian 00 00 80 3F; -2.0 is 0xC0000000.
    #[test]
    fn f32_base64_is_little_endian() {
        assert_eq!(f32_base64(&[1.0]), "AACAPw==");
        assert_eq!(f32_base64(&[1.0, -2.0]), "AACAPwAAAMA=");
        assert_eq!(f32_base64(&[]), "");
    }
}
