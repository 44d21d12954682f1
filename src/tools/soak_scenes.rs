//! The scenes of `sheen soak`'s patterns: the loops people write around `render`, each a
//! fixed cycle of scene variants, so that what a long run must keep flat is judged against
//! the same work block after block.
//!
//! | pattern | what | variants | threads |
//! |---|---|---|---|
//! | `one` | one scene rendered again and again | 1 | 1 |
//! | `kept` | 60 small variants cycled, every one kept, none evicted | 60 | 2 |
//! | `evicted` | more variants than the kept scenes' and the kept pipelines' bounds | 150 | 2 |
//! | `textured` | textured and layered variants, a mesh file with an MTL map among them | 24 | 2 |
//! | `mixed` | all of the above, interleaved | 235 | 4 |
//!
//! The textured variants read files, which [`SoakFiles`] writes into a folder of its own
//! for the run (a checker map, a normal map, an OBJ with its MTL and map) and removes after.

#![forbid(unsafe_code)]

use crate::image::{Format, Image};
use crate::scene::Encoding;
use crate::{Error, Result, Scene};
use std::path::{Path, PathBuf};

/// A soak run's loop.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pattern {
    /// One scene, one thread: a flat sphere, the pipeline lavapipe once recompiled per
    /// frame.
    One,
    /// 60 small variants (1–3 objects among sphere, torus, cube and plane, the three
    /// techniques, 48–112 px wide, PNG and EXR), all kept.
    Kept,
    /// 150 variants needing more than the kept pipelines' bound: every render prepares its
    /// scene and builds pipelines, and lets older ones go.
    Evicted,
    /// 24 variants with maps, normal maps, MSAA and layers, and an OBJ whose MTL names a
    /// map.
    Textured,
    /// Every other pattern's variants in turn, from four threads.
    Mixed,
}

impl Pattern {
    /// Every pattern, in the order `--pattern all` runs them.
    pub const ALL: [Pattern; 5] = [
        Pattern::One,
        Pattern::Kept,
        Pattern::Evicted,
        Pattern::Textured,
        Pattern::Mixed,
    ];

    /// Its name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Pattern::One => "one",
            Pattern::Kept => "kept",
            Pattern::Evicted => "evicted",
            Pattern::Textured => "textured",
            Pattern::Mixed => "mixed",
        }
    }

    /// The pattern of `name`.
    pub fn parse(name: &str) -> Option<Pattern> {
        Pattern::ALL.into_iter().find(|p| p.name() == name)
    }

    /// The threads it renders from unless told otherwise.
    pub fn threads(self) -> usize {
        match self {
            Pattern::One => 1,
            Pattern::Kept | Pattern::Evicted | Pattern::Textured => 2,
            Pattern::Mixed => 4,
        }
    }

    /// How many distinct variants its cycle has: variant `i` and `i + cycle` are the same
    /// scene.
    pub fn cycle(self) -> u64 {
        match self {
            Pattern::One => 1,
            Pattern::Kept => KEPT,
            Pattern::Evicted => EVICTED,
            Pattern::Textured => TEXTURED,
            Pattern::Mixed => 4 * EVICTED,
        }
    }

    /// Whether its cycle is larger than what a renderer keeps, so that scenes and
    /// pipelines are let go and made again by design, and the counts of what is alive
    /// move with the threads' order within their bounds.
    pub fn evicts(self) -> bool {
        matches!(self, Pattern::Evicted | Pattern::Mixed)
    }

    /// Variant `i` of the cycle, with the format to render it for.
    pub fn variant(self, i: u64, files: &SoakFiles) -> (Scene, Format) {
        match self {
            Pattern::One => kept(0),
            Pattern::Kept => kept(i % KEPT),
            Pattern::Evicted => evicted(i % EVICTED),
            Pattern::Textured => textured(i % TEXTURED, files),
            Pattern::Mixed => {
                let k = i / 4;
                match i % 4 {
                    0 => kept(0),
                    1 => kept(k % KEPT),
                    2 => evicted(k % EVICTED),
                    _ => textured(k % TEXTURED, files),
                }
            }
        }
    }

    /// The scene rendered again after every block, whose bytes must not change.
    pub fn probe(self, files: &SoakFiles) -> (Scene, Format) {
        match self {
            Pattern::One => kept(0),
            Pattern::Kept | Pattern::Mixed => kept(1),
            Pattern::Evicted => evicted(1),
            Pattern::Textured => textured(1, files),
        }
    }
}

const KEPT: u64 = 60;
const EVICTED: u64 = 150;
const TEXTURED: u64 = 24;

const SHAPES: [&str; 4] = ["sphere", "torus", "cube", "plane"];
const TECHNIQUES: [&str; 3] = ["flat", "gouraud", "phong"];

/// One `[[object]]` table: `shape` with `shading`, k-th along the x axis of `n`.
fn object(shape: &str, shading: &str, k: u64, n: u64) -> String {
    let x = (k as f64 - (n as f64 - 1.0) / 2.0) * 1.6;
    format!(
        "[[object]]\nmesh = \"{shape}\"\nsubdivisions = 10\nshading = \"{shading}\"\n\
         translate = [{x:.1}, 0.0, 0.0]\nrotate_degrees = [30.0, {}.0, 0.0]\n",
        20 * k
    )
}

fn scene(text: &str) -> Scene {
    Scene::from_toml(text, None).expect("invariant: the soak scenes are valid")
}

/// Kept variant `i` (< 60): 1–3 objects, each shape and technique in turn (a flat or
/// Gouraud object first in two thirds of them), 48–112 px wide, one light or two, the
/// point light's shadows on in every other pair, an EXR output in every fourth group of
/// three.
fn kept(i: u64) -> (Scene, Format) {
    let w = 48 + 16 * (i % 5);
    let n = 1 + (i / 5) % 3;
    let mut text = format!(
        "[output]\nwidth = {w}\nheight = {}\n[camera]\nposition = [0.0, 1.0, 6.0]\n\
         [[light]]\ntype = \"point\"\nposition = [2.0, 3.0, 4.0]\nattenuation = [1.0, 0.0, 0.02]\n\
         shadows = {}\n",
        w * 3 / 4,
        (i / 2) % 2 == 1
    );
    if i % 2 == 1 {
        text += "[[light]]\ntype = \"directional\"\ndirection = [-1.0, -0.5, -1.0]\nintensity = [0.3, 0.3, 0.3]\n";
    }
    for k in 0..n {
        let shape = SHAPES[((i + k) % 4) as usize];
        text += &object(shape, TECHNIQUES[((i + 2 * k) % 3) as usize], k, n);
    }
    let format = if (i / 3) % 4 == 3 {
        Format::Exr
    } else {
        Format::Png
    };
    (scene(&text), format)
}

/// Evicted variant `i` (< 150): a sphere and a torus of one technique, one to five point
/// lights, with or without a directional light and a rect light, MSAA 1 or 4, PNG or EXR.
/// Each light count, kind and format is a specialization of its own, so the variants need
/// far more pipelines than are kept.
fn evicted(i: u64) -> (Scene, Format) {
    let shading = TECHNIQUES[(i % 3) as usize];
    let points = 1 + (i / 3) % 5;
    let msaa = [1, 4][((i / 15) % 2) as usize];
    let format = [Format::Png, Format::Exr][((i / 30) % 2) as usize];
    let mut text = format!("[output]\nwidth = 40\nheight = 32\nmsaa = {msaa}\n");
    for p in 0..points {
        text += &format!(
            "[[light]]\ntype = \"point\"\nposition = [{}.0, 3.0, 4.0]\nintensity = [0.3, 0.3, 0.3]\n",
            p as i64 - 2
        );
    }
    match (i / 60) % 3 {
        1 => text += "[[light]]\ntype = \"directional\"\ndirection = [-1.0, -0.5, -1.0]\nintensity = [0.2, 0.2, 0.2]\n",
        2 => text += "[[light]]\ntype = \"rect\"\ncenter = [0.0, 3.0, 2.0]\nsamples = 4\nintensity = [0.3, 0.3, 0.3]\n",
        _ => {}
    }
    text += &object("sphere", shading, 0, 2);
    text += &object("torus", shading, 1, 2);
    (scene(&text), format)
}

/// Textured variant `i` (< 24): a sphere with the checker as its `kd_texture` (and the
/// normal map in half of them), a cube of another technique, and the OBJ whose MTL names
/// the checker as `map_Kd`; no layers, depth and object ids, or normals; MSAA 1 or 4.
fn textured(i: u64, files: &SoakFiles) -> (Scene, Format) {
    let layers = [r#"[]"#, r#"["depth", "object_id"]"#, r#"["normal"]"#][(i % 3) as usize];
    let msaa = [1, 4][((i / 3) % 2) as usize];
    let normal_map = if (i / 6) % 2 == 1 {
        "normal_texture = \"normal.png\"\n"
    } else {
        ""
    };
    let sphere = TECHNIQUES[((i / 12) % 2 + 1) as usize];
    let cube = TECHNIQUES[(i % 3) as usize];
    let mut text = format!(
        "[output]\nwidth = 56\nheight = 40\nmsaa = {msaa}\nlayers = {layers}\n\
         [[light]]\ntype = \"point\"\nposition = [2.0, 3.0, 4.0]\n"
    );
    text += &object("sphere", sphere, 0, 3);
    text += &format!("[object.material]\nkd_texture = \"checker.png\"\n{normal_map}");
    text += &object("cube", cube, 1, 3);
    text += &object("box.obj", TECHNIQUES[((i + 1) % 3) as usize], 2, 3);
    let mut s = Scene::from_toml(&text, None).expect("invariant: the soak scenes are valid");
    s.base_dir = files.dir.clone();
    (s, Format::Png)
}

/// The files the textured variants read, in a folder of their own, removed when this goes.
pub struct SoakFiles {
    dir: PathBuf,
}

impl SoakFiles {
    /// Writes them into a new folder under the system's temporary folder.
    pub fn new() -> Result<SoakFiles> {
        static RUN: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
        let run = RUN.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("sheen-soak-{}-{run}", std::process::id()));
        let files = SoakFiles { dir };
        files.write().map_err(|e| match e {
            Error::Io { .. } | Error::Image { .. } => e,
            other => Error::Usage(format!("soak: writing its files failed: {other}")),
        })?;
        Ok(files)
    }

    /// The folder they are in.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    fn write(&self) -> Result<()> {
        std::fs::create_dir_all(&self.dir).map_err(|error| Error::Io {
            path: self.dir.clone(),
            error,
        })?;
        let io = |path: PathBuf| move |error| Error::Io { path, error };
        let put = |name: &str, bytes: &[u8]| {
            let path = self.dir.join(name);
            std::fs::write(&path, bytes).map_err(io(path))
        };
        // An 8x8 checker of two colours, and a normal map tilted one way and the other.
        let (checker, normal): (Vec<f32>, Vec<f32>) = (0..64)
            .map(|k| {
                let on = (k % 8 + k / 8) % 2 == 0;
                let c = if on {
                    [0.9, 0.8, 0.2, 1.0]
                } else {
                    [0.2, 0.3, 0.8, 1.0]
                };
                let n = if on {
                    [0.6, 0.5, 0.9, 1.0]
                } else {
                    [0.4, 0.5, 0.9, 1.0]
                };
                (c, n)
            })
            .fold((Vec::new(), Vec::new()), |(mut c, mut n), (a, b)| {
                c.extend(a);
                n.extend(b);
                (c, n)
            });
        for (name, px) in [("checker.png", checker), ("normal.png", normal)] {
            let path = self.dir.join(name);
            let bytes = Image::from_f32(8, 8, px, Encoding::Linear).encode(Format::Png, &path)?;
            put(name, &bytes)?;
        }
        put(
            "box.mtl",
            b"newmtl boxed\nKd 0.8 0.8 0.8\nKs 0.3 0.3 0.3\nNs 20\nmap_Kd checker.png\n",
        )?;
        put("box.obj", BOX_OBJ.as_bytes())
    }
}

impl Drop for SoakFiles {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// A unit cube with texture coordinates, its faces under the MTL's one material.
const BOX_OBJ: &str = "mtllib box.mtl\n\
v -0.5 -0.5 -0.5\nv 0.5 -0.5 -0.5\nv 0.5 0.5 -0.5\nv -0.5 0.5 -0.5\n\
v -0.5 -0.5 0.5\nv 0.5 -0.5 0.5\nv 0.5 0.5 0.5\nv -0.5 0.5 0.5\n\
vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n\
usemtl boxed\n\
f 1/1 4/4 3/3 2/2\nf 5/1 6/2 7/3 8/4\nf 1/1 5/2 8/3 4/4\n\
f 2/1 3/4 7/3 6/2\nf 4/1 8/2 7/3 3/4\nf 1/1 2/2 6/3 5/4\n";

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gpu::KEPT_PIPELINES;
    use std::collections::BTreeSet;

    /// What makes pipelines differ, roughly: technique, format, MSAA and the lights.
    fn kinds(p: Pattern, files: &SoakFiles) -> (BTreeSet<String>, BTreeSet<String>) {
        let mut scenes = BTreeSet::new();
        let mut pipelines = BTreeSet::new();
        for i in 0..2 * p.cycle() {
            let (s, f) = p.variant(i, files);
            s.validate().unwrap();
            scenes.insert(format!("{f:?} {}", serde_json::to_string(&s).unwrap()));
            for o in &s.objects {
                pipelines.insert(format!(
                    "{} {f:?} {} {:?}",
                    o.shading.name(),
                    s.output.msaa,
                    s.lights
                ));
            }
        }
        (scenes, pipelines)
    }

    #[test]
    fn every_pattern_cycles_through_its_stated_number_of_valid_variants() {
        let files = SoakFiles::new().unwrap();
        for p in Pattern::ALL {
            let (scenes, _) = kinds(p, &files);
            let distinct = match p {
                Pattern::Mixed => 1 + KEPT + EVICTED + TEXTURED,
                _ => p.cycle(),
            };
            // The one scene is also the first kept variant.
            let distinct = if p == Pattern::Mixed {
                distinct - 1
            } else {
                distinct
            };
            assert_eq!(scenes.len() as u64, distinct, "{}", p.name());
            assert_eq!(Pattern::parse(p.name()), Some(p));
        }
        let (_, kept) = kinds(Pattern::Kept, &files);
        let (_, evicted) = kinds(Pattern::Evicted, &files);
        assert!(KEPT as usize <= crate::KEPT_SCENES && kept.len() < KEPT_PIPELINES);
        assert!(EVICTED as usize > crate::KEPT_SCENES, "{}", EVICTED);
        assert!(evicted.len() > KEPT_PIPELINES, "{}", evicted.len());
        assert!(files.dir().join("box.obj").is_file());
        let dir = files.dir().to_path_buf();
        drop(files);
        assert!(!dir.exists(), "the files go with the run");
    }
}
