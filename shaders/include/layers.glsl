// Output layers beside colour (src/layers/mod.rs says what each one is). A layer shader is
// compiled once per LAYER_OUTPUTS = 1 ..= MAX_LAYER_OUTPUTS (build.rs): outputs at colour
// locations 1 ..= LAYER_OUTPUTS, so that a pipeline declares exactly the attachments its
// scene asked for, and specialization constants say which layer each location holds.
//
// Every value goes out as raw bits into an integer attachment (R32_UINT or
// R32G32B32A32_UINT): integer attachments resolve MSAA by taking sample 0, where a float one
// could only be averaged, and ids must never be averaged. The host reads floats back with
// f32::from_bits.

layout(constant_id = SPEC_LAYER_AT + 0) const uint LAYER_AT_1 = 0u;
layout(constant_id = SPEC_LAYER_AT + 1) const uint LAYER_AT_2 = 0u;
layout(constant_id = SPEC_LAYER_AT + 2) const uint LAYER_AT_3 = 0u;
layout(constant_id = SPEC_LAYER_AT + 3) const uint LAYER_AT_4 = 0u;
layout(constant_id = SPEC_LAYER_AT + 4) const uint LAYER_AT_5 = 0u;
layout(constant_id = SPEC_LAYER_AT + 5) const uint LAYER_AT_6 = 0u;
layout(constant_id = SPEC_NORMAL_CAMERA) const bool NORMAL_CAMERA = false;

// Whether a location holds the shadow layer: only then do shaders work out the fractions.
const bool SHADOW_LAYER = LAYER_AT_1 == LAYER_CODE_SHADOW || LAYER_AT_2 == LAYER_CODE_SHADOW
    || LAYER_AT_3 == LAYER_CODE_SHADOW || LAYER_AT_4 == LAYER_CODE_SHADOW
    || LAYER_AT_5 == LAYER_CODE_SHADOW || LAYER_AT_6 == LAYER_CODE_SHADOW;

// The value of layer `code` for the surface at camera-relative position p with shading
// normal n (world space) that receives `shadow` of each light with shadows: the same
// conversions as `Layers::write` in src/layers/mod.rs.
uvec4 layer_value(uint code, vec3 p, vec3 n, vec4 shadow) {
    if (code == LAYER_CODE_DEPTH) return uvec4(floatBitsToUint(dot(p, frame.forward.xyz)), 0u, 0u, 0u);
    if (code == LAYER_CODE_DISTANCE) return uvec4(floatBitsToUint(length(p)), 0u, 0u, 0u);
    if (code == LAYER_CODE_NORMAL) {
        vec3 m = NORMAL_CAMERA ? mat3(frame.view) * n : n;
        return uvec4(floatBitsToUint(m), 0u);
    }
    if (code == LAYER_CODE_POSITION) return uvec4(floatBitsToUint(p + frame.eye.xyz), 0u);
    if (code == LAYER_CODE_OBJECT_ID) return uvec4(push.object_index + 1u, 0u, 0u, 0u);
    if (code == LAYER_CODE_MATERIAL_ID) return uvec4(push.material_id, 0u, 0u, 0u);
    if (code == LAYER_CODE_SHADOW) return floatBitsToUint(shadow);
    return uvec4(0u);
}

// A build with no layer outputs (LAYER_OUTPUTS 0, the shadowed pipelines of a scene
// without layers) writes none.
#if LAYER_OUTPUTS >= 1
layout(location = 1) out uvec4 layer_1;
#endif
#if LAYER_OUTPUTS >= 2
layout(location = 2) out uvec4 layer_2;
#endif
#if LAYER_OUTPUTS >= 3
layout(location = 3) out uvec4 layer_3;
#endif
#if LAYER_OUTPUTS >= 4
layout(location = 4) out uvec4 layer_4;
#endif
#if LAYER_OUTPUTS >= 5
layout(location = 5) out uvec4 layer_5;
#endif
#if LAYER_OUTPUTS >= 6
layout(location = 6) out uvec4 layer_6;
#endif

// Writes every layer output of the fragment at camera-relative p with shading normal n,
// which receives `shadow` of each light with shadows (all of each without).
void write_layers(vec3 p, vec3 n, vec4 shadow) {
#if LAYER_OUTPUTS >= 1
    layer_1 = layer_value(LAYER_AT_1, p, n, shadow);
#endif
#if LAYER_OUTPUTS >= 2
    layer_2 = layer_value(LAYER_AT_2, p, n, shadow);
#endif
#if LAYER_OUTPUTS >= 3
    layer_3 = layer_value(LAYER_AT_3, p, n, shadow);
#endif
#if LAYER_OUTPUTS >= 4
    layer_4 = layer_value(LAYER_AT_4, p, n, shadow);
#endif
#if LAYER_OUTPUTS >= 5
    layer_5 = layer_value(LAYER_AT_5, p, n, shadow);
#endif
#if LAYER_OUTPUTS >= 6
    layer_6 = layer_value(LAYER_AT_6, p, n, shadow);
#endif
}
