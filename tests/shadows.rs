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
        assert_eq!(
            gpu_shadow.channels(),
            3,
            "one channel per light with shadows"
        );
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
        assert_eq!(
            outside, 0,
            "{case}: shadow values outside the mirror's bounds"
        );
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

/// glTF's spot factor, by hand.
fn spot_factor(cos_angle: f64, inner: f64, outer: f64) -> f64 {
    let (ci, co) = (inner.to_radians().cos(), outer.to_radians().cos());
    let s = 1.0 / (ci - co).max(1e-3);
    ((cos_angle - co) * s).clamp(0.0, 1.0).powi(2)
}

#[test]
fn a_spot_light_on_a_floor_is_its_closed_form_on_every_backend() {
    // An orthographic camera straight down on the floor y = 0: pixel (i, j) sees the
    // floor at x = -w/2 + (i + 1/2) w / W, z = -h/2 + (j + 1/2) h / H (up is -z).
    let (w_px, h_px, view) = (48u32, 40u32, 6.0);
    let s = scene(&format!(
        r#"
[output]
width = {w_px}
height = {h_px}
[camera]
projection = "orthographic"
position = [0.0, 5.0, 0.0]
look_at = [0.0, 0.0, 0.0]
up = [0.0, 0.0, -1.0]
view_height = {view}
[ambient]
intensity = [0.05, 0.05, 0.05]
[[light]]
type = "spot"
position = [0.4, 2.0, -0.3]
direction = [0.2, -1.0, 0.1]
inner_cone_degrees = 15.0
outer_cone_degrees = 35.0
intensity = [0.9, 0.8, 0.7]
attenuation = [1.0, 0.0, 0.1]
[[object]]
mesh = "plane"
subdivisions = 4
scale = [4.0, 1.0, 4.0]
[object.material]
ka = [1.0, 1.0, 1.0]
kd = [0.6, 0.5, 0.4]
ks = [0.0, 0.0, 0.0]
"#
    ));
    let source = glam::DVec3::new(0.4, 2.0, -0.3);
    let axis = glam::DVec3::new(0.2, -1.0, 0.1).normalize();
    let (kd, ip) = ([0.6, 0.5, 0.4], [0.9, 0.8, 0.7]);
    let wv = view * f64::from(w_px) / f64::from(h_px);
    let expected = |i: u32, j: u32, c: usize| {
        let x = -wv / 2.0 + (f64::from(i) + 0.5) * wv / f64::from(w_px);
        let z = -view / 2.0 + (f64::from(j) + 0.5) * view / f64::from(h_px);
        let p = glam::DVec3::new(x, 0.0, z);
        let d = (source - p).length();
        let l = (source - p) / d;
        let f = spot_factor(axis.dot(-l), 15.0, 35.0);
        (0.05 + kd[c] * ip[c] * f * l.y / (1.0 + 0.1 * d * d)).clamp(0.0, 1.0)
    };
    let mut inside = 0;
    for (backend, tol) in [
        (Backend::Gpu, 2e-5),
        (Backend::Cpu, 1e-6),
        (Backend::Analytic, 1e-6),
    ] {
        let img = renderer(backend).render(&s, Format::Exr).unwrap().image;
        let px = rgba(&img);
        let mut worst = 0.0f64;
        for j in 0..h_px {
            for i in 0..w_px {
                for c in 0..3 {
                    let got = f64::from(px[4 * (j * w_px + i) as usize + c]);
                    worst = worst.max((got - expected(i, j, c)).abs());
                }
                if backend == Backend::Gpu && expected(i, j, 0) > 0.06 {
                    inside += 1;
                }
            }
        }
        assert!(
            worst <= tol,
            "{backend:?}: max error {worst:e} (tolerance {tol:e})"
        );
    }
    // The cone and its falloff are on the floor, not off it.
    assert!(
        inside > 200 && inside < (w_px * h_px) as usize - 200,
        "{inside}"
    );
}

/// Per pixel, channel `channel` of a shadow layer.
fn first_channel(l: &LayerImage, channel: usize) -> Vec<f32> {
    let c = l.channels();
    l.f32s()
        .unwrap()
        .chunks_exact(c)
        .map(|p| p[channel])
        .collect()
}

#[test]
fn shadow_maps_approach_exact_visibility_as_their_resolution_grows() {
    // The method's error: the GPU's shadow layer against exact visibility, falling with
    // the maps' resolution for every light kind of the stage.
    let mut errors = Vec::new();
    for res in [128u32, 512, 2048] {
        let mut s = stage("phong", "pcf", 96, 72);
        s.shadows = Some(sheen::scene::Shadows {
            resolution: sheen::scene::ShadowResolution::Texels(res),
            filter: sheen::scene::ShadowFilter::Pcf,
        });
        let (_, g) = render(Backend::Gpu, &s);
        let (_, e) = render(Backend::Cpu, &s);
        let (g, e) = (g.f32s().unwrap(), e.f32s().unwrap());
        let rmse = (g
            .iter()
            .zip(e)
            .map(|(a, b)| f64::from(a - b).powi(2))
            .sum::<f64>()
            / g.len() as f64)
            .sqrt();
        errors.push(rmse);
    }
    eprintln!("shadow layer RMSE against exact at 128, 512, 2048 texels: {errors:?}");
    assert!(errors[0] > errors[1] && errors[1] > errors[2], "{errors:?}");
    assert!(errors[2] < 0.03, "{errors:?}");
}

#[test]
fn a_rect_lights_shadowed_fraction_at_256_samples_is_within_0_02_of_exact() {
    // The floor's fraction of a panel's point sources the GPU's maps say reach it,
    // against the exact visible fraction of the panel's area (the analytic backend).
    let s = scene(
        r#"
[output]
width = 48
height = 36
[camera]
position = [0.0, 4.5, 4.5]
look_at = [0.0, 0.0, 0.0]
fov_y_degrees = 50.0
[[light]]
type = "rect"
center = [0.3, 3.0, 0.2]
edge_u = [1.5, 0.0, 0.0]
edge_v = [0.0, 0.0, 1.0]
intensity = [1.0, 1.0, 1.0]
samples = 256
shadows = true
[[object]]
mesh = "plane"
scale = [3.0, 1.0, 3.0]
subdivisions = 4
[[object]]
mesh = "sphere"
translate = [-0.6, 0.6, 0.0]
scale = [0.6, 0.6, 0.6]
[[object]]
mesh = "cube"
translate = [0.9, 0.4, -0.4]
scale = [0.4, 0.4, 0.4]
"#,
    );
    let mut ids = s.clone();
    ids.output.layers = vec![Layer::ObjectId];
    let floor_ids = renderer(Backend::Analytic)
        .render(&ids, Format::Exr)
        .unwrap()
        .layers
        .images[0]
        .u32s()
        .unwrap()
        .to_vec();
    let (_, g) = render(Backend::Gpu, &s);
    let (_, e) = render(Backend::Analytic, &s);
    let (g, e) = (first_channel(&g, 0), first_channel(&e, 0));
    let floor: Vec<usize> = (0..g.len()).filter(|&i| floor_ids[i] == 1).collect();
    let rmse = (floor
        .iter()
        .map(|&i| f64::from(g[i] - e[i]).powi(2))
        .sum::<f64>()
        / floor.len() as f64)
        .sqrt();
    let penumbra = floor
        .iter()
        .filter(|&&i| e[i] > 0.02 && e[i] < 0.98)
        .count();
    eprintln!(
        "rect at 256 samples: floor RMSE {rmse:.4} over {} px, {penumbra} in penumbra",
        floor.len()
    );
    assert!(
        penumbra > 50,
        "{penumbra}: the test needs a penumbra to measure"
    );
    assert!(rmse <= 0.02, "{rmse}");
}

#[test]
fn target_chooses_the_cheapest_shadow_maps_that_meet_it() {
    // A ball over a floor under a sun with shadows: --target picks the technique and
    // tessellation with fine maps, then the cheapest shadow maps whose measured error
    // meets the target; what it renders achieves the target against the ground truth.
    let s = scene(
        r#"
[output]
width = 64
height = 48
[camera]
position = [0.0, 2.5, 3.5]
look_at = [0.0, 0.3, 0.0]
[[light]]
type = "directional"
direction = [0.4, -1.0, -0.3]
intensity = [0.8, 0.8, 0.8]
shadows = true
[[object]]
mesh = "plane"
scale = [2.0, 1.0, 2.0]
[[object]]
mesh = "sphere"
translate = [0.0, 0.6, 0.0]
scale = [0.5, 0.5, 0.5]
"#,
    );
    let r = Renderer::new(&RenderOptions {
        no_cache: true,
        ..common::gpu_options()
    })
    .unwrap();
    let target = sheen::target::Target::parse("interior_psnr=28").unwrap();
    let (rendered, choice, _) = sheen::target::render(&r, &s, target, Format::Exr).unwrap();
    let (resolution, _) = choice
        .shadows
        .expect("the scene has shadows: a shadow setting is chosen");
    assert!(sheen::target::SHADOW_LADDER
        .iter()
        .any(|r| r.0 == resolution));
    let achieved = choice
        .achieved
        .expect("built-in shapes: measured against the truth");
    assert!(achieved >= 28.0, "{achieved}");
    // The rendered image is what was measured.
    let exact = Renderer::new(&RenderOptions {
        backend: Backend::Analytic,
        supersample: 4,
        ..RenderOptions::default()
    })
    .unwrap()
    .render(&s, Format::Exr)
    .unwrap()
    .image;
    let c = sheen::compare::compare(&rendered.image, &exact).unwrap();
    assert!(
        c.interior.psnr_db.unwrap() >= 28.0,
        "{:?}",
        c.interior.psnr_db
    );
}
