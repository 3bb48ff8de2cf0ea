//! Kernels compiled twice: for baseline x86-64 (SSE2) and for AVX2 + FMA, the build chosen at the
//! first call (the `multiversion` crate; other targets get the baseline alone). They are
//! the foam's neighbourhood sums: Eq. 11 (`angular::torque_sums`), the surface Eq. 15
//! (`angular::vortex_sums`), the kinds' count (`NeighborGrid::count_within`), the surface-foam
//! spring (`foam::advect::spring`) and the curvature flow of Eq. 9 (`screen::curvature`).
//!
//! Both builds run the same operations in the same order (Rust never fuses a multiply and an add
//! on its own, and the lanes are the same width in both), so the results are bit-identical on
//! every CPU: each kernel's test compares the two builds bit for bit.
//!
//! `set_baseline(true)` makes every kernel run its baseline build (process-wide): for timing the
//! two against each other in one run (`spume bench --vector-unit baseline,auto --alternate`), or
//! for ruling the vector unit out. The results do not change.

use std::sync::atomic::{AtomicBool, Ordering};

static BASELINE: AtomicBool = AtomicBool::new(false);

/// Forces the baseline build of every kernel (`true`) or lets the CPU choose (`false`, the default).
pub fn set_baseline(on: bool) {
    BASELINE.store(on, Ordering::Relaxed);
}

/// Whether the baseline build is forced (`set_baseline`).
pub fn baseline() -> bool {
    BASELINE.load(Ordering::Relaxed)
}

/// The vector unit the kernels run on now: `"avx2+fma"` or `"baseline"`.
pub fn vector_unit() -> &'static str {
    if baseline() {
        return "baseline";
    }
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
            return "avx2+fma";
        }
    }
    "baseline"
}
