#version 450
// gouraud.frag with output layers (layers.glsl): the interpolated normal, normalized.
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

void main() {
#ifdef TEXTURED
    vec2 st = map_st(in_uv);
    if (cut_out(st)) discard;
    out_color = vec4(store(map_rgb(MAP_KA, st) * in_ambient + map_rgb(MAP_KD, st) * in_color
                           + map_rgb(MAP_KS, st) * in_specular), 1.0);
#else
    out_color = vec4(clamp(in_color, 0.0, 1.0), 1.0);
#endif
    write_layers(in_position, normalize_or_zero(in_normal));
}
