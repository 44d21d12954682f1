//! One render on the backend chosen: the shared steps (size overrides, layers, set-up time)
//! and each backend's own (`run_gpu`, `run_cpu`, `run_analytic`).

use super::kept_scenes::{Kept, SceneKey};
use super::{ms, Engine, Renderer, CPU_MEMORY_LIMIT};
use crate::gpu::{self, PixelPool};
use crate::image::{Format, Image};
use crate::layers::{IdTable, LayerSpec, Layers};
use crate::report::{Explain, Timings};
use crate::scene::{Camera, Scene};
use crate::shading::Prepared;
use crate::{analytic, cpu, Error, Result};
use std::time::Instant;

/// What one run of the dispatch made, besides its images.
pub(super) struct Run {
    pub(super) timings: Timings,
    pub(super) warnings: Vec<String>,
    pub(super) notes: Vec<String>,
    pub(super) pipelines: Vec<gpu::PipelineInfo>,
    pub(super) explain: Option<Explain>,
    pub(super) triangles: usize,
    pub(super) width: u32,
    pub(super) height: u32,
    /// With an id layer, what the ids name.
    pub(super) ids: Option<IdTable>,
    pub(super) layers: Vec<&'static str>,
}

impl Renderer {
    /// The dispatch over the backends: renders `scene` (once at its own camera, or once per
    /// camera of `frames`) and hands each image to `sink`. Each backend's own steps are in
    /// its `run_*`; this owns only what they share: the size overrides, the layers asked
    /// for, the set-up time.
    pub(super) fn run(
        &self,
        scene: &Scene,
        format: Format,
        frames: Option<(&[Camera], &PixelPool)>,
        sink: &mut dyn FnMut(usize, Image, Layers) -> Result<()>,
    ) -> Result<Run> {
        let scene = self.sized(scene);
        let spec = self.layer_spec(&scene);
        spec.check()?;
        let job = Job {
            spec,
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
            Engine::Gpu(slot) => {
                let g = self.device(slot)?;
                let result = self.run_gpu(&g, job, sink);
                if result.as_ref().is_err_and(Error::loses_device) {
                    // The next render opens a new device; this one's error says why.
                    g.mark_lost();
                }
                result
            }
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
        Ok(job.finish_cpu(&p))
    }

    /// The GPU prepares the scene once (pipelines, geometry, frame slots) and renders one
    /// frame, or every camera with two frames in flight. A single frame of a scene that can
    /// be kept ([`super::kept_scenes`]) renders on the scene kept from its last render, or
    /// prepares it and keeps it.
    fn run_gpu(
        &self,
        g: &gpu::GpuRenderer,
        mut job: Job<'_>,
        sink: &mut dyn FnMut(usize, Image, Layers) -> Result<()>,
    ) -> Result<Run> {
        let Some((cameras, pool)) = job.frames else {
            return self.run_gpu_once(g, job, sink);
        };
        let (mut p, gpu_scene) = self.prepare_gpu(g, &mut job, 2)?;
        let mut gpu_scene = gpu_scene.with_pixel_pool(pool.clone());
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
        Ok(job.finish(&p, &gpu_scene))
    }

    /// One frame at the scene's own camera, on a kept scene where there is one.
    fn run_gpu_once(
        &self,
        g: &gpu::GpuRenderer,
        mut job: Job<'_>,
        sink: &mut dyn FnMut(usize, Image, Layers) -> Result<()>,
    ) -> Result<Run> {
        let key = self
            .kept
            .enabled()
            .then(|| SceneKey::of(&job.scene, job.format, &job.spec))
            .flatten();
        let kept = key.as_ref().and_then(|k| self.kept.take(k));
        let (p, mut gpu_scene) = match kept.filter(|k| k.scene.made_by(g)) {
            Some(k) => {
                let mut p = k.prepared;
                p.set_camera(&job.scene.camera);
                (p, k.scene)
            }
            None => {
                let (p, scene) = self.prepare_gpu(g, &mut job, 1)?;
                (p, scene.detach())
            }
        };
        // A scene whose frame failed is let go, not kept: what failed may be in it.
        let frame = gpu_scene.render(&p)?;
        job.timings.gpu = frame.timings.gpu;
        job.timings.draw = frame.timings.frame - frame.timings.readback;
        job.timings.readback = frame.timings.readback;
        let run = job.finish(&p, &gpu_scene);
        if let Some(key) = key {
            self.kept.keep(Kept::new(key, p, gpu_scene));
        }
        sink(0, frame.image, frame.layers)?;
        Ok(run)
    }

    /// Resolves the job's scene and prepares it on `g` with `slots` frame slots; the
    /// set-up's times go in the job's.
    fn prepare_gpu<'g>(
        &self,
        g: &'g gpu::GpuRenderer,
        job: &mut Job<'_>,
        slots: usize,
    ) -> Result<(Prepared, gpu::GpuScene<'g>)> {
        let mut p = self.resolve(&job.scene)?;
        job.timings.load = p.load_ms;
        let gpu_scene = g.prepare_with(
            &p,
            &gpu::PrepareOptions {
                format: job.format,
                specialize: !self.options.no_specialize,
                slots,
                cull: !self.options.no_cull,
                layers: job.spec.clone(),
                reuse_pipelines: job.frames.is_none(),
            },
        )?;
        // The GPU scene holds all it needs: the meshes would lie beneath every frame's
        // storage.
        p.release_meshes();
        job.timings.pipelines = gpu_scene.timings.pipelines;
        job.timings.upload = gpu_scene.timings.upload + gpu_scene.timings.targets;
        Ok((p, gpu_scene))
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

    /// The run of a resolved scene, with `p`'s messages (a kept scene's, on every render of
    /// it).
    fn finish_cpu(self, p: &Prepared) -> Run {
        Run {
            ids: self.wants_ids().then(|| IdTable::of(&self.scene, p)),
            layers: self.layer_names(),
            timings: self.timings,
            warnings: p.warnings.clone(),
            notes: p.notes.clone(),
            pipelines: Vec::new(),
            explain: None,
            triangles: p.triangle_count(),
            width: p.width,
            height: p.height,
        }
    }

    /// [`Job::finish_cpu`] with what the GPU scene built.
    fn finish(self, p: &Prepared, gpu_scene: &gpu::GpuScene<'_>) -> Run {
        Run {
            pipelines: gpu_scene.plan.pipelines.clone(),
            explain: Some(Explain::from(&gpu_scene.plan)),
            ..self.finish_cpu(p)
        }
    }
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
