//! What a mesh's shape allows a renderer to leave out: whether it is closed and consistently
//! oriented (its back faces can never be seen from outside), convex (its front faces never
//! overlap on screen) or planar.
//!
//! Connectivity is by position, not by render vertex: a cube whose faces carry their own
//! normals has each corner three times over, and is closed all the same. Positions and edges
//! are matched by counting them into buckets and sorting each bucket, not by hash tables: a
//! mesh file chooses its coordinates, and however it chooses them, a crowded bucket costs
//! no more than one sort of its own length.

use super::mesh::{ids_of, Point, RenderMesh};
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

/// One id per distinct position of `m`'s vertices, in vertex order, and the number of
/// distinct positions. Ids are given in order of first use, so a mesh's neighbouring
/// vertices keep neighbouring ids.
///
/// Vertices are spread into buckets by the top bits of a 64-bit mix of their position (one
/// counting pass and one scatter), and only buckets holding more
/// than one are sorted, by mix and then by the position itself: equal positions mix
/// equally, so each lands in one bucket, and however a mesh file chooses its coordinates, a
/// crowded bucket costs one comparison sort of its own length. At 250k vertices this takes
/// 5-7 ms, where sorting every vertex by its mix took 7-9.
pub fn position_ids<P: Point>(m: &RenderMesh<P>) -> (Vec<u32>, usize) {
    ids_of(m.positions.len(), |i| m.positions[i])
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

/// For a closed mesh consistently oriented, its pieces: per position id, the least id of
/// its connected piece, and whether it is on an edge; `None` for any other mesh.
///
/// Each polygon's directed edges, by position (an edge whose ends coincide, a pole of a UV
/// sphere, is no edge), are bucketed by their lower end, one counting pass and one scatter,
/// and each bucket holds its edges' higher ends with their directions. The mesh is closed
/// and consistently oriented exactly when every bucket, sorted, comes in pairs, one edge
/// each way: an edge met twice the same way puts two equal entries in one pair. For a
/// 500k-triangle mesh's 1.5M edges this and the volumes take 15-18 ms, where sorting every
/// edge, and the volumes, took 37.
fn closed_pieces<P: Point>(
    m: &RenderMesh<P>,
    id: &[u32],
    distinct: usize,
) -> Option<(Vec<u32>, Vec<bool>)> {
    if distinct >= 1 << 31 {
        return None;
    }
    // Each polygon's edges, the closing one first.
    let edges = |f: &mut dyn FnMut(u32, u32)| {
        for poly in &m.polygons {
            let corners =
                &m.polygon_vertices[poly.first as usize..(poly.first + poly.len) as usize];
            let Some(&last) = corners.last() else {
                continue;
            };
            let mut a = id[last as usize];
            for &v in corners {
                let b = id[v as usize];
                if a != b {
                    f(a, b);
                }
                a = b;
            }
        }
    };
    // `slot[lo]`: first the count of edges whose lower end is `lo`, then where its bucket
    // starts, then, once filled, where it ends.
    let mut slot = vec![0u32; distinct];
    let mut total = 0u32;
    edges(&mut |a, b| {
        slot[a.min(b) as usize] += 1;
        total += 1;
    });
    if total == 0 || total % 2 == 1 {
        return None;
    }
    let mut at = 0;
    for s in &mut slot {
        (*s, at) = (at, at + *s);
    }
    let mut bucketed = vec![0u32; total as usize];
    edges(&mut |a, b| {
        let s = &mut slot[a.min(b) as usize];
        bucketed[*s as usize] = a.max(b) << 1 | u32::from(a > b);
        *s += 1;
    });
    let mut piece: Vec<u32> = (0..distinct as u32).collect();
    let mut on_edge = vec![false; distinct];
    let mut begin = 0;
    for (lo, &end) in slot.iter().enumerate() {
        let run = &mut bucketed[begin as usize..end as usize];
        begin = end;
        if run.is_empty() {
            continue;
        }
        run.sort_unstable();
        on_edge[lo] = true;
        for pair in run.chunks(2) {
            let [forward, back] = pair else {
                return None;
            };
            if forward >> 1 != back >> 1 || forward & 1 != 0 || back & 1 != 1 {
                return None;
            }
            let hi = forward >> 1;
            on_edge[hi as usize] = true;
            let (a, b) = (find(&mut piece, lo as u32), find(&mut piece, hi));
            piece[a.max(b) as usize] = a.min(b);
        }
    }
    // Every parent is below its child, so in increasing order each parent is already its
    // piece's root.
    for i in 0..distinct {
        piece[i] = piece[piece[i] as usize];
    }
    Some((piece, on_edge))
}

/// Whether `m`, given [`position_ids`]' ids and count, is closed, consistently oriented,
/// and every connected piece encloses a positive volume (the divergence theorem over its
/// triangles): [`Topology::outward`], without the rest of [`analyse`].
pub fn outward<P: Point>(m: &RenderMesh<P>, id: &[u32], distinct: usize) -> bool {
    closed_pieces(m, id, distinct).is_some_and(|pieces| positive(m, id, &pieces))
}

/// Whether every piece of a closed mesh encloses a positive volume.
fn positive<P: Point>(
    m: &RenderMesh<P>,
    id: &[u32],
    (piece, on_edge): &(Vec<u32>, Vec<bool>),
) -> bool {
    let mut volume = vec![0.0f64; piece.len()];
    for t in &m.triangles {
        let [a, b, c] = t.map(|v| m.positions[v as usize].to_f64());
        volume[piece[id[t[0] as usize] as usize] as usize] += a.dot(b.cross(c));
    }
    // A position on no edge belongs to polygons without area, which show nothing.
    (0..piece.len()).all(|i| piece[i] != i as u32 || !on_edge[i] || volume[i] > 0.0)
}

/// Analyses `m`'s polygons: all of [`Topology`]. Culling reads only [`outward`]. Whether a
/// lone mesh can go without a depth target is [`super::tiling::tiles_a_plane`]'s question:
/// planarity alone does not answer it, and convexity cannot (docs/specialization.md says
/// why).
pub fn analyse(m: &RenderMesh) -> Topology {
    if m.polygons.is_empty() {
        return Topology::default();
    }
    let (id, distinct) = position_ids(m);
    let mut points = vec![DVec3::ZERO; distinct];
    for (p, &i) in m.positions.iter().zip(&id) {
        points[i as usize] = *p;
    }
    let pieces = closed_pieces(m, &id, distinct);
    let closed = pieces.is_some();
    let outward = pieces.is_some_and(|pieces| positive(m, &id, &pieces));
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
    use super::outward as outward_of;
    use super::*;
    use crate::scene::mesh::key;
    use crate::scene::shapes::builtin;
    use crate::scene::Mesh;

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

    /// A small deterministic generator (Knuth's 64-bit LCG, its high bits), so the tests need
    /// no dependency.
    struct Rng(u64);

    impl Rng {
        fn below(&mut self, n: usize) -> usize {
            self.0 = self
                .0
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (self.0 >> 33) as usize % n
        }
    }

    /// `closed` and `outward` as the definitions read, through ordered maps: every
    /// undirected edge by position met exactly once each way, and each piece (positions
    /// joined by edges) of positive volume.
    fn reference(m: &RenderMesh) -> (bool, bool) {
        use std::collections::BTreeMap;
        let mut id = BTreeMap::new();
        let ids: Vec<usize> = m
            .positions
            .iter()
            .map(|&p| {
                let n = id.len();
                *id.entry(key(p)).or_insert(n)
            })
            .collect();
        let mut ways: BTreeMap<(usize, usize), [u32; 2]> = BTreeMap::new();
        for poly in &m.polygons {
            let c = &m.polygon_vertices[poly.first as usize..(poly.first + poly.len) as usize];
            for i in 0..c.len() {
                let (a, b) = (ids[c[i] as usize], ids[c[(i + 1) % c.len()] as usize]);
                if a != b {
                    ways.entry((a.min(b), a.max(b))).or_default()[usize::from(a > b)] += 1;
                }
            }
        }
        let closed = !ways.is_empty() && ways.values().all(|w| *w == [1, 1]);
        if !closed {
            return (false, false);
        }
        // Pieces by repeated relabelling to the least neighbour, until nothing changes.
        let mut piece: Vec<usize> = (0..id.len()).collect();
        loop {
            let mut changed = false;
            for &(a, b) in ways.keys() {
                let low = piece[a].min(piece[b]);
                for x in [a, b] {
                    if piece[x] != low {
                        piece[x] = low;
                        changed = true;
                    }
                }
            }
            if !changed {
                break;
            }
        }
        let mut volume = BTreeMap::new();
        for t in &m.triangles {
            let [a, b, c] = t.map(|v| m.positions[v as usize]);
            *volume.entry(piece[ids[t[0] as usize]]).or_insert(0.0) += a.dot(b.cross(c));
        }
        let on_edge: std::collections::BTreeSet<usize> =
            ways.keys().flat_map(|&(a, b)| [a, b]).collect();
        let outward = on_edge
            .iter()
            .all(|&x| volume.get(&piece[x]).is_some_and(|&v: &f64| v > 0.0));
        (closed, outward)
    }

    /// `mesh` with random damage: faces flipped, removed, doubled or collapsed, positions
    /// split into equal copies or moved onto another, every face turned inwards, a second
    /// piece.
    fn damaged(rng: &mut Rng, mesh: &Mesh) -> Mesh {
        let mut m = mesh.clone();
        // The damage moves corners; their texture coordinates are not what is tested.
        m.drop_uvs();
        let polygons = |m: &Mesh| {
            let mut at = 0;
            m.arities
                .iter()
                .map(|&n| {
                    at += n as usize;
                    at - n as usize..at
                })
                .collect::<Vec<_>>()
        };
        for _ in 0..rng.below(3) {
            let spans = polygons(&m);
            let span = spans[rng.below(spans.len())].clone();
            match rng.below(6) {
                0 => m.corners[span].reverse(),
                1 => {
                    m.corners.drain(span.clone());
                    m.arities
                        .remove(spans.iter().position(|s| *s == span).unwrap());
                }
                2 => {
                    let copy: Vec<_> = m.corners[span.clone()].to_vec();
                    m.arities.push(copy.len() as u32);
                    m.corners.extend(copy);
                }
                3 => {
                    let c = m.corners[span.start];
                    m.corners[span.start + 1] = c;
                }
                4 => {
                    // An equal copy of a position, used by one corner: the same mesh.
                    let c = rng.below(m.corners.len());
                    m.positions.push(m.positions[m.corners[c][0] as usize]);
                    m.corners[c][0] = m.positions.len() as u32 - 1;
                }
                _ => {
                    let (a, b) = (rng.below(m.positions.len()), rng.below(m.positions.len()));
                    m.positions[a] = m.positions[b];
                }
            }
        }
        if rng.below(6) == 0 {
            // Wound inwards throughout.
            for span in polygons(&m) {
                m.corners[span].reverse();
            }
        }
        if rng.below(4) == 0 {
            // A second piece: the same shape moved away, wound either way.
            let (n, offset) = (m.positions.len() as u32, DVec3::new(9.0, 0.0, 0.0));
            let flip = rng.below(2) == 0;
            let more: Vec<DVec3> = m.positions.iter().map(|&p| p + offset).collect();
            m.positions.extend(more);
            let spans = polygons(&m);
            for span in spans {
                let mut c: Vec<[u32; 2]> =
                    m.corners[span].iter().map(|&[p, q]| [p + n, q]).collect();
                if flip {
                    c.reverse();
                }
                m.arities.push(c.len() as u32);
                m.corners.extend(c);
            }
        }
        m
    }

    #[test]
    fn closed_and_outward_agree_with_the_definitions_on_damaged_meshes() {
        let mut rng = Rng(12);
        let shapes: Vec<Mesh> = [("sphere", 5), ("cube", 2), ("torus", 8), ("plane", 3)]
            .iter()
            .map(|&(name, s)| builtin(name, s).expect("a built-in shape"))
            .collect();
        let (mut closed, mut outward) = (0, 0);
        for i in 0..600 {
            let m = damaged(&mut rng, &shapes[i % shapes.len()])
                .resolve(crate::scene::NormalSource::Average);
            let want = reference(&m);
            let (id, n) = position_ids(&m);
            let t = analyse(&m);
            assert_eq!((t.closed, t.outward), want, "case {i}");
            assert_eq!(outward_of(&m, &id, n), want.1, "case {i}");
            closed += usize::from(want.0);
            outward += usize::from(want.1);
        }
        // Both answers come up often enough to mean something.
        assert!(
            closed > 150 && closed - outward > 50 && outward > 100,
            "{closed} {outward}"
        );
    }

    #[test]
    fn crowded_positions_share_ids_exactly_where_equal() {
        // Many vertices on few positions fill buckets far beyond one a bucket.
        let mut rng = Rng(3);
        let few: Vec<DVec3> = (0..7)
            .map(|i| DVec3::new(f64::from(i), -0.0, 1.0))
            .collect();
        let mesh = RenderMesh {
            positions: (0..5000)
                .map(|i| {
                    if i % 3 == 0 {
                        DVec3::splat(i as f64)
                    } else {
                        few[rng.below(7)]
                    }
                })
                .collect(),
            ..RenderMesh::default()
        };
        let (ids, count) = position_ids(&mesh);
        let mut seen = std::collections::BTreeMap::new();
        for (v, &p) in mesh.positions.iter().enumerate() {
            let first = *seen.entry(key(p)).or_insert(ids[v]);
            assert_eq!(ids[v], first, "vertex {v}");
        }
        assert_eq!(count, seen.len());
        // Ids come in order of first use.
        let mut next = 0;
        for &id in &ids {
            assert!(id <= next);
            next = next.max(id + 1);
        }
    }
}
