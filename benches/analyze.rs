//! `analyze` end to end, with plots and the HTML report, on a 10-minute
//! 200 Hz synthetic PLX-DAQ log (10 s rest, then 590 s of spin).
//! Goal: under 2 s here. `cargo bench --bench analyze`.

use drumval::analysis::analyze::AnalyzeOptions;
use drumval::report::analyze_to_dir;
use drumval::synth::{generate, write, SynthConfig};

fn main() {
    let dir = std::env::temp_dir().join(format!("drumval-bench-analyze-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = SynthConfig {
        seed: 42,
        fs: 200.0,
        duration_s: 600.0,
        rest_s: 10.0,
        ..SynthConfig::new()
    };
    let run = generate(&cfg).unwrap();
    write(&run, &dir.join("long.csv")).unwrap();
    LOG.set(dir.clone()).unwrap();
    divan::main();
    std::fs::remove_dir_all(&dir).ok();
}

static LOG: std::sync::OnceLock<std::path::PathBuf> = std::sync::OnceLock::new();

#[divan::bench(sample_count = 5, sample_size = 1)]
fn analyze_10min_200hz_with_plots(b: divan::Bencher) {
    let dir = LOG.get().unwrap();
    let log = dir.join("long.csv");
    let out = dir.join("report");
    let opts = AnalyzeOptions::default();
    b.bench_local(|| analyze_to_dir(&log, &opts, &out).unwrap());
}
