//! `sheen bench`: where a frame's time goes, specialized against generic pipelines, one
//! frame at a time against a batch with two frames in flight, and how cost scales.
//!
//! Every figure is a median over the measured frames, taken after warm-up frames; ratios
//! compare numbers measured in the same run on the same device. Nothing here asserts a
//! speed: this is measurement for people, not a test.

#![forbid(unsafe_code)]

use crate::gpu::{ContextOptions, GpuRenderer, GpuScene, MemoryPath, PrepareOptions};
use crate::image::{Format, Image};
use crate::scene::{Object, Scene};
use crate::shading::Prepared;
use crate::writer::BackgroundWriter;
use crate::Result;
use serde::Serialize;
use std::time::Instant;

/// What to measure.
#[derive(Clone, Debug)]
pub struct BenchOptions {
    /// Measured frames per configuration.
    pub frames: usize,
    /// Frames rendered first and not measured.
    pub warmup: usize,
    /// Vulkan validation (it slows everything; off for real measurements).
    pub validate: bool,
    /// Device name filter.
    pub device: Option<String>,
    /// The memory path (`--memory`).
    pub memory: MemoryPath,
    /// The sheen binary, to measure the floors with `sheen devices --open --draw` in a
    /// process of its own (`None`: no floors).
    pub floor_command: Option<std::path::PathBuf>,
    /// Milliseconds the caller spent reading the scene file, counted in `load_ms`.
    pub scene_load_ms: f64,
}

impl Default for BenchOptions {
    fn default() -> Self {
        BenchOptions {
            frames: 30,
            warmup: 3,
            validate: false,
            device: None,
            memory: MemoryPath::Auto,
            floor_command: None,
            scene_load_ms: 0.0,
        }
    }
}

impl BenchOptions {
    /// A cold, in-memory pipeline cache, so that "cold" figures are cold.
    fn context_options(&self) -> ContextOptions {
        ContextOptions {
            validate: self.validate,
            device: self.device.clone(),
            pipeline_cache: false,
            memory: self.memory,
            gpu_timeout: None,
        }
    }
}

/// Medians of one pipeline configuration, in milliseconds.
#[derive(Clone, Debug, Serialize)]
pub struct BenchBlock {
    /// Measured frames.
    pub frames: usize,
    /// Wall time of one frame: record, submit, wait, pixels into host memory. Measured
    /// without timestamp queries, which cost time of their own on some devices.
    pub frame_ms_median: f64,
    /// The same over as many frames, alternating with those, that record timestamp queries.
    pub frame_ms_median_timed: f64,
    /// GPU time of the draws (timestamp queries).
    pub gpu_ms_median: Option<f64>,
    /// `frame - gpu` of each timestamped frame: what the host adds around the GPU work.
    pub cpu_overhead_ms_median: Option<f64>,
    /// Copying pixels out of the mapped readback buffer.
    pub readback_ms_median: f64,
    /// PNG encoding of one frame (in memory).
    pub encode_ms_median: f64,
    /// Building the pipelines with an empty pipeline cache.
    pub pipelines_ms_cold: f64,
    /// Building them again with the cache filled by the first build.
    pub pipelines_ms_cached: f64,
    /// Vertex data to the device through the staging buffer.
    pub upload_ms: f64,
    /// `1000 / frame_ms_median`.
    pub fps: f64,
}

/// The whole benchmark report (`sheen bench --report FILE`).
#[derive(Clone, Debug, Serialize)]
pub struct BenchReport {
    /// The device.
    pub device: String,
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Triangles drawn per frame.
    pub triangles: usize,
    /// Measured frames per configuration.
    pub frames: usize,
    /// Instance and device creation.
    pub setup_ms: f64,
    /// Reading the scene: the scene file and every mesh file, parsed, checked and resolved
    /// into triangles (the report's `timings_ms.load`).
    pub load_ms: f64,
    /// From `main` to the first PNG written to disk (specialized pipelines, cold cache).
    pub first_image_ms: f64,
    /// Where the first image's time goes, against the driver's floor.
    pub first_image: FirstImage,
    /// Specialized: see [`BenchBlock::frame_ms_median`].
    pub frame_ms_median: f64,
    /// Specialized: see [`BenchBlock::gpu_ms_median`].
    pub gpu_ms_median: Option<f64>,
    /// Specialized: see [`BenchBlock::pipelines_ms_cold`].
    pub pipelines_ms_cold: f64,
    /// Specialized: see [`BenchBlock::pipelines_ms_cached`].
    pub pipelines_ms_cached: f64,
    /// All specialized figures.
    pub specialized: BenchBlock,
    /// The same with `--no-specialize` pipelines.
    pub unspecialized: BenchBlock,
    /// `unspecialized / specialized` frame and GPU medians (> 1: specialization is faster).
    pub speedup: Speedup,
    /// Specialized again with every triangle drawn (`--no-cull`); its pipelines are the
    /// specialized ones, so its pipeline times are those.
    pub unculled: BenchBlock,
    /// `unculled / specialized` frame and GPU medians (> 1: leaving out hidden back faces
    /// is faster).
    pub cull_speedup: Speedup,
    /// Frames per second rendering and encoding one frame at a time.
    pub fps_one_at_a_time: f64,
    /// Frames per second with two frames in flight and PNG encoding on another thread.
    pub fps_batch: f64,
}

/// The first image's time split into its steps, and the floors under it, measured in the
/// same run by a process that creates the Vulkan instance and device and then draws one
/// triangle with the least pipeline (`sheen devices --open --draw`), timed from its start,
/// the medians of 3.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct FirstImage {
    /// The floor (`None` where no floor command was given).
    pub floor_ms: Option<f64>,
    /// From `main` to the PNG on disk.
    pub total_ms: f64,
    /// `total - floor`: what sheen adds to the driver's own start.
    pub above_floor_ms: Option<f64>,
    /// The floor with a first draw: the instance, the device and one triangle drawn with
    /// the least pipeline and read back. What it adds to `floor` is the driver's cost of any
    /// first draw (on lavapipe, its one-time compile set-up).
    pub least_draw_ms: Option<f64>,
    /// `total - least_draw`: what sheen's own shading, buffers and PNG add.
    pub above_least_draw_ms: Option<f64>,
    /// Instance, device, pipeline cache and layouts in this process.
    pub setup_ms: f64,
    /// Building the scene's pipelines, cold cache.
    pub pipelines_ms: f64,
    /// Geometry upload, targets and uniform buffers.
    pub upload_ms: f64,
    /// The first frame, submit to pixels in host memory (lavapipe compiles its shader
    /// variants for the draw here).
    pub first_draw_ms: f64,
    /// PNG encoding, writing and renaming into place.
    pub write_ms: f64,
    /// Everything else: process start, loading the libraries, and whatever of loading the
    /// scene (which runs beside the set-up) outlasts the set-up.
    pub rest_ms: f64,
}

/// Runs `cmd devices --open --draw` three times and returns the median times it reports
/// from its process start to its device ready and to its first draw done.
fn floors(cmd: &std::path::Path, o: &BenchOptions) -> Result<(f64, f64)> {
    let (mut opened, mut drew) = (Vec::new(), Vec::new());
    for _ in 0..3 {
        let mut c = std::process::Command::new(cmd);
        c.args(["devices", "--open", "--draw"]);
        if let Some(d) = &o.device {
            c.args(["--device", d]);
        }
        let out = c
            .env_remove("SHEEN_VALIDATE")
            .output()
            .map_err(|e| crate::Error::io(cmd, e))?;
        let text = String::from_utf8_lossy(&out.stdout);
        let time = |prefix: &str| {
            text.lines().find_map(|l| {
                l.strip_prefix(prefix)?
                    .strip_suffix(" ms")?
                    .parse::<f64>()
                    .ok()
            })
        };
        let (Some(o), Some(d)) = (time("opened in "), time("drew in ")) else {
            return Err(crate::Error::Usage(format!(
                "{} devices --open --draw printed no times: {}",
                cmd.display(),
                String::from_utf8_lossy(&out.stderr).trim()
            )));
        };
        opened.push(o);
        drew.push(d);
    }
    Ok((median(opened), median(drew)))
}

impl FirstImage {
    /// The lines `sheen bench` prints.
    pub fn text(&self) -> String {
        let floor = match (self.floor_ms, self.above_floor_ms) {
            (Some(f), Some(a)) => {
                format!("floor (instance + device alone) {f:.1} ms, {a:.1} ms above it; ")
            }
            _ => String::new(),
        };
        let least = match (self.least_draw_ms, self.above_least_draw_ms) {
            (Some(l), Some(a)) => format!(
                "with the least first draw (one triangle, the least pipeline) {l:.1} ms, {a:.1} ms above it; "
            ),
            _ => String::new(),
        };
        format!(
            "first image {:.1} ms: {floor}{least}set-up {:.1}, pipelines {:.1}, upload {:.1}, first draw {:.1}, write {:.1}, rest {:.1}\n",
            self.total_ms,
            self.setup_ms,
            self.pipelines_ms,
            self.upload_ms,
            self.first_draw_ms,
            self.write_ms,
            self.rest_ms
        )
    }
}

/// Ratios of medians measured in the same run.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Speedup {
    /// Frame wall time.
    pub frame: f64,
    /// GPU time.
    pub gpu: Option<f64>,
}

impl Speedup {
    /// `slow / fast`, frame and GPU medians.
    fn of(slow: &BenchBlock, fast: &BenchBlock) -> Self {
        Speedup {
            frame: slow.frame_ms_median / fast.frame_ms_median.max(1e-9),
            gpu: match (slow.gpu_ms_median, fast.gpu_ms_median) {
                (Some(u), Some(s)) if s > 0.0 => Some(u / s),
                _ => None,
            },
        }
    }
}

/// The median of `v` (the mean of the middle two for an even count; 0 when empty).
pub fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

fn encode_png(img: &Image) -> Result<f64> {
    let t = Instant::now();
    img.encode(Format::Png, std::path::Path::new("frame.png"))?;
    Ok(ms(t))
}

/// Renders `frames` frames one at a time (after `warmup`), collecting medians, and as many
/// again with timestamp queries, alternating so that neither set gets the warmer state: the
/// untimed ones give wall, readback and encoding, the timed ones GPU time and what the host
/// adds to it.
fn measure(
    scene: &mut GpuScene<'_>,
    p: &Prepared,
    o: &BenchOptions,
    cold: f64,
    cached: f64,
) -> Result<BenchBlock> {
    for _ in 0..o.warmup {
        let f = scene.render(p)?;
        scene.pixel_pool().recycle(f.image);
    }
    let (mut frame, mut readback, mut encode) = (vec![], vec![], vec![]);
    let (mut timed, mut gpu, mut over) = (vec![], vec![], vec![]);
    for i in 0..2 * o.frames {
        let timing = i % 2 == 1;
        scene.set_timing(timing);
        let f = scene.render(p)?;
        if timing {
            timed.push(f.timings.frame);
            if let Some(g) = f.timings.gpu {
                gpu.push(g);
                over.push(f.timings.frame - g);
            }
        } else {
            frame.push(f.timings.frame);
            readback.push(f.timings.readback);
            encode.push(encode_png(&f.image)?);
        }
        scene.pixel_pool().recycle(f.image);
    }
    scene.set_timing(true);
    let frame_ms_median = median(frame);
    Ok(BenchBlock {
        frames: o.frames,
        frame_ms_median,
        frame_ms_median_timed: median(timed),
        gpu_ms_median: (!gpu.is_empty()).then(|| median(gpu)),
        cpu_overhead_ms_median: (!over.is_empty()).then(|| median(over)),
        readback_ms_median: median(readback),
        encode_ms_median: median(encode),
        pipelines_ms_cold: cold,
        pipelines_ms_cached: cached,
        upload_ms: scene.timings.upload,
        fps: 1000.0 / frame_ms_median.max(1e-9),
    })
}

/// Runs the benchmark on `scene`. `process_start` is taken at the top of `main`.
pub fn run(scene: &Scene, o: &BenchOptions, process_start: Instant) -> Result<BenchReport> {
    // The device opens on another thread while this one loads the scene, as `sheen render` does
    // (`Renderer::with_scene`), so that the first image is timed the way a user meets it.
    // The scene's error wins where both fail.
    let reader = crate::render::Reader::Gpu;
    let ((renderer, setup_ms), p) = crate::render::load_beside(scene, None, reader, || {
        let t = Instant::now();
        (GpuRenderer::new(&o.context_options()), ms(t))
    });
    let p = p?;
    let renderer = renderer?;
    let load_ms = o.scene_load_ms + p.load_ms;

    // Specialized, cold: the first image, written to disk as a user would.
    let mut spec = renderer.prepare(&p, Format::Png, true, 1)?;
    let cold = spec.timings.pipelines;
    let first = spec.render(&p)?;
    let tmp = std::env::temp_dir().join(format!("sheen-bench-{}.png", std::process::id()));
    let t = Instant::now();
    first.image.save(&tmp)?;
    let write_ms = ms(t);
    let first_image_ms = ms(process_start);
    let _ = std::fs::remove_file(&tmp);
    let (floor_ms, least_draw_ms) = match &o.floor_command {
        Some(cmd) => {
            let (f, l) = floors(cmd, o)?;
            (Some(f), Some(l))
        }
        None => (None, None),
    };
    let parts = setup_ms
        + cold
        + spec.timings.upload
        + spec.timings.targets
        + first.timings.frame
        + write_ms;
    let first_image = FirstImage {
        floor_ms,
        total_ms: first_image_ms,
        above_floor_ms: floor_ms.map(|f| first_image_ms - f),
        least_draw_ms,
        above_least_draw_ms: least_draw_ms.map(|l| first_image_ms - l),
        setup_ms,
        pipelines_ms: cold,
        upload_ms: spec.timings.upload + spec.timings.targets,
        first_draw_ms: first.timings.frame,
        write_ms,
        rest_ms: first_image_ms - parts,
    };
    let cached = renderer
        .prepare(&p, Format::Png, true, 1)?
        .timings
        .pipelines;
    let specialized = measure(&mut spec, &p, o, cold, cached)?;
    drop(spec);
    let mut every = renderer.prepare_with(
        &p,
        &PrepareOptions {
            format: Format::Png,
            specialize: true,
            slots: 1,
            cull: false,
            layers: crate::layers::LayerSpec::default(),
            reuse_pipelines: false,
        },
    )?;
    let unculled = measure(&mut every, &p, o, cold, cached)?;
    drop(every);

    let mut generic = renderer.prepare(&p, Format::Png, false, 1)?;
    let g_cold = generic.timings.pipelines;
    let g_cached = renderer
        .prepare(&p, Format::Png, false, 1)?
        .timings
        .pipelines;
    let unspecialized = measure(&mut generic, &p, o, g_cold, g_cached)?;
    drop(generic);

    // Throughput: render + encode, one frame at a time, then two in flight with an encoder
    // thread.
    let mut single = renderer.prepare(&p, Format::Png, true, 1)?;
    single.set_timing(false);
    let t = Instant::now();
    for _ in 0..o.frames {
        let f = single.render(&p)?;
        encode_png(&f.image)?;
        single.pixel_pool().recycle(f.image);
    }
    let fps_one_at_a_time = o.frames as f64 / t.elapsed().as_secs_f64();
    drop(single);
    let mut batch = renderer.prepare(&p, Format::Png, true, 2)?;
    batch.set_timing(false);
    let pool = batch.pixel_pool();
    let writer = BackgroundWriter::new(2, move |img: Image| {
        encode_png(&img)?;
        pool.recycle(img);
        Ok(())
    });
    let t = Instant::now();
    let mut frame = p.clone();
    let sent = batch.render_frames(
        o.frames,
        &mut frame,
        |_, _| Ok(()),
        |_, f| writer.write(f.image),
    );
    let encoded = writer.finish();
    sent?;
    encoded?;
    let fps_batch = o.frames as f64 / t.elapsed().as_secs_f64();

    let speedup = Speedup::of(&unspecialized, &specialized);
    let cull_speedup = Speedup::of(&unculled, &specialized);
    Ok(BenchReport {
        device: renderer.device_info().name.clone(),
        width: p.width,
        height: p.height,
        triangles: p.triangle_count(),
        frames: o.frames,
        setup_ms,
        load_ms,
        first_image_ms,
        first_image,
        frame_ms_median: specialized.frame_ms_median,
        gpu_ms_median: specialized.gpu_ms_median,
        pipelines_ms_cold: specialized.pipelines_ms_cold,
        pipelines_ms_cached: specialized.pipelines_ms_cached,
        specialized,
        unspecialized,
        speedup,
        unculled,
        cull_speedup,
        fps_one_at_a_time,
        fps_batch,
    })
}

impl BenchReport {
    /// The table `sheen bench` prints.
    pub fn table(&self) -> String {
        let opt = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x:.3}"));
        let (s, u) = (&self.specialized, &self.unspecialized);
        let mut out = format!(
            "{} | {}x{} | {} triangles | {} frames (medians, ms)\n",
            self.device, self.width, self.height, self.triangles, self.frames
        );
        out += &format!(
            "{:<22}{:>14}{:>14}{:>10}\n",
            "", "specialized", "generic", "ratio"
        );
        let row = |name: &str, a: String, b: String, r: String| {
            format!("{name:<22}{a:>14}{b:>14}{r:>10}\n")
        };
        let ratio = |a: f64, b: f64| {
            if a > 0.0 {
                format!("{:.2}x", b / a)
            } else {
                "-".into()
            }
        };
        out += &row(
            "frame (wall)",
            format!("{:.3}", s.frame_ms_median),
            format!("{:.3}", u.frame_ms_median),
            ratio(s.frame_ms_median, u.frame_ms_median),
        );
        out += &row(
            "frame (timestamped)",
            format!("{:.3}", s.frame_ms_median_timed),
            format!("{:.3}", u.frame_ms_median_timed),
            ratio(s.frame_ms_median_timed, u.frame_ms_median_timed),
        );
        out += &row(
            "gpu (timestamps)",
            opt(s.gpu_ms_median),
            opt(u.gpu_ms_median),
            self.speedup.gpu.map_or("-".into(), |r| format!("{r:.2}x")),
        );
        out += &row(
            "cpu overhead (timed)",
            opt(s.cpu_overhead_ms_median),
            opt(u.cpu_overhead_ms_median),
            String::new(),
        );
        out += &row(
            "readback",
            format!("{:.3}", s.readback_ms_median),
            format!("{:.3}", u.readback_ms_median),
            String::new(),
        );
        out += &row(
            "png encode",
            format!("{:.3}", s.encode_ms_median),
            format!("{:.3}", u.encode_ms_median),
            String::new(),
        );
        out += &row(
            "pipelines (cold)",
            format!("{:.3}", s.pipelines_ms_cold),
            format!("{:.3}", u.pipelines_ms_cold),
            String::new(),
        );
        out += &row(
            "pipelines (cached)",
            format!("{:.3}", s.pipelines_ms_cached),
            format!("{:.3}", u.pipelines_ms_cached),
            String::new(),
        );
        out += &row(
            "upload",
            format!("{:.3}", s.upload_ms),
            format!("{:.3}", u.upload_ms),
            String::new(),
        );
        out += &row(
            "fps",
            format!("{:.1}", s.fps),
            format!("{:.1}", u.fps),
            String::new(),
        );
        out += &format!(
            "setup {:.1} ms | load {:.1} ms | first image {:.1} ms after start | throughput with encoding: {:.1} fps one at a time, {:.1} fps with 2 frames in flight ({:.2}x)\n",
            self.setup_ms,
            self.load_ms,
            self.first_image_ms,
            self.fps_one_at_a_time,
            self.fps_batch,
            self.fps_batch / self.fps_one_at_a_time.max(1e-9)
        );
        let c = &self.unculled;
        out += &format!(
            "every triangle drawn (--no-cull): frame {:.3} ms, gpu {} ms: leaving out hidden back faces is {:.2}x faster per frame\n",
            c.frame_ms_median,
            opt(c.gpu_ms_median),
            self.cull_speedup.frame
        );
        out += &self.first_image.text();
        out
    }
}

/// One row of the scaling table.
#[derive(Clone, Debug, Serialize)]
pub struct ScalingRow {
    /// "triangles" or "resolution".
    pub axis: &'static str,
    /// Triangles drawn.
    pub triangles: usize,
    /// Image side in pixels (square images).
    pub side: u32,
    /// Median frame wall time.
    pub frame_ms_median: f64,
    /// Median GPU time.
    pub gpu_ms_median: Option<f64>,
}

/// The scaling table and the fitted log-log slopes.
#[derive(Clone, Debug, Serialize)]
pub struct Scaling {
    /// Every measured point.
    pub rows: Vec<ScalingRow>,
    /// d log(frame ms) / d log(triangles).
    pub slope_triangles: f64,
    /// d log(frame ms) / d log(pixels).
    pub slope_pixels: f64,
}

impl Scaling {
    /// The table `sheen bench --scaling` prints.
    pub fn table(&self) -> String {
        let mut out = format!(
            "{:<12}{:>12}{:>8}{:>14}{:>12}\n",
            "axis", "triangles", "side", "frame ms", "gpu ms"
        );
        for r in &self.rows {
            out += &format!(
                "{:<12}{:>12}{:>8}{:>14.3}{:>12}\n",
                r.axis,
                r.triangles,
                r.side,
                r.frame_ms_median,
                r.gpu_ms_median.map_or("-".into(), |g| format!("{g:.3}"))
            );
        }
        out += &format!(
            "fitted log-log slopes: {:.2} per triangle axis, {:.2} per pixel axis\n",
            self.slope_triangles, self.slope_pixels
        );
        out
    }
}

/// Throughput of one shared renderer rendering from several threads at once.
#[derive(Clone, Debug, Serialize)]
pub struct Threads {
    /// Threads rendering at once.
    pub threads: usize,
    /// Frames each thread rendered.
    pub frames_per_thread: usize,
    /// Frames per second of one thread alone, measured in the same run.
    pub fps_one_thread: f64,
    /// Frames per second of all threads together.
    pub fps_threads: f64,
    /// `fps_threads / fps_one_thread`.
    pub ratio: f64,
}

/// Renders `scene` with one shared [`GpuRenderer`], first on one thread and then on
/// `threads` threads at once (each with its own [`GpuScene`], as any two users of one
/// renderer would have), `frames` frames per thread after `warmup`, and compares the
/// throughputs. Both runs are repeated three times, alternating, and the medians compared.
pub fn threads(scene: &Scene, o: &BenchOptions, threads: usize) -> Result<Threads> {
    let renderer = GpuRenderer::new(&o.context_options())?;
    let p = Prepared::drawn(scene, None)?;
    let run = |n: usize| -> Result<f64> {
        let t = Instant::now();
        std::thread::scope(|scope| {
            let handles: Vec<_> = (0..n)
                .map(|_| {
                    scope.spawn(|| -> Result<()> {
                        let mut g = renderer.prepare(&p, Format::Png, true, 1)?;
                        g.set_timing(false);
                        for _ in 0..o.warmup + o.frames {
                            let f = g.render(&p)?;
                            g.pixel_pool().recycle(f.image);
                        }
                        Ok(())
                    })
                })
                .collect();
            handles.into_iter().try_for_each(|h| {
                h.join()
                    .unwrap_or_else(|_| Err(crate::Error::Usage("a bench thread panicked".into())))
            })
        })?;
        Ok((n * (o.warmup + o.frames)) as f64 / t.elapsed().as_secs_f64())
    };
    let (mut one, mut many) = (Vec::new(), Vec::new());
    for _ in 0..3 {
        one.push(run(1)?);
        many.push(run(threads.max(1))?);
    }
    let (fps_one_thread, fps_threads) = (median(one), median(many));
    Ok(Threads {
        threads: threads.max(1),
        frames_per_thread: o.warmup + o.frames,
        fps_one_thread,
        fps_threads,
        ratio: fps_threads / fps_one_thread.max(1e-9),
    })
}

impl Threads {
    /// The line `sheen bench --threads N` prints.
    pub fn line(&self) -> String {
        format!(
            "threads: one renderer shared by {} threads: {:.1} fps against {:.1} fps on one thread ({:.2}x; {} frames per thread, medians of 3 alternating runs)\n",
            self.threads, self.fps_threads, self.fps_one_thread, self.ratio, self.frames_per_thread
        )
    }
}

/// Least-squares slope of `ln y` against `ln x`.
pub fn loglog_slope(points: &[(f64, f64)]) -> f64 {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .filter(|(x, y)| *x > 0.0 && *y > 0.0)
        .map(|(x, y)| (x.ln(), y.ln()))
        .collect();
    let n = pts.len() as f64;
    if n < 2.0 {
        return f64::NAN;
    }
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
    sxy / sxx
}

/// The triangle counts of the scaling table's triangle axis.
pub const SCALING_TRIANGLES: [f64; 5] = [1e3, 1e4, 1e5, 1e6, 1e7];

/// The image sides (square images) of the scaling table's resolution axis.
pub const SCALING_SIDES: [u32; 5] = [256, 512, 1024, 2048, 4096];

/// The scaling table as `sheen bench --scaling --max-triangles MAX` measures it: the
/// triangle axis up to `max_triangles`, at most 10 frames per point after one warm-up
/// frame (each point is one configuration of many; the table fits slopes, not medians).
pub fn scaling_table(
    o: &BenchOptions,
    max_triangles: f64,
    progress: impl FnMut(&str),
) -> Result<Scaling> {
    let triangles: Vec<f64> = SCALING_TRIANGLES
        .into_iter()
        .filter(|t| *t <= max_triangles)
        .collect();
    let o = BenchOptions {
        frames: o.frames.clamp(1, 10),
        warmup: 1,
        ..o.clone()
    };
    scaling(&o, &triangles, &SCALING_SIDES, progress)
}

/// Times a Phong sphere with one point and one directional light while the triangle count
/// (at 512x512) and then the resolution (at about 1e4 triangles) grow.
pub fn scaling(
    o: &BenchOptions,
    triangles: &[f64],
    sides: &[u32],
    mut progress: impl FnMut(&str),
) -> Result<Scaling> {
    let renderer = GpuRenderer::new(&o.context_options())?;
    let base = Scene::from_toml(
        "[[light]]\ntype = \"point\"\nposition = [2.0, 3.0, 4.0]\nattenuation = [1.0, 0.0, 0.02]\n[[light]]\ntype = \"directional\"\n",
        None,
    )?;
    let mut rows = Vec::new();
    let mut point = |axis: &'static str, subdivisions: u32, side: u32| -> Result<ScalingRow> {
        let mut s = base.clone();
        s.output.width = side;
        s.output.height = side;
        s.objects = vec![Object {
            subdivisions,
            ..Object::new("sphere")
        }];
        let p = Prepared::drawn(&s, None)?;
        let mut g = renderer.prepare(&p, Format::Png, true, 1)?;
        let b = measure(&mut g, &p, o, 0.0, 0.0)?;
        progress(&format!(
            "{axis}: {} triangles at {side}x{side}: {:.2} ms",
            p.triangle_count(),
            b.frame_ms_median
        ));
        Ok(ScalingRow {
            axis,
            triangles: p.triangle_count(),
            side,
            frame_ms_median: b.frame_ms_median,
            gpu_ms_median: b.gpu_ms_median,
        })
    };
    for &t in triangles {
        // A UV sphere of s segments has 2 s (ceil(s/2) - 1) triangles, about s^2.
        let s = (t.sqrt().round() as u32).clamp(3, 4096);
        rows.push(point("triangles", s, 512)?);
    }
    for &side in sides {
        rows.push(point("resolution", 100, side)?);
    }
    let fit = |axis: &str, x: &dyn Fn(&ScalingRow) -> f64| {
        loglog_slope(
            &rows
                .iter()
                .filter(|r| r.axis == axis)
                .map(|r| (x(r), r.frame_ms_median))
                .collect::<Vec<_>>(),
        )
    };
    let slope_triangles = fit("triangles", &|r| r.triangles as f64);
    let slope_pixels = fit("resolution", &|r| f64::from(r.side) * f64::from(r.side));
    Ok(Scaling {
        rows,
        slope_triangles,
        slope_pixels,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn loglog_slope_recovers_a_power_law() {
        let pts: Vec<(f64, f64)> = [1e3, 1e4, 1e5, 1e6]
            .iter()
            .map(|&x: &f64| (x, 3.0 * x.powf(0.8)))
            .collect();
        assert!((loglog_slope(&pts) - 0.8).abs() < 1e-12);
        assert_eq!(median(vec![3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(vec![4.0, 1.0, 2.0, 3.0]), 2.5);
    }
}

/// What each output layer costs per frame: the scene alone, with each layer alone, and with
/// all of them (`sheen bench --layers`).
#[derive(Clone, Debug, Serialize)]
pub struct LayerCosts {
    /// Colour alone: the baseline, measured in the same run.
    pub color_ms_median: f64,
    /// One row per configuration, in the order measured.
    pub rows: Vec<LayerCost>,
}

/// One configuration of [`LayerCosts`].
#[derive(Clone, Debug, Serialize)]
pub struct LayerCost {
    /// The layers besides colour, comma-separated.
    pub layers: String,
    /// Median wall time of a frame (render and readback).
    pub frame_ms_median: f64,
    /// `frame_ms_median` less the colour-alone median of the same round.
    pub extra_ms: f64,
    /// `frame_ms_median` over the colour-alone median of the same round.
    pub ratio: f64,
}

impl LayerCosts {
    /// The table `sheen bench --layers` prints.
    pub fn table(&self) -> String {
        let mut out = format!(
            "layers (per frame, colour alone {:.3} ms):\n",
            self.color_ms_median
        );
        let w = self.rows.iter().map(|r| r.layers.len()).max().unwrap_or(0);
        for r in &self.rows {
            out += &format!(
                "  {:<w$} {:>9.3} ms  {:>+8.3} ms  {:>5.2}x\n",
                r.layers, r.frame_ms_median, r.extra_ms, r.ratio
            );
        }
        out
    }
}

/// Measures `scene` per frame with colour alone, with each of `layers` alone, and with all
/// of them; each configuration's frames alternate with colour-alone frames of the same
/// round (three rounds), so that the ratios compare frames measured side by side.
pub fn layer_costs(
    scene: &Scene,
    o: &BenchOptions,
    layers: &[crate::layers::Layer],
) -> Result<LayerCosts> {
    use crate::layers::LayerSpec;
    let renderer = GpuRenderer::new(&o.context_options())?;
    let p = Prepared::drawn(scene, None)?;
    let base_spec = LayerSpec::of(scene, Some(&[]));
    let mut configs: Vec<Vec<crate::layers::Layer>> = layers.iter().map(|&l| vec![l]).collect();
    if layers.len() > 1 {
        configs.push(layers.to_vec());
    }
    let frames = |spec: &LayerSpec| -> Result<f64> {
        let mut g = renderer.prepare_with(
            &p,
            &PrepareOptions {
                format: Format::Png,
                specialize: true,
                slots: 1,
                cull: true,
                layers: spec.clone(),
                reuse_pipelines: false,
            },
        )?;
        g.set_timing(false);
        let mut times = Vec::with_capacity(o.frames);
        for i in 0..o.warmup + o.frames {
            let f = g.render(&p)?;
            if i >= o.warmup {
                times.push(f.timings.frame);
            }
            g.pixel_pool().recycle(f.image);
        }
        Ok(median(times))
    };
    let mut color_all = Vec::new();
    let mut rows = Vec::new();
    for config in configs {
        let spec = LayerSpec {
            layers: config.clone(),
            ..base_spec.clone()
        };
        let (mut with, mut without, mut ratios) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..3 {
            let a = frames(&base_spec)?;
            let b = frames(&spec)?;
            ratios.push(b / a.max(1e-9));
            without.push(a);
            with.push(b);
        }
        let (a, b) = (median(without.clone()), median(with));
        color_all.extend(without);
        rows.push(LayerCost {
            layers: config
                .iter()
                .map(|l| l.name())
                .collect::<Vec<_>>()
                .join(","),
            frame_ms_median: b,
            extra_ms: b - a,
            ratio: median(ratios),
        });
    }
    Ok(LayerCosts {
        color_ms_median: median(color_all),
        rows,
    })
}
