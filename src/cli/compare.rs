//! `shadelab compare`: a scene rendered on the GPU and by a reference, or
//! two PNG files, and how far apart they are; `--fail-over` makes it a gate.

use std::path::{Path, PathBuf};

use shadelab::reference::{analytic, compare, raster};
use shadelab::scene::Surface;
use shadelab::{input, mesh, output, Error};

use super::{with_renderer, DeviceArgs, Overrides};

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Against {
    Cpu,
    Analytic,
}

impl Against {
    fn name(self) -> &'static str {
        match self {
            Against::Cpu => "cpu",
            Against::Analytic => "analytic",
        }
    }
}

#[derive(clap::Args)]
pub struct Args {
    /// A scene file, to render on the GPU and with the reference; or two PNG
    /// files of one size, to compare with each other.
    #[arg(value_name = "SCENE | A.png B.png", num_args = 1..=2, required = true)]
    inputs: Vec<PathBuf>,
    /// A scene's reference: cpu, the f64 CPU reference of the same pipeline
    /// (the default); analytic, exact spheres and planes.
    #[arg(long, value_enum)]
    against: Option<Against>,
    /// Write |GPU - reference| x 8 here (pixels not compared are dark blue).
    #[arg(long, value_name = "OUT.png")]
    diff: Option<PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
    /// A pixel is "over" when a channel differs by more than this (0..=255).
    #[arg(long, default_value_t = 2.0, value_parser = parse_threshold)]
    threshold: f64,
    /// Exit with status 3 when more than this fraction (0..=1) of the
    /// compared pixels is over the threshold: a gate for CI.
    #[arg(long, value_name = "FRACTION", value_parser = parse_fraction)]
    fail_over: Option<f64>,
    #[command(flatten)]
    overrides: Overrides,
    #[command(flatten)]
    device: DeviceArgs,
}

fn parse_threshold(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(t) if (0.0..=255.0).contains(&t) => Ok(t),
        Ok(_) => Err(format!("{s}: the threshold must be a number in 0..=255")),
        Err(_) => Err(format!("\"{s}\" is not a number")),
    }
}

fn parse_fraction(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(f) if (0.0..=1.0).contains(&f) => Ok(f),
        Ok(_) => Err(format!("{s}: the fraction must be a number in 0..=1")),
        Err(_) => Err(format!("\"{s}\" is not a number")),
    }
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let metrics = match args.inputs.as_slice() {
        [a, b] => compare_images(&args, a, b)?,
        [png] if is_png(png) => {
            return Err(Error::Usage(format!(
                "{}: compare takes a scene file, or two PNG files of one size; \
                 give the image to compare this one with",
                png.display()
            ))
            .into())
        }
        [scene] => compare_scene(&args, scene)?,
        _ => unreachable!("clap takes one or two inputs"),
    };
    match args.fail_over {
        Some(f) if metrics.frac_over > f => Err(super::GateFailed(format!(
            "{:.4}% of the compared pixels differ by more than {}/255 (allowed {:.4}%)",
            metrics.frac_over * 100.0,
            args.threshold,
            f * 100.0
        ))
        .into()),
        _ => Ok(()),
    }
}

/// Whether `path` names a PNG file (by its extension).
fn is_png(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"))
}

/// Two PNG files, every pixel compared: `A` against `B` (FLIP takes `B` as
/// the reference), as a scene's GPU image is compared against its reference.
fn compare_images(args: &Args, a: &Path, b: &Path) -> anyhow::Result<compare::Metrics> {
    let mut scene_only = Vec::new();
    if args.against.is_some() {
        scene_only.push("--against");
    }
    if !args.overrides.is_empty() {
        scene_only.push("the scene options (--width, --shading, ...)");
    }
    if !args.device.is_empty() {
        scene_only.push("the device options (--validation, --device, --timings)");
    }
    if !scene_only.is_empty() {
        return Err(Error::Usage(format!(
            "{}: for `compare SCENE` only, not for two images ({} and {})",
            scene_only.join(", "),
            a.display(),
            b.display()
        ))
        .into());
    }
    if let Some(d) = &args.diff {
        output::check_png_path(d, &[a, b])?;
    }
    let (first, second) = (input::read_png(a)?, input::read_png(b)?);
    if (first.width, first.height) != (second.width, second.height) {
        return Err(Error::Usage(format!(
            "{} is {}x{} but {} is {}x{}: only images of one size compare",
            a.display(),
            first.width,
            first.height,
            b.display(),
            second.width,
            second.height
        ))
        .into());
    }
    // Two files compare in alpha too: an opaque image and a transparent
    // one differ.
    let mask = compare::full_mask(&second);
    let metrics = compare::compare_channels(&first, &second, &mask, args.threshold, true);
    if let Some(d) = &args.diff {
        output::write_png(d, &compare::diff_image(&first, &second, &mask))?;
    }
    if args.json {
        let mut v = serde_json::to_value(metrics)?;
        v["a"] = a.display().to_string().into();
        v["b"] = b.display().to_string().into();
        outln!("{v}")?;
    } else {
        outln!("{} against {}: {metrics}", a.display(), b.display())?;
    }
    Ok(metrics)
}

fn compare_scene(args: &Args, path: &Path) -> anyhow::Result<compare::Metrics> {
    if let Some(d) = &args.diff {
        output::check_png_path(d, &[path])?;
    }
    let scene = args.overrides.load(path)?;
    if let Some(d) = &args.diff {
        super::check_not_an_input(d, &scene)?;
    }
    let meshes = mesh::build_all(&scene)?;
    let against = args.against.unwrap_or(Against::Cpu);
    let ray_cast = scene.objects.iter().any(|o| o.surface == Surface::RayCast);
    if against == Against::Cpu && ray_cast {
        return Err(Error::Usage(format!(
            "{}: ray-cast spheres have no triangles for the CPU rasteriser to mirror; \
             compare them with --against analytic",
            path.display()
        ))
        .into());
    }
    let reference = match against {
        Against::Cpu => raster::render(&scene, &meshes),
        Against::Analytic => analytic::render(&scene)?,
    };
    let (gpu, explained) = with_renderer(&args.device, |r| {
        let plan = r.plan(&scene, &meshes)?;
        let explained = args.overrides.explain_plan(r, &plan, &meshes, args.json)?;
        Ok((r.render_plan(plan, &meshes, true)?, explained))
    })?;
    let (metrics, mask) = compare::against(&gpu, &reference, args.threshold);
    if let Some(d) = &args.diff {
        output::write_png(d, &compare::diff_image(&gpu, &reference.image, &mask))?;
    }
    let against = against.name();
    if args.json {
        let mut v = serde_json::to_value(metrics)?;
        v["scene"] = path.display().to_string().into();
        v["against"] = against.into();
        if let Some(plan) = explained {
            v["plan"] = plan;
        }
        outln!("{v}")?;
    } else {
        outln!("{} against {against}: {metrics}", path.display())?;
    }
    Ok(metrics)
}
