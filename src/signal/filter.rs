//! Filtering with second-order sections, as SciPy's `sosfilt`,
//! `sosfilt_zi` and `sosfiltfilt`.
//!
//! Each section is the transposed direct form II
//! `y = b0·x + s0; s0 = b1·x − a1·y + s1; s1 = b2·x − a2·y`, run sample-major
//! through all sections so that the signal is read once. The hot loop
//! allocates nothing.

use super::butterworth::Sos;
use super::SignalError;

/// Run `sos` over `x` in place from the state `zi` (one `[s0, s1]` per
/// section), leaving the final state in `zi`.
pub fn sosfilt_inplace(sos: &Sos, x: &mut [f64], zi: &mut [[f64; 2]]) {
    assert_eq!(zi.len(), sos.sections.len(), "one state per section");
    // Specialise the common section counts so the state lives in registers.
    match sos.sections.len() {
        1 => run::<1>(sos, x, zi),
        2 => run::<2>(sos, x, zi),
        3 => run::<3>(sos, x, zi),
        4 => run::<4>(sos, x, zi),
        5 => run::<5>(sos, x, zi),
        _ => run_dyn(sos, x, zi),
    }
}

fn run<const N: usize>(sos: &Sos, x: &mut [f64], zi: &mut [[f64; 2]]) {
    let mut c = [[0.0f64; 5]; N];
    let mut s = [[0.0f64; 2]; N];
    for j in 0..N {
        let q = &sos.sections[j];
        c[j] = [q[0], q[1], q[2], q[4], q[5]];
        s[j] = zi[j];
    }
    for v in x.iter_mut() {
        let mut u = *v;
        for j in 0..N {
            let [b0, b1, b2, a1, a2] = c[j];
            let y = b0 * u + s[j][0];
            s[j][0] = b1 * u - a1 * y + s[j][1];
            s[j][1] = b2 * u - a2 * y;
            u = y;
        }
        *v = u;
    }
    zi.copy_from_slice(&s);
}

fn run_dyn(sos: &Sos, x: &mut [f64], zi: &mut [[f64; 2]]) {
    for v in x.iter_mut() {
        let mut u = *v;
        for (q, s) in sos.sections.iter().zip(zi.iter_mut()) {
            let y = q[0] * u + s[0];
            s[0] = q[1] * u - q[4] * y + s[1];
            s[1] = q[2] * u - q[5] * y;
            u = y;
        }
        *v = u;
    }
}

/// `scipy.signal.sosfilt(sos, x)`: causal filtering from a zero state.
pub fn sosfilt(sos: &Sos, x: &[f64]) -> Vec<f64> {
    let mut y = x.to_vec();
    let mut zi = vec![[0.0; 2]; sos.n_sections()];
    sosfilt_inplace(sos, &mut y, &mut zi);
    y
}

/// `scipy.signal.sosfilt_zi(sos)`: the state of each section for a step
/// response at steady state, for a unit input.
///
/// For one section (`a0 = 1`), `lfilter_zi` solves `(I − Aᵀ) z = B` with
/// `B = b[1:] − a[1:]·b0`, which gives `z0 = (B0 + B1)/(1 + a1 + a2)`,
/// `z1 = B1 − a2·z0`; each later section is scaled by the DC gain of the ones
/// before it.
pub fn sosfilt_zi(sos: &Sos) -> Vec<[f64; 2]> {
    let mut scale = 1.0;
    sos.sections
        .iter()
        .map(|s| {
            let (b0, b1, b2, a1, a2) = (s[0], s[1], s[2], s[4], s[5]);
            let bb0 = b1 - a1 * b0;
            let bb1 = b2 - a2 * b0;
            let z0 = (bb0 + bb1) / (1.0 + a1 + a2);
            let z1 = bb1 - a2 * z0;
            let out = [scale * z0, scale * z1];
            scale *= (b0 + b1 + b2) / (1.0 + a1 + a2);
            out
        })
        .collect()
}

/// Causal filtering from steady-state initial conditions (`sosfilt_zi`
/// scaled by the first sample), which avoids the start-up transient.
pub fn sosfilt_steady(sos: &Sos, x: &[f64]) -> Vec<f64> {
    let mut y = x.to_vec();
    if let Some(&x0) = x.first() {
        let mut zi: Vec<[f64; 2]> = sosfilt_zi(sos)
            .into_iter()
            .map(|[a, b]| [a * x0, b * x0])
            .collect();
        sosfilt_inplace(sos, &mut y, &mut zi);
    }
    y
}

/// A reusable zero-phase filter: the design, its `sosfilt_zi`, and a
/// scratch buffer, planned once and run many times without reallocating
/// (the rustfft way).
#[derive(Debug, Clone)]
pub struct FiltFilt {
    sos: Sos,
    zi: Vec<[f64; 2]>,
    state: Vec<[f64; 2]>,
    padlen: usize,
    ext: Vec<f64>,
}

impl FiltFilt {
    /// `padlen`: `None` for SciPy's default `3·(2·n_sections + 1 − zeros)`.
    pub fn new(sos: Sos, padlen: Option<usize>) -> Self {
        let zi = sosfilt_zi(&sos);
        let padlen = padlen.unwrap_or_else(|| sos.default_padlen());
        let n = sos.n_sections();
        Self {
            sos,
            zi,
            state: vec![[0.0; 2]; n],
            padlen,
            ext: Vec::new(),
        }
    }
    pub fn padlen(&self) -> usize {
        self.padlen
    }
    pub fn sos(&self) -> &Sos {
        &self.sos
    }

    /// `scipy.signal.sosfiltfilt(sos, x, padtype='odd', padlen=padlen)`,
    /// written into `out` (same length as `x`; `out` may not alias `x`).
    ///
    /// The signal is extended at each end by its odd reflection
    /// (`2·x[0] − x[padlen..0]`), filtered forward from `zi·x_ext[0]`, then
    /// backward from `zi·y[-1]`, and the extension is cut off.
    pub fn apply_into(&mut self, x: &[f64], out: &mut [f64]) -> Result<(), SignalError> {
        let n = x.len();
        let pl = self.padlen;
        if n <= pl {
            return Err(SignalError::TooShort { len: n, padlen: pl });
        }
        assert_eq!(out.len(), n);
        let total = n + 2 * pl;
        self.ext.resize(total, 0.0);
        let ext = &mut self.ext;
        let (x0, xn) = (x[0], x[n - 1]);
        for i in 0..pl {
            ext[i] = 2.0 * x0 - x[pl - i];
            ext[pl + n + i] = 2.0 * xn - x[n - 2 - i];
        }
        ext[pl..pl + n].copy_from_slice(x);
        let e0 = ext[0];
        for (s, z) in self.state.iter_mut().zip(&self.zi) {
            *s = [z[0] * e0, z[1] * e0];
        }
        sosfilt_inplace(&self.sos, ext, &mut self.state);
        ext.reverse();
        let y0 = ext[0];
        for (s, z) in self.state.iter_mut().zip(&self.zi) {
            *s = [z[0] * y0, z[1] * y0];
        }
        sosfilt_inplace(&self.sos, ext, &mut self.state);
        // ext is reversed: out[i] = ext[total - 1 - (pl + i)].
        for (i, o) in out.iter_mut().enumerate() {
            *o = ext[total - 1 - pl - i];
        }
        Ok(())
    }

    pub fn apply(&mut self, x: &[f64]) -> Result<Vec<f64>, SignalError> {
        let mut out = vec![0.0; x.len()];
        self.apply_into(x, &mut out)?;
        Ok(out)
    }
}

/// `scipy.signal.sosfiltfilt(sos, x)` with the default odd padding, or
/// `padlen` samples of it.
pub fn sosfiltfilt(sos: &Sos, x: &[f64], padlen: Option<usize>) -> Result<Vec<f64>, SignalError> {
    FiltFilt::new(sos.clone(), padlen).apply(x)
}
