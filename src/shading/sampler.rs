//! The f64 mirror of a Vulkan sampler: what the specification says `OpImageSampleImplicitLod`
//! returns for the samplers sheen creates, step by step.
//!
//! Each step below carries the name of the section of the Vulkan specification's "Image
//! Operations" chapter (`chapters/textures.adoc`) it implements, and follows that text
//! literally, including its names: of the two levels that linear mipmapping reads, `d_hi` is
//! the *higher-resolution* one, `floor(d_l)`, and `d_lo` the one below it.
//!
//! The sampler a [`Sampler`] stands for, which the GPU side must create to match:
//!
//! | `VkSamplerCreateInfo` | [`Filter::Nearest`] | [`Filter::Bilinear`] | [`Filter::Trilinear`] |
//! |---|---|---|---|
//! | `magFilter`, `minFilter` | `NEAREST` | `LINEAR` | `LINEAR` |
//! | `mipmapMode` | `NEAREST` | `NEAREST` | `LINEAR` |
//! | `minLod` | 0 | 0 | 0 |
//! | `maxLod` | 0 | 0 | `levels - 1` |
//!
//! and for all: `addressModeU = addressModeV =` `REPEAT` ([`Wrap::Repeat`]) or
//! `CLAMP_TO_EDGE` ([`Wrap::Clamp`]), `mipLodBias =` [`Sampler::lod_bias`] (whose magnitude
//! `VkSamplerCreateInfo` requires to be at most the device's `maxSamplerLodBias`),
//! `anisotropyEnable = VK_FALSE`, `compareEnable = VK_FALSE`,
//! `unnormalizedCoordinates = VK_FALSE`, the default weighted-average reduction, and an
//! image view over every level with `baseMipLevel = 0`. The texture is
//! `R16G16B16A16_UNORM`, already linear ([`crate::scene::texture`]).
//!
//! Where the specification leaves the device latitude, this module takes the exact value:
//! `ρ` is the Euclidean length the spec's bounds allow, and the fractions `α`, `β`, `δ` are
//! not quantized. [`subtexel_bound`] says how far the quantization can move a device's
//! result; the device's f32 arithmetic (`s·w` rounded, say) comes on top. Devices use that
//! latitude: llvmpipe (lavapipe) by default takes `ρ` as the largest of the four scaled
//! `|∂s/∂x|`, `|∂t/∂x|`, `|∂s/∂y|`, `|∂t/∂y|`, the spec's lower bound, once per 2×2 quad
//! (its `GALLIVM_PERF=no_rho_approx` computes the Euclidean one). The two agree when each
//! derivative lies along an axis of the texture, so a parity test of minified samples
//! can keep its derivatives there.

use crate::scene::{Filter, MipLevel, Texture, Wrap};
use glam::{DVec2, DVec4};

/// `VkSamplerCreateInfo::minLod`, for every sampler sheen creates.
pub const MIN_LOD: f64 = 0.0;

/// A sampler's settings (see the module docs for the `VkSamplerCreateInfo` they stand for).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sampler {
    /// `addressModeU` and `addressModeV`.
    pub wrap: Wrap,
    /// `magFilter`, `minFilter`, `mipmapMode` and `maxLod`.
    pub filter: Filter,
    /// `mipLodBias`, added to the LOD before it is clamped.
    pub lod_bias: f64,
    /// `maxAnisotropy` where above 1 (`anisotropyEnable`), on the GPU's sampler only: the
    /// specification leaves an anisotropic footprint (how many samples, where) to the
    /// implementation, so this mirror samples isotropically whatever the value, and a
    /// scene that asks for anisotropy is compared on the GPU alone (docs/textures.md).
    pub max_anisotropy: f64,
}

/// `VkFilter`, within one level.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum TexelFilter {
    Nearest,
    Linear,
}

/// `VkSamplerMipmapMode`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum MipmapMode {
    Nearest,
    Linear,
}

impl Sampler {
    /// `magFilter`; it is also `minFilter` for every [`Filter`].
    fn mag_filter(&self) -> TexelFilter {
        match self.filter {
            Filter::Nearest => TexelFilter::Nearest,
            Filter::Bilinear | Filter::Trilinear => TexelFilter::Linear,
        }
    }

    /// `minFilter`.
    fn min_filter(&self) -> TexelFilter {
        self.mag_filter()
    }

    /// `mipmapMode`: linear only for trilinear. The others read level 0 alone, through
    /// `maxLod = 0`, and `NEAREST` then picks level 0 without weighing a second one.
    fn mipmap_mode(&self) -> MipmapMode {
        match self.filter {
            Filter::Trilinear => MipmapMode::Linear,
            Filter::Nearest | Filter::Bilinear => MipmapMode::Nearest,
        }
    }

    /// `maxLod`: `levels - 1` for trilinear, 0 otherwise.
    pub fn max_lod(&self, tex: &Texture) -> f64 {
        match self.filter {
            Filter::Trilinear => (tex.levels.len() - 1) as f64,
            Filter::Nearest | Filter::Bilinear => 0.0,
        }
    }

    /// The filtered RGBA at normalized (s, t) — t = 0 is row 0 — with the screen-space
    /// derivatives of (s, t) along x and y that the LOD comes from.
    ///
    /// Coordinates that are not finite give what the arithmetic gives (NaN, or an edge
    /// texel); the specification leaves them undefined.
    pub fn sample(&self, tex: &Texture, st: DVec2, d_dx: DVec2, d_dy: DVec2) -> DVec4 {
        let lambda = self.lod(tex, d_dx, d_dy);
        // Texel Filtering: λ <= 0 is magnification (magFilter), λ > 0 minification
        // (minFilter). The two are the same for every Filter, so this choice never changes
        // the result; it is kept so the steps read as the spec's do.
        let filter = if lambda <= 0.0 {
            self.mag_filter()
        } else {
            self.min_filter()
        };
        // Image Level(s) Selection: d' = level_base + clamp(λ, 0, q), level_base = 0
        // (the view starts at level 0), q = levelCount - 1.
        let q = (tex.levels.len() - 1) as f64;
        let d_prime = lambda.clamp(0.0, q);
        let level = |d: f64| filter_level(&tex.levels[d as usize], self.wrap, filter, st);
        match self.mipmap_mode() {
            MipmapMode::Nearest => {
                // d = nearest(d') = ceil(d' + 0.5) - 1, the spec's preferred rounding
                // (halves go down).
                let d = (d_prime + 0.5).ceil() - 1.0;
                // Texel Mipmap Filtering, NEAREST: τ = τ[d].
                level(d.clamp(0.0, q))
            }
            MipmapMode::Linear => {
                // d_l = d'; d_hi = floor(d_l); d_lo = min(d_hi + 1, level_base + q);
                // δ = d_l - d_hi.
                let d_hi = d_prime.floor();
                let d_lo = (d_hi + 1.0).min(q);
                let delta = d_prime - d_hi;
                // Texel Mipmap Filtering, LINEAR: w_hi = 1 - δ, w_lo = δ, and
                // τ = w_hi τ[hi] + w_lo τ[lo]. A level with weight 0 is not read.
                let hi = level(d_hi);
                if delta == 0.0 {
                    hi
                } else {
                    (1.0 - delta) * hi + delta * level(d_lo)
                }
            }
        }
    }

    /// λ as the spec computes it: ρx = |(∂u/∂x, ∂v/∂x)| with u = s·width, v = t·height of
    /// level 0; ρ = max(ρx, ρy); λ_base = log2(ρ); λ' = λ_base + lod_bias, clamped to
    /// [minLod, maxLod].
    ///
    /// ρ = 0 (a constant coordinate) gives λ_base = -∞, which the clamp takes to minLod,
    /// 0; so does a NaN derivative.
    pub fn lod(&self, tex: &Texture, d_dx: DVec2, d_dy: DVec2) -> f64 {
        // Scale Factor Operation: m_ux = |∂s/∂x| w_base, m_vx = |∂t/∂x| h_base, and so on
        // for y. The spec lets ρx be any f_x continuous and increasing in m_ux, m_vx with
        // max(m_ux, m_vx) <= f_x <= sqrt(2) (m_ux + m_vx); the Euclidean length is within
        // those bounds and is the usual choice.
        let base = DVec2::new(f64::from(tex.width()), f64::from(tex.height()));
        let rho_x = (d_dx * base).length();
        let rho_y = (d_dy * base).length();
        // ρ_max = max(ρx, ρy). Without anisotropy (anisotropyEnable = VK_FALSE) maxAniso
        // is 1, so η = 1 and sampling is isotropic.
        let rho_max = rho_x.max(rho_y);
        let eta = 1.0;
        // LOD Operation: λ_base = log2(ρ_max / η); λ' = λ_base + mipLodBias (no shader
        // bias; the device clamps the sum to ±maxSamplerLodBias, which a valid
        // mipLodBias already is within).
        let lambda_base = (rho_max / eta).log2();
        let lambda_prime = lambda_base + self.lod_bias;
        // λ = lod_max above it, lod_min below it, λ' between; lod_min = max(minLod, 0 from
        // the shader), lod_max = maxLod.
        let (lod_min, lod_max) = (MIN_LOD, self.max_lod(tex));
        if lambda_prime > lod_max {
            lod_max
        } else if lambda_prime >= lod_min {
            lambda_prime
        } else {
            // Below lod_min, -∞ and NaN.
            lod_min
        }
    }
}

/// The filtered value within one mip level.
fn filter_level(level: &MipLevel, wrap: Wrap, filter: TexelFilter, st: DVec2) -> DVec4 {
    // (s,t,r,q,a) to (u,v,w,a) Transformation: u = s × width_level, v = t × height_level
    // (no offsets).
    let (w, h) = (i64::from(level.width), i64::from(level.height));
    let u = st.x * w as f64;
    let v = st.y * h as f64;
    let fetch = |i: i64, j: i64| {
        // Wrapping Operation, on each integer coordinate the filter reads.
        let (i, j) = (wrap_coordinate(i, w, wrap), wrap_coordinate(j, h, wrap));
        let t = level.texels[j as usize * level.width as usize + i as usize];
        DVec4::from(t.map(|c| f64::from(c) / 65535.0))
    };
    // (u,v,w,a) to (i,j,k,l,n) Transformation.
    match filter {
        TexelFilter::Nearest => {
            // i = floor(u + shift), j = floor(v + shift), shift = 0.
            // Texel Nearest Filtering: τ = τ_ij.
            fetch(floor_i64(u), floor_i64(v))
        }
        TexelFilter::Linear => {
            // i0 = floor(u - shift), i1 = i0 + 1, α = frac(u - shift), shift = 0.5; the
            // same for j and β, with frac(x) = x - floor(x).
            let (u, v) = (u - 0.5, v - 0.5);
            let (i0, j0) = (floor_i64(u), floor_i64(v));
            let (i1, j1) = (i0.saturating_add(1), j0.saturating_add(1));
            let alpha = u - u.floor();
            let beta = v - v.floor();
            // Texel Linear Filtering: w_i0 = 1 - α, w_i1 = α, w_j0 = 1 - β, w_j1 = β;
            // τ = Σ_j Σ_i w_i w_j τ_ij.
            (1.0 - alpha) * (1.0 - beta) * fetch(i0, j0)
                + alpha * (1.0 - beta) * fetch(i1, j0)
                + (1.0 - alpha) * beta * fetch(i0, j1)
                + alpha * beta * fetch(i1, j1)
        }
    }
}

/// `floor(x)` as an integer texel coordinate; out-of-range values saturate (and NaN is 0),
/// which either wrap mode then takes into the level.
fn floor_i64(x: f64) -> i64 {
    x.floor() as i64
}

/// Wrapping Operation: `i mod size` for repeat (the spec's `mod` is the Euclidean one, so
/// -1 is `size - 1`), `clamp(i, 0, size - 1)` for clamp to edge.
fn wrap_coordinate(i: i64, size: i64, wrap: Wrap) -> i64 {
    match wrap {
        Wrap::Repeat => i.rem_euclid(size),
        Wrap::Clamp => i.clamp(0, size - 1),
    }
}

/// The most a device that quantizes the bilinear weights to `subtexel_bits` and the level
/// weight δ to `mipmap_bits` can differ from the exact value, per unit of the largest
/// difference between neighbouring texels.
///
/// "Neighbouring texels" are the ones one sample reads: the 2×2 block of each level used.
/// Call the largest difference between two of them `D` (per channel; the texture's whole
/// range is a safe stand-in). The device's limits are `subTexelPrecisionBits` and
/// `mipmapPrecisionBits` (lavapipe: 8 and 6; Vulkan guarantees at least 4 of each).
///
/// Derivation. The spec keeps `subTexelPrecisionBits` fraction bits of `α = frac(u - 0.5)`
/// (and of `β`). Whether the device rounds to nearest or truncates, the kept fraction is
/// within one step `2^-b` of the exact one (half a step when rounding; the whole step is
/// taken so either is covered), so the device filters at some `u'` with `|u' - u| <= 2^-b`,
/// a fraction that rounds up to 1 moving on to the next pair of texels at `α = 0`, which is
/// the same value. Along `u` the bilinear value is piecewise linear and continuous, with
/// slope `(1 - β)(τ_i1j0 - τ_i0j0) + β(τ_i1j1 - τ_i0j1)` between texel centres, at most `D`
/// in magnitude; so moving `u` by `2^-b` moves the value by at most `2^-b D`, and the same
/// holds along `v`: `2 × 2^-b D` for both. Linear mipmapping is `(1 - δ) τ[hi] + δ τ[lo]`,
/// linear in `δ` with slope `τ[lo] - τ[hi]`; both are weighted means of the texels read, so
/// the slope is at most `D`, and `δ` quantized to `2^-m` moves the value by at most
/// `2^-m D`. The quantized weights of each level change it by at most the bilinear bound
/// and `(1 - δ)`, `δ` mix those errors without enlarging them, so the whole is
///
/// `2 · 2^-subtexel_bits + 2^-mipmap_bits`.
///
/// Where δ is exactly 0 (a sampler without linear mipmapping, [`Filter::Bilinear`]) the
/// second term is not there: pass `mipmap_bits = u32::MAX`. NEAREST filtering has no
/// weights; where it differs, it picks another texel, which no fraction of `D` bounds.
pub fn subtexel_bound(subtexel_bits: u32, mipmap_bits: u32) -> f64 {
    // 2^-1100 underflows to 0, so the conversion to i32 cannot go wrong.
    let step = |bits: u32| 0.5f64.powi(bits.min(1100) as i32);
    2.0 * step(subtexel_bits) + step(mipmap_bits)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::TextureKind;

    const NONE: DVec2 = DVec2::ZERO;

    fn code(x: f64) -> u16 {
        (x * 65535.0).round() as u16
    }

    fn grey(v: &[u16]) -> Vec<[u16; 4]> {
        v.iter().map(|&g| [g, g, g, 65535]).collect()
    }

    fn tex(w: u32, h: u32, v: &[u16]) -> Texture {
        Texture::from_texels("t", TextureKind::Data, w, h, grey(v))
    }

    fn s(wrap: Wrap, filter: Filter) -> Sampler {
        Sampler {
            wrap,
            filter,
            lod_bias: 0.0,
            max_anisotropy: 1.0,
        }
    }

    fn r(x: DVec4) -> f64 {
        x.x
    }

    fn close(a: f64, b: f64) {
        assert!((a - b).abs() < 1e-12, "{a} != {b}");
    }

    /// 2×2: 0, 1000 on row 0; 2000, 65535 on row 1.
    fn two_by_two() -> Texture {
        tex(2, 2, &[0, 1000, 2000, 65535])
    }

    fn t(c: u16) -> f64 {
        f64::from(c) / 65535.0
    }

    #[test]
    fn bilinear_at_texel_centres_gives_the_texels() {
        let x = two_by_two();
        for wrap in [Wrap::Repeat, Wrap::Clamp] {
            let b = s(wrap, Filter::Bilinear);
            for (j, i, want) in [(0, 0, 0), (0, 1, 1000), (1, 0, 2000), (1, 1, 65535)] {
                let st = DVec2::new((i as f64 + 0.5) / 2.0, (j as f64 + 0.5) / 2.0);
                assert_eq!(r(b.sample(&x, st, NONE, NONE)), t(want), "{wrap:?} {i},{j}");
            }
            // The middle is the mean of all four, in either mode.
            let mid = b.sample(&x, DVec2::splat(0.5), NONE, NONE);
            close(r(mid), (t(0) + t(1000) + t(2000) + t(65535)) / 4.0);
            assert_eq!(mid.w, 1.0);
        }
    }

    #[test]
    fn repeat_wraps_across_the_edge_and_clamp_does_not() {
        let x = two_by_two();
        // s = 0 on row 0's centre: u - 0.5 = -0.5, so i0 = -1, i1 = 0, α = 0.5.
        let st = DVec2::new(0.0, 0.25);
        // Repeat: i0 = -1 mod 2 = 1, the mean of 1000 and 0.
        close(
            r(s(Wrap::Repeat, Filter::Bilinear).sample(&x, st, NONE, NONE)),
            (t(1000) + t(0)) / 2.0,
        );
        // Clamp: both are column 0.
        assert_eq!(
            r(s(Wrap::Clamp, Filter::Bilinear).sample(&x, st, NONE, NONE)),
            0.0
        );
        // The corner (0, 0): repeat mixes all four texels, each weight 1/4.
        close(
            r(s(Wrap::Repeat, Filter::Bilinear).sample(&x, DVec2::ZERO, NONE, NONE)),
            (t(0) + t(1000) + t(2000) + t(65535)) / 4.0,
        );
        // s = 1.25 repeats to s = 0.25 exactly.
        let b = s(Wrap::Repeat, Filter::Bilinear);
        let a = b.sample(&x, DVec2::new(1.25, 0.75), NONE, NONE);
        assert_eq!(a, b.sample(&x, DVec2::new(0.25, 0.75), NONE, NONE));
        assert_eq!(r(a), t(2000));
    }

    #[test]
    fn four_by_one_by_hand() {
        let x = tex(4, 1, &[0, 1000, 2000, 65535]);
        let b = s(Wrap::Clamp, Filter::Bilinear);
        let at = |s: f64| r(b.sample(&x, DVec2::new(s, 0.5), NONE, NONE));
        // s = 0.375: u - 0.5 = 1.0, i0 = 1, α = 0.
        assert_eq!(at(0.375), t(1000));
        // s = 0.4375: u - 0.5 = 1.25, 0.75 τ1 + 0.25 τ2.
        close(at(0.4375), 0.75 * t(1000) + 0.25 * t(2000));
        // Beyond the right edge clamp holds the last texel...
        assert_eq!(at(1.0), t(65535));
        assert_eq!(at(7.0), t(65535));
        // ...and repeat mixes it with the first: u - 0.5 = 3.5, τ3 and τ0 half each.
        let rep = s(Wrap::Repeat, Filter::Bilinear);
        close(
            r(rep.sample(&x, DVec2::new(1.0, 0.5), NONE, NONE)),
            t(65535) / 2.0,
        );
        // A height of 1: v - 0.5 = -0.5 at t = 0 reads row -1 and row 0, both row 0.
        assert_eq!(r(b.sample(&x, DVec2::new(0.375, 0.0), NONE, NONE)), t(1000));
    }

    #[test]
    fn nearest_picks_the_floor() {
        let x = tex(4, 1, &[0, 1000, 2000, 65535]);
        let at = |wrap, s: f64| {
            r(self::s(wrap, Filter::Nearest).sample(&x, DVec2::new(s, 0.5), NONE, NONE))
        };
        // i = floor(s × 4).
        assert_eq!(at(Wrap::Clamp, 0.49), t(1000));
        assert_eq!(at(Wrap::Clamp, 0.5), t(2000));
        assert_eq!(at(Wrap::Clamp, 0.2499), t(0));
        // s = 1: i = 4, which repeat takes to 0 and clamp to 3.
        assert_eq!(at(Wrap::Repeat, 1.0), t(0));
        assert_eq!(at(Wrap::Clamp, 1.0), t(65535));
        // s = -0.01: i = floor(-0.04) = -1, repeat 3, clamp 0.
        assert_eq!(at(Wrap::Repeat, -0.01), t(65535));
        assert_eq!(at(Wrap::Clamp, -0.01), t(0));
        // Far away: i = -9 mod 4 = 3.
        assert_eq!(at(Wrap::Repeat, -2.1), t(65535));
    }

    #[test]
    fn lod_of_known_derivatives() {
        let x = tex(16, 16, &[0; 256]).with_mips();
        assert_eq!(x.levels.len(), 5);
        let tri = s(Wrap::Repeat, Filter::Trilinear);
        // ∂s/∂x = 4/16: ρx = 4 texels a pixel, λ = 2.
        let dx = DVec2::new(0.25, 0.0);
        assert_eq!(tri.lod(&x, dx, NONE), 2.0);
        // ρ is the larger of ρx and ρy, each a Euclidean length: (3, 4)/16 gives 5.
        let dy = DVec2::new(3.0, 4.0) / 16.0;
        close(tri.lod(&x, dx, dy), 5f64.log2());
        // The bias adds before the clamp.
        let biased = Sampler {
            lod_bias: 0.5,
            ..tri
        };
        assert_eq!(biased.lod(&x, dx, NONE), 2.5);
        // ρ = 16: λ = 4 = maxLod; with the bias 4.5, clamped to 4.
        let dx = DVec2::new(1.0, 0.0);
        assert_eq!(tri.lod(&x, dx, NONE), 4.0);
        assert_eq!(biased.lod(&x, dx, NONE), 4.0);
        // Far beyond: still maxLod.
        assert_eq!(tri.lod(&x, DVec2::new(1e6, 0.0), NONE), 4.0);
        // Magnified (ρ = 1/2, λ = -1) and constant (ρ = 0, λ = -∞): minLod.
        assert_eq!(tri.lod(&x, DVec2::new(1.0 / 32.0, 0.0), NONE), 0.0);
        assert_eq!(tri.lod(&x, NONE, NONE), 0.0);
        assert_eq!(tri.lod(&x, DVec2::splat(f64::NAN), NONE), 0.0);
        // A negative bias lowers it: 2 - 1.5 = 0.5.
        let down = Sampler {
            lod_bias: -1.5,
            ..tri
        };
        assert_eq!(down.lod(&x, DVec2::new(0.25, 0.0), NONE), 0.5);
        // Bilinear and nearest stop at maxLod = 0.
        assert_eq!(s(Wrap::Repeat, Filter::Bilinear).lod(&x, dx, NONE), 0.0);
        assert_eq!(s(Wrap::Clamp, Filter::Nearest).lod(&x, dx, NONE), 0.0);
        // A non-square texture scales s by its width and t by its height.
        let wide = tex(8, 2, &[0; 16]).with_mips();
        assert_eq!(wide.levels.len(), 4);
        assert_eq!(tri.lod(&wide, NONE, DVec2::new(0.0, 1.0)), 1.0);
        assert_eq!(tri.lod(&wide, DVec2::new(0.5, 0.0), NONE), 2.0);
    }

    /// A 4×4 texture whose levels are constant: 0.2 at level 0, 0.6 at 1, 1.0 at 2.
    fn constant_levels() -> Texture {
        let level = |n: u32, v: f64| MipLevel {
            width: n,
            height: n,
            texels: grey(&vec![code(v); (n * n) as usize]),
        };
        Texture {
            path: "levels".into(),
            kind: TextureKind::Data,
            levels: vec![level(4, 0.2), level(2, 0.6), level(1, 1.0)],
        }
    }

    #[test]
    fn trilinear_mixes_the_two_levels_by_the_fraction() {
        let x = constant_levels();
        let tri = s(Wrap::Repeat, Filter::Trilinear);
        let st = DVec2::new(0.3, 0.7);
        // ρ = 4 × ∂s/∂x; choose it to give each λ.
        let at = |lambda: f64| {
            let dx = DVec2::new(lambda.exp2() / 4.0, 0.0);
            r(tri.sample(&x, st, dx, NONE))
        };
        let (l0, l1, l2) = (t(code(0.2)), t(code(0.6)), t(code(1.0)));
        // λ = 0.5: d_hi = 0, d_lo = 1, δ = 0.5.
        close(at(0.5), 0.5 * l0 + 0.5 * l1);
        // λ = 1.25: d_hi = 1, d_lo = 2, δ = 0.25: 0.75 τ[1] + 0.25 τ[2].
        close(at(1.25), 0.75 * l1 + 0.25 * l2);
        // λ = 1 exactly: level 1 alone (the weights of a constant level sum to 1 only to
        // the last bit, hence `close`).
        close(at(1.0), l1);
        // λ = 2 (maxLod) and beyond: the 1×1 level, d_lo = min(3, q) = 2.
        close(at(2.0), l2);
        close(at(9.0), l2);
        // Magnified: level 0.
        close(at(-3.0), l0);
        // Bilinear and nearest never leave level 0, however minified.
        for f in [Filter::Bilinear, Filter::Nearest] {
            let dx = DVec2::new(4.0, 0.0);
            close(r(s(Wrap::Repeat, f).sample(&x, st, dx, NONE)), l0);
        }
        // The bias moves the level: λ = 0.5 + 0.25.
        let biased = Sampler {
            lod_bias: 0.25,
            ..tri
        };
        let dx = DVec2::new(0.5f64.exp2() / 4.0, 0.0);
        close(r(biased.sample(&x, st, dx, NONE)), 0.25 * l0 + 0.75 * l1);
    }

    #[test]
    fn trilinear_over_a_built_chain_by_hand() {
        // A 2×2 checker: level 1 is the 1×1 mean, (0 + 65535 + 65535 + 0)/4 = 32767.5,
        // rounded to 32768.
        let x = tex(2, 2, &[0, 65535, 65535, 0]).with_mips();
        assert_eq!(x.levels[1].texels, grey(&[32768]));
        let tri = s(Wrap::Clamp, Filter::Trilinear);
        // Texel (0, 0)'s centre, λ = 0.5 (ρ = 2^0.5 = 2 × ∂s/∂x): level 0 gives τ00 = 0;
        // the 1×1 level gives its one texel whatever the weights.
        let dx = DVec2::new(0.5f64.exp2() / 2.0, 0.0);
        let got = r(tri.sample(&x, DVec2::splat(0.25), dx, NONE));
        close(got, 0.5 * 0.0 + 0.5 * t(32768));
        // The same at λ = 0.75: 0.25 τ[0] + 0.75 τ[1].
        let dx = DVec2::new(0.75f64.exp2() / 2.0, 0.0);
        close(
            r(tri.sample(&x, DVec2::splat(0.25), dx, NONE)),
            0.75 * t(32768),
        );
        // A texture without its chain has one level: trilinear reads it alone.
        let flat = tex(2, 2, &[0, 65535, 65535, 0]);
        assert_eq!(r(tri.sample(&flat, DVec2::splat(0.25), dx, NONE)), 0.0);
    }

    #[test]
    fn nearest_mipmap_mode_reads_level_0_only() {
        // Nearest and bilinear use mipmapMode NEAREST with maxLod 0: d = nearest(0) = 0.
        let x = constant_levels();
        let dx = DVec2::new(100.0, 0.0);
        let n = s(Wrap::Clamp, Filter::Nearest);
        assert_eq!(r(n.sample(&x, DVec2::splat(0.9), dx, dx)), t(code(0.2)));
    }

    #[test]
    fn the_bound_covers_one_quantization_step() {
        assert_eq!(subtexel_bound(8, 6), 2.0 / 256.0 + 1.0 / 64.0);
        assert_eq!(subtexel_bound(4, 4), 3.0 / 16.0);
        assert_eq!(subtexel_bound(8, u32::MAX), 2.0 / 256.0);
        // Each term is reached. Bilinear: on 0, D, D, 2D a diagonal move of one step 2^-b
        // in u and in v moves the value by 2 × 2^-b D.
        let (b, m) = (4u32, 3u32);
        let (step, dd) = (0.5f64.powi(b as i32), 1.0 / 65535.0);
        let ramp = tex(2, 2, &[0, 1, 1, 2]);
        let bil = s(Wrap::Clamp, Filter::Bilinear);
        let st = DVec2::splat(0.5);
        let moved = bil.sample(&ramp, st + DVec2::splat(step / 2.0), NONE, NONE);
        close(
            r(moved - bil.sample(&ramp, st, NONE, NONE)),
            subtexel_bound(b, u32::MAX) * dd,
        );
        // Mipmapping: between constant levels D apart, one step 2^-m of λ moves it 2^-m D.
        let x = constant_levels();
        let d = t(code(0.6)) - t(code(0.2));
        let tri = s(Wrap::Clamp, Filter::Trilinear);
        let dx = DVec2::new(0.5f64.exp2() / 4.0, 0.0);
        let up = Sampler {
            lod_bias: 0.5f64.powi(m as i32),
            ..tri
        };
        let moved = r(up.sample(&x, st, dx, NONE) - tri.sample(&x, st, dx, NONE));
        assert!((moved - 0.5f64.powi(m as i32) * d).abs() < 1e-9, "{moved}");
        // And never exceeded: moving u and v by one step of 2^-b texels at level 0 (less
        // below it) and λ by one step of 2^-m moves the sample by at most the bound times
        // the texture's range, a D for every sample.
        let mut seed = 12345u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 33) as u16
        };
        let v: Vec<u16> = (0..64).map(|_| next()).collect();
        let range = t(*v.iter().max().unwrap()) - t(*v.iter().min().unwrap());
        let x = tex(8, 8, &v).with_mips();
        let bound = subtexel_bound(b, m) * range;
        for wrap in [Wrap::Repeat, Wrap::Clamp] {
            for k in 0..400 {
                let f = f64::from(k);
                let st = DVec2::new((f * 0.618).fract() * 1.4 - 0.2, (f * 0.377).fract());
                let lambda = (f * 0.123).fract() * 3.2 - 0.1;
                let dx = DVec2::new(lambda.exp2() / 8.0, 0.0);
                let a = Sampler {
                    wrap,
                    filter: Filter::Trilinear,
                    lod_bias: 0.0,
                    max_anisotropy: 1.0,
                };
                let moved = Sampler {
                    lod_bias: 0.5f64.powi(m as i32),
                    ..a
                };
                let step = DVec2::splat(0.5f64.powi(b as i32) / 8.0);
                let d = (a.sample(&x, st, dx, NONE) - moved.sample(&x, st + step, dx, NONE)).abs();
                assert!(
                    d.max_element() <= bound + 1e-12,
                    "{d} > {bound} at {st} λ {lambda}"
                );
            }
        }
    }
}
