//! What a sweep runs over and what it feeds the filter: the direction
//! ([`Dir`]), the signal ([`Stream`]: a buffer filtered in place, or a
//! source filtered into a separate output) and the per-sample transform
//! before the filter ([`Pre`]: the samples as they are, or their running
//! trapezoid integral `v[i] = v[i−1] + (x[i] + x[i−1])·h`, docs/model.md
//! §7.4). The vocabulary of `sweep.rs` and of its callers in `filter.rs`
//! and `integrate.rs`.

/// Which way a sweep runs through the signal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dir {
    /// From the first sample to the last.
    Forward,
    /// From the last sample to the first (the second pass of `sosfiltfilt`).
    Backward,
}

/// A signal being swept: read sample `i`, write its filtered value. In place
/// or from a source into a separate output.
pub trait Stream: Send + Sized {
    /// Samples in the signal.
    fn len(&self) -> usize;
    /// Input sample `i`.
    fn read(&self, i: usize) -> f64;
    /// Set output sample `i`.
    fn write(&mut self, i: usize, v: f64);
    /// The output written so far (for the zero-input correction).
    fn out(&mut self) -> &mut [f64];
    /// The samples before `mid` and from `mid` on, as two streams.
    fn split_at(self, mid: usize) -> (Self, Self);
}

/// Filter a buffer in place.
pub struct InPlace<'a>(pub &'a mut [f64]);

impl Stream for InPlace<'_> {
    fn len(&self) -> usize {
        self.0.len()
    }
    #[inline(always)]
    fn read(&self, i: usize) -> f64 {
        self.0[i]
    }
    #[inline(always)]
    fn write(&mut self, i: usize, v: f64) {
        self.0[i] = v;
    }
    fn out(&mut self) -> &mut [f64] {
        self.0
    }
    fn split_at(self, mid: usize) -> (Self, Self) {
        let (a, b) = self.0.split_at_mut(mid);
        (InPlace(a), InPlace(b))
    }
}

/// Filter `src` into `dst` (equal lengths), saving the copy a separate
/// pass would take.
pub struct Copied<'a> {
    /// The input.
    pub src: &'a [f64],
    /// The output.
    pub dst: &'a mut [f64],
}

impl Stream for Copied<'_> {
    fn len(&self) -> usize {
        self.dst.len()
    }
    #[inline(always)]
    fn read(&self, i: usize) -> f64 {
        self.src[i]
    }
    #[inline(always)]
    fn write(&mut self, i: usize, v: f64) {
        self.dst[i] = v;
    }
    fn out(&mut self) -> &mut [f64] {
        self.dst
    }
    fn split_at(self, mid: usize) -> (Self, Self) {
        let (s0, s1) = self.src.split_at(mid);
        let (d0, d1) = self.dst.split_at_mut(mid);
        (Copied { src: s0, dst: d0 }, Copied { src: s1, dst: d1 })
    }
}

/// What the kernel does to each sample it reads before filtering it: kept
/// per chunk in registers, so that a running integral costs one addition
/// and no pass of its own.
pub trait Pre: Copy + Send + Sync {
    /// The value to filter for the next input sample `x`.
    fn apply(&mut self, x: f64) -> f64;
}

/// Filter the samples as they are.
#[derive(Debug, Clone, Copy)]
pub struct Identity;

impl Pre for Identity {
    #[inline(always)]
    fn apply(&mut self, x: f64) -> f64 {
        x
    }
}

/// Filter the running trapezoid integral `v[i] = v[i−1] + (x[i] + x[i−1])·h`
/// of the samples: the state before the next sample.
#[derive(Debug, Clone, Copy)]
pub struct Integral {
    /// Half the sample step, in the input's time unit.
    pub h: f64,
    /// `v[i−1]`.
    pub acc: f64,
    /// `x[i−1]`.
    pub prev: f64,
}

impl Pre for Integral {
    #[inline(always)]
    fn apply(&mut self, x: f64) -> f64 {
        self.acc += (x + self.prev) * self.h;
        self.prev = x;
        self.acc
    }
}
