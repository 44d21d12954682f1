// The descriptor interface shared by every sheen pipeline. Layouts mirror the #[repr(C)]
// structs in src/gpu/layout.rs; binding numbers come from src/gpu/bindings.rs via macros.

layout(set = 0, binding = BINDING_FRAME, std140) uniform Frame {
    mat4 view_proj;    // camera-relative world -> clip (y down, reverse-Z)
    vec4 ambient;      // rgb: I_a
    vec4 view_dir;     // xyz: unit vector towards the viewer (orthographic); w: 1 if orthographic
    uvec4 counts;      // x: light samples (read by the generic, unspecialized path only)
} frame;

struct Light {
    vec4 position;     // xyz: position, or unit vector towards a directional light; w: LIGHT_*
    vec4 intensity;    // rgb: I_p of this sample
    vec4 attenuation;  // xyz: K_c, K_l, K_q
    vec4 panel;        // xyz: rect panel normal; w: 1 if the sample is a one-sided panel point
};

layout(set = 0, binding = BINDING_LIGHTS, std430) readonly buffer Lights {
    Light lights[];
};

struct Object {
    mat4 model;         // object -> camera-relative world
    mat4 normal_matrix; // inverse transpose of model's 3x3 (columns 0..2 used)
    vec4 ka;
    vec4 kd;
    vec4 ks;
    vec4 params;        // x: shininess n; y: SPECULAR_PHONG or SPECULAR_BLINN
};

layout(set = 0, binding = BINDING_OBJECTS, std430) readonly buffer Objects {
    Object objects[];
};

layout(push_constant) uniform Push {
    uint object_index;
} push;

// Scene-driven specialization (src/gpu/features.rs decides the values). With SPECIALIZED
// false the pipeline is the generic one: counts and light kinds are read at run time and
// every term is evaluated, which is what `--no-specialize` measures against.
layout(constant_id = SPEC_SPECIALIZED) const bool SPECIALIZED = false;
layout(constant_id = SPEC_POINT_LIGHTS) const uint POINT_LIGHTS = 0u;
layout(constant_id = SPEC_DIRECTIONAL_LIGHTS) const uint DIRECTIONAL_LIGHTS = 0u;
layout(constant_id = SPEC_RECT_SAMPLES) const uint RECT_SAMPLES = 0u;
layout(constant_id = SPEC_TUBE_SAMPLES) const uint TUBE_SAMPLES = 0u;
layout(constant_id = SPEC_SPECULAR) const bool HAS_SPECULAR = true;
layout(constant_id = SPEC_SPECULAR_MODEL) const uint SPECULAR_MODEL = SPECULAR_PER_OBJECT;
layout(constant_id = SPEC_ATTENUATION) const bool HAS_ATTENUATION = true;
