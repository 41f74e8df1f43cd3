//! The MPU6050 on the drum (docs/model.md §6): the forward model that turns a
//! simulated run into what the sensor reads, for synthetic logs with known
//! truth; and the inverse that turns readings back into drum-frame signals
//! (used by reconstruction, docs/model.md §7.1).
//!
//! Mounted on the drum at body offset `r_s`, axes with the drum: sensor X ∥
//! drum y, sensor Y ∥ drum z, sensor Z ∥ +x (so gyro Z reads α'). The
//! specific force at the sensor in the world frame is
//! `f = C'' + R(α)(α''·J − α'²)·r_s + (0, g)` and the sensor reads
//! `f_s = R(−α − δ)·f`, with `δ` a small mounting tilt about x. At rest AcY
//! reads +1 g. Counts are `round(f/g·LSB)` clipped to int16, with white
//! noise (density × √(fs/2)), constant biases, and the device clock's rate
//! error, PC-side TIMER jitter and dropped rows applied by the log writer.

use serde::{Deserialize, Serialize};

use crate::sensor::{accel_lsb_per_g, gyro_lsb_per_dps, G};

/// How far from the drum's centre a sensor on the drum may be, m: the drum
/// of a washing machine or a lab centrifuge is well within it.
pub const MAX_OFFSET_M: f64 = 5.0;

/// Check a sensor mount position `[y, z]` (m from the drum's centre): what
/// was expected, for the caller to say where the position came from, when
/// it is not finite or lies more than [`MAX_OFFSET_M`] from the centre (a
/// position in mm given as m, say).
pub fn check_position(p: [f64; 2]) -> Result<[f64; 2], String> {
    if p.iter().all(|v| v.is_finite()) && p[0].hypot(p[1]) <= MAX_OFFSET_M {
        return Ok(p);
    }
    Err(format!(
        "expected y and z within {MAX_OFFSET_M} m of the drum's centre, in metres"
    ))
}

/// A small deterministic generator (SplitMix64) with normal deviates, so a
/// seed always gives the same log on every machine.
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    /// A generator started from `seed`.
    pub fn new(seed: u64) -> Self {
        Rng(seed ^ 0x9E37_79B9_7F4A_7C15)
    }
    /// The next 64 uniformly distributed bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Standard normal (Box–Muller).
    pub fn normal(&mut self) -> f64 {
        let u1 = self.uniform().max(1e-300);
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

/// The sensor's mounting, ranges and error model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorModel {
    /// Mount position on the drum `[y, z]`, m, from the drum centre.
    pub position_m: [f64; 2],
    /// Accelerometer full scale, g (2, 4, 8, 16).
    pub accel_range_g: f64,
    /// Gyro full scale, °/s (250, 500, 1000, 2000).
    pub gyro_range_dps: f64,
    /// White-noise density of the accelerometer, g/√Hz (MPU6050: 400 µg/√Hz).
    pub accel_noise_g_rthz: f64,
    /// White-noise density of the gyro, °/s/√Hz (MPU6050: 0.005).
    pub gyro_noise_dps_rthz: f64,
    /// Largest constant accelerometer bias per axis, g (drawn per run).
    pub accel_bias_g: f64,
    /// Largest constant gyro bias per axis, °/s (drawn per run).
    pub gyro_bias_dps: f64,
    /// Mounting tilt about the drum axis, rad.
    pub tilt_rad: f64,
}

impl Default for SensorModel {
    fn default() -> Self {
        Self {
            position_m: [0.0, 0.0],
            accel_range_g: 8.0,
            gyro_range_dps: 250.0,
            accel_noise_g_rthz: 400e-6,
            gyro_noise_dps_rthz: 0.005,
            accel_bias_g: 0.02,
            gyro_bias_dps: 0.5,
            tilt_rad: 0.0,
        }
    }
}

impl SensorModel {
    /// The same sensor with every error source off (noise, biases, tilt).
    pub fn ideal(mut self) -> Self {
        self.accel_noise_g_rthz = 0.0;
        self.gyro_noise_dps_rthz = 0.0;
        self.accel_bias_g = 0.0;
        self.gyro_bias_dps = 0.0;
        self.tilt_rad = 0.0;
        self
    }
}

/// Specific force at the sensor in the sensor frame, m/s², and the gyro Z
/// rate, rad/s, from the drum state `(y, z, α, y', z', α')` and its
/// accelerations `(y'', z'', α'')` (docs/model.md §6).
pub fn specific_force(
    state: &[f64; 6],
    accel: &[f64; 3],
    r_s: [f64; 2],
    tilt: f64,
) -> ([f64; 2], f64) {
    let (al, ald) = (state[2], state[5]);
    let add = accel[2];
    let (sa, ca) = al.sin_cos();
    // (α''·J − α'²)·r_s in the body frame, then R(α).
    let b = [
        -add * r_s[1] - ald * ald * r_s[0],
        add * r_s[0] - ald * ald * r_s[1],
    ];
    let w = [ca * b[0] - sa * b[1], sa * b[0] + ca * b[1]];
    let f = [accel[0] + w[0], accel[1] + w[1] + G];
    let (st, ct) = (al + tilt).sin_cos();
    ([ct * f[0] + st * f[1], -st * f[0] + ct * f[1]], ald)
}

/// Raw counts: `round(v·lsb)` clipped to int16.
pub fn to_counts(v: f64, lsb_per_unit: f64) -> i16 {
    (v * lsb_per_unit).round().clamp(-32768.0, 32767.0) as i16
}

/// One sample of the six raw channels `AcX, AcY, AcZ, GyX, GyY, GyZ`.
pub type RawSample = [i16; 6];

/// Per-run constant errors, drawn once from the generator.
#[derive(Debug, Clone, Copy)]
pub struct Biases {
    /// Accelerometer bias of axes X, Y, Z, g.
    pub accel_g: [f64; 3],
    /// Gyro bias of axes X, Y, Z, °/s.
    pub gyro_dps: [f64; 3],
}

impl Biases {
    /// Draw each axis's bias uniformly within ±`accel_bias_g` or
    /// ±`gyro_bias_dps` of the model (docs/model.md §6).
    pub fn draw(m: &SensorModel, rng: &mut Rng) -> Self {
        let mut u = |s: f64| s * (2.0 * rng.uniform() - 1.0);
        Self {
            accel_g: [u(m.accel_bias_g), u(m.accel_bias_g), u(m.accel_bias_g)],
            gyro_dps: [u(m.gyro_bias_dps), u(m.gyro_bias_dps), u(m.gyro_bias_dps)],
        }
    }
}

/// The forward model for one sample at sample rate `fs` (docs/model.md §6):
/// the raw counts of the six channels, with biases `b` and white noise from
/// `rng`.
pub fn read(
    m: &SensorModel,
    b: &Biases,
    state: &[f64; 6],
    accel: &[f64; 3],
    fs: f64,
    rng: &mut Rng,
) -> RawSample {
    let (f, gz) = specific_force(state, accel, m.position_m, m.tilt_rad);
    let sa = m.accel_noise_g_rthz * (fs / 2.0).sqrt();
    let sg = m.gyro_noise_dps_rthz * (fs / 2.0).sqrt();
    let la = accel_lsb_per_g(m.accel_range_g);
    let lg = gyro_lsb_per_dps(m.gyro_range_dps);
    let acc = [f[0] / G, f[1] / G, 0.0];
    let gyr = [0.0, 0.0, gz.to_degrees()];
    let mut out = [0i16; 6];
    for i in 0..3 {
        out[i] = to_counts(acc[i] + b.accel_g[i] + sa * rng.normal(), la);
    }
    for i in 0..3 {
        out[3 + i] = to_counts(gyr[i] + b.gyro_dps[i] + sg * rng.normal(), lg);
    }
    out
}

/// What an ideal MPU6050 on the drum reads along a simulated run: no
/// noise, no bias, no quantisation, but clipped at its full scales, so that
/// the model can be seen through the same sensor as a log
/// (docs/model.md §6).
#[derive(Debug, Clone, Default)]
pub struct Observed {
    /// Specific force along sensor X (drum y), m/s².
    pub fx: Vec<f64>,
    /// Specific force along sensor Y (drum z), m/s².
    pub fy: Vec<f64>,
    /// Rate about sensor Z (the drum axis), rad/s.
    pub gz: Vec<f64>,
    /// Samples at a full scale, over the three.
    pub clipped: usize,
}

/// The ideal sensor's readings of a run, from its states and
/// accelerations, at the mount point `position_m` with mounting tilt
/// `tilt_rad`; `accel_range_g` and `gyro_range_dps` clip where given.
pub fn observe(
    states: &[[f64; 6]],
    accel: &[[f64; 3]],
    position_m: [f64; 2],
    tilt_rad: f64,
    accel_range_g: Option<f64>,
    gyro_range_dps: Option<f64>,
) -> Observed {
    let mut o = Observed::default();
    let a_max = accel_range_g.map_or(f64::INFINITY, |r| r * G);
    let g_max = gyro_range_dps.map_or(f64::INFINITY, f64::to_radians);
    let mut clip = |v: f64, max: f64| {
        if v.abs() >= max {
            o.clipped += 1;
            v.clamp(-max, max)
        } else {
            v
        }
    };
    let (mut fx, mut fy, mut gz) = (Vec::new(), Vec::new(), Vec::new());
    for (s, a) in states.iter().zip(accel) {
        let (f, rate) = specific_force(s, a, position_m, tilt_rad);
        fx.push(clip(f[0], a_max));
        fy.push(clip(f[1], a_max));
        gz.push(clip(rate, g_max));
    }
    o.fx = fx;
    o.fy = fy;
    o.gz = gz;
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_position_is_bounded_by_its_distance_from_the_centre() {
        assert_eq!(check_position([3.0, -4.0]), Ok([3.0, -4.0]));
        // Each coordinate within 5 m, the point 6.4 m away.
        assert!(check_position([4.5, 4.5]).is_err());
        assert!(check_position([f64::NAN, 0.0]).is_err());
        assert!(check_position([0.0, f64::INFINITY]).is_err());
    }
}
