//! `drumval simulate` as a whole process against SciPy's
//! `solve_ivp(method='DOP853')` on the same model, in the same run: 30 s
//! of run-up and spin of the Table I drum (the Eq. 47 torque off, as in
//! tools/scipy_model.py), output at 100 Hz, rtol 1e-9 (atol 1e-12), the
//! CLI's default method, writing its CSV (22 columns).
//!
//! drumval's time is the process from spawn to exit (start-up, the solve,
//! the element angles, lengths and tensions, the CSV written, synced and
//! renamed into place), best of 20, once into the temp directory and, where
//! there is one, once into /dev/shm (no disk under the sync); timed before
//! and after SciPy. SciPy's is its solve alone, best of 2, without Python's
//! start-up or any output written. `cargo bench --bench simulate_process`.

use std::path::Path;
use std::process::Command;
use std::time::Instant;

mod common;

const DURATION: &str = "30";
const FS: &str = "100";
const RTOL: &str = "1e-9";

/// One `drumval simulate` run writing `out`; its wall time in seconds.
fn run(out: &Path) -> f64 {
    let t0 = Instant::now();
    let o = Command::new(env!("CARGO_BIN_EXE_drumval"))
        .args([
            "simulate",
            "--duration",
            DURATION,
            "--fs",
            FS,
            "--rtol",
            RTOL,
        ])
        .args(["--set", "T_amp=0", "--set", "T_bias=0", "--out"])
        .arg(out)
        .output()
        .unwrap();
    let t = t0.elapsed().as_secs_f64();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    t
}

fn best(out: &Path, n: usize) -> f64 {
    (0..n).map(|_| run(out)).fold(f64::INFINITY, f64::min)
}

#[divan::bench(sample_count = 20, sample_size = 1)]
fn simulate_30s_process(b: divan::Bencher) {
    let out = std::env::temp_dir().join(format!("drumval-bench-sim-{}.csv", std::process::id()));
    b.bench_local(|| run(&out));
    std::fs::remove_file(&out).ok();
}

/// The largest difference of y, z and alpha of drumval's CSV `out` from
/// SciPy's (`sc`: 3 a sample), as a fraction of each signal's peak.
fn agreement(out: &Path, sc: &[f64]) -> f64 {
    let text = std::fs::read_to_string(out).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').take(4).map(|f| f.parse().unwrap()).collect())
        .collect();
    let mut worst = 0.0f64;
    for j in 0..3 {
        let peak = rows.iter().fold(0.0f64, |m, r| m.max(r[j + 1].abs()));
        let d = rows
            .iter()
            .enumerate()
            .fold(0.0f64, |m, (i, r)| m.max((r[j + 1] - sc[3 * i + j]).abs()));
        worst = worst.max(d / peak);
    }
    worst
}

fn main() {
    divan::main();
    let tmp = std::env::temp_dir().join(format!("drumval-bench-sim-{}.csv", std::process::id()));
    let shm = Path::new("/dev/shm").is_dir().then(|| {
        Path::new("/dev/shm").join(format!("drumval-bench-sim-{}.csv", std::process::id()))
    });
    let before = (best(&tmp, 20), shm.as_deref().map(|p| best(p, 20)));
    let sc_out = tmp.with_extension("scipy.f64");
    let res = common::python(&[
        concat!(env!("CARGO_MANIFEST_DIR"), "/tools/scipy_model.py"),
        DURATION,
        FS,
        RTOL,
        sc_out.to_str().unwrap(),
    ]);
    let after = (best(&tmp, 20), shm.as_deref().map(|p| best(p, 20)));
    let disk = before.0.min(after.0);
    let ram = before.1.zip(after.1).map(|(a, b)| a.min(b));
    println!("\n== drumval simulate (process, default method) vs SciPy solve_ivp(DOP853), {DURATION} s at rtol {RTOL}, output at {FS} Hz");
    println!(
        "drumval process, CSV into {}: {:.2} ms (best of 20 before SciPy {:.2} ms, after {:.2} ms)",
        std::env::temp_dir().display(),
        disk * 1e3,
        before.0 * 1e3,
        after.0 * 1e3
    );
    if let Some(r) = ram {
        println!("drumval process, CSV into /dev/shm: {:.2} ms", r * 1e3);
    }
    match res {
        Ok(v) => {
            let secs = v["seconds"].as_f64().unwrap();
            let sc: Vec<f64> = std::fs::read(&sc_out)
                .unwrap()
                .chunks_exact(8)
                .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
                .collect();
            println!(
                "SciPy DOP853 solve: {secs:.3} s ({} evaluations)",
                v["nfev"]
            );
            println!(
                "ratio (SciPy solve time / drumval process time): {:.0}x into {}{}",
                secs / disk,
                std::env::temp_dir().display(),
                ram.map_or(String::new(), |r| format!(
                    ", {:.0}x into /dev/shm",
                    secs / r
                ))
            );
            println!(
                "agreement: max |diff| of y, z, alpha {:.2e} of peak",
                agreement(&tmp, &sc)
            );
        }
        Err(e) => println!("SciPy comparison skipped: {e}"),
    }
    for p in [Some(tmp.clone()), shm, Some(sc_out)].into_iter().flatten() {
        std::fs::remove_file(p).ok();
    }
}
