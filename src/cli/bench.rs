//! `shadelab bench`: a scene's frames timed, median, min and max GPU and
//! wall time, alone or interleaved with the general pipeline.

use std::path::PathBuf;

use shadelab::bench::{self, Bench};
use shadelab::mesh;

use super::{with_renderer_resolving, DeviceArgs, Overrides};

#[derive(clap::Args)]
pub struct Args {
    /// The scene file to time.
    scene: PathBuf,
    /// Frames timed (1..=100000).
    #[arg(long, default_value_t = 20, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    frames: u32,
    /// Frames drawn first and not timed (0..=10000).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(0..=10_000))]
    warmup: u32,
    /// Use the general pipeline (light count and kinds read at run time).
    #[arg(long)]
    general: bool,
    /// Time the specialized and the general pipeline side by side.
    #[arg(long, conflicts_with = "general")]
    against_general: bool,
    /// Time the scene against its cost floor, interleaved: the same triangles
    /// in one constant colour, unlit, and the empty frame (clear and readback
    /// of nothing drawn).
    #[arg(long, conflicts_with_all = ["general", "against_general"])]
    floor: bool,
    /// How multisampled frames are resolved: "attachment" (the driver's
    /// resolve, the cheaper one frame after frame) or "subpass" (shadelab's
    /// own, the cheaper for a cold process's single frame, as `render` and
    /// `gallery` use it).
    #[arg(long, value_enum, default_value_t = Resolve::Attachment)]
    resolve: Resolve,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    overrides: Overrides,
    #[command(flatten)]
    device: DeviceArgs,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum Resolve {
    Attachment,
    Subpass,
}

/// The scenes timed side by side, each phase a step of the progress shown.
fn timed(
    r: &mut shadelab::Renderer,
    scenes: &[(&shadelab::Scene, &[mesh::Mesh])],
    args: &Args,
) -> shadelab::Result<Vec<bench::Bench>> {
    let steps = super::Steps::new(3, "steps");
    let out = bench::interleaved_reporting(
        r,
        scenes,
        args.frames as usize,
        args.warmup as usize,
        |what| steps.step(what),
    );
    steps.finish();
    out
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let resolve = match args.resolve {
        Resolve::Attachment => shadelab::ResolveMethod::Attachment,
        Resolve::Subpass => shadelab::ResolveMethod::Subpass,
    };
    let path = args.scene.display().to_string();
    let mut scene = args.overrides.load(&args.scene)?;
    if args.general {
        scene.lighting.specialize = false;
    }
    let meshes = mesh::build_all(&scene)?;
    if args.floor {
        let mut unlit = scene.clone();
        unlit.lighting.floor = true;
        let mut empty = scene.clone();
        empty.objects.clear();
        let (device, all) = with_renderer_resolving(&args.device, resolve, |r| {
            let frames = [
                (&scene, &meshes[..]),
                (&unlit, &meshes[..]),
                (&empty, &[][..]),
            ];
            let all = timed(r, &frames, &args)?;
            Ok((r.device_info().name.clone(), all))
        })?;
        return print_floor(&path, &device, &all, &args);
    }
    if args.against_general {
        let mut general = scene.clone();
        general.lighting.specialize = false;
        let (device, both) = with_renderer_resolving(&args.device, resolve, |r| {
            let frames = [(&scene, &meshes[..]), (&general, &meshes[..])];
            let both = timed(r, &frames, &args)?;
            Ok((r.device_info().name.clone(), both))
        })?;
        return print_against_general(&path, &device, &both, &args);
    }
    let (device, b, explained) = with_renderer_resolving(&args.device, resolve, |r| {
        // The plan explained is the scene's, planned as `timed` plans it.
        let explained = match args.overrides.explaining() {
            true => {
                let plan = r.plan(&scene, &meshes)?;
                args.overrides.explain_plan(r, &plan, &meshes, args.json)?
            }
            false => None,
        };
        let b = timed(r, &[(&scene, &meshes[..])], &args)?.remove(0);
        Ok((r.device_info().name.clone(), b, explained))
    })?;
    if args.json {
        let mut v = serde_json::to_value(&b)?;
        v["scene"] = path.into();
        v["device"] = device.into();
        if let Some(plan) = explained {
            v["plan"] = plan;
        }
        outln!("{v}")?;
        return Ok(());
    }
    outln!(
        "{path}: {} on {device}, {} ({} sent), {}",
        super::count(b.frames as u64, "frame"),
        super::count(b.triangles as u64, "triangle"),
        b.triangles_sent,
        super::count(b.pixels, "pixel")
    )?;
    outln!(
        "  gpu ms   median {:8.3}  min {:8.3}  max {:8.3}",
        b.gpu_ms.median,
        b.gpu_ms.min,
        b.gpu_ms.max
    )?;
    outln!(
        "  wall ms  median {:8.3}  min {:8.3}  max {:8.3}",
        b.wall_ms.median,
        b.wall_ms.min,
        b.wall_ms.max
    )?;
    outln!(
        "  prepare  {:8.3} ms (upload and pipelines, once)",
        b.prepare_ms
    )?;
    Ok(())
}

fn print_floor(path: &str, device: &str, all: &[Bench], args: &Args) -> anyhow::Result<()> {
    let ratio = |k: usize, f: fn(&Bench) -> f64| f(&all[0]) / f(&all[k]);
    let gpu = |b: &Bench| b.gpu_ms.median;
    let wall = |b: &Bench| b.wall_ms.median;
    if args.json {
        outln!(
            "{}",
            serde_json::json!({"scene": path, "device": device, "scene_frame": all[0],
                "constant_color": all[1], "empty": all[2],
                "over_constant_color_gpu": ratio(1, gpu), "over_constant_color_wall": ratio(1, wall)})
        )?;
        return Ok(());
    }
    outln!(
        "{path}: {} each, interleaved, on {device}",
        super::count(args.frames, "frame")
    )?;
    for (name, b) in [
        ("scene", &all[0]),
        ("constant color", &all[1]),
        ("empty frame", &all[2]),
    ] {
        outln!(
            "  {name:<15} gpu ms median {:8.3}  wall ms median {:8.3}",
            b.gpu_ms.median,
            b.wall_ms.median
        )?;
    }
    outln!(
        "  the scene over its floor (same triangles, constant color): {:.2}x GPU, {:.2}x wall",
        ratio(1, gpu),
        ratio(1, wall)
    )?;
    Ok(())
}

fn print_against_general(
    path: &str,
    device: &str,
    both: &[Bench],
    args: &Args,
) -> anyhow::Result<()> {
    let ratio = both[1].gpu_ms.median / both[0].gpu_ms.median;
    if args.json {
        outln!(
            "{}",
            serde_json::json!({"scene": path, "device": device,
                "specialized": both[0], "general": both[1], "speedup": ratio})
        )?;
        return Ok(());
    }
    outln!(
        "{path}: {} each, interleaved, on {device}",
        super::count(args.frames, "frame")
    )?;
    for (name, b) in [("specialized", &both[0]), ("general", &both[1])] {
        outln!(
            "  {name:<12} gpu ms median {:8.3}  min {:8.3}  max {:8.3}",
            b.gpu_ms.median,
            b.gpu_ms.min,
            b.gpu_ms.max
        )?;
    }
    outln!("  speed-up of the specialized pipeline: {ratio:.3}x (median GPU time)")?;
    Ok(())
}
