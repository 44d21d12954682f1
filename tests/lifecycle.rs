//! Creating and dropping the GPU renderer hundreds of times in one process leaks neither
//! memory nor Vulkan objects.
//!
//! The loop runs in a child process (this test binary again, with `SHEEN_LIFECYCLE_CHILD=1`)
//! so that its stderr can be read whole: the validation layer's object tracker reports every
//! object still alive at `vkDestroyDevice` through sheen's messenger, which prints it as a
//! `sheen: vulkan:` line. Any such line fails the test.

use sheen::image::Format;
use sheen::{Backend, RenderOptions, Renderer, Scene};
use std::process::Command;

/// Renderers created and dropped (each renders one small frame, so buffers, images,
/// pipelines, descriptor sets and command buffers are made and freed too).
const CYCLES: usize = 200;
/// Cycles before the first memory reading: allocator pools, the loader's and the layer's
/// one-time state and the pipeline cache settle in these.
const WARM_UP: usize = 20;
/// Allowed growth of resident memory over the remaining 180 cycles. A leak of 32 KiB per
/// cycle (one small buffer allocation, say) would exceed it.
const RSS_BOUND_BYTES: u64 = 8 << 20;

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
    let mut after_warm_up = 0;
    for i in 0..CYCLES {
        if i == WARM_UP {
            after_warm_up = resident_bytes();
        }
        let r = Renderer::new(&options).expect("renderer");
        r.render(&scene, Format::Png).expect("render");
        drop(r);
    }
    let end = resident_bytes();
    println!("rss after warm-up {after_warm_up} end {end}");
    assert!(
        end <= after_warm_up + RSS_BOUND_BYTES,
        "resident memory grew by {} KiB over {} cycles",
        (end - after_warm_up) / 1024,
        CYCLES - WARM_UP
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
    let rss = stdout.lines().find_map(|l| l.find("rss after").map(|i| &l[i..]));
    println!("{}", rss.expect("the child reports its resident memory"));
}
