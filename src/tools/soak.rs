//! `sheen soak`: one `Renderer`, many renders of varied scenes from several threads, and,
//! block by block, what a long run must keep flat: resident memory, the device's live
//! Vulkan objects and allocator bytes, the kept pipelines, the time per render, and the
//! bytes of one probe scene rendered again at every block.
//!
//! The scenes vary in size, technique, lights, MSAA, output format and layers, in a fixed
//! cycle ([`variant`]) that needs more distinct pipelines than the renderer keeps, so the
//! kept pipelines' bound is exercised too. [`SoakReport::check`] judges a run: every probe
//! identical, and after every block the same live objects as after the first, the
//! pipelines alive being exactly the kept ones. Resident memory is reported, not judged:
//! the driver's own allocations are in it (see docs/performance.md#kept-pipelines).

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
}

impl SoakReport {
    /// Every probe identical, and every block's live objects those of the first block,
    /// the live pipelines being the kept ones; the first failure otherwise.
    pub fn check(&self) -> std::result::Result<(), String> {
        let first = self.blocks.first().ok_or("no block was rendered")?;
        for b in &self.blocks {
            if !b.probe_identical {
                return Err(format!(
                    "after {} renders the probe's bytes changed",
                    b.renders
                ));
            }
            if let (Some(live), Some(kept)) = (b.live, b.kept_pipelines) {
                if live.pipelines != kept as i64 {
                    return Err(format!(
                        "after {} renders {} pipelines are alive but {kept} are kept",
                        b.renders, live.pipelines
                    ));
                }
                let steady = first.live.map(|l| LiveObjects { pipelines: 0, ..l });
                if Some(LiveObjects {
                    pipelines: 0,
                    ..live
                }) != steady
                {
                    return Err(format!(
                        "after {} renders the live objects are {live:?}, after {} they were {:?}",
                        b.renders, first.renders, first.live
                    ));
                }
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

/// Scene `i` of the cycle, with the format to render it for: three sizes, the three
/// techniques, one to three lights (point, directional, rect), MSAA 1 or 4, PNG or EXR,
/// and the depth and object-id layers on every fifth.
pub fn variant(i: u64) -> (Scene, Format) {
    let (w, h) = [(32, 24), (64, 40), (48, 48)][(i % 3) as usize];
    let shading = ["flat", "gouraud", "phong"][(i / 3 % 3) as usize];
    let msaa = [1, 4][(i / 9 % 2) as usize];
    let format = [Format::Png, Format::Exr][(i / 18 % 2) as usize];
    let lights = 1 + (i / 36 % 3);
    let layers = if i % 5 == 0 {
        r#"["depth", "object_id"]"#
    } else {
        "[]"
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
            median_ms: median(std::mem::take(&mut *lock(&times))),
            probe_identical: again == probe,
        };
        on_block(&block);
        blocks.push(block);
    }
    Ok(SoakReport {
        device: renderer.device_name(),
        threads: o.threads,
        blocks,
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
    fn a_run_is_judged_by_its_probes_and_its_live_objects() {
        let live = LiveObjects {
            buffers: 3,
            pipelines: 2,
            ..LiveObjects::default()
        };
        let block = |renders, live: LiveObjects, kept, probe_identical| SoakBlock {
            renders,
            resident_kib: Some(1000 + renders),
            live: Some(live),
            kept_pipelines: Some(kept),
            median_ms: 1.0,
            probe_identical,
        };
        let report = |blocks| SoakReport {
            device: "d".into(),
            threads: 1,
            blocks,
        };
        assert!(report(vec![
            block(10, live, 2, true),
            block(
                20,
                LiveObjects {
                    pipelines: 5,
                    ..live
                },
                5,
                true
            )
        ])
        .check()
        .is_ok());
        assert_eq!(
            report(vec![block(10, live, 2, true), block(20, live, 2, true)]).resident_growth_kib(),
            Some(10)
        );
        let e = report(vec![block(10, live, 2, true), block(20, live, 2, false)])
            .check()
            .unwrap_err();
        assert!(e.contains("after 20 renders the probe"), "{e}");
        let e = report(vec![
            block(10, live, 2, true),
            block(20, LiveObjects { buffers: 4, ..live }, 2, true),
        ])
        .check()
        .unwrap_err();
        assert!(e.contains("live objects"), "{e}");
        let e = report(vec![block(10, live, 1, true)]).check().unwrap_err();
        assert!(e.contains("2 pipelines are alive but 1 are kept"), "{e}");
    }
}
