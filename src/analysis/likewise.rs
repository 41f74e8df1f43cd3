//! The model seen like the log (docs/model.md §8.2): the simulated run
//! read by an ideal MPU6050 at the log's mount point, with the log's ranges
//! and clipping, at the log's own sample times (`model::sensor::observe`),
//! then put through the very reconstruction the log went through (filters,
//! integration method, gain correction, alpha method, edges). Whatever the
//! chain does to the log it now does to the model, so the two can be
//! compared over the whole run, the run-up included.

use super::reconstruct::{
    alpha_series, measure_bias, reconstruct_readings, Bias, Readings, ReconConfig,
};
use crate::error::Result;
use crate::ingest::{Recording, Unit};
use crate::model::sensor::observe;
use crate::model::Trajectory;
use crate::processing::ProcessingLog;

/// The simulated run through the log's sensor and chain.
#[derive(Debug, Clone)]
pub struct LikeWithLike {
    /// y, z, α as the chain gives them.
    pub series: [Vec<f64>; 3],
    /// The alpha bias measured on them as on the log.
    pub bias: Option<Bias>,
    /// Samples the ideal sensor clipped at the log's ranges.
    pub clipped: usize,
}

/// The accelerometer's and gyro's full scales of a recording, where they
/// are known (raw counts carry theirs; others the configured ones).
pub fn ranges(
    rec: &Recording,
    accel_range_g: Option<f64>,
    gyro_range_dps: Option<f64>,
) -> (Option<f64>, Option<f64>) {
    let mut a = accel_range_g;
    let mut g = gyro_range_dps;
    for c in &rec.channels {
        match c.unit {
            Unit::AccelCounts { range_g } if c.role.is_accel() => a = Some(range_g),
            Unit::GyroCounts { range_dps } if c.role.is_gyro() => g = Some(range_dps),
            _ => {}
        }
    }
    (a, g)
}

/// Read the simulated run `tr` (at the times `t`, uniform at `fs`) with an
/// ideal sensor and reconstruct it with `recon`, the bias measured over
/// the same `rest` and `steady` windows; without `gyro` the sensor's rate
/// is left out, as the log's was.
#[allow(clippy::too_many_arguments)]
pub fn like_with_like(
    tr: &Trajectory,
    t: &[f64],
    fs: f64,
    recon: &ReconConfig,
    ranges: (Option<f64>, Option<f64>),
    rest: (f64, f64),
    steady: (f64, f64),
    gyro: bool,
    declip: bool,
    log: &mut ProcessingLog,
) -> Result<LikeWithLike> {
    let seen = observe(
        &tr.states,
        &tr.accel,
        recon.sensor_position_m,
        0.0,
        ranges.0,
        ranges.1,
    );
    let mut readings = Readings {
        fy: seen.fx,
        fz: seen.fy,
        rate: gyro.then_some(seen.gz),
    };
    if seen.clipped > 0 && declip {
        if let Some(a) = ranges.0 {
            super::declip::declip(&mut readings.fy, a * crate::ingest::units::G, &[]);
            super::declip::declip(&mut readings.fz, a * crate::ingest::units::G, &[]);
        }
        if let (Some(g), Some(r)) = (ranges.1, readings.rate.as_mut()) {
            super::declip::declip(r, g.to_radians(), &[]);
        }
    }
    let mut inner = ProcessingLog::new();
    let mut m = reconstruct_readings(t, fs, &readings, recon, &mut inner)?;
    let bias = measure_bias(&m, rest, steady, &mut inner);
    m.alpha = alpha_series(&m, recon, bias, Some(steady), &mut inner)?;
    log.filter(
        "analyze",
        format!(
            "the simulation seen like the log: an ideal MPU6050 at ({}, {}) m on the drum{}, at the log's {} sample times, then the log's reconstruction ({} steps, as above)",
            recon.sensor_position_m[0],
            recon.sensor_position_m[1],
            match ranges {
                (Some(a), Some(g)) => format!(", clipped at ±{a} g and ±{g} °/s"),
                (Some(a), None) => format!(", clipped at ±{a} g"),
                _ => String::new(),
            },
            t.len(),
            inner.steps().len()
        ),
    );
    if seen.clipped > 0 {
        log.warn(
            "analyze",
            format!(
                "the ideal sensor clips the simulation too ({} samples), as the log's range does",
                seen.clipped
            ),
        );
    }
    Ok(LikeWithLike {
        series: [m.y, m.z, m.alpha],
        bias,
        clipped: seen.clipped,
    })
}
