//! Bytes to a Recording or an error, through calamine: never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let opts = drumval::ingest::IngestOptions::default();
    for name in ["fuzz.xlsx", "fuzz.xls", "fuzz.ods"] {
        let _ = drumval::ingest::load_bytes(std::path::Path::new(name), data, &opts);
    }
});
