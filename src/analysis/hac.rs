//! Parameter covariance for correlated residuals: the heteroskedasticity-
//! and autocorrelation-consistent (HAC) sandwich of Newey and West (1987),
//! `Cov = A⁻¹ Ω A⁻¹` with `A = JᵀJ` and
//! `Ω = Σ_seg Σ_{|k|≤L} w_k Σ_i g_i g_{i+k}ᵀ`, `g_i = J_iᵀ r_i`, Bartlett
//! weights `w_k = 1 − |k|/(L+1)`. Residuals of filtered, integrated signals
//! are correlated over hundreds of samples; the naive `s²(JᵀJ)⁻¹` then
//! understates the spread by the square root of the correlation length.
//! Each segment (one signal of one run) gets its own bandwidth `L`: twice
//! the lag at which its residuals' autocorrelation first falls below 0.05.

use nalgebra::DMatrix;

/// The bandwidth of a segment's residuals `r`: twice the first lag whose
/// autocorrelation is below 0.05, at least 1 and at most half the segment.
pub fn bandwidth(r: &[f64]) -> usize {
    let n = r.len();
    let m = r.iter().sum::<f64>() / n.max(1) as f64;
    let c0: f64 = r.iter().map(|v| (v - m).powi(2)).sum();
    if n < 4 || c0 <= 0.0 {
        return 1;
    }
    let lag = (1..n / 2)
        .find(|&k| {
            let ck: f64 = (0..n - k).map(|i| (r[i] - m) * (r[i + k] - m)).sum();
            ck / c0 < 0.05
        })
        .unwrap_or(n / 4);
    (2 * lag).clamp(1, n / 2)
}

/// The HAC covariance of the parameters from the Jacobian `jac` (rows the
/// residuals) and the residuals `r`, split into `segments` (index ranges
/// of independent series); `None` where `JᵀJ` is singular.
pub fn covariance(
    jac: &[Vec<f64>],
    r: &[f64],
    segments: &[(usize, usize)],
) -> Option<DMatrix<f64>> {
    let p = jac.first()?.len();
    let j = DMatrix::from_fn(r.len(), p, |i, k| jac[i][k]);
    let a_inv = (j.transpose() * &j).try_inverse()?;
    let mut omega = DMatrix::<f64>::zeros(p, p);
    for &(lo, hi) in segments {
        let l = bandwidth(&r[lo..hi]);
        let g: Vec<Vec<f64>> = (lo..hi)
            .map(|i| jac[i].iter().map(|v| v * r[i]).collect())
            .collect();
        for k in 0..=l.min(g.len().saturating_sub(1)) {
            let w = if k == 0 {
                1.0
            } else {
                1.0 - k as f64 / (l + 1) as f64
            };
            let mut gk = DMatrix::<f64>::zeros(p, p);
            for i in 0..g.len() - k {
                for a in 0..p {
                    for b in 0..p {
                        gk[(a, b)] += g[i][a] * g[i + k][b];
                    }
                }
            }
            omega += if k == 0 {
                gk
            } else {
                (&gk + gk.transpose()) * w
            };
        }
    }
    Some(&a_inv * omega * &a_inv)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The mean of AR(1) noise (ρ = 0.95): the HAC standard error is within
    /// 25 % of the true `σ_mean`, where the naive one is four times too
    /// small.
    #[test]
    fn the_mean_of_correlated_noise() {
        let (n, rho) = (20_000, 0.95f64);
        let mut state = 11u64;
        let mut normal = || {
            let mut u = || {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                ((state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
            };
            (-2.0 * u().ln()).sqrt() * (2.0 * std::f64::consts::PI * u()).cos()
        };
        let mut x = vec![0.0; n];
        for i in 1..n {
            x[i] = rho * x[i - 1] + normal();
        }
        let m = x.iter().sum::<f64>() / n as f64;
        let r: Vec<f64> = x.iter().map(|v| v - m).collect();
        let jac = vec![vec![1.0]; n];
        let cov = covariance(&jac, &r, &[(0, n)]).unwrap();
        // σ² of the innovations 1, process variance 1/(1−ρ²); the long-run
        // variance of the mean is 1/((1−ρ)² n).
        let truth = (1.0 / ((1.0 - rho).powi(2) * n as f64)).sqrt();
        let hac = cov[(0, 0)].sqrt();
        let naive = (r.iter().map(|v| v * v).sum::<f64>() / (n - 1) as f64 / n as f64).sqrt();
        assert!(
            (hac / truth - 1.0).abs() < 0.25,
            "hac {hac:.3e} truth {truth:.3e}"
        );
        assert!(naive < truth / 4.0, "naive {naive:.3e}");
    }
}
