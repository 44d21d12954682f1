// Constants shared by the Rust GPU layer and the GLSL shaders. `build.rs` includes this file
// and hands every entry of `SHADER_DEFINES` to glslang as a macro, so each number is written
// once.

/// Descriptor binding of the per-frame uniform block (camera, ambient, light count).
pub const BINDING_FRAME: u32 = 0;
/// Descriptor binding of the light-sample storage buffer.
pub const BINDING_LIGHTS: u32 = 1;
/// Descriptor binding of the per-object storage buffer (transforms).
pub const BINDING_OBJECTS: u32 = 2;
/// Descriptor binding of the same light samples as a uniform block, read by specialized
/// pipelines when they fit: lavapipe loads uniforms far faster than storage buffers.
pub const BINDING_LIGHTS_UNIFORM: u32 = 3;
/// Light samples the uniform block holds: 256 x 64 bytes, the 16 KiB every Vulkan device
/// guarantees for `maxUniformBufferRange`.
pub const LIGHT_UNIFORM_CAPACITY: u32 = 256;
/// Descriptor binding of the same objects as a uniform block, read (per vertex) by
/// specialized pipelines when they fit.
pub const BINDING_OBJECTS_UNIFORM: u32 = 4;
/// Objects the uniform block holds: 128 x 128 bytes, the guaranteed 16 KiB.
pub const OBJECT_UNIFORM_CAPACITY: u32 = 128;

// Specialization constant 0 is unused: whether a pipeline is specialized at all is chosen at
// build time instead (build.rs compiles every shader as `_SPECIALIZED` and `_GENERIC`), so
// that neither module carries the other's code for the driver to compile and throw away.
/// Specialization constant: point lights (first group of the light buffer).
pub const SPEC_POINT_LIGHTS: u32 = 1;
/// Specialization constant: directional lights (second group).
pub const SPEC_DIRECTIONAL_LIGHTS: u32 = 2;
/// Specialization constant: rect quadrature points (third group).
pub const SPEC_RECT_SAMPLES: u32 = 3;
/// Specialization constant: tube quadrature points (fourth group).
pub const SPEC_TUBE_SAMPLES: u32 = 4;
/// Specialization constant: 1 if any material drawn by the pipeline has `K_s > 0`.
pub const SPEC_SPECULAR: u32 = 5;
/// Specialization constant: `SPECULAR_PHONG` or `SPECULAR_BLINN` when every material of
/// the pipeline uses it, `SPECULAR_PER_OBJECT` otherwise.
pub const SPEC_SPECULAR_MODEL: u32 = 6;
/// Specialization constant: 1 if any light's attenuation differs from `[1, 0, 0]`.
pub const SPEC_ATTENUATION: u32 = 7;
/// Specialization constant: 1 if the light samples are read from the uniform block (at most
/// `LIGHT_UNIFORM_CAPACITY` of them), 0 for the storage buffer.
pub const SPEC_LIGHTS_UNIFORM: u32 = 8;
/// Specialization constant: 1 if the intensities and attenuation coefficients of the point
/// and directional lights are the `BAKED_*` constants below (at most `MAX_BAKED_LIGHTS` of
/// each kind) rather than loaded per fragment.
pub const SPEC_BAKED_LIGHTS: u32 = 9;
/// Specialization constant: 1 if every object the pipeline draws has one material, baked as
/// constants.
pub const SPEC_BAKED_MATERIAL: u32 = 10;
/// Specialization constant: 1 if the objects are read from their uniform block (at most
/// `OBJECT_UNIFORM_CAPACITY` of them), 0 for the storage buffer.
pub const SPEC_OBJECTS_UNIFORM: u32 = 11;
/// Specialization constant: 1 if any material drawn by the pipeline is a constant colour
/// (MTL `illum 0`), read from the push constants; 0 folds the test away.
pub const SPEC_CONSTANT_MATERIAL: u32 = 12;
/// Specialization constant: spot lights (fifth group, after the tube samples).
pub const SPEC_SPOT_LIGHTS: u32 = 14;
/// Point and directional lights whose values can be baked, per kind.
pub const MAX_BAKED_LIGHTS: u32 = 4;
/// First constant ID of point light k's baked `I_p` (rgb) and `K_c, K_l, K_q`: six IDs each.
pub const SPEC_BAKED_POINT: u32 = 16;
/// First constant ID of directional light k's baked `I_p` (rgb): three IDs each.
pub const SPEC_BAKED_DIRECTIONAL: u32 = SPEC_BAKED_POINT + 6 * MAX_BAKED_LIGHTS;
/// First constant ID of the baked material: `K_a`, `K_d`, `K_s` (rgb each) and `n`.
pub const SPEC_BAKED_MATERIAL_VALUES: u32 = SPEC_BAKED_DIRECTIONAL + 3 * MAX_BAKED_LIGHTS;

/// `Light.position.w` of a point sample (point lights and tube samples).
// Output layers (src/layers): the layer at colour location k (1 ..= MAX_LAYER_OUTPUTS) is
// SPEC_LAYER_AT + k - 1, one of the LAYER_CODE_* values (0: none); SPEC_NORMAL_CAMERA says
// the normal layer is in camera space.
pub const MAX_LAYER_OUTPUTS: u32 = 6;
pub const SPEC_LAYER_AT: u32 = 64;
pub const SPEC_NORMAL_CAMERA: u32 = SPEC_LAYER_AT + MAX_LAYER_OUTPUTS;
pub const LAYER_CODE_DEPTH: u32 = 1;
pub const LAYER_CODE_DISTANCE: u32 = 2;
pub const LAYER_CODE_NORMAL: u32 = 3;
pub const LAYER_CODE_POSITION: u32 = 4;
pub const LAYER_CODE_OBJECT_ID: u32 = 5;
pub const LAYER_CODE_MATERIAL_ID: u32 = 6;
pub const LAYER_CODE_SHADOW: u32 = 7;

// Shadows (src/gpu/shadow.rs, shaders/include/shadows.glsl): set 2 of a shadowed pipeline.
/// The most lights with shadows (`scene::MAX_SHADOWED_LIGHTS`, asserted equal).
pub const MAX_SHADOWED_LIGHTS: u32 = 4;
/// Set 2's binding of the views buffer: six `ShadowView`s per light sample.
pub const BINDING_SHADOW_VIEWS: u32 = 0;
/// Set 2's binding of the lights' shadow maps (a depth array).
pub const BINDING_SHADOW_MAPS: u32 = 1;
/// Set 2's binding of the rect and tube quadrature points' maps (a second, smaller array).
pub const BINDING_SHADOW_SAMPLE_MAPS: u32 = 2;
/// Set 2's binding of the same views as a uniform block (its first
/// `SHADOW_VIEW_UNIFORM_CAPACITY`), read where they fit.
pub const BINDING_SHADOW_VIEWS_UNIFORM: u32 = 3;
/// Views the uniform block holds: 170 x 96 bytes, within the guaranteed 16 KiB.
pub const SHADOW_VIEW_UNIFORM_CAPACITY: u32 = 170;
/// Specialization constant: 1 if the views are read from their uniform block.
pub const SPEC_SHADOW_VIEWS_UNIFORM: u32 = 82;
/// Specialization constant: which map arrays hold maps (1 the lights', 2 the quadrature
/// points').
pub const SPEC_SHADOW_ARRAYS: u32 = 83;
/// Specialization constant: `SHADOW_FILTER_HARD` or `SHADOW_FILTER_PCF`.
pub const SPEC_SHADOW_FILTER: u32 = 80;
/// Specialization constant: how many lights have shadows (the slots flat and Gouraud
/// shading take shares of).
pub const SPEC_SHADOWED_LIGHTS: u32 = 81;
pub const SHADOW_FILTER_HARD: u32 = 0;
pub const SHADOW_FILTER_PCF: u32 = 1;
/// `ShadowView.params.y`: an orthographic view (a directional light's).
pub const SHADOW_VIEW_ORTHOGRAPHIC: u32 = 0;
/// A single perspective view.
pub const SHADOW_VIEW_PERSPECTIVE: u32 = 1;
/// The first of a cube's six faces (each perspective).
pub const SHADOW_VIEW_CUBE: u32 = 2;

pub const LIGHT_POINT: u32 = 0;
/// `Light.position.w` of a directional light.
pub const LIGHT_DIRECTIONAL: u32 = 1;
/// `Light.position.w` of a rect sample: a point that emits by the panel's cosine.
pub const LIGHT_PANEL: u32 = 2;
/// `Light.position.w` of a spot light: a point that emits by its cone's factor.
pub const LIGHT_SPOT: u32 = 3;
/// `Object.params.y` for Phong's `(R.V)^n`.
pub const SPECULAR_PHONG: u32 = 0;
/// `Object.params.y` for Blinn's `(N.H)^n`.
pub const SPECULAR_BLINN: u32 = 1;
/// `SPEC_SPECULAR_MODEL` when the pipeline's materials mix both models.
pub const SPECULAR_PER_OBJECT: u32 = 2;

/// First binding of a textured material's maps (combined image samplers) in set 1, which
/// only textured pipelines declare (shaders/include/texture.glsl): kind k at
/// `BINDING_MAPS + k`, in `MapKind`'s order.
pub const BINDING_MAPS: u32 = 0;
/// `MapKind` values, as the shaders name them.
pub const MAP_KA: u32 = 0;
pub const MAP_KD: u32 = 1;
pub const MAP_KS: u32 = 2;
pub const MAP_NS: u32 = 3;
pub const MAP_D: u32 = 4;
pub const MAP_NORMAL: u32 = 5;
/// Specialization constant of textured pipelines: the mask of map kinds any of their parts
/// has (the others are folded away).
pub const SPEC_MAPS: u32 = 13;
/// Specialization constant: whether shaders read the values their branches test from
/// uniform blocks through `opaque()` (interface.glsl), for a driver that would otherwise
/// compile a variant of the stage per draw (`quirks.rs`).
pub const SPEC_OPAQUE_UNIFORMS: u32 = 84;
/// Byte offset of `params.w`, the part's mask of maps, in the push constants.
pub const PUSH_MAP_MASK_OFFSET: u32 = 76;
/// Vertex binding of the tangents of a textured Phong pipeline (normal maps).
pub const BINDING_TANGENTS: u32 = 2;
/// Vertex attribute location of the tangents.
pub const LOCATION_TANGENT: u32 = 6;
/// Byte offset of `uv_transform` in the push constants (`DrawConstants` in layout.rs),
/// after the 80 bytes of the object and its material.
pub const PUSH_UV_TRANSFORM_OFFSET: u32 = 80;
/// Vertex binding of the texture coordinates, beside binding 0's positions and normals.
pub const BINDING_UVS: u32 = 1;
/// Vertex attribute location of the texture coordinates.
pub const LOCATION_UV: u32 = 3;

/// Every constant above, by the macro name the shaders use (read by `build.rs`).
#[allow(dead_code)]
pub const SHADER_DEFINES: &[(&str, u32)] = &[
    ("BINDING_FRAME", BINDING_FRAME),
    ("BINDING_LIGHTS", BINDING_LIGHTS),
    ("BINDING_OBJECTS", BINDING_OBJECTS),
    ("BINDING_LIGHTS_UNIFORM", BINDING_LIGHTS_UNIFORM),
    ("LIGHT_UNIFORM_CAPACITY", LIGHT_UNIFORM_CAPACITY),
    ("BINDING_OBJECTS_UNIFORM", BINDING_OBJECTS_UNIFORM),
    ("OBJECT_UNIFORM_CAPACITY", OBJECT_UNIFORM_CAPACITY),
    ("SPEC_POINT_LIGHTS", SPEC_POINT_LIGHTS),
    ("SPEC_DIRECTIONAL_LIGHTS", SPEC_DIRECTIONAL_LIGHTS),
    ("SPEC_RECT_SAMPLES", SPEC_RECT_SAMPLES),
    ("SPEC_TUBE_SAMPLES", SPEC_TUBE_SAMPLES),
    ("SPEC_SPECULAR", SPEC_SPECULAR),
    ("SPEC_SPECULAR_MODEL", SPEC_SPECULAR_MODEL),
    ("SPEC_ATTENUATION", SPEC_ATTENUATION),
    ("SPEC_LIGHTS_UNIFORM", SPEC_LIGHTS_UNIFORM),
    ("SPEC_BAKED_LIGHTS", SPEC_BAKED_LIGHTS),
    ("SPEC_BAKED_MATERIAL", SPEC_BAKED_MATERIAL),
    ("SPEC_OBJECTS_UNIFORM", SPEC_OBJECTS_UNIFORM),
    ("SPEC_CONSTANT_MATERIAL", SPEC_CONSTANT_MATERIAL),
    ("MAX_BAKED_LIGHTS", MAX_BAKED_LIGHTS),
    ("SPEC_BAKED_POINT", SPEC_BAKED_POINT),
    ("SPEC_BAKED_DIRECTIONAL", SPEC_BAKED_DIRECTIONAL),
    ("SPEC_BAKED_MATERIAL_VALUES", SPEC_BAKED_MATERIAL_VALUES),
    ("MAX_LAYER_OUTPUTS", MAX_LAYER_OUTPUTS),
    ("SPEC_LAYER_AT", SPEC_LAYER_AT),
    ("SPEC_NORMAL_CAMERA", SPEC_NORMAL_CAMERA),
    ("LAYER_CODE_DEPTH", LAYER_CODE_DEPTH),
    ("LAYER_CODE_DISTANCE", LAYER_CODE_DISTANCE),
    ("LAYER_CODE_NORMAL", LAYER_CODE_NORMAL),
    ("LAYER_CODE_POSITION", LAYER_CODE_POSITION),
    ("LAYER_CODE_OBJECT_ID", LAYER_CODE_OBJECT_ID),
    ("LAYER_CODE_MATERIAL_ID", LAYER_CODE_MATERIAL_ID),
    ("LAYER_CODE_SHADOW", LAYER_CODE_SHADOW),
    ("MAX_SHADOWED_LIGHTS", MAX_SHADOWED_LIGHTS),
    ("BINDING_SHADOW_VIEWS", BINDING_SHADOW_VIEWS),
    ("BINDING_SHADOW_MAPS", BINDING_SHADOW_MAPS),
    ("BINDING_SHADOW_SAMPLE_MAPS", BINDING_SHADOW_SAMPLE_MAPS),
    ("SPEC_SHADOW_FILTER", SPEC_SHADOW_FILTER),
    ("BINDING_SHADOW_VIEWS_UNIFORM", BINDING_SHADOW_VIEWS_UNIFORM),
    ("SHADOW_VIEW_UNIFORM_CAPACITY", SHADOW_VIEW_UNIFORM_CAPACITY),
    ("SPEC_SHADOW_VIEWS_UNIFORM", SPEC_SHADOW_VIEWS_UNIFORM),
    ("SPEC_SHADOW_ARRAYS", SPEC_SHADOW_ARRAYS),
    ("SPEC_SHADOWED_LIGHTS", SPEC_SHADOWED_LIGHTS),
    ("SHADOW_FILTER_HARD", SHADOW_FILTER_HARD),
    ("SHADOW_FILTER_PCF", SHADOW_FILTER_PCF),
    ("SHADOW_VIEW_ORTHOGRAPHIC", SHADOW_VIEW_ORTHOGRAPHIC),
    ("SHADOW_VIEW_PERSPECTIVE", SHADOW_VIEW_PERSPECTIVE),
    ("SHADOW_VIEW_CUBE", SHADOW_VIEW_CUBE),
    ("LIGHT_POINT", LIGHT_POINT),
    ("LIGHT_DIRECTIONAL", LIGHT_DIRECTIONAL),
    ("LIGHT_PANEL", LIGHT_PANEL),
    ("LIGHT_SPOT", LIGHT_SPOT),
    ("SPEC_SPOT_LIGHTS", SPEC_SPOT_LIGHTS),
    ("SPECULAR_PHONG", SPECULAR_PHONG),
    ("SPECULAR_BLINN", SPECULAR_BLINN),
    ("SPECULAR_PER_OBJECT", SPECULAR_PER_OBJECT),
    ("BINDING_MAPS", BINDING_MAPS),
    ("MAP_KA", MAP_KA),
    ("MAP_KD", MAP_KD),
    ("MAP_KS", MAP_KS),
    ("MAP_NS", MAP_NS),
    ("MAP_D", MAP_D),
    ("MAP_NORMAL", MAP_NORMAL),
    ("SPEC_MAPS", SPEC_MAPS),
    ("SPEC_OPAQUE_UNIFORMS", SPEC_OPAQUE_UNIFORMS),
    ("PUSH_MAP_MASK_OFFSET", PUSH_MAP_MASK_OFFSET),
    ("PUSH_UV_TRANSFORM_OFFSET", PUSH_UV_TRANSFORM_OFFSET),
];
