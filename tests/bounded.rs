//! Hostile input, round 3: work bounded by the input, nothing clobbered,
//! nothing silently wrong. Each test fails without its fix; the doubling
//! test compares times as a ratio in one run, never against a clock.

mod common;

use std::path::Path;
use std::process::Stdio;
use std::time::Instant;

use common::{shadelab, shadelab_gpu, temp_dir};

/// Exit 2 and one `error:` line containing `expected`.
#[track_caller]
fn assert_bad_input(o: &std::process::Output, expected: &str) {
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    let first = stderr.lines().next().unwrap_or("");
    assert!(
        first.starts_with("error: ") && first.contains(expected),
        "expected {expected:?} in {stderr}"
    );
}

fn write_png(path: &Path, width: u32, height: u32, rgba: [u8; 4]) {
    let pixels: Vec<u8> = rgba
        .iter()
        .copied()
        .cycle()
        .take(width as usize * height as usize * 4)
        .collect();
    image::RgbaImage::from_raw(width, height, pixels)
        .unwrap()
        .save(path)
        .unwrap();
}

#[test]
fn a_full_stderr_loses_the_message_not_the_exit_status() {
    let o = common::shadelab_command()
        .args(["render", "missing.toml"])
        .stderr(std::fs::File::create("/dev/full").unwrap())
        .stdout(Stdio::null())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "no panic (101)");
}

#[test]
fn a_colour_name_with_whitespace_inside_is_refused() {
    for broken in ["to mato", "tom\tato", "tom\nato"] {
        let o = shadelab(&["color", broken]);
        assert_bad_input(&o, "did you mean \"tomato\"");
    }
    let o = shadelab(&["color", " Tomato "]);
    assert!(o.status.success());
}

#[test]
fn two_images_compare_in_alpha_too() {
    let dir = temp_dir("alpha");
    let (opaque, clear) = (dir.join("opaque.png"), dir.join("clear.png"));
    write_png(&opaque, 8, 8, [10, 20, 30, 255]);
    write_png(&clear, 8, 8, [10, 20, 30, 0]);
    let o = shadelab(&[
        "compare",
        opaque.to_str().unwrap(),
        clear.to_str().unwrap(),
        "--fail-over",
        "0",
        "--json",
    ]);
    assert_eq!(
        o.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["max_abs"], 255.0);
}

/// Past `MAX_FLIP_PIXELS` FLIP is not computed (its planes would take
/// gigabytes at 16384 square): the other metrics are, and FLIP is null.
#[test]
fn images_over_the_flip_limit_compare_without_flip() {
    let dir = temp_dir("large");
    let (a, b) = (dir.join("a.png"), dir.join("b.png"));
    let side = 2049;
    write_png(&a, side, 2048, [100, 100, 100, 255]);
    write_png(&b, side, 2048, [101, 100, 100, 255]);
    let o = shadelab(&[
        "compare",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v["flip_mean"].is_null(), "{v}");
    assert_eq!(v["max_abs"], 1.0);
    assert_eq!(v["pixels_compared"], u64::from(side) * 2048);
}

/// Parsing a scene of 2N objects takes about twice as long as one of N:
/// each object's location is found without counting the file's lines (or
/// one long line's characters) from its start, and its named material by
/// hash. Three shapes of file: an object a table, all objects on one line,
/// and each object naming a material of its own.
#[test]
fn a_scene_parses_in_time_linear_in_its_objects() {
    let tables = |n: usize| {
        let mut t = String::from("[[light]]\n");
        for k in 0..n {
            t += &format!("[[object]]\nmesh = \"cube\"\ntranslate = [{k}, 0, 0]\n");
        }
        t
    };
    let one_line = |n: usize| {
        let objects: Vec<String> = (0..n)
            .map(|k| format!("{{ mesh = \"cube\", translate = [{k}, 0, 0] }}"))
            .collect();
        format!("light = [{{}}]\nobject = [{}]\n", objects.join(", "))
    };
    let materials = |n: usize| {
        let mut t = String::from("[[light]]\n");
        for k in 0..n {
            t += &format!("[materials.m{k}]\ndiffuse = [0.5, 0.5, 0.5]\n");
        }
        for k in 0..n {
            t += &format!("[[object]]\nmesh = \"cube\"\nmaterial = \"m{k}\"\n");
        }
        t
    };
    // All objects on one line (`one_line`) are located in constant time
    // each, but the toml crate's parse of one inline array of 16,000 tables
    // takes about 2.7x that of 8,000 here (copies, in the parser): checked
    // in `objects_on_one_line_are_located_without_counting_the_line`.
    let shapes: [(&str, &dyn Fn(usize) -> String); 2] =
        [("tables", &tables), ("named materials", &materials)];
    for (what, text) in shapes {
        let (small, large) = (text(8_000), text(16_000));
        let time = |t: &str| {
            let start = Instant::now();
            shadelab::Scene::parse(Path::new("many.toml"), t).unwrap();
            start.elapsed().as_secs_f64()
        };
        let (mut a, mut b) = (Vec::new(), Vec::new());
        for _ in 0..5 {
            a.push(time(&small));
            b.push(time(&large));
        }
        a.sort_by(f64::total_cmp);
        b.sort_by(f64::total_cmp);
        // The fastest of each: what load on the machine adds is left out.
        let ratio = b[0] / a[0];
        assert!(
            ratio < 2.6,
            "{what}: 16,000 objects took {ratio:.2}x the time of 8,000"
        );
    }
    objects_on_one_line_are_located_without_counting_the_line(&one_line(2_000));
}

/// Every object of a one-line scene is located at its own column.
fn objects_on_one_line_are_located_without_counting_the_line(text: &str) {
    let bad = text.replacen("mesh = \"cube\", translate = [1999, 0, 0]", "mesh = 7", 1);
    let e = shadelab::Scene::parse(Path::new("one.toml"), &bad)
        .unwrap_err()
        .to_string();
    let line_two = bad.find('\n').unwrap() + 1;
    let column = bad.find("mesh = 7").unwrap() - line_two + 1;
    assert!(e.starts_with("one.toml:2:"), "{e}");
    let at: usize = e["one.toml:2:".len()..]
        .split(':')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(
        at >= column && at <= column + "mesh = ".len(),
        "{e} (the object at column {column})"
    );
}

#[test]
fn a_turntable_with_a_folder_for_a_frame_writes_nothing() {
    let dir = temp_dir("turntable");
    let frame0 = dir.join("f_0.png");
    std::fs::write(&frame0, b"kept").unwrap();
    std::fs::create_dir(dir.join("f_1.png")).unwrap();
    let template = dir.join("f_{frame}.png");
    let o = shadelab(&[
        "render",
        "scenes/light-point.toml",
        "--turntable",
        "2",
        "-o",
        template.to_str().unwrap(),
    ]);
    assert_bad_input(&o, "f_1.png: is a folder");
    assert_eq!(std::fs::read(&frame0).unwrap(), b"kept");
}

#[test]
fn gallery_each_checks_every_destination_before_it_renders() {
    let dir = temp_dir("each");
    let grid = dir.join("grid.png");
    let file = dir.join("cells");
    std::fs::write(&file, b"a file").unwrap();
    let o = shadelab(&[
        "gallery",
        "-o",
        grid.to_str().unwrap(),
        "--each",
        file.to_str().unwrap(),
    ]);
    assert_bad_input(&o, "is a file, not a folder");
    let cells = dir.join("cell-dir");
    std::fs::create_dir_all(cells.join("gold.png")).unwrap();
    let o = shadelab(&[
        "gallery",
        "-o",
        grid.to_str().unwrap(),
        "--each",
        cells.to_str().unwrap(),
    ]);
    assert_bad_input(&o, "gold.png, which is a folder");
    assert!(!grid.exists(), "nothing is written");
    assert_eq!(std::fs::read_dir(&cells).unwrap().count(), 1);
}

#[test]
fn study_replaces_a_planted_link_and_checks_its_files_first() {
    let dir = temp_dir("study");
    let out = dir.join("out");
    std::fs::create_dir(&out).unwrap();
    let victim = dir.join("victim.txt");
    std::fs::write(&victim, b"victim").unwrap();
    std::os::unix::fs::symlink(&victim, out.join("error_vs_time_sphere.png")).unwrap();
    let from = [
        "study",
        "--from",
        "docs/study/study.csv",
        "-o",
        out.to_str().unwrap(),
    ];
    let o = shadelab(&from);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read(&victim).unwrap(), b"victim");
    let chart = out.join("error_vs_time_sphere.png");
    assert!(!chart.symlink_metadata().unwrap().file_type().is_symlink());
    // A folder where a file goes: refused before anything is written.
    let csv = std::fs::read(out.join("study.csv")).unwrap();
    std::fs::write(out.join("study.csv"), b"earlier").unwrap();
    std::fs::remove_file(out.join("summary.md")).unwrap();
    std::fs::create_dir(out.join("summary.md")).unwrap();
    let o = shadelab(&from);
    assert_bad_input(&o, "summary.md: is a folder");
    assert_eq!(std::fs::read(out.join("study.csv")).unwrap(), b"earlier");
    assert!(!csv.is_empty());
}

#[test]
fn a_gallery_too_tall_for_any_image_is_refused_from_its_counts() {
    let dir = temp_dir("tall");
    let mtl = dir.join("many.mtl");
    let text: String = (0..20_000)
        .map(|k| format!("newmtl m{k}\nKd 0.5 0.5 0.5\n"))
        .collect();
    std::fs::write(&mtl, text).unwrap();
    let out = dir.join("g.png");
    let o = shadelab(&[
        "gallery",
        "--materials",
        mtl.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_bad_input(&o, "20000 materials in rows of");
    assert!(!out.exists());
}

/// A field of view or orthographic height too small for 32-bit floats is
/// refused (drawn, half its covered pixels went missing).
#[test]
fn pixels_finer_than_the_gpus_floats_are_refused() {
    let dir = temp_dir("fine");
    let out = dir.join("o.png");
    for (camera, expected) in [
        ("fov_y = 1e-8", "widen fov_y to at least"),
        (
            "projection = \"orthographic\"\nheight = 1e-9",
            "orthographic camera a height of at least",
        ),
    ] {
        let scene = dir.join("s.toml");
        std::fs::write(
            &scene,
            format!(
                "[output]\nwidth = 32\nheight = 24\n[camera]\n{camera}\n[[light]]\n[[object]]\n"
            ),
        )
        .unwrap();
        let Some(o) = shadelab_gpu(&[
            "render",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--validation",
        ]) else {
            return;
        };
        assert_bad_input(&o, expected);
    }
    let Some(o) = shadelab_gpu(&[
        "render",
        "scenes/light-point.toml",
        "--fov",
        "1e-30",
        "-o",
        out.to_str().unwrap(),
        "--validation",
    ]) else {
        return;
    };
    assert_bad_input(&o, "widen fov_y");
    assert!(!out.exists());
}

/// Reflection views draw the scene again for each reflector: their work is
/// bounded from the counts before any view is laid out.
#[test]
fn reflection_views_beyond_their_budget_are_refused_before_any_is_drawn() {
    let dir = temp_dir("tori");
    let mut text =
        String::from("[output]\nwidth = 32\nheight = 24\n[lighting]\ncube_map = 8\n[[light]]\n");
    for k in 0..200 {
        text += &format!(
            "[[object]]\nmesh = \"torus\"\ntranslate = [{k}, 0, 0]\nmaterial = {{ reflect = 0.5 }}\n"
        );
    }
    let scene = dir.join("tori.toml");
    std::fs::write(&scene, text).unwrap();
    let out = dir.join("t.png");
    let Some(o) = shadelab_gpu(&[
        "render",
        scene.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--validation",
    ]) else {
        return;
    };
    assert_bad_input(&o, "would draw the scene's");
}

/// `render --watch` sees the scene again when its folder is deleted and
/// made again, and edits in the new folder after that; and a program that
/// keeps reading the output beside the scene (an image viewer polling it)
/// holds no render off.
#[test]
fn watch_follows_a_remade_folder_and_ignores_readers_of_its_output() {
    let dir = temp_dir("watch-remade");
    let folder = dir.join("scene");
    let scene = "[output]\nwidth = 16\nheight = 16\n[[light]]\n[[object]]\nmaterial = \"gold\"\n";
    std::fs::create_dir(&folder).unwrap();
    std::fs::write(folder.join("s.toml"), scene).unwrap();
    let out = folder.join("out.png");
    let watcher = common::Spawned::new(
        &[
            "render",
            "scene/s.toml",
            "-o",
            "scene/out.png",
            "--watch",
            "--validation",
        ],
        Some(&dir),
    );
    let first = watcher.next_line();
    if !first.starts_with('[') && !common::require_gpu() {
        eprintln!("skipped: {first}");
        return;
    }
    assert!(first.contains("] rendered"), "{first}");
    // The next render, past any error of a moment when the folder was gone.
    let rendered = |what: &str| loop {
        let line = watcher.next_line();
        if line.contains("] rendered") {
            break;
        }
        // Only the moment the folder was gone may fail (never validation).
        assert!(
            (line.contains("] error: ") && line.contains("No such file or directory"))
                || line.contains("changed while"),
            "after {what}: {line}"
        );
    };
    // A reader polling the output the whole time.
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let reader = {
        let (stop, out) = (stop.clone(), out.clone());
        std::thread::spawn(move || {
            while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                let _ = std::fs::read(&out);
                std::thread::sleep(std::time::Duration::from_millis(10));
            }
        })
    };
    std::fs::write(folder.join("s.toml"), scene.replace("gold", "ruby")).unwrap();
    rendered("an edit, with the output read all along");
    std::fs::remove_dir_all(&folder).unwrap();
    std::fs::create_dir(&folder).unwrap();
    std::fs::write(folder.join("s.toml"), scene.replace("gold", "jade")).unwrap();
    rendered("the folder made again");
    let jade = std::fs::read(&out).unwrap();
    // An edit in the new folder: seen by its new watch.
    std::fs::write(folder.join("s.toml"), scene.replace("gold", "emerald")).unwrap();
    rendered("an edit in the folder made again");
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    reader.join().unwrap();
    assert!(std::fs::read(&out).unwrap() != jade, "emerald is not jade");
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]

    /// A PNG with bytes changed and its end cut off is read or refused with
    /// an error naming it: never a panic.
    #[test]
    fn a_damaged_png_is_read_or_refused(
        changes in proptest::collection::vec((0usize..4096, proptest::prelude::any::<u8>()), 0..6),
        keep in 0usize..4096,
    ) {
        let mut bytes = Vec::new();
        let pixels: Vec<u8> = (0..16 * 16 * 4).map(|i| (i * 7 % 251) as u8).collect();
        image::RgbaImage::from_raw(16, 16, pixels)
            .unwrap()
            .write_to(&mut std::io::Cursor::new(&mut bytes), image::ImageFormat::Png)
            .unwrap();
        for (at, value) in changes {
            let n = bytes.len();
            bytes[at % n] = value;
        }
        bytes.truncate(keep.max(1));
        let dir = temp_dir("png-props");
        let path = dir.join("damaged.png");
        std::fs::write(&path, &bytes).unwrap();
        if let Err(e) = shadelab::input::read_png(&path) {
            proptest::prop_assert!(e.to_string().contains("damaged.png"), "{e}");
        }
    }
}
