//! The column store: a log's data rows column by column, 8 bytes a cell
//! ([`DataColumn`]: numbers as they are, empty and text cells NaN-boxed,
//! a time kind per row only where a column holds times), with each row's
//! line or sheet cell for messages ([`DataBlock`]).

use rayon::prelude::*;

use super::cell::{Cell, CellRef};
use super::rows::RowSet;
use crate::error::Location;
use crate::ingest::POOL_CHUNK;

/// Where the rows of a [`DataBlock`] came from, 4 bytes a row (none for
/// rows on consecutive lines).
#[derive(Debug, Clone)]
enum RowLocs {
    /// 1-based lines of a text file.
    Lines(Vec<u32>),
    /// `len` rows on consecutive lines of a text file from line `first`
    /// (a clean log's data region).
    Span { first: u32, len: usize },
    /// 0-based rows of a sheet, the data starting at column `col`.
    Sheet {
        sheet: String,
        col: u32,
        rows: Vec<u32>,
    },
}

/// Empty and text cells are NaN payloads that no parsed number carries
/// (a parsed NaN is stored as the canonical one).
const TAG_MASK: u64 = 0xFFFF_0000_0000_0000;
/// An empty cell's bits in [`DataColumn`]'s values.
pub(crate) const EMPTY_BITS: u64 = 0x7FF1_0000_0000_0000;
const TEXT_TAG: u64 = 0x7FF2_0000_0000_0000;
/// Per-row kinds of a column that holds time cells.
pub(crate) const KIND_VALUE: u8 = 0;
/// A time-of-day cell's kind.
pub(crate) const KIND_TOD: u8 = 1;
/// A date-time cell's kind.
pub(crate) const KIND_DATETIME: u8 = 2;

/// One column of a [`DataBlock`].
#[derive(Debug, Clone, Default)]
pub struct DataColumn {
    /// Numbers as they are; empty and text cells NaN-boxed.
    values: Vec<f64>,
    /// Only for a column that holds time-of-day or date-time cells: which
    /// rows do (their value is in `values`).
    kinds: Option<Vec<u8>>,
    texts: Vec<Box<str>>,
}

impl DataColumn {
    /// A column as the text reader's fast path fills it: `values` already
    /// encoded (numbers as they are, empties as [`EMPTY_BITS`]) and, for a
    /// column that holds time cells, their `kinds`.
    pub(crate) fn from_parts(values: Vec<f64>, kinds: Option<Vec<u8>>) -> Self {
        Self {
            values,
            kinds,
            texts: Vec::new(),
        }
    }

    /// The stored bits and kind of `cell` (a text is added to `texts`).
    fn encode(&mut self, cell: CellRef<'_>) -> (u64, u8) {
        match cell {
            CellRef::Empty => (EMPTY_BITS, KIND_VALUE),
            CellRef::Num(v) if v.is_nan() => (f64::NAN.to_bits(), KIND_VALUE),
            CellRef::Num(v) => (v.to_bits(), KIND_VALUE),
            CellRef::Text(t) => {
                self.texts.push(t.into());
                (TEXT_TAG | (self.texts.len() as u64 - 1), KIND_VALUE)
            }
            CellRef::TimeOfDay(v) => (v.to_bits(), KIND_TOD),
            CellRef::DateTime(v) => (v.to_bits(), KIND_DATETIME),
        }
    }

    fn push(&mut self, rows_before: usize, cell: CellRef<'_>) {
        let (bits, kind) = self.encode(cell);
        if kind != KIND_VALUE && self.kinds.is_none() {
            let mut k = Vec::with_capacity(self.values.capacity());
            k.resize(rows_before, KIND_VALUE);
            self.kinds = Some(k);
        }
        if let Some(k) = &mut self.kinds {
            k.push(kind);
        }
        self.values.push(f64::from_bits(bits));
    }

    /// Overwrite row `i` with `cell`, as [`DataColumn::push`] would have
    /// stored it.
    pub(crate) fn set(&mut self, i: usize, cell: CellRef<'_>) {
        let (bits, kind) = self.encode(cell);
        if kind != KIND_VALUE && self.kinds.is_none() {
            self.kinds = Some(vec![KIND_VALUE; self.values.len()]);
        }
        if let Some(k) = &mut self.kinds {
            k[i] = kind;
        }
        self.values[i] = f64::from_bits(bits);
    }

    /// Rows in the column.
    pub fn len(&self) -> usize {
        self.values.len()
    }
    /// The cell of row `i`.
    pub fn get(&self, i: usize) -> CellRef<'_> {
        decode_cell(self.values[i], self.kind(i), &self.texts)
    }

    fn kind(&self, i: usize) -> u8 {
        self.kinds.as_ref().map_or(KIND_VALUE, |k| k[i])
    }

    /// The cells, top to bottom.
    pub fn iter(&self) -> impl Iterator<Item = CellRef<'_>> + '_ {
        (0..self.len()).map(move |i| self.get(i))
    }

    /// How many cells are numbers, times of day, date-times and texts, in
    /// that order (empties are not counted). A column without time cells
    /// is counted from its bits alone, in a pass that vectorises.
    pub fn kind_counts(&self) -> [usize; 4] {
        if self.kinds.is_some() {
            let mut n = [0; 4];
            for c in self.iter() {
                match c {
                    CellRef::Num(_) => n[0] += 1,
                    CellRef::TimeOfDay(_) => n[1] += 1,
                    CellRef::DateTime(_) => n[2] += 1,
                    CellRef::Text(_) => n[3] += 1,
                    CellRef::Empty => {}
                }
            }
            return n;
        }
        // Counted in chunks on the pool, each in a pass that vectorises.
        let (empty, text) = self
            .values
            .par_chunks(POOL_CHUNK)
            .map(|c| {
                c.iter().fold((0usize, 0usize), |(e, t), v| {
                    let tag = v.to_bits() & TAG_MASK;
                    (
                        e + usize::from(tag == EMPTY_BITS),
                        t + usize::from(tag == TEXT_TAG),
                    )
                })
            })
            .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
        [self.len() - empty - text, 0, 0, text]
    }

    /// The values, where every cell is a finite number: no empty or text
    /// cell (both are NaN-boxed, so not finite) and no time cell (the
    /// column has no kinds); else the column back.
    pub fn into_finite_numbers(self) -> Result<Vec<f64>, Self> {
        let finite = self
            .values
            .par_chunks(POOL_CHUNK)
            .all(|c| c.iter().fold(true, |ok, v| ok & v.is_finite()));
        if self.kinds.is_none() && finite {
            Ok(self.values)
        } else {
            Err(self)
        }
    }

    /// The values, with `decode(row, cell)` giving each one (or an error);
    /// done in place, so the column's memory becomes the result's.
    pub fn into_values<E>(
        mut self,
        mut decode: impl FnMut(usize, CellRef<'_>) -> Result<f64, E>,
    ) -> Result<Vec<f64>, E> {
        let mut values = std::mem::take(&mut self.values);
        for (i, v) in values.iter_mut().enumerate() {
            *v = decode(i, decode_cell(*v, self.kind(i), &self.texts))?;
        }
        Ok(values)
    }
}

/// One stored cell as a [`CellRef`]: its per-row kind for time cells, else
/// its NaN box (empty, text index) or the number itself.
fn decode_cell(v: f64, kind: u8, texts: &[Box<str>]) -> CellRef<'_> {
    match kind {
        KIND_TOD => return CellRef::TimeOfDay(v),
        KIND_DATETIME => return CellRef::DateTime(v),
        _ => {}
    }
    let bits = v.to_bits();
    match bits & TAG_MASK {
        EMPTY_BITS => CellRef::Empty,
        TEXT_TAG => CellRef::Text(&texts[(bits & !TAG_MASK) as usize]),
        _ => CellRef::Num(v),
    }
}

/// The data rows of a log, stored column by column: 8 bytes a cell and 4
/// a row for its location (none where the rows lie on consecutive lines),
/// so a million-row log costs about what its numbers do.
#[derive(Debug, Clone)]
pub struct DataBlock {
    locs: RowLocs,
    cols: Vec<DataColumn>,
}

impl Default for DataBlock {
    fn default() -> Self {
        Self::lines(0, 0)
    }
}

impl DataBlock {
    /// An empty block for `rows` rows of a text file, `width` columns wide.
    pub fn lines(width: usize, rows: usize) -> Self {
        Self {
            locs: RowLocs::Lines(Vec::with_capacity(rows)),
            cols: (0..width)
                .map(|_| DataColumn {
                    values: Vec::with_capacity(rows),
                    ..Default::default()
                })
                .collect(),
        }
    }

    /// A block of text rows from their 1-based `lines` and their `cols`,
    /// each as long as `lines`.
    pub(crate) fn from_lines(lines: Vec<u32>, cols: Vec<DataColumn>) -> Self {
        debug_assert!(cols.iter().all(|c| c.len() == lines.len()));
        Self {
            locs: RowLocs::Lines(lines),
            cols,
        }
    }

    /// A block of text rows on consecutive lines from line `first`, and
    /// their `cols`, each as long.
    pub(crate) fn from_span(first: u32, cols: Vec<DataColumn>) -> Self {
        let len = cols.first().map_or(0, DataColumn::len);
        debug_assert!(cols.iter().all(|c| c.len() == len));
        Self {
            locs: RowLocs::Span { first, len },
            cols,
        }
    }

    /// An empty block for rows of sheet `sheet` whose data starts at `col`.
    pub fn sheet(sheet: String, col: u32, width: usize, rows: usize) -> Self {
        let mut b = Self::lines(width, rows);
        b.locs = RowLocs::Sheet {
            sheet,
            col,
            rows: Vec::with_capacity(rows),
        };
        b
    }

    /// Append a row: its line (text) or sheet row, and its cells (fewer than
    /// the width are padded with empties; more are an error of the caller).
    pub fn push<'c>(&mut self, at: u32, cells: impl IntoIterator<Item = CellRef<'c>>) {
        let n = self.len();
        self.materialise();
        match &mut self.locs {
            RowLocs::Lines(v) => v.push(at),
            RowLocs::Sheet { rows, .. } => rows.push(at),
            RowLocs::Span { .. } => unreachable!("materialised above"),
        }
        let mut it = cells.into_iter();
        for c in &mut self.cols {
            c.push(n, it.next().unwrap_or(CellRef::Empty));
        }
        debug_assert!(it.next().is_none(), "a row wider than the block");
    }

    /// Rows on consecutive lines given their line each, for a change of
    /// the rows.
    fn materialise(&mut self) {
        if let RowLocs::Span { first, len } = self.locs {
            self.locs = RowLocs::Lines((0..len).map(|i| first + i as u32).collect());
        }
    }

    /// Rows in the block.
    pub fn len(&self) -> usize {
        match &self.locs {
            RowLocs::Lines(v) => v.len(),
            RowLocs::Span { len, .. } => *len,
            RowLocs::Sheet { rows, .. } => rows.len(),
        }
    }
    /// Whether the block has no rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Columns in the block.
    pub fn width(&self) -> usize {
        self.cols.len()
    }

    /// Where row `i` is, at its first cell.
    pub fn loc(&self, i: usize) -> Location {
        match &self.locs {
            RowLocs::Lines(v) => Location::Line(v[i] as usize),
            RowLocs::Span { first, len } => {
                assert!(i < *len, "row {i} of a block of {len}");
                Location::Line(*first as usize + i)
            }
            RowLocs::Sheet { sheet, col, rows } => Location::Cell {
                sheet: sheet.clone(),
                row: rows[i],
                col: *col,
            },
        }
    }

    /// Where cell `(i, j)` is.
    pub fn cell_loc(&self, i: usize, j: usize) -> Location {
        match &self.locs {
            RowLocs::Lines(_) | RowLocs::Span { .. } => self.loc(i),
            RowLocs::Sheet { sheet, col, rows } => Location::Cell {
                sheet: sheet.clone(),
                row: rows[i],
                col: *col + j as u32,
            },
        }
    }

    /// Column `j`, if the block is that wide.
    pub fn column(&self, j: usize) -> Option<&DataColumn> {
        self.cols.get(j)
    }

    /// The cells of row `i`, trailing empties dropped.
    pub(crate) fn row_cells(&self, i: usize) -> Vec<Cell> {
        let mut cells: Vec<Cell> = self.cols.iter().map(|c| c.get(i).to_cell()).collect();
        while matches!(cells.last(), Some(Cell::Empty)) {
            cells.pop();
        }
        cells
    }

    /// Keep only rows `keep` and the first `width` columns, moved together
    /// in place.
    pub(crate) fn keep_rows(&mut self, keep: &RowSet, width: usize) {
        fn gather<T: Copy>(v: &mut Vec<T>, keep: &RowSet) {
            match keep {
                RowSet::Span(r) => {
                    v.copy_within(r.start as usize..r.end as usize, 0);
                    v.truncate(r.len());
                }
                RowSet::List(keep) => {
                    for (r, &i) in keep.iter().enumerate() {
                        v[r] = v[i as usize];
                    }
                    v.truncate(keep.len());
                }
            }
        }
        self.materialise();
        match &mut self.locs {
            RowLocs::Lines(v) => gather(v, keep),
            RowLocs::Sheet { rows, .. } => gather(rows, keep),
            RowLocs::Span { .. } => unreachable!("materialised above"),
        }
        self.cols.truncate(width);
        for c in &mut self.cols {
            gather(&mut c.values, keep);
            if let Some(k) = &mut c.kinds {
                gather(k, keep);
            }
        }
    }

    /// Take column `j` out (an empty column is left in its place).
    pub fn take_column(&mut self, j: usize) -> DataColumn {
        self.cols.get_mut(j).map(std::mem::take).unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A column's counts by kind, and its finite numbers, whichever way
    /// they are found: with and without a time cell, each kind in turn.
    #[test]
    fn kind_counts_and_finite_numbers() {
        let cells = [
            CellRef::Num(1.5),
            CellRef::Empty,
            CellRef::Text("on"),
            CellRef::Num(f64::NAN),
            CellRef::Num(-0.0),
            CellRef::Num(f64::INFINITY),
            CellRef::Text("off"),
        ];
        let mut col = DataColumn::default();
        for (i, c) in cells.iter().enumerate() {
            col.push(i, *c);
        }
        assert_eq!(col.kind_counts(), [4, 0, 0, 2]);
        let mut col = col.into_finite_numbers().unwrap_err();
        // A time of day and a date-time: the per-row path counts them.
        col.push(7, CellRef::TimeOfDay(3600.0));
        col.push(8, CellRef::DateTime(1e9));
        assert_eq!(col.kind_counts(), [4, 1, 1, 2]);
        assert!(col.into_finite_numbers().is_err());
        let mut plain = DataColumn::default();
        for (i, v) in [1.0, -2.5, 1e300, 0.0].into_iter().enumerate() {
            plain.push(i, CellRef::Num(v));
        }
        assert_eq!(plain.kind_counts(), [4, 0, 0, 0]);
        assert_eq!(
            plain.into_finite_numbers().unwrap(),
            [1.0, -2.5, 1e300, 0.0]
        );
        for bad in [CellRef::Empty, CellRef::Num(f64::NAN), CellRef::Text("x")] {
            let mut c = DataColumn::default();
            c.push(0, CellRef::Num(1.0));
            c.push(1, bad);
            assert!(c.into_finite_numbers().is_err());
        }
    }
}
