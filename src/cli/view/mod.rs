//! `shadelab view`: a window on a scene, drawn by the same renderer,
//! shaders and scene options as `render`, and presented through a
//! swapchain (`shadelab::Presenter`).
//!
//! Each frame is drawn and read back as `render` draws it, then copied to
//! the window, so the window shows the PNG's pixels. A frame is drawn only
//! when something changed: the camera, an option, the window's size, or a
//! file the scene reads (watched as `render --watch` watches them). An edit
//! that breaks the scene keeps the last good frame and shows the error in
//! the title and on stderr.
//!
//! - `navigate`: what the mouse does to the camera;
//! - `scene`: the scene as the viewer's keys change it, and its frames;
//! - `script`: `--script FILE`, events for tests.

mod navigate;
mod scene;
mod script;

use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use shadelab::{MessageLog, PresentMode, Presented, Presenter, Renderer};
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop, EventLoopProxy};
use winit::keyboard::{Key, NamedKey};
use winit::window::{Window, WindowId};

use super::watch::{self, Folders, Stamps};
use super::{DeviceArgs, Overrides};
use scene::Viewed;
use script::Step;

#[derive(clap::Args)]
#[command(after_help = KEYS_HELP)]
pub struct Args {
    /// The scene file, as `render` takes it.
    scene: PathBuf,
    /// How frames wait for the display: fifo (one a refresh, never
    /// tearing; every surface has it), fifo-relaxed, mailbox or immediate
    /// (where the surface offers them).
    #[arg(long, value_enum, default_value = "fifo")]
    present_mode: PresentMode,
    /// Run the events in FILE (orbit, pan, zoom, point, key, resize,
    /// reload, grab, quit; one a line) in place of the mouse and keys, each
    /// once the frame before it is on the screen: for tests.
    #[arg(long, value_name = "FILE")]
    script: Option<PathBuf>,
    #[command(flatten)]
    overrides: Overrides,
    #[command(flatten)]
    device: DeviceArgs,
}

const KEYS_HELP: &str = "\
Mouse: drag to orbit, shift-drag or middle-drag to pan, wheel to zoom.
Keys:  1 2 3  flat, Gouraud, Phong shading     b  Phong / Blinn-Phong specular
       m      samples 1, 2, 4, 8               h  shadows on / off
       e      reflection and refraction on / off
       n p    the next / previous of the lecture's materials for the object
              under the cursor
       i      print each object's methods (as --explain does)
       s      write the view as the PNG `render` gives, and print that command
       f      fit the scene in view            r  back to the scene's camera
       q Esc  quit";

/// What wakes the event loop from outside: a watched folder changed.
#[derive(Debug, Clone)]
enum Wake {
    /// These paths changed.
    Changed(Vec<PathBuf>),
}

/// The largest first window, a side: the scene's `[output]` size is
/// clamped to it (X11 cannot make a window of 65536 pixels a side).
const MAX_WINDOW_SIDE: u32 = 16384;

/// How long a script's `resize` may wait for the window to take its size.
const RESIZE_WAIT: Duration = Duration::from_secs(10);

/// How long a script's `wait-reload` may wait for a change to be seen.
const RELOAD_WAIT: Duration = Duration::from_secs(20);

/// How long any other script step may take to reach the screen (a hidden
/// window, or a swapchain that never gives an image, fails the script
/// rather than hanging it).
const STEP_WAIT: Duration = Duration::from_secs(60);

/// The window and what draws into it. Fields drop in order: the presenter
/// (which holds the window's surface) before the window.
struct Gpu {
    presenter: Presenter,
    renderer: Renderer,
    log: Arc<MessageLog>,
    window: Window,
}

/// The file watch: the folders the inputs are in, and the inputs' stamps
/// as they were read.
struct Watch {
    watcher: notify::RecommendedWatcher,
    folders: Folders,
    inputs: Vec<PathBuf>,
    /// The inputs as the watcher names them (absolute).
    wanted: Vec<PathBuf>,
    seen: Stamps,
    /// A change was reported: reload once the inputs are still.
    due: Option<Instant>,
    poll_at: Instant,
}

/// What a viewer is asked: the scene, its options, the device's, and a
/// script in place of a person.
struct Asked<'a> {
    scene: &'a std::path::Path,
    overrides: &'a Overrides,
    options: shadelab::RendererOptions,
    mode: PresentMode,
    /// Print each validation message as it comes (else only collect it).
    print_messages: bool,
    /// `--timings`: at the end, the frames' median times.
    timings: bool,
    /// A script's resize the window does not take fails it (else it is
    /// noted, and the script goes on).
    strict_resize: bool,
}

struct App<'a> {
    args: Asked<'a>,
    viewed: Viewed,
    gpu: Option<Gpu>,
    watch: Option<Watch>,
    proxy: EventLoopProxy<Wake>,
    script: Option<VecDeque<Step>>,
    /// A script's `resize` waits for this size to be on the screen.
    awaiting: Option<((u32, u32), Instant)>,
    /// A script's `wait-reload` waits for more reloads than this.
    awaiting_reload: Option<(u32, Instant)>,
    /// A script's `grab`: the next frame presented goes to this file.
    grab: Option<PathBuf>,
    /// When the script's step under way began (each has `STEP_WAIT`), and
    /// the reload count then (what a `wait-reload` after it counts from).
    step_began: Option<(Instant, u32)>,
    /// The files the viewer wrote (grabs, screenshots): no reason to reload.
    written: std::collections::HashSet<PathBuf>,
    /// Something changed: draw a frame.
    dirty: bool,
    /// The window is hidden (`WindowEvent::Occluded`): nothing is drawn.
    occluded: bool,
    /// Where the cursor is, and the drag under way (its button, last point).
    cursor: (f64, f64),
    drag: Option<(MouseButton, (f64, f64))>,
    shift: bool,
    /// The validation messages so far.
    messages: Vec<shadelab::Message>,
    /// Each frame drawn: ms to draw and read it back, ms to present it.
    frame_ms: Vec<(f64, f64)>,
    failure: Option<anyhow::Error>,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let script = args.script.as_deref().map(script::read).transpose()?;
    let asked = Asked {
        scene: &args.scene,
        overrides: &args.overrides,
        options: args.device.options(shadelab::ResolveMethod::Attachment),
        mode: args.present_mode,
        print_messages: true,
        timings: args.device.timings,
        strict_resize: true,
    };
    // A bad scene is an input error before any window opens.
    let viewed = Viewed::load(&args.scene, &args.overrides)?;
    let messages = view(asked, viewed, script)?;
    if !messages.is_empty() {
        anyhow::bail!(
            "{}",
            super::count(messages.len() as u64, "validation message")
        );
    }
    Ok(())
}

/// Whether a display is named (DISPLAY or WAYLAND_DISPLAY): where none is,
/// no window can open.
pub fn has_display() -> bool {
    let set = |v: &str| std::env::var_os(v).is_some_and(|s| !s.is_empty());
    set("DISPLAY") || set("WAYLAND_DISPLAY")
}

/// `shadelab validate`'s presentation run: `scene` in a window under
/// `validation`, through a few frames, an orbit, a resize and a reload.
/// Returns the validation messages.
pub fn validate_presentation(
    scene: &std::path::Path,
    validation: shadelab::Validation,
    device: Option<String>,
) -> anyhow::Result<Vec<shadelab::Message>> {
    let overrides = Overrides::default();
    let asked = Asked {
        scene,
        overrides: &overrides,
        options: shadelab::RendererOptions {
            validation,
            device,
            resolve: shadelab::ResolveMethod::Attachment,
        },
        mode: PresentMode::Fifo,
        print_messages: false,
        timings: false,
        strict_resize: false,
    };
    let viewed = Viewed::load(scene, &overrides)?;
    let (w, h) = viewed.output_size();
    let script = vec![
        Step::Orbit(30.0, 10.0),
        Step::Resize((w / 2).max(1), (h / 2).max(1)),
        Step::Reload,
        Step::Zoom(1.0),
        Step::Quit,
    ];
    view(asked, viewed, Some(script))
}

/// Opens the viewer on `viewed` (the scene `args` names, loaded) and runs
/// it until it is closed (or its script quits); the validation messages it
/// received.
fn view(
    args: Asked,
    viewed: Viewed,
    script: Option<Vec<Step>>,
) -> anyhow::Result<Vec<shadelab::Message>> {
    let elsewhere = format!(
        "render the scene to a file instead: shadelab render {} -o out.png",
        args.scene.display()
    );
    if !has_display() {
        return Err(shadelab::Error::NoDevice(format!(
            "`shadelab view` needs a display, and neither DISPLAY nor WAYLAND_DISPLAY is set; {elsewhere}"
        ))
        .into());
    }
    let event_loop = EventLoop::<Wake>::with_user_event().build().map_err(|e| {
        shadelab::Error::NoDevice(format!("cannot open the display ({e}); {elsewhere}"))
    })?;
    event_loop.set_control_flow(ControlFlow::Wait);
    let mut app = App {
        args,
        viewed,
        gpu: None,
        watch: None,
        proxy: event_loop.create_proxy(),
        script: script.map(VecDeque::from),
        awaiting: None,
        awaiting_reload: None,
        grab: None,
        step_began: None,
        written: std::collections::HashSet::new(),
        dirty: true,
        occluded: false,
        cursor: (0.0, 0.0),
        drag: None,
        shift: false,
        messages: Vec::new(),
        frame_ms: Vec::new(),
        failure: None,
    };
    event_loop.run_app(&mut app)?;
    app.finish()
}

impl App<'_> {
    /// Opens the window, the renderer and the swapchain, and starts the
    /// file watch.
    fn open(&mut self, el: &ActiveEventLoop) -> anyhow::Result<()> {
        // The scene's size, within what a window may be (X11: 16 bits a
        // side); the frame follows the window.
        let (w, h) = self.viewed.output_size();
        let (w, h) = (w.min(MAX_WINDOW_SIDE), h.min(MAX_WINDOW_SIDE));
        let attributes = Window::default_attributes()
            .with_title(self.title(None))
            .with_inner_size(PhysicalSize::new(w, h));
        let window = el.create_window(attributes)?;
        let size = window.inner_size();
        let (mut renderer, mut presenter) = Renderer::for_window(
            &self.args.options,
            &window,
            (size.width, size.height),
            self.args.mode,
            self.script
                .as_ref()
                .is_some_and(|s| s.iter().any(|step| matches!(step, Step::Grab(_)))),
        )?;
        super::inject_fault(&mut renderer)?;
        super::inject_present_fault(&mut presenter);
        if !super::quiet() && self.args.print_messages {
            errln!(
                "view: {} on {}, {} in {} mode",
                self.args.scene.display(),
                renderer.device_info().name,
                presenter.format_name(),
                presenter.mode().name()
            );
        }
        let log = renderer.log();
        self.gpu = Some(Gpu {
            presenter,
            renderer,
            log,
            window,
        });
        self.start_watch()?;
        Ok(())
    }

    fn start_watch(&mut self) -> anyhow::Result<()> {
        let proxy = self.proxy.clone();
        let watcher = notify::recommended_watcher(move |event: notify::Result<notify::Event>| {
            if let Ok(e) = event {
                if watch::changes(&e) {
                    // The loop outlives the watcher; a send fails only at exit.
                    let _ = proxy.send_event(Wake::Changed(e.paths));
                }
            }
        })?;
        self.watch = Some(Watch {
            watcher,
            folders: Folders {
                watched: std::collections::HashMap::new(),
            },
            inputs: Vec::new(),
            wanted: Vec::new(),
            seen: Vec::new(),
            due: None,
            poll_at: Instant::now() + watch::POLL,
        });
        self.watch_inputs()
    }

    /// Watches what the scene now reads. A folder that cannot be watched
    /// is a warning: the poll still sees its files change.
    fn watch_inputs(&mut self) -> anyhow::Result<()> {
        let Some(w) = self.watch.as_mut() else {
            return Ok(());
        };
        w.inputs = self.viewed.inputs();
        w.seen = self.viewed.stamps().to_vec();
        w.wanted = w.inputs.iter().map(|p| watch::absolute(p)).collect();
        if let Err(e) = w.folders.add(&mut w.watcher, &w.wanted) {
            super::warn(&format!(
                "cannot watch the scene's folders ({e}); polling them"
            ));
        }
        Ok(())
    }

    fn title(&self, frame_ms: Option<f64>) -> String {
        let name = self.args.scene.file_name().map_or_else(
            || self.args.scene.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        );
        match (self.viewed.error(), frame_ms) {
            (Some(e), _) => format!("shadelab - {name} - error: {e}"),
            (None, Some(ms)) => format!("shadelab - {name} - {ms:.1} ms"),
            (None, None) => format!("shadelab - {name}"),
        }
    }

    /// Draws a frame if anything changed and shows it; with a script's
    /// `grab` pending, shows the last frame again and writes it.
    fn redraw(&mut self) -> anyhow::Result<()> {
        let Some(gpu) = self.gpu.as_mut() else {
            return Ok(());
        };
        if gpu.presenter.is_stale() {
            let size = gpu.window.inner_size();
            gpu.presenter.resize((size.width, size.height))?;
            self.dirty = true;
        }
        let size = gpu.presenter.extent();
        if size.0 == 0 || size.1 == 0 || self.occluded {
            // Minimised or hidden: nothing to draw until it is shown again.
            if self.grab.is_some() {
                anyhow::bail!("script: grab: the window is minimised or hidden");
            }
            return Ok(());
        }
        let start = Instant::now();
        let drawn = self.dirty && self.viewed.draw(&mut gpu.renderer, size);
        self.dirty = false;
        let Some(image) = self.viewed.shown() else {
            let title = self.title(None);
            self.gpu.as_ref().expect("open").window.set_title(&title);
            self.report()?;
            if self.grab.is_some() {
                anyhow::bail!(
                    "script: grab: no frame was drawn ({})",
                    self.viewed.error().unwrap_or("no error")
                );
            }
            return Ok(());
        };
        let drawn_ms = start.elapsed().as_secs_f64() * 1e3;
        let grab = self.grab.is_some();
        let (presented, grabbed) =
            gpu.presenter
                .present(&image.rgba, (image.width, image.height), grab)?;
        if presented != Presented::Shown {
            // Made again (or tried again) at the next redraw, which this asks
            // for: the frame drawn is kept, and presented then. (A frame
            // shown on a suboptimal swapchain asks for nothing: the
            // swapchain is made again before the next frame.)
            self.dirty = true;
            gpu.window.request_redraw();
        }
        if let (Some(path), Some(bytes)) = (self.grab.take_if(|_| grabbed.is_some()), grabbed) {
            let (w, h) = gpu.presenter.extent();
            image::save_buffer(&path, &bytes, w, h, image::ExtendedColorType::Rgba8)
                .map_err(|e| anyhow::anyhow!("{}: cannot write the grab: {e}", path.display()))?;
            self.written.insert(watch::absolute(&path));
        }
        let ms = drawn.then(|| start.elapsed().as_secs_f64() * 1e3);
        if let Some(ms) = ms {
            self.frame_ms.push((drawn_ms, ms - drawn_ms));
        }
        if let Some(ms) = ms {
            let title = self.title(Some(ms));
            self.gpu.as_ref().expect("open").window.set_title(&title);
        } else if self.viewed.error().is_some() {
            let title = self.title(None);
            self.gpu.as_ref().expect("open").window.set_title(&title);
        }
        self.report()
    }

    /// Prints the validation messages that came since the last report.
    fn report(&mut self) -> anyhow::Result<()> {
        if let Some(gpu) = &self.gpu {
            for m in gpu.log.take() {
                if self.args.print_messages {
                    errln!("validation: {m}");
                }
                self.messages.push(m);
            }
        }
        Ok(())
    }

    /// Asks for a frame.
    fn changed(&mut self) {
        self.dirty = true;
        if let Some(gpu) = &self.gpu {
            gpu.window.request_redraw();
        }
    }

    /// What a key does; whether the viewer should quit.
    fn press(&mut self, key: &str) -> anyhow::Result<bool> {
        let renderer = self.gpu.as_mut().map(|g| &mut g.renderer);
        match key {
            "q" | "Escape" => return Ok(true),
            "i" => {
                if let Some(r) = renderer {
                    self.viewed.explain(r);
                }
            }
            "s" => {
                if let Some(r) = renderer {
                    // A failure (a folder that cannot be written, say) is
                    // shown, and the viewer goes on.
                    match self.viewed.screenshot(r) {
                        Ok(path) => {
                            self.written.insert(watch::absolute(&path));
                        }
                        Err(e) => {
                            self.viewed.set_error(super::error_text(&e));
                            self.changed();
                        }
                    }
                }
                self.report()?;
            }
            "n" | "p" => {
                let step = if key == "n" { 1 } else { -1 };
                if self.viewed.next_material(self.cursor, step) {
                    self.changed();
                }
            }
            other => {
                if self.viewed.key(other) {
                    self.changed();
                }
            }
        }
        Ok(false)
    }

    /// Runs the script's next step, if it has one and the last is done.
    fn step_script(&mut self, el: &ActiveEventLoop) -> anyhow::Result<()> {
        let waiting_for_reload = self.awaiting_reload.is_some();
        if let Some((began, _)) = self.step_began {
            if !waiting_for_reload && began.elapsed() > STEP_WAIT {
                anyhow::bail!(
                    "script: a step did not reach the screen within {} s \
                     (is the window hidden, or does the swapchain give no image?)",
                    STEP_WAIT.as_secs()
                );
            }
        }
        if self.dirty || self.grab.is_some() {
            return Ok(());
        }
        if let Some((want, since)) = self.awaiting {
            let shown = self.gpu.as_ref().map(|g| g.presenter.extent());
            if shown == Some(want) && self.viewed.shown_size() == Some(want) {
                self.awaiting = None;
            } else if since.elapsed() > RESIZE_WAIT {
                let refused = format!(
                    "the window did not take the size {}x{} within {} s",
                    want.0,
                    want.1,
                    RESIZE_WAIT.as_secs()
                );
                if self.args.strict_resize {
                    anyhow::bail!("script: {refused}");
                }
                // `validate`: a window manager may keep a window's size.
                errln!("presentation: {refused} (a window manager's choice); going on");
                self.awaiting = None;
            } else {
                el.set_control_flow(ControlFlow::WaitUntil(
                    Instant::now() + Duration::from_millis(20),
                ));
                return Ok(());
            }
        }
        if let Some((count, since)) = self.awaiting_reload {
            if self.viewed.reloads() > count {
                self.awaiting_reload = None;
            } else if since.elapsed() > RELOAD_WAIT {
                anyhow::bail!(
                    "script: no change to the scene's files was seen within {} s",
                    RELOAD_WAIT.as_secs()
                );
            } else {
                return Ok(());
            }
        }
        let Some(step) = self.script.as_mut().and_then(VecDeque::pop_front) else {
            self.step_began = None;
            return Ok(());
        };
        // A `wait-reload` counts from when the step before it began: a
        // change made in answer to that step may be seen before this one.
        let counted_from = self
            .step_began
            .map_or(self.viewed.reloads(), |(_, reloads)| reloads);
        self.step_began = Some((Instant::now(), self.viewed.reloads()));
        let height = self.viewed.shown_size().map_or(1, |s| s.1);
        match step {
            Step::Orbit(az, el) => self.viewed.move_camera(|c| navigate::orbit(c, az, el)),
            Step::Pan(dx, dy) => self
                .viewed
                .move_camera(|c| navigate::pan(c, dx, dy, height)),
            Step::Zoom(n) => self.viewed.move_camera(|c| navigate::zoom(c, n)),
            Step::Point(x, y) => self.cursor = (x, y),
            Step::Key(k) => {
                if self.press(&k)? {
                    el.exit();
                }
            }
            Step::Resize(w, h) => {
                if let Some(gpu) = self.gpu.as_mut() {
                    // Applied at once (Wayland) there is no `Resized` event.
                    if let Some(size) = gpu.window.request_inner_size(PhysicalSize::new(w, h)) {
                        gpu.presenter.resize((size.width, size.height))?;
                    }
                }
                self.awaiting = Some(((w, h), Instant::now()));
            }
            Step::Reload => {
                self.viewed.reload(self.args.scene, self.args.overrides);
                self.watch_inputs()?;
            }
            Step::WaitReload => {
                self.awaiting_reload = Some((counted_from, Instant::now()));
            }
            Step::Grab(path) => self.grab = Some(path),
            Step::Quit => el.exit(),
        }
        self.changed();
        Ok(())
    }

    /// Reloads once a reported change has settled, and polls the inputs
    /// for what the watcher cannot report (a folder made again).
    fn poll_files(&mut self) -> anyhow::Result<()> {
        let Some(w) = self.watch.as_mut() else {
            return Ok(());
        };
        let now = Instant::now();
        let mut reload = false;
        if now >= w.poll_at {
            w.poll_at = now + watch::POLL;
            if w.folders.refresh(&mut w.watcher) || watch::stamps(&w.inputs) != w.seen {
                w.due.get_or_insert(now + watch::QUIET);
            }
        }
        if w.due.is_some_and(|due| now >= due) {
            w.due = None;
            // A scene that failed to load may name files not watched yet
            // (a texture still to be made): a change beside it reads it
            // again (`user_event` says which changes count).
            reload = watch::stamps(&w.inputs) != w.seen || self.viewed.load_failed();
        }
        if reload {
            self.viewed.reload(self.args.scene, self.args.overrides);
            self.watch_inputs()?;
            self.changed();
        }
        Ok(())
    }

    /// When the loop should wake next, with nothing else to do.
    fn next_wake(&self) -> ControlFlow {
        match &self.watch {
            Some(w) => {
                let at = w.due.map_or(w.poll_at, |d| d.min(w.poll_at));
                ControlFlow::WaitUntil(at)
            }
            None => ControlFlow::Wait,
        }
    }

    fn fail(&mut self, el: &ActiveEventLoop, e: anyhow::Error) {
        if self.failure.is_none() {
            self.failure = Some(e);
        }
        el.exit();
    }

    /// After the loop: the window and device gone, the messages.
    fn finish(mut self) -> anyhow::Result<Vec<shadelab::Message>> {
        let log = self.gpu.as_ref().map(|g| g.log.clone());
        self.gpu = None;
        if let Some(log) = log {
            for m in log.take() {
                if self.args.print_messages {
                    errln!("validation: {m}");
                }
                self.messages.push(m);
            }
        }
        if self.args.timings && !self.frame_ms.is_empty() {
            let median = |mut v: Vec<f64>| {
                v.sort_by(f64::total_cmp);
                v[v.len() / 2]
            };
            errln!(
                "timings: {} drawn; median {:.2} ms to draw and read back, {:.2} ms to present",
                super::count(self.frame_ms.len() as u64, "frame"),
                median(self.frame_ms.iter().map(|f| f.0).collect()),
                median(self.frame_ms.iter().map(|f| f.1).collect())
            );
        }
        match self.failure.take() {
            Some(e) => Err(e),
            None => Ok(self.messages),
        }
    }

    /// Mouse movement: orbit or pan while a button is held.
    fn cursor_moved(&mut self, x: f64, y: f64) {
        self.cursor = (x, y);
        let Some((button, last)) = self.drag else {
            return;
        };
        let (dx, dy) = (x - last.0, y - last.1);
        self.drag = Some((button, (x, y)));
        let height = self.viewed.shown_size().map_or(1, |s| s.1);
        let pan = button == MouseButton::Middle || self.shift;
        self.viewed.move_camera(|c| {
            if pan {
                navigate::pan(c, dx, dy, height)
            } else {
                navigate::orbit(
                    c,
                    -dx * navigate::DEGREES_PER_PIXEL,
                    dy * navigate::DEGREES_PER_PIXEL,
                )
            }
        });
        self.changed();
    }
}

/// A key's name as the script and `press` know it.
fn key_name(key: &Key) -> Option<String> {
    match key {
        Key::Named(NamedKey::Escape) => Some("Escape".into()),
        Key::Character(c) => Some(c.to_lowercase()),
        _ => None,
    }
}

impl ApplicationHandler<Wake> for App<'_> {
    fn resumed(&mut self, el: &ActiveEventLoop) {
        if self.gpu.is_none() {
            if let Err(e) = self.open(el) {
                self.fail(el, e);
                return;
            }
            self.changed();
        }
    }

    fn user_event(&mut self, _el: &ActiveEventLoop, Wake::Changed(paths): Wake) {
        let load_failed = self.viewed.load_failed();
        let Some(w) = self.watch.as_mut() else {
            return;
        };
        // A change to an input; or, while the scene does not load (and may
        // name files not watched yet), to anything in the watched folders
        // but what the viewer wrote itself.
        let relevant = paths
            .iter()
            .any(|p| w.wanted.contains(p) || (load_failed && !self.written.contains(p)));
        if relevant {
            // Wait for the files to be still (`QUIET`) before reading them.
            w.due = Some(Instant::now() + watch::QUIET);
        }
    }

    fn window_event(&mut self, el: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let result = match event {
            WindowEvent::CloseRequested => {
                el.exit();
                Ok(())
            }
            WindowEvent::Resized(_) => {
                if let Some(gpu) = self.gpu.as_mut() {
                    let size = gpu.window.inner_size();
                    let r = gpu.presenter.resize((size.width, size.height));
                    self.changed();
                    r.map_err(Into::into)
                } else {
                    Ok(())
                }
            }
            WindowEvent::RedrawRequested => self.redraw(),
            WindowEvent::Occluded(hidden) => {
                self.occluded = hidden;
                if !hidden {
                    self.changed();
                }
                Ok(())
            }
            WindowEvent::ModifiersChanged(m) => {
                self.shift = m.state().shift_key();
                Ok(())
            }
            WindowEvent::KeyboardInput { event, .. } if event.state == ElementState::Pressed => {
                match key_name(&event.logical_key) {
                    Some(k) => match self.press(&k) {
                        Ok(true) => {
                            el.exit();
                            Ok(())
                        }
                        Ok(false) => Ok(()),
                        Err(e) => Err(e),
                    },
                    None => Ok(()),
                }
            }
            WindowEvent::CursorMoved { position, .. } => {
                self.cursor_moved(position.x, position.y);
                Ok(())
            }
            WindowEvent::MouseInput { state, button, .. } => {
                self.drag = (state == ElementState::Pressed).then_some((button, self.cursor));
                Ok(())
            }
            WindowEvent::MouseWheel { delta, .. } => {
                let steps = match delta {
                    MouseScrollDelta::LineDelta(_, y) => f64::from(y),
                    MouseScrollDelta::PixelDelta(p) => p.y / 40.0,
                };
                self.viewed.move_camera(|c| navigate::zoom(c, steps));
                self.changed();
                Ok(())
            }
            _ => Ok(()),
        };
        if let Err(e) = result {
            self.fail(el, e);
        }
    }

    fn about_to_wait(&mut self, el: &ActiveEventLoop) {
        el.set_control_flow(self.next_wake());
        let result = self.poll_files().and_then(|()| self.step_script(el));
        if let Err(e) = result {
            self.fail(el, e);
        }
    }
}
