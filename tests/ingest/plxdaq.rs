//! PLX-DAQ traits: separators and decimal comma, BOM and CRLF, command words,
//! the ROW,SET ring buffer, dropped and duplicated rows.

use crate::common;

use drumval::ingest::{load, IngestOptions, Role, Unit};

fn load_good(name: &str) -> drumval::Recording {
    load(
        &common::fixture(&format!("good/{name}")),
        &IngestOptions::default(),
    )
    .unwrap()
}

/// The synthetic tone the fixtures were written with, in counts.
fn acx(i: usize) -> f64 {
    let t = i as f64 * 0.005;
    (8000.0 * (2.0 * std::f64::consts::PI * 17.5 * t).sin()).trunc()
}

#[test]
fn semicolon_decimal_comma_bom_crlf_preamble_trailing_columns() {
    let rec = load_good("plxdaq_semicolon_decimal_comma.csv");
    assert_eq!(
        rec.provenance.dialect,
        "delimiter ';', decimal comma, UTF-8 with BOM, CRLF"
    );
    assert_eq!(rec.provenance.rows_read, 300);
    assert_eq!(
        rec.provenance.rows_skipped.get("preamble before the data"),
        Some(&2)
    );
    assert_eq!(
        rec.channels
            .iter()
            .filter(|c| c.role.is_accel() || c.role.is_gyro())
            .count(),
        6
    );
    let ax = rec.channel(Role::AccelX).unwrap();
    assert_eq!(ax.name, "AcX");
    assert_eq!(ax.unit, Unit::AccelCounts { range_g: 2.0 });
    assert!((rec.timebase.sample_rate_hz.unwrap() - 200.0).abs() < 1e-9);
    assert!(rec
        .timebase
        .source
        .starts_with("device millis ('millis'), scale from TIMER ('Timer')"));
    assert_eq!(ax.data[7], acx(7));
}

#[test]
fn command_words_are_stripped() {
    let rec = load_good("plxdaq_command_words.csv");
    assert_eq!(rec.provenance.rows_read, 300);
    let msgs: Vec<&str> = rec.log.steps().iter().map(|s| s.message.as_str()).collect();
    assert!(
        msgs.contains(&"stripped the PLX-DAQ 'DATA,' word from 300 row(s)"),
        "{msgs:?}"
    );
    assert!(
        msgs.iter()
            .any(|m| m.starts_with("skipped 2 PLX-DAQ command line(s)")),
        "{msgs:?}"
    );
    assert_eq!(rec.channel(Role::AccelY).unwrap().name, "AcY");
}

#[test]
fn ring_buffer_is_put_back_in_time_order() {
    let rec = load_good("plxdaq_ring_buffer.csv");
    assert_eq!(rec.timebase.reordered_rows, 200);
    let ax = rec.channel(Role::AccelX).unwrap();
    for (j, v) in ax.data.iter().enumerate() {
        assert_eq!(*v, acx(100 + j), "sample {j}");
    }
    assert!((rec.time[0] - 0.5).abs() < 1e-12, "{}", rec.time[0]);
}

#[test]
fn dropped_row_is_filled_from_the_local_harmonic_model_and_duplicate_dropped() {
    let rec = load_good("plxdaq_gap_and_duplicate.csv");
    assert_eq!(rec.timebase.duplicate_rows, 1);
    assert_eq!(rec.timebase.gaps.len(), 1);
    assert_eq!(rec.timebase.gaps[0].1, 1);
    assert!((rec.timebase.gaps[0].0 - 0.75).abs() < 1e-9);
    assert_eq!(rec.len(), 300);
    let ax = rec.channel(Role::AccelX).unwrap();
    // The filled sample is within the counts' truncation of the true tone
    // (a linear fill would be off by thousands of counts here).
    assert!(
        (ax.data[150] - acx(150)).abs() < 20.0,
        "{} vs {}",
        ax.data[150],
        acx(150)
    );
    assert!(rec.log.steps().iter().any(|s| s
        .message
        .starts_with("filled 1 dropped row(s) in 1 gap(s) by a local least-squares fit")));
}

#[test]
fn xls_workbook_data_sheet_is_found_behind_a_template_sheet() {
    let rec = load_good("plxdaq_v1.xls");
    assert_eq!(rec.provenance.format, drumval::ingest::Format::Xls);
    assert_eq!(rec.provenance.sheet.as_deref(), Some("Simple Data"));
    assert_eq!(rec.provenance.rows_read, 200);
    assert!((rec.timebase.sample_rate_hz.unwrap() - 100.0).abs() < 1e-9);
    assert_eq!(rec.channel(Role::GyroZ).unwrap().name, "GyZ");
}

#[test]
fn ods_workbook_loads() {
    let rec = load_good("libreoffice.ods");
    assert_eq!(rec.provenance.format, drumval::ingest::Format::Ods);
    assert_eq!(rec.provenance.sheet.as_deref(), Some("Messung"));
    assert_eq!(rec.provenance.rows_read, 200);
    assert_eq!(
        rec.channel(Role::AccelX).unwrap().unit,
        Unit::AccelCounts { range_g: 2.0 }
    );
}

#[test]
fn a_device_reset_is_unwrapped_not_taken_for_a_ring_buffer() {
    let rec = load_good("millis_reset.csv");
    assert_eq!(rec.timebase.resets, 1);
    assert_eq!(rec.timebase.reordered_rows, 0);
    assert!(rec.timebase.gaps.is_empty());
    assert_eq!(rec.len(), 200);
    assert!(rec
        .log
        .warnings()
        .iter()
        .any(|w| w.starts_with("the clock stepped back from 5.595 s to 0.300 s at data row 121")));
}

#[test]
fn sheet_can_be_named() {
    let opts = IngestOptions {
        sheet: Some("simple data".into()),
        ..Default::default()
    };
    let rec = load(&common::fixture("good/plxdaq_v1.xls"), &opts).unwrap();
    assert_eq!(rec.provenance.sheet.as_deref(), Some("Simple Data"));
    let opts = IngestOptions {
        sheet: Some("Simple Data with Plots".into()),
        ..Default::default()
    };
    let e = load(&common::fixture("good/plxdaq_v1.xls"), &opts)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains(
            "sheet 'Simple Data with Plots', cell A1: found only a header (Connect using PLX-DAQ)"
        ),
        "{e}"
    );
}

#[test]
fn millis_rollover_is_unwrapped() {
    // 2^32 ms: the Arduino's millis() wraps after 49.7 days.
    let wrap = 4_294_967_296u64;
    let mut text = String::from("millis,AcX,AcY,AcZ\n");
    for i in 0..100u64 {
        let ms = (wrap - 250 + i * 5) % wrap;
        text.push_str(&format!("{ms},{},16384,0\n", i * 10));
    }
    let rec = drumval::ingest::load_bytes(
        std::path::Path::new("rollover.csv"),
        text.as_bytes(),
        &IngestOptions::default(),
    )
    .unwrap();
    assert_eq!(rec.len(), 100);
    assert!(rec.timebase.gaps.is_empty());
    assert_eq!(rec.timebase.resets, 0);
    assert!(
        rec.log
            .steps()
            .iter()
            .any(|s| s.message == "unwrapped a millis() rollover at row 51"),
        "{:?}",
        rec.log.steps()
    );
    assert!((rec.timebase.sample_rate_hz.unwrap() - 200.0).abs() < 1e-6);
}

/// A log whose lines end in a carriage return alone (Excel for Mac's "CSV
/// (Macintosh)") reads as the same log with line feeds: the same rows,
/// channels and time base, and the repair recorded.
#[test]
fn carriage_return_line_ends_read_as_the_same_log() {
    let src = common::fixture("good/plxdaq_semicolon_decimal_comma.csv");
    let text = std::fs::read_to_string(&src).unwrap().replace("\r\n", "\r");
    assert!(!text.contains('\n'));
    let cr = std::env::temp_dir().join(format!("drumval-cr-{}.csv", std::process::id()));
    std::fs::write(&cr, text).unwrap();
    let (a, b) = (
        load_good("plxdaq_semicolon_decimal_comma.csv"),
        load(&cr, &IngestOptions::default()).unwrap(),
    );
    std::fs::remove_file(&cr).unwrap();
    assert_eq!(
        b.provenance.dialect,
        "delimiter ';', decimal comma, UTF-8 with BOM, CR line ends"
    );
    assert_eq!(b.provenance.rows_read, a.provenance.rows_read);
    assert_eq!(b.timebase.sample_rate_hz, a.timebase.sample_rate_hz);
    assert_eq!(b.channels.len(), a.channels.len());
    for (x, y) in a.channels.iter().zip(&b.channels) {
        assert_eq!((&x.name, &x.unit, &x.data), (&y.name, &y.unit, &y.data));
    }
    assert!(b.log.steps().iter().any(|s| {
        s.message
        == "the lines end in a carriage return alone (a classic Mac text export): read as line ends"
    }));
}

/// Empty cells are filled, and never silently: a few make a warning that
/// says so, a stretch longer than a second (or over 5 % of the column) one
/// that says the values are made up, with the count, share and span.
#[test]
fn empty_cells_are_filled_with_a_warning_that_counts_them() {
    let src = common::fixture("good/plxdaq_semicolon_decimal_comma.csv");
    let text = std::fs::read_to_string(&src).unwrap();
    let blank = |from: usize, to: usize| -> String {
        // Data lines follow the two preamble lines and the header.
        let lines: Vec<String> = text
            .split("\r\n")
            .enumerate()
            .map(|(i, l)| {
                if (from + 3..to + 3).contains(&i) {
                    let mut f: Vec<&str> = l.split(';').collect();
                    f[3] = "";
                    f.join(";")
                } else {
                    l.to_string()
                }
            })
            .collect();
        lines.join("\r\n")
    };
    let path = std::env::temp_dir().join(format!("drumval-empty-{}.csv", std::process::id()));
    let warnings = |from: usize, to: usize| {
        std::fs::write(&path, blank(from, to)).unwrap();
        let rec = load(&path, &IngestOptions::default()).unwrap();
        assert_eq!(rec.timebase.filled_cells, to - from);
        let w: Vec<String> = rec
            .log
            .warnings()
            .into_iter()
            .map(|w| w.to_string())
            .filter(|w| w.starts_with("'AcX'"))
            .collect();
        w
    };
    let few = warnings(100, 103);
    assert_eq!(
        few,
        ["'AcX': 3 of 300 cells (1.0 %) were empty and are filled, the longest stretch 3 sample(s) (0.015 s): made up from the neighbouring samples"]
    );
    let most = warnings(60, 300);
    assert_eq!(
        most,
        ["'AcX': 240 of 300 cells (80.0 %) were empty and are filled, the longest stretch 240 sample(s) (1.200 s): far more than a repair can make up: the values there are made up, not measured; trim the log to where the column was recorded"]
    );
    std::fs::remove_file(&path).unwrap();
}
