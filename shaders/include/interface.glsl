// The descriptor interface shared by every sheen pipeline. Layouts mirror the #[repr(C)]
// structs in src/gpu/layout.rs; binding numbers come from src/gpu/bindings.rs via macros.

layout(set = 0, binding = BINDING_FRAME, std140) uniform Frame {
    mat4 view_proj;    // camera-relative world -> clip (y down, reverse-Z)
    vec4 ambient;      // rgb: I_a
    vec4 view_dir;     // xyz: unit vector towards the viewer (orthographic); w: 1 if orthographic
    uvec4 counts;      // x: light samples (read by the generic, unspecialized path only)
#ifdef LAYER_OUTPUTS
    // Only a scene with output layers has these (layers.glsl; FrameLayers in layout.rs).
    vec4 eye;          // xyz: the eye in world space
    vec4 forward;      // xyz: the unit vector the camera looks along
    mat4 view;         // columns 0..2: camera-relative world -> camera space (OpenGL axes)
#endif
} frame;

struct Light {
    vec4 position;     // xyz: position, or unit vector towards a directional light; w: LIGHT_*
    vec4 intensity;    // rgb: I_p of this sample; w: a spot's cone scale
    vec4 attenuation;  // xyz: K_c, K_l, K_q
    vec4 panel;        // xyz: rect panel normal, or a spot's unit axis; w: 1 for a panel
                       // point, a spot's cos(outer)
};

layout(set = 0, binding = BINDING_LIGHTS, std430) readonly buffer Lights {
    Light lights[];
};

// The same samples, bound as a uniform block too (its first LIGHT_UNIFORM_CAPACITY).
layout(set = 0, binding = BINDING_LIGHTS_UNIFORM, std140) uniform LightsUniform {
    Light lights_uniform[LIGHT_UNIFORM_CAPACITY];
};

struct Object {
    mat4 model;         // object -> camera-relative world
    mat4 normal_matrix; // inverse transpose of model's 3x3 (columns 0..2 used)
};

layout(set = 0, binding = BINDING_OBJECTS, std430) readonly buffer Objects {
    Object objects[];
};

// The same objects as a uniform block (its first OBJECT_UNIFORM_CAPACITY).
layout(set = 0, binding = BINDING_OBJECTS_UNIFORM, std140) uniform ObjectsUniform {
    Object objects_uniform[OBJECT_UNIFORM_CAPACITY];
};

// Per draw: the object's index and its material. The material is here rather than in the
// Objects buffer because fragment shaders read it for every fragment, and push constants are
// the cheapest memory a shader can read on every device.
layout(push_constant, std430) uniform Push {
    uint object_index;
#if defined(LAYER_OUTPUTS) || defined(SHADOWS)
    uint material_id;   // 1-based (src/layers IdTable); in what was padding before ka
#endif
#ifdef SHADOWS
    uint receive_shadows; // 1 where lights with shadows can be blocked from the object
#endif
    vec4 ka;
    vec4 kd;
    vec4 ks;
    vec4 params;        // x: shininess n; y: SPECULAR_PHONG or SPECULAR_BLINN; z: 1 for a
                        // constant colour (MTL illum 0); w: the part's mask of maps
                        // (textured pipelines, texture.glsl)
#ifdef TEXTURED
    vec4 uv_transform;  // xy: the map's scale, zw: its offset (MTL -s, -o; texture.glsl)
#endif
} push;
#define SHEEN_INTERFACE 1

// A branch (an if or a loop bound) on values read from a uniform block reads them through
// opaque(). lavapipe compiles a new variant of a stage for the values of such a branch at
// draws, keeping every one until the pipeline goes (src/gpu/quirks.rs); where the device is
// lavapipe, OPAQUE_UNIFORMS is true and opaque() passes the value through a comparison with
// the light buffer's length, which no compiler can trace to a uniform block, and which is
// never true. Elsewhere it is the value itself, folded away with the constant.
layout(constant_id = SPEC_OPAQUE_UNIFORMS) const bool OPAQUE_UNIFORMS = false;

bool never() {
    // No buffer holds 2^32 - 1 light samples.
    return OPAQUE_UNIFORMS && uint(lights.length()) == 0xffffffffu;
}

uint opaque(uint u) {
    return never() ? 0u : u;
}

float opaque(float f) {
    return never() ? 0.0 : f;
}

// Scene-driven specialization (src/gpu/features.rs decides the values). With SPECIALIZED
// false the pipeline is the generic one: counts and light kinds are read at run time and
// every term is evaluated, which is what `--no-specialize` measures against. SPECIALIZED is
// fixed at build time (build.rs compiles every shader twice, defining GENERIC for the
// generic build), so that each module holds only its own path: the driver compiles neither
// path of the other (2.5 ms of lavapipe's 12.5 for a specialized Phong pipeline).
#ifdef GENERIC
const bool SPECIALIZED = false;
#else
const bool SPECIALIZED = true;
#endif
layout(constant_id = SPEC_POINT_LIGHTS) const uint POINT_LIGHTS = 0u;
layout(constant_id = SPEC_DIRECTIONAL_LIGHTS) const uint DIRECTIONAL_LIGHTS = 0u;
layout(constant_id = SPEC_RECT_SAMPLES) const uint RECT_SAMPLES = 0u;
layout(constant_id = SPEC_TUBE_SAMPLES) const uint TUBE_SAMPLES = 0u;
layout(constant_id = SPEC_SPOT_LIGHTS) const uint SPOT_LIGHTS = 0u;
layout(constant_id = SPEC_SPECULAR) const bool HAS_SPECULAR = true;
layout(constant_id = SPEC_SPECULAR_MODEL) const uint SPECULAR_MODEL = SPECULAR_PER_OBJECT;
layout(constant_id = SPEC_ATTENUATION) const bool HAS_ATTENUATION = true;
layout(constant_id = SPEC_LIGHTS_UNIFORM) const bool LIGHTS_UNIFORM = false;
layout(constant_id = SPEC_OBJECTS_UNIFORM) const bool OBJECTS_UNIFORM = false;
layout(constant_id = SPEC_CONSTANT_MATERIAL) const bool HAS_CONSTANT_MATERIAL = true;

// The object being drawn, from whichever binding the pipeline was specialized for.
Object object_data() {
    if (OBJECTS_UNIFORM) return objects_uniform[push.object_index];
    return objects[push.object_index];
}

// Light sample i, from whichever binding the pipeline was specialized for; the branch on the
// constant folds away.
Light light_sample(uint i) {
    if (LIGHTS_UNIFORM) return lights_uniform[i];
    return lights[i];
}

// Scene values baked into a specialized pipeline as constants: the driver folds them into
// the code (an intensity of 1 costs no multiply, K_l = 0 no term) and loads nothing per
// fragment. Positions stay in the buffer: they are camera-relative and move with the camera.
layout(constant_id = SPEC_BAKED_LIGHTS) const bool BAKED_LIGHTS = false;
layout(constant_id = SPEC_BAKED_MATERIAL) const bool BAKED_MATERIAL = false;

#define BAKED_POINT(k) \
    layout(constant_id = SPEC_BAKED_POINT + 6 * k + 0) const float POINT##k##_IR = 0.0; \
    layout(constant_id = SPEC_BAKED_POINT + 6 * k + 1) const float POINT##k##_IG = 0.0; \
    layout(constant_id = SPEC_BAKED_POINT + 6 * k + 2) const float POINT##k##_IB = 0.0; \
    layout(constant_id = SPEC_BAKED_POINT + 6 * k + 3) const float POINT##k##_KC = 1.0; \
    layout(constant_id = SPEC_BAKED_POINT + 6 * k + 4) const float POINT##k##_KL = 0.0; \
    layout(constant_id = SPEC_BAKED_POINT + 6 * k + 5) const float POINT##k##_KQ = 0.0;
#define BAKED_DIRECTIONAL(k) \
    layout(constant_id = SPEC_BAKED_DIRECTIONAL + 3 * k + 0) const float DIRECTIONAL##k##_IR = 0.0; \
    layout(constant_id = SPEC_BAKED_DIRECTIONAL + 3 * k + 1) const float DIRECTIONAL##k##_IG = 0.0; \
    layout(constant_id = SPEC_BAKED_DIRECTIONAL + 3 * k + 2) const float DIRECTIONAL##k##_IB = 0.0;
// Four of each: MAX_BAKED_LIGHTS in src/gpu/bindings.rs.
BAKED_POINT(0) BAKED_POINT(1) BAKED_POINT(2) BAKED_POINT(3)
BAKED_DIRECTIONAL(0) BAKED_DIRECTIONAL(1) BAKED_DIRECTIONAL(2) BAKED_DIRECTIONAL(3)
layout(constant_id = SPEC_BAKED_MATERIAL_VALUES + 0) const float MATERIAL_KA_R = 0.0;
layout(constant_id = SPEC_BAKED_MATERIAL_VALUES + 1) const float MATERIAL_KA_G = 0.0;
layout(constant_id = SPEC_BAKED_MATERIAL_VALUES + 2) const float MATERIAL_KA_B = 0.0;
layout(constant_id = SPEC_BAKED_MATERIAL_VALUES + 3) const float MATERIAL_KD_R = 0.0;
layout(constant_id = SPEC_BAKED_MATERIAL_VALUES + 4) const float MATERIAL_KD_G = 0.0;
layout(constant_id = SPEC_BAKED_MATERIAL_VALUES + 5) const float MATERIAL_KD_B = 0.0;
layout(constant_id = SPEC_BAKED_MATERIAL_VALUES + 6) const float MATERIAL_KS_R = 0.0;
layout(constant_id = SPEC_BAKED_MATERIAL_VALUES + 7) const float MATERIAL_KS_G = 0.0;
layout(constant_id = SPEC_BAKED_MATERIAL_VALUES + 8) const float MATERIAL_KS_B = 0.0;
layout(constant_id = SPEC_BAKED_MATERIAL_VALUES + 9) const float MATERIAL_N = 0.0;

#define POINT_I(k) vec3(POINT##k##_IR, POINT##k##_IG, POINT##k##_IB)
#define POINT_K(k) vec3(POINT##k##_KC, POINT##k##_KL, POINT##k##_KQ)
#define DIRECTIONAL_I(k) vec3(DIRECTIONAL##k##_IR, DIRECTIONAL##k##_IG, DIRECTIONAL##k##_IB)

// Point light k (sample i of the buffer), with its baked values where there are any. k is a
// loop index over a constant count, so once the loop is unrolled the selections fold.
Light point_light(uint i, uint k) {
    Light l = light_sample(i);
    if (BAKED_LIGHTS) {
        l.intensity.rgb = k == 0u ? POINT_I(0) : k == 1u ? POINT_I(1) : k == 2u ? POINT_I(2) : POINT_I(3);
        l.attenuation.xyz = k == 0u ? POINT_K(0) : k == 1u ? POINT_K(1) : k == 2u ? POINT_K(2) : POINT_K(3);
    }
    return l;
}

// Directional light k (sample i), likewise.
Light directional_light(uint i, uint k) {
    Light l = light_sample(i);
    if (BAKED_LIGHTS) {
        l.intensity.rgb = k == 0u ? DIRECTIONAL_I(0) : k == 1u ? DIRECTIONAL_I(1) : k == 2u ? DIRECTIONAL_I(2) : DIRECTIONAL_I(3);
    }
    return l;
}
