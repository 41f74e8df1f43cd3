//! `batch` scaling: the shipped data/ end to end (goal: under 10 s), and 100
//! synthetic runs (60 s at 200 Hz each, half ccw, half cw) with `--jobs` 1
//! and 2; the printout gives the speed-up. `cargo bench --bench batch`.

use std::path::PathBuf;
use std::sync::OnceLock;

use drumval::analysis::analyze::AnalyzeOptions;
use drumval::analysis::batch::{expand_inputs, run_all};
use drumval::model::Direction;
use drumval::synth::{generate, write, SynthConfig};

static DIR: OnceLock<PathBuf> = OnceLock::new();

fn main() {
    let dir = std::env::temp_dir().join(format!("drumval-bench-batch-{}", std::process::id()));
    let logs = dir.join("logs");
    std::fs::create_dir_all(&logs).unwrap();
    for i in 0..100u64 {
        let cfg = SynthConfig {
            seed: 1000 + i,
            direction: if i % 2 == 0 {
                Direction::Ccw
            } else {
                Direction::Cw
            },
            ..SynthConfig::new()
        };
        write(&generate(&cfg).unwrap(), &logs.join(format!("r{i:03}.csv"))).unwrap();
    }
    DIR.set(dir.clone()).unwrap();
    divan::main();
    std::fs::remove_dir_all(&dir).ok();
}

/// Each run's report, as `drumval batch` writes it.
fn write_report(a: &drumval::analysis::Analysis, dir: &std::path::Path) -> drumval::Result<()> {
    drumval::report::write_report(a, dir).map(|_| ())
}

#[divan::bench(sample_count = 3, sample_size = 1)]
fn shipped_data(b: divan::Bencher) {
    let files =
        expand_inputs(&[PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/data"))]).unwrap();
    let out = DIR.get().unwrap().join("out-data");
    b.bench_local(|| {
        run_all(
            &files,
            &AnalyzeOptions::default(),
            &out,
            2,
            &write_report,
            &|| {},
        )
        .unwrap()
    });
}

#[divan::bench(args = [1, 2], sample_count = 1, sample_size = 1)]
fn hundred_runs(b: divan::Bencher, jobs: usize) {
    let dir = DIR.get().unwrap();
    let files = expand_inputs(&[dir.join("logs")]).unwrap();
    let out = dir.join(format!("out-{jobs}"));
    b.bench_local(|| {
        run_all(
            &files,
            &AnalyzeOptions::default(),
            &out,
            jobs,
            &write_report,
            &|| {},
        )
        .unwrap()
    });
}
