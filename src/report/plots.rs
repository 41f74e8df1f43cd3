//! Plots with plotters: line charts in panels, written as PNG and SVG.
//!
//! Text is drawn with DejaVu Sans from the `dejavu` crate, registered once
//! with plotters' `ab_glyph` backend, so nothing depends on system fonts.
//! Each file is drawn to a temporary path and renamed into place. Long
//! series are decimated to per-pixel min/max pairs, which keeps every peak.

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::Error;

static FONT: Once = Once::new();

/// Register DejaVu Sans as plotters' `sans-serif`.
pub fn register_fonts() {
    FONT.call_once(|| {
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
        let _ = plotters::style::register_font("sans-serif", FontStyle::Bold, dejavu::sans::bold());
    });
}

/// One line.
#[derive(Debug, Clone)]
pub struct Series {
    pub name: String,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// Index into the palette.
    pub color: usize,
    /// Draw as a vertical marker line at `x[0]` instead of a curve.
    pub vline: bool,
}

impl Series {
    pub fn new(name: impl Into<String>, x: &[f64], y: &[f64], color: usize) -> Self {
        Self {
            name: name.into(),
            x: x.to_vec(),
            y: y.to_vec(),
            color,
            vline: false,
        }
    }
    pub fn vline(name: impl Into<String>, x: f64, color: usize) -> Self {
        Self {
            name: name.into(),
            x: vec![x],
            y: Vec::new(),
            color,
            vline: true,
        }
    }
}

/// One panel of a figure.
#[derive(Debug, Clone)]
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    /// A shaded x interval (the steady window).
    pub shade: Option<(f64, f64, String)>,
    pub log_y: bool,
}

impl Panel {
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            shade: None,
            log_y: false,
        }
    }
    pub fn with(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }
}

const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(90, 90, 90),
];

/// Min/max decimation to about `2·buckets` points, keeping order.
pub fn decimate(x: &[f64], y: &[f64], buckets: usize) -> Vec<(f64, f64)> {
    let n = x.len().min(y.len());
    if n <= 2 * buckets || buckets == 0 {
        return (0..n).map(|i| (x[i], y[i])).collect();
    }
    let mut out = Vec::with_capacity(2 * buckets + 2);
    let per = n as f64 / buckets as f64;
    for b in 0..buckets {
        let lo = (b as f64 * per) as usize;
        let hi = (((b + 1) as f64 * per) as usize).min(n);
        if lo >= hi {
            continue;
        }
        let (mut imin, mut imax) = (lo, lo);
        for i in lo..hi {
            if y[i] < y[imin] {
                imin = i;
            }
            if y[i] > y[imax] {
                imax = i;
            }
        }
        let (a, c) = if imin < imax {
            (imin, imax)
        } else {
            (imax, imin)
        };
        out.push((x[a], y[a]));
        if c != a {
            out.push((x[c], y[c]));
        }
    }
    out
}

/// A tick label: plain decimals for ordinary magnitudes, else scientific.
fn tick(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if (1e-3..1e5).contains(&a) {
        let s = format!("{v:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    } else {
        format!("{v:.2e}")
    }
}

fn range(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo <= f64::EPSILON * hi.abs().max(1e-300) {
        let pad = if hi == 0.0 { 1.0 } else { hi.abs() * 0.1 };
        return (lo - pad, hi + pad);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &Panel) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let xs = p.series.iter().flat_map(|s| s.x.iter().copied());
    let (x0, x1) = range(xs);
    let ys = p
        .series
        .iter()
        .filter(|s| !s.vline)
        .flat_map(|s| s.y.iter().copied());
    let (y0, y1) = if p.log_y {
        let pos: Vec<f64> = p
            .series
            .iter()
            .flat_map(|s| s.y.iter().copied())
            .filter(|v| *v > 0.0)
            .collect();
        let (lo, hi) = range(pos.iter().copied());
        (lo.max(hi * 1e-6).max(1e-300), hi * 2.0)
    } else {
        range(ys)
    };
    let mut builder = ChartBuilder::on(area);
    builder
        .caption(&p.title, ("sans-serif", 18))
        .margin(8)
        .x_label_area_size(38)
        .y_label_area_size(78);
    macro_rules! body {
        ($chart:expr) => {{
            let mut chart = $chart;
            chart
                .configure_mesh()
                .x_desc(p.x_label.as_str())
                .y_desc(p.y_label.as_str())
                .label_style(("sans-serif", 13))
                .axis_desc_style(("sans-serif", 14))
                .y_label_formatter(&|v| tick(*v))
                .x_label_formatter(&|v| tick(*v))
                .draw()
                .map_err(e)?;
            if let Some((a, b, label)) = &p.shade {
                let (a, b) = (a.max(x0), b.min(x1));
                if b > a {
                    chart
                        .draw_series(std::iter::once(Rectangle::new(
                            [(a, y0), (b, y1)],
                            RGBAColor(255, 200, 0, 0.18).filled(),
                        )))
                        .map_err(e)?
                        .label(label.as_str())
                        .legend(|(x, y)| {
                            Rectangle::new(
                                [(x, y - 5), (x + 16, y + 5)],
                                RGBAColor(255, 200, 0, 0.4).filled(),
                            )
                        });
                }
            }
            for s in &p.series {
                let color = PALETTE[s.color % PALETTE.len()];
                if s.vline {
                    let x = s.x[0];
                    chart
                        .draw_series(LineSeries::new(
                            vec![(x, y0), (x, y1)],
                            color.stroke_width(1),
                        ))
                        .map_err(e)?
                        .label(s.name.as_str())
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], color));
                    continue;
                }
                let pts = decimate(&s.x, &s.y, 2000);
                chart
                    .draw_series(LineSeries::new(pts, color.stroke_width(1)))
                    .map_err(e)?
                    .label(s.name.as_str())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 16, y)], color.stroke_width(2))
                    });
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 13))
                .position(SeriesLabelPosition::UpperRight)
                .draw()
                .map_err(e)?;
        }};
    }
    if p.log_y {
        body!(builder
            .build_cartesian_2d(x0..x1, (y0..y1).log_scale())
            .map_err(e)?);
    } else {
        body!(builder.build_cartesian_2d(x0..x1, y0..y1).map_err(e)?);
    }
    Ok(())
}

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, panels: &[Panel]) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let areas = root.split_evenly((panels.len().max(1), 1));
    for (a, p) in areas.iter().zip(panels) {
        draw_panel(a, p)?;
    }
    root.present().map_err(|e| e.to_string())
}

fn tmp_with_ext(target: &Path) -> PathBuf {
    let t = crate::output::temp_path(target);
    let ext = target.extension().and_then(|e| e.to_str()).unwrap_or("png");
    t.with_file_name(format!(
        "{}.{ext}",
        t.file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default()
    ))
}

/// Write `dir/stem.png` and `dir/stem.svg` with the panels stacked.
pub fn write_figure(dir: &Path, stem: &str, panels: &[Panel]) -> Result<Vec<PathBuf>, Error> {
    register_fonts();
    let h = 300 * panels.len().max(1) as u32;
    let mut written = Vec::new();
    for ext in ["png", "svg"] {
        let target = dir.join(format!("{stem}.{ext}"));
        let tmp = tmp_with_ext(&target);
        let res = if ext == "png" {
            draw(
                BitMapBackend::new(&tmp, (1000, h)).into_drawing_area(),
                panels,
            )
        } else {
            draw(SVGBackend::new(&tmp, (1000, h)).into_drawing_area(), panels)
        };
        let res = res
            .map_err(|m| std::io::Error::other(format!("plotting: {m}")))
            .and_then(|_| std::fs::rename(&tmp, &target));
        if let Err(source) = res {
            let _ = std::fs::remove_file(&tmp);
            return Err(Error::Output {
                path: target,
                source,
            });
        }
        written.push(target);
    }
    Ok(written)
}
