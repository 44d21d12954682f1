//! GPU-visible structs, laid out as `shaders/include/interface.glsl` declares them.
//!
//! Built from vec4s and mat4s only, so std140 and std430 agree with `#[repr(C)]`.

use super::bindings::{
    LIGHT_DIRECTIONAL, LIGHT_PANEL, LIGHT_POINT, LIGHT_SPOT, SPECULAR_BLINN, SPECULAR_PHONG,
};
use crate::scene::{LightSample, SampleKind, SpecularModel};
use crate::shading::{Prepared, PreparedObject, SurfaceMaterial, TextureBinding};
use bytemuck::{Pod, Zeroable};
use glam::{DMat4, DVec3};

/// `v` rounded to `f32`, with `w`: the one rounding every f64 scene value gets on its way to
/// the GPU (buffers, push constants and baked specialization constants alike).
pub(crate) fn v4(v: DVec3, w: f32) -> [f32; 4] {
    [v.x as f32, v.y as f32, v.z as f32, w]
}

/// The `Frame` uniform block.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub(crate) struct FrameUniforms {
    pub view_proj: [[f32; 4]; 4],
    pub ambient: [f32; 4],
    pub view_dir: [f32; 4],
    pub counts: [u32; 4],
}
const _: () = assert!(std::mem::size_of::<FrameUniforms>() == 112);

impl FrameUniforms {
    /// The frame block of `p`: the camera relative to the eye, the ambient term, the
    /// orthographic view direction (w = 1) or none (w = 0), and the light count.
    pub fn new(p: &Prepared) -> Self {
        FrameUniforms {
            view_proj: p.camera.view_proj.as_mat4().to_cols_array_2d(),
            ambient: v4(p.ambient, 0.0),
            view_dir: match p.camera.ortho_view_dir {
                Some(v) => v4(v, 1.0),
                None => [0.0; 4],
            },
            counts: [p.lights.len() as u32, 0, 0, 0],
        }
    }
}

/// What the `Frame` block holds after [`FrameUniforms`] in a scene with output layers
/// (`#ifdef LAYER_OUTPUTS` in interface.glsl): a scene without layers has a buffer without it.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub(crate) struct FrameLayers {
    pub eye: [f32; 4],
    pub forward: [f32; 4],
    pub view: [[f32; 4]; 4],
}
const _: () = assert!(std::mem::size_of::<FrameLayers>() == 96);

impl FrameLayers {
    /// The camera of `p` as the layers convert positions and normals with it.
    pub fn new(p: &Prepared) -> Self {
        FrameLayers {
            eye: v4(p.camera.eye, 1.0),
            forward: v4(p.camera.forward(), 0.0),
            view: DMat4::from_mat3(p.camera.view).as_mat4().to_cols_array_2d(),
        }
    }
}

/// One element of the `Lights` buffer.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub(crate) struct GpuLight {
    pub position: [f32; 4],
    pub intensity: [f32; 4],
    pub attenuation: [f32; 4],
    pub panel: [f32; 4],
}
const _: () = assert!(std::mem::size_of::<GpuLight>() == 64);

impl GpuLight {
    /// The sample as the shaders read it. A rect sample's panel normal and a spot's axis
    /// share `panel.xyz`; a spot's cone is in `panel.w` (`cos outer`) and `intensity.w`
    /// (its scale); `attenuation.w` is a light with shadows' slot plus one, 0 without.
    pub fn new(l: &LightSample) -> Self {
        let kind = match (l.kind, l.panel_normal, l.cone) {
            (SampleKind::Directional, _, _) => LIGHT_DIRECTIONAL,
            (SampleKind::Point, Some(_), _) => LIGHT_PANEL,
            (SampleKind::Point, None, Some(_)) => LIGHT_SPOT,
            (SampleKind::Point, None, None) => LIGHT_POINT,
        };
        let (panel, scale) = match (l.panel_normal, l.cone) {
            (Some(n), _) => (v4(n, 1.0), 0.0),
            (None, Some(c)) => (v4(c.axis, c.cos_outer as f32), c.scale as f32),
            (None, None) => ([0.0; 4], 0.0),
        };
        // A sample of a light with shadows carries its shadow slot + 1 (shadows.glsl).
        let slot = l.shadow.map_or(0.0, |s| (s + 1) as f32);
        GpuLight {
            position: v4(l.position, kind as f32),
            intensity: v4(l.intensity, scale),
            attenuation: v4(l.attenuation, slot),
            panel,
        }
    }
}

/// Bytes of the `LightsUniform` block; the light buffer is never smaller.
pub(crate) const LIGHT_UNIFORM_BYTES: u64 =
    super::bindings::LIGHT_UNIFORM_CAPACITY as u64 * std::mem::size_of::<GpuLight>() as u64;

/// One element of the `Objects` buffer.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub(crate) struct GpuObject {
    pub model: [[f32; 4]; 4],
    pub normal_matrix: [[f32; 4]; 4],
}
const _: () = assert!(std::mem::size_of::<GpuObject>() == 128);

impl GpuObject {
    /// The eye-relative model matrix and the normal matrix of `o`.
    pub fn new(o: &PreparedObject) -> Self {
        GpuObject {
            model: o.model.as_mat4().to_cols_array_2d(),
            normal_matrix: DMat4::from_mat3(o.normal_matrix)
                .as_mat4()
                .to_cols_array_2d(),
        }
    }
}

/// Bytes of the `ObjectsUniform` block; the object buffer is never smaller.
pub(crate) const OBJECT_UNIFORM_BYTES: u64 =
    super::bindings::OBJECT_UNIFORM_CAPACITY as u64 * std::mem::size_of::<GpuObject>() as u64;

/// The `Push` block of one draw: the object's index and its material.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub(crate) struct DrawConstants {
    pub object_index: u32,
    /// Read only by the layer and shadowed shaders (`material_id` in interface.glsl's
    /// `Push`).
    pub material_id: u32,
    /// 1 where lights with shadows can be blocked from the object (`receive_shadows`),
    /// read by the shadowed shaders.
    pub receive_shadows: u32,
    pub _pad: u32,
    pub ka: [f32; 4],
    pub kd: [f32; 4],
    pub ks: [f32; 4],
    pub params: [f32; 4],
    /// Read only by textured pipelines (`uv_transform` in interface.glsl): the map's `-s`
    /// scale in xy and `-o` offset in zw.
    pub uv_transform: [f32; 4],
}
// 96 bytes: inside the 128 every device guarantees for push constants.
const _: () = assert!(std::mem::size_of::<DrawConstants>() == 96);
const _: () = assert!(
    std::mem::offset_of!(DrawConstants, uv_transform)
        == super::bindings::PUSH_UV_TRANSFORM_OFFSET as usize
);

impl DrawConstants {
    /// The push constants of the draw of object `object_index`, made of `m`, whose id is
    /// `material_id`.
    pub fn new(object_index: u32, m: &SurfaceMaterial, material_id: u32) -> Self {
        DrawConstants {
            object_index,
            material_id,
            receive_shadows: 1,
            _pad: 0,
            ka: v4(m.ka, 0.0),
            kd: v4(m.kd, 0.0),
            ks: v4(m.ks, 0.0),
            params: [
                m.shininess as f32,
                match m.specular {
                    SpecularModel::Phong => SPECULAR_PHONG,
                    SpecularModel::Blinn => SPECULAR_BLINN,
                } as f32,
                if m.constant { 1.0 } else { 0.0 },
                0.0,
            ],
            uv_transform: [1.0, 1.0, 0.0, 0.0],
        }
    }

    /// With whether the object receives shadows.
    pub fn with_receive_shadows(mut self, receives: bool) -> Self {
        self.receive_shadows = u32::from(receives);
        self
    }

    /// With the mask of `texture`'s maps and the transform of its coordinates, where the
    /// part has maps.
    pub fn with_texture(mut self, texture: Option<&TextureBinding>) -> Self {
        if let Some(t) = texture {
            self.params[3] = t.mask() as f32;
            self.uv_transform = [
                t.scale.x as f32,
                t.scale.y as f32,
                t.offset.x as f32,
                t.offset.y as f32,
            ];
        }
        self
    }
}

/// Vertex of the Gouraud and Phong pipelines.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub(crate) struct SmoothVertex {
    pub position: [f32; 3],
    pub normal: [f32; 3],
}
const _: () = assert!(std::mem::size_of::<SmoothVertex>() == 24);

/// Vertex of the flat pipeline: each corner carries its polygon's centroid and normal.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub(crate) struct FlatVertex {
    pub position: [f32; 3],
    pub centroid: [f32; 3],
    pub normal: [f32; 3],
}
const _: () = assert!(std::mem::size_of::<FlatVertex>() == 36);

/// Specialization constants, by name; map entries are built with `offset_of!` (booleans are
/// VkBool32, four bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq, Eq)]
pub(crate) struct Specialization {
    /// 0: the generic pipeline. Not a constant: it picks the `_GENERIC` or `_SPECIALIZED`
    /// build of the shaders, where `SPECIALIZED` is fixed (interface.glsl).
    pub specialized: u32,
    /// `POINT_LIGHTS`.
    pub point_lights: u32,
    /// `DIRECTIONAL_LIGHTS`.
    pub directional_lights: u32,
    /// `RECT_SAMPLES`.
    pub rect_samples: u32,
    /// `TUBE_SAMPLES`.
    pub tube_samples: u32,
    /// `HAS_SPECULAR`.
    pub specular: u32,
    /// `SPECULAR_MODEL`.
    pub specular_model: u32,
    /// `HAS_ATTENUATION`.
    pub attenuation: u32,
    /// `LIGHTS_UNIFORM`.
    pub lights_uniform: u32,
    /// `OBJECTS_UNIFORM`.
    pub objects_uniform: u32,
    /// `BAKED_LIGHTS`.
    pub baked_lights: u32,
    /// `BAKED_MATERIAL`.
    pub baked_material: u32,
    /// `HAS_CONSTANT_MATERIAL`.
    pub constant_material: u32,
    /// `POINTk_IR ..= POINTk_KQ`, as `f32` bits (so that keys compare exactly).
    pub baked_point: [[u32; 6]; MAX_BAKED],
    /// `DIRECTIONALk_IR ..= DIRECTIONALk_IB`, as `f32` bits.
    pub baked_directional: [[u32; 3]; MAX_BAKED],
    /// `MATERIAL_KA_R ..= MATERIAL_N`, as `f32` bits.
    pub baked_material_values: [u32; 10],
    /// `MAPS`: the map kinds any part of a textured pipeline has (texture.glsl).
    pub maps: u32,
    /// `SPOT_LIGHTS`.
    pub spot_lights: u32,
    /// `SHADOW_FILTER` (shadowed builds).
    pub shadow_filter: u32,
    /// `SHADOWED_LIGHTS` (shadowed builds).
    pub shadowed_lights: u32,
    /// `SHADOW_VIEWS_UNIFORM` (shadowed builds).
    pub shadow_views_uniform: u32,
    /// `SHADOW_ARRAYS` (shadowed builds): 1 if a point, directional or spot light has
    /// shadows, plus 2 if a rect or tube has, so a tap fetches from the one array there is.
    pub shadow_arrays: u32,
}

const MAX_BAKED: usize = super::bindings::MAX_BAKED_LIGHTS as usize;
