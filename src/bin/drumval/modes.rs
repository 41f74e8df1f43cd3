//! `drumval modes`: the linear modes about the static state.

use std::process::ExitCode;

use anyhow::Context;
use drumval::model::modes::ModesReport;

use crate::args::ModesArgs;

/// Print the modes as a table or as JSON.
pub fn run(args: ModesArgs) -> anyhow::Result<ExitCode> {
    let (_, params) = crate::options::model(&args.model)?;
    let r = drumval::model::modes::report(&params);
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&r).context("serialising the modes")?
        );
    } else {
        print!("{}", table(&r));
    }
    Ok(ExitCode::SUCCESS)
}

fn table(r: &ModesReport) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "linear modes about the static state (gravity {})",
        r.gravity
    );
    let _ = writeln!(
        s,
        "  {:>4} {:>12} {:>10}   shape (y, z, alpha)",
        "mode", "f [Hz]", "zeta"
    );
    for (i, f) in r.natural_frequencies_hz.iter().enumerate() {
        let zeta = r.damping_ratios[i].map_or_else(|| "-".to_string(), |z| format!("{z:.4}"));
        let sh = r.mode_shapes_y_z_alpha[i];
        let _ = writeln!(
            s,
            "  {:>4} {:>12.4} {:>10}   ({:+.3}, {:+.3}, {:+.3})",
            i + 1,
            f,
            zeta,
            sh[0],
            sh[1],
            sh[2]
        );
    }
    let g = &r.geometry;
    let _ = writeln!(
        s,
        "geometry: |r_i| = {:?} m against a = {} m; closure {:?} m",
        g.attachment_radii_m, g.radius_a_m, g.closure_m
    );
    let _ = writeln!(
        s,
        "paper's trigonometric form: frequencies {:?} Hz; max relative force difference from the exact form {:.3e}",
        r.paper_form.natural_frequencies_hz, r.paper_form.max_relative_force_difference
    );
    s
}
