//! Scenes kept prepared on the device between renders, so that rendering a scene again —
//! the same scene, or the same one from another camera, as a Python loop over poses or a
//! test suite's re-renders do — creates nothing new on the device and builds nothing.
//!
//! Two reasons, both measured on lavapipe (Mesa 22.3): a render that prepares its scene
//! afresh pays for the targets' first touch and the driver's first-frame storage (a 512²
//! sphere took 3.4 ms a `render` against 1.1–1.5 ms a frame of a kept scene), and the
//! driver keeps about 3.5 KiB of host memory for good per scene prepared and dropped
//! ([`crate::gpu::LiveObjects`] shows sheen's own objects all freed), which a million
//! renders would turn into gigabytes.
//!
//! A scene is kept under a key of everything it is prepared from except its camera: the
//! scene's serialized tables with the camera left out, the output format, the layers, and
//! the identity of each in-memory mesh it draws (the entry holds that mesh, so its address
//! names it until the entry goes), and the size and modification time of each map the
//! scene's materials name. A scene that reads a mesh file is never kept: the file may
//! change between renders, and reading it to find out is most of preparing it.
//!
//! The bound is [`KEPT_SCENES`] scenes and [`KEPT_SCENE_BYTES`] of their device memory,
//! the least recently used let go first; a scene larger than the whole budget is rendered
//! and let go, as before.

#![forbid(unsafe_code)]

use crate::gpu::GpuScene;
use crate::image::Format;
use crate::layers::LayerSpec;
use crate::scene::{Camera, Mesh, Scene};
use crate::shading::Prepared;
use std::sync::{Arc, Mutex};

/// At most this many scenes are kept: the soak run's cycle of 72 kinds of scene and its
/// probe fit with room to spare, and a dataset of distinct scenes holds at most this many.
pub const KEPT_SCENES: usize = 128;

/// At most this much device memory (targets, readback and geometry) and in-memory meshes is
/// held by kept scenes: twenty 512² scenes of a 2k-triangle sphere, or one 1024² scene with
/// MSAA 8, so that a run of distinct scenes (a golden suite, a dataset) holds little for
/// nothing.
pub const KEPT_SCENE_BYTES: u64 = 64 << 20;

/// What a kept scene is found by: its key, and the in-memory meshes whose addresses are in
/// it, held so that the addresses cannot be reused while the entry lives.
pub(super) struct SceneKey {
    text: String,
    pins: Vec<Arc<Mesh>>,
}

impl SceneKey {
    /// The key of `scene` rendered for `format` with `spec`, or `None` where the scene
    /// reads a mesh file (which may change between renders, and reading it to find out is
    /// most of preparing it). The scene's own maps (`kd_texture`, ...) are image files too,
    /// but a dataset renders one textured asset again and again: each is keyed by its
    /// size and modification time, a `stat` a render, so a file written anew is read anew;
    /// one that cannot be read is never kept.
    pub(super) fn of(scene: &Scene, format: Format, spec: &LayerSpec) -> Option<SceneKey> {
        let mut pins = Vec::new();
        let mut meshes = String::new();
        for o in &scene.objects {
            for (_, map) in o.material.maps() {
                let Some(file) = map else { continue };
                let meta = std::fs::metadata(scene.base_dir.join(file)).ok()?;
                let modified = meta
                    .modified()
                    .ok()?
                    .duration_since(std::time::UNIX_EPOCH)
                    .ok()?;
                meshes.push_str(&format!("{file}#{}#{};", meta.len(), modified.as_nanos()));
            }
            if crate::scene::is_builtin(&o.mesh) {
                continue;
            }
            let mesh = scene.meshes.get(&o.mesh)?;
            meshes.push_str(&format!("{}@{:p};", o.mesh, Arc::as_ptr(mesh)));
            pins.push(mesh.clone());
        }
        let tables = serde_json::to_string(&Scene {
            camera: Camera::default(),
            meshes: Default::default(),
            ..scene.clone()
        })
        .ok()?;
        Some(SceneKey {
            text: format!("{format:?}|{spec:?}|{meshes}|{tables}"),
            pins,
        })
    }
}

/// A scene kept between renders: resolved (its meshes let go) and prepared on the device.
pub(super) struct Kept {
    /// Declared first: the device's objects go before the meshes they were made from.
    pub scene: GpuScene<'static>,
    pub prepared: Prepared,
    key: SceneKey,
    bytes: u64,
}

impl Kept {
    pub(super) fn new(key: SceneKey, prepared: Prepared, scene: GpuScene<'static>) -> Kept {
        let pinned: u64 = key.pins.iter().map(|m| m.heap_bytes() as u64).sum();
        Kept {
            bytes: scene.device_bytes() + pinned,
            scene,
            prepared,
            key,
        }
    }
}

/// The kept scenes, least recently used first.
pub(super) struct KeptScenes {
    entries: Mutex<Vec<Kept>>,
    max: usize,
    max_bytes: u64,
}

impl KeptScenes {
    pub(super) fn new(max: usize, max_bytes: u64) -> Self {
        KeptScenes {
            entries: Mutex::new(Vec::new()),
            max,
            max_bytes,
        }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Vec<Kept>> {
        // A panic while the list was held leaves it whole (every change is one push or
        // remove), so it stays usable.
        self.entries.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Takes out the scene kept under `key`, if one is; it is the caller's until it is
    /// [`KeptScenes::keep`]t again (of two threads rendering one scene at once, one finds
    /// it and the other prepares its own).
    pub(super) fn take(&self, key: &SceneKey) -> Option<Kept> {
        let mut entries = self.lock();
        let i = entries.iter().rposition(|k| k.key.text == key.text)?;
        Some(entries.remove(i))
    }

    /// Keeps `kept` as the most recently used, letting the least recently used go beyond
    /// the bounds (after the lock is released: dropping a scene frees device objects). One
    /// scene is kept per key: a second, prepared while the first was taken out, is let go,
    /// so what is kept after a run depends on the scenes rendered, not on the threads'
    /// order.
    pub(super) fn keep(&self, kept: Kept) {
        if kept.bytes > self.max_bytes || self.max == 0 {
            return;
        }
        let evicted: Vec<Kept> = {
            let mut entries = self.lock();
            if entries.iter().any(|k| k.key.text == kept.key.text) {
                vec![kept]
            } else {
                entries.push(kept);
                let mut bytes: u64 = entries.iter().map(|k| k.bytes).sum();
                let mut n = 0;
                while entries.len() - n > self.max || bytes > self.max_bytes {
                    bytes -= entries[n].bytes;
                    n += 1;
                }
                entries.drain(..n).collect()
            }
        };
        drop(evicted);
    }

    /// Lets every kept scene go.
    pub(super) fn clear(&self) {
        let all = std::mem::take(&mut *self.lock());
        drop(all);
    }

    /// Whether any scene may be kept: where none may, a render computes no key.
    pub(super) fn enabled(&self) -> bool {
        self.max > 0 && self.max_bytes > 0
    }

    /// How many scenes may be kept, and their bytes.
    pub(super) fn bounds(&self) -> (usize, u64) {
        (self.max, self.max_bytes)
    }

    /// How many scenes are kept, and the bytes they hold.
    pub(super) fn usage(&self) -> (usize, u64) {
        let entries = self.lock();
        (entries.len(), entries.iter().map(|k| k.bytes).sum())
    }
}
