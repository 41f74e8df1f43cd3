//! Spectra: the FFT amplitude spectrum, Welch's PSD (equal to
//! `scipy.signal.welch` with a Hann window, constant detrend, density
//! scaling, one-sided), an STFT spectrogram, and dominant-frequency tracking
//! with parabolic peak interpolation, which gives the tub speed against time.
//!
//! Welch: `P(f) = mean_m |FFT(w·(x_m − mean x_m))|² / (fs·Σw²)`, doubled for
//! every bin but DC (and Nyquist for even `nperseg`). Two real segments are
//! transformed by one complex FFT (`z = x₁ + i·x₂`,
//! `X₁ = (Z_k + Z*_{N−k})/2`, `X₂ = (Z_k − Z*_{N−k})/2i`), and the plan and
//! buffers are made once.

use rustfft::{num_complex::Complex64, FftPlanner};

use super::SignalError;

/// SciPy's periodic Hann window (`get_window('hann', n)`).
pub fn hann(n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / n as f64).cos())
        .collect()
}

/// Filter `x` in the frequency domain: each bin of its FFT multiplied by
/// `response(f)`, `f` the bin's signed frequency in Hz (`k·fs/n` up to the
/// Nyquist bin, `(k − n)·fs/n` above it), then the inverse FFT. A real
/// result needs `response(−f) = conj(response(f))`.
pub fn apply_response(x: &[f64], fs: f64, response: impl Fn(f64) -> Complex64) -> Vec<f64> {
    let n = x.len();
    if n == 0 {
        return Vec::new();
    }
    let mut buf: Vec<Complex64> = x.iter().map(|&v| Complex64::new(v, 0.0)).collect();
    let mut planner = FftPlanner::new();
    planner.plan_fft_forward(n).process(&mut buf);
    let df = fs / n as f64;
    for (k, c) in buf.iter_mut().enumerate() {
        let kk = if k <= n / 2 {
            k as f64
        } else {
            k as f64 - n as f64
        };
        *c *= response(kk * df);
    }
    planner.plan_fft_inverse(n).process(&mut buf);
    buf.iter().map(|c| c.re / n as f64).collect()
}

/// One-sided amplitude spectrum: frequencies and `2|X_k|/N` (DC: `|X_0|/N`),
/// so a sine of amplitude A shows a peak of A when it falls on a bin.
pub fn amplitude_spectrum(x: &[f64], fs: f64) -> (Vec<f64>, Vec<f64>) {
    let n = x.len();
    if n == 0 {
        return (Vec::new(), Vec::new());
    }
    let mut buf: Vec<Complex64> = x.iter().map(|&v| Complex64::new(v, 0.0)).collect();
    FftPlanner::new().plan_fft_forward(n).process(&mut buf);
    let m = n / 2 + 1;
    let f = (0..m).map(|k| k as f64 * fs / n as f64).collect();
    let a = (0..m)
        .map(|k| {
            let s = if k == 0 || (n % 2 == 0 && k == n / 2) {
                1.0
            } else {
                2.0
            };
            s * buf[k].norm() / n as f64
        })
        .collect();
    (f, a)
}

/// Welch's PSD estimate, as `scipy.signal.welch(x, fs, window='hann',
/// nperseg, noverlap, detrend='constant', scaling='density')`.
pub fn welch(
    x: &[f64],
    fs: f64,
    nperseg: usize,
    noverlap: usize,
) -> Result<(Vec<f64>, Vec<f64>), SignalError> {
    if nperseg < 2 || noverlap >= nperseg {
        return Err(SignalError::Invalid(format!(
            "welch: nperseg {nperseg}, noverlap {noverlap}: expected nperseg ≥ 2 and noverlap < nperseg"
        )));
    }
    if x.len() < nperseg {
        return Err(SignalError::Invalid(format!(
            "welch: {} samples is shorter than nperseg {nperseg}",
            x.len()
        )));
    }
    if !(fs.is_finite() && fs > 0.0) {
        return Err(SignalError::Rate(fs));
    }
    let n = nperseg;
    let step = n - noverlap;
    let nseg = (x.len() - noverlap) / step;
    let w = hann(n);
    let wss: f64 = w.iter().map(|v| v * v).sum();
    let fft = FftPlanner::new().plan_fft_forward(n);
    let mut scratch = vec![Complex64::new(0.0, 0.0); fft.get_inplace_scratch_len()];
    let mut buf = vec![Complex64::new(0.0, 0.0); n];
    let m = n / 2 + 1;
    let mut acc = vec![0.0f64; m];
    let seg = |i: usize| &x[i * step..i * step + n];
    let mean = |s: &[f64]| s.iter().sum::<f64>() / s.len() as f64;
    let mut i = 0;
    while i < nseg {
        let s1 = seg(i);
        let m1 = mean(s1);
        if i + 1 < nseg {
            let s2 = seg(i + 1);
            let m2 = mean(s2);
            for j in 0..n {
                buf[j] = Complex64::new((s1[j] - m1) * w[j], (s2[j] - m2) * w[j]);
            }
            fft.process_with_scratch(&mut buf, &mut scratch);
            for (k, a) in acc.iter_mut().enumerate() {
                let zk = buf[k];
                let znk = buf[(n - k) % n].conj();
                let x1 = (zk + znk) * 0.5;
                let x2 = (zk - znk) * Complex64::new(0.0, -0.5);
                *a += x1.norm_sqr() + x2.norm_sqr();
            }
            i += 2;
        } else {
            for j in 0..n {
                buf[j] = Complex64::new((s1[j] - m1) * w[j], 0.0);
            }
            fft.process_with_scratch(&mut buf, &mut scratch);
            for (k, a) in acc.iter_mut().enumerate() {
                *a += buf[k].norm_sqr();
            }
            i += 1;
        }
    }
    let scale = 1.0 / (fs * wss * nseg as f64);
    let psd: Vec<f64> = acc
        .iter()
        .enumerate()
        .map(|(k, a)| {
            let double = k != 0 && !(n % 2 == 0 && k == n / 2);
            a * scale * if double { 2.0 } else { 1.0 }
        })
        .collect();
    let f = (0..m).map(|k| k as f64 * fs / n as f64).collect();
    Ok((f, psd))
}

/// A magnitude spectrogram: frame centre times, frequencies, and
/// `|FFT(hann · frame)|` per frame (frames × bins), each frame zero-padded
/// to `nfft`.
pub struct Spectrogram {
    /// The centre of each frame, s from the first sample.
    pub times: Vec<f64>,
    /// The bins' frequencies, `k·fs/nfft` Hz for `k = 0..=nfft/2`.
    pub freqs: Vec<f64>,
    /// `|FFT|` of each frame (one row per entry of `times`, one column per
    /// entry of `freqs`), in the signal's unit.
    pub mags: Vec<Vec<f64>>,
}

/// STFT magnitudes with a Hann window of `nperseg` samples, hop `step`,
/// zero-padded to `nfft ≥ nperseg`; each frame's mean is removed.
pub fn stft(x: &[f64], fs: f64, nperseg: usize, step: usize, nfft: usize) -> Spectrogram {
    let nfft = nfft.max(nperseg);
    let mut out = Spectrogram {
        times: Vec::new(),
        freqs: (0..nfft / 2 + 1)
            .map(|k| k as f64 * fs / nfft as f64)
            .collect(),
        mags: Vec::new(),
    };
    if nperseg == 0 || step == 0 || x.len() < nperseg {
        return out;
    }
    let w = hann(nperseg);
    let fft = FftPlanner::new().plan_fft_forward(nfft);
    let mut buf = vec![Complex64::new(0.0, 0.0); nfft];
    let mut start = 0;
    while start + nperseg <= x.len() {
        let frame = &x[start..start + nperseg];
        let mean = frame.iter().sum::<f64>() / nperseg as f64;
        for (j, b) in buf.iter_mut().enumerate() {
            *b = if j < nperseg {
                Complex64::new((frame[j] - mean) * w[j], 0.0)
            } else {
                Complex64::new(0.0, 0.0)
            };
        }
        fft.process(&mut buf);
        out.times.push((start as f64 + nperseg as f64 / 2.0) / fs);
        out.mags
            .push(buf[..nfft / 2 + 1].iter().map(|c| c.norm()).collect());
        start += step;
    }
    out
}

/// The frequency of the largest peak of `mags` between `fmin` and `fmax`,
/// refined by a parabola through the log-magnitudes of the peak bin and its
/// neighbours: `δ = ½(a − c)/(a − 2b + c)`.
pub fn peak_in_band(mags: &[f64], df: f64, fmin: f64, fmax: f64) -> Option<f64> {
    let lo = ((fmin / df).ceil() as usize).max(1);
    let hi = ((fmax / df).floor() as usize).min(mags.len().saturating_sub(2));
    if hi <= lo {
        return None;
    }
    let (i, &m) = mags[lo..=hi]
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))?;
    let i = i + lo;
    let mean = mags[lo..=hi].iter().sum::<f64>() / (hi - lo + 1) as f64;
    if m.is_nan() || m <= 3.0 * mean {
        return None;
    }
    let (a, b, c) = (
        mags[i - 1].max(1e-300).ln(),
        m.ln(),
        mags[i + 1].max(1e-300).ln(),
    );
    let denom = a - 2.0 * b + c;
    let delta = if denom.abs() > 0.0 {
        0.5 * (a - c) / denom
    } else {
        0.0
    };
    Some((i as f64 + delta.clamp(-0.5, 0.5)) * df)
}

/// Peak of a one-sided magnitude spectrum with bin width `df`, above `min_hz`.
pub fn peak_frequency(mags: &[f64], df: f64, min_hz: f64) -> Option<f64> {
    peak_in_band(mags, df, min_hz, f64::INFINITY)
}

/// The frequency (Hz) of the largest peak of the Hann-windowed amplitude
/// spectrum above `min_hz`; `None` for a signal with no clear peak.
pub fn dominant_frequency(x: &[f64], fs: f64, min_hz: f64) -> Option<f64> {
    let n = x.len();
    if n < 8 || fs.is_nan() || fs <= 0.0 {
        return None;
    }
    let s = stft(x, fs, n, n, n);
    s.mags
        .first()
        .and_then(|m| peak_frequency(m, fs / n as f64, min_hz))
}

/// Dominant frequency against time: STFT frames of `window_s` every
/// `step_s`, zero-padded 4×, peak between `fmin` and `fmax` per frame.
/// Frames without a clear peak are left out.
pub fn track_dominant(
    x: &[f64],
    fs: f64,
    window_s: f64,
    step_s: f64,
    fmin: f64,
    fmax: f64,
) -> Vec<(f64, f64)> {
    let nper = ((window_s * fs).round() as usize).max(8);
    let step = ((step_s * fs).round() as usize).max(1);
    let nfft = (4 * nper).next_power_of_two();
    let s = stft(x, fs, nper, step, nfft);
    let df = fs / nfft as f64;
    s.times
        .iter()
        .zip(&s.mags)
        .filter_map(|(t, m)| peak_in_band(m, df, fmin, fmax).map(|f| (*t, f)))
        .collect()
}
