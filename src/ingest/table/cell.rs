//! The cells of a log: [`Cell`], one typed cell as read from text or a
//! workbook, and [`CellRef`], its borrowed view in the column store; and
//! how a cell is shown in a message ([`truncate`]).

/// One typed cell of a log, as read from text or a workbook.
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    /// No content.
    Empty,
    /// A number, in the column's unit.
    Num(f64),
    /// Boxed so a cell stays 24 bytes: a million-row log holds millions.
    Text(Box<str>),
    /// Seconds since midnight (an Excel fraction-of-a-day cell or `hh:mm:ss`).
    TimeOfDay(f64),
    /// Seconds since the Unix epoch (ISO-8601 text or an Excel date-time).
    DateTime(f64),
}

impl Cell {
    /// Whether the cell has no content.
    pub fn is_empty(&self) -> bool {
        matches!(self, Cell::Empty)
    }
    /// Numbers and times count as data; text does not.
    pub fn is_data(&self) -> bool {
        matches!(self, Cell::Num(_) | Cell::TimeOfDay(_) | Cell::DateTime(_))
    }
    /// The cell for a message: `an empty cell`, its text (at most 80
    /// characters, control characters escaped) or its value.
    pub fn describe(&self) -> String {
        match self {
            Cell::Empty => "an empty cell".into(),
            Cell::Num(v) => format!("{v}"),
            Cell::Text(s) => truncate(s, 80),
            Cell::TimeOfDay(s) => format!("time of day {s} s"),
            Cell::DateTime(s) => format!("date-time {s} s"),
        }
    }
}

/// A borrowed view of one cell of a [`DataBlock`](super::DataBlock).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CellRef<'a> {
    /// No content.
    Empty,
    /// A number.
    Num(f64),
    /// Text.
    Text(&'a str),
    /// Seconds since midnight.
    TimeOfDay(f64),
    /// Seconds since the Unix epoch.
    DateTime(f64),
}

impl CellRef<'_> {
    /// The owned cell.
    pub fn to_cell(self) -> Cell {
        match self {
            CellRef::Empty => Cell::Empty,
            CellRef::Num(v) => Cell::Num(v),
            CellRef::Text(s) => Cell::Text(s.into()),
            CellRef::TimeOfDay(v) => Cell::TimeOfDay(v),
            CellRef::DateTime(v) => Cell::DateTime(v),
        }
    }
}

impl Cell {
    /// The borrowed view of the cell.
    pub(crate) fn as_ref(&self) -> CellRef<'_> {
        match self {
            Cell::Empty => CellRef::Empty,
            Cell::Num(v) => CellRef::Num(*v),
            Cell::Text(s) => CellRef::Text(s),
            Cell::TimeOfDay(v) => CellRef::TimeOfDay(*v),
            Cell::DateTime(v) => CellRef::DateTime(*v),
        }
    }
}

/// `s` for a message: at most `n` characters (then `...`), its control
/// characters escaped (`\0`, `\u{1b}`), so that a binary file's bytes
/// never reach the terminal raw.
pub(crate) fn truncate(s: &str, n: usize) -> String {
    let shown = |c: char| -> String {
        if c.is_control() && c != '\t' {
            c.escape_default().collect()
        } else {
            c.to_string()
        }
    };
    let mut out: String = s.chars().take(n).map(shown).collect();
    if s.chars().count() > n {
        out.push_str("...");
    }
    out
}
