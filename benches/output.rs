//! CSV output benchmark (divan): drumval's [`CsvWriter`] against std's
//! `Display for f64` through a `BufWriter`, on the same tables, in the same
//! run, into `io::sink()`: the formatting alone, without a file's pages. Two tables: a simulate trajectory's kind (22 columns of
//! states, rates and element records, most of them small numbers that take
//! the exponent layout) and integrate's kind (4 columns, 2,000,000 rows).
//! Both writers give the same bytes (checked before timing).
//!
//! `cargo bench --bench output`.

use std::io::Write;

use drumval::output::CsvWriter;

/// `cols` columns of `rows` values like a trajectory's: a time column, then
/// smooth signals of magnitudes from 1e-9 to 1e2.
fn table(rows: usize, cols: usize) -> Vec<Vec<f64>> {
    (0..cols)
        .map(|j| {
            let scale = 10f64.powi(j as i32 % 12 - 9);
            (0..rows)
                .map(|i| {
                    let t = i as f64 / 100.0;
                    if j == 0 {
                        t
                    } else {
                        scale * (t * (1.0 + j as f64)).sin()
                    }
                })
                .collect()
        })
        .collect()
}

fn drumval_csv<W: Write>(cols: &[Vec<f64>], out: W) -> W {
    let refs: Vec<&[f64]> = cols.iter().map(|c| c.as_slice()).collect();
    let mut w = CsvWriter::new(out);
    w.columns(&refs).unwrap();
    w.finish().unwrap()
}

fn std_csv<W: Write>(cols: &[Vec<f64>], out: W) -> W {
    let mut w = std::io::BufWriter::new(out);
    for i in 0..cols[0].len() {
        for (j, c) in cols.iter().enumerate() {
            if j > 0 {
                w.write_all(b",").unwrap();
            }
            write!(w, "{}", c[i]).unwrap();
        }
        w.write_all(b"\n").unwrap();
    }
    w.into_inner().map_err(|e| e.into_error()).unwrap()
}

/// The same bytes from both, on the first 100,000 rows.
fn check(cols: &[Vec<f64>]) {
    let head: Vec<Vec<f64>> = cols
        .iter()
        .map(|c| c[..c.len().min(100_000)].to_vec())
        .collect();
    assert!(
        drumval_csv(&head, Vec::new()) == std_csv(&head, Vec::new()),
        "CsvWriter differs from Display"
    );
}

#[divan::bench(args = [(3001, 22), (2_000_000, 4)], sample_count = 10, sample_size = 1)]
fn drumval_writer(b: divan::Bencher, (rows, cols): (usize, usize)) {
    let t = table(rows, cols);
    check(&t);
    b.bench_local(|| drumval_csv(&t, std::io::sink()));
}

#[divan::bench(args = [(3001, 22), (2_000_000, 4)], sample_count = 10, sample_size = 1)]
fn std_display(b: divan::Bencher, (rows, cols): (usize, usize)) {
    let t = table(rows, cols);
    b.bench_local(|| std_csv(&t, std::io::sink()));
}

fn main() {
    divan::main();
}
