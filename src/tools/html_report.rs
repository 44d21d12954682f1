//! The HTML report of `sheen test` and the Markdown summary of a GitHub Actions step.
//!
//! [`write_html`] writes one self-contained page, `index.html`, with the images it shows
//! beside it (no network, inline CSS, a few lines of vanilla JavaScript), in the spirit of
//! Playwright's HTML report and pytest-mpl's summary:
//!
//! - a summary: cases, passed, failed, new (a golden missing or newly written), errors, the
//!   total and the slowest time, and a filter, all cases or failing only;
//! - per case a card, failing cases first: its table line, then colour and every layer the case checks, each with
//!   expected | actual | diff side by side, a slider overlay (actual over expected, the range
//!   input clips the top image), the measures against their limits, and the
//!   [`WORST_PIXELS`] largest per-pixel differences with their coordinates.
//!
//! Colour is shown as rendered; depth and distance through one colour map shared by expected
//! and actual (near is bright), normals as `n / 2 + 0.5`, positions scaled to their range and
//! ids in a palette (background black). Diffs are [`crate::heatmap`]'s: the colour error, the
//! relative error of depth and distance, the absolute error of normals and positions, and
//! the pixels whose ids differ. Colour's measures include the coverage mismatch, over all
//! pixels and over the golden's interior.
//!
//! The markup is in `templates/html_report/` (`page.html`, which includes `card.html` per
//! case, and `style.css` and `script.js`, inserted as they are). They are askama templates,
//! compiled into sheen: a field the Rust side does not have, or a value of the wrong type,
//! fails the build rather than a user's report, and every value is HTML-escaped. This file
//! computes what a card shows (its pictures, written beside the page, and its rows of text);
//! the templates only lay it out.
//!
//! A passing case has no failure artifacts, so its actual images come from
//! [`crate::suite::run_keeping`], which keeps every render in the artifacts folder; without
//! them its card shows the golden and says why. Opened as `index.html?selftest`, the page
//! checks itself on load (every image decoded, every slider moves its clip, the filter hides
//! the passing cards) and writes the result into `<pre id="selftest">`, which the browser
//! test reads from headless Chromium's DOM.
//!
//! [`step_summary`] is the Markdown table GitHub shows for a step; [`append_step_summary`]
//! appends it to `$GITHUB_STEP_SUMMARY` when that is set.

#![forbid(unsafe_code)]

use crate::golden::{relative_error_heatmap, LayerCheck, LayerOutcome, Outcome, Thresholds};
use crate::heatmap::heatmap_with_legend;
use crate::image::{write_atomic, Image};
use crate::layers::compare::{LayerComparison, LayerThresholds};
use crate::layers::files::{load_layer, DEFAULT_DEPTH_SCALE};
use crate::layers::{Layer, LayerData, LayerImage};
use crate::scene::Encoding;
use crate::suite::{default_thresholds, layer_thresholds, Case};
use crate::{Error, Result, Scene};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// How many of the largest per-pixel differences a card lists per layer.
pub const WORST_PIXELS: usize = 5;

/// The counts of a suite's summary.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tally {
    /// Cases run.
    pub total: usize,
    /// Cases that passed (blessing counts as passed, as in the table).
    pub passed: usize,
    /// Cases rendered that failed.
    pub failed: usize,
    /// Cases with a golden (colour or a layer's) that was missing or newly written.
    pub new: usize,
    /// Cases that could not be rendered.
    pub errors: usize,
    /// The sum of the cases' times, milliseconds.
    pub ms: f64,
    /// The slowest case's time, milliseconds.
    pub slowest_ms: f64,
}

/// The summary counts of `cases`.
pub fn tally(cases: &[Case]) -> Tally {
    let mut t = Tally {
        total: cases.len(),
        ..Tally::default()
    };
    for c in cases {
        if c.error.is_some() {
            t.errors += 1;
        } else if c.passed() {
            t.passed += 1;
        } else {
            t.failed += 1;
        }
        if is_new(c) {
            t.new += 1;
        }
        t.ms += c.ms;
        t.slowest_ms = t.slowest_ms.max(c.ms);
    }
    t
}

/// Whether a golden of `c` was missing or newly written.
fn is_new(c: &Case) -> bool {
    matches!(
        c.outcome,
        Some(Outcome::Missing) | Some(Outcome::Blessed(None))
    ) || c.layers.iter().any(|l| {
        matches!(
            l.outcome,
            LayerOutcome::Missing | LayerOutcome::Blessed { failures: None, .. }
        )
    })
}

impl Tally {
    /// The one-line summary: `3 cases: 2 passed, 1 failed, 0 new, 0 errors in 0.41 s`.
    pub fn line(&self) -> String {
        format!(
            "{} cases: {} passed, {} failed, {} new, {} errors in {:.2} s",
            self.total,
            self.passed,
            self.failed,
            self.new,
            self.errors,
            self.ms / 1e3
        )
    }
}

/// One of the largest per-pixel differences.
#[derive(Clone, Debug, PartialEq)]
pub struct WorstPixel {
    /// Column, 0 at the left.
    pub x: u32,
    /// Row, 0 at the top.
    pub y: u32,
    /// The difference: the largest channel's absolute difference (linear values for
    /// colour), 1 for ids that differ, infinite where one image holds a surface and the
    /// other background.
    pub error: f64,
    /// The expected pixel's values (linear RGB for colour).
    pub expected: Vec<f64>,
    /// The actual pixel's values.
    pub actual: Vec<f64>,
}

/// The `n` largest nonzero per-pixel differences of `values` (a pixel's error, expected
/// and actual values), largest first, ties in reading order.
fn worst(
    width: u32,
    height: u32,
    n: usize,
    values: impl Fn(u32, u32) -> (f64, Vec<f64>, Vec<f64>),
) -> Vec<WorstPixel> {
    let mut all: Vec<(f64, u32, u32)> = Vec::new();
    for y in 0..height {
        for x in 0..width {
            let (error, _, _) = values(x, y);
            if error > 0.0 || error.is_nan() {
                all.push((error, x, y));
            }
        }
    }
    // A stable sort keeps reading order among equal errors; NaN counts as the largest.
    all.sort_by(|a, b| {
        let key = |e: f64| if e.is_nan() { f64::INFINITY } else { e };
        key(b.0).total_cmp(&key(a.0))
    });
    all.into_iter()
        .take(n)
        .map(|(error, x, y)| {
            let (_, expected, actual) = values(x, y);
            WorstPixel {
                x,
                y,
                error,
                expected,
                actual,
            }
        })
        .collect()
}

/// The `n` largest per-pixel colour differences of `actual` against `expected` (of one
/// size; none otherwise): the largest linear channel difference, RGB only.
pub fn worst_pixels(actual: &Image, expected: &Image, n: usize) -> Vec<WorstPixel> {
    if (actual.width, actual.height) != (expected.width, expected.height) {
        return Vec::new();
    }
    let (a, e) = (actual.linear(), expected.linear());
    let w = actual.width as usize;
    worst(actual.width, actual.height, n, |x, y| {
        let i = (y as usize * w + x as usize) * 4;
        let pa: Vec<f64> = a[i..i + 3].iter().map(|&v| f64::from(v)).collect();
        let pe: Vec<f64> = e[i..i + 3].iter().map(|&v| f64::from(v)).collect();
        let err = pa
            .iter()
            .zip(&pe)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max);
        (err, pe, pa)
    })
}

/// The `n` largest per-pixel differences of the layer `actual` against `expected` (of one
/// layer and size; none otherwise); see [`WorstPixel::error`].
pub fn worst_layer_pixels(actual: &LayerImage, expected: &LayerImage, n: usize) -> Vec<WorstPixel> {
    if actual.layer != expected.layer
        || (actual.width, actual.height) != (expected.width, expected.height)
    {
        return Vec::new();
    }
    let id = actual.layer.is_id();
    worst(actual.width, actual.height, n, |x, y| {
        let (pa, pe) = (actual.at(x, y), expected.at(x, y));
        (pixel_error(id, &pa, &pe), pe, pa)
    })
}

/// The error of one layer pixel; see [`WorstPixel::error`].
fn pixel_error(id: bool, a: &[f64], e: &[f64]) -> f64 {
    if id {
        return if a == e { 0.0 } else { 1.0 };
    }
    let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
    match (finite(a), finite(e)) {
        (true, true) => a
            .iter()
            .zip(e)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max),
        (false, false) => 0.0,
        _ => f64::INFINITY,
    }
}

/// Viridis, five stops, linearly interpolated.
fn colour_map(t: f32) -> [f32; 3] {
    const STOPS: [[f32; 3]; 5] = [
        [0.267, 0.005, 0.329],
        [0.229, 0.322, 0.546],
        [0.128, 0.567, 0.551],
        [0.369, 0.789, 0.383],
        [0.993, 0.906, 0.144],
    ];
    let s = t.clamp(0.0, 1.0) * 4.0;
    let i = (s.floor() as usize).min(3);
    let f = s - i as f32;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    [0, 1, 2].map(|c| a[c] + (b[c] - a[c]) * f)
}

/// The palette colour of id `id`: black for the background (0), else a hue stepped by the
/// golden ratio, so neighbouring ids differ.
fn palette(id: u32) -> [f32; 3] {
    if id == 0 {
        return [0.0; 3];
    }
    let h = (f64::from(id) * 0.618_033_988_749_895).fract() as f32 * 6.0;
    let (s, v) = (0.65f32, 0.95f32);
    let f = h - h.floor();
    let (p, q, t) = (v * (1.0 - s), v * (1.0 - s * f), v * (1.0 - s * (1.0 - f)));
    match h as u32 {
        0 => [v, t, p],
        1 => [q, v, p],
        2 => [p, v, t],
        3 => [p, q, v],
        4 => [t, p, v],
        _ => [v, p, q],
    }
}

/// The smallest and largest finite values of `images` (all channels), for one scale shared
/// by expected and actual.
fn value_range(images: &[&LayerImage]) -> (f32, f32) {
    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
    for v in images.iter().filter_map(|i| i.f32s()).flatten() {
        if v.is_finite() {
            lo = lo.min(*v);
            hi = hi.max(*v);
        }
    }
    if lo > hi {
        (0.0, 1.0)
    } else {
        (lo, hi)
    }
}

/// The picture of a layer: see the module docs. `range` scales depth, distance and
/// position.
fn layer_picture(l: &LayerImage, range: (f32, f32)) -> Image {
    let (lo, hi) = range;
    let span = if hi > lo { hi - lo } else { 1.0 };
    let c = l.channels();
    let n = l.width as usize * l.height as usize;
    let mut px = Vec::with_capacity(n * 4);
    for i in 0..n {
        let rgb = match &l.data {
            LayerData::U32(v) => palette(v[i * c]),
            LayerData::F32(v) => {
                let p = &v[i * c..(i + 1) * c];
                match l.layer {
                    Layer::Depth | Layer::Distance if p[0].is_finite() && p[0] > 0.0 => {
                        colour_map(1.0 - (p[0] - lo) / span)
                    }
                    Layer::Depth | Layer::Distance => [0.0; 3],
                    Layer::Normal if p.iter().all(|x| *x == 0.0) => [0.0; 3],
                    Layer::Normal => [0, 1, 2].map(|k| p.get(k).map_or(0.0, |x| x * 0.5 + 0.5)),
                    _ => [0, 1, 2].map(|k| p.get(k).map_or(0.0, |x| (x - lo) / span)),
                }
            }
        };
        px.extend_from_slice(&[rgb[0], rgb[1], rgb[2], 1.0]);
    }
    Image::from_f32(l.width, l.height, px, Encoding::Linear)
}

/// The diff picture of a layer pair of one size: the relative error of depth and distance,
/// the per-pixel error of the others (see [`WorstPixel::error`]), as heatmaps with legends.
fn layer_diff(a: &LayerImage, e: &LayerImage) -> Result<Option<Image>> {
    if a.layer != e.layer || (a.width, a.height) != (e.width, e.height) {
        return Ok(None);
    }
    if let Some(map) = relative_error_heatmap(a, e)? {
        return Ok(Some(map));
    }
    let id = a.layer.is_id();
    let mut errors = Vec::with_capacity(a.width as usize * a.height as usize);
    for y in 0..a.height {
        for x in 0..a.width {
            errors.push(pixel_error(id, &a.at(x, y), &e.at(x, y)));
        }
    }
    let max = errors
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    let one_only = if max > 0.0 { max } else { 1.0 };
    let px: Vec<f32> = errors
        .iter()
        .flat_map(|&v| {
            let v = if v.is_finite() { v } else { one_only } as f32;
            [v, v, v, 1.0]
        })
        .collect();
    let zeros = vec![0.0f32; px.len()];
    let errors = Image::from_f32(a.width, a.height, px, Encoding::Linear);
    let none = Image::from_f32(a.width, a.height, zeros, Encoding::Linear);
    heatmap_with_legend(&errors, &none).map(Some)
}

/// A file name made of `s`'s letters, digits, `.`, `-` and `_`, the rest `_`.
fn file_safe(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | '_') {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// One picture of a card: a file beside `index.html`, or why there is none.
enum Picture {
    File(String, u32, u32),
    None(String),
}

/// The pictures and tables of one layer of a card (colour is one too).
struct Section {
    name: String,
    status: &'static str,
    expected: Picture,
    actual: Picture,
    diff: Picture,
    metrics: Vec<Measure>,
    failures: Vec<String>,
    worst: Vec<WorstPixel>,
}

/// Writes the report of `cases` into `out_dir`: `index.html` and the PNGs it shows beside
/// it (see the module docs); `artifacts` is the folder `sheen test` wrote failure artifacts
/// and kept renders into, where a failed case's actual image is looked for when its
/// [`Case`] names none. A picture that cannot be read is a note on its card, not an error.
/// Returns the path of `index.html`.
pub fn write_html(cases: &[Case], out_dir: &Path, artifacts: &Path) -> Result<PathBuf> {
    std::fs::create_dir_all(out_dir).map_err(|e| Error::io(out_dir, e))?;
    // Failing cases first, as in the step summary; the file names keep the suite's order.
    let mut order: Vec<(usize, &Case)> = cases.iter().enumerate().collect();
    order.sort_by_key(|(_, c)| c.passed());
    let mut drawn = Vec::with_capacity(order.len());
    for (i, case) in order {
        let prefix = format!("{i:02}-{}", file_safe(&case.name));
        drawn.push((case, sections(case, &prefix, out_dir, artifacts)?));
    }
    let cards = drawn.iter().map(|(c, s)| card_view(c, s)).collect();
    let html = page(&tally(cases), cards)?;
    let index = out_dir.join("index.html");
    write_atomic(&index, html.as_bytes())?;
    Ok(index)
}

/// Saves `image` as `out_dir/name` and returns the picture naming it.
fn save(image: &Image, out_dir: &Path, name: String) -> Result<Picture> {
    image.save(&out_dir.join(&name))?;
    Ok(Picture::File(name, image.width, image.height))
}

/// The file among `files` whose name ends with `suffix`.
fn find<'a>(files: &'a [PathBuf], suffix: &str) -> Option<&'a PathBuf> {
    files.iter().find(|p| p.to_string_lossy().ends_with(suffix))
}

/// The sections of `case`'s card, their pictures written into `out_dir`.
fn sections(case: &Case, prefix: &str, out_dir: &Path, artifacts: &Path) -> Result<Vec<Section>> {
    if case.error.is_some() {
        return Ok(Vec::new());
    }
    let scene = Scene::load(&case.scene).ok();
    let thresholds = scene
        .as_ref()
        .map(|s| s.test.clone().unwrap_or_else(default_thresholds));
    let mut out = vec![colour_section(
        case,
        thresholds.as_ref(),
        prefix,
        out_dir,
        artifacts,
    )?];
    let limits = scene.as_ref().map(layer_thresholds).unwrap_or_default();
    for check in &case.layers {
        let t = limits
            .iter()
            .find(|(l, _)| *l == check.layer)
            .map(|(_, t)| t);
        out.push(layer_section(case, check, t, prefix, out_dir, artifacts)?);
    }
    Ok(out)
}

fn colour_section(
    case: &Case,
    t: Option<&Thresholds>,
    prefix: &str,
    out_dir: &Path,
    artifacts: &Path,
) -> Result<Section> {
    let name = &case.name;
    let expected = if case.golden.exists() {
        Image::load(&case.golden).map_err(|e| e.to_string())
    } else {
        Err(format!("golden {} is missing", case.golden.display()))
    };
    let fail_files = match &case.outcome {
        Some(Outcome::Fail(_, files)) => files.as_slice(),
        _ => &[],
    };
    let fallback = artifacts.join(format!("{name}-actual.png"));
    let actual_path = find(&case.renders, "-actual.png")
        .or_else(|| find(fail_files, "-actual.png"))
        .or_else(|| (!case.passed() && fallback.exists()).then_some(&fallback));
    let actual = match actual_path {
        Some(p) => Image::load(p).map_err(|e| e.to_string()),
        None => Err("not kept: a passing case's render is kept with the report on".into()),
    };
    let picture = |img: &std::result::Result<Image, String>, what: &str| -> Result<Picture> {
        match img {
            Ok(i) => save(i, out_dir, format!("{prefix}-{what}.png")),
            Err(why) => Ok(Picture::None(why.clone())),
        }
    };
    let (pe, pa) = (picture(&expected, "expected")?, picture(&actual, "actual")?);
    let (diff, worst) = match (&expected, &actual) {
        (Ok(e), Ok(a)) if (a.width, a.height) == (e.width, e.height) => (
            save(
                &heatmap_with_legend(a, e)?,
                out_dir,
                format!("{prefix}-diff.png"),
            )?,
            worst_pixels(a, e, WORST_PIXELS),
        ),
        (Ok(_), Ok(_)) => (Picture::None("the sizes differ".into()), Vec::new()),
        _ => (Picture::None("needs both images".into()), Vec::new()),
    };
    let (status, verdict) = match &case.outcome {
        Some(Outcome::Pass(v)) => ("pass", Some(v)),
        Some(Outcome::Fail(v, _)) => ("FAIL", Some(v)),
        Some(Outcome::Blessed(v)) => ("blessed", v.as_ref()),
        Some(Outcome::Missing) => ("FAIL", None),
        None => ("not run", None),
    };
    let mut metrics = Vec::new();
    if let Some(v) = verdict {
        let m = &v.measured;
        let t = t.cloned().unwrap_or_default();
        metrics.push(at_most(
            "max_abs",
            format!("{:.6}", m.max_abs),
            m.max_abs,
            t.max_abs,
        ));
        metrics.push(at_most(
            "rmse",
            format!("{:.6}", m.rmse),
            m.rmse,
            t.max_rmse,
        ));
        let psnr = m.psnr_db.unwrap_or(f64::INFINITY);
        metrics.push(row(
            "psnr (dB)",
            m.psnr_db.map_or("inf".into(), |p| format!("{p:.2}")),
            t.min_psnr.map_or("—".into(), |l| format!("≥ {l}")),
            t.min_psnr
                .map_or("—", |l| if psnr >= l { "ok" } else { "FAIL" }),
        ));
        if let Some(f) = m.flip_mean {
            metrics.push(at_most("flip_mean", format!("{f:.6}"), f, t.flip_mean));
        }
        if let (Some(f), Some([p, l])) = (m.flip_percentile, t.flip_percentile) {
            metrics.push(at_most(
                &format!("flip p{p}"),
                format!("{f:.6}"),
                f,
                Some(l),
            ));
        }
        // No limit of its own: a pixel covered in one image only is in the measures above
        // with its whole error wherever it is compared (inside the golden's interior, or
        // anywhere without ignore_edges).
        metrics.push(row(
            "coverage mismatch",
            format!(
                "{} px ({} interior)",
                m.coverage_mismatch, m.coverage_mismatch_interior
            ),
            "—".into(),
            "",
        ));
        let how = format!(
            "ignore_edges {}, tolerance_px {}",
            t.ignore_edges, t.tolerance_px
        );
        metrics.push(row("pixels compared", m.pixels.to_string(), how, ""));
    }
    let failures = match &case.outcome {
        Some(Outcome::Missing) => vec![format!(
            "golden {} is missing (run with --bless to write it)",
            case.golden.display()
        )],
        _ => verdict.map(|v| v.failures.clone()).unwrap_or_default(),
    };
    Ok(Section {
        name: "color".into(),
        status,
        expected: pe,
        actual: pa,
        diff,
        metrics,
        failures,
        worst,
    })
}

/// One row of a section's table of measures.
struct Measure {
    name: String,
    measured: String,
    limit: String,
    /// `ok`, `FAIL`, `—` (no limit) or empty.
    result: String,
}

impl Measure {
    /// Whether the row is a failed limit (the template marks it).
    fn failed(&self) -> bool {
        self.result == "FAIL"
    }
}

fn row(name: &str, measured: String, limit: String, result: &str) -> Measure {
    Measure {
        name: name.to_string(),
        measured,
        limit,
        result: result.to_string(),
    }
}

/// A measure that must stay at or under `limit` (when there is one): its row, judged.
fn at_most(name: &str, measured: String, value: f64, limit: Option<f64>) -> Measure {
    let judged = limit.map_or("—", |l| if value <= l { "ok" } else { "FAIL" });
    let limit = limit.map_or("—".to_string(), |l| format!("≤ {l}"));
    row(name, measured, limit, judged)
}

fn layer_section(
    case: &Case,
    check: &LayerCheck,
    t: Option<&LayerThresholds>,
    prefix: &str,
    out_dir: &Path,
    artifacts: &Path,
) -> Result<Section> {
    let layer = check.layer;
    let stem = format!("{}.{}", case.name, layer.name());
    let expected = if check.golden.exists() {
        load_layer(&check.golden, layer, DEFAULT_DEPTH_SCALE).map_err(|e| e.to_string())
    } else {
        Err(format!("golden {} is missing", check.golden.display()))
    };
    let (status, comparison, failures, fail_files) = match &check.outcome {
        LayerOutcome::Pass(c) => ("pass", Some(c), Vec::new(), &[][..]),
        LayerOutcome::Fail {
            failures,
            comparison,
            artifacts,
        } => (
            "FAIL",
            comparison.as_ref(),
            failures.clone(),
            artifacts.as_slice(),
        ),
        LayerOutcome::Blessed { failures, .. } => (
            "blessed",
            None,
            failures.clone().unwrap_or_default(),
            &[][..],
        ),
        LayerOutcome::Missing => (
            "FAIL",
            None,
            vec![format!(
                "golden {} is missing (run with --bless to write it)",
                check.golden.display()
            )],
            &[][..],
        ),
    };
    let suffix = format!("{}-actual.exr", layer.name());
    let fallback = artifacts.join(format!("{stem}-actual.exr"));
    let actual_path = find(&case.renders, &suffix)
        .or_else(|| find(fail_files, &suffix))
        .or_else(|| (!check.passed() && fallback.exists()).then_some(&fallback));
    let actual = match actual_path {
        Some(p) => load_layer(p, layer, DEFAULT_DEPTH_SCALE).map_err(|e| e.to_string()),
        None => Err("not kept: a passing case's render is kept with the report on".into()),
    };
    let both: Vec<&LayerImage> = [&expected, &actual]
        .into_iter()
        .filter_map(|r| r.as_ref().ok())
        .collect();
    let range = value_range(&both);
    let picture = |img: &std::result::Result<LayerImage, String>, what: &str| -> Result<Picture> {
        match img {
            Ok(l) => save(
                &layer_picture(l, range),
                out_dir,
                format!("{prefix}.{}-{what}.png", layer.name()),
            ),
            Err(why) => Ok(Picture::None(why.clone())),
        }
    };
    let (pe, pa) = (picture(&expected, "expected")?, picture(&actual, "actual")?);
    let (diff, worst) = match (&expected, &actual) {
        (Ok(e), Ok(a)) => match layer_diff(a, e)? {
            Some(map) => (
                save(&map, out_dir, format!("{prefix}.{}-diff.png", layer.name()))?,
                worst_layer_pixels(a, e, WORST_PIXELS),
            ),
            None => (Picture::None("the sizes differ".into()), Vec::new()),
        },
        _ => (Picture::None("needs both images".into()), Vec::new()),
    };
    Ok(Section {
        name: layer.name().to_string(),
        status,
        expected: pe,
        actual: pa,
        diff,
        metrics: comparison.map_or_else(Vec::new, |c| layer_metrics(c, t)),
        failures,
        worst,
    })
}

fn layer_metrics(c: &LayerComparison, t: Option<&LayerThresholds>) -> Vec<Measure> {
    let t = t.cloned().unwrap_or_default();
    let mut rows = Vec::new();
    if let Some(v) = &c.values {
        rows.push(at_most(
            "max_abs",
            format!("{:.3e}", v.max_abs),
            v.max_abs,
            t.max_abs,
        ));
        rows.push(at_most(
            "rmse",
            format!("{:.3e}", v.rmse),
            v.rmse,
            t.max_rmse,
        ));
        rows.push(at_most(
            "max_rel",
            format!("{:.3e}", v.max_rel),
            v.max_rel,
            t.max_rel,
        ));
    }
    let what = if c.values.is_some() {
        "mismatch (surface in one only, px)"
    } else {
        "mismatch (ids differ, px)"
    };
    let limit = t.any().then(|| t.max_mismatch.unwrap_or(0));
    rows.push(row(
        what,
        format!("{} of {}", c.mismatch, c.pixels),
        limit.map_or("—".into(), |l| format!("≤ {l}")),
        limit.map_or("—", |l| if c.mismatch <= l { "ok" } else { "FAIL" }),
    ));
    rows
}

/// One picture of a section, as the template shows it.
struct Figure<'a> {
    title: &'static str,
    picture: &'a Picture,
}

/// The slider overlay of a section whose expected and actual pictures have one size.
struct Overlay<'a> {
    expected: &'a str,
    actual: &'a str,
    width: u32,
    height: u32,
}

/// One of a section's worst pixels, as text.
struct WorstRow {
    x: u32,
    y: u32,
    expected: String,
    actual: String,
    error: String,
}

/// A section as `templates/html_report/card.html` shows it.
struct SectionView<'a> {
    name: &'a str,
    status: &'a str,
    badge: &'static str,
    figures: [Figure<'a>; 3],
    overlay: Option<Overlay<'a>>,
    failures: &'a [String],
    metrics: &'a [Measure],
    worst: Vec<WorstRow>,
    /// A diff was drawn and no pixel differs.
    identical: bool,
}

/// A case's card as the template shows it.
struct CardView<'a> {
    id: String,
    state: &'static str,
    badge: &'static str,
    status: &'static str,
    name: &'a str,
    ms: String,
    line: String,
    sections: Vec<SectionView<'a>>,
}

/// The whole page: `templates/html_report/page.html`, which includes the card template
/// once per case. The style sheet and the script are inserted as they are, never parsed as
/// template text.
#[derive(askama::Template)]
#[template(path = "html_report/page.html")]
struct Page<'a> {
    tally: &'a Tally,
    seconds: String,
    slowest: String,
    style: &'static str,
    script: &'static str,
    cards: Vec<CardView<'a>>,
}

/// One card alone, from the template the page includes.
#[cfg(test)]
#[derive(askama::Template)]
#[template(path = "html_report/card.html")]
struct CardPage<'a> {
    card: CardView<'a>,
}

const STYLE: &str = include_str!("../../templates/html_report/style.css");
const SCRIPT: &str = include_str!("../../templates/html_report/script.js");

fn values(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|x| format!("{x:.4}")).collect();
    parts.join(", ")
}

fn section_view(s: &Section) -> SectionView<'_> {
    let overlay = match (&s.expected, &s.actual) {
        (Picture::File(e, w, h), Picture::File(a, aw, ah)) if (w, h) == (aw, ah) => Some(Overlay {
            expected: e,
            actual: a,
            width: *w,
            height: *h,
        }),
        _ => None,
    };
    let worst = s
        .worst
        .iter()
        .map(|p| WorstRow {
            x: p.x,
            y: p.y,
            expected: values(&p.expected),
            actual: values(&p.actual),
            error: if p.error.is_infinite() {
                "surface in one only".to_string()
            } else {
                format!("{:.4e}", p.error)
            },
        })
        .collect();
    SectionView {
        name: &s.name,
        status: s.status,
        badge: badge_class(s.status),
        figures: [
            Figure {
                title: "expected",
                picture: &s.expected,
            },
            Figure {
                title: "actual",
                picture: &s.actual,
            },
            Figure {
                title: "diff",
                picture: &s.diff,
            },
        ],
        overlay,
        failures: &s.failures,
        metrics: &s.metrics,
        worst,
        identical: matches!(s.diff, Picture::File(..)),
    }
}

fn badge_class(status: &str) -> &'static str {
    match status {
        "pass" => "pass",
        "blessed" => "new",
        _ => "fail",
    }
}

fn card_view<'a>(case: &'a Case, sections: &'a [Section]) -> CardView<'a> {
    let status = case.status();
    CardView {
        id: file_safe(&case.name),
        state: if case.passed() { "ok" } else { "failing" },
        badge: badge_class(status),
        status,
        name: &case.name,
        ms: format!("{:.1}", case.ms),
        line: case.line(),
        sections: sections.iter().map(section_view).collect(),
    }
}

/// The card of `case` alone, as the page shows it.
#[cfg(test)]
fn card(case: &Case, sections: &[Section]) -> String {
    use askama::Template as _;
    CardPage {
        card: card_view(case, sections),
    }
    .render()
    .expect("invariant: the card template writes only to a String")
}

fn page(t: &Tally, cards: Vec<CardView<'_>>) -> Result<String> {
    use askama::Template as _;
    Page {
        tally: t,
        seconds: format!("{:.2}", t.ms / 1e3),
        slowest: format!("{:.1}", t.slowest_ms),
        style: STYLE,
        script: SCRIPT,
        cards,
    }
    .render()
    .map_err(|e| Error::Usage(format!("the HTML report's template: {e}")))
}

/// `s` for a Markdown table cell: `|` escaped, HTML's `<`, `>` and `&` as entities, line
/// breaks as spaces.
fn md_cell(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('|', "\\|")
        .replace(['\r', '\n'], " ")
}

/// The metric a summary row shows for `c`: the first failure (colour's, else the first
/// failing layer's), the error, or colour's `max_abs` and PSNR.
fn key_metric(c: &Case) -> String {
    if let Some(e) = &c.error {
        return e.clone();
    }
    let layer_failure = || {
        c.layers
            .iter()
            .find(|l| !l.passed())
            .map(|l| match &l.outcome {
                LayerOutcome::Fail { failures, .. } => {
                    format!("{}: {}", l.layer.name(), failures.join("; "))
                }
                _ => format!("{}: golden missing", l.layer.name()),
            })
    };
    match &c.outcome {
        Some(Outcome::Fail(v, _)) => v.failures.join("; "),
        Some(Outcome::Missing) => "golden missing".into(),
        Some(Outcome::Blessed(None)) => "new golden written".into(),
        Some(Outcome::Blessed(Some(v))) => format!("golden rewritten ({})", v.failures.join("; ")),
        Some(Outcome::Pass(v)) => layer_failure().unwrap_or_else(|| {
            let psnr = v
                .measured
                .psnr_db
                .map_or("inf".into(), |p| format!("{p:.2}"));
            format!("max_abs {:.6}, psnr {psnr} dB", v.measured.max_abs)
        }),
        None => "not run".into(),
    }
}

/// The Markdown summary of `cases` for a GitHub Actions step: a one-line summary, then a
/// table of case, verdict, key metric and time, failing cases first.
pub fn step_summary(cases: &[Case]) -> String {
    let t = tally(cases);
    let mark = if t.failed + t.errors == 0 {
        "✅"
    } else {
        "❌"
    };
    let mut md = format!("### {mark} sheen test: {}\n\n", t.line());
    md += "| case | verdict | key metric | time |\n|:--|:--|:--|--:|\n";
    let mut order: Vec<&Case> = cases.iter().collect();
    order.sort_by_key(|c| c.passed());
    for c in order {
        let status = c.status();
        let verdict = if c.passed() {
            status.to_string()
        } else {
            format!("**{status}**")
        };
        let _ = writeln!(
            md,
            "| {} | {verdict} | {} | {:.1} ms |",
            md_cell(&c.name),
            md_cell(&key_metric(c)),
            c.ms
        );
    }
    md
}

/// Appends [`step_summary`] to the file `$GITHUB_STEP_SUMMARY` names, when it is set and
/// not empty, and returns that path; `None` outside GitHub Actions.
pub fn append_step_summary(cases: &[Case]) -> Result<Option<PathBuf>> {
    let Some(path) = std::env::var_os("GITHUB_STEP_SUMMARY").filter(|p| !p.is_empty()) else {
        return Ok(None);
    };
    let path = PathBuf::from(path);
    use std::io::Write as _;
    std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&path)
        .and_then(|mut f| f.write_all(step_summary(cases).as_bytes()))
        .map_err(|e| Error::io(&path, e))?;
    Ok(Some(path))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::golden::{Measured, Verdict};

    fn verdict(pass: bool, max_abs: f64) -> Verdict {
        Verdict {
            pass,
            failures: if pass {
                Vec::new()
            } else {
                vec![format!("max_abs {max_abs:.6} exceeds 0.007843 by 0.1")]
            },
            measured: Measured {
                pixels: 10,
                max_abs,
                ..Measured::default()
            },
        }
    }

    fn case(name: &str, outcome: Option<Outcome>, error: Option<&str>, ms: f64) -> Case {
        Case {
            name: name.into(),
            scene: format!("s/{name}.toml").into(),
            golden: format!("s/{name}.png").into(),
            outcome,
            layers: Vec::new(),
            error: error.map(String::from),
            ms,
            renders: Vec::new(),
        }
    }

    fn suite() -> Vec<Case> {
        vec![
            case(
                "spheres",
                Some(Outcome::Pass(verdict(true, 0.0039))),
                None,
                10.0,
            ),
            case(
                "a|b<c>",
                Some(Outcome::Fail(verdict(false, 0.5), Vec::new())),
                None,
                20.0,
            ),
            case("fresh", Some(Outcome::Blessed(None)), None, 5.0),
            case("gone", Some(Outcome::Missing), None, 1.0),
            case("broken", None, Some("scene.toml:3: bad <key>"), 2.0),
        ]
    }

    #[test]
    fn the_templates_escape_text_and_attributes() {
        assert_eq!(file_safe("a b/c<d>.x"), "a_b_c_d_.x");
        let c = card(&suite()[1], &[]);
        // Askama writes the entities by number.
        assert!(c.contains("a|b&#60;c&#62;") && !c.contains("a|b<c>"), "{c}");
        assert!(c.contains("id=\"case-a_b_c_\""), "{c}");
        let e = card(&suite()[4], &[]);
        assert!(e.contains("bad &#60;key&#62;"), "{e}");
        // A reason with quotes and an ampersand, in text, and a picture name in attributes.
        let section = Section {
            name: "color".into(),
            status: "FAIL",
            expected: Picture::None(r#"golden "x" & 'y' missing"#.into()),
            actual: Picture::File("a\"b.png".into(), 4, 3),
            diff: Picture::None("needs both images".into()),
            metrics: vec![at_most("max_abs", "0.5".into(), 0.5, Some(0.1))],
            failures: vec!["max_abs 0.5 exceeds 0.1 <by> 0.4".into()],
            worst: Vec::new(),
        };
        let c = card(&suite()[1], std::slice::from_ref(&section));
        assert!(
            c.contains("golden &#34;x&#34; &#38; &#39;y&#39; missing"),
            "{c}"
        );
        assert!(c.contains(r#"src="a&#34;b.png""#), "{c}");
        assert!(c.contains("0.5 exceeds 0.1 &#60;by&#62; 0.4"), "{c}");
        assert!(c.contains(r#"<td class="bad">FAIL</td>"#), "{c}");
        assert!(
            !c.contains("class=\"overlay\""),
            "one picture only: no slider"
        );
    }

    #[test]
    fn counts_split_passed_failed_new_and_errors() {
        let t = tally(&suite());
        assert_eq!(
            (t.total, t.passed, t.failed, t.new, t.errors),
            (5, 2, 2, 2, 1),
            "{t:?}"
        );
        assert_eq!(t.ms, 38.0);
        assert_eq!(t.slowest_ms, 20.0);
        assert_eq!(
            t.line(),
            "5 cases: 2 passed, 2 failed, 2 new, 1 errors in 0.04 s"
        );
    }

    #[test]
    fn the_markdown_table_leads_with_the_summary_and_failures() {
        let md = step_summary(&suite());
        let lines: Vec<&str> = md.lines().collect();
        assert_eq!(
            lines[0],
            "### ❌ sheen test: 5 cases: 2 passed, 2 failed, 2 new, 1 errors in 0.04 s"
        );
        assert_eq!(lines[2], "| case | verdict | key metric | time |");
        assert_eq!(lines.len(), 4 + 5, "{md}");
        // Failing cases first, each cell escaped so the table keeps its columns.
        assert_eq!(
            lines[4],
            "| a\\|b&lt;c&gt; | **FAIL** | max_abs 0.500000 exceeds 0.007843 by 0.1 | 20.0 ms |"
        );
        assert!(
            lines[5].starts_with("| gone | **FAIL** | golden missing |"),
            "{md}"
        );
        assert!(
            lines[6].contains("| **ERROR** | scene.toml:3: bad &lt;key&gt; |"),
            "{md}"
        );
        assert_eq!(
            lines[7],
            "| spheres | pass | max_abs 0.003900, psnr inf dB | 10.0 ms |"
        );
        assert!(lines[8].starts_with("| fresh | blessed | new golden written |"));
        let ok = step_summary(&suite()[..1]);
        assert!(
            ok.starts_with("### ✅ sheen test: 1 cases: 1 passed"),
            "{ok}"
        );
    }

    #[test]
    fn worst_pixels_are_the_largest_differences_with_their_coordinates() {
        let mut px = [0.5f32, 0.5, 0.5, 1.0].repeat(12);
        let e = Image::from_f32(4, 3, px.clone(), Encoding::Linear);
        px[(4 + 2) * 4] = 0.9; // (2, 1): 0.4
        px[(2 * 4 + 3) * 4 + 1] = 0.3; // (3, 2): 0.2
        px[1] = 0.6; // (0, 0): 0.1
        let a = Image::from_f32(4, 3, px, Encoding::Linear);
        let w = worst_pixels(&a, &e, 2);
        assert_eq!(w.len(), 2);
        assert_eq!((w[0].x, w[0].y), (2, 1));
        assert!((w[0].error - 0.4).abs() < 1e-6 && (w[0].actual[0] - 0.9).abs() < 1e-6);
        assert_eq!((w[1].x, w[1].y), (3, 2));
        assert_eq!(
            worst_pixels(&a, &e, 5).len(),
            3,
            "identical pixels are left out"
        );
        let ids = |v: Vec<u32>| LayerImage {
            layer: Layer::ObjectId,
            width: 3,
            height: 1,
            data: LayerData::U32(v),
        };
        let w = worst_layer_pixels(&ids(vec![1, 2, 0]), &ids(vec![1, 1, 0]), 5);
        assert_eq!(w.len(), 1);
        assert_eq!(
            (w[0].x, w[0].error, w[0].actual.clone()),
            (1, 1.0, vec![2.0])
        );
        let depth = |v: Vec<f32>| LayerImage {
            layer: Layer::Depth,
            width: 3,
            height: 1,
            data: LayerData::F32(v),
        };
        let w = worst_layer_pixels(
            &depth(vec![2.0, f32::INFINITY, 3.5]),
            &depth(vec![2.0, 1.0, 3.0]),
            5,
        );
        assert_eq!((w[0].x, w[0].error), (1, f64::INFINITY));
        assert_eq!((w[1].x, w[1].error), (2, 0.5));
    }
}
