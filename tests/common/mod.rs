//! Shared helpers for the GPU tests: every render runs with the validation layer on, and a
//! validation warning or error fails the render (and so the test).

#![allow(dead_code)]

use sheen::compare::{compare, Comparison};
use sheen::image::{Format, Image};
use sheen::{Backend, RenderOptions, Renderer, Scene};
use std::path::PathBuf;

pub fn assets() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets")
}

/// Parses scene text as if it lived in `assets/` (so OBJ paths resolve there).
pub fn scene(text: &str) -> Scene {
    Scene::from_toml(text, Some(&assets().join("test.toml")))
        .unwrap_or_else(|e| panic!("test scene does not parse: {e}"))
}

/// Renders on the GPU with validation on. A missing device is a failure that says what to
/// install, never a skip.
pub fn gpu(scene: &Scene, format: Format) -> Image {
    let options = RenderOptions {
        backend: Backend::Gpu,
        validate: true,
        ..RenderOptions::default()
    };
    let renderer = Renderer::new(&options).unwrap_or_else(|e| {
        panic!("cannot create the Vulkan renderer ({e}); install mesa-vulkan-drivers, libvulkan1 and vulkan-validationlayers")
    });
    renderer
        .render(scene, format)
        .unwrap_or_else(|e| panic!("GPU render failed: {e}"))
        .image
}

/// A GPU renderer with validation on and no pipeline cache on disk, for tests that prepare
/// and render scenes themselves.
/// The options of [`gpu_renderer`]: the GPU with validation, no pipeline cache on disk.
#[allow(dead_code)]
pub fn gpu_options() -> RenderOptions {
    RenderOptions {
        backend: Backend::Gpu,
        validate: true,
        no_cache: true,
        ..RenderOptions::default()
    }
}

pub fn gpu_renderer() -> Renderer {
    Renderer::new(&gpu_options())
        .expect("a Vulkan device (install mesa-vulkan-drivers and vulkan-validationlayers)")
}

pub fn cpu(scene: &Scene, format: Format) -> Image {
    let options = RenderOptions {
        backend: Backend::Cpu,
        ..RenderOptions::default()
    };
    Renderer::new(&options)
        .unwrap()
        .render(scene, format)
        .unwrap()
        .image
}

/// Writes actual / expected / diff images under `target/test-artifacts/NAME-*`.
pub fn save_artifacts(name: &str, actual: &Image, expected: &Image) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/test-artifacts");
    std::fs::create_dir_all(&dir).expect("target/ is writable");
    let _ = actual.save(&dir.join(format!("{name}-actual.png")));
    let _ = expected.save(&dir.join(format!("{name}-expected.png")));
    if let Ok(h) = sheen::compare::heatmap(actual, expected) {
        let _ = h.save(&dir.join(format!("{name}-diff.png")));
    }
    dir
}

/// GPU vs CPU reference: interior max abs error within `tolerance`, and coverage equal
/// except along silhouettes (no mismatch at a pixel interior to the reference image).
pub fn assert_parity(name: &str, scene: &Scene, format: Format, tolerance: f64) -> Comparison {
    let mut g = gpu(scene, format);
    let mut c_img = cpu(scene, format);
    if format == Format::Png {
        // Compare what a PNG holds: the reference quantised as the file would be, and for
        // sRGB output the 8-bit codes themselves (the tolerance is in codes: 2/255).
        c_img = Image {
            pixels: sheen::image::Pixels::Rgba8(c_img.rgba8()),
            ..c_img
        };
        c_img.encoding = sheen::scene::Encoding::Linear;
        g.encoding = sheen::scene::Encoding::Linear;
    }
    let c = compare(&g, &c_img).expect("same size");
    let ok = c.interior.pixels > 0
        && c.interior.max_abs <= tolerance
        && c.coverage_mismatch_interior == 0;
    if !ok {
        let dir = save_artifacts(name, &g, &c_img);
        panic!(
            "{name}: interior max abs {:.3e} (tolerance {tolerance:.1e}) over {} px, {} coverage mismatches away from silhouettes; images in {}",
            c.interior.max_abs,
            c.interior.pixels,
            c.coverage_mismatch_interior,
            dir.display()
        );
    }
    c
}

/// The GPU-against-reference tolerances: 2/255 for 8-bit output, 1e-4 for EXR.
pub const PNG_TOL: f64 = 2.0 / 255.0;
pub const EXR_TOL: f64 = 1e-4;
