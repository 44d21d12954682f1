//! The heap policy of `sheen::gpu::host::adopt_heap_policy`: on a CPU device the driver's
//! per-frame storage is reused rather than faulted back in every frame, once a scene is
//! prepared (`keep_freed_heap`, which preparing calls).
//!
//! Its own test binary, with one test, because it counts the whole process's page faults and
//! because the policy, once set, holds for the rest of the process: the run without it has to
//! come first.

mod common;
use common::*;
use sheen::image::Format;

/// Minor page faults of the whole process so far (`minflt`, field 10 of /proc/self/stat).
fn minor_faults() -> u64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap();
    // The command name in parentheses may hold spaces; the fields after it do not.
    let after = &stat[stat.rfind(')').unwrap() + 2..];
    after.split(' ').nth(7).unwrap().parse().unwrap()
}

/// The median of the minor page faults of 15 frames of about 100k triangles, after 3
/// warm-up frames, with a renderer and scene made for this measurement alone; and all 15.
fn median_faults_per_frame() -> (u64, Vec<u64>) {
    let r = gpu_renderer();
    // s = 317: 2s(ceil(s/2) - 1) = 2 * 317 * 158 = 100,172 triangles, enough that lavapipe's
    // per-frame vertex and bin storage is megabytes.
    let p = r
        .prepare_scene(&scene(
            "[output]\nwidth = 256\nheight = 256\n[[light]]\ntype = \"point\"\n\
             position = [2.0, 3.0, 4.0]\n[[object]]\nmesh = \"sphere\"\nsubdivisions = 317\n",
        ))
        .unwrap();
    assert_eq!(p.triangle_count(), 100_172, "a UV sphere of s = 317");
    let g = r.gpu().unwrap();
    let mut s = g.prepare(&p, Format::Png, true, 1).unwrap();
    for _ in 0..3 {
        s.render(&p).unwrap();
    }
    let mut faults: Vec<u64> = (0..15)
        .map(|_| {
            let before = minor_faults();
            let f = s.render(&p).unwrap();
            s.pixel_pool().recycle(f.image);
            minor_faults() - before
        })
        .collect();
    faults.sort_unstable();
    // The median, since the heap may still reach a new peak once.
    (faults[faults.len() / 2], faults)
}

#[test]
fn a_frame_of_100k_triangles_reuses_the_drivers_memory() {
    // Without the policy, glibc hands the storage lavapipe frees at the end of each frame back
    // to the kernel (or serves it with mmap), and the next frame faults it in again page by
    // page: thousands of faults a frame (about 6,000 here under the validation layer).
    let (without, without_all) = median_faults_per_frame();
    // Preparing the scene below moves the policy to its frame phase.
    sheen::gpu::host::adopt_heap_policy();
    // With it, the storage stays mapped: a frame faults in (nearly) nothing.
    let (with, with_all) = median_faults_per_frame();
    eprintln!("page faults a frame (median): {without} without the policy, {with} with it");
    assert!(
        with < 100,
        "with the heap policy a frame should reuse the heap (< 100 faults), but the median is \
         {with}: {with_all:?}"
    );
    // The policy must be what makes the difference: the run without it faults at least ten
    // times as much as the run with it, measured against the pass mark of 100 where the run
    // with it faults less than that (10x of a median of 0 would be no test at all).
    assert!(
        without >= 10 * with.max(100),
        "without the heap policy a frame should fault at least 10x as often as the 100 a \
         frame allowed with it ({with} with it, median), or the policy is not what removes \
         the faults; without it the median is {without}: {without_all:?}"
    );
}
