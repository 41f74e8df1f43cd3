//! `drumval analyze`: the main job (docs/model.md §7–§8). Ingest a log and its
//! sidecar, reconstruct y, z, α, match the excitation (flags, then the
//! sidecar, then estimates from the data, each recorded with its source),
//! simulate that run at the log's own sample times, compare in the steady
//! window, and write the report.

use std::path::{Path, PathBuf};

use serde::Serialize;
use serde_json::json;

use crate::analysis::compare::{
    compare, orbit_direction, steady_window, track_speed, vibration_onset, Metrics,
};
use crate::analysis::reconstruct::{
    alpha_series, hann_mean, index_range, measure_bias, reconstruct, Bias, ReconConfig,
};
use crate::analysis::sidecar::Sidecar;
use crate::error::{AnalysisError, Error, Result};
use crate::ingest::{IngestOptions, Recording};
use crate::model::excitation::tub_speed_rpm;
use crate::model::simulate::simulate;
use crate::model::{Direction, Params, SolverOptions, Trajectory};
use crate::processing::ProcessingLog;
use crate::signal::integrate::{trapezoid_gain, Method};

/// Values given on the command line, which win over the sidecar.
#[derive(Debug, Clone, Default)]
pub struct Overrides {
    pub direction: Option<Direction>,
    pub speed_rpm: Option<f64>,
    pub spin_start_s: Option<f64>,
    pub unbalance_kg: Option<f64>,
    pub torque_amp_nm: Option<f64>,
    pub torque_omega_rad_s: Option<f64>,
    pub torque_bias_nm: Option<f64>,
}

/// Everything `analyze` needs.
#[derive(Debug, Clone)]
pub struct AnalyzeOptions {
    pub ingest: IngestOptions,
    pub recon: ReconConfig,
    /// Model parameters from the preset, the config and `--set`.
    pub params: Params,
    pub overrides: Overrides,
    pub fit_torque: bool,
    /// Sensor position given on the command line or in the config.
    pub sensor_position_given: bool,
    pub rtol: f64,
}

impl Default for AnalyzeOptions {
    fn default() -> Self {
        Self {
            ingest: IngestOptions::default(),
            recon: ReconConfig::default(),
            params: Params::paper(),
            overrides: Overrides::default(),
            fit_torque: false,
            sensor_position_given: false,
            rtol: 1e-8,
        }
    }
}

impl AnalyzeOptions {
    /// Options from the config's `[sensor]`, `[filter]` and `[analysis]`
    /// tables and the resolved model parameters; flags then override fields.
    pub fn from_settings(
        settings: &crate::analysis::config::AnalysisSettings,
        params: Params,
    ) -> Self {
        let mut o = AnalyzeOptions {
            params,
            rtol: settings.rtol,
            fit_torque: settings.fit_torque,
            ..Default::default()
        };
        o.ingest.accel_range_g = settings.accel_range_g;
        o.ingest.gyro_range_dps = settings.gyro_range_dps;
        o.ingest.rate_hz = settings.sample_rate_hz;
        let r = &mut o.recon;
        r.chain.order = settings.filter_order;
        r.chain.cutoff_hz = settings.cutoff_hz;
        r.chain.zero_phase = settings.zero_phase;
        r.chain.method = settings.method;
        r.correct_gain = settings.correct_gain;
        r.alpha_method = settings.alpha_method;
        if let Some(m) = settings.axis_map {
            r.axes = m;
        }
        if let Some(p) = settings.sensor_position_m {
            r.sensor_position_m = p;
            o.sensor_position_given = true;
        }
        o
    }
}

/// A value and where it came from.
#[derive(Debug, Clone, Serialize)]
pub struct Sourced<T> {
    pub value: T,
    pub source: String,
}

fn pick<T: Copy>(
    flag: Option<T>,
    side: Option<T>,
    fallback: impl FnOnce() -> Option<(T, String)>,
) -> Option<Sourced<T>> {
    if let Some(v) = flag {
        return Some(Sourced {
            value: v,
            source: "flag".into(),
        });
    }
    if let Some(v) = side {
        return Some(Sourced {
            value: v,
            source: "sidecar".into(),
        });
    }
    fallback().map(|(value, source)| Sourced { value, source })
}

/// The result of an analysis.
pub struct Analysis {
    pub input: PathBuf,
    pub recording: Recording,
    pub sidecar: Sidecar,
    pub t: Vec<f64>,
    pub measured: [Vec<f64>; 3],
    pub simulated: [Vec<f64>; 3],
    pub trajectory: Trajectory,
    pub track: Vec<(f64, f64)>,
    pub steady: (f64, f64),
    pub rest: (f64, f64),
    pub f1_hz: f64,
    pub direction: Sourced<Direction>,
    pub orbit: (Direction, f64),
    pub speed_rpm: Sourced<f64>,
    pub spin_start_s: Sourced<f64>,
    pub bias: Option<Bias>,
    pub bias_simulated: f64,
    pub comparison: [Metrics; 3],
    pub params: Params,
    pub torque: [Sourced<f64>; 3],
    pub reliable: bool,
    pub metrics: serde_json::Value,
    pub log: ProcessingLog,
}

fn rms_about_mean(x: &[f64]) -> f64 {
    let m = x.iter().sum::<f64>() / x.len().max(1) as f64;
    (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / x.len().max(1) as f64).sqrt()
}

/// Run the analysis of one log (no files written).
pub fn analyze(path: &Path, opts: &AnalyzeOptions) -> Result<Analysis> {
    let sidecar = crate::analysis::sidecar::load_for(path)?;
    let mut ingest = opts.ingest.clone();
    if ingest.accel_range_g.is_none() {
        ingest.accel_range_g = sidecar.accel_range_g;
    }
    if ingest.gyro_range_dps.is_none() {
        ingest.gyro_range_dps = sidecar.gyro_range_dps;
    }
    let rec = crate::ingest::load(path, &ingest)?;
    let mut log = rec.log.clone();
    if let Some(p) = &sidecar.path {
        log.detect("analyze", format!("read the sidecar {}", p.display()));
        if !sidecar.unknown_keys.is_empty() {
            log.warn(
                "analyze",
                format!("sidecar keys not read: {}", sidecar.unknown_keys.join(", ")),
            );
        }
    }
    let fs = rec.require_rate()?;
    let mut recon = opts.recon.clone();
    if !opts.sensor_position_given {
        if let Some(p) = sidecar.sensor_position_m {
            recon.sensor_position_m = p;
        }
    }
    let mut m = reconstruct(&rec, &recon, &mut log)?;
    let t = m.t.clone();
    let (t_first, t_last) = (t[0], t[t.len() - 1]);
    // Excitation timing and speed.
    let onset = vibration_onset(&t, &m.ay, fs);
    let spin_start = pick(opts.overrides.spin_start_s, sidecar.spin_start_s, || {
        onset.map(|v| (v, "estimated: onset of vibration".to_string()))
    })
    .ok_or_else(|| {
        Error::Analysis(AnalysisError::NoSpin {
            file: path.to_path_buf(),
        })
    })?;
    log.estimate(
        "analyze",
        format!(
            "spin start {:.3} s ({})",
            spin_start.value, spin_start.source
        ),
    );
    let track = track_speed(&m.ay, fs);
    let margin = (3.0f64).max(5.0 / recon.chain.cutoff_hz.max(1e-6));
    let track_after: Vec<(f64, f64)> = track
        .iter()
        .copied()
        .filter(|(tt, _)| *tt > spin_start.value)
        .collect();
    let (steady, f_track) =
        steady_window(&track_after, t_first, t_last, margin).ok_or_else(|| {
            Error::Analysis(AnalysisError::NoSteadyWindow {
                file: path.to_path_buf(),
                frames: track_after.len(),
            })
        })?;
    log.estimate(
        "analyze",
        format!(
            "tub speed tracked at {:.2} rpm ({:.3} Hz); steady window {:.2}-{:.2} s (speed within 2 % of final, {margin:.1} s clear of the ends)",
            f_track * 60.0,
            f_track,
            steady.0,
            steady.1
        ),
    );
    let speed = pick(opts.overrides.speed_rpm, sidecar.rpm, || {
        Some((f_track * 60.0, "estimated: spectral tracking".into()))
    })
    .unwrap_or_else(|| unreachable!());
    let f1 = speed.value / 60.0;
    let (lo, hi) = index_range(&t, steady.0, steady.1);
    let (osign, ostrength) = orbit_direction(&m.y, &m.z, lo, hi);
    let orbit_dir = if osign >= 0.0 {
        Direction::Ccw
    } else {
        Direction::Cw
    };
    log.estimate(
        "analyze",
        format!(
            "orbit direction {} (strength {ostrength:+.3})",
            orbit_dir.name()
        ),
    );
    let direction = pick(opts.overrides.direction, sidecar.direction, || {
        Some((orbit_dir, "estimated: orbit sense".into()))
    })
    .unwrap_or_else(|| unreachable!());
    if direction.value != orbit_dir {
        log.warn(
            "analyze",
            format!(
                "the {} direction ({}) disagrees with the orbit's sense ({})",
                direction.source,
                direction.value.name(),
                orbit_dir.name()
            ),
        );
    }
    // Rest window and bias.
    let rest = (t_first + 0.2, spin_start.value - 0.2);
    if rest.1 - rest.0 < 2.0 {
        log.warn("analyze", format!("only {:.1} s of rest before the spin; the alpha bias needs a rest reference (≥ 10 s for 1e-4 rad)", (rest.1 - rest.0).max(0.0)));
    }
    let bias = measure_bias(&m, rest, steady, &mut log);
    let alpha_meas = alpha_series(&m, &recon, bias, Some(steady), &mut log)?;
    m.alpha = alpha_meas;
    // Gain at 1×.
    let g1 = trapezoid_gain(f1, fs);
    let gain_note = match (recon.chain.method, recon.correct_gain) {
        (Method::Trapezoid, true) => format!(
            "the trapezoid rule scales the {f1:.2} Hz rotation by {g1:.4} per integration ({:.4} for displacement) at {fs:.1} Hz; corrected per frequency bin",
            g1 * g1
        ),
        (Method::Trapezoid, false) => format!(
            "the trapezoid rule scales the {f1:.2} Hz rotation by {g1:.4} per integration, so displacement reads {:.1} % low at {fs:.1} Hz (not corrected)",
            100.0 * (1.0 - g1 * g1)
        ),
        (Method::Spectral, _) => "spectral integration: no trapezoid gain loss".to_string(),
    };
    log.estimate("analyze", gain_note.clone());
    // The run's parameters.
    let mut params = opts.params;
    params.N_rpm = speed.value;
    params.t0 = spin_start.value;
    if let Some(mu) = opts.overrides.unbalance_kg.or(sidecar.unbalance_mass_kg) {
        params.m_u = mu;
    }
    let cfg_src = "config";
    let ta = pick(opts.overrides.torque_amp_nm, sidecar.torque_amp_nm, || {
        Some((params.T_amp, cfg_src.into()))
    })
    .unwrap_or_else(|| unreachable!());
    let tw = pick(
        opts.overrides.torque_omega_rad_s,
        sidecar.torque_omega_rad_s,
        || Some((params.T_omega, cfg_src.into())),
    )
    .unwrap_or_else(|| unreachable!());
    let tb = pick(
        opts.overrides.torque_bias_nm,
        sidecar.torque_bias_nm,
        || Some((params.T_bias, cfg_src.into())),
    )
    .unwrap_or_else(|| unreachable!());
    let mut torque = [ta, tw, tb];
    params.T_amp = torque[0].value;
    params.T_omega = torque[1].value;
    params.T_bias = torque[2].value;
    if opts.fit_torque {
        fit_torque(
            &mut params,
            &mut torque,
            &m,
            bias,
            direction.value,
            steady,
            f1,
            &mut log,
        );
    }
    params.validate()?;
    log.detect(
        "analyze",
        format!(
            "excitation: {} rpm from {:.3} s, {}, m_u {} kg; torque A {} N m ({}), Omega {} rad/s ({}), B {} N m ({})",
            params.N_rpm,
            params.t0,
            direction.value.name(),
            params.m_u,
            torque[0].value,
            torque[0].source,
            torque[1].value,
            torque[1].source,
            torque[2].value,
            torque[2].source
        ),
    );
    // Simulate at the log's own times.
    let sopts = SolverOptions {
        rtol: opts.rtol,
        atol: opts.rtol * 1e-3,
        ..Default::default()
    };
    let tr = simulate(&params, direction.value, &t, &sopts)?;
    log.estimate(
        "analyze",
        format!("simulated the run at the log's {} sample times (Dormand-Prince 5(4), rtol {:e}, {} steps)", t.len(), opts.rtol, tr.stats.steps),
    );
    // The unbalance's initial angle (and the logger's latency) are unknown:
    // align by the cross-correlation of y and z within one revolution, then
    // evaluate the model exactly at the shifted times (dense output).
    let (y0, z0) = (tr.y(), tr.z());
    let lag = crate::analysis::compare::align(&t, &[(&m.y, &y0), (&m.z, &z0)], steady, f1, fs);
    let t_shift: Vec<f64> = t.iter().map(|v| v + lag).collect();
    let tr = simulate(&params, direction.value, &t_shift, &sopts)?;
    log.estimate("analyze", format!("aligned the simulation by {lag:+.5} s (cross-correlation of y and z within one revolution)"));
    let sim = [tr.y(), tr.z(), tr.alpha()];
    let swing = sim[2].iter().fold(0.0f64, |a, v| a.max(v.abs()));
    if swing > 0.1 {
        log.warn(
            "analyze",
            format!(
                "the simulated alpha swings to {swing:.3} rad, beyond the small-angle range (0.1 rad): the torque amplitude A = {} N m ({}) is implausible for this drum (the paper's Eq. 47 value of 300 N m does this); the model comparison is not meaningful",
                params.T_amp, torque[0].source
            ),
        );
    }
    let (rl, rh) = index_range(&t, rest.0, rest.1);
    let sim_rest = if rh > rl {
        sim[2][rl..rh].iter().sum::<f64>() / (rh - rl) as f64
    } else {
        0.0
    };
    let bias_sim = hann_mean(&sim[2], lo, hi) - sim_rest;
    let meas = [m.y.clone(), m.z.clone(), m.alpha.clone()];
    let comparison = [0, 1, 2].map(|j| compare(&t, &meas[j], &sim[j], steady, f1, lag));
    let clipped: Vec<String> = rec
        .channels
        .iter()
        .filter(|c| (c.role.is_accel() || c.role.is_gyro()) && c.clipped > 0)
        .map(|c| format!("{} ({} samples)", c.name, c.clipped))
        .collect();
    let reliable = clipped.is_empty();
    if !reliable {
        log.warn("analyze", format!("RESULTS UNRELIABLE: the sensor clipped on {}; displacement and bias from clipped channels are wrong", clipped.join(", ")));
    }
    let metrics = metrics_json(
        path,
        &rec,
        &t,
        fs,
        &direction,
        orbit_dir,
        ostrength,
        &speed,
        &spin_start,
        steady,
        rest,
        &meas,
        &sim,
        lo,
        hi,
        bias,
        bias_sim,
        &comparison,
        &torque,
        &params,
        reliable,
        g1,
        &recon,
        &log,
    );
    Ok(Analysis {
        input: path.to_path_buf(),
        recording: rec,
        sidecar,
        t,
        measured: meas,
        simulated: sim,
        trajectory: tr,
        track,
        steady,
        rest,
        f1_hz: f1,
        direction,
        orbit: (orbit_dir, ostrength),
        speed_rpm: speed,
        spin_start_s: spin_start,
        bias,
        bias_simulated: bias_sim,
        comparison,
        params,
        torque,
        reliable,
        metrics,
        log,
    })
}

/// The torque fitted to the log: B from the measured bias through the linearised static
/// compliance `α = s·B·(K⁻¹)_αα`; A and Ω from the largest peak of the α
/// spectrum between 0.3 Hz and 0.8×, through the linear response `|H_αα(Ω)|`.
#[allow(clippy::too_many_arguments)]
fn fit_torque(
    params: &mut Params,
    torque: &mut [Sourced<f64>; 3],
    m: &crate::analysis::reconstruct::Measured,
    bias: Option<Bias>,
    dir: Direction,
    steady: (f64, f64),
    f1: f64,
    log: &mut ProcessingLog,
) {
    use nalgebra::{Complex, Matrix3};
    let drum = crate::model::Drum::new(*params, dir.sign());
    let mo = crate::model::modes::modes(&drum);
    let k = Matrix3::from_fn(|i, j| mo.stiffness[i][j]);
    let c = Matrix3::from_fn(|i, j| mo.damping[i][j]);
    if let (Some(b), Some(kinv)) = (bias, k.try_inverse()) {
        let bnew = b.value_rad / (dir.sign() * kinv[(2, 2)]);
        torque[2] = Sourced {
            value: bnew,
            source: "fitted: measured bias through the static compliance".into(),
        };
        params.T_bias = bnew;
    }
    let (lo, hi) = index_range(&m.t, steady.0, steady.1);
    let seg = &m.alpha_osc[lo..hi];
    let (f, a) = crate::signal::amplitude_spectrum(seg, m.fs);
    let df = f.get(1).copied().unwrap_or(1.0);
    if let Some(fp) = crate::signal::spectrum::peak_in_band(&a, df, 0.3, 0.8 * f1) {
        let w = 2.0 * std::f64::consts::PI * fp;
        let (amp, _) = crate::analysis::compare::component(&m.t[lo..hi], seg, fp);
        let mass = Matrix3::from_diagonal(&nalgebra::Vector3::new(params.M, params.M, params.I));
        let dyn_ = k.map(|v| Complex::new(v, 0.0)) - mass.map(|v| Complex::new(v * w * w, 0.0))
            + c.map(|v| Complex::new(0.0, v * w));
        if let Some(h) = dyn_.try_inverse() {
            let a_fit = amp / h[(2, 2)].norm();
            torque[0] = Sourced {
                value: a_fit,
                source: "fitted: alpha spectrum below 1x".into(),
            };
            torque[1] = Sourced {
                value: w,
                source: "fitted: alpha spectrum below 1x".into(),
            };
            params.T_amp = a_fit;
            params.T_omega = w;
        }
    }
    log.estimate(
        "analyze",
        format!(
            "fitted the excitation torque from this log: A {:.4} N m, Omega {:.3} rad/s, B {:.4} N m; the alpha bias comparison is therefore NOT an independent test of the model",
            params.T_amp, params.T_omega, params.T_bias
        ),
    );
    log.warn(
        "analyze",
        "the torque was fitted to this log: the alpha bias comparison is not an independent test",
    );
}

#[allow(clippy::too_many_arguments)]
fn metrics_json(
    path: &Path,
    rec: &Recording,
    t: &[f64],
    fs: f64,
    direction: &Sourced<Direction>,
    orbit: Direction,
    ostrength: f64,
    speed: &Sourced<f64>,
    spin: &Sourced<f64>,
    steady: (f64, f64),
    rest: (f64, f64),
    meas: &[Vec<f64>; 3],
    sim: &[Vec<f64>; 3],
    lo: usize,
    hi: usize,
    bias: Option<Bias>,
    bias_sim: f64,
    cmp: &[Metrics; 3],
    torque: &[Sourced<f64>; 3],
    params: &Params,
    reliable: bool,
    g1: f64,
    recon: &ReconConfig,
    log: &ProcessingLog,
) -> serde_json::Value {
    let r = |v: &[f64]| rms_about_mean(&v[lo..hi]);
    let cm = |m: &Metrics| {
        json!({"rms_error": m.rms_error, "nrmse": m.nrmse, "correlation": m.correlation, "rms_ratio": m.rms_ratio, "lag_s": m.lag_s,
               "rms_measured": m.rms_measured, "rms_simulated": m.rms_simulated,
               "amp_1x_measured": m.amp_1x_measured, "amp_1x_simulated": m.amp_1x_simulated,
               "phase_1x_measured_rad": m.phase_1x_measured_rad, "phase_1x_simulated_rad": m.phase_1x_simulated_rad})
    };
    json!({
        "input": path.display().to_string(),
        "samples": t.len(),
        "sample_rate_hz": fs,
        "reliable": reliable,
        "tub": {
            "direction": direction.value.name(),
            "direction_source": direction.source,
            "orbit_direction": orbit.name(),
            "orbit_strength": ostrength,
            "speed_rpm": speed.value,
            "speed_source": speed.source,
            "spin_start_s": spin.value,
            "spin_start_source": spin.source,
            "steady_window_s": [steady.0, steady.1],
            "rest_window_s": [rest.0, rest.1],
            "model_speed_at_window_start_rpm": tub_speed_rpm(params, direction.value.sign(), steady.0).abs(),
        },
        "measured": {
            "y_rms_m": r(&meas[0]),
            "z_rms_m": r(&meas[1]),
            "alpha_rms_rad": r(&meas[2]),
            "alpha_bias_rad": bias.map(|b| b.value_rad),
            "alpha_bias_ci95_rad": bias.map(|b| b.ci95_rad),
        },
        "simulated": {
            "y_rms_m": r(&sim[0]),
            "z_rms_m": r(&sim[1]),
            "alpha_rms_rad": r(&sim[2]),
            "alpha_bias_rad": bias_sim,
        },
        "comparison": {"y": cm(&cmp[0]), "z": cm(&cmp[1]), "alpha": cm(&cmp[2])},
        "gain": {
            "f1_hz": speed.value / 60.0,
            "trapezoid_per_integration": g1,
            "trapezoid_displacement": g1 * g1,
            "corrected": recon.correct_gain && recon.chain.method == Method::Trapezoid,
            "method": match recon.chain.method { Method::Trapezoid => "trapezoid", Method::Spectral => "spectral" },
            "highpass": {"order": recon.chain.order, "cutoff_hz": recon.chain.cutoff_hz, "zero_phase": recon.chain.zero_phase},
        },
        "excitation": {
            "torque_amp_nm": {"value": torque[0].value, "source": torque[0].source},
            "torque_omega_rad_s": {"value": torque[1].value, "source": torque[1].source},
            "torque_bias_nm": {"value": torque[2].value, "source": torque[2].source},
            "unbalance_mass_kg": params.m_u,
        },
        "time_base": {"source": rec.timebase.source, "gaps": rec.timebase.gaps.len(), "filled_rows": rec.timebase.filled_rows, "reordered_rows": rec.timebase.reordered_rows},
        "processing": log.steps(),
        "warnings": log.warnings(),
    })
}
