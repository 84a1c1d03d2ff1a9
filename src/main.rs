//! The `shadelab` command line: parses arguments, calls the library, and maps
//! errors to exit codes (2 for bad input, 1 for Vulkan and machine failures).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use shadelab::scene::{Shading, SpecularModel};
use shadelab::vk::Validation;
use shadelab::{mesh, output, Error, Renderer, RendererOptions, Scene};

#[derive(Parser)]
#[command(
    name = "shadelab",
    version,
    about = "Renders the classic lighting pipeline with Vulkan, headless to PNG"
)]
#[command(arg_required_else_help = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(clap::Args)]
struct DeviceArgs {
    /// Enable the Khronos validation layer (with synchronization validation).
    #[arg(long)]
    validation: bool,
    /// Device to use: its index or part of its name (see `shadelab devices`).
    #[arg(long, value_name = "N|NAME")]
    device: Option<String>,
}

impl DeviceArgs {
    fn options(&self) -> RendererOptions {
        RendererOptions {
            validation: if self.validation {
                Validation::STANDARD
            } else {
                Validation::OFF
            },
            device: self.device.clone(),
        }
    }
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum ColourTo {
    Rgb,
    Hex,
    Hsv,
    Hsl,
    Cmyk,
    Xyz,
    All,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Against {
    Cpu,
    Analytic,
}

/// Changes to a loaded scene.
#[derive(clap::Args)]
struct Overrides {
    #[arg(long)]
    width: Option<u32>,
    #[arg(long)]
    height: Option<u32>,
    /// Override every object's shading.
    #[arg(long, value_enum)]
    shading: Option<Shading>,
    /// Override every object's specular model.
    #[arg(long, value_enum)]
    model: Option<SpecularModel>,
    /// Set every sphere's and torus's segments.
    #[arg(long)]
    segments: Option<u32>,
    /// Colour depth of the image.
    #[arg(long, value_enum)]
    format: Option<shadelab::scene::OutputFormat>,
    /// Ordered dithering before quantisation.
    #[arg(long)]
    dither: bool,
    /// linear: the lighting result stored as is (legacy OpenGL); srgb: encoded as sRGB.
    #[arg(long, value_enum)]
    color_space: Option<shadelab::scene::ColorSpace>,
    /// Choose every object's shading and tessellation to keep the P99 error
    /// against the analytic reference within T (a fraction, or N/255).
    #[arg(long, value_name = "T", value_parser = parse_tolerance)]
    tolerance: Option<f64>,
    /// Print what quality = "auto" chose for each object, and why.
    #[arg(long)]
    explain: bool,
}

impl Overrides {
    fn load(&self, path: &std::path::Path) -> shadelab::Result<Scene> {
        let mut scene = Scene::load(path)?;
        scene.set_size(self.width, self.height)?;
        if let Some(s) = self.shading {
            scene.set_shading(s);
        }
        if let Some(m) = self.model {
            scene.set_model(m);
        }
        if let Some(s) = self.segments {
            scene.set_segments(s)?;
        }
        if let Some(f) = self.format {
            scene.output.format = f;
        }
        scene.output.dither |= self.dither;
        if let Some(c) = self.color_space {
            scene.output.color_space = c;
        }
        if let Some(t) = self.tolerance {
            scene.set_auto_quality(t)?;
        }
        let choices = shadelab::quality::resolve(&mut scene);
        if self.explain {
            if choices.is_empty() {
                eprintln!("quality: no object is auto (set quality = \"auto\" or --tolerance)");
            }
            for c in &choices {
                eprintln!("quality: {c}");
            }
        }
        Ok(scene)
    }
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene file to a PNG.
    Render {
        scene: PathBuf,
        #[arg(short, long, value_name = "OUT.png")]
        output: PathBuf,
        #[command(flatten)]
        overrides: Overrides,
        #[command(flatten)]
        device: DeviceArgs,
    },
    /// Render a scene on the GPU and with a reference, and print how far apart they are.
    Compare {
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
        /// A pixel is "over" when a channel differs by more than this (0..255).
        #[arg(long, default_value_t = 2.0)]
        threshold: f64,
        #[command(flatten)]
        overrides: Overrides,
        #[command(flatten)]
        device: DeviceArgs,
    },
    /// Render the lecture's materials as a labelled grid of lit spheres.
    Gallery {
        #[arg(short, long, value_name = "OUT.png", default_value = "gallery.png")]
        output: PathBuf,
        /// Table names separated by commas, or a .toml or .mtl file of materials.
        #[arg(long, value_name = "LIST|FILE")]
        materials: Option<String>,
        #[arg(long, value_enum, default_value = "phong")]
        shading: Shading,
        #[arg(long, value_enum, default_value = "blinn-phong")]
        model: SpecularModel,
        #[arg(long, value_enum, default_value = "point")]
        light: shadelab::scene::LightType,
        /// The light's position (directional: the direction towards it), as X,Y,Z.
        #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, default_value = "2,3,4", allow_hyphen_values = true)]
        light_position: glam::DVec3,
        /// Cell size in pixels (the width is then cell x columns).
        #[arg(long, value_name = "PIXELS", conflicts_with = "width")]
        cell: Option<u32>,
        /// Image width in pixels.
        #[arg(long, default_value_t = 1024)]
        width: u32,
        #[arg(long, default_value_t = 6)]
        columns: u32,
        /// Background colour: R,G,B in 0..1 or #rrggbb.
        #[arg(long, value_name = "COLOUR", value_parser = parse_colour, default_value = "0,0,0")]
        background: glam::DVec3,
        /// Leave out the names, exponents and headings.
        #[arg(long)]
        no_labels: bool,
        /// One row per material, one column per variant.
        #[arg(long, value_enum)]
        compare: Option<shadelab::gallery::Axis>,
        /// Colour depth of the image.
        #[arg(long, value_enum, default_value = "rgba8")]
        format: shadelab::scene::OutputFormat,
        /// Ordered dithering before quantisation.
        #[arg(long)]
        dither: bool,
        /// Also write one PNG per cell into this folder.
        #[arg(long, value_name = "DIR")]
        each: Option<PathBuf>,
        #[command(flatten)]
        device: DeviceArgs,
    },
    /// Convert a colour between models: R,G,B (0..1), #rrggbb, hsv(H,S,V), hsl(H,S,L), cmyk(C,M,Y,K).
    Color {
        #[arg(allow_hyphen_values = true)]
        colour: String,
        #[arg(long, value_enum, default_value = "all")]
        to: ColourTo,
        #[arg(long)]
        json: bool,
    },
    /// Time a scene's frames: median, min and max GPU and wall ms per frame.
    Bench {
        scene: PathBuf,
        #[arg(long, default_value_t = 20)]
        frames: usize,
        #[arg(long, default_value_t = 3)]
        warmup: usize,
        /// Use the general pipeline (light count and kinds read at run time).
        #[arg(long)]
        general: bool,
        /// Time the specialised and the general pipeline side by side.
        #[arg(long, conflicts_with = "general")]
        against_general: bool,
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        overrides: Overrides,
        #[command(flatten)]
        device: DeviceArgs,
    },
    /// Sweep the methods for time and error against the analytic reference;
    /// write study.csv and charts.
    Study {
        #[arg(short, long, value_name = "DIR", default_value = "study")]
        output: PathBuf,
        /// Frames timed per point.
        #[arg(long, default_value_t = 7)]
        frames: usize,
        /// A small sweep (a few points of each kind).
        #[arg(long)]
        quick: bool,
        #[command(flatten)]
        device: DeviceArgs,
    },
    /// List the Vulkan devices, and why any cannot be used.
    Devices {
        #[arg(long)]
        validation: bool,
    },
    /// Print the lecture's material table with the exponents used.
    Materials,
    /// Render scenes in every shading mode under the validation layers and
    /// count the messages; exit status 0 only when there are none.
    Validate {
        /// Scene files or folders of them (default: scenes/).
        #[arg(value_name = "SCENE_OR_DIR")]
        paths: Vec<PathBuf>,
        /// Also run the best-practices checks.
        #[arg(long)]
        best_practices: bool,
        /// Also run GPU-assisted validation (shader instrumentation).
        #[arg(long)]
        gpu_assisted: bool,
        #[arg(long, value_name = "N|NAME")]
        device: Option<String>,
        /// Print one JSON object instead of the table.
        #[arg(long)]
        json: bool,
    },
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e)
            if e.kind() == clap::error::ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
                || !e.use_stderr() =>
        {
            e.exit()
        }
        Err(e) => {
            // One line, like every other error; clap's usage text follows on request.
            let text = e.to_string();
            let first = text
                .lines()
                .next()
                .unwrap_or("")
                .trim_start_matches("error: ");
            eprintln!("error: {first} (see 'shadelab --help')");
            return ExitCode::from(2);
        }
    };
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            let input = e.downcast_ref::<Error>().is_some_and(Error::is_input);
            ExitCode::from(if input { 2 } else { 1 })
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Render {
            scene,
            output,
            overrides,
            device,
        } => {
            output::check_png_path(&output)?;
            let scene = overrides.load(&scene)?;
            let meshes = mesh::build_all(&scene)?;
            let mut renderer = Renderer::new(&device.options())?;
            let log = renderer.log();
            let image = renderer.render(&scene, &meshes)?;
            drop(renderer);
            let messages = log.take();
            for m in &messages {
                eprintln!("validation: {m}");
            }
            if !messages.is_empty() {
                anyhow::bail!("{} validation message(s); no image written", messages.len());
            }
            output::write_png(&output, &image)?;
        }
        Command::Devices { validation } => {
            let v = if validation {
                Validation::STANDARD
            } else {
                Validation::OFF
            };
            let instance = shadelab::vk::Instance::new(v)?;
            let devices = shadelab::vk::enumerate(&instance)?;
            let chosen = shadelab::vk::choose(&devices, None).ok().map(|d| d.index);
            for d in &devices {
                let mark = if Some(d.index) == chosen { "*" } else { " " };
                println!(
                    "{mark} {}: {} ({}, Vulkan {}, driver {})",
                    d.index,
                    d.name,
                    d.kind_name(),
                    shadelab::vk::version_string(d.api_version),
                    d.driver
                );
                for why in &d.unsuitable {
                    println!("      unsuitable: {why}");
                }
            }
            if devices.is_empty() {
                println!("no Vulkan devices");
            }
        }
        Command::Gallery {
            output,
            materials,
            shading,
            model,
            light,
            light_position,
            cell,
            width,
            columns,
            background,
            no_labels,
            compare,
            format,
            dither,
            each,
            device,
        } => {
            use shadelab::gallery;
            output::check_png_path(&output)?;
            let materials = match materials {
                None => gallery::table_materials(),
                Some(m) if m.ends_with(".toml") || m.ends_with(".mtl") => {
                    shadelab::material_file::load(m.as_ref())?
                }
                Some(list) => gallery::named_materials(&list)?,
            };
            let variant_count = match compare {
                Some(shadelab::gallery::Axis::Model) => 2,
                Some(shadelab::gallery::Axis::Depth) => 4,
                Some(_) => 3,
                None => columns,
            };
            let options = gallery::Options {
                materials,
                shading,
                model,
                light,
                light_position,
                width: cell.map_or(width, |c| c * variant_count),
                columns,
                background,
                labels: !no_labels,
                compare,
                format,
                dither,
                ..gallery::Options::default()
            };
            if light_position.length() < 1e-12 {
                return Err(Error::Usage("--light-position must not be the origin".into()).into());
            }
            // Bad options are found before any device is needed.
            gallery::layout(&options)?;
            let mut renderer = Renderer::new(&device.options())?;
            let log = renderer.log();
            let (image, layout) = gallery::render(&mut renderer, &options)?;
            let mut singles = Vec::new();
            if let Some(dir) = &each {
                std::fs::create_dir_all(dir).map_err(|source| Error::Io {
                    path: dir.clone(),
                    source,
                })?;
                let bar = progress_bar(layout.cells.len() as u64, "cells");
                for cell in &layout.cells {
                    let m = &options.materials[cell.index].1;
                    let scene = gallery::cell_scene(&options, m, &cell.variant, layout.cell)?;
                    let single = renderer.render(&scene, &mesh::build_all(&scene)?)?;
                    singles.push((dir.join(gallery::cell_file_name(cell)), single));
                    bar.inc(1);
                }
                bar.finish_and_clear();
            }
            drop(renderer);
            check_log(&log)?;
            output::write_png(&output, &image)?;
            for (path, single) in &singles {
                output::write_png(path, single)?;
            }
        }
        Command::Compare {
            scene,
            against,
            diff,
            json,
            threshold,
            overrides,
            device,
        } => {
            use shadelab::reference::{analytic, compare, raster};
            if let Some(d) = &diff {
                output::check_png_path(d)?;
            }
            let path = scene;
            let scene = overrides.load(&path)?;
            let meshes = mesh::build_all(&scene)?;
            let ray_cast = scene
                .objects
                .iter()
                .any(|o| o.surface == shadelab::scene::Surface::RayCast);
            if against == Against::Cpu && ray_cast {
                return Err(shadelab::Error::Usage(format!(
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
            let mut renderer = Renderer::new(&device.options())?;
            let gpu = renderer.render_with_depth(&scene, &meshes)?;
            let (metrics, mask) = compare::against(&gpu, &reference, threshold);
            if let Some(d) = &diff {
                output::write_png(d, &compare::diff_image(&gpu, &reference.image, &mask))?;
            }
            let against_name = match against {
                Against::Cpu => "cpu",
                Against::Analytic => "analytic",
            };
            if json {
                let mut v = serde_json::to_value(metrics)?;
                v["scene"] = path.display().to_string().into();
                v["against"] = against_name.into();
                println!("{v}");
            } else {
                println!("{} against {against_name}: {metrics}", path.display());
            }
        }
        Command::Bench {
            scene,
            frames,
            warmup,
            general,
            against_general,
            json,
            overrides,
            device,
        } => {
            let path = scene;
            let mut scene = overrides.load(&path)?;
            if general {
                scene.lighting.specialize = false;
            }
            let meshes = mesh::build_all(&scene)?;
            let mut renderer = Renderer::new(&device.options())?;
            let device_name = renderer.device_info().name.clone();
            if against_general {
                let mut general = scene.clone();
                general.lighting.specialize = false;
                let both = shadelab::bench::interleaved(
                    &mut renderer,
                    &[(&scene, &meshes[..]), (&general, &meshes[..])],
                    frames,
                    warmup,
                )?;
                let ratio = both[1].gpu_ms.median / both[0].gpu_ms.median;
                if json {
                    println!(
                        "{}",
                        serde_json::json!({"scene": path.display().to_string(), "device": device_name,
                            "specialised": both[0], "general": both[1], "speedup": ratio})
                    );
                } else {
                    println!(
                        "{}: {} frames each, interleaved, on {device_name}",
                        path.display(),
                        frames
                    );
                    for (name, b) in [("specialised", &both[0]), ("general", &both[1])] {
                        println!(
                            "  {name:<12} gpu ms median {:8.3}  min {:8.3}  max {:8.3}",
                            b.gpu_ms.median, b.gpu_ms.min, b.gpu_ms.max
                        );
                    }
                    println!(
                        "  speed-up of the specialised pipeline: {ratio:.3}x (median GPU time)"
                    );
                }
                return Ok(());
            }
            let b = shadelab::bench::run(&mut renderer, &scene, &meshes, frames, warmup)?;
            if json {
                let mut v = serde_json::to_value(&b)?;
                v["scene"] = path.display().to_string().into();
                v["device"] = device_name.into();
                println!("{v}");
            } else {
                println!(
                    "{}: {} frames on {device_name}, {} triangles, {} pixels",
                    path.display(),
                    b.frames,
                    b.triangles,
                    b.pixels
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
            }
        }
        Command::Study {
            output,
            frames,
            quick,
            device,
        } => {
            use shadelab::{chart, study};
            let dir = study::output_dir(&output)?;
            let mut renderer = Renderer::new(&device.options())?;
            let log = renderer.log();
            let mut bar: Option<indicatif::ProgressBar> = None;
            let points = study::run(
                &mut renderer,
                &study::Options { frames, quick },
                |what, total| {
                    let b = bar.get_or_insert_with(|| progress_bar(total as u64, "points"));
                    b.set_message(what.to_owned());
                    b.inc(1);
                },
            )?;
            if let Some(b) = bar {
                b.finish_and_clear();
            }
            let device_name = renderer.device_info().name.clone();
            drop(renderer);
            check_log(&log)?;
            study::write_csv(&points, &dir.join("study.csv"))?;
            let charts = chart::all(&points, &dir)?;
            println!(
                "{} points on {device_name}: {}",
                points.len(),
                dir.join("study.csv").display()
            );
            for c in &charts {
                println!("  {}", c.display());
            }
            for (sweep, title) in [
                ("tessellation", "sphere"),
                ("subdivision", "square under a close light"),
            ] {
                let of: Vec<&study::Point> = points.iter().filter(|p| p.sweep == sweep).collect();
                println!("Pareto front, {title} (GPU ms, mean |d|, P99):");
                for i in study::pareto(&of) {
                    let p = of[i];
                    println!(
                        "  {:<28} segments {:>3} subdivide {} : {:8.3} ms  {:7.3}  {:4}",
                        p.method(),
                        p.segments,
                        p.subdivide,
                        p.gpu_ms,
                        p.mean_abs,
                        p.p99
                    );
                }
            }
        }
        Command::Validate {
            paths,
            best_practices,
            gpu_assisted,
            device,
            json,
        } => return validate(paths, best_practices, gpu_assisted, device, json),
        Command::Color { colour, to, json } => {
            let rgb = shadelab::color::parse(&colour).map_err(Error::Usage)?;
            print_colour(rgb, to, json)?;
        }
        Command::Materials => {
            println!(
                "{:<16} {:>26} {:>26} {:>26} {:>10} {:>9}",
                "name", "ambient", "diffuse", "specular", "shininess", "exponent"
            );
            let rgb = |c: [f64; 3]| format!("{} {} {}", c[0], c[1], c[2]);
            for e in shadelab::material::TABLE {
                println!(
                    "{:<16} {:>26} {:>26} {:>26} {:>10} {:>9}",
                    e.name,
                    rgb(e.ambient),
                    rgb(e.diffuse),
                    rgb(e.specular),
                    e.table_shininess,
                    e.exponent()
                );
            }
        }
    }
    Ok(())
}

fn validate(
    paths: Vec<PathBuf>,
    best_practices: bool,
    gpu_assisted: bool,
    device: Option<String>,
    json: bool,
) -> anyhow::Result<()> {
    use shadelab::validate;
    let paths = if paths.is_empty() {
        vec![PathBuf::from("scenes")]
    } else {
        paths
    };
    let paths = validate::scene_paths(&paths)?;
    let validation = Validation {
        best_practices,
        gpu_assisted,
        ..Validation::STANDARD
    };
    if !json {
        println!(
            "{:<44} {:<9} {:>6} {:>8} {:>11} {:>9}",
            "scene", "mode", "errors", "warnings", "performance", "time ms"
        );
    }
    let rows = validate::run(&paths, validation, device.as_deref(), |row| {
        if !json {
            println!(
                "{:<44} {:<9} {:>6} {:>8} {:>11} {:>9.1}",
                row.scene, row.mode, row.errors, row.warnings, row.performance_warnings, row.ms
            );
        }
    })?;
    let clean = rows.iter().all(validate::Row::clean);
    if json {
        let out = serde_json::json!({
            "best_practices": best_practices,
            "gpu_assisted": gpu_assisted,
            "synchronization": true,
            "clean": clean,
            "rows": rows,
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        let mut allowed = 0;
        for row in &rows {
            for m in &row.messages {
                if validate::allowed_reason(m).is_some() {
                    allowed += 1;
                } else {
                    eprintln!("{} [{}]: {m}", row.scene, row.mode);
                }
            }
        }
        let counted: usize = rows
            .iter()
            .map(|r| r.errors + r.warnings + r.performance_warnings)
            .sum();
        println!(
            "{} runs, {counted} messages ({allowed} allowed: see README, Validation)",
            rows.len()
        );
    }
    if !clean {
        anyhow::bail!("validation messages were reported");
    }
    Ok(())
}

/// Fails, after printing them, if the validation layers said anything.
fn check_log(log: &shadelab::vk::MessageLog) -> anyhow::Result<()> {
    let messages = log.take();
    for m in &messages {
        eprintln!("validation: {m}");
    }
    if !messages.is_empty() {
        anyhow::bail!("{} validation message(s); no image written", messages.len());
    }
    Ok(())
}

/// A progress bar on stderr, drawn only when stderr is a terminal.
fn progress_bar(len: u64, what: &str) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    if !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(len);
    let style = indicatif::ProgressStyle::with_template(&format!(
        "{{bar:40}} {{pos}}/{{len}} {what} {{elapsed}}"
    ))
    .expect("valid template");
    bar.set_style(style);
    bar
}

fn parse_vec3(s: &str) -> Result<glam::DVec3, String> {
    let parts: Vec<f64> = s
        .split(',')
        .map(|p| {
            p.trim()
                .parse::<f64>()
                .map_err(|_| format!("\"{p}\" is not a number"))
        })
        .collect::<Result<_, _>>()?;
    match parts.as_slice() {
        [x, y, z] if parts.iter().all(|v| v.is_finite()) => Ok(glam::DVec3::new(*x, *y, *z)),
        [_, _, _] => Err("components must be finite".into()),
        _ => Err(format!(
            "expected X,Y,Z, found {} component(s)",
            parts.len()
        )),
    }
}

fn parse_colour(s: &str) -> Result<glam::DVec3, String> {
    shadelab::color::parse(s).map_err(|e| e.to_string())
}

/// Prints `rgb` in the requested models, components separated by spaces.
fn print_colour(rgb: glam::DVec3, to: ColourTo, json: bool) -> anyhow::Result<()> {
    use shadelab::color;
    let v3 = |v: glam::DVec3| vec![v.x, v.y, v.z];
    let all: Vec<(&str, ColourTo, Option<Vec<f64>>)> = vec![
        ("rgb", ColourTo::Rgb, Some(v3(rgb))),
        ("hex", ColourTo::Hex, None),
        ("hsv", ColourTo::Hsv, Some(v3(color::rgb_to_hsv(rgb)))),
        ("hsl", ColourTo::Hsl, Some(v3(color::rgb_to_hsl(rgb)))),
        (
            "cmyk",
            ColourTo::Cmyk,
            Some(color::rgb_to_cmyk(rgb).to_vec()),
        ),
        // The input is sRGB-encoded, as colour pickers and hex codes are.
        (
            "xyz",
            ColourTo::Xyz,
            Some(v3(color::linear_srgb_to_xyz(color::srgb_to_linear(rgb)))),
        ),
    ];
    let wanted: Vec<_> = all
        .into_iter()
        .filter(|(_, k, _)| to == ColourTo::All || *k == to)
        .collect();
    let number = |x: f64| {
        let s = format!("{:.6}", x + 0.0);
        s.trim_end_matches('0').trim_end_matches('.').to_owned()
    };
    if json {
        let mut out = serde_json::Map::new();
        for (name, _, values) in &wanted {
            let v = match values {
                Some(v) => serde_json::json!(v
                    .iter()
                    .map(|x| (x * 1e6).round() / 1e6)
                    .collect::<Vec<_>>()),
                None => serde_json::json!(color::to_hex(rgb)),
            };
            out.insert((*name).to_owned(), v);
        }
        println!("{}", serde_json::Value::Object(out));
        return Ok(());
    }
    for (name, _, values) in &wanted {
        let text = match values {
            Some(v) => v.iter().map(|x| number(*x)).collect::<Vec<_>>().join(" "),
            None => color::to_hex(rgb),
        };
        if to == ColourTo::All {
            println!("{name:<5}{text}");
        } else {
            println!("{text}");
        }
    }
    Ok(())
}

fn parse_tolerance(s: &str) -> Result<f64, String> {
    let value = match s.split_once('/') {
        Some((n, d)) => {
            let n: f64 = n
                .trim()
                .parse()
                .map_err(|_| format!("\"{s}\" is not a number or N/D"))?;
            let d: f64 = d
                .trim()
                .parse()
                .map_err(|_| format!("\"{s}\" is not a number or N/D"))?;
            n / d
        }
        None => s
            .parse()
            .map_err(|_| format!("\"{s}\" is not a number or N/D"))?,
    };
    shadelab::scene::check_tolerance(value).map_err(|e| format!("{s}: the tolerance {e}"))
}
