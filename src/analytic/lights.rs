//! Distributed lights in the limit of infinitely many samples.
//!
//! The spec defines a rect or tube light as the sum of `samples` point sources at midpoint
//! quadrature points (section 2). As the count grows that sum converges to an integral over
//! the source, which is what this module evaluates:
//!
//! - rect, diffuse term, attenuation exactly `[0, 0, 1]`: exact, by Lambert's polygon formula
//!   ([`super::polygon`]), `K_d · I_p · π F / area`, with the panel clipped to the surface's
//!   horizon and zero on the panel's dark side;
//! - rect, every other term (the diffuse term under any other attenuation, the specular term):
//!   adaptive G7/K15 quadrature over the panel to an absolute tolerance of [`TOLERANCE`] on the
//!   unclamped intensity of each channel;
//! - tube, both terms: adaptive quadrature along the segment, same tolerance.

use super::polygon;
use super::quadrature::{integrate, integrate_unit_square};
use crate::scene::Light;
use crate::shading::lighting::{attenuation, specular_term, SurfaceMaterial};
use glam::DVec3;

/// Absolute tolerance of every numerically converged term, in units of stored intensity
/// (1 = full scale): a fiftieth of an 8-bit step, and a hundredth of the EXR parity bound.
pub const TOLERANCE: f64 = 1e-6;

/// A rect or tube light, camera-relative.
#[derive(Clone, Debug, PartialEq)]
pub enum Distributed {
    /// A one-sided Lambertian panel.
    Rect {
        /// The corner `center - u/2 - v/2`.
        corner: DVec3,
        /// Full edge vectors.
        u: DVec3,
        /// Full edge vectors.
        v: DVec3,
        /// Unit emitting normal, `normalize(u x v)`.
        normal: DVec3,
        /// Total `I_p`.
        intensity: DVec3,
        /// `[K_c, K_l, K_q]`.
        attenuation: DVec3,
    },
    /// A segment.
    Tube {
        /// One end.
        from: DVec3,
        /// The other end.
        to: DVec3,
        /// Total `I_p`.
        intensity: DVec3,
        /// `[K_c, K_l, K_q]`.
        attenuation: DVec3,
    },
}

impl Distributed {
    /// The rect or tube `light` relative to `eye`; `None` for point and directional lights.
    pub fn new(light: &Light, eye: DVec3) -> Option<Distributed> {
        match light {
            Light::Rect {
                center,
                edge_u,
                edge_v,
                intensity,
                attenuation,
                ..
            } => {
                let (u, v) = (DVec3::from(*edge_u), DVec3::from(*edge_v));
                Some(Distributed::Rect {
                    corner: DVec3::from(*center) - eye - 0.5 * u - 0.5 * v,
                    u,
                    v,
                    normal: u.cross(v).normalize(),
                    intensity: DVec3::from(*intensity),
                    attenuation: DVec3::from(*attenuation),
                })
            }
            Light::Tube {
                from,
                to,
                intensity,
                attenuation,
                ..
            } => Some(Distributed::Tube {
                from: DVec3::from(*from) - eye,
                to: DVec3::from(*to) - eye,
                intensity: DVec3::from(*intensity),
                attenuation: DVec3::from(*attenuation),
            }),
            _ => None,
        }
    }

    /// The converged contribution at `p` (normal `n`, view `v`), before clamping.
    pub fn contribution(&self, p: DVec3, n: DVec3, view: DVec3, m: &SurfaceMaterial) -> DVec3 {
        match *self {
            Distributed::Rect {
                corner,
                u,
                v,
                normal,
                intensity,
                attenuation: k,
            } => {
                if (p - corner).dot(normal) <= 0.0 {
                    return DVec3::ZERO;
                }
                let exact_diffuse = k == DVec3::new(0.0, 0.0, 1.0);
                let want_spec = m.ks != DVec3::ZERO;
                let area = u.cross(v).length();
                let scale = intensity.max_element() * m.kd.max(m.ks).max_element();
                let tol = TOLERANCE / scale.max(1e-300);
                let [mut diffuse, specular] = if !exact_diffuse || want_spec {
                    integrate_unit_square(
                        &mut |s, t| {
                            let q = corner + s * u + t * v;
                            let [d, sp] = point_terms(p, n, view, q, Some(normal), k, m);
                            // The exact diffuse term is not integrated: only the specular
                            // term then steers the subdivision.
                            [if exact_diffuse { 0.0 } else { d }, sp]
                        },
                        tol,
                    )
                } else {
                    [0.0, 0.0]
                };
                if exact_diffuse {
                    let quad = [corner, corner + u, corner + u + v, corner + v];
                    diffuse = std::f64::consts::PI * polygon::form_factor(p, n, &quad) / area;
                }
                intensity * (m.kd * diffuse + m.ks * specular)
            }
            Distributed::Tube {
                from,
                to,
                intensity,
                attenuation: k,
            } => {
                let scale = intensity.max_element() * m.kd.max(m.ks).max_element();
                let tol = TOLERANCE / scale.max(1e-300);
                let [diffuse, specular] = integrate(
                    &mut |t| point_terms(p, n, view, from + t * (to - from), None, k, m),
                    0.0,
                    1.0,
                    tol,
                );
                intensity * (m.kd * diffuse + m.ks * specular)
            }
        }
    }
}

impl Distributed {
    /// What of the light reaches `p` (normal `n`, view `v`) where `visible(q)` says whether
    /// the source's point `q` does, before clamping, and the visible fraction of the
    /// source (its area or length): the integral over the visible part only
    /// ([`super::shadowed`]), to [`SHADOWED_TOLERANCE`].
    pub fn shadowed(
        &self,
        p: DVec3,
        n: DVec3,
        view: DVec3,
        m: &SurfaceMaterial,
        visible: &mut dyn FnMut(DVec3) -> bool,
    ) -> (DVec3, f64) {
        use super::shadowed::{across, line_pattern, visible_line, LINE_SAMPLES};
        match *self {
            Distributed::Rect {
                corner,
                u,
                v,
                normal,
                intensity,
                attenuation: k,
            } => {
                let scale = intensity.max_element() * m.kd.max(m.ks).max_element();
                let tol = SHADOWED_TOLERANCE / scale.max(1e-300);
                let at = |s: f64, t: f64| corner + s * u + t * v;
                let visible = std::cell::RefCell::new(visible);
                let [d, s, area] = across(
                    &mut |t| line_pattern(&mut |s| (visible.borrow_mut())(at(s, t))),
                    &mut |t| {
                        let line = visible_line(
                            &mut |s| (visible.borrow_mut())(at(s, t)),
                            &mut |s| point_terms(p, n, view, at(s, t), Some(normal), k, m),
                            // Below the share of the least piece `across` may split into
                            // (one per line sample): an inner residue above a piece's
                            // share would keep its halving refinement from ever stopping.
                            0.1 * tol / LINE_SAMPLES as f64,
                        );
                        [line.sum[0], line.sum[1], line.length]
                    },
                    tol,
                );
                (intensity * (m.kd * d + m.ks * s), area)
            }
            Distributed::Tube {
                from,
                to,
                intensity,
                attenuation: k,
            } => {
                let scale = intensity.max_element() * m.kd.max(m.ks).max_element();
                let tol = SHADOWED_TOLERANCE / scale.max(1e-300);
                let at = |t: f64| from + t * (to - from);
                let line = visible_line(
                    &mut |t| visible(at(t)),
                    &mut |t| point_terms(p, n, view, at(t), None, k, m),
                    tol,
                );
                let [d, s] = line.sum;
                (intensity * (m.kd * d + m.ks * s), line.length)
            }
        }
    }

    /// The points whose convex hull the source is: a rect's corners, a tube's ends.
    pub fn hull(&self) -> Vec<DVec3> {
        match *self {
            Distributed::Rect { corner, u, v, .. } => {
                vec![corner, corner + u, corner + u + v, corner + v]
            }
            Distributed::Tube { from, to, .. } => vec![from, to],
        }
    }
}

/// Tolerance of a shadowed distributed light's converged term, in units of stored
/// intensity: coarser than [`TOLERANCE`], since where an occluder's silhouette crosses the
/// source the integrand jumps (docs/shadows.md).
pub const SHADOWED_TOLERANCE: f64 = 1e-5;

/// `[f_att · emit · max(N.L, 0), f_att · emit · S]` for a unit source at `q`: the integrands,
/// the same expression as [`crate::shading::lighting::light_contribution`] per sample.
fn point_terms(
    p: DVec3,
    n: DVec3,
    v: DVec3,
    q: DVec3,
    panel_normal: Option<DVec3>,
    k: DVec3,
    m: &SurfaceMaterial,
) -> [f64; 2] {
    let to_light = q - p;
    let d = to_light.length();
    let l = if d > 0.0 { to_light / d } else { n };
    let emit = panel_normal.map_or(1.0, |pn| pn.dot(-l).max(0.0));
    let ndotl = n.dot(l);
    if ndotl <= 0.0 || emit <= 0.0 {
        return [0.0, 0.0];
    }
    let w = emit * attenuation(k, d);
    let s = if m.ks == DVec3::ZERO {
        0.0
    } else {
        specular_term(n, l, v, ndotl, m)
    };
    [w * ndotl, w * s]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{expand_lights, SpecularModel};
    use crate::shading::lighting::light_contribution;

    fn material(ks: f64) -> SurfaceMaterial {
        SurfaceMaterial {
            ka: DVec3::ZERO,
            kd: DVec3::new(0.8, 0.5, 0.2),
            ks: DVec3::splat(ks),
            shininess: 8.0,
            specular: SpecularModel::Phong,
            constant: false,
        }
    }

    fn rect(att: [f64; 3], samples: u32) -> Light {
        Light::Rect {
            center: [0.3, 2.0, -0.2],
            edge_u: [1.5, 0.0, 0.0],
            edge_v: [0.0, 0.2, 1.0],
            intensity: [3.0, 3.0, 3.0],
            attenuation: att,
            samples,
            shadows: false,
        }
    }

    fn sampled(light: &Light, p: DVec3, n: DVec3, v: DVec3, m: &SurfaceMaterial) -> DVec3 {
        expand_lights(std::slice::from_ref(light), DVec3::ZERO)
            .iter()
            .map(|s| light_contribution(p, n, v, s, m))
            .sum()
    }

    #[test]
    fn the_spec_quadrature_converges_to_the_exact_and_adaptive_values() {
        // A tilted receiver whose horizon cuts the panel, so clipping matters.
        let p = DVec3::new(0.0, 0.0, 0.0);
        let n = DVec3::new(0.6, 0.8, 0.0);
        let v = DVec3::new(-0.3, 0.5, 0.8).normalize();
        for (att, ks) in [
            ([0.0, 0.0, 1.0], 0.0),
            ([0.0, 0.0, 1.0], 0.6),
            ([1.0, 0.3, 0.1], 0.6),
        ] {
            let m = material(ks);
            let exact = Distributed::new(&rect(att, 1), DVec3::ZERO)
                .unwrap()
                .contribution(p, n, v, &m);
            // The midpoint rule's error falls as 1/samples; 512² samples is within ~1e-5.
            let fine = sampled(&rect(att, 512 * 512), p, n, v, &m);
            assert!(
                (exact - fine).abs().max_element() < 2e-5,
                "att {att:?} ks {ks}: {exact} vs {fine}"
            );
        }
    }

    #[test]
    fn tube_converges_to_the_sampled_sum() {
        let tube = Light::Tube {
            from: [-1.0, 2.0, 0.5],
            to: [1.5, 1.0, -0.5],
            intensity: [2.0; 3],
            attenuation: [0.5, 0.0, 0.5],
            samples: 1,
            shadows: false,
        };
        let m = material(0.5);
        let (p, n, v) = (DVec3::ZERO, DVec3::Y, DVec3::new(0.2, 0.6, 0.7).normalize());
        let exact = Distributed::new(&tube, DVec3::ZERO)
            .unwrap()
            .contribution(p, n, v, &m);
        let fine = sampled(
            &Light::Tube {
                from: [-1.0, 2.0, 0.5],
                to: [1.5, 1.0, -0.5],
                intensity: [2.0; 3],
                attenuation: [0.5, 0.0, 0.5],
                samples: 65536,
                shadows: false,
            },
            p,
            n,
            v,
            &m,
        );
        assert!(
            (exact - fine).abs().max_element() < 1e-7,
            "{exact} vs {fine}"
        );
    }

    #[test]
    fn dark_side_of_the_panel_gives_nothing() {
        let l = Distributed::new(&rect([0.0, 0.0, 1.0], 1), DVec3::ZERO).unwrap();
        // The panel faces +y-ish (u x v = (1.5,0,0) x (0,.2,1) = (0,-1.5,.3)): it faces down;
        // a point above it is on the dark side.
        let above = DVec3::new(0.3, 5.0, -0.2);
        assert_eq!(
            l.contribution(above, -DVec3::Y, DVec3::Y, &material(0.5)),
            DVec3::ZERO
        );
    }
}
