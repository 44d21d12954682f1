// Shadow maps read back (docs/shadows.md; src/gpu/shadow.rs makes them). Only the
// _SHADOWED builds of the shaders (build.rs) have this file, so a scene without shadows
// runs none of it. Mirror: src/shading/shadow_maps.rs (the bias, the filters, the reading)
// and src/shading/shadow_views.rs (the views and their cube faces).
//
// Light sample i has the entry shadow_view(i): one view, or a cube's six faces in one entry
// (the source, the faces' window and each face's layer; every face's axes are fixed, so its
// projection is worked out here rather than loaded, which would take a fragment-dependent
// load of a matrix). The entries are read from a uniform block where they fit, as the
// lights are: lavapipe loads uniforms far faster than storage buffers. A view's depth is
// stored reversed in one layer of one of two arrays (the lights' maps, and the quadrature
// points' smaller ones), in its top-left resolution x resolution texels; a view with no map
// (layer < 0) and a point outside a view's window are lit.

struct ShadowView {
    mat4 clip;      // camera-relative world -> the map's clip space (reversed depth); a cube:
                    // [0] the source and near, [1].x the faces' window (tangent), [2] and
                    // [3].xy each face's layer (< 0: none)
    vec4 params;    // x: layer (< 0: no map); y: SHADOW_VIEW_*; z: a texel's world size
                    // (orthographic) or its size per unit of depth (perspective); w: the
                    // depth format's error in world units (orthographic) or per unit of
                    // depth (perspective)
    vec4 info;      // x: resolution; y: which array (0 lights, 1 quadrature points)
};

layout(set = 2, binding = BINDING_SHADOW_VIEWS, std430) readonly buffer ShadowViews {
    ShadowView shadow_views[];
};
layout(set = 2, binding = BINDING_SHADOW_VIEWS_UNIFORM, std140) uniform ShadowViewsUniform {
    ShadowView shadow_views_uniform[SHADOW_VIEW_UNIFORM_CAPACITY];
};
layout(constant_id = SPEC_SHADOW_VIEWS_UNIFORM) const bool SHADOW_VIEWS_UNIFORM = false;

ShadowView shadow_view(uint i) {
    if (SHADOW_VIEWS_UNIFORM) return shadow_views_uniform[i];
    return shadow_views[i];
}
layout(set = 2, binding = BINDING_SHADOW_MAPS) uniform sampler2DArray shadow_maps;
layout(set = 2, binding = BINDING_SHADOW_SAMPLE_MAPS) uniform sampler2DArray shadow_sample_maps;

layout(constant_id = SPEC_SHADOW_FILTER) const uint SHADOW_FILTER = SHADOW_FILTER_PCF;
layout(constant_id = SPEC_SHADOWED_LIGHTS) const uint SHADOWED_LIGHTS = 0u;
layout(constant_id = SPEC_SHADOW_ARRAYS) const uint SHADOW_ARRAYS = 3u;

// Each cube face's map axes (right, up) about its forward axis, face 2a + s looking along
// +axis a (s = 0) or -axis a. Mirror: `frame` in shadow_views.rs, for those six axes.
const vec3 CUBE_RIGHT[6] = vec3[6](vec3(0, 0, -1), vec3(0, 0, 1), vec3(0, 0, 1), vec3(0, 0, -1),
                                   vec3(1, 0, 0), vec3(-1, 0, 0));
const vec3 CUBE_UP[6] = vec3[6](vec3(0, 1, 0), vec3(0, 1, 0), vec3(1, 0, 0), vec3(1, 0, 0),
                                vec3(0, 1, 0), vec3(0, 1, 0));

// The geometric normal the bias moves a point along (set by main, which can take
// derivatives, before it shades).
vec3 shadow_normal = vec3(0.0);

// The face 2a + s of direction d: a its largest coordinate's axis (ties to the lower axis),
// s 1 where that coordinate is negative. Mirror: `cube_face` in shadow_views.rs.
uint cube_face(vec3 d) {
    vec3 a = abs(d);
    uint axis = (a.x >= a.y && a.x >= a.z) ? 0u : (a.y >= a.z ? 1u : 2u);
    return 2u * axis + (d[axis] < 0.0 ? 1u : 0u);
}

#ifdef SHEEN_FRAGMENT
// The unit normal of the triangle at a fragment, from the derivatives of its
// camera-relative position (exact for a planar triangle: helpers lie on its plane too),
// turned to the side of the shading normal n; n where the triangle is seen edge-on.
vec3 geometric_normal(vec3 p, vec3 n) {
    vec3 g = cross(dFdx(p), dFdy(p));
    float l = length(g);
    if (!(l > 0.0)) return n;
    g /= l;
    return dot(g, n) < 0.0 ? -g : g;
}
#endif

// The footprint's farthest texel centre, in texels: sqrt(2)/2 for hard, 2 sqrt(2) for pcf.
// Mirror: `footprint`.
float shadow_footprint() {
    return SHADOW_FILTER == SHADOW_FILTER_HARD ? 0.70710678 : 2.82842712;
}

// The distance the point looked up is moved along g (unit) in a map of axis `axis` (unit)
// for a texel of `texel` world units, a depth error of e and a ray at cos_ray to the axis.
// Mirror: `normal_offset`.
float normal_offset(vec3 g, vec3 axis, float texel, float e, float cos_ray) {
    float c = min(abs(dot(g, axis)), 1.0);
    float s = sqrt(max(1.0 - c * c, 0.0));
    return texel * (shadow_footprint() + 0.5) * s + 2.0 * e / max(cos_ray, 0.25);
}

// The 4x4 weights of pcf along one axis for texel coordinate t: texels floor(t - 1/2) - 1
// + k, weighted 1 - f, 1, 1, f (of 3), f the fraction of t - 1/2 to 1/256 of a texel as a
// sampler's bilinear weights are, so every product and sum of them is exact and a footprint
// that lets the point through everywhere gives exactly 1. Mirror: `pcf_weights`.
void pcf_weights(float t, out int first, out vec4 w) {
    float s = t - 0.5;
    float base = floor(s);
    float f = round((s - base) * 256.0) / 256.0;
    first = int(base) - 1;
    w = vec4(1.0 - f, 1.0, 1.0, f);
}

// The stored depth of texel t of a layer of one of the two arrays. Where the scene has maps
// in one array only (SHADOW_ARRAYS), that one is read unconditionally.
float shadow_texel(uint array, ivec3 t) {
    if (SHADOW_ARRAYS == 1u) return texelFetch(shadow_maps, t, 0).r;
    if (SHADOW_ARRAYS == 2u) return texelFetch(shadow_sample_maps, t, 0).r;
    return array == 0u ? texelFetch(shadow_maps, t, 0).r : texelFetch(shadow_sample_maps, t, 0).r;
}

// 1 where the texel's stored depth lets the reference through (nothing nearer the light);
// a texel past the map's edge holds nothing (every caster that matters projects inside it).
float shadow_compare(uint array, ivec2 t, int layer, int res, float reference) {
    if (any(lessThan(t, ivec2(0))) || any(greaterThanEqual(t, ivec2(res)))) return 1.0;
    return shadow_texel(array, ivec3(t, layer)) <= reference ? 1.0 : 0.0;
}

// How much of light sample i (`light`) reaches camera-relative p, whose geometric normal
// is shadow_normal: 1 or 0 for hard, the pcf-weighted share of the footprint's texels that
// let it through for pcf; 1 for a sample without shadows and on an object that does not
// receive them. Mirror: `MapMirror::visibility`.
float sample_visibility(uint i, Light light, vec3 p) {
    if (opaque(light.attenuation.w) == 0.0 || push.receive_shadows == 0u) return 1.0;
    ShadowView v = shadow_view(i);
    // Every branch on a view or light value reads it through opaque() (interface.glsl).
    float kind = opaque(v.params.y);
    if (opaque(v.params.x) < 0.0) return 1.0;
    vec3 l = uint(opaque(light.position.w)) == LIGHT_DIRECTIONAL ? light.position.xyz
                                                         : normalize_or_zero(light.position.xyz - p);
    vec3 g = dot(shadow_normal, l) < 0.0 ? -shadow_normal : shadow_normal;
    float layer_f;
    vec4 c;
    if (kind == SHADOW_VIEW_CUBE) {
        // The face of the point's direction from the source, its axes fixed.
        vec3 source = v.clip[0].xyz;
        uint face = cube_face(p - source);
        layer_f = face < 4u ? v.clip[2][face] : v.clip[3][face - 4u];
        if (opaque(layer_f) < 0.0) return 1.0;
        vec3 forward = vec3(0.0);
        forward[face / 2u] = (face % 2u) == 0u ? 1.0 : -1.0;
        float z = dot(p - source, forward);
        float cos_ray = z / max(length(p - source), FLT_MIN);
        float offset = normal_offset(g, forward, v.params.z * z, v.params.w * z, cos_ray);
        vec3 d = p + g * offset - source;
        float tan_half = v.clip[1].x;
        c = vec4(dot(d, CUBE_RIGHT[face]) / tan_half, dot(d, CUBE_UP[face]) / tan_half,
                 v.clip[0].w, dot(d, forward));
    } else {
        layer_f = v.params.x;
        bool perspective = kind != SHADOW_VIEW_ORTHOGRAPHIC;
        // The map's axis: a perspective clip matrix's w row, an orthographic one's z row
        // (reversed, and scaled by the depth range).
        vec3 axis = perspective ? vec3(v.clip[0][3], v.clip[1][3], v.clip[2][3])
                                : -normalize(vec3(v.clip[0][2], v.clip[1][2], v.clip[2][2]));
        float z = perspective ? (v.clip * vec4(p, 1.0)).w : 1.0;
        float cos_ray = perspective ? z / max(length(p - light.position.xyz), FLT_MIN) : 1.0;
        float offset = normal_offset(g, axis, v.params.z * z, v.params.w * z, cos_ray);
        c = v.clip * vec4(p + g * offset, 1.0);
    }
    if (!(c.w > 0.0)) return 1.0;
    vec3 ndc = c.xyz / c.w;
    float res = v.info.x;
    vec2 t = (ndc.xy + 1.0) * 0.5 * res;
    if (any(lessThan(t, vec2(0.0))) || any(greaterThan(t, vec2(res)))) return 1.0;
    uint array = uint(opaque(v.info.y));
    int layer = int(layer_f);
    int n = int(res);
    if (SHADOW_FILTER == SHADOW_FILTER_HARD) {
        return shadow_compare(array, ivec2(floor(t)), layer, n, ndc.z);
    }
    int fx, fy;
    vec4 wx, wy;
    pcf_weights(t.x, fx, wx);
    pcf_weights(t.y, fy, wy);
    // The lit taps' share of the weight (9 in all): exact sums, so 1 where every tap lets
    // the point through and 0 where none does.
    float lit = 0.0;
    for (int j = 0; j < 4; ++j) {
        for (int k = 0; k < 4; ++k) {
            lit += wx[k] * wy[j] * shadow_compare(array, ivec2(fx + k, fy + j), layer, n, ndc.z);
        }
    }
    return lit / 9.0;
}
