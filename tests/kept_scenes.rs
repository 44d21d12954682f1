//! Kept scenes: a scene rendered again by one `Renderer` renders on what its last render
//! prepared, and gives the bytes a renderer that keeps nothing gives. What the key leaves
//! out (the camera) follows the new scene; what it holds (tables, in-memory meshes by
//! identity, files by their stamps) makes another scene; a file written anew is read anew;
//! the bound holds.
//!
//! A render that found its scene kept reports no load, pipeline or upload time: that is
//! how these tests tell a kept scene from a prepared one.

mod common;

use sheen::image::{Format, Image};
use sheen::scene::Mesh;
use sheen::{RenderOptions, Rendered, Renderer, Scene};
use std::sync::Arc;

fn keeping(n: Option<usize>) -> Renderer {
    Renderer::new(&RenderOptions {
        keep_scenes: n,
        ..common::gpu_options()
    })
    .unwrap()
}

/// What a renderer that keeps nothing renders.
fn fresh(scene: &Scene) -> Image {
    keeping(Some(0)).render(scene, Format::Png).unwrap().image
}

fn was_kept(r: &Rendered) -> bool {
    let t = &r.report.timings_ms;
    t.load == 0.0 && t.pipelines == 0.0 && t.upload == 0.0
}

fn small(mut s: Scene) -> Scene {
    s.output.width = 96;
    s.output.height = 64;
    s
}

#[test]
fn a_scene_rendered_again_gives_the_same_bytes_and_creates_nothing() {
    let r = keeping(None);
    let scene = small(Scene::default_scene());
    let expected = fresh(&scene);
    let first = r.render(&scene, Format::Png).unwrap();
    assert!(!was_kept(&first), "the first render prepares its scene");
    assert_eq!(r.kept_scenes().0, 1);
    let live = r.gpu().unwrap().live_objects();
    for _ in 0..3 {
        let again = r.render(&scene, Format::Png).unwrap();
        assert!(was_kept(&again), "{:?}", again.report.timings_ms);
        assert!(again.image == expected, "a kept scene's frame differs");
        assert_eq!(again.report.pipelines, first.report.pipelines);
        assert_eq!(r.gpu().unwrap().live_objects(), live);
    }
    assert!(first.image == expected);
    // EXR is another preparation (float targets), kept beside the PNG one.
    let exr = r.render(&scene, Format::Exr).unwrap();
    assert!(!was_kept(&exr));
    assert_eq!(r.kept_scenes().0, 2);
    r.forget_kept_scenes();
    assert_eq!(r.kept_scenes(), (0, 0));
    let left = r.gpu().unwrap().live_objects();
    // Only the idle one-off command buffers of staged uploads keep a fence.
    assert_eq!(
        (left.buffers, left.images, left.fences - left.idle_commands),
        (0, 0, 0)
    );
}

#[test]
fn a_kept_scene_follows_the_camera_and_a_changed_table_is_another_scene() {
    let r = keeping(None);
    let a = small(Scene::default_scene());
    let mut b = a.clone();
    b.camera.position[0] += 1.5;
    let at_a = r.render(&a, Format::Png).unwrap().image;
    let at_b = r.render(&b, Format::Png).unwrap();
    assert!(was_kept(&at_b), "the camera is not part of the key");
    assert!(
        at_b.image == fresh(&b),
        "the kept scene drew the old camera"
    );
    assert!(at_b.image != at_a, "the two cameras see different images");
    let mut c = a.clone();
    c.objects[0].material.kd = [0.9, 0.1, 0.1];
    let red = r.render(&c, Format::Png).unwrap();
    assert!(!was_kept(&red), "a changed material is another scene");
    assert!(red.image == fresh(&c));
    let mut d = a.clone();
    d.lights.pop();
    let fewer = r.render(&d, Format::Png).unwrap();
    assert!(!was_kept(&fewer) && fewer.image == fresh(&d));
    assert_eq!(r.kept_scenes().0, 3);
}

fn quad(z: f64) -> Mesh {
    let v = [
        [-1.0, -1.0, z],
        [1.0, -1.0, z],
        [1.0, 1.0, z],
        [-1.0, 1.0, z],
    ];
    Mesh::from_arrays(&v, &[0, 1, 2, 3], 4, None).unwrap()
}

fn with_mesh(mesh: Arc<Mesh>) -> Scene {
    let mut s = small(Scene::default_scene());
    s.objects.truncate(1);
    s.objects[0].mesh = "quad".into();
    s.add_mesh("quad", mesh).unwrap();
    s
}

#[test]
fn in_memory_meshes_are_kept_by_identity() {
    let r = keeping(None);
    let mesh = Arc::new(quad(0.0));
    let s = with_mesh(mesh.clone());
    r.render(&s, Format::Png).unwrap();
    let again = r.render(&with_mesh(mesh), Format::Png).unwrap();
    assert!(was_kept(&again), "the same Arc is the same mesh");
    // Another mesh under the same name, even an equal one, is prepared anew.
    let moved = with_mesh(Arc::new(quad(-0.5)));
    let other = r.render(&moved, Format::Png).unwrap();
    assert!(!was_kept(&other));
    assert!(other.image == fresh(&moved) && other.image != again.image);
}

#[test]
fn a_mesh_file_is_kept_until_it_its_mtl_or_its_map_changes() {
    // An OBJ whose MTL names a map: kept while the three files are as they were, read
    // again (with the new bytes drawn) when any one is written anew.
    let dir =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target/test-artifacts/kept-files");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let obj = |z: f64| {
        format!(
            "mtllib m.mtl\nv -1 -1 {z}\nv 1 -1 {z}\nv 1 1 {z}\nv -1 1 {z}\n\
             vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl a\nf 1/1 2/2 3/3 4/4\n"
        )
    };
    let mtl = |kd: f64| format!("newmtl a\nKd {kd} {kd} {kd}\nmap_Kd t.png\n");
    let map = |c: u8, size: u32| {
        image::RgbImage::from_pixel(size, size, image::Rgb([c, 255 - c, 90]))
            .save(dir.join("t.png"))
            .unwrap()
    };
    std::fs::write(dir.join("q.obj"), obj(0.0)).unwrap();
    std::fs::write(dir.join("m.mtl"), mtl(0.9)).unwrap();
    map(200, 4);
    let mut scene = small(Scene::default_scene());
    scene.objects.truncate(1);
    scene.objects[0].mesh = "q.obj".into();
    scene.base_dir = dir.clone();
    let r = keeping(None);
    let first = r.render(&scene, Format::Png).unwrap();
    let again = r.render(&scene, Format::Png).unwrap();
    assert!(
        !was_kept(&first) && was_kept(&again),
        "the same files are the same scene"
    );
    assert_eq!(again.image, fresh(&scene));
    assert_eq!(r.kept_scenes().0, 1);
    let mut seen = vec![again.image];
    // Each file written anew, one after another: the next render reads it and draws it.
    let write = |step: usize| match step {
        0 => std::fs::write(dir.join("q.obj"), obj(0.5)).unwrap(),
        1 => std::fs::write(dir.join("m.mtl"), mtl(0.45)).unwrap(),
        _ => map(30, 8),
    };
    for (step, what) in ["the OBJ", "its MTL", "the MTL's map"]
        .into_iter()
        .enumerate()
    {
        write(step);
        let changed = r.render(&scene, Format::Png).unwrap();
        assert!(!was_kept(&changed), "{what} written anew is read anew");
        assert_eq!(changed.image, fresh(&scene), "{what}");
        assert!(
            !seen.contains(&changed.image),
            "{what}: the old bytes were drawn"
        );
        let kept = r.render(&scene, Format::Png).unwrap();
        assert!(was_kept(&kept), "{what}: kept again once read");
        seen.push(changed.image);
    }
    assert_eq!(r.kept_scenes().0, 1, "the stale copies were let go");
    // A mesh file that is gone keeps nothing: the render fails, naming it.
    std::fs::remove_file(dir.join("q.obj")).unwrap();
    let e = match r.render(&scene, Format::Png) {
        Ok(_) => panic!("a missing mesh rendered"),
        Err(e) => e.to_string(),
    };
    assert!(e.contains("q.obj"), "{e}");
}

#[test]
fn a_scene_with_maps_is_kept_until_a_map_file_changes() {
    // A built-in sphere with a kd_texture and a normal_texture: kept, since the files are
    // the same; written anew (another size or time), prepared anew, with the new image.
    let dir =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target/test-artifacts/kept-maps");
    std::fs::create_dir_all(&dir).unwrap();
    let write = |name: &str, colour: [u8; 3], size: u32| {
        image::RgbImage::from_pixel(size, size, image::Rgb(colour))
            .save(dir.join(name))
            .unwrap();
    };
    write("kd.png", [200, 40, 40], 8);
    write("n.png", [128, 128, 255], 8);
    let mut scene = small(Scene::default_scene());
    scene.base_dir = dir.clone();
    for o in &mut scene.objects {
        o.material.kd_texture = Some("kd.png".into());
        o.material.normal_texture = Some("n.png".into());
    }
    let r = keeping(None);
    let first = r.render(&scene, Format::Png).unwrap();
    let again = r.render(&scene, Format::Png).unwrap();
    assert!(
        !was_kept(&first) && was_kept(&again),
        "the same files are the same scene"
    );
    assert_eq!(again.image, fresh(&scene));
    write("kd.png", [40, 200, 40], 16);
    let changed = r.render(&scene, Format::Png).unwrap();
    assert!(!was_kept(&changed), "a map written anew is read anew");
    assert!(changed.image != again.image && changed.image == fresh(&scene));
    // A map that cannot be read keeps nothing: the render fails, naming it.
    std::fs::remove_file(dir.join("n.png")).unwrap();
    let e = match r.render(&scene, Format::Png) {
        Ok(_) => panic!("a missing map rendered"),
        Err(e) => e.to_string(),
    };
    assert!(e.contains("normal_texture") && e.contains("n.png"), "{e}");
}

#[test]
fn the_least_recently_used_scene_goes_beyond_the_bound() {
    let r = keeping(Some(2));
    let scenes: Vec<Scene> = [0.3, 0.6, 0.9]
        .into_iter()
        .map(|kd| {
            let mut s = small(Scene::default_scene());
            s.objects[0].material.kd = [kd, kd, kd];
            s
        })
        .collect();
    for s in &scenes {
        r.render(s, Format::Png).unwrap();
    }
    assert_eq!(r.kept_scenes().0, 2);
    assert!(was_kept(&r.render(&scenes[2], Format::Png).unwrap()));
    assert!(!was_kept(&r.render(&scenes[0], Format::Png).unwrap()));
    // The first came back in place of the least recently used: the second.
    assert!(!was_kept(&r.render(&scenes[1], Format::Png).unwrap()));
    assert_eq!(r.kept_scenes().0, 2);
}

#[test]
fn threads_rendering_one_scene_at_once_each_get_its_bytes_and_one_copy_is_kept() {
    let r = keeping(None);
    let scene = small(Scene::default_scene());
    let expected = fresh(&scene);
    std::thread::scope(|s| {
        for _ in 0..4 {
            s.spawn(|| {
                for _ in 0..10 {
                    let img = r.render(&scene, Format::Png).unwrap().image;
                    assert!(img == expected);
                }
            });
        }
    });
    assert_eq!(r.kept_scenes().0, 1);
}

/// A flat sphere, a Gouraud torus and a Phong cube: three pipelines, the flat one bound
/// first in every frame (where lavapipe compiled its vertex shader anew each frame until
/// the shaders hid their uniform branches from it: src/gpu/quirks.rs).
const THREE: &str = "[output]\nwidth = 40\nheight = 30\n\
    [[light]]\ntype = \"point\"\nposition = [2.0, 3.0, 4.0]\n\
    [[object]]\nmesh = \"sphere\"\nshading = \"flat\"\nsubdivisions = 12\ntranslate = [-1.6, 0.0, 0.0]\n\
    [[object]]\nmesh = \"torus\"\nshading = \"gouraud\"\nsubdivisions = 12\nrotate_degrees = [60.0, 0.0, 0.0]\n\
    [[object]]\nmesh = \"cube\"\nshading = \"phong\"\ntranslate = [1.6, 0.0, 0.0]\nscale = [0.6, 0.6, 0.6]\n";

#[test]
fn a_kept_three_pipeline_scene_draws_the_same_bytes_in_renders_and_in_sequences() {
    let scene = Scene::from_toml(THREE, None).unwrap();
    let r = keeping(None);
    let first = r.render(&scene, Format::Png).unwrap().image;
    let frames = 200;
    for i in 0..frames {
        let again = r.render(&scene, Format::Png).unwrap();
        assert!(again.image == first, "render {i} differs");
    }
    assert_eq!(r.kept_scenes().0, 1);
    let cameras = vec![scene.camera.clone(); frames];
    let pool = sheen::gpu::PixelPool::default();
    let mut n = 0;
    r.render_cameras(&scene, &cameras, Format::Png, &pool, |i, img| {
        assert!(img == first, "frame {i} of the sequence differs");
        n += 1;
        Ok(())
    })
    .unwrap();
    assert_eq!(n, frames);
}

#[test]
fn textured_renders_again_and_again_leave_every_count_flat() {
    // Alternating renders of two kept textured scenes: a built-in sphere's kd_texture and
    // normal_texture, and an OBJ whose MTL names a map. After a few pairs every live
    // Vulkan object and allocator byte is the same after each of 150 more: neither scene
    // leaves anything behind, rendered again and again.
    let data = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut kept = small(Scene::default_scene());
    kept.base_dir = data.join("examples/textures");
    for o in &mut kept.objects {
        o.material.kd_texture = Some("photo.jpg".into());
        o.material.normal_texture = Some("checker.png".into());
    }
    let mut file = small(Scene::default_scene());
    file.objects.truncate(1);
    file.objects[0].mesh = "pyglet_box/box.obj".into();
    file.base_dir = data.join("tests/data/textured");
    let r = keeping(None);
    let pair = || {
        let a = r.render(&kept, Format::Png).unwrap();
        let b = r.render(&file, Format::Png).unwrap();
        (a.image, b.image)
    };
    let first = pair();
    for _ in 0..4 {
        assert!(pair() == first);
    }
    let live = r.gpu().unwrap().live_objects();
    assert!(live.samplers > 0 && live.images > 0, "{live:?}");
    for k in 0..150 {
        let images = pair();
        assert_eq!(r.gpu().unwrap().live_objects(), live, "after pair {k}");
        assert!(images == first, "pair {k} drew other bytes");
    }
    assert_eq!(r.kept_scenes().0, 2, "each scene kept once");
}
