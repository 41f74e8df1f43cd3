//! The Adams method's sums over its rows of differences, four lanes to an
//! AVX register (the method itself: [`super::adams`], Hairer, Nørsett &
//! Wanner, *Solving ODEs I*, III.5).
//!
//! Each function is its scalar twin in `adams.rs` operation for operation,
//! in the same order and without fused multiply–adds, so the bits are the
//! same; written with the intrinsics because the compiler, left to the
//! scalar loops, splits the drum's six live lanes into pieces of one and two
//! and keeps the sums in memory. They serve rows of `W` lanes, `W` a
//! multiple of four, and are inlined into the solver's AVX2 build only.

#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::*;

/// The predictor's sums `q = Σ_{j≥1} gb_j P_j` and `r = Σ_{j≥1} β_j P_j`
/// for `1 ≤ j < K − 1` (the highest first), then `p = y + h (G f − q)` and
/// `sum = B f − r`.
///
/// # Safety
/// The CPU has AVX, and `W` is a multiple of four.
#[cfg(target_arch = "x86_64")]
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) unsafe fn predict<const W: usize, const K: usize>(
    gb: &[f64; K],
    beta: &[f64; K],
    gsum: f64,
    bsum: f64,
    prefix: &[[f64; W]; K],
    f: &[f64; W],
    y: &[f64; W],
    h: f64,
) -> ([f64; W], [f64; W]) {
    let (mut p, mut sum) = ([0.0; W], [0.0; W]);
    for c in (0..W).step_by(4) {
        let (mut q, mut r) = (_mm256_setzero_pd(), _mm256_setzero_pd());
        for j in (1..K - 1).rev() {
            let pj = _mm256_loadu_pd(prefix[j].as_ptr().add(c));
            q = _mm256_add_pd(q, _mm256_mul_pd(_mm256_set1_pd(gb[j]), pj));
            r = _mm256_add_pd(r, _mm256_mul_pd(_mm256_set1_pd(beta[j]), pj));
        }
        let fc = _mm256_loadu_pd(f.as_ptr().add(c));
        let yc = _mm256_loadu_pd(y.as_ptr().add(c));
        let gf = _mm256_sub_pd(_mm256_mul_pd(_mm256_set1_pd(gsum), fc), q);
        let pc = _mm256_add_pd(yc, _mm256_mul_pd(_mm256_set1_pd(h), gf));
        let sc = _mm256_sub_pd(_mm256_mul_pd(_mm256_set1_pd(bsum), fc), r);
        _mm256_storeu_pd(p.as_mut_ptr().add(c), pc);
        _mm256_storeu_pd(sum.as_mut_ptr().add(c), sc);
    }
    (p, sum)
}

/// `star_j = β_j (f − P_j)` and the prefix sums
/// `P_{j+1} = Σ_{i≤j} star_i`, for `j + 1 < K`.
///
/// # Safety
/// The CPU has AVX, and `W` is a multiple of four.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(super) unsafe fn differences<const W: usize, const K: usize>(
    beta: &[f64; K],
    f: &[f64; W],
    prefix: &mut [[f64; W]; K],
    star: &mut [[f64; W]; K],
) {
    for c in (0..W).step_by(4) {
        let fc = _mm256_loadu_pd(f.as_ptr().add(c));
        // Every `star_j` from the old prefix sums, then the new sums over
        // them (`P_{j+1}` is read for `star_{j+1}` before it is replaced).
        let mut acc = _mm256_setzero_pd();
        let mut pj = _mm256_loadu_pd(prefix[0].as_ptr().add(c));
        for j in 0..K - 1 {
            let s = _mm256_mul_pd(_mm256_set1_pd(beta[j]), _mm256_sub_pd(fc, pj));
            _mm256_storeu_pd(star[j].as_mut_ptr().add(c), s);
            pj = _mm256_loadu_pd(prefix[j + 1].as_ptr().add(c));
            acc = _mm256_add_pd(acc, s);
            _mm256_storeu_pd(prefix[j + 1].as_mut_ptr().add(c), acc);
        }
    }
}
