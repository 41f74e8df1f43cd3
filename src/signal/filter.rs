//! Filtering with second-order sections, as SciPy's `sosfilt`,
//! `sosfilt_zi` and `sosfiltfilt`.
//!
//! Each section is the transposed direct form II
//! `y = b0·x + s0; s0 = b1·x − a1·y + s1; s1 = b2·x − a2·y`, run sample-major
//! through all sections so that the signal is read once. Signals of
//! 4·2^16 samples or more, through a filter whose zero-input response dies
//! out well within a chunk, are split into chunks that are filtered in parallel
//! from the zero state and then corrected, in order, by the zero-input
//! response from each chunk's true starting state; the result equals the
//! serial recursion to rounding, and the chunk layout depends only on the
//! signal's length, never on the thread count. The hot loops allocate
//! nothing.

use super::butterworth::Sos;
use super::stream::{Copied, Dir, InPlace};
use super::sweep::sweep;
use super::SignalError;

/// Run `sos` over `x` in place from the state `zi` (one `[s0, s1]` per
/// section), leaving the final state in `zi`. Long signals are swept in
/// parallel chunks (see the [module docs](crate::signal::filter)), equal to the serial
/// recursion to rounding.
pub fn sosfilt_inplace(sos: &Sos, x: &mut [f64], zi: &mut [[f64; 2]]) {
    sweep(sos, InPlace(x), zi, Dir::Forward);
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

/// A signal that [`FiltFilt`] can filter without it being a slice: its
/// samples for the padding, and a forward sweep of the whole of it.
pub trait Source: Sync {
    /// Samples in the signal.
    fn len(&self) -> usize;
    /// Whether the signal has no samples.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Sample `i` (any order; used for the padding only).
    fn at(&self, i: usize) -> f64;
    /// Filter the whole signal forward into `dst` from `state`.
    fn sweep_forward(&self, sos: &Sos, dst: &mut [f64], state: &mut [[f64; 2]]);
}

impl Source for [f64] {
    fn len(&self) -> usize {
        <[f64]>::len(self)
    }
    fn at(&self, i: usize) -> f64 {
        self[i]
    }
    fn sweep_forward(&self, sos: &Sos, dst: &mut [f64], state: &mut [[f64; 2]]) {
        sweep(sos, Copied { src: self, dst }, state, Dir::Forward);
    }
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
    /// The forward pass over the signal, and over the two pads.
    ext: Vec<f64>,
    pads: Vec<f64>,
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
            pads: Vec::new(),
        }
    }
    /// The odd-reflection padding at each end, samples.
    pub fn padlen(&self) -> usize {
        self.padlen
    }
    /// The filter design.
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
        self.apply_source_into(x, out)
    }

    /// [`FiltFilt::apply_into`] on any [`Source`], such as a running
    /// integral that is never written out
    /// ([`super::integrate::Cumtrapz`]).
    pub fn apply_source_into<S: Source + ?Sized>(
        &mut self,
        x: &S,
        out: &mut [f64],
    ) -> Result<(), SignalError> {
        let n = x.len();
        let pl = self.padlen;
        if n <= pl {
            return Err(SignalError::TooShort { len: n, padlen: pl });
        }
        assert_eq!(out.len(), n);
        // The pads live apart from the middle, so that the long buffer keeps
        // its allocation's alignment against x and out.
        self.ext.resize(n, 0.0);
        self.pads.resize(2 * pl, 0.0);
        let (pre, post) = self.pads.split_at_mut(pl);
        let mid = &mut self.ext[..];
        let (x0, xn) = (x.at(0), x.at(n - 1));
        for i in 0..pl {
            pre[i] = 2.0 * x0 - x.at(pl - i);
            post[i] = 2.0 * xn - x.at(n - 2 - i);
        }
        // Forward over [pad | x | pad], reading x where it is.
        let e0 = pre.first().copied().unwrap_or(x0);
        for (s, z) in self.state.iter_mut().zip(&self.zi) {
            *s = [z[0] * e0, z[1] * e0];
        }
        sweep(&self.sos, InPlace(pre), &mut self.state, Dir::Forward);
        x.sweep_forward(&self.sos, mid, &mut self.state);
        sweep(&self.sos, InPlace(post), &mut self.state, Dir::Forward);
        // Backward from the end, writing the middle straight into out; the
        // leading pad's backward output is never used, so it is not computed.
        let y0 = post.last().copied().unwrap_or(mid[n - 1]);
        for (s, z) in self.state.iter_mut().zip(&self.zi) {
            *s = [z[0] * y0, z[1] * y0];
        }
        sweep(&self.sos, InPlace(post), &mut self.state, Dir::Backward);
        sweep(
            &self.sos,
            Copied { src: mid, dst: out },
            &mut self.state,
            Dir::Backward,
        );
        Ok(())
    }

    /// [`FiltFilt::apply_into`] into a new vector.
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
