//! `drumval analyze`: the main job (docs/model.md §7–§8), in named steps.
//!
//! 1. [`load`]: the log and its sidecar;
//! 2. reconstruct y, z, α ([`super::reconstruct`]);
//! 3. [`timing`]: the spin start, the tracked tub speed and the steady
//!    window;
//! 4. [`tub_direction`]: the orbit's sense against the given direction;
//! 5. the alpha bias and the fused alpha series;
//! 6. [`run_params`]: the model parameters of this run (speed, spin start,
//!    unbalance, torque), each value with its source;
//! 7. [`simulate_aligned`]: the run simulated at the log's own times,
//!    aligned by the cross-correlation of y and z;
//! 8. the comparison in the steady window, and [`Metrics`].

use std::path::{Path, PathBuf};

use super::compare::{
    align, compare, orbit_direction, steady_window, track_speed, vibration_onset, Comparison,
};
use super::metrics::{
    ExcitationSummary, Gain, Highpass, MeasuredSummary, Metrics, PerSignal, SimulatedSummary,
    TimeBaseSummary, Tub,
};
use super::reconstruct::{alpha_series, measure_bias, reconstruct, Bias, Measured, ReconConfig};
use super::sidecar::Sidecar;
use super::source::{pick, Source, Sourced};
use super::statistics::{hann_mean, index_range, rms_about_mean};
use crate::error::{AnalysisError, Result};
use crate::ingest::{IngestOptions, Recording};
use crate::model::excitation::tub_speed_rpm;
use crate::model::simulate::simulate;
use crate::model::{Direction, Params, SolverOptions, Trajectory};
use crate::processing::ProcessingLog;
use crate::signal::integrate::{trapezoid_gain, Method};

/// Values given on the command line, which win over the sidecar.
#[derive(Debug, Clone, Default)]
pub struct Overrides {
    /// The tub direction.
    pub direction: Option<Direction>,
    /// The plateau speed, rpm.
    pub speed_rpm: Option<f64>,
    /// The spin start, s on the log's clock.
    pub spin_start_s: Option<f64>,
    /// The unbalance mass, kg.
    pub unbalance_kg: Option<f64>,
    /// Eq. 47 amplitude A, N·m.
    pub torque_amp_nm: Option<f64>,
    /// Eq. 47 frequency Ω, rad/s.
    pub torque_omega_rad_s: Option<f64>,
    /// Eq. 47 bias B for ccw, N·m.
    pub torque_bias_nm: Option<f64>,
}

/// Everything `analyze` needs.
#[derive(Debug, Clone)]
pub struct AnalyzeOptions {
    /// How to read the log.
    pub ingest: IngestOptions,
    /// How to reconstruct y, z and α.
    pub recon: ReconConfig,
    /// Model parameters from the preset, the config and the overrides.
    pub params: Params,
    /// Values given for this run.
    pub overrides: Overrides,
    /// Fit the Eq. 47 torque to the log.
    pub fit_torque: bool,
    /// The sensor position was given (flag or config), so the sidecar's
    /// does not apply.
    pub sensor_position_given: bool,
    /// The simulation's relative tolerance.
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
    pub fn from_settings(settings: &super::config::AnalysisSettings, params: Params) -> Self {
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

/// The result of an analysis.
pub struct Analysis {
    /// The log.
    pub input: PathBuf,
    /// The log as read.
    pub recording: Recording,
    /// Its sidecar.
    pub sidecar: Sidecar,
    /// The sample times, s.
    pub t: Vec<f64>,
    /// Measured y, z, α.
    pub measured: [Vec<f64>; 3],
    /// Simulated y, z, α at the same times, aligned.
    pub simulated: [Vec<f64>; 3],
    /// The aligned simulation.
    pub trajectory: Trajectory,
    /// The tracked tub speed, `(t, Hz)`.
    pub track: Vec<(f64, f64)>,
    /// The steady window, s.
    pub steady: (f64, f64),
    /// The rest window, s.
    pub rest: (f64, f64),
    /// The rotation frequency, Hz.
    pub f1_hz: f64,
    /// The tub direction the model ran with.
    pub direction: Sourced<Direction>,
    /// The orbit's sense and strength.
    pub orbit: (Direction, f64),
    /// The plateau speed, rpm.
    pub speed_rpm: Sourced<f64>,
    /// The spin start, s.
    pub spin_start_s: Sourced<f64>,
    /// The measured alpha bias.
    pub bias: Option<Bias>,
    /// The simulated alpha bias, rad.
    pub bias_simulated: f64,
    /// y, z, α compared in the steady window.
    pub comparison: [Comparison; 3],
    /// The model parameters of this run.
    pub params: Params,
    /// The Eq. 47 torque `[A, Ω, B]` with sources.
    pub torque: [Sourced<f64>; 3],
    /// False when the sensor clipped.
    pub reliable: bool,
    /// The trapezoid's gain at 1× and the chain's settings.
    pub gain: Gain,
    /// Every step taken.
    pub log: ProcessingLog,
}

/// The log, its sidecar and the reconstruction settings they give.
struct Loaded {
    sidecar: Sidecar,
    recording: Recording,
    recon: ReconConfig,
    fs: f64,
    log: ProcessingLog,
}

/// Read the sidecar, then the log with the sidecar's ranges where no
/// others were given.
fn load(path: &Path, opts: &AnalyzeOptions) -> Result<Loaded> {
    let sidecar = super::sidecar::load_for(path)?;
    let mut ingest = opts.ingest.clone();
    ingest.accel_range_g = ingest.accel_range_g.or(sidecar.accel_range_g);
    ingest.gyro_range_dps = ingest.gyro_range_dps.or(sidecar.gyro_range_dps);
    let recording = crate::ingest::load(path, &ingest)?;
    let mut log = recording.log.clone();
    if let Some(p) = &sidecar.path {
        log.detect("analyze", format!("read the sidecar {}", p.display()));
        if !sidecar.unknown_keys.is_empty() {
            log.warn(
                "analyze",
                format!("sidecar keys not read: {}", sidecar.unknown_keys.join(", ")),
            );
        }
    }
    let fs = recording.require_rate()?;
    let mut recon = opts.recon.clone();
    if !opts.sensor_position_given {
        if let Some(p) = sidecar.sensor_position_m {
            recon.sensor_position_m = p;
        }
    }
    Ok(Loaded {
        sidecar,
        recording,
        recon,
        fs,
        log,
    })
}

/// When the tub spun, how fast, and where it held its speed.
struct Timing {
    spin_start: Sourced<f64>,
    track: Vec<(f64, f64)>,
    steady: (f64, f64),
    speed: Sourced<f64>,
    rest: (f64, f64),
}

/// The spin start (given, else the onset of vibration), the tracked speed
/// and the steady window after it, and the plateau speed.
fn timing(
    path: &Path,
    m: &Measured,
    run: &Loaded,
    opts: &AnalyzeOptions,
    log: &mut ProcessingLog,
) -> Result<Timing> {
    let (t, fs) = (&m.t, run.fs);
    let (t_first, t_last) = (t[0], t[t.len() - 1]);
    let onset = vibration_onset(t, &m.ay, fs);
    let spin_start = pick(
        opts.overrides.spin_start_s,
        run.sidecar.spin_start_s,
        || onset.map(|v| Sourced::new(v, Source::Estimated("onset of vibration"))),
    )
    .ok_or_else(|| AnalysisError::NoSpin {
        file: path.to_path_buf(),
    })?;
    log.estimate(
        "analyze",
        format!(
            "spin start {:.3} s ({})",
            spin_start.value, spin_start.source
        ),
    );
    let track = track_speed(&m.ay, fs);
    let margin = (3.0f64).max(5.0 / run.recon.chain.cutoff_hz.max(1e-6));
    let after: Vec<(f64, f64)> = track
        .iter()
        .copied()
        .filter(|(tt, _)| *tt > spin_start.value)
        .collect();
    let (steady, f_track) = steady_window(&after, t_first, t_last, margin).ok_or_else(|| {
        AnalysisError::NoSteadyWindow {
            file: path.to_path_buf(),
            frames: after.len(),
        }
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
    let tracked = Sourced::new(f_track * 60.0, Source::Estimated("spectral tracking"));
    let speed =
        pick(opts.overrides.speed_rpm, run.sidecar.rpm, || Some(tracked)).unwrap_or(tracked);
    let rest = (t_first + 0.2, spin_start.value - 0.2);
    if rest.1 - rest.0 < 2.0 {
        log.warn("analyze", format!("only {:.1} s of rest before the spin; the alpha bias needs a rest reference (≥ 10 s for 1e-4 rad)", (rest.1 - rest.0).max(0.0)));
    }
    Ok(Timing {
        spin_start,
        track,
        steady,
        speed,
        rest,
    })
}

/// The orbit's sense in the steady window, and the direction the model
/// runs with (given, else the orbit's), with a warning when they differ.
fn tub_direction(
    m: &Measured,
    run: &Loaded,
    timing: &Timing,
    opts: &AnalyzeOptions,
    log: &mut ProcessingLog,
) -> ((Direction, f64), Sourced<Direction>) {
    let (lo, hi) = index_range(&m.t, timing.steady.0, timing.steady.1);
    let (sign, strength) = orbit_direction(&m.y, &m.z, lo, hi);
    let orbit = if sign >= 0.0 {
        Direction::Ccw
    } else {
        Direction::Cw
    };
    log.estimate(
        "analyze",
        format!("orbit direction {orbit} (strength {strength:+.3})"),
    );
    let estimated = Sourced::new(orbit, Source::Estimated("orbit sense"));
    let direction = pick(opts.overrides.direction, run.sidecar.direction, || {
        Some(estimated)
    })
    .unwrap_or(estimated);
    if direction.value != orbit {
        log.warn(
            "analyze",
            format!(
                "the {} direction ({}) disagrees with the orbit's sense ({orbit})",
                direction.source, direction.value
            ),
        );
    }
    ((orbit, strength), direction)
}

/// The trapezoid's gain at 1× and what the chain did about it.
fn gain(recon: &ReconConfig, f1: f64, fs: f64, log: &mut ProcessingLog) -> Gain {
    let g1 = trapezoid_gain(f1, fs);
    let note = match (recon.chain.method, recon.correct_gain) {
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
    log.estimate("analyze", note);
    Gain {
        f1_hz: f1,
        trapezoid_per_integration: g1,
        trapezoid_displacement: g1 * g1,
        corrected: recon.correct_gain && recon.chain.method == Method::Trapezoid,
        method: recon.chain.method,
        highpass: Highpass {
            order: recon.chain.order,
            cutoff_hz: recon.chain.cutoff_hz,
            zero_phase: recon.chain.zero_phase,
        },
    }
}

/// The model parameters of this run: the speed and spin start found, the
/// unbalance and the torque given (or fitted), each with its source.
#[allow(clippy::too_many_arguments)]
fn run_params(
    opts: &AnalyzeOptions,
    sidecar: &Sidecar,
    timing: &Timing,
    m: &Measured,
    bias: Option<Bias>,
    direction: Direction,
    f1: f64,
    log: &mut ProcessingLog,
) -> Result<(Params, [Sourced<f64>; 3])> {
    let mut params = opts.params;
    params.N_rpm = timing.speed.value;
    params.t0 = timing.spin_start.value;
    if let Some(mu) = opts.overrides.unbalance_kg.or(sidecar.unbalance_mass_kg) {
        params.m_u = mu;
    }
    let o = &opts.overrides;
    let config = |v: f64| move || Some(Sourced::new(v, Source::Config));
    let mut torque = [
        pick(o.torque_amp_nm, sidecar.torque_amp_nm, config(params.T_amp)),
        pick(
            o.torque_omega_rad_s,
            sidecar.torque_omega_rad_s,
            config(params.T_omega),
        ),
        pick(
            o.torque_bias_nm,
            sidecar.torque_bias_nm,
            config(params.T_bias),
        ),
    ]
    .map(|v| v.unwrap_or(Sourced::new(0.0, Source::Config)));
    if opts.fit_torque {
        fit_torque(
            &mut torque,
            &params,
            m,
            bias,
            direction,
            timing.steady,
            f1,
            log,
        );
    }
    [params.T_amp, params.T_omega, params.T_bias] = torque.map(|v| v.value);
    params.validate()?;
    log.detect(
        "analyze",
        format!(
            "excitation: {} rpm from {:.3} s, {direction}, m_u {} kg; torque A {} N m ({}), Omega {} rad/s ({}), B {} N m ({})",
            params.N_rpm,
            params.t0,
            params.m_u,
            torque[0].value,
            torque[0].source,
            torque[1].value,
            torque[1].source,
            torque[2].value,
            torque[2].source
        ),
    );
    Ok((params, torque))
}

/// The torque fitted to the log ([`super::torque`]), into `torque`.
#[allow(clippy::too_many_arguments)]
fn fit_torque(
    torque: &mut [Sourced<f64>; 3],
    params: &Params,
    m: &Measured,
    bias: Option<Bias>,
    dir: Direction,
    steady: (f64, f64),
    f1: f64,
    log: &mut ProcessingLog,
) {
    use super::torque::{bias_torque_for, fit_swing};
    let by_bias = Source::Fitted("measured bias through the static compliance");
    if let Some(b) = bias.and_then(|b| bias_torque_for(params, dir, b.value_rad)) {
        torque[2] = Sourced::new(b, by_bias);
    }
    if let Some((a, w)) = fit_swing(params, dir, m, steady, f1) {
        let by_spectrum = Source::Fitted("alpha spectrum below 1x");
        torque[0] = Sourced::new(a, by_spectrum);
        torque[1] = Sourced::new(w, by_spectrum);
    }
    log.estimate(
        "analyze",
        format!(
            "fitted the excitation torque from this log: A {:.4} N m, Omega {:.3} rad/s, B {:.4} N m; the alpha bias comparison is therefore NOT an independent test of the model",
            torque[0].value, torque[1].value, torque[2].value
        ),
    );
    log.warn(
        "analyze",
        "the torque was fitted to this log: the alpha bias comparison is not an independent test",
    );
}

/// The simulated run, aligned to the measurement.
struct Simulated {
    trajectory: Trajectory,
    series: [Vec<f64>; 3],
    lag: f64,
}

/// Simulate the run at the log's own times, find the lag of the largest
/// joint cross-correlation of y and z within one revolution (the
/// unbalance's initial angle and the logger's latency are unknown), and
/// simulate again at the shifted times (dense output: exact, not
/// interpolated).
fn simulate_aligned(
    m: &Measured,
    params: &Params,
    direction: Direction,
    steady: (f64, f64),
    f1: f64,
    rtol: f64,
    log: &mut ProcessingLog,
) -> Result<Simulated> {
    let t = &m.t;
    let sopts = SolverOptions {
        rtol,
        atol: rtol * 1e-3,
        ..Default::default()
    };
    let first = simulate(params, direction, t, &sopts)?;
    log.estimate(
        "analyze",
        format!("simulated the run at the log's {} sample times (Dormand-Prince 5(4), rtol {rtol:e}, {} steps)", t.len(), first.stats.steps),
    );
    let (y0, z0) = (first.y(), first.z());
    let lag = align(t, &[(&m.y, &y0), (&m.z, &z0)], steady, f1, m.fs);
    let shifted: Vec<f64> = t.iter().map(|v| v + lag).collect();
    let trajectory = simulate(params, direction, &shifted, &sopts)?;
    log.estimate("analyze", format!("aligned the simulation by {lag:+.5} s (cross-correlation of y and z within one revolution)"));
    let series = [trajectory.y(), trajectory.z(), trajectory.alpha()];
    let swing = series[2].iter().fold(0.0f64, |a, v| a.max(v.abs()));
    if swing > 0.1 {
        log.warn(
            "analyze",
            format!(
                "the simulated alpha swings to {swing:.3} rad, beyond the small-angle range (0.1 rad): the torque amplitude A = {} N m is implausible for this drum (the paper's Eq. 47 value of 300 N m does this); the model comparison is not meaningful",
                params.T_amp
            ),
        );
    }
    Ok(Simulated {
        trajectory,
        series,
        lag,
    })
}

/// The simulated alpha bias: its Hann-weighted mean in the steady window
/// minus its mean at rest, as the measurement's (docs/model.md §7.5).
pub fn simulated_bias(t: &[f64], alpha: &[f64], rest: (f64, f64), steady: (f64, f64)) -> f64 {
    let (rl, rh) = index_range(t, rest.0, rest.1);
    let at_rest = if rh > rl {
        alpha[rl..rh].iter().sum::<f64>() / (rh - rl) as f64
    } else {
        0.0
    };
    let (lo, hi) = index_range(t, steady.0, steady.1);
    hann_mean(alpha, lo, hi) - at_rest
}

/// Whether the sensor clipped on a channel the reconstruction uses.
fn reliability(rec: &Recording, log: &mut ProcessingLog) -> bool {
    let clipped: Vec<String> = rec
        .channels
        .iter()
        .filter(|c| (c.role.is_accel() || c.role.is_gyro()) && c.clipped > 0)
        .map(|c| format!("{} ({} samples)", c.name, c.clipped))
        .collect();
    if !clipped.is_empty() {
        log.warn("analyze", format!("RESULTS UNRELIABLE: the sensor clipped on {}; displacement and bias from clipped channels are wrong", clipped.join(", ")));
    }
    clipped.is_empty()
}

/// Run the analysis of one log (no files written).
pub fn analyze(path: &Path, opts: &AnalyzeOptions) -> Result<Analysis> {
    let run = load(path, opts)?;
    let mut log = run.log.clone();
    let mut m = reconstruct(&run.recording, &run.recon, &mut log)?;
    let timing = timing(path, &m, &run, opts, &mut log)?;
    let (orbit, direction) = tub_direction(&m, &run, &timing, opts, &mut log);
    let bias = measure_bias(&m, timing.rest, timing.steady, &mut log);
    m.alpha = alpha_series(&m, &run.recon, bias, Some(timing.steady), &mut log)?;
    let f1 = timing.speed.value / 60.0;
    let gain = gain(&run.recon, f1, run.fs, &mut log);
    let (params, torque) = run_params(
        opts,
        &run.sidecar,
        &timing,
        &m,
        bias,
        direction.value,
        f1,
        &mut log,
    )?;
    let sim = simulate_aligned(
        &m,
        &params,
        direction.value,
        timing.steady,
        f1,
        opts.rtol,
        &mut log,
    )?;
    let t = m.t.clone();
    let bias_simulated = simulated_bias(&t, &sim.series[2], timing.rest, timing.steady);
    let measured = [m.y, m.z, m.alpha];
    let comparison =
        [0, 1, 2].map(|j| compare(&t, &measured[j], &sim.series[j], timing.steady, f1, sim.lag));
    let reliable = reliability(&run.recording, &mut log);
    Ok(Analysis {
        input: path.to_path_buf(),
        recording: run.recording,
        sidecar: run.sidecar,
        t,
        measured,
        simulated: sim.series,
        trajectory: sim.trajectory,
        track: timing.track,
        steady: timing.steady,
        rest: timing.rest,
        f1_hz: f1,
        direction,
        orbit,
        speed_rpm: timing.speed,
        spin_start_s: timing.spin_start,
        bias,
        bias_simulated,
        comparison,
        params,
        torque,
        reliable,
        gain,
        log,
    })
}

impl Analysis {
    /// `metrics.json`: the numbers of this analysis.
    pub fn metrics(&self) -> Metrics {
        metrics(self)
    }
}

fn metrics(a: &Analysis) -> Metrics {
    let (lo, hi) = index_range(&a.t, a.steady.0, a.steady.1);
    let r = |v: &[f64]| rms_about_mean(&v[lo..hi]);
    let rec = &a.recording;
    let tub = Tub {
        direction: a.direction.value,
        direction_source: a.direction.source,
        orbit_direction: a.orbit.0,
        orbit_strength: a.orbit.1,
        speed_rpm: a.speed_rpm.value,
        speed_source: a.speed_rpm.source,
        spin_start_s: a.spin_start_s.value,
        spin_start_source: a.spin_start_s.source,
        steady_window_s: [a.steady.0, a.steady.1],
        rest_window_s: [a.rest.0, a.rest.1],
        model_speed_at_window_start_rpm: tub_speed_rpm(
            &a.params,
            a.direction.value.sign(),
            a.steady.0,
        )
        .abs(),
    };
    Metrics {
        input: a.input.display().to_string(),
        samples: a.t.len(),
        sample_rate_hz: rec.timebase.sample_rate_hz.unwrap_or(0.0),
        reliable: a.reliable,
        tub,
        measured: MeasuredSummary {
            y_rms_m: r(&a.measured[0]),
            z_rms_m: r(&a.measured[1]),
            alpha_rms_rad: r(&a.measured[2]),
            alpha_bias_rad: a.bias.map(|b| b.value_rad),
            alpha_bias_ci95_rad: a.bias.map(|b| b.ci95_rad),
        },
        simulated: SimulatedSummary {
            y_rms_m: r(&a.simulated[0]),
            z_rms_m: r(&a.simulated[1]),
            alpha_rms_rad: r(&a.simulated[2]),
            alpha_bias_rad: a.bias_simulated,
        },
        comparison: PerSignal::from_array(a.comparison),
        gain: a.gain,
        excitation: ExcitationSummary {
            torque_amp_nm: a.torque[0],
            torque_omega_rad_s: a.torque[1],
            torque_bias_nm: a.torque[2],
            unbalance_mass_kg: a.params.m_u,
        },
        time_base: TimeBaseSummary {
            source: rec.timebase.source.clone(),
            gaps: rec.timebase.gaps.len(),
            filled_rows: rec.timebase.filled_rows,
            reordered_rows: rec.timebase.reordered_rows,
        },
        processing: a.log.steps().to_vec(),
        warnings: a.log.warnings(),
    }
}
