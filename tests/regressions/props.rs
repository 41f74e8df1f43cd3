//! Property tests beyond the signal stage: resampling a uniform series onto
//! itself is the identity; time-base repair is idempotent; reordering a
//! ring-buffer export restores the original order; the solver never returns
//! NaN inside the physical range; the metrics do not move with a common
//! time shift.

use std::path::Path;

use drumval::ingest::{load_bytes, IngestOptions, Role};
use drumval::model::excitation::Direction;
use drumval::model::params::Params;
use drumval::model::simulate::{simulate, uniform_times};
use drumval::ode::SolverOptions;
use proptest::prelude::*;

fn csv(rows: &[(u64, i64)]) -> String {
    let mut s = String::from("millis,AcX,AcY,AcZ\n");
    for (ms, v) in rows {
        s.push_str(&format!("{ms},{v},4096,{}\n", v / 2));
    }
    s
}

fn tone(k: u64) -> i64 {
    (3000.0 * (k as f64 * 0.37).sin()).round() as i64
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn uniform_series_is_left_as_it_is(n in 20u64..600, step_ms in 2u64..20, t0 in 0u64..100_000) {
        let rows: Vec<(u64, i64)> = (0..n).map(|k| (t0 + k * step_ms, tone(k))).collect();
        let rec = load_bytes(Path::new("u.csv"), csv(&rows).as_bytes(), &IngestOptions::default()).unwrap();
        prop_assert_eq!(rec.len(), n as usize);
        let ax = &rec.channel(Role::AccelX).unwrap().data;
        for (k, (ms, v)) in rows.iter().enumerate() {
            prop_assert!((rec.time[k] - *ms as f64 / 1000.0).abs() < 1e-9);
            prop_assert_eq!(ax[k], *v as f64);
        }
        prop_assert_eq!(rec.timebase.filled_rows, 0);
        prop_assert_eq!(rec.timebase.reordered_rows, 0);
    }

    #[test]
    fn time_base_repair_is_idempotent(n in 60u64..400, drop_every in 7u64..40, dup_at in 5u64..50) {
        // A log with dropped rows and one duplicated row.
        let mut rows = Vec::new();
        for k in 0..n {
            if k % drop_every == 3 {
                continue;
            }
            rows.push((1000 + 5 * k, tone(k)));
            if k == dup_at {
                rows.push((1000 + 5 * k, tone(k)));
            }
        }
        let once = load_bytes(Path::new("r.csv"), csv(&rows).as_bytes(), &IngestOptions::default()).unwrap();
        // Write the repaired log back and read it again: nothing left to repair.
        let ax = &once.channel(Role::AccelX).unwrap().data;
        let mut s = String::from("millis,AcX,AcY,AcZ\n");
        for (t, v) in once.time.iter().zip(ax) {
            s.push_str(&format!("{},{v},4096,0\n", (t * 1000.0).round()));
        }
        let twice = load_bytes(Path::new("r2.csv"), s.as_bytes(), &IngestOptions::default()).unwrap();
        prop_assert_eq!(twice.timebase.filled_rows, 0);
        prop_assert_eq!(twice.timebase.duplicate_rows, 0);
        prop_assert_eq!(twice.timebase.gaps.len(), 0);
        prop_assert_eq!(twice.len(), once.len());
        prop_assert_eq!(&twice.channel(Role::AccelX).unwrap().data, ax);
    }

    #[test]
    fn ring_buffer_order_is_restored(n in 30u64..500, wrap_frac in 0.05f64..0.95) {
        let rows: Vec<(u64, i64)> = (0..n).map(|k| (200 + 10 * k, tone(k))).collect();
        let w = ((n as f64 * wrap_frac) as usize).clamp(1, n as usize - 1);
        // PLX-DAQ after ROW,SET: the newest rows on top, then the older ones.
        let ring: Vec<(u64, i64)> = rows[w..].iter().chain(rows[..w].iter()).copied().collect();
        let rec = load_bytes(Path::new("ring.csv"), csv(&ring).as_bytes(), &IngestOptions::default()).unwrap();
        let ax = &rec.channel(Role::AccelX).unwrap().data;
        prop_assert_eq!(ax.len(), rows.len());
        for (k, (_, v)) in rows.iter().enumerate() {
            prop_assert_eq!(ax[k], *v as f64);
        }
        prop_assert_eq!(rec.timebase.resets, 0);
    }

    #[test]
    fn the_solver_never_returns_nan_in_the_physical_range(
        m in 10.0f64..60.0, i in 0.05f64..0.5, k in 1000.0f64..8000.0, c in 0.0f64..150.0,
        mu in 0.0f64..1.5, rpm in 200.0f64..1400.0, scale in 0.85f64..1.15, tb in -3.0f64..3.0, ccw in any::<bool>(),
    ) {
        let mut p = Params::paper();
        p.M = m; p.I = i; p.k = k; p.c = c; p.m_u = mu; p.N_rpm = rpm;
        p.d1 *= scale; p.d2 *= scale; p.d3 *= scale; p.d4 *= scale;
        p.T_amp = 0.1; p.T_bias = tb;
        prop_assume!(p.validate().is_ok());
        let times = uniform_times(3.0, 100.0).unwrap();
        let dir = if ccw { Direction::Ccw } else { Direction::Cw };
        let tr = simulate(&p, dir, &times, &SolverOptions { rtol: 1e-7, ..Default::default() }).unwrap();
        prop_assert!(tr.states.iter().all(|s| s.iter().all(|v| v.is_finite())));
        prop_assert!(tr.accel.iter().all(|a| a.iter().all(|v| v.is_finite())));
    }

    #[test]
    fn metrics_do_not_move_with_a_common_time_shift(shift in -1000.0f64..1000.0, ph in 0.0f64..6.0) {
        let fs = 200.0;
        let t: Vec<f64> = (0..4000).map(|i| i as f64 / fs).collect();
        let f1 = 17.55;
        let w = 2.0 * std::f64::consts::PI * f1;
        let meas: Vec<f64> = t.iter().map(|t| (w * t).sin() + 0.2 * (2.0 * std::f64::consts::PI * 2.2 * t).cos()).collect();
        let sim: Vec<f64> = t.iter().map(|t| 0.9 * (w * t + ph).sin()).collect();
        let m0 = drumval::analysis::compare::compare(&t, &meas, &sim, (3.0, 17.0), f1, 0.0);
        let ts: Vec<f64> = t.iter().map(|x| x + shift).collect();
        let m1 = drumval::analysis::compare::compare(&ts, &meas, &sim, (3.0 + shift, 17.0 + shift), f1, 0.0);
        for (a, b) in [(m0.rms_measured, m1.rms_measured), (m0.rms_error, m1.rms_error), (m0.nrmse, m1.nrmse),
                       (m0.correlation, m1.correlation), (m0.amp_1x_measured, m1.amp_1x_measured), (m0.amp_1x_simulated, m1.amp_1x_simulated)] {
            prop_assert!((a - b).abs() <= 1e-9 * a.abs().max(1e-12), "{} vs {}", a, b);
        }
        let l0 = drumval::analysis::compare::align(&t, &[(&meas, &sim)], (3.0, 17.0), f1, fs);
        let l1 = drumval::analysis::compare::align(&ts, &[(&meas, &sim)], (3.0 + shift, 17.0 + shift), f1, fs);
        prop_assert!((l0 - l1).abs() < 1e-12);
    }
}
