//! A CSV manifest: comma-separated UTF-8 text (RFC 4180), every cell read
//! as text. A field may be quoted (`"a, b"`, a quote doubled inside:
//! `""`), and a quoted field may span lines. A line starting with `#` is a
//! comment, and an empty line is skipped; neither counts as a row, so the
//! header is row 1 and the records after it rows 2, 3, … A leading
//! byte-order mark and `\r\n` line ends are accepted. A record with more
//! fields than the header is an error of the whole table; one with fewer
//! leaves the rest blank.

use super::table::{Table, Value};

/// One record: its fields, and whether it was an empty line (no field, no
/// separator, no quote).
struct Record {
    fields: Vec<String>,
    empty: bool,
}

/// The text's records, comment lines left out.
fn records(text: &str) -> Result<Vec<Record>, String> {
    let mut out = Vec::new();
    let mut chars = text.chars().peekable();
    while chars.peek().is_some() {
        if chars.peek() == Some(&'#') {
            for c in chars.by_ref() {
                if c == '\n' {
                    break;
                }
            }
            continue;
        }
        let (mut fields, mut field) = (Vec::new(), String::new());
        let (mut quoted, mut touched) = (false, false);
        loop {
            let Some(c) = chars.next() else {
                if quoted {
                    return Err(format!(
                        "a quoted field is not closed (record {} of the text)",
                        out.len() + 1
                    ));
                }
                break;
            };
            match (quoted, c) {
                (true, '"') if chars.peek() == Some(&'"') => {
                    chars.next();
                    field.push('"');
                }
                (true, '"') => quoted = false,
                (true, c) => field.push(c),
                (false, '"') => (quoted, touched) = (true, true),
                (false, ',') => {
                    fields.push(std::mem::take(&mut field));
                    touched = true;
                }
                (false, '\n') => break,
                (false, '\r') if chars.peek() == Some(&'\n') => {}
                (false, c) => field.push(c),
            }
        }
        let empty = !touched && fields.is_empty() && field.is_empty();
        fields.push(field);
        out.push(Record { fields, empty });
    }
    Ok(out)
}

/// A CSV manifest's cells, from the file's bytes.
pub(super) fn read(bytes: &[u8]) -> Result<Table, String> {
    let bytes = bytes.strip_prefix(b"\xef\xbb\xbf").unwrap_or(bytes);
    let text = std::str::from_utf8(bytes)
        .map_err(|e| format!("not a readable CSV table: not UTF-8 text ({e})"))?;
    let mut records = records(text)
        .map_err(|e| format!("not a readable CSV table: {e}"))?
        .into_iter()
        .filter(|r| !r.empty);
    let Some(header) = records.next() else {
        return Ok(Table::default());
    };
    let columns: Vec<String> = header.fields.iter().map(|c| c.trim().to_string()).collect();
    let mut rows = Vec::new();
    for (i, r) in records.enumerate() {
        let n = i + 2;
        if r.fields.len() > columns.len() {
            return Err(format!(
                "not a readable CSV table: row {n} has {} fields; the header (row 1) has {}",
                r.fields.len(),
                columns.len()
            ));
        }
        rows.push((n, r.fields.iter().map(|f| Value::text(f)).collect()));
    }
    Ok(Table { columns, rows })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn text(s: &str) -> Value {
        Value::Text(s.into())
    }

    #[test]
    fn quoted_fields_comments_blank_lines_and_crlf_are_read_as_a_spreadsheet_would() {
        let t = read(
            b"\xef\xbb\xbf# a comment\r\n file , machine ,rpm\r\n\
              a.csv,\"M, 1\",900\r\n\
              \r\n\
              # another, with \"quotes\"\n\
              \"b \"\"2\"\".csv\",,\n\
              \"c\nd.csv\"\n",
        )
        .unwrap();
        assert_eq!(t.columns, ["file", "machine", "rpm"]);
        assert_eq!(t.rows.len(), 3);
        assert_eq!(
            t.rows[0],
            (2, vec![text("a.csv"), text("M, 1"), text("900")])
        );
        assert_eq!(
            t.rows[1],
            (3, vec![text("b \"2\".csv"), Value::Blank, Value::Blank])
        );
        assert_eq!(t.rows[2], (4, vec![text("c\nd.csv")]));
    }

    #[test]
    fn a_repeated_header_name_is_kept_for_the_header_check() {
        let t = read(b"file,rpm,rpm\nrun1.csv,900,1053\n").unwrap();
        assert_eq!(t.columns, ["file", "rpm", "rpm"]);
    }

    #[test]
    fn unreadable_text_is_an_error_of_the_table() {
        let e = read(b"file,rpm\na.csv,900,1\n").unwrap_err();
        assert_eq!(
            e,
            "not a readable CSV table: row 2 has 3 fields; the header (row 1) has 2"
        );
        let e = read(b"file\n\"a.csv\n").unwrap_err();
        assert!(e.contains("a quoted field is not closed"), "{e}");
        let e = read(b"file\n\xff.csv\n").unwrap_err();
        assert!(
            e.starts_with("not a readable CSV table: not UTF-8 text"),
            "{e}"
        );
        assert!(read(b"").unwrap().columns.is_empty());
        assert!(read(b"# only a comment\n").unwrap().rows.is_empty());
    }
}
