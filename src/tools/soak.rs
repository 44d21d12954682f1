//! `sheen soak`: one `Renderer`, many renders of varied scenes from several threads, and,
//! block by block, what a long run must keep flat: resident memory, the device's live
//! Vulkan objects and allocator bytes, the kept pipelines, the time per render, and the
//! bytes of one probe scene rendered again at every block.
//!
//! The scenes vary in size, technique, lights, MSAA, output format and layers, in a fixed
//! cycle of 108 kinds ([`variant`]) that needs more distinct pipelines than the renderer
//! keeps, so the kept pipelines' bound is exercised too. The renderer keeps every kind
//! prepared ([`crate::Renderer::kept_scenes`]), so after the first cycle a render creates
//! nothing on the device; a renderer made with `keep_scenes: Some(0)` prepares every
//! render afresh instead, which exercises creation and destruction on every render.
//! [`SoakReport::check`] judges a run: every probe identical, and after every block the
//! same live objects and kept scenes as after the first (without kept scenes, the pipelines
//! alive being exactly the kept ones). Resident memory is reported, and judged by the
//! caller: the driver's own allocations are in it (see docs/reliability.md).

#![forbid(unsafe_code)]

use crate::bench::median;
use crate::gpu::host::resident_kib;
use crate::gpu::LiveObjects;
use crate::image::{Format, Image};
use crate::{Error, Renderer, Result, Scene};
use serde::Serialize;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// How much the allocator's bytes may grow from the steady state: a scene prepared again
/// (two threads rendering the same kind at once, the copy that was kept let go) lands at
/// other offsets, so its padding differs by a few bytes; growth is what must not happen.
const ALLOCATOR_GROWTH: u64 = 1 << 20;

/// How long and how wide a soak run is.
#[derive(Clone, Debug)]
pub struct SoakOptions {
    /// Renders in all.
    pub renders: u64,
    /// Threads rendering at once, sharing the one renderer.
    pub threads: usize,
    /// Renders per block; the figures are taken between blocks.
    pub block: u64,
}

/// The figures taken after one block.
#[derive(Clone, Debug, Serialize)]
pub struct SoakBlock {
    /// Renders done so far.
    pub renders: u64,
    /// The process's resident memory, KiB (`None` where `/proc` is not there).
    pub resident_kib: Option<u64>,
    /// The device's live objects and allocator bytes (`None` for the CPU backends).
    pub live: Option<LiveObjects>,
    /// Pipelines kept for later renders.
    pub kept_pipelines: Option<usize>,
    /// Scenes kept prepared for their next render, and the bytes they hold.
    pub kept_scenes: Option<(usize, u64)>,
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
    /// Threads that rendered.
    pub threads: usize,
    /// One entry per block.
    pub blocks: Vec<SoakBlock>,
    /// The renderer's bounds on kept scenes: how many, and their bytes.
    pub kept_scene_bounds: (usize, u64),
    /// The device's live objects at the end, once the kept scenes were let go (`None`
    /// for the CPU backends).
    pub released: Option<LiveObjects>,
}

impl SoakReport {
    /// Judges the run; the first failure otherwise:
    /// - every probe identical;
    /// - the kept scenes within their bounds after every block;
    /// - from the first block by which every kind of the cycle was rendered (the steady
    ///   state; the last block if the run is shorter), the same kept scenes and the same
    ///   live objects other than pipelines after every block, and the allocator's bytes
    ///   grown by less than 1 MiB; where no scene is kept, the live pipelines exactly the
    ///   kept ones;
    /// - once the kept scenes are let go at the end, nothing alive on the device but the
    ///   kept pipelines: nothing outside the two bounded caches outlived its render.
    ///
    /// Pipelines alive beside the kept ones, held by kept scenes, are not compared block to
    /// block: which pipeline a scene holds depends on which kept pipeline it found, and so
    /// on the threads' order.
    pub fn check(&self) -> std::result::Result<(), String> {
        let last = self.blocks.last().ok_or("no block was rendered")?;
        let steady = self
            .blocks
            .iter()
            .find(|b| b.renders >= CYCLE)
            .unwrap_or(last);
        let (max_scenes, max_bytes) = self.kept_scene_bounds;
        // What must hold steady: the counts without the pipelines (compared apart), the
        // allocator's bytes (compared within a bound) and the idle one-off command buffers
        // (as many as threads uploaded at once, at most 4).
        let bare = |l: LiveObjects| LiveObjects {
            pipelines: 0,
            allocated_bytes: 0,
            device_memory_bytes: 0,
            command_pools: l.command_pools - l.idle_commands,
            fences: l.fences - l.idle_commands,
            idle_commands: 0,
            ..l
        };
        for b in &self.blocks {
            if !b.probe_identical {
                return Err(format!(
                    "after {} renders the probe's bytes changed",
                    b.renders
                ));
            }
            if let Some((n, bytes)) = b.kept_scenes {
                if n > max_scenes || bytes > max_bytes {
                    return Err(format!(
                        "after {} renders {n} scenes of {bytes} bytes are kept, beyond the bounds of {max_scenes} and {max_bytes}",
                        b.renders
                    ));
                }
            }
            if b.renders < steady.renders {
                continue;
            }
            if b.kept_scenes != steady.kept_scenes {
                return Err(format!(
                    "after {} renders {:?} scenes (and bytes) are kept, after {} there were {:?}",
                    b.renders, b.kept_scenes, steady.renders, steady.kept_scenes
                ));
            }
            let Some(live) = b.live else { continue };
            let none_kept = b.kept_scenes.is_none_or(|(n, _)| n == 0);
            if let (Some(kept), true) = (b.kept_pipelines, none_kept) {
                if live.pipelines != kept as i64 {
                    return Err(format!(
                        "after {} renders {} pipelines are alive but {kept} are kept",
                        b.renders, live.pipelines
                    ));
                }
            }
            if Some(bare(live)) != steady.live.map(bare) {
                return Err(format!(
                    "after {} renders the live objects are {live:?}, after {} they were {:?}",
                    b.renders, steady.renders, steady.live
                ));
            }
            if let Some(s) = steady.live {
                let grown = |now: u64, then: u64| now.saturating_sub(then) >= ALLOCATOR_GROWTH;
                if grown(live.allocated_bytes, s.allocated_bytes)
                    || grown(live.device_memory_bytes, s.device_memory_bytes)
                {
                    return Err(format!(
                        "after {} renders the allocator holds {} bytes and has handed out {}, after {} it held {} and had handed out {}: 1 MiB or more of growth",
                        b.renders,
                        live.device_memory_bytes,
                        live.allocated_bytes,
                        steady.renders,
                        s.device_memory_bytes,
                        s.allocated_bytes
                    ));
                }
            }
        }
        if let (Some(live), Some(kept)) = (self.released, last.kept_pipelines) {
            if bare(live)
                != (LiveObjects {
                    device_memory_bytes: 0,
                    ..LiveObjects::default()
                })
                || live.pipelines != kept as i64
            {
                return Err(format!(
                    "with the kept scenes let go, {live:?} are alive; only the {kept} kept pipelines should be"
                ));
            }
        }
        Ok(())
    }

    /// Resident memory after the last block against after the first, KiB.
    pub fn resident_growth_kib(&self) -> Option<i64> {
        let first = self.blocks.first()?.resident_kib?;
        let last = self.blocks.last()?.resident_kib?;
        Some(last as i64 - first as i64)
    }
}

/// Kinds of scene in the soak's cycle: [`variant`] `i` and `i + CYCLE` are the same scene.
pub const CYCLE: u64 = 108;

/// Scene `i` of the cycle, with the format to render it for: three sizes, the three
/// techniques, one to three lights (point, directional, rect), MSAA 1 or 4, PNG or EXR,
/// the depth and object-id layers on every fifth of the cycle and the normal layer on
/// another fifth.
pub fn variant(i: u64) -> (Scene, Format) {
    let i = i % CYCLE;
    let (w, h) = [(32, 24), (64, 40), (48, 48)][(i % 3) as usize];
    let shading = ["flat", "gouraud", "phong"][(i / 3 % 3) as usize];
    let msaa = [1, 4][(i / 9 % 2) as usize];
    let format = [Format::Png, Format::Exr][(i / 18 % 2) as usize];
    let lights = 1 + (i / 36 % 3);
    let layers = match i % 5 {
        0 => r#"["depth", "object_id"]"#,
        2 => r#"["normal"]"#,
        _ => "[]",
    };
    let mut text = format!(
        "[output]\nwidth = {w}\nheight = {h}\nmsaa = {msaa}\nlayers = {layers}\n\
         [[object]]\nmesh = \"sphere\"\nsubdivisions = 10\nshading = \"{shading}\"\ntranslate = [-0.8, 0.0, 0.0]\n\
         [[object]]\nmesh = \"torus\"\nsubdivisions = 10\nshading = \"{shading}\"\ntranslate = [0.9, 0.0, 0.0]\nrotate_degrees = [60.0, 0.0, 0.0]\n"
    );
    let kinds = [
        "type = \"point\"\nposition = [2.0, 3.0, 4.0]\nattenuation = [1.0, 0.0, 0.02]",
        "type = \"directional\"\ndirection = [-1.0, -0.5, -1.0]\nintensity = [0.3, 0.3, 0.3]",
        "type = \"rect\"\ncenter = [0.0, 3.0, 2.0]\nsamples = 4\nintensity = [0.4, 0.4, 0.4]",
    ];
    for kind in kinds.iter().take(lights as usize) {
        text += &format!("[[light]]\n{kind}\n");
    }
    let scene = Scene::from_toml(&text, None).expect("invariant: the soak scenes are valid");
    (scene, format)
}

/// Runs the soak on `renderer`, handing each block's figures to `on_block` as they are
/// taken.
pub fn run(
    renderer: &Renderer,
    o: &SoakOptions,
    mut on_block: impl FnMut(&SoakBlock),
) -> Result<SoakReport> {
    if o.renders == 0 || o.block == 0 || o.threads == 0 {
        return Err(Error::Usage(
            "soak: --renders, --block and --threads must all be at least 1".into(),
        ));
    }
    let (probe_scene, probe_format) = variant(1);
    let probe = renderer.render(&probe_scene, probe_format)?.image;
    let next = AtomicU64::new(0);
    let mut blocks = Vec::new();
    let mut done = 0;
    while done < o.renders {
        let end = (done + o.block).min(o.renders);
        let times = Mutex::new(Vec::new());
        let failure = Mutex::new(None);
        std::thread::scope(|s| {
            for _ in 0..o.threads {
                s.spawn(|| loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    if i >= end {
                        break;
                    }
                    let (scene, format) = variant(i);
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
            resident_kib: resident_kib(),
            live: renderer.gpu().map(|g| g.live_objects()),
            kept_pipelines: renderer.gpu().map(|g| g.kept_pipelines()),
            kept_scenes: renderer.gpu().map(|_| renderer.kept_scenes()),
            median_ms: median(std::mem::take(&mut *lock(&times))),
            probe_identical: again == probe,
        };
        on_block(&block);
        blocks.push(block);
    }
    renderer.forget_kept_scenes();
    Ok(SoakReport {
        device: renderer.device_name(),
        threads: o.threads,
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

    #[test]
    fn the_cycle_is_valid_and_needs_more_pipelines_than_are_kept() {
        let mut kinds = std::collections::BTreeSet::new();
        for i in 0..180 {
            let (s, f) = variant(i);
            s.validate().unwrap();
            let shading = s.objects[0].shading;
            kinds.insert((
                shading.name(),
                s.output.msaa,
                f == Format::Exr,
                s.lights.len(),
                s.output.layers.len(),
            ));
        }
        assert!(kinds.len() > crate::gpu::KEPT_PIPELINES, "{}", kinds.len());
    }

    #[test]
    fn a_run_is_judged_by_its_probes_its_live_objects_and_what_is_left() {
        let live = LiveObjects {
            buffers: 3,
            pipelines: 2,
            allocated_bytes: 4096,
            ..LiveObjects::default()
        };
        let block = |renders, live: LiveObjects, kept, probe_identical| SoakBlock {
            renders,
            resident_kib: Some(1000 + renders),
            live: Some(live),
            kept_pipelines: Some(kept),
            kept_scenes: Some((0, 0)),
            median_ms: 1.0,
            probe_identical,
        };
        let released = LiveObjects {
            pipelines: 2,
            ..LiveObjects::default()
        };
        let report = |blocks| SoakReport {
            device: "d".into(),
            threads: 1,
            blocks,
            kept_scene_bounds: (100, 1 << 20),
            released: Some(released),
        };
        let (c1, c2) = (CYCLE, 2 * CYCLE);
        assert!(
            report(vec![block(c1, live, 2, true), block(c2, live, 2, true)])
                .check()
                .is_ok()
        );
        assert_eq!(
            report(vec![block(c1, live, 2, true), block(c2, live, 2, true)]).resident_growth_kib(),
            Some(CYCLE as i64)
        );
        let e = report(vec![block(c1, live, 2, true), block(c2, live, 2, false)])
            .check()
            .unwrap_err();
        assert!(e.contains(&format!("after {c2} renders the probe")), "{e}");
        let e = report(vec![
            block(c1, live, 2, true),
            block(c2, LiveObjects { buffers: 4, ..live }, 2, true),
        ])
        .check()
        .unwrap_err();
        assert!(e.contains("live objects"), "{e}");
        // Before every kind was rendered, the counts may still climb.
        assert!(report(vec![
            block(10, LiveObjects { buffers: 1, ..live }, 2, true),
            block(c1, live, 2, true)
        ])
        .check()
        .is_ok());
        let e = report(vec![block(c1, live, 1, true)]).check().unwrap_err();
        assert!(e.contains("2 pipelines are alive but 1 are kept"), "{e}");
        // What is left once the kept scenes go: only the kept pipelines.
        let mut leaky = report(vec![block(c1, live, 2, true)]);
        leaky.released = Some(LiveObjects {
            images: 1,
            ..released
        });
        let e = leaky.check().unwrap_err();
        assert!(e.contains("with the kept scenes let go"), "{e}");
        // With scenes kept, their pipelines are alive beside the kept ones and may differ
        // from block to block; every other count must hold steady, and so must the kept
        // scenes, within their bounds.
        let kept = |renders, live, scenes: usize| SoakBlock {
            kept_scenes: Some((scenes, 4096 * scenes as u64)),
            ..block(renders, live, 1, true)
        };
        let more_pipelines = LiveObjects {
            pipelines: 3,
            ..live
        };
        assert!(
            report(vec![kept(c1, live, 72), kept(c2, more_pipelines, 72)])
                .check()
                .is_err(),
            "the released pipelines (2) are not the kept ones (1)"
        );
        let mut ok = report(vec![kept(c1, live, 72), kept(c2, more_pipelines, 72)]);
        ok.released = Some(LiveObjects {
            pipelines: 1,
            ..LiveObjects::default()
        });
        assert!(ok.check().is_ok());
        let e = report(vec![kept(c1, live, 72), kept(c2, live, 73)])
            .check()
            .unwrap_err();
        assert!(e.contains("scenes (and bytes) are kept"), "{e}");
        let e = report(vec![kept(c1, live, 101)]).check().unwrap_err();
        assert!(e.contains("beyond the bounds"), "{e}");
        // Idle one-off command buffers (staged uploads) come and go with the threads.
        let idle = LiveObjects {
            command_pools: live.command_pools + 3,
            fences: live.fences + 3,
            idle_commands: 3,
            ..live
        };
        assert!(
            report(vec![block(c1, live, 2, true), block(c2, idle, 2, true)])
                .check()
                .is_ok()
        );
        // A scene prepared again lands at other offsets: a few bytes more are no growth,
        // a mebibyte is.
        let padded = LiveObjects {
            allocated_bytes: 4096 + 16,
            ..live
        };
        assert!(
            report(vec![block(c1, live, 2, true), block(c2, padded, 2, true)])
                .check()
                .is_ok()
        );
        let grown = LiveObjects {
            allocated_bytes: 4096 + (1 << 20),
            ..live
        };
        let e = report(vec![block(c1, live, 2, true), block(c2, grown, 2, true)])
            .check()
            .unwrap_err();
        assert!(e.contains("1 MiB or more of growth"), "{e}");
    }
}
