//! The command line, one file per command; this module holds what several
//! share: the device options, the scene overrides, the one way a command
//! gets a renderer (`with_renderer`, which always drains and reports the
//! validation log), progress bars and the option value parsers.

/// `println!` that returns write errors (`StdoutError`) instead of
/// panicking: a closed pipe or a full disk is `main`'s to report.
macro_rules! outln {
    ($($arg:tt)*) => {
        $crate::cli::write_stdout(format_args!($($arg)*))
    };
}

pub mod bench;
pub mod color;
pub mod compare;
pub mod devices;
pub mod gallery;
pub mod materials;
pub mod render;
pub mod study;
pub mod validate;
pub mod view;
pub mod watch;

use std::fmt;
use std::io::Write;
use std::path::Path;

use shadelab::scene::{ColorSpace, OutputFormat, Shading, SpecularModel};
use shadelab::{MessageLog, ResolveMethod, Validation};
use shadelab::{Renderer, RendererOptions, Scene};

#[derive(clap::Args)]
pub struct DeviceArgs {
    /// Enable the Khronos validation layer (with synchronization validation).
    #[arg(long)]
    validation: bool,
    /// Device to use: its index or part of its name (see `shadelab devices`).
    #[arg(long, value_name = "N|NAME")]
    device: Option<String>,
    /// Print where the time went (instance, device, pipelines, upload, draw,
    /// readback, then the image file) on stderr.
    #[arg(long)]
    timings: bool,
}

impl DeviceArgs {
    /// No device option was given.
    pub fn is_empty(&self) -> bool {
        !self.validation && self.device.is_none() && !self.timings
    }

    fn options(&self, resolve: ResolveMethod) -> RendererOptions {
        RendererOptions {
            validation: if self.validation {
                Validation::STANDARD
            } else {
                Validation::OFF
            },
            device: self.device.clone(),
            resolve,
        }
    }
}

/// A failed write to stdout: `main` ends quietly on a closed pipe and
/// reports anything else (a full disk, say) with exit status 1.
#[derive(Debug)]
pub struct StdoutError(pub std::io::Error);

impl fmt::Display for StdoutError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "cannot write to standard output: {}", self.0)
    }
}

impl std::error::Error for StdoutError {}

/// A gate that failed (`compare --fail-over`): not an error of the input or
/// of the machine, so `main` exits with status 3.
#[derive(Debug)]
pub struct GateFailed(pub String);

impl fmt::Display for GateFailed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for GateFailed {}

/// One line to stdout (see `outln!`).
pub fn write_stdout(args: fmt::Arguments) -> Result<(), StdoutError> {
    let mut out = std::io::stdout().lock();
    out.write_fmt(args)
        .and_then(|()| out.write_all(b"\n"))
        .map_err(StdoutError)
}

/// A command's error as its `error:` line says it. The library's errors
/// carry their cause in their own text; printing the chain as well would
/// say an OS error twice. Input errors echo what the user gave: one line,
/// whatever it held (a device error may list the devices, one a line).
pub fn error_text(e: &anyhow::Error) -> String {
    match e.downcast_ref::<shadelab::Error>() {
        Some(err) if err.is_input() => one_line(&err.to_string()),
        Some(err) => err.to_string(),
        None => format!("{e:#}"),
    }
}

/// Control characters (a newline, an escape sequence) in a value echoed from
/// the input are shown escaped, so an error or warning stays one line and
/// never reaches the terminal as a command.
pub fn one_line(text: &str) -> String {
    text.chars()
        .map(|c| {
            if c.is_control() {
                c.escape_default().to_string()
            } else {
                c.to_string()
            }
        })
        .collect()
}

/// Flushes stdout at the end of a command, its error reported like a write's.
pub fn flush_stdout() -> Result<(), StdoutError> {
    std::io::stdout().flush().map_err(StdoutError)
}

/// Creates the renderer `device` asks for, runs `work` with it, then drops
/// it and reports every validation message it produced (those of its own
/// destruction included). Any message fails the command, so a command
/// writes its files after this returns, from what `work` gave back.
pub fn with_renderer<T>(
    device: &DeviceArgs,
    work: impl FnOnce(&mut Renderer) -> anyhow::Result<T>,
) -> anyhow::Result<T> {
    with_renderer_resolving(device, ResolveMethod::Subpass, work)
}

/// `with_renderer`, with the multisample resolve chosen: a command that
/// draws each scene many times takes `ResolveMethod::Attachment`.
pub fn with_renderer_resolving<T>(
    device: &DeviceArgs,
    resolve: ResolveMethod,
    work: impl FnOnce(&mut Renderer) -> anyhow::Result<T>,
) -> anyhow::Result<T> {
    let mut renderer = Renderer::new(&device.options(resolve))?;
    let log = renderer.log();
    inject_fault(&mut renderer)?;
    let result = work(&mut renderer);
    if device.timings {
        for (what, ms) in renderer.timings().phases() {
            errln!("timings: {what:<10} {ms:8.2} ms");
        }
    }
    drop(renderer);
    let reported = check_log(&log);
    let value = result?;
    reported?;
    Ok(value)
}

/// Runs `write` (encoding and writing the image files), timing it with `--timings`.
pub fn timed_write(
    device: &DeviceArgs,
    write: impl FnOnce() -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    let start = std::time::Instant::now();
    write()?;
    if device.timings {
        errln!(
            "timings: {:<10} {:8.2} ms",
            "image file",
            start.elapsed().as_secs_f64() * 1e3
        );
    }
    Ok(())
}

/// Fails, after printing them, if the validation layers said anything.
pub fn check_log(log: &MessageLog) -> anyhow::Result<()> {
    let messages = log.take();
    for m in &messages {
        errln!("validation: {m}");
    }
    if !messages.is_empty() {
        anyhow::bail!(
            "{}; no image written",
            count(messages.len() as u64, "validation message")
        );
    }
    Ok(())
}

/// `SHADELAB_INJECT_FAULT=wrong-image-layout` makes a deliberate API mistake
/// in every renderer (and `present-untransitioned` in the viewer's
/// presenter), so the tests can see each command report it. Only in builds
/// with the `fault-injection` feature (the test builds).
#[cfg(feature = "fault-injection")]
fn injected_fault() -> Option<shadelab::Fault> {
    use shadelab::Fault;
    Some(match std::env::var("SHADELAB_INJECT_FAULT").as_deref() {
        Ok("wrong-image-layout") => Fault::WrongImageLayout,
        Ok("unsynchronized-writes") => Fault::UnsynchronizedWrites,
        Ok("leak-buffer") => Fault::LeakBuffer,
        Ok("present-untransitioned") => Fault::PresentUntransitioned,
        _ => return None,
    })
}

#[cfg(feature = "fault-injection")]
fn inject_fault(renderer: &mut Renderer) -> anyhow::Result<()> {
    match injected_fault() {
        Some(fault) => Ok(renderer.inject_fault(fault)?),
        None => Ok(()),
    }
}

#[cfg(not(feature = "fault-injection"))]
fn inject_fault(_: &mut Renderer) -> anyhow::Result<()> {
    Ok(())
}

/// The viewer's share of `SHADELAB_INJECT_FAULT`: its presenter's faults.
#[cfg(feature = "fault-injection")]
fn inject_present_fault(presenter: &mut shadelab::Presenter) {
    if let Some(fault) = injected_fault() {
        presenter.inject_fault(fault);
    }
}

#[cfg(not(feature = "fault-injection"))]
fn inject_present_fault(_: &mut shadelab::Presenter) {}

/// Changes to a loaded scene.
#[derive(clap::Args, Default)]
pub struct Overrides {
    /// Override the image width in pixels.
    #[arg(long)]
    width: Option<u32>,
    /// Override the image height in pixels.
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
    format: Option<OutputFormat>,
    /// Ordered dithering before quantisation.
    #[arg(long)]
    dither: bool,
    /// Samples a pixel for anti-aliasing (multisampling): 1, 2, 4 or 8.
    #[arg(long, value_parser = parse_samples)]
    samples: Option<u32>,
    /// linear: the lighting result stored as is (legacy OpenGL); srgb: encoded as sRGB.
    #[arg(long, value_enum)]
    color_space: Option<ColorSpace>,
    /// Choose every object's shading and tessellation to keep the P99 error
    /// against the analytic reference within T (a fraction, or N/255).
    #[arg(long, value_name = "T", value_parser = parse_tolerance)]
    tolerance: Option<f64>,
    /// Print the frame's plan: what quality = "auto" chose for each object
    /// and why, then each object's and light's methods, the passes and the
    /// device memory, as the renderer executes them.
    #[arg(long)]
    explain: bool,
    /// Add a white directional light from the eye towards the target (the
    /// camera as the scene and the view options place it), as a viewer's
    /// headlight; a turntable keeps the first frame's.
    #[arg(long)]
    headlight: bool,
    #[command(flatten)]
    view: ViewArgs,
}

/// The camera, from the command line.
#[derive(clap::Args, Default)]
pub struct ViewArgs {
    /// Place the camera along its viewing direction so every object fills the view.
    #[arg(long)]
    fit: bool,
    /// The camera's position.
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_hyphen_values = true)]
    eye: Option<glam::DVec3>,
    /// The point the camera looks at.
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_hyphen_values = true)]
    target: Option<glam::DVec3>,
    /// The camera's up direction.
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_hyphen_values = true)]
    up: Option<glam::DVec3>,
    /// Vertical field of view in degrees (perspective cameras).
    #[arg(long, value_name = "DEG")]
    fov: Option<f64>,
    /// Place the eye at this azimuth around the target, at its distance: an
    /// absolute angle in degrees about up (0: +Z for up = +Y; 90: +X). The
    /// elevation stays the scene's eye's unless --elevation is given.
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    azimuth: Option<f64>,
    /// Place the eye at this elevation above the plane across up, around the
    /// target: an absolute angle in degrees (-90..90, exclusive). The azimuth
    /// stays the scene's eye's unless --azimuth is given.
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    elevation: Option<f64>,
}

impl ViewArgs {
    fn view(&self) -> shadelab::scene::View {
        shadelab::scene::View {
            eye: self.eye,
            target: self.target,
            up: self.up,
            fov: self.fov,
            azimuth: self.azimuth,
            elevation: self.elevation,
            fit: self.fit,
        }
    }
}

impl Overrides {
    /// No override was given.
    pub fn is_empty(&self) -> bool {
        let Overrides {
            width,
            height,
            shading,
            model,
            segments,
            format,
            dither,
            samples,
            color_space,
            tolerance,
            explain,
            headlight,
            view,
        } = self;
        width.is_none()
            && height.is_none()
            && shading.is_none()
            && model.is_none()
            && segments.is_none()
            && format.is_none()
            && !dither
            && samples.is_none()
            && color_space.is_none()
            && tolerance.is_none()
            && !explain
            && !headlight
            && view.view() == shadelab::scene::View::default()
    }

    /// Loads a scene, applies the overrides, then runs the quality pass.
    pub fn load(&self, path: &Path) -> shadelab::Result<Scene> {
        let mut scene = self.load_unresolved(path)?;
        self.resolve(&mut scene)?;
        Ok(scene)
    }

    /// `load` without the quality pass, which depends on the camera: for
    /// `view`, which moves it (`resolve` then runs for each camera).
    pub fn load_unresolved(&self, path: &Path) -> shadelab::Result<Scene> {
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
        if let Some(n) = self.samples {
            scene.output.samples = n;
        }
        if let Some(c) = self.color_space {
            scene.output.color_space = c;
        }
        if let Some(t) = self.tolerance {
            scene.set_auto_quality(t)?;
        }
        scene.set_view(&self.view.view())?;
        if self.headlight {
            scene.add_headlight()?;
        }
        Ok(scene)
    }

    /// The quality pass (`quality::resolve`) for the scene's camera, with
    /// its warnings printed, and its choices with `--explain`.
    pub fn resolve(&self, scene: &mut Scene) -> shadelab::Result<()> {
        let choices = shadelab::quality::resolve(scene)?;
        for w in &scene.warnings {
            warn(w);
        }
        if self.explain {
            if choices.is_empty() {
                errln!("quality: no object is auto (set quality = \"auto\" or --tolerance)");
            }
            for c in &choices {
                errln!("quality: {c}");
            }
        }
        Ok(())
    }

    /// `--explain` was given.
    pub fn explaining(&self) -> bool {
        self.explain
    }

    /// With `--explain`: the plan `renderer` made (`Renderer::plan`) and
    /// will execute, one block per object and light, then its passes and
    /// memory, on stderr; with `json`, nothing is printed and the plan is
    /// returned as JSON, for the command's own JSON output. A fit of the
    /// shadow maps' size (`quality = "auto"`) says what it measured.
    pub fn explain_plan(
        &self,
        renderer: &Renderer,
        plan: &shadelab::plan::FramePlan,
        meshes: &[shadelab::mesh::Mesh],
        json: bool,
    ) -> anyhow::Result<Option<serde_json::Value>> {
        if !self.explain {
            return Ok(None);
        }
        let explained = plan.explain(meshes);
        let fit = renderer.shadow_fit().filter(|_| plan.shadow_map_fitted);
        if json {
            let mut v = serde_json::to_value(&explained)?;
            v["shadow_fit"] = serde_json::to_value(fit)?;
            return Ok(Some(v));
        }
        for line in explained.to_string().lines() {
            errln!("plan: {line}");
        }
        let Some(fit) = fit else { return Ok(None) };
        for (size, share) in &fit.tried {
            errln!(
                "shadows: map {size} against {}: {:.3}% of covered pixels differ beyond the tolerance",
                size * 2,
                share * 100.0
            );
        }
        errln!(
            "shadows: maps of {} texels: the smallest whose estimated error (twice that) is within {}% of covered pixels",
            fit.chosen,
            shadelab::renderer::SHADOW_ERROR_SHARE * 100.0
        );
        Ok(None)
    }
}

/// What an image written by this command says about how it was made: the
/// colour space, the scene file and the command line.
pub fn provenance(scene: Option<&Path>, color_space: ColorSpace) -> shadelab::output::Provenance {
    let options: Vec<String> = std::env::args_os()
        .skip(1)
        .map(|a| {
            let a = a.to_string_lossy().into_owned();
            if a.contains(char::is_whitespace) {
                format!("{a:?}")
            } else {
                a
            }
        })
        .collect();
    shadelab::output::Provenance {
        color_space: Some(color_space),
        scene: scene.map(|p| p.display().to_string()),
        options: Some(format!("shadelab {}", options.join(" "))),
    }
}

/// Fails if `out` is a file the scene reads (the scene, its mesh files,
/// their material libraries and buffers): no output may replace one.
pub fn check_not_an_input(out: &Path, scene: &Scene) -> shadelab::Result<()> {
    let inputs = shadelab::mesh::inputs(scene);
    let inputs: Vec<&Path> = inputs.iter().map(std::path::PathBuf::as_path).collect();
    shadelab::output::check_not_input(out, &inputs)
}

static QUIET: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// `-q/--quiet`: no warnings, progress or summaries on stderr.
pub fn set_quiet(quiet: bool) {
    QUIET.store(quiet, std::sync::atomic::Ordering::Relaxed);
}

pub fn quiet() -> bool {
    QUIET.load(std::sync::atomic::Ordering::Relaxed)
}

static WARNINGS: std::sync::Mutex<Vec<String>> = std::sync::Mutex::new(Vec::new());

/// A warning (a control character escaped, as errors are), held until the
/// command has done its work (`flush_warnings`): a run that fails prints
/// its one error line and nothing else.
pub fn warn(text: &str) {
    if let Ok(mut held) = WARNINGS.lock() {
        held.push(one_line(text));
    }
}

/// Prints the warnings held, unless `--quiet`, and forgets them. A stderr
/// that cannot be written is ignored: there is nowhere left to say so.
pub fn flush_warnings() {
    let held = WARNINGS.lock().map(|mut h| std::mem::take(&mut *h));
    for w in held.unwrap_or_default() {
        if !quiet() {
            let _ = writeln!(std::io::stderr(), "warning: {w}");
        }
    }
}

/// Forgets the warnings held (a failed run's).
pub fn drop_warnings() {
    if let Ok(mut held) = WARNINGS.lock() {
        held.clear();
    }
}

/// Progress through a long run's steps, on stderr: a bar when stderr is a
/// terminal, else one line a step (`step k/N: what`), for logs and CI;
/// nothing with `--quiet`.
pub struct Steps {
    bar: Option<indicatif::ProgressBar>,
    total: usize,
    done: std::cell::Cell<usize>,
}

impl Steps {
    /// `total` steps of `what` ("scenes", "cells", "points").
    pub fn new(total: usize, what: &str) -> Steps {
        use std::io::IsTerminal;
        let bar = (std::io::stderr().is_terminal() && !quiet()).then(|| {
            let bar = indicatif::ProgressBar::new(total as u64);
            let style = indicatif::ProgressStyle::with_template(&format!(
                "{{bar:40}} {{pos}}/{{len}} {what} {{elapsed}} {{msg}}"
            ))
            .expect("valid template");
            bar.set_style(style);
            bar
        });
        Steps {
            bar,
            total,
            done: std::cell::Cell::new(0),
        }
    }

    /// Step k of N begins: `what` it is.
    pub fn step(&self, what: &str) {
        let k = self.done.get() + 1;
        self.done.set(k);
        match &self.bar {
            Some(bar) => {
                bar.set_position(k as u64 - 1);
                bar.set_message(what.to_owned());
            }
            None if quiet() => {}
            None => {
                let _ = writeln!(std::io::stderr(), "step {k}/{}: {what}", self.total);
            }
        }
    }

    /// Runs `f` (which prints to stdout) with the bar hidden, so a table
    /// printed as the run goes is not drawn over.
    pub fn suspend<R>(&self, f: impl FnOnce() -> R) -> R {
        match &self.bar {
            Some(bar) => bar.suspend(f),
            None => f(),
        }
    }

    /// The run is over: the bar is cleared.
    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

pub fn parse_vec3(s: &str) -> Result<glam::DVec3, String> {
    let parts: Vec<f64> = s
        .split(',')
        .map(|p| {
            p.trim()
                .parse::<f64>()
                .map_err(|_| format!("\"{p}\" is not a number"))
        })
        .collect::<Result<_, _>>()?;
    match parts.as_slice() {
        [x, y, z] if parts.iter().all(|v| shadelab::scene::schema::fits_f32(*v)) => {
            Ok(glam::DVec3::new(*x, *y, *z))
        }
        [_, _, _] => Err("components must be finite in the GPU's 32-bit floats".into()),
        _ => Err(format!(
            "expected X,Y,Z, found {} component(s)",
            parts.len()
        )),
    }
}

/// "1 frame", "3 frames": a count and its noun.
pub fn count(n: impl Into<u64>, noun: &str) -> String {
    match n.into() {
        1 => format!("1 {noun}"),
        n => format!("{n} {noun}s"),
    }
}

pub fn parse_color(s: &str) -> Result<glam::DVec3, String> {
    shadelab::color::parse(s).map_err(|e| e.to_string())
}

pub fn parse_samples(s: &str) -> Result<u32, String> {
    let n = s
        .trim()
        .parse::<u32>()
        .map_err(|_| format!("\"{s}\" is not 1, 2, 4 or 8"))?;
    shadelab::scene::check_samples(n)
}

fn parse_tolerance(s: &str) -> Result<f64, String> {
    let number = |t: &str| {
        t.trim()
            .parse::<f64>()
            .map_err(|_| format!("\"{s}\" is not a number or N/D"))
    };
    let value = match s.split_once('/') {
        Some((n, d)) => number(n)? / number(d)?,
        None => number(s)?,
    };
    shadelab::scene::check_tolerance(value).map_err(|e| format!("{s}: the tolerance {e}"))
}
