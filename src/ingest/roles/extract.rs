//! The numbers of every column with a role: each non-text column taken
//! out of the column store and converted in place (no second copy of the
//! data), a cell that is not what its role reads (a finite number, a time
//! of day, an ISO-8601 date-time) an error that names it and its place.
//! A clock of Unix epoch stamps (in s, ms or µs, told by magnitude) is
//! counted from its earliest stamp, as a device clock counts from reset.

use std::path::Path;

use crate::error::IngestError;
use crate::ingest::spec::{ColumnSpec, Role, TimeKind};
use crate::ingest::table::{CellRef, RawTable};
use crate::processing::ProcessingLog;

/// The numeric values of every non-text column, checked: a cell that is not
/// a finite number in a numeric column is an error that names it. The
/// columns are taken out of the table and converted where they lie, so no
/// second copy of the data is made.
pub(crate) fn extract(
    path: &Path,
    table: &mut RawTable,
    cols: &[ColumnSpec],
    log: &mut ProcessingLog,
) -> Result<Vec<Vec<f64>>, IngestError> {
    let mut out = extract_columns(path, table, cols)?;
    for (c, v) in cols.iter().zip(out.iter_mut()) {
        from_epoch(c, v, log);
    }
    Ok(out)
}

/// The lowest stamp of a clock column `v` in its unit where it is a Unix
/// epoch stamp (in s from 2001 on, ms or µs; a device clock or a run's
/// seconds never reach these), and its unit's name.
fn epoch_origin(role: Role, v: &[f64]) -> Option<(f64, &'static str)> {
    let (low, unit) = match role {
        Role::Time(TimeKind::Seconds | TimeKind::Timer) => (1e9, "s"),
        Role::Time(TimeKind::Millis) => (1e12, "ms"),
        Role::Time(TimeKind::Micros) => (1e15, "µs"),
        _ => return None,
    };
    let min = v
        .iter()
        .copied()
        .filter(|x| x.is_finite())
        .fold(f64::INFINITY, f64::min);
    (min >= low && min < 100.0 * low).then_some((min, unit))
}

/// Count the clock column `v` of `c` from its earliest stamp where it
/// holds Unix epoch stamps, and record it.
fn from_epoch(c: &ColumnSpec, v: &mut [f64], log: &mut ProcessingLog) {
    let Some((origin, unit)) = epoch_origin(c.role, v) else {
        return;
    };
    v.iter_mut().for_each(|x| *x -= origin);
    log.detect(
        "ingest",
        format!(
            "column '{}' holds Unix epoch stamps in {unit} (the first {origin} {unit} after 1970-01-01 UTC): the times count from it",
            c.name
        ),
    );
}

/// The columns of `cols` out of `table` (see [`extract`]).
fn extract_columns(
    path: &Path,
    table: &mut RawTable,
    cols: &[ColumnSpec],
) -> Result<Vec<Vec<f64>>, IngestError> {
    let mut out = Vec::with_capacity(cols.len());
    for c in cols {
        if c.role == Role::Text {
            out.push(Vec::new());
            continue;
        }
        let want_time = matches!(
            c.role,
            Role::Time(TimeKind::TimeOfDay) | Role::Time(TimeKind::Iso)
        );
        let mut column = table.rows.take_column(c.index);
        if !want_time {
            match column.into_finite_numbers() {
                Ok(v) => {
                    out.push(v);
                    continue;
                }
                Err(back) => column = back,
            }
        }
        let block = &table.rows;
        let v = column.into_values(|i, cell| {
            let x = match (cell, want_time) {
                // A missing value: filled later from a local model, and reported.
                (CellRef::Empty, _) => return Ok(f64::NAN),
                (CellRef::Num(x), false) => x,
                (CellRef::TimeOfDay(x), true) | (CellRef::DateTime(x), true) => x,
                (CellRef::Num(x), true)
                    if c.role == Role::Time(TimeKind::TimeOfDay) && (0.0..1.0).contains(&x) =>
                {
                    x * 86400.0
                }
                _ => {
                    let expected = if want_time {
                        if c.role == Role::Time(TimeKind::Iso) {
                            "an ISO-8601 date-time like 2024-10-31T04:06:18.17"
                        } else {
                            "a time of day like 19:28:02"
                        }
                    } else {
                        "a number (repair or delete the row)"
                    };
                    return Err(IngestError::BadCell {
                        path: path.to_path_buf(),
                        loc: block.cell_loc(i, c.index),
                        column: c.name.clone(),
                        found: cell.to_cell().describe(),
                        expected: expected.into(),
                    });
                }
            };
            if !x.is_finite() {
                // `inf` is also what a number past the doubles' range reads as.
                let expected = if x.is_infinite() {
                    "a finite number (a value beyond ±1.8e308 reads as infinite; drop or repair the row)"
                } else {
                    "a finite number (drop or repair the row)"
                };
                return Err(IngestError::BadCell {
                    path: path.to_path_buf(),
                    loc: block.cell_loc(i, c.index),
                    column: c.name.clone(),
                    found: format!("{x}"),
                    expected: expected.into(),
                });
            }
            Ok(x)
        })?;
        out.push(v);
    }
    Ok(out)
}
