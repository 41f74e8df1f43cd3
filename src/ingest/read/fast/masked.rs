//! A line of plain decimals read from byte-class masks, on x86-64 with
//! AVX2: the same reading as [`super::fields::plain_line`], for lines of up to 63
//! bytes, with no byte loop deciding where a number ends.
//!
//! One or two 32-byte loads give, for every byte of the line, whether it is
//! a digit, a point, the delimiter or `\n`, as bits of four masks. The
//! fields' ends come from the delimiter mask. A field is a plain decimal
//! where its bytes after a sign are digits and at most one point, with 1 to
//! 15 digits: exactly the fields that [`super::fields::plain_decimal`] reads whole.
//! Its digits are gathered right-aligned from two 16-byte loads, one ending
//! at the field's end and one ending a byte earlier (which closes the gap
//! of the point), and folded into the integer `m` by three multiply-adds
//! of neighbours (digit pairs, then fours, then eights). The value is then
//! `m / 10^f`, as in [`super::fields::plain_decimal`]: one correctly rounded
//! division of two exact values (Clinger's fast path), so it is bit for bit
//! the same. Any other line (longer, or with an exponent, 16 or more
//! digits, a stray byte, a line break past the chunk) is left to
//! [`super::fields::plain_line`], which decides it as before.

use std::arch::x86_64::*;

use super::fields::{Fast, Slots, POW10};
use crate::ingest::table::RowInfo;

/// Whether this CPU has what [`plain_line`] needs.
pub(super) fn available() -> bool {
    std::arch::is_x86_feature_detected!("avx2")
}

/// Sixteen zero bytes, then sixteen `0xFF`: the sixteen from offset `k`
/// select the last `k` bytes of a 16-byte vector.
static TAIL: [u8; 32] = {
    let mut t = [0u8; 32];
    let mut i = 16;
    while i < 32 {
        t[i] = 0xFF;
        i += 1;
    }
    t
};

/// The bytes' classes over 64 bytes, bit `i` for byte `i`.
struct Masks {
    digit: u64,
    point: u64,
    delim: u64,
    newline: u64,
}

/// The classes of the 32 bytes at `p`.
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn classes(p: *const u8, delim: u8) -> [u32; 4] {
    let v = _mm256_loadu_si256(p.cast());
    let d = _mm256_sub_epi8(v, _mm256_set1_epi8(b'0' as i8));
    let digit = _mm256_cmpeq_epi8(_mm256_min_epu8(d, _mm256_set1_epi8(9)), d);
    let is = |b: u8| _mm256_movemask_epi8(_mm256_cmpeq_epi8(v, _mm256_set1_epi8(b as i8))) as u32;
    [
        _mm256_movemask_epi8(digit) as u32,
        is(b'.'),
        is(delim),
        is(b'\n'),
    ]
}

/// The classes of the 64 bytes at `p`; the second 32 only where the first
/// hold no `\n`.
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn masks(p: *const u8, delim: u8) -> Masks {
    let lo = classes(p, delim);
    let hi = if lo[3] == 0 {
        classes(p.add(32), delim)
    } else {
        [0; 4]
    };
    let join = |i: usize| u64::from(lo[i]) | u64::from(hi[i]) << 32;
    Masks {
        digit: join(0),
        point: join(1),
        delim: join(2),
        newline: join(3),
    }
}

/// Bits `s..e` (`s ≤ e < 64`).
#[inline(always)]
fn bits(s: usize, e: usize) -> u64 {
    ((1u64 << e) - 1) & !((1u64 << s) - 1)
}

/// The integer of the `digits` digits of `line[s..e]` with the point (if
/// any) at `dot`, and the digits after the point; `line[e - 17..e]` must
/// be readable.
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn digits_value(line: *const u8, s: usize, dot: usize, e: usize) -> (u64, usize) {
    let has = usize::from(dot < e);
    let f = e - dot - has;
    // The fraction's f digits end the first load; in the second, which
    // ends one byte earlier where there is a point, the integer part's
    // digits lie just before them.
    let w1 = _mm_loadu_si128(line.add(e - 16).cast());
    let w2 = _mm_loadu_si128(line.add(e - has - 16).cast());
    let frac = _mm_loadu_si128(TAIL.as_ptr().add(f).cast());
    let all = _mm_loadu_si128(TAIL.as_ptr().add(f + dot - s).cast());
    let joined = _mm_blendv_epi8(w2, w1, frac);
    let d = _mm_and_si128(_mm_sub_epi8(joined, _mm_set1_epi8(b'0' as i8)), all);
    // Sixteen digits, the most significant first: pairs, fours, eights.
    let two = _mm_maddubs_epi16(d, _mm_set1_epi16(0x010A));
    let four = _mm_madd_epi16(two, _mm_set1_epi32(0x0001_0064));
    let packed = _mm_packus_epi32(four, four);
    let eight = _mm_madd_epi16(packed, _mm_set1_epi32(0x0001_2710));
    let x = _mm_cvtsi128_si64(eight) as u64;
    ((x & 0xFFFF_FFFF) * 100_000_000 + (x >> 32), f)
}

/// The field `line[a..e]` as a plain decimal (see the module's notes), or
/// `None`; `m` holds the line's masks.
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn field(line: *const u8, a: usize, e: usize, m: &Masks) -> Option<f64> {
    let first = *line.add(a);
    let neg = first == b'-';
    let s = a + usize::from(neg || first == b'+');
    let span = bits(s, e);
    let points = m.point & span;
    let has = usize::from(points != 0);
    let digits = e - s - has;
    if (m.digit | m.point) & span != span || points & points.wrapping_sub(1) != 0 {
        return None;
    }
    if digits == 0 || digits > 15 {
        return None;
    }
    let dot = if has == 1 {
        points.trailing_zeros() as usize
    } else {
        e
    };
    let (int, f) = digits_value(line, s, dot, e);
    // `int` < 10^15: below 2^53, so the double holds it exactly.
    let v = int as i64 as f64 / POW10[f];
    Some(f64::from_bits(v.to_bits() | u64::from(neg) << 63))
}

/// [`super::fields::plain_line`] for the line at `pos` of `text` (its chunk ending
/// at `end`), where that line is short enough and every field a plain
/// decimal of at most 15 digits or empty; `None` leaves the line to
/// [`super::fields::plain_line`]. Cells are stored as it goes, as there.
///
/// # Safety
/// The CPU must have AVX2 ([`available`]).
#[target_feature(enable = "avx2")]
#[inline]
pub(super) unsafe fn plain_line(
    text: &[u8],
    pos: usize,
    end: usize,
    delim: u8,
    out: &mut Slots<'_>,
    slot: usize,
) -> Option<(RowInfo, usize, bool)> {
    // The masks read 64 bytes on from `pos`, a field's digits the 17
    // bytes before its end (at least `pos + 1`).
    if pos < 16 || text.len() - pos < 64 {
        return None;
    }
    let line = text.as_ptr().add(pos);
    let first = *line;
    if !(first.is_ascii_digit() || matches!(first, b'-' | b'+' | b'.')) {
        return None;
    }
    let m = masks(line, delim);
    let nl = m.newline.trailing_zeros() as usize;
    if nl >= 64 || nl >= end - pos {
        return None;
    }
    let crlf = nl > 0 && *line.add(nl - 1) == b'\r';
    let stop = nl - usize::from(crlf);
    let w0 = out.cols.len();
    let mut ends = m.delim & bits(0, stop);
    let (mut a, mut j, mut width) = (0, 0, 0);
    loop {
        let e = if ends == 0 {
            stop
        } else {
            ends.trailing_zeros() as usize
        };
        let cell = if a == e {
            Fast::Empty
        } else {
            if j >= w0 {
                return None;
            }
            width = j + 1;
            Fast::Num(field(line, a, e, &m)?)
        };
        if j < w0 {
            out.put(j, slot, cell);
        }
        j += 1;
        if ends == 0 {
            break;
        }
        ends &= ends - 1;
        a = e + 1;
    }
    for k in j..w0 {
        out.put(k, slot, Fast::Empty);
    }
    (width > 0).then(|| (RowInfo::new(width, true, false), stop, crlf))
}

#[cfg(test)]
mod tests {
    use super::super::fields::{plain_line as byte_line, Slots};
    use super::*;

    /// A field for [`random_line`]: mostly plain decimals of 0 to 17
    /// digits with the point anywhere and any sign, and the near misses.
    fn random_field(pick: &mut impl FnMut(usize) -> usize) -> String {
        const ODD: &[&str] = &[
            "", "", "-", "+", ".", "-.", "1e5", "-1.5E-2", "1.2.3", " 1", "1 ", "nan", "inf",
            "0x1F", "1,5", "\r", "1\r", "--1", "+-1", "1-", "١",
        ];
        if pick(5) == 0 {
            return ODD[pick(ODD.len())].to_string();
        }
        let digits = pick(18);
        let mut f: String = (0..digits)
            .map(|_| char::from(b'0' + pick(10) as u8))
            .collect();
        if pick(4) > 0 {
            f.insert(pick(digits + 1), '.');
        }
        match pick(4) {
            0 => format!("-{f}"),
            1 if pick(4) == 0 => format!("+{f}"),
            _ => f,
        }
    }

    /// A line of 1 to 9 fields split at `d`, with one of the endings the
    /// line reader meets (or none, for the chunk's end).
    fn random_line(pick: &mut impl FnMut(usize) -> usize, d: char) -> String {
        let n = 1 + pick(9);
        let mut line: Vec<String> = (0..n).map(|_| random_field(pick)).collect();
        if pick(6) == 0 {
            // Lengths about the masks' 32- and 64-byte edges.
            let target = [30, 31, 32, 33, 62, 63, 64, 65][pick(8)];
            let now: usize = line.iter().map(|f| f.len() + 1).sum();
            if now < target {
                line.push("7".repeat(target - now));
            }
        }
        let ending = match pick(8) {
            0 => "\r\n".to_string(),
            1 => format!("{d}\n"),
            2 => "\r\r\n".to_string(),
            3 => String::new(),
            _ => "\n".to_string(),
        };
        line.join(&d.to_string()) + &ending
    }

    /// Over random lines in each delimiter, in a text with room before and
    /// after: wherever the masked reader reads a line, the byte reader
    /// reads it alike (the result and every stored cell, bit for bit); and
    /// it reads every line of plain decimals short enough for its masks.
    #[test]
    fn masked_lines_as_the_byte_reader_reads_them() {
        assert!(available(), "the masked line reader needs AVX2");
        let mut next = crate::ingest::uniform(11);
        let mut pick = move |n: usize| (next() * n as f64) as usize;
        const W: usize = 6;
        let mut read = 0;
        for case in 0..200_000 {
            let d = [',', ';', '\t'][case % 3];
            let line = random_line(&mut pick, d);
            let text = format!("{}\n{line}\n{}", "#".repeat(40), "1,2\n".repeat(20));
            let (pos, bytes) = (41, text.as_bytes());
            // The chunk ends with the line (before the text's `\n` that
            // follows a line without an ending).
            let end = pos + line.len();
            let mut a = vec![[f64::from_bits(0x7FF4_0000_0000_0001); 1]; W];
            let mut b = a.clone();
            let mut out_a = Slots {
                cols: a.iter_mut().map(|c| &mut c[..]).collect(),
                kinds: (0..W).map(|_| None).collect(),
            };
            let mut out_b = Slots {
                cols: b.iter_mut().map(|c| &mut c[..]).collect(),
                kinds: (0..W).map(|_| None).collect(),
            };
            let byte = byte_line(&bytes[pos..end], d as u8, &mut out_a, 0);
            // SAFETY: the CPU has AVX2 (asserted above).
            let masked = unsafe { plain_line(bytes, pos, end, d as u8, &mut out_b, 0) };
            let body = line.trim_end_matches(['\n', '\r']);
            let fields_plain = body.split(d).all(|f| {
                let digits = f.bytes().filter(u8::is_ascii_digit).count();
                f.is_empty()
                    || (super::super::fields::plain_decimal(f.as_bytes()).map(|r| r.1)
                        == Some(f.len())
                        && digits <= 15)
            });
            // Read by the masks: exactly the lines of plain decimals of at
            // most 15 digits (or empty fields) whose break is within 64
            // bytes and the chunk.
            let short = line.ends_with('\n') && line.len() <= 64;
            let what = format!("case {case}: {line:?}");
            assert_eq!(
                masked.is_some(),
                byte.is_some() && fields_plain && short,
                "{what}"
            );
            if masked.is_none() {
                continue;
            }
            read += 1;
            assert_eq!(masked, byte, "{what}");
            for j in 0..W {
                assert_eq!(a[j][0].to_bits(), b[j][0].to_bits(), "{what}, column {j}");
            }
        }
        println!("masked reads {read} of 200000 lines");
        assert!(read > 20_000, "{read}");
    }
}
