//! Workbooks through calamine: .xlsx, .xlsm (PLX-DAQ v2), .xls and .ods.
//!
//! PLX-DAQ workbooks carry template and settings sheets beside the data, so
//! the sheet with the most numeric cells is taken unless `--sheet` names one.

use std::io::Cursor;
use std::path::Path;

use calamine::{Data, DataRef, Range, Reader, ReaderRef};

use super::lex::{parse_iso, parse_number, parse_time_of_day};
use crate::error::IngestError;
use crate::ingest::spec::Format;
use crate::ingest::table::{column_letters, shape, Cell, DataBlock, RawTable, RowInfo, RowInfos};
use crate::processing::ProcessingLog;

/// The extensions of the workbooks read.
const WORKBOOK_EXTENSIONS: &[&str] = &["xlsx", "xlsm", "xls", "ods"];

/// A file's extension, in lower case.
fn extension(path: &Path) -> String {
    path.extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .unwrap_or_default()
}

/// Workbook format by magic bytes (a zip for .xlsx, .xlsm and .ods, an
/// OLE compound file for .xls) and extension, or `None` for text: a file
/// named as a workbook that opens as neither is not read as one (see
/// [`not_a_workbook`]).
pub fn workbook_format(path: &Path, bytes: &[u8]) -> Option<Format> {
    let ext = extension(path);
    let zip = bytes.starts_with(b"PK\x03\x04");
    let ole = bytes.starts_with(&[0xD0, 0xCF, 0x11, 0xE0, 0xA1, 0xB1, 0x1A, 0xE1]);
    match ext.as_str() {
        "xlsx" if zip => Some(Format::Xlsx),
        "xlsm" if zip => Some(Format::Xlsm),
        "xls" if ole => Some(Format::Xls),
        "ods" if zip => Some(Format::Ods),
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

/// For a file [`workbook_format`] does not read as a workbook: where its
/// name says it is one, a warning if its content is text (a CSV saved
/// under a workbook's name, which is then read as text), else the error
/// that says it is neither.
pub fn not_a_workbook(
    path: &Path,
    bytes: &[u8],
    log: &mut ProcessingLog,
) -> Result<(), IngestError> {
    let ext = extension(path);
    if bytes.is_empty() || !WORKBOOK_EXTENSIONS.contains(&ext.as_str()) {
        return Ok(());
    }
    let opens = if ext == "xls" {
        "an OLE compound file (bytes D0 CF 11 E0)"
    } else {
        "a zip archive (bytes 50 4B 03 04, 'PK')"
    };
    if super::decode::looks_like_text(bytes) {
        log.warn(
            "ingest",
            format!(
                "{} is named .{ext}, but it holds text, not a workbook (a .{ext} opens as {opens}): read as a text log",
                path.display()
            ),
        );
        return Ok(());
    }
    let head: Vec<String> = bytes.iter().take(8).map(|b| format!("{b:02X}")).collect();
    Err(IngestError::Workbook {
        path: path.to_path_buf(),
        detail: format!(
            "it is named .{ext}, but it is neither a workbook nor text: it opens with bytes {}, where a .{ext} opens as {opens}; expected a workbook saved by Excel or LibreOffice, or a text log (rename it to what it holds, or export the sheet again)",
            if head.is_empty() { "none".to_string() } else { head.join(" ") }
        ),
    })
}

/// Seconds since the Unix epoch for an Excel serial date (1900 system).
fn excel_serial_to_unix(v: f64, is_1904: bool) -> f64 {
    let epoch = if is_1904 { 24107.0 } else { 25569.0 };
    (v - epoch) * 86400.0
}

/// A workbook cell as drumval types it.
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
        Data::String(s) => string_cell(s),
        Data::Error(e) => Cell::Text(format!("#{e:?}").into()),
    }
}

/// A text cell: a number, a date-time or a time of day if it reads as one.
fn string_cell(s: &str) -> Cell {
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

/// [`to_cell`] of a cell that borrows its shared string.
fn ref_cell(d: &DataRef<'_>) -> Cell {
    match d {
        DataRef::SharedString(s) => string_cell(s),
        DataRef::String(s) => string_cell(s),
        DataRef::Int(i) => to_cell(&Data::Int(*i)),
        DataRef::Float(f) => to_cell(&Data::Float(*f)),
        DataRef::Bool(b) => to_cell(&Data::Bool(*b)),
        DataRef::DateTime(dt) => to_cell(&Data::DateTime(*dt)),
        DataRef::DateTimeIso(s) => to_cell(&Data::DateTimeIso(s.clone())),
        DataRef::DurationIso(s) => Cell::Text(s.as_str().into()),
        DataRef::Error(e) => to_cell(&Data::Error(e.clone())),
        DataRef::Empty => Cell::Empty,
    }
}

fn open(
    path: &Path,
    bytes: &[u8],
    fmt: Format,
) -> Result<calamine::Sheets<Cursor<Vec<u8>>>, IngestError> {
    let cur = Cursor::new(bytes.to_vec());
    let err = |e: String| {
        IngestError::Workbook {
        path: path.to_path_buf(),
        detail: format!(
            "{e}; expected a whole .{} workbook (a file cut short or damaged reads so: open it and save it again in Excel or LibreOffice, or export the sheet as CSV)",
            format!("{fmt:?}").to_ascii_lowercase()
        ),
    }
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

/// Read the data sheet of a workbook into the raw cell table;
/// `names_a_column` tells a known column name, for a header that changes
/// in the middle of the data.
pub(crate) fn read_workbook(
    path: &Path,
    bytes: &[u8],
    fmt: Format,
    sheet: Option<&str>,
    names_a_column: &dyn Fn(&str) -> bool,
    log: &mut ProcessingLog,
) -> Result<RawTable, IngestError> {
    // calamine has arithmetic that overflows on malformed records (found by
    // fuzzing: an XLS RK record with col_last < col_first); with overflow
    // checks on it panics. A panic in the reader is a malformed file, not a
    // crash of drumval.
    quiet_panics_in_reader();
    READER_ACTIVE.with(|a| a.set(true));
    let res = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        read_workbook_inner(path, bytes, fmt, sheet, names_a_column, log)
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

/// One sheet of a workbook as read: its name, the size and start of its
/// used range, how many numbers it holds and, unless it is too large
/// ([`MAX_SHEET_CELLS`]), every row described and in the column store.
struct Sheet {
    name: String,
    size: (usize, usize),
    start: (u32, u32),
    numbers: usize,
    rows: Option<(RowInfos, DataBlock)>,
}

/// Sheet `name` from its used `range`, its cells typed by `cell`; `number`
/// says which cells count as numbers for choosing the data sheet.
fn sheet_of<T>(
    name: &str,
    range: &Range<T>,
    cell: impl Fn(&T) -> Cell,
    number: impl Fn(&T) -> bool,
) -> Sheet
where
    T: calamine::CellType,
{
    let (h, w) = range.get_size();
    let start = range.start().unwrap_or((0, 0));
    let numbers = range.used_cells().filter(|(_, _, d)| number(d)).count();
    let rows = (h.saturating_mul(w) <= MAX_SHEET_CELLS).then(|| {
        let mut block = DataBlock::sheet(name.to_string(), start.1, w, h);
        let mut info = RowInfos::default();
        let mut cells = Vec::with_capacity(w);
        for (i, row) in range.rows().enumerate() {
            cells.clear();
            cells.extend(row.iter().map(&cell));
            while matches!(cells.last(), Some(Cell::Empty)) {
                cells.pop();
            }
            info.push(RowInfo::of(&cells));
            block.push(start.0 + i as u32, cells.iter().map(Cell::as_ref));
        }
        (info, block)
    });
    Sheet {
        name: name.to_string(),
        size: (h, w),
        start,
        numbers,
        rows,
    }
}

fn read_workbook_inner(
    path: &Path,
    bytes: &[u8],
    fmt: Format,
    sheet: Option<&str>,
    names_a_column: &dyn Fn(&str) -> bool,
    log: &mut ProcessingLog,
) -> Result<RawTable, IngestError> {
    let mut wb = open(path, bytes, fmt)?;
    let names = wb.sheet_names().to_vec();
    let Sheet {
        name,
        size,
        rows,
        start,
        ..
    } = match sheet {
        Some(want) => named_sheet(path, &mut wb, &names, want, log)?,
        None => busiest_sheet(path, read_sheets(&mut wb, &names, log), log)?,
    };
    let Some((info, mut data)) = rows else {
        return Err(too_large(path, &name, size));
    };
    let shaped = shape(
        &info,
        |i| (data.loc(i), data.row_cells(i)),
        None,
        names_a_column,
    );
    drop(info);
    if let Some(note) = shaped.units_note() {
        log.detect("ingest", note);
    }
    if let Some(e) = shaped.header_change(path) {
        return Err(e);
    }
    data.keep_rows(&shaped.keep, shaped.width);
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
    let dialect = dialect_name(fmt, &name, start.1);
    log.detect("ingest", dialect.clone());
    Ok(RawTable {
        format: fmt,
        sheet: Some(name),
        dialect,
        header: shaped.header.as_ref().map(|(_, h)| h.clone()),
        rows: data,
        short_header: shaped.header_short(),
        skipped: shaped.skipped,
    })
}

/// Read sheet `name` (an .xlsx one with its shared strings borrowed, not
/// copied); a sheet that cannot be read is reported and `None`.
fn read_sheet(
    wb: &mut calamine::Sheets<Cursor<Vec<u8>>>,
    name: &str,
    log: &mut ProcessingLog,
) -> Option<Sheet> {
    let number = |d: &Data| matches!(d, Data::Int(_) | Data::Float(_));
    let read = match wb {
        calamine::Sheets::Xlsx(_) => wb.worksheet_range_ref(name).map(|r| {
            let number = |d: &DataRef<'_>| matches!(d, DataRef::Int(_) | DataRef::Float(_));
            sheet_of(name, &r, ref_cell, number)
        }),
        _ => wb
            .worksheet_range(name)
            .map(|r| sheet_of(name, &r, to_cell, number)),
    };
    match read {
        Ok(s) => Some(s),
        Err(e) => {
            log.warn("ingest", format!("sheet '{name}' could not be read: {e}"));
            None
        }
    }
}

/// Every sheet in `names` that can be read; the others are reported.
fn read_sheets(
    wb: &mut calamine::Sheets<Cursor<Vec<u8>>>,
    names: &[String],
    log: &mut ProcessingLog,
) -> Vec<Sheet> {
    names
        .iter()
        .filter_map(|name| read_sheet(wb, name, log))
        .collect()
}

/// The sheet named `want` (exactly, else ignoring case; only it is read),
/// or the error that lists the workbook's sheets `names`.
fn named_sheet(
    path: &Path,
    wb: &mut calamine::Sheets<Cursor<Vec<u8>>>,
    names: &[String],
    want: &str,
    log: &mut ProcessingLog,
) -> Result<Sheet, IngestError> {
    // As every sheet was read before: the first readable one that matches.
    names
        .iter()
        .filter(|n| *n == want || n.eq_ignore_ascii_case(want))
        .find_map(|n| read_sheet(wb, n, log))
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
    sheets: Vec<Sheet>,
    log: &mut ProcessingLog,
) -> Result<Sheet, IngestError> {
    let best = sheets
        .iter()
        .enumerate()
        .max_by_key(|(i, s)| (s.numbers, usize::MAX - i))
        .map(|(i, _)| i);
    match best {
        Some(i) if sheets[i].numbers >= 2 => {
            let desc = sheets
                .iter()
                .map(|s| format!("'{}' ({} numbers)", s.name, s.numbers))
                .collect::<Vec<_>>()
                .join(", ");
            let s = sheets.into_iter().nth(i).unwrap_or_else(|| unreachable!());
            log.detect(
                "ingest",
                format!("took sheet '{}' as the data sheet; sheets: {desc}", s.name),
            );
            Ok(s)
        }
        _ => {
            let desc = sheets
                .iter()
                .map(|s| format!("'{}' ({}x{} cells, no numbers)", s.name, s.size.0, s.size.1))
                .collect::<Vec<_>>()
                .join(", ");
            Err(IngestError::NoNumericSheet {
                path: path.to_path_buf(),
                sheets: if desc.is_empty() { "none".into() } else { desc },
            })
        }
    }
}

/// The refusal of sheet `name` of `(h, w)` cells, over [`MAX_SHEET_CELLS`].
fn too_large(path: &Path, name: &str, (h, w): (usize, usize)) -> IngestError {
    IngestError::TooLarge {
        path: path.to_path_buf(),
        detail: format!(
            "sheet '{name}' spans {h} rows x {w} columns ({} million cells); drumval reads sheets of up to {} million cells (is a stray cell far outside the data?)",
            h.saturating_mul(w) / 1_000_000,
            MAX_SHEET_CELLS / 1_000_000
        ),
    }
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
