//! The frame a panel is drawn in: its x and y ranges (fixed, the heat
//! map's extent or the data's), widened to equal units on both axes for an
//! orbit, with the axes' scales and the plot area's size in pixels.

use super::axes::{extent, fwd, inv, log_x_auto, range, sane, y_auto};
use super::panel::{in_span, Panel};

/// The panel's ranges before [`equal_units`]: the fixed ones where given,
/// else the heat map's extent, else the data's (y from the samples inside
/// a fixed x range).
pub(super) fn panel_ranges(p: &Panel) -> ((f64, f64), (f64, f64)) {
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
pub(super) fn equal_units(
    x: (f64, f64),
    y: (f64, f64),
    px: (u32, u32),
) -> ((f64, f64), (f64, f64)) {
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
pub(super) struct Frame {
    /// The x range in data units.
    pub(super) x: (f64, f64),
    /// The y range in data units.
    pub(super) y: (f64, f64),
    /// A logarithmic x axis.
    pub(super) log_x: bool,
    /// A logarithmic y axis.
    pub(super) log_y: bool,
    /// The plot area's width and height in pixels.
    pub(super) px: (u32, u32),
}

impl Frame {
    /// The frame of panel `p` drawn in a plot area of `px` pixels.
    pub(super) fn new(p: &Panel, px: (u32, u32)) -> Self {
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
    pub(super) fn scaled(self, (x, y): (f64, f64)) -> (f64, f64) {
        (fwd(self.log_x, x), fwd(self.log_y, y))
    }
    /// A point on the drawing scales back in data units.
    pub(super) fn unscaled(self, (u, v): (f64, f64)) -> (f64, f64) {
        (inv(self.log_x, u), inv(self.log_y, v))
    }
    /// The x and y ranges on the drawing scales.
    pub(super) fn u_box(self) -> ((f64, f64), (f64, f64)) {
        let (a, b) = self.scaled((self.x.0, self.y.0));
        let (c, d) = self.scaled((self.x.1, self.y.1));
        ((a, c), (b, d))
    }
    /// Whether a point on the drawing scales lies inside the ranges.
    pub(super) fn contains_u(self, (u, v): (f64, f64)) -> bool {
        let ((a, c), (b, d)) = self.u_box();
        (a..=c).contains(&u) && (b..=d).contains(&v)
    }
}
