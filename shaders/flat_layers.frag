#version 450
// flat.frag with output layers (layers.glsl): the polygon's normal, as flat shading uses it.
#include "interface.glsl"
#include "layers.glsl"
#ifdef TEXTURED
#include "lighting.glsl"
#include "texture.glsl"
layout(location = 3) flat in vec3 in_ambient;
layout(location = 4) smooth in vec2 in_uv;
layout(location = 5) flat in vec3 in_specular;
#endif

layout(location = 0) flat in vec3 in_color;
layout(location = 1) INTERP in vec3 in_position;
layout(location = 2) flat in vec3 in_normal;
layout(location = 0) out vec4 out_color;

void main() {
#ifdef TEXTURED
    vec2 st = map_st(in_uv);
    if (cut_out(st)) discard;
    out_color = vec4(store(map_rgb(MAP_KA, st) * in_ambient + map_rgb(MAP_KD, st) * in_color
                           + map_rgb(MAP_KS, st) * in_specular), 1.0);
#else
    out_color = vec4(in_color, 1.0);
#endif
    write_layers(in_position, in_normal);
}
