//! The raw table: rows of typed cells with their source location, as read
//! from text or a workbook, before columns get roles. [`shape`] finds the
//! header and the data block and records every skipped row with its reason.

use std::collections::BTreeMap;

use rayon::prelude::*;

use super::Format;

pub use crate::error::{column_letters, Location};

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
            Cell::Text(s) => super::text::truncate(s, 80),
            Cell::TimeOfDay(s) => format!("time of day {s} s"),
            Cell::DateTime(s) => format!("date-time {s} s"),
        }
    }
}

/// A borrowed view of one cell of a [`DataBlock`].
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

/// What [`shape`] needs to know of a row, in 4 bytes (a log has millions
/// of rows): its width up to the last non-empty cell (at most 2^30 - 1),
/// whether it is data-like (at least half of the non-empty cells are
/// numbers or times, and one is) and whether it is text-like (text cells
/// only, empties allowed, and at least one).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RowInfo(u32);

impl RowInfo {
    const DATA: u32 = 1 << 31;
    const TEXT: u32 = 1 << 30;
    const WIDTH: u32 = (1 << 30) - 1;

    /// A row `width` wide (saturated), data-like or text-like.
    pub fn new(width: usize, data_like: bool, text_like: bool) -> Self {
        let w = u32::try_from(width).unwrap_or(u32::MAX).min(Self::WIDTH);
        Self(w | if data_like { Self::DATA } else { 0 } | if text_like { Self::TEXT } else { 0 })
    }
    /// The description of a row of `cells`.
    pub fn of(cells: &[Cell]) -> Self {
        Self::new(width(cells), data_like(cells), text_like(cells))
    }
    /// Up to the last non-empty cell.
    pub fn width(self) -> usize {
        (self.0 & Self::WIDTH) as usize
    }
    /// At least half of the non-empty cells are numbers or times, and one is.
    pub fn data_like(self) -> bool {
        self.0 & Self::DATA != 0
    }
    /// Text cells only (empties allowed), and at least one.
    pub fn text_like(self) -> bool {
        self.0 & Self::TEXT != 0
    }
}

/// The descriptions of a table's rows, in runs of rows described alike: a
/// clean log's data region is one run, where a description a row would
/// cost 4 bytes a row (8 MB for a 2,000,000-row log). A run costs 8 bytes,
/// so a log whose every row differs from the one before costs twice that.
/// Rows are counted in 32 bits: a log is at most
/// [`MAX_FILE_BYTES`](super::MAX_FILE_BYTES), a sheet 2^20 rows.
#[derive(Debug, Default, Clone, PartialEq, Eq)]
pub struct RowInfos {
    /// Where each run starts, by row, and its rows' description; no two
    /// runs in a row are alike.
    runs: Vec<(u32, RowInfo)>,
    /// Rows in all.
    len: usize,
}

impl RowInfos {
    /// Rows in all.
    pub fn len(&self) -> usize {
        self.len
    }
    /// Append a row described by `r`.
    #[inline(always)]
    pub fn push(&mut self, r: RowInfo) {
        if self.runs.last().map(|x| x.1) != Some(r) {
            self.runs.push((self.len as u32, r));
        }
        self.len += 1;
    }

    /// Append `other`'s rows.
    pub fn append(&mut self, other: &RowInfos) {
        for &(at, r) in &other.runs {
            if !(at == 0 && self.runs.last().map(|x| x.1) == Some(r)) {
                self.runs.push(((self.len + at as usize) as u32, r));
            }
        }
        self.len += other.len;
    }

    /// Row `i`'s description (`i < len`).
    pub fn get(&self, i: usize) -> RowInfo {
        debug_assert!(i < self.len, "row {i} of {}", self.len);
        self.runs[self.runs.partition_point(|r| r.0 as usize <= i) - 1].1
    }

    /// The runs from the first row on: their rows and description.
    pub fn runs(&self) -> impl DoubleEndedIterator<Item = (std::ops::Range<usize>, RowInfo)> + '_ {
        self.runs.iter().enumerate().map(|(k, &(at, r))| {
            let end = self.runs.get(k + 1).map_or(self.len, |x| x.0 as usize);
            (at as usize..end, r)
        })
    }

    /// The runs over rows `from..`, the first cut to start there.
    fn runs_from(
        &self,
        from: usize,
    ) -> impl DoubleEndedIterator<Item = (std::ops::Range<usize>, RowInfo)> + '_ {
        self.runs()
            .filter(move |(r, _)| r.end > from)
            .map(move |(r, info)| (r.start.max(from)..r.end, info))
    }
}

impl FromIterator<RowInfo> for RowInfos {
    fn from_iter<I: IntoIterator<Item = RowInfo>>(iter: I) -> Self {
        let mut v = Self::default();
        iter.into_iter().for_each(|r| v.push(r));
        v
    }
}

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
pub(super) const EMPTY_BITS: u64 = 0x7FF1_0000_0000_0000;
const TEXT_TAG: u64 = 0x7FF2_0000_0000_0000;
/// Per-row kinds of a column that holds time cells.
pub(super) const KIND_VALUE: u8 = 0;
/// A time-of-day cell's kind.
pub(super) const KIND_TOD: u8 = 1;
/// A date-time cell's kind.
pub(super) const KIND_DATETIME: u8 = 2;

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
    pub(super) fn from_parts(values: Vec<f64>, kinds: Option<Vec<u8>>) -> Self {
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
    pub(super) fn set(&mut self, i: usize, cell: CellRef<'_>) {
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
            .par_chunks(super::POOL_CHUNK)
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
            .par_chunks(super::POOL_CHUNK)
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
/// so a million-row log costs about what its numbers do (a row of
/// `Vec<Cell>` cost ~30 bytes a cell).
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
    pub(super) fn from_lines(lines: Vec<u32>, cols: Vec<DataColumn>) -> Self {
        debug_assert!(cols.iter().all(|c| c.len() == lines.len()));
        Self {
            locs: RowLocs::Lines(lines),
            cols,
        }
    }

    /// A block of text rows on consecutive lines from line `first`, and
    /// their `cols`, each as long.
    pub(super) fn from_span(first: u32, cols: Vec<DataColumn>) -> Self {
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
    pub(super) fn row_cells(&self, i: usize) -> Vec<Cell> {
        let mut cells: Vec<Cell> = self.cols.iter().map(|c| c.get(i).to_cell()).collect();
        while matches!(cells.last(), Some(Cell::Empty)) {
            cells.pop();
        }
        cells
    }

    /// Keep only rows `keep` and the first `width` columns, moved together
    /// in place.
    pub(super) fn keep_rows(&mut self, keep: &RowSet, width: usize) {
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

/// Is a row "data-like": at least half of its non-empty cells are numbers or
/// times, and at least one is.
fn data_like(cells: &[Cell]) -> bool {
    let non_empty = cells.iter().filter(|c| !c.is_empty()).count();
    let data = cells.iter().filter(|c| c.is_data()).count();
    data > 0 && 2 * data >= non_empty
}

fn width(cells: &[Cell]) -> usize {
    cells
        .iter()
        .rposition(|c| !c.is_empty())
        .map_or(0, |i| i + 1)
}

/// Candidate header row: text cells only (empties allowed).
fn text_like(cells: &[Cell]) -> bool {
    cells.iter().any(|c| matches!(c, Cell::Text(_)))
        && cells
            .iter()
            .all(|c| matches!(c, Cell::Text(_) | Cell::Empty))
}

/// Rows chosen among those described, by index, ascending: a span (a
/// clean log's data rows, with no list of 4 bytes a row) or a list.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RowSet {
    /// Every row in the range.
    Span(std::ops::Range<u32>),
    /// These rows, ascending.
    List(Vec<u32>),
}

impl Default for RowSet {
    fn default() -> Self {
        Self::List(Vec::new())
    }
}

impl RowSet {
    /// How many rows.
    pub fn len(&self) -> usize {
        match self {
            Self::Span(r) => r.len(),
            Self::List(v) => v.len(),
        }
    }
    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// The rows as a list.
    pub fn into_list(self) -> Vec<u32> {
        match self {
            Self::Span(r) => r.into_par_iter().collect(),
            Self::List(v) => v,
        }
    }
}

/// A header with fewer names than the data rows have fields: which name
/// belongs to which field is unsure unless the roles are named.
#[derive(Debug, Clone)]
pub struct ShortHeader {
    /// Where the header is.
    pub loc: Location,
    /// Its names, joined by commas.
    pub header: String,
    /// How many columns it names.
    pub names: usize,
    /// How many fields the data rows hold.
    pub fields: usize,
}

impl ShortHeader {
    /// The error for the log at `path`.
    pub fn error(&self, path: &std::path::Path) -> super::IngestError {
        super::IngestError::HeaderShort {
            path: path.to_path_buf(),
            loc: self.loc.clone(),
            header: self.header.clone(),
            names: self.names,
            fields: self.fields,
        }
    }
}

/// What [`shape`] found: the header, which rows are data, and why the
/// others were skipped.
pub struct Shaped {
    /// The header row's location and cell texts, if there is one.
    pub header: Option<(Location, Vec<String>)>,
    /// Indices of the data rows.
    pub keep: RowSet,
    /// The widest data row.
    pub width: usize,
    /// The most common width of the data rows.
    pub common: usize,
    /// Skipped rows, counted by reason.
    pub skipped: BTreeMap<String, usize>,
    /// The first header met among the data rows that differs from
    /// `header` (its location and cell texts), with whether it only
    /// orders the same columns otherwise.
    pub changed_header: Option<(Location, Vec<String>, bool)>,
}

impl Shaped {
    /// A header with fewer names than the most common data row has fields
    /// (empty names past the last one do not count).
    pub fn header_short(&self) -> Option<ShortHeader> {
        let (loc, h) = self.header.as_ref()?;
        let names = h
            .iter()
            .rposition(|s| !s.trim().is_empty())
            .map_or(0, |i| i + 1);
        (names < self.common).then(|| ShortHeader {
            loc: loc.clone(),
            header: h[..names].join(","),
            names,
            fields: self.common,
        })
    }

    /// The error for a header that changes in the middle of the data.
    pub fn header_change(&self, path: &std::path::Path) -> Option<super::IngestError> {
        let ((loc, found, reordered), (header_loc, header)) =
            (self.changed_header.as_ref()?, self.header.as_ref()?);
        Some(super::IngestError::HeaderChanged {
            path: path.to_path_buf(),
            loc: loc.clone(),
            found: found.join(","),
            how: if *reordered {
                "orders its columns otherwise"
            } else {
                "names other columns"
            },
            header_loc: header_loc.clone(),
            header: header.join(","),
        })
    }
}

/// Find the header and the data block among rows described by `info`;
/// `row(i)` gives the location and cells of row `i` (asked only for the few
/// text-only rows that may be a header).
///
/// The data width is the most common width among data-like rows. The header
/// is the last text-only row before the first data row of that width (or a
/// PLX-DAQ `LABEL` row given as `label`). Rows before the header are a
/// preamble; rows after it that do not have the data's shape are skipped
/// with a reason (banner or boot noise, a repeated header, a truncated last
/// line, notes below the data). A text row among the data that orders
/// the header's names otherwise, or names every data column otherwise with
/// names most of which `names_a_column` knows, is a changed header.
pub fn shape(
    info: &RowInfos,
    row: impl Fn(usize) -> (Location, Vec<Cell>),
    label: Option<(Location, Vec<String>)>,
    names_a_column: &dyn Fn(&str) -> bool,
) -> Shaped {
    let mut skipped: BTreeMap<String, usize> = BTreeMap::new();
    let data_width = common_width(info);
    let first = |like: &dyn Fn(RowInfo) -> bool| info.runs().find(|r| like(r.1)).map(|r| r.0.start);
    let Some(first_data) = first(&|r| is_data(&r, data_width)) else {
        // No data rows: report a header if there is one, for a clear message.
        let header = label.or_else(|| {
            first(&|r| r.text_like()).map(|i| {
                let (loc, cells) = row(i);
                (loc, cell_texts(&cells))
            })
        });
        return Shaped {
            header,
            keep: RowSet::default(),
            width: 0,
            common: 0,
            skipped,
            changed_header: None,
        };
    };
    let header = find_header(info, &row, label, first_data, data_width, &mut skipped);
    let header_norm: Option<Vec<String>> = header
        .as_ref()
        .map(|(_, h)| h.iter().map(|s| s.trim().to_ascii_lowercase()).collect());
    let first_header = header_norm.as_deref().map(|norm| FirstHeader {
        norm,
        names_a_column,
    });
    let kept = keep_data_rows(
        info,
        &row,
        first_data,
        data_width,
        first_header.as_ref(),
        &mut skipped,
    );
    skipped.retain(|_, n| *n > 0);
    Shaped {
        header,
        keep: kept.keep,
        width: kept.widest,
        common: data_width,
        skipped,
        changed_header: kept.changed_header,
    }
}

/// The most common width among data-like rows; ties go to the wider one.
/// Widths under 64 are counted in an array (a log has millions of rows
/// and a handful of widths), wider ones in a map; a run of rows alike is
/// counted at once.
pub(super) fn common_width(info: &RowInfos) -> usize {
    let mut small = [0usize; 64];
    let mut wide: BTreeMap<usize, usize> = BTreeMap::new();
    for (rows, r) in info.runs() {
        let run = rows.len();
        if !r.data_like() {
            continue;
        }
        match small.get_mut(r.width()) {
            Some(n) => *n += run,
            None => *wide.entry(r.width()).or_default() += run,
        }
    }
    small
        .iter()
        .enumerate()
        .filter(|(_, n)| **n > 0)
        .map(|(w, n)| (w, *n))
        .chain(wide)
        .max_by_key(|&(w, n)| (n, w))
        .map(|(w, _)| w)
        .unwrap_or(0)
}

/// A data row: data-like and at least `data_width` wide.
fn is_data(r: &RowInfo, data_width: usize) -> bool {
    r.data_like() && r.width() >= data_width
}

/// The header: `label`, else the last text-only row before `first_data` if
/// it names at least half of the data columns. An unusable header line and
/// the preamble go into `skipped`.
fn find_header(
    info: &RowInfos,
    row: &impl Fn(usize) -> (Location, Vec<Cell>),
    label: Option<(Location, Vec<String>)>,
    first_data: usize,
    data_width: usize,
    skipped: &mut BTreeMap<String, usize>,
) -> Option<(Location, Vec<String>)> {
    let mut header = label;
    let mut header_idx = None;
    if header.is_none() {
        let before = info.runs().rev().filter(|r| r.0.start < first_data);
        let last_text = before
            .filter(|r| r.1.text_like())
            .map(|r| r.0.end.min(first_data) - 1)
            .next();
        if let Some(i) = last_text {
            let (loc, cells) = row(i);
            let named = cells.iter().filter(|c| !c.is_empty()).count();
            // A usable header names at least half of the data columns.
            if 2 * named >= data_width && info.get(i).width() <= data_width + 1 {
                header = Some((loc, cell_texts(&cells)));
            } else {
                *skipped
                    .entry(format!(
                        "banner or unusable header line ({named} of {data_width} columns named)"
                    ))
                    .or_default() += 1;
            }
            header_idx = Some(i);
        }
    }
    let preamble = match header_idx {
        Some(i) => (0..first_data).filter(|&j| j != i).count(),
        None => first_data,
    };
    if preamble > 0 {
        *skipped
            .entry("preamble before the data".into())
            .or_default() += preamble;
    }
    header
}

/// The header's names, trimmed and in lower case, and what tells a
/// column's name, for the rows below it that may repeat it.
struct FirstHeader<'h> {
    norm: &'h [String],
    names_a_column: &'h dyn Fn(&str) -> bool,
}

/// The data rows found by [`keep_data_rows`].
struct Kept {
    /// Indices of the data rows.
    keep: RowSet,
    /// The widest data row.
    widest: usize,
    /// The first other header among the data (see [`Shaped`]).
    changed_header: Option<(Location, Vec<String>, bool)>,
}

/// The widest of the rows `info` from `from` on where every one's
/// description lies in `range`, else `None`.
fn widest_if_all_in(
    info: &RowInfos,
    from: usize,
    range: &std::ops::RangeInclusive<u32>,
) -> Option<usize> {
    info.runs_from(from).try_fold(0, |w, (_, r)| {
        range.contains(&r.0).then(|| w.max(r.width()))
    })
}

/// Walk the rows from `first_data` on: keep the data rows, and count every
/// other row in `skipped` by its reason.
fn keep_data_rows(
    info: &RowInfos,
    row: &impl Fn(usize) -> (Location, Vec<Cell>),
    first_data: usize,
    data_width: usize,
    header: Option<&FirstHeader<'_>>,
    skipped: &mut BTreeMap<String, usize>,
) -> Kept {
    let n = info.len();
    // A data row, kept: data-like (never text-like as well) and from
    // `data_width` to the overlong bound wide, in one comparison of its
    // description. Cells past the data's width (a status word on one row)
    // belong to columns that are mostly empty; the columns stage sorts
    // them out.
    let data_rows =
        RowInfo::new(data_width, true, false).0..=RowInfo::new(2 * data_width + 8, true, false).0;
    if let Some(widest) = widest_if_all_in(info, first_data, &data_rows) {
        // A clean log: every row from the first data row on is kept.
        let keep = RowSet::Span(first_data as u32..n as u32);
        return Kept {
            keep,
            widest,
            changed_header: None,
        };
    }
    let last_data = info
        .runs()
        .rev()
        .find(|r| is_data(&r.1, data_width))
        .map_or(first_data, |r| r.0.end - 1);
    let mut keep = Vec::with_capacity(n - first_data);
    let mut widest = 0;
    let mut changed_header = None;
    for (rows, r) in info.runs_from(first_data) {
        if data_rows.contains(&r.0) {
            keep.extend(rows.start as u32..rows.end as u32);
            widest = widest.max(r.width());
            continue;
        }
        if r.width() == 0 {
            *skipped.entry("empty row".into()).or_default() += rows.len();
            continue;
        }
        for i in rows {
            let other = skip_row(i, r, (n, last_data, data_width), row, header, skipped);
            changed_header = changed_header.or(other);
        }
    }
    Kept {
        keep: RowSet::List(keep),
        widest,
        changed_header,
    }
}

/// Count row `i`, described by `r` and not kept, in `skipped` by its
/// reason; `n` rows in all, the last data row `last_data`. A changed
/// header among the data (see [`shape`]) is returned as well.
fn skip_row(
    i: usize,
    r: RowInfo,
    (n, last_data, data_width): (usize, usize, usize),
    row: &impl Fn(usize) -> (Location, Vec<Cell>),
    header: Option<&FirstHeader<'_>>,
    skipped: &mut BTreeMap<String, usize>,
) -> Option<(Location, Vec<String>, bool)> {
    let w = r.width();
    if is_data(&r, data_width) && w > 2 * data_width + 8 {
        // Far wider than the data (run-together lines, a dump): kept, it
        // would add a column for every field to every row.
        *skipped
            .entry(format!(
                "overlong row (over {} fields; the data has {data_width})",
                2 * data_width + 8
            ))
            .or_default() += 1;
        return None;
    }
    let last_row = i == n - 1;
    let mut changed = None;
    let reason = skip_reason(&r, i > last_data, last_row, data_width, || {
        let Some(h) = header else {
            return false;
        };
        let (loc, cells) = row(i);
        let texts = cell_texts(&cells);
        let norm: Vec<String> = texts
            .iter()
            .map(|s| s.trim().to_ascii_lowercase())
            .collect();
        if norm == h.norm {
            return true;
        }
        changed = changed_header(&norm, h, data_width).map(|reordered| (loc, texts, reordered));
        false
    });
    *skipped.entry(reason).or_default() += 1;
    changed
}

/// Whether the text row `norm` (trimmed, in lower case; not the header)
/// changes the header `h` of data `data_width` wide: `Some(true)` where it
/// orders the header's names otherwise, `Some(false)` where it names every
/// data column with names most of which are known column names.
fn changed_header(norm: &[String], h: &FirstHeader<'_>, data_width: usize) -> Option<bool> {
    let sorted = |v: &[String]| {
        let mut v = v.to_vec();
        v.sort();
        v
    };
    if sorted(norm) == sorted(h.norm) {
        return Some(true);
    }
    let named: Vec<&String> = norm.iter().filter(|s| !s.is_empty()).collect();
    let known = named.iter().filter(|s| (h.names_a_column)(s)).count();
    (named.len() >= data_width && 2 * known > named.len()).then_some(false)
}

/// Why a non-data row `r` is skipped: below the data (`below`; a data-like
/// `last_row` is a truncated line), a repeated header (`repeats_header`,
/// asked only of text-only rows), a torn row, or noise.
fn skip_reason(
    r: &RowInfo,
    below: bool,
    last_row: bool,
    data_width: usize,
    repeats_header: impl FnOnce() -> bool,
) -> String {
    let w = r.width();
    if below {
        if r.data_like() && last_row {
            format!("truncated last line ({w} of {data_width} fields)")
        } else {
            "notes below the data".into()
        }
    } else if r.text_like() && repeats_header() {
        "repeated header".into()
    } else if r.data_like() {
        // A short data-like row in the middle is a torn line (a serial
        // overrun); it is not trusted.
        format!("torn row ({w} of {data_width} fields)")
    } else {
        "banner or noise line".into()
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

fn cell_texts(cells: &[Cell]) -> Vec<String> {
    cells
        .iter()
        .map(|c| match c {
            Cell::Text(s) => s.trim().to_string(),
            Cell::Empty => String::new(),
            other => other.describe(),
        })
        .collect()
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

    /// The most common data width, counted in runs: runs of every length,
    /// text rows between them, a tie going to the wider width, and widths
    /// past the array's 64.
    #[test]
    fn common_width_counts_runs() {
        let data = |w| RowInfo::new(w, true, false);
        let text = RowInfo::new(9, false, true);
        let mut info = vec![text];
        info.extend([data(3); 5]);
        info.extend([data(2), text, data(2), data(2)]);
        info.extend([text; 20]);
        info.extend([data(2); 2]);
        let width = |v: &[RowInfo]| common_width(&v.iter().copied().collect());
        assert_eq!(width(&info), 3, "5 of width 3 against 5 of 2, a tie");
        info.push(data(2));
        assert_eq!(width(&info), 2, "6 of width 2");
        info.extend([data(100); 7]);
        assert_eq!(width(&info), 100);
        assert_eq!(width(&[text, text]), 0);
        assert_eq!(width(&[]), 0);
    }

    /// Descriptions pushed in runs read back row by row, appended pieces
    /// give the runs of the whole, and the runs from a row on start there.
    #[test]
    fn row_infos_read_back_by_row_and_by_run() {
        let kinds = [
            RowInfo::new(3, true, false),
            RowInfo::new(2, true, false),
            RowInfo::new(4, false, true),
            RowInfo::new(0, false, false),
        ];
        let mut s: u64 = 11;
        let rows: Vec<RowInfo> = (0..3_000)
            .map(|_| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                // Mostly the data's description, with others between.
                kinds[if (s >> 60) < 12 {
                    0
                } else {
                    (s >> 62) as usize
                }]
            })
            .collect();
        let whole: RowInfos = rows.iter().copied().collect();
        assert_eq!(whole.len(), rows.len());
        assert!(
            whole.runs.len() < rows.len() / 2,
            "{} runs",
            whole.runs.len()
        );
        for (i, &r) in rows.iter().enumerate() {
            assert_eq!(whole.get(i), r, "row {i}");
        }
        for cut in [0, 1, 1_500, 2_999, 3_000] {
            let mut a: RowInfos = rows[..cut].iter().copied().collect();
            a.append(&rows[cut..].iter().copied().collect());
            assert_eq!(a, whole, "cut at {cut}");
            let from: Vec<RowInfo> = a
                .runs_from(cut)
                .flat_map(|(r, info)| r.map(move |_| info))
                .collect();
            assert_eq!(from, rows[cut..], "runs from {cut}");
        }
    }
}
