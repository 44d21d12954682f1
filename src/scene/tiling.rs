//! Whether a mesh's triangles tile a plane: no two of them share an interior point, so a
//! scene of that mesh alone needs no depth target (docs/specialization.md).
//!
//! The test is on the positions as the GPU reads them (f32), in the plane's own 2D
//! coordinates, and conservative: anything it cannot show apart (triangles closer than a
//! tolerance, a vertex on another triangle's edge, mixed windings, a crowded region) keeps
//! the depth target.

use super::mesh::{ids_of, Point, RenderMesh};
use glam::{DVec2, DVec3, Vec3};

/// Meshes with more triangles than this are not tested; they keep the depth target. The
/// renderer asks about far fewer (gpu::features: the test must cost less than the depth
/// target it would leave out).
pub const MAX_TRIANGLES: usize = 1 << 20;

/// Triangles one grid cell may hold before the region counts as too crowded to test.
const CELL_LIMIT: usize = 64;

/// Relative tolerance in the plane: gaps below `TOLERANCE x` the mesh's extent count as
/// touching.
const TOLERANCE: f64 = 1e-9;

/// Relative tolerance off the plane: a position further than `PLANE_TOLERANCE x` the mesh's
/// extent from it is not in it. Rounding a tilted plane's positions to f32 moves them by up
/// to about 6e-8 of their size; a mesh bent by 1e-6 could only overlap itself seen within
/// 1e-6 radians of edge-on, where the whole mesh is a line on screen.
const PLANE_TOLERANCE: f64 = 1e-6;

/// Whether `m`'s triangles lie in one plane, are wound alike, none a sliver, and overlap
/// nowhere, not even at a corner they share (see the module doc).
pub fn tiles_a_plane<P: Point>(m: &RenderMesh<P>) -> bool {
    if m.triangles.is_empty() || m.triangles.len() > MAX_TRIANGLES {
        return false;
    }
    let at = |v: u32| Vec3::from_array(m.positions[v as usize].to_f32()).as_dvec3();
    let corners = |t: &[u32; 3]| t.map(at);
    let area2 = |c: [DVec3; 3]| (c[1] - c[0]).cross(c[2] - c[0]);
    // A quick rejection, so that a curved mesh costs a few vertices rather than a pass over
    // its triangles: the plane of the first triangle with area, which a curved mesh leaves
    // by far more than rounding within a few vertices.
    let Some((o, n)) = m.triangles.iter().find_map(|t| {
        let c = corners(t);
        let a = area2(c);
        // Not a sliver, whose normal rounding could tilt.
        let round = a.length() > 0.1 * (c[1] - c[0]).length() * (c[2] - c[0]).length();
        round.then(|| (c[0], a.normalize()))
    }) else {
        return false;
    };
    if m.positions.iter().any(|p| {
        let d = Vec3::from_array(p.to_f32()).as_dvec3() - o;
        d.dot(n).abs() > 1e-3 * d.length()
    }) {
        return false;
    }
    // The plane: through the triangle of largest area.
    let Some(normal) = m
        .triangles
        .iter()
        .map(|t| area2(corners(t)))
        .max_by(|a, b| a.length_squared().total_cmp(&b.length_squared()))
        .and_then(DVec3::try_normalize)
    else {
        return false;
    };
    let origin = at(m.triangles[0][0]);
    let scale = m
        .positions
        .iter()
        .fold(0.0f64, |s, p| s.max(p.to_f64().abs().max_element()))
        .max(f64::MIN_POSITIVE);
    let tol = TOLERANCE * scale;
    if m.positions.iter().any(|p| {
        (Vec3::from_array(p.to_f32()).as_dvec3() - origin)
            .dot(normal)
            .abs()
            > PLANE_TOLERANCE * scale
    }) {
        return false;
    }
    // 2D coordinates: the plane seen along the normal's largest axis, which keeps apart
    // what is apart in it (windings may come out mirrored: made counter-clockwise below).
    let flat = |p: DVec3| match normal.abs().max_position() {
        0 => DVec2::new(p.y, p.z),
        1 => DVec2::new(p.z, p.x),
        _ => DVec2::new(p.x, p.y),
    };
    let (id, _) = ids_of(m.positions.len(), |i| {
        Vec3::from_array(m.positions[i].to_f32())
    });
    let mut tris: Vec<Tri> = Vec::with_capacity(m.triangles.len());
    let mut sign = 0.0f64;
    for t in &m.triangles {
        let ids = t.map(|v| id[v as usize]);
        if ids[0] == ids[1] || ids[1] == ids[2] || ids[0] == ids[2] {
            // Two corners at one position: no area, nothing drawn.
            continue;
        }
        let c = t.map(|v| flat(at(v)));
        let a = (c[1] - c[0]).perp_dot(c[2] - c[0]);
        // A sliver or one wound the other way could fold over its neighbours.
        let longest = (c[1] - c[0])
            .length()
            .max((c[2] - c[1]).length())
            .max((c[0] - c[2]).length());
        if a.abs() <= tol * longest || (sign != 0.0 && a.signum() != sign) {
            return false;
        }
        sign = a.signum();
        tris.push(Tri { ids, c });
    }
    if tris.is_empty() {
        return false;
    }
    if sign < 0.0 {
        // Mirrored, so that every triangle is counter-clockwise.
        for t in &mut tris {
            t.c = t.c.map(|p| DVec2::new(p.y, p.x));
        }
    }
    sectors_apart(&tris, id.len()) && unshared_apart(&tris, tol)
}

/// A triangle by position ids, counter-clockwise in the plane's coordinates once mirrored.
struct Tri {
    ids: [u32; 3],
    c: [DVec2; 3],
}

/// A direction's angle as a number in [0, 4) that grows with it counter-clockwise: a
/// division rather than an `atan2`, and the same for the same vector, so two triangles
/// that share an edge meet exactly.
fn pseudo_angle(d: DVec2) -> f64 {
    let p = d.x / (d.x.abs() + d.y.abs());
    if d.y >= 0.0 {
        1.0 - p
    } else {
        3.0 + p
    }
}

/// Around every position, the corners of the triangles there cover disjoint angles. Two
/// triangles that share a corner lie within their angles at it, so they overlap exactly
/// when those angles do: this covers every pair that shares a position (an edge is two),
/// a triangle given twice, and neighbours wound the same way along an edge.
fn sectors_apart(tris: &[Tri], positions: usize) -> bool {
    // Corner k of triangle t is 3t + k.
    let Some((start, corners)) = grouped(positions, usize::MAX, |put| {
        for (t, tri) in tris.iter().enumerate() {
            for (k, &v) in tri.ids.iter().enumerate() {
                put(v as usize, 3 * t as u32 + k as u32);
            }
        }
    }) else {
        return false;
    };
    let mut here = Vec::new();
    (0..positions).all(|v| {
        here.clear();
        here.extend(
            corners[start[v] as usize..start[v + 1] as usize]
                .iter()
                .map(|&corner| {
                    let (t, k) = (&tris[corner as usize / 3], corner as usize % 3);
                    let o = t.c[k];
                    let (from, to) = (
                        pseudo_angle(t.c[(k + 1) % 3] - o),
                        pseudo_angle(t.c[(k + 2) % 3] - o),
                    );
                    // A corner's angle is under half a turn (2 units): it ends after it
                    // starts.
                    (from, if to < from { to + 4.0 } else { to })
                }),
        );
        if here.len() < 2 {
            return true;
        }
        here.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        here.windows(2).all(|w| w[1].0 >= w[0].1) && here[0].0 + 4.0 >= here[here.len() - 1].1
    })
}

/// Values grouped by key in one array, by a count pass and a fill: `each` hands every
/// (key, value) to `put`, and is called twice. Where each key's group starts (the end
/// last) and the values; `None` if a group would hold more than `limit`.
fn grouped(
    keys: usize,
    limit: usize,
    each: impl Fn(&mut dyn FnMut(usize, u32)),
) -> Option<(Vec<u32>, Vec<u32>)> {
    let mut start = vec![0u32; keys + 1];
    each(&mut |k, _| start[k + 1] += 1);
    for i in 0..keys {
        if start[i + 1] as usize > limit {
            return None;
        }
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut values = vec![0u32; start[keys] as usize];
    each(&mut |k, v| {
        values[fill[k] as usize] = v;
        fill[k] += 1;
    });
    Some((start, values))
}

/// No two triangles that share no position come within `tol` of each other: the
/// separating-axis test, over the pairs whose boxes meet in a uniform grid, each pair in
/// one cell only.
fn unshared_apart(tris: &[Tri], tol: f64) -> bool {
    let boxes: Vec<(DVec2, DVec2)> = tris
        .iter()
        .map(|t| {
            let pad = DVec2::splat(tol);
            (
                t.c[0].min(t.c[1]).min(t.c[2]) - pad,
                t.c[0].max(t.c[1]).max(t.c[2]) + pad,
            )
        })
        .collect();
    let (lo, hi) = boxes.iter().fold(
        (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
        |(lo, hi), b| (lo.min(b.0), hi.max(b.1)),
    );
    // About four triangles a cell, the cells' size no simple fraction of the extent: a
    // mesh on a regular grid would otherwise have its edges on the cells' edges, and every
    // padded box would reach into the next cells.
    let side = ((tris.len() as f64 / 4.0).sqrt() * 1.0731)
        .ceil()
        .clamp(1.0, 4096.0) as usize;
    let size = (hi - lo).max(DVec2::splat(f64::MIN_POSITIVE)) / side as f64;
    let cell = |p: DVec2| {
        let c = ((p - lo) / size).floor();
        (
            (c.x.max(0.0) as usize).min(side - 1),
            (c.y.max(0.0) as usize).min(side - 1),
        )
    };
    let cells = grouped(side * side, CELL_LIMIT, |put| {
        for (i, b) in boxes.iter().enumerate() {
            let ((x0, y0), (x1, y1)) = (cell(b.0), cell(b.1));
            for y in y0..=y1 {
                for x in x0..=x1 {
                    put(y * side + x, i as u32);
                }
            }
        }
    });
    let Some((start, list)) = cells else {
        return false;
    };
    (0..side * side).all(|c| {
        let here = &list[start[c] as usize..start[c + 1] as usize];
        here.iter().enumerate().all(|(k, &i)| {
            here[k + 1..].iter().all(|&j| {
                let (bi, bj) = (boxes[i as usize], boxes[j as usize]);
                let (meet_lo, meet_hi) = (bi.0.max(bj.0), bi.1.min(bj.1));
                if meet_lo.x > meet_hi.x || meet_lo.y > meet_hi.y {
                    return true;
                }
                // Once only: in the cell holding the low corner of where the boxes meet.
                let at = cell(meet_lo);
                if at.1 * side + at.0 != c {
                    return true;
                }
                let (a, b) = (&tris[i as usize], &tris[j as usize]);
                a.ids.iter().any(|v| b.ids.contains(v)) || separated(&a.c, &b.c, tol)
            })
        })
    })
}

/// Whether some edge's outward normal of either triangle has the other beyond it by more
/// than `needed`.
fn separated(a: &[DVec2; 3], b: &[DVec2; 3], needed: f64) -> bool {
    [(a, b), (b, a)].into_iter().any(|(p, q)| {
        (0..3).any(|k| {
            let e = p[(k + 1) % 3] - p[k];
            // Outward for a counter-clockwise triangle.
            let n = DVec2::new(e.y, -e.x);
            let len = n.length();
            let reach = p.iter().map(|v| v.dot(n)).fold(f64::NEG_INFINITY, f64::max);
            let start = q.iter().map(|v| v.dot(n)).fold(f64::INFINITY, f64::min);
            len > 0.0 && start - reach > needed * len
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::shapes::builtin;
    use crate::scene::Mesh;

    fn resolved(m: &Mesh) -> RenderMesh {
        m.resolve(crate::scene::NormalSource::Source)
    }

    fn mesh(positions: &[[f64; 3]], faces: &[&[u32]]) -> Mesh {
        let mut m = Mesh {
            positions: positions.iter().map(|&p| DVec3::from_array(p)).collect(),
            normals: vec![DVec3::Z],
            ..Mesh::default()
        };
        for f in faces {
            m.corners.extend(f.iter().map(|&v| [v, 0]));
            m.arities.push(f.len() as u32);
        }
        m
    }

    #[test]
    fn built_in_shapes_tile_a_plane_only_when_they_are_the_plane() {
        for s in [3, 8, 64] {
            let plane = builtin("plane", s).expect("the plane");
            assert!(tiles_a_plane(&resolved(&plane)), "plane {s}");
        }
        for name in ["sphere", "cube", "torus"] {
            let m = builtin(name, 8).expect("a built-in shape");
            assert!(!tiles_a_plane(&resolved(&m)), "{name}");
        }
    }

    #[test]
    fn overlaps_folds_and_t_junctions_keep_the_depth_target() {
        let square = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ];
        // Two triangles meeting along the diagonal, wound alike: a tiling.
        let two = mesh(&square, &[&[0, 1, 2], &[0, 2, 3]]);
        assert!(tiles_a_plane(&resolved(&two)));
        // The same square tilted out of the z = 0 plane is still one plane.
        let tilted: Vec<[f64; 3]> = square
            .iter()
            .map(|p| [p[0], p[1], 0.5 * p[0] - 0.25 * p[1]])
            .collect();
        assert!(tiles_a_plane(&resolved(&mesh(
            &tilted,
            &[&[0, 1, 2], &[0, 2, 3]]
        ))));
        // A corner lifted off the plane.
        let mut bent = square;
        bent[3][2] = 0.01;
        assert!(!tiles_a_plane(&resolved(&mesh(
            &bent,
            &[&[0, 1, 2], &[0, 2, 3]]
        ))));
        // Both diagonals: the four triangles overlap two by two.
        let both = mesh(&square, &[&[0, 1, 2], &[0, 2, 3], &[0, 1, 3], &[1, 2, 3]]);
        assert!(!tiles_a_plane(&resolved(&both)));
        // One triangle wound the other way folds over its neighbour.
        let folded = mesh(&square, &[&[0, 1, 2], &[0, 3, 2]]);
        assert!(!tiles_a_plane(&resolved(&folded)));
        // A triangle drawn twice.
        let twice = mesh(&square, &[&[0, 1, 2], &[0, 1, 2]]);
        assert!(!tiles_a_plane(&resolved(&twice)));
        // A second square lying inside the first, sharing no vertex.
        let mut nested = square.to_vec();
        nested.extend([[0.2, 0.2, 0.0], [0.4, 0.2, 0.0], [0.4, 0.4, 0.0]]);
        let inner = mesh(&nested, &[&[0, 1, 2], &[0, 2, 3], &[4, 5, 6]]);
        assert!(!tiles_a_plane(&resolved(&inner)));
        // A T-junction: the right half split at (1, 0.5), which lies on the left half's
        // edge without being its vertex.
        let t = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
            [2.0, 0.0, 0.0],
            [2.0, 1.0, 0.0],
            [1.0, 0.5, 0.0],
        ];
        let junction = mesh(
            &t,
            &[&[0, 1, 2], &[0, 2, 3], &[1, 4, 6], &[6, 4, 5], &[6, 5, 2]],
        );
        assert!(!tiles_a_plane(&resolved(&junction)));
        // The same strip with the split shared by both halves tiles.
        let shared = mesh(
            &t,
            &[
                &[0, 1, 6],
                &[0, 6, 2],
                &[0, 2, 3],
                &[1, 4, 6],
                &[6, 4, 5],
                &[6, 5, 2],
            ],
        );
        assert!(tiles_a_plane(&resolved(&shared)));
        // Two squares side by side with a gap: apart, so a tiling.
        let mut pair = square.to_vec();
        pair.extend([
            [1.5, 0.0, 0.0],
            [2.5, 0.0, 0.0],
            [2.5, 1.0, 0.0],
            [1.5, 1.0, 0.0],
        ]);
        let apart = mesh(&pair, &[&[0, 1, 2], &[0, 2, 3], &[4, 5, 6], &[4, 6, 7]]);
        assert!(tiles_a_plane(&resolved(&apart)));
    }
}
