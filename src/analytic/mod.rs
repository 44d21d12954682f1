//! The analytic backend: ray casting of the exact built-in shapes, the ground truth.
//!
//! Every pixel is computed in f64 from the scene itself, not from a tessellation:
//!
//! - a ray through each sample point (the pixel centre, or the centres of an `N x N` grid of
//!   strata with `--ss N`), found by inverting the camera's `view_proj`, so it runs from the
//!   near plane to the far plane exactly as the rasterizer's clip volume does;
//! - exact intersection in object space with the sphere, plane, cube (closed-form) and torus
//!   (a quartic solved by derivative isolation, [`torus`]); the nearest hit over all objects
//!   wins, as the depth test would for a fine tessellation;
//! - exact normals (radial, face, from the tube centre), taken to world space with the
//!   object's normal matrix and never flipped: surfaces are lit on the side their normal
//!   faces, as in the rasterizer;
//! - the lighting equation per sample with [`crate::shading::lighting::shade`] for point and
//!   directional lights (the same light samples as the other backends) and, for rect and tube
//!   lights, their limit as samples → ∞ ([`lights`]): the rect's diffuse term exactly by
//!   Lambert's polygon formula when its attenuation is `[0, 0, 1]`, every other distributed
//!   term by adaptive quadrature to [`lights::TOLERANCE`];
//! - stored with [`crate::shading::lighting::store`], then averaged over the samples with the
//!   background where a sample hits nothing. Alpha is coverage: the fraction of samples that
//!   hit (0 or 1 without supersampling);
//! - output layers ([`crate::layers`]) from one more ray through each pixel centre, whatever
//!   `ss`: its nearest hit's exact point and normal, and its object's id;
//! - a textured material's map sampled at the exact texture coordinates of the exact surface
//!   (the limits of the built-ins' tessellated maps, [`uv`]) by the same rules as the GPU's
//!   sampler ([`crate::shading::sampler`]), with the footprint of the sample: the
//!   coordinates' differences to the next sample along x and along y, found by casting
//!   those rays too (the one before where the next misses), a periodic coordinate taken the
//!   short way round. `K_d` times the map is the model's `K_d` at the point, as in Phong
//!   shading, which every technique's image converges to.
//!
//! `output.msaa` does not apply: supersampling is `ss` here. Scenes with OBJ meshes are refused
//! with an error naming the object.

#![forbid(unsafe_code)]

pub mod intersect;
pub mod lights;
pub mod polygon;
pub mod quadrature;
pub mod shadowed;
pub mod torus;

use crate::image::Image;
use crate::layers::{LayerSpec, Layers, Surface};
use crate::scene::{
    expand_lights, shadow_slots, CameraFrame, LightSample, MapKind, Scene, Shading, Texture,
    MAX_SHADOWED_LIGHTS,
};
use crate::shading::lighting::{mapped_normal, shade_visible, store, SurfaceMaterial};
use crate::shading::visibility::{light_fractions, sample_visibility, visible, Occluders};
use crate::shading::{model_matrix, TextureBinding, Textures};
use crate::{Error, Result};
use glam::{DMat3, DMat4, DVec2, DVec3, DVec4};
use intersect::Shape;
use lights::Distributed;
use std::f64::consts::{PI, TAU};
use std::sync::Arc;

/// The largest `--ss` (samples per pixel side).
pub const MAX_SS: u32 = 64;

/// One object as the ray caster sees it.
struct Body {
    shape: Shape,
    /// Camera-relative world space to object space.
    inverse: DMat4,
    normal_matrix: DMat3,
    material: SurfaceMaterial,
    /// Its material's maps, if it has any.
    texture: Option<TextureBinding>,
    /// Object space to camera-relative world space, for tangents.
    model: DMat3,
    /// 1-based index of its object in the scene.
    id: u32,
    /// Whether it blocks lights with shadows.
    casts: bool,
    /// Whether lights with shadows can be blocked from it.
    receives: bool,
}

/// The largest distance from the origin of a point of `shape` in object space.
fn bounding_radius(shape: Shape) -> f64 {
    match shape {
        Shape::Sphere => 1.0,
        Shape::Plane => std::f64::consts::SQRT_2,
        Shape::Cube => 3f64.sqrt(),
        Shape::Torus => intersect::TORUS_MAJOR + intersect::TORUS_MINOR,
    }
}

/// The bodies that cast shadows, as exact visibility sees them.
struct Casting<'a>(&'a [Body]);

impl Occluders for Casting<'_> {
    fn blocks(&self, o: DVec3, d: DVec3, t0: f64, t1: f64) -> bool {
        self.0.iter().filter(|b| b.casts).any(|b| {
            let (oo, od) = (
                b.inverse.transform_point3(o),
                b.inverse.transform_vector3(d),
            );
            b.shape.intersect(oo, od, t0, t1).is_some()
        })
    }
}

impl Casting<'_> {
    /// Whether any casting body may meet a segment from `p` (on `receiver`) to a point of
    /// the convex hull of `hull`: `false` only where none can, by a separating plane of the
    /// hull of `p` and `hull` against each body's bounding sphere, by the straddle of a
    /// plane, and, for the convex body `p` lies on, by its tangent plane there. Conservative:
    /// `true` sends the light to the full visible-part integration.
    fn may_block(&self, p: DVec3, hull: &[DVec3], receiver: &Body) -> bool {
        self.0.iter().filter(|b| b.casts).any(|b| {
            let q = b.inverse.transform_point3(p);
            let pts: Vec<DVec3> = hull
                .iter()
                .map(|&c| b.inverse.transform_point3(c))
                .collect();
            if b.shape == Shape::Plane {
                // A segment crosses y = 0 only between points strictly on either side.
                return q.y != 0.0 && pts.iter().any(|c| c.y * q.y < 0.0);
            }
            if std::ptr::eq(b, receiver) && matches!(b.shape, Shape::Sphere | Shape::Cube) {
                // A convex body blocks a segment from its own surface only towards points
                // below its tangent plane there.
                let n = match b.shape {
                    Shape::Sphere => q,
                    _ => {
                        let (ea, eb) = cube_face(q);
                        ea.cross(eb)
                    }
                };
                if pts
                    .iter()
                    .all(|c| (*c - q).dot(n) > 1e-9 * (1.0 + c.length()))
                {
                    return false;
                }
            }
            !separated(q, &pts, bounding_radius(b.shape))
        })
    }
}

/// Whether a plane of the convex hull of `apex` and `base` (a rect's four corners in order,
/// or a tube's two ends) leaves the ball of radius `r` about the origin wholly outside.
fn separated(apex: DVec3, base: &[DVec3], r: f64) -> bool {
    let mut pts = base.to_vec();
    pts.push(apex);
    let centroid = pts.iter().copied().sum::<DVec3>() / pts.len() as f64;
    // A plane through `a` with normal `n`, turned away from the hull's centroid.
    let outside = |a: DVec3, n: DVec3| {
        let n = n.normalize_or_zero();
        if n == DVec3::ZERO {
            return false;
        }
        let n = if (centroid - a).dot(n) > 0.0 { -n } else { n };
        -a.dot(n) > r
    };
    let k = base.len();
    if k >= 3 {
        let base_normal = (base[1] - base[0]).cross(base[2] - base[0]);
        outside(base[0], base_normal)
            || (0..k).any(|i| {
                let (a, b) = (base[i], base[(i + 1) % k]);
                outside(apex, (a - apex).cross(b - apex))
            })
    } else {
        let (a, b) = (base[0], base[1]);
        let n = (a - apex).cross(b - apex);
        let plane = |s: f64| {
            let m = n.normalize_or_zero() * s;
            m != DVec3::ZERO && -apex.dot(m) > r
        };
        plane(1.0)
            || plane(-1.0)
            || [(apex, a, b), (a, b, apex), (b, apex, a)]
                .iter()
                .any(|&(e0, e1, _)| outside(e0, (e1 - e0).cross(n)))
    }
}

/// Everything a sample needs, resolved once.
struct Caster {
    camera: CameraFrame,
    /// The textures the bodies' maps index.
    textures: Vec<Arc<Texture>>,
    inverse_view_proj: DMat4,
    bodies: Vec<Body>,
    ambient: DVec3,
    points: Vec<LightSample>,
    /// Rect and tube lights, with their shadow slots where they cast shadows.
    distributed: Vec<(Distributed, Option<u32>)>,
    background: DVec3,
}

/// Checks that every object is a built-in shape; the error names the first that is not.
pub fn check_representable(scene: &Scene) -> Result<()> {
    for (i, o) in scene.objects.iter().enumerate() {
        if Shape::from_name(&o.mesh).is_none() {
            return Err(Error::scene(
                scene.file.clone(),
                format!(
                    "object[{i}].mesh: {:?}: the analytic backend draws only built-in shapes",
                    o.mesh
                ),
            ));
        }
    }
    Ok(())
}

/// Renders `scene` and the layers of `spec`. The colour is [`render`]'s bit for bit; every
/// layer comes from one ray through the pixel centre whatever `ss` is (the analytic
/// counterpart of the rasterizers' sample 0 evaluated at the centre), so ids are never
/// averaged and all layers of a pixel describe one surface. With no layer asked for, no ray
/// is cast for them.
pub fn render_layers(scene: &Scene, ss: u32, spec: &LayerSpec) -> Result<(Image, Layers)> {
    scene.validate()?;
    check_representable(scene)?;
    if !(1..=MAX_SS).contains(&ss) {
        return Err(Error::Usage(format!(
            "--ss {ss}: supersampling must be 1 ..= {MAX_SS} samples per pixel side"
        )));
    }
    let caster = Caster::new(scene)?;
    let (w, h) = (scene.output.width as usize, scene.output.height as usize);
    let mut pixels = vec![0.0f32; w * h * 4];
    let mut surfaces: Vec<Option<Surface>> = if spec.is_empty() {
        Vec::new()
    } else {
        vec![None; w * h]
    };
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let rows_per = h.div_ceil(threads).max(1);
    std::thread::scope(|s| {
        // Empty without layers: every thread then gets `None`.
        let mut surface_rows = surfaces.chunks_mut(rows_per * w);
        for (chunk, out) in pixels.chunks_mut(rows_per * w * 4).enumerate() {
            let caster = &caster;
            let kept = surface_rows.next();
            s.spawn(move || caster.rows(chunk * rows_per, out, kept, (w, h), ss));
        }
    });
    let mut layers = Layers::background(spec, scene.output.width, scene.output.height);
    for (i, s) in surfaces.iter().enumerate() {
        if let Some(s) = s {
            layers.write((i % w) as u32, (i / w) as u32, s, &caster.camera, spec);
        }
    }
    let image = Image::from_f32(
        scene.output.width,
        scene.output.height,
        pixels,
        scene.output.encoding,
    );
    Ok((image, layers))
}

/// Renders `scene` by ray casting with `ss x ss` stratified samples per pixel.
pub fn render(scene: &Scene, ss: u32) -> Result<Image> {
    Ok(render_layers(scene, ss, &LayerSpec::default())?.0)
}

/// The nearest surface a ray meets.
struct Hit<'a> {
    /// Camera-relative point.
    p: DVec3,
    /// The point in the body's object space.
    q: DVec3,
    /// Exact unit normal, world space.
    n: DVec3,
    body: &'a Body,
}

impl Caster {
    fn new(scene: &Scene) -> Result<Caster> {
        let camera = CameraFrame::new(&scene.camera, scene.output.width, scene.output.height);
        let to_eye = DMat4::from_translation(-camera.eye);
        // Maps are read and refused as the rasterizers' are.
        let mut textures = Textures::default();
        let mut warnings = Vec::new();
        let mut bodies = Vec::new();
        for (i, o) in scene.objects.iter().enumerate() {
            let Some(shape) = Shape::from_name(&o.mesh) else {
                continue;
            };
            let model = to_eye * model_matrix(o.translate, o.rotate_degrees, o.scale, DVec3::ZERO);
            // The exact surface runs the model per point, as Phong shading does.
            let texture = textures.bind(
                scene,
                i,
                o,
                Shading::Phong,
                None,
                true,
                &mut warnings,
                &mut Vec::new(),
            )?;
            bodies.push(Body {
                shape,
                model: DMat3::from_mat4(model),
                inverse: model.inverse(),
                normal_matrix: DMat3::from_mat4(model).inverse().transpose(),
                material: SurfaceMaterial::from(&o.material),
                texture,
                id: i as u32 + 1,
                casts: o.cast_shadows,
                receives: o.receive_shadows,
            });
        }
        // Point-like lights as the other backends sample them (their shadow slots counted
        // over every light), distributed ones in the limit.
        let slots = shadow_slots(&scene.lights);
        let points = expand_lights(&scene.lights, camera.eye)
            .into_iter()
            .filter(|s| Distributed::new(&scene.lights[s.light as usize], camera.eye).is_none())
            .collect();
        Ok(Caster {
            textures: textures.into_loaded(),
            inverse_view_proj: camera.view_proj.inverse(),
            points,
            distributed: scene
                .lights
                .iter()
                .zip(slots)
                .filter_map(|(l, slot)| Some((Distributed::new(l, camera.eye)?, slot)))
                .collect(),
            bodies,
            ambient: scene.ambient.intensity.into(),
            background: scene.output.background.into(),
            camera,
        })
    }

    /// Fills `out` (RGBA rows from `first_row` on) and, where given, `surfaces` (the same
    /// pixels' centre surfaces) of a `w` x `h` image.
    fn rows(
        &self,
        first_row: usize,
        out: &mut [f32],
        mut surfaces: Option<&mut [Option<Surface>]>,
        (w, h): (usize, usize),
        ss: u32,
    ) {
        for (k, px) in out.chunks_exact_mut(4).enumerate() {
            let (x, y) = (k % w, first_row + k / w);
            px.copy_from_slice(&self.pixel(x as u32, y as u32, w, h, ss));
            if let Some(s) = &mut surfaces {
                s[k] = self.surface(x as f64 + 0.5, y as f64 + 0.5, w, h);
            }
        }
    }

    /// RGBA of pixel `(x, y)`: the mean of its samples.
    fn pixel(&self, x: u32, y: u32, w: usize, h: usize, ss: u32) -> [f32; 4] {
        let mut sum = DVec4::ZERO;
        for j in 0..ss {
            for i in 0..ss {
                let sx = f64::from(x) + (f64::from(i) + 0.5) / f64::from(ss);
                let sy = f64::from(y) + (f64::from(j) + 0.5) / f64::from(ss);
                sum += match self.sample_with(sx, sy, w, h, 1.0 / f64::from(ss)) {
                    Some(c) => c.extend(1.0),
                    None => self.background.extend(0.0),
                };
            }
        }
        let mean = sum / f64::from(ss * ss);
        mean.to_array().map(|c| c as f32)
    }

    /// The stored colour seen at window position `(sx, sy)`, `None` for the background, for
    /// a sample whose footprint is `step` pixels a side (`1 / ss`).
    fn sample_with(&self, sx: f64, sy: f64, w: usize, h: usize, step: f64) -> Option<DVec3> {
        let Hit { p, q, mut n, body } = self.hit(sx, sy, w, h)?;
        let v = self.camera.view_dir(p);
        let mut material = body.material;
        if let Some(binding) = &body.texture {
            let at = uv(body.shape, q);
            // The coordinates at the next sample along each axis, on this body: the one
            // before where the next misses it, or none (a footprint of one point).
            let delta = |dx: f64, dy: f64| {
                let on_body = |k: f64| {
                    self.hit(sx + k * dx, sy + k * dy, w, h)
                        .filter(|hit| std::ptr::eq(hit.body, body))
                        .map(|hit| periodic(body.shape, uv(body.shape, hit.q) - at) * k)
                };
                on_body(1.0)
                    .or_else(|| on_body(-1.0))
                    .unwrap_or(DVec2::ZERO)
            };
            let (dx, dy) = (delta(step, 0.0), delta(0.0, step));
            let (st, d_dx, d_dy) = (binding.st(at), binding.st_delta(dx), binding.st_delta(dy));
            let value = |kind: MapKind| {
                let m = binding.map(kind)?;
                Some(m.sampler.sample(&self.textures[m.texture], st, d_dx, d_dy))
            };
            let rgb = |kind| value(kind).map_or(DVec3::ONE, |v| v.truncate());
            material.ka *= rgb(MapKind::Ka);
            material.kd *= rgb(MapKind::Kd);
            material.ks *= rgb(MapKind::Ks);
            if let Some(ns) = value(MapKind::Ns) {
                material.shininess *= ns.x;
            }
            if let Some(c) = value(MapKind::Normal) {
                let (t, w) = tangent(body.shape, q);
                n = mapped_normal(n, body.model * t, w, c.truncate());
            }
        }
        let m = &material;
        let visibility = self.point_visibility(p, body);
        let mut i = shade_visible(p, n, v, m, self.ambient, &self.points, &visibility);
        for (l, slot) in &self.distributed {
            i += match self.shadowed_by(*slot, p, l, body) {
                Some(occluders) => {
                    l.shadowed(p, n, v, m, &mut |q| visible(&occluders, p, &point_at(q)))
                        .0
                }
                None => l.contribution(p, n, v, m),
            };
        }
        Some(store(i))
    }

    /// Per point-like light sample, whether it reaches `p` on `body` (empty where no light
    /// casts shadows: every sample does).
    fn point_visibility(&self, p: DVec3, body: &Body) -> Vec<f64> {
        if !self.points.iter().any(|s| s.shadow.is_some()) {
            return Vec::new();
        }
        sample_visibility(&Casting(&self.bodies), p, &self.points, body.receives)
    }

    /// The casting bodies, where distributed light `l` of shadow slot `slot` may be partly
    /// blocked from `p` on `body`; `None` where it cannot be (no shadows, a body that does
    /// not receive them, or nothing near the light's hull), and the light is whole.
    fn shadowed_by(
        &self,
        slot: Option<u32>,
        p: DVec3,
        l: &Distributed,
        body: &Body,
    ) -> Option<Casting<'_>> {
        let casting = Casting(&self.bodies);
        (slot.is_some() && body.receives && casting.may_block(p, &l.hull(), body))
            .then_some(casting)
    }

    /// Per shadow slot, the fraction of its light that reaches `p` on `body`: its samples
    /// for point-like lights, the visible part of the source for distributed ones.
    fn fractions(&self, p: DVec3, n: DVec3, body: &Body) -> [f64; MAX_SHADOWED_LIGHTS] {
        let mut out = light_fractions(&self.points, &self.point_visibility(p, body));
        let v = self.camera.view_dir(p);
        for (l, slot) in &self.distributed {
            let (Some(k), Some(occluders)) = (slot, self.shadowed_by(*slot, p, l, body)) else {
                continue;
            };
            out[*k as usize] = l
                .shadowed(p, n, v, &body.material, &mut |q| {
                    visible(&occluders, p, &point_at(q))
                })
                .1;
        }
        out
    }

    /// What the layers see at window position `(sx, sy)`, `None` for the background. Each
    /// built-in object has one material, so its material id is its object id
    /// ([`crate::layers::IdTable::of_builtins`]).
    fn surface(&self, sx: f64, sy: f64, w: usize, h: usize) -> Option<Surface> {
        let Hit { p, n, body, .. } = self.hit(sx, sy, w, h)?;
        Some(Surface {
            position: p,
            normal: n,
            object_id: body.id,
            material_id: body.id,
            shadow: self.fractions(p, n, body),
        })
    }

    /// The nearest hit of the ray through window position `(sx, sy)`.
    fn hit(&self, sx: f64, sy: f64, w: usize, h: usize) -> Option<Hit<'_>> {
        let (o, d) = self.ray(sx, sy, w, h);
        let mut best: Option<(f64, DVec3, &Body)> = None;
        for body in &self.bodies {
            let (oo, od) = (
                body.inverse.transform_point3(o),
                body.inverse.transform_vector3(d),
            );
            let limit = best.map_or(1.0, |b| b.0);
            if let Some((t, n)) = body.shape.intersect(oo, od, 0.0, limit) {
                if best.is_none_or(|b| t < b.0) {
                    best = Some((t, n, body));
                }
            }
        }
        let (t, n_obj, body) = best?;
        let (oo, od) = (
            body.inverse.transform_point3(o),
            body.inverse.transform_vector3(d),
        );
        Some(Hit {
            p: o + t * d,
            q: oo + t * od,
            n: (body.normal_matrix * n_obj).normalize_or_zero(),
            body,
        })
    }

    /// The ray through window position `(sx, sy)`: from the near plane (`t = 0`) to the far
    /// plane (`t = 1`), camera-relative.
    fn ray(&self, sx: f64, sy: f64, w: usize, h: usize) -> (DVec3, DVec3) {
        let nx = 2.0 * sx / w as f64 - 1.0;
        let ny = 2.0 * sy / h as f64 - 1.0;
        let unproject = |z: f64| self.inverse_view_proj.project_point3(DVec3::new(nx, ny, z));
        // Reverse-Z: depth 1 is the near plane, 0 the far plane.
        let near = unproject(1.0);
        (near, unproject(0.0) - near)
    }
}

/// A point source at camera-relative `q`, as exact visibility casts towards it.
fn point_at(q: DVec3) -> LightSample {
    LightSample {
        kind: crate::scene::SampleKind::Point,
        position: q,
        intensity: DVec3::ONE,
        attenuation: DVec3::X,
        panel_normal: None,
        cone: None,
        light: 0,
        shadow: Some(0),
    }
}

/// The exact texture coordinates of object-space point `q` on `shape`: the limits of the
/// maps `scene::shapes` gives the tessellations (docs/textures.md), `v` up.
pub fn uv(shape: Shape, q: DVec3) -> DVec2 {
    let around = |x: f64, z: f64| x.atan2(z).rem_euclid(TAU) / TAU;
    match shape {
        Shape::Sphere => DVec2::new(
            around(q.x, q.z),
            1.0 - (q.y / q.length()).clamp(-1.0, 1.0).acos() / PI,
        ),
        Shape::Plane => DVec2::new((q.x + 1.0) / 2.0, (1.0 - q.z) / 2.0),
        Shape::Torus => {
            let radial = DVec3::new(q.x, 0.0, q.z).normalize_or_zero();
            let d = q - radial * intersect::TORUS_MAJOR;
            DVec2::new(
                around(q.x, q.z),
                d.y.atan2(d.dot(radial)).rem_euclid(TAU) / TAU,
            )
        }
        Shape::Cube => {
            // u along the face's first edge and v along its second.
            let (ea, eb) = cube_face(q);
            DVec2::new((q.dot(ea) + 1.0) / 2.0, (q.dot(eb) + 1.0) / 2.0)
        }
    }
}

/// The edges of the cube face `q` lies on (its largest coordinate's), along which its
/// texture coordinates run, as `shapes::cube` lays them out.
fn cube_face(q: DVec3) -> (DVec3, DVec3) {
    let a = q.abs();
    let (axis, sign) = if a.x >= a.y && a.x >= a.z {
        (0, q.x.signum())
    } else if a.y >= a.z {
        (1, q.y.signum())
    } else {
        (2, q.z.signum())
    };
    crate::scene::cube_face_axes(axis, sign)
}

/// The exact tangent `dP/du` of `shape` at object-space point `q` (unit, object space) and
/// the handedness `w` of the bitangent `dP/dv` (`sign((n x t) . b)`): the limits of the
/// tessellations' tangents ([`crate::scene::RenderMesh::tangents_from_uvs`]).
pub fn tangent(shape: Shape, q: DVec3) -> (DVec3, f64) {
    let around = DVec3::new(q.z, 0.0, -q.x).normalize_or_zero();
    let (t, b, n) = match shape {
        Shape::Sphere => {
            // v = 1 - theta / pi: dP/dv points towards the north pole.
            // Not `hypot`: glibc 2.35 versioned it anew, and the Python wheel's manylinux
            // tag allows glibc 2.34 symbols at most.
            let s = (q.x * q.x + q.z * q.z).sqrt();
            let b = if s > 0.0 {
                DVec3::new(-q.y * q.x / s, s, -q.y * q.z / s)
            } else {
                DVec3::ZERO
            };
            (around, b, q.normalize_or_zero())
        }
        Shape::Plane => (DVec3::X, -DVec3::Z, DVec3::Y),
        Shape::Torus => {
            let radial = DVec3::new(q.x, 0.0, q.z).normalize_or_zero();
            let d = q - radial * intersect::TORUS_MAJOR;
            let b = radial * -d.y + DVec3::Y * d.dot(radial);
            (around, b, d.normalize_or_zero())
        }
        Shape::Cube => {
            let (ea, eb) = cube_face(q);
            (ea, eb, ea.cross(eb))
        }
    };
    let w = if n.cross(t).dot(b) < 0.0 { -1.0 } else { 1.0 };
    (t, w)
}

/// A difference of `shape`'s coordinates taken the short way round where they are periodic
/// (the sphere's and torus's angles), so that a footprint across a seam is small.
fn periodic(shape: Shape, d: DVec2) -> DVec2 {
    let wrap = |x: f64| x - x.round();
    match shape {
        Shape::Sphere => DVec2::new(wrap(d.x), d.y),
        Shape::Torus => DVec2::new(wrap(d.x), wrap(d.y)),
        Shape::Plane | Shape::Cube => d,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layers::{Layer, LayerImage};
    use crate::scene::Object;

    #[test]
    fn obj_meshes_are_refused_by_name() {
        let mut scene = Scene::default_scene();
        scene.objects.push(Object::new("bunny.obj"));
        let i = scene.objects.len() - 1;
        let e = render(&scene, 1).unwrap_err().to_string();
        assert!(
            e.contains(&format!(
                "object[{i}].mesh: \"bunny.obj\": the analytic backend draws only built-in shapes"
            )),
            "{e}"
        );
    }

    #[test]
    fn centre_ray_hits_the_sphere_front_and_corners_miss() {
        let mut scene = Scene::default();
        scene.output.width = 9;
        scene.output.height = 9;
        scene.objects.push(Object::new("sphere"));
        let c = Caster::new(&scene).expect("the scene casts");
        let (o, d) = c.ray(4.5, 4.5, 9, 9);
        // Camera at z = 5 looking at the origin: the centre ray is along -z from the near
        // plane (0.1 in front of the eye).
        assert!((o - DVec3::new(0.0, 0.0, -0.1)).length() < 1e-12, "{o}");
        assert!(d.normalize().dot(-DVec3::Z) > 1.0 - 1e-12);
        assert!(c.sample_with(4.5, 4.5, 9, 9, 1.0).is_some());
        assert!(c.sample_with(0.5, 0.5, 9, 9, 1.0).is_none());
        // Row 0 is the top: a ray through the upper half goes up.
        assert!(c.ray(4.5, 0.5, 9, 9).1.y > 0.0);
    }

    /// The camera-relative point where the ray through window `(sx, sy)` of the default
    /// camera (eye (0, 0, 5), looking down -z, 45 degrees, square image) meets the unit
    /// sphere, by the closed form: the ray `s (a, b, -1)` from the eye, `|e + s r|² = 1`.
    fn default_camera_sphere_hit(sx: f64, sy: f64, n: f64) -> Option<DVec3> {
        let t = (22.5f64).to_radians().tan();
        let r = DVec3::new((2.0 * sx / n - 1.0) * t, (1.0 - 2.0 * sy / n) * t, -1.0);
        let e = DVec3::new(0.0, 0.0, 5.0);
        let (a, b, c) = (r.dot(r), e.dot(r), e.dot(e) - 1.0);
        let disc = b * b - a * c;
        (disc >= 0.0).then(|| r * ((-b - disc.sqrt()) / a))
    }

    #[test]
    fn centre_surfaces_are_the_exact_sphere_in_f64_even_with_a_far_far_plane() {
        for (near, far) in [(1e-3, 1e6), (0.1, 100.0)] {
            let mut scene = Scene::default();
            scene.output.width = 15;
            scene.output.height = 15;
            scene.camera.near = near;
            scene.camera.far = far;
            scene.objects.push(Object::new("sphere"));
            let c = Caster::new(&scene).expect("the scene casts");
            let (mut hits, mut worst) = (0, 0.0f64);
            for y in 0..15 {
                for x in 0..15 {
                    let (sx, sy) = (f64::from(x) + 0.5, f64::from(y) + 0.5);
                    let got = c.surface(sx, sy, 15, 15);
                    let want = default_camera_sphere_hit(sx, sy, 15.0);
                    assert_eq!(got.is_some(), want.is_some(), "pixel ({x}, {y})");
                    let (Some(got), Some(want)) = (got, want) else {
                        continue;
                    };
                    hits += 1;
                    worst = worst.max((got.position - want).length() / want.length());
                    let normal = (want + c.camera.eye).normalize();
                    assert!((got.normal - normal).length() < 1e-12, "{got:?}");
                    assert_eq!((got.object_id, got.material_id), (1, 1));
                }
            }
            assert!(hits > 20, "{hits}");
            assert!(
                worst <= 1e-9,
                "near {near}, far {far}: relative error {worst:e}"
            );
        }
    }

    #[test]
    fn ids_follow_the_scene_order_and_colour_ignores_the_layers() {
        let mut scene = Scene::default();
        scene.output.width = 12;
        scene.output.height = 6;
        let mut left = Object::new("sphere");
        left.translate = [-1.5, 0.0, 0.0];
        let mut right = Object::new("cube");
        right.translate = [1.5, 0.0, 0.0];
        right.scale = [0.5; 3];
        scene.objects = vec![left, right];
        let spec = LayerSpec {
            layers: vec![Layer::ObjectId, Layer::MaterialId],
            ..LayerSpec::default()
        };
        let (img, layers) = render_layers(&scene, 2, &spec).unwrap();
        assert_eq!(img, render(&scene, 2).unwrap());
        let ids = layers.get(Layer::ObjectId).unwrap();
        let row = |x: u32| ids.at(x, 3)[0];
        assert_eq!((row(0), row(3), row(8), row(11)), (0.0, 1.0, 2.0, 0.0));
        assert_eq!(
            layers.get(Layer::MaterialId).unwrap(),
            &LayerImage {
                layer: Layer::MaterialId,
                ..ids.clone()
            }
        );
        let (_, none) = render_layers(&scene, 1, &LayerSpec::default()).unwrap();
        assert!(none.is_empty());
    }
}
