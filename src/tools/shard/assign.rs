//! Which shard does which unit: greedy longest-processing-time (LPT) on an estimated cost.
//!
//! Units are taken in decreasing estimated cost (ties: lower unit index first), and each
//! goes to the shard with the least estimated load so far (ties: lower shard index). The
//! result depends only on the costs and the shard count, so every task of an array computes
//! the same assignment without talking to the others, and every unit lands in exactly one
//! shard. Costs are integers, so the loads are exact and no rounding can differ between
//! machines.
//!
//! Two bounds hold for any costs: the largest load is at most the mean load plus
//! `(1 - 1/N)` times the largest unit (Graham's bound for list scheduling), and at most
//! `4/3 - 1/(3N)` times the best possible largest load (Graham's bound for LPT). Units of
//! equal cost (the frames of one camera path) are dealt round-robin: unit `i` goes to shard
//! `i mod N`.

use crate::scene::{sample_counts, Scene};
use crate::shading::Prepared;

/// The shard (0-based) of every unit, for `count` shards (at least 1).
pub fn assign(costs: &[u128], count: u32) -> Vec<u32> {
    let count = count.max(1) as usize;
    let mut order: Vec<usize> = (0..costs.len()).collect();
    order.sort_by(|&a, &b| costs[b].cmp(&costs[a]).then(a.cmp(&b)));
    let mut load = vec![0u128; count];
    let mut owner = vec![0u32; costs.len()];
    for unit in order {
        // The first shard of least load: min_by_key keeps the first of equal keys.
        let (shard, _) = load
            .iter()
            .enumerate()
            .min_by_key(|&(_, l)| *l)
            .expect("invariant: at least one shard");
        load[shard] = load[shard].saturating_add(costs[unit]);
        owner[unit] = shard as u32;
    }
    owner
}

/// The units of `shard` under `owners` ([`assign`]'s result), in increasing order.
pub fn units_of(owners: &[u32], shard: u32) -> Vec<usize> {
    owners
        .iter()
        .enumerate()
        .filter(|&(_, &o)| o == shard)
        .map(|(i, _)| i)
        .collect()
}

/// The estimated cost of rendering `scene`: triangles × pixels × samples, where samples are
/// the light samples a pixel sums (one per point or directional light, `samples` per rect or
/// tube light) times the MSAA count. A relative measure for balancing, not a time. A scene
/// whose meshes cannot be loaded counts as one triangle: it fails fast.
pub fn estimated_cost(scene: &Scene) -> u128 {
    // Counted from f32 meshes, the lighter resolution.
    let triangles = Prepared::drawn(scene, None).map_or(1, |p| p.triangle_count().max(1));
    let pixels = u128::from(scene.output.width) * u128::from(scene.output.height);
    let light_samples: u128 = sample_counts(&scene.lights)
        .iter()
        .map(|&n| u128::from(n))
        .sum();
    triangles as u128 * pixels.max(1) * light_samples.max(1) * u128::from(scene.output.msaa.max(1))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small deterministic generator (xorshift), so the tests need no dependency.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> u64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            self.0
        }
    }

    fn loads(costs: &[u128], owners: &[u32], count: u32) -> Vec<u128> {
        let mut l = vec![0u128; count as usize];
        for (c, &o) in costs.iter().zip(owners) {
            l[o as usize] += c;
        }
        l
    }

    /// The best largest load over every assignment, by brute force.
    fn optimum(costs: &[u128], count: u32) -> u128 {
        let n = costs.len() as u32;
        let mut best = u128::MAX;
        for code in 0..(count as u64).pow(n) {
            let mut l = vec![0u128; count as usize];
            let mut c = code;
            for cost in costs {
                l[(c % count as u64) as usize] += cost;
                c /= count as u64;
            }
            best = best.min(*l.iter().max().unwrap());
        }
        best
    }

    #[test]
    fn every_unit_lands_in_exactly_one_shard_for_every_count() {
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        for units in [0usize, 1, 5, 16, 17, 40, 101] {
            let costs: Vec<u128> = (0..units).map(|_| u128::from(rng.next() % 1000)).collect();
            for count in 1..=17 {
                let owners = assign(&costs, count);
                assert_eq!(owners.len(), units);
                let mut seen = vec![0; units];
                for shard in 0..count {
                    for u in units_of(&owners, shard) {
                        seen[u] += 1;
                    }
                }
                assert!(
                    seen.iter().all(|&s| s == 1),
                    "{units} units, {count} shards"
                );
                assert!(owners.iter().all(|&o| o < count));
                // The same inputs give the same assignment.
                assert_eq!(assign(&costs, count), owners);
            }
        }
    }

    #[test]
    fn loads_are_within_grahams_bound_of_the_mean() {
        let mut rng = Rng(12345);
        for count in 1..=17u32 {
            for _ in 0..20 {
                let units = (rng.next() % 60) as usize;
                // Costs over four decades, as a study's points are.
                let costs: Vec<u128> = (0..units)
                    .map(|_| 10u128.pow((rng.next() % 4) as u32) * u128::from(1 + rng.next() % 9))
                    .collect();
                let owners = assign(&costs, count);
                let l = loads(&costs, &owners, count);
                let total: u128 = costs.iter().sum();
                let largest = costs.iter().copied().max().unwrap_or(0);
                let max = *l.iter().max().unwrap();
                // max <= total/N + (1 - 1/N) largest, multiplied through by N.
                assert!(
                    max * u128::from(count) <= total + largest * u128::from(count - 1),
                    "N={count}: max load {max}, total {total}, largest unit {largest}"
                );
            }
        }
    }

    #[test]
    fn lpt_is_within_four_thirds_of_the_optimum() {
        let mut rng = Rng(777);
        for count in 2..=3u32 {
            for _ in 0..40 {
                let units = 3 + (rng.next() % 6) as usize;
                let costs: Vec<u128> = (0..units)
                    .map(|_| u128::from(1 + rng.next() % 50))
                    .collect();
                let max = *loads(&costs, &assign(&costs, count), count)
                    .iter()
                    .max()
                    .unwrap();
                let opt = optimum(&costs, count);
                // max <= (4/3 - 1/(3N)) opt, multiplied through by 3N.
                assert!(
                    max * 3 * u128::from(count) <= opt * (4 * u128::from(count) - 1),
                    "{costs:?} on {count}: LPT {max}, optimum {opt}"
                );
            }
        }
    }

    #[test]
    fn equal_costs_are_dealt_round_robin_and_ties_go_to_the_lower_index() {
        for count in 1..=17u32 {
            let owners = assign(&[7; 50], count);
            for (i, &o) in owners.iter().enumerate() {
                assert_eq!(o, i as u32 % count);
            }
        }
        // Largest first: 9 to shard 0, 5 to shard 1, then 4 and 4 to shard 1 (load 5 < 9,
        // then 9 = 9: the lower index).
        assert_eq!(assign(&[4, 9, 4, 5], 2), [1, 0, 0, 1]);
    }

    #[test]
    fn the_cost_grows_with_triangles_pixels_and_samples() {
        let base = Scene::default_scene();
        let c = estimated_cost(&base);
        let mut finer = base.clone();
        for o in &mut finer.objects {
            o.subdivisions *= 2;
        }
        assert!(estimated_cost(&finer) > c);
        let mut bigger = base.clone();
        bigger.output.width *= 2;
        assert_eq!(estimated_cost(&bigger), 2 * c);
        let mut msaa = base.clone();
        msaa.output.msaa = 4;
        assert_eq!(estimated_cost(&msaa), 4 * c);
    }
}
