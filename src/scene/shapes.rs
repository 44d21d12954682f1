//! The built-in shapes, tessellated with `s = subdivisions`, with their exact normals.
//!
//! Every shape is welded (one position per point of the surface, seams and poles included) so
//! the seed's normal averaging sees the polygons that really share a vertex, and every polygon
//! winds counter-clockwise seen from outside.
//!
//! - `sphere`: radius 1; `s` segments around the y axis and `ceil(s/2)` rings from pole to
//!   pole; triangles at the poles, planar quads elsewhere.
//! - `torus`: major radius 1, minor radius 0.25 around the y axis; `s` segments around the
//!   major circle and `ceil(s/2)` around the tube; planar quads.
//! - `plane`: y = 0, x and z in [-1, 1], facing +y; an `s x s` grid of quads.
//! - `cube`: half-extent 1; each face an `s x s` grid of quads; face normals as the exact
//!   normals (edges and corners shared between faces for the averaging rule).

use super::mesh::Mesh;
use glam::DVec3;
use std::collections::HashMap;
use std::f64::consts::{PI, TAU};

/// The torus's major radius.
pub const TORUS_MAJOR: f64 = 1.0;
/// The torus's minor (tube) radius.
pub const TORUS_MINOR: f64 = 0.25;

/// The built-in shape of that name, or `None` for a file path.
pub fn builtin(name: &str, s: u32) -> Option<Mesh> {
    match name {
        "sphere" => Some(sphere(s)),
        "torus" => Some(torus(s)),
        "plane" => Some(plane(s)),
        "cube" => Some(cube(s)),
        _ => None,
    }
}

/// The names of the built-in shapes.
pub const NAMES: [&str; 4] = ["sphere", "plane", "cube", "torus"];

fn push_poly(m: &mut Mesh, corners: &[[u32; 2]]) {
    m.corners.extend_from_slice(corners);
    m.arities.push(corners.len() as u32);
}

fn sphere(s: u32) -> Mesh {
    let rings = s.div_ceil(2);
    let mut m = Mesh::default();
    let point = |theta: f64, phi: f64| {
        DVec3::new(
            theta.sin() * phi.sin(),
            theta.cos(),
            theta.sin() * phi.cos(),
        )
    };
    m.positions.push(DVec3::Y);
    for i in 1..rings {
        let theta = PI * f64::from(i) / f64::from(rings);
        for j in 0..s {
            m.positions
                .push(point(theta, TAU * f64::from(j) / f64::from(s)));
        }
    }
    m.positions.push(-DVec3::Y);
    m.normals = m.positions.clone();
    let south = (m.positions.len() - 1) as u32;
    let at = |i: u32, j: u32| -> u32 {
        if i == 0 {
            0
        } else if i == rings {
            south
        } else {
            1 + (i - 1) * s + j % s
        }
    };
    let c = |v: u32| [v, v];
    for i in 0..rings {
        for j in 0..s {
            let (a, b, cc, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
            if i == 0 {
                push_poly(&mut m, &[c(a), c(b), c(cc)]);
            } else if i + 1 == rings {
                push_poly(&mut m, &[c(a), c(b), c(d)]);
            } else {
                push_poly(&mut m, &[c(a), c(b), c(cc), c(d)]);
            }
        }
    }
    m
}

fn torus(s: u32) -> Mesh {
    let tube = s.div_ceil(2);
    let mut m = Mesh::default();
    for i in 0..s {
        let u = TAU * f64::from(i) / f64::from(s);
        for j in 0..tube {
            let v = TAU * f64::from(j) / f64::from(tube);
            let n = DVec3::new(v.cos() * u.sin(), v.sin(), v.cos() * u.cos());
            let centre = DVec3::new(u.sin(), 0.0, u.cos()) * TORUS_MAJOR;
            m.positions.push(centre + n * TORUS_MINOR);
            m.normals.push(n);
        }
    }
    let at = |i: u32, j: u32| (i % s) * tube + j % tube;
    for i in 0..s {
        for j in 0..tube {
            let q = [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)].map(|v| [v, v]);
            push_poly(&mut m, &q);
        }
    }
    m
}

fn plane(s: u32) -> Mesh {
    let mut m = Mesh {
        normals: vec![DVec3::Y],
        ..Mesh::default()
    };
    let coord = |k: u32| -1.0 + 2.0 * f64::from(k) / f64::from(s);
    // First index along z, second along x: z x x = +y, so this order winds counter-clockwise.
    for i in 0..=s {
        for j in 0..=s {
            m.positions.push(DVec3::new(coord(j), 0.0, coord(i)));
        }
    }
    let at = |i: u32, j: u32| i * (s + 1) + j;
    for i in 0..s {
        for j in 0..s {
            let q = [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)].map(|v| [v, 0]);
            push_poly(&mut m, &q);
        }
    }
    m
}

fn cube(s: u32) -> Mesh {
    // (normal, a, b) with a x b = normal, so (a, then b) winds counter-clockwise.
    const FACES: [([i64; 3], [i64; 3], [i64; 3]); 6] = [
        ([1, 0, 0], [0, 1, 0], [0, 0, 1]),
        ([-1, 0, 0], [0, 0, 1], [0, 1, 0]),
        ([0, 1, 0], [0, 0, 1], [1, 0, 0]),
        ([0, -1, 0], [1, 0, 0], [0, 0, 1]),
        ([0, 0, 1], [1, 0, 0], [0, 1, 0]),
        ([0, 0, -1], [0, 1, 0], [1, 0, 0]),
    ];
    let mut m = Mesh::default();
    let si = i64::from(s);
    // Doubled lattice coordinates in 0 ..= 2s keep shared edges exactly shared.
    let mut index: HashMap<[i64; 3], u32> = HashMap::new();
    for (f, (n, a, b)) in FACES.iter().enumerate() {
        m.normals
            .push(DVec3::new(n[0] as f64, n[1] as f64, n[2] as f64));
        let mut vertex = |i: i64, j: i64| -> u32 {
            let d: [i64; 3] =
                std::array::from_fn(|k| si + si * n[k] + (2 * i - si) * a[k] + (2 * j - si) * b[k]);
            *index.entry(d).or_insert_with(|| {
                m.positions.push(DVec3::new(
                    (d[0] - si) as f64 / si as f64,
                    (d[1] - si) as f64 / si as f64,
                    (d[2] - si) as f64 / si as f64,
                ));
                (m.positions.len() - 1) as u32
            })
        };
        let mut quads = Vec::new();
        for i in 0..si {
            for j in 0..si {
                quads.push([
                    vertex(i, j),
                    vertex(i + 1, j),
                    vertex(i + 1, j + 1),
                    vertex(i, j + 1),
                ]);
            }
        }
        for q in quads {
            push_poly(&mut m, &q.map(|v| [v, f as u32]));
        }
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::NormalSource;

    fn outward(m: &Mesh, centre_of: impl Fn(DVec3) -> DVec3) {
        let r = m.resolve(NormalSource::Source);
        for p in &r.polygons {
            let c = r.centroid(p);
            let out = c - centre_of(c);
            assert!(p.normal.dot(out) > 0.0, "polygon at {c:?} winds inwards");
        }
    }

    #[test]
    fn shapes_wind_counter_clockwise_from_outside() {
        outward(&sphere(8), |_| DVec3::ZERO);
        outward(&sphere(7), |_| DVec3::ZERO);
        outward(&cube(3), |_| DVec3::ZERO);
        outward(&plane(4), |p| p - DVec3::Y);
        outward(&torus(12), |p| {
            DVec3::new(p.x, 0.0, p.z).normalize() * TORUS_MAJOR
        });
    }

    #[test]
    fn documented_counts() {
        let s = sphere(32);
        assert_eq!(s.polygon_count(), 32 * 16);
        assert_eq!(s.positions.len(), 2 + 32 * 15);
        assert_eq!(torus(32).polygon_count(), 32 * 16);
        assert_eq!(plane(5).polygon_count(), 25);
        let c = cube(4);
        assert_eq!(c.polygon_count(), 6 * 16);
        // Welded: (s+1)^3 - (s-1)^3 points on the surface of the lattice cube.
        assert_eq!(c.positions.len(), 5 * 5 * 5 - 3 * 3 * 3);
        assert_eq!(sphere(7).polygon_count(), 7 * 4);
    }

    #[test]
    fn exact_normals_are_unit_and_radial() {
        let s = sphere(9);
        for (p, n) in s.positions.iter().zip(&s.normals) {
            assert!((p.length() - 1.0).abs() < 1e-15 && (*p - *n).length() == 0.0);
        }
        let t = torus(10);
        for (p, n) in t.positions.iter().zip(&t.normals) {
            let ring = DVec3::new(p.x, 0.0, p.z).normalize();
            assert!(((*p - ring) - *n * TORUS_MINOR).length() < 1e-15);
        }
    }
}
