//! The fast path of the text reader: the regular data region of a log,
//! read in parallel chunks straight into the column store.
//!
//! The sniffer has the dialect and, from its sample, the data's width and
//! which columns hold times. [`scan()`] cuts the text into chunks at line
//! ends and runs them on the rayon pool ([`scan`](mod@scan)). A line of
//! plain numbers is parsed up to its line break in one go
//! ([`fields::plain_line`]; on x86-64 with AVX2 a line of up to 63 bytes
//! is read from byte-class masks first, by [`masked`], which leaves any
//! line it is unsure of to `plain_line`); every other line goes through the
//! line filter ([`filter_line`](super::lines::filter_line)) first. A data
//! line whose fields are all plain numbers, times or empty, and that is no
//! wider than the sample's data, is *regular* ([`fields`]): its numbers are
//! parsed by `fast-float2` (correctly rounded, so bit for bit what
//! `str::parse` gives) and written into the column store at its line's
//! slot, with no trim, no copy and no cell. Every other line (quotes,
//! spaces around a field, text, `nan`, `inf`, a row wider than the data,
//! ...) is *irregular* and takes the careful path:
//! [`Dialect::parse`](super::dialect::Dialect::parse) and
//! [`RowInfo::of`](crate::ingest::table::RowInfo::of) describe it, and its
//! cells are parsed again after [`shape`](crate::ingest::table::shape) has
//! chosen the rows. Either way each line's description is exactly the one
//! the careful path gives, so the header, the kept rows and every skip
//! reason are decided as before, and a cell's error names its line.
//! [`Scan::into_block`] then moves the kept rows together, in place
//! ([`gather`]).

mod fields;
mod gather;
mod line_runs;
#[cfg(target_arch = "x86_64")]
mod masked;
mod scan;

pub(crate) use scan::{scan, Scan};
