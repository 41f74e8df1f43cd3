//! The allocator the `drumval` binary runs on: the system's, with large
//! blocks backed by transparent huge pages where Linux offers them.
//!
//! A log of millions of rows lives in a few vectors of tens of megabytes
//! (the column store, the stamps, the sample index, the time grid), each
//! written once soon after it is allocated. The first write to each 4 KB
//! page is a page fault, and on a virtual machine a fault costs about as
//! much as parsing a row. With `madvise(MADV_HUGEPAGE)` the aligned 2 MB
//! stretches of a block are faulted in whole when first written: one fault
//! instead of 512 (docs/benchmarks.md, ingest, gives the measured effect).
//! Pages written before the advice keep their size: those of a block that
//! the system allocator serves from memory it already had, which it clears
//! (`alloc_zeroed`) or copies into (a moving `realloc`). The advice applies
//! where `/sys/kernel/mm/transparent_hugepage/enabled` is `madvise` or
//! `always`, and does nothing under `never` or on other systems. The
//! memory itself comes from, and goes back to, the system allocator; only
//! blocks of [`LARGE_BYTES`] and more are advised, so small blocks cost one
//! comparison more.

use std::alloc::{GlobalAlloc, Layout, System};

/// Blocks of at least this many bytes are advised: two huge pages, so that
/// at least one lies whole inside the block (its unaligned ends keep small
/// pages). A 500,000-row column is 4 MB.
pub const LARGE_BYTES: usize = 4 << 20;

/// The system allocator, with blocks of [`LARGE_BYTES`] or more advised to
/// use transparent huge pages (Linux). Install it with
/// `#[global_allocator] static A: drumval::alloc::LargePages = drumval::alloc::LargePages;`.
#[derive(Debug, Default, Clone, Copy)]
pub struct LargePages;

// SAFETY: every call goes to `System` with the same arguments; the advice
// only changes how the kernel backs pages the block already owns.
unsafe impl GlobalAlloc for LargePages {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's contract for `alloc`, passed on.
        let p = unsafe { System.alloc(layout) };
        advise(p, layout.size());
        p
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        // SAFETY: as for `alloc`.
        let p = unsafe { System.alloc_zeroed(layout) };
        advise(p, layout.size());
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `System` with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: `ptr` came from `System` with `layout`; the caller's
        // contract for `realloc`, passed on.
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        advise(p, new_size);
        p
    }
}

/// Advise the whole 2 MB pages inside `[p, p + len)` to be huge pages,
/// where the block is large.
#[inline]
fn advise(p: *mut u8, len: usize) {
    if len >= LARGE_BYTES && !p.is_null() {
        advise_huge(p as usize, len);
    }
}

#[cfg(target_os = "linux")]
fn advise_huge(start: usize, len: usize) {
    const HUGE: usize = 2 << 20;
    let first = start.div_ceil(HUGE) * HUGE;
    let end = (start + len) / HUGE * HUGE;
    if end > first {
        // SAFETY: the range lies inside a block this process owns;
        // MADV_HUGEPAGE changes no contents and may fail harmlessly
        // (an old kernel, or huge pages off), so its result is ignored.
        unsafe {
            libc::madvise(first as *mut libc::c_void, end - first, libc::MADV_HUGEPAGE);
        }
    }
}

#[cfg(not(target_os = "linux"))]
fn advise_huge(_start: usize, _len: usize) {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocks_large_and_small_keep_their_contents() {
        // Through the allocator by hand: a small block, a large one grown
        // past twice the threshold (realloc moves or extends it), and a
        // zeroed large one.
        let a = LargePages;
        unsafe {
            let small = Layout::from_size_align(64, 8).unwrap();
            let p = a.alloc(small);
            assert!(!p.is_null());
            p.write_bytes(7, 64);
            assert_eq!(*p.add(63), 7);
            a.dealloc(p, small);

            let big = Layout::from_size_align(LARGE_BYTES, 64).unwrap();
            let p = a.alloc(big);
            assert!(!p.is_null() && p as usize % 64 == 0);
            for i in (0..LARGE_BYTES).step_by(4096) {
                *p.add(i) = (i / 4096) as u8;
            }
            let q = a.realloc(p, big, 3 * LARGE_BYTES);
            assert!(!q.is_null());
            for i in (0..LARGE_BYTES).step_by(4096) {
                assert_eq!(*q.add(i), (i / 4096) as u8);
            }
            a.dealloc(q, Layout::from_size_align(3 * LARGE_BYTES, 64).unwrap());

            let z = a.alloc_zeroed(big);
            assert!((0..LARGE_BYTES).step_by(4093).all(|i| *z.add(i) == 0));
            a.dealloc(z, big);
        }
    }
}
