//! The raw table: rows of typed cells with their source location, as read
//! from text or a workbook, before columns get roles. [`shape`] finds the
//! header and the data block and records every skipped row with its reason.

use std::collections::BTreeMap;
use std::fmt;

use serde::Serialize;

use super::Format;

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

/// One typed cell.
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    Empty,
    Num(f64),
    /// Boxed so a cell stays 24 bytes: a million-row log holds millions.
    Text(Box<str>),
    /// Seconds since midnight (an Excel fraction-of-a-day cell or `hh:mm:ss`).
    TimeOfDay(f64),
    /// Seconds since the Unix epoch (ISO-8601 text or an Excel date-time).
    DateTime(f64),
}

impl Cell {
    pub fn is_empty(&self) -> bool {
        matches!(self, Cell::Empty)
    }
    /// Numbers and times count as data; text does not.
    pub fn is_data(&self) -> bool {
        matches!(self, Cell::Num(_) | Cell::TimeOfDay(_) | Cell::DateTime(_))
    }
    pub fn describe(&self) -> String {
        match self {
            Cell::Empty => "an empty cell".into(),
            Cell::Num(v) => format!("{v}"),
            Cell::Text(s) => s.to_string(),
            Cell::TimeOfDay(s) => format!("time of day {s} s"),
            Cell::DateTime(s) => format!("date-time {s} s"),
        }
    }
}

/// A data row with its location.
#[derive(Debug, Clone)]
pub struct RawRow {
    pub loc: Location,
    pub cells: Vec<Cell>,
}

/// The table as read, before roles and units.
#[derive(Debug, Clone)]
pub struct RawTable {
    pub format: Format,
    pub sheet: Option<String>,
    /// Delimiter, decimal mark, encoding and such, for the provenance.
    pub dialect: String,
    /// Column names; `None` for a headerless file.
    pub header: Option<Vec<String>>,
    pub header_loc: Option<Location>,
    pub rows: Vec<RawRow>,
    /// Skipped rows, counted by reason.
    pub skipped: BTreeMap<String, usize>,
}

/// Is a row "data-like": at least half of its non-empty cells are numbers or
/// times, and at least one is.
fn data_like(cells: &[Cell]) -> bool {
    let non_empty = cells.iter().filter(|c| !c.is_empty()).count();
    let data = cells.iter().filter(|c| c.is_data()).count();
    data > 0 && 2 * data >= non_empty
}

fn width(cells: &[Cell]) -> usize {
    cells
        .iter()
        .rposition(|c| !c.is_empty())
        .map_or(0, |i| i + 1)
}

/// Candidate header row: text cells only (empties allowed).
fn text_like(cells: &[Cell]) -> bool {
    cells.iter().any(|c| matches!(c, Cell::Text(_)))
        && cells
            .iter()
            .all(|c| matches!(c, Cell::Text(_) | Cell::Empty))
}

/// What [`shape`] found before the data starts.
pub struct Shaped {
    pub header: Option<(Location, Vec<String>)>,
    pub rows: Vec<RawRow>,
    pub skipped: BTreeMap<String, usize>,
}

/// Find the header and the data block among `rows`.
///
/// The data width is the most common width among data-like rows. The header
/// is the last text-only row before the first data row of that width (or a
/// PLX-DAQ `LABEL` row given as `label`). Rows before the header are a
/// preamble; rows after it that do not have the data's shape are skipped
/// with a reason (banner or boot noise, a repeated header, a truncated last
/// line, notes below the data).
pub fn shape(rows: Vec<RawRow>, label: Option<(Location, Vec<String>)>) -> Shaped {
    let mut skipped: BTreeMap<String, usize> = BTreeMap::new();
    let mut counts: BTreeMap<usize, usize> = BTreeMap::new();
    for r in &rows {
        if data_like(&r.cells) {
            *counts.entry(width(&r.cells)).or_default() += 1;
        }
    }
    // Most common width; ties go to the wider one.
    let data_width = counts
        .iter()
        .max_by_key(|(w, n)| (**n, **w))
        .map(|(w, _)| *w)
        .unwrap_or(0);
    let first_data = rows
        .iter()
        .position(|r| data_like(&r.cells) && width(&r.cells) >= data_width);
    let Some(first_data) = first_data else {
        // No data rows: report a header if there is one, for a clear message.
        let header = label.or_else(|| {
            rows.iter()
                .find(|r| text_like(&r.cells))
                .map(|r| (r.loc.clone(), cell_texts(&r.cells)))
        });
        return Shaped {
            header,
            rows: Vec::new(),
            skipped,
        };
    };
    let mut header = label;
    let mut header_idx = None;
    if header.is_none() {
        if let Some(i) = (0..first_data).rev().find(|&i| text_like(&rows[i].cells)) {
            let named = rows[i].cells.iter().filter(|c| !c.is_empty()).count();
            // A usable header names at least half of the data columns.
            if 2 * named >= data_width && width(&rows[i].cells) <= data_width + 1 {
                header = Some((rows[i].loc.clone(), cell_texts(&rows[i].cells)));
                header_idx = Some(i);
            } else {
                *skipped
                    .entry(format!(
                        "banner or unusable header line ({named} of {data_width} columns named)"
                    ))
                    .or_default() += 1;
                header_idx = Some(i);
            }
        }
    }
    let preamble = match header_idx {
        Some(i) => (0..first_data).filter(|&j| j != i).count(),
        None => first_data,
    };
    if preamble > 0 {
        *skipped
            .entry("preamble before the data".into())
            .or_default() += preamble;
    }
    let header_norm: Option<Vec<String>> = header
        .as_ref()
        .map(|(_, h)| h.iter().map(|s| s.trim().to_ascii_lowercase()).collect());
    let n = rows.len();
    let last_data = rows
        .iter()
        .rposition(|r| data_like(&r.cells) && width(&r.cells) >= data_width)
        .unwrap_or(first_data);
    let mut data = Vec::with_capacity(n - first_data);
    for (i, r) in rows.into_iter().enumerate().skip(first_data) {
        let w = width(&r.cells);
        if w == 0 {
            *skipped.entry("empty row".into()).or_default() += 1;
            continue;
        }
        if data_like(&r.cells) && w >= data_width {
            // Cells past the usual width (a status word on one row) belong to
            // columns that are mostly empty; the columns stage sorts them out.
            data.push(r);
            continue;
        }
        let reason = if i > last_data {
            if data_like(&r.cells) && i == n - 1 {
                format!("truncated last line ({w} of {data_width} fields)")
            } else {
                "notes below the data".into()
            }
        } else if text_like(&r.cells)
            && header_norm.as_ref().is_some_and(|h| {
                cell_texts(&r.cells)
                    .iter()
                    .map(|s| s.trim().to_ascii_lowercase())
                    .collect::<Vec<_>>()
                    == *h
            })
        {
            "repeated header".into()
        } else if data_like(&r.cells) {
            // A short data-like row in the middle is a torn line (a serial
            // overrun); it is not trusted.
            format!("torn row ({w} of {data_width} fields)")
        } else {
            "banner or noise line".into()
        };
        *skipped.entry(reason).or_default() += 1;
    }
    skipped.retain(|_, n| *n > 0);
    Shaped {
        header,
        rows: data,
        skipped,
    }
}

fn cell_texts(cells: &[Cell]) -> Vec<String> {
    cells
        .iter()
        .map(|c| match c {
            Cell::Text(s) => s.trim().to_string(),
            Cell::Empty => String::new(),
            other => other.describe(),
        })
        .collect()
}
