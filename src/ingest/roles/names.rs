//! Column roles from header names: the usual names of each role
//! (AcX/ax/acc_x/accel_x/X, GyX/gx/gyro_x, Timer, millis, ISO timestamps,
//! time of day, temperature) in any case or spacing, after
//! [`normalize`]; a time column's unit written as a suffix (`t_s`,
//! `time_ms`, `timestamp_us`, `elapsedSec`); and the unit a header writes
//! in brackets (`AcX (g)`, `Time (ms)`).

use crate::ingest::spec::{normalize, Role, TimeKind};

/// The unit written in a header, like `AcX (g)` or `gyro_x[rad/s]`.
pub fn unit_hint(name: &str) -> Option<String> {
    let open = name.find(['(', '['])?;
    let close = name[open..].find([')', ']'])? + open;
    Some(name[open + 1..close].trim().to_ascii_lowercase())
}

/// The clock kind a header's time unit names: `ms`, `µs`, `s` and their
/// spellings.
pub(super) fn time_unit(unit: &str) -> Option<TimeKind> {
    match unit {
        "ms" | "msec" | "millis" | "millisecond" | "milliseconds" => Some(TimeKind::Millis),
        "us" | "µs" | "μs" | "usec" | "micros" | "microsecond" | "microseconds" => {
            Some(TimeKind::Micros)
        }
        "s" | "sec" | "secs" | "second" | "seconds" => Some(TimeKind::Seconds),
        _ => None,
    }
}

/// Whether `name` is one drumval knows as a column's (a clock, a sensor
/// axis, a temperature, ...).
pub(crate) fn names_a_column(name: &str) -> bool {
    role_from_name(name).is_some()
}

pub(super) fn role_from_name(name: &str) -> Option<Role> {
    let n = normalize(name);
    let axis = |s: &str| -> Option<char> {
        let c = s.chars().last()?;
        matches!(c, 'x' | 'y' | 'z').then_some(c)
    };
    let pick = |accel: bool, c: char| match (accel, c) {
        (true, 'x') => Role::AccelX,
        (true, 'y') => Role::AccelY,
        (true, _) => Role::AccelZ,
        (false, 'x') => Role::GyroX,
        (false, 'y') => Role::GyroY,
        (false, _) => Role::GyroZ,
    };
    match n.as_str() {
        "timer" => return Some(Role::Time(TimeKind::Timer)),
        "millis" | "ms" | "timems" | "millis()" | "tms" | "timemillis" | "milliseconds" => {
            return Some(Role::Time(TimeKind::Millis))
        }
        "micros" | "us" | "timeus" | "microseconds" => return Some(Role::Time(TimeKind::Micros)),
        "timestamp" | "datetime" | "iso" | "date&time" | "datetimeiso" => {
            return Some(Role::Time(TimeKind::Iso))
        }
        "time" | "clock" | "timeofday" | "hhmmss" => return Some(Role::Time(TimeKind::TimeOfDay)),
        "t" | "ts" | "times" | "seconds" | "sec" | "secs" | "elapsed" | "elapseds" => {
            return Some(Role::Time(TimeKind::Seconds))
        }
        "tmp" | "temp" | "temperature" | "tempc" => return Some(Role::Temperature),
        "x" => return Some(Role::AccelX),
        "y" => return Some(Role::AccelY),
        "z" => return Some(Role::AccelZ),
        _ => {}
    }
    if let Some(kind) = time_with_unit_suffix(&n) {
        return Some(Role::Time(kind));
    }
    let c = axis(&n)?;
    let stem = &n[..n.len() - 1];
    const ACCEL: &[&str] = &[
        "a",
        "ac",
        "acc",
        "accel",
        "acceleration",
        "accelerometer",
        "aa",
        "acce",
        "lin",
        "linacc",
    ];
    const GYRO: &[&str] = &[
        "g",
        "gy",
        "gyr",
        "gyro",
        "gyroscope",
        "w",
        "omega",
        "rate",
        "angvel",
    ];
    if ACCEL.contains(&stem) {
        Some(pick(true, c))
    } else if GYRO.contains(&stem) {
        Some(pick(false, c))
    } else {
        None
    }
}

/// The clock kind of a time column whose name ends in its unit (`n`
/// normalized: `t_s` → `ts`, `timestamp_ms` → `timestampms`): a stem
/// people give a time column, then a unit of seconds, ms or µs.
fn time_with_unit_suffix(n: &str) -> Option<TimeKind> {
    const STEMS: &[&str] = &[
        "t",
        "time",
        "timestamp",
        "ts",
        "stamp",
        "tstamp",
        "elapsed",
        "elapsedtime",
        "clock",
        "uptime",
        "logtime",
        "sampletime",
        "reltime",
        "unixtime",
        "epoch",
        "epochtime",
    ];
    const UNITS: &[(&str, TimeKind)] = &[
        ("millis", TimeKind::Millis),
        ("msec", TimeKind::Millis),
        ("ms", TimeKind::Millis),
        ("micros", TimeKind::Micros),
        ("usec", TimeKind::Micros),
        ("us", TimeKind::Micros),
        ("µs", TimeKind::Micros),
        ("μs", TimeKind::Micros),
        ("secs", TimeKind::Seconds),
        ("sec", TimeKind::Seconds),
        ("s", TimeKind::Seconds),
    ];
    UNITS.iter().find_map(|&(unit, kind)| {
        let stem = n.strip_suffix(unit)?;
        STEMS.contains(&stem).then_some(kind)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names() {
        assert_eq!(role_from_name(" AcX"), Some(Role::AccelX));
        assert_eq!(role_from_name("acc_y"), Some(Role::AccelY));
        assert_eq!(role_from_name("Accel Z (g)"), Some(Role::AccelZ));
        assert_eq!(role_from_name("GyZ"), Some(Role::GyroZ));
        assert_eq!(role_from_name("gyro_x"), Some(Role::GyroX));
        assert_eq!(role_from_name("gx"), Some(Role::GyroX));
        assert_eq!(role_from_name("X"), Some(Role::AccelX));
        assert_eq!(role_from_name("Timer"), Some(Role::Time(TimeKind::Timer)));
        assert_eq!(role_from_name("millis"), Some(Role::Time(TimeKind::Millis)));
        assert_eq!(role_from_name("Tmp"), Some(Role::Temperature));
        assert_eq!(role_from_name("motor_state"), None);
        let time = |k| Some(Role::Time(k));
        for (name, kind) in [
            ("t_s", TimeKind::Seconds),
            ("time_s", TimeKind::Seconds),
            ("ts", TimeKind::Seconds),
            ("timestamp_ms", TimeKind::Millis),
            ("time_ms", TimeKind::Millis),
            ("Time-ms", TimeKind::Millis),
            ("timeMs", TimeKind::Millis),
            ("t_us", TimeKind::Micros),
            ("timestamp_µs", TimeKind::Micros),
            ("elapsed_sec", TimeKind::Seconds),
            ("epoch_ms", TimeKind::Millis),
        ] {
            assert_eq!(role_from_name(name), time(kind), "{name}");
        }
        assert_eq!(role_from_name("gyros"), None);
        assert_eq!(role_from_name("status"), None);
        assert_eq!(unit_hint("AcX (m/s^2)").as_deref(), Some("m/s^2"));
    }
}
