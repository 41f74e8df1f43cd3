//! The batch summary's columns, declared once: [`SUMMARY`], each column's
//! name, kind and the accessors that write it from a [`RunRow`] and read it
//! back. `summary.csv` (and, with the `fleet` feature, the summary frame
//! and so the Parquet schema of `summary.parquet`) is written in this
//! order, and a part's frame is checked against it by the merge. The first
//! fifteen are as `summary.csv` always had them, then what the merge and
//! the per-machine claim need.
//!
//! Adding a column is one entry here (and, for a new value, a field of
//! [`RunRow`]); `tests/analysis/names.rs` checks that it reaches the written
//! summary, the Parquet schema and a merge.

use super::row::{RunRow, RunStatus};
use crate::analysis::source::Source;
use crate::model::Direction;

/// The type of a summary column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColumnKind {
    /// Text, null where absent.
    Text,
    /// A number (`f64`), null where absent.
    Number,
    /// A whole number (`i64`), never null.
    Index,
    /// True or false, never null.
    Flag,
}

/// One cell of a summary column, of its kind.
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    /// A text cell.
    Text(Option<String>),
    /// A number cell.
    Number(Option<f64>),
    /// A whole number.
    Index(Option<i64>),
    /// A flag.
    Flag(Option<bool>),
}

impl Cell {
    /// The text of a text cell.
    pub fn text(self) -> Option<String> {
        match self {
            Cell::Text(s) => s,
            _ => None,
        }
    }

    /// The number of a number cell.
    pub fn number(self) -> Option<f64> {
        match self {
            Cell::Number(v) => v,
            _ => None,
        }
    }

    /// The whole number of an index cell.
    pub fn index(self) -> Option<i64> {
        match self {
            Cell::Index(v) => v,
            _ => None,
        }
    }

    /// The flag of a flag cell.
    pub fn flag(self) -> Option<bool> {
        match self {
            Cell::Flag(v) => v,
            _ => None,
        }
    }
}

/// What is wrong with a cell read back: empty when naming the row and the
/// column says it all.
pub type CellError = String;

/// The names of the columns the claim and the merge rest on, each spelled
/// once: [`SUMMARY`] names its columns by them.
pub mod name {
    /// `status`.
    pub const STATUS: &str = "status";
    /// `reliable`.
    pub const RELIABLE: &str = "reliable";
    /// `alpha_bias_measured_rad`.
    pub const BIAS_MEASURED: &str = "alpha_bias_measured_rad";
    /// `direction`.
    pub const DIRECTION: &str = "direction";
    /// `alpha_bias_simulated_rad`.
    pub const BIAS_SIMULATED: &str = "alpha_bias_simulated_rad";
    /// `alpha_bias_simulated_no_bias_torque_rad`.
    pub const BIAS_SIMULATED_NO_B: &str = "alpha_bias_simulated_no_bias_torque_rad";
    /// `machine`.
    pub const MACHINE: &str = "machine";
    /// `direction_source`.
    pub const DIRECTION_SOURCE: &str = "direction_source";
    /// `orbit_direction`.
    pub const ORBIT_DIRECTION: &str = "orbit_direction";
    /// `run_index`.
    pub const RUN_INDEX: &str = "run_index";
}

/// One column of the summary.
pub struct SummaryColumn {
    /// Its name, in `summary.csv`'s header and the Parquet schema.
    pub name: &'static str,
    /// Its type.
    pub kind: ColumnKind,
    /// Its cell of a run's row.
    pub get: fn(&RunRow) -> Cell,
    /// A cell read back into a row.
    pub set: fn(&mut RunRow, Cell) -> Result<(), CellError>,
}

fn direction_name(d: Option<Direction>) -> Option<String> {
    d.map(|d| d.name().to_string())
}

fn parse_direction(c: Cell) -> Result<Option<Direction>, CellError> {
    c.text()
        .map(|s| s.parse::<Direction>())
        .transpose()
        .map_err(|e| e.to_string())
}

/// A direction's source as the summary writes it: given (a flag, the
/// sidecar, the config, a manifest) or the analysis's estimate.
fn parse_source(s: &str) -> Option<Source> {
    Some(match s {
        "flag" => Source::Flag,
        "sidecar" => Source::Sidecar,
        "config" => Source::Config,
        "manifest" => Source::Manifest,
        "estimated: orbit sense" => Source::Estimated("orbit sense"),
        _ => return None,
    })
}

/// A number column of a row's `Option<f64>` field.
macro_rules! number {
    ($name:expr, $field:ident) => {
        SummaryColumn {
            name: $name,
            kind: ColumnKind::Number,
            get: |r| Cell::Number(r.$field),
            set: |r, c| {
                r.$field = c.number();
                Ok(())
            },
        }
    };
}

/// The summary's columns, in order.
pub const SUMMARY: &[SummaryColumn] = &[
    SummaryColumn {
        name: "run",
        kind: ColumnKind::Text,
        get: |r| Cell::Text(Some(r.run.clone())),
        set: |r, c| {
            r.run = c.text().ok_or_else(String::new)?;
            Ok(())
        },
    },
    SummaryColumn {
        name: name::STATUS,
        kind: ColumnKind::Text,
        get: |r| Cell::Text(Some(r.status.to_string())),
        set: |r, c| {
            let s = c.text().unwrap_or_default();
            r.status = s.parse::<RunStatus>().map_err(|e| e.to_string())?;
            Ok(())
        },
    },
    SummaryColumn {
        name: "error",
        kind: ColumnKind::Text,
        get: |r| Cell::Text((!r.error.is_empty()).then(|| r.error.clone())),
        set: |r, c| {
            r.error = c.text().unwrap_or_default();
            Ok(())
        },
    },
    SummaryColumn {
        name: name::DIRECTION,
        kind: ColumnKind::Text,
        get: |r| Cell::Text(direction_name(r.direction)),
        set: |r, c| {
            r.direction = parse_direction(c)?;
            Ok(())
        },
    },
    SummaryColumn {
        name: name::DIRECTION_SOURCE,
        kind: ColumnKind::Text,
        get: |r| Cell::Text(r.direction_source.map(|s| s.to_string())),
        set: |r, c| {
            r.direction_source = c
                .text()
                .map(|s| parse_source(&s).ok_or(format!("'{s}' is not a direction source")))
                .transpose()?;
            Ok(())
        },
    },
    SummaryColumn {
        name: name::ORBIT_DIRECTION,
        kind: ColumnKind::Text,
        get: |r| Cell::Text(direction_name(r.orbit_direction)),
        set: |r, c| {
            r.orbit_direction = parse_direction(c)?;
            Ok(())
        },
    },
    number!("speed_rpm", speed_rpm),
    number!(name::BIAS_MEASURED, alpha_bias_measured_rad),
    number!(name::BIAS_SIMULATED, alpha_bias_simulated_rad),
    number!("y_rms_m", y_rms_m),
    number!("z_rms_m", z_rms_m),
    number!("alpha_rms_rad", alpha_rms_rad),
    number!("y_nrmse", y_nrmse),
    number!("z_nrmse", z_nrmse),
    number!("alpha_nrmse", alpha_nrmse),
    SummaryColumn {
        name: name::RUN_INDEX,
        kind: ColumnKind::Index,
        get: |r| Cell::Index(Some(r.index as i64)),
        set: |r, c| {
            r.index = c.index().ok_or_else(String::new)? as usize;
            Ok(())
        },
    },
    SummaryColumn {
        name: name::MACHINE,
        kind: ColumnKind::Text,
        get: |r| Cell::Text(r.machine.clone()),
        set: |r, c| {
            r.machine = c.text();
            Ok(())
        },
    },
    SummaryColumn {
        name: "input",
        kind: ColumnKind::Text,
        get: |r| Cell::Text(Some(r.input.clone())),
        set: |r, c| {
            r.input = c.text().unwrap_or_default();
            Ok(())
        },
    },
    SummaryColumn {
        name: name::RELIABLE,
        kind: ColumnKind::Flag,
        get: |r| Cell::Flag(Some(r.reliable)),
        set: |r, c| {
            r.reliable = c.flag().unwrap_or(false);
            Ok(())
        },
    },
    SummaryColumn {
        name: "alpha_bias_ci95_low_rad",
        kind: ColumnKind::Number,
        get: |r| Cell::Number(r.alpha_bias_ci95_rad.map(|c| c[0])),
        // The low end is read first; the high end completes the interval.
        set: |r, c| {
            r.alpha_bias_ci95_rad = c.number().map(|lo| [lo, f64::NAN]);
            Ok(())
        },
    },
    SummaryColumn {
        name: "alpha_bias_ci95_high_rad",
        kind: ColumnKind::Number,
        get: |r| Cell::Number(r.alpha_bias_ci95_rad.map(|c| c[1])),
        set: |r, c| {
            r.alpha_bias_ci95_rad = r
                .alpha_bias_ci95_rad
                .zip(c.number())
                .map(|(c, hi)| [c[0], hi]);
            Ok(())
        },
    },
    number!(
        name::BIAS_SIMULATED_NO_B,
        alpha_bias_simulated_no_bias_torque_rad
    ),
];

/// The names of [`SUMMARY`], in order.
pub fn names() -> Vec<&'static str> {
    SUMMARY.iter().map(|c| c.name).collect()
}
