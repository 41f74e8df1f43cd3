//! CSV output: [`CsvWriter`], the one buffered writer for every CSV drumval
//! writes, and its float form.
//!
//! Values are written in Rust's shortest round-trip form, the text of
//! `Display for f64` byte for byte, so every value reads back bit-identical
//! and files stay what they were. The digits come from `zmij` (Schubfach,
//! faster than std's Grisu/Dragon); `Display`'s plain
//! layout is kept (no exponent, no `.0`), and so is its rounding of an
//! exact tie between two shortest candidates (up, where zmij picks the
//! even one).

use std::io::{self, Write};

use rayon::prelude::*;

/// The buffered bytes written out at a time.
const BUF_BYTES: usize = 1 << 18;
/// Values formatted as one block on the rayon pool.
const BLOCK_VALUES: usize = 16_384;
/// Blocks formatted before they are written out, in order.
const BATCH_BLOCKS: usize = 16;

/// A CSV being written: fields are separated by commas, rows end in `\n`,
/// numbers take the shortest round-trip form.
///
/// ```
/// use drumval::output::CsvWriter;
/// let mut out = Vec::new();
/// let mut w = CsvWriter::new(&mut out);
/// w.text("t").text("x").end()?;
/// w.num(0.01).num(-2.5e-8).end()?;
/// w.finish()?;
/// assert_eq!(out, b"t,x\n0.01,-0.000000025\n");
/// # Ok::<(), std::io::Error>(())
/// ```
pub struct CsvWriter<W: Write> {
    out: W,
    buf: Vec<u8>,
    first: bool,
    digits: zmij::Buffer,
}

impl<W: Write> CsvWriter<W> {
    /// A writer into `out`.
    pub fn new(out: W) -> Self {
        Self {
            out,
            buf: Vec::with_capacity(BUF_BYTES + 4096),
            first: true,
            digits: zmij::Buffer::new(),
        }
    }

    fn sep(&mut self) {
        if !self.first {
            self.buf.push(b',');
        }
        self.first = false;
    }

    /// A text field, as given (the caller quotes it where it needs to).
    pub fn text(&mut self, s: &str) -> &mut Self {
        self.sep();
        self.buf.extend_from_slice(s.as_bytes());
        self
    }

    /// A number, in its shortest round-trip form.
    pub fn num(&mut self, v: f64) -> &mut Self {
        self.sep();
        push_f64(&mut self.buf, v, &mut self.digits);
        self
    }

    /// End the row; the buffer goes out when it is full.
    pub fn end(&mut self) -> io::Result<()> {
        self.buf.push(b'\n');
        self.first = true;
        if self.buf.len() >= BUF_BYTES {
            self.flush_buf()?;
        }
        Ok(())
    }

    fn flush_buf(&mut self) -> io::Result<()> {
        self.out.write_all(&self.buf)?;
        self.buf.clear();
        Ok(())
    }

    /// One row per index of `columns` (all of one length), one field per
    /// column. Long tables are formatted in blocks on the rayon pool and
    /// written in order.
    pub fn columns(&mut self, columns: &[&[f64]]) -> io::Result<()> {
        let n = columns.first().map_or(0, |c| c.len());
        if n * columns.len() < 2 * BLOCK_VALUES {
            for i in 0..n {
                for c in columns {
                    self.num(c[i]);
                }
                self.end()?;
            }
            return Ok(());
        }
        if !self.first {
            self.end()?;
        }
        self.flush_buf()?;
        let rows = (BLOCK_VALUES / columns.len().max(1)).max(1);
        let blocks: Vec<usize> = (0..n).step_by(rows).collect();
        let batches: Vec<&[usize]> = blocks.chunks(BATCH_BLOCKS).collect();
        let format = |bufs: &mut Vec<Vec<u8>>, batch: &[usize]| {
            bufs.par_iter_mut().zip(batch).for_each(|(buf, &start)| {
                buf.clear();
                block(buf, columns, start..n.min(start + rows));
            });
        };
        // Two sets of block buffers, reused batch after batch (fresh pages
        // cost more than the formatting on a virtual machine): one batch is
        // written out while the next is formatted on the pool.
        let mut ready: Vec<Vec<u8>> = vec![Vec::new(); BATCH_BLOCKS];
        let mut next: Vec<Vec<u8>> = vec![Vec::new(); BATCH_BLOCKS];
        format(&mut ready, batches[0]);
        for (i, batch) in batches.iter().enumerate() {
            let out = &mut self.out;
            std::thread::scope(|s| {
                if let Some(following) = batches.get(i + 1) {
                    s.spawn(|| format(&mut next, following));
                }
                ready[..batch.len()]
                    .iter()
                    .try_for_each(|b| out.write_all(b))
            })?;
            std::mem::swap(&mut ready, &mut next);
        }
        Ok(())
    }

    /// Write out what is buffered; the writer it wrote into.
    pub fn finish(mut self) -> io::Result<W> {
        self.flush_buf()?;
        Ok(self.out)
    }
}

/// Rows `rows` of `columns` as CSV text, appended to `out`.
fn block(out: &mut Vec<u8>, columns: &[&[f64]], rows: std::ops::Range<usize>) {
    out.reserve(rows.len() * columns.len() * 24);
    let mut digits = zmij::Buffer::new();
    for i in rows {
        for (j, c) in columns.iter().enumerate() {
            if j > 0 {
                out.push(b',');
            }
            push_f64(out, c[i], &mut digits);
        }
        out.push(b'\n');
    }
}

/// Append `v` as `Display for f64` writes it, from zmij's shortest digits
/// (`digits` is zmij's scratch buffer for the exponent and non-finite
/// forms).
pub(crate) fn push_f64(out: &mut Vec<u8>, v: f64, digits: &mut zmij::Buffer) {
    // zmij writes an exponent (`e-7`, `e+16`) outside 1e-5 <= |v| < 1e16,
    // where the shortest digits' decimal exponent leaves -5..=15 (zmij's
    // own choice, not Schubfach's: the Display test, with the values
    // either side of both bounds, fails if a release moves it).
    let a = v.abs();
    if a == 0.0 || (1e-5..1e16).contains(&a) {
        return push_plain(out, v);
    }
    let s = digits.format(v).as_bytes();
    if v.is_finite() {
        push_scientific(out, v, s);
    } else {
        // NaN, inf, -inf: zmij writes them as std does.
        out.extend_from_slice(s);
    }
}

/// Append `v` (zero, or 1e-5 <= |v| < 1e16, which zmij writes plain) as
/// `Display` writes it. zmij formats it straight into `out`'s spare
/// capacity, so the text is not read back from a scratch buffer (a load
/// of bytes just stored, which waits on the stores).
fn push_plain(out: &mut Vec<u8>, v: f64) {
    const SIZE: usize = std::mem::size_of::<zmij::Buffer>();
    const _: () = assert!(std::mem::align_of::<zmij::Buffer>() == 1);
    out.reserve(SIZE);
    let len = out.len();
    // SAFETY: `reserve` left `SIZE` bytes of capacity past `len`. A
    // `zmij::Buffer` is `SIZE` bytes of `MaybeUninit<u8>` at alignment 1
    // (asserted above), valid whatever they hold, so those bytes are one;
    // the reference ends with `text`, before `out` is touched again.
    let (start, mut n) = unsafe {
        let buf = &mut *out.as_mut_ptr().add(len).cast::<zmij::Buffer>();
        let text = buf.format_finite(v).as_bytes();
        (text.as_ptr(), text.len())
    };
    // SAFETY: the text lies inside those `SIZE` bytes; it is moved to
    // their start if zmij wrote it elsewhere, and only its `n` bytes past
    // `len` become part of `out`.
    unsafe {
        let dst = out.as_mut_ptr().add(len);
        if start != dst.cast_const() {
            std::ptr::copy(start, dst, n);
        }
        // `Display` drops a `.0`, which only an integer's text can end in.
        if v.trunc() == v && n >= 2 && *dst.add(n - 2) == b'.' && *dst.add(n - 1) == b'0' {
            n -= 2;
        }
        out.set_len(len + n);
    }
    round_tie_up(out, len, v);
}

/// Where the text of `v` at `out[at..]` is zmij's even choice of two
/// shortest candidates that tie exactly, the one `Display` picks: up.
#[inline]
fn round_tie_up(out: &mut [u8], at: usize, v: f64) {
    let s = &out[at..];
    // Only 16 or 17 digits can be a tie of two shortest candidates, and
    // only where `v` has no more fractional bits than `s` has digits.
    let exponent = odd_and_exponent(v).1;
    if s.len() < 16 || exponent < -(s.len() as i32) - 1 || s[s.len() - 1] % 2 != 0 {
        return;
    }
    let q = s
        .iter()
        .position(|&b| b == b'.')
        .map_or(0, |p| p as i32 + 1 - s.len() as i32);
    if exponent != q - 1 {
        return;
    }
    let mut d = [0u8; 24];
    let mut n = 0;
    for &c in s.iter().filter(|c| c.is_ascii_digit()) {
        if n > 0 || c != b'0' {
            d[n] = c;
            n += 1;
        }
    }
    if is_tie(v, &d[..n], q) {
        if let Some(last) = out.last_mut() {
            *last += 1;
        }
    }
}

/// `Display`'s plain layout of zmij's `d.ddde±X` for `v` (the sign is
/// written first, then `s` without it is laid out).
fn push_scientific(out: &mut Vec<u8>, v: f64, s: &[u8]) {
    let s = match s.split_first() {
        Some((b'-', rest)) => {
            out.push(b'-');
            rest
        }
        _ => s,
    };
    let e = s.iter().rposition(|&b| b == b'e').unwrap_or(s.len());
    let (neg, x) = s[(e + 1).min(s.len())..]
        .iter()
        .fold((false, 0i32), |(neg, x), &c| match c {
            b'-' => (true, x),
            b'0'..=b'9' => (neg, x * 10 + i32::from(c - b'0')),
            _ => (neg, x),
        });
    // One digit, then maybe a point and the rest: at most 17.
    let mut digits = [0u8; 24];
    let mut n = 0;
    for &c in s[..e].iter().filter(|c| c.is_ascii_digit()).take(24) {
        digits[n] = c;
        n += 1;
    }
    // Digits before the point.
    let point = if neg { 1 - x } else { x + 1 };
    if n >= 16 && digits[n - 1] % 2 == 0 && is_tie(v, &digits[..n], point - n as i32) {
        digits[n - 1] += 1;
    }
    let digits = &digits[..n];
    if point <= 0 {
        out.extend_from_slice(b"0.");
        zeros(out, point.unsigned_abs() as usize);
        out.extend_from_slice(digits);
    } else if point as usize >= n {
        out.extend_from_slice(digits);
        zeros(out, point as usize - n);
    } else {
        out.extend_from_slice(&digits[..point as usize]);
        out.push(b'.');
        out.extend_from_slice(&digits[point as usize..]);
    }
}

/// Append `k` zeros.
fn zeros(out: &mut Vec<u8>, mut k: usize) {
    const Z: [u8; 64] = [b'0'; 64];
    while k > 0 {
        let m = k.min(Z.len());
        out.extend_from_slice(&Z[..m]);
        k -= m;
    }
}

/// `|v|` as `odd · 2^e`: the odd part and `e` (0 and -1074 for zero).
fn odd_and_exponent(v: f64) -> (u64, i32) {
    let bits = v.to_bits() & !(1 << 63);
    let (exp, frac) = ((bits >> 52) as i32, bits & ((1 << 52) - 1));
    let (m, e) = if exp == 0 {
        (frac, -1074)
    } else {
        (frac | (1 << 52), exp - 1075)
    };
    let tz = m.trailing_zeros().min(63);
    (m >> tz, e + tz as i32)
}

/// Whether `v` lies exactly halfway between the shortest digits `digits`
/// (the last of them at `10^q`) and the next ones up, at
/// `(10·d + 5)·10^(q-1)`; std rounds such a tie up.
fn is_tie(v: f64, digits: &[u8], q: i32) -> bool {
    let (m, e) = odd_and_exponent(v);
    // (10·d + 5) is odd, so the value is odd · 5^(q-1) · 2^(q-1).
    let q = q - 1;
    if m == 0 || e != q || q.unsigned_abs() > 27 {
        return false;
    }
    let n = digits
        .iter()
        .fold(0u128, |a, &c| a * 10 + u128::from(c - b'0'))
        * 10
        + 5;
    let p5 = 5u128.pow(q.unsigned_abs());
    let m = u128::from(m);
    if q >= 0 {
        n.checked_mul(p5) == Some(m)
    } else {
        m.checked_mul(p5) == Some(n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn text(v: f64) -> String {
        let mut out = Vec::new();
        push_f64(&mut out, v, &mut zmij::Buffer::new());
        String::from_utf8(out).unwrap()
    }

    #[test]
    fn display_byte_for_byte() {
        let mut s: u64 = 0x9E3779B97F4A7C15;
        let mut specials = vec![
            0.0,
            -0.0,
            1.0,
            1e15,
            1e16,
            1e21,
            1e-7,
            5e-324,
            f64::MAX,
            f64::MIN_POSITIVE,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            0.1,
            9007199254740993.0,
            // Ties of two shortest candidates, which std rounds up.
            843.0 + 6545.0 / 16384.0,
            -(1132395413295727.0 + 0.25),
        ];
        // A few steps either side of where zmij's layout turns to an
        // exponent.
        for edge in [1e-5f64, 1e16, -1e-5, -1e16] {
            for d in -3i64..=3 {
                specials.push(f64::from_bits((edge.to_bits() as i64 + d) as u64));
            }
        }
        // Powers of two and their small odd multiples, small and large:
        // exact values with few digits, so ties in the exponent's layouts
        // (2^-25 = 2.98023223876953125e-8 has 18 digits, the last a 5).
        for k in -80..=80 {
            for m in [1.0, 3.0, 5.0, 7.0, -3.0] {
                specials.push(m * 2f64.powi(k));
            }
        }
        for i in 0..400_000u64 {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            specials.push(match i % 4 {
                0 => f64::from_bits(s),
                1 => (s >> 11) as f64 / (1u64 << 53) as f64 * 1e3,
                // Displacements, angles and their rates: 1e-14 to 1e-4.
                2 => (s >> 11) as f64 / (1u64 << 53) as f64 * 10f64.powi(-4 - (s % 11) as i32),
                // Few fractional bits: where ties live.
                _ => ((s >> 24) as f64 / 1024.0) * if s & 1 == 0 { 1.0 } else { -1e-3 },
            });
        }
        for v in specials {
            assert_eq!(text(v), format!("{v}"), "{:#x}", v.to_bits());
        }
    }

    #[test]
    fn long_tables_in_blocks_equal_row_by_row() {
        // 37 blocks: two whole batches and a part, each written while the
        // next is formatted.
        let a: Vec<f64> = (0..300_000).map(|i| i as f64 / 7.0).collect();
        let b: Vec<f64> = (0..300_000).map(|i| (i as f64).sin() * 1e-9).collect();
        let mut blocks = Vec::new();
        let mut w = CsvWriter::new(&mut blocks);
        w.text("a").text("b").end().unwrap();
        w.columns(&[&a, &b]).unwrap();
        w.finish().unwrap();
        let mut rows = String::from("a,b\n");
        for i in 0..a.len() {
            rows.push_str(&format!("{},{}\n", a[i], b[i]));
        }
        assert_eq!(String::from_utf8(blocks).unwrap(), rows);
    }
}
