//! A bounding volume hierarchy over triangles, in f64: what the CPU reference casts its
//! shadow rays against, and what the f64 mirror of the GPU's shadow maps reads depths from.
//!
//! Built once per render by binned surface-area splits over triangle centroids (16 bins a
//! node, leaves of at most `LEAF` triangles), so that a 500k-triangle mesh builds in a
//! fraction of a second and a ray visits a few dozen nodes. Triangles are tested with the
//! Möller–Trumbore form in f64 with barycentric edges taken inclusively (a relative slack
//! of [`EDGE_SLACK`]): a ray through the edge two triangles share meets at least one of
//! them, so a closed occluder never leaks light through its seams.

#![forbid(unsafe_code)]

use glam::DVec3;

/// Most triangles a leaf holds.
const LEAF: usize = 4;

/// How far outside a triangle's edges (in barycentric units) a hit still counts: the f64
/// rounding of a hit on a shared edge is far smaller, so no ray slips between neighbours.
pub const EDGE_SLACK: f64 = 1e-12;

/// An axis-aligned box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Smallest corner.
    pub min: DVec3,
    /// Largest corner.
    pub max: DVec3,
}

impl Aabb {
    /// The box that contains nothing.
    pub const EMPTY: Aabb = Aabb {
        min: DVec3::splat(f64::INFINITY),
        max: DVec3::splat(f64::NEG_INFINITY),
    };

    /// The box of `points`.
    pub fn of(points: impl IntoIterator<Item = DVec3>) -> Aabb {
        points.into_iter().fold(Aabb::EMPTY, Aabb::grow)
    }

    /// This box grown to contain `p`.
    pub fn grow(self, p: DVec3) -> Aabb {
        Aabb {
            min: self.min.min(p),
            max: self.max.max(p),
        }
    }

    /// The box containing both.
    pub fn union(self, o: Aabb) -> Aabb {
        Aabb {
            min: self.min.min(o.min),
            max: self.max.max(o.max),
        }
    }

    /// Whether it contains nothing.
    pub fn is_empty(&self) -> bool {
        !(self.min.x <= self.max.x && self.min.y <= self.max.y && self.min.z <= self.max.z)
    }

    /// Its eight corners.
    pub fn corners(&self) -> [DVec3; 8] {
        let (a, b) = (self.min, self.max);
        [0, 1, 2, 3, 4, 5, 6, 7].map(|i| {
            DVec3::new(
                if i & 1 == 0 { a.x } else { b.x },
                if i & 2 == 0 { a.y } else { b.y },
                if i & 4 == 0 { a.z } else { b.z },
            )
        })
    }

    fn area(&self) -> f64 {
        if self.is_empty() {
            return 0.0;
        }
        let d = self.max - self.min;
        d.x * d.y + d.y * d.z + d.z * d.x
    }

    /// The parameter interval of `o + t d` inside the box (faces included), clipped to
    /// `[t0, t1]`; `inv` is `1 / d`.
    fn slab(&self, o: DVec3, inv: DVec3, t0: f64, t1: f64) -> Option<(f64, f64)> {
        let (mut near, mut far) = (t0, t1);
        for k in 0..3 {
            if inv[k].is_infinite() {
                // Parallel to this slab: inside it or never.
                if o[k] < self.min[k] || o[k] > self.max[k] {
                    return None;
                }
                continue;
            }
            let (a, b) = ((self.min[k] - o[k]) * inv[k], (self.max[k] - o[k]) * inv[k]);
            near = near.max(a.min(b));
            far = far.min(a.max(b));
        }
        (near <= far).then_some((near, far))
    }
}

/// A node: a box and either two children or a run of triangles.
#[derive(Clone, Debug)]
struct Node {
    bounds: Aabb,
    /// Leaf: the first triangle of the run; inner: the second child (the first follows the
    /// node itself).
    index: u32,
    /// Leaf: how many triangles; inner: 0.
    count: u32,
}

/// Triangles and their hierarchy.
#[derive(Clone, Debug, Default)]
pub struct Bvh {
    nodes: Vec<Node>,
    triangles: Vec<[DVec3; 3]>,
}

impl Bvh {
    /// The hierarchy of `triangles` (corner positions, in whatever space the rays are).
    pub fn new(mut triangles: Vec<[DVec3; 3]>) -> Bvh {
        triangles.retain(|t| t.iter().all(|p| p.is_finite()));
        let mut bvh = Bvh {
            nodes: Vec::with_capacity(2 * triangles.len() / LEAF + 1),
            triangles: Vec::new(),
        };
        if !triangles.is_empty() {
            let mut items: Vec<(DVec3, [DVec3; 3])> = triangles
                .into_iter()
                .map(|t| ((t[0] + t[1] + t[2]) / 3.0, t))
                .collect();
            bvh.build(&mut items);
            bvh.triangles = items.into_iter().map(|(_, t)| t).collect();
        }
        bvh
    }

    /// How many triangles it holds.
    pub fn len(&self) -> usize {
        self.triangles.len()
    }

    /// Whether it holds none.
    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty()
    }

    /// The box of every triangle.
    pub fn bounds(&self) -> Aabb {
        self.nodes.first().map_or(Aabb::EMPTY, |n| n.bounds)
    }

    /// Builds the nodes over `items`, which it reorders into leaf order.
    fn build(&mut self, items: &mut [(DVec3, [DVec3; 3])]) {
        // An explicit stack: a degenerate mesh must not overflow the thread's.
        struct Job {
            start: usize,
            end: usize,
            parent: Option<u32>,
        }
        let mut stack = vec![Job {
            start: 0,
            end: items.len(),
            parent: None,
        }];
        while let Some(Job { start, end, parent }) = stack.pop() {
            let here = self.nodes.len() as u32;
            if let Some(p) = parent {
                self.nodes[p as usize].index = here;
            }
            let run = &mut items[start..end];
            let bounds = run
                .iter()
                .fold(Aabb::EMPTY, |b, (_, t)| b.grow(t[0]).grow(t[1]).grow(t[2]));
            let split = if run.len() > LEAF { split(run) } else { None };
            match split {
                None => self.nodes.push(Node {
                    bounds,
                    index: start as u32,
                    count: run.len() as u32,
                }),
                Some(mid) => {
                    self.nodes.push(Node {
                        bounds,
                        index: 0,
                        count: 0,
                    });
                    // The second child is pushed first, so the first is built next and
                    // lands right after its parent.
                    stack.push(Job {
                        start: start + mid,
                        end,
                        parent: Some(here),
                    });
                    stack.push(Job {
                        start,
                        end: start + mid,
                        parent: None,
                    });
                }
            }
        }
    }

    /// Whether a triangle meets `o + t d` for some `t` in the open interval `(t0, t1)`.
    pub fn occludes(&self, o: DVec3, d: DVec3, t0: f64, t1: f64) -> bool {
        self.walk(o, d, t0, t1, true).is_some()
    }

    /// The smallest `t` in `(t0, t1)` at which a triangle meets `o + t d`.
    pub fn nearest(&self, o: DVec3, d: DVec3, t0: f64, t1: f64) -> Option<f64> {
        self.walk(o, d, t0, t1, false)
    }

    fn walk(&self, o: DVec3, d: DVec3, t0: f64, mut t1: f64, any: bool) -> Option<f64> {
        if self.nodes.is_empty() {
            return None;
        }
        let inv = DVec3::ONE / d;
        let mut best = None;
        let mut stack = vec![0u32];
        while let Some(i) = stack.pop() {
            let node = &self.nodes[i as usize];
            if node.bounds.slab(o, inv, t0, t1).is_none() {
                continue;
            }
            if node.count == 0 {
                stack.push(node.index);
                stack.push(i + 1);
                continue;
            }
            let first = node.index as usize;
            for t in &self.triangles[first..first + node.count as usize] {
                if let Some(hit) = intersect(o, d, t) {
                    if hit > t0 && hit < t1 {
                        if any {
                            return Some(hit);
                        }
                        t1 = hit;
                        best = Some(hit);
                    }
                }
            }
        }
        best
    }
}

/// Where to split `run` by the surface-area heuristic over 16 centroid bins on its widest
/// axis (the run is partitioned in place); `None` where a leaf is cheaper or the
/// centroids coincide.
fn split(run: &mut [(DVec3, [DVec3; 3])]) -> Option<usize> {
    const BINS: usize = 16;
    let centroids = Aabb::of(run.iter().map(|(c, _)| *c));
    let extent = centroids.max - centroids.min;
    let axis = if extent.x >= extent.y && extent.x >= extent.z {
        0
    } else if extent.y >= extent.z {
        1
    } else {
        2
    };
    if extent[axis].is_nan() || extent[axis] <= 0.0 {
        return None;
    }
    let bin = |c: DVec3| {
        let f = (c[axis] - centroids.min[axis]) / extent[axis];
        ((f * BINS as f64) as usize).min(BINS - 1)
    };
    let mut boxes = [Aabb::EMPTY; BINS];
    let mut counts = [0usize; BINS];
    for (c, t) in run.iter() {
        let b = bin(*c);
        counts[b] += 1;
        boxes[b] = boxes[b].grow(t[0]).grow(t[1]).grow(t[2]);
    }
    // Cost of each split plane k (bins < k left): area x count on each side.
    let mut best: Option<(f64, usize)> = None;
    for k in 1..BINS {
        let (mut left, mut right) = (Aabb::EMPTY, Aabb::EMPTY);
        let (mut nl, mut nr) = (0, 0);
        for b in 0..BINS {
            if b < k {
                left = left.union(boxes[b]);
                nl += counts[b];
            } else {
                right = right.union(boxes[b]);
                nr += counts[b];
            }
        }
        if nl == 0 || nr == 0 {
            continue;
        }
        let cost = left.area() * nl as f64 + right.area() * nr as f64;
        if best.is_none_or(|(c, _)| cost < c) {
            best = Some((cost, k));
        }
    }
    let (_, k) = best?;
    let mut mid = 0;
    for i in 0..run.len() {
        if bin(run[i].0) < k {
            run.swap(i, mid);
            mid += 1;
        }
    }
    Some(mid)
}

/// The `t` at which `o + t d` meets triangle `tri`, edges inclusive by [`EDGE_SLACK`];
/// `None` for a ray parallel to its plane or a degenerate triangle.
pub fn intersect(o: DVec3, d: DVec3, tri: &[DVec3; 3]) -> Option<f64> {
    let e1 = tri[1] - tri[0];
    let e2 = tri[2] - tri[0];
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let inv = 1.0 / det;
    let s = o - tri[0];
    let u = s.dot(p) * inv;
    if !(-EDGE_SLACK..=1.0 + EDGE_SLACK).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = d.dot(q) * inv;
    if v < -EDGE_SLACK || u + v > 1.0 + EDGE_SLACK {
        return None;
    }
    Some(e2.dot(q) * inv)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic cloud of small triangles (a linear congruential generator).
    fn cloud(n: usize) -> Vec<[DVec3; 3]> {
        let mut x: u64 = 12345;
        let mut next = || {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (x >> 11) as f64 / (1u64 << 53) as f64
        };
        (0..n)
            .map(|_| {
                let c = DVec3::new(next(), next(), next()) * 10.0 - 5.0;
                let a = DVec3::new(next(), next(), next()) - 0.5;
                let b = DVec3::new(next(), next(), next()) - 0.5;
                [c, c + a, c + b]
            })
            .collect()
    }

    #[test]
    fn the_hierarchy_finds_what_testing_every_triangle_finds() {
        let tris = cloud(3000);
        let bvh = Bvh::new(tris.clone());
        assert_eq!(bvh.len(), 3000);
        let mut hits = 0;
        for (k, t) in cloud(400).iter().enumerate() {
            let o = t[0] * 1.3;
            let d = (t[1] - t[0]) * (1.0 + k as f64 % 7.0);
            let brute = tris
                .iter()
                .filter_map(|tri| intersect(o, d, tri))
                .filter(|&h| h > 0.0 && h < 4.0)
                .min_by(f64::total_cmp);
            assert_eq!(bvh.nearest(o, d, 0.0, 4.0), brute, "ray {k}");
            assert_eq!(bvh.occludes(o, d, 0.0, 4.0), brute.is_some(), "ray {k}");
            hits += usize::from(brute.is_some());
        }
        assert!(hits > 50 && hits < 400, "{hits} of 400 rays hit");
    }

    #[test]
    fn a_ray_through_a_shared_edge_or_vertex_is_blocked() {
        // A unit square in z = 0 as two triangles; rays straight down through the diagonal
        // and through the shared corners.
        let (a, b, c, d) = (
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
        );
        let bvh = Bvh::new(vec![[a, b, c], [a, c, d]]);
        for k in 0..=100 {
            let s = f64::from(k) / 100.0;
            let o = DVec3::new(s, s, 1.0);
            assert!(bvh.occludes(o, -DVec3::Z, 0.0, 2.0), "diagonal at {s}");
        }
        assert!(!bvh.occludes(DVec3::new(1.5, 0.5, 1.0), -DVec3::Z, 0.0, 2.0));
        // The open interval: a hit exactly at an end does not count.
        assert!(!bvh.occludes(DVec3::new(0.5, 0.2, 1.0), -DVec3::Z, 0.0, 1.0));
        assert_eq!(
            bvh.nearest(DVec3::new(0.5, 0.2, 1.0), -DVec3::Z, 0.0, 2.0),
            Some(1.0)
        );
    }

    #[test]
    fn degenerate_input_builds_and_misses() {
        let p = DVec3::ONE;
        let same = vec![[p, p, p]; 100];
        let bvh = Bvh::new(same);
        assert!(!bvh.occludes(DVec3::ZERO, DVec3::ONE, 0.0, 10.0));
        assert!(Bvh::new(Vec::new())
            .nearest(DVec3::ZERO, DVec3::X, 0.0, 1.0)
            .is_none());
        let nan = vec![[DVec3::NAN, DVec3::X, DVec3::Y]];
        assert!(Bvh::new(nan).is_empty());
    }
}
