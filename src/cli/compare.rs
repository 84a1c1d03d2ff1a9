//! `shadelab compare`: a scene rendered on the GPU and by a reference, and
//! how far apart they are.

use std::path::PathBuf;

use shadelab::reference::{analytic, compare, raster};
use shadelab::scene::Surface;
use shadelab::{mesh, output, Error};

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
    scene: PathBuf,
    /// cpu: the f64 CPU reference of the same pipeline; analytic: exact spheres and planes.
    #[arg(long, value_enum, default_value = "cpu")]
    against: Against,
    /// Write |GPU - reference| x 8 here (pixels not compared are dark blue).
    #[arg(long, value_name = "OUT.png")]
    diff: Option<PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
    /// A pixel is "over" when a channel differs by more than this (0..=255).
    #[arg(long, default_value_t = 2.0, value_parser = parse_threshold)]
    threshold: f64,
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

pub fn run(args: Args) -> anyhow::Result<()> {
    if let Some(d) = &args.diff {
        output::check_png_path(d, &[&args.scene])?;
    }
    let path = &args.scene;
    let scene = args.overrides.load(path)?;
    if let Some(d) = &args.diff {
        output::check_not_input(d, &super::mesh_files(&scene))?;
    }
    let meshes = mesh::build_all(&scene)?;
    args.overrides.explain_meshes(&scene, &meshes);
    let ray_cast = scene.objects.iter().any(|o| o.surface == Surface::RayCast);
    if args.against == Against::Cpu && ray_cast {
        return Err(Error::Usage(format!(
            "{}: ray-cast spheres have no triangles for the CPU rasteriser to mirror; \
             compare them with --against analytic",
            path.display()
        ))
        .into());
    }
    let reference = match args.against {
        Against::Cpu => raster::render(&scene, &meshes),
        Against::Analytic => analytic::render(&scene)?,
    };
    let gpu = with_renderer(&args.device, |r| Ok(r.render_with_depth(&scene, &meshes)?))?;
    let (metrics, mask) = compare::against(&gpu, &reference, args.threshold);
    if let Some(d) = &args.diff {
        output::write_png(d, &compare::diff_image(&gpu, &reference.image, &mask))?;
    }
    let against = args.against.name();
    if args.json {
        let mut v = serde_json::to_value(metrics)?;
        v["scene"] = path.display().to_string().into();
        v["against"] = against.into();
        outln!("{v}")?;
    } else {
        outln!("{} against {against}: {metrics}", path.display())?;
    }
    Ok(())
}
