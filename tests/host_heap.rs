//! The heap policy of `sheen::gpu::host::keep_freed_heap`: on a CPU device the driver's
//! per-frame storage is reused rather than faulted back in every frame.
//!
//! Its own test binary, with one test, because it counts the whole process's page faults.

mod common;
use common::*;
use sheen::image::Format;
use sheen::{Backend, RenderOptions, Renderer};

/// Minor page faults of the whole process so far (`minflt`, field 10 of /proc/self/stat).
fn minor_faults() -> u64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap();
    // The command name in parentheses may hold spaces; the fields after it do not.
    let after = &stat[stat.rfind(')').unwrap() + 2..];
    after.split(' ').nth(7).unwrap().parse().unwrap()
}

#[test]
fn a_frame_of_100k_triangles_reuses_the_drivers_memory() {
    sheen::gpu::host::keep_freed_heap();
    let r = Renderer::new(&RenderOptions {
        backend: Backend::Gpu,
        validate: true,
        no_cache: true,
        ..RenderOptions::default()
    })
    .expect("a Vulkan device");
    // About 100k triangles: without the policy lavapipe frees and refaults megabytes of vertex
    // and bin storage every frame (about 6,000 faults a frame here, under the validation layer).
    let p = r
        .prepare_scene(&scene(
            "[output]\nwidth = 256\nheight = 256\n[[light]]\ntype = \"point\"\n\
             position = [2.0, 3.0, 4.0]\n[[object]]\nmesh = \"sphere\"\nsubdivisions = 317\n",
        ))
        .unwrap();
    assert!(p.triangle_count() > 99_000, "{}", p.triangle_count());
    let g = r.gpu().unwrap();
    let mut s = g.prepare(&p, Format::Png, true, 1).unwrap();
    for _ in 0..3 {
        s.render(&p).unwrap();
    }
    // Each frame's faults; the median, since the heap may still reach a new peak once.
    let mut faults: Vec<u64> = (0..15)
        .map(|_| {
            let before = minor_faults();
            let f = s.render(&p).unwrap();
            s.pixel_pool().recycle(f.image);
            minor_faults() - before
        })
        .collect();
    faults.sort_unstable();
    let median = faults[faults.len() / 2];
    assert!(
        median < 100,
        "{median} page faults a frame (median): {faults:?}"
    );
}
