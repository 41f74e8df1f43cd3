//! A log's bytes: a large file mapped from the page cache (no copy, and
//! no fresh memory to fault in), a small one read; a pipe is read to at
//! most one byte past [`MAX_FILE_BYTES`], so that it cannot fill memory.

use std::path::Path;

use crate::ingest::MAX_FILE_BYTES;

/// A log's bytes, as [`read_file`] gives them.
pub(crate) enum FileBytes {
    /// A large file, mapped from the page cache.
    Mapped(memmap2::Mmap),
    /// A small file, read.
    Read(Vec<u8>),
}

impl std::ops::Deref for FileBytes {
    type Target = [u8];
    fn deref(&self) -> &[u8] {
        match self {
            Self::Mapped(m) => m,
            Self::Read(v) => v,
        }
    }
}

/// Files from this size are mapped rather than read.
const MAP_BYTES: u64 = 4 << 20;

/// The bytes of the file at `path`. A large one is mapped: no copy, and
/// no fresh memory to fault in (which costs more than the parse of a
/// clean log). Its pages are mapped in as they are first read, by the
/// UTF-8 check (on the pool's threads, for a text of several of its
/// pieces), rather than all up front on one thread.
/// Like every reader that maps files (ripgrep's, polars'), this trusts
/// that no other program truncates the log while it is read.
pub(crate) fn read_file(path: &Path) -> std::io::Result<FileBytes> {
    let f = std::fs::File::open(path)?;
    if f.metadata()?.len() >= MAP_BYTES {
        // SAFETY: the map is read-only and private, and lives no longer
        // than the read of the log; see above for the one assumption.
        let map = unsafe { memmap2::MmapOptions::new().map_copy_read_only(&f) };
        if let Ok(m) = map {
            return Ok(FileBytes::Mapped(m));
        }
    }
    // At most one byte past the limit, so that a pipe cannot fill memory.
    let mut v = Vec::new();
    std::io::Read::read_to_end(&mut std::io::Read::take(&f, MAX_FILE_BYTES + 1), &mut v)?;
    Ok(FileBytes::Read(v))
}
