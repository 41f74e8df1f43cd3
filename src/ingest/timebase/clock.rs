//! The choice of clock column (docs/model.md §7.2): device `millis` or
//! `micros` first, then PLX-DAQ `TIMER`, then a seconds column, then
//! ISO-8601 stamps; beside a device clock, TIMER gives the scale. A 1 s
//! time-of-day column is no sample clock: it only ever estimates a rate, as
//! rows per second. Without a clock the rate is as given, estimated, or
//! unknown. A rate given beside a clock, a clock role given to a column the
//! time base does not read, and seconds that look like a device counter
//! are warned about.

use crate::error::Shown;
use crate::ingest::spec::{ColumnSpec, Role, TimeKind};
use crate::ingest::spec::{IngestOptions, TimeBaseInfo};
use crate::processing::ProcessingLog;

/// The clock columns of a log.
pub(super) struct Clocks {
    /// The sample clock: device `millis`/`micros` first, then PLX-DAQ
    /// `TIMER`, then a seconds column, then ISO-8601 stamps.
    pub(super) clock: Option<(TimeKind, usize)>,
    /// PLX-DAQ `TIMER`, for the scale beside a device clock.
    pub(super) timer: Option<usize>,
    /// A 1 s time-of-day column, which only ever estimates a rate.
    pub(super) tod: Option<usize>,
}

/// Find the sample clock, TIMER and time-of-day columns among `cols`.
pub(super) fn find_clocks(cols: &[ColumnSpec]) -> Clocks {
    let find = |kind: TimeKind| cols.iter().position(|c| c.role == Role::Time(kind));
    let clock = [
        TimeKind::Millis,
        TimeKind::Micros,
        TimeKind::Timer,
        TimeKind::Seconds,
        TimeKind::Iso,
    ]
    .into_iter()
    .find_map(|k| find(k).map(|i| (k, i)));
    Clocks {
        clock,
        timer: find(TimeKind::Timer),
        tod: find(TimeKind::TimeOfDay),
    }
}

/// A warning for each column given a clock's role (by the column roles,
/// not by detection) that the time base does not read: neither the sample
/// clock `clock` nor the TIMER scale `timer`.
pub(super) fn unused_given_clocks(
    cols: &[ColumnSpec],
    clock: usize,
    timer: Option<usize>,
    log: &mut ProcessingLog,
) {
    for (i, c) in cols.iter().enumerate() {
        if matches!(c.role, Role::Time(_)) && c.source == "given" && i != clock && Some(i) != timer
        {
            log.warn(
                "ingest",
                format!(
                    "column '{}' was given the role {}, but the times come from '{}': it is not used",
                    c.name,
                    c.role.name(),
                    cols[clock].name
                ),
            );
        }
    }
}

pub(super) fn kind_name(k: TimeKind) -> &'static str {
    match k {
        TimeKind::Millis => "device millis",
        TimeKind::Micros => "device micros",
        TimeKind::Timer => "PLX-DAQ TIMER",
        TimeKind::Seconds => "seconds column",
        TimeKind::Iso => "ISO-8601 stamps",
        TimeKind::TimeOfDay => "time of day",
    }
}

/// The sample rate of a log without a clock: as given, else estimated from
/// the time-of-day column `tod`, else `None`; the source goes into `info`.
pub(super) fn rate_without_clock(
    cols: &[ColumnSpec],
    data: &[Vec<f64>],
    tod: Option<usize>,
    opts: &IngestOptions,
    info: &mut TimeBaseInfo,
    log: &mut ProcessingLog,
) -> Option<f64> {
    match (opts.rate_hz, tod) {
        (Some(r), _) => {
            info.source = "none (rate given)".into();
            log.detect(
                "ingest",
                format!("no clock column; sample rate {r} Hz as given"),
            );
            Some(r)
        }
        (None, Some(ti)) => {
            let est = rate_from_time_of_day(&data[ti]);
            if let Some(r) = est {
                info.source = format!("estimated from the time-of-day column '{}'", cols[ti].name);
                log.estimate(
                    "ingest",
                    format!("sample rate {r:.3} Hz, estimated from rows per second of the 1 s time-of-day column"),
                );
                log.warn(
                    "ingest",
                    format!(
                        "NO SAMPLE CLOCK: the rate {r:.3} Hz is an estimate from a 1 s time-of-day column and may be off by a few percent; give the sample rate for exact times"
                    ),
                );
            } else {
                log.warn(
                    "ingest",
                    format!(
                        "the time-of-day column '{}' does not advance through the log, so no rate comes from it: the sample rate is unknown (give it, or [sensor] sample_rate_hz in the config)",
                        cols[ti].name
                    ),
                );
            }
            est
        }
        (None, None) => {
            log.warn(
                "ingest",
                "no time column and no sample rate given: the sample rate is unknown (give it, or [sensor] sample_rate_hz in the config)",
            );
            None
        }
    }
}

/// Rows per second between the first and the last change of a 1 s clock
/// (its stamped rows; a step back of more than twelve hours passes
/// midnight).
fn rate_from_time_of_day(tod: &[f64]) -> Option<f64> {
    let stamped: Vec<usize> = (0..tod.len()).filter(|&i| tod[i].is_finite()).collect();
    let changes: Vec<usize> = stamped
        .windows(2)
        .filter(|w| tod[w[1]] != tod[w[0]])
        .map(|w| w[1])
        .collect();
    let (&first, &last) = (changes.first()?, changes.last()?);
    // A step back of more than twelve hours is midnight passed.
    let secs: f64 = changes
        .windows(2)
        .map(|w| {
            let d = tod[w[1]] - tod[w[0]];
            if d < -43_200.0 {
                d + 86_400.0
            } else {
                d
            }
        })
        .sum();
    (secs > 0.0 && last > first).then(|| (last - first) as f64 / secs)
}

/// Warn where a column taken for seconds (by its name, without a unit)
/// gives a rate below 5 Hz in whole-number steps: the stamps of a device's
/// `millis()` or `micros()` read as seconds, which an accelerometer log at
/// that rate hardly is.
pub(super) fn warn_seconds_like_a_counter(
    name: &str,
    stamps: &[f64],
    period: f64,
    log: &mut ProcessingLog,
) {
    let whole = stamps.iter().take(1000).all(|v| v.fract() == 0.0);
    if !(period >= 0.2 && whole) {
        return;
    }
    log.warn(
        "ingest",
        format!(
            "the time column '{name}' read as seconds gives {:.4} Hz, in whole-number steps of {period:.3} as device milliseconds or microseconds would be: if they are, give the unit in its header, e.g. '{name} (ms)'",
            1.0 / period
        ),
    );
}

/// A warning where a sample rate `given` is not used because the log has
/// a clock (the column `clock`).
pub(super) fn warn_rate_given(given: Option<f64>, clock: &str, log: &mut ProcessingLog) {
    if let Some(r) = given {
        log.warn(
            "ingest",
            format!(
                "a sample rate of {} Hz was given, but the log has a clock ('{}'): the times come from the clock and the rate given is not used",
                Shown(r),
                clock
            ),
        );
    }
}
