//! `calibrate`: k, c and m_u fitted to one 60 s, 200 Hz synthetic log of a
//! machine whose suspension is off Table I (k +18 %, c −19 %), from Table I,
//! with the default options (each run's p0 and lag fitted too). The goal
//! is under 2 s on a 2-core machine; the simulations run and the values
//! found are printed. `cargo bench --bench calibrate`.

use std::path::PathBuf;
use std::sync::OnceLock;

use drumval::analysis::calibrate::{calibrate, CalibrateOptions};
use drumval::model::Direction;
use drumval::synth::{generate, write, SynthConfig};

static LOG: OnceLock<PathBuf> = OnceLock::new();

fn main() {
    let dir = std::env::temp_dir().join(format!("drumval-bench-calibrate-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut cfg = SynthConfig {
        seed: 51,
        direction: Direction::Ccw,
        fs: 200.0,
        ..SynthConfig::new()
    };
    cfg.params.k = 3900.0;
    cfg.params.c = 45.0;
    let log = dir.join("machine-b.csv");
    write(&generate(&cfg).unwrap(), &log).unwrap();
    LOG.set(log).unwrap();
    divan::main();
    std::fs::remove_dir_all(&dir).ok();
}

/// The default fit, timed whole (the log's analysis included).
#[divan::bench(sample_count = 5, sample_size = 1)]
fn k_c_m_u_on_60_s_at_200_hz() {
    let (cal, _) = calibrate(&[LOG.get().unwrap().clone()], &CalibrateOptions::default()).unwrap();
    let v: Vec<String> = cal
        .parameters
        .iter()
        .take(3)
        .map(|p| format!("{} {:.5e}", p.name, p.value))
        .collect();
    eprintln!(
        "{} simulations, {} solver evaluations, {:.3} s in the calibration; {} (truth k 3.9e3, c 4.5e1, m_u 5e-1)",
        cal.evaluations,
        cal.iterations,
        cal.elapsed_s,
        v.join(", ")
    );
}
