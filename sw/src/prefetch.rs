//! Software prefetch: the encoder's traversal knows the frontier vertices it will visit next, whose
//! half-edges and records are cache misses on a large mesh; asking for them a few steps early hides
//! part of that latency. A hint only: it never changes a result, and is a no-op off x86_64.

/// Asks the processor to bring the cache line holding `r` into the cache.
#[inline(always)]
pub fn read<T>(r: &T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch is a hint that reads no memory architecturally and cannot fault; the address
    // comes from a live reference.
    unsafe {
        core::arch::x86_64::_mm_prefetch::<{ core::arch::x86_64::_MM_HINT_T0 }>((r as *const T).cast::<i8>());
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = r;
}
