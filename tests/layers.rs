//! The GPU's output layers against truth: depth and distance of a tilted plane (whose
//! triangles are the exact surface) against the closed form at every pixel centre, at near
//! and far planes where a depth buffer would collapse to a few values; every layer against
//! the f64 reference; ids against the analytic backend; flat normals exactly the polygon's;
//! and colour untouched by asking for layers. Validation is on for every render.

mod common;
use common::*;
use glam::DVec3;
use sheen::image::Format;
use sheen::layers::{Layer, LayerImage};
use sheen::{Backend, RenderOptions, Rendered, Renderer, Scene};

const ALL: [Layer; 6] = [
    Layer::Depth,
    Layer::Distance,
    Layer::Normal,
    Layer::Position,
    Layer::ObjectId,
    Layer::MaterialId,
];

fn render(backend: Backend, scene: &Scene, layers: &[Layer]) -> Rendered {
    let options = RenderOptions {
        backend,
        validate: true,
        no_cache: true,
        layers: Some(layers.to_vec()),
        ..RenderOptions::default()
    };
    let renderer = Renderer::new(&options).unwrap_or_else(|e| {
        panic!("cannot create the renderer ({e}); install mesa-vulkan-drivers, libvulkan1 and vulkan-validationlayers")
    });
    renderer
        .render(scene, Format::Exr)
        .unwrap_or_else(|e| panic!("{} render failed: {e}", backend.name()))
}

fn layer(r: &Rendered, l: Layer) -> &LayerImage {
    r.layers
        .get(l)
        .unwrap_or_else(|| panic!("no {} layer came back", l.name()))
}

/// A plane tilted `tilt` degrees about x through `centre`, scaled to fill the view, seen by
/// the default camera (eye (0, 0, 5) looking at the origin, y up).
fn tilted_plane(ortho: bool, near: f64, far: f64, msaa: u32, tilt: f64) -> Scene {
    let projection = if ortho {
        "projection = \"orthographic\"\nview_height = 3.0"
    } else {
        "fov_y_degrees = 45.0"
    };
    scene(&format!(
        r#"
[output]
width = 64
height = 48
msaa = {msaa}
[camera]
position = [0.0, 0.0, 5.0]
near = {near:e}
far = {far:e}
{projection}
[[light]]
type = "directional"
direction = [0.0, -0.3, -1.0]
[[object]]
mesh = "plane"
subdivisions = 4
shading = "phong"
translate = [0.0, 0.2, -1.0]
rotate_degrees = [{tilt}, 0.0, 0.0]
scale = [3.0, 3.0, 3.0]
"#
    ))
}

/// The closed form: the camera ray through the centre of pixel `(x, y)` hits the plane
/// through `c` with unit normal `n`: (depth along the view axis, distance from the eye,
/// the hit point). Built from the camera's parameters here, not from sheen's matrices.
fn plane_truth(
    x: u32,
    y: u32,
    (w, h): (u32, u32),
    ortho: bool,
    c: DVec3,
    n: DVec3,
) -> (f64, f64, DVec3) {
    let eye = DVec3::new(0.0, 0.0, 5.0);
    let (forward, right, up) = (-DVec3::Z, DVec3::X, DVec3::Y);
    let aspect = f64::from(w) / f64::from(h);
    let sx = 2.0 * (f64::from(x) + 0.5) / f64::from(w) - 1.0;
    let sy = 1.0 - 2.0 * (f64::from(y) + 0.5) / f64::from(h);
    let (origin, dir) = if ortho {
        let half = 1.5;
        (eye + right * sx * half * aspect + up * sy * half, forward)
    } else {
        let t = (45.0f64.to_radians() / 2.0).tan();
        (eye, forward + right * sx * t * aspect + up * sy * t)
    };
    let t = (c - origin).dot(n) / dir.dot(n);
    let hit = origin + t * dir;
    ((hit - eye).dot(forward), (hit - eye).length(), hit)
}

/// Pixels whose 3x3 neighbourhood an object covers in `ids`.
fn covered_interior(ids: &LayerImage) -> Vec<(u32, u32)> {
    let v = ids.u32s().expect("an id layer");
    let (w, h) = (ids.width, ids.height);
    let at = |x: u32, y: u32| v[(y * w + x) as usize];
    let mut out = Vec::new();
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            if (0..9).all(|k| at(x + k % 3 - 1, y + k / 3 - 1) != 0) {
                out.push((x, y));
            }
        }
    }
    out
}

#[test]
fn plane_depth_and_distance_match_the_closed_form_at_extreme_near_and_far() {
    let tilt = 60.0f64;
    let n = DVec3::new(0.0, tilt.to_radians().cos(), tilt.to_radians().sin());
    let c = DVec3::new(0.0, 0.2, -1.0);
    for ortho in [false, true] {
        for (near, far) in [(1e-3, 1e6), (0.1, 100.0)] {
            for msaa in [1, 4] {
                let case = format!("ortho {ortho}, near {near:e}, far {far:e}, msaa {msaa}");
                let s = tilted_plane(ortho, near, far, msaa, tilt);
                let r = render(
                    Backend::Gpu,
                    &s,
                    &[
                        Layer::Depth,
                        Layer::Distance,
                        Layer::Position,
                        Layer::ObjectId,
                    ],
                );
                let pixels = covered_interior(layer(&r, Layer::ObjectId));
                assert!(
                    pixels.len() > 500,
                    "{case}: {} interior pixels",
                    pixels.len()
                );
                let (mut worst_depth, mut worst_distance, mut worst_position) = (0.0, 0.0, 0.0);
                let mut depths = std::collections::BTreeSet::new();
                for &(x, y) in &pixels {
                    let (depth, distance, hit) = plane_truth(x, y, (64, 48), ortho, c, n);
                    let d = layer(&r, Layer::Depth).at(x, y)[0];
                    let e = layer(&r, Layer::Distance).at(x, y)[0];
                    let p = layer(&r, Layer::Position).at(x, y);
                    worst_depth = f64::max(worst_depth, ((d - depth) / depth).abs());
                    worst_distance = f64::max(worst_distance, ((e - distance) / distance).abs());
                    let dp = (DVec3::new(p[0], p[1], p[2]) - hit).length() / distance;
                    worst_position = f64::max(worst_position, dp);
                    depths.insert(d.to_bits());
                }
                eprintln!(
                    "{case}: depth {worst_depth:.1e}, distance {worst_distance:.1e}, \
                     position {worst_position:.1e}, {} distinct depths",
                    depths.len()
                );
                assert!(
                    worst_depth <= 1e-5,
                    "{case}: depth relative error {worst_depth:e}"
                );
                assert!(
                    worst_distance <= 1e-5,
                    "{case}: distance relative error {worst_distance:e}"
                );
                assert!(
                    worst_position <= 1e-5,
                    "{case}: position error {worst_position:e} of the distance"
                );
                // A tilted plane has a different depth on every row: no collapse to a few
                // values, as depth rebuilt from a 1e-3 .. 1e6 z-buffer would give.
                assert!(
                    depths.len() > 40,
                    "{case}: {} distinct depths",
                    depths.len()
                );
                // Where nothing is drawn (the plane leaves the top corners empty): +inf.
                let corner = layer(&r, Layer::ObjectId).at(0, 0)[0];
                if corner == 0.0 {
                    assert_eq!(layer(&r, Layer::Depth).at(0, 0)[0], f64::INFINITY, "{case}");
                    assert_eq!(
                        layer(&r, Layer::Distance).at(0, 0)[0],
                        f64::INFINITY,
                        "{case}"
                    );
                }
            }
        }
    }
}

/// Two objects overlapping, a sphere with a file material beside the cube: every layer.
fn two_objects(msaa: u32, shading: &str, normal_space: &str) -> Scene {
    scene(&format!(
        r#"
[output]
width = 56
height = 40
msaa = {msaa}
normal_space = "{normal_space}"
[camera]
position = [1.5, 1.2, 4.5]
[[light]]
type = "point"
position = [2.0, 3.0, 4.0]
[[object]]
mesh = "cube"
name = "box"
shading = "{shading}"
rotate_degrees = [10.0, 30.0, 0.0]
[[object]]
mesh = "sphere"
subdivisions = 24
shading = "{shading}"
translate = [0.9, 0.3, 0.6]
scale = [0.6, 0.6, 0.6]
"#
    ))
}

#[test]
fn every_layer_matches_the_reference_rasterizer() {
    for shading in ["flat", "gouraud", "phong"] {
        for msaa in [1, 4] {
            for space in ["world", "camera"] {
                let case = format!("{shading}, msaa {msaa}, {space} normals");
                let s = two_objects(msaa, shading, space);
                let gpu = render(Backend::Gpu, &s, &ALL);
                let cpu = render(Backend::Cpu, &s, &ALL);
                let ids = layer(&cpu, Layer::ObjectId);
                let pixels = covered_interior(ids);
                assert!(pixels.len() > 300, "{case}: {} pixels", pixels.len());
                for l in ALL {
                    let (g, c) = (layer(&gpu, l), layer(&cpu, l));
                    let mut worst = 0.0f64;
                    let mut differing = 0;
                    for &(x, y) in &pixels {
                        let (a, b) = (g.at(x, y), c.at(x, y));
                        if l.is_id() {
                            differing += usize::from(a != b);
                            continue;
                        }
                        // Relative for depth and distance; absolute for unit normals and for
                        // positions (scene size about 1).
                        let scale = match l {
                            Layer::Depth | Layer::Distance => b[0].abs(),
                            _ => 1.0,
                        };
                        for (u, v) in a.iter().zip(&b) {
                            worst = worst.max((u - v).abs() / scale);
                        }
                    }
                    if l.is_id() {
                        // Ids differ only where the two rasterizers split an edge between
                        // the objects differently.
                        assert!(
                            differing * 50 <= pixels.len(),
                            "{case}: {} ids differ in {differing} of {} pixels",
                            l.name(),
                            pixels.len()
                        );
                    } else {
                        let tolerance = if l == Layer::Normal { 1e-4 } else { 1e-5 };
                        assert!(worst <= tolerance, "{case}: {} error {worst:e}", l.name());
                    }
                }
                // Space as asked: camera-space normals of a surface the camera sees point
                // towards it (z > 0), world-space ones need not.
                if space == "camera" {
                    let n = layer(&gpu, Layer::Normal);
                    let front = pixels.iter().filter(|&&(x, y)| n.at(x, y)[2] > 0.0).count();
                    assert!(
                        front * 10 >= pixels.len() * 9,
                        "{case}: {front} face the camera"
                    );
                }
            }
        }
    }
}

#[test]
fn ids_are_those_of_the_scene_and_the_analytic_backend_at_pixel_centres() {
    for msaa in [1, 4] {
        let s = two_objects(msaa, "phong", "world");
        let gpu = render(Backend::Gpu, &s, &[Layer::ObjectId, Layer::MaterialId]);
        let truth = render(Backend::Analytic, &s, &[Layer::ObjectId]);
        let (g, t) = (layer(&gpu, Layer::ObjectId), layer(&truth, Layer::ObjectId));
        let (gv, tv) = (g.u32s().unwrap(), t.u32s().unwrap());
        assert!(
            gv.iter().all(|&id| id <= 2),
            "msaa {msaa}: an id not in the scene"
        );
        assert!(gv.contains(&1) && gv.contains(&2) && gv.contains(&0));
        let (w, h) = (g.width, g.height);
        let mut wrong = 0;
        for y in 0..h {
            for x in 0..w {
                let i = (y * w + x) as usize;
                if gv[i] == tv[i] {
                    continue;
                }
                // Within one pixel of a silhouette: some neighbour's true id differs.
                let near_edge = (0..9).any(|k| {
                    let (nx, ny) = (x as i64 + k % 3 - 1, y as i64 + k / 3 - 1);
                    nx >= 0
                        && ny >= 0
                        && nx < i64::from(w)
                        && ny < i64::from(h)
                        && tv[(ny as u32 * w + nx as u32) as usize] != tv[i]
                });
                wrong += usize::from(!near_edge);
            }
        }
        assert_eq!(wrong, 0, "msaa {msaa}: ids wrong away from silhouettes");
        // Each built-in object has its own material: material ids follow object ids.
        let m = layer(&gpu, Layer::MaterialId).u32s().unwrap();
        assert_eq!(m, gv, "msaa {msaa}");
        // The report names every id.
        let ids = gpu.report.ids.as_ref().expect("ids in the report");
        assert_eq!(ids.objects[0].name, "box");
        assert_eq!(ids.objects[1].name, "sphere");
        assert_eq!(ids.materials.len(), 2);
    }
}

#[test]
fn flat_normals_are_exactly_the_face_normals() {
    let s = two_objects(1, "flat", "world");
    let mut s = s;
    s.objects[0].rotate_degrees = [0.0; 3];
    s.objects.truncate(1);
    let r = render(Backend::Gpu, &s, &[Layer::Normal, Layer::ObjectId]);
    let n = layer(&r, Layer::Normal);
    let pixels = covered_interior(layer(&r, Layer::ObjectId));
    assert!(pixels.len() > 200);
    let faces = [DVec3::X, DVec3::Y, DVec3::Z];
    for (x, y) in pixels {
        let v = n.at(x, y);
        let v = DVec3::new(v[0], v[1], v[2]);
        assert!(
            faces.contains(&v),
            "({x}, {y}): {v} is not the normal of a visible face"
        );
    }
}

#[test]
fn colour_is_the_same_with_and_without_layers_and_nothing_is_made_for_none() {
    let s = two_objects(4, "phong", "world");
    for format in [Format::Png, Format::Exr] {
        let plain = gpu_renderer().render(&s, format).unwrap();
        let r = Renderer::new(&RenderOptions {
            validate: true,
            no_cache: true,
            layers: Some(ALL.to_vec()),
            ..RenderOptions::default()
        })
        .unwrap()
        .render(&s, format)
        .unwrap();
        assert_eq!(plain.image, r.image, "{format:?}");
        assert!(plain.layers.is_empty());
        let explain = |x: &Rendered| {
            x.report
                .explain
                .as_ref()
                .unwrap()
                .resources
                .iter()
                .filter(|r| r.name.contains("layer"))
                .count()
        };
        assert_eq!(explain(&plain), 0);
        // Per layer and slot: the target, the multisampled image, a readback where staged.
        assert!(explain(&r) >= 2 * ALL.len(), "{}", explain(&r));
    }
}

/// A unit sphere of `subdivisions` seen from (0, 0, 5), Phong-shaded.
fn sphere(subdivisions: u32) -> Scene {
    scene(&format!(
        r#"
[output]
width = 64
height = 64
[[light]]
type = "directional"
[[object]]
mesh = "sphere"
subdivisions = {subdivisions}
shading = "phong"
"#
    ))
}

/// The depth at which the ray through the centre of pixel `(x, y)` of a 64x64 view with a
/// 45° field of view from (0, 0, 5) meets the unit sphere at the origin, and the point, if
/// it does.
fn sphere_hit(x: u32, y: u32) -> Option<(f64, DVec3)> {
    let t = (45.0f64.to_radians() / 2.0).tan();
    let sx = 2.0 * (f64::from(x) + 0.5) / 64.0 - 1.0;
    let sy = 1.0 - 2.0 * (f64::from(y) + 0.5) / 64.0;
    let d = DVec3::new(sx * t, sy * t, -1.0);
    let o = DVec3::new(0.0, 0.0, 5.0);
    // |o + s d|^2 = 1, nearest root; depth = s (d has unit length along the view axis).
    let (a, b, c) = (d.dot(d), 2.0 * o.dot(d), o.dot(o) - 1.0);
    let disc = b * b - 4.0 * a * c;
    (disc >= 0.0).then(|| {
        let s = (-b - disc.sqrt()) / (2.0 * a);
        (s, o + s * d)
    })
}

#[test]
fn a_tessellated_sphere_matches_the_reference_and_closes_on_the_exact_one() {
    let mut gaps = Vec::new();
    let mut angles = Vec::new();
    for s in [16, 32, 64] {
        let scene = sphere(s);
        let gpu = render(
            Backend::Gpu,
            &scene,
            &[
                Layer::Depth,
                Layer::Normal,
                Layer::Position,
                Layer::ObjectId,
            ],
        );
        let cpu = render(Backend::Cpu, &scene, &[Layer::Depth, Layer::ObjectId]);
        let pixels = covered_interior(layer(&cpu, Layer::ObjectId));
        assert!(pixels.len() > 400, "{s}: {} pixels", pixels.len());
        let (mut to_reference, mut gap, mut angle) = (0.0f64, 0.0f64, 0.0f64);
        for &(x, y) in &pixels {
            let g = layer(&gpu, Layer::Depth).at(x, y)[0];
            let c = layer(&cpu, Layer::Depth).at(x, y)[0];
            to_reference = to_reference.max(((g - c) / c).abs());
            let Some((exact, hit)) = sphere_hit(x, y) else {
                continue;
            };
            gap = gap.max(((g - exact) / exact).abs());
            // The interpolated normal against the exact sphere's at the pixel centre's ray.
            let n = layer(&gpu, Layer::Normal).at(x, y);
            angle = angle.max(DVec3::new(n[0], n[1], n[2]).angle_between(hit));
        }
        assert!(
            to_reference <= 1e-5,
            "{s}: GPU against the reference {to_reference:e}"
        );
        // Vertices are at most 2π/s apart on the sphere: no normal is further off.
        let bound = 2.0 * std::f64::consts::PI / f64::from(s);
        assert!(angle <= bound, "{s}: normal {angle} rad off, bound {bound}");
        gaps.push(gap);
        angles.push(angle);
    }
    eprintln!("sphere 16/32/64: depth gap to the exact sphere {gaps:?}, normal angle {angles:?}");
    // The chord's sag is second order in the facet size: halving it divides the gap by
    // about 4; the normals' error, from the same sag, closes as fast or at first order.
    for k in 0..2 {
        assert!(gaps[k] / gaps[k + 1] >= 3.0, "depth gaps {gaps:?}");
        assert!(angles[k] / angles[k + 1] >= 1.5, "normal angles {angles:?}");
    }
}
