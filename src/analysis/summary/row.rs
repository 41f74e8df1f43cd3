//! [`RunRow`]: one run's outcome in a batch, a row of the summary, and its
//! [`RunStatus`]. The summary's columns ([`super::columns::SUMMARY`]) read
//! and write its fields.

use serde::Serialize;

use crate::analysis::source::Source;
use crate::model::Direction;

crate::error::choice! {
    /// Whether a run of a batch was analysed.
    pub enum RunStatus("run status") {
        /// Analysed and reported.
        Ok = "ok",
        /// Failed; the row holds the error.
        Error = "error",
    }
}

/// One run's outcome: a row of the summary.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct RunRow {
    /// Its position in the batch's run list, from 1.
    pub index: usize,
    /// The run's name (its file stem, made unique).
    pub run: String,
    /// The machine it was measured on (a manifest's label).
    pub machine: Option<String>,
    /// The log.
    pub input: String,
    /// Whether it was analysed.
    pub status: RunStatus,
    /// The error of a failed run.
    pub error: String,
    /// False when the sensor clipped beyond what de-clipping rebuilds, or
    /// the alpha bias rests on clipped samples: such a run stays out of the
    /// claim.
    pub reliable: bool,
    /// The tub direction the model ran with.
    pub direction: Option<Direction>,
    /// Where it came from.
    pub direction_source: Option<Source>,
    /// The measured orbit's sense.
    pub orbit_direction: Option<Direction>,
    /// The plateau speed, rpm.
    pub speed_rpm: Option<f64>,
    /// The measured alpha bias, rad.
    pub alpha_bias_measured_rad: Option<f64>,
    /// Its 95 % interval, rad.
    pub alpha_bias_ci95_rad: Option<[f64; 2]>,
    /// The simulated alpha bias, rad.
    pub alpha_bias_simulated_rad: Option<f64>,
    /// The simulated alpha bias with the bias torque off (`B = 0`), rad.
    pub alpha_bias_simulated_no_bias_torque_rad: Option<f64>,
    /// Measured y RMS in the steady window, m.
    pub y_rms_m: Option<f64>,
    /// Measured z RMS in the steady window, m.
    pub z_rms_m: Option<f64>,
    /// Measured alpha RMS in the steady window, rad.
    pub alpha_rms_rad: Option<f64>,
    /// y's NRMSE in the steady window.
    pub y_nrmse: Option<f64>,
    /// z's NRMSE in the steady window.
    pub z_nrmse: Option<f64>,
    /// alpha's NRMSE in the steady window.
    pub alpha_nrmse: Option<f64>,
}

impl RunRow {
    /// A row with every value empty: the start of a row read back from a
    /// summary frame.
    pub fn empty() -> Self {
        Self {
            index: 0,
            run: String::new(),
            machine: None,
            input: String::new(),
            status: RunStatus::Error,
            error: String::new(),
            reliable: false,
            direction: None,
            direction_source: None,
            orbit_direction: None,
            speed_rpm: None,
            alpha_bias_measured_rad: None,
            alpha_bias_ci95_rad: None,
            alpha_bias_simulated_rad: None,
            alpha_bias_simulated_no_bias_torque_rad: None,
            y_rms_m: None,
            z_rms_m: None,
            alpha_rms_rad: None,
            y_nrmse: None,
            z_nrmse: None,
            alpha_nrmse: None,
        }
    }

    /// Whether the run was analysed.
    pub fn is_ok(&self) -> bool {
        self.status == RunStatus::Ok
    }
}
