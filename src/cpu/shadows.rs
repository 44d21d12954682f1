//! Shadows in the f64 reference, by one of two methods:
//!
//! - **exact** (what `--backend cpu` renders): [`crate::shading::visibility`], each shadow
//!   ray cast against the triangles the GPU draws for the shadow-casting objects,
//!   camera-relative, through one [`Bvh`] built per render;
//! - **the GPU's maps**: [`MapMirror`], the same views, bias and filter as the GPU in f64,
//!   which tells a bug in the GPU's shadows from the method's own error (the difference
//!   between this and exact). Each sample's visibility is then an interval (where the
//!   GPU's rounding may tip a comparison either way), and a render takes its low end, its
//!   middle or its high end ([`Pick`]): the low and high renders bound the GPU's image.

#![forbid(unsafe_code)]

use crate::scene::MAX_SHADOWED_LIGHTS;
use crate::shading::bvh::Bvh;
use crate::shading::shadow_maps::{Bounds, MapMirror};
use crate::shading::shadow_views;
use crate::shading::visibility::{light_fractions, sample_visibility};
use crate::shading::Prepared;
use glam::DVec3;

/// Which end of the GPU's possible visibility a render by its maps takes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pick {
    /// The least the GPU can find: a lower bound of its image.
    Low,
    /// The middle of the interval.
    Middle,
    /// The most: an upper bound.
    High,
}

/// How a render with shadows decides what reaches a point.
pub(crate) enum Shadowing {
    Exact(Bvh),
    Maps(MapMirror, Pick),
}

impl Shadowing {
    /// Exact visibility against the casters of `p`, or `None` where no light has shadows
    /// (nothing is cast, and every image is what it was before shadows existed).
    pub fn exact(p: &Prepared) -> Option<Shadowing> {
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
        Some(Shadowing::Exact(Bvh::new(triangles)))
    }

    /// The f64 mirror of the GPU's maps for the frame of `p`, read at `pick`, or `None`
    /// where no light has shadows.
    pub fn maps(p: &Prepared, pick: Pick) -> Option<Shadowing> {
        if !p.lights.iter().any(|l| l.shadow.is_some()) {
            return None;
        }
        Some(Shadowing::Maps(
            MapMirror::new(p, &shadow_views::plan(p)),
            pick,
        ))
    }

    /// Per light sample of `p`, the interval of how much of it reaches camera-relative
    /// `at` (geometric normal `g`), on an object that `receives` shadows or not.
    fn bounds(&self, p: &Prepared, at: DVec3, g: DVec3, receives: bool) -> Vec<Bounds> {
        match self {
            Shadowing::Exact(casters) => sample_visibility(casters, at, &p.lights, receives)
                .into_iter()
                .map(|v| Bounds { lo: v, hi: v })
                .collect(),
            Shadowing::Maps(mirror, _) => p
                .lights
                .iter()
                .enumerate()
                .map(|(i, s)| {
                    if receives && s.shadow.is_some() {
                        mirror.visibility(i, s, at, g)
                    } else {
                        Bounds { lo: 1.0, hi: 1.0 }
                    }
                })
                .collect(),
        }
    }

    /// Per light sample, how much of it reaches `at`: what the shading scales its term by.
    pub fn samples(&self, p: &Prepared, at: DVec3, g: DVec3, receives: bool) -> Vec<f64> {
        let pick = match self {
            Shadowing::Maps(_, pick) => *pick,
            Shadowing::Exact(_) => Pick::Middle,
        };
        self.bounds(p, at, g, receives)
            .iter()
            .map(|b| match pick {
                Pick::Low => b.lo,
                Pick::Middle => b.mid(),
                Pick::High => b.hi,
            })
            .collect()
    }

    /// Per shadow slot, the fraction of its light's samples that reach `at`.
    pub fn fractions(
        &self,
        p: &Prepared,
        at: DVec3,
        g: DVec3,
        receives: bool,
    ) -> [f64; MAX_SHADOWED_LIGHTS] {
        light_fractions(&p.lights, &self.samples(p, at, g, receives))
    }
}
