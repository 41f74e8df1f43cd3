//! Steps 3 and 4 of `analyze` (docs/model.md §8): the spin start (given,
//! else the onset of vibration), the tracked tub speed and the steady window
//! (the spin plateau), the windows the run is scored in, and the orbit's
//! sense against the given direction.

use std::path::Path;

use super::load::Loaded;
use super::options::AnalyzeOptions;
use crate::analysis::compare::{orbit_direction, steady_window, track_speed, vibration_onset};
use crate::analysis::reconstruct::Measured;
use crate::analysis::source::{pick, Source, Sourced};
use crate::analysis::statistics::index_range;
use crate::analysis::validate::Windows;
use crate::error::{AnalysisError, Result};
use crate::model::Direction;
use crate::processing::ProcessingLog;

/// When the tub spun, how fast, and where it held its speed.
pub(super) struct Timing {
    pub(super) spin_start: Sourced<f64>,
    pub(super) track: Vec<(f64, f64)>,
    pub(super) steady: (f64, f64),
    pub(super) speed: Sourced<f64>,
    pub(super) rest: (f64, f64),
    /// The edge margin the chain's ringing needs, s.
    pub(super) margin: f64,
}

/// The spin start (given, else the onset of vibration), the tracked speed
/// and the steady window after it, and the plateau speed.
pub(super) fn timing(
    path: &Path,
    m: &Measured,
    run: &Loaded,
    opts: &AnalyzeOptions,
    log: &mut ProcessingLog,
) -> Result<Timing> {
    let (t, fs) = (&m.t, run.fs);
    let (t_first, t_last) = (t[0], t[t.len() - 1]);
    let onset = vibration_onset(t, &m.ay, fs);
    let spin_start = pick(
        opts.overrides.spin_start_s,
        run.sidecar.values.spin_start_s,
        || onset.map(|v| Sourced::new(v, Source::Estimated("onset of vibration"))),
    )
    .ok_or_else(|| AnalysisError::NoSpin {
        file: path.to_path_buf(),
    })?;
    log.estimate(
        "analyze",
        format!(
            "spin start {:.3} s ({})",
            spin_start.value, spin_start.source
        ),
    );
    let track = track_speed(&m.ay, fs);
    let margin = (3.0f64).max(5.0 / run.recon.chain.cutoff_hz.max(1e-6));
    let after: Vec<(f64, f64)> = track
        .iter()
        .copied()
        .filter(|(tt, _)| *tt > spin_start.value)
        .collect();
    let (steady, f_track) = steady_window(&after, t_first, t_last, margin).ok_or_else(|| {
        AnalysisError::NoSteadyWindow {
            file: path.to_path_buf(),
            frames: after.len(),
        }
    })?;
    log.estimate(
        "analyze",
        format!(
            "tub speed tracked at {:.2} rpm ({:.3} Hz); steady window {:.2}-{:.2} s (the spin plateau: speed within 2 % of its own level, {margin:.1} s clear of the ends)",
            f_track * 60.0,
            f_track,
            steady.0,
            steady.1
        ),
    );
    let tracked = Sourced::new(
        f_track * 60.0,
        Source::Estimated("spectral tracking, the plateau's median"),
    );
    let speed = pick(opts.overrides.speed_rpm, run.sidecar.values.rpm, || {
        Some(tracked)
    })
    .unwrap_or(tracked);
    let rest = (t_first + 0.2, spin_start.value - 0.2);
    if rest.1 - rest.0 < 2.0 {
        log.warn("analyze", format!("only {:.1} s of rest before the spin; the alpha bias needs a rest reference (≥ 10 s for 1e-4 rad)", (rest.1 - rest.0).max(0.0)));
    }
    Ok(Timing {
        spin_start,
        track,
        steady,
        speed,
        rest,
        margin,
    })
}

/// The orbit's sense in the steady window, and the direction the model
/// runs with (given, else the orbit's), with a warning when they differ.
pub(super) fn tub_direction(
    m: &Measured,
    run: &Loaded,
    timing: &Timing,
    opts: &AnalyzeOptions,
    log: &mut ProcessingLog,
) -> ((Direction, f64), Sourced<Direction>) {
    let (lo, hi) = index_range(&m.t, timing.steady.0, timing.steady.1);
    let (sign, strength) = orbit_direction(&m.y, &m.z, lo, hi);
    let orbit = if sign >= 0.0 {
        Direction::Ccw
    } else {
        Direction::Cw
    };
    log.estimate(
        "analyze",
        format!("orbit direction {orbit} (strength {strength:+.3})"),
    );
    let estimated = Sourced::new(orbit, Source::Estimated("orbit sense"));
    let direction = pick(
        opts.overrides.direction,
        run.sidecar.values.direction,
        || Some(estimated),
    )
    .unwrap_or(estimated);
    if direction.value != orbit {
        log.warn(
            "analyze",
            format!(
                "the {} direction ({}) disagrees with the orbit's sense ({orbit})",
                direction.source, direction.value
            ),
        );
    }
    ((orbit, strength), direction)
}

/// The windows of the run: the spin start to the end margin, the run-up
/// to the steady window, and the steady window.
pub(super) fn windows(timing: &Timing, t_last: f64) -> Windows {
    let start = timing.spin_start.value;
    Windows {
        whole: [start, t_last - timing.margin],
        runup: [start, timing.steady.0],
        steady: [timing.steady.0, timing.steady.1],
    }
}
