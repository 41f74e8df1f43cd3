//! [`Replay`]: what it takes to see the model like the log again with
//! other parameters (`calibrate`): the reconstruction, ranges and alignment
//! an analysis found, and [`Replay::seen`], which simulates at the log's
//! times shifted by the lag and passes the result through
//! [`like_with_like`].

use super::options::AnalyzeOptions;
use crate::analysis::likewise::like_with_like;
use crate::analysis::reconstruct::ReconConfig;
use crate::error::Result;
use crate::model::simulate::simulate;
use crate::model::{Direction, Params, SolverOptions};
use crate::processing::ProcessingLog;

/// The settings under which the model was seen like the log: simulate
/// at the log's times shifted by `lag`, then [`like_with_like`] with these.
#[derive(Debug, Clone)]
pub struct Replay {
    /// The reconstruction the log went through (its mount point included).
    pub recon: ReconConfig,
    /// The sensor's full scales, g and °/s.
    pub ranges: (Option<f64>, Option<f64>),
    /// Whether the log has a gyro.
    pub gyro: bool,
    /// Whether clipped spans are rebuilt.
    pub declip: bool,
    /// The simulation's relative tolerance.
    pub rtol: f64,
    /// The alignment shift of the simulation, s.
    pub lag: f64,
    /// The log's sample rate, Hz.
    pub fs: f64,
}

impl Replay {
    /// The replay of a run analysed with `opts`: its reconstruction,
    /// ranges, gyro, the alignment `lag` (s) and the sample rate `fs` (Hz).
    pub fn of(
        opts: &AnalyzeOptions,
        recon: &ReconConfig,
        ranges: (Option<f64>, Option<f64>),
        gyro: bool,
        lag: f64,
        fs: f64,
    ) -> Self {
        Self {
            recon: recon.clone(),
            ranges,
            gyro,
            declip: opts.declip,
            rtol: opts.rtol,
            lag,
            fs,
        }
    }

    /// The model with `params` seen like the log at the times `t`, over the
    /// `rest` and `steady` windows: y, z, α as the chain gives them.
    pub fn seen(
        &self,
        params: &Params,
        direction: Direction,
        t: &[f64],
        windows: ((f64, f64), (f64, f64)),
    ) -> Result<[Vec<f64>; 3]> {
        let sopts = SolverOptions {
            rtol: self.rtol,
            atol: self.rtol * 1e-3,
            ..Default::default()
        };
        let shifted: Vec<f64> = t.iter().map(|v| v + self.lag).collect();
        let tr = simulate(params, direction, &shifted, &sopts)?;
        let (rest, steady) = windows;
        let mut scratch = ProcessingLog::new();
        let seen = like_with_like(
            &tr,
            t,
            self.fs,
            &self.recon,
            self.ranges,
            rest,
            steady,
            self.gyro,
            self.declip,
            &mut scratch,
        )?;
        Ok(seen.series)
    }
}
