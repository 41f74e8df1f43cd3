//! The analyze report's figures, each as PNG and SVG:
//!
//! - `comparison_y`, `comparison_z`, `comparison_alpha`: the whole run,
//!   measured against the model seen like the log, with the scale set by
//!   the analysed span and the ends (where the zero-phase chain rings)
//!   greyed; a zoom on five revolutions of the steady window, with the
//!   model's own motion beside; the residual over the whole run;
//! - `orbit`: z against y in the steady window on equal axes, one
//!   synchronous-averaged revolution of each side over the faint cloud;
//! - `residual_spectrum`: the amplitude spectrum of measured minus
//!   simulated over the whole run, y and z;
//! - `order_track`: the 1× amplitude and phase against the tub speed,
//!   measured and simulated (Bode);
//! - `waterfall`: the measured spectrum of y against the tub speed, with
//!   the 1× and 2× lines and the model's natural frequencies;
//! - `tub_speed`: the tracked speed against the drive the model ran with;
//! - `theta`: the simulated element inclinations (Fig. 27).

use std::path::{Path, PathBuf};

use super::plots::{write_figure, write_grid, Heatmap, Panel, Series};
use crate::analysis::statistics::index_range;
use crate::analysis::Analysis;
use crate::error::Result;
use crate::model::excitation::Drive;

/// The figures' stems, in the order the report shows them.
pub const STEMS: [&str; 9] = [
    "comparison_y",
    "comparison_z",
    "comparison_alpha",
    "orbit",
    "order_track",
    "waterfall",
    "residual_spectrum",
    "tub_speed",
    "theta",
];

/// Write every figure of `a` into `dir`.
pub fn write_all(a: &Analysis, dir: &Path) -> Result<Vec<PathBuf>> {
    let drive = Drive::new(&a.params, a.direction.value.sign());
    let tub: Vec<(f64, f64)> = a
        .trajectory
        .t
        .iter()
        .map(|&t| {
            let (p, pd, _) = drive.motion(t);
            (p, pd.abs() * 60.0 / (2.0 * std::f64::consts::PI))
        })
        .collect();
    let mut files = Vec::new();
    for (j, name) in ["y", "z", "alpha"].iter().enumerate() {
        files.extend(comparison(a, dir, j, name)?);
    }
    files.extend(orbit(a, dir, &tub)?);
    files.extend(order_track(a, dir)?);
    files.extend(waterfall(a, dir, &tub)?);
    files.extend(residual_spectrum(a, dir)?);
    files.extend(tub_speed(a, dir, &tub)?);
    files.extend(theta(a, dir)?);
    Ok(files)
}

/// The comparison of each signal and the order track of `a`, into `dir`
/// (a calibration's before and after).
pub fn write_comparisons(a: &Analysis, dir: &Path) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for (j, name) in ["y", "z", "alpha"].iter().enumerate() {
        files.extend(comparison(a, dir, j, name)?);
    }
    files.extend(order_track(a, dir)?);
    Ok(files)
}

/// Label, unit and the paper's figure of signal `j`.
fn signal(j: usize) -> (&'static str, &'static str, &'static str) {
    [
        ("y", "m", "Figs. 21/25"),
        ("z", "m", "Figs. 20/24"),
        ("alpha", "rad", "Figs. 22/26"),
    ][j]
}

/// The spans where the chain rings: the log's ends up to the edge margin.
fn edges(a: &Analysis) -> Vec<(f64, f64)> {
    let (t0, t1) = (a.t[0], a.t[a.t.len() - 1]);
    let [w0, w1] = a.windows.whole;
    let margin = (a.steady.0 - t0).min(t1 - w1).max(0.0);
    vec![(t0, (t0 + margin).min(w0)), (w1, t1)]
}

fn comparison(a: &Analysis, dir: &Path, j: usize, name: &str) -> Result<Vec<PathBuf>> {
    let (label, unit, fig) = signal(j);
    let [w0, w1] = a.windows.whole;
    let (m, s) = (&a.measured[j], &a.simulated[j]);
    let mut whole = Panel::new(
        format!("{label}: measured against simulated, seen like the log ({fig})"),
        "t [s]",
        format!("{label} [{unit}]"),
    )
    .with(Series::new("measured", &a.t, m, 0))
    .with(Series::new("simulated", &a.t, s, 1));
    whole.grey = edges(a);
    whole.shade = Some((a.steady.0, a.steady.1, "steady window".into()));
    let (lo, hi) = super::plots::span_range(&a.t, m, w0, w1);
    let (slo, shi) = super::plots::span_range(&a.t, s, w0, w1);
    whole.y_range = Some((lo.min(slo), hi.max(shi)));
    let mid = 0.5 * (a.steady.0 + a.steady.1);
    let half = 2.5 / a.f1_hz.max(0.1);
    let (zl, zh) = index_range(&a.t, mid - half, mid + half);
    let zoom = Panel::new(
        format!("{label}: five revolutions of the steady window"),
        "t [s]",
        format!("{label} [{unit}]"),
    )
    .with(Series::new("measured", &a.t[zl..zh], &m[zl..zh], 0).width(2))
    .with(Series::new("simulated", &a.t[zl..zh], &s[zl..zh], 1).width(2))
    .with(Series::new(
        "model's own",
        &a.t[zl..zh],
        &a.model[j][zl..zh],
        2,
    ));
    let residual: Vec<f64> = m.iter().zip(s).map(|(x, y)| x - y).collect();
    let mut res = Panel::new(
        format!("{label}: residual, measured minus simulated"),
        "t [s]",
        format!("{label} [{unit}]"),
    )
    .with(Series::new("residual", &a.t, &residual, 3));
    res.grey = edges(a);
    res.y_range = Some(super::plots::span_range(&a.t, &residual, w0, w1));
    write_figure(dir, &format!("comparison_{name}"), &[whole, zoom, res])
}

/// One revolution of `y` and `z` averaged over the tub angle's 72 bins.
fn synchronous_average(y: &[f64], z: &[f64], p: &[f64]) -> (Vec<f64>, Vec<f64>) {
    const BINS: usize = 72;
    let mut acc = vec![(0.0, 0.0, 0usize); BINS];
    let tau = 2.0 * std::f64::consts::PI;
    for ((y, z), p) in y.iter().zip(z).zip(p) {
        let b = ((p.rem_euclid(tau) / tau * BINS as f64) as usize).min(BINS - 1);
        acc[b] = (acc[b].0 + y, acc[b].1 + z, acc[b].2 + 1);
    }
    let pts: Vec<(f64, f64)> = acc
        .iter()
        .filter(|a| a.2 > 0)
        .map(|a| (a.0 / a.2 as f64, a.1 / a.2 as f64))
        .collect();
    let mut ys: Vec<f64> = pts.iter().map(|p| p.0).collect();
    let mut zs: Vec<f64> = pts.iter().map(|p| p.1).collect();
    if let (Some(&y0), Some(&z0)) = (ys.first(), zs.first()) {
        ys.push(y0);
        zs.push(z0);
    }
    (ys, zs)
}

fn orbit(a: &Analysis, dir: &Path, tub: &[(f64, f64)]) -> Result<Vec<PathBuf>> {
    let (lo, hi) = index_range(&a.t, a.steady.0, a.steady.1);
    let p: Vec<f64> = tub[lo..hi].iter().map(|x| x.0).collect();
    let mut panels = Vec::new();
    for (side, j, series) in [("measured", 0, &a.measured), ("simulated", 1, &a.simulated)] {
        let (y, z) = (&series[0][lo..hi], &series[1][lo..hi]);
        let (ay, az) = synchronous_average(y, z, &p);
        let mut panel = Panel::new(
            format!("orbit, {side}, steady window (Fig. 23)"),
            "y [m]",
            "z [m]",
        )
        .with(Series::points(format!("{side} samples"), y, z, j).alpha(0.15))
        .with(Series::new("one revolution, averaged", &ay, &az, 5).width(2));
        panel.equal_axes = true;
        panels.push(panel);
    }
    write_grid(dir, "orbit", &panels, 2)
}

fn residual_spectrum(a: &Analysis, dir: &Path) -> Result<Vec<PathBuf>> {
    let fs = a.recording.timebase.sample_rate_hz.unwrap_or(1.0);
    let [w0, w1] = a.windows.whole;
    let (lo, hi) = index_range(&a.t, w0, w1);
    let w = crate::signal::spectrum::hann(hi - lo);
    let wm = w.iter().sum::<f64>() / w.len().max(1) as f64;
    let mut panels = Vec::new();
    for j in 0..2 {
        let (label, unit, _) = signal(j);
        let r: Vec<f64> = (lo..hi)
            .zip(&w)
            .map(|(i, w)| (a.measured[j][i] - a.simulated[j][i]) * w / wm)
            .collect();
        let (f, amp) = crate::signal::amplitude_spectrum(&r, fs);
        let keep = f.iter().position(|&x| x > 4.0 * a.f1_hz).unwrap_or(f.len());
        let mut p = Panel::new(
            format!("{label}: spectrum of the residual, whole run"),
            "f [Hz]",
            format!("amplitude [{unit}]"),
        )
        .with(Series::new(
            "measured minus simulated",
            &f[1..keep],
            &amp[1..keep],
            3,
        ))
        .with(Series::vline(format!("1x = {:.2} Hz", a.f1_hz), a.f1_hz, 2));
        p.log_y = true;
        panels.push(p);
    }
    write_figure(dir, "residual_spectrum", &panels)
}

fn order_track(a: &Analysis, dir: &Path) -> Result<Vec<PathBuf>> {
    let o = &a.order_track;
    let mut panels = Vec::new();
    for (j, tr) in [&o.y, &o.z, &o.alpha].iter().enumerate() {
        let (label, unit, _) = signal(j);
        let mut amp = Panel::new(
            format!("{label}: 1x amplitude against speed"),
            "tub speed [rpm]",
            format!("amplitude [{unit}]"),
        )
        .with(Series::new("measured", &o.speed_rpm, &tr.measured_amp, 0).width(2))
        .with(Series::new("simulated", &o.speed_rpm, &tr.simulated_amp, 1));
        amp.log_y = true;
        let deg = |v: &[f64]| -> Vec<f64> { v.iter().map(|x| x.to_degrees()).collect() };
        let phase = Panel::new(
            format!("{label}: 1x phase against speed"),
            "tub speed [rpm]",
            "phase [deg]",
        )
        .with(Series::new("measured", &o.speed_rpm, &deg(&tr.measured_phase_rad), 0).width(2))
        .with(Series::new(
            "simulated",
            &o.speed_rpm,
            &deg(&tr.simulated_phase_rad),
            1,
        ));
        panels.extend([amp, phase]);
    }
    write_grid(dir, "order_track", &panels, 2)
}

fn waterfall(a: &Analysis, dir: &Path, tub: &[(f64, f64)]) -> Result<Vec<PathBuf>> {
    let fs = a.recording.timebase.sample_rate_hz.unwrap_or(1.0);
    let (lo, hi) = index_range(&a.t, a.spin_start_s.value, a.windows.whole[1]);
    let nper = ((2.0 * fs) as usize).max(16);
    let sg = crate::signal::stft(&a.measured[0][lo..hi], fs, nper, (nper / 4).max(1), nper);
    let fmax = (4.0 * a.f1_hz).min(0.45 * fs);
    let rows = sg
        .freqs
        .iter()
        .position(|&f| f > fmax)
        .unwrap_or(sg.freqs.len());
    let mut cols: Vec<(f64, Vec<f64>)> = sg
        .times
        .iter()
        .zip(&sg.mags)
        .map(|(t, m)| {
            let i = (lo + (t * fs) as usize).min(tub.len() - 1);
            let db = m[..rows]
                .iter()
                .map(|v| 20.0 * v.max(1e-300).log10())
                .collect();
            (tub[i].1, db)
        })
        .collect();
    cols.sort_by(|x, y| x.0.total_cmp(&y.0));
    let rpm: Vec<f64> = cols.iter().map(|c| c.0).collect();
    let mut p = Panel::new(
        "measured y: spectrum against tub speed",
        "tub speed [rpm]",
        "f [Hz]",
    );
    let (r0, r1) = (
        rpm.first().copied().unwrap_or(0.0),
        rpm.last().copied().unwrap_or(1.0),
    );
    p = p
        .with(Series::new("1x", &[r0, r1], &[r0 / 60.0, r1 / 60.0], 1).width(2))
        .with(Series::new("2x", &[r0, r1], &[r0 / 30.0, r1 / 30.0], 3).width(2));
    let drum = crate::model::Drum::new(a.params, a.direction.value.sign());
    for m in crate::model::modes::modes(&drum)
        .modes
        .iter()
        .filter(|m| m.frequency_hz > 0.0)
    {
        p = p.with(Series::hline(
            format!("mode {:.2} Hz", m.frequency_hz),
            m.frequency_hz,
            5,
        ));
    }
    p.heatmap = Some(Heatmap {
        x: rpm,
        y: sg.freqs[..rows].to_vec(),
        z: cols.into_iter().map(|c| c.1).collect(),
        z_label: "dB re 1 m".into(),
    });
    p.heatmap_db = true;
    write_figure(dir, "waterfall", &[p])
}

fn tub_speed(a: &Analysis, dir: &Path, tub: &[(f64, f64)]) -> Result<Vec<PathBuf>> {
    let spun: Vec<(f64, f64)> = a
        .track
        .iter()
        .copied()
        .filter(|x| x.0 >= a.spin_start_s.value)
        .collect();
    let tt: Vec<f64> = spun.iter().map(|x| x.0).collect();
    let rpm: Vec<f64> = spun.iter().map(|x| x.1 * 60.0).collect();
    let model: Vec<f64> = tub.iter().map(|x| x.1).collect();
    let how = match &a.drive {
        Some(d) => format!(
            "the drive fitted: residual {:.1} rpm against the tracked speed",
            d.speed_residual_rpm
        ),
        None => "Eq. 48 as configured".to_string(),
    };
    let mut p = Panel::new(format!("tub speed ({how})"), "t [s]", "speed [rpm]")
        .with(Series::points(
            "tracked (dominant frequency, 2 s frames)",
            &tt,
            &rpm,
            0,
        ))
        .with(Series::new("the model's drive", &a.trajectory.t, &model, 1).width(2));
    p.shade = Some((a.steady.0, a.steady.1, "steady window".into()));
    write_figure(dir, "tub_speed", &[p])
}

fn theta(a: &Analysis, dir: &Path) -> Result<Vec<PathBuf>> {
    let mut th = Panel::new(
        "element inclination, simulated (Fig. 27)",
        "t [s]",
        "theta [deg]",
    );
    for i in 0..4 {
        let v: Vec<f64> = a
            .trajectory
            .elements
            .iter()
            .map(|e| e.theta[i].to_degrees())
            .collect();
        let name = ["spring 1", "spring 2", "damper 1", "damper 2"][i];
        th = th.with(Series::new(format!("theta{} ({name})", i + 1), &a.t, &v, i));
    }
    th.shade = Some((a.steady.0, a.steady.1, "steady window".into()));
    write_figure(dir, "theta", &[th])
}
