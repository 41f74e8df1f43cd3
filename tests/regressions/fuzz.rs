//! Inputs the fuzzers found (fuzz/), kept so that CI runs them without a
//! nightly toolchain: each must give an error, never a panic.

use crate::common;

use drumval::ingest::{load, IngestOptions};

#[test]
fn xls_rk_record_with_col_last_before_col_first() {
    // calamine 0.40 subtracts u16 column bounds without a check
    // (xls.rs:1180); drumval reports a malformed workbook.
    let p = common::fixture("fuzz/xls_rk_record_overflow.xls");
    let e = load(&p, &IngestOptions::default()).unwrap_err().to_string();
    assert!(e.contains("xls_rk_record_overflow.xls"), "{e}");
    assert!(
        e.contains("cannot open as a workbook") || e.contains("malformed"),
        "{e}"
    );
    let (code, _, err) = common::drumval(&["inspect", p.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
}

#[test]
fn a_clock_jump_of_a_day_is_closed_not_filled() {
    // 166 rows, one of whose millis stamps jumps 83,600 s ahead: filling it
    // took 17 million samples and 20+ s under the fuzzer. The stamps either
    // side of it are two periods apart: it is one stray stamp.
    let p = common::fixture("fuzz/millis_jump_17m_samples.csv");
    let t0 = std::time::Instant::now();
    let rec = load(&p, &IngestOptions::default()).unwrap();
    assert!(t0.elapsed().as_secs_f64() < 2.0);
    assert!(
        rec.len() < 2 * rec.provenance.rows_read + 1000,
        "{} samples from {} rows",
        rec.len(),
        rec.provenance.rows_read
    );
    let log = serde_json::to_string(&rec.log).unwrap();
    assert!(
        log.contains("the first at data row 60: 83605.445 s between 5.44 s and 5.45 s"),
        "{log}"
    );
    // Where the clock stays a day ahead, the log was interrupted: the jump
    // is closed up to one period, not filled.
    let mut text = String::from("millis,AcX,AcY,AcZ\n");
    for k in 0..400u64 {
        let stamp = 5 * k + if k >= 60 { 83_600_000 } else { 0 };
        let w = (k as f64 * 0.55).sin();
        text.push_str(&format!("{stamp},{},16384,0\n", (4000.0 * w).round()));
    }
    let t0 = std::time::Instant::now();
    let rec = drumval::ingest::load_bytes(
        std::path::Path::new("jump.csv"),
        text.as_bytes(),
        &IngestOptions::default(),
    )
    .unwrap();
    assert!(t0.elapsed().as_secs_f64() < 2.0);
    assert_eq!(rec.len(), 400);
    assert!(
        rec.log.warnings().iter().any(|w| w.starts_with(
            "the log was interrupted at data row 61: the clock jumps 83600.005 s ahead"
        )),
        "{:?}",
        rec.log.warnings()
    );
}

#[test]
fn a_short_gap_is_still_filled() {
    // 0.5 s missing at 200 Hz (100 rows) is below the 1 s limit: filled.
    let mut s = String::from("millis,AcX,AcY,AcZ\n");
    for k in 0..1000u64 {
        if (400..500).contains(&k) {
            continue;
        }
        s.push_str(&format!(
            "{},{},16384,0\n",
            5 * k,
            (k as f64 * 0.55).sin().mul_add(4000.0, 0.0).round()
        ));
    }
    let rec = drumval::ingest::load_bytes(
        std::path::Path::new("g.csv"),
        s.as_bytes(),
        &IngestOptions::default(),
    )
    .unwrap();
    assert_eq!(rec.len(), 1000);
    assert_eq!(rec.timebase.filled_rows, 100);
}

#[test]
fn a_workbook_declaring_a_huge_range_is_refused() {
    // Two stray cells 19281 rows and 2817 columns apart: converting the
    // dense range took 4.6 GB. Sheets over 25 million cells are refused.
    let p = common::fixture("fuzz/xls_huge_declared_range.xls");
    let e = load(&p, &IngestOptions::default()).unwrap_err().to_string();
    assert!(
        e.contains("refused, too large: sheet 'Simple Data' spans 19281 rows x 2817 columns"),
        "{e}"
    );
}
