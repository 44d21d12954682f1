#version 450
#ifdef TEXTURED
#include "texture.glsl"
layout(location = 3) flat in vec3 in_rest;
layout(location = 4) smooth in vec2 in_uv;
#endif
layout(location = 0) flat in vec3 in_color;
layout(location = 0) out vec4 out_color;

void main() {
#ifdef TEXTURED
    // store(R + T D): lighting.glsl's `store`, which this shader does not include.
    vec3 i = in_rest + kd_texel(in_uv) * in_color;
    out_color = vec4(mix(clamp(i, 0.0, 1.0), vec3(0.0), isnan(i)), 1.0);
#else
    out_color = vec4(in_color, 1.0);
#endif
}
