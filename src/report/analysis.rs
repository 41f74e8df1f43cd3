//! The analyze report: `metrics.json`, `measured.csv`, `simulated.csv`, the
//! plots (PNG and SVG) and one self-contained `report.html`, all written
//! into a temporary directory that is renamed into place, so a failure
//! never leaves a mixed report.

use std::path::{Path, PathBuf};

use super::plots::{write_figure, Panel, Series};
use crate::analysis::Analysis;
use crate::error::{Error, Result};

fn io(path: &Path) -> impl Fn(std::io::Error) -> Error + '_ {
    move |source| Error::Output {
        path: path.to_path_buf(),
        source,
    }
}

/// Write the report of `a` into `out` (replacing it whole).
pub fn write_report(a: &Analysis, out: &Path) -> Result<Vec<PathBuf>> {
    let parent = out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(parent).map_err(io(parent))?;
    let name = out
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "report".into());
    let tmp = parent.join(format!(".{name}.tmp-{}", std::process::id()));
    if tmp.exists() {
        std::fs::remove_dir_all(&tmp).map_err(io(&tmp))?;
    }
    std::fs::create_dir_all(&tmp).map_err(io(&tmp))?;
    let res = write_into(a, &tmp);
    if let Err(e) = res {
        let _ = std::fs::remove_dir_all(&tmp);
        return Err(e);
    }
    // Swap in: the old report (if any) is moved aside, then removed.
    let old = parent.join(format!(".{name}.old-{}", std::process::id()));
    if out.exists() {
        std::fs::rename(out, &old).map_err(io(out))?;
    }
    std::fs::rename(&tmp, out).map_err(io(out))?;
    if old.exists() {
        let _ = std::fs::remove_dir_all(&old);
    }
    let mut files: Vec<PathBuf> = std::fs::read_dir(out)
        .map_err(io(out))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    files.sort();
    Ok(files)
}

/// `reports/<stem>` for a log.
pub fn default_report_dir(log: &Path) -> PathBuf {
    let stem = log
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "run".into());
    PathBuf::from("reports").join(stem)
}

/// Analyze a log and write its report directory atomically.
pub fn analyze_to_dir(
    log: &Path,
    opts: &crate::analysis::AnalyzeOptions,
    out: &Path,
) -> Result<(crate::analysis::Analysis, Vec<PathBuf>)> {
    let a = crate::analysis::analyze(log, opts)?;
    let files = write_report(&a, out)?;
    Ok((a, files))
}

/// The terminal summary of an analysis.
pub fn summary_text(a: &crate::analysis::Analysis) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{}: {} samples at {:.3} Hz",
        a.input.display(),
        a.t.len(),
        a.recording.timebase.sample_rate_hz.unwrap_or(0.0)
    );
    let _ = writeln!(
        s,
        "tub {} ({}), orbit {}; {:.1} rpm ({}); steady window {:.2}-{:.2} s",
        a.direction.value.name(),
        a.direction.source,
        a.orbit.0.name(),
        a.speed_rpm.value,
        a.speed_rpm.source,
        a.steady.0,
        a.steady.1
    );
    let _ = writeln!(
        s,
        "{:<6} {:>12} {:>12} {:>7} {:>7} {:>7}",
        "", "RMS meas", "RMS sim", "ratio", "NRMSE", "corr"
    );
    for (j, n) in ["y", "z", "alpha"].iter().enumerate() {
        let c = &a.comparison[j];
        let _ = writeln!(
            s,
            "{n:<6} {:>12.4e} {:>12.4e} {:>7.3} {:>7.3} {:>7.3}",
            c.rms_measured, c.rms_simulated, c.rms_ratio, c.nrmse, c.correlation
        );
    }
    match a.bias {
        Some(b) => {
            let _ = writeln!(
                s,
                "alpha bias: measured {:.4e} rad [{:.4e}, {:.4e}], simulated {:.4e} rad",
                b.value_rad, b.ci95_rad[0], b.ci95_rad[1], a.bias_simulated
            );
        }
        None => {
            let _ = writeln!(s, "alpha bias: not measured");
        }
    }
    for w in a.log.warnings() {
        let _ = writeln!(s, "  ! {w}");
    }
    s
}

fn write_into(a: &Analysis, dir: &Path) -> Result<()> {
    let json =
        serde_json::to_string_pretty(&a.metrics()).map_err(|e| Error::Internal(e.to_string()))?;
    crate::output::write_atomic(&dir.join("metrics.json"), |w| writeln!(w, "{json}"))?;
    let [my, mz, ma] = &a.measured;
    let [sy, sz, sa] = &a.simulated;
    crate::output::write_csv(
        &dir.join("measured.csv"),
        &["t", "y", "z", "alpha"],
        &[&a.t, my, mz, ma],
    )?;
    crate::output::write_csv(
        &dir.join("simulated.csv"),
        &["t", "y", "z", "alpha"],
        &[&a.t, sy, sz, sa],
    )?;
    let [ny, nz, na] = &a.model;
    crate::output::write_csv(
        &dir.join("model.csv"),
        &["t", "y", "z", "alpha"],
        &[&a.t, ny, nz, na],
    )?;
    let shade = Some((a.steady.0, a.steady.1, "steady window".to_string()));
    let lag = |j: usize| a.comparison[j].lag_s;
    let mut panels = Vec::new();
    for (j, (label, unit, fig)) in [
        ("y", "m", "Figs. 21/25"),
        ("z", "m", "Figs. 20/24"),
        ("alpha", "rad", "Figs. 22/26"),
    ]
    .iter()
    .enumerate()
    {
        let mut p = Panel::new(
            format!("{label}: measured against simulated ({fig})"),
            "t [s]",
            format!("{label} [{unit}]"),
        )
        .with(Series::new(
            format!("{label} measured"),
            &a.t,
            &a.measured[j],
            0,
        ))
        .with(Series::new(
            format!("{label} simulated (aligned by {:+.4} s)", lag(j)),
            &a.t,
            &a.simulated[j],
            1,
        ));
        p.shade = shade.clone();
        panels.push(p);
    }
    write_figure(dir, "comparison", &panels)?;
    let (lo, hi) = crate::analysis::statistics::index_range(&a.t, a.steady.0, a.steady.1);
    write_figure(
        dir,
        "orbit",
        &[
            Panel::new("orbit in the steady window (Fig. 23)", "y [m]", "z [m]")
                .with(Series::new(
                    "measured",
                    &a.measured[0][lo..hi],
                    &a.measured[1][lo..hi],
                    0,
                ))
                .with(Series::new(
                    "simulated",
                    &a.simulated[0][lo..hi],
                    &a.simulated[1][lo..hi],
                    1,
                )),
        ],
    )?;
    let mut sp = Vec::new();
    for (j, label) in [(0usize, "y"), (1, "z")] {
        // Hann-windowed (and rescaled by the window's mean) so the skirts of
        // the 1x line do not hide the rest of the spectrum.
        let fs = a.recording.timebase.sample_rate_hz.unwrap_or(1.0);
        let w = crate::signal::spectrum::hann(hi - lo);
        let wm = w.iter().sum::<f64>() / w.len().max(1) as f64;
        let win = |x: &[f64]| -> Vec<f64> { x.iter().zip(&w).map(|(v, w)| v * w / wm).collect() };
        let (f, amp) = crate::signal::amplitude_spectrum(&win(&a.measured[j][lo..hi]), fs);
        let (_, amps) = crate::signal::amplitude_spectrum(&win(&a.simulated[j][lo..hi]), fs);
        let keep = f.iter().position(|&x| x > 4.0 * a.f1_hz).unwrap_or(f.len());
        let mut p = Panel::new(
            format!("{label} amplitude spectrum, steady window"),
            "f [Hz]",
            format!("{label} amplitude [m]"),
        )
        .with(Series::new("measured", &f[1..keep], &amp[1..keep], 0))
        .with(Series::new("simulated", &f[1..keep], &amps[1..keep], 1))
        .with(Series::vline(format!("1x = {:.2} Hz", a.f1_hz), a.f1_hz, 2));
        p.log_y = true;
        sp.push(p);
    }
    write_figure(dir, "spectrum", &sp)?;
    // The tracker's frames from the spin start on (before it, its "peak" is noise).
    let spun: Vec<(f64, f64)> = a
        .track
        .iter()
        .copied()
        .filter(|x| x.0 >= a.spin_start_s.value)
        .collect();
    let tt: Vec<f64> = spun.iter().map(|x| x.0).collect();
    let rpm: Vec<f64> = spun.iter().map(|x| x.1 * 60.0).collect();
    let model_rpm: Vec<f64> =
        a.t.iter()
            .map(|&t| crate::model::excitation::tub_speed_rpm(&a.params, 1.0, t))
            .collect();
    let mut p = Panel::new("tub speed", "t [s]", "speed [rpm]")
        .with(Series::new("tracked (dominant frequency)", &tt, &rpm, 0))
        .with(Series::new("model (Eq. 48)", &a.t, &model_rpm, 1));
    p.shade = shade.clone();
    write_figure(dir, "tub_speed", &[p])?;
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
        th = th.with(Series::new(
            format!(
                "theta{} ({})",
                i + 1,
                ["spring 1", "spring 2", "damper 1", "damper 2"][i]
            ),
            &a.t,
            &v,
            i,
        ));
    }
    th.shade = shade;
    write_figure(dir, "theta", &[th])?;
    let html = render_html(a, dir)?;
    crate::output::write_atomic(&dir.join("report.html"), |w| w.write_all(html.as_bytes()))?;
    Ok(())
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn render_html(a: &Analysis, dir: &Path) -> Result<String> {
    let m = a.metrics();
    let mut h = String::new();
    h.push_str(
        "<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>drumval report</title><style>",
    );
    h.push_str("body{font-family:DejaVu Sans,Arial,sans-serif;max-width:1100px;margin:2em auto;color:#222}table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:3px 8px;text-align:right}th{background:#eee}.warn{color:#a00}.fig svg{max-width:100%;height:auto}li{margin:2px 0}");
    h.push_str("</style></head><body>");
    h.push_str(&format!(
        "<h1>drumval report: {}</h1>",
        esc(&a.input.display().to_string())
    ));
    if !a.reliable {
        h.push_str("<p class=\"warn\"><b>RESULTS UNRELIABLE: the sensor clipped. See the warnings.</b></p>");
    }
    let tub = &m.tub;
    h.push_str(&format!(
        "<p>{} samples at {:.3} Hz. Tub {} ({}), orbit {}; {:.1} rpm ({}); spin start {:.3} s ({}); steady window {:.2}&ndash;{:.2} s.</p>",
        m.samples, m.sample_rate_hz, tub.direction, esc(&tub.direction_source.to_string()),
        tub.orbit_direction, tub.speed_rpm, esc(&tub.speed_source.to_string()),
        tub.spin_start_s, esc(&tub.spin_start_source.to_string()), a.steady.0, a.steady.1
    ));
    h.push_str("<h2>Metrics (steady window)</h2><table><tr><th>signal</th><th>RMS measured</th><th>RMS simulated</th><th>ratio</th><th>RMS error</th><th>NRMSE</th><th>correlation</th><th>lag [s]</th><th>1x amp measured</th><th>1x amp simulated</th></tr>");
    for (j, name) in ["y [m]", "z [m]", "alpha [rad]"].iter().enumerate() {
        let c = &a.comparison[j];
        h.push_str(&format!(
            "<tr><td>{name}</td><td>{:.4e}</td><td>{:.4e}</td><td>{:.3}</td><td>{:.4e}</td><td>{:.3}</td><td>{:.3}</td><td>{:+.4}</td><td>{:.4e}</td><td>{:.4e}</td></tr>",
            c.rms_measured, c.rms_simulated, c.rms_ratio, c.rms_error, c.nrmse, c.correlation, c.lag_s, c.amp_1x_measured, c.amp_1x_simulated
        ));
    }
    h.push_str("</table>");
    match a.bias {
        Some(b) => h.push_str(&format!(
            "<p>Alpha bias: measured {:.4e} rad (95 % interval {:.4e} to {:.4e}), simulated {:.4e} rad.</p>",
            b.value_rad, b.ci95_rad[0], b.ci95_rad[1], a.bias_simulated
        )),
        None => h.push_str("<p>Alpha bias: not measured (no rest or steady window).</p>"),
    }
    let w = a.log.warnings();
    h.push_str("<h2>Warnings</h2>");
    if w.is_empty() {
        h.push_str("<p>None.</p>");
    } else {
        h.push_str("<ul>");
        for x in &w {
            h.push_str(&format!("<li class=\"warn\">{}</li>", esc(x)));
        }
        h.push_str("</ul>");
    }
    h.push_str("<h2>Plots</h2>");
    for stem in ["comparison", "orbit", "spectrum", "tub_speed", "theta"] {
        let p = dir.join(format!("{stem}.svg"));
        let svg = std::fs::read_to_string(&p).map_err(io(&p))?;
        let svg = svg.trim_start_matches(|c| c != '<');
        let svg = if svg.starts_with("<?xml") {
            svg.split_once("?>").map(|x| x.1).unwrap_or(svg)
        } else {
            svg
        };
        h.push_str(&format!("<div class=\"fig\">{svg}</div>"));
    }
    h.push_str("<h2>Processing log</h2><ol>");
    for s in a.log.steps() {
        h.push_str(&format!(
            "<li><b>{}</b> [{:?}] {}</li>",
            s.stage,
            s.kind,
            esc(&s.message)
        ));
    }
    h.push_str("</ol><p>Written by drumval. Model: docs/model.md §3 (exact planar dynamics with gravity preload).</p></body></html>\n");
    Ok(h)
}
