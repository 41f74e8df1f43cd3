//! The limits of real logs at ingest (docs/model.md §7.1–§7.2): tagged rows
//! of several sensors, headerless columns by evidence, and a wandering loop
//! period resampled onto a uniform grid.

use crate::common;

use drumval::ingest::{load, parse_tags, IngestOptions, Role, TagOption, Unit};
use std::path::{Path, PathBuf};

fn good(name: &str) -> PathBuf {
    common::fixture(&format!("good/{name}"))
}

fn role_of(rec: &drumval::Recording, name: &str) -> (Role, Unit) {
    let c = rec
        .channel_by_name(name)
        .unwrap_or_else(|| panic!("no channel {name}"));
    (c.role, c.unit)
}

fn log_text(rec: &drumval::Recording) -> String {
    rec.log
        .steps()
        .iter()
        .map(|s| format!("{}\n", s.message))
        .collect()
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("drumval-limits-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// millis, a (m/s²), g (rad/s), temperature, |a|: every role from the data,
/// none from its position.
#[test]
fn a_headerless_si_log_gets_every_role_from_evidence() {
    let rec = load(&good("headerless_si.csv"), &IngestOptions::default()).unwrap();
    assert_eq!(role_of(&rec, "col2"), (Role::AccelX, Unit::MPerS2));
    assert_eq!(role_of(&rec, "col3"), (Role::AccelY, Unit::MPerS2));
    assert_eq!(role_of(&rec, "col4"), (Role::AccelZ, Unit::MPerS2));
    assert_eq!(role_of(&rec, "col5"), (Role::GyroX, Unit::RadPerS));
    assert_eq!(role_of(&rec, "col6"), (Role::GyroY, Unit::RadPerS));
    assert_eq!(role_of(&rec, "col7"), (Role::GyroZ, Unit::RadPerS));
    assert_eq!(role_of(&rec, "col8").0, Role::Temperature);
    assert_eq!(role_of(&rec, "col9").0, Role::Other);
    assert!((rec.timebase.sample_rate_hz.unwrap() - 100.0).abs() < 1e-6);
    let text = log_text(&rec);
    assert!(
        text.contains("col9=other (derived: the magnitude of col2, col3, col4)"),
        "{text}"
    );
    assert!(
        text.contains("col8=temperature (near-constant 19.91 at rest)"),
        "{text}"
    );
}

/// Five columns of noise with no gravity in them: the roles are refused,
/// with the override named, and the override reads the file.
#[test]
fn a_headerless_log_without_evidence_is_refused_and_the_override_reads_it() {
    let dir = temp_dir("noise");
    let path = dir.join("noise.csv");
    let mut text = String::new();
    for i in 0..400u32 {
        let v = |k: u32| (((i * 7919 + k * 104_729) % 1000) as f64 / 1000.0 - 0.5) * 0.2;
        text.push_str(&format!(
            "{},{:.4},{:.4},{:.4},{:.4}\n",
            1000 + 10 * i,
            v(1),
            v(2),
            v(3),
            v(4)
        ));
    }
    std::fs::write(&path, text).unwrap();
    let p = path.to_str().unwrap();
    let (code, _, err) = common::drumval(&["inspect", p]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains(
            "noise.csv: the file has no header, and the data does not say which columns are which"
        ),
        "{err}"
    );
    assert!(
        err.contains("--columns"),
        "the hint names the override: {err}"
    );
    let (code, out, err) =
        common::drumval(&["inspect", p, "--columns", "ax=col2,ay=col3,az=col4,gz=col5"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("col5         gyro_z"), "{out}");
    let _ = std::fs::remove_dir_all(dir);
}

/// `Millis,Sensor,X,Y,Z` rows tagged A (g), G (°/s) and M (µT), on a loop
/// of 10–15 ms: pivoted to an accelerometer, a gyro and a magnetometer kept
/// as `other`, at the accelerometer's own rate, never as one sensor.
#[test]
fn a_tagged_irregular_log_is_pivoted_at_the_accelerometers_rate() {
    let rec = load(&good("tagged_irregular.csv"), &IngestOptions::default()).unwrap();
    for (name, role) in [
        ("A.X", Role::AccelX),
        ("A.Y", Role::AccelY),
        ("A.Z", Role::AccelZ),
    ] {
        assert_eq!(role_of(&rec, name), (role, Unit::G), "{name}");
    }
    for (name, role) in [
        ("G.X", Role::GyroX),
        ("G.Y", Role::GyroY),
        ("G.Z", Role::GyroZ),
    ] {
        assert_eq!(role_of(&rec, name), (role, Unit::DegPerS), "{name}");
    }
    for name in ["M.X", "M.Y", "M.Z"] {
        assert_eq!(role_of(&rec, name).0, Role::Other, "{name}");
    }
    // 12.5 ms on average: 80 Hz, not the 180 rows a second of the file.
    let fs = rec.timebase.sample_rate_hz.unwrap();
    assert!((fs - 80.0).abs() < 2.0, "rate {fs}");
    assert!(
        rec.timebase
            .source
            .contains("resampled from irregular stamps"),
        "{}",
        rec.timebase.source
    );
    let text = log_text(&rec);
    assert!(text.contains("pivoted the tagged rows"), "{text}");
    assert!(text.contains("M = magnetometer"), "{text}");
    // The gyro's 8 °/s tone, not an acceleration.
    let gz = rec.channel_by_name("G.Z").unwrap();
    let peak = gz.data.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    assert!(peak > 6.0 && peak < 9.0, "gyro peak {peak}");
}

/// A tagged log whose tags say nothing (`S1`, `S2`) is refused with the
/// tags listed; naming them reads it.
#[test]
fn unknown_tags_are_refused_until_named() {
    let dir = temp_dir("tags");
    let path = dir.join("tags.csv");
    let mut text = String::from("ms,sensor,x,y,z\n");
    for i in 0..600u32 {
        let t = i as f64 * 0.01;
        let s = (2.0 * std::f64::consts::PI * 5.0 * t).sin();
        text.push_str(&format!(
            "{},S1,{:.4},{:.4},{:.4}\n",
            1000 + 10 * i,
            0.01 + 0.2 * s,
            1.0 + 0.1 * s,
            0.02
        ));
        text.push_str(&format!(
            "{},S2,{:.3},{:.3},{:.3}\n",
            1000 + 10 * i,
            40.0 * s,
            -20.0 * s,
            60.0 * s
        ));
    }
    std::fs::write(&path, text).unwrap();
    let p = path.to_str().unwrap();
    let (code, _, err) = common::drumval(&["inspect", p]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("tags.csv") && err.contains("S1") && err.contains("S2"),
        "{err}"
    );
    assert!(err.contains("--tags"), "the hint names the override: {err}");
    let (code, out, err) = common::drumval(&["inspect", p, "--tags", "sensor:S1=accel,S2=gyro"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("S1.x         accel_x      g"), "{out}");
    assert!(out.contains("S2.z         gyro_z       deg/s"), "{out}");
    let (code, _, err) =
        common::drumval(&["inspect", p, "--tags", "S1=accelerometer,S2=thermometer"]);
    assert_eq!(code, 2);
    assert!(err.contains("thermometer"), "{err}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn tag_specs_parse_strictly() {
    assert_eq!(parse_tags("none").unwrap(), TagOption::Off);
    let TagOption::Given { column, tags } = parse_tags("Sensor:A=accel,G=gyro,M=mag").unwrap()
    else {
        panic!("given");
    };
    assert_eq!(column.as_deref(), Some("Sensor"));
    assert_eq!(tags.len(), 3);
    assert!(parse_tags("A=accel,A=gyro").is_err());
    assert!(parse_tags("A").is_err());
}

/// The shipped tagged run with a wandering loop and a run-down: the
/// accelerometer in g, the gyro in °/s at the accelerometer's rate, and
/// without the speed in its notebook the plateau speed tracked within 2 %.
#[test]
fn the_tagged_run_with_a_wandering_loop_finds_its_plateau() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let (code, out, err) = common::drumval(&["inspect", "data/run12.csv"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("A.X          accel_x      g"), "{out}");
    assert!(out.contains("G.Z          gyro_z       deg/s"), "{out}");
    assert!(out.contains("resampled from irregular stamps"), "{out}");
    // Its stamps' distance from a steady clock is not called jitter.
    assert!(
        out.contains("stamps      off the best steady clock by p50 "),
        "{out}"
    );
    assert!(!out.contains("jitter"), "{out}");
    let (code, json, err) = common::drumval(&["inspect", "data/run12.csv", "--json"]);
    assert_eq!(code, 0, "{err}");
    let j: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(j["resampled"], true, "{json}");
    let dir = temp_dir("run12");
    std::fs::copy(root.join("data/run12.csv"), dir.join("run12.csv")).unwrap();
    let notebook = std::fs::read_to_string(root.join("data/run12.toml")).unwrap();
    let without_speed: String = notebook
        .lines()
        .filter(|l| !l.starts_with("rpm"))
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(dir.join("run12.toml"), without_speed).unwrap();
    let (code, _, err) = common::drumval(&[
        "analyze",
        dir.join("run12.csv").to_str().unwrap(),
        "--out",
        dir.join("out").to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("out/metrics.json")).unwrap())
            .unwrap();
    let rpm = m["tub"]["speed_rpm"].as_f64().unwrap();
    assert!(
        m["tub"]["speed_source"]
            .as_str()
            .unwrap()
            .contains("tracking"),
        "{}",
        m["tub"]["speed_source"]
    );
    assert!(
        (rpm / 1053.0 - 1.0).abs() < 0.02,
        "plateau {rpm} rpm against 1053"
    );
    // The plateau ends where the run-down starts (60 s), not at the log's end.
    let w = m["tub"]["steady_window_s"].as_array().unwrap();
    assert!((w[1].as_f64().unwrap() - 60.0).abs() < 1.5, "{w:?}");
    let _ = std::fs::remove_dir_all(dir);
}

/// A log on a steady clock is never resampled.
#[test]
fn a_steady_clock_is_not_resampled() {
    let rec = load(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("data/run1.csv"),
        &IngestOptions::default(),
    )
    .unwrap();
    assert!(
        !rec.timebase.source.contains("resampled"),
        "{}",
        rec.timebase.source
    );
    assert!(!log_text(&rec).contains("refined the sample times"));
    assert!(!rec.timebase.resampled);
    assert!(rec.summary_text().contains("jitter      p50 "));
    assert_eq!(rec.summary_json()["resampled"], false);
}

/// A millis log of 4000 rows at 200 Hz with its `stamp` made by
/// `glitch(row, true stamp)`.
fn glitched(name: &str, glitch: impl Fn(usize, i64) -> i64) -> (drumval::Recording, Vec<String>) {
    let mut text = String::from("millis,AcX,AcY,AcZ\n");
    for i in 0..4000 {
        let w = (0.7 * i as f64).sin();
        let stamp = glitch(i, 1234 + 5 * i as i64);
        text.push_str(&format!(
            "{stamp},{},{},{}\n",
            (300.0 * w).round(),
            (-1200.0 * w).round(),
            (4096.0 + 40.0 * w).round()
        ));
    }
    crate::load_text(name, &text)
}

/// One glitch of the clock is one stray stamp, not a device reset or a
/// gap with rows made up to fill it: a stamp 400 ms early or late, or one
/// repeated stamp in every 100 rows, gives the clean log's 4000 samples at
/// 200 Hz, the same channels and a repair that says so.
#[test]
fn a_stray_stamp_is_mended_not_taken_for_a_reset_or_a_gap() {
    let (clean, _) = glitched("stray-clean", |_, s| s);
    type Glitch = dyn Fn(usize, i64) -> i64;
    let cases: [(&str, &Glitch, usize); 3] = [
        (
            "stray-early",
            &|i, s| if i == 1000 { s - 400 } else { s },
            1,
        ),
        ("stray-late", &|i, s| if i == 1000 { s + 400 } else { s }, 1),
        (
            "stray-repeat",
            &|i, s| if i % 100 == 50 { s - 5 } else { s },
            40,
        ),
    ];
    for (name, glitch, strays) in cases {
        let (rec, w) = glitched(name, glitch);
        let tb = &rec.timebase;
        let fs = tb.sample_rate_hz.unwrap();
        assert!((fs - 200.0).abs() < 1e-9, "{name}: {fs}");
        assert_eq!(rec.len(), 4000, "{name}");
        assert_eq!(
            (tb.stray_stamps, tb.resets, tb.filled_rows),
            (strays, 0, 0),
            "{name}"
        );
        assert!(w.is_empty(), "{name}: {w:?}");
        for (a, b) in rec.channels.iter().zip(&clean.channels) {
            assert_eq!(a.data, b.data, "{name}: {}", a.name);
        }
        let first = if strays == 1 { 1001 } else { 51 };
        assert!(
            log_text(&rec).contains(&format!("{strays} stray stamp(s) set midway between their neighbours, which lie two sample periods apart (a clock glitch, not a reset or a gap); the first at data row {first}: ")),
            "{name}: {}",
            log_text(&rec)
        );
    }
}

/// A wide headerless log (a clock, 36 small columns, the accelerometer in
/// the middle and its magnitude last): the magnitude is told from the axis
/// along gravity, which is within 1 % of it, and from a small column in
/// place of a small axis, which stays within 1 % too, by how closely it
/// matches; and the search over every three columns is not the search
/// over every three times every fourth.
#[test]
fn a_magnitude_column_in_a_wide_headerless_log_is_told_from_the_axes() {
    let mut text = String::new();
    for i in 0..400 {
        let w = (0.7 * i as f64).sin();
        let (ax, ay, az) = (0.05 * w, -0.08 * w, 1.0 + 0.02 * w);
        let noise: Vec<String> = (0..36)
            .map(|k| {
                format!(
                    "{:.4}",
                    0.2 * (0.37 * (i * (k + 1)) as f64 + k as f64).sin()
                )
            })
            .collect();
        let mag = (ax * ax + ay * ay + az * az).sqrt();
        text.push_str(&format!(
            "{},{},{ax:.4},{ay:.4},{az:.4},{},{mag:.4}\n",
            1234 + 5 * i,
            noise[..18].join(","),
            noise[18..].join(",")
        ));
    }
    let (rec, w) = crate::load_text("wide-magnitude", &text);
    for (role, name) in [
        (Role::AccelX, "col20"),
        (Role::AccelY, "col21"),
        (Role::AccelZ, "col22"),
    ] {
        assert_eq!(
            rec.channel(role).map(|c| c.name.as_str()),
            Some(name),
            "{w:?}"
        );
    }
    assert!(
        w[0].contains("col41=other (derived: the magnitude of col20, col21, col22)"),
        "{w:?}"
    );
}

/// A tagged log sorted by its tag column (each sensor's rows in one block,
/// as a spreadsheet's sort leaves them) is the same tagged log: the tags
/// share the log's time. A column that labels the phases of a run, whose
/// blocks follow one another in time, is not taken for tags.
#[test]
fn a_tagged_log_sorted_by_its_tags_is_still_tagged() {
    let text = std::fs::read_to_string(good("tagged_irregular.csv")).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    lines[1..].sort_by_key(|l| l.split(',').nth(1).unwrap_or(""));
    assert_eq!(lines[1].split(',').nth(1), Some("A"));
    let (sorted, _) = crate::load_text("tags-sorted", &(lines.join("\n") + "\n"));
    let interleaved = load(&good("tagged_irregular.csv"), &IngestOptions::default()).unwrap();
    let names = |r: &drumval::Recording| {
        r.channels
            .iter()
            .map(|c| c.name.clone())
            .collect::<Vec<_>>()
    };
    assert_eq!(names(&sorted), names(&interleaved));
    for (a, b) in sorted.channels.iter().zip(&interleaved.channels) {
        assert_eq!(a.data, b.data, "{}", a.name);
    }
    let mut phases = String::from("millis,phase,ax,ay,az\n");
    for i in 0..800 {
        let (label, amp) = if i < 400 {
            ("rest", 0.01)
        } else {
            ("spin", 0.5)
        };
        let w = amp * (0.7 * i as f64).sin();
        phases.push_str(&format!(
            "{},{label},{w:.4},{:.4},{:.4}\n",
            5 * i,
            -w,
            1.0 + w
        ));
    }
    let (rec, _) = crate::load_text("tags-phases", &phases);
    assert_eq!(rec.len(), 800);
    assert_eq!(
        rec.channel(Role::AccelX).map(|c| c.name.as_str()),
        Some("ax")
    );
    assert!(
        !log_text(&rec).contains("tagged rows"),
        "{}",
        log_text(&rec)
    );
}

/// A headerless log of two IMUs side by side (a clock, then each one's
/// accelerometer and gyro) is refused with the override named, not read
/// with one IMU's axis taken for a magnitude of the other's: with gravity
/// along z, either z is within 1 % of the magnitude of three columns that
/// hold gravity, but neither moves with it.
#[test]
fn two_imus_side_by_side_are_refused_not_mixed() {
    let mut text = String::new();
    for i in 0..2000 {
        let w = (0.7 * i as f64).sin();
        let n = |k: usize| 0.002 * (1.3 * (i * (k + 2)) as f64).sin();
        let row = [
            0.05 * w + n(0),
            -0.08 * w + n(1),
            1.0 + 0.02 * w,
            0.3 * n(2) / 0.002,
            0.3 * n(3) / 0.002,
            5.0 * w,
            0.04 * w + n(4),
            -0.06 * w,
            1.0 + 0.03 * w,
            0.3 * n(5) / 0.002,
            0.3 * n(6) / 0.002,
            4.0 * w,
        ];
        let cells: Vec<String> = row.iter().map(|v| format!("{v:.4}")).collect();
        text.push_str(&format!("{},{}\n", 1234 + 5 * i, cells.join(",")));
    }
    let path = temp_dir("two-imus").join("two_imus.csv");
    std::fs::write(&path, text).unwrap();
    let e = load(&path, &IngestOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("the file has no header, and the data does not say which columns are which: ")
            && e.contains("runs of three columns have gravity's magnitude at rest, and none alone is followed by a gyro that sits near zero"),
        "{e}"
    );
}
