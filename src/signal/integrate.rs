//! Integration: the cumulative trapezoid (`scipy.integrate.cumulative_
//! trapezoid`, initial 0), a spectral integrator, the gain of both at a
//! frequency, and the paper's chain (Sec. V; MODEL.md §7.4): high-pass,
//! trapezoid, high-pass, trapezoid, high-pass.

use rustfft::{num_complex::Complex64, FftPlanner};

use super::butterworth::{butter, Band, Sos};
use super::filter::FiltFilt;
use super::sweep::{sweep, Copied, Dir};
use super::SignalError;

/// Cumulative trapezoid with a uniform step: `y[0] = 0`,
/// `y[i] = y[i−1] + (x[i] + x[i−1])·dx/2`.
pub fn cumtrapz(x: &[f64], dx: f64) -> Vec<f64> {
    let mut y = vec![0.0; x.len()];
    cumtrapz_into(x, dx, &mut y);
    y
}

/// [`cumtrapz`] into a caller's buffer (no allocation).
///
/// Long inputs are summed in parallel chunks: each chunk's increments are
/// summed, then each chunk is accumulated from the total of the chunks
/// before it. The chunk layout depends only on the length, and the result
/// differs from the serial running sum only by the rounding of those
/// offsets.
pub fn cumtrapz_into(x: &[f64], dx: f64, y: &mut [f64]) {
    use rayon::prelude::*;
    const CHUNK: usize = 1 << 18;
    assert_eq!(x.len(), y.len());
    let n = x.len();
    if n == 0 {
        return;
    }
    let h = 0.5 * dx;
    // Accumulate increments start..end (each i ≥ 1) onto acc.
    let run = |start: usize, y: &mut [f64], mut acc: f64| {
        for (k, yi) in y.iter_mut().enumerate() {
            let i = start + k;
            if i > 0 {
                acc += (x[i] + x[i - 1]) * h;
            }
            *yi = acc;
        }
    };
    if n < 2 * CHUNK {
        run(0, y, 0.0);
        return;
    }
    let sums: Vec<f64> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            let (a, b) = ((c * CHUNK).max(1), ((c + 1) * CHUNK).min(n));
            (a..b).fold(0.0, |acc, i| acc + (x[i] + x[i - 1]) * h)
        })
        .collect();
    let mut offsets = Vec::with_capacity(sums.len());
    let mut total = 0.0;
    for s in &sums {
        offsets.push(total);
        total += s;
    }
    y.par_chunks_mut(CHUNK)
        .zip(offsets)
        .enumerate()
        .for_each(|(c, (yc, off))| run(c * CHUNK, yc, off));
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
    let mut buf: Vec<Complex64> = x
        .iter()
        .zip(&w)
        .map(|(v, w)| Complex64::new(v * w, 0.0))
        .collect();
    let mut planner = FftPlanner::new();
    planner.plan_fft_forward(n).process(&mut buf);
    let df = fs / n as f64;
    for (k, c) in buf.iter_mut().enumerate() {
        // Signed frequency of bin k.
        let kk = if k <= n / 2 {
            k as f64
        } else {
            k as f64 - n as f64
        };
        let f = kk * df;
        if k == 0 || f.abs() < cutoff_hz || (n % 2 == 0 && k == n / 2) {
            *c = Complex64::new(0.0, 0.0);
            continue;
        }
        let jw = Complex64::new(0.0, 2.0 * std::f64::consts::PI * f);
        *c /= jw.powu(times);
    }
    planner.plan_fft_inverse(n).process(&mut buf);
    buf.iter().map(|c| c.re / n as f64).collect()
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

/// How the chain integrates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// The paper's: Butterworth high-pass before each trapezoid and after the last.
    Trapezoid,
    /// FFT, divide by jω, bins below the cutoff zeroed.
    Spectral,
}

/// The paper's acceleration → velocity → displacement chain, configurable.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainConfig {
    pub order: usize,
    pub cutoff_hz: f64,
    /// Zero-phase (`sosfiltfilt`) or causal (`sosfilt` from rest).
    pub zero_phase: bool,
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

/// Velocity and displacement from the chain; each is the chain's output
/// after that stage's filter.
#[derive(Debug, Clone, Default)]
pub struct ChainOutput {
    pub velocity: Vec<f64>,
    pub displacement: Vec<f64>,
}

/// The chain planned once for a sample rate: the filter designed, its
/// buffers ready.
pub struct Chain {
    cfg: ChainConfig,
    fs: f64,
    hp: Option<FiltFilt>,
    sos: Option<Sos>,
    /// The running integral between stages, kept so that repeated runs do
    /// not fault in fresh pages for it.
    scratch: Vec<f64>,
}

impl Chain {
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
        Ok(Self {
            cfg,
            fs,
            hp,
            sos,
            scratch: Vec::new(),
        })
    }

    pub fn config(&self) -> &ChainConfig {
        &self.cfg
    }

    /// The high-pass design, for the trapezoid method.
    pub fn sos(&self) -> Option<&Sos> {
        self.sos.as_ref()
    }

    /// One high-pass stage from `x` into `out` (equal lengths).
    fn highpass_into(&mut self, x: &[f64], out: &mut [f64]) -> Result<(), SignalError> {
        if self.cfg.zero_phase {
            let hp = self
                .hp
                .as_mut()
                .ok_or_else(|| SignalError::Invalid("no filter".into()))?;
            hp.apply_into(x, out)?;
        } else if let Some(sos) = &self.sos {
            let mut zi = vec![[0.0; 2]; sos.n_sections()];
            sweep(sos, Copied { src: x, dst: out }, &mut zi, Dir::Forward);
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
                // The running integral lives in the chain's scratch buffer.
                let mut integral = std::mem::take(&mut self.scratch);
                integral.resize(n, 0.0);
                out.velocity.resize(n, 0.0);
                let stages = (|| {
                    // The filtered acceleration goes through the velocity
                    // buffer, which the second filter then overwrites.
                    self.highpass_into(accel, &mut out.velocity)?;
                    cumtrapz_into(&out.velocity, dt, &mut integral);
                    self.highpass_into(&integral, &mut out.velocity)?;
                    if times >= 2 {
                        out.displacement.resize(n, 0.0);
                        cumtrapz_into(&out.velocity, dt, &mut integral);
                        self.highpass_into(&integral, &mut out.displacement)?;
                    } else {
                        out.displacement.clear();
                    }
                    Ok(())
                })();
                self.scratch = integral;
                stages?;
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
