//! Parameter covariance for correlated residuals: the heteroskedasticity-
//! and autocorrelation-consistent (HAC) sandwich of Newey and West (1987),
//! `Cov = A⁻¹ Ω A⁻¹` with `A = JᵀJ` and
//! `Ω = Σ_seg Σ_{|k|≤L} (1 − |k|/(L+1)) Σ_i g_i g_{i+k}ᵀ`,
//! `g_i = J_iᵀ r_i` (Bartlett weights; each segment one signal of one run,
//! its cross-covariances by FFT). Residuals of filtered, integrated signals
//! are correlated over hundreds of samples; the naive `s²(JᵀJ)⁻¹` then
//! understates the spread by about the square root of the correlation
//! length. The bandwidth `L` must span that length.

use nalgebra::DMatrix;

/// The covariance of the parameters from the Jacobian `jac` (rows the
/// residuals) and the residuals `r`, split into `segments` (index ranges
/// of independent series), with the Bartlett kernel over `bandwidth`
/// samples; `None` where `JᵀJ` is singular.
pub fn covariance(
    jac: &[Vec<f64>],
    r: &[f64],
    segments: &[(usize, usize)],
    bandwidth: usize,
) -> Option<DMatrix<f64>> {
    let p = jac.first()?.len();
    let j = DMatrix::from_fn(r.len(), p, |i, k| jac[i][k]);
    let a_inv = (j.transpose() * &j).try_inverse()?;
    let mut omega = DMatrix::<f64>::zeros(p, p);
    for &(lo, hi) in segments {
        omega += long_run(jac, r, (lo, hi), bandwidth);
    }
    Some(&a_inv * omega * &a_inv)
}

/// `Σ_{|k|≤L} (1 − |k|/(L+1)) Σ_i g_i g_{i+k}ᵀ` of one segment, each
/// cross-covariance of the scores' components by FFT.
fn long_run(jac: &[Vec<f64>], r: &[f64], (lo, hi): (usize, usize), l: usize) -> DMatrix<f64> {
    use rustfft::{num_complex::Complex64, FftPlanner};
    let p = jac[lo].len();
    let n = hi - lo;
    let len = (2 * n).next_power_of_two();
    let mut planner = FftPlanner::new();
    let (fwd, inv) = (planner.plan_fft_forward(len), planner.plan_fft_inverse(len));
    let spectra: Vec<Vec<Complex64>> = (0..p)
        .map(|a| {
            let mut g: Vec<Complex64> = (lo..hi)
                .map(|i| Complex64::new(jac[i][a] * r[i], 0.0))
                .collect();
            g.resize(len, Complex64::new(0.0, 0.0));
            fwd.process(&mut g);
            g
        })
        .collect();
    let l = l.min(n - 1);
    let mut out = DMatrix::<f64>::zeros(p, p);
    for a in 0..p {
        for b in a..p {
            // c(k) = Σ_i g_a(i) g_b(i + k), k ≥ 0 at [k], k < 0 at [len + k].
            let mut c: Vec<Complex64> = spectra[a]
                .iter()
                .zip(&spectra[b])
                .map(|(x, y)| x.conj() * y)
                .collect();
            inv.process(&mut c);
            let w = |k: usize| 1.0 - k as f64 / (l + 1) as f64;
            let mut v = c[0].re;
            for k in 1..=l {
                v += w(k) * (c[k].re + c[len - k].re);
            }
            out[(a, b)] = v / len as f64;
            out[(b, a)] = out[(a, b)];
        }
    }
    out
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
        // A bandwidth of 500 samples, 25 correlation lengths.
        let cov = covariance(&jac, &r, &[(0, n)], 500).unwrap();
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
