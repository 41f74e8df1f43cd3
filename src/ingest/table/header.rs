//! The header of a table: the last text-only row before the data, if it
//! names at least half of the data columns; or, where that row holds
//! units only (`ms,g,g,g,deg/s,...`) under a row of names, the names with
//! each column's unit from the row below, written as a header unit
//! (`AcX (g)`), so that the roles and units read them as they read a
//! bracketed unit. A preamble before the header, and an unusable header
//! line, are counted as skipped rows.

use std::collections::BTreeMap;

use super::cell::Cell;
use super::rows::RowInfos;
use crate::error::Location;
use crate::sensor::{AccelUnit, GyroUnit};

/// The header found by [`find_header`].
pub(super) struct Header {
    /// Where the names are, and the names (with units from a units line).
    pub(super) names: Option<(Location, Vec<String>)>,
    /// Where a units line under the names is, if there is one.
    pub(super) units_line: Option<Location>,
}

/// The header: `label`, else the last text-only row before `first_data` if
/// it names at least half of the `data_width` data columns, or a units
/// line with the names above it. An unusable header line and the preamble
/// go into `skipped`.
pub(super) fn find_header(
    info: &RowInfos,
    row: &impl Fn(usize) -> (Location, Vec<Cell>),
    label: Option<(Location, Vec<String>)>,
    first_data: usize,
    data_width: usize,
    skipped: &mut BTreeMap<String, usize>,
) -> Header {
    let mut header = Header {
        names: label,
        units_line: None,
    };
    let mut header_rows: Vec<usize> = Vec::new();
    if header.names.is_none() {
        let before = info.runs().rev().filter(|r| r.0.start < first_data);
        let last_text = before
            .filter(|r| r.1.text_like())
            .map(|r| r.0.end.min(first_data) - 1)
            .next();
        if let Some(i) = last_text {
            let (loc, cells) = row(i);
            let above = (i > 0 && info.get(i - 1).text_like()).then(|| row(i - 1));
            let usable = |cells: &[Cell], i: usize| {
                let named = cells.iter().filter(|c| !c.is_empty()).count();
                (
                    2 * named >= data_width && info.get(i).width() <= data_width + 1,
                    named,
                )
            };
            match above.filter(|_| is_units_line(&cells)) {
                Some((names_loc, names)) if usable(&names, i - 1).0 => {
                    header.names = Some((names_loc, with_units(&names, &cells)));
                    header.units_line = Some(loc);
                    header_rows.extend([i - 1, i]);
                }
                _ => {
                    let (ok, named) = usable(&cells, i);
                    if ok {
                        header.names = Some((loc, cell_texts(&cells)));
                    } else {
                        *skipped
                            .entry(format!(
                                "banner or unusable header line ({named} of {data_width} columns named)"
                            ))
                            .or_default() += 1;
                    }
                    header_rows.push(i);
                }
            }
        }
    }
    let preamble = (0..first_data).filter(|j| !header_rows.contains(j)).count();
    if preamble > 0 {
        *skipped
            .entry("preamble before the data".into())
            .or_default() += preamble;
    }
    header
}

/// Whether a text-only row holds units, not names: every non-empty cell
/// short, and at least half of them (and one) a unit drumval reads (a time,
/// accelerometer, gyro or temperature unit), bracketed or not.
fn is_units_line(cells: &[Cell]) -> bool {
    let texts = cell_texts(cells);
    let given: Vec<&str> = texts
        .iter()
        .map(|s| s.as_str())
        .filter(|s| !s.is_empty() && *s != "-")
        .collect();
    let units = given.iter().filter(|s| is_unit(s)).count();
    units > 0 && 2 * units >= given.len() && given.iter().all(|s| s.chars().count() <= 12)
}

/// `s` without brackets, in lower case and without spaces.
fn bare_unit(s: &str) -> String {
    s.trim()
        .trim_start_matches(['(', '['])
        .trim_end_matches([')', ']'])
        .chars()
        .filter(|c| !c.is_whitespace())
        .flat_map(char::to_lowercase)
        .collect()
}

/// Whether `s` is a unit drumval reads in a header.
fn is_unit(s: &str) -> bool {
    const OTHER: &[&str] = &[
        "ms", "msec", "us", "µs", "μs", "usec", "s", "sec", "secs", "ns", "°c", "degc", "c",
        "celsius", "mg", "ut", "µt", "μt", "deg", "rad", "hz", "rpm", "%",
    ];
    let u = bare_unit(s);
    OTHER.contains(&u.as_str()) || u.parse::<AccelUnit>().is_ok() || u.parse::<GyroUnit>().is_ok()
}

/// The `names` with each column's unit from the units line `units`
/// written after it in brackets (`AcX (g)`), where the name writes none.
fn with_units(names: &[Cell], units: &[Cell]) -> Vec<String> {
    let names = cell_texts(names);
    let units = cell_texts(units);
    (0..names.len().max(units.len()))
        .map(|j| {
            let name = names.get(j).cloned().unwrap_or_default();
            let unit = units.get(j).map(|u| bare_unit(u)).unwrap_or_default();
            if name.is_empty() || !is_unit(&unit) || name.contains(['(', '[']) {
                name
            } else {
                format!("{name} ({unit})")
            }
        })
        .collect()
}

/// The texts of a header row's cells, trimmed.
pub(super) fn cell_texts(cells: &[Cell]) -> Vec<String> {
    cells
        .iter()
        .map(|c| match c {
            Cell::Text(s) => s.trim().to_string(),
            Cell::Empty => String::new(),
            other => other.describe(),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn text(v: &[&str]) -> Vec<Cell> {
        v.iter()
            .map(|s| {
                if s.is_empty() {
                    Cell::Empty
                } else {
                    Cell::Text((*s).into())
                }
            })
            .collect()
    }

    /// A units line is told from names, and its units are written after
    /// the names they stand under.
    #[test]
    fn a_units_line_gives_each_name_its_unit() {
        assert!(is_units_line(&text(&[
            "ms", "g", "g", "[g]", "deg/s", "°/s", "rad/s"
        ])));
        assert!(is_units_line(&text(&["s", "m/s^2", "", "-", "counts"])));
        assert!(!is_units_line(&text(&["millis", "AcX", "AcY", "AcZ"])));
        assert!(!is_units_line(&text(&["Time", "Timer", "g"])));
        let names = text(&["millis", "AcX", "AcY (g)", "note"]);
        let units = text(&["ms", "[g]", "g", ""]);
        assert_eq!(
            with_units(&names, &units),
            ["millis (ms)", "AcX (g)", "AcY (g)", "note"]
        );
    }
}
