//! A global allocator that asks Linux for transparent huge pages on large
//! blocks: the system allocator, plus `madvise(MADV_HUGEPAGE)` on every block
//! of at least [`HUGE_MIN_BYTES`].
//!
//! Why: a cold `buyofu search` at 10^6 candidates spent more than half of its
//! time in the kernel, faulting in its column, row-map and catalogue vectors a
//! 4 KiB page at a time (about 140 MB: 35,000 faults, each with its memory
//! cgroup charge) and unmapping them at exit. With 2 MiB pages the same
//! memory is about 70 faults; `GLIBC_TUNABLES=glibc.malloc.hugetlb=1`, which
//! does the same inside glibc, took the query from 154 to 112 ms (median of 8,
//! alternated). Hot scans over the columns also miss the TLB less.
//!
//! Machines whose `transparent_hugepage/enabled` is `never` ignore the
//! advice; `always` needs none. Small blocks are left alone (a huge page for a
//! 100 KB vector would waste memory). Nothing else changes: the block comes
//! from [`std::alloc::System`] and goes back to it.

use std::alloc::{GlobalAlloc, Layout, System};

/// Blocks at least this large are advised (and only their whole 2 MiB pages).
pub const HUGE_MIN_BYTES: usize = 4 << 20;

/// Size of a transparent huge page on x86-64 and aarch64 Linux.
const HUGE_PAGE: usize = 2 << 20;

/// [`System`], with large blocks advised to use transparent huge pages.
#[derive(Debug, Default, Clone, Copy)]
pub struct HugePageAlloc;

#[cfg(target_os = "linux")]
fn advise(ptr: *mut u8, size: usize) {
    unsafe extern "C" {
        fn madvise(
            addr: *mut std::ffi::c_void,
            len: usize,
            advice: std::ffi::c_int,
        ) -> std::ffi::c_int;
    }
    /// `MADV_HUGEPAGE` of Linux's `<sys/mman.h>`.
    const MADV_HUGEPAGE: std::ffi::c_int = 14;
    if size < HUGE_MIN_BYTES || ptr.is_null() {
        return;
    }
    // The whole huge pages inside the block: madvise wants a page-aligned
    // start, and advising memory outside the block would touch a neighbour.
    let start = (ptr as usize).next_multiple_of(HUGE_PAGE);
    let end = (ptr as usize + size) & !(HUGE_PAGE - 1);
    if end > start {
        // SAFETY: `start..end` lies inside the block just allocated; the
        // advice changes how its pages are backed, never their contents, and
        // a refusal (EINVAL on a kernel without THP) is harmless.
        unsafe {
            madvise(start as *mut std::ffi::c_void, end - start, MADV_HUGEPAGE);
        }
    }
}

#[cfg(not(target_os = "linux"))]
fn advise(_ptr: *mut u8, _size: usize) {}

// SAFETY: every call is forwarded to `System` with the same arguments; the
// advice only follows a successful allocation and stays inside its block.
unsafe impl GlobalAlloc for HugePageAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's contract for `alloc`, passed on unchanged.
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
        // contract for `realloc`, passed on unchanged.
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if new_size > layout.size() {
            advise(p, new_size);
        }
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Large and small blocks, zeroed or not, grown and shrunk, keep their
    /// contents and alignment through the advising allocator.
    #[test]
    fn huge_page_alloc_keeps_contents_through_alloc_and_realloc() {
        let a = HugePageAlloc;
        for (size, align) in [
            (64, 8),
            (HUGE_MIN_BYTES, 64),
            (9 << 20, 4096),
            (3 << 20, 16),
        ] {
            let layout = Layout::from_size_align(size, align).unwrap();
            // SAFETY: a non-zero layout; the block is written only within
            // its size and freed with the layout it has at that point.
            unsafe {
                let p = a.alloc_zeroed(layout);
                assert!(!p.is_null() && (p as usize).is_multiple_of(align));
                assert!((0..size).step_by(4093).all(|i| *p.add(i) == 0));
                for i in (0..size).step_by(4093) {
                    *p.add(i) = (i % 251) as u8;
                }
                let bigger = size * 2 + 12345;
                let q = a.realloc(p, layout, bigger);
                assert!(!q.is_null());
                assert!(
                    (0..size)
                        .step_by(4093)
                        .all(|i| *q.add(i) == (i % 251) as u8)
                );
                let grown = Layout::from_size_align(bigger, align).unwrap();
                let r = a.realloc(q, grown, size / 2 + 1);
                assert!(
                    (0..size / 2)
                        .step_by(4093)
                        .all(|i| *r.add(i) == (i % 251) as u8)
                );
                a.dealloc(r, Layout::from_size_align(size / 2 + 1, align).unwrap());
            }
        }
    }
}
