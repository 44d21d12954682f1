//! A sharded study (`study SCENE --out DIR --shard I/N`) and its merge (`study merge DIR...`).
//!
//! Each shard renders the ground truth (every shard needs it to measure its points, and it
//! is deterministic, so the merge can check that the shards agree on it by its hash), then
//! measures its points, writing `images/<point>.png` and recording each point's row in its
//! manifest. The merge orders the rows as the sweep does and builds `study.csv`,
//! `study.json` and the diagrams exactly as an unsharded run would: the front, the summary
//! and the cost axis are derived from the rows alone.

use super::assign::{assign, estimated_cost};
pub use super::manifest::StudyInfo;
use super::manifest::{collect, hash_parts, hex, Kind, Ledger, Plan};
use super::{Shard, ShardRun};
use crate::image::{write_atomic, Image, Pixels};
use crate::scene::{Metric, Scene, Study};
use crate::study::table::Row;
use crate::study::{self, sweep, Diagrams, Measurements, Outcome, Progress};
use crate::{Error, RenderOptions, Result};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// What shapes a study's rows: the axes and the frame counts. The metric, target and budget
/// only shape the summary and the front, which the merge derives, so they are left out.
fn sweep_key(s: &Study) -> String {
    format!(
        "shading={:?};subdivisions={:?};samples={:?};msaa={:?};frames={};warmup={};ss={}",
        s.shading, s.subdivisions, s.samples, s.msaa, s.frames, s.warmup, s.ss
    )
}

/// The hash of an image's pixels.
fn pixels_hash(image: &Image) -> String {
    let bytes: Vec<u8> = match &image.pixels {
        Pixels::Rgba8(b) => b.clone(),
        Pixels::Rgba32F(v) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
    };
    hash_parts(&[
        &image.width.to_le_bytes(),
        &image.height.to_le_bytes(),
        &bytes,
    ])
}

/// Runs this shard's points of the study of `scene` (with `study`) into `out`.
pub fn run(
    scene: &Scene,
    study: &Study,
    options: &RenderOptions,
    out: &Path,
    shard: Shard,
    force: bool,
    progress: &mut dyn FnMut(Progress),
) -> Result<ShardRun> {
    study::check(scene, study)?;
    let images = out.join("images");
    std::fs::create_dir_all(&images).map_err(|e| Error::io(&images, e))?;
    let points = sweep::points(scene, study);
    let labels: Vec<String> = points.iter().map(sweep::Config::label).collect();
    let mut bare = scene.clone();
    bare.study = None;
    // The interior's definition too: rows measured under another one are measured again.
    let hash = hash_parts(&[
        env!("CARGO_PKG_VERSION").as_bytes(),
        hex(bare.content_hash()).as_bytes(),
        sweep_key(study).as_bytes(),
        crate::compare::INTERIOR_DEFINITION.as_bytes(),
    ]);
    let costs: Vec<u128> = points
        .iter()
        .map(|c| estimated_cost(&c.apply(scene)))
        .collect();
    let unit_hash: Vec<String> = labels
        .iter()
        .map(|l| hash_parts(&[hash.as_bytes(), l.as_bytes()]))
        .collect();
    let plan = Plan {
        kind: Kind::Study,
        scene_hash: hash,
        units: labels.clone(),
        owners: assign(&costs, shard.count),
        hashes: unit_hash.clone(),
        outputs: labels
            .iter()
            .map(|l| vec![format!("images/{l}.png")])
            .collect(),
    };
    let (mut ledger, todo) = Ledger::open(out, shard, plan, force, Duration::ZERO)?;
    let earlier = ledger.manifest().study.clone();
    let mut device = None;
    let mut setup_ms = 0.0;
    let status = (|| -> Result<()> {
        let truth_present =
            out.join("ground_truth.exr").is_file() && out.join("ground_truth.png").is_file();
        let known = earlier.as_ref().and_then(|e| e.ground_truth_hash.clone());
        let mut info = StudyInfo {
            scene_name: study::scene_name(scene),
            width: scene.output.width,
            height: scene.output.height,
            study: study.clone(),
            ground_truth_hash: known.clone(),
            ground_truth_ms: earlier.as_ref().and_then(|e| e.ground_truth_ms),
        };
        if todo.is_empty() && truth_present && known.is_some() {
            ledger.manifest_mut().study = Some(info);
            return Ok(());
        }
        let total = todo.len() + 1;
        progress(Progress {
            done: 0,
            total,
            label: "ground truth",
        });
        // A rerun reads the ground truth an earlier run wrote (EXR keeps every bit), where
        // its pixels still hash as recorded; otherwise it is rendered.
        let kept = known.as_ref().filter(|_| truth_present).and_then(|k| {
            Image::load(&out.join("ground_truth.exr"))
                .ok()
                .filter(|t| pixels_hash(t) == *k)
        });
        let truth = match kept {
            Some(t) => t,
            None => {
                let (truth, ms) = study::ground_truth(scene, study)?;
                let truth_hash = pixels_hash(&truth);
                if known.as_ref().is_some_and(|k| *k != truth_hash)
                    && !ledger.manifest().done.is_empty()
                {
                    return Err(Error::Usage(format!(
                        "{}: the ground truth differs from the one the earlier run measured against; rerun with --force",
                        out.display()
                    )));
                }
                study::write_ground_truth(&truth, out)?;
                info.ground_truth_hash = Some(truth_hash);
                info.ground_truth_ms = Some(ms);
                truth
            }
        };
        ledger.manifest_mut().study = Some(info);
        ledger.save()?;
        if todo.is_empty() {
            return Ok(());
        }
        let (renderer, ms) = super::open_renderer(options)?;
        setup_ms = ms;
        device = Some(renderer.device_name());
        for (k, &u) in todo.iter().enumerate() {
            progress(Progress {
                done: k + 1,
                total,
                label: &labels[u],
            });
            let t = Instant::now();
            let point = study::measure(&renderer, scene, study, &points[u], &truth, out)?;
            let row = serde_json::to_value(&point.row).map_err(|e| Error::Usage(e.to_string()))?;
            ledger.record(
                u,
                &unit_hash[u],
                vec![point.row.image.clone()],
                t.elapsed().as_secs_f64() * 1e3,
                row,
            )?;
        }
        progress(Progress {
            done: total,
            total,
            label: "done",
        });
        Ok(())
    })();
    ledger.finish(device.clone(), device.as_ref().map(|_| setup_ms), &status)?;
    status?;
    Ok(ledger.run(device, setup_ms))
}

/// What a merge built, besides the files.
pub struct Merged {
    /// The study as an unsharded run reports it.
    pub outcome: Outcome,
    /// Shards merged.
    pub shards: u32,
    /// The folder written.
    pub out: PathBuf,
}

/// Merges the shards of one study found in `dirs` into `out` (created if missing): the
/// rows in sweep order, `study.csv`, `study.json`, the diagrams, and the images and ground
/// truth copied from shard folders other than `out`. Refuses shards of different scenes,
/// settings, ground truths or sheen versions, and names every missing point. `metric`
/// overrides the study's metric for the front, the summary and the diagram.
pub fn merge(
    dirs: &[PathBuf],
    out: &Path,
    metric: Option<Metric>,
    diagrams: Diagrams,
) -> Result<Merged> {
    let c = collect(dirs, &[Kind::Study])?;
    let mut info: Option<(&Path, &StudyInfo)> = None;
    for (_, file, m) in &c.manifests {
        let Some(i) = &m.study else { continue };
        match (&info, &i.ground_truth_hash) {
            (None, _) => info = Some((file, i)),
            (Some((f, first)), Some(h)) => {
                if let Some(g) = first.ground_truth_hash.as_ref().filter(|g| *g != h) {
                    return Err(Error::Usage(format!(
                        "{}: ground truth {h} differs from {}'s {g}; these shards did not study the same scene",
                        file.display(),
                        f.display()
                    )));
                }
            }
            _ => {}
        }
    }
    c.require_complete()?;
    let (_, info) = info.ok_or_else(|| {
        Error::Usage(format!(
            "{}: no shard recorded the study's settings",
            c.manifests[0].1.display()
        ))
    })?;
    let mut rows: Vec<Row> = Vec::with_capacity(c.results.len());
    let mut sources: Vec<&Path> = Vec::new();
    for r in c.results.iter().flatten() {
        let (i, done) = r;
        let (root, file, _) = &c.manifests[*i];
        let row: Row = serde_json::from_value(done.result.clone())
            .map_err(|e| e.to_string())
            // The image is copied by this path: it must be the point's own.
            .and_then(|row: Row| {
                let expected = format!("images/{}.png", done.name);
                if row.image == expected && row.config.label() == done.name {
                    Ok(row)
                } else {
                    Err(format!("its image is {:?}, not {expected:?}", row.image))
                }
            })
            .map_err(|e| {
                Error::Usage(format!(
                    "{}: the row of {} is not a study row ({e})",
                    file.display(),
                    done.name
                ))
            })?;
        rows.push(row);
        sources.push(root);
    }
    let truth_dir = c
        .manifests
        .iter()
        .map(|(root, _, _)| root)
        .find(|r| r.join("ground_truth.exr").is_file() && r.join("ground_truth.png").is_file())
        .ok_or_else(|| Error::Usage("no shard folder holds ground_truth.exr and .png".into()))?;
    let images = out.join("images");
    std::fs::create_dir_all(&images).map_err(|e| Error::io(&images, e))?;
    let same = |a: &Path| {
        std::fs::canonicalize(a)
            .ok()
            .is_some_and(|a| std::fs::canonicalize(out).is_ok_and(|o| o == a))
    };
    let copy = |from: &Path, rel: &str| -> Result<()> {
        let src = from.join(rel);
        let bytes = std::fs::read(&src).map_err(|e| Error::io(&src, e))?;
        write_atomic(&out.join(rel), &bytes)
    };
    for (row, src) in rows.iter().zip(&sources) {
        if !same(src) {
            copy(src, &row.image)?;
        }
    }
    if !same(truth_dir) {
        copy(truth_dir, "ground_truth.exr")?;
        copy(truth_dir, "ground_truth.png")?;
    }
    let mut s = info.study.clone();
    if let Some(m) = metric {
        s.metric = m;
    }
    let infos: Vec<&StudyInfo> = c
        .manifests
        .iter()
        .filter_map(|(_, _, m)| m.study.as_ref())
        .collect();
    let largest = |v: Vec<f64>| v.into_iter().fold(0.0, f64::max);
    let m = Measurements {
        device: c.devices().join(", "),
        width: info.width,
        height: info.height,
        ground_truth_ms: largest(infos.iter().filter_map(|i| i.ground_truth_ms).collect()),
        setup_ms: largest(
            c.manifests
                .iter()
                .flat_map(|(_, _, m)| m.runs.iter().filter_map(|r| r.setup_ms))
                .collect(),
        ),
    };
    let outcome = study::outcome(m, &s, rows);
    study::write(&outcome, &info.scene_name, out, diagrams)?;
    Ok(Merged {
        outcome,
        shards: c.count(),
        out: out.to_path_buf(),
    })
}
