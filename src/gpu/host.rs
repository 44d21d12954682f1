//! What a CPU Vulkan device shares with the rest of the process: the heap and the cores.
//!
//! On lavapipe the "GPU" is threads of this process. Its per-frame vertex and bin storage
//! comes from the same `malloc`, and its rasterizer threads compete with ours for the same
//! cores. Two process-wide settings follow from that; both are harmless on a real GPU.

use std::sync::atomic::{AtomicBool, Ordering};

/// Whether the process took on the heap policy ([`adopt_heap_policy`]): it is the binary's
/// choice, so a library user's process keeps its own.
static ADOPTED: AtomicBool = AtomicBool::new(false);

/// Takes on sheen's heap policy for this process, in two phases: while a scene loads and
/// its GPU scene is prepared, blocks of 1 MiB and more get mappings of their own
/// ([`map_large_blocks`]); once its frames begin, freed memory is kept for them
/// ([`keep_freed_heap`]). Call before any thread or driver allocates. A user's own
/// `GLIBC_TUNABLES` or `MALLOC_*` settings win: nothing is changed then.
pub fn adopt_heap_policy() {
    let user_set = std::env::vars_os().any(|(k, v)| {
        let k = k.to_string_lossy();
        (k == "GLIBC_TUNABLES" && v.to_string_lossy().contains("malloc"))
            || k.starts_with("MALLOC_")
    });
    if !user_set {
        ADOPTED.store(true, Ordering::Relaxed);
        map_large_blocks();
    }
}

/// While a scene loads: blocks of 1 MiB and more get mappings of their own, so what
/// loading builds and later drops (a parsed mesh, the f64 mesh once the GPU has it, the
/// culling's scratch) goes back to the kernel whole when freed.
///
/// Inside a heap it would not: the blocks a loading thread builds last border its arena's
/// free top once freed, and glibc shrinks that top only below the trim threshold (which
/// [`keep_freed_heap`] raises), while `malloc_trim` leaves a thread arena's top alone.
/// Dropping the 38 MiB f64 mesh of a 500k-triangle sphere after upload returned 7 MiB so;
/// as mappings, all of it, and the process's peak fell from 226 to 183 MiB.
pub fn map_large_blocks() {
    if ADOPTED.load(Ordering::Relaxed) {
        set_thresholds(1 << 20);
    }
}

/// Once a scene's frames are about to begin: keeps freed heap memory mapped instead of
/// handing it back to the kernel after each frame.
///
/// lavapipe frees its vertex and bin storage at the end of each frame; with blocks above a
/// low mmap threshold unmapped (or a heap trimmed) on free, the next frame faults all of it
/// back in, page by page: about 3,300 page faults a frame at 100k triangles and 512x512,
/// where frames of 24-28 ms take 15-16 ms with the memory kept. So frames run with glibc's
/// ceiling for the mmap threshold (32 MiB) and a high trim threshold; the cost is that a
/// process keeps its peak frame storage until it exits, which suits a renderer.
pub fn keep_freed_heap() {
    if ADOPTED.load(Ordering::Relaxed) {
        set_thresholds(32 << 20);
    }
}

/// Blocks of `mmap` bytes and more get mappings of their own; a heap's free top is kept up
/// to 512 MiB.
fn set_thresholds(mmap: i32) {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        // SAFETY: mallopt only changes allocator parameters under the allocator's own lock;
        // the values are in range (32 MiB is glibc's ceiling for the mmap threshold).
        unsafe {
            libc::mallopt(libc::M_MMAP_THRESHOLD, mmap);
            libc::mallopt(libc::M_TRIM_THRESHOLD, 512 << 20);
        }
    }
    #[cfg(not(all(target_os = "linux", target_env = "gnu")))]
    let _ = mmap;
}

/// Hands the heap's free pages back to the kernel, once: after a scene is loaded, before
/// its first frame.
///
/// Under the high trim threshold of the heap policy ([`adopt_heap_policy`]), what loading
/// frees in blocks below 1 MiB would stay resident for the life of the process; the storage
/// lavapipe frees after each frame is freed later, and is kept between frames as before.
/// glibc's `malloc_trim` returns free pages in the middle of every arena.
pub fn release_freed_heap() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        // SAFETY: malloc_trim only returns free chunks' pages to the kernel, under each
        // arena's lock; no allocation is moved or freed.
        unsafe {
            libc::malloc_trim(0);
        }
    }
}

/// Lowers the calling thread to idle priority, for work (image encoding, file writing) that
/// should only use cores the device's rasterizer threads leave free.
pub fn yield_to_rendering() {
    #[cfg(target_os = "linux")]
    {
        let param = libc::sched_param { sched_priority: 0 };
        // SAFETY: pid 0 names the calling thread; `param` is a valid sched_param for
        // SCHED_IDLE, whose priority must be 0. A failure leaves the priority as it was.
        unsafe {
            libc::sched_setscheduler(0, libc::SCHED_IDLE, &param);
        }
    }
}
