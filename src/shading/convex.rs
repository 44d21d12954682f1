//! Convex polytopes clipped by planes: what a shadow map is fitted to (the part of each
//! receiver the camera can see, the part of each caster a map's frustum holds).
//!
//! A polytope is kept as its faces, each a convex polygon; clipping by a plane clips every
//! face and closes the cut with a cap, the polygon of the new points ordered about their
//! centroid. Every coordinate is f64.

#![forbid(unsafe_code)]

use super::bvh::Aabb;
use glam::{DMat4, DVec3};

/// A plane `n . x + d >= 0` (the kept side).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    /// Normal, towards the kept side (any length).
    pub n: DVec3,
    /// Offset.
    pub d: f64,
}

impl Plane {
    /// The plane through `a` with normal `n` (towards the kept side).
    pub fn through(a: DVec3, n: DVec3) -> Plane {
        Plane { n, d: -n.dot(a) }
    }

    /// The signed distance of `x` times `|n|`.
    pub fn eval(&self, x: DVec3) -> f64 {
        self.n.dot(x) + self.d
    }
}

/// The six planes of the volume `view_proj` maps into Vulkan's clip volume
/// (`-w <= x, y <= w`, `0 <= z <= w`), kept side inside.
pub fn clip_planes(view_proj: &DMat4) -> [Plane; 6] {
    let m = view_proj.transpose();
    let (x, y, z, w) = (m.x_axis, m.y_axis, m.z_axis, m.w_axis);
    [w + x, w - x, w + y, w - y, z, w - z].map(|r| Plane {
        n: r.truncate(),
        d: r.w,
    })
}

/// A convex polytope as its faces.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Polytope {
    /// Convex polygons, each of at least three corners.
    pub faces: Vec<Vec<DVec3>>,
}

impl Polytope {
    /// The box `b` taken through `m` (an affine map): a parallelepiped.
    pub fn of_box(b: &Aabb, m: &DMat4) -> Polytope {
        let c = b.corners().map(|p| m.transform_point3(p));
        // Corner i has bit 0 for x, 1 for y, 2 for z.
        const FACES: [[usize; 4]; 6] = [
            [0, 2, 6, 4],
            [1, 5, 7, 3],
            [0, 4, 5, 1],
            [2, 3, 7, 6],
            [0, 1, 3, 2],
            [4, 6, 7, 5],
        ];
        Polytope {
            faces: FACES.iter().map(|f| f.map(|i| c[i]).to_vec()).collect(),
        }
    }

    /// Whether it has no face left.
    pub fn is_empty(&self) -> bool {
        self.faces.is_empty()
    }

    /// Every corner (shared corners repeated).
    pub fn vertices(&self) -> impl Iterator<Item = DVec3> + '_ {
        self.faces.iter().flatten().copied()
    }

    /// The part on the kept side of `plane`; empty where nothing is.
    pub fn clip(&self, plane: &Plane) -> Polytope {
        let mut faces = Vec::with_capacity(self.faces.len() + 1);
        let mut cut: Vec<DVec3> = Vec::new();
        for face in &self.faces {
            let mut out = Vec::with_capacity(face.len() + 2);
            for i in 0..face.len() {
                let (a, b) = (face[i], face[(i + 1) % face.len()]);
                let (da, db) = (plane.eval(a), plane.eval(b));
                if da >= 0.0 {
                    out.push(a);
                }
                if (da >= 0.0) != (db >= 0.0) {
                    let x = a + (b - a) * (da / (da - db));
                    out.push(x);
                    cut.push(x);
                }
            }
            if out.len() >= 3 {
                faces.push(out);
            }
        }
        if cut.len() >= 3 {
            let c = cut.iter().copied().sum::<DVec3>() / cut.len() as f64;
            let n = plane.n.normalize_or_zero();
            let u = (cut
                .iter()
                .find(|p| (**p - c).length() > 0.0)
                .copied()
                .unwrap_or(c)
                - c)
                .normalize_or_zero();
            let w = n.cross(u);
            cut.sort_by(|a, b| {
                let (pa, pb) = (*a - c, *b - c);
                pa.dot(w)
                    .atan2(pa.dot(u))
                    .total_cmp(&pb.dot(w).atan2(pb.dot(u)))
            });
            cut.dedup_by(|a, b| (*a - *b).length() <= 1e-12 * (1.0 + a.length()));
            if cut.len() >= 3 {
                faces.push(cut);
            }
        }
        Polytope { faces }
    }

    /// The part inside every plane of `planes`.
    pub fn clip_all(&self, planes: &[Plane]) -> Polytope {
        let mut p = self.clone();
        for plane in planes {
            if p.is_empty() {
                break;
            }
            p = p.clip(plane);
        }
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_cube() -> Polytope {
        let b = Aabb {
            min: DVec3::splat(-1.0),
            max: DVec3::ONE,
        };
        Polytope::of_box(&b, &DMat4::IDENTITY)
    }

    #[test]
    fn clipping_a_cube_by_a_plane_keeps_the_half_and_caps_it() {
        let half = unit_cube().clip(&Plane::through(DVec3::ZERO, DVec3::X));
        assert_eq!(half.faces.len(), 6);
        assert!(half.vertices().all(|v| v.x >= 0.0));
        let b = Aabb::of(half.vertices());
        assert_eq!(b.min, DVec3::new(0.0, -1.0, -1.0));
        assert_eq!(b.max, DVec3::ONE);
        // A corner cut off: a triangle cap, seven faces.
        let corner = unit_cube().clip(&Plane::through(DVec3::splat(0.5), -DVec3::ONE));
        assert_eq!(corner.faces.len(), 7);
        assert!(unit_cube()
            .clip(&Plane::through(DVec3::splat(2.0), DVec3::X))
            .is_empty());
    }

    #[test]
    fn clip_planes_keep_what_the_matrix_maps_inside() {
        let vp = DMat4::orthographic_rh(-2.0, 2.0, -1.0, 1.0, 1.0, 3.0);
        let planes = clip_planes(&vp);
        let big = Polytope::of_box(
            &Aabb {
                min: DVec3::splat(-10.0),
                max: DVec3::splat(10.0),
            },
            &DMat4::IDENTITY,
        );
        let b = Aabb::of(big.clip_all(&planes).vertices());
        assert!(
            (b.min - DVec3::new(-2.0, -1.0, -3.0)).length() < 1e-12,
            "{b:?}"
        );
        assert!(
            (b.max - DVec3::new(2.0, 1.0, -1.0)).length() < 1e-12,
            "{b:?}"
        );
    }
}
