//! Axis arithmetic: automatic ranges (linear with 5 % padding, or by
//! decades on a log axis), a usable range from any given one, the drawing
//! scale (a value or its log10), tick labels from the axis' span (no
//! round-off digits), and the cell edges and extent
//! of a grid of centres (a heat map's axes).

/// `s` without trailing zeros after a decimal point (`1.50` → `1.5`,
/// `2.00e-4` → `2e-4`).
fn trim(s: &str) -> String {
    let (mantissa, exp) = match s.find('e') {
        Some(i) => s.split_at(i),
        None => (s, ""),
    };
    let m = if mantissa.contains('.') {
        mantissa.trim_end_matches('0').trim_end_matches('.')
    } else {
        mantissa
    };
    format!("{m}{exp}")
}

/// A tick label on an axis from `lo` to `hi`, with as many digits as ticks
/// about a tenth of the span apart need and no more, so that round-off
/// (`1.73e-18` for 0) never shows: a value within a billionth of the span of
/// zero reads `0`. Plain decimals when the axis' magnitude is ordinary
/// (1e-3 to 1e5), else scientific; on a log axis, three significant digits.
pub(super) fn tick(v: f64, (lo, hi): (f64, f64), log: bool) -> String {
    if !v.is_finite() {
        return String::new();
    }
    let mag = lo.abs().max(hi.abs());
    let plain = (1e-3..1e5).contains(&mag);
    if log {
        let a = v.abs();
        return if a == 0.0 {
            "0".into()
        } else if (1e-3..1e5).contains(&a) {
            trim(&format!(
                "{:.*}",
                (2 - a.log10().floor() as i32).max(0) as usize,
                v
            ))
        } else {
            trim(&format!("{v:.2e}"))
        };
    }
    let span = (hi - lo).abs();
    let step = if span > 0.0 {
        span / 10.0
    } else {
        mag.max(1e-300)
    };
    if v.abs() <= span * 1e-9 {
        return "0".into();
    }
    let step_exp = step.log10().floor() as i32;
    if plain {
        let decimals = (1 - step_exp).clamp(0, 12) as usize;
        trim(&format!("{v:.decimals$}"))
    } else {
        let digits = (v.abs().log10().floor() as i32 - step_exp + 1).clamp(0, 6) as usize;
        trim(&format!("{v:.digits$e}"))
    }
}

/// The range of the finite values, padded by 5 % of its width (a single
/// value by 10 % of itself); (0, 1) without any.
pub(super) fn range(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo <= f64::EPSILON * hi.abs().max(1e-300) {
        let pad = if hi == 0.0 { 1.0 } else { hi.abs() * 0.1 };
        return (lo - pad, hi + pad);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

/// The automatic y range: linear with 5 % padding, or on a log axis the
/// positive values' range from at most six decades below the top to twice it.
pub(super) fn y_auto(vals: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    if !log {
        return range(vals);
    }
    let (lo, hi) = range(vals.filter(|v| *v > 0.0));
    (lo.max(hi * 1e-6).max(1e-300), hi * 2.0)
}

/// The automatic x range on a log axis: the positive values' range padded
/// by 2 % in decades.
pub(super) fn log_x_auto(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals.filter(|v| v.is_finite() && *v > 0.0) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (1.0, 10.0);
    }
    let (a, b) = (lo.log10(), hi.log10());
    let pad = if b > a { 0.02 * (b - a) } else { 0.5 };
    (10f64.powf(a - pad), 10f64.powf(b + pad))
}

/// A value on the axis' drawing scale: itself, or its log10 (NaN if not
/// positive) on a log axis.
pub(super) fn fwd(log: bool, v: f64) -> f64 {
    if !log {
        v
    } else if v > 0.0 {
        v.log10()
    } else {
        f64::NAN
    }
}

/// A value on the drawing scale back in data units.
pub(super) fn inv(log: bool, u: f64) -> f64 {
    if log {
        10f64.powf(u)
    } else {
        u
    }
}

/// A usable axis range: ascending, finite, of non-zero width, positive on a
/// log axis.
pub(super) fn sane(r: (f64, f64), log: bool) -> (f64, f64) {
    let (lo, hi) = (r.0.min(r.1), r.0.max(r.1));
    let ok = lo.is_finite() && hi.is_finite() && (!log || lo > 0.0);
    match (ok, hi > lo, log) {
        (false, _, false) => (0.0, 1.0),
        (false, _, true) => (1.0, 10.0),
        (true, true, _) => (lo, hi),
        (true, false, true) => (lo / 2.0, hi * 2.0),
        (true, false, false) => range([lo].into_iter()),
    }
}

/// Cell edges on the drawing scale from ascending centres: midpoints
/// between centres, the ends half a step out.
pub(super) fn edges(c: &[f64], log: bool) -> Vec<f64> {
    let u: Vec<f64> = c.iter().map(|&v| fwd(log, v)).collect();
    match u.len() {
        0 => Vec::new(),
        1 => vec![u[0] - 0.5, u[0] + 0.5],
        n => {
            let mut e = vec![u[0] - 0.5 * (u[1] - u[0])];
            e.extend(u.windows(2).map(|w| 0.5 * (w[0] + w[1])));
            e.push(u[n - 1] + 0.5 * (u[n - 1] - u[n - 2]));
            e
        }
    }
}

/// The extent of a heat map axis, from the first to the last cell edge.
pub(super) fn extent(c: &[f64], log: bool) -> (f64, f64) {
    let e = edges(c, log);
    let mut fin = e.iter().copied().filter(|v| v.is_finite());
    match (fin.next(), fin.next_back()) {
        (Some(a), Some(b)) if b > a => (inv(log, a), inv(log, b)),
        _ => (f64::NAN, f64::NAN),
    }
}

#[cfg(test)]
mod tests {
    use super::tick;

    /// Round-off reads 0, and no label carries more digits than the span
    /// needs.
    #[test]
    fn ticks_show_no_round_off() {
        let y = (-2.2e-4, 2.2e-4);
        assert_eq!(tick(1.73e-18, y, false), "0");
        assert_eq!(tick(-1.5e-4, y, false), "-1.5e-4");
        assert_eq!(tick(1e-4, y, false), "1e-4");
        assert_eq!(tick(0.30000000000000004, (0.0, 1.0), false), "0.3");
        assert_eq!(tick(0.25, (0.0, 2.0), false), "0.25");
        assert_eq!(tick(1e-17, (-0.5, 0.5), false), "0");
        assert_eq!(tick(300.0, (100.0, 1100.0), false), "300");
        assert_eq!(tick(-162.0, (-181.0, -161.0), false), "-162");
        assert_eq!(tick(2.5e5, (0.0, 1e6), false), "2.5e5");
        assert_eq!(tick(0.01, (1e-3, 0.02), true), "0.01");
        assert_eq!(tick(2e-5, (1e-6, 1e-3), true), "2e-5");
        assert_eq!(tick(f64::NAN, (0.0, 1.0), false), "");
    }
}
