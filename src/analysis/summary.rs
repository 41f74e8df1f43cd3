//! The batch summary as a polars DataFrame: one row a run, the columns of
//! [`COLUMNS`] in that order. `summary.csv` and `summary.parquet` are this
//! frame written out (by the report layer); the claim groups it
//! ([`super::claim`]); the merge of a sharded batch stacks the parts'
//! frames and sorts them by `run_index` ([`super::merge`]).

use std::path::Path;

use polars::prelude::{Column, DataFrame, SortMultipleOptions};

use super::batch::{RunRow, RunStatus};
use super::source::Source;
use crate::error::{AnalysisError, Error, Result};
use crate::model::Direction;

/// The summary's columns, in order: the first fifteen as `summary.csv`
/// always had them, then what the merge and the per-machine claim need.
pub const COLUMNS: [&str; 22] = [
    "run",
    "status",
    "error",
    "direction",
    "direction_source",
    "orbit_direction",
    "speed_rpm",
    "alpha_bias_measured_rad",
    "alpha_bias_simulated_rad",
    "y_rms_m",
    "z_rms_m",
    "alpha_rms_rad",
    "y_nrmse",
    "z_nrmse",
    "alpha_nrmse",
    "run_index",
    "machine",
    "input",
    "reliable",
    "alpha_bias_ci95_low_rad",
    "alpha_bias_ci95_high_rad",
    "alpha_bias_simulated_no_bias_torque_rad",
];

/// A batch's summary: one row a run, in the order of the batch's run list.
#[derive(Debug, Clone)]
pub struct Summary {
    frame: DataFrame,
}

fn polars_err(what: &str) -> impl Fn(polars::error::PolarsError) -> Error + '_ {
    move |e| Error::Internal(format!("{what}: {e}"))
}

/// A text column.
fn text(name: &str, rows: &[RunRow], f: impl Fn(&RunRow) -> Option<String>) -> Column {
    Column::new(name.into(), rows.iter().map(f).collect::<Vec<_>>())
}

/// A number column.
fn num(name: &str, rows: &[RunRow], f: impl Fn(&RunRow) -> Option<f64>) -> Column {
    Column::new(name.into(), rows.iter().map(f).collect::<Vec<_>>())
}

impl Summary {
    /// The summary of a batch's rows, in their order.
    pub fn from_rows(rows: &[RunRow]) -> Result<Self> {
        let name = |d: Option<Direction>| d.map(|d| d.name().to_string());
        let columns = vec![
            text("run", rows, |r| Some(r.run.clone())),
            text("status", rows, |r| Some(r.status.to_string())),
            text("error", rows, |r| {
                (!r.error.is_empty()).then(|| r.error.clone())
            }),
            text("direction", rows, |r| name(r.direction)),
            text("direction_source", rows, |r| {
                r.direction_source.map(|s| s.to_string())
            }),
            text("orbit_direction", rows, |r| name(r.orbit_direction)),
            num("speed_rpm", rows, |r| r.speed_rpm),
            num("alpha_bias_measured_rad", rows, |r| {
                r.alpha_bias_measured_rad
            }),
            num("alpha_bias_simulated_rad", rows, |r| {
                r.alpha_bias_simulated_rad
            }),
            num("y_rms_m", rows, |r| r.y_rms_m),
            num("z_rms_m", rows, |r| r.z_rms_m),
            num("alpha_rms_rad", rows, |r| r.alpha_rms_rad),
            num("y_nrmse", rows, |r| r.y_nrmse),
            num("z_nrmse", rows, |r| r.z_nrmse),
            num("alpha_nrmse", rows, |r| r.alpha_nrmse),
            Column::new(
                "run_index".into(),
                rows.iter().map(|r| r.index as i64).collect::<Vec<i64>>(),
            ),
            text("machine", rows, |r| r.machine.clone()),
            text("input", rows, |r| Some(r.input.clone())),
            Column::new(
                "reliable".into(),
                rows.iter().map(|r| r.reliable).collect::<Vec<bool>>(),
            ),
            num("alpha_bias_ci95_low_rad", rows, |r| {
                r.alpha_bias_ci95_rad.map(|c| c[0])
            }),
            num("alpha_bias_ci95_high_rad", rows, |r| {
                r.alpha_bias_ci95_rad.map(|c| c[1])
            }),
            num("alpha_bias_simulated_no_bias_torque_rad", rows, |r| {
                r.alpha_bias_simulated_no_bias_torque_rad
            }),
        ];
        let frame = DataFrame::new(columns).map_err(polars_err("summary frame"))?;
        Ok(Self { frame })
    }

    /// A frame read back (a part's `summary.parquet`), checked to have the
    /// summary's columns; `file` names it in errors.
    pub fn from_frame(frame: DataFrame, file: &Path) -> Result<Self> {
        let have: Vec<String> = frame
            .get_column_names()
            .iter()
            .map(|c| c.to_string())
            .collect();
        if have != COLUMNS {
            return Err(AnalysisError::Inputs(format!(
                "{}: not a drumval batch summary: its columns are {}; expected {}",
                file.display(),
                have.join(", "),
                COLUMNS.join(", ")
            ))
            .into());
        }
        let s = Self { frame };
        s.rows().map_err(|e| {
            AnalysisError::Inputs(format!(
                "{}: not a drumval batch summary: {e}",
                file.display()
            ))
        })?;
        Ok(s)
    }

    /// The frame.
    pub fn frame(&self) -> &DataFrame {
        &self.frame
    }

    /// Runs in the summary.
    pub fn len(&self) -> usize {
        self.frame.height()
    }

    /// Whether it holds no run.
    pub fn is_empty(&self) -> bool {
        self.frame.height() == 0
    }

    /// The parts' summaries stacked and sorted by `run_index` (stable), as
    /// one batch would have listed them.
    pub fn concat(parts: &[Summary]) -> Result<Self> {
        let Some(first) = parts.first() else {
            return Self::from_rows(&[]);
        };
        let mut frame = first.frame.clone();
        for p in &parts[1..] {
            frame
                .vstack_mut(&p.frame)
                .map_err(polars_err("stacking the parts"))?;
        }
        let mut frame = frame
            .sort(
                ["run_index"],
                SortMultipleOptions::default().with_maintain_order(true),
            )
            .map_err(polars_err("sorting the runs"))?;
        // One chunk, as a batch's own frame has: the Parquet writer lays
        // out its row groups by chunk.
        frame.as_single_chunk();
        Ok(Self { frame })
    }

    /// The rows, for the report's table and plot.
    pub fn rows(&self) -> std::result::Result<Vec<RunRow>, String> {
        let c = Cols::of(&self.frame).map_err(|e| e.to_string())?;
        (0..self.frame.height()).map(|i| c.row(i)).collect()
    }
}

/// The typed columns of a summary frame.
struct Cols<'a> {
    text: Vec<&'a polars::prelude::StringChunked>,
    num: Vec<&'a polars::prelude::Float64Chunked>,
    index: &'a polars::prelude::Int64Chunked,
    reliable: &'a polars::prelude::BooleanChunked,
}

/// The text columns, in the order [`Cols::row`] reads them.
const TEXT: [&str; 8] = [
    "run",
    "status",
    "error",
    "direction",
    "direction_source",
    "orbit_direction",
    "machine",
    "input",
];
/// The number columns, in the order [`Cols::row`] reads them.
const NUM: [&str; 12] = [
    "speed_rpm",
    "alpha_bias_measured_rad",
    "alpha_bias_simulated_rad",
    "y_rms_m",
    "z_rms_m",
    "alpha_rms_rad",
    "y_nrmse",
    "z_nrmse",
    "alpha_nrmse",
    "alpha_bias_ci95_low_rad",
    "alpha_bias_ci95_high_rad",
    "alpha_bias_simulated_no_bias_torque_rad",
];

impl<'a> Cols<'a> {
    fn of(df: &'a DataFrame) -> polars::error::PolarsResult<Self> {
        Ok(Self {
            text: TEXT
                .iter()
                .map(|c| df.column(c).and_then(|c| c.str()))
                .collect::<polars::error::PolarsResult<_>>()?,
            num: NUM
                .iter()
                .map(|c| df.column(c).and_then(|c| c.f64()))
                .collect::<polars::error::PolarsResult<_>>()?,
            index: df.column("run_index")?.i64()?,
            reliable: df.column("reliable")?.bool()?,
        })
    }

    fn row(&self, i: usize) -> std::result::Result<RunRow, String> {
        let t = |j: usize| self.text[j].get(i);
        let n = |j: usize| self.num[j].get(i);
        let row = |what: &str| format!("row {}, column {what}", i + 1);
        let dir = |j: usize| {
            t(j).map(|s| s.parse::<Direction>())
                .transpose()
                .map_err(|e| format!("{}: {e}", row(TEXT[j])))
        };
        let status = t(1)
            .unwrap_or_default()
            .parse::<RunStatus>()
            .map_err(|e| format!("{}: {e}", row("status")))?;
        let source = t(4)
            .map(|s| {
                parse_source(s).ok_or_else(|| {
                    format!(
                        "{}: '{s}' is not a direction source",
                        row("direction_source")
                    )
                })
            })
            .transpose()?;
        Ok(RunRow {
            index: self.index.get(i).ok_or_else(|| row("run_index"))? as usize,
            run: t(0).ok_or_else(|| row("run"))?.to_string(),
            machine: t(6).map(str::to_string),
            input: t(7).unwrap_or_default().to_string(),
            status,
            error: t(2).unwrap_or_default().to_string(),
            reliable: self.reliable.get(i).unwrap_or(false),
            direction: dir(3)?,
            direction_source: source,
            orbit_direction: dir(5)?,
            speed_rpm: n(0),
            alpha_bias_measured_rad: n(1),
            alpha_bias_ci95_rad: n(9).zip(n(10)).map(|(a, b)| [a, b]),
            alpha_bias_simulated_rad: n(2),
            alpha_bias_simulated_no_bias_torque_rad: n(11),
            y_rms_m: n(3),
            z_rms_m: n(4),
            alpha_rms_rad: n(5),
            y_nrmse: n(6),
            z_nrmse: n(7),
            alpha_nrmse: n(8),
        })
    }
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
