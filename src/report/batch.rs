//! The batch report: `index.html` with the summary table (each run linked
//! to its report), the claim's verdict in words, and a plot of the alpha
//! bias per run, coloured by direction, with the 95 % intervals.

use std::path::Path;

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::analysis::batch::RunRow;
use crate::analysis::claim::Claim;
use crate::error::{Error, Result};
use crate::model::Direction;

fn name_or_empty(d: Option<Direction>) -> String {
    d.map(|d| d.name().to_string()).unwrap_or_default()
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

type BiasChart<'a, 'b> =
    ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

fn plot_err(e: DrawingAreaErrorKind<std::io::Error>) -> Error {
    Error::Internal(format!("bias plot: {e}"))
}

/// The y range of the bias plot: every measured bias, 95 % interval and
/// simulated bias, padded by 10 %.
fn bias_range(pts: &[(usize, &RunRow)]) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (_, r) in pts {
        let b = r.alpha_bias_measured_rad.unwrap_or(0.0);
        let [a, c] = r.alpha_bias_ci95_rad.unwrap_or([b, b]);
        lo = lo.min(a).min(b);
        hi = hi.max(c).max(b);
        if let Some(s) = r.alpha_bias_simulated_rad {
            lo = lo.min(s);
            hi = hi.max(s);
        }
    }
    if !lo.is_finite() {
        lo = -1e-3;
        hi = 1e-3;
    }
    let pad = 0.1 * (hi - lo).max(1e-6);
    (lo - pad, hi + pad)
}

/// One direction's runs: the 95 % intervals as bars, the measured biases as
/// dots and the simulated ones as crosses, the last two in the legend.
fn draw_direction(
    chart: &mut BiasChart<'_, '_>,
    pts: &[(usize, &RunRow)],
    dir: Direction,
    color: RGBColor,
) -> Result<()> {
    let mine: Vec<&(usize, &RunRow)> = pts
        .iter()
        .filter(|(_, r)| r.direction == Some(dir))
        .collect();
    for (i, r) in &mine {
        if let Some([a, c]) = r.alpha_bias_ci95_rad {
            let x = *i as f64;
            chart
                .draw_series(LineSeries::new(vec![(x, a), (x, c)], color.stroke_width(2)))
                .map_err(plot_err)?;
        }
    }
    chart
        .draw_series(mine.iter().map(|(i, r)| {
            Circle::new(
                (*i as f64, r.alpha_bias_measured_rad.unwrap_or(0.0)),
                5,
                color.filled(),
            )
        }))
        .map_err(plot_err)?
        .label(format!("{dir} measured"))
        .legend(move |(x, y)| Circle::new((x + 8, y), 5, color.filled()));
    chart
        .draw_series(mine.iter().filter_map(|(i, r)| {
            r.alpha_bias_simulated_rad
                .map(|s| Cross::new((*i as f64, s), 5, color.stroke_width(2)))
        }))
        .map_err(plot_err)?
        .label(format!("{dir} simulated"))
        .legend(move |(x, y)| Cross::new((x + 8, y), 5, color.stroke_width(2)));
    Ok(())
}

/// The bias-per-run plot on `root`: the axes (runs by name), the zero line,
/// each direction's runs and the legend.
fn draw_bias_plot(
    root: &DrawingArea<SVGBackend<'_>, Shift>,
    pts: &[(usize, &RunRow)],
) -> Result<()> {
    root.fill(&WHITE).map_err(plot_err)?;
    let (lo, hi) = bias_range(pts);
    let n = pts.len().max(1);
    let mut chart = ChartBuilder::on(root)
        .caption("alpha bias per run (95 % intervals)", ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(80)
        .build_cartesian_2d(-0.5f64..(n as f64 - 0.5), lo..hi)
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .x_desc("run")
        .y_desc("alpha bias [rad]")
        .x_labels(n.min(30))
        .x_label_formatter(&|x| {
            let i = x.round() as usize;
            pts.get(i).map(|(_, r)| r.run.clone()).unwrap_or_default()
        })
        .y_label_formatter(&|v| format!("{v:.1e}"))
        .label_style(("sans-serif", 12))
        .draw()
        .map_err(plot_err)?;
    chart
        .draw_series(LineSeries::new(
            vec![(-0.5, 0.0), (n as f64 - 0.5, 0.0)],
            BLACK.mix(0.5),
        ))
        .map_err(plot_err)?;
    for (dir, color) in [
        (Direction::Ccw, RGBColor(31, 119, 180)),
        (Direction::Cw, RGBColor(214, 39, 40)),
    ] {
        draw_direction(&mut chart, pts, dir, color)?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .draw()
        .map_err(plot_err)?;
    root.present().map_err(plot_err)
}

/// The bias-per-run plot as SVG text.
pub fn bias_plot_svg(rows: &[RunRow]) -> Result<String> {
    super::plots::register_fonts();
    let pts: Vec<(usize, &RunRow)> = rows
        .iter()
        .filter(|r| r.alpha_bias_measured_rad.is_some())
        .enumerate()
        .collect();
    let mut svg = String::new();
    draw_bias_plot(
        &SVGBackend::with_string(&mut svg, (1000, 420)).into_drawing_area(),
        &pts,
    )?;
    Ok(svg)
}

/// Write the batch's tables into `dir`: `summary.csv`, `claim.json`, and
/// `index.html` with `bias.svg`, each atomically.
pub fn write_outputs(dir: &Path, rows: &[RunRow], claim: &Claim) -> Result<()> {
    write_summary(rows, &dir.join("summary.csv"))?;
    let text = serde_json::to_string_pretty(claim).map_err(|e| Error::Internal(e.to_string()))?;
    crate::output::write_atomic(&dir.join("claim.json"), |w| writeln!(w, "{text}"))?;
    write_index(dir, rows, claim)
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\"").replace(['\n', '\r'], " "))
    } else {
        s.to_string()
    }
}

fn opt(v: Option<f64>) -> String {
    v.map(|x| format!("{x}")).unwrap_or_default()
}

/// `summary.csv`, one row per run, written atomically.
pub fn write_summary(rows: &[RunRow], path: &Path) -> Result<()> {
    crate::output::write_atomic(path, |w| {
        writeln!(w, "run,status,error,direction,direction_source,orbit_direction,speed_rpm,alpha_bias_measured_rad,alpha_bias_simulated_rad,y_rms_m,z_rms_m,alpha_rms_rad,y_nrmse,z_nrmse,alpha_nrmse")?;
        for r in rows {
            let f = [
                csv_field(&r.run),
                r.status.to_string(),
                csv_field(&r.error),
                name_or_empty(r.direction),
                csv_field(
                    &r.direction_source
                        .map(|s| s.to_string())
                        .unwrap_or_default(),
                ),
                name_or_empty(r.orbit_direction),
                opt(r.speed_rpm),
                opt(r.alpha_bias_measured_rad),
                opt(r.alpha_bias_simulated_rad),
                opt(r.y_rms_m),
                opt(r.z_rms_m),
                opt(r.alpha_rms_rad),
                opt(r.y_nrmse),
                opt(r.z_nrmse),
                opt(r.alpha_nrmse),
            ];
            writeln!(w, "{}", f.join(","))?;
        }
        Ok(())
    })
}

/// Write `index.html` (and `bias.svg`) into `dir`, atomically.
pub fn write_index(dir: &Path, rows: &[RunRow], claim: &Claim) -> Result<()> {
    let svg = bias_plot_svg(rows)?;
    crate::output::write_atomic(&dir.join("bias.svg"), |w| w.write_all(svg.as_bytes()))?;
    let mut h = String::from("<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>drumval batch</title><style>body{font-family:DejaVu Sans,Arial,sans-serif;max-width:1200px;margin:2em auto}table{border-collapse:collapse}td,th{border:1px solid #bbb;padding:3px 7px;text-align:right}th{background:#eee}.err{color:#a00;text-align:left}svg{max-width:100%;height:auto}</style></head><body>");
    h.push_str("<h1>drumval batch</h1><h2>Does the alpha bias follow the tub direction?</h2>");
    h.push_str(&format!(
        "<p><b>{}</b></p>",
        esc(&crate::analysis::claim::verdict(claim))
    ));
    h.push_str("<ul>");
    for n in &claim.notes {
        h.push_str(&format!("<li>{}</li>", esc(n)));
    }
    h.push_str("</ul>");
    h.push_str(&format!(
        "<div>{}</div>",
        svg.trim_start_matches(|c| c != '<')
    ));
    h.push_str("<h2>Runs</h2><table><tr><th>run</th><th>status</th><th>direction</th><th>source</th><th>orbit</th><th>rpm</th><th>bias measured</th><th>95 % interval</th><th>bias simulated</th><th>y RMS</th><th>z RMS</th><th>y NRMSE</th><th>z NRMSE</th><th>alpha NRMSE</th></tr>");
    let f = |v: Option<f64>| v.map(|x| format!("{x:.4e}")).unwrap_or_default();
    for r in rows {
        let name = if r.is_ok() {
            format!("<a href=\"{0}/report.html\">{0}</a>", esc(&r.run))
        } else {
            esc(&r.run)
        };
        if !r.is_ok() {
            h.push_str(&format!(
                "<tr><td>{name}</td><td>error</td><td class=\"err\" colspan=\"12\">{}</td></tr>",
                esc(&r.error)
            ));
            continue;
        }
        h.push_str(&format!(
            "<tr><td>{name}</td><td>{}{}</td><td>{}</td><td>{}</td><td>{}</td><td>{:.1}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{:.3}</td><td>{:.3}</td><td>{:.3}</td></tr>",
            r.status,
            if r.reliable { "" } else { " (unreliable)" },
            name_or_empty(r.direction),
            esc(&r.direction_source.map(|s| s.to_string()).unwrap_or_default()),
            name_or_empty(r.orbit_direction),
            r.speed_rpm.unwrap_or(f64::NAN),
            f(r.alpha_bias_measured_rad),
            r.alpha_bias_ci95_rad.map(|[a, b]| format!("[{a:.3e}, {b:.3e}]")).unwrap_or_default(),
            f(r.alpha_bias_simulated_rad),
            f(r.y_rms_m),
            f(r.z_rms_m),
            r.y_nrmse.unwrap_or(f64::NAN),
            r.z_nrmse.unwrap_or(f64::NAN),
            r.alpha_nrmse.unwrap_or(f64::NAN)
        ));
    }
    h.push_str("</table><p>Written by drumval batch; the claim's numbers are in claim.json, the rows in summary.csv.</p></body></html>\n");
    crate::output::write_atomic(&dir.join("index.html"), |w| w.write_all(h.as_bytes()))
}
