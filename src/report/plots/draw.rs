//! Drawing with plotters: a figure's panels on a backend (the bitmap one
//! for PNG, the SVG one), each panel's mesh, heat map and colour bar,
//! shaded window, series, greyed spans and legend, bottom to top. On SVG a
//! heat map is a placeholder rectangle and an [`Embed`] of its pixels as an
//! indexed PNG, put in its place by [`super::write`].

use plotters::coord::ranged1d::ValueFormatter;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::axes::tick;
use super::clip::{line_pieces, point_cloud};
use super::frame::Frame;
use super::heat::{heat_cells, image_palette, level_color, viridis, z_span, Cell, TOP};
use super::panel::{Heatmap, Panel, Series, Style, GREY_LABEL};
use super::png;

/// The series colours, by [`Series::color`] modulo their number.
const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(90, 90, 90),
];

/// The width of a heat map panel's colour bar strip, labels included.
const BAR_W: u32 = 100;

/// A drawing error as text.
fn err<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> String {
    e.to_string()
}

/// A backend a figure is drawn on.
pub(super) trait Canvas: DrawingBackend {
    /// Draw a heat map as one embedded image, not as its rectangles: in SVG
    /// a long waterfall's noisy floor would be an element for nearly every
    /// pixel cell; the image holds the same pixels in a small part of the
    /// size.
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
    f: &Frame,
) -> Result<(), String> {
    let (fx, fy) = (*f, *f);
    chart
        .configure_mesh()
        .x_desc(p.x_label.as_str())
        .y_desc(p.y_label.as_str())
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 14))
        .y_label_formatter(&move |v| tick(*v, fy.y, fy.log_y))
        .x_label_formatter(&move |v| tick(*v, fx.x, fx.log_x))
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
    draw_mesh(chart, p, f)?;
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
pub(super) struct Embed {
    /// The placeholder's fill attribute, unique in the figure.
    pub(super) fill: String,
    /// The image as a `data:` URI.
    pub(super) href: String,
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
    let image = png::indexed((w as u32, h as u32), &px, &image_palette(), TOP + 1);
    Ok(Some(Embed {
        fill: format!("fill=\"#0102{:02X}\"", key.2),
        href: png::data_uri(&image.map_err(|e| e.to_string())?),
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
        .y_label_formatter(&|v| tick(*v, (lo, hi), false))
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
pub(super) fn draw<DB: Canvas>(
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
