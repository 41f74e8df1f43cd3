//! Column roles: which column is which accelerometer or gyro axis, which is
//! a clock. Recognised by the usual names (AcX/ax/acc_x/accel_x/X, GyX/gx/
//! gyro_x, Timer, millis, ISO timestamps, time of day) in any case or spacing,
//! from the evidence in the data of a headerless file (`evidence.rs`),
//! or as given by name (`role=name`).

use std::path::Path;

use super::spec::normalize;
/// The role vocabulary at its old path, for the time base and resampling.
pub(crate) use super::spec::{ColumnSpec, Role, TimeKind};
use super::table::{CellRef, RawTable};
use super::IngestError;
use crate::processing::ProcessingLog;

/// The unit written in a header, like `AcX (g)` or `gyro_x[rad/s]`.
pub fn unit_hint(name: &str) -> Option<String> {
    let open = name.find(['(', '['])?;
    let close = name[open..].find([')', ']'])? + open;
    Some(name[open + 1..close].trim().to_ascii_lowercase())
}

/// The clock kind a header's time unit names: `ms`, `µs`, `s` and their
/// spellings.
fn time_unit(unit: &str) -> Option<TimeKind> {
    match unit {
        "ms" | "msec" | "millis" | "millisecond" | "milliseconds" => Some(TimeKind::Millis),
        "us" | "µs" | "μs" | "usec" | "micros" | "microsecond" | "microseconds" => {
            Some(TimeKind::Micros)
        }
        "s" | "sec" | "secs" | "second" | "seconds" => Some(TimeKind::Seconds),
        _ => None,
    }
}

/// Whether `name` is one drumval knows as a column's (a clock, a sensor
/// axis, a temperature, ...).
pub(super) fn names_a_column(name: &str) -> bool {
    role_from_name(name).is_some()
}

fn role_from_name(name: &str) -> Option<Role> {
    let n = normalize(name);
    let axis = |s: &str| -> Option<char> {
        let c = s.chars().last()?;
        matches!(c, 'x' | 'y' | 'z').then_some(c)
    };
    let pick = |accel: bool, c: char| match (accel, c) {
        (true, 'x') => Role::AccelX,
        (true, 'y') => Role::AccelY,
        (true, _) => Role::AccelZ,
        (false, 'x') => Role::GyroX,
        (false, 'y') => Role::GyroY,
        (false, _) => Role::GyroZ,
    };
    match n.as_str() {
        "timer" => return Some(Role::Time(TimeKind::Timer)),
        "millis" | "ms" | "timems" | "millis()" | "tms" | "timemillis" | "milliseconds" => {
            return Some(Role::Time(TimeKind::Millis))
        }
        "micros" | "us" | "timeus" | "microseconds" => return Some(Role::Time(TimeKind::Micros)),
        "timestamp" | "datetime" | "iso" | "date&time" | "datetimeiso" => {
            return Some(Role::Time(TimeKind::Iso))
        }
        "time" | "clock" | "timeofday" | "hhmmss" => return Some(Role::Time(TimeKind::TimeOfDay)),
        "t" | "times" | "seconds" | "sec" | "secs" | "elapsed" | "elapseds" => {
            return Some(Role::Time(TimeKind::Seconds))
        }
        "tmp" | "temp" | "temperature" | "tempc" => return Some(Role::Temperature),
        "x" => return Some(Role::AccelX),
        "y" => return Some(Role::AccelY),
        "z" => return Some(Role::AccelZ),
        _ => {}
    }
    let c = axis(&n)?;
    let stem = &n[..n.len() - 1];
    const ACCEL: &[&str] = &[
        "a",
        "ac",
        "acc",
        "accel",
        "acceleration",
        "accelerometer",
        "aa",
        "acce",
        "lin",
        "linacc",
    ];
    const GYRO: &[&str] = &[
        "g",
        "gy",
        "gyr",
        "gyro",
        "gyroscope",
        "w",
        "omega",
        "rate",
        "angvel",
    ];
    if ACCEL.contains(&stem) {
        Some(pick(true, c))
    } else if GYRO.contains(&stem) {
        Some(pick(false, c))
    } else {
        None
    }
}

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
                // unit its header gives (`Time (ms)`), else seconds.
                Some(Role::Time(TimeKind::TimeOfDay | TimeKind::Iso | TimeKind::Seconds)) => {
                    match unit_hint(name).as_deref().and_then(time_unit) {
                        Some(kind) => (Role::Time(kind), "name and unit"),
                        None => (Role::Time(TimeKind::Seconds), "name"),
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
    let found = super::evidence::assign(&free, cols)?;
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
fn clocks_and_flags(table: &RawTable, cols: &mut [ColumnSpec]) -> Vec<super::evidence::FreeColumn> {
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
        free.push(super::evidence::FreeColumn { col: ci, values: v });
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

/// The numeric values of every non-text column, checked: a cell that is not
/// a finite number in a numeric column is an error that names it. The
/// columns are taken out of the table and converted where they lie, so no
/// second copy of the data is made.
pub(crate) fn extract(
    path: &Path,
    table: &mut RawTable,
    cols: &[ColumnSpec],
) -> Result<Vec<Vec<f64>>, IngestError> {
    let mut out = Vec::with_capacity(cols.len());
    for c in cols {
        if c.role == Role::Text {
            out.push(Vec::new());
            continue;
        }
        let want_time = matches!(
            c.role,
            Role::Time(TimeKind::TimeOfDay) | Role::Time(TimeKind::Iso)
        );
        let mut column = table.rows.take_column(c.index);
        if !want_time {
            match column.into_finite_numbers() {
                Ok(v) => {
                    out.push(v);
                    continue;
                }
                Err(back) => column = back,
            }
        }
        let block = &table.rows;
        let v = column.into_values(|i, cell| {
            let x = match (cell, want_time) {
                // A missing value: filled later from a local model, and reported.
                (CellRef::Empty, _) => return Ok(f64::NAN),
                (CellRef::Num(x), false) => x,
                (CellRef::TimeOfDay(x), true) | (CellRef::DateTime(x), true) => x,
                (CellRef::Num(x), true)
                    if c.role == Role::Time(TimeKind::TimeOfDay) && (0.0..1.0).contains(&x) =>
                {
                    x * 86400.0
                }
                _ => {
                    let expected = if want_time {
                        if c.role == Role::Time(TimeKind::Iso) {
                            "an ISO-8601 date-time like 2024-10-31T04:06:18.17"
                        } else {
                            "a time of day like 19:28:02"
                        }
                    } else {
                        "a number"
                    };
                    return Err(IngestError::BadCell {
                        path: path.to_path_buf(),
                        loc: block.cell_loc(i, c.index),
                        column: c.name.clone(),
                        found: cell.to_cell().describe(),
                        expected: expected.into(),
                    });
                }
            };
            if !x.is_finite() {
                // `inf` is also what a number past the doubles' range reads as.
                let expected = if x.is_infinite() {
                    "a finite number (a value beyond ±1.8e308 reads as infinite; drop or repair the row)"
                } else {
                    "a finite number (drop or repair the row)"
                };
                return Err(IngestError::BadCell {
                    path: path.to_path_buf(),
                    loc: block.cell_loc(i, c.index),
                    column: c.name.clone(),
                    found: format!("{x}"),
                    expected: expected.into(),
                });
            }
            Ok(x)
        })?;
        out.push(v);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names() {
        assert_eq!(role_from_name(" AcX"), Some(Role::AccelX));
        assert_eq!(role_from_name("acc_y"), Some(Role::AccelY));
        assert_eq!(role_from_name("Accel Z (g)"), Some(Role::AccelZ));
        assert_eq!(role_from_name("GyZ"), Some(Role::GyroZ));
        assert_eq!(role_from_name("gyro_x"), Some(Role::GyroX));
        assert_eq!(role_from_name("gx"), Some(Role::GyroX));
        assert_eq!(role_from_name("X"), Some(Role::AccelX));
        assert_eq!(role_from_name("Timer"), Some(Role::Time(TimeKind::Timer)));
        assert_eq!(role_from_name("millis"), Some(Role::Time(TimeKind::Millis)));
        assert_eq!(role_from_name("Tmp"), Some(Role::Temperature));
        assert_eq!(role_from_name("motor_state"), None);
        assert_eq!(unit_hint("AcX (m/s^2)").as_deref(), Some("m/s^2"));
    }
}
