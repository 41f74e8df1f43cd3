//! Butterworth design as second-order sections, equal to
//! `scipy.signal.butter(N, Wn, btype, fs=fs, output='sos')` to 1e-12.
//!
//! [`butter`] follows SciPy's route exactly: the analog prototype
//! `p_k = −exp(iπm/2N)`, `m = −N+1, −N+3, …, N−1` (`buttap`), the band
//! transform with the pre-warped edges `ω = 4·tan(π·Wn/2)` (`lp2lp_zpk`,
//! `lp2hp_zpk`, `lp2bp_zpk`), the bilinear transform at fs = 2
//! (`bilinear_zpk`), and `zpk2sos` with `pairing='nearest'`, which decides
//! which zeros share a section with which poles. That pairing is why the
//! rows of an odd-order low-pass differ from a naive cascade.
//!
//! [`biquad_cascade`] builds the same high- or low-pass filter the way audio
//! code does: one biquad per conjugate pole pair with the Butterworth
//! `Q_k = 1 / (2 sin((2k+1)π/2N))`, from the `biquad` crate's cookbook
//! formulas, plus a first-order section for odd orders. Its transfer
//! function equals [`butter`]'s (a test holds the two to 1e-12 in response),
//! and for even orders its rows are SciPy's rows.

use rustfft::num_complex::Complex64 as C64;

use super::SignalError;

/// Filter band; edges in Hz, each in `(0, fs/2)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Band {
    /// Pass below the cutoff, Hz.
    Lowpass(f64),
    /// Pass above the cutoff, Hz.
    Highpass(f64),
    /// Pass between the lower and the upper edge, Hz.
    Bandpass(f64, f64),
}

/// Second-order sections, each `[b0, b1, b2, a0, a1, a2]` with `a0 = 1`.
#[derive(Debug, Clone, PartialEq)]
pub struct Sos {
    /// The sections in cascade order, as the rows of SciPy's `sos` array.
    pub sections: Vec<[f64; 6]>,
}

impl Sos {
    /// The number of sections (`⌈order/2⌉` for a low- or high-pass,
    /// `order` for a band-pass).
    pub fn n_sections(&self) -> usize {
        self.sections.len()
    }
    /// SciPy's default `sosfiltfilt` pad length:
    /// `3·(2·n_sections + 1 − min(#b2 = 0, #a2 = 0))`.
    pub fn default_padlen(&self) -> usize {
        let zb = self.sections.iter().filter(|s| s[2] == 0.0).count();
        let za = self.sections.iter().filter(|s| s[5] == 0.0).count();
        3 * (2 * self.sections.len() + 1 - zb.min(za))
    }
    /// Complex response `H(e^{jω})` at `f` Hz for sample rate `fs`.
    pub fn response(&self, f: f64, fs: f64) -> C64 {
        let w = 2.0 * std::f64::consts::PI * f / fs;
        let z1 = C64::from_polar(1.0, -w);
        let z2 = z1 * z1;
        self.sections.iter().fold(C64::new(1.0, 0.0), |h, s| {
            h * (s[0] + s[1] * z1 + s[2] * z2) / (s[3] + s[4] * z1 + s[5] * z2)
        })
    }
    /// `|H|` at `f` Hz: the gain of one causal pass.
    pub fn gain(&self, f: f64, fs: f64) -> f64 {
        self.response(f, fs).norm()
    }
}

fn validate(order: usize, band: Band, fs: f64) -> Result<(), SignalError> {
    if !(1..=10).contains(&order) {
        return Err(SignalError::Order(order));
    }
    if !(fs.is_finite() && fs > 0.0) {
        return Err(SignalError::Rate(fs));
    }
    let nyq = fs / 2.0;
    let ok = |f: f64| f.is_finite() && f > 0.0 && f < nyq;
    match band {
        Band::Lowpass(f) | Band::Highpass(f) if !ok(f) => {
            Err(SignalError::Cutoff { cutoff: f, fs, nyq })
        }
        Band::Bandpass(lo, hi) if !(ok(lo) && ok(hi) && lo < hi) => {
            Err(SignalError::Band { lo, hi })
        }
        _ => Ok(()),
    }
}

/// Butterworth filter of `order` (1–10) for sample rate `fs`, as SciPy's
/// `butter(order, Wn, btype, fs=fs, output='sos')`.
pub fn butter(order: usize, band: Band, fs: f64) -> Result<Sos, SignalError> {
    validate(order, band, fs)?;
    let n = order as i64;
    // buttap
    let mut p: Vec<C64> = (0..order)
        .map(|i| {
            let m = (-n + 1 + 2 * i as i64) as f64;
            -C64::from_polar(1.0, std::f64::consts::PI * m / (2.0 * order as f64))
        })
        .collect();
    let mut z: Vec<C64> = Vec::new();
    let mut k = 1.0f64;
    // Pre-warp at SciPy's normalised fs = 2.
    let warp = |f: f64| 4.0 * (std::f64::consts::PI * (2.0 * f / fs) / 2.0).tan();
    match band {
        Band::Lowpass(f) => {
            let wo = warp(f);
            for pi in p.iter_mut() {
                *pi *= wo;
            }
            k *= wo.powi(order as i32);
        }
        Band::Highpass(f) => {
            let wo = warp(f);
            let prod_neg_p = p.iter().fold(C64::new(1.0, 0.0), |a, pi| a * -pi);
            k *= (C64::new(1.0, 0.0) / prod_neg_p).re;
            for pi in p.iter_mut() {
                *pi = wo / *pi;
            }
            z = vec![C64::new(0.0, 0.0); order];
        }
        Band::Bandpass(lo, hi) => {
            let (w1, w2) = (warp(lo), warp(hi));
            let bw = w2 - w1;
            let wo = (w1 * w2).sqrt();
            let plp: Vec<C64> = p.iter().map(|pi| pi * bw / 2.0).collect();
            let mut pbp: Vec<C64> = plp.iter().map(|q| q + (q * q - wo * wo).sqrt()).collect();
            pbp.extend(plp.iter().map(|q| q - (q * q - wo * wo).sqrt()));
            p = pbp;
            z = vec![C64::new(0.0, 0.0); order];
            k *= bw.powi(order as i32);
        }
    }
    // bilinear_zpk at fs = 2
    let fs2 = 4.0;
    let degree = p.len() - z.len();
    let num = z.iter().fold(C64::new(1.0, 0.0), |a, zi| a * (fs2 - zi));
    let den = p.iter().fold(C64::new(1.0, 0.0), |a, pi| a * (fs2 - pi));
    k *= (num / den).re;
    let mut zz: Vec<C64> = z.iter().map(|zi| (fs2 + zi) / (fs2 - zi)).collect();
    let pz: Vec<C64> = p.iter().map(|pi| (fs2 + pi) / (fs2 - pi)).collect();
    zz.extend(std::iter::repeat_n(C64::new(-1.0, 0.0), degree));
    stable(zpk2sos_nearest(zz, pz, k), band, fs)
}

/// `sos` where every section is finite, has a numerator and is stable
/// (`|a2| < 1` and `|a1| < 1 + a2`, the triangle of a second-order
/// section's stability); else the error of an edge too small a fraction of
/// `fs` for double precision, where the poles round onto the unit circle.
fn stable(sos: Sos, band: Band, fs: f64) -> Result<Sos, SignalError> {
    let ok = |s: &[f64; 6]| {
        s.iter().all(|v| v.is_finite())
            && s[..3].iter().any(|&b| b != 0.0)
            && s[5].abs() < 1.0
            && s[4].abs() < 1.0 + s[5]
    };
    if sos.sections.iter().all(ok) {
        return Ok(sos);
    }
    let edge = match band {
        Band::Lowpass(f) | Band::Highpass(f) | Band::Bandpass(f, _) => f,
    };
    Err(SignalError::Unresolved { edge, fs })
}

/// SciPy's `_cplxreal`: complex values with positive imaginary part (one of
/// each conjugate pair), then the real ones, each sorted by real part.
fn cplxreal(v: &[C64]) -> (Vec<C64>, Vec<C64>) {
    let tol = 100.0 * f64::EPSILON;
    let mut s: Vec<C64> = v.to_vec();
    s.sort_by(|a, b| {
        a.re.total_cmp(&b.re)
            .then(a.im.abs().total_cmp(&b.im.abs()))
    });
    let (mut c, mut r) = (Vec::new(), Vec::new());
    for x in s {
        if x.im.abs() <= tol * x.norm() {
            r.push(C64::new(x.re, 0.0));
        } else if x.im > 0.0 {
            c.push(x);
        }
    }
    (c, r)
}

fn is_real(x: C64) -> bool {
    x.im == 0.0
}

/// Index into `from` of the element nearest `to` that is real (`real`) or
/// complex (`!real`).
fn nearest_idx(from: &[C64], to: C64, real: bool) -> usize {
    let mut order: Vec<usize> = (0..from.len()).collect();
    order.sort_by(|&a, &b| (from[a] - to).norm().total_cmp(&(from[b] - to).norm()));
    order
        .into_iter()
        .find(|&i| is_real(from[i]) == real)
        .unwrap_or(0)
}

fn argmin_by(v: &[C64], f: impl Fn(C64) -> f64) -> usize {
    let mut best = 0;
    for i in 1..v.len() {
        if f(v[i]) < f(v[best]) {
            best = i;
        }
    }
    best
}

/// SciPy's `zpk2sos(z, p, k, pairing='nearest')` for a digital filter.
fn zpk2sos_nearest(mut z: Vec<C64>, mut p: Vec<C64>, k: f64) -> Sos {
    let zero = C64::new(0.0, 0.0);
    while p.len() < z.len() {
        p.push(zero);
    }
    while z.len() < p.len() {
        z.push(zero);
    }
    let n_sections = p.len().div_ceil(2);
    if p.len() % 2 == 1 {
        p.push(zero);
        z.push(zero);
    }
    let (zc, zr) = cplxreal(&z);
    let (pc, pr) = cplxreal(&p);
    let mut z: Vec<C64> = zc.into_iter().chain(zr).collect();
    let mut p: Vec<C64> = pc.into_iter().chain(pr).collect();
    let mut secs: Vec<([C64; 2], [C64; 2])> = Vec::with_capacity(n_sections);
    for _ in 0..n_sections {
        let i1 = argmin_by(&p, |x| (1.0 - x.norm()).abs());
        let p1 = p.remove(i1);
        let (p2, z1, z2);
        if is_real(p1) && p.iter().filter(|x| is_real(**x)).count() == 0 {
            let zi = nearest_idx(&z, p1, true);
            z1 = z.remove(zi);
            p2 = zero;
            z2 = zero;
        } else {
            let zi = if !is_real(p1) && z.iter().filter(|x| is_real(**x)).count() == 1 {
                nearest_idx(&z, p1, false)
            } else {
                argmin_by(&z, |x| (p1 - x).norm())
            };
            z1 = z.remove(zi);
            if !is_real(p1) {
                p2 = p1.conj();
                if !is_real(z1) {
                    z2 = z1.conj();
                } else {
                    let zi2 = nearest_idx(&z, p1, true);
                    z2 = z.remove(zi2);
                }
            } else if !is_real(z1) {
                z2 = z1.conj();
                let pi2 = nearest_idx(&p, z1, true);
                p2 = p.remove(pi2);
            } else {
                let idx: Vec<usize> = (0..p.len()).filter(|&i| is_real(p[i])).collect();
                let mut best = idx[0];
                for &i in &idx {
                    if (p[i].norm() - 1.0).abs() < (p[best].norm() - 1.0).abs() {
                        best = i;
                    }
                }
                p2 = p.remove(best);
                let zi2 = nearest_idx(&z, p2, true);
                z2 = z.remove(zi2);
            }
        }
        secs.push(([p1, p2], [z1, z2]));
    }
    secs.reverse();
    let sections = secs
        .iter()
        .enumerate()
        .map(|(i, (ps, zs))| {
            let g = if i == 0 { k } else { 1.0 };
            let b1 = -(zs[0] + zs[1]);
            let b2 = zs[0] * zs[1];
            let a1 = -(ps[0] + ps[1]);
            let a2 = ps[0] * ps[1];
            [g, g * b1.re, g * b2.re, 1.0, a1.re, a2.re]
        })
        .collect();
    Sos { sections }
}

/// The Butterworth `Q` of each conjugate pole pair of an order-`n` filter,
/// ascending (the order SciPy puts sections in: worst pole last).
pub fn butterworth_q(order: usize) -> Vec<f64> {
    let n = order as f64;
    let mut q: Vec<f64> = (0..order / 2)
        .map(|k| 1.0 / (2.0 * (std::f64::consts::PI * (2 * k + 1) as f64 / (2.0 * n)).sin()))
        .collect();
    q.sort_by(f64::total_cmp);
    q
}

/// A high- or low-pass built as a cascade of `biquad` sections with the
/// Butterworth Q values (plus a first-order section for odd orders), the
/// overall gain moved to the first section as SciPy does.
pub fn biquad_cascade(order: usize, band: Band, fs: f64) -> Result<Sos, SignalError> {
    use biquad::{Coefficients, ToHertz, Type};
    validate(order, band, fs)?;
    let (ty, fc) = match band {
        Band::Lowpass(f) => (Type::LowPass, f),
        Band::Highpass(f) => (Type::HighPass, f),
        Band::Bandpass(..) => return Err(SignalError::Invalid(
            "the biquad cascade builds high- and low-pass filters only; use butter() for band-pass"
                .into(),
        )),
    };
    let mut sections = Vec::new();
    if order % 2 == 1 {
        // First-order section by the bilinear transform with pre-warping:
        // K = tan(π fc / fs); LP: K/(1+K)·(1 + z⁻¹), HP: 1/(1+K)·(1 − z⁻¹).
        let kk = (std::f64::consts::PI * fc / fs).tan();
        let a1 = (kk - 1.0) / (kk + 1.0);
        let (b0, b1) = match band {
            Band::Lowpass(_) => (kk / (1.0 + kk), kk / (1.0 + kk)),
            _ => (1.0 / (1.0 + kk), -1.0 / (1.0 + kk)),
        };
        sections.push([b0, b1, 0.0, 1.0, a1, 0.0]);
    }
    for q in butterworth_q(order) {
        let c = Coefficients::<f64>::from_params(ty, fs.hz(), fc.hz(), q)
            .map_err(|e| SignalError::Invalid(format!("biquad design failed: {e:?}")))?;
        sections.push([c.b0, c.b1, c.b2, 1.0, c.a1, c.a2]);
    }
    // Normalise every section's numerator to a leading 1 and carry the gain.
    let mut gain = 1.0;
    for s in sections.iter_mut() {
        let g = s[0];
        gain *= g;
        s[0] = 1.0;
        s[1] /= g;
        s[2] /= g;
    }
    let s0 = &mut sections[0];
    s0[0] *= gain;
    s0[1] *= gain;
    s0[2] *= gain;
    stable(Sos { sections }, band, fs)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn q_values() {
        let q = butterworth_q(4);
        assert!((q[0] - 0.541196100146197).abs() < 1e-14);
        assert!((q[1] - 1.3065629648763766).abs() < 1e-14);
        assert!((butterworth_q(2)[0] - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-15);
    }

    #[test]
    fn rejects_impossible_designs() {
        assert_eq!(
            butter(0, Band::Highpass(1.0), 100.0),
            Err(SignalError::Order(0))
        );
        assert_eq!(
            butter(11, Band::Highpass(1.0), 100.0),
            Err(SignalError::Order(11))
        );
        assert!(matches!(
            butter(2, Band::Highpass(60.0), 100.0),
            Err(SignalError::Cutoff { .. })
        ));
        assert!(matches!(
            butter(2, Band::Bandpass(5.0, 2.0), 100.0),
            Err(SignalError::Band { .. })
        ));
    }

    #[test]
    fn refuses_designs_that_round_to_an_unstable_filter() {
        // At 1e-300 of fs every pole rounds onto z = 1 (the chain wrote NaN
        // with exit 0); at 1e-6 of fs the design still holds. Both ways of
        // designing, every band, low and high orders.
        for order in [1, 2, 4, 10] {
            for band in [
                Band::Highpass(1e-300),
                Band::Lowpass(1e-300),
                Band::Bandpass(1e-300, 1.0),
            ] {
                let e = butter(order, band, 200.0).unwrap_err();
                assert_eq!(
                    e,
                    SignalError::Unresolved {
                        edge: 1e-300,
                        fs: 200.0
                    }
                );
                assert!(
                    e.to_string()
                        .starts_with("edge 1e-300 Hz at fs 200 Hz: too small a fraction"),
                    "{e}"
                );
                if !matches!(band, Band::Bandpass(..)) {
                    assert!(matches!(
                        biquad_cascade(order, band, 200.0),
                        Err(SignalError::Unresolved { .. })
                    ));
                }
            }
            for band in [
                Band::Highpass(2e-4),
                Band::Lowpass(2e-4),
                Band::Bandpass(2e-4, 1.0),
            ] {
                let sos = butter(order, band, 200.0).unwrap();
                assert!(
                    sos.sections.iter().all(|s| s[5].abs() < 1.0),
                    "{order} {band:?}"
                );
            }
        }
    }
}
