//! TOML text to a config (every table checked) or a sidecar, or an error:
//! never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(cfg) = drumval::analysis::config::Config::parse(text, None) {
        let _ = cfg.analysis();
        let _ = drumval::analysis::config::resolve_params("paper", &cfg, &[]);
    }
    let _ = drumval::analysis::sidecar::parse(text);
});
