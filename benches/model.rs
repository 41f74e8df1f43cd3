//! Model benchmark (divan): 60 s of run-up and spin of the Table I drum at
//! rtol 1e-9, output at 200 Hz, by each of drumval's three methods (DP5(4),
//! DOP853, Adams PECE); then the same run with SciPy's
//! `solve_ivp(method='DOP853')` at the same rtol in the same run, with the
//! speed ratio and the agreement (max |diff| / peak) printed.
//!
//! Two drumval timings: the states at the output times (`states_into`,
//! the work SciPy's script does: `sol.y` at `t_eval`), and the whole
//! `simulate`, which adds the accelerations and the four elements'
//! lengths, rates, tensions and angles at every output.
//!
//! `cargo bench --bench model`; SciPy from `pip install scipy`.

use std::time::Instant;

use drumval::model::excitation::Direction;
use drumval::model::params::Params;
use drumval::model::simulate::{simulate, states_into, uniform_times};
use drumval::model::Drum;
use drumval::ode::{Method, SolverOptions};

mod common;

const DURATION: f64 = 60.0;
const FS: f64 = 200.0;
const RTOL: f64 = 1e-9;

fn params() -> Params {
    let mut p = Params::paper();
    p.T_amp = 0.0;
    p.T_bias = 0.0;
    p
}

fn opts(method: Method) -> SolverOptions {
    SolverOptions {
        method,
        rtol: RTOL,
        atol: RTOL * 1e-3,
        ..Default::default()
    }
}

#[divan::bench(sample_count = 10, args = [Method::Dp54, Method::Dop853, Method::Adams])]
fn simulate_60s_rtol_1e9(b: divan::Bencher, method: Method) {
    let times = uniform_times(DURATION, FS).unwrap();
    let p = params();
    b.bench_local(|| {
        simulate(&p, Direction::Ccw, divan::black_box(&times), &opts(method)).unwrap()
    });
}

#[divan::bench(sample_count = 10, args = [Method::Dp54, Method::Dop853, Method::Adams])]
fn states_60s_rtol_1e9(b: divan::Bencher, method: Method) {
    let times = uniform_times(DURATION, FS).unwrap();
    let drum = Drum::new(params(), Direction::Ccw.sign());
    let mut states = vec![[0.0; 6]; times.len()];
    b.bench_local(|| {
        states_into(
            &drum,
            [0.0; 6],
            divan::black_box(&times),
            &opts(method),
            &mut states,
        )
        .unwrap()
    });
}

/// Best of ten solves with `method`: the whole `simulate`, and the states
/// alone (a fresh output vector each time, as SciPy makes). Run before
/// and after SciPy's solves.
fn timed(method: Method, times: &[f64]) -> (f64, f64, drumval::model::Trajectory) {
    let p = params();
    let drum = Drum::new(p, Direction::Ccw.sign());
    let (mut best, mut best_states) = (f64::INFINITY, f64::INFINITY);
    let mut tr = None;
    for _ in 0..10 {
        let t0 = Instant::now();
        let r = simulate(&p, Direction::Ccw, times, &opts(method)).unwrap();
        best = best.min(t0.elapsed().as_secs_f64());
        tr = Some(r);
        let t0 = Instant::now();
        let mut states = vec![[0.0; 6]; times.len()];
        states_into(&drum, [0.0; 6], times, &opts(method), &mut states).unwrap();
        best_states = best_states.min(t0.elapsed().as_secs_f64());
        let tr = tr.as_ref().unwrap();
        assert_eq!(states, tr.states, "the states differ from simulate's");
    }
    (best, best_states, tr.unwrap())
}

fn main() {
    divan::main();
    let times = uniform_times(DURATION, FS).unwrap();
    let mut runs: Vec<(Method, f64, f64, drumval::model::Trajectory)> =
        [Method::Dp54, Method::Dop853, Method::Adams]
            .into_iter()
            .map(|m| {
                let (t, ts, tr) = timed(m, &times);
                (m, t, ts, tr)
            })
            .collect();
    let out = std::env::temp_dir().join(format!("drumval-bench-model-{}.f64", std::process::id()));
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tools/scipy_model.py");
    let res = common::python(&[
        script,
        &DURATION.to_string(),
        &FS.to_string(),
        &RTOL.to_string(),
        out.to_str().unwrap(),
    ]);
    // drumval again after SciPy, and the best of both: the machine here has
    // slow spells of a second or more (both sides' times double in them),
    // and one falling on drumval's ten runs would decide the ratio.
    for run in runs.iter_mut() {
        let (t, ts, _) = timed(run.0, &times);
        run.1 = run.1.min(t);
        run.2 = run.2.min(ts);
    }
    println!(
        "\n== drumval vs SciPy solve_ivp(DOP853), {DURATION} s at rtol {RTOL}, output at {FS} Hz"
    );
    for (m, best, states, tr) in &runs {
        println!(
            "drumval {:>6}: states {:.4} s, simulate {:.4} s ({} steps, {} rejected, {} evaluations)",
            m.name(),
            states,
            best,
            tr.stats.steps,
            tr.stats.rejected,
            tr.stats.evaluations
        );
    }
    match res {
        Ok(v) => {
            let secs = v["seconds"].as_f64().unwrap();
            let bytes = std::fs::read(&out).unwrap();
            let sc: Vec<f64> = bytes
                .chunks_exact(8)
                .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
                .collect();
            println!("SciPy DOP853:   {secs:.3} s ({} evaluations)", v["nfev"]);
            for (m, best, states, tr) in &runs {
                let mut worst = 0.0f64;
                for j in 0..3 {
                    let ours = tr.column(j);
                    let peak = ours.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                    let d =
                        (0..ours.len()).fold(0.0f64, |m, i| m.max((ours[i] - sc[3 * i + j]).abs()));
                    worst = worst.max(d / peak);
                }
                println!(
                    "ratio (SciPy time / drumval {} time): states {:.0}x, simulate {:.0}x; agreement: max |diff| {worst:.2e} of peak",
                    m.name(),
                    secs / states,
                    secs / best
                );
            }
        }
        Err(e) => println!("SciPy comparison skipped: {e}"),
    }
    std::fs::remove_file(&out).ok();
}
