//! The 1-based line numbers of the lines a scan described, stored as runs
//! of consecutive lines: a clean log's data region is one run, so its
//! millions of lines cost one entry, where a number a line would cost 4
//! bytes a line (8 MB for a 2,000,000-row log). Only the lines the line
//! filter drops (comments, blank lines, PLX-DAQ commands) start new runs,
//! of 8 bytes each. Entries are counted in 32 bits: a log is at most
//! [`MAX_FILE_BYTES`](crate::ingest::MAX_FILE_BYTES).

/// Line numbers by entry, in runs: entry `i` of a run `(at, line)` is on
/// line `line + (i − at)`. The lines rise from entry to entry.
#[derive(Debug, Default, Clone, PartialEq, Eq)]
pub(super) struct LineRuns {
    /// Where each run starts, by entry, and its first line; `at` ascends.
    runs: Vec<(u32, u32)>,
    /// Entries in all.
    len: usize,
    /// The line that would continue the last run.
    next: Option<u32>,
}

impl LineRuns {
    /// Append an entry on `line`, past the last one's.
    #[inline(always)]
    pub(super) fn push(&mut self, line: u32) {
        if self.next != Some(line) {
            self.runs.push((self.len as u32, line));
        }
        self.len += 1;
        self.next = line.checked_add(1);
    }

    /// Append `other`'s entries, which lie past these.
    pub(super) fn append(&mut self, other: &LineRuns) {
        for &(at, line) in &other.runs {
            if !(at == 0 && self.next == Some(line)) {
                self.runs.push(((self.len + at as usize) as u32, line));
            }
        }
        self.len += other.len;
        if other.len > 0 {
            self.next = other.next;
        }
    }

    /// The run holding entry `i` (`i < len`).
    fn run_of(&self, i: usize) -> usize {
        debug_assert!(i < self.len, "entry {i} of {}", self.len);
        self.runs.partition_point(|r| r.0 as usize <= i) - 1
    }

    /// The line of entry `i`.
    pub(super) fn get(&self, i: usize) -> u32 {
        let (at, line) = self.runs[self.run_of(i)];
        line + (i - at as usize) as u32
    }

    /// The line of entry `start` where entries `start..end` lie on
    /// consecutive lines (one run), else `None`.
    pub(super) fn consecutive(&self, start: usize, end: usize) -> Option<u32> {
        if start >= end {
            return None;
        }
        let k = self.run_of(start);
        let run_end = self.runs.get(k + 1).map_or(self.len, |r| r.0 as usize);
        (end <= run_end).then(|| self.get(start))
    }

    /// The lines of the ascending entries `entries`, in place.
    pub(super) fn lines_of(&self, entries: &mut [u32]) {
        let Some(&first) = entries.first() else {
            return;
        };
        let mut k = self.run_of(first as usize);
        for e in entries {
            let i = *e as usize;
            while self.runs.get(k + 1).is_some_and(|r| r.0 as usize <= i) {
                k += 1;
            }
            let (at, line) = self.runs[k];
            *e = line + (i - at as usize) as u32;
        }
    }

    /// Every entry's line, in order.
    #[cfg(test)]
    pub(super) fn to_vec(&self) -> Vec<u32> {
        (0..self.len).map(|i| self.get(i)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Runs built, appended and read give the lines pushed, whichever way
    /// they are cut into pieces; a clean span is one run.
    #[test]
    fn runs_give_back_the_lines_pushed() {
        let mut lines: Vec<u32> = Vec::new();
        let mut s: u64 = 3;
        let mut line = 1u32;
        for _ in 0..5_000 {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            // Mostly consecutive, with skips of one to three lines.
            line += if (s >> 60) < 13 {
                1
            } else {
                1 + (s >> 62) as u32
            };
            lines.push(line);
        }
        for cut in [0, 1, 7, 2_500, 4_999, 5_000] {
            let (mut a, mut b) = (LineRuns::default(), LineRuns::default());
            lines[..cut].iter().for_each(|&l| a.push(l));
            lines[cut..].iter().for_each(|&l| b.push(l));
            a.append(&b);
            assert_eq!(a.to_vec(), lines, "cut at {cut}");
            let mut whole = LineRuns::default();
            lines.iter().for_each(|&l| whole.push(l));
            assert_eq!(a, whole, "cut at {cut}: the same runs as pushed whole");
            let mut picked: Vec<u32> = (0..5_000).step_by(7).collect();
            a.lines_of(&mut picked);
            let want: Vec<u32> = (0..5_000).step_by(7).map(|i| lines[i]).collect();
            assert_eq!(picked, want, "cut at {cut}");
        }
        let mut clean = LineRuns::default();
        (2..1_000_002).for_each(|l| clean.push(l));
        assert_eq!(clean.runs.len(), 1);
        assert_eq!(clean.consecutive(10, 1_000_000), Some(12));
        assert_eq!(clean.get(999_999), 1_000_001);
        let mut gap = clean.clone();
        gap.push(1_000_005);
        assert_eq!(gap.consecutive(0, 1_000_000), Some(2));
        assert_eq!(gap.consecutive(0, 1_000_001), None);
        assert_eq!(gap.consecutive(1_000_000, 1_000_001), Some(1_000_005));
    }

    /// Lines past `u32::MAX` saturate there, as the scan stores them; each
    /// such entry is a run of its own and reads back as pushed.
    #[test]
    fn saturated_lines_read_back() {
        let mut r = LineRuns::default();
        for l in [u32::MAX - 1, u32::MAX, u32::MAX, u32::MAX] {
            r.push(l);
        }
        assert_eq!(r.to_vec(), [u32::MAX - 1, u32::MAX, u32::MAX, u32::MAX]);
    }
}
