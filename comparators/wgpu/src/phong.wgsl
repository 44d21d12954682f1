// Phong shading per fragment, the equation of sheen's scene-format spec, section 2:
//   I = Ka Ia + sum over lights of f_att(d) Ip (Kd max(N.L, 0) + Ks S), clamped to [0, 1],
//   S = max(R.V, 0)^n with R = 2 (N.L) N - L ("phong") or max(N.H, 0)^n ("blinn"),
//   S = 0 where N.L <= 0, x^0 = 1, f_att = 1 / (Kc + Kl d + Kq d^2), 1 for directional.
// Everything is in camera-relative world space: the eye is at the origin.
//
// A light with shadows contributes its diffuse and specular terms times the share of the
// shadow map's comparisons that the point passes (shadows.rs; 1 on an object that does not
// receive shadows).
//
// The light counts, and whether any light has shadows, are pipeline-overridable constants
// (WebGPU's specialization constants) when SPECIALIZED is true, so the loops have constant
// trip counts and a scene without shadows has no lookup; otherwise they are read from the
// uniform block at run time, the generic pipeline. Nothing else is specialized:
// intensities, attenuation and material always come from the uniform blocks.
override SPECIALIZED: bool = false;
override POINT_LIGHTS: u32 = 0u;
override DIRECTIONAL_LIGHTS: u32 = 0u;
override SHADOWS: bool = false;

struct Light {
    position: vec4<f32>,     // xyz: position, or unit vector towards a directional light;
                             // w: 0 for a point light, 1 for a directional one
    intensity: vec4<f32>,    // rgb: Ip
    attenuation: vec4<f32>,  // xyz: Kc, Kl, Kq
    shadow: vec4<i32>,       // x: its first shadow view, -1 without shadows
};

struct Frame {
    view_proj: mat4x4<f32>,
    ambient: vec4<f32>,         // rgb: Ia
    counts: vec4<u32>,          // x: point lights; y: directional lights; z: 1 with shadows
    lights: array<Light, 8>,    // the point lights, then the directional ones
    shadow_views: array<mat4x4<f32>, 24>, // camera-relative world to each map's clip space
};

struct Object {
    model: mat4x4<f32>,
    normal_matrix: mat4x4<f32>, // inverse transpose of model's 3x3, in columns 0..2
    ka: vec4<f32>,
    kd: vec4<f32>,
    ks: vec4<f32>,              // w: shininess n
    flags: vec4<u32>,           // x: 1 for blinn; y: 1 where it receives shadows
};

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var shadow_maps: texture_depth_2d_array;
@group(0) @binding(2) var shadow_sampler: sampler_comparison;
@group(1) @binding(0) var<uniform> object: Object;

struct Varyings {
    @builtin(position) clip: vec4<f32>,
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
};

fn normalize_or_zero(v: vec3<f32>) -> vec3<f32> {
    let l = length(v);
    return select(vec3<f32>(0.0), v / l, l > 0.0);
}

@vertex
fn vs_main(@location(0) position: vec3<f32>, @location(1) normal: vec3<f32>) -> Varyings {
    let p = (object.model * vec4<f32>(position, 1.0)).xyz;
    let m = object.normal_matrix;
    var out: Varyings;
    out.clip = frame.view_proj * vec4<f32>(p, 1.0);
    out.position = p;
    out.normal = normalize_or_zero(mat3x3<f32>(m[0].xyz, m[1].xyz, m[2].xyz) * normal);
    return out;
}

fn specular_power(x: f32, n: f32) -> f32 {
    if n == 0.0 { return 1.0; }
    if x <= 0.0 { return 0.0; }
    return pow(x, n);
}

// The fragment's Kd: the material's (a textured scene's shader replaces this function with
// one that multiplies it by the map; see textured_source in main.rs).
fn surface_kd(in: Varyings) -> vec3<f32> {
    return object.kd.rgb;
}

// Kd max(N.L, 0) + Ks S for a unit L towards the light; 0 where N.L <= 0.
fn reflected(n: vec3<f32>, l: vec3<f32>, v: vec3<f32>, kd: vec3<f32>) -> vec3<f32> {
    let ndotl = dot(n, l);
    if ndotl <= 0.0 { return vec3<f32>(0.0); }
    var s: f32;
    if object.flags.x == 1u {
        s = specular_power(max(dot(n, normalize_or_zero(l + v)), 0.0), object.ks.w);
    } else {
        s = specular_power(max(dot(2.0 * ndotl * n - l, v), 0.0), object.ks.w);
    }
    return kd * ndotl + object.ks.rgb * s;
}

// The share of the light that reaches p, from its shadow map: a point light's view is the
// face along the largest coordinate of the direction from the light (+x, -x, +y, -y, +z, -z).
fn visibility(light: Light, p: vec3<f32>) -> f32 {
    if light.shadow.x < 0 || object.flags.y == 0u { return 1.0; }
    var view = u32(light.shadow.x);
    if light.position.w == 0.0 {
        let d = p - light.position.xyz;
        let a = abs(d);
        if a.x >= a.y && a.x >= a.z {
            view += select(1u, 0u, d.x > 0.0);
        } else if a.y >= a.z {
            view += select(3u, 2u, d.y > 0.0);
        } else {
            view += select(5u, 4u, d.z > 0.0);
        }
    }
    let h = frame.shadow_views[view] * vec4<f32>(p, 1.0);
    if h.w <= 0.0 { return 1.0; }
    // Texture rows grow downwards, clip y upwards.
    let uv = 0.5 * (h.xy / h.w * vec2<f32>(1.0, -1.0) + 1.0);
    return textureSampleCompareLevel(shadow_maps, shadow_sampler, uv, view, h.z / h.w);
}

@fragment
fn fs_main(in: Varyings) -> @location(0) vec4<f32> {
    let n = normalize_or_zero(in.normal);
    let v = normalize_or_zero(-in.position);
    let kd = surface_kd(in);
    let points = select(frame.counts.x, POINT_LIGHTS, SPECIALIZED);
    let directionals = select(frame.counts.y, DIRECTIONAL_LIGHTS, SPECIALIZED);
    let shadows = select(frame.counts.z == 1u, SHADOWS, SPECIALIZED);
    var i = object.ka.rgb * frame.ambient.rgb;
    for (var k = 0u; k < points; k++) {
        let light = frame.lights[k];
        let to_light = light.position.xyz - in.position;
        let d = length(to_light);
        // A light exactly on the surface has no direction; it is taken as along N, as sheen.
        let l = select(n, to_light / d, d > 0.0);
        let a = light.attenuation.xyz;
        let denominator = max(a.x + a.y * d + a.z * d * d, 1.17549435e-38);
        var term = light.intensity.rgb * reflected(n, l, v, kd);
        if shadows { term *= visibility(light, in.position); }
        i += term / denominator;
    }
    for (var k = 0u; k < directionals; k++) {
        let light = frame.lights[points + k];
        var term = light.intensity.rgb * reflected(n, light.position.xyz, v, kd);
        if shadows { term *= visibility(light, in.position); }
        i += term;
    }
    return vec4<f32>(clamp(i, vec3<f32>(0.0), vec3<f32>(1.0)), 1.0);
}
