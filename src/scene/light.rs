//! Lights as the lighting equation sees them: a flat list of point-like samples.
//!
//! A distributed source is, by the spec, the sum of `samples` point sources at fixed
//! quadrature points. Expanding them here, once, gives the CPU reference and the GPU the very
//! same points, so the two can only differ in arithmetic, not in where the light is.

use super::Light;
use glam::DVec3;

/// How a sample's direction and attenuation are found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SampleKind {
    /// At `position`; attenuated by its own distance.
    Point,
    /// From direction `position` (the unit vector towards the light); not attenuated.
    Directional,
}

/// One point or directional source, in camera-relative world space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightSample {
    /// Point or directional.
    pub kind: SampleKind,
    /// Position (point) or the unit vector towards the light (directional).
    pub position: DVec3,
    /// `I_p` of this sample, per channel.
    pub intensity: DVec3,
    /// `[K_c, K_l, K_q]`.
    pub attenuation: DVec3,
    /// For a rect's samples, the panel's unit normal: the sample's intensity towards P is
    /// scaled by `max(cos t, 0)`. `None` for sources that emit equally in all directions.
    pub panel_normal: Option<DVec3>,
    /// A spot light's cone: its intensity towards P is scaled by [`Cone::factor`].
    pub cone: Option<Cone>,
    /// Which light of the scene it belongs to (its index in `[[light]]`).
    pub light: u32,
    /// Where its light casts shadows, the light's place among those that do (in scene
    /// order, `0 .. MAX_SHADOWED_LIGHTS`): its `shadow` layer channel and its share of flat
    /// and Gouraud shading. `None` for a light without shadows.
    pub shadow: Option<u32>,
}

/// A spot light's cone, as glTF's `KHR_lights_punctual` defines its falloff.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cone {
    /// The unit axis: the direction in which the light travels.
    pub axis: DVec3,
    /// `cos(outer_cone_degrees)`.
    pub cos_outer: f64,
    /// `1 / max(1e-3, cos(inner) - cos(outer))`.
    pub scale: f64,
}

impl Cone {
    /// The cone of half-angles `inner` ..= `outer` degrees about `direction`.
    pub fn new(direction: [f64; 3], inner: f64, outer: f64) -> Cone {
        let cos_outer = outer.to_radians().cos();
        Cone {
            axis: DVec3::from(direction).normalize(),
            cos_outer,
            scale: 1.0 / (inner.to_radians().cos() - cos_outer).max(1e-3),
        }
    }

    /// glTF's spot factor for the unit direction `from_light` (from the light towards the
    /// point): `clamp((cos angle - cos outer) * scale, 0, 1)^2`. Mirror: `spot_factor` in
    /// lighting.glsl.
    pub fn factor(&self, from_light: DVec3) -> f64 {
        let t = ((self.axis.dot(from_light) - self.cos_outer) * self.scale).clamp(0.0, 1.0);
        t * t
    }
}

/// The `cols x rows` midpoint grid used for a rect of `samples` points: `cols` is the divisor
/// of `samples` closest to `sqrt(samples * |u| / |v|)`, so cells are as square as the count
/// allows and the count is exactly `samples`.
pub fn quadrature_grid(samples: u32, len_u: f64, len_v: f64) -> (u32, u32) {
    let ideal = (f64::from(samples) * len_u / len_v).sqrt();
    let cols = (1..=samples)
        .filter(|c| samples % c == 0)
        .min_by(|a, b| {
            let da = (f64::from(*a) - ideal).abs();
            let db = (f64::from(*b) - ideal).abs();
            da.total_cmp(&db)
        })
        .unwrap_or(1);
    (cols, samples / cols)
}

/// Samples per group of [`expand_lights`]'s order: `[point, directional, rect, tube, spot]`.
pub fn sample_counts(lights: &[Light]) -> [u32; 5] {
    let mut counts = [0u32; 5];
    for l in lights {
        counts[group(l)] += match l {
            Light::Rect { samples, .. } | Light::Tube { samples, .. } => *samples,
            _ => 1,
        };
    }
    counts
}

/// Which group of the sample list a light's samples go to.
fn group(light: &Light) -> usize {
    match light {
        Light::Point { .. } => 0,
        Light::Directional { .. } => 1,
        Light::Rect { .. } => 2,
        Light::Tube { .. } => 3,
        Light::Spot { .. } => 4,
    }
}

/// Each light's place among the lights with shadows (scene order), `None` for the others:
/// what [`LightSample::shadow`] holds.
pub fn shadow_slots(lights: &[Light]) -> Vec<Option<u32>> {
    let mut next = 0;
    lights
        .iter()
        .map(|l| {
            l.shadows().then(|| {
                next += 1;
                next - 1
            })
        })
        .collect()
}

/// Expands the scene's lights into samples relative to `eye`, grouped by kind: point lights,
/// then directional lights, then rect samples, then tube samples, then spot lights (scene
/// order within each group). The GPU's specialized pipelines loop over each group separately; summing in the
/// same order everywhere keeps the CPU, specialized and generic results bit-comparable.
pub fn expand_lights(lights: &[Light], eye: DVec3) -> Vec<LightSample> {
    let mut out = Vec::new();
    let slots = shadow_slots(lights);
    let mut ordered: Vec<(usize, &Light)> = lights.iter().enumerate().collect();
    ordered.sort_by_key(|(_, l)| group(l));
    for (index, light) in ordered {
        let (index, shadow) = (index as u32, slots[index]);
        match light {
            Light::Point {
                position,
                intensity,
                attenuation,
                ..
            } => out.push(LightSample {
                kind: SampleKind::Point,
                position: DVec3::from(*position) - eye,
                intensity: DVec3::from(*intensity),
                attenuation: DVec3::from(*attenuation),
                panel_normal: None,
                cone: None,
                light: index,
                shadow,
            }),
            Light::Spot {
                position,
                direction,
                inner_cone_degrees,
                outer_cone_degrees,
                intensity,
                attenuation,
                ..
            } => out.push(LightSample {
                kind: SampleKind::Point,
                position: DVec3::from(*position) - eye,
                intensity: DVec3::from(*intensity),
                attenuation: DVec3::from(*attenuation),
                panel_normal: None,
                cone: Some(Cone::new(
                    *direction,
                    *inner_cone_degrees,
                    *outer_cone_degrees,
                )),
                light: index,
                shadow,
            }),
            Light::Directional {
                direction,
                intensity,
                ..
            } => out.push(LightSample {
                kind: SampleKind::Directional,
                position: -DVec3::from(*direction).normalize(),
                intensity: DVec3::from(*intensity),
                attenuation: DVec3::new(1.0, 0.0, 0.0),
                panel_normal: None,
                cone: None,
                light: index,
                shadow,
            }),
            Light::Rect {
                center,
                edge_u,
                edge_v,
                intensity,
                attenuation,
                samples,
                ..
            } => {
                let (u, v) = (DVec3::from(*edge_u), DVec3::from(*edge_v));
                let normal = u.cross(v).normalize();
                let (cols, rows) = quadrature_grid(*samples, u.length(), v.length());
                let each = DVec3::from(*intensity) / f64::from(*samples);
                let corner = DVec3::from(*center) - eye - 0.5 * u - 0.5 * v;
                for r in 0..rows {
                    for c in 0..cols {
                        let s = (f64::from(c) + 0.5) / f64::from(cols);
                        let t = (f64::from(r) + 0.5) / f64::from(rows);
                        out.push(LightSample {
                            kind: SampleKind::Point,
                            position: corner + s * u + t * v,
                            intensity: each,
                            attenuation: DVec3::from(*attenuation),
                            panel_normal: Some(normal),
                            cone: None,
                            light: index,
                            shadow,
                        });
                    }
                }
            }
            Light::Tube {
                from,
                to,
                intensity,
                attenuation,
                samples,
                ..
            } => {
                let (a, b) = (DVec3::from(*from) - eye, DVec3::from(*to) - eye);
                let each = DVec3::from(*intensity) / f64::from(*samples);
                for i in 0..*samples {
                    let t = (f64::from(i) + 0.5) / f64::from(*samples);
                    out.push(LightSample {
                        kind: SampleKind::Point,
                        position: a + t * (b - a),
                        intensity: each,
                        attenuation: DVec3::from(*attenuation),
                        panel_normal: None,
                        cone: None,
                        light: index,
                        shadow,
                    });
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_uses_exactly_the_sample_count() {
        assert_eq!(quadrature_grid(16, 1.0, 1.0), (4, 4));
        assert_eq!(quadrature_grid(8, 2.0, 1.0), (4, 2));
        assert_eq!(
            quadrature_grid(7, 1.0, 1.0).0 * quadrature_grid(7, 1.0, 1.0).1,
            7
        );
        assert_eq!(quadrature_grid(1, 1.0, 1.0), (1, 1));
    }

    #[test]
    fn rect_samples_are_cell_midpoints_with_shared_intensity() {
        let l = Light::Rect {
            center: [0.0, 4.0, 0.0],
            edge_u: [2.0, 0.0, 0.0],
            edge_v: [0.0, 0.0, 2.0],
            intensity: [4.0, 4.0, 4.0],
            attenuation: [1.0, 0.0, 0.0],
            samples: 4,
            shadows: false,
        };
        let s = expand_lights(&[l], DVec3::new(0.0, 1.0, 0.0));
        assert_eq!(s.len(), 4);
        assert_eq!(s[0].position, DVec3::new(-0.5, 3.0, -0.5));
        assert_eq!(s[3].position, DVec3::new(0.5, 3.0, 0.5));
        assert!(s.iter().all(|x| x.intensity == DVec3::ONE));
        // edge_u x edge_v = x cross z = -y: the panel faces down.
        assert_eq!(s[0].panel_normal, Some(DVec3::new(0.0, -1.0, 0.0)));
    }

    #[test]
    fn tube_samples_are_segment_midpoints() {
        let l = Light::Tube {
            from: [0.0, 0.0, 0.0],
            to: [4.0, 0.0, 0.0],
            intensity: [1.0; 3],
            attenuation: [1.0, 0.0, 0.0],
            samples: 2,
            shadows: false,
        };
        let s = expand_lights(&[l], DVec3::ZERO);
        assert_eq!(s[0].position.x, 1.0);
        assert_eq!(s[1].position.x, 3.0);
        assert_eq!(s[1].intensity, DVec3::splat(0.5));
    }
}
