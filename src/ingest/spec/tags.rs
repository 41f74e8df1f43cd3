//! The vocabulary of tagged (long-format) logs (docs/model.md §7.1): what
//! a tag's rows hold ([`Sensor`]), how tagged rows are read
//! ([`TagOption`]) and the `[column:]tag=sensor,...` option that names the
//! tags ([`parse_tags`]). Finding and pivoting such a log is
//! `roles/tagged.rs`.

use crate::error::IngestError;

crate::error::choice! {
    /// What a tag's rows hold.
    pub enum Sensor("sensor") {
        /// The accelerometer: its rows make the time base.
        Accel = "accel" | "a" | "acc" | "accelerometer" | "acceleration" | "xl",
        /// The gyro.
        Gyro = "gyro" | "g" | "gyr" | "gyroscope" | "w",
        /// A magnetometer: kept as `other`.
        Magnetometer = "magnetometer" | "m" | "mag" | "compass",
        /// Anything else: kept as `other`.
        Other = "other",
    }
}

/// How tagged rows are read: detected (the default), not at all, or with
/// each tag's sensor given.
#[derive(Debug, Clone, Default, PartialEq)]
pub enum TagOption {
    /// Detect a tag column and read the tags by name.
    #[default]
    Detect,
    /// No tag column: read every row as one sensor's.
    Off,
    /// The tags' sensors as given (`tag=sensor,...`), optionally with the
    /// tag column's name.
    Given {
        /// The tag column's name, if given (`Sensor:A=accel,...`).
        column: Option<String>,
        /// Each tag and its sensor.
        tags: Vec<(String, Sensor)>,
    },
}

/// Parse `none`, or `[column:]tag=sensor,...` (`A=accel,G=gyro,M=mag`).
pub fn parse_tags(spec: &str) -> Result<TagOption, IngestError> {
    let err = |detail: String| IngestError::TagsSpec {
        spec: spec.to_string(),
        detail,
    };
    if spec.trim().eq_ignore_ascii_case("none") {
        return Ok(TagOption::Off);
    }
    let (column, list) = match spec.split_once(':') {
        Some((c, l)) => (Some(c.trim().to_string()), l),
        None => (None, spec),
    };
    let mut tags = Vec::new();
    for part in list.split(',').filter(|p| !p.trim().is_empty()) {
        let (tag, sensor) = part
            .split_once('=')
            .ok_or_else(|| err(format!("'{part}' is not tag=sensor")))?;
        let sensor: Sensor = sensor
            .parse()
            .map_err(|e: crate::error::ChoiceError| err(e.to_string()))?;
        let tag = tag.trim().to_string();
        if tags.iter().any(|(t, _)| *t == tag) {
            return Err(err(format!("tag '{tag}' is named twice")));
        }
        tags.push((tag, sensor));
    }
    if tags.is_empty() {
        return Err(err(
            "no tag=sensor pair; expected e.g. A=accel,G=gyro,M=magnetometer, or none".into(),
        ));
    }
    Ok(TagOption::Given { column, tags })
}
