//! Which vector instructions the hot loops may use, decided once at run time: the build
//! targets baseline x86-64 (SSE2) so that it runs anywhere, and the loops that profit are
//! compiled a second time for AVX2 and chosen when the CPU has it. Both builds do the same
//! IEEE operations in the same order (Rust never fuses a multiply and an add on its own), so
//! the choice changes the time, never a number.

/// Whether this CPU has AVX2 (x86-64 only).
#[cfg(target_arch = "x86_64")]
#[inline]
pub(crate) fn avx2() -> bool {
    std::arch::is_x86_feature_detected!("avx2")
}
