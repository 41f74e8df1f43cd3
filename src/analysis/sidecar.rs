//! The sidecar `<stem>.toml` beside a log: the lab notebook of the run.
//!
//! Keys (all optional): `direction` (ccw/cw), `rpm`, `unbalance_mass_kg`,
//! `spin_start_s` (on the TIMER clock where the log has one),
//! `accel_range_g`, `gyro_range_dps`, `sensor_position_m = [y, z]`, and the
//! assumed Eq. 47 torque `torque_amp_nm`, `torque_omega_rad_s`,
//! `torque_bias_nm` (B for ccw; the run's bias is s·B).

use std::path::{Path, PathBuf};

use crate::error::ConfigError;
use crate::model::Direction;

/// What a sidecar says.
#[derive(Debug, Clone, Default)]
pub struct Sidecar {
    pub path: Option<PathBuf>,
    pub direction: Option<Direction>,
    pub rpm: Option<f64>,
    pub unbalance_mass_kg: Option<f64>,
    pub spin_start_s: Option<f64>,
    pub accel_range_g: Option<f64>,
    pub gyro_range_dps: Option<f64>,
    pub sensor_position_m: Option<[f64; 2]>,
    pub torque_amp_nm: Option<f64>,
    pub torque_omega_rad_s: Option<f64>,
    pub torque_bias_nm: Option<f64>,
    /// Keys the sidecar has that drumval does not read.
    pub unknown_keys: Vec<String>,
}

/// `<dir>/<stem>.toml` for a log path.
pub fn path_for(log: &Path) -> PathBuf {
    let stem = log
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    log.with_file_name(format!("{stem}.toml"))
}

/// Read the sidecar beside `log`, if there is one.
pub fn load_for(log: &Path) -> Result<Sidecar, ConfigError> {
    let p = path_for(log);
    if !p.is_file() {
        return Ok(Sidecar::default());
    }
    let text = std::fs::read_to_string(&p).map_err(|e| ConfigError {
        path: p.clone(),
        detail: format!("cannot read: {e}"),
    })?;
    parse(&text)
        .map(|mut s| {
            s.path = Some(p.clone());
            s
        })
        .map_err(|detail| ConfigError { path: p, detail })
}

/// Parse sidecar text.
pub fn parse(text: &str) -> Result<Sidecar, String> {
    let doc: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| e.to_string().trim().replace('\n', " "))?;
    let num = |k: &str| -> Result<Option<f64>, String> {
        match doc.get(k) {
            None => Ok(None),
            Some(toml::Value::Float(f)) if f.is_finite() => Ok(Some(*f)),
            Some(toml::Value::Integer(i)) => Ok(Some(*i as f64)),
            Some(v) => Err(format!("{k} = {v}: expected a number")),
        }
    };
    let mut s = Sidecar {
        rpm: num("rpm")?,
        unbalance_mass_kg: num("unbalance_mass_kg")?,
        spin_start_s: num("spin_start_s")?,
        accel_range_g: num("accel_range_g")?,
        gyro_range_dps: num("gyro_range_dps")?,
        torque_amp_nm: num("torque_amp_nm")?,
        torque_omega_rad_s: num("torque_omega_rad_s")?,
        torque_bias_nm: num("torque_bias_nm")?,
        ..Default::default()
    };
    if let Some(v) = doc.get("direction") {
        let d = v
            .as_str()
            .and_then(|s| s.parse::<Direction>().ok())
            .ok_or_else(|| format!("direction = {v}: expected \"ccw\" or \"cw\""))?;
        s.direction = Some(d);
    }
    if let Some(v) = doc.get("sensor_position_m") {
        let arr = v
            .as_array()
            .filter(|a| a.len() == 2)
            .ok_or_else(|| format!("sensor_position_m = {v}: expected [y, z] in m"))?;
        let f = |x: &toml::Value| x.as_float().or_else(|| x.as_integer().map(|i| i as f64));
        match (f(&arr[0]), f(&arr[1])) {
            (Some(a), Some(b)) => s.sensor_position_m = Some([a, b]),
            _ => return Err(format!("sensor_position_m = {v}: expected [y, z] in m")),
        }
    }
    if let Some(r) = s.rpm {
        if r <= 0.0 {
            return Err(format!("rpm = {r}: expected a positive speed"));
        }
    }
    const KNOWN: &[&str] = &[
        "direction",
        "rpm",
        "unbalance_mass_kg",
        "spin_start_s",
        "accel_range_g",
        "gyro_range_dps",
        "sensor_position_m",
        "torque_amp_nm",
        "torque_omega_rad_s",
        "torque_bias_nm",
    ];
    s.unknown_keys = doc
        .keys()
        .filter(|k| !KNOWN.contains(&k.as_str()))
        .cloned()
        .collect();
    Ok(s)
}
