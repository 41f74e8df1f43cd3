//! Plots with plotters: figures of panels, written as PNG and SVG.
//!
//! A [`Panel`] (`panel`) is one chart: line series, point clouds, marker
//! lines, a shaded window, greyed x spans and, for a waterfall, a heat map
//! with a colour bar under the lines. Axes (`axes`, `frame`) can be
//! logarithmic, fixed to a range (data outside it is clipped at the plot
//! area's edge, `clip`) or held to equal units on x and y (orbits).
//! [`write_figure`] stacks panels, [`write_figure_sized`] does so at a
//! chosen size and [`write_grid`] lays them out in columns (`write`).
//!
//! Long line series along an ascending x are decimated to per-pixel
//! min/max pairs, which keeps every peak (a line that turns back, an
//! orbit, keeps its last [`MAX_POINTS`] samples); point clouds keep one
//! dot per pixel, thinned by an even stride to [`MAX_POINTS`] beyond that;
//! a heat map (`heat`) is merged to at most one rectangle per pixel column
//! and row (by the maximum), and in the SVG it is one embedded image of
//! those same pixels (`png`). [`render_png`] draws a figure into memory.
//!
//! The files depend on one another in one direction: `axes` ← `panel` ←
//! `frame` ← `clip`, `heat` ← `draw` ← `write`, with `png` a leaf.

mod axes;
mod clip;
mod draw;
mod frame;
mod heat;
mod panel;
pub(crate) mod png;
mod write;

#[cfg(test)]
mod tests;

pub use clip::decimate;
pub use panel::{span_range, Heatmap, Panel, Series, Style, MAX_POINTS};
pub use write::{
    register_fonts, render_png, write_figure, write_figure_sized, write_grid, write_grid_sized,
};
