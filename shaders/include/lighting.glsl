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
};

SurfaceMaterial object_material(Object o) {
    return SurfaceMaterial(o.ka.rgb, o.kd.rgb, o.ks.rgb, o.params.x, uint(o.params.y));
}

vec3 normalize_or_zero(vec3 v) {
    float l = length(v);
    return l > 0.0 ? v / l : vec3(0.0);
}

// V at a camera-relative point: towards the eye at the origin, or constant (orthographic).
vec3 view_dir(vec3 p) {
    return frame.view_dir.w > 0.5 ? frame.view_dir.xyz : normalize_or_zero(-p);
}

float attenuation(vec3 k, float d) {
    return 1.0 / (k.x + k.y * d + k.z * d * d);
}

// x^0 = 1 by the spec; pow(0, n) is undefined in GLSL, so x <= 0 is 0 explicitly.
float specular_power(float x, float n) {
    if (n == 0.0) return 1.0;
    if (x <= 0.0) return 0.0;
    return pow(x, n);
}

float specular_term(vec3 n, vec3 l, vec3 v, float ndotl, SurfaceMaterial m) {
    if (ndotl <= 0.0) return 0.0;
    if (m.specular == SPECULAR_BLINN) {
        vec3 h = normalize_or_zero(l + v);
        return specular_power(max(dot(n, h), 0.0), m.shininess);
    }
    vec3 r = 2.0 * ndotl * n - l;
    return specular_power(max(dot(r, v), 0.0), m.shininess);
}

vec3 light_contribution(vec3 p, vec3 n, vec3 v, Light light, SurfaceMaterial m) {
    vec3 l;
    float f_att = 1.0;
    float emit = 1.0;
    if (uint(light.position.w) == LIGHT_DIRECTIONAL) {
        l = light.position.xyz;
    } else {
        vec3 to_light = light.position.xyz - p;
        float d = length(to_light);
        // A light exactly on the surface has no direction; it is taken as along N.
        l = d > 0.0 ? to_light / d : n;
        if (light.panel.w > 0.5) emit = max(dot(light.panel.xyz, -l), 0.0);
        f_att = attenuation(light.attenuation.xyz, d);
    }
    float ndotl = dot(n, l);
    if (ndotl <= 0.0 || emit <= 0.0) return vec3(0.0);
    float s = HAS_SPECULAR ? specular_term(n, l, v, ndotl, m) : 0.0;
    vec3 unattenuated = light.intensity.rgb * emit * (m.kd * ndotl + m.ks * s);
    // 0 * inf is 0 here: a channel that receives nothing stays 0 even at f_att = inf.
    return mix(unattenuated * f_att, vec3(0.0), equal(unattenuated, vec3(0.0)));
}

vec3 shade(vec3 p, vec3 n, vec3 v, SurfaceMaterial m, vec3 ambient) {
    vec3 i = m.ka * ambient;
    for (uint k = 0u; k < LIGHT_COUNT; ++k) {
        i += light_contribution(p, n, v, lights[k], m);
    }
    return i;
}

// The stored value: clamp(I, 0, 1) per channel; +inf stores 1, NaN stores 0.
vec3 store(vec3 i) {
    return mix(clamp(i, 0.0, 1.0), vec3(0.0), isnan(i));
}
