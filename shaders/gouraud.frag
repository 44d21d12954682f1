#version 450
#ifdef TEXTURED
#include "texture.glsl"
layout(location = 3) INTERP in vec3 in_ambient;
layout(location = 4) INTERP in vec2 in_uv;
layout(location = 5) INTERP in vec3 in_specular;
#endif
layout(location = 0) INTERP in vec3 in_color;
layout(location = 0) out vec4 out_color;

void main() {
#ifdef TEXTURED
    // store(T_a A + T_d D + T_s S): lighting.glsl's `store`, which this shader does not
    // include.
    vec2 st = map_st(in_uv);
    if (cut_out(st)) discard;
    vec3 i = map_rgb(MAP_KA, st) * in_ambient + map_rgb(MAP_KD, st) * in_color
        + map_rgb(MAP_KS, st) * in_specular;
    out_color = vec4(mix(clamp(i, 0.0, 1.0), vec3(0.0), isnan(i)), 1.0);
#else
    // Interpolating values in [0, 1] can overshoot by a rounding error (1.0000002 seen on
    // lavapipe); the stored value is a clamped intensity, so clamp again.
    out_color = vec4(clamp(in_color, 0.0, 1.0), 1.0);
#endif
}
