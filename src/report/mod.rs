//! Report: what an analysis, a batch or a simulation writes. The analyze
//! report (`metrics.json`, the series as CSV, the plots as PNG and SVG and
//! one self-contained `report.html`), the batch's summary and index, and
//! the simulate task's trajectory and figures. Every file is written
//! atomically ([`crate::output`]); a report directory is swapped in whole.

pub mod analysis;
pub mod batch;
pub mod calibration;
pub mod figures;
pub mod html;
pub mod interactive;
pub mod outputs;
pub mod plots;
pub mod simulation;

pub use analysis::{
    analyze_to_dir, default_report_dir, summary_text, write_report, write_report_with,
};
pub use outputs::Outputs;
