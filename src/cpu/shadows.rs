//! Shadows in the f64 reference: exact visibility ([`crate::shading::visibility`]), each
//! shadow ray cast against the triangles the GPU draws for the shadow-casting objects,
//! camera-relative, through one [`Bvh`] built per render.

#![forbid(unsafe_code)]

use crate::scene::MAX_SHADOWED_LIGHTS;
use crate::shading::bvh::Bvh;
use crate::shading::visibility::{light_fractions, sample_visibility};
use crate::shading::Prepared;
use glam::DVec3;

/// What a render with shadows casts its rays against.
pub(crate) struct Shadowing {
    casters: Bvh,
}

impl Shadowing {
    /// The casters of `p`, or `None` where no light has shadows (nothing is cast, and
    /// every image is what it was before shadows existed).
    pub fn new(p: &Prepared) -> Option<Shadowing> {
        if !p.lights.iter().any(|l| l.shadow.is_some()) {
            return None;
        }
        let triangles =
            p.objects
                .iter()
                .filter(|o| o.cast_shadows)
                .flat_map(|o| {
                    o.mesh.triangles.iter().map(move |t| {
                        t.map(|i| o.model.transform_point3(o.mesh.positions[i as usize]))
                    })
                })
                .collect();
        Some(Shadowing {
            casters: Bvh::new(triangles),
        })
    }

    /// Per light sample of `p`, whether it reaches camera-relative `at` (1 or 0), on an
    /// object that `receives` shadows or not.
    pub fn samples(&self, p: &Prepared, at: DVec3, receives: bool) -> Vec<f64> {
        sample_visibility(&self.casters, at, &p.lights, receives)
    }

    /// Per shadow slot, the fraction of its light's samples that reach `at`.
    pub fn fractions(&self, p: &Prepared, at: DVec3, receives: bool) -> [f64; MAX_SHADOWED_LIGHTS] {
        light_fractions(&p.lights, &self.samples(p, at, receives))
    }
}
