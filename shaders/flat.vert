#version 450
// Flat shading: the model once per polygon, at its centroid with its geometric normal.
// Every corner of a polygon carries the polygon's centroid and normal, so whichever vertex
// provokes a triangle of the polygon, the polygon gets the one colour.
#include "interface.glsl"
#include "lighting.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_centroid;
layout(location = 2) in vec3 in_normal;

layout(location = 0) flat out vec3 out_color;

void main() {
    Object o = object_data();
    gl_Position = frame.view_proj * (o.model * vec4(in_position, 1.0));
    vec3 c = (o.model * vec4(in_centroid, 1.0)).xyz;
    vec3 n = normalize_or_zero(mat3(o.normal_matrix) * in_normal);
    out_color = store(shade(c, n, view_dir(c), object_material(), frame.ambient.rgb));
}
