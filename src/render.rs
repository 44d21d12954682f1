//! The engine's front door: [`Renderer`] owns the choice of backend, and this module is the
//! one place that dispatches over the backends.
//!
//! Every way of rendering — one image, a sequence of cameras (`--frames`), the reference of
//! `--compare cpu|analytic`, a study's ground truth, a golden suite — is a call of
//! [`Renderer::render`] or [`Renderer::render_cameras`], and both go through one private
//! dispatch, `Renderer::run`, so a backend cannot be honoured by one entry point and
//! bypassed by another. The tools (`bench`, `batch`, `study`, `suite`, `compare`) call
//! these and never match on the backend themselves.

#![forbid(unsafe_code)]

use crate::gpu::{self, MemoryPath, PixelPool};
use crate::image::{Format, Image};
use crate::layers::{IdTable, Layer, LayerSpec, Layers};
use crate::report::{Explain, Report, Timings};
use crate::scene::{Camera, Scene, Shading};
use crate::shading::Prepared;
use crate::{analytic, cpu, Error, Result};
use std::sync::Mutex;
use std::time::Instant;

/// The most memory the CPU reference may use for one image (8 GiB).
pub const CPU_MEMORY_LIMIT: u64 = 8 << 30;

/// Which renderer draws the image.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Backend {
    /// The Vulkan engine.
    #[default]
    Gpu,
    /// The f64 reference rasterizer.
    Cpu,
    /// Ray casting of the exact shapes (ground truth).
    Analytic,
}

impl Backend {
    /// Every backend, in the order the command line lists them.
    pub const ALL: [Backend; 3] = [Backend::Gpu, Backend::Cpu, Backend::Analytic];

    /// The name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Backend::Gpu => "gpu",
            Backend::Cpu => "cpu",
            Backend::Analytic => "analytic",
        }
    }

    /// The backend of a name (`gpu`, `cpu`, `analytic`).
    pub fn parse(s: &str) -> Option<Self> {
        Backend::ALL.into_iter().find(|b| b.name() == s)
    }
}

/// How to render.
#[derive(Clone, Debug, Default)]
pub struct RenderOptions {
    /// The renderer.
    pub backend: Backend,
    /// Overrides every object's shading technique.
    pub shading: Option<Shading>,
    /// Overrides `output.width`.
    pub width: Option<u32>,
    /// Overrides `output.height`.
    pub height: Option<u32>,
    /// Vulkan validation on (also with `SHEEN_VALIDATE=1`).
    pub validate: bool,
    /// Device name filter (also `SHEEN_DEVICE`).
    pub device: Option<String>,
    /// Build the generic, everything-on pipelines instead of scene-specialized ones
    /// (`--no-specialize`), to measure what specialization gains; images are identical.
    pub no_specialize: bool,
    /// Do not read or write the on-disk pipeline cache (`--no-cache`).
    pub no_cache: bool,
    /// GPU backend: draw every triangle (`--no-cull`), the back faces that cannot be seen
    /// included, to check or measure what leaving them out does; images are identical.
    pub no_cull: bool,
    /// Analytic backend: `n x n` stratified samples per pixel (`--ss`); 0 and 1 both mean
    /// one sample at the pixel centre. Lets silhouette error be measured apart from shading.
    pub supersample: u32,
    /// GPU backend: which memory path runs (`--memory`); `None` reads `SHEEN_MEMORY`, and
    /// without it chooses by device type.
    pub memory: Option<MemoryPath>,
    /// Overrides `output.layers` (`--layers`): the layers rendered besides colour.
    pub layers: Option<Vec<Layer>>,
}

impl RenderOptions {
    /// Whether validation is asked for here or by `SHEEN_VALIDATE=1`.
    pub fn validation_enabled(&self) -> bool {
        self.validate
            || std::env::var("SHEEN_VALIDATE")
                .is_ok_and(|v| v == "1" || v.eq_ignore_ascii_case("true"))
    }

    /// The memory path: `memory` if set, else `SHEEN_MEMORY`, else `auto`.
    pub fn memory_path(&self) -> Result<MemoryPath> {
        if let Some(m) = self.memory {
            return Ok(m);
        }
        match std::env::var("SHEEN_MEMORY") {
            Ok(v) if !v.is_empty() => MemoryPath::parse(&v).ok_or_else(|| {
                Error::Usage(format!("SHEEN_MEMORY={v:?}: expected auto, staged or host"))
            }),
            _ => Ok(MemoryPath::Auto),
        }
    }

    /// The Vulkan set-up these options ask for.
    pub fn context_options(&self) -> Result<gpu::ContextOptions> {
        Ok(gpu::ContextOptions {
            validate: self.validation_enabled(),
            device: self.device.clone(),
            pipeline_cache: !self.no_cache,
            memory: self.memory_path()?,
        })
    }
}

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
    Gpu(gpu::GpuRenderer),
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
    engine: Engine,
    options: RenderOptions,
    /// Setting up the backend, in milliseconds.
    setup_ms: f64,
    /// Opening, in milliseconds: `setup_ms`, or for [`Renderer::with_scene`] the wall time
    /// of the set-up and the loading beside it (the loading is in the report's `load`).
    open_ms: f64,
    /// The scene [`Renderer::with_scene`] resolved while the backend was set up, with its
    /// [`Renderer::sized`] scene: the first run takes it, and uses it if it renders that scene.
    preloaded: Mutex<Option<(Scene, Prepared)>>,
}

const _: () = {
    const fn shared<T: Send + Sync>() {}
    shared::<Renderer>();
};

/// What one run of the dispatch made, besides its images.
struct Run {
    timings: Timings,
    warnings: Vec<String>,
    notes: Vec<String>,
    pipelines: Vec<gpu::PipelineInfo>,
    explain: Option<Explain>,
    triangles: usize,
    width: u32,
    height: u32,
    /// With an id layer, what the ids name.
    ids: Option<IdTable>,
    layers: Vec<&'static str>,
}

impl Renderer {
    /// Sets up the backend (for `Gpu`, the Vulkan instance and device).
    pub fn new(options: &RenderOptions) -> Result<Self> {
        let (engine, setup_ms) = open_engine(options)?;
        Ok(Renderer {
            engine,
            options: options.clone(),
            setup_ms,
            open_ms: setup_ms,
            preloaded: Mutex::new(None),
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
        let sized = sized(options, scene);
        let (engine, prepared) =
            load_beside(&sized, options.shading, options.backend.reader(), || {
                open_engine(options)
            });
        let prepared = prepared?;
        let (engine, setup_ms) = engine?;
        Ok(Renderer {
            engine,
            options: options.clone(),
            setup_ms,
            open_ms: ms(t),
            preloaded: Mutex::new(Some((sized, prepared))),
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

    /// The GPU renderer, for tools that measure the GPU itself (`None` for the other
    /// backends).
    pub fn gpu(&self) -> Option<&gpu::GpuRenderer> {
        match &self.engine {
            Engine::Gpu(g) => Some(g),
            _ => None,
        }
    }

    /// The name of the device that renders.
    pub fn device_name(&self) -> String {
        match &self.engine {
            Engine::Gpu(g) => g.device_info().name.clone(),
            Engine::Analytic => "analytic ray caster (f64)".to_string(),
            Engine::Cpu => "cpu reference (f64)".to_string(),
        }
    }

    /// The options this renderer was made with.
    pub fn options(&self) -> &RenderOptions {
        &self.options
    }

    /// `scene` with this renderer's size overrides applied.
    fn sized(&self, scene: &Scene) -> Scene {
        sized(&self.options, scene)
    }

    /// `scene` (sized) resolved: what [`Renderer::with_scene`] loaded if it is that scene,
    /// else loaded now.
    fn resolve(&self, scene: &Scene) -> Result<Prepared> {
        let preloaded = self
            .preloaded
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .take();
        match preloaded {
            Some((s, p)) if s == *scene => Ok(p),
            _ => load(scene, self.options.shading, self.backend().reader()),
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

    /// The dispatch over the backends: renders `scene` (once at its own camera, or once per
    /// camera of `frames`) and hands each image to `sink`. Each backend's own steps are in
    /// its `run_*`; this owns only what they share: the size overrides, the layers asked
    /// for, the set-up time.
    fn run(
        &self,
        scene: &Scene,
        format: Format,
        frames: Option<(&[Camera], &PixelPool)>,
        sink: &mut dyn FnMut(usize, Image, Layers) -> Result<()>,
    ) -> Result<Run> {
        let scene = self.sized(scene);
        let job = Job {
            spec: self.layer_spec(&scene),
            scene,
            format,
            frames,
            start: Instant::now(),
            timings: Timings {
                setup: self.setup_ms,
                ..Timings::default()
            },
        };
        match &self.engine {
            Engine::Analytic => self.run_analytic(job, sink),
            Engine::Cpu => self.run_cpu(job, sink),
            Engine::Gpu(g) => self.run_gpu(g, job, sink),
        }
    }

    /// The ray caster reads the scene itself, camera by camera.
    fn run_analytic(
        &self,
        mut job: Job<'_>,
        sink: &mut dyn FnMut(usize, Image, Layers) -> Result<()>,
    ) -> Result<Run> {
        let ss = self.options.supersample.max(1);
        let cameras = job.cameras();
        for (i, camera) in cameras.iter().enumerate() {
            if let Some(camera) = camera {
                job.scene.camera = camera.clone();
            }
            let (img, layers) = analytic::render_layers(&job.scene, ss, &job.spec)?;
            sink(i, img, layers)?;
        }
        job.timings.draw = ms(job.start);
        let scene = &job.scene;
        Ok(Run {
            timings: job.timings,
            warnings: Vec::new(),
            notes: Vec::new(),
            pipelines: Vec::new(),
            explain: None,
            triangles: 0,
            width: scene.output.width,
            height: scene.output.height,
            ids: job.wants_ids().then(|| IdTable::of_builtins(scene)),
            layers: job.layer_names(),
        })
    }

    /// The f64 reference draws the resolved scene, camera by camera.
    fn run_cpu(
        &self,
        mut job: Job<'_>,
        sink: &mut dyn FnMut(usize, Image, Layers) -> Result<()>,
    ) -> Result<Run> {
        let mut p = self.resolve(&job.scene)?;
        job.timings.load = p.load_ms;
        check_cpu_memory(&p)?;
        let t = Instant::now();
        for (i, camera) in job.cameras().iter().enumerate() {
            if let Some(camera) = camera {
                p.set_camera(camera);
            }
            let (img, layers) = cpu::render_layers(&p, &job.spec);
            sink(i, img, layers)?;
        }
        job.timings.draw = ms(t);
        Ok(job.finish(&mut p))
    }

    /// The GPU prepares the scene once (pipelines, geometry, frame slots) and renders one
    /// frame, or every camera with two frames in flight.
    fn run_gpu(
        &self,
        g: &gpu::GpuRenderer,
        mut job: Job<'_>,
        sink: &mut dyn FnMut(usize, Image, Layers) -> Result<()>,
    ) -> Result<Run> {
        let mut p = self.resolve(&job.scene)?;
        job.timings.load = p.load_ms;
        let mut gpu_scene = g.prepare_with(
            &p,
            &gpu::PrepareOptions {
                format: job.format,
                specialize: !self.options.no_specialize,
                slots: if job.frames.is_some() { 2 } else { 1 },
                cull: !self.options.no_cull,
                layers: job.spec.clone(),
            },
        )?;
        // The GPU scene holds all it needs: the meshes would lie beneath every frame's
        // storage.
        p.release_meshes();
        job.timings.pipelines = gpu_scene.timings.pipelines;
        job.timings.upload = gpu_scene.timings.upload + gpu_scene.timings.targets;
        match job.frames {
            None => {
                let frame = gpu_scene.render(&p)?;
                job.timings.gpu = frame.timings.gpu;
                job.timings.draw = frame.timings.frame - frame.timings.readback;
                job.timings.readback = frame.timings.readback;
                sink(0, frame.image, frame.layers)?;
            }
            Some((cameras, pool)) => {
                gpu_scene = gpu_scene.with_pixel_pool(pool.clone());
                // A sequence reports no GPU time, and timestamps cost time on CPU devices.
                gpu_scene.set_timing(false);
                gpu_scene.render_frames(
                    cameras.len(),
                    &mut p,
                    |i, p| {
                        p.set_camera(&cameras[i]);
                        Ok(())
                    },
                    |i, f| sink(i, f.image, f.layers),
                )?;
                job.timings.draw = ms(job.start);
            }
        }
        let mut run = job.finish(&mut p);
        run.pipelines = gpu_scene.plan.pipelines.clone();
        run.explain = Some(Explain::from(&gpu_scene.plan));
        Ok(run)
    }
}

/// One run of the dispatch: the scene with its overrides applied, what it asks for, and
/// the timings so far.
struct Job<'a> {
    scene: Scene,
    spec: LayerSpec,
    format: Format,
    frames: Option<(&'a [Camera], &'a PixelPool)>,
    /// When the run began (a sequence's `draw` is timed from here).
    start: Instant,
    timings: Timings,
}

impl Job<'_> {
    /// The cameras to render: the scene's own (`None`), or each of the sequence's.
    fn cameras(&self) -> Vec<Option<Camera>> {
        match self.frames {
            None => vec![None],
            Some((cameras, _)) => cameras.iter().cloned().map(Some).collect(),
        }
    }

    fn wants_ids(&self) -> bool {
        self.spec.layers.iter().any(|l| l.is_id())
    }

    fn layer_names(&self) -> Vec<&'static str> {
        self.spec.layers.iter().map(|l| l.name()).collect()
    }

    /// The run of a resolved scene, its messages taken from `p`.
    fn finish(self, p: &mut Prepared) -> Run {
        Run {
            ids: self.wants_ids().then(|| IdTable::of(&self.scene, p)),
            layers: self.layer_names(),
            timings: self.timings,
            warnings: std::mem::take(&mut p.warnings),
            notes: std::mem::take(&mut p.notes),
            pipelines: Vec::new(),
            explain: None,
            triangles: p.triangle_count(),
            width: p.width,
            height: p.height,
        }
    }
}

/// Sets up `options.backend`; the milliseconds it took.
fn open_engine(options: &RenderOptions) -> Result<(Engine, f64)> {
    let t = Instant::now();
    let engine = match options.backend {
        Backend::Gpu => Engine::Gpu(gpu::GpuRenderer::new(&options.context_options()?)?),
        Backend::Cpu => Engine::Cpu,
        Backend::Analytic => Engine::Analytic,
    };
    Ok((engine, ms(t)))
}

/// `open()` on a thread of its own while the calling thread loads `scene` (as [`load`]
/// does); both results, for the caller to rank their errors.
pub(crate) fn load_beside<T: Send>(
    scene: &Scene,
    shading: Option<Shading>,
    reader: Reader,
    open: impl FnOnce() -> T + Send,
) -> (T, Result<Prepared>) {
    let open = std::sync::Mutex::new(Some(open));
    let run_open = || {
        open.lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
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
fn load(scene: &Scene, shading: Option<Shading>, reader: Reader) -> Result<Prepared> {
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
    fn reader(self) -> Reader {
        match self {
            Backend::Gpu => Reader::Gpu,
            Backend::Cpu | Backend::Analytic => Reader::Any,
        }
    }
}

/// `scene` with the size overrides of `options` applied.
fn sized(options: &RenderOptions, scene: &Scene) -> Scene {
    let mut scene = scene.clone();
    if let Some(w) = options.width {
        scene.output.width = w;
    }
    if let Some(h) = options.height {
        scene.output.height = h;
    }
    scene
}

/// The reference keeps f64 colour and depth per sample: refuse what cannot fit rather than
/// abort on allocation.
fn check_cpu_memory(p: &Prepared) -> Result<()> {
    let bytes = u64::from(p.width) * u64::from(p.height) * (u64::from(p.msaa) * 40 + 16);
    if bytes > CPU_MEMORY_LIMIT {
        return Err(Error::Usage(format!(
            "{}x{} with msaa {} needs {} GiB in the CPU reference (limit {} GiB): lower the resolution or msaa",
            p.width,
            p.height,
            p.msaa,
            bytes >> 30,
            CPU_MEMORY_LIMIT >> 30
        )));
    }
    Ok(())
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}
