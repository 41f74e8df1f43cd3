//! The sidecar `<stem>.toml` beside a log: the lab notebook of the run.
//!
//! Keys (all optional): `direction` (ccw/cw), `rpm`, `unbalance_mass_kg`,
//! `spin_start_s` (on the TIMER clock where the log has one),
//! `accel_range_g`, `gyro_range_dps`, `sensor_position_m = [y, z]`, and the
//! assumed Eq. 47 torque `torque_amp_nm`, `torque_omega_rad_s`,
//! `torque_bias_nm` (B for ccw; the run's bias is s·B).

use std::path::{Path, PathBuf};

use crate::error::ConfigError;
use crate::ingest::units::{accel_range, gyro_range};
use crate::model::Direction;

/// What a lab notebook gives for its run, each value optional: the keys a
/// sidecar and a manifest row share.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunValues {
    /// The tub direction.
    pub direction: Option<Direction>,
    /// The plateau speed, rpm.
    pub rpm: Option<f64>,
    /// The unbalance mass, kg.
    pub unbalance_mass_kg: Option<f64>,
    /// The spin start, s on the log's clock.
    pub spin_start_s: Option<f64>,
    /// The accelerometer full scale, g.
    pub accel_range_g: Option<f64>,
    /// The gyro full scale, °/s.
    pub gyro_range_dps: Option<f64>,
    /// The sensor's mount position `[y, z]`, m.
    pub sensor_position_m: Option<[f64; 2]>,
    /// Eq. 47 amplitude A, N·m.
    pub torque_amp_nm: Option<f64>,
    /// Eq. 47 frequency Ω, rad/s.
    pub torque_omega_rad_s: Option<f64>,
    /// Eq. 47 bias B for ccw, N·m.
    pub torque_bias_nm: Option<f64>,
}

/// What a sidecar says.
#[derive(Debug, Clone, Default)]
pub struct Sidecar {
    /// The file read; `None` where the log has no sidecar.
    pub path: Option<PathBuf>,
    /// Its values (`spin_start_s` is on the TIMER clock where the log has
    /// one; `torque_bias_nm` is `B` for ccw, the run's bias `s·B`).
    pub values: RunValues,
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

/// Read the sidecar beside `log`: its contents, an empty [`Sidecar`] where
/// there is none, or an error naming the file.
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

/// Parse sidecar text, or say in one line what is wrong: the TOML error, or
/// the key and what was expected. Keys drumval does not read go to
/// `unknown_keys`.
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
    let mut run = RunValues {
        rpm: num("rpm")?,
        unbalance_mass_kg: num("unbalance_mass_kg")?,
        spin_start_s: num("spin_start_s")?,
        accel_range_g: num("accel_range_g")?
            .map(|r| accel_range(r).map_err(|e| format!("accel_range_g: {e}")))
            .transpose()?,
        gyro_range_dps: num("gyro_range_dps")?
            .map(|r| gyro_range(r).map_err(|e| format!("gyro_range_dps: {e}")))
            .transpose()?,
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
        run.direction = Some(d);
    }
    if let Some(v) = doc.get("sensor_position_m") {
        let arr = v
            .as_array()
            .filter(|a| a.len() == 2)
            .ok_or_else(|| format!("sensor_position_m = {v}: expected [y, z] in m"))?;
        let f = |x: &toml::Value| {
            x.as_float()
                .or_else(|| x.as_integer().map(|i| i as f64))
                .filter(|v| v.is_finite())
        };
        match (f(&arr[0]), f(&arr[1])) {
            (Some(a), Some(b)) => {
                let p = crate::model::sensor::check_position([a, b])
                    .map_err(|e| format!("sensor_position_m = {v}: {e}"))?;
                run.sensor_position_m = Some(p)
            }
            _ => return Err(format!("sensor_position_m = {v}: expected [y, z] in m")),
        }
    }
    if let Some(r) = run.rpm {
        if r <= 0.0 {
            return Err(format!("rpm = {r}: expected a positive speed"));
        }
    }
    if let Some(m) = run.unbalance_mass_kg {
        if m < 0.0 {
            return Err(format!("unbalance_mass_kg = {m}: expected a mass ≥ 0 kg"));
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
    let unknown_keys = doc
        .keys()
        .filter(|k| !KNOWN.contains(&k.as_str()))
        .cloned()
        .collect();
    Ok(Sidecar {
        path: None,
        values: run,
        unknown_keys,
    })
}

#[cfg(test)]
mod tests {
    use super::parse;

    /// Values no drum has are refused with the key and what was expected.
    #[test]
    fn impossible_values_are_refused_by_key() {
        let cases = [
            ("rpm = -5", "rpm = -5: expected a positive speed"),
            (
                "unbalance_mass_kg = -1",
                "unbalance_mass_kg = -1: expected a mass ≥ 0 kg",
            ),
            (
                "sensor_position_m = [50, 0]",
                "sensor_position_m = [50, 0]: expected y and z within 5 m of the drum's centre, in metres",
            ),
            (
                "sensor_position_m = [0.1]",
                "sensor_position_m = [0.1]: expected [y, z] in m",
            ),
        ];
        for (text, want) in cases {
            assert_eq!(parse(text).err().as_deref(), Some(want), "{text}");
        }
        let ok = parse("unbalance_mass_kg = 0.5\nsensor_position_m = [0.1, -0.2]").unwrap();
        assert_eq!(ok.values.sensor_position_m, Some([0.1, -0.2]));
    }
}
