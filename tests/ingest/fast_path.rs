//! The text reader's fast path against its careful path, through the
//! public API: a log and the same log with the fields of its data lines
//! quoted (which the careful path unquotes to the same cells, and which
//! the fast path never takes) must load to the same recording, or fail
//! with the same error. The logs are random and messy: every dialect,
//! PLX-DAQ words, headers, torn and wide rows, text, times, and numbers in
//! every form `str::parse` knows and some it does not; three are large
//! enough to be read in parallel chunks.

use std::path::Path;

use drumval::ingest::{load_bytes, IngestOptions};

/// A small deterministic generator (64-bit LCG).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.0 >> 33
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    fn chance(&mut self, p: f64) -> bool {
        (self.next() as f64 / (1u64 << 31) as f64) < p
    }
}

/// One field in one of many forms; `comma` writes decimal commas.
fn field(r: &mut Rng, kind: usize, comma: bool) -> String {
    let v = (r.next() % 200_000) as f64 / 7.0 - 14_000.0;
    let s = match kind {
        0 => format!("{}", v as i64),
        1 => format!("{v:.3}"),
        2 => format!("{v}"),
        3 => format!("{:e}", v * 1e-9),
        4 => format!("{:.4E}", v * 1e12),
        _ => {
            const ODD: &[&str] = &[
                "",
                "1.",
                ".5",
                "+3",
                "-0",
                "-0.000",
                "1e5",
                "1E-3",
                "1e",
                "1.2.3",
                "0x1f",
                "1_000",
                "nan",
                "NaN",
                "inf",
                "-Infinity",
                "1e400",
                "4.9e-324",
                "2.2250738585072011e-308",
                "123456789012345678901234567890",
                "0.1000000000000000055511151231257827",
                "9007199254740993",
                "abc",
                "OK",
                "12:34:56",
                "1:02:03.5",
                "25:61:00",
                "47:59:60.9",
                "12:00:00 PM",
                "2024-10-31T04:06:18.171918",
                "2024-10-31 04:06:18Z",
                "2024-10-31T04:06:18+01:00",
                "-",
                "+",
                ".",
                "1,5",
                "1,2,3",
            ];
            ODD[r.below(ODD.len())].to_string()
        }
    };
    if comma {
        s.replace('.', ",")
    } else {
        s
    }
}

/// A random log of about `rows` lines.
fn log_text(r: &mut Rng, rows: usize) -> (String, &'static str) {
    let (sep, comma) = [
        (",", false),
        (";", false),
        (";", true),
        ("\t", false),
        (" ", false),
    ][r.below(5)];
    let width = 2 + r.below(8);
    let kinds: Vec<usize> = (0..width).map(|_| r.below(5)).collect();
    let noise = [0.0, 0.0, 0.001, 0.01, 0.2][r.below(5)];
    let nl = if r.chance(0.2) { "\r\n" } else { "\n" };
    let mut lines: Vec<String> = Vec::new();
    if r.chance(0.2) {
        lines.push("CLEARDATA".into());
    }
    if r.chance(0.7) {
        let names = [
            "Time", "Timer", "millis", "AcX", "AcY", "AcZ", "GyX", "GyY", "GyZ",
        ];
        lines.push(names[..width].join(sep));
    }
    for i in 0..rows {
        // A PLX-DAQ TIME column (1 s) or not, then millis.
        let mut cells: Vec<String> = Vec::new();
        if kinds[0] < 2 {
            cells.push(format!("12:{:02}:{:02}", (i / 6000) % 60, (i / 100) % 60));
        }
        cells.push(format!("{}", i * 5));
        for &k in &kinds[cells.len()..] {
            let k = if r.chance(noise) { 5 } else { k };
            cells.push(field(r, k, comma));
        }
        if r.chance(noise) {
            match r.below(9) {
                0 => cells.truncate(1 + r.below(width)),
                1 => cells.push("STATUS".into()),
                2 => cells.extend((0..40).map(|_| "7".to_string())),
                3 => cells.push(String::new()),
                4 => {
                    lines.push(format!("# note {i}"));
                }
                5 => {
                    lines.push(["", "  ", "RESETTIMER", "MSG,hi", "Booting..."][r.below(5)].into())
                }
                6 => cells.insert(0, "DATA".into()),
                7 => lines.push(format!("LABEL{sep}t{sep}a{sep}b")),
                _ => cells = vec![String::new(); width],
            }
        }
        lines.push(cells.join(sep));
    }
    if r.chance(0.3) {
        let last = lines[lines.len() - 1].clone();
        lines.push(last[..last.len() / 2].to_string());
    }
    let mut text = lines.join(nl);
    text.push_str(nl);
    (text, sep)
}

/// The same log with every non-empty field of its data lines (those that
/// open with a digit, a sign or a point) quoted.
fn quoted(text: &str, sep: &str) -> String {
    let mut out = String::with_capacity(text.len() * 2);
    for (i, line) in text.split('\n').enumerate() {
        if i > 0 {
            out.push('\n');
        }
        let (body, cr) = match line.strip_suffix('\r') {
            Some(b) => (b, "\r"),
            None => (line, ""),
        };
        let data = body
            .bytes()
            .next()
            .is_some_and(|b| b.is_ascii_digit() || matches!(b, b'-' | b'+' | b'.'));
        if !data {
            out.push_str(line);
            continue;
        }
        let fields: Vec<String> = body
            .split(sep)
            .map(|f| {
                if f.is_empty() || f.trim() != f {
                    f.to_string()
                } else {
                    format!("\"{f}\"")
                }
            })
            .collect();
        out.push_str(&fields.join(sep));
        out.push_str(cr);
    }
    out
}

/// Everything a load gives: the summary, the time base and every
/// channel's bits, or the error.
fn outcome(text: &str, opts: &IngestOptions) -> String {
    match load_bytes(Path::new("log.csv"), text.as_bytes(), opts) {
        Ok(rec) => {
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<u64>>();
            let mut s = format!("{}\n{:?}\n", rec.summary_json(), bits(&rec.time));
            for c in &rec.channels {
                s.push_str(&format!("{} {:?}\n", c.name, bits(&c.data)));
            }
            s
        }
        // This one quotes a line as written.
        Err(e @ drumval::ingest::IngestError::NoNumericData { .. }) => {
            format!("no numeric data: {}", e.to_string().contains("line"))
        }
        Err(e) => format!("error: {e}"),
    }
}

fn check(seed: u64, rows: usize) {
    let mut r = Rng(seed);
    let (text, sep) = log_text(&mut r, rows);
    let slow = quoted(&text, sep);
    assert_ne!(text, slow, "seed {seed}: nothing to quote");
    for opts in [
        IngestOptions::default(),
        IngestOptions {
            rate_hz: Some(100.0),
            ..Default::default()
        },
    ] {
        let (a, b) = (outcome(&text, &opts), outcome(&slow, &opts));
        assert!(
            a == b,
            "seed {seed}: the fast path differs from the careful path\nfast:    {}\ncareful: {}",
            &a[..a.len().min(600)],
            &b[..b.len().min(600)]
        );
    }
}

#[test]
fn random_messy_logs_read_the_same_on_both_paths() {
    for seed in 0..300 {
        check(seed, 20 + (seed as usize * 37) % 400);
    }
}

#[test]
fn large_logs_read_in_chunks_the_same_on_both_paths() {
    // Over 2 MB each: read in several chunks.
    for seed in [1000, 1001, 1002] {
        check(seed, 60_000);
    }
}
