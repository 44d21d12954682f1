//! sheen's built-in shapes (its `src/scene/shapes.rs`, described in the scene-format spec),
//! generated here again: the same positions, computed in f64 and rounded to f32, the same
//! exact normals, and the same triangles in the same order (each quad as the fan (a, b, c),
//! (a, c, d) from its first corner). Vertices are interleaved position and normal; where a
//! position has several normals (the cube's edges) it is one vertex per normal.

use glam::DVec3;
use std::f64::consts::{PI, TAU};

/// The shapes this comparator draws: all of sheen's built-in ones.
pub const SHAPES: [&str; 4] = ["sphere", "plane", "cube", "torus"];

/// The torus's tube radius (its major radius is 1).
const TORUS_MINOR: f64 = 0.25;

/// The mesh of a built-in shape with `s` subdivisions (a name of [`SHAPES`]).
pub fn mesh(name: &str, s: u32) -> (Vec<[f32; 6]>, Vec<u32>) {
    match name {
        "plane" => plane(s),
        "cube" => cube(s),
        "torus" => torus(s),
        _ => sphere(s),
    }
}

/// The corners of the box that holds the shape, in its own coordinates.
pub fn bounds(name: &str) -> [DVec3; 2] {
    match name {
        "plane" => [DVec3::new(-1.0, 0.0, -1.0), DVec3::new(1.0, 0.0, 1.0)],
        "torus" => {
            let r = 1.0 + TORUS_MINOR;
            [
                DVec3::new(-r, -TORUS_MINOR, -r),
                DVec3::new(r, TORUS_MINOR, r),
            ]
        }
        _ => [DVec3::splat(-1.0), DVec3::ONE],
    }
}

fn vertex(p: DVec3, n: DVec3) -> [f32; 6] {
    [
        p.x as f32, p.y as f32, p.z as f32, n.x as f32, n.y as f32, n.z as f32,
    ]
}

/// Pushes the quad (a, b, c, d) as its fan from a.
fn quad(indices: &mut Vec<u32>, [a, b, c, d]: [u32; 4]) {
    indices.extend_from_slice(&[a, b, c, a, c, d]);
}

/// y = 0, x and z in [-1, 1], facing +y: an `s x s` grid, rows along z, columns along x.
fn plane(s: u32) -> (Vec<[f32; 6]>, Vec<u32>) {
    let coord = |k: u32| -1.0 + 2.0 * f64::from(k) / f64::from(s);
    let mut vertices = Vec::with_capacity(((s + 1) * (s + 1)) as usize);
    for i in 0..=s {
        for j in 0..=s {
            vertices.push(vertex(DVec3::new(coord(j), 0.0, coord(i)), DVec3::Y));
        }
    }
    let at = |i: u32, j: u32| i * (s + 1) + j;
    let mut indices = Vec::with_capacity(6 * (s * s) as usize);
    for i in 0..s {
        for j in 0..s {
            quad(
                &mut indices,
                [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)],
            );
        }
    }
    (vertices, indices)
}

/// (normal, a, b) of each face in sheen's order, a x b = normal.
const FACES: [([i64; 3], [i64; 3], [i64; 3]); 6] = [
    ([1, 0, 0], [0, 1, 0], [0, 0, 1]),
    ([-1, 0, 0], [0, 0, 1], [0, 1, 0]),
    ([0, 1, 0], [0, 0, 1], [1, 0, 0]),
    ([0, -1, 0], [1, 0, 0], [0, 0, 1]),
    ([0, 0, 1], [1, 0, 0], [0, 1, 0]),
    ([0, 0, -1], [0, 1, 0], [1, 0, 0]),
];

/// Half-extent 1, each face an `s x s` grid of quads with the face's normal.
fn cube(s: u32) -> (Vec<[f32; 6]>, Vec<u32>) {
    let si = i64::from(s);
    let mut vertices = Vec::with_capacity(6 * ((s + 1) * (s + 1)) as usize);
    let mut indices = Vec::with_capacity(36 * (s * s) as usize);
    for (n, a, b) in FACES {
        let first = vertices.len() as u32;
        let normal = DVec3::new(n[0] as f64, n[1] as f64, n[2] as f64);
        // The doubled lattice coordinates of sheen's cube, so the positions are its own.
        for i in 0..=si {
            for j in 0..=si {
                let d: [i64; 3] = std::array::from_fn(|k| {
                    si + si * n[k] + (2 * i - si) * a[k] + (2 * j - si) * b[k]
                });
                let p = DVec3::new(
                    (d[0] - si) as f64 / si as f64,
                    (d[1] - si) as f64 / si as f64,
                    (d[2] - si) as f64 / si as f64,
                );
                vertices.push(vertex(p, normal));
            }
        }
        let at = |i: u32, j: u32| first + i * (s + 1) + j;
        for i in 0..s {
            for j in 0..s {
                quad(
                    &mut indices,
                    [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)],
                );
            }
        }
    }
    (vertices, indices)
}

/// Major radius 1 about y, tube radius 0.25: `s` segments around the major circle and
/// `ceil(s/2)` around the tube.
fn torus(s: u32) -> (Vec<[f32; 6]>, Vec<u32>) {
    let tube = s.div_ceil(2);
    let mut vertices = Vec::with_capacity((s * tube) as usize);
    for i in 0..s {
        let u = TAU * f64::from(i) / f64::from(s);
        for j in 0..tube {
            let v = TAU * f64::from(j) / f64::from(tube);
            let n = DVec3::new(v.cos() * u.sin(), v.sin(), v.cos() * u.cos());
            let centre = DVec3::new(u.sin(), 0.0, u.cos());
            vertices.push(vertex(centre + n * TORUS_MINOR, n));
        }
    }
    let at = |i: u32, j: u32| (i % s) * tube + j % tube;
    let mut indices = Vec::with_capacity(6 * (s * tube) as usize);
    for i in 0..s {
        for j in 0..tube {
            quad(
                &mut indices,
                [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)],
            );
        }
    }
    (vertices, indices)
}

/// [`sphere`] with sheen's texture coordinates (docs/textures.md): `u = phi / 2 pi`,
/// `v = 1 - theta / pi`, a pole's corner in segment j at `u = (j + 1/2) / s`. The seam and
/// poles split the vertices, so the vertex order differs from [`sphere`]'s; the triangles
/// are the same, in the same order. Vertices: position, normal, (u, v).
pub fn textured_sphere(s: u32) -> (Vec<[f32; 8]>, Vec<u32>) {
    let rings = s.div_ceil(2);
    let point = |i: u32, j: u32| {
        let (theta, phi) = (
            PI * f64::from(i) / f64::from(rings),
            TAU * f64::from(j % s) / f64::from(s),
        );
        if i == 0 {
            DVec3::Y
        } else if i == rings {
            -DVec3::Y
        } else {
            DVec3::new(
                theta.sin() * phi.sin(),
                theta.cos(),
                theta.sin() * phi.cos(),
            )
        }
    };
    let mut vertices: Vec<[f32; 8]> = Vec::new();
    let mut index: std::collections::HashMap<(u32, u32, bool), u32> = Default::default();
    let mut vertex = |i: u32, j: u32, pole: bool| -> u32 {
        *index.entry((i, j, pole)).or_insert_with(|| {
            let p = point(i, j);
            let u = if pole {
                (f64::from(j) + 0.5) / f64::from(s)
            } else {
                f64::from(j) / f64::from(s)
            };
            let v = 1.0 - f64::from(i) / f64::from(rings);
            let (x, y, z) = (p.x as f32, p.y as f32, p.z as f32);
            vertices.push([x, y, z, x, y, z, u as f32, v as f32]);
            (vertices.len() - 1) as u32
        })
    };
    let mut indices = Vec::with_capacity(6 * (s * rings) as usize);
    for i in 0..rings {
        for j in 0..s {
            if i == 0 {
                let t = [
                    vertex(0, j, true),
                    vertex(1, j, false),
                    vertex(1, j + 1, false),
                ];
                indices.extend_from_slice(&t);
            } else if i + 1 == rings {
                let t = [
                    vertex(i, j, false),
                    vertex(rings, j, true),
                    vertex(i, j + 1, false),
                ];
                indices.extend_from_slice(&t);
            } else {
                let (a, b, c, d) = (
                    vertex(i, j, false),
                    vertex(i + 1, j, false),
                    vertex(i + 1, j + 1, false),
                    vertex(i, j + 1, false),
                );
                indices.extend_from_slice(&[a, b, c, a, c, d]);
            }
        }
    }
    (vertices, indices)
}

/// sheen's UV sphere: `s` segments around y, `ceil(s/2)` rings from pole to pole, welded
/// (one vertex per pole), triangles at the poles and quads elsewhere, each quad drawn as the
/// fan (a, b, c), (a, c, d) from its first corner, counter-clockwise from outside. Vertices
/// are interleaved position and normal (the exact normal equals the position). That makes
/// 2 s (ceil(s/2) - 1) triangles.
pub fn sphere(s: u32) -> (Vec<[f32; 6]>, Vec<u32>) {
    let rings = s.div_ceil(2);
    let point = |theta: f64, phi: f64| {
        DVec3::new(
            theta.sin() * phi.sin(),
            theta.cos(),
            theta.sin() * phi.cos(),
        )
    };
    let mut positions = vec![DVec3::Y];
    for i in 1..rings {
        let theta = PI * f64::from(i) / f64::from(rings);
        for j in 0..s {
            positions.push(point(theta, TAU * f64::from(j) / f64::from(s)));
        }
    }
    positions.push(-DVec3::Y);
    let south = (positions.len() - 1) as u32;
    let at = |i: u32, j: u32| match i {
        0 => 0,
        i if i == rings => south,
        i => 1 + (i - 1) * s + j % s,
    };
    let mut indices = Vec::with_capacity(6 * (s * rings) as usize);
    for i in 0..rings {
        for j in 0..s {
            let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
            if i == 0 {
                indices.extend_from_slice(&[a, b, c]);
            } else if i + 1 == rings {
                indices.extend_from_slice(&[a, b, d]);
            } else {
                indices.extend_from_slice(&[a, b, c, a, c, d]);
            }
        }
    }
    let vertices = positions
        .iter()
        .map(|p| {
            let (x, y, z) = (p.x as f32, p.y as f32, p.z as f32);
            [x, y, z, x, y, z]
        })
        .collect();
    (vertices, indices)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(v: &[[f32; 6]], i: u32) -> (DVec3, DVec3) {
        let v = v[i as usize].map(f64::from);
        (DVec3::new(v[0], v[1], v[2]), DVec3::new(v[3], v[4], v[5]))
    }

    /// Every triangle winds counter-clockwise seen from outside: its geometric normal points
    /// the way its corners' normals do.
    fn winds_outwards(name: &str, s: u32) {
        let (v, i) = mesh(name, s);
        for t in i.chunks_exact(3) {
            let (a, na) = at(&v, t[0]);
            let (b, nb) = at(&v, t[1]);
            let (c, nc) = at(&v, t[2]);
            let g = (b - a).cross(c - a);
            assert!(g.length() > 0.0, "{name}: degenerate triangle {t:?}");
            assert!(
                g.dot(na + nb + nc) > 0.0,
                "{name}: triangle {t:?} winds inwards"
            );
        }
    }

    #[test]
    fn triangle_counts_follow_the_spec() {
        for s in [3u32, 4, 8, 48] {
            let rings = s.div_ceil(2);
            assert_eq!(mesh("plane", s).1.len() as u32, 3 * 2 * s * s);
            assert_eq!(mesh("cube", s).1.len() as u32, 3 * 12 * s * s);
            assert_eq!(mesh("torus", s).1.len() as u32, 3 * 2 * s * rings);
            assert_eq!(mesh("sphere", s).1.len() as u32, 3 * 2 * s * (rings - 1));
        }
    }

    #[test]
    fn every_shape_winds_outwards() {
        for name in SHAPES {
            winds_outwards(name, 5);
            winds_outwards(name, 8);
        }
    }

    #[test]
    fn vertices_lie_on_the_exact_surfaces_with_unit_normals() {
        let eps = 1e-6;
        for (name, on_surface) in [
            (
                "plane",
                &(|p: DVec3, n: DVec3| p.y.abs() < eps && (n - DVec3::Y).length() < eps)
                    as &dyn Fn(DVec3, DVec3) -> bool,
            ),
            ("cube", &|p: DVec3, n: DVec3| {
                (p.dot(n) - 1.0).abs() < eps && p.abs().max_element() <= 1.0 + eps
            }),
            ("torus", &|p: DVec3, n: DVec3| {
                let centre = DVec3::new(p.x, 0.0, p.z).normalize();
                ((p - centre).length() - TORUS_MINOR).abs() < eps
                    && ((p - centre).normalize() - n).length() < 1e-5
            }),
            ("sphere", &|p: DVec3, n: DVec3| {
                (p.length() - 1.0).abs() < eps && (p - n).length() < eps
            }),
        ] {
            let (v, _) = mesh(name, 7);
            let [lo, hi] = bounds(name);
            for k in 0..v.len() as u32 {
                let (p, n) = at(&v, k);
                assert!(
                    (n.length() - 1.0).abs() < 1e-6,
                    "{name}: normal {n} is not unit"
                );
                assert!(
                    on_surface(p, n),
                    "{name}: vertex {p} (normal {n}) is off the surface"
                );
                assert!(
                    p.cmpge(lo - eps).all() && p.cmple(hi + eps).all(),
                    "{name}: {p} outside its bounds"
                );
            }
        }
    }
}
