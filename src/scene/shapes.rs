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
//!
//! Each has texture coordinates too (`(u, v)`, `v` up as in OBJ), per corner, so that a seam
//! splits the coordinates and never the positions (docs/textures.md draws them):
//! - `sphere`: `u = phi / 2 pi`, the longitude about +y from +z towards +x, and `v = 1 -
//!   theta / pi`, 1 at the north pole (+y); a pole's corner in segment `j` takes the
//!   segment's middle, `u = (j + 1/2) / s`.
//! - `torus`: `u` the major angle over 2 pi (about +y from +z towards +x), `v` the tube's
//!   angle over 2 pi from the outer equator upwards.
//! - `plane`: `u = (x + 1) / 2`, `v = (1 - z) / 2`: turned to face +z (`rotate_degrees = [90,
//!   0, 0]`), the image is upright.
//! - `cube`: each face the whole unit square, `u` along its first edge and `v` along its
//!   second, upright and unmirrored seen from outside.

use super::mesh::Mesh;
use glam::{DVec2, DVec3};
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

fn push_poly(m: &mut Mesh, corners: &[[u32; 2]], uvs: &[u32]) {
    m.corners.extend_from_slice(corners);
    m.corner_uvs.extend_from_slice(uvs);
    m.arities.push(corners.len() as u32);
}

/// A `(columns + 1) x (rows + 1)` grid of texture coordinates, `u = j / columns` and `v =
/// v_of(i)`, pushed onto `m` from index `first`; its index of `(i, j)`.
fn uv_grid(
    m: &mut Mesh,
    columns: u32,
    rows: std::ops::RangeInclusive<u32>,
    v_of: impl Fn(u32) -> f64,
) -> impl Fn(u32, u32) -> u32 {
    let first = m.uvs.len() as u32;
    let start = *rows.start();
    for i in rows {
        for j in 0..=columns {
            m.uvs
                .push(DVec2::new(f64::from(j) / f64::from(columns), v_of(i)));
        }
    }
    move |i, j| first + (i - start) * (columns + 1) + j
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
    // The poles' coordinates, one per segment, then the rings' grid (seam column doubled).
    let north = m.uvs.len() as u32;
    for pole_v in [1.0, 0.0] {
        for j in 0..s {
            m.uvs
                .push(DVec2::new((f64::from(j) + 0.5) / f64::from(s), pole_v));
        }
    }
    let south_uv = north + s;
    // s >= 3, so rings >= 2 and every polygon touches at most one pole.
    let uv = uv_grid(&mut m, s, 1..=rings - 1, |i| {
        1.0 - f64::from(i) / f64::from(rings)
    });
    for i in 0..rings {
        for j in 0..s {
            let (a, b, cc, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
            if i == 0 {
                push_poly(
                    &mut m,
                    &[c(a), c(b), c(cc)],
                    &[north + j, uv(1, j), uv(1, j + 1)],
                );
            } else if i + 1 == rings {
                push_poly(
                    &mut m,
                    &[c(a), c(b), c(d)],
                    &[uv(i, j), south_uv + j, uv(i, j + 1)],
                );
            } else {
                push_poly(
                    &mut m,
                    &[c(a), c(b), c(cc), c(d)],
                    &[uv(i, j), uv(i + 1, j), uv(i + 1, j + 1), uv(i, j + 1)],
                );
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
    // Columns along the major angle (u), rows around the tube (v): uv(j, i).
    let uv = uv_grid(&mut m, s, 0..=tube, |j| f64::from(j) / f64::from(tube));
    for i in 0..s {
        for j in 0..tube {
            let q = [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)].map(|v| [v, v]);
            let t = [uv(j, i), uv(j, i + 1), uv(j + 1, i + 1), uv(j + 1, i)];
            push_poly(&mut m, &q, &t);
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
    // One coordinate per position: u = (x + 1) / 2, v = (1 - z) / 2.
    m.uvs = m
        .positions
        .iter()
        .map(|p| DVec2::new((p.x + 1.0) / 2.0, (1.0 - p.z) / 2.0))
        .collect();
    for i in 0..s {
        for j in 0..s {
            let q = [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)];
            push_poly(&mut m, &q.map(|v| [v, 0]), &q);
        }
    }
    m
}

/// (normal, a, b) of each cube face, with a x b = normal, so (a, then b) winds
/// counter-clockwise; a face's texture coordinates run along a (u) and b (v).
const FACES: [([i64; 3], [i64; 3], [i64; 3]); 6] = [
    ([1, 0, 0], [0, 1, 0], [0, 0, 1]),
    ([-1, 0, 0], [0, 0, 1], [0, 1, 0]),
    ([0, 1, 0], [0, 0, 1], [1, 0, 0]),
    ([0, -1, 0], [1, 0, 0], [0, 0, 1]),
    ([0, 0, 1], [1, 0, 0], [0, 1, 0]),
    ([0, 0, -1], [0, 1, 0], [1, 0, 0]),
];

/// The edges `(a, b)` of the cube face whose normal is `sign` along `axis`: its texture
/// coordinates are `((q.a + 1) / 2, (q.b + 1) / 2)` at a point `q` on it.
pub fn cube_face_axes(axis: usize, sign: f64) -> (DVec3, DVec3) {
    let v = |e: [i64; 3]| DVec3::new(e[0] as f64, e[1] as f64, e[2] as f64);
    FACES
        .iter()
        .find(|(n, _, _)| n[axis] as f64 == sign)
        .map(|&(_, a, b)| (v(a), v(b)))
        .expect("invariant: every axis and sign is a face")
}

fn cube(s: u32) -> Mesh {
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
        // Each face's own grid: u along a, v along b (a x b = n, so unmirrored outside).
        let uv = uv_grid(&mut m, s, 0..=s, |i| f64::from(i) / f64::from(s));
        for (k, q) in quads.into_iter().enumerate() {
            let (i, j) = ((k as u32) / s, (k as u32) % s);
            // uv(row, column): the row is v (along b, index j), the column u (along a, i).
            let t = [uv(j, i), uv(j, i + 1), uv(j + 1, i + 1), uv(j + 1, i)];
            push_poly(&mut m, &q.map(|v| [v, f as u32]), &t);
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

    /// Each corner's `(position, uv)`, polygon by polygon.
    fn corners_with_uvs(m: &Mesh) -> Vec<Vec<(DVec3, DVec2)>> {
        assert_eq!(m.corner_uvs.len(), m.corners.len());
        let mut at = 0;
        m.arities
            .iter()
            .map(|&n| {
                let range = at..at + n as usize;
                at += n as usize;
                range
                    .map(|k| {
                        (
                            m.positions[m.corners[k][0] as usize],
                            m.uvs[m.corner_uvs[k] as usize],
                        )
                    })
                    .collect()
            })
            .collect()
    }

    /// Twice the signed area of a polygon in texture space.
    fn uv_area(p: &[(DVec3, DVec2)]) -> f64 {
        (0..p.len())
            .map(|i| {
                let (a, b) = (p[i].1, p[(i + 1) % p.len()].1);
                a.perp_dot(b)
            })
            .sum()
    }

    #[test]
    fn texture_coordinates_follow_the_documented_maps_unmirrored_and_without_jumps() {
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        for s in [3, 8, 9] {
            let sphere = sphere(s);
            for poly in corners_with_uvs(&sphere) {
                assert!(uv_area(&poly) > 0.0, "sphere({s}): {poly:?}");
                let us: Vec<f64> = poly.iter().map(|c| c.1.x).collect();
                let span = us.iter().cloned().fold(f64::MIN, f64::max)
                    - us.iter().cloned().fold(f64::MAX, f64::min);
                assert!(span <= 1.0 / f64::from(s) + 1e-12, "sphere({s}): {poly:?}");
                for (p, uv) in poly {
                    assert!(
                        close(uv.y, 1.0 - p.y.clamp(-1.0, 1.0).acos() / PI),
                        "{p:?} {uv:?}"
                    );
                    if p.x.hypot(p.z) > 1e-9 {
                        let phi = p.x.atan2(p.z).rem_euclid(TAU) / TAU;
                        let u = uv.x.rem_euclid(1.0);
                        assert!(
                            close(u, phi) || close(u + 1.0, phi) || close(u, phi + 1.0),
                            "{p:?} {uv:?}"
                        );
                    }
                }
            }
            for poly in corners_with_uvs(&torus(s)) {
                assert!(uv_area(&poly) > 0.0, "torus({s})");
                for (p, uv) in poly {
                    let major = (p.x.atan2(p.z).rem_euclid(TAU) / TAU).rem_euclid(1.0);
                    let centre = DVec3::new(p.x, 0.0, p.z).normalize() * TORUS_MAJOR;
                    let d = p - centre;
                    let tube = d.y.atan2(d.dot(centre.normalize())).rem_euclid(TAU) / TAU;
                    let near =
                        |a: f64, b: f64| close(a.rem_euclid(1.0), b) || close(a, 1.0) && b < 1e-12;
                    assert!(near(uv.x, major) && near(uv.y, tube), "{p:?} {uv:?}");
                }
            }
            for poly in corners_with_uvs(&plane(s)) {
                assert!(uv_area(&poly) > 0.0);
                for (p, uv) in poly {
                    assert_eq!(uv, DVec2::new((p.x + 1.0) / 2.0, (1.0 - p.z) / 2.0));
                }
            }
            let cube = cube(s);
            let faces = corners_with_uvs(&cube);
            for (k, poly) in faces.iter().enumerate() {
                assert!(uv_area(poly) > 0.0, "cube({s}) polygon {k}");
                // The face's uv is an affine function of the position's two in-face axes.
                let face = &faces[k - k % (s * s) as usize..][..(s * s) as usize];
                let (lo, hi) = face
                    .iter()
                    .flatten()
                    .fold((DVec2::MAX, DVec2::MIN), |(l, h), c| {
                        (l.min(c.1), h.max(c.1))
                    });
                assert_eq!(
                    (lo, hi),
                    (DVec2::ZERO, DVec2::ONE),
                    "cube({s}) face {}",
                    k / (s * s) as usize
                );
            }
        }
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
