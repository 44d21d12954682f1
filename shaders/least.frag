#version 450
// The least draw's colour (gpu::core::Context::draw_least): opaque black.
layout(location = 0) out vec4 out_color;

void main() {
    out_color = vec4(0.0, 0.0, 0.0, 1.0);
}
