//! Once a GPU scene is prepared, its f64 meshes can go (`Prepared::release_meshes`), and
//! under sheen's heap policy they go back to the kernel, not just to the heap; the frames
//! after are the frames before.
//!
//! Its own test binary, without the test harness (`harness = false` in Cargo.toml): it
//! measures the whole process's resident memory, takes on the process-wide heap policy, and
//! loads on the main thread, as `sheen` does, since glibc hands back a freed block that
//! borders a thread arena's free top only on that thread's own terms (see
//! `sheen::gpu::host::release_freed_heap`).

mod common;
use common::*;
use sheen::image::Format;
use sheen::scene::Camera;

/// Resident bytes of the whole process (`resident` in /proc/self/statm, in pages).
fn resident() -> i64 {
    let statm = std::fs::read_to_string("/proc/self/statm").unwrap();
    let pages: i64 = statm.split(' ').nth(1).unwrap().parse().unwrap();
    pages * 4096
}

/// A 500k-triangle sphere (s = 707), small on screen so the frames stay cheap.
const SPHERE: &str = "[output]\nwidth = 96\nheight = 64\n[[light]]\ntype = \"point\"\n\
     position = [2.0, 3.0, 4.0]\n[[object]]\nmesh = \"sphere\"\nsubdivisions = 707\n";

fn main() {
    released_meshes_go_back_to_the_kernel_and_frames_are_unchanged();
    println!("test released_meshes_go_back_to_the_kernel_and_frames_are_unchanged ... ok");
}

fn released_meshes_go_back_to_the_kernel_and_frames_are_unchanged() {
    // As the binary does, before anything allocates.
    sheen::gpu::host::adopt_heap_policy();
    let r = gpu_renderer();
    let g = r.gpu().unwrap();
    let mut p = r.prepare_scene(&scene(SPHERE)).unwrap();
    let triangles = p.triangle_count();
    assert_eq!(triangles, 499_142, "a UV sphere of s = 707");
    let m = &p.objects[0].mesh;
    // The mesh's own blocks, counted from its vectors, not from the allocator.
    let bytes = (m.positions.capacity() * 24
        + m.normals.capacity() * 24
        + m.triangles.capacity() * 12
        + m.triangle_polygon.capacity() * 4
        + m.polygons.capacity() * std::mem::size_of_val(&m.polygons[0])
        + m.polygon_vertices.capacity() * 4) as i64;
    assert!(
        bytes > 30 << 20,
        "the f64 mesh should be tens of MiB: {bytes}"
    );
    let mut s = g.prepare(&p, Format::Png, true, 1).unwrap();
    let before = s.render(&p).unwrap().image;

    let resident_before = resident();
    p.release_meshes();
    let returned = resident_before - resident();
    eprintln!(
        "released {} MiB of f64 mesh: {} MiB went back to the kernel",
        bytes >> 20,
        returned >> 20
    );
    assert!(
        returned >= bytes * 9 / 10,
        "releasing the meshes should return at least 90% of their {bytes} bytes to the \
         kernel; {returned} came back"
    );
    assert!(p.objects[0].mesh.triangles.is_empty());
    assert_eq!(p.triangle_count(), triangles, "the count outlives the mesh");

    // The same camera draws the same image without the mesh.
    let after = s.render(&p).unwrap().image;
    assert!(before == after, "the frame after releasing differs");

    // A new camera needs its triangles chosen again, from what culling kept of the mesh:
    // the image must be the one a scene that still has its mesh draws there.
    let camera = Camera {
        position: [2.5, 1.0, 2.0],
        ..scene(SPHERE).camera
    };
    p.set_camera(&camera);
    let moved = s.render(&p).unwrap().image;
    let mut fresh = r.prepare_scene(&scene(SPHERE)).unwrap();
    fresh.set_camera(&camera);
    let mut t = g.prepare(&fresh, Format::Png, true, 1).unwrap();
    let expected = t.render(&fresh).unwrap().image;
    assert!(moved != before, "the camera should have moved the image");
    assert!(
        moved == expected,
        "after releasing, a moved camera draws what a scene with its mesh draws there"
    );
    g.check_validation().unwrap();
}
