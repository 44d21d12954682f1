// The shadow pass (shadows.rs): depth only, from one view of a light. The object's uniform
// block is the main pass's (phong.wgsl), of which this reads the model matrix.

struct Object {
    model: mat4x4<f32>,
};

@group(0) @binding(0) var<uniform> view: mat4x4<f32>;
@group(1) @binding(0) var<uniform> object: Object;

@vertex
fn vs_shadow(@location(0) position: vec3<f32>) -> @builtin(position) vec4<f32> {
    return view * vec4<f32>((object.model * vec4<f32>(position, 1.0)).xyz, 1.0);
}
