//! Workbooks through calamine: .xlsx, .xlsm (PLX-DAQ v2), .xls and .ods.
//!
//! PLX-DAQ workbooks carry template and settings sheets beside the data, so
//! the sheet with the most numeric cells is taken unless `--sheet` names one.

use std::io::Cursor;
use std::path::Path;

use calamine::{Data, Range, Reader};

use super::table::{column_letters, shape_rows, Cell, DataBlock, Location, RawRow, RawTable};
use super::text::{parse_iso, parse_number, parse_time_of_day};
use super::{Format, IngestError};
use crate::processing::ProcessingLog;

/// Workbook format by magic bytes and extension, or `None` for text.
pub fn workbook_format(path: &Path, bytes: &[u8]) -> Option<Format> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .unwrap_or_default();
    let zip = bytes.starts_with(b"PK\x03\x04");
    let ole = bytes.starts_with(&[0xD0, 0xCF, 0x11, 0xE0, 0xA1, 0xB1, 0x1A, 0xE1]);
    match ext.as_str() {
        "xlsx" => Some(Format::Xlsx),
        "xlsm" => Some(Format::Xlsm),
        "xls" if ole => Some(Format::Xls),
        "ods" => Some(Format::Ods),
        _ if ole => Some(Format::Xls),
        _ if zip => {
            // A zip with another extension: guess from its content.
            let s = String::from_utf8_lossy(&bytes[..bytes.len().min(4096)]).into_owned();
            if s.contains("opendocument") {
                Some(Format::Ods)
            } else {
                Some(Format::Xlsx)
            }
        }
        _ => None,
    }
}

/// Seconds since the Unix epoch for an Excel serial date (1900 system).
fn excel_serial_to_unix(v: f64, is_1904: bool) -> f64 {
    let epoch = if is_1904 { 24107.0 } else { 25569.0 };
    (v - epoch) * 86400.0
}

fn to_cell(d: &Data) -> Cell {
    match d {
        Data::Empty => Cell::Empty,
        Data::Int(i) => Cell::Num(*i as f64),
        Data::Float(f) => Cell::Num(*f),
        Data::Bool(b) => Cell::Num(if *b { 1.0 } else { 0.0 }),
        Data::DateTime(dt) => {
            let v = dt.as_f64();
            if (0.0..1.0).contains(&v) {
                Cell::TimeOfDay(v * 86400.0)
            } else {
                Cell::DateTime(excel_serial_to_unix(v, false))
            }
        }
        Data::DateTimeIso(s) => parse_iso(s)
            .map(Cell::DateTime)
            .or_else(|| parse_time_of_day(s).map(Cell::TimeOfDay))
            .unwrap_or_else(|| Cell::Text(s.as_str().into())),
        Data::DurationIso(s) => Cell::Text(s.as_str().into()),
        Data::String(s) => {
            let t = s.trim();
            if t.is_empty() {
                Cell::Empty
            } else if let Some(v) = parse_number(t, false) {
                Cell::Num(v)
            } else if let Some(v) = parse_iso(t) {
                Cell::DateTime(v)
            } else if let Some(v) = parse_time_of_day(t) {
                Cell::TimeOfDay(v)
            } else {
                Cell::Text(t.into())
            }
        }
        Data::Error(e) => Cell::Text(format!("#{e:?}").into()),
    }
}

fn numeric_cells(r: &Range<Data>) -> usize {
    r.used_cells()
        .filter(|(_, _, d)| matches!(d, Data::Int(_) | Data::Float(_)))
        .count()
}

fn open(
    path: &Path,
    bytes: &[u8],
    fmt: Format,
) -> Result<calamine::Sheets<Cursor<Vec<u8>>>, IngestError> {
    let cur = Cursor::new(bytes.to_vec());
    let err = |e: String| IngestError::Workbook {
        path: path.to_path_buf(),
        detail: e,
    };
    Ok(match fmt {
        Format::Xlsx | Format::Xlsm => {
            calamine::Sheets::Xlsx(calamine::Xlsx::new(cur).map_err(|e| err(e.to_string()))?)
        }
        Format::Xls => {
            calamine::Sheets::Xls(calamine::Xls::new(cur).map_err(|e| err(e.to_string()))?)
        }
        Format::Ods => {
            calamine::Sheets::Ods(calamine::Ods::new(cur).map_err(|e| err(e.to_string()))?)
        }
        Format::Csv => return Err(err("not a workbook".into())),
    })
}

/// The largest sheet read, in cells (rows × columns of its used range): a
/// million-row PLX-DAQ log of 25 columns. A malformed workbook can declare
/// a far larger range with two stray cells.
pub const MAX_SHEET_CELLS: usize = 25_000_000;

thread_local! {
    static READER_ACTIVE: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Keep the default panic message for every panic except one inside the
/// workbook reader on this thread, which becomes an error instead.
fn quiet_panics_in_reader() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let prev = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !READER_ACTIVE.with(|a| a.get()) {
                prev(info);
            }
        }));
    });
}

/// Read the data sheet of a workbook into the raw cell table.
pub(crate) fn read_workbook(
    path: &Path,
    bytes: &[u8],
    fmt: Format,
    sheet: Option<&str>,
    log: &mut ProcessingLog,
) -> Result<RawTable, IngestError> {
    // calamine has arithmetic that overflows on malformed records (found by
    // fuzzing: an XLS RK record with col_last < col_first); with overflow
    // checks on it panics. A panic in the reader is a malformed file, not a
    // crash of drumval.
    quiet_panics_in_reader();
    READER_ACTIVE.with(|a| a.set(true));
    let res = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        read_workbook_inner(path, bytes, fmt, sheet, log)
    }));
    READER_ACTIVE.with(|a| a.set(false));
    match res {
        Ok(r) => r,
        Err(_) => Err(IngestError::Workbook {
            path: path.to_path_buf(),
            detail: "the workbook reader failed on malformed content; expected a valid .xlsx, .xlsm, .xls or .ods file".into(),
        }),
    }
}

/// One sheet of a workbook: its name and its used range.
struct Sheet {
    name: String,
    range: Range<Data>,
}

fn read_workbook_inner(
    path: &Path,
    bytes: &[u8],
    fmt: Format,
    sheet: Option<&str>,
    log: &mut ProcessingLog,
) -> Result<RawTable, IngestError> {
    let mut wb = open(path, bytes, fmt)?;
    let names = wb.sheet_names().to_vec();
    let ranges = read_sheets(&mut wb, &names, log);
    let Sheet { name, range } = match sheet {
        Some(want) => named_sheet(path, ranges, &names, want)?,
        None => busiest_sheet(path, ranges, log)?,
    };
    check_sheet_size(path, &name, &range)?;
    let (r0, c0) = range.start().unwrap_or((0, 0));
    let rows = sheet_rows(&name, &range, r0, c0);
    let (shaped, data) = shape_rows(
        rows,
        None,
        |w, n| DataBlock::sheet(name.clone(), c0, w, n),
        |loc| match loc {
            Location::Cell { row, .. } => *row,
            Location::Line(l) => *l as u32,
        },
    );
    if data.is_empty() {
        if let Some((loc, h)) = shaped.header {
            return Err(IngestError::HeaderOnly {
                path: path.to_path_buf(),
                loc,
                header: h.join(","),
            });
        }
        return Err(IngestError::NoNumericData {
            path: path.to_path_buf(),
            detail: format!("sheet '{name}' has no rows of numbers"),
        });
    }
    let dialect = dialect_name(fmt, &name, c0);
    log.detect("ingest", dialect.clone());
    Ok(RawTable {
        format: fmt,
        sheet: Some(name),
        dialect,
        header: shaped.header.as_ref().map(|(_, h)| h.clone()),
        rows: data,
        skipped: shaped.skipped,
    })
}

/// The used range of every sheet in `names` that can be read; the others
/// are reported.
fn read_sheets(
    wb: &mut calamine::Sheets<Cursor<Vec<u8>>>,
    names: &[String],
    log: &mut ProcessingLog,
) -> Vec<Sheet> {
    let mut ranges = Vec::new();
    for name in names {
        match wb.worksheet_range(name) {
            Ok(r) => ranges.push(Sheet {
                name: name.clone(),
                range: r,
            }),
            Err(e) => log.warn("ingest", format!("sheet '{name}' could not be read: {e}")),
        }
    }
    ranges
}

/// The sheet named `want` (exactly, else ignoring case), or the error that
/// lists the workbook's sheets `names`.
fn named_sheet(
    path: &Path,
    ranges: Vec<Sheet>,
    names: &[String],
    want: &str,
) -> Result<Sheet, IngestError> {
    ranges
        .into_iter()
        .find(|s| s.name == want || s.name.eq_ignore_ascii_case(want))
        .ok_or_else(|| IngestError::SheetNotFound {
            path: path.to_path_buf(),
            sheet: want.to_string(),
            available: quoted(names),
        })
}

/// The sheet with the most numeric cells (the first of equals), reported
/// with every sheet's count; an error when no sheet holds two numbers.
fn busiest_sheet(
    path: &Path,
    ranges: Vec<Sheet>,
    log: &mut ProcessingLog,
) -> Result<Sheet, IngestError> {
    let scored: Vec<(usize, String, Range<Data>)> = ranges
        .into_iter()
        .map(|s| (numeric_cells(&s.range), s.name, s.range))
        .collect();
    let best = scored
        .iter()
        .enumerate()
        .max_by_key(|(i, s)| (s.0, usize::MAX - i))
        .map(|(i, _)| i);
    match best {
        Some(i) if scored[i].0 >= 2 => {
            let desc = scored
                .iter()
                .map(|(n, name, _)| format!("'{name}' ({n} numbers)"))
                .collect::<Vec<_>>()
                .join(", ");
            let (_, n, r) = scored.into_iter().nth(i).unwrap_or_else(|| unreachable!());
            log.detect(
                "ingest",
                format!("took sheet '{n}' as the data sheet; sheets: {desc}"),
            );
            Ok(Sheet { name: n, range: r })
        }
        _ => {
            let desc = scored
                .iter()
                .map(|(_, name, r)| {
                    let (h, w) = r.get_size();
                    format!("'{name}' ({h}x{w} cells, no numbers)")
                })
                .collect::<Vec<_>>()
                .join(", ");
            Err(IngestError::NoNumericSheet {
                path: path.to_path_buf(),
                sheets: if desc.is_empty() { "none".into() } else { desc },
            })
        }
    }
}

/// Refuse a sheet `name` whose used range spans more than
/// [`MAX_SHEET_CELLS`].
fn check_sheet_size(path: &Path, name: &str, range: &Range<Data>) -> Result<(), IngestError> {
    let (h, w) = range.get_size();
    if h.saturating_mul(w) > MAX_SHEET_CELLS {
        return Err(IngestError::TooLarge {
            path: path.to_path_buf(),
            detail: format!(
                "sheet '{name}' spans {h} rows x {w} columns ({} million cells); drumval reads sheets of up to {} million cells (is a stray cell far outside the data?)",
                h.saturating_mul(w) / 1_000_000,
                MAX_SHEET_CELLS / 1_000_000
            ),
        });
    }
    Ok(())
}

/// The rows of sheet `name`'s `range` (starting at row `r0`, column `c0`)
/// as typed cells, trailing empties dropped.
fn sheet_rows(name: &str, range: &Range<Data>, r0: u32, c0: u32) -> Vec<RawRow> {
    range
        .rows()
        .enumerate()
        .map(|(i, row)| {
            let mut cells: Vec<Cell> = row.iter().map(to_cell).collect();
            while matches!(cells.last(), Some(Cell::Empty)) {
                cells.pop();
            }
            RawRow {
                loc: Location::Cell {
                    sheet: name.to_string(),
                    row: r0 + i as u32,
                    col: c0,
                },
                cells,
            }
        })
        .collect()
}

/// The dialect for the provenance: format, sheet and first data column.
fn dialect_name(fmt: Format, name: &str, c0: u32) -> String {
    format!(
        "{} workbook, sheet '{name}', data from column {}",
        match fmt {
            Format::Xlsx => "xlsx",
            Format::Xlsm => "xlsm",
            Format::Xls => "xls",
            Format::Ods => "ods",
            Format::Csv => "csv",
        },
        column_letters(c0)
    )
}

fn quoted(names: &[String]) -> String {
    names
        .iter()
        .map(|n| format!("'{n}'"))
        .collect::<Vec<_>>()
        .join(", ")
}
