//! Batch rendering: many frames of one scene along its `[animation]` camera path (through
//! [`Renderer::render_cameras`]: on the GPU one set of pipelines and buffers with two
//! frames in flight), and several scenes on one renderer, with PNG/EXR encoding on an
//! idle-priority thread (see [`crate::writer`]) so the next image renders while the last
//! is written.

#![forbid(unsafe_code)]

use crate::gpu::PixelPool;
use crate::image::{write_atomic, Format, Image};
use crate::layers::files::{write_outputs, LayerFiles};
use crate::layers::Layers;
use crate::report::Report;
use crate::scene::Scene;
use crate::writer::BackgroundWriter;
use crate::{Error, Renderer, Result};
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// `--frames`: `A..B` (B excluded) or a single frame `A`.
pub fn parse_range(s: &str) -> Result<Range<u32>> {
    let bad = || Error::Usage(format!("--frames {s:?}: expected A..B (B excluded) or A"));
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

/// The output folder of several scenes (`output`, default `.`, which must exist) and every
/// scene loaded, so that one bad scene fails before anything renders.
pub fn load_scenes(
    output: Option<PathBuf>,
    scenes: &[PathBuf],
) -> Result<(PathBuf, Vec<(PathBuf, Scene)>)> {
    let dir = output.unwrap_or_else(|| PathBuf::from("."));
    if !dir.is_dir() {
        return Err(Error::Usage(format!(
            "{}: with several scenes, -o names an existing folder",
            dir.display()
        )));
    }
    let loaded = scenes
        .iter()
        .map(|p| Ok((p.clone(), Scene::load(p)?)))
        .collect::<Result<Vec<_>>>()?;
    Ok((dir, loaded))
}

/// The file of frame `k` for an output pattern: a run of `#` becomes the zero-padded frame
/// number (`out/f-####.png` → `out/f-0007.png`); without `#`, `-NNNN` goes before the
/// extension.
pub fn frame_path(pattern: &Path, k: u32) -> PathBuf {
    let s = pattern.to_string_lossy();
    if let Some(start) = s.find('#') {
        let len = s[start..].chars().take_while(|c| *c == '#').count();
        return PathBuf::from(format!("{}{:0len$}{}", &s[..start], k, &s[start + len..]));
    }
    let stem = pattern
        .file_stem()
        .map(|x| x.to_string_lossy().into_owned())
        .unwrap_or_default();
    let ext = pattern
        .extension()
        .map(|x| format!(".{}", x.to_string_lossy()))
        .unwrap_or_default();
    pattern.with_file_name(format!("{stem}-{k:04}{ext}"))
}

/// What a batch did.
#[derive(Clone, Debug, serde::Serialize)]
pub struct BatchStats {
    /// Frames written.
    pub frames: usize,
    /// Wall time from the first submission to the last file on disk.
    pub wall_ms: f64,
    /// `frames / wall`.
    pub fps: f64,
}

/// Renders frames `range` of `scene`'s animation to `pattern` (see [`frame_path`]), with
/// whichever backend `renderer` has, and the layers the scene or the renderer asks for as
/// `files` places them (each `--layer-out` path a pattern too). `progress` is called once
/// per rendered frame.
pub fn render_animation(
    renderer: &Renderer,
    scene: &Scene,
    range: Range<u32>,
    pattern: &Path,
    files: &LayerFiles,
    progress: impl FnMut(u32),
) -> Result<BatchStats> {
    check_range(scene, &range)?;
    let frames: Vec<u32> = range.collect();
    render_frames(
        renderer,
        scene,
        &frames,
        pattern,
        files,
        progress,
        |_, _| Ok(()),
    )
}

/// `files` for frame `k`: each named layer file's path as a frame pattern.
fn frame_files(files: &LayerFiles, k: u32) -> LayerFiles {
    LayerFiles {
        paths: files
            .paths
            .iter()
            .map(|(l, p)| (*l, frame_path(p, k)))
            .collect(),
        ..files.clone()
    }
}

/// Checks that `scene` has an animation and that `range` is a non-empty part of it.
pub fn check_range(scene: &Scene, range: &Range<u32>) -> Result<()> {
    let animation = scene.animation.as_ref().ok_or_else(|| {
        Error::scene(
            scene.file.clone(),
            "frames were asked for but the scene has no [animation] table",
        )
    })?;
    if range.end > animation.frames || range.is_empty() {
        return Err(Error::Usage(format!(
            "frames {}..{} are outside the animation's 0..{}",
            range.start, range.end, animation.frames
        )));
    }
    Ok(())
}

/// Renders the listed `frames` of `scene`'s animation (each below its frame count) to
/// `pattern`, like [`render_animation`]. `progress` is called once per rendered frame, on
/// this thread; `written` once per frame on disk, with the frame and the milliseconds since
/// the frame before it was rendered, on the writer's thread; its error stops the batch.
pub fn render_frames(
    renderer: &Renderer,
    scene: &Scene,
    frames: &[u32],
    pattern: &Path,
    files: &LayerFiles,
    mut progress: impl FnMut(u32),
    written: impl Fn(u32, f64) -> Result<()> + Send + Sync + 'static,
) -> Result<BatchStats> {
    let animation = scene.animation.clone().ok_or_else(|| {
        Error::scene(
            scene.file.clone(),
            "frames were asked for but the scene has no [animation] table",
        )
    })?;
    if let Some(&k) = frames.iter().find(|&&k| k >= animation.frames) {
        return Err(Error::Usage(format!(
            "frame {k} is outside the animation's 0..{}",
            animation.frames
        )));
    }
    let format = Format::of(pattern)?;
    let cameras: Vec<_> = frames
        .iter()
        .map(|&k| animation.camera_at(&scene.camera, k))
        .collect();
    let writer_pattern = pattern.to_path_buf();
    let layers = renderer.layer_spec(scene).layers;
    // Where each frame's layers go is checked before the first frame renders.
    if let Some(&k) = frames.first() {
        crate::layers::files::plan(&frame_path(pattern, k), &layers, &frame_files(files, k))?;
    }
    let writer_files = files.clone();
    // The writer gives each image back to the pool once it is on disk.
    let pool = PixelPool::default();
    let writer_pool = pool.clone();
    let writer =
        BackgroundWriter::new(2, move |(k, img, layers, ms): (u32, Image, Layers, f64)| {
            let path = frame_path(&writer_pattern, k);
            if layers.is_empty() {
                let bytes = img.encode(format, &path)?;
                write_atomic(&path, &bytes)?;
            } else {
                write_outputs(&img, &layers, &path, &frame_files(&writer_files, k))?;
            }
            writer_pool.recycle(img);
            written(k, ms)
        });
    let start = Instant::now();
    let mut last = start;
    let total = frames.len();
    let mut sink = |i: usize, img: Image, layers: Layers| {
        progress(frames[i]);
        let ms = last.elapsed().as_secs_f64() * 1e3;
        last = Instant::now();
        writer.write((frames[i], img, layers, ms))?;
        // A stop asked for ends the batch here: this frame and those before it are
        // handed to the writer, which finishes them.
        crate::stop::check(i + 1, total, "frames")
    };
    let rendered = if layers.is_empty() {
        renderer.render_cameras(scene, &cameras, format, &pool, |i, img| {
            sink(i, img, Layers::default())
        })
    } else {
        renderer.render_cameras_with_layers(scene, &cameras, format, &pool, &mut sink)
    };
    let finished = writer.finish();
    rendered?;
    finished?;
    // Both succeeded, so every frame was handed over and written.
    let written = frames.len();
    let wall_ms = start.elapsed().as_secs_f64() * 1e3;
    Ok(BatchStats {
        frames: written,
        wall_ms,
        fps: written as f64 / (wall_ms / 1e3),
    })
}

/// Renders each of `scenes` (path and scene) to `dir/STEM.png` on one renderer; scene k+1
/// renders while scene k is encoded and written. `done` is called with each scene's report
/// and file once the file is on disk; `rendered` right after each render (for
/// `--explain`). Every scene is loaded and checked by the caller first, so one bad scene
/// writes nothing.
pub fn render_scenes(
    renderer: &Renderer,
    scenes: &[(PathBuf, Scene)],
    dir: &Path,
    mut rendered: impl FnMut(&Report),
    done: impl Fn(&Report, &Path, Instant) + Send + Sync + 'static,
) -> Result<()> {
    let writer = BackgroundWriter::new(
        2,
        move |(out, image, report, start): (PathBuf, Image, Report, Instant)| {
            let bytes = image.encode(Format::Png, &out)?;
            write_atomic(&out, &bytes)?;
            done(&report, &out, start);
            Ok(())
        },
    );
    for (done, (path, scene)) in scenes.iter().enumerate() {
        if let Err(stop) = crate::stop::check(done, scenes.len(), "scenes") {
            writer.finish()?;
            return Err(stop);
        }
        let start = Instant::now();
        let out =
            dir.join(PathBuf::from(path.file_stem().unwrap_or_default()).with_extension("png"));
        let r = renderer.render(scene, Format::Png)?;
        rendered(&r.report);
        writer.write((out, r.image, r.report, start))?;
    }
    writer.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_paths_fill_hashes_or_append_a_number() {
        assert_eq!(
            frame_path(Path::new("out/f-####.png"), 7),
            PathBuf::from("out/f-0007.png")
        );
        assert_eq!(
            frame_path(Path::new("out/f.exr"), 12),
            PathBuf::from("out/f-0012.exr")
        );
        assert_eq!(
            frame_path(Path::new("a##b.png"), 123),
            PathBuf::from("a123b.png")
        );
    }

    #[test]
    fn frame_ranges_parse_or_name_the_value() {
        assert_eq!(parse_range("2..5").unwrap(), 2..5);
        assert_eq!(parse_range(" 7 ").unwrap(), 7..8);
        let e = parse_range("a..b").unwrap_err().to_string();
        assert_eq!(e, "--frames \"a..b\": expected A..B (B excluded) or A");
    }

    #[test]
    fn several_scenes_need_an_existing_folder() {
        let e = load_scenes(Some("no/such/dir".into()), &[]).unwrap_err();
        assert!(e.to_string().contains("-o names an existing folder"), "{e}");
    }
}
