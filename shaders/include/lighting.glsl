// The lighting equation, once, for every pipeline. Mirror: src/shading/lighting.rs — same
// function names, argument order and guards; change both together.
//
// I = K_a I_a + sum_lights f_att(d) I_p (K_d max(N.L, 0) + K_s S), clamped per channel.
// The Rust `shade` takes the ambient term and light list as arguments; here they are the
// Frame block and the Lights buffer of interface.glsl.

struct SurfaceMaterial {
    vec3 ka;
    vec3 kd;
    vec3 ks;
    float shininess;
    uint specular;
    bool constant;
};

// Whether the draw's material is a constant colour (MTL illum 0); a specialized pipeline none
// of whose materials is one folds the test away.
bool constant_material() {
    if (SPECIALIZED && !HAS_CONSTANT_MATERIAL) return false;
    return push.params.z > 0.5;
}

// The material of the object being drawn: baked, or from the push constants.
SurfaceMaterial object_material() {
    if (BAKED_MATERIAL) {
        return SurfaceMaterial(vec3(MATERIAL_KA_R, MATERIAL_KA_G, MATERIAL_KA_B),
                               vec3(MATERIAL_KD_R, MATERIAL_KD_G, MATERIAL_KD_B),
                               vec3(MATERIAL_KS_R, MATERIAL_KS_G, MATERIAL_KS_B),
                               MATERIAL_N, uint(push.params.y), constant_material());
    }
    return SurfaceMaterial(push.ka.rgb, push.kd.rgb, push.ks.rgb, push.params.x, uint(push.params.y),
                           constant_material());
}

// The stored value: clamp(I, 0, 1) per channel; +inf stores 1, NaN stores 0.
vec3 store(vec3 i) {
    return mix(clamp(i, 0.0, 1.0), vec3(0.0), isnan(i));
}

vec3 normalize_or_zero(vec3 v) {
    float l = length(v);
    return l > 0.0 ? v / l : vec3(0.0);
}

// V at a camera-relative point: towards the eye at the origin, or constant (orthographic).
vec3 view_dir(vec3 p) {
    return opaque(frame.view_dir.w) > 0.5 ? frame.view_dir.xyz : normalize_or_zero(-p);
}

const float FLT_MIN = 1.17549435e-38;
const float FLT_MAX = 3.40282347e38;

// K_c + K_l d + K_q d^2, at least FLT_MIN: Vulkan leaves x / 0 undefined and a subnormal
// denominator may be flushed to 0. light_contribution divides by it rather than multiplying
// by f_att = 1 / denominator, because f_att itself is subnormal (and may be flushed) once the
// denominator exceeds 8.5e37, while the quotient is not.
float attenuation_denominator(vec3 k, float d) {
    return max(k.x + k.y * d + k.z * d * d, FLT_MIN);
}

float attenuation(vec3 k, float d) {
    return 1.0 / attenuation_denominator(k, d);
}

// x^0 = 1 by the spec; pow(0, n) is undefined in GLSL, so x <= 0 is 0 explicitly.
float specular_power(float x, float n) {
    if (n == 0.0) return 1.0;
    if (x <= 0.0) return 0.0;
    return pow(x, n);
}

float specular_term(vec3 n, vec3 l, vec3 v, float ndotl, SurfaceMaterial m) {
    if (ndotl <= 0.0) return 0.0;
    uint model = (SPECIALIZED && SPECULAR_MODEL != SPECULAR_PER_OBJECT) ? SPECULAR_MODEL : m.specular;
    if (model == SPECULAR_BLINN) {
        vec3 h = normalize_or_zero(l + v);
        return specular_power(max(dot(n, h), 0.0), m.shininess);
    }
    vec3 r = 2.0 * ndotl * n - l;
    return specular_power(max(dot(r, v), 0.0), m.shininess);
}

// glTF's spot factor for the unit direction from the light towards the point:
// clamp((cos angle - cos outer) * scale, 0, 1)^2. Mirror: `Cone::factor` in src/scene/light.rs.
float spot_factor(Light light, vec3 from_light) {
    float t = clamp((dot(light.panel.xyz, from_light) - light.panel.w) * light.intensity.w, 0.0, 1.0);
    return t * t;
}

// `kind` is LIGHT_POINT, LIGHT_DIRECTIONAL, LIGHT_PANEL or LIGHT_SPOT. The specialized loops in `shade`
// pass it as a constant, so the branches on it (and on HAS_*) fold away.
// Where a light is from p with normal n: the unit vector l towards it, what its term is
// divided by (1 for a directional light, or without attenuation) and how much the sample
// emits towards p (a rect sample's cosine, a spot's cone factor, else 1).
void light_geometry(vec3 p, vec3 n, Light light, uint kind, out vec3 l, out float denominator,
                    out float emit) {
    denominator = 1.0;
    emit = 1.0;
    if (kind == LIGHT_DIRECTIONAL) {
        l = light.position.xyz;
    } else {
        vec3 to_light = light.position.xyz - p;
        float d = length(to_light);
        // A light exactly on the surface has no direction; it is taken as along N.
        l = d > 0.0 ? to_light / d : n;
        if (kind == LIGHT_PANEL) emit = max(dot(light.panel.xyz, -l), 0.0);
        if (kind == LIGHT_SPOT) emit = spot_factor(light, -l);
        if (!SPECIALIZED || HAS_ATTENUATION) denominator = attenuation_denominator(light.attenuation.xyz, d);
    }
}

// unattenuated / denominator saturated at cap, and 0 wherever unattenuated is 0 (0 * inf is
// 0: a channel that receives nothing stays 0 even at f_att = inf).
vec3 attenuated(vec3 unattenuated, float denominator, float cap) {
    return mix(min(unattenuated / denominator, vec3(cap)), vec3(0.0), equal(unattenuated, vec3(0.0)));
}

vec3 light_contribution(vec3 p, vec3 n, vec3 v, Light light, SurfaceMaterial m, uint kind) {
    vec3 l;
    float denominator;
    float emit;
    light_geometry(p, n, light, kind, l, denominator, emit);
    float ndotl = dot(n, l);
    if (ndotl <= 0.0 || emit <= 0.0) return vec3(0.0);
    float s = (!SPECIALIZED || HAS_SPECULAR) ? specular_term(n, l, v, ndotl, m) : 0.0;
    // Capped at FLT_MAX: near the largest intensities the product overflows, and an infinite
    // numerator must never meet an infinite denominator.
    vec3 unattenuated = min(light.intensity.rgb * emit * (m.kd * ndotl + m.ks * s), vec3(FLT_MAX));
    // 0 * inf is 0 here: a channel that receives nothing stays 0 even at f_att = inf.
    // Every term is >= 0, so one >= 1 stores 1 whatever is added: saturating each light's term
    // at 1 changes no stored value and keeps the sum finite.
    return attenuated(unattenuated, denominator, 1.0);
}

#ifdef SHADOWS
#include "shadows.glsl"
#endif
#if defined(SHADOWS) && defined(LIGHT_PER_FRAGMENT)
// Phong's fragments scale each sample's term by how much of it reaches them
// (shadows.glsl). Specialized, one loop per kind as in `shade`, so each light is baked and
// its kind's branches fold away (a kind with no lights costs compile time only, and the
// area kinds are only in the build with area lights); generic, one loop over every sample,
// each one's kind from its buffer entry. Mirror: `shade_visible` in lighting.rs.
uint sample_count();
vec3 visible_term(uint k, vec3 p, vec3 n, vec3 v, Light l, SurfaceMaterial m, uint kind) {
    vec3 term = light_contribution(p, n, v, l, m, kind);
    return all(equal(term, vec3(0.0))) ? term : sample_visibility(k, l, p) * term;
}
vec3 shade_visible(vec3 p, vec3 n, vec3 v, SurfaceMaterial m, vec3 ambient) {
    if (m.constant) return m.kd;
    vec3 i = m.ka * ambient;
    if (SPECIALIZED) {
        uint base = 0u;
        for (uint k = 0u; k < POINT_LIGHTS; ++k) i += visible_term(base + k, p, n, v, point_light(base + k, k), m, LIGHT_POINT);
        base += POINT_LIGHTS;
        for (uint k = 0u; k < DIRECTIONAL_LIGHTS; ++k) i += visible_term(base + k, p, n, v, directional_light(base + k, k), m, LIGHT_DIRECTIONAL);
        base += DIRECTIONAL_LIGHTS;
#ifdef AREA_LIGHTS
        for (uint k = 0u; k < RECT_SAMPLES; ++k) i += visible_term(base + k, p, n, v, light_sample(base + k), m, LIGHT_PANEL);
        for (uint k = 0u; k < TUBE_SAMPLES; ++k) i += visible_term(base + RECT_SAMPLES + k, p, n, v, light_sample(base + RECT_SAMPLES + k), m, LIGHT_POINT);
#endif
        base += RECT_SAMPLES + TUBE_SAMPLES;
        for (uint k = 0u; k < SPOT_LIGHTS; ++k) i += visible_term(base + k, p, n, v, light_sample(base + k), m, LIGHT_SPOT);
    } else {
        for (uint k = 0u; k < sample_count(); ++k) {
            Light l = light_sample(k);
            i += visible_term(k, p, n, v, l, m, uint(opaque(l.position.w)));
        }
    }
    return i;
}
#endif

// Lights are summed in buffer order (points, directionals, rect samples, tube samples, spots), the
// order of the Rust mirror's sample list, on both paths.
vec3 shade(vec3 p, vec3 n, vec3 v, SurfaceMaterial m, vec3 ambient) {
#if defined(SHADOWS) && defined(LIGHT_PER_FRAGMENT)
    return shade_visible(p, n, v, m, ambient);
#endif
    // A constant colour (MTL illum 0) is K_d, unlit.
    if (m.constant) return m.kd;
    // K_a <= 1 and I_a <= FLT_MAX (validated), so the ambient term is finite.
    vec3 i = m.ka * ambient;
    if (SPECIALIZED) {
        uint base = 0u;
        for (uint k = 0u; k < POINT_LIGHTS; ++k) i += light_contribution(p, n, v, point_light(base + k, k), m, LIGHT_POINT);
        base += POINT_LIGHTS;
        for (uint k = 0u; k < DIRECTIONAL_LIGHTS; ++k) i += light_contribution(p, n, v, directional_light(base + k, k), m, LIGHT_DIRECTIONAL);
        base += DIRECTIONAL_LIGHTS;
#ifdef AREA_LIGHTS
        // Only in the build for scenes with area lights (build.rs): elsewhere these loops,
        // whose counts are 0, would still be compiled by the driver before it drops them.
        for (uint k = 0u; k < RECT_SAMPLES; ++k) i += light_contribution(p, n, v, light_sample(base + k), m, LIGHT_PANEL);
        for (uint k = 0u; k < TUBE_SAMPLES; ++k) i += light_contribution(p, n, v, light_sample(base + RECT_SAMPLES + k), m, LIGHT_POINT);
#endif
        base += RECT_SAMPLES + TUBE_SAMPLES;
        for (uint k = 0u; k < SPOT_LIGHTS; ++k) i += light_contribution(p, n, v, light_sample(base + k), m, LIGHT_SPOT);
    } else {
        for (uint k = 0u; k < opaque(frame.counts.x); ++k) {
            Light light = lights[k];
            i += light_contribution(p, n, v, light, m, uint(light.position.w));
        }
    }
    return i;
}

#ifdef SHADOWS
// Every light sample in buffer order, however the pipeline is specialized: what the loops
// over lights with shadows run over (each sample's kind from its buffer entry, so one loop
// serves every kind).
uint sample_count() {
    return SPECIALIZED ? POINT_LIGHTS + DIRECTIONAL_LIGHTS + RECT_SAMPLES + TUBE_SAMPLES + SPOT_LIGHTS
                       : opaque(frame.counts.x);
}

// The shadow slot of a sample of a light with shadows (its place among them).
uint shadow_slot(Light l) {
    return uint(opaque(l.attenuation.w)) - 1u;
}

// What flat and Gouraud shading keep per light with shadows: the stored value and each
// slot's share store(I) - store(I - T_k) of it. Mirror: `shade_shares` in lighting.rs.
void shade_shares(vec3 p, vec3 n, vec3 v, SurfaceMaterial m, vec3 ambient, out vec3 stored,
                  out vec3 share[MAX_SHADOWED_LIGHTS]) {
    vec3 i = shade(p, n, v, m, ambient);
    stored = store(i);
    vec3 terms[MAX_SHADOWED_LIGHTS];
    for (uint k = 0u; k < MAX_SHADOWED_LIGHTS; ++k) terms[k] = vec3(0.0);
    if (!m.constant) {
        for (uint k = 0u; k < sample_count(); ++k) {
            Light l = light_sample(k);
            if (opaque(l.attenuation.w) == 0.0) continue;
            terms[shadow_slot(l)] += light_contribution(p, n, v, l, m, uint(opaque(l.position.w)));
        }
    }
    for (uint k = 0u; k < MAX_SHADOWED_LIGHTS; ++k) share[k] = stored - store(i - terms[k]);
}

// Per shadow slot, the fraction of its light's samples that reach p (1 for an unused
// slot). Mirror: `light_fractions` in visibility.rs.
vec4 light_fractions(vec3 p) {
    vec4 sum = vec4(0.0);
    vec4 count = vec4(0.0);
    for (uint k = 0u; k < sample_count(); ++k) {
        Light l = light_sample(k);
        if (opaque(l.attenuation.w) == 0.0) continue;
        uint slot = shadow_slot(l);
        sum[slot] += sample_visibility(k, l, p);
        count[slot] += 1.0;
    }
    return mix(vec4(1.0), sum / max(count, vec4(1.0)), greaterThan(count, vec4(0.0)));
}

// `stored` less what of each light with shadows the point does not receive.
// Mirror: `Shares::store`.
vec3 shared_store(vec3 stored, vec3 share[MAX_SHADOWED_LIGHTS], vec4 fractions) {
    vec3 i = stored;
    for (uint k = 0u; k < SHADOWED_LIGHTS; ++k) i -= (1.0 - fractions[k]) * share[k];
    return store(i);
}
#endif

#ifdef TEXTURED
// Maps that multiply K_a, K_d and K_s after the lighting has run (flat and Gouraud, whose
// fragments sample them) need the equation in parts: the ambient term A, the diffuse sum D
// and the specular sum S, so that a fragment stores store(T_a A + T_d D + T_s S). Each
// light's terms are capped at PART_CAP = 2^64 instead of 1, since a map scales them after:
// a filtered texel is 0 or at least 2^-40 (UNORM16 texels, weights of 8 subtexel and
// mipmap bits), so a capped term times T still stores 1 wherever the uncapped one would.
// Mirror: `light_parts` and `shade_parts` in src/shading/lighting.rs.
const float PART_CAP = 18446744073709551616.0;

void light_parts(vec3 p, vec3 n, vec3 v, Light light, SurfaceMaterial m, uint kind,
                 inout vec3 diffuse, inout vec3 specular) {
    vec3 l;
    float denominator;
    float emit;
    light_geometry(p, n, light, kind, l, denominator, emit);
    float ndotl = dot(n, l);
    if (ndotl <= 0.0 || emit <= 0.0) return;
    float s = (!SPECIALIZED || HAS_SPECULAR) ? specular_term(n, l, v, ndotl, m) : 0.0;
    vec3 d_un = min(light.intensity.rgb * emit * (m.kd * ndotl), vec3(FLT_MAX));
    vec3 s_un = min(light.intensity.rgb * emit * (m.ks * s), vec3(FLT_MAX));
    diffuse += attenuated(d_un, denominator, PART_CAP);
    specular += attenuated(s_un, denominator, PART_CAP);
}

// `shade` in three parts (see above), over the same lights in the same order.
void shade_parts(vec3 p, vec3 n, vec3 v, SurfaceMaterial m, vec3 ambient,
                 out vec3 a, out vec3 diffuse, out vec3 specular) {
    a = vec3(0.0);
    diffuse = vec3(0.0);
    specular = vec3(0.0);
    // A constant colour (MTL illum 0) is K_d, unlit, and a map of K_d still multiplies it.
    if (m.constant) {
        diffuse = m.kd;
        return;
    }
    a = m.ka * ambient;
    if (SPECIALIZED) {
        uint base = 0u;
        for (uint k = 0u; k < POINT_LIGHTS; ++k) light_parts(p, n, v, point_light(base + k, k), m, LIGHT_POINT, diffuse, specular);
        base += POINT_LIGHTS;
        for (uint k = 0u; k < DIRECTIONAL_LIGHTS; ++k) light_parts(p, n, v, directional_light(base + k, k), m, LIGHT_DIRECTIONAL, diffuse, specular);
        base += DIRECTIONAL_LIGHTS;
#ifdef AREA_LIGHTS
        for (uint k = 0u; k < RECT_SAMPLES; ++k) light_parts(p, n, v, light_sample(base + k), m, LIGHT_PANEL, diffuse, specular);
        for (uint k = 0u; k < TUBE_SAMPLES; ++k) light_parts(p, n, v, light_sample(base + RECT_SAMPLES + k), m, LIGHT_POINT, diffuse, specular);
#endif
        base += RECT_SAMPLES + TUBE_SAMPLES;
        for (uint k = 0u; k < SPOT_LIGHTS; ++k) light_parts(p, n, v, light_sample(base + k), m, LIGHT_SPOT, diffuse, specular);
    } else {
        for (uint k = 0u; k < opaque(frame.counts.x); ++k) {
            Light light = lights[k];
            light_parts(p, n, v, light, m, uint(light.position.w), diffuse, specular);
        }
    }
}
#ifdef SHADOWS
// Each shadow slot's diffuse and specular terms, which a fragment takes from the parts' sums
// by what of the light it does not receive. Mirror: `shade_part_shares` in lighting.rs.
void shade_part_shares(vec3 p, vec3 n, vec3 v, SurfaceMaterial m,
                       out vec3 diffuse[MAX_SHADOWED_LIGHTS], out vec3 specular[MAX_SHADOWED_LIGHTS]) {
    for (uint k = 0u; k < MAX_SHADOWED_LIGHTS; ++k) {
        diffuse[k] = vec3(0.0);
        specular[k] = vec3(0.0);
    }
    if (m.constant) return;
    for (uint k = 0u; k < sample_count(); ++k) {
        Light l = light_sample(k);
        if (opaque(l.attenuation.w) == 0.0) continue;
        uint slot = shadow_slot(l);
        light_parts(p, n, v, l, m, uint(opaque(l.position.w)), diffuse[slot], specular[slot]);
    }
}
#endif
#endif
