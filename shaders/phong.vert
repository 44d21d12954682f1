#version 450
// Phong shading: positions and normals are interpolated; the model runs per fragment.
#include "interface.glsl"
#include "lighting.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;

layout(location = 0) INTERP out vec3 out_position;
layout(location = 1) INTERP out vec3 out_normal;
#ifdef TEXTURED
// A textured material's coordinates and tangents (vertex bindings 1 and 2), for the
// fragment to sample its maps with and turn its normal by.
layout(location = 3) in vec2 in_uv;
layout(location = 6) in vec4 in_tangent;
layout(location = 4) INTERP out vec2 out_uv;
layout(location = 5) INTERP out vec4 out_tangent;
#endif

void main() {
    Object o = object_data();
    vec3 p = (o.model * vec4(in_position, 1.0)).xyz;
    gl_Position = frame.view_proj * vec4(p, 1.0);
    out_position = p;
    out_normal = normalize_or_zero(mat3(o.normal_matrix) * in_normal);
#ifdef TEXTURED
    out_uv = in_uv;
    // A tangent is a direction along the surface: it goes with the model matrix.
    out_tangent = vec4(mat3(o.model) * in_tangent.xyz, in_tangent.w);
#endif
}
