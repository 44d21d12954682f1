//! One renderer shared by many threads renders what one thread renders, byte for byte, with
//! the validation layer on (its thread-safety checks included: a queue or command pool used
//! from two threads at once is reported as `UNASSIGNED-Threading-MultipleThreads`, and any
//! message fails the render).

use sheen::image::{Format, Image};
use sheen::shading::Prepared;
use sheen::{MemoryPath, RenderOptions, Renderer, Scene};
use std::path::Path;
use std::sync::{Arc, OnceLock};

fn options() -> RenderOptions {
    RenderOptions {
        validate: true,
        ..RenderOptions::default()
    }
}

/// Both memory paths: the staged one also shares one-off upload submissions between
/// threads.
fn memory_paths() -> [RenderOptions; 2] {
    [MemoryPath::Auto, MemoryPath::Staged].map(|m| RenderOptions {
        memory: Some(m),
        ..options()
    })
}

/// The default scene (three pipelines, depth), the example suite's scenes (MSAA, rect and
/// tube lights, EXR-free PNG targets of other sizes).
fn scenes() -> Vec<Scene> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/suite");
    let mut scenes = vec![Scene::default_scene()];
    for name in ["spheres", "torus_rect", "pyramid_tube"] {
        scenes.push(Scene::load(&dir.join(format!("{name}.toml"))).expect("an example scene"));
    }
    scenes
}

fn bytes(image: &Image) -> Vec<u8> {
    image.encode(Format::Png, Path::new("x.png")).expect("PNG")
}

#[test]
fn threads_sharing_one_renderer_render_what_one_thread_renders() {
    for options in memory_paths() {
        threads_sharing(&options);
    }
}

fn threads_sharing(options: &RenderOptions) {
    // Enough submissions at once that unsynchronized queue access is caught by the layer
    // (it reports two threads inside vkQueueSubmit at the same moment).
    const THREADS: usize = 4;
    const RENDERS: usize = 16;
    let scenes = scenes();
    let renderer = Arc::new(Renderer::new(options).expect("a Vulkan device with validation"));
    let expected: Vec<Vec<u8>> = scenes
        .iter()
        .map(|s| bytes(&renderer.render(s, Format::Png).expect("render").image))
        .collect();
    std::thread::scope(|scope| {
        for t in 0..THREADS {
            let (renderer, scenes, expected) = (renderer.clone(), &scenes, &expected);
            scope.spawn(move || {
                for m in 0..RENDERS {
                    // Each thread walks the scenes from its own offset, so different scenes
                    // (and pipelines) are built and drawn at once.
                    let i = (t + m) % scenes.len();
                    let r = renderer
                        .render(&scenes[i], Format::Png)
                        .unwrap_or_else(|e| panic!("thread {t}, render {m}: {e}"));
                    assert!(
                        bytes(&r.image) == expected[i],
                        "thread {t}, render {m}: scene {i} differs from the single-threaded image"
                    );
                }
            });
        }
    });
}

#[test]
fn gpu_scenes_of_different_scenes_render_concurrently() {
    let renderer = Renderer::new(&options()).expect("a Vulkan device with validation");
    let gpu = renderer.gpu().expect("the GPU backend");
    let gpu = &*gpu;
    let prepared: Vec<Prepared> = scenes()
        .iter()
        .map(|s| Prepared::new(s, None).expect("a valid scene"))
        .collect();
    let expected: Vec<Vec<u8>> = prepared
        .iter()
        .map(|p| {
            let mut s = gpu.prepare(p, Format::Png, true, 1).expect("prepare");
            bytes(&s.render(p).expect("render").image)
        })
        .collect();
    std::thread::scope(|scope| {
        for (i, p) in prepared.iter().enumerate() {
            let expected = &expected[i];
            scope.spawn(move || {
                // Two frame slots, frames in flight, on every thread at once.
                let mut s = gpu.prepare(p, Format::Png, true, 2).expect("prepare");
                let mut q = p.clone();
                s.render_frames(
                    6,
                    &mut q,
                    |_, _| Ok(()),
                    |k, f| {
                        assert!(
                            bytes(&f.image) == *expected,
                            "scene {i}, frame {k} differs from the single-threaded image"
                        );
                        Ok(())
                    },
                )
                .unwrap_or_else(|e| panic!("scene {i}: {e}"));
            });
        }
    });
}

/// A renderer in a `static`, as a user's golden tests keep one: the tests below run on
/// parallel threads (cargo's default) and share it.
fn shared() -> &'static Renderer {
    static RENDERER: OnceLock<Renderer> = OnceLock::new();
    RENDERER.get_or_init(|| Renderer::new(&options()).expect("a Vulkan device with validation"))
}

/// Renders scene `i` on the shared renderer several times and on a renderer of its own, and
/// checks every image is the same.
fn static_renderer_case(i: usize) {
    let scene = &scenes()[i];
    let own = Renderer::new(&options()).expect("a Vulkan device with validation");
    let expected = bytes(&own.render(scene, Format::Png).expect("render").image);
    for k in 0..4 {
        let r = shared()
            .render(scene, Format::Png)
            .unwrap_or_else(|e| panic!("scene {i}, render {k} on the static renderer: {e}"));
        assert!(bytes(&r.image) == expected, "scene {i}, render {k} differs");
    }
}

#[test]
fn static_renderer_case_0() {
    static_renderer_case(0);
}

#[test]
fn static_renderer_case_1() {
    static_renderer_case(1);
}

#[test]
fn static_renderer_case_2() {
    static_renderer_case(2);
}

#[test]
fn static_renderer_case_3() {
    static_renderer_case(3);
}
