//! The rasteriser's reflection methods (issue 17) against the exact
//! one-bounce references: planar mirrors (exact by construction), cube
//! maps (exact only as neighbours recede: their parallax error, measured),
//! which method `auto` picks, and the keys' bad values. Every GPU render
//! runs under validation with no message.

mod common;

use shadelab::mesh;
use shadelab::optics::{methods, Method};
use shadelab::reference::{analytic, raster, Reference};
use shadelab::{RenderedImage, Scene};

const W: u32 = 96;
const H: u32 = 72;

/// A scene of 96 x 72 pixels under one shadow-casting point light, with
/// `[lighting]` keys `lighting` and the objects `objects`.
fn scene(lighting: &str, camera: &str, objects: &str) -> Scene {
    scene_in("methods.toml", "", lighting, camera, objects)
}

/// `scene`, read as file `name` (relative paths resolve beside it), with
/// more `[environment]` keys.
fn scene_in(name: &str, environment: &str, lighting: &str, camera: &str, objects: &str) -> Scene {
    common::parse(
        name,
        &format!(
            "[output]\nwidth = {W}\nheight = {H}\nbackground = [0.25, 0.35, 0.55]\n\
             [camera]\n{camera}\n[lighting]\n{lighting}\n\
             [environment]\ncolor = [0.25, 0.35, 0.55]\n{environment}\n\
             [[light]]\ntype = \"point\"\nposition = [3, 5, 4]\nshadow = true\n{objects}"
        ),
    )
}

const FRONT: &str = "eye = [0, 2.2, 6.5]\ntarget = [0, 0.6, 0]";
const CHROME: &str =
    "diffuse = [0.1, 0.1, 0.1], specular = [0.8, 0.8, 0.8], shininess = 100, reflect = 0.8";

/// A ray-cast sphere of `material` (inline keys or a quoted name).
fn sphere(at: [f64; 3], radius: f64, material: &str) -> String {
    format!(
        "[[object]]\nsurface = \"ray-cast\"\ntranslate = {at:?}\nscale = [{radius}, {radius}, {radius}]\n\
         material = {material}\n"
    )
}

/// A floor plane 10 x 10 at y = 0.
fn floor(material: &str) -> String {
    format!("[[object]]\nmesh = \"plane\"\nscale = [5, 1, 5]\nmaterial = {material}\n")
}

/// Shares of the pixels `reference` covers where `gpu` is within 4/255 in
/// every channel: (all covered pixels, those of objects other than
/// `object`, 1 if there are none). The second shows a method leaves what
/// does not reflect alone.
fn agreement(gpu: &RenderedImage, reference: &Reference, object: i32) -> (f64, f64) {
    let (mut covered, mut agree, mut others, mut others_agree) = (0, 0, 0, 0);
    for (i, &o) in reference.object.iter().enumerate() {
        if o < 0 {
            continue;
        }
        let ok = (0..3).all(|c| gpu.rgba[4 * i + c].abs_diff(reference.image.rgba[4 * i + c]) <= 4);
        covered += 1;
        agree += usize::from(ok);
        if o != object {
            others += 1;
            others_agree += usize::from(ok);
        }
    }
    assert!(covered > 1000, "{covered} pixels covered");
    let rest = if others == 0 {
        1.0
    } else {
        others_agree as f64 / others as f64
    };
    (agree as f64 / covered as f64, rest)
}

/// The share of `object`'s pixels (in `reference`) where `gpu` is within
/// 4/255 in every channel.
fn on_object(gpu: &RenderedImage, reference: &Reference, object: i32) -> f64 {
    let pixels: Vec<usize> = (0..reference.object.len())
        .filter(|&i| reference.object[i] == object)
        .collect();
    assert!(
        pixels.len() > 100,
        "object {object} covers {} pixels",
        pixels.len()
    );
    let agree = pixels
        .iter()
        .filter(|&&i| {
            (0..3).all(|c| gpu.rgba[4 * i + c].abs_diff(reference.image.rgba[4 * i + c]) <= 4)
        })
        .count();
    agree as f64 / pixels.len() as f64
}

/// The pixels of `a` and `b` that differ by more than 1/255, away from
/// `objects` (not their pixels in `reference`, nor those pixels' 8
/// neighbours: the silhouette band a sphere's edge pixels mix into).
fn differ_away_from(
    a: &RenderedImage,
    b: &RenderedImage,
    reference: &Reference,
    objects: &[i32],
) -> usize {
    let (w, h) = (a.width as i64, a.height as i64);
    let near = |x: i64, y: i64| {
        (-1..=1).any(|dy| {
            (-1..=1).any(|dx| {
                let (u, v) = (x + dx, y + dy);
                u >= 0
                    && v >= 0
                    && u < w
                    && v < h
                    && objects.contains(&reference.object[(v * w + u) as usize])
            })
        })
    };
    let mut differ = 0;
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) as usize;
            if !near(x, y) && (0..3).any(|c| a.rgba[4 * i + c].abs_diff(b.rgba[4 * i + c]) > 1) {
                differ += 1;
            }
        }
    }
    differ
}

/// A planar mirror (the floor) and a thin refracting sheet see exactly what
/// their rays see: the scene from the mirrored camera, the scene behind the
/// sheet. Against the analytic reference, at the tolerance.
#[test]
fn planar_mirrors_and_sheets_agree_with_the_analytic_reference() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    let spheres = sphere([0.0, 1.0, 0.0], 1.0, "\"gold\"")
        + &sphere([-2.2, 0.7, 0.6], 0.7, "\"ruby\"")
        + &sphere([2.2, 0.7, 0.6], 0.7, "\"emerald\"");
    // A sphere under the floor, behind the mirror: the mirror's clip plane
    // must keep it out of the reflection.
    let mirror_floor = floor("{ diffuse = [0.3, 0.3, 0.3], reflect = 0.6 }")
        + &spheres
        + &sphere([0.0, -1.5, 1.0], 0.7, "\"turquoise\"");
    let sheet = floor("\"pearl\"")
        + &spheres
        + "[[object]]\nmesh = \"plane\"\nrotate = [90, 0, 0]\ntranslate = [0, 1, 2.5]\nscale = [3, 1, 1.2]\n\
           material = { diffuse = [0.2, 0.3, 0.4], refract = 0.7, reflect = 0.2 }\n";
    for (name, objects, object) in [("mirror floor", mirror_floor, 0), ("glass sheet", sheet, 4)] {
        let scene = scene("reflection_method = \"planar\"", FRONT, &objects);
        assert!(methods(&scene).contains(&Some(Method::Planar)));
        let exact = analytic::render(&scene).unwrap();
        let gpu = r.render_scene(&scene);
        let (all, others) = agreement(&gpu, &exact, object);
        let reflector = on_object(&gpu, &exact, object);
        eprintln!(
            "{name}: {:.2}% of covered pixels within 4/255 ({:.2}% of the reflector's, {:.2}% of the rest)",
            all * 100.0,
            reflector * 100.0,
            others * 100.0
        );
        assert!(reflector >= 0.99, "{name}: {reflector}");
        assert!(others >= 0.99, "{name}: {others}");
    }
    assert!(r.finish().is_empty());
}

/// The cube map's known failure: it looks rays up from the reflector's
/// centre, so a neighbour is seen from the wrong place, the more so the
/// closer it is. A chrome sphere with a ruby sphere beside it at distance
/// `d`: on the chrome sphere's pixels the cube map's agreement with the
/// analytic reference falls as `d` shrinks, while ray casting stays exact;
/// far away the cube map meets the goal (>= 99% to 4/255).
#[test]
fn cube_maps_lose_accuracy_as_a_neighbour_comes_close() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    let camera = "eye = [0, 0, 7]\ntarget = [0, 0, 0]\nfov_y = 30";
    let mut shares = Vec::new();
    for d in [16.0, 4.0, 1.6] {
        let objects = sphere([0.0, 0.0, 0.0], 1.0, &format!("{{ {CHROME} }}"))
            + &sphere([d * 0.8, 0.0, d * 0.6], 0.5, "\"ruby\"");
        let with = |method: &str| {
            scene(
                &format!("reflection_method = \"{method}\""),
                camera,
                &objects,
            )
        };
        let exact = analytic::render(&with("cube-map")).unwrap();
        let cube = on_object(&r.render_scene(&with("cube-map")), &exact, 0);
        let rays = on_object(&r.render_scene(&with("ray-cast")), &exact, 0);
        eprintln!(
            "neighbour at {d}: on the mirror, cube map {:.2}% within 4/255, ray-cast {:.2}%",
            cube * 100.0,
            rays * 100.0
        );
        assert!(rays >= 0.99, "at {d}: ray-cast {rays}");
        shares.push(cube);
    }
    assert!(shares[0] >= 0.99, "far: {}", shares[0]);
    assert!(shares[0] > shares[1] && shares[1] > shares[2], "{shares:?}");
    assert!(r.finish().is_empty());
}

/// Meshes reflect by cube map (`auto`: rays are cast against built-in
/// spheres and planes only): a chrome cube over the environment image and a
/// far ring of spheres, against the CPU reference, which traces the mirror
/// rays against the triangles.
#[test]
fn a_mesh_reflects_by_cube_map_as_the_cpu_reference_traces_it() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    let mut objects =
        format!("[[object]]\nmesh = \"cube\"\nrotate = [20, 30, 0]\nmaterial = {{ {CHROME} }}\n");
    for (k, name) in ["ruby", "emerald", "turquoise", "gold"].iter().enumerate() {
        let a = k as f64 * std::f64::consts::FRAC_PI_2 + 0.4;
        // Tessellated: the CPU reference traces triangles.
        objects += &sphere(
            [14.0 * a.cos(), 0.0, 14.0 * a.sin()],
            2.0,
            &format!("\"{name}\""),
        )
        .replace("surface = \"ray-cast\"", "segments = 48");
    }
    let scene = scene_in(
        "scenes/methods.toml",
        "image = \"sky.png\"",
        "",
        "eye = [0, 1.5, 5]\ntarget = [0, 0, 0]",
        &objects,
    );
    assert_eq!(methods(&scene)[0], Some(Method::CubeMap));
    let meshes = mesh::build_all(&scene).unwrap();
    let cpu = raster::render(&scene, &meshes);
    let gpu = r.render_scene(&scene);
    let (all, others) = agreement(&gpu, &cpu, 0);
    eprintln!(
        "chrome cube: {:.2}% of covered pixels within 4/255 of the CPU reference ({:.2}% of the rest)",
        all * 100.0,
        others * 100.0
    );
    assert!(all >= 0.99, "{all}");
    assert!(r.finish().is_empty());
}

/// Where methods fail, with cube maps: a reflector touching another object,
/// grazing reflection, the camera inside the cube map's centre object, ior
/// 1, total internal reflection, two mirrors facing each other. No
/// validation message; away from the cube-mapped objects the image is the
/// exact ray-cast one (a 1-pixel band at their silhouettes aside); on the
/// sphere, the agreement with the analytic reference is printed, not
/// asserted (the parallax error, which the parallax test bounds).
#[test]
fn cube_map_stability_cases() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    let glass = "diffuse = [0.1, 0.1, 0.1], specular = [0.8, 0.8, 0.8], shininess = 100, refract = 0.9, ior = 1.5";
    let base = |material: &str, extra: &str| {
        floor("\"pearl\"")
            + &sphere([0.0, 1.0, 0.0], 1.0, &format!("{{ {material} }}"))
            + &sphere([-2.2, 0.7, 0.6], 0.7, "\"ruby\"")
            + &sphere([2.2, 0.7, 0.6], 0.7, "\"emerald\"")
            + extra
    };
    let cases = [
        (
            "a reflector touching another object",
            FRONT,
            base(CHROME, &sphere([1.2, 1.0, 0.0], 0.2, "\"gold\"")),
        ),
        ("grazing reflection", "eye = [0, 1.0, 9]\ntarget = [0, 1.0, 0]", base(CHROME, "")),
        (
            "the camera inside the cube map's centre object",
            "eye = [0, 1.2, 0.3]\ntarget = [0, 0.6, 3]",
            base(glass, ""),
        ),
        ("index 1", FRONT, base("refract = 0.9, ior = 1.0", "")),
        ("total internal reflection", FRONT, base("refract = 1.0, ior = 3.0", "")),
        (
            "two mirrors facing each other",
            FRONT,
            base(
                CHROME,
                "[[object]]\nmesh = \"plane\"\nrotate = [90, 0, 0]\ntranslate = [0, 1, -2]\nscale = [3, 1, 2]\n\
                 material = { reflect = 1.0 }\n",
            ),
        ),
    ];
    for (name, camera, objects) in cases {
        let cube = scene("reflection_method = \"cube-map\"", camera, &objects);
        let rays = scene("reflection_method = \"ray-cast\"", camera, &objects);
        let exact = analytic::render(&cube).unwrap();
        let (gpu, traced) = (r.render_scene(&cube), r.render_scene(&rays));
        let (all, _) = agreement(&gpu, &exact, 1);
        let inside = exact
            .object
            .contains(&1)
            .then(|| on_object(&gpu, &exact, 1));
        eprintln!(
            "{name}: {:.2}% of covered pixels within 4/255 ({:?} on the sphere)",
            all * 100.0,
            inside.map(|s| format!("{:.2}%", s * 100.0))
        );
        // Away from every cube-mapped object, the rays' image.
        let mapped: Vec<i32> = (0..cube.objects.len() as i32)
            .filter(|&i| methods(&cube)[i as usize].is_some())
            .collect();
        let differ = differ_away_from(&gpu, &traced, &exact, &mapped);
        assert_eq!(
            differ, 0,
            "{name}: {differ} pixels away from {mapped:?} differ"
        );
    }
    assert!(r.finish().is_empty());
}

/// `auto` mirrors planes by the planar method, casts the rays of the rest
/// where every object is a built-in sphere or plane, and cube-maps them
/// otherwise.
#[test]
fn auto_mirrors_planes_casts_rays_among_shapes_and_cube_maps_the_rest() {
    let shapes = scene(
        "",
        FRONT,
        &(floor("{ reflect = 0.5 }") + &sphere([0.0, 1.0, 0.0], 1.0, "{ reflect = 0.8 }")),
    );
    assert_eq!(
        methods(&shapes),
        [Some(Method::Planar), Some(Method::RayCast)]
    );
    let with_mesh = scene(
        "",
        FRONT,
        &(floor("{ reflect = 0.5 }")
            + &sphere([0.0, 1.0, 0.0], 1.0, "{ reflect = 0.8 }")
            + "[[object]]\nmesh = \"cube\"\ntranslate = [2, 0.5, 0]\nscale = [0.5, 0.5, 0.5]\n"),
    );
    assert_eq!(
        methods(&with_mesh),
        [Some(Method::Planar), Some(Method::CubeMap), None]
    );
}

#[test]
fn bad_reflection_keys_are_located() {
    let reflecting_cube = "[[object]]\nmesh = \"cube\"\nmaterial = { reflect = 0.5 }\n";
    let reflecting_sphere = "[[object]]\nmaterial = { reflect = 0.5 }\n";
    for (lighting, objects, expected) in [
        (
            "cube_map = 4",
            "",
            "bad.toml:2:12: cube_map must be 8 to 2048 texels a side, found 4",
        ),
        ("cube_map = \"big\"", "", "bad.toml:2:12: invalid type"),
        (
            "reflection_method = \"mirror\"",
            "",
            "bad.toml:2:21: unknown variant `mirror`",
        ),
        (
            "reflection_method = \"ray-cast\"",
            reflecting_cube,
            "bad.toml:2:21: reflection_method = \"ray-cast\" traces built-in spheres and planes (not subdivided) only; object 1 is a cube",
        ),
        (
            "reflection_method = \"planar\"",
            reflecting_sphere,
            "bad.toml:2:21: reflection_method = \"planar\" mirrors built-in planes only; object 1 reflects or refracts and is a sphere",
        ),
    ] {
        let text = format!("[lighting]\n{lighting}\n{objects}");
        let e = Scene::parse(std::path::Path::new("bad.toml"), &text)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with(expected), "{e}\nexpected {expected}");
    }
}

/// A mesh file's own reflecting material (MTL `illum 3`) is kept and
/// cube-mapped; with `reflection_method = "ray-cast"` it is drawn lit only,
/// and a warning says so; `"planar"` refuses it (it is not a plane).
#[test]
fn a_mesh_files_reflecting_material_is_cube_mapped() {
    let dir = common::temp_dir("mtl-cube-map");
    std::fs::write(
        dir.join("m.mtl"),
        "newmtl chrome\nKd 0.1 0.1 0.1\nKs 0.8 0.8 0.8\nillum 3\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("quad.obj"),
        "mtllib m.mtl\nv -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\nusemtl chrome\nf 1 3 2\nf 1 4 3\n",
    )
    .unwrap();
    for (lighting, method, warnings) in [
        ("", Some(Method::CubeMap), 0),
        ("reflection_method = \"ray-cast\"", None, 1),
    ] {
        let mut scene = scene_in(
            dir.join("s.toml").to_str().unwrap(),
            "",
            lighting,
            FRONT,
            "[[object]]\nmesh = \"quad.obj\"\n",
        );
        shadelab::quality::resolve(&mut scene).unwrap();
        assert_eq!(methods(&scene), [method], "{lighting}");
        assert_eq!(scene.warnings.len(), warnings, "{:?}", scene.warnings);
        assert!(shadelab::optics::check(&scene).is_ok());
    }
    // The planar method has no plane to mirror it in: refused at the object.
    let mut scene = scene_in(
        dir.join("s.toml").to_str().unwrap(),
        "",
        "reflection_method = \"planar\"",
        FRONT,
        "[[object]]\nmesh = \"quad.obj\"\n",
    );
    shadelab::quality::resolve(&mut scene).unwrap();
    let e = shadelab::optics::check(&scene).unwrap_err().to_string();
    assert!(
        e.contains("s.toml:")
            && e.contains("reflection_method = \"planar\" mirrors built-in planes only"),
        "{e}"
    );
}

/// Views that would not fit are refused before anything is rendered: more
/// cube-mapped objects than the device's image layers hold, and views over
/// the 1 GiB budget. Exit 2, the reason, no output file.
#[test]
fn views_too_many_or_too_large_are_refused() {
    let dir = common::temp_dir("views-refused");
    let cubes = |n: usize, size: u32| {
        let objects: String = (0..n)
            .map(|i| format!("[[object]]\nmesh = \"cube\"\ntranslate = [{}, 0, 0]\nmaterial = {{ reflect = 0.5 }}\n", 2.5 * i as f64))
            .collect();
        format!(
            "[output]\nwidth = 32\nheight = 32\n[camera]\neye = [0, 5, 40]\n[lighting]\ncube_map = {size}\n\
             [[light]]\ntype = \"point\"\nposition = [0, 10, 10]\n{objects}"
        )
    };
    for (name, text, expected) in [
        // More than the layers of any device's images hold (16384 / 6).
        (
            "many.toml",
            cubes(2800, 8),
            "2800 objects are cube-mapped (six layers each)",
        ),
        (
            "large.toml",
            cubes(6, 2048),
            "the reflection views need 1152 MiB",
        ),
    ] {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        let out = dir.join("out.png");
        let Some(run) = common::shadelab_gpu(&[
            "render",
            path.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ]) else {
            return;
        };
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains(expected), "{stderr}");
        assert!(!out.exists());
    }
}

/// The specialised pipelines compile in their draw's method only (and the
/// refracted ray only where the draw refracts); the general pipeline
/// (`specialize = false`) keeps every method and takes the draw's at run
/// time. What is compiled out must not change the picture: both draw each
/// method alike, planar views (of a sheet that reflects and refracts), rays
/// cast among shapes (a refracting sphere among them) and cube maps, in
/// Phong and in Gouraud (rays traced from a per-vertex draw). And every
/// object shows its optics: against the scene without them, most of its
/// pixels change.
#[test]
fn the_general_pipeline_draws_every_method_as_the_specialised_ones_do() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    let objects = |optics: bool, mesh: bool| {
        let (sheet, mirror, glass) = if optics {
            (
                "reflect = 0.5, refract = 0.3",
                "reflect = 0.8",
                "refract = 0.7, ior = 1.5",
            )
        } else {
            ("reflect = 0.0", "reflect = 0.0", "refract = 0.0")
        };
        let mut text = floor(&format!("{{ {sheet} }}"))
            + &sphere([-1.2, 1.0, 0.0], 0.8, &format!("{{ {mirror} }}"))
            + &sphere([1.2, 1.0, 0.0], 0.8, &format!("{{ {glass} }}"));
        if mesh {
            text += &format!(
                "[[object]]\nmesh = \"cube\"\ntranslate = [0, 0.5, 1.6]\nscale = [0.4, 0.4, 0.4]\n\
                 material = {{ {mirror} }}\n"
            );
        }
        text
    };
    let (planar, rays, cube) = (
        Some(Method::Planar),
        Some(Method::RayCast),
        Some(Method::CubeMap),
    );
    let cases = [
        ("", false, vec![planar, rays, rays]),
        ("", true, vec![planar, cube, cube, cube]),
        (
            "shading = \"gouraud\"",
            true,
            vec![planar, cube, cube, cube],
        ),
    ];
    for (lighting, mesh, expected) in cases {
        let specialised = scene(lighting, FRONT, &objects(true, mesh));
        assert_eq!(methods(&specialised), expected);
        let general = scene(
            &format!("{lighting}\nspecialize = false"),
            FRONT,
            &objects(true, mesh),
        );
        let plain = scene(lighting, FRONT, &objects(false, mesh));
        let (a, b) = (r.render_scene(&specialised), r.render_scene(&general));
        let apart = a
            .rgba
            .iter()
            .zip(&b.rgba)
            .filter(|(p, q)| p.abs_diff(**q) > 1);
        assert_eq!(
            apart.count(),
            0,
            "{lighting} {expected:?}: channels more than 1/255 apart"
        );
        let c = r.render_scene(&plain);
        let ids = raster::render(&plain, &mesh::build_all(&plain).unwrap()).object;
        for object in 0..expected.len() as i32 {
            let pixels: Vec<usize> = (0..ids.len()).filter(|&i| ids[i] == object).collect();
            let changed = pixels
                .iter()
                .filter(|&&i| a.rgba[4 * i..4 * i + 3] != c.rgba[4 * i..4 * i + 3])
                .count();
            assert!(
                !pixels.is_empty() && changed * 2 > pixels.len(),
                "{lighting} {expected:?}: object {object} changed {changed} of {} pixels",
                pixels.len()
            );
        }
    }
    assert!(r.finish().is_empty());
}
