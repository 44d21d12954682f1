//! The stiff cases of shadows (docs/shadows.md, "Stiff cases"), each against exact
//! visibility: grazing light, contact, a thin occluder, an extreme depth range, a light at
//! a wall and one at an occluder, a light in a closed box, a caster behind the camera, a
//! coarse sphere's terminator; and what a scene whose shadows all fall outside the view, or
//! whose objects do not cast or receive them, renders. Each prints its figure.

mod common;

use common::{gpu_renderer, scene};
use sheen::image::{Format, Image};
use sheen::layers::{Layer, LayerImage};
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

/// `scene` by `backend` to EXR, with the shadow layer (where a light has shadows: a scene
/// without any refuses it) and the object-id layer.
fn render(backend: Backend, scene: &Scene) -> (Image, LayerImage, Vec<u32>) {
    let mut s = scene.clone();
    let shadowed = s.lights.iter().any(|l| l.shadows());
    s.output.layers = if shadowed {
        vec![Layer::Shadow, Layer::ObjectId]
    } else {
        vec![Layer::ObjectId]
    };
    let out = renderer(backend)
        .render(&s, Format::Exr)
        .unwrap_or_else(|e| panic!("{backend:?} render failed: {e}"));
    let images = &out.layers.images;
    let ids = images[images.len() - 1].u32s().unwrap().to_vec();
    (out.image, images[0].clone(), ids)
}

/// The scene with every light's shadows off.
fn unshadowed(s: &Scene) -> Scene {
    let text = toml::to_string(s)
        .unwrap()
        .replace("shadows = true", "shadows = false");
    let mut out = Scene::from_toml(&text, None).unwrap();
    out.base_dir = s.base_dir.clone();
    out
}

/// Channel `k` of a shadow layer per pixel.
fn channel(l: &LayerImage, k: usize) -> Vec<f32> {
    let c = l.channels();
    l.f32s().unwrap().chunks_exact(c).map(|p| p[k]).collect()
}

/// Pixels where the GPU's fraction is on the wrong side of 1/2 while exact visibility is
/// uniform over the pixel's 3x3 neighbourhood, and how many pixels had such a
/// neighbourhood: a shadow that leaks, detaches or spreads by more than a pixel is wrong.
fn wrong_away_from_edges(gpu: &[f32], exact: &[f32], w: usize, h: usize) -> (usize, usize) {
    let (mut wrong, mut judged) = (0, 0);
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            let around: Vec<f32> = (0..9)
                .map(|k| exact[(y + k / 3 - 1) * w + x + k % 3 - 1])
                .collect();
            let lit = around.iter().all(|&v| v >= 0.999);
            let dark = around.iter().all(|&v| v <= 0.001);
            if lit || dark {
                judged += 1;
            }
            let g = gpu[y * w + x];
            if (lit && g < 0.5) || (dark && g > 0.5) {
                wrong += 1;
            }
        }
    }
    (wrong, judged)
}

/// Checks the GPU's shadow layer (light slot `k`) against the CPU's exact one away from
/// their edges; returns (exactly dark pixels, judged pixels).
fn agrees_with_exact(name: &str, s: &Scene, k: usize) -> (usize, usize) {
    let (w, h) = (s.output.width as usize, s.output.height as usize);
    let (_, g, _) = render(Backend::Gpu, s);
    let (_, e, _) = render(Backend::Cpu, s);
    let (g, e) = (channel(&g, k), channel(&e, k));
    let (wrong, judged) = wrong_away_from_edges(&g, &e, w, h);
    let dark = e.iter().filter(|&&v| v <= 0.001).count();
    eprintln!("{name}: {wrong} of {judged} judged pixels wrong; {dark} exactly in umbra");
    assert_eq!(
        wrong, 0,
        "{name}: the GPU's shadow differs from exact visibility by more than a pixel"
    );
    (dark, judged)
}

/// Pixels whose exact fraction is 1 over their 3x3 neighbourhood and whose GPU colour
/// differs from the GPU's unshadowed image by more than the few f32 ulps in which the
/// shadowed build's arithmetic may round otherwise: acne (which darkens by the light's
/// whole term, far more).
fn acne(s: &Scene) -> (usize, usize) {
    let (w, h) = (s.output.width as usize, s.output.height as usize);
    let (img, _, _) = render(Backend::Gpu, s);
    let (plain, _, _) = render(Backend::Gpu, &unshadowed(s));
    let (_, e, _) = render(Backend::Cpu, s);
    let e = channel(&e, 0);
    let (a, b) = (img.linear(), plain.linear());
    let (mut acne, mut lit) = (0, 0);
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            let all_lit = (0..9).all(|k| e[(y + k / 3 - 1) * w + x + k % 3 - 1] >= 1.0);
            if !all_lit {
                continue;
            }
            lit += 1;
            let i = 4 * (y * w + x);
            if (0..3).any(|c| (a[i + c] - b[i + c]).abs() > 1e-6) {
                acne += 1;
            }
        }
    }
    (acne, lit)
}

#[test]
fn a_floor_lit_at_1_to_3_degrees_has_no_acne() {
    for elevation in [1.0f64, 2.0, 3.0] {
        let e = elevation.to_radians();
        let s = scene(&format!(
            r#"
[output]
width = 96
height = 64
[camera]
position = [0.0, 3.0, 6.0]
look_at = [0.0, 0.0, 0.0]
[[light]]
type = "directional"
direction = [{}, {}, {}]
intensity = [0.8, 0.8, 0.8]
shadows = true
[[object]]
mesh = "plane"
scale = [6.0, 1.0, 6.0]
subdivisions = 16
[[object]]
mesh = "cube"
translate = [-2.0, 0.3, -1.0]
scale = [0.3, 0.3, 0.3]
"#,
            e.cos() * 0.8,
            -e.sin(),
            e.cos() * -0.6
        ));
        let (acne, lit) = acne(&s);
        eprintln!("sun at {elevation} degrees: {acne} of {lit} lit pixels differ from the unshadowed image");
        assert!(lit > 1000, "{lit}");
        assert_eq!(acne, 0, "acne at {elevation} degrees");
    }
}

#[test]
fn a_cube_resting_on_the_floor_casts_a_shadow_that_touches_it() {
    let s = scene(
        r#"
[output]
width = 128
height = 96
[camera]
position = [1.5, 2.5, 3.5]
look_at = [0.0, 0.3, 0.0]
[[light]]
type = "directional"
direction = [-1.0, -1.0, -0.6]
shadows = true
[[object]]
mesh = "plane"
scale = [3.0, 1.0, 3.0]
[[object]]
mesh = "cube"
translate = [0.0, 0.5, 0.0]
scale = [0.5, 0.5, 0.5]
"#,
    );
    let (dark, _) = agrees_with_exact("cube on the floor", &s, 0);
    assert!(dark > 500, "{dark}");
}

#[test]
fn an_occluder_a_thousandth_thick_lets_no_light_through() {
    let s = scene(
        r#"
[output]
width = 96
height = 72
[camera]
position = [0.0, 4.0, 4.0]
look_at = [0.0, 0.0, 0.0]
[[light]]
type = "point"
position = [0.3, 3.0, 0.2]
shadows = true
[[object]]
mesh = "plane"
scale = [3.0, 1.0, 3.0]
[[object]]
mesh = "cube"
translate = [0.0, 1.5, 0.0]
scale = [0.6, 0.0005, 0.6]
"#,
    );
    let (dark, _) = agrees_with_exact("a 1e-3 thick occluder", &s, 0);
    assert!(dark > 300, "{dark}");
}

#[test]
fn a_near_plane_of_1e_3_and_a_far_plane_of_1e6_keep_shadows_right() {
    let s = scene(
        r#"
[output]
width = 96
height = 72
[camera]
position = [0.0, 3.0, 5.0]
look_at = [0.0, 0.3, 0.0]
near = 0.001
far = 1000000.0
[[light]]
type = "point"
position = [-2.0, 3.0, 1.0]
shadows = true
[[light]]
type = "directional"
direction = [0.5, -1.0, -0.3]
intensity = [0.4, 0.4, 0.4]
shadows = true
[[object]]
mesh = "plane"
scale = [4.0, 1.0, 4.0]
[[object]]
mesh = "sphere"
translate = [0.0, 0.7, 0.0]
scale = [0.7, 0.7, 0.7]
"#,
    );
    for k in 0..2 {
        let (dark, _) = agrees_with_exact(&format!("near 1e-3, far 1e6, light {k}"), &s, k);
        assert!(dark > 100, "{dark}");
    }
}

#[test]
fn a_point_light_a_thousandth_from_a_wall_lights_it_without_acne() {
    // The wall z = 0 faces +z; the light is 1e-3 in front of it, a ball between.
    let s = scene(
        r#"
[output]
width = 96
height = 96
[camera]
position = [0.0, 0.0, 4.0]
look_at = [0.0, 0.0, 0.0]
[[light]]
type = "point"
position = [0.0, 0.0, 0.001]
attenuation = [1.0, 0.0, 1.0]
shadows = true
[[object]]
mesh = "plane"
rotate_degrees = [90.0, 0.0, 0.0]
scale = [2.0, 1.0, 2.0]
subdivisions = 8
[[object]]
mesh = "sphere"
translate = [0.6, 0.4, 0.3]
scale = [0.15, 0.15, 0.15]
"#,
    );
    let (acne, lit) = acne(&s);
    eprintln!(
        "light 1e-3 from a wall: {acne} of {lit} lit pixels differ from the unshadowed image"
    );
    assert!(lit > 2000, "{lit}");
    assert_eq!(acne, 0);
    let (dark, _) = agrees_with_exact("light 1e-3 from a wall", &s, 0);
    assert!(dark > 20, "{dark}");
}

#[test]
fn an_occluder_almost_touching_the_light_casts_its_whole_shadow() {
    let s = scene(
        r#"
[output]
width = 96
height = 72
[camera]
position = [0.0, 5.0, 5.0]
look_at = [0.0, 0.0, 0.0]
[[light]]
type = "point"
position = [0.0, 3.0, 0.0]
shadows = true
[[object]]
mesh = "plane"
scale = [4.0, 1.0, 4.0]
[[object]]
mesh = "sphere"
translate = [0.0, 2.899, 0.0]
scale = [0.1, 0.1, 0.1]
"#,
    );
    let (dark, _) = agrees_with_exact("occluder 1e-3 from the light", &s, 0);
    assert!(dark > 500, "{dark}");
}

#[test]
fn a_light_inside_a_closed_box_leaves_only_ambient_outside() {
    let s = scene(
        r#"
[output]
width = 80
height = 60
[camera]
position = [0.0, 3.0, 5.0]
look_at = [0.0, 0.5, 0.0]
[ambient]
intensity = [0.1, 0.1, 0.1]
[[light]]
type = "point"
position = [0.1, 1.0, 0.05]
shadows = true
[[object]]
mesh = "plane"
scale = [3.0, 1.0, 3.0]
[[object]]
mesh = "cube"
translate = [0.0, 1.0, 0.0]
scale = [0.5, 0.5, 0.5]
"#,
    );
    let mut dark = s.clone();
    dark.lights.clear();
    for backend in [Backend::Gpu, Backend::Cpu] {
        let (img, _, _) = render(backend, &s);
        let (ambient, _, _) = render(backend, &dark);
        let worst = img
            .linear()
            .iter()
            .zip(ambient.linear())
            .map(|(a, b)| (a - b).abs())
            .fold(0.0f32, f32::max);
        eprintln!(
            "{backend:?}, a light in a closed box: largest difference from ambient alone {worst:e}"
        );
        assert!(worst <= 1e-6, "{backend:?}: {worst}");
    }
}

#[test]
fn a_caster_behind_the_camera_shadows_the_view() {
    let s = scene(
        r#"
[output]
width = 96
height = 72
[camera]
position = [0.0, 2.0, 4.0]
look_at = [0.0, 0.0, 0.0]
[[light]]
type = "directional"
direction = [0.0, -0.6, -1.0]
shadows = true
[[object]]
mesh = "plane"
scale = [4.0, 1.0, 4.0]
[[object]]
mesh = "cube"
translate = [0.0, 3.5, 6.5]
scale = [0.8, 0.8, 0.8]
"#,
    );
    let (dark, _) = agrees_with_exact("caster behind the camera", &s, 0);
    assert!(
        dark > 300,
        "{dark}: the caster's shadow should fall in view"
    );
}

#[test]
fn a_coarse_spheres_terminator_shadows_itself_where_the_exact_sphere_does_not() {
    // Eight segments: a facet beside the terminator can face away from the light while the
    // interpolated normal still faces it, and its neighbours stand between the point and
    // the light. Exact visibility on those triangles says so, and the GPU agrees; the exact
    // sphere has no such band.
    let s = scene(
        r#"
[output]
width = 96
height = 96
[camera]
position = [0.0, 0.0, 4.0]
look_at = [0.0, 0.0, 0.0]
fov_y_degrees = 35.0
[[light]]
type = "directional"
direction = [-1.0, -0.2, 0.0]
shadows = true
[[object]]
mesh = "sphere"
subdivisions = 8
"#,
    );
    // Pixels that face the light by their shading normal but receive none of it.
    let band = |backend| {
        let mut t = s.clone();
        t.output.layers = vec![Layer::Shadow, Layer::Normal];
        let out = renderer(backend).render(&t, Format::Exr).unwrap();
        let shadow = channel(&out.layers.images[0], 0);
        let n = out.layers.images[1].f32s().unwrap().to_vec();
        let l = glam::Vec3::new(1.0, 0.2, 0.0).normalize();
        (0..shadow.len())
            .filter(|&i| {
                let nn = glam::Vec3::new(n[3 * i], n[3 * i + 1], n[3 * i + 2]);
                nn.length() > 0.5 && nn.dot(l) > 0.05 && shadow[i] < 0.5
            })
            .count()
    };
    let (gpu, cpu, exact_sphere) = (
        band(Backend::Gpu),
        band(Backend::Cpu),
        band(Backend::Analytic),
    );
    eprintln!("terminator of an 8-segment sphere: {cpu} px self-shadowed while facing the light (CPU exact), {gpu} (GPU), {exact_sphere} (the exact sphere)");
    assert_eq!(exact_sphere, 0);
    assert!(cpu > 20, "{cpu}");
    agrees_with_exact("coarse sphere's terminator", &s, 0);
}

#[test]
fn shadows_that_fall_outside_the_view_change_no_byte_and_say_so() {
    // The ball is out of the frame, beside it, and its shadow falls away from the floor,
    // which is all the camera sees.
    let s = scene(
        r#"
[output]
width = 96
height = 64
[camera]
position = [0.0, 1.0, 6.0]
look_at = [0.0, 1.0, 0.0]
fov_y_degrees = 20.0
[[light]]
type = "directional"
direction = [1.0, -0.2, 0.0]
shadows = true
[[object]]
mesh = "plane"
translate = [0.0, 0.0, 3.0]
scale = [2.0, 1.0, 1.0]
[[object]]
mesh = "sphere"
translate = [5.0, 1.0, 0.0]
scale = [0.3, 0.3, 0.3]
"#,
    );
    let r = gpu_renderer();
    let shadowed = r.render(&s, Format::Png).unwrap();
    let plain = r.render(&unshadowed(&s), Format::Png).unwrap();
    assert_eq!(shadowed.image.pixels, plain.image.pixels);
    let left_out = serde_json::to_string(&shadowed.report).unwrap();
    assert!(
        left_out.contains("no caster can shadow a receiver the camera sees"),
        "{left_out}"
    );
}

#[test]
fn objects_that_do_not_cast_or_receive_shadows_have_none_on_every_backend() {
    let base = r#"
[output]
width = 64
height = 48
[camera]
position = [0.0, 3.0, 4.0]
look_at = [0.0, 0.0, 0.0]
[[light]]
type = "point"
position = [0.5, 3.0, 0.5]
shadows = true
[[object]]
mesh = "plane"
scale = [3.0, 1.0, 3.0]
RECEIVE
[[object]]
mesh = "sphere"
translate = [0.0, 1.0, 0.0]
scale = [0.5, 0.5, 0.5]
CAST
"#;
    for (receive, cast) in [
        ("receive_shadows = false", ""),
        ("", "cast_shadows = false"),
    ] {
        let s = scene(&base.replace("RECEIVE", receive).replace("CAST", cast));
        for backend in [Backend::Gpu, Backend::Cpu, Backend::Analytic] {
            let (img, shadow, ids) = render(backend, &s);
            let (plain, _, _) = render(backend, &unshadowed(&s));
            // The floor: where the ball, which receives its own, would cast.
            let (a, b) = (img.linear(), plain.linear());
            let worst = (0..ids.len())
                .filter(|&i| ids[i] == 1)
                .flat_map(|i| (0..3).map(move |c| 4 * i + c))
                .map(|i| (a[i] - b[i]).abs())
                .fold(0.0f32, f32::max);
            assert!(worst <= 1e-6, "{backend:?} ({receive}{cast}): {worst}");
            // Nothing on the floor is in shadow.
            let f = channel(&shadow, 0);
            let floor: Vec<f32> = (0..ids.len())
                .filter(|&i| ids[i] == 1)
                .map(|i| f[i])
                .collect();
            assert!(floor.len() > 1000, "{}", floor.len());
            let shaded = floor.iter().filter(|&&v| v < 1.0).count();
            let least = floor.iter().copied().fold(1.0f32, f32::min);
            assert_eq!(
                shaded, 0,
                "{backend:?} ({receive}{cast}): {shaded} floor pixels below 1, the least {least}"
            );
        }
    }
}
