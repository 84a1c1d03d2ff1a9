//! `shadelab render`: one scene file to one PNG.

use std::path::{Path, PathBuf};

use shadelab::{mesh, output};

use super::{with_renderer, DeviceArgs, Overrides};

#[derive(clap::Args)]
pub struct Args {
    /// The scene file: TOML tables [output], [camera], [lighting],
    /// [environment], [[light]] and [[object]] (every key has a default;
    /// `shadelab man`, FILES, lists them).
    scene: PathBuf,
    /// The PNG to write [default: the scene's name with .png, in the current
    /// folder]; with --turntable, `{frame}` in it is the frame's number.
    #[arg(short, long, value_name = "OUT.png")]
    output: Option<PathBuf>,
    /// Render again whenever the scene or a file it reads changes (meshes,
    /// material libraries, buffers), printing the time and any error; an
    /// edit that breaks the scene keeps the last good image. Ctrl-C stops.
    #[arg(long, conflicts_with = "turntable")]
    watch: bool,
    /// With --watch: stop after N renders (for tests).
    #[arg(long, hide = true, requires = "watch")]
    watch_exit_after: Option<u32>,
    /// Render N frames with the camera turned about the target's `up` axis,
    /// 360/N degrees a frame, from one prepared scene [default output:
    /// SCENE_{frame}.png].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=100_000))]
    turntable: Option<u32>,
    /// With --explain: the plan as one JSON line on stdout.
    #[arg(long, requires = "explain")]
    json: bool,
    #[command(flatten)]
    overrides: Overrides,
    #[command(flatten)]
    device: DeviceArgs,
}

/// `scenes/light-point.toml` renders to `light-point.png` here.
fn default_output(scene: &Path) -> PathBuf {
    let stem = scene.file_stem().unwrap_or(scene.as_os_str());
    let mut name = stem.to_os_string();
    name.push(".png");
    PathBuf::from(name)
}

pub fn run(args: Args) -> anyhow::Result<()> {
    if let Some(frames) = args.turntable {
        return turntable(&args, frames);
    }
    let out = args
        .output
        .clone()
        .unwrap_or_else(|| default_output(&args.scene));
    output::check_png_path(&out, &[&args.scene])?;
    if args.watch {
        return super::watch::run(&super::watch::Watch {
            scene: &args.scene,
            out: &out,
            overrides: &args.overrides,
            device: &args.device,
            exit_after: args.watch_exit_after,
        });
    }
    let scene = args.overrides.load(&args.scene)?;
    super::check_not_an_input(&out, &scene)?;
    let meshes = mesh::build_all(&scene)?;
    let image = with_renderer(&args.device, |r| {
        let plan = r.plan(&scene, &meshes)?;
        if let Some(v) = args.overrides.explain_plan(r, &plan, &meshes, args.json)? {
            outln!("{v}")?;
        }
        Ok(r.render_plan(plan, &meshes, false)?)
    })?;
    let provenance = super::provenance(Some(&args.scene), scene.output.color_space);
    super::timed_write(&args.device, || {
        Ok(output::write_png_with(&out, &image, &provenance)?)
    })
}

/// The place of `{frame}` in an output path.
const FRAME: &str = "{frame}";

/// `render --turntable N`: one prepared scene, its camera turned 360/N
/// degrees about the target for each frame, each frame's PNG written as it
/// is read back (and only after the validation layers had nothing to say).
fn turntable(args: &Args, frames: u32) -> anyhow::Result<()> {
    let template = match &args.output {
        Some(p) => p.to_string_lossy().into_owned(),
        None => {
            let stem = args.scene.file_stem().unwrap_or(args.scene.as_os_str());
            format!("{}_{FRAME}.png", stem.to_string_lossy())
        }
    };
    if frames > 1 && !template.contains(FRAME) {
        return Err(shadelab::Error::Usage(format!(
            "-o {template}: --turntable {frames} writes {frames} files; put {FRAME} in the name (out_{FRAME}.png)"
        ))
        .into());
    }
    let digits = (frames - 1).max(1).to_string().len();
    let path_of = |k: u32| PathBuf::from(template.replace(FRAME, &format!("{k:0digits$}")));
    let scene = args.overrides.load(&args.scene)?;
    // Every frame's path, before any is written.
    for k in 0..frames {
        output::check_png_path(&path_of(k), &[&args.scene])?;
        super::check_not_an_input(&path_of(k), &scene)?;
    }
    let meshes = mesh::build_all(&scene)?;
    let provenance = super::provenance(Some(&args.scene), scene.output.color_space);
    let camera_of = |k: u32| {
        let mut camera = scene.camera;
        camera.turn(360.0 * f64::from(k) / f64::from(frames));
        camera
    };
    // Every frame of the turntable draws the scene again.
    super::with_renderer_resolving(&args.device, shadelab::ResolveMethod::Attachment, |r| {
        let log = r.log();
        let start = std::time::Instant::now();
        // Planar reflections follow the camera: such a scene is planned and
        // prepared anew for each frame. Any other is prepared once, and each
        // frame's camera moves it.
        let planar = shadelab::plan::follows_camera(&scene);
        let plan = if planar {
            r.plan(&scene, &meshes)?
        } else {
            r.plan_views(&scene, &meshes)?
        };
        if let Some(v) = args.overrides.explain_plan(r, &plan, &meshes, args.json)? {
            outln!("{v}")?;
        }
        // Every frame's camera is checked before any frame is drawn or written.
        let cameras = (0..frames)
            .map(|k| plan.check_camera(&camera_of(k), &format!("turntable frame {k}'s camera")))
            .collect::<shadelab::Result<Vec<_>>>()?;
        let mut prepared = if planar {
            None
        } else {
            Some(r.prepare_plan(plan, &meshes)?)
        };
        let steps = super::Steps::new(frames as usize, "frames");
        let (mut rendering, mut writing) = (0.0, 0.0);
        let mut view = scene.clone();
        for (k, camera) in (0..frames).zip(&cameras) {
            let t = std::time::Instant::now();
            let image = match prepared.as_mut() {
                Some(p) => {
                    r.set_view(p, camera)?;
                    r.read(p, false)?
                }
                None => {
                    view.camera = *camera.camera();
                    r.render(&view, &meshes)?
                }
            };
            super::check_log(&log)?;
            rendering += t.elapsed().as_secs_f64();
            let t = std::time::Instant::now();
            let path = path_of(k);
            output::write_png_with(&path, &image, &provenance)?;
            writing += t.elapsed().as_secs_f64();
            steps.step(&path.display().to_string());
        }
        steps.finish();
        let total = start.elapsed().as_secs_f64();
        let n = f64::from(frames);
        if !super::quiet() {
            errln!(
                "turntable: {} in {total:.2} s, {:.1} frames/s \
                 (render and read back {:.1} ms a frame, PNG {:.1} ms)",
                super::count(frames, "frame"),
                n / total,
                rendering / n * 1e3,
                writing / n * 1e3
            );
        }
        Ok(())
    })
}
