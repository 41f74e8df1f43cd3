//! The role vocabulary: what a column holds ([`Role`], [`TimeKind`]), a
//! column with its role ([`ColumnSpec`]), how names compare
//! ([`normalize`]), and the `role=name` override of detection
//! ([`parse_column_roles`]). The names a header may use for each role are
//! matched in `roles/names.rs`; docs/model.md §7.1 gives the axes.

use serde::Serialize;

use crate::error::IngestError;

/// What a clock column measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, PartialOrd, Ord)]
#[serde(rename_all = "snake_case")]
pub enum TimeKind {
    /// The device clock in ms (`millis()`).
    Millis,
    /// The device clock in µs (`micros()`).
    Micros,
    /// PLX-DAQ's TIMER: seconds since reset, stamped on the PC.
    Timer,
    /// A clock in seconds of unknown origin (`t`, `time_s`, a headerless
    /// monotone column).
    Seconds,
    /// ISO-8601 date-times (PC clock).
    Iso,
    /// Time of day, 1 s resolution: never a sample clock on its own.
    TimeOfDay,
}

/// The role of a column.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, PartialOrd, Ord)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// Accelerometer X (drum y under the default axis map, docs/model.md
    /// §7.1).
    AccelX,
    /// Accelerometer Y (drum z under the default axis map).
    AccelY,
    /// Accelerometer Z (along the drum axis: noise and bias only, §6).
    AccelZ,
    /// Gyro X.
    GyroX,
    /// Gyro Y.
    GyroY,
    /// Gyro Z (`α'` under the default axis map).
    GyroZ,
    /// A clock of the given kind (docs/model.md §7.2).
    Time(TimeKind),
    /// The sensor's temperature, °C.
    Temperature,
    /// A numeric column with no known role; kept, not used.
    Other,
    /// A text column (status words, dates); not read.
    Text,
}

impl Role {
    /// The six MPU6050 axes in log order: AcX, AcY, AcZ, GyX, GyY, GyZ.
    pub const SENSOR_AXES: [Role; 6] = [
        Role::AccelX,
        Role::AccelY,
        Role::AccelZ,
        Role::GyroX,
        Role::GyroY,
        Role::GyroZ,
    ];

    /// Whether it is an accelerometer axis.
    pub fn is_accel(self) -> bool {
        matches!(self, Role::AccelX | Role::AccelY | Role::AccelZ)
    }
    /// Whether it is a gyro axis.
    pub fn is_gyro(self) -> bool {
        matches!(self, Role::GyroX | Role::GyroY | Role::GyroZ)
    }
    /// The role's name in reports and JSON (`accel_x`, `time_millis`, …).
    pub fn name(self) -> &'static str {
        match self {
            Role::AccelX => "accel_x",
            Role::AccelY => "accel_y",
            Role::AccelZ => "accel_z",
            Role::GyroX => "gyro_x",
            Role::GyroY => "gyro_y",
            Role::GyroZ => "gyro_z",
            Role::Time(TimeKind::Millis) => "time_millis",
            Role::Time(TimeKind::Micros) => "time_micros",
            Role::Time(TimeKind::Timer) => "time_timer",
            Role::Time(TimeKind::Seconds) => "time_seconds",
            Role::Time(TimeKind::Iso) => "time_iso",
            Role::Time(TimeKind::TimeOfDay) => "time_of_day",
            Role::Temperature => "temperature",
            Role::Other => "other",
            Role::Text => "text",
        }
    }
    /// Parse a role name as given in a column override (`ax`, `accel_x`, `gz`,
    /// `millis`, `timer`, `time`, `iso`, ...).
    pub fn parse(s: &str) -> Option<Role> {
        let n = normalize(s);
        Some(match n.as_str() {
            "ax" | "accelx" | "accx" | "acx" => Role::AccelX,
            "ay" | "accely" | "accy" | "acy" => Role::AccelY,
            "az" | "accelz" | "accz" | "acz" => Role::AccelZ,
            "gx" | "gyrox" | "gyx" => Role::GyroX,
            "gy" | "gyroy" | "gyy" => Role::GyroY,
            "gz" | "gyroz" | "gyz" => Role::GyroZ,
            "millis" | "ms" | "timemillis" => Role::Time(TimeKind::Millis),
            "micros" | "us" | "timemicros" => Role::Time(TimeKind::Micros),
            "timer" | "timetimer" => Role::Time(TimeKind::Timer),
            "time" | "t" | "seconds" | "s" | "timeseconds" => Role::Time(TimeKind::Seconds),
            "iso" | "timestamp" | "timeiso" => Role::Time(TimeKind::Iso),
            "timeofday" | "clock" => Role::Time(TimeKind::TimeOfDay),
            "temperature" | "temp" => Role::Temperature,
            "other" => Role::Other,
            _ => return None,
        })
    }
}

/// Column roles given by name, `role=name,...` (`ax=AcX,gz=GyZ,millis=ms`):
/// the override of detection.
pub fn parse_column_roles(spec: &str) -> Result<Vec<(Role, String)>, IngestError> {
    let err = |detail: String| IngestError::ColumnsSpec {
        spec: spec.to_string(),
        detail,
    };
    let mut out: Vec<(Role, String)> = Vec::new();
    for part in spec.split(',').filter(|p| !p.trim().is_empty()) {
        let (given, name) = part
            .split_once('=')
            .ok_or_else(|| err(format!("'{part}' is not role=name")))?;
        let role = Role::parse(given).ok_or_else(|| {
            err(format!(
                "unknown role '{given}'; expected ax, ay, az, gx, gy, gz, millis, micros, timer, time or iso"
            ))
        })?;
        let name = name.trim().to_string();
        // Either would leave one column or one role to whichever came last.
        if let Some((_, first)) = out.iter().find(|(r, _)| *r == role && role != Role::Other) {
            return Err(err(format!(
                "role '{}' is given twice ('{first}' and '{name}'); expected each role once",
                given.trim()
            )));
        }
        let key = normalize(&name);
        if let Some((r, _)) = out.iter().find(|(_, n)| normalize(n) == key) {
            return Err(err(format!(
                "column '{name}' is given two roles ({} and {}); expected one role a column",
                r.name(),
                role.name()
            )));
        }
        out.push((role, name));
    }
    Ok(out)
}

/// Lower case, with spaces, `_`, `-`, `.` and a trailing unit in brackets
/// removed: ` Acc_X (g)` → `accx`.
pub fn normalize(name: &str) -> String {
    let base = name.split(['(', '[']).next().unwrap_or(name);
    base.chars()
        .filter(|c| !c.is_whitespace() && !matches!(c, '_' | '-' | '.' | '/'))
        .flat_map(|c| c.to_lowercase())
        .collect()
}

/// One column of the table with its role.
#[derive(Debug, Clone)]
pub struct ColumnSpec {
    /// Field index in the table rows.
    pub index: usize,
    /// The column's name as in the header (trimmed), or `colN` without
    /// one.
    pub name: String,
    /// What the column holds.
    pub role: Role,
    /// How the role was decided.
    pub source: &'static str,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn column_roles_name_each_role_and_each_column_once() {
        let ok = parse_column_roles("ax=AcX, gz=GyZ,millis=ms,other=T1,other=T2").unwrap();
        assert_eq!(ok.len(), 5);
        assert_eq!(ok[1], (Role::GyroZ, "GyZ".to_string()));
        let msg = |spec: &str| parse_column_roles(spec).unwrap_err().to_string();
        let twice = msg("ax=AcX,accel_x=AcY");
        assert!(
            twice.contains(
                "role 'accel_x' is given twice ('AcX' and 'AcY'); expected each role once"
            ),
            "{twice}"
        );
        let both = msg("ax=AcX,gz=acx");
        assert!(
            both.contains(
                "column 'acx' is given two roles (accel_x and gyro_z); expected one role a column"
            ),
            "{both}"
        );
    }
}
