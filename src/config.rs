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
