#version 450
// The shadow pass (src/gpu/shadow.rs): a caster's vertices into one shadow map's clip space
// (src/shading/shadow_views.rs), depth only, reversed. The push constants are the map's clip
// matrix times the object's model matrix, composed in f64 on the host.

layout(location = 0) in vec3 in_position;

layout(push_constant, std430) uniform ShadowPush {
    mat4 clip_from_object;
} push;

void main() {
    gl_Position = push.clip_from_object * vec4(in_position, 1.0);
}
