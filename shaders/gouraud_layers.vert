#version 450
// gouraud.vert for a scene with output layers: the vertex colour as gouraud.vert makes it,
// and the position and normal that the layers interpolate. The _SHADOWED builds, with
// layers or without, are every shadowed Gouraud pipeline's: beside the vertex's light, each
// light with shadows' share of it (lighting.glsl's shade_shares), interpolated.
#include "interface.glsl"
#include "lighting.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;

layout(location = 0) INTERP out vec3 out_color;
layout(location = 1) INTERP out vec3 out_position;
layout(location = 2) INTERP out vec3 out_normal;
#ifdef TEXTURED
layout(location = 3) in vec2 in_uv;
layout(location = 3) INTERP out vec3 out_ambient;
layout(location = 4) INTERP out vec2 out_uv;
layout(location = 5) INTERP out vec3 out_specular;
#endif
#ifdef SHADOWS
layout(location = 6) INTERP out vec3 out_share[MAX_SHADOWED_LIGHTS];
#ifdef TEXTURED
layout(location = 10) INTERP out vec3 out_specular_share[MAX_SHADOWED_LIGHTS];
#endif
#endif

void main() {
    Object o = object_data();
    vec3 p = (o.model * vec4(in_position, 1.0)).xyz;
    gl_Position = frame.view_proj * vec4(p, 1.0);
    vec3 n = normalize_or_zero(mat3(o.normal_matrix) * in_normal);
#ifdef TEXTURED
    shade_parts(p, n, view_dir(p), object_material(), frame.ambient.rgb, out_ambient, out_color, out_specular);
    out_uv = in_uv;
#ifdef SHADOWS
    shade_part_shares(p, n, view_dir(p), object_material(), out_share, out_specular_share);
#endif
#elif defined(SHADOWS)
    shade_shares(p, n, view_dir(p), object_material(), frame.ambient.rgb, out_color, out_share);
#else
    out_color = store(shade(p, n, view_dir(p), object_material(), frame.ambient.rgb));
#endif
    out_position = p;
    out_normal = n;
}
