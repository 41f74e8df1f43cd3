//! Pass 2 of the text reader: every line of a text described for the
//! shape, and its regular data lines parsed straight into the column
//! store. The text is cut into chunks at line ends ([`chunk_bounds`]), a
//! first count of line breaks gives each chunk its own window of the store
//! ([`windows`]), and the chunks run on the rayon pool ([`scan_chunk`]);
//! their findings are then joined in line order ([`merge`]).

use rayon::prelude::*;

use super::fields::{is_ws, plain_line, regular, Slots};
use super::line_runs::LineRuns;
#[cfg(target_arch = "x86_64")]
use super::masked;
use crate::ingest::read::dialect::{Delim, Dialect};
use crate::ingest::read::lines::{filter_line, LineStats};
use crate::ingest::table::{common_width, Cell, RowInfo, RowInfos, KIND_VALUE};

/// What the sample says of the data: the dialect, how many columns the
/// regular lines fill, and which of them hold times.
pub(super) struct Plan {
    pub(super) dialect: Dialect,
    pub(super) width: usize,
    pub(super) time: Vec<bool>,
    /// The delimiter byte where lines of plain numbers are parsed up to
    /// their `\n` in one go (`,`, `;` or tab, a decimal point, no time
    /// columns); else lines are found first.
    pub(super) to_newline: Option<u8>,
    /// Whether such lines are read from byte-class masks first
    /// ([`masked::plain_line`]): on x86-64 where the CPU has AVX2.
    pub(super) masked: bool,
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
pub(crate) struct Scan<'a> {
    /// Each line that may hold data, described for `shape`.
    pub(crate) info: RowInfos,
    /// Their 1-based line numbers.
    pub(super) lines: LineRuns,
    /// The irregular ones, by index into `info`, ascending.
    pub(super) careful: Vec<(usize, &'a str)>,
    /// What the line filter met.
    pub(crate) stats: LineStats<'a>,
    /// Whether a line ends in `\r\n`.
    pub(crate) crlf: bool,
    pub(super) plan: Plan,
    /// The regular lines' cells, by column, at slot `line - 1 - lead`.
    pub(super) cols: Vec<Vec<f64>>,
    pub(super) kinds: Vec<Option<Vec<u8>>>,
    /// The lines before the first slot: 1 where line 1 is no data row.
    pub(super) lead: usize,
}

/// Pass 2 over `text` in `dialect`, planned from the sniffer's `sample`.
pub(crate) fn scan<'a>(text: &'a str, dialect: Dialect, sample: &[&str]) -> Scan<'a> {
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

#[cfg(test)]
mod tests {
    use super::*;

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
