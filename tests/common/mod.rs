//! The one way GPU tests get a renderer: validation on (synchronization
//! validation included), and when the renderer is dropped, every message the
//! instance received (its own destruction and leak reports included) fails
//! the test. Without a device the test is skipped with a note, unless
//! SHADELAB_REQUIRE_GPU=1 (set in .ci/run) asks for one: then it fails.

#![allow(dead_code)]

use std::ops::{Deref, DerefMut};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use shadelab::{mesh, RenderedImage, Renderer, RendererOptions, Scene};
use shadelab::{MessageLog, Validation};

/// A fresh folder of this test process's own under the system's temp folder
/// (emptied if an earlier run left it), named for the test that uses it, and
/// removed when the test drops it (files worth keeping go to `kept_dir`).
pub fn temp_dir(name: &str) -> TempDir {
    let exe = std::env::current_exe().unwrap();
    let binary = exe.file_stem().unwrap().to_string_lossy();
    let dir = std::env::temp_dir().join(format!("shadelab-{binary}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    TempDir(dir)
}

/// A folder `temp_dir` made, removed with what it holds when dropped.
pub struct TempDir(PathBuf);

impl Deref for TempDir {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<std::ffi::OsStr> for TempDir {
    fn as_ref(&self) -> &std::ffi::OsStr {
        self.0.as_os_str()
    }
}

impl AsRef<Path> for TempDir {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Parses scene text (`name` names it in messages), panicking with the
/// located error if it does not parse.
#[track_caller]
pub fn parse(name: &str, text: &str) -> Scene {
    Scene::parse(Path::new(name), text).unwrap_or_else(|e| panic!("{e}"))
}

/// The `shadelab` binary these tests run: the one cargo built, or
/// `SHADELAB_EXE` where the tests run away from their build (the bundle of
/// `scripts/gpu-check`, on a machine with no Rust).
pub fn shadelab_exe() -> PathBuf {
    std::env::var_os("SHADELAB_EXE")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_BIN_EXE_shadelab")))
}

/// A folder for files tests keep after they end (failure images): cargo's
/// target/tmp, or the system's temp folder where that was left behind.
pub fn kept_dir(name: &str) -> PathBuf {
    let target = Path::new(env!("CARGO_TARGET_TMPDIR"));
    let base = if target.is_dir() {
        target.to_path_buf()
    } else {
        std::env::temp_dir().join("shadelab-tests")
    };
    base.join(name)
}

/// A command running the `shadelab` binary, with no display named: what
/// the tests check (`validate` adds its presentation row where a display
/// exists) is the same on a desktop as in CI. The viewer's tests name
/// their own.
pub fn shadelab_command() -> std::process::Command {
    let mut command = std::process::Command::new(shadelab_exe());
    command.env_remove("DISPLAY").env_remove("WAYLAND_DISPLAY");
    command
}

/// Runs the `shadelab` binary.
pub fn shadelab(args: &[&str]) -> std::process::Output {
    shadelab_command()
        .args(args)
        .output()
        .expect("run shadelab")
}

/// Runs a `shadelab` command that needs a device: `None` (the test is
/// skipped, with a note) when it exits 1 for want of one and none is required.
pub fn shadelab_gpu(args: &[&str]) -> Option<std::process::Output> {
    let o = shadelab(args);
    if o.status.code() == Some(1) && !require_gpu() {
        eprintln!("skipped: {}", String::from_utf8_lossy(&o.stderr).trim());
        return None;
    }
    Some(o)
}

/// Headless Chromium (Debian's `chromium`), for tests of pages; `None`
/// (the check skipped, with a note) where it is missing and the tests do
/// not require everything `.ci/install-deps` installs.
pub fn browser() -> Option<PathBuf> {
    let path = std::env::var_os("PATH").unwrap_or_default();
    let found = ["chromium", "chromium-browser", "google-chrome"]
        .iter()
        .flat_map(|name| std::env::split_paths(&path).map(move |d| d.join(name)))
        .find(|p| p.is_file());
    if found.is_none() {
        assert!(
            !require_gpu(),
            "SHADELAB_REQUIRE_GPU=1 but no chromium on PATH: run .ci/install-deps"
        );
        eprintln!("skipped: no chromium on PATH (Debian: apt-get install chromium)");
    }
    found
}

pub fn require_gpu() -> bool {
    std::env::var("SHADELAB_REQUIRE_GPU").is_ok_and(|v| v == "1")
}

/// A renderer whose validation messages fail the test.
pub struct Checked {
    renderer: Option<Renderer>,
    log: Arc<MessageLog>,
}

/// A validated renderer, or `None` (test skipped) when there is no device and none is required.
pub fn renderer() -> Option<Checked> {
    renderer_with(Validation::STANDARD)
}

pub fn renderer_with(validation: Validation) -> Option<Checked> {
    renderer_resolving(validation, shadelab::ResolveMethod::default())
}

/// A validated renderer that resolves multisampled frames by `resolve`.
pub fn renderer_resolving(
    validation: Validation,
    resolve: shadelab::ResolveMethod,
) -> Option<Checked> {
    let options = RendererOptions {
        validation,
        device: std::env::var("SHADELAB_DEVICE").ok(),
        resolve,
    };
    match Renderer::new(&options) {
        Ok(renderer) => {
            let log = renderer.log();
            Some(Checked {
                renderer: Some(renderer),
                log,
            })
        }
        Err(e) if require_gpu() => {
            panic!("SHADELAB_REQUIRE_GPU=1 but no validated Vulkan device: {e}")
        }
        Err(e) => {
            eprintln!("skipped: no validated Vulkan device ({e}); set SHADELAB_REQUIRE_GPU=1 to fail instead");
            None
        }
    }
}

impl Checked {
    /// Renders scene text (`name` names it in messages) and returns the image.
    pub fn render_text(&mut self, name: &str, text: &str) -> RenderedImage {
        self.render_scene(&parse(name, text))
    }

    pub fn render_scene(&mut self, scene: &Scene) -> RenderedImage {
        let meshes = mesh::build_all(scene).unwrap_or_else(|e| panic!("{e}"));
        self.render(scene, &meshes)
            .unwrap_or_else(|e| panic!("{e}"))
    }

    /// Drops the renderer now and returns every message it produced.
    pub fn finish(mut self) -> Vec<shadelab::Message> {
        drop(self.renderer.take());
        self.log.take()
    }
}

impl Deref for Checked {
    type Target = Renderer;
    fn deref(&self) -> &Renderer {
        self.renderer.as_ref().unwrap()
    }
}

impl DerefMut for Checked {
    fn deref_mut(&mut self) -> &mut Renderer {
        self.renderer.as_mut().unwrap()
    }
}

impl Drop for Checked {
    fn drop(&mut self) {
        drop(self.renderer.take());
        let messages = self.log.take();
        if !messages.is_empty() && !std::thread::panicking() {
            let list: Vec<String> = messages.iter().map(|m| m.to_string()).collect();
            panic!("{} validation message(s):\n{}", list.len(), list.join("\n"));
        }
    }
}

/// Asserts a pixel's RGB is within `tol` (0..255 units) of `expected` (0..1).
#[track_caller]
pub fn assert_rgb(image: &RenderedImage, x: u32, y: u32, expected: [f64; 3], tol: f64) {
    let p = image.pixel(x, y);
    for c in 0..3 {
        let want = expected[c] * 255.0;
        let got = f64::from(p[c]);
        assert!(
            (got - want).abs() <= tol,
            "pixel ({x}, {y}) channel {c}: got {got}, expected {want:.3} (from {:?}), tolerance {tol}",
            expected
        );
    }
}

/// Compares a GPU image (rendered with depth) against a reference over the
/// interior mask; on failure writes -actual, -expected and -diff PNGs under
/// target/ and panics with the figures. Returns the metrics.
#[track_caller]
pub fn assert_close(
    name: &str,
    gpu: &RenderedImage,
    reference: &shadelab::reference::Reference,
    threshold: f64,
    max_frac_over: f64,
) -> shadelab::reference::compare::Metrics {
    use shadelab::reference::compare;
    let (m, mask) = compare::against(gpu, reference, threshold);
    eprintln!("{name}: {m}");
    if m.frac_over > max_frac_over || m.pixels_compared == 0 {
        let dir = kept_dir("failures");
        let files = compare::write_failure_images(
            &dir,
            &name.replace(['/', ' '], "_"),
            gpu,
            &reference.image,
            &mask,
        )
        .expect("write failure images");
        panic!(
            "{name}: {:.4}% of {} pixels differ by more than {threshold}/255 (allowed {:.4}%); see {files:?}",
            m.frac_over * 100.0,
            m.pixels_compared,
            max_frac_over * 100.0
        );
    }
    m
}

/// A `shadelab` process a test talks to as it runs (`render --watch`):
/// its stderr's lines arrive on a channel, and it is killed if the test
/// ends before it does.
pub struct Spawned {
    pub child: std::process::Child,
    lines: std::sync::mpsc::Receiver<String>,
}

impl Spawned {
    /// Starts `shadelab` with `args` in `dir` (the current folder where `None`).
    pub fn new(args: &[&str], dir: Option<&Path>) -> Spawned {
        use std::io::BufRead;
        let mut command = shadelab_command();
        command.args(args).stderr(std::process::Stdio::piped());
        if let Some(dir) = dir {
            command.current_dir(dir);
        }
        let mut child = command.spawn().unwrap();
        let stderr = child.stderr.take().unwrap();
        let (tx, lines) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            for line in std::io::BufReader::new(stderr).lines() {
                let _ = tx.send(line.unwrap());
            }
        });
        Spawned { child, lines }
    }

    /// The next line of its stderr, within 30 s.
    pub fn next_line(&self) -> String {
        self.lines
            .recv_timeout(std::time::Duration::from_secs(30))
            .expect("a line from shadelab")
    }
}

impl Drop for Spawned {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
