//! Plots with plotters: figures of panels, written as PNG and SVG.
//!
//! A [`Panel`] is one chart: line series, point clouds (a faint orbit cloud
//! is [`Style::Points`] with a low alpha), vertical and horizontal marker
//! lines, a shaded window, greyed x spans (a log's ends, where the
//! zero-phase filter chain rings) and, for a waterfall, a heat map with a
//! colour bar under the lines. Axes can be logarithmic, fixed to a range
//! (data outside it is clipped at the plot area's edge) or held to equal
//! units on x and y (orbits). [`write_figure`] stacks panels,
//! [`write_figure_sized`] does so at a chosen size and [`write_grid`] lays
//! them out in columns.
//!
//! Text is drawn with DejaVu Sans from the `dejavu` crate, registered once
//! with plotters' `ab_glyph` backend, so nothing depends on system fonts.
//! Each file is drawn to a temporary path and renamed into place. Long line
//! series along an ascending x are decimated to per-pixel min/max pairs,
//! which keeps every peak (a line that turns back, an orbit, keeps its last
//! [`MAX_POINTS`] samples); point clouds are thinned by an even
//! stride to [`MAX_POINTS`]; a heat map is merged to at most one rectangle
//! per pixel column and row (by the maximum), and in the SVG it is one
//! embedded image of those same pixels. The PNG and the SVG are drawn on
//! two threads.

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::coord::ranged1d::ValueFormatter;
use plotters::coord::types::RangedCoordf64;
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

/// How a [`Series`] is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Style {
    /// A polyline through the samples. Along an ascending x (a time series,
    /// a spectrum) a long one is decimated to per-pixel min/max pairs; one
    /// that turns back (an orbit) is drawn through every sample, at most its
    /// last [`MAX_POINTS`] (100 s at 200 Hz): draw a whole long orbit as
    /// [`Style::Points`].
    #[default]
    Line,
    /// A small dot per sample (thinned to [`MAX_POINTS`] by an even stride).
    Points,
}

/// One curve, point cloud or marker line of a panel.
#[derive(Debug, Clone)]
pub struct Series {
    /// The legend entry.
    pub name: String,
    /// The x values (for a [`Series::vline`], the one marker position).
    pub x: Vec<f64>,
    /// The y values (for a [`Series::hline`], the one marker level).
    pub y: Vec<f64>,
    /// Index into the palette.
    pub color: usize,
    /// Draw as a vertical marker line at `x[0]` instead of a curve.
    pub vline: bool,
    /// Draw as a horizontal marker line at `y[0]` instead of a curve.
    pub hline: bool,
    /// Line or points.
    pub style: Style,
    /// Opacity in [0, 1]; 1 is opaque.
    pub alpha: f64,
    /// Line width in pixels, or for [`Style::Points`] the dot radius.
    pub width: u32,
}

impl Series {
    fn with_style(name: impl Into<String>, x: Vec<f64>, y: Vec<f64>, color: usize) -> Self {
        Self {
            name: name.into(),
            x,
            y,
            color,
            vline: false,
            hline: false,
            style: Style::Line,
            alpha: 1.0,
            width: 1,
        }
    }
    /// A line through `(x[i], y[i])`.
    pub fn new(name: impl Into<String>, x: &[f64], y: &[f64], color: usize) -> Self {
        Self::with_style(name, x.to_vec(), y.to_vec(), color)
    }
    /// A cloud of small dots at `(x[i], y[i])`.
    pub fn points(name: impl Into<String>, x: &[f64], y: &[f64], color: usize) -> Self {
        Self {
            style: Style::Points,
            ..Self::new(name, x, y, color)
        }
    }
    /// A vertical marker line at `x` over the panel's full height.
    pub fn vline(name: impl Into<String>, x: f64, color: usize) -> Self {
        Self {
            vline: true,
            ..Self::with_style(name, vec![x], Vec::new(), color)
        }
    }
    /// A horizontal marker line at `y` over the panel's full width.
    pub fn hline(name: impl Into<String>, y: f64, color: usize) -> Self {
        Self {
            hline: true,
            ..Self::with_style(name, Vec::new(), vec![y], color)
        }
    }
    /// The same series with opacity `a` (clamped to [0, 1]).
    pub fn alpha(mut self, a: f64) -> Self {
        self.alpha = if a.is_nan() { 1.0 } else { a.clamp(0.0, 1.0) };
        self
    }
    /// The same series with line width (or dot radius) `w` pixels.
    pub fn width(mut self, w: u32) -> Self {
        self.width = w;
        self
    }
    fn is_marker(&self) -> bool {
        self.vline || self.hline
    }
}

/// A heat map (a waterfall): z over a grid of column and row centres.
#[derive(Debug, Clone, Default)]
pub struct Heatmap {
    /// Column centres, ascending (for a waterfall, time).
    pub x: Vec<f64>,
    /// Row centres, ascending (for a waterfall, frequency).
    pub y: Vec<f64>,
    /// The values, `z[col][row]`; NaN cells are left blank.
    pub z: Vec<Vec<f64>>,
    /// The colour bar's label.
    pub z_label: String,
}

/// One panel of a figure.
#[derive(Debug, Clone)]
pub struct Panel {
    /// The caption above the chart.
    pub title: String,
    /// The x axis description.
    pub x_label: String,
    /// The y axis description.
    pub y_label: String,
    /// Curves, clouds and markers, drawn in order over the heat map.
    pub series: Vec<Series>,
    /// A shaded x interval (the steady window) and its legend entry.
    pub shade: Option<(f64, f64, String)>,
    /// A logarithmic y axis.
    pub log_y: bool,
    /// A logarithmic x axis.
    pub log_x: bool,
    /// A fixed x range; without it, the heat map's extent, else the data's
    /// (padded 5 %; on a log axis, 2 % of its decades).
    pub x_range: Option<(f64, f64)>,
    /// A fixed y range; without it, the heat map's extent, else that of the
    /// samples inside a fixed x range, else of all samples (padded 5 %). See
    /// [`Panel::y_range_from`] to scale by an analysed span.
    pub y_range: Option<(f64, f64)>,
    /// X spans drawn greyed over the full height, legend "edges (filter
    /// ringing)".
    pub grey: Vec<(f64, f64)>,
    /// One data unit as long on x as on y: the shorter range (fixed or not)
    /// is widened about its centre to the plot area's aspect ratio. Ignored
    /// on a log axis.
    pub equal_axes: bool,
    /// A heat map drawn under the series, with a colour bar on the right.
    pub heatmap: Option<Heatmap>,
    /// The heat map's z is in dB: its colours span [max − 60 dB, max], lower
    /// values are drawn as the bottom colour.
    pub heatmap_db: bool,
}

impl Panel {
    /// An empty panel with linear, automatic axes.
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
            log_x: false,
            x_range: None,
            y_range: None,
            grey: Vec::new(),
            equal_axes: false,
            heatmap: None,
            heatmap_db: false,
        }
    }
    /// The panel with one more series.
    pub fn with(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }
    /// The y range (5 % padding; for `log_y` the automatic log range) of the
    /// samples of all curves and clouds whose x lies in `[x_lo, x_hi]`, for
    /// [`Panel::y_range`], so that ringing at a log's ends does not set the
    /// scale. Markers are not counted.
    pub fn y_range_from(&self, x_lo: f64, x_hi: f64) -> (f64, f64) {
        let vals = self
            .series
            .iter()
            .filter(|s| !s.is_marker())
            .flat_map(|s| in_span(&s.x, &s.y, x_lo, x_hi));
        y_auto(vals, self.log_y)
    }
}

/// The y range, padded by 5 % of its width, of the samples whose x lies in
/// `[lo, hi]`; non-finite values are skipped, and with no sample the range is
/// (0, 1).
pub fn span_range(x: &[f64], y: &[f64], lo: f64, hi: f64) -> (f64, f64) {
    range(in_span(x, y, lo, hi))
}

fn in_span<'a>(x: &'a [f64], y: &'a [f64], lo: f64, hi: f64) -> impl Iterator<Item = f64> + 'a {
    x.iter()
        .zip(y)
        .filter(move |(x, _)| (lo..=hi).contains(*x))
        .map(|(_, y)| *y)
}

const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(90, 90, 90),
];

/// The most dots a [`Style::Points`] series draws; longer ones are thinned
/// by an even stride.
pub const MAX_POINTS: usize = 20_000;

/// The legend entry of [`Panel::grey`].
const GREY_LABEL: &str = "edges (filter ringing)";
/// The heat map's colour span with [`Panel::heatmap_db`].
const DB_SPAN: f64 = 60.0;
/// The width of a heat map panel's colour bar strip, labels included.
const BAR_W: u32 = 100;
/// Width and height of one figure panel ([`write_figure`]) and of one grid
/// cell ([`write_grid`]).
const FIGURE: (u32, u32) = (1000, 300);
const CELL: (u32, u32) = (500, 400);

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

/// Every `stride`-th sample, the stride chosen so at most `max` remain.
fn thin(x: &[f64], y: &[f64], max: usize) -> Vec<(f64, f64)> {
    let n = x.len().min(y.len());
    let stride = n.div_ceil(max.max(1)).max(1);
    (0..n).step_by(stride).map(|i| (x[i], y[i])).collect()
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

/// The automatic y range: linear with 5 % padding, or on a log axis the
/// positive values' range from at most six decades below the top to twice it.
fn y_auto(vals: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    if !log {
        return range(vals);
    }
    let (lo, hi) = range(vals.filter(|v| *v > 0.0));
    (lo.max(hi * 1e-6).max(1e-300), hi * 2.0)
}

/// The automatic x range on a log axis: the positive values' range padded
/// by 2 % in decades.
fn log_x_auto(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals.filter(|v| v.is_finite() && *v > 0.0) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (1.0, 10.0);
    }
    let (a, b) = (lo.log10(), hi.log10());
    let pad = if b > a { 0.02 * (b - a) } else { 0.5 };
    (10f64.powf(a - pad), 10f64.powf(b + pad))
}

/// A value on the axis' drawing scale: itself, or its log10 (NaN if not
/// positive) on a log axis.
fn fwd(log: bool, v: f64) -> f64 {
    if !log {
        v
    } else if v > 0.0 {
        v.log10()
    } else {
        f64::NAN
    }
}

fn inv(log: bool, u: f64) -> f64 {
    if log {
        10f64.powf(u)
    } else {
        u
    }
}

/// A usable axis range: ascending, finite, of non-zero width, positive on a
/// log axis.
fn sane(r: (f64, f64), log: bool) -> (f64, f64) {
    let (lo, hi) = (r.0.min(r.1), r.0.max(r.1));
    let ok = lo.is_finite() && hi.is_finite() && (!log || lo > 0.0);
    match (ok, hi > lo, log) {
        (false, _, false) => (0.0, 1.0),
        (false, _, true) => (1.0, 10.0),
        (true, true, _) => (lo, hi),
        (true, false, true) => (lo / 2.0, hi * 2.0),
        (true, false, false) => range([lo].into_iter()),
    }
}

/// The panel's ranges before [`equal_units`]: the fixed ones where given,
/// else the heat map's extent, else the data's (y from the samples inside
/// a fixed x range).
fn panel_ranges(p: &Panel) -> ((f64, f64), (f64, f64)) {
    let x = p.x_range.unwrap_or_else(|| match &p.heatmap {
        Some(h) => extent(&h.x, p.log_x),
        None => {
            let xs = p.series.iter().flat_map(|s| s.x.iter().copied());
            if p.log_x {
                log_x_auto(xs)
            } else {
                range(xs)
            }
        }
    });
    let x = sane(x, p.log_x);
    let y = p.y_range.unwrap_or_else(|| match &p.heatmap {
        Some(h) => extent(&h.y, p.log_y),
        None => {
            let fixed = p.x_range.is_some();
            let vals = p.series.iter().filter(|s| !s.vline).flat_map(|s| {
                let all = s.hline || !fixed;
                let (lo, hi) = if all {
                    (f64::NEG_INFINITY, f64::INFINITY)
                } else {
                    x
                };
                let xs: &[f64] = if s.hline { &[0.0] } else { &s.x };
                in_span(xs, &s.y, lo, hi)
            });
            y_auto(vals, p.log_y)
        }
    });
    (x, sane(y, p.log_y))
}

/// Widen the shorter of two linear ranges about its centre so that one data
/// unit spans as many pixels on x (`px.0` wide) as on y (`px.1` high).
fn equal_units(x: (f64, f64), y: (f64, f64), px: (u32, u32)) -> ((f64, f64), (f64, f64)) {
    let (w, h) = (f64::from(px.0.max(1)), f64::from(px.1.max(1)));
    let (ux, uy) = ((x.1 - x.0) / w, (y.1 - y.0) / h);
    let widen = |r: (f64, f64), len: f64| {
        let c = 0.5 * (r.0 + r.1);
        (c - 0.5 * len, c + 0.5 * len)
    };
    if ux > uy {
        (x, widen(y, ux * h))
    } else {
        (widen(x, uy * w), y)
    }
}

/// The ranges and scales a panel is drawn with, and its plot area in pixels.
#[derive(Debug, Clone, Copy)]
struct Frame {
    x: (f64, f64),
    y: (f64, f64),
    log_x: bool,
    log_y: bool,
    px: (u32, u32),
}

impl Frame {
    fn new(p: &Panel, px: (u32, u32)) -> Self {
        let (mut x, mut y) = panel_ranges(p);
        if p.equal_axes && !p.log_x && !p.log_y {
            (x, y) = equal_units(x, y, px);
        }
        Self {
            x,
            y,
            log_x: p.log_x,
            log_y: p.log_y,
            px,
        }
    }
    /// A data point on the drawing scales.
    fn scaled(self, (x, y): (f64, f64)) -> (f64, f64) {
        (fwd(self.log_x, x), fwd(self.log_y, y))
    }
    /// A point on the drawing scales back in data units.
    fn unscaled(self, (u, v): (f64, f64)) -> (f64, f64) {
        (inv(self.log_x, u), inv(self.log_y, v))
    }
    /// The x and y ranges on the drawing scales.
    fn u_box(self) -> ((f64, f64), (f64, f64)) {
        let (a, b) = self.scaled((self.x.0, self.y.0));
        let (c, d) = self.scaled((self.x.1, self.y.1));
        ((a, c), (b, d))
    }
    fn contains_u(self, (u, v): (f64, f64)) -> bool {
        let ((a, c), (b, d)) = self.u_box();
        (a..=c).contains(&u) && (b..=d).contains(&v)
    }
}

/// The part `[t0, t1]` of the segment `p → q` inside the box (Liang–Barsky).
fn clip_segment(
    p: (f64, f64),
    q: (f64, f64),
    xr: (f64, f64),
    yr: (f64, f64),
) -> Option<(f64, f64)> {
    let (dx, dy) = (q.0 - p.0, q.1 - p.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (pk, qk) in [
        (-dx, p.0 - xr.0),
        (dx, xr.1 - p.0),
        (-dy, p.1 - yr.0),
        (dy, yr.1 - p.1),
    ] {
        if pk == 0.0 {
            if qk < 0.0 {
                return None;
            }
            continue;
        }
        let r = qk / pk;
        if pk < 0.0 {
            t0 = t0.max(r);
        } else {
            t1 = t1.min(r);
        }
        if t0 > t1 {
            return None;
        }
    }
    Some((t0, t1))
}

/// The pieces of a polyline inside the box; a non-finite point breaks it.
fn clip_polyline(pts: &[(f64, f64)], xr: (f64, f64), yr: (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let at = |p: (f64, f64), q: (f64, f64), t: f64| (p.0 + t * (q.0 - p.0), p.1 + t * (q.1 - p.1));
    let finite = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
    let mut out = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    for w in pts.windows(2) {
        let (p, q) = (w[0], w[1]);
        let clip = (finite(&p) && finite(&q))
            .then(|| clip_segment(p, q, xr, yr))
            .flatten();
        let Some((t0, t1)) = clip else {
            out.extend((cur.len() > 1).then(|| std::mem::take(&mut cur)));
            cur.clear();
            continue;
        };
        if t0 > 0.0 || cur.is_empty() {
            out.extend((cur.len() > 1).then(|| std::mem::take(&mut cur)));
            cur = vec![at(p, q, t0)];
        }
        cur.push(at(p, q, t1));
        if t1 < 1.0 {
            out.push(std::mem::take(&mut cur));
        }
    }
    out.extend((cur.len() > 1).then_some(cur));
    out
}

/// A line series as clipped, decimated pieces in data coordinates: only the
/// samples from just before the first to just after the last x inside the
/// range are decimated, so a zoomed window keeps its detail, and only when
/// x ascends (see [`Style::Line`]).
fn line_pieces(s: &Series, f: &Frame) -> Vec<Vec<(f64, f64)>> {
    let pts = if s.vline {
        let x = s.x.first().copied().unwrap_or(f64::NAN);
        vec![(x, f.y.0), (x, f.y.1)]
    } else if s.hline {
        let y = s.y.first().copied().unwrap_or(f64::NAN);
        vec![(f.x.0, y), (f.x.1, y)]
    } else {
        let n = s.x.len().min(s.y.len());
        let inside = |i: &usize| (f.x.0..=f.x.1).contains(&s.x[*i]);
        let a = (0..n).find(inside).map_or(0, |i| i.saturating_sub(1));
        let b = (0..n).rev().find(inside).map_or(n, |i| (i + 2).min(n));
        let (x, y) = (&s.x[a..b], &s.y[a..b]);
        if x.windows(2).all(|w| w[0] <= w[1]) {
            decimate(x, y, 2 * f.px.0 as usize)
        } else {
            // Min/max by index stands for a pixel column only while x
            // ascends; a curve that turns back (an orbit) keeps its samples,
            // the last MAX_POINTS of them.
            let a = x.len().saturating_sub(MAX_POINTS);
            decimate(&x[a..], &y[a..], 0)
        }
    };
    let u: Vec<(f64, f64)> = pts.iter().map(|&p| f.scaled(p)).collect();
    let (ux, uy) = f.u_box();
    clip_polyline(&u, ux, uy)
        .into_iter()
        .map(|piece| piece.into_iter().map(|q| f.unscaled(q)).collect())
        .collect()
}

/// A point series thinned to [`MAX_POINTS`], without the points outside.
fn point_cloud(s: &Series, f: &Frame) -> Vec<(f64, f64)> {
    let mut pts = thin(&s.x, &s.y, MAX_POINTS);
    pts.retain(|&p| f.contains_u(f.scaled(p)));
    pts
}

/// Viridis, by nine stops and linear interpolation; `t` in [0, 1].
fn viridis(t: f64) -> RGBColor {
    const STOPS: [(u8, u8, u8); 9] = [
        (68, 1, 84),
        (72, 40, 120),
        (62, 74, 137),
        (49, 104, 142),
        (38, 130, 142),
        (31, 158, 137),
        (53, 183, 121),
        (109, 205, 89),
        (253, 231, 37),
    ];
    let s = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) } * (STOPS.len() - 1) as f64;
    let i = (s.floor() as usize).min(STOPS.len() - 2);
    let w = s - i as f64;
    let mix = |a: u8, b: u8| (f64::from(a) + w * (f64::from(b) - f64::from(a))).round() as u8;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// The z values the colour map spans: [max − 60, max] in dB, else [min, max].
fn z_span(h: &Heatmap, db: bool) -> (f64, f64) {
    let finite = || h.z.iter().flatten().copied().filter(|v| v.is_finite());
    let hi = finite().fold(f64::NEG_INFINITY, f64::max);
    if !hi.is_finite() {
        return (0.0, 1.0);
    }
    let lo = if db {
        hi - DB_SPAN
    } else {
        finite().fold(f64::INFINITY, f64::min)
    };
    if hi > lo {
        (lo, hi)
    } else {
        (lo - 1.0, hi + 1.0)
    }
}

/// Cell edges on the drawing scale from ascending centres: midpoints
/// between centres, the ends half a step out.
fn edges(c: &[f64], log: bool) -> Vec<f64> {
    let u: Vec<f64> = c.iter().map(|&v| fwd(log, v)).collect();
    match u.len() {
        0 => Vec::new(),
        1 => vec![u[0] - 0.5, u[0] + 0.5],
        n => {
            let mut e = vec![u[0] - 0.5 * (u[1] - u[0])];
            e.extend(u.windows(2).map(|w| 0.5 * (w[0] + w[1])));
            e.push(u[n - 1] + 0.5 * (u[n - 1] - u[n - 2]));
            e
        }
    }
}

/// The extent of a heat map axis, from the first to the last cell edge.
fn extent(c: &[f64], log: bool) -> (f64, f64) {
    let e = edges(c, log);
    let mut fin = e.iter().copied().filter(|v| v.is_finite());
    match (fin.next(), fin.next_back()) {
        (Some(a), Some(b)) if b > a => (inv(log, a), inv(log, b)),
        _ => (f64::NAN, f64::NAN),
    }
}

/// Cells grouped by the pixel their centre falls in, as index ranges
/// `[i0, i1)`, over an axis of `px` pixels spanning `r` (drawing scale);
/// cells outside the range or with non-finite edges are left out.
fn pixel_groups(e: &[f64], r: (f64, f64), px: u32) -> Vec<(usize, usize)> {
    let px = px.max(1) as i64;
    let mut out: Vec<(usize, usize, i64)> = Vec::new();
    for i in 0..e.len().saturating_sub(1) {
        let (a, b) = (e[i], e[i + 1]);
        if !(a.is_finite() && b.is_finite()) || b <= r.0 || a >= r.1 {
            continue;
        }
        let c = (0.5 * (a + b) - r.0) / (r.1 - r.0);
        let p = ((c * px as f64).floor() as i64).clamp(0, px - 1);
        match out.last_mut() {
            Some(g) if g.2 == p && g.1 == i => g.1 = i + 1,
            _ => out.push((i, i + 1, p)),
        }
    }
    out.into_iter().map(|g| (g.0, g.1)).collect()
}

/// The top colour level of a heat map cell (0 is the bottom); the index
/// after it is the transparent one of an embedded image.
const TOP: u8 = 254;

/// The colour of a heat map level.
fn level_color(level: u8) -> RGBColor {
    viridis(f64::from(level) / f64::from(TOP))
}

/// One merged heat map rectangle in data coordinates and its colour level.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Cell {
    x: (f64, f64),
    y: (f64, f64),
    level: u8,
}

/// The heat map as rectangles: columns and rows merged per pixel by their
/// maximum, then runs of one colour level merged up each column.
fn heat_cells(h: &Heatmap, db: bool, f: &Frame) -> Vec<Cell> {
    let ncol = h.x.len().min(h.z.len());
    let (xe, ye) = (edges(&h.x[..ncol], f.log_x), edges(&h.y, f.log_y));
    let (ux, uy) = f.u_box();
    let (cols, rows) = (pixel_groups(&xe, ux, f.px.0), pixel_groups(&ye, uy, f.px.1));
    let (lo, hi) = z_span(h, db);
    let clamp = |v: f64, r: (f64, f64)| v.clamp(r.0, r.1);
    let mut out = Vec::new();
    for &(c0, c1) in &cols {
        let x = (
            inv(f.log_x, clamp(xe[c0], ux)),
            inv(f.log_x, clamp(xe[c1], ux)),
        );
        let mut run: Option<Cell> = None;
        for &(r0, r1) in &rows {
            let z = h.z[c0..c1]
                .iter()
                .flat_map(|col| col.get(r0..r1.min(col.len())).unwrap_or(&[]))
                .copied()
                .filter(|v| v.is_finite())
                .fold(f64::NEG_INFINITY, f64::max);
            let level = z
                .is_finite()
                .then(|| (((z - lo) / (hi - lo)).clamp(0.0, 1.0) * f64::from(TOP)).round() as u8);
            let y = (clamp(ye[r0], uy), clamp(ye[r1], uy));
            match (&mut run, level) {
                (Some(c), Some(l)) if c.level == l && c.y.1 == y.0 => c.y.1 = y.1,
                _ => {
                    out.extend(run.take());
                    run = level.map(|level| Cell { x, y, level });
                }
            }
        }
        out.extend(run);
    }
    for c in &mut out {
        c.y = (inv(f.log_y, c.y.0), inv(f.log_y, c.y.1));
    }
    out
}

fn err<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> String {
    e.to_string()
}

/// A backend a figure is drawn on.
trait Canvas: DrawingBackend {
    /// Draw a heat map as one embedded image, not as its rectangles: in SVG
    /// a 10-minute waterfall's noisy floor would be ~180,000 elements
    /// (13 MB); the image is the same pixels in ~250 kB.
    const HEAT_AS_IMAGE: bool;
    /// Draw a line wider than a pixel as separate segments: the bitmap
    /// backend's polygon for a wide polyline spikes far out of the plot at
    /// the sharp turns of a decimated noisy series (its inner joins are not
    /// capped); SVG viewers join strokes themselves.
    const SPLIT_WIDE_LINES: bool;
}
impl Canvas for BitMapBackend<'_> {
    const HEAT_AS_IMAGE: bool = false;
    const SPLIT_WIDE_LINES: bool = true;
}
impl Canvas for SVGBackend<'_> {
    const HEAT_AS_IMAGE: bool = true;
    const SPLIT_WIDE_LINES: bool = false;
}

/// An axis type [`fill_chart`] can draw on: linear or logarithmic f64.
trait Scale: Ranged<ValueType = f64> + ValueFormatter<f64> {}
impl<T: Ranged<ValueType = f64> + ValueFormatter<f64>> Scale for T {}

type Chart<'a, DB, X, Y> = ChartContext<'a, DB, Cartesian2d<X, Y>>;
type Area<DB> = DrawingArea<DB, Shift>;

fn draw_mesh<DB: DrawingBackend, X: Scale, Y: Scale>(
    chart: &mut Chart<'_, DB, X, Y>,
    p: &Panel,
) -> Result<(), String> {
    chart
        .configure_mesh()
        .x_desc(p.x_label.as_str())
        .y_desc(p.y_label.as_str())
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 14))
        .y_label_formatter(&|v| tick(*v))
        .x_label_formatter(&|v| tick(*v))
        .draw()
        .map_err(err)
}

/// The shaded window and the greyed spans: full-height rectangles, each kind
/// with one legend entry. `grey` picks which.
fn draw_spans<DB: DrawingBackend, X: Scale, Y: Scale>(
    chart: &mut Chart<'_, DB, X, Y>,
    p: &Panel,
    f: &Frame,
    grey: bool,
) -> Result<(), String> {
    let (spans, label, fill, key): (Vec<(f64, f64)>, &str, _, _) = if grey {
        let (fill, key) = (
            RGBAColor(200, 200, 200, 0.55),
            RGBAColor(160, 160, 160, 0.7),
        );
        (p.grey.clone(), GREY_LABEL, fill, key)
    } else {
        let (fill, key) = (RGBAColor(255, 200, 0, 0.18), RGBAColor(255, 200, 0, 0.4));
        let Some((a, b, label)) = &p.shade else {
            return Ok(());
        };
        (vec![(*a, *b)], label.as_str(), fill, key)
    };
    let rects: Vec<_> = spans
        .iter()
        .map(|&(a, b)| (a.min(b).max(f.x.0), a.max(b).min(f.x.1)))
        .filter(|(a, b)| b > a)
        .map(|(a, b)| Rectangle::new([(a, f.y.0), (b, f.y.1)], fill.filled()))
        .collect();
    if rects.is_empty() {
        return Ok(());
    }
    chart
        .draw_series(rects)
        .map_err(err)?
        .label(label)
        .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 16, y + 5)], key.filled()));
    Ok(())
}

/// The points of a piece that land on a pixel other than the one before
/// (fewer to write, and no zero-length step for a wide line).
fn distinct_pixels(
    piece: Vec<(f64, f64)>,
    pixel: impl Fn(&(f64, f64)) -> (i32, i32),
) -> Vec<(f64, f64)> {
    let mut last = None;
    piece
        .into_iter()
        .filter(|p| {
            let q = Some(pixel(p));
            let new = q != last;
            last = q;
            new
        })
        .collect()
}

/// A line series' paths to draw: its clipped pieces without repeated pixels,
/// and on a [`Canvas`] that needs it, a wide line cut into single segments.
fn line_paths<DB: Canvas, X: Scale, Y: Scale>(
    chart: &Chart<'_, DB, X, Y>,
    s: &Series,
    f: &Frame,
) -> Vec<Vec<(f64, f64)>> {
    let pieces = line_pieces(s, f)
        .into_iter()
        .map(|piece| distinct_pixels(piece, |p| chart.backend_coord(p)))
        .filter(|piece| piece.len() > 1);
    if s.width > 1 && DB::SPLIT_WIDE_LINES {
        pieces
            .flat_map(|piece| piece.windows(2).map(<[_]>::to_vec).collect::<Vec<_>>())
            .collect()
    } else {
        pieces.collect()
    }
}

fn draw_one<DB: Canvas, X: Scale, Y: Scale>(
    chart: &mut Chart<'_, DB, X, Y>,
    s: &Series,
    f: &Frame,
) -> Result<(), String> {
    let color = PALETTE[s.color % PALETTE.len()];
    let style = color.mix(s.alpha).stroke_width(s.width);
    let key = color.mix(s.alpha.max(0.6));
    let anno = if s.style == Style::Points && !s.is_marker() {
        let r = s.width;
        let dots = point_cloud(s, f).into_iter();
        let anno = chart
            .draw_series(dots.map(|p| Circle::new(p, r, style.filled())))
            .map_err(err)?;
        anno.legend(move |(x, y)| Circle::new((x + 8, y), 3, key.filled()))
    } else {
        let w = if s.is_marker() {
            s.width
        } else {
            s.width.max(2)
        };
        let paths = line_paths(chart, s, f);
        let anno = chart
            .draw_series(paths.into_iter().map(|path| PathElement::new(path, style)))
            .map_err(err)?;
        anno.legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], key.stroke_width(w)))
    };
    anno.label(s.name.as_str());
    Ok(())
}

/// Everything inside one panel's chart, bottom to top: mesh, heat map,
/// shaded window, series, greyed spans, legend.
fn fill_chart<'a, DB: Canvas + 'a, X: Scale, Y: Scale>(
    chart: &mut Chart<'a, DB, X, Y>,
    p: &Panel,
    f: &Frame,
    index: usize,
) -> Result<Option<Embed>, String> {
    draw_mesh(chart, p)?;
    let embed = match &p.heatmap {
        Some(h) => draw_heat_map(chart, &heat_cells(h, p.heatmap_db, f), f, index)?,
        None => None,
    };
    draw_spans(chart, p, f, false)?;
    for s in &p.series {
        draw_one(chart, s, f)?;
    }
    draw_spans(chart, p, f, true)?;
    if p.series.is_empty() && p.shade.is_none() && p.grey.is_empty() {
        return Ok(embed);
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(err)?;
    Ok(embed)
}

/// An image to put in an SVG in place of a placeholder rectangle.
#[derive(Debug, Clone)]
struct Embed {
    /// The placeholder's fill attribute, unique in the figure.
    fill: String,
    /// The image as a `data:` URI.
    href: String,
}

/// The heat map's cells: as rectangles, or on a [`Canvas`] that wants them
/// as an image, as a placeholder over the plot area and the image (the
/// same pixels) to put there.
fn draw_heat_map<DB: Canvas, X: Scale, Y: Scale>(
    chart: &mut Chart<'_, DB, X, Y>,
    cells: &[Cell],
    f: &Frame,
    index: usize,
) -> Result<Option<Embed>, String> {
    if !DB::HEAT_AS_IMAGE {
        let rect = |c: &Cell| {
            Rectangle::new(
                [(c.x.0, c.y.0), (c.x.1, c.y.1)],
                level_color(c.level).filled(),
            )
        };
        chart.draw_series(cells.iter().map(rect)).map_err(err)?;
        return Ok(None);
    }
    let tl = chart.backend_coord(&(f.x.0, f.y.1));
    let br = chart.backend_coord(&(f.x.1, f.y.0));
    let (w, h) = (br.0 - tl.0, br.1 - tl.1);
    if w <= 0 || h <= 0 {
        return Ok(None);
    }
    let key = RGBColor(1, 2, index as u8);
    let area = [(f.x.0, f.y.0), (f.x.1, f.y.1)];
    chart
        .draw_series(std::iter::once(Rectangle::new(area, key.filled())))
        .map_err(err)?;
    let mut px = vec![TOP + 1; (w * h) as usize];
    for c in cells {
        let a = chart.backend_coord(&(c.x.0, c.y.1));
        let b = chart.backend_coord(&(c.x.1, c.y.0));
        let span = |a: i32, b: i32, n: i32| (a.min(b).clamp(0, n), a.max(b).clamp(0, n));
        let ((c0, c1), (r0, r1)) = (
            span(a.0 - tl.0, b.0 - tl.0, w),
            span(a.1 - tl.1, b.1 - tl.1, h),
        );
        for row in r0..r1 {
            px[(row * w + c0) as usize..(row * w + c1) as usize].fill(c.level);
        }
    }
    let png = indexed_png(w as usize, h as usize, &px);
    Ok(Some(Embed {
        fill: format!("fill=\"#0102{:02X}\"", key.2),
        href: format!("data:image/png;base64,{}", base64(&png)),
    }))
}

/// The heat map's colour bar, with its z ticks and label on the right.
fn draw_colour_bar<DB: DrawingBackend>(
    bar: &Area<DB>,
    h: &Heatmap,
    db: bool,
) -> Result<(), String> {
    let (lo, hi) = z_span(h, db);
    let mut chart = ChartBuilder::on(bar)
        .margin_left(12)
        .x_label_area_size(38)
        .right_y_label_area_size(BAR_W as i32 - 12 - 18)
        .build_cartesian_2d(0f64..1f64, lo..hi)
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .disable_y_mesh()
        .disable_x_axis()
        .y_desc(h.z_label.as_str())
        .label_style(("sans-serif", 12))
        .axis_desc_style(("sans-serif", 13))
        .y_label_formatter(&|v| tick(*v))
        .draw()
        .map_err(err)?;
    const STEPS: usize = 64;
    let z = |i: usize| lo + (hi - lo) * i as f64 / STEPS as f64;
    chart
        .draw_series((0..STEPS).map(|i| {
            let c = viridis((i as f64 + 0.5) / STEPS as f64);
            Rectangle::new([(0.0, z(i)), (1.0, z(i + 1))], c.filled())
        }))
        .map_err(err)?;
    Ok(())
}

/// The panel's title, and its chart area (left) and colour bar strip (right,
/// with a heat map).
fn panel_areas<DB: DrawingBackend>(
    area: &Area<DB>,
    p: &Panel,
) -> Result<(Area<DB>, Option<Area<DB>>), String> {
    let body = area
        .margin(8, 8, 8, 8)
        .titled(&p.title, ("sans-serif", 18))
        .map_err(err)?;
    if p.heatmap.is_none() {
        return Ok((body, None));
    }
    let w = body.dim_in_pixel().0;
    let (main, bar) = body.split_horizontally(w.saturating_sub(BAR_W) as i32);
    Ok((main, Some(bar)))
}

/// Draw panel `index` of a figure; a heat map image to embed comes back.
fn draw_panel<DB: Canvas>(
    area: &Area<DB>,
    p: &Panel,
    index: usize,
) -> Result<Option<Embed>, String> {
    let (main, bar) = panel_areas(area, p)?;
    let mut builder = ChartBuilder::on(&main);
    builder.x_label_area_size(38).y_label_area_size(78);
    // Building draws nothing; this one only measures the plot area.
    let probe: Chart<'_, DB, RangedCoordf64, RangedCoordf64> = builder
        .build_cartesian_2d(0f64..1f64, 0f64..1f64)
        .map_err(err)?;
    let f = Frame::new(p, probe.plotting_area().dim_in_pixel());
    let (x, y) = (f.x.0..f.x.1, f.y.0..f.y.1);
    let (b, i) = (&mut builder, index);
    let embed = match (p.log_x, p.log_y) {
        (false, false) => fill_chart(&mut b.build_cartesian_2d(x, y).map_err(err)?, p, &f, i),
        (true, false) => {
            let mut chart = b.build_cartesian_2d(x.log_scale(), y).map_err(err)?;
            fill_chart(&mut chart, p, &f, i)
        }
        (false, true) => {
            let mut chart = b.build_cartesian_2d(x, y.log_scale()).map_err(err)?;
            fill_chart(&mut chart, p, &f, i)
        }
        (true, true) => {
            let chart = b.build_cartesian_2d(x.log_scale(), y.log_scale());
            fill_chart(&mut chart.map_err(err)?, p, &f, i)
        }
    }?;
    if let (Some(bar), Some(h)) = (bar, &p.heatmap) {
        draw_colour_bar(&bar, h, p.heatmap_db)?;
    }
    Ok(embed)
}

/// Draw the panels row-major in `columns` columns; the images to embed (an
/// SVG's heat maps) come back.
fn draw<DB: Canvas>(
    root: Area<DB>,
    panels: &[Panel],
    columns: usize,
) -> Result<Vec<Embed>, String> {
    root.fill(&WHITE).map_err(err)?;
    let rows = panels.len().div_ceil(columns).max(1);
    let areas = root.split_evenly((rows, columns));
    let mut embeds = Vec::new();
    for (i, (a, p)) in areas.iter().zip(panels).enumerate() {
        embeds.extend(draw_panel(a, p, i)?);
    }
    root.present().map_err(err)?;
    Ok(embeds)
}

/// Put each image in place of its placeholder `<rect>`, keeping the
/// rectangle's position and size.
fn embed_images(svg: &mut String, embeds: &[Embed]) {
    for e in embeds {
        let Some(at) = svg.find(&e.fill) else {
            continue;
        };
        let (Some(start), Some(len)) = (svg[..at].rfind("<rect "), svg[at..].find("/>")) else {
            continue;
        };
        let geometry = svg[start + "<rect ".len()..at].replace(r#"opacity="1""#, "");
        let image = format!(
            r#"<image {} preserveAspectRatio="none" xmlns:xlink="http://www.w3.org/1999/xlink" xlink:href="{}""#,
            geometry.trim_end(),
            e.href
        );
        svg.replace_range(start..at + len, &image);
    }
}

/// An 8-bit indexed PNG of `w` × `h` levels: the palette is the heat map's
/// colours, index `TOP + 1` transparent; stored (uncompressed) deflate.
fn indexed_png(w: usize, h: usize, px: &[u8]) -> Vec<u8> {
    let mut raw = Vec::with_capacity((w + 1) * h);
    for row in px.chunks(w.max(1)).take(h) {
        raw.push(0);
        raw.extend_from_slice(row);
    }
    let mut z = vec![0x78, 0x01];
    let blocks: Vec<&[u8]> = raw.chunks(65_535).collect();
    for (i, b) in blocks.iter().enumerate() {
        let n = b.len() as u16;
        z.push(u8::from(i + 1 == blocks.len()));
        z.extend(n.to_le_bytes().iter().chain(&(!n).to_le_bytes()));
        z.extend_from_slice(b);
    }
    if blocks.is_empty() {
        z.extend([1, 0, 0, 0xff, 0xff]);
    }
    z.extend(adler32(&raw).to_be_bytes());
    let mut ihdr = (w as u32).to_be_bytes().to_vec();
    ihdr.extend((h as u32).to_be_bytes().iter().chain(&[8, 3, 0, 0, 0]));
    let mut plte: Vec<u8> = (0..=TOP)
        .flat_map(|l| <[u8; 3]>::from(level_color(l).rgb()))
        .collect();
    plte.extend([255, 255, 255]);
    let mut trns = vec![255u8; usize::from(TOP) + 2];
    trns[usize::from(TOP) + 1] = 0;
    let mut out = b"\x89PNG\r\n\x1a\n".to_vec();
    for (kind, data) in [
        (b"IHDR", ihdr),
        (b"PLTE", plte),
        (b"tRNS", trns),
        (b"IDAT", z),
        (b"IEND", vec![]),
    ] {
        out.extend((data.len() as u32).to_be_bytes());
        let start = out.len();
        out.extend(kind.iter().chain(&data));
        let crc = crc32(&out[start..]);
        out.extend(crc.to_be_bytes());
    }
    out
}

fn adler32(b: &[u8]) -> u32 {
    let (mut a, mut s) = (1u32, 0u32);
    for chunk in b.chunks(5552) {
        for &x in chunk {
            a += u32::from(x);
            s += a;
        }
        (a, s) = (a % 65_521, s % 65_521);
    }
    (s << 16) | a
}

fn crc32(b: &[u8]) -> u32 {
    let mut c = !0u32;
    for &x in b {
        c ^= u32::from(x);
        for _ in 0..8 {
            c = if c & 1 == 1 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
    }
    !c
}

fn base64(b: &[u8]) -> String {
    const ABC: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(b.len().div_ceil(3) * 4);
    for g in b.chunks(3) {
        let n = g
            .iter()
            .enumerate()
            .fold(0u32, |n, (i, &x)| n | u32::from(x) << (16 - 8 * i));
        for i in 0..4 {
            let c = if i <= g.len() {
                ABC[(n >> (18 - 6 * i) & 63) as usize]
            } else {
                b'='
            };
            out.push(char::from(c));
        }
    }
    out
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

/// Draw one file, SVG or (any other extension) PNG, atomically.
fn write_one(
    target: &Path,
    panels: &[Panel],
    columns: usize,
    size: (u32, u32),
) -> Result<(), Error> {
    let pending = crate::output::Pending::new(tmp_with_ext(target));
    let tmp = pending.path();
    let plotting = |m| std::io::Error::other(format!("plotting: {m}"));
    let res = if target.extension().is_some_and(|e| e == "svg") {
        let mut svg = String::new();
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        draw(root, panels, columns)
            .map_err(plotting)
            .and_then(|embeds| {
                embed_images(&mut svg, &embeds);
                std::fs::write(tmp, svg)
            })
    } else {
        let root = BitMapBackend::new(tmp, size).into_drawing_area();
        draw(root, panels, columns).map(|_| ()).map_err(plotting)
    };
    let res = res.and_then(|_| std::fs::rename(tmp, target));
    res.map_err(|source| {
        let _ = std::fs::remove_file(tmp);
        Error::Output {
            path: target.to_path_buf(),
            source,
        }
    })
}

/// Write `dir/stem.png` and `dir/stem.svg` (drawn at once, on two threads):
/// the panels row-major in `columns` columns of `cell` pixels each.
fn write_layout(
    dir: &Path,
    stem: &str,
    panels: &[Panel],
    columns: usize,
    cell: (u32, u32),
) -> Result<Vec<PathBuf>, Error> {
    register_fonts();
    let columns = columns.clamp(1, panels.len().max(1));
    let rows = panels.len().div_ceil(columns).max(1) as u32;
    let size = (cell.0.max(1) * columns as u32, cell.1.max(1) * rows);
    let (png, svg) = (
        dir.join(format!("{stem}.png")),
        dir.join(format!("{stem}.svg")),
    );
    // The two files side by side: each backend draws on its own thread.
    std::thread::scope(|s| {
        let drawing = s.spawn(|| write_one(&png, panels, columns, size));
        let svg_done = write_one(&svg, panels, columns, size);
        let png_done = drawing
            .join()
            .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
        png_done.and(svg_done)
    })?;
    Ok(vec![png, svg])
}

/// Write `dir/stem.png` and `dir/stem.svg` with the panels stacked, 1000 px
/// wide and 300 px a panel.
pub fn write_figure(dir: &Path, stem: &str, panels: &[Panel]) -> Result<Vec<PathBuf>, Error> {
    write_figure_sized(dir, stem, panels, FIGURE.0, FIGURE.1)
}

/// [`write_figure`] at `width` pixels wide and `height_per_panel` a panel.
pub fn write_figure_sized(
    dir: &Path,
    stem: &str,
    panels: &[Panel],
    width: u32,
    height_per_panel: u32,
) -> Result<Vec<PathBuf>, Error> {
    write_layout(dir, stem, panels, 1, (width, height_per_panel))
}

/// Write `dir/stem.png` and `dir/stem.svg` with the panels laid out
/// row-major in `columns` columns, each cell 500 × 400 px.
pub fn write_grid(
    dir: &Path,
    stem: &str,
    panels: &[Panel],
    columns: usize,
) -> Result<Vec<PathBuf>, Error> {
    write_grid_sized(dir, stem, panels, columns, CELL.0, CELL.1)
}

/// [`write_grid`] with cells `cell_width` × `cell_height` pixels.
pub fn write_grid_sized(
    dir: &Path,
    stem: &str,
    panels: &[Panel],
    columns: usize,
    cell_width: u32,
    cell_height: u32,
) -> Result<Vec<PathBuf>, Error> {
    write_layout(dir, stem, panels, columns, (cell_width, cell_height))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A scratch directory, removed on drop unless `DRUMVAL_KEEP_PLOTS` is set
    /// (to look at the figures).
    struct Scratch(PathBuf);
    impl Scratch {
        fn new(tag: &str) -> Self {
            let d = std::env::temp_dir().join(format!("drumval-{tag}-{}", std::process::id()));
            std::fs::create_dir_all(&d).unwrap();
            Self(d)
        }
    }
    impl Drop for Scratch {
        fn drop(&mut self) {
            if std::env::var_os("DRUMVAL_KEEP_PLOTS").is_some() {
                eprintln!("plots kept in {}", self.0.display());
            } else {
                let _ = std::fs::remove_dir_all(&self.0);
            }
        }
    }

    fn assert_written(files: &[PathBuf]) {
        assert_eq!(files.len(), 2);
        for f in files {
            let len = std::fs::metadata(f).unwrap().len();
            assert!(len > 5_000, "{} is only {len} bytes", f.display());
        }
    }

    fn ramp(n: usize, dt: f64) -> Vec<f64> {
        (0..n).map(|i| i as f64 * dt).collect()
    }

    /// A 10-minute, 200 Hz log's time axis and a noisy 1x signal on it.
    fn signal(n: usize, phase: f64) -> (Vec<f64>, Vec<f64>) {
        let t = ramp(n, 0.005);
        let y = t
            .iter()
            .enumerate()
            .map(|(i, &t)| {
                let noise = ((i * 7919 % 1000) as f64 / 1000.0 - 0.5) * 2e-4;
                1e-3 * (2.0 * std::f64::consts::PI * 12.0 * t + phase).sin() + noise
            })
            .collect();
        (t, y)
    }

    /// A resonance at 12 Hz on a log amplitude axis, with its 1x marker.
    fn spectrum_panel(n: usize) -> Panel {
        let f = ramp(n, 0.05);
        let a: Vec<f64> = f
            .iter()
            .map(|f| 1e-3 / (1.0 + (f - 12.0).powi(2)))
            .collect();
        let mut p = Panel::new("spectrum", "f [Hz]", "amplitude [m]")
            .with(Series::new("measured", &f[1..], &a[1..], 0))
            .with(Series::vline("1x = 12 Hz", 12.0, 2));
        p.log_y = true;
        p
    }

    fn waterfall(cols: usize, rows: usize) -> Heatmap {
        let x = ramp(cols, 0.5);
        let y = ramp(rows, 0.5);
        // A noise floor 40 dB under the 1x line, in the colour span: the
        // worst case for merging cells.
        let z = x
            .iter()
            .enumerate()
            .map(|(i, &t)| {
                let f1 = 2.0 + 10.0 * (t / 600.0);
                y.iter()
                    .enumerate()
                    .map(|(j, &f)| {
                        let line = |c: f64, a: f64| a * (-((f - c) / 0.6).powi(2)).exp();
                        let floor = 1e-5 * (1.0 + ((i * 7919 + j * 104_729) % 997) as f64 / 997.0);
                        let amp = floor + line(f1, 1e-3) + line(2.0 * f1, 2e-4) + line(37.0, 5e-5);
                        20.0 * amp.log10()
                    })
                    .collect()
            })
            .collect();
        Heatmap {
            x,
            y,
            z,
            z_label: "amplitude [dB re 1 m]".into(),
        }
    }

    fn waterfall_panel(cols: usize, rows: usize) -> Panel {
        let h = waterfall(cols, rows);
        let f1: Vec<f64> = h.x.iter().map(|t| 2.0 + 10.0 * t / 600.0).collect();
        let f2: Vec<f64> = f1.iter().map(|f| 2.0 * f).collect();
        let t = h.x.clone();
        let mut p = Panel::new("y waterfall", "t [s]", "f [Hz]")
            .with(Series::new("1x", &t, &f1, 3).alpha(0.8))
            .with(Series::new("2x", &t, &f2, 1).alpha(0.8))
            .with(Series::hline("natural frequency 37 Hz", 37.0, 5).width(2));
        p.heatmap = Some(h);
        p.heatmap_db = true;
        p
    }

    fn orbit_panel(n: usize) -> Panel {
        let (_, y) = signal(n, 0.0);
        let (_, z) = signal(n, 1.2);
        let z: Vec<f64> = z.iter().map(|v| 0.4 * v).collect();
        let sim_y: Vec<f64> = y.iter().map(|v| 0.9 * v).collect();
        let mut p = Panel::new("orbit", "y [m]", "z [m]")
            .with(Series::points("measured", &y, &z, 0).alpha(0.15))
            .with(Series::new("simulated", &sim_y, &z, 1));
        p.equal_axes = true;
        p
    }

    #[test]
    fn span_range_ignores_samples_outside_the_span() {
        let x = ramp(11, 1.0);
        let mut y = x.clone();
        y[0] = -1e6;
        y[10] = 1e6;
        assert_eq!(span_range(&x, &y, 2.0, 7.0), (2.0 - 0.25, 7.0 + 0.25));
        assert_eq!(span_range(&x, &y, 20.0, 30.0), (0.0, 1.0));
        let p = Panel::new("", "", "")
            .with(Series::new("a", &x, &y, 0))
            .with(Series::vline("marker", 5.0, 1))
            .with(Series::hline("level", 1e3, 1));
        assert_eq!(p.y_range_from(2.0, 7.0), (2.0 - 0.25, 7.0 + 0.25));
    }

    #[test]
    fn fixed_ranges_are_honoured() {
        let x = ramp(101, 1.0);
        let mut p = Panel::new("", "", "").with(Series::new("a", &x, &x, 0));
        p.x_range = Some((10.0, 20.0));
        p.y_range = Some((-1.0, 1.0));
        assert_eq!(panel_ranges(&p), ((10.0, 20.0), (-1.0, 1.0)));
        // A fixed x range alone scales y by the samples inside it.
        p.y_range = None;
        assert_eq!(panel_ranges(&p), ((10.0, 20.0), (9.5, 20.5)));
        // Reversed or empty fixed ranges still give a drawable axis.
        p.x_range = Some((20.0, 10.0));
        assert_eq!(panel_ranges(&p).0, (10.0, 20.0));
        p.log_x = true;
        p.x_range = Some((-1.0, 10.0));
        assert_eq!(panel_ranges(&p).0, (1.0, 10.0));
        // Data outside is clipped to the box, not drawn at its edge.
        let f = Frame {
            x: (10.0, 20.0),
            y: (9.5, 20.5),
            log_x: false,
            log_y: false,
            px: (900, 250),
        };
        let pieces = line_pieces(&Series::new("a", &x, &x, 0), &f);
        assert_eq!(pieces.len(), 1);
        let (a, b) = (pieces[0][0], *pieces[0].last().unwrap());
        assert!((a.0 - 10.0).abs() < 1e-12 && (b.0 - 20.0).abs() < 1e-12);
        let dots = point_cloud(&Series::points("p", &x, &x, 0), &f);
        assert_eq!(dots.len(), 11);
    }

    #[test]
    fn clipping_breaks_a_line_where_it_leaves_the_box() {
        let pts = [
            (0.0, 0.0),
            (2.0, 2.0),
            (4.0, 0.0),
            (f64::NAN, 0.5),
            (0.5, 0.5),
        ];
        let pieces = clip_polyline(&pts, (0.0, 4.0), (0.0, 1.0));
        assert_eq!(
            pieces,
            vec![vec![(0.0, 0.0), (1.0, 1.0)], vec![(3.0, 1.0), (4.0, 0.0)]]
        );
        assert!(clip_polyline(&[(5.0, 5.0), (6.0, 6.0)], (0.0, 1.0), (0.0, 1.0)).is_empty());
    }

    #[test]
    fn equal_axes_give_equal_units_per_pixel() {
        for (x, y, px) in [
            ((-1.0, 1.0), (-0.1, 0.1), (900, 250)),
            ((0.0, 1e-3), (-5.0, 5.0), (400, 300)),
        ] {
            let (ex, ey) = equal_units(x, y, px);
            let (ux, uy) = ((ex.1 - ex.0) / px.0 as f64, (ey.1 - ey.0) / px.1 as f64);
            assert!((ux - uy).abs() <= 1e-12 * ux.max(uy), "{ux} vs {uy}");
            assert!(ex.0 <= x.0 && ex.1 >= x.1 && ey.0 <= y.0 && ey.1 >= y.1);
            let mid = |r: (f64, f64)| 0.5 * (r.0 + r.1);
            assert!((mid(ex) - mid(x)).abs() < 1e-12 && (mid(ey) - mid(y)).abs() < 1e-12);
        }
        let f = Frame::new(&orbit_panel(2000), (400, 300));
        let (ux, uy) = ((f.x.1 - f.x.0) / 400.0, (f.y.1 - f.y.0) / 300.0);
        assert!((ux - uy).abs() <= 1e-12 * ux);
    }

    #[test]
    fn heat_map_is_merged_to_one_cell_per_pixel() {
        let h = waterfall(1200, 200);
        let f = Frame::new(
            &Panel {
                heatmap: Some(h.clone()),
                ..Panel::new("", "", "")
            },
            (800, 150),
        );
        assert!((f.x.0 + 0.25).abs() < 1e-12 && (f.y.1 - 99.75).abs() < 1e-12);
        let cells = heat_cells(&h, true, &f);
        let cols = pixel_groups(&edges(&h.x, false), f.x, 800);
        assert_eq!(cols.len(), 800);
        assert!(cells.len() <= 800 * 150, "{} cells", cells.len());
        let (lo, hi) = z_span(&h, true);
        assert!((hi - lo - DB_SPAN).abs() < 1e-9);
        let top = cells.iter().map(|c| c.level).max();
        assert_eq!(top, Some(TOP));
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(253, 231, 37));
    }

    #[test]
    fn every_new_kind_of_panel_is_written() {
        let dir = Scratch::new("plots-kinds");
        // A slow swing, and at the ends the ringing the grey spans mark, well
        // outside the fixed y range.
        let t = ramp(24_000, 0.005);
        let ring = |t: f64| 5e-3 * (-t / 1.5).exp() * (2.0 * std::f64::consts::PI * 3.0 * t).cos();
        let swing = |t: f64, ph: f64| 1e-3 * (2.0 * std::f64::consts::PI * 0.1 * t + ph).sin();
        let y: Vec<f64> = t
            .iter()
            .map(|&t| swing(t, 0.0) + ring(t) + ring(120.0 - t))
            .collect();
        let s: Vec<f64> = t.iter().map(|&t| 0.9 * swing(t, 0.3)).collect();
        let mut ranged = Panel::new("fixed ranges, greyed edges", "t [s]", "y [m]")
            .with(Series::new("measured", &t, &y, 0))
            .with(Series::new("simulated", &t, &s, 1).width(2).alpha(0.7))
            .with(Series::hline("zero", 0.0, 5));
        ranged.grey = vec![(0.0, 5.0), (115.0, 120.0)];
        ranged.shade = Some((20.0, 100.0, "steady window".into()));
        ranged.x_range = Some((-2.0, 122.0));
        ranged.y_range = Some(ranged.y_range_from(5.0, 115.0));
        let mut spectrum = spectrum_panel(3000);
        spectrum.log_x = true;
        let files = write_figure(dir.0.as_path(), "ranged", &[ranged, spectrum]).unwrap();
        assert_written(&files);
        let grid = [orbit_panel(24_000), orbit_panel(2_000)];
        assert_written(&write_grid(&dir.0, "orbits", &grid, 2).unwrap());
        let files =
            write_figure_sized(&dir.0, "waterfall", &[waterfall_panel(300, 200)], 1000, 400);
        assert_written(&files.unwrap());
    }

    /// The analyze report's figures at full size: prints the time, asserts
    /// none (the machine is shared).
    #[test]
    fn a_ten_minute_log_plots_quickly() {
        let dir = Scratch::new("plots-timing");
        let n = 120_000;
        let (t, y) = signal(n, 0.0);
        let (_, s) = signal(n, 0.4);
        let pair = |name: &str| {
            let mut p = Panel::new(name, "t [s]", "y [m]")
                .with(Series::new("measured", &t, &y, 0))
                .with(Series::new("simulated", &t, &s, 1));
            p.grey = vec![(0.0, 5.0), (595.0, 600.0)];
            p.shade = Some((60.0, 540.0, "steady window".into()));
            p.y_range = Some(p.y_range_from(5.0, 595.0));
            p
        };
        let three = || [pair("y"), pair("z"), pair("alpha")];
        let spec = spectrum_panel(6000);
        // The figures, built before the clock starts: it times the drawing.
        let figures: Vec<(&str, Vec<Panel>, usize)> = vec![
            ("comparison", three().into(), 1),
            ("residuals", three().into(), 1),
            ("theta", vec![pair("theta 1, 2"), pair("theta 3, 4")], 1),
            ("tub_speed", vec![pair("speed")], 1),
            ("spectrum", vec![spec.clone(), spec], 1),
            ("orbit", vec![orbit_panel(n), orbit_panel(n)], 2),
            ("waterfall", vec![waterfall_panel(1200, 200)], 1),
            (
                "mixed",
                vec![pair("y"), orbit_panel(n), waterfall_panel(1200, 200)],
                1,
            ),
        ];
        let mut files = Vec::new();
        let mut each = Vec::new();
        let started = std::time::Instant::now();
        for (stem, panels, columns) in &figures {
            let t0 = std::time::Instant::now();
            files.extend(
                write_grid_sized(&dir.0, stem, panels, *columns, 1000 / *columns as u32, 300)
                    .unwrap(),
            );
            each.push(format!("{stem} {:.0}", t0.elapsed().as_secs_f64() * 1e3));
        }
        let took = started.elapsed();
        let bytes: u64 = files
            .iter()
            .map(|f| std::fs::metadata(f).unwrap().len())
            .sum();
        eprintln!(
            "{} figures ({} files, {:.1} MB) written in {:.0} ms ({} ms)",
            figures.len(),
            files.len(),
            bytes as f64 / 1e6,
            took.as_secs_f64() * 1e3,
            each.join(", ")
        );
        assert_written(&files[..2]);
    }
}
