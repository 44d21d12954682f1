//! The results of a study as data: one row per point, the Pareto front, the summary, CSV.

use super::sweep::Config;
use crate::compare::Comparison;
use serde::Serialize;

/// One measured point.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    /// What was rendered.
    #[serde(flatten)]
    pub config: Config,
    /// Triangles drawn.
    pub triangles: usize,
    /// Median GPU time per frame from timestamp queries (`None` without timestamps).
    pub gpu_ms: Option<f64>,
    /// Median wall time of the draw submission (GPU work included).
    pub wall_ms: f64,
    /// Median pipeline-build time per frame, reported apart from the frame.
    pub pipelines_ms: f64,
    /// Median upload time per frame.
    pub upload_ms: f64,
    /// Error against the ground truth.
    pub error: Comparison,
    /// On the Pareto front of error (RMSE) against time.
    pub pareto: bool,
    /// The point's image, relative to the study folder.
    pub image: String,
}

impl Row {
    /// The cost axis: GPU time, or wall time where the queue has no timestamps.
    pub fn cost_ms(&self) -> f64 {
        self.gpu_ms.unwrap_or(self.wall_ms)
    }
    /// The error axis: RMSE over all pixels.
    pub fn rmse(&self) -> f64 {
        self.error.all.rmse
    }
}

/// Marks the points no other point beats in both cost and error.
pub fn mark_pareto(rows: &mut [Row]) {
    let mut order: Vec<usize> = (0..rows.len()).collect();
    order.sort_by(|&a, &b| {
        rows[a]
            .cost_ms()
            .total_cmp(&rows[b].cost_ms())
            .then(rows[a].rmse().total_cmp(&rows[b].rmse()))
    });
    let mut best = f64::INFINITY;
    for i in order {
        rows[i].pareto = rows[i].rmse() < best;
        best = best.min(rows[i].rmse());
    }
}

/// One line of the summary, per technique.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// The technique.
    pub shading: &'static str,
    /// The cheapest point reaching the target PSNR (all pixels), if any.
    pub cheapest_at_target: Option<String>,
    /// Its cost in ms.
    pub cheapest_cost_ms: Option<f64>,
    /// The smallest RMSE among points within the budget, if any.
    pub best_rmse_in_budget: Option<f64>,
    /// The point that reaches it.
    pub best_in_budget: Option<String>,
}

/// The summary table rows for `rows`.
pub fn summarize(rows: &[Row], target_psnr_db: f64, budget_ms: f64) -> Vec<Summary> {
    let mut techniques: Vec<_> = rows.iter().map(|r| r.config.shading).collect();
    techniques.sort();
    techniques.dedup();
    techniques
        .into_iter()
        .map(|t| {
            let mine = || rows.iter().filter(move |r| r.config.shading == t);
            let reach = mine()
                .filter(|r| r.error.all.psnr_db.is_none_or(|p| p >= target_psnr_db))
                .min_by(|a, b| a.cost_ms().total_cmp(&b.cost_ms()));
            let budget = mine()
                .filter(|r| r.cost_ms() <= budget_ms)
                .min_by(|a, b| a.rmse().total_cmp(&b.rmse()));
            Summary {
                shading: t.name(),
                cheapest_at_target: reach.map(|r| r.config.label()),
                cheapest_cost_ms: reach.map(Row::cost_ms),
                best_rmse_in_budget: budget.map(Row::rmse),
                best_in_budget: budget.map(|r| r.config.label()),
            }
        })
        .collect()
}

/// The summary as aligned text lines.
pub fn summary_text(rows: &[Summary], target_psnr_db: f64, budget_ms: f64) -> String {
    let mut s = format!(
        "{:<8} {:<30} {:>10}   {:<30} {:>10}\n",
        "shading",
        format!("cheapest at PSNR >= {target_psnr_db} dB"),
        "ms",
        format!("best within {budget_ms} ms"),
        "rmse"
    );
    for r in rows {
        s += &format!(
            "{:<8} {:<30} {:>10}   {:<30} {:>10}\n",
            r.shading,
            r.cheapest_at_target.as_deref().unwrap_or("(none)"),
            r.cheapest_cost_ms.map_or("-".into(), |c| format!("{c:.3}")),
            r.best_in_budget.as_deref().unwrap_or("(none)"),
            r.best_rmse_in_budget
                .map_or("-".into(), |e| format!("{e:.3e}")),
        );
    }
    s
}

/// The rows as CSV, one header line.
pub fn csv(rows: &[Row]) -> String {
    let opt = |v: Option<f64>| v.map_or(String::new(), |x| format!("{x}"));
    let mut s = String::from(
        "shading,subdivisions,samples,msaa,triangles,gpu_ms,wall_ms,pipelines_ms,upload_ms,\
         rmse,psnr_db,max_abs,mean_abs,flip,interior_rmse,interior_psnr_db,interior_max_abs,\
         interior_mean_abs,interior_flip,coverage_mismatch,pareto,image\n",
    );
    for r in rows {
        let (a, i) = (&r.error.all, &r.error.interior);
        s += &format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
            r.config.shading.name(),
            r.config.subdivisions,
            r.config.samples.map_or(String::new(), |n| n.to_string()),
            r.config.msaa,
            r.triangles,
            opt(r.gpu_ms),
            r.wall_ms,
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

    fn row(shading: Shading, cost: f64, rmse: f64) -> Row {
        let stats = Stats {
            rmse,
            psnr_db: Some(-20.0 * rmse.log10()),
            ..Stats::default()
        };
        Row {
            config: Config {
                shading,
                subdivisions: (cost * 10.0) as u32,
                samples: None,
                msaa: 1,
            },
            triangles: 0,
            gpu_ms: Some(cost),
            wall_ms: cost,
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
    fn pareto_and_summary() {
        let mut rows = vec![
            row(Shading::Flat, 1.0, 0.1),
            row(Shading::Flat, 2.0, 0.2),
            row(Shading::Phong, 3.0, 0.001),
            row(Shading::Phong, 1.5, 0.05),
        ];
        mark_pareto(&mut rows);
        assert_eq!(
            rows.iter().map(|r| r.pareto).collect::<Vec<_>>(),
            [true, false, true, true]
        );
        let s = summarize(&rows, 40.0, 2.0);
        assert_eq!(s[0].shading, "flat");
        assert!(s[0].cheapest_at_target.is_none());
        assert_eq!(s[1].cheapest_cost_ms, Some(3.0));
        assert_eq!(s[1].best_rmse_in_budget, Some(0.05));
        assert_eq!(csv(&rows).lines().count(), 5);
    }
}
