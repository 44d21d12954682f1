//! Loading a scene beside the device's start ([`super::Renderer::with_scene`]), and keeping
//! what was loaded for the first render of that same scene.

use super::Backend;
use crate::gpu;
use crate::scene::{Scene, Shading};
use crate::shading::Prepared;
use crate::Result;
use std::sync::{Mutex, PoisonError};

/// The scene resolved while the backend was set up, with the sized scene it was resolved
/// from: the first run takes it, and uses it if it renders that scene.
#[derive(Default)]
pub(super) struct Preloaded(Mutex<Option<(Scene, Prepared)>>);

impl Preloaded {
    pub(super) fn new(scene: Scene, prepared: Prepared) -> Self {
        Preloaded(Mutex::new(Some((scene, prepared))))
    }

    /// What was loaded, if it was `scene`; taken either way, so a later render (or another
    /// scene) loads its own and nothing is held after the first run.
    pub(super) fn take_for(&self, scene: &Scene) -> Option<Prepared> {
        let taken = self.0.lock().unwrap_or_else(PoisonError::into_inner).take();
        taken.and_then(|(s, p)| (s == *scene).then_some(p))
    }
}

/// `open()` on a thread of its own while the calling thread loads `scene` (as [`load`]
/// does); both results, for the caller to rank their errors.
pub(crate) fn load_beside<T: Send>(
    scene: &Scene,
    shading: Option<Shading>,
    reader: Reader,
    open: impl FnOnce() -> T + Send,
) -> (T, Result<Prepared>) {
    let open = Mutex::new(Some(open));
    let run_open = || {
        open.lock()
            .unwrap_or_else(PoisonError::into_inner)
            .take()
            .map(|f| f())
    };
    std::thread::scope(|s| {
        let opening = std::thread::Builder::new()
            .name("sheen-open".into())
            .spawn_scoped(s, run_open);
        let prepared = load(scene, shading, reader);
        let opened = match opening {
            Ok(h) => h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)),
            // No thread to be had: open after loading instead.
            Err(_) => run_open(),
        };
        (
            opened.expect("invariant: the set-up runs exactly once, here or on its thread"),
            prepared,
        )
    })
}
/// `scene` resolved, its meshes loaded. What loading freed (a parsed mesh, an OBJ reader's
/// buffers, the resolution's tables) goes back to the kernel here: the heap policy's high
/// trim threshold ([`gpu::host::adopt_heap_policy`]) would otherwise hold it resident
/// beneath the first frame's storage, which lavapipe takes from its own threads' heaps (28
/// MiB of a 500k-triangle sphere's 272 MiB peak, 33 of a 500k-triangle OBJ's 289).
pub(super) fn load(scene: &Scene, shading: Option<Shading>, reader: Reader) -> Result<Prepared> {
    let prepared = match reader {
        Reader::Gpu => Prepared::drawn(scene, shading),
        Reader::Any => Prepared::new(scene, shading),
    };
    gpu::host::release_freed_heap();
    prepared
}

/// Who reads a scene's meshes once they are loaded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Reader {
    /// The GPU alone: meshes in f32 ([`Prepared::drawn`]).
    Gpu,
    /// The CPU reference too: meshes in f64.
    Any,
}

impl Backend {
    /// Who reads the meshes this backend renders.
    pub(super) fn reader(self) -> Reader {
        match self {
            Backend::Gpu => Reader::Gpu,
            Backend::Cpu | Backend::Analytic => Reader::Any,
        }
    }
}
