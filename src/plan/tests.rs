//! A test per decision of the frame plan, on scenes built here, with no
//! device: `Limits::lavapipe()` or limits made to refuse.

use std::path::Path;

use super::*;
use crate::scene::Scene;

fn scene(text: &str) -> Scene {
    Scene::parse(Path::new("plan.toml"), text).unwrap_or_else(|e| panic!("{e}"))
}

fn planned(text: &str) -> (FramePlan, Vec<Mesh>) {
    planned_with(text, &Limits::lavapipe())
}

fn planned_with(text: &str, limits: &Limits) -> (FramePlan, Vec<Mesh>) {
    let s = scene(text);
    let meshes = crate::mesh::build_all(&s).unwrap();
    (plan(&s, &meshes, limits).unwrap(), meshes)
}

fn refusal(text: &str, limits: &Limits) -> String {
    let s = scene(text);
    let meshes = crate::mesh::build_all(&s).unwrap();
    plan(&s, &meshes, limits).unwrap_err().to_string()
}

const SMALL: &str = "[output]\nwidth = 64\nheight = 48\n";

#[test]
fn one_light_is_compiled_in_and_two_are_specialized_by_count() {
    let one = format!("{SMALL}[[light]]\n[[object]]\nmesh = \"cube\"\n");
    let (p, _) = planned(&one);
    assert!(p.objects[0].specialized && p.objects[0].constant_light);
    let two =
        format!("{SMALL}[[light]]\n[[light]]\ntype = \"spot\"\n[[object]]\nmesh = \"cube\"\n");
    let (p, _) = planned(&two);
    assert!(p.objects[0].specialized && !p.objects[0].constant_light);
    assert_eq!(p.objects[0].lights, 0..2);
    let general = format!("{SMALL}[lighting]\nspecialize = false\n[[light]]\n[[object]]\n");
    let (p, _) = planned(&general);
    assert!(!p.objects[0].specialized && !p.objects[0].constant_light);
    assert!(
        p.objects[0].refracts,
        "the general pipeline keeps every path"
    );
}

#[test]
fn closed_meshes_cull_back_faces_and_open_ones_do_not() {
    // Built-in shapes are culled as the schema says; a mesh file by whether
    // it is closed (`cull = "auto"`).
    let text = format!(
        "{SMALL}[[light]]\n[[object]]\nmesh = \"cube\"\n[[object]]\nmesh = \"plane\"\n\
         [[object]]\nmesh = \"{}/scenes/meshes/icosahedron.obj\"\n",
        env!("CARGO_MANIFEST_DIR")
    );
    let (p, meshes) = planned(&text);
    assert_eq!(
        (p.objects[0].cull_back, p.objects[0].cull_auto),
        (true, None)
    );
    assert_eq!(
        (p.objects[1].cull_back, p.objects[1].cull_auto),
        (false, None)
    );
    // The icosahedron is closed and wound outward.
    assert!(meshes[2].closed);
    assert_eq!(
        (p.objects[2].cull_back, p.objects[2].cull_auto),
        (true, Some(true))
    );
    // Single-sampled on a centre-sampled device: back faces and triangles
    // that cover no pixel centre are left out on the host.
    assert_eq!(
        p.objects[0].left_out,
        Some(LeftOut {
            back_faces: true,
            coverless: Some(8)
        })
    );
}

#[test]
fn multisampling_keeps_coverless_triangles_and_views_keep_every_triangle() {
    let text =
        "[output]\nwidth = 64\nheight = 48\nsamples = 4\n[[light]]\n[[object]]\nmesh = \"cube\"\n";
    let (p, _) = planned(text);
    assert_eq!(
        p.objects[0].left_out,
        Some(LeftOut {
            back_faces: true,
            coverless: None
        })
    );
    let s = scene(text);
    let meshes = crate::mesh::build_all(&s).unwrap();
    let views = plan_views(&s, &meshes, &Limits::lavapipe()).unwrap();
    assert!(views.for_views);
    assert_eq!(views.objects[0].left_out, None);
    assert!(!views.objects[0].constant_light);
}

#[test]
fn exact_shapes_cast_by_rays_and_meshes_into_maps() {
    let rays = format!(
        "{SMALL}[[light]]\nshadow = true\n[[object]]\nmesh = \"sphere\"\n\
         [[object]]\nmesh = \"plane\"\ntranslate = [0, -1, 0]\nscale = [4, 1, 4]\n"
    );
    let (p, _) = planned(&rays);
    assert_eq!(p.objects[0].caster, Caster::Ray);
    assert!(p.shadows.layers.is_empty());
    assert!(!p
        .passes
        .iter()
        .any(|x| matches!(x, Pass::ShadowMaps { .. })));
    assert!(p.objects[1].receives_shadows);
    assert!(
        p.objects[0].left_out.is_some(),
        "no maps: host culling stays"
    );

    let maps = format!(
        "{SMALL}[[light]]\nshadow = true\n[[object]]\nmesh = \"torus\"\n\
         [[object]]\nmesh = \"plane\"\ntranslate = [0, -1, 0]\nscale = [4, 1, 4]\n"
    );
    let (p, _) = planned(&maps);
    assert!(matches!(p.objects[0].caster, Caster::Map { layers } if layers != 0));
    // A point light's cube: six layers.
    assert_eq!(p.lights[0].layers, (0, 6));
    assert!(p.passes.contains(&Pass::ShadowMaps {
        layers: 6,
        size: 2048
    }));
    assert_eq!(p.memory.shadow_maps, 6 * 2048 * 2048 * 4);
    // Casters draw every face into the maps: nothing is left out.
    assert!(p.objects.iter().all(|o| o.left_out.is_none()));
}

#[test]
fn a_ray_cast_sphere_whose_shadow_is_mapped_casts_a_fine_sphere() {
    let text = format!(
        "{SMALL}[lighting]\nshadow_method = \"map\"\n[[light]]\ntype = \"directional\"\nshadow = true\n\
         [[object]]\nmesh = \"sphere\"\nsurface = \"ray-cast\"\n"
    );
    let (p, _) = planned(&text);
    assert!(matches!(
        p.objects[0].caster,
        Caster::MappedSphere { layers: 1 }
    ));
    assert_eq!(p.lights[0].layers, (0, 1));
    assert_eq!(p.objects[0].interpolation, Interpolation::Perspective);
}

#[test]
fn auto_shadow_maps_are_fitted_and_an_overridden_size_is_not() {
    let text = format!(
        "{SMALL}[lighting]\nquality = \"auto\"\n[[light]]\nshadow = true\n[[object]]\nmesh = \"torus\"\n"
    );
    let mut s = scene(&text);
    crate::quality::resolve(&mut s).unwrap();
    let meshes = crate::mesh::build_all(&s).unwrap();
    let limits = Limits::lavapipe();
    let p = plan(&s, &meshes, &limits).unwrap();
    assert!(p.fit_shadow_map);
    let sized = p.with_shadow_map(512, &meshes, &limits).unwrap();
    assert!(!sized.fit_shadow_map);
    assert_eq!(sized.shadows.size, 512);
    assert_eq!(sized.memory.shadow_maps, 6 * 512 * 512 * 4);
    // Maps still to be fitted are checked at the fit's smallest size: a
    // device with room for six 256-texel faces, not for six of 2048, plans
    // the scene (and refuses it at 2048).
    let mut small = Limits::lavapipe();
    small.device_local_bytes = 16 << 20;
    let p = plan(&s, &meshes, &small).unwrap();
    assert_eq!(p.memory.shadow_maps, 6 * 256 * 256 * 4);
    assert!(p.with_shadow_map(2048, &meshes, &small).is_err());
}

#[test]
fn an_environment_backdrop_is_laid_in_on_the_host_before_quantising() {
    let text = format!(
        "{SMALL}[environment]\ncolor = [0.2, 0.3, 0.4]\nbackground = true\n[[light]]\n[[object]]\n"
    );
    let (p, _) = planned(&text);
    assert_eq!((p.target, p.on_device), (HOST_TARGET, false));
    assert_eq!(
        &p.passes[p.passes.len() - 2..],
        &[Pass::Backdrop, Pass::Quantize { dither: false }]
    );
    // At 16 bits a channel the host lays the backdrop in and quantises nothing.
    let deep = text.replace("height = 48\n", "height = 48\nformat = \"rgba16\"\n");
    let (p, _) = planned(&deep);
    assert_eq!(p.passes.last(), Some(&Pass::Backdrop));
}

#[test]
fn reflectors_take_their_methods_and_views_in_order() {
    let text = format!(
        "{SMALL}[[light]]\n[[object]]\nmesh = \"sphere\"\nmaterial = {{ reflect = 0.5 }}\n\
         [[object]]\nmesh = \"torus\"\ntranslate = [2, 0, 0]\n\
         [[object]]\nmesh = \"plane\"\ntranslate = [0, -1, 0]\nmaterial = {{ reflect = 0.5 }}\n"
    );
    let (p, _) = planned(&text);
    assert_eq!(p.objects[0].optics, Some(Method::CubeMap));
    assert_eq!(p.objects[0].optics_code, 1.0);
    assert_eq!(p.objects[1].optics, None);
    assert_eq!(p.objects[2].optics, Some(Method::Planar));
    assert_eq!(p.objects[2].optics_code, -1.0);
    // Six faces, then the plane's mirror view (it lets nothing through).
    assert_eq!(p.views.len(), 7);
    assert_eq!(
        p.passes[0],
        Pass::ReflectionViews {
            cube_faces: 6,
            planar: 1
        }
    );
    assert_eq!(p.memory.views, 8 * (6 * 256 * 256 + 2 * 64 * 48));
}

#[test]
fn a_format_the_device_cannot_render_is_drawn_at_16_bits_and_quantised() {
    let text = format!("{SMALL}format = \"rgb565\"\n[[light]]\n[[object]]\n");
    let (p, _) = planned(&text);
    assert_eq!((p.target, p.on_device), (OutputFormat::Rgb565, true));
    let mut limits = Limits::lavapipe();
    limits.formats[1].renders = false;
    let (p, _) = planned_with(&text, &limits);
    assert_eq!((p.target, p.on_device), (HOST_TARGET, false));
    assert_eq!(p.passes.last(), Some(&Pass::Quantize { dither: false }));
    // Multisampled coverage is read from alpha, which rgb565 lacks.
    let samples = text.replace("format", "samples = 4\nformat");
    let (p, _) = planned(&samples);
    assert_eq!((p.target, p.on_device), (HOST_TARGET, false));
}

#[test]
fn a_sample_count_the_device_lacks_is_refused() {
    let text = format!("{SMALL}samples = 8\n[[light]]\n[[object]]\n");
    let e = refusal(&text, &Limits::lavapipe());
    assert!(e.contains("samples = 8") && e.contains("use fewer"), "{e}");
}

#[test]
fn images_larger_than_the_device_allows_are_refused_at_their_key() {
    let mut limits = Limits::lavapipe();
    limits.max_image_side = 32;
    let e = refusal(&format!("{SMALL}[[light]]\n[[object]]\n"), &limits);
    assert!(
        e.contains("plan.toml:2:") && e.contains("limit of 32"),
        "{e}"
    );
}

#[test]
fn a_frame_beyond_half_the_device_memory_is_refused() {
    let mut limits = Limits::lavapipe();
    limits.device_local_bytes = 100_000;
    let e = refusal(&format!("{SMALL}[[light]]\n[[object]]\n"), &limits);
    assert!(
        e.contains("device memory") && e.contains("half the device"),
        "{e}"
    );
    let text = format!("{SMALL}[[light]]\nshadow = true\n[[object]]\nmesh = \"torus\"\n");
    let mut limits = Limits::lavapipe();
    // Room for the frame, not for six 2048-texel faces.
    limits.device_local_bytes = 64 << 20;
    let e = refusal(&text, &limits);
    assert!(e.contains("the shadow maps need 96 MiB (6 layer(s)"), "{e}");
}

#[test]
fn more_cube_maps_than_the_device_has_layers_are_refused() {
    let mut limits = Limits::lavapipe();
    limits.max_image_layers = 4;
    let text =
        format!("{SMALL}[[light]]\n[[object]]\nmesh = \"torus\"\nmaterial = {{ reflect = 0.5 }}\n");
    let e = refusal(&text, &limits);
    assert!(e.contains("hold 4 layers"), "{e}");
}

#[test]
fn an_object_lit_per_vertex_takes_at_most_four_shadows() {
    let lights = "[[light]]\nshadow = true\n".repeat(5);
    let text = format!("{SMALL}{lights}[[object]]\nshading = \"gouraud\"\n");
    let e = refusal(&text, &Limits::lavapipe());
    assert!(e.contains("at most 4 lights, not 5"), "{e}");
}

#[test]
fn moving_the_camera_replans_what_depends_on_it_alone() {
    // A ray-cast sphere 3.5 units from the eye, within the far plane at 6,
    // until the camera turns to the other side of the target: 6.5 units
    // off, its bound crosses the far plane and its back is found too.
    let text = format!(
        "{SMALL}[camera]\neye = [0, 0, 5]\nfar = 6\n[[light]]\n\
         [[object]]\nmesh = \"cube\"\nscale = [0.2, 0.2, 0.2]\n\
         [[object]]\nmesh = \"sphere\"\nsurface = \"ray-cast\"\ntranslate = [0, 0, 1.5]\n\
         scale = [0.5, 0.5, 0.5]\n"
    );
    let s = scene(&text);
    let meshes = crate::mesh::build_all(&s).unwrap();
    let limits = Limits::lavapipe();
    let mut p = plan_views(&s, &meshes, &limits).unwrap();
    assert_eq!(p.view.ray_cast_back, [false, false]);
    let before = p.clone();
    let mut moved = s.clone();
    moved.camera.turn(180.0);
    let camera = p.check_camera(&moved.camera, "the turned camera").unwrap();
    p.move_to(&camera).unwrap();
    let fresh = plan_views(&moved, &meshes, &limits).unwrap();
    assert_eq!(p.view, fresh.view, "as if planned for the new camera");
    assert_eq!(p.view.ray_cast_back, [false, true]);
    assert_eq!(
        p.objects, fresh.objects,
        "the camera changes no other decision"
    );
    assert_eq!(p.passes, before.passes);
}

#[test]
fn a_camera_is_checked_by_the_plan_it_moves_and_only_a_views_plan_moves() {
    let text = format!("{SMALL}[[light]]\n[[object]]\nmesh = \"cube\"\n");
    let s = scene(&text);
    let meshes = crate::mesh::build_all(&s).unwrap();
    let limits = Limits::lavapipe();
    let mut a = plan_views(&s, &meshes, &limits).unwrap();
    let b = plan_views(&s, &meshes, &limits).unwrap();
    let from_b = b.check_camera(&s.camera, "b's camera").unwrap();
    assert!(a
        .move_to(&from_b)
        .unwrap_err()
        .to_string()
        .contains("another frame plan"));
    let mut fixed = plan(&s, &meshes, &limits).unwrap();
    let camera = fixed.check_camera(&s.camera, "the camera").unwrap();
    assert!(fixed
        .move_to(&camera)
        .unwrap_err()
        .to_string()
        .contains("plan_views"));
    // A camera from which the cube reaches beyond the eye's reach.
    let mut far = s.camera;
    far.eye = glam::DVec3::new(0.0, 0.0, 1e30);
    assert!(a.check_camera(&far, "the far camera").is_err());
}

#[test]
fn a_planar_reflector_cannot_be_planned_for_several_cameras() {
    let text =
        format!("{SMALL}[[light]]\n[[object]]\nmesh = \"plane\"\nmaterial = {{ reflect = 0.5 }}\n");
    let s = scene(&text);
    let meshes = crate::mesh::build_all(&s).unwrap();
    let e = plan_views(&s, &meshes, &Limits::lavapipe())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("planar reflector's views follow the camera"),
        "{e}"
    );
}

#[test]
fn the_explanation_says_what_the_plan_decided() {
    let text = format!(
        "{SMALL}[[light]]\nshadow = true\n[[object]]\nmesh = \"torus\"\n[[object]]\nmesh = \"sphere\"\n\
         translate = [2, 0, 0]\nmaterial = {{ reflect = 0.5 }}\n"
    );
    let (p, meshes) = planned(&text);
    let e = p.explain(&meshes);
    assert_eq!(e.objects.len(), 2);
    assert_eq!(e.objects[0].triangles, meshes[0].triangle_count());
    assert!(e.objects[0].casts_shadow.contains("shadow maps"));
    assert!(e.objects[1]
        .reflection
        .as_deref()
        .unwrap()
        .starts_with("cube-map"));
    let light = e.lights[0].shadows.as_ref().unwrap();
    assert_eq!((light.map_layers, light.map_size), (6, Some(2048)));
    assert_eq!(e.passes, p.passes);
    let text = e.to_string();
    assert!(text.contains("object 1 (a torus"), "{text}");
    assert!(
        text.contains("passes: reflection views (6 cube face(s)"),
        "{text}"
    );
    let json = serde_json::to_value(&e).unwrap();
    assert_eq!(json["objects"][1]["object"], 2);
    assert_eq!(json["passes"][1]["pass"], "shadow-maps");
}
