#version 450
// phong.frag with output layers (layers.glsl): the normal the model ran with. Its vertex
// shader is phong.vert, which already passes the position and normal on. The _SHADOWED
// builds (shadows.glsl), with 0 layers or more, are every shadowed Phong pipeline's: each
// light sample's term scaled by how much of it reaches the fragment.
#define LIGHT_PER_FRAGMENT
#include "interface.glsl"
#include "lighting.glsl"
#include "layers.glsl"
#ifdef TEXTURED
#include "texture.glsl"
layout(location = 4) INTERP in vec2 in_uv;
layout(location = 5) INTERP in vec4 in_tangent;
#endif

layout(location = 0) INTERP in vec3 in_position;
layout(location = 1) INTERP in vec3 in_normal;
layout(location = 0) out vec4 out_color;

void main() {
    vec3 n = normalize_or_zero(in_normal);
#ifdef SHADOWS
    // Derivatives before anything may discard.
    shadow_normal = geometric_normal(in_position, n);
#endif
    SurfaceMaterial m = object_material();
#ifdef TEXTURED
    // The normal layer is the mapped normal, the one the model runs with.
    vec2 st = map_st(in_uv);
    if (cut_out(st)) discard;
    m = mapped_material(m, st);
    n = mapped_normal(n, in_tangent, st);
#endif
    out_color = vec4(store(shade(in_position, n, view_dir(in_position), m, frame.ambient.rgb)), 1.0);
#ifdef SHADOWS
    write_layers(in_position, n, SHADOW_LAYER ? light_fractions(in_position) : vec4(1.0));
#else
    write_layers(in_position, n, vec4(1.0));
#endif
}
