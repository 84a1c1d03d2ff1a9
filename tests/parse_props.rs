//! Property tests over the scene parser and the OBJ reader: whatever the
//! text, they return a scene or a located input error; they never panic,
//! and what they accept builds within the work budget. Needs no device.

mod common;

use std::path::Path;

use proptest::prelude::*;
use shadelab::{mesh, quality, Error, Scene};

/// Scene text near the valid: a bundled scene with a span replaced by
/// fragments that scenes are made of, extreme numbers among them.
fn mutated_scene() -> impl Strategy<Value = String> {
    let bases: Vec<String> = [
        "scenes/several-lights.toml",
        "scenes/light-spot.toml",
        "scenes/ray-cast.toml",
        "scenes/gouraud-highlight-subdivided.toml",
    ]
    .iter()
    .map(|p| std::fs::read_to_string(p).unwrap())
    .collect();
    let fragment = prop_oneof![
        Just("1e308".to_string()),
        Just("-1e39".to_string()),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("0".to_string()),
        Just("4096".to_string()),
        Just("4294967295".to_string()),
        Just("[".to_string()),
        Just("]".to_string()),
        Just("\"".to_string()),
        Just("\n[[object]]\nsubdivide = 8\nmesh = \"plane\"\nsubdivisions = 4096\n".to_string()),
        Just("\n[[object]]\nsurface = \"ray-cast\"\n".to_string()),
        Just("\n[camera]\nnear = 1e-30\n".to_string()),
        Just("é".to_string()),
        "[ -~]{0,12}",
    ];
    (
        0..bases.len(),
        any::<prop::sample::Index>(),
        0usize..16,
        fragment,
    )
        .prop_map(move |(b, at, len, fragment)| {
            let base = &bases[b];
            let mut start = at.index(base.len() + 1);
            while !base.is_char_boundary(start) {
                start -= 1;
            }
            let mut end = (start + len).min(base.len());
            while !base.is_char_boundary(end) {
                end -= 1;
            }
            format!("{}{fragment}{}", &base[..start], &base[end..])
        })
}

/// Asserts an error is bad input that names the file (and, from the TOML
/// parser or a key, its line and column).
fn assert_located(e: &Error, file: &str) {
    assert!(e.is_input(), "not an input error: {e}");
    let text = e.to_string();
    assert!(text.starts_with(file), "{text}");
    assert!(!text.contains('\n'), "more than one line: {text:?}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn scene_text_parses_or_fails_at_a_place(text in mutated_scene()) {
        match Scene::parse(Path::new("fuzz.toml"), &text) {
            Ok(mut scene) => {
                if let Err(e) = quality::resolve(&mut scene) {
                    assert_located(&e, "fuzz.toml");
                }
                // Built-in meshes only: the budget bounds what building costs.
                if scene.objects.iter().all(|o| mesh::budget::source_triangles(o).is_some()) {
                    if let Err(e) = mesh::build_all(&scene) {
                        assert_located(&e, "fuzz.toml");
                    }
                }
            }
            Err(e) => assert_located(&e, "fuzz.toml"),
        }
    }

    #[test]
    fn obj_text_loads_or_fails_at_its_line(lines in prop::collection::vec(obj_line(), 0..24)) {
        let dir = common::temp_dir("obj-props");
        let text = lines.join("\n");
        std::fs::write(dir.join("m.obj"), &text).unwrap();
        let scene_path = dir.join("s.toml");
        let scene = Scene::parse(&scene_path, "[[object]]\nmesh = \"m.obj\"\n").unwrap();
        if let Err(e) = mesh::build_all(&scene) {
            let file = dir.join("m.obj").display().to_string();
            assert_located(&e, &file);
            let has_place = e.to_string().starts_with(&format!("{file}:"));
            let file_level = ["has no faces", "cannot read OBJ", "not finite"]
                .iter()
                .any(|m| e.to_string().contains(m));
            assert!(has_place || file_level, "{e}");
        }
    }
}

fn obj_line() -> impl Strategy<Value = String> {
    let number = prop_oneof![
        Just("0".to_string()),
        Just("1".to_string()),
        Just("-1".to_string()),
        Just("1e39".to_string()),
        Just("nan".to_string()),
        Just("x".to_string()),
        (-10.0f64..10.0).prop_map(|v| v.to_string()),
    ];
    let index = prop_oneof![
        (1i64..6).prop_map(|i| i.to_string()),
        (-6i64..0).prop_map(|i| i.to_string()),
        Just("0".to_string()),
        Just("-9223372036854775808".to_string()),
        Just("1/1".to_string()),
        Just("1//1".to_string()),
        Just("/1".to_string()),
        Just("1/2/3/4".to_string()),
    ];
    prop_oneof![
        prop::collection::vec(number.clone(), 0..5).prop_map(|n| format!("v {}", n.join(" "))),
        prop::collection::vec(number, 0..4).prop_map(|n| format!("vn {}", n.join(" "))),
        prop::collection::vec(index, 0..5).prop_map(|i| format!("f {} # c", i.join(" "))),
        Just("# comment".to_string()),
        Just("g group\r".to_string()),
        "[ -~]{0,10}",
    ]
}
