#version 450
// gouraud.frag with output layers (layers.glsl): the interpolated normal, normalized. The
// _SHADOWED builds take away, per light with shadows, the interpolated share of the
// vertices' light that does not reach the fragment (gouraud_layers.vert).
#include "interface.glsl"
#include "lighting.glsl"
#include "layers.glsl"
#ifdef TEXTURED
#include "texture.glsl"
layout(location = 3) INTERP in vec3 in_ambient;
layout(location = 4) INTERP in vec2 in_uv;
layout(location = 5) INTERP in vec3 in_specular;
#endif

layout(location = 0) INTERP in vec3 in_color;
layout(location = 1) INTERP in vec3 in_position;
layout(location = 2) INTERP in vec3 in_normal;
layout(location = 0) out vec4 out_color;
#ifdef SHADOWS
layout(location = 6) INTERP in vec3 in_share[MAX_SHADOWED_LIGHTS];
#ifdef TEXTURED
layout(location = 10) INTERP in vec3 in_specular_share[MAX_SHADOWED_LIGHTS];
#endif
#endif

void main() {
    vec3 n = normalize_or_zero(in_normal);
    vec4 shadow = vec4(1.0);
#ifdef SHADOWS
    // Derivatives before anything may discard.
    shadow_normal = geometric_normal(in_position, n);
    shadow = light_fractions(in_position);
#endif
#ifdef TEXTURED
    vec2 st = map_st(in_uv);
    if (cut_out(st)) discard;
    vec3 diffuse = in_color;
    vec3 specular = in_specular;
#ifdef SHADOWS
    for (uint k = 0u; k < SHADOWED_LIGHTS; ++k) {
        diffuse -= (1.0 - shadow[k]) * in_share[k];
        specular -= (1.0 - shadow[k]) * in_specular_share[k];
    }
#endif
    out_color = vec4(store(map_rgb(MAP_KA, st) * in_ambient + map_rgb(MAP_KD, st) * diffuse
                           + map_rgb(MAP_KS, st) * specular), 1.0);
#elif defined(SHADOWS)
    out_color = vec4(shared_store(in_color, in_share, shadow), 1.0);
#else
    out_color = vec4(clamp(in_color, 0.0, 1.0), 1.0);
#endif
    write_layers(in_position, n, shadow);
}
