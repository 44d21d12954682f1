//! Exact ray intersection with the built-in shapes, in object space.
//!
//! A ray is `o + t d` with `t` in a window `[t0, t1]` (the near and far planes), and `d` need
//! not be unit length: the same `t` then means the same point in every space an affine map
//! takes the ray to, so hits on different objects compare by `t` alone. Every function returns
//! the smallest `t` in the window and the exact outward unit normal there, never flipped:
//! surfaces are lit on the side their normal faces, as the rasterizer does.

use glam::DVec3;

/// The torus's major radius (scene format, section 1).
pub const TORUS_MAJOR: f64 = 1.0;
/// The torus's minor (tube) radius.
pub const TORUS_MINOR: f64 = 0.25;

/// The built-in shapes, as the analytic backend sees them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shape {
    /// Radius 1 about the origin.
    Sphere,
    /// y = 0, x and z in [-1, 1], facing +y.
    Plane,
    /// Half-extent 1.
    Cube,
    /// Major radius 1, minor 0.25, around the y axis.
    Torus,
}

impl Shape {
    /// The shape of that scene name, `None` for a file path.
    pub fn from_name(name: &str) -> Option<Shape> {
        match name {
            "sphere" => Some(Shape::Sphere),
            "plane" => Some(Shape::Plane),
            "cube" => Some(Shape::Cube),
            "torus" => Some(Shape::Torus),
            _ => None,
        }
    }

    /// The nearest hit of `o + t d` with `t` in `[t0, t1]`: `(t, object-space unit normal)`.
    pub fn intersect(self, o: DVec3, d: DVec3, t0: f64, t1: f64) -> Option<(f64, DVec3)> {
        match self {
            Shape::Sphere => sphere(o, d, t0, t1),
            Shape::Plane => square(o, d, t0, t1, 1, 1.0),
            Shape::Cube => cube(o, d, t0, t1),
            Shape::Torus => super::torus::intersect(o, d, t0, t1, TORUS_MAJOR, TORUS_MINOR),
        }
    }
}

/// The roots of `a t² + 2 b t + c`, smaller first, without cancellation.
pub fn quadratic_half_b(a: f64, b: f64, c: f64) -> Option<(f64, f64)> {
    let disc = b * b - a * c;
    if disc < 0.0 || a == 0.0 {
        return None;
    }
    let q = -(b + b.signum() * disc.sqrt());
    if q == 0.0 {
        return Some((0.0, 0.0));
    }
    let (r1, r2) = (q / a, c / q);
    Some((r1.min(r2), r1.max(r2)))
}

fn sphere(o: DVec3, d: DVec3, t0: f64, t1: f64) -> Option<(f64, DVec3)> {
    let (near, far) = quadratic_half_b(d.dot(d), o.dot(d), o.dot(o) - 1.0)?;
    let t = [near, far].into_iter().find(|t| (t0..=t1).contains(t))?;
    Some((t, (o + t * d).normalize()))
}

/// The face `axis = side` of the cube (or the plane, `axis` = 1, `side` = 1 shifted to 0
/// by [`square`]'s caller): `|other coordinates| <= 1`.
fn face(o: DVec3, d: DVec3, t0: f64, t1: f64, axis: usize, level: f64) -> Option<f64> {
    if d[axis] == 0.0 {
        return None;
    }
    let t = (level - o[axis]) / d[axis];
    if !(t0..=t1).contains(&t) {
        return None;
    }
    let p = o + t * d;
    (0..3)
        .filter(|&k| k != axis)
        .all(|k| p[k].abs() <= 1.0)
        .then_some(t)
}

/// The plane: the square `y = 0` facing +y (`axis` 1, normal sign 1).
fn square(o: DVec3, d: DVec3, t0: f64, t1: f64, axis: usize, sign: f64) -> Option<(f64, DVec3)> {
    let t = face(o, d, t0, t1, axis, 0.0)?;
    let mut n = DVec3::ZERO;
    n[axis] = sign;
    Some((t, n))
}

/// The six faces; the nearest in the window wins (so a camera inside sees the far faces).
fn cube(o: DVec3, d: DVec3, t0: f64, t1: f64) -> Option<(f64, DVec3)> {
    let mut best: Option<(f64, DVec3)> = None;
    for axis in 0..3 {
        for sign in [-1.0, 1.0] {
            if let Some(t) = face(o, d, t0, t1, axis, sign) {
                if best.is_none_or(|(bt, _)| t < bt) {
                    let mut n = DVec3::ZERO;
                    n[axis] = sign;
                    best = Some((t, n));
                }
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sphere_hit_from_outside_and_inside() {
        let (t, n) = Shape::Sphere
            .intersect(
                DVec3::new(0.0, 0.0, 5.0),
                DVec3::new(0.0, 0.0, -2.0),
                0.0,
                10.0,
            )
            .unwrap();
        assert!((t - 2.0).abs() < 1e-15 && n == DVec3::Z);
        let (t, n) = Shape::Sphere
            .intersect(DVec3::ZERO, DVec3::X, 0.0, 10.0)
            .unwrap();
        assert!((t - 1.0).abs() < 1e-15 && n == DVec3::X);
        assert!(Shape::Sphere
            .intersect(DVec3::new(0.0, 1.01, 5.0), -DVec3::Z, 0.0, 10.0)
            .is_none());
    }

    #[test]
    fn plane_is_bounded_and_faces_up_from_both_sides() {
        let down = DVec3::new(0.0, -1.0, 0.0);
        let (t, n) = Shape::Plane
            .intersect(DVec3::new(0.5, 2.0, -0.9), down, 0.0, 10.0)
            .unwrap();
        assert!((t - 2.0).abs() < 1e-15 && n == DVec3::Y);
        assert!(Shape::Plane
            .intersect(DVec3::new(1.1, 2.0, 0.0), down, 0.0, 10.0)
            .is_none());
        let (_, n) = Shape::Plane
            .intersect(DVec3::new(0.0, -2.0, 0.0), DVec3::Y, 0.0, 10.0)
            .unwrap();
        assert_eq!(n, DVec3::Y);
    }

    #[test]
    fn cube_faces_and_window() {
        let (t, n) = Shape::Cube
            .intersect(DVec3::new(0.3, 0.2, 4.0), -DVec3::Z, 0.0, 10.0)
            .unwrap();
        assert!((t - 3.0).abs() < 1e-15 && n == DVec3::Z);
        // Near plane beyond the front face: the back face (normal -z) is seen.
        let (t, n) = Shape::Cube
            .intersect(DVec3::new(0.3, 0.2, 4.0), -DVec3::Z, 3.5, 10.0)
            .unwrap();
        assert!((t - 5.0).abs() < 1e-15 && n == -DVec3::Z);
    }
}
