//! `sheen soak`: one `Renderer`, many renders of one of the loops people write
//! ([`Pattern`]: one scene, a set of variants that stays kept, more variants than are kept,
//! textured and layered variants, all of them mixed from four threads), and, block by
//! block, what a long run must keep flat: the renderer's holdings
//! ([`crate::Renderer::stats`]: resident memory, the device's live Vulkan objects and
//! allocator bytes, the kept scenes and pipelines, the pipelines built), the time per
//! render, and the bytes of one probe scene rendered again at every block.
//!
//! [`SoakReport::check`] judges a run, and can fail on each thing it looks for: a probe
//! that changed, kept scenes beyond their bounds, a count of live objects that grew after
//! the warm-up, pipelines built again where every scene stays kept, memory grown by more
//! than 1 MiB per 100,000 renders after the warm-up, and anything but the kept pipelines
//! alive once the kept scenes are let go.
//!
//! Memory is judged in two figures. Resident memory counts the freed heap that glibc keeps
//! mapped for reuse, which under sheen's heap policy (`gpu::host`) is every page the heap
//! ever reached; where allocations of many sizes come and go for good (a pattern that lets
//! scenes and pipelines go, and builds them again), fragmentation raises that high-water
//! mark slowly with no allocation outliving its use. The heap in use (`mallinfo2`) has no
//! such share: what accumulates shows in it. So a pattern that keeps every scene is judged
//! on both, resident memory and heap from the steady block to the last; a pattern that
//! evicts, on the heap's highest figure over the second half of the steady blocks against
//! the first (its figures move with which scenes are kept), with resident memory reported
//! beside it. Under the validation layer an evicting pattern's memory is not judged at
//! all: the layer's own state grows with every object made and destroyed (about 5 KiB a
//! render of the `evicted` pattern here, where the same run without it holds the heap
//! flat), so only the counts, the probes and what outlives the run are.

#![forbid(unsafe_code)]

use crate::bench::median;
use crate::gpu::LiveObjects;
use crate::image::Image;
use crate::render::RendererStats;
use crate::{Error, Renderer, Result};
use serde::Serialize;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::Instant;

pub use super::soak_scenes::{Pattern, SoakFiles};

/// How much the allocator's bytes may grow from the warm-up: a scene prepared again (two
/// threads rendering the same kind at once, the copy that was kept let go) lands at other
/// offsets, so its padding differs by a few bytes; growth is what must not happen.
const ALLOCATOR_GROWTH: u64 = 1 << 20;

/// How far a count of an evicting pattern may rise above its highest over the first half of
/// the steady blocks (and at least 2%): which scenes are kept when a block ends, and so
/// which objects are alive, moves with the threads' order by a scene or two. A leak adds up
/// block after block and passes it.
const COUNT_JITTER: i64 = 2;

/// How much memory may grow after the warm-up, KiB per 100,000 renders: the target of
/// docs/reliability.md.
pub const RESIDENT_GROWTH_KIB: u64 = 1024;

/// What a run of fewer than 100,000 judged renders may grow by, KiB: glibc grows a heap a
/// mebibyte at a time, so a short run may meet one such step without any growth per render.
pub const SHORT_RUN_GROWTH_KIB: u64 = 2048;

/// How long and how wide a soak run is.
#[derive(Clone, Debug)]
pub struct SoakOptions {
    /// The loop rendered.
    pub pattern: Pattern,
    /// Renders in all.
    pub renders: u64,
    /// Threads rendering at once, sharing the one renderer (`None`: the pattern's own).
    pub threads: Option<usize>,
    /// Renders per block; the figures are taken between blocks.
    pub block: u64,
    /// Renders before the steady state that later blocks are judged against (`None`:
    /// [`SoakOptions::default_warmup`]).
    pub warmup: Option<u64>,
}

impl SoakOptions {
    /// Two of the pattern's cycles or a tenth of the run, whichever is longer: by then
    /// every variant was rendered twice, and the malloc arenas of the threads and the
    /// driver's first-frame storage have reached their size.
    pub fn default_warmup(&self) -> u64 {
        (2 * self.pattern.cycle()).max(self.renders / 10)
    }
}

/// The figures taken after one block.
#[derive(Clone, Debug, Serialize)]
pub struct SoakBlock {
    /// Renders done so far.
    pub renders: u64,
    /// What the renderer holds after the block.
    pub stats: RendererStats,
    /// The median time of one render in this block, ms.
    pub median_ms: f64,
    /// Whether the probe scene's bytes equal those of the first probe.
    pub probe_identical: bool,
}

/// A whole run.
#[derive(Clone, Debug, Serialize)]
pub struct SoakReport {
    /// The device that rendered.
    pub device: String,
    /// The loop rendered.
    #[serde(serialize_with = "pattern_name")]
    pub pattern: Pattern,
    /// Threads that rendered.
    pub threads: usize,
    /// Renders before the steady state.
    pub warmup: u64,
    /// Whether the renderer ran under the Vulkan validation layer.
    pub validated: bool,
    /// One entry per block.
    pub blocks: Vec<SoakBlock>,
    /// The renderer's bounds on kept scenes: how many, and their bytes.
    pub kept_scene_bounds: (usize, u64),
    /// The device's live objects at the end, once the kept scenes were let go (`None`
    /// for the CPU backends).
    pub released: Option<LiveObjects>,
}

fn pattern_name<S: serde::Serializer>(p: &Pattern, s: S) -> std::result::Result<S::Ok, S::Error> {
    s.serialize_str(p.name())
}

/// The figures an evicting pattern's blocks are compared on, by name: the kept scenes and
/// pipelines and every count of live objects.
fn figures(s: &RendererStats) -> Vec<(&'static str, i64)> {
    let mut f = vec![("kept scenes", s.kept_scenes as i64)];
    if let Some(k) = s.kept_pipelines {
        f.push(("kept pipelines", k as i64));
    }
    if let Some(l) = s.live {
        f.extend(counts(&l));
    }
    f
}

/// One memory figure of a block, KiB.
type Memory = fn(&RendererStats) -> Option<u64>;

/// The live counts that must not grow, by name: every kind of object, pipelines included
/// (the kept ones and those kept scenes hold), the idle one-off command buffers left out of
/// the pools and fences (as many as threads uploaded at once, at most 4).
fn counts(l: &LiveObjects) -> [(&'static str, i64); 10] {
    [
        ("buffers", l.buffers),
        ("images", l.images),
        ("image views", l.image_views),
        ("pipelines", l.pipelines),
        ("shader modules", l.shader_modules),
        ("descriptor pools", l.descriptor_pools),
        ("command pools", l.command_pools - l.idle_commands),
        ("fences", l.fences - l.idle_commands),
        ("query pools", l.query_pools),
        ("samplers", l.samplers),
    ]
}

impl SoakReport {
    /// The block the run is judged from: the first at or after the warm-up (the last, in
    /// a run no longer than it).
    pub fn steady(&self) -> Option<&SoakBlock> {
        self.blocks
            .iter()
            .find(|b| b.renders >= self.warmup)
            .or(self.blocks.last())
    }

    /// Judges the run; the first failure otherwise:
    /// - every probe identical;
    /// - the kept scenes within their bounds after every block;
    /// - after the warm-up, no count of live objects, kept scenes or kept pipelines above
    ///   where it was: for a pattern that keeps every scene, the same counts and kept
    ///   scenes after every block as at the steady block and no pipeline built again; for
    ///   one that evicts by design, where the counts move with the threads' order, none of
    ///   them higher over the second half of the steady blocks than over the first half,
    ///   beyond a jitter of 2% (at least 2);
    /// - the allocator's bytes grown by less than 1 MiB, and memory by at most
    ///   [`RESIDENT_GROWTH_KIB`] per 100,000 renders ([`SHORT_RUN_GROWTH_KIB`] in a run of
    ///   fewer): resident memory
    ///   and the heap in use for a pattern that keeps every scene, the heap's highest
    ///   figure for one that evicts (see the module's docs);
    /// - once the kept scenes are let go at the end, nothing alive on the device but the
    ///   kept pipelines: nothing outside the two bounded caches outlived its render.
    pub fn check(&self) -> std::result::Result<(), String> {
        let last = self.blocks.last().ok_or("no block was rendered")?;
        let steady = self.steady().ok_or("no block was rendered")?;
        let (max_scenes, max_bytes) = self.kept_scene_bounds;
        for b in &self.blocks {
            if !b.probe_identical {
                return Err(format!(
                    "after {} renders the probe's bytes changed",
                    b.renders
                ));
            }
            let s = &b.stats;
            if s.kept_scenes > max_scenes || s.kept_scene_bytes > max_bytes {
                return Err(format!(
                    "after {} renders {} scenes of {} bytes are kept, beyond the bounds of {max_scenes} and {max_bytes}",
                    b.renders, s.kept_scenes, s.kept_scene_bytes
                ));
            }
        }
        let after: Vec<&SoakBlock> = self
            .blocks
            .iter()
            .filter(|b| b.renders >= steady.renders)
            .collect();
        if self.pattern.evicts() {
            self.check_within(&after)?;
        } else {
            self.check_same(steady, &after)?;
        }
        let span = last.renders - steady.renders;
        let allowed = if span < 100_000 {
            SHORT_RUN_GROWTH_KIB
        } else {
            RESIDENT_GROWTH_KIB * span / 100_000
        };
        let memory: [(&str, Memory); 2] = [
            ("resident memory", |s| s.resident_kib),
            ("the heap in use", |s| s.heap_kib),
        ];
        for (name, figure) in memory {
            let grown = if self.pattern.evicts() {
                if name == "resident memory" || self.validated {
                    continue;
                }
                let (first, second) = after.split_at(after.len().div_ceil(2));
                let high = |b: &[&SoakBlock]| b.iter().filter_map(|b| figure(&b.stats)).max();
                match (high(first), high(second)) {
                    (Some(a), Some(b)) => b.saturating_sub(a),
                    _ => 0,
                }
            } else {
                match (figure(&last.stats), figure(&steady.stats)) {
                    (Some(now), Some(then)) => now.saturating_sub(then),
                    _ => 0,
                }
            };
            if grown > allowed {
                return Err(format!(
                    "{name} grew by {:.1} MiB from {} to {} renders, beyond the {:.1} MiB allowed ({:.1} KiB a render)",
                    grown as f64 / 1024.0,
                    steady.renders,
                    last.renders,
                    allowed as f64 / 1024.0,
                    grown as f64 / span.max(1) as f64
                ));
            }
        }
        if let (Some(live), Some(kept)) = (self.released, last.stats.kept_pipelines) {
            let alive: Vec<String> = counts(&live)
                .into_iter()
                .filter(|&(name, n)| n != 0 && name != "pipelines")
                .map(|(name, n)| format!("{n} {name}"))
                .collect();
            if !alive.is_empty() || live.pipelines != kept as i64 {
                return Err(format!(
                    "with the kept scenes let go, {live:?} are alive; only the {kept} kept pipelines should be"
                ));
            }
        }
        Ok(())
    }

    /// A pattern whose every scene stays kept: the same counts after every steady block.
    fn check_same(
        &self,
        steady: &SoakBlock,
        after: &[&SoakBlock],
    ) -> std::result::Result<(), String> {
        let s = &steady.stats;
        for b in after {
            let t = &b.stats;
            if (t.kept_scenes, t.kept_scene_bytes) != (s.kept_scenes, s.kept_scene_bytes) {
                return Err(format!(
                    "after {} renders {} scenes ({} bytes) are kept, after {} there were {} ({} bytes)",
                    b.renders, t.kept_scenes, t.kept_scene_bytes, steady.renders, s.kept_scenes, s.kept_scene_bytes
                ));
            }
            if t.pipelines_built != s.pipelines_built || t.kept_pipelines != s.kept_pipelines {
                return Err(format!(
                    "after {} renders {:?} pipelines were built and {:?} are kept, after {} {:?} and {:?}: a pipeline was built again",
                    b.renders, t.pipelines_built, t.kept_pipelines, steady.renders, s.pipelines_built, s.kept_pipelines
                ));
            }
            let (Some(live), Some(then)) = (t.live, s.live) else {
                continue;
            };
            if counts(&live) != counts(&then) {
                return Err(format!(
                    "after {} renders the live objects are {live:?}, after {} they were {then:?}",
                    b.renders, steady.renders
                ));
            }
            allocator_flat(b, &live, steady, &then)?;
        }
        Ok(())
    }

    /// A pattern that evicts: no count higher over the second half of the steady blocks
    /// than over the first.
    fn check_within(&self, after: &[&SoakBlock]) -> std::result::Result<(), String> {
        let (first, second) = after.split_at(after.len().div_ceil(2));
        let high = |blocks: &[&SoakBlock], name: &str| {
            blocks
                .iter()
                .flat_map(|b| figures(&b.stats))
                .filter(|(n, _)| *n == name)
                .map(|(_, v)| v)
                .max()
        };
        let names = after.first().map(|b| figures(&b.stats)).unwrap_or_default();
        for (name, _) in names {
            if let (Some(before), Some(later)) = (high(first, name), high(second, name)) {
                if later > before + COUNT_JITTER.max(before / 50) {
                    return Err(format!(
                        "{name} alive rose to {later} after {} renders, above the {before} of the blocks before and their jitter",
                        second.last().map_or(0, |b| b.renders)
                    ));
                }
            }
        }
        if let (Some(a), Some(b)) = (first.first(), second.last()) {
            if let (Some(then), Some(now)) = (a.stats.live, b.stats.live) {
                allocator_flat(b, &now, a, &then)?;
            }
        }
        Ok(())
    }

    /// Resident memory after the last block against after the steady one, KiB.
    pub fn resident_growth_kib(&self) -> Option<i64> {
        let first = self.steady()?.stats.resident_kib?;
        let last = self.blocks.last()?.stats.resident_kib?;
        Some(last as i64 - first as i64)
    }
}

/// The allocator's bytes at `b` grown by less than [`ALLOCATOR_GROWTH`] from `s`.
fn allocator_flat(
    b: &SoakBlock,
    live: &LiveObjects,
    s: &SoakBlock,
    then: &LiveObjects,
) -> std::result::Result<(), String> {
    let grown = |now: u64, then: u64| now.saturating_sub(then) >= ALLOCATOR_GROWTH;
    if grown(live.allocated_bytes, then.allocated_bytes)
        || grown(live.device_memory_bytes, then.device_memory_bytes)
    {
        return Err(format!(
            "after {} renders the allocator holds {} bytes and has handed out {}, after {} it held {} and had handed out {}: 1 MiB or more of growth",
            b.renders,
            live.device_memory_bytes,
            live.allocated_bytes,
            s.renders,
            then.device_memory_bytes,
            then.allocated_bytes
        ));
    }
    Ok(())
}

/// Runs the soak on `renderer`, handing each block's figures to `on_block` as they are
/// taken.
pub fn run(
    renderer: &Renderer,
    o: &SoakOptions,
    mut on_block: impl FnMut(&SoakBlock),
) -> Result<SoakReport> {
    let threads = o.threads.unwrap_or(o.pattern.threads());
    if o.renders == 0 || o.block == 0 || threads == 0 {
        return Err(Error::Usage(
            "soak: --renders, --block and --threads must all be at least 1".into(),
        ));
    }
    let files = SoakFiles::new()?;
    let pattern = o.pattern;
    let (probe_scene, probe_format) = pattern.probe(&files);
    let probe = renderer.render(&probe_scene, probe_format)?.image;
    let next = AtomicU64::new(0);
    let mut blocks = Vec::new();
    let mut done = 0;
    while done < o.renders {
        let end = (done + o.block).min(o.renders);
        let times = Mutex::new(Vec::new());
        let failure = Mutex::new(None);
        std::thread::scope(|s| {
            for _ in 0..threads {
                s.spawn(|| loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    if i >= end {
                        break;
                    }
                    let (scene, format) = pattern.variant(i, &files);
                    let t = Instant::now();
                    match renderer.render(&scene, format) {
                        Ok(_) => lock(&times).push(t.elapsed().as_secs_f64() * 1e3),
                        Err(e) => {
                            lock(&failure).get_or_insert(e);
                            next.store(u64::MAX / 2, Ordering::Relaxed);
                            break;
                        }
                    }
                });
            }
        });
        if let Some(e) = lock(&failure).take() {
            return Err(e);
        }
        next.store(end, Ordering::Relaxed);
        done = end;
        let again: Image = renderer.render(&probe_scene, probe_format)?.image;
        let block = SoakBlock {
            renders: done,
            stats: renderer.stats(),
            median_ms: median(std::mem::take(&mut *lock(&times))),
            probe_identical: again == probe,
        };
        on_block(&block);
        blocks.push(block);
    }
    renderer.forget_kept_scenes();
    Ok(SoakReport {
        device: renderer.device_name(),
        pattern,
        threads,
        warmup: o.warmup.unwrap_or(o.default_warmup()),
        validated: renderer.options().validation_enabled(),
        blocks,
        kept_scene_bounds: renderer.kept_scene_bounds(),
        released: renderer.gpu().map(|g| g.live_objects()),
    })
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn live(buffers: i64, pipelines: i64) -> LiveObjects {
        LiveObjects {
            buffers,
            pipelines,
            allocated_bytes: 4096,
            ..LiveObjects::default()
        }
    }

    fn stats(resident: u64, live: LiveObjects, kept: usize, built: u64) -> RendererStats {
        RendererStats {
            kept_scenes: 3,
            kept_scene_bytes: 3000,
            kept_pipelines: Some(kept),
            pipelines_built: Some(built),
            live: Some(live),
            resident_kib: Some(resident),
            heap_kib: Some(resident / 2),
            hides_uniform_branches: Some(true),
        }
    }

    fn block(renders: u64, stats: RendererStats) -> SoakBlock {
        SoakBlock {
            renders,
            stats,
            median_ms: 1.0,
            probe_identical: true,
        }
    }

    fn report(pattern: Pattern, blocks: Vec<SoakBlock>) -> SoakReport {
        SoakReport {
            device: "d".into(),
            pattern,
            threads: 1,
            warmup: 100,
            validated: false,
            blocks,
            kept_scene_bounds: (100, 1 << 20),
            released: Some(live(0, 2)),
        }
    }

    /// Blocks of 100 renders from 0 to `n` hundred, each made by `f(k)`.
    fn blocks(n: u64, f: impl Fn(u64) -> RendererStats) -> Vec<SoakBlock> {
        (1..=n).map(|k| block(100 * k, f(k))).collect()
    }

    #[test]
    fn a_flat_run_passes_and_each_kind_of_growth_fails_it() {
        let flat = |_| stats(50_000, live(5, 2), 2, 7);
        assert_eq!(report(Pattern::Kept, blocks(6, flat)).check(), Ok(()));
        // Before the warm-up (100 renders) anything may climb.
        let warming = |k: u64| stats(40_000 + 5_000 * (k == 1) as u64, live(5, 2), 2, 7);
        assert_eq!(report(Pattern::Kept, blocks(6, warming)).check(), Ok(()));

        let mut probe = report(Pattern::Kept, blocks(6, flat));
        probe.blocks[3].probe_identical = false;
        let e = probe.check().unwrap_err();
        assert!(e.contains("after 400 renders the probe"), "{e}");

        // Over 500 renders, 2 KiB a render (1000 KiB) is within the 2 MiB a short run may
        // grow by, 5 KiB a render is not.
        let slow = |k: u64| stats(50_000 + 200 * k, live(5, 2), 2, 7);
        assert_eq!(report(Pattern::Kept, blocks(6, slow)).check(), Ok(()));
        let fast = |k: u64| stats(50_000 + 500 * k, live(5, 2), 2, 7);
        let e = report(Pattern::Kept, blocks(6, fast)).check().unwrap_err();
        assert!(
            e.contains("resident memory grew by 2.4 MiB from 100 to 600"),
            "{e}"
        );
        let heap = |k: u64| RendererStats {
            heap_kib: Some(20_000 + 500 * k),
            ..stats(50_000, live(5, 2), 2, 7)
        };
        let e = report(Pattern::Kept, blocks(6, heap)).check().unwrap_err();
        assert!(e.contains("the heap in use grew by 2.4 MiB"), "{e}");

        let leak = |k: u64| stats(50_000, live(5 + (k == 6) as i64, 2), 2, 7);
        let e = report(Pattern::Kept, blocks(6, leak)).check().unwrap_err();
        assert!(e.contains("after 600 renders the live objects"), "{e}");

        let rebuilt = |k: u64| stats(50_000, live(5, 2), 2, 7 + k / 4);
        let e = report(Pattern::Kept, blocks(6, rebuilt))
            .check()
            .unwrap_err();
        assert!(e.contains("a pipeline was built again"), "{e}");

        let mut released = report(Pattern::Kept, blocks(6, flat));
        released.released = Some(LiveObjects {
            images: 1,
            ..live(0, 2)
        });
        let e = released.check().unwrap_err();
        assert!(e.contains("with the kept scenes let go"), "{e}");

        let mut beyond = report(Pattern::Kept, blocks(2, flat));
        beyond.blocks[1].stats.kept_scenes = 101;
        let e = beyond.check().unwrap_err();
        assert!(e.contains("beyond the bounds"), "{e}");

        let grown = |k: u64| {
            let mut l = live(5, 2);
            l.allocated_bytes += (k == 6) as u64 * (1 << 20);
            stats(50_000, l, 2, 7)
        };
        let e = report(Pattern::Kept, blocks(6, grown)).check().unwrap_err();
        assert!(e.contains("1 MiB or more of growth"), "{e}");
    }

    #[test]
    fn an_evicting_run_may_move_within_its_counts_but_not_rise_above_them() {
        // Scenes and pipelines come and go with the threads' order: counts that move
        // within what they reached pass, and pipelines built again are the design.
        let moving = |k: u64| {
            stats(
                50_000,
                live(5 + (k % 2) as i64, 3 - (k % 2) as i64),
                2,
                10 * k,
            )
        };
        assert_eq!(report(Pattern::Evicted, blocks(8, moving)).check(), Ok(()));
        assert!(
            report(Pattern::Kept, blocks(8, moving)).check().is_err(),
            "a pattern that keeps every scene holds every count exactly"
        );
        let rising = |k: u64| stats(50_000, live(5 + k as i64, 2), 2, 10 * k);
        let e = report(Pattern::Evicted, blocks(8, rising))
            .check()
            .unwrap_err();
        assert!(
            e.contains("buffers alive rose to 13 after 800 renders, above the 9"),
            "{e}"
        );
        // A scene or two more alive when a block ends is the threads' order: within 2%.
        let jitter = |extra: i64| {
            move |k: u64| stats(50_000, live(100 + extra * (k > 4) as i64, 2), 2, 10 * k)
        };
        assert_eq!(
            report(Pattern::Evicted, blocks(8, jitter(2))).check(),
            Ok(())
        );
        assert!(report(Pattern::Evicted, blocks(8, jitter(3)))
            .check()
            .is_err());
        // Resident memory alone rising (fragmentation) is reported, not judged; the heap
        // rising is growth.
        let fragmenting = |k: u64| RendererStats {
            heap_kib: Some(25_000),
            ..stats(50_000 + 1_000 * k, live(5, 2), 2, 10 * k)
        };
        assert_eq!(
            report(Pattern::Evicted, blocks(8, fragmenting)).check(),
            Ok(())
        );
        let growing = |k: u64| stats(50_000 + 2_000 * k, live(5, 2), 2, 10 * k);
        let e = report(Pattern::Evicted, blocks(8, growing))
            .check()
            .unwrap_err();
        assert!(e.contains("the heap in use grew by 3.9 MiB"), "{e}");
        // Under the validation layer, whose own state grows with every object made, an
        // evicting pattern's memory is not judged; its counts still are.
        let mut validated = report(Pattern::Evicted, blocks(8, growing));
        validated.validated = true;
        assert_eq!(validated.check(), Ok(()));
        let mut counted = report(Pattern::Evicted, blocks(8, rising));
        counted.validated = true;
        assert!(counted.check().is_err());
    }

    #[test]
    fn the_warmup_is_two_cycles_or_a_tenth_of_the_run() {
        let o = |pattern, renders| SoakOptions {
            pattern,
            renders,
            threads: None,
            block: 1000,
            warmup: None,
        };
        assert_eq!(o(Pattern::Kept, 1000).default_warmup(), 120);
        assert_eq!(o(Pattern::Kept, 1_000_000).default_warmup(), 100_000);
        assert_eq!(o(Pattern::Mixed, 1000).default_warmup(), 1200);
        let r = report(Pattern::Kept, blocks(3, |_| stats(1, live(1, 1), 1, 1)));
        assert_eq!(r.steady().unwrap().renders, 100);
        let short = SoakReport {
            warmup: 10_000,
            ..r
        };
        assert_eq!(short.steady().unwrap().renders, 300, "the last block");
    }
}
