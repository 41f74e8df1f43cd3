//! `drumval batch`: the claim on the shipped data (sign flip supported, with
//! a p-value; the model reproduces it, and without the bias torque the sign
//! only, at 7.4 % of the size), a
//! one-direction set (undecided, with a note), and a corrupt file among good
//! ones (the others still report; exit code 3).

use crate::common;

use std::path::{Path, PathBuf};

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("data")
        .join(name)
}

fn tmp(name: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("drumval-batch-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&p);
    p
}

fn claim(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("claim.json")).unwrap()).unwrap()
}

#[test]
fn the_shipped_data_supports_the_sign_flip() {
    let out = tmp("data");
    let (code, stdout, err) = common::drumval(&[
        "batch",
        data("").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("Supported"), "{stdout}");
    let c = claim(&out);
    assert_eq!(c["runs"], 14);
    assert_eq!(c["sign_flip_supported"], true);
    let p = c["p_value"].as_f64().unwrap();
    // 6 ccw all negative, 5 reliable cw all positive (run8 and run13 clip in
    // the windows, run12's bias interval includes zero): p = 1/C(11,5).
    assert!((p - 1.0 / 462.0).abs() < 1e-12, "{p}");
    assert!(c["method"]
        .as_str()
        .unwrap()
        .starts_with("Fisher's exact test"));
    // With the sidecars' torque the model holds the flip's size too: its
    // mean lies in each direction's measured interval, 98.5 % of the
    // measured flip (95 % interval 95.5-101.7 %).
    assert_eq!(c["model_reproduces"], true);
    assert_eq!(c["model_reproduces_sign"], true);
    let f = &c["simulated_fraction_of_measured"];
    assert!((f["value"].as_f64().unwrap() - 0.9851).abs() < 1e-3, "{f}");
    assert!((f["ci95"][0].as_f64().unwrap() - 0.955).abs() < 1e-3, "{f}");
    assert!((f["ci95"][1].as_f64().unwrap() - 1.017).abs() < 1e-3, "{f}");
    assert_eq!(f["within_measured_ci95"]["cw"], true);
    // Without it the suspension alone flips the sign but gives 7.3 % of
    // the size: the sign only.
    assert_eq!(c["model_reproduces_without_bias_torque"], false);
    assert_eq!(c["model_reproduces_sign_without_bias_torque"], true);
    assert!(stdout.contains("The model reproduces the flip: its bias is 98.5 % of the measured (95 % interval 95.5–101.7 %); without the bias torque (the suspension's nonlinearity alone) it reproduces the sign only: 7.3 % of the measured (95 % interval 7.1–7.6 %)."), "{stdout}");
    assert_eq!(c["ccw"]["negative"], 6);
    assert_eq!(c["cw"]["positive"], 5);
    assert!(c["ccw"]["bias_ci95_rad"].is_array());
    assert_eq!(c["direction_label_agreement"]["agree"], 14);
    // Without the bias torque the suspension alone gives about ∓2.5e-4 rad.
    let b0 = c["simulated_without_bias_torque"]["ccw"]["bias_mean_rad"]
        .as_f64()
        .unwrap();
    assert!((b0 + 2.5e-4).abs() < 0.3e-4, "{b0}");
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    let header = summary.lines().next().unwrap();
    assert_eq!(header, "run,status,error,direction,direction_source,orbit_direction,speed_rpm,alpha_bias_measured_rad,alpha_bias_simulated_rad,y_rms_m,z_rms_m,alpha_rms_rad,y_nrmse,z_nrmse,alpha_nrmse,run_index,machine,input,reliable,alpha_bias_ci95_low_rad,alpha_bias_ci95_high_rad,alpha_bias_simulated_no_bias_torque_rad");
    assert_eq!(summary.lines().count(), 15);
    let index = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(
        index.contains("<a href=\"run1/report.html\">run1</a>")
            && index.contains("Supported")
            && index.contains("<svg")
    );
    assert!(out.join("run7/report.html").is_file());
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn one_direction_only_is_undecided_with_a_note() {
    let out = tmp("ccw");
    let inputs: Vec<String> = ["run1.csv", "run3.csv", "run5.csv"]
        .iter()
        .map(|f| data(f).to_string_lossy().into_owned())
        .collect();
    let mut args = vec!["batch"];
    args.extend(inputs.iter().map(|s| s.as_str()));
    args.extend(["--out", out.to_str().unwrap(), "--quiet"]);
    let (code, stdout, err) = common::drumval(&args);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("Undecided"), "{stdout}");
    let c = claim(&out);
    assert!(c["sign_flip_supported"].is_null());
    assert!(c["p_value"].is_null());
    assert!(c["notes"].as_array().unwrap().iter().any(|n| n
        .as_str()
        .unwrap()
        .starts_with("too little evidence to test the claim: 3 ccw and 0 cw")));
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn a_corrupt_file_is_reported_and_the_others_go_on() {
    let dir = tmp("mixed-in");
    std::fs::create_dir_all(&dir).unwrap();
    for f in ["run1", "run2"] {
        std::fs::copy(data(&format!("{f}.csv")), dir.join(format!("{f}.csv"))).unwrap();
        std::fs::copy(data(&format!("{f}.toml")), dir.join(format!("{f}.toml"))).unwrap();
    }
    std::fs::write(
        dir.join("broken.csv"),
        "Time,Timer,millis,AcX\n10:00:00,0.0,5,abc\n10:00:00,0.1,10,3\n",
    )
    .unwrap();
    let out = tmp("mixed-out");
    let glob = dir.join("*.csv");
    let (code, stdout, _) = common::drumval(&[
        "batch",
        glob.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--jobs",
        "2",
        "--quiet",
    ]);
    assert_eq!(code, 3, "{stdout}");
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    let broken = summary.lines().find(|l| l.starts_with("broken,")).unwrap();
    assert!(broken.starts_with("broken,error,"), "{broken}");
    assert!(
        broken.contains("found 'abc', expected a number"),
        "{broken}"
    );
    assert!(summary.lines().any(|l| l.starts_with("run1,ok,")));
    assert!(summary.lines().any(|l| l.starts_with("run2,ok,")));
    assert!(out.join("run1/report.html").is_file() && !out.join("broken").exists());
    // Every file written whole: no temporary names left.
    for e in std::fs::read_dir(&out).unwrap() {
        assert!(!e.unwrap().file_name().to_string_lossy().contains(".tmp-"));
    }
    std::fs::remove_dir_all(&out).ok();
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn nothing_to_do_or_all_failing_exits_2() {
    let out = tmp("none");
    let (code, _, err) = common::drumval(&[
        "batch",
        "/nonexistent/*.csv",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(code, 2, "{err}");
    let bad = common::fixture("bad/text_in_numeric.csv");
    let (code, _, err) = common::drumval(&[
        "batch",
        bad.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("every run failed"), "{err}");
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn fisher_exact_matches_known_values() {
    use drumval::analysis::statistics::fisher_exact;
    // scipy.stats.fisher_exact([[1, 9], [11, 3]]) -> p = 0.002759...
    assert!((fisher_exact(1, 9, 11, 3) - 0.0027594561852200836).abs() < 1e-12);
    assert!((fisher_exact(0, 5, 4, 0) - 1.0 / 126.0).abs() < 1e-15);
    assert!((fisher_exact(2, 2, 2, 2) - 1.0).abs() < 1e-12);
}

/// The same log named twice (a folder and a file in it, `./` and without)
/// is analysed once, with a warning: it was two runs, counted twice in the
/// claim.
#[test]
fn a_log_named_twice_is_one_run() {
    let dir = tmp("twice");
    std::fs::create_dir_all(&dir).unwrap();
    for f in ["run1.csv", "run1.toml"] {
        std::fs::copy(data(f), dir.join(f)).unwrap();
    }
    let out = dir.join("out");
    let (file, again) = (dir.join("run1.csv"), dir.join(".").join("run1.csv"));
    let (code, stdout, err) = common::drumval(&[
        "batch",
        dir.to_str().unwrap(),
        file.to_str().unwrap(),
        again.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("1 runs, 1 ok, 0 failed"), "{stdout}");
    assert_eq!(
        err.matches("again; it is analysed once").count(),
        2,
        "{err}"
    );
    assert!(
        err.contains(&format!("{} is {} again", again.display(), file.display())),
        "{err}"
    );
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert_eq!(summary.lines().count(), 2, "{summary}");
    std::fs::remove_dir_all(&dir).ok();
}
