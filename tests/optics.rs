//! Reflection and refraction (issue 17) in the analytic reference, against
//! values worked out by hand: the shares mix as the formula says, a
//! mirror shows the environment straight back at the eye, refraction of
//! index 1 sees exactly what the object hides, and a ray through a glass
//! sphere's centre goes on undeviated. And the keys' bad values.

mod common;

use shadelab::mesh;
use shadelab::reference::{analytic, raster};
use shadelab::Scene;

const SIZE: u32 = 64;

/// A camera on +z looking at a unit sphere at the origin over a floor at
/// y = -1, one point light; `material` is the sphere's inline material.
fn scene(material: &str, extra: &str) -> Scene {
    common::parse(
        "optics.toml",
        &format!(
            "[output]\nwidth = {SIZE}\nheight = {SIZE}\n[camera]\neye = [0, 0, 6]\ntarget = [0, 0, 0]\n\
             {extra}\n[[light]]\ntype = \"point\"\nposition = [2, 4, 5]\n\
             [[object]]\nmesh = \"plane\"\nscale = [6, 1, 6]\ntranslate = [0, -1, 0]\nmaterial = \"pearl\"\n\
             [[object]]\nmaterial = {{ {material} }}\n"
        ),
    )
}

fn rgb(r: &shadelab::reference::Reference, x: u32, y: u32) -> [u8; 3] {
    let i = 4 * (y * SIZE + x) as usize;
    [r.image.rgba[i], r.image.rgba[i + 1], r.image.rgba[i + 2]]
}

fn close(a: [u8; 3], b: [u8; 3], tolerance: u8) -> bool {
    (0..3).all(|c| a[c].abs_diff(b[c]) <= tolerance)
}

#[test]
fn a_mirror_at_its_centre_shows_the_environment_behind_the_eye() {
    // The centre pixel's ray meets the sphere head on: its mirror ray goes
    // straight back past the eye, where nothing is, so a full mirror shows
    // the environment there, and a half mirror half of it.
    let env = "[environment]\ncolor = [0.2, 0.4, 0.6]";
    let full = analytic::render(&scene("reflect = 1.0, diffuse = [1, 0, 0]", env)).unwrap();
    let c = SIZE / 2;
    // The pixel centre is off the axis by half a pixel: the ray still
    // returns past the eye, into the empty environment.
    let got = rgb(&full, c, c);
    assert!(close(got, bytes([0.2, 0.4, 0.6]), 1), "{got:?}");
    // Half a mirror: half the lit colour, half the environment.
    let lit = analytic::render(&scene("diffuse = [1, 0, 0]", env)).unwrap();
    let half = analytic::render(&scene("reflect = 0.5, diffuse = [1, 0, 0]", env)).unwrap();
    let l = rgb(&lit, c, c).map(|v| f64::from(v) / 255.0);
    let expected = bytes([0.5 * l[0] + 0.1, 0.5 * l[1] + 0.2, 0.5 * l[2] + 0.3]);
    assert!(
        close(rgb(&half, c, c), expected, 1),
        "{:?} vs {expected:?}",
        rgb(&half, c, c)
    );
}

#[test]
fn refraction_of_index_one_sees_what_the_sphere_hides() {
    // ior 1 bends nothing: a fully refracting sphere shows exactly the
    // floor and environment it covers, as if it were not there.
    let glass = analytic::render(&scene("refract = 1.0, ior = 1.0", "")).unwrap();
    let text = format!(
        "[output]\nwidth = {SIZE}\nheight = {SIZE}\n[camera]\neye = [0, 0, 6]\ntarget = [0, 0, 0]\n\
         [[light]]\ntype = \"point\"\nposition = [2, 4, 5]\n\
         [[object]]\nmesh = \"plane\"\nscale = [6, 1, 6]\ntranslate = [0, -1, 0]\nmaterial = \"pearl\"\n"
    );
    let without = analytic::render(&common::parse("without.toml", &text)).unwrap();
    let mut differ = 0;
    for y in 0..SIZE {
        for x in 0..SIZE {
            differ += usize::from(!close(rgb(&glass, x, y), rgb(&without, x, y), 1));
        }
    }
    // The sphere's own shadow on the floor is the one difference: count
    // only the pixels the sphere covers.
    let covered = (0..SIZE * SIZE)
        .filter(|i| glass.object[*i as usize] == 1)
        .count();
    assert!(covered > 500, "the sphere covers {covered} pixels");
    let mut inside_differ = 0;
    for i in 0..(SIZE * SIZE) as usize {
        if glass.object[i] == 1 {
            let (x, y) = (i as u32 % SIZE, i as u32 / SIZE);
            inside_differ += usize::from(!close(rgb(&glass, x, y), rgb(&without, x, y), 1));
        }
    }
    assert_eq!(
        inside_differ, 0,
        "{inside_differ} of {covered} covered pixels differ ({differ} in all)"
    );
}

#[test]
fn a_ray_through_the_centre_of_a_glass_sphere_goes_on_undeviated() {
    // Looking down at the floor through a glass sphere: the centre pixel's
    // ray meets the surface head on, passes the centre and leaves head on,
    // so it sees the floor point straight below, as without the sphere.
    let extra = "[environment]\ncolor = [0, 0, 0]";
    let above = |material: &str| {
        common::parse(
            "down.toml",
            &format!(
                "[output]\nwidth = {SIZE}\nheight = {SIZE}\n[camera]\neye = [0, 6, 0.001]\ntarget = [0, 0, 0]\n{extra}\n\
                 [[light]]\ntype = \"point\"\nposition = [2, 4, 1]\n\
                 [[object]]\nmesh = \"plane\"\nscale = [6, 1, 6]\ntranslate = [0, -1, 0]\nmaterial = \"pearl\"\n\
                 [[object]]\nmaterial = {{ {material} }}\ncast_shadows = false\n"
            ),
        )
    };
    let glass = analytic::render(&above("refract = 1.0, ior = 1.5")).unwrap();
    let clear = analytic::render(&above("refract = 1.0, ior = 1.0")).unwrap();
    let c = SIZE / 2;
    assert_eq!(glass.object[(c * SIZE + c) as usize], 1);
    assert!(close(rgb(&glass, c, c), rgb(&clear, c, c), 1));
    // Off the centre the glass bends the view: the image differs there.
    let bent = (0..(SIZE * SIZE) as usize)
        .filter(|i| glass.object[*i] == 1)
        .filter(|i| {
            let (x, y) = (*i as u32 % SIZE, *i as u32 / SIZE);
            !close(rgb(&glass, x, y), rgb(&clear, x, y), 2)
        })
        .count();
    assert!(bent > 100, "{bent} pixels bent");
}

#[test]
fn bad_optics_keys_are_located() {
    for (material, expected) in [
        (
            "reflect = 1.5",
            "bad.toml:2:24: reflect must be 0 to 1, found 1.5",
        ),
        (
            "refract = -0.1",
            "bad.toml:2:24: refract must be 0 to 1, found -0.1",
        ),
        (
            "reflect = 0.6, refract = 0.6",
            "bad.toml:2:39: reflect + refract must be at most 1",
        ),
        ("ior = 0", "bad.toml:2:20: ior must be 1 to 3, found 0"),
        ("ior = \"glass\"", "bad.toml:2:20: invalid type"),
    ] {
        let text = format!("[[object]]\nmaterial = {{ {material} }}\n");
        let e = Scene::parse(std::path::Path::new("bad.toml"), &text)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with(expected), "{e}\nexpected {expected}");
    }
    let e = Scene::parse(
        std::path::Path::new("bad.toml"),
        "[environment]\ncolor = [2, 0, 0]\n",
    )
    .unwrap_err()
    .to_string();
    assert!(e.starts_with("bad.toml:2:9:"), "{e}");
}

/// 8-bit values of a colour, as the (linear, default) output stores it.
fn bytes(c: [f64; 3]) -> [u8; 3] {
    c.map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8)
}

/// The GPU's ray-cast reflection and refraction against the analytic
/// reference (issue 17's goal: a chrome sphere beside two coloured spheres
/// over a plane on >= 99% of covered pixels to 4/255, a glass sphere of
/// refract 0.9 and ior 1.5 on >= 97%), and the cases where methods fail:
/// a reflector touching another object, grazing reflection, index 1,
/// total internal reflection, two mirrors facing each other, the camera
/// inside a glass sphere. No validation message, no NaN (a NaN would
/// reach the image as a colour the reference does not have).
#[test]
fn ray_cast_optics_agree_with_the_analytic_reference() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    let base = |material: &str, camera: &str, extra: &str| {
        format!(
            "[output]\nwidth = 96\nheight = 72\nbackground = [0.25, 0.35, 0.55]\n[camera]\n{camera}\n\
             [lighting]\nreflection_method = \"ray-cast\"\n\
             [environment]\ncolor = [0.25, 0.35, 0.55]\n\
             [[light]]\ntype = \"point\"\nposition = [3, 5, 4]\nshadow = true\n\
             [[object]]\nmesh = \"plane\"\nscale = [5, 1, 5]\nmaterial = \"pearl\"\n\
             [[object]]\nsurface = \"ray-cast\"\ntranslate = [0, 1, 0]\nmaterial = {{ {material} }}\n\
             [[object]]\nsurface = \"ray-cast\"\ntranslate = [-2.2, 0.7, 0.6]\nscale = [0.7, 0.7, 0.7]\nmaterial = \"ruby\"\n\
             [[object]]\nsurface = \"ray-cast\"\ntranslate = [2.2, 0.7, 0.6]\nscale = [0.7, 0.7, 0.7]\nmaterial = \"emerald\"\n{extra}"
        )
    };
    let front = "eye = [0, 2.2, 6.5]\ntarget = [0, 0.6, 0]";
    let chrome =
        "diffuse = [0.1, 0.1, 0.1], specular = [0.8, 0.8, 0.8], shininess = 100, reflect = 0.8";
    let glass = "diffuse = [0.1, 0.1, 0.1], specular = [0.8, 0.8, 0.8], shininess = 100, refract = 0.9, ior = 1.5";
    let cases: Vec<(&str, String, f64)> = vec![
        ("chrome", base(chrome, front, ""), 0.99),
        ("glass", base(glass, front, ""), 0.97),
        (
            "a reflector touching another object",
            base(chrome, front, "[[object]]\nsurface = \"ray-cast\"\ntranslate = [1.2, 1.0, 0]\nscale = [0.2, 0.2, 0.2]\nmaterial = \"gold\"\n"),
            0.97,
        ),
        ("grazing reflection", base(chrome, "eye = [0, 1.0, 9]\ntarget = [0, 1.0, 0]", ""), 0.97),
        ("index 1", base("refract = 0.9, ior = 1.0", front, ""), 0.99),
        ("total internal reflection", base("refract = 1.0, ior = 3.0", front, ""), 0.97),
        (
            "two mirrors facing each other",
            base(chrome, front, "[[object]]\nmesh = \"plane\"\nrotate = [90, 0, 0]\ntranslate = [0, 1, -2]\nscale = [3, 1, 2]\nmaterial = { reflect = 1.0 }\n"),
            0.97,
        ),
        ("the camera inside a glass sphere", base(glass, "eye = [0, 1.2, 0.3]\ntarget = [0, 0.6, 3]", ""), 0.97),
    ];
    for (name, text, share) in cases {
        let scene = common::parse("optics.toml", &text);
        let exact = analytic::render(&scene).unwrap();
        let gpu = r.render_scene(&scene);
        let (mut covered, mut agree) = (0, 0);
        for i in 0..96 * 72 {
            if exact.object[i] < 0 {
                continue;
            }
            covered += 1;
            agree += usize::from(
                (0..3).all(|c| exact.image.rgba[4 * i + c].abs_diff(gpu.rgba[4 * i + c]) <= 4),
            );
        }
        eprintln!("{name}: {agree} of {covered} covered pixels agree to 4/255");
        assert!(covered > 1000, "{name}: {covered} pixels covered");
        assert!(
            agree as f64 >= share * covered as f64,
            "{name}: {agree} of {covered} agree"
        );
    }
    assert!(r.finish().is_empty());
}

/// `[environment] image`: a mirror sphere's centre pixel shows the texel
/// straight back past the eye; a 1 x 1 image is one colour everywhere and
/// a 16384 x 8192 one is read whole; GPU and analytic reference agree. A
/// missing or corrupt image is a located input error.
#[test]
fn environment_images_from_one_texel_to_16384_by_8192() {
    let dir = common::temp_dir("environment-images");
    let write = |name: &str, w: u32, h: u32, f: &dyn Fn(u32, u32) -> [u8; 3]| {
        let image = image::RgbImage::from_fn(w, h, |x, y| image::Rgb(f(x, y)));
        let path = dir.join(name);
        image.save(&path).unwrap();
        path
    };
    write("one.png", 1, 1, &|_, _| [51, 102, 153]);
    write("huge.png", 16384, 8192, &|_, y| {
        if y < 4096 {
            [40, 80, 200]
        } else {
            [90, 70, 50]
        }
    });
    write("bands.png", 64, 32, &|x, y| {
        [(x * 4) as u8, (y * 8) as u8, 128]
    });
    std::fs::write(dir.join("corrupt.png"), b"\x89PNG\r\n\x1a\nnot a png").unwrap();
    let text = |image: &str| {
        format!(
            "[output]\nwidth = 64\nheight = 48\n[camera]\neye = [0, 0.5, 6]\ntarget = [0, 0, 0]\n\
             [environment]\nimage = \"{image}\"\n\
             [[light]]\ntype = \"point\"\nposition = [2, 4, 5]\n\
             [[object]]\nsurface = \"ray-cast\"\nmaterial = {{ reflect = 1.0 }}\n"
        )
    };
    let scene = |image: &str| {
        let path = dir.join("env.toml");
        std::fs::write(&path, text(image)).unwrap();
        Scene::load(&path)
    };
    // One texel: the whole mirror shows it.
    let one = analytic::render(&scene("one.png").unwrap()).unwrap();
    let i = 4 * (24 * 64 + 32);
    assert_eq!(&one.image.rgba[i..i + 3], &[51, 102, 153]);
    let e = scene("missing.png").unwrap_err().to_string();
    assert!(e.contains("env.toml:8:9: environment image:"), "{e}");
    assert!(e.contains("missing.png"), "{e}");
    let e = scene("corrupt.png").unwrap_err();
    assert!(e.is_input(), "{e}");
    let e = e.to_string();
    assert!(e.contains("env.toml:8:9: environment image:"), "{e}");
    assert!(e.contains("not a readable PNG"), "{e}");
    let Some(mut r) = common::renderer() else {
        return;
    };
    for image in ["one.png", "bands.png", "huge.png"] {
        let s = scene(image).unwrap();
        let exact = analytic::render(&s).unwrap();
        let gpu = r.render_scene(&s);
        let (mut covered, mut agree) = (0, 0);
        for p in 0..64 * 48 {
            if exact.object[p] >= 0 {
                covered += 1;
                agree += usize::from(
                    (0..3).all(|c| exact.image.rgba[4 * p + c].abs_diff(gpu.rgba[4 * p + c]) <= 2),
                );
            }
        }
        eprintln!("{image}: {agree} of {covered} covered pixels agree to 2/255");
        assert!(agree * 100 >= covered * 99, "{image}: {agree} of {covered}");
    }
    assert!(r.finish().is_empty());
}

/// MTL's reflection and refraction: `illum 3` reflects by the mean of Ks,
/// `d` below 1 (or `Tr` above 0) refracts the rest, `Ni` is the index; a
/// refracting material's Ni out of 1..3 and a bad value are located errors.
#[test]
fn mtl_files_map_illum_3_d_tr_and_ni() {
    let dir = common::temp_dir("mtl-optics");
    let path = dir.join("optics.mtl");
    std::fs::write(
        &path,
        "newmtl mirror\nKs 0.6 0.9 0.9\nillum 3\n\
         newmtl glass\nKs 0.3 0.3 0.3\nillum 3\nd 0.25\nNi 1.6\n\
         newmtl tinted\nTr 0.4\nNi 1.33\n\
         newmtl plain\nKs 0.5 0.5 0.5\nillum 2\nNi 0.0\n",
    )
    .unwrap();
    let materials = shadelab::material_file::load(&path).unwrap();
    let get = |name: &str| &materials.iter().find(|(n, _)| n == name).unwrap().1;
    let close = |a: f64, b: f64| (a - b).abs() < 1e-6;
    let mirror = get("mirror");
    assert!(
        close(mirror.reflect, 0.8) && mirror.refract == 0.0,
        "{mirror:?}"
    );
    let glass = get("glass");
    assert!(
        close(glass.refract, 0.75) && close(glass.reflect, 0.25),
        "{glass:?}"
    );
    assert!(close(glass.ior, 1.6), "{glass:?}");
    let tinted = get("tinted");
    assert!(
        close(tinted.refract, 0.4) && close(tinted.ior, 1.33),
        "{tinted:?}"
    );
    // Opaque: its Ni, whatever it is, is unused.
    let plain = get("plain");
    assert!(
        plain.reflect == 0.0 && plain.refract == 0.0 && plain.ior == 1.5,
        "{plain:?}"
    );
    for (text, expected) in [
        (
            "newmtl a\nd 0.5\nNi 0.5\n",
            "bad.mtl:3:1: Ni must be 1 to 3 for a material that refracts",
        ),
        (
            "newmtl a\nd 1.5\n",
            "bad.mtl:2:3: d: \"1.5\" is not a number 0 to 1",
        ),
        (
            "newmtl a\nillum 3.5\n",
            "bad.mtl:2:7: illum: \"3.5\" is not an integer 0 to 10",
        ),
        ("Tr 0.5\n", "bad.mtl:1:1: Tr before any newmtl"),
    ] {
        let bad = dir.join("bad.mtl");
        std::fs::write(&bad, text).unwrap();
        let e = shadelab::material_file::load(&bad).unwrap_err().to_string();
        let e = e.rsplit('/').next().unwrap().to_string();
        assert!(e.starts_with(expected), "{e}\nexpected {expected}");
    }
}

/// The CPU reference's one bounce against triangles: tessellated chrome
/// and glass spheres (256 segments) against the analytic reference's exact
/// ones, and the GPU (which traces the exact shapes) against both.
#[test]
fn the_cpu_reference_traces_triangles_as_the_analytic_one_traces_spheres() {
    let text = |material: &str| {
        format!(
            "[output]\nwidth = 96\nheight = 72\n[camera]\neye = [0, 2.2, 6.5]\ntarget = [0, 0.6, 0]\n\
             [environment]\ncolor = [0.25, 0.35, 0.55]\n\
             [[light]]\ntype = \"point\"\nposition = [3, 5, 4]\nshadow = true\n\
             [[object]]\nmesh = \"plane\"\nscale = [5, 1, 5]\nmaterial = \"pearl\"\n\
             [[object]]\nsegments = 256\ntranslate = [0, 1, 0]\nmaterial = {{ {material} }}\n\
             [[object]]\nsegments = 256\ntranslate = [-2.2, 0.7, 0.6]\nscale = [0.7, 0.7, 0.7]\nmaterial = \"ruby\"\n"
        )
    };
    let share = |a: &[u8], b: &[u8], object: &[i32], tolerance: u8| {
        let (mut covered, mut agree) = (0, 0);
        for (i, o) in object.iter().enumerate() {
            if *o >= 0 {
                covered += 1;
                agree +=
                    usize::from((0..3).all(|c| a[4 * i + c].abs_diff(b[4 * i + c]) <= tolerance));
            }
        }
        agree as f64 / covered as f64
    };
    let mut r = common::renderer();
    for (name, material) in [
        (
            "chrome",
            "specular = [0.8, 0.8, 0.8], shininess = 100, reflect = 0.8",
        ),
        (
            "glass",
            "specular = [0.8, 0.8, 0.8], shininess = 100, refract = 0.9, ior = 1.5",
        ),
    ] {
        let scene = common::parse("tessellated.toml", &text(material));
        let meshes = mesh::build_all(&scene).unwrap();
        let cpu = raster::render(&scene, &meshes);
        let exact = analytic::render(&scene).unwrap();
        let cpu_exact = share(&cpu.image.rgba, &exact.image.rgba, &exact.object, 4);
        eprintln!(
            "{name}: CPU against analytic {:.2}% within 4/255",
            cpu_exact * 100.0
        );
        assert!(cpu_exact >= 0.995, "{name}: {cpu_exact}");
        if let Some(r) = r.as_mut() {
            let gpu = r.render_scene(&scene);
            let gpu_cpu = share(&gpu.rgba, &cpu.image.rgba, &cpu.object, 4);
            eprintln!(
                "{name}: GPU against CPU {:.2}% within 4/255",
                gpu_cpu * 100.0
            );
            assert!(gpu_cpu >= 0.995, "{name}: {gpu_cpu}");
        }
    }
    if let Some(r) = r {
        assert!(r.finish().is_empty());
    }
}
