//! Every real log in tests/data/realdata loads (or fails with its exact
//! message): detected columns, units, time source and row count asserted.

use crate::common;

use drumval::ingest::{load, IngestOptions, Role, Unit};

struct Expect {
    file: &'static str,
    rows: usize,
    samples: usize,
    time_source_starts: &'static str,
    columns: &'static [(&'static str, Role, Unit)],
    rate_hz: Option<(f64, f64)>,
    clipped_min: &'static [(&'static str, usize)],
}

const C2: Unit = Unit::AccelCounts { range_g: 2.0 };
const G250: Unit = Unit::GyroCounts { range_dps: 250.0 };

fn cases() -> Vec<Expect> {
    vec![
        Expect {
            file: "plxdaq2_mpu6050_raw_counts.xlsx",
            rows: 38,
            samples: 38,
            time_source_starts: "none",
            columns: &[
                ("AcX", Role::AccelX, C2),
                ("AcY", Role::AccelY, C2),
                ("AcZ", Role::AccelZ, C2),
                ("Tmp", Role::Temperature, Unit::Celsius),
                ("GyX", Role::GyroX, G250),
                ("GyY", Role::GyroY, G250),
                ("GyZ", Role::GyroZ, G250),
            ],
            rate_hz: None,
            clipped_min: &[("AcX", 38), ("AcY", 38)],
        },
        Expect {
            file: "plxdaq1_imu_roll_timeofday.xlsx",
            rows: 431,
            samples: 431,
            time_source_starts: "estimated from the time-of-day column",
            columns: &[
                ("col5", Role::AccelX, Unit::G),
                ("col6", Role::AccelY, Unit::G),
                ("col7", Role::AccelZ, Unit::G),
            ],
            rate_hz: Some((8.51, 0.05)),
            clipped_min: &[],
        },
        Expect {
            file: "mpu6050_machine_vibration_headerless.txt",
            rows: 2000,
            samples: 2000,
            time_source_starts: "seconds column ('col4')",
            columns: &[
                ("col1", Role::AccelX, C2),
                ("col2", Role::AccelY, C2),
                ("col3", Role::AccelZ, C2),
            ],
            rate_hz: Some((217.0, 1.0)),
            clipped_min: &[],
        },
        Expect {
            file: "mpu6050_motor_iso_timestamps_clipped.csv",
            rows: 2511,
            samples: 2511,
            time_source_starts: "ISO-8601 stamps ('timestamp')",
            columns: &[
                ("acc_x", Role::AccelX, Unit::G),
                ("acc_y", Role::AccelY, Unit::G),
                ("acc_z", Role::AccelZ, Unit::G),
                ("gyro_x", Role::GyroX, Unit::DegPerS),
                ("gyro_y", Role::GyroY, Unit::DegPerS),
                ("gyro_z", Role::GyroZ, Unit::DegPerS),
                ("temp", Role::Temperature, Unit::Celsius),
                ("motor_state", Role::Other, Unit::Unknown),
            ],
            rate_hz: Some((62.7, 0.3)),
            clipped_min: &[("acc_x", 100), ("acc_z", 100)],
        },
        Expect {
            file: "mpu6050_washing_machine_cabinet_g.csv",
            rows: 23783,
            samples: 23783,
            time_source_starts: "none",
            columns: &[
                ("x", Role::AccelX, Unit::G),
                ("y", Role::AccelY, Unit::G),
                ("z", Role::AccelZ, Unit::G),
            ],
            rate_hz: None,
            clipped_min: &[],
        },
        Expect {
            file: "mpu6050_fan_putty_log.csv",
            rows: 4372,
            samples: 4372,
            time_source_starts: "none",
            columns: &[
                ("col1", Role::Other, Unit::Unknown),
                ("col2", Role::AccelX, Unit::G),
                ("col3", Role::AccelY, Unit::G),
                ("col4", Role::AccelZ, Unit::G),
            ],
            rate_hz: None,
            clipped_min: &[],
        },
        Expect {
            file: "mpu6050_tilt_si_units_no_time.xlsx",
            rows: 15079,
            samples: 15079,
            time_source_starts: "none",
            columns: &[
                ("AcX", Role::AccelX, Unit::MPerS2),
                ("AcY", Role::AccelY, Unit::MPerS2),
                ("AcZ", Role::AccelZ, Unit::MPerS2),
                ("GyX", Role::GyroX, Unit::RadPerS),
                ("GyY", Role::GyroY, Unit::RadPerS),
                ("GyZ", Role::GyroZ, Unit::RadPerS),
            ],
            rate_hz: None,
            clipped_min: &[],
        },
    ]
}

#[test]
fn every_real_log_loads_with_the_expected_columns_units_and_clock() {
    let dir = common::data("realdata");
    let cases = cases();
    // Every file in the folder is covered by a case.
    for e in std::fs::read_dir(&dir).unwrap() {
        let name = e.unwrap().file_name().into_string().unwrap();
        if name.ends_with(".md") || name == "SHA256SUMS" {
            continue;
        }
        assert!(
            cases.iter().any(|c| c.file == name),
            "no test case for {name}"
        );
    }
    for c in &cases {
        let rec = load(&dir.join(c.file), &IngestOptions::default())
            .unwrap_or_else(|e| panic!("{}: {e}", c.file));
        assert_eq!(rec.provenance.rows_read, c.rows, "{}: rows read", c.file);
        assert_eq!(rec.len(), c.samples, "{}: samples", c.file);
        assert!(
            rec.timebase.source.starts_with(c.time_source_starts),
            "{}: time source '{}'",
            c.file,
            rec.timebase.source
        );
        for (name, role, unit) in c.columns {
            let ch = rec
                .channel_by_name(name)
                .unwrap_or_else(|| panic!("{}: no channel {name}", c.file));
            assert_eq!(ch.role, *role, "{}: role of {name}", c.file);
            assert_eq!(ch.unit, *unit, "{}: unit of {name}", c.file);
        }
        match (c.rate_hz, rec.timebase.sample_rate_hz) {
            (None, None) => {
                assert!(rec
                    .require_rate()
                    .unwrap_err()
                    .to_string()
                    .contains("expected a sample rate for it"));
            }
            (Some((want, tol)), Some(got)) => {
                assert!((got - want).abs() < tol, "{}: rate {got}", c.file)
            }
            (w, g) => panic!("{}: rate expected {w:?}, got {g:?}", c.file),
        }
        for (name, min) in c.clipped_min {
            let ch = rec.channel_by_name(name).unwrap();
            assert!(
                ch.clipped >= *min,
                "{}: {name} clipped {} < {min}",
                c.file,
                ch.clipped
            );
        }
        // The JSON summary carries the documented keys.
        let j = rec.summary_json();
        for key in [
            "format",
            "sheet",
            "rows_read",
            "rows_skipped",
            "columns",
            "time_source",
            "sample_rate_hz",
            "duration_s",
            "jitter_ms",
            "gaps",
            "reordered_rows",
            "clipped",
            "warnings",
        ] {
            assert!(j.get(key).is_some(), "{}: key {key}", c.file);
        }
    }
}

#[test]
fn real_logs_with_a_given_rate_get_a_time_base() {
    let dir = common::data("realdata");
    let opts = IngestOptions {
        rate_hz: Some(9.6),
        ..Default::default()
    };
    let rec = load(&dir.join("mpu6050_washing_machine_cabinet_g.csv"), &opts).unwrap();
    assert_eq!(rec.timebase.sample_rate_hz, Some(9.6));
    assert!((rec.timebase.duration_s.unwrap() - 23782.0 / 9.6).abs() < 1e-9);
}

#[test]
fn terminal_capture_banner_is_skipped_and_counted() {
    let dir = common::data("realdata");
    let rec = load(
        &dir.join("mpu6050_fan_putty_log.csv"),
        &IngestOptions::default(),
    )
    .unwrap();
    let skipped = &rec.provenance.rows_skipped;
    assert_eq!(
        skipped.get("banner or unusable header line (1 of 4 columns named)"),
        Some(&1),
        "{skipped:?}"
    );
    assert_eq!(
        skipped.get("truncated last line (1 of 4 fields)"),
        Some(&1),
        "{skipped:?}"
    );
}

#[test]
fn inspect_json_prints_the_keys_for_every_real_log() {
    let dir = common::data("realdata");
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        if name.ends_with(".md") || name == "SHA256SUMS" {
            continue;
        }
        let (code, out, err) = common::drumval(&["inspect", p.to_str().unwrap(), "--json"]);
        assert_eq!(code, 0, "{name}: {err}");
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        for key in [
            "format",
            "rows_read",
            "columns",
            "time_source",
            "sample_rate_hz",
            "jitter_ms",
            "gaps",
            "clipped",
            "warnings",
        ] {
            assert!(v.get(key).is_some(), "{name}: {key}");
        }
    }
}
