//! A workbook manifest (`.xlsx`, `.xlsm`, `.xls`, `.ods`), read through
//! calamine as ingest reads logs: its first sheet, the first non-empty row
//! the header, rows numbered as the sheet numbers them.

use std::path::Path;

use super::table::{Table, Value};

/// A workbook manifest: its first sheet, the first non-empty row the
/// header, rows numbered as the sheet numbers them.
pub(super) fn read(path: &Path, bytes: Vec<u8>) -> Result<Table, String> {
    use calamine::{Data, Reader};
    // A panic inside the workbook reader (calamine is built with overflow
    // checks) is a malformed file, as ingest treats it.
    let read = std::panic::catch_unwind(move || {
        let mut wb = calamine::open_workbook_auto_from_rs(std::io::Cursor::new(bytes))
            .map_err(|e| format!("not a readable workbook: {e}"))?;
        let range = wb
            .worksheet_range_at(0)
            .ok_or("the workbook has no sheet")?
            .map_err(|e| format!("not a readable workbook: {e}"))?;
        let (h, w) = range.get_size();
        if h.saturating_mul(w) > crate::ingest::excel::MAX_SHEET_CELLS {
            return Err(format!("the sheet spans {h} x {w} cells; too large"));
        }
        let r0 = range.start().map_or(0, |(r, _)| r as usize);
        let to_value = |d: &Data| match d {
            Data::Empty => Value::Blank,
            Data::Int(i) => Value::Number(*i as f64),
            Data::Float(f) => Value::Number(*f),
            Data::String(s) => Value::text(s),
            other => Value::text(&other.to_string()),
        };
        let mut rows = range
            .rows()
            .enumerate()
            .map(|(i, r)| (r0 + i + 1, r.iter().map(to_value).collect::<Vec<_>>()))
            .filter(|(_, r)| r.iter().any(|v| *v != Value::Blank));
        let Some((_, header)) = rows.next() else {
            return Ok(Table::default());
        };
        let columns = header.iter().map(Value::normal).collect();
        Ok(Table {
            columns,
            rows: rows.collect(),
        })
    });
    read.unwrap_or_else(|_| {
        Err(format!(
            "{}: the workbook reader failed on malformed content",
            path.display()
        ))
    })
}
