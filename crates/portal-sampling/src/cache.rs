//! Cache hints: loads started early so that a miss overlaps other work. They never change
//! a result; on targets without a prefetch instruction they do nothing.

/// Starts loading the cache line holding `*ptr` (any address: a prefetch never faults, and
/// the pointer is never dereferenced).
#[inline(always)]
pub fn prefetch<T>(ptr: *const T) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        // SAFETY: prefetching is a hint that never faults, whatever the address.
        unsafe { _mm_prefetch::<_MM_HINT_T0>(ptr as *const i8) };
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = ptr;
}
