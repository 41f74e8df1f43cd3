//! File-level tasks behind the `filter` and `integrate` commands: read a
//! column from a log (or any CSV with `#` comments and a header), run the
//! signal stage on it, and write the result atomically.

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::ingest::{self, IngestError, IngestOptions, Recording};
use crate::signal::{butter, Band, Chain, ChainConfig, FiltFilt, Method};

/// A column and its sample rate, read from a file.
pub struct Column {
    pub recording: Recording,
    pub name: String,
    pub data: Vec<f64>,
    pub fs: f64,
}

/// Read column `name` from `path`; the rate is `fs` if given, else the file's
/// time base (a `t` column, a clock, or `--rate`).
pub fn read_column(
    path: &Path,
    name: &str,
    fs: Option<f64>,
    opts: &IngestOptions,
) -> Result<Column> {
    let rec = ingest::load(path, opts)?;
    let ch = rec.channel_by_name(name).ok_or_else(|| {
        Error::Ingest(IngestError::Column {
            path: path.to_path_buf(),
            detail: format!(
                "no column '{name}'; expected one of: {}",
                rec.channels
                    .iter()
                    .map(|c| c.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        })
    })?;
    let data = ch.data.clone();
    let name = ch.name.clone();
    let fs = match fs {
        Some(f) if f.is_finite() && f > 0.0 => f,
        Some(f) => return Err(Error::Signal(crate::signal::SignalError::Rate(f))),
        None => rec.require_rate()?,
    };
    Ok(Column {
        recording: rec,
        name,
        data,
        fs,
    })
}

/// What `filter` does.
pub struct FilterJob {
    pub input: PathBuf,
    pub column: String,
    pub fs: Option<f64>,
    pub band: Band,
    pub order: usize,
    pub causal: bool,
    pub out: PathBuf,
}

/// Filter one column and write `t,filtered`.
pub fn filter(job: &FilterJob, opts: &IngestOptions) -> Result<Column> {
    let col = read_column(&job.input, &job.column, job.fs, opts)?;
    let sos = butter(job.order, job.band, col.fs)?;
    let y = if job.causal {
        crate::signal::sosfilt(&sos, &col.data)
    } else {
        FiltFilt::new(sos, None).apply(&col.data)?
    };
    let t = time_for(&col);
    crate::report::write_csv(&job.out, &["t", "filtered"], &[&t, &y])?;
    Ok(col)
}

/// What `integrate` does.
pub struct IntegrateJob {
    pub input: PathBuf,
    pub column: String,
    pub fs: Option<f64>,
    pub chain: ChainConfig,
    pub times: u32,
    pub out: PathBuf,
}

/// Run the paper's chain (or the spectral integrator) on one column and
/// write `t,input,velocity[,displacement]`.
pub fn integrate(job: &IntegrateJob, opts: &IngestOptions) -> Result<Column> {
    if !(1..=2).contains(&job.times) {
        return Err(Error::Signal(crate::signal::SignalError::Invalid(format!(
            "--times {}: expected 1 or 2",
            job.times
        ))));
    }
    let col = read_column(&job.input, &job.column, job.fs, opts)?;
    let mut chain = Chain::new(job.chain.clone(), col.fs)?;
    let out = chain.run(&col.data, job.times)?;
    let t = time_for(&col);
    if job.times == 1 {
        crate::report::write_csv(
            &job.out,
            &["t", "input", "velocity"],
            &[&t, &col.data, &out.velocity],
        )?;
    } else {
        crate::report::write_csv(
            &job.out,
            &["t", "input", "velocity", "displacement"],
            &[&t, &col.data, &out.velocity, &out.displacement],
        )?;
    }
    Ok(col)
}

/// Sample times: the file's own where its rate was used, else `k/fs`.
fn time_for(col: &Column) -> Vec<f64> {
    let rec = &col.recording;
    match rec.timebase.sample_rate_hz {
        Some(r) if (r - col.fs).abs() <= 1e-9 * r => rec.time.clone(),
        _ => (0..col.data.len()).map(|i| i as f64 / col.fs).collect(),
    }
}

/// Parse `--method`.
pub fn parse_method(s: &str) -> std::result::Result<Method, String> {
    match s {
        "trapezoid" => Ok(Method::Trapezoid),
        "spectral" => Ok(Method::Spectral),
        _ => Err(format!("--method '{s}': expected trapezoid or spectral")),
    }
}

/// What `simulate` does.
pub struct SimulateJob {
    pub params: crate::model::Params,
    pub direction: crate::model::Direction,
    pub duration_s: f64,
    pub fs: f64,
    pub rtol: f64,
    pub method: crate::model::Method,
    pub out: PathBuf,
    pub plots: Option<PathBuf>,
}

/// Simulate a run from rest and write the CSV (`t,y,z,alpha`, the rates,
/// the accelerations, `theta1..theta4`, then element lengths and tensions),
/// and with `plots`, the paper's Figs. 20–23 and 27.
pub fn simulate(job: &SimulateJob) -> Result<crate::model::Trajectory> {
    use crate::model::simulate::{simulate, uniform_times};
    let times = uniform_times(job.duration_s, job.fs)?;
    let opts = crate::model::SolverOptions {
        method: job.method,
        rtol: job.rtol,
        atol: job.rtol * 1e-3,
        ..Default::default()
    };
    let tr = simulate(&job.params, job.direction, &times, &opts)?;
    let mut names: Vec<String> = [
        "t",
        "y",
        "z",
        "alpha",
        "y_dot",
        "z_dot",
        "alpha_dot",
        "y_ddot",
        "z_ddot",
        "alpha_ddot",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let mut cols: Vec<Vec<f64>> = vec![tr.t.clone()];
    for j in 0..6 {
        cols.push(tr.column(j));
    }
    for j in 0..3 {
        cols.push(tr.accel.iter().map(|a| a[j]).collect());
    }
    for (label, get) in [
        (
            "theta",
            (|e: &crate::model::dynamics::Elements, i: usize| e.theta[i]) as fn(&_, usize) -> f64,
        ),
        ("length", |e, i| e.length[i]),
        ("tension", |e, i| e.tension[i]),
    ] {
        for i in 0..4 {
            names.push(format!("{label}{}", i + 1));
            cols.push(tr.elements.iter().map(|e| get(e, i)).collect());
        }
    }
    let name_refs: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
    let col_refs: Vec<&[f64]> = cols.iter().map(|c| c.as_slice()).collect();
    crate::report::write_csv(&job.out, &name_refs, &col_refs)?;
    if let Some(dir) = &job.plots {
        std::fs::create_dir_all(dir).map_err(|source| Error::Output {
            path: dir.clone(),
            source,
        })?;
        simulation_plots(dir, &tr)?;
    }
    Ok(tr)
}

/// Figs. 20–22 (y, z, α against time), Fig. 23 (the orbit) and Fig. 27 (θ_i).
pub fn simulation_plots(dir: &Path, tr: &crate::model::Trajectory) -> Result<Vec<PathBuf>> {
    use crate::report::plots::{write_figure, Panel, Series};
    let (y, z, a) = (tr.y(), tr.z(), tr.alpha());
    let mut files = write_figure(
        dir,
        "simulated_displacement",
        &[
            Panel::new("z (Fig. 20)", "t [s]", "z [m]").with(Series::new(
                "z simulated",
                &tr.t,
                &z,
                0,
            )),
            Panel::new("y (Fig. 21)", "t [s]", "y [m]").with(Series::new(
                "y simulated",
                &tr.t,
                &y,
                0,
            )),
            Panel::new("alpha (Fig. 22)", "t [s]", "alpha [rad]").with(Series::new(
                "alpha simulated",
                &tr.t,
                &a,
                0,
            )),
        ],
    )?;
    files.extend(write_figure(
        dir,
        "simulated_orbit",
        &[
            Panel::new("orbit z against y (Fig. 23)", "y [m]", "z [m]")
                .with(Series::new("(y, z)", &y, &z, 1)),
            Panel::new("alpha against y (Fig. 23)", "y [m]", "alpha [rad]").with(Series::new(
                "(y, alpha)",
                &y,
                &a,
                2,
            )),
        ],
    )?);
    let mut p = Panel::new("element inclination (Fig. 27)", "t [s]", "theta [deg]");
    for i in 0..4 {
        let th: Vec<f64> = tr
            .elements
            .iter()
            .map(|e| e.theta[i].to_degrees())
            .collect();
        let name = ["spring 1", "spring 2", "damper 1", "damper 2"][i];
        p = p.with(Series::new(
            format!("theta{} ({name})", i + 1),
            &tr.t,
            &th,
            i,
        ));
    }
    files.extend(write_figure(dir, "simulated_theta", &[p])?);
    Ok(files)
}

/// The `modes` report: frequencies, damping, shapes, geometry closure, and
/// how far the paper's form is from the exact form on these parameters.
pub fn modes_report(params: &crate::model::Params) -> serde_json::Value {
    use crate::model::modes::{linearise, modes, modes_from};
    use crate::model::{paper_form, Drum};
    let drum = Drum::new(*params, 1.0);
    let m = modes(&drum);
    let f = |x: &crate::model::dynamics::State| paper_form::suspension(&drum, x);
    let (kp, cp) = linearise(&f, &[0.0; 6]);
    let mp = modes_from(kp, cp, [params.M, params.M, params.I]);
    // Random small states around the static one, deterministic.
    let mut s: u64 = 12345;
    let mut next = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        2.0 * ((s >> 11) as f64 / (1u64 << 53) as f64) - 1.0
    };
    let states: Vec<[f64; 6]> = (0..200)
        .map(|_| {
            [
                0.005 * next(),
                0.005 * next(),
                0.01 * next(),
                0.1 * next(),
                0.1 * next(),
                0.5 * next(),
            ]
        })
        .collect();
    let diff = paper_form::max_relative_difference(&drum, &states);
    let g = drum.geometry;
    serde_json::json!({
        "natural_frequencies_hz": m.modes.iter().map(|x| x.frequency_hz).collect::<Vec<_>>(),
        "damping_ratios": m.modes.iter().map(|x| x.damping_ratio).collect::<Vec<_>>(),
        "mode_shapes_y_z_alpha": m.modes.iter().map(|x| x.shape).collect::<Vec<_>>(),
        "gravity": params.gravity,
        "spring_preload_n": drum.preload[0],
        "stiffness": m.stiffness,
        "damping": m.damping,
        "geometry": {
            "radius_a_m": params.a,
            "attachment_radii_m": g.radii(),
            "closure_m": g.closure(params.a),
            "static_lengths_m": g.l0,
        },
        "paper_form": {
            "natural_frequencies_hz": mp.modes.iter().map(|x| x.frequency_hz).collect::<Vec<_>>(),
            "max_relative_force_difference": diff,
            "note": "the paper's trigonometric form (Eqs. 18-46, corrected per MODEL.md §4) against the exact form, over 200 states within ±5 mm, ±0.01 rad; it is exact only where every |r_i| = a",
        },
    })
}

/// `reports/<stem>` for a log.
pub fn default_report_dir(log: &Path) -> PathBuf {
    let stem = log
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "run".into());
    PathBuf::from("reports").join(stem)
}

/// Analyze a log and write its report directory atomically.
pub fn analyze_to_dir(
    log: &Path,
    opts: &crate::analyze::AnalyzeOptions,
    out: &Path,
) -> Result<(crate::analyze::Analysis, Vec<PathBuf>)> {
    let a = crate::analyze::analyze(log, opts)?;
    let files = crate::report::analysis::write_report(&a, out)?;
    Ok((a, files))
}

/// The terminal summary of an analysis.
pub fn analysis_summary(a: &crate::analyze::Analysis) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{}: {} samples at {:.3} Hz",
        a.input.display(),
        a.t.len(),
        a.recording.timebase.sample_rate_hz.unwrap_or(0.0)
    );
    let _ = writeln!(
        s,
        "tub {} ({}), orbit {}; {:.1} rpm ({}); steady window {:.2}-{:.2} s",
        a.direction.value.name(),
        a.direction.source,
        a.orbit.0.name(),
        a.speed_rpm.value,
        a.speed_rpm.source,
        a.steady.0,
        a.steady.1
    );
    let _ = writeln!(
        s,
        "{:<6} {:>12} {:>12} {:>7} {:>7} {:>7}",
        "", "RMS meas", "RMS sim", "ratio", "NRMSE", "corr"
    );
    for (j, n) in ["y", "z", "alpha"].iter().enumerate() {
        let c = &a.comparison[j];
        let _ = writeln!(
            s,
            "{n:<6} {:>12.4e} {:>12.4e} {:>7.3} {:>7.3} {:>7.3}",
            c.rms_measured, c.rms_simulated, c.rms_ratio, c.nrmse, c.correlation
        );
    }
    match a.bias {
        Some(b) => {
            let _ = writeln!(
                s,
                "alpha bias: measured {:.4e} rad [{:.4e}, {:.4e}], simulated {:.4e} rad",
                b.value_rad, b.ci95_rad[0], b.ci95_rad[1], a.bias_simulated
            );
        }
        None => {
            let _ = writeln!(s, "alpha bias: not measured");
        }
    }
    for w in a.log.warnings() {
        let _ = writeln!(s, "  ! {w}");
    }
    s
}
