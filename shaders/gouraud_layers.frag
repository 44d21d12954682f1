#version 450
// gouraud.frag with output layers (layers.glsl): the interpolated normal, normalized.
#include "interface.glsl"
#include "lighting.glsl"
#include "layers.glsl"
#ifdef TEXTURED
#include "texture.glsl"
layout(location = 3) INTERP in vec3 in_rest;
layout(location = 4) INTERP in vec2 in_uv;
#endif

layout(location = 0) INTERP in vec3 in_color;
layout(location = 1) INTERP in vec3 in_position;
layout(location = 2) INTERP in vec3 in_normal;
layout(location = 0) out vec4 out_color;

void main() {
#ifdef TEXTURED
    out_color = vec4(store(in_rest + kd_texel(in_uv) * in_color), 1.0);
#else
    out_color = vec4(clamp(in_color, 0.0, 1.0), 1.0);
#endif
    write_layers(in_position, normalize_or_zero(in_normal));
}
