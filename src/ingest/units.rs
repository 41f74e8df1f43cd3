//! Units of the accelerometer and gyro channels, and clipping.
//!
//! Raw MPU6050 counts scale by the range (docs/model.md §6): ±2/4/8/16 g →
//! 16384/8192/4096/2048 LSB/g; ±250/500/1000/2000 °/s → 131/65.5/32.8/16.4
//! LSB/(°/s). Where the unit is not configured it is detected from the
//! gravity magnitude at rest (1 g in g, 9.81 in m/s², 16384/… in counts)
//! and reported as detected.

use rayon::prelude::*;

use super::roles::unit_hint;
use super::spec::{ColumnSpec, Role, TimeKind};
use super::{Channel, IngestOptions};
use crate::processing::ProcessingLog;
pub use crate::sensor::{
    accel_lsb_per_g, accel_range, gyro_lsb_per_dps, gyro_range, AccelUnit, GyroUnit, Unit,
    ACCEL_RANGES_G, G, GYRO_RANGES_DPS,
};

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The most samples a window of [`rest_magnitude`] spans: 1.3 s at 200 Hz,
/// so that the few seconds of rest before a long run's spin hold a whole
/// window.
const REST_WINDOW_MAX: usize = 256;

/// The magnitude at rest: the median over the steadiest stretch of the log
/// (the window, 1/50 of the log but 16 to [`REST_WINDOW_MAX`] samples,
/// whose magnitudes scatter least), so a long spin at 6 g does not hide the
/// 1 g of the rest.
fn rest_magnitude(mags: &[f64]) -> f64 {
    let n = mags.len();
    let w = (n / 50).clamp(16, REST_WINDOW_MAX);
    if n <= w {
        return median(mags.to_vec());
    }
    // Each window's spread on the pool; the first of the quietest wins.
    let starts: Vec<usize> = (0..=n - w).step_by(w / 2).collect();
    let rel: Vec<f64> = starts
        .par_iter()
        .map(|&start| {
            let win = &mags[start..start + w];
            let mean = win.iter().sum::<f64>() / w as f64;
            let var = win.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / w as f64;
            var.sqrt() / mean.abs().max(1e-300)
        })
        .collect();
    let mut best = (f64::INFINITY, 0usize);
    for (&r, &start) in rel.iter().zip(&starts) {
        if r < best.0 {
            best = (r, start);
        }
    }
    median(mags[best.1..best.1 + w].to_vec())
}

/// The accelerometer unit from the gravity magnitude at rest.
///
/// Candidates: g (1), m/s² (9.81), counts at ±2/4/8/16 g. The median
/// magnitude over unclipped rows is compared on a log scale; a match within
/// 30 % decides. With one axis there is no magnitude, and the unit is
/// assumed from the size of the values. Returns the unit and how it was
/// decided.
pub fn detect_accel_unit(axes: &[&[f64]], range_g: Option<f64>) -> (Unit, String) {
    // One axis has no gravity magnitude: |a| at rest is gravity's share
    // along it, which depends on how the sensor sits.
    let m = if axes.len() >= 2 {
        rest_magnitude(&magnitudes(axes))
    } else {
        f64::NAN
    };
    let integer = axes
        .iter()
        .all(|a| a.iter().take(2000).all(|x| x.fract() == 0.0));
    let mut cands: Vec<(Unit, f64)> = vec![(Unit::G, 1.0), (Unit::MPerS2, G)];
    for r in ACCEL_RANGES_G {
        if range_g.is_none_or(|rg| rg == r) {
            cands.push((Unit::AccelCounts { range_g: r }, accel_lsb_per_g(r)));
        }
    }
    if m.is_finite() && m > 0.0 {
        let best = cands
            .iter()
            .map(|(u, g)| (*u, (m / g).ln().abs()))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((u, err)) = best {
            if err < (1.3f64).ln() {
                return (
                    u,
                    format!(
                        "detected: gravity magnitude at rest {m:.4} in {}",
                        u.label()
                    ),
                );
            }
        }
    }
    // No gravity to go by (offsets removed, or one axis only).
    let peak = peak_abs(axes);
    let r = range_g.unwrap_or(2.0);
    let why = if axes.len() < 2 {
        "one axis only, so there is no gravity magnitude to go by".to_string()
    } else if m.is_finite() {
        format!("gravity magnitude {m:.3} matches no unit")
    } else {
        "every row is clipped, so gravity cannot be measured".to_string()
    };
    if peak > 100.0 || (integer && peak > 20.0) {
        (
            Unit::AccelCounts { range_g: r },
            format!(
                "assumed: values up to {peak:.0} look like raw counts, at ±{r} g{}; {why}",
                if range_g.is_some() {
                    " (configured)"
                } else {
                    " (the MPU6050 default; set the range if it differs)"
                },
            ),
        )
    } else if peak > 25.0 {
        (
            Unit::MPerS2,
            format!("assumed: values up to {peak:.1} look like m/s^2; {why}"),
        )
    } else {
        (
            Unit::G,
            format!("assumed: values up to {peak:.2} look like g; {why}"),
        )
    }
}

/// The magnitude `|a|` of each row whose axes are all inside the int16
/// range (a clipped row's magnitude is not gravity's).
fn magnitudes(axes: &[&[f64]]) -> Vec<f64> {
    let n = axes.first().map_or(0, |a| a.len());
    (0..n)
        .into_par_iter()
        .filter(|&i| axes.iter().all(|a| a[i].abs() < 32767.0))
        .map(|i| axes.iter().map(|a| a[i] * a[i]).sum::<f64>().sqrt())
        .collect()
}

/// The gyro unit: counts when the accelerometer is in counts (or the values
/// are large integers), rad/s beside m/s² (SI loggers), else °/s.
pub fn detect_gyro_unit(axes: &[&[f64]], accel: Option<Unit>, range_dps: f64) -> (Unit, String) {
    let peak = peak_abs(axes);
    let integer = axes
        .iter()
        .all(|a| a.iter().take(2000).all(|x| x.fract() == 0.0));
    match accel {
        Some(Unit::AccelCounts { .. }) => (
            Unit::GyroCounts { range_dps },
            format!("assumed: raw counts like the accelerometer, at ±{range_dps} °/s"),
        ),
        _ if integer && peak > 2000.0 => (
            Unit::GyroCounts { range_dps },
            format!(
                "assumed: integer values up to {peak:.0} look like raw counts, at ±{range_dps} °/s"
            ),
        ),
        Some(Unit::MPerS2) if peak < 35.0 => (
            Unit::RadPerS,
            "assumed: rad/s, as beside an accelerometer in m/s^2 (SI)".into(),
        ),
        _ => (
            Unit::DegPerS,
            "assumed: deg/s, as beside an accelerometer in g".into(),
        ),
    }
}

/// Count samples at full scale: at or beyond 99.9 % of it.
pub fn count_clipped(data: &[f64], full_scale: f64) -> usize {
    let lim = full_scale * 0.999;
    data.par_iter().filter(|x| x.abs() >= lim).count()
}

/// The largest |x| over `axes` (0 where there is none; NaN is passed
/// over), read on the pool: a maximum is the same in any order.
fn peak_abs(axes: &[&[f64]]) -> f64 {
    axes.iter()
        .map(|a| a.par_iter().map(|x| x.abs()).reduce(|| 0.0, f64::max))
        .fold(0.0, f64::max)
}

/// For data in g or m/s² with an unknown range: the range at whose full
/// scale a plateau of repeated extreme values sits, if any.
fn detect_range_from_plateau(data: &[f64], unit: Unit) -> Option<f64> {
    let scale = match unit {
        Unit::G => 1.0,
        Unit::MPerS2 => G,
        _ => return None,
    };
    let peak = peak_abs(&[data]);
    for r in ACCEL_RANGES_G {
        let fs = r * scale;
        if (peak - fs).abs() <= 0.002 * fs && count_clipped(data, fs) >= 3 {
            return Some(r);
        }
    }
    None
}

/// A unit and how it was decided.
#[derive(Clone)]
struct UnitChoice {
    unit: Unit,
    /// `configured`, `from the header`, `detected: ...` or `assumed: ...`.
    source: String,
}

impl UnitChoice {
    /// The unit `unit`, decided as `source` says.
    fn new(unit: Unit, source: impl Into<String>) -> Self {
        Self {
            unit,
            source: source.into(),
        }
    }
    /// A detector's `(unit, how)` answer.
    fn detected((unit, source): (Unit, String)) -> Self {
        Self { unit, source }
    }
}

/// Give each column its unit and build the channels.
pub fn assign_units(
    cols: &[ColumnSpec],
    data: Vec<Vec<f64>>,
    opts: &IngestOptions,
    log: &mut ProcessingLog,
) -> Vec<Channel> {
    let accel_idx: Vec<usize> = (0..cols.len())
        .filter(|&i| cols[i].role.is_accel())
        .collect();
    let gyro_idx: Vec<usize> = (0..cols.len())
        .filter(|&i| cols[i].role.is_gyro())
        .collect();
    let accel_unit = choose_accel_unit(cols, &data, &accel_idx, opts);
    let gyro_range = opts.gyro_range_dps.unwrap_or(250.0);
    let gyro_unit = choose_gyro_unit(cols, &data, &gyro_idx, accel_unit.as_ref(), opts);
    if let Some(UnitChoice {
        unit: u,
        source: src,
    }) = &accel_unit
    {
        log.detect(
            "ingest",
            format!("accelerometer unit {} ({src})", u.label()),
        );
    }
    if let Some(choice) = &accel_unit {
        check_gravity(&data, &accel_idx, choice, log);
    }
    if let Some(UnitChoice {
        unit: u,
        source: src,
    }) = &gyro_unit
    {
        log.detect("ingest", format!("gyro unit {} ({src})", u.label()));
    }
    // The accelerometer range, for clipping in g or m/s².
    let accel_range = opts
        .accel_range_g
        .or_else(|| accel_range_of(&data, &accel_idx, accel_unit.as_ref(), log));
    let mut out = Vec::new();
    for (c, d) in cols.iter().zip(data) {
        if matches!(c.role, Role::Time(_) | Role::Text) {
            continue;
        }
        let UnitChoice { unit, source } = if c.role.is_accel() {
            accel_unit
                .clone()
                .unwrap_or(UnitChoice::new(Unit::Unknown, String::new()))
        } else if c.role.is_gyro() {
            gyro_unit
                .clone()
                .unwrap_or(UnitChoice::new(Unit::Unknown, String::new()))
        } else if c.role == Role::Temperature {
            UnitChoice::new(Unit::Celsius, "assumed")
        } else {
            UnitChoice::new(Unit::Unknown, String::new())
        };
        let clipped = clipped_samples(c.role, &d, unit, accel_range, gyro_range, opts);
        out.push(Channel {
            name: c.name.clone(),
            role: c.role,
            unit,
            unit_source: source,
            data: d,
            clipped,
        });
    }
    out
}

/// Warn where gravity at rest, read in the accelerometer unit `choice`
/// (configured, from the header, or assumed), is not 1 g within 30 %: mg
/// read as counts, m/s² labelled g, counts at another range. A unit
/// detected from gravity agrees by construction; a log with gravity taken
/// out (below 0.03 g at rest) has nothing to check against.
fn check_gravity(
    data: &[Vec<f64>],
    accel_idx: &[usize],
    choice: &UnitChoice,
    log: &mut ProcessingLog,
) {
    if accel_idx.len() < 2 || choice.source.starts_with("detected") {
        return;
    }
    let axes: Vec<&[f64]> = accel_idx.iter().map(|&i| data[i].as_slice()).collect();
    let g = rest_magnitude(&magnitudes(&axes)) * choice.unit.to_si_factor() / G;
    if !g.is_finite() || g < 0.03 || g.ln().abs() < 1.3f64.ln() {
        return;
    }
    let cause = if g < 0.3 {
        "either gravity was taken out of the log or the unit or the range is wrong"
    } else {
        "the unit or the range is likely wrong"
    };
    log.warn(
        "ingest",
        format!(
            "the accelerometer reads {g:.3} g at rest in {} ({}), not 1 g: {cause} (mg, m/s^2 taken for g, or counts at another range); set them in the config if so",
            choice.unit.label(),
            choice.source
        ),
    );
}

/// The first unit written in the header of the columns `idx`.
fn header_unit(cols: &[ColumnSpec], idx: &[usize]) -> Option<String> {
    idx.iter().find_map(|&i| unit_hint(&cols[i].name))
}

/// The accelerometer unit of the columns `accel_idx`: configured, from the
/// header, or detected from gravity; `None` without accelerometer columns.
fn choose_accel_unit(
    cols: &[ColumnSpec],
    data: &[Vec<f64>],
    accel_idx: &[usize],
    opts: &IngestOptions,
) -> Option<UnitChoice> {
    if accel_idx.is_empty() {
        None
    } else if let Some(u) = opts.accel_unit {
        Some(UnitChoice::new(u, "configured"))
    } else if let Some(u) = header_unit(cols, accel_idx)
        .and_then(|h| Unit::parse_accel(&h, opts.accel_range_g.unwrap_or(2.0)))
    {
        Some(UnitChoice::new(u, "from the header"))
    } else {
        let axes: Vec<&[f64]> = accel_idx.iter().map(|&i| data[i].as_slice()).collect();
        Some(UnitChoice::detected(detect_accel_unit(
            &axes,
            opts.accel_range_g,
        )))
    }
}

/// The gyro unit of the columns `gyro_idx`: configured, from the header,
/// or detected (beside the accelerometer's `accel_unit`); `None` without
/// gyro columns.
fn choose_gyro_unit(
    cols: &[ColumnSpec],
    data: &[Vec<f64>],
    gyro_idx: &[usize],
    accel_unit: Option<&UnitChoice>,
    opts: &IngestOptions,
) -> Option<UnitChoice> {
    let gyro_range = opts.gyro_range_dps.unwrap_or(250.0);
    if gyro_idx.is_empty() {
        None
    } else if let Some(u) = opts.gyro_unit {
        Some(UnitChoice::new(u, "configured"))
    } else if let Some(u) =
        header_unit(cols, gyro_idx).and_then(|h| Unit::parse_gyro(&h, gyro_range))
    {
        Some(UnitChoice::new(u, "from the header"))
    } else {
        let axes: Vec<&[f64]> = gyro_idx.iter().map(|&i| data[i].as_slice()).collect();
        Some(UnitChoice::detected(detect_gyro_unit(
            &axes,
            accel_unit.map(|u| u.unit),
            gyro_range,
        )))
    }
}

/// The accelerometer range when not configured: the one of raw counts, or
/// the full scale where samples in g or m/s² plateau (reported).
fn accel_range_of(
    data: &[Vec<f64>],
    accel_idx: &[usize],
    accel_unit: Option<&UnitChoice>,
    log: &mut ProcessingLog,
) -> Option<f64> {
    match accel_unit {
        Some(&UnitChoice {
            unit: Unit::AccelCounts { range_g },
            ..
        }) => Some(range_g),
        Some(&UnitChoice { unit: u, .. }) => {
            let r = accel_idx
                .iter()
                .find_map(|&i| detect_range_from_plateau(&data[i], u));
            if let Some(r) = r {
                log.detect(
                    "ingest",
                    format!("accelerometer range ±{r} g (samples sit at that full scale)"),
                );
            }
            r
        }
        None => None,
    }
}

/// Samples of channel `d` (role `role`, in `unit`) at the sensor's full
/// scale: by the range where known, else at the int16 limits (accel).
fn clipped_samples(
    role: Role,
    d: &[f64],
    unit: Unit,
    accel_range: Option<f64>,
    gyro_range: f64,
    opts: &IngestOptions,
) -> usize {
    if role.is_accel() {
        match accel_range.and_then(|r| unit.full_scale(r, gyro_range)) {
            Some(fs) => count_clipped(d, fs),
            None => d
                .iter()
                .filter(|x| **x >= 32767.0 || **x <= -32768.0)
                .count(),
        }
    } else if role.is_gyro() {
        match unit {
            Unit::GyroCounts { .. } => count_clipped(d, 32767.0),
            _ if opts.gyro_range_dps.is_some() => unit
                .full_scale(2.0, gyro_range)
                .map_or(0, |fs| count_clipped(d, fs)),
            _ => 0,
        }
    } else {
        0
    }
}

/// Unit of a clock column.
pub fn time_unit(kind: TimeKind) -> Unit {
    match kind {
        TimeKind::Millis => Unit::Millis,
        TimeKind::Micros => Unit::Micros,
        _ => Unit::Seconds,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_long_spin_after_a_short_rest_keeps_the_rests_gravity() {
        // 8 s of rest at 200 Hz, then 15 min of a 3 g vibration at 17.5 Hz,
        // in ±8 g counts (4096 a g): 1/50 of this log is 18 s, longer than
        // the rest, so a window that long never lies within it.
        let (rest, n) = (1600, 1600 + 180_000);
        let noise = |i: usize| (i * 7919 % 41) as f64 - 20.0;
        let spin = |i: usize, phase: f64| {
            let t = (i - rest) as f64 / 200.0;
            3.0 * 4096.0 * (2.0 * std::f64::consts::PI * 17.5 * t + phase).sin()
        };
        let x: Vec<f64> = (0..n)
            .map(|i| if i < rest { noise(i) } else { spin(i, 0.0) })
            .collect();
        let y: Vec<f64> = (0..n)
            .map(|i| 4096.0 + if i < rest { noise(i + 3) } else { spin(i, 1.5) })
            .collect();
        let z: Vec<f64> = (0..n).map(|i| noise(i + 5)).collect();
        let (unit, how) = detect_accel_unit(&[&x, &y, &z], None);
        assert_eq!(unit, Unit::AccelCounts { range_g: 8.0 }, "{how}");
    }

    #[test]
    fn gravity_detection() {
        let x = vec![0.0; 50];
        let y = vec![16384.0; 50];
        let z = vec![10.0; 50];
        assert_eq!(
            detect_accel_unit(&[&x, &y, &z], None).0,
            Unit::AccelCounts { range_g: 2.0 }
        );
        let y = vec![9.8; 50];
        assert_eq!(
            detect_accel_unit(
                &[&x, &y, &z[..]].map(|a| if a[0] == 10.0 { &x[..] } else { a }),
                None
            )
            .0,
            Unit::MPerS2
        );
        let y = vec![1.01; 50];
        assert_eq!(detect_accel_unit(&[&x, &y, &x], None).0, Unit::G);
        let y = vec![4096.0; 50];
        assert_eq!(
            detect_accel_unit(&[&x, &y, &x], None).0,
            Unit::AccelCounts { range_g: 8.0 }
        );
    }

    #[test]
    fn one_axis_is_assumed_from_its_size_and_says_why() {
        // 1 g along the one axis: no magnitude to match, so the unit is
        // assumed from the values, and the reason is the single axis.
        let y = vec![1.01; 50];
        let (unit, why) = detect_accel_unit(&[&y], None);
        assert_eq!(unit, Unit::G);
        assert_eq!(
            why,
            "assumed: values up to 1.01 look like g; one axis only, so there is no gravity magnitude to go by"
        );
        let y = vec![16384.0; 50];
        assert_eq!(
            detect_accel_unit(&[&y], None).0,
            Unit::AccelCounts { range_g: 2.0 }
        );
    }

    #[test]
    fn scale_factors() {
        assert!((Unit::AccelCounts { range_g: 2.0 }.to_si_factor() * 16384.0 - G).abs() < 1e-12);
        assert!(
            (Unit::GyroCounts { range_dps: 250.0 }.to_si_factor() * 131.0 - 1f64.to_radians())
                .abs()
                < 1e-15
        );
    }
}
