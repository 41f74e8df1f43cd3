//! Bytes to text: UTF-8 with or without a BOM (checked on the pool's
//! threads in pieces for a large text), UTF-16 "Unicode text" from Excel,
//! or lossy UTF-8 where the bytes are not valid; and line ends of a
//! carriage return alone read as `\n`.

use std::borrow::Cow;

use crate::processing::ProcessingLog;

/// Decode bytes to text, noting what was done.
pub(super) fn decode<'a>(
    bytes: &'a [u8],
    notes: &mut Vec<String>,
    log: &mut ProcessingLog,
) -> Cow<'a, str> {
    if bytes.starts_with(&[0xFF, 0xFE]) || bytes.starts_with(&[0xFE, 0xFF]) {
        let le = bytes[0] == 0xFF;
        let units: Vec<u16> = bytes[2..]
            .chunks_exact(2)
            .map(|c| {
                if le {
                    u16::from_le_bytes([c[0], c[1]])
                } else {
                    u16::from_be_bytes([c[0], c[1]])
                }
            })
            .collect();
        let s = String::from_utf16_lossy(&units);
        let enc = if le { "UTF-16LE" } else { "UTF-16BE" };
        notes.push(enc.into());
        log.repair(
            "ingest",
            format!("decoded {enc} text (an Excel \"Unicode text\" export)"),
        );
        return Cow::Owned(s);
    }
    let body = if bytes.starts_with(&[0xEF, 0xBB, 0xBF]) {
        notes.push("UTF-8 with BOM".into());
        &bytes[3..]
    } else {
        bytes
    };
    match utf8(body) {
        Ok(s) => Cow::Borrowed(s),
        Err(e) => {
            log.warn(
                "ingest",
                format!(
                    "the file is not valid UTF-8 (first bad byte at offset {}); undecodable bytes were replaced",
                    e.valid_up_to()
                ),
            );
            notes.push("lossy UTF-8".into());
            String::from_utf8_lossy(body)
        }
    }
}

/// A text whose lines end in a carriage return alone (Excel for Mac's
/// "CSV (Macintosh)", classic Mac OS) with its line ends as `\n`: the same
/// length, so every line keeps its number.
pub(super) fn carriage_returns_as_line_ends<'a>(
    text: Cow<'a, str>,
    notes: &mut Vec<String>,
    log: &mut ProcessingLog,
) -> Cow<'a, str> {
    let b = text.as_bytes();
    if memchr::memchr(b'\n', b).is_some() || memchr::memchr(b'\r', b).is_none() {
        return text;
    }
    notes.push("CR line ends".into());
    log.repair(
        "ingest",
        "the lines end in a carriage return alone (a classic Mac text export): read as line ends",
    );
    Cow::Owned(text.replace('\r', "\n"))
}

/// The smallest text whose UTF-8 check is split across the pool.
const PAR_UTF8_BYTES: usize = 4 << 20;

/// `std::str::from_utf8(bytes)`, checked on the pool's threads in pieces
/// for a large text; a mapped file's pages are then also first read, and
/// mapped in, on every thread. Each piece starts at a character's first
/// byte; a text is valid UTF-8 exactly where every piece is (a
/// concatenation of whole characters). Where any piece is not, the whole
/// is checked again in one piece, for the error std gives.
fn utf8(bytes: &[u8]) -> Result<&str, std::str::Utf8Error> {
    use rayon::prelude::*;
    let pieces = rayon::current_num_threads().min(bytes.len() / PAR_UTF8_BYTES);
    if pieces < 2 {
        return std::str::from_utf8(bytes);
    }
    let starts: Vec<usize> = (0..=pieces)
        .map(|p| {
            let mut at = bytes.len() * p / pieces;
            // Past continuation bytes (10xxxxxx) to a character's start.
            while bytes.get(at).is_some_and(|&b| b & 0xC0 == 0x80) {
                at += 1;
            }
            at
        })
        .collect();
    let valid = starts
        .par_windows(2)
        .all(|w| std::str::from_utf8(&bytes[w[0]..w[1]]).is_ok());
    if !valid {
        return std::str::from_utf8(bytes);
    }
    // SAFETY: every piece is valid UTF-8 (checked above) and the pieces
    // cover `bytes` in order, so their concatenation, `bytes`, is too.
    Ok(unsafe { std::str::from_utf8_unchecked(bytes) })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The pieced UTF-8 check gives std's answer on texts of several
    /// pieces: valid with a multi-byte character across the cuts, and
    /// invalid (a stray continuation byte, a byte never in UTF-8, a
    /// truncated character) at, before and after a cut and at the ends,
    /// with std's `valid_up_to`.
    #[test]
    fn utf8_in_pieces_as_std_checks_it() {
        let n = 3 * PAR_UTF8_BYTES + 11;
        let mut text = vec![b'7'; n];
        let cuts: Vec<usize> = (1..4).map(|p| n * p / 4).collect();
        for &c in &cuts {
            // "é" (C3 A9) across the cut, and "€" (E2 82 AC) after it.
            text[c - 1..c + 1].copy_from_slice("é".as_bytes());
            text[c + 5..c + 8].copy_from_slice("€".as_bytes());
        }
        assert_eq!(utf8(&text).map(str::len), Ok(n));
        let places = cuts.iter().flat_map(|&c| [c - 2, c, c + 2, c + 6]);
        for at in places.chain([0, n - 2]) {
            for bad in [&[b'7', 0x80u8][..], &[0xFF][..], &[0xE2, b'7'][..]] {
                let mut t = text.clone();
                t[at..at + bad.len()].copy_from_slice(bad);
                let want = std::str::from_utf8(&t).map(str::len);
                assert!(want.is_err(), "at {at}");
                assert_eq!(utf8(&t).map(str::len), want, "at {at}");
            }
        }
    }
}
