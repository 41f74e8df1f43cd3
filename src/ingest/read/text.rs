//! Text logs: PLX-DAQ CSV exports, headerless numeric CSV and terminal
//! captures, read in three passes that hold no row of cells: the bytes
//! are decoded ([`decode`](super::decode)), a sample of the lines that
//! pass the line filter ([`lines`](super::lines)) sniffs the dialect and
//! each column's marks ([`dialect`](super::dialect),
//! [`marks`](super::marks)); every line is then described and the regular
//! data lines parsed ([`fast`]); the shape picks the header
//! and the data rows, which become the table's column store.

use std::path::Path;

use super::decode::{carriage_returns_as_line_ends, decode};
use super::dialect::{guess_foreign_delimiter, sniff, strip_quotes, Delim, Dialect};
use super::fast;
use super::lines::{filter_line, LineStats};
use super::marks::{Marks, Unsure};
use crate::error::IngestError;
use crate::ingest::spec::Format;
use crate::ingest::table::{shape, truncate, Location, RawTable, Shaped};
use crate::processing::ProcessingLog;

/// Lines in the sniffer's sample.
const SAMPLE_LINES: usize = 400;

/// Pass 1: the first [`SAMPLE_LINES`] lines that may hold data, with their
/// line numbers, for the sniffer (and the error messages).
fn sample_lines(text: &str) -> Vec<(usize, &str)> {
    let mut st = LineStats::default();
    let mut sample = Vec::new();
    for (i, raw) in text.split('\n').enumerate() {
        if let Some(l) = filter_line(raw, i + 1, &mut st) {
            sample.push((i + 1, l));
            if sample.len() == SAMPLE_LINES {
                break;
            }
        }
    }
    sample
}

/// `text` without a last line the logger stopped inside its number, and
/// the reason it was skipped. Such a line has no line end (where the lines
/// before it have one), as many fields as the line before, and a last
/// field shorter than that line's: kept, a value cut short (`-10` of
/// `-1060`) would be read as a sample. A last line with fewer fields is
/// left to the shape, which skips it as truncated.
fn without_cut_last_line(text: &str) -> (&str, Option<String>) {
    let body = text.trim_end_matches([' ', '\t']);
    if body.ends_with('\n') {
        return (text, None);
    }
    let Some(start) = body.rfind('\n').map(|i| i + 1) else {
        return (text, None);
    };
    let last = &body[start..];
    let before = body[..start - 1].trim_end_matches('\r');
    let before = &before[before.rfind('\n').map_or(0, |i| i + 1)..];
    let fields = |l: &str| -> Vec<String> {
        l.trim()
            .split([',', ';', '\t', ' '])
            .map(|f| f.trim_matches('"').to_string())
            .collect()
    };
    let (a, b) = (fields(before), fields(last));
    let (Some(was), Some(cut)) = (a.last(), b.last()) else {
        return (text, None);
    };
    if a.len() != b.len() || cut.chars().count() >= was.chars().count() {
        return (text, None);
    }
    let reason = format!(
        "last line cut inside its number (no line end; its last field '{}' is shorter than the line before's '{}')",
        truncate(cut, 20),
        truncate(was, 20)
    );
    (&text[..start], Some(reason))
}

/// Record the PLX-DAQ command lines, comments and `DATA,` words skipped.
fn log_filtered_lines(stats: &LineStats<'_>, log: &mut ProcessingLog) {
    if stats.plx_commands > 0 {
        log.repair(
            "ingest",
            format!(
                "skipped {} PLX-DAQ command line(s) (CLEARDATA, RESETTIMER, ROW,SET, ...)",
                stats.plx_commands
            ),
        );
    }
    if stats.comments > 0 {
        log.repair(
            "ingest",
            format!("skipped {} '#' comment line(s)", stats.comments),
        );
    }
    if stats.data_prefix > 0 {
        log.repair(
            "ingest",
            format!(
                "stripped the PLX-DAQ 'DATA,' word from {} row(s)",
                stats.data_prefix
            ),
        );
    }
}

/// [`shape`] over the lines `scan` described: the header (or the `LABEL`
/// line `label`) and the data rows. Only the text-only lines (header
/// candidates) are parsed again, and only if shape asks for their cells.
fn shape_lines(
    scan: &fast::Scan<'_>,
    dialect: Dialect,
    label: Option<(Location, &str)>,
    names_a_column: &dyn Fn(&str) -> bool,
) -> Shaped {
    let label_cells = label.map(|(loc, l)| {
        let cells: Vec<String> = dialect
            .delim
            .split(l)
            .iter()
            .map(|s| strip_quotes(s).to_string())
            .collect();
        (loc, cells)
    });
    shape(
        &scan.info,
        |i| scan.careful_row(i),
        label_cells,
        names_a_column,
    )
}

/// The error for a text with no data rows: header only, fields split by a
/// character drumval does not read, or no numbers at all.
fn no_data_error(
    path: &Path,
    header: Option<(Location, Vec<String>)>,
    lines: usize,
    sample: &[(usize, &str)],
    only: &[&str],
) -> IngestError {
    let foreign = guess_foreign_delimiter(only);
    // A header and nothing else is "header only"; with more lines that
    // hold no numbers either, the message shows one of them instead.
    if let Some((loc, h)) = header {
        if lines == 1 {
            return IngestError::HeaderOnly {
                path: path.to_path_buf(),
                loc,
                header: h.join(","),
            };
        }
    }
    let (n, l) = sample.get(1).or(sample.first()).copied().unwrap_or((0, ""));
    let detail = match foreign {
        Some(c) => format!(
            "no line splits into numbers with ',', ';', tab or spaces (line {n}: '{}'); the fields seem to be separated by '{c}', which drumval does not read: expected ',', ';', tab or spaces",
            truncate(l, 60)
        ),
        None => format!(
            "no line holds numbers (line {n}: '{}'); expected rows of numbers separated by ',', ';', tab or spaces",
            truncate(l, 60)
        ),
    };
    IngestError::NoNumericData {
        path: path.to_path_buf(),
        detail,
    }
}

/// The marks of each column, from the sniffer's `sample` split at `delim`.
fn sample_marks(
    sample: &[(usize, &str)],
    delim: Delim,
    decimal_comma: bool,
) -> (Marks, Vec<Unsure>) {
    let lines: Vec<(usize, Vec<&str>)> = sample
        .iter()
        .map(|&(n, l)| (n, delim.split(l).into_iter().map(strip_quotes).collect()))
        .collect();
    super::marks::of_sample(&lines, decimal_comma, delim == Delim::Char(';'))
}

/// Record the columns read with digit groups, and warn of those whose
/// marks their cells left unsure.
fn log_marks(
    path: &Path,
    marks: Marks,
    unsure: &[Unsure],
    header: Option<&[String]>,
    log: &mut ProcessingLog,
) {
    let name = |j: usize| match header.and_then(|h| h.get(j)) {
        Some(h) if !h.is_empty() => format!("column {} ('{h}')", j + 1),
        _ => format!("column {}", j + 1),
    };
    let grouped: Vec<String> = marks.grouped_columns().map(name).collect();
    if !grouped.is_empty() {
        log.detect(
            "ingest",
            format!(
                "thousands grouped in {}: read without their group marks",
                grouped.join(", ")
            ),
        );
    }
    for u in unsure {
        let reading = if u.as_groups {
            "as a whole number with its thousands grouped, as the file's other decimals suggest"
        } else {
            "as a decimal"
        };
        log.warn(
            "ingest",
            format!(
                "{} of {}: '{}' (line {}) and its like have three digits after one mark, and no other cell of the column shows its decimal mark: read {reading}; check the column's values",
                name(u.column),
                path.display(),
                u.cell,
                u.line
            ),
        );
    }
}

/// The dialect for the provenance: delimiter, decimal mark, the decoding
/// `notes`, and whether PLX-DAQ words were met.
fn dialect_name(dialect: Dialect, notes: &[String], stats: &LineStats<'_>) -> String {
    let mut name = format!("delimiter {}", dialect.delim.name());
    if dialect.decimal_comma {
        name.push_str(", decimal comma");
    }
    for n in notes {
        name.push_str(", ");
        name.push_str(n);
    }
    if stats.data_prefix > 0 || stats.plx_commands > 0 {
        name.push_str(", PLX-DAQ words");
    }
    name
}

/// Read a text log into a [`RawTable`].
///
/// Three passes over the text, none of which keeps a row of cells: the
/// first takes a sample to sniff the dialect; the second ([`fast::scan`],
/// in parallel chunks) describes every line for [`shape`] and parses the
/// regular data lines straight into the column store; the third
/// ([`fast::Scan::into_block`]) moves the kept rows together and parses
/// the irregular ones among them the careful way. So a million-row log
/// costs its bytes plus its numbers. `names_a_column` tells a known
/// column name, for a header that changes in the middle of the data.
pub fn read_text(
    path: &Path,
    bytes: &[u8],
    names_a_column: &dyn Fn(&str) -> bool,
    log: &mut ProcessingLog,
) -> Result<RawTable, IngestError> {
    let mut notes = Vec::new();
    let text = carriage_returns_as_line_ends(decode(bytes, &mut notes, log), &mut notes, log);
    if text.trim().is_empty() {
        return Err(IngestError::Empty {
            path: path.to_path_buf(),
        });
    }
    let (text, cut) = without_cut_last_line(&text);
    let sample = sample_lines(text);
    let only: Vec<&str> = sample.iter().map(|(_, l)| *l).collect();
    let (delim, decimal_comma) = sniff(&only);
    let (marks, unsure) = sample_marks(&sample, delim, decimal_comma);
    let dialect = Dialect {
        delim,
        decimal_comma,
        marks,
    };
    let mut scan = fast::scan(text, dialect, &only);
    if scan.crlf {
        notes.push("CRLF".into());
    }
    log_filtered_lines(&scan.stats, log);
    let label = scan.stats.label.take();
    let mut shaped = shape_lines(&scan, dialect, label, names_a_column);
    if let Some(e) = shaped.header_change(path) {
        return Err(e);
    }
    if let Some(reason) = cut {
        *shaped.skipped.entry(reason).or_default() += 1;
    }
    if shaped.keep.is_empty() {
        return Err(no_data_error(
            path,
            shaped.header,
            scan.stats.lines,
            &sample,
            &only,
        ));
    }
    let header = shaped.header.as_ref().map(|(_, h)| h.clone());
    if let Some(note) = shaped.units_note() {
        log.detect("ingest", note);
    }
    log_marks(path, dialect.marks, &unsure, header.as_deref(), log);
    let dialect = dialect_name(dialect, &notes, &scan.stats);
    let rows = scan.into_block(std::mem::take(&mut shaped.keep), shaped.width);
    log.detect("ingest", format!("text log: {dialect}"));
    Ok(RawTable {
        format: Format::Csv,
        sheet: None,
        dialect,
        header,
        rows,
        short_header: shaped.header_short(),
        skipped: shaped.skipped,
    })
}
