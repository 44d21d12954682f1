//! A sharded golden suite (`test DIR --shard I/N`) and its merge (`test merge DIR...`).
//!
//! A shard runs its cases and records each verdict (pass, fail, blessed, missing golden) in
//! its manifest in the artifacts folder; a case that could not be rendered is not recorded,
//! so a rerun tries it again. A case is skipped on a rerun while its scene, its golden and
//! the render options hash the same. The merge gathers every shard's cases in suite order
//! for the one summary table and closing line.

use super::assign::{assign, estimated_cost};
use super::manifest::{collect, hash_parts, hex, Kind, Ledger, Plan};
use super::render::options_key;
use super::{Shard, ShardRun};
use crate::golden::BlessMode;
use crate::suite::{case_name, golden_path, layer_golden_path, run_case, scenes, Case};
use crate::{Error, RenderOptions, Renderer, Result, Scene};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The hash of a case: its scene (as loaded, or its bytes where it does not load), its
/// golden's bytes, the options, whether blessing is on and the interior's definition.
fn case_hash(scene: &Path, options: &RenderOptions, bless: BlessMode) -> String {
    let loaded = Scene::load(scene);
    let scene_part = match &loaded {
        Ok(s) => hex(s.content_hash()),
        Err(_) => hex(crate::scene::fnv1a(
            &std::fs::read(scene).unwrap_or_default(),
            crate::scene::FNV_OFFSET,
        )),
    };
    let golden = std::fs::read(golden_path(scene)).unwrap_or_default();
    // Each layer golden too, so that a rerun does not skip a case whose layer golden
    // changed; a scene without layers hashes the parts it always did.
    let layers: Vec<Vec<u8>> = loaded
        .map(|s| s.output.layers.clone())
        .unwrap_or_default()
        .into_iter()
        .filter(|&l| l != crate::layers::Layer::Color)
        .map(|l| std::fs::read(layer_golden_path(scene, l)).unwrap_or_default())
        .collect();
    let (key, bless) = (options_key(options), [bless.hash_byte()]);
    // The interior's definition too: `ignore_edges` verdicts reached under another one
    // are judged again.
    let mut parts: Vec<&[u8]> = vec![
        env!("CARGO_PKG_VERSION").as_bytes(),
        scene_part.as_bytes(),
        &golden,
        key.as_bytes(),
        &bless,
        crate::compare::INTERIOR_DEFINITION.as_bytes(),
    ];
    parts.extend(layers.iter().map(Vec::as_slice));
    hash_parts(&parts)
}

/// Runs this shard's cases of the suite in `dir`; the manifest goes into `artifacts`;
/// `bless` as in [`crate::suite::run`] (the mode is part of each case's hash).
/// Returns the shard's cases in suite order (those an earlier run recorded, as recorded).
pub fn run(
    dir: &Path,
    options: &RenderOptions,
    bless: impl Into<BlessMode>,
    artifacts: &Path,
    shard: Shard,
    force: bool,
    mut progress: impl FnMut(&Case),
) -> Result<(Vec<Case>, ShardRun)> {
    let bless = bless.into();
    let files = scenes(dir)?;
    let hashes: Vec<String> = files.iter().map(|f| case_hash(f, options, bless)).collect();
    let costs: Vec<u128> = files
        .iter()
        .map(|f| Scene::load(f).map_or(1, |s| estimated_cost(&s)))
        .collect();
    let plan = Plan {
        kind: Kind::Test,
        scene_hash: hash_parts(&hashes.iter().map(|h| h.as_bytes()).collect::<Vec<_>>()),
        units: files.iter().map(|f| case_name(f)).collect(),
        owners: assign(&costs, shard.count),
        hashes: hashes.clone(),
        outputs: vec![Vec::new(); files.len()],
    };
    let mine = super::assign::units_of(&plan.owners, shard.index);
    let (mut ledger, todo) = Ledger::open(artifacts, shard, plan, force, Duration::ZERO)?;
    let mut renderer: Option<Renderer> = None;
    let mut setup_ms = 0.0;
    let mut cases = Vec::with_capacity(mine.len());
    let status = (|| -> Result<()> {
        for &u in &mine {
            if !todo.contains(&u) {
                let d = ledger
                    .manifest()
                    .done
                    .iter()
                    .find(|d| d.unit == u)
                    .expect("invariant: a unit not to do is recorded");
                let case: Case = serde_json::from_value(d.result.clone()).map_err(|e| {
                    Error::Usage(format!(
                        "{}: the record of {} is not a test case ({e}); rerun with --force",
                        super::manifest::path(artifacts, shard).display(),
                        d.name
                    ))
                })?;
                cases.push(case);
                continue;
            }
            crate::stop::check(cases.len(), mine.len(), "cases")?;
            if renderer.is_none() {
                let t = Instant::now();
                renderer = Some(Renderer::new(options)?);
                setup_ms = t.elapsed().as_secs_f64() * 1e3;
            }
            let r = renderer.as_ref().expect("invariant: created above");
            let case = run_case(&files[u], r, bless, artifacts);
            progress(&case);
            if case.error.is_none() {
                let value = serde_json::to_value(&case).map_err(|e| Error::Usage(e.to_string()))?;
                ledger.record(u, &hashes[u], Vec::new(), case.ms, value)?;
            }
            cases.push(case);
        }
        Ok(())
    })();
    let device = renderer.as_ref().map(Renderer::device_name);
    ledger.finish(device.clone(), device.as_ref().map(|_| setup_ms), &status)?;
    status?;
    Ok((cases, ledger.run(device, setup_ms)))
}

/// What `test merge` found.
pub struct Merged {
    /// Every case some shard recorded, in suite order.
    pub cases: Vec<Case>,
    /// Every case no shard recorded: `NAME (shard I/N: why)`.
    pub missing: Vec<String>,
    /// Shards.
    pub shards: u32,
    /// The suite's name (its folder's), for JUnit.
    pub suite: String,
}

/// Gathers the cases of one suite's shards from their artifacts folders `dirs`.
pub fn merge(dirs: &[PathBuf]) -> Result<Merged> {
    let c = collect(dirs, &[Kind::Test])?;
    let mut cases = Vec::new();
    for (i, done) in c.results.iter().flatten() {
        let case: Case = serde_json::from_value(done.result.clone()).map_err(|e| {
            Error::Usage(format!(
                "{}: the record of {} is not a test case ({e})",
                c.manifests[*i].1.display(),
                done.name
            ))
        })?;
        cases.push(case);
    }
    let suite = cases
        .first()
        .and_then(|c| c.scene.parent())
        .and_then(Path::file_name)
        .map_or("sheen".to_string(), |n| n.to_string_lossy().into_owned());
    Ok(Merged {
        cases,
        missing: c.missing(),
        shards: c.count(),
        suite,
    })
}
