//! `shadelab gallery`: the default grid in table order with labels, each
//! cell equal to a single-sphere render of its material, one render pass, and
//! the options and their errors.

mod common;

use shadelab::gallery::{self, Axis, Options};
use shadelab::material::TABLE;
use shadelab::{mesh, RenderedImage};

fn crop(image: &RenderedImage, [x, y, w, h]: [u32; 4]) -> Vec<u8> {
    let mut out = Vec::new();
    for row in y..y + h {
        let start = ((row * image.width + x) * 4) as usize;
        out.extend_from_slice(&image.rgba[start..start + (w * 4) as usize]);
    }
    out
}

use common::temp_dir;

use common::{shadelab, shadelab_gpu};

#[test]
fn default_gallery_cells_match_single_sphere_renders() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    let options = Options::default();
    let (image, layout) = gallery::render(&mut r, &options).unwrap();
    assert_eq!((image.width, image.height), (1024, layout.height));
    assert_eq!(image.draws, 24, "one draw per sphere, in one render pass");
    let names: Vec<&str> = layout.cells.iter().map(|c| c.material.as_str()).collect();
    assert_eq!(
        names,
        TABLE.iter().map(|e| e.name).collect::<Vec<_>>(),
        "table order"
    );
    for (k, cell) in layout.cells.iter().enumerate() {
        // Row-major 6 x 4.
        assert_eq!(cell.viewport[0], layout.cells[k % 6].viewport[0]);
        assert_eq!(cell.viewport[1], layout.cells[(k / 6) * 6].viewport[1]);
        let m = &options.materials[k].1;
        let scene = gallery::cell_scene(&options, m, &cell.variant, layout.cell).unwrap();
        let single = r.render(&scene, &mesh::build_all(&scene).unwrap()).unwrap();
        let got = crop(&image, cell.viewport);
        let worst = got
            .iter()
            .zip(&single.rgba)
            .map(|(a, b)| a.abs_diff(*b))
            .max()
            .unwrap();
        assert!(
            worst <= 1,
            "{}: the cell differs from its single render by {worst}/255",
            cell.material
        );
        // The label strip under the sphere is inked (the name and the exponent).
        let [x, y, w, _] = cell.viewport;
        let strip = crop(&image, [x, y + layout.cell, w, layout.label]);
        let inked = strip.chunks(4).filter(|p| p[0] > 100).count();
        assert!(inked > 30, "{}: no label under the sphere", cell.material);
    }
}

#[test]
fn a_cell_matches_the_cli_render_of_its_scene_file() {
    let dir = temp_dir("cli-cell");
    let options = Options::default();
    let layout = gallery::layout(&options).unwrap();
    let k = 4; // ruby
    let text = gallery::cell_scene_text(
        &options,
        &options.materials[k].1,
        &layout.cells[k].variant,
        layout.cell,
    );
    std::fs::write(dir.join("ruby.toml"), text).unwrap();
    let single = dir.join("ruby.png");
    let grid = dir.join("gallery.png");
    let Some(a) = shadelab_gpu(&[
        "render",
        dir.join("ruby.toml").to_str().unwrap(),
        "-o",
        single.to_str().unwrap(),
        "--validation",
    ]) else {
        return;
    };
    assert!(a.status.success(), "{}", String::from_utf8_lossy(&a.stderr));
    let b = shadelab(&["gallery", "-o", grid.to_str().unwrap(), "--validation"]);
    assert!(b.status.success(), "{}", String::from_utf8_lossy(&b.stderr));
    let single = image::open(&single).unwrap().to_rgb8();
    let grid = image::open(&grid).unwrap().to_rgb8();
    let [x, y, w, h] = layout.cells[k].viewport;
    let mut worst = 0;
    for j in 0..h {
        for i in 0..w {
            let (p, q) = (single.get_pixel(i, j), grid.get_pixel(x + i, y + j));
            worst = worst.max((0..3).map(|c| p[c].abs_diff(q[c])).max().unwrap());
        }
    }
    assert!(
        worst <= 1,
        "ruby cell differs by {worst}/255 from `shadelab render`"
    );
}

#[test]
fn comparisons_have_headings_and_one_column_per_variant() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    for (axis, columns) in [(Axis::Shading, 3), (Axis::Model, 2), (Axis::Light, 3)] {
        let options = Options {
            materials: gallery::named_materials("gold,jade").unwrap(),
            compare: Some(axis),
            width: 96 * columns,
            ..Options::default()
        };
        let (image, layout) = gallery::render(&mut r, &options).unwrap();
        assert_eq!(layout.cells.len(), 2 * columns as usize);
        assert_eq!(image.draws, 2 * columns as usize);
        assert!(layout.heading > 0);
        let heading = crop(&image, [0, 0, image.width, layout.heading]);
        assert!(
            heading.chunks(4).filter(|p| p[0] > 100).count() > 30,
            "{axis:?}: no headings"
        );
        // Variants differ: the first row's cells are not all the same picture.
        let a = crop(&image, layout.cells[0].viewport);
        let b = crop(&image, layout.cells[1].viewport);
        assert_ne!(a, b, "{axis:?}");
    }
}

#[test]
fn without_labels_the_strips_are_background() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    let options = Options {
        materials: gallery::named_materials("pearl").unwrap(),
        labels: false,
        columns: 1,
        width: 64,
        background: glam::DVec3::new(0.0, 0.0, 1.0),
        ..Options::default()
    };
    let (image, layout) = gallery::render(&mut r, &options).unwrap();
    assert_eq!((layout.label, image.height), (0, 64));
    assert_eq!(image.pixel(0, 0), [0, 0, 255, 255]);
}

#[test]
fn each_writes_one_png_per_cell() {
    let dir = temp_dir("each");
    let out = dir.join("g.png");
    let Some(o) = shadelab_gpu(&[
        "gallery",
        "-o",
        out.to_str().unwrap(),
        "--materials",
        "emerald,white_plastic",
        "--cell",
        "48",
        "--each",
        dir.join("cells").to_str().unwrap(),
    ]) else {
        return;
    };
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // Off a terminal, no progress bar: one line a cell.
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.lines().all(|l| l.starts_with("step ")), "{stderr}");
    assert!(stderr.contains("step 1/2: emerald.png"), "{stderr}");
    for name in ["emerald.png", "white-plastic.png"] {
        let img = image::open(dir.join("cells").join(name)).unwrap();
        assert_eq!((img.width(), img.height()), (48, 48));
    }
    // As wide as its two materials, no empty columns.
    assert_eq!(image::open(&out).unwrap().width(), 48 * 2);
}

/// A gallery of a few materials is as wide as they are; a comparison's
/// blocks stand apart, each variant's heading fits its cell whole, and a
/// shadowed cell shows its whole floor inside it.
#[test]
fn layouts_fit_the_materials_given() {
    let few = |names: &str, compare: Option<Axis>| Options {
        materials: gallery::named_materials(names).unwrap(),
        compare,
        ..Options::default()
    };
    let two = few("gold,jade", None);
    assert_eq!(gallery::blocks_per_row(&two), 2);
    assert_eq!(gallery::default_width(&two), 341);
    let o = Options { width: 341, ..two };
    let l = gallery::layout(&o).unwrap();
    assert_eq!(l.cell, 170);
    assert!(l
        .cells
        .iter()
        .all(|c| c.viewport[0] + c.viewport[2] <= l.width));
    // Comparison blocks with a gutter between them.
    let depth = few("gold,jade,ruby", Some(Axis::Depth));
    let o = Options {
        width: u32::try_from(gallery::default_width(&depth)).unwrap(),
        ..depth
    };
    let l = gallery::layout(&o).unwrap();
    assert_eq!(l.cell, 128);
    let per_block = l.columns.len();
    let first = &l.cells[per_block - 1].viewport;
    let next = &l.cells[per_block].viewport;
    let gap = next[0] - (first[0] + first[2]);
    assert!(gap >= 8, "blocks {gap} pixels apart");
    for v in &l.columns {
        for line in v.heading.lines() {
            let (fitted, _) =
                shadelab::text::fit(line, l.label as f32 * 0.42, l.cell as f32 * 0.94);
            assert_eq!(fitted, line, "the heading {line:?} is cut");
        }
    }
    assert!(
        l.heading as f32 >= l.label as f32 * 1.2,
        "two heading lines: {}",
        l.heading
    );
}

/// `--shadows`: each cell's floor lies inside the cell (background all
/// round it), and the shadow on it, so neighbouring floors do not touch.
#[test]
fn shadowed_cells_hold_their_floors() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    let options = Options {
        materials: gallery::named_materials("gold,jade,ruby").unwrap(),
        shadows: true,
        labels: false,
        samples: 1,
        width: 300,
        ..Options::default()
    };
    let (image, layout) = gallery::render(&mut r, &options).unwrap();
    let bg = [64u8, 64, 64];
    for cell in &layout.cells {
        let [x, y, w, h] = cell.viewport;
        for k in 0..w {
            for (px, py) in [(x + k, y), (x + k, y + h - 1)] {
                assert_eq!(
                    image.pixel(px, py)[..3],
                    bg,
                    "{}: edge at {px},{py}",
                    cell.material
                );
            }
        }
        for k in 0..h {
            for (px, py) in [(x, y + k), (x + w - 1, y + k)] {
                assert_eq!(
                    image.pixel(px, py)[..3],
                    bg,
                    "{}: edge at {px},{py}",
                    cell.material
                );
            }
        }
    }
    assert!(r.finish().is_empty());
}

#[test]
fn custom_materials_from_mtl_and_toml_files() {
    let dir = temp_dir("files");
    std::fs::write(
        dir.join("m.mtl"),
        "newmtl glowing\nKd 0.2 0.2 0.2\nKe 0.3 0.1 0.0\nNs 20\nmap_Kd wood.png\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("m.toml"),
        "[teal]\ndiffuse = [0.0, 0.5, 0.5]\nshininess = 30.0\n",
    )
    .unwrap();
    for file in ["m.mtl", "m.toml"] {
        let out = dir.join(format!("{file}.png"));
        let Some(o) = shadelab_gpu(&[
            "gallery",
            "-o",
            out.to_str().unwrap(),
            "--materials",
            dir.join(file).to_str().unwrap(),
            "--cell",
            "40",
        ]) else {
            return;
        };
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{file}: {stderr}");
        assert!(out.exists());
        // What the MTL has and the gallery does not use is said, as a
        // scene's OBJ library says it.
        let warned = stderr.contains("warning: ")
            && stderr.contains("not used by shadelab")
            && stderr.contains("map_Kd");
        assert_eq!(warned, file == "m.mtl", "{file}: {stderr}");
    }
}

#[track_caller]
fn assert_rejected(args: &[&str], expected: &str) {
    let dir = temp_dir("rejected");
    let out = dir.join("never.png");
    let mut all = vec!["gallery", "-o", out.to_str().unwrap()];
    all.extend_from_slice(args);
    let o = shadelab(&all);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    // One line, but for an option clap rejects: its whole message follows.
    let from_clap = stderr.contains("For more information, try '--help'.");
    assert!(stderr.lines().count() == 1 || from_clap, "{stderr}");
    assert!(
        stderr.starts_with("error: ") && stderr.lines().next().unwrap().contains(expected),
        "expected {expected:?}: {stderr}"
    );
    assert!(!out.exists());
}

#[test]
fn bad_options_exit_2_with_a_clear_message() {
    assert_rejected(
        &["--materials", "ruby,rubby"],
        "unknown material \"rubby\"; did you mean \"ruby\"?",
    );
    assert_rejected(&["--materials", "turqoise"], "did you mean \"turquoise\"?");
    let dir = temp_dir("bad-files");
    std::fs::write(dir.join("bad.mtl"), "newmtl x\nKd 1 1\n").unwrap();
    assert_rejected(
        &["--materials", dir.join("bad.mtl").to_str().unwrap()],
        "bad.mtl:2:1: Kd takes 3 (or 1) number(s)",
    );
    std::fs::write(
        dir.join("bad.toml"),
        "[x]\ndiffuse = [1.0, 2.0, \"three\"]\n",
    )
    .unwrap();
    assert_rejected(
        &["--materials", dir.join("bad.toml").to_str().unwrap()],
        "bad.toml:2:",
    );
    assert_rejected(
        &["--materials", dir.join("missing.mtl").to_str().unwrap()],
        "missing.mtl",
    );
    assert_rejected(&["--background", "2,0,0"], "components must be in 0..1");
    assert_rejected(&["--background", "#12345"], "not a #rrggbb or #rgb colour");
    assert_rejected(&["--light-position", "1,2"], "expected X,Y,Z");
    assert_rejected(&["--width", "40"], "too small");
    assert_rejected(&["--shading", "toon"], "invalid value 'toon'");
    let o = shadelab(&["gallery", "-o", "x.jpg"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("output must be a .png file"));
}

/// The default background shows the table's darkest materials: black
/// plastic and black rubber stand out from it (on black they vanish).
#[test]
fn the_default_background_shows_black_materials() {
    let dir = temp_dir("dark-materials");
    let out = dir.join("g.png");
    let Some(o) = shadelab_gpu(&[
        "gallery",
        "-o",
        out.to_str().unwrap(),
        "--materials",
        "black_plastic,black_rubber",
        "--no-labels",
        "--columns",
        "2",
        "--width",
        "128",
    ]) else {
        return;
    };
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let img = image::open(&out).unwrap().to_rgb8();
    let background = img.get_pixel(1, 1)[0];
    assert!(background > 40, "a grey background: {background}");
    for x in [32, 96] {
        // The lower left of each sphere, away from its highlight.
        let body = img.get_pixel(x - 8, 40)[0];
        assert!(
            background - body > 40,
            "cell at {x}: body {body} on {background}"
        );
    }
}

/// An option `--compare` sets itself is refused, not silently ignored.
#[test]
fn options_the_comparison_overrides_are_errors() {
    for (args, expected) in [
        (
            &["--compare", "shading", "--shading", "flat"][..],
            "--shading has no effect with --compare shading",
        ),
        (
            &["--compare", "model", "--model", "phong"][..],
            "--model has no effect",
        ),
        (
            &["--compare", "light", "--light", "spot"][..],
            "--light has no effect",
        ),
        (
            &["--compare", "depth", "--format", "rgb565"][..],
            "--format has no effect",
        ),
    ] {
        assert_rejected(args, expected);
    }
}

/// Labels stay inside their cells however small the cells are: shrunk, then
/// abbreviated, so no label reaches a cell boundary (the boundary columns of
/// the label band are all background).
#[test]
fn labels_fit_small_cells() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    for cell in [32u32, 48, 80] {
        let options = Options {
            width: cell * 6,
            samples: 1,
            ..Options::default()
        };
        let (image, layout) = gallery::render(&mut r, &options).unwrap();
        let background = image.pixel(0, 0);
        let mut checked = 0;
        for c in &layout.cells {
            let [x, y, w, h] = c.viewport;
            for row in y + h..(y + h + layout.label).min(image.height) {
                for edge in [x, x + w - 1] {
                    assert_eq!(
                        image.pixel(edge, row),
                        background,
                        "cell {cell}: {} at ({edge}, {row})",
                        c.material
                    );
                    checked += 1;
                }
            }
        }
        assert!(checked > 0);
    }
}

/// `text::fit` keeps text that fits, shrinks what is a little too wide, and
/// abbreviates (with an ellipsis) what shrinking cannot fit.
#[test]
fn text_fits_by_shrinking_then_abbreviating() {
    use shadelab::text::{fit, width};
    assert_eq!(fit("jade", 20.0, 1000.0), ("jade".to_owned(), 20.0));
    let w = width("yellow rubber", 20.0);
    let (same, px) = fit("yellow rubber", 20.0, w * 0.8);
    assert_eq!(same, "yellow rubber");
    assert!((px - 16.0).abs() < 1e-3, "{px}");
    let (short, px) = fit("yellow rubber", 20.0, w * 0.3);
    assert!(
        short.ends_with('…') && short.len() < "yellow rubber".len(),
        "{short}"
    );
    assert!(width(&short, px) <= w * 0.3);
}

/// The colour-depth comparison is a 16-bit image: its rgba16 column keeps
/// all 16 bits (values an 8-bit image cannot hold), the others their exact
/// levels (rgba8's are multiples of 257, rgb565's red multiples of 65535/31).
#[test]
fn the_depth_comparison_keeps_sixteen_bits() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    let options = Options {
        materials: gallery::named_materials("pearl").unwrap(),
        compare: Some(Axis::Depth),
        width: 4 * 64,
        samples: 1,
        ..Options::default()
    };
    let (image, layout) = gallery::render(&mut r, &options).unwrap();
    let wide = image.rgba16.as_ref().expect("a 16-bit image");
    let values = |column: usize| -> Vec<u16> {
        let [x, y, w, h] = layout.cells[column].viewport;
        (y + h / 4..y + 3 * h / 4)
            .flat_map(|py| (x + w / 4..x + 3 * w / 4).map(move |px| (py, px)))
            .map(|(py, px)| wide[((py * image.width + px) * 4) as usize])
            .collect()
    };
    assert!(values(0).iter().all(|v| v % 257 == 0), "rgba8 levels");
    let red565: Vec<u16> = (0..32)
        .map(|l| shadelab::quantize::expand_to_16(l, 5))
        .collect();
    assert!(
        values(1).iter().all(|v| red565.contains(v)),
        "rgb565 levels"
    );
    assert!(
        values(3).iter().any(|v| v % 257 != 0),
        "rgba16 keeps its bits"
    );
}

/// Anti-aliasing is on in the gallery by default (4 samples) and off in a
/// scene (1), as the README says.
#[test]
fn the_gallery_multisamples_by_default_and_a_scene_does_not() {
    assert_eq!(Options::default().samples, 4);
    assert_eq!(common::parse("s.toml", "").output.samples, 1);
}

/// `--compare` keeps the materials' grid: by default the lecture's table
/// stays 6 x 4, each block holding the variants side by side, so the image
/// is no taller than twice its width.
#[test]
fn comparisons_keep_the_material_grid() {
    for (axis, variants) in [
        (Axis::Shading, 3),
        (Axis::Model, 2),
        (Axis::Light, 3),
        (Axis::Depth, 4),
    ] {
        let options = Options {
            compare: Some(axis),
            ..Options::default()
        };
        let layout = gallery::layout(&options).unwrap();
        assert_eq!(layout.cells.len(), 24 * variants);
        let rows: std::collections::BTreeSet<u32> =
            layout.cells.iter().map(|c| c.viewport[1]).collect();
        assert_eq!(rows.len(), 4, "{axis:?}: four rows of blocks");
        assert_eq!(layout.block(), layout.cell * variants as u32);
        assert!(
            layout.height <= 2 * layout.width,
            "{axis:?}: {}x{}",
            layout.width,
            layout.height
        );
        // One material's variants sit side by side in its block.
        let first: Vec<u32> = layout.cells[..variants]
            .iter()
            .map(|c| c.viewport[0])
            .collect();
        assert!(
            first.windows(2).all(|w| w[1] == w[0] + layout.cell),
            "{first:?}"
        );
    }
}

#[test]
fn shadows_put_each_sphere_over_a_floor_with_its_exact_shadow() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    let options = Options {
        shadows: true,
        samples: 1,
        width: 384,
        labels: false,
        ..Options::default()
    };
    let layout = gallery::layout(&options).unwrap();
    let scene = gallery::gallery_scene(&options, &layout).unwrap();
    assert_eq!(scene.objects.len(), 48, "a sphere and a floor a cell");
    let gpu = r
        .render_with_depth(&scene, &mesh::build_all(&scene).unwrap())
        .unwrap();
    // The exact spheres and floors, with exact shadow rays.
    let exact = shadelab::reference::analytic::render(&scene).unwrap();
    let mut unlit = scene.clone();
    unlit.lights[0].shadow = false;
    let without = shadelab::reference::analytic::render(&unlit).unwrap();
    let (mut covered, mut agree, mut shadowed) = (0, 0, 0);
    for i in 0..exact.object.len() {
        if exact.object[i] < 0 {
            continue;
        }
        covered += 1;
        let px = |img: &[u8]| [img[4 * i], img[4 * i + 1], img[4 * i + 2]];
        let (a, b) = (px(&exact.image.rgba), px(&gpu.rgba));
        agree += usize::from((0..3).all(|c| a[c].abs_diff(b[c]) <= 2));
        shadowed += usize::from(a != px(&without.image.rgba));
    }
    eprintln!("{agree} of {covered} covered pixels agree to 2/255, {shadowed} in shadow");
    // Off by more only at the tessellated spheres' silhouettes.
    assert!(agree * 100 >= covered * 97, "{agree} of {covered} agree");
    assert!(
        shadowed > 24 * 50,
        "every cell shows a shadow: {shadowed} pixels"
    );
    assert!(r.finish().is_empty());
}

#[test]
fn an_environment_makes_every_material_reflect_it() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    let sky =
        shadelab::scene::EnvironmentImage::read(std::path::Path::new("scenes/sky.png")).unwrap();
    let options = Options {
        environment: Some(std::sync::Arc::new(sky)),
        samples: 1,
        width: 384,
        labels: false,
        ..Options::default()
    };
    let layout = gallery::layout(&options).unwrap();
    let scene = gallery::gallery_scene(&options, &layout).unwrap();
    for (o, (_, m)) in scene.objects.iter().zip(&options.materials) {
        assert_eq!(o.material.reflect, gallery::gallery_reflect(m));
    }
    let gpu = r
        .render_with_depth(&scene, &mesh::build_all(&scene).unwrap())
        .unwrap();
    // The exact spheres, each reflecting the sky (and not its neighbours,
    // which share its place in another viewport).
    let exact = shadelab::reference::analytic::render(&scene).unwrap();
    let (mut covered, mut agree) = (0, 0);
    for i in 0..exact.object.len() {
        if exact.object[i] < 0 {
            continue;
        }
        covered += 1;
        agree += usize::from(
            (0..3).all(|c| exact.image.rgba[4 * i + c].abs_diff(gpu.rgba[4 * i + c]) <= 4),
        );
    }
    eprintln!("{agree} of {covered} covered pixels agree to 4/255");
    // The default cells are exact spheres: their mirror rays are the
    // reference's (measured: every pixel).
    assert!(agree * 1000 >= covered * 999, "{agree} of {covered} agree");
    assert!(r.finish().is_empty());
}

/// The default gallery draws exact spheres (ray-cast, as `quality = "auto"`
/// picks for spheres of a cell's size); a shading method asked for
/// (`ray_cast` off, as `--shading` and `--compare shading` set it) draws
/// its tessellated mesh.
#[test]
fn default_cells_are_exact_spheres_and_an_asked_for_shading_is_a_mesh() {
    use shadelab::scene::Surface;
    for (ray_cast, surface) in [(true, Surface::RayCast), (false, Surface::Mesh)] {
        let options = Options {
            ray_cast,
            ..Options::default()
        };
        let layout = gallery::layout(&options).unwrap();
        let scene = gallery::gallery_scene(&options, &layout).unwrap();
        assert!(
            scene.objects.iter().all(|o| o.surface == surface),
            "ray_cast {ray_cast}"
        );
    }
}
