//! The batch summary as a polars DataFrame: one row a run ([`row::RunRow`]),
//! the columns of [`columns::SUMMARY`] in that order. `summary.csv` and `summary.parquet` are this
//! frame written out (by the report layer); the claim groups it
//! ([`super::claim`]); the merge of a sharded batch stacks the parts'
//! frames and sorts them by `run_index` ([`super::merge`]).

use std::path::Path;

use polars::prelude::{Column, DataFrame, PolarsResult, SortMultipleOptions};

use crate::error::{AnalysisError, Error, Result};
use columns::{name, names, Cell, ColumnKind, SummaryColumn, SUMMARY};
use row::RunRow;

pub mod columns;
pub mod row;

/// A batch's summary: one row a run, in the order of the batch's run list.
#[derive(Debug, Clone)]
pub struct Summary {
    frame: DataFrame,
}

fn polars_err(what: &str) -> impl Fn(polars::error::PolarsError) -> Error + '_ {
    move |e| Error::Internal(format!("{what}: {e}"))
}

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

impl Summary {
    /// The summary of a batch's rows, in their order.
    pub fn from_rows(rows: &[RunRow]) -> Result<Self> {
        let columns = SUMMARY.iter().map(|c| frame_column(c, rows)).collect();
        let frame = DataFrame::new(columns).map_err(polars_err("summary frame"))?;
        Ok(Self { frame })
    }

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
        let s = Self { frame };
        s.rows().map_err(|e| {
            AnalysisError::Inputs(format!(
                "{}: not a drumval batch summary: {e}",
                file.display()
            ))
        })?;
        Ok(s)
    }

    /// The frame.
    pub fn frame(&self) -> &DataFrame {
        &self.frame
    }

    /// Runs in the summary.
    pub fn len(&self) -> usize {
        self.frame.height()
    }

    /// Whether it holds no run.
    pub fn is_empty(&self) -> bool {
        self.frame.height() == 0
    }

    /// The parts' summaries stacked and sorted by `run_index` (stable), as
    /// one batch would have listed them.
    pub fn concat(parts: &[Summary]) -> Result<Self> {
        let Some(first) = parts.first() else {
            return Self::from_rows(&[]);
        };
        let mut frame = first.frame.clone();
        for p in &parts[1..] {
            frame
                .vstack_mut(&p.frame)
                .map_err(polars_err("stacking the parts"))?;
        }
        let mut frame = frame
            .sort(
                [name::RUN_INDEX],
                SortMultipleOptions::default().with_maintain_order(true),
            )
            .map_err(polars_err("sorting the runs"))?;
        // One chunk, as a batch's own frame has: the Parquet writer lays
        // out its row groups by chunk.
        frame.as_single_chunk();
        Ok(Self { frame })
    }

    /// The rows, for the report's table and plot.
    pub fn rows(&self) -> std::result::Result<Vec<RunRow>, String> {
        read_rows(&self.frame)
    }
}

/// One cell of a frame read back, as its column's kind.
fn read_cell(col: &SummaryColumn, c: &polars::prelude::Column, i: usize) -> PolarsResult<Cell> {
    Ok(match col.kind {
        ColumnKind::Text => Cell::Text(c.str()?.get(i).map(str::to_string)),
        ColumnKind::Number => Cell::Number(c.f64()?.get(i)),
        ColumnKind::Index => Cell::Index(c.i64()?.get(i)),
        ColumnKind::Flag => Cell::Flag(c.bool()?.get(i)),
    })
}

/// Whether a frame's column has the type of its summary column.
fn check_kind(col: &SummaryColumn, c: &polars::prelude::Column) -> PolarsResult<()> {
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
