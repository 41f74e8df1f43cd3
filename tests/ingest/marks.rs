//! Quoted fields, decimal commas and digit groups: a log written in any
//! locale gives the channels of the same log written plainly.

use crate::load_text;

/// 400 rows of `t` and three accelerometer axes in counts (as an MPU6050
/// at ±8 g reads them, gravity on z), the fields made by `cell(column,
/// value)` and joined by `delim`.
fn log(delim: &str, cell: impl Fn(usize, f64) -> String) -> String {
    let mut text = ["t", "AcX", "AcY", "AcZ"].join(delim) + "\n";
    for i in 0..400 {
        let w = (0.7 * i as f64).sin();
        let row = [
            i as f64 * 0.005,
            (300.0 * w).round(),
            (-1200.0 * w).round(),
            (4096.0 + 40.0 * w).round(),
        ];
        let fields: Vec<String> = row.iter().enumerate().map(|(j, &v)| cell(j, v)).collect();
        text.push_str(&(fields.join(delim) + "\n"));
    }
    text
}

/// `v` with its thousands grouped by `group`, as a spreadsheet formats it.
fn grouped(v: f64, group: char) -> String {
    let digits = format!("{}", v.abs() as u64);
    let mut out = String::new();
    for (i, d) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i) % 3 == 0 {
            out.push(group);
        }
        out.push(d);
    }
    if v < 0.0 {
        out.insert(0, '-');
    }
    out
}

fn axes(rec: &drumval::Recording) -> Vec<Vec<f64>> {
    rec.channels.iter().map(|c| c.data.clone()).collect()
}

/// The plain log: a point for the decimal, no groups.
fn plain() -> (drumval::Recording, Vec<String>) {
    load_text(
        "marks-plain",
        &log(",", |j, v| {
            if j == 0 {
                format!("{v:.3}")
            } else {
                format!("{v}")
            }
        }),
    )
}

/// A comma-separated log whose every field is quoted with decimal commas
/// (a spreadsheet's export in a decimal-comma locale): the quotes hold the
/// delimiter, so the columns stay in place, and the commas in them are
/// decimal marks.
#[test]
fn quoted_decimal_commas_in_a_comma_separated_log() {
    let (want, _) = plain();
    let (rec, w) = load_text(
        "marks-quoted",
        &log(",", |j, v| {
            let s = if j == 0 {
                format!("{v:.3}")
            } else {
                format!("{v:.1}")
            };
            format!("\"{}\"", s.replace('.', ","))
        }),
    );
    assert_eq!(axes(&rec), axes(&want));
    assert_eq!(rec.timebase.sample_rate_hz, want.timebase.sample_rate_hz);
    assert!(w.is_empty(), "{w:?}");
}

/// Thousands grouped by a point in a log with decimal commas: `4.096` is
/// 4096, beside the time column's `0,005`. The column of numbers all
/// above 999 (z, with gravity) is warned about; the one with plain
/// integers (y) is not.
#[test]
fn points_that_group_thousands_beside_decimal_commas() {
    let (want, _) = plain();
    let (rec, w) = load_text(
        "marks-groups",
        &log(";", |j, v| {
            if j == 0 {
                format!("{v:.3}").replace('.', ",")
            } else {
                grouped(v, '.')
            }
        }),
    );
    assert_eq!(axes(&rec), axes(&want));
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(w[0].starts_with("column 4 ('AcZ') of "), "{w:?}");
    assert!(
        rec.log
            .steps()
            .iter()
            .any(|e| e.message == "thousands grouped in column 3 ('AcY'), column 4 ('AcZ'): read without their group marks"),
        "{:?}",
        rec.log.steps()
    );
}

/// Thousands grouped by a comma, in quotes, in a comma-separated log with
/// decimal points: `"-1,024"` is -1024.
#[test]
fn quoted_comma_groups_in_a_comma_separated_log() {
    let (want, _) = plain();
    let (rec, _) = load_text(
        "marks-us",
        &log(",", |j, v| match j {
            0 => format!("{v:.3}"),
            _ if v.abs() >= 1000.0 => format!("\"{}\"", grouped(v, ',')),
            _ => format!("{v}"),
        }),
    );
    assert_eq!(axes(&rec), axes(&want));
}

/// A column whose every number is a point and three digits, in a log
/// whose other columns show decimal commas, is read with the file's
/// marks (the point groups thousands) and warned about by name.
#[test]
fn a_column_its_cells_leave_unsure_is_read_with_the_file_and_warned_about() {
    let (want, _) = plain();
    let text = log(";", |j, v| match j {
        0 => format!("{v:.3}").replace('.', ","),
        3 => grouped(v, '.'),
        _ => format!("{v}"),
    });
    let (rec, w) = load_text("marks-unsure", &text);
    assert_eq!(axes(&rec), axes(&want));
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].starts_with("column 4 ('AcZ') of ")
            && w[0].ends_with(": '4.096' (line 2) and its like have three digits after one mark, and no other cell of the column shows its decimal mark: read as a whole number with its thousands grouped, as the file's other decimals suggest; check the column's values"),
        "{w:?}"
    );
}
