//! Exact visibility: whether nearby surfaces block a light's point source from a point.
//!
//! The one definition both references use (docs/shadows.md): a point source at `S` lights
//! `P` only where the open segment from `P` to `S` meets no surface of a shadow-casting
//! object; a directional light's segment is the ray from `P` against the light's direction.
//! The CPU reference casts it against the triangles the GPU draws ([`super::bvh::Bvh`]),
//! the analytic backend against the exact shapes; the GPU's shadow maps approximate it, and
//! their error is measured against it.
//!
//! The segment's ends are left out by [`END_GAP`] of the scale of the coordinates, so that
//! the surface `P` lies on (whose f64 position is exact to about 1e-16 of it) and a light
//! on a surface never block themselves, while anything farther than a billionth of the
//! scene's size from either end does.

#![forbid(unsafe_code)]

use super::bvh::Bvh;
use crate::scene::{LightSample, SampleKind};
use glam::DVec3;

/// What is left out at each end of a shadow segment, relative to `1 + |P| + |S|`.
pub const END_GAP: f64 = 1e-9;

/// The surfaces that cast shadows.
pub trait Occluders {
    /// Whether a shadow-casting surface meets `o + t d` for some `t` in the open interval
    /// `(t0, t1)`.
    fn blocks(&self, o: DVec3, d: DVec3, t0: f64, t1: f64) -> bool;
}

impl Occluders for Bvh {
    fn blocks(&self, o: DVec3, d: DVec3, t0: f64, t1: f64) -> bool {
        self.occludes(o, d, t0, t1)
    }
}

/// The shadow segment from `p` to `sample`: `(origin, direction, t0, t1)`, the open
/// interval already shortened by [`END_GAP`] at each end.
pub fn shadow_segment(p: DVec3, sample: &LightSample) -> (DVec3, DVec3, f64, f64) {
    match sample.kind {
        SampleKind::Directional => {
            let gap = END_GAP * (1.0 + p.length());
            (p, sample.position, gap, f64::INFINITY)
        }
        SampleKind::Point => {
            let d = sample.position - p;
            let len = d.length();
            let gap = END_GAP * (1.0 + p.length() + sample.position.length()) / len.max(1e-300);
            (p, d, gap, 1.0 - gap)
        }
    }
}

/// Whether `sample` reaches `p` with nothing of `occluders` in the way.
pub fn visible(occluders: &(impl Occluders + ?Sized), p: DVec3, sample: &LightSample) -> bool {
    let (o, d, t0, t1) = shadow_segment(p, sample);
    t0 >= t1 || !occluders.blocks(o, d, t0, t1)
}

/// Per light sample, whether it reaches `p`: 1 or 0 for a sample whose light casts shadows,
/// 1 for the others (and everywhere where `receives` is false). What [`super::lighting`]'s
/// shading multiplies each sample's term by.
pub fn sample_visibility(
    occluders: &(impl Occluders + ?Sized),
    p: DVec3,
    samples: &[LightSample],
    receives: bool,
) -> Vec<f64> {
    samples
        .iter()
        .map(|s| {
            if !receives || s.shadow.is_none() || visible(occluders, p, s) {
                1.0
            } else {
                0.0
            }
        })
        .collect()
}

/// Per light with shadows (by its [`LightSample::shadow`] slot), the fraction of its point
/// sources that `per_sample` (as [`sample_visibility`] gives it) says reach the point: what
/// the `shadow` layer holds and what flat and Gouraud shading scale each light's share by.
/// Slots past the scene's lights are 1.
pub fn light_fractions(
    samples: &[LightSample],
    per_sample: &[f64],
) -> [f64; crate::scene::MAX_SHADOWED_LIGHTS] {
    let mut sum = [0.0; crate::scene::MAX_SHADOWED_LIGHTS];
    let mut count = [0u32; crate::scene::MAX_SHADOWED_LIGHTS];
    for (s, v) in samples.iter().zip(per_sample) {
        if let Some(k) = s.shadow {
            sum[k as usize] += v;
            count[k as usize] += 1;
        }
    }
    let mut out = [1.0; crate::scene::MAX_SHADOWED_LIGHTS];
    for k in 0..out.len() {
        if count[k] > 0 {
            out[k] = sum[k] / f64::from(count[k]);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(at: DVec3) -> LightSample {
        LightSample {
            kind: SampleKind::Point,
            position: at,
            intensity: DVec3::ONE,
            attenuation: DVec3::X,
            panel_normal: None,
            cone: None,
            light: 0,
            shadow: Some(0),
        }
    }

    /// A unit square in y = `y`, x and z in [-0.5, 0.5].
    fn square(y: f64) -> Bvh {
        let c = |x: f64, z: f64| DVec3::new(x, y, z);
        Bvh::new(vec![
            [c(-0.5, -0.5), c(0.5, -0.5), c(0.5, 0.5)],
            [c(-0.5, -0.5), c(0.5, 0.5), c(-0.5, 0.5)],
        ])
    }

    #[test]
    fn a_square_between_point_and_light_blocks_it_and_only_there() {
        let occ = square(1.0);
        let light = point(DVec3::new(0.0, 2.0, 0.0));
        // Straight below: the square is in the way; its shadow on y = 0 is the square
        // scaled by 2 about the light's foot, so |x| < 1 is in umbra.
        assert!(!visible(&occ, DVec3::ZERO, &light));
        assert!(!visible(&occ, DVec3::new(0.99, 0.0, 0.0), &light));
        assert!(visible(&occ, DVec3::new(1.01, 0.0, 0.0), &light));
        // A point on the square itself is not blocked by it, nor a light on it.
        assert!(visible(&occ, DVec3::new(0.2, 1.0, 0.1), &light));
        assert!(visible(
            &occ,
            DVec3::ZERO,
            &point(DVec3::new(0.1, 1.0, 0.0))
        ));
        // Beyond the light: the segment ends at the light.
        assert!(visible(
            &occ,
            DVec3::new(0.0, 3.0, 0.0),
            &point(DVec3::new(0.0, 2.5, 0.0))
        ));
    }

    #[test]
    fn a_directional_light_is_blocked_along_its_whole_ray() {
        let occ = square(1e6);
        let mut sun = point(DVec3::Y);
        sun.kind = SampleKind::Directional;
        assert!(!visible(&occ, DVec3::ZERO, &sun));
        sun.position = DVec3::new(1.0, 1.0, 0.0).normalize();
        assert!(visible(&occ, DVec3::ZERO, &sun));
    }

    #[test]
    fn grazing_light_over_a_tiled_floor_is_never_blocked_by_the_floor() {
        // A floor of 64 x 64 quads in y = 0 and a sun 1 degree above the horizon: every
        // point of the floor sees it (no acne in the definition itself).
        let mut tris = Vec::new();
        for i in 0..64 {
            for j in 0..64 {
                let c = |a: f64, b: f64| DVec3::new(a / 8.0 - 4.0, 0.0, b / 8.0 - 4.0);
                let (x, z) = (f64::from(i), f64::from(j));
                tris.push([c(x, z), c(x + 1.0, z), c(x + 1.0, z + 1.0)]);
                tris.push([c(x, z), c(x + 1.0, z + 1.0), c(x, z + 1.0)]);
            }
        }
        let floor = Bvh::new(tris);
        let e = 1f64.to_radians();
        let mut sun = point(DVec3::new(e.cos(), e.sin(), 0.3).normalize());
        sun.kind = SampleKind::Directional;
        for k in 0..1000 {
            let t = f64::from(k) / 1000.0;
            let p = DVec3::new(7.9 * t - 3.95, 0.0, 3.1 * t.sin() - 1.0);
            assert!(visible(&floor, p, &sun), "{p}");
        }
    }

    #[test]
    fn fractions_average_each_lights_samples() {
        let samples: Vec<LightSample> = (0..4)
            .map(|i| {
                let mut s = point(DVec3::ZERO);
                s.shadow = if i < 3 { Some(1) } else { None };
                s
            })
            .collect();
        let f = light_fractions(&samples, &[1.0, 0.0, 0.0, 0.0]);
        assert_eq!(f[1], 1.0 / 3.0);
        assert_eq!(f[0], 1.0);
    }
}
