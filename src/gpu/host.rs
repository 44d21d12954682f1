//! What a CPU Vulkan device shares with the rest of the process: the heap and the cores.
//!
//! On lavapipe the "GPU" is threads of this process. Its per-frame vertex and bin storage
//! comes from the same `malloc`, and its rasterizer threads compete with ours for the same
//! cores. Two process-wide settings follow from that; both are harmless on a real GPU.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Mutex, PoisonError};

/// Whether the process took on the heap policy ([`adopt_heap_policy`]): it is the binary's
/// choice, so a library user's process keeps its own.
static ADOPTED: AtomicBool = AtomicBool::new(false);

/// Live [`LargeBlocksMapped`] guards. The thresholds are the process's, so the first guard
/// sets them and the last one dropped restores them, under this one lock, however guards
/// on different threads overlap.
static MAPPED_GUARDS: Mutex<usize> = Mutex::new(0);

/// Takes on sheen's heap policy for this process: freed heap memory is kept for reuse
/// ([`keep_freed_heap`]), except while a GPU scene is prepared ([`map_large_blocks`]). Call
/// before any thread or driver allocates. A user's own `GLIBC_TUNABLES` or `MALLOC_*`
/// settings win: nothing is changed then.
pub fn adopt_heap_policy() {
    let user_set = std::env::vars_os().any(|(k, v)| {
        let k = k.to_string_lossy();
        (k == "GLIBC_TUNABLES" && v.to_string_lossy().contains("malloc"))
            || k.starts_with("MALLOC_")
    });
    if !user_set {
        ADOPTED.store(true, Ordering::Relaxed);
        keep_freed_heap();
    }
}

/// Keeps freed heap memory mapped instead of handing it back to the kernel after each
/// frame, in a process that took on the heap policy.
///
/// lavapipe frees its vertex and bin storage at the end of each frame; with blocks above a
/// low mmap threshold unmapped (or a heap trimmed) on free, the next frame faults all of it
/// back in, page by page: about 3,300 page faults a frame at 100k triangles and 512x512,
/// where frames of 24-28 ms take 15-16 ms with the memory kept. So blocks up to glibc's
/// ceiling for the mmap threshold (32 MiB) come from the heap, and up to 512 MiB of free heap
/// stays mapped; the cost is that a process keeps its peak frame storage until it exits,
/// which suits a renderer. Loading reuses its own garbage the same way: a resolved mesh is
/// built in the pages its parse freed in blocks under 1 MiB.
pub fn keep_freed_heap() {
    if ADOPTED.load(Ordering::Relaxed) {
        set_thresholds(32 << 20);
    }
}

/// While a GPU scene is prepared (and while an OBJ file is read), blocks of 1 MiB and more
/// get mappings of their own, until the last guard alive is dropped ([`keep_freed_heap`]
/// again).
///
/// Culling chooses the first frame's triangles on threads of their own, with tens of MiB of
/// scratch at 500k triangles, and a thread's arena keeps a freed block that borders its free
/// top: glibc shrinks that top only on a free below the trim threshold (512 MiB here), and
/// `malloc_trim` leaves it alone. Mapped, the scratch goes back to the kernel whole when
/// freed, before the first frame.
pub fn map_large_blocks() -> LargeBlocksMapped {
    let mut live = MAPPED_GUARDS.lock().unwrap_or_else(PoisonError::into_inner);
    if *live == 0 && ADOPTED.load(Ordering::Relaxed) {
        set_thresholds(1 << 20);
    }
    *live += 1;
    LargeBlocksMapped(())
}

/// While alive, large blocks are mapped ([`map_large_blocks`]).
pub struct LargeBlocksMapped(());

impl Drop for LargeBlocksMapped {
    fn drop(&mut self) {
        let mut live = MAPPED_GUARDS.lock().unwrap_or_else(PoisonError::into_inner);
        *live -= 1;
        if *live == 0 {
            keep_freed_heap();
        }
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

/// Hands the heap's free pages back to the kernel: after a scene is loaded, and after its
/// meshes are released, before its first frame.
///
/// Under the high trim threshold of the heap policy ([`adopt_heap_policy`]), what loading
/// frees (a parsed mesh, an OBJ reader's buffers) and the released f64 mesh would stay
/// resident for the life of the process; the storage lavapipe frees after each frame is
/// freed later, and is kept between frames as before. glibc's `malloc_trim` returns the
/// free pages inside every arena and the main arena's free top, though not another thread
/// arena's top: so sheen loads on the main thread ([`crate::Renderer::with_scene`]).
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

/// The heap the process's allocations hold now, KiB: glibc's bytes in use in every arena
/// and in blocks mapped apart (`mallinfo2`'s `uordblks` and `hblkhd`); `None` elsewhere.
/// Resident memory also counts freed heap kept mapped for reuse ([`keep_freed_heap`]), so
/// it moves with fragmentation where allocations of many sizes come and go; this does not,
/// and what accumulates shows in it alone.
pub fn heap_in_use_kib() -> Option<u64> {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        // SAFETY: mallinfo2 only reads the allocator's statistics, under each arena's lock.
        let info = unsafe { libc::mallinfo2() };
        Some(((info.uordblks + info.hblkhd) / 1024) as u64)
    }
    #[cfg(not(all(target_os = "linux", target_env = "gnu")))]
    None
}

/// The machine's physical memory (`MemTotal` of `/proc/meminfo`), bytes; `None` where
/// there is no such file.
pub fn physical_memory_bytes() -> Option<u64> {
    proc_kib("/proc/meminfo", "MemTotal:").map(|k| k * 1024)
}

/// The process's resident memory (`VmRSS` of `/proc/self/status`), KiB; `None` where
/// there is no such file.
pub fn resident_kib() -> Option<u64> {
    proc_kib("/proc/self/status", "VmRSS:")
}

/// The KiB figure of the line of `file` that starts with `key` (`/proc`'s `KEY: N kB`).
fn proc_kib(file: &str, key: &str) -> Option<u64> {
    let text = std::fs::read_to_string(file).ok()?;
    let line = text.lines().find(|l| l.starts_with(key))?;
    line.split_whitespace().nth(1)?.parse().ok()
}
