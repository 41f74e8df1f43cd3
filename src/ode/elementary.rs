//! `sin_cos` for the right-hand side, inlined, and `atan` for the element
//! angles of every output.
//!
//! The drum's right-hand side takes `sin α, cos α` (the body turn),
//! `sin p, cos p` (the tub angle, up to about 6600 rad over a minute at
//! 1053 rpm) at every evaluation. Through the system libm these were calls
//! the compiler could neither inline nor schedule around; here they are a
//! few dozen flops with one shared argument reduction, and
//! [`sin_cos_quarter`] is the branch-free kernel a loop can vectorise.
//!
//! The algorithms and coefficients are fdlibm's (Sun Microsystems, 1993,
//! as in FreeBSD msun and musl): `__rem_pio2`'s medium path (Cody–Waite
//! reduction by π/2 in up to three 33-bit parts, exact for
//! `|x| < 2^20·π/2`), the `__kernel_sin` / `__kernel_cos` minimax
//! polynomials on `[−π/4, π/4]`, and `s_atan`'s reduction to
//! `|t| < 7/16` with its 11-term polynomial. Each result is within one unit in the
//! last place; outside the reduction's range the functions fall back to the
//! standard library. No fused multiply–add is used, so
//! the results are the same on every machine.

// The constants are fdlibm's, in its decimal spelling (each rounds to the
// double fdlibm gives in hex), kept digit for digit so they can be checked
// against the source.
#![allow(clippy::excessive_precision)]

const TOINT: f64 = 1.5 / f64::EPSILON;
/// 2/π (fdlibm `invpio2`, 0x3FE45F306DC9C883).
const INV_PIO2: f64 = std::f64::consts::FRAC_2_PI;
const PIO2_1: f64 = 1.570_796_326_734_125_614_17e0;
const PIO2_1T: f64 = 6.077_100_506_506_192_249_32e-11;
const PIO2_2: f64 = 6.077_100_506_303_965_976_60e-11;
const PIO2_2T: f64 = 2.022_266_248_795_950_631_54e-21;
const PIO2_3: f64 = 2.022_266_248_711_166_455_80e-21;
const PIO2_3T: f64 = 8.478_427_660_368_899_569_97e-32;
/// `|x|` below which the medium reduction is exact (2^20·π/2).
const MEDIUM_LIMIT: f64 = 1_647_099.0;

/// `x mod π/2` as `y0 + y1` and the quadrant, for `|x| < MEDIUM_LIMIT`
/// (fdlibm `__rem_pio2`, medium case).
#[inline(always)]
fn rem_pio2_medium(x: f64) -> (i32, f64, f64) {
    let f_n = x * INV_PIO2 + TOINT - TOINT;
    let n = f_n as i32;
    let r = x - f_n * PIO2_1;
    let w = f_n * PIO2_1T;
    let (mut r, mut w, mut y0) = (r, w, r - w);
    let exponent = |v: f64| ((v.to_bits() >> 52) & 0x7ff) as i64;
    let ex = exponent(x);
    if ex - exponent(y0) > 16 {
        // Cancellation: a second part of π/2 (118 bits in all).
        (r, w, y0) = next_part(r, f_n, PIO2_2, PIO2_2T);
        if ex - exponent(y0) > 49 {
            // A third part (151 bits), for the worst cases.
            (r, w, y0) = next_part(r, f_n, PIO2_3, PIO2_3T);
        }
    }
    let y1 = (r - y0) - w;
    (n, y0, y1)
}

/// One more part of π/2 off the remainder `r`: `(r, w, r − w)` anew.
#[inline(always)]
fn next_part(t: f64, f_n: f64, part: f64, tail: f64) -> (f64, f64, f64) {
    let w = f_n * part;
    let r = t - w;
    let w = f_n * tail - ((t - r) - w);
    (r, w, r - w)
}

/// `sin(x + y)` for `|x| ≤ π/4`, `|y|` below half an ulp of `x`; `tail`
/// says whether `y` is there (fdlibm's `iy`: the two forms round apart).
#[inline(always)]
fn kernel_sin(x: f64, y: f64, tail: bool) -> f64 {
    const S1: f64 = -1.666_666_666_666_663_243_48e-1;
    const S2: f64 = 8.333_333_333_322_489_461_24e-3;
    const S3: f64 = -1.984_126_982_985_794_931_34e-4;
    const S4: f64 = 2.755_731_370_707_006_767_89e-6;
    const S5: f64 = -2.505_076_025_340_686_341_95e-8;
    const S6: f64 = 1.589_690_995_211_550_102_21e-10;
    let z = x * x;
    let w = z * z;
    let v = z * x;
    if tail {
        let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
        x - ((z * (0.5 * y - v * r) - y) - v * S1)
    } else {
        // fdlibm's `x + v·(S1 + z·r)`, the polynomial in Estrin's order
        // (pairs, then powers of z²): 7 operations deep, not 10, for the
        // body turn, which lies on the solver's longest chain.
        let q = (S1 + z * S2) + w * (S3 + z * S4) + (w * w) * (S5 + z * S6);
        x + v * q
    }
}

/// `cos(x + y)` for `|x| ≤ π/4`.
#[inline(always)]
fn kernel_cos(x: f64, y: f64) -> f64 {
    const C1: f64 = 4.166_666_666_666_660_190_37e-2;
    const C2: f64 = -1.388_888_888_887_410_957_49e-3;
    const C3: f64 = 2.480_158_728_947_672_941_78e-5;
    const C4: f64 = -2.755_731_435_139_066_330_35e-7;
    const C5: f64 = 2.087_572_321_298_174_827_90e-9;
    const C6: f64 = -1.135_964_755_778_819_482_65e-11;
    let z = x * x;
    let w = z * z;
    let r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    w + (((1.0 - w) - hz) + (z * r - x * y))
}

/// The standard library's `sin_cos`, out of line. Inlined, LLVM treats
/// its `sin` and `cos` intrinsics as free of side effects and hoists them
/// out of the rare branch, so that every call paid for glibc's `sincos`
/// as well as for the reduction here, a sizeable share of a solve.
#[cold]
#[inline(never)]
fn libm_sin_cos(x: f64) -> (f64, f64) {
    x.sin_cos()
}

/// `(sin x, cos x)`, within an ulp of the true values.
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let ax = x.abs();
    if ax <= std::f64::consts::FRAC_PI_4 {
        if ax < 1e-9 {
            // sin x = x and cos x = 1 to the last bit (and −0 stays −0).
            return (x, 1.0);
        }
        return (kernel_sin(x, 0.0, false), kernel_cos(x, 0.0));
    }
    // NaN and ±∞ take this branch too.
    if ax >= MEDIUM_LIMIT || ax.is_nan() {
        return libm_sin_cos(x);
    }
    let (n, y0, y1) = rem_pio2_medium(x);
    let (s, c) = (kernel_sin(y0, y1, true), kernel_cos(y0, y1));
    // The quadrant without branches (it changes every few steps of a
    // solve, and a mispredicted `match` cost more than the polynomials):
    // odd quadrants swap sine and cosine; sine is negative in 2 and 3,
    // cosine in 1 and 2.
    let q = n as u64 & 3;
    let swap = 0u64.wrapping_sub(q & 1);
    let (sb, cb) = (s.to_bits(), c.to_bits());
    let sin_bits = (sb & !swap) | (cb & swap);
    let cos_bits = (cb & !swap) | (sb & swap);
    (
        f64::from_bits(sin_bits ^ ((q & 2) << 62)),
        f64::from_bits(cos_bits ^ (((q + 1) & 2) << 62)),
    )
}

/// `(sin x, cos x)` for `|x| ≤ π/4` only, without a branch (so that a loop
/// of them vectorises); within an ulp there.
#[inline(always)]
pub fn sin_cos_quarter(x: f64) -> (f64, f64) {
    (kernel_sin(x, 0.0, false), kernel_cos(x, 0.0))
}

/// `atan(x)` for `x ≥ 0` (and `+∞`), fdlibm's `s_atan`: the argument
/// reduced by `atan(x) = atan(c) + atan((x − c)/(1 + c·x))` with
/// `c ∈ {½, 1, 3/2, ∞}` to `|t| < 7/16`, then an odd polynomial of degree
/// 23. Within one ulp, as glibc's; inlined, several times faster than a
/// call (`Drum::suspension` takes four at every output).
#[inline]
pub fn atan_nonneg(x: f64) -> f64 {
    // atan(½), atan(1), atan(3/2), atan(∞), high and low parts (fdlibm's
    // hex: π/4 and π/2 are the standard constants).
    const ATANHI: [f64; 4] = [
        4.636_476_090_008_060_935_15e-1,
        std::f64::consts::FRAC_PI_4,
        9.827_937_232_473_290_540_82e-1,
        std::f64::consts::FRAC_PI_2,
    ];
    const ATANLO: [f64; 4] = [
        2.269_877_745_296_168_709_24e-17,
        3.061_616_997_868_383_017_93e-17,
        1.390_331_103_123_099_845_16e-17,
        6.123_233_995_736_766_035_87e-17,
    ];
    const AT: [f64; 11] = [
        3.333_333_333_333_293_180_27e-1,
        -1.999_999_999_987_648_324_76e-1,
        1.428_571_427_250_346_637_11e-1,
        -1.111_111_040_546_235_578_80e-1,
        9.090_887_133_436_506_561_96e-2,
        -7.691_876_205_044_829_994_95e-2,
        6.661_073_137_387_531_206_69e-2,
        -5.833_570_133_790_573_486_45e-2,
        4.976_877_994_615_932_360_17e-2,
        -3.653_157_274_421_691_552_70e-2,
        1.628_582_011_536_578_236_23e-2,
    ];
    let (id, t) = if x < 0.4375 {
        (None, x)
    } else if x < 0.6875 {
        (Some(0), (2.0 * x - 1.0) / (2.0 + x))
    } else if x < 1.1875 {
        (Some(1), (x - 1.0) / (x + 1.0))
    } else if x < 2.4375 {
        (Some(2), (x - 1.5) / (1.0 + 1.5 * x))
    } else {
        (Some(3), -1.0 / x)
    };
    let z = t * t;
    let w = z * z;
    let s1 = z * (AT[0] + w * (AT[2] + w * (AT[4] + w * (AT[6] + w * (AT[8] + w * AT[10])))));
    let s2 = w * (AT[1] + w * (AT[3] + w * (AT[5] + w * (AT[7] + w * AT[9]))));
    match id {
        None => t - t * (s1 + s2),
        Some(i) => ATANHI[i] - ((t * (s1 + s2) - ATANLO[i]) - t),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distance in units in the last place.
    fn ulps(a: f64, b: f64) -> u64 {
        if a == b {
            return 0;
        }
        let key = |v: f64| {
            let b = v.to_bits() as i64;
            if b < 0 {
                i64::MIN - b
            } else {
                b
            }
        };
        key(a).abs_diff(key(b))
    }

    fn lcg(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*state >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Against the system libm (glibc's sin and cos are correctly rounded
    /// in practice): at most one ulp apart over each range, and equal on
    /// most arguments.
    #[test]
    fn sin_cos_within_one_ulp_of_libm() {
        let mut st = 7u64;
        for &(lo, hi) in &[
            (-0.785, 0.785),
            (-1e-3, 1e-3),
            (-4.0, 4.0),
            (-7000.0, 7000.0),
            (-1.6e6, 1.6e6),
        ] {
            let (mut worst, mut same) = (0, 0);
            let n = 200_000;
            for _ in 0..n {
                let x = lo + (hi - lo) * lcg(&mut st);
                let (s, c) = sin_cos(x);
                worst = worst.max(ulps(s, x.sin())).max(ulps(c, x.cos()));
                same += usize::from(s == x.sin() && c == x.cos());
            }
            assert!(worst <= 1, "[{lo}, {hi}]: {worst} ulps");
            assert!(same > n * 9 / 10, "[{lo}, {hi}]: only {same} of {n} equal");
        }
    }

    /// Next to multiples of π/2, where the reduction cancels most bits.
    #[test]
    fn sin_cos_near_multiples_of_half_pi() {
        for k in 1..20_000i64 {
            let m = k as f64 * std::f64::consts::FRAC_PI_2;
            for x in [
                m,
                f64::from_bits(m.to_bits() + 1),
                f64::from_bits(m.to_bits() - 1),
            ] {
                let (s, c) = sin_cos(x);
                for (ours, lib) in [(s, x.sin()), (c, x.cos())] {
                    // Values near zero are tiny: compare them absolutely.
                    let ok = ulps(ours, lib) <= 1 || (ours - lib).abs() < 1e-30;
                    assert!(ok, "x = {x:e}: {ours:e} vs {lib:e}");
                }
            }
        }
    }

    #[test]
    fn constants_are_fdlibms_bits() {
        assert_eq!(INV_PIO2.to_bits(), 0x3FE4_5F30_6DC9_C883);
        assert_eq!(PIO2_1.to_bits(), 0x3FF9_21FB_5440_0000);
        assert_eq!(PIO2_1T.to_bits(), 0x3DD0_B461_1A62_6331);
    }

    #[test]
    fn sin_cos_edges() {
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        assert!(sin_cos(-0.0).0.is_sign_negative());
        assert!(sin_cos(f64::NAN).0.is_nan());
        assert!(sin_cos(f64::INFINITY).1.is_nan());
        let x = 1e7;
        assert_eq!(sin_cos(x), x.sin_cos());
        assert_eq!(sin_cos(1.0).0, 1.0f64.sin());
    }

    #[test]
    fn atan_is_within_an_ulp_of_the_standard_one() {
        // Every reduction interval and its ends, tiny and huge arguments,
        // and the element angle's own form atan(|e_z| / |e_y|).
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut worst = 0;
        for _ in 0..1_000_000 {
            let x = 10f64.powf(12.0 * next() - 6.0);
            worst = worst.max(ulps(atan_nonneg(x), x.atan()));
        }
        for edge in [0.4375f64, 0.6875, 1.1875, 2.4375] {
            let mut x = edge;
            for _ in 0..1000 {
                worst = worst.max(ulps(atan_nonneg(x), x.atan()));
                x = f64::from_bits(x.to_bits() - 1);
            }
        }
        for x in [0.0, 1e-300, 1e300, f64::INFINITY, 1.0] {
            worst = worst.max(ulps(atan_nonneg(x), x.atan()));
        }
        println!("atan: worst {worst} ulp against the standard library");
        assert!(worst <= 1, "{worst} ulp");
        assert_eq!(atan_nonneg(f64::INFINITY), std::f64::consts::FRAC_PI_2);
    }
}
