//! Sharded rendering: the frames of a camera path (`render --frames A..B --shard I/N`) and
//! several scenes (`render A.toml B.toml -o DIR --shard I/N`), and `render merge`, which
//! checks that every shard's outputs are in place.
//!
//! Frames cost the same (one scene, one size), so they are dealt round-robin: frame
//! `A + i` belongs to shard `i mod N`. Scenes are balanced by their estimated cost.

use super::assign::{assign, estimated_cost};
use super::manifest::{collect, hash_parts, hex, Kind, Ledger, Plan};
use super::{Shard, ShardRun};
use crate::batch::{check_range, frame_path, render_frames, render_scenes};
use crate::image::Format;
use crate::{Error, RenderOptions, Result, Scene};
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

/// How often at most a frames shard rewrites its manifest: a killed task loses at most this
/// much of its record, and those frames are rendered again (to the same bytes).
const FRAMES_THROTTLE: Duration = Duration::from_secs(1);

/// The options that change an image (the backend, the shading override, the size, the
/// analytic supersampling), as the hashes include them.
pub fn options_key(o: &RenderOptions) -> String {
    format!(
        "backend={};shading={:?};width={:?};height={:?};ss={}",
        o.backend.name(),
        o.shading,
        o.width,
        o.height,
        o.supersample.max(1)
    )
}

/// The hash of `scene` as rendered with `options` by this version of sheen.
pub fn scene_hash(scene: &Scene, options: &RenderOptions) -> String {
    hash_parts(&[
        env!("CARGO_PKG_VERSION").as_bytes(),
        hex(scene.content_hash()).as_bytes(),
        options_key(options).as_bytes(),
    ])
}

fn lock(l: &Mutex<Ledger>) -> MutexGuard<'_, Ledger> {
    l.lock().unwrap_or_else(|p| p.into_inner())
}

/// Renders this shard's frames of `range` of `scene`'s animation to `pattern` (see
/// [`frame_path`]); `progress` is called once per rendered frame.
pub fn frames(
    options: &RenderOptions,
    scene: &Scene,
    range: Range<u32>,
    pattern: &Path,
    shard: Shard,
    force: bool,
    progress: impl FnMut(u32),
) -> Result<ShardRun> {
    check_range(scene, &range)?;
    Format::of(pattern)?;
    let root = match pattern.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if root.to_string_lossy().contains('#') {
        return Err(Error::Usage(format!(
            "{}: with --shard, the frame number (#) goes in the file name, not the folder",
            pattern.display()
        )));
    }
    if !root.is_dir() {
        return Err(Error::Usage(format!(
            "{}: the folder {} does not exist",
            pattern.display(),
            root.display()
        )));
    }
    let frames: Vec<u32> = range.clone().collect();
    let hash = scene_hash(scene, options);
    let unit_hash: Vec<String> = frames
        .iter()
        .map(|k| hash_parts(&[hash.as_bytes(), &k.to_le_bytes()]))
        .collect();
    let outputs: Vec<String> = frames
        .iter()
        .map(|&k| {
            frame_path(pattern, k)
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default()
        })
        .collect();
    let plan = Plan {
        kind: Kind::Frames,
        scene_hash: hash,
        units: frames.iter().map(|k| format!("frame {k}")).collect(),
        owners: assign(&vec![1; frames.len()], shard.count),
        hashes: unit_hash.clone(),
        outputs: outputs.iter().map(|o| vec![o.clone()]).collect(),
    };
    let (ledger, todo) = Ledger::open(&root, shard, plan, force, FRAMES_THROTTLE)?;
    let ledger = Arc::new(Mutex::new(ledger));
    let mut device = None;
    let mut setup_ms = 0.0;
    let status = (|| -> Result<()> {
        if todo.is_empty() {
            return Ok(());
        }
        let (renderer, ms) = super::open_renderer(options)?;
        setup_ms = ms;
        device = Some(renderer.device_name());
        let list: Vec<u32> = todo.iter().map(|&u| frames[u]).collect();
        let recorder = ledger.clone();
        let start = range.start;
        render_frames(
            &renderer,
            scene,
            &list,
            pattern,
            &Default::default(),
            progress,
            move |k, ms| {
                let u = (k - start) as usize;
                lock(&recorder).record(
                    u,
                    &unit_hash[u],
                    vec![outputs[u].clone()],
                    ms,
                    serde_json::Value::Null,
                )
            },
        )
        .map(|_| ())
    })();
    let mut l = lock(&ledger);
    l.finish(device.clone(), device.as_ref().map(|_| setup_ms), &status)?;
    status?;
    Ok(l.run(device, setup_ms))
}

/// Renders this shard's scenes of `scenes` (path and loaded scene) to `dir/STEM.png`;
/// `done` is called with each file once it is on disk.
pub fn scenes(
    options: &RenderOptions,
    scenes: &[(PathBuf, Scene)],
    dir: &Path,
    shard: Shard,
    force: bool,
    done: impl Fn(&Path) + Send + Sync + 'static,
) -> Result<ShardRun> {
    let names: Vec<String> = scenes
        .iter()
        .map(|(p, _)| {
            PathBuf::from(p.file_stem().unwrap_or_default())
                .with_extension("png")
                .to_string_lossy()
                .into_owned()
        })
        .collect();
    for (i, n) in names.iter().enumerate() {
        if let Some(j) = names[..i].iter().position(|m| m == n) {
            return Err(Error::Usage(format!(
                "{} and {} would both write {n}",
                scenes[j].0.display(),
                scenes[i].0.display()
            )));
        }
    }
    let hashes: Vec<String> = scenes.iter().map(|(_, s)| scene_hash(s, options)).collect();
    let costs: Vec<u128> = scenes.iter().map(|(_, s)| estimated_cost(s)).collect();
    let plan = Plan {
        kind: Kind::Scenes,
        scene_hash: hash_parts(&hashes.iter().map(|h| h.as_bytes()).collect::<Vec<_>>()),
        units: names.clone(),
        owners: assign(&costs, shard.count),
        hashes: hashes.clone(),
        outputs: names.iter().map(|n| vec![n.clone()]).collect(),
    };
    let (ledger, todo) = Ledger::open(dir, shard, plan, force, Duration::ZERO)?;
    let ledger = Arc::new(Mutex::new(ledger));
    let mut device = None;
    let mut setup_ms = 0.0;
    let failed: Arc<Mutex<Option<Error>>> = Arc::default();
    let status = (|| -> Result<()> {
        if todo.is_empty() {
            return Ok(());
        }
        let (renderer, ms) = super::open_renderer(options)?;
        setup_ms = ms;
        device = Some(renderer.device_name());
        let mine: Vec<(PathBuf, Scene)> = todo.iter().map(|&u| scenes[u].clone()).collect();
        let (recorder, failure) = (ledger.clone(), failed.clone());
        let units = todo.clone();
        render_scenes(
            &renderer,
            &mine,
            dir,
            |_| {},
            move |_, out, start| {
                let name = out
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default();
                if let Some(&u) = units.iter().find(|&&u| names[u] == name) {
                    let ms = start.elapsed().as_secs_f64() * 1e3;
                    if let Err(e) = lock(&recorder).record(
                        u,
                        &hashes[u],
                        vec![name],
                        ms,
                        serde_json::Value::Null,
                    ) {
                        failed_once(&failure, e);
                    }
                }
                done(out);
            },
        )?;
        match failed.lock().unwrap_or_else(|p| p.into_inner()).take() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    })();
    let mut l = lock(&ledger);
    l.finish(device.clone(), device.as_ref().map(|_| setup_ms), &status)?;
    status?;
    Ok(l.run(device, setup_ms))
}

fn failed_once(slot: &Mutex<Option<Error>>, e: Error) {
    slot.lock()
        .unwrap_or_else(|p| p.into_inner())
        .get_or_insert(e);
}

/// What `render merge` found.
pub struct Merged {
    /// Units of the job, all present.
    pub units: usize,
    /// What they are (`frames` or `scenes`).
    pub kind: &'static str,
    /// Shards.
    pub shards: u32,
    /// The devices they ran on.
    pub devices: Vec<String>,
}

/// Checks that the shards of a render job in `dirs` are complete: every frame or scene
/// recorded by its shard and its file present. The error names every missing unit.
pub fn merge(dirs: &[PathBuf]) -> Result<Merged> {
    let c = collect(dirs, &[Kind::Frames, Kind::Scenes])?;
    c.require_complete()?;
    Ok(Merged {
        units: c.units().len(),
        kind: c.manifests[0].2.kind.units(),
        shards: c.count(),
        devices: c.devices(),
    })
}
