use std::path::Path;

use super::*;

fn parse(text: &str) -> Result<Scene> {
    Scene::parse(Path::new("scenes/test.toml"), text)
}

fn error(text: &str) -> String {
    parse(text)
        .expect_err("scene should be rejected")
        .to_string()
}

#[test]
fn an_empty_scene_takes_every_default() {
    let s = parse("").unwrap();
    assert_eq!((s.output.width, s.output.height), (800, 600));
    assert_eq!(s.camera.eye, DVec3::new(0.0, 0.0, 5.0));
    assert!(s.lights.is_empty() && s.objects.is_empty());
    assert_eq!(s.lighting.global_ambient, DVec3::splat(0.2));
}

#[test]
fn the_issue_schema_parses() {
    let s = parse(
        r#"
[output]
width = 64
height = 32
background = [0.1, 0.2, 0.3]
[camera]
projection = "orthographic"
height = 3.0
[lighting]
shading = "gouraud"
model = "phong"
local_viewer = false
[[light]]
type = "spot"
position = [0.0, 3.0, 0.0]
direction = [0.0, -1.0, 0.0]
cutoff = 30.0
exponent = 10.0
attenuation = [1.0, 0.1, 0.01]
[[light]]
type = "directional"
to_light = [0.0, 0.0, 2.0]
[[object]]
mesh = "sphere"
segments = 16
material = "White_Plastic"
[[object]]
mesh = "plane"
material = "my_gold"
shading = "flat"
[[object]]
material = { diffuse = [0.4, 0.4, 0.4], shininess = 5.0 }
[materials.my_gold]
ambient = [0.25, 0.2, 0.07]
diffuse = [0.75, 0.61, 0.23]
specular = [0.63, 0.56, 0.37]
shininess = 51.2
"#,
    )
    .unwrap();
    assert_eq!(s.objects.len(), 3);
    assert_eq!(s.objects[0].shading, Shading::Gouraud);
    assert_eq!(s.objects[0].model, SpecularModel::Phong);
    assert_eq!(
        s.objects[0].material,
        material::lookup("white plastic").unwrap().material()
    );
    assert_eq!(s.objects[1].shading, Shading::Flat);
    assert_eq!(s.objects[1].material.shininess, 51.2);
    assert_eq!(s.objects[2].material.diffuse, DVec3::splat(0.4));
    assert_eq!(
        s.objects[2].material.ambient,
        DVec3::splat(0.2),
        "unset fields keep GL's defaults"
    );
    match s.lights[1].kind {
        LightKind::Directional { to_light } => assert_eq!(to_light, DVec3::Z),
        ref k => panic!("{k:?}"),
    }
    assert!(!s.lighting.local_viewer);
}

#[test]
fn syntax_errors_name_line_and_column() {
    let e = error("[output]\nwidth = = 3\n");
    assert!(e.starts_with("scenes/test.toml:2:"), "{e}");
}

#[test]
fn unknown_keys_are_rejected_where_they_stand() {
    let e = error("[output]\nwidth = 10\ncolour = 3\n");
    assert!(
        e.starts_with("scenes/test.toml:3:1: unknown field `colour`"),
        "{e}"
    );
    let e = error("[[object]]\nmesh = \"sphere\"\nsegmnts = 3\n");
    assert!(
        e.starts_with("scenes/test.toml:3:1:") && e.contains("segmnts"),
        "{e}"
    );
}

#[test]
fn wrong_types_and_non_finite_numbers_are_rejected() {
    let e = error("[output]\nwidth = \"wide\"\n");
    assert!(e.starts_with("scenes/test.toml:2:9:"), "{e}");
    let e = error("[camera]\neye = [0.0, nan, 5.0]\n");
    assert!(
        e.starts_with("scenes/test.toml:2:") && e.contains("finite"),
        "{e}"
    );
    let e = error("[[light]]\ndiffuse = [inf, 1.0, 1.0]\n");
    assert!(
        e.starts_with("scenes/test.toml:2:") && e.contains("finite"),
        "{e}"
    );
}

#[test]
fn negative_and_zero_sizes_are_rejected() {
    let e = error("[output]\nwidth = -5\n");
    assert!(e.starts_with("scenes/test.toml:2:9:"), "{e}");
    let e = error("[output]\nheight = 0\n");
    assert!(
        e.starts_with("scenes/test.toml:2:10: height must be between 1"),
        "{e}"
    );
}

#[test]
fn unknown_materials_suggest_the_nearest_name() {
    let e = error("[[object]]\nmaterial = \"rubyy\"\n");
    assert!(
        e.starts_with("scenes/test.toml:2:12: unknown material \"rubyy\"; did you mean \"ruby\"?"),
        "{e}"
    );
    let e = error(
        "[materials.my_gold]\ndiffuse = [1.0, 1.0, 0.0]\n[[object]]\nmaterial = \"my_golf\"\n",
    );
    assert!(e.contains("did you mean \"my gold\"?"), "{e}");
    // Custom names are found with the same spelling rules as the table's.
    assert!(parse("[materials.my_gold]\n[[object]]\nmaterial = \"My-Gold\"\n").is_ok());
}

#[test]
fn all_zero_attenuation_is_rejected() {
    let e = error("[[light]]\nattenuation = [0.0, 0.0, 0.0]\n");
    assert!(e.starts_with("scenes/test.toml:2:15: attenuation"), "{e}");
    assert!(error("[[light]]\nattenuation = [1.0, -1.0, 0.0]\n").contains("non-negative"));
}

#[test]
fn other_bad_values_are_rejected() {
    assert!(error("[[object]]\nmesh = \"sphre\"\n").contains("did you mean \"sphere\"?"));
    assert!(error("[[object]]\nmesh = \"missing.obj\"\n").contains("not found"));
    assert!(error("[[object]]\nscale = [1.0, 0.0, 1.0]\n").contains("scale"));
    assert!(error("[[object]]\nsegments = 2\n").contains("segments"));
    assert!(error("[[light]]\ntype = \"spot\"\ncutoff = 120.0\n").contains("cutoff"));
    assert!(
        error("[[light]]\ntype = \"directional\"\nto_light = [0.0, 0.0, 0.0]\n")
            .contains("zero vector")
    );
    assert!(error("[camera]\neye = [0.0, 0.0, 0.0]\n").contains("same point"));
    assert!(error("[camera]\nnear = 2.0\nfar = 1.0\n").contains("far"));
    assert!(error("[lighting]\nshading = \"toon\"\n").contains("unknown variant"));
    let many = "[[light]]\n".repeat(MAX_LIGHTS + 1);
    assert!(error(&many).contains("at most 16 lights"));
}

#[test]
fn obj_paths_resolve_against_the_scene_folder() {
    let dir = std::env::temp_dir().join(format!("shadelab-scene-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("meshes")).unwrap();
    std::fs::write(
        dir.join("meshes/tri.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    )
    .unwrap();
    let s = Scene::parse(
        &dir.join("s.toml"),
        "[[object]]\nmesh = \"meshes/tri.obj\"\n",
    )
    .unwrap();
    assert_eq!(
        s.objects[0].mesh,
        MeshSource::File {
            path: dir.join("meshes/tri.obj"),
            format: MeshFormat::Obj,
            part: None,
        }
    );
    assert_eq!(s.objects[0].cull, Cull::Auto);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn colors_take_every_syntax() {
    let s = parse(
        "[output]\nbackground = \"#ff8000\"\n\
         [lighting]\nglobal_ambient = { hsl = [0.0, 0.0, 0.5] }\n\
         [[light]]\ndiffuse = { hsv = [120.0, 1.0, 1.0] }\nspecular = [2.0, 2.0, 2.0]\n\
         [[object]]\nmaterial = { diffuse = { cmyk = [0.0, 1.0, 1.0, 0.5] }, ambient = [0.1, 0.2, 0.3] }\n",
    )
    .unwrap();
    assert!((s.output.background - DVec3::new(1.0, 128.0 / 255.0, 0.0)).length() < 1e-12);
    assert!((s.lighting.global_ambient - DVec3::splat(0.5)).length() < 1e-12);
    assert!((s.lights[0].diffuse - DVec3::Y).length() < 1e-12);
    assert_eq!(
        s.lights[0].specular,
        DVec3::splat(2.0),
        "light colours may exceed 1"
    );
    assert!((s.objects[0].material.diffuse - DVec3::new(0.5, 0.0, 0.0)).length() < 1e-12);
}

#[test]
fn bad_colors_are_rejected_at_their_place() {
    for (text, place, why) in [
        (
            "[output]\nbackground = [1.5, 0.0, 0.0]\n",
            "2:14",
            "must be in 0..1",
        ),
        (
            "[output]\nbackground = [1.0, 0.0]\n",
            "2:14",
            "3 components",
        ),
        (
            "[output]\nbackground = [1.0, 0.0, 0.0, 0.0]\n",
            "2:14",
            "3 components",
        ),
        ("[output]\nbackground = \"#ff80\"\n", "2:14", "#rrggbb"),
        (
            "[[light]]\ndiffuse = [-1.0, 0.0, 0.0]\n",
            "2:11",
            "in 0..1e6",
        ),
        (
            "[[light]]\ndiffuse = [1e7, 0.0, 0.0]\n",
            "2:11",
            "in 0..1e6",
        ),
        (
            "[[light]]\ndiffuse = { hsv = [400.0, 1.0, 1.0] }\n",
            "2:11",
            "hue must be in 0..360",
        ),
        (
            "[[light]]\ndiffuse = { hsl = [10.0, 2.0, 0.5] }\n",
            "2:11",
            "saturation and lightness must be in 0..1",
        ),
        (
            "[[object]]\nmaterial = { diffuse = { cmyk = [0.0, 0.0, 0.0] } }\n",
            "2:24",
            "cmyk takes 4 components",
        ),
        (
            "[[object]]\nmaterial = { diffuse = { lab = [0.0, 0.0, 0.0] } }\n",
            "2:24",
            "unknown colour model `lab`",
        ),
        (
            "[[object]]\nmaterial = { specular = 0.5 }\n",
            "2:25",
            "a colour",
        ),
    ] {
        let e = error(text);
        assert!(
            e.starts_with(&format!("scenes/test.toml:{place}:")),
            "{text:?}: {e}"
        );
        assert!(e.contains(why), "{text:?}: {e}");
    }
}

#[test]
fn output_formats_parse() {
    let s =
        parse("[output]\nformat = \"rgb565\"\ndither = true\ncolor_space = \"srgb\"\n").unwrap();
    assert_eq!(s.output.format, OutputFormat::Rgb565);
    assert!(s.output.dither);
    assert_eq!(s.output.color_space, ColorSpace::Srgb);
    assert!(error("[output]\nformat = \"rgb332\"\n").contains("unknown variant `rgb332`"));
}

#[test]
fn extreme_transforms_are_rejected_rather_than_reaching_a_pixel() {
    assert!(error("[[object]]\nscale = [1e300, 1e300, 1e300]\n").contains("matrices overflow"));
    assert!(error("[[light]]\nposition = [1e39, 0.0, 0.0]\n").contains("units from the eye"));
    // The lens, not the object, is named when the projection overflows.
    assert!(error("[camera]\nfov_y = 1e-40\n[[object]]\n")
        .starts_with("scenes/test.toml:2:9: the camera's projection overflows"));
    assert!(
        error("[camera]\nprojection = \"orthographic\"\nheight = 1e-40\n[[object]]\n")
            .starts_with("scenes/test.toml:3:10: the camera's projection overflows")
    );
    // Within f32, but its squared distance is not (a sweep found it lit nothing).
    assert!(
        error("[[light]]\nposition = [1e20, 0.0, 0.0]\n").starts_with(
            "scenes/test.toml:1:1: this light: it is 1.00e20 units from the eye, beyond 1e18"
        )
    );
    // Finite in f64 but not in the f32 the GPU receives.
    assert!(error("[[object]]\ntranslate = [1e39, 0.0, 0.0]\n")
        .starts_with("scenes/test.toml:2:13: translate overflows the GPU's 32-bit floats"));
    assert!(error("[[object]]\nscale = [1e-200, 1.0, 1.0]\n").contains("scale"));
    assert!(error("[camera]\neye = [1e308, 1e308, 1e308]\n").starts_with("scenes/test.toml:2:7:"));
    assert!(error("[camera]\neye = [1e200, 0.0, 1e200]\nfar = 1e300\n")
        .starts_with("scenes/test.toml:"));
}

/// `--azimuth` and `--elevation` are absolute, and each keeps the other
/// angle from the scene's eye.
#[test]
fn azimuth_and_elevation_keep_the_angle_not_given() {
    let text = "[camera]\neye = [3.0, 4.0, 0.0]\ntarget = [0.0, 0.0, 0.0]\n";
    let mut scene = parse(text).unwrap();
    let (az, el) = scene.camera.angles();
    assert!(
        (az - 90.0).abs() < 1e-9 && (el - 53.130_102_354).abs() < 1e-6,
        "{az} {el}"
    );
    let mut moved = scene.clone();
    moved.camera.orbit(az, el);
    assert!((moved.camera.eye - scene.camera.eye).length() < 1e-12);
    scene
        .set_view(&View {
            azimuth: Some(0.0),
            ..View::default()
        })
        .unwrap();
    let (az, el) = scene.camera.angles();
    assert!(
        az.abs() < 1e-9 && (el - 53.130_102_354).abs() < 1e-6,
        "{az} {el}"
    );
    assert!((scene.camera.eye - glam::DVec3::new(0.0, 4.0, 3.0)).length() < 1e-9);
    scene
        .set_view(&View {
            elevation: Some(0.0),
            ..View::default()
        })
        .unwrap();
    assert!((scene.camera.eye - glam::DVec3::new(0.0, 0.0, 5.0)).length() < 1e-9);
}

/// A backdrop fills every pixel: it needs an opaque output, and says so at
/// the key.
#[test]
fn a_backdrop_needs_an_opaque_output() {
    let e = error("[output]\nalpha = true\n[environment]\nbackground = true\n");
    assert!(
        e.contains("test.toml:4:14") && e.contains("no transparent pixels"),
        "{e}"
    );
    let s = parse("[environment]\nbackground = true\n").unwrap();
    assert!(s.environment_background);
    let b = s.backdrop().unwrap();
    assert_eq!(b.len(), (s.output.width * s.output.height) as usize);
    assert!(parse("").unwrap().backdrop().is_none());
}
