//! The shape of a table: [`shape`] finds the header ([`super::header`])
//! and the data block among rows described by [`RowInfos`], and records
//! every skipped row with its reason (preamble, banner, repeated header,
//! torn or truncated row, notes below the data, a row with too many
//! fields, two lines run together, an overlong row), and a header that
//! changes in the middle of the data. One bad line is one skipped row: a
//! row wider than the data never widens the table.

use std::collections::BTreeMap;

use super::cell::Cell;
use super::header::{cell_texts, find_header};
use super::rows::{RowInfo, RowInfos, RowSet};
use crate::error::{IngestError, Location};

/// A header with fewer names than the data rows have fields: which name
/// belongs to which field is unsure unless the roles are named.
#[derive(Debug, Clone)]
pub struct ShortHeader {
    /// Where the header is.
    pub loc: Location,
    /// Its names, joined by commas.
    pub header: String,
    /// How many columns it names.
    pub names: usize,
    /// How many fields the data rows hold.
    pub fields: usize,
}

impl ShortHeader {
    /// The error for the log at `path`.
    pub fn error(&self, path: &std::path::Path) -> IngestError {
        IngestError::HeaderShort {
            path: path.to_path_buf(),
            loc: self.loc.clone(),
            header: self.header.clone(),
            names: self.names,
            fields: self.fields,
        }
    }
}

/// What [`shape`] found: the header, which rows are data, and why the
/// others were skipped.
pub struct Shaped {
    /// The header row's location and cell texts, if there is one.
    pub header: Option<(Location, Vec<String>)>,
    /// Where a line of units under the header's names is: its units are
    /// in the names, as `AcX (g)`.
    pub units_line: Option<Location>,
    /// Indices of the data rows.
    pub keep: RowSet,
    /// The widest data row.
    pub width: usize,
    /// The most common width of the data rows.
    pub common: usize,
    /// Skipped rows, counted by reason.
    pub skipped: BTreeMap<String, usize>,
    /// The first header met among the data rows that differs from
    /// `header` (its location and cell texts), with whether it only
    /// orders the same columns otherwise.
    pub changed_header: Option<(Location, Vec<String>, bool)>,
}

impl Shaped {
    /// A header with fewer names than the most common data row has fields
    /// (empty names past the last one do not count).
    pub fn header_short(&self) -> Option<ShortHeader> {
        let (loc, h) = self.header.as_ref()?;
        let names = h
            .iter()
            .rposition(|s| !s.trim().is_empty())
            .map_or(0, |i| i + 1);
        (names < self.common).then(|| ShortHeader {
            loc: loc.clone(),
            header: h[..names].join(","),
            names,
            fields: self.common,
        })
    }

    /// What a line of units under the header's names gave, for the log.
    pub fn units_note(&self) -> Option<String> {
        let (loc, (names_at, names)) = (self.units_line.as_ref()?, self.header.as_ref()?);
        Some(format!(
            "two header lines: the names at {names_at}, their units at {loc}: {}",
            names.join(", ")
        ))
    }

    /// The error for a header that changes in the middle of the data.
    pub fn header_change(&self, path: &std::path::Path) -> Option<IngestError> {
        let ((loc, found, reordered), (header_loc, header)) =
            (self.changed_header.as_ref()?, self.header.as_ref()?);
        Some(IngestError::HeaderChanged {
            path: path.to_path_buf(),
            loc: loc.clone(),
            found: found.join(","),
            how: if *reordered {
                "orders its columns otherwise"
            } else {
                "names other columns"
            },
            header_loc: header_loc.clone(),
            header: header.join(","),
        })
    }
}

/// Find the header and the data block among rows described by `info`;
/// `row(i)` gives the location and cells of row `i` (asked only for the few
/// text-only rows that may be a header).
///
/// The data width is the most common width among data-like rows. The header
/// is the last text-only row before the first data row of that width (or a
/// PLX-DAQ `LABEL` row given as `label`). Rows before the header are a
/// preamble; rows after it that do not have the data's shape are skipped
/// with a reason (banner or boot noise, a repeated header, a truncated last
/// line, notes below the data). A text row among the data that orders
/// the header's names otherwise, or names every data column otherwise with
/// names most of which `names_a_column` knows, is a changed header.
pub fn shape(
    info: &RowInfos,
    row: impl Fn(usize) -> (Location, Vec<Cell>),
    label: Option<(Location, Vec<String>)>,
    names_a_column: &dyn Fn(&str) -> bool,
) -> Shaped {
    let mut skipped: BTreeMap<String, usize> = BTreeMap::new();
    let data_width = common_width(info);
    let first = |like: &dyn Fn(RowInfo) -> bool| info.runs().find(|r| like(r.1)).map(|r| r.0.start);
    let Some(first_data) = first(&|r| is_data(&r, data_width)) else {
        // No data rows: report a header if there is one, for a clear message.
        let header = label.or_else(|| {
            first(&|r| r.text_like()).map(|i| {
                let (loc, cells) = row(i);
                (loc, cell_texts(&cells))
            })
        });
        return Shaped {
            header,
            units_line: None,
            keep: RowSet::default(),
            width: 0,
            common: 0,
            skipped,
            changed_header: None,
        };
    };
    let found = find_header(info, &row, label, first_data, data_width, &mut skipped);
    let header = found.names;
    let width = data_row_width(info, data_width, header.as_ref().map(|h| &h.1[..]));
    let header_norm: Option<Vec<String>> = header
        .as_ref()
        .map(|(_, h)| h.iter().map(|s| s.trim().to_ascii_lowercase()).collect());
    let first_header = header_norm.as_deref().map(|norm| FirstHeader {
        norm,
        names_a_column,
    });
    let kept = keep_data_rows(
        info,
        &row,
        first_data,
        (data_width, width),
        first_header.as_ref(),
        &mut skipped,
    );
    skipped.retain(|_, n| *n > 0);
    Shaped {
        header,
        units_line: found.units_line,
        keep: kept.keep,
        width: kept.widest,
        common: data_width,
        skipped,
        changed_header: kept.changed_header,
    }
}

/// The most common width among data-like rows; ties go to the wider one.
/// Widths under 64 are counted in an array (a log has millions of rows
/// and a handful of widths), wider ones in a map; a run of rows alike is
/// counted at once.
pub(crate) fn common_width(info: &RowInfos) -> usize {
    let mut small = [0usize; 64];
    let mut wide: BTreeMap<usize, usize> = BTreeMap::new();
    for (rows, r) in info.runs() {
        let run = rows.len();
        if !r.data_like() {
            continue;
        }
        match small.get_mut(r.width()) {
            Some(n) => *n += run,
            None => *wide.entry(r.width()).or_default() += run,
        }
    }
    small
        .iter()
        .enumerate()
        .filter(|(_, n)| **n > 0)
        .map(|(w, n)| (w, *n))
        .chain(wide)
        .max_by_key(|&(w, n)| (n, w))
        .map(|(w, _)| w)
        .unwrap_or(0)
}

/// A data row: data-like and at least `data_width` wide.
fn is_data(r: &RowInfo, data_width: usize) -> bool {
    r.data_like() && r.width() >= data_width
}

/// The widest a data row is kept: the most common width `data_width`, the
/// columns the `header` names, or a wider width that a tenth of the
/// data-like rows hold (a column filled on some rows only). A row wider
/// than that is one bad line (two lines run together, a stray field): kept,
/// it would give every row its columns, filled in over every other row.
fn data_row_width(info: &RowInfos, data_width: usize, header: Option<&[String]>) -> usize {
    let named = header.map_or(0, |h| {
        h.iter()
            .rposition(|s| !s.trim().is_empty())
            .map_or(0, |i| i + 1)
    });
    let mut wider: BTreeMap<usize, usize> = BTreeMap::new();
    let mut rows = 0;
    for (run, r) in info.runs().filter(|r| r.1.data_like()) {
        rows += run.len();
        if r.width() > data_width {
            *wider.entry(r.width()).or_default() += run.len();
        }
    }
    let common = wider
        .iter()
        .rev()
        .find(|&(_, &n)| 10 * n >= rows)
        .map_or(0, |(&w, _)| w);
    data_width.max(named).max(common)
}

/// The header's names, trimmed and in lower case, and what tells a
/// column's name, for the rows below it that may repeat it.
struct FirstHeader<'h> {
    norm: &'h [String],
    names_a_column: &'h dyn Fn(&str) -> bool,
}

/// The data rows found by [`keep_data_rows`].
struct Kept {
    /// Indices of the data rows.
    keep: RowSet,
    /// The widest data row.
    widest: usize,
    /// The first other header among the data (see [`Shaped`]).
    changed_header: Option<(Location, Vec<String>, bool)>,
}

/// The widest of the rows `info` from `from` on where every one's
/// description lies in `range`, else `None`.
fn widest_if_all_in(
    info: &RowInfos,
    from: usize,
    range: &std::ops::RangeInclusive<u32>,
) -> Option<usize> {
    info.runs_from(from).try_fold(0, |w, (_, r)| {
        range.contains(&r.0).then(|| w.max(r.width()))
    })
}

/// Walk the rows from `first_data` on: keep the data rows, and count every
/// other row in `skipped` by its reason.
fn keep_data_rows(
    info: &RowInfos,
    row: &impl Fn(usize) -> (Location, Vec<Cell>),
    first_data: usize,
    (data_width, width): (usize, usize),
    header: Option<&FirstHeader<'_>>,
    skipped: &mut BTreeMap<String, usize>,
) -> Kept {
    let n = info.len();
    // A data row, kept: data-like (never text-like as well) and from
    // `data_width` to `width` wide, in one comparison of its description.
    let data_rows = RowInfo::new(data_width, true, false).0..=RowInfo::new(width, true, false).0;
    if let Some(widest) = widest_if_all_in(info, first_data, &data_rows) {
        // A clean log: every row from the first data row on is kept.
        let keep = RowSet::Span(first_data as u32..n as u32);
        return Kept {
            keep,
            widest,
            changed_header: None,
        };
    }
    let last_data = info
        .runs()
        .rev()
        .find(|r| is_data(&r.1, data_width))
        .map_or(first_data, |r| r.0.end - 1);
    let mut keep = Vec::with_capacity(n - first_data);
    let mut widest = 0;
    let mut changed_header = None;
    for (rows, r) in info.runs_from(first_data) {
        if data_rows.contains(&r.0) {
            keep.extend(rows.start as u32..rows.end as u32);
            widest = widest.max(r.width());
            continue;
        }
        if r.width() == 0 {
            *skipped.entry("empty row".into()).or_default() += rows.len();
            continue;
        }
        for i in rows {
            let other = skip_row(
                i,
                r,
                (n, last_data, data_width, width),
                row,
                header,
                skipped,
            );
            changed_header = changed_header.or(other);
        }
    }
    Kept {
        keep: RowSet::List(keep),
        widest,
        changed_header,
    }
}

/// Count row `i`, described by `r` and not kept, in `skipped` by its
/// reason; `n` rows in all, the last data row `last_data`. A changed
/// header among the data (see [`shape`]) is returned as well.
fn skip_row(
    i: usize,
    r: RowInfo,
    (n, last_data, data_width, width): (usize, usize, usize, usize),
    row: &impl Fn(usize) -> (Location, Vec<Cell>),
    header: Option<&FirstHeader<'_>>,
    skipped: &mut BTreeMap<String, usize>,
) -> Option<(Location, Vec<String>, bool)> {
    let w = r.width();
    if is_data(&r, data_width) && w > 2 * data_width + 8 {
        // Far wider than the data (run-together lines, a dump): kept, it
        // would add a column for every field to every row.
        *skipped
            .entry(format!(
                "overlong row (over {} fields; the data has {data_width})",
                2 * data_width + 8
            ))
            .or_default() += 1;
        return None;
    }
    if is_data(&r, data_width) && w > width {
        *skipped.entry(too_wide(w, width)).or_default() += 1;
        return None;
    }
    let last_row = i == n - 1;
    let mut changed = None;
    let reason = skip_reason(&r, i > last_data, last_row, data_width, || {
        let Some(h) = header else {
            return false;
        };
        let (loc, cells) = row(i);
        let texts = cell_texts(&cells);
        let norm: Vec<String> = texts
            .iter()
            .map(|s| s.trim().to_ascii_lowercase())
            .collect();
        if norm == h.norm {
            return true;
        }
        changed = changed_header(&norm, h, data_width).map(|reordered| (loc, texts, reordered));
        false
    });
    *skipped.entry(reason).or_default() += 1;
    changed
}

/// Whether the text row `norm` (trimmed, in lower case; not the header)
/// changes the header `h` of data `data_width` wide: `Some(true)` where it
/// orders the header's names otherwise, `Some(false)` where it names every
/// data column with names most of which are known column names.
fn changed_header(norm: &[String], h: &FirstHeader<'_>, data_width: usize) -> Option<bool> {
    let sorted = |v: &[String]| {
        let mut v = v.to_vec();
        v.sort();
        v
    };
    if sorted(norm) == sorted(h.norm) {
        return Some(true);
    }
    let named: Vec<&String> = norm.iter().filter(|s| !s.is_empty()).collect();
    let known = named.iter().filter(|s| (h.names_a_column)(s)).count();
    (named.len() >= data_width && 2 * known > named.len()).then_some(false)
}

/// Why a data-like row `w` fields wide is skipped where the data has
/// `width`: one field too many (a stray field), or two lines run together
/// (a line end lost on the serial link, the first line whole or cut).
fn too_wide(w: usize, width: usize) -> String {
    if w == width + 1 {
        format!("row with a field too many ({w} of {width} fields)")
    } else {
        format!(
            "run-together line ({w} of {width} fields: two lines joined where a line end was lost)"
        )
    }
}

/// Why a non-data row `r` is skipped: below the data (`below`; a data-like
/// `last_row` is a truncated line), a repeated header (`repeats_header`,
/// asked only of text-only rows), a torn row, or noise.
fn skip_reason(
    r: &RowInfo,
    below: bool,
    last_row: bool,
    data_width: usize,
    repeats_header: impl FnOnce() -> bool,
) -> String {
    let w = r.width();
    if below {
        if r.data_like() && last_row {
            format!("truncated last line ({w} of {data_width} fields)")
        } else {
            "notes below the data".into()
        }
    } else if r.text_like() && repeats_header() {
        "repeated header".into()
    } else if r.data_like() {
        // A short data-like row in the middle is a torn line (a serial
        // overrun); it is not trusted.
        format!("torn row ({w} of {data_width} fields)")
    } else {
        "banner or noise line".into()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The most common data width, counted in runs: runs of every length,
    /// text rows between them, a tie going to the wider width, and widths
    /// past the array's 64.
    #[test]
    fn common_width_counts_runs() {
        let data = |w| RowInfo::new(w, true, false);
        let text = RowInfo::new(9, false, true);
        let mut info = vec![text];
        info.extend([data(3); 5]);
        info.extend([data(2), text, data(2), data(2)]);
        info.extend([text; 20]);
        info.extend([data(2); 2]);
        let width = |v: &[RowInfo]| common_width(&v.iter().copied().collect());
        assert_eq!(width(&info), 3, "5 of width 3 against 5 of 2, a tie");
        info.push(data(2));
        assert_eq!(width(&info), 2, "6 of width 2");
        info.extend([data(100); 7]);
        assert_eq!(width(&info), 100);
        assert_eq!(width(&[text, text]), 0);
        assert_eq!(width(&[]), 0);
    }
}
