// Textured materials (docs/textures.md; src/gpu/textures.rs): the colour map that multiplies
// K_d, bound in set 1 of a textured pipeline, and the uv transform in the push constants
// after the material (DrawConstants::uv_transform in src/gpu/layout.rs). Only the _TEXTURED
// builds of the shaders (build.rs) include it, so an untextured pipeline has neither.

layout(set = 1, binding = BINDING_KD_MAP) uniform sampler2D kd_map;

#ifndef SHEEN_INTERFACE
// A shader without interface.glsl (flat.frag, gouraud.frag) declares the one member it reads,
// at the offset the whole block gives it.
layout(push_constant, std430) uniform Push {
    layout(offset = PUSH_UV_TRANSFORM_OFFSET) vec4 uv_transform;
} push;
#endif

// The map's value at mesh coordinates uv (OBJ's vt: v up): scaled and offset as the MTL
// options say, then turned so that t = 0 is the image's top row, as Vulkan samples it.
// Mirror: `TextureBinding::st` in src/shading/mod.rs.
vec3 kd_texel(vec2 uv) {
    vec2 m = uv * push.uv_transform.xy + push.uv_transform.zw;
    return texture(kd_map, vec2(m.x, 1.0 - m.y)).rgb;
}
