//! Reconstruction against synth's truth (docs/model.md §7): with noise off,
//! zero-phase filtering and 1 kHz, y and z come back to 1 % RMS in the
//! steady window and alpha's oscillation to 2 %; the forward and inverse
//! sensor models agree, the lever arm included.

use drumval::analysis::reconstruct::{measure_bias, reconstruct, ReconConfig};
use drumval::analysis::statistics::index_range;
use drumval::processing::ProcessingLog;
use drumval::synth::{generate, write, SynthConfig};

fn rms_about_mean(x: &[f64]) -> f64 {
    let m = x.iter().sum::<f64>() / x.len() as f64;
    (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / x.len() as f64).sqrt()
}

/// Truth on the recording's time base (nearest sample instant).
fn truth_at(run: &drumval::synth::Run, t: &[f64], v: &[f64]) -> Vec<f64> {
    t.iter()
        .map(|&ti| {
            let k = run.t.partition_point(|&x| x < ti).min(run.t.len() - 1);
            let k = if k > 0 && (run.t[k - 1] - ti).abs() < (run.t[k] - ti).abs() {
                k - 1
            } else {
                k
            };
            v[k]
        })
        .collect()
}

fn check(position: [f64; 2], name: &str) {
    let mut cfg = SynthConfig {
        seed: 21,
        fs: 1000.0,
        duration_s: 40.0,
        rest_s: 8.0,
        ..SynthConfig::new()
    }
    .noiseless();
    cfg.sensor.position_m = position;
    let run = generate(&cfg).unwrap();
    let dir = std::env::temp_dir().join(format!("drumval-recon-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let files = write(&run, &dir.join("r.csv")).unwrap();
    let rec = drumval::ingest::load(&files.log, &Default::default()).unwrap();
    let rc = ReconConfig {
        sensor_position_m: position,
        ..Default::default()
    };
    let steady = (
        run.truth.steady_window_s[0],
        run.truth.steady_window_s[1] - 5.0,
    );
    let mut log = ProcessingLog::new();
    let m = reconstruct(&rec, &rc, &mut log).unwrap();
    let (lo, hi) = index_range(&m.t, steady.0, steady.1);
    for (label, got, truth, tol) in [
        ("y", &m.y, &run.y, 0.01),
        ("z", &m.z, &run.z, 0.01),
        ("alpha oscillation", &m.alpha_osc, &run.alpha, 0.02),
    ] {
        let want = truth_at(&run, &m.t, truth);
        let (g, w) = (rms_about_mean(&got[lo..hi]), rms_about_mean(&want[lo..hi]));
        println!(
            "{name} {label}: RMS {g:.5e} vs truth {w:.5e} ({:+.3} %)",
            100.0 * (g / w - 1.0)
        );
        assert!((g / w - 1.0).abs() < tol, "{name} {label}: {g} vs {w}");
    }
    let b = measure_bias(&m, (1.0, 7.0), steady, &mut log).unwrap();
    println!(
        "{name} bias {:.4e} (CI {:?}) vs truth {:.4e}",
        b.value_rad, b.ci95_rad, run.truth.alpha_bias_rad
    );
    assert!((b.value_rad - run.truth.alpha_bias_rad).abs() < 0.1 * run.truth.alpha_bias_rad.abs());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn noiseless_1khz_recovers_the_truth_at_the_centre() {
    check([0.0, 0.0], "centre");
}

#[test]
fn noiseless_1khz_recovers_the_truth_off_centre() {
    check([0.08, 0.2], "offset");
}
