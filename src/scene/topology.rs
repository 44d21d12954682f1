//! What a mesh's shape allows a renderer to leave out: whether it is closed and consistently
//! oriented (its back faces can never be seen from outside), convex (its front faces never
//! overlap on screen) or planar.
//!
//! Connectivity is by position, not by render vertex: a cube whose faces carry their own
//! normals has each corner three times over, and is closed all the same.

use super::mesh::RenderMesh;
use glam::DVec3;
use std::collections::HashMap;

/// What [`analyse`] found.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Topology {
    /// Every edge is shared by exactly two polygons that traverse it in opposite directions.
    pub closed: bool,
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

/// Analyses `m`'s polygons.
pub fn analyse(m: &RenderMesh) -> Topology {
    if m.polygons.is_empty() {
        return Topology::default();
    }
    // One id per distinct position.
    let mut ids: HashMap<[u64; 3], u32> = HashMap::with_capacity(m.positions.len());
    let mut points: Vec<DVec3> = Vec::new();
    let id: Vec<u32> = m
        .positions
        .iter()
        .map(|&p| {
            *ids.entry(key(p)).or_insert_with(|| {
                points.push(p);
                points.len() as u32 - 1
            })
        })
        .collect();
    // Directed edges of every polygon, by position; an edge whose ends coincide (a pole of a
    // UV sphere) is no edge.
    let mut edges: HashMap<(u32, u32), u32> = HashMap::new();
    for poly in &m.polygons {
        let corners = &m.polygon_vertices[poly.first as usize..(poly.first + poly.len) as usize];
        for i in 0..corners.len() {
            let a = id[corners[i] as usize];
            let b = id[corners[(i + 1) % corners.len()] as usize];
            if a != b {
                *edges.entry((a, b)).or_insert(0) += 1;
            }
        }
    }
    let closed = !edges.is_empty()
        && edges
            .iter()
            .all(|(&(a, b), &n)| n == 1 && edges.get(&(b, a)) == Some(&1));
    let scale = points
        .iter()
        .fold(0.0f64, |s, p| s.max(p.abs().max_element()))
        .max(f64::MIN_POSITIVE);
    let tolerance = 1e-9 * scale;
    let planar = match m.polygons.iter().find(|p| p.normal != DVec3::ZERO) {
        Some(p) => points
            .iter()
            .all(|x| (*x - p.centroid).dot(p.normal).abs() <= tolerance),
        None => false,
    };
    let work = m.polygons.len() as u64 * points.len() as u64;
    let convex = closed
        && !planar
        && work <= CONVEXITY_WORK
        && m.polygons.iter().all(|p| {
            p.normal == DVec3::ZERO
                || points
                    .iter()
                    .all(|x| (*x - p.centroid).dot(p.normal) <= tolerance)
        });
    Topology {
        closed,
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
                    convex: true,
                    planar: false
                },
                "sphere {s}"
            );
            assert_eq!(
                of("cube", s),
                Topology {
                    closed: true,
                    convex: true,
                    planar: false
                },
                "cube {s}"
            );
            assert_eq!(
                of("plane", s),
                Topology {
                    closed: false,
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
            assert!(t.closed && !t.convex && !t.planar, "torus {s}: {t:?}");
        }
    }

    /// A mesh from OBJ text.
    fn obj(text: &str) -> Topology {
        let mesh = crate::scene::parse_obj(&mut text.as_bytes(), std::path::Path::new("t.obj"))
            .expect("valid OBJ");
        analyse(&mesh.resolve(crate::scene::NormalSource::Average))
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
                convex: true,
                planar: false
            }
        );
        assert_eq!(
            obj(&octa("-0.2")),
            Topology {
                closed: true,
                convex: false,
                planar: false
            }
        );
        // A quad: planar and open.
        let quad = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n";
        assert_eq!(
            obj(quad),
            Topology {
                closed: false,
                convex: false,
                planar: true
            }
        );
    }
}
