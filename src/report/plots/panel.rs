//! The panel model: a [`Panel`] is one chart of a figure, holding line
//! series, point clouds (a faint orbit cloud is [`Style::Points`] with a
//! low alpha), vertical and horizontal marker lines, a shaded window,
//! greyed x spans (a log's ends, where the zero-phase filter chain rings)
//! and, for a waterfall, a [`Heatmap`] under the lines. What it says, not
//! how it is drawn: the ranges are worked out in [`super::frame`], the
//! drawing in [`super::draw`].

use super::axes::{range, y_auto};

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
    /// A small dot per sample, at most one per pixel of the plot area
    /// (thinned to [`MAX_POINTS`] by an even stride beyond that).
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
    pub(super) fn is_marker(&self) -> bool {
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

/// The y values of the samples whose x lies in `[lo, hi]`.
pub(super) fn in_span<'a>(
    x: &'a [f64],
    y: &'a [f64],
    lo: f64,
    hi: f64,
) -> impl Iterator<Item = f64> + 'a {
    x.iter()
        .zip(y)
        .filter(move |(x, _)| (lo..=hi).contains(*x))
        .map(|(_, y)| *y)
}

/// The most dots a [`Style::Points`] series draws; longer ones are thinned
/// by an even stride.
pub const MAX_POINTS: usize = 20_000;

/// The legend entry of [`Panel::grey`].
pub(super) const GREY_LABEL: &str = "edges (filter ringing)";
/// The heat map's colour span with [`Panel::heatmap_db`].
pub(super) const DB_SPAN: f64 = 60.0;
