//! The oracles. The GPU against the f64 CPU reference for every scene and
//! mode; Phong shading against the analytic sphere (flat and Gouraud errors
//! printed); and the references themselves against values worked out by hand
//! (these need no GPU).

mod common;

use std::path::Path;

use shadelab::reference::{analytic, raster};
use shadelab::scene::Shading;
use shadelab::{mesh, Scene};

fn scene(text: &str) -> Scene {
    common::parse("hand.toml", text)
}

/// The set-up of tests/lighting.rs: a 65x65 orthographic view of a plane
/// facing +Z; the centre pixel sees the origin, with N = (0, 0, 1).
fn plane_scene(lights: &str, material: &str, mesh: &str) -> Scene {
    scene(&format!(
        "[output]\nwidth = 65\nheight = 65\n[camera]\nprojection = \"orthographic\"\nheight = 4.0\n\
         [lighting]\nshading = \"phong\"\nglobal_ambient = [0.0, 0.0, 0.0]\n{lights}\n\
         [[object]]\n{mesh}\nrotate = [90.0, 0.0, 0.0]\nscale = [3.0, 3.0, 3.0]\nmaterial = {material}\n"
    ))
}

fn centre(reference: &shadelab::reference::Reference) -> [f64; 3] {
    let p = reference.image.pixel(32, 32);
    [p[0], p[1], p[2]].map(|c| f64::from(c) / 255.0)
}

#[track_caller]
fn assert_near(got: [f64; 3], want: [f64; 3]) {
    for c in 0..3 {
        assert!(
            (got[c] - want[c]).abs() <= 0.5 / 255.0 + 1e-9,
            "got {got:?}, want {want:?}"
        );
    }
}

/// Both references, at the centre pixel, for each kind of light.
#[test]
fn references_match_hand_computed_pixels() {
    let cases = [
        // Directional: N.L = 0.8 times the diffuse colour.
        (
            "[[light]]\ntype = \"directional\"\nto_light = [0.0, 0.6, 0.8]\nspecular = [0.0, 0.0, 0.0]",
            "{ ambient = [0.0, 0.0, 0.0], diffuse = [0.5, 0.25, 1.0] }",
            [0.4, 0.2, 0.8],
        ),
        // Point at distance 2 with att = 1 / (0.5 + 0.25 * 2 + 0.125 * 4).
        (
            "[[light]]\ntype = \"point\"\nposition = [0.0, 0.0, 2.0]\nspecular = [0.0, 0.0, 0.0]\nattenuation = [0.5, 0.25, 0.125]",
            "{ ambient = [0.0, 0.0, 0.0], diffuse = [0.9, 0.9, 0.9] }",
            [0.6, 0.6, 0.6],
        ),
        // Spot on its axis: spot = 1; plus the light's ambient 0.2 * 0.5.
        (
            "[[light]]\ntype = \"spot\"\nposition = [0.0, 0.0, 2.0]\ndirection = [0.0, 0.0, -1.0]\ncutoff = 30.0\nexponent = 2.0\nspecular = [0.0, 0.0, 0.0]\nambient = [0.2, 0.2, 0.2]\ndiffuse = [0.5, 0.5, 0.5]",
            "{ ambient = [0.5, 0.5, 0.5], diffuse = [1.0, 1.0, 1.0] }",
            [0.6, 0.6, 0.6],
        ),
        // Blinn-Phong highlight: (N.H)^10 = 0.9^5 with H = normalize(L + V), V = (0, 0, 1).
        (
            "[[light]]\ntype = \"directional\"\nto_light = [0.0, 0.6, 0.8]\ndiffuse = [0.0, 0.0, 0.0]\nspecular = [0.5, 0.5, 0.5]",
            "{ ambient = [0.0, 0.0, 0.0], diffuse = [0.0, 0.0, 0.0], specular = [1.0, 1.0, 1.0], shininess = 10.0 }",
            [0.295245; 3],
        ),
    ];
    for (lights, material, want) in cases {
        let s = plane_scene(lights, material, "mesh = \"plane\"");
        let cpu = raster::render(&s, &mesh::build_all(&s).unwrap());
        assert_near(centre(&cpu), want);
        let exact = analytic::render(&s).unwrap();
        assert_near(centre(&exact), want);
    }
}

/// A unit sphere seen orthographically under a directional light along the
/// view: at the pixel over (x, y) the exact normal is (x, y, sqrt(1 - x^2 - y^2)),
/// so the colour is that z times the diffuse colour.
#[test]
fn analytic_sphere_matches_its_formula() {
    let s = scene(
        "[output]\nwidth = 65\nheight = 65\n[camera]\nprojection = \"orthographic\"\nheight = 4.0\n\
         [lighting]\nglobal_ambient = [0.0, 0.0, 0.0]\n\
         [[light]]\ntype = \"directional\"\nto_light = [0.0, 0.0, 1.0]\nspecular = [0.0, 0.0, 0.0]\n\
         [[object]]\nmaterial = { ambient = [0.0, 0.0, 0.0], diffuse = [1.0, 1.0, 1.0] }\n",
    );
    let exact = analytic::render(&s).unwrap();
    let step = 4.0 / 65.0;
    for (i, j) in [(32, 32), (40, 20), (44, 32), (20, 40), (32, 48)] {
        let (x, y) = ((i as f64 + 0.5) * step - 2.0, 2.0 - (j as f64 + 0.5) * step);
        let z = (1.0 - x * x - y * y).sqrt();
        let got = f64::from(exact.image.pixel(i, j)[0]);
        assert!(
            (got - z * 255.0).abs() <= 0.5 + 1e-9,
            "({i}, {j}): {got} vs {}",
            z * 255.0
        );
    }
    // Outside the unit disc: background, and no object.
    assert_eq!(exact.object[2 * 65 + 2], -1);
}

/// Screen-linear interpolation (the lecture's scan-line formulas) and
/// perspective-correct interpolation agree where w is constant (an
/// orthographic view) and differ on a plane receding in perspective.
#[test]
fn cpu_reference_interpolates_in_screen_space_when_asked() {
    use shadelab::scene::Interpolation;
    let text = std::fs::read_to_string("scenes/screen-interpolation.toml").unwrap();
    let base = Scene::parse(Path::new("scenes/screen-interpolation.toml"), &text).unwrap();
    let with = |interpolation, orthographic: bool| {
        let mut s = base.clone();
        for o in &mut s.objects {
            o.interpolation = interpolation;
        }
        if orthographic {
            s.camera.lens = shadelab::scene::camera::Lens::Orthographic { height: 6.0 };
        }
        raster::render(&s, &mesh::build_all(&s).unwrap()).image.rgba
    };
    let differing =
        |a: &[u8], b: &[u8]| a.chunks(4).zip(b.chunks(4)).filter(|(p, q)| p != q).count();
    let perspective = differing(
        &with(Interpolation::Screen, false),
        &with(Interpolation::Perspective, false),
    );
    let orthographic = differing(
        &with(Interpolation::Screen, true),
        &with(Interpolation::Perspective, true),
    );
    eprintln!(
        "pixels that differ: perspective view {perspective}, orthographic view {orthographic}"
    );
    assert!(perspective > 10_000, "{perspective}");
    assert_eq!(orthographic, 0);
}

/// The reference with the pixels along its exact shadows' edges marked as
/// no object's (so the comparison leaves them, and a pixel around them,
/// out): there a shadow map's texels and the exact ray may disagree.
fn without_shadow_edges(
    s: &Scene,
    meshes: &[shadelab::mesh::Mesh],
    mut cpu: shadelab::reference::Reference,
) -> shadelab::reference::Reference {
    if !s.lights.iter().any(|l| l.shadow) {
        return cpu;
    }
    let mut lit = s.clone();
    for l in &mut lit.lights {
        l.shadow = false;
    }
    let unshadowed = raster::render(&lit, meshes);
    let (w, h) = (s.output.width as usize, s.output.height as usize);
    let px = |img: &[u8], i: usize| [img[4 * i], img[4 * i + 1], img[4 * i + 2]];
    let shadowed: Vec<bool> = (0..w * h)
        .map(|i| px(&cpu.image.rgba, i) != px(&unshadowed.image.rgba, i))
        .collect();
    for y in 0..h {
        for x in 0..w {
            let edge = (y.saturating_sub(1)..(y + 2).min(h)).any(|v| {
                (x.saturating_sub(1)..(x + 2).min(w))
                    .any(|u| shadowed[v * w + u] != shadowed[y * w + x])
            });
            if edge {
                cpu.object[y * w + x] = -2;
            }
        }
    }
    cpu
}

#[test]
fn gpu_matches_the_cpu_reference_for_every_scene_and_mode() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    let mut paths: Vec<_> = std::fs::read_dir("scenes")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    paths.sort();
    for path in &paths {
        let mut s = Scene::load(path).unwrap();
        if shadelab::optics::any(&s) {
            // The GPU traces reflected and refracted rays against the exact
            // spheres and planes, the CPU reference against their triangles:
            // two models, compared in tests/optics.rs.
            continue;
        }
        s.set_size(Some(s.output.width / 2), Some(s.output.height / 2))
            .unwrap();
        for shading in Shading::ALL {
            s.set_shading(shading);
            let meshes = mesh::build_all(&s).unwrap();
            let gpu = r.render_with_depth(&s, &meshes).unwrap();
            let cpu = without_shadow_edges(&s, &meshes, raster::render(&s, &meshes));
            let name = format!("{} {}", path.display(), shading.name());
            common::assert_close(&name, &gpu, &cpu, 2.0, 0.001);
        }
    }
}

#[test]
fn phong_sphere_matches_the_analytic_sphere_and_flat_and_gouraud_do_not() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    let text = "[output]\nwidth = 256\nheight = 256\n[camera]\nprojection = \"orthographic\"\nheight = 2.4\n\
                [[light]]\ntype = \"point\"\nposition = [2.0, 3.0, 4.0]\n\
                [[object]]\nsegments = 64\nmaterial = \"ruby\"\n";
    let mut s = scene(text);
    let exact = analytic::render(&s).unwrap();
    let mut means = Vec::new();
    for shading in Shading::ALL {
        s.set_shading(shading);
        let gpu = r
            .render_with_depth(&s, &mesh::build_all(&s).unwrap())
            .unwrap();
        let name = format!("64-segment sphere, {} against analytic", shading.name());
        let m = if shading == Shading::Phong {
            common::assert_close(&name, &gpu, &exact, 2.0, 0.01)
        } else {
            common::assert_close(&name, &gpu, &exact, 2.0, 1.0)
        };
        means.push(m.mean_abs);
    }
    // The documented order: per-face lighting is worst, per-pixel best.
    assert!(
        means[0] > means[1] && means[1] > means[2],
        "mean errors flat, Gouraud, Phong: {means:?}"
    );
}

#[test]
fn the_ellipsoid_needs_the_inverse_transpose_against_the_analytic_reference() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    let text = std::fs::read_to_string("scenes/non-uniform-scale.toml").unwrap();
    let mut s = Scene::parse(Path::new("scenes/non-uniform-scale.toml"), &text).unwrap();
    s.set_shading(Shading::Phong);
    let exact = analytic::render(&s).unwrap();
    let gpu = r
        .render_with_depth(&s, &mesh::build_all(&s).unwrap())
        .unwrap();
    let m = common::assert_close("ellipsoid, Phong against analytic", &gpu, &exact, 2.0, 0.01);
    assert!(m.p99 <= 2.0, "{m}");
}

/// Screen-linear interpolation of a large square whose corners lie far
/// beyond the view, so clipping cuts its triangles against several planes at
/// once (where Mesa's `noperspective` clipping divided by zero: this case
/// drew max |d| 254 before): the GPU matches the CPU reference, which
/// interpolates the unclipped triangles.
#[test]
fn screen_interpolation_survives_clipping_against_two_planes() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    for (shading, scale) in [("gouraud", 100.0), ("gouraud", 3.0), ("phong", 20.0)] {
        let s = scene(&format!(
            "[output]\nwidth = 96\nheight = 96\n\
             [camera]\neye = [0.0, 2.0, 2.5]\ntarget = [0.0, 0.0, 0.0]\nfov_y = 30.0\n\
             [lighting]\ninterpolation = \"screen\"\nshading = \"{shading}\"\n\
             [[light]]\ntype = \"point\"\nposition = [0.3, 0.6, 0.4]\n\
             [[object]]\nmesh = \"plane\"\nscale = [{scale}, 1.0, {scale}]\nrotate = [0.0, 30.0, 0.0]\nmaterial = \"white plastic\"\n"
        ));
        let meshes = mesh::build_all(&s).unwrap();
        let cpu = shadelab::reference::raster::render(&s, &meshes);
        let gpu = r.render_with_depth(&s, &meshes).unwrap();
        let name = format!("clipped screen {shading} x{scale}");
        let m = common::assert_close(&name, &gpu, &cpu, 2.0, 0.0);
        assert!(m.pixels_compared > 8000, "{m}");
        assert_eq!(m.pixels_missing, 0, "{m}");
    }
}
