//! The batch report: the summary frame written as `summary.csv` and
//! `summary.parquet`, `claim.json`, `batch.json` (which part of which
//! batch), and `index.html` with the summary table (each run linked to its
//! report), the claim's verdict in words (over all the runs and per
//! machine), and a plot of the alpha bias per run, coloured by direction,
//! with the 95 % intervals. Each run's report can carry its series as
//! Parquet as well ([`write_run`]).

use std::path::Path;

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;

#[cfg(feature = "fleet")]
use polars::prelude::{Column, DataFrame, ParquetWriter};

use crate::analysis::batch::{PartInfo, RunRow};
use crate::analysis::claim::Claim;
use crate::analysis::summary::Summary;
use crate::analysis::Analysis;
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

crate::error::choice! {
    /// The format of a batch run's series (`measured`, `simulated`,
    /// `model`): CSV always, Parquet as well on request.
    pub enum SeriesFormat("series format") {
        /// `*.csv` only.
        Csv = "csv",
        /// `*.csv` and `*.parquet`.
        Parquet = "parquet",
    }
}

/// The href of a run's report directory, relative to `index.html`.
pub type RunLink = dyn Fn(&RunRow) -> String;

/// Write the batch's tables into `dir`: `summary.csv`, `summary.parquet`,
/// `claim.json`, `index.html` with `bias.svg`, and last `batch.json`, so
/// that a directory with `batch.json` is a finished part. Each file is
/// written atomically.
pub fn write_outputs(
    dir: &Path,
    summary: &Summary,
    claim: &Claim,
    part: &PartInfo,
    link: &RunLink,
) -> Result<()> {
    write_summary_csv(summary, &dir.join("summary.csv"))?;
    #[cfg(feature = "fleet")]
    write_parquet(summary.frame(), &dir.join("summary.parquet"))?;
    write_json(&dir.join("claim.json"), claim)?;
    let rows = summary.rows().map_err(Error::Internal)?;
    write_index(dir, &rows, claim, part, link)?;
    write_json(&dir.join("batch.json"), part)
}

fn write_json(path: &Path, v: &impl serde::Serialize) -> Result<()> {
    let text = serde_json::to_string_pretty(v).map_err(|e| Error::Internal(e.to_string()))?;
    crate::output::write_atomic(path, |w| writeln!(w, "{text}"))
}

/// `summary.csv` ([`Summary::to_csv`]), written atomically.
pub fn write_summary_csv(summary: &Summary, path: &Path) -> Result<()> {
    let text = summary.to_csv();
    crate::output::write_atomic(path, |w| w.write_all(text.as_bytes()))
}

/// A frame as Parquet, written atomically.
#[cfg(feature = "fleet")]
pub fn write_parquet(df: &DataFrame, path: &Path) -> Result<()> {
    let mut df = df.clone();
    crate::output::write_atomic(path, |w| {
        ParquetWriter::new(w)
            .finish(&mut df)
            .map(|_| ())
            .map_err(std::io::Error::other)
    })
}

/// The run's series as Parquet: `measured.parquet`, `simulated.parquet`
/// and `model.parquet` with the columns `t, y, z, alpha`, as the CSVs.
#[cfg(feature = "fleet")]
fn write_series_parquet(a: &Analysis, dir: &Path) -> Result<()> {
    for (name, [y, z, al]) in [
        ("measured.parquet", &a.measured),
        ("simulated.parquet", &a.simulated),
        ("model.parquet", &a.model),
    ] {
        let df = DataFrame::new(vec![
            Column::new("t".into(), &a.t),
            Column::new("y".into(), y),
            Column::new("z".into(), z),
            Column::new("alpha".into(), al),
        ])
        .map_err(|e| Error::Internal(format!("{name}: {e}")))?;
        write_parquet(&df, &dir.join(name))?;
    }
    Ok(())
}

/// Without the `fleet` feature no Parquet is written ([`write_run`] says so
/// first).
#[cfg(not(feature = "fleet"))]
fn write_series_parquet(_: &Analysis, _: &Path) -> Result<()> {
    Err(crate::analysis::summary::without_fleet(
        "the series as Parquet",
    ))
}

/// Write one batch run's report into `out`: the analyze report, and with
/// [`SeriesFormat::Parquet`] its series as Parquet too. Either way the
/// directory appears whole: the Parquet report is finished under a hidden
/// name beside `out` and renamed into place.
pub fn write_run(a: &Analysis, out: &Path, format: SeriesFormat) -> Result<()> {
    if format == SeriesFormat::Csv {
        return super::write_report(a, out).map(|_| ());
    }
    if !cfg!(feature = "fleet") {
        return Err(crate::analysis::summary::without_fleet(
            "the series as Parquet",
        ));
    }
    crate::output::check_replaceable(out)?;
    crate::output::check_not_input(out, &[&a.input])?;
    let name = out
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "run".into());
    let pid = std::process::id();
    let pending = crate::output::Pending::new(out.with_file_name(format!(".{name}.staging-{pid}")));
    let staging = pending.path();
    let done = super::write_report(a, staging).and_then(|_| write_series_parquet(a, staging));
    if let Err(e) = done {
        let _ = std::fs::remove_dir_all(staging);
        return Err(e);
    }
    let old = out.with_file_name(format!(".{name}.old-{pid}"));
    if out.exists() {
        std::fs::rename(out, &old).map_err(|e| Error::output(out, e))?;
    }
    std::fs::rename(staging, out).map_err(|e| Error::output(out, e))?;
    if old.exists() {
        let _ = std::fs::remove_dir_all(&old);
    }
    Ok(())
}

const STYLE: &str = "body{font-family:DejaVu Sans,Arial,sans-serif;max-width:1200px;margin:2em auto}table{border-collapse:collapse}td,th{border:1px solid #bbb;padding:3px 7px;text-align:right}th{background:#eee}.err{color:#a00;text-align:left}svg{max-width:100%;height:auto}";

/// The verdict, the notes, and the claim per machine.
fn verdict_html(claim: &Claim, part: &PartInfo) -> String {
    let mut h = String::from("<h2>Does the alpha bias follow the tub direction?</h2>");
    if part.shard.n > 1 {
        h.push_str(&format!(
            "<p><i>Part {} of a batch of {} runs: the claim below is this part's runs only; <code>drumval merge</code> joins the parts.</i></p>",
            part.shard, part.runs_in_batch
        ));
    }
    h.push_str(&format!(
        "<p><b>{}</b></p><ul>",
        esc(&crate::analysis::claim::verdict(claim))
    ));
    for n in &claim.notes {
        h.push_str(&format!("<li>{}</li>", esc(n)));
    }
    h.push_str("</ul>");
    if claim.machines.is_empty() {
        return h;
    }
    h.push_str("<h3>Per machine</h3><table><tr><th>machine</th><th>runs</th><th>in test</th><th>ccw mean</th><th>cw mean</th><th>p</th><th>supported</th><th>model</th><th>simulated / measured</th></tr>");
    let e = |v: Option<f64>| v.map(|x| format!("{x:.3e}")).unwrap_or_default();
    let yn = |v: Option<bool>| match v {
        Some(true) => "yes",
        Some(false) => "no",
        None => "undecided",
    };
    for m in &claim.machines {
        let ev = &m.evidence;
        h.push_str(&format!(
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(&m.machine),
            m.runs,
            ev.runs_in_test,
            e(ev.ccw.bias_mean_rad),
            e(ev.cw.bias_mean_rad),
            e(ev.p_value),
            yn(ev.sign_flip_supported),
            match (ev.model_reproduces, ev.model_reproduces_sign) {
                (Some(true), _) => "reproduces",
                (_, Some(true)) => "sign only",
                (_, Some(false)) => "no",
                _ => "undecided",
            },
            ev.simulated_fraction_of_measured
                .value
                .map(|v| format!("{:.1} %", 100.0 * v))
                .unwrap_or_default()
        ));
    }
    h.push_str("</table>");
    h
}

/// One run's row of the table.
fn run_html(r: &RunRow, href: &str, machines: bool) -> String {
    let name = if r.is_ok() {
        format!("<a href=\"{}/report.html\">{}</a>", esc(href), esc(&r.run))
    } else {
        esc(&r.run)
    };
    let machine = if machines {
        format!("<td>{}</td>", esc(r.machine.as_deref().unwrap_or("")))
    } else {
        String::new()
    };
    if !r.is_ok() {
        return format!(
            "<tr><td>{name}</td>{machine}<td>error</td><td class=\"err\" colspan=\"12\">{}</td></tr>",
            esc(&r.error)
        );
    }
    let f = |v: Option<f64>| v.map(|x| format!("{x:.4e}")).unwrap_or_default();
    format!(
        "<tr><td>{name}</td>{machine}<td>{}{}</td><td>{}</td><td>{}</td><td>{}</td><td>{:.1}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{:.3}</td><td>{:.3}</td><td>{:.3}</td></tr>",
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
    )
}

/// Write `index.html` (and `bias.svg`) into `dir`, atomically; `link`
/// gives each run's report directory relative to `dir`.
pub fn write_index(
    dir: &Path,
    rows: &[RunRow],
    claim: &Claim,
    part: &PartInfo,
    link: &RunLink,
) -> Result<()> {
    let svg = bias_plot_svg(rows)?;
    crate::output::write_atomic(&dir.join("bias.svg"), |w| w.write_all(svg.as_bytes()))?;
    let mut h = format!("<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>drumval batch</title><style>{STYLE}</style></head><body><h1>drumval batch</h1>");
    h.push_str(&verdict_html(claim, part));
    h.push_str(&format!(
        "<div>{}</div>",
        svg.trim_start_matches(|c| c != '<')
    ));
    let machines = rows.iter().any(|r| r.machine.is_some());
    h.push_str(&format!(
        "<h2>Runs</h2><table><tr><th>run</th>{}<th>status</th><th>direction</th><th>source</th><th>orbit</th><th>rpm</th><th>bias measured</th><th>95 % interval</th><th>bias simulated</th><th>y RMS</th><th>z RMS</th><th>y NRMSE</th><th>z NRMSE</th><th>alpha NRMSE</th></tr>",
        if machines { "<th>machine</th>" } else { "" }
    ));
    for r in rows {
        h.push_str(&run_html(r, &link(r), machines));
    }
    h.push_str("</table><p>Written by drumval batch; the claim's numbers are in claim.json, the rows in summary.csv and summary.parquet.</p></body></html>\n");
    crate::output::write_atomic(&dir.join("index.html"), |w| w.write_all(h.as_bytes()))
}
