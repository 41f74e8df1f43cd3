//! The analyze report, written into a temporary directory that is renamed
//! into place, so a failure never leaves a mixed report. Which files, by
//! [`Outputs`]:
//!
//! - lean (the default): `metrics.json` and one self-contained
//!   `report.html` ([`super::html`]: interactive panels, the orbit and the
//!   waterfall as images) — [`LEAN_FILES`];
//! - full: also `measured.csv`, `simulated.csv` (the model seen like the
//!   log), `model.csv` (the model's own motion) and every figure
//!   ([`super::figures`]) as PNG and SVG, each embedded in the page too.

use std::path::{Path, PathBuf};

use super::outputs::Outputs;
use crate::analysis::Analysis;
use crate::error::{Error, Result};

/// The files of a lean report.
pub const LEAN_FILES: [&str; 2] = ["metrics.json", "report.html"];

/// The series a full report adds, as CSV with the columns `t,y,z,alpha`.
pub const SERIES_FILES: [&str; 3] = ["measured.csv", "simulated.csv", "model.csv"];

fn io(path: &Path) -> impl Fn(std::io::Error) -> Error + '_ {
    move |source| Error::Output {
        path: path.to_path_buf(),
        source,
    }
}

/// Write the full report of `a` into `out` (replacing it whole), never
/// over its log: [`write_report_with`] with [`Outputs::Full`].
pub fn write_report(a: &Analysis, out: &Path) -> Result<Vec<PathBuf>> {
    write_report_with(a, out, Outputs::Full)
}

/// Write the report of `a` with the files `outputs` chooses into `out`
/// (replacing it whole), never over its log.
pub fn write_report_with(a: &Analysis, out: &Path, outputs: Outputs) -> Result<Vec<PathBuf>> {
    crate::output::check_not_input(out, &[&a.input])?;
    replace_dir(out, |tmp| write_into(a, tmp, outputs))
}

/// Fill a fresh temporary directory beside `out` with `fill`, mark it as
/// drumval's ([`crate::output::DIR_MARKER`]), then swap it in for `out`
/// whole (the old one, if any, moved aside and removed); on failure nothing
/// of it is left. Only an absent, empty or drumval-written `out` is
/// replaced ([`crate::output::check_replaceable`]). Returns the files
/// written, sorted, without the marker.
pub fn replace_dir(out: &Path, fill: impl FnOnce(&Path) -> Result<()>) -> Result<Vec<PathBuf>> {
    crate::output::check_replaceable(out)?;
    let parent = out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(parent).map_err(io(parent))?;
    let name = out
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "report".into());
    let pending =
        crate::output::Pending::new(parent.join(format!(".{name}.tmp-{}", std::process::id())));
    let tmp = pending.path();
    if tmp.exists() {
        std::fs::remove_dir_all(tmp).map_err(io(tmp))?;
    }
    std::fs::create_dir_all(tmp).map_err(io(tmp))?;
    let marker = tmp.join(crate::output::DIR_MARKER);
    let filled = fill(tmp).and_then(|_| std::fs::write(&marker, b"").map_err(io(&marker)));
    let old = parent.join(format!(".{name}.old-{}", std::process::id()));
    let swapped = filled.and_then(|_| {
        if out.exists() {
            std::fs::rename(out, &old).map_err(io(out))?;
        }
        std::fs::rename(tmp, out).map_err(io(out))
    });
    if let Err(e) = swapped {
        let _ = std::fs::remove_dir_all(tmp);
        if old.exists() && !out.exists() {
            let _ = std::fs::rename(&old, out);
        }
        return Err(e);
    }
    if old.exists() {
        let _ = std::fs::remove_dir_all(&old);
    }
    let mut files: Vec<PathBuf> = std::fs::read_dir(out)
        .map_err(io(out))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.file_name() != Some(std::ffi::OsStr::new(crate::output::DIR_MARKER)))
        .collect();
    files.sort();
    Ok(files)
}

/// `reports/<stem>` for a log.
pub fn default_report_dir(log: &Path) -> PathBuf {
    let stem = log
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "run".into());
    PathBuf::from("reports").join(stem)
}

/// Analyze a log and write its full report directory atomically.
pub fn analyze_to_dir(
    log: &Path,
    opts: &crate::analysis::AnalyzeOptions,
    out: &Path,
) -> Result<(crate::analysis::Analysis, Vec<PathBuf>)> {
    let a = crate::analysis::analyze(log, opts)?;
    let files = write_report(&a, out)?;
    Ok((a, files))
}

/// The terminal summary of an analysis.
pub fn summary_text(a: &crate::analysis::Analysis) -> String {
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
                "alpha bias: measured {:.4e} rad [{:.4e}, {:.4e}], simulated {:.4e} rad{}",
                b.value_rad,
                b.ci95_rad[0],
                b.ci95_rad[1],
                a.bias_simulated,
                if a.alpha_bias_reliable {
                    ""
                } else {
                    " (UNRELIABLE: see the warnings)"
                }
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

fn write_into(a: &Analysis, dir: &Path, outputs: Outputs) -> Result<()> {
    let json =
        serde_json::to_string_pretty(&a.metrics()).map_err(|e| Error::Internal(e.to_string()))?;
    crate::output::write_atomic(&dir.join("metrics.json"), |w| writeln!(w, "{json}"))?;
    if outputs == Outputs::Full {
        let header = ["t", "y", "z", "alpha"];
        for (name, [y, z, al]) in SERIES_FILES
            .iter()
            .zip([&a.measured, &a.simulated, &a.model])
        {
            crate::output::write_csv(&dir.join(name), &header, &[&a.t, y, z, al])?;
        }
        super::figures::write_all(a, dir)?;
    }
    let html = super::html::render(a, dir, outputs)?;
    crate::output::write_atomic(&dir.join("report.html"), |w| w.write_all(html.as_bytes()))
}
