#version 450
// An engine's own shader: a gradient tinted by a push constant, with a ring.
layout(location = 0) in vec2 uv;
layout(location = 0) out vec4 color;
layout(push_constant) uniform Push {
    vec4 tint;
} push;

void main() {
    float r = length(uv - vec2(0.5));
    float ring = smoothstep(0.30, 0.31, r) - smoothstep(0.34, 0.35, r);
    color = vec4(mix(vec3(uv, 0.5) * push.tint.rgb, vec3(1.0), ring), 1.0);
}
