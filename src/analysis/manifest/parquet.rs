//! A Parquet manifest (the `fleet` feature), read through polars: every
//! column of the file, null cells blank, numbers as numbers, the rest as
//! their text; rows numbered from 2, as if the header were row 1.

use std::path::Path;

use polars::prelude::{AnyValue, DataFrame, ParquetReader, SerReader};

use super::table::{Table, Value};

/// A polars frame (every column of it) as manifest cells.
fn frame_table(df: &DataFrame) -> Result<Table, String> {
    let columns: Vec<String> = df
        .get_column_names()
        .iter()
        .map(|c| c.trim().to_string())
        .collect();
    let mut rows: Vec<(usize, Vec<Value>)> = (0..df.height())
        .map(|i| (i + 2, Vec::with_capacity(columns.len())))
        .collect();
    for col in df.get_columns() {
        for (i, row) in rows.iter_mut().enumerate() {
            let v = col.get(i).map_err(|e| e.to_string())?;
            row.1.push(cell(&v));
        }
    }
    Ok(Table { columns, rows })
}

/// One polars value as a manifest cell.
fn cell(v: &AnyValue) -> Value {
    match v {
        AnyValue::Null => Value::Blank,
        AnyValue::String(s) => Value::text(s),
        AnyValue::StringOwned(s) => Value::text(s),
        AnyValue::Boolean(b) => Value::Text(b.to_string()),
        other if other.dtype().is_primitive_numeric() => {
            other.extract::<f64>().map_or(Value::Blank, Value::Number)
        }
        other => Value::text(&other.to_string()),
    }
}

/// A Parquet manifest.
pub(super) fn read(path: &Path) -> Result<Table, String> {
    let f = std::fs::File::open(path).map_err(|e| format!("cannot read: {e}"))?;
    let df = ParquetReader::new(f)
        .finish()
        .map_err(|e| format!("not a readable Parquet table: {e}"))?;
    frame_table(&df)
}
