//! The summary as a polars DataFrame (the `fleet` feature): the columns of
//! [`SUMMARY`] in order, each in its kind's type (text `String`, number
//! `Float64`, whole number `Int64`, flag `Boolean`), one chunk. It is
//! what `summary.parquet` is written from, and a part's `summary.parquet`
//! is read back through it: checked to have the summary's columns and
//! types, each row read back by its columns' accessors.

use std::path::Path;

use polars::prelude::{Column, DataFrame, PolarsResult};

use super::columns::{names, Cell, ColumnKind, SummaryColumn, SUMMARY};
use super::row::RunRow;
use super::Summary;
use crate::error::{AnalysisError, Error, Result};

/// One column of the frame: `col`'s cells of every row, in its type.
fn frame_column(col: &SummaryColumn, rows: &[RunRow]) -> Column {
    let cells = rows.iter().map(|r| (col.get)(r));
    let name = col.name.into();
    match col.kind {
        ColumnKind::Text => Column::new(name, cells.map(Cell::text).collect::<Vec<_>>()),
        ColumnKind::Number => Column::new(name, cells.map(Cell::number).collect::<Vec<_>>()),
        ColumnKind::Index => {
            let v: Vec<i64> = cells.map(|c| c.index().unwrap_or_default()).collect();
            Column::new(name, v)
        }
        ColumnKind::Flag => {
            let v: Vec<bool> = cells.map(|c| c.flag().unwrap_or(false)).collect();
            Column::new(name, v)
        }
    }
}

/// The rows as the summary's frame.
pub fn rows_frame(rows: &[RunRow]) -> Result<DataFrame> {
    let columns = SUMMARY.iter().map(|c| frame_column(c, rows)).collect();
    DataFrame::new(columns).map_err(|e| Error::Internal(format!("summary frame: {e}")))
}

impl Summary {
    /// A frame read back (a part's `summary.parquet`), checked to have the
    /// summary's columns; `file` names it in errors.
    pub fn from_frame(frame: DataFrame, file: &Path) -> Result<Self> {
        let have: Vec<String> = frame
            .get_column_names()
            .iter()
            .map(|c| c.to_string())
            .collect();
        if have != names() {
            return Err(AnalysisError::Inputs(format!(
                "{}: not a drumval batch summary: its columns are {}; expected {}",
                file.display(),
                have.join(", "),
                names().join(", ")
            ))
            .into());
        }
        let rows = read_rows(&frame).map_err(|e| {
            AnalysisError::Inputs(format!(
                "{}: not a drumval batch summary: {e}",
                file.display()
            ))
        })?;
        Self::from_rows(&rows)
    }

    /// The frame.
    pub fn frame(&self) -> &DataFrame {
        &self.frame
    }
}

/// One cell of a frame read back, as its column's kind.
fn read_cell(col: &SummaryColumn, c: &Column, i: usize) -> PolarsResult<Cell> {
    Ok(match col.kind {
        ColumnKind::Text => Cell::Text(c.str()?.get(i).map(str::to_string)),
        ColumnKind::Number => Cell::Number(c.f64()?.get(i)),
        ColumnKind::Index => Cell::Index(c.i64()?.get(i)),
        ColumnKind::Flag => Cell::Flag(c.bool()?.get(i)),
    })
}

/// Whether a frame's column has the type of its summary column.
fn check_kind(col: &SummaryColumn, c: &Column) -> PolarsResult<()> {
    match col.kind {
        ColumnKind::Text => c.str().map(|_| ()),
        ColumnKind::Number => c.f64().map(|_| ()),
        ColumnKind::Index => c.i64().map(|_| ()),
        ColumnKind::Flag => c.bool().map(|_| ()),
    }
}

/// The rows of a summary frame, each column read back by its accessor.
fn read_rows(df: &DataFrame) -> std::result::Result<Vec<RunRow>, String> {
    let cols = SUMMARY
        .iter()
        .map(|c| {
            let col = df.column(c.name)?;
            check_kind(c, col)?;
            Ok((c, col))
        })
        .collect::<PolarsResult<Vec<_>>>()
        .map_err(|e| e.to_string())?;
    (0..df.height())
        .map(|i| {
            let mut row = RunRow::empty();
            for (c, col) in &cols {
                let cell = read_cell(c, col, i).map_err(|e| e.to_string())?;
                (c.set)(&mut row, cell).map_err(|e| match e.is_empty() {
                    true => format!("row {}, column {}", i + 1, c.name),
                    false => format!("row {}, column {}: {e}", i + 1, c.name),
                })?;
            }
            Ok(row)
        })
        .collect()
}
