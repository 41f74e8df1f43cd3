//! Signal benchmarks (divan), then the same work timed against SciPy on the
//! same input in the same run, with the ratio printed:
//! - 6th-order zero-phase high-pass + double integration (the paper's chain)
//!   over 10^7 samples;
//! - Welch (Hann, 512/256) over 10^7 samples.
//!
//! `cargo bench --bench signal`. SciPy is found as `python3 -c 'import scipy'`
//! (`pip install scipy`); without it the comparison prints a notice.

use std::time::Instant;

use drumval::signal::integrate::{Chain, ChainConfig, ChainOutput, Method};
use drumval::signal::spectrum::welch;

mod common;

const N: usize = 10_000_000;
const FS: f64 = 200.0;

fn input(n: usize) -> Vec<f64> {
    let mut s: u64 = 0x9E3779B97F4A7C15;
    (0..n)
        .map(|i| {
            let t = i as f64 / FS;
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let noise = ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5;
            (2.0 * std::f64::consts::PI * 17.55 * t).sin()
                + 0.3 * (2.0 * std::f64::consts::PI * 2.2 * t).sin()
                + 0.05
                + 1e-4 * t
                + 0.02 * noise
        })
        .collect()
}

fn chain_cfg() -> ChainConfig {
    ChainConfig {
        order: 6,
        cutoff_hz: 0.5,
        zero_phase: true,
        method: Method::Trapezoid,
        taper: 0.0,
        padlen: None,
    }
}

#[divan::bench(sample_count = 3, sample_size = 1)]
fn chain_1e7(b: divan::Bencher) {
    let x = input(N);
    let mut chain = Chain::new(chain_cfg(), FS).unwrap();
    let mut out = ChainOutput::default();
    b.bench_local(|| chain.run_into(divan::black_box(&x), 2, &mut out).unwrap());
}

#[divan::bench(sample_count = 3, sample_size = 1)]
fn welch_1e7(b: divan::Bencher) {
    let x = input(N);
    b.bench_local(|| welch(divan::black_box(&x), FS, 512, 256).unwrap());
}

fn best_of_3<T>(mut f: impl FnMut() -> T) -> (f64, T) {
    let mut best = f64::INFINITY;
    let mut out = None;
    for _ in 0..3 {
        let t0 = Instant::now();
        let o = f();
        best = best.min(t0.elapsed().as_secs_f64());
        out = Some(o);
    }
    (best, out.unwrap())
}

fn compare_with_scipy() {
    let x = input(N);
    let path = std::env::temp_dir().join(format!("drumval-bench-{}.f64", std::process::id()));
    let bytes: Vec<u8> = x.iter().flat_map(|v| v.to_le_bytes()).collect();
    std::fs::write(&path, bytes).unwrap();
    let mut chain = Chain::new(chain_cfg(), FS).unwrap();
    // Fresh output vectors every run (as SciPy allocates), and the planned
    // use: the same output vectors reused.
    let (t_fresh, _) = best_of_3(|| chain.run(&x, 2).unwrap().displacement.len());
    let mut reused = ChainOutput::default();
    let (t_chain, _) = best_of_3(|| chain.run_into(&x, 2, &mut reused).unwrap());
    let d = reused.displacement;
    let (t_welch, (_, p)) = best_of_3(|| welch(&x, FS, 512, 256).unwrap());
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tools/scipy_signal.py");
    let d_path = path.with_extension("scipy-displacement.f64");
    let out = common::python(&[
        script,
        path.to_str().unwrap(),
        &FS.to_string(),
        d_path.to_str().unwrap(),
    ]);
    std::fs::remove_file(&path).ok();
    println!("\n== drumval vs SciPy, same input, {N} samples at {FS} Hz");
    println!(
        "drumval: chain {t_chain:.3} s (outputs reused; {t_fresh:.3} s with fresh outputs), welch {t_welch:.3} s"
    );
    match out {
        Ok(v) => {
            let (sc, sw) = (
                v["chain_s"].as_f64().unwrap(),
                v["welch_s"].as_f64().unwrap(),
            );
            println!("SciPy:   chain {sc:.3} s, welch {sw:.3} s");
            println!(
                "ratio (SciPy time / drumval time): chain {:.2}x ({:.2}x with fresh outputs), welch {:.2}x",
                sc / t_chain,
                sc / t_fresh,
                sw / t_welch
            );
            let ws = v["welch_sum"].as_f64().unwrap();
            let psum: f64 = p.iter().sum();
            let sd: Vec<f64> = std::fs::read(&d_path)
                .unwrap()
                .chunks_exact(8)
                .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
                .collect();
            std::fs::remove_file(&d_path).ok();
            let peak = sd.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let worst = d
                .iter()
                .zip(&sd)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            println!(
                "agreement: chain displacement max |diff| {:.3e} of its peak, welch sum {:.3e} relative",
                worst / peak,
                ((psum - ws) / ws).abs()
            );
        }
        Err(e) => println!("SciPy comparison skipped: {e}"),
    }
}

fn main() {
    divan::main();
    compare_with_scipy();
}
