//! `sheen render --target METRIC=VALUE`: the settings that meet a stated error at the least
//! predicted cost, for this scene on this device.
//!
//! 1. **Calibrate.** A small sweep (every technique; subdivisions 8 to 128 by doubling for
//!    built-in shapes, so that the error's floor shows; distributed-light samples 1, 4, 16 where the scene has rect or tube lights;
//!    MSAA 1 and the largest supported up to 4) is rendered on the user's device and compared
//!    with a reference: the analytic ground truth (4 x 4 supersampled) where the scene is made
//!    of built-in shapes, else a converged render (Phong, 1024 samples per distributed light,
//!    the largest MSAA up to 8). Each point is timed over 6 frames (the median with its 96.9%
//!    interval, see [`crate::study::spread`]). The calibration is cached per scene, size,
//!    metric, device and definition of the interior
//!    ([`crate::compare::INTERIOR_DEFINITION`]), like the pipeline cache.
//! 2. **Fit.** Per technique and MSAA, error as power laws in subdivisions and samples,
//!    `e = c + a·s^(−p) + b·n^(−q)` (least squares on relative error, exponents by grid
//!    search); PSNRs are modelled as the RMSE they stand for. Per technique, time as a
//!    non-negative linear model in triangles, triangles × light samples, pixels × MSAA and
//!    pixels × light samples. Each model's spread is its residuals' (2 × their RMS, as a
//!    factor), which gives the prediction intervals the report states.
//! 3. **Choose.** Over techniques, subdivisions 4 … 4096, samples 1 … 65536 and the supported
//!    MSAA counts, the setting of least predicted time whose predicted error, at the pessimistic
//!    end of its interval, meets the target. Then render it; where the ground truth exists the
//!    achieved error is measured, and a miss adds the rendered point to the calibration, refits
//!    and chooses again (at most four rounds), so a stated target is met, not only predicted.
//!    A target no setting within the limits is predicted to meet fails with one line naming
//!    the best reachable value.
//! 4. **Shadows.** In a scene with shadows, steps 1 to 3 run with the shadow maps at
//!    [`CALIBRATION_SHADOWS`] (so the models see the rest of the error), and the shadow
//!    settings are then chosen for the chosen setting by measurement: each rung of
//!    [`SHADOW_LADDER`] (resolutions 256 to 4096, hard and pcf) is timed over 3 frames and
//!    measured against the reference, and the cheapest whose error meets the target is
//!    rendered (docs/shadows.md). The report's choice names it.

use crate::compare::{compare, INTERIOR_DEFINITION};
use crate::image::{Format, Image};
use crate::report::Report;
use crate::scene::{fnv1a, Light, Metric, Scene, Shading};
use crate::scene::{ShadowFilter, ShadowResolution, Shadows};
use crate::study::spread::{median_interval, Interval};
use crate::study::sweep::{has_distributed, has_shadows, Config};
use crate::study::table::metric_value;
use crate::{analytic, Backend, Error, RenderOptions, Renderer, Result};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// `METRIC=VALUE`, as given to `--target`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Target {
    /// The metric.
    pub metric: Metric,
    /// The value to meet: at most this for errors, at least this for PSNRs (dB).
    pub value: f64,
}

impl Target {
    /// Parses `interior_psnr=40`, `rmse=0.003` and the like.
    pub fn parse(s: &str) -> Result<Self> {
        let bad = |why: String| Error::Usage(format!("--target {s:?}: {why}"));
        let (m, v) = s
            .split_once('=')
            .ok_or_else(|| bad("expected METRIC=VALUE, e.g. interior_psnr=40".into()))?;
        let metric = Metric::parse(m.trim()).ok_or_else(|| {
            bad(format!(
                "unknown metric {:?}; one of {}",
                m.trim(),
                Metric::ALL.map(|m| m.name()).join(", ")
            ))
        })?;
        let value: f64 = v
            .trim()
            .parse()
            .map_err(|_| bad(format!("{:?} is not a number", v.trim())))?;
        let ok = if metric.higher_is_better() {
            value.is_finite() && value > 0.0
        } else {
            value.is_finite() && value > 0.0 && value < 1.0
        };
        if !ok {
            return Err(bad(format!(
                "{value} is out of range ({})",
                if metric.higher_is_better() {
                    "a PSNR in dB above 0"
                } else {
                    "an error between 0 and 1"
                }
            )));
        }
        Ok(Target { metric, value })
    }

    /// The target as an error to stay under (PSNRs as the RMSE they stand for).
    fn as_error(&self) -> f64 {
        to_error(self.metric, self.value)
    }

    fn text(&self) -> String {
        format!("{}={}", self.metric.name(), self.value)
    }
}

/// A metric value as an error, smaller better: PSNR (dB) → `10^(−dB/20)`.
fn to_error(metric: Metric, v: f64) -> f64 {
    if metric.higher_is_better() {
        10f64.powf(-v / 20.0)
    } else {
        v
    }
}

/// An error back in the metric's unit.
fn from_error(metric: Metric, e: f64) -> f64 {
    if metric.higher_is_better() {
        -20.0 * e.max(1e-300).log10()
    } else {
        e
    }
}

/// One calibration point.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CalibrationPoint {
    /// The technique.
    pub shading: Shading,
    /// Subdivisions (built-in shapes; 0 for meshes from files).
    pub subdivisions: u32,
    /// Samples per distributed light (0 without such lights).
    pub samples: u32,
    /// MSAA.
    pub msaa: u32,
    /// Triangles drawn.
    pub triangles: usize,
    /// The metric's value against the reference.
    pub value: f64,
    /// GPU time (wall time without timestamps), median and interval, ms.
    pub cost: Interval,
}

/// `e = c + a·s^(−p) + b·n^(−q)` for one technique and MSAA count.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct ErrorModel {
    /// The technique.
    pub shading: Shading,
    /// MSAA.
    pub msaa: u32,
    /// The floor.
    pub c: f64,
    /// Tessellation term's coefficient and order.
    pub a: f64,
    /// The order in subdivisions.
    pub p: f64,
    /// The samples term's coefficient.
    pub b: f64,
    /// The order in samples.
    pub q: f64,
    /// Spread of the fit: predictions are good to this factor either way (2 × the RMS of the
    /// log residuals, as a factor; at least 1.1).
    pub spread: f64,
}

/// Time per frame, ms: a non-negative combination of the features of one technique.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct TimeModel {
    /// The technique.
    pub shading: Shading,
    /// Coefficients of 1, triangles, triangles × light samples, pixels × MSAA, pixels × light
    /// samples.
    pub k: [f64; 5],
    /// Spread factor, as for the error.
    pub spread: f64,
}

/// A calibration: its points and the models fitted to them.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Calibration {
    /// What the errors were measured against.
    pub reference: String,
    /// The metric.
    pub metric: Metric,
    /// Which pixels the interior metrics counted ([`crate::compare::INTERIOR_DEFINITION`]);
    /// empty in a file written before the definition was recorded, which is then not used.
    #[serde(default)]
    pub interior: String,
    /// The device.
    pub device: String,
    /// The points.
    pub points: Vec<CalibrationPoint>,
    /// Error models.
    pub error_models: Vec<ErrorModel>,
    /// Time models.
    pub time_models: Vec<TimeModel>,
    /// Whether it was read from the cache.
    #[serde(skip)]
    pub cached: bool,
}

/// A prediction with its interval.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct Predicted {
    /// The central value.
    pub value: f64,
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

/// What `--target` chose and how it went.
#[derive(Clone, Debug, Serialize)]
pub struct Choice {
    /// The target, as given.
    pub target: String,
    /// Its metric.
    pub metric: Metric,
    /// The chosen technique.
    pub shading: Shading,
    /// Subdivisions of every built-in shape (`null` for meshes from files).
    pub subdivisions: Option<u32>,
    /// Samples of every distributed light (`null` without such lights).
    pub samples: Option<u32>,
    /// MSAA.
    pub msaa: u32,
    /// The predicted value of the metric, in its unit.
    pub predicted: Predicted,
    /// The predicted time per frame, ms.
    pub predicted_ms: Predicted,
    /// The achieved value against the reference, where it was measured.
    pub achieved: Option<f64>,
    /// What the error is measured against.
    pub reference: String,
    /// Whether `achieved` is against the analytic ground truth (else a converged render,
    /// and then only the prediction is stated).
    pub exact_reference: bool,
    /// Rounds of choose, render, measure (more than 1 where a miss refined the models).
    pub rounds: usize,
    /// Whether the calibration came from the cache.
    pub calibration_cached: bool,
    /// The shadow maps' resolution and filter chosen (`null` without shadows).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shadows: Option<(u32, ShadowFilter)>,
}

/// The shadow maps the calibration and the model's choice are made with: fine enough that
/// the map is not most of the error the models fit.
pub const CALIBRATION_SHADOWS: (u32, ShadowFilter) = (2048, ShadowFilter::Pcf);

/// The shadow settings `--target` tries for its choice, from the cheapest.
pub const SHADOW_LADDER: [(u32, ShadowFilter); 10] = [
    (256, ShadowFilter::Hard),
    (256, ShadowFilter::Pcf),
    (512, ShadowFilter::Hard),
    (512, ShadowFilter::Pcf),
    (1024, ShadowFilter::Hard),
    (1024, ShadowFilter::Pcf),
    (2048, ShadowFilter::Hard),
    (2048, ShadowFilter::Pcf),
    (4096, ShadowFilter::Hard),
    (4096, ShadowFilter::Pcf),
];

/// `scene` with every shadow map at `resolution` texels, read with `filter`.
fn with_shadows(scene: &Scene, (resolution, filter): (u32, ShadowFilter)) -> Scene {
    let mut s = scene.clone();
    s.shadows = Some(Shadows {
        resolution: ShadowResolution::Texels(resolution),
        filter,
    });
    s
}

/// The cheapest rung of [`SHADOW_LADDER`] whose error on `scene` (the chosen setting
/// applied) meets `goal` against `truth`, by measured GPU time; the most accurate where
/// none does. Returns the rung and its measured error.
fn choose_shadows(
    gpu: &Renderer,
    scene: &Scene,
    truth: &Image,
    metric: Metric,
    goal: f64,
) -> Result<((u32, ShadowFilter), f64)> {
    let mut tried: Vec<((u32, ShadowFilter), f64, f64)> = Vec::new();
    for rung in SHADOW_LADDER {
        let sc = with_shadows(scene, rung);
        gpu.render(&sc, Format::Exr)?;
        let mut times = Vec::new();
        let mut last = None;
        for _ in 0..3 {
            let r = gpu.render(&sc, Format::Exr)?;
            times.push(r.report.timings_ms.gpu.unwrap_or(r.report.timings_ms.draw));
            last = Some(r.image);
        }
        let image = last.ok_or_else(|| Error::Usage("no frame was rendered".into()))?;
        let error = to_error(metric, metric_value(metric, &compare(&image, truth)?));
        tried.push((rung, error, median_interval(&times).median));
    }
    let best = tried
        .iter()
        .filter(|t| t.1 <= goal)
        .min_by(|a, b| a.2.total_cmp(&b.2))
        .or_else(|| tried.iter().min_by(|a, b| a.1.total_cmp(&b.1)))
        .ok_or_else(|| Error::Usage("no shadow setting was measured".into()))?;
    Ok((best.0, best.1))
}

/// The largest subdivisions and samples the choice considers.
const MAX_SUBDIVISIONS: u32 = 4096;
const MAX_SAMPLES: u32 = 65536;
/// Frames per calibration point: the fewest whose whole range is a 95% interval.
const CAL_FRAMES: usize = 6;

fn settings(scene: &Scene) -> (bool, bool) {
    let builtin = analytic::check_representable(scene).is_ok();
    (builtin, has_distributed(scene))
}

/// `scene` with a configuration applied (`subdivisions` only to built-in shapes, as the
/// study does).
fn apply(scene: &Scene, shading: Shading, s: u32, n: u32, msaa: u32) -> Scene {
    Config {
        shading,
        subdivisions: if s == 0 { 32 } else { s },
        samples: (n > 0).then_some(n),
        msaa,
        filter: None,
        shadow_resolution: None,
        shadow_filter: None,
    }
    .apply(scene)
}

/// Total light samples of `scene` (point and directional count one each).
fn light_samples(scene: &Scene) -> f64 {
    scene
        .lights
        .iter()
        .map(|l| match l {
            Light::Rect { samples, .. } | Light::Tube { samples, .. } => f64::from(*samples),
            _ => 1.0,
        })
        .sum()
}

fn features(scene: &Scene, triangles: usize, msaa: u32) -> [f64; 5] {
    let t = triangles as f64;
    let px = f64::from(scene.output.width) * f64::from(scene.output.height);
    let l = light_samples(scene);
    [1.0, t, t * l, px * f64::from(msaa), px * l]
}

fn cache_path(scene: &Scene, metric: Metric, device: &str) -> Option<PathBuf> {
    let mut s = scene.clone();
    s.test = None;
    s.study = None;
    s.animation = None;
    let mut h = s.content_hash();
    h = fnv1a(metric.name().as_bytes(), h);
    h = fnv1a(device.as_bytes(), h);
    h = fnv1a(env!("CARGO_PKG_VERSION").as_bytes(), h);
    h = fnv1a(INTERIOR_DEFINITION.as_bytes(), h);
    crate::gpu::cache_dir().map(|d| d.join(format!("calibration-{h:016x}.json")))
}

/// The reference image and its name.
fn reference(scene: &Scene, gpu: &Renderer, msaa_max: u32) -> Result<(Image, String, bool)> {
    let (builtin, distributed) = settings(scene);
    if builtin {
        let truth = Renderer::new(&RenderOptions {
            backend: Backend::Analytic,
            supersample: 4,
            ..RenderOptions::default()
        })?
        .render(scene, Format::Exr)?
        .image;
        return Ok((
            truth,
            "analytic ground truth, 4x4 samples per pixel".into(),
            true,
        ));
    }
    let n = if distributed { 1024 } else { 0 };
    let s = apply(scene, Shading::Phong, 0, n, msaa_max);
    let image = gpu.render(&s, Format::Exr)?.image;
    let what = if distributed {
        format!("converged render: phong, 1024 samples per distributed light, msaa {msaa_max}")
    } else {
        format!("converged render: phong, msaa {msaa_max}")
    };
    Ok((image, what, false))
}

/// Renders one configuration `frames` times; its metric value and cost.
fn measure(
    gpu: &Renderer,
    scene: &Scene,
    truth: &Image,
    metric: Metric,
    (shading, s, n, msaa): (Shading, u32, u32, u32),
    frames: usize,
) -> Result<(CalibrationPoint, Image)> {
    let sc = apply(scene, shading, s, n, msaa);
    // One untimed frame first: the driver compiles a new pipeline's variant on its first
    // draw, a cost the frames that follow do not pay.
    gpu.render(&sc, Format::Exr)?;
    let mut times = Vec::new();
    let mut last = None;
    let mut triangles = 0;
    for _ in 0..frames.max(1) {
        let r = gpu.render(&sc, Format::Exr)?;
        times.push(r.report.timings_ms.gpu.unwrap_or(r.report.timings_ms.draw));
        triangles = r.report.triangles;
        last = Some(r.image);
    }
    let image = last.ok_or_else(|| Error::Usage("no frame was rendered".into()))?;
    let value = metric_value(metric, &compare(&image, truth)?);
    Ok((
        CalibrationPoint {
            shading,
            subdivisions: s,
            samples: n,
            msaa,
            triangles,
            value,
            cost: median_interval(&times),
        },
        image,
    ))
}

/// Solves the small normal equations `A x = y` (least squares) for non-negative `x`, by
/// dropping negative coefficients and solving again (an active-set NNLS for a handful of
/// unknowns). `rows` are (features, target, weight).
fn nnls(rows: &[(Vec<f64>, f64, f64)], n: usize) -> Vec<f64> {
    let mut active: Vec<bool> = vec![true; n];
    loop {
        let idx: Vec<usize> = (0..n).filter(|&i| active[i]).collect();
        let m = idx.len();
        let mut ata = vec![vec![0.0; m]; m];
        let mut aty = vec![0.0; m];
        for (f, y, w) in rows {
            for (i, &ii) in idx.iter().enumerate() {
                aty[i] += w * f[ii] * y;
                for (j, &jj) in idx.iter().enumerate() {
                    ata[i][j] += w * f[ii] * f[jj];
                }
            }
        }
        // Tikhonov regularisation relative to the diagonal keeps collinear features solvable.
        for (i, row) in ata.iter_mut().enumerate() {
            row[i] += 1e-9 * row[i].abs().max(1e-300);
        }
        let sol = solve(ata, aty);
        let mut x = vec![0.0; n];
        let mut negative = false;
        for (i, &ii) in idx.iter().enumerate() {
            if !(sol[i].is_finite() && sol[i] >= 0.0) {
                active[ii] = false;
                negative = true;
            } else {
                x[ii] = sol[i];
            }
        }
        if !negative || active.iter().all(|a| !a) {
            return x;
        }
    }
}

/// Gaussian elimination with partial pivoting; zeros where singular.
fn solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Vec<f64> {
    let n = b.len();
    for c in 0..n {
        let Some(p) = (c..n).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs())) else {
            break;
        };
        if a[p][c].abs() < 1e-300 {
            continue;
        }
        a.swap(c, p);
        b.swap(c, p);
        let pivot = a[c].clone();
        let bc = b[c];
        for (r, row) in a.iter_mut().enumerate() {
            if r != c {
                let f = row[c] / pivot[c];
                for (x, p) in row.iter_mut().zip(&pivot).skip(c) {
                    *x -= f * p;
                }
                b[r] -= f * bc;
            }
        }
    }
    (0..n)
        .map(|i| {
            if a[i][i].abs() < 1e-300 {
                0.0
            } else {
                b[i] / a[i][i]
            }
        })
        .collect()
}

fn spread_of(log_residuals: &[f64]) -> f64 {
    if log_residuals.is_empty() {
        return 2.0;
    }
    let rms =
        (log_residuals.iter().map(|r| r * r).sum::<f64>() / log_residuals.len() as f64).sqrt();
    (2.0 * rms).exp().max(1.1)
}

impl ErrorModel {
    /// The model's error at `s` subdivisions (0: no tessellation axis) and `n` samples (0: no
    /// samples axis).
    pub fn error(&self, s: u32, n: u32) -> f64 {
        let ts = if s > 0 {
            self.a * f64::from(s).powf(-self.p)
        } else {
            0.0
        };
        let tn = if n > 0 {
            self.b * f64::from(n).powf(-self.q)
        } else {
            0.0
        };
        self.c + ts + tn
    }

    /// Fits one technique and MSAA count's points (errors, smaller better).
    fn fit(shading: Shading, msaa: u32, pts: &[(u32, u32, f64)]) -> Self {
        let has_s = pts.iter().any(|p| p.0 > 0);
        let has_n = pts.iter().any(|p| p.1 > 0);
        let mut best = (f64::INFINITY, [0.0; 3], 0.0, 0.0);
        let ps: Vec<f64> = if has_s {
            (1..=80).map(|i| f64::from(i) * 0.05).collect()
        } else {
            vec![0.0]
        };
        let qs: Vec<f64> = if has_n {
            (1..=60).map(|i| f64::from(i) * 0.05).collect()
        } else {
            vec![0.0]
        };
        for &p in &ps {
            for &q in &qs {
                // Relative least squares: weight 1/e², so every decade counts alike.
                let rows: Vec<(Vec<f64>, f64, f64)> = pts
                    .iter()
                    .map(|&(s, n, e)| {
                        let fs = if has_s {
                            f64::from(s.max(1)).powf(-p)
                        } else {
                            0.0
                        };
                        let fn_ = if has_n {
                            f64::from(n.max(1)).powf(-q)
                        } else {
                            0.0
                        };
                        (vec![1.0, fs, fn_], e, 1.0 / (e * e).max(1e-300))
                    })
                    .collect();
                let x = nnls(&rows, 3);
                let cost: f64 = pts
                    .iter()
                    .map(|&(s, n, e)| {
                        let m = ErrorModel {
                            shading,
                            msaa,
                            c: x[0],
                            a: x[1],
                            p,
                            b: x[2],
                            q,
                            spread: 1.0,
                        };
                        let pred = m.error(
                            if has_s { s.max(1) } else { 0 },
                            if has_n { n.max(1) } else { 0 },
                        );
                        (pred.max(1e-300) / e.max(1e-300)).ln().powi(2)
                    })
                    .sum();
                if cost < best.0 {
                    best = (cost, [x[0], x[1], x[2]], p, q);
                }
            }
        }
        let (_, x, p, q) = best;
        let mut m = ErrorModel {
            shading,
            msaa,
            c: x[0],
            a: x[1],
            p,
            b: x[2],
            q,
            spread: 1.0,
        };
        let res: Vec<f64> = pts
            .iter()
            .map(|&(s, n, e)| (m.error(s, n).max(1e-300) / e.max(1e-300)).ln())
            .collect();
        m.spread = spread_of(&res);
        m
    }
}

impl TimeModel {
    /// Predicted ms for these features.
    pub fn time(&self, f: &[f64; 5]) -> f64 {
        self.k
            .iter()
            .zip(f)
            .map(|(k, f)| k * f)
            .sum::<f64>()
            .max(1e-6)
    }

    fn fit(shading: Shading, pts: &[([f64; 5], f64)]) -> Self {
        let rows: Vec<(Vec<f64>, f64, f64)> = pts
            .iter()
            .map(|(f, t)| (f.to_vec(), *t, 1.0 / (t * t).max(1e-12)))
            .collect();
        let x = nnls(&rows, 5);
        let mut m = TimeModel {
            shading,
            k: [x[0], x[1], x[2], x[3], x[4]],
            spread: 1.0,
        };
        let res: Vec<f64> = pts
            .iter()
            .map(|(f, t)| (m.time(f) / t.max(1e-6)).ln())
            .collect();
        m.spread = spread_of(&res);
        m
    }
}

impl Calibration {
    /// Fits the models to the points.
    fn fit(&mut self, scene: &Scene) {
        let metric = self.metric;
        let mut keys: Vec<(Shading, u32)> =
            self.points.iter().map(|p| (p.shading, p.msaa)).collect();
        keys.sort();
        keys.dedup();
        self.error_models = keys
            .iter()
            .map(|&(t, m)| {
                let pts: Vec<(u32, u32, f64)> = self
                    .points
                    .iter()
                    .filter(|p| p.shading == t && p.msaa == m)
                    .map(|p| (p.subdivisions, p.samples, to_error(metric, p.value)))
                    .collect();
                ErrorModel::fit(t, m, &pts)
            })
            .collect();
        let mut techniques: Vec<Shading> = keys.iter().map(|k| k.0).collect();
        techniques.dedup();
        self.time_models = techniques
            .into_iter()
            .map(|t| {
                let pts: Vec<([f64; 5], f64)> = self
                    .points
                    .iter()
                    .filter(|p| p.shading == t)
                    .map(|p| {
                        let s = apply(scene, t, p.subdivisions, p.samples, p.msaa);
                        (features(&s, p.triangles, p.msaa), p.cost.median)
                    })
                    .collect();
                TimeModel::fit(t, &pts)
            })
            .collect();
    }

    /// The calibration points and models as text, for `--explain`.
    pub fn text(&self) -> String {
        let mut s = format!(
            "calibration ({}; {} points on {}, reference: {}):\n",
            if self.cached {
                "from the cache"
            } else {
                "measured now"
            },
            self.points.len(),
            self.device,
            self.reference
        );
        for p in &self.points {
            s += &format!(
                "  {:<8} s {:>4} n {:>5} msaa {}  {} {:.4e}  {:.3} ms ({:.3}-{:.3})\n",
                p.shading.name(),
                p.subdivisions,
                p.samples,
                p.msaa,
                self.metric.name(),
                p.value,
                p.cost.median,
                p.cost.lo,
                p.cost.hi
            );
        }
        s += "error models (e = c + a s^-p + b n^-q; PSNRs as the RMSE they stand for):\n";
        for m in &self.error_models {
            s += &format!(
                "  {:<8} msaa {}: c {:.3e} a {:.3e} p {:.2} b {:.3e} q {:.2} (within x{:.2})\n",
                m.shading.name(),
                m.msaa,
                m.c,
                m.a,
                m.p,
                m.b,
                m.q,
                m.spread
            );
        }
        s += "time models (ms = k0 + k1 tris + k2 tris*L + k3 px*msaa + k4 px*L):\n";
        for m in &self.time_models {
            s += &format!(
                "  {:<8} k {:.3e} {:.3e} {:.3e} {:.3e} {:.3e} (within x{:.2})\n",
                m.shading.name(),
                m.k[0],
                m.k[1],
                m.k[2],
                m.k[3],
                m.k[4],
                m.spread
            );
        }
        s
    }
}

/// A candidate setting with its predictions.
struct Candidate {
    shading: Shading,
    s: u32,
    n: u32,
    msaa: u32,
    error: f64,
    error_hi: f64,
    spread: f64,
    ms: f64,
    ms_spread: f64,
}

/// Triangles of `scene` at `s` subdivisions, from a calibration point's count: every
/// built-in shape's triangle count grows as s² (within a few percent for s ≥ 4).
fn triangles_at(cal: &Calibration, shading: Shading, s: u32) -> usize {
    let Some(p) = cal
        .points
        .iter()
        .filter(|p| p.shading == shading && p.subdivisions > 0)
        .max_by_key(|p| p.subdivisions)
        .or_else(|| cal.points.iter().find(|p| p.shading == shading))
    else {
        return 0;
    };
    if p.subdivisions == 0 || s == 0 {
        return p.triangles;
    }
    let r = f64::from(s) / f64::from(p.subdivisions);
    (p.triangles as f64 * r * r).round() as usize
}

fn candidates(
    cal: &Calibration,
    scene: &Scene,
    msaa: &[u32],
    exclude: &[(Shading, u32, u32, u32)],
) -> Vec<Candidate> {
    let (builtin, distributed) = settings(scene);
    let ss: Vec<u32> = if builtin {
        (2..=12).map(|k| 1u32 << k).collect()
    } else {
        vec![0]
    };
    let ns: Vec<u32> = if distributed {
        (0..=16).map(|k| 1u32 << k).collect()
    } else {
        vec![0]
    };
    let mut out = Vec::new();
    for em in &cal.error_models {
        if !msaa.contains(&em.msaa) {
            continue;
        }
        let Some(tm) = cal.time_models.iter().find(|t| t.shading == em.shading) else {
            continue;
        };
        for &s in &ss {
            for &n in &ns {
                if exclude.contains(&(em.shading, s, n, em.msaa)) {
                    continue;
                }
                // A measured point's error is known, not predicted.
                let measured = cal.points.iter().find(|p| {
                    (p.shading, p.subdivisions, p.samples, p.msaa) == (em.shading, s, n, em.msaa)
                });
                let (e, spread) = match measured {
                    Some(p) => (to_error(cal.metric, p.value), 1.0),
                    None => (em.error(s, n), em.spread),
                };
                let sc = apply(scene, em.shading, s, n, em.msaa);
                let tris = triangles_at(cal, em.shading, s);
                let ms = tm.time(&features(&sc, tris, em.msaa));
                out.push(Candidate {
                    shading: em.shading,
                    s,
                    n,
                    msaa: em.msaa,
                    error: e,
                    error_hi: e * spread,
                    spread,
                    ms,
                    ms_spread: tm.spread,
                });
            }
        }
    }
    out
}

/// Renders `scene` meeting `target` at the least predicted cost. Returns the render (its
/// report with the choice), or an error naming the best reachable value.
pub fn render(
    renderer: &Renderer,
    scene: &Scene,
    target: Target,
    format: Format,
) -> Result<(crate::Rendered, Choice, Calibration)> {
    let gpu = renderer.gpu().ok_or_else(|| {
        Error::Usage("--target chooses GPU settings: use it with --backend gpu".into())
    })?;
    if renderer.options().shading.is_some() {
        return Err(Error::Usage(
            "--target chooses the technique itself: leave out --shading".into(),
        ));
    }
    // The size overrides apply to the calibration and its cache key as to the render.
    let mut scene = scene.clone();
    if let Some(w) = renderer.options().width {
        scene.output.width = w;
    }
    if let Some(h) = renderer.options().height {
        scene.output.height = h;
    }
    scene.validate()?;
    // With shadows, everything up to the shadow settings is chosen with fine maps.
    let shadowed = has_shadows(&scene);
    let original = scene.clone();
    if shadowed {
        scene = with_shadows(&scene, CALIBRATION_SHADOWS);
    }
    let scene = &scene;
    let supported: Vec<u32> = gpu
        .supported_msaa()
        .into_iter()
        .filter(|m| *m <= 8)
        .collect();
    let m_cal = supported
        .iter()
        .copied()
        .filter(|m| *m <= 4)
        .max()
        .unwrap_or(1);
    let msaa_cal: Vec<u32> = if m_cal > 1 { vec![1, m_cal] } else { vec![1] };
    let msaa_ref = supported.iter().copied().max().unwrap_or(1);
    let metric = target.metric;
    let (truth, reference_name, exact) = reference(scene, renderer, msaa_ref)?;
    let device = renderer.device_name();
    let path = cache_path(scene, metric, &device);
    let cached: Option<Calibration> = path
        .as_ref()
        .and_then(|p| std::fs::read(p).ok())
        .and_then(|b| serde_json::from_slice(&b).ok())
        .filter(|c: &Calibration| {
            c.metric == metric
                && c.device == device
                && c.interior == INTERIOR_DEFINITION
                && !c.points.is_empty()
        });
    let mut cal = match cached {
        Some(mut c) => {
            c.cached = true;
            c
        }
        None => {
            let (builtin, distributed) = settings(scene);
            let ss: &[u32] = if builtin { &[8, 16, 32, 64, 128] } else { &[0] };
            let ns: &[u32] = if distributed { &[1, 4, 16, 64] } else { &[0] };
            let mut points = Vec::new();
            for t in Shading::ALL {
                for &s in ss {
                    for &n in ns {
                        for &m in &msaa_cal {
                            points.push(
                                measure(renderer, scene, &truth, metric, (t, s, n, m), CAL_FRAMES)?
                                    .0,
                            );
                        }
                    }
                }
            }
            let mut c = Calibration {
                reference: reference_name.clone(),
                metric,
                interior: INTERIOR_DEFINITION.into(),
                device: device.clone(),
                points,
                error_models: Vec::new(),
                time_models: Vec::new(),
                cached: false,
            };
            c.fit(scene);
            if let Some(p) = &path {
                if let Some(dir) = p.parent() {
                    let _ = std::fs::create_dir_all(dir);
                }
                if let Ok(json) = serde_json::to_vec_pretty(&c) {
                    let _ = crate::image::write_atomic(p, &json);
                }
            }
            c
        }
    };
    let goal = target.as_error();
    let mut rounds = 0;
    let mut missed = Vec::new();
    loop {
        rounds += 1;
        let all = candidates(&cal, scene, &supported, &missed);
        let meets: Vec<&Candidate> = all.iter().filter(|c| c.error_hi <= goal).collect();
        let Some(best) = meets.into_iter().min_by(|a, b| a.ms.total_cmp(&b.ms)) else {
            let reach = all
                .iter()
                .min_by(|a, b| a.error.total_cmp(&b.error))
                .map(|c| {
                    format!(
                        "{} ({}, subdivisions {}, samples {}, msaa {})",
                        show(metric, from_error(metric, c.error)),
                        c.shading.name(),
                        c.s,
                        c.n,
                        c.msaa
                    )
                })
                .unwrap_or_else(|| "none".into());
            return Err(Error::Usage(format!(
                "--target {}: not reachable within subdivisions <= {MAX_SUBDIVISIONS}, samples <= {MAX_SAMPLES} and msaa {:?}; the best predicted {} is {reach}",
                target.text(),
                supported,
                metric.name()
            )));
        };
        let mut sc = apply(scene, best.shading, best.s, best.n, best.msaa);
        let shadows = if shadowed {
            let chosen = apply(&original, best.shading, best.s, best.n, best.msaa);
            let (rung, _) = choose_shadows(renderer, &chosen, &truth, metric, goal)?;
            sc = with_shadows(&chosen, rung);
            Some(rung)
        } else {
            None
        };
        let rendered = renderer.render(&sc, format)?;
        let achieved = if exact {
            let measured = if format == Format::Exr {
                compare(&rendered.image, &truth)?
            } else {
                // A PNG is quantised; the error is the render's, measured on its float
                // twin (the same pixels before quantisation).
                compare(&renderer.render(&sc, Format::Exr)?.image, &truth)?
            };
            Some(metric_value(metric, &measured))
        } else {
            None
        };
        let met = achieved.is_none_or(|a| to_error(metric, a) <= goal);
        if met || !exact || rounds >= MAX_ROUNDS {
            let to_metric = |e: f64| from_error(metric, e);
            let (lo_e, hi_e) = (best.error / best.spread, best.error_hi);
            let (a, b) = (to_metric(lo_e), to_metric(hi_e));
            let choice = Choice {
                target: target.text(),
                metric,
                shading: best.shading,
                subdivisions: (best.s > 0).then_some(best.s),
                samples: (best.n > 0).then_some(best.n),
                msaa: best.msaa,
                predicted: Predicted {
                    value: to_metric(best.error),
                    lo: a.min(b),
                    hi: a.max(b),
                },
                predicted_ms: Predicted {
                    value: best.ms,
                    lo: best.ms / best.ms_spread,
                    hi: best.ms * best.ms_spread,
                },
                achieved,
                reference: cal.reference.clone(),
                exact_reference: exact,
                rounds,
                calibration_cached: cal.cached,
                shadows,
            };
            if exact && !met {
                return Err(Error::Usage(format!(
                    "--target {}: not met in {MAX_ROUNDS} rounds of choosing and measuring; the last ({} subdivisions {} samples {} msaa {}) achieved {}",
                    target.text(),
                    best.shading.name(),
                    best.s,
                    best.n,
                    best.msaa,
                    show(metric, achieved.unwrap_or(f64::NAN))
                )));
            }
            return Ok((rendered, choice, cal));
        }
        // A miss: measure the chosen point properly, add it, refit, choose again.
        let (point, _) = measure(
            renderer,
            scene,
            &truth,
            metric,
            (best.shading, best.s, best.n, best.msaa),
            CAL_FRAMES,
        )?;
        missed.push((best.shading, best.s, best.n, best.msaa));
        cal.points.push(point);
        cal.fit(scene);
    }
}

/// Rounds of choose, render, measure before `--target` gives up.
const MAX_ROUNDS: usize = 6;

/// A metric value as text: dB with two decimals, errors in scientific notation.
fn show(metric: Metric, v: f64) -> String {
    if metric.higher_is_better() {
        format!("{v:.2} dB")
    } else {
        format!("{v:.3e}")
    }
}

/// The report's `target` block.
pub fn attach(report: &mut Report, choice: &Choice) {
    report.target = serde_json::to_value(choice).ok();
}

/// `scene` with the choice's settings applied, as it was rendered.
pub fn applied(scene: &Scene, c: &Choice) -> Scene {
    let s = apply(
        scene,
        c.shading,
        c.subdivisions.unwrap_or(0),
        c.samples.unwrap_or(0),
        c.msaa,
    );
    match c.shadows {
        Some(rung) => with_shadows(&s, rung),
        None => s,
    }
}

/// The line `sheen render --target` prints.
pub fn line(c: &Choice) -> String {
    let opt = |v: Option<u32>| v.map_or("-".to_string(), |v| v.to_string());
    let achieved = match c.achieved {
        Some(a) => format!("achieved {} against the {}", show(c.metric, a), c.reference),
        None => format!(
            "reference: {} (no ground truth: prediction only)",
            c.reference
        ),
    };
    let shadows = c.shadows.map_or(String::new(), |(r, f)| {
        format!(" shadow maps {r} {}", f.name())
    });
    format!(
        "sheen: --target {}: {} subdivisions {} samples {} msaa {}{shadows}; predicted {} ({} to {}), {:.3} ms ({:.3}-{:.3}); {achieved}; {} round(s), calibration {}",
        c.target,
        c.shading.name(),
        opt(c.subdivisions),
        opt(c.samples),
        c.msaa,
        show(c.metric, c.predicted.value),
        show(c.metric, c.predicted.lo),
        show(c.metric, c.predicted.hi),
        c.predicted_ms.value,
        c.predicted_ms.lo,
        c.predicted_ms.hi,
        c.rounds,
        if c.calibration_cached { "cached" } else { "measured now" }
    )
}
