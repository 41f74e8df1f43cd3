//! Heat maps (a waterfall): the colour map (viridis, over [max − 60 dB,
//! max] for a map in dB), and the cells merged to at most one rectangle per
//! pixel column and row (by the maximum), then by runs of one colour level
//! up each column.

use plotters::style::RGBColor;

use super::axes::{edges, inv};
use super::frame::Frame;
use super::panel::{Heatmap, DB_SPAN};

/// Viridis, by nine stops and linear interpolation; `t` in [0, 1].
pub(super) fn viridis(t: f64) -> RGBColor {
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
pub(super) fn z_span(h: &Heatmap, db: bool) -> (f64, f64) {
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

/// Cells grouped by the pixel their centre falls in, as index ranges
/// `[i0, i1)`, over an axis of `px` pixels spanning `r` (drawing scale);
/// cells outside the range or with non-finite edges are left out.
pub(super) fn pixel_groups(e: &[f64], r: (f64, f64), px: u32) -> Vec<(usize, usize)> {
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
pub(super) const TOP: u8 = 254;

/// The colour of a heat map level.
pub(super) fn level_color(level: u8) -> RGBColor {
    viridis(f64::from(level) / f64::from(TOP))
}

/// The colours of an embedded heat map image: each level's, then (for the
/// transparent index `TOP + 1`) white.
pub(super) fn image_palette() -> Vec<[u8; 3]> {
    let rgb = |l| {
        let RGBColor(r, g, b) = level_color(l);
        [r, g, b]
    };
    let mut p: Vec<[u8; 3]> = (0..=TOP).map(rgb).collect();
    p.push([255, 255, 255]);
    p
}

/// One merged heat map rectangle in data coordinates and its colour level.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Cell {
    /// The x span in data units.
    pub(super) x: (f64, f64),
    /// The y span in data units.
    pub(super) y: (f64, f64),
    /// The colour level, 0 to [`TOP`].
    pub(super) level: u8,
}

/// The heat map as rectangles: columns and rows merged per pixel by their
/// maximum, then runs of one colour level merged up each column.
pub(super) fn heat_cells(h: &Heatmap, db: bool, f: &Frame) -> Vec<Cell> {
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
