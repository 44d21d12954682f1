//! What a scene needs from the GPU, derived from the scene alone.
//!
//! Every pipeline, shader path and resource sheen creates is a consequence of this: one
//! pipeline per (technique, interpolation) the objects use, each specialized on the light
//! counts per kind, whether any of its materials has `K_s > 0`, which specular model its
//! materials use, and whether any light attenuates; a depth target only where something can
//! occlude; a multisampled target only for `msaa > 1`; a float target only for EXR.

#![forbid(unsafe_code)]

use super::bindings::{
    LIGHT_UNIFORM_CAPACITY, MAX_BAKED_LIGHTS, OBJECT_UNIFORM_CAPACITY, SHADOW_FILTER_HARD,
    SHADOW_FILTER_PCF, SPECULAR_BLINN, SPECULAR_PER_OBJECT, SPECULAR_PHONG,
};
use super::layout::{DrawConstants, GpuLight, Specialization};
use crate::scene::{
    sample_counts, shapes, tiling, Interpolation, Light, Shading, ShadowFilter, SpecularModel,
};
use crate::shading::{DrawnMesh, Prepared, PreparedObject, SurfaceMaterial};
use serde::Serialize;

/// One pipeline to build.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct PipelineKey {
    pub shading: Shading,
    /// Perspective for flat (nothing is interpolated).
    pub interpolation: Interpolation,
    /// For the parts whose material samples a map.
    pub textured: bool,
    pub specialization: Specialization,
}

impl PipelineKey {
    /// The `_SHADOWED` build of this pipeline for `shadows` (the scene's filter and light
    /// count), or this one unchanged for `None`.
    pub fn with_shadows(self, shadows: Option<Shadowing>) -> (PipelineKey, bool) {
        match shadows {
            None => (self, false),
            Some(s) => {
                let mut key = self;
                key.specialization.shadow_filter = s.filter;
                key.specialization.shadowed_lights = s.lights;
                key.specialization.shadow_views_uniform = u32::from(s.views_uniform);
                key.specialization.shadow_arrays = s.arrays;
                (key, true)
            }
        }
    }
}

/// What a shadowed pipeline is specialized on: the filter and how many lights have shadows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Shadowing {
    pub filter: u32,
    pub lights: u32,
    /// Whether the views fit the uniform block (one per light sample).
    pub views_uniform: bool,
    /// Which of the two map arrays hold maps: 1 the lights', 2 the quadrature points'.
    pub arrays: u32,
}

/// The pipelines and targets a scene needs, with the reasons for what is left out.
#[derive(Clone, Debug)]
pub(crate) struct Features {
    pub pipelines: Vec<PipelineKey>,
    /// Where a light has shadows, what the shadowed builds of the pipelines are
    /// specialized on; `None` where none has (no shadow pass, map or shadowed build).
    pub shadows: Option<Shadowing>,
    pub depth: bool,
    pub left_out: Vec<String>,
}

/// The interpolation a pipeline of this technique is built with.
pub(crate) fn pipeline_interpolation(
    shading: Shading,
    interpolation: Interpolation,
) -> Interpolation {
    if shading == Shading::Flat {
        Interpolation::Perspective
    } else {
        interpolation
    }
}

fn attenuates(l: &Light) -> bool {
    match l {
        Light::Point { attenuation, .. }
        | Light::Rect { attenuation, .. }
        | Light::Tube { attenuation, .. }
        | Light::Spot { attenuation, .. } => *attenuation != [1.0, 0.0, 0.0],
        Light::Directional { .. } => false,
    }
}

const MAX_BAKED: usize = MAX_BAKED_LIGHTS as usize;

/// Every kind of map: what the generic textured pipeline samples.
const MAP_MASK_ALL: u32 = (1 << crate::scene::MAP_KINDS) - 1;

type BakedLights = ([[u32; 6]; MAX_BAKED], [[u32; 3]; MAX_BAKED]);

fn bits<const N: usize>(v: [f32; N]) -> [u32; N] {
    v.map(f32::to_bits)
}

/// The intensities and attenuation coefficients of the point and directional lights (the
/// first two groups of `p.lights`), if there are few enough of each to bake. Taken from the
/// `GpuLight`s the buffer would hold, so the constants equal the loads they replace.
fn bake_lights(p: &Prepared, point: u32, directional: u32) -> Option<BakedLights> {
    if point > MAX_BAKED_LIGHTS || directional > MAX_BAKED_LIGHTS {
        return None;
    }
    let (point, directional) = (point as usize, directional as usize);
    let mut baked = ([[0; 6]; MAX_BAKED], [[0; 3]; MAX_BAKED]);
    for (k, l) in p.lights[..point].iter().map(GpuLight::new).enumerate() {
        let [r, g, b, _] = bits(l.intensity);
        let [c, lin, q, _] = bits(l.attenuation);
        baked.0[k] = [r, g, b, c, lin, q];
    }
    for (k, l) in p.lights[point..point + directional]
        .iter()
        .map(GpuLight::new)
        .enumerate()
    {
        let [r, g, b, _] = bits(l.intensity);
        baked.1[k] = [r, g, b];
    }
    Some(baked)
}

/// The one material every object of a pipeline shares, if they do: `K_a`, `K_d`, `K_s` and
/// `n` as the push constants would carry them.
fn bake_material(materials: &[SurfaceMaterial]) -> Option<[u32; 10]> {
    let baked = |m: &SurfaceMaterial| {
        let c = DrawConstants::new(0, m, 0);
        let mut out = [0; 10];
        for (k, v) in [c.ka, c.kd, c.ks].iter().enumerate() {
            out[3 * k..3 * k + 3].copy_from_slice(&bits(*v)[..3]);
        }
        out[9] = c.params[0].to_bits();
        out
    };
    let first = baked(materials.first()?);
    materials.iter().all(|m| baked(m) == first).then_some(first)
}

/// Whether `o`'s triangles tile a plane: by construction for the built-in shapes (only the
/// plane does), by [`tiling::tiles_a_plane`] for a mesh file where the check costs less
/// than the depth target it would leave out. It takes about 0.4 us a triangle here, where
/// each 4 KiB of depth target costs about 3 us to fault in, so the check runs on at most
/// one triangle per 512 bytes of depth target (2,048 at 512x512, 64,800 at 1920x1080 with
/// MSAA 4).
fn tiles(p: &Prepared, o: &PreparedObject) -> bool {
    match o.mesh_name.as_str() {
        "plane" => true,
        name if shapes::NAMES.contains(&name) => false,
        _ => {
            let depth_bytes = u64::from(p.width) * u64::from(p.height) * u64::from(p.msaa) * 4;
            o.triangles as u64 <= depth_bytes / 512
                && match o.drawn_mesh() {
                    DrawnMesh::F64(m) => tiling::tiles_a_plane(m),
                    DrawnMesh::F32(m) => tiling::tiles_a_plane(m),
                }
        }
    }
}

/// Derives the features of `p`. With `specialize` false every pipeline is the generic one.
pub(crate) fn derive(p: &Prepared, specialize: bool) -> Features {
    // One pipeline per technique and interpolation, and again for its textured parts.
    let mut keys: Vec<(Shading, Interpolation, bool)> = p
        .objects
        .iter()
        .flat_map(|o| {
            let interpolation = pipeline_interpolation(o.shading, o.interpolation);
            o.parts
                .iter()
                .map(move |part| (o.shading, interpolation, part.texture.is_some()))
        })
        .collect();
    keys.sort();
    keys.dedup();
    let [point, directional, rect, tube, spot] = sample_counts(&p.scene_lights);
    let attenuation = p.scene_lights.iter().any(attenuates);
    let lights_uniform = p.lights.len() <= LIGHT_UNIFORM_CAPACITY as usize;
    let objects_uniform = p.objects.len() <= OBJECT_UNIFORM_CAPACITY as usize;
    let baked_lights = bake_lights(p, point, directional);
    let mut left_out = Vec::new();
    for s in Shading::ALL {
        if !keys.iter().any(|k| k.0 == s) {
            left_out.push(format!("{} pipeline: no object uses it", s.name()));
        }
    }
    if !keys.iter().any(|k| k.2) {
        left_out.push(
            "textured pipelines, texture coordinates, images and samplers: no material has a map"
                .into(),
        );
    }
    let pipelines = keys
        .iter()
        .map(|&(shading, interpolation, textured)| {
            let materials: Vec<_> = p
                .objects
                .iter()
                .filter(|o| {
                    o.shading == shading
                        && pipeline_interpolation(o.shading, o.interpolation) == interpolation
                })
                .flat_map(|o| {
                    o.parts
                        .iter()
                        .filter(|part| part.texture.is_some() == textured)
                        .map(|part| part.material)
                })
                .collect();
            let constant = materials.iter().any(|m| m.constant);
            // The kinds of map any textured part of this pipeline has.
            let maps: u32 = p
                .objects
                .iter()
                .filter(|o| {
                    o.shading == shading
                        && pipeline_interpolation(o.shading, o.interpolation) == interpolation
                })
                .flat_map(|o| o.parts.iter().filter_map(|part| part.texture.as_ref()))
                .fold(0, |m, t| m | t.mask());
            let specular = materials
                .iter()
                .any(|m| !m.constant && m.ks.max_element() > 0.0);
            let baked_material = bake_material(&materials);
            let model = if materials.iter().all(|m| m.specular == SpecularModel::Phong) {
                SPECULAR_PHONG
            } else if materials.iter().all(|m| m.specular == SpecularModel::Blinn) {
                SPECULAR_BLINN
            } else {
                SPECULAR_PER_OBJECT
            };
            let label = if textured {
                format!("{} textured", shading.name())
            } else {
                shading.name().to_string()
            };
            let specialization = if specialize {
                if !specular {
                    left_out.push(format!(
                        "{label} specular term: no material it draws has ks > 0"
                    ));
                }
                if baked_material.is_some() {
                    left_out.push(format!(
                        "{label} material loads: its objects share one material, baked in"
                    ));
                }
                Specialization {
                    specialized: 1,
                    point_lights: point,
                    directional_lights: directional,
                    rect_samples: rect,
                    tube_samples: tube,
                    specular: u32::from(specular),
                    specular_model: model,
                    attenuation: u32::from(attenuation),
                    lights_uniform: u32::from(lights_uniform),
                    objects_uniform: u32::from(objects_uniform),
                    baked_lights: u32::from(baked_lights.is_some()),
                    baked_material: u32::from(baked_material.is_some()),
                    constant_material: u32::from(constant),
                    baked_point: baked_lights.map_or([[0; 6]; MAX_BAKED], |b| b.0),
                    baked_directional: baked_lights.map_or([[0; 3]; MAX_BAKED], |b| b.1),
                    baked_material_values: baked_material.unwrap_or([0; 10]),
                    maps,
                    spot_lights: spot,
                    shadow_filter: 0,
                    shadowed_lights: 0,
                    shadow_views_uniform: 0,
                    shadow_arrays: 0,
                }
            } else {
                Specialization {
                    specialized: 0,
                    point_lights: 0,
                    directional_lights: 0,
                    rect_samples: 0,
                    tube_samples: 0,
                    specular: 1,
                    specular_model: SPECULAR_PER_OBJECT,
                    attenuation: 1,
                    lights_uniform: 0,
                    objects_uniform: 0,
                    baked_lights: 0,
                    baked_material: 0,
                    constant_material: 1,
                    baked_point: [[0; 6]; MAX_BAKED],
                    baked_directional: [[0; 3]; MAX_BAKED],
                    baked_material_values: [0; 10],
                    maps: if textured { MAP_MASK_ALL } else { 0 },
                    spot_lights: 0,
                    shadow_filter: 0,
                    shadowed_lights: 0,
                    shadow_views_uniform: 0,
                    shadow_arrays: 0,
                }
            };
            PipelineKey {
                shading,
                interpolation,
                textured,
                specialization,
            }
        })
        .collect();
    if specialize {
        if !attenuation {
            left_out.push("attenuation: every light has [1, 0, 0]".into());
        }
        if baked_lights.is_some() && point + directional > 0 {
            left_out.push(format!(
                "point and directional light intensity and attenuation loads: baked in \
                 (at most {MAX_BAKED_LIGHTS} of each kind)"
            ));
        }
        for (n, what) in [
            (point, "point-light"),
            (directional, "directional-light"),
            (rect, "rect-light"),
            (tube, "tube-light"),
            (spot, "spot-light"),
        ] {
            if n == 0 {
                left_out.push(format!("{what} loop: no such light"));
            }
        }
    }
    // Nothing can occlude when the scene has at most one object and its triangles tile a
    // plane (the built-in plane, or a mesh the check finds so): no fragment can hide
    // another. Every other mesh can overlap itself once back faces are drawn (they are not
    // culled). The generic path keeps the depth target, as it keeps everything else, so
    // comparing the two tests this rule too.
    let depth = !(specialize && p.objects.len() <= 1 && p.objects.iter().all(|o| tiles(p, o)));
    if !depth {
        left_out.push(
            "depth target: one object whose triangles tile a plane, so nothing can occlude".into(),
        );
    }
    if p.msaa == 1 {
        left_out.push("multisampled colour target and resolve: msaa = 1".into());
    }
    let shadowed = p.scene_lights.iter().filter(|l| l.shadows()).count() as u32;
    let arrays = p
        .scene_lights
        .iter()
        .filter(|l| l.shadows())
        .map(|l| match l {
            Light::Rect { .. } | Light::Tube { .. } => 2,
            _ => 1,
        })
        .fold(0, |a, b| a | b);
    let shadows = (shadowed > 0).then_some(Shadowing {
        filter: match p.shadow_settings.filter {
            ShadowFilter::Hard => SHADOW_FILTER_HARD,
            ShadowFilter::Pcf => SHADOW_FILTER_PCF,
        },
        lights: shadowed,
        views_uniform: p.lights.len() <= super::bindings::SHADOW_VIEW_UNIFORM_CAPACITY as usize,
        arrays,
    });
    if shadows.is_none() {
        left_out.push(
            "shadow maps, the shadow pass and the shadowed pipelines: no light has shadows".into(),
        );
    }
    Features {
        pipelines,
        shadows,
        depth,
        left_out,
    }
}

/// A resource as `--explain` and the report list it.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ResourceInfo {
    /// "buffer" or "image".
    pub kind: &'static str,
    /// What it holds.
    pub name: String,
    /// Its size in bytes (buffers) or "WxH FORMAT xN" (images).
    pub size: String,
}

/// JSON of a pipeline's specialization constants, by the names the shaders use.
pub(crate) fn specialization_json(s: &Specialization) -> serde_json::Value {
    if s.specialized == 0 {
        return serde_json::json!({ "specialized": false });
    }
    let mut v = serde_json::json!({
        "specialized": true,
        "point_lights": s.point_lights,
        "directional_lights": s.directional_lights,
        "rect_samples": s.rect_samples,
        "tube_samples": s.tube_samples,
        "specular": s.specular != 0,
        "specular_model": match s.specular_model { SPECULAR_PHONG => "phong", SPECULAR_BLINN => "blinn", _ => "per-object" },
        "attenuation": s.attenuation != 0,
        "lights": if s.lights_uniform != 0 { "uniform" } else { "storage" },
        "objects": if s.objects_uniform != 0 { "uniform" } else { "storage" },
        "baked_lights": s.baked_lights != 0,
        "baked_material": s.baked_material != 0,
        "constant_material": s.constant_material != 0,
    });
    if s.spot_lights != 0 {
        v["spot_lights"] = serde_json::json!(s.spot_lights);
    }
    if s.maps != 0 {
        let names: Vec<&str> = crate::scene::MapKind::ALL
            .iter()
            .filter(|k| s.maps & k.bit() != 0)
            .map(|k| k.key())
            .collect();
        v["maps"] = serde_json::json!(names);
    }
    v
}
