//! Creating and dropping the GPU renderer hundreds of times in one process leaks neither
//! memory nor Vulkan objects.
//!
//! The loop runs in a child process (this test binary again, with `SHEEN_LIFECYCLE_CHILD=1`)
//! so that its stderr can be read whole: the validation layer's object tracker reports every
//! object still alive at `vkDestroyDevice` through sheen's messenger, which prints it as a
//! `sheen: vulkan:` line. Any such line fails the test.

use sheen::image::Format;
use sheen::{Backend, RenderOptions, Renderer, Scene};
use std::alloc::{GlobalAlloc, Layout, System};
use std::process::Command;
use std::sync::atomic::{AtomicI64, Ordering};

/// Renderers created and dropped (each renders one small frame, so buffers, images,
/// pipelines, descriptor sets and command buffers are made and freed too).
const CYCLES: usize = 220;
/// Cycles before the first reading: allocator pools and the loader's, layer's and LLVM's
/// one-time state settle in these (resident memory rises ~90 MiB, then levels off).
const WARM_UP: usize = 40;
/// Allowed growth of the Rust heap over the 180 measured cycles: nothing per cycle (a
/// 64 KiB margin for lazily grown std buffers).
const HEAP_BOUND_BYTES: i64 = 64 << 10;
/// Allowed growth of resident memory over the 180 measured cycles. Measured on lavapipe
/// (LLVM 15) with validation on: 13 to 22 KiB/cycle, none of it in sheen's heap and none
/// without rendering (create/drop alone is flat to the page); it is lavapipe compiling
/// pipelines (~4 KiB/cycle without the layer) plus the layer's own bookkeeping. 8 MiB bounds
/// that at ~45 KiB/cycle, so a leak of one render's image and buffers would still exceed it.
const RSS_BOUND_BYTES: u64 = 8 << 20;

/// Counts the bytes the Rust side holds (the driver and the layer allocate with malloc,
/// outside it), so a leak in sheen is told apart from growth inside the driver.
struct Counting;

static LIVE: AtomicI64 = AtomicI64::new(0);

// SAFETY: defers to the system allocator unchanged; only the counter is added.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        LIVE.fetch_add(layout.size() as i64, Ordering::Relaxed);
        // SAFETY: the caller's layout contract is passed through.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(layout.size() as i64, Ordering::Relaxed);
        // SAFETY: ptr came from `alloc` with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Resident set size from /proc/self/statm (second field, in pages).
fn resident_bytes() -> u64 {
    let statm = std::fs::read_to_string("/proc/self/statm").expect("Linux /proc");
    let pages: u64 = statm
        .split_whitespace()
        .nth(1)
        .and_then(|f| f.parse().ok())
        .expect("statm has a resident field");
    pages * 4096
}

fn child() {
    let scene = Scene::from_toml(
        "[output]\nwidth = 16\nheight = 16\n[[light]]\ntype = \"point\"\nposition = [2.0, 2.0, 3.0]\n[[object]]\nmesh = \"sphere\"\nsubdivisions = 8\nshading = \"phong\"\n",
        None,
    )
    .expect("scene parses");
    let options = RenderOptions {
        backend: Backend::Gpu,
        validate: true,
        no_cache: true,
        ..RenderOptions::default()
    };
    let (mut rss0, mut heap0) = (0, 0);
    for i in 0..CYCLES {
        if i == WARM_UP {
            (rss0, heap0) = (resident_bytes(), LIVE.load(Ordering::Relaxed));
        }
        let r = Renderer::new(&options).expect("renderer");
        r.render(&scene, Format::Png).expect("render");
        drop(r);
    }
    let (rss, heap) = (resident_bytes(), LIVE.load(Ordering::Relaxed));
    let cycles = (CYCLES - WARM_UP) as i64;
    println!(
        "rss after warm-up {} KiB, after {cycles} more cycles {} KiB ({:+} B/cycle); Rust heap {:+} B",
        rss0 / 1024,
        rss / 1024,
        (rss as i64 - rss0 as i64) / cycles,
        heap - heap0
    );
    assert!(
        heap - heap0 <= HEAP_BOUND_BYTES,
        "sheen's own heap grew by {} B over {cycles} cycles",
        heap - heap0
    );
    assert!(
        rss <= rss0 + RSS_BOUND_BYTES,
        "resident memory grew by {} KiB over {cycles} cycles",
        (rss - rss0) / 1024
    );
}

#[test]
fn renderer_create_drop_cycles_leak_nothing() {
    if std::env::var_os("SHEEN_LIFECYCLE_CHILD").is_some() {
        child();
        return;
    }
    let out = Command::new(std::env::current_exe().expect("test binary path"))
        .args([
            "--exact",
            "renderer_create_drop_cycles_leak_nothing",
            "--nocapture",
            "--test-threads=1",
        ])
        .env("SHEEN_LIFECYCLE_CHILD", "1")
        // lavapipe starts rasterizer threads per device; with glibc's default of up to 8
        // arenas per core, which arena a new thread lands in (and so resident memory) varies
        // with load. One arena makes the reading repeatable.
        .env("MALLOC_ARENA_MAX", "1")
        .env("NODEVICE_SELECT", "1")
        .output()
        .expect("the test binary runs itself");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "child failed:\n{stdout}\n{stderr}");
    let vulkan: Vec<&str> = stderr
        .lines()
        .chain(stdout.lines())
        .filter(|l| l.contains("sheen: vulkan:"))
        .collect();
    assert!(
        vulkan.is_empty(),
        "the validation layer reported {} message(s), first: {}",
        vulkan.len(),
        vulkan[0]
    );
    // libtest may print the child's line after its own "test ... " prefix.
    let rss = stdout
        .lines()
        .find_map(|l| l.find("rss after").map(|i| &l[i..]));
    println!("{}", rss.expect("the child reports its memory"));
}
