//! What a mesh's shape allows a renderer to leave out: whether it is closed and consistently
//! oriented (its back faces can never be seen from outside), convex (its front faces never
//! overlap on screen) or planar.
//!
//! Connectivity is by position, not by render vertex: a cube whose faces carry their own
//! normals has each corner three times over, and is closed all the same. Positions and edges
//! are matched by sorting, not hash tables: a mesh file chooses its coordinates, and no
//! choice of them can make a sort slow.

use super::mesh::RenderMesh;
use glam::DVec3;

/// What [`analyse`] found.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Topology {
    /// Every edge is shared by exactly two polygons that traverse it in opposite directions.
    pub closed: bool,
    /// Closed, and every connected piece encloses a positive volume: its polygons are wound
    /// counter-clockwise seen from outside, so its back faces are the ones facing inwards.
    pub outward: bool,
    /// Closed, and every vertex lies on the inner side of every polygon's plane.
    pub convex: bool,
    /// Every vertex lies in one plane.
    pub planar: bool,
}

/// Meshes with more polygons x vertices than this are not tested for convexity (an
/// O(polygons x vertices) test); they are treated as not convex.
const CONVEXITY_WORK: u64 = 50_000_000;

/// The key of a position: its bits, with -0.0 folded into 0.0.
fn key(p: DVec3) -> [u64; 3] {
    [p.x + 0.0, p.y + 0.0, p.z + 0.0].map(f64::to_bits)
}

/// A 64-bit mix of a position's key, to sort by before the key itself.
fn mix(k: [u64; 3]) -> u64 {
    let mut h = k.iter().fold(0u64, |h, &x| {
        (h.rotate_left(23) ^ x).wrapping_mul(0x9e37_79b9_7f4a_7c15)
    });
    h ^= h >> 33;
    h = h.wrapping_mul(0xff51_afd7_ed55_8ccd);
    h ^ (h >> 33)
}

/// One id per distinct position of `m`'s vertices, in vertex order, and the number of
/// distinct positions.
///
/// Vertices are sorted by a 64-bit mix of their position beside their index (16 contiguous
/// bytes a comparison), and only runs of equal mixes are sorted again by the position itself:
/// equal positions mix equally, so each lands in one run, and however a mesh file chooses
/// its coordinates, a run of colliding mixes costs one more sort of its own length. At 250k
/// vertices this takes 10.5 ms where sorting vertex indices by position took 15.
pub fn position_ids(m: &RenderMesh) -> (Vec<u32>, usize) {
    let mut order: Vec<(u64, u32)> = m
        .positions
        .iter()
        .zip(0u32..)
        .map(|(&p, v)| (mix(key(p)), v))
        .collect();
    order.sort_unstable();
    let mut ids = vec![0u32; m.positions.len()];
    let mut count = 0u32;
    for run in order.chunk_by_mut(|a, b| a.0 == b.0) {
        if run.len() > 1 {
            run.sort_unstable_by_key(|&(_, v)| key(m.positions[v as usize]));
        }
        for (i, &(_, v)) in run.iter().enumerate() {
            let p = key(m.positions[v as usize]);
            if i == 0 || key(m.positions[run[i - 1].1 as usize]) != p {
                count += 1;
            }
            ids[v as usize] = count - 1;
        }
    }
    (ids, count as usize)
}

/// The representative of `x`'s set, halving the path on the way.
fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        let up = parent[parent[x as usize] as usize];
        parent[x as usize] = up;
        x = up;
    }
    x
}

/// Analyses `m`'s polygons.
pub fn analyse(m: &RenderMesh) -> Topology {
    if m.polygons.is_empty() {
        return Topology::default();
    }
    let (id, distinct) = position_ids(m);
    let mut points = vec![DVec3::ZERO; distinct];
    for (p, &i) in m.positions.iter().zip(&id) {
        points[i as usize] = *p;
    }
    // Directed edges of every polygon, by position; an edge whose ends coincide (a pole of a
    // UV sphere) is no edge. Each is keyed by its undirected edge and its direction, so that
    // after one sort the mesh is closed and consistently oriented exactly when the keys come
    // in pairs, one edge each way, and no undirected edge comes twice. Ids take 31 bits.
    let closed_candidate = distinct < 1 << 31;
    let mut edges: Vec<u64> = Vec::with_capacity(if closed_candidate {
        m.polygon_vertices.len()
    } else {
        0
    });
    for poly in m.polygons.iter().filter(|_| closed_candidate) {
        let corners = &m.polygon_vertices[poly.first as usize..(poly.first + poly.len) as usize];
        for i in 0..corners.len() {
            let a = id[corners[i] as usize];
            let b = id[corners[(i + 1) % corners.len()] as usize];
            if a != b {
                let (lo, hi) = (u64::from(a.min(b)), u64::from(a.max(b)));
                edges.push(lo << 33 | hi << 1 | u64::from(a > b));
            }
        }
    }
    edges.sort_unstable();
    let undirected = |e: u64| e >> 1;
    let closed = !edges.is_empty()
        && edges.len() % 2 == 0
        && edges
            .chunks_exact(2)
            .all(|p| undirected(p[0]) == undirected(p[1]) && p[0] & 1 == 0 && p[1] & 1 == 1)
        && edges
            .chunks_exact(2)
            .zip(edges.chunks_exact(2).skip(1))
            .all(|(p, q)| undirected(p[0]) != undirected(q[0]));
    // Outward: each connected piece's signed volume (the divergence theorem over its
    // triangles) is positive.
    let outward = closed && {
        let mut parent: Vec<u32> = (0..distinct as u32).collect();
        let mut on_edge = vec![false; distinct];
        for p in edges.chunks_exact(2) {
            let (a, b) = ((p[0] >> 33) as u32, (p[0] >> 1) as u32);
            on_edge[a as usize] = true;
            on_edge[b as usize] = true;
            let (a, b) = (find(&mut parent, a), find(&mut parent, b));
            parent[a.max(b) as usize] = a.min(b);
        }
        let mut volume = vec![0.0f64; distinct];
        for t in &m.triangles {
            let [a, b, c] = t.map(|v| m.positions[v as usize]);
            let root = find(&mut parent, id[t[0] as usize]);
            volume[root as usize] += a.dot(b.cross(c));
        }
        // A position on no edge belongs to polygons without area, which show nothing.
        (0..distinct).all(|i| parent[i] != i as u32 || !on_edge[i] || volume[i] > 0.0)
    };
    drop(edges);
    let scale = points
        .iter()
        .fold(0.0f64, |s, p| s.max(p.abs().max_element()))
        .max(f64::MIN_POSITIVE);
    let tolerance = 1e-9 * scale;
    let planar = match m.polygons.iter().find(|p| p.normal != DVec3::ZERO) {
        Some(p) => {
            let c = m.centroid(p);
            points
                .iter()
                .all(|x| (*x - c).dot(p.normal).abs() <= tolerance)
        }
        None => false,
    };
    let work = m.polygons.len() as u64 * points.len() as u64;
    let convex = closed
        && !planar
        && work <= CONVEXITY_WORK
        && m.polygons.iter().all(|p| {
            p.normal == DVec3::ZERO || {
                let c = m.centroid(p);
                points.iter().all(|x| (*x - c).dot(p.normal) <= tolerance)
            }
        });
    Topology {
        closed,
        outward,
        convex,
        planar,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::shapes::builtin;

    fn of(name: &str, s: u32) -> Topology {
        let mesh = builtin(name, s).expect("a built-in shape");
        analyse(&mesh.resolve(crate::scene::NormalSource::Source))
    }

    #[test]
    fn the_built_in_shapes_are_what_their_closed_forms_say() {
        for s in [3, 4, 7, 32] {
            assert_eq!(
                of("sphere", s),
                Topology {
                    closed: true,
                    outward: true,
                    convex: true,
                    planar: false
                },
                "sphere {s}"
            );
            assert_eq!(
                of("cube", s),
                Topology {
                    closed: true,
                    outward: true,
                    convex: true,
                    planar: false
                },
                "cube {s}"
            );
            assert_eq!(
                of("plane", s),
                Topology {
                    closed: false,
                    outward: false,
                    convex: false,
                    planar: true
                },
                "plane {s}"
            );
        }
        // The torus is closed but not convex (its hole); below s = 5 its tube has two
        // segments and is flat, so start at 6 (three).
        for s in [6, 8, 32] {
            let t = of("torus", s);
            assert!(
                t.closed && t.outward && !t.convex && !t.planar,
                "torus {s}: {t:?}"
            );
        }
    }

    /// A mesh from OBJ text.
    fn obj(text: &str) -> Topology {
        let mesh = crate::scene::parse_obj(&mut text.as_bytes(), std::path::Path::new("t.obj"))
            .expect("valid OBJ");
        analyse(&mesh.resolve(crate::scene::NormalSource::Average))
    }

    #[test]
    fn equal_positions_and_only_those_share_an_id() {
        // Repeats, -0.0 beside 0.0, and values one ulp apart, in a scattered order.
        let base = [
            DVec3::new(0.0, 1.0, 2.0),
            DVec3::new(-0.0, 1.0, 2.0),
            DVec3::new(0.0, 1.0, f64::from_bits(2.0f64.to_bits() + 1)),
            DVec3::new(3.5, -1.0, 1e-300),
            DVec3::new(1e15, 0.25, -7.0),
        ];
        let mesh = RenderMesh {
            positions: (0..40)
                .map(|i| base[(i * 7 + i / 3) % base.len()])
                .collect(),
            ..RenderMesh::default()
        };
        let (ids, count) = position_ids(&mesh);
        // Brute force: the same id exactly where the positions compare equal.
        for (i, a) in mesh.positions.iter().enumerate() {
            for (j, b) in mesh.positions.iter().enumerate() {
                assert_eq!(
                    ids[i] == ids[j],
                    a == b,
                    "vertices {i} and {j}: {a} and {b}"
                );
            }
        }
        assert_eq!(
            count, 4,
            "-0.0 and 0.0 are one position, the ulp apart another"
        );
        assert!(ids.iter().all(|&id| (id as usize) < count));
    }

    const TETRA: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n";

    #[test]
    fn holes_flips_and_dents_are_found() {
        // A tetrahedron wound outwards: closed, convex.
        let closed = "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
        assert_eq!(
            obj(&format!("{TETRA}{closed}")),
            Topology {
                closed: true,
                outward: true,
                convex: true,
                planar: false
            }
        );
        // One face missing: open.
        let holed = "f 1 3 2\nf 1 2 4\nf 1 4 3\n";
        assert!(!obj(&format!("{TETRA}{holed}")).closed);
        // One face wound the other way: every edge is shared by two faces, but two of them
        // traverse it the same way: not consistently oriented.
        let flipped = "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 4 3\n";
        assert!(!obj(&format!("{TETRA}{flipped}")).closed);
        // An octahedron, wound outwards: closed and convex; with its top vertex pushed down
        // below the equator (a dimple), still closed, no longer convex.
        let faces = "f 1 2 5\nf 2 3 5\nf 3 4 5\nf 4 1 5\nf 2 1 6\nf 3 2 6\nf 4 3 6\nf 1 4 6\n";
        let octa = |top: &str| {
            format!("v 1 0 0\nv 0 1 0\nv -1 0 0\nv 0 -1 0\nv 0 0 {top}\nv 0 0 -1\n{faces}")
        };
        assert_eq!(
            obj(&octa("1")),
            Topology {
                closed: true,
                outward: true,
                convex: true,
                planar: false
            }
        );
        assert_eq!(
            obj(&octa("-0.2")),
            Topology {
                closed: true,
                outward: true,
                convex: false,
                planar: false
            }
        );
        // Wound inwards: closed and consistent, but its front faces face in.
        let inward = "f 1 2 3\nf 1 4 2\nf 1 3 4\nf 2 4 3\n";
        let t = obj(&format!("{TETRA}{inward}"));
        assert!(t.closed && !t.outward && !t.convex, "{t:?}");
        // Two pieces, one wound each way: each is closed, but not every piece is outward.
        let far = "v 5 0 0\nv 6 0 0\nv 5 1 0\nv 5 0 1\n";
        let two = format!("{TETRA}{far}{closed}f 5 6 7\nf 5 8 6\nf 5 7 8\nf 6 8 7\n");
        let t = obj(&two);
        assert!(t.closed && !t.outward, "{t:?}");
        let both = format!("{TETRA}{far}{closed}f 5 7 6\nf 5 6 8\nf 5 8 7\nf 6 7 8\n");
        let t = obj(&both);
        assert!(t.closed && t.outward, "{t:?}");
        // Two outward tetrahedra sharing one edge: every edge has one face each way, but
        // the shared one has four faces: not a closed surface.
        let wings =
            format!("{TETRA}v 0 -1 0\nv 0 0 -1\n{closed}f 1 2 6\nf 1 5 2\nf 1 6 5\nf 2 5 6\n");
        assert!(!obj(&wings).closed, "an edge of four faces");
        // A quad: planar and open.
        let quad = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n";
        assert_eq!(
            obj(quad),
            Topology {
                closed: false,
                outward: false,
                convex: false,
                planar: true
            }
        );
    }
}
