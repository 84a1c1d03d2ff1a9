//! Shadows in the two f64 references, against shadows computed by hand: a
//! unit sphere over a plane, lit from straight above, shadows exactly the
//! points of the plane whose segment (or ray) to the light meets the
//! sphere; the CPU reference's triangles agree with the analytic sphere
//! but within a pixel of the boundary. And the scene keys' bad values.

mod common;

use glam::{DVec3, DVec4};
use shadelab::reference::{analytic, raster};
use shadelab::{mesh, Scene};

const SIZE: u32 = 96;

/// An 8 x 8 plane at y = 0, a unit sphere at (0, 2, 0), one light.
fn scene(light: &str, extra: &str) -> Scene {
    common::parse(
        "shadow.toml",
        &format!(
            "[output]\nwidth = {SIZE}\nheight = {SIZE}\n[camera]\neye = [0, 7, 7]\ntarget = [0, 0, 0]\n\
             [[light]]\n{light}\nshadow = true\n\
             [[object]]\nmesh = \"plane\"\nscale = [4, 1, 4]\n{extra}\n\
             [[object]]\nmesh = \"sphere\"\nsegments = 256\ntranslate = [0, 2, 0]\n"
        ),
    )
}

/// Where each pixel's centre ray meets the plane y = 0 (world space).
fn plane_point(s: &Scene, x: u32, y: u32) -> DVec3 {
    let inverse = (s.camera.projection() * s.camera.view()).inverse();
    let ndc = |z: f64| {
        let p: DVec4 = inverse
            * DVec4::new(
                (f64::from(x) + 0.5) / f64::from(SIZE) * 2.0 - 1.0,
                (f64::from(y) + 0.5) / f64::from(SIZE) * 2.0 - 1.0,
                z,
                1.0,
            );
        p.truncate() / p.w
    };
    let (a, b) = (ndc(0.0), ndc(1.0));
    a + (b - a) * (-a.y / (b.y - a.y))
}

/// Plane pixels of a reference image: (in shadow by the image, the world
/// point) for each, by the red channel (shadowed 10, lit far above it).
fn plane_pixels(s: &Scene, r: &shadelab::reference::Reference) -> Vec<(bool, DVec3)> {
    let mut out = Vec::new();
    for y in 0..SIZE {
        for x in 0..SIZE {
            let i = (y * SIZE + x) as usize;
            if r.object[i] != 0 {
                continue;
            }
            let red = r.image.rgba[4 * i];
            // OpenGL's default material (ambient 0.2, diffuse 0.8) under
            // global ambient 0.2: in shadow 0.04 (10/255); lit, 0.04 +
            // 0.8 N.L, and N.L >= 0.57 on this 8 x 8 plane for these lights
            // (0.84, 214/255, straight above).
            assert!(red == 10 || red >= 120, "({x}, {y}): {red}");
            out.push((red == 10, plane_point(s, x, y)));
        }
    }
    out
}

#[test]
fn a_directional_light_shadows_the_disk_under_the_sphere() {
    let s = scene("type = \"directional\"\nto_light = [0, 1, 0]", "");
    let r = analytic::render(&s).unwrap();
    let pixels = plane_pixels(&s, &r);
    // Straight above: the shadow is the sphere's unit disk, x^2 + z^2 < 1.
    let mut dark = 0;
    for (shadowed, p) in &pixels {
        let r2 = p.x * p.x + p.z * p.z;
        assert_eq!(*shadowed, r2 < 1.0, "at {p}");
        dark += usize::from(*shadowed);
    }
    assert!(dark > 200, "{dark} shadowed pixels");
}

#[test]
fn a_point_light_shadows_the_cone_tangent_to_the_sphere() {
    let s = scene("type = \"point\"\nposition = [0, 4, 0]", "");
    let r = analytic::render(&s).unwrap();
    // From 2 units above the centre of a unit sphere the tangent cone's
    // half-angle is 30 degrees: on the plane 4 below, radius 4 tan 30.
    let radius = 4.0 * 30f64.to_radians().tan();
    let mut dark = 0;
    for (shadowed, p) in plane_pixels(&s, &r) {
        let d = (p.x * p.x + p.z * p.z).sqrt();
        if (d - radius).abs() > 1e-9 {
            assert_eq!(shadowed, d < radius, "at {p}, {d} from the axis");
        }
        dark += usize::from(shadowed);
    }
    assert!(dark > 500, "{dark} shadowed pixels");
}

#[test]
fn the_cpu_references_triangles_agree_with_the_exact_sphere() {
    for light in [
        "type = \"directional\"\nto_light = [0.3, 1, 0.2]",
        "type = \"point\"\nposition = [0.5, 4, 0]",
        "type = \"spot\"\nposition = [0, 5, 0]\ndirection = [0, -1, 0]\ncutoff = 45",
    ] {
        let s = scene(light, "");
        let exact = analytic::render(&s).unwrap();
        let meshes = mesh::build_all(&s).unwrap();
        let cpu = raster::render(&s, &meshes);
        let (mut plane, mut differ) = (0, 0);
        for i in 0..(SIZE * SIZE) as usize {
            if exact.object[i] == 0 && cpu.object[i] == 0 {
                plane += 1;
                let (a, b) = (exact.image.rgba[4 * i], cpu.image.rgba[4 * i]);
                differ += usize::from(a.abs_diff(b) > 2);
            }
        }
        // A 256-segment sphere's outline is within 1e-4 of the circle's:
        // only pixels the boundary crosses may differ.
        assert!(plane > 3000, "{light}: {plane} plane pixels");
        assert!(
            differ * 1000 <= plane,
            "{light}: {differ} of {plane} plane pixels differ"
        );
    }
}

#[test]
fn objects_can_opt_out_of_casting_and_receiving() {
    let light = "type = \"directional\"\nto_light = [0, 1, 0]";
    let unshadowed = |s: &Scene| {
        let r = analytic::render(s).unwrap();
        plane_pixels(s, &r).iter().filter(|(d, _)| *d).count()
    };
    assert_eq!(unshadowed(&scene(light, "receive_shadows = false")), 0);
    let mut s = scene(light, "");
    s.objects[1].cast_shadows = false;
    assert_eq!(unshadowed(&s), 0);
    let meshes = mesh::build_all(&s).unwrap();
    let cpu = raster::render(&s, &meshes);
    assert!(plane_pixels(&s, &cpu).iter().all(|(d, _)| !d));
}

/// Shadow maps count in the device-memory budget: sixteen point lights'
/// cubes of 8192-texel faces (24 GiB) are refused before anything is
/// allocated (a sweep found them failing in vkAllocateMemory, exit 1).
#[test]
fn shadow_maps_over_the_memory_budget_are_refused() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    let mut text = String::from(
        "[lighting]\nshadow_map = 8192\nshadow_method = \"map\"\n[[object]]\nmesh = \"sphere\"\n",
    );
    for k in 0..16 {
        text.push_str(&format!(
            "[[light]]\ntype = \"point\"\nposition = [{k}, 3, 3]\nshadow = true\n"
        ));
    }
    text.push_str("[[object]]\nmesh = \"plane\"\ntranslate = [0, -1, 0]\n");
    let scene = Scene::parse(std::path::Path::new("maps.toml"), &text).unwrap();
    let meshes = mesh::build_all(&scene).unwrap();
    let e = r.render(&scene, &meshes).unwrap_err();
    assert!(e.is_input(), "{e}");
    assert!(
        e.to_string()
            .contains("the shadow maps need 24576 MiB (96 layer(s) of 8192 x 8192)"),
        "{e}"
    );
    assert!(r.finish().is_empty());
}

#[test]
fn bad_shadow_keys_are_located() {
    let light = "[[light]]\ntype = \"point\"\n";
    for (text, expected) in [
        (
            "[lighting]\nshadow_map = 0\n".to_string(),
            "bad.toml:2:14: shadow_map must be 16 to 8192 texels a side, found 0",
        ),
        (
            "[lighting]\nshadow_map = 100000\n".to_string(),
            "bad.toml:2:14: shadow_map must be 16 to 8192",
        ),
        (
            "[lighting]\nshadow_filter = \"soft\"\n".to_string(),
            "bad.toml:2:17: unknown variant `soft`",
        ),
        (
            format!("{light}shadow = \"yes\"\n"),
            "bad.toml:3:10: invalid type",
        ),
        (
            "[[object]]\ncast_shadows = 1\n".to_string(),
            "bad.toml:2:16: invalid type",
        ),
        (
            "[lighting]\nshadow_method = \"rays\"\n".to_string(),
            "bad.toml:2:17: unknown variant `rays`",
        ),
        (
            format!("[lighting]\nshadow_method = \"ray-cast\"\n{light}shadow = true\n[[object]]\nmesh = \"torus\"\n"),
            "bad.toml:2:17: shadow_method = \"ray-cast\" casts the shadows of built-in spheres, planes and cubes \
             (not subdivided) only; object 1 is a torus",
        ),
    ] {
        let e = Scene::parse(std::path::Path::new("bad.toml"), &text)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with(expected), "{e}\nexpected {expected}");
    }
}

/// The GPU's shadows, by each method, against the exact shadows of the
/// analytic reference, for each light kind: a ray-cast unit sphere resting
/// on a plane (so contact is tested too). Agreement to 2/255 on >= 99% of
/// covered pixels, not counting those within 1.5 px (the 3 x 3
/// neighbourhood) of the exact shadow's boundary; and lit pixels wrongly
/// darkened (acne) under 0.1%, with a light 5 degrees above the plane among
/// them. Ray-cast shadows are exact: they agree on every such pixel, and
/// on all but 0.5% of the boundary band too.
#[test]
fn shadow_maps_and_rays_agree_with_the_exact_shadows() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    for method in ["map", "ray-cast"] {
        shadows_agree(&mut r, method);
    }
    assert!(r.finish().is_empty());
}

fn shadows_agree(r: &mut common::Checked, method: &str) {
    let size = 128;
    let grazing = format!(
        "type = \"directional\"\nto_light = [{}, {}, 0.0]",
        5f64.to_radians().cos(),
        5f64.to_radians().sin()
    );
    for light in [
        "type = \"directional\"\nto_light = [0.4, 1, 0.3]".to_string(),
        grazing,
        "type = \"point\"\nposition = [1.5, 4, 1]".to_string(),
        "type = \"spot\"\nposition = [0, 5, 1]\ndirection = [0, -5, -1]\ncutoff = 40".to_string(),
        "type = \"spot\"\nposition = [1, 3, 0]\ndirection = [0, -1, 0]\ncutoff = 90".to_string(),
    ] {
        let text = |shadow: bool| {
            format!(
                "[output]\nwidth = {size}\nheight = {size}\n[lighting]\nshadow_method = \"{method}\"\n\
                 [camera]\neye = [0, 6, 8]\ntarget = [0, 0, 0]\n\
                 [[light]]\n{light}\nshadow = {shadow}\n\
                 [[object]]\nmesh = \"plane\"\nscale = [4, 1, 4]\n\
                 [[object]]\nmesh = \"sphere\"\nsurface = \"ray-cast\"\nmaterial = \"ruby\"\ntranslate = [0, 1, 0]\n"
            )
        };
        let (scene, exact, shadowed) = exact_shadows("shadowed.toml", &text);
        let gpu = r.render_scene(&scene);
        let n = size as usize;
        let near_boundary = |i: usize| in_band(&shadowed, n, i);
        let (mut counted, mut agree, mut lit, mut acne) = (0, 0, 0, 0);
        let (mut dark, mut dark_agree) = (0, 0);
        let (mut band, mut band_agree) = (0, 0);
        for (i, &in_shadow) in shadowed.iter().enumerate() {
            if exact.object[i] < 0 {
                continue;
            }
            if near_boundary(i) {
                let (a, b) = (px(&exact.image.rgba, i), px(&gpu.rgba, i));
                band += 1;
                band_agree += usize::from((0..3).all(|c| a[c].abs_diff(b[c]) <= 2));
                continue;
            }
            counted += 1;
            let (a, b) = (px(&exact.image.rgba, i), px(&gpu.rgba, i));
            let worst = (0..3).map(|c| a[c].abs_diff(b[c])).max().unwrap();
            agree += usize::from(worst <= 2);
            if in_shadow {
                dark += 1;
                dark_agree += usize::from(worst <= 2);
            } else {
                lit += 1;
                acne += usize::from((0..3).any(|c| u16::from(b[c]) + 2 < u16::from(a[c])));
            }
        }
        let shadowed_count = shadowed.iter().filter(|s| **s).count();
        eprintln!(
            "{method}, {}: {agree}/{counted} agree, {dark_agree}/{dark} inside the shadow, \
             {acne}/{lit} lit pixels darkened, {band_agree}/{band} near the boundary",
            light.replace('\n', " ")
        );
        if method == "ray-cast" {
            assert_eq!(agree, counted, "{light}: ray-cast shadows are exact");
            assert!(
                band_agree * 200 >= band * 199,
                "{light}: {band_agree} of {band} boundary pixels agree"
            );
        }
        assert!(shadowed_count > 100, "{light}: the scene shows a shadow");
        assert!(
            agree * 100 >= counted * 99,
            "{light}: {agree} of {counted} agree to 2/255"
        );
        assert!(
            acne * 1000 < lit,
            "{light}: {acne} of {lit} lit pixels darkened"
        );
        // The shadow itself is there: its inside agrees too.
        assert!(
            dark > 50 && dark_agree * 100 >= dark * 99,
            "{light}: {dark_agree} of {dark} shadowed pixels agree"
        );
    }
}

/// Lit per vertex, shadowed per fragment: a flat or Gouraud plane under a
/// light straight above (so its per-vertex lighting is exact) shows the
/// exact shadow; no more than four shadow-casting lights reach such a draw.
#[test]
fn per_vertex_shading_is_shadowed_per_fragment() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    let light = "type = \"directional\"\nto_light = [0, 1, 0]";
    for shading in ["gouraud", "flat"] {
        let s = scene(light, &format!("shading = \"{shading}\"\nsubdivisions = 4"));
        let exact = analytic::render(&s).unwrap();
        let gpu = r.render_scene(&s);
        let (mut plane, mut differ) = (0, 0);
        for i in 0..(SIZE * SIZE) as usize {
            if exact.object[i] == 0 {
                plane += 1;
                differ += usize::from(exact.image.rgba[4 * i].abs_diff(gpu.rgba[4 * i]) > 2);
            }
        }
        // Only pixels along the disk's edge may differ.
        assert!(
            differ * 50 < plane,
            "{shading}: {differ} of {plane} plane pixels differ"
        );
        let dark = (0..(SIZE * SIZE) as usize)
            .filter(|&i| exact.object[i] == 0 && gpu.rgba[4 * i] == 10)
            .count();
        assert!(dark > 200, "{shading}: {dark} plane pixels in shadow");
    }
    // And against the CPU reference, which interpolates and shadows alike,
    // under a point light (per-vertex lighting no longer exact).
    for shading in ["gouraud", "flat"] {
        let s = scene(
            "type = \"point\"\nposition = [1, 4, 0.5]",
            &format!("shading = \"{shading}\"\nsubdivisions = 8"),
        );
        let meshes = mesh::build_all(&s).unwrap();
        let cpu = raster::render(&s, &meshes);
        let gpu = r.render_scene(&s);
        let (mut plane, mut differ) = (0, 0);
        for i in 0..(SIZE * SIZE) as usize {
            if cpu.object[i] == 0 {
                plane += 1;
                let worst = (0..3)
                    .map(|c| cpu.image.rgba[4 * i + c].abs_diff(gpu.rgba[4 * i + c]))
                    .max()
                    .unwrap();
                differ += usize::from(worst > 2);
            }
        }
        assert!(
            differ * 50 < plane,
            "{shading}: {differ} of {plane} plane pixels differ from the CPU's"
        );
    }
    let five = "[[light]]\ntype = \"directional\"\nshadow = true\n".repeat(5);
    let s = common::parse(
        "five.toml",
        &format!("{five}[[object]]\nmesh = \"plane\"\nshading = \"gouraud\"\n"),
    );
    let meshes = mesh::build_all(&s).unwrap();
    let e = r.render(&s, &meshes).unwrap_err();
    assert!(e.is_input(), "{e}");
    assert!(
        e.to_string()
            .contains("takes the shadows of at most 4 lights, not 5"),
        "{e}"
    );
    assert!(r.finish().is_empty());
}

/// Where shadow methods are known to fail: each case renders under
/// validation with no message, no NaN (every pixel a colour the lighting
/// can give), and not a black frame; where the exact answer is simple it is
/// checked too.
#[test]
fn shadow_stability_cases() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    let floor = "[[object]]\nmesh = \"plane\"\nscale = [4, 1, 4]\n";
    let ball = "[[object]]\nmesh = \"sphere\"\nsurface = \"ray-cast\"\ntranslate = [0, 1, 0]\n";
    let cases: Vec<(&str, String)> = vec![
        (
            "light inside a caster's bounds",
            format!("[[light]]\ntype = \"point\"\nposition = [0, 1, 0]\nshadow = true\n{floor}{ball}"),
        ),
        (
            "light on a surface",
            format!("[[light]]\ntype = \"point\"\nposition = [0.5, 0, 0.5]\nshadow = true\n{floor}{ball}"),
        ),
        (
            "directional light almost parallel to the receiver",
            format!("[[light]]\ntype = \"directional\"\nto_light = [1, 0.001, 0]\nshadow = true\n{floor}{ball}"),
        ),
        (
            "spot cutoff of 90 degrees",
            format!("[[light]]\ntype = \"spot\"\nposition = [0, 3, 0]\ndirection = [0, -1, 0]\ncutoff = 90\nshadow = true\n{floor}{ball}"),
        ),
        (
            "a scene 1000 units across with small objects",
            "[camera]\neye = [0, 3, 5]\ntarget = [0, 0, 0]\n[[light]]\ntype = \"directional\"\nto_light = [0.3, 1, 0.2]\nshadow = true\n\
                 [[object]]\nmesh = \"plane\"\nscale = [500, 1, 500]\n\
                 [[object]]\nmesh = \"sphere\"\ntranslate = [0, 0.2, 0]\nscale = [0.2, 0.2, 0.2]\n".to_string(),
        ),
        (
            "a caster behind the light",
            format!("[[light]]\ntype = \"spot\"\nposition = [0, 1, 0]\ndirection = [0, -1, 0]\ncutoff = 30\nshadow = true\n{floor}\
                     [[object]]\nmesh = \"sphere\"\ntranslate = [0, 2.5, 0]\nscale = [0.5, 0.5, 0.5]\n"),
        ),
        (
            "an object that casts no shadow between light and receiver",
            format!("[[light]]\ntype = \"directional\"\nto_light = [0, 1, 0]\nshadow = true\n{floor}{ball}cast_shadows = false\n"),
        ),
        (
            "a torus shadowing itself",
            "[[light]]\ntype = \"directional\"\nto_light = [-1, 0.5, 0.3]\nshadow = true\n\
             [[object]]\nmesh = \"torus\"\nrotate = [80, 20, 0]\n".to_string(),
        ),
        (
            "the smallest map, unfiltered",
            format!("[lighting]\nshadow_map = 16\nshadow_filter = \"none\"\n[[light]]\ntype = \"point\"\nposition = [1, 3, 1]\nshadow = true\n{floor}{ball}"),
        ),
    ];
    for method in ["map", "auto"] {
        for (name, text) in &cases {
            let text = if text.contains("[lighting]") {
                text.replace(
                    "[lighting]\n",
                    &format!("[lighting]\nshadow_method = \"{method}\"\n"),
                )
            } else {
                format!("[lighting]\nshadow_method = \"{method}\"\n{text}")
            };
            stability_case(&mut r, &format!("{method}: {name}"), &text);
        }
    }
    // "No shadow" where nothing casts one: the same pixels as no shadow at all.
    let none = |shadow: bool| {
        common::parse(
            "none.toml",
            &format!("[output]\nwidth = 64\nheight = 64\n[[light]]\ntype = \"directional\"\nto_light = [0, 1, 0]\nshadow = {shadow}\n{floor}{ball}cast_shadows = false\n"),
        )
    };
    let (with, without) = (r.render_scene(&none(true)), r.render_scene(&none(false)));
    let differ = with
        .rgba
        .iter()
        .zip(&without.rgba)
        .filter(|(a, b)| a.abs_diff(**b) > 1)
        .count();
    assert_eq!(differ, 0, "a non-casting sphere darkens nothing");
    assert!(r.finish().is_empty());
}

/// One stability case: not a black frame, and (where the analytic
/// reference models the scene) within 2/255 of it on 90% of covered pixels.
fn stability_case(r: &mut common::Checked, name: &str, text: &str) {
    let camera = if text.contains("[camera]") {
        ""
    } else {
        "[camera]\neye = [0, 5, 6]\ntarget = [0, 0.5, 0]\n"
    };
    let text = format!("[output]\nwidth = 64\nheight = 64\n{camera}{text}");
    let scene = common::parse("case.toml", &text);
    let exact = analytic::render(&scene).ok();
    let image = r.render_scene(&scene);
    let lit = image
        .rgba
        .chunks_exact(4)
        .filter(|p| p[..3] != [0, 0, 0])
        .count();
    assert!(lit > 100, "{name}: a black frame ({lit} pixels not black)");
    if let Some(exact) = exact {
        let (mut covered, mut far) = (0, 0);
        for i in 0..64 * 64 {
            if exact.object[i] >= 0 {
                covered += 1;
                let d = (0..3)
                    .map(|c| exact.image.rgba[4 * i + c].abs_diff(image.rgba[4 * i + c]))
                    .max()
                    .unwrap();
                far += usize::from(d > 2);
            }
        }
        eprintln!(
            "{name}: {far} of {covered} covered pixels differ from the exact by more than 2/255"
        );
        assert!(
            far * 10 < covered,
            "{name}: {far} of {covered} pixels far from the exact"
        );
    }
}

/// The ray tests read from uniforms (shapes other than round spheres): an
/// ellipsoid and a square plane floating over the floor, ray-cast, against
/// the analytic reference's exact shadows: every pixel off the 1.5-px band
/// agrees to 2/255, and all but 0.5% of the band.
#[test]
fn ellipsoids_and_planes_cast_exact_ray_cast_shadows() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    let size = 128;
    for light in [
        "type = \"point\"\nposition = [1.5, 5, 1]",
        "type = \"directional\"\nto_light = [0.3, 1, -0.2]",
    ] {
        let text = |shadow: bool| {
            format!(
                "[output]\nwidth = {size}\nheight = {size}\n[lighting]\nshadow_method = \"ray-cast\"\n\
                 [camera]\neye = [0, 6, 8]\ntarget = [0, 0, 0]\n\
                 [[light]]\n{light}\nshadow = {shadow}\n\
                 [[object]]\nmesh = \"plane\"\nscale = [4, 1, 4]\n\
                 [[object]]\nsurface = \"ray-cast\"\nscale = [1.2, 0.6, 0.8]\nrotate = [0, 30, 20]\ntranslate = [-1, 1, 0]\n\
                 [[object]]\nmesh = \"plane\"\nscale = [0.7, 1, 0.5]\nrotate = [20, 0, 10]\ntranslate = [1.5, 1.8, 0.5]\n"
            )
        };
        let (scene, exact, shadowed) = exact_shadows("ellipsoid.toml", &text);
        let gpu = r.render_scene(&scene);
        let n = size as usize;
        let band = |i: usize| in_band(&shadowed, n, i);
        let (mut off, mut off_agree, mut on, mut on_agree) = (0, 0, 0, 0);
        for i in 0..n * n {
            if exact.object[i] < 0 {
                continue;
            }
            let (a, b) = (px(&exact.image.rgba, i), px(&gpu.rgba, i));
            let ok = usize::from((0..3).all(|c| a[c].abs_diff(b[c]) <= 2));
            if band(i) {
                on += 1;
                on_agree += ok;
            } else {
                off += 1;
                off_agree += ok;
            }
        }
        let dark = shadowed.iter().filter(|s| **s).count();
        eprintln!(
            "{}: {off_agree}/{off} agree, {on_agree}/{on} in the band, {dark} shadowed",
            light.replace('\n', " ")
        );
        assert!(dark > 200, "{light}: both cast a shadow");
        assert_eq!(off_agree, off, "{light}: exact off the band");
        assert!(
            on_agree * 200 >= on * 199,
            "{light}: {on_agree} of {on} in the band"
        );
    }
    assert!(r.finish().is_empty());
}

/// Sixty small spheres over a floor under a low directional light, shadows
/// mapped: shadow edges are 7% of the covered pixels with a 256-texel map.
fn many_casters() -> Scene {
    let mut text = String::from(
        "[output]\nwidth = 480\nheight = 320\n\
         [camera]\neye = [0, 6, 2]\ntarget = [0, 0, 0]\nfov_y = 45\n\
         [lighting]\nshadow_method = \"map\"\n\
         [[light]]\ntype = \"directional\"\nto_light = [-1, 0.5, 0.3]\nshadow = true\n\
         [[object]]\nmesh = \"plane\"\nscale = [4, 1, 3]\nmaterial = \"pearl\"\n",
    );
    for i in 0..10 {
        for j in 0..6 {
            let (x, z) = (-2.7 + 0.6 * f64::from(i), -1.5 + 0.6 * f64::from(j));
            text += &format!(
                "[[object]]\nmesh = \"sphere\"\nsegments = 16\ntranslate = [{x}, 0.3, {z}]\n\
                 scale = [0.12, 0.12, 0.12]\nmaterial = \"ruby\"\n"
            );
        }
    }
    common::parse("many-casters.toml", &text)
}

/// `quality = "auto"` sizes the maps by measuring the frame at doubling
/// sizes: the P99 against the CPU reference (shadow rays against the
/// torus's triangles) or the analytic one (exact spheres) stays within the
/// tolerance, with a map no larger than the
/// default where that is enough (the torus) and larger where a small one
/// is not (sixty casters, whose 256-texel map is far beyond it).
#[test]
fn quality_auto_fits_the_maps_to_the_tolerance() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    let torus = Scene::load(std::path::Path::new("scenes/shadow-directional-torus.toml")).unwrap();
    let tolerance = 1.0 / 255.0;
    // Under quality = auto, the map size (fitted, or `size` if given) and
    // the P99 against the CPU reference, or the analytic one.
    let measure = |r: &mut common::Checked, mut s: Scene, size: Option<u32>, exact: bool| {
        s.set_auto_quality(tolerance).unwrap();
        shadelab::quality::resolve(&mut s).unwrap();
        if let Some(size) = size {
            s.lighting.shadow_map = size;
            s.lighting.shadow_map_auto = false;
        }
        let meshes = mesh::build_all(&s).unwrap();
        let gpu = r.render_with_depth(&s, &meshes).unwrap();
        let reference = if exact {
            analytic::render(&s).unwrap()
        } else {
            raster::render(&s, &meshes)
        };
        let (m, _) = shadelab::reference::compare::against(&gpu, &reference, 1.0);
        let fitted = r.shadow_fit().map(|f| f.chosen);
        (size.or(fitted).expect("fitted"), m)
    };
    let (torus_size, torus_auto) = measure(&mut r, torus.clone(), None, false);
    let (many_size, many_auto) = measure(&mut r, many_casters(), None, true);
    let (_, many_small) = measure(&mut r, many_casters(), Some(256), true);
    eprintln!(
        "torus: {torus_size} texels, P99 {}, {:.3}% over 1/255; sixty casters: {many_size} texels, \
         P99 {}, {:.3}% (256 texels: P99 {}, {:.3}%)",
        torus_auto.p99,
        torus_auto.frac_over * 100.0,
        many_auto.p99,
        many_auto.frac_over * 100.0,
        many_small.p99,
        many_small.frac_over * 100.0
    );
    assert!(torus_auto.p99 <= 1.0, "torus P99 {}", torus_auto.p99);
    assert!(many_auto.p99 <= 1.0, "sixty casters P99 {}", many_auto.p99);
    assert!(torus_size <= torus.lighting.shadow_map);
    assert!(
        many_small.p99 > 1.0,
        "256 texels were enough: nothing to fit"
    );
    assert!(many_size > 256);
    assert!(r.finish().is_empty());
}

/// The scene `text(true)` describes (named `name`), its analytic reference,
/// and the pixels that reference shadows: those that differ from the same
/// scene with its light's shadows off (`text(false)`).
fn exact_shadows(
    name: &str,
    text: &dyn Fn(bool) -> String,
) -> (Scene, shadelab::reference::Reference, Vec<bool>) {
    let scene = common::parse(name, &text(true));
    let exact = analytic::render(&scene).unwrap();
    let unshadowed = analytic::render(&common::parse("lit.toml", &text(false))).unwrap();
    let shadowed = (0..exact.image.rgba.len() / 4)
        .map(|i| px(&exact.image.rgba, i) != px(&unshadowed.image.rgba, i))
        .collect();
    (scene, exact, shadowed)
}

/// Pixel `i`'s colour in RGBA8 `img`.
fn px(img: &[u8], i: usize) -> [u8; 3] {
    [img[4 * i], img[4 * i + 1], img[4 * i + 2]]
}

/// Whether pixel `i` of an `n` x `n` image lies within 1.5 px (its 3 x 3
/// neighbourhood) of the exact shadow's boundary: a neighbour's shadowing
/// differs from its own.
fn in_band(shadowed: &[bool], n: usize, i: usize) -> bool {
    let (x, y) = ((i % n) as i64, (i / n) as i64);
    (-1..=1).any(|dy| {
        (-1..=1).any(|dx| {
            let (u, v) = (x + dx, y + dy);
            u >= 0
                && v >= 0
                && u < n as i64
                && v < n as i64
                && shadowed[v as usize * n + u as usize] != shadowed[i]
        })
    })
}
