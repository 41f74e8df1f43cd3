//! Atomic file output: write `.name.tmp-<pid>-<n>` beside the target, flush,
//! then rename over the target (a rename within one directory is atomic on
//! POSIX file systems). On any error the temporary file is removed. CSVs
//! go through [`CsvWriter`].

mod csv;

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

pub use csv::CsvWriter;

use crate::error::Error;

static COUNTER: AtomicUsize = AtomicUsize::new(0);

/// A temporary path beside `target`, unique within this process.
pub fn temp_path(target: &Path) -> PathBuf {
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let name = target
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    target.with_file_name(format!(".{name}.tmp-{}-{n}", std::process::id()))
}

/// Write `target` atomically with the bytes `fill` produces.
pub fn write_atomic(
    target: &Path,
    fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), Error> {
    let tmp = temp_path(target);
    let res = (|| {
        let f = Writeback::new(std::fs::File::create(&tmp)?);
        let mut w = std::io::BufWriter::new(f);
        fill(&mut w)?;
        let f = w.into_inner().map_err(|e| e.into_error())?;
        f.file.sync_all()?;
        std::fs::rename(&tmp, target)
    })();
    res.map_err(|source| {
        let _ = std::fs::remove_file(&tmp);
        Error::Output {
            path: target.to_path_buf(),
            source,
        }
    })
}

/// A file being written that has the kernel start writing back each
/// `WRITEBACK_BYTES` as they arrive, so that the disk works while the rest
/// is formatted and the closing sync waits for the tail alone.
struct Writeback {
    file: std::fs::File,
    written: u64,
    started: u64,
}

/// How much is written before its write-back is started.
const WRITEBACK_BYTES: u64 = 8 << 20;

impl Writeback {
    fn new(file: std::fs::File) -> Self {
        Self {
            file,
            written: 0,
            started: 0,
        }
    }
}

impl Write for Writeback {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.file.write(buf)?;
        self.written += n as u64;
        if self.written - self.started >= WRITEBACK_BYTES {
            start_writeback(&self.file, self.started, self.written - self.started);
            self.started = self.written;
        }
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.file.flush()
    }
}

/// Start (not wait for) the write-back of `len` bytes of `file` from
/// `offset`: `sync_file_range(SYNC_FILE_RANGE_WRITE)`. Advisory: a
/// failure shows in the closing `fsync`.
#[cfg(target_os = "linux")]
fn start_writeback(file: &std::fs::File, offset: u64, len: u64) {
    use std::os::fd::AsRawFd;
    let (Ok(offset), Ok(len)) = (i64::try_from(offset), i64::try_from(len)) else {
        return;
    };
    // SAFETY: the descriptor is open for the call, which only queues I/O.
    unsafe {
        libc::sync_file_range(file.as_raw_fd(), offset, len, libc::SYNC_FILE_RANGE_WRITE);
    }
}

#[cfg(not(target_os = "linux"))]
fn start_writeback(_: &std::fs::File, _: u64, _: u64) {}

/// Write a CSV atomically, its rows written by `fill` through a
/// [`CsvWriter`].
pub fn write_csv_with(
    target: &Path,
    fill: impl FnOnce(&mut CsvWriter<&mut dyn Write>) -> std::io::Result<()>,
) -> Result<(), Error> {
    write_atomic(target, |w| {
        let mut csv = CsvWriter::new(w);
        fill(&mut csv)?;
        csv.finish().map(|_| ())
    })
}

/// Write named columns as CSV (`header` row, then one row per sample, values
/// in Rust's shortest round-trip form so nothing is lost).
pub fn write_csv(target: &Path, header: &[&str], columns: &[&[f64]]) -> Result<(), Error> {
    let n = columns.first().map_or(0, |c| c.len());
    if columns.iter().any(|c| c.len() != n) || header.len() != columns.len() {
        return Err(Error::Internal(format!(
            "write_csv {}: {} names for {} columns of unequal length",
            target.display(),
            header.len(),
            columns.len()
        )));
    }
    write_csv_with(target, |w| {
        for h in header {
            w.text(h);
        }
        w.end()?;
        w.columns(columns)
    })
}
