//! The plots' unit tests: ranges, clipping, equal axes, heat map merging,
//! and every kind of panel written as PNG and SVG.

use std::path::PathBuf;

use super::axes::edges;
use super::clip::{clip_polyline, line_pieces, point_cloud};
use super::frame::{equal_units, panel_ranges, Frame};
use super::heat::{heat_cells, pixel_groups, viridis, z_span, TOP};
use super::panel::span_range;
use super::panel::{Heatmap, Panel, Series, DB_SPAN};
use super::write::{write_figure, write_figure_sized, write_grid, write_grid_sized};
use plotters::style::RGBColor;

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
    let files = write_figure_sized(&dir.0, "waterfall", &[waterfall_panel(300, 200)], 1000, 400);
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
            write_grid_sized(&dir.0, stem, panels, *columns, 1000 / *columns as u32, 300).unwrap(),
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
