//! Outputs never destroy user files: a report is not written over its own
//! log, into a directory that holds the log, over a file, or over a
//! directory of other files; `filter` does not overwrite its input. Each
//! refusal exits 2 before anything is written and leaves every file as it
//! was. A report directory drumval wrote is replaced on the next run.

use std::path::{Path, PathBuf};

use super::common::drumval;

/// A fresh directory holding a copy of run1's log and sidecar and a note.
fn lab(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("drumval-userfiles-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("data");
    for f in ["run1.csv", "run1.toml"] {
        std::fs::copy(data.join(f), dir.join(f)).unwrap();
    }
    std::fs::write(dir.join("notes.txt"), "lab notes\n").unwrap();
    dir
}

/// Every file under `dir` (names and bytes), sorted.
fn snapshot(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            let name = e.file_name().to_string_lossy().into_owned();
            let bytes = if e.path().is_file() {
                std::fs::read(e.path()).unwrap()
            } else {
                Vec::new()
            };
            (name, bytes)
        })
        .collect();
    v.sort();
    v
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn a_report_is_not_written_over_the_folder_that_holds_its_log() {
    let dir = lab("holds");
    let before = snapshot(&dir);
    let log = dir.join("run1.csv");
    let (code, _, err) = drumval(&["analyze", s(&log), "--out", s(&dir)]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains(&format!(
            "will not write {}: it holds the input {}",
            dir.display(),
            log.display()
        )),
        "{err}"
    );
    let (code, _, err) = drumval(&["analyze", s(&log), "--out", s(&log)]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("it is the input"), "{err}");
    assert_eq!(snapshot(&dir), before, "the lab folder is untouched");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_report_does_not_replace_a_folder_of_other_files_or_a_file() {
    let dir = lab("other");
    let log = dir.join("run1.csv");
    let other = dir.join("results");
    std::fs::create_dir_all(&other).unwrap();
    std::fs::write(other.join("keep.txt"), "mine\n").unwrap();
    let (code, _, err) = drumval(&["analyze", s(&log), "--out", s(&other)]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("it is a directory of other files (keep.txt), not one drumval wrote"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(other.join("keep.txt")).unwrap(),
        "mine\n"
    );
    let note = dir.join("notes.txt");
    let (code, _, err) = drumval(&["analyze", s(&log), "--out", s(&note)]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("it is a file; a report is a directory"),
        "{err}"
    );
    assert_eq!(std::fs::read_to_string(&note).unwrap(), "lab notes\n");
    let before = snapshot(&dir);
    assert!(
        before.iter().all(|(n, _)| !n.starts_with('.')),
        "no temporary left: {before:?}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_report_drumval_wrote_is_replaced_on_the_next_run() {
    let dir = lab("again");
    let log = dir.join("run1.csv");
    let out = dir.join("report");
    for _ in 0..2 {
        let (code, _, err) = drumval(&["analyze", s(&log), "--out", s(&out)]);
        assert_eq!(code, 0, "{err}");
    }
    assert!(out.join("metrics.json").is_file() && out.join(".drumval").is_file());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn filter_does_not_overwrite_its_input() {
    let dir = lab("filter");
    let log = dir.join("run1.csv");
    let before = std::fs::read(&log).unwrap();
    let (code, _, err) = drumval(&[
        "filter",
        s(&log),
        "--column",
        "AcX",
        "--lowpass",
        "5",
        "--order",
        "4",
        "--out",
        s(&log),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("it is the input"), "{err}");
    assert_eq!(std::fs::read(&log).unwrap(), before);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `integrate` does not write over the log's sidecar, nor `synth` over
/// its own log with the sidecar, nor any command over a device.
#[test]
fn the_sidecar_a_log_and_a_device_are_not_written_over() {
    let dir = lab("sidecar");
    let before = snapshot(&dir);
    let (log, sidecar) = (dir.join("run1.csv"), dir.join("run1.toml"));
    let (code, _, err) = drumval(&[
        "integrate",
        s(&log),
        "--column",
        "AcX",
        "--highpass",
        "1",
        "--order",
        "4",
        "--out",
        s(&sidecar),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains(&format!("it is the input {}", sidecar.display())),
        "{err}"
    );
    let synth_out = dir.join("s10.toml");
    let (code, _, err) = drumval(&["synth", "--out", s(&synth_out)]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("it is the name of one of the run's other files"),
        "{err}"
    );
    assert!(!synth_out.exists());
    let (code, _, err) = drumval(&[
        "filter",
        s(&log),
        "--column",
        "AcX",
        "--lowpass",
        "5",
        "--order",
        "4",
        "--out",
        "/dev/null",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("will not write /dev/null: it is a device"),
        "{err}"
    );
    assert_eq!(snapshot(&dir), before, "the lab folder is untouched");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A high-pass above the rotation leaves nothing of it to compare: the
/// report says so and is marked unreliable (it had `reliable: true` and no
/// warning, with RMS values of 1e-12 and 1e-18 m).
#[test]
fn a_highpass_above_the_rotation_is_unreliable() {
    let dir = lab("highpass");
    let (log, out) = (dir.join("run1.csv"), dir.join("report"));
    let (code, _, err) = drumval(&["analyze", s(&log), "--highpass", "99", "--out", s(&out)]);
    assert_eq!(code, 0, "{err}");
    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(metrics["reliable"], false);
    let warned = metrics["warnings"].as_array().unwrap().iter().any(|w| {
        w.to_string().contains(
            "RESULTS UNRELIABLE: the high-pass at 99 Hz passes only 0.0 % of the 17.55 Hz rotation",
        )
    });
    assert!(warned, "{}", metrics["warnings"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A given tub speed far from the one tracked in the log is warned about
/// (`--rpm 1` ran the model at 1 rpm against a 1053 rpm spin, silently);
/// one within 5 % is not.
#[test]
fn a_given_speed_far_from_the_tracked_one_is_warned_about() {
    let dir = lab("rpm");
    let log = dir.join("run1.csv");
    let run = |rpm: &str| {
        let out = dir.join(format!("report-{rpm}"));
        let (code, text, err) = drumval(&["analyze", s(&log), "--rpm", rpm, "--out", s(&out)]);
        assert_eq!(code, 0, "{err}");
        text
    };
    let err = run("900");
    assert!(
        err.contains("the flag speed (900.0 rpm) is -14.5 % off the speed tracked on the plateau (1053.0 rpm)"),
        "{err}"
    );
    assert!(!run("1100").contains("off the speed tracked"));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `simulate` with a figures directory that cannot be made writes no CSV
/// either: the directory is checked before the run.
#[test]
fn simulate_writes_nothing_when_its_figures_cannot_be_written() {
    let dir = lab("simulate-plots");
    let csv = dir.join("sim.csv");
    let plots = dir.join("notes.txt").join("figures");
    let (code, _, err) = drumval(&[
        "simulate",
        "--duration",
        "1",
        "--fs",
        "100",
        "--out",
        s(&csv),
        "--plots",
        s(&plots),
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains(&format!("cannot write {}", plots.display())),
        "{err}"
    );
    assert!(!csv.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A filter that the log's rate rules out names the log.
#[test]
fn a_cutoff_the_logs_rate_rules_out_names_the_log() {
    let dir = lab("cutoff");
    let log = dir.join("run1.csv");
    let (code, _, err) = drumval(&[
        "filter",
        s(&log),
        "--column",
        "AcX",
        "--lowpass",
        "500",
        "--order",
        "4",
        "--out",
        s(&dir.join("f.csv")),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains(&format!("{}: cutoff 500 Hz at fs 200.0", log.display()))
            && err.contains("(the log's rate)"),
        "{err}"
    );
    assert!(!dir.join("f.csv").exists());
    let (code, _, err) = drumval(&["analyze", s(&log), "--sensor-position", "120,0"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("'120,0' m: expected y and z within 5 m of the drum's centre, in metres"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `batch --out` at a file is refused with exit 2, and the file is kept.
#[test]
fn a_batch_is_not_written_over_a_file() {
    let dir = lab("batch-file");
    let notes = dir.join("notes.txt");
    let (code, _, err) = drumval(&["batch", s(&dir.join("run1.csv")), "--out", s(&notes)]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("it is a file; a batch writes a directory of reports"),
        "{err}"
    );
    assert_eq!(std::fs::read_to_string(&notes).unwrap(), "lab notes\n");
    // Nor into a folder of other files (here the logs' own): its
    // summary.csv, claim.json or index.html would have replaced the user's.
    let before = snapshot(&dir);
    let (code, _, err) = drumval(&["batch", s(&dir.join("run1.csv")), "--out", s(&dir)]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("it holds files a batch did not write (notes.txt, run1.csv, run1.toml)"),
        "{err}"
    );
    assert_eq!(snapshot(&dir), before, "the lab folder is untouched");
    std::fs::remove_dir_all(&dir).unwrap();
}
