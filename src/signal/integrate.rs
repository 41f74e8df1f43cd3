//! Integration: the cumulative trapezoid (`scipy.integrate.cumulative_
//! trapezoid`, initial 0), a spectral integrator, the gain of both at a
//! frequency, and the paper's chain (Sec. V; docs/model.md §7.4): high-pass,
//! trapezoid, high-pass, trapezoid, high-pass.

use rustfft::num_complex::Complex64;

use super::butterworth::{butter, Band, Sos};
use super::filter::{FiltFilt, Source};
use super::stream::{Copied, Dir, Integral, Pre};
use super::sweep::sweep_with;
use super::SignalError;

/// Cumulative trapezoid with a uniform step: `y[0] = 0`,
/// `y[i] = y[i−1] + (x[i] + x[i−1])·dx/2`.
pub fn cumtrapz(x: &[f64], dx: f64) -> Vec<f64> {
    let mut y = vec![0.0; x.len()];
    cumtrapz_into(x, dx, &mut y);
    y
}

/// [`cumtrapz`] into a caller's buffer.
///
/// Long inputs are summed in parallel ([`Cumtrapz`]); the result differs
/// from the serial running sum only by the rounding of the block offsets.
pub fn cumtrapz_into(x: &[f64], dx: f64, y: &mut [f64]) {
    use rayon::prelude::*;
    assert_eq!(x.len(), y.len());
    let c = Cumtrapz::new(x, dx);
    let span = Cumtrapz::BLOCK * 16;
    y.par_chunks_mut(span)
        .enumerate()
        .for_each(|(k, yc)| c.fill(k * span, yc));
}

/// The cumulative trapezoid of `x` (uniform step `dx`, initial 0) as a
/// signal that need not be written out: the integral at the start of every
/// block of [`Cumtrapz::BLOCK`] samples is summed once (one parallel read
/// of `x`); then any sample costs at most a block of additions, and a
/// forward sweep one addition per sample. The chain filters it directly
/// (it is a [`Source`]), which saves writing the integral and reading it
/// back.
pub struct Cumtrapz<'a> {
    x: &'a [f64],
    h: f64,
    /// `starts[b]` = the integral at sample `b·BLOCK`.
    starts: Vec<f64>,
}

impl<'a> Cumtrapz<'a> {
    /// Samples per block whose starting integral is stored.
    pub const BLOCK: usize = 4096;

    /// The integral of `x` at step `dx` (in `x`'s time unit, usually s).
    pub fn new(x: &'a [f64], dx: f64) -> Self {
        use rayon::prelude::*;
        let h = 0.5 * dx;
        let n = x.len();
        let blocks = n.div_ceil(Self::BLOCK);
        // Block b holds the increments i in (b·BLOCK, (b+1)·BLOCK]:
        // Σ (x[i] + x[i−1]) = 2·Σ_{lo..=hi} x[i] − x[hi] + x[lo−1], the sum in
        // four accumulators so that it is not one long chain of additions.
        let sums: Vec<f64> = (0..blocks.saturating_sub(1))
            .into_par_iter()
            .with_min_len(64)
            .map(|b| {
                let lo = b * Self::BLOCK + 1;
                let hi = ((b + 1) * Self::BLOCK).min(n - 1);
                let seg = &x[lo..=hi];
                let mut acc = [0.0; 4];
                let mut quads = seg.chunks_exact(4);
                for q in &mut quads {
                    for (a, v) in acc.iter_mut().zip(q) {
                        *a += v;
                    }
                }
                let tail: f64 = quads.remainder().iter().sum();
                let total = (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail;
                (2.0 * total - x[hi] + x[lo - 1]) * h
            })
            .collect();
        let mut starts = Vec::with_capacity(blocks.max(1));
        let mut acc = 0.0;
        starts.push(0.0);
        for s in sums {
            acc += s;
            starts.push(acc);
        }
        Self { x, h, starts }
    }

    /// Samples in the integral (as in `x`).
    pub fn len(&self) -> usize {
        self.x.len()
    }
    /// Whether `x` is empty.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// The integral at sample `i`.
    pub fn value(&self, i: usize) -> f64 {
        let b = i / Self::BLOCK;
        let mut acc = self.starts[b];
        for j in b * Self::BLOCK + 1..=i {
            acc += (self.x[j] + self.x[j - 1]) * self.h;
        }
        acc
    }

    /// The running-integral state before sample `i`, for a sweep that starts
    /// there. At 0 it is chosen so that the first step gives exactly 0.
    pub(crate) fn state_at(&self, i: usize) -> Integral {
        if i == 0 {
            let x0 = self.x.first().copied().unwrap_or(0.0);
            Integral {
                h: self.h,
                acc: -((x0 + x0) * self.h),
                prev: x0,
            }
        } else {
            Integral {
                h: self.h,
                acc: self.value(i - 1),
                prev: self.x[i - 1],
            }
        }
    }

    /// The integral at samples `start..start + out.len()`.
    pub fn fill(&self, start: usize, out: &mut [f64]) {
        let mut st = self.state_at(start);
        for (o, &x) in out.iter_mut().zip(&self.x[start..]) {
            *o = st.apply(x);
        }
    }
}

impl Source for Cumtrapz<'_> {
    fn len(&self) -> usize {
        self.x.len()
    }
    fn at(&self, i: usize) -> f64 {
        self.value(i)
    }
    fn sweep_forward(&self, sos: &Sos, dst: &mut [f64], state: &mut [[f64; 2]]) {
        sweep_with(
            sos,
            Copied { src: self.x, dst },
            state,
            Dir::Forward,
            &|i| self.state_at(i),
        );
    }
}

/// Cumulative trapezoid over non-uniform times `t`.
pub fn cumtrapz_t(x: &[f64], t: &[f64]) -> Vec<f64> {
    assert_eq!(x.len(), t.len());
    let mut y = vec![0.0; x.len()];
    let mut acc = 0.0;
    for i in 1..x.len() {
        acc += 0.5 * (x[i] + x[i - 1]) * (t[i] - t[i - 1]);
        y[i] = acc;
    }
    y
}

/// Amplitude gain of one trapezoidal integration of a sinusoid at `f` Hz,
/// relative to the exact integral: `(x/2)/tan(x/2)`, `x = 2π·f/fs`.
/// At 17.55 Hz and 100 Hz: 0.896; at 200 Hz: 0.974.
pub fn trapezoid_gain(f: f64, fs: f64) -> f64 {
    let x = 2.0 * std::f64::consts::PI * f / fs;
    if x == 0.0 {
        1.0
    } else {
        (x / 2.0) / (x / 2.0).tan()
    }
}

/// Integrate `x` `times` times in the frequency domain: `X(f)/(j2πf)` per
/// pass, with the DC bin and every bin below `cutoff_hz` zeroed (an ideal
/// high-pass). `taper` is the Tukey fraction (0 = none) applied before the
/// transform to soften the wrap-around at the ends.
pub fn integrate_spectral(x: &[f64], fs: f64, cutoff_hz: f64, times: u32, taper: f64) -> Vec<f64> {
    let n = x.len();
    if n == 0 {
        return Vec::new();
    }
    let w = tukey(n, taper);
    let tapered: Vec<f64> = x.iter().zip(&w).map(|(v, w)| v * w).collect();
    // The Nyquist bin's frequency as apply_response computes it.
    let nyquist = (n / 2) as f64 * (fs / n as f64);
    super::spectrum::apply_response(&tapered, fs, |f| {
        if f == 0.0 || f.abs() < cutoff_hz || (n % 2 == 0 && f == nyquist) {
            Complex64::new(0.0, 0.0)
        } else {
            Complex64::new(0.0, 2.0 * std::f64::consts::PI * f)
                .powu(times)
                .inv()
        }
    })
}

/// Tukey window with taper fraction `alpha` (0: rectangular, 1: Hann).
pub fn tukey(n: usize, alpha: f64) -> Vec<f64> {
    let alpha = alpha.clamp(0.0, 1.0);
    if alpha == 0.0 || n < 2 {
        return vec![1.0; n];
    }
    let edge = alpha * (n - 1) as f64 / 2.0;
    (0..n)
        .map(|i| {
            let i = i as f64;
            let m = (n - 1) as f64;
            if i < edge {
                0.5 * (1.0 - (std::f64::consts::PI * i / edge).cos())
            } else if i > m - edge {
                0.5 * (1.0 - (std::f64::consts::PI * (m - i) / edge).cos())
            } else {
                1.0
            }
        })
        .collect()
}

crate::error::choice! {
    /// How the chain integrates.
    pub enum Method("integration method") {
        /// The paper's: Butterworth high-pass before each trapezoid and
        /// after the last.
        Trapezoid = "trapezoid",
        /// FFT, divide by jω, bins below the cutoff zeroed.
        Spectral = "spectral",
    }
}

/// The paper's acceleration → velocity → displacement chain, configurable
/// (docs/model.md §7.4). The default is order 4 at 1 Hz, zero-phase,
/// trapezoid.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainConfig {
    /// Butterworth high-pass order, 1 to 10.
    pub order: usize,
    /// High-pass cutoff, Hz (for the spectral method, the bins below it are
    /// zeroed).
    pub cutoff_hz: f64,
    /// Zero-phase (`sosfiltfilt`) or causal (`sosfilt` from rest).
    pub zero_phase: bool,
    /// How to integrate.
    pub method: Method,
    /// Tukey taper fraction for the spectral method.
    pub taper: f64,
    /// `sosfiltfilt` pad length; `None` for SciPy's default.
    pub padlen: Option<usize>,
}

impl Default for ChainConfig {
    fn default() -> Self {
        Self {
            order: 4,
            cutoff_hz: 1.0,
            zero_phase: true,
            method: Method::Trapezoid,
            taper: 0.0,
            padlen: None,
        }
    }
}

/// Make `v` hold `n` samples: kept as it is when it already does, else a
/// fresh zeroed allocation (`calloc`: the pages are faulted in by the
/// filters' parallel writes, not by a serial fill here).
fn fit(v: &mut Vec<f64>, n: usize) {
    if v.len() != n {
        *v = vec![0.0; n];
    }
}

/// Velocity and displacement from the chain; each is the chain's output
/// after that stage's filter.
#[derive(Debug, Clone, Default)]
pub struct ChainOutput {
    /// The filtered first integral, in the input's unit times s (m/s for an
    /// acceleration in m/s²).
    pub velocity: Vec<f64>,
    /// The filtered second integral, in the input's unit times s² (m for
    /// m/s²); empty when only one integration was asked for.
    pub displacement: Vec<f64>,
}

/// The chain planned once for a sample rate: the filter designed, its
/// buffers ready.
pub struct Chain {
    cfg: ChainConfig,
    fs: f64,
    hp: Option<FiltFilt>,
    sos: Option<Sos>,
}

impl Chain {
    /// Plan the chain for sample rate `fs` (Hz): designs the high-pass for
    /// the trapezoid method. Fails on a bad rate, order or cutoff.
    pub fn new(cfg: ChainConfig, fs: f64) -> Result<Self, SignalError> {
        if !(fs.is_finite() && fs > 0.0) {
            return Err(SignalError::Rate(fs));
        }
        let (hp, sos) = match cfg.method {
            Method::Trapezoid => {
                let sos = butter(cfg.order, Band::Highpass(cfg.cutoff_hz), fs)?;
                (Some(FiltFilt::new(sos.clone(), cfg.padlen)), Some(sos))
            }
            Method::Spectral => {
                if !(cfg.cutoff_hz >= 0.0 && cfg.cutoff_hz < fs / 2.0) {
                    return Err(SignalError::Cutoff {
                        cutoff: cfg.cutoff_hz,
                        fs,
                        nyq: fs / 2.0,
                    });
                }
                (None, None)
            }
        };
        Ok(Self { cfg, fs, hp, sos })
    }

    /// The configuration it was planned with.
    pub fn config(&self) -> &ChainConfig {
        &self.cfg
    }

    /// The high-pass design, for the trapezoid method.
    pub fn sos(&self) -> Option<&Sos> {
        self.sos.as_ref()
    }

    /// One high-pass stage from `x` into `out` (equal lengths).
    fn highpass_into<S: Source + ?Sized>(
        &mut self,
        x: &S,
        out: &mut [f64],
    ) -> Result<(), SignalError> {
        if self.cfg.zero_phase {
            let hp = self
                .hp
                .as_mut()
                .ok_or_else(|| SignalError::Invalid("no filter".into()))?;
            hp.apply_source_into(x, out)?;
        } else if let Some(sos) = &self.sos {
            let mut zi = vec![[0.0; 2]; sos.n_sections()];
            x.sweep_forward(sos, out, &mut zi);
        }
        Ok(())
    }

    /// Run the chain on an acceleration: `times` = 1 gives velocity only.
    pub fn run(&mut self, accel: &[f64], times: u32) -> Result<ChainOutput, SignalError> {
        let mut out = ChainOutput {
            velocity: Vec::new(),
            displacement: Vec::new(),
        };
        self.run_into(accel, times, &mut out)?;
        Ok(out)
    }

    /// [`Chain::run`] into the vectors of `out`, reused when a run of the
    /// same length comes again (planned once, run many times: no fresh
    /// pages are faulted in for the outputs or the intermediate integral).
    pub fn run_into(
        &mut self,
        accel: &[f64],
        times: u32,
        out: &mut ChainOutput,
    ) -> Result<(), SignalError> {
        let n = accel.len();
        let fs = self.fs;
        let (taper, cutoff) = (self.cfg.taper, self.cfg.cutoff_hz);
        match self.cfg.method {
            Method::Spectral => {
                out.velocity = integrate_spectral(accel, fs, cutoff, 1, taper);
                out.displacement = if times >= 2 {
                    integrate_spectral(accel, fs, cutoff, 2, taper)
                } else {
                    Vec::new()
                };
            }
            Method::Trapezoid => {
                let dt = 1.0 / fs;
                // The filtered acceleration is held in the displacement's
                // vector; each integral is filtered as it is summed
                // ([`Cumtrapz`]), never written out.
                fit(&mut out.displacement, n);
                fit(&mut out.velocity, n);
                self.highpass_into(accel, &mut out.displacement)?;
                let integral = Cumtrapz::new(&out.displacement, dt);
                self.highpass_into(&integral, &mut out.velocity)?;
                if times >= 2 {
                    let integral = Cumtrapz::new(&out.velocity, dt);
                    self.highpass_into(&integral, &mut out.displacement)?;
                } else {
                    out.displacement.clear();
                }
            }
        }
        Ok(())
    }

    /// Amplitude gain of the whole chain's displacement at `f` Hz relative to
    /// the exact double integral: the trapezoid's `(x/2)/tan(x/2)` twice, and
    /// three high-passes (each `|H|²` when zero-phase).
    pub fn displacement_gain(&self, f: f64) -> f64 {
        match self.cfg.method {
            Method::Spectral => {
                if f >= self.cfg.cutoff_hz {
                    1.0
                } else {
                    0.0
                }
            }
            Method::Trapezoid => {
                let hp = self.sos.as_ref().map_or(1.0, |s| s.gain(f, self.fs));
                let hp = if self.cfg.zero_phase { hp * hp } else { hp };
                trapezoid_gain(f, self.fs).powi(2) * hp.powi(3)
            }
        }
    }
}
