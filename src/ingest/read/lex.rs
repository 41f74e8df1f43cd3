//! The lexers: a number as a field writes it (a decimal point or, where
//! the dialect says so, a decimal comma; `nan` and `inf` in any case), a
//! time of day (`hh:mm:ss[.f]`, with an optional AM/PM) and an ISO-8601
//! date-time (`YYYY-MM-DD[T ]hh:mm:ss[.f][Z|±hh:mm]`, to Unix seconds by
//! the proleptic Gregorian calendar).

/// Parse a number; with `decimal_comma`, `1,5` is 1.5.
pub fn parse_number(s: &str, decimal_comma: bool) -> Option<f64> {
    let s = s.trim();
    if s.is_empty() {
        return None;
    }
    let first = s.as_bytes()[0];
    if !(first.is_ascii_digit() || matches!(first, b'-' | b'+' | b'.' | b'n' | b'N' | b'i' | b'I'))
    {
        return None;
    }
    if decimal_comma && s.contains(',') {
        return s.replace(',', ".").parse().ok();
    }
    match s.parse::<f64>() {
        Ok(v) => Some(v),
        Err(_) => {
            let l = s.to_ascii_lowercase();
            match l.as_str() {
                "nan" | "-nan" | "+nan" => Some(f64::NAN),
                "inf" | "+inf" | "infinity" | "+infinity" => Some(f64::INFINITY),
                "-inf" | "-infinity" => Some(f64::NEG_INFINITY),
                _ => None,
            }
        }
    }
}

/// Days from 1970-01-01 to a civil date (proleptic Gregorian).
fn days_from_civil(y: i64, m: i64, d: i64) -> i64 {
    let y = if m <= 2 { y - 1 } else { y };
    let era = if y >= 0 { y } else { y - 399 } / 400;
    let yoe = y - era * 400;
    let mp = (m + 9) % 12;
    let doy = (153 * mp + 2) / 5 + d - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146097 + doe - 719468
}

/// `hh:mm:ss[.fff]` to seconds since midnight.
pub fn parse_time_of_day(s: &str) -> Option<f64> {
    let s = s.trim();
    let mut parts = s.split(':');
    let h: u32 = parts.next()?.trim().parse().ok()?;
    let m: u32 = parts.next()?.parse().ok()?;
    let sec_str = parts.next().unwrap_or("0");
    if parts.next().is_some() || h > 47 || m > 59 {
        return None;
    }
    // Optional AM/PM suffix.
    let (sec_str, pm, am) = match sec_str.split_once(' ') {
        Some((a, b)) => {
            let b = b.trim().to_ascii_uppercase();
            (a, b == "PM", b == "AM")
        }
        None => (sec_str, false, false),
    };
    let sec: f64 = sec_str.replace(',', ".").parse().ok()?;
    if !(0.0..61.0).contains(&sec) {
        return None;
    }
    let mut h = h;
    if pm && h < 12 {
        h += 12;
    }
    if am && h == 12 {
        h = 0;
    }
    Some(h as f64 * 3600.0 + m as f64 * 60.0 + sec)
}

/// ISO-8601 `YYYY-MM-DD[T ]hh:mm:ss[.f][Z|±hh:mm]` to Unix seconds.
pub fn parse_iso(s: &str) -> Option<f64> {
    let s = s.trim();
    let b = s.as_bytes();
    if b.len() < 19 || b[4] != b'-' || b[7] != b'-' || !(b[10] == b'T' || b[10] == b' ') {
        return None;
    }
    let y: i64 = s.get(0..4)?.parse().ok()?;
    let mo: i64 = s.get(5..7)?.parse().ok()?;
    let d: i64 = s.get(8..10)?.parse().ok()?;
    if !(1..=12).contains(&mo) || !(1..=31).contains(&d) {
        return None;
    }
    let rest = s.get(11..)?;
    let (clock, offset) = if let Some(r) = rest.strip_suffix('Z') {
        (r, 0.0)
    } else if let Some(pos) = rest.rfind(['+', '-']) {
        let (c, o) = rest.split_at(pos);
        let sign = if o.starts_with('-') { -1.0 } else { 1.0 };
        let o = &o[1..];
        let (oh, om) = o
            .split_once(':')
            .unwrap_or((o.get(0..2)?, o.get(2..).unwrap_or("0")));
        let oh: f64 = oh.parse().ok()?;
        let om: f64 = if om.is_empty() { 0.0 } else { om.parse().ok()? };
        (c, sign * (oh * 3600.0 + om * 60.0))
    } else {
        (rest, 0.0)
    };
    let tod = parse_time_of_day(clock)?;
    Some(days_from_civil(y, mo, d) as f64 * 86400.0 + tod - offset)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_and_decimal_comma() {
        assert_eq!(parse_number(" 1.5 ", false), Some(1.5));
        assert_eq!(parse_number("1,5", true), Some(1.5));
        assert_eq!(parse_number("1,5", false), None);
        assert!(parse_number("NaN", false).unwrap().is_nan());
        assert_eq!(parse_number("abc", false), None);
    }

    #[test]
    fn iso_and_time_of_day() {
        assert_eq!(
            parse_time_of_day("19:28:02"),
            Some(19.0 * 3600.0 + 28.0 * 60.0 + 2.0)
        );
        let t = parse_iso("2024-10-31T04:06:18.171918").unwrap();
        assert!((t - 1_730_347_578.171918).abs() < 1e-6, "{t}");
        let z = parse_iso("1970-01-02T00:00:00+01:00").unwrap();
        assert_eq!(z, 86400.0 - 3600.0);
    }
}
