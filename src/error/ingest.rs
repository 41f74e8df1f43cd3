//! Ingest's errors and the place in a file they point at.

use std::fmt;
use std::path::PathBuf;

use serde::Serialize;

/// A place in the source file, for error messages.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub enum Location {
    /// 1-based line of a text file.
    Line(usize),
    /// 0-based row and column of a sheet; shown as an A1 reference.
    Cell { sheet: String, row: u32, col: u32 },
}

impl Location {
    /// The same row, at another column (0-based field index).
    pub fn at_column(&self, col: usize) -> Location {
        match self {
            Location::Line(l) => Location::Line(*l),
            Location::Cell { sheet, row, .. } => Location::Cell {
                sheet: sheet.clone(),
                row: *row,
                col: col as u32,
            },
        }
    }
}

/// Excel column letters for a 0-based column index.
pub fn column_letters(mut col: u32) -> String {
    let mut s = Vec::new();
    loop {
        s.push(b'A' + (col % 26) as u8);
        if col < 26 {
            break;
        }
        col = col / 26 - 1;
    }
    s.reverse();
    String::from_utf8(s).unwrap_or_default()
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::Line(l) => write!(f, "line {l}"),
            Location::Cell { sheet, row, col } => {
                write!(
                    f,
                    "sheet '{sheet}', cell {}{}",
                    column_letters(*col),
                    row + 1
                )
            }
        }
    }
}

/// A log that cannot be read: the file, the line or cell, what was found
/// and what was expected.
#[derive(Debug, thiserror::Error)]
pub enum IngestError {
    #[error("cannot read {path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: the file is empty; expected a sensor log with at least two data rows")]
    Empty { path: PathBuf },
    #[error("{path}: {loc}: found only a header ({header}) and no data rows; expected numeric rows below it")]
    HeaderOnly {
        path: PathBuf,
        loc: Location,
        header: String,
    },
    #[error("{path}: no numeric data found: {detail}")]
    NoNumericData { path: PathBuf, detail: String },
    #[error("{path}: {loc}, column '{column}': found '{found}', expected {expected}")]
    BadCell {
        path: PathBuf,
        loc: Location,
        column: String,
        found: String,
        expected: String,
    },
    #[error(
        "{path}: only {rows} data row(s) ({loc}); expected at least {min} to form a time base"
    )]
    TooFewRows {
        path: PathBuf,
        loc: Location,
        rows: usize,
        min: usize,
    },
    #[error("{path}: no sheet holds numeric data; sheets: {sheets}")]
    NoNumericSheet { path: PathBuf, sheets: String },
    #[error("{path}: no sheet named '{sheet}'; sheets: {available}")]
    SheetNotFound {
        path: PathBuf,
        sheet: String,
        available: String,
    },
    #[error("{path}: cannot open as a workbook: {detail}")]
    Workbook { path: PathBuf, detail: String },
    #[error("column roles '{spec}': {detail}")]
    ColumnsSpec { spec: String, detail: String },
    #[error("{path}: {detail}")]
    Column { path: PathBuf, detail: String },
    #[error("{path}: no time base: the log has no time column ({columns}); expected a sample rate for it ([sensor] sample_rate_hz in the config)")]
    NoTimeBase { path: PathBuf, columns: String },
    #[error("{path}: {detail}")]
    TimeBase { path: PathBuf, detail: String },
    #[error("{path}: refused, too large: {detail}")]
    TooLarge { path: PathBuf, detail: String },
}
