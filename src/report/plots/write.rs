//! Writing figures: the panels drawn row-major into a grid of cells, to
//! `stem.png` and `stem.svg` at once on two threads, each written whole
//! through [`crate::output::write_atomic`]. The PNG is the bitmap
//! backend's pixels encoded with the `png` crate; the SVG has each heat map
//! placeholder replaced by its embedded image. [`render_png`] draws the
//! same PNG into memory, for a page that embeds it without the files. Text is drawn with DejaVu
//! Sans from the `dejavu` crate, registered once with plotters' `ab_glyph`
//! backend, so nothing depends on system fonts.

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::prelude::*;

use super::draw::{draw, Embed};
use super::panel::Panel;
use super::png;
use crate::error::Error;
use crate::output::write_atomic;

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

/// Width and height of one figure panel ([`write_figure`]) and of one grid
/// cell ([`write_grid`]).
const FIGURE: (u32, u32) = (1000, 300);
const CELL: (u32, u32) = (500, 400);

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

/// Draw one file, SVG or (any other extension) PNG, and write it with
/// [`crate::output::write_atomic`].
fn write_one(
    target: &Path,
    panels: &[Panel],
    columns: usize,
    size: (u32, u32),
) -> Result<(), Error> {
    let plotting = |m| Error::output(target, std::io::Error::other(format!("plotting: {m}")));
    if target.extension().is_some_and(|e| e == "svg") {
        let mut svg = String::new();
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        let embeds = draw(root, panels, columns).map_err(plotting)?;
        embed_images(&mut svg, &embeds);
        write_atomic(target, |w| w.write_all(svg.as_bytes()))
    } else {
        let mut rgb = vec![0u8; size.0 as usize * size.1 as usize * 3];
        let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        draw(root, panels, columns).map_err(plotting)?;
        write_atomic(target, |w| png::write_rgb(w, size, &rgb))
    }
}

/// The pixel size of `panels` laid out in `columns` columns of `cell`.
fn layout_size(panels: &[Panel], columns: usize, cell: (u32, u32)) -> (usize, (u32, u32)) {
    let columns = columns.clamp(1, panels.len().max(1));
    let rows = panels.len().div_ceil(columns).max(1) as u32;
    (
        columns,
        (cell.0.max(1) * columns as u32, cell.1.max(1) * rows),
    )
}

/// The PNG bytes of `panels` as [`write_figure`] (one column) or
/// [`write_grid`] (more) draws them, for a page to embed.
pub fn render_png(panels: &[Panel], columns: usize) -> Result<Vec<u8>, Error> {
    register_fonts();
    let cell = if columns <= 1 { FIGURE } else { CELL };
    let (columns, size) = layout_size(panels, columns, cell);
    let mut rgb = vec![0u8; size.0 as usize * size.1 as usize * 3];
    let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
    draw(root, panels, columns).map_err(|m| Error::Internal(format!("plotting: {m}")))?;
    let mut out = Vec::new();
    png::write_rgb(&mut out, size, &rgb).map_err(|e| Error::Internal(e.to_string()))?;
    Ok(out)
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
    let (columns, size) = layout_size(panels, columns, cell);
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
