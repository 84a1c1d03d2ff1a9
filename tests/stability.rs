//! Stability where methods fail. Each test prints its figures and asserts the
//! documented behaviour (finite, bounded error, no light leak), on the GPU
//! with validation on, against the analytic and CPU references.

mod common;

use shadelab::reference::{compare, raster};
use shadelab::{mesh, RenderedImage, Scene};

fn scene(name: &str, text: &str) -> Scene {
    common::parse(name, text)
}

fn against_analytic(r: &mut shadelab::Renderer, s: &Scene) -> compare::Metrics {
    shadelab::study::gpu_against_analytic(r, s).unwrap().0
}

fn pixel(img: &RenderedImage, x: u32, y: u32) -> [u8; 3] {
    let p = img.pixel(x, y);
    [p[0], p[1], p[2]]
}

/// Lecture, "Polygon Size Mattered": Gouraud misses a highlight inside a large
/// polygon; subdivision brings it back, and the error falls with the level.
#[test]
fn gouraud_missed_highlight_against_subdivision_level() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    let text = std::fs::read_to_string("scenes/gouraud-misses-highlight.toml").unwrap();
    let mut errors = Vec::new();
    for level in 0..=6 {
        let mut s = scene("scenes/gouraud-misses-highlight.toml", &text);
        s.set_size(Some(160), Some(160)).unwrap();
        s.objects[0].subdivide = level;
        let m = against_analytic(&mut r, &s);
        eprintln!(
            "Gouraud, subdivide {level} ({} triangles): {m}",
            2 * 4usize.pow(level)
        );
        errors.push(m.p99);
    }
    assert!(
        errors[0] > 100.0,
        "the unsubdivided square misses the highlight: P99 {}",
        errors[0]
    );
    assert!(errors[6] <= 3.0, "six levels recover it: P99 {}", errors[6]);
    for w in errors.windows(2) {
        assert!(w[1] <= w[0], "the error falls with each level: {errors:?}");
    }
}

/// Flat shading's Mach bands: steps in intensity at every face edge, which
/// the eye exaggerates; Gouraud and Phong are continuous there.
#[test]
fn flat_shading_steps_at_face_edges_and_smooth_shading_does_not() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    let text = "[output]\nwidth = 200\nheight = 200\n[camera]\nprojection = \"orthographic\"\nheight = 2.4\n\
                [[light]]\ntype = \"directional\"\nto_light = [0.3, 0.4, 1.0]\nspecular = [0.0, 0.0, 0.0]\n\
                [[object]]\nsegments = 24\nmaterial = { ambient = [0.0, 0.0, 0.0], diffuse = [0.9, 0.9, 0.9] }\n";
    let mut steps = Vec::new();
    for shading in ["flat", "gouraud", "phong"] {
        let s = scene(
            "mach.toml",
            &text.replace(
                "[[light]]",
                &format!("[lighting]\nshading = \"{shading}\"\n[[light]]"),
            ),
        );
        let img = r
            .render_with_depth(&s, &mesh::build_all(&s).unwrap())
            .unwrap();
        let covered = img.coverage().unwrap();
        // Largest step between horizontal neighbours well inside the disc.
        let mut worst = 0u8;
        for y in 40..160u32 {
            for x in 40..159u32 {
                let (i, j) = ((y * 200 + x) as usize, (y * 200 + x + 1) as usize);
                let (cx, cy) = (f64::from(x) - 99.5, f64::from(y) - 99.5);
                if covered[i] && covered[j] && cx.hypot(cy) < 60.0 {
                    worst = worst.max(pixel(&img, x, y)[0].abs_diff(pixel(&img, x + 1, y)[0]));
                }
            }
        }
        eprintln!("{shading}: largest neighbour step inside the disc {worst}/255");
        steps.push(worst);
    }
    assert!(
        steps[0] >= 10,
        "flat shading has visible steps between faces: {}",
        steps[0]
    );
    assert!(
        steps[1] <= 4 && steps[2] <= 4,
        "smooth shading has none: {steps:?}"
    );
}

/// No light where N.L <= 0: a light just below the surface, whose mirror
/// direction (for the Phong model) points straight at the viewer, leaves only
/// the ambient term; just above, the light is small and bounded.
#[test]
fn no_specular_at_grazing_angles_or_behind_the_surface() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    for (to_light, behind) in [("[0.0, 1.0, -0.001]", true), ("[0.0, 1.0, 0.02]", false)] {
        for model in ["phong", "blinn-phong"] {
            let text = format!(
                "[output]\nwidth = 65\nheight = 65\n[camera]\nprojection = \"orthographic\"\n\
                 [lighting]\nshading = \"phong\"\nmodel = \"{model}\"\nglobal_ambient = [0.0, 0.0, 0.0]\nlocal_viewer = false\n\
                 [[light]]\ntype = \"directional\"\nto_light = {to_light}\nambient = [0.1, 0.1, 0.1]\n\
                 [[object]]\nmesh = \"plane\"\nrotate = [90.0, 0.0, 0.0]\nscale = [3.0, 3.0, 3.0]\n\
                 material = {{ ambient = [1.0, 1.0, 1.0], diffuse = [1.0, 1.0, 1.0], specular = [1.0, 1.0, 1.0], shininess = 1.0 }}\n"
            );
            let s = scene("grazing.toml", &text);
            let img = r.render(&s, &mesh::build_all(&s).unwrap()).unwrap();
            let centre = pixel(&img, 32, 32);
            eprintln!("light {to_light}, {model}: centre {centre:?}");
            if behind {
                assert_eq!(
                    centre,
                    [26, 26, 26],
                    "{model}: only the light's ambient 0.1 when N.L < 0"
                );
            } else {
                // L = (0, 1, 0.02) normalised, V = N = (0, 0, 1): N.L = 0.02. Phong:
                // R.V = N.L = 0.02, so 0.1 + 0.02 + 0.02. Blinn-Phong: N.H = 0.714 even
                // at this grazing angle, so 0.1 + 0.02 + 0.714: the half-vector
                // highlight does not fade as the light grazes, and is then cut to 0
                // once N.L <= 0 (the jump this test shows).
                let l = glam::DVec3::new(0.0, 1.0, 0.02).normalize();
                let h = (l + glam::DVec3::Z).normalize();
                let spec = if model == "phong" { l.z } else { h.z };
                let expected = (0.1 + l.z + spec) * 255.0;
                assert!(
                    (f64::from(centre[0]) - expected).abs() <= 1.5,
                    "{model}: {centre:?}, expected {expected:.1}"
                );
            }
        }
    }
}

/// The spot-cone edge: full spot factor cos^e just inside, nothing outside
/// (GL's hard cone); the jump is exactly cos(cutoff)^exponent.
#[test]
fn the_spot_cone_edge_is_a_clean_cut() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    let text = "[output]\nwidth = 201\nheight = 1\n[camera]\nprojection = \"orthographic\"\nheight = 0.02\n\
                [lighting]\nshading = \"phong\"\nglobal_ambient = [0.0, 0.0, 0.0]\n\
                [[light]]\ntype = \"spot\"\nposition = [0.0, 0.0, 1.0]\ndirection = [0.0, 0.0, -1.0]\ncutoff = 30.0\nexponent = 4.0\nspecular = [0.0, 0.0, 0.0]\n\
                [[object]]\nmesh = \"plane\"\nrotate = [90.0, 0.0, 0.0]\nscale = [3.0, 3.0, 3.0]\nmaterial = { ambient = [0.0, 0.0, 0.0], diffuse = [1.0, 1.0, 1.0] }\n";
    let mut s = scene("cone.toml", text);
    // 201 pixels across x in [-2, 2]: the camera's width is height * aspect.
    s.camera.lens = shadelab::scene::camera::Lens::Orthographic {
        height: 4.0 / 201.0,
    };
    let img = r.render(&s, &mesh::build_all(&s).unwrap()).unwrap();
    let cpu = raster::render(&s, &mesh::build_all(&s).unwrap());
    let edge = 30f64.to_radians().tan(); // x where the cone meets the plane
    let mut inside_last = 0.0;
    for i in 0..201u32 {
        let x = (f64::from(i) + 0.5) * 4.0 / 201.0 - 2.0;
        let v = f64::from(img.pixel(i, 0)[0]);
        let reference = f64::from(cpu.image.pixel(i, 0)[0]);
        assert!(
            (v - reference).abs() <= 1.0,
            "pixel {i}: GPU {v}, CPU {reference}"
        );
        if x.abs() > edge + 0.02 {
            assert_eq!(v, 0.0, "outside the cone at x = {x}");
        } else if x.abs() < edge - 0.02 {
            assert!(v > 0.0);
            inside_last = v;
        }
    }
    let cos = 30f64.to_radians().cos();
    let expected = cos.powi(4) * cos; // spot factor times N.L at the edge
    eprintln!(
        "spot edge: last value inside {inside_last}/255, expected jump {:.1}/255",
        expected * 255.0
    );
    assert!((inside_last - expected * 255.0).abs() < 6.0);
}

/// A light approaching the surface: attenuation is capped at 1 and the
/// result stays finite and bounded all the way to distance 0.
#[test]
fn a_light_at_vanishing_distance_stays_bounded() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    for d in [1.0f64, 0.1, 1e-3, 1e-6, 0.0] {
        let text = format!(
            "[output]\nwidth = 65\nheight = 65\n[camera]\nprojection = \"orthographic\"\n\
             [lighting]\nshading = \"phong\"\nglobal_ambient = [0.0, 0.0, 0.0]\n\
             [[light]]\ntype = \"point\"\nposition = [0.0, 0.0, {d:?}]\nattenuation = [0.0, 1.0, 1.0]\nspecular = [0.0, 0.0, 0.0]\nambient = [0.1, 0.1, 0.1]\n\
             [[object]]\nmesh = \"plane\"\nrotate = [90.0, 0.0, 0.0]\nscale = [3.0, 3.0, 3.0]\n\
             material = {{ ambient = [1.0, 1.0, 1.0], diffuse = [0.5, 0.5, 0.5] }}\n"
        );
        let s = scene("near.toml", &text);
        let img = r.render(&s, &mesh::build_all(&s).unwrap()).unwrap();
        let centre = pixel(&img, 32, 32)[0];
        // att * (ambient 0.1 + diffuse 0.5 * N.L), att = min(1 / (d + d^2), 1); at d = 0
        // the light is on the surface: L = 0, so ambient only, with att = 1.
        let att = if d == 0.0 {
            1.0
        } else {
            (1.0 / (d + d * d)).min(1.0)
        };
        let expected = att * if d == 0.0 { 0.1 } else { 0.1 + 0.5 };
        eprintln!(
            "light at distance {d}: centre {centre}/255 (expected {:.1})",
            expected * 255.0
        );
        assert!(
            (f64::from(centre) - expected * 255.0).abs() <= 1.5,
            "distance {d}"
        );
    }
}

/// Shininess 0 (a flat specular term wherever N.L > 0) and 10,000 (a
/// pinpoint highlight): both finite, both as the CPU reference computes.
#[test]
fn extreme_shininess_is_finite_and_matches_the_reference() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    for n in [0.0, 1.0, 10_000.0] {
        let text = format!(
            "[output]\nwidth = 128\nheight = 128\n[camera]\nprojection = \"orthographic\"\nheight = 2.4\n\
             [lighting]\nshading = \"phong\"\n[[light]]\ntype = \"point\"\nposition = [1.0, 1.0, 3.0]\n\
             [[object]]\nsegments = 64\nmaterial = {{ ambient = [0.1, 0.0, 0.0], diffuse = [0.3, 0.0, 0.0], specular = [1.0, 1.0, 1.0], shininess = {n:?} }}\n"
        );
        let s = scene("shininess.toml", &text);
        let meshes = mesh::build_all(&s).unwrap();
        let gpu = r.render_with_depth(&s, &meshes).unwrap();
        let cpu = raster::render(&s, &meshes);
        let m = common::assert_close(&format!("shininess {n}"), &gpu, &cpu, 2.0, 0.001);
        let peak = gpu.rgba.chunks(4).map(|p| p[1]).max().unwrap();
        eprintln!("shininess {n}: green (specular only) peak {peak}/255; {m}");
        if n == 0.0 {
            assert_eq!(peak, 255, "shininess 0: full specular where lit");
        }
    }
}

/// L = -V: the halfway vector is zero; the guard gives no highlight, not NaN.
#[test]
fn light_opposite_the_view_is_finite() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    let text = "[output]\nwidth = 64\nheight = 64\n[camera]\nprojection = \"orthographic\"\n\
                [lighting]\nshading = \"phong\"\nlocal_viewer = false\nglobal_ambient = [0.0, 0.0, 0.0]\n\
                [[light]]\ntype = \"directional\"\nto_light = [0.0, 0.0, -1.0]\n\
                [[object]]\nmesh = \"plane\"\nrotate = [-90.0, 0.0, 0.0]\nscale = [3.0, 3.0, 3.0]\n\
                material = { ambient = [0.0, 0.0, 0.0], diffuse = [0.4, 0.4, 0.4], specular = [1.0, 1.0, 1.0], shininess = 8.0 }\n";
    let s = scene("l-minus-v.toml", text);
    let img = r.render(&s, &mesh::build_all(&s).unwrap()).unwrap();
    eprintln!("L = -V: centre {:?}", pixel(&img, 32, 32));
    assert_eq!(
        pixel(&img, 32, 32),
        [102, 102, 102],
        "diffuse 0.4 and no highlight"
    );
}

/// Lecture, "Normal Transformation": the same ellipsoid against the analytic
/// one, normals by the inverse transpose and by the plain model-view matrix.
#[test]
fn non_uniform_scale_with_and_without_the_inverse_transpose() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    let text = std::fs::read_to_string("scenes/non-uniform-scale.toml").unwrap();
    let mut right = scene("scenes/non-uniform-scale.toml", &text);
    right.set_shading(shadelab::scene::Shading::Phong);
    let mut wrong = right.clone();
    wrong.objects[0].normal_matrix = shadelab::scene::schema::NormalMatrix::ModelView;
    let a = against_analytic(&mut r, &right);
    let b = against_analytic(&mut r, &wrong);
    eprintln!("inverse transpose: {a}\nplain model-view:  {b}");
    assert!(a.p99 <= 2.0, "{a}");
    assert!(
        b.p99 > 20.0 && b.mean_abs > 10.0 * a.mean_abs.max(0.1),
        "{b}"
    );
}

/// Degenerate triangles (zero area, repeated vertices) add nothing to the
/// smooth normals: the mesh renders exactly as without them.
#[test]
fn degenerate_triangles_change_nothing() {
    let dir = common::temp_dir("degenerate");
    let base = "v -1 -1 0\nv 1 -1 0\nv 1 1 0.5\nv -1 1 0\nv 0 0 0.8\n\
                f 1 2 5\nf 2 3 5\nf 3 4 5\nf 4 1 5\n";
    std::fs::write(dir.join("clean.obj"), base).unwrap();
    // The same faces plus a sliver (collinear points) and a repeated vertex.
    std::fs::write(
        dir.join("dirty.obj"),
        format!("{base}v 0.5 -1 0\nf 1 6 2\nf 5 5 3\n"),
    )
    .unwrap();
    let Some(mut r) = common::renderer() else {
        return;
    };
    let mut images = Vec::new();
    for name in ["clean", "dirty"] {
        let text = format!(
            "[output]\nwidth = 96\nheight = 96\n[camera]\nprojection = \"orthographic\"\nheight = 2.4\n\
             [lighting]\nshading = \"gouraud\"\n[[light]]\ntype = \"point\"\nposition = [1.0, 2.0, 3.0]\n\
             [[object]]\nmesh = \"{name}.obj\"\nmaterial = \"jade\"\n"
        );
        let s = Scene::parse(&dir.join(format!("{name}.toml")), &text).unwrap();
        let meshes = mesh::build_all(&s).unwrap();
        assert!(meshes[0].normals.iter().all(|n| n.is_finite()));
        images.push(r.render(&s, &meshes).unwrap().rgba);
    }
    let differing = images[0]
        .chunks(4)
        .zip(images[1].chunks(4))
        .filter(|(a, b)| a != b)
        .count();
    eprintln!("degenerate triangles: {differing} pixels differ");
    assert_eq!(differing, 0);
}
