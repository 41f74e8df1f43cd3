//! Roles of a headerless log's columns from evidence in the data, not from
//! their position (docs/model.md §7.1). After the clock and the flags
//! ([`assign`](mod@super::assign)), each remaining column is judged against the
//! quietest stretch of the log (its rest):
//!
//! - a column equal to the magnitude `√(a²+b²+c²)` of three others is
//!   derived, and those three are the accelerometer;
//! - else the accelerometer is the run of three adjacent columns whose
//!   magnitude at rest (or over a log that never rests) is within 30 % of
//!   gravity (1 g, 9.81 m/s², or the counts of a range), and where two runs
//!   fit, the one followed by three columns that sit near zero at rest (a
//!   gyro);
//! - the gyro is the three columns after the accelerometer when each sits
//!   near zero at rest (within five of its own standard deviations there,
//!   or a twentieth of its range over the log);
//! - a near-constant column in the range of a temperature (5 to 85 °C, its
//!   range over the log under a quarter of its level) is a temperature.
//!
//! Where the evidence does not single out the accelerometer, ingest refuses
//! rather than guess, and names the override.

use crate::ingest::spec::{ColumnSpec, Role};
use crate::sensor::{accel_lsb_per_g, ACCEL_RANGES_G, G};

/// A column left for the sensor axes, with its values.
pub(super) struct FreeColumn {
    /// Index into the column specs.
    pub col: usize,
    /// Its numeric values (NaN where not a number).
    pub values: Vec<f64>,
}

/// A column's statistics: at rest and over the log.
#[derive(Debug, Clone, Copy)]
struct Stats {
    /// Median at rest.
    rest: f64,
    /// Standard deviation at rest.
    rest_sd: f64,
    /// p99 − p1 over the log.
    range: f64,
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

fn sd(v: &[f64]) -> f64 {
    let m = v.iter().sum::<f64>() / v.len() as f64;
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len() as f64).sqrt()
}

/// The rows `[lo, hi)` of the quietest stretch: the window of `n/5` rows (at
/// most 200) where the columns' variances, each relative to its variance
/// over the log, sum least.
fn rest_rows(free: &[FreeColumn]) -> (usize, usize) {
    let n = free.first().map_or(0, |f| f.values.len());
    let len = (n / 5).clamp(2.min(n), 200);
    if n == 0 || len == 0 {
        return (0, n);
    }
    let total: Vec<f64> = free
        .iter()
        .map(|f| sd(&finite(&f.values)).powi(2).max(1e-300))
        .collect();
    (0..=n - len)
        .step_by((len / 2).max(1))
        .map(|lo| {
            let q: f64 = free
                .iter()
                .zip(&total)
                .map(|(f, t)| sd(&finite(&f.values[lo..lo + len])).powi(2) / t)
                .sum();
            (lo, q)
        })
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map_or((0, n), |(lo, _)| (lo, lo + len))
}

fn finite(v: &[f64]) -> Vec<f64> {
    v.iter().copied().filter(|x| x.is_finite()).collect()
}

fn stats(f: &FreeColumn, (lo, hi): (usize, usize)) -> Stats {
    let mut rest = finite(&f.values[lo..hi]);
    let mut all = finite(&f.values);
    all.sort_by(f64::total_cmp);
    let p = |q: f64| {
        all.get(((all.len().max(1) - 1) as f64 * q) as usize)
            .copied()
            .unwrap_or(f64::NAN)
    };
    let range = p(0.99) - p(0.01);
    Stats {
        rest_sd: sd(&rest),
        rest: median(&mut rest),
        range,
    }
}

/// Whether a column sits near zero at rest: within five of its standard
/// deviations there, or a twentieth of its range over the log.
fn near_zero(s: &Stats) -> bool {
    s.rest.abs() <= (5.0 * s.rest_sd).max(0.05 * s.range)
}

/// Whether a column looks like a temperature in °C: between 5 and 85 (a
/// lab, or the sensor's die), away from zero, and near-constant (its range
/// over the log under a quarter of its level and under 10).
fn temperature(s: &Stats) -> bool {
    (5.0..85.0).contains(&s.rest) && !near_zero(s) && s.range < (0.25 * s.rest).min(10.0)
}

/// How far column `d` is from the magnitude of the columns `t`: the
/// median relative difference over the first 4000 rows, where it is under
/// 1 % (and there are eight rows or more) and the magnitude follows `d`'s
/// variation, not just its level (the difference's standard deviation
/// under a quarter of `d`'s); else `None`. With gravity along one axis,
/// any column near 1 g is within 1 % of the magnitude of three columns
/// that hold gravity; only the logger's own magnitude moves with them.
fn derived(d: &[f64], t: [&[f64]; 3]) -> Option<f64> {
    let (mut rel, mut diff, mut own) = (Vec::new(), Vec::new(), Vec::new());
    for i in 0..d.len().min(4000) {
        let m = (t[0][i].powi(2) + t[1][i].powi(2) + t[2][i].powi(2)).sqrt();
        if d[i].is_finite() && m.is_finite() && m > 0.0 {
            rel.push((d[i] - m).abs() / m);
            diff.push(d[i] - m);
            own.push(d[i]);
        }
    }
    let e = median(&mut rel);
    (rel.len() >= 8 && e < 0.01 && sd(&diff) <= 0.25 * sd(&own)).then_some(e)
}

/// Rows of a log at which every candidate magnitude column is first
/// sought.
const PROBES: usize = 5;

/// The column `d` of `free` that is the magnitude of three others `[a, b,
/// c]` ([`derived`]) most closely (the first by `d`, then by the three,
/// of equals). Each three's
/// magnitude at up to [`PROBES`] rows spread over the log (where every
/// column is finite) is looked up among the columns' values there, sorted
/// once; only a column within 1 % of it at three or more of those rows is
/// checked in full, and kept where no axis of the three [`exceeds`] it.
/// So the search costs the triples, not the triples times
/// the columns times the rows: a column that is a magnitude matches at
/// nearly every row, and one that is not at few.
fn magnitude_column(free: &[FreeColumn]) -> Option<(usize, [usize; 3])> {
    let n = free.first()?.values.len();
    let whole: Vec<usize> = (0..n)
        .filter(|&i| free.iter().all(|f| f.values[i].is_finite()))
        .collect();
    let mut probes: Vec<usize> = (0..PROBES)
        .filter_map(|p| whole.get(p * whole.len() / PROBES).copied())
        .collect();
    probes.dedup();
    let need = probes.len().min(3);
    if free.len() < 4 || need == 0 {
        return None;
    }
    let sorted: Vec<Vec<(f64, usize)>> = probes
        .iter()
        .map(|&r| {
            let mut v: Vec<(f64, usize)> = free.iter().map(|f| f.values[r]).zip(0..).collect();
            v.sort_by(|x, y| x.0.total_cmp(&y.0));
            v
        })
        .collect();
    let mut found: Vec<(usize, [usize; 3])> = Vec::new();
    let mut hits = Vec::new();
    let w = free.len();
    for a in 0..w {
        for b in a + 1..w {
            for c in b + 1..w {
                hits.clear();
                for (&r, by_value) in probes.iter().zip(&sorted) {
                    let m = [a, b, c]
                        .iter()
                        .map(|&j| free[j].values[r].powi(2))
                        .sum::<f64>()
                        .sqrt();
                    if m <= 0.0 || !m.is_finite() {
                        continue;
                    }
                    let lo = by_value.partition_point(|x| x.0 <= 0.99 * m);
                    let hi = by_value.partition_point(|x| x.0 < 1.01 * m);
                    hits.extend(by_value[lo..hi].iter().map(|x| x.1));
                }
                hits.sort_unstable();
                for run in hits.chunk_by(|x, y| x == y) {
                    let d = run[0];
                    if run.len() >= need && ![a, b, c].contains(&d) {
                        found.push((d, [a, b, c]));
                    }
                }
            }
        }
    }
    found.sort_unstable();
    let error = |&(d, t): &(usize, [usize; 3])| {
        let axes = t.map(|j| free[j].values.as_slice());
        let e = derived(&free[d].values, axes)?;
        axes.iter()
            .all(|x| !exceeds(x, &free[d].values))
            .then_some(e)
    };
    // The closest match, the first of equals: with gravity along one axis,
    // a small column in place of a small axis stays within 1 %, where the
    // logger's own magnitude is as close as its digits.
    found
        .iter()
        .filter_map(|c| error(c).map(|e| (e, *c)))
        .min_by(|x, y| x.0.total_cmp(&y.0))
        .map(|(_, c)| c)
}

/// Whether `x` is larger in size than `d` at more rows than it is
/// smaller. With gravity along one axis, that axis is within 1 % of the
/// magnitude, and the magnitude of the other two and it passes for that
/// axis: of the two readings, the magnitude is the column that is never
/// below an axis.
fn exceeds(x: &[f64], d: &[f64]) -> bool {
    let (over, under) = x.iter().zip(d).fold((0usize, 0usize), |(o, u), (x, d)| {
        (o + usize::from(x.abs() > *d), u + usize::from(x.abs() < *d))
    });
    over > under
}

/// The gravity error of the magnitude of three columns: |ln| of the ratio
/// of its median, at rest or over the log (a log that never rests), to the
/// nearest gravity value.
fn gravity_error(f: [&FreeColumn; 3], rest: (usize, usize)) -> f64 {
    let n = f[0].values.len();
    let counts = ACCEL_RANGES_G.map(accel_lsb_per_g);
    [rest, (0, n)]
        .iter()
        .map(|&(lo, hi)| {
            let mut mags: Vec<f64> = (lo..hi)
                .map(|i| (0..3).map(|j| f[j].values[i].powi(2)).sum::<f64>().sqrt())
                .filter(|m| m.is_finite())
                .collect();
            let m = median(&mut mags);
            [1.0, G, counts[0], counts[1], counts[2], counts[3]]
                .iter()
                .map(|g| (m / g).ln().abs())
                .fold(f64::INFINITY, f64::min)
        })
        .filter(|e| e.is_finite())
        .fold(f64::INFINITY, f64::min)
}

/// What the evidence made of the free columns: the roles given, and what
/// was found, for the log.
pub(super) struct Found {
    /// `(column spec index, role, why)`.
    pub roles: Vec<(usize, Role, String)>,
    /// What the evidence left undecided.
    pub notes: Vec<String>,
}

/// The accelerometer among the free columns (positions into `free`), and
/// why; `Err` with the reason when the evidence does not single it out.
fn accelerometer(
    free: &[FreeColumn],
    st: &[Stats],
    rest: (usize, usize),
    skip: &[bool],
) -> Result<([usize; 3], String), String> {
    let open: Vec<usize> = (0..free.len()).filter(|&i| !skip[i]).collect();
    if open.len() == 3 {
        return Ok(([open[0], open[1], open[2]], "the only three columns".into()));
    }
    let runs: Vec<(usize, f64)> = open
        .windows(3)
        .filter(|w| w[2] == w[0] + 2)
        .map(|w| {
            (
                w[0],
                gravity_error([&free[w[0]], &free[w[0] + 1], &free[w[0] + 2]], rest),
            )
        })
        .filter(|(_, e)| *e < 1.3f64.ln())
        .collect();
    let gyro_after =
        |s: usize| (s + 3..s + 6).all(|j| j < free.len() && !skip[j] && near_zero(&st[j]));
    let with_gyro: Vec<&(usize, f64)> = runs.iter().filter(|(s, _)| gyro_after(*s)).collect();
    let triple = |s: usize| [s, s + 1, s + 2];
    match (runs.len(), with_gyro.len()) {
        (1, _) => Ok((triple(runs[0].0), "gravity magnitude at rest".into())),
        (_, 1) => Ok((triple(with_gyro[0].0), "gravity magnitude at rest, three near-zero columns after it".into())),
        (0, _) => Err("no three adjacent columns have gravity's magnitude at rest".into()),
        _ => Err(format!(
            "{} runs of three columns have gravity's magnitude at rest, and none alone is followed by a gyro that sits near zero",
            runs.len()
        )),
    }
}

/// The most free columns whose roles the evidence is asked for: a sensor
/// log holds a handful, and the search over triples grows as the cube of
/// their number.
pub const MAX_FREE_COLUMNS: usize = 64;

/// The roles of the free columns of a headerless log from the evidence;
/// `Err` with the reason where the accelerometer cannot be told.
pub(super) fn assign(free: &[FreeColumn], cols: &[ColumnSpec]) -> Result<Found, String> {
    if free.len() > MAX_FREE_COLUMNS {
        return Err(format!(
            "{} columns of values, more than the {MAX_FREE_COLUMNS} whose roles the data can \
             tell apart",
            free.len()
        ));
    }
    let rest = rest_rows(free);
    let st: Vec<Stats> = free.iter().map(|f| stats(f, rest)).collect();
    let mut skip = vec![false; free.len()];
    let mut roles = Vec::new();
    let mut accel = None;
    if let Some((d, [a, b, c])) = magnitude_column(free) {
        let names = [a, b, c].map(|i| cols[free[i].col].name.clone()).join(", ");
        roles.push((
            free[d].col,
            Role::Other,
            format!("derived: the magnitude of {names}"),
        ));
        skip[d] = true;
        accel = Some((
            [a, b, c],
            format!("{names} have {} as their magnitude", cols[free[d].col].name),
        ));
    }
    let (axes, why) = match accel {
        Some(a) => a,
        None => accelerometer(free, &st, rest, &skip)?,
    };
    for (j, &i) in axes.iter().enumerate() {
        roles.push((free[i].col, Role::SENSOR_AXES[j], why.clone()));
        skip[i] = true;
    }
    for i in 0..free.len() {
        if !skip[i] && temperature(&st[i]) {
            roles.push((
                free[i].col,
                Role::Temperature,
                format!("near-constant {:.2} at rest", st[i].rest),
            ));
            skip[i] = true;
        }
    }
    let after: Vec<usize> = (axes[2] + 1..free.len())
        .filter(|&i| !skip[i])
        .take(3)
        .collect();
    let mut notes = Vec::new();
    if after.len() == 3 && after.iter().all(|&i| near_zero(&st[i])) {
        for (j, &i) in after.iter().enumerate() {
            roles.push((
                free[i].col,
                Role::SENSOR_AXES[3 + j],
                "near zero at rest, after the accelerometer".into(),
            ));
        }
    } else if after.len() == 3 {
        let names: Vec<&str> = after
            .iter()
            .map(|&i| cols[free[i].col].name.as_str())
            .collect();
        notes.push(format!("{} follow the accelerometer but do not all sit near zero at rest, so they are not taken for a gyro", names.join(", ")));
    }
    Ok(Found { roles, notes })
}
