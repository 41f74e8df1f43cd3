//! Inputs the fuzzers found (fuzz/), kept so that CI runs them without a
//! nightly toolchain: each must give an error, never a panic.

mod common;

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
