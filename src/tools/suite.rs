//! `sheen test DIR`: render every `DIR/*.toml` and compare it with its golden image.
//!
//! The golden of `DIR/name.toml` is `DIR/name.exr` if it exists, else `DIR/name.png` (the
//! format of a blessed new golden: PNG). Thresholds come from the scene's `[test]` table;
//! without one, the defaults: `max_abs = 2/255` on interior pixels (`ignore_edges`), which
//! forgives one 8-bit code and a rasterizer that places a silhouette pixel differently.
//!
//! Each layer the scene's `[output] layers` asks for has a golden of its own,
//! `DIR/name.LAYER.exr` (or `DIR/name.LAYER.png`; a blessed new one is EXR, lossless), checked
//! under the scene's `[test.layers.LAYER]` limits or [`default_layer_thresholds`]. A case
//! passes when colour and every layer pass.

#![forbid(unsafe_code)]

use crate::golden::{
    check_golden, check_layer_golden, BlessMode, LayerCheck, LayerOutcome, Outcome, Thresholds,
};
use crate::image::{write_atomic, Format};
use crate::layers::compare::LayerThresholds;
use crate::layers::files::encode_layer_exr;
use crate::layers::{Layer, LayerSpec};
use crate::{Error, Rendered, Renderer, Result, Scene};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The thresholds of a scene without a `[test]` table.
pub fn default_thresholds() -> Thresholds {
    Thresholds {
        max_abs: Some(2.0 / 255.0),
        ignore_edges: true,
        ..Thresholds::default()
    }
}

/// The limits of a layer the scene asks for without a `[test.layers.LAYER]` table, for an
/// image of `pixels` pixels: 1% of the pixels (rounded up) may disagree, which forgives
/// silhouette pixels that another rasterizer or driver gives to the other side of an edge;
/// value layers also keep `max_rel = 1e-4`, ten times the error between the GPU and the f64
/// reference (`1e-5`), so f32 interpolation on another driver passes and a moved camera or
/// object (a 0.01 shift at 5 units is `2e-3`) fails.
pub fn default_layer_thresholds(layer: Layer, pixels: usize) -> LayerThresholds {
    LayerThresholds {
        max_rel: (!layer.is_id()).then_some(1e-4),
        max_mismatch: Some(pixels.div_ceil(100)),
        ..LayerThresholds::default()
    }
}

/// The layers `scene` asks for, in its order, each with its limits: its
/// `[test.layers.LAYER]` table, else [`default_layer_thresholds`].
pub fn layer_thresholds(scene: &Scene) -> Vec<(Layer, LayerThresholds)> {
    let pixels = scene.output.width as usize * scene.output.height as usize;
    LayerSpec::of(scene, None)
        .layers
        .into_iter()
        .map(|l| {
            let t = scene
                .test
                .as_ref()
                .and_then(|t| t.layers.get(&l).cloned())
                .unwrap_or_else(|| default_layer_thresholds(l, pixels));
            (l, t)
        })
        .collect()
}

/// One scene of a suite.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Case {
    /// The scene's file stem.
    pub name: String,
    /// The scene file.
    pub scene: PathBuf,
    /// Its golden image.
    pub golden: PathBuf,
    /// What happened to colour; `None` when the scene could not be rendered.
    pub outcome: Option<Outcome>,
    /// What happened to each layer the scene asks for, in its order (empty without layers,
    /// and then left out of the JSON, as before layers existed).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub layers: Vec<LayerCheck>,
    /// Why it could not be rendered.
    pub error: Option<String>,
    /// Render and compare time.
    pub ms: f64,
    /// The renders kept for the HTML report ([`run_keeping`]): colour's `NAME-actual.png`
    /// and each layer's `NAME.LAYER-actual.exr` in the artifacts folder, passing cases too;
    /// empty otherwise.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub renders: Vec<PathBuf>,
}

impl Case {
    /// Whether the case counts as passed: colour and every layer (blessing counts as
    /// passed).
    pub fn passed(&self) -> bool {
        matches!(
            self.outcome,
            Some(Outcome::Pass(_)) | Some(Outcome::Blessed(_))
        ) && self.layers.iter().all(LayerCheck::passed)
    }

    /// The table's status word: `ERROR`, `FAIL`, `blessed` (something was written) or `pass`.
    pub fn status(&self) -> &'static str {
        if self.error.is_some() {
            "ERROR"
        } else if !self.passed() {
            "FAIL"
        } else if matches!(self.outcome, Some(Outcome::Blessed(_)))
            || self.layers.iter().any(LayerCheck::blessed)
        {
            "blessed"
        } else {
            "pass"
        }
    }

    /// One line for the summary table and failure logs. With layers, colour's part is led by
    /// `color` and each layer's part follows, led by its name (`color pass: ... | depth FAIL:
    /// max_rel ...`), so that a line names every failing layer with its measure and limit.
    pub fn line(&self) -> String {
        let colour = self.colour_line();
        if self.layers.is_empty() || self.error.is_some() {
            return colour;
        }
        let mut parts = vec![format!("color {colour}")];
        parts.extend(self.layers.iter().map(LayerCheck::line));
        parts.join(" | ")
    }

    fn colour_line(&self) -> String {
        match (&self.outcome, &self.error) {
            (_, Some(e)) => format!("ERROR: {e}"),
            (Some(Outcome::Pass(v)), _) => v.line(),
            (Some(Outcome::Fail(v, files)), _) => {
                let names: Vec<String> = files.iter().map(|f| f.display().to_string()).collect();
                format!("{} (artifacts: {})", v.line(), names.join(", "))
            }
            (Some(Outcome::Blessed(None)), _) => {
                format!("blessed: wrote new golden {}", self.golden.display())
            }
            (Some(Outcome::Blessed(Some(v))), _) => {
                format!("blessed: rewrote {} ({})", self.golden.display(), v.line())
            }
            (Some(Outcome::Missing), _) => format!(
                "FAIL: golden {} is missing (run with --bless to write it)",
                self.golden.display()
            ),
            (None, None) => "not run".into(),
        }
    }
}

impl Case {
    /// The goldens this case (re)wrote: colour's first, then each layer's in order.
    pub fn written(&self) -> Vec<&Path> {
        let colour = matches!(self.outcome, Some(Outcome::Blessed(_))).then_some(&self.golden);
        let layers = self
            .layers
            .iter()
            .filter(|l| matches!(l.outcome, LayerOutcome::Blessed { .. }))
            .map(|l| &l.golden);
        colour
            .into_iter()
            .chain(layers)
            .map(PathBuf::as_path)
            .collect()
    }
}

/// The closing verdict of a suite: `None` when every case passed, else the message naming
/// the failed cases (`2 of 4 scenes failed: a, b`).
pub fn failures(cases: &[Case]) -> Option<String> {
    let failed: Vec<&str> = cases
        .iter()
        .filter(|c| !c.passed())
        .map(|c| c.name.as_str())
        .collect();
    (!failed.is_empty()).then(|| {
        format!(
            "{} of {} scenes failed: {}",
            failed.len(),
            cases.len(),
            failed.join(", ")
        )
    })
}

/// The suite's name in its JUnit report: the folder's name, or `sheen`.
pub fn suite_name(dir: &Path) -> String {
    dir.file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "sheen".into())
}

/// The closing line of a blessing run naming every golden written, in suite order; `None`
/// when none was.
pub fn written_line(cases: &[Case]) -> Option<String> {
    let written: Vec<String> = cases
        .iter()
        .flat_map(Case::written)
        .map(|p| p.display().to_string())
        .collect();
    match written.len() {
        0 => None,
        1 => Some(format!("sheen: wrote 1 golden: {}", written[0])),
        n => Some(format!("sheen: wrote {n} goldens: {}", written.join(", "))),
    }
}

/// The golden image of the scene at `scene`.
pub fn golden_path(scene: &Path) -> PathBuf {
    let exr = scene.with_extension("exr");
    if exr.exists() {
        exr
    } else {
        scene.with_extension("png")
    }
}

/// The golden of `layer` of the scene at `scene`: `NAME.LAYER.exr`, or `NAME.LAYER.png` where
/// that exists and the EXR does not; the EXR when neither does (what blessing writes).
pub fn layer_golden_path(scene: &Path, layer: Layer) -> PathBuf {
    let exr = scene.with_extension(format!("{}.exr", layer.name()));
    let png = scene.with_extension(format!("{}.png", layer.name()));
    if !exr.exists() && png.exists() {
        png
    } else {
        exr
    }
}

/// The scenes of the suite in `dir`: every `*.toml`, sorted by name; an error naming the
/// folder when it has none.
pub fn scenes(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut scenes: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| crate::Error::io(dir, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    scenes.sort();
    if scenes.is_empty() {
        return Err(crate::Error::Usage(format!(
            "{}: no *.toml scenes to test",
            dir.display()
        )));
    }
    Ok(scenes)
}

/// The case name of a scene file: its stem.
pub fn case_name(scene: &Path) -> String {
    scene
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// Runs every `*.toml` in `dir` (sorted by name). Artifacts of failures go to `artifacts`;
/// `bless` (a [`BlessMode`], or `true` for the bare `--bless`) says which goldens are written.
pub fn run(
    dir: &Path,
    renderer: &Renderer,
    bless: impl Into<BlessMode>,
    artifacts: &Path,
    progress: impl FnMut(&Case),
) -> Result<Vec<Case>> {
    run_keeping(dir, renderer, bless, artifacts, false, progress)
}

/// [`run`], and with `keep` every case's render is also written into `artifacts` (see
/// [`Case::renders`]), so that the HTML report can show passing cases too.
pub fn run_keeping(
    dir: &Path,
    renderer: &Renderer,
    bless: impl Into<BlessMode>,
    artifacts: &Path,
    keep: bool,
    mut progress: impl FnMut(&Case),
) -> Result<Vec<Case>> {
    let bless = bless.into();
    let mut cases = Vec::new();
    let all = scenes(dir)?;
    for scene in &all {
        crate::stop::check(cases.len(), all.len(), "cases")?;
        let case = run_case_keeping(scene, renderer, bless, artifacts, keep);
        progress(&case);
        cases.push(case);
    }
    Ok(cases)
}

/// Renders the scene at `scene` and compares it with its golden: one case, whose failure to
/// load or render is its `error`.
pub fn run_case(
    scene: &Path,
    renderer: &Renderer,
    bless: impl Into<BlessMode>,
    artifacts: &Path,
) -> Case {
    run_case_keeping(scene, renderer, bless, artifacts, false)
}

/// [`run_case`], and with `keep` its render is also written into `artifacts` (see
/// [`Case::renders`]).
pub fn run_case_keeping(
    scene: &Path,
    renderer: &Renderer,
    bless: impl Into<BlessMode>,
    artifacts: &Path,
    keep: bool,
) -> Case {
    let bless = bless.into();
    let t = Instant::now();
    let golden = golden_path(scene);
    let mut renders = Vec::new();
    let result = (|| -> Result<(Outcome, Vec<LayerCheck>)> {
        let s = Scene::load(scene)?;
        let thresholds = s.test.clone().unwrap_or_else(default_thresholds);
        let rendered = renderer.render(&s, Format::of(&golden)?)?;
        let outcome = check_golden(&rendered.image, &golden, &thresholds, bless, artifacts)?;
        if keep {
            renders = keep_renders(&case_name(scene), &rendered, artifacts)?;
        }
        let mut layers = Vec::new();
        for (layer, limits) in layer_thresholds(&s) {
            let actual = rendered.layers.get(layer).ok_or_else(|| {
                Error::Usage(format!(
                    "{}: the render has no {} layer, which output.layers asks for",
                    scene.display(),
                    layer.name()
                ))
            })?;
            let path = layer_golden_path(scene, layer);
            layers.push(check_layer_golden(
                actual, &path, &limits, bless, artifacts,
            )?);
        }
        Ok((outcome, layers))
    })();
    let (outcome, layers, error) = match result {
        Ok((o, l)) => (Some(o), l, None),
        Err(e) => (None, Vec::new(), Some(e.to_string())),
    };
    Case {
        name: case_name(scene),
        scene: scene.to_path_buf(),
        golden,
        outcome,
        layers,
        error,
        ms: t.elapsed().as_secs_f64() * 1e3,
        renders,
    }
}

/// Writes `NAME-actual.png` and each layer's `NAME.LAYER-actual.exr` of `rendered` into
/// `dir`, and returns their paths.
fn keep_renders(name: &str, rendered: &Rendered, dir: &Path) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let colour = dir.join(format!("{name}-actual.png"));
    rendered.image.save(&colour)?;
    let mut files = vec![colour];
    for layer in rendered
        .layers
        .images
        .iter()
        .filter(|l| l.layer != Layer::Color)
    {
        let path = dir.join(format!("{name}.{}-actual.exr", layer.layer.name()));
        write_atomic(&path, &encode_layer_exr(layer)?)?;
        files.push(path);
    }
    Ok(files)
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// JUnit XML with one test case per scene, for CI systems' test views.
pub fn junit(suite: &str, cases: &[Case]) -> String {
    let failures = cases
        .iter()
        .filter(|c| c.error.is_none() && !c.passed())
        .count();
    let errors = cases.iter().filter(|c| c.error.is_some()).count();
    let total: f64 = cases.iter().map(|c| c.ms).sum::<f64>() / 1e3;
    let mut x = format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuite name=\"{}\" tests=\"{}\" failures=\"{failures}\" errors=\"{errors}\" time=\"{total:.3}\">\n",
        xml_escape(suite),
        cases.len()
    );
    for c in cases {
        x += &format!(
            "  <testcase classname=\"{}\" name=\"{}\" time=\"{:.3}\">",
            xml_escape(suite),
            xml_escape(&c.name),
            c.ms / 1e3
        );
        if let Some(e) = &c.error {
            x += &format!("<error message=\"{}\"/>", xml_escape(e));
        } else if !c.passed() {
            x += &format!("<failure message=\"{}\"/>", xml_escape(&c.line()));
        }
        x += "</testcase>\n";
    }
    x += "</testsuite>\n";
    x
}

/// The summary table printed at the end.
pub fn table(cases: &[Case]) -> String {
    let width = cases.iter().map(|c| c.name.len()).max().unwrap_or(4).max(4);
    let mut out = String::new();
    for c in cases {
        out += &format!(
            "{:<width$}  {:<7}  {:>8.1} ms  {}\n",
            c.name,
            c.status(),
            c.ms,
            c.line()
        );
    }
    let passed = cases.iter().filter(|c| c.passed()).count();
    out += &format!("{passed} passed, {} failed\n", cases.len() - passed);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::golden::{LayerOutcome, Measured, Verdict};

    #[test]
    fn layers_without_a_table_get_the_defaults_and_tables_win() {
        let d = default_layer_thresholds(Layer::Depth, 96 * 72);
        assert_eq!((d.max_rel, d.max_mismatch), (Some(1e-4), Some(70)));
        let ids = default_layer_thresholds(Layer::ObjectId, 100);
        assert_eq!((ids.max_rel, ids.max_mismatch), (None, Some(1)));
        assert_eq!(
            default_layer_thresholds(Layer::Normal, 101).max_mismatch,
            Some(2)
        );
        let s = Scene::from_toml(
            "[output]\nwidth = 10\nheight = 10\nlayers = [\"object_id\", \"color\", \"depth\"]\n[test.layers.depth]\nmax_abs = 0.01",
            None,
        )
        .unwrap();
        let t = layer_thresholds(&s);
        assert_eq!(t.len(), 2, "colour is not a layer golden: {t:?}");
        assert_eq!(
            t[0],
            (
                Layer::ObjectId,
                default_layer_thresholds(Layer::ObjectId, 100)
            )
        );
        assert_eq!(
            t[1],
            (
                Layer::Depth,
                LayerThresholds {
                    max_abs: Some(0.01),
                    ..LayerThresholds::default()
                }
            )
        );
        let plain = Scene::from_toml("[output]\nwidth = 10\nheight = 10", None).unwrap();
        assert!(layer_thresholds(&plain).is_empty());
    }

    #[test]
    fn a_layer_golden_is_the_exr_unless_only_a_png_is_there() {
        let dir = std::env::temp_dir().join(format!("sheen-layer-paths-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let scene = dir.join("case.toml");
        let (exr, png) = (dir.join("case.depth.exr"), dir.join("case.depth.png"));
        assert_eq!(layer_golden_path(&scene, Layer::Depth), exr);
        std::fs::write(&png, b"").unwrap();
        assert_eq!(layer_golden_path(&scene, Layer::Depth), png);
        std::fs::write(&exr, b"").unwrap();
        assert_eq!(layer_golden_path(&scene, Layer::Depth), exr);
        assert_eq!(
            layer_golden_path(&scene, Layer::ObjectId),
            dir.join("case.object_id.exr")
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    fn case(layers: Vec<LayerCheck>) -> Case {
        let v = Verdict {
            pass: true,
            failures: Vec::new(),
            measured: Measured {
                pixels: 12,
                ..Measured::default()
            },
        };
        Case {
            name: "c".into(),
            scene: "s/c.toml".into(),
            golden: "s/c.png".into(),
            outcome: Some(Outcome::Pass(v)),
            layers,
            error: None,
            ms: 1.0,
            renders: Vec::new(),
        }
    }

    #[test]
    fn a_failing_layer_fails_the_case_and_is_named_in_its_line_and_junit() {
        let plain = case(Vec::new());
        assert!(plain.passed() && plain.status() == "pass");
        assert_eq!(
            plain.line(),
            "pass: max_abs 0.000000 rmse 0.000000 psnr inf dB over 12 px, coverage mismatch 0 px (0 in the interior)",
            "a case without layers reads as colour's verdict alone"
        );
        let c = case(vec![
            LayerCheck {
                layer: Layer::Depth,
                golden: "s/c.depth.exr".into(),
                outcome: LayerOutcome::Fail {
                    failures: vec!["max_rel 2.000e-3 exceeds 0.0001 by 1.900e-3".into()],
                    comparison: None,
                    artifacts: vec!["a/c.depth-actual.exr".into()],
                },
            },
            LayerCheck {
                layer: Layer::ObjectId,
                golden: "s/c.object_id.exr".into(),
                outcome: LayerOutcome::Missing,
            },
        ]);
        assert!(!c.passed() && c.status() == "FAIL");
        let line = c.line();
        assert_eq!(
            line,
            "color pass: max_abs 0.000000 rmse 0.000000 psnr inf dB over 12 px, \
             coverage mismatch 0 px (0 in the interior) \
             | depth FAIL: max_rel 2.000e-3 exceeds 0.0001 by 1.900e-3 (artifacts: a/c.depth-actual.exr) \
             | object_id FAIL: golden s/c.object_id.exr is missing (run with --bless to write it)"
        );
        let x = junit("s", &[plain, c.clone()]);
        assert!(x.contains("tests=\"2\" failures=\"1\""), "{x}");
        assert!(
            x.contains("depth FAIL: max_rel 2.000e-3 exceeds 0.0001"),
            "{x}"
        );
        let t = table(std::slice::from_ref(&c));
        assert_eq!(t.split_whitespace().nth(1), Some("FAIL"), "{t}");
        // The JSON a shard records round-trips, layers included.
        let back: Case = serde_json::from_str(&serde_json::to_string(&c).unwrap()).unwrap();
        assert_eq!(back.line(), line);
        let blessed = case(vec![LayerCheck {
            layer: Layer::Depth,
            golden: "s/c.depth.exr".into(),
            outcome: LayerOutcome::Blessed {
                failures: None,
                superseded: None,
            },
        }]);
        assert!(blessed.passed() && blessed.status() == "blessed");
    }

    #[test]
    fn failures_name_the_failed_cases_and_written_lists_the_goldens() {
        let mut pass = case(Vec::new());
        pass.outcome = Some(Outcome::Blessed(None));
        assert_eq!(failures(std::slice::from_ref(&pass)), None);
        assert_eq!(
            written_line(std::slice::from_ref(&pass)).unwrap(),
            format!("sheen: wrote 1 golden: {}", pass.golden.display())
        );
        let mut fail = pass.clone();
        fail.name = "b".into();
        fail.outcome = Some(Outcome::Missing);
        assert_eq!(
            failures(&[pass.clone(), fail.clone()]).unwrap(),
            "1 of 2 scenes failed: b"
        );
        assert_eq!(written_line(&[fail]), None);
        assert_eq!(suite_name(Path::new("examples/suite")), "suite");
    }
}
