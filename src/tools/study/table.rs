//! The results of a study as data: one row per point, the Pareto front, the summary, CSV.

use super::spread::Interval;
use super::sweep::Config;
use crate::compare::Comparison;
use crate::scene::Metric;
use serde::{Deserialize, Serialize};

/// One measured point.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Row {
    /// What was rendered.
    #[serde(flatten)]
    pub config: Config,
    /// Triangles drawn.
    pub triangles: usize,
    /// Median GPU time per frame from timestamp queries (`None` without timestamps).
    pub gpu_ms: Option<f64>,
    /// The GPU time's median with its interval (see [`super::spread`]).
    pub gpu_interval: Option<Interval>,
    /// Median wall time of the draw submission (GPU work included).
    pub wall_ms: f64,
    /// The wall time's median with its interval.
    pub wall_interval: Interval,
    /// Median pipeline-build time per frame, reported apart from the frame.
    pub pipelines_ms: f64,
    /// Median upload time per frame.
    pub upload_ms: f64,
    /// Error against the ground truth.
    pub error: Comparison,
    /// On the Pareto front of the study's metric against time, dominance judged beyond the
    /// cost intervals (see [`mark_pareto`]).
    pub pareto: bool,
    /// The point's image, relative to the study folder.
    pub image: String,
}

impl Row {
    /// The cost axis: GPU time, or wall time where the queue has no timestamps.
    pub fn cost_ms(&self) -> f64 {
        self.gpu_ms.unwrap_or(self.wall_ms)
    }
    /// The cost's median and interval.
    pub fn cost(&self) -> Interval {
        self.gpu_interval.unwrap_or(self.wall_interval)
    }
    /// RMSE over all pixels.
    pub fn rmse(&self) -> f64 {
        self.error.all.rmse
    }
}

/// The value of `metric` for a comparison (PSNR of identical images: infinity).
pub fn metric_value(metric: Metric, c: &Comparison) -> f64 {
    let psnr = |p: Option<f64>| p.unwrap_or(f64::INFINITY);
    match metric {
        Metric::Rmse => c.all.rmse,
        Metric::InteriorRmse => c.interior.rmse,
        Metric::Psnr => psnr(c.all.psnr_db),
        Metric::InteriorPsnr => psnr(c.interior.psnr_db),
        Metric::MaxAbs => c.all.max_abs,
        Metric::Flip => c.all.flip_mean,
        Metric::InteriorFlip => c.interior.flip_mean,
    }
}

/// How bad a point is in `metric`: the metric, negated where higher is better, so that
/// smaller is better for every metric.
fn badness(metric: Metric, r: &Row) -> f64 {
    let v = metric_value(metric, &r.error);
    if metric.higher_is_better() {
        -v
    } else {
        v
    }
}

/// Whether `b` dominates `a`: no worse in `metric` and clearly cheaper, or better in `metric`
/// and clearly no dearer. "Clearly" means beyond the cost intervals: `b`'s whole interval
/// lies at or below `a`'s. Errors are measured exactly (the image is the same every frame);
/// costs are not, so two points whose intervals overlap are never ordered by cost.
pub fn dominates(metric: Metric, b: &Row, a: &Row) -> bool {
    let (eb, ea) = (badness(metric, b), badness(metric, a));
    let (cb, ca) = (b.cost(), a.cost());
    eb <= ea && cb.hi <= ca.lo && (eb < ea || cb.hi < ca.lo)
}

/// The classic front of the medians: the points no other point beats in median cost and
/// error alike, ignoring the spread (what [`mark_pareto`] refines).
pub fn median_front(rows: &[Row], metric: Metric) -> Vec<bool> {
    rows.iter()
        .map(|a| {
            !rows.iter().any(|b| {
                let (eb, ea) = (badness(metric, b), badness(metric, a));
                let (cb, ca) = (b.cost_ms(), a.cost_ms());
                eb <= ea && cb <= ca && (eb < ea || cb < ca)
            })
        })
        .collect()
}

/// Marks the points no other point dominates (see [`dominates`]).
pub fn mark_pareto(rows: &mut [Row], metric: Metric) {
    let front: Vec<bool> = rows
        .iter()
        .map(|a| !rows.iter().any(|b| dominates(metric, b, a)))
        .collect();
    for (r, f) in rows.iter_mut().zip(front) {
        r.pareto = f;
    }
}

/// One line of the summary, per technique.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// The technique.
    pub shading: &'static str,
    /// The cheapest point (by median cost) reaching the target in the study's metric.
    pub cheapest_at_target: Option<String>,
    /// Its median cost in ms.
    pub cheapest_cost_ms: Option<f64>,
    /// Its cost interval.
    pub cheapest_cost: Option<Interval>,
    /// The next cheapest point of the technique reaching the target, where its cost interval
    /// overlaps the cheapest one's: the two are not told apart, and either may be cheaper.
    pub indistinguishable_from: Option<String>,
    /// The best value of the metric among points whose median cost is within the budget.
    pub best_in_budget_value: Option<f64>,
    /// The point that reaches it.
    pub best_in_budget: Option<String>,
}

/// Whether `r` reaches `target` in `metric`.
fn reaches(metric: Metric, r: &Row, target: f64) -> bool {
    let v = metric_value(metric, &r.error);
    if metric.higher_is_better() {
        v >= target
    } else {
        v <= target
    }
}

/// The summary table rows for `rows`.
pub fn summarize(rows: &[Row], metric: Metric, target: f64, budget_ms: f64) -> Vec<Summary> {
    let mut techniques: Vec<_> = rows.iter().map(|r| r.config.shading).collect();
    techniques.sort();
    techniques.dedup();
    techniques
        .into_iter()
        .map(|t| {
            let mine = || rows.iter().filter(move |r| r.config.shading == t);
            let mut reach: Vec<&Row> = mine().filter(|r| reaches(metric, r, target)).collect();
            reach.sort_by(|a, b| a.cost_ms().total_cmp(&b.cost_ms()));
            let cheapest = reach.first().copied();
            let tie = match (reach.first(), reach.get(1)) {
                (Some(a), Some(b)) if a.cost().overlaps(&b.cost()) => Some(b.config.label()),
                _ => None,
            };
            let budget = mine()
                .filter(|r| r.cost_ms() <= budget_ms)
                .min_by(|a, b| badness(metric, a).total_cmp(&badness(metric, b)));
            Summary {
                shading: t.name(),
                cheapest_at_target: cheapest.map(|r| r.config.label()),
                cheapest_cost_ms: cheapest.map(Row::cost_ms),
                cheapest_cost: cheapest.map(Row::cost),
                indistinguishable_from: tie,
                best_in_budget_value: budget.map(|r| metric_value(metric, &r.error)),
                best_in_budget: budget.map(|r| r.config.label()),
            }
        })
        .collect()
}

/// The summary as aligned text lines.
pub fn summary_text(rows: &[Summary], metric: Metric, target: f64, budget_ms: f64) -> String {
    let goal = if metric.higher_is_better() {
        format!("{} >= {target}", metric.name())
    } else {
        format!("{} <= {target:.3e}", metric.name())
    };
    let mut s = format!(
        "{:<8} {:<30} {:>22}   {:<30} {:>10}\n",
        "shading",
        format!("cheapest at {goal}"),
        "ms (interval)",
        format!("best within {budget_ms} ms"),
        metric.name()
    );
    let mut ties = String::new();
    for r in rows {
        let cost = r.cheapest_cost.map_or("-".into(), |c| {
            format!("{:.3} ({:.3}-{:.3})", c.median, c.lo, c.hi)
        });
        s += &format!(
            "{:<8} {:<30} {:>22}   {:<30} {:>10}\n",
            r.shading,
            r.cheapest_at_target.as_deref().unwrap_or("(none)"),
            cost,
            r.best_in_budget.as_deref().unwrap_or("(none)"),
            r.best_in_budget_value
                .map_or("-".into(), |e| format!("{e:.3e}")),
        );
        if let (Some(a), Some(b)) = (&r.cheapest_at_target, &r.indistinguishable_from) {
            ties += &format!(
                "{}: {a} is not distinguishable in cost from {b} (their intervals overlap)\n",
                r.shading
            );
        }
    }
    s + &ties
}

/// The rows as CSV, one header line.
pub fn csv(rows: &[Row]) -> String {
    let opt = |v: Option<f64>| v.map_or(String::new(), |x| format!("{x}"));
    let mut s = String::from(
        "shading,subdivisions,samples,msaa,filter,shadow_resolution,shadow_filter,triangles,gpu_ms,gpu_ms_lo,gpu_ms_hi,wall_ms,\
         wall_ms_lo,wall_ms_hi,interval_coverage,pipelines_ms,upload_ms,\
         rmse,psnr_db,max_abs,mean_abs,flip,interior_rmse,interior_psnr_db,interior_max_abs,\
         interior_mean_abs,interior_flip,coverage_mismatch,coverage_mismatch_interior,pareto,image\n",
    );
    for r in rows {
        let (a, i) = (&r.error.all, &r.error.interior);
        s += &format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
            r.config.shading.name(),
            r.config.subdivisions,
            r.config.samples.map_or(String::new(), |n| n.to_string()),
            r.config.msaa,
            r.config.filter.map_or("", |f| f.name()),
            r.config
                .shadow_resolution
                .map_or(String::new(), |n| n.to_string()),
            r.config.shadow_filter.map_or("", |f| f.name()),
            r.triangles,
            opt(r.gpu_ms),
            opt(r.gpu_interval.map(|i| i.lo)),
            opt(r.gpu_interval.map(|i| i.hi)),
            r.wall_ms,
            r.wall_interval.lo,
            r.wall_interval.hi,
            r.cost().coverage,
            r.pipelines_ms,
            r.upload_ms,
            a.rmse,
            opt(a.psnr_db),
            a.max_abs,
            a.mean_abs,
            a.flip_mean,
            i.rmse,
            opt(i.psnr_db),
            i.max_abs,
            i.mean_abs,
            i.flip_mean,
            r.error.coverage_mismatch,
            r.error.coverage_mismatch_interior,
            r.pareto,
            r.image
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compare::Stats;
    use crate::scene::Shading;

    /// A point of `shading` costing `cost` ms, give or take `spread`, with this RMSE.
    fn row(shading: Shading, cost: f64, spread: f64, rmse: f64) -> Row {
        let stats = Stats {
            rmse,
            psnr_db: Some(-20.0 * rmse.log10()),
            ..Stats::default()
        };
        let interval = Interval {
            median: cost,
            lo: cost - spread,
            hi: cost + spread,
            coverage: 0.96,
        };
        Row {
            config: Config {
                shading,
                subdivisions: (cost * 10.0) as u32,
                samples: None,
                msaa: 1,
                filter: None,
                shadow_resolution: None,
                shadow_filter: None,
            },
            triangles: 0,
            gpu_ms: Some(cost),
            gpu_interval: Some(interval),
            wall_ms: cost,
            wall_interval: interval,
            pipelines_ms: 0.0,
            upload_ms: 0.0,
            error: Comparison {
                all: stats,
                interior: stats,
                coverage_mismatch: 0,
                coverage_mismatch_interior: 0,
            },
            pareto: false,
            image: String::new(),
        }
    }

    #[test]
    fn pareto_and_summary_with_exact_costs() {
        let mut rows = vec![
            row(Shading::Flat, 1.0, 0.0, 0.1),
            row(Shading::Flat, 2.0, 0.0, 0.2),
            row(Shading::Phong, 3.0, 0.0, 0.001),
            row(Shading::Phong, 1.5, 0.0, 0.05),
        ];
        mark_pareto(&mut rows, Metric::Rmse);
        assert_eq!(
            rows.iter().map(|r| r.pareto).collect::<Vec<_>>(),
            [true, false, true, true]
        );
        let target = Metric::Rmse.default_target(40.0);
        assert!((target - 0.01).abs() < 1e-15);
        let s = summarize(&rows, Metric::Rmse, target, 2.0);
        assert_eq!(s[0].shading, "flat");
        assert!(s[0].cheapest_at_target.is_none());
        assert_eq!(s[1].cheapest_cost_ms, Some(3.0));
        assert_eq!(s[1].best_in_budget_value, Some(0.05));
        assert_eq!(csv(&rows).lines().count(), 5);
        // The same through PSNR, where higher is better: the same front.
        let mut by_psnr = rows.clone();
        mark_pareto(&mut by_psnr, Metric::Psnr);
        assert!(by_psnr.iter().zip(&rows).all(|(a, b)| a.pareto == b.pareto));
        let s = summarize(&rows, Metric::Psnr, 40.0, 2.0);
        assert_eq!(s[1].cheapest_cost_ms, Some(3.0));
    }

    #[test]
    fn a_point_is_dominated_only_beyond_the_interval() {
        // B is more accurate and its median cheaper, but the cost intervals overlap: A stays
        // on the front, as neither can be said to be cheaper.
        let a = row(Shading::Flat, 2.0, 0.3, 0.1);
        let b = row(Shading::Phong, 1.8, 0.3, 0.05);
        assert!(!dominates(Metric::Rmse, &b, &a));
        // B more accurate, and clearly dearer: A stays too (it is the cheap one).
        let b = row(Shading::Phong, 3.0, 0.3, 0.05);
        assert!(!dominates(Metric::Rmse, &b, &a));
        // B more accurate and clearly cheaper: A goes.
        let b = row(Shading::Phong, 1.0, 0.3, 0.05);
        assert!(dominates(Metric::Rmse, &b, &a));
        // Equal error and clearly cheaper dominates; equal error, overlapping cost does not.
        let b = row(Shading::Phong, 1.0, 0.3, 0.1);
        assert!(dominates(Metric::Rmse, &b, &a));
        let b = row(Shading::Phong, 1.8, 0.3, 0.1);
        assert!(!dominates(Metric::Rmse, &b, &a) && !dominates(Metric::Rmse, &a, &b));
        // No point dominates itself.
        assert!(!dominates(Metric::Rmse, &a, &a));
    }

    #[test]
    fn the_summary_says_when_the_cheapest_is_not_told_apart_from_the_next() {
        let rows = vec![
            row(Shading::Phong, 1.0, 0.2, 0.001),
            row(Shading::Phong, 1.3, 0.2, 0.002),
            row(Shading::Phong, 5.0, 0.2, 0.0001),
            row(Shading::Flat, 1.0, 0.1, 0.001),
            row(Shading::Flat, 1.5, 0.1, 0.002),
        ];
        let s = summarize(&rows, Metric::Rmse, 0.01, 10.0);
        let flat = &s[0];
        let phong = &s[1];
        assert_eq!(
            flat.indistinguishable_from, None,
            "1.0±0.1 and 1.5±0.1 are apart"
        );
        assert_eq!(
            phong.indistinguishable_from.as_deref(),
            Some(rows[1].config.label().as_str())
        );
        let text = summary_text(&s, Metric::Rmse, 0.01, 10.0);
        assert!(text.contains("not distinguishable"), "{text}");
    }
}
