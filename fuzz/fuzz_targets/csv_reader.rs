//! Bytes to a Recording or an error, through the text sniffer and parser:
//! never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let opts = drumval::ingest::IngestOptions::default();
    let _ = drumval::ingest::load_bytes(std::path::Path::new("fuzz.csv"), data, &opts);
    let opts = drumval::ingest::IngestOptions { rate_hz: Some(100.0), ..Default::default() };
    let _ = drumval::ingest::load_bytes(std::path::Path::new("fuzz.txt"), data, &opts);
});
