//! The statistics the analysis shares: means (plain and Hann-weighted),
//! RMS, index ranges of time windows, Fisher's exact test and Student's t
//! quantile. One home each, so that every number in a report is computed
//! one way.

/// The mean of `x` (NaN for an empty slice).
pub fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

/// The root mean square of `x` (0 for an empty slice).
pub fn rms(x: &[f64]) -> f64 {
    (x.iter().map(|v| v * v).sum::<f64>() / x.len().max(1) as f64).sqrt()
}

/// The RMS of `x` about its mean: its standard deviation with `1/n` (0 for
/// an empty slice).
pub fn rms_about_mean(x: &[f64]) -> f64 {
    let m = x.iter().sum::<f64>() / x.len().max(1) as f64;
    (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / x.len().max(1) as f64).sqrt()
}

/// `x` minus its mean.
pub fn demean(x: &[f64]) -> Vec<f64> {
    let m = x.iter().sum::<f64>() / x.len().max(1) as f64;
    x.iter().map(|v| v - m).collect()
}

/// The Hann-weighted mean of `x[lo..hi]`, weights
/// `w_j = ½ − ½·cos(2π(j + ½)/n)`: a window mean of a steady tone that its
/// side lobes barely leak into (docs/model.md §7.5). NaN for an empty range.
pub fn hann_mean(x: &[f64], lo: usize, hi: usize) -> f64 {
    let n = hi.saturating_sub(lo);
    if n == 0 {
        return f64::NAN;
    }
    let (mut s, mut w) = (0.0, 0.0);
    for (j, v) in x[lo..hi].iter().enumerate() {
        let wj = 0.5 - 0.5 * (2.0 * std::f64::consts::PI * (j as f64 + 0.5) / n as f64).cos();
        s += wj * v;
        w += wj;
    }
    s / w
}

/// The index range `[lo, hi)` of the ascending times `t` within `[a, b)`.
pub fn index_range(t: &[f64], a: f64, b: f64) -> (usize, usize) {
    let lo = t.partition_point(|&x| x < a);
    let hi = t.partition_point(|&x| x < b);
    (lo, hi.max(lo))
}

fn ln_factorial(n: usize) -> f64 {
    (1..=n).map(|k| (k as f64).ln()).sum()
}

/// Fisher's exact test, two-sided, for the table `[[a, b], [c, d]]`: the sum
/// of the probabilities of every table with the same margins that is no more
/// likely than the observed one.
pub fn fisher_exact(a: usize, b: usize, c: usize, d: usize) -> f64 {
    let (r1, r2, c1) = (a + b, c + d, a + c);
    let n = r1 + r2;
    let lp = |x: usize| -> f64 {
        ln_factorial(r1) + ln_factorial(r2) + ln_factorial(c1) + ln_factorial(n - c1)
            - ln_factorial(n)
            - ln_factorial(x)
            - ln_factorial(r1 - x)
            - ln_factorial(c1 - x)
            - ln_factorial(r2 + x - c1)
    };
    let lo = c1.saturating_sub(r2);
    let hi = r1.min(c1);
    let p_obs = lp(a).exp();
    let mut p = 0.0;
    for x in lo..=hi {
        let px = lp(x).exp();
        if px <= p_obs * (1.0 + 1e-9) {
            p += px;
        }
    }
    p.min(1.0)
}

/// Student's t 97.5 % quantile for `df` degrees of freedom (a table to 30,
/// then the normal value 1.96); NaN for none.
pub fn t975(df: usize) -> f64 {
    const T: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
        2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
        2.052, 2.048, 2.045, 2.042,
    ];
    match df {
        0 => f64::NAN,
        1..=30 => T[df - 1],
        _ => 1.96,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fisher_exact_matches_scipy() {
        // scipy.stats.fisher_exact([[5, 0], [0, 5]]) -> p = 0.007936507936507936
        assert!((fisher_exact(5, 0, 0, 5) - 0.007936507936507936).abs() < 1e-12);
        // [[3, 1], [1, 3]] -> p = 0.48571428571428565
        assert!((fisher_exact(3, 1, 1, 3) - 0.48571428571428565).abs() < 1e-12);
    }

    #[test]
    fn hann_mean_of_a_whole_number_of_cycles_is_the_offset() {
        let x: Vec<f64> = (0..1000)
            .map(|i| 2.0 + (2.0 * std::f64::consts::PI * 7.0 * i as f64 / 1000.0).sin())
            .collect();
        assert!((hann_mean(&x, 0, 1000) - 2.0).abs() < 1e-12);
        assert!((rms_about_mean(&x) - 0.5f64.sqrt()).abs() < 1e-9);
    }
}
