#version 450
// The least draw's colour (src/gpu/least_draw.rs): opaque black.
layout(location = 0) out vec4 out_color;

void main() {
    out_color = vec4(0.0, 0.0, 0.0, 1.0);
}
