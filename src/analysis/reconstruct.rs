//! Reconstruction (docs/model.md §7): a [`Recording`] to the measured drum
//! motion `y, z, α` and the alpha bias.
//!
//! 1. Counts to SI by range; the axis map takes drum y, z from accelerometer
//!    axes and α' from a gyro axis (default AcX → y, AcY → z, GyZ → α', §6).
//! 2. α oscillation: the gyro rate by the chain's first stage (high-pass,
//!    trapezoid, high-pass), which keeps the oscillation and loses the mean.
//! 3. World frame: `f = R(α_osc)·f_s`; the lever arm
//!    `R(α)(α''·J − α'²)·r_s` and gravity removed; the drum centre's
//!    acceleration `C''` remains.
//! 4. Displacement: the paper's chain (high-pass, trapezoid, high-pass,
//!    trapezoid, high-pass) or the spectral integrator; with the gain
//!    correction, each frequency bin is divided by the two trapezoids'
//!    response `((x/2)/tan(x/2))²` (§7.4: one factor per frequency, not one
//!    for the whole signal).
//! 5. Bias (§7.5): the tilt `atan2(mean f_y, mean f_z)` of the de-rotated,
//!    lever-arm-free specific force, means Hann-weighted, over the steady
//!    window minus the same at rest; its 95 % interval from the scatter of
//!    1 s blocks in both windows.

use rustfft::num_complex::Complex64;
use serde::Serialize;

use super::statistics::{hann_mean, index_range};
use crate::error::{AnalysisError, Result};
use crate::ingest::units::G;
use crate::ingest::{Recording, Role};
use crate::processing::ProcessingLog;
use crate::signal::integrate::{trapezoid_gain, Chain, ChainConfig, Method};

/// Crossover of the complementary alpha: the accelerometer's tilt below it.
pub const COMPLEMENTARY_HZ: f64 = 0.05;

crate::error::choice! {
    /// How alpha and its bias are measured (docs/model.md §7.5).
    pub enum AlphaMethod("alpha method") {
        /// Gyro only: the oscillation, no bias in the series.
        Gyro = "gyro",
        /// Gyro oscillation plus the tilt bias over the steady window.
        Tilt = "tilt",
        /// Gyro above the cutoff, accelerometer tilt below it.
        Complementary = "complementary",
    }
}

/// Which sensor axis feeds a drum axis, with its sign (docs/model.md §7.1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AxisMap {
    /// The accelerometer axis read as drum y, and its sign (±1).
    pub y: (Role, f64),
    /// The accelerometer axis read as drum z, and its sign (±1).
    pub z: (Role, f64),
    /// The gyro axis read as α', and its sign (±1).
    pub alpha_rate: (Role, f64),
}

impl Default for AxisMap {
    fn default() -> Self {
        Self {
            y: (Role::AccelX, 1.0),
            z: (Role::AccelY, 1.0),
            alpha_rate: (Role::GyroZ, 1.0),
        }
    }
}

impl AxisMap {
    /// Parse `"+x,+y,+z"`: drum y, drum z from two different accelerometer
    /// axes, α' from a gyro axis, each with a sign (`+` where none is
    /// given); `None` for anything else.
    pub fn parse(s: &str) -> Option<Self> {
        let parts: Vec<&str> = s.split(',').map(str::trim).collect();
        if parts.len() != 3 {
            return None;
        }
        let one = |p: &str, accel: bool| -> Option<(Role, f64)> {
            let (sign, axis) = match p.as_bytes().first()? {
                b'-' => (-1.0, &p[1..]),
                b'+' => (1.0, &p[1..]),
                _ => (1.0, p),
            };
            let role = match (axis.to_ascii_lowercase().as_str(), accel) {
                ("x", true) => Role::AccelX,
                ("y", true) => Role::AccelY,
                ("z", true) => Role::AccelZ,
                ("x", false) => Role::GyroX,
                ("y", false) => Role::GyroY,
                ("z", false) => Role::GyroZ,
                _ => return None,
            };
            Some((role, sign))
        };
        let map = Self {
            y: one(parts[0], true)?,
            z: one(parts[1], true)?,
            alpha_rate: one(parts[2], false)?,
        };
        (map.y.0 != map.z.0).then_some(map)
    }
}

/// Reconstruction settings.
#[derive(Debug, Clone)]
pub struct ReconConfig {
    /// The displacement chain (docs/model.md §7.4); its first stage, always
    /// by trapezoid, also gives α's oscillation (§7.5).
    pub chain: ChainConfig,
    /// Divide each frequency bin up to 0.4·fs by the trapezoids' response
    /// at its own frequency (§7.4): squared for y and z (trapezoid method
    /// only), single for α's oscillation.
    pub correct_gain: bool,
    /// Sensor mount position on the drum `[y, z]`, m, for the lever arm
    /// (§7.3).
    pub sensor_position_m: [f64; 2],
    /// Which sensor axes feed drum y, z and α' (§7.1).
    pub axes: AxisMap,
    /// How the α series is built (§7.5).
    pub alpha_method: AlphaMethod,
}

impl Default for ReconConfig {
    fn default() -> Self {
        Self {
            chain: ChainConfig {
                order: 4,
                cutoff_hz: 1.0,
                ..Default::default()
            },
            correct_gain: true,
            sensor_position_m: [0.0, 0.0],
            axes: AxisMap::default(),
            alpha_method: AlphaMethod::Complementary,
        }
    }
}

/// The alpha bias with its 95 % interval (docs/model.md §7.5).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Bias {
    /// The bias, `steady_tilt_rad − rest_tilt_rad`, rad.
    pub value_rad: f64,
    /// The 95 % interval `[low, high]`, rad:
    /// `value ± 1.96·sqrt(se_rest² + se_steady²)`.
    pub ci95_rad: [f64; 2],
    /// Tilt of the Hann-weighted mean specific force over the steady
    /// window, rad.
    pub steady_tilt_rad: f64,
    /// Tilt of the plain mean specific force at rest, rad.
    pub rest_tilt_rad: f64,
}

/// Measured motion on the recording's time base (docs/model.md §7).
#[derive(Debug, Clone)]
pub struct Measured {
    /// Sample times, s.
    pub t: Vec<f64>,
    /// Horizontal displacement of the drum centre, m (high-passed: no mean).
    pub y: Vec<f64>,
    /// Vertical displacement of the drum centre, m (high-passed: no mean).
    pub z: Vec<f64>,
    /// The α series, rad: the gyro oscillation as reconstructed, then the
    /// series of the configured [`AlphaMethod`] ([`alpha_series`]).
    pub alpha: Vec<f64>,
    /// The gyro-derived oscillation alone, rad.
    pub alpha_osc: Vec<f64>,
    /// Drum-centre acceleration in the world frame along y, m/s².
    pub ay: Vec<f64>,
    /// Drum-centre acceleration in the world frame along z, gravity
    /// removed, m/s².
    pub az: Vec<f64>,
    /// De-rotated, lever-arm-free specific force along world y, m/s², for
    /// the tilt.
    pub fwx: Vec<f64>,
    /// De-rotated, lever-arm-free specific force along world z (gravity
    /// kept), m/s², for the tilt.
    pub fwy: Vec<f64>,
    /// Whether a gyro was read: without one α's oscillation is zero (not
    /// measured), and the frame's rotation and the lever arm could not be
    /// removed, so `y` and `z` are at the mount point.
    pub gyro: bool,
    /// Sample rate, Hz.
    pub fs: f64,
}

fn channel(rec: &Recording, (role, sign): (Role, f64)) -> Result<Vec<f64>> {
    let ch = rec
        .channel(role)
        .ok_or_else(|| AnalysisError::MissingAxis {
            file: rec.provenance.file.clone(),
            role: role.name(),
            have: rec
                .channels
                .iter()
                .map(|c| format!("{} ({})", c.name, c.role.name()))
                .collect::<Vec<_>>()
                .join(", "),
        })?;
    Ok(ch.si().into_iter().map(|v| v * sign).collect())
}

/// Divide each frequency bin by the response of `integrations` trapezoids,
/// `((x/2)/tan(x/2))^integrations`, up to 0.4·fs (beyond, left alone);
/// returns the corrected signal (docs/model.md §7.4).
pub fn correct_trapezoid_gain(x: &[f64], fs: f64, integrations: i32) -> Vec<f64> {
    if x.len() < 2 {
        return x.to_vec();
    }
    crate::signal::spectrum::apply_response(x, fs, |f| {
        let f = f.abs();
        let g = if f > 0.0 && f <= 0.4 * fs {
            trapezoid_gain(f, fs).powi(integrations).recip()
        } else {
            1.0
        };
        Complex64::new(g, 0.0)
    })
}

/// Tilt of the mean specific force, and its standard error from blocks of
/// `block` samples.
fn tilt(fx: &[f64], fy: &[f64], lo: usize, hi: usize, block: usize) -> (f64, f64) {
    let value = hann_mean(fx, lo, hi).atan2(hann_mean(fy, lo, hi));
    let mut blocks = Vec::new();
    let mut s = lo;
    while s + block <= hi {
        blocks.push(hann_mean(fx, s, s + block).atan2(hann_mean(fy, s, s + block)));
        s += block;
    }
    let se = if blocks.len() >= 2 {
        let m = blocks.iter().sum::<f64>() / blocks.len() as f64;
        let var = blocks.iter().map(|b| (b - m).powi(2)).sum::<f64>() / (blocks.len() - 1) as f64;
        (var / blocks.len() as f64).sqrt()
    } else {
        f64::NAN
    };
    (value, se)
}

/// Tilt of the plain mean specific force (for the rest window), and its
/// standard error from the per-sample scatter.
fn tilt_plain(fx: &[f64], fy: &[f64], lo: usize, hi: usize, block: usize) -> (f64, f64) {
    let n = (hi - lo) as f64;
    let mx = fx[lo..hi].iter().sum::<f64>() / n;
    let my = fy[lo..hi].iter().sum::<f64>() / n;
    let value = mx.atan2(my);
    // Block means, so that slow drifts count as error too.
    let mut blocks = Vec::new();
    let mut s = lo;
    while s + block <= hi {
        let bx = fx[s..s + block].iter().sum::<f64>() / block as f64;
        let by = fy[s..s + block].iter().sum::<f64>() / block as f64;
        blocks.push(bx.atan2(by));
        s += block;
    }
    let se = if blocks.len() >= 2 {
        let m = blocks.iter().sum::<f64>() / blocks.len() as f64;
        (blocks.iter().map(|b| (b - m).powi(2)).sum::<f64>()
            / ((blocks.len() - 1) * blocks.len()) as f64)
            .sqrt()
    } else {
        f64::NAN
    };
    (value, se)
}

/// A sensor's readings along the drum's axes, in SI: the specific force
/// along drum y and z (m/s², the sensor's frame) and the rate about the
/// drum axis (rad/s).
#[derive(Debug, Clone, Default)]
pub struct Readings {
    /// Specific force along drum y, m/s².
    pub fy: Vec<f64>,
    /// Specific force along drum z, m/s².
    pub fz: Vec<f64>,
    /// Rate about the drum axis, rad/s; `None` without a gyro.
    pub rate: Option<Vec<f64>>,
}

fn sign_of(s: f64) -> &'static str {
    if s < 0.0 {
        "-"
    } else {
        "+"
    }
}

/// Read the three channels the axis map names; a log without any gyro
/// channel is read without the rate (an accelerometer-only logger).
fn sensor_axes(rec: &Recording, axes: &AxisMap, log: &mut ProcessingLog) -> Result<Readings> {
    let no_gyro = !rec.channels.iter().any(|c| c.role.is_gyro());
    let out = Readings {
        fy: channel(rec, axes.y)?,
        fz: channel(rec, axes.z)?,
        rate: if no_gyro {
            None
        } else {
            Some(channel(rec, axes.alpha_rate)?)
        },
    };
    if no_gyro {
        log.warn("reconstruct", "no gyro in the log: alpha's oscillation is unavailable (the series is the accelerometer's slow tilt alone), and the frame's rotation and the lever arm cannot be removed, so y and z are those of the mount point");
    }
    log.detect(
        "reconstruct",
        format!(
            "axis map: drum y <- {}{}, drum z <- {}{}, alpha rate <- {}{} (SI)",
            sign_of(axes.y.1),
            axes.y.0.name(),
            sign_of(axes.z.1),
            axes.z.0.name(),
            sign_of(axes.alpha_rate.1),
            axes.alpha_rate.0.name()
        ),
    );
    Ok(out)
}

fn phase_name(zero_phase: bool) -> &'static str {
    if zero_phase {
        "zero-phase"
    } else {
        "causal"
    }
}

/// α's oscillation from the gyro rate: high-pass, trapezoid, high-pass
/// (the chain's first stage), gain-corrected per bin where configured.
fn alpha_oscillation(
    rate: &[f64],
    cfg: &ReconConfig,
    fs: f64,
    log: &mut ProcessingLog,
) -> Result<Vec<f64>> {
    let mut one = Chain::new(
        ChainConfig {
            method: Method::Trapezoid,
            ..cfg.chain.clone()
        },
        fs,
    )?;
    let alpha_osc = one.run(rate, 1)?.velocity;
    let alpha_osc = if cfg.correct_gain {
        correct_trapezoid_gain(&alpha_osc, fs, 1)
    } else {
        alpha_osc
    };
    log.filter(
        "reconstruct",
        format!(
            "alpha oscillation: gyro rate through high-pass (Butterworth order {}, {} Hz, {}), trapezoid, high-pass",
            cfg.chain.order,
            cfg.chain.cutoff_hz,
            phase_name(cfg.chain.zero_phase)
        ),
    );
    Ok(alpha_osc)
}

/// The specific force in the world frame (docs/model.md §7.3).
struct WorldFrame {
    /// Drum-centre acceleration, gravity removed, m/s².
    ay: Vec<f64>,
    az: Vec<f64>,
    /// The specific force with the lever arm off and gravity on.
    fwx: Vec<f64>,
    fwy: Vec<f64>,
}

/// Rotate the specific force by α to the world frame and remove the lever
/// arm `R(α)(α''·J − α'²)·r_s` (α'' by central differences of the rate)
/// and gravity.
fn world_frame(
    axes: &Readings,
    alpha_osc: &[f64],
    cfg: &ReconConfig,
    fs: f64,
    log: &mut ProcessingLog,
) -> WorldFrame {
    let n = axes.fy.len();
    let zeros = vec![0.0; n];
    let (fsx, fsy, wz) = (&axes.fy, &axes.fz, axes.rate.as_ref().unwrap_or(&zeros));
    let dt = 1.0 / fs;
    let mut wdot = vec![0.0; n];
    for i in 1..n.saturating_sub(1) {
        wdot[i] = (wz[i + 1] - wz[i - 1]) / (2.0 * dt);
    }
    let [rx, rz] = cfg.sensor_position_m;
    let (mut fwx, mut fwy, mut ay, mut az) =
        (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for i in 0..n {
        let (s, c) = alpha_osc[i].sin_cos();
        let f = [c * fsx[i] - s * fsy[i], s * fsx[i] + c * fsy[i]];
        let b = [
            -wdot[i] * rz - wz[i] * wz[i] * rx,
            wdot[i] * rx - wz[i] * wz[i] * rz,
        ];
        let lever = [c * b[0] - s * b[1], s * b[0] + c * b[1]];
        ay[i] = f[0] - lever[0];
        az[i] = f[1] - lever[1] - G;
        fwx[i] = f[0] - lever[0];
        fwy[i] = f[1] - lever[1];
    }
    if axes.rate.is_some() && (rx != 0.0 || rz != 0.0) {
        log.repair(
            "reconstruct",
            format!("removed the lever-arm terms for the sensor at ({rx}, {rz}) m on the drum"),
        );
    }
    if axes.rate.is_some() {
        log.repair("reconstruct", "rotated the specific force to the world frame by the gyro-derived alpha and removed gravity");
    } else {
        log.repair("reconstruct", "removed gravity from the specific force in the sensor's frame (no gyro to rotate it by)");
    }
    WorldFrame { ay, az, fwx, fwy }
}

/// y and z from the drum-centre acceleration by the configured chain
/// (docs/model.md §7.4), gain-corrected per bin where configured.
fn displacement(
    w: &WorldFrame,
    cfg: &ReconConfig,
    fs: f64,
    log: &mut ProcessingLog,
) -> Result<(Vec<f64>, Vec<f64>)> {
    let mut chain = Chain::new(cfg.chain.clone(), fs)?;
    let mut y = chain.run(&w.ay, 2)?.displacement;
    let mut z = chain.run(&w.az, 2)?.displacement;
    match cfg.chain.method {
        Method::Trapezoid => log.filter(
            "reconstruct",
            format!(
                "displacement by the paper's chain: high-pass (Butterworth order {}, {} Hz, {}), trapezoid, high-pass, trapezoid, high-pass",
                cfg.chain.order,
                cfg.chain.cutoff_hz,
                phase_name(cfg.chain.zero_phase)
            ),
        ),
        Method::Spectral => log.filter(
            "reconstruct",
            format!("displacement by the spectral integrator (bins below {} Hz zeroed)", cfg.chain.cutoff_hz),
        ),
    }
    if cfg.correct_gain && cfg.chain.method == Method::Trapezoid {
        y = correct_trapezoid_gain(&y, fs, 2);
        z = correct_trapezoid_gain(&z, fs, 2);
        log.filter(
            "reconstruct",
            "gain correction: each frequency bin of y and z divided by the two trapezoids' response ((x/2)/tan(x/2))^2, x = 2 pi f / fs",
        );
    }
    Ok((y, z))
}

/// Reconstruct `y, z` and the gyro's α oscillation from a recording; the
/// bias and the fused α series follow from [`measure_bias`] and
/// [`alpha_series`] once the windows are known. Returns the [`Measured`]
/// motion with `alpha` the gyro oscillation.
pub fn reconstruct(
    rec: &Recording,
    cfg: &ReconConfig,
    log: &mut ProcessingLog,
) -> Result<Measured> {
    let fs = rec.require_rate()?;
    let axes = sensor_axes(rec, &cfg.axes, log)?;
    reconstruct_readings(&rec.time, fs, &axes, cfg, log)
}

/// Reconstruct `y, z` and α's oscillation from readings along the drum's
/// axes sampled at `t` (uniform, `fs`): the chain of [`reconstruct`]
/// without the axis map, for a log's channels or a simulated sensor's.
pub fn reconstruct_readings(
    t: &[f64],
    fs: f64,
    axes: &Readings,
    cfg: &ReconConfig,
    log: &mut ProcessingLog,
) -> Result<Measured> {
    let alpha_osc = match &axes.rate {
        Some(rate) => alpha_oscillation(rate, cfg, fs, log)?,
        None => vec![0.0; t.len()],
    };
    let world = world_frame(axes, &alpha_osc, cfg, fs, log);
    let (y, z) = displacement(&world, cfg, fs, log)?;
    Ok(Measured {
        t: t.to_vec(),
        y,
        z,
        alpha: alpha_osc.clone(),
        alpha_osc,
        ay: world.ay,
        az: world.az,
        fwx: world.fwx,
        fwy: world.fwy,
        gyro: axes.rate.is_some(),
        fs,
    })
}

/// The alpha bias (docs/model.md §7.5) over the rest and steady windows (s);
/// `None`, with a warning in the log, where either window has fewer than 16
/// samples.
pub fn measure_bias(
    m: &Measured,
    rest_s: (f64, f64),
    steady_s: (f64, f64),
    log: &mut ProcessingLog,
) -> Option<Bias> {
    let (t, fs, fwx, fwy) = (&m.t, m.fs, &m.fwx, &m.fwy);
    let (r0, r1) = rest_s;
    let (s0, s1) = steady_s;
    let (rl, rh) = index_range(t, r0, r1);
    let (sl, sh) = index_range(t, s0, s1);
    if rh - rl < 16 || sh - sl < 16 {
        log.warn(
            "reconstruct",
            "the rest or steady window is too short to measure the alpha bias",
        );
        return None;
    }
    let block = (fs.round() as usize).max(8);
    // At rest there is no tone to leak: a plain mean uses every sample fully.
    let (rt, rse) = tilt_plain(fwx, fwy, rl, rh, block);
    let (st, sse) = tilt(fwx, fwy, sl, sh, block);
    let v = st - rt;
    let se = (rse.powi(2) + sse.powi(2)).sqrt();
    log.estimate(
        "reconstruct",
        format!(
            "alpha bias {v:.4e} rad (95 % interval ±{:.2e}): tilt of the Hann-weighted mean de-rotated specific force over {s0:.2}-{s1:.2} s minus at rest {r0:.2}-{r1:.2} s",
            1.96 * se
        ),
    );
    Some(Bias {
        value_rad: v,
        ci95_rad: [v - 1.96 * se, v + 1.96 * se],
        steady_tilt_rad: st,
        rest_tilt_rad: rt,
    })
}

/// The slow tilt's weight against the steady window's constant bias at
/// `t`: 1 inside the window, a raised-cosine fade to 0 over
/// [`FADE_S`] on either side.
fn steady_weight(t: f64, (s0, s1): (f64, f64)) -> f64 {
    let d = if t < s0 {
        s0 - t
    } else if t > s1 {
        t - s1
    } else {
        0.0
    };
    if d >= FADE_S {
        0.0
    } else {
        0.5 + 0.5 * (std::f64::consts::PI * d / FADE_S).cos()
    }
}

/// The fade between the low-passed tilt and the steady window's bias, s.
pub const FADE_S: f64 = 2.0;

/// α by complementary fusion: the gyro's oscillation above the chain's
/// cutoff, and below it the accelerometer's small-angle tilt relative to
/// rest, `f_x/g − sin(rest tilt)` (linear, so the 6 g tone averages out),
/// low-passed at [`COMPLEMENTARY_HZ`] (zero-phase, padded by three time
/// constants so that the log's ends do not ring into it). In the steady
/// window the drum's mean tilt is constant by definition, and its best
/// estimate is the window's bias (docs/model.md §7.5): there the slow part
/// is that constant, faded in and out over [`FADE_S`], so that the
/// low-pass's slow response to the tilt's step at the spin start and its
/// noise (400 µg/√Hz is 4e-4 rad/√Hz of tilt) do not wander through the
/// window.
fn complementary(
    m: &Measured,
    cfg: &ReconConfig,
    b: Bias,
    window: (f64, f64),
    log: &mut ProcessingLog,
) -> Result<Vec<f64>> {
    let tilt: Vec<f64> = m
        .fwx
        .iter()
        .map(|x| x / G - b.rest_tilt_rad.sin())
        .collect();
    let lp_hz = COMPLEMENTARY_HZ.min(0.4 * cfg.chain.cutoff_hz);
    let sos = crate::signal::butter(2, crate::signal::Band::Lowpass(lp_hz), m.fs)?;
    let padlen = ((3.0 * m.fs / (2.0 * std::f64::consts::PI * lp_hz)) as usize)
        .min(tilt.len().saturating_sub(2));
    let low = crate::signal::FiltFilt::new(sos, Some(padlen)).apply(&tilt)?;
    log.filter(
        "reconstruct",
        format!(
            "alpha by complementary fusion: the gyro above {} Hz, the accelerometer tilt below {lp_hz} Hz (Butterworth low-pass, order 2, zero-phase), and in the steady window its bias {:.4e} rad (faded over {FADE_S} s)",
            cfg.chain.cutoff_hz, b.value_rad
        ),
    );
    Ok(m.t
        .iter()
        .zip(&m.alpha_osc)
        .zip(&low)
        .map(|((&t, a), l)| {
            let w = steady_weight(t, window);
            a + (1.0 - w) * l + w * b.value_rad
        })
        .collect())
}

/// The α series by the configured method: the gyro oscillation, plus the
/// tilt bias over the steady window (`tilt`), or plus the accelerometer's
/// small-angle tilt below the cutoff (`complementary`).
pub fn alpha_series(
    m: &Measured,
    cfg: &ReconConfig,
    bias: Option<Bias>,
    steady_s: Option<(f64, f64)>,
    log: &mut ProcessingLog,
) -> Result<Vec<f64>> {
    let (t, alpha_osc) = (&m.t, &m.alpha_osc);
    Ok(match (cfg.alpha_method, bias, steady_s) {
        (AlphaMethod::Gyro, _, _) | (_, None, _) | (_, _, None) => alpha_osc.clone(),
        (AlphaMethod::Tilt, Some(b), Some((s0, _))) => t
            .iter()
            .zip(alpha_osc)
            .map(|(&ti, &a)| if ti >= s0 { a + b.value_rad } else { a })
            .collect(),
        (AlphaMethod::Complementary, Some(b), Some(window)) => {
            complementary(m, cfg, b, window, log)?
        }
    })
}
