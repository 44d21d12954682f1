//! One scene to one image: the flow of `sheen render SCENE` (without `--frames` or several
//! scenes), for any front end.
//!
//! [`render`] renders (or, with a [`Target`], calibrates and renders at the least predicted
//! cost), renders or loads the `--compare` reference, writes the image and its layers,
//! compares, and writes the JSON report, in that order. What a front end prints comes to it
//! as [`Event`]s at the moment each step is done, so that a line's timing is the time up to
//! that step, as `sheen` prints it.

#![forbid(unsafe_code)]

use crate::compare::{compare, Comparison, Reference};
use crate::image::{write_atomic, Format};
use crate::layers::files::{write_outputs, LayerFiles};
use crate::report::{ErrorReport, Report};
use crate::target::{Calibration, Choice, Target};
use crate::{Error, RenderOptions, Rendered, Renderer, Result, Scene};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The output file of a render without `-o`: `SCENE`'s file stem with `.png`, or
/// `sheen.png` for the built-in default scene.
pub fn default_output(scene: Option<&Path>) -> PathBuf {
    match scene {
        Some(p) => PathBuf::from(p.file_stem().unwrap_or_default()).with_extension("png"),
        None => PathBuf::from("sheen.png"),
    }
}

/// What to do with one render besides rendering it.
#[derive(Clone, Debug)]
pub struct Single<'a> {
    /// The output image (`.png` or `.exr`).
    pub out: &'a Path,
    /// Where the layers go.
    pub files: &'a LayerFiles,
    /// The reference to compare with (`--compare`).
    pub reference: Option<Reference>,
    /// An error target to meet at the least cost (`--target`).
    pub target: Option<Target>,
    /// Where the JSON report goes (`--report`).
    pub report: Option<&'a Path>,
    /// The time reading the scene file took, added to the report's `load`.
    pub scene_ms: f64,
    /// When the run started: the report's `total` and [`Event::Written`]'s time run from it.
    pub start: Instant,
}

/// A step of [`render`] done, in order.
#[derive(Debug)]
pub enum Event<'a> {
    /// The image is rendered (`calibration` and `choice` with a target); nothing is written.
    Rendered {
        /// The render's report (warnings, explanation, pipelines).
        report: &'a Report,
        /// With a target: the calibration that chose the settings.
        calibration: Option<&'a Calibration>,
        /// With a target: the settings chosen.
        choice: Option<&'a Choice>,
    },
    /// The image and its layers are written to `files`.
    Written {
        /// The render's report, its write time set.
        report: &'a Report,
        /// Every file written, colour first.
        files: &'a [PathBuf],
    },
    /// The image is compared with the reference named `reference`.
    Compared {
        /// The reference's name (`cpu`, `analytic` or the file).
        reference: &'a str,
        /// The measures.
        comparison: &'a Comparison,
    },
}

/// What [`render`] did.
pub struct SingleOutcome {
    /// The render, its report complete (timings, the target's choice, the comparison).
    pub rendered: Rendered,
    /// With a target: the settings chosen.
    pub choice: Option<Choice>,
    /// Every file written, colour first.
    pub written: Vec<PathBuf>,
    /// The comparison with the reference, by its name.
    pub comparison: Option<(String, Comparison)>,
}

/// Renders `scene` with `renderer` and does what `job` asks, reporting each step to `on`.
/// `options` are the renderer's, for a reference backend rendered now. A reference that
/// fails to render or load fails before anything is written; a comparison that fails (the
/// sizes differ) fails after the image is written, naming the reference.
pub fn render(
    renderer: &Renderer,
    options: &RenderOptions,
    scene: &Scene,
    job: &Single<'_>,
    mut on: impl FnMut(Event<'_>),
) -> Result<SingleOutcome> {
    let format = Format::of(job.out)?;
    let (mut rendered, choice, calibration) = match job.target {
        None => (renderer.render(scene, format)?, None, None),
        Some(t) => {
            let (mut r, choice, calibration) = crate::target::render(renderer, scene, t, format)?;
            crate::target::attach(&mut r.report, &choice);
            (r, Some(choice), Some(calibration))
        }
    };
    rendered.report.timings_ms.load += job.scene_ms;
    on(Event::Rendered {
        report: &rendered.report,
        calibration: calibration.as_ref(),
        choice: choice.as_ref(),
    });
    let reference = match &job.reference {
        None => None,
        Some(r) => {
            // A comparison is with the scene as rendered, the chosen settings applied.
            let applied;
            let scene = match &choice {
                Some(c) => {
                    applied = crate::target::applied(scene, c);
                    &applied
                }
                None => scene,
            };
            Some((r.name(), r.image(options, scene, format)?))
        }
    };
    let t = Instant::now();
    let written = write_outputs(&rendered.image, &rendered.layers, job.out, job.files)?;
    rendered.report.timings_ms.write = t.elapsed().as_secs_f64() * 1e3;
    rendered.report.timings_ms.total = job.start.elapsed().as_secs_f64() * 1e3;
    on(Event::Written {
        report: &rendered.report,
        files: &written,
    });
    let mut comparison = None;
    if let Some((name, image)) = reference {
        let c = compare(&rendered.image, &image)
            .map_err(|e| Error::Usage(format!("comparing with {name}: {e}")))?;
        on(Event::Compared {
            reference: &name,
            comparison: &c,
        });
        rendered.report.error = Some(ErrorReport::new(&name, &c));
        comparison = Some((name, c));
    }
    if let Some(r) = job.report {
        let json = serde_json::to_string_pretty(&rendered.report)
            .map_err(|e| Error::Usage(e.to_string()))?;
        write_atomic(r, json.as_bytes())?;
    }
    Ok(SingleOutcome {
        rendered,
        choice,
        written,
        comparison,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Backend;

    #[test]
    fn the_default_output_is_the_scene_stem_or_sheen_png() {
        assert_eq!(default_output(None), PathBuf::from("sheen.png"));
        assert_eq!(
            default_output(Some(Path::new("dir/cube.toml"))),
            PathBuf::from("cube.png")
        );
    }

    #[test]
    fn a_single_render_writes_compares_and_reports_in_order() {
        let dir = std::env::temp_dir().join(format!("sheen-single-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let options = RenderOptions {
            backend: Backend::Cpu,
            width: Some(32),
            height: Some(24),
            ..RenderOptions::default()
        };
        let renderer = Renderer::new(&options).unwrap();
        let (out, report) = (dir.join("a.png"), dir.join("r.json"));
        let files = LayerFiles::default();
        let job = Single {
            out: &out,
            files: &files,
            reference: Some(Reference::Backend(Backend::Cpu)),
            target: None,
            report: Some(&report),
            scene_ms: 0.0,
            start: Instant::now(),
        };
        let mut events = Vec::new();
        let o = render(&renderer, &options, &Scene::default_scene(), &job, |e| {
            events.push(match e {
                Event::Rendered { .. } => "rendered",
                Event::Written { .. } => "written",
                Event::Compared { .. } => "compared",
            })
        })
        .unwrap();
        assert_eq!(events, ["rendered", "written", "compared"]);
        assert_eq!(o.written, std::slice::from_ref(&out));
        let (name, c) = o.comparison.unwrap();
        assert_eq!((name.as_str(), c.all.max_abs), ("cpu", 0.0));
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
        assert!(json["error"].is_object(), "{json}");
        assert!(out.exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
