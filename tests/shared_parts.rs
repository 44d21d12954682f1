//! The scene preparation both renderers share, against values worked out by hand.
//!
//! The GPU path and the CPU reference both draw from `sheen::shading::Prepared`: the camera
//! matrices, the tessellated meshes, the light samples and the object transforms are made once
//! and handed to each. A mistake there appears in both images alike, so the GPU-vs-CPU parity
//! tests cannot see it. These tests check those parts against the contract
//! (`docs/scene-format.md`), the documented choices (`docs/scenes.md`) and the conventions the
//! code's own documentation states (Vulkan clip space with y down so that image row 0 is the
//! top of the view, reverse-Z depth with near at 1 and far at 0), with every expected number
//! derived in the comments from those rules, never read from the code's output.

use glam::{DVec3, DVec4};
use sheen::scene::{Camera, CameraFrame, Projection, SampleKind};
use sheen::shading::Prepared;
use sheen::Scene;

const EPS: f64 = 1e-12;

fn scene(text: &str) -> Scene {
    Scene::from_toml(text, None).unwrap_or_else(|e| panic!("test scene does not parse: {e}"))
}

fn prepared(text: &str) -> Prepared {
    Prepared::new(&scene(text), None).unwrap_or_else(|e| panic!("scene does not prepare: {e}"))
}

/// `world` through the camera: the clip coordinates of `view_proj * (world - eye, 1)` (the
/// matrix takes camera-relative points) and their perspective division, the NDC.
fn project(f: &CameraFrame, world: [f64; 3]) -> (DVec4, DVec3) {
    let clip = f.view_proj * (DVec3::from(world) - f.eye).extend(1.0);
    (clip, clip.truncate() / clip.w)
}

fn assert_ndc(f: &CameraFrame, world: [f64; 3], expected: [f64; 3], why: &str) {
    let (clip, ndc) = project(f, world);
    assert!(
        clip.w > 0.0,
        "{world:?} is in front of the camera, so clip w must be positive, got {clip:?} ({why})"
    );
    assert!(
        (ndc - DVec3::from(expected)).abs().max_element() < EPS,
        "{world:?} should project to NDC {expected:?}: {why}; got {ndc:?}"
    );
}

#[test]
fn perspective_camera_projects_points_where_the_conventions_put_them() {
    // Eye (0, 0, 5) looking at the origin, up +y, fov_y 90°, 200 x 100 pixels (aspect 2),
    // near 1, far 11. The view axis is -z, so a world point (x, y, z) is at distance
    // d = 5 - z in front of the eye, with x to the right and y up.
    //   tan(fov/2) = tan 45° = 1: at distance d the view spans y in [-d, d] and, at aspect 2,
    //   x in [-2d, 2d]. So NDC x = x / (2d), and with Vulkan's y down (NDC y = -1 is the top
    //   of the viewport, image row 0, the top of the view) NDC y = -y / d.
    //   Reverse-Z depth = a + b/d with 1 at d = near = 1 and 0 at d = far = 11:
    //   a + b = 1 and a + b/11 = 0 give b = 11/10 = 1.1 and a = -0.1.
    let cam = Camera {
        position: [0.0, 0.0, 5.0],
        look_at: [0.0, 0.0, 0.0],
        up: [0.0, 1.0, 0.0],
        projection: Projection::Perspective,
        fov_y_degrees: 90.0,
        near: 1.0,
        far: 11.0,
        ..Camera::default()
    };
    let f = CameraFrame::new(&cam, 200, 100);
    assert_eq!(f.eye, DVec3::new(0.0, 0.0, 5.0), "eye = camera position");
    assert_eq!(f.ortho_view_dir, None, "perspective: V is not constant");
    for (world, ndc, why) in [
        // d = 5: depth -0.1 + 1.1/5 = 0.12.
        (
            [0.0, 0.0, 0.0],
            [0.0, 0.0, 0.12],
            "look-at point at the centre",
        ),
        // y = d tan 45° = 5 at d = 5.
        (
            [0.0, 5.0, 0.0],
            [0.0, -1.0, 0.12],
            "top of the frustum on row 0",
        ),
        ([0.0, -5.0, 0.0], [0.0, 1.0, 0.12], "bottom of the frustum"),
        // x = 2 * 5 = 10 at d = 5 (+x is right).
        ([10.0, 0.0, 0.0], [1.0, 0.0, 0.12], "right edge at aspect 2"),
        ([-10.0, 5.0, 0.0], [-1.0, -1.0, 0.12], "top-left corner"),
        // d = 2: x = 2/4, y = -1/2, depth -0.1 + 1.1/2 = 0.45.
        (
            [2.0, 1.0, 3.0],
            [0.5, -0.5, 0.45],
            "an off-axis point at d = 2",
        ),
        // The near plane z = 5 - 1 = 4 at depth 1; its top edge y = 1 tan 45° = 1.
        (
            [0.0, 0.0, 4.0],
            [0.0, 0.0, 1.0],
            "near plane at depth 1 (reverse-Z)",
        ),
        (
            [0.0, 1.0, 4.0],
            [0.0, -1.0, 1.0],
            "top edge of the near plane",
        ),
        // The far plane z = 5 - 11 = -6 at depth 0.
        (
            [0.0, 0.0, -6.0],
            [0.0, 0.0, 0.0],
            "far plane at depth 0 (reverse-Z)",
        ),
        // d = 6, halfway in distance: -0.1 + 1.1/6 = 1/12, not 1/2.
        (
            [0.0, 0.0, -1.0],
            [0.0, 0.0, 1.0 / 12.0],
            "depth is 1/d-shaped",
        ),
    ] {
        assert_ndc(&f, world, ndc, why);
    }
}

#[test]
fn perspective_camera_off_the_axes_builds_its_basis_from_look_at_and_up() {
    // Eye (5, 0, 0) looking at (0, 0, 0) with a non-unit up (0, 3, 0): the view direction is
    // -x; right = forward x up = (-1, 0, 0) x (0, 1, 0) = (0, 0, -1); up stays +y.
    // fov_y 90°, 100 x 100 (aspect 1), near 1, far 11: at distance d = 5 - x the view spans
    // [-d, d] both ways; NDC x = (-z)/d, NDC y = -y/d, depth -0.1 + 1.1/d as above.
    let cam = Camera {
        position: [5.0, 0.0, 0.0],
        look_at: [0.0, 0.0, 0.0],
        up: [0.0, 3.0, 0.0],
        projection: Projection::Perspective,
        fov_y_degrees: 90.0,
        near: 1.0,
        far: 11.0,
        ..Camera::default()
    };
    let f = CameraFrame::new(&cam, 100, 100);
    assert_eq!(f.eye, DVec3::new(5.0, 0.0, 0.0), "eye = camera position");
    for (world, ndc, why) in [
        (
            [0.0, 0.0, 0.0],
            [0.0, 0.0, 0.12],
            "look-at point at the centre",
        ),
        // Right is -z here: z = -5 at d = 5 is the right edge.
        (
            [0.0, 0.0, -5.0],
            [1.0, 0.0, 0.12],
            "right is -z for this eye",
        ),
        ([0.0, 5.0, 0.0], [0.0, -1.0, 0.12], "up is +y, on row 0"),
        // d = 2: x = -1/2, y = 1/2, depth 0.45.
        (
            [3.0, -1.0, 1.0],
            [-0.5, 0.5, 0.45],
            "an off-axis point at d = 2",
        ),
        ([4.0, 0.0, 0.0], [0.0, 0.0, 1.0], "near plane at depth 1"),
    ] {
        assert_ndc(&f, world, ndc, why);
    }
}

#[test]
fn orthographic_camera_projects_points_where_the_conventions_put_them() {
    // Eye (0, 0, 5) looking at the origin, view_height 4, 200 x 100 pixels (aspect 2),
    // near 1, far 11. The view volume is y in [-2, 2] and x in [-4, 4] at every distance, so
    // NDC x = x / 4 and (y down) NDC y = -y / 2. Depth is linear in d = 5 - z with 1 at
    // d = near = 1 and 0 at d = far = 11: depth = (11 - d) / 10. Clip w is 1 everywhere.
    let cam = Camera {
        position: [0.0, 0.0, 5.0],
        look_at: [0.0, 0.0, 0.0],
        up: [0.0, 1.0, 0.0],
        projection: Projection::Orthographic,
        view_height: 4.0,
        near: 1.0,
        far: 11.0,
        ..Camera::default()
    };
    let f = CameraFrame::new(&cam, 200, 100);
    // V is the unit vector opposite the viewing direction -z, the same at every point.
    assert_eq!(f.ortho_view_dir, Some(DVec3::Z), "orthographic V = +z");
    let v = f.view_dir(DVec3::new(3.0, -1.0, -7.0));
    assert_eq!(v, DVec3::Z, "orthographic V is the same everywhere");
    for (world, ndc, why) in [
        // d = 5: depth (11 - 5)/10 = 0.6.
        (
            [0.0, 0.0, 0.0],
            [0.0, 0.0, 0.6],
            "look-at point at the centre",
        ),
        // y = view_height / 2 = 2 at any depth; here d = 9, depth 0.2.
        (
            [0.0, 2.0, -4.0],
            [0.0, -1.0, 0.2],
            "top of the view volume on row 0",
        ),
        // x = view_height / 2 * aspect = 4.
        ([4.0, 0.0, 0.0], [1.0, 0.0, 0.6], "right edge at aspect 2"),
        // d = 2: (-2/4, 1/2), depth 0.9.
        (
            [-2.0, -1.0, 3.0],
            [-0.5, 0.5, 0.9],
            "an off-axis point at d = 2",
        ),
        (
            [1.0, 1.0, 4.0],
            [0.25, -0.5, 1.0],
            "near plane at depth 1 (reverse-Z)",
        ),
        (
            [1.0, 1.0, -6.0],
            [0.25, -0.5, 0.0],
            "far plane at depth 0 (reverse-Z)",
        ),
    ] {
        assert_ndc(&f, world, ndc, why);
    }
    let (clip, _) = project(&f, [1.0, 2.0, 3.0]);
    assert!(
        (clip.w - 1.0).abs() < EPS,
        "an orthographic projection leaves w = 1, got {clip:?}"
    );
}

#[test]
fn prepared_camera_and_object_transforms_are_camera_relative() {
    // Eye (1, -2, 5). An object with scale (2, 1, 1), rotation 90° about Z, translation
    // (1, 2, 3): scale first, then the rotation, then the translation (the contract's order).
    // The object-space point (1, 0, 0) scales to (2, 0, 0), turns (right-handed, about +z)
    // to (0, 2, 0), moves to (1, 4, 3) in the world, and is (1, 4, 3) - (1, -2, 5) =
    // (0, 6, -2) relative to the eye.
    let p = prepared(
        "[output]\nwidth = 200\nheight = 100\n\
         [camera]\nposition = [1.0, -2.0, 5.0]\nlook_at = [1.0, -2.0, 0.0]\n\
         fov_y_degrees = 90.0\nnear = 1.0\nfar = 11.0\n\
         [[object]]\nmesh = \"plane\"\nsubdivisions = 3\ntranslate = [1.0, 2.0, 3.0]\n\
         rotate_degrees = [0.0, 0.0, 90.0]\nscale = [2.0, 1.0, 1.0]\n",
    );
    assert_eq!(p.camera.eye, DVec3::new(1.0, -2.0, 5.0));
    let o = &p.objects[0];
    let world = o.world.transform_point3(DVec3::X);
    assert!(
        (world - DVec3::new(1.0, 4.0, 3.0)).length() < EPS,
        "T + Rz(90°)(S (1, 0, 0)) = (1, 4, 3) in the world, got {world:?}"
    );
    let rel = o.model.transform_point3(DVec3::X);
    assert!(
        (rel - DVec3::new(0.0, 6.0, -2.0)).length() < EPS,
        "model is world minus the eye: (0, 6, -2), got {rel:?}"
    );
    // Normals transform by the inverse transpose. The object-space plane x + y = c (normal
    // (1, 1, 0)) becomes x/2 + y = c after the scale (normal (1/2, 1, 0)), and the rotation
    // (x, y) -> (-y, x) turns that normal into (-1, 1/2, 0).
    let n = (o.normal_matrix * DVec3::new(1.0, 1.0, 0.0)).normalize();
    let expected = DVec3::new(-1.0, 0.5, 0.0).normalize();
    assert!(
        (n - expected).length() < EPS,
        "the normal (1, 1, 0) after S = (2, 1, 1) and Rz(90°) is along (-1, 1/2, 0), got {n:?}"
    );
    // That camera-relative point goes through view_proj as the camera's world point would: the
    // eye looks along -z at (1, -2, 0), so (1, 4, 3) is at d = 2, 6 above the axis: beyond the
    // top of the frustum (NDC y = -6/2 = -3), centred in x, depth -0.1 + 1.1/2 = 0.45.
    let clip = p.camera.view_proj * rel.extend(1.0);
    let ndc = clip.truncate() / clip.w;
    assert!(
        (ndc - DVec3::new(0.0, -3.0, 0.45)).length() < EPS,
        "(1, 4, 3) seen from (1, -2, 5) with fov 90°: NDC (0, -3, 0.45), got {ndc:?}"
    );
    // Rotations apply about X, then Y, then Z: +y turned 90° about X is +z, and +z turned 90°
    // about Y is +x.
    let q = prepared(
        "[[object]]\nmesh = \"plane\"\nsubdivisions = 3\nrotate_degrees = [90.0, 90.0, 0.0]\n",
    );
    let y = q.objects[0].world.transform_point3(DVec3::Y);
    assert!(
        (y - DVec3::X).length() < EPS,
        "+y after 90° about X then 90° about Y is +x, got {y:?}"
    );
}

/// One built-in shape's counts, from the tessellation rules of the contract (section 1) and
/// docs/scenes.md.
struct Counts {
    vertices: usize,
    triangles: usize,
    polygons: usize,
    /// How many polygons have three corners; the rest have four.
    three_cornered: usize,
}

/// The closed forms, for `s` subdivisions, with analytic normals (`normals = "auto"` on a
/// built-in shape).
///
/// - Sphere: s segments around y and r = ceil(s/2) rings (latitude bands) from pole to pole:
///   r - 1 circles of s vertices plus the two poles, 2 + s(r - 1) vertices; a fan of s
///   triangles at each pole and r - 2 bands of s quads, s r polygons and
///   2s + 2s(r - 2) = 2s(r - 1) triangles.
/// - Torus: s segments around the major circle, t = ceil(s/2) around the tube, every vertex
///   shared by four quads: s t vertices, s t quads, 2 s t triangles.
/// - Plane: an s x s grid of quads on (s + 1)^2 points: s^2 quads, 2 s^2 triangles.
/// - Cube: each face an s x s grid: 6 s^2 quads, 12 s^2 triangles. A vertex carries one
///   normal, and the analytic normal of a cube point is its face's, so each face keeps its
///   own (s + 1)^2 vertices: 6 (s + 1)^2. (Welded positions are counted separately below.)
fn expected_counts(shape: &str, s: usize) -> Counts {
    let half = s.div_ceil(2);
    match shape {
        "sphere" => Counts {
            vertices: 2 + s * (half - 1),
            triangles: 2 * s * (half - 1),
            polygons: s * half,
            three_cornered: 2 * s,
        },
        "torus" => Counts {
            vertices: s * half,
            triangles: 2 * s * half,
            polygons: s * half,
            three_cornered: 0,
        },
        "plane" => Counts {
            vertices: (s + 1) * (s + 1),
            triangles: 2 * s * s,
            polygons: s * s,
            three_cornered: 0,
        },
        "cube" => Counts {
            vertices: 6 * (s + 1) * (s + 1),
            triangles: 12 * s * s,
            polygons: 6 * s * s,
            three_cornered: 0,
        },
        _ => unreachable!(),
    }
}

fn shape(name: &str, s: usize, normals: &str) -> Prepared {
    prepared(&format!(
        "[[object]]\nmesh = \"{name}\"\nsubdivisions = {s}\nnormals = \"{normals}\"\n"
    ))
}

const SUBDIVISIONS: [usize; 5] = [3, 4, 7, 8, 32];

#[test]
fn built_in_shapes_have_the_documented_counts() {
    // Hand-counted cases first, so the closed forms themselves are checked: a sphere of
    // s = 4 is an octahedron (6 vertices, 8 triangles); a sphere of s = 3 is two fans of 3
    // triangles around a triangle (5 vertices, 6 triangles); a plane of s = 1 would be one
    // quad, of s = 3 sixteen points and 9 quads; a cube of s = 1 would be 6 quads of 4
    // vertices each, 24 vertices.
    let octahedron = expected_counts("sphere", 4);
    assert_eq!(
        (octahedron.vertices, octahedron.triangles),
        (6, 8),
        "s = 4 sphere is an octahedron"
    );
    let s3 = expected_counts("sphere", 3);
    assert_eq!((s3.vertices, s3.triangles, s3.polygons), (5, 6, 6));
    assert_eq!(expected_counts("plane", 3).vertices, 16);
    assert_eq!(expected_counts("cube", 1).vertices, 24);
    assert_eq!(
        expected_counts("torus", 3).polygons,
        6,
        "3 x ceil(3/2) quads"
    );

    for name in ["sphere", "plane", "cube", "torus"] {
        for s in SUBDIVISIONS {
            let p = shape(name, s, "auto");
            let m = &p.objects[0].mesh;
            let e = expected_counts(name, s);
            let what = format!("{name} of s = {s}");
            assert_eq!(
                m.positions.len(),
                e.vertices,
                "{what}: vertex count from the closed form"
            );
            assert_eq!(
                m.normals.len(),
                m.positions.len(),
                "{what}: one normal a vertex"
            );
            assert_eq!(
                m.triangles.len(),
                e.triangles,
                "{what}: triangle count from the closed form"
            );
            assert_eq!(
                p.triangle_count(),
                e.triangles,
                "{what}: Prepared counts the same"
            );
            assert_eq!(
                m.polygons.len(),
                e.polygons,
                "{what}: polygon count from the closed form"
            );
            let three = m.polygons.iter().filter(|q| q.len == 3).count();
            let four = m.polygons.iter().filter(|q| q.len == 4).count();
            assert_eq!(
                (three, four),
                (e.three_cornered, e.polygons - e.three_cornered),
                "{what}: triangles only at the poles, quads elsewhere"
            );
            // Every quad fans into 2 triangles of its own and every triangle into 1.
            assert_eq!(m.triangle_polygon.len(), m.triangles.len());
            for (k, q) in m.polygons.iter().enumerate() {
                let fans = m.triangle_polygon.iter().filter(|&&t| t as usize == k);
                assert_eq!(
                    fans.count(),
                    q.len as usize - 2,
                    "{what}: polygon {k}'s fan"
                );
            }
            assert!(
                m.triangles
                    .iter()
                    .flatten()
                    .all(|&v| (v as usize) < m.positions.len()),
                "{what}: triangle indices in range"
            );
        }
    }
}

#[test]
fn built_in_shapes_are_welded_under_averaged_normals() {
    // With `normals = "average"` a vertex is a surface point (docs/scenes.md: "one vertex per
    // surface point"). The cube's points are the lattice points on the surface of the
    // (s + 1)^3 grid: all of them minus the (s - 1)^3 inside, which is 6 s^2 + 2. The other
    // shapes already have one vertex per point with their analytic normals.
    for s in SUBDIVISIONS {
        let welded = [
            ("sphere", 2 + s * (s.div_ceil(2) - 1)),
            ("torus", s * s.div_ceil(2)),
            ("plane", (s + 1) * (s + 1)),
            ("cube", (s + 1).pow(3) - (s - 1).pow(3)),
        ];
        assert_eq!(
            welded[3].1,
            6 * s * s + 2,
            "the cube's surface lattice points"
        );
        for (name, vertices) in welded {
            let p = shape(name, s, "average");
            assert_eq!(
                p.objects[0].mesh.positions.len(),
                vertices,
                "{name} of s = {s} with averaged normals: one vertex per surface point"
            );
        }
    }
}

/// The outward direction of each shape at a surface point: what its analytic normal must be
/// and the side every polygon must face (counter-clockwise seen from outside).
fn outward(name: &str, p: DVec3) -> DVec3 {
    match name {
        // Unit sphere about the origin: the normal is the position itself.
        "sphere" => p,
        // Torus: from the nearest point of the tube's centre circle (radius 1 in y = 0).
        "torus" => (p - DVec3::new(p.x, 0.0, p.z).normalize()) / 0.25,
        "plane" => DVec3::Y,
        // Cube: the axis of the coordinate that is +-1 (a face; edges and corners are shared
        // by several faces and checked per face below).
        "cube" => {
            let a = p.abs();
            if a.x >= a.y && a.x >= a.z {
                DVec3::new(p.x.signum(), 0.0, 0.0)
            } else if a.y >= a.z {
                DVec3::new(0.0, p.y.signum(), 0.0)
            } else {
                DVec3::new(0.0, 0.0, p.z.signum())
            }
        }
        _ => unreachable!(),
    }
}

/// Checks that `angles` take `n` distinct values, `2 pi / n` apart around the circle, each
/// `each` times.
fn evenly_spaced(angles: impl Iterator<Item = f64>, n: usize, each: usize, what: &str) {
    use std::f64::consts::TAU;
    let mut a: Vec<f64> = angles.map(|x| x.rem_euclid(TAU)).collect();
    a.sort_by(f64::total_cmp);
    // Group equal angles (within 1e-9; an angle just below 2 pi joins the one at 0).
    let mut groups: Vec<(f64, usize)> = Vec::new();
    for x in a {
        match groups.last_mut() {
            Some((g, k)) if x - *g < 1e-9 => *k += 1,
            _ => groups.push((x, 1)),
        }
    }
    if groups.len() > 1 && TAU - groups[groups.len() - 1].0 < 1e-9 {
        let (_, k) = groups.pop().unwrap();
        groups[0].1 += k;
    }
    let counts: Vec<usize> = groups.iter().map(|g| g.1).collect();
    assert_eq!(
        counts,
        vec![each; n],
        "{what}: {n} distinct angles with {each} vertices each"
    );
    for w in 0..n {
        let step = (groups[(w + 1) % n].0 - groups[w].0).rem_euclid(TAU);
        assert!(
            (step - TAU / n as f64).abs() < 1e-9,
            "{what}: neighbouring angles should be 2 pi / {n} apart, got {step}"
        );
    }
}

#[test]
fn built_in_shapes_lie_on_their_surfaces_with_exact_normals() {
    for s in SUBDIVISIONS {
        // Sphere: |p| = 1, normal = p.
        let p = shape("sphere", s, "analytic");
        let m = &p.objects[0].mesh;
        for (v, n) in m.positions.iter().zip(&m.normals) {
            assert!(
                (v.length() - 1.0).abs() < EPS,
                "sphere s = {s}: {v:?} should be on the unit sphere, |p| = {}",
                v.length()
            );
            assert!(
                (*n - *v).length() < EPS,
                "sphere s = {s}: the analytic normal at {v:?} is the position, got {n:?}"
            );
        }
        // r = ceil(s/2) bands of equal latitude: the heights of the vertices are cos(pi i/r)
        // for i = 0 ..= r, each latitude circle holding s vertices (the poles one each).
        let r = s.div_ceil(2);
        for i in 0..=r {
            let y = (std::f64::consts::PI * i as f64 / r as f64).cos();
            let on = m
                .positions
                .iter()
                .filter(|v| (v.y - y).abs() < 1e-9)
                .count();
            let want = if i == 0 || i == r { 1 } else { s };
            assert_eq!(
                on, want,
                "sphere s = {s}: {want} vertices at height cos(pi {i}/{r}) = {y}"
            );
        }

        // Torus: (sqrt(x^2 + z^2) - 1)^2 + y^2 = 0.25^2; the normal is the unit vector from
        // the tube's centre circle.
        let p = shape("torus", s, "analytic");
        let m = &p.objects[0].mesh;
        for (v, n) in m.positions.iter().zip(&m.normals) {
            let ring = (v.x * v.x + v.z * v.z).sqrt() - 1.0;
            assert!(
                (ring * ring + v.y * v.y - 0.0625).abs() < EPS,
                "torus s = {s}: {v:?} should satisfy (sqrt(x^2+z^2) - 1)^2 + y^2 = 0.25^2"
            );
            let want = outward("torus", *v);
            assert!(
                (want.length() - 1.0).abs() < EPS && (*n - want).length() < EPS,
                "torus s = {s}: the normal at {v:?} points from the tube centre, {want:?}, \
                 got {n:?}"
            );
        }
        // s segments around the major circle and ceil(s/2) around the tube, evenly spaced:
        // the angles about the y axis take s values 2 pi / s apart, each at ceil(s/2)
        // vertices, and the angles about the tube ceil(s/2) values 2 pi / ceil(s/2) apart,
        // each at s vertices.
        let t = s.div_ceil(2);
        let major = m.positions.iter().map(|v| v.x.atan2(v.z));
        evenly_spaced(major, s, t, &format!("torus s = {s}, around y"));
        let tube = m.positions.iter().map(|v| {
            let ring = (v.x * v.x + v.z * v.z).sqrt() - 1.0;
            v.y.atan2(ring)
        });
        evenly_spaced(tube, t, s, &format!("torus s = {s}, around the tube"));

        // Plane: y = 0 on the grid x, z in {-1 + 2k/s}, normal +y.
        let p = shape("plane", s, "analytic");
        let m = &p.objects[0].mesh;
        let on_grid = |c: f64| {
            let k = (c + 1.0) * s as f64 / 2.0;
            (k - k.round()).abs() < 1e-9 && (-1e-9..=s as f64 + 1e-9).contains(&k)
        };
        for (v, n) in m.positions.iter().zip(&m.normals) {
            assert!(
                v.y == 0.0 && on_grid(v.x) && on_grid(v.z),
                "plane s = {s}: {v:?} should be a point -1 + 2k/{s} of the grid in y = 0"
            );
            assert_eq!(*n, DVec3::Y, "plane s = {s}: the normal is +y");
        }

        // Cube: on the surface max(|x|, |y|, |z|) = 1, on the lattice -1 + 2k/s, with a unit
        // axis normal n of a face the point is on (p . n = 1).
        let p = shape("cube", s, "analytic");
        let m = &p.objects[0].mesh;
        for (v, n) in m.positions.iter().zip(&m.normals) {
            assert!(
                (v.abs().max_element() - 1.0).abs() < EPS
                    && on_grid(v.x)
                    && on_grid(v.y)
                    && on_grid(v.z),
                "cube s = {s}: {v:?} should be a lattice point on the surface"
            );
            let axis = n.abs();
            assert!(
                axis.max_element() == 1.0 && axis.element_sum() == 1.0,
                "cube s = {s}: the normal at {v:?} should be a unit axis, got {n:?}"
            );
            assert!(
                (v.dot(*n) - 1.0).abs() < EPS,
                "cube s = {s}: {v:?} should lie on the face its normal {n:?} names"
            );
        }
        // Each face keeps its own (s + 1)^2 vertices: (s + 1)^2 with each of the 6 normals.
        for axis in [
            DVec3::X,
            -DVec3::X,
            DVec3::Y,
            -DVec3::Y,
            DVec3::Z,
            -DVec3::Z,
        ] {
            let on = m.normals.iter().filter(|n| **n == axis).count();
            assert_eq!(
                on,
                (s + 1) * (s + 1),
                "cube s = {s}: vertices of face {axis}"
            );
        }
    }
}

#[test]
fn built_in_shapes_face_outwards() {
    // Counter-clockwise seen from outside is the front (contract section 2; docs/scenes.md):
    // every triangle's (b - a) x (c - a) and every polygon's Newell normal point the way the
    // surface faces at its centroid.
    for name in ["sphere", "plane", "cube", "torus"] {
        for s in SUBDIVISIONS {
            if name == "torus" && s.div_ceil(2) < 3 {
                // A tube of ceil(s/2) = 2 segments is flat: its quads lie in y = 0 in
                // opposite pairs, so they face +-y, neither of which is "outward".
                continue;
            }
            let p = shape(name, s, "analytic");
            let m = &p.objects[0].mesh;
            for (k, t) in m.triangles.iter().enumerate() {
                let [a, b, c] = t.map(|i| m.positions[i as usize]);
                let centroid = (a + b + c) / 3.0;
                let face = (b - a).cross(c - a);
                let out = outward(name, centroid);
                assert!(
                    face.dot(out) > 0.0,
                    "{name} s = {s}: triangle {k} {t:?} should wind counter-clockwise seen \
                     from outside (its normal {face:?} against outward {out:?})"
                );
            }
            for (k, q) in m.polygons.iter().enumerate() {
                let out = outward(name, m.centroid(q));
                assert!(
                    (q.normal.length() - 1.0).abs() < EPS && q.normal.dot(out) > 0.0,
                    "{name} s = {s}: polygon {k}'s geometric normal {:?} should be unit and \
                     face outward {out:?}",
                    q.normal
                );
                if name == "plane" || name == "cube" {
                    assert!(
                        (q.normal - out).length() < EPS,
                        "{name} s = {s}: a flat face's polygon normal is its face normal {out:?}"
                    );
                }
            }
        }
    }
}

/// An expected light sample: kind, camera-relative position (or, directional, the unit vector
/// towards the light), intensity, attenuation, panel normal.
type Expected = (SampleKind, [f64; 3], [f64; 3], [f64; 3], Option<[f64; 3]>);

/// Finds, for each expected sample, a distinct prepared sample equal to it (the order of
/// samples within a light is not part of the documentation).
fn assert_samples(got: &[sheen::scene::LightSample], expected: &[Expected], why: &str) {
    assert_eq!(got.len(), expected.len(), "{why}: sample count");
    let mut used = vec![false; got.len()];
    for (kind, pos, intensity, att, panel) in expected {
        let found = got.iter().enumerate().position(|(i, g)| {
            !used[i]
                && g.kind == *kind
                && (g.position - DVec3::from(*pos)).length() < EPS
                && (g.intensity - DVec3::from(*intensity)).length() < EPS
                && (*kind == SampleKind::Directional
                    || (g.attenuation - DVec3::from(*att)).length() < EPS)
                && match (g.panel_normal, panel) {
                    (None, None) => true,
                    (Some(n), Some(e)) => (n - DVec3::from(*e)).length() < EPS,
                    _ => false,
                }
        });
        match found {
            Some(i) => used[i] = true,
            None => panic!(
                "{why}: no sample {kind:?} at {pos:?} with intensity {intensity:?}, \
                 attenuation {att:?}, panel normal {panel:?}; got {got:#?}"
            ),
        }
    }
}

#[test]
fn light_samples_are_at_the_documented_quadrature_points() {
    // docs/scenes.md: "a tube of n samples uses the midpoints from + (i + 1/2)/n (to - from);
    // a rect of n samples uses the midpoint rule on a cols x rows grid over
    // center +- edge_u/2 +- edge_v/2, cols the divisor of n closest to sqrt(n |edge_u| /
    // |edge_v|)". The contract: each of a tube's points has I_p / samples, a rect's
    // (I_p / samples) max(cos t, 0) about normalize(edge_u x edge_v). Samples are relative to
    // the eye, here (1, -2, 5): a point (x, y, z) becomes (x - 1, y + 2, z - 5).
    let p = prepared(
        "[camera]\nposition = [1.0, -2.0, 5.0]\n\
         [[light]]\ntype = \"tube\"\nfrom = [-1.0, 4.0, 0.0]\nto = [1.0, 4.0, 0.0]\n\
         intensity = [1.0, 2.0, 4.0]\nattenuation = [1.0, 0.5, 0.25]\nsamples = 4\n\
         [[light]]\ntype = \"rect\"\ncenter = [0.0, 4.0, 0.0]\nedge_u = [2.0, 0.0, 0.0]\n\
         edge_v = [0.0, 0.0, 1.0]\nintensity = [1.0, 2.0, 4.0]\nattenuation = [0.0, 0.0, 1.0]\n\
         samples = 8\n\
         [[light]]\ntype = \"point\"\nposition = [2.0, 3.0, 4.0]\nintensity = [0.5, 0.25, 1.0]\n\
         attenuation = [1.0, 0.0, 0.02]\n\
         [[light]]\ntype = \"directional\"\ndirection = [-1.0, -2.0, -2.0]\n\
         intensity = [0.5, 0.5, 0.5]\n",
    );
    let tube_att = [1.0, 0.5, 0.25];
    let rect_att = [0.0, 0.0, 1.0];
    // Tube: from + (i + 1/2)/4 (2, 0, 0) = (-1 + (i + 1/2)/2, 4, 0): x = -0.75, -0.25, 0.25,
    // 0.75; relative to the eye (x - 1, 6, -5); each (1, 2, 4)/4 = (0.25, 0.5, 1).
    let tube = [-1.75, -1.25, -0.75, -0.25].map(|x| {
        (
            SampleKind::Point,
            [x, 6.0, -5.0],
            [0.25, 0.5, 1.0],
            tube_att,
            None,
        )
    });
    // Rect: |edge_u| = 2, |edge_v| = 1, n = 8: sqrt(8 * 2 / 1) = 4 is a divisor, so 4 columns
    // along edge_u and 2 rows along edge_v (the documented "8 on a 2:1 panel -> 4 x 2").
    // Column midpoints x = -1 + 2 (c + 1/2)/4 = -0.75, -0.25, 0.25, 0.75; row midpoints
    // z = -0.5 + (r + 1/2)/2 = -0.25, 0.25; y = 4. Relative: (x - 1, 6, z - 5). Each
    // (1, 2, 4)/8. Normal: (2, 0, 0) x (0, 0, 1) = (0*1 - 0*0, 0*0 - 2*1, 0) = (0, -2, 0),
    // normalised (0, -1, 0): the panel faces down.
    let mut rect = Vec::new();
    for x in [-1.75, -1.25, -0.75, -0.25] {
        for z in [-5.25, -4.75] {
            rect.push((
                SampleKind::Point,
                [x, 6.0, z],
                [0.125, 0.25, 0.5],
                rect_att,
                Some([0.0, -1.0, 0.0]),
            ));
        }
    }
    // Point: (2, 3, 4) - (1, -2, 5) = (1, 5, -1), its own intensity and attenuation.
    let point = (
        SampleKind::Point,
        [1.0, 5.0, -1.0],
        [0.5, 0.25, 1.0],
        [1.0, 0.0, 0.02],
        None,
    );
    // Directional: L is minus the direction of travel, normalised: (1, 2, 2)/3 (|(1, 2, 2)| =
    // 3); a direction, so not moved by the eye.
    let sun = (
        SampleKind::Directional,
        [1.0 / 3.0, 2.0 / 3.0, 2.0 / 3.0],
        [0.5, 0.5, 0.5],
        [1.0, 0.0, 0.0], // not compared: f_att = 1 for a directional light whatever it holds
        None,
    );
    let mut all = vec![point, sun];
    all.extend(rect);
    all.extend(tube);
    assert_samples(&p.lights, &all, "point, sun, rect of 8, tube of 4");

    // The samples of a distributed light add up to its I_p.
    let total = p
        .lights
        .iter()
        .filter(|l| l.panel_normal.is_some())
        .map(|l| l.intensity)
        .sum::<DVec3>();
    assert!(
        (total - DVec3::new(1.0, 2.0, 4.0)).length() < EPS,
        "the rect's 8 samples of I_p / 8 add up to I_p (1, 2, 4), got {total:?}"
    );

    // Moving the camera moves the samples with it: from the eye (0, 0, 0) they are the world
    // points themselves; the sun's direction does not change.
    let mut moved = p.clone();
    moved.set_camera(&Camera {
        position: [0.0, 0.0, 0.0],
        look_at: [0.0, 0.0, -1.0],
        ..Camera::default()
    });
    let shift = |s: &mut Expected| {
        if s.0 == SampleKind::Point {
            s.1 = [s.1[0] + 1.0, s.1[1] - 2.0, s.1[2] + 5.0];
        }
    };
    all.iter_mut().for_each(shift);
    assert_samples(&moved.lights, &all, "the same lights seen from the origin");
}

#[test]
fn rect_grids_follow_the_divisor_rule() {
    // A square 1 x 1 panel of 4 samples: sqrt(4 * 1/1) = 2, so 2 x 2 cells of 1/2: midpoints
    // at +-1/4 on each edge around center (0, 4, 0). The eye is the default (0, 0, 5).
    let p = prepared(
        "[[light]]\ntype = \"rect\"\ncenter = [0.0, 4.0, 0.0]\nedge_u = [1.0, 0.0, 0.0]\n\
         edge_v = [0.0, 0.0, 1.0]\nintensity = [2.0, 2.0, 2.0]\nsamples = 4\n",
    );
    let mut want = Vec::new();
    for x in [-0.25, 0.25] {
        for z in [-0.25, 0.25] {
            want.push((
                SampleKind::Point,
                [x, 4.0, z - 5.0],
                [0.5, 0.5, 0.5],
                [1.0, 0.0, 0.0],
                Some([0.0, -1.0, 0.0]),
            ));
        }
    }
    assert_samples(&p.lights, &want, "square rect of 4: a 2 x 2 grid");

    // A prime count on a square panel: sqrt(5) = 2.24 is nearer the divisor 1 than 5, so
    // cols = 1 and rows = 5: one column at the centre of edge_u, five rows along edge_v at
    // z = -0.5 + (r + 1/2)/5 = -0.4, -0.2, 0, 0.2, 0.4. The panel faces edge_u x edge_v =
    // (0, 0, 1) x (1, 0, 0) = (0*0 - 1*0, 1*1 - 0*0, 0) = +y here.
    let p = prepared(
        "[[light]]\ntype = \"rect\"\ncenter = [0.0, 4.0, 0.0]\nedge_u = [0.0, 0.0, 1.0]\n\
         edge_v = [1.0, 0.0, 0.0]\nintensity = [5.0, 5.0, 5.0]\nsamples = 5\n",
    );
    let want = [-0.4, -0.2, 0.0, 0.2, 0.4].map(|x| {
        (
            SampleKind::Point,
            [x, 4.0, -5.0],
            [1.0, 1.0, 1.0],
            [1.0, 0.0, 0.0],
            Some([0.0, 1.0, 0.0]),
        )
    });
    assert_samples(
        &p.lights,
        &want,
        "square rect of 5 (prime): one column along edge_u, 5 rows along edge_v",
    );

    // A 5:1 panel of 5: sqrt(5 * 5/1) = 5, so 5 columns along edge_u and 1 row.
    let p = prepared(
        "[[light]]\ntype = \"rect\"\ncenter = [0.0, 4.0, 0.0]\nedge_u = [5.0, 0.0, 0.0]\n\
         edge_v = [0.0, 0.0, 1.0]\nintensity = [5.0, 5.0, 5.0]\nsamples = 5\n",
    );
    let want = [-2.0, -1.0, 0.0, 1.0, 2.0].map(|x| {
        (
            SampleKind::Point,
            [x, 4.0, -5.0],
            [1.0, 1.0, 1.0],
            [1.0, 0.0, 0.0],
            Some([0.0, -1.0, 0.0]),
        )
    });
    assert_samples(&p.lights, &want, "5:1 rect of 5: 5 columns along edge_u");
}
