//! glTF 2.0 beyond plain float attributes: sparse accessors, quantized
//! attributes (KHR_mesh_quantization), morph targets at their default
//! weights, skins in their rest pose, and scenes without nodes; each file
//! written here, each result checked against positions computed by hand.

mod common;

use std::path::Path;

use base64::Engine as _;
use glam::DVec3;
use shadelab::{mesh, quality, Scene};

/// A buffer of `bin` as a data: URI, for a file's `buffers`.
fn buffer(bin: &[u8]) -> String {
    format!(
        r#"[{{"byteLength":{},"uri":"data:application/octet-stream;base64,{}"}}]"#,
        bin.len(),
        base64::engine::general_purpose::STANDARD.encode(bin)
    )
}

fn f32s(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// A file with one mesh of one triangle primitive whose POSITION is
/// accessor 0; `extra` adds to the top level, the primitive and the mesh,
/// and `json` gives the rest (nodes, accessors, bufferViews, ...).
fn gltf(dir: &Path, name: &str, extra: [&str; 3], json: &str) {
    let [top, primitive, mesh] = extra;
    let text = format!(
        r#"{{"asset":{{"version":"2.0"}}{top},"scene":0,"scenes":[{{"nodes":[0]}}],
        "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}}{primitive}}}]{mesh}}}],{json}}}"#
    );
    std::fs::write(dir.join(name), text).unwrap();
}

/// The positions the scene's one mesh file builds (world space), in order.
fn positions(dir: &Path, file: &str) -> (Vec<DVec3>, Vec<String>) {
    let text = format!("[[object]]\nmesh = \"{file}\"\nweld = false\n");
    let mut scene = Scene::parse(&dir.join("s.toml"), &text).unwrap_or_else(|e| panic!("{e}"));
    quality::resolve(&mut scene).unwrap();
    let meshes = mesh::build_all(&scene).unwrap_or_else(|e| panic!("{e}"));
    let m = &meshes[0];
    let corners = m.indices.iter().map(|&i| m.positions[i as usize]).collect();
    (corners, scene.warnings.clone())
}

fn close(a: &[DVec3], b: &[[f64; 3]], tol: f64) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(p, q)| (*p - DVec3::from(*q)).abs().max_element() <= tol)
}

const TRIANGLE: [f32; 9] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];

#[test]
fn sparse_accessors_substitute_their_elements() {
    let dir = common::temp_dir("gltf-sparse");
    // Base: the triangle; sparse: element 2 becomes (0, 2, 0).
    let mut bin = f32s(&TRIANGLE);
    bin.extend(2u16.to_le_bytes());
    bin.extend([0, 0]);
    bin.extend(f32s(&[0.0, 2.0, 0.0]));
    let json = format!(
        r#""nodes":[{{"mesh":0}}],"accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3",
        "min":[0,0,0],"max":[1,2,0],"sparse":{{"count":1,"indices":{{"bufferView":1,"componentType":5123}},
        "values":{{"bufferView":2}}}}}}],
        "bufferViews":[{{"buffer":0,"byteLength":36}},{{"buffer":0,"byteOffset":36,"byteLength":2}},
        {{"buffer":0,"byteOffset":40,"byteLength":12}}],"buffers":{}"#,
        buffer(&bin)
    );
    gltf(&dir, "sparse.gltf", ["", "", ""], &json);
    let (p, _) = positions(&dir, "sparse.gltf");
    assert!(
        close(
            &p,
            &[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 2.0, 0.0]],
            0.0
        ),
        "{p:?}"
    );

    // No base view: zeros, then the substitutions (all three elements).
    let mut bin: Vec<u8> = [0u16, 1, 2].iter().flat_map(|i| i.to_le_bytes()).collect();
    bin.extend([0, 0]);
    bin.extend(f32s(&[0.0, 0.0, 0.0, 3.0, 0.0, 0.0, 0.0, 3.0, 0.0]));
    let json = format!(
        r#""nodes":[{{"mesh":0}}],"accessors":[{{"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[3,3,0],
        "sparse":{{"count":3,"indices":{{"bufferView":0,"componentType":5123}},"values":{{"bufferView":1}}}}}}],
        "bufferViews":[{{"buffer":0,"byteLength":6}},{{"buffer":0,"byteOffset":8,"byteLength":36}}],"buffers":{}"#,
        buffer(&bin)
    );
    gltf(&dir, "zeros.gltf", ["", "", ""], &json);
    let (p, _) = positions(&dir, "zeros.gltf");
    assert!(
        close(
            &p,
            &[[0.0, 0.0, 0.0], [3.0, 0.0, 0.0], [0.0, 3.0, 0.0]],
            0.0
        ),
        "{p:?}"
    );

    // More substitutions than elements, or values past their view: refused by name.
    for (count, values_length, expected) in [
        (4, 48, "sparse.count is 4"),
        (3, 24, "sparse.values ends at byte 36"),
    ] {
        let json = format!(
            r#""nodes":[{{"mesh":0}}],"accessors":[{{"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[3,3,0],
            "sparse":{{"count":{count},"indices":{{"bufferView":0,"componentType":5123}},"values":{{"bufferView":1}}}}}}],
            "bufferViews":[{{"buffer":0,"byteLength":8}},{{"buffer":0,"byteOffset":8,"byteLength":{values_length}}}],"buffers":{}"#,
            buffer(&[0u8; 8 + 48])
        );
        gltf(&dir, "bad.gltf", ["", "", ""], &json);
        let mut scene =
            Scene::parse(&dir.join("s.toml"), "[[object]]\nmesh = \"bad.gltf\"\n").unwrap();
        let e = quality::resolve(&mut scene)
            .and_then(|_| mesh::build_all(&scene).map(|_| ()))
            .unwrap_err()
            .to_string();
        assert!(e.contains("bad.gltf") && e.contains(expected), "{e}");
    }
}

#[test]
fn quantized_positions_are_read_with_khr_mesh_quantization() {
    let dir = common::temp_dir("gltf-quantized");
    // Normalized shorts, each element padded to 8 bytes: 32767 is 1,
    // -32767 is -1. Bytes, unnormalized: as they are.
    let shorts: Vec<u8> = [0i16, 0, 0, 0, 32767, 0, 0, 0, 0, -32767, 0, 0]
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    let json = format!(
        r#""nodes":[{{"mesh":0}}],"accessors":[{{"bufferView":0,"componentType":5122,"normalized":true,"count":3,"type":"VEC3",
        "min":[-1,0,0],"max":[0,1,0]}}],"bufferViews":[{{"buffer":0,"byteLength":24,"byteStride":8}}],"buffers":{}"#,
        buffer(&shorts)
    );
    let quantized = r#","extensionsUsed":["KHR_mesh_quantization"],"extensionsRequired":["KHR_mesh_quantization"]"#;
    gltf(&dir, "q.gltf", [quantized, "", ""], &json);
    let (p, _) = positions(&dir, "q.gltf");
    assert!(
        close(
            &p,
            &[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]],
            1e-12
        ),
        "{p:?}"
    );
    let bytes = [0u8, 0, 0, 0, 4, 0, 0, 0, 0, 4, 0, 0];
    let json = format!(
        r#""nodes":[{{"mesh":0}}],"accessors":[{{"bufferView":0,"componentType":5121,"count":3,"type":"VEC3",
        "min":[0,0,0],"max":[4,4,0]}}],"bufferViews":[{{"buffer":0,"byteLength":12,"byteStride":4}}],"buffers":{}"#,
        buffer(&bytes)
    );
    gltf(&dir, "b.gltf", [quantized, "", ""], &json);
    let (p, _) = positions(&dir, "b.gltf");
    assert!(
        close(
            &p,
            &[[0.0, 0.0, 0.0], [4.0, 0.0, 0.0], [0.0, 4.0, 0.0]],
            0.0
        ),
        "{p:?}"
    );
}

#[test]
fn morph_targets_apply_at_their_default_weights() {
    let dir = common::temp_dir("gltf-morph");
    // Target 0 moves every vertex by (0, 0, 2), target 1 by (4, 0, 0): at
    // weights 0.5 and 0.25, by (1, 0, 1).
    let mut bin = f32s(&TRIANGLE);
    bin.extend(f32s(&[0.0, 0.0, 2.0].repeat(3)));
    bin.extend(f32s(&[4.0, 0.0, 0.0].repeat(3)));
    let accessor = |view: usize| {
        format!(
            r#"{{"bufferView":{view},"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[4,1,2]}}"#
        )
    };
    let json = format!(
        r#""nodes":[{{"mesh":0}}],"accessors":[{},{},{}],
        "bufferViews":[{{"buffer":0,"byteLength":36}},{{"buffer":0,"byteOffset":36,"byteLength":36}},{{"buffer":0,"byteOffset":72,"byteLength":36}}],
        "buffers":{}"#,
        accessor(0),
        accessor(1),
        accessor(2),
        buffer(&bin)
    );
    let targets = r#","targets":[{"POSITION":1},{"POSITION":2}]"#;
    gltf(
        &dir,
        "m.gltf",
        ["", targets, r#","weights":[0.5,0.25]"#],
        &json,
    );
    let (p, _) = positions(&dir, "m.gltf");
    assert!(
        close(
            &p,
            &[[1.0, 0.0, 1.0], [2.0, 0.0, 1.0], [1.0, 1.0, 1.0]],
            1e-12
        ),
        "{p:?}"
    );
}

#[test]
fn skins_are_drawn_in_their_rest_pose_and_said_to_be() {
    let dir = common::temp_dir("gltf-skin");
    // The mesh node's own translation (10, 0, 0) is ignored, as glTF says
    // of skinned meshes; each vertex follows its joint: joint 0 at (1, 0,
    // 0) with an inverse bind matrix of (0, 0, -1), so (1, 0, -1) in all;
    // the third vertex half joint 0, half joint 1 (at (0, 4, 0), identity
    // bind): (0.5, 2, -0.5) more.
    let mut bin = f32s(&TRIANGLE);
    bin.extend([0u8, 0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0]);
    bin.extend(f32s(&[
        1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.5, 0.5, 0.0, 0.0,
    ]));
    let mut ibm = glam::Mat4::from_translation(glam::Vec3::new(0.0, 0.0, -1.0))
        .to_cols_array()
        .to_vec();
    ibm.extend(glam::Mat4::IDENTITY.to_cols_array());
    bin.extend(f32s(&ibm));
    let json = format!(
        r#""nodes":[{{"mesh":0,"skin":0,"translation":[10,0,0]}},{{"translation":[1,0,0]}},{{"translation":[0,4,0]}}],
        "skins":[{{"joints":[1,2],"inverseBindMatrices":3}}],
        "accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}},
        {{"bufferView":1,"componentType":5121,"count":3,"type":"VEC4"}},
        {{"bufferView":2,"componentType":5126,"count":3,"type":"VEC4"}},
        {{"bufferView":3,"componentType":5126,"count":2,"type":"MAT4"}}],
        "bufferViews":[{{"buffer":0,"byteLength":36}},{{"buffer":0,"byteOffset":36,"byteLength":12}},
        {{"buffer":0,"byteOffset":48,"byteLength":48}},{{"buffer":0,"byteOffset":96,"byteLength":128}}],"buffers":{}"#,
        buffer(&bin)
    );
    let text = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0,1,2]}}],
        "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0,"JOINTS_0":1,"WEIGHTS_0":2}}}}]}}],{json}}}"#
    );
    std::fs::write(dir.join("skin.gltf"), text).unwrap();
    let (p, warnings) = positions(&dir, "skin.gltf");
    let expected = [[1.0, 0.0, -1.0], [2.0, 0.0, -1.0], [0.5, 3.0, -0.5]];
    assert!(close(&p, &expected, 1e-12), "{p:?}");
    assert!(
        warnings
            .iter()
            .any(|w| w.contains("skin(s) drawn in their rest pose")),
        "{warnings:?}"
    );
}

#[test]
fn a_scene_without_nodes_is_empty_not_malformed() {
    let dir = common::temp_dir("gltf-no-nodes");
    let bin = f32s(&TRIANGLE);
    let rest = format!(
        r#""meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}}}}]}}],"nodes":[{{"mesh":0}}],
        "accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}}],
        "bufferViews":[{{"buffer":0,"byteLength":36}}],"buffers":{}"#,
        buffer(&bin)
    );
    // The default scene has no nodes: nothing to draw, said so.
    let text = format!(r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{}}],{rest}}}"#);
    std::fs::write(dir.join("empty.gltf"), text).unwrap();
    let mut scene =
        Scene::parse(&dir.join("s.toml"), "[[object]]\nmesh = \"empty.gltf\"\n").unwrap();
    let e = quality::resolve(&mut scene)
        .and_then(|_| mesh::build_all(&scene).map(|_| ()))
        .unwrap_err()
        .to_string();
    assert!(e.contains("no triangles in its scene"), "{e}");
    // A second scene with the node, chosen: drawn.
    let text = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":1,"scenes":[{{}},{{"nodes":[0]}}],{rest}}}"#
    );
    std::fs::write(dir.join("second.gltf"), text).unwrap();
    let (p, _) = positions(&dir, "second.gltf");
    assert!(
        close(
            &p,
            &[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            0.0
        ),
        "{p:?}"
    );
}
