//! `sheen compare A B`: the metrics of two images (or of one layer of each), with optional
//! thresholds, heatmap, report and failure artifacts.

use super::Failed;
use anyhow::{anyhow, Result};
use sheen::image::{check_writable, write_atomic};
use sheen::layers::Layer;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct CompareArgs {
    /// The image to judge (.png or .exr).
    a: PathBuf,
    /// The reference (.png or .exr): FLIP's reference, and the image whose coverage decides
    /// which pixels are interior.
    b: PathBuf,
    /// Write a heatmap of the per-pixel error here (.png).
    #[arg(long, value_name = "HEATMAP")]
    diff: Option<PathBuf>,
    /// Write the comparison as JSON here.
    #[arg(long, value_name = "FILE")]
    report: Option<PathBuf>,
    #[command(flatten)]
    thresholds: ThresholdArgs,
    /// Where actual/expected/diff images go when a threshold fails.
    #[arg(long, value_name = "DIR", default_value = "sheen-artifacts")]
    artifacts: PathBuf,
    #[command(flatten)]
    layer: CompareLayerArgs,
}

/// `compare --layer` and its limits.
#[derive(clap::Args)]
struct CompareLayerArgs {
    /// Compare this layer instead of colour, read from EXR channels or from layer PNGs.
    #[arg(long, value_name = "LAYER")]
    layer: Option<String>,
    /// With --layer (a value layer): fail if the relative error exceeds this.
    #[arg(long, requires = "layer")]
    max_rel: Option<f64>,
    /// With --layer: fail if more pixels than this disagree (ids that differ, or a surface in
    /// one file only); 0 when another limit is set.
    #[arg(long, value_name = "N", requires = "layer")]
    max_mismatch: Option<usize>,
    /// With --layer depth or distance: PNG counts per scene unit.
    #[arg(long, value_name = "N", default_value_t = sheen::layers::files::DEFAULT_DEPTH_SCALE)]
    depth_scale: f64,
}

/// Pass/fail thresholds of `sheen compare`.
#[derive(clap::Args)]
struct ThresholdArgs {
    /// Fail if any channel differs by more than this (linear, 0..1; with --layer, the
    /// layer's own units).
    #[arg(long)]
    max_abs: Option<f64>,
    /// Fail if the RMSE exceeds this.
    #[arg(long)]
    max_rmse: Option<f64>,
    /// Fail if the PSNR is below this many dB.
    #[arg(long)]
    min_psnr: Option<f64>,
    /// Fail if the mean FLIP exceeds this.
    #[arg(long)]
    flip_mean: Option<f64>,
    /// P:T — fail if the P-th percentile of FLIP exceeds T (e.g. 99:0.1).
    #[arg(long, value_name = "P:T")]
    flip_percentile: Option<String>,
    /// Leave out the reference's silhouette: pixels whose 3x3 neighbourhood B does not
    /// cover (a pixel A leaves empty inside B's interior still counts).
    #[arg(long)]
    ignore_edges: bool,
    /// A pixel passes if a pixel of the other image within R pixels matches.
    #[arg(long, value_name = "R", default_value_t = 0)]
    tolerance_px: u32,
}

impl ThresholdArgs {
    fn thresholds(&self) -> Result<sheen::golden::Thresholds> {
        let flip_percentile = self
            .flip_percentile
            .as_deref()
            .map(sheen::golden::parse_flip_percentile)
            .transpose()?;
        Ok(sheen::golden::Thresholds {
            max_abs: self.max_abs,
            max_rmse: self.max_rmse,
            min_psnr: self.min_psnr,
            flip_mean: self.flip_mean,
            flip_percentile,
            ignore_edges: self.ignore_edges,
            tolerance_px: self.tolerance_px,
            ..sheen::golden::Thresholds::default()
        })
    }

    fn any(&self) -> bool {
        self.max_abs.is_some()
            || self.max_rmse.is_some()
            || self.min_psnr.is_some()
            || self.flip_mean.is_some()
            || self.flip_percentile.is_some()
    }
}

pub fn exec(args: CompareArgs) -> Result<()> {
    if let Some(l) = args.layer.layer.as_deref() {
        let l = Layer::parse(l).ok_or_else(|| {
            anyhow!(
                "--layer {l:?}: unknown layer (expected {})",
                Layer::ALL.map(Layer::name).join(", ")
            )
        })?;
        if l != Layer::Color {
            return compare_layer(&args, l);
        }
    }
    let (a, b) = (&args.a, &args.b);
    if let Some(r) = &args.report {
        check_writable(r)?;
    }
    let limits = args.thresholds.thresholds()?;
    let limits = args.thresholds.any().then_some(&limits);
    let check = sheen::golden::check_files(a, b, limits, args.diff.as_deref(), &args.artifacts)?;
    println!("{}", check.comparison.line(&b.display().to_string()));
    if let Some(r) = &args.report {
        write_atomic(r, serde_json::to_string_pretty(&check.json)?.as_bytes())?;
    }
    match &check.verdict {
        Some(v) if !v.pass => {
            let names: Vec<String> = check
                .artifacts
                .iter()
                .map(|f| f.display().to_string())
                .collect();
            Err(Failed(format!(
                "{} vs {}: {} (artifacts: {})",
                a.display(),
                b.display(),
                v.line(),
                names.join(", ")
            ))
            .into())
        }
        Some(v) => {
            println!("{}", v.line());
            Ok(())
        }
        None => Ok(()),
    }
}

/// `compare A B --layer LAYER` for a layer other than colour.
fn compare_layer(args: &CompareArgs, layer: Layer) -> Result<()> {
    use sheen::layers::compare::{check_layer_files, LayerThresholds};
    let (a, b, t) = (&args.a, &args.b, &args.thresholds);
    let colour_only = [
        ("--diff", args.diff.is_some()),
        ("--min-psnr", t.min_psnr.is_some()),
        ("--flip-mean", t.flip_mean.is_some()),
        ("--flip-percentile", t.flip_percentile.is_some()),
        ("--ignore-edges", t.ignore_edges),
        ("--tolerance-px", t.tolerance_px != 0),
    ];
    if let Some((flag, _)) = colour_only.iter().find(|(_, set)| *set) {
        return Err(anyhow!(
            "{flag} compares colour only, not --layer {}",
            layer.name()
        ));
    }
    if let Some(r) = &args.report {
        check_writable(r)?;
    }
    let limits = LayerThresholds {
        max_abs: t.max_abs,
        max_rmse: t.max_rmse,
        max_rel: args.layer.max_rel,
        max_mismatch: args.layer.max_mismatch,
    };
    let check = check_layer_files(a, b, layer, args.layer.depth_scale, &limits)?;
    println!("{}", check.comparison.line(&b.display().to_string()));
    if let Some(r) = &args.report {
        write_atomic(r, serde_json::to_string_pretty(&check.json)?.as_bytes())?;
    }
    let verdict = check.verdict;
    match verdict {
        Some(v) if !v.pass => Err(Failed(format!(
            "{} vs {}: {}: {}",
            a.display(),
            b.display(),
            layer.name(),
            v.line()
        ))
        .into()),
        Some(v) => {
            println!("{}", v.line());
            Ok(())
        }
        None => Ok(()),
    }
}
