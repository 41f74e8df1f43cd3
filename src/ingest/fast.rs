//! The fast path of the text reader: the regular data region of a log,
//! read in parallel chunks straight into the column store.
//!
//! The sniffer has the dialect and, from its sample, the data's width and
//! which columns hold times. [`scan`] cuts the text into chunks at line
//! ends and runs them on the rayon pool. A line of plain numbers is parsed
//! up to its line break in one go ([`plain_line`]; on x86-64 with AVX2 a
//! line of up to 63 bytes is read from byte-class masks first, by
//! [`masked`], which leaves any line it is unsure of to `plain_line`);
//! every other line goes through the line filter ([`filter_line`]) first.
//! A data line whose fields are all plain numbers, times or empty, and that
//! is no wider than the sample's data, is *regular*: its numbers are parsed
//! by `fast-float2` (correctly rounded, so bit for bit what `str::parse`
//! gives) and written into the column store at its line's slot, with no
//! trim, no copy and no cell. Every other line (quotes, spaces around a field, text, `nan`,
//! `inf`, a row wider than the data, ...) is *irregular* and takes the
//! careful path: [`Dialect::parse`] and [`RowInfo::of`] describe it, and
//! its cells are parsed again after [`shape`](super::table::shape) has
//! chosen the rows. Either way each line's [`RowInfo`] is exactly the one
//! the careful path gives, so the header, the kept rows and every skip
//! reason are decided as before, and a cell's error names its line.
//! [`Scan::into_block`] then moves the kept rows together, in place.

use std::path::Path;

use rayon::prelude::*;

use super::table::{
    common_width, Cell, CellRef, DataBlock, DataColumn, Location, RowInfo, RowInfos, RowSet,
    EMPTY_BITS, KIND_DATETIME, KIND_TOD, KIND_VALUE,
};
use super::text::{filter_line, parse_iso, parse_time_of_day, Delim, Dialect, LineStats};

mod line_runs;
#[cfg(target_arch = "x86_64")]
mod masked;

use line_runs::LineRuns;

/// What the sample says of the data: the dialect, how many columns the
/// regular lines fill, and which of them hold times.
struct Plan {
    dialect: Dialect,
    width: usize,
    time: Vec<bool>,
    /// The delimiter byte where lines of plain numbers are parsed up to
    /// their `\n` in one go (`,`, `;` or tab, a decimal point, no time
    /// columns); else lines are found first.
    to_newline: Option<u8>,
    /// Whether such lines are read from byte-class masks first
    /// ([`masked::plain_line`]): on x86-64 where the CPU has AVX2.
    masked: bool,
}

impl Plan {
    /// The plan from the sniffer's `sample` of a text of `slots` lines and
    /// `bytes` bytes. A width whose column store would be far larger than
    /// the text (a sample unlike the rest) turns the fast path off.
    fn new(dialect: Dialect, sample: &[&str], slots: usize, bytes: usize) -> Self {
        let mut cells = Vec::new();
        let rows: Vec<(RowInfo, Vec<bool>)> = sample
            .iter()
            .map(|l| {
                dialect.parse(l, &mut cells);
                let time = cells
                    .iter()
                    .map(|c| matches!(c, Cell::TimeOfDay(_) | Cell::DateTime(_)))
                    .collect();
                (RowInfo::of(&cells), time)
            })
            .collect();
        let info: RowInfos = rows.iter().map(|r| r.0).collect();
        let mut width = common_width(&info);
        // Slots are found again from 32-bit line numbers. Digit groups
        // are read by the careful path alone.
        if width.saturating_mul(slots) > bytes.max(1 << 16)
            || slots >= u32::MAX as usize
            || dialect.marks.any_grouped()
        {
            width = 0;
        }
        let mut time = vec![false; width];
        for (_, t) in rows.iter().filter(|r| r.0.data_like()) {
            for (j, &is_time) in t.iter().enumerate().take(width) {
                time[j] |= is_time;
            }
        }
        let to_newline = match dialect.delim {
            // Not a byte that a number or a line break holds.
            Delim::Char(d @ (',' | ';' | '\t'))
                if !dialect.decimal_comma && !time.contains(&true) =>
            {
                (width > 0).then_some(d as u8)
            }
            _ => None,
        };
        Self {
            dialect,
            width,
            time,
            to_newline,
            masked: false,
        }
    }
}

/// One cell of a regular line.
#[derive(Clone, Copy)]
enum Fast {
    Empty,
    Num(f64),
    Time(u8, f64),
}

/// Where a chunk writes its regular lines: its window of each column (and
/// of each time column's kinds), one slot per line.
struct Slots<'c> {
    cols: Vec<&'c mut [f64]>,
    kinds: Vec<Option<&'c mut [u8]>>,
}

impl Slots<'_> {
    /// Store `cell` in column `j` at `slot`; `false` for a time in a
    /// column the plan has no kinds for.
    #[inline(always)]
    fn put(&mut self, j: usize, slot: usize, cell: Fast) -> bool {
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
fn is_ws(b: u8) -> bool {
    matches!(b, b' ' | b'\t' | b'\n' | 0x0B | 0x0C | b'\r')
}

/// A number as [`super::text::parse_number`] reads it, for the whole of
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
/// [`super::text::parse_number`] reads it with a decimal comma.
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
const POW10: [f64; 23] = [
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
fn plain_decimal(b: &[u8]) -> Option<(f64, usize)> {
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
fn regular(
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
/// [`filter_line`] passes whole and [`regular`] parses to the same cells;
/// `None` sends every other line there.
#[inline(always)]
fn plain_line(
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

/// What one chunk found, in line order.
#[derive(Default)]
struct Chunk<'a> {
    info: RowInfos,
    lines: LineRuns,
    careful: Vec<(usize, &'a str)>,
    stats: LineStats<'a>,
    crlf: bool,
}

/// Scan `range`, `(start, end, first)`: the lines of `text[start..end]`,
/// the first of them line `first` (1-based, slot 0 of `out`), after what
/// `c` (the findings of the lines before, if any) holds.
fn scan_chunk<'a>(
    text: &'a str,
    range: (usize, usize, usize),
    plan: &Plan,
    out: Slots<'_>,
    c: Chunk<'a>,
) -> Chunk<'a> {
    #[cfg(target_arch = "x86_64")]
    if plan.masked {
        // SAFETY: `masked` is set only where the CPU has AVX2.
        return unsafe { scan_chunk_avx2(text, range, plan, out, c) };
    }
    scan_chunk_as::<false>(text, range, plan, out, c)
}

/// [`scan_chunk`] with lines read from masks first.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn scan_chunk_avx2<'a>(
    text: &'a str,
    range: (usize, usize, usize),
    plan: &Plan,
    out: Slots<'_>,
    c: Chunk<'a>,
) -> Chunk<'a> {
    scan_chunk_as::<true>(text, range, plan, out, c)
}

/// [`masked::plain_line`] where `MASKED` (only ever in [`scan_chunk_avx2`]),
/// else `None`.
#[inline(always)]
fn masked_line<const MASKED: bool>(
    text: &[u8],
    (pos, end): (usize, usize),
    delim: u8,
    out: &mut Slots<'_>,
    slot: usize,
) -> Option<(RowInfo, usize, bool)> {
    #[cfg(target_arch = "x86_64")]
    if MASKED {
        // SAFETY: `MASKED` is true only in `scan_chunk_avx2`, called where
        // the CPU has AVX2.
        return unsafe { masked::plain_line(text, pos, end, delim, out, slot) };
    }
    let _ = (text, pos, end, delim, out, slot);
    None
}

/// [`scan_chunk`], with lines read from masks first where `MASKED`.
#[inline(always)]
fn scan_chunk_as<'a, const MASKED: bool>(
    text: &'a str,
    (start, end, first): (usize, usize, usize),
    plan: &Plan,
    mut out: Slots<'_>,
    mut c: Chunk<'a>,
) -> Chunk<'a> {
    let bytes = text.as_bytes();
    let mut cells = Vec::new();
    let (mut pos, mut n) = (start, first);
    let comma = plan.dialect.decimal_comma;
    while pos < end {
        if let Some(d) = plan.to_newline {
            let slot = n - first;
            let read = masked_line::<MASKED>(bytes, (pos, end), d, &mut out, slot)
                .or_else(|| plain_line(&bytes[pos..end], d, &mut out, slot));
            if let Some((info, len, crlf)) = read {
                c.crlf |= crlf;
                c.stats.lines += 1;
                c.info.push(info);
                c.lines.push(u32::try_from(n).unwrap_or(u32::MAX));
                pos += len + 1 + usize::from(crlf);
                n += 1;
                continue;
            }
        }
        let nl = memchr::memchr(b'\n', &bytes[pos..end]).map(|i| pos + i);
        let stop = nl.unwrap_or(end);
        let raw = &text[pos..stop];
        c.crlf |= nl.is_some() && raw.ends_with('\r');
        if let Some(l) = filter_line(raw, n, &mut c.stats) {
            let slot = n - first;
            let fast = match plan.dialect.delim {
                _ if out.cols.is_empty() => None,
                Delim::Char(d) if d.is_ascii() => {
                    let d = d as u8;
                    regular(l.as_bytes(), |b| b == d, false, comma, &mut out, slot)
                }
                Delim::Char(_) => None,
                Delim::Whitespace => regular(l.as_bytes(), is_ws, true, comma, &mut out, slot),
            };
            let info = fast.unwrap_or_else(|| {
                c.careful.push((c.info.len(), l));
                plan.dialect.parse(l, &mut cells);
                RowInfo::of(&cells)
            });
            c.info.push(info);
            c.lines.push(u32::try_from(n).unwrap_or(u32::MAX));
        }
        pos = stop + 1;
        n += 1;
    }
    c
}

/// A log's bytes, as [`read_file`] gives them.
pub(super) enum FileBytes {
    /// A large file, mapped from the page cache.
    Mapped(memmap2::Mmap),
    /// A small file, read.
    Read(Vec<u8>),
}

impl std::ops::Deref for FileBytes {
    type Target = [u8];
    fn deref(&self) -> &[u8] {
        match self {
            Self::Mapped(m) => m,
            Self::Read(v) => v,
        }
    }
}

/// Files from this size are mapped rather than read.
const MAP_BYTES: u64 = 4 << 20;

/// The bytes of the file at `path`. A large one is mapped: no copy, and
/// no fresh memory to fault in (which costs more than the parse of a
/// clean log). Its pages are mapped in as they are first read, by the
/// UTF-8 check (on the pool's threads, for a text of several of its
/// pieces), rather than all up front on one thread.
/// Like every reader that maps files (ripgrep's, polars'), this trusts
/// that no other program truncates the log while it is read.
pub(super) fn read_file(path: &Path) -> std::io::Result<FileBytes> {
    let f = std::fs::File::open(path)?;
    if f.metadata()?.len() >= MAP_BYTES {
        // SAFETY: the map is read-only and private, and lives no longer
        // than the read of the log; see above for the one assumption.
        let map = unsafe { memmap2::MmapOptions::new().map_copy_read_only(&f) };
        if let Ok(m) = map {
            return Ok(FileBytes::Mapped(m));
        }
    }
    // At most one byte past the limit, so that a pipe cannot fill memory.
    let mut v = Vec::new();
    std::io::Read::read_to_end(
        &mut std::io::Read::take(&f, super::MAX_FILE_BYTES + 1),
        &mut v,
    )?;
    Ok(FileBytes::Read(v))
}

/// Chunks of at least this many bytes go to the pool.
const MIN_CHUNK: usize = 1 << 20;

/// Chunk starts (each just after a `\n`), then the text's end.
fn chunk_bounds(b: &[u8]) -> Vec<usize> {
    let n = (b.len() / MIN_CHUNK).clamp(1, 4 * rayon::current_num_threads().max(1));
    let mut bounds = vec![0];
    for k in 1..n {
        let target = b.len() / n * k;
        let prev = bounds[bounds.len() - 1];
        if target <= prev {
            continue;
        }
        match memchr::memchr(b'\n', &b[target..]) {
            Some(i) if target + i + 1 < b.len() => bounds.push(target + i + 1),
            _ => break,
        }
    }
    bounds.push(b.len());
    bounds
}

/// `v` cut into consecutive windows of `sizes`.
fn windows<'c, T>(mut v: &'c mut [T], sizes: &[usize]) -> Vec<&'c mut [T]> {
    let mut out = Vec::with_capacity(sizes.len());
    for &s in sizes {
        let (a, b) = std::mem::take(&mut v).split_at_mut(s);
        out.push(a);
        v = b;
    }
    out
}

/// Every line of a text described, its regular data lines parsed.
pub(super) struct Scan<'a> {
    /// Each line that may hold data, described for `shape`.
    pub(super) info: RowInfos,
    /// Their 1-based line numbers.
    lines: LineRuns,
    /// The irregular ones, by index into `info`, ascending.
    careful: Vec<(usize, &'a str)>,
    /// What the line filter met.
    pub(super) stats: LineStats<'a>,
    /// Whether a line ends in `\r\n`.
    pub(super) crlf: bool,
    plan: Plan,
    /// The regular lines' cells, by column, at slot `line - 1 - lead`.
    cols: Vec<Vec<f64>>,
    kinds: Vec<Option<Vec<u8>>>,
    /// The lines before the first slot: 1 where line 1 is no data row.
    lead: usize,
}

/// Pass 2 over `text` in `dialect`, planned from the sniffer's `sample`.
pub(super) fn scan<'a>(text: &'a str, dialect: Dialect, sample: &[&str]) -> Scan<'a> {
    scan_with(text, dialect, sample, true, true)
}

/// [`scan`], with lines of plain numbers parsed up to their line break in
/// one go where `to_newline` and the plan allows (else every line is found
/// first, then filtered and parsed), and read from masks first where
/// `masked` and the CPU allows.
fn scan_with<'a>(
    text: &'a str,
    dialect: Dialect,
    sample: &[&str],
    to_newline: bool,
    masked: bool,
) -> Scan<'a> {
    let bytes = text.as_bytes();
    let bounds = chunk_bounds(bytes);
    let newlines: Vec<usize> = bounds
        .par_windows(2)
        .map(|w| memchr::memchr_iter(b'\n', &bytes[w[0]..w[1]]).count())
        .collect();
    // One slot per line: the line after the last `\n` is one too.
    let slots = newlines.iter().sum::<usize>() + 1;
    let mut plan = Plan::new(dialect, sample, slots, bytes.len());
    plan.to_newline = plan.to_newline.filter(|_| to_newline);
    #[cfg(target_arch = "x86_64")]
    {
        plan.masked = masked && plan.to_newline.is_some() && masked::available();
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = masked;
    let (bounds, newlines, head) = lead_line(text, &plan, bounds, newlines);
    let lead = usize::from(head.is_some());
    let slots = slots - lead;
    let mut cols: Vec<Vec<f64>> = (0..plan.width).map(|_| vec![0.0; slots]).collect();
    let mut kinds: Vec<Option<Vec<u8>>> = plan
        .time
        .iter()
        .map(|&t| t.then(|| vec![KIND_VALUE; slots]))
        .collect();
    let mut sizes = newlines.clone();
    if let Some(last) = sizes.last_mut() {
        *last += 1;
    }
    let mut col_w: Vec<_> = cols
        .iter_mut()
        .map(|c| windows(c, &sizes).into_iter())
        .collect();
    let mut kind_w: Vec<_> = kinds
        .iter_mut()
        .map(|k| k.as_mut().map(|k| windows(k, &sizes).into_iter()))
        .collect();
    let mut jobs = Vec::with_capacity(sizes.len());
    let mut first = 1 + lead;
    let mut head = head;
    for (k, w) in bounds.windows(2).enumerate() {
        let out = Slots {
            cols: col_w.iter_mut().filter_map(Iterator::next).collect(),
            kinds: kind_w
                .iter_mut()
                .map(|k| k.as_mut().and_then(Iterator::next))
                .collect(),
        };
        jobs.push(((w[0], w[1], first), out, head.take().unwrap_or_default()));
        first += newlines[k];
    }
    let chunks: Vec<Chunk<'a>> = if jobs.len() == 1 {
        jobs.into_iter()
            .map(|(r, out, c)| scan_chunk(text, r, &plan, out, c))
            .collect()
    } else {
        jobs.into_par_iter()
            .map(|(r, out, c)| scan_chunk(text, r, &plan, out, c))
            .collect()
    };
    drop((col_w, kind_w));
    let mut scan = merge(chunks, plan, cols, kinds);
    scan.lead = lead;
    scan
}

/// Line 1 of `text` scanned on its own where it is not a data row (a
/// header, a preamble line, an empty line): its findings, with the chunk
/// `bounds` and `newlines` from line 2 on, so that the column store's
/// slots start at line 2 and the data rows need not move up when the
/// block is made. A line that is not data-like is never kept as a data
/// row, so it needs no slot. `None` (and `bounds`, `newlines` as they
/// were) where line 1 is data-like, is the whole text, or is longer than
/// the first chunk.
fn lead_line<'a>(
    text: &'a str,
    plan: &Plan,
    mut bounds: Vec<usize>,
    mut newlines: Vec<usize>,
) -> (Vec<usize>, Vec<usize>, Option<Chunk<'a>>) {
    let bytes = text.as_bytes();
    let Some(nl) = memchr::memchr(b'\n', bytes) else {
        return (bounds, newlines, None);
    };
    let after = nl + 1;
    if plan.width == 0 || after >= bounds[1] || newlines[0] == 0 {
        return (bounds, newlines, None);
    }
    // With no columns to write into, the line takes the careful path.
    let none = Slots {
        cols: Vec::new(),
        kinds: Vec::new(),
    };
    let head = scan_chunk(text, (0, after, 1), plan, none, Chunk::default());
    if head.info.runs().any(|r| r.1.data_like()) {
        return (bounds, newlines, None);
    }
    bounds[0] = after;
    newlines[0] -= 1;
    (bounds, newlines, Some(head))
}

/// The chunks' findings as one [`Scan`]: the first chunk's vectors grow
/// to hold the others' (no second copy of the first).
fn merge<'a>(
    chunks: Vec<Chunk<'a>>,
    plan: Plan,
    cols: Vec<Vec<f64>>,
    kinds: Vec<Option<Vec<u8>>>,
) -> Scan<'a> {
    let mut chunks = chunks.into_iter();
    let mut first = chunks.next().unwrap_or_default();
    let rest: Vec<Chunk<'a>> = chunks.collect();
    for c in rest {
        let base = first.info.len();
        first
            .careful
            .extend(c.careful.into_iter().map(|(i, l)| (base + i, l)));
        first.info.append(&c.info);
        first.lines.append(&c.lines);
        first.stats.add(c.stats);
        first.crlf |= c.crlf;
    }
    Scan {
        info: first.info,
        lines: first.lines,
        careful: first.careful,
        stats: first.stats,
        crlf: first.crlf,
        plan,
        cols,
        kinds,
        lead: 0,
    }
}

impl Scan<'_> {
    /// The location and cells of line `i` (of `info`) if it took the
    /// careful path, as `shape` asks of the header candidates (which are
    /// text, and so never regular).
    pub(super) fn careful_row(&self, i: usize) -> (Location, Vec<Cell>) {
        let mut cells = Vec::new();
        match self.careful.binary_search_by_key(&i, |c| c.0) {
            Ok(k) => {
                self.plan.dialect.parse(self.careful[k].1, &mut cells);
                (Location::Line(self.lines.get(i) as usize), cells)
            }
            Err(_) => (Location::Line(0), cells),
        }
    }

    /// Pass 3: the rows `keep` (of `info`) as a [`DataBlock`] `width`
    /// wide. The regular rows are moved together where they lie (a row
    /// only ever moves up), the irregular ones parsed into their places.
    pub(super) fn into_block(self, keep: RowSet, width: usize) -> DataBlock {
        let Scan {
            info,
            lines,
            careful,
            plan,
            cols,
            kinds,
            lead,
            ..
        } = self;
        drop(info);
        let (rows, irregular) = kept_lines(keep, &lines, &careful);
        let n = rows.len();
        let mut columns: Vec<DataColumn> = cols
            .into_par_iter()
            .zip(kinds)
            .take(width)
            .map(|(v, k)| gather(v, k, (&rows, lead), &irregular))
            .collect();
        while columns.len() < width {
            columns.push(DataColumn::from_parts(
                vec![f64::from_bits(EMPTY_BITS); n],
                None,
            ));
        }
        let mut cells = Vec::new();
        for &(r, l) in &irregular {
            plan.dialect.parse(l, &mut cells);
            for (j, col) in columns.iter_mut().enumerate() {
                col.set(r, cells.get(j).map_or(CellRef::Empty, Cell::as_ref));
            }
        }
        match rows {
            KeptLines::Span { first, .. } => DataBlock::from_span(first, columns),
            KeptLines::List(locs) => DataBlock::from_lines(locs, columns),
        }
    }
}

/// The lines of the rows a block keeps.
enum KeptLines {
    /// `len` rows on consecutive lines from `first`.
    Span { first: u32, len: usize },
    /// Each row's line, ascending.
    List(Vec<u32>),
}

impl KeptLines {
    fn len(&self) -> usize {
        match self {
            Self::Span { len, .. } => *len,
            Self::List(v) => v.len(),
        }
    }
}

/// The lines of the rows `keep` (entries of `lines`), and the kept rows
/// that took the careful path (by row, ascending), found in parallel spans
/// of the rows. Rows on consecutive lines keep no list.
fn kept_lines<'a>(
    keep: RowSet,
    lines: &LineRuns,
    careful: &[(usize, &'a str)],
) -> (KeptLines, Vec<(usize, &'a str)>) {
    if let RowSet::Span(r) = &keep {
        let (a, b) = (r.start as usize, r.end as usize);
        if let Some(first) = lines.consecutive(a, b) {
            let from = careful.partition_point(|x| x.0 < a);
            let to = careful.partition_point(|x| x.0 < b);
            let irregular = careful[from..to].iter().map(|&(i, l)| (i - a, l)).collect();
            return (KeptLines::Span { first, len: b - a }, irregular);
        }
    }
    let mut keep = keep.into_list();
    const SPAN: usize = super::POOL_CHUNK;
    let irregular = keep
        .par_chunks_mut(SPAN)
        .enumerate()
        .flat_map_iter(|(c, part)| {
            let mut found = Vec::new();
            let mut ci = careful.partition_point(|x| x.0 < part[0] as usize);
            for (j, &d) in part.iter().enumerate() {
                let i = d as usize;
                while careful.get(ci).is_some_and(|x| x.0 < i) {
                    ci += 1;
                }
                if careful.get(ci).is_some_and(|x| x.0 == i) {
                    found.push((c * SPAN + j, careful[ci].1));
                }
            }
            lines.lines_of(part);
            found
        })
        .collect();
    (KeptLines::List(keep), irregular)
}

/// Column `v` (and its kinds `k`) with each kept row `r` taken from the
/// slot of its line (slot `line − 1 − lead`; no kept row lies in the
/// `lead` lines), in place (the lines ascend and a row's slot is at or
/// after it, so no slot is read after it is written; rows of consecutive
/// lines move up together, and stay where they are from slot 0); the rows
/// `irregular` (ascending) then get an empty placeholder.
fn gather(
    mut v: Vec<f64>,
    mut k: Option<Vec<u8>>,
    (rows, lead): (&KeptLines, usize),
    irregular: &[(usize, &str)],
) -> DataColumn {
    let n = rows.len();
    let consecutive = match rows {
        KeptLines::Span { first, .. } => Some(*first),
        KeptLines::List(locs) => locs
            .last()
            .filter(|&&last| (last - locs[0]) as usize + 1 == locs.len())
            .map(|_| locs[0]),
    };
    if let Some(first) = consecutive {
        debug_assert!(first as usize > lead);
        let from = first as usize - 1 - lead;
        if from > 0 {
            v.copy_within(from..from + n, 0);
            if let Some(k) = &mut k {
                k.copy_within(from..from + n, 0);
            }
        }
    } else if let KeptLines::List(locs) = rows {
        debug_assert!(locs.first().is_none_or(|&l| l as usize > lead));
        for (r, &line) in locs.iter().enumerate() {
            let slot = line as usize - 1 - lead;
            v[r] = v[slot];
            if let Some(k) = &mut k {
                k[r] = k[slot];
            }
        }
    }
    for &(r, _) in irregular {
        v[r] = f64::from_bits(EMPTY_BITS);
        if let Some(k) = &mut k {
            k[r] = KIND_VALUE;
        }
    }
    v.truncate(n);
    if let Some(k) = &mut k {
        k.truncate(n);
    }
    DataColumn::from_parts(v, k)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ingest::text::{parse_number, parse_time_of_day};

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

    /// Kept rows moved into place as a row-by-row copy moves them, for
    /// consecutive and for scattered lines, with placeholders for the
    /// irregular rows among them, with slots from line 1 and from line 2
    /// (a lead line), as a list and, where consecutive, as a span; values
    /// and kinds alike.
    #[test]
    fn gather_moves_rows_as_a_row_by_row_copy() {
        let slots: Vec<f64> = (0..40).map(|i| i as f64 * 1.5 - 7.0).collect();
        let kinds: Vec<u8> = (0..40).map(|i| (i % 3) as u8).collect();
        let all_locs: [&[u32]; 6] = [
            &[3, 4, 5, 6, 7, 8],
            &[2, 3, 4, 5],
            &[2, 3, 5, 9, 10, 30],
            &[1],
            &[2],
            &[],
        ];
        for lead in [0, 1] {
            for locs in all_locs
                .iter()
                .filter(|l| l.first().is_none_or(|&f| f > lead))
            {
                for irregular in [&[][..], &[(0usize, "x"), (2, "y")][..]] {
                    let irregular: Vec<(usize, &str)> = irregular
                        .iter()
                        .copied()
                        .filter(|x| x.0 < locs.len())
                        .collect();
                    let (mut v, mut k) = (Vec::new(), Vec::new());
                    for (r, &line) in locs.iter().enumerate() {
                        let s = (line - 1 - lead) as usize;
                        let placeholder = irregular.iter().any(|x| x.0 == r);
                        v.push(if placeholder {
                            f64::from_bits(EMPTY_BITS)
                        } else {
                            slots[s]
                        });
                        k.push(if placeholder { KIND_VALUE } else { kinds[s] });
                    }
                    let want = DataColumn::from_parts(v, Some(k));
                    let mut forms = vec![KeptLines::List(locs.to_vec())];
                    if locs.windows(2).all(|w| w[1] == w[0] + 1) && !locs.is_empty() {
                        forms.push(KeptLines::Span {
                            first: locs[0],
                            len: locs.len(),
                        });
                    }
                    for rows in &forms {
                        let got = gather(
                            slots.clone(),
                            Some(kinds.clone()),
                            (rows, lead as usize),
                            &irregular,
                        );
                        assert_eq!(got.len(), locs.len());
                        for r in 0..locs.len() {
                            assert_eq!(got.get(r), want.get(r), "{locs:?} lead {lead} row {r}");
                        }
                    }
                }
            }
        }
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

    /// A random text for [`lines_to_their_break_as_lines_found_first`]:
    /// a header, then `lines` lines of plain numbers (ending in `\n`,
    /// `\r\n`, or a delimiter before either), of assorted fields and
    /// endings, comments, blank lines, text and BOMs, split at `d`; times
    /// among the fields where `times`.
    fn random_text(
        pick: &mut impl FnMut(usize) -> usize,
        d: char,
        lines: usize,
        times: bool,
    ) -> String {
        const FIELDS: &[&str] = &[
            "0",
            "1.5",
            "-2.25",
            "+3",
            ".5",
            "7.",
            "1e3",
            "-1.5E-2",
            "12345678901234567890",
            "0.000000000000000000001",
            "",
            "-inf",
            "nan",
            "1,5",
            " 4",
            "5 ",
            "x",
            "-",
            "12:00:01",
        ];
        const ENDS: &[&str] = &["\n", "\n", "\n", "\r\n", "\r\r\n", "\r", ",\n", ";\n"];
        let d_s = d.to_string();
        let mut text = ["t", "x", "y"].join(&d_s) + "\n";
        for _ in 0..lines {
            match pick(40) {
                0 => text.push_str("# a comment\n"),
                1 => text.push('\n'),
                2 => text.push_str(&format!("time{d}value\n")),
                3 => text.push_str(&format!("\u{feff}1{d}2{d}3\n")),
                _ => {
                    let width = [3, 3, 3, 3, 2, 1, 4, 9][pick(8)];
                    let plain = pick(3) > 0;
                    let cells: Vec<String> = (0..width)
                        .map(|_| match plain {
                            true => format!("{:.*}", pick(10), (pick(1000) as f64 - 300.0) * 1.37),
                            false => FIELDS[pick(FIELDS.len() - usize::from(!times))].to_string(),
                        })
                        .collect();
                    text.push_str(&cells.join(&d_s));
                    let plain_end: String = match pick(4) {
                        0 => "\n".into(),
                        1 => "\r\n".into(),
                        2 => format!("{d}\n"),
                        _ => format!("{d}\r\n"),
                    };
                    text.push_str(if plain {
                        &plain_end
                    } else {
                        ENDS[pick(ENDS.len())]
                    });
                }
            }
        }
        text
    }

    /// Scan `a` found and stored what `b` did: the same descriptions, line
    /// numbers, careful lines, counts and stored cells of the lines that
    /// were not careful.
    fn same_scan(a: &Scan<'_>, b: &Scan<'_>, what: &str) {
        assert_eq!(a.info, b.info, "{what}");
        assert_eq!(a.lines, b.lines, "{what}");
        assert_eq!(a.careful, b.careful, "{what}");
        assert_eq!((a.stats.lines, a.crlf), (b.stats.lines, b.crlf), "{what}");
        assert_eq!(a.lead, b.lead, "{what}");
        let careful: Vec<usize> = a.careful.iter().map(|c| c.0).collect();
        for (i, line) in a.lines.to_vec().into_iter().enumerate() {
            if careful.binary_search(&i).is_ok() {
                continue;
            }
            let slot = line as usize - 1 - a.lead;
            for (ca, cb) in a.cols.iter().zip(&b.cols) {
                assert_eq!(
                    ca[slot].to_bits(),
                    cb[slot].to_bits(),
                    "{what}, line {line}"
                );
            }
        }
    }

    /// `text` scanned with lines parsed in one go, with and without the
    /// masks, and with every line found first: all alike ([`same_scan`]);
    /// whether it was parsed in one go.
    fn scans_alike(text: &str, dialect: Dialect, what: &str) -> bool {
        let sample: Vec<&str> = text.lines().take(100).collect();
        let masked = scan_with(text, dialect, &sample, true, true);
        let fused = scan_with(text, dialect, &sample, true, false);
        let found = scan_with(text, dialect, &sample, false, false);
        same_scan(&masked, &found, &format!("{what}, masked"));
        same_scan(&fused, &found, &format!("{what}, in one go"));
        #[cfg(target_arch = "x86_64")]
        assert_eq!(
            masked.plan.masked,
            masked.plan.to_newline.is_some() && masked::available(),
            "{what}"
        );
        fused.plan.to_newline.is_some()
    }

    /// Lines parsed up to their line break in one go are described,
    /// numbered and stored as when each line is found first, over random
    /// texts ([`random_text`]) in each delimiter, with a last line without
    /// a break, and one text of several chunks; a decimal comma turns the
    /// one-go parse off.
    #[test]
    fn lines_to_their_break_as_lines_found_first() {
        let mut next = crate::ingest::uniform(5);
        let mut pick = move |n: usize| (next() * n as f64) as usize;
        let mut fused = 0;
        for case in 0..60 {
            let d = [',', ';', '\t'][case % 3];
            // Times (which turn the one-go parse off) in a quarter of the cases.
            let mut text = random_text(&mut pick, d, 400, case % 4 == 0);
            if case % 2 == 1 {
                text.push_str(&format!("1{d}2{d}3"));
            }
            let dialect = Dialect {
                delim: Delim::Char(d),
                decimal_comma: false,
                marks: Default::default(),
            };
            fused += usize::from(scans_alike(&text, dialect, &format!("case {case}")));
        }
        assert!(fused >= 40, "{fused} of 60 cases parsed lines in one go");
        let big = random_text(&mut pick, ',', 250_000, false);
        assert!(big.len() > 2 * MIN_CHUNK);
        let comma = Dialect {
            delim: Delim::Char(','),
            decimal_comma: false,
            marks: Default::default(),
        };
        assert!(scans_alike(&big, comma, "several chunks"));
        let decimal_comma = Dialect {
            delim: Delim::Char(';'),
            decimal_comma: true,
            marks: Default::default(),
        };
        assert!(!scans_alike(
            &big.replace(',', ";"),
            decimal_comma,
            "decimal comma"
        ));
    }

    /// Kept rows across many of the row mapping's spans, careful ones
    /// among them (a field with a space before it, on either side of a
    /// span's edge) and skipped text rows between them (one just before a
    /// span's first row): every kept row's value lands at its place.
    #[test]
    fn careful_rows_across_spans_keep_their_places() {
        const SPAN: usize = super::super::POOL_CHUNK;
        let rows = 3 * SPAN + 1000;
        let careful = |i: usize| i % 997 == 5 || [SPAN - 1, SPAN, 2 * SPAN].contains(&i);
        let mut text = String::from("t,value\n");
        for i in 0..rows {
            if i % 1009 == 3 || i == 2 * SPAN {
                text.push_str("marker,here\n");
            }
            let t = i as f64 / 100.0;
            let space = if careful(i) { " " } else { "" };
            text.push_str(&format!("{t:.2},{space}{i}\n"));
        }
        let rec = crate::ingest::load_bytes(
            Path::new("spans.csv"),
            text.as_bytes(),
            &crate::ingest::IngestOptions::default(),
        )
        .unwrap();
        let value = rec.channel_by_name("value").unwrap();
        assert_eq!(value.data.len(), rows);
        for (i, v) in value.data.iter().enumerate() {
            assert_eq!(*v, i as f64, "row {i}");
        }
        assert_eq!(rec.time.len(), rows);
    }

    /// A clean log takes the fast path: only its header line is careful.
    #[test]
    fn a_clean_log_is_regular() {
        let mut text = String::from("t,x,when\n");
        for i in 0..5000 {
            text.push_str(&format!(
                "{},{:.9},12:00:{:02}\n",
                i as f64 / 200.0,
                (i as f64).sin(),
                i % 60
            ));
        }
        let sample: Vec<&str> = text.lines().take(400).collect();
        let dialect = Dialect {
            delim: Delim::Char(','),
            decimal_comma: false,
            marks: Default::default(),
        };
        let scan = scan(&text, dialect, &sample);
        assert_eq!(scan.info.len(), 5001);
        assert_eq!(
            scan.careful.len(),
            1,
            "{:?}",
            &scan.careful[..scan.careful.len().min(3)]
        );
    }
}
