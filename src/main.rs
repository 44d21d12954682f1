//! The `sheen` command line: arguments in, library calls, files out.

use anyhow::{anyhow, Context as _, Result};
use clap::{Parser, Subcommand, ValueEnum};
use sheen::compare::{compare, Comparison};
use sheen::image::{write_atomic, Format, Image};
use sheen::report::ErrorReport;
use sheen::scene::Shading;
use sheen::{Backend, RenderOptions, Renderer, Scene};
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Parser)]
#[command(
    name = "sheen",
    version,
    about = "Offscreen Vulkan renderer of the classic illumination model"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
enum BackendArg {
    Gpu,
    Cpu,
    Analytic,
}

#[derive(Clone, Copy, ValueEnum)]
enum ShadingArg {
    Flat,
    Gouraud,
    Phong,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene (the built-in default scene without SCENE) to PNG or EXR.
    Render {
        /// Scene file (TOML); without it, the built-in default scene.
        scene: Option<PathBuf>,
        /// Output image, .png (8-bit RGBA) or .exr (32-bit float RGBA) [default: sheen.png, or
        /// SCENE's name with .png].
        #[arg(short = 'o', long = "output")]
        output: Option<PathBuf>,
        /// Renderer.
        #[arg(long, value_enum, default_value = "gpu")]
        backend: BackendArg,
        /// Use this technique for every object.
        #[arg(long, value_enum)]
        shading: Option<ShadingArg>,
        /// Override output.width.
        #[arg(long)]
        width: Option<u32>,
        /// Override output.height.
        #[arg(long)]
        height: Option<u32>,
        /// Pick the first Vulkan device whose name contains NAME (also SHEEN_DEVICE).
        #[arg(long, value_name = "NAME")]
        device: Option<String>,
        /// Compare with an image file, or with `cpu` / `analytic` rendered now.
        #[arg(long, value_name = "REF")]
        compare: Option<String>,
        /// Write the JSON report here.
        #[arg(long, value_name = "FILE")]
        report: Option<PathBuf>,
        /// Enable the Vulkan validation layer and fail on any warning or error (also SHEEN_VALIDATE=1).
        #[arg(long)]
        validate: bool,
    },
    /// Compare two images: max abs error, RMSE and PSNR, all and interior pixels.
    Compare {
        /// First image (.png or .exr).
        a: PathBuf,
        /// Second image (.png or .exr).
        b: PathBuf,
        /// Write a heatmap of the per-pixel error here (.png).
        #[arg(long, value_name = "HEATMAP")]
        diff: Option<PathBuf>,
        /// Write the comparison as JSON here.
        #[arg(long, value_name = "FILE")]
        report: Option<PathBuf>,
    },
    /// List the Vulkan devices the loader sees.
    Devices,
}

fn main() {
    let cli = Cli::parse();
    if let Err(e) = run(cli) {
        let msg = format!("{e:#}").replace('\n', " ");
        eprintln!("sheen: {msg}");
        std::process::exit(1);
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Render {
            scene,
            output,
            backend,
            shading,
            width,
            height,
            device,
            compare,
            report,
            validate,
        } => {
            let start = Instant::now();
            let scene_data = match &scene {
                Some(p) => Scene::load(p)?,
                None => Scene::default_scene(),
            };
            let out = output.unwrap_or_else(|| match &scene {
                Some(p) => PathBuf::from(p.file_stem().unwrap_or_default()).with_extension("png"),
                None => PathBuf::from("sheen.png"),
            });
            let format = Format::of(&out)?;
            if let Some(r) = &report {
                check_writable(r)?;
            }
            let options = RenderOptions {
                backend: match backend {
                    BackendArg::Gpu => Backend::Gpu,
                    BackendArg::Cpu => Backend::Cpu,
                    BackendArg::Analytic => Backend::Analytic,
                },
                shading: shading.map(|s| match s {
                    ShadingArg::Flat => Shading::Flat,
                    ShadingArg::Gouraud => Shading::Gouraud,
                    ShadingArg::Phong => Shading::Phong,
                }),
                width,
                height,
                validate,
                device,
            };
            let renderer = Renderer::new(&options)?;
            let mut rendered = renderer.render(&scene_data, format)?;
            let reference = match compare.as_deref() {
                None => None,
                Some(word @ ("cpu" | "analytic")) => {
                    let ref_options = RenderOptions {
                        backend: if word == "cpu" {
                            Backend::Cpu
                        } else {
                            Backend::Analytic
                        },
                        ..options.clone()
                    };
                    let r = Renderer::new(&ref_options)?.render(&scene_data, format)?;
                    Some((word.to_string(), r.image))
                }
                Some(path) => Some((path.to_string(), Image::load(Path::new(path))?)),
            };
            let t = Instant::now();
            let bytes = rendered.image.encode(format, &out)?;
            write_atomic(&out, &bytes)?;
            rendered.report.timings_ms.write = t.elapsed().as_secs_f64() * 1e3;
            rendered.report.timings_ms.total = start.elapsed().as_secs_f64() * 1e3;
            println!(
                "sheen: wrote {} ({}x{}, {} triangles, {} on {}, {:.1} ms)",
                out.display(),
                rendered.report.width,
                rendered.report.height,
                rendered.report.triangles,
                rendered.report.backend,
                rendered.report.device,
                rendered.report.timings_ms.total
            );
            if let Some((name, image)) = reference {
                let c = compare_images(&rendered.image, &image)
                    .with_context(|| format!("comparing with {name}"))?;
                print_comparison(&name, &c);
                rendered.report.error = Some(ErrorReport::new(&name, &c));
            }
            if let Some(r) = report {
                let json = serde_json::to_string_pretty(&rendered.report)?;
                write_atomic(&r, json.as_bytes())?;
            }
            Ok(())
        }
        Command::Compare { a, b, diff, report } => {
            let (ia, ib) = (Image::load(&a)?, Image::load(&b)?);
            let c = compare_images(&ia, &ib)?;
            print_comparison(&b.display().to_string(), &c);
            if let Some(d) = diff {
                let heat = sheen::compare::heatmap(&ia, &ib)?;
                heat.save(&d)?;
            }
            if let Some(r) = report {
                let json = serde_json::to_string_pretty(&serde_json::json!({
                    "a": a, "b": b, "all": c.all, "interior": c.interior,
                    "coverage_mismatch": c.coverage_mismatch,
                }))?;
                write_atomic(&r, json.as_bytes())?;
            }
            Ok(())
        }
        Command::Devices => {
            let devices = sheen::gpu::list_devices()?;
            if devices.is_empty() {
                return Err(anyhow!("the Vulkan loader sees no device: install mesa-vulkan-drivers (lavapipe) or your GPU's driver"));
            }
            for d in devices {
                println!(
                    "{}\t{}\tVulkan {}\t{}",
                    d.name,
                    d.kind,
                    d.api_version,
                    if d.usable {
                        "usable"
                    } else {
                        "unusable: needs Vulkan 1.3"
                    }
                );
            }
            Ok(())
        }
    }
}

fn compare_images(a: &Image, b: &Image) -> Result<Comparison> {
    Ok(compare(a, b)?)
}

fn print_comparison(reference: &str, c: &Comparison) {
    let psnr = |p: Option<f64>| p.map_or("inf".to_string(), |v| format!("{v:.2}"));
    println!(
        "vs {reference}: all: max_abs {:.6} rmse {:.6} psnr {} dB | interior ({} px): max_abs {:.6} rmse {:.6} psnr {} dB | coverage mismatch {} px",
        c.all.max_abs,
        c.all.rmse,
        psnr(c.all.psnr_db),
        c.interior.pixels,
        c.interior.max_abs,
        c.interior.rmse,
        psnr(c.interior.psnr_db),
        c.coverage_mismatch
    );
}

/// Fails early, before any rendering, if `path`'s folder does not exist.
fn check_writable(path: &Path) -> Result<()> {
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    if !dir.is_dir() {
        return Err(anyhow!(
            "{}: the folder {} does not exist",
            path.display(),
            dir.display()
        ));
    }
    Ok(())
}
