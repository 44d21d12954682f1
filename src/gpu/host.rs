//! What a CPU Vulkan device shares with the rest of the process: the heap and the cores.
//!
//! On lavapipe the "GPU" is threads of this process. Its per-frame vertex and bin storage
//! comes from the same `malloc`, and its rasterizer threads compete with ours for the same
//! cores. Two process-wide settings follow from that; both are harmless on a real GPU.

/// Keeps freed heap memory mapped instead of handing it back to the kernel after each frame.
///
/// glibc trims a heap whose free top exceeds the trim threshold (and, on its dynamic
/// default, serves blocks above 128 KiB to 32 MiB with `mmap`); lavapipe frees its vertex and
/// bin storage at the end of each frame, so the next frame faults all of it back in, page by
/// page: about 3,300 page faults a frame at 100k triangles and 512x512, where frames of
/// 24-28 ms take 15-16 ms with the memory kept. Fixed thresholds keep the storage for reuse;
/// the cost is that a process keeps its peak heap until it exits, which suits a renderer. A
/// user's own `GLIBC_TUNABLES` or `MALLOC_*` settings win: nothing is changed then.
pub fn keep_freed_heap() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        let user_set = std::env::vars_os().any(|(k, v)| {
            let k = k.to_string_lossy();
            (k == "GLIBC_TUNABLES" && v.to_string_lossy().contains("malloc"))
                || k.starts_with("MALLOC_")
        });
        if user_set {
            return;
        }
        // SAFETY: mallopt only changes allocator parameters under the allocator's own lock;
        // the values are in range (32 MiB is glibc's ceiling for the mmap threshold).
        unsafe {
            libc::mallopt(libc::M_MMAP_THRESHOLD, 32 << 20);
            libc::mallopt(libc::M_TRIM_THRESHOLD, 512 << 20);
        }
    }
}

/// Hands the heap's free pages back to the kernel, once: after a scene is loaded, before
/// its first frame.
///
/// With the freed heap kept ([`keep_freed_heap`]), what loading frees would stay resident for
/// the life of the process; the storage lavapipe frees after each frame is freed later, and
/// is kept between frames as before. glibc's `malloc_trim` also returns free pages in the
/// middle of a heap, and walks every thread's arena.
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
