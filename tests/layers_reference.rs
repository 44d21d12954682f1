//! The output layers of the two f64 backends against independent expectations: the analytic
//! backend against closed-form ray intersections computed here from the camera's own
//! parameters, the CPU reference against the analytic backend where its triangles are the
//! exact surface (and converging to it where they are not), and colour untouched by asking
//! for layers. No GPU is needed.
//!
//! Layers are stored in f32, so an f64 value that is right to a relative `1e-9` may differ
//! from the exact one by half an f32 ulp more: [`close`] allows exactly that.

use glam::{DMat3, DVec3};
use sheen::layers::{Layer, LayerImage, LayerSpec, Layers, NormalSpace};
use sheen::scene::{Interpolation, Object, Projection, Shading};
use sheen::shading::Prepared;
use sheen::{analytic, cpu, Scene};

const W: u32 = 48;
const H: u32 = 36;
/// The relative error allowed in f64, before the one rounding to f32 storage.
const REL: f64 = 1e-9;

// ---------------------------------------------------------------------------------------
// The camera and the shapes, by hand.

/// The camera's rays, computed from its parameters (not by sheen): OpenGL's look-at basis,
/// row 0 at the top, pixel centres at half-integers.
struct Rays {
    eye: DVec3,
    forward: DVec3,
    right: DVec3,
    up: DVec3,
    /// Half the view's width and height: at unit depth (perspective) or in scene units
    /// (orthographic).
    half: (f64, f64),
    perspective: bool,
    near: f64,
    far: f64,
}

/// A ray `origin + s dir` whose `s` is the depth along the camera's forward axis.
struct Ray {
    origin: DVec3,
    dir: DVec3,
}

impl Rays {
    fn new(scene: &Scene) -> Rays {
        let c = &scene.camera;
        let eye = DVec3::from(c.position);
        let forward = (DVec3::from(c.look_at) - eye).normalize();
        let right = forward.cross(DVec3::from(c.up)).normalize();
        let up = right.cross(forward);
        let aspect = f64::from(scene.output.width) / f64::from(scene.output.height);
        let perspective = c.projection == Projection::Perspective;
        let half_h = if perspective {
            (c.fov_y_degrees.to_radians() / 2.0).tan()
        } else {
            c.view_height / 2.0
        };
        Rays {
            eye,
            forward,
            right,
            up,
            half: (half_h * aspect, half_h),
            perspective,
            near: c.near,
            far: c.far,
        }
    }

    /// The ray through the centre of pixel `(x, y)`.
    fn at(&self, x: u32, y: u32) -> Ray {
        let a = (2.0 * (f64::from(x) + 0.5) / f64::from(W) - 1.0) * self.half.0;
        let b = (1.0 - 2.0 * (f64::from(y) + 0.5) / f64::from(H)) * self.half.1;
        let side = a * self.right + b * self.up;
        if self.perspective {
            Ray {
                origin: self.eye,
                dir: self.forward + side,
            }
        } else {
            Ray {
                origin: self.eye + side,
                dir: self.forward,
            }
        }
    }

    /// A world-space direction in camera space (x right, y up, z towards the viewer).
    fn to_camera(&self, n: DVec3) -> DVec3 {
        DVec3::new(n.dot(self.right), n.dot(self.up), -n.dot(self.forward))
    }
}

/// What a ray meets: the depth `s`, the world point and the world unit normal.
#[derive(Clone, Copy, Debug)]
struct Hit {
    s: f64,
    point: DVec3,
    normal: DVec3,
}

/// A closed-form answer, or `None` where the ray passes so close to an edge or a silhouette
/// that rounding may decide it.
type Cast = Option<Option<Hit>>;

/// `R = Rz Ry Rx` of the scene's `rotate_degrees` (X first).
fn rotation(degrees: [f64; 3]) -> DMat3 {
    let [x, y, z] = degrees.map(f64::to_radians);
    DMat3::from_rotation_z(z) * DMat3::from_rotation_y(y) * DMat3::from_rotation_x(x)
}

/// The unit sphere about `centre`, its nearest hit with depth in `[near, far]`.
fn sphere(ray: &Ray, rays: &Rays, centre: DVec3) -> Cast {
    let oc = ray.origin - centre;
    let (a, b, c) = (ray.dir.dot(ray.dir), oc.dot(ray.dir), oc.dot(oc) - 1.0);
    let disc = b * b - a * c;
    if disc.abs() < 1e-9 * a {
        return None;
    }
    if disc < 0.0 {
        return Some(None);
    }
    let roots = [(-b - disc.sqrt()) / a, (-b + disc.sqrt()) / a];
    let s = roots
        .into_iter()
        .find(|s| (rays.near..=rays.far).contains(s));
    Some(s.map(|s| {
        let point = ray.origin + s * ray.dir;
        Hit {
            s,
            point,
            normal: point - centre,
        }
    }))
}

/// The built-in `plane` (y = 0, |x|, |z| <= 1, facing +y) under `scale`, `rotate_degrees`
/// and `translate`.
fn plane(ray: &Ray, rays: &Rays, o: &Object) -> Cast {
    let r = rotation(o.rotate_degrees);
    let t = DVec3::from(o.translate);
    let n = r * DVec3::Y;
    let s = (t - ray.origin).dot(n) / ray.dir.dot(n);
    let point = ray.origin + s * ray.dir;
    let local = (r.transpose() * (point - t)) / DVec3::from(o.scale);
    let reach = local.x.abs().max(local.z.abs());
    if (reach - 1.0).abs() < 1e-7 {
        return None;
    }
    let inside = reach < 1.0 && (rays.near..=rays.far).contains(&s);
    Some(inside.then_some(Hit {
        s,
        point,
        normal: n,
    }))
}

/// The hit of `object` (a unit sphere, unscaled and unrotated, or a plane).
fn cast(ray: &Ray, rays: &Rays, object: &Object) -> Cast {
    match object.mesh.as_str() {
        "sphere" => sphere(ray, rays, DVec3::from(object.translate)),
        "plane" => plane(ray, rays, object),
        m => panic!("no closed form here for {m}"),
    }
}

/// The nearest hit over the scene's objects, with its 1-based object id.
fn nearest(ray: &Ray, rays: &Rays, scene: &Scene) -> Option<Option<(Hit, u32)>> {
    let mut best: Option<(Hit, u32)> = None;
    for (i, o) in scene.objects.iter().enumerate() {
        if let Some(h) = cast(ray, rays, o)? {
            if best.is_none_or(|(b, _)| h.s < b.s) {
                best = Some((h, i as u32 + 1));
            }
        }
    }
    Some(best)
}

// ---------------------------------------------------------------------------------------
// Scenes and comparisons.

/// An empty scene of `W x H` with a light, seen from off-axis.
fn base(projection: Projection, (near, far): (f64, f64)) -> Scene {
    let mut scene = sheen_scene(&format!(
        r#"
[output]
width = {W}
height = {H}
[camera]
position = [1.0, 1.5, 5.0]
look_at = [0.1, -0.2, 0.0]
projection = "{}"
view_height = 3.2
near = {near:e}
far = {far:e}
[[light]]
type = "point"
position = [2.0, 3.0, 4.0]
intensity = [1.0, 1.0, 1.0]
"#,
        match projection {
            Projection::Perspective => "perspective",
            Projection::Orthographic => "orthographic",
        }
    ));
    scene.objects.clear();
    scene
}

fn sheen_scene(text: &str) -> Scene {
    Scene::from_toml(text, None).unwrap_or_else(|e| panic!("test scene does not parse: {e}"))
}

fn unit_sphere() -> Object {
    let mut o = Object::new("sphere");
    o.translate = [0.2, -0.1, 0.0];
    o
}

fn tilted_plane() -> Object {
    let mut o = Object::new("plane");
    o.translate = [0.0, -0.2, -0.3];
    o.rotate_degrees = [70.0, 25.0, 10.0];
    o.scale = [1.6, 1.0, 1.2];
    o
}

fn spec(layers: &[Layer], normal_space: NormalSpace) -> LayerSpec {
    LayerSpec {
        layers: layers.to_vec(),
        normal_space,
        ..LayerSpec::default()
    }
}

const GEOMETRY: [Layer; 5] = [
    Layer::Depth,
    Layer::Distance,
    Layer::Position,
    Layer::Normal,
    Layer::ObjectId,
];

/// The next f32 above `|v|` less `|v|`: at least the spacing of the f32s around `v`.
fn ulp(v: f64) -> f64 {
    let a = (v as f32).abs();
    f64::from(f32::from_bits(a.to_bits() + 1) - a)
}

/// Whether a stored f32 is `want` to a relative `rel` of `scale`, after one rounding to
/// f32 (half an ulp).
fn close(got: f64, want: f64, scale: f64, rel: f64) -> bool {
    (got - want).abs() <= 0.5 * ulp(want) + rel * scale.abs()
}

fn layer(layers: &Layers, l: Layer) -> &LayerImage {
    layers
        .get(l)
        .unwrap_or_else(|| panic!("{} was asked for", l.name()))
}

fn analytic(scene: &Scene, spec: &LayerSpec) -> Layers {
    analytic::render_layers(scene, 1, spec)
        .unwrap_or_else(|e| panic!("analytic render failed: {e}"))
        .1
}

fn reference(scene: &Scene, spec: &LayerSpec) -> Layers {
    let p = Prepared::new(scene, None).unwrap_or_else(|e| panic!("prepare failed: {e}"));
    cpu::render_layers(&p, spec).1
}

/// Every case of (a) and (b): both projections, two depth ranges, each shape alone.
fn cases() -> Vec<(String, Scene)> {
    let mut out = Vec::new();
    for projection in [Projection::Perspective, Projection::Orthographic] {
        for range in [(1e-3, 1e6), (0.1, 100.0)] {
            for (name, object) in [("sphere", unit_sphere()), ("plane", tilted_plane())] {
                let mut scene = base(projection, range);
                scene.objects.push(object);
                out.push((format!("{name} {projection:?} {range:?}"), scene));
            }
        }
    }
    out
}

// ---------------------------------------------------------------------------------------
// (a), (b), (c): the analytic backend against the closed forms.

/// Checks depth, distance and position of `layers` at every pixel against the closed form;
/// returns (hit pixels, worst relative error of depth).
fn check_depths(name: &str, scene: &Scene, layers: &Layers, background: f32) -> (usize, f64) {
    let rays = Rays::new(scene);
    let (depth, dist, pos) = (
        layer(layers, Layer::Depth),
        layer(layers, Layer::Distance),
        layer(layers, Layer::Position),
    );
    let (mut hits, mut worst) = (0, 0.0f64);
    for y in 0..H {
        for x in 0..W {
            let ray = rays.at(x, y);
            let Some(expected) = nearest(&ray, &rays, scene) else {
                continue;
            };
            let (d, r) = (depth.at(x, y)[0], dist.at(x, y)[0]);
            let Some((hit, _)) = expected else {
                let bg = f64::from(background);
                assert!(
                    d == bg && r == bg,
                    "{name} ({x}, {y}): background is {d}, {r}, not {bg}"
                );
                continue;
            };
            hits += 1;
            let want_r = (hit.point - rays.eye).length();
            assert!(
                close(d, hit.s, hit.s, REL),
                "{name} ({x}, {y}): depth {d} != {}",
                hit.s
            );
            assert!(
                close(r, want_r, want_r, REL),
                "{name} ({x}, {y}): distance {r} != {want_r}"
            );
            worst = worst.max((d - hit.s).abs() / hit.s);
            let p = pos.at(x, y);
            for k in 0..3 {
                assert!(
                    close(p[k], hit.point[k], want_r, REL),
                    "{name} ({x}, {y}): position {p:?} != {}",
                    hit.point
                );
            }
        }
    }
    (hits, worst)
}

#[test]
fn analytic_depth_and_distance_are_the_closed_form_at_every_pixel_centre() {
    for (name, scene) in cases() {
        let s = spec(&GEOMETRY, NormalSpace::World);
        let layers = analytic(&scene, &s);
        let (hits, worst) = check_depths(&name, &scene, &layers, f32::INFINITY);
        let n = (W * H) as usize;
        assert!(
            hits > n / 10 && hits < n * 9 / 10,
            "{name}: {hits} of {n} pixels hit"
        );
        eprintln!("{name}: {hits} px, worst relative depth error {worst:.2e} (f32 storage)");
    }
}

#[test]
fn background_depth_is_honoured_by_both_backends() {
    for background in [None, Some(1e4), Some(0.0)] {
        let mut scene = base(Projection::Perspective, (0.1, 100.0));
        scene.objects.push(unit_sphere());
        scene.output.background_depth = background;
        let spec = LayerSpec::of(&scene, Some(&GEOMETRY));
        let want = background.map_or(f32::INFINITY, |b| b as f32);
        assert_eq!(spec.background_depth, want);
        let a = analytic(&scene, &spec);
        check_depths("background", &scene, &a, want);
        let c = reference(&scene, &spec);
        let ids = layer(&c, Layer::ObjectId);
        for (l, img) in [Layer::Depth, Layer::Distance].map(|l| (l, layer(&c, l))) {
            for y in 0..H {
                for x in 0..W {
                    let v = img.at(x, y)[0];
                    let empty = ids.at(x, y)[0] == 0.0;
                    assert_eq!(
                        v == f64::from(want),
                        empty,
                        "cpu {} ({x}, {y}) = {v}",
                        l.name()
                    );
                }
            }
        }
    }
}

#[test]
fn analytic_normals_are_exact_in_world_and_camera_space() {
    for (name, scene) in cases() {
        let rays = Rays::new(&scene);
        for space in [NormalSpace::World, NormalSpace::Camera] {
            let layers = analytic(&scene, &spec(&[Layer::Normal], space));
            let normals = layer(&layers, Layer::Normal);
            for y in 0..H {
                for x in 0..W {
                    let Some(expected) = nearest(&rays.at(x, y), &rays, &scene) else {
                        continue;
                    };
                    let got = normals.at(x, y);
                    let want = match (expected, space) {
                        (None, _) => DVec3::ZERO,
                        (Some((h, _)), NormalSpace::World) => h.normal,
                        (Some((h, _)), NormalSpace::Camera) => rays.to_camera(h.normal),
                    };
                    for k in 0..3 {
                        assert!(
                            close(got[k], want[k], 1.0, REL),
                            "{name} {space:?} ({x}, {y}): {got:?} != {want}"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn a_surface_facing_the_camera_has_camera_normal_plus_z() {
    // The plane turned to face +z, seen head-on from +z: (0, 0, 1) in camera space, and in
    // world space too; a sphere's centre pixel likewise.
    for mesh in ["plane", "sphere"] {
        // Odd sizes: the centre pixel's ray is the camera's axis.
        let mut scene = sheen_scene("[output]\nwidth = 47\nheight = 35\n");
        scene.objects.clear();
        let mut o = Object::new(mesh);
        if mesh == "plane" {
            o.rotate_degrees = [90.0, 0.0, 0.0];
        }
        scene.objects.push(o);
        let layers = analytic(&scene, &spec(&[Layer::Normal], NormalSpace::Camera));
        let n = layer(&layers, Layer::Normal).at(23, 17);
        assert!(
            (DVec3::from_slice(&n) - DVec3::Z).length() < 1e-7,
            "{mesh}: {n:?}"
        );
    }
}

#[test]
fn analytic_ids_name_the_object_whose_surface_is_hit() {
    for projection in [Projection::Perspective, Projection::Orthographic] {
        let mut scene = base(projection, (0.1, 100.0));
        let mut a = Object::new("sphere");
        a.translate = [-0.7, 0.1, 0.6];
        let mut b = Object::new("sphere");
        b.translate = [0.9, -0.3, -0.4];
        scene.objects = vec![tilted_plane(), a, b];
        let rays = Rays::new(&scene);
        let layers = analytic(
            &scene,
            &spec(&[Layer::ObjectId, Layer::MaterialId], NormalSpace::World),
        );
        let (ids, materials) = (
            layer(&layers, Layer::ObjectId),
            layer(&layers, Layer::MaterialId),
        );
        let mut seen = [0usize; 4];
        for y in 0..H {
            for x in 0..W {
                let Some(expected) = nearest(&rays.at(x, y), &rays, &scene) else {
                    continue;
                };
                let want = expected.map_or(0, |(_, id)| id);
                let got = ids.at(x, y)[0];
                assert_eq!(got, f64::from(want), "{projection:?} ({x}, {y})");
                assert_eq!(
                    materials.at(x, y)[0],
                    got,
                    "one material per built-in object"
                );
                seen[want as usize] += 1;
            }
        }
        assert!(seen.iter().all(|&n| n > 20), "{projection:?}: {seen:?}");
    }
}

// ---------------------------------------------------------------------------------------
// (d): the CPU reference against the analytic backend where the triangles are exact.

/// Whether every pixel of the 3x3 neighbourhood of `(x, y)` holds the centre's values in
/// each of `images`.
fn uniform(images: &[&LayerImage], x: u32, y: u32) -> bool {
    if x == 0 || y == 0 || x + 1 >= W || y + 1 >= H {
        return false;
    }
    images.iter().all(|img| {
        let c = img.at(x, y);
        (y - 1..=y + 1).all(|j| (x - 1..=x + 1).all(|i| img.at(i, j) == c))
    })
}

/// A tilted plane behind a turned cube, every object under `shading`.
fn plane_and_cube(projection: Projection, msaa: u32, shading: Shading) -> Scene {
    let mut scene = base(projection, (0.1, 100.0));
    scene.output.msaa = msaa;
    let mut cube = Object::new("cube");
    cube.translate = [0.3, 0.1, 0.6];
    cube.rotate_degrees = [25.0, 35.0, 5.0];
    cube.scale = [0.55; 3];
    let mut plane = tilted_plane();
    plane.scale = [2.4, 1.0, 1.8];
    plane.subdivisions = 5;
    scene.objects = vec![plane, cube];
    for o in &mut scene.objects {
        o.shading = shading;
    }
    scene
}

/// The plane's object id in [`plane_and_cube`].
const PLANE: f64 = 1.0;

#[test]
fn cpu_depth_distance_position_normals_and_ids_match_the_analytic_plane_and_cube() {
    // Every technique draws the plane's exact normal (its vertex normals are all the face's);
    // only flat shading gives the cube's faces theirs (smooth shading averages at edges).
    let cases = [Projection::Perspective, Projection::Orthographic]
        .into_iter()
        .flat_map(|p| [1, 4].map(|m| (p, m)))
        .flat_map(|(p, m)| [Shading::Flat, Shading::Gouraud, Shading::Phong].map(|s| (p, m, s)));
    for (projection, msaa, shading) in cases {
        let name = format!("{projection:?} msaa {msaa} {shading:?}");
        let compared = compare_to_analytic(&name, &plane_and_cube(projection, msaa, shading));
        eprintln!("{name}: {compared} interior pixels compared");
        assert!(compared > 300, "{name}: only {compared} interior pixels");
    }
}

/// Checks the CPU reference's layers of `scene` (a [`plane_and_cube`]) against the analytic
/// backend's; returns how many pixels were compared value by value.
fn compare_to_analytic(name: &str, scene: &Scene) -> usize {
    let flat = scene.objects.iter().all(|o| o.shading == Shading::Flat);
    let s = spec(&GEOMETRY, NormalSpace::World);
    let (a, c) = (analytic(scene, &s), reference(scene, &s));
    let get = |l: Layer| (layer(&c, l), layer(&a, l));
    let (ids_c, ids_a) = get(Layer::ObjectId);
    let (nrm_c, nrm_a) = get(Layer::Normal);
    let mut compared = 0;
    for y in 0..H {
        for x in 0..W {
            let (ic, ia) = (ids_c.at(x, y)[0], ids_a.at(x, y)[0]);
            if ic != ia {
                // Only next to a silhouette of the exact image.
                assert!(
                    !uniform(&[ids_a], x, y),
                    "{name} ({x}, {y}): id {ic} != {ia} away from a silhouette"
                );
            }
            if flat || ic == PLANE {
                check_face_normal(name, scene, ic, &nrm_c.at(x, y), (x, y));
            }
            // One surface and one face over the neighbourhood in both images (the
            // exact normals label the faces, and the flat ones too).
            let faces = if flat {
                vec![ids_c, ids_a, nrm_c, nrm_a]
            } else {
                vec![ids_c, ids_a, nrm_a]
            };
            let exact = flat || ia == PLANE;
            if ia == 0.0 || ic != ia || !exact || !uniform(&faces, x, y) {
                continue;
            }
            compared += 1;
            let dist = get(Layer::Distance).1.at(x, y)[0];
            for l in [
                Layer::Depth,
                Layer::Distance,
                Layer::Position,
                Layer::Normal,
            ] {
                let (vc, va) = (get(l).0.at(x, y), get(l).1.at(x, y));
                let scale = if l == Layer::Normal { 1.0 } else { dist };
                for k in 0..vc.len() {
                    // Each is one f32 rounding from an f64 within REL of the
                    // exact value: one ulp apart at most, besides.
                    assert!(
                        (vc[k] - va[k]).abs() <= ulp(va[k]) + 2.0 * REL * scale,
                        "{name} ({x}, {y}) {}: cpu {vc:?} != analytic {va:?}",
                        l.name()
                    );
                }
            }
        }
    }
    compared
}

/// A pixel of object `id` has its face's exact normal: the plane's `R y`, or one of the
/// cube's six `R (±axis)`.
fn check_face_normal(name: &str, scene: &Scene, id: f64, got: &[f64], (x, y): (u32, u32)) {
    if id == 0.0 {
        assert_eq!(got, [0.0; 3], "{name} ({x}, {y}): background normal");
        return;
    }
    let o = &scene.objects[id as usize - 1];
    let r = rotation(o.rotate_degrees);
    let faces: Vec<DVec3> = if o.mesh == "plane" {
        vec![r * DVec3::Y]
    } else {
        let axes = [DVec3::X, DVec3::Y, DVec3::Z];
        axes.iter().flat_map(|&a| [r * a, -(r * a)]).collect()
    };
    let is_face = |f: &DVec3| (0..3).all(|k| close(got[k], f[k], 1.0, REL));
    assert!(
        faces.iter().any(is_face),
        "{name} ({x}, {y}): {} normal {got:?} is no face's",
        o.mesh
    );
}

// ---------------------------------------------------------------------------------------
// (e): the tessellated sphere converges to the exact one.

/// How far the tessellated sphere under `shading` is from the exact one, over pixels whose
/// ray meets it at incidence cos >= 0.5 (away from the silhouette, where the depth gap is
/// first order): the largest depth gap (tessellated minus exact) and the largest distance
/// between the normals.
fn sphere_errors(subdivisions: u32, shading: Shading) -> (f64, f64) {
    let n = 96;
    let mut scene = sheen_scene(&format!(
        "[output]\nwidth = {n}\nheight = {n}\n[camera]\nprojection = \"orthographic\"\nview_height = 2.4\n"
    ));
    let mut o = Object::new("sphere");
    o.subdivisions = subdivisions;
    o.shading = shading;
    scene.objects = vec![o];
    let s = spec(&[Layer::Depth, Layer::Normal], NormalSpace::World);
    let exact = analytic(&scene, &s);
    let tess = reference(&scene, &s);
    let get = |l: Layer| (layer(&tess, l), layer(&exact, l));
    let ((dt, de), (nt, ne)) = (get(Layer::Depth), get(Layer::Normal));
    let (mut gap, mut normal) = (0.0f64, 0.0f64);
    for y in 0..n {
        for x in 0..n {
            let c = |i: u32| -1.2 + (f64::from(i) + 0.5) * 2.4 / f64::from(n);
            if c(x).hypot(c(y)) > 0.75f64.sqrt() {
                continue;
            }
            let g = dt.at(x, y)[0] - de.at(x, y)[0];
            // Inscribed facets lie inside the sphere: never nearer than it.
            assert!(g >= -1e-6, "s = {subdivisions} ({x}, {y}): gap {g}");
            gap = gap.max(g);
            let m = DVec3::from_slice(&nt.at(x, y));
            // Every technique's normal is unit: flat's per polygon, the smooth ones
            // normalized per fragment.
            assert!(
                (m.length() - 1.0).abs() < 1e-6,
                "{shading:?} ({x}, {y}): {m}"
            );
            normal = normal.max((m - DVec3::from_slice(&ne.at(x, y))).length());
        }
    }
    (gap, normal)
}

/// The ratios of consecutive values.
fn ratios(v: &[f64]) -> Vec<f64> {
    v.windows(2).map(|g| g[0] / g[1]).collect()
}

#[test]
fn cpu_sphere_depth_and_normals_converge_to_the_exact_sphere() {
    // Depth: second order for every technique (the facets are the same). Normals: first
    // order for flat (one per facet), second for the interpolated ones.
    for (shading, normal_ratio) in [
        (Shading::Flat, 1.6..2.5),
        (Shading::Gouraud, 3.0..5.0),
        (Shading::Phong, 3.0..5.0),
    ] {
        let (gaps, normals): (Vec<f64>, Vec<f64>) = [16, 32, 64]
            .map(|s| sphere_errors(s, shading))
            .into_iter()
            .unzip();
        let (rg, rn) = (ratios(&gaps), ratios(&normals));
        eprintln!("{shading:?}: depth gaps {gaps:.3?} ratios {rg:.3?}; normal errors {normals:.3?} ratios {rn:.3?}");
        assert!(gaps[0] > 1e-3, "{gaps:?}");
        assert!(
            rg.iter().all(|&r| r >= 3.0),
            "{shading:?}: depth gaps {gaps:?}, ratios {rg:?}"
        );
        assert!(
            rn.iter().all(|r| normal_ratio.contains(r)),
            "{shading:?}: normal errors {normals:?}, ratios {rn:?}"
        );
    }
}

// ---------------------------------------------------------------------------------------
// (f): asking for layers leaves colour alone.

#[test]
fn every_layer_asked_for_leaves_colour_bit_for_bit() {
    let mut scene = base(Projection::Perspective, (0.1, 100.0));
    let mut cube = Object::new("cube");
    cube.translate = [0.3, 0.1, 0.6];
    cube.rotate_degrees = [25.0, 35.0, 5.0];
    cube.scale = [0.55; 3];
    scene.objects = vec![unit_sphere(), tilted_plane(), cube];
    let spec = LayerSpec::of(&scene, Some(&Layer::ALL));
    assert_eq!(spec.layers.len(), Layer::ALL.len() - 1);
    for shading in [Shading::Flat, Shading::Gouraud, Shading::Phong] {
        for msaa in [1, 4] {
            for interpolation in [Interpolation::Perspective, Interpolation::Screen] {
                scene.output.msaa = msaa;
                for o in &mut scene.objects {
                    o.shading = shading;
                    o.interpolation = interpolation;
                }
                let p = Prepared::new(&scene, None).expect("prepares");
                let (img, layers) = cpu::render_layers(&p, &spec);
                assert!(
                    img == cpu::render(&p),
                    "{shading:?} msaa {msaa} {interpolation:?}"
                );
                assert_eq!(layers.images.len(), spec.layers.len());
            }
        }
    }
    for ss in [1, 2] {
        let (img, _) = analytic::render_layers(&scene, ss, &spec).expect("renders");
        assert!(
            img == analytic::render(&scene, ss).expect("renders"),
            "ss {ss}"
        );
    }
}
