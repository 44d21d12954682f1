//! `sheen render`: one scene, several scenes, `--frames`, `--shard`, and `render merge`.

use super::{print_explain, print_warnings, BackendArg, Done, MemoryArg, ShadingArg, ShardArgs};
use anyhow::{anyhow, Result};
use clap::Subcommand;
use sheen::batch::{load_scenes, parse_range};
use sheen::compare::Reference;
use sheen::image::check_writable;
use sheen::layers::files::LayerFiles;
use sheen::layers::LayerSpec;
use sheen::single::{default_output, Event, Single};
use sheen::{RenderOptions, Renderer, Scene};
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct RenderArgs {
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
    /// Fail a frame whose GPU wait takes longer than SECONDS, and open the device again
    /// (0: wait for ever) [default: SHEEN_GPU_TIMEOUT, else 120].
    #[arg(long, value_name = "SECONDS", value_parser = super::seconds)]
    gpu_timeout: Option<std::time::Duration>,
    /// Choose technique, subdivisions, light samples and MSAA to meet METRIC=VALUE (e.g.
    /// interior_psnr=40 or rmse=0.003) at the least predicted cost, and render with them.
    #[arg(long, value_name = "METRIC=VALUE")]
    target: Option<String>,
    #[command(flatten)]
    layers: LayerArgs,
    #[command(flatten)]
    shard: ShardArgs,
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

impl RenderArgs {
    fn options(&self) -> RenderOptions {
        RenderOptions {
            backend: self.backend.backend(),
            shading: self.shading.map(ShadingArg::shading),
            width: self.width,
            height: self.height,
            validate: self.validate,
            device: self.device.clone(),
            no_specialize: self.no_specialize,
            no_cache: self.no_cache,
            no_cull: self.no_cull,
            supersample: self.ss,
            memory: self.memory.map(MemoryArg::path),
            layers: None,
            gpu_timeout: self.gpu_timeout,
            ..RenderOptions::default()
        }
    }
}

pub fn exec(args: RenderArgs, process_start: Instant) -> Result<()> {
    if let Some(RenderAction::Merge { dirs }) = &args.action {
        return merge(dirs);
    }
    let target = args
        .target
        .as_deref()
        .map(sheen::target::Target::parse)
        .transpose()?;
    let options = args.options();
    if let Some(r) = &args.report {
        check_writable(r)?;
    }
    let several = args.scenes.len() > 1;
    if args.layers.given() && (args.shard.shard.is_some() || several || target.is_some()) {
        return Err(anyhow!(
            "--layers and --layer-out take a single scene and no --shard or --target"
        ));
    }
    if let Some(s) = args.shard.get()? {
        if args.compare.is_some() || args.report.is_some() || target.is_some() {
            return Err(anyhow!(
                "--shard renders frames or several scenes: no --compare, --report or --target"
            ));
        }
        return shard(&options, args, s);
    }
    if target.is_some() && (args.frames.is_some() || several) {
        return Err(anyhow!("--target takes a single scene and no --frames"));
    }
    if several {
        if args.frames.is_some() || args.compare.is_some() || args.report.is_some() {
            return Err(anyhow!(
                "--frames, --compare and --report take a single scene"
            ));
        }
        return scenes(&options, args);
    }
    one_scene(options, args, target, process_start)
}

/// `render merge DIR...`.
fn merge(dirs: &[PathBuf]) -> Result<()> {
    let m = sheen::shard::render::merge(dirs)?;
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

/// Several scenes on one renderer, each to its own file in the `-o` folder.
fn scenes(options: &RenderOptions, args: RenderArgs) -> Result<()> {
    let (dir, loaded) = load_scenes(args.output, &args.scenes)?;
    let renderer = Renderer::new(options)?;
    sheen::batch::render_scenes(
        &renderer,
        &loaded,
        &dir,
        |report| {
            print_warnings(report);
            if args.explain {
                print_explain(report)
            }
        },
        |report, out, start| println!("{}", Done::new(report, start).line(out.display())),
    )?;
    Ok(())
}

/// One scene: `--frames`, or one image (with `--compare`, `--report`, `--target`).
fn one_scene(
    mut options: RenderOptions,
    args: RenderArgs,
    target: Option<sheen::target::Target>,
    process_start: Instant,
) -> Result<()> {
    let scene = args.scenes.first();
    let t = Instant::now();
    let scene_data = match scene {
        Some(p) => Scene::load(p)?,
        None => Scene::default_scene(),
    };
    let scene_ms = t.elapsed().as_secs_f64() * 1e3;
    let out = args
        .output
        .clone()
        .unwrap_or_else(|| default_output(scene.map(PathBuf::as_path)));
    let range = args.frames.as_deref().map(parse_range).transpose()?;
    if let Some(range) = &range {
        sheen::batch::check_range(&scene_data, range)?;
    }
    // Where every layer goes is settled before anything renders: a bad --layer-out
    // fails at once.
    let l = &args.layers;
    let (layers, files) = LayerFiles::resolve(
        &scene_data,
        l.layers.as_deref(),
        &l.layer_out,
        l.depth_scale,
    )?;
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
        return frames(&renderer, &scene_data, range, &out, &files);
    }
    let job = Single {
        out: &out,
        files: &files,
        reference: args.compare.as_deref().map(Reference::parse),
        target,
        report: args.report.as_deref(),
        scene_ms,
        start: process_start,
    };
    let explain = args.explain;
    sheen::single::render(&renderer, &options, &scene_data, &job, |e| {
        print_event(e, explain, process_start)
    })?;
    Ok(())
}

/// What `sheen render SCENE` prints at each step of [`sheen::single::render`].
fn print_event(e: Event<'_>, explain: bool, start: Instant) {
    match e {
        Event::Rendered {
            report,
            calibration,
            choice,
        } => {
            if let (true, Some(c)) = (explain, calibration) {
                print!("{}", c.text());
            }
            print_warnings(report);
            if explain {
                print_explain(report);
            }
            if let Some(c) = choice {
                println!("{}", sheen::target::line(c));
            }
        }
        Event::Written { report, files } => {
            let names: Vec<String> = files.iter().map(|p| p.display().to_string()).collect();
            println!("{}", Done::new(report, start).line(names.join(", ")));
        }
        Event::Compared {
            reference,
            comparison,
        } => println!("{}", comparison.line(reference)),
    }
}

/// `--frames A..B` of one scene, with a progress bar.
fn frames(
    renderer: &Renderer,
    scene: &Scene,
    range: std::ops::Range<u32>,
    out: &std::path::Path,
    files: &LayerFiles,
) -> Result<()> {
    let total = range.len();
    let t = Instant::now();
    let bar = super::progress_bar(
        total as u64,
        "{bar:40} {pos}/{len} frames {per_sec} eta {eta}",
    );
    let stats =
        sheen::batch::render_animation(renderer, scene, range.clone(), out, files, |_| bar.inc(1));
    bar.finish_and_clear();
    let stats = match stats {
        Err(sheen::Error::Interrupted {
            signal,
            done,
            total,
            units,
        }) => {
            // Frames are written in order: the rest is one range.
            let from = range.start + done as u32;
            eprintln!(
                "sheen: interrupted by {}: {done} of {total} {units} done, each written whole; --frames {from}..{} renders the rest",
                sheen::stop::signal_name(signal),
                range.end
            );
            std::process::exit(128 + signal);
        }
        other => other?,
    };
    println!(
        "sheen: wrote {} frames to {} ({:.1} fps, {:.1} ms)",
        stats.frames,
        sheen::batch::frame_path(out, 0).display(),
        stats.fps,
        t.elapsed().as_secs_f64() * 1e3
    );
    Ok(())
}

/// `render --shard`: this shard's frames (with --frames) or scenes (several SCENEs).
fn shard(options: &RenderOptions, args: RenderArgs, shard: sheen::shard::Shard) -> Result<()> {
    let force = args.shard.force;
    let run = match (args.frames, args.scenes.as_slice()) {
        (Some(range), [scene]) => {
            let out = args
                .output
                .ok_or_else(|| anyhow!("--shard with --frames needs -o PATTERN"))?;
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
            run.map_err(resumable)?.line("frames")
        }
        (None, scenes @ [_, _, ..]) => {
            let (dir, loaded) = load_scenes(args.output, scenes)?;
            sheen::shard::render::scenes(options, &loaded, &dir, shard, force, |out| {
                println!("sheen: wrote {}", out.display())
            })
            .map_err(resumable)?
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

/// A sharded job's error, with what a rerun does after an interruption: the manifest has
/// every unit written, and the same command renders the rest.
fn resumable(e: sheen::Error) -> anyhow::Error {
    match e {
        sheen::Error::Interrupted { .. } => anyhow::Error::from(e).context(
            "the same command renders the rest (the shard's manifest records what is done)",
        ),
        e => e.into(),
    }
}
