#version 450
// Flat shading: the model once per polygon, at its centroid with its geometric normal.
// Every corner of a polygon carries the polygon's centroid and normal, so whichever vertex
// provokes a triangle of the polygon, the polygon gets the one colour. Textured, the
// polygon's three parts of the model (lighting.glsl's shade_parts) go to the fragment, which
// multiplies each by its map at its own coordinates.
#include "interface.glsl"
#include "lighting.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_centroid;
layout(location = 2) in vec3 in_normal;

layout(location = 0) flat out vec3 out_color;
#ifdef TEXTURED
layout(location = 3) in vec2 in_uv;
layout(location = 3) flat out vec3 out_ambient;
layout(location = 4) smooth out vec2 out_uv;
layout(location = 5) flat out vec3 out_specular;
#endif

void main() {
    Object o = object_data();
    gl_Position = frame.view_proj * (o.model * vec4(in_position, 1.0));
    vec3 c = (o.model * vec4(in_centroid, 1.0)).xyz;
    vec3 n = normalize_or_zero(mat3(o.normal_matrix) * in_normal);
#ifdef TEXTURED
    shade_parts(c, n, view_dir(c), object_material(), frame.ambient.rgb, out_ambient, out_color, out_specular);
    out_uv = in_uv;
#else
    out_color = store(shade(c, n, view_dir(c), object_material(), frame.ambient.rgb));
#endif
}
