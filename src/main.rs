//! The `sheen` command line: arguments in, library calls, files out.

use anyhow::{anyhow, Context as _, Result};
use clap::{Parser, Subcommand, ValueEnum};
use sheen::compare::{compare, Comparison, Reference};
use sheen::image::{write_atomic, Format, Image};
use sheen::layers::files::LayerFiles;
use sheen::layers::{Layer, LayerSpec};
use sheen::report::ErrorReport;
use sheen::scene::Shading;
use sheen::{Backend, MemoryPath, RenderOptions, Renderer, Scene};
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Parser)]
#[command(
    name = "sheen",
    version,
    about = "Offscreen Vulkan renderer of the classic illumination model"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
enum BackendArg {
    Gpu,
    Cpu,
    Analytic,
}

#[derive(Clone, Copy, ValueEnum)]
enum MemoryArg {
    /// Host memory on a CPU device (lavapipe), staged on every other.
    Auto,
    /// Staged upload, optimal-tiled target, copy to a readback buffer (the GPU path).
    Staged,
    /// Written and read in place in host-visible memory.
    Host,
}

impl MemoryArg {
    fn path(self) -> MemoryPath {
        match self {
            MemoryArg::Auto => MemoryPath::Auto,
            MemoryArg::Staged => MemoryPath::Staged,
            MemoryArg::Host => MemoryPath::Host,
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
enum ShadingArg {
    Flat,
    Gouraud,
    Phong,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene (the built-in default scene without SCENE) to PNG or EXR.
    #[command(args_conflicts_with_subcommands = true)]
    Render {
        #[command(subcommand)]
        action: Option<RenderAction>,
        /// Scene files (TOML); without one, the built-in default scene. Several scenes are
        /// rendered on one device, each to its own file.
        scenes: Vec<PathBuf>,
        /// Output image, .png (8-bit RGBA) or .exr (32-bit float RGBA) [default: sheen.png, or
        /// SCENE's name with .png]. With --frames, a pattern: a run of # becomes the frame
        /// number. With several scenes, a folder.
        #[arg(short = 'o', long = "output")]
        output: Option<PathBuf>,
        /// Renderer.
        #[arg(long, value_enum, default_value = "gpu")]
        backend: BackendArg,
        /// Use this technique for every object.
        #[arg(long, value_enum)]
        shading: Option<ShadingArg>,
        /// Override output.width.
        #[arg(long)]
        width: Option<u32>,
        /// Override output.height.
        #[arg(long)]
        height: Option<u32>,
        /// Pick the first Vulkan device whose name contains NAME (also SHEEN_DEVICE).
        #[arg(long, value_name = "NAME")]
        device: Option<String>,
        /// Compare with an image file, or with `cpu` / `analytic` rendered now.
        #[arg(long, value_name = "REF")]
        compare: Option<String>,
        /// Write the JSON report here.
        #[arg(long, value_name = "FILE")]
        report: Option<PathBuf>,
        /// Enable the Vulkan validation layer and fail on any warning or error (also SHEEN_VALIDATE=1).
        #[arg(long)]
        validate: bool,
        /// Print each pipeline with its specialization, each resource created, and what was
        /// left out.
        #[arg(long)]
        explain: bool,
        /// Build the generic, everything-on pipelines instead of scene-specialized ones.
        #[arg(long)]
        no_specialize: bool,
        /// Neither read nor write the on-disk pipeline cache.
        #[arg(long)]
        no_cache: bool,
        /// Draw every triangle, the back faces that cannot be seen included (same image).
        #[arg(long)]
        no_cull: bool,
        /// Render frames A..B (B excluded) of the scene's [animation] camera path.
        #[arg(long, value_name = "A..B")]
        frames: Option<String>,
        /// Analytic backend (and `--compare analytic`): N x N stratified samples per pixel.
        #[arg(long, value_name = "N", default_value_t = 1)]
        ss: u32,
        /// GPU memory path [default: SHEEN_MEMORY, else auto].
        #[arg(long, value_enum)]
        memory: Option<MemoryArg>,
        /// Choose technique, subdivisions, light samples and MSAA to meet METRIC=VALUE (e.g.
        /// interior_psnr=40 or rmse=0.003) at the least predicted cost, and render with them.
        #[arg(long, value_name = "METRIC=VALUE")]
        target: Option<String>,
        #[command(flatten)]
        layers: LayerArgs,
        #[command(flatten)]
        shard: ShardArgs,
    },
    /// Measure where a frame's time goes: specialized vs generic pipelines, one frame at a
    /// time vs two in flight, cold vs cached pipelines.
    Bench {
        /// Scene file (TOML); without it, the built-in default scene.
        scene: Option<PathBuf>,
        /// Frames measured per configuration (after 3 warm-up frames).
        #[arg(long, default_value_t = 30)]
        frames: usize,
        /// Write the JSON report here.
        #[arg(long, value_name = "FILE")]
        report: Option<PathBuf>,
        /// Pick the first Vulkan device whose name contains NAME (also SHEEN_DEVICE).
        #[arg(long, value_name = "NAME")]
        device: Option<String>,
        /// Also time a sphere from 1e3 to 1e7 triangles and 256^2 to 4096^2 pixels and fit
        /// the log-log slope per axis.
        #[arg(long)]
        scaling: bool,
        /// With --scaling: stop the triangle axis at this many triangles.
        #[arg(long, default_value_t = 1e7)]
        max_triangles: f64,
        /// Also measure N threads rendering at once with one shared renderer, against one.
        #[arg(long, value_name = "N")]
        threads: Option<usize>,
        /// GPU memory path [default: SHEEN_MEMORY, else auto].
        #[arg(long, value_enum)]
        memory: Option<MemoryArg>,
        /// Also measure what each of these output layers costs per frame, alone and all
        /// together, against colour alone (e.g. depth,normal,object_id).
        #[arg(long, value_name = "LIST")]
        layers: Option<String>,
    },
    /// Compare two images: max abs error, RMSE and PSNR, all and interior pixels.
    Compare {
        /// First image (.png or .exr).
        a: PathBuf,
        /// Second image (.png or .exr).
        b: PathBuf,
        /// Write a heatmap of the per-pixel error here (.png).
        #[arg(long, value_name = "HEATMAP")]
        diff: Option<PathBuf>,
        /// Write the comparison as JSON here.
        #[arg(long, value_name = "FILE")]
        report: Option<PathBuf>,
        #[command(flatten)]
        thresholds: ThresholdArgs,
        /// Where actual/expected/diff images go when a threshold fails.
        #[arg(long, value_name = "DIR", default_value = "sheen-artifacts")]
        artifacts: PathBuf,
        #[command(flatten)]
        layer: CompareLayerArgs,
    },
    /// Render every DIR/*.toml and compare it with its golden image (DIR/NAME.png or .exr).
    #[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
    Test {
        #[command(subcommand)]
        action: Option<TestAction>,
        /// The suite's folder.
        #[arg(required = true)]
        dir: Option<PathBuf>,
        /// Write missing or changed goldens instead of failing (also SHEEN_BLESS=1).
        #[arg(long)]
        bless: bool,
        /// Write a JUnit XML report here.
        #[arg(long, value_name = "FILE")]
        junit: Option<PathBuf>,
        /// Where actual/expected/diff images of failures go.
        #[arg(long, value_name = "DIR", default_value = "sheen-artifacts")]
        artifacts: PathBuf,
        /// Pick the first Vulkan device whose name contains NAME (also SHEEN_DEVICE).
        #[arg(long, value_name = "NAME")]
        device: Option<String>,
        /// Render with the f64 CPU reference instead of the GPU.
        #[arg(long)]
        cpu: bool,
        /// GPU memory path [default: SHEEN_MEMORY, else auto].
        #[arg(long, value_enum)]
        memory: Option<MemoryArg>,
        #[command(flatten)]
        shard: ShardArgs,
    },
    /// Sweep techniques and settings against the analytic ground truth: error vs GPU time.
    #[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
    Study {
        #[command(subcommand)]
        action: Option<StudyAction>,
        /// Scene file (TOML) of built-in shapes; its `[study]` table sets the sweep.
        #[arg(required = true)]
        scene: Option<PathBuf>,
        /// Folder for study.csv, study.json, study.png, study.svg and the images.
        #[arg(long, value_name = "DIR", required = true)]
        out: Option<PathBuf>,
        /// Techniques, e.g. `flat,phong` (overrides study.shading).
        #[arg(long, value_enum, value_delimiter = ',')]
        shading: Option<Vec<ShadingArg>>,
        /// Subdivisions, e.g. `8,16,32` (overrides study.subdivisions).
        #[arg(long, value_delimiter = ',')]
        subdivisions: Option<Vec<u32>>,
        /// Distributed-light samples, e.g. `1,16,256` (overrides study.samples).
        #[arg(long, value_delimiter = ',')]
        samples: Option<Vec<u32>>,
        /// MSAA counts, e.g. `1,4` (overrides study.msaa).
        #[arg(long, value_delimiter = ',')]
        msaa: Option<Vec<u32>>,
        /// Timed frames per point (overrides study.frames).
        #[arg(long)]
        frames: Option<u32>,
        /// Ground truth supersampling (overrides study.ss).
        #[arg(long)]
        ss: Option<u32>,
        /// The error metric of the diagram, the front and the summary (overrides
        /// study.metric): rmse, interior_rmse, psnr, interior_psnr, max_abs, flip,
        /// interior_flip, or `all` for one diagram per metric as well.
        #[arg(long, value_name = "METRIC")]
        metric: Option<String>,
        /// Pick the first Vulkan device whose name contains NAME (also SHEEN_DEVICE).
        #[arg(long, value_name = "NAME")]
        device: Option<String>,
        /// Enable the Vulkan validation layer (also SHEEN_VALIDATE=1).
        #[arg(long)]
        validate: bool,
        /// GPU memory path [default: SHEEN_MEMORY, else auto].
        #[arg(long, value_enum)]
        memory: Option<MemoryArg>,
        #[command(flatten)]
        shard: ShardArgs,
    },
    /// List the Vulkan devices the loader sees.
    Devices {
        /// Also create the instance and device as rendering does, and print how long that
        /// took from the process's start: the floor under any first image.
        #[arg(long)]
        open: bool,
        /// With --open: then draw one triangle with the least pipeline and wait for it, and
        /// print how long that took from the process's start too: the floor under any first
        /// image drawn (on lavapipe a first draw compiles, whatever the shaders).
        #[arg(long, requires = "open")]
        draw: bool,
        /// With --open: pick the first device whose name contains NAME (also SHEEN_DEVICE).
        #[arg(long, value_name = "NAME")]
        device: Option<String>,
    },
}

/// `render`'s layer flags (see docs/layers.md).
#[derive(clap::Args)]
struct LayerArgs {
    /// Also render these layers, e.g. depth,normal,object_id (overrides output.layers):
    /// color, depth, distance, normal, position, object_id, material_id.
    #[arg(long, value_name = "LIST")]
    layers: Option<String>,
    /// Write LAYER to PATH (.png or .exr), not beside -o; repeatable. A layer not asked for
    /// otherwise is added.
    #[arg(long = "layer-out", value_name = "LAYER=PATH")]
    layer_out: Vec<String>,
    /// PNG counts per scene unit of depth and distance (1000: millimetres of a scene in metres).
    #[arg(long, value_name = "N", default_value_t = sheen::layers::files::DEFAULT_DEPTH_SCALE)]
    depth_scale: f64,
}

impl LayerArgs {
    fn given(&self) -> bool {
        self.layers.is_some() || !self.layer_out.is_empty()
    }

    /// The `layers` override of the render options (`None`: the scene's own) and where the
    /// layers go; `--layer-out` adds its layers to the ones asked for.
    fn resolve(&self, scene: &Scene) -> Result<(Option<Vec<Layer>>, LayerFiles)> {
        let asked = self.layers.as_deref().map(Layer::parse_list).transpose()?;
        let paths = self
            .layer_out
            .iter()
            .map(|s| LayerFiles::parse_path(s))
            .collect::<sheen::Result<Vec<_>>>()?;
        let override_ = if paths.is_empty() {
            asked
        } else {
            let mut all = asked.unwrap_or_else(|| scene.output.layers.clone());
            all.extend(paths.iter().map(|(l, _)| *l).filter(|l| *l != Layer::Color));
            Some(all)
        };
        let files = LayerFiles {
            paths,
            depth_scale: self.depth_scale,
            background_depth: LayerSpec::of(scene, override_.as_deref()).background_depth,
        };
        Ok((override_, files))
    }
}

/// `compare --layer` and its limits.
#[derive(clap::Args)]
struct CompareLayerArgs {
    /// Compare this layer instead of colour, read from EXR channels or from layer PNGs.
    #[arg(long, value_name = "LAYER")]
    layer: Option<String>,
    /// With --layer (a value layer): fail if the relative error exceeds this.
    #[arg(long, requires = "layer")]
    max_rel: Option<f64>,
    /// With --layer: fail if more pixels than this disagree (ids that differ, or a surface in
    /// one file only); 0 when another limit is set.
    #[arg(long, value_name = "N", requires = "layer")]
    max_mismatch: Option<usize>,
    /// With --layer depth or distance: PNG counts per scene unit.
    #[arg(long, value_name = "N", default_value_t = sheen::layers::files::DEFAULT_DEPTH_SCALE)]
    depth_scale: f64,
}

/// `--shard` and `--force`, on `render`, `study` and `test` (see docs/cluster.md).
#[derive(clap::Args)]
struct ShardArgs {
    /// Do shard I of N (0-based, e.g. 2/8) of the frames, scenes, study points or test
    /// cases, or `auto` to read Slurm's, a Kubernetes Indexed Job's or GitLab's variables.
    #[arg(long, value_name = "I/N|auto")]
    shard: Option<String>,
    /// With --shard: redo units an earlier run of the shard already did.
    #[arg(long, requires = "shard")]
    force: bool,
}

impl ShardArgs {
    fn get(&self) -> Result<Option<sheen::shard::Shard>> {
        Ok(self
            .shard
            .as_deref()
            .map(sheen::shard::Shard::parse)
            .transpose()?)
    }
}

#[derive(Subcommand)]
enum RenderAction {
    /// Check that every shard of a --frames or several-scene render is complete in DIR...
    Merge {
        /// The output folders of the shards.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
    },
}

#[derive(Subcommand)]
enum StudyAction {
    /// Merge the shards of a study into one study.csv, study.json and diagram.
    Merge {
        /// The shards' --out folders.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Where the merged study goes [default: the first DIR].
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// The metric of the diagram, the front and the summary (as `study --metric`).
        #[arg(long, value_name = "METRIC")]
        metric: Option<String>,
    },
}

#[derive(Subcommand)]
enum TestAction {
    /// Print the one summary table of a sharded suite from the shards' --artifacts folders.
    Merge {
        /// The shards' --artifacts folders.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Write one JUnit XML report of every case here.
        #[arg(long, value_name = "FILE")]
        junit: Option<PathBuf>,
    },
}

/// Pass/fail thresholds of `sheen compare`.
#[derive(clap::Args)]
struct ThresholdArgs {
    /// Fail if any channel differs by more than this (linear, 0..1; with --layer, the
    /// layer's own units).
    #[arg(long)]
    max_abs: Option<f64>,
    /// Fail if the RMSE exceeds this.
    #[arg(long)]
    max_rmse: Option<f64>,
    /// Fail if the PSNR is below this many dB.
    #[arg(long)]
    min_psnr: Option<f64>,
    /// Fail if the mean FLIP exceeds this.
    #[arg(long)]
    flip_mean: Option<f64>,
    /// P:T — fail if the P-th percentile of FLIP exceeds T (e.g. 99:0.1).
    #[arg(long, value_name = "P:T")]
    flip_percentile: Option<String>,
    /// Leave out silhouette pixels (not covered in a whole 3x3 neighbourhood in both).
    #[arg(long)]
    ignore_edges: bool,
    /// A pixel passes if a pixel of the other image within R pixels matches.
    #[arg(long, value_name = "R", default_value_t = 0)]
    tolerance_px: u32,
}

impl ThresholdArgs {
    fn thresholds(&self) -> Result<sheen::golden::Thresholds> {
        let flip_percentile = match &self.flip_percentile {
            None => None,
            Some(s) => {
                let bad = || anyhow!("--flip-percentile {s:?}: expected P:T, e.g. 99:0.1");
                let (p, t) = s.split_once(':').ok_or_else(bad)?;
                let (p, t): (f64, f64) = (
                    p.trim().parse().map_err(|_| bad())?,
                    t.trim().parse().map_err(|_| bad())?,
                );
                if !(0.0..=100.0).contains(&p) {
                    return Err(bad());
                }
                Some([p, t])
            }
        };
        Ok(sheen::golden::Thresholds {
            max_abs: self.max_abs,
            max_rmse: self.max_rmse,
            min_psnr: self.min_psnr,
            flip_mean: self.flip_mean,
            flip_percentile,
            ignore_edges: self.ignore_edges,
            tolerance_px: self.tolerance_px,
            ..sheen::golden::Thresholds::default()
        })
    }

    fn any(&self) -> bool {
        self.max_abs.is_some()
            || self.max_rmse.is_some()
            || self.min_psnr.is_some()
            || self.flip_mean.is_some()
            || self.flip_percentile.is_some()
    }
}

/// A check that ran and failed: exit status 1, where usage and I/O errors of `compare` and
/// `test` exit with 2.
#[derive(Debug)]
struct Failed(String);

impl std::fmt::Display for Failed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Failed {}

fn main() {
    let start = Instant::now();
    // Before any thread or driver allocates: lavapipe's per-frame storage comes from our heap.
    sheen::gpu::host::adopt_heap_policy();
    let cli = Cli::parse();
    let checks = matches!(cli.command, Command::Compare { .. } | Command::Test { .. });
    if let Err(e) = run(cli, start) {
        let msg = format!("{e:#}").replace('\n', " ");
        eprintln!("sheen: {msg}");
        let code = if e.downcast_ref::<Failed>().is_some() || !checks {
            1
        } else {
            2
        };
        std::process::exit(code);
    }
}

fn run(cli: Cli, process_start: Instant) -> Result<()> {
    match cli.command {
        Command::Render {
            action: Some(RenderAction::Merge { dirs }),
            ..
        } => {
            let m = sheen::shard::render::merge(&dirs)?;
            let on = if m.devices.is_empty() {
                String::new()
            } else {
                format!(" (rendered on {})", m.devices.join(", "))
            };
            println!(
                "sheen: all {} {} of {} shards are in place{on}",
                m.units, m.kind, m.shards
            );
            Ok(())
        }
        Command::Render {
            scenes,
            output,
            backend,
            shading,
            width,
            height,
            device,
            compare,
            report,
            validate,
            explain,
            no_specialize,
            no_cache,
            no_cull,
            frames,
            ss,
            memory,
            target,
            layers: layer_args,
            shard,
            action: None,
        } => {
            let target = target
                .as_deref()
                .map(sheen::target::Target::parse)
                .transpose()?;
            let mut options = RenderOptions {
                backend: match backend {
                    BackendArg::Gpu => Backend::Gpu,
                    BackendArg::Cpu => Backend::Cpu,
                    BackendArg::Analytic => Backend::Analytic,
                },
                shading: shading.map(|s| match s {
                    ShadingArg::Flat => Shading::Flat,
                    ShadingArg::Gouraud => Shading::Gouraud,
                    ShadingArg::Phong => Shading::Phong,
                }),
                width,
                height,
                validate,
                device,
                no_specialize,
                no_cache,
                no_cull,
                supersample: ss,
                memory: memory.map(MemoryArg::path),
                layers: None,
            };
            if let Some(r) = &report {
                check_writable(r)?;
            }
            if layer_args.given() && (shard.shard.is_some() || scenes.len() > 1 || target.is_some())
            {
                return Err(anyhow!(
                    "--layers and --layer-out take a single scene and no --shard or --target"
                ));
            }
            if let Some(s) = shard.get()? {
                if compare.is_some() || report.is_some() || target.is_some() {
                    return Err(anyhow!(
                        "--shard renders frames or several scenes: no --compare, --report or --target"
                    ));
                }
                return render_shard(&options, &scenes, output, frames, s, shard.force);
            }
            if target.is_some() && (frames.is_some() || scenes.len() > 1) {
                return Err(anyhow!("--target takes a single scene and no --frames"));
            }
            if scenes.len() > 1 {
                if frames.is_some() || compare.is_some() || report.is_some() {
                    return Err(anyhow!(
                        "--frames, --compare and --report take a single scene"
                    ));
                }
                let (dir, loaded) = several_scenes(output, &scenes)?;
                let renderer = Renderer::new(&options)?;
                sheen::batch::render_scenes(
                    &renderer,
                    &loaded,
                    &dir,
                    |report| {
                        print_warnings(report);
                        if explain {
                            print_explain(report)
                        }
                    },
                    |report, out, start| {
                        println!("{}", Done::new(report, start).line(out.display()))
                    },
                )?;
                return Ok(());
            }
            let scene = scenes.first();
            let t = Instant::now();
            let scene_data = match scene {
                Some(p) => Scene::load(p)?,
                None => Scene::default_scene(),
            };
            let scene_ms = t.elapsed().as_secs_f64() * 1e3;
            let out = output.unwrap_or_else(|| match scene {
                Some(p) => PathBuf::from(p.file_stem().unwrap_or_default()).with_extension("png"),
                None => PathBuf::from("sheen.png"),
            });
            let range = frames.as_deref().map(parse_range).transpose()?;
            if let Some(range) = &range {
                sheen::batch::check_range(&scene_data, range)?;
            }
            // Where every layer goes is settled before anything renders: a bad --layer-out
            // fails at once.
            let (layers, files) = layer_args.resolve(&scene_data)?;
            options.layers = layers;
            if range.is_none() {
                let spec = LayerSpec::of(&scene_data, options.layers.as_deref());
                sheen::layers::files::plan(&out, &spec.layers, &files)?;
            }
            // Loading the meshes and opening the device run side by side; a --target
            // calibration renders other settings first, so it opens the device alone.
            let renderer = if target.is_none() {
                Renderer::with_scene(&options, &scene_data)?
            } else {
                Renderer::new(&options)?
            };
            if let Some(range) = range {
                let total = range.len();
                let t = Instant::now();
                let bar = indicatif::ProgressBar::new(total as u64);
                bar.set_style(
                    indicatif::ProgressStyle::with_template(
                        "{bar:40} {pos}/{len} frames {per_sec} eta {eta}",
                    )
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
                );
                let stats = sheen::batch::render_animation(
                    &renderer,
                    &scene_data,
                    range,
                    &out,
                    &files,
                    |_| bar.inc(1),
                )?;
                bar.finish_and_clear();
                println!(
                    "sheen: wrote {} frames to {} ({:.1} fps, {:.1} ms)",
                    stats.frames,
                    sheen::batch::frame_path(&out, 0).display(),
                    stats.fps,
                    t.elapsed().as_secs_f64() * 1e3
                );
                return Ok(());
            }
            render_one(
                &renderer,
                &options,
                (&scene_data, scene_ms),
                &out,
                compare.as_deref(),
                report.as_deref(),
                explain,
                target,
                &files,
                process_start,
            )
        }
        Command::Bench {
            scene,
            frames,
            report,
            device,
            scaling,
            max_triangles,
            threads,
            memory,
            layers,
        } => {
            let layers = layers.as_deref().map(Layer::parse_list).transpose()?;
            let t = Instant::now();
            let scene_data = match &scene {
                Some(p) => Scene::load(p)?,
                None => Scene::default_scene(),
            };
            let scene_load_ms = t.elapsed().as_secs_f64() * 1e3;
            if let Some(r) = &report {
                check_writable(r)?;
            }
            let options = sheen::bench::BenchOptions {
                scene_load_ms,
                frames: frames.max(1),
                device,
                validate: RenderOptions::default().validation_enabled(),
                memory: RenderOptions {
                    memory: memory.map(MemoryArg::path),
                    ..RenderOptions::default()
                }
                .memory_path()?,
                floor_command: std::env::current_exe().ok(),
                ..Default::default()
            };
            let result = sheen::bench::run(&scene_data, &options, process_start)?;
            print!("{}", result.table());
            let mut json = serde_json::to_value(&result)?;
            if scaling {
                let tris: Vec<f64> = [1e3, 1e4, 1e5, 1e6, 1e7]
                    .into_iter()
                    .filter(|t| *t <= max_triangles)
                    .collect();
                let o = sheen::bench::BenchOptions {
                    frames: frames.clamp(1, 10),
                    warmup: 1,
                    ..options.clone()
                };
                let s = sheen::bench::scaling(&o, &tris, &[256, 512, 1024, 2048, 4096], |line| {
                    eprintln!("sheen: {line}")
                })?;
                print!("{}", s.table());
                json["scaling"] = serde_json::to_value(&s)?;
            }
            if let Some(n) = threads {
                let t = sheen::bench::threads(&scene_data, &options, n)?;
                print!("{}", t.line());
                json["threads"] = serde_json::to_value(&t)?;
            }
            if let Some(layers) = layers.filter(|l| !l.is_empty()) {
                let l = sheen::bench::layer_costs(&scene_data, &options, &layers)?;
                print!("{}", l.table());
                json["layers"] = serde_json::to_value(&l)?;
            }
            if let Some(r) = report {
                write_atomic(&r, serde_json::to_string_pretty(&json)?.as_bytes())?;
            }
            Ok(())
        }
        Command::Compare {
            a,
            b,
            diff,
            report,
            thresholds,
            artifacts,
            layer,
        } => {
            if let Some(l) = layer.layer.as_deref() {
                let l = Layer::parse(l).ok_or_else(|| {
                    anyhow!(
                        "--layer {l:?}: unknown layer (expected {})",
                        Layer::ALL.map(Layer::name).join(", ")
                    )
                })?;
                if l != Layer::Color {
                    return compare_layer(&a, &b, l, &layer, &thresholds, diff, report);
                }
            }
            let (ia, ib) = (Image::load(&a)?, Image::load(&b)?);
            let limits = thresholds.thresholds()?;
            let c = compare_images(&ia, &ib)?;
            print_comparison(&b.display().to_string(), &c);
            let verdict = if thresholds.any() {
                Some(sheen::golden::evaluate(&ia, &ib, &limits)?)
            } else {
                None
            };
            if let Some(d) = diff {
                let heat = sheen::heatmap::heatmap_with_legend(&ia, &ib)?;
                heat.save(&d)?;
            }
            if let Some(r) = report {
                let json = serde_json::to_string_pretty(&sheen::compare::comparison_json(
                    &a,
                    &b,
                    &c,
                    verdict.as_ref(),
                ))?;
                write_atomic(&r, json.as_bytes())?;
            }
            match verdict {
                Some(v) if !v.pass => {
                    let name = a
                        .file_stem()
                        .map(|s| s.to_string_lossy().into_owned())
                        .unwrap_or_else(|| "image".into());
                    let files = sheen::golden::write_artifacts(&artifacts, &name, &ia, &ib)?;
                    let names: Vec<String> =
                        files.iter().map(|f| f.display().to_string()).collect();
                    Err(Failed(format!(
                        "{} vs {}: {} (artifacts: {})",
                        a.display(),
                        b.display(),
                        v.line(),
                        names.join(", ")
                    ))
                    .into())
                }
                Some(v) => {
                    println!("{}", v.line());
                    Ok(())
                }
                None => Ok(()),
            }
        }
        Command::Test {
            action: Some(TestAction::Merge { dirs, junit }),
            ..
        } => {
            if let Some(j) = &junit {
                check_writable(j)?;
            }
            let m = sheen::shard::suite::merge(&dirs)?;
            print!("{}", sheen::suite::table(&m.cases));
            if !m.missing.is_empty() {
                return Err(Failed(format!(
                    "{} of {} cases are missing from the {} shards: {}",
                    m.missing.len(),
                    m.missing.len() + m.cases.len(),
                    m.shards,
                    m.missing.join(", ")
                ))
                .into());
            }
            if let Some(j) = junit {
                write_atomic(&j, sheen::suite::junit(&m.suite, &m.cases).as_bytes())?;
            }
            suite_verdict(&m.cases)
        }
        Command::Test {
            dir,
            bless,
            junit,
            artifacts,
            device,
            cpu,
            memory,
            shard,
            action: None,
        } => {
            let dir =
                dir.ok_or_else(|| anyhow!("sheen test: the suite's folder DIR is missing"))?;
            let sharded = shard.get()?;
            // A shard writes its own JUnit file, by default beside its manifest.
            let junit = junit
                .or_else(|| sharded.map(|s| artifacts.join(format!("junit-{}.xml", s.stem()))));
            if sharded.is_some() {
                std::fs::create_dir_all(&artifacts)
                    .with_context(|| format!("creating {}", artifacts.display()))?;
            }
            if let Some(j) = &junit {
                check_writable(j)?;
            }
            let options = RenderOptions {
                backend: if cpu { Backend::Cpu } else { Backend::Gpu },
                device,
                memory: memory.map(MemoryArg::path),
                ..RenderOptions::default()
            };
            let bless = bless || sheen::golden::bless_from_env();
            let progress = |c: &sheen::suite::Case| eprintln!("sheen: {}: {}", c.name, c.line());
            let cases = match sharded {
                Some(s) => {
                    let (cases, run) = sheen::shard::suite::run(
                        &dir,
                        &options,
                        bless,
                        &artifacts,
                        s,
                        shard.force,
                        progress,
                    )?;
                    eprintln!("{}", run.line("cases"));
                    cases
                }
                None => {
                    let renderer = Renderer::new(&options)?;
                    sheen::suite::run(&dir, &renderer, bless, &artifacts, progress)?
                }
            };
            print!("{}", sheen::suite::table(&cases));
            if let Some(j) = junit {
                let suite = dir
                    .file_name()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_else(|| "sheen".into());
                write_atomic(&j, sheen::suite::junit(&suite, &cases).as_bytes())?;
            }
            suite_verdict(&cases)
        }
        Command::Study {
            action: Some(StudyAction::Merge { dirs, out, metric }),
            ..
        } => {
            let (metric, diagrams) = metric_arg(metric.as_deref())?;
            let out = out.unwrap_or_else(|| dirs[0].clone());
            let m = sheen::shard::study::merge(&dirs, &out, metric, diagrams)?;
            println!(
                "sheen: merged {} points of {} shards on {} ({}x{}); wrote {}",
                m.outcome.points.len(),
                m.shards,
                m.outcome.device,
                m.outcome.width,
                m.outcome.height,
                m.out.join("study.png").display()
            );
            print!("{}", sheen::study::summary_text(&m.outcome));
            Ok(())
        }
        Command::Study {
            action: None,
            scene,
            out,
            shading,
            subdivisions,
            samples,
            msaa,
            frames,
            ss,
            metric,
            device,
            validate,
            memory,
            shard,
        } => {
            let (scene, out) = scene
                .zip(out)
                .ok_or_else(|| anyhow!("sheen study: SCENE and --out DIR are both needed"))?;
            let scene_data = Scene::load(&scene)?;
            let mut study = scene_data.study.clone().unwrap_or_default();
            if let Some(v) = shading {
                study.shading = v.into_iter().map(shading_of).collect();
            }
            study.subdivisions = subdivisions.unwrap_or(study.subdivisions);
            study.samples = samples.unwrap_or(study.samples);
            study.msaa = msaa.unwrap_or(study.msaa);
            study.frames = frames.unwrap_or(study.frames);
            study.ss = ss.unwrap_or(study.ss);
            let (metric, diagrams) = metric_arg(metric.as_deref())?;
            if let Some(m) = metric {
                study.metric = m;
            }
            let options = RenderOptions {
                backend: Backend::Gpu,
                validate,
                device,
                memory: memory.map(MemoryArg::path),
                ..RenderOptions::default()
            };
            match shard.get()? {
                Some(s) => study_shard(&scene_data, &study, &out, &options, s, shard.force),
                None => run_study(&scene_data, &study, &out, &options, diagrams),
            }
        }
        Command::Devices { open, draw, device } => {
            if open {
                let ctx = sheen::gpu::core::Context::new(&sheen::gpu::ContextOptions {
                    device,
                    ..Default::default()
                })?;
                let opened = process_start.elapsed().as_secs_f64() * 1e3;
                if draw {
                    ctx.draw_least()?;
                }
                println!("{}", ctx.info().name);
                println!("opened in {opened:.3} ms");
                if draw {
                    println!(
                        "drew in {:.3} ms",
                        process_start.elapsed().as_secs_f64() * 1e3
                    );
                }
                return Ok(());
            }
            let devices = sheen::gpu::list_devices()?;
            if devices.is_empty() {
                return Err(anyhow!("the Vulkan loader sees no device: install mesa-vulkan-drivers (lavapipe) or your GPU's driver"));
            }
            for d in devices {
                println!(
                    "{}\t{}\tVulkan {}\t{}",
                    d.name,
                    d.kind,
                    d.api_version,
                    if d.usable {
                        "usable"
                    } else {
                        "unusable: needs Vulkan 1.3"
                    }
                );
            }
            Ok(())
        }
    }
}

/// Renders one scene to `out`, with the optional comparison, report and explanation;
/// `scene_ms` is the time reading the scene file took, part of the report's `load`.
#[allow(clippy::too_many_arguments)]
fn render_one(
    renderer: &Renderer,
    options: &RenderOptions,
    (scene_data, scene_ms): (&Scene, f64),
    out: &Path,
    compare: Option<&str>,
    report: Option<&Path>,
    explain: bool,
    target: Option<sheen::target::Target>,
    files: &LayerFiles,
    start: Instant,
) -> Result<()> {
    let format = Format::of(out)?;
    let (mut rendered, chosen) = match target {
        None => (renderer.render(scene_data, format)?, None),
        Some(t) => {
            let (mut r, choice, calibration) =
                sheen::target::render(renderer, scene_data, t, format)?;
            sheen::target::attach(&mut r.report, &choice);
            if explain {
                print!("{}", calibration.text());
            }
            (r, Some(choice))
        }
    };
    rendered.report.timings_ms.load += scene_ms;
    print_warnings(&rendered.report);
    let scene_data = &match &chosen {
        // A comparison is with the scene as rendered, the chosen settings applied.
        Some(c) => sheen::target::applied(scene_data, c),
        None => scene_data.clone(),
    };
    if explain {
        print_explain(&rendered.report);
    }
    if let Some(c) = &chosen {
        println!("{}", sheen::target::line(c));
    }
    let reference = match compare.map(Reference::parse) {
        None => None,
        Some(r) => Some((r.name(), r.image(options, scene_data, format)?)),
    };
    let t = Instant::now();
    let written =
        sheen::layers::files::write_outputs(&rendered.image, &rendered.layers, out, files)?;
    rendered.report.timings_ms.write = t.elapsed().as_secs_f64() * 1e3;
    rendered.report.timings_ms.total = start.elapsed().as_secs_f64() * 1e3;
    let names: Vec<String> = written.iter().map(|p| p.display().to_string()).collect();
    println!(
        "{}",
        Done::new(&rendered.report, start).line(names.join(", "))
    );
    if let Some((name, image)) = reference {
        let c = compare_images(&rendered.image, &image)
            .with_context(|| format!("comparing with {name}"))?;
        print_comparison(&name, &c);
        rendered.report.error = Some(ErrorReport::new(&name, &c));
    }
    if let Some(r) = report {
        let json = serde_json::to_string_pretty(&rendered.report)?;
        write_atomic(r, json.as_bytes())?;
    }
    Ok(())
}

fn print_explain(report: &sheen::report::Report) {
    match &report.explain {
        Some(e) => print!("{}", e.text(&report.pipelines)),
        None => println!(
            "--explain: the {} backend builds no GPU resources",
            report.backend
        ),
    }
    print!("{}", report.notes_text());
}

/// One `sheen: warning: ` line on standard error per thing loading let through.
fn print_warnings(report: &sheen::report::Report) {
    for w in &report.warnings {
        eprintln!("sheen: warning: {w}");
    }
}

/// What the `sheen: wrote ...` line says of a rendered image; the time runs to when the line
/// is printed, after the file is written.
struct Done {
    summary: String,
    start: Instant,
}

impl Done {
    fn new(r: &sheen::report::Report, start: Instant) -> Self {
        Done {
            summary: format!(
                "{}x{}, {} triangles, {} on {}",
                r.width, r.height, r.triangles, r.backend, r.device
            ),
            start,
        }
    }

    fn line(&self, out: impl std::fmt::Display) -> String {
        format!(
            "sheen: wrote {out} ({}, {:.1} ms)",
            self.summary,
            self.start.elapsed().as_secs_f64() * 1e3
        )
    }
}

fn shading_of(s: ShadingArg) -> Shading {
    match s {
        ShadingArg::Flat => Shading::Flat,
        ShadingArg::Gouraud => Shading::Gouraud,
        ShadingArg::Phong => Shading::Phong,
    }
}

/// `sheen study`: one GPU renderer for every point, a progress bar, the summary at the end.
fn run_study(
    scene: &Scene,
    study: &sheen::scene::Study,
    out: &Path,
    options: &RenderOptions,
    diagrams: sheen::study::Diagrams,
) -> Result<()> {
    let renderer = Renderer::new(options)?;
    let bar = indicatif::ProgressBar::new(1);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} {elapsed} {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let outcome = sheen::study::run(scene, study, &renderer, out, diagrams, &mut |p| {
        bar.set_length(p.total as u64);
        bar.set_position(p.done as u64);
        bar.set_message(p.label.to_string());
    });
    bar.finish_and_clear();
    let outcome = outcome?;
    println!(
        "sheen: studied {} points on {} ({}x{}; ground truth {:.0} ms); wrote {}",
        outcome.points.len(),
        outcome.device,
        outcome.width,
        outcome.height,
        outcome.ground_truth_ms,
        out.join("study.png").display()
    );
    print!("{}", sheen::study::summary_text(&outcome));
    Ok(())
}

/// `--metric`: `all` (every metric's diagram too) or one metric.
fn metric_arg(
    metric: Option<&str>,
) -> Result<(Option<sheen::scene::Metric>, sheen::study::Diagrams)> {
    match metric {
        None => Ok((None, sheen::study::Diagrams::One)),
        Some("all") => Ok((None, sheen::study::Diagrams::EveryMetric)),
        Some(name) => Ok((
            Some(sheen::scene::Metric::parse(name).ok_or_else(|| {
                anyhow!(
                    "--metric {name:?}: expected all or one of {}",
                    sheen::scene::Metric::ALL.map(|m| m.name()).join(", ")
                )
            })?),
            sheen::study::Diagrams::One,
        )),
    }
}

/// The closing verdict of a suite: an error naming the failed cases.
fn suite_verdict(cases: &[sheen::suite::Case]) -> Result<()> {
    let failed: Vec<&str> = cases
        .iter()
        .filter(|c| !c.passed())
        .map(|c| c.name.as_str())
        .collect();
    if failed.is_empty() {
        return Ok(());
    }
    Err(Failed(format!(
        "{} of {} scenes failed: {}",
        failed.len(),
        cases.len(),
        failed.join(", ")
    ))
    .into())
}

/// `render --shard`: this shard's frames (with --frames) or scenes (several SCENEs).
fn render_shard(
    options: &RenderOptions,
    scenes: &[PathBuf],
    output: Option<PathBuf>,
    frames: Option<String>,
    shard: sheen::shard::Shard,
    force: bool,
) -> Result<()> {
    let run = match (frames, scenes) {
        (Some(range), [scene]) => {
            let out = output.ok_or_else(|| anyhow!("--shard with --frames needs -o PATTERN"))?;
            let bar = indicatif::ProgressBar::new(0);
            let run = sheen::shard::render::frames(
                options,
                &Scene::load(scene)?,
                parse_range(&range)?,
                &out,
                shard,
                force,
                |_| bar.inc(1),
            );
            bar.finish_and_clear();
            run?.line("frames")
        }
        (None, [_, _, ..]) => {
            let (dir, loaded) = several_scenes(output, scenes)?;
            sheen::shard::render::scenes(options, &loaded, &dir, shard, force, |out| {
                println!("sheen: wrote {}", out.display())
            })?
            .line("scenes")
        }
        _ => {
            return Err(anyhow!(
                "--shard takes one scene with --frames, or several scenes"
            ))
        }
    };
    println!("{run}");
    Ok(())
}

/// `study --shard`: this shard's points, with a progress bar.
fn study_shard(
    scene: &Scene,
    study: &sheen::scene::Study,
    out: &Path,
    options: &RenderOptions,
    shard: sheen::shard::Shard,
    force: bool,
) -> Result<()> {
    let bar = indicatif::ProgressBar::new(1);
    let run = sheen::shard::study::run(scene, study, options, out, shard, force, &mut |p| {
        bar.set_length(p.total as u64);
        bar.set_position(p.done as u64);
    });
    bar.finish_and_clear();
    println!("{}", run?.line("points"));
    Ok(())
}

/// `compare A B --layer LAYER` for a layer other than colour.
fn compare_layer(
    a: &Path,
    b: &Path,
    layer: Layer,
    args: &CompareLayerArgs,
    thresholds: &ThresholdArgs,
    diff: Option<PathBuf>,
    report: Option<PathBuf>,
) -> Result<()> {
    use sheen::layers::compare::{compare_layers, LayerThresholds};
    let colour_only = [
        ("--diff", diff.is_some()),
        ("--min-psnr", thresholds.min_psnr.is_some()),
        ("--flip-mean", thresholds.flip_mean.is_some()),
        ("--flip-percentile", thresholds.flip_percentile.is_some()),
        ("--ignore-edges", thresholds.ignore_edges),
        ("--tolerance-px", thresholds.tolerance_px != 0),
    ];
    if let Some((flag, _)) = colour_only.iter().find(|(_, set)| *set) {
        return Err(anyhow!(
            "{flag} compares colour only, not --layer {}",
            layer.name()
        ));
    }
    if let Some(r) = &report {
        check_writable(r)?;
    }
    let load = |p: &Path| sheen::layers::files::load_layer(p, layer, args.depth_scale);
    let (la, lb) = (load(a)?, load(b)?);
    let c = compare_layers(&la, &lb)?;
    println!("{}", c.line(&b.display().to_string()));
    let limits = LayerThresholds {
        max_abs: thresholds.max_abs,
        max_rmse: thresholds.max_rmse,
        max_rel: args.max_rel,
        max_mismatch: args.max_mismatch,
    };
    let verdict = if limits.any() {
        Some(c.check(&limits)?)
    } else {
        None
    };
    if let Some(r) = report {
        let json = serde_json::json!({ "a": a, "b": b, "layer": c, "verdict": verdict });
        write_atomic(&r, serde_json::to_string_pretty(&json)?.as_bytes())?;
    }
    match verdict {
        Some(v) if !v.pass => Err(Failed(format!(
            "{} vs {}: {}: {}",
            a.display(),
            b.display(),
            layer.name(),
            v.line()
        ))
        .into()),
        Some(v) => {
            println!("{}", v.line());
            Ok(())
        }
        None => Ok(()),
    }
}

fn compare_images(a: &Image, b: &Image) -> Result<Comparison> {
    Ok(compare(a, b)?)
}

fn print_comparison(reference: &str, c: &Comparison) {
    println!("{}", c.line(reference));
}

/// `A..B` (B excluded) or a single frame `A`.
fn parse_range(s: &str) -> Result<std::ops::Range<u32>> {
    let bad = || anyhow!("--frames {s:?}: expected A..B (B excluded) or A");
    match s.split_once("..") {
        Some((a, b)) => {
            Ok(a.trim().parse().map_err(|_| bad())?..b.trim().parse().map_err(|_| bad())?)
        }
        None => {
            let a: u32 = s.trim().parse().map_err(|_| bad())?;
            Ok(a..a + 1)
        }
    }
}

/// The output folder of several scenes (`-o`, default `.`, which must exist) and every
/// scene loaded, so that one bad scene fails before anything renders.
fn several_scenes(
    output: Option<PathBuf>,
    scenes: &[PathBuf],
) -> Result<(PathBuf, Vec<(PathBuf, Scene)>)> {
    let dir = output.unwrap_or_else(|| PathBuf::from("."));
    if !dir.is_dir() {
        return Err(anyhow!(
            "{}: with several scenes, -o names an existing folder",
            dir.display()
        ));
    }
    let loaded = scenes
        .iter()
        .map(|p| Ok((p.clone(), Scene::load(p)?)))
        .collect::<sheen::Result<Vec<_>>>()?;
    Ok((dir, loaded))
}

/// Fails early, before any rendering, if `path`'s folder does not exist.
fn check_writable(path: &Path) -> Result<()> {
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    if !dir.is_dir() {
        return Err(anyhow!(
            "{}: the folder {} does not exist",
            path.display(),
            dir.display()
        ));
    }
    Ok(())
}
