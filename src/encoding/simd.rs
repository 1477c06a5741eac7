//! Which compiled variant of the hot loops runs: the AVX2 build when the CPU has it, else the
//! portable one. Both are the same source with the same IEEE operations (Rust never fuses
//! multiply-adds on its own), so results are bit-identical; `use_portable_only` lets a test or
//! a benchmark run the two side by side in one process and compare.

use std::sync::atomic::{AtomicBool, Ordering};

static PORTABLE_ONLY: AtomicBool = AtomicBool::new(false);

/// Whether the AVX2 variants run (the CPU has AVX2 and the portable build is not forced).
#[inline]
pub fn avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        !PORTABLE_ONLY.load(Ordering::Relaxed) && std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Forces the portable variants for the whole process (`true`), or lets the CPU decide.
pub fn use_portable_only(on: bool) {
    PORTABLE_ONLY.store(on, Ordering::Relaxed);
}
