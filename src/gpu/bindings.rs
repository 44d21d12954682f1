// Constants shared by the Rust GPU layer and the GLSL shaders. `build.rs` includes this file
// and hands every entry of `SHADER_DEFINES` to glslang as a macro, so each number is written
// once.

/// Descriptor binding of the per-frame uniform block (camera, ambient, light count).
pub const BINDING_FRAME: u32 = 0;
/// Descriptor binding of the light-sample storage buffer.
pub const BINDING_LIGHTS: u32 = 1;
/// Descriptor binding of the per-object storage buffer (transforms, materials).
pub const BINDING_OBJECTS: u32 = 2;
/// Specialization constant: number of light samples (the loop bound).
pub const SPEC_LIGHT_COUNT: u32 = 0;
/// Specialization constant: 1 if any material drawn by the pipeline has `K_s > 0`.
pub const SPEC_SPECULAR: u32 = 1;
/// `Light.position.w` of a point sample.
pub const LIGHT_POINT: u32 = 0;
/// `Light.position.w` of a directional light.
pub const LIGHT_DIRECTIONAL: u32 = 1;
/// `Object.params.y` for Phong's `(R.V)^n`.
pub const SPECULAR_PHONG: u32 = 0;
/// `Object.params.y` for Blinn's `(N.H)^n`.
pub const SPECULAR_BLINN: u32 = 1;

/// Every constant above, by the macro name the shaders use (read by `build.rs`).
#[allow(dead_code)]
pub const SHADER_DEFINES: &[(&str, u32)] = &[
    ("BINDING_FRAME", BINDING_FRAME),
    ("BINDING_LIGHTS", BINDING_LIGHTS),
    ("BINDING_OBJECTS", BINDING_OBJECTS),
    ("SPEC_LIGHT_COUNT", SPEC_LIGHT_COUNT),
    ("SPEC_SPECULAR", SPEC_SPECULAR),
    ("LIGHT_POINT", LIGHT_POINT),
    ("LIGHT_DIRECTIONAL", LIGHT_DIRECTIONAL),
    ("SPECULAR_PHONG", SPECULAR_PHONG),
    ("SPECULAR_BLINN", SPECULAR_BLINN),
];
