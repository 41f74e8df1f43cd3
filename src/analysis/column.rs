//! One column of a log through the signal stage: the `filter` and
//! `integrate` tasks. Read a column from a log (or any CSV with `#`
//! comments and a header), filter it (docs/model.md §7.4: Butterworth,
//! zero-phase or causal) or run the paper's chain on it, and write the
//! result atomically.

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::ingest::{self, IngestError, IngestOptions, Recording};
use crate::signal::{butter, Band, Chain, ChainConfig, FiltFilt};

/// A column and its sample rate, read from a file.
pub struct Column {
    /// The whole recording the column was read from.
    pub recording: Recording,
    /// The column's name as in the file.
    pub name: String,
    /// The samples as read, in the column's own unit (not converted to SI).
    pub data: Vec<f64>,
    /// The sample rate used, Hz.
    pub fs: f64,
}

/// Read column `name` from `path`; the rate is `fs` if given, else the file's
/// time base (a `t` column, a clock, or `--rate`). Returns the column, or an
/// error that names the columns the file has.
pub fn read_column(
    path: &Path,
    name: &str,
    fs: Option<f64>,
    opts: &IngestOptions,
) -> Result<Column> {
    let rec = ingest::load(path, opts)?;
    let ch = rec.channel_by_name(name).ok_or_else(|| {
        Error::from(IngestError::Column {
            path: path.to_path_buf(),
            detail: format!(
                "no column '{name}'; expected one of: {}",
                rec.channels
                    .iter()
                    .map(|c| c.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        })
    })?;
    let data = ch.data.clone();
    let name = ch.name.clone();
    let fs = match fs {
        Some(f) if f.is_finite() && f > 0.0 => f,
        Some(f) => return Err(Error::Signal(crate::signal::SignalError::Rate(f))),
        None => rec.require_rate()?,
    };
    Ok(Column {
        recording: rec,
        name,
        data,
        fs,
    })
}

/// What `filter` does.
pub struct FilterJob {
    /// The log or CSV to read.
    pub input: PathBuf,
    /// The column to filter, by name.
    pub column: String,
    /// The sample rate, Hz; `None` for the file's time base.
    pub fs: Option<f64>,
    /// The pass band, edges in Hz.
    pub band: Band,
    /// The Butterworth order.
    pub order: usize,
    /// Filter causally (`sosfilt` from rest) instead of zero-phase
    /// (`sosfiltfilt`).
    pub causal: bool,
    /// The CSV file to write.
    pub out: PathBuf,
}

/// Refuse an output that is the log `input` or its sidecar (the run's lab
/// notebook), or a directory holding either.
fn check_apart_from_log(out: &Path, input: &Path) -> Result<()> {
    let sidecar = super::sidecar::path_for(input);
    crate::output::check_not_input(out, &[input, &sidecar])?;
    Ok(())
}

/// Filter one column and write `t,filtered`; returns the column as read.
pub fn filter(job: &FilterJob, opts: &IngestOptions) -> Result<Column> {
    check_apart_from_log(&job.out, &job.input)?;
    let col = read_column(&job.input, &job.column, job.fs, opts)?;
    let sos = butter(job.order, job.band, col.fs).map_err(|e| at_rate(&job.input, &col, e))?;
    let y = if job.causal {
        crate::signal::sosfilt(&sos, &col.data)
    } else {
        FiltFilt::new(sos, None).apply(&col.data)?
    };
    let t = time_for(&col);
    crate::output::write_csv(&job.out, &["t", "filtered"], &[&t, &y])?;
    Ok(col)
}

/// What `integrate` does.
pub struct IntegrateJob {
    /// The log or CSV to read.
    pub input: PathBuf,
    /// The column to integrate, by name.
    pub column: String,
    /// The sample rate, Hz; `None` for the file's time base.
    pub fs: Option<f64>,
    /// The high-pass and the integrator (docs/model.md §7.4).
    pub chain: ChainConfig,
    /// How many integrations: 1 (velocity) or 2 (velocity and
    /// displacement).
    pub times: u32,
    /// The CSV file to write.
    pub out: PathBuf,
}

/// Run the paper's chain (or the spectral integrator) on one column and
/// write `t,input,velocity[,displacement]`; returns the column as read.
pub fn integrate(job: &IntegrateJob, opts: &IngestOptions) -> Result<Column> {
    if !(1..=2).contains(&job.times) {
        return Err(Error::Signal(crate::signal::SignalError::Invalid(format!(
            "integrations {}: expected 1 (velocity) or 2 (velocity and displacement)",
            job.times
        ))));
    }
    check_apart_from_log(&job.out, &job.input)?;
    let col = read_column(&job.input, &job.column, job.fs, opts)?;
    let mut chain =
        Chain::new(job.chain.clone(), col.fs).map_err(|e| at_rate(&job.input, &col, e))?;
    let out = chain.run(&col.data, job.times)?;
    let t = time_for(&col);
    if job.times == 1 {
        crate::output::write_csv(
            &job.out,
            &["t", "input", "velocity"],
            &[&t, &col.data, &out.velocity],
        )?;
    } else {
        crate::output::write_csv(
            &job.out,
            &["t", "input", "velocity", "displacement"],
            &[&t, &col.data, &out.velocity, &out.displacement],
        )?;
    }
    Ok(col)
}

/// A filter design that the log's sample rate rules out, with the log
/// named and where the rate came from.
fn at_rate(input: &std::path::Path, col: &Column, e: crate::signal::SignalError) -> Error {
    let from = if col.recording.timebase.sample_rate_hz == Some(col.fs) {
        "the log's rate"
    } else {
        "the rate given"
    };
    crate::error::ConfigError::new(input, format!("{e} ({from})")).into()
}

/// Sample times: the file's own where its rate was used, else `k/fs`.
fn time_for(col: &Column) -> std::borrow::Cow<'_, [f64]> {
    let rec = &col.recording;
    match rec.timebase.sample_rate_hz {
        Some(r) if (r - col.fs).abs() <= 1e-9 * r => std::borrow::Cow::Borrowed(&rec.time),
        _ => (0..col.data.len()).map(|i| i as f64 / col.fs).collect(),
    }
}
