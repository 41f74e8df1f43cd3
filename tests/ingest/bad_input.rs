//! The bad-input corpus in tests/fixtures: each case asserts the message a
//! user sees (and, through the binary, the exit code 2), or, where the file
//! is loadable, the repair or warning that says what was done.

use crate::common;
use crate::load_text;

use drumval::ingest::{load, IngestOptions};

fn err(name: &str) -> String {
    match load(&common::fixture(name), &IngestOptions::default()) {
        Ok(_) => panic!("{name} loaded, expected an error"),
        Err(e) => e.to_string(),
    }
}

fn assert_contains(msg: &str, parts: &[&str]) {
    for p in parts {
        assert!(msg.contains(p), "message lacks '{p}':\n{msg}");
    }
}

#[test]
fn empty_file() {
    assert_contains(
        &err("bad/empty.csv"),
        &[
            "bad/empty.csv",
            "the file is empty",
            "expected a sensor log",
        ],
    );
}

#[test]
fn header_only() {
    assert_contains(
        &err("bad/header_only.csv"),
        &[
            "header_only.csv",
            "line 1",
            "found only a header (Time,Timer,millis,AcX",
            "expected numeric rows",
        ],
    );
}

/// Many lines, none with a number: the message quotes one, rather than
/// calling the first a lone header.
#[test]
fn an_all_text_file_names_a_line_without_numbers() {
    let text = "name,place,note\nalpha,drum,spin\nbeta,tub,stop\n";
    let e = drumval::ingest::load_bytes(
        std::path::Path::new("words.csv"),
        text.as_bytes(),
        &IngestOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("words.csv")
            && e.contains("no line holds numbers (line 2: 'alpha,drum,spin')")
            && e.contains("expected rows of numbers"),
        "{e}"
    );
}

#[test]
fn text_in_a_numeric_column() {
    assert_contains(
        &err("bad/text_in_numeric.csv"),
        &[
            "text_in_numeric.csv",
            "line 4",
            "column 'AcY'",
            "found 'abc'",
            "expected a number",
        ],
    );
}

#[test]
fn nan_and_inf() {
    assert_contains(
        &err("bad/nan_inf.csv"),
        &[
            "nan_inf.csv",
            "line 3",
            "column 'AcY'",
            "found 'NaN'",
            "expected a finite number",
        ],
    );
}

/// A number past the doubles' range reads as infinite: the message says so
/// rather than leave the user to look for an `inf` the file does not hold.
#[test]
fn a_number_beyond_the_doubles_range_is_named_as_infinite() {
    let text = format!("t,x\n0,1\n0.01,2e400\n0.02,3\n0.03,{}\n", "9".repeat(400));
    let e = drumval::ingest::load_bytes(
        std::path::Path::new("overflow.csv"),
        text.as_bytes(),
        &IngestOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert_contains(
        &e,
        &[
            "overflow.csv",
            "line 3",
            "column 'x'",
            "found 'inf'",
            "a value beyond ±1.8e308 reads as infinite",
        ],
    );
}

/// A sample rate given for a log that has a clock is not used, and the
/// log says so rather than leave the user to think it was.
#[test]
fn a_rate_given_for_a_log_with_a_clock_is_named_unused() {
    let text: String = std::iter::once("t,x\n".to_string())
        .chain((0..50).map(|i| format!("{},{}\n", i as f64 / 100.0, i % 7)))
        .collect();
    let opts = IngestOptions {
        rate_hz: Some(250.0),
        ..Default::default()
    };
    let rec =
        drumval::ingest::load_bytes(std::path::Path::new("clocked.csv"), text.as_bytes(), &opts)
            .unwrap();
    assert!((rec.timebase.sample_rate_hz.unwrap() - 100.0).abs() < 1e-9);
    let said: Vec<&str> = rec.log.steps().iter().map(|s| s.message.as_str()).collect();
    assert!(
        said.contains(&"a sample rate of 250 Hz was given, but the log has a clock ('t'): the times come from the clock and the rate given is not used"),
        "{said:?}"
    );
}

/// A column given a clock's role by the column roles that the time base
/// does not read (a second clock beside the one it takes) is named unused:
/// the column leaves its own role (here the gyro's) for nothing. So is a
/// sheet named for a text log.
#[test]
fn a_clock_or_a_sheet_the_log_does_not_use_is_named_unused() {
    let text: String = std::iter::once("millis,AcX,GyZ\n".to_string())
        .chain((0..50).map(|i| format!("{},{},{}\n", 10 * i, i % 7, 0.5 * i as f64)))
        .collect();
    let said = |opts: IngestOptions| -> Vec<String> {
        let path = std::path::Path::new("two_clocks.csv");
        let rec = drumval::ingest::load_bytes(path, text.as_bytes(), &opts).unwrap();
        assert!((rec.timebase.sample_rate_hz.unwrap() - 100.0).abs() < 1e-9);
        rec.log.steps().iter().map(|s| s.message.clone()).collect()
    };
    let given = said(IngestOptions {
        columns: drumval::ingest::parse_column_roles("time=GyZ").unwrap(),
        ..Default::default()
    });
    assert!(
        given.iter().any(|m| m == "column 'GyZ' was given the role time_seconds, but the times come from 'millis': it is not used"),
        "{given:?}"
    );
    // A sheet named for a text log is not used either.
    let sheet = said(IngestOptions {
        sheet: Some("Data".into()),
        ..Default::default()
    });
    assert!(
        sheet.iter().any(|m| m
            == "a sheet ('Data') was given, but the log is text, not a workbook: it is not used"),
        "{sheet:?}"
    );
    // Detected clocks the time base passes over are not remarked on.
    let detected = said(IngestOptions::default());
    assert!(
        !detected.iter().any(|m| m.contains("is not used")),
        "{detected:?}"
    );
}

#[test]
fn single_row() {
    assert_contains(
        &err("bad/single_row.csv"),
        &["single_row.csv", "only 1 data row", "line 2", "at least 2"],
    );
}

#[test]
fn wrong_delimiter() {
    assert_contains(
        &err("bad/wrong_delimiter.csv"),
        &[
            "wrong_delimiter.csv",
            "line 2",
            "'0|0.01|1.00|0.02'",
            "separated by '|'",
            "expected ',', ';', tab or spaces",
        ],
    );
}

#[test]
fn xlsx_without_a_numeric_sheet() {
    assert_contains(
        &err("bad/no_numeric_sheet.xlsx"),
        &[
            "no_numeric_sheet.xlsx",
            "no sheet holds numeric data",
            "'Simple Data' (2x2 cells, no numbers)",
            "'Settings'",
        ],
    );
}

#[test]
fn missing_sheet_is_named() {
    let opts = IngestOptions {
        sheet: Some("Data".into()),
        ..Default::default()
    };
    let e = load(&common::fixture("bad/no_numeric_sheet.xlsx"), &opts)
        .unwrap_err()
        .to_string();
    assert_contains(&e, &["no sheet named 'Data'", "'Simple Data', 'Settings'"]);
}

#[test]
fn constant_signal_loads_with_a_warning() {
    let rec = load(
        &common::fixture("bad/constant.csv"),
        &IngestOptions::default(),
    )
    .unwrap();
    let w = rec.log.warnings();
    assert!(
        w.iter()
            .any(|m| m == "channel 'AcY' is constant (16384) over all 200 samples"),
        "{w:?}"
    );
}

#[test]
fn truncated_last_line_is_skipped_and_counted() {
    let rec = load(
        &common::fixture("bad/truncated_last_line.csv"),
        &IngestOptions::default(),
    )
    .unwrap();
    assert_eq!(rec.provenance.rows_read, 100);
    assert_eq!(
        rec.provenance
            .rows_skipped
            .get("truncated last line (2 of 4 fields)"),
        Some(&1)
    );
}

#[test]
fn utf16_unicode_text_export_is_decoded() {
    let rec = load(
        &common::fixture("bad/utf16_unicode_text.txt"),
        &IngestOptions::default(),
    )
    .unwrap();
    assert_eq!(rec.provenance.rows_read, 100);
    assert!(rec.provenance.dialect.contains("UTF-16LE"));
    assert!(rec
        .log
        .steps()
        .iter()
        .any(|s| s.message == "decoded UTF-16LE text (an Excel \"Unicode text\" export)"));
    assert!((rec.timebase.sample_rate_hz.unwrap() - 200.0).abs() < 1e-9);
}

#[test]
fn the_binary_exits_2_with_the_message_on_every_bad_file() {
    for (name, part) in [
        ("bad/empty.csv", "the file is empty"),
        ("bad/header_only.csv", "found only a header"),
        ("bad/text_in_numeric.csv", "found 'abc', expected a number"),
        ("bad/nan_inf.csv", "found 'NaN'"),
        ("bad/single_row.csv", "only 1 data row"),
        ("bad/wrong_delimiter.csv", "separated by '|'"),
        ("bad/no_numeric_sheet.xlsx", "no sheet holds numeric data"),
        ("bad/does_not_exist.csv", "cannot read"),
    ] {
        let p = common::fixture(name);
        let (code, out, err) = common::drumval(&["inspect", p.to_str().unwrap()]);
        assert_eq!(code, 2, "{name}: exit code; stderr {err}");
        assert!(out.is_empty(), "{name}: nothing on stdout on failure");
        assert!(err.starts_with("drumval: error: "), "{name}: {err}");
        assert!(err.contains(part), "{name}: {err}");
    }
}

#[test]
fn usage_errors_exit_2() {
    let p = common::fixture("bad/constant.csv");
    let (code, _, err) = common::drumval(&["inspect", p.to_str().unwrap(), "--accel-range", "3"]);
    assert_eq!(code, 2);
    assert!(
        err.contains(
            "'--accel-range <ACCEL_RANGE>': accelerometer range (g) '3': expected 2, 4, 8 or 16"
        ),
        "{err}"
    );
    let (code, _, err) = common::drumval(&["inspect", p.to_str().unwrap(), "--columns", "ax=Nope"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("the column roles name 'Nope' for accel_x, but the file has no such column"),
        "{err}"
    );
    let (code, _, _) = common::drumval(&["inspect"]);
    assert_eq!(code, 2);
}

/// A data-like row far wider than the data (run-together lines) is skipped
/// with its reason: kept, it would give every row a column per field.
#[test]
fn an_overlong_row_is_skipped_not_widened_into_columns() {
    let mut text = String::from("t,ax,ay,az\n");
    for i in 0..200 {
        text.push_str(&format!(
            "{},{},0.01,1.0\n",
            i as f64 * 0.01,
            (i % 7) as f64 * 0.1
        ));
        if i == 100 {
            let wide: Vec<String> = (0..3000).map(|k| k.to_string()).collect();
            text.push_str(&wide.join(","));
            text.push('\n');
        }
    }
    let rec = drumval::ingest::load_bytes(
        std::path::Path::new("wide.csv"),
        text.as_bytes(),
        &IngestOptions::default(),
    )
    .unwrap();
    assert_eq!(rec.provenance.rows_read, 200);
    assert_eq!(
        rec.channels.len(),
        3,
        "{:?}",
        rec.channels.iter().map(|c| &c.name).collect::<Vec<_>>()
    );
    assert_eq!(
        rec.provenance
            .rows_skipped
            .get("overlong row (over 16 fields; the data has 4)"),
        Some(&1)
    );
}

/// A device (a serial port, `/dev/zero`) is refused at once: its reading
/// may never end.
#[cfg(unix)]
#[test]
fn a_device_is_refused_not_read_forever() {
    let e = load(std::path::Path::new("/dev/zero"), &IngestOptions::default())
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "cannot read /dev/zero: it is a device (a serial port, say), not a log file: save the log to a file first"
    );
}

/// A unit that gravity at rest contradicts is warned about, not taken on
/// trust: a header saying g over values in m/s² reads 9.81 g at rest.
#[test]
fn a_header_unit_that_gravity_contradicts_is_warned_about() {
    let mut text = String::from("time (s),ax (g),ay (g),az (g)\n");
    for i in 0..400 {
        let t = i as f64 * 0.01;
        let w = 0.01 * (7.0 * t).sin();
        text.push_str(&format!("{t:.2},{w:.4},{:.4},{:.4}\n", -w, 9.81 + w));
    }
    let (_, w) = load_text("gravity", &text);
    assert!(
        w.iter().any(|w| w.starts_with("the accelerometer reads 9.8")
            && w.contains("g at rest in g (from the header), not 1 g: the unit or the range is likely wrong")),
        "{w:?}"
    );
}

/// A time column's unit in its header is used (`Time (ms)`); one read as
/// seconds by its name alone that steps in whole numbers at under 5 Hz is
/// warned about, as device milliseconds taken for seconds.
#[test]
fn a_time_column_in_ms_is_read_from_its_header_or_warned_about() {
    let rows = |head: &str| {
        let mut text = format!("{head},ax,ay,az\n");
        for i in 0..400 {
            let w = 0.01 * (0.7 * i as f64).sin();
            text.push_str(&format!("{},{w:.4},{:.4},{:.4}\n", 5 * i, -w, 1.0 + w));
        }
        load_text(&format!("tms-{}", head.len()), &text)
    };
    let (labelled, _) = rows("Time (ms)");
    assert!((labelled.timebase.sample_rate_hz.unwrap() - 200.0).abs() < 1e-9);
    assert_eq!(labelled.timebase.source, "device millis ('Time (ms)')");
    let (bare, w) = rows("time");
    assert!((bare.timebase.sample_rate_hz.unwrap() - 0.2).abs() < 1e-12);
    assert!(
        w.contains(&"the time column 'time' read as seconds gives 0.2000 Hz, in whole-number steps of 5.000 as device milliseconds or microseconds would be: if they are, give the unit in its header, e.g. 'time (ms)'".to_string()),
        "{w:?}"
    );
}

/// A header repeated in the middle of the data with its columns in
/// another order (two logs joined) is refused where it stands, not
/// skipped as noise with the rows below it read into the first header's
/// columns; a header repeated as it was is skipped.
#[test]
fn a_header_that_changes_in_the_middle_is_refused() {
    let rows = |second: &str| {
        let mut text = String::from("t,ax,ay,az\n");
        for i in 0..400 {
            if i == 200 {
                text.push_str(second);
                text.push('\n');
            }
            let w = 0.01 * (0.7 * i as f64).sin();
            text.push_str(&format!(
                "{:.3},{w:.4},{:.4},{:.4}\n",
                i as f64 * 0.005,
                -w,
                1.0 + w
            ));
        }
        let path = std::env::temp_dir().join(format!(
            "drumval-header-{}-{}.csv",
            second.len(),
            std::process::id()
        ));
        std::fs::write(&path, text).unwrap();
        let r = load(&path, &IngestOptions::default()).map(|rec| rec.len());
        std::fs::remove_file(&path).unwrap();
        r.map_err(|e| e.to_string().replace(&path.display().to_string(), "LOG"))
    };
    assert_eq!(
        rows("t,ay,ax,az").unwrap_err(),
        "LOG: line 202: a header in the middle of the data ('t,ay,ax,az') that orders its columns otherwise than the header at line 1 ('t,ax,ay,az'): the rows below it would be read into the wrong columns; expected one header a file: split the file at line 202"
    );
    assert!(rows("time,gx,gy,gz")
        .unwrap_err()
        .contains("('time,gx,gy,gz') that names other columns than the header at line 1"));
    assert_eq!(rows("t,ax,ay,az").unwrap(), 400);
}

/// A headerless log too wide for the evidence is refused at once: the
/// search over column triples grows as the cube of the width (1,000
/// columns took 13 s, 10,000 did not end).
#[test]
fn a_headerless_log_too_wide_for_the_evidence_is_refused() {
    let row = |i: usize| {
        let cells: Vec<String> = (0..1000)
            .map(|j| format!("{:.3}", ((i * 31 + j * 17) % 101) as f64 / 7.0))
            .collect();
        cells.join(",") + "\n"
    };
    let text: String = (0..20).map(row).collect();
    let path = std::env::temp_dir().join(format!("drumval-wide-{}.csv", std::process::id()));
    std::fs::write(&path, &text).unwrap();
    let read = load(&path, &IngestOptions::default()).map(|r| r.channels.len());
    let err = read.unwrap_err().to_string();
    std::fs::remove_file(&path).unwrap();
    assert!(
        err.contains("the file has no header, and the data does not say which columns are which: 1000 columns of values, more than the 64 whose roles the data can tell apart"),
        "{err}"
    );
}

/// A header with one name fewer than the rows have fields (a sketch that
/// prints the header without its millis) is refused: read as it was, each
/// name sat one column off, `AcX` holding the millis. With the roles named
/// the log reads, with a warning.
#[test]
fn a_header_short_of_the_fields_is_refused() {
    let mut text = String::from("AcX,AcY,AcZ\n");
    for i in 0..400 {
        let w = (0.7 * i as f64).sin();
        let (x, y) = ((300.0 * w).round(), (-1200.0 * w).round());
        text.push_str(&format!("{},{x},{y},{}\n", 1000 + 5 * i, 4096.0 + y));
    }
    let path =
        std::env::temp_dir().join(format!("drumval-short-header-{}.csv", std::process::id()));
    std::fs::write(&path, &text).unwrap();
    let err = load(&path, &IngestOptions::default())
        .unwrap_err()
        .to_string();
    assert_eq!(
        err.replace(&path.display().to_string(), "LOG"),
        "LOG: line 1: the header ('AcX,AcY,AcZ') names 3 columns, but the data rows hold 4 fields: which name belongs to which field is unsure (a logger that prints its header without the time column gives this, and every name then sits one column off); expected a name for every field: add the missing names to the header, or name each column's role"
    );
    let named = IngestOptions {
        columns: drumval::ingest::parse_column_roles("millis=AcX,ax=AcY,ay=AcZ,az=col4").unwrap(),
        ..Default::default()
    };
    let rec = load(&path, &named).unwrap();
    std::fs::remove_file(&path).unwrap();
    assert_eq!(rec.len(), 400);
    assert!((rec.timebase.sample_rate_hz.unwrap() - 200.0).abs() < 1e-9);
    let w: Vec<String> = rec
        .log
        .warnings()
        .into_iter()
        .map(|w| w.to_string())
        .collect();
    assert!(
        w.iter().any(|w| w
            .contains("the header names 3 columns, but the rows hold 4 fields: roles as named")),
        "{w:?}"
    );
}

/// A 1 s time-of-day column that passes midnight still gives the rate;
/// one that does not advance says why there is none.
#[test]
fn a_time_of_day_column_past_midnight_gives_the_rate() {
    let rows = |second: &dyn Fn(usize) -> usize| {
        let mut text = String::from("Time,AcX,AcY,AcZ\n");
        for i in 0..2000 {
            let s = second(i) % 86_400;
            let w = (0.7 * i as f64).sin();
            text.push_str(&format!(
                "{:02}:{:02}:{:02},{},{},{}\n",
                s / 3600,
                s % 3600 / 60,
                s % 60,
                (300.0 * w).round(),
                (-1200.0 * w).round(),
                (4096.0 + 40.0 * w).round()
            ));
        }
        load_text("midnight", &text)
    };
    let (rec, _) = rows(&|i| 86_395 + i / 200);
    assert_eq!(rec.timebase.sample_rate_hz, Some(200.0));
    let (rec, w) = rows(&|_| 3600);
    assert_eq!(rec.timebase.sample_rate_hz, None);
    assert!(
        w.contains(&"the time-of-day column 'Time' does not advance through the log, so no rate comes from it: the sample rate is unknown (give it, or [sensor] sample_rate_hz in the config)".to_string()),
        "{w:?}"
    );
}

/// A binary file's bytes are escaped in the message, never echoed raw to
/// the terminal (a NUL, an escape sequence that would colour it).
#[test]
fn binary_bytes_are_escaped_in_messages() {
    let path = std::env::temp_dir().join(format!("drumval-binary-{}.csv", std::process::id()));
    std::fs::write(&path, b"\x00\x01\x02 garbage \x1b[31mred\n\x00\x00\n").unwrap();
    let e = load(&path, &IngestOptions::default())
        .unwrap_err()
        .to_string();
    std::fs::remove_file(&path).unwrap();
    assert!(!e.chars().any(|c| c.is_control()), "{e:?}");
    assert!(e.contains("(line 2: '\\u{0}\\u{0}')"), "{e}");
}
