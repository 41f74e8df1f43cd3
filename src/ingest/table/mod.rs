//! The raw table: rows of typed cells with their source location, as read
//! from text or a workbook, before columns get roles. Its cells
//! ([`cell`]), the descriptions of its rows ([`rows`]), the column store
//! ([`store`]) and its shape ([`shape()`]: the header, the data block and
//! every skipped row with its reason).

use std::collections::BTreeMap;

use crate::ingest::spec::Format;

mod cell;
mod header;
mod rows;
mod shape;
mod store;

pub use crate::error::{column_letters, Location};
pub(crate) use cell::truncate;
pub use cell::{Cell, CellRef};
pub use rows::{RowInfo, RowInfos, RowSet};
pub(crate) use shape::common_width;
pub use shape::{shape, Shaped, ShortHeader};
pub use store::{DataBlock, DataColumn};
pub(crate) use store::{EMPTY_BITS, KIND_DATETIME, KIND_TOD, KIND_VALUE};

/// The table as read, before roles and units.
#[derive(Debug, Clone)]
pub struct RawTable {
    /// The file's format.
    pub format: Format,
    /// The workbook sheet read (`None` for text).
    pub sheet: Option<String>,
    /// Delimiter, decimal mark, encoding and such, for the provenance.
    pub dialect: String,
    /// Column names; `None` for a headerless file.
    pub header: Option<Vec<String>>,
    /// The data rows.
    pub rows: DataBlock,
    /// Skipped rows, counted by reason.
    pub skipped: BTreeMap<String, usize>,
    /// A header with fewer names than the rows have fields.
    pub short_header: Option<ShortHeader>,
}
