//! `summary.csv`: the header (the names of [`SUMMARY`], in order), then one
//! line a run, each cell as its column's kind writes it: empty where
//! absent, numbers in Rust's shortest round-trip form (`Display`), whole
//! numbers and flags as written, text quoted (RFC 4180) where it holds a
//! comma, a quote or a line break, line breaks turned into spaces.

use super::columns::{Cell, SUMMARY};
use super::row::RunRow;

/// A text field as CSV: quoted, its quotes doubled, where it must be.
fn field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\"").replace(['\n', '\r'], " "))
    } else {
        s.to_string()
    }
}

/// One cell as CSV. A whole number or a flag is never absent: an absent
/// one is written as its default (0, false), as the Parquet schema holds
/// them.
fn cell(c: Cell) -> String {
    match c {
        Cell::Text(s) => s.as_deref().map(field).unwrap_or_default(),
        Cell::Number(v) => v.map(|x| format!("{x}")).unwrap_or_default(),
        Cell::Index(v) => v.unwrap_or_default().to_string(),
        Cell::Flag(v) => v.unwrap_or(false).to_string(),
    }
}

/// The rows as `summary.csv`'s text, a line break after every line.
pub fn text(rows: &[RunRow]) -> String {
    let mut out = SUMMARY.iter().map(|c| c.name).collect::<Vec<_>>().join(",");
    out.push('\n');
    for r in rows {
        let cells: Vec<String> = SUMMARY.iter().map(|c| cell((c.get)(r))).collect();
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_are_written_as_their_kind_and_text_is_quoted_where_it_must_be() {
        assert_eq!(
            cell(Cell::Text(Some("a,b \"c\"\nd".into()))),
            "\"a,b \"\"c\"\" d\""
        );
        assert_eq!(cell(Cell::Text(Some("plain".into()))), "plain");
        assert_eq!(cell(Cell::Text(None)), "");
        assert_eq!(cell(Cell::Number(Some(0.1 + 0.2))), "0.30000000000000004");
        assert_eq!(cell(Cell::Number(Some(f64::NAN))), "NaN");
        assert_eq!(cell(Cell::Number(None)), "");
        assert_eq!(cell(Cell::Index(Some(12))), "12");
        assert_eq!(cell(Cell::Flag(Some(true))), "true");
        assert_eq!(cell(Cell::Flag(None)), "false");
    }

    #[test]
    fn the_header_is_the_summary_columns_and_each_run_one_line() {
        let t = text(&[RunRow::empty(), RunRow::empty()]);
        let lines: Vec<&str> = t.lines().collect();
        assert_eq!(lines.len(), 3);
        assert_eq!(lines[0].split(',').count(), SUMMARY.len());
        assert!(
            lines[0].starts_with("run,status,error,direction,"),
            "{}",
            lines[0]
        );
        assert_eq!(lines[1].split(',').count(), SUMMARY.len());
        assert!(t.ends_with('\n'));
    }
}
