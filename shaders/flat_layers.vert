#version 450
// flat.vert for a scene with output layers: the polygon's colour and normal as flat.vert
// makes them, and the interpolated camera-relative position that depth and position read.
// The _SHADOWED builds, with layers or without, are every shadowed flat pipeline's: beside
// the polygon's light, each light with shadows' share of it (lighting.glsl's
// shade_shares), which the fragment takes away where the light does not reach it.
#include "interface.glsl"
#include "lighting.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_centroid;
layout(location = 2) in vec3 in_normal;

layout(location = 0) flat out vec3 out_color;
layout(location = 1) INTERP out vec3 out_position;
layout(location = 2) flat out vec3 out_normal;
#ifdef TEXTURED
layout(location = 3) in vec2 in_uv;
layout(location = 3) flat out vec3 out_ambient;
layout(location = 4) smooth out vec2 out_uv;
layout(location = 5) flat out vec3 out_specular;
#endif
#ifdef SHADOWS
layout(location = 6) flat out vec3 out_share[MAX_SHADOWED_LIGHTS];
#ifdef TEXTURED
layout(location = 10) flat out vec3 out_specular_share[MAX_SHADOWED_LIGHTS];
#endif
#endif

void main() {
    Object o = object_data();
    vec3 p = (o.model * vec4(in_position, 1.0)).xyz;
    gl_Position = frame.view_proj * vec4(p, 1.0);
    vec3 c = (o.model * vec4(in_centroid, 1.0)).xyz;
    vec3 n = normalize_or_zero(mat3(o.normal_matrix) * in_normal);
#ifdef TEXTURED
    shade_parts(c, n, view_dir(c), object_material(), frame.ambient.rgb, out_ambient, out_color, out_specular);
    out_uv = in_uv;
#ifdef SHADOWS
    shade_part_shares(c, n, view_dir(c), object_material(), out_share, out_specular_share);
#endif
#elif defined(SHADOWS)
    shade_shares(c, n, view_dir(c), object_material(), frame.ambient.rgb, out_color, out_share);
#else
    out_color = store(shade(c, n, view_dir(c), object_material(), frame.ambient.rgb));
#endif
    out_position = p;
    out_normal = n;
}
