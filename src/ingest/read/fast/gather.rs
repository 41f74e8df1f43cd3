//! Pass 3 of the text reader: the rows the shape keeps, as a
//! [`DataBlock`]. The regular rows are moved together in place, from the
//! slot of their line (a row only ever moves up; rows on consecutive lines
//! move as one span and keep no list of lines), and the irregular ones
//! among them are parsed the careful way into their places.

use rayon::prelude::*;

use super::line_runs::LineRuns;
use super::scan::Scan;
use crate::ingest::table::{
    Cell, CellRef, DataBlock, DataColumn, Location, RowSet, EMPTY_BITS, KIND_VALUE,
};
use crate::ingest::POOL_CHUNK;

impl Scan<'_> {
    /// The location and cells of line `i` (of `info`) if it took the
    /// careful path, as `shape` asks of the header candidates (which are
    /// text, and so never regular).
    pub(crate) fn careful_row(&self, i: usize) -> (Location, Vec<Cell>) {
        let mut cells = Vec::new();
        match self.careful.binary_search_by_key(&i, |c| c.0) {
            Ok(k) => {
                self.plan.dialect.parse(self.careful[k].1, &mut cells);
                (Location::Line(self.lines.get(i) as usize), cells)
            }
            Err(_) => (Location::Line(0), cells),
        }
    }

    /// Pass 3: the rows `keep` (of `info`) as a [`DataBlock`] `width`
    /// wide. The regular rows are moved together where they lie (a row
    /// only ever moves up), the irregular ones parsed into their places.
    pub(crate) fn into_block(self, keep: RowSet, width: usize) -> DataBlock {
        let Scan {
            info,
            lines,
            careful,
            plan,
            cols,
            kinds,
            lead,
            ..
        } = self;
        drop(info);
        let (rows, irregular) = kept_lines(keep, &lines, &careful);
        let n = rows.len();
        let mut columns: Vec<DataColumn> = cols
            .into_par_iter()
            .zip(kinds)
            .take(width)
            .map(|(v, k)| gather(v, k, (&rows, lead), &irregular))
            .collect();
        while columns.len() < width {
            columns.push(DataColumn::from_parts(
                vec![f64::from_bits(EMPTY_BITS); n],
                None,
            ));
        }
        let mut cells = Vec::new();
        for &(r, l) in &irregular {
            plan.dialect.parse(l, &mut cells);
            for (j, col) in columns.iter_mut().enumerate() {
                col.set(r, cells.get(j).map_or(CellRef::Empty, Cell::as_ref));
            }
        }
        match rows {
            KeptLines::Span { first, .. } => DataBlock::from_span(first, columns),
            KeptLines::List(locs) => DataBlock::from_lines(locs, columns),
        }
    }
}

/// The lines of the rows a block keeps.
enum KeptLines {
    /// `len` rows on consecutive lines from `first`.
    Span { first: u32, len: usize },
    /// Each row's line, ascending.
    List(Vec<u32>),
}

impl KeptLines {
    fn len(&self) -> usize {
        match self {
            Self::Span { len, .. } => *len,
            Self::List(v) => v.len(),
        }
    }
}

/// The lines of the rows `keep` (entries of `lines`), and the kept rows
/// that took the careful path (by row, ascending), found in parallel spans
/// of the rows. Rows on consecutive lines keep no list.
fn kept_lines<'a>(
    keep: RowSet,
    lines: &LineRuns,
    careful: &[(usize, &'a str)],
) -> (KeptLines, Vec<(usize, &'a str)>) {
    if let RowSet::Span(r) = &keep {
        let (a, b) = (r.start as usize, r.end as usize);
        if let Some(first) = lines.consecutive(a, b) {
            let from = careful.partition_point(|x| x.0 < a);
            let to = careful.partition_point(|x| x.0 < b);
            let irregular = careful[from..to].iter().map(|&(i, l)| (i - a, l)).collect();
            return (KeptLines::Span { first, len: b - a }, irregular);
        }
    }
    let mut keep = keep.into_list();
    const SPAN: usize = POOL_CHUNK;
    let irregular = keep
        .par_chunks_mut(SPAN)
        .enumerate()
        .flat_map_iter(|(c, part)| {
            let mut found = Vec::new();
            let mut ci = careful.partition_point(|x| x.0 < part[0] as usize);
            for (j, &d) in part.iter().enumerate() {
                let i = d as usize;
                while careful.get(ci).is_some_and(|x| x.0 < i) {
                    ci += 1;
                }
                if careful.get(ci).is_some_and(|x| x.0 == i) {
                    found.push((c * SPAN + j, careful[ci].1));
                }
            }
            lines.lines_of(part);
            found
        })
        .collect();
    (KeptLines::List(keep), irregular)
}

/// Column `v` (and its kinds `k`) with each kept row `r` taken from the
/// slot of its line (slot `line − 1 − lead`; no kept row lies in the
/// `lead` lines), in place (the lines ascend and a row's slot is at or
/// after it, so no slot is read after it is written; rows of consecutive
/// lines move up together, and stay where they are from slot 0); the rows
/// `irregular` (ascending) then get an empty placeholder.
fn gather(
    mut v: Vec<f64>,
    mut k: Option<Vec<u8>>,
    (rows, lead): (&KeptLines, usize),
    irregular: &[(usize, &str)],
) -> DataColumn {
    let n = rows.len();
    let consecutive = match rows {
        KeptLines::Span { first, .. } => Some(*first),
        KeptLines::List(locs) => locs
            .last()
            .filter(|&&last| (last - locs[0]) as usize + 1 == locs.len())
            .map(|_| locs[0]),
    };
    if let Some(first) = consecutive {
        debug_assert!(first as usize > lead);
        let from = first as usize - 1 - lead;
        if from > 0 {
            v.copy_within(from..from + n, 0);
            if let Some(k) = &mut k {
                k.copy_within(from..from + n, 0);
            }
        }
    } else if let KeptLines::List(locs) = rows {
        debug_assert!(locs.first().is_none_or(|&l| l as usize > lead));
        for (r, &line) in locs.iter().enumerate() {
            let slot = line as usize - 1 - lead;
            v[r] = v[slot];
            if let Some(k) = &mut k {
                k[r] = k[slot];
            }
        }
    }
    for &(r, _) in irregular {
        v[r] = f64::from_bits(EMPTY_BITS);
        if let Some(k) = &mut k {
            k[r] = KIND_VALUE;
        }
    }
    v.truncate(n);
    if let Some(k) = &mut k {
        k.truncate(n);
    }
    DataColumn::from_parts(v, k)
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;

    /// Kept rows moved into place as a row-by-row copy moves them, for
    /// consecutive and for scattered lines, with placeholders for the
    /// irregular rows among them, with slots from line 1 and from line 2
    /// (a lead line), as a list and, where consecutive, as a span; values
    /// and kinds alike.
    #[test]
    fn gather_moves_rows_as_a_row_by_row_copy() {
        let slots: Vec<f64> = (0..40).map(|i| i as f64 * 1.5 - 7.0).collect();
        let kinds: Vec<u8> = (0..40).map(|i| (i % 3) as u8).collect();
        let all_locs: [&[u32]; 6] = [
            &[3, 4, 5, 6, 7, 8],
            &[2, 3, 4, 5],
            &[2, 3, 5, 9, 10, 30],
            &[1],
            &[2],
            &[],
        ];
        for lead in [0, 1] {
            for locs in all_locs
                .iter()
                .filter(|l| l.first().is_none_or(|&f| f > lead))
            {
                for irregular in [&[][..], &[(0usize, "x"), (2, "y")][..]] {
                    let irregular: Vec<(usize, &str)> = irregular
                        .iter()
                        .copied()
                        .filter(|x| x.0 < locs.len())
                        .collect();
                    let (mut v, mut k) = (Vec::new(), Vec::new());
                    for (r, &line) in locs.iter().enumerate() {
                        let s = (line - 1 - lead) as usize;
                        let placeholder = irregular.iter().any(|x| x.0 == r);
                        v.push(if placeholder {
                            f64::from_bits(EMPTY_BITS)
                        } else {
                            slots[s]
                        });
                        k.push(if placeholder { KIND_VALUE } else { kinds[s] });
                    }
                    let want = DataColumn::from_parts(v, Some(k));
                    let mut forms = vec![KeptLines::List(locs.to_vec())];
                    if locs.windows(2).all(|w| w[1] == w[0] + 1) && !locs.is_empty() {
                        forms.push(KeptLines::Span {
                            first: locs[0],
                            len: locs.len(),
                        });
                    }
                    for rows in &forms {
                        let got = gather(
                            slots.clone(),
                            Some(kinds.clone()),
                            (rows, lead as usize),
                            &irregular,
                        );
                        assert_eq!(got.len(), locs.len());
                        for r in 0..locs.len() {
                            assert_eq!(got.get(r), want.get(r), "{locs:?} lead {lead} row {r}");
                        }
                    }
                }
            }
        }
    }

    /// Kept rows across many of the row mapping's spans, careful ones
    /// among them (a field with a space before it, on either side of a
    /// span's edge) and skipped text rows between them (one just before a
    /// span's first row): every kept row's value lands at its place.
    #[test]
    fn careful_rows_across_spans_keep_their_places() {
        const SPAN: usize = POOL_CHUNK;
        let rows = 3 * SPAN + 1000;
        let careful = |i: usize| i % 997 == 5 || [SPAN - 1, SPAN, 2 * SPAN].contains(&i);
        let mut text = String::from("t,value\n");
        for i in 0..rows {
            if i % 1009 == 3 || i == 2 * SPAN {
                text.push_str("marker,here\n");
            }
            let t = i as f64 / 100.0;
            let space = if careful(i) { " " } else { "" };
            text.push_str(&format!("{t:.2},{space}{i}\n"));
        }
        let rec = crate::ingest::load_bytes(
            Path::new("spans.csv"),
            text.as_bytes(),
            &crate::ingest::IngestOptions::default(),
        )
        .unwrap();
        let value = rec.channel_by_name("value").unwrap();
        assert_eq!(value.data.len(), rows);
        for (i, v) in value.data.iter().enumerate() {
            assert_eq!(*v, i as f64, "row {i}");
        }
        assert_eq!(rec.time.len(), rows);
    }
}
