// A textured material's maps (docs/textures.md; src/gpu/textures.rs), bound in set 1 of a
// textured pipeline, one binding per kind in MapKind's order (src/scene/file_material.rs);
// a part's mask of the maps it has and its uv transform are in the push constants
// (DrawConstants in src/gpu/layout.rs), and SPEC_MAPS is the mask of those any part of the
// pipeline has, so that a map none has is folded away. Only the _TEXTURED builds of the
// shaders (build.rs) include this file, so an untextured pipeline has none of it.

layout(set = 1, binding = BINDING_MAPS + MAP_KA) uniform sampler2D map_ka;
layout(set = 1, binding = BINDING_MAPS + MAP_KD) uniform sampler2D map_kd;
layout(set = 1, binding = BINDING_MAPS + MAP_KS) uniform sampler2D map_ks;
layout(set = 1, binding = BINDING_MAPS + MAP_NS) uniform sampler2D map_ns;
layout(set = 1, binding = BINDING_MAPS + MAP_D) uniform sampler2D map_d;
layout(set = 1, binding = BINDING_MAPS + MAP_NORMAL) uniform sampler2D map_normal;

layout(constant_id = SPEC_MAPS) const uint MAPS = 63u;

#ifndef SHEEN_INTERFACE
// A shader without interface.glsl (flat.frag, gouraud.frag) declares the members it reads,
// at the offsets the whole block gives them.
layout(push_constant, std430) uniform Push {
    layout(offset = PUSH_MAP_MASK_OFFSET) float map_mask;
    layout(offset = PUSH_UV_TRANSFORM_OFFSET) vec4 uv_transform;
} push;
#define MAP_MASK push.map_mask
#else
#define MAP_MASK push.params.w
#endif

// Whether the part being drawn has a map of `kind`: the pipeline's constant folds the test
// away for a kind none of its parts has.
bool has_map(uint kind) {
    return (MAPS & (1u << kind)) != 0u && (uint(MAP_MASK) & (1u << kind)) != 0u;
}

// The normalized coordinates the maps are sampled at for mesh coordinates uv (OBJ's vt: v
// up): scaled and offset as the MTL options say, then turned so that t = 0 is the image's
// top row, as Vulkan samples it. Mirror: `TextureBinding::st` in src/shading/mod.rs.
vec2 map_st(vec2 uv) {
    vec2 m = uv * push.uv_transform.xy + push.uv_transform.zw;
    return vec2(m.x, 1.0 - m.y);
}

// A reflectivity map's linear RGB at st, or 1 where the part has none.
vec3 map_rgb(uint kind, vec2 st) {
    if (!has_map(kind)) return vec3(1.0);
    if (kind == MAP_KA) return texture(map_ka, st).rgb;
    if (kind == MAP_KD) return texture(map_kd, st).rgb;
    return texture(map_ks, st).rgb;
}

// A map_d part's cut-out: coverage below one half is no surface.
bool cut_out(vec2 st) {
    return has_map(MAP_D) && texture(map_d, st).a < 0.5;
}

#ifdef SHEEN_INTERFACE
// The material at st with its maps applied: K_a, K_d and K_s times their maps, n times the
// exponent map's red (Phong, where the model runs per fragment).
SurfaceMaterial mapped_material(SurfaceMaterial m, vec2 st) {
    m.ka *= map_rgb(MAP_KA, st);
    m.kd *= map_rgb(MAP_KD, st);
    m.ks *= map_rgb(MAP_KS, st);
    if (has_map(MAP_NS)) m.shininess *= texture(map_ns, st).r;
    return m;
}

// The unit normal n turned by the normal map at st: 2c - 1 in the frame of the tangent
// (Gram-Schmidt against n), the bitangent w n x t and n; n itself where the part has no
// normal map, the tangent no direction or the result none. Mirror: `mapped_normal` in
// src/shading/lighting.rs.
vec3 mapped_normal(vec3 n, vec4 tangent, vec2 st) {
    if (!has_map(MAP_NORMAL)) return n;
    vec3 t = normalize_or_zero(tangent.xyz - n * dot(n, tangent.xyz));
    if (t == vec3(0.0)) return n;
    vec3 b = cross(n, t) * (tangent.w < 0.0 ? -1.0 : 1.0);
    vec3 m = texture(map_normal, st).rgb * 2.0 - 1.0;
    vec3 out_n = normalize_or_zero(t * m.x + b * m.y + n * m.z);
    return out_n == vec3(0.0) ? n : out_n;
}
#endif
