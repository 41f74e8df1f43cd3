//! The TOML configuration (`drumval.toml`, or `--config FILE`).
//!
//! `[model]` holds Table I parameters by their symbols (`M`, `k`, `V1`,
//! `T_bias`, `gravity`, ...); keys not given keep the preset's value, and
//! `--set KEY=VALUE` overrides both. Unknown tables or keys are errors that
//! name the file and the key.

use std::path::{Path, PathBuf};

use crate::model::params::{Params, KEYS};

/// A configuration error: the file, and what is wrong where.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {detail}")]
pub struct ConfigError {
    pub path: PathBuf,
    pub detail: String,
}

/// Tables drumval knows.
pub const TABLES: &[&str] = &["sensor", "filter", "model", "analysis"];

/// A parsed configuration file.
#[derive(Debug, Clone, Default)]
pub struct Config {
    pub path: Option<PathBuf>,
    /// The `[model]` table, unparsed: applied onto a preset by [`Config::params`].
    pub model: toml::Table,
    /// The whole document, for the stages that read the other tables.
    pub doc: toml::Table,
}

impl Config {
    /// Read and check a config file.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let err = |detail: String| ConfigError {
            path: path.to_path_buf(),
            detail,
        };
        let text = std::fs::read_to_string(path).map_err(|e| err(format!("cannot read: {e}")))?;
        Self::parse(&text).map_err(err).map(|mut c| {
            c.path = Some(path.to_path_buf());
            c
        })
    }

    /// Parse config text.
    pub fn parse(text: &str) -> Result<Self, String> {
        let doc: toml::Table = text
            .parse()
            .map_err(|e: toml::de::Error| e.to_string().trim().replace('\n', " "))?;
        for (k, v) in &doc {
            if !TABLES.contains(&k.as_str()) {
                return Err(format!(
                    "unknown table or key '{k}'; expected the tables [{}]",
                    TABLES.join("], [")
                ));
            }
            if !v.is_table() {
                return Err(format!("'{k}' must be a table ([{k}])"));
            }
        }
        let model = doc
            .get("model")
            .and_then(|v| v.as_table())
            .cloned()
            .unwrap_or_default();
        let c = Config {
            path: None,
            model,
            doc,
        };
        // Check [model] now, so a bad key fails before any work.
        c.params(Params::paper())?;
        Ok(c)
    }

    /// The model parameters: `base` with the `[model]` keys applied.
    pub fn params(&self, mut base: Params) -> Result<Params, String> {
        for (k, v) in &self.model {
            let text = match v {
                toml::Value::Float(f) => f.to_string(),
                toml::Value::Integer(i) => i.to_string(),
                toml::Value::Boolean(b) => b.to_string(),
                other => {
                    return Err(format!(
                        "[model] {k} = {other}: expected a number{}",
                        if k == "gravity" { " or true/false" } else { "" }
                    ))
                }
            };
            if !KEYS.contains(&k.as_str()) {
                return Err(format!(
                    "[model] unknown key '{k}'; expected one of: {}",
                    KEYS.join(", ")
                ));
            }
            base.set(k, &text).map_err(|e| format!("[model] {e}"))?;
        }
        Ok(base)
    }

    /// The config in effect: `--config FILE`, else `./drumval.toml` if it
    /// exists, else none.
    pub fn discover(explicit: Option<&Path>) -> Result<Self, ConfigError> {
        match explicit {
            Some(p) => Self::load(p),
            None => {
                let p = Path::new("drumval.toml");
                if p.is_file() {
                    Self::load(p)
                } else {
                    Ok(Self::default())
                }
            }
        }
    }
}

/// Parameters from a preset, a config and `--set` overrides, validated.
pub fn resolve_params(
    preset: &str,
    config: &Config,
    sets: &[String],
) -> Result<Params, crate::Error> {
    let base = Params::preset(preset)?;
    let mut p = config.params(base).map_err(|detail| ConfigError {
        path: config
            .path
            .clone()
            .unwrap_or_else(|| PathBuf::from("config")),
        detail,
    })?;
    p.apply_overrides(sets)?;
    p.validate()?;
    Ok(p)
}

/// The `[sensor]`, `[filter]` and `[analysis]` tables, as typed settings.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalysisSettings {
    pub sensor_position_m: Option<[f64; 2]>,
    pub axis_map: Option<String>,
    pub accel_range_g: Option<f64>,
    pub gyro_range_dps: Option<f64>,
    pub sample_rate_hz: Option<f64>,
    pub filter_order: usize,
    pub cutoff_hz: f64,
    pub zero_phase: bool,
    pub method: String,
    pub correct_gain: bool,
    pub alpha_method: String,
    pub fit_torque: bool,
    pub rtol: f64,
}

impl Default for AnalysisSettings {
    fn default() -> Self {
        Self {
            sensor_position_m: None,
            axis_map: None,
            accel_range_g: None,
            gyro_range_dps: None,
            sample_rate_hz: None,
            filter_order: 4,
            cutoff_hz: 1.0,
            zero_phase: true,
            method: "trapezoid".into(),
            correct_gain: true,
            alpha_method: "complementary".into(),
            fit_torque: false,
            rtol: 1e-8,
        }
    }
}

fn table<'a>(doc: &'a toml::Table, name: &str) -> Option<&'a toml::Table> {
    doc.get(name).and_then(|v| v.as_table())
}

fn check_keys(t: &toml::Table, name: &str, keys: &[&str]) -> Result<(), String> {
    for k in t.keys() {
        if !keys.contains(&k.as_str()) {
            return Err(format!(
                "[{name}] unknown key '{k}'; expected one of: {}",
                keys.join(", ")
            ));
        }
    }
    Ok(())
}

fn num(t: &toml::Table, table: &str, k: &str) -> Result<Option<f64>, String> {
    match t.get(k) {
        None => Ok(None),
        Some(toml::Value::Float(f)) => Ok(Some(*f)),
        Some(toml::Value::Integer(i)) => Ok(Some(*i as f64)),
        Some(v) => Err(format!("[{table}] {k} = {v}: expected a number")),
    }
}

fn boolean(t: &toml::Table, table: &str, k: &str) -> Result<Option<bool>, String> {
    match t.get(k) {
        None => Ok(None),
        Some(toml::Value::Boolean(b)) => Ok(Some(*b)),
        Some(v) => Err(format!("[{table}] {k} = {v}: expected true or false")),
    }
}

fn string(
    t: &toml::Table,
    table: &str,
    k: &str,
    allowed: &[&str],
) -> Result<Option<String>, String> {
    match t.get(k) {
        None => Ok(None),
        Some(toml::Value::String(s)) if allowed.is_empty() || allowed.contains(&s.as_str()) => {
            Ok(Some(s.clone()))
        }
        Some(v) => Err(format!(
            "[{table}] {k} = {v}: expected {}",
            if allowed.is_empty() {
                "a string".to_string()
            } else {
                allowed.join(" or ")
            }
        )),
    }
}

impl Config {
    /// The analysis settings, checked: unknown keys and impossible values
    /// are errors naming the table and key.
    pub fn analysis(&self) -> Result<AnalysisSettings, ConfigError> {
        self.analysis_inner().map_err(|detail| ConfigError {
            path: self.path.clone().unwrap_or_else(|| PathBuf::from("config")),
            detail,
        })
    }

    fn analysis_inner(&self) -> Result<AnalysisSettings, String> {
        let mut s = AnalysisSettings::default();
        if let Some(t) = table(&self.doc, "sensor") {
            check_keys(
                t,
                "sensor",
                &[
                    "position_m",
                    "axis_map",
                    "accel_range_g",
                    "gyro_range_dps",
                    "sample_rate_hz",
                ],
            )?;
            if let Some(v) = t.get("position_m") {
                let a = v
                    .as_array()
                    .filter(|a| a.len() == 2)
                    .ok_or_else(|| format!("[sensor] position_m = {v}: expected [y, z] in m"))?;
                let f = |x: &toml::Value| x.as_float().or_else(|| x.as_integer().map(|i| i as f64));
                s.sensor_position_m = Some([
                    f(&a[0]).ok_or("[sensor] position_m: expected numbers")?,
                    f(&a[1]).ok_or("[sensor] position_m: expected numbers")?,
                ]);
            }
            s.axis_map = string(t, "sensor", "axis_map", &[])?;
            if let Some(m) = &s.axis_map {
                if crate::reconstruct::AxisMap::parse(m).is_none() {
                    return Err(format!("[sensor] axis_map = \"{m}\": expected three signed axes like \"+x,+y,+z\" (drum y, drum z from accelerometer axes; alpha rate from a gyro axis)"));
                }
            }
            s.accel_range_g = num(t, "sensor", "accel_range_g")?;
            if let Some(r) = s.accel_range_g {
                if ![2.0, 4.0, 8.0, 16.0].contains(&r) {
                    return Err(format!(
                        "[sensor] accel_range_g = {r}: expected 2, 4, 8 or 16"
                    ));
                }
            }
            s.gyro_range_dps = num(t, "sensor", "gyro_range_dps")?;
            if let Some(r) = s.gyro_range_dps {
                if ![250.0, 500.0, 1000.0, 2000.0].contains(&r) {
                    return Err(format!(
                        "[sensor] gyro_range_dps = {r}: expected 250, 500, 1000 or 2000"
                    ));
                }
            }
            s.sample_rate_hz = num(t, "sensor", "sample_rate_hz")?;
            if let Some(r) = s.sample_rate_hz {
                if !(r > 0.0 && r.is_finite()) {
                    return Err(format!(
                        "[sensor] sample_rate_hz = {r}: expected a positive rate"
                    ));
                }
            }
        }
        if let Some(t) = table(&self.doc, "filter") {
            check_keys(
                t,
                "filter",
                &["order", "cutoff_hz", "zero_phase", "method", "correct_gain"],
            )?;
            if let Some(o) = num(t, "filter", "order")? {
                if !(1.0..=10.0).contains(&o) || o.fract() != 0.0 {
                    return Err(format!(
                        "[filter] order = {o}: expected a whole number from 1 to 10"
                    ));
                }
                s.filter_order = o as usize;
            }
            if let Some(c) = num(t, "filter", "cutoff_hz")? {
                if !(c > 0.0 && c.is_finite()) {
                    return Err(format!(
                        "[filter] cutoff_hz = {c}: expected a positive frequency"
                    ));
                }
                s.cutoff_hz = c;
            }
            s.zero_phase = boolean(t, "filter", "zero_phase")?.unwrap_or(s.zero_phase);
            s.method =
                string(t, "filter", "method", &["trapezoid", "spectral"])?.unwrap_or(s.method);
            s.correct_gain = boolean(t, "filter", "correct_gain")?.unwrap_or(s.correct_gain);
        }
        if let Some(t) = table(&self.doc, "analysis") {
            check_keys(t, "analysis", &["alpha_method", "fit_torque", "rtol"])?;
            s.alpha_method = string(
                t,
                "analysis",
                "alpha_method",
                &["gyro", "tilt", "complementary"],
            )?
            .unwrap_or(s.alpha_method);
            s.fit_torque = boolean(t, "analysis", "fit_torque")?.unwrap_or(s.fit_torque);
            if let Some(r) = num(t, "analysis", "rtol")? {
                if !(r > 0.0 && r < 1.0) {
                    return Err(format!("[analysis] rtol = {r}: expected 0 < rtol < 1"));
                }
                s.rtol = r;
            }
        }
        Ok(s)
    }
}

/// The commented default configuration (`drumval config --print-default`).
pub fn default_toml() -> String {
    let p = Params::paper();
    let mut s = String::from(
        "# drumval configuration. Every key is optional; a missing key keeps the default shown.\n\
         # Found as --config FILE, or drumval.toml in the working directory.\n\n\
         [sensor]\n\
         # Mount position of the MPU6050 on the drum, [y, z] in m from the drum centre\n\
         # (the lever arm is removed for it). A sidecar's sensor_position_m is used when this is absent.\n\
         # position_m = [0.0, 0.0]\n\
         # Drum y, drum z from accelerometer axes and the alpha rate from a gyro axis, with signs (MODEL.md §6).\n\
         # axis_map = \"+x,+y,+z\"\n\
         # Full scales for raw counts; default: the sidecar's, else detected from gravity at rest.\n\
         # accel_range_g = 8\n\
         # gyro_range_dps = 250\n\
         # Sample rate for logs without a clock column.\n\
         # sample_rate_hz = 100.0\n\n\
         [filter]\n\
         # The paper's chain: high-pass, trapezoid, high-pass, trapezoid, high-pass (Butterworth).\n\
         order = 4\n\
         cutoff_hz = 1.0\n\
         zero_phase = true\n\
         # trapezoid (the paper's) or spectral (FFT, divide by j omega)\n\
         method = \"trapezoid\"\n\
         # Divide each frequency bin by the trapezoids' response ((x/2)/tan(x/2))^2: without it,\n\
         # displacement at 100 Hz reads 20 % low at the 17.55 Hz rotation (MODEL.md §7.4).\n\
         correct_gain = true\n\n\
         [analysis]\n\
         # gyro, tilt or complementary (MODEL.md §7.5)\n\
         alpha_method = \"complementary\"\n\
         # Estimate the Eq. 47 torque from the log (then the bias comparison is not independent).\n\
         fit_torque = false\n\
         # Solver tolerance of the simulation.\n\
         rtol = 1e-8\n\n\
         [model]\n\
         # Table I and the paper's Eq. 47 torque; a sidecar's torque_* keys take precedence for a run.\n",
    );
    for k in KEYS {
        let v = match p.get(k) {
            Some(f) => format!("{f:?}"),
            None => p.gravity.to_string(),
        };
        s.push_str(&format!("{k} = {v}\n"));
    }
    s
}
