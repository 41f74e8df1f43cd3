//! The fields of a regular line: plain numbers (a plain decimal by
//! Clinger's fast path, `m / 10^f` with `m < 2^53`, else `fast-float2`),
//! decimal commas and times, each read as the careful path reads it, and
//! written into a chunk's window of the column store ([`Slots`]). A line
//! of plain numbers is read to its line break in one go ([`plain_line`]);
//! any other data line field by field ([`regular`]).

use crate::ingest::read::lex::{parse_iso, parse_time_of_day};
use crate::ingest::table::{RowInfo, EMPTY_BITS, KIND_DATETIME, KIND_TOD, KIND_VALUE};

/// One cell of a regular line.
#[derive(Clone, Copy)]
pub(super) enum Fast {
    Empty,
    Num(f64),
    Time(u8, f64),
}

/// Where a chunk writes its regular lines: its window of each column (and
/// of each time column's kinds), one slot per line.
pub(super) struct Slots<'c> {
    pub(super) cols: Vec<&'c mut [f64]>,
    pub(super) kinds: Vec<Option<&'c mut [u8]>>,
}

impl Slots<'_> {
    /// Store `cell` in column `j` at `slot`; `false` for a time in a
    /// column the plan has no kinds for.
    #[inline(always)]
    pub(super) fn put(&mut self, j: usize, slot: usize, cell: Fast) -> bool {
        let (bits, kind) = match cell {
            Fast::Empty => (EMPTY_BITS, KIND_VALUE),
            Fast::Num(v) => (v.to_bits(), KIND_VALUE),
            Fast::Time(k, v) => (v.to_bits(), k),
        };
        match &mut self.kinds[j] {
            Some(k) => k[slot] = kind,
            None if kind != KIND_VALUE => return false,
            None => {}
        }
        self.cols[j][slot] = f64::from_bits(bits);
        true
    }
}

/// Bytes that `split_whitespace` splits at, of those below 0x80.
#[inline]
pub(super) fn is_ws(b: u8) -> bool {
    matches!(b, b' ' | b'\t' | b'\n' | 0x0B | 0x0C | b'\r')
}

/// A number as [`parse_number`](crate::ingest::read::lex::parse_number) reads it, for the whole of
/// `f`, if it is finite; anything else (`nan`, `inf`, hex, ...) is left to
/// the careful path.
#[inline]
fn number(f: &[u8]) -> Option<f64> {
    match fast_float2::parse_partial::<f64, _>(f) {
        Ok((v, used)) if used == f.len() && v.is_finite() => Some(v),
        _ => None,
    }
}

/// `f` with its decimal commas read as points (`1,5` is 1.5), as
/// [`parse_number`](crate::ingest::read::lex::parse_number) reads it with a decimal comma.
fn comma_number(f: &[u8]) -> Option<f64> {
    let mut buf = [0u8; 64];
    let b = buf.get_mut(..f.len())?;
    for (o, &c) in b.iter_mut().zip(f) {
        *o = if c == b',' { b'.' } else { c };
    }
    number(b)
}

/// `h:mm:ss` or `hh:mm:ss[.f]`, the way a PLX-DAQ `TIME` column writes
/// it, read as [`parse_time_of_day`] reads it: `Some(None)` where that
/// form is out of range, `None` for any other form.
fn time_of_day(f: &[u8]) -> Option<Option<f64>> {
    let digits = |s: &[u8]| !s.is_empty() && s.iter().all(u8::is_ascii_digit);
    let colon = f
        .iter()
        .position(|&b| b == b':')
        .filter(|&c| c == 1 || c == 2)?;
    let rest = &f[colon + 1..];
    if rest.len() < 5 || rest[2] != b':' || !digits(&f[..colon]) || !digits(&rest[..2]) {
        return None;
    }
    let sec = &rest[3..];
    let (whole, frac) = sec.split_at(2);
    if !digits(whole) || !(frac.is_empty() || (frac[0] == b'.' && digits(&frac[1..]))) {
        return None;
    }
    let int = |s: &[u8]| s.iter().fold(0u32, |a, &d| a * 10 + u32::from(d - b'0'));
    let (h, m) = (int(&f[..colon]), int(&rest[..2]));
    let s = number(sec)?;
    let ok = h <= 47 && m <= 59 && (0.0..61.0).contains(&s);
    Some(ok.then_some(h as f64 * 3600.0 + m as f64 * 60.0 + s))
}

/// A field holding `:`: an ISO-8601 date-time or a time of day, as the
/// careful path types it; `None` for anything else.
fn time(f: &[u8]) -> Option<Fast> {
    // The careful path trims and unquotes a field: one that opens with a
    // digit and ends in a letter or digit has nothing to trim; ASCII only,
    // so that no Unicode space splits it there.
    let ends = f.first()?.is_ascii_digit() && f.last()?.is_ascii_alphanumeric();
    if !ends || !f.is_ascii() {
        return None;
    }
    if let Some(t) = time_of_day(f) {
        return t.map(|v| Fast::Time(KIND_TOD, v));
    }
    let s = std::str::from_utf8(f).ok()?;
    if let Some(v) = parse_iso(s) {
        return Some(Fast::Time(KIND_DATETIME, v));
    }
    parse_time_of_day(s).map(|v| Fast::Time(KIND_TOD, v))
}

/// Exact powers of ten, `POW10[i]` = 10^i: every one is an f64.
pub(super) const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// A plain decimal `[+-]digits[.digits]` at the start of `b` (a digit on
/// at least one side of the point, no exponent), and the bytes it used,
/// where its digits make an integer `m` below 2^53 and it has at most 22
/// after the point. Then `m / 10^f` is one correctly rounded division of
/// two exact values (Clinger's fast path), so the value is bit for bit
/// the one a correct parser gives; `None` leaves the field to one.
#[inline]
pub(super) fn plain_decimal(b: &[u8]) -> Option<(f64, usize)> {
    let neg = b.first() == Some(&b'-');
    let mut i = usize::from(matches!(b.first(), Some(b'-' | b'+')));
    let (mut m, mut digits, mut frac) = (0u64, 0usize, None);
    while let Some(&c) = b.get(i) {
        match c {
            b'0'..=b'9' => {
                m = m.wrapping_mul(10).wrapping_add(u64::from(c - b'0'));
                digits += 1;
            }
            b'.' if frac.is_none() => frac = Some(digits),
            _ => break,
        }
        i += 1;
    }
    let f = frac.map_or(0, |at| digits - at);
    if digits == 0 || digits > 15 || f >= POW10.len() || matches!(b.get(i), Some(b'e' | b'E')) {
        return None;
    }
    // `m` < 10^15: below 2^63, so the signed conversion (one instruction)
    // takes it whole, and below 2^53, so the double holds it exactly.
    let v = m as i64 as f64 / POW10[f];
    // The sign bit set, rather than a branch on a sign that varies from
    // row to row (the same bits as `-v`, `-0` included).
    Some((f64::from_bits(v.to_bits() | u64::from(neg) << 63), i))
}

/// The field that starts at `p` of line `b`, and where it ends (at a
/// delimiter or the end); `None` if it is not a plain number or time.
#[inline]
fn field(b: &[u8], p: usize, delim: impl Fn(u8) -> bool, comma: bool) -> Option<(Fast, usize)> {
    let first = b[p];
    if !(first.is_ascii_digit() || matches!(first, b'-' | b'+' | b'.')) {
        return None;
    }
    if let Some((v, used)) = plain_decimal(&b[p..]) {
        let e = p + used;
        if e == b.len() || delim(b[e]) {
            return Some((Fast::Num(v), e));
        }
    }
    if let Ok((v, used)) = fast_float2::parse_partial::<f64, _>(&b[p..]) {
        let e = p + used;
        if e == b.len() || delim(b[e]) {
            return v.is_finite().then_some((Fast::Num(v), e));
        }
    }
    // The field runs on past the number: a decimal comma, or a time.
    let e = b[p..]
        .iter()
        .position(|&c| delim(c))
        .map_or(b.len(), |i| p + i);
    let f = &b[p..e];
    if comma && f.contains(&b',') {
        if let Some(v) = comma_number(f) {
            return Some((Fast::Num(v), e));
        }
    }
    if f.contains(&b':') {
        return time(f).map(|c| (c, e));
    }
    None
}

/// Parse line `b` into `out` at `slot` if it is regular, and describe it;
/// `None` for the careful path. With `ws`, fields are split at runs of
/// white space (and there are no empty fields), else at `delim`.
#[inline(always)]
pub(super) fn regular(
    b: &[u8],
    delim: impl Fn(u8) -> bool + Copy,
    ws: bool,
    comma: bool,
    out: &mut Slots<'_>,
    slot: usize,
) -> Option<RowInfo> {
    let w0 = out.cols.len();
    let (mut p, mut j, mut width) = (0, 0, 0);
    loop {
        if ws {
            while p < b.len() && delim(b[p]) {
                p += 1;
            }
            if p == b.len() {
                break;
            }
        }
        let (cell, end) = if p == b.len() || delim(b[p]) {
            (Fast::Empty, p)
        } else {
            field(b, p, delim, comma)?
        };
        if !matches!(cell, Fast::Empty) {
            // A cell past the sample's width makes the row wider than
            // the plan: the careful path places it.
            if j >= w0 {
                return None;
            }
            width = j + 1;
        }
        if j < w0 && !out.put(j, slot, cell) {
            return None;
        }
        j += 1;
        if end == b.len() {
            break;
        }
        p = end + 1;
    }
    for k in j..w0 {
        out.put(k, slot, Fast::Empty);
    }
    // A row of empties only is rare and not data: the careful path says
    // what it is.
    (width > 0).then(|| RowInfo::new(width, true, false))
}

/// A plain number at the start of `b`, and the bytes it used: the plain
/// decimal where there is one, else what `fast_float2` reads, if finite.
/// [`field`] reads the same where the number ends at a delimiter or the
/// line's end, the only case [`plain_line`] keeps.
#[inline(always)]
fn plain_number(b: &[u8]) -> Option<(f64, usize)> {
    if let Some(r) = plain_decimal(b) {
        return Some(r);
    }
    match fast_float2::parse_partial::<f64, _>(b) {
        Ok((v, used)) if v.is_finite() => Some((v, used)),
        _ => None,
    }
}

/// The line at the start of `b` (the rest of a chunk) parsed up to its
/// `\n` (or `\r\n`, or the chunk's end) into `out` at `slot`, where it
/// opens like a number and every field is a plain number or empty, split
/// at `delim`: its description, the length of the line without its line
/// break, and whether that was `\r\n`. Such a line is one that
/// [`filter_line`](crate::ingest::read::lines::filter_line) passes whole and [`regular`] parses to the same cells;
/// `None` sends every other line there.
#[inline(always)]
pub(super) fn plain_line(
    b: &[u8],
    delim: u8,
    out: &mut Slots<'_>,
    slot: usize,
) -> Option<(RowInfo, usize, bool)> {
    let opens = b
        .first()
        .is_some_and(|&c| c.is_ascii_digit() || matches!(c, b'-' | b'+' | b'.'));
    if !opens {
        return None;
    }
    let w0 = out.cols.len();
    let crlf_at = |i: usize| b.get(i) == Some(&b'\r') && b.get(i + 1) == Some(&b'\n');
    let (mut p, mut j, mut width) = (0, 0, 0);
    let (end, crlf) = loop {
        let at = b.get(p).copied();
        let (cell, end) = if at.is_none() || at == Some(delim) || at == Some(b'\n') || crlf_at(p) {
            (Fast::Empty, p)
        } else {
            let (v, used) = plain_number(&b[p..])?;
            if j >= w0 {
                return None;
            }
            width = j + 1;
            (Fast::Num(v), p + used)
        };
        if j < w0 {
            out.put(j, slot, cell);
        }
        j += 1;
        match b.get(end) {
            Some(&c) if c == delim => p = end + 1,
            Some(b'\n') | None => break (end, false),
            _ if crlf_at(end) => break (end, true),
            _ => return None,
        }
    };
    for k in j..w0 {
        out.put(k, slot, Fast::Empty);
    }
    (width > 0).then(|| (RowInfo::new(width, true, false), end, crlf))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ingest::read::lex::{parse_number, parse_time_of_day};

    /// Random short fields over the float grammar's bytes (and a few
    /// others): wherever the fast path takes one as a number, the careful
    /// path's `parse_number` (`str::parse`) gives the same bits, with a
    /// decimal point and with a decimal comma.
    #[test]
    fn numbers_as_the_careful_path_reads_them() {
        const BYTES: &[u8] = b"0123456789.eE+-_x ni";
        let mut s: u64 = 7;
        let mut taken = 0;
        for _ in 0..300_000 {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let len = 1 + (s >> 60) as usize;
            let f: String = (0..len)
                .map(|i| BYTES[((s >> (4 * i % 56)) % BYTES.len() as u64) as usize] as char)
                .collect();
            for (f, comma, delim) in [(f.clone(), false, b','), (f.replace('.', ","), true, b';')] {
                if let Some((Fast::Num(v), end)) = field(f.as_bytes(), 0, |c| c == delim, comma) {
                    taken += 1;
                    assert_eq!(end, f.len(), "{f:?}");
                    let want = parse_number(&f, comma).map(f64::to_bits);
                    assert_eq!(Some(v.to_bits()), want, "{f:?}");
                }
            }
        }
        assert!(taken > 10_000, "only {taken} numbers taken");
        for t in [
            "1.",
            ".5",
            "+.5",
            "-0",
            "1e5",
            "1E-3",
            "123456789012345678901234567890",
        ] {
            assert_eq!(
                number(t.as_bytes()).map(f64::to_bits),
                parse_number(t, false).map(f64::to_bits),
                "{t}"
            );
        }
        for t in [
            "1e", "e5", ".", "-", "+", "0x1f", "1_0", "nan", "inf", "1e400",
        ] {
            assert_eq!(number(t.as_bytes()), None, "{t}");
        }
    }

    /// Decimals of every length up to 20 digits, with the point anywhere
    /// and a delimiter or the line's end after them: the digit loop gives
    /// `str::parse`'s bits and stops where the number does.
    #[test]
    fn plain_decimals_of_every_length() {
        let mut s: u64 = 11;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            s >> 33
        };
        let mut taken = 0;
        for _ in 0..200_000 {
            let len = 1 + (next() % 20) as usize;
            let mut f: String = (0..len)
                .map(|_| char::from(b'0' + (next() % 10) as u8))
                .collect();
            if next() % 4 != 0 {
                f.insert(next() as usize % (len + 1), '.');
            }
            if next() % 3 == 0 {
                f.insert(0, '-');
            }
            let tail = [",1", "", ";", "x"][(next() % 4) as usize];
            let line = format!("{f}{tail}");
            let got = plain_decimal(line.as_bytes());
            let digits = f.bytes().filter(u8::is_ascii_digit).count();
            if digits > 15 {
                assert_eq!(got, None, "{line:?}");
                continue;
            }
            let (v, used) = got.unwrap_or_else(|| panic!("{line:?} not taken"));
            taken += 1;
            assert_eq!(used, f.len(), "{line:?}");
            assert_eq!(v.to_bits(), f.parse::<f64>().unwrap().to_bits(), "{line:?}");
        }
        assert!(taken > 100_000, "only {taken} taken");
        assert_eq!(plain_decimal(b"12345678.25e3"), None);
        assert_eq!(plain_decimal(b"0.000000001"), Some((1e-9, 11)));
        // A negative zero keeps its sign, as `str::parse` gives it.
        let zero = plain_decimal(b"-0.000,").map(|(v, n)| (v.to_bits(), n));
        assert_eq!(zero, Some(((-0.0f64).to_bits(), 6)));
    }

    #[test]
    fn times_of_day_as_the_careful_path_reads_them() {
        for h in 0..50 {
            for m in [0, 9, 59, 60] {
                for sec in ["00", "59", "60.5", "61", "07.25", "5"] {
                    for t in [format!("{h}:{m:02}:{sec}"), format!("{h:02}:{m:02}:{sec}")] {
                        if let Some(fast) = time_of_day(t.as_bytes()) {
                            assert_eq!(
                                fast.map(f64::to_bits),
                                parse_time_of_day(&t).map(f64::to_bits),
                                "{t}"
                            );
                        }
                    }
                }
            }
        }
    }
}
