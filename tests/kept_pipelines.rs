//! A `Renderer` keeps the pipelines it built for later renders of the same kinds of scene,
//! within the stated bounds, and the images do not change for it.

mod common;

use common::{gpu_renderer, scene};
use sheen::gpu::KEPT_PIPELINES;
use sheen::image::Format;
use sheen::Renderer;

const SCENE: &str = r#"
[output]
width = 24
height = 16
[[light]]
type = "point"
[[object]]
mesh = "sphere"
subdivisions = 8
shading = "flat"
[[object]]
mesh = "torus"
subdivisions = 8
shading = "phong"
"#;

fn kept(r: &Renderer) -> usize {
    r.gpu().expect("the GPU backend").kept_pipelines()
}

#[test]
fn a_second_render_builds_nothing_and_draws_the_same_bytes() {
    let r = gpu_renderer();
    let s = scene(SCENE);
    let first = r.render(&s, Format::Png).unwrap();
    assert_eq!(first.report.pipelines.len(), 2, "flat and phong");
    assert_eq!(kept(&r), 2);
    let again = r.render(&s, Format::Png).unwrap();
    assert_eq!(again.image, first.image);
    assert_eq!(kept(&r), 2, "the same two were taken, none added");
    // Another format is another pipeline (8-bit and float targets differ).
    let float = r.render(&s, Format::Exr).unwrap();
    assert_eq!(kept(&r), 4);
    assert_eq!(float.image.rgba8(), first.image.rgba8());
}

#[test]
fn kept_pipelines_serve_every_later_render_and_draw_the_same() {
    // No kept pipeline is ever rebuilt for having served many renders: the same two serve
    // them all (as fresh scenes, so each render takes them from the pool).
    let r = Renderer::new(&sheen::RenderOptions {
        keep_scenes: Some(0),
        ..common::gpu_options()
    })
    .unwrap();
    let s = scene(SCENE);
    let first = r.render(&s, Format::Png).unwrap();
    for i in 0..200 {
        let again = r.render(&s, Format::Png).unwrap();
        assert_eq!(again.image, first.image, "render {i}");
        assert_eq!(kept(&r), 2, "render {i}");
        assert_eq!(
            again.report.pipelines.len(),
            2,
            "render {i}: the scene's two pipelines"
        );
    }
    assert_eq!(r.gpu().unwrap().live_objects().pipelines, 2);
}

#[test]
fn no_more_than_the_bound_are_kept() {
    let r = gpu_renderer();
    // Each light count and technique is its own specialization: more than the bound.
    let mut distinct = 0;
    'outer: for lights in 1..=12 {
        for shading in ["flat", "gouraud", "phong"] {
            for msaa in [1, 4] {
                let mut text = format!(
                    "[output]\nwidth = 8\nheight = 8\nmsaa = {msaa}\n[[object]]\nmesh = \"cube\"\nsubdivisions = 3\nshading = \"{shading}\"\n"
                );
                for i in 0..lights {
                    text += &format!("[[light]]\ntype = \"point\"\nposition = [{i}.0, 3.0, 4.0]\n");
                }
                r.render(&scene(&text), Format::Png).unwrap();
                distinct += 1;
                assert_eq!(kept(&r), distinct.min(KEPT_PIPELINES));
                if distinct > KEPT_PIPELINES + 2 {
                    break 'outer;
                }
            }
        }
    }
    assert!(distinct > KEPT_PIPELINES);
}

#[test]
fn sequences_build_their_own_and_keep_none() {
    let r = gpu_renderer();
    let s = scene(SCENE);
    let cameras = vec![s.camera.clone(); 3];
    let pool = sheen::gpu::PixelPool::default();
    let mut n = 0;
    r.render_cameras(&s, &cameras, Format::Png, &pool, |_, _| {
        n += 1;
        Ok(())
    })
    .unwrap();
    assert_eq!((n, kept(&r)), (3, 0));
}

#[test]
fn nothing_accumulates_on_the_device_over_many_renders_from_several_threads() {
    // Pipelines alone: no prepared scene is kept between renders (tests/kept_scenes.rs).
    let r = std::sync::Arc::new(
        Renderer::new(&sheen::RenderOptions {
            keep_scenes: Some(0),
            ..common::gpu_options()
        })
        .unwrap(),
    );
    let s = scene(SCENE);
    let g = || r.gpu().expect("the GPU backend").live_objects();
    let probe = r.render(&s, Format::Png).unwrap().image;
    let steady = g();
    // Between renders only the kept pipelines (and the renderer's own objects) are alive.
    assert_eq!(steady.pipelines, 2);
    assert_eq!(
        (
            steady.shader_modules,
            steady.descriptor_pools,
            steady.query_pools
        ),
        (0, 0, 0)
    );
    std::thread::scope(|sc| {
        for _ in 0..4 {
            sc.spawn(|| {
                for _ in 0..25 {
                    assert_eq!(r.render(&s, Format::Png).unwrap().image, probe);
                }
            });
        }
    });
    let cameras = vec![s.camera.clone(); 4];
    let pool = sheen::gpu::PixelPool::default();
    r.render_cameras(&s, &cameras, Format::Exr, &pool, |_, _| Ok(()))
        .unwrap();
    // A prepared scene holds its own: the counters see it, and see it go.
    let p = r.prepare_scene(&s).unwrap();
    let gpu = r.gpu().unwrap();
    let held = gpu.prepare(&p, Format::Png, true, 2).unwrap();
    let during = g();
    assert!(
        during.buffers > steady.buffers && during.images > steady.images,
        "{during:?}"
    );
    // Two frame slots: a fence and a descriptor pool each.
    assert_eq!(
        (during.fences - steady.fences, during.descriptor_pools),
        (2, 2),
        "{during:?}"
    );
    assert!(during.allocated_bytes > steady.allocated_bytes);
    drop(held);
    let after = g();
    assert_eq!(
        after, steady,
        "every object and byte made for a render was freed"
    );
}
