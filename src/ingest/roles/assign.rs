//! Column roles: which column is which accelerometer or gyro axis, which is
//! a clock. From the kind of its cells (times, text), else from its header
//! name ([`super::names`]), from the evidence in the data of a headerless
//! file ([`super::evidence`]), or as given by name (`role=name`), which
//! overrides both (docs/model.md §7.1).

use std::path::Path;

use super::evidence::{self, FreeColumn};
use super::names::{role_from_name, time_unit, unit_hint};
use crate::error::IngestError;
use crate::ingest::spec::{normalize, ColumnSpec, Role, TimeKind};
use crate::ingest::table::{CellRef, RawTable};
use crate::processing::ProcessingLog;

/// What kind of cells a column holds.
#[derive(Clone, Copy, PartialEq, Debug)]
enum Kind {
    Number,
    TimeOfDay,
    DateTime,
    Text,
    Empty,
}

fn column_kind(table: &RawTable, j: usize) -> Kind {
    let [num, tod, dt, text] = table.rows.column(j).map_or([0; 4], |c| c.kind_counts());
    let max = *[num, tod, dt, text].iter().max().unwrap_or(&0);
    if max == 0 {
        Kind::Empty
    } else if max == num {
        Kind::Number
    } else if max == tod {
        Kind::TimeOfDay
    } else if max == dt {
        Kind::DateTime
    } else {
        Kind::Text
    }
}

fn numeric_column(table: &RawTable, j: usize) -> Vec<f64> {
    table
        .rows
        .column(j)
        .into_iter()
        .flat_map(|c| c.iter())
        .map(|c| match c {
            CellRef::Num(v) => v,
            _ => f64::NAN,
        })
        .collect()
}

/// The median of the first 15 numbers of column `j`, if it has one.
fn first_values(table: &RawTable, j: usize) -> Option<f64> {
    let mut v: Vec<f64> = table
        .rows
        .column(j)
        .into_iter()
        .flat_map(|c| c.iter())
        .filter_map(|c| match c {
            CellRef::Num(v) if v.is_finite() => Some(v),
            _ => None,
        })
        .take(15)
        .collect();
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied()
}

/// The unit of a time column whose stamps `median` (of its first values)
/// are Unix epoch stamps in ms or µs, by their magnitude: the years 2001
/// to 5138 span 1e12–1e14 ms and 1e15–1e17 µs, where no device clock (a
/// 32-bit `millis` wraps at 4.3e9) and no seconds of a run reach. Epoch
/// seconds (1e9–1e11) are seconds already.
fn epoch_kind(median: Option<f64>) -> Option<TimeKind> {
    let m = median?;
    if (1e12..1e14).contains(&m) {
        Some(TimeKind::Millis)
    } else if (1e15..1e17).contains(&m) {
        Some(TimeKind::Micros)
    } else {
        None
    }
}

fn monotone_nondecreasing(v: &[f64]) -> bool {
    v.len() > 2
        && v.windows(2).filter(|w| w[1] < w[0]).count() * 100 <= v.len()
        && v.last() > v.first()
}

/// Give every column a role.
pub(crate) fn assign(
    path: &Path,
    table: &RawTable,
    overrides: &[(Role, String)],
    log: &mut ProcessingLog,
) -> Result<Vec<ColumnSpec>, IngestError> {
    if let Some(short) = &table.short_header {
        if overrides.is_empty() {
            return Err(short.error(path));
        }
        log.warn(
            "ingest",
            format!(
                "the header names {} columns, but the rows hold {} fields: roles as named",
                short.names, short.fields
            ),
        );
    }
    let names = column_names(table);
    let mut cols = roles_from_cells_and_names(table, &names);
    // A header that names accelerometer axes by a bare x/y/z only counts
    // when no other accelerometer name is present: leave as is.
    if table.header.is_none() {
        match assign_by_evidence(table, &mut cols) {
            Ok(found) => log.warn(
                "ingest",
                format!("the file has no header; roles from the data: {found} (override them by name, role=name)"),
            ),
            Err(why) if overrides.is_empty() => {
                return Err(IngestError::Column {
                    path: path.to_path_buf(),
                    detail: format!(
                        "the file has no header, and the data does not say which columns are which: {why}; name them (role=name, e.g. ax=col2,ay=col3,az=col4,gz=col7)"
                    ),
                })
            }
            Err(why) => log.warn(
                "ingest",
                format!("the file has no header and the data does not say which columns are which ({why}); roles as named"),
            ),
        }
    }
    demote_duplicate_roles(&mut cols, log);
    apply_overrides(path, &mut cols, overrides)?;
    let described: Vec<String> = cols
        .iter()
        .filter(|c| c.role != Role::Text)
        .map(|c| format!("{}={} ({})", c.name, c.role.name(), c.source))
        .collect();
    log.detect("ingest", format!("columns: {}", described.join(", ")));
    Ok(cols)
}

/// The name of every column: its header cell (trimmed), else `col<N>`.
fn column_names(table: &RawTable) -> Vec<String> {
    let width = table.rows.width();
    (0..width)
        .map(|j| {
            table
                .header
                .as_ref()
                .and_then(|h| h.get(j))
                .map(|s| s.trim().to_string())
                .filter(|s| !s.is_empty())
                .unwrap_or_else(|| format!("col{}", j + 1))
        })
        .collect()
}

/// A spec for every non-empty column, its role from the kind of its cells
/// (times, text) or else from its header name.
fn roles_from_cells_and_names(table: &RawTable, names: &[String]) -> Vec<ColumnSpec> {
    let mut cols: Vec<ColumnSpec> = Vec::new();
    for (j, name) in names.iter().enumerate() {
        let kind = column_kind(table, j);
        if kind == Kind::Empty {
            continue;
        }
        let (role, source) = match kind {
            Kind::TimeOfDay => (Role::Time(TimeKind::TimeOfDay), "cell type"),
            Kind::DateTime => (Role::Time(TimeKind::Iso), "cell type"),
            Kind::Text => (Role::Text, "cell type"),
            _ => match table.header.as_ref().and(role_from_name(name)) {
                // A numeric column named "time", "t" or "timestamp": in the
                // unit its header gives (`Time (ms)`), else in ms or µs where
                // its values are Unix epoch stamps in them, else seconds.
                Some(Role::Time(TimeKind::TimeOfDay | TimeKind::Iso | TimeKind::Seconds)) => {
                    match unit_hint(name).as_deref().and_then(time_unit) {
                        Some(kind) => (Role::Time(kind), "name and unit"),
                        None => match epoch_kind(first_values(table, j)) {
                            Some(kind) => (Role::Time(kind), "name, and epoch by magnitude"),
                            None => (Role::Time(TimeKind::Seconds), "name"),
                        },
                    }
                }
                Some(r) => (r, "name"),
                None => (Role::Other, "name"),
            },
        };
        cols.push(ColumnSpec {
            index: j,
            name: name.clone(),
            role,
            source,
        });
    }
    cols
}

/// Duplicate roles: keep the first, demote the rest to `other`.
fn demote_duplicate_roles(cols: &mut [ColumnSpec], log: &mut ProcessingLog) {
    let mut seen = std::collections::BTreeSet::new();
    for c in cols.iter_mut() {
        if matches!(c.role, Role::Other | Role::Text) {
            continue;
        }
        if !seen.insert(c.role) {
            log.warn(
                "ingest",
                format!(
                    "column '{}' also looks like {}; it is kept as 'other'",
                    c.name,
                    c.role.name()
                ),
            );
            c.role = Role::Other;
        }
    }
}

/// Overrides: give each named column its role (by name, `col3`, or a
/// 1-based number), demoting any other column that had it.
fn apply_overrides(
    path: &Path,
    cols: &mut [ColumnSpec],
    overrides: &[(Role, String)],
) -> Result<(), IngestError> {
    for (role, name) in overrides {
        let key = normalize(name);
        let hit = cols
            .iter()
            .position(|c| c.name == *name || normalize(&c.name) == key)
            .or_else(|| {
                // `col3`, or a 1-based number.
                name.trim()
                    .parse::<usize>()
                    .ok()
                    .and_then(|k| cols.iter().position(|c| c.index + 1 == k))
            });
        let Some(i) = hit else {
            return Err(IngestError::Column {
                path: path.to_path_buf(),
                detail: format!(
                    "the column roles name '{name}' for {}, but the file has no such column; columns: {}",
                    role.name(),
                    cols.iter()
                        .map(|c| c.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            });
        };
        for c in cols.iter_mut() {
            if c.role == *role {
                c.role = Role::Other;
            }
        }
        cols[i].role = *role;
        cols[i].source = "given";
    }
    Ok(())
}

/// Headerless: the clock and the flags, then the sensor axes, the
/// temperature and derived columns from the evidence in the data
/// ([`super::evidence`]). Returns what was found, or why the data does not
/// say.
fn assign_by_evidence(table: &RawTable, cols: &mut [ColumnSpec]) -> Result<String, String> {
    let free = clocks_and_flags(table, cols);
    if free.is_empty() {
        return Ok("no sensor columns".into());
    }
    let found = evidence::assign(&free, cols)?;
    let mut said = Vec::new();
    for (i, role, why) in found.roles {
        cols[i].role = role;
        cols[i].source = "evidence";
        said.push(format!("{}={} ({why})", cols[i].name, role.name()));
    }
    said.extend(found.notes);
    Ok(said.join(", "))
}

/// Headerless: mark the first monotone column (if no clock yet) as the
/// clock and near-constant integer columns as flags; returns the others.
fn clocks_and_flags(table: &RawTable, cols: &mut [ColumnSpec]) -> Vec<FreeColumn> {
    let mut clock_taken = cols.iter().any(|c| matches!(c.role, Role::Time(_)));
    let mut free = Vec::new();
    for (ci, c) in cols.iter_mut().enumerate() {
        if c.role != Role::Other {
            continue;
        }
        let v = numeric_column(table, c.index);
        let finite: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
        if !clock_taken && monotone_nondecreasing(&finite) {
            c.role = Role::Time(clock_kind(&finite));
            c.source = "position (monotone)";
            clock_taken = true;
            continue;
        }
        if is_flag(&finite) {
            c.source = "position (near-constant flag)";
            continue;
        }
        free.push(FreeColumn { col: ci, values: v });
    }
    free
}

/// The kind of a monotone clock column from its step: integer steps of
/// 1..1000 are ms, of 1000 or more µs; else seconds.
fn clock_kind(finite: &[f64]) -> TimeKind {
    let span = finite.last().copied().unwrap_or(0.0) - finite[0];
    let step = span / (finite.len().max(2) - 1) as f64;
    let integer = finite.iter().all(|x| x.fract() == 0.0);
    if integer && (1.0..1000.0).contains(&step) {
        TimeKind::Millis
    } else if integer && step >= 1000.0 {
        TimeKind::Micros
    } else {
        TimeKind::Seconds
    }
}

/// A near-constant integer column (a flag): over ten values, at least 90 %
/// of them one value.
fn is_flag(finite: &[f64]) -> bool {
    let mut s = finite.to_vec();
    s.sort_by(f64::total_cmp);
    let (mut best, mut run) = (0, 0);
    for i in 0..s.len() {
        run = if i > 0 && s[i] == s[i - 1] {
            run + 1
        } else {
            1
        };
        best = best.max(run);
    }
    finite.len() > 10 && best * 10 >= finite.len() * 9 && finite.iter().all(|x| x.fract() == 0.0)
}
