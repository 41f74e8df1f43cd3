//! The dialect of a text log: how fields are separated ([`Delim`]: a
//! comma, a semicolon, a tab or spaces, with RFC 4180 quotes), whether the
//! decimal mark is a comma, and each column's marks ([`Dialect`]); the
//! sniffer that picks them from a sample of lines ([`sniff`]), and the
//! careful parse of a line into typed cells ([`Dialect::parse`]).

use super::lex::{parse_iso, parse_number, parse_time_of_day};
use super::marks::Marks;
use crate::ingest::table::Cell;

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
    pub(super) fn name(&self) -> String {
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

pub(super) fn strip_quotes(s: &str) -> &str {
    let s = s.trim();
    if s.len() >= 2 && s.starts_with('"') && s.ends_with('"') {
        &s[1..s.len() - 1]
    } else {
        s
    }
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
pub(super) fn sniff(lines: &[&str]) -> (Delim, bool) {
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
pub(super) fn guess_foreign_delimiter(lines: &[&str]) -> Option<char> {
    let candidates = ['|', ':', '/', '#', '!', '^', '~', '*', '&', '_'];
    candidates
        .iter()
        .copied()
        .filter(|c| lines.iter().take(50).all(|l| l.contains(*c)))
        .max_by_key(|c| lines.first().map_or(0, |l| l.matches(*c).count()))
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sniff_semicolon_decimal_comma() {
        let lines = ["a;b;c", "1,5;2,25;3", "1,0;2,0;-3,5"];
        assert_eq!(sniff(&lines), (Delim::Char(';'), true));
        let lines = ["a,b,c", "1.5,2.25,3", "1,2,-3.5"];
        assert_eq!(sniff(&lines), (Delim::Char(','), false));
    }
}
