//! `shadelab study`: the methods swept for time and error against the
//! analytic reference; writes study.csv and the charts.

use std::path::PathBuf;

use shadelab::{chart, study};

use super::{with_renderer_resolving, DeviceArgs, Steps};

#[derive(clap::Args)]
pub struct Args {
    /// The folder for study.csv and the charts.
    #[arg(short, long, value_name = "DIR", default_value = "study")]
    output: PathBuf,
    /// Frames timed per point (1..=1000).
    #[arg(long, default_value_t = 7, value_parser = clap::value_parser!(u32).range(1..=1000))]
    frames: u32,
    /// A small sweep (a few points of each kind).
    #[arg(long)]
    quick: bool,
    #[command(flatten)]
    device: DeviceArgs,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let dir = study::output_dir(&args.output)?;
    let options = study::Options {
        frames: args.frames as usize,
        quick: args.quick,
    };
    // Each point draws its scene many times: the driver's resolve.
    let (device, points) = with_renderer_resolving(
        &args.device,
        shadelab::ResolveMethod::Attachment,
        |renderer| {
            let mut steps: Option<Steps> = None;
            let points = study::run(renderer, &options, |what, total| {
                steps
                    .get_or_insert_with(|| Steps::new(total, "points"))
                    .step(what);
            })?;
            if let Some(s) = steps {
                s.finish();
            }
            Ok((renderer.device_info().name.clone(), points))
        },
    )?;
    study::write_csv(&points, &dir.join("study.csv"))?;
    let charts = chart::all(&points, &dir)?;
    outln!(
        "{} points on {device}: {}",
        points.len(),
        dir.join("study.csv").display()
    )?;
    for c in &charts {
        outln!("  {}", c.display())?;
    }
    for (sweep, title) in [
        ("tessellation", "sphere"),
        ("subdivision", "square under a close light"),
        ("shadows", "shadow maps, sphere on a plane"),
        ("mesh-lod", "65k-triangle OBJ sphere by level of detail"),
    ] {
        let of: Vec<&study::Point> = points.iter().filter(|p| p.sweep == sweep).collect();
        outln!("Pareto front, {title} (GPU ms, mean |d|, P99):")?;
        for i in study::pareto(&of) {
            let p = of[i];
            outln!(
                "  {:<28} segments {:>3} subdivide {} map {:>4} lod {:<5} : {:8.3} ms  {:7.3}  {:4}",
                p.method(),
                p.segments,
                p.subdivide,
                p.shadow_map,
                if p.lod > 0 {
                    format!("1/{}", p.lod)
                } else {
                    "-".into()
                },
                p.gpu_ms,
                p.mean_abs,
                p.p99
            )?;
        }
    }
    mesh_effects(&points)
}

/// The effects sweep as a table: each variant's GPU time as a ratio to the
/// frame as written, measured in the same study run.
fn mesh_effects(points: &[study::Point]) -> anyhow::Result<()> {
    let of: Vec<&study::Point> = points
        .iter()
        .filter(|p| p.sweep == "mesh-effects")
        .collect();
    if of.is_empty() {
        return Ok(());
    }
    outln!("Mesh effects (GPU ms; ratio to the frame as written; mean |d| vs analytic):")?;
    for p in &of {
        let written = of
            .iter()
            .find(|q| q.scene == p.scene && q.shading == p.shading && q.variant == "as written")
            .map_or(f64::NAN, |q| q.gpu_ms);
        outln!(
            "  {:<26} {:<8} {:<24} {:8.3} ms {:6.2}x  {:7.3}",
            p.scene,
            p.shading,
            p.variant,
            p.gpu_ms,
            p.gpu_ms / written,
            p.mean_abs
        )?;
    }
    Ok(())
}
