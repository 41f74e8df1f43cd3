//! Row descriptions for the shape: [`RowInfo`], what the header search
//! needs to know of a row in 4 bytes, and [`RowInfos`], a table's rows in
//! runs of rows described alike; and [`RowSet`], the rows chosen.

use rayon::prelude::*;

use super::cell::Cell;

/// What [`shape`](super::shape()) needs to know of a row, in 4 bytes (a log has millions
/// of rows): its width up to the last non-empty cell (at most 2^30 - 1),
/// whether it is data-like (at least half of the non-empty cells are
/// numbers or times, and one is) and whether it is text-like (text cells
/// only, empties allowed, and at least one).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RowInfo(pub(super) u32);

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
/// [`MAX_FILE_BYTES`](crate::ingest::MAX_FILE_BYTES), a sheet 2^20 rows.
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
    pub(super) fn runs_from(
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

#[cfg(test)]
mod tests {
    use super::*;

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
