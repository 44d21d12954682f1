#version 450
layout(location = 0) INTERP in vec3 in_color;
layout(location = 0) out vec4 out_color;

void main() {
    // Interpolating values in [0, 1] can overshoot by a rounding error (1.0000002 seen on
    // lavapipe); the stored value is a clamped intensity, so clamp again.
    out_color = vec4(clamp(in_color, 0.0, 1.0), 1.0);
}
