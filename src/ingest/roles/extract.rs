//! The numbers of every column with a role: each non-text column taken
//! out of the column store and converted in place (no second copy of the
//! data), a cell that is not what its role reads (a finite number, a time
//! of day, an ISO-8601 date-time) an error that names it and its place.

use std::path::Path;

use crate::error::IngestError;
use crate::ingest::spec::{ColumnSpec, Role, TimeKind};
use crate::ingest::table::{CellRef, RawTable};

/// The numeric values of every non-text column, checked: a cell that is not
/// a finite number in a numeric column is an error that names it. The
/// columns are taken out of the table and converted where they lie, so no
/// second copy of the data is made.
pub(crate) fn extract(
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
                        "a number"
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
