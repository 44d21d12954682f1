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
//! scene's serialized tables with the camera left out, the output format, the layers, the
//! identity of each in-memory mesh it draws (the entry holds that mesh, so its address
//! names it until the entry goes), and the path, size and modification time of each mesh
//! file and each map the scene's materials name, taken before they are read. What those
//! files name in turn (an OBJ's MTL libraries, the maps in them) is known only once they
//! are read, so the entry holds their sizes and modification times too, taken after its
//! first render. A later render takes the entry only if every file is as it was, and
//! otherwise prepares the scene afresh in its place: a file written anew is read anew. A
//! render of a kept scene reads no file; it asks the file system for one `stat` a file.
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
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// At most this many scenes are kept: the soak run's cycle of 72 kinds of scene and its
/// probe fit with room to spare, and a dataset of distinct scenes holds at most this many.
pub const KEPT_SCENES: usize = 128;

/// At most this much device memory (targets, readback and geometry) and in-memory meshes is
/// held by kept scenes: twenty 512² scenes of a 2k-triangle sphere, or one 1024² scene with
/// MSAA 8, so that a run of distinct scenes (a golden suite, a dataset) holds little for
/// nothing.
pub const KEPT_SCENE_BYTES: u64 = 64 << 20;

/// What a kept scene is found by: its key, the in-memory meshes whose addresses are in it
/// (held so that the addresses cannot be reused while the entry lives), and the stamps of
/// the files it names.
pub(super) struct SceneKey {
    text: String,
    pins: Vec<Arc<Mesh>>,
    files: Vec<(PathBuf, Stamp)>,
}

/// A file's size and modification time (nanoseconds since the epoch).
type Stamp = (u64, u128);

impl SceneKey {
    /// The key of `scene` rendered for `format` with `spec`, or `None` where a file it
    /// names cannot be found (its render fails or warns as it would unkept). The mesh
    /// files and the scene's own maps (`kd_texture`, ...) are keyed by path, size and
    /// modification time, a `stat` each, so that a dataset that renders one asset again
    /// and again reads it once, and a file written anew is read anew.
    pub(super) fn of(scene: &Scene, format: Format, spec: &LayerSpec) -> Option<SceneKey> {
        let mut pins = Vec::new();
        let mut files = Vec::new();
        let mut meshes = String::new();
        let mut file = |path: std::path::PathBuf| -> Option<()> {
            let stamp = stamp(&path)?;
            files.push((path, stamp));
            Some(())
        };
        for o in &scene.objects {
            for (_, map) in o.material.maps() {
                let Some(name) = map else { continue };
                file(scene.base_dir.join(name))?;
            }
            if crate::scene::is_builtin(&o.mesh) {
                continue;
            }
            match scene.meshes.get(&o.mesh) {
                Some(mesh) => {
                    meshes.push_str(&format!("{}@{:p};", o.mesh, Arc::as_ptr(mesh)));
                    pins.push(mesh.clone());
                }
                None => file(scene.base_dir.join(&o.mesh))?,
            }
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
            files,
        })
    }
}

/// A file's [`Stamp`], or `None` where it cannot be read.
fn stamp(path: &Path) -> Option<Stamp> {
    let meta = std::fs::metadata(path).ok()?;
    let modified = meta
        .modified()
        .ok()?
        .duration_since(std::time::UNIX_EPOCH)
        .ok()?;
    Some((meta.len(), modified.as_nanos()))
}

/// A scene kept between renders: resolved (its meshes let go) and prepared on the device.
pub(super) struct Kept {
    /// Declared first: the device's objects go before the meshes they were made from.
    pub scene: GpuScene<'static>,
    pub prepared: Prepared,
    key: SceneKey,
    /// The files the scene's files named (MTL libraries, their maps) with their stamps
    /// (`None`: absent), as they were after the render that prepared it.
    named: Vec<(PathBuf, Option<Stamp>)>,
    bytes: u64,
}

impl Kept {
    pub(super) fn new(key: SceneKey, prepared: Prepared, scene: GpuScene<'static>) -> Kept {
        let pinned: u64 = key.pins.iter().map(|m| m.heap_bytes() as u64).sum();
        let mut named: Vec<(PathBuf, Option<Stamp>)> = Vec::new();
        for path in prepared
            .sources
            .iter()
            .chain(prepared.textures.iter().map(|t| &t.path))
        {
            let known =
                key.files.iter().any(|(p, _)| p == path) || named.iter().any(|(p, _)| p == path);
            if !known {
                named.push((path.clone(), stamp(path)));
            }
        }
        Kept {
            bytes: scene.device_bytes() + pinned,
            scene,
            prepared,
            key,
            named,
        }
    }

    /// Whether every file the scene was read from is as it was: the files `key` names as
    /// `key` found them, and the others as they are now.
    fn unchanged(&self, key: &SceneKey) -> bool {
        self.key.files == key.files && self.named.iter().all(|(path, then)| stamp(path) == *then)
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
        let kept = {
            let mut entries = self.lock();
            let i = entries.iter().rposition(|k| k.key.text == key.text)?;
            entries.remove(i)
        };
        // A file it was read from has changed since: it is prepared afresh (and this one
        // let go, outside the lock, as dropping a scene frees device objects).
        kept.unchanged(key).then_some(kept)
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
