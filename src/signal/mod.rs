//! Signal: pure DSP on slices (MODEL.md §7.4), named as in SciPy where users
//! know the name: [`butterworth::butter`], [`filter::sosfilt`],
//! [`filter::sosfiltfilt`], [`integrate::cumtrapz`], [`spectrum::welch`].

pub mod butterworth;
pub mod filter;
pub mod integrate;
pub mod spectrum;
pub mod sweep;

pub use butterworth::{butter, Band, Sos};
pub use filter::{sosfilt, sosfilt_zi, sosfiltfilt, FiltFilt};
pub use integrate::{
    cumtrapz, cumtrapz_t, integrate_spectral, trapezoid_gain, Chain, ChainConfig, Method,
};
pub use spectrum::{amplitude_spectrum, stft, track_dominant, welch};

/// Errors from the signal stage: impossible filter designs or inputs.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SignalError {
    #[error("filter order {0}: expected 1 to 10")]
    Order(usize),
    #[error("cutoff {cutoff} Hz at fs {fs} Hz: expected 0 < cutoff < fs/2 = {nyq} Hz")]
    Cutoff { cutoff: f64, fs: f64, nyq: f64 },
    #[error("band {lo}..{hi} Hz: expected 0 < low < high < fs/2")]
    Band { lo: f64, hi: f64 },
    #[error("sample rate {0} Hz: expected a positive finite rate")]
    Rate(f64),
    #[error("signal of {len} samples is too short for zero-phase filtering with padlen {padlen}: expected more than {padlen}")]
    TooShort { len: usize, padlen: usize },
    #[error("{0}")]
    Invalid(String),
}
