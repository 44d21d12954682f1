//! The lighting equation, in f64, for the CPU paths.
//!
//! This is the mirror of `shaders/include/lighting.glsl`: the same function names, the same
//! argument order, the same guards, so a change to one is a change to the other. The spec it
//! implements is section 2 of the scene format:
//!
//! `I = K_a I_a + sum_lights f_att(d) I_p (K_d max(N.L, 0) + K_s S)`, clamped per channel.

use crate::scene::{FileMaterial, Illum, LightSample, SampleKind, SpecularModel};
use glam::DVec3;

/// A material as the equation uses it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceMaterial {
    /// `K_a`.
    pub ka: DVec3,
    /// `K_d`.
    pub kd: DVec3,
    /// `K_s`.
    pub ks: DVec3,
    /// `n`.
    pub shininess: f64,
    /// Phong `(R.V)^n` or Blinn `(N.H)^n`.
    pub specular: SpecularModel,
    /// A constant colour (MTL `illum 0`): the stored value is `K_d`, unlit.
    pub constant: bool,
}

impl From<&crate::scene::Material> for SurfaceMaterial {
    fn from(m: &crate::scene::Material) -> Self {
        SurfaceMaterial {
            ka: m.ka.into(),
            kd: m.kd.into(),
            ks: m.ks.into(),
            shininess: m.shininess,
            specular: m.specular,
            constant: false,
        }
    }
}

impl SurfaceMaterial {
    /// The material of faces under the MTL material `file` in an object whose own material
    /// is `object`: the file's `Ka`, `Kd`, `Ks` and `Ns` where it sets them, the object's
    /// values where it does not, and the object's specular model (MTL has no such choice).
    /// `illum 0` is the constant colour `Kd`; `illum 1` has no specular term.
    pub fn from_file(file: &FileMaterial, object: &crate::scene::Material) -> Self {
        let or = |v: Option<[f64; 3]>, d: [f64; 3]| DVec3::from(v.unwrap_or(d));
        let mut m = SurfaceMaterial {
            ka: or(file.ka, object.ka),
            kd: or(file.kd, object.kd),
            ks: or(file.ks, object.ks),
            shininess: file.shininess.unwrap_or(object.shininess),
            specular: object.specular,
            constant: false,
        };
        match file.illum_model() {
            Illum::Constant => m.constant = true,
            Illum::Diffuse => m.ks = DVec3::ZERO,
            Illum::Specular => {}
        }
        m
    }
}

/// `K_c + K_l d + K_q d^2`, what [`light_contribution`] divides by.
///
/// The GPU mirror keeps it at least `FLT_MIN`: Vulkan leaves `x / 0` undefined and a
/// subnormal denominator may be flushed to 0. Dividing by it, rather than multiplying by
/// `f_att`, matters there: `f_att` is subnormal (and may be flushed) once the denominator
/// exceeds 8.5e37, the quotient is not. Here, in f64, a zero denominator gives `+inf`, and
/// both mirrors saturate the term at 1, so they store the same.
pub fn attenuation_denominator(k: DVec3, d: f64) -> f64 {
    k.x + k.y * d + k.z * d * d
}

/// `f_att(d) = 1 / (K_c + K_l d + K_q d^2)`; `+inf` where the denominator is 0.
pub fn attenuation(k: DVec3, d: f64) -> f64 {
    1.0 / attenuation_denominator(k, d)
}

/// `x^n` with the spec's convention `x^0 = 1`, and 0 for `x <= 0` otherwise (GLSL's `pow` is
/// undefined at `x = 0`, and `R.V` may be slightly negative).
pub fn specular_power(x: f64, n: f64) -> f64 {
    if n == 0.0 {
        1.0
    } else if x <= 0.0 {
        0.0
    } else {
        x.powf(n)
    }
}

/// `S` for one light: 0 wherever `N.L <= 0`.
pub fn specular_term(n: DVec3, l: DVec3, v: DVec3, ndotl: f64, m: &SurfaceMaterial) -> f64 {
    if ndotl <= 0.0 {
        return 0.0;
    }
    match m.specular {
        SpecularModel::Phong => {
            let r = 2.0 * ndotl * n - l;
            specular_power(r.dot(v).max(0.0), m.shininess)
        }
        SpecularModel::Blinn => {
            let h = (l + v).normalize_or_zero();
            specular_power(n.dot(h).max(0.0), m.shininess)
        }
    }
}

/// Where one light is from `p` (camera-relative) with unit normal `n`: the unit vector
/// towards it, what its term is divided by (`K_c + K_l d + K_q d^2`, 1 for a directional
/// light) and how much of it the sample emits towards `p` (a rect sample's cosine, a spot's
/// cone factor, else 1).
pub fn light_geometry(p: DVec3, n: DVec3, light: &LightSample) -> (DVec3, f64, f64) {
    match light.kind {
        SampleKind::Directional => (light.position, 1.0, 1.0),
        SampleKind::Point => {
            let to_light = light.position - p;
            let d = to_light.length();
            // A light exactly on the surface has no direction; it is taken as along N.
            let l = if d > 0.0 { to_light / d } else { n };
            let emit = match (light.panel_normal, light.cone) {
                (Some(pn), _) => pn.dot(-l).max(0.0),
                (None, Some(cone)) => cone.factor(-l),
                (None, None) => 1.0,
            };
            (l, attenuation_denominator(light.attenuation, d), emit)
        }
    }
}

/// The contribution of one light at `p` (camera-relative) with unit normal `n` and unit
/// view vector `v`, saturated at 1 per channel (see the end of the function) but otherwise
/// before clamping.
pub fn light_contribution(
    p: DVec3,
    n: DVec3,
    v: DVec3,
    light: &LightSample,
    m: &SurfaceMaterial,
) -> DVec3 {
    let (l, denominator, emit) = light_geometry(p, n, light);
    let ndotl = n.dot(l);
    if ndotl <= 0.0 || emit <= 0.0 {
        return DVec3::ZERO;
    }
    let s = specular_term(n, l, v, ndotl, m);
    // Capped at the largest finite f32 so that an overflowed numerator never meets an
    // infinite denominator (f32 overflows here at intensities near its maximum; f64 does
    // not, but the mirrors keep the same guards).
    let unattenuated = (light.intensity * emit * (m.kd * ndotl + m.ks * s)).min(DVec3::splat(MAX));
    // 0 * inf is 0 here: a channel that receives nothing stays 0 even at f_att = inf.
    // Every term of the sum is >= 0, so a term >= 1 stores 1 whatever is added to it:
    // saturating each light's term at 1 changes no stored value and keeps the sum finite
    // (`+inf` stores 1 by the spec, with no infinity ever formed in the sum).
    attenuated(unattenuated, denominator, 1.0)
}

/// `unattenuated / denominator` saturated at `cap`, and 0 wherever `unattenuated` is 0 (so
/// `0 * inf` is 0: a channel that receives nothing stays 0 even at `f_att = inf`).
pub fn attenuated(unattenuated: DVec3, denominator: f64, cap: f64) -> DVec3 {
    DVec3::select(
        unattenuated.cmpeq(DVec3::ZERO),
        DVec3::ZERO,
        (unattenuated / denominator).min(DVec3::splat(cap)),
    )
}

/// The largest finite value of the GPU's `float`, the cap of every intermediate product that
/// could otherwise overflow (`FLT_MAX` in `lighting.glsl`).
pub const MAX: f64 = f32::MAX as f64;

/// The whole equation at one point, before clamping.
pub fn shade(
    p: DVec3,
    n: DVec3,
    v: DVec3,
    m: &SurfaceMaterial,
    ambient: DVec3,
    lights: &[LightSample],
) -> DVec3 {
    shade_visible(p, n, v, m, ambient, lights, &[])
}

/// [`shade`] with each light sample's term scaled by how much of it reaches the point,
/// `visibility[k]` for sample `k` (1 where the slice is shorter: no shadows). A factor of
/// exactly 1 changes no bit, so a point every sample reaches shades as without shadows.
/// Mirror: `shade` in lighting.glsl's `SHADOWS` build, which scales each term by
/// `sample_visibility` (shadows.glsl).
pub fn shade_visible(
    p: DVec3,
    n: DVec3,
    v: DVec3,
    m: &SurfaceMaterial,
    ambient: DVec3,
    lights: &[LightSample],
    visibility: &[f64],
) -> DVec3 {
    if m.constant {
        return m.kd;
    }
    // K_a <= 1 and I_a <= FLT_MAX (validated), so the ambient term is finite.
    let mut i = m.ka * ambient;
    for (k, light) in lights.iter().enumerate() {
        let c = light_contribution(p, n, v, light, m);
        i += visibility.get(k).map_or(c, |&vis| vis * c);
    }
    i
}

/// What flat and Gouraud shading (which light a polygon or a vertex) keep per light with
/// shadows, so that a fragment can take away the light it does not receive: the stored
/// value `store(I)`, and per shadow slot `k` the share `store(I) - store(I - T_k)` that
/// light `k`'s term `T_k` (its samples' terms summed) adds to it. A fragment stores
/// `store(stored - sum_k (1 - V_k) share_k)`, `V_k` the fraction of light `k` it receives:
/// exact where one light is blocked, and the unshadowed value bit for bit where none is
/// (docs/shadows.md). Mirror: `shade_shares` in lighting.glsl.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shares {
    /// `store(I)`, the whole equation stored.
    pub stored: DVec3,
    /// Each shadow slot's share of it.
    pub share: [DVec3; crate::scene::MAX_SHADOWED_LIGHTS],
}

impl Shares {
    /// The stored value of a fragment that receives `fractions[k]` of light `k`.
    pub fn store(&self, fractions: &[f64; crate::scene::MAX_SHADOWED_LIGHTS]) -> DVec3 {
        let mut i = self.stored;
        for (share, f) in self.share.iter().zip(fractions) {
            i -= (1.0 - f) * *share;
        }
        store(i)
    }
}

/// The terms of each shadow slot's samples, summed: `T_k` of [`Shares`].
fn slot_terms(
    p: DVec3,
    n: DVec3,
    v: DVec3,
    m: &SurfaceMaterial,
    lights: &[LightSample],
) -> [DVec3; crate::scene::MAX_SHADOWED_LIGHTS] {
    let mut terms = [DVec3::ZERO; crate::scene::MAX_SHADOWED_LIGHTS];
    if m.constant {
        return terms;
    }
    for light in lights {
        if let Some(k) = light.shadow {
            terms[k as usize] += light_contribution(p, n, v, light, m);
        }
    }
    terms
}

/// [`Shares`] at one point.
pub fn shade_shares(
    p: DVec3,
    n: DVec3,
    v: DVec3,
    m: &SurfaceMaterial,
    ambient: DVec3,
    lights: &[LightSample],
) -> Shares {
    let i = shade(p, n, v, m, ambient, lights);
    let stored = store(i);
    let terms = slot_terms(p, n, v, m, lights);
    Shares {
        stored,
        share: terms.map(|t| stored - store(i - t)),
    }
}

/// Each light's diffuse and specular terms in [`shade_parts`] are capped here, 2^64,
/// instead of at 1.
///
/// A map multiplies each part after it is summed, so a term saturated at 1 would store `T`
/// where the whole term stores 1. A filtered texel is 0 or at least 2^-40 (UNORM16 texels, 8
/// bits of bilinear and of mipmap weight), so a term capped at 2^64 still stores 1 times any
/// such `T`, and the sum stays finite. `PART_CAP` in lighting.glsl.
pub const PART_CAP: f64 = 18_446_744_073_709_551_616.0;

/// The equation in the parts a map scales, at one point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Parts {
    /// `K_a I_a`.
    pub ambient: DVec3,
    /// `sum f_att I_p K_d max(N.L, 0)`, each light's term capped at [`PART_CAP`].
    pub diffuse: DVec3,
    /// `sum f_att I_p K_s S`, likewise.
    pub specular: DVec3,
}

impl Parts {
    /// The intensity with each part scaled by its map's value: `T_a A + T_d D + T_s S`.
    pub fn scaled(&self, ka: DVec3, kd: DVec3, ks: DVec3) -> DVec3 {
        ka * self.ambient + kd * self.diffuse + ks * self.specular
    }
}

/// One light's diffuse and specular terms, as [`shade_parts`] sums them: `(diffuse, specular)`.
pub fn light_parts(
    p: DVec3,
    n: DVec3,
    v: DVec3,
    light: &LightSample,
    m: &SurfaceMaterial,
) -> (DVec3, DVec3) {
    let (l, denominator, emit) = light_geometry(p, n, light);
    let ndotl = n.dot(l);
    if ndotl <= 0.0 || emit <= 0.0 {
        return (DVec3::ZERO, DVec3::ZERO);
    }
    let s = specular_term(n, l, v, ndotl, m);
    let cap = DVec3::splat(MAX);
    let diffuse = (light.intensity * emit * (m.kd * ndotl)).min(cap);
    let specular = (light.intensity * emit * (m.ks * s)).min(cap);
    (
        attenuated(diffuse, denominator, PART_CAP),
        attenuated(specular, denominator, PART_CAP),
    )
}

/// The equation in three parts for maps that scale `K_a`, `K_d` and `K_s` after lighting
/// (flat and Gouraud shading, whose fragments sample them): a fragment stores
/// `store(T_a A + T_d D + T_s S)`. A constant colour is all `D`. Mirror: `shade_parts` in
/// lighting.glsl.
pub fn shade_parts(
    p: DVec3,
    n: DVec3,
    v: DVec3,
    m: &SurfaceMaterial,
    ambient: DVec3,
    lights: &[LightSample],
) -> Parts {
    if m.constant {
        return Parts {
            ambient: DVec3::ZERO,
            diffuse: m.kd,
            specular: DVec3::ZERO,
        };
    }
    let mut out = Parts {
        ambient: m.ka * ambient,
        diffuse: DVec3::ZERO,
        specular: DVec3::ZERO,
    };
    for light in lights {
        let (d, s) = light_parts(p, n, v, light, m);
        out.diffuse += d;
        out.specular += s;
    }
    out
}

/// [`Shares`] for the equation in parts: each shadow slot's diffuse and specular terms,
/// which a fragment takes from [`Parts`]' sums by how much of the light it does not
/// receive before its maps scale them. The parts are not clamped, so this is exact.
/// Mirror: `shade_part_shares` in lighting.glsl.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PartShares {
    /// Per slot, its samples' diffuse terms summed.
    pub diffuse: [DVec3; crate::scene::MAX_SHADOWED_LIGHTS],
    /// Per slot, their specular terms summed.
    pub specular: [DVec3; crate::scene::MAX_SHADOWED_LIGHTS],
}

impl PartShares {
    /// `parts` at a fragment that receives `fractions[k]` of light `k`.
    pub fn apply(
        &self,
        parts: &Parts,
        fractions: &[f64; crate::scene::MAX_SHADOWED_LIGHTS],
    ) -> Parts {
        let mut out = *parts;
        for (k, f) in fractions.iter().enumerate() {
            out.diffuse -= (1.0 - f) * self.diffuse[k];
            out.specular -= (1.0 - f) * self.specular[k];
        }
        out
    }
}

/// [`PartShares`] at one point.
pub fn shade_part_shares(
    p: DVec3,
    n: DVec3,
    v: DVec3,
    m: &SurfaceMaterial,
    lights: &[LightSample],
) -> PartShares {
    let mut out = PartShares {
        diffuse: [DVec3::ZERO; crate::scene::MAX_SHADOWED_LIGHTS],
        specular: [DVec3::ZERO; crate::scene::MAX_SHADOWED_LIGHTS],
    };
    if m.constant {
        return out;
    }
    for light in lights {
        if let Some(k) = light.shadow {
            let (d, s) = light_parts(p, n, v, light, m);
            out.diffuse[k as usize] += d;
            out.specular[k as usize] += s;
        }
    }
    out
}

/// A tangent-space normal map's value `c` (linear, in [0, 1]) turned into a world-space unit
/// normal: `2c - 1` in the frame of the tangent `t` (Gram-Schmidt against the unit normal
/// `n`), the bitangent `w n x t` and `n`. Where the tangent has no direction, or the result
/// none, `n` is kept. Mirror: `mapped_normal` in texture.glsl.
pub fn mapped_normal(n: DVec3, tangent: DVec3, w: f64, c: DVec3) -> DVec3 {
    let t = (tangent - n * n.dot(tangent)).normalize_or_zero();
    if t == DVec3::ZERO {
        return n;
    }
    let b = n.cross(t) * if w < 0.0 { -1.0 } else { 1.0 };
    let m = c * 2.0 - DVec3::ONE;
    let out = (t * m.x + b * m.y + n * m.z).normalize_or_zero();
    if out == DVec3::ZERO {
        n
    } else {
        out
    }
}

/// The stored value: `clamp(I, 0, 1)` per channel; +inf stores 1.
pub fn store(i: DVec3) -> DVec3 {
    DVec3::new(store1(i.x), store1(i.y), store1(i.z))
}

fn store1(x: f64) -> f64 {
    if x.is_nan() {
        0.0
    } else {
        x.clamp(0.0, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mat(specular: SpecularModel) -> SurfaceMaterial {
        SurfaceMaterial {
            ka: DVec3::splat(0.5),
            kd: DVec3::new(0.8, 0.4, 0.2),
            ks: DVec3::splat(0.5),
            shininess: 2.0,
            specular,
            constant: false,
        }
    }

    fn point(position: DVec3, att: DVec3) -> LightSample {
        LightSample {
            kind: SampleKind::Point,
            position,
            intensity: DVec3::ONE,
            attenuation: att,
            panel_normal: None,
            cone: None,
            light: 0,
            shadow: None,
        }
    }

    #[test]
    fn the_parts_sum_to_the_equation_and_each_scales_its_own_term() {
        let m = mat(SpecularModel::Phong);
        let lights = [
            point(DVec3::new(0.0, 3.0, 4.0), DVec3::new(1.0, 0.1, 0.01)),
            point(DVec3::new(2.0, -1.0, 3.0), DVec3::new(1.0, 0.0, 0.0)),
        ];
        let (p, n, v) = (DVec3::ZERO, DVec3::Z, DVec3::new(0.0, 0.6, 0.8));
        let ambient = DVec3::splat(0.1);
        let whole = shade(p, n, v, &m, ambient, &lights);
        let parts = shade_parts(p, n, v, &m, ambient, &lights);
        let one = parts.scaled(DVec3::ONE, DVec3::ONE, DVec3::ONE);
        assert!(
            (one - whole).abs().max_element() < 1e-15,
            "{parts:?} {whole}"
        );
        // Each map scales its reflectivity: the parts with T are the equation with K T.
        let (ta, td, ts) = (
            DVec3::new(0.5, 0.25, 1.0),
            DVec3::splat(0.3),
            DVec3::new(0.9, 0.1, 0.6),
        );
        let textured = SurfaceMaterial {
            ka: m.ka * ta,
            kd: m.kd * td,
            ks: m.ks * ts,
            ..m
        };
        let scaled = shade(p, n, v, &textured, ambient, &lights);
        assert!((parts.scaled(ta, td, ts) - scaled).abs().max_element() < 1e-15);
        // A term far past 1 still stores 1 once scaled by a small T; saturated at 1 it
        // would store T.
        let bright = LightSample {
            intensity: DVec3::splat(1e12),
            ..lights[0]
        };
        let (d, s) = light_parts(p, n, v, &bright, &m);
        assert!(d.min_element() > 1e9 && s.min_element() > 1e9);
        assert_eq!(store(d * 2f64.powi(-30)), DVec3::ONE);
        // An illum 0 material is all diffuse: the map multiplies the constant colour.
        let constant = SurfaceMaterial {
            constant: true,
            ..m
        };
        let c = shade_parts(p, n, v, &constant, ambient, &lights);
        assert_eq!(
            (c.ambient, c.diffuse, c.specular),
            (DVec3::ZERO, m.kd, DVec3::ZERO)
        );
    }

    #[test]
    fn a_normal_map_turns_the_normal_in_the_tangent_frame() {
        let (n, t) = (DVec3::Z, DVec3::X);
        // The flat value (0.5, 0.5, 1) keeps the normal; (1, 0.5, 0.5) turns it to the
        // tangent; w flips the bitangent.
        assert!((mapped_normal(n, t, 1.0, DVec3::new(0.5, 0.5, 1.0)) - n).length() < 1e-15);
        assert!((mapped_normal(n, t, 1.0, DVec3::new(1.0, 0.5, 0.5)) - t).length() < 1e-15);
        let up = DVec3::new(0.5, 1.0, 0.5);
        assert!((mapped_normal(n, t, 1.0, up) - DVec3::Y).length() < 1e-15);
        assert!((mapped_normal(n, t, -1.0, up) + DVec3::Y).length() < 1e-15);
        // A tangent along the normal has no direction left: the normal is kept.
        assert_eq!(mapped_normal(n, n * 3.0, 1.0, up), n);
        // A tangent off the surface is made orthogonal first.
        let tilted = mapped_normal(n, DVec3::new(1.0, 0.0, 5.0), 1.0, DVec3::new(1.0, 0.5, 0.5));
        assert!((tilted - DVec3::X).length() < 1e-15, "{tilted}");
    }

    #[test]
    fn hand_computed_phong_point() {
        // P at the origin, N = +z, light at (0, 3, 4): d = 5, L = (0, .6, .8), N.L = .8.
        // R = 2(.8)(0,0,1) - L = (0, -.6, .8). V = +z: R.V = .8, S = .64.
        // f_att = 1 / (1 + .1*5 + .02*25) = 1/2.
        // I = .5*.2 + .5 * (kd*.8 + .5*.64) = .1 + .5*(kd*.8 + .32)
        let l = point(DVec3::new(0.0, 3.0, 4.0), DVec3::new(1.0, 0.1, 0.02));
        let i = shade(
            DVec3::ZERO,
            DVec3::Z,
            DVec3::Z,
            &mat(SpecularModel::Phong),
            DVec3::splat(0.2),
            &[l],
        );
        let expect = DVec3::new(
            0.1 + 0.5 * (0.64 + 0.32),
            0.1 + 0.5 * (0.32 + 0.32),
            0.1 + 0.5 * (0.16 + 0.32),
        );
        assert!(
            (i - expect).abs().max_element() < 1e-15,
            "{i:?} vs {expect:?}"
        );
    }

    #[test]
    fn hand_computed_blinn_directional() {
        // Light travelling along (0, -1, 0) from above: L = +y. N = normalize(0, 1, 1). I_p = 0.5.
        // N.L = 1/sqrt2. V = +z: H = normalize(0, 1, 1) = N, N.H = 1, S = 1.
        let n = DVec3::new(0.0, 1.0, 1.0).normalize();
        let l = LightSample {
            kind: SampleKind::Directional,
            position: DVec3::Y,
            intensity: DVec3::splat(0.5),
            attenuation: DVec3::X,
            panel_normal: None,
            cone: None,
            light: 0,
            shadow: None,
        };
        let i = light_contribution(
            DVec3::new(5.0, 1.0, -3.0),
            n,
            DVec3::Z,
            &l,
            &mat(SpecularModel::Blinn),
        );
        let ndl = std::f64::consts::FRAC_1_SQRT_2;
        let expect = 0.5 * (DVec3::new(0.8, 0.4, 0.2) * ndl + DVec3::splat(0.5));
        assert!((i - expect).abs().max_element() < 1e-15);
    }

    #[test]
    fn no_light_behind_the_surface_and_zero_exponent_gives_one() {
        let mut m = mat(SpecularModel::Phong);
        let behind = point(DVec3::new(0.0, 0.0, -1.0), DVec3::X);
        assert_eq!(
            light_contribution(DVec3::ZERO, DVec3::Z, DVec3::Z, &behind, &m),
            DVec3::ZERO
        );
        m.shininess = 0.0;
        // Grazing-ish light: N.L > 0 but R.V < 0; with n = 0 S is still 1.
        assert_eq!(
            specular_term(
                DVec3::Z,
                DVec3::new(0.0, 0.99, 0.141).normalize(),
                -DVec3::Y,
                0.1,
                &m
            ),
            1.0
        );
        assert_eq!(specular_power(0.0, 0.0), 1.0);
        assert_eq!(specular_power(-0.1, 3.0), 0.0);
    }

    #[test]
    fn rect_samples_emit_by_cosine_and_only_on_their_side() {
        let m = mat(SpecularModel::Phong);
        let mut l = point(DVec3::new(0.0, 0.0, 2.0), DVec3::X);
        l.panel_normal = Some(-DVec3::Z);
        let full = light_contribution(DVec3::ZERO, DVec3::Z, DVec3::Z, &l, &m);
        // K_d + K_s = (1.3, 0.9, 0.7): red saturates at 1 (a term >= 1 stores 1 anyway).
        assert_eq!(full, DVec3::new(1.0, 0.9, 0.7));
        l.panel_normal = Some(DVec3::Z);
        assert_eq!(
            light_contribution(DVec3::ZERO, DVec3::Z, DVec3::Z, &l, &m),
            DVec3::ZERO
        );
    }

    #[test]
    fn extreme_terms_saturate_and_never_form_nan_or_infinity() {
        let mut m = mat(SpecularModel::Phong);
        m.kd = DVec3::new(1.0, 0.0, 0.5);
        m.ks = DVec3::new(0.0, 0.0, 0.5);
        let mut l = point(DVec3::new(0.0, 0.0, 1.0), DVec3::X);
        // I_p at f32's maximum: the term saturates at 1, the dark channel stays 0.
        l.intensity = DVec3::splat(MAX);
        let t = light_contribution(DVec3::ZERO, DVec3::Z, DVec3::Z, &l, &m);
        assert_eq!(t, DVec3::new(1.0, 0.0, 1.0));
        // With a denominator of 1e38 the quotient is 3.4 x (K_d + K_s S): still saturated,
        // where multiplying by a subnormal f_att = 1e-38 would have lost it on a GPU.
        l.attenuation = DVec3::new(1e38, 0.0, 0.0);
        let t = light_contribution(DVec3::ZERO, DVec3::Z, DVec3::Z, &l, &m);
        assert_eq!(t, DVec3::new(1.0, 0.0, 1.0));
        // A 1e39 denominator: 0.34 x (K_d + K_s S) exactly (not saturated).
        l.attenuation = DVec3::new(1e39, 0.0, 0.0);
        let t = light_contribution(DVec3::ZERO, DVec3::Z, DVec3::Z, &l, &m);
        assert!((t.x - MAX / 1e39).abs() < 1e-12 && t.y == 0.0, "{t:?}");
        // Ninety-six saturated lights sum to a finite value that stores 1.
        l.attenuation = DVec3::new(0.0, 0.0, 1.0);
        l.position = DVec3::ZERO;
        let lights = vec![l; 96];
        let i = shade(
            DVec3::ZERO,
            DVec3::Z,
            DVec3::Z,
            &m,
            DVec3::splat(MAX),
            &lights,
        );
        assert!(i.is_finite(), "{i:?}");
        assert_eq!(store(i), DVec3::ONE);
        assert_eq!(
            attenuation_denominator(DVec3::new(1.0, 2.0, 3.0), 2.0),
            17.0
        );
    }

    #[test]
    fn infinite_attenuation_stores_one_and_zero_channels_stay_zero() {
        let mut m = mat(SpecularModel::Phong);
        m.kd = DVec3::new(1.0, 0.0, 0.0);
        m.ks = DVec3::ZERO;
        let l = point(DVec3::ZERO, DVec3::new(0.0, 0.0, 1.0));
        let i = shade(DVec3::ZERO, DVec3::Z, DVec3::Z, &m, DVec3::ZERO, &[l]);
        assert_eq!(store(i), DVec3::new(1.0, 0.0, 0.0));
    }
}
