#version 450
#include "interface.glsl"
#include "lighting.glsl"
#ifdef TEXTURED
#include "texture.glsl"
layout(location = 4) INTERP in vec2 in_uv;
#endif

layout(location = 0) INTERP in vec3 in_position;
layout(location = 1) INTERP in vec3 in_normal;
layout(location = 0) out vec4 out_color;

void main() {
    vec3 n = normalize_or_zero(in_normal);
    SurfaceMaterial m = object_material();
#ifdef TEXTURED
    // The map multiplies K_d where the model runs: per fragment.
    m.kd *= kd_texel(in_uv);
#endif
    out_color = vec4(store(shade(in_position, n, view_dir(in_position), m, frame.ambient.rgb)), 1.0);
}
