//! The `shadelab` binary end to end: bad input ends with exit status 2 and one
//! `error:` line naming the file and line:column (an option clap rejects
//! keeps clap's whole message), no panic and no output file;
//! a missing Vulkan driver ends with exit status 1 and says what to install.

mod common;

use std::path::Path;

use common::{shadelab, shadelab_gpu};

use common::temp_dir;

/// Renders `scene_text` (written to a scene file in its own folder) and checks it is
/// rejected as bad input with `expected` in its one error line.
#[track_caller]
fn assert_rejected(name: &str, scene_text: &str, extra: &[&str], expected: &str) {
    let dir = temp_dir(name);
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, scene_text).unwrap();
    let out = dir.join("out.png");
    assert_bad_input(&scene, &out, extra, expected);
}

#[track_caller]
fn assert_bad_input(scene: &Path, out: &Path, extra: &[&str], expected: &str) {
    let mut args = vec![
        "render",
        scene.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = shadelab(&args);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "stderr: {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    let lines: Vec<&str> = stderr.lines().collect();
    // One line, but for an option clap rejects: its whole message follows
    // (the valid values, a suggestion, where to find the usage).
    let from_clap = stderr.contains("For more information, try '--help'.");
    assert!(
        lines.len() == 1 || from_clap,
        "one error line expected: {stderr}"
    );
    assert!(lines[0].starts_with("error: "), "{stderr}");
    assert!(
        lines[0].contains(expected),
        "expected {expected:?} in {stderr}"
    );
    assert!(!out.exists(), "no output file on error");
    let leftovers: Vec<_> = std::fs::read_dir(out.parent().unwrap())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
}

#[test]
fn no_arguments_prints_help() {
    let o = shadelab(&[]);
    let all = String::from_utf8_lossy(&o.stdout).to_string() + &String::from_utf8_lossy(&o.stderr);
    assert!(all.contains("Usage: shadelab"), "{all}");
    assert!(all.contains("render"), "{all}");
}

#[test]
fn a_missing_scene_file() {
    let dir = temp_dir("missing");
    assert_bad_input(
        &dir.join("nope.toml"),
        &dir.join("out.png"),
        &[],
        "nope.toml: No such file",
    );
}

#[test]
fn a_toml_syntax_error() {
    assert_rejected(
        "syntax",
        "[output]\nwidth = 10\nheight = 5 5\n",
        &[],
        "scene.toml:3:12:",
    );
}

#[test]
fn an_unknown_key() {
    assert_rejected(
        "key",
        "[camera]\nfov = 30.0\n",
        &[],
        "scene.toml:2:1: unknown field `fov`",
    );
}

#[test]
fn an_unknown_material_suggests_the_nearest() {
    assert_rejected(
        "material",
        "[[object]]\nmaterial = \"white plastik\"\n",
        &[],
        "scene.toml:2:12: unknown material \"white plastik\"; did you mean \"white plastic\"?",
    );
}

#[test]
fn a_wrong_type() {
    assert_rejected(
        "type",
        "[lighting]\nlocal_viewer = \"yes\"\n",
        &[],
        "scene.toml:2:16:",
    );
}

#[test]
fn nan_and_inf() {
    assert_rejected(
        "nan",
        "[[object]]\ntranslate = [nan, 0.0, 0.0]\n",
        &[],
        "scene.toml:2:13: expected a finite number",
    );
    assert_rejected(
        "inf",
        "[[light]]\nposition = [0.0, -inf, 0.0]\n",
        &[],
        "scene.toml:2:12: expected a finite number",
    );
}

#[test]
fn a_negative_size() {
    assert_rejected(
        "negative",
        "[output]\nwidth = -640\n",
        &[],
        "scene.toml:2:9:",
    );
    assert_rejected(
        "zero-option",
        "",
        &["--width", "0"],
        "--width must be between 1",
    );
    assert_rejected(
        "negative-option",
        "",
        &["--height=-3"],
        "invalid value '-3' for '--height",
    );
}

#[test]
fn zero_attenuation() {
    assert_rejected(
        "att",
        "[[light]]\nattenuation = [0, 0, 0]\n",
        &[],
        "scene.toml:2:15: attenuation",
    );
}

#[test]
fn an_obj_index_out_of_range() {
    let dir = temp_dir("obj");
    std::fs::write(
        dir.join("bad.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 4\n",
    )
    .unwrap();
    std::fs::write(dir.join("scene.toml"), "[[object]]\nmesh = \"bad.obj\"\n").unwrap();
    assert_bad_input(
        &dir.join("scene.toml"),
        &dir.join("out.png"),
        &[],
        "bad.obj:5:7: face vertex index 4 is out of range",
    );
}

#[test]
fn an_output_that_is_not_png() {
    let dir = temp_dir("ext2");
    std::fs::write(dir.join("scene.toml"), "").unwrap();
    assert_bad_input(
        &dir.join("scene.toml"),
        &dir.join("out.jpg"),
        &[],
        "output must be a .png file",
    );
}

#[test]
fn a_size_beyond_the_device_limit() {
    // Beyond the scene's own bound: rejected before any device is needed.
    assert_rejected(
        "huge",
        "[output]\nwidth = 100000\n",
        &[],
        "scene.toml:2:9: width must be between 1 and 65536",
    );
    // Within it but beyond lavapipe's 16384 (and most GPUs' 32768): the device says no.
    if common::shadelab_command()
        .arg("devices")
        .output()
        .is_ok_and(|o| o.status.success())
    {
        assert_rejected(
            "device-limit",
            "[output]\nwidth = 65536\nheight = 1\n",
            &[],
            "exceeds this device's limit",
        );
    }
}

#[test]
fn no_vulkan_driver_exits_1_and_says_what_to_install() {
    let dir = temp_dir("no-driver");
    std::fs::write(dir.join("scene.toml"), "[output]\nwidth = 8\nheight = 8\n").unwrap();
    let out = dir.join("out.png");
    let o = common::shadelab_command()
        .args([
            "render",
            dir.join("scene.toml").to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ])
        .env("VK_ICD_FILENAMES", dir.join("no-such-icd.json"))
        .env("VK_DRIVER_FILES", dir.join("no-such-icd.json"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(stderr.starts_with("error: "), "{stderr}");
    assert!(
        stderr.contains("apt-get install mesa-vulkan-drivers"),
        "{stderr}"
    );
    assert!(!out.exists());
}

#[test]
fn a_bundled_scene_renders_under_validation() {
    let dir = temp_dir("ok");
    let out = dir.join("out.png");
    let Some(o) = shadelab_gpu(&[
        "render",
        "scenes/flat-gouraud-phong.toml",
        "-o",
        out.to_str().unwrap(),
        "--width",
        "90",
        "--height",
        "40",
        "--validation",
    ]) else {
        return;
    };
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    assert!(
        stderr.is_empty(),
        "no validation messages expected: {stderr}"
    );
    let img = image::open(&out).unwrap();
    assert_eq!((img.width(), img.height()), (90, 40));
}

#[test]
fn materials_prints_the_table_with_exponents() {
    let o = shadelab(&["materials"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success());
    assert_eq!(text.lines().count(), 25);
    let emerald = text.lines().nth(1).unwrap();
    assert!(
        emerald.starts_with("emerald") && emerald.trim_end().ends_with("76.800"),
        "{emerald}"
    );
    assert!(text.lines().last().unwrap().starts_with("yellow rubber"));
    // Aligned: every row as long as the header, each column starting
    // where the header's does.
    let lines: Vec<&str> = text.lines().collect();
    for l in &lines[1..] {
        assert_eq!(l.len(), lines[0].len(), "{l}");
        for column in ["ambient", "diffuse", "specular"] {
            let at = lines[0].find(column).unwrap();
            assert_eq!(&l[at - 1..at], " ", "{column} in {l}");
            assert_ne!(&l[at..=at], " ", "{column} in {l}");
        }
    }
}

/// `-q` silences warnings and progress; errors still print.
#[test]
fn quiet_prints_errors_only() {
    let dir = temp_dir("quiet");
    let scene = dir.join("warned.toml");
    // A light key the scene does not need draws a warning.
    std::fs::write(
        &scene,
        "[output]\nwidth = 8\nheight = 8\n[[object]]\nmesh = \"sphere\"\n",
    )
    .unwrap();
    let out = dir.join("out.png");
    let loud = shadelab(&[
        "render",
        scene.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    if loud.status.code() == Some(1) && !common::require_gpu() {
        return;
    }
    assert!(
        loud.status.success(),
        "{}",
        String::from_utf8_lossy(&loud.stderr)
    );
    assert!(String::from_utf8_lossy(&loud.stderr).contains("warning: "));
    let quiet = shadelab(&[
        "-q",
        "render",
        scene.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(quiet.status.success());
    assert_eq!(String::from_utf8_lossy(&quiet.stderr), "");
    let missing = shadelab(&["render", "--quiet", "missing.toml"]);
    assert_eq!(missing.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&missing.stderr).starts_with("error: "));
}

#[test]
fn devices_lists_lavapipe() {
    let o = shadelab(&["devices"]);
    let text = String::from_utf8_lossy(&o.stdout);
    if !o.status.success() && !common::require_gpu() {
        return;
    }
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        text.lines().any(|l| l.starts_with('*')),
        "one device is marked as chosen: {text}"
    );
}

#[test]
fn color_converts_between_models() {
    let out = |args: &[&str]| {
        let o = shadelab(args);
        assert!(
            o.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        String::from_utf8_lossy(&o.stdout).trim().to_owned()
    };
    assert_eq!(out(&["color", "#ff8000", "--to", "hex"]), "#ff8000");
    assert_eq!(out(&["color", "1,0,0", "--to", "hsv"]), "0 1 1");
    assert_eq!(out(&["color", "hsl(240, 1, 0.5)", "--to", "rgb"]), "0 0 1");
    assert_eq!(
        out(&["color", "cmyk(0, 1, 1, 0.5)", "--to", "rgb"]),
        "0.5 0 0"
    );
    assert_eq!(out(&["color", "0,1,1", "--to", "cmyk"]), "1 0 0 0");
    // sRGB white is D65: X 0.9505, Y 1, Z 1.089.
    assert_eq!(out(&["color", "#ffffff", "--to", "xyz"]), "0.9505 1 1.089");
    let all = out(&["color", "hsv(30, 1, 1)"]);
    assert_eq!(all.lines().count(), 6, "{all}");
    assert!(
        all.lines()
            .any(|l| l.starts_with("hex") && l.ends_with("#ff8000")),
        "{all}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&out(&["color", "#00ff00", "--json"])).unwrap();
    assert_eq!(json["hsv"], serde_json::json!([120.0, 1.0, 1.0]));
    assert_eq!(json["hex"], "#00ff00");
    // CSS's rgb(): 0..255 or percentages, commas or spaces.
    for css in ["rgb(255,0,0)", "rgb(255 0 0)", "rgb(100%, 0%, 0%)"] {
        assert_eq!(out(&["color", css, "--to", "hex"]), "#ff0000", "{css}");
    }
    assert_eq!(
        out(&["color", "hsl(120, 100%, 50%)", "--to", "hex"]),
        "#00ff00"
    );
    for bad in [
        "1,0",
        "hsv(361, 1, 1)",
        "#ggg000",
        "2,0,0",
        "rgb(256,0,0)",
        "rgba(1,0,0,1)",
    ] {
        let o = shadelab(&["color", bad]);
        assert_eq!(o.status.code(), Some(2), "{bad}");
        assert!(String::from_utf8_lossy(&o.stderr).starts_with("error: "));
    }
}

#[test]
fn bad_colors_in_a_scene_name_file_and_line() {
    assert_rejected(
        "colour-range",
        "[[object]]\nmaterial = { diffuse = [1.2, 0.0, 0.0] }\n",
        &[],
        "scene.toml:2:24: colour components must be in 0..1",
    );
    assert_rejected(
        "colour-count",
        "[output]\nbackground = [0.1, 0.2]\n",
        &[],
        "scene.toml:2:14: a colour has 3 components",
    );
    assert_rejected(
        "colour-hsv",
        "[[light]]\nspecular = { hsv = [0.0, 1.5, 1.0] }\n",
        &[],
        "scene.toml:2:12: hsv saturation and value must be in 0..1",
    );
}

#[test]
fn formats_reach_the_png() {
    let dir = temp_dir("formats");
    for (format, color) in [
        ("rgba16", image::ColorType::Rgb16),
        ("rgb565", image::ColorType::Rgb8),
        ("rgb5a1", image::ColorType::Rgb8),
    ] {
        let out = dir.join(format!("{format}.png"));
        let Some(o) = shadelab_gpu(&[
            "render",
            "scenes/phong-vs-blinn-phong.toml",
            "-o",
            out.to_str().unwrap(),
            "--width",
            "64",
            "--height",
            "32",
            "--format",
            format,
            "--dither",
            "--color-space",
            "srgb",
            "--validation",
        ]) else {
            return;
        };
        assert!(
            o.status.success(),
            "{format}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert_eq!(image::open(&out).unwrap().color(), color, "{format}");
    }
}

/// `--timings` reports where a command's time went, one line a phase.
#[test]
fn timings_report_every_phase() {
    let dir = temp_dir("timings");
    let out = dir.join("g.png");
    let Some(o) = shadelab_gpu(&[
        "gallery",
        "-o",
        out.to_str().unwrap(),
        "--cell",
        "32",
        "--no-labels",
        "--timings",
    ]) else {
        return;
    };
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    for phase in [
        "instance",
        "device",
        "pipelines",
        "upload",
        "draw",
        "readback",
        "image file",
    ] {
        let line = stderr
            .lines()
            .find(|l| l.starts_with(&format!("timings: {phase} ")))
            .unwrap_or_else(|| panic!("no {phase} line in {stderr}"));
        let ms: f64 = line
            .split_whitespace()
            .rev()
            .nth(1)
            .unwrap()
            .parse()
            .unwrap();
        assert!(ms >= 0.0, "{line}");
    }
}

/// Runs the binary in `dir`.
fn shadelab_in(dir: &Path, args: &[&str]) -> std::process::Output {
    common::shadelab_command()
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run shadelab")
}

#[test]
fn option_errors_keep_clap_s_whole_message() {
    let o = shadelab(&["render", "scenes/light-point.toml", "--widht", "3"]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.starts_with("error: "), "{stderr}");
    assert!(stderr.contains("'--width'"), "the suggestion: {stderr}");
    assert!(stderr.contains("--help"), "{stderr}");
    let o = shadelab(&["rendr"]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("'render'"));
    let o = shadelab(&["render", "scenes/light-point.toml", "--shading", "glossy"]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("flat, gouraud, phong"),
        "the valid values: {stderr}"
    );
}

#[test]
fn render_without_an_output_writes_the_scene_s_name_here() {
    let dir = temp_dir("default-output");
    let scene = Path::new("scenes/ambient-only.toml")
        .canonicalize()
        .unwrap();
    let Some(o) = shadelab_gpu(&["devices"]) else {
        return;
    };
    assert!(o.status.success());
    let o = shadelab_in(&dir, &["render", scene.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(dir.join("ambient-only.png").is_file());
    // A missing folder is bad input before anything is rendered.
    let o = shadelab_in(
        &dir,
        &["render", scene.to_str().unwrap(), "-o", "no/such/out.png"],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("does not exist"));
}

#[test]
fn validate_reports_a_bad_scene_as_a_row_and_fails() {
    let dir = temp_dir("validate-rows");
    let scenes = dir.join("scenes");
    std::fs::create_dir(&scenes).unwrap();
    let long = "a-scene-whose-name-is-longer-than-the-old-44-column-field.toml";
    std::fs::write(
        scenes.join(long),
        "[output]\nwidth = 8\nheight = 8\n[[object]]\n",
    )
    .unwrap();
    std::fs::write(scenes.join("bad.toml"), "[output]\nwidth = \"x\"\n").unwrap();
    let Some(o) = shadelab_gpu(&["devices"]) else {
        return;
    };
    assert!(o.status.success());
    // No argument: scenes/ in the current folder.
    let o = shadelab_in(&dir, &["validate"]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stdout}{stderr}");
    let bad = stdout
        .lines()
        .find(|l| l.contains("bad.toml"))
        .expect("a row for bad.toml");
    assert!(bad.contains("bad.toml:2:9"), "{bad}");
    let header = stdout.lines().next().unwrap();
    let good: Vec<&str> = stdout.lines().filter(|l| l.contains(long)).collect();
    assert_eq!(good.len(), 3, "one row a shading mode: {stdout}");
    // The columns line up past the long name.
    let column = |l: &str| l.find(" mode").or_else(|| l.find(" flat")).unwrap();
    assert_eq!(column(header), column(good[0]), "{stdout}");
    assert!(
        stderr.contains("step 1/2: "),
        "a step log off a terminal: {stderr}"
    );
    assert!(stderr.contains("1 of 2 scenes"), "{stderr}");

    let empty = temp_dir("validate-none");
    let o = shadelab_in(&empty, &["validate"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no scenes/ folder here"));
}

#[test]
fn compare_two_images_gates_on_the_fraction_over() {
    let dir = temp_dir("compare-images");
    let (a, b) = (dir.join("a.png"), dir.join("b.png"));
    let image = |path: &Path, corner: u8| {
        let mut rgba = vec![255u8; 4 * 4 * 4];
        rgba[0] = corner;
        image::save_buffer(path, &rgba, 4, 4, image::ExtendedColorType::Rgba8).unwrap();
    };
    image(&a, 255);
    image(&b, 0);
    let (a, b) = (a.to_str().unwrap(), b.to_str().unwrap());
    let o = shadelab(&["compare", a, a, "--json", "--fail-over", "0"]);
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["flip_mean"], 0.0);
    assert_eq!(v["max_abs"], 0.0);
    // One pixel of 16 differs by 255: 1/16 over any threshold.
    let o = shadelab(&["compare", a, b, "--json", "--fail-over", "0.05"]);
    assert_eq!(
        o.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["frac_over"], 1.0 / 16.0);
    let o = shadelab(&["compare", a, b, "--fail-over", "0.07"]);
    assert!(o.status.success());
    let o = shadelab(&["compare", a, "README.md"]);
    assert_eq!(o.status.code(), Some(2));
    // The order given is the order printed: A against B.
    let o = shadelab(&["compare", a, b]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.starts_with(&format!("{a} against {b}: ")), "{text}");
    // One PNG is not a scene: said so, exit 2.
    let o = shadelab(&["compare", a]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.starts_with("error: ") && err.contains("two PNG files") && !err.contains("UTF-8"),
        "{err}"
    );
    // Scene options with two images are refused, --against among them.
    for option in [
        &["--against", "analytic"][..],
        &["--shading", "flat"],
        &["--validation"],
    ] {
        let o = shadelab(&[&["compare", a, b][..], option].concat());
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{option:?}: {err}");
        assert!(err.contains("not for two images"), "{option:?}: {err}");
    }
}

#[test]
fn materials_json_has_the_table() {
    let o = shadelab(&["materials", "--json"]);
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let rows = v.as_array().unwrap();
    assert_eq!(rows.len(), 24);
    assert_eq!(rows[0]["name"], "emerald");
    assert_eq!(rows[0]["ambient"][1], 0.1745);
    for r in rows {
        let (s, e) = (
            r["shininess"].as_f64().unwrap(),
            r["exponent"].as_f64().unwrap(),
        );
        assert!((e - s * 128.0).abs() < 1e-9, "{r}");
    }
}

#[test]
fn css_names_and_short_hex_are_colours() {
    let o = shadelab(&["color", "tomato", "--to", "hex"]);
    assert_eq!(String::from_utf8_lossy(&o.stdout).trim(), "#ff6347");
    let o = shadelab(&["color", "#f80", "--to", "hex"]);
    assert_eq!(String::from_utf8_lossy(&o.stdout).trim(), "#ff8800");
    let o = shadelab(&["color", "tomatoe"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("did you mean \"tomato\""));
}

#[test]
fn completions_and_the_man_page() {
    let o = shadelab(&["completions", "bash"]);
    assert!(o.status.success());
    let script = String::from_utf8_lossy(&o.stdout);
    assert!(script.contains("_shadelab()") && script.contains("--tolerance"));
    let o = shadelab(&["man"]);
    assert!(o.status.success());
    let page = String::from_utf8_lossy(&o.stdout);
    assert!(
        page.starts_with(".ie") || page.contains(".TH shadelab"),
        "{page}"
    );
    assert!(page.contains("SHADELAB RENDER") && page.contains("\\-\\-fail\\-over"));
    // One page: the commands are its sections, no page of their own is named.
    assert!(
        !page.contains("shadelab\\-"),
        "a page that is not shipped: {page}"
    );
    for section in [
        ".SH COMMANDS",
        ".SH \"EXIT STATUS\"",
        ".SH FILES",
        ".SH EXAMPLES",
    ] {
        assert!(page.contains(section), "no {section}");
    }
    // Every exit status the commands use is listed.
    for status in ["\\fB0\\fR", "\\fB1\\fR", "\\fB2\\fR", "\\fB3\\fR"] {
        assert!(page.contains(status), "exit status {status}");
    }
    // The page's roff is valid: man renders it without warnings.
    if let Ok(o) = std::process::Command::new("groff")
        .args(["-man", "-Tutf8", "-ww", "-z"])
        .stdin(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .and_then(|mut child| {
            use std::io::Write as _;
            child.stdin.take().unwrap().write_all(page.as_bytes())?;
            child.wait_with_output()
        })
    {
        assert_eq!(String::from_utf8_lossy(&o.stderr), "", "groff warns");
    }
}

/// Every image carries an sRGB chunk (never gAMA 1.0) and says how it was
/// made: shadelab's version, the colour space, the scene and the options.
#[test]
fn pngs_say_how_they_were_made() {
    let dir = temp_dir("provenance");
    let out = dir.join("p.png");
    let Some(o) = shadelab_gpu(&[
        "render",
        "scenes/ambient-only.toml",
        "-o",
        out.to_str().unwrap(),
        "--color-space",
        "srgb",
    ]) else {
        return;
    };
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let reader = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&out).unwrap()))
        .read_info()
        .unwrap();
    let info = reader.info();
    assert!(info.srgb.is_some(), "an sRGB chunk");
    assert!(
        info.gamma()
            .is_none_or(|g| (g.into_value() - 1.0 / 2.2).abs() < 1e-3),
        "no gAMA 1.0"
    );
    let text: std::collections::HashMap<String, String> = info
        .utf8_text
        .iter()
        .map(|c| (c.keyword.clone(), c.get_text().unwrap()))
        .collect();
    assert_eq!(
        text["Software"],
        format!("shadelab {}", env!("CARGO_PKG_VERSION"))
    );
    assert!(text["shadelab:color-space"].starts_with("srgb"), "{text:?}");
    assert_eq!(text["Source"], "scenes/ambient-only.toml");
    assert!(text["Comment"].contains("--color-space srgb"), "{text:?}");
}

/// `background = "transparent"` (or `alpha = true`) writes RGBA, alpha 0
/// exactly where nothing was drawn; 16-bit output keeps 16 bits with alpha.
#[test]
fn transparent_backgrounds_write_alpha() {
    let dir = temp_dir("alpha");
    for (key, format, color_type) in [
        (
            "background = \"transparent\"",
            "rgba8",
            image::ColorType::Rgba8,
        ),
        ("alpha = true", "rgba16", image::ColorType::Rgba16),
        (
            "background = \"transparent\"",
            "rgb565",
            image::ColorType::Rgba8,
        ),
    ] {
        let scene = dir.join("s.toml");
        std::fs::write(
            &scene,
            format!(
                "[output]\nwidth = 32\nheight = 32\n{key}\nformat = \"{format}\"\n[[object]]\n"
            ),
        )
        .unwrap();
        let out = dir.join(format!("{format}.png"));
        let Some(o) = shadelab_gpu(&[
            "render",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ]) else {
            return;
        };
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let img = image::open(&out).unwrap();
        assert_eq!(img.color(), color_type, "{key} {format}");
        let rgba = img.to_rgba16();
        assert_eq!(rgba.get_pixel(0, 0)[3], 0, "nothing drawn in the corner");
        assert_eq!(rgba.get_pixel(16, 16)[3], 65535, "the sphere is opaque");
    }
    std::fs::write(
        dir.join("bad.toml"),
        "[output]\nbackground = \"transparnt\"\n",
    )
    .unwrap();
    let o = shadelab(&[
        "render",
        dir.join("bad.toml").to_str().unwrap(),
        "-o",
        dir.join("x.png").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("bad.toml:2:14") && stderr.contains("\"transparent\""),
        "{stderr}"
    );
}

/// `--fit` and `[camera] fit` frame what the scene holds: a 10-unit-tall
/// box far from the origin, which the default camera does not see at all,
/// fills the view inside a margin for both projections; the view options
/// move the camera and are checked as the scene keys are.
#[test]
fn fit_and_the_view_options_frame_the_objects() {
    let dir = temp_dir("fit");
    let v: Vec<String> = [29, 31]
        .iter()
        .flat_map(|x| [0, 10].map(move |y| (x, y)))
        .flat_map(|(x, y)| [-21, -19].map(move |z| format!("v {x} {y} {z}")))
        .collect();
    let faces = "f 1 2 4 3\nf 5 7 8 6\nf 1 5 6 2\nf 3 4 8 7\nf 1 3 7 5\nf 2 6 8 4\n";
    std::fs::write(dir.join("tall.obj"), v.join("\n") + "\n" + faces).unwrap();
    let object = "[[object]]\nmesh = \"tall.obj\"\nmaterial = \"gold\"\n";
    std::fs::write(
        dir.join("p.toml"),
        format!("[output]\nwidth = 200\nheight = 100\n{object}"),
    )
    .unwrap();
    std::fs::write(
        dir.join("o.toml"),
        format!("[output]\nwidth = 100\nheight = 200\n[camera]\nprojection = \"orthographic\"\nfit = true\n{object}"),
    )
    .unwrap();
    let render = |scene: &str, extra: &[&str]| {
        let out = dir.join("out.png");
        let (scene, out_s) = (dir.join(scene), out.to_str().unwrap().to_owned());
        let mut args = vec!["render", scene.to_str().unwrap(), "-o", &out_s];
        args.extend_from_slice(extra);
        let o = shadelab_gpu(&args)?;
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        Some(image::open(&out).unwrap().to_rgb8())
    };
    // The covered rows and columns (first, last).
    let extent = |img: &image::RgbImage| {
        let covered: Vec<(u32, u32)> = img
            .enumerate_pixels()
            .filter(|(_, _, p)| p.0 != [0, 0, 0])
            .map(|(x, y, _)| (x, y))
            .collect();
        let xs = covered.iter().map(|c| c.0);
        let ys = covered.iter().map(|c| c.1);
        (xs.clone().min(), xs.max(), ys.clone().min(), ys.max())
    };
    let Some(unfitted) = render("p.toml", &[]) else {
        return;
    };
    assert_eq!(
        extent(&unfitted).0,
        None,
        "the default camera misses the box"
    );
    let fitted = render("p.toml", &["--fit"]).unwrap();
    let (Some(x0), Some(x1), Some(y0), Some(y1)) = extent(&fitted) else {
        panic!("nothing drawn")
    };
    assert!(
        x0 > 0 && y0 > 0 && x1 < 199 && y1 < 99,
        "inside the margin: {x0}..{x1}, {y0}..{y1}"
    );
    assert!(y1 - y0 >= 75, "the box fills the view's height: {y0}..{y1}");
    let ortho = render("o.toml", &[]).unwrap();
    let (Some(_), Some(_), Some(y0), Some(y1)) = extent(&ortho) else {
        panic!("nothing drawn")
    };
    assert!(
        y0 > 0 && y1 < 199 && y1 - y0 >= 80,
        "orthographic: {y0}..{y1}"
    );
    let orbit = render("p.toml", &["--fit", "--azimuth", "45", "--elevation", "30"]).unwrap();
    assert_ne!(orbit, fitted, "the orbit moved the eye");
    for (args, expected) in [
        (
            &["--fov", "30"][..],
            "--fov applies to a perspective camera",
        ),
        (&["--elevation", "90"][..], "--elevation must be between"),
        (&["--azimuth", "nan"][..], "--azimuth must be a finite"),
        (
            &["--eye", "0,0,0", "--target", "0,0,0"][..],
            "eye and target must be distinct",
        ),
    ] {
        let scene = if expected.starts_with("--fov") {
            "o.toml"
        } else {
            "p.toml"
        };
        let mut all: Vec<String> = vec![
            "render".into(),
            dir.join(scene).to_str().unwrap().to_owned(),
            "-o".into(),
            dir.join("x.png").to_str().unwrap().to_owned(),
        ];
        all.extend(args.iter().map(|a| a.to_string()));
        let all: Vec<&str> = all.iter().map(String::as_str).collect();
        let o = shadelab(&all);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(
            String::from_utf8_lossy(&o.stderr).contains(expected),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
}

/// `render --turntable N` writes N numbered frames and reports frames per
/// second; an output name without `{frame}` is refused before any work.
#[test]
fn turntable_writes_numbered_frames() {
    let dir = temp_dir("turntable");
    let pattern = dir.join("spin_{frame}.png");
    let Some(o) = shadelab_gpu(&[
        "render",
        "scenes/flat-gouraud-phong.toml",
        "--turntable",
        "12",
        "-o",
        pattern.to_str().unwrap(),
        "--width",
        "48",
        "--height",
        "32",
        "--validation",
    ]) else {
        return;
    };
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    assert!(stderr.contains("turntable: 12 frames in"), "{stderr}");
    assert!(stderr.contains("frames/s"), "{stderr}");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    let expected: Vec<String> = (0..12).map(|k| format!("spin_{k:02}.png")).collect();
    assert_eq!(names, expected);
    let first = std::fs::read(dir.join("spin_00.png")).unwrap();
    let sixth = std::fs::read(dir.join("spin_06.png")).unwrap();
    assert_ne!(first, sixth, "the camera moved");

    let o = shadelab(&[
        "render",
        "scenes/flat-gouraud-phong.toml",
        "--turntable",
        "3",
        "-o",
        dir.join("one.png").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("put {frame} in the name"), "{stderr}");
    assert!(!dir.join("one.png").exists());
}

/// `render --watch` renders again when a file the scene reads changes (a
/// material library beside its OBJ, rewritten in place), reports a broken
/// scene and keeps the last good image, and sees a scene replaced by a
/// rename, as editors save.
#[test]
fn watch_renders_again_on_every_change_and_keeps_the_last_good_image() {
    let dir = temp_dir("watch");
    std::fs::write(dir.join("m.mtl"), "newmtl paint\nKd 0.8 0.1 0.1\n").unwrap();
    std::fs::write(
        dir.join("m.obj"),
        "mtllib m.mtl\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nusemtl paint\nf 1 2 3 4\n",
    )
    .unwrap();
    let scene = "[output]\nwidth = 32\nheight = 32\n[[light]]\ntype = \"directional\"\n\
                 to_light = [0, 0, 1]\n[[object]]\nmesh = \"m.obj\"\n";
    let scene_path = dir.join("s.toml");
    std::fs::write(&scene_path, scene).unwrap();
    let out = dir.join("out.png");
    let mut child = common::Spawned::new(
        &[
            "render",
            scene_path.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--watch",
            "--watch-exit-after",
            "4",
            "--validation",
        ],
        None,
    );
    let next = || child.next_line();
    let first = next();
    // No device: the renderer's error, before any watcher line.
    if !first.starts_with('[') && !common::require_gpu() {
        eprintln!("skipped: {first}");
        return;
    }
    assert!(first.contains("] rendered"), "{first}");
    let red = std::fs::read(&out).unwrap();

    // In place, as `>` in a shell does.
    std::fs::write(dir.join("m.mtl"), "newmtl paint\nKd 0.1 0.1 0.8\n").unwrap();
    let line = next();
    assert!(line.contains("] rendered"), "{line}");
    let blue = std::fs::read(&out).unwrap();
    assert!(red != blue, "the material changed");

    std::fs::write(&scene_path, "[[object]]\nmesh = \n").unwrap();
    let line = next();
    assert!(
        line.contains("] error: ") && line.contains("s.toml:2:"),
        "{line}"
    );
    assert!(
        std::fs::read(&out).unwrap() == blue,
        "the last good image stays"
    );

    // Replaced: a new file renamed over the old.
    let temp = dir.join("s.toml.new");
    std::fs::write(&temp, scene.replace("32\n[[", "24\n[[")).unwrap();
    std::fs::rename(&temp, &scene_path).unwrap();
    let line = next();
    assert!(line.contains("] rendered"), "{line}");
    assert!(child.child.wait().unwrap().success());
    let image = image::open(&out).unwrap();
    assert_eq!((image.width(), image.height()), (32, 24));
}

/// No output replaces a file the scene reads, whatever kind: the MTL
/// library beside an OBJ, here, or any frame of a turntable.
#[test]
fn no_output_replaces_a_material_library() {
    let dir = temp_dir("no-replace-mtl");
    std::fs::write(dir.join("lib.png"), "newmtl a\nKd 1 0 0\n").unwrap();
    std::fs::write(
        dir.join("m.obj"),
        "mtllib lib.png\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\n",
    )
    .unwrap();
    std::fs::write(dir.join("s.toml"), "[[object]]\nmesh = \"m.obj\"\n").unwrap();
    let scene = dir.join("s.toml");
    let out = dir.join("lib.png");
    for extra in [&[][..], &["--turntable", "1"][..]] {
        let mut args = vec![
            "render",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let o = shadelab(&args);
        assert_eq!(
            o.status.code(),
            Some(2),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(
            stderr.contains("the output would replace an input of this run"),
            "{stderr}"
        );
        assert_eq!(
            std::fs::read_to_string(dir.join("lib.png")).unwrap(),
            "newmtl a\nKd 1 0 0\n"
        );
    }
}

/// A scene without lights says so and how to light it; `--headlight` lights
/// it from the eye: the sphere's centre, facing the eye, gets the full
/// diffuse term (default material: 0.8 diffuse, 0.2 x 0.2 ambient).
#[test]
fn a_scene_without_lights_warns_and_the_headlight_lights_it() {
    let dir = temp_dir("headlight");
    let scene = dir.join("dark.toml");
    std::fs::write(
        &scene,
        "[output]\nwidth = 33\nheight = 33\n[[object]]\nmesh = \"sphere\"\n",
    )
    .unwrap();
    let centre = |args: &[&str]| {
        let out = dir.join("out.png");
        let o = shadelab(
            &[
                &[
                    "render",
                    scene.to_str().unwrap(),
                    "-o",
                    out.to_str().unwrap(),
                ][..],
                args,
            ]
            .concat(),
        );
        if o.status.code() == Some(1) && !common::require_gpu() {
            return None;
        }
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let img = image::open(&out).unwrap().to_rgb8();
        Some((
            img.get_pixel(16, 16).0,
            String::from_utf8_lossy(&o.stderr).into_owned(),
        ))
    };
    let Some((dark, warned)) = centre(&[]) else {
        return;
    };
    assert!(dark[0] <= 11, "{dark:?}");
    assert!(
        warned.contains("warning: ")
            && warned.contains("no [[light]]")
            && warned.contains("--headlight"),
        "{warned}"
    );
    let (lit, quiet) = centre(&["--headlight"]).unwrap();
    let expected = (0.8 + 0.2 * 0.2) * 255.0;
    assert!(
        (f64::from(lit[0]) - expected).abs() <= 3.0,
        "{lit:?} against {expected}"
    );
    assert!(!quiet.contains("no [[light]]"), "{quiet}");
}

/// Counts agree with their nouns: one frame is "1 frame", not "1 frames".
#[test]
fn counts_have_their_plurals() {
    let Some(o) = shadelab_gpu(&[
        "bench",
        "scenes/ambient-only.toml",
        "--frames",
        "1",
        "--warmup",
        "0",
        "--width",
        "16",
        "--height",
        "8",
    ]) else {
        return;
    };
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.contains(": 1 frame on "), "{out}");
    assert!(out.contains(" 128 pixels"), "{out}");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("prepare 1 scene") && err.contains("0 frames each"),
        "{err}"
    );
}

/// `--explain --json` prints the frame plan as one JSON line on stdout, and
/// `--explain` the same plan as text on stderr: an object block each, the
/// light's shadow method and the passes in order.
#[test]
fn explain_prints_the_frame_plan_as_text_and_as_json() {
    let dir = temp_dir("explain");
    let out = dir.join("out.png");
    let args = |json: bool| {
        let mut a = vec![
            "render",
            "scenes/mirror-floor.toml",
            "-o",
            out.to_str().unwrap(),
            "--width",
            "64",
            "--height",
            "48",
            "--validation",
            "--explain",
        ];
        if json {
            a.push("--json");
        }
        a.into_iter().map(String::from).collect::<Vec<_>>()
    };
    let text_args = args(false);
    let text_args: Vec<&str> = text_args.iter().map(String::as_str).collect();
    let Some(o) = shadelab_gpu(&text_args) else {
        return;
    };
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    for expected in [
        "plan: object 1 (a plane, 2 triangles)",
        "plan:   reflection: planar (auto:",
        "plan: object 2 (a torus",
        "plan:   shadow: casts into the shadow maps",
        "plan: light 1 (point): shadows by method auto",
        "plan: passes: reflection views (0 cube face(s), 1 planar view(s)); then shadow maps (6 layer(s) of 2048 x 2048); then the scene (4 draw(s)",
    ] {
        assert!(stderr.contains(expected), "{expected:?} not in:\n{stderr}");
    }
    let json_args = args(true);
    let json_args: Vec<&str> = json_args.iter().map(String::as_str).collect();
    let o = shadelab(&json_args);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(stdout.lines().count(), 1, "one JSON line: {stdout}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["objects"].as_array().unwrap().len(), 4);
    assert_eq!(
        v["objects"][0]["reflection"]
            .as_str()
            .unwrap()
            .split(' ')
            .next(),
        Some("planar")
    );
    assert_eq!(v["lights"][0]["shadows"]["map_layers"], 6);
    let passes: Vec<&str> = v["passes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["pass"].as_str().unwrap())
        .collect();
    assert_eq!(
        passes,
        [
            "reflection-views",
            "shadow-maps",
            "scene",
            "backdrop",
            "quantize"
        ]
    );
    assert!(v["memory"]["shadow_maps"].as_u64().unwrap() == 6 * 2048 * 2048 * 4);
}
