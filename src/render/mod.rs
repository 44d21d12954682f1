//! The engine's front door: [`Renderer`] owns the choice of backend, and this module is the
//! one place that dispatches over the backends.
//!
//! Every way of rendering — one image, a sequence of cameras (`--frames`), the reference of
//! `--compare cpu|analytic`, a study's ground truth, a golden suite — is a call of
//! [`Renderer::render`] or [`Renderer::render_cameras`], and both go through one private
//! dispatch, `Renderer::run`, so a backend cannot be honoured by one entry point and
//! bypassed by another. The tools (`bench`, `batch`, `study`, `suite`, `compare`) call
//! these and never match on the backend themselves.
//!
//! One responsibility per file: `options` says how to render ([`RenderOptions`],
//! [`Backend`]); this file opens the backend and answers the public calls; `dispatch` runs
//! one render on the backend chosen; `preload` loads a scene beside the device's start
//! ([`Renderer::with_scene`]) and hands it to the first render; `stats` says what a renderer
//! holds ([`Renderer::stats`]).

#![forbid(unsafe_code)]

mod dispatch;
mod kept_scenes;
mod options;
mod preload;
mod stats;

pub use kept_scenes::{KEPT_SCENES, KEPT_SCENE_BYTES};
pub use options::{parse_seconds, seconds, Backend, RenderOptions, CPU_MEMORY_LIMIT};
pub(crate) use preload::{load_beside, Reader};
pub use stats::RendererStats;

use crate::gpu::{self, PixelPool};
use crate::image::{Format, Image};
use crate::layers::{LayerSpec, Layers};
use crate::report::Report;
use crate::scene::{Camera, Scene};
use crate::shading::Prepared;
use crate::{Error, Result};
use kept_scenes::KeptScenes;
use preload::{load, Preloaded};
use std::sync::{Arc, RwLock};
use std::time::Instant;

/// A rendered image and its report.
pub struct Rendered {
    /// The image, row 0 at the top, alpha = coverage.
    pub image: Image,
    /// What was rendered, how, and how long it took.
    pub report: Report,
    /// The layers asked for besides colour, in the order asked (empty for colour alone).
    pub layers: Layers,
}

/// The backend's own state: the Vulkan device for the GPU; nothing for the others.
enum Engine {
    /// The device in use, replaced by a new one after it is lost ([`Renderer::device`]);
    /// renders in flight hold the one they started on.
    Gpu(RwLock<Arc<gpu::GpuRenderer>>),
    Cpu,
    Analytic,
}

/// A renderer: for the GPU backend it holds the Vulkan device, so create it once and render
/// many scenes with it.
///
/// `Send + Sync`, and correct when shared: keep one in an `Arc` or a `static` and render
/// from any number of threads (each render builds its own pipelines' frame slots and command
/// buffers; the queue and allocator are locked inside). Renders from several threads give
/// the same images as one after another.
pub struct Renderer {
    /// First: kept scenes go before the device they were prepared on.
    kept: KeptScenes,
    engine: Engine,
    options: RenderOptions,
    /// Setting up the backend, in milliseconds.
    setup_ms: f64,
    /// Opening, in milliseconds: `setup_ms`, or for [`Renderer::with_scene`] the wall time
    /// of the set-up and the loading beside it (the loading is in the report's `load`).
    open_ms: f64,
    /// What [`Renderer::with_scene`] loaded while the backend was set up.
    preloaded: Preloaded,
}

const _: () = {
    const fn shared<T: Send + Sync>() {}
    shared::<Renderer>();
};

impl Renderer {
    /// Sets up the backend (for `Gpu`, the Vulkan instance and device).
    pub fn new(options: &RenderOptions) -> Result<Self> {
        let (engine, setup_ms) = open_engine(options)?;
        Ok(Renderer {
            kept: kept_scenes_for(options),
            engine,
            options: options.clone(),
            setup_ms,
            open_ms: setup_ms,
            preloaded: Preloaded::default(),
        })
    }

    /// Sets up the backend on another thread while this one loads and resolves `scene` (its
    /// meshes above all): the two are independent, and on lavapipe each costs tens of
    /// milliseconds, so a big mesh's loading hides the device's start, or the other way
    /// round. Loading stays on the calling thread, the main one in `sheen`, whose heap gives
    /// freed pages back whole ([`gpu::host::release_freed_heap`]). The first
    /// render of this same scene uses what was loaded; any other scene, or a later render,
    /// loads its own as [`Renderer::new`]'s renders do.
    ///
    /// The errors are those of `new` and of rendering `scene`; where both sides fail, the
    /// scene's error is returned, since it is the user's file and the same on every machine.
    /// The analytic backend reads the scene itself, not its resolved meshes: there this is
    /// `new`.
    pub fn with_scene(options: &RenderOptions, scene: &Scene) -> Result<Self> {
        if options.backend == Backend::Analytic {
            return Self::new(options);
        }
        let t = Instant::now();
        let sized = options.sized(scene);
        let (engine, prepared) =
            load_beside(&sized, options.shading, options.backend.reader(), || {
                open_engine(options)
            });
        let prepared = prepared?;
        let (engine, setup_ms) = engine?;
        Ok(Renderer {
            kept: kept_scenes_for(options),
            engine,
            options: options.clone(),
            setup_ms,
            open_ms: ms(t),
            preloaded: Preloaded::new(sized, prepared),
        })
    }

    /// The backend that renders.
    pub fn backend(&self) -> Backend {
        match self.engine {
            Engine::Gpu(_) => Backend::Gpu,
            Engine::Cpu => Backend::Cpu,
            Engine::Analytic => Backend::Analytic,
        }
    }

    /// The GPU renderer in use, for tools that measure the GPU itself (`None` for the
    /// other backends). After a device is lost, the next render replaces it.
    pub fn gpu(&self) -> Option<Arc<gpu::GpuRenderer>> {
        match &self.engine {
            Engine::Gpu(g) => Some(read(g).clone()),
            _ => None,
        }
    }

    /// The GPU renderer to render on: the one in use, or, where it was lost, a new one on
    /// the same options (the kept scenes, made on the old one, are let go). A device that
    /// cannot be opened again is an error saying so; the next render tries again.
    fn device(&self, slot: &RwLock<Arc<gpu::GpuRenderer>>) -> Result<Arc<gpu::GpuRenderer>> {
        let current = read(slot).clone();
        if !current.is_lost() {
            return Ok(current);
        }
        let mut slot = slot.write().unwrap_or_else(|p| p.into_inner());
        if slot.is_lost() {
            let fresh = self
                .options
                .context_options()
                .and_then(|o| gpu::GpuRenderer::new(&o))
                .map_err(|e| {
                    Error::NoDevice(format!(
                        "the GPU device was lost, and opening it again failed: {e}"
                    ))
                })?;
            *slot = Arc::new(fresh);
            self.kept.clear();
        }
        Ok(slot.clone())
    }

    /// The name of the device that renders.
    pub fn device_name(&self) -> String {
        match &self.engine {
            Engine::Gpu(g) => read(g).device_info().name.clone(),
            Engine::Analytic => "analytic ray caster (f64)".to_string(),
            Engine::Cpu => "cpu reference (f64)".to_string(),
        }
    }

    /// How many scenes are kept prepared on the device for their next render, and the
    /// bytes of device memory (and in-memory meshes) they hold: at most [`KEPT_SCENES`]
    /// and [`KEPT_SCENE_BYTES`].
    pub fn kept_scenes(&self) -> (usize, u64) {
        self.kept.usage()
    }

    /// The bounds on kept scenes: how many, and their bytes.
    pub fn kept_scene_bounds(&self) -> (usize, u64) {
        self.kept.bounds()
    }

    /// Lets every kept scene go, freeing what they hold on the device; later renders
    /// prepare their scenes again (and keep them).
    pub fn forget_kept_scenes(&self) {
        self.kept.clear();
    }

    /// The options this renderer was made with.
    pub fn options(&self) -> &RenderOptions {
        &self.options
    }

    /// `scene` with this renderer's size overrides applied.
    fn sized(&self, scene: &Scene) -> Scene {
        self.options.sized(scene)
    }

    /// `scene` (sized) resolved: what [`Renderer::with_scene`] loaded if it is that scene,
    /// else loaded now.
    fn resolve(&self, scene: &Scene) -> Result<Prepared> {
        match self.preloaded.take_for(scene) {
            Some(p) => Ok(p),
            None => load(scene, self.options.shading, self.backend().reader()),
        }
    }

    /// Resolves `scene` with this renderer's overrides (size, shading) applied.
    pub fn prepare_scene(&self, scene: &Scene) -> Result<Prepared> {
        Prepared::new(&self.sized(scene), self.options.shading)
    }

    /// Renders `scene` for an output of `format`. Errors name the key, file or call at fault.
    pub fn render(&self, scene: &Scene, format: Format) -> Result<Rendered> {
        let t = Instant::now();
        let mut image = None;
        let run = self.run(scene, format, None, &mut |_, img, layers| {
            image = Some((img, layers));
            Ok(())
        })?;
        let (image, layers) = image.ok_or_else(|| Error::Usage("no frame was rendered".into()))?;
        let mut timings = run.timings;
        timings.total = self.open_ms + t.elapsed().as_secs_f64() * 1e3;
        Ok(Rendered {
            image,
            report: Report {
                device: self.device_name(),
                backend: self.backend().name(),
                memory: run.explain.as_ref().map(|e| e.memory),
                width: run.width,
                height: run.height,
                triangles: run.triangles,
                timings_ms: timings,
                pipelines: run.pipelines,
                warnings: run.warnings,
                notes: run.notes,
                explain: run.explain,
                error: None,
                layers: run.layers,
                ids: run.ids,
                target: None,
            },
            layers,
        })
    }

    /// Renders `scene` once per camera of `cameras`, handing frame `i` to `sink` in order.
    /// On the GPU the scene's pipelines and buffers are built once and two frames are in
    /// flight; images come from `pool` where it has buffers (give them back with
    /// [`PixelPool::recycle`]). Layers other than colour are not rendered here: use
    /// [`Renderer::render_cameras_with_layers`].
    pub fn render_cameras(
        &self,
        scene: &Scene,
        cameras: &[Camera],
        format: Format,
        pool: &PixelPool,
        mut sink: impl FnMut(usize, Image) -> Result<()>,
    ) -> Result<()> {
        if self.options.layers.as_ref().is_some_and(|l| !l.is_empty()) {
            return Err(Error::Usage(
                "render_cameras renders colour alone: use render_cameras_with_layers".into(),
            ));
        }
        let mut scene = scene.clone();
        scene.output.layers.clear();
        self.run(&scene, format, Some((cameras, pool)), &mut |i, img, _| {
            sink(i, img)
        })
        .map(|_| ())
    }

    /// [`Renderer::render_cameras`] with the scene's layers ([`crate::layers`]): frame `i`
    /// comes with its layers.
    pub fn render_cameras_with_layers(
        &self,
        scene: &Scene,
        cameras: &[Camera],
        format: Format,
        pool: &PixelPool,
        mut sink: impl FnMut(usize, Image, Layers) -> Result<()>,
    ) -> Result<()> {
        self.run(scene, format, Some((cameras, pool)), &mut sink)
            .map(|_| ())
    }

    /// What `scene` asks for besides colour, with this renderer's `layers` override.
    pub fn layer_spec(&self, scene: &Scene) -> LayerSpec {
        LayerSpec::of(scene, self.options.layers.as_deref())
    }
}

/// The kept scenes' bounds.
fn kept_scenes_for(options: &RenderOptions) -> KeptScenes {
    KeptScenes::new(options.keep_scenes.unwrap_or(KEPT_SCENES), KEPT_SCENE_BYTES)
}

/// Sets up `options.backend`; the milliseconds it took.
fn open_engine(options: &RenderOptions) -> Result<(Engine, f64)> {
    let t = Instant::now();
    let engine = match options.backend {
        Backend::Gpu => Engine::Gpu(RwLock::new(Arc::new(gpu::GpuRenderer::new(
            &options.context_options()?,
        )?))),
        Backend::Cpu => Engine::Cpu,
        Backend::Analytic => Engine::Analytic,
    };
    Ok((engine, ms(t)))
}

/// The device in use; a panic elsewhere while it was being replaced leaves the old or the
/// new one, both whole.
fn read<T>(lock: &RwLock<T>) -> std::sync::RwLockReadGuard<'_, T> {
    lock.read().unwrap_or_else(|p| p.into_inner())
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}
