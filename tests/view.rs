//! `shadelab view` under Xvfb (Debian's `xvfb`) on lavapipe, with
//! validation (synchronization validation included) on: a scripted window
//! through an orbit, a resize, a reload and two edits of the scene file,
//! checked against `render` and against the X server's own framebuffer.
//! And what needs no display: `view` without one exits 1, and the binary
//! links no window-system library (winit loads them only when it opens a
//! window).

mod common;

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use common::{require_gpu, shadelab_exe, temp_dir};

/// Whether a missing Xvfb fails the test: as a missing device does
/// (`SHADELAB_REQUIRE_GPU`), unless `SHADELAB_REQUIRE_DISPLAY=0` (the GPU
/// bundle's runner, on a machine without Xvfb) says otherwise.
fn require_display() -> bool {
    match std::env::var("SHADELAB_REQUIRE_DISPLAY") {
        Ok(v) => v == "1",
        Err(_) => require_gpu(),
    }
}

/// A small lit scene: what the window shows at its `[output]` size.
const SCENE: &str = r#"
[output]
width = 96
height = 72
background = [0.1, 0.1, 0.15]

[camera]
eye = [0.0, 1.5, 4.0]
target = [0.0, 0.0, 0.0]
fov_y = 45.0

[[light]]
type = "point"
position = [2.0, 3.0, 3.0]
shadow = true

[[object]]
mesh = "sphere"
material = "ruby"
translate = [0.0, 0.5, 0.0]
scale = [0.5, 0.5, 0.5]

[[object]]
mesh = "plane"
material = "pearl"
scale = [3.0, 3.0, 3.0]
"#;

/// An X server of the test's own, on a display no other test process uses,
/// its screen's framebuffer in a file (`-fbdir`): what the X server shows,
/// read without any X client.
struct Xvfb {
    child: Child,
    display: String,
    screen: PathBuf,
}

impl Xvfb {
    /// `None` (skipped, with a note) where Xvfb is not installed and the
    /// tests do not require everything `.ci/install-deps` installs.
    fn start(dir: &Path) -> Option<Xvfb> {
        if !installed("Xvfb", "xvfb") {
            return None;
        }
        // `-displayfd 1`: Xvfb chooses a free display and writes its number
        // on stdout once it accepts connections.
        let mut child = Command::new("Xvfb")
            .args([
                "-displayfd",
                "1",
                "-screen",
                "0",
                "320x240x24",
                "-nolisten",
                "tcp",
                "-fbdir",
            ])
            .arg(dir)
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("start Xvfb");
        let stdout = child.stdout.take().unwrap();
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            let mut line = String::new();
            let _ = std::io::BufRead::read_line(&mut std::io::BufReader::new(stdout), &mut line);
            let _ = tx.send(line);
        });
        let line = rx
            .recv_timeout(Duration::from_secs(30))
            .expect("Xvfb did not start within 30 s");
        let number: u32 = line
            .trim()
            .parse()
            .unwrap_or_else(|_| panic!("Xvfb did not start (it printed {line:?})"));
        let display = format!(":{number}");
        Some(Xvfb {
            child,
            display,
            screen: dir.join("Xvfb_screen0"),
        })
    }

    /// The screen's pixels from (0, 0), `w` x `h`, as RGB.
    fn pixels(&self, w: u32, h: u32) -> Vec<[u8; 3]> {
        let bytes = std::fs::read(&self.screen).unwrap();
        let word = |i: usize| u32::from_be_bytes(bytes[i * 4..i * 4 + 4].try_into().unwrap());
        // XWD: a header of 25 big-endian words (its size first), the window
        // name, then `ncolors` 12-byte colours, then the rows.
        let (header, bits_per_pixel, line, byte_order) = (word(0), word(11), word(12), word(7));
        let (red_mask, green_mask, blue_mask, colors) = (word(14), word(15), word(16), word(19));
        assert_eq!(bits_per_pixel, 32, "a 24-bit screen stores 32 bits a pixel");
        let data = header as usize + colors as usize * 12;
        let channel = |p: u32, mask: u32| ((p & mask) >> mask.trailing_zeros()) as u8;
        let mut out = Vec::new();
        for y in 0..h as usize {
            for x in 0..w as usize {
                let at = data + y * line as usize + x * 4;
                let b: [u8; 4] = bytes[at..at + 4].try_into().unwrap();
                let p = if byte_order == 0 {
                    u32::from_le_bytes(b)
                } else {
                    u32::from_be_bytes(b)
                };
                out.push([
                    channel(p, red_mask),
                    channel(p, green_mask),
                    channel(p, blue_mask),
                ]);
            }
        }
        out
    }
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        stop(&mut self.child);
    }
}

/// Stops a server as its own exit would (SIGTERM: it removes its socket and
/// lock file), killing it if it has not gone within 5 s.
fn stop(child: &mut Child) {
    let _ = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status();
    let start = Instant::now();
    while child.try_wait().ok().flatten().is_none() {
        if start.elapsed() > Duration::from_secs(5) {
            let _ = child.kill();
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let _ = child.wait();
}

/// Runs `command` to its end, within `LIMIT` (killed and failed after).
fn output_within(command: &mut Command) -> std::process::Output {
    const LIMIT: Duration = Duration::from_secs(120);
    let mut child = command
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let read = |mut r: Box<dyn Read + Send>| {
        std::thread::spawn(move || {
            let mut bytes = Vec::new();
            let _ = r.read_to_end(&mut bytes);
            bytes
        })
    };
    let out = read(Box::new(child.stdout.take().unwrap()));
    let err = read(Box::new(child.stderr.take().unwrap()));
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > LIMIT {
            let _ = child.kill();
            panic!("{command:?} did not finish within {} s", LIMIT.as_secs());
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    std::process::Output {
        status,
        stdout: out.join().unwrap(),
        stderr: err.join().unwrap(),
    }
}

/// A Wayland compositor of the test's own: Weston's headless backend,
/// its socket in a runtime folder of the test's own.
struct Weston {
    child: Child,
    runtime: PathBuf,
    socket: String,
}

impl Weston {
    /// `None` (skipped, with a note) where Weston is not installed and the
    /// tests do not require everything `.ci/install-deps` installs.
    fn start(dir: &Path) -> Option<Weston> {
        if !installed("weston", "weston") {
            return None;
        }
        let runtime = dir.join("runtime");
        std::fs::create_dir_all(&runtime).unwrap();
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&runtime, std::fs::Permissions::from_mode(0o700)).unwrap();
        let socket = "shadelab-test".to_owned();
        let child = Command::new("weston")
            .args([
                "--backend=headless-backend.so",
                "--no-config",
                "--idle-time=0",
            ])
            .arg(format!("--socket={socket}"))
            .env("XDG_RUNTIME_DIR", &runtime)
            .env_remove("DISPLAY")
            .env_remove("WAYLAND_DISPLAY")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("start weston");
        let start = Instant::now();
        while !runtime.join(&socket).exists() {
            assert!(
                start.elapsed() < Duration::from_secs(20),
                "weston did not start"
            );
            std::thread::sleep(Duration::from_millis(50));
        }
        Some(Weston {
            child,
            runtime,
            socket,
        })
    }
}

impl Drop for Weston {
    fn drop(&mut self) {
        stop(&mut self.child);
    }
}

/// Whether `program` (Debian's `package`) is on PATH. Where it is not and
/// the tests do not require everything `.ci/install-deps` installs, the
/// test is skipped with a note; where they do, it fails.
fn installed(program: &str, package: &str) -> bool {
    if on_path(program) {
        return true;
    }
    assert!(
        !require_display(),
        "SHADELAB_REQUIRE_GPU=1 but {program} is not on PATH: run .ci/install-deps \
         (SHADELAB_REQUIRE_DISPLAY=0 skips the viewer's tests)"
    );
    eprintln!("skipped: no {program} (Debian: apt-get install {package})");
    false
}

/// Whether `program` is on PATH.
fn on_path(program: &str) -> bool {
    std::env::split_paths(&std::env::var_os("PATH").unwrap_or_default())
        .any(|d| d.join(program).is_file())
}

/// A PNG's size and RGB pixels.
fn rgb(path: &Path) -> (u32, u32, Vec<[u8; 3]>) {
    let image = image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgb8();
    let (w, h) = image.dimensions();
    (w, h, image.pixels().map(|p| p.0).collect())
}

/// The largest channel difference between two images of one size.
fn max_difference(a: &[[u8; 3]], b: &[[u8; 3]]) -> u8 {
    assert_eq!(a.len(), b.len(), "sizes");
    a.iter()
        .zip(b)
        .flat_map(|(p, q)| (0..3).map(move |c| p[c].abs_diff(q[c])))
        .max()
        .unwrap_or(0)
}

/// Waits up to 60 s for `path` to exist (the viewer writes it).
fn wait_for(path: &Path, viewer: &mut Child) {
    let start = Instant::now();
    while !path.exists() {
        if let Some(status) = viewer.try_wait().unwrap() {
            panic!(
                "the viewer exited ({status}) before writing {}",
                path.display()
            );
        }
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no {}",
            path.display()
        );
        std::thread::sleep(Duration::from_millis(25));
    }
    // Written whole: the grab's file is complete once it decodes.
    let start = Instant::now();
    while image::open(path).is_err() {
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "{} never decoded",
            path.display()
        );
        std::thread::sleep(Duration::from_millis(25));
    }
}

/// Replaces a file as an editor does: a new file renamed over it.
fn replace(path: &Path, text: &str) {
    let new = path.with_extension("new");
    std::fs::write(&new, text).unwrap();
    std::fs::rename(&new, path).unwrap();
}

/// Runs `shadelab` to completion with `args`, in `dir`, asserting success.
fn shadelab_in(dir: &Path, args: &[String]) {
    let o = Command::new(shadelab_exe())
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "shadelab {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// Starts `view scene.toml --validation` with `args`, in `dir`, on
/// `display`; its stderr arrives whole on the channel when it exits.
fn spawn_view(dir: &Path, display: &str, args: &[&str]) -> (Child, mpsc::Receiver<String>) {
    let mut viewer = Command::new(shadelab_exe())
        .args(["view", "scene.toml", "--validation"])
        .args(args)
        .current_dir(dir)
        .env("DISPLAY", display)
        .env_remove("WAYLAND_DISPLAY")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let (tx, lines) = mpsc::channel();
    let mut stderr = viewer.stderr.take().unwrap();
    std::thread::spawn(move || {
        let mut all = String::new();
        let _ = stderr.read_to_string(&mut all);
        let _ = tx.send(all);
    });
    (viewer, lines)
}

/// The screenshot (`scene-view-1.png`) is what its printed command renders
/// (of the scene as it was when the key was pressed: `original.toml`), at
/// the scene's `[output]` size, from a camera the script moved away from
/// the first frame's.
fn check_screenshot(dir: &Path, stdout: &str, first: &[[u8; 3]]) {
    let command = stdout
        .lines()
        .find(|l| l.starts_with("shadelab render "))
        .unwrap_or_else(|| panic!("no render command on stdout: {stdout}"));
    let mut args: Vec<String> = command
        .split_whitespace()
        .skip(1)
        .map(str::to_owned)
        .collect();
    for a in &mut args {
        if a == "scene.toml" {
            *a = "original.toml".into();
        } else if a == "scene-view-1.png" {
            *a = "again.png".into();
        }
    }
    assert!(args.iter().any(|a| a.starts_with("--eye=")), "{command}");
    assert!(
        args.iter().any(|a| a == "--shading=phong"),
        "key 3 is on the line: {command}"
    );
    shadelab_in(dir, &args);
    let (sw, sh, shot) = rgb(&dir.join("scene-view-1.png"));
    let (_, _, again) = rgb(&dir.join("again.png"));
    assert_eq!(
        (sw, sh),
        (96, 72),
        "the screenshot has the scene's [output] size"
    );
    assert!(
        max_difference(&shot, &again) <= 1,
        "the screenshot is what `{command}` writes"
    );
    assert!(
        max_difference(&shot, first) > 8,
        "the orbit moved the camera"
    );
}

/// The scripted viewer: its first frame is `render`'s image and what the X
/// server shows; through an orbit, a key, a resize and a reload it stays
/// free of validation messages; `s` writes the image its printed `render`
/// command writes; a broken edit keeps the last good frame and reports the
/// error; the edit that mends it is shown; `quit` exits 0.
#[test]
fn the_viewer_shows_what_render_writes_through_resize_reload_and_edits() {
    let dir = temp_dir("viewer");
    let Some(x) = Xvfb::start(&dir) else {
        return;
    };
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, SCENE).unwrap();
    // The scene as it was, for `render` to draw after the edits.
    std::fs::write(dir.join("original.toml"), SCENE).unwrap();
    std::fs::write(
        dir.join("script.txt"),
        "grab first.png\n\
         orbit 30 10\n\
         zoom 1\n\
         key 3\n\
         resize 64 48\n\
         grab resized.png\n\
         reload\n\
         key s\n\
         wait-reload\n\
         grab kept.png\n\
         wait-reload\n\
         grab mended.png\n\
         quit\n",
    )
    .unwrap();
    let (mut viewer, lines) = spawn_view(&dir, &x.display, &["--script", "script.txt"]);

    // The window's first frame, as presented and as the X server shows it.
    wait_for(&dir.join("first.png"), &mut viewer);
    // After the orbit, zoom, key and resize: the screenshot key, then the
    // script waits for an edit.
    wait_for(&dir.join("scene-view-1.png"), &mut viewer);
    let (w, h, resized) = rgb(&dir.join("resized.png"));
    assert_eq!((w, h), (64, 48), "the window took the script's size");
    let screen = x.pixels(w, h);
    assert_eq!(
        max_difference(&screen, &resized),
        0,
        "the X server shows the presented frame"
    );

    // A broken edit: the last good frame stays.
    replace(&scene, "[output\nwidth = 96\n");
    wait_for(&dir.join("kept.png"), &mut viewer);
    let (_, _, kept) = rgb(&dir.join("kept.png"));
    assert_eq!(
        max_difference(&kept, &resized),
        0,
        "the last good frame is kept"
    );
    // The mending edit: a new background is shown.
    replace(
        &scene,
        &SCENE.replace("[0.1, 0.1, 0.15]", "[0.6, 0.2, 0.1]"),
    );
    wait_for(&dir.join("mended.png"), &mut viewer);

    let status = viewer.wait().unwrap();
    let mut stdout = String::new();
    viewer
        .stdout
        .take()
        .unwrap()
        .read_to_string(&mut stdout)
        .unwrap();
    let stderr = lines.recv_timeout(Duration::from_secs(30)).unwrap();
    assert!(status.success(), "the viewer exits 0: {stderr}");
    assert!(
        !stderr.contains("validation:"),
        "validation messages: {stderr}"
    );
    assert!(
        stderr
            .lines()
            .any(|l| l.starts_with("error: ") && l.contains("scene.toml:1:")),
        "the broken edit's error, located, on stderr: {stderr}"
    );

    // The first frame is `render`'s image of the scene.
    shadelab_in(
        &dir,
        &[
            "render".into(),
            "original.toml".into(),
            "-o".into(),
            "rendered.png".into(),
        ],
    );
    let (fw, fh, first) = rgb(&dir.join("first.png"));
    let (rw, rh, rendered) = rgb(&dir.join("rendered.png"));
    assert_eq!(
        (fw, fh),
        (rw, rh),
        "the window opens at the scene's [output] size"
    );
    assert!(
        max_difference(&first, &rendered) <= 1,
        "the window shows render's pixels"
    );

    check_screenshot(&dir, &stdout, &first);

    // The mended scene's background.
    let (_, _, mended) = rgb(&dir.join("mended.png"));
    let corner = mended[0];
    assert!(
        corner
            .iter()
            .zip([153u8, 51, 26])
            .all(|(a, b)| a.abs_diff(b) <= 1),
        "the mended scene's background: {corner:?}"
    );
}

/// `validate` runs the presentation path where a display exists: a row of
/// its own with no message; and says it skipped it where none does.
#[test]
fn validate_checks_presentation_where_a_display_exists() {
    let dir = temp_dir("validate");
    let Some(x) = Xvfb::start(&dir) else {
        return;
    };
    std::fs::write(dir.join("scene.toml"), SCENE).unwrap();
    let run = |display: Option<&str>| {
        let mut c = Command::new(shadelab_exe());
        c.args(["validate", "scene.toml", "--json"])
            .current_dir(&dir)
            .env_remove("WAYLAND_DISPLAY");
        match display {
            Some(d) => c.env("DISPLAY", d),
            None => c.env_remove("DISPLAY"),
        };
        let o = output_within(&mut c);
        let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
        assert!(o.status.success(), "{stderr}");
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        v
    };
    let shown = run(Some(&x.display));
    assert_eq!(shown["presentation"], "ran", "{shown}");
    let rows = shown["rows"].as_array().unwrap();
    let present = rows
        .iter()
        .find(|r| r["mode"] == "present")
        .expect("a present row");
    assert_eq!(present["errors"], 0, "{present}");
    assert_eq!(present["warnings"], 0, "{present}");
    assert!(present["error"].is_null(), "{present}");
    let headless = run(None);
    assert!(
        headless["presentation"]
            .as_str()
            .is_some_and(|s| s.starts_with("skipped: no display")),
        "{headless}"
    );
    assert!(headless["rows"]
        .as_array()
        .unwrap()
        .iter()
        .all(|r| r["mode"] != "present"));
    // A display named but not there: the machine's failure (exit 1), not
    // the scene's.
    let o = output_within(
        Command::new(shadelab_exe())
            .args(["validate", "scene.toml"])
            .current_dir(&dir)
            .env("DISPLAY", ":4999")
            .env_remove("WAYLAND_DISPLAY"),
    );
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("the presentation path could not be validated"),
        "{stderr}"
    );
}

/// A mistake in the presentation path (a copy into the swapchain image
/// with no barrier out of UNDEFINED) is reported by the layers and fails
/// the viewer: the net covers presentation.
#[test]
fn a_presentation_mistake_fails_the_viewer() {
    let dir = temp_dir("present-fault");
    let Some(x) = Xvfb::start(&dir) else {
        return;
    };
    std::fs::write(dir.join("scene.toml"), SCENE).unwrap();
    std::fs::write(dir.join("script.txt"), "quit\n").unwrap();
    let o = output_within(
        Command::new(shadelab_exe())
            .args([
                "view",
                "scene.toml",
                "--validation",
                "--script",
                "script.txt",
            ])
            .current_dir(&dir)
            .env("DISPLAY", &x.display)
            .env_remove("WAYLAND_DISPLAY")
            .env("SHADELAB_INJECT_FAULT", "present-untransitioned"),
    );
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("validation: [Error]") && stderr.contains("VK_IMAGE_LAYOUT_UNDEFINED"),
        "{stderr}"
    );
    assert!(stderr.contains("validation message"), "{stderr}");
}

/// The mouse and keys as the X server delivers them (xdotool's XTEST
/// events, as a person's): a drag orbits, `3` switches to Phong shading,
/// `s` prints the `render` command of the moved view, `q` quits with 0.
#[test]
fn mouse_and_keys_reach_the_viewer() {
    let dir = temp_dir("input");
    let Some(x) = Xvfb::start(&dir) else {
        return;
    };
    if !installed("xdotool", "xdotool") {
        return;
    }
    std::fs::write(dir.join("scene.toml"), SCENE).unwrap();
    let (mut viewer, lines) = spawn_view(&dir, &x.display, &[]);
    let xdotool = |args: &[&str]| {
        let o = output_within(
            Command::new("xdotool")
                .args(args)
                .env("DISPLAY", &x.display),
        );
        assert!(
            o.status.success(),
            "xdotool {args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        String::from_utf8_lossy(&o.stdout).trim().to_owned()
    };
    // Until the window is mapped; with no window manager, the keyboard's
    // focus is given to it by hand; then a moment for its first frame.
    let window = xdotool(&[
        "search",
        "--sync",
        "--onlyvisible",
        "--name",
        "^shadelab - scene.toml",
    ]);
    xdotool(&["windowfocus", "--sync", &window]);
    std::thread::sleep(Duration::from_millis(500));
    xdotool(&[
        "mousemove",
        "48",
        "36",
        "mousedown",
        "1",
        "mousemove",
        "78",
        "36",
        "mouseup",
        "1",
    ]);
    xdotool(&["key", "3"]);
    xdotool(&["key", "s"]);
    xdotool(&["key", "q"]);
    let start = Instant::now();
    while viewer.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(60) {
            let _ = viewer.kill();
            panic!("the viewer did not quit on q");
        }
        std::thread::sleep(Duration::from_millis(25));
    }
    let status = viewer.wait().unwrap();
    let mut stdout = String::new();
    viewer
        .stdout
        .take()
        .unwrap()
        .read_to_string(&mut stdout)
        .unwrap();
    let stderr = lines.recv_timeout(Duration::from_secs(30)).unwrap();
    assert!(status.success(), "{stderr}");
    assert!(!stderr.contains("validation:"), "{stderr}");
    assert!(stderr.contains("view: phong shading"), "{stderr}");
    let command = stdout
        .lines()
        .find(|l| l.starts_with("shadelab render "))
        .unwrap_or_else(|| panic!("no render command: {stdout} {stderr}"));
    assert!(command.contains("--shading=phong"), "{command}");
    assert!(
        !command.contains("--eye=0,1.5,4 "),
        "the drag moved the eye: {command}"
    );
    assert!(dir.join("scene-view-1.png").is_file());
}

/// On Wayland (Weston, headless), as on X11: the first frame is `render`'s
/// image, a resize takes, a reload draws again, with no validation
/// message, and the viewer exits 0.
#[test]
fn the_viewer_on_wayland_shows_what_render_writes() {
    let dir = temp_dir("wayland");
    let Some(weston) = Weston::start(&dir) else {
        return;
    };
    std::fs::write(dir.join("scene.toml"), SCENE).unwrap();
    std::fs::write(
        dir.join("script.txt"),
        "grab first.png\norbit 20 5\nresize 64 48\ngrab resized.png\nreload\nquit\n",
    )
    .unwrap();
    let o = output_within(
        Command::new(shadelab_exe())
            .args([
                "view",
                "scene.toml",
                "--validation",
                "--script",
                "script.txt",
            ])
            .current_dir(&dir)
            .env_remove("DISPLAY")
            .env("XDG_RUNTIME_DIR", &weston.runtime)
            .env("WAYLAND_DISPLAY", &weston.socket),
    );
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    assert!(!stderr.contains("validation:"), "{stderr}");
    shadelab_in(
        &dir,
        &[
            "render".into(),
            "scene.toml".into(),
            "-o".into(),
            "rendered.png".into(),
        ],
    );
    let (fw, fh, first) = rgb(&dir.join("first.png"));
    let (rw, rh, rendered) = rgb(&dir.join("rendered.png"));
    assert_eq!(
        (fw, fh),
        (rw, rh),
        "the window opens at the scene's [output] size"
    );
    assert!(
        max_difference(&first, &rendered) <= 1,
        "the window shows render's pixels"
    );
    let (w, h, _) = rgb(&dir.join("resized.png"));
    assert_eq!((w, h), (64, 48), "the window took the script's size");
}

/// Without a display, `view` says so, suggests `render`, and exits 1.
#[test]
fn view_without_a_display_exits_1_and_suggests_render() {
    let dir = temp_dir("no-display");
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, SCENE).unwrap();
    let o = Command::new(shadelab_exe())
        .arg("view")
        .arg(&scene)
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(stderr.starts_with("error: "), "{stderr}");
    assert!(stderr.contains("needs a display"), "{stderr}");
    assert!(stderr.contains("shadelab render"), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "one line: {stderr}");
}

/// A bad script is a located input error (exit 2) before any window opens.
#[test]
fn a_bad_script_is_a_located_error() {
    let dir = temp_dir("bad-script");
    std::fs::write(dir.join("scene.toml"), SCENE).unwrap();
    std::fs::write(dir.join("script.txt"), "orbit 30 10\nresize 64 tall\n").unwrap();
    let o = Command::new(shadelab_exe())
        .args(["view", "scene.toml", "--script", "script.txt"])
        .current_dir(&dir)
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("script.txt:2:11: expected a size"),
        "{stderr}"
    );
}

/// The binary needs no window-system library to start: winit opens X11's
/// and Wayland's only when a window is opened, so `render`, `gallery` and
/// `validate` run where none is installed. (The Vulkan driver may link
/// them itself; lavapipe does, for its own presentation code.)
#[test]
fn the_binary_links_no_window_system_library() {
    let o = Command::new("readelf")
        .arg("-d")
        .arg(shadelab_exe())
        .output();
    let Ok(o) = o else {
        assert!(
            !require_gpu(),
            "no readelf (binutils): run .ci/install-deps"
        );
        eprintln!("skipped: no readelf");
        return;
    };
    let dynamic = String::from_utf8_lossy(&o.stdout);
    let needed: Vec<&str> = dynamic.lines().filter(|l| l.contains("(NEEDED)")).collect();
    assert!(
        !needed.is_empty(),
        "readelf lists the needed libraries: {dynamic}"
    );
    for lib in ["libX11", "libxcb", "libwayland", "libxkbcommon", "libGL"] {
        assert!(
            !needed.iter().any(|l| l.contains(lib)),
            "the binary links {lib}: {needed:#?}"
        );
    }
}
