//! Text logs: PLX-DAQ CSV exports, headerless numeric CSV and terminal
//! captures. Bytes are decoded (UTF-8 with or without BOM, UTF-16 "Unicode
//! text" from Excel, or lossy), PLX-DAQ command words are stripped, the
//! delimiter and decimal mark are sniffed, and each field becomes a typed
//! [`Cell`].

use std::path::Path;

use super::fast;
use super::marks::{Marks, Unsure};
use super::table::{shape, truncate, Cell, Location, RawTable, Shaped};
use super::{Format, IngestError};
use crate::processing::ProcessingLog;

/// Decode bytes to text, noting what was done.
fn decode<'a>(
    bytes: &'a [u8],
    notes: &mut Vec<String>,
    log: &mut ProcessingLog,
) -> std::borrow::Cow<'a, str> {
    if bytes.starts_with(&[0xFF, 0xFE]) || bytes.starts_with(&[0xFE, 0xFF]) {
        let le = bytes[0] == 0xFF;
        let units: Vec<u16> = bytes[2..]
            .chunks_exact(2)
            .map(|c| {
                if le {
                    u16::from_le_bytes([c[0], c[1]])
                } else {
                    u16::from_be_bytes([c[0], c[1]])
                }
            })
            .collect();
        let s = String::from_utf16_lossy(&units);
        let enc = if le { "UTF-16LE" } else { "UTF-16BE" };
        notes.push(enc.into());
        log.repair(
            "ingest",
            format!("decoded {enc} text (an Excel \"Unicode text\" export)"),
        );
        return std::borrow::Cow::Owned(s);
    }
    let body = if bytes.starts_with(&[0xEF, 0xBB, 0xBF]) {
        notes.push("UTF-8 with BOM".into());
        &bytes[3..]
    } else {
        bytes
    };
    match utf8(body) {
        Ok(s) => std::borrow::Cow::Borrowed(s),
        Err(e) => {
            log.warn(
                "ingest",
                format!(
                    "the file is not valid UTF-8 (first bad byte at offset {}); undecodable bytes were replaced",
                    e.valid_up_to()
                ),
            );
            notes.push("lossy UTF-8".into());
            String::from_utf8_lossy(body)
        }
    }
}

/// A text whose lines end in a carriage return alone (Excel for Mac's
/// "CSV (Macintosh)", classic Mac OS) with its line ends as `\n`: the same
/// length, so every line keeps its number.
fn carriage_returns_as_line_ends<'a>(
    text: std::borrow::Cow<'a, str>,
    notes: &mut Vec<String>,
    log: &mut ProcessingLog,
) -> std::borrow::Cow<'a, str> {
    let b = text.as_bytes();
    if memchr::memchr(b'\n', b).is_some() || memchr::memchr(b'\r', b).is_none() {
        return text;
    }
    notes.push("CR line ends".into());
    log.repair(
        "ingest",
        "the lines end in a carriage return alone (a classic Mac text export): read as line ends",
    );
    std::borrow::Cow::Owned(text.replace('\r', "\n"))
}

/// The smallest text whose UTF-8 check is split across the pool.
const PAR_UTF8_BYTES: usize = 4 << 20;

/// `std::str::from_utf8(bytes)`, checked on the pool's threads in pieces
/// for a large text; a mapped file's pages are then also first read, and
/// mapped in, on every thread. Each piece starts at a character's first
/// byte; a text is valid UTF-8 exactly where every piece is (a
/// concatenation of whole characters). Where any piece is not, the whole
/// is checked again in one piece, for the error std gives.
fn utf8(bytes: &[u8]) -> Result<&str, std::str::Utf8Error> {
    use rayon::prelude::*;
    let pieces = rayon::current_num_threads().min(bytes.len() / PAR_UTF8_BYTES);
    if pieces < 2 {
        return std::str::from_utf8(bytes);
    }
    let starts: Vec<usize> = (0..=pieces)
        .map(|p| {
            let mut at = bytes.len() * p / pieces;
            // Past continuation bytes (10xxxxxx) to a character's start.
            while bytes.get(at).is_some_and(|&b| b & 0xC0 == 0x80) {
                at += 1;
            }
            at
        })
        .collect();
    let valid = starts
        .par_windows(2)
        .all(|w| std::str::from_utf8(&bytes[w[0]..w[1]]).is_ok());
    if !valid {
        return std::str::from_utf8(bytes);
    }
    // SAFETY: every piece is valid UTF-8 (checked above) and the pieces
    // cover `bytes` in order, so their concatenation, `bytes`, is too.
    Ok(unsafe { std::str::from_utf8_unchecked(bytes) })
}

/// PLX-DAQ words that are commands, not data (the sketch's `Serial.println`
/// lines that the logger would normally consume).
const PLX_COMMANDS: &[&str] = &[
    "CLEARDATA",
    "CLEARSHEET",
    "CLEARRANGE",
    "RESETTIMER",
    "ROW",
    "CELL",
    "MSG",
    "BEEP",
    "SAVEWORKBOOK",
    "SAVEWORKBOOKAS",
    "FORCEEXCELQUIT",
    "DONE",
    "PAUSELOGGING",
    "RESUMELOGGING",
    "STOPLOGGING",
    "CUSTOMBOX1",
    "CUSTOMBOX2",
    "CUSTOMBOX3",
    "GET",
    "CLEARDATA,",
];

/// How fields are separated.
#[derive(Clone, Copy, PartialEq, Debug)]
pub(super) enum Delim {
    Char(char),
    Whitespace,
}

impl Delim {
    /// The fields of `line`. A field that opens with a double quote (after
    /// any spaces) runs to its closing quote, the delimiter inside it
    /// included, with `""` inside it standing for a quote (RFC 4180); the
    /// fields keep their quotes, which [`strip_quotes`] takes off.
    pub(super) fn split<'a>(&self, line: &'a str) -> Vec<&'a str> {
        match self {
            Delim::Char(c) if line.contains('"') => split_quoted(line, *c),
            Delim::Char(c) => line.split(*c).collect(),
            Delim::Whitespace => line.split_whitespace().collect(),
        }
    }
    fn name(&self) -> String {
        match self {
            Delim::Char('\t') => "tab".into(),
            Delim::Char(c) => format!("'{c}'"),
            Delim::Whitespace => "spaces".into(),
        }
    }
}

/// `line` split at `delim` outside quoted fields (see [`Delim::split`]).
fn split_quoted(line: &str, delim: char) -> Vec<&str> {
    let mut fields = Vec::new();
    let (mut start, mut quoted, mut closed_at) = (0, false, None);
    for (i, ch) in line.char_indices() {
        if quoted {
            if ch == '"' {
                quoted = false;
                closed_at = Some(i + 1);
            }
        } else if ch == delim {
            fields.push(&line[start..i]);
            start = i + ch.len_utf8();
        } else if ch == '"' && (closed_at == Some(i) || line[start..i].trim().is_empty()) {
            // An opening quote, or the second of a `""` inside quotes.
            quoted = true;
        }
    }
    fields.push(&line[start..]);
    fields
}

fn strip_quotes(s: &str) -> &str {
    let s = s.trim();
    if s.len() >= 2 && s.starts_with('"') && s.ends_with('"') {
        &s[1..s.len() - 1]
    } else {
        s
    }
}

/// Parse a number; with `decimal_comma`, `1,5` is 1.5.
pub fn parse_number(s: &str, decimal_comma: bool) -> Option<f64> {
    let s = s.trim();
    if s.is_empty() {
        return None;
    }
    let first = s.as_bytes()[0];
    if !(first.is_ascii_digit() || matches!(first, b'-' | b'+' | b'.' | b'n' | b'N' | b'i' | b'I'))
    {
        return None;
    }
    if decimal_comma && s.contains(',') {
        return s.replace(',', ".").parse().ok();
    }
    match s.parse::<f64>() {
        Ok(v) => Some(v),
        Err(_) => {
            let l = s.to_ascii_lowercase();
            match l.as_str() {
                "nan" | "-nan" | "+nan" => Some(f64::NAN),
                "inf" | "+inf" | "infinity" | "+infinity" => Some(f64::INFINITY),
                "-inf" | "-infinity" => Some(f64::NEG_INFINITY),
                _ => None,
            }
        }
    }
}

/// Days from 1970-01-01 to a civil date (proleptic Gregorian).
fn days_from_civil(y: i64, m: i64, d: i64) -> i64 {
    let y = if m <= 2 { y - 1 } else { y };
    let era = if y >= 0 { y } else { y - 399 } / 400;
    let yoe = y - era * 400;
    let mp = (m + 9) % 12;
    let doy = (153 * mp + 2) / 5 + d - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146097 + doe - 719468
}

/// `hh:mm:ss[.fff]` to seconds since midnight.
pub fn parse_time_of_day(s: &str) -> Option<f64> {
    let s = s.trim();
    let mut parts = s.split(':');
    let h: u32 = parts.next()?.trim().parse().ok()?;
    let m: u32 = parts.next()?.parse().ok()?;
    let sec_str = parts.next().unwrap_or("0");
    if parts.next().is_some() || h > 47 || m > 59 {
        return None;
    }
    // Optional AM/PM suffix.
    let (sec_str, pm, am) = match sec_str.split_once(' ') {
        Some((a, b)) => {
            let b = b.trim().to_ascii_uppercase();
            (a, b == "PM", b == "AM")
        }
        None => (sec_str, false, false),
    };
    let sec: f64 = sec_str.replace(',', ".").parse().ok()?;
    if !(0.0..61.0).contains(&sec) {
        return None;
    }
    let mut h = h;
    if pm && h < 12 {
        h += 12;
    }
    if am && h == 12 {
        h = 0;
    }
    Some(h as f64 * 3600.0 + m as f64 * 60.0 + sec)
}

/// ISO-8601 `YYYY-MM-DD[T ]hh:mm:ss[.f][Z|±hh:mm]` to Unix seconds.
pub fn parse_iso(s: &str) -> Option<f64> {
    let s = s.trim();
    let b = s.as_bytes();
    if b.len() < 19 || b[4] != b'-' || b[7] != b'-' || !(b[10] == b'T' || b[10] == b' ') {
        return None;
    }
    let y: i64 = s.get(0..4)?.parse().ok()?;
    let mo: i64 = s.get(5..7)?.parse().ok()?;
    let d: i64 = s.get(8..10)?.parse().ok()?;
    if !(1..=12).contains(&mo) || !(1..=31).contains(&d) {
        return None;
    }
    let rest = s.get(11..)?;
    let (clock, offset) = if let Some(r) = rest.strip_suffix('Z') {
        (r, 0.0)
    } else if let Some(pos) = rest.rfind(['+', '-']) {
        let (c, o) = rest.split_at(pos);
        let sign = if o.starts_with('-') { -1.0 } else { 1.0 };
        let o = &o[1..];
        let (oh, om) = o
            .split_once(':')
            .unwrap_or((o.get(0..2)?, o.get(2..).unwrap_or("0")));
        let oh: f64 = oh.parse().ok()?;
        let om: f64 = if om.is_empty() { 0.0 } else { om.parse().ok()? };
        (c, sign * (oh * 3600.0 + om * 60.0))
    } else {
        (rest, 0.0)
    };
    let tod = parse_time_of_day(clock)?;
    Some(days_from_civil(y, mo, d) as f64 * 86400.0 + tod - offset)
}

/// Type field `j` of a line of `dialect`.
fn to_cell(field: &str, j: usize, dialect: Dialect) -> Cell {
    let f = strip_quotes(field);
    if f.is_empty() {
        return Cell::Empty;
    }
    if let Some(v) = dialect.marks.parse(j, f, dialect.decimal_comma) {
        return Cell::Num(v);
    }
    if f.contains(':') {
        if let Some(t) = parse_iso(f) {
            return Cell::DateTime(t);
        }
        if let Some(t) = parse_time_of_day(f) {
            return Cell::TimeOfDay(t);
        }
    }
    Cell::Text(f.into())
}

fn is_number_field(f: &str, decimal_comma: bool) -> bool {
    let f = strip_quotes(f);
    !f.is_empty() && parse_number(f, decimal_comma).is_some_and(|v| v.is_finite())
}

/// Pick the delimiter whose split gives the most consistent, most numeric
/// rows over a sample of lines; and whether the decimal mark is a comma.
fn sniff(lines: &[&str]) -> (Delim, bool) {
    let sample: Vec<&str> = lines
        .iter()
        .copied()
        .filter(|l| !l.trim().is_empty())
        .take(400)
        .collect();
    let mut best = (Delim::Char(','), false, -1.0f64);
    for delim in [
        Delim::Char(','),
        Delim::Char(';'),
        Delim::Char('\t'),
        Delim::Whitespace,
    ] {
        for decimal_comma in [false, true] {
            if decimal_comma && delim == Delim::Char(',') {
                continue;
            }
            let mut widths = std::collections::HashMap::new();
            let mut numeric = 0usize;
            let mut fields = 0usize;
            for l in &sample {
                let parts = delim.split(l);
                let w = parts
                    .iter()
                    .rposition(|p| !p.trim().is_empty())
                    .map_or(0, |i| i + 1);
                *widths.entry(w).or_insert(0usize) += 1;
                numeric += parts
                    .iter()
                    .filter(|p| is_number_field(p, decimal_comma))
                    .count();
                fields += w;
            }
            let (&mode_w, &mode_n) = widths
                .iter()
                .max_by_key(|(w, n)| (**n, **w))
                .unwrap_or((&0, &0));
            if mode_w < 2 || fields == 0 {
                continue;
            }
            let consistency = mode_n as f64 / sample.len().max(1) as f64;
            let numeric_frac = numeric as f64 / fields as f64;
            // Prefer more numeric fields, then more columns.
            let score = consistency * numeric_frac * (1.0 + 1e-3 * mode_w as f64)
                - if decimal_comma { 1e-6 } else { 0.0 };
            if score > best.2 {
                best = (delim, decimal_comma, score);
            }
        }
    }
    (best.0, best.1)
}

/// The character that most likely separates fields in a file drumval could
/// not split, for the error message.
fn guess_foreign_delimiter(lines: &[&str]) -> Option<char> {
    let candidates = ['|', ':', '/', '#', '!', '^', '~', '*', '&', '_'];
    candidates
        .iter()
        .copied()
        .filter(|c| lines.iter().take(50).all(|l| l.contains(*c)))
        .max_by_key(|c| lines.first().map_or(0, |l| l.matches(*c).count()))
}

/// What the line filter met besides data lines.
#[derive(Default)]
pub(super) struct LineStats<'a> {
    /// The last PLX-DAQ `LABEL` line: where it is and what follows the word.
    pub(super) label: Option<(Location, &'a str)>,
    /// PLX-DAQ command lines dropped.
    pub(super) plx_commands: usize,
    /// `DATA,` words stripped.
    pub(super) data_prefix: usize,
    /// `#` lines dropped.
    pub(super) comments: usize,
    /// Lines passed on.
    pub(super) lines: usize,
}

impl<'a> LineStats<'a> {
    /// Add the counts of the lines after these (`later`); its `LABEL` line,
    /// if any, is the later one.
    pub(super) fn add(&mut self, later: LineStats<'a>) {
        if later.label.is_some() {
            self.label = later.label;
        }
        self.plx_commands += later.plx_commands;
        self.data_prefix += later.data_prefix;
        self.comments += later.comments;
        self.lines += later.lines;
    }
}

/// Is `head` (the first field of a line) the PLX-DAQ word `word`?
fn is_word(head: &str, word: &str) -> bool {
    head.trim().eq_ignore_ascii_case(word)
}

/// The line filter, for line `n` (1-based) as split at `\n`: the line to
/// parse if it may hold data, else `None`. Blank and `#` lines are
/// dropped, PLX-DAQ command words dropped, the `DATA,` word stripped and
/// the `LABEL` line taken aside; `st` counts them. Both paths of the
/// reader run every line through it, one line at a time, so that no list
/// of all lines is ever held.
#[inline]
pub(super) fn filter_line<'a>(raw: &'a str, n: usize, st: &mut LineStats<'a>) -> Option<&'a str> {
    let line = raw.trim_end_matches('\r').trim_start_matches('\u{feff}');
    // A line that opens with a digit, a sign or a point is neither blank,
    // nor a comment, nor a PLX-DAQ word (all of which open otherwise).
    if line
        .as_bytes()
        .first()
        .is_some_and(|&b| b.is_ascii_digit() || matches!(b, b'-' | b'+' | b'.'))
    {
        st.lines += 1;
        return Some(line);
    }
    filter_other_line(line, n, st)
}

/// [`filter_line`] for a line (its `\r` and BOM trimmed) that does not
/// open like a number: a header, a comment, a PLX-DAQ word (a `DATA,`
/// line among them) or a line that opens with a quote or a space. Kept
/// out of line, so that the test for a number inlines where it is called.
#[inline(never)]
fn filter_other_line<'a>(line: &'a str, n: usize, st: &mut LineStats<'a>) -> Option<&'a str> {
    let t = line.trim();
    if t.is_empty() {
        return None;
    }
    if t.starts_with('#') {
        st.comments += 1;
        return None;
    }
    let head = t.split([',', ';', '\t']).next().unwrap_or("");
    // Every PLX-DAQ word opens with an ASCII letter.
    if head.len() <= 16 && t.as_bytes()[0].is_ascii_alphabetic() {
        if is_word(head, "LABEL") {
            let rest = t.split_once([',', ';', '\t']).map_or("", |(_, r)| r);
            st.label = Some((Location::Line(n), rest));
            return None;
        }
        if is_word(head, "DATA") {
            st.data_prefix += 1;
            st.lines += 1;
            return Some(t.split_once([',', ';', '\t']).map_or("", |(_, r)| r));
        }
        if PLX_COMMANDS.iter().any(|w| is_word(head, w)) {
            st.plx_commands += 1;
            return None;
        }
    }
    st.lines += 1;
    Some(line)
}

/// The delimiter and decimal mark found by [`sniff`].
#[derive(Clone, Copy)]
pub(super) struct Dialect {
    /// How fields are separated.
    pub(super) delim: Delim,
    /// Whether `1,5` is 1.5.
    pub(super) decimal_comma: bool,
    /// The columns whose numbers group thousands, or show decimal commas
    /// in quotes.
    pub(super) marks: Marks,
}

impl Dialect {
    /// Parse line `l` into `cells` (cleared first; trailing empties dropped).
    pub(super) fn parse(self, l: &str, cells: &mut Vec<Cell>) {
        cells.clear();
        cells.extend(
            self.delim
                .split(l)
                .into_iter()
                .enumerate()
                .map(|(j, f)| to_cell(f, j, self)),
        );
        while matches!(cells.last(), Some(Cell::Empty)) {
            cells.pop();
        }
    }
}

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
fn shape_lines(scan: &fast::Scan<'_>, dialect: Dialect, label: Option<(Location, &str)>) -> Shaped {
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
        &super::columns::names_a_column,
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
/// costs its bytes plus its numbers.
pub fn read_text(
    path: &Path,
    bytes: &[u8],
    log: &mut ProcessingLog,
) -> Result<RawTable, IngestError> {
    let mut notes = Vec::new();
    let text = carriage_returns_as_line_ends(decode(bytes, &mut notes, log), &mut notes, log);
    if text.trim().is_empty() {
        return Err(IngestError::Empty {
            path: path.to_path_buf(),
        });
    }
    let text: &str = &text;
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
    let mut shaped = shape_lines(&scan, dialect, label);
    if let Some(e) = shaped.header_change(path) {
        return Err(e);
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The pieced UTF-8 check gives std's answer on texts of several
    /// pieces: valid with a multi-byte character across the cuts, and
    /// invalid (a stray continuation byte, a byte never in UTF-8, a
    /// truncated character) at, before and after a cut and at the ends,
    /// with std's `valid_up_to`.
    #[test]
    fn utf8_in_pieces_as_std_checks_it() {
        let n = 3 * PAR_UTF8_BYTES + 11;
        let mut text = vec![b'7'; n];
        let cuts: Vec<usize> = (1..4).map(|p| n * p / 4).collect();
        for &c in &cuts {
            // "é" (C3 A9) across the cut, and "€" (E2 82 AC) after it.
            text[c - 1..c + 1].copy_from_slice("é".as_bytes());
            text[c + 5..c + 8].copy_from_slice("€".as_bytes());
        }
        assert_eq!(utf8(&text).map(str::len), Ok(n));
        let places = cuts.iter().flat_map(|&c| [c - 2, c, c + 2, c + 6]);
        for at in places.chain([0, n - 2]) {
            for bad in [&[b'7', 0x80u8][..], &[0xFF][..], &[0xE2, b'7'][..]] {
                let mut t = text.clone();
                t[at..at + bad.len()].copy_from_slice(bad);
                let want = std::str::from_utf8(&t).map(str::len);
                assert!(want.is_err(), "at {at}");
                assert_eq!(utf8(&t).map(str::len), want, "at {at}");
            }
        }
    }

    #[test]
    fn numbers_and_decimal_comma() {
        assert_eq!(parse_number(" 1.5 ", false), Some(1.5));
        assert_eq!(parse_number("1,5", true), Some(1.5));
        assert_eq!(parse_number("1,5", false), None);
        assert!(parse_number("NaN", false).unwrap().is_nan());
        assert_eq!(parse_number("abc", false), None);
    }

    #[test]
    fn iso_and_time_of_day() {
        assert_eq!(
            parse_time_of_day("19:28:02"),
            Some(19.0 * 3600.0 + 28.0 * 60.0 + 2.0)
        );
        let t = parse_iso("2024-10-31T04:06:18.171918").unwrap();
        assert!((t - 1_730_347_578.171918).abs() < 1e-6, "{t}");
        let z = parse_iso("1970-01-02T00:00:00+01:00").unwrap();
        assert_eq!(z, 86400.0 - 3600.0);
    }

    #[test]
    fn sniff_semicolon_decimal_comma() {
        let lines = ["a;b;c", "1,5;2,25;3", "1,0;2,0;-3,5"];
        assert_eq!(sniff(&lines), (Delim::Char(';'), true));
        let lines = ["a,b,c", "1.5,2.25,3", "1,2,-3.5"];
        assert_eq!(sniff(&lines), (Delim::Char(','), false));
    }
}
