//! The f64 reference rasterizer: the oracle the GPU is compared with.
//!
//! It draws the same triangles by the same rules as Vulkan on lavapipe — pixel centres at
//! half-integers, vertices snapped to 1/256 pixel (lavapipe's `subPixelPrecisionBits` = 8),
//! the top-left fill rule with exact edge functions, reverse-Z `GREATER` depth, Vulkan's
//! standard multisample positions — and shades with the f64 mirror of `lighting.glsl`.
//! Output layers ([`crate::layers`]) come from each pixel's sample 0, from the varyings its
//! colour was shaded with. Nothing here is fast; everything here is plain.

#![forbid(unsafe_code)]

mod raster;
mod shadows;

pub use raster::{sample_positions, SUBPIXEL_BITS};

use crate::image::Image;
use crate::layers::{LayerSpec, Layers, Surface};
use crate::scene::{Interpolation, MapKind, Shading, MAX_SHADOWED_LIGHTS};
use crate::shading::{lighting, Part, Prepared, PreparedObject, TextureBinding};
use glam::{DVec2, DVec3, DVec4};
use raster::{ClipVertex, Fragment, Target, Varyings};
pub use shadows::Pick;
use shadows::Shadowing;

/// Per shadow slot, the fraction of a light's samples that reach a point: all of each
/// where nothing casts shadows.
type Fractions = [f64; MAX_SHADOWED_LIGHTS];

/// What a fragment of object `o` receives of each light with shadows, at camera-relative
/// `at` where its triangle's unit normal is `g`.
fn fractions_at(
    p: &Prepared,
    o: &PreparedObject,
    shadows: Option<&Shadowing>,
    at: DVec3,
    g: DVec3,
) -> Fractions {
    match shadows {
        Some(s) => s.fractions(p, at, g, o.receive_shadows),
        None => [1.0; MAX_SHADOWED_LIGHTS],
    }
}

/// The unit normal of the camera-relative triangle `t`, turned to the side of `n` (the
/// triangle's plane, which a shadow map's bias moves points off).
fn plane_normal(t: [DVec3; 3], n: DVec3) -> DVec3 {
    let g = (t[1] - t[0]).cross(t[2] - t[0]).normalize_or_zero();
    if g == DVec3::ZERO {
        n
    } else if g.dot(n) < 0.0 {
        -g
    } else {
        g
    }
}

/// Renders `prepared` and the layers of `spec`. The colour is [`render`]'s bit for bit: the
/// layers only read what the fragments already computed. Every layer comes from sample 0 of
/// its pixel: the surface of the last fragment that passed the depth test there, evaluated at
/// the pixel centre as its colour is; pixels whose sample 0 nothing covers keep the
/// background. With no layer asked for, no surface is kept or computed.
pub fn render_layers(prepared: &Prepared, spec: &LayerSpec) -> (Image, Layers) {
    let mut target = Target::new(
        prepared.width,
        prepared.height,
        prepared.msaa,
        prepared.background,
    );
    if !spec.is_empty() {
        target = target.with_surfaces();
    }
    let shadows = Shadowing::exact(prepared);
    draw_all(prepared, spec, shadows.as_ref(), target)
}

/// [`render_layers`] with each light's shadows read from the f64 mirror of the GPU's shadow
/// maps (the same views, bias and filter), at `pick` of the interval the GPU's rounding
/// leaves each comparison in: the `Low` and `High` renders bound the GPU's image and its
/// `shadow` layer. Without shadows it is [`render_layers`].
pub fn render_layers_with_shadow_maps(
    prepared: &Prepared,
    spec: &LayerSpec,
    pick: Pick,
) -> (Image, Layers) {
    let mut target = Target::new(
        prepared.width,
        prepared.height,
        prepared.msaa,
        prepared.background,
    );
    if !spec.is_empty() {
        target = target.with_surfaces();
    }
    let shadows = Shadowing::maps(prepared, pick);
    draw_all(prepared, spec, shadows.as_ref(), target)
}

/// Draws every object of `prepared` into `target` and resolves it and its layers.
fn draw_all(
    prepared: &Prepared,
    spec: &LayerSpec,
    shadows: Option<&Shadowing>,
    mut target: Target,
) -> (Image, Layers) {
    for (index, object) in prepared.objects.iter().enumerate() {
        draw_object(prepared, object, index as u32 + 1, shadows, &mut target);
    }
    let pixels = target.resolve();
    let layers = layers_of(&target, prepared, spec);
    let image = Image::from_f32(prepared.width, prepared.height, pixels, prepared.encoding);
    (image, layers)
}

/// Renders `prepared` into linear f32 RGBA; alpha is coverage.
pub fn render(prepared: &Prepared) -> Image {
    render_layers(prepared, &LayerSpec::default()).0
}

/// The layers of `spec` from the surfaces `target` kept, through [`Layers::write`] so every
/// backend converts them alike.
fn layers_of(target: &Target, p: &Prepared, spec: &LayerSpec) -> Layers {
    let mut layers = Layers::background(spec, p.width, p.height);
    let w = p.width as usize;
    for (i, s) in target.surfaces().iter().enumerate() {
        if let Some(s) = s {
            layers.write((i % w) as u32, (i / w) as u32, s, &p.camera, spec);
        }
    }
    layers
}

/// Draws object `object_id` (1-based, scene order) with its technique, shadowed by
/// `shadows` where a light has them.
fn draw_object(
    p: &Prepared,
    o: &PreparedObject,
    object_id: u32,
    shadows: Option<&Shadowing>,
    target: &mut Target,
) {
    // Each part is drawn in order with its own material, as the GPU draws one per part.
    match o.shading {
        Shading::Flat => draw_flat(p, o, object_id, shadows, target),
        Shading::Gouraud => draw_gouraud(p, o, object_id, shadows, target),
        Shading::Phong => draw_phong(p, o, object_id, shadows, target),
    }
}

/// `o`'s vertex in clip space.
fn clip(p: &Prepared, o: &PreparedObject, pos: DVec3) -> DVec4 {
    p.camera.view_proj * o.model.transform_point3(pos).extend(1.0)
}

/// A normal of `o` in world space, unit (or zero).
fn world_normal(o: &PreparedObject, n: DVec3) -> DVec3 {
    (o.normal_matrix * n).normalize_or_zero()
}

/// One colour per polygon; the varyings carry only the camera-relative position, and only
/// where layers or shadows need it (and, under maps, the texture coordinates). The layers'
/// normal is the polygon's, as the lighting's is. With shadows, each fragment takes away
/// the shares of the polygon's light that do not reach it ([`lighting::Shares`]).
fn draw_flat(
    p: &Prepared,
    o: &PreparedObject,
    object_id: u32,
    shadows: Option<&Shadowing>,
    target: &mut Target,
) {
    let mesh = &o.mesh;
    let clips: Vec<DVec4> = mesh.positions.iter().map(|&x| clip(p, o, x)).collect();
    let relative: Vec<DVec3> = if target.keeps_surfaces() || shadows.is_some() {
        let to_eye = |&x: &DVec3| o.model.transform_point3(x);
        mesh.positions.iter().map(to_eye).collect()
    } else {
        Vec::new()
    };
    for part in &o.parts {
        let polygons = part.polygons.start as usize..part.polygons.end as usize;
        // (stored colour, or under maps the model's parts; world normal) of each polygon.
        let lit: Vec<(Lit, DVec3)> = mesh.polygons[polygons.clone()]
            .iter()
            .map(|poly| {
                let c = o.model.transform_point3(mesh.centroid(poly));
                let n = world_normal(o, poly.normal);
                (lit(p, part, c, n, shadows.is_some()), n)
            })
            .collect();
        for t in part.triangles.start as usize..part.triangles.end as usize {
            let (shade, normal) = lit[mesh.triangle_polygon[t] as usize - polygons.start];
            let verts = mesh.triangles[t].map(|i| ClipVertex {
                clip: clips[i as usize],
                varyings: match relative.get(i as usize) {
                    Some(&r) => Varyings::from3(r, DVec3::ZERO, DVec3::ZERO),
                    None => Varyings::default(),
                }
                .with_texture(DVec3::ZERO, uv_of(mesh, i)),
            });
            let surface = |var: &Varyings, _: &[Varyings; 2]| Surface {
                position: var.first(),
                normal,
                object_id,
                material_id: part.material_id,
                shadow: fractions_at(p, o, shadows, var.first(), normal),
            };
            let shaded = |var: &Varyings, d: &[Varyings; 2]| {
                let f = shadows.map(|_| fractions_at(p, o, shadows, var.first(), normal));
                shade.store(p, part, var, d, f.as_ref())
            };
            let frag = Fragment {
                color: &shaded,
                derivatives: part.texture.is_some(),
                surface: &surface,
            };
            raster::draw_triangle(target, verts, o.interpolation, &frag);
        }
    }
}

/// What flat and Gouraud shading light a polygon or vertex with: the stored colour, or under
/// maps the model's three parts, which each fragment scales by its maps (flat.frag,
/// gouraud.frag); with shadows, each light's share beside them.
#[derive(Clone, Copy)]
enum Lit {
    Stored(DVec3),
    Parts(lighting::Parts),
    Shared(lighting::Shares),
    SharedParts(lighting::Parts, lighting::PartShares),
}

/// The light of `part` at camera-relative `at` with world normal `n`, with each shadowed
/// light's share where `shadowed`.
fn lit(p: &Prepared, part: &Part, at: DVec3, n: DVec3, shadowed: bool) -> Lit {
    let (v, m) = (p.camera.view_dir(at), &part.material);
    match (part.texture.is_some(), shadowed) {
        (true, false) => Lit::Parts(lighting::shade_parts(at, n, v, m, p.ambient, &p.lights)),
        (true, true) => Lit::SharedParts(
            lighting::shade_parts(at, n, v, m, p.ambient, &p.lights),
            lighting::shade_part_shares(at, n, v, m, &p.lights),
        ),
        (false, false) => Lit::Stored(lighting::store(lighting::shade(
            at, n, v, m, p.ambient, &p.lights,
        ))),
        (false, true) => Lit::Shared(lighting::shade_shares(at, n, v, m, p.ambient, &p.lights)),
    }
}

impl Lit {
    /// The fragment's stored colour, for flat shading (whose light is the polygon's), when
    /// it receives `fractions` of each light with shadows: `None` where a cut-out discards
    /// it.
    fn store(
        &self,
        p: &Prepared,
        part: &Part,
        var: &Varyings,
        d: &[Varyings; 2],
        fractions: Option<&Fractions>,
    ) -> Option<DVec3> {
        let all = [1.0; MAX_SHADOWED_LIGHTS];
        let f = fractions.unwrap_or(&all);
        match self {
            Lit::Stored(c) => Some(*c),
            Lit::Parts(parts) => scaled_parts(p, part, var, d, parts),
            Lit::Shared(shares) => Some(shares.store(f)),
            Lit::SharedParts(parts, shares) => {
                scaled_parts(p, part, var, d, &shares.apply(parts, f))
            }
        }
    }
}

/// `store(T_a A + T_d D + T_s S)` with the maps of `part` at the fragment's coordinates;
/// `None` where its cut-out discards the fragment.
fn scaled_parts(
    p: &Prepared,
    part: &Part,
    var: &Varyings,
    d: &[Varyings; 2],
    parts: &lighting::Parts,
) -> Option<DVec3> {
    let maps = Maps::at(p, part, var, d);
    if maps.cut_out() {
        return None;
    }
    let [a, kd, ks] = [MapKind::Ka, MapKind::Kd, MapKind::Ks].map(|k| maps.rgb(k));
    Some(lighting::store(parts.scaled(a, kd, ks)))
}

/// Colour lit per vertex; the varyings carry it, then the camera-relative position and the
/// world normal for the layers (interpolated apart from it, so colour is unchanged), and
/// under maps the other two parts of the model and the texture coordinates. With shadows,
/// each corner also carries its barycentric coordinates, with which a fragment
/// interpolates its triangle's per-vertex shares of each light ([`lighting::Shares`]).
fn draw_gouraud(
    p: &Prepared,
    o: &PreparedObject,
    object_id: u32,
    shadows: Option<&Shadowing>,
    target: &mut Target,
) {
    let mesh = &o.mesh;
    for part in &o.parts {
        // A vertex shared by two parts is lit once with each material, as the GPU's
        // vertex shader runs once per draw.
        let textured = part.texture.is_some();
        let mut lit_at: Vec<Option<(ClipVertex, Lit)>> = vec![None; mesh.positions.len()];
        let mut vertex = |i: u32| -> (ClipVertex, Lit) {
            *lit_at[i as usize].get_or_insert_with(|| {
                let pos = mesh.positions[i as usize];
                let w = o.model.transform_point3(pos);
                let n = world_normal(o, mesh.normals[i as usize]);
                let lit = lit(p, part, w, n, shadows.is_some());
                // Under maps: the three parts, unclamped (gouraud.vert).
                let varyings = match lit {
                    Lit::Stored(c) => Varyings::from3(c, w, n),
                    Lit::Shared(shares) => Varyings::from3(shares.stored, w, n),
                    Lit::Parts(parts) | Lit::SharedParts(parts, _) => {
                        Varyings::from3(parts.diffuse, w, n)
                            .with_texture(parts.ambient, uv_of(mesh, i))
                            .with_fifth(parts.specular.extend(0.0))
                    }
                };
                (
                    ClipVertex {
                        clip: clip(p, o, pos),
                        varyings,
                    },
                    lit,
                )
            })
        };
        for t in part.triangles.start as usize..part.triangles.end as usize {
            let corners = mesh.triangles[t].map(&mut vertex);
            let mut v = corners.map(|c| c.0);
            let lits = corners.map(|c| c.1);
            if shadows.is_some() {
                for (k, corner) in v.iter_mut().enumerate() {
                    corner.varyings = corner.varyings.with_sixth(DVec3::AXES[k]);
                }
            }
            // The fragment's shares, from its triangle's vertices' by its barycentrics.
            let g = plane_normal(
                v.map(|c| c.varyings.second()),
                v.iter().map(|c| c.varyings.third()).sum::<DVec3>(),
            );
            let fractions = |var: &Varyings| fractions_at(p, o, shadows, var.second(), g);
            let blend = |var: &Varyings| -> Lit {
                let b = var.sixth();
                let mix3 = |f: &dyn Fn(&Lit) -> DVec3| {
                    b.x * f(&lits[0]) + b.y * f(&lits[1]) + b.z * f(&lits[2])
                };
                match lits[0] {
                    Lit::Shared(first) => Lit::Shared(lighting::Shares {
                        stored: var.first(),
                        share: std::array::from_fn(|k| {
                            mix3(&|l| match l {
                                Lit::Shared(s) => s.share[k],
                                _ => first.share[k],
                            })
                        }),
                    }),
                    Lit::SharedParts(parts, first) => {
                        let pick = |l: &Lit| match l {
                            Lit::SharedParts(_, s) => *s,
                            _ => first,
                        };
                        Lit::SharedParts(
                            parts,
                            lighting::PartShares {
                                diffuse: std::array::from_fn(|k| mix3(&|l| pick(l).diffuse[k])),
                                specular: std::array::from_fn(|k| mix3(&|l| pick(l).specular[k])),
                            },
                        )
                    }
                    other => other,
                }
            };
            // Clamped again as gouraud.frag does: interpolation may overshoot by rounding.
            let color = |var: &Varyings, d: &[Varyings; 2]| {
                let parts = lighting::Parts {
                    ambient: var.fourth(),
                    diffuse: var.first(),
                    specular: var.fifth().truncate(),
                };
                match blend(var) {
                    Lit::Stored(_) => Some(var.first().clamp(DVec3::ZERO, DVec3::ONE)),
                    Lit::Parts(_) => scaled_parts(p, part, var, d, &parts),
                    Lit::Shared(shares) => Some(shares.store(&fractions(var))),
                    Lit::SharedParts(_, shares) => {
                        scaled_parts(p, part, var, d, &shares.apply(&parts, &fractions(var)))
                    }
                }
            };
            let surface = |var: &Varyings, _: &[Varyings; 2]| Surface {
                position: var.second(),
                normal: var.third().normalize_or_zero(),
                object_id,
                material_id: part.material_id,
                shadow: fractions(var),
            };
            let frag = Fragment {
                color: &color,
                derivatives: textured,
                surface: &surface,
            };
            raster::draw_triangle(target, v, o.interpolation, &frag);
        }
    }
}

/// Lit per fragment from the interpolated camera-relative position and world normal, which
/// the layers take as they are (turned by a normal map where the part has one), and under
/// maps the texture coordinates and the world tangent.
fn draw_phong(
    p: &Prepared,
    o: &PreparedObject,
    object_id: u32,
    shadows: Option<&Shadowing>,
    target: &mut Target,
) {
    let mesh = &o.mesh;
    let verts: Vec<ClipVertex> = mesh
        .positions
        .iter()
        .zip(&mesh.normals)
        .enumerate()
        .map(|(i, (&pos, &nrm))| {
            // A tangent is a direction along the surface: it goes with the model matrix.
            let tangent = mesh.tangents.get(i).map_or(DVec4::ZERO, |t| {
                o.model.transform_vector3(t.truncate()).extend(t.w)
            });
            ClipVertex {
                clip: clip(p, o, pos),
                varyings: Varyings::from3(
                    o.model.transform_point3(pos),
                    world_normal(o, nrm),
                    DVec3::ZERO,
                )
                .with_texture(DVec3::ZERO, uv_of(mesh, i as u32))
                .with_fifth(tangent),
            }
        })
        .collect();
    for part in &o.parts {
        // The material and normal at the fragment: the maps apply where the model runs
        // (phong.frag); `None` for a cut-out.
        let surface_at = |var: &Varyings, d: &[Varyings; 2]| {
            let n = var.second().normalize_or_zero();
            if part.texture.is_none() {
                return Some((part.material, n));
            }
            let maps = Maps::at(p, part, var, d);
            if maps.cut_out() {
                return None;
            }
            let mut m = part.material;
            m.ka *= maps.rgb(MapKind::Ka);
            m.kd *= maps.rgb(MapKind::Kd);
            m.ks *= maps.rgb(MapKind::Ks);
            if let Some(ns) = maps.value(MapKind::Ns) {
                m.shininess *= ns.x;
            }
            let n = match maps.value(MapKind::Normal) {
                Some(c) => {
                    let t = var.fifth();
                    lighting::mapped_normal(n, t.truncate(), t.w, c.truncate())
                }
                None => n,
            };
            Some((m, n))
        };
        // Each light sample's term scaled by whether it reaches the fragment.
        let color = |var: &Varyings, d: &[Varyings; 2]| {
            let pos = var.first();
            let (m, n) = surface_at(var, d)?;
            let visibility = shadows.map_or_else(Vec::new, |s| {
                s.samples(p, pos, var.sixth().normalize_or_zero(), o.receive_shadows)
            });
            Some(lighting::store(lighting::shade_visible(
                pos,
                n,
                p.camera.view_dir(pos),
                &m,
                p.ambient,
                &p.lights,
                &visibility,
            )))
        };
        let surface = |var: &Varyings, d: &[Varyings; 2]| Surface {
            position: var.first(),
            normal: surface_at(var, d).map_or(DVec3::ZERO, |s| s.1),
            object_id,
            material_id: part.material_id,
            shadow: fractions_at(p, o, shadows, var.first(), var.sixth().normalize_or_zero()),
        };
        let frag = Fragment {
            color: &color,
            derivatives: part.texture.is_some(),
            surface: &surface,
        };
        for t in part.triangles.start as usize..part.triangles.end as usize {
            let mut v = mesh.triangles[t].map(|i| verts[i as usize]);
            if shadows.is_some() {
                // The triangle's plane, constant across it, for the maps' bias.
                let g = plane_normal(
                    v.map(|c| c.varyings.first()),
                    v.iter().map(|c| c.varyings.second()).sum::<DVec3>(),
                );
                for c in &mut v {
                    c.varyings = c.varyings.with_sixth(g);
                }
            }
            raster::draw_triangle(target, v, o.interpolation, &frag);
        }
    }
}

/// Vertex `i`'s texture coordinates, (0, 0) for a mesh without.
fn uv_of(mesh: &crate::scene::RenderMesh, i: u32) -> DVec2 {
    mesh.uvs.get(i as usize).copied().unwrap_or_default()
}

/// A part's maps at one fragment: where they are sampled and with which derivatives.
struct Maps<'a> {
    p: &'a Prepared,
    texture: Option<&'a TextureBinding>,
    st: DVec2,
    d: [DVec2; 2],
}

impl<'a> Maps<'a> {
    /// The maps of `part` at the fragment with varyings `var`, whose differences across its
    /// quad are `d`.
    fn at(p: &'a Prepared, part: &'a Part, var: &Varyings, d: &[Varyings; 2]) -> Self {
        let texture = part.texture.as_ref();
        let (st, d) = match texture {
            Some(t) => (
                t.st(var.uv()),
                [t.st_delta(d[0].uv()), t.st_delta(d[1].uv())],
            ),
            None => (DVec2::ZERO, [DVec2::ZERO; 2]),
        };
        Maps { p, texture, st, d }
    }

    /// The filtered RGBA of the map of `kind`, sampled as the GPU's sampler does; `None`
    /// where the part has none.
    fn value(&self, kind: MapKind) -> Option<DVec4> {
        let b = self.texture?.map(kind)?;
        let texture = &self.p.textures[b.texture];
        Some(b.sampler.sample(texture, self.st, self.d[0], self.d[1]))
    }

    /// A reflectivity map's linear RGB, or 1 without one (`map_rgb` in texture.glsl).
    fn rgb(&self, kind: MapKind) -> DVec3 {
        self.value(kind).map_or(DVec3::ONE, |v| v.truncate())
    }

    /// Whether the coverage map cuts the fragment out (below one half).
    fn cut_out(&self) -> bool {
        self.value(MapKind::D).is_some_and(|v| v.w < 0.5)
    }
}

/// Whether the interpolation is linear in window coordinates.
pub(crate) fn is_screen(i: Interpolation) -> bool {
    i == Interpolation::Screen
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layers::Layer;
    use crate::scene::{Object, Scene};

    /// The default camera's ray through window `(sx, sy)` of an `n` x `n` image, from the
    /// eye (0, 0, 5) looking down -z with 45 degrees: `s (a, b, -1)`, camera-relative.
    fn ray(sx: f64, sy: f64, n: f64) -> DVec3 {
        let t = 22.5f64.to_radians().tan();
        DVec3::new((2.0 * sx / n - 1.0) * t, (1.0 - 2.0 * sy / n) * t, -1.0)
    }

    /// A plane through the origin tilted 60 degrees about x, facing the camera, drawn by
    /// `shading` into a target that keeps surfaces.
    fn tilted_plane(shading: Shading, msaa: u32) -> (Prepared, Target) {
        let mut scene = Scene::default();
        scene.output.width = 16;
        scene.output.height = 16;
        scene.output.msaa = msaa;
        let mut o = Object::new("plane");
        o.rotate_degrees = [60.0, 0.0, 0.0];
        o.scale = [1.5, 1.0, 1.5];
        o.subdivisions = 3;
        o.shading = shading;
        scene.objects.push(o);
        let p = Prepared::new(&scene, None).expect("the scene prepares");
        let mut t = Target::new(16, 16, msaa, DVec3::ZERO).with_surfaces();
        draw_object(&p, &p.objects[0], 1, None, &mut t);
        (p, t)
    }

    #[test]
    fn surfaces_are_the_exact_plane_at_the_pixel_centre_in_f64() {
        let n = DVec3::new(0.0, 60f64.to_radians().cos(), 60f64.to_radians().sin());
        let eye = DVec3::new(0.0, 0.0, 5.0);
        for shading in [Shading::Flat, Shading::Gouraud, Shading::Phong] {
            for msaa in [1, 4] {
                let (p, t) = tilted_plane(shading, msaa);
                let mut covered = 0;
                for (i, s) in t.surfaces().iter().enumerate() {
                    let Some(s) = s else { continue };
                    covered += 1;
                    let (x, y) = ((i % 16) as f64 + 0.5, (i / 16) as f64 + 0.5);
                    let r = ray(x, y, 16.0);
                    let want = r * (-eye.dot(n) / r.dot(n));
                    let err = (s.position - want).length() / want.length();
                    assert!(err <= 1e-9, "{shading:?} msaa {msaa} pixel {i}: {err:e}");
                    assert!((s.normal - n).length() < 1e-12, "{shading:?}: {s:?}");
                    let material = p.objects[0].parts[0].material_id;
                    assert_eq!((s.object_id, s.material_id), (1, material));
                }
                assert!(covered > 40, "{shading:?} msaa {msaa}: {covered}");
            }
        }
    }

    #[test]
    fn ids_are_one_based_in_scene_order_and_no_layer_costs_no_surface() {
        let mut scene = Scene::default();
        scene.output.width = 12;
        scene.output.height = 6;
        let mut left = Object::new("sphere");
        left.translate = [-1.5, 0.0, 0.0];
        let mut right = Object::new("cube");
        right.translate = [1.5, 0.0, 0.0];
        right.scale = [0.5; 3];
        scene.objects = vec![left, right];
        let p = Prepared::new(&scene, None).expect("the scene prepares");
        let spec = LayerSpec {
            layers: vec![Layer::ObjectId, Layer::MaterialId],
            ..LayerSpec::default()
        };
        let (img, layers) = render_layers(&p, &spec);
        assert_eq!(img, render(&p));
        for l in [Layer::ObjectId, Layer::MaterialId] {
            let ids = layers.get(l).expect("asked for");
            let row: Vec<f64> = [0, 3, 8, 11].map(|x| ids.at(x, 3)[0]).to_vec();
            assert_eq!(row, [0.0, 1.0, 2.0, 0.0], "{}", l.name());
        }
        assert!(render_layers(&p, &LayerSpec::default()).1.is_empty());
    }
}
