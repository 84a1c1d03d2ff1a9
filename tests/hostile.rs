//! Hostile input, as an attacker or a careless user gives it: every case is
//! bad input (exit 2, one `error:` line naming the place) or a system
//! failure (exit 1), never a panic, a hang, a partial or clobbered file.

mod common;

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::{shadelab, temp_dir};

/// Asserts exit status 2 with exactly one line of stderr, starting `error:`
/// and containing `expected`.
#[track_caller]
fn assert_bad_input(o: &std::process::Output, expected: &str) {
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    let first = stderr.lines().next().unwrap_or("");
    assert!(first.starts_with("error: "), "{stderr}");
    assert!(
        first.contains(expected),
        "expected {expected:?} in {stderr}"
    );
}

#[test]
fn counts_out_of_range_are_refused_at_parse_time() {
    let scene = "scenes/light-point.toml";
    for (args, expected) in [
        (vec!["bench", scene, "--frames", "0"], "--frames"),
        (
            vec!["bench", scene, "--frames", "18446744073709551615"],
            "--frames",
        ),
        (vec!["bench", scene, "--warmup", "99999999999"], "--warmup"),
        (vec!["study", "--frames", "0"], "--frames"),
        (vec!["gallery", "--columns", "0"], "--columns"),
        (vec!["gallery", "--cell", "4294967295"], "--cell"),
        (vec!["gallery", "--cell", "16000"], "--cell 16000"),
        (vec!["compare", scene, "--threshold", "NaN"], "threshold"),
        (vec!["compare", scene, "--threshold", "inf"], "threshold"),
        (vec!["compare", scene, "--threshold=-1"], "threshold"),
    ] {
        assert_bad_input(&shadelab(&args), expected);
    }
}

/// Runs `args` with a time limit: a hang is a failure, not a stuck test.
fn run_with_deadline(args: &[&str], limit: Duration) -> std::process::Output {
    let mut child = common::shadelab_command()
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > limit {
            child.kill().unwrap();
            panic!("{args:?} did not finish within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

#[test]
fn files_that_are_not_regular_files_are_refused_without_hanging() {
    let dir = temp_dir("fifo");
    let fifo = dir.join("scene.toml");
    let made = Command::new("mkfifo").arg(&fifo).status();
    assert!(made.is_ok_and(|s| s.success()), "mkfifo");
    let out = dir.join("out.png");
    let out = out.to_str().unwrap();
    let limit = Duration::from_secs(20);
    let o = run_with_deadline(&["render", fifo.to_str().unwrap(), "-o", out], limit);
    assert_bad_input(&o, "not a regular file");
    let o = run_with_deadline(&["render", "/dev/zero", "-o", out], limit);
    assert_bad_input(&o, "not a regular file");
    let o = run_with_deadline(&["render", dir.to_str().unwrap(), "-o", out], limit);
    assert_bad_input(&o, "a folder");
    // A mesh or material file that is a FIFO is refused at its line too.
    std::fs::write(
        dir.join("uses-fifo.toml"),
        "[[object]]\nmesh = \"mesh.obj\"\n",
    )
    .unwrap();
    let made = Command::new("mkfifo").arg(dir.join("mesh.obj")).status();
    assert!(made.is_ok_and(|s| s.success()));
    let scene = dir.join("uses-fifo.toml");
    let o = run_with_deadline(&["render", scene.to_str().unwrap(), "-o", out], limit);
    assert_bad_input(&o, "uses-fifo.toml:2:8: mesh file");
    let o = run_with_deadline(
        &["gallery", "-o", out, "--materials", "/dev/zero.mtl"],
        limit,
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(!Path::new(out).exists());
}

#[test]
fn a_scene_larger_than_the_limit_is_refused() {
    let dir = temp_dir("big");
    let scene = dir.join("big.toml");
    let size = shadelab::input::MAX_SCENE_BYTES + 1;
    let f = std::fs::File::create(&scene).unwrap();
    f.set_len(size).unwrap(); // sparse: no disk used
    let o = shadelab(&["render", scene.to_str().unwrap(), "-o", "x.png"]);
    assert_bad_input(&o, "larger than the limit of 16 MiB");
}

#[test]
fn the_output_never_replaces_an_input_or_follows_a_planted_link() {
    let dir = temp_dir("clobber");
    let scene = dir.join("s.png");
    std::fs::copy("scenes/light-point.toml", &scene).unwrap();
    let before = std::fs::read(&scene).unwrap();
    let s = scene.to_str().unwrap();
    let o = shadelab(&["render", s, "-o", s]);
    assert_bad_input(&o, "would replace an input");
    assert_eq!(
        std::fs::read(&scene).unwrap(),
        before,
        "the scene was changed"
    );
    // The same file under another name (a hard link) is the same input.
    let alias = dir.join("alias.png");
    std::fs::hard_link(&scene, &alias).unwrap();
    let o = shadelab(&["render", s, "-o", alias.to_str().unwrap()]);
    assert_bad_input(&o, "would replace an input");
    assert_eq!(std::fs::read(&scene).unwrap(), before);
    // The scene's environment image is an input too.
    let sky = dir.join("sky.png");
    std::fs::copy("scenes/sky.png", &sky).unwrap();
    let sky_before = std::fs::read(&sky).unwrap();
    let with_sky = dir.join("sky.toml");
    std::fs::write(
        &with_sky,
        "[environment]\nimage = \"sky.png\"\n[[object]]\nmesh = \"sphere\"\n",
    )
    .unwrap();
    let o = shadelab(&[
        "render",
        with_sky.to_str().unwrap(),
        "-o",
        sky.to_str().unwrap(),
    ]);
    assert_bad_input(&o, "would replace an input");
    assert_eq!(
        std::fs::read(&sky).unwrap(),
        sky_before,
        "the image was changed"
    );

    // A planted link where an old implementation put its temporary file
    // (`.NAME.PID.tmp`) or anywhere else: the render writes only its output.
    let victim = dir.join("victim.txt");
    std::fs::write(&victim, "keep me").unwrap();
    for guess in 0..64u32 {
        let link = dir.join(format!(".out.png.{guess}.tmp"));
        std::os::unix::fs::symlink(&victim, link).unwrap();
    }
    let out = dir.join("out.png");
    let Some(o) = render_small(&out) else {
        return;
    };
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "keep me");
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with(".shadelab-"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
}

/// Renders a bundled scene at 16x16 to `out`; `None` without a device.
fn render_small(out: &Path) -> Option<std::process::Output> {
    common::shadelab_gpu(&[
        "render",
        "scenes/light-point.toml",
        "-o",
        out.to_str().unwrap(),
        "--width",
        "16",
        "--height",
        "16",
    ])
}

#[test]
fn a_valid_long_output_name_still_works() {
    let dir = temp_dir("long-name");
    // 255 bytes is the longest file name: no room for a name-derived temporary.
    let name = format!("{}.png", "x".repeat(251));
    let out = dir.join(&name);
    let Some(o) = render_small(&out) else {
        return;
    };
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.exists());
}

#[test]
fn a_missing_output_folder_is_bad_input_before_rendering() {
    let o = shadelab(&[
        "render",
        "scenes/light-point.toml",
        "-o",
        "/nonexistent-folder/out.png",
    ]);
    assert_bad_input(&o, "does not exist");
}

#[test]
fn gallery_each_writes_nothing_when_cell_names_collide() {
    let dir = temp_dir("each-collide");
    let materials = dir.join("twins.toml");
    std::fs::write(
        &materials,
        "[\"my gold\"]\ndiffuse = [0.8, 0.6, 0.2]\n[my-gold]\ndiffuse = [0.2, 0.6, 0.8]\n",
    )
    .unwrap();
    let each = dir.join("cells");
    let out = dir.join("grid.png");
    let o = shadelab(&[
        "gallery",
        "-o",
        out.to_str().unwrap(),
        "--materials",
        materials.to_str().unwrap(),
        "--each",
        each.to_str().unwrap(),
    ]);
    // "my gold" and "my-gold" both make my-gold.png.
    assert_bad_input(&o, "would both be written");
    assert!(!out.exists() && !each.exists(), "nothing may be written");
    // A cell written where the grid goes (here through `.`) would replace it.
    std::fs::create_dir(&each).unwrap();
    let grid = each.join("ruby.png");
    let o = shadelab(&[
        "gallery",
        "-o",
        grid.to_str().unwrap(),
        "--materials",
        "ruby,jade",
        "--each",
        each.join(".").to_str().unwrap(),
    ]);
    assert_bad_input(&o, "the grid's own output");
    assert!(!grid.exists(), "nothing may be written");
}

#[test]
fn materials_files_are_known_by_their_extension_in_any_case() {
    let dir = temp_dir("upper-ext");
    let file = dir.join("M.TOML");
    std::fs::write(&file, "[custom]\ndiffuse = [0.5, 0.5, 0.5]\n[custom.x]\n").unwrap();
    let o = gallery_with_materials(&dir, &file);
    // Read as a file (its error names the file), not as a list of names.
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("M.TOML:"), "{stderr}");
    assert!(!stderr.contains("unknown material"), "{stderr}");
}

#[test]
fn errors_say_the_os_error_once_and_stay_on_one_line() {
    let o = shadelab(&["render", "scenes", "-o", "x.png"]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    let o = shadelab(&["render", "no-such-scene.toml", "-o", "x.png"]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(stderr.matches("os error 2").count(), 1, "{stderr}");

    let dir = temp_dir("escape");
    let scene = dir.join("s.toml");
    std::fs::write(&scene, "[[object]]\nmaterial = \"gold\\n\\u001b[31mred\"\n").unwrap();
    let o = shadelab(&["render", scene.to_str().unwrap(), "-o", "x.png"]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(
        !stderr.contains('\u{1b}'),
        "an escape reached the terminal: {stderr:?}"
    );
    assert!(
        stderr.contains("\\n") && stderr.contains("\\u{1b}"),
        "{stderr}"
    );

    // Warnings too: a material name from an OBJ file (printed on reading,
    // before any device is needed).
    std::fs::write(
        dir.join("m.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl \u{1b}[31mred\nf 1 2 3\n",
    )
    .unwrap();
    std::fs::write(&scene, "[[object]]\nmesh = \"m.obj\"\n").unwrap();
    let out = dir.join("warned.png");
    let o = shadelab(&[
        "render",
        scene.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("warning: ") && stderr.contains("\\u{1b}[31mred"),
        "{stderr}"
    );
    assert!(
        !stderr.contains('\u{1b}'),
        "an escape reached the terminal: {stderr:?}"
    );

    // `render --watch` says the OS error once too.
    let mut child = common::shadelab_command()
        .args(["render", "--watch", "no-such-scene.toml", "-o", "x.png"])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Its first attempt fails at once; it then waits for the file.
    std::thread::sleep(Duration::from_secs(3));
    child.kill().unwrap();
    let o = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(stderr.matches("os error 2").count(), 1, "{stderr}");
}

/// `--device` that matches none lists the devices on one line.
#[test]
fn an_unknown_device_is_one_line_listing_the_devices() {
    let Some(o) = common::shadelab_gpu(&[
        "render",
        "scenes/light-point.toml",
        "-o",
        "x.png",
        "--device",
        "99",
    ]) else {
        return;
    };
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(
        stderr.contains("no device matches --device 99; the devices are 0: "),
        "{stderr}"
    );
    assert!(!stderr.contains("\\n"), "{stderr}");
}

#[test]
fn a_closed_pipe_ends_quietly_and_a_full_disk_is_an_error() {
    let mut child = common::shadelab_command()
        .arg("materials")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // The reader goes away before the first line is written.
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{stderr}");
    assert!(stderr.is_empty(), "{stderr}");

    let Ok(full) = std::fs::OpenOptions::new().write(true).open("/dev/full") else {
        return;
    };
    let o = common::shadelab_command()
        .arg("materials")
        .stdout(full)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.starts_with("error: cannot write to standard output"),
        "{stderr}"
    );
}

/// Writes `text` as a scene in its own folder and renders it (no device is
/// reached: every case here is refused before one is needed).
fn render_scene_text(name: &str, text: &str) -> std::process::Output {
    render_in(&temp_dir(name), text)
}

/// Writes `text` as `s.toml` in `dir` and renders it to `dir/out.png`,
/// asserting that no image was written.
fn render_in(dir: &Path, text: &str) -> std::process::Output {
    let scene = dir.join("s.toml");
    std::fs::write(&scene, text).unwrap();
    let out = dir.join("out.png");
    let o = shadelab(&[
        "render",
        scene.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(!out.exists(), "{}: an image was written", dir.display());
    o
}

/// Runs the gallery with `--materials FILE`, writing into `dir`.
fn gallery_with_materials(dir: &Path, file: &Path) -> std::process::Output {
    shadelab(&[
        "gallery",
        "-o",
        dir.join("g.png").to_str().unwrap(),
        "--materials",
        file.to_str().unwrap(),
    ])
}

#[test]
fn work_over_the_budget_is_refused_at_the_object_before_building() {
    let start = Instant::now();
    let o = render_scene_text(
        "budget-plane",
        "[[object]]\nmesh = \"plane\"\nsubdivisions = 4096\nsubdivide = 8\n",
    );
    assert_bad_input(
        &o,
        "s.toml:1:1: a plane with subdivide = 8 makes 2199023255552 triangles",
    );
    let many: String = (0..40)
        .map(|i| format!("[[object]]\nsegments = 1024\ntranslate = [{i}.0, 0.0, 0.0]\n"))
        .collect();
    let o = render_scene_text("budget-spheres", &many);
    assert_bad_input(&o, "a sphere makes 1046528 triangles after the");
    // Refused in well under the time building would take.
    assert!(start.elapsed() < Duration::from_secs(30));
}

#[test]
fn values_that_overflow_the_gpus_floats_are_refused_at_their_place() {
    for (name, text, expected) in [
        (
            "shininess",
            "[[object]]\nmaterial = { shininess = 1e39 }\n",
            "s.toml:2:26: shininess 1e39 overflows",
        ),
        (
            "exponent",
            "[[light]]\ntype = \"spot\"\nexponent = 1e300\n",
            "s.toml:3:12: spot exponent 1e300 overflows",
        ),
        (
            "eye",
            "[camera]\neye = [1e39, 0.0, 1.0]\n",
            "s.toml:2:7: camera eye overflows",
        ),
        (
            "up",
            "[camera]\neye = [0.0, 0.0, 5.0]\nup = [0.0, 0.0, 0.0]\n",
            "s.toml:3:6: camera up must not be the zero vector",
        ),
        (
            "near",
            "[camera]\nnear = 1e-7\nfar = 100.0\n",
            "s.toml:2:8: far / near is 1.000e9",
        ),
        (
            "obj-vertex",
            "[[object]]\nmesh = \"m.obj\"\n",
            "m.obj:1:3: v: 1e39 is not finite",
        ),
        (
            "normals",
            "[[object]]\nmesh = \"n.obj\"\nnormals = \"file\"\n",
            "s.toml:1:1: normals = \"file\", but the OBJ mesh",
        ),
    ] {
        let dir = temp_dir(name);
        std::fs::write(dir.join("m.obj"), "v 1e39 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
        std::fs::write(dir.join("n.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
        assert_bad_input(&render_in(&dir, text), expected);
    }
    // The same checks hold for a camera the options move or the fit places.
    let dir = temp_dir("view-options");
    let scene = dir.join("s.toml");
    // Valid as written; the eye moved to -6e17 puts the light 1.1e18 away,
    // and --fov 1e-40 overflows the projection.
    let text =
        "[[object]]\nmesh = \"sphere\"\n[[light]]\ntype = \"point\"\nposition = [5e17, 0.0, 0.0]\n";
    std::fs::write(&scene, text).unwrap();
    let out = dir.join("out.png");
    for (option, value, expected) in [
        (
            "--fov",
            "1e-40",
            "s.toml:1:1: this object's matrices overflow or are singular seen from the camera the options give",
        ),
        (
            "--eye",
            "-6e17,0,0",
            "light 1 seen from the camera the options give: it is 1.10e18 units from the eye",
        ),
    ] {
        let args = [
            "render",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ];
        let o = shadelab(&[&args[..], &[option, value]].concat());
        assert_bad_input(&o, expected);
        assert!(!out.exists());
    }
    // A fit that places the eye where the object reaches past 1e18.
    let fitted = dir.join("fit.toml");
    let text =
        "[camera]\nfit = true\n[[light]]\ntype = \"directional\"\ndirection = [0.0, 0.0, 1.0]\n\
                [[object]]\nmesh = \"sphere\"\nscale = [1e37, 1e37, 1e37]\n";
    std::fs::write(&fitted, text).unwrap();
    let o = shadelab(&[
        "render",
        fitted.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_bad_input(
        &o,
        "fit.toml:6:1: seen from the camera fitted to the objects, this object reaches",
    );

    let dir = temp_dir("mtl-overflow");
    let mtl = dir.join("m.mtl");
    std::fs::write(&mtl, "newmtl a\nNs 1e39\n").unwrap();
    let o = gallery_with_materials(&dir, &mtl);
    assert_bad_input(&o, "m.mtl:2:4: Ns: 1e39 overflows");
}

#[test]
fn gallery_errors_name_the_options() {
    let o = shadelab(&["gallery", "--light-position", "1e39,0,0"]);
    assert_bad_input(&o, "--light-position");
}

/// A size the options give, over the device's limit, is blamed on the
/// options, not on the scene file's `width` and `height`.
#[test]
fn a_size_from_the_options_is_blamed_on_the_options() {
    let dir = temp_dir("size-options");
    let out = dir.join("out.png");
    let Some(o) = common::shadelab_gpu(&[
        "render",
        "scenes/light-point.toml",
        "-o",
        out.to_str().unwrap(),
        "--width",
        "65536",
        "--height",
        "16",
    ]) else {
        return;
    };
    assert_bad_input(
        &o,
        "--width, --height: image size 65536x16 exceeds this device's limit",
    );
    assert!(!out.exists());
}
