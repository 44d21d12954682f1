//! What both renderers draw: the scene resolved into camera-relative f64 data.
//!
//! [`Prepared`] is computed once per render, on the CPU, in f64: camera matrices, light
//! samples, meshes and per-object transforms relative to the eye. The CPU reference consumes
//! it directly; the GPU path rounds it to f32 only at upload, or, where only the GPU will
//! read the scene ([`Prepared::drawn`]), stores the meshes rounded to f32 when they are
//! resolved, which is what the upload would have made of them.

#![forbid(unsafe_code)]

pub mod bvh;
pub mod convex;
pub mod lighting;
pub mod sampler;
pub mod shadow_maps;
pub mod shadow_views;
pub mod visibility;

pub use lighting::SurfaceMaterial;
pub use sampler::Sampler;

use crate::scene::{
    expand_lights, Camera, CameraFrame, Encoding, Filter, Interpolation, Light, LightSample,
    LoadedMesh, MapKind, Materials, Point, RenderMesh, Scene, Shading, Texture, TextureKind, Wrap,
    MAP_KINDS,
};
use crate::{Error, Result};
use glam::{DMat3, DMat4, DQuat, DVec2, DVec3, EulerRot, Vec3};
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;

/// Consecutive triangles (and the polygons they fan) of one object under one material:
/// one draw on the GPU.
#[derive(Clone, Debug, PartialEq)]
pub struct Part {
    /// Triangle indices into the mesh.
    pub triangles: std::ops::Range<u32>,
    /// Polygon indices into the mesh.
    pub polygons: std::ops::Range<u32>,
    /// Their material.
    pub material: SurfaceMaterial,
    /// The material's 1-based id in the scene ([`crate::layers::IdTable`]).
    pub material_id: u32,
    /// The material's name: the MTL name, or `"NAME.material"` for the object's own.
    pub material_name: String,
    /// Its maps, if it has any.
    pub texture: Option<TextureBinding>,
}

/// One map of a part: which of the scene's textures, and how it is sampled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MapBinding {
    /// An index into [`Prepared::textures`].
    pub texture: usize,
    /// How it is sampled.
    pub sampler: Sampler,
}

/// A part's maps, by [`MapKind`], and the transform of the mesh's texture coordinates they
/// are sampled at (the MTL options of its `map_Kd`, else of its first map).
#[derive(Clone, Debug, PartialEq)]
pub struct TextureBinding {
    /// Each kind's map, where the part has one.
    pub maps: [Option<MapBinding>; MAP_KINDS],
    /// `-s`: the coordinates' scale.
    pub scale: DVec2,
    /// `-o`: their offset.
    pub offset: DVec2,
}

impl TextureBinding {
    /// The map of `kind`, if the part has one.
    pub fn map(&self, kind: MapKind) -> Option<&MapBinding> {
        self.maps[kind as usize].as_ref()
    }

    /// Which kinds it has, as [`MapKind::bit`]s.
    pub fn mask(&self) -> u32 {
        MapKind::ALL
            .iter()
            .filter(|k| self.map(**k).is_some())
            .map(|k| k.bit())
            .sum()
    }

    /// The normalized coordinates `(s, t)` the map is sampled at for the mesh's `uv`: scaled
    /// and offset, then turned so that `t = 0` is the image's top row, as Vulkan samples
    /// it (OBJ's `v` runs up). Mirror: `map_st` in texture.glsl.
    pub fn st(&self, uv: DVec2) -> DVec2 {
        let m = uv * self.scale + self.offset;
        DVec2::new(m.x, 1.0 - m.y)
    }

    /// The derivative of [`TextureBinding::st`] along `d_uv`.
    pub fn st_delta(&self, d_uv: DVec2) -> DVec2 {
        let m = d_uv * self.scale;
        DVec2::new(m.x, -m.y)
    }
}

/// One object ready to draw.
#[derive(Clone, Debug)]
pub struct PreparedObject {
    /// Its triangles, object space (shared between frames of a batch); empty once
    /// released ([`Prepared::release_meshes`]), and in a scene resolved only for the GPU
    /// ([`Prepared::drawn`]).
    pub mesh: Arc<RenderMesh>,
    /// Its triangles in f32, in a scene resolved only for the GPU; empty otherwise, and
    /// once released.
    pub drawn: Arc<RenderMesh<Vec3>>,
    /// How many triangles its mesh has, kept when the mesh is released.
    pub triangles: usize,
    /// The scene's `mesh` value: a built-in shape's name or a file path.
    pub mesh_name: String,
    /// Object space to world space, in f64.
    pub world: DMat4,
    /// Object space to camera-relative world space.
    pub model: DMat4,
    /// Inverse transpose of the model's 3x3 part, for normals.
    pub normal_matrix: DMat3,
    /// The object's own reflectivities (`[object.material]`).
    pub material: SurfaceMaterial,
    /// Its triangles by material, in order, covering the mesh: one part under `material`
    /// unless the mesh file's faces have materials of their own.
    pub parts: Vec<Part>,
    /// Technique.
    pub shading: Shading,
    /// Interpolation of vertex outputs.
    pub interpolation: Interpolation,
    /// Whether it blocks lights with shadows.
    pub cast_shadows: bool,
    /// Whether lights with shadows can be blocked from it.
    pub receive_shadows: bool,
    /// The box of its mesh, object space (what shadow maps are fitted to); kept when the
    /// mesh is released.
    pub bounds: bvh::Aabb,
}

/// An object's mesh as the GPU reads it ([`PreparedObject::drawn_mesh`]).
pub enum DrawnMesh<'a> {
    /// The f64 mesh, rounded as it is uploaded.
    F64(&'a RenderMesh),
    /// The f32 mesh of a scene resolved for the GPU alone.
    F32(&'a RenderMesh<Vec3>),
}

impl PreparedObject {
    /// The mesh the GPU draws: the f32 one where the scene was resolved for the GPU alone
    /// ([`Prepared::drawn`]), else the f64 one.
    pub fn drawn_mesh(&self) -> DrawnMesh<'_> {
        if self.drawn.triangles.is_empty() {
            DrawnMesh::F64(&self.mesh)
        } else {
            DrawnMesh::F32(&self.drawn)
        }
    }
}

/// A scene resolved for rendering.
#[derive(Clone, Debug)]
pub struct Prepared {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Samples per pixel.
    pub msaa: u32,
    /// Background, linear RGB.
    pub background: DVec3,
    /// 8-bit encoding.
    pub encoding: Encoding,
    /// Camera matrices.
    pub camera: CameraFrame,
    /// `I_a`.
    pub ambient: DVec3,
    /// Every light as point or directional samples, camera-relative.
    pub lights: Vec<LightSample>,
    /// Objects in scene order.
    pub objects: Vec<PreparedObject>,
    /// The colour maps the parts sample, each image once however many parts share it.
    pub textures: Vec<Arc<Texture>>,
    /// The scene's lights, kept to re-expand them when the camera moves.
    pub scene_lights: Vec<Light>,
    /// How the GPU's shadow maps are made (`[shadows]`).
    pub shadow_settings: crate::scene::Shadows,
    /// What loading the meshes let through (a missing MTL library, an unknown material):
    /// one line each, for the user to hear.
    pub warnings: Vec<String>,
    /// What loading changed or ignored (clamped MTL values, keys outside the model).
    pub notes: Vec<String>,
    /// Milliseconds spent loading and resolving the meshes.
    pub load_ms: f64,
    /// The files the meshes were read from (mesh files and their MTL libraries, missing
    /// ones too); the maps are the textures' paths. What a cache of this must watch.
    pub sources: Vec<std::path::PathBuf>,
}

impl Prepared {
    /// Resolves `scene` (loading its meshes); `shading` overrides every object's technique.
    pub fn new(scene: &Scene, shading: Option<Shading>) -> Result<Self> {
        Self::resolve(scene, shading, |o, mesh| o.mesh = Arc::new(mesh))
    }

    /// [`Prepared::new`] for the GPU alone: the meshes are stored in f32
    /// ([`PreparedObject::drawn`]), as the GPU reads them, and the f64 ones are never made.
    /// At 10M triangles that is 171 MiB less at the peak of resolving. The CPU reference has
    /// nothing to draw from it, as after [`Prepared::release_meshes`].
    pub fn drawn(scene: &Scene, shading: Option<Shading>) -> Result<Self> {
        Self::resolve(scene, shading, |o, mesh| o.drawn = Arc::new(mesh))
    }

    /// Resolves `scene` with its meshes stored as `P`, each given to its object by `place`.
    fn resolve<P: Point>(
        scene: &Scene,
        shading: Option<Shading>,
        place: impl Fn(&mut PreparedObject, RenderMesh<P>),
    ) -> Result<Self> {
        let t = std::time::Instant::now();
        scene.validate()?;
        let camera = CameraFrame::new(&scene.camera, scene.output.width, scene.output.height);
        let meshes: Vec<LoadedMesh<P>> = scene.load_meshes_as()?;
        let mut warnings = Vec::new();
        let mut notes = Vec::new();
        // Material ids in order of first use: an object's own material once per object, an
        // MTL material once per mesh file and name (`crate::layers::IdTable`).
        let mut material_ids: std::collections::HashMap<(Option<usize>, String, String), u32> =
            std::collections::HashMap::new();
        let mut textures = Textures::default();
        let mut sources = Vec::new();
        let objects = scene
            .objects
            .iter()
            .zip(meshes)
            .enumerate()
            .map(|(index, (o, loaded))| {
                warnings.extend(loaded.warnings);
                notes.extend(loaded.notes);
                sources.extend(loaded.files);
                let mut mesh = loaded.mesh;
                let world = model_matrix(o.translate, o.rotate_degrees, o.scale, DVec3::ZERO);
                let model = relative_to(world, camera.eye);
                let material = SurfaceMaterial::from(&o.material);
                let parts = mesh
                    .material_runs()
                    .into_iter()
                    .filter(|r| !r.triangles.is_empty() || mesh.runs.is_empty())
                    .map(|r| -> Result<Part> {
                        let (key, name) = match r.material {
                            Some(i) => {
                                let name = mesh.materials[i as usize].name.clone();
                                ((None, o.mesh.clone(), name.clone()), name)
                            }
                            None => {
                                let name = format!("{}.material", o.display_name());
                                ((Some(index), String::new(), String::new()), name)
                            }
                        };
                        let next = material_ids.len() as u32 + 1;
                        let material_id = *material_ids.entry(key).or_insert(next);
                        let texture = textures.bind(
                            scene,
                            index,
                            o,
                            shading.unwrap_or(o.shading),
                            r.material.map(|i| &mesh.materials[i as usize]),
                            !mesh.uvs.is_empty(),
                            &mut warnings,
                            &mut notes,
                        )?;
                        Ok(Part {
                            triangles: r.triangles,
                            polygons: r.polygons,
                            material: match r.material {
                                Some(i) => SurfaceMaterial::from_file(
                                    &mesh.materials[i as usize],
                                    &o.material,
                                ),
                                None => material,
                            },
                            material_id,
                            material_name: name,
                            texture,
                        })
                    })
                    .collect::<Result<Vec<Part>>>()?;
                // Tangents only where a normal map turns normals by them.
                if parts.iter().any(|p| {
                    p.texture
                        .as_ref()
                        .is_some_and(|t| t.map(MapKind::Normal).is_some())
                }) {
                    mesh.tangents = mesh.tangents_from_uvs();
                }
                let mut object = PreparedObject {
                    // From the positions as the GPU reads them, so that the f64 and f32
                    // resolutions of a scene fit their shadow maps alike to the bit.
                    bounds: bvh::Aabb::of(
                        mesh.positions
                            .iter()
                            .map(|p| glam::Vec3::from(p.to_f32()).as_dvec3()),
                    ),
                    triangles: mesh.triangle_count(),
                    mesh: Arc::default(),
                    drawn: Arc::default(),
                    mesh_name: o.mesh.clone(),
                    world,
                    normal_matrix: DMat3::from_mat4(model).inverse().transpose(),
                    model,
                    material,
                    parts,
                    shading: shading.unwrap_or(o.shading),
                    interpolation: o.interpolation,
                    cast_shadows: o.cast_shadows,
                    receive_shadows: o.receive_shadows,
                };
                place(&mut object, mesh);
                Ok(object)
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Prepared {
            width: scene.output.width,
            height: scene.output.height,
            msaa: scene.output.msaa,
            background: scene.output.background.into(),
            encoding: scene.output.encoding,
            lights: expand_lights(&scene.lights, camera.eye),
            ambient: scene.ambient.intensity.into(),
            camera,
            objects,
            textures: textures.into_loaded(),
            scene_lights: scene.lights.clone(),
            shadow_settings: scene.shadows.unwrap_or_default(),
            warnings: {
                warnings.extend(shadow_notes(scene));
                warnings
            },
            notes,
            load_ms: t.elapsed().as_secs_f64() * 1e3,
            sources,
        })
    }

    /// Moves the camera: recomputes everything that is relative to the eye (camera
    /// matrices, light samples, object transforms); meshes are kept.
    pub fn set_camera(&mut self, camera: &Camera) {
        self.camera = CameraFrame::new(camera, self.width, self.height);
        self.lights = expand_lights(&self.scene_lights, self.camera.eye);
        for o in &mut self.objects {
            o.model = relative_to(o.world, self.camera.eye);
        }
    }

    /// Triangles drawn in all.
    pub fn triangle_count(&self) -> usize {
        self.objects.iter().map(|o| o.triangles).sum()
    }

    /// Lets the meshes go once a GPU scene is prepared from them, where nothing else holds
    /// them: its frames read only the camera, lights, transforms and materials, and the f64
    /// mesh of a 500k-triangle sphere is 32 MiB, resident beneath every frame. Each object
    /// is left an empty mesh, so the CPU paths have nothing to draw from this `Prepared`
    /// after it; `triangle_count` is kept. The freed pages go back to the kernel where the
    /// meshes were loaded on the main thread, as `sheen` loads them (see
    /// [`crate::gpu::host::release_freed_heap`]).
    pub fn release_meshes(&mut self) {
        for o in &mut self.objects {
            o.mesh = Arc::default();
            o.drawn = Arc::default();
        }
        crate::gpu::host::release_freed_heap();
    }
}

/// What a scene's shadows do not do that a user may expect them to, said beside the render
/// (not an error): a light with shadows and no intensity (nothing to block), and shadows
/// nothing can cast.
fn shadow_notes(scene: &Scene) -> Vec<String> {
    let mut notes = Vec::new();
    for (i, l) in scene.lights.iter().enumerate() {
        if l.shadows() && l.intensity() == [0.0; 3] {
            notes.push(format!(
                "light[{i}].shadows: the light has zero intensity, so its shadows change nothing"
            ));
        }
    }
    if scene.lights.iter().any(Light::shadows) && !scene.objects.iter().any(|o| o.cast_shadows) {
        notes.push("shadows: no object has cast_shadows = true, so nothing is shadowed".into());
    }
    notes
}

/// The scene's textures as its parts bind them: each file read once for each way it is
/// read (a colour or data).
#[derive(Default)]
pub(crate) struct Textures {
    /// Level 0 of each, until [`Textures::into_loaded`] makes the chains trilinear
    /// sampling reads.
    loaded: Vec<Texture>,
    /// Whether a trilinear binding samples each: only those need a mip chain.
    trilinear: Vec<bool>,
    /// Each file's index in `loaded`, or why it could not be read.
    by_path: HashMap<(PathBuf, bool), std::result::Result<usize, String>>,
}

/// One map a material names, before it is read.
struct MapSource {
    kind: MapKind,
    path: PathBuf,
    scale: [f64; 2],
    offset: [f64; 2],
    wrap: Wrap,
    /// What names it, for messages: `object[i].material.kd_texture: FILE` or
    /// `object[i] (MESH): material "M": map_Kd FILE`.
    what: String,
}

impl Textures {
    /// The maps of a part of object `index` (`o`, drawn with `shading`) under `file` (an
    /// MTL material) or, for `None`, the object's own material. A map that cannot be used
    /// — an unreadable image, or a mesh without texture coordinates — is an error for the
    /// scene's keys and for an MTL material under `materials = "file"`; under `"auto"`,
    /// MTL's rule for a missing library, a warning, and the part is drawn without it. A
    /// map that needs the model per fragment (`map_Ns`, normal maps) is left out of a flat
    /// or Gouraud part, with a note.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn bind(
        &mut self,
        scene: &Scene,
        index: usize,
        o: &crate::scene::Object,
        shading: Shading,
        file: Option<&crate::scene::FileMaterial>,
        has_uvs: bool,
        warnings: &mut Vec<String>,
        notes: &mut Vec<String>,
    ) -> Result<Option<TextureBinding>> {
        let sources: Vec<MapSource> = match file {
            Some(m) => MapKind::ALL
                .iter()
                .filter_map(|&kind| {
                    let map = m.maps[kind as usize].as_ref()?;
                    Some(MapSource {
                        kind,
                        path: map.path.clone(),
                        scale: map.scale,
                        offset: map.offset,
                        wrap: if map.clamp {
                            Wrap::Clamp
                        } else {
                            o.material.texture_wrap
                        },
                        what: format!(
                            "object[{index}] ({}): material {:?}: {} {}",
                            o.mesh,
                            m.name,
                            kind.key(),
                            map.path.display()
                        ),
                    })
                })
                .collect(),
            None => o
                .material
                .maps()
                .iter()
                .filter_map(|&(kind, t)| {
                    let path = scene.base_dir.join(t?);
                    let key = match kind {
                        MapKind::Kd => "kd_texture",
                        MapKind::Ks => "ks_texture",
                        _ => "normal_texture",
                    };
                    Some(MapSource {
                        kind,
                        what: format!("object[{index}].material.{key}: {}", path.display()),
                        path,
                        scale: [1.0, 1.0],
                        offset: [0.0, 0.0],
                        wrap: o.material.texture_wrap,
                    })
                })
                .collect(),
        };
        let strict = file.is_none() || o.materials == Materials::File;
        let mut out = TextureBinding {
            maps: [None; MAP_KINDS],
            scale: DVec2::ONE,
            offset: DVec2::ZERO,
        };
        let mut transform: Option<([f64; 2], [f64; 2])> = None;
        for source in &sources {
            let refuse = |message: String, warnings: &mut Vec<String>| {
                if strict {
                    Err(Error::scene(
                        scene.file.clone(),
                        format!("{}: {message}", source.what),
                    ))
                } else {
                    warnings.push(format!("{}: {message}; drawn without it", source.what));
                    Ok(())
                }
            };
            if !has_uvs {
                refuse(
                    format!(
                        "{} has no texture coordinates (vt in OBJ, u v in PLY)",
                        o.mesh
                    ),
                    warnings,
                )?;
                continue;
            }
            if source.kind.per_fragment_only() && shading != Shading::Phong {
                notes.push(format!(
                    "{}: left out: it needs the model per fragment (phong), not {}",
                    source.what,
                    shading.name()
                ));
                continue;
            }
            let key = (source.path.clone(), source.kind.is_color());
            let loaded = self.by_path.entry(key).or_insert_with(|| {
                let kind = if source.kind.is_color() {
                    TextureKind::Color
                } else {
                    TextureKind::Data
                };
                let mut t = Texture::load(&source.path, kind)?;
                if source.kind == MapKind::D {
                    t = t.with_coverage_in_alpha();
                }
                self.loaded.push(t);
                self.trilinear.push(false);
                Ok(self.loaded.len() - 1)
            });
            match loaded.clone() {
                Ok(texture) => {
                    self.trilinear[texture] |= o.material.texture_filter == Filter::Trilinear;
                    out.maps[source.kind as usize] = Some(MapBinding {
                        texture,
                        sampler: Sampler {
                            wrap: source.wrap,
                            filter: o.material.texture_filter,
                            lod_bias: 0.0,
                            max_anisotropy: o.material.texture_anisotropy,
                        },
                    });
                    // One transform for all of a part's maps: map_Kd's, else the first's.
                    let this = (source.scale, source.offset);
                    match transform {
                        None => transform = Some(this),
                        Some(t) if t != this && source.kind == MapKind::Kd => {
                            transform = Some(this);
                        }
                        _ => {}
                    }
                }
                Err(message) => refuse(message, warnings)?,
            }
        }
        let Some((scale, offset)) = transform else {
            return Ok(None);
        };
        if sources
            .iter()
            .any(|s| out.maps[s.kind as usize].is_some() && (s.scale, s.offset) != (scale, offset))
        {
            notes.push(format!(
                "object[{index}]: the maps' -s and -o differ; all are sampled with map_Kd's \
                 (or the first map's): -s {scale:?} -o {offset:?}"
            ));
        }
        out.scale = scale.into();
        out.offset = offset.into();
        Ok(Some(out))
    }

    /// The textures read, in the order bindings index them, each with its mip chain where
    /// a trilinear binding samples it (nearest and bilinear read level 0 alone).
    pub(crate) fn into_loaded(self) -> Vec<Arc<Texture>> {
        self.loaded
            .into_iter()
            .zip(self.trilinear)
            .map(|(t, chain)| Arc::new(if chain { t.with_mips() } else { t }))
            .collect()
    }
}

/// `world` with the eye moved to the origin. Only the translation changes, so the rotation
/// and scale keep every bit and the translation is one f64 subtraction.
fn relative_to(world: DMat4, eye: DVec3) -> DMat4 {
    let mut m = world;
    m.w_axis = (world.w_axis.truncate() - eye).extend(1.0);
    m
}

/// `T(translate - eye) * Rz * Ry * Rx * S`: scale first, rotations about X then Y then Z,
/// translation last, all composed in f64 relative to the eye.
pub fn model_matrix(
    translate: [f64; 3],
    rotate_degrees: [f64; 3],
    scale: [f64; 3],
    eye: DVec3,
) -> DMat4 {
    let [rx, ry, rz] = rotate_degrees.map(f64::to_radians);
    let rotation = DQuat::from_euler(EulerRot::ZYX, rz, ry, rx);
    DMat4::from_scale_rotation_translation(scale.into(), rotation, DVec3::from(translate) - eye)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotations_apply_x_then_y_then_z() {
        let m = model_matrix([0.0; 3], [90.0, 90.0, 0.0], [1.0; 3], DVec3::ZERO);
        // +y rotated 90 about X is +z; +z rotated 90 about Y is +x.
        let p = m.transform_point3(DVec3::Y);
        assert!((p - DVec3::X).length() < 1e-12, "{p:?}");
    }

    #[test]
    fn translation_is_relative_to_the_eye() {
        let m = model_matrix(
            [1e6, 0.0, 0.0],
            [0.0; 3],
            [2.0; 3],
            DVec3::new(1e6, 0.0, 5.0),
        );
        assert_eq!(m.transform_point3(DVec3::X), DVec3::new(2.0, 0.0, -5.0));
    }
}
