//! `sheen test DIR`: render every `DIR/*.toml` and compare it with its golden image.
//!
//! The golden of `DIR/name.toml` is `DIR/name.exr` if it exists, else `DIR/name.png` (the
//! format of a blessed new golden: PNG). Thresholds come from the scene's `[test]` table;
//! without one, the defaults: `max_abs = 2/255` on interior pixels (`ignore_edges`), which
//! forgives one 8-bit code and a rasterizer that places a silhouette pixel differently.

#![forbid(unsafe_code)]

use crate::golden::{check_golden, Outcome, Thresholds};
use crate::image::Format;
use crate::{Renderer, Result, Scene};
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

/// One scene of a suite.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Case {
    /// The scene's file stem.
    pub name: String,
    /// The scene file.
    pub scene: PathBuf,
    /// Its golden image.
    pub golden: PathBuf,
    /// What happened; `None` when the scene could not be rendered.
    pub outcome: Option<Outcome>,
    /// Why it could not be rendered.
    pub error: Option<String>,
    /// Render and compare time.
    pub ms: f64,
}

impl Case {
    /// Whether the case counts as passed (blessing counts as passed).
    pub fn passed(&self) -> bool {
        matches!(
            self.outcome,
            Some(Outcome::Pass(_)) | Some(Outcome::Blessed(_))
        )
    }

    /// One line for the summary table and failure logs.
    pub fn line(&self) -> String {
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

/// The golden image of the scene at `scene`.
pub fn golden_path(scene: &Path) -> PathBuf {
    let exr = scene.with_extension("exr");
    if exr.exists() {
        exr
    } else {
        scene.with_extension("png")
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

/// Runs every `*.toml` in `dir` (sorted by name). Artifacts of failures go to `artifacts`.
pub fn run(
    dir: &Path,
    renderer: &Renderer,
    bless: bool,
    artifacts: &Path,
    mut progress: impl FnMut(&Case),
) -> Result<Vec<Case>> {
    let mut cases = Vec::new();
    for scene in scenes(dir)? {
        let case = run_case(&scene, renderer, bless, artifacts);
        progress(&case);
        cases.push(case);
    }
    Ok(cases)
}

/// Renders the scene at `scene` and compares it with its golden: one case, whose failure to
/// load or render is its `error`.
pub fn run_case(scene: &Path, renderer: &Renderer, bless: bool, artifacts: &Path) -> Case {
    let t = Instant::now();
    let golden = golden_path(scene);
    let result = (|| -> Result<Outcome> {
        let s = Scene::load(scene)?;
        let thresholds = s.test.clone().unwrap_or_else(default_thresholds);
        let image = renderer.render(&s, Format::of(&golden)?)?.image;
        check_golden(&image, &golden, &thresholds, bless, artifacts)
    })();
    let (outcome, error) = match result {
        Ok(o) => (Some(o), None),
        Err(e) => (None, Some(e.to_string())),
    };
    Case {
        name: case_name(scene),
        scene: scene.to_path_buf(),
        golden,
        outcome,
        error,
        ms: t.elapsed().as_secs_f64() * 1e3,
    }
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
        let status = match (&c.outcome, &c.error) {
            (_, Some(_)) => "ERROR",
            (Some(Outcome::Pass(_)), _) => "pass",
            (Some(Outcome::Blessed(_)), _) => "blessed",
            _ => "FAIL",
        };
        out += &format!(
            "{:<width$}  {status:<7}  {:>8.1} ms  {}\n",
            c.name,
            c.ms,
            c.line()
        );
    }
    let passed = cases.iter().filter(|c| c.passed()).count();
    out += &format!("{passed} passed, {} failed\n", cases.len() - passed);
    out
}
