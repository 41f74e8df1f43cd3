//! `drumval analyze`: the main job (docs/model.md §7–§9), in named steps.
//!
//! 1. `load`: the log and its sidecar;
//! 2. reconstruct y, z, α ([`super::reconstruct`]);
//! 3. `timing`: the spin start, the tracked tub speed and the steady
//!    window (the spin plateau);
//! 4. `tub_direction`: the orbit's sense against the given direction;
//! 5. the alpha bias and the fused alpha series;
//! 6. `fit_run_drive`: the drive fitted to the log ([`super::drive`]);
//! 7. `run_params`: the model parameters of this run (drive, unbalance,
//!    torque), each value with its source;
//! 8. `simulate_aligned`: the run simulated at the log's own times;
//! 9. `compare_run`: the simulation seen like the log
//!    ([`super::likewise`]), compared in the steady window, scored in every
//!    window ([`super::validate`]) and order-tracked ([`super::order`]).

use std::path::{Path, PathBuf};

use super::compare::{
    align, compare, orbit_direction, steady_window, track_speed, vibration_onset, Comparison,
};
use super::drive::{fit_drive, DriveFit, DriveInputs};
use super::likewise::{like_with_like, LikeWithLike};
use super::metrics::{
    DriveSummary, ExcitationSummary, Gain, Highpass, MeasuredSummary, Metrics, PerSignal,
    SimulatedSummary, TimeBaseSummary, Tub,
};
use super::order::{self, OrderTrack};
use super::reconstruct::{alpha_series, measure_bias, reconstruct, Bias, Measured, ReconConfig};
use super::sidecar::Sidecar;
use super::source::{pick, Source, Sourced};
use super::statistics::{hann_mean, index_range, rms_about_mean};
use super::validate::{validate_signal, SignalValidation, Windows};
use crate::error::{AnalysisError, Result};
use crate::ingest::{IngestOptions, Recording};
use crate::model::excitation::{tub_speed_rpm, Drive};
use crate::model::simulate::simulate;
use crate::model::{Direction, Params, SolverOptions, Trajectory};
use crate::processing::ProcessingLog;
use crate::signal::integrate::{trapezoid_gain, Method};
use rustfft::num_complex::Complex64;

/// Values given for the run, which win over the sidecar: each carries
/// where it came from (a flag, or a batch's run manifest).
#[derive(Debug, Clone, Default)]
pub struct Overrides {
    /// The tub direction.
    pub direction: Option<Sourced<Direction>>,
    /// The plateau speed, rpm.
    pub speed_rpm: Option<Sourced<f64>>,
    /// The spin start, s on the log's clock.
    pub spin_start_s: Option<Sourced<f64>>,
    /// The unbalance mass, kg.
    pub unbalance_kg: Option<Sourced<f64>>,
    /// Eq. 47 amplitude A, N·m.
    pub torque_amp_nm: Option<Sourced<f64>>,
    /// Eq. 47 frequency Ω, rad/s.
    pub torque_omega_rad_s: Option<Sourced<f64>>,
    /// Eq. 47 bias B for ccw, N·m.
    pub torque_bias_nm: Option<Sourced<f64>>,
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
    /// Whether the config (or an override) gave the torque's `[A, Ω, B]`;
    /// where neither it, a flag nor the sidecar gives them, no torque is
    /// assumed.
    pub torque_in_config: [bool; 3],
    /// The sensor position was given (flag or config), so the sidecar's
    /// does not apply.
    pub sensor_position_given: bool,
    /// The simulation's relative tolerance.
    pub rtol: f64,
    /// Rebuild the spans where the sensor clipped (docs/model.md §7.6).
    pub declip: bool,
}

impl Default for AnalyzeOptions {
    fn default() -> Self {
        Self {
            ingest: IngestOptions::default(),
            recon: ReconConfig::default(),
            params: Params::paper(),
            overrides: Overrides::default(),
            fit_torque: false,
            torque_in_config: [false; 3],
            sensor_position_given: false,
            rtol: 1e-8,
            declip: true,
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
    /// Simulated y, z, α at the same times, aligned, seen like the log
    /// (through the ideal sensor and the log's reconstruction).
    pub simulated: [Vec<f64>; 3],
    /// The model's own y, z, α at the same times, aligned.
    pub model: [Vec<f64>; 3],
    /// The aligned simulation.
    pub trajectory: Trajectory,
    /// The tracked tub speed, `(t, Hz)`.
    pub track: Vec<(f64, f64)>,
    /// The steady window, s.
    pub steady: (f64, f64),
    /// The rest window, s.
    pub rest: (f64, f64),
    /// The windows the run is scored in.
    pub windows: Windows,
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
    /// The drive fitted to the log, where it could be.
    pub drive: Option<DriveFit>,
    /// The measured alpha bias.
    pub bias: Option<Bias>,
    /// The simulated alpha bias, rad.
    pub bias_simulated: f64,
    /// The static bias torque `B` that explains the measured alpha bias
    /// through the static compliance, N·m.
    pub implied_torque_bias_nm: Option<f64>,
    /// y, z, α compared in the steady window.
    pub comparison: [Comparison; 3],
    /// The scores of each signal and its rest in each window.
    pub validation: PerSignal<SignalValidation>,
    /// The 1× order tracks.
    pub order_track: OrderTrack,
    /// The model parameters of this run.
    pub params: Params,
    /// The Eq. 47 torque `[A, Ω, B]` with sources.
    pub torque: [Sourced<f64>; 3],
    /// False when the sensor clipped and de-clipping could not rebuild it.
    pub reliable: bool,
    /// False when the alpha bias rests on clipped accelerometer samples.
    pub alpha_bias_reliable: bool,
    /// The trapezoid's gain at 1× and the chain's settings.
    pub gain: Gain,
    /// What it takes to see the model like the log again, with other
    /// parameters (`calibrate`).
    pub replay: Replay,
    /// Every step taken.
    pub log: ProcessingLog,
}

/// The settings under which the model was seen like the log: simulate
/// at the log's times shifted by `lag`, then [`like_with_like`] with these.
#[derive(Debug, Clone)]
pub struct Replay {
    /// The reconstruction the log went through (its mount point included).
    pub recon: ReconConfig,
    /// The sensor's full scales, g and °/s.
    pub ranges: (Option<f64>, Option<f64>),
    /// Whether the log has a gyro.
    pub gyro: bool,
    /// Whether clipped spans are rebuilt.
    pub declip: bool,
    /// The simulation's relative tolerance.
    pub rtol: f64,
    /// The alignment shift of the simulation, s.
    pub lag: f64,
    /// The log's sample rate, Hz.
    pub fs: f64,
}

impl Replay {
    /// The model with `params` seen like the log at the times `t`, over the
    /// `rest` and `steady` windows: y, z, α as the chain gives them.
    pub fn seen(
        &self,
        params: &Params,
        direction: Direction,
        t: &[f64],
        windows: ((f64, f64), (f64, f64)),
    ) -> Result<[Vec<f64>; 3]> {
        let sopts = SolverOptions {
            rtol: self.rtol,
            atol: self.rtol * 1e-3,
            ..Default::default()
        };
        let shifted: Vec<f64> = t.iter().map(|v| v + self.lag).collect();
        let tr = simulate(params, direction, &shifted, &sopts)?;
        let (rest, steady) = windows;
        let mut scratch = ProcessingLog::new();
        let seen = like_with_like(
            &tr,
            t,
            self.fs,
            &self.recon,
            self.ranges,
            rest,
            steady,
            self.gyro,
            self.declip,
            &mut scratch,
        )?;
        Ok(seen.series)
    }
}

/// The log, its sidecar and the reconstruction settings they give.
struct Loaded {
    accel_range_g: Option<f64>,
    gyro_range_dps: Option<f64>,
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
    ingest.accel_range_g = ingest.accel_range_g.or(sidecar.values.accel_range_g);
    ingest.gyro_range_dps = ingest.gyro_range_dps.or(sidecar.values.gyro_range_dps);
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
        if let Some(p) = sidecar.values.sensor_position_m {
            recon.sensor_position_m = p;
        }
    }
    Ok(Loaded {
        accel_range_g: ingest.accel_range_g,
        gyro_range_dps: ingest.gyro_range_dps,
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
    /// The edge margin the chain's ringing needs, s.
    margin: f64,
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
        run.sidecar.values.spin_start_s,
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
            "tub speed tracked at {:.2} rpm ({:.3} Hz); steady window {:.2}-{:.2} s (the spin plateau: speed within 2 % of its own level, {margin:.1} s clear of the ends)",
            f_track * 60.0,
            f_track,
            steady.0,
            steady.1
        ),
    );
    let tracked = Sourced::new(
        f_track * 60.0,
        Source::Estimated("spectral tracking, the plateau's median"),
    );
    let speed = pick(opts.overrides.speed_rpm, run.sidecar.values.rpm, || {
        Some(tracked)
    })
    .unwrap_or(tracked);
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
        margin,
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
    let direction = pick(
        opts.overrides.direction,
        run.sidecar.values.direction,
        || Some(estimated),
    )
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

/// Below this share of the rotation passed by the high-pass, a warning.
const HIGHPASS_PASS_MIN: f64 = 0.9;
/// Below this share, the results are unreliable.
const HIGHPASS_PASS_RELIABLE: f64 = 0.5;

/// The share of the rotation at `f1` Hz that the chain's high-passes pass
/// into the displacement (the trapezoid's own loss left out).
fn highpass_passed(recon: &ReconConfig, f1: f64, fs: f64) -> f64 {
    let Ok(chain) = crate::signal::Chain::new(recon.chain.clone(), fs) else {
        return 1.0;
    };
    match recon.chain.method {
        Method::Spectral => chain.displacement_gain(f1),
        Method::Trapezoid => chain.displacement_gain(f1) / trapezoid_gain(f1, fs).powi(2),
    }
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
    let passed = highpass_passed(recon, f1, fs);
    if passed < HIGHPASS_PASS_MIN {
        let (fc, unreliable) = (recon.chain.cutoff_hz, passed < HIGHPASS_PASS_RELIABLE);
        log.warn(
            "analyze",
            format!(
                "{}the high-pass at {fc} Hz passes only {:.1} % of the {f1:.2} Hz rotation into the displacement (the model's passes the same chain); expected a cutoff well below the rotation",
                if unreliable { "RESULTS UNRELIABLE: " } else { "" },
                100.0 * passed
            ),
        );
    }
    Gain {
        f1_hz: f1,
        highpass_passed: passed,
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

/// The drive fitted to the log (docs/model.md §8.1), or, where it cannot
/// be, Eq. 48 from the spin start with the configured time constant.
fn fit_run_drive(
    m: &Measured,
    timing: &Timing,
    direction: Direction,
    params: &Params,
    given_rpm: bool,
    log: &mut ProcessingLog,
) -> Result<Option<DriveFit>> {
    let highest = crate::model::modes::modes(&crate::model::Drum::new(*params, direction.sign()))
        .modes
        .iter()
        .map(|m| m.frequency_hz)
        .fold(0.0, f64::max);
    let inputs = DriveInputs {
        t: &m.t,
        ay: &m.ay,
        az: &m.az,
        fs: m.fs,
        track: &timing.track,
        spin_start: timing.spin_start.value,
        spin_start_given: timing.spin_start.source.is_given(),
        sign: direction.sign(),
        given_rpm: given_rpm.then_some(timing.speed.value),
        highest_mode_hz: highest,
    };
    let fit = fit_drive(&inputs)?;
    match &fit {
        Some(d) => log.estimate(
            "analyze",
            format!(
                "drive fitted to the log: Eq. 48 from {:.3} s with tau {:.3} s to {:.2} rpm{}, unbalance at {:.3} rad at the start{}; residual {:.2} rpm against the tracked speed, {:.3} rad against the measured phase ({} samples above {:.1} Hz)",
                d.t0,
                d.tau,
                d.speed_rpm,
                if given_rpm { " (the given speed)" } else { "" },
                d.p0,
                match (d.t_down, d.tau_down) {
                    (Some(t), Some(tau)) => format!("; run-down from {t:.2} s with tau {tau:.2} s"),
                    _ => String::new(),
                },
                d.speed_residual_rpm,
                d.phase_residual_rad,
                d.phase_samples,
                2.0 * highest
            ),
        ),
        None => log.warn(
            "analyze",
            "the drive could not be fitted to the log: the model runs Eq. 48 from the spin start with the configured time constant",
        ),
    }
    if let Some(d) = fit.as_ref().filter(|_| given_rpm) {
        let off = (d.speed_rpm - d.plateau_tracked_rpm) / d.plateau_tracked_rpm;
        if off.abs() > GIVEN_SPEED_TOLERANCE {
            log.warn(
                "analyze",
                format!(
                    "the {} speed ({:.1} rpm) is {:+.1} % off the speed tracked on the plateau ({:.1} rpm); the model runs at the given speed",
                    timing.speed.source,
                    d.speed_rpm,
                    100.0 * off,
                    d.plateau_tracked_rpm
                ),
            );
        }
    }
    Ok(fit)
}

/// How far a given tub speed may lie from the tracked plateau's before it
/// is warned about: the spectral tracking reads a steady spin to a few
/// tenths of a percent.
const GIVEN_SPEED_TOLERANCE: f64 = 0.05;

/// The model parameters of this run: the drive found, the unbalance and
/// the torque given (or fitted; where none is given, none), each with its
/// source.
#[allow(clippy::too_many_arguments)]
fn run_params(
    opts: &AnalyzeOptions,
    sidecar: &Sidecar,
    timing: &Timing,
    drive: Option<&DriveFit>,
    m: &Measured,
    bias: Option<Bias>,
    direction: Direction,
    log: &mut ProcessingLog,
) -> Result<(Params, [Sourced<f64>; 3])> {
    let mut params = opts.params;
    params.N_rpm = timing.speed.value;
    params.t0 = timing.spin_start.value;
    if let Some(d) = drive {
        d.apply(&mut params);
    }
    let given_mu = opts.overrides.unbalance_kg.map(|v| v.value);
    if let Some(mu) = given_mu.or(sidecar.values.unbalance_mass_kg) {
        params.m_u = mu;
    }
    let mut torque = torque_given(opts, sidecar, &params);
    if torque
        .iter()
        .all(|v| matches!(v.source, Source::Assumed(_)))
    {
        log.detect("analyze", "torque: none given, none assumed");
    }
    if opts.fit_torque {
        let f1 = params.N_rpm / 60.0;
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

/// The Eq. 47 torque `[A, Ω, B]` as given: a flag, the sidecar, or the
/// config; where none of them gives a value, none is assumed (`A = B = 0`).
fn torque_given(opts: &AnalyzeOptions, sidecar: &Sidecar, params: &Params) -> [Sourced<f64>; 3] {
    let o = &opts.overrides;
    let none = Source::Assumed("none given, none assumed");
    let config = |k: usize, v: f64| {
        move || {
            Some(if opts.torque_in_config[k] {
                Sourced::new(v, Source::Config)
            } else {
                Sourced::new(if k == 1 { v } else { 0.0 }, none)
            })
        }
    };
    [
        pick(
            o.torque_amp_nm,
            sidecar.values.torque_amp_nm,
            config(0, params.T_amp),
        ),
        pick(
            o.torque_omega_rad_s,
            sidecar.values.torque_omega_rad_s,
            config(1, params.T_omega),
        ),
        pick(
            o.torque_bias_nm,
            sidecar.values.torque_bias_nm,
            config(2, params.T_bias),
        ),
    ]
    .map(|v| v.unwrap_or(Sourced::new(0.0, none)))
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

/// The simulated run, aligned to the measurement: the model's own motion
/// and the same seen like the log.
struct Simulated {
    trajectory: Trajectory,
    model: [Vec<f64>; 3],
    seen: LikeWithLike,
    lag: f64,
}

/// What the simulation needs of the run beside its parameters.
struct SimContext<'a> {
    declip: bool,
    m: &'a Measured,
    recon: &'a ReconConfig,
    ranges: (Option<f64>, Option<f64>),
    timing: &'a Timing,
    rtol: f64,
}

/// Simulate the run at the log's own times and see it like the log; find
/// the lag of the largest joint cross-correlation of y and z within one
/// revolution in the steady window (what the drive fit leaves of the
/// unbalance's angle and the logger's latency), and simulate again at the
/// shifted times (dense output: exact, not interpolated).
fn simulate_aligned(
    ctx: &SimContext,
    params: &Params,
    direction: Direction,
    log: &mut ProcessingLog,
) -> Result<Simulated> {
    let (m, t) = (ctx.m, &ctx.m.t);
    let sopts = SolverOptions {
        rtol: ctx.rtol,
        atol: ctx.rtol * 1e-3,
        ..Default::default()
    };
    let (rest, steady, f1) = (ctx.timing.rest, ctx.timing.steady, params.N_rpm / 60.0);
    let see = |tr: &Trajectory, log: &mut ProcessingLog| {
        like_with_like(
            tr, t, m.fs, ctx.recon, ctx.ranges, rest, steady, m.gyro, ctx.declip, log,
        )
    };
    let first = simulate(params, direction, t, &sopts)?;
    log.estimate(
        "analyze",
        format!(
            "simulated the run at the log's {} sample times ({} solver, rtol {:e}, {} steps)",
            t.len(),
            sopts.method,
            ctx.rtol,
            first.stats.steps
        ),
    );
    let seen0 = see(&first, &mut ProcessingLog::new())?;
    let lag = align(
        t,
        &[(&m.y, &seen0.series[0]), (&m.z, &seen0.series[1])],
        steady,
        f1,
        m.fs,
    );
    let shifted: Vec<f64> = t.iter().map(|v| v + lag).collect();
    let trajectory = simulate(params, direction, &shifted, &sopts)?;
    log.estimate("analyze", format!("aligned the simulation by {lag:+.5} s (cross-correlation of y and z within one revolution)"));
    let seen = see(&trajectory, log)?;
    let model = [trajectory.y(), trajectory.z(), trajectory.alpha()];
    let swing = model[2].iter().fold(0.0f64, |a, v| a.max(v.abs()));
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
        model,
        seen,
        lag,
    })
}

/// The windows of the run: the spin start to the end margin, the run-up
/// to the steady window, and the steady window.
fn windows(timing: &Timing, t_last: f64) -> Windows {
    let start = timing.spin_start.value;
    Windows {
        whole: [start, t_last - timing.margin],
        runup: [start, timing.steady.0],
        steady: [timing.steady.0, timing.steady.1],
    }
}

/// The scores and the order tracks of the measurement against the
/// simulation seen like it.
struct Scored {
    comparison: [Comparison; 3],
    validation: PerSignal<SignalValidation>,
    order_track: OrderTrack,
}

impl Scored {
    /// Without a gyro α's oscillation is not measured: its comparison, its
    /// scores and its order track are left out (null).
    fn alpha_unavailable(&mut self) {
        self.comparison[2] = Comparison::unavailable(self.comparison[2].lag_s);
        self.validation.alpha = SignalValidation {
            whole: None,
            runup: None,
            steady: None,
        };
        self.order_track.alpha = Default::default();
    }
}

/// Without a gyro the specific force cannot be de-rotated before its
/// mean is taken, and the tilt's mean takes in the product of α's 1×
/// oscillation and the 1× specific force (a 6 g tone). The simulation seen
/// like the log, without its gyro, makes the same error: it is the
/// difference between its bias and the model's own, and it is taken out of
/// the measured one (a correction by the model: the bias is then not
/// independent of it, and the report says so). Where the log reports the
/// mount point off the centre, the lever arm's share of y and z is stated.
fn without_gyro(
    bias: Option<Bias>,
    sim: &Simulated,
    own: f64,
    recon: &ReconConfig,
    timing: &Timing,
    log: &mut ProcessingLog,
) -> Option<Bias> {
    let [ry, rz] = recon.sensor_position_m;
    let r = ry.hypot(rz);
    if r > 0.0 {
        let (lo, hi) = index_range(&sim.trajectory.t, timing.steady.0, timing.steady.1);
        let alpha = rms_about_mean(&sim.model[2][lo..hi]);
        let y = rms_about_mean(&sim.model[0][lo..hi]);
        log.warn(
            "analyze",
            format!(
                "without a gyro the lever arm is not removed: at the mount point ({ry}, {rz}) m, y and z carry about alpha's RMS times the arm, {:.2e} m ({:.1} % of y's RMS, by the model's alpha)",
                alpha * r,
                100.0 * alpha * r / y
            ),
        );
    }
    let (b, seen) = (bias?, sim.seen.bias?);
    let err = seen.value_rad - own;
    log.estimate(
        "analyze",
        format!(
            "without a gyro the alpha bias by tilt takes in alpha's 1x oscillation times the 1x specific force: the model puts that at {err:+.4e} rad, taken out of the measured {:.4e} rad (the bias is corrected by the model, so it is not independent of it)",
            b.value_rad
        ),
    );
    Some(Bias {
        value_rad: b.value_rad - err,
        ci95_rad: [b.ci95_rad[0] - err, b.ci95_rad[1] - err],
        ..b
    })
}

/// Compare in the steady window (as [`compare`]), score every window and
/// the rests ([`super::validate`]), and track the 1× order, all on the
/// model's tub angle at the aligned times.
fn compare_run(
    t: &[f64],
    measured: &[Vec<f64>; 3],
    sim: &Simulated,
    params: &Params,
    direction: Direction,
    w: &Windows,
    fs: f64,
) -> Result<Scored> {
    let drive = Drive::new(params, direction.sign());
    let motion: Vec<(f64, f64, f64)> = sim
        .trajectory
        .t
        .iter()
        .map(|&tt| drive.motion(tt))
        .collect();
    let p: Vec<f64> = motion.iter().map(|m| m.0).collect();
    let rpm: Vec<f64> = motion
        .iter()
        .map(|m| m.1 * 60.0 / (2.0 * std::f64::consts::PI))
        .collect();
    let f1 = params.N_rpm / 60.0;
    let steady = (w.steady[0], w.steady[1]);
    let s = &sim.seen.series;
    let comparison = [0, 1, 2].map(|j| compare(t, &measured[j], &s[j], steady, f1, sim.lag));
    let angle = order::Angle::new(&p);
    let demod = |x: &[Vec<f64>; 3]| -> Result<[Vec<Complex64>; 3]> {
        Ok([
            order::demodulate(&x[0], &angle, fs)?,
            order::demodulate(&x[1], &angle, fs)?,
            order::demodulate(&x[2], &angle, fs)?,
        ])
    };
    let (cm, cs) = (demod(measured)?, demod(s)?);
    let v: Vec<SignalValidation> = (0..3)
        .map(|j| {
            let (mr, sr) = (
                order::rest(&measured[j], &cm[j], &angle),
                order::rest(&s[j], &cs[j], &angle),
            );
            validate_signal(t, (&measured[j], &mr), (&s[j], &sr), fs, w)
        })
        .collect();
    let order_track = order::order_track(t, fs, &rpm, &cm, &cs, (w.whole[0], w.whole[1]), 0.25);
    Ok(Scored {
        comparison,
        validation: PerSignal::from_array([v[0], v[1], v[2]]),
        order_track,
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

/// Where the sensor clipped, and what de-clipping left of it.
#[derive(Debug, Default)]
struct Clipping {
    /// `name (N samples)` of each clipped accelerometer or gyro channel.
    channels: Vec<String>,
    /// The indices of the accelerometer's samples on a rail (any axis).
    accel_at: Vec<usize>,
    /// Spans left on the rail (every span when de-clipping is off).
    left: usize,
}

/// Find where each accelerometer and gyro channel clipped, at its full
/// scale in its unit, and de-clip it ([`super::declip`]) when `declip`.
fn declip_recording(
    rec: &mut Recording,
    ranges: (Option<f64>, Option<f64>),
    declip: bool,
    log: &mut ProcessingLog,
) -> Clipping {
    let (accel, gyro) = (ranges.0.unwrap_or(2.0), ranges.1.unwrap_or(250.0));
    let filled = filled_rows(rec);
    let mut out = Clipping::default();
    for c in rec
        .channels
        .iter_mut()
        .filter(|c| (c.role.is_accel() || c.role.is_gyro()) && c.clipped > 0)
    {
        out.channels
            .push(format!("{} ({} samples)", c.name, c.clipped));
        let Some(rail) = c.unit.full_scale(accel, gyro) else {
            out.left += 1;
            continue;
        };
        if c.role.is_accel() {
            out.accel_at
                .extend(super::declip::clipped_samples(&c.data, rail));
        }
        if !declip {
            out.left += 1;
            continue;
        }
        let d = super::declip::declip(&mut c.data, rail, &filled);
        out.left += d.left;
        super::declip::record(&c.name, d, log);
    }
    out
}

/// The index ranges `[start, end)` of the rows ingest filled (dropped rows).
fn filled_rows(rec: &Recording) -> Vec<(usize, usize)> {
    let (Some(&t0), Some(fs)) = (rec.time.first(), rec.timebase.sample_rate_hz) else {
        return Vec::new();
    };
    rec.timebase
        .gaps
        .iter()
        .map(|&(t, n)| {
            let a = ((t - t0) * fs).round().max(0.0) as usize;
            (a, a + n)
        })
        .collect()
}

/// Whether the results hold where the sensor clipped: the displacement
/// and alpha's oscillation when every span was de-clipped; the alpha bias
/// only when the accelerometer stayed off its rails in the rest and steady
/// windows (the bias is the tilt of the accelerometer's mean, which needs
/// a thousandth of g that a rebuilt peak does not give).
fn reliability(
    clip: &Clipping,
    t: &[f64],
    timing: &Timing,
    log: &mut ProcessingLog,
) -> (bool, bool) {
    if clip.channels.is_empty() {
        return (true, true);
    }
    let inside = |w: (f64, f64)| {
        clip.accel_at
            .iter()
            .filter(|&&i| t[i] >= w.0 && t[i] <= w.1)
            .count()
    };
    let in_windows = inside(timing.rest) + inside(timing.steady);
    let which = clip.channels.join(", ");
    let reliable = clip.left == 0;
    if !reliable {
        log.warn("analyze", format!("RESULTS UNRELIABLE: the sensor clipped on {which} and {} span(s) stay on the rail; displacement and bias from clipped channels are wrong", clip.left));
    } else if in_windows > 0 {
        log.warn("analyze", format!("the sensor clipped on {which}: displacement and alpha's oscillation come from the de-clipped signal (docs/model.md §7.6), but the alpha bias is UNRELIABLE ({in_windows} accelerometer samples on the rail in the rest and steady windows; the bias needs the accelerometer's mean to a thousandth of g) and is left out of the tub-direction claim"));
    } else {
        log.warn("analyze", format!("the sensor clipped on {which} outside the rest and steady windows; de-clipped there (docs/model.md §7.6)"));
    }
    (reliable, reliable && in_windows == 0)
}

/// Whether the alpha bias's 95 % interval excludes zero: a bias whose
/// sign the log does not resolve says nothing about the tub's direction
/// and is left out of the claim (with a warning).
fn sign_resolved(bias: Option<Bias>, log: &mut ProcessingLog) -> bool {
    let Some(b) = bias else { return true };
    let resolved = b.ci95_rad[0] > 0.0 || b.ci95_rad[1] < 0.0;
    if !resolved {
        log.warn("analyze", format!(
            "the alpha bias {:.3e} rad is UNRELIABLE: its 95 % interval [{:.3e}, {:.3e}] includes zero, so the log does not resolve its sign; it is left out of the tub-direction claim",
            b.value_rad, b.ci95_rad[0], b.ci95_rad[1]
        ));
    }
    resolved
}

/// The drive fitted to the log and the run's parameters and torque.
#[allow(clippy::too_many_arguments)]
fn the_run(
    opts: &AnalyzeOptions,
    run: &Loaded,
    m: &Measured,
    timing: &Timing,
    bias: Option<Bias>,
    direction: Direction,
    log: &mut ProcessingLog,
) -> Result<(Option<DriveFit>, Params, [Sourced<f64>; 3])> {
    let given_rpm = timing.speed.source.is_given();
    let drive = fit_run_drive(m, timing, direction, &opts.params, given_rpm, log)?;
    let (params, torque) = run_params(
        opts,
        &run.sidecar,
        timing,
        drive.as_ref(),
        m,
        bias,
        direction,
        log,
    )?;
    Ok((drive, params, torque))
}

/// The static bias torque `B` that would explain the measured alpha bias:
/// the one simulated plus the difference through the static compliance,
/// `B + (α_meas − α_sim)/(s·(K⁻¹)_αα)` (linear in `B`).
fn implied_bias_torque(
    params: &Params,
    direction: Direction,
    bias: Option<Bias>,
    simulated: f64,
) -> Option<f64> {
    let c = super::torque::static_compliance(params, direction)?;
    bias.map(|b| params.T_bias + (b.value_rad - simulated) / (direction.sign() * c))
}

/// Run the analysis of one log (no files written).
pub fn analyze(path: &Path, opts: &AnalyzeOptions) -> Result<Analysis> {
    let mut run = load(path, opts)?;
    let mut log = run.log.clone();
    let ranges = super::likewise::ranges(&run.recording, run.accel_range_g, run.gyro_range_dps);
    let clipping = declip_recording(&mut run.recording, ranges, opts.declip, &mut log);
    let mut m = reconstruct(&run.recording, &run.recon, &mut log)?;
    let timing = timing(path, &m, &run, opts, &mut log)?;
    let (orbit, direction) = tub_direction(&m, &run, &timing, opts, &mut log);
    let bias = measure_bias(&m, timing.rest, timing.steady, &mut log);
    m.alpha = alpha_series(&m, &run.recon, bias, Some(timing.steady), &mut log)?;
    let (drive, params, torque) =
        the_run(opts, &run, &m, &timing, bias, direction.value, &mut log)?;
    let f1 = params.N_rpm / 60.0;
    let gain = gain(&run.recon, f1, run.fs, &mut log);
    let ctx = SimContext {
        declip: opts.declip,
        m: &m,
        recon: &run.recon,
        ranges,
        timing: &timing,
        rtol: opts.rtol,
    };
    let sim = simulate_aligned(&ctx, &params, direction.value, &mut log)?;
    let t = m.t.clone();
    let bias_simulated = simulated_bias(&t, &sim.model[2], timing.rest, timing.steady);
    let bias = if m.gyro {
        bias
    } else {
        without_gyro(bias, &sim, bias_simulated, &run.recon, &timing, &mut log)
    };
    let implied = implied_bias_torque(&params, direction.value, bias, bias_simulated);
    let windows = windows(&timing, t[t.len() - 1]);
    let measured = [m.y, m.z, m.alpha];
    let mut scored = compare_run(
        &t,
        &measured,
        &sim,
        &params,
        direction.value,
        &windows,
        run.fs,
    )?;
    if !m.gyro {
        scored.alpha_unavailable();
    }
    let (reliable, clip_ok) = reliability(&clipping, &t, &timing, &mut log);
    let reliable = reliable && gain.highpass_passed >= HIGHPASS_PASS_RELIABLE;
    let alpha_bias_reliable = clip_ok && sign_resolved(bias, &mut log);
    Ok(Analysis {
        input: path.to_path_buf(),
        recording: run.recording,
        sidecar: run.sidecar,
        t,
        measured,
        simulated: sim.seen.series,
        model: sim.model,
        trajectory: sim.trajectory,
        track: timing.track,
        steady: timing.steady,
        rest: timing.rest,
        windows,
        f1_hz: f1,
        direction,
        orbit,
        speed_rpm: timing.speed,
        spin_start_s: timing.spin_start,
        drive,
        bias,
        bias_simulated,
        implied_torque_bias_nm: implied,
        comparison: scored.comparison,
        validation: scored.validation,
        order_track: scored.order_track,
        params,
        torque,
        reliable,
        alpha_bias_reliable,
        gain,
        replay: Replay {
            recon: run.recon.clone(),
            ranges,
            gyro: m.gyro,
            declip: opts.declip,
            rtol: opts.rtol,
            lag: sim.lag,
            fs: run.fs,
        },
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
            alpha_rms_rad: a.replay.gyro.then(|| r(&a.measured[2])),
            alpha_bias_rad: a.bias.map(|b| b.value_rad),
            alpha_bias_ci95_rad: a.bias.map(|b| b.ci95_rad),
            alpha_bias_reliable: a.alpha_bias_reliable,
        },
        simulated: SimulatedSummary {
            y_rms_m: r(&a.simulated[0]),
            z_rms_m: r(&a.simulated[1]),
            alpha_rms_rad: r(&a.simulated[2]),
            alpha_bias_rad: a.bias_simulated,
        },
        comparison: PerSignal::from_array(a.comparison),
        windows: a.windows,
        validation: a.validation,
        order_track: a.order_track.clone(),
        gain: a.gain,
        excitation: ExcitationSummary {
            torque_amp_nm: a.torque[0],
            torque_omega_rad_s: a.torque[1],
            torque_bias_nm: a.torque[2],
            unbalance_mass_kg: a.params.m_u,
            implied_torque_bias_nm: a.implied_torque_bias_nm,
            drive: DriveSummary {
                source: if a.drive.is_some() {
                    Source::Fitted(
                        "tracked speed and the phase of the mass-controlled acceleration",
                    )
                } else {
                    Source::Config
                },
                t0_s: a.params.t0,
                tau_s: a.params.tau,
                speed_rpm: a.params.N_rpm,
                p0_rad: a.params.p0,
                t_down_s: a.params.t_down.is_finite().then_some(a.params.t_down),
                tau_down_s: a.params.t_down.is_finite().then_some(a.params.tau_down),
                fit: a.drive,
            },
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
