//! Transparent huge pages for the codec's large arrays. The encoder's traversal and the decoder's
//! output walk arrays of tens of megabytes (dragon_vrip's half-edges are 31 MB), first touching them
//! one 4 KB page at a time: a page fault each, and then a TLB miss on most random reads. Asked with
//! `madvise(MADV_HUGEPAGE)` before the first touch, Linux backs them with 2 MB pages where it can
//! (this machine, like most distributions, runs THP in its `madvise` mode). A hint only: it never
//! changes a result, and is a no-op elsewhere, for small arrays, or when the kernel declines.

/// Arrays below this many bytes are left alone (they span less than two huge pages).
const MIN_BYTES: usize = 4 << 20;

/// An empty Vec with room for `n` elements, its pages advised as huge.
pub fn with_capacity<T>(n: usize) -> Vec<T> {
    let v = Vec::with_capacity(n);
    advise(v.as_ptr(), v.capacity() * std::mem::size_of::<T>());
    v
}

/// `n` copies of `x`, written after the advice (`vec![x; n]` would touch every page first). The fill
/// writes every page, so an array of [`POPULATE_BYTES`] or more has its pages put in first by one
/// call (`MADV_POPULATE_WRITE`) rather than a page fault each (about 3 µs apiece on this project's
/// virtual machines).
pub fn filled<T: Clone>(n: usize, x: T) -> Vec<T> {
    let mut v = with_capacity(n);
    populate(v.as_ptr(), n * std::mem::size_of::<T>());
    v.resize(n, x);
    v
}

/// Arrays from this many bytes are populated before [`filled`] writes them.
const POPULATE_BYTES: usize = 256 << 10;

/// Puts in the pages of the `bytes` bytes at `ptr` that [`filled`] is about to write.
fn populate<T>(ptr: *const T, bytes: usize) {
    #[cfg(target_os = "linux")]
    if bytes >= POPULATE_BYTES {
        // SAFETY: MADV_POPULATE_WRITE faults in the pages as writes to them would; it changes no byte
        // of them (new pages are zero, present ones untouched), and a failure (an older kernel)
        // leaves them to be faulted in by the fill.
        unsafe { madvise_inward(ptr as usize, bytes, libc::MADV_POPULATE_WRITE) }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = (ptr, bytes);
}

fn advise<T>(ptr: *const T, bytes: usize) {
    #[cfg(target_os = "linux")]
    if bytes >= MIN_BYTES {
        // SAFETY: MADV_HUGEPAGE changes only how the kernel backs the pages; it never changes their
        // contents or their validity, and a failure (another page size, THP off) leaves everything
        // as it was.
        unsafe { madvise_inward(ptr as usize, bytes, libc::MADV_HUGEPAGE) }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = (ptr, bytes);
}

/// `madvise(advice)` on the whole pages inside `bytes` bytes from `start`.
///
/// # Safety
/// The range must lie inside one allocation the caller owns (it is rounded inward to whole pages, so
/// no byte outside it is named), and `advice` must be one that changes no byte of it.
#[cfg(target_os = "linux")]
unsafe fn madvise_inward(start: usize, bytes: usize, advice: libc::c_int) {
    const PAGE: usize = 4096;
    let (first, end) = (start.next_multiple_of(PAGE), (start + bytes) & !(PAGE - 1));
    if end > first {
        // SAFETY: the caller's contract above; the result is ignored (a hint).
        unsafe {
            libc::madvise(first as *mut libc::c_void, end - first, advice);
        }
    }
}

#[cfg(test)]
mod tests {
    /// The helpers give what `Vec::with_capacity` and `vec!` give, large or small.
    #[test]
    fn advised_vectors_are_plain_vectors() {
        for n in [0usize, 1, 1000, 3 << 20] {
            let v: Vec<u32> = super::filled(n, 7);
            assert_eq!(v.len(), n);
            assert!(v.iter().all(|&x| x == 7));
            let w: Vec<[u32; 3]> = super::with_capacity(n);
            assert!(w.is_empty() && w.capacity() >= n);
        }
    }
}
