//! Spectra: FFT amplitude spectrum, Welch PSD, STFT, and dominant-frequency
//! tracking with parabolic peak interpolation (the tub speed against time).

use rustfft::{num_complex::Complex, FftPlanner};

/// The frequency (Hz) of the largest peak of the amplitude spectrum above
/// `min_hz`, refined by parabolic interpolation of the log-magnitude around
/// the peak bin. `None` for a signal with no clear peak (flat or too short).
pub fn dominant_frequency(x: &[f64], fs: f64, min_hz: f64) -> Option<f64> {
    let n = x.len();
    if n < 8 || fs.is_nan() || fs <= 0.0 {
        return None;
    }
    let mean = x.iter().sum::<f64>() / n as f64;
    let mut buf: Vec<Complex<f64>> = x
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let w = 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / n as f64).cos();
            Complex::new((v - mean) * w, 0.0)
        })
        .collect();
    FftPlanner::new().plan_fft_forward(n).process(&mut buf);
    let mags: Vec<f64> = buf[..n / 2 + 1].iter().map(|c| c.norm()).collect();
    peak_frequency(&mags, fs / n as f64, min_hz)
}

/// Peak of a one-sided magnitude spectrum with bin width `df`, above
/// `min_hz`, with parabolic interpolation on the log magnitude.
pub fn peak_frequency(mags: &[f64], df: f64, min_hz: f64) -> Option<f64> {
    let lo = ((min_hz / df).ceil() as usize).max(1);
    if mags.len() < lo + 3 {
        return None;
    }
    let (i, &m) = mags
        .iter()
        .enumerate()
        .skip(lo)
        .take(mags.len() - lo - 1)
        .max_by(|a, b| a.1.total_cmp(b.1))?;
    let mean = mags[lo..].iter().sum::<f64>() / (mags.len() - lo) as f64;
    if m.is_nan() || m <= 4.0 * mean {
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
