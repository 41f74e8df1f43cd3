//! `batch` scaling: the shipped data/ end to end (goal: under 10 s); 100
//! synthetic runs (60 s at 200 Hz each, half ccw, half cw) with `--jobs` 1
//! and 2; and a fleet of synthetic runs (1000 by default,
//! `DRUMVAL_BENCH_RUNS` to change it) listed in a run manifest over four
//! machines, analysed with two jobs as one batch and as two shards merged,
//! each with the figure per run printed. `cargo bench --bench batch`.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::time::Instant;

use drumval::analysis::analyze::AnalyzeOptions;
use drumval::analysis::batch::{expand_inputs, run_all, run_plan, Plan, Run, Shard};
use drumval::analysis::{claim, manifest, merge, summary::Summary};
use drumval::model::Direction;
use drumval::report::batch::{write_outputs, write_run, SeriesFormat};
use drumval::synth::{generate, write, SynthConfig};
use rayon::prelude::*;

static DIR: OnceLock<PathBuf> = OnceLock::new();

/// The fleet's size: `DRUMVAL_BENCH_RUNS`, else 1000.
fn fleet_runs() -> usize {
    std::env::var("DRUMVAL_BENCH_RUNS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1000)
}

/// Synthetic 60 s logs `r0000.csv`, ... in `dir`, half ccw, half cw.
fn make_logs(dir: &Path, n: usize) {
    std::fs::create_dir_all(dir).unwrap();
    (0..n).into_par_iter().for_each(|i| {
        let cfg = SynthConfig {
            seed: 1000 + i as u64,
            direction: if i % 2 == 0 {
                Direction::Ccw
            } else {
                Direction::Cw
            },
            ..SynthConfig::new()
        };
        write(&generate(&cfg).unwrap(), &dir.join(format!("r{i:04}.csv"))).unwrap();
    });
}

fn main() {
    let dir = std::env::temp_dir().join(format!("drumval-bench-batch-{}", std::process::id()));
    make_logs(&dir.join("logs"), 100);
    let n = fleet_runs();
    let t = Instant::now();
    make_logs(&dir.join("fleet"), n);
    let mut text = String::from("file,machine\n");
    for i in 0..n {
        text.push_str(&format!("r{i:04}.csv,M{}\n", i % 4 + 1));
    }
    std::fs::write(dir.join("fleet").join("runs.csv"), text).unwrap();
    eprintln!(
        "fleet: {n} logs of 60 s made in {:.1} s",
        t.elapsed().as_secs_f64()
    );
    DIR.set(dir.clone()).unwrap();
    divan::main();
    std::fs::remove_dir_all(&dir).ok();
}

/// Each run's report, as `drumval batch` writes it.
fn write_report(a: &drumval::analysis::Analysis, dir: &Path) -> drumval::Result<()> {
    write_run(a, dir, SeriesFormat::Csv)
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

/// One part of the fleet's batch, as `drumval batch --manifest --shard`
/// runs it: the runs, the summary frame, the claim, the outputs.
fn fleet_part(plan: &Plan, shard: Shard, out: &Path) -> usize {
    let runs: Vec<&Run> = plan.shard(shard);
    let rows = run_plan(&runs, out, 2, &write_report, &|| {}).unwrap();
    let summary = Summary::from_rows(&rows).unwrap();
    let c = claim::claim(&summary).unwrap();
    write_outputs(out, &summary, &c, &plan.part_info(shard), &|r| {
        r.run.clone()
    })
    .unwrap();
    rows.iter().filter(|r| r.is_ok()).count()
}

fn fleet_plan() -> Plan {
    let m = manifest::load(&DIR.get().unwrap().join("fleet").join("runs.csv")).unwrap();
    Plan::of_manifest(&m, &AnalyzeOptions::default(), &|_| unreachable!())
}

fn per_run(what: &str, t: Instant, n: usize) {
    let s = t.elapsed().as_secs_f64();
    eprintln!(
        "{what}: {n} runs in {s:.1} s, {:.1} ms per run",
        1e3 * s / n as f64
    );
}

#[divan::bench(sample_count = 1, sample_size = 1)]
fn fleet_manifest_unsharded(b: divan::Bencher) {
    let out = DIR.get().unwrap().join("fleet-whole");
    b.bench_local(|| {
        let t = Instant::now();
        let plan = fleet_plan();
        let ok = fleet_part(&plan, Shard::WHOLE, &out);
        assert_eq!(ok, plan.runs.len());
        per_run("fleet, one batch, 2 jobs", t, plan.runs.len());
    });
}

#[divan::bench(sample_count = 1, sample_size = 1)]
fn fleet_manifest_two_shards_merged(b: divan::Bencher) {
    let dir = DIR.get().unwrap();
    b.bench_local(|| {
        let t = Instant::now();
        let plan = fleet_plan();
        let outs: Vec<PathBuf> = (1..=2)
            .map(|k| dir.join(format!("fleet-part{k}")))
            .collect();
        for (k, out) in outs.iter().enumerate() {
            fleet_part(&plan, Shard { k: k + 1, n: 2 }, out);
        }
        let tm = Instant::now();
        let parts: Vec<merge::Part> = outs.iter().map(|o| merge::read_part(o).unwrap()).collect();
        let (whole, summary) = merge::merge(&parts).unwrap();
        let c = claim::claim(&summary).unwrap();
        let merged = dir.join("fleet-merged");
        std::fs::create_dir_all(&merged).unwrap();
        write_outputs(&merged, &summary, &c, &whole, &|r| r.run.clone()).unwrap();
        eprintln!("fleet merge: {:.3} s", tm.elapsed().as_secs_f64());
        per_run(
            "fleet, two shards in turn, 2 jobs each, and the merge",
            t,
            plan.runs.len(),
        );
    });
}
