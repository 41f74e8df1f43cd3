//! Decimal marks and digit groups: how each column of a text log writes
//! its numbers, read from the sniffer's sample.
//!
//! A log from a locale with a decimal comma may group thousands with a
//! point (`4.167` for 4167, `1.234,5` for 1234.5); one from a locale with
//! a decimal point may group them with a comma, quoted where the comma
//! also separates fields (`"1,234.5"`). A comma-separated export from a
//! decimal-comma locale quotes its decimals instead (`"0,002"`). A cell
//! with both marks, or with one mark more than once, says by itself which
//! is which. A cell with one mark followed by three digits (`4.167`,
//! `"1,234"`) does not: it is read as its column's other cells say. Where
//! they say nothing (every such cell looks alike, with no other decimals
//! and no plain integers beside them), the mark is read as a decimal mark
//! and the column is reported as unsure.

/// The columns (the first 64) whose numbers differ from the dialect's
/// decimal mark alone.
#[derive(Clone, Copy, Default, PartialEq, Eq, Debug)]
pub(super) struct Marks {
    /// Columns whose cells show a decimal comma (in a comma-separated
    /// file, quoted).
    comma_decimal: u64,
    /// Columns whose thousands are grouped by the mark that is not their
    /// decimal mark.
    grouped: u64,
}

/// What one cell says of its marks.
#[derive(Clone, Copy, PartialEq, Debug)]
enum Evidence {
    /// One mark, not three digits after it: that mark is the decimal mark.
    Decimal(u8),
    /// Groups of three digits by one mark, the other (or none) the
    /// decimal mark: the decimal mark.
    Grouped(u8),
    /// One mark followed by three digits, after one to three digits that
    /// do not open with a zero: a decimal mark or a group mark.
    Ambiguous(u8),
    /// Digits alone.
    Integer,
}

/// The other of `.` and `,`.
fn other(mark: u8) -> u8 {
    if mark == b'.' {
        b','
    } else {
        b'.'
    }
}

/// Whether `int` is digits grouped by `group` in threes: one to three
/// digits that do not open with a zero (unless alone), then groups of
/// exactly three.
fn is_grouped(int: &[u8], group: u8) -> bool {
    let mut parts = int.split(|&b| b == group);
    let Some(head) = parts.next() else {
        return false;
    };
    let head_ok =
        (1..=3).contains(&head.len()) && head.iter().all(u8::is_ascii_digit) && head[0] != b'0';
    head_ok && parts.all(|p| p.len() == 3 && p.iter().all(u8::is_ascii_digit))
}

/// `b` without its sign.
fn unsigned(b: &[u8]) -> &[u8] {
    b.strip_prefix(b"-").or(b.strip_prefix(b"+")).unwrap_or(b)
}

/// Whether column `j` is in the column set `mask` (the first 64 columns).
fn has(mask: u64, j: usize) -> bool {
    j < 64 && mask >> j & 1 == 1
}

/// What the number `s` (trimmed, unquoted) says of its marks; `None` for
/// anything that is not digits with points and commas (an exponent, a
/// time, text) or that groups wrongly.
fn evidence(s: &str) -> Option<Evidence> {
    let body = unsigned(s.as_bytes());
    if body.is_empty()
        || !body
            .iter()
            .all(|c| c.is_ascii_digit() || *c == b'.' || *c == b',')
    {
        return None;
    }
    let count = |m: u8| body.iter().filter(|&&c| c == m).count();
    let (dots, commas) = (count(b'.'), count(b','));
    match (dots, commas) {
        (0, 0) => Some(Evidence::Integer),
        (d, c) if d > 0 && c > 0 => {
            // The last mark is the decimal one; the other groups.
            let last = body.iter().rposition(|&c| c == b'.' || c == b',')?;
            let decimal = body[last];
            let one = body.iter().filter(|&&c| c == decimal).count() == 1;
            (one && is_grouped(&body[..last], other(decimal))).then_some(Evidence::Grouped(decimal))
        }
        (d, c) if d + c > 1 => {
            let group = if d > 0 { b'.' } else { b',' };
            is_grouped(body, group).then_some(Evidence::Grouped(other(group)))
        }
        _ => {
            let mark = if dots == 1 { b'.' } else { b',' };
            if is_grouped(body, mark) {
                Some(Evidence::Ambiguous(mark))
            } else {
                Some(Evidence::Decimal(mark))
            }
        }
    }
}

/// What one column's cells in the sample showed.
#[derive(Default, Clone, Copy)]
struct Seen {
    /// Decimal marks shown unambiguously (bit 0 a point, bit 1 a comma).
    decimal: u8,
    /// Group marks shown unambiguously.
    grouped: bool,
    /// Ambiguous marks met (bit 0 a point, bit 1 a comma), and one such
    /// cell, for the report.
    ambiguous: u8,
    example: Option<(usize, usize)>,
    /// Plain integers met.
    integers: bool,
}

fn bit(mark: u8) -> u8 {
    if mark == b'.' {
        1
    } else {
        2
    }
}

impl Seen {
    fn add(&mut self, e: Evidence, cell: (usize, usize)) {
        match e {
            Evidence::Decimal(m) => self.decimal |= bit(m),
            Evidence::Grouped(m) => {
                self.decimal |= bit(m);
                self.grouped = true;
            }
            Evidence::Ambiguous(m) => {
                self.ambiguous |= bit(m);
                self.example.get_or_insert(cell);
            }
            Evidence::Integer => self.integers = true,
        }
    }
}

/// A column whose ambiguous cells were read without its other cells to
/// say how (no decimal and no plain integer among them): its index, the
/// sample line and the cell shown, and how the cells were read.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Unsure {
    pub(super) column: usize,
    pub(super) line: usize,
    pub(super) cell: String,
    pub(super) as_groups: bool,
}

/// The marks of each column from the sample `lines` (`(line number,
/// fields)`, quotes stripped), for a dialect whose decimal mark is a
/// comma where `decimal_comma`, of a file whose fields are separated by
/// semicolons where `semicolons` (the decimal-comma locales' CSV); with
/// the columns read as unsure.
pub(super) fn of_sample(
    lines: &[(usize, Vec<&str>)],
    decimal_comma: bool,
    semicolons: bool,
) -> (Marks, Vec<Unsure>) {
    let width = lines.iter().map(|l| l.1.len()).max().unwrap_or(0).min(64);
    let mut seen = vec![Seen::default(); width];
    for (k, (_, fields)) in lines.iter().enumerate() {
        for (j, f) in fields.iter().enumerate().take(width) {
            if let Some(e) = evidence(f.trim()) {
                seen[j].add(e, (k, j));
            }
        }
    }
    let mut marks = Marks::default();
    let mut unsure = Vec::new();
    let shown = seen.iter().fold(0, |m, s| m | s.decimal);
    let file = File {
        points: shown & 1 != 0,
        commas: shown & 2 != 0 || decimal_comma,
        comma_locale: shown & 2 != 0 || decimal_comma || semicolons,
    };
    for (j, s) in seen.iter().enumerate() {
        let (comma, groups, unsure_here) = decide(s, &file, decimal_comma);
        if comma {
            marks.comma_decimal |= 1 << j;
        }
        if groups {
            marks.grouped |= 1 << j;
        }
        if let Some((k, jj)) = s.example.filter(|_| unsure_here) {
            unsure.push(Unsure {
                column: j,
                line: lines[k].0,
                cell: lines[k].1[jj].trim().to_string(),
                as_groups: groups,
            });
        }
    }
    (marks, unsure)
}

/// What a file's columns say of its locale, for the columns that say
/// nothing of their own.
struct File {
    /// Some column shows a decimal point.
    points: bool,
    /// Some column shows a decimal comma, or the dialect reads them.
    commas: bool,
    /// The file is of a decimal-comma locale: it shows or reads decimal
    /// commas, or separates its fields by semicolons.
    comma_locale: bool,
}

/// A column's reading from what it showed, and what the file's columns
/// showed (`file`): whether its decimal mark is a comma, whether the other
/// mark groups its thousands, and whether that reading is unsure (the
/// column's ambiguous cells read by the file, with no plain integer beside
/// them, or in a file that shows both decimal marks).
fn decide(s: &Seen, file: &File, decimal_comma: bool) -> (bool, bool, bool) {
    match (s.decimal, s.ambiguous) {
        // One decimal mark shown: an ambiguous cell with the other mark
        // groups; one with the same mark is a decimal.
        (1, _) => (false, s.grouped || s.ambiguous & 2 != 0, false),
        (2, _) => (true, s.grouped || s.ambiguous & 1 != 0, false),
        // Both shown, or no ambiguous cell: each cell as the dialect
        // reads it.
        (3, _) | (_, 0) | (_, 3) => (decimal_comma, false, false),
        // A point and three digits, and nothing else: thousands in a file
        // of a decimal-comma locale (that shows no decimal point), else a
        // decimal point.
        (_, 1) => {
            let groups = file.comma_locale && !file.points;
            (
                groups,
                groups,
                file.comma_locale && (file.points || !s.integers),
            )
        }
        // A comma and three digits: thousands in a file that shows
        // decimal points and no decimal comma, or that shows no decimals
        // and gives plain integers beside them in the column; else a
        // decimal comma.
        _ => {
            let groups = !file.commas && (file.points || s.integers);
            let unsure =
                (file.points && file.commas) || (groups && !s.integers) || !file.commas && !groups;
            (!groups, groups, unsure)
        }
    }
}

impl Marks {
    /// Whether any column groups its thousands.
    pub(super) fn any_grouped(&self) -> bool {
        self.grouped != 0
    }

    /// The columns that group their thousands, for the report.
    pub(super) fn grouped_columns(&self) -> impl Iterator<Item = usize> + '_ {
        (0..64).filter(|&j| has(self.grouped, j))
    }

    /// Whether column `j`'s cells may hold a decimal comma, in a dialect
    /// where every column's may when `decimal_comma`.
    pub(super) fn comma_decimal(&self, j: usize, decimal_comma: bool) -> bool {
        decimal_comma || has(self.comma_decimal, j)
    }

    /// The number `s` (trimmed, unquoted) of column `j`, in a dialect
    /// whose decimal mark is a comma where `decimal_comma`; `None` where it
    /// is not one, or where a grouping column's groups are wrong. A column
    /// that does not group reads a point or a comma as a decimal mark,
    /// where a comma may be one; a grouping column, its own mark alone.
    pub(super) fn parse(&self, j: usize, s: &str, decimal_comma: bool) -> Option<f64> {
        if !has(self.grouped, j) {
            return super::lex::parse_number(s, self.comma_decimal(j, decimal_comma));
        }
        let comma = has(self.comma_decimal, j);
        let (decimal, group) = if comma { (b',', b'.') } else { (b'.', b',') };
        let body = unsigned(s.as_bytes());
        let int_end = body
            .iter()
            .position(|&c| c == decimal)
            .unwrap_or(body.len());
        let (int, frac) = body.split_at(int_end);
        if int.contains(&group) && !is_grouped(int, group) || frac.contains(&group) {
            return None;
        }
        let plain: String = s
            .bytes()
            .filter(|&c| c != group)
            .map(|c| if c == decimal { '.' } else { c as char })
            .collect();
        super::lex::parse_number(&plain, false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_cell_says_what_it_can() {
        use Evidence::*;
        let cases = [
            ("0,002", Some(Decimal(b','))),
            ("12.5", Some(Decimal(b'.'))),
            ("1234.5", Some(Decimal(b'.'))),
            ("0.005", Some(Decimal(b'.'))),
            ("4.167", Some(Ambiguous(b'.'))),
            ("-1,234", Some(Ambiguous(b','))),
            ("1.234,5", Some(Grouped(b','))),
            ("1,234.5", Some(Grouped(b'.'))),
            ("1.234.567", Some(Grouped(b','))),
            ("12,345,678", Some(Grouped(b'.'))),
            ("1.23.4", None),
            ("1,2345.5", None),
            ("0.123,5", None),
            ("523", Some(Integer)),
            ("1e-3", None),
            ("12:30:01", None),
        ];
        for (s, want) in cases {
            assert_eq!(evidence(s), want, "{s}");
        }
    }

    fn sample<'a>(rows: &[&'a str], delim: char) -> Vec<(usize, Vec<&'a str>)> {
        rows.iter()
            .enumerate()
            .map(|(i, r)| (i + 1, r.split(delim).collect()))
            .collect()
    }

    #[test]
    fn a_point_groups_beside_decimal_commas_and_integers() {
        let s = sample(&["t;ax;n", "0,005;4.167;523", "0,010;-1.024,5;1.024"], ';');
        let (m, unsure) = of_sample(&s, true, true);
        assert!(m.any_grouped());
        assert_eq!(m.grouped_columns().collect::<Vec<_>>(), [1, 2]);
        assert_eq!(m.parse(1, "4.167", true), Some(4167.0));
        assert_eq!(m.parse(1, "-1.024,5", true), Some(-1024.5));
        assert_eq!(m.parse(2, "1.024", true), Some(1024.0));
        // A point that does not group is not taken for one.
        assert_eq!(m.parse(1, "4.16", true), None);
        assert_eq!(m.parse(0, "0,005", true), Some(0.005));
        // Each column showed a decimal or a plain integer.
        assert!(unsure.is_empty(), "{unsure:?}");
    }

    #[test]
    fn three_decimals_alone_follow_the_file_and_are_reported() {
        // The other column's decimal commas make the points groups.
        let s = sample(&["n;ax", "1.005;0,5", "1.010;0,25"], ';');
        let (m, unsure) = of_sample(&s, true, true);
        assert_eq!(m.grouped_columns().collect::<Vec<_>>(), [0]);
        assert_eq!(m.parse(0, "1.005", true), Some(1005.0));
        assert_eq!(unsure.len(), 1);
        assert_eq!((unsure[0].column, unsure[0].line), (0, 2));
        assert_eq!(unsure[0].cell, "1.005");
        assert!(unsure[0].as_groups);
        // In a file of points, a point is a decimal point, whatever its
        // digits, and that is not unsure.
        let s = sample(&["t|temp", "1.005|23.456", "1.010|23.461"], '|');
        let (m, unsure) = of_sample(&s, false, false);
        assert!(!m.any_grouped());
        assert_eq!(m.parse(1, "23.456", false), Some(23.456));
        assert!(unsure.is_empty(), "{unsure:?}");
        // Whole counts grouped in a semicolon file (no decimals at all).
        let s = sample(&["n;AcZ", "5;4.096", "6;-1.024", "7;523"], ';');
        let (m, unsure) = of_sample(&s, false, true);
        assert_eq!(m.parse(1, "4.096", false), Some(4096.0));
        assert!(unsure.is_empty(), "{unsure:?}");
    }

    #[test]
    fn quoted_decimal_commas_in_a_comma_file() {
        // As split and unquoted by the reader.
        let s = sample(&["t|ax|ay", "0|0,002|1,5", "5|-0,125|1,25"], '|');
        let (m, unsure) = of_sample(&s, false, false);
        assert!(!m.any_grouped());
        assert!(m.comma_decimal(1, false) && m.comma_decimal(2, false));
        assert!(!m.comma_decimal(0, false));
        assert_eq!(m.parse(1, "0,002", false), Some(0.002));
        assert_eq!(m.parse(2, "1,25", false), Some(1.25));
        assert!(unsure.is_empty());
    }

    #[test]
    fn quoted_thousands_in_a_comma_file() {
        let s = sample(&["t|n|x", "0|523|1,234.5", "5|1,024|0.5"], '|');
        let (m, _) = of_sample(&s, false, false);
        assert_eq!(m.grouped_columns().collect::<Vec<_>>(), [1, 2]);
        assert_eq!(m.parse(1, "1,024", false), Some(1024.0));
        assert_eq!(m.parse(2, "1,234.5", false), Some(1234.5));
        assert_eq!(m.parse(2, "12,34.5", false), None);
    }
}
