//! The calibrate report: `calibration.json`, `calibrated.toml`, the
//! before/after comparison and order-track figures of each run, and one
//! `report.html`, all swapped into place whole
//! ([`super::analysis::replace_dir`]).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::analysis::calibrate::{stem, Calibration};
use crate::analysis::Analysis;
use crate::error::{Error, Result};

use super::html::esc;

/// `reports/<stem>-calibration` for the first log.
pub fn default_calibration_dir(log: &Path) -> PathBuf {
    let stem = log
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "run".into());
    PathBuf::from("reports").join(format!("{stem}-calibration"))
}

/// Write the calibration `cal`, its config `toml` and the runs' figures
/// before (`before`) and after (`after`) into `out`, replacing it whole.
pub fn write_calibration(
    cal: &Calibration,
    toml: &str,
    before: &[Analysis],
    after: &[Analysis],
    out: &Path,
) -> Result<Vec<PathBuf>> {
    let logs: Vec<&Path> = before.iter().map(|a| a.input.as_path()).collect();
    crate::output::check_not_input(out, &logs)?;
    super::analysis::replace_dir(out, |dir| {
        let json = serde_json::to_string_pretty(cal).map_err(|e| Error::Internal(e.to_string()))?;
        crate::output::write_atomic(&dir.join("calibration.json"), |w| writeln!(w, "{json}"))?;
        crate::output::write_atomic(&dir.join("calibrated.toml"), |w| {
            w.write_all(toml.as_bytes())
        })?;
        for (when, runs) in [("before", before), ("after", after)] {
            for a in runs {
                let d = dir.join(when).join(stem(&a.input));
                std::fs::create_dir_all(&d).map_err(|source| Error::Output {
                    path: d.clone(),
                    source,
                })?;
                super::figures::write_comparisons(a, &d)?;
            }
        }
        let html = render(cal, before);
        crate::output::write_atomic(&dir.join("report.html"), |w| w.write_all(html.as_bytes()))
    })
}

fn num(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.4e}")
    } else {
        "–".into()
    }
}

/// The parameter, correlation, residual and validation tables.
fn tables(cal: &Calibration) -> String {
    let mut h = String::from("<h2>Parameters</h2><table><tr><th>parameter</th><th>initial</th><th>fitted</th><th>95 % interval</th><th>unit</th></tr>");
    for p in &cal.parameters {
        let _ = write!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{} – {}</td><td>{}</td></tr>",
            esc(&p.name),
            num(p.initial),
            num(p.value),
            num(p.ci95[0]),
            num(p.ci95[1]),
            esc(p.unit)
        );
    }
    h.push_str("</table><h2>Correlation</h2><table><tr><th></th>");
    for n in &cal.correlation.names {
        let _ = write!(h, "<th>{}</th>", esc(n));
    }
    h.push_str("</tr>");
    for (n, row) in cal.correlation.names.iter().zip(&cal.correlation.matrix) {
        let _ = write!(
            h,
            "<tr><th>{}</th>{}</tr>",
            esc(n),
            row.iter()
                .map(|v| format!("<td>{v:+.3}</td>"))
                .collect::<String>()
        );
    }
    h.push_str("</table><h2>Residual over the whole run</h2><table><tr><th>run</th><th>signal</th><th>RMS before</th><th>RMS after</th><th>S&amp;G C before</th><th>S&amp;G C after</th></tr>");
    for r in &cal.residual {
        let _ = write!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{:.4}</td><td>{:.4}</td></tr>",
            esc(&r.run),
            r.signal,
            num(r.rms[0]),
            num(r.rms[1]),
            r.sprague_geers_c[0],
            r.sprague_geers_c[1]
        );
    }
    h.push_str("</table>");
    if !cal.validation.is_empty() {
        h.push_str("<h2>Held-out runs (whole run)</h2><table><tr><th>run</th><th>signal</th><th>NRMSE initial</th><th>NRMSE calibrated</th><th>S&amp;G C initial</th><th>S&amp;G C calibrated</th></tr>");
        for v in &cal.validation {
            let _ = write!(h, "<tr><td>{}</td><td>{}</td><td>{:.4}</td><td>{:.4}</td><td>{:.4}</td><td>{:.4}</td></tr>", esc(&v.run), v.signal, v.nrmse[0], v.nrmse[1], v.sprague_geers_c[0], v.sprague_geers_c[1]);
        }
        h.push_str("</table>");
    }
    h
}

/// The self-contained page (the figures linked beside it).
fn render(cal: &Calibration, runs: &[Analysis]) -> String {
    let mut h = String::from("<!doctype html><html><head><meta charset=\"utf-8\"><title>drumval calibration</title><style>body{font-family:sans-serif;max-width:70em;margin:auto}table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}.warn{color:#a00}img{width:48%}</style></head><body><h1>Calibration</h1>");
    let _ = write!(h, "<p>{} run(s): {}. {} after {} solver evaluations and {} simulations in {:.2} s ({}). Objective: the like-with-like residuals of y, z (and alpha with a gyro) over the whole run, each over its noise at rest; intervals from the HAC sandwich covariance (docs/model.md §10).</p>", cal.runs.len(), esc(&cal.runs.join(", ")), if cal.converged { "Converged" } else { "<b class=\"warn\">Did not converge</b>" }, cal.iterations, cal.evaluations, cal.elapsed_s, esc(&cal.termination));
    for w in &cal.warnings {
        let _ = write!(h, "<p class=\"warn\">{}</p>", esc(w));
    }
    h.push_str(&tables(cal));
    for a in runs {
        let s = stem(&a.input);
        let _ = write!(h, "<h2>{} before and after</h2>", esc(&s));
        for fig in ["comparison_y", "comparison_z", "order_track"] {
            let _ = write!(h, "<p><img src=\"before/{s}/{fig}.svg\" alt=\"{fig} before\"> <img src=\"after/{s}/{fig}.svg\" alt=\"{fig} after\"></p>");
        }
    }
    h.push_str("</body></html>\n");
    h
}
