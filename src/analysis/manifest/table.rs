//! A manifest's cells as read, whatever its format: [`Table`], the header
//! and the rows (each with its number, the header being row 1), and
//! [`Value`], one cell.

/// One cell of a manifest, as read.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// Empty: not given.
    Blank,
    /// A number (a numeric cell; text cells stay text until a column asks).
    Number(f64),
    /// Text, trimmed.
    Text(String),
}

impl Value {
    /// A text cell, trimmed: blank when nothing is left.
    pub(super) fn text(s: &str) -> Self {
        match s.trim() {
            "" => Value::Blank,
            t => Value::Text(t.to_string()),
        }
    }

    /// The cell as the fingerprint sees it: numbers in their shortest
    /// round-trip form, text as it is.
    pub(super) fn normal(&self) -> String {
        match self {
            Value::Blank => String::new(),
            Value::Number(v) => format!("{v}"),
            Value::Text(s) => s.clone(),
        }
    }
}

/// A manifest's cells: the header and the rows, each with its number.
#[derive(Debug, Clone, Default)]
pub struct Table {
    /// The column names, trimmed.
    pub columns: Vec<String>,
    /// The rows: their number (the header is row 1) and their cells.
    pub rows: Vec<(usize, Vec<Value>)>,
}
