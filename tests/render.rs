//! Whole-frame behaviour on the GPU, with validation on: normal
//! transformation under non-uniform scale, the numerical guards, flat faces,
//! determinism and device limits.

mod common;

use common::{assert_rgb, renderer};
use glam::DVec3;

const SIZE: u32 = 65;

fn pixel_to_world(i: u32, j: u32) -> (f64, f64) {
    let step = 4.0 / f64::from(SIZE);
    (
        (f64::from(i) + 0.5) * step - 2.0,
        2.0 - (f64::from(j) + 0.5) * step,
    )
}

fn ortho(body: &str) -> String {
    format!(
        "[output]\nwidth = {SIZE}\nheight = {SIZE}\n[camera]\nprojection = \"orthographic\"\nheight = 4.0\n\
         [lighting]\nglobal_ambient = [0.0, 0.0, 0.0]\n{body}"
    )
}

/// Lecture, "Normal Transformation": a sphere scaled by (2, 0.5, 1) is an ellipsoid
/// whose true normal at (x, y, z) is (x / 4, y / 0.25, z) normalised. Rendered with
/// the inverse transpose it matches; the plain model-view matrix would be far off.
#[test]
fn non_uniformly_scaled_sphere_shades_with_the_inverse_transpose() {
    let Some(mut r) = renderer() else { return };
    let img = r.render_text(
        "ellipsoid.toml",
        &ortho(
            "[[light]]\ntype = \"directional\"\nto_light = [0.0, 0.0, 1.0]\nspecular = [0.0, 0.0, 0.0]\n\
             [[object]]\nmesh = \"sphere\"\nsegments = 256\nnormals = \"file\"\nshading = \"phong\"\n\
             scale = [2.0, 0.5, 1.0]\nmaterial = { ambient = [0.0, 0.0, 0.0], diffuse = [1.0, 1.0, 1.0] }\n",
        ),
    );
    let (a, b) = (2.0, 0.5);
    let mut checked = 0;
    for (i, j) in [(52, 29), (40, 30), (20, 36), (56, 32), (33, 27)] {
        let (x, y) = pixel_to_world(i, j);
        let z2 = 1.0 - (x / a).powi(2) - (y / b).powi(2);
        assert!(
            z2 > 0.05,
            "pixel ({i}, {j}) is not well inside the ellipsoid"
        );
        let z = z2.sqrt();
        let exact = DVec3::new(x / (a * a), y / (b * b), z).normalize();
        // The plain matrix maps the unit-sphere normal p = (x / a, y / b, z) to (x, y, z).
        let plain = DVec3::new(x, y, z).normalize();
        assert_rgb(&img, i, j, [exact.z; 3], 2.0);
        if (exact.z - plain.z).abs() * 255.0 > 10.0 {
            checked += 1;
        }
    }
    assert!(
        checked >= 3,
        "the chosen pixels should tell the two matrices apart"
    );
}

#[test]
fn shininess_zero_gives_full_specular_where_lit() {
    let Some(mut r) = renderer() else { return };
    let img = r.render_text(
        "shininess0.toml",
        &ortho(
            "[[light]]\ntype = \"directional\"\nto_light = [0.0, 0.6, 0.8]\ndiffuse = [0.0, 0.0, 0.0]\nspecular = [0.5, 0.25, 0.1]\n\
             [[object]]\nmesh = \"plane\"\nrotate = [90.0, 0.0, 0.0]\nscale = [3.0, 3.0, 3.0]\n\
             material = { ambient = [0.0, 0.0, 0.0], diffuse = [0.0, 0.0, 0.0], specular = [1.0, 1.0, 1.0], shininess = 0.0 }\n",
        ),
    );
    // x^0 = 1 (GL's convention) wherever N.L > 0.
    assert_rgb(&img, 32, 32, [0.5, 0.25, 0.1], 1.0);
    assert_rgb(&img, 3, 60, [0.5, 0.25, 0.1], 1.0);
}

#[test]
fn light_opposite_the_viewer_gives_no_highlight_and_no_nan() {
    let Some(mut r) = renderer() else { return };
    // Seen from behind (rotate -90 makes the plane face -Z) and lit from behind with
    // an infinite viewer: L = -V, so H = L + V = 0. The guard gives N.H = 0.
    let img = r.render_text(
        "l-minus-v.toml",
        &ortho(
            "local_viewer = false\n[[light]]\ntype = \"directional\"\nto_light = [0.0, 0.0, -1.0]\n\
             diffuse = [0.5, 0.5, 0.5]\nspecular = [1.0, 1.0, 1.0]\n\
             [[object]]\nmesh = \"plane\"\nrotate = [-90.0, 0.0, 0.0]\nscale = [3.0, 3.0, 3.0]\n\
             material = { ambient = [0.0, 0.0, 0.0], diffuse = [1.0, 0.5, 0.0], specular = [1.0, 1.0, 1.0], shininess = 10.0 }\n",
        ),
    );
    assert_rgb(&img, 32, 32, [0.5, 0.25, 0.0], 1.0);
}

#[test]
fn zero_length_normals_give_ambient_only() {
    let dir = common::temp_dir("zero-normals");
    std::fs::write(
        dir.join("quad.obj"),
        "v -3 -3 0\nv 3 -3 0\nv 3 3 0\nv -3 3 0\nvn 0 0 0\nf 1//1 2//1 3//1 4//1\n",
    )
    .unwrap();
    let Some(mut r) = renderer() else { return };
    for shading in ["gouraud", "phong"] {
        let text = ortho(&format!(
            "[[light]]\ntype = \"point\"\nposition = [0.0, 0.0, 2.0]\nambient = [0.2, 0.2, 0.2]\n\
             [[object]]\nmesh = \"quad.obj\"\nnormals = \"file\"\nshading = \"{shading}\"\n\
             material = {{ ambient = [1.0, 0.5, 0.0], diffuse = [1.0, 1.0, 1.0], specular = [1.0, 1.0, 1.0], shininess = 0.0 }}\n"
        ));
        let scene = shadelab::Scene::parse(&dir.join("zero.toml"), &text).unwrap();
        let img = r.render_scene(&scene);
        assert_rgb(&img, 32, 32, [0.2, 0.1, 0.0], 1.0);
        assert_rgb(&img, 5, 50, [0.2, 0.1, 0.0], 1.0);
    }
}

#[test]
fn a_light_on_the_surface_stays_finite_and_bounded() {
    let Some(mut r) = renderer() else { return };
    for shading in ["flat", "gouraud", "phong"] {
        let img = r.render_text(
            "light-on-surface.toml",
            &ortho(&format!(
                "[[light]]\ntype = \"point\"\nposition = [0.0, 0.0, 0.0]\nambient = [0.2, 0.2, 0.2]\n\
                 [[object]]\nmesh = \"plane\"\nsubdivisions = 2\nrotate = [90.0, 0.0, 0.0]\nshading = \"{shading}\"\n\
                 material = {{ ambient = [1.0, 1.0, 1.0], diffuse = [0.5, 0.5, 0.5], specular = [0.0, 0.0, 0.0] }}\n"
            )),
        );
        // Ambient 0.2 everywhere, plus at most the full diffuse 0.5 (N.L <= 1, att <= 1).
        for (x, y) in [(32, 32), (31, 31), (33, 32), (20, 40)] {
            let v = img.pixel(x, y)[0];
            assert!((50..=180).contains(&v), "{shading} ({x}, {y}): {v}");
        }
    }
}

#[test]
fn flat_shading_gives_each_face_one_color() {
    let Some(mut r) = renderer() else { return };
    let img = r.render_text(
        "flat-cube.toml",
        "[output]\nwidth = 96\nheight = 96\n[lighting]\nshading = \"flat\"\n\
         [[light]]\ntype = \"point\"\nposition = [1.0, 2.0, 3.0]\nattenuation = [1.0, 0.2, 0.0]\n\
         [[object]]\nmesh = \"cube\"\nrotate = [20.0, 30.0, 0.0]\nmaterial = \"gold\"\n",
    );
    // Sample a small block at the centre of the front-right face: one colour.
    let p = img.pixel(52, 52);
    for (x, y) in [(50, 50), (54, 54), (50, 55), (55, 50)] {
        assert_eq!(img.pixel(x, y), p, "({x}, {y})");
    }
}

#[test]
fn two_renders_of_one_scene_are_byte_identical() {
    let text = std::fs::read_to_string("scenes/several-lights.toml").unwrap();
    let Some(mut r) = renderer() else { return };
    let a = r.render_text("scenes/several-lights.toml", &text);
    let b = r.render_text("scenes/several-lights.toml", &text);
    assert!(
        a.rgba == b.rgba,
        "same renderer, same scene, different bytes"
    );
    drop(r);
    let Some(mut r2) = renderer() else { return };
    let c = r2.render_text("scenes/several-lights.toml", &text);
    assert!(a.rgba == c.rgba, "a new renderer gave different bytes");
}

#[test]
fn sizes_beyond_the_device_limit_are_input_errors() {
    let Some(mut r) = renderer() else { return };
    let limit = shadelab::scene::MAX_IMAGE_SIDE;
    let scene = shadelab::Scene::parse(
        std::path::Path::new("big.toml"),
        &format!("[output]\nwidth = {limit}\nheight = 1\n"),
    )
    .unwrap();
    let err = r
        .render(&scene, &[])
        .expect_err("wider than any device allows");
    assert!(err.is_input(), "{err}");
    assert!(
        err.to_string().starts_with("big.toml:2:9: image size"),
        "{err}"
    );
}

/// A prepared frame holds its renderer's device handles: another renderer
/// refuses it (no validation message, no wrong image), its own draws it.
#[test]
fn a_frame_prepared_by_one_renderer_is_refused_by_another() {
    let text = std::fs::read_to_string("scenes/light-point.toml").unwrap();
    let scene = shadelab::Scene::parse(std::path::Path::new("light-point.toml"), &text).unwrap();
    let meshes = shadelab::mesh::build_all(&scene).unwrap();
    let Some(mut a) = renderer() else { return };
    let Some(mut b) = renderer() else { return };
    let prepared = a.prepare(&scene, &meshes).unwrap();
    let err = b
        .read(&prepared, false)
        .expect_err("another renderer's frame");
    assert!(matches!(err, shadelab::Error::Misuse(_)), "{err}");
    assert!(err.to_string().contains("another Renderer"), "{err}");
    assert!(b.draw(&prepared).is_err());
    let own = a.read(&prepared, false).unwrap();
    assert!(own.rgba == a.render(&scene, &meshes).unwrap().rgba);
}

/// `cull = "auto"` (the default) culls a mesh file only when it is closed
/// and wound outward: an open mesh seen from behind stays visible, and a
/// closed one looks the same culled as not.
#[test]
fn auto_culling_keeps_open_meshes_visible_from_both_sides() {
    let dir = common::temp_dir("auto-cull");
    // One triangle wound clockwise as the camera sees it: its back faces us.
    std::fs::write(
        dir.join("tri.obj"),
        "v -2 -2 0\nv 0 2 0\nv 2 -2 0\nf 1 2 3\n",
    )
    .unwrap();
    std::fs::copy("scenes/meshes/icosahedron.obj", dir.join("ico.obj")).unwrap();
    let text = "[output]\nwidth = 32\nheight = 32\n[camera]\nprojection = \"orthographic\"\nheight = 4.0\n\
                [lighting]\nglobal_ambient = [1.0, 1.0, 1.0]\n\
                [[object]]\nmesh = \"tri.obj\"\nmaterial = { ambient = [1.0, 1.0, 1.0] }\n";
    let scene = shadelab::Scene::parse(&dir.join("s.toml"), text).unwrap();
    let meshes = shadelab::mesh::build_all(&scene).unwrap();
    assert!(!meshes[0].closed);
    assert!(!shadelab::mesh::culls_back(&scene.objects[0], &meshes[0]));
    let Some(mut r) = renderer() else { return };
    let image = r.render(&scene, &meshes).unwrap();
    assert_eq!(
        image.pixel(16, 16)[0],
        255,
        "the open triangle's back face is drawn"
    );

    let ico = text.replace("tri.obj", "ico.obj");
    let culled = shadelab::Scene::parse(&dir.join("s.toml"), &ico).unwrap();
    let mut unculled = culled.clone();
    unculled.objects[0].cull = shadelab::scene::Cull::None;
    let culled_meshes = shadelab::mesh::build_all(&culled).unwrap();
    assert!(culled_meshes[0].closed);
    let a = r.render(&culled, &culled_meshes).unwrap();
    let b = r
        .render(&unculled, &shadelab::mesh::build_all(&unculled).unwrap())
        .unwrap();
    assert!(a.rgba == b.rgba, "culling a closed mesh changed the image");
}

/// Triangles left out on the host because they cover no pixel centre
/// change nothing: dense meshes far smaller than their triangles (a culled
/// sphere, an open plane drawn from both sides, a torus cut by the image's
/// edge and the near plane) give the same colour and depth, to the bit, as
/// with those triangles sent (`coverless_on_host` off); and the renderer
/// did leave many out, single-sampled only.
#[test]
fn triangles_that_cover_no_pixel_centre_are_left_out_unseen() {
    let text = "[output]\nwidth = 48\nheight = 40\n[camera]\neye = [0.0, 0.6, 3.2]\nnear = 1.5\n\
                [[light]]\ntype = \"point\"\nposition = [2.0, 3.0, 4.0]\n\
                [[object]]\nmesh = \"sphere\"\nsegments = 256\nmaterial = \"ruby\"\nshading = \"phong\"\n\
                translate = [-0.9, 0.2, 0.0]\nscale = [0.4, 0.4, 0.4]\n\
                [[object]]\nmesh = \"plane\"\nsegments = 200\nmaterial = \"jade\"\n\
                translate = [0.0, -0.5, 0.0]\n\
                [[object]]\nmesh = \"torus\"\nsegments = 128\nmaterial = \"gold\"\nshading = \"flat\"\n\
                translate = [1.3, 0.3, 1.4]\nrotate = [70.0, 0.0, 0.0]\n";
    let scene = common::parse("coverless.toml", text);
    let meshes = shadelab::mesh::build_all(&scene).unwrap();
    let mut all_sent = scene.clone();
    all_sent.lighting.coverless_on_host = false;
    let Some(mut r) = renderer() else { return };
    // What the renderer sent: less than half the triangles, and fewer than
    // with back faces alone left out.
    let total: usize = meshes.iter().map(|m| m.triangle_count()).sum();
    let sent = r.prepare(&scene, &meshes).unwrap().triangles_sent;
    let back_faces_only = r.prepare(&all_sent, &meshes).unwrap().triangles_sent;
    assert!(sent < total / 2, "{sent} of {total} sent");
    assert!(
        sent < back_faces_only * 3 / 4,
        "{sent} against {back_faces_only}"
    );
    // Multisampled, samples are not at the centre: only back faces go.
    let mut multisampled = scene.clone();
    multisampled.output.samples = 4;
    let ms = r.prepare(&multisampled, &meshes).unwrap().triangles_sent;
    assert_eq!(ms, back_faces_only);
    let a = r.render_with_depth(&scene, &meshes).unwrap();
    let b = r.render_with_depth(&all_sent, &meshes).unwrap();
    assert!(
        a.rgba == b.rgba,
        "leaving coverless triangles out changed the colours"
    );
    assert!(a.depth.is_some() && a.depth == b.depth, "or the depths");
    // Every object shows.
    assert!(
        a.rgba
            .chunks_exact(4)
            .filter(|p| p[..3] != [0, 0, 0])
            .count()
            > 48 * 40 / 4
    );
    assert!(r.finish().is_empty());
}

/// An OBJ file of the built-in sphere of `segments`, with its exact normals:
/// a dense mesh as a user might bring one.
fn sphere_obj(segments: u32) -> String {
    use std::fmt::Write as _;
    let scene = shadelab::Scene::parse(
        std::path::Path::new("s.toml"),
        &format!("[[object]]\nsegments = {segments}\n"),
    )
    .unwrap();
    let mesh = shadelab::mesh::build(&scene.objects[0]).unwrap();
    let mut out = String::new();
    for (p, n) in mesh.positions.iter().zip(&mesh.normals) {
        writeln!(out, "v {} {} {}\nvn {} {} {}", p.x, p.y, p.z, n.x, n.y, n.z).unwrap();
    }
    for t in mesh.indices.chunks_exact(3) {
        let [a, b, c] = [t[0] + 1, t[1] + 1, t[2] + 1];
        writeln!(out, "f {a}//{a} {b}//{b} {c}//{c}").unwrap();
    }
    out
}

/// `quality = "auto"` on a 65k-triangle OBJ sphere drawn 170 pixels wide:
/// a simplified level, within the tolerance (P99 1/255) of the full mesh's
/// own render over the interior (a 1-pixel band at the silhouette aside),
/// for a sharp and a broad highlight; a coarse mesh is left as it is.
#[test]
fn quality_auto_simplifies_a_dense_mesh_within_the_tolerance() {
    let dir = common::temp_dir("lod");
    std::fs::write(dir.join("dense.obj"), sphere_obj(256)).unwrap();
    std::fs::copy("scenes/meshes/icosahedron.obj", dir.join("ico.obj")).unwrap();
    let Some(mut r) = renderer() else { return };
    for material in ["chrome", "cyan plastic"] {
        let text = format!(
            "[output]\nwidth = 256\nheight = 256\n[camera]\nprojection = \"orthographic\"\nheight = 3.0\n\
             [[light]]\nposition = [4.0, 6.0, 10.0]\n\
             [[object]]\nmesh = \"dense.obj\"\nmaterial = \"{material}\"\n"
        );
        let full = shadelab::Scene::parse(&dir.join("s.toml"), &text).unwrap();
        let mut auto = full.clone();
        auto.objects[0].auto_quality = true;
        let choices = shadelab::quality::resolve(&mut auto).unwrap();
        let (level, all) = choices[0].triangles.expect("a level was chosen");
        assert!(level * 4 <= all, "{}", choices[0]);
        let mut full = full;
        full.objects[0].shading = auto.objects[0].shading;
        let a = r
            .render_with_depth(&full, &shadelab::mesh::build_all(&full).unwrap())
            .unwrap();
        let b = r
            .render_with_depth(&auto, &shadelab::mesh::build_all(&auto).unwrap())
            .unwrap();
        let ids: Vec<i32> = a
            .coverage()
            .unwrap()
            .iter()
            .map(|&c| i32::from(c) - 1)
            .collect();
        let mask =
            shadelab::reference::compare::interior_mask(256, 256, &b.coverage().unwrap(), &ids);
        let m = shadelab::reference::compare::compare(&b, &a, &mask, 1.0);
        assert!(m.pixels_compared > 18_000, "{m}");
        assert!(m.p99 <= 1.0, "{material}: {m} ({})", choices[0]);
    }

    let text = "[[object]]\nmesh = \"ico.obj\"\nquality = \"auto\"\n";
    let mut coarse = shadelab::Scene::parse(&dir.join("c.toml"), text).unwrap();
    let choice = shadelab::quality::resolve(&mut coarse).unwrap().remove(0);
    assert_eq!(choice.triangles, None, "{choice}");
    assert_eq!(coarse.objects[0].simplify, None);
}

/// Multisampling changes only silhouettes: every pixel whose 3x3
/// neighbourhood is wholly inside the sphere is the same as without it, edge
/// pixels take the fraction of their samples covered, and the resolved
/// alpha is that fraction where alpha is asked for; the accuracy references
/// still compare interiors, so they hold with samples on. A sample count the
/// device lacks is bad input, not a Vulkan failure.
#[test]
fn multisampling_smooths_only_silhouettes() {
    let text = "[output]\nwidth = 64\nheight = 64\n[lighting]\nglobal_ambient = [1.0, 1.0, 1.0]\n\
                [[object]]\nmaterial = { ambient = [1.0, 1.0, 1.0] }\n";
    let one = common::parse("aa.toml", text);
    let mut four = one.clone();
    four.output.samples = 4;
    let Some(mut r) = renderer() else { return };
    let a = r
        .render_with_depth(&one, &shadelab::mesh::build_all(&one).unwrap())
        .unwrap();
    let b = r
        .render_with_depth(&four, &shadelab::mesh::build_all(&four).unwrap())
        .unwrap();
    assert!(b.depth.is_none(), "multisampled depth is not read back");
    let (covered_a, covered_b) = (a.coverage().unwrap(), b.coverage().unwrap());
    let inside = |c: &[bool], x: i32, y: i32| {
        (-1..=1).all(|dy| (-1..=1).all(|dx| c[((y + dy) * 64 + x + dx) as usize]))
    };
    let (mut interior, mut partial) = (0, 0);
    for y in 1..63 {
        for x in 1..63 {
            let (pa, pb) = (a.pixel(x as u32, y as u32), b.pixel(x as u32, y as u32));
            if inside(&covered_a, x, y) {
                interior += 1;
                assert_eq!(pa, pb, "interior pixel ({x}, {y})");
            }
            if pb[0] > 0 && pb[0] < 255 {
                partial += 1;
                assert!(
                    covered_b[(y * 64 + x) as usize],
                    "an edge pixel counts as covered"
                );
            }
        }
    }
    assert!(
        interior > 500 && partial > 40,
        "{interior} interior, {partial} edge pixels"
    );

    let mut clear = four.clone();
    clear.output.alpha = true;
    let c = r
        .render(&clear, &shadelab::mesh::build_all(&clear).unwrap())
        .unwrap();
    let fractions: std::collections::BTreeSet<u8> = c.rgba.chunks_exact(4).map(|p| p[3]).collect();
    assert!(
        fractions.contains(&0) && fractions.contains(&255) && fractions.len() > 2,
        "{fractions:?}"
    );
    // Straight alpha: a white object stays white at its edges.
    assert!(
        c.rgba
            .chunks_exact(4)
            .filter(|p| p[3] > 0)
            .all(|p| p[0] >= 254),
        "unmixed edges"
    );

    let reference =
        shadelab::reference::raster::render(&four, &shadelab::mesh::build_all(&four).unwrap());
    common::assert_close(
        "multisampled against the CPU reference",
        &b,
        &reference,
        1.0,
        0.0,
    );

    let mut eight = one.clone();
    eight.output.samples = 8;
    if let Err(e) = r.render(&eight, &shadelab::mesh::build_all(&eight).unwrap()) {
        assert!(e.is_input() && e.to_string().contains("samples = 8"), "{e}");
    }
}

/// The two multisample resolves (`shadelab::ResolveMethod`): shadelab's
/// subpass gives each pixel the mean of its four samples rounded to the
/// nearest level, so a white object on black resolves to one of 0, 64, 128,
/// 191 and 255 (0/4 ... 4/4 of 255, 127.5 rounding to even); and the driver's
/// resolve attachment agrees with it to 1/255 on every pixel of every output
/// format, alpha included (Vulkan leaves the conversion's rounding to the
/// implementation), and exactly on lavapipe.
#[test]
fn both_resolves_give_the_same_pixels() {
    use shadelab::{ResolveMethod, Validation};
    let white = "[output]\nwidth = 64\nheight = 48\nsamples = 4\n\
                 [lighting]\nglobal_ambient = [1.0, 1.0, 1.0]\n\
                 [[object]]\nmaterial = { ambient = [1.0, 1.0, 1.0] }\n";
    let Some(mut subpass) =
        common::renderer_resolving(Validation::STANDARD, ResolveMethod::Subpass)
    else {
        return;
    };
    let mut attachment =
        common::renderer_resolving(Validation::STANDARD, ResolveMethod::Attachment)
            .expect("a second renderer on the device the first found");
    let lavapipe = subpass.device_info().name.contains("llvmpipe");
    let image = subpass.render_text("white.toml", white);
    let levels: std::collections::BTreeSet<u8> = image.rgba.chunks_exact(4).map(|p| p[0]).collect();
    assert!(levels.len() > 2, "{levels:?}");
    assert!(
        levels.iter().all(|v| [0, 64, 128, 191, 255].contains(v)),
        "{levels:?}"
    );
    let lit = "[output]\nwidth = 64\nheight = 48\nsamples = 4\nFORMAT\n\
               [[light]]\ntype = \"point\"\nposition = [2.0, 3.0, 4.0]\n\
               [[object]]\nmaterial = \"ruby\"\n\
               [[object]]\nmesh = \"cube\"\ntranslate = [1.2, -0.5, -1.0]\nmaterial = \"jade\"\n";
    for format in [
        "format = \"rgba8\"",
        "format = \"rgba8\"\nalpha = true",
        "format = \"rgb565\"",
        "format = \"rgb5a1\"",
        "format = \"rgba16\"\nalpha = true",
    ] {
        let text = lit.replace("FORMAT", format);
        let (a, b) = (
            subpass.render_text("lit.toml", &text),
            attachment.render_text("lit.toml", &text),
        );
        let near = |x: &[u8], y: &[u8]| x.iter().zip(y).all(|(p, q)| p.abs_diff(*q) <= 1);
        assert!(near(&a.rgba, &b.rgba), "{format}: 8-bit pixels");
        if let (Some(x), Some(y)) = (&a.rgba16, &b.rgba16) {
            assert!(
                x.iter().zip(y).all(|(p, q)| p.abs_diff(*q) <= 257),
                "{format}: 16-bit pixels"
            );
        }
        let exact = a.rgba.iter().zip(&b.rgba).filter(|(p, q)| p == q).count();
        eprintln!("{format:?}: {exact} of {} channels equal", a.rgba.len());
        if lavapipe {
            assert!(
                a.rgba == b.rgba && a.rgba16 == b.rgba16,
                "{format}: exact on lavapipe"
            );
        }
    }
    assert!(subpass.finish().is_empty());
    assert!(attachment.finish().is_empty());
}

/// `weld` (the default for a mesh file without normals) merges coincident
/// vertices before smooth normals are derived: a cube written with four
/// vertices of its own per face gets averaged corner normals, as a shared
/// cube would, where `weld = false` leaves every face flat; a tolerance
/// merges corners that differ by less than it.
#[test]
fn welding_merges_coincident_vertices_before_smooth_normals() {
    use std::fmt::Write as _;
    let dir = common::temp_dir("weld");
    let mut obj = String::new();
    let faces: [[[f64; 3]; 4]; 6] = [
        [[-1., -1., 1.], [1., -1., 1.], [1., 1., 1.], [-1., 1., 1.]],
        [
            [1., -1., -1.],
            [-1., -1., -1.],
            [-1., 1., -1.],
            [1., 1., -1.],
        ],
        [[1., -1., 1.], [1., -1., -1.], [1., 1., -1.], [1., 1., 1.]],
        [
            [-1., -1., -1.],
            [-1., -1., 1.],
            [-1., 1., 1.],
            [-1., 1., -1.],
        ],
        [[-1., 1., 1.], [1., 1., 1.], [1., 1., -1.], [-1., 1., -1.]],
        [
            [-1., -1., -1.],
            [1., -1., -1.],
            [1., -1., 1.],
            [-1., -1., 1.],
        ],
    ];
    for (k, f) in faces.iter().enumerate() {
        for v in f {
            // A hair apart on one face, as exporters round.
            let nudge = if k == 0 { 1e-7 } else { 0.0 };
            writeln!(obj, "v {} {} {}", v[0] + nudge, v[1], v[2]).unwrap();
        }
        let b = 4 * k + 1;
        writeln!(obj, "f {} {} {} {}", b, b + 1, b + 2, b + 3).unwrap();
    }
    std::fs::write(dir.join("cube.obj"), obj).unwrap();
    // (vertices, the least any vertex normal leans to its corner's diagonal)
    let built = |extra: &str| {
        let text = format!("[[object]]\nmesh = \"cube.obj\"\n{extra}");
        let scene = shadelab::Scene::parse(&dir.join("s.toml"), &text).unwrap();
        let mesh = shadelab::mesh::build(&scene.objects[0]).unwrap();
        let lean = mesh
            .positions
            .iter()
            .zip(&mesh.normals)
            .map(|(p, n)| n.normalize().dot(p.signum().normalize()))
            .fold(f64::INFINITY, f64::min);
        (mesh.positions.len(), lean)
    };
    // Unwelded, every normal is its face's: 1/sqrt(3) from the diagonal.
    let (n, lean) = built("weld = false\n");
    assert_eq!(n, 24);
    assert!((lean - 3f64.sqrt().recip()).abs() < 1e-9, "{lean}");
    // Welded, the corners average their triangles' normals (two of one
    // face's, one of each other's: 4 / sqrt(18) = 0.943 at the least).
    let (n, lean) = built("weld_tolerance = 1e-5\n");
    assert_eq!(n, 8);
    assert!(lean > 0.94, "{lean}");
    // Exactly (the default), the nudged face stays apart; so it does with a
    // tolerance too small to grid the coordinates (no saturated cells).
    assert_eq!(built("").0, 12);
    assert_eq!(built("weld_tolerance = 1e-300\n").0, 12);
    let bad = shadelab::Scene::parse(
        &dir.join("s.toml"),
        "[[object]]\nmesh = \"cube.obj\"\nweld_tolerance = -1.0\n",
    );
    assert!(bad.unwrap_err().to_string().contains("s.toml:3:18"));
}

/// A turntable's frames (`prepare_views`, then `set_view` per camera) are
/// the images a scene prepared for each camera alone gives, to the bit:
/// GPU culling and uniform lights stand in for the host culling and the
/// pipeline-constant light that a fixed camera allows.
#[test]
fn a_prepared_scene_moved_to_new_cameras_renders_as_if_prepared_for_each() {
    let Some(mut r) = renderer() else {
        return;
    };
    let scene = common::parse(
        "turn.toml",
        "[output]\nwidth = 96\nheight = 96\n[camera]\neye = [0, 1.5, 6]\n\
         [[light]]\ntype = \"point\"\nposition = [3, 4, 5]\n\
         [[object]]\nmesh = \"cube\"\nmaterial = \"ruby\"\ntranslate = [-1.4, 0, 0]\nrotate = [20, 30, 0]\nscale = [0.8, 0.8, 0.8]\n\
         [[object]]\nmesh = \"torus\"\nmaterial = \"gold\"\nshading = \"phong\"\ntranslate = [1.4, 0, 0]\nrotate = [60, 0, 0]\n\
         [[object]]\nmesh = \"sphere\"\nsurface = \"ray-cast\"\nmaterial = \"jade\"\ntranslate = [0, 0, -1.5]\n",
    );
    let meshes = shadelab::mesh::build_all(&scene).unwrap();
    let mut prepared = r.prepare_views(&scene, &meshes).unwrap();
    let mut distinct = std::collections::HashSet::new();
    for k in 0..5 {
        let mut view = scene.clone();
        view.camera.turn(72.0 * f64::from(k));
        let camera = prepared
            .plan()
            .check_camera(&view.camera, "the turned camera")
            .unwrap();
        r.set_view(&mut prepared, &camera).unwrap();
        let turned = r.read(&prepared, false).unwrap();
        let alone = r.render(&view, &meshes).unwrap();
        assert!(
            turned.rgba == alone.rgba,
            "frame {k} differs from its own render"
        );
        distinct.insert(turned.rgba);
    }
    assert_eq!(distinct.len(), 5, "every frame is a different view");
    assert!(r.finish().is_empty());
}

/// `[environment] background = true`: where nothing is drawn, the GPU's
/// image shows the environment each pixel's ray sees, as the analytic and
/// CPU references do (within 1/255, single-sampled and multisampled away
/// from the silhouette), and not the plain background colour.
#[test]
fn the_environment_backdrop_matches_the_references() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    let dir = common::temp_dir("backdrop");
    std::fs::copy("scenes/sky.png", dir.join("sky.png")).unwrap();
    let text = "[output]\nwidth = 96\nheight = 64\nbackground = [1.0, 0.0, 1.0]\n\
        [camera]\neye = [0.0, 1.0, 4.0]\ntarget = [0.0, 0.5, 0.0]\nfov_y = 60.0\n\
        [environment]\nimage = \"sky.png\"\nbackground = true\n\
        [[light]]\ntype = \"directional\"\nto_light = [0.3, 1.0, 0.5]\n\
        [[object]]\nsurface = \"ray-cast\"\nscale = [0.6, 0.6, 0.6]\nmaterial = \"ruby\"\n";
    for samples in [1, 4] {
        let mut scene = shadelab::Scene::parse(&dir.join("s.toml"), text).unwrap();
        scene.output.samples = samples;
        let gpu = r.render_scene(&scene);
        let exact = shadelab::reference::analytic::render(&scene).unwrap();
        let (w, h) = (scene.output.width as i64, scene.output.height as i64);
        let empty = |x: i64, y: i64| {
            (x.clamp(0, w - 1), y.clamp(0, h - 1)) == (x, y)
                && exact.object[(y * w + x) as usize] < 0
        };
        let (mut compared, mut worst) = (0, 0u8);
        let mut magenta = 0;
        for y in 0..h {
            for x in 0..w {
                // Away from the silhouette: the pixel and its neighbours empty.
                if !(-1..=1).all(|dy| (-1..=1).all(|dx| empty(x + dx, y + dy))) {
                    continue;
                }
                let i = 4 * (y * w + x) as usize;
                for c in 0..3 {
                    worst = worst.max(gpu.rgba[i + c].abs_diff(exact.image.rgba[i + c]));
                }
                magenta += usize::from(gpu.rgba[i..i + 3] == [255, 0, 255]);
                compared += 1;
            }
        }
        eprintln!("{samples} samples: {compared} backdrop pixels, worst |d| {worst}");
        assert!(compared > 4000, "{compared}");
        assert!(
            worst <= 1,
            "{samples} samples: the backdrop is off by {worst}/255"
        );
        assert_eq!(magenta, 0, "the background colour shows through");
        // The CPU reference lays in the same backdrop.
        let meshes = shadelab::mesh::build_all(&scene).unwrap();
        let cpu = shadelab::reference::raster::render(&scene, &meshes);
        assert_eq!(cpu.image.rgba[..4], exact.image.rgba[..4]);
    }
}

/// What `--explain` reads from a plan is what the renderer drew from it:
/// the scene pass's draws are the prepared frame's, and every bundled scene
/// plans with no decision left to the GPU side (the draws and triangles
/// match a `prepare` of the scene itself).
#[test]
fn the_plan_explained_is_the_frame_drawn() {
    let Some(mut r) = renderer() else {
        return;
    };
    for name in [
        "mirror-floor",
        "shadow-point",
        "chrome-torus",
        "several-lights",
        "ray-cast",
    ] {
        let path = format!("scenes/{name}.toml");
        let mut scene = shadelab::Scene::load(std::path::Path::new(&path)).unwrap();
        scene.set_size(Some(64), Some(48)).unwrap();
        shadelab::quality::resolve(&mut scene).unwrap();
        let meshes = shadelab::mesh::build_all(&scene).unwrap();
        let plan = r.plan(&scene, &meshes).unwrap();
        let explained = plan.explain(&meshes);
        let draws = explained.passes.iter().find_map(|p| match p {
            shadelab::plan::Pass::Scene { draws, .. } => Some(*draws as usize),
            _ => None,
        });
        let prepared = r.prepare_plan(plan, &meshes).unwrap();
        assert_eq!(draws, Some(prepared.draws), "{name}");
        let again = r.prepare(&scene, &meshes).unwrap();
        assert_eq!(
            (again.draws, again.triangles_sent),
            (prepared.draws, prepared.triangles_sent),
            "{name}"
        );
    }
    assert!(r.finish().is_empty());
}
