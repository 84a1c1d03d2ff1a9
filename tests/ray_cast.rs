//! Ray-cast spheres (`surface = "ray-cast"`) against the analytic reference:
//! each pixel is lit at the exact sphere, so the GPU must agree with the f64
//! reference to rounding, in orthographic and perspective views, under
//! non-uniform scale and rotation, and where another surface cuts the sphere
//! (the depth the shader writes decides what is in front).

mod common;

use shadelab::reference::analytic;
use shadelab::scene::Surface;
use shadelab::{material, mesh, Scene};

fn scene(text: &str) -> Scene {
    common::parse("ray-cast.toml", text)
}

const ORTHOGRAPHIC: &str = "[output]\nwidth = 128\nheight = 128\n\
    [camera]\nprojection = \"orthographic\"\nheight = 2.4\n\
    [[light]]\ntype = \"point\"\nposition = [2.0, 3.0, 4.0]\n\
    [[object]]\nsurface = \"ray-cast\"\n";

#[test]
fn every_lecture_material_ray_cast_matches_the_analytic_sphere() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    let mut s = scene(ORTHOGRAPHIC);
    assert_eq!(s.objects[0].surface, Surface::RayCast);
    let mut worst = (0.0f64, 0.0f64);
    for entry in material::TABLE {
        s.objects[0].material = entry.material();
        let exact = analytic::render(&s).unwrap();
        let gpu = r
            .render_with_depth(&s, &mesh::build_all(&s).unwrap())
            .unwrap();
        // One level either way is f32 against f64 at a rounding boundary.
        let m = common::assert_close(entry.name, &gpu, &exact, 1.0, 0.0);
        worst = (worst.0.max(m.p99), worst.1.max(m.max_abs));
        assert_eq!(gpu.triangles, 80, "the bounding polyhedron");
    }
    println!(
        "24 materials, 128x128: worst P99 {}, worst max {}",
        worst.0, worst.1
    );
    // What quality::RAY_CAST_P99 claims.
    assert_eq!(worst.0, 0.0);
}

#[test]
fn a_rotated_ellipsoid_cut_by_a_plane_matches_the_analytic_reference_in_perspective() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    let s = scene(
        "[output]\nwidth = 256\nheight = 256\n\
         [camera]\neye = [1.5, 2.0, 6.0]\ntarget = [0.0, 0.0, 0.0]\nfov_y = 40.0\n\
         [[light]]\ntype = \"point\"\nposition = [3.0, 4.0, 5.0]\n\
         [[object]]\nsurface = \"ray-cast\"\nmaterial = \"ruby\"\n\
         scale = [1.4, 0.8, 1.0]\nrotate = [20.0, 30.0, 10.0]\n\
         [[object]]\nmesh = \"plane\"\nmaterial = \"pearl\"\n\
         scale = [3.0, 1.0, 3.0]\ntranslate = [0.0, -0.3, 0.0]\n",
    );
    let exact = analytic::render(&s).unwrap();
    let gpu = r
        .render_with_depth(&s, &mesh::build_all(&s).unwrap())
        .unwrap();
    let m = common::assert_close("ray-cast ellipsoid on a plane", &gpu, &exact, 1.0, 0.0);
    println!("ellipsoid and plane, 256x256 perspective: {m}");
    assert!(m.pixels_compared > 30_000, "{m}");
}

#[test]
fn ray_casting_beats_64_segment_phong_on_error_with_fewer_triangles() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    let mut s = scene(&ORTHOGRAPHIC.replace("128", "256"));
    s.objects[0].material = material::lookup("chrome").unwrap().material();
    let exact = analytic::render(&s).unwrap();
    let mut errors = Vec::new();
    for surface in [Surface::RayCast, Surface::Mesh] {
        s.objects[0].surface = surface;
        let gpu = r
            .render_with_depth(&s, &mesh::build_all(&s).unwrap())
            .unwrap();
        let (m, _) = shadelab::reference::compare::against(&gpu, &exact, 2.0);
        println!("{}: {} triangles, {m}", surface.name(), gpu.triangles);
        errors.push((m.mean_abs, gpu.triangles));
    }
    assert!(errors[0].0 < errors[1].0, "{errors:?}");
    assert!(errors[0].1 * 40 < errors[1].1, "{errors:?}");
}

#[test]
fn ray_cast_is_for_spheres_lit_per_fragment() {
    let dir = common::kept_dir("ray-cast-errors");
    std::fs::create_dir_all(&dir).unwrap();
    for (text, expected) in [
        (
            "[[object]]\nmesh = \"cube\"\nsurface = \"ray-cast\"\n",
            "ray-cast.toml:3:11: surface = \"ray-cast\" is for spheres only; this object is a cube",
        ),
        (
            "[[object]]\nshading = \"gouraud\"\nsurface = \"ray-cast\"\n",
            "ray-cast.toml:3:11: a ray-cast sphere is lit per fragment",
        ),
        (
            "[[object]]\nsurface = \"exact\"\n",
            "ray-cast.toml:2:11: unknown variant `exact`",
        ),
    ] {
        let path = dir.join("ray-cast.toml");
        std::fs::write(&path, text).unwrap();
        let out = dir.join("out.png");
        let o = common::shadelab(&[
            "render",
            path.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ]);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{stderr}");
        assert!(stderr.starts_with("error: "), "{stderr}");
        assert!(
            stderr.contains(expected),
            "expected {expected:?} in {stderr}"
        );
        assert!(!out.exists());
    }
}

/// At the edges of the view volume a ray-cast sphere shows what the
/// analytic reference shows: cut by the near plane, a culled sphere has a
/// hole there (and an unculled one shows its inside); with the eye inside,
/// a culled sphere draws nothing and an unculled one surrounds the view.
#[test]
fn ray_cast_spheres_cut_by_the_near_plane_or_around_the_eye_match_the_analytic_reference() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    let view = "[output]\nwidth = 96\nheight = 96\n\
        [camera]\neye = [0.0, 0.0, 3.0]\ntarget = [0.0, 0.0, 0.0]\nfov_y = 60.0\nnear = 1.5\n\
        [lighting]\nglobal_ambient = [0.3, 0.3, 0.3]\n\
        [[light]]\ntype = \"point\"\nposition = [0.0, 0.0, 3.0]\n";
    for (name, object) in [
        ("cut by near, culled", "translate = [0.3, 0.0, 0.8]\n"),
        (
            "cut by near, unculled",
            "translate = [0.3, 0.0, 0.8]\ncull = \"none\"\n",
        ),
        (
            "around the eye, culled",
            "translate = [0.0, 0.0, 2.8]\nscale = [2.0, 2.0, 2.0]\n",
        ),
        (
            "around the eye, unculled",
            "translate = [0.0, 0.0, 2.8]\nscale = [2.0, 2.0, 2.0]\ncull = \"none\"\n",
        ),
    ] {
        let s = scene(&format!(
            "{view}[[object]]\nsurface = \"ray-cast\"\nmaterial = \"jade\"\n{object}"
        ));
        let exact = analytic::render(&s).unwrap();
        let gpu = r
            .render_with_depth(&s, &mesh::build_all(&s).unwrap())
            .unwrap();
        let exact_drawn = exact.object.iter().filter(|o| **o >= 0).count();
        let gpu_drawn = gpu.coverage().unwrap().iter().filter(|c| **c).count();
        println!("{name}: drawn: GPU {gpu_drawn}, analytic {exact_drawn}");
        if exact_drawn == 0 {
            assert_eq!(gpu_drawn, 0, "{name}: the reference draws nothing");
            continue;
        }
        let m = common::assert_close(name, &gpu, &exact, 1.0, 0.0);
        assert_eq!(m.pixels_missing, 0, "{name}: {m}");
        // Nothing drawn where the reference has nothing (a 1-pixel band aside).
        assert!(
            gpu_drawn <= exact_drawn + 96 * 4,
            "{name}: the GPU drew {gpu_drawn} pixels, the reference {exact_drawn}"
        );
    }
}
