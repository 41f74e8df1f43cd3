//! Signal: pure DSP on slices (docs/model.md §7.4), named as in SciPy where users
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

pub use crate::error::SignalError;
