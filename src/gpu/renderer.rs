//! Rendering on the GPU: a [`GpuRenderer`] per device, a [`GpuScene`] per scene (pipelines,
//! geometry and frame slots built once), frames rendered many times.

use super::bindings::{BINDING_TANGENTS, BINDING_UVS};
use super::cache::PipelineCache;
use super::commands::OneShots;
use super::context::{ContextOptions, Device, DeviceInfo};
use super::culling::{Culling, ObjectCulling};
use super::features::{self, specialization_json, Features, ResourceInfo};
use super::frame::{FrameSlot, TargetDesc};
use super::geometry::{Draw, Geometry, Uploaded};
use super::kept_pipelines::{KeptPipelines, KEPT_PIPELINES};
use super::layer_targets::LayerOutputs;
use super::layout::{DrawConstants, GpuLight, GpuObject};
use super::pass::{split_draws, LayerPass, Pass, Readback};
use super::pipeline::{Layout, Pipeline, PipelineDesc};
use super::pixel_pool::{PixelPool, Rows};
use super::shadow::ShadowPipelines;
use super::textures::SceneTextures;
use crate::image::{Format, Image as OutImage};
use crate::layers::{LayerSpec, Layers};
use crate::scene::{Encoding, Shading};
use crate::shading::shadow_views::{self, Layout as ViewLayout};
use crate::shading::Prepared;
use crate::{Error, Result};
use ash::vk;
use serde::Serialize;
use std::marker::PhantomData;
use std::sync::Arc;
use std::time::Instant;

/// A pipeline as built for a scene, for the report.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct PipelineInfo {
    /// "flat", "gouraud" or "phong".
    pub shading: &'static str,
    /// "perspective" or "screen".
    pub interpolation: &'static str,
    /// The specialization constants it was built with.
    pub specialization: serde_json::Value,
    /// Whether it is the textured build (for materials with a map); absent when not.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub textured: bool,
}

/// What a scene made on the GPU and what it left out, for `--explain` and the report.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Plan {
    /// The pipelines built.
    pub pipelines: Vec<PipelineInfo>,
    /// Every buffer and image created.
    pub resources: Vec<ResourceInfo>,
    /// What the scene does not need, and why it was not made.
    pub left_out: Vec<String>,
    /// The pipeline cache file, if persistent, and how many bytes of it were valid at start.
    pub pipeline_cache: Option<(String, usize)>,
    /// Per object: how many triangles the first frame left out, or why none.
    pub culling: Vec<ObjectCulling>,
    /// Which memory path ran: "staged" (device-local buffers through a staging copy, an
    /// optimal-tiled target copied to a readback buffer) or "host" (written and read in
    /// place in host-visible memory).
    pub memory: &'static str,
    /// The shadow maps the last frame read, per light with shadows that has any; empty
    /// where it drew without shadows.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub shadow_maps: Vec<ShadowMapInfo>,
}

/// The shadow maps of one light in a frame, for `--explain` and the report.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ShadowMapInfo {
    /// The light's index in `[[light]]`.
    pub light: u32,
    /// How many maps were read (a view each: one per point source, or a cube's faces).
    pub maps: usize,
    /// Of its point sources, how many have six cube faces rather than one view.
    pub cubes: usize,
    /// Texels per side of its maps.
    pub resolution: u32,
}

/// The [`ShadowMapInfo`] of each light in `plan` (of the frame of `p`).
fn shadow_map_info(p: &Prepared, plan: &shadow_views::Plan) -> Vec<ShadowMapInfo> {
    let mut out: Vec<ShadowMapInfo> = Vec::new();
    for s in &plan.samples {
        let light = p.lights[s.sample].light;
        let resolution = s
            .faces
            .iter()
            .flatten()
            .map(|f| f.view.resolution)
            .max()
            .unwrap_or(0);
        let cube = usize::from(s.layout == ViewLayout::Cube);
        match out.iter_mut().find(|i| i.light == light) {
            Some(i) => {
                i.maps += s.count();
                i.cubes += cube;
                i.resolution = i.resolution.max(resolution);
            }
            None => out.push(ShadowMapInfo {
                light,
                maps: s.count(),
                cubes: cube,
                resolution,
            }),
        }
    }
    out
}

/// The shadow views of the frame of `p` with `features`: none where no light has shadows.
fn shadow_plan(features: &Features, p: &Prepared) -> shadow_views::Plan {
    match features.shadows {
        Some(_) => shadow_views::plan(p),
        None => shadow_views::Plan::default(),
    }
}

/// Set-up costs of a scene, in milliseconds.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct SceneTimings {
    /// Building the pipelines.
    pub pipelines: f64,
    /// Building vertex data and copying it to the device through the staging buffer.
    pub upload: f64,
    /// Creating targets, uniform and readback buffers.
    pub targets: f64,
}

/// Where one frame's time went, in milliseconds.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct FrameTimings {
    /// Drawing, by timestamp queries (`None` where the queue has no timestamps).
    pub gpu: Option<f64>,
    /// From recording the frame to its pixels in host memory.
    pub frame: f64,
    /// Copying the pixels out of the mapped readback buffer.
    pub readback: f64,
}

/// One rendered frame.
pub struct GpuFrame {
    /// The image, row 0 at the top.
    pub image: OutImage,
    /// The layers the scene was prepared with ([`PrepareOptions::layers`]), in that order.
    pub layers: Layers,
    /// Timings.
    pub timings: FrameTimings,
}

/// How [`GpuRenderer::prepare_with`] builds a scene.
#[derive(Clone, Debug)]
pub struct PrepareOptions {
    /// The output format (PNG: 8-bit targets; EXR: float targets).
    pub format: Format,
    /// Scene-specialized pipelines (`false`: the generic ones, as `--no-specialize`).
    pub specialize: bool,
    /// Frame slots: 1 for frames one at a time, 2 to have one in flight while another is
    /// read back.
    pub slots: usize,
    /// Leave out back faces that cannot be seen (`false`: `--no-cull`, every triangle
    /// drawn). The images are the same either way.
    pub cull: bool,
    /// The layers rendered besides colour; each adds its own attachment and readback, and
    /// none (the default) adds nothing.
    pub layers: LayerSpec,
    /// Take pipelines this renderer built for earlier scenes, and keep those built now for
    /// later ones (at most [`KEPT_PIPELINES`], least recently used let go first).
    /// [`crate::Renderer`] does; `false` builds every pipeline afresh, as `sheen bench`
    /// needs to time the builds.
    pub reuse_pipelines: bool,
}

/// A Vulkan device ready to render scenes.
///
/// `Send + Sync`, and correct when shared: every method takes `&self`, and what Vulkan
/// requires to be externally synchronized is locked or owned inside (the queue and the
/// allocator behind locks, a command pool per frame slot or per one-off submission, the
/// pipeline cache internally synchronized by the driver). Threads that render at once each
/// make their own [`GpuScene`]s.
pub struct GpuRenderer {
    /// First, so that kept pipelines go before the layout they were built with.
    kept: KeptPipelines,
    cache: PipelineCache,
    one_shots: OneShots,
    /// Shared with every scene prepared here, which may outlive a borrow of the renderer
    /// ([`GpuScene::detach`]).
    layout: Arc<Layout>,
    validate: bool,
    /// Pipelines built on this device so far, for a long run to see that none is built
    /// again once every kind of scene was rendered ([`GpuRenderer::pipelines_built`]).
    built: std::sync::atomic::AtomicU64,
    device: Arc<Device>,
}

const _: () = {
    const fn shared<T: Send + Sync>() {}
    shared::<GpuRenderer>();
    shared::<GpuScene<'static>>();
};

impl GpuRenderer {
    /// Creates the instance, the device and the pipeline cache.
    pub fn new(options: &ContextOptions) -> Result<Self> {
        let device = Device::new(options)?;
        let renderer = GpuRenderer {
            kept: KeptPipelines::new(KEPT_PIPELINES),
            cache: PipelineCache::new(&device, options.pipeline_cache)?,
            one_shots: OneShots::new(&device),
            layout: Arc::new(Layout::new(&device)?),
            validate: options.validate,
            built: Default::default(),
            device,
        };
        renderer.check_validation()?;
        Ok(renderer)
    }

    /// The device in use.
    pub fn device_info(&self) -> &DeviceInfo {
        &self.device.info
    }

    /// The Vulkan objects this device has alive now, by kind, and the device memory its
    /// allocator holds: a long run reads these to show that nothing accumulates.
    pub fn live_objects(&self) -> super::LiveObjects {
        let report = self.device.allocator().generate_report();
        super::LiveObjects {
            idle_commands: self.one_shots.idle() as i64,
            ..self
                .device
                .live
                .snapshot(report.total_allocated_bytes, report.total_capacity_bytes)
        }
    }

    /// The device's largest device-local memory heap, bytes (the host's memory for a CPU
    /// device): a scene whose targets need more is refused before anything is allocated.
    pub fn device_memory_bytes(&self) -> u64 {
        self.device.memory_bytes
    }

    /// Whether the device was lost (`VK_ERROR_DEVICE_LOST`) or hung past the GPU timeout:
    /// nothing more renders here, and [`crate::Renderer`] opens a new device.
    pub fn is_lost(&self) -> bool {
        self.device.is_lost()
    }

    /// Marks the device lost, as a render that met `VK_ERROR_DEVICE_LOST` does.
    pub fn mark_lost(&self) {
        self.device.mark_lost();
    }

    /// Arms a failure point, for trying error handling without a failing device: the
    /// `n`-th step from now (0: the next) named `step` (any step where `None`) fails with
    /// `kind`, once. The steps are the Vulkan calls' names (`vkQueueSubmit`,
    /// `vkWaitForFences`, `vkCreateImage`, ...) and `allocate buffer memory` /
    /// `allocate image memory`; docs/reliability.md lists them. `SHEEN_FAULT` arms a
    /// process's first device the same way.
    pub fn arm_fault(&self, kind: super::FaultKind, step: Option<&str>, n: u32) {
        self.device
            .faults
            .arm_at(kind, step.map(str::to_string), i64::from(n));
    }

    /// The step an armed fault failed, once it has.
    pub fn fault_hit(&self) -> Option<&'static str> {
        self.device.faults.hit()
    }

    /// How many pipelines are kept for later scenes now (at most [`KEPT_PIPELINES`]).
    pub fn kept_pipelines(&self) -> usize {
        self.kept.len()
    }

    /// How many pipelines this device has built, kept or not.
    pub fn pipelines_built(&self) -> u64 {
        self.built.load(std::sync::atomic::Ordering::Relaxed)
    }

    /// Whether this device's pipelines hide their uniform branches from the driver
    /// (lavapipe: `gpu::quirks`).
    pub fn hides_uniform_branches(&self) -> bool {
        self.device.opaque_uniforms
    }

    /// `(subTexelPrecisionBits, mipmapPrecisionBits)`: how finely the device's sampler
    /// weighs texels and mip levels, from which the bound of its agreement with the f64
    /// sampler follows ([`crate::shading::sampler::subtexel_bound`]).
    pub fn texture_precision(&self) -> (u32, u32) {
        let l = &self.device.properties.limits;
        (l.sub_texel_precision_bits, l.mipmap_precision_bits)
    }

    /// Supported sample counts for colour and depth together.
    pub fn supported_msaa(&self) -> Vec<u32> {
        let counts = self.device.sample_counts();
        [1u32, 2, 4, 8]
            .into_iter()
            .filter(|n| counts.contains(vk::SampleCountFlags::from_raw(*n)))
            .collect()
    }

    /// Fails with the validation layer's messages, if it is on and said anything.
    pub fn check_validation(&self) -> Result<()> {
        check_validation(&self.device, self.validate)
    }

    /// Renders `p` once (set-up included) into an image for `format`.
    pub fn render(&self, p: &Prepared, format: Format) -> Result<(GpuFrame, SceneTimings, Plan)> {
        let mut scene = self.prepare(p, format, true, 1)?;
        let frame = scene.render(p)?;
        Ok((frame, scene.timings, scene.plan.clone()))
    }

    /// Builds one pipeline per description, each on its own thread when there are several:
    /// shader compilation is most of the cost on every driver, `vkCreateGraphicsPipelines`
    /// may be called from several threads at once, and the pipeline cache is internally
    /// synchronized. The default scene's three pipelines took 19-20 ms one after another on
    /// lavapipe and 11-16 ms this way on two cores.
    fn build_pipelines(&self, descs: Vec<PipelineDesc>) -> Result<Vec<Pipeline>> {
        self.built
            .fetch_add(descs.len() as u64, std::sync::atomic::Ordering::Relaxed);
        let device = &self.device;
        let build = |desc| Pipeline::new(device, &self.layout, desc, self.cache.raw());
        if descs.len() < 2 {
            return descs.into_iter().map(build).collect();
        }
        std::thread::scope(|scope| {
            let handles: Vec<_> = descs
                .into_iter()
                .map(|desc| scope.spawn(move || build(desc)))
                .collect();
            handles
                .into_iter()
                .map(|h| {
                    h.join().unwrap_or_else(|_| {
                        Err(Error::Usage("a pipeline-building thread panicked".into()))
                    })
                })
                .collect()
        })
    }

    /// Builds what `p` needs: pipelines (specialized unless `specialize` is false),
    /// geometry, and `slots` frame slots (2 lets a frame render while the previous one is
    /// read back).
    pub fn prepare(
        &self,
        p: &Prepared,
        format: Format,
        specialize: bool,
        slots: usize,
    ) -> Result<GpuScene<'_>> {
        self.prepare_with(
            p,
            &PrepareOptions {
                format,
                specialize,
                slots,
                cull: true,
                layers: LayerSpec::default(),
                reuse_pipelines: false,
            },
        )
    }

    /// [`GpuRenderer::prepare`] with every choice spelled out.
    pub fn prepare_with(&self, p: &Prepared, o: &PrepareOptions) -> Result<GpuScene<'_>> {
        let result = self.prepare_inner(p, o);
        self.check_validation()?;
        result
    }

    /// Builds `features`' pipelines for `target` and uploads `p`'s geometry, with the time
    /// each took.
    fn build_and_upload(
        &self,
        p: &Prepared,
        features: &Features,
        target: &TargetDesc,
        reuse: bool,
        shadowed: bool,
    ) -> Result<Built> {
        let device = &self.device;
        let t = Instant::now();
        let descs = pipeline_descs(features, target, shadowed);
        let (pipelines, built) = if reuse {
            self.kept
                .get_or_build(&descs, |missing| self.build_pipelines(missing))?
        } else {
            let n = descs.len();
            let fresh = self.build_pipelines(descs)?;
            (fresh.into_iter().map(Arc::new).collect(), n)
        };
        let pipelines_ms = ms(t);
        if built > 0 {
            // A cache that cannot be saved only costs the next run its warm start, so it is
            // reported only where the user chose the folder (SHEEN_CACHE_DIR).
            if let Err(e) = self.cache.save() {
                if std::env::var_os("SHEEN_CACHE_DIR").is_some() {
                    eprintln!(
                        "sheen: warning: pipeline cache not saved ({e}); the next run starts cold"
                    );
                }
            }
        }

        let t = Instant::now();
        let uploaded = Geometry::build(p).upload(device, &self.one_shots)?;
        let textures = SceneTextures::new(device, &self.layout, &self.one_shots, p)?;
        let upload_ms = ms(t);
        Ok((pipelines, pipelines_ms, (uploaded, textures), upload_ms))
    }

    fn prepare_inner(&self, p: &Prepared, o: &PrepareOptions) -> Result<GpuScene<'_>> {
        let PrepareOptions {
            format,
            specialize,
            slots,
            cull,
            ref layers,
            reuse_pipelines,
        } = *o;
        let device = &self.device;
        let supported = self.supported_msaa();
        if !supported.contains(&p.msaa) {
            return Err(Error::Usage(format!(
                "output.msaa = {}: {} supports {:?}",
                p.msaa, device.info.name, supported
            )));
        }
        let max = device.properties.limits.max_image_dimension2_d;
        if p.width > max || p.height > max {
            return Err(Error::Usage(format!(
                "{}x{}: {} supports images up to {max}x{max}",
                p.width, p.height, device.info.name
            )));
        }
        let range = u64::from(device.properties.limits.max_storage_buffer_range);
        let light_bytes = (p.lights.len() * std::mem::size_of::<GpuLight>()) as u64;
        if light_bytes > range {
            return Err(Error::Usage(format!(
                "{} light samples need {light_bytes} bytes; {} allows {range} in one storage buffer: lower the lights' samples",
                p.lights.len(),
                device.info.name
            )));
        }
        let object_bytes = (p.objects.len() * std::mem::size_of::<GpuObject>()) as u64;
        if object_bytes > range {
            return Err(Error::Usage(format!(
                "{} objects exceed {}'s storage buffer range of {range} bytes",
                p.objects.len(),
                device.info.name
            )));
        }
        let color_format = match (format, p.encoding) {
            (Format::Exr, _) => vk::Format::R32G32B32A32_SFLOAT,
            (Format::Png, Encoding::Linear) => vk::Format::R8G8B8A8_UNORM,
            (Format::Png, Encoding::Srgb) => vk::Format::R8G8B8A8_SRGB,
        };
        let features = features::derive(p, specialize);
        if let crate::scene::ShadowResolution::Texels(n) = p.shadow_settings.resolution {
            let max = device.properties.limits.max_image_dimension2_d;
            if features.shadows.is_some() && n > max {
                return Err(Error::Usage(format!(
                    "shadows.resolution: {n} exceeds {}'s maxImageDimension2D ({max})",
                    device.info.name
                )));
            }
        }
        // The first frame's shadow views choose which builds are made now; a later frame
        // that needs the others builds them then.
        let shadow_plan = shadow_plan(&features, p);
        let shadowed = shadow_plan.view_count() > 0;
        let mut left_out = features.left_out.clone();
        left_out.extend(shadow_plan.left_out.iter().cloned());
        if features.shadows.is_some() && !shadowed {
            left_out.push(
                "shadow pass and shadowed pipelines: no caster can shadow a receiver the camera sees, so the frame is drawn as without shadows"
                    .into(),
            );
        }
        if format == Format::Png {
            left_out.push("float colour target: the output is PNG".into());
        }
        let target = TargetDesc {
            width: p.width,
            height: p.height,
            color_format,
            depth_format: features.depth.then_some(vk::Format::D32_SFLOAT),
            samples: vk::SampleCountFlags::from_raw(p.msaa),
            texel_bytes: if format == Format::Exr { 16 } else { 4 },
            layers: LayerOutputs::of(layers)?,
        };
        if target.layers.count == 0 {
            left_out.push("layer attachments and their readback: only colour is asked for".into());
        }
        fits(&target, slots.max(1), self.device.memory_bytes)?;

        // The back faces to leave out are chosen on a thread of their own while the
        // pipelines build and the geometry uploads: it reads only the scene.
        // Culling's scratch goes back whole when freed, before the first frame.
        let mapped = super::host::map_large_blocks();
        let (culling, built) = std::thread::scope(|sc| {
            let culling = sc.spawn(|| Culling::new(p, cull));
            let built = self.build_and_upload(p, &features, &target, reuse_pipelines, shadowed);
            (culling.join(), built)
        });
        let culling = culling.unwrap_or_else(|panic| std::panic::resume_unwind(panic));
        let (pipelines, pipelines_ms, (uploaded, textures), upload_ms) = built?;
        let mut resources = uploaded.describe();
        resources.extend(textures.describe());
        let shadow_pipelines =
            ShadowPipelines::new(device, &self.layout, p, features.shadows.is_some())?;
        if device.host_memory {
            left_out.push(
                "staging buffer and copy for vertices and indices: the host memory path \
                 writes them in place (a CPU device's memory is host memory)"
                    .into(),
            );
        }

        left_out.extend(culling.none_possible());
        let t = Instant::now();
        let mut slots = (0..slots.max(1))
            .map(|_| {
                FrameSlot::new(
                    device,
                    &self.layout,
                    &target,
                    p.lights.len(),
                    p.objects.len(),
                    &culling,
                    features.shadows.is_some(),
                    &mut resources,
                )
            })
            .collect::<Result<Vec<_>>>()?;
        // The first frame's triangles are chosen now, for the plan; that frame finds them
        // written.
        let culling_report = match &mut slots[0].culled {
            Some(c) => {
                c.update(&culling, p)?;
                c.report.clone()
            }
            None => culling.report(p),
        };
        if slots.iter().all(|s| s.readback.is_none()) {
            left_out.push(
                "readback buffer and copy: the host memory path renders into host memory, \
                 read in place"
                    .into(),
            );
        }
        let targets_ms = ms(t);
        // Uploaded and chosen: from here on the process renders frames.
        drop(mapped);
        let plan = Plan {
            pipelines: pipelines
                .iter()
                .map(|pl| PipelineInfo {
                    shading: pl.desc.shading.name(),
                    interpolation: pl.desc.interpolation.name(),
                    specialization: specialization_json(&pl.desc.specialization),
                    textured: pl.desc.textured,
                })
                .collect(),
            resources,
            left_out,
            pipeline_cache: self
                .cache
                .path()
                .map(|path| (path.display().to_string(), self.cache.loaded_bytes)),
            culling: culling_report,
            memory: if device.host_memory { "host" } else { "staged" },
            shadow_maps: shadow_map_info(p, &shadow_plan),
        };
        Ok(GpuScene {
            slots,
            culling,
            pipelines,
            alternate: Vec::new(),
            shadowed,
            shadow_pipelines,
            uploaded,
            textures,
            features,
            target,
            format,
            timings: SceneTimings {
                pipelines: pipelines_ms,
                upload: upload_ms,
                targets: targets_ms,
            },
            plan,
            next: 0,
            timing: true,
            splitting: Splitting::First(passes_for(device, p.triangle_count())),
            draw_constants: p
                .objects
                .iter()
                .zip(0..)
                .map(|(o, i)| {
                    o.parts
                        .iter()
                        .map(|part| {
                            DrawConstants::new(i, &part.material, part.material_id)
                                .with_texture(part.texture.as_ref())
                                .with_receive_shadows(o.receive_shadows)
                        })
                        .collect()
                })
                .collect(),
            pool: PixelPool::default(),
            device: self.device.clone(),
            layout: self.layout.clone(),
            validate: self.validate,
            renderer: PhantomData,
        })
    }
}

/// The pipelines of `features` for `target`: their `_SHADOWED` builds where `shadowed`.
fn pipeline_descs(features: &Features, target: &TargetDesc, shadowed: bool) -> Vec<PipelineDesc> {
    features
        .pipelines
        .iter()
        .map(|k| {
            let (key, shadows) = k.with_shadows(features.shadows.filter(|_| shadowed));
            PipelineDesc {
                shading: key.shading,
                interpolation: key.interpolation,
                color_format: target.color_format,
                depth_format: target.depth_format,
                samples: target.samples,
                specialization: key.specialization,
                layers: target.layers,
                textured: key.textured,
                shadows,
            }
        })
        .collect()
}

/// What [`GpuRenderer::build_and_upload`] made: the pipelines and the milliseconds they
/// took, the geometry and textures and the milliseconds their upload took.
type Built = (Vec<Arc<Pipeline>>, f64, (Uploaded, SceneTextures), f64);

/// Triangles a render pass of a frame on a CPU device, where it pays to split one: at
/// 500k triangles and 1920x1080, frames took 128 ms in one pass, 108 in 8, 98 in 16 and
/// 103 in 32 (medians of 6, the built-in sphere).
const TRIANGLES_PER_PASS: usize = 25_000;

/// How many render passes the first frame of `triangles` triangles is split over on
/// `device`.
///
/// lavapipe bins a pass's triangles into storage it takes fresh for the first frame (page
/// by page, 11,000 page faults at 500k triangles) and keeps for the next; a pass of a
/// sixteenth of the triangles needs a sixteenth of it. Later frames find it kept, and the
/// passes' own cost shows: 76.7 ms a frame in 16 passes against 59.4 in one (`sheen bench`,
/// medians of 4). So only the first frame is split. On a GPU, one pass.
fn passes_for(device: &Device, triangles: usize) -> u32 {
    if device.info.kind == "cpu" {
        triangles.div_ceil(TRIANGLES_PER_PASS).clamp(1, 16) as u32
    } else {
        1
    }
}

/// One draw of a frame as recorded: what it binds and the index range it draws (the
/// triangles culling chose, where it chose).
struct Bound<'a> {
    draw: &'a Draw,
    /// Into the scene's pipelines.
    pipeline: usize,
    vertices: vk::Buffer,
    /// A textured draw's coordinates (vertex binding 1), tangents (binding 2, Phong) and its
    /// maps' set (set 1).
    texture: Option<(vk::Buffer, Option<vk::Buffer>, vk::DescriptorSet)>,
    indices: vk::Buffer,
    first_index: u32,
    index_count: u32,
}

/// How a scene's frames are split over render passes.
#[derive(Clone, Copy, Debug)]
enum Splitting {
    /// The device's choice ([`passes_for`]): the next frame in this many, later ones in one.
    First(u32),
    /// Every frame in this many ([`GpuScene::set_passes`]).
    Every(u32),
}

/// Refuses, before anything is allocated, targets that cannot fit the device's largest
/// device-local heap, with what they need and what it has.
fn fits(target: &TargetDesc, slots: usize, heap: u64) -> Result<()> {
    let needs = target.slot_bytes() * slots as u64;
    if heap > 0 && needs > heap {
        let gib = |b: u64| b as f64 / f64::from(1u32 << 30);
        return Err(Error::Usage(format!(
            "{}x{} with msaa {} and {} layer(s) needs {:.1} GiB of device memory for its targets ({slots} frame slot(s)); the device has {:.1} GiB: lower the resolution, msaa or layers",
            target.width,
            target.height,
            target.samples.as_raw(),
            target.layers.count,
            gib(needs),
            gib(heap)
        )));
    }
    Ok(())
}

/// A scene on the GPU: its pipelines, geometry and frame slots. Render it as often as you
/// like; between frames only the camera may change (see [`Prepared::set_camera`]).
pub struct GpuScene<'r> {
    // Declared first: frame slots (and their command buffers) go before what they draw.
    slots: Vec<FrameSlot>,
    /// Which objects' hidden back faces can be left out, and where their indices go.
    culling: Culling,
    /// The pipelines frames draw with now: the `_SHADOWED` builds where `shadowed`.
    pipelines: Vec<Arc<Pipeline>>,
    /// The other builds, once a frame has needed them (empty before).
    alternate: Vec<Arc<Pipeline>>,
    /// Whether `pipelines` are the shadowed builds.
    shadowed: bool,
    /// The shadow pass's depth-only pipelines (none where no light has shadows).
    shadow_pipelines: ShadowPipelines,
    uploaded: Uploaded,
    /// The textured parts' maps, samplers and sets (none for an untextured scene).
    textures: SceneTextures,
    features: Features,
    target: TargetDesc,
    format: Format,
    /// Set-up costs.
    pub timings: SceneTimings,
    /// What was built and left out.
    pub plan: Plan,
    next: usize,
    /// The push constants of each object's parts; materials, like lights, are fixed once
    /// prepared.
    draw_constants: Vec<Vec<DrawConstants>>,
    pool: PixelPool,
    /// Whether frames record timestamp queries (see [`GpuScene::set_timing`]).
    timing: bool,
    /// How the next frames' draws are split over render passes.
    splitting: Splitting,
    // Last: what the slots, pipelines and buffers above were made on.
    layout: Arc<Layout>,
    device: Arc<Device>,
    validate: bool,
    /// Prepared by this renderer; [`GpuScene::detach`] lets it outlive the borrow.
    renderer: PhantomData<&'r GpuRenderer>,
}

impl<'r> GpuScene<'r> {
    /// The same scene, free of the borrow of its renderer: it holds the device and layout it
    /// was made with, so a cache beside the renderer ([`crate::Renderer`]'s kept scenes) can
    /// hold it across renders. Drop it before the renderer only if you like: the device
    /// lives until the last scene made on it is gone.
    pub fn detach(self) -> GpuScene<'static> {
        GpuScene {
            slots: self.slots,
            culling: self.culling,
            pipelines: self.pipelines,
            alternate: self.alternate,
            shadowed: self.shadowed,
            shadow_pipelines: self.shadow_pipelines,
            uploaded: self.uploaded,
            textures: self.textures,
            features: self.features,
            target: self.target,
            format: self.format,
            timings: self.timings,
            plan: self.plan,
            next: self.next,
            draw_constants: self.draw_constants,
            pool: self.pool,
            timing: self.timing,
            splitting: self.splitting,
            layout: self.layout,
            device: self.device,
            validate: self.validate,
            renderer: PhantomData,
        }
    }

    /// Whether `renderer` made this scene (its device is the renderer's).
    pub fn made_by(&self, renderer: &GpuRenderer) -> bool {
        Arc::ptr_eq(&self.device, &renderer.device)
    }

    /// Device memory the scene holds, bytes: its frame slots' targets and buffers, and its
    /// geometry. What a cache of scenes bounds.
    pub fn device_bytes(&self) -> u64 {
        let geometry: u64 = [
            &self.uploaded.smooth_vertices,
            &self.uploaded.smooth_indices,
            &self.uploaded.flat_vertices,
            &self.uploaded.flat_indices,
            &self.uploaded.smooth_uvs,
            &self.uploaded.flat_uvs,
            &self.uploaded.smooth_tangents,
        ]
        .into_iter()
        .flatten()
        .map(|b| b.len())
        .sum();
        let shadows: u64 = self
            .slots
            .iter()
            .filter_map(|s| s.shadows.as_ref())
            .map(|s| s.bytes())
            .sum();
        self.target.slot_bytes() * self.slots.len() as u64
            + geometry
            + self.textures.bytes
            + shadows
    }
}

impl GpuScene<'_> {
    /// The pool this scene's frames take their pixel buffers from. Give finished images back
    /// with [`PixelPool::recycle`] (from any thread) and later frames reuse their memory.
    pub fn pixel_pool(&self) -> PixelPool {
        self.pool.clone()
    }

    /// Takes pixel buffers from `pool` instead, one made before the scene was (a writer thread
    /// may already hold it).
    pub fn with_pixel_pool(mut self, pool: PixelPool) -> Self {
        self.pool = pool;
        self
    }

    /// Whether later frames time their drawing with timestamp queries (on by default, where
    /// the queue has them; [`FrameTimings::gpu`] is `None` without). On lavapipe each
    /// timestamp ends a rasterizer batch and waits for it, 0.15-0.3 ms of a 2 ms frame, so
    /// batches and throughput measurements that report no GPU time turn them off.
    pub fn set_timing(&mut self, on: bool) {
        self.timing = on;
    }

    /// Splits each frame's draws over `passes` render passes (at most; 1 draws them in one),
    /// in place of the device's choice: on a CPU device the first frame in one pass per
    /// 25,000 of the scene's triangles, up to 16, and later frames in one; on a GPU one.
    /// Images are the same bit for bit.
    pub fn set_passes(&mut self, passes: u32) {
        self.splitting = Splitting::Every(passes.max(1));
    }

    /// Renders one frame of `p` and waits for it.
    pub fn render(&mut self, p: &Prepared) -> Result<GpuFrame> {
        let slot = self.next % self.slots.len();
        self.next += 1;
        let result = self
            .harvest(slot)
            .and_then(|_| self.submit(slot, 0, p))
            .and_then(|_| self.harvest(slot));
        check_validation(&self.device, self.validate)?;
        // The plan's culling is this frame's: a scene rendered again from another camera
        // (a kept scene) leaves out other triangles.
        self.plan.culling = match &self.slots[slot].culled {
            Some(c) => c.report.clone(),
            None => self.culling.report(p),
        };
        result?
            .map(|(_, f)| f)
            .ok_or_else(|| Error::Usage("no frame was rendered".into()))
    }

    /// Renders `count` frames, frame `k` from `p` after `update(k, p)` (which may move the
    /// camera), handing each finished frame to
    /// `sink` in order. With two slots, frame k+1 is recorded and submitted before frame k is
    /// read back, so the device works while the host converts and encodes.
    pub fn render_frames(
        &mut self,
        count: usize,
        p: &mut Prepared,
        mut update: impl FnMut(usize, &mut Prepared) -> Result<()>,
        mut sink: impl FnMut(usize, GpuFrame) -> Result<()>,
    ) -> Result<()> {
        let result = (|| {
            for k in 0..count {
                let slot = self.next % self.slots.len();
                self.next += 1;
                if let Some(done) = self.harvest(slot)? {
                    sink(done.0, done.1)?;
                }
                update(k, p)?;
                self.submit(slot, k, p)?;
            }
            // Drain in submission order.
            let n = self.slots.len();
            for i in 0..n {
                let slot = (self.next + i) % n;
                if let Some(done) = self.harvest(slot)? {
                    sink(done.0, done.1)?;
                }
            }
            Ok(())
        })();
        if result.is_err() {
            // Frames still in flight are abandoned: wait for them so the scene can render
            // again (dropping it would wait too).
            for s in &mut self.slots {
                if s.in_flight.take().is_some() {
                    let _ = s.commands.wait();
                }
            }
        }
        check_validation(&self.device, self.validate)?;
        result
    }

    /// Makes the pipelines frames draw with the shadowed builds (`shadowed`) or the others,
    /// building those where no frame has needed them yet. Frames in flight keep what they
    /// bound: both sets stay alive.
    fn switch_pipelines(&mut self, shadowed: bool) -> Result<()> {
        if self.alternate.is_empty() {
            let descs = pipeline_descs(&self.features, &self.target, shadowed);
            self.alternate = descs
                .into_iter()
                .map(|d| {
                    Pipeline::new(&self.device, &self.layout, d, vk::PipelineCache::null())
                        .map(Arc::new)
                })
                .collect::<Result<_>>()?;
        }
        std::mem::swap(&mut self.pipelines, &mut self.alternate);
        self.shadowed = shadowed;
        Ok(())
    }

    fn submit(&mut self, slot: usize, k: usize, p: &Prepared) -> Result<()> {
        let start = Instant::now();
        // The frame's shadow views: with none (no light has shadows, or none can fall on
        // what the camera sees), no map is made and the unshadowed builds draw it.
        let shadow_plan = shadow_plan(&self.features, p);
        let shadowed = shadow_plan.view_count() > 0;
        if shadowed != self.shadowed {
            self.switch_pipelines(shadowed)?;
        }
        self.plan.shadow_maps = shadow_map_info(p, &shadow_plan);
        let device = &*self.device;
        let layout = &*self.layout;
        let raw = &device.raw;
        let s = &mut self.slots[slot];
        s.write_uniforms(p)?;
        let render_maps = match (&mut s.shadows, shadowed) {
            (Some(maps), true) => {
                let render = maps.update(&self.device, &shadow_plan, p)?;
                // The maps as this frame has them, for --explain and the report.
                self.plan.resources.retain(|r| r.name != "shadow maps");
                self.plan.resources.extend(maps.describe());
                render
            }
            _ => false,
        };
        if let Some(c) = &mut s.culled {
            c.update(&self.culling, p)?;
        }
        let timestamps = s.timestamps.as_ref().filter(|_| self.timing);
        let timed = timestamps.is_some();
        let bg = p.background;
        let (pipelines, features, uploaded) = (&self.pipelines, &self.features, &self.uploaded);
        let textures = &self.textures;
        let draw_constants = &self.draw_constants;
        let chosen: Vec<Bound> = uploaded
            .draws
            .iter()
            .filter_map(|draw| {
                let index = features.pipelines.iter().position(|k| {
                    k.shading == draw.shading
                        && k.interpolation == draw.interpolation
                        && k.textured == draw.textured
                })?;
                let (vb, ib, uvs) = match draw.shading {
                    Shading::Flat => (
                        uploaded.flat_vertices.as_ref(),
                        uploaded.flat_indices.as_ref(),
                        uploaded.flat_uvs.as_ref(),
                    ),
                    _ => (
                        uploaded.smooth_vertices.as_ref(),
                        uploaded.smooth_indices.as_ref(),
                        uploaded.smooth_uvs.as_ref(),
                    ),
                };
                let texture = if draw.textured {
                    let tangents = match draw.shading {
                        Shading::Phong => Some(uploaded.smooth_tangents.as_ref()?.raw()),
                        _ => None,
                    };
                    Some((uvs?.raw(), tangents, textures.set(draw.object, draw.part)?))
                } else {
                    None
                };
                let (vb, ib) = (vb?, ib?);
                let (ib, first_index, index_count) =
                    match s.culled.as_ref().and_then(|c| c.range(draw)) {
                        Some(chosen) => chosen,
                        None => (ib.raw(), draw.first_index, draw.index_count),
                    };
                (index_count > 0).then_some(Bound {
                    draw,
                    pipeline: index,
                    vertices: vb.raw(),
                    texture,
                    indices: ib,
                    first_index,
                    index_count,
                })
            })
            .collect();
        let triangles: Vec<u32> = chosen.iter().map(|c| c.index_count / 3).collect();
        let passes = match self.splitting {
            Splitting::Every(n) => n,
            Splitting::First(n) => {
                self.splitting = Splitting::First(1);
                n
            }
        };
        let pieces = split_draws(&triangles, passes);
        let layer_passes: Vec<LayerPass> = s
            .layers
            .iter()
            .map(|l| LayerPass {
                target: &l.target,
                msaa: l.msaa.as_ref(),
                clear: self.target.layers.clear(l.layer),
                readback: match &l.readback {
                    Some(buffer) => Readback::Copy(buffer),
                    None => Readback::InPlace,
                },
            })
            .collect();
        let shadow_maps = s.shadows.as_ref();
        let shadow_set = shadow_maps.filter(|_| shadowed).map(|m| m.set());
        let shadow_pipelines = &self.shadow_pipelines;
        let record_maps = |cb: vk::CommandBuffer| {
            if let Some(maps) = shadow_maps {
                maps.record(device, cb, layout, shadow_pipelines, uploaded, p);
            }
        };
        let pass = Pass {
            before: render_maps.then_some(&record_maps as &dyn Fn(vk::CommandBuffer)),
            target: &s.target,
            layers: &layer_passes,
            msaa: s.msaa.as_ref(),
            depth: s.depth.as_ref(),
            clear: [bg.x as f32, bg.y as f32, bg.z as f32, 0.0],
            readback: match &s.readback {
                Some(buffer) => Readback::Copy(buffer),
                None => Readback::InPlace,
            },
            timestamps,
            passes: 1 + pieces.iter().filter(|piece| piece.new_pass).count() as u32,
        };
        let recording = s.commands.begin()?;
        let cb = recording.raw();
        let set = s.descriptors.set;
        pass.record(device, cb, |renderings| {
            // SAFETY: the set matches the shared layout; its buffers live as long as the
            // slot.
            unsafe {
                raw.cmd_bind_descriptor_sets(
                    cb,
                    vk::PipelineBindPoint::GRAPHICS,
                    layout.raw(),
                    0,
                    &[set],
                    &[],
                )
            };
            if let Some(shadow_set) = shadow_set {
                // SAFETY: the set matches set 2 of the shared layout; its buffer and maps
                // live as long as the slot, and the shadow pass left the maps readable.
                unsafe {
                    raw.cmd_bind_descriptor_sets(
                        cb,
                        vk::PipelineBindPoint::GRAPHICS,
                        layout.raw(),
                        2,
                        &[shadow_set],
                        &[],
                    )
                };
            }
            // Bindings are command-buffer state: they hold across the render passes.
            let mut bound = None;
            for piece in &pieces {
                if piece.new_pass {
                    renderings.next();
                }
                let c = &chosen[piece.draw];
                let draw = c.draw;
                if bound != Some(piece.draw) {
                    bound = Some(piece.draw);
                    // SAFETY: the pipeline is compatible with the bound layout and the
                    // pass's formats.
                    unsafe {
                        raw.cmd_bind_pipeline(
                            cb,
                            vk::PipelineBindPoint::GRAPHICS,
                            pipelines[c.pipeline].raw(),
                        )
                    };
                    let constants = &draw_constants[draw.object as usize][draw.part as usize];
                    // SAFETY: the push range is DrawConstants for both stages.
                    unsafe {
                        raw.cmd_push_constants(
                            cb,
                            layout.raw(),
                            vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT,
                            0,
                            bytemuck::bytes_of(constants),
                        )
                    };
                    // SAFETY: the buffers are live and were made visible to vertex input by
                    // the upload, or (culled indices) written through coherent host memory
                    // before this submission.
                    unsafe { raw.cmd_bind_vertex_buffers(cb, 0, &[c.vertices], &[0]) };
                    if let Some((uvs, tangents, material)) = c.texture {
                        // SAFETY: as above; the coordinates follow the vertices' order.
                        unsafe { raw.cmd_bind_vertex_buffers(cb, BINDING_UVS, &[uvs], &[0]) };
                        if let Some(t) = tangents {
                            // SAFETY: as above; so do the tangents.
                            unsafe {
                                raw.cmd_bind_vertex_buffers(cb, BINDING_TANGENTS, &[t], &[0])
                            };
                        }
                        // SAFETY: the set matches set 1 of the shared layout; its view and
                        // sampler live as long as the scene.
                        unsafe {
                            raw.cmd_bind_descriptor_sets(
                                cb,
                                vk::PipelineBindPoint::GRAPHICS,
                                layout.raw(),
                                1,
                                &[material],
                                &[],
                            )
                        };
                    }
                    // SAFETY: as above.
                    unsafe { raw.cmd_bind_index_buffer(cb, c.indices, 0, vk::IndexType::UINT32) };
                }
                // SAFETY: the piece lies inside its draw's index range, which lies inside
                // the bound index buffer, and its indices inside the object's vertices at
                // the vertex offset.
                unsafe {
                    raw.cmd_draw_indexed(
                        cb,
                        3 * piece.count,
                        1,
                        c.first_index + 3 * piece.start,
                        draw.vertex_offset,
                        0,
                    )
                };
            }
        });
        recording.submit()?;
        if let Some(maps) = &mut s.shadows {
            maps.submitted();
        }
        s.in_flight = Some((k, start, timed));
        Ok(())
    }

    /// Waits for the frame in flight on `slot`, if any, and reads it back.
    fn harvest(&mut self, slot: usize) -> Result<Option<(usize, GpuFrame)>> {
        let s = &mut self.slots[slot];
        let Some((k, start, timed)) = s.in_flight.take() else {
            return Ok(None);
        };
        s.commands.wait()?;
        let gpu = match s.timestamps.as_ref().filter(|_| timed) {
            Some(ts) => Some(ts.elapsed_ms()?),
            None => None,
        };
        let t = Instant::now();
        let row_bytes = (u64::from(self.target.width) * self.target.texel_bytes) as usize;
        let (bytes, pitch) = s
            .texels(row_bytes)
            .ok_or_else(|| Error::Usage("the colour target is not host-readable".into()))?;
        let height = self.target.height as usize;
        let needed = pitch * height.saturating_sub(1) + row_bytes;
        if pitch < row_bytes || bytes.len() < needed {
            return Err(Error::Usage(format!(
                "the frame's texels are {} bytes with rows {pitch} apart; {needed} were expected",
                bytes.len()
            )));
        }
        let rows = Rows {
            bytes,
            pitch,
            row_bytes,
            height,
        };
        let pixels = match self.format {
            Format::Exr => self.pool.rgba32f(rows),
            Format::Png => self.pool.rgba8(rows),
        };
        let layers = Layers {
            images: s
                .layers
                .iter()
                .map(|l| l.read(self.target.width, self.target.height))
                .collect::<Result<_>>()?,
        };
        let readback = ms(t);
        let encoding = if self.target.color_format == vk::Format::R8G8B8A8_SRGB {
            Encoding::Srgb
        } else {
            Encoding::Linear
        };
        let image = OutImage {
            width: self.target.width,
            height: self.target.height,
            pixels,
            encoding,
        };
        Ok(Some((
            k,
            GpuFrame {
                image,
                layers,
                timings: FrameTimings {
                    gpu,
                    frame: ms(start),
                    readback,
                },
            },
        )))
    }
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// Fails with the validation layer's messages, if it is on and said anything.
fn check_validation(device: &Device, validate: bool) -> Result<()> {
    let messages = device.take_messages();
    if validate && !messages.is_empty() {
        return Err(Error::Validation(messages));
    }
    Ok(())
}

#[cfg(test)]
mod fault_walk {
    //! Every creation, recording and submit step of preparing and rendering a scene is made
    //! to fail in turn; each failure must surface as an error naming the step, leave the
    //! validation layer (its object tracker included) silent, and leave the renderer able
    //! to render the same image again.

    use super::*;
    use crate::gpu::MemoryPath;
    use crate::scene::Scene;
    use std::collections::BTreeSet;

    fn renderer(memory: MemoryPath) -> GpuRenderer {
        GpuRenderer::new(&ContextOptions {
            validate: true,
            memory,
            ..ContextOptions::default()
        })
        .expect("a Vulkan device with validation (mesa-vulkan-drivers, vulkan-validationlayers)")
    }

    /// Prepares `p` with two frame slots, renders it once and as a batch of three frames.
    fn exercise(r: &GpuRenderer, p: &Prepared) -> Result<OutImage> {
        let mut scene = r.prepare(p, Format::Png, true, 2)?;
        let first = scene.render(p)?.image;
        let mut q = p.clone();
        scene.render_frames(3, &mut q, |_, _| Ok(()), |_, _| Ok(()))?;
        Ok(first)
    }

    fn walk(scene: &Scene, memory: MemoryPath) -> BTreeSet<&'static str> {
        let p = Prepared::new(scene, None).expect("a valid scene");
        let expected = exercise(&renderer(memory), &p).expect("an unarmed render");
        let mut steps = BTreeSet::new();
        for n in 0.. {
            let r = renderer(memory);
            let log = r.device.instance.log.clone();
            r.device.faults.arm(n);
            let result = exercise(&r, &p);
            let hit = r.device.faults.hit();
            r.device.faults.disarm();
            let Some(step) = hit else {
                assert!(result.is_ok(), "no failure armed, yet: {:?}", result.err());
                eprintln!("fault walk, {memory:?}: {n} failure points, each failed in turn");
                break;
            };
            steps.insert(step);
            let err = result
                .err()
                .unwrap_or_else(|| panic!("step {n} ({step}) failed but the render succeeded"));
            assert!(
                err.to_string().contains(step),
                "step {n} ({step}): the error does not name it: {err}"
            );
            let again = exercise(&r, &p)
                .unwrap_or_else(|e| panic!("step {n} ({step}): cannot render again: {e}"));
            assert!(
                again.pixels == expected.pixels,
                "step {n} ({step}): the image rendered after the failure differs"
            );
            drop(r);
            let messages = log.take();
            assert!(
                messages.is_empty(),
                "step {n} ({step}) with {memory:?}: {messages:?}"
            );
        }
        steps
    }

    #[test]
    fn every_failure_point_leaves_the_device_clean_and_usable() {
        let scene = Scene::default_scene();
        let mut msaa = Scene::default_scene();
        msaa.output.msaa = 4;
        msaa.output.width = 96;
        msaa.output.height = 36;
        for (scene, memory) in [
            (&scene, MemoryPath::Staged),
            (&scene, MemoryPath::Host),
            (&msaa, MemoryPath::Auto),
        ] {
            let steps = walk(scene, memory);
            for needed in [
                "vkCreateBuffer",
                "allocate buffer memory",
                "vkBindBufferMemory",
                "vkCreateImage",
                "vkCreateImageView",
                "vkCreateShaderModule",
                "vkCreateGraphicsPipelines",
                "vkCreateDescriptorPool",
                "vkAllocateDescriptorSets",
                "vkCreateCommandPool",
                "vkAllocateCommandBuffers",
                "vkCreateFence",
                "vkBeginCommandBuffer",
                "vkEndCommandBuffer",
                "vkQueueSubmit",
                "vkWaitForFences",
            ] {
                assert!(
                    steps.contains(needed),
                    "{memory:?}: no failure point at {needed}; seen: {steps:?}"
                );
            }
        }
    }
}
