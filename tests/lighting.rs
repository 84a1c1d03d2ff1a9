//! Each term of the lighting formula, on the GPU with validation on, checked
//! against values worked out by hand at chosen pixels.
//!
//! The set-up: a 65x65 image, an orthographic camera at (0, 0, 5) looking at
//! the origin with a view 4 units high, and a plane facing +Z through the
//! origin, larger than the view. Pixel (i, j) then sees the world point
//! x = (i + 0.5) * 4/65 - 2, y = 2 - (j + 0.5) * 4/65, z = 0, with N = (0, 0, 1);
//! the centre pixel (32, 32) sees the origin.

mod common;

use common::{assert_rgb, renderer};

const SIZE: u32 = 65;
const C: u32 = 32;
/// Unit conversion to 8 bits may round either way.
const TOL: f64 = 1.0;

fn world_x(i: u32) -> f64 {
    (f64::from(i) + 0.5) * 4.0 / f64::from(SIZE) - 2.0
}

fn scene(lighting: &str, lights: &str, material: &str) -> String {
    format!(
        r#"
[output]
width = {SIZE}
height = {SIZE}
[camera]
projection = "orthographic"
height = 4.0
[lighting]
shading = "phong"
{lighting}
{lights}
[[object]]
mesh = "plane"
rotate = [90.0, 0.0, 0.0]
scale = [3.0, 3.0, 3.0]
material = {material}
"#
    )
}

#[test]
fn emission_plus_global_ambient() {
    let Some(mut r) = renderer() else { return };
    let img = r.render_text(
        "emission.toml",
        &scene(
            "global_ambient = [0.2, 0.4, 0.6]",
            "",
            "{ emission = [0.1, 0.2, 0.3], ambient = [0.5, 0.5, 0.5], diffuse = [0.0, 0.0, 0.0] }",
        ),
    );
    // 0.1 + 0.2 * 0.5 = 0.2, 0.2 + 0.4 * 0.5 = 0.4, 0.3 + 0.6 * 0.5 = 0.6, everywhere.
    for (x, y) in [(C, C), (0, 0), (SIZE - 1, SIZE - 1)] {
        assert_rgb(&img, x, y, [0.2, 0.4, 0.6], TOL);
    }
}

#[test]
fn directional_diffuse_is_lamberts_cosine() {
    let Some(mut r) = renderer() else { return };
    let img = r.render_text(
        "diffuse.toml",
        &scene(
            "global_ambient = [0.0, 0.0, 0.0]",
            "[[light]]\ntype = \"directional\"\nto_light = [0.0, 0.6, 0.8]\nspecular = [0.0, 0.0, 0.0]",
            "{ ambient = [0.0, 0.0, 0.0], diffuse = [0.5, 0.25, 1.0] }",
        ),
    );
    // N.L = 0.8: 0.8 * (0.5, 0.25, 1.0), the same at every pixel.
    for (x, y) in [(C, C), (3, 60)] {
        assert_rgb(&img, x, y, [0.4, 0.2, 0.8], TOL);
    }
}

#[test]
fn point_light_attenuates_with_distance() {
    let Some(mut r) = renderer() else { return };
    let img = r.render_text(
        "attenuation.toml",
        &scene(
            "global_ambient = [0.0, 0.0, 0.0]",
            "[[light]]\ntype = \"point\"\nposition = [0.0, 0.0, 2.0]\nspecular = [0.0, 0.0, 0.0]\nattenuation = [0.5, 0.25, 0.125]",
            "{ ambient = [0.0, 0.0, 0.0], diffuse = [0.9, 0.9, 0.9] }",
        ),
    );
    // Centre: d = 2, att = 1 / (0.5 + 0.25 * 2 + 0.125 * 4) = 1 / 1.5, N.L = 1.
    assert_rgb(&img, C, C, [0.6; 3], TOL);
    // Pixel 52 of the centre row: x, d = hypot(x, 2), N.L = 2 / d.
    let x = world_x(52);
    let d = x.hypot(2.0);
    let value = (1.0 / (0.5 + 0.25 * d + 0.125 * d * d)) * (2.0 / d) * 0.9;
    assert_rgb(&img, 52, C, [value; 3], TOL);
}

#[test]
fn attenuation_never_exceeds_one() {
    let Some(mut r) = renderer() else { return };
    // kc = 0.1 would give att = 1 / (0.1 + 0) = 10 at d = 0 without the min(.., 1).
    let img = r.render_text(
        "att-min.toml",
        &scene(
            "global_ambient = [0.0, 0.0, 0.0]",
            "[[light]]\ntype = \"point\"\nposition = [0.0, 0.0, 0.5]\nspecular = [0.0, 0.0, 0.0]\nattenuation = [0.1, 0.0, 0.0]",
            "{ ambient = [0.0, 0.0, 0.0], diffuse = [0.3, 0.3, 0.3] }",
        ),
    );
    assert_rgb(&img, C, C, [0.3; 3], TOL);
}

#[test]
fn blinn_phong_specular_uses_the_halfway_vector() {
    let Some(mut r) = renderer() else { return };
    let img = r.render_text(
        "blinn.toml",
        &scene(
            "global_ambient = [0.0, 0.0, 0.0]\nmodel = \"blinn-phong\"",
            "[[light]]\ntype = \"directional\"\nto_light = [0.0, 0.6, 0.8]\ndiffuse = [0.0, 0.0, 0.0]\nspecular = [0.5, 0.5, 0.5]",
            "{ ambient = [0.0, 0.0, 0.0], diffuse = [0.0, 0.0, 0.0], specular = [1.0, 1.0, 1.0], shininess = 10.0 }",
        ),
    );
    // Centre: V = (0, 0, 1), H = (0, 0.6, 1.8) / |..|, N.H = 1.8 / sqrt(3.6); (N.H)^2 = 0.9,
    // so (N.H)^10 = 0.9^5 = 0.59049, times 0.5.
    assert_rgb(&img, C, C, [0.5 * 0.59049; 3], TOL);
}

#[test]
fn phong_specular_uses_the_reflection_vector() {
    let Some(mut r) = renderer() else { return };
    let img = r.render_text(
        "phong.toml",
        &scene(
            "global_ambient = [0.0, 0.0, 0.0]\nmodel = \"phong\"",
            "[[light]]\ntype = \"directional\"\nto_light = [0.0, 0.6, 0.8]\ndiffuse = [0.0, 0.0, 0.0]",
            "{ ambient = [0.0, 0.0, 0.0], diffuse = [0.0, 0.0, 0.0], specular = [1.0, 0.5, 0.25], shininess = 10.0 }",
        ),
    );
    // R = 2 (N.L) N - L = (0, -0.6, 0.8); R.V = 0.8; 0.8^10 = 0.1073741824.
    let s = 0.8f64.powi(10);
    assert_rgb(&img, C, C, [s, 0.5 * s, 0.25 * s], TOL);
}

#[test]
fn a_distant_viewer_sees_the_same_highlight_everywhere() {
    let Some(mut r) = renderer() else { return };
    let img = r.render_text(
        "infinite-viewer.toml",
        &scene(
            "global_ambient = [0.0, 0.0, 0.0]\nlocal_viewer = false",
            "[[light]]\ntype = \"directional\"\nto_light = [0.0, 0.6, 0.8]\ndiffuse = [0.0, 0.0, 0.0]\nspecular = [0.5, 0.5, 0.5]",
            "{ ambient = [0.0, 0.0, 0.0], diffuse = [0.0, 0.0, 0.0], specular = [1.0, 1.0, 1.0], shininess = 10.0 }",
        ),
    );
    // V = (0, 0, 1) for every pixel, so each sees the centre's 0.5 * 0.59049.
    for (x, y) in [(C, C), (0, 0), (64, 10), (5, 64)] {
        assert_rgb(&img, x, y, [0.5 * 0.59049; 3], TOL);
    }
}

#[test]
fn spot_light_cone_and_exponent() {
    let Some(mut r) = renderer() else { return };
    let img = r.render_text(
        "spot.toml",
        &scene(
            "global_ambient = [0.0, 0.0, 0.0]",
            "[[light]]\ntype = \"spot\"\nposition = [0.0, 0.0, 2.0]\ndirection = [0.0, 0.0, -1.0]\ncutoff = 30.0\nexponent = 2.0\nspecular = [0.0, 0.0, 0.0]",
            "{ ambient = [0.0, 0.0, 0.0], diffuse = [1.0, 1.0, 1.0] }",
        ),
    );
    // On the axis: spot = 1, N.L = 1.
    assert_rgb(&img, C, C, [1.0; 3], TOL);
    // Ten pixels right: the angle t off the axis has cos t = 2 / hypot(x, 2) (17 degrees,
    // inside the 30 degree cone): spot = cos^2 t, N.L = cos t.
    let cos = 2.0 / world_x(C + 10).hypot(2.0);
    assert_rgb(&img, C + 10, C, [cos.powi(3); 3], TOL);
    // Twenty pixels right the angle is 31.6 degrees: outside the cone, black.
    assert!(world_x(C + 20).atan2(2.0).to_degrees() > 30.0);
    assert_rgb(&img, C + 20, C, [0.0; 3], 0.0);
}

#[test]
fn light_behind_the_surface_leaves_only_its_ambient_term() {
    let Some(mut r) = renderer() else { return };
    let img = r.render_text(
        "behind.toml",
        &scene(
            "global_ambient = [0.0, 0.0, 0.0]",
            "[[light]]\ntype = \"directional\"\nto_light = [0.0, 0.0, -1.0]\nambient = [0.3, 0.3, 0.3]",
            "{ ambient = [0.5, 1.0, 0.0], diffuse = [1.0, 1.0, 1.0], specular = [1.0, 1.0, 1.0], shininess = 0.0 }",
        ),
    );
    // N.L = -1: no diffuse and no specular (even with shininess 0, where x^0 = 1), only
    // ambient_l * ambient_m = (0.15, 0.3, 0).
    assert_rgb(&img, C, C, [0.15, 0.3, 0.0], TOL);
}

#[test]
fn eight_lights_of_mixed_kinds_add_up() {
    let Some(mut r) = renderer() else { return };
    let mut lights = String::new();
    // Each light gives exactly 0.1 at the centre (N.L = 1, att = 1, spot = 1).
    for _ in 0..3 {
        lights += "[[light]]\ntype = \"directional\"\nto_light = [0.0, 0.0, 1.0]\ndiffuse = [0.1, 0.1, 0.1]\nspecular = [0.0, 0.0, 0.0]\n";
    }
    for z in [1.0, 2.0, 3.0] {
        lights += &format!("[[light]]\ntype = \"point\"\nposition = [0.0, 0.0, {z}]\ndiffuse = [0.1, 0.1, 0.1]\nspecular = [0.0, 0.0, 0.0]\n");
    }
    for _ in 0..2 {
        lights += "[[light]]\ntype = \"spot\"\nposition = [0.0, 0.0, 1.0]\ndirection = [0.0, 0.0, -1.0]\ncutoff = 45.0\ndiffuse = [0.1, 0.1, 0.1]\nspecular = [0.0, 0.0, 0.0]\n";
    }
    let img = r.render_text(
        "eight.toml",
        &scene(
            "global_ambient = [0.0, 0.0, 0.0]",
            &lights,
            "{ ambient = [0.0, 0.0, 0.0], diffuse = [1.0, 0.5, 0.25] }",
        ),
    );
    assert_rgb(&img, C, C, [0.8, 0.4, 0.2], TOL);
}

#[test]
fn results_clamp_to_one() {
    let Some(mut r) = renderer() else { return };
    // A light brighter than 1: 4 * 0.5 = 2 clamps to 1; 1 * 0.5 stays 0.5.
    let img = r.render_text(
        "clamp.toml",
        &scene(
            "global_ambient = [0.0, 0.0, 0.0]",
            "[[light]]\ntype = \"directional\"\nto_light = [0.0, 0.0, 1.0]\ndiffuse = [4.0, 1.0, 0.0]\nspecular = [0.0, 0.0, 0.0]",
            "{ ambient = [0.0, 0.0, 0.0], diffuse = [0.5, 0.5, 0.5] }",
        ),
    );
    assert_rgb(&img, C, C, [1.0, 0.5, 0.0], TOL);
}

#[test]
fn every_shading_mode_agrees_on_a_uniformly_lit_plane() {
    let Some(mut r) = renderer() else { return };
    for shading in ["flat", "gouraud", "phong"] {
        let text = scene(
            "global_ambient = [0.0, 0.0, 0.0]\nlocal_viewer = false",
            "[[light]]\ntype = \"directional\"\nto_light = [0.0, 0.6, 0.8]\nspecular = [0.5, 0.5, 0.5]",
            "{ ambient = [0.0, 0.0, 0.0], diffuse = [0.5, 0.25, 0.0], specular = [1.0, 1.0, 1.0], shininess = 10.0 }",
        )
        .replace("shading = \"phong\"", &format!("shading = \"{shading}\""));
        let img = r.render_text("modes.toml", &text);
        let expected = [0.4 + 0.295245, 0.2 + 0.295245, 0.295245];
        for (x, y) in [(C, C), (2, 2), (62, 40)] {
            assert_rgb(&img, x, y, expected, TOL);
        }
    }
}

#[test]
fn background_fills_uncovered_pixels() {
    let Some(mut r) = renderer() else { return };
    let img = r.render_text(
        "bg.toml",
        "[output]\nwidth = 8\nheight = 4\nbackground = [0.0, 0.5, 1.0]\n",
    );
    assert_rgb(&img, 0, 0, [0.0, 0.5, 1.0], TOL);
    assert_rgb(&img, 7, 3, [0.0, 0.5, 1.0], TOL);
}
