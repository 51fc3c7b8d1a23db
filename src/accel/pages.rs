//! Memory for the arrays that traversal reads at random (BVH nodes, leaf triangles), asked to be
//! backed by transparent huge pages on Linux. A ray through a million-triangle mesh touches a
//! dozen nodes and leaves spread over a hundred megabytes; with 4 KiB pages nearly every one of
//! those reads also misses the TLB, and a page walk under a hypervisor is dearer than the cache
//! miss itself. (Embree asks the same for its BVH.) Where the kernel does not give huge pages,
//! nothing changes.

/// Pages of this size are what Linux's transparent huge pages use on x86_64 and most arm64.
#[cfg(target_os = "linux")]
const HUGE_PAGE: usize = 2 << 20;

/// An empty vector with room for `n` elements, its memory advised for huge pages (before any
/// of it is touched: the kernel then maps whole huge pages as it is first written).
pub fn vec_with_capacity<T>(n: usize) -> Vec<T> {
    let v = Vec::<T>::with_capacity(n);
    advise_huge_pages(v.as_ptr().cast::<u8>(), v.capacity() * size_of::<T>());
    v
}

/// Advises the huge pages that lie wholly inside `bytes` bytes from `ptr` (none for a small
/// allocation). Only a hint: the result is ignored.
fn advise_huge_pages(ptr: *const u8, bytes: usize) {
    #[cfg(target_os = "linux")]
    {
        let start = (ptr as usize).next_multiple_of(HUGE_PAGE);
        let end = (ptr as usize).saturating_add(bytes) / HUGE_PAGE * HUGE_PAGE;
        if end > start {
            // SAFETY: madvise with MADV_HUGEPAGE only changes how the kernel backs the range
            // (part of an allocation this process owns); it reads and writes no memory.
            unsafe { libc::madvise(start as *mut libc::c_void, end - start, libc::MADV_HUGEPAGE) };
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = (ptr, bytes);
}
