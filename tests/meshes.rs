//! Mesh files a user brings: one sphere written here as OBJ, PLY (ASCII and
//! both binary byte orders), STL (ASCII and binary) and glTF (embedded and
//! external buffers, binary .glb) builds the same triangles and renders the
//! same pixels; files carry their own materials (OBJ `usemtl` groups, glTF
//! primitives); bad files are located.

mod common;
#[path = "meshes/readers.rs"]
mod readers;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use glam::{DVec3, Vec3};
use shadelab::{mesh, quality, Scene};

/// A UV sphere of radius 1: f32 positions and counter-clockwise triangles.
fn sphere(segments: u32, stacks: u32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let mut p = vec![Vec3::Y];
    for s in 1..stacks {
        let theta = std::f32::consts::PI * s as f32 / stacks as f32;
        for k in 0..segments {
            let phi = std::f32::consts::TAU * k as f32 / segments as f32;
            p.push(Vec3::new(
                theta.sin() * phi.cos(),
                theta.cos(),
                -theta.sin() * phi.sin(),
            ));
        }
    }
    p.push(-Vec3::Y);
    let ring = |s: u32, k: u32| 1 + (s - 1) * segments + k % segments;
    let bottom = p.len() as u32 - 1;
    let mut t = Vec::new();
    for k in 0..segments {
        t.push([0, ring(1, k), ring(1, k + 1)]);
        for s in 1..stacks - 1 {
            let (a, b, c, d) = (
                ring(s, k),
                ring(s + 1, k),
                ring(s + 1, k + 1),
                ring(s, k + 1),
            );
            t.push([a, b, c]);
            t.push([a, c, d]);
        }
        t.push([ring(stacks - 1, k), bottom, ring(stacks - 1, k + 1)]);
    }
    (p, t)
}

fn obj(p: &[Vec3], t: &[[u32; 3]]) -> String {
    let mut s = String::new();
    for v in p {
        writeln!(s, "v {} {} {}", v.x, v.y, v.z).unwrap();
    }
    for f in t {
        writeln!(s, "f {} {} {}", f[0] + 1, f[1] + 1, f[2] + 1).unwrap();
    }
    s
}

fn ply_header(format: &str, p: &[Vec3], t: &[[u32; 3]]) -> String {
    format!(
        "ply\nformat {format} 1.0\ncomment written by shadelab's tests\nelement vertex {}\n\
         property float x\nproperty float y\nproperty float z\nelement face {}\n\
         property list uchar int vertex_indices\nend_header\n",
        p.len(),
        t.len()
    )
}

fn ply_ascii(p: &[Vec3], t: &[[u32; 3]]) -> Vec<u8> {
    let mut s = ply_header("ascii", p, t);
    for v in p {
        writeln!(s, "{} {} {}", v.x, v.y, v.z).unwrap();
    }
    for f in t {
        writeln!(s, "3 {} {} {}", f[0], f[1], f[2]).unwrap();
    }
    s.into_bytes()
}

fn ply_binary(p: &[Vec3], t: &[[u32; 3]], big_endian: bool) -> Vec<u8> {
    let format = if big_endian {
        "binary_big_endian"
    } else {
        "binary_little_endian"
    };
    let mut b = ply_header(format, p, t).into_bytes();
    let f32b = |v: f32| {
        if big_endian {
            v.to_be_bytes()
        } else {
            v.to_le_bytes()
        }
    };
    let i32b = |v: i32| {
        if big_endian {
            v.to_be_bytes()
        } else {
            v.to_le_bytes()
        }
    };
    for v in p {
        for c in [v.x, v.y, v.z] {
            b.extend(f32b(c));
        }
    }
    for f in t {
        b.push(3);
        for i in f {
            b.extend(i32b(*i as i32));
        }
    }
    b
}

fn stl_ascii(p: &[Vec3], t: &[[u32; 3]]) -> String {
    let mut s = "solid sphere\n".to_string();
    for f in t {
        s += "  facet normal 0 0 0\n    outer loop\n";
        for &i in f {
            let v = p[i as usize];
            writeln!(s, "      vertex {} {} {}", v.x, v.y, v.z).unwrap();
        }
        s += "    endloop\n  endfacet\n";
    }
    s + "endsolid sphere\n"
}

fn stl_binary(p: &[Vec3], t: &[[u32; 3]]) -> Vec<u8> {
    // The header may start with "solid" too, as some exporters write it.
    let mut b = b"solid but binary".to_vec();
    b.resize(80, b' ');
    b.extend((t.len() as u32).to_le_bytes());
    for f in t {
        b.extend([0u8; 12]);
        for &i in f {
            for c in p[i as usize].to_array() {
                b.extend(c.to_le_bytes());
            }
        }
        b.extend([0u8; 2]);
    }
    b
}

/// The sphere as a glTF buffer (positions, then u32 indices) and the JSON
/// that describes it; `uri` is the buffer's, `None` for a .glb's own chunk.
/// Its one node moves it by `translate` and scales it by 2.
fn gltf_json(p: &[Vec3], t: &[[u32; 3]], uri: Option<&str>, translate: Vec3) -> (String, Vec<u8>) {
    let mut bin = Vec::new();
    for v in p {
        for c in v.to_array() {
            bin.extend(c.to_le_bytes());
        }
    }
    let positions = bin.len();
    for f in t {
        for i in f {
            bin.extend(i.to_le_bytes());
        }
    }
    let uri = uri.map_or(String::new(), |u| format!(r#""uri":"{u}","#));
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],
"nodes":[{{"mesh":0,"translation":[{},{},{}],"scale":[2,2,2]}}],
"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"indices":1}}]}}],
"buffers":[{{{uri}"byteLength":{}}}],
"bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":{positions}}},{{"buffer":0,"byteOffset":{positions},"byteLength":{}}}],
"accessors":[{{"bufferView":0,"componentType":5126,"count":{},"type":"VEC3","min":[-1,-1,-1],"max":[1,1,1]}},
{{"bufferView":1,"componentType":5125,"count":{},"type":"SCALAR"}}]}}"#,
        translate.x,
        translate.y,
        translate.z,
        bin.len(),
        bin.len() - positions,
        p.len(),
        t.len() * 3
    );
    (json, bin)
}

fn glb(json: &str, bin: &[u8]) -> Vec<u8> {
    let pad = |mut v: Vec<u8>, with: u8| {
        while !v.len().is_multiple_of(4) {
            v.push(with);
        }
        v
    };
    let json = pad(json.as_bytes().to_vec(), b' ');
    let bin = pad(bin.to_vec(), 0);
    let mut b = b"glTF".to_vec();
    b.extend(2u32.to_le_bytes());
    b.extend(((12 + 8 + json.len() + 8 + bin.len()) as u32).to_le_bytes());
    b.extend((json.len() as u32).to_le_bytes());
    b.extend(b"JSON");
    b.extend(&json);
    b.extend((bin.len() as u32).to_le_bytes());
    b.extend(b"BIN\0");
    b.extend(&bin);
    b
}

fn base64(bytes: &[u8]) -> String {
    const A: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::new();
    for c in bytes.chunks(3) {
        let n = (u32::from(c[0]) << 16)
            | (u32::from(*c.get(1).unwrap_or(&0)) << 8)
            | u32::from(*c.get(2).unwrap_or(&0));
        for k in 0..4 {
            if k <= c.len() {
                s.push(A[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

/// The sphere in every format, in `dir`: (file name, scene `translate`
/// that puts it where the others are: the glTF node moves and scales it).
fn write_all(dir: &Path) -> Vec<(String, &'static str)> {
    let (p, t) = sphere(24, 12);
    let write = |name: &str, bytes: &[u8]| std::fs::write(dir.join(name), bytes).unwrap();
    write("sphere.obj", obj(&p, &t).as_bytes());
    write("sphere-ascii.ply", &ply_ascii(&p, &t));
    write("sphere-le.ply", &ply_binary(&p, &t, false));
    write("sphere-be.ply", &ply_binary(&p, &t, true));
    write("sphere-ascii.stl", stl_ascii(&p, &t).as_bytes());
    write("sphere-binary.stl", &stl_binary(&p, &t));
    let moved = Vec3::new(0.0, 0.5, 0.0);
    let (json, bin) = gltf_json(&p, &t, Some("sphere.bin"), moved);
    write("sphere.gltf", json.as_bytes());
    write("sphere.bin", &bin);
    let uri = format!("data:application/octet-stream;base64,{}", base64(&bin));
    let (json, _) = gltf_json(&p, &t, Some(&uri), moved);
    write("sphere-embedded.gltf", json.as_bytes());
    let (json, bin) = gltf_json(&p, &t, None, moved);
    write("sphere.glb", &glb(&json, &bin));
    let plain = "translate = [0, 0.5, 0]\nscale = [2, 2, 2]";
    let gltf = "";
    [
        ("sphere.obj", plain),
        ("sphere-ascii.ply", plain),
        ("sphere-le.ply", plain),
        ("sphere-be.ply", plain),
        ("sphere-ascii.stl", plain),
        ("sphere-binary.stl", plain),
        ("sphere.gltf", gltf),
        ("sphere-embedded.gltf", gltf),
        ("sphere.glb", gltf),
    ]
    .map(|(n, t)| (n.to_string(), t))
    .to_vec()
}

fn scene_for(dir: &Path, file: &str, place: &str) -> Scene {
    let text = format!(
        "[output]\nwidth = 96\nheight = 96\n[camera]\neye = [0, 0.5, 6]\ntarget = [0, 0.5, 0]\n\
         [[light]]\ntype = \"point\"\nposition = [3, 4, 5]\n\
         [[object]]\nmesh = \"{file}\"\nmaterial = \"gold\"\nshading = \"phong\"\n{place}\n"
    );
    let mut scene = Scene::parse(&dir.join("scene.toml"), &text).unwrap_or_else(|e| panic!("{e}"));
    quality::resolve(&mut scene).unwrap_or_else(|e| panic!("{e}"));
    scene
}

/// The world-space corners of every triangle with their normals, in order:
/// what the renderer draws, whatever the vertex numbering.
fn world_triangles(scene: &Scene) -> Vec<[(DVec3, DVec3); 3]> {
    let o = &scene.objects[0];
    let m = mesh::build(o).unwrap_or_else(|e| panic!("{e}"));
    let n = o.transform.inverse().transpose();
    m.triangles()
        .map(|t| {
            t.map(|i| {
                (
                    o.transform.transform_point3(m.positions[i]),
                    n.transform_vector3(m.normals[i]).normalize(),
                )
            })
        })
        .collect()
}

#[test]
fn one_sphere_in_every_format_builds_the_same_triangles() {
    let dir = common::temp_dir("formats");
    let files = write_all(&dir);
    let reference = world_triangles(&scene_for(&dir, &files[0].0, files[0].1));
    assert_eq!(reference.len(), 24 * 2 * 11);
    for (file, place) in &files[1..] {
        let got = world_triangles(&scene_for(&dir, file, place));
        assert_eq!(got.len(), reference.len(), "{file}");
        let worst = got
            .iter()
            .zip(&reference)
            .flat_map(|(a, b)| a.iter().zip(b))
            .map(|((pa, na), (pb, nb))| pa.distance(*pb).max(na.distance(*nb)))
            .fold(0.0, f64::max);
        // The glTF node's transform is applied in f64 at load, the scene's
        // at draw: the same to rounding.
        assert!(worst < 1e-9, "{file}: corners differ by {worst}");
    }
}

#[test]
fn one_sphere_in_every_format_renders_the_same_pixels() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    let dir = common::temp_dir("formats-render");
    let files = write_all(&dir);
    let reference = r.render_scene(&scene_for(&dir, &files[0].0, files[0].1));
    let covered = reference.rgba.chunks_exact(4).filter(|p| p[0] > 12).count();
    assert!(covered > 1000, "the sphere covers {covered} pixels");
    for (file, place) in &files[1..] {
        let image = r.render_scene(&scene_for(&dir, file, place));
        let differ = image
            .rgba
            .chunks_exact(4)
            .zip(reference.rgba.chunks_exact(4))
            .filter(|(a, b)| a != b)
            .count();
        assert_eq!(differ, 0, "{file}: {differ} pixels differ from the OBJ's");
    }
    assert!(r.finish().is_empty());
}

fn write(dir: &Path, name: &str, bytes: impl AsRef<[u8]>) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

/// Each format's errors name the file and the line (text) or byte (binary).
#[test]
fn bad_files_in_every_format_are_located() {
    let dir = common::temp_dir("bad-formats");
    let (p, t) = sphere(8, 4);
    let mut ply = String::from_utf8(ply_ascii(&p, &t)).unwrap();
    ply = ply.replacen("3 0 1 2", "3 0 1 99", 1);
    let mut ply_short = ply_binary(&p, &t, false);
    ply_short.truncate(ply_short.len() - 7);
    let mut stl_short = stl_binary(&p, &t);
    stl_short.truncate(stl_short.len() - 10);
    let stl_word = stl_ascii(&p, &t).replacen("vertex 0 1 0", "vertex 0 x 0", 1);
    let stl_end = stl_ascii(&p, &t).replace("endsolid sphere\n", "");
    let end_line = stl_end.lines().count() + 1;
    let mut gltf_bad = gltf_json(&p, &t, Some("none.bin"), Vec3::ZERO).0;
    gltf_bad = gltf_bad.replacen("\"scene\":0,", "\"scene\":0,,", 1);
    let gltf_missing = gltf_json(&p, &t, Some("none.bin"), Vec3::ZERO).0;
    let header_lines = ply.lines().take_while(|l| *l != "end_header").count() + 1;
    let face_line = header_lines + p.len() + 1;
    for (name, bytes, expected) in [
        (
            "index.ply",
            ply.into_bytes(),
            format!(
                "index.ply:{face_line}:1: face vertex index 99 is out of range: {} vertices",
                p.len()
            ),
        ),
        ("short.ply", ply_short, "short.ply: byte ".to_string()),
        ("short.stl", stl_short, "short.stl: byte ".to_string()),
        (
            "word.stl",
            stl_word.into_bytes(),
            "word.stl:4:16: vertex: \"x\" is not a number".to_string(),
        ),
        (
            "end.stl",
            stl_end.into_bytes(),
            format!("end.stl:{end_line}:1: the file ends before \"endsolid\""),
        ),
        (
            "syntax.gltf",
            gltf_bad.into_bytes(),
            "syntax.gltf:1:".to_string(),
        ),
        (
            "accessor.gltf",
            br#"{"asset":{"version":"2.0"},"meshes":[{"primitives":[{"attributes":{"POSITION":7}}]}]}"#
                .to_vec(),
            "accessor.gltf: invalid glTF: meshes[0].primitives[0].attributes.POSITION names 7, but there are 0"
                .to_string(),
        ),
        (
            "missing.gltf",
            gltf_missing.into_bytes(),
            "missing.gltf: glTF buffer ".to_string(),
        ),
    ] {
        write(&dir, name, &bytes);
        let text = format!("[[object]]\nmesh = \"{name}\"\n");
        let scene = Scene::parse(&dir.join("s.toml"), &text).unwrap();
        let e = mesh::build_all(&scene).unwrap_err();
        assert!(e.is_input(), "{e}");
        let message = e.to_string();
        let file = dir.join(name).display().to_string();
        let located = message
            .strip_prefix(&file)
            .map(|rest| format!("{name}{rest}"));
        assert!(
            located
                .as_ref()
                .is_some_and(|m| m.starts_with(&expected) && !m.contains('\n')),
            "{name}: {message}, expected {expected}"
        );
    }
}

/// An OBJ whose faces name two materials of its MTL file becomes two
/// objects, each with its material; keys shadelab does not read are one
/// warning; an object naming a material of its own keeps it for every face.
#[test]
fn obj_usemtl_groups_take_their_mtl_materials() {
    let dir = common::temp_dir("usemtl");
    write(
        &dir,
        "two.mtl",
        "newmtl red\nKa 0.1 0 0\nKd 0.8 0 0\nKs 0.5 0.5 0.5\nNs 40\nillum 2\nmap_Kd red.png\n\
         newmtl blue\nKd 0 0 0.8\nKe 0 0 0.2\nd 1\n",
    );
    let quad = "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nv 3 -1 0\nv 3 1 0\n";
    write(
        &dir,
        "two.obj",
        format!("mtllib two.mtl\n{quad}usemtl red\nf 1 2 3 4\nusemtl blue\nf 2 5 6\nf 2 6 3\n"),
    );
    let text = "[[light]]\n[[object]]\nmesh = \"two.obj\"\n";
    let mut scene = Scene::parse(&dir.join("s.toml"), text).unwrap();
    quality::resolve(&mut scene).unwrap();
    assert_eq!(scene.objects.len(), 2);
    let red = &scene.objects[0].material;
    assert!((red.diffuse - DVec3::new(0.8, 0.0, 0.0)).length() < 1e-7);
    assert_eq!(red.shininess, 40.0);
    let blue = &scene.objects[1].material;
    assert!((blue.emission - DVec3::new(0.0, 0.0, 0.2)).length() < 1e-7);
    let meshes = mesh::build_all(&scene).unwrap();
    assert_eq!(meshes[0].triangle_count(), 2);
    assert_eq!(meshes[1].triangle_count(), 2);
    // The red quad's vertices only: x <= 1.
    assert!(meshes[0].positions.iter().all(|p| p.x <= 1.0));
    // Its map_Kd names a file that is not there: drawn untextured, said.
    assert_eq!(scene.warnings.len(), 1, "{:?}", scene.warnings);
    assert!(
        scene.warnings[0].starts_with(&format!(
            "{}: material \"red\": ",
            dir.join("two.obj").display()
        )) && scene.warnings[0].contains("red.png")
            && scene.warnings[0].ends_with("; drawn without its texture"),
        "{:?}",
        scene.warnings
    );

    let text = "[[object]]\nmesh = \"two.obj\"\nmaterial = \"jade\"\n";
    let mut scene = Scene::parse(&dir.join("s.toml"), text).unwrap();
    quality::resolve(&mut scene).unwrap();
    assert_eq!(scene.objects.len(), 1);
    assert_eq!(mesh::build_all(&scene).unwrap()[0].triangle_count(), 4);
}

/// Faces before any `usemtl`, and a `usemtl` the library lacks, take the
/// default material, with a warning naming what was missing.
#[test]
fn obj_missing_materials_are_the_default_with_a_warning() {
    let dir = common::temp_dir("usemtl-missing");
    write(&dir, "one.mtl", "newmtl green\nKd 0 0.8 0\n");
    let tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
    write(
        &dir,
        "m.obj",
        format!("mtllib one.mtl\nmtllib gone.mtl\n{tri}f 1 2 3\nusemtl green\nf 1 2 3\nusemtl nowhere\nf 1 2 3\n"),
    );
    let mut scene = Scene::parse(&dir.join("s.toml"), "[[object]]\nmesh = \"m.obj\"\n").unwrap();
    quality::resolve(&mut scene).unwrap();
    assert_eq!(scene.objects.len(), 2);
    assert_eq!(
        scene.objects[0].material,
        shadelab::material::Material::default()
    );
    let meshes = mesh::build_all(&scene).unwrap();
    assert_eq!(
        meshes[0].triangle_count(),
        2,
        "no usemtl, and the unknown one"
    );
    assert_eq!(meshes[1].triangle_count(), 1);
    let warnings = scene.warnings.join("\n");
    assert!(warnings.contains("gone.mtl not found"), "{warnings}");
    assert!(
        warnings.contains("usemtl names no material of its mtllib files, so the default: nowhere"),
        "{warnings}"
    );
}

/// A bad MTL file beside an OBJ is located like any input.
#[test]
fn a_bad_mtl_beside_an_obj_is_located() {
    let dir = common::temp_dir("usemtl-bad");
    write(&dir, "bad.mtl", "newmtl a\nKd 0.5 0.5\n");
    write(
        &dir,
        "m.obj",
        "mtllib bad.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\n",
    );
    let mut scene = Scene::parse(&dir.join("s.toml"), "[[object]]\nmesh = \"m.obj\"\n").unwrap();
    let e = quality::resolve(&mut scene).unwrap_err().to_string();
    assert!(
        e.ends_with("bad.mtl:2:1: Kd takes 3 (or 1) number(s), found 2"),
        "{e}"
    );
}

/// glTF materials map onto the lecture's model by the documented rule, a
/// primitive each; textures are named in a warning.
#[test]
fn gltf_materials_map_by_the_documented_rule() {
    let dir = common::temp_dir("gltf-materials");
    let (p, t) = sphere(8, 4);
    let (json, bin) = gltf_json(&p, &t, Some("m.bin"), Vec3::ZERO);
    let json = json
        .replace(
            r#""indices":1}"#,
            r#""indices":1,"material":0},{"attributes":{"POSITION":0},"indices":1,"material":1},{"attributes":{"POSITION":0},"mode":1}"#,
        )
        .replace(
            r#""buffers""#,
            r#""materials":[{"name":"gold","pbrMetallicRoughness":{"baseColorFactor":[1,0.8,0.2,1],"metallicFactor":1,"roughnessFactor":0.5}},
{"pbrMetallicRoughness":{"baseColorFactor":[0.2,0.4,0.6,1],"metallicFactor":0,"roughnessFactor":1,"baseColorTexture":{"index":0}},"emissiveFactor":[0.1,0,0]}],
"textures":[{"source":0}],"images":[{"uri":"none.png"}],"buffers""#,
        );
    write(&dir, "m.gltf", json);
    write(&dir, "m.bin", bin);
    let mut scene = Scene::parse(&dir.join("s.toml"), "[[object]]\nmesh = \"m.gltf\"\n").unwrap();
    quality::resolve(&mut scene).unwrap();
    assert_eq!(scene.objects.len(), 2);
    let metal = scene.objects[0].material;
    let close = |a: DVec3, b: DVec3| (a - b).length() < 1e-6;
    // Metallic 1, roughness 0.5: the highlight share is 1 - 0.75 x 0.5 =
    // 0.625 of F0 = baseColor; the rest, 0.375 of it, is diffuse.
    assert!(close(metal.diffuse, 0.375 * DVec3::new(1.0, 0.8, 0.2)));
    assert!(close(metal.specular, 0.625 * DVec3::new(1.0, 0.8, 0.2)));
    assert!(close(metal.ambient, DVec3::new(0.3, 0.24, 0.06)));
    // roughness 0.5: a = 0.25, 2 / a^2 - 2 = 30.
    assert!((metal.shininess - 30.0).abs() < 1e-9);
    let plastic = scene.objects[1].material;
    assert!(close(plastic.diffuse, DVec3::new(0.2, 0.4, 0.6)));
    // Roughness 1: a quarter of F0 = 0.04 stays a highlight, of exponent 1
    // (2 / 1 - 2 = 0, raised to the least exponent).
    assert!(close(plastic.specular, DVec3::splat(0.01)));
    assert!(close(plastic.emission, DVec3::new(0.1, 0.0, 0.0)));
    assert_eq!(plastic.shininess, 1.0);
    assert!(
        scene
            .warnings
            .iter()
            .any(|w| w.contains("none.png") && w.ends_with("drawn without its texture")),
        "{:?}",
        scene.warnings
    );
    assert!(
        scene.warnings.iter().any(|w| w
            .ends_with("1 point or line primitive(s) not drawn (they have no surface to light)")),
        "{:?}",
        scene.warnings
    );
    let meshes = mesh::build_all(&scene).unwrap();
    assert_eq!(meshes[0].triangle_count(), t.len());
    assert_eq!(meshes[1].triangle_count(), t.len());

    // Factors outside glTF's 0 to 1 are refused, an infinite one included.
    for (factor, expected) in [
        (
            r#""baseColorFactor":[5,-1,0.5,1]"#,
            "materials[0].pbrMetallicRoughness.baseColorFactor has 5",
        ),
        (
            r#""metallicFactor":7"#,
            "materials[0].pbrMetallicRoughness.metallicFactor has 7",
        ),
        (
            r#""roughnessFactor":-3"#,
            "materials[0].pbrMetallicRoughness.roughnessFactor has -3",
        ),
    ] {
        let bad = json_with_material(&dir, &format!(r#"{{"pbrMetallicRoughness":{{{factor}}}}}"#));
        let e = bad.unwrap_err();
        assert!(e.is_input() && e.to_string().contains(expected), "{e}");
    }
    let e = json_with_material(&dir, r#"{"emissiveFactor":[1e40,0,0]}"#).unwrap_err();
    assert!(
        e.to_string()
            .contains("materials[0].emissiveFactor has inf, outside 0 to 1"),
        "{e}"
    );
}

/// The sphere as glTF with one material, `material` (JSON), resolved.
fn json_with_material(dir: &Path, material: &str) -> shadelab::Result<Scene> {
    let (p, t) = sphere(8, 4);
    let (json, bin) = gltf_json(&p, &t, Some("one.bin"), Vec3::ZERO);
    let json = json
        .replace(r#""indices":1}"#, r#""indices":1,"material":0}"#)
        .replace(
            r#""buffers""#,
            &format!(r#""materials":[{material}],"buffers""#),
        );
    write(dir, "one.gltf", json);
    write(dir, "one.bin", bin);
    let mut scene = Scene::parse(&dir.join("s.toml"), "[[object]]\nmesh = \"one.gltf\"\n")?;
    quality::resolve(&mut scene)?;
    Ok(scene)
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(48))]

    /// Any damage to a file in any format is an input error or a mesh,
    /// never a panic: bytes overwritten, or the file cut short.
    #[test]
    fn damaged_files_never_panic(
        format in 0usize..6,
        at in proptest::prelude::any::<proptest::sample::Index>(),
        byte in proptest::prelude::any::<u8>(),
        cut in proptest::prelude::any::<bool>(),
    ) {
        let (p, t) = sphere(6, 3);
        let (json, bin) = gltf_json(&p, &t, None, Vec3::ZERO);
        let (name, mut bytes) = [
            ("m.ply", ply_ascii(&p, &t)),
            ("m.ply", ply_binary(&p, &t, false)),
            ("m.stl", stl_ascii(&p, &t).into_bytes()),
            ("m.stl", stl_binary(&p, &t)),
            ("m.glb", glb(&json, &bin)),
            ("m.obj", obj(&p, &t).into_bytes()),
        ][format].clone();
        let i = at.index(bytes.len());
        if cut { bytes.truncate(i) } else { bytes[i] = byte }
        let dir = common::temp_dir(&format!("damaged-{format}"));
        write(&dir, name, &bytes);
        let text = format!("[[object]]\nmesh = \"{name}\"\n");
        let mut scene = Scene::parse(&dir.join("s.toml"), &text).unwrap();
        let built = quality::resolve(&mut scene).and_then(|_| mesh::build_all(&scene));
        if let Err(e) = built {
            proptest::prop_assert!(e.is_input(), "{}", e);
        }
    }
}

/// glTF files that once made the gltf crate panic, loop for ever or ask
/// for gigabytes (found by a hostile sweep) are located input errors.
#[test]
fn hostile_gltf_files_are_input_errors() {
    let dir = common::temp_dir("hostile-gltf");
    // One triangle: 36 bytes of positions, then 12 of u32 indices.
    let data = "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAAAAAAAAAABAAAAAgAAAA==";
    let gltf = |nodes: &str, accessors: &str, views: &str, uri: &str| {
        format!(
            r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":{nodes},
"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"indices":1}}]}}],
"accessors":{accessors},"bufferViews":{views},"buffers":[{{"byteLength":48,"uri":"{uri}"}}]}}"#
        )
    };
    let nodes = r#"[{"mesh":0}]"#;
    let accessors = r#"[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]},
{"bufferView":1,"componentType":5125,"count":3,"type":"SCALAR"}]"#;
    let views = r#"[{"buffer":0,"byteOffset":0,"byteLength":36},{"buffer":0,"byteOffset":36,"byteLength":12}]"#;
    for (name, text, expected) in [
        ("good.gltf", gltf(nodes, accessors, views, data), ""),
        (
            "stride.gltf",
            gltf(
                nodes,
                accessors,
                &views.replacen("\"byteLength\":36", "\"byteLength\":36,\"byteStride\":4", 1),
                data,
            ),
            "byteStride 4 is less than its 12-byte element",
        ),
        (
            "float-indices.gltf",
            gltf(nodes, &accessors.replacen("5125", "5126", 1), views, data),
            "indices is accessors[1], of the wrong type",
        ),
        (
            "percent.gltf",
            gltf(nodes, accessors, views, "%FF.bin"),
            "is not percent-encoded UTF-8",
        ),
        (
            "self-child.gltf",
            gltf(r#"[{"mesh":0,"children":[0]}]"#, accessors, views, data),
            "has nodes[0] as a root, but it is a child of nodes[0]",
        ),
        (
            "two-parents.gltf",
            gltf(r#"[{"children":[1,1]},{"mesh":0}]"#, accessors, views, data),
            "nodes[1] is a child of both nodes[0] and nodes[0]",
        ),
        (
            "sparse.gltf",
            gltf(
                nodes,
                r#"[{"componentType":5126,"count":4000000000,"type":"VEC3","min":[0,0,0],"max":[1,1,0]},
{"bufferView":1,"componentType":5125,"count":3,"type":"SCALAR"}]"#,
                views,
                data,
            ),
            "accessors[0].bufferView: Missing data",
        ),
        (
            "dev-zero.gltf",
            gltf(nodes, accessors, views, "/dev/zero"),
            "a glTF buffer must be a regular file",
        ),
    ] {
        write(&dir, name, &text);
        let scene = format!("[[object]]\nmesh = \"{name}\"\n");
        let mut scene = Scene::parse(&dir.join("s.toml"), &scene).unwrap();
        let built = quality::resolve(&mut scene).and_then(|_| mesh::build_all(&scene));
        match (built, expected) {
            (Ok(m), "") => assert_eq!(m[0].triangle_count(), 1),
            (Ok(_), _) => panic!("{name} was read"),
            (Err(e), _) => {
                assert!(e.is_input(), "{name}: {e}");
                assert!(
                    !expected.is_empty() && e.to_string().contains(expected),
                    "{name}: {e}"
                );
            }
        }
    }
}

/// A small file whose nodes place one mesh many times is refused before
/// its triangles are made: 100 nodes of 100,000 triangles (one byte an
/// index) are over the budget of 2^23, and once aborted on allocation.
#[test]
fn gltf_instancing_over_the_budget_is_refused_before_building() {
    let dir = common::temp_dir("gltf-instances");
    let corners = 300_000;
    let mut bin = vec![0u8; 36];
    bin[12..16].copy_from_slice(&1f32.to_le_bytes());
    bin[28..32].copy_from_slice(&1f32.to_le_bytes());
    bin.extend((0..corners).map(|k| (k % 3) as u8));
    write(&dir, "many.bin", &bin);
    let nodes: Vec<String> = (0..100)
        .map(|k| format!(r#"{{"mesh":0,"translation":[{k},0,0]}}"#))
        .collect();
    let roots: Vec<String> = (0..100).map(|k| k.to_string()).collect();
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[{}]}}],"nodes":[{}],
"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"indices":1}}]}}],
"accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}},
{{"bufferView":1,"componentType":5121,"count":{corners},"type":"SCALAR"}}],
"bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":36}},{{"buffer":0,"byteOffset":36,"byteLength":{corners}}}],
"buffers":[{{"byteLength":{},"uri":"many.bin"}}]}}"#,
        roots.join(","),
        nodes.join(","),
        bin.len()
    );
    write(&dir, "many.gltf", json);
    let scene = Scene::parse(&dir.join("s.toml"), "[[object]]\nmesh = \"many.gltf\"\n").unwrap();
    let Err(e) = mesh::build_all(&scene) else {
        panic!("over the budget")
    };
    assert!(e.is_input(), "{e}");
    assert!(e.to_string().contains("many.gltf"), "{e}");
    assert!(
        e.to_string().contains("the scene's nodes place more than"),
        "{e}"
    );
    assert!(e.to_string().contains("triangles, over the budget"), "{e}");
}

/// A primitive's attributes must have POSITION's count (glTF 2.0 requires
/// it): 300 nodes sharing a mesh whose NORMAL had 2,000,000 entries once
/// aborted on a 12 GB allocation. And what every node places is bounded
/// before any is read: 300 nodes of 100,000 vertices (and one triangle).
#[test]
fn gltf_attribute_counts_are_equal_and_bounded_over_instances() {
    let dir = common::temp_dir("gltf-attributes");
    let file = |name: &str, vertices: usize, normals: usize, nodes: usize| {
        let mut bin = vec![0u8; 12 * vertices];
        bin[12..16].copy_from_slice(&1f32.to_le_bytes());
        bin[28..32].copy_from_slice(&1f32.to_le_bytes());
        let indices = bin.len();
        bin.extend([0u8, 1, 2, 0]);
        let normal_at = bin.len();
        for _ in 0..normals {
            bin.extend([0f32, 0.0, 1.0].iter().flat_map(|v| v.to_le_bytes()));
        }
        write(&dir, &format!("{name}.bin"), &bin);
        let nodes: Vec<String> = (0..nodes)
            .map(|k| format!(r#"{{"mesh":0,"translation":[{k},0,0]}}"#))
            .collect();
        let roots: Vec<String> = (0..nodes.len()).map(|k| k.to_string()).collect();
        let json = format!(
            r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[{}]}}],"nodes":[{}],
"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0,"NORMAL":2}},"indices":1}}]}}],
"accessors":[{{"bufferView":0,"componentType":5126,"count":{vertices},"type":"VEC3","min":[0,0,0],"max":[1,1,0]}},
{{"bufferView":1,"componentType":5121,"count":3,"type":"SCALAR"}},
{{"bufferView":2,"componentType":5126,"count":{normals},"type":"VEC3"}}],
"bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":{indices}}},{{"buffer":0,"byteOffset":{indices},"byteLength":3}},
{{"buffer":0,"byteOffset":{normal_at},"byteLength":{}}}],
"buffers":[{{"byteLength":{},"uri":"{name}.bin"}}]}}"#,
            roots.join(","),
            nodes.join(","),
            12 * normals,
            bin.len()
        );
        write(&dir, &format!("{name}.gltf"), json);
        let text = format!("[[object]]\nmesh = \"{name}.gltf\"\n");
        let scene = Scene::parse(&dir.join("s.toml"), &text).unwrap();
        mesh::build_all(&scene)
    };
    let good = file("good", 3, 3, 2).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(good[0].triangle_count(), 2);
    for (name, vertices, normals, nodes, expected) in [
        (
            "longer",
            3,
            4,
            1,
            "longer.gltf: invalid glTF: meshes[0].primitives[0].attributes.NORMAL has 4 entries, \
             its POSITION 3: a primitive's attributes must have equal counts",
        ),
        (
            "shorter",
            4,
            3,
            1,
            "attributes.NORMAL has 3 entries, its POSITION 4",
        ),
        ("placed", 100_000, 100_000, 300, "vertices, over the budget"),
    ] {
        let e = file(name, vertices, normals, nodes).unwrap_err();
        assert!(e.is_input(), "{e}");
        assert!(e.to_string().contains(expected), "{name}: {e}");
    }
}

/// OBJ, MTL and STL forms the sweep found refused or misread: line
/// statements among faces, a tab after `usemtl`, two libraries on one
/// `mtllib`, a one-number colour, keywords in capitals, two solids.
#[test]
fn valid_but_unusual_obj_mtl_and_stl_forms_are_read() {
    let dir = common::temp_dir("unusual");
    write(
        &dir,
        "a.mtl",
        "newmtl red\r\nKd 0.8\r\nKs spectral x.rfl\r\n",
    );
    write(&dir, "b.mtl", "newmtl blue\nKd 0 0 0.8\n");
    write(
        &dir,
        "m.obj",
        "mtllib a.mtl b.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2\nusemtl\tred\nf 1 2 3\nusemtl blue\nf 1 3 2\n",
    );
    let mut scene = Scene::parse(&dir.join("s.toml"), "[[object]]\nmesh = \"m.obj\"\n").unwrap();
    quality::resolve(&mut scene).unwrap();
    assert_eq!(scene.objects.len(), 2, "{:?}", scene.warnings);
    assert!((scene.objects[0].material.diffuse - DVec3::splat(0.8)).length() < 1e-6);
    assert!(
        scene.warnings.iter().any(|w| w.ends_with("Ks spectral")),
        "{:?}",
        scene.warnings
    );
    let meshes = mesh::build_all(&scene).unwrap();
    assert_eq!(
        (meshes[0].triangle_count(), meshes[1].triangle_count()),
        (1, 1)
    );

    // A one-number vt (v defaults to 0) and a w that divides x, y and z.
    write(
        &dir,
        "uv.obj",
        "v 0 0 0 2\nv 2 0 0 2\nv 0 2 0 2\nvt 0.5\nf 1/1 2/1 3/1\n",
    );
    let scene = Scene::parse(&dir.join("s.toml"), "[[object]]\nmesh = \"uv.obj\"\n").unwrap();
    let uv = &mesh::build_all(&scene).unwrap()[0];
    assert_eq!(uv.triangle_count(), 1);
    let largest = uv
        .positions
        .iter()
        .map(|p| p.max_element())
        .fold(0.0, f64::max);
    assert!((largest - 1.0).abs() < 1e-12, "x / w: {:?}", uv.positions);

    let facet =
        "facet normal 0 0 1 outer loop vertex 0 0 0 vertex 1 0 0 vertex 0 1 0 endloop endfacet";
    write(
        &dir,
        "two.stl",
        format!("SOLID a {facet} ENDSOLID a\nsolid b\n{facet}\nendsolid b\n"),
    );
    let scene = Scene::parse(&dir.join("s.toml"), "[[object]]\nmesh = \"two.stl\"\n").unwrap();
    assert_eq!(mesh::build_all(&scene).unwrap()[0].triangle_count(), 2);
    write(
        &dir,
        "tail.stl",
        format!("solid a\n{facet}\nendsolid a\nnan nan\n"),
    );
    let scene = Scene::parse(&dir.join("s.toml"), "[[object]]\nmesh = \"tail.stl\"\n").unwrap();
    let e = mesh::build_all(&scene).unwrap_err().to_string();
    assert!(
        e.contains("tail.stl:4:1: expected \"solid\" or the end of the file"),
        "{e}"
    );
}

/// glTF's default material is a rough metal (metallic 1, roughness 1):
/// drawn, its faces and pixels are lit, not one colour (an exponent of 0
/// gave every lit pixel the full specular colour). Rendered by the CPU
/// reference, so no device is needed.
#[test]
fn a_rough_metal_box_and_sphere_are_shaded_not_one_colour() {
    let dir = common::temp_dir("rough-metal");
    for (name, (p, t)) in [("box", cube_mesh()), ("sphere", sphere(24, 12))] {
        let (json, bin) = gltf_json(&p, &t, Some("m.bin"), Vec3::ZERO);
        let json = json
            .replace(r#""indices":1}"#, r#""indices":1,"material":0}"#)
            .replace(
                r#""buffers""#,
                r#""materials":[{"pbrMetallicRoughness":{"baseColorFactor":[0.85,0.1,0.1,1]}}],"buffers""#,
            );
        write(&dir, "m.gltf", json);
        write(&dir, "m.bin", bin);
        let text = "[output]\nwidth = 64\nheight = 64\n[camera]\neye = [4, 3, 6]\n\
                    [[light]]\nposition = [3, 5, 4]\n[[object]]\nmesh = \"m.gltf\"\nshading = \"phong\"\n";
        let mut scene = Scene::parse(&dir.join("s.toml"), text).unwrap();
        quality::resolve(&mut scene).unwrap();
        let meshes = mesh::build_all(&scene).unwrap();
        let image = shadelab::reference::raster::render(&scene, &meshes).image;
        let covered: std::collections::BTreeSet<[u8; 3]> = image
            .rgba
            .chunks_exact(4)
            .filter(|px| px[..3] != [0, 0, 0])
            .map(|px| [px[0], px[1], px[2]])
            .collect();
        assert!(covered.len() > 8, "{name}: {} colours", covered.len());
    }
}

/// A unit cube about the origin, wound outward.
fn cube_mesh() -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let p = (0..8)
        .map(|k| {
            Vec3::new(
                [-1.0, 1.0][k & 1],
                [-1.0, 1.0][k >> 1 & 1],
                [-1.0, 1.0][k >> 2 & 1],
            )
        })
        .collect();
    let quads = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    let t = quads
        .iter()
        .flat_map(|q: &[u32; 4]| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect();
    (p, t)
}

/// What glTF 2.0 allows is read, and what shadelab cannot read is named:
/// an attribute whose name starts with `_` (an application's own) is
/// ignored; a required extension and a glTF 1.0 file are refused by name,
/// not through the error of the accessor or type they break.
#[test]
fn gltf_reads_application_attributes_and_names_what_it_refuses() {
    let dir = common::temp_dir("gltf-names");
    let (p, t) = sphere(8, 4);
    let (json, bin) = gltf_json(&p, &t, Some("m.bin"), Vec3::ZERO);
    write(&dir, "m.bin", bin);
    let load = |name: &str, json: &str| {
        write(&dir, name, json);
        let text = format!("[[object]]\nmesh = \"{name}\"\n");
        let mut scene = Scene::parse(&dir.join("s.toml"), &text)?;
        quality::resolve(&mut scene)?;
        mesh::build_all(&scene)
    };
    let own = json.replace(r#""POSITION":0"#, r#""POSITION":0,"_FEATURE_ID_0":0"#);
    let meshes = load("own.gltf", &own).unwrap();
    assert_eq!(meshes[0].triangle_count(), t.len());

    let draco = json.replace(
        r#""asset""#,
        r#""extensionsUsed":["KHR_draco_mesh_compression"],"extensionsRequired":["KHR_draco_mesh_compression"],"asset""#,
    );
    let e = load("draco.gltf", &draco).unwrap_err().to_string();
    assert!(
        e.contains("draco.gltf")
            && e.contains("requires the glTF extension(s) KHR_draco_mesh_compression"),
        "{e}"
    );

    let old = r#"{"asset":{"version":"1.0"},"meshes":{"m":{"primitives":[]}},"scene":"s","scenes":{"s":{"nodes":[]}}}"#;
    let e = load("old.gltf", old).unwrap_err().to_string();
    assert!(
        e.contains("old.gltf") && e.contains("glTF 1.0 is not read"),
        "{e}"
    );
}
