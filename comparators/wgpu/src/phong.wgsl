// Phong shading per fragment, the equation of sheen's scene-format spec, section 2:
//   I = Ka Ia + sum over lights of f_att(d) Ip (Kd max(N.L, 0) + Ks S), clamped to [0, 1],
//   S = max(R.V, 0)^n with R = 2 (N.L) N - L ("phong") or max(N.H, 0)^n ("blinn"),
//   S = 0 where N.L <= 0, x^0 = 1, f_att = 1 / (Kc + Kl d + Kq d^2), 1 for directional.
// Everything is in camera-relative world space: the eye is at the origin.
//
// The light counts are pipeline-overridable constants (WebGPU's specialization constants)
// when SPECIALIZED is true, so the loops have constant trip counts; otherwise they are read
// from the uniform block at run time, the generic pipeline. Nothing else is specialized:
// intensities, attenuation and material always come from the uniform block.
override SPECIALIZED: bool = false;
override POINT_LIGHTS: u32 = 0u;
override DIRECTIONAL_LIGHTS: u32 = 0u;

struct Light {
    position: vec4<f32>,     // xyz: position, or unit vector towards a directional light
    intensity: vec4<f32>,    // rgb: Ip
    attenuation: vec4<f32>,  // xyz: Kc, Kl, Kq
};

struct Frame {
    view_proj: mat4x4<f32>,
    model: mat4x4<f32>,
    normal_matrix: mat4x4<f32>, // inverse transpose of model's 3x3, in columns 0..2
    ambient: vec4<f32>,         // rgb: Ia
    ka: vec4<f32>,
    kd: vec4<f32>,
    ks: vec4<f32>,              // w: shininess n
    counts: vec4<u32>,          // x: point lights; y: directional lights; z: 1 for blinn
    lights: array<Light, 8>,    // the point lights, then the directional ones
};

@group(0) @binding(0) var<uniform> frame: Frame;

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
    let p = (frame.model * vec4<f32>(position, 1.0)).xyz;
    let m = frame.normal_matrix;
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
    return frame.kd.rgb;
}

// Kd max(N.L, 0) + Ks S for a unit L towards the light; 0 where N.L <= 0.
fn reflected(n: vec3<f32>, l: vec3<f32>, v: vec3<f32>, kd: vec3<f32>) -> vec3<f32> {
    let ndotl = dot(n, l);
    if ndotl <= 0.0 { return vec3<f32>(0.0); }
    var s: f32;
    if frame.counts.z == 1u {
        s = specular_power(max(dot(n, normalize_or_zero(l + v)), 0.0), frame.ks.w);
    } else {
        s = specular_power(max(dot(2.0 * ndotl * n - l, v), 0.0), frame.ks.w);
    }
    return kd * ndotl + frame.ks.rgb * s;
}

@fragment
fn fs_main(in: Varyings) -> @location(0) vec4<f32> {
    let n = normalize_or_zero(in.normal);
    let v = normalize_or_zero(-in.position);
    let kd = surface_kd(in);
    let points = select(frame.counts.x, POINT_LIGHTS, SPECIALIZED);
    let directionals = select(frame.counts.y, DIRECTIONAL_LIGHTS, SPECIALIZED);
    var i = frame.ka.rgb * frame.ambient.rgb;
    for (var k = 0u; k < points; k++) {
        let light = frame.lights[k];
        let to_light = light.position.xyz - in.position;
        let d = length(to_light);
        // A light exactly on the surface has no direction; it is taken as along N, as sheen.
        let l = select(n, to_light / d, d > 0.0);
        let a = light.attenuation.xyz;
        let denominator = max(a.x + a.y * d + a.z * d * d, 1.17549435e-38);
        i += light.intensity.rgb * reflected(n, l, v, kd) / denominator;
    }
    for (var k = 0u; k < directionals; k++) {
        let light = frame.lights[points + k];
        i += light.intensity.rgb * reflected(n, light.position.xyz, v, kd);
    }
    return vec4<f32>(clamp(i, vec3<f32>(0.0), vec3<f32>(1.0)), 1.0);
}
