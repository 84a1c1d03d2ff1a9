//! `shadelab bench`: a scene's frames timed, median, min and max GPU and
//! wall time, alone or interleaved with the general pipeline.

use std::path::PathBuf;

use shadelab::bench::{self, Bench};
use shadelab::mesh;

use super::{with_renderer, DeviceArgs, Overrides};

#[derive(clap::Args)]
pub struct Args {
    scene: PathBuf,
    #[arg(long, default_value_t = 20)]
    frames: usize,
    #[arg(long, default_value_t = 3)]
    warmup: usize,
    /// Use the general pipeline (light count and kinds read at run time).
    #[arg(long)]
    general: bool,
    /// Time the specialized and the general pipeline side by side.
    #[arg(long, conflicts_with = "general")]
    against_general: bool,
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    overrides: Overrides,
    #[command(flatten)]
    device: DeviceArgs,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let path = args.scene.display().to_string();
    let mut scene = args.overrides.load(&args.scene)?;
    if args.general {
        scene.lighting.specialize = false;
    }
    let meshes = mesh::build_all(&scene)?;
    if args.against_general {
        let mut general = scene.clone();
        general.lighting.specialize = false;
        let (device, both) = with_renderer(&args.device, |r| {
            let frames = [(&scene, &meshes[..]), (&general, &meshes[..])];
            let both = bench::interleaved(r, &frames, args.frames, args.warmup)?;
            Ok((r.device_info().name.clone(), both))
        })?;
        print_against_general(&path, &device, &both, &args);
        return Ok(());
    }
    let (device, b) = with_renderer(&args.device, |r| {
        let b = bench::run(r, &scene, &meshes, args.frames, args.warmup)?;
        Ok((r.device_info().name.clone(), b))
    })?;
    if args.json {
        let mut v = serde_json::to_value(&b)?;
        v["scene"] = path.into();
        v["device"] = device.into();
        println!("{v}");
        return Ok(());
    }
    println!(
        "{path}: {} frames on {device}, {} triangles, {} pixels",
        b.frames, b.triangles, b.pixels
    );
    println!(
        "  gpu ms   median {:8.3}  min {:8.3}  max {:8.3}",
        b.gpu_ms.median, b.gpu_ms.min, b.gpu_ms.max
    );
    println!(
        "  wall ms  median {:8.3}  min {:8.3}  max {:8.3}",
        b.wall_ms.median, b.wall_ms.min, b.wall_ms.max
    );
    println!(
        "  prepare  {:8.3} ms (upload and pipelines, once)",
        b.prepare_ms
    );
    Ok(())
}

fn print_against_general(path: &str, device: &str, both: &[Bench], args: &Args) {
    let ratio = both[1].gpu_ms.median / both[0].gpu_ms.median;
    if args.json {
        println!(
            "{}",
            serde_json::json!({"scene": path, "device": device,
                "specialized": both[0], "general": both[1], "speedup": ratio})
        );
        return;
    }
    println!(
        "{path}: {} frames each, interleaved, on {device}",
        args.frames
    );
    for (name, b) in [("specialized", &both[0]), ("general", &both[1])] {
        println!(
            "  {name:<12} gpu ms median {:8.3}  min {:8.3}  max {:8.3}",
            b.gpu_ms.median, b.gpu_ms.min, b.gpu_ms.max
        );
    }
    println!("  speed-up of the specialized pipeline: {ratio:.3}x (median GPU time)");
}
