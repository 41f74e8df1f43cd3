//! Ingest benchmark (divan), then drumval against its peers on the same
//! file in the same run, with the ratios printed:
//!
//! - `ingest::load` of a clean 2,000,000-row `t,x` CSV (43 MB, 200 Hz,
//!   written here, deterministic), against `polars.read_csv` and
//!   `pandas.read_csv` (tools/peer_csv.py), taking turns round after round;
//! - `drumval integrate` as a process on that file (read, the paper's chain
//!   at order 4 and 1 Hz, write `t,input,velocity,displacement`), against
//!   pandas and SciPy doing the same (tools/scipy_integrate.py);
//! - the load again, against the same peers, on the same run written as
//!   many loggers print it, its numbers varying in length from row to row
//!   (no goal; it shows what a parse that relies on predicted lengths
//!   loses).
//!
//! The machine here has slow spells: drumval and the load's peers take
//! turns in one loop, and drumval's integrate is timed before and after
//! its peer and the best of both is taken. `cargo bench --bench ingest`;
//! the peers from `pip install polars pandas scipy`, each skipped with a
//! notice when missing.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use drumval::ingest::{load, IngestOptions, Recording};

mod common;
use common::{python, Peer};

/// The binary's allocator, so that `load` here is the binary's.
#[global_allocator]
static ALLOC: drumval::alloc::LargePages = drumval::alloc::LargePages;

const ROWS: usize = 2_000_000;
const FS: f64 = 200.0;

/// The bench's run, row by row: `t` in 5 ms steps, `x` a 17.55 Hz tone
/// with noise, and the row's draw of the random sequence.
fn run_rows() -> impl Iterator<Item = (f64, f64, u64)> {
    let mut s: u64 = 0x9E3779B97F4A7C15;
    (0..ROWS).map(move |i| {
        let t = i as f64 / FS;
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let noise = ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5;
        let x = (2.0 * std::f64::consts::PI * 17.55 * t).sin() + 0.02 * noise;
        (t, x, s)
    })
}

/// The `t,x` log: `t` as `%.3f`, `x` as `%.9f`.
fn write_log(path: &Path) {
    let mut w = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    writeln!(w, "t,x").unwrap();
    for (t, x, _) in run_rows() {
        writeln!(w, "{t:.3},{x:.9}").unwrap();
    }
    settle(w);
}

/// Write out and sync the log, so that its write-back to disk is done
/// before any reader is timed, not racing the first rounds.
fn settle(w: std::io::BufWriter<std::fs::File>) {
    w.into_inner().unwrap().sync_all().unwrap();
}

/// The same run as [`write_log`] as many loggers print it, the numbers
/// varying in length from row to row: `t` in its shortest form (`0.005`,
/// `0.01`, `1`), `x` with 3 to 9 decimals, trailing zeros dropped.
fn write_varying_log(path: &Path) {
    let mut w = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    writeln!(w, "t,x").unwrap();
    for (t, x, s) in run_rows() {
        let x = format!("{x:.*}", 3 + (s >> 7) as usize % 7);
        let x = x.trim_end_matches('0').trim_end_matches('.');
        writeln!(w, "{t},{x}").unwrap();
    }
    settle(w);
}

fn log_path() -> PathBuf {
    std::env::temp_dir().join(format!("drumval-bench-ingest-{}.csv", std::process::id()))
}

#[divan::bench(sample_count = 3, sample_size = 1)]
fn load_2e6_rows(b: divan::Bencher) {
    let path = log_path();
    write_log(&path);
    b.bench_local(|| load(divan::black_box(&path), &IngestOptions::default()).unwrap());
    std::fs::remove_file(&path).ok();
}

/// Best of `n` runs of `f`, and its last result.
fn best_of<T>(n: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut best = f64::INFINITY;
    let mut out = None;
    for _ in 0..n {
        let t0 = Instant::now();
        let o = f();
        best = best.min(t0.elapsed().as_secs_f64());
        out = Some(o);
    }
    (best, out.unwrap())
}

fn read_f64(path: &Path) -> Vec<f64> {
    std::fs::read(path)
        .unwrap_or_default()
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
        .collect()
}

/// Rounds of the load comparison, after one round that warms every reader.
const ROUNDS: usize = 9;

/// The smallest and the median of `v` (not empty).
fn best_and_median(v: &[f64]) -> (f64, f64) {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    let median = if n % 2 == 1 {
        s[n / 2]
    } else {
        (s[n / 2 - 1] + s[n / 2]) / 2.0
    };
    (s[0], median)
}

/// drumval's load of `path` and a read by each of `names` with `peer`, in
/// turns, a round to warm up and then [`ROUNDS`]: drumval's times, each
/// reader's, and drumval's last recording. A peer that fails stops the
/// peers' reads there, with its reason printed.
fn take_turns(
    path: &Path,
    mut peer: Option<Peer>,
    names: &[&str],
) -> (Vec<f64>, Vec<Vec<f64>>, Recording) {
    let (mut ours, mut theirs) = (Vec::new(), vec![Vec::new(); names.len()]);
    let mut rec = None;
    for round in 0..=ROUNDS {
        // The recording before is freed outside the time of this load.
        drop(rec.take());
        let t0 = Instant::now();
        rec = Some(load(path, &IngestOptions::default()).unwrap());
        let t = t0.elapsed().as_secs_f64();
        if round > 0 {
            ours.push(t);
        }
        for (name, times) in names.iter().zip(&mut theirs) {
            match peer.as_mut().map(|p| p.time(name)) {
                Some(Ok(s)) if round > 0 => times.push(s),
                Some(Err(e)) => {
                    println!("peers stopped at round {round}: {name}: {e}");
                    peer = None;
                }
                _ => {}
            }
        }
    }
    (ours, theirs, rec.unwrap())
}

/// drumval's load and each peer's read of `path` in turns, round after
/// round: the best of each, and each round's peer time over drumval's,
/// whose median stands against the slow spells that reach a round whole.
fn compare_load(path: &Path, what: &str) {
    let x_path = path.with_extension("polars-x.f64");
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tools/peer_csv.py");
    let started = Peer::start(&[script, path.to_str().unwrap(), x_path.to_str().unwrap()]);
    let (peer, hello) = match started {
        Ok((p, h)) => (Some(p), h),
        Err(e) => (None, serde_json::json!({ "error": e })),
    };
    let names: Vec<&str> = ["polars", "pandas"]
        .into_iter()
        .filter(|n| hello[n].is_string())
        .collect();
    let (ours, theirs, rec) = take_turns(path, peer, &names);
    let size = std::fs::metadata(path).unwrap().len() as f64 / 1e6;
    let (best, median) = best_and_median(&ours);
    println!("\n== ingest of a {what} {ROWS}-row t,x CSV ({size:.1} MB), same file, same run, {ROUNDS} rounds in turn after one to warm up");
    println!(
        "drumval ingest::load: best {best:.3} s, median {median:.3} s ({} samples at {:.3} Hz)",
        rec.len(),
        rec.timebase.sample_rate_hz.unwrap_or(f64::NAN)
    );
    for (name, times) in names.iter().zip(&theirs).filter(|(_, t)| !t.is_empty()) {
        let (b, m) = best_and_median(times);
        let paired: Vec<f64> = times.iter().zip(&ours).map(|(p, o)| p / o).collect();
        let (lo, mid) = best_and_median(&paired);
        let hi = paired.iter().copied().fold(f64::MIN, f64::max);
        println!(
            "{name}.read_csv ({name} {}): best {b:.3} s, median {m:.3} s",
            hello[name].as_str().unwrap_or("?")
        );
        println!(
            "ratio ({name} time / drumval time): of the bests {:.2}x; by round, median {mid:.2}x (from {lo:.2}x to {hi:.2}x)",
            b / best
        );
    }
    for missing in ["polars", "pandas"].iter().filter(|n| !names.contains(n)) {
        let why = &hello[format!("{missing}_error")];
        let why = why
            .as_str()
            .or(hello["error"].as_str())
            .unwrap_or("not found");
        println!("{missing} comparison skipped: {why}");
    }
    let polars_x = read_f64(&x_path);
    if polars_x.is_empty() {
        println!("agreement: skipped, polars wrote no x column");
    } else {
        let x = &rec.channel_by_name("x").unwrap().data;
        let same = x.len() == polars_x.len()
            && x.iter()
                .zip(&polars_x)
                .all(|(a, b)| a.to_bits() == b.to_bits());
        println!("agreement: x bit-identical to polars' column: {same}");
    }
    std::fs::remove_file(&x_path).ok();
}

fn compare_integrate(path: &Path) {
    let out = path.with_extension("drumval-integrate.csv");
    let integrate = || {
        let o = Command::new(env!("CARGO_BIN_EXE_drumval"))
            .args(["integrate", path.to_str().unwrap(), "--column", "x"])
            .args(["--order", "4", "--highpass", "1", "--out"])
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    let (t1, _) = best_of(3, integrate);
    let py_out = path.with_extension("scipy-integrate.csv");
    let d_path = path.with_extension("scipy-d.f64");
    let peer = python(&[
        concat!(env!("CARGO_MANIFEST_DIR"), "/tools/scipy_integrate.py"),
        path.to_str().unwrap(),
        py_out.to_str().unwrap(),
        "4",
        "1",
        "2",
        d_path.to_str().unwrap(),
    ]);
    let (t2, _) = best_of(3, integrate);
    let ours = t1.min(t2);
    println!(
        "\n== drumval integrate (process) against pandas + SciPy (read, chain, write), same file"
    );
    println!(
        "drumval integrate: {ours:.3} s (best of 3 before the peer {t1:.3} s, after {t2:.3} s)"
    );
    match peer {
        Ok(v) => {
            let secs = v["seconds"].as_f64().unwrap_or(f64::NAN);
            println!(
                "pandas + SciPy: {secs:.3} s, best of 2 (read {:.3} s, chain {:.3} s, write {:.3} s; pandas {}, SciPy {}, NumPy {})",
                v["read_s"].as_f64().unwrap_or(f64::NAN),
                v["chain_s"].as_f64().unwrap_or(f64::NAN),
                v["write_s"].as_f64().unwrap_or(f64::NAN),
                v["pandas"].as_str().unwrap_or("?"),
                v["scipy"].as_str().unwrap_or("?"),
                v["numpy"].as_str().unwrap_or("?"),
            );
            println!(
                "ratio (pandas + SciPy time / drumval time): {:.2}x",
                secs / ours
            );
            let theirs = read_f64(&d_path);
            let text = std::fs::read_to_string(&out).unwrap();
            let d: Vec<f64> = text
                .lines()
                .skip(1)
                .map(|l| l.rsplit(',').next().unwrap().parse().unwrap())
                .collect();
            let peak = theirs.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let worst = d
                .iter()
                .zip(&theirs)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            println!(
                "agreement: displacement max |diff| {:.3e} of its peak ({} and {} rows)",
                worst / peak,
                d.len(),
                theirs.len()
            );
        }
        Err(e) => println!("pandas + SciPy comparison skipped: {e}"),
    }
    for p in [&out, &py_out, &d_path] {
        std::fs::remove_file(p).ok();
    }
}

fn main() {
    divan::main();
    let path = log_path();
    write_log(&path);
    compare_load(&path, "clean");
    compare_integrate(&path);
    write_varying_log(&path);
    compare_load(&path, "clean, numbers of varying length,");
    std::fs::remove_file(&path).ok();
}
