// Constants shared by the Rust GPU layer and the GLSL shaders. `build.rs` includes this file
// and hands every entry of `SHADER_DEFINES` to glslang as a macro, so each number is written
// once.

/// Descriptor binding of the per-frame uniform block (camera, ambient, light count).
pub const BINDING_FRAME: u32 = 0;
/// Descriptor binding of the light-sample storage buffer.
pub const BINDING_LIGHTS: u32 = 1;
/// Descriptor binding of the per-object storage buffer (transforms, materials).
pub const BINDING_OBJECTS: u32 = 2;

/// Specialization constant: 1 for the scene-specialized path, 0 for the generic one (light
/// counts and kinds read at run time, every term on).
pub const SPEC_SPECIALIZED: u32 = 0;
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

/// `Light.position.w` of a point sample (point lights and tube samples).
pub const LIGHT_POINT: u32 = 0;
/// `Light.position.w` of a directional light.
pub const LIGHT_DIRECTIONAL: u32 = 1;
/// `Light.position.w` of a rect sample: a point that emits by the panel's cosine.
pub const LIGHT_PANEL: u32 = 2;
/// `Object.params.y` for Phong's `(R.V)^n`.
pub const SPECULAR_PHONG: u32 = 0;
/// `Object.params.y` for Blinn's `(N.H)^n`.
pub const SPECULAR_BLINN: u32 = 1;
/// `SPEC_SPECULAR_MODEL` when the pipeline's materials mix both models.
pub const SPECULAR_PER_OBJECT: u32 = 2;

/// Every constant above, by the macro name the shaders use (read by `build.rs`).
#[allow(dead_code)]
pub const SHADER_DEFINES: &[(&str, u32)] = &[
    ("BINDING_FRAME", BINDING_FRAME),
    ("BINDING_LIGHTS", BINDING_LIGHTS),
    ("BINDING_OBJECTS", BINDING_OBJECTS),
    ("SPEC_SPECIALIZED", SPEC_SPECIALIZED),
    ("SPEC_POINT_LIGHTS", SPEC_POINT_LIGHTS),
    ("SPEC_DIRECTIONAL_LIGHTS", SPEC_DIRECTIONAL_LIGHTS),
    ("SPEC_RECT_SAMPLES", SPEC_RECT_SAMPLES),
    ("SPEC_TUBE_SAMPLES", SPEC_TUBE_SAMPLES),
    ("SPEC_SPECULAR", SPEC_SPECULAR),
    ("SPEC_SPECULAR_MODEL", SPEC_SPECULAR_MODEL),
    ("SPEC_ATTENUATION", SPEC_ATTENUATION),
    ("LIGHT_POINT", LIGHT_POINT),
    ("LIGHT_DIRECTIONAL", LIGHT_DIRECTIONAL),
    ("LIGHT_PANEL", LIGHT_PANEL),
    ("SPECULAR_PHONG", SPECULAR_PHONG),
    ("SPECULAR_BLINN", SPECULAR_BLINN),
    ("SPECULAR_PER_OBJECT", SPECULAR_PER_OBJECT),
];
