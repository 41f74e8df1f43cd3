//! Validation like with like over the whole run (docs/model.md §8–§9), on
//! synthetic runs whose truth is known:
//!
//! - the shipped runs with their sidecars' torque keys removed (as a real
//!   lab notebook has them) and analyze's defaults: steady NRMSE of y and z
//!   ≤ 0.05, whole-run Sprague–Geers C of y and z ≤ 0.10, and no torque
//!   assumed; with the sidecars as shipped (the true torque given), the
//!   whole-run alpha NRMSE ≤ 0.2;
//! - a drive that ramps up with τ = 6 s, analysed without being told τ:
//!   the fitted τ within 2 % and whole-run C ≤ 0.10;
//! - the measured 1× order track's steady amplitude of y and z within 2 % of
//!   the truth's;
//! - a suspension off Table I (k +18 %, c −25 %), analysed against Table
//!   I: its whole-run `rest` C at least 3× the median of the true-model
//!   runs', while its steady RMS ratios stay within 2 % of 1.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use drumval::analysis::order::{demodulate, Angle};
use drumval::analysis::statistics::index_range;
use drumval::analysis::{analyze, Analysis, AnalyzeOptions};
use drumval::model::excitation::Drive;
use drumval::model::Params;

use crate::common;

/// The shipped runs that do not clip (run8 is the ±2 g one).
const RUNS: [&str; 9] = [
    "run1.csv",
    "run2.csv",
    "run3.csv",
    "run4.csv",
    "run5.csv",
    "run6.csv",
    "run7.csv",
    "run9.xlsx",
    "run10.csv",
];

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("data")
        .join(name)
}

fn tmp(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("drumval-val-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A copy in `dir` of the run `src` whose sidecar lacks the torque keys.
fn without_torque(src: &Path, dir: &Path) -> PathBuf {
    let name = src.file_name().unwrap();
    let log = dir.join(name);
    std::fs::copy(src, &log).unwrap();
    let stem = src.file_stem().unwrap().to_string_lossy().into_owned();
    let side = std::fs::read_to_string(src.with_file_name(format!("{stem}.toml"))).unwrap();
    let kept: String = side
        .lines()
        .filter(|l| !l.starts_with("torque_"))
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(dir.join(format!("{stem}.toml")), kept).unwrap();
    log
}

fn whole(a: &Analysis, j: usize) -> drumval::analysis::validate::WindowScores {
    let v = [&a.validation.y, &a.validation.z, &a.validation.alpha][j];
    v.whole.expect("a whole-run score")
}

/// The true-model runs without torque keys, analysed once for every test
/// here: `(name, analysis)`.
fn untold() -> &'static Vec<(String, Analysis)> {
    static RUNS_UNTOLD: OnceLock<Vec<(String, Analysis)>> = OnceLock::new();
    RUNS_UNTOLD.get_or_init(|| {
        let dir = tmp("untold");
        let out = RUNS
            .iter()
            .map(|name| {
                let a = analyze(
                    &without_torque(&data(name), &dir),
                    &AnalyzeOptions::default(),
                )
                .unwrap();
                (name.to_string(), a)
            })
            .collect();
        std::fs::remove_dir_all(&dir).ok();
        out
    })
}

#[test]
fn shipped_runs_without_torque_keys_agree_over_the_whole_run() {
    for (name, a) in untold() {
        let c = [
            whole(a, 0).signal.sprague_geers.C,
            whole(a, 1).signal.sprague_geers.C,
        ];
        println!(
            "{name}: steady NRMSE y {:.4} z {:.4}; whole-run C y {:.4} z {:.4}; rest C y {:.4} z {:.4}",
            a.comparison[0].nrmse,
            a.comparison[1].nrmse,
            c[0],
            c[1],
            whole(a, 0).rest.sprague_geers.C,
            whole(a, 1).rest.sprague_geers.C
        );
        assert!(
            a.comparison[0].nrmse <= 0.05 && a.comparison[1].nrmse <= 0.05,
            "{name}"
        );
        assert!(c[0] <= 0.10 && c[1] <= 0.10, "{name}: whole-run C {c:?}");
        assert!(
            a.torque
                .iter()
                .all(|t| t.source.to_string() == "none given, none assumed"),
            "{name}"
        );
        assert!(a
            .log
            .steps()
            .iter()
            .any(|s| s.message == "torque: none given, none assumed"));
        let implied = a.implied_torque_bias_nm.unwrap();
        println!("{name}: implied bias torque {implied:.3} N m (truth ±1 N m as s·B)");
        assert!(
            (implied.abs() - 1.0).abs() < 0.25,
            "{name}: implied {implied}"
        );
    }
}

#[test]
fn with_the_true_torque_alpha_agrees_over_the_whole_run() {
    for name in RUNS {
        let a = analyze(&data(name), &AnalyzeOptions::default()).unwrap();
        let n = whole(&a, 2).signal.nrmse;
        println!("{name}: whole-run alpha NRMSE {n:.4} with the sidecar's torque");
        assert!(n <= 0.2, "{name}: alpha NRMSE {n}");
    }
}

#[test]
fn a_slow_drive_is_matched_without_being_told_tau() {
    let dir = tmp("tau6");
    let log = dir.join("slow.csv");
    let (code, _, err) = common::drumval(&[
        "synth",
        "--out",
        log.to_str().unwrap(),
        "--set",
        "tau=6",
        "--seed",
        "11",
        "--duration",
        "70",
    ]);
    assert_eq!(code, 0, "{err}");
    let side = std::fs::read_to_string(dir.join("slow.toml")).unwrap();
    assert!(!side.contains("tau"), "the sidecar does not say tau");
    let a = analyze(&log, &AnalyzeOptions::default()).unwrap();
    let tau = a.params.tau;
    let c = [
        whole(&a, 0).signal.sprague_geers.C,
        whole(&a, 1).signal.sprague_geers.C,
    ];
    let runup = a.validation.y.runup.unwrap().signal.sprague_geers.C;
    println!(
        "tau 6 s: fitted {tau:.4} s; whole-run C y {:.4} z {:.4}; run-up C y {runup:.4}",
        c[0], c[1]
    );
    assert!((tau / 6.0 - 1.0).abs() < 0.02, "tau {tau}");
    assert!(c[0] <= 0.10 && c[1] <= 0.10, "{c:?}");
    assert!(runup <= 0.10, "run-up C {runup}");
    std::fs::remove_dir_all(&dir).ok();
}

/// The truth's 1× amplitude of `x` (at the true instants `t`) over the
/// steady window, demodulated on the true tub angle.
fn truth_amplitude(t: &[f64], x: &[f64], p: &Params, window: (f64, f64)) -> f64 {
    let drive = Drive::new(p, 1.0);
    let angle: Vec<f64> = t.iter().map(|&t| drive.motion(t).0).collect();
    let fs = (t.len() - 1) as f64 / (t[t.len() - 1] - t[0]);
    let c = demodulate(x, &Angle::new(&angle), fs).unwrap();
    let (lo, hi) = index_range(t, window.0, window.1);
    c[lo..hi].iter().map(|c| 2.0 * c.norm()).sum::<f64>() / (hi - lo) as f64
}

#[test]
fn the_order_track_matches_the_truth() {
    for (name, a) in untold() {
        let stem = Path::new(name)
            .file_stem()
            .unwrap()
            .to_string_lossy()
            .into_owned();
        let (h, cols) = common::read_csv(&data(&format!("{stem}.truth.csv")));
        let t = common::col(&h, &cols, "t");
        let mut p = Params::paper();
        p.t0 = a.sidecar.values.spin_start_s.unwrap();
        let o = &a.order_track;
        let frames: Vec<usize> = (0..o.t_s.len())
            .filter(|&i| o.t_s[i] > a.steady.0 && o.t_s[i] < a.steady.1)
            .collect();
        for (j, (sig, track)) in [("y", &o.y), ("z", &o.z)].iter().enumerate() {
            let measured =
                frames.iter().map(|&i| track.measured_amp[i]).sum::<f64>() / frames.len() as f64;
            let truth = truth_amplitude(t, common::col(&h, &cols, sig), &p, a.steady);
            println!(
                "{name} {sig}: 1x {measured:.5e} vs truth {truth:.5e} ({:+.2} %)",
                100.0 * (measured / truth - 1.0)
            );
            assert!(
                (measured / truth - 1.0).abs() < 0.02,
                "{name} {sig} (signal {j})"
            );
        }
    }
}

#[test]
fn an_off_table_suspension_shows_in_the_rest() {
    let dir = tmp("off");
    let log = dir.join("off.csv");
    let k = format!("k={}", 3297.3 * 1.18);
    let c = format!("c={}", 55.32 * 0.75);
    let (code, _, err) = common::drumval(&[
        "synth",
        "--out",
        log.to_str().unwrap(),
        "--set",
        &k,
        "--set",
        &c,
        "--seed",
        "12",
    ]);
    assert_eq!(code, 0, "{err}");
    let untold_dir = dir.join("untold");
    std::fs::create_dir_all(&untold_dir).unwrap();
    let off = analyze(
        &without_torque(&log, &untold_dir),
        &AnalyzeOptions::default(),
    )
    .unwrap();
    for j in 0..2 {
        let mut rest: Vec<f64> = untold()
            .iter()
            .map(|(_, a)| whole(a, j).rest.sprague_geers.C)
            .collect();
        rest.sort_by(f64::total_cmp);
        let median = rest[rest.len() / 2];
        let got = whole(&off, j).rest.sprague_geers.C;
        let ratio = off.comparison[j].rms_ratio;
        println!(
            "signal {j}: off-table rest C {got:.4} against the true-model median {median:.4} ({:.1}x; worst true {:.4}); steady RMS ratio {ratio:.4}",
            got / median,
            rest[rest.len() - 1]
        );
        assert!(got >= 3.0 * median, "rest C {got} vs median {median}");
        assert!(got > rest[rest.len() - 1], "above every true-model run");
        assert!((ratio - 1.0).abs() < 0.02, "steady RMS ratio {ratio}");
    }
    std::fs::remove_dir_all(&dir).ok();
}
