#version 450
// flat.frag with output layers (layers.glsl): the polygon's normal, as flat shading uses it.
#include "interface.glsl"
#include "layers.glsl"

layout(location = 0) flat in vec3 in_color;
layout(location = 1) INTERP in vec3 in_position;
layout(location = 2) flat in vec3 in_normal;
layout(location = 0) out vec4 out_color;

void main() {
    out_color = vec4(in_color, 1.0);
    write_layers(in_position, in_normal);
}
