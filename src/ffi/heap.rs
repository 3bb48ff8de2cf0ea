//! A counting wrapper around the system allocator, for `spume soak`: the live heap is what a
//! leak grows, where resident memory also moves with the allocator's arenas and pages (glibc's
//! per-thread arenas put a soak's RSS 5-7% up over 18 000 steps while its live heap stayed flat).
//! Here because it needs `unsafe`; the `spume` binary installs it as its global allocator.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering::Relaxed};

static LIVE: AtomicU64 = AtomicU64::new(0);
static INSTALLED: AtomicBool = AtomicBool::new(false);

/// The system allocator, counting the bytes it holds for the program.
pub struct CountingAlloc;

fn add(n: usize) {
    LIVE.fetch_add(n as u64, Relaxed);
    if !INSTALLED.load(Relaxed) {
        INSTALLED.store(true, Relaxed);
    }
}

// SAFETY: every call forwards to `System` with the caller's layout and pointer unchanged; the
// counter is only arithmetic.
unsafe impl GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        let p = System.alloc(l);
        if !p.is_null() {
            add(l.size());
        }
        p
    }
    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        let p = System.alloc_zeroed(l);
        if !p.is_null() {
            add(l.size());
        }
        p
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        System.dealloc(p, l);
        LIVE.fetch_sub(l.size() as u64, Relaxed);
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        let q = System.realloc(p, l, n);
        if !q.is_null() {
            LIVE.fetch_sub(l.size() as u64, Relaxed);
            add(n);
        }
        q
    }
}

/// Bytes the program holds on the heap now, when `CountingAlloc` is its global allocator.
pub fn live_bytes() -> Option<u64> {
    INSTALLED.load(Relaxed).then(|| LIVE.load(Relaxed))
}
