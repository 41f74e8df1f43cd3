//! Clipping and decimation: a line series is cut to the plot area
//! (Liang–Barsky, a non-finite sample breaking the line) and, along an
//! ascending x, decimated to per-pixel min/max pairs, which keeps every
//! peak; a point cloud keeps one dot per pixel of the plot area (so an
//! orbit's SVG holds no more circles than it shows), thinned by an even
//! stride to [`MAX_POINTS`] beyond that.

use super::frame::Frame;
use super::panel::{Series, MAX_POINTS};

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
pub(super) fn thin(x: &[f64], y: &[f64], max: usize) -> Vec<(f64, f64)> {
    let n = x.len().min(y.len());
    let stride = n.div_ceil(max.max(1)).max(1);
    (0..n).step_by(stride).map(|i| (x[i], y[i])).collect()
}

/// The part `[t0, t1]` of the segment `p → q` inside the box (Liang–Barsky).
pub(super) fn clip_segment(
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
pub(super) fn clip_polyline(
    pts: &[(f64, f64)],
    xr: (f64, f64),
    yr: (f64, f64),
) -> Vec<Vec<(f64, f64)>> {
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
/// x ascends (see [`super::Style::Line`]).
pub(super) fn line_pieces(s: &Series, f: &Frame) -> Vec<Vec<(f64, f64)>> {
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

/// A point series as the dots it draws: the samples inside the frame, one
/// per pixel of the plot area (the first to land on it), thinned by an even
/// stride to [`MAX_POINTS`] if there are still more.
pub(super) fn point_cloud(s: &Series, f: &Frame) -> Vec<(f64, f64)> {
    let ((u0, u1), (v0, v1)) = f.u_box();
    let (w, h) = (f64::from(f.px.0.max(1)), f64::from(f.px.1.max(1)));
    let mut seen = std::collections::HashSet::new();
    let pts: Vec<(f64, f64)> =
        s.x.iter()
            .zip(&s.y)
            .map(|(x, y)| (*x, *y))
            .filter(|&p| {
                let (u, v) = f.scaled(p);
                let pixel = (
                    ((u - u0) / (u1 - u0) * w).floor() as i64,
                    ((v - v0) / (v1 - v0) * h).floor() as i64,
                );
                f.contains_u((u, v)) && seen.insert(pixel)
            })
            .collect();
    let (x, y): (Vec<f64>, Vec<f64>) = pts.into_iter().unzip();
    thin(&x, &y, MAX_POINTS)
}
