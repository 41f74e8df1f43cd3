//! Tagged (long-format) logs (docs/model.md §7.1): one row a sensor's
//! sample, `Millis,Sensor,X,Y,Z` with rows tagged `A` (accelerometer), `G`
//! (gyro) and `M` (magnetometer). Read as one table, the gyro's and the
//! magnetometer's rows would become accelerations at the combined row
//! rate, so such a log is found and pivoted before anything else:
//!
//! - the tag column is a text column of two to eight values that
//!   alternate through the rows (at least a fifth of the rows change tag),
//!   or whose rows span the same stretch of the log's time (rows sorted by
//!   their tag), and under which the other columns' magnitudes differ (a median
//!   magnitude at least twice another's);
//! - each tag's meaning comes from its name (`A`, `acc`, `accel`, ...) or
//!   as given, and a tag that cannot be told is refused, never guessed;
//! - the accelerometer's rows, on their own stamps, make the time base
//!   (irregular stamps are resampled, `resample.rs`); the other
//!   sensors are resampled onto it from their own stamps by the natural
//!   cubic spline. A magnetometer is kept as `other`.

use std::collections::BTreeMap;
use std::path::Path;

use crate::error::IngestError;
use crate::ingest::resample::harmonic::{self, ToneTrack};
use crate::ingest::resample::{spline_onto, spread};
use crate::ingest::spec::{
    normalize, ColumnSpec, IngestOptions, Role, Sensor, TagOption, TimeKind,
};
use crate::ingest::steps::{median_positive_step, OnGrid};
use crate::ingest::table::{CellRef, RawTable};
use crate::ingest::timebase;
use crate::processing::ProcessingLog;

/// A tag column found: its column, its tags and what each holds, and each
/// row's tag.
#[derive(Debug, Clone)]
pub(crate) struct Tagging {
    /// Index into the column specs.
    pub col: usize,
    /// Each tag, its sensor and its row count.
    pub tags: Vec<(String, Sensor, usize)>,
    /// Each row's tag (an index into `tags`; `None` for an empty cell).
    pub row_tag: Vec<Option<u8>>,
}

/// A column's distinct tags with their row counts, and each row's tag.
type TagValues = (Vec<(String, usize)>, Vec<Option<u8>>);

/// The distinct text values of column `j` (at most eight) and each row's
/// index into them; `None` when the column has more, or holds numbers.
fn tag_values(table: &RawTable, j: usize) -> Option<TagValues> {
    let mut tags: Vec<(String, usize)> = Vec::new();
    let mut rows = Vec::with_capacity(table.rows.len());
    for c in table.rows.column(j)?.iter() {
        let t = match c {
            CellRef::Text(s) => s.trim(),
            CellRef::Empty => {
                rows.push(None);
                continue;
            }
            _ => return None,
        };
        let i = match tags.iter().position(|(n, _)| n == t) {
            Some(i) => i,
            None if tags.len() < 8 => {
                tags.push((t.to_string(), 0));
                tags.len() - 1
            }
            None => return None,
        };
        tags[i].1 += 1;
        rows.push(Some(i as u8));
    }
    Some((tags, rows))
}

/// Whether the numeric columns' magnitudes differ by tag: some column's
/// median |value| under one tag is at least twice that under another.
fn magnitudes_differ(
    table: &RawTable,
    cols: &[ColumnSpec],
    tags: usize,
    rows: &[Option<u8>],
) -> bool {
    cols.iter()
        .filter(|c| !matches!(c.role, Role::Time(_) | Role::Text))
        .any(|c| {
            let Some(col) = table.rows.column(c.index) else {
                return false;
            };
            let mut by: Vec<Vec<f64>> = vec![Vec::new(); tags];
            for (cell, t) in col.iter().zip(rows) {
                if let (CellRef::Num(v), Some(t)) = (cell, t) {
                    by[*t as usize].push(v.abs());
                }
            }
            let meds: Vec<f64> = by
                .iter_mut()
                .filter(|v| !v.is_empty())
                .map(|v| {
                    v.sort_by(f64::total_cmp);
                    v[v.len() / 2]
                })
                .collect();
            let (lo, hi) = meds
                .iter()
                .fold((f64::INFINITY, 0.0f64), |(a, b), &m| (a.min(m), b.max(m)));
            meds.len() >= 2 && hi >= 2.0 * lo.max(1e-12)
        })
}

/// Whether the rows of each of the `tags` tags span the same stretch of
/// time, by the log's first clock column: any two tags' stamps overlap over
/// at least half of the shorter's span. Rows sorted by their tag do (each
/// sensor's block runs over the whole log); a column that labels the
/// phases of a run (spin-up, then steady) does not.
fn tags_share_time(
    table: &RawTable,
    cols: &[ColumnSpec],
    tags: usize,
    rows: &[Option<u8>],
) -> bool {
    let Some(col) = cols
        .iter()
        .find(|c| matches!(c.role, Role::Time(_)))
        .and_then(|c| table.rows.column(c.index))
    else {
        return false;
    };
    let mut span = vec![(f64::INFINITY, f64::NEG_INFINITY); tags];
    for (cell, t) in col.iter().zip(rows) {
        if let (CellRef::Num(v) | CellRef::TimeOfDay(v) | CellRef::DateTime(v), Some(t)) = (cell, t)
        {
            if v.is_finite() {
                let s = &mut span[*t as usize];
                *s = (s.0.min(v), s.1.max(v));
            }
        }
    }
    span.iter().enumerate().all(|(i, a)| {
        span[i + 1..].iter().all(|b| {
            let shorter = (a.1 - a.0).min(b.1 - b.0);
            shorter > 0.0 && a.1.min(b.1) - a.0.max(b.0) >= 0.5 * shorter
        })
    })
}

/// Find a tag column among the text columns of `table` (or the one
/// named), and what each tag holds; `None` when the rows are one sensor's.
pub(crate) fn detect(
    path: &Path,
    table: &RawTable,
    cols: &[ColumnSpec],
    opt: &TagOption,
    log: &mut ProcessingLog,
) -> Result<Option<Tagging>, IngestError> {
    let named = match opt {
        TagOption::Off => return Ok(None),
        TagOption::Given {
            column: Some(c), ..
        } => Some(normalize(c)),
        _ => None,
    };
    let n = table.rows.len();
    for (ci, c) in cols.iter().enumerate() {
        if c.role != Role::Text || named.as_ref().is_some_and(|k| *k != normalize(&c.name)) {
            continue;
        }
        let Some((tags, rows)) = tag_values(table, c.index) else {
            continue;
        };
        let changes = rows.windows(2).filter(|w| w[0] != w[1]).count();
        let partitions = (2..=8).contains(&tags.len())
            && tags.iter().all(|(_, k)| 100 * k >= n)
            && (5 * changes >= n || tags_share_time(table, cols, tags.len(), &rows));
        if !partitions || !magnitudes_differ(table, cols, tags.len(), &rows) {
            continue;
        }
        let tags = sensors(path, &c.name, tags, opt)?;
        log.detect(
            "ingest",
            format!(
                "tagged rows: column '{}' partitions the rows by sensor: {}",
                c.name,
                tags.iter()
                    .map(|(t, s, k)| format!("{t} = {} ({k} rows)", s.name()))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        );
        return Ok(Some(Tagging {
            col: ci,
            tags,
            row_tag: rows,
        }));
    }
    if let TagOption::Given { column, .. } = opt {
        return Err(IngestError::Tags {
            path: path.to_path_buf(),
            detail: format!(
                "tags were given, but no text column{} partitions the rows into two to eight tags that alternate or share the log's time",
                column.as_ref().map_or(String::new(), |c| format!(" named '{c}'"))
            ),
        });
    }
    Ok(None)
}

/// What each tag of column `column` holds: as given, else by its name; an
/// unknown tag, or no accelerometer, is refused.
fn sensors(
    path: &Path,
    column: &str,
    tags: Vec<(String, usize)>,
    opt: &TagOption,
) -> Result<Vec<(String, Sensor, usize)>, IngestError> {
    let given = |t: &str| match opt {
        TagOption::Given { tags, .. } => tags
            .iter()
            .find(|(g, _)| g.eq_ignore_ascii_case(t))
            .map(|(_, s)| *s),
        _ => None,
    };
    let mut out = Vec::new();
    let mut unknown = Vec::new();
    for (t, k) in tags {
        match given(&t).or_else(|| t.parse::<Sensor>().ok()) {
            Some(s) => out.push((t, s, k)),
            None => unknown.push(format!("'{t}' ({k} rows)")),
        }
    }
    let listed = || {
        out.iter()
            .map(|(t, s, _)| format!("{t}={}", s.name()))
            .collect::<Vec<_>>()
            .join(", ")
    };
    if !unknown.is_empty() {
        return Err(IngestError::Tags {
            path: path.to_path_buf(),
            detail: format!(
                "the rows are tagged by sensor in column '{column}', and what tag {} holds cannot be told from its name{}; name each tag's sensor (tag=sensor: accel, gyro, magnetometer or other)",
                unknown.join(", "),
                if out.is_empty() { String::new() } else { format!(" (read: {})", listed()) }
            ),
        });
    }
    if out.iter().filter(|(_, s, _)| *s == Sensor::Accel).count() != 1 {
        return Err(IngestError::Tags {
            path: path.to_path_buf(),
            detail: format!(
                "the rows are tagged by sensor in column '{column}' ({}), but not exactly one tag is the accelerometer, whose rows make the time base",
                listed()
            ),
        });
    }
    Ok(out)
}

/// One tag's rows: the clock's stamps and the value columns.
struct TagRows {
    stamps: Vec<f64>,
    values: Vec<Vec<f64>>,
}

/// The rows of tag `t`: the stamps of column `clock` and every value column.
fn rows_of(
    data: &[Vec<f64>],
    clock: usize,
    value_cols: &[usize],
    row_tag: &[Option<u8>],
    t: u8,
) -> TagRows {
    let pick = |col: &[f64]| -> Vec<f64> {
        col.iter()
            .zip(row_tag)
            .filter(|(_, r)| **r == Some(t))
            .map(|(v, _)| *v)
            .collect()
    };
    TagRows {
        stamps: pick(&data[clock]),
        values: value_cols.iter().map(|&j| pick(&data[j])).collect(),
    }
}

/// The role of value column `j` (0-based among the value columns) of a
/// `sensor`'s rows.
fn role_of(sensor: Sensor, j: usize) -> Role {
    match (sensor, j) {
        (Sensor::Accel, 0..=2) => Role::SENSOR_AXES[j],
        (Sensor::Gyro, 0..=2) => Role::SENSOR_AXES[3 + j],
        _ => Role::Other,
    }
}

/// The columns of the pivoted log: `<tag>.<column>` for every tag and
/// value column, the accelerometer's first.
fn pivoted_specs(
    cols: &[ColumnSpec],
    value_cols: &[usize],
    tag: &str,
    sensor: Sensor,
) -> Vec<ColumnSpec> {
    value_cols
        .iter()
        .enumerate()
        .map(|(j, &ci)| ColumnSpec {
            index: ci,
            name: format!("{tag}.{}", cols[ci].name),
            role: role_of(sensor, j),
            source: "tagged rows",
        })
        .collect()
}

/// The stamps (s) of the clock `kind` on the time base's scale and origin
/// (`origin`: the first accelerometer stamp of an ISO clock).
fn seconds(kind: TimeKind, raw: &[f64], origin: f64) -> Vec<f64> {
    let scale = match kind {
        TimeKind::Millis => 1e-3,
        TimeKind::Micros => 1e-6,
        _ => 1.0,
    };
    raw.iter().map(|v| (v - origin) * scale).collect()
}

/// Pivot a tagged log: the accelerometer's rows on their own time base, the
/// other tags resampled onto it. Returns the pivoted columns and the data
/// on the grid.
pub(crate) fn build(
    path: &Path,
    cols: &[ColumnSpec],
    data: Vec<Vec<f64>>,
    tagging: &Tagging,
    opts: &IngestOptions,
    log: &mut ProcessingLog,
) -> Result<(Vec<ColumnSpec>, OnGrid), IngestError> {
    let (clock, kind) = cols
        .iter()
        .enumerate()
        .find_map(|(i, c)| match c.role {
            Role::Time(k) if k != TimeKind::TimeOfDay => Some((i, k)),
            _ => None,
        })
        .ok_or_else(|| IngestError::TimeBase {
            path: path.to_path_buf(),
            detail: "the rows are tagged by sensor, and each sensor's rows need their own stamps, but the log has no clock column".into(),
        })?;
    let value_cols: Vec<usize> = (0..cols.len())
        .filter(|&i| i != tagging.col && !matches!(cols[i].role, Role::Time(_) | Role::Text))
        .collect();
    if value_cols.len() < 3 {
        return Err(IngestError::Tags {
            path: path.to_path_buf(),
            detail: format!("the rows are tagged by sensor, but {} value column(s) follow the tag; expected an X, a Y and a Z", value_cols.len()),
        });
    }
    let accel = tagging
        .tags
        .iter()
        .position(|t| t.1 == Sensor::Accel)
        .unwrap_or(0);
    let a = rows_of(&data, clock, &value_cols, &tagging.row_tag, accel as u8);
    let mut specs = vec![ColumnSpec {
        index: clock,
        name: cols[clock].name.clone(),
        role: cols[clock].role,
        source: cols[clock].source,
    }];
    specs.extend(pivoted_specs(
        cols,
        &value_cols,
        &tagging.tags[accel].0,
        Sensor::Accel,
    ));
    let origin = if kind == TimeKind::Iso {
        a.stamps[0]
    } else {
        0.0
    };
    let track = tone_track(&seconds(kind, &a.stamps, origin), &a.values);
    let mut sub = vec![a.stamps.clone()];
    sub.extend(a.values);
    let n = a.stamps.len();
    let (time, mut grid_data, info) = timebase::build(path, &specs, sub, n, opts, log)?;
    for (t, (tag, sensor, _)) in tagging.tags.iter().enumerate().filter(|(t, _)| *t != accel) {
        let r = rows_of(&data, clock, &value_cols, &tagging.row_tag, t as u8);
        let on = onto(&track, &seconds(kind, &r.stamps, origin), &r.values, &time);
        specs.extend(pivoted_specs(cols, &value_cols, tag, *sensor));
        grid_data.extend(on);
    }
    record(
        &tagging.tags,
        accel,
        kind,
        origin,
        &data[clock],
        &tagging.row_tag,
        log,
    );
    Ok((specs, (time, grid_data, info)))
}

/// The tone's track from the strongest of the accelerometer's rows
/// (`values` at stamps `s`, s).
fn tone_track(s: &[f64], values: &[Vec<f64>]) -> ToneTrack {
    let (st, vals) = sorted(s, values);
    vals.iter()
        .filter(|v| v.iter().all(|x| x.is_finite()))
        .max_by(|a, b| spread(a).total_cmp(&spread(b)))
        .map(|v| ToneTrack::from_lead(&st, v))
        .unwrap_or_default()
}

/// The stamps `s` sorted with repeated stamps after the first dropped, and
/// each of `values` in that order.
fn sorted(s: &[f64], values: &[Vec<f64>]) -> (Vec<f64>, Vec<Vec<f64>>) {
    let mut order: Vec<usize> = (0..s.len()).collect();
    order.sort_by(|&i, &j| s[i].total_cmp(&s[j]));
    order.dedup_by(|j, i| s[*j] <= s[*i]);
    let st = order.iter().map(|&i| s[i]).collect();
    (
        st,
        values
            .iter()
            .map(|v| order.iter().map(|&i| v[i]).collect())
            .collect(),
    )
}

/// Each value column of one tag's rows, from its own stamps `s` (s) onto
/// the time base `time` through the accelerometer's tone `track` where it
/// has one ([`harmonic`]), else by the natural cubic spline.
fn onto(track: &ToneTrack, s: &[f64], values: &[Vec<f64>], time: &[f64]) -> Vec<Vec<f64>> {
    let (st, vals) = sorted(s, values);
    vals.iter()
        .map(|v| {
            harmonic::onto(track, &st, v, time)
                .map(|(on, _)| on)
                .or_else(|| spline_onto(&st, v, time))
                .unwrap_or_else(|| vec![f64::NAN; time.len()])
        })
        .collect()
}

/// Log the pivot: each tag's own rate, and how the others reach the grid.
fn record(
    tags: &[(String, Sensor, usize)],
    accel: usize,
    kind: TimeKind,
    origin: f64,
    clock: &[f64],
    row_tag: &[Option<u8>],
    log: &mut ProcessingLog,
) {
    let mut rates = BTreeMap::new();
    for (t, (tag, _, _)) in tags.iter().enumerate() {
        let raw: Vec<f64> = clock
            .iter()
            .zip(row_tag)
            .filter(|(_, r)| **r == Some(t as u8))
            .map(|(v, _)| *v)
            .collect();
        let mut s = seconds(kind, &raw, origin);
        s.sort_by(f64::total_cmp);
        rates.insert(tag.clone(), 1.0 / median_positive_step(&s));
    }
    log.repair(
        "ingest",
        format!(
            "pivoted the tagged rows: the accelerometer's ('{}', {:.3} Hz) make the time base; {} resampled onto it from their own stamps through the accelerometer's tone (its local harmonic model and a natural cubic spline through the residual)",
            tags[accel].0,
            rates[&tags[accel].0],
            tags.iter()
                .enumerate()
                .filter(|(t, _)| *t != accel)
                .map(|(_, (tag, s, _))| format!(
                    "'{tag}' ({}{}, {:.3} Hz)",
                    s.name(),
                    if matches!(s, Sensor::Gyro) { "" } else { ", kept as other" },
                    rates[tag]
                ))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    );
}
