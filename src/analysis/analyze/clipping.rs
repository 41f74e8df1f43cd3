//! Where the sensor clipped (docs/model.md §7.6): each accelerometer and
//! gyro channel found on its rails and de-clipped
//! ([`crate::analysis::declip`]), and whether the results hold: the
//! displacement when every span was rebuilt, the alpha bias only when the
//! rest and steady windows stayed off the rails and its interval resolves
//! its sign.

use super::timing::Timing;
use crate::analysis::reconstruct::Bias;
use crate::ingest::Recording;
use crate::processing::ProcessingLog;

/// Where the sensor clipped, and what de-clipping left of it.
#[derive(Debug, Default)]
pub(super) struct Clipping {
    /// `name (N samples)` of each clipped accelerometer or gyro channel.
    channels: Vec<String>,
    /// The indices of the accelerometer's samples on a rail (any axis).
    accel_at: Vec<usize>,
    /// Spans left on the rail (every span when de-clipping is off).
    left: usize,
}

/// Find where each accelerometer and gyro channel clipped, at its full
/// scale in its unit, and de-clip it ([`crate::analysis::declip`]) when `declip`.
pub(super) fn declip_recording(
    rec: &mut Recording,
    ranges: (Option<f64>, Option<f64>),
    declip: bool,
    log: &mut ProcessingLog,
) -> Clipping {
    let (accel, gyro) = (ranges.0.unwrap_or(2.0), ranges.1.unwrap_or(250.0));
    let filled = filled_rows(rec);
    let mut out = Clipping::default();
    for c in rec
        .channels
        .iter_mut()
        .filter(|c| (c.role.is_accel() || c.role.is_gyro()) && c.clipped > 0)
    {
        out.channels
            .push(format!("{} ({} samples)", c.name, c.clipped));
        let Some(rail) = c.unit.full_scale(accel, gyro) else {
            out.left += 1;
            continue;
        };
        if c.role.is_accel() {
            out.accel_at
                .extend(crate::analysis::declip::clipped_samples(&c.data, rail));
        }
        if !declip {
            out.left += 1;
            continue;
        }
        let d = crate::analysis::declip::declip(&mut c.data, rail, &filled);
        out.left += d.left;
        crate::analysis::declip::record(&c.name, d, log);
    }
    out
}

/// The index ranges `[start, end)` of the rows ingest filled (dropped rows).
fn filled_rows(rec: &Recording) -> Vec<(usize, usize)> {
    let (Some(&t0), Some(fs)) = (rec.time.first(), rec.timebase.sample_rate_hz) else {
        return Vec::new();
    };
    rec.timebase
        .gaps
        .iter()
        .map(|&(t, n)| {
            let a = ((t - t0) * fs).round().max(0.0) as usize;
            (a, a + n)
        })
        .collect()
}

/// Whether the results hold where the sensor clipped: the displacement
/// and alpha's oscillation when every span was de-clipped; the alpha bias
/// only when the accelerometer stayed off its rails in the rest and steady
/// windows (the bias is the tilt of the accelerometer's mean, which needs
/// a thousandth of g that a rebuilt peak does not give).
pub(super) fn reliability(
    clip: &Clipping,
    t: &[f64],
    timing: &Timing,
    log: &mut ProcessingLog,
) -> (bool, bool) {
    if clip.channels.is_empty() {
        return (true, true);
    }
    let inside = |w: (f64, f64)| {
        clip.accel_at
            .iter()
            .filter(|&&i| t[i] >= w.0 && t[i] <= w.1)
            .count()
    };
    let in_windows = inside(timing.rest) + inside(timing.steady);
    let which = clip.channels.join(", ");
    let reliable = clip.left == 0;
    if !reliable {
        log.warn("analyze", format!("RESULTS UNRELIABLE: the sensor clipped on {which} and {} span(s) stay on the rail; displacement and bias from clipped channels are wrong", clip.left));
    } else if in_windows > 0 {
        log.warn("analyze", format!("the sensor clipped on {which}: displacement and alpha's oscillation come from the de-clipped signal (docs/model.md §7.6), but the alpha bias is UNRELIABLE ({in_windows} accelerometer samples on the rail in the rest and steady windows; the bias needs the accelerometer's mean to a thousandth of g) and is left out of the tub-direction claim"));
    } else {
        log.warn("analyze", format!("the sensor clipped on {which} outside the rest and steady windows; de-clipped there (docs/model.md §7.6)"));
    }
    (reliable, reliable && in_windows == 0)
}

/// Whether the alpha bias's 95 % interval excludes zero: a bias whose
/// sign the log does not resolve says nothing about the tub's direction
/// and is left out of the claim (with a warning).
pub(super) fn sign_resolved(bias: Option<Bias>, log: &mut ProcessingLog) -> bool {
    let Some(b) = bias else { return true };
    let resolved = b.ci95_rad[0] > 0.0 || b.ci95_rad[1] < 0.0;
    if !resolved {
        log.warn("analyze", format!(
            "the alpha bias {:.3e} rad is UNRELIABLE: its 95 % interval [{:.3e}, {:.3e}] includes zero, so the log does not resolve its sign; it is left out of the tub-direction claim",
            b.value_rad, b.ci95_rad[0], b.ci95_rad[1]
        ));
    }
    resolved
}
