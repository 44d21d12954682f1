//! `sheen study`: error against run time for every technique and setting of a scene.
//!
//! The ground truth is rendered once by the analytic backend (with `ss x ss` supersampling,
//! so MSAA's silhouettes are judged against converged coverage). Then every point of the
//! sweep ([`sweep`]) is drawn on the one GPU renderer the caller made: `warmup` untimed
//! frames, then `frames` timed ones, of which the medians are reported: GPU time from
//! timestamp queries, the wall time of the draw, and — apart from the frame — pipeline
//! build and upload. Images are rendered as EXR (float targets), so the error is the
//! technique's, not 8-bit quantisation's.
//!
//! The study writes, into its folder: `images/<point>.png`, `ground_truth.png` and `.exr`,
//! `study.csv`, `study.json` and the work-precision diagram `study.png` / `study.svg`
//! ([`plot`]). Every file is written atomically.

#![forbid(unsafe_code)]

pub mod plot;
pub mod spread;
pub mod sweep;
pub mod table;

use crate::compare::compare;
use crate::image::{write_atomic, Format, Image};
use crate::scene::{Metric, Scene, Shading, Study};
use crate::{analytic, Backend, Error, RenderOptions, Renderer, Result};
use serde::Serialize;
use std::path::Path;
use std::time::Instant;
use sweep::Config;
use table::{Row, Summary};

/// Values that replace those of a `[study]` table, as `sheen study`'s flags give them:
/// each one set replaces the table's whole list (or value).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StudyOverrides {
    /// Replaces `shading`.
    pub shading: Option<Vec<Shading>>,
    /// Replaces `subdivisions`.
    pub subdivisions: Option<Vec<u32>>,
    /// Replaces `samples`.
    pub samples: Option<Vec<u32>>,
    /// Replaces `msaa`.
    pub msaa: Option<Vec<u32>>,
    /// Replaces `frames`.
    pub frames: Option<u32>,
    /// Replaces `ss`.
    pub ss: Option<u32>,
    /// Replaces `metric`.
    pub metric: Option<Metric>,
}

impl StudyOverrides {
    /// `study` with these values in place of its own. Nothing is checked here: the study's
    /// own [`check`] judges the result as it judges a table from a file.
    pub fn apply(&self, study: &Study) -> Study {
        let mut s = study.clone();
        let or = |v: &Option<Vec<u32>>, old: &Vec<u32>| v.clone().unwrap_or_else(|| old.clone());
        if let Some(v) = &self.shading {
            s.shading = v.clone();
        }
        s.subdivisions = or(&self.subdivisions, &study.subdivisions);
        s.samples = or(&self.samples, &study.samples);
        s.msaa = or(&self.msaa, &study.msaa);
        s.frames = self.frames.unwrap_or(study.frames);
        s.ss = self.ss.unwrap_or(study.ss);
        s.metric = self.metric.unwrap_or(study.metric);
        s
    }
}

/// Where a running study is, for a progress bar.
pub struct Progress<'a> {
    /// Points done.
    pub done: usize,
    /// Points in all.
    pub total: usize,
    /// What is being drawn now.
    pub label: &'a str,
}

/// Everything a study measured.
#[derive(Clone, Debug, Serialize)]
pub struct Outcome {
    /// The device that drew the points.
    pub device: String,
    /// Image size.
    pub width: u32,
    /// Image size.
    pub height: u32,
    /// The sweep's settings.
    pub study: Study,
    /// Wall time of the ground truth (analytic, `ss x ss`).
    pub ground_truth_ms: f64,
    /// Renderer set-up (instance and device), once for the whole study.
    pub setup_ms: f64,
    /// What the x axis measures.
    pub cost: &'static str,
    /// The metric of the y axis, the front and the summary.
    pub metric: &'static str,
    /// The summary's target in that metric.
    pub target: f64,
    /// What the cost intervals are.
    pub interval: &'static str,
    /// One row per point.
    pub points: Vec<Row>,
    /// Per technique: cheapest at the target, best within the budget.
    pub summary: Vec<Summary>,
}

use crate::bench::median;

/// What the intervals of the report are, for its readers.
pub const INTERVAL: &str = "distribution-free 95% confidence interval of the median (order statistics of the timed frames; the whole range, with its lower coverage, below 6 frames)";

/// Which diagrams a study draws.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Diagrams {
    /// `study.png` and `study.svg`, in the study's metric.
    One,
    /// Those, and `study-METRIC.png` / `.svg` for every metric (`--metric all`).
    EveryMetric,
}

impl Diagrams {
    /// `--metric`: `all` (every metric's diagram too, the study's own metric kept) or one
    /// metric's name (that metric); nothing keeps the study's metric and draws one diagram.
    pub fn from_metric(metric: Option<&str>) -> Result<(Option<Metric>, Diagrams)> {
        match metric {
            None => Ok((None, Diagrams::One)),
            Some("all") => Ok((None, Diagrams::EveryMetric)),
            Some(name) => Ok((
                Some(Metric::parse(name).ok_or_else(|| {
                    crate::Error::Usage(format!(
                        "--metric {name:?}: expected all or one of {}",
                        Metric::ALL.map(|m| m.name()).join(", ")
                    ))
                })?),
                Diagrams::One,
            )),
        }
    }
}

/// Runs the study of `scene` (its `[study]` table, or `study` where given) on `renderer`,
/// writing into `out` (created if missing).
pub fn run(
    scene: &Scene,
    study: &Study,
    renderer: &Renderer,
    out: &Path,
    diagrams: Diagrams,
    progress: &mut dyn FnMut(Progress),
) -> Result<Outcome> {
    check(scene, study)?;
    let images = out.join("images");
    std::fs::create_dir_all(&images).map_err(|e| Error::io(&images, e))?;
    let points = sweep::points(scene, study);
    let total = points.len() + 1;
    progress(Progress {
        done: 0,
        total,
        label: "ground truth",
    });
    let (truth, ground_truth_ms) = ground_truth(scene, study)?;
    write_ground_truth(&truth, out)?;
    let mut rows = Vec::with_capacity(points.len());
    let mut setup_ms = 0.0;
    for (k, config) in points.iter().enumerate() {
        let label = config.label();
        progress(Progress {
            done: k + 1,
            total,
            label: &label,
        });
        let point = measure(renderer, scene, study, config, &truth, out)?;
        setup_ms = point.setup_ms;
        rows.push(point.row);
    }
    progress(Progress {
        done: total,
        total,
        label: "writing",
    });
    let outcome = outcome(
        Measurements {
            device: renderer.device_name(),
            width: scene.output.width,
            height: scene.output.height,
            ground_truth_ms,
            setup_ms,
        },
        study,
        rows,
    );
    write(&outcome, &scene_name(scene), out, diagrams)?;
    Ok(outcome)
}

/// Checks that `scene` can be studied with `study`: a valid scene the analytic backend can
/// render, and valid sweep values.
pub fn check(scene: &Scene, study: &Study) -> Result<()> {
    scene.validate()?;
    analytic::check_representable(scene)?;
    study
        .check()
        .map_err(|(k, m)| Error::scene(scene.file.clone(), format!("{k}: {m}")))
}

/// The ground truth of `scene` (analytic, `ss x ss`) and its wall time in ms.
pub fn ground_truth(scene: &Scene, study: &Study) -> Result<(Image, f64)> {
    let t = Instant::now();
    let truth = Renderer::new(&RenderOptions {
        backend: Backend::Analytic,
        supersample: study.ss,
        ..RenderOptions::default()
    })?
    .render(scene, Format::Exr)?
    .image;
    Ok((truth, t.elapsed().as_secs_f64() * 1e3))
}

/// Writes `ground_truth.exr` and `ground_truth.png` into `out`.
pub fn write_ground_truth(truth: &Image, out: &Path) -> Result<()> {
    truth.save(&out.join("ground_truth.exr"))?;
    truth.save(&out.join("ground_truth.png"))
}

/// One measured point.
pub struct Point {
    /// Its row of the table.
    pub row: Row,
    /// The renderer's set-up time, as its reports state it.
    pub setup_ms: f64,
}

/// Draws one point of the sweep: `warmup` untimed frames, then `frames` timed ones; writes
/// its image to `out/images/<label>.png` and measures it against `truth`.
pub fn measure(
    renderer: &Renderer,
    scene: &Scene,
    study: &Study,
    config: &Config,
    truth: &Image,
    out: &Path,
) -> Result<Point> {
    let label = config.label();
    let s = config.apply(scene);
    let (mut gpu, mut wall, mut pipe, mut upload) = (vec![], vec![], vec![], vec![]);
    let mut last: Option<Image> = None;
    let mut triangles = 0;
    let mut setup_ms = 0.0;
    for frame in 0..study.warmup + study.frames {
        // Every frame pays its set-up, which the study reports: none is kept from the last.
        renderer.forget_kept_scenes();
        let r = renderer.render(&s, Format::Exr)?;
        setup_ms = r.report.timings_ms.setup;
        triangles = r.report.triangles;
        if frame >= study.warmup {
            let tm = r.report.timings_ms;
            if let Some(g) = tm.gpu {
                gpu.push(g);
            }
            wall.push(tm.draw);
            pipe.push(tm.pipelines);
            upload.push(tm.upload);
        }
        last = Some(r.image);
    }
    let image = last.ok_or_else(|| Error::Usage("study.frames must be at least 1".into()))?;
    let name = format!("images/{label}.png");
    image.save(&out.join(&name))?;
    // A median of GPU times only where every timed frame had one.
    let gpu_interval =
        (!gpu.is_empty() && gpu.len() == wall.len()).then(|| spread::median_interval(&gpu));
    let wall_interval = spread::median_interval(&wall);
    Ok(Point {
        row: Row {
            config: *config,
            triangles,
            gpu_ms: gpu_interval.map(|i| i.median),
            gpu_interval,
            wall_ms: wall_interval.median,
            wall_interval,
            pipelines_ms: median(pipe),
            upload_ms: median(upload),
            error: compare(&image, truth)?,
            pareto: false,
            image: name,
        },
        setup_ms,
    })
}

/// What a study measured apart from its points.
pub struct Measurements {
    /// The device that drew the points.
    pub device: String,
    /// Image size.
    pub width: u32,
    /// Image size.
    pub height: u32,
    /// Wall time of the ground truth.
    pub ground_truth_ms: f64,
    /// Renderer set-up.
    pub setup_ms: f64,
}

/// The outcome of measured `rows` (in sweep order): the Pareto front, the cost axis and the
/// summary. A sharded study's merge builds it the same way from its shards' rows.
pub fn outcome(m: Measurements, study: &Study, mut rows: Vec<Row>) -> Outcome {
    table::mark_pareto(&mut rows, study.metric);
    let cost = if rows.iter().all(|r| r.gpu_ms.is_some()) {
        "GPU time per frame (ms, timestamp queries)"
    } else {
        "wall time per frame (ms; the queue has no timestamps)"
    };
    let target = study.target_value();
    let summary = table::summarize(&rows, study.metric, target, study.budget_ms);
    Outcome {
        device: m.device,
        width: m.width,
        height: m.height,
        study: study.clone(),
        ground_truth_ms: m.ground_truth_ms,
        setup_ms: m.setup_ms,
        cost,
        metric: study.metric.name(),
        target,
        interval: INTERVAL,
        points: rows,
        summary,
    }
}

/// The scene's file name for the diagram's title (`scene` for a scene built in code).
pub fn scene_name(scene: &Scene) -> String {
    scene
        .file
        .as_deref()
        .and_then(Path::file_name)
        .map_or("scene".to_string(), |n| n.to_string_lossy().into_owned())
}

/// Writes `study.csv`, `study.json` and the diagrams of `o` into `out`; `name` is the
/// scene's, for the title.
pub fn write(o: &Outcome, name: &str, out: &Path, diagrams: Diagrams) -> Result<()> {
    write_atomic(&out.join("study.csv"), table::csv(&o.points).as_bytes())?;
    let json_path = out.join("study.json");
    let json = serde_json::to_string_pretty(o).map_err(|e| Error::Image {
        path: json_path.clone(),
        message: e.to_string(),
    })?;
    write_atomic(&json_path, json.as_bytes())?;
    let title = format!(
        "Work-precision: {name}, {}x{}, {}",
        o.width, o.height, o.device
    );
    let metric = o.study.metric;
    let mut todo = vec![(metric, "study".to_string())];
    if diagrams == Diagrams::EveryMetric {
        todo.extend(Metric::ALL.map(|m| (m, format!("study-{}", m.name()))));
    }
    for (m, stem) in todo {
        let mut rows = o.points.clone();
        table::mark_pareto(&mut rows, m);
        let png_path = out.join(format!("{stem}.png"));
        let (png, svg) = plot::render(
            &rows,
            m,
            &plot::Labels {
                title: &title,
                x: o.cost,
            },
            &png_path,
        )?;
        write_atomic(&png_path, &png)?;
        write_atomic(&out.join(format!("{stem}.svg")), svg.as_bytes())?;
    }
    Ok(())
}

/// The summary table as text, for the terminal.
pub fn summary_text(o: &Outcome) -> String {
    table::summary_text(&o.summary, o.study.metric, o.target, o.study.budget_ms)
}

#[cfg(test)]
mod tests {
    use super::median;

    #[test]
    fn median_of_odd_and_even() {
        assert_eq!(median(vec![3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(vec![4.0, 1.0, 2.0, 3.0]), 2.5);
        assert_eq!(median(vec![]), 0.0);
    }

    #[test]
    fn the_metric_word_chooses_the_metric_and_the_diagrams() {
        use super::{Diagrams, Metric};
        assert_eq!(Diagrams::from_metric(None).unwrap(), (None, Diagrams::One));
        assert_eq!(
            Diagrams::from_metric(Some("all")).unwrap(),
            (None, Diagrams::EveryMetric)
        );
        let (m, d) = Diagrams::from_metric(Some("rmse")).unwrap();
        assert_eq!((m.map(Metric::name), d), (Some("rmse"), Diagrams::One));
        let e = Diagrams::from_metric(Some("psnrr"))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("--metric \"psnrr\": expected all or one of rmse"),
            "{e}"
        );
    }

    #[test]
    fn overrides_replace_only_what_they_set() {
        use super::{Metric, Shading, Study, StudyOverrides};
        let base = Study::default();
        assert_eq!(StudyOverrides::default().apply(&base), base);
        let o = StudyOverrides {
            shading: Some(vec![Shading::Flat]),
            msaa: Some(vec![4]),
            ss: Some(3),
            metric: Some(Metric::Psnr),
            ..StudyOverrides::default()
        };
        let s = o.apply(&base);
        assert_eq!(s.shading, vec![Shading::Flat]);
        assert_eq!(
            (s.msaa.as_slice(), s.ss, s.metric),
            (&[4][..], 3, Metric::Psnr)
        );
        // Untouched keys keep the table's values.
        assert_eq!(
            (&s.subdivisions, &s.samples, s.frames),
            (&base.subdivisions, &base.samples, base.frames)
        );
    }
}
