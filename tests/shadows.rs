//! Shadows and spot lights: the spot's closed form on every backend; the GPU's shadow maps
//! against the f64 mirror of their own algorithm (a bug check, within the interval the
//! GPU's rounding leaves) and against exact visibility (the method's error); the stiff
//! cases of docs/shadows.md, each against exact visibility; and what a scene without
//! shadows keeps. Every GPU render has the validation layer on.

mod common;

use common::{gpu_renderer, scene};
use sheen::cpu::{render_layers_with_shadow_maps, Pick};
use sheen::image::{Format, Image};
use sheen::layers::{Layer, LayerImage, LayerSpec};
use sheen::shading::Prepared;
use sheen::{Backend, RenderOptions, Renderer, Scene};

fn renderer(backend: Backend) -> Renderer {
    match backend {
        Backend::Gpu => gpu_renderer(),
        b => Renderer::new(&RenderOptions {
            backend: b,
            ..RenderOptions::default()
        })
        .expect("a CPU backend"),
    }
}

/// `scene` rendered by `backend` to EXR with the shadow layer.
fn render(backend: Backend, scene: &Scene) -> (Image, LayerImage) {
    let mut s = scene.clone();
    s.output.layers = vec![Layer::Shadow];
    let out = renderer(backend)
        .render(&s, Format::Exr)
        .unwrap_or_else(|e| panic!("{backend:?} render failed: {e}"));
    let shadow = out.layers.images[0].clone();
    (out.image, shadow)
}

/// The f64 mirror of the GPU's maps at `pick`, with the shadow layer.
fn mirror(scene: &Scene, pick: Pick) -> (Image, LayerImage) {
    let mut s = scene.clone();
    s.output.layers = vec![Layer::Shadow];
    let p = Prepared::new(&s, None).expect("the scene prepares");
    let spec = LayerSpec::of(&s, None);
    let (image, layers) = render_layers_with_shadow_maps(&p, &spec, pick);
    (image, layers.images[0].clone())
}

fn rgba(img: &Image) -> Vec<f32> {
    img.linear()
}

/// The stage of examples/shadows/stage.toml at a test's size, with `shading` and `filter`.
fn stage(shading: &str, filter: &str, width: u32, height: u32) -> Scene {
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/shadows/stage.toml"),
    )
    .expect("the stage scene");
    let mut s = scene(&format!(
        "{text}\n[shadows]\nfilter = \"{filter}\"\nresolution = 512\n"
    ));
    s.output.width = width;
    s.output.height = height;
    for o in &mut s.objects {
        o.shading = match shading {
            "flat" => sheen::scene::Shading::Flat,
            "gouraud" => sheen::scene::Shading::Gouraud,
            _ => sheen::scene::Shading::Phong,
        };
    }
    s
}

#[test]
fn the_gpu_reads_its_shadow_maps_as_their_f64_mirror_does() {
    // Within the interval the mirror leaves where the GPU's rounding may tip a comparison
    // (a texel's stored depth against the reference, a tap's texel), every pixel's shadow
    // fraction and colour; and that interval is narrow almost everywhere, so the check has
    // teeth.
    for (shading, filter) in [
        ("phong", "pcf"),
        ("phong", "hard"),
        ("flat", "pcf"),
        ("gouraud", "hard"),
    ] {
        let s = stage(shading, filter, 96, 72);
        let (gpu_img, gpu_shadow) = render(Backend::Gpu, &s);
        let (lo_img, lo) = mirror(&s, Pick::Low);
        let (hi_img, hi) = mirror(&s, Pick::High);
        let (g, l, h) = (
            gpu_shadow.f32s().unwrap(),
            lo.f32s().unwrap(),
            hi.f32s().unwrap(),
        );
        assert_eq!(gpu_shadow.channels(), 3, "one channel per light with shadows");
        let (mut outside, mut wide, mut shadowed) = (0, 0, 0);
        for i in 0..g.len() {
            // 2e-3: the f32 weights and positions against f64.
            if g[i] < l[i] - 2e-3 || g[i] > h[i] + 2e-3 {
                outside += 1;
            }
            if h[i] - l[i] > 1e-2 {
                wide += 1;
            }
            if g[i] < 0.5 {
                shadowed += 1;
            }
        }
        let case = format!("{shading} {filter}");
        eprintln!(
            "{case}: {} values, {shadowed} shadowed, {wide} with an interval wider than 0.01, {outside} outside it",
            g.len()
        );
        assert_eq!(outside, 0, "{case}: shadow values outside the mirror's bounds");
        assert!(
            (wide as f64) < 0.02 * g.len() as f64,
            "{case}: {wide} of {} values have a wide interval",
            g.len()
        );
        assert!(shadowed > 200, "{case}: only {shadowed} shadowed values");
        let (gc, lc, hc) = (rgba(&gpu_img), rgba(&lo_img), rgba(&hi_img));
        let mut bad = 0;
        for px in 0..gc.len() / 4 {
            // Coverage equal: the pixel is drawn in all three.
            if gc[4 * px + 3] < 1.0 || lc[4 * px + 3] < 1.0 {
                continue;
            }
            for c in 0..3 {
                let i = 4 * px + c;
                let (a, b) = (lc[i].min(hc[i]), lc[i].max(hc[i]));
                if gc[i] < a - 2e-3 || gc[i] > b + 2e-3 {
                    bad += 1;
                }
            }
        }
        assert_eq!(bad, 0, "{case}: colours outside the mirror's bounds");
    }
}
