//! Where each value of a run came from: given (a flag, the sidecar, the
//! config, a manifest), or estimated or fitted from the log. Every value
//! the analysis uses carries its source into the report.

use serde::Serialize;

/// The source of a run's value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// Given on the command line.
    Flag,
    /// Given in the sidecar `<stem>.toml` beside the log.
    Sidecar,
    /// Given in the configuration file (or its built-in defaults).
    Config,
    /// Given in a batch's run manifest.
    Manifest,
    /// Estimated from the log, by the method named.
    Estimated(&'static str),
    /// Fitted to the log, by the method named.
    Fitted(&'static str),
    /// Not given and not estimated: the stated assumption.
    Assumed(&'static str),
}

impl Source {
    /// Whether the value was given rather than found in the data.
    pub fn is_given(self) -> bool {
        matches!(
            self,
            Source::Flag | Source::Sidecar | Source::Config | Source::Manifest
        )
    }
}

impl std::fmt::Display for Source {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Source::Flag => f.write_str("flag"),
            Source::Sidecar => f.write_str("sidecar"),
            Source::Config => f.write_str("config"),
            Source::Manifest => f.write_str("manifest"),
            Source::Estimated(how) => write!(f, "estimated: {how}"),
            Source::Fitted(how) => write!(f, "fitted: {how}"),
            Source::Assumed(what) => f.write_str(what),
        }
    }
}

impl Serialize for Source {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

/// A value and where it came from.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Sourced<T> {
    /// The value.
    pub value: T,
    /// Where it came from.
    pub source: Source,
}

impl<T> Sourced<T> {
    /// `value` from `source`.
    pub fn new(value: T, source: Source) -> Self {
        Self { value, source }
    }
}

/// The first of: the value given for the run (a flag or a manifest, with
/// its own source), the sidecar, then `fallback` (an estimate or the
/// config), each with its source.
pub fn pick<T: Copy>(
    given: Option<Sourced<T>>,
    sidecar: Option<T>,
    fallback: impl FnOnce() -> Option<Sourced<T>>,
) -> Option<Sourced<T>> {
    given
        .or_else(|| sidecar.map(|v| Sourced::new(v, Source::Sidecar)))
        .or_else(fallback)
}
