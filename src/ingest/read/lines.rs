//! The line filter: which lines of a text log may hold data. Blank and
//! `#` lines are dropped, PLX-DAQ command words (`CLEARDATA`,
//! `RESETTIMER`, `ROW,SET`, ...) dropped, the `DATA,` word stripped and
//! the `LABEL` line taken aside as the header, each counted in
//! [`LineStats`].

use crate::error::Location;

/// PLX-DAQ words that are commands, not data (the sketch's `Serial.println`
/// lines that the logger would normally consume).
const PLX_COMMANDS: &[&str] = &[
    "CLEARDATA",
    "CLEARSHEET",
    "CLEARRANGE",
    "RESETTIMER",
    "ROW",
    "CELL",
    "MSG",
    "BEEP",
    "SAVEWORKBOOK",
    "SAVEWORKBOOKAS",
    "FORCEEXCELQUIT",
    "DONE",
    "PAUSELOGGING",
    "RESUMELOGGING",
    "STOPLOGGING",
    "CUSTOMBOX1",
    "CUSTOMBOX2",
    "CUSTOMBOX3",
    "GET",
    "CLEARDATA,",
];

/// What the line filter met besides data lines.
#[derive(Default)]
pub(super) struct LineStats<'a> {
    /// The last PLX-DAQ `LABEL` line: where it is and what follows the word.
    pub(super) label: Option<(Location, &'a str)>,
    /// PLX-DAQ command lines dropped.
    pub(super) plx_commands: usize,
    /// `DATA,` words stripped.
    pub(super) data_prefix: usize,
    /// `#` lines dropped.
    pub(super) comments: usize,
    /// Lines passed on.
    pub(super) lines: usize,
}

impl<'a> LineStats<'a> {
    /// Add the counts of the lines after these (`later`); its `LABEL` line,
    /// if any, is the later one.
    pub(super) fn add(&mut self, later: LineStats<'a>) {
        if later.label.is_some() {
            self.label = later.label;
        }
        self.plx_commands += later.plx_commands;
        self.data_prefix += later.data_prefix;
        self.comments += later.comments;
        self.lines += later.lines;
    }
}

/// Is `head` (the first field of a line) the PLX-DAQ word `word`?
fn is_word(head: &str, word: &str) -> bool {
    head.trim().eq_ignore_ascii_case(word)
}

/// The line filter, for line `n` (1-based) as split at `\n`: the line to
/// parse if it may hold data, else `None`. Blank and `#` lines are
/// dropped, PLX-DAQ command words dropped, the `DATA,` word stripped and
/// the `LABEL` line taken aside; `st` counts them. Both paths of the
/// reader run every line through it, one line at a time, so that no list
/// of all lines is ever held.
#[inline]
pub(super) fn filter_line<'a>(raw: &'a str, n: usize, st: &mut LineStats<'a>) -> Option<&'a str> {
    let line = raw.trim_end_matches('\r').trim_start_matches('\u{feff}');
    // A line that opens with a digit, a sign or a point is neither blank,
    // nor a comment, nor a PLX-DAQ word (all of which open otherwise).
    if line
        .as_bytes()
        .first()
        .is_some_and(|&b| b.is_ascii_digit() || matches!(b, b'-' | b'+' | b'.'))
    {
        st.lines += 1;
        return Some(line);
    }
    filter_other_line(line, n, st)
}

/// [`filter_line`] for a line (its `\r` and BOM trimmed) that does not
/// open like a number: a header, a comment, a PLX-DAQ word (a `DATA,`
/// line among them) or a line that opens with a quote or a space. Kept
/// out of line, so that the test for a number inlines where it is called.
#[inline(never)]
fn filter_other_line<'a>(line: &'a str, n: usize, st: &mut LineStats<'a>) -> Option<&'a str> {
    let t = line.trim();
    if t.is_empty() {
        return None;
    }
    if t.starts_with('#') {
        st.comments += 1;
        return None;
    }
    let head = t.split([',', ';', '\t']).next().unwrap_or("");
    // Every PLX-DAQ word opens with an ASCII letter.
    if head.len() <= 16 && t.as_bytes()[0].is_ascii_alphabetic() {
        if is_word(head, "LABEL") {
            let rest = t.split_once([',', ';', '\t']).map_or("", |(_, r)| r);
            st.label = Some((Location::Line(n), rest));
            return None;
        }
        if is_word(head, "DATA") {
            st.data_prefix += 1;
            st.lines += 1;
            return Some(t.split_once([',', ';', '\t']).map_or("", |(_, r)| r));
        }
        if PLX_COMMANDS.iter().any(|w| is_word(head, w)) {
            st.plx_commands += 1;
            return None;
        }
    }
    st.lines += 1;
    Some(line)
}
