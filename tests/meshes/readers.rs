//! Every reader against hostile and growing input: damaged versions of a
//! small valid file of each format (bytes overwritten, fragments that
//! files are made of inserted, spans deleted, the file cut short) are read
//! or refused as bad input, never a panic, and quickly; and each reader's
//! time for an input twice as large is at most about twice as long (a
//! ratio in the same run, never an absolute time).

use std::path::Path;
use std::time::{Duration, Instant};

use glam::Vec3;
use proptest::prelude::*;
use shadelab::{material_file, mesh, quality, Scene};

use super::{base64, common, glb, gltf_json, obj, ply_ascii, ply_binary, sphere};
use super::{stl_ascii, stl_binary, write};

/// What a damaged file may take to be read or refused: far more than any
/// takes, far less than a hang or a quadratic blow-up.
const DEADLINE: Duration = Duration::from_secs(10);

/// One change to a file's bytes.
#[derive(Debug, Clone)]
enum Edit {
    Set(prop::sample::Index, u8),
    Insert(prop::sample::Index, &'static [u8]),
    Delete(prop::sample::Index, usize),
    Cut(prop::sample::Index),
}

/// Fragments the formats are made of, extreme values among them.
const FRAGMENTS: &[&[u8]] = &[
    b"1e39",
    b"-1",
    b"nan",
    b"0",
    b"4294967295",
    b"99999999999",
    b"-9223372036854775808",
    b"\n",
    b" ",
    b"\r",
    b"\xEF\xBB\xBF",
    b"\xFF",
    b"/",
    b"#",
    b"f 1 2 3 4 5 6 7 8\n",
    b"usemtl x\n",
    b"mtllib m.mtl m.mtl\n",
    b"newmtl\n",
    b"element vertex 1000000000\n",
    b"property list uint uint vertex_indices\n",
    b"property float nx\n",
    b"facet normal 0 0 0\n",
    b"endsolid\n",
    b"{",
    b"}",
    b",",
    b"\"count\":4000000000,",
    b"\"NORMAL\":0,",
    b"\"children\":[0],",
];

fn edit() -> impl Strategy<Value = Edit> {
    let index = any::<prop::sample::Index>();
    prop_oneof![
        (index.clone(), any::<u8>()).prop_map(|(i, b)| Edit::Set(i, b)),
        (index.clone(), prop::sample::select(FRAGMENTS)).prop_map(|(i, f)| Edit::Insert(i, f)),
        (index.clone(), 1usize..24).prop_map(|(i, n)| Edit::Delete(i, n)),
        index.prop_map(Edit::Cut),
    ]
}

fn apply(mut bytes: Vec<u8>, edits: &[Edit]) -> Vec<u8> {
    for e in edits {
        let at = |i: &prop::sample::Index, len: usize| i.index(len + 1);
        match e {
            Edit::Set(i, b) if !bytes.is_empty() => {
                let k = i.index(bytes.len());
                bytes[k] = *b;
            }
            Edit::Set(..) => {}
            Edit::Insert(i, f) => {
                let k = at(i, bytes.len());
                bytes.splice(k..k, f.iter().copied());
            }
            Edit::Delete(i, n) => {
                let k = at(i, bytes.len());
                bytes.drain(k..(k + n).min(bytes.len()));
            }
            Edit::Cut(i) => bytes.truncate(at(i, bytes.len())),
        }
    }
    bytes
}

/// Writes `files` (the first the mesh) into a folder of their own and
/// builds a scene of that mesh: a mesh or bad input, within `DEADLINE`.
fn read_mesh(dir: &Path, files: &[(&str, Vec<u8>)]) -> Result<(), TestCaseError> {
    for (name, bytes) in files {
        write(dir, name, bytes);
    }
    let text = format!("[[object]]\nmesh = \"{}\"\n", files[0].0);
    let start = Instant::now();
    let mut scene = Scene::parse(&dir.join("s.toml"), &text).unwrap();
    let built = quality::resolve(&mut scene).and_then(|_| mesh::build_all(&scene));
    if let Err(e) = built {
        prop_assert!(e.is_input(), "{}", e);
        prop_assert!(!e.to_string().contains('\n'), "{}", e);
    }
    prop_assert!(start.elapsed() < DEADLINE, "took {:?}", start.elapsed());
    Ok(())
}

/// The small sphere's files of each reader: (name, bytes), the mesh first.
fn base(format: &str) -> Vec<(&'static str, Vec<u8>)> {
    let (p, t) = sphere(6, 3);
    let mtl =
        b"newmtl a\nKa 0.1 0.1 0.1\nKd 0.5 0.5 0.5\nKs 1 1 1\nNs 20\nd 0.5\nNi 1.5\nillum 3\n\
                newmtl b\nKe 0.2\nTr 0.1\n"
            .to_vec();
    let (json, bin) = gltf_json(&p, &t, None, Vec3::ZERO);
    match format {
        "obj" => {
            let mut text = format!("mtllib m.mtl\nusemtl a\nvn 0 0 1\n{}", obj(&p, &t));
            text = text.replacen("\nf ", "\nusemtl b\nf ", 3);
            vec![("m.obj", text.into_bytes()), ("m.mtl", mtl)]
        }
        "mtl" => vec![
            ("m.mtl", mtl),
            (
                "m.obj",
                b"mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\n".to_vec(),
            ),
        ],
        "ply-ascii" => vec![("m.ply", ply_ascii(&p, &t))],
        "ply-binary" => vec![("m.ply", ply_binary(&p, &t, false))],
        "stl-ascii" => vec![("m.stl", stl_ascii(&p, &t).into_bytes())],
        "stl-binary" => vec![("m.stl", stl_binary(&p, &t))],
        "gltf" => {
            let uri = format!("data:application/octet-stream;base64,{}", base64(&bin));
            let (json, _) = gltf_json(&p, &t, Some(&uri), Vec3::ZERO);
            vec![("m.gltf", json.into_bytes())]
        }
        "glb" => vec![("m.glb", glb(&json, &bin))],
        _ => unreachable!("a format of `base`"),
    }
}

/// Damages the file of `format` by `edits` (an MTL: the library, read by
/// the gallery's reader and as an OBJ's) and reads it.
fn damaged(format: &str, edits: &[Edit]) -> Result<(), TestCaseError> {
    let mut files = base(format);
    files[0].1 = apply(std::mem::take(&mut files[0].1), edits);
    let dir = common::temp_dir(&format!("damaged-{format}"));
    if format == "mtl" {
        write(&dir, "m.mtl", &files[0].1);
        let start = Instant::now();
        if let Err(e) = material_file::load(&dir.join("m.mtl")) {
            prop_assert!(e.is_input(), "{}", e);
        }
        prop_assert!(start.elapsed() < DEADLINE, "took {:?}", start.elapsed());
        files.swap(0, 1);
    }
    read_mesh(&dir, &files)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn damaged_obj_is_read_or_refused(edits in prop::collection::vec(edit(), 1..5)) {
        damaged("obj", &edits)?;
    }

    #[test]
    fn damaged_mtl_is_read_or_refused(edits in prop::collection::vec(edit(), 1..5)) {
        damaged("mtl", &edits)?;
    }

    #[test]
    fn damaged_ascii_ply_is_read_or_refused(edits in prop::collection::vec(edit(), 1..5)) {
        damaged("ply-ascii", &edits)?;
    }

    #[test]
    fn damaged_binary_ply_is_read_or_refused(edits in prop::collection::vec(edit(), 1..5)) {
        damaged("ply-binary", &edits)?;
    }

    #[test]
    fn damaged_ascii_stl_is_read_or_refused(edits in prop::collection::vec(edit(), 1..5)) {
        damaged("stl-ascii", &edits)?;
    }

    #[test]
    fn damaged_binary_stl_is_read_or_refused(edits in prop::collection::vec(edit(), 1..5)) {
        damaged("stl-binary", &edits)?;
    }

    #[test]
    fn damaged_gltf_is_read_or_refused(edits in prop::collection::vec(edit(), 1..5)) {
        damaged("gltf", &edits)?;
    }

    #[test]
    fn damaged_glb_is_read_or_refused(edits in prop::collection::vec(edit(), 1..5)) {
        damaged("glb", &edits)?;
    }
}

/// One reader's input at a size: files (the first the one read) and what
/// reading it means.
struct Sized {
    files: Vec<(String, Vec<u8>)>,
    /// Read the gallery's way (`material_file::load`), not as a mesh.
    materials: bool,
}

/// Each reader's input at `k` times the base size (k = 1, 2): about
/// 20,000 triangles, one face of 20,000 corners, 5,000 `usemtl` groups or
/// 20,000 materials.
fn sized(case: &str, k: usize) -> Sized {
    let (p, t) = sphere(100 * k as u32, 101);
    let mesh = |name: &str, bytes: Vec<u8>| Sized {
        files: vec![(name.to_string(), bytes)],
        materials: false,
    };
    let corners = 20_000 * k;
    let ring: Vec<Vec3> = (0..corners)
        .map(|i| {
            let a = std::f32::consts::TAU * i as f32 / corners as f32;
            Vec3::new(a.cos(), a.sin(), 0.0)
        })
        .collect();
    let (json, bin) = gltf_json(&p, &t, Some("m.bin"), Vec3::ZERO);
    match case {
        "obj" => mesh("m.obj", obj(&p, &t).into_bytes()),
        "obj one n-gon" => {
            let mut s = obj(&ring, &[]);
            s += "f";
            for i in 1..=corners {
                s += &format!(" {i}");
            }
            mesh("m.obj", (s + "\n").into_bytes())
        }
        "ply one n-gon" => {
            let mut s = String::from_utf8(ply_ascii(&ring, &[])).unwrap();
            s = s.replace("element face 0", "element face 1") + &corners.to_string();
            for i in 0..corners {
                s += &format!(" {i}");
            }
            mesh("m.ply", (s + "\n").into_bytes())
        }
        "obj usemtl groups" | "mtl" => {
            let groups = if case == "mtl" { 20_000 } else { 5_000 } * k;
            let mut lib = String::new();
            let mut s = "mtllib m.mtl\n".to_string();
            for g in 0..groups {
                lib += &format!("newmtl m{g}\nKd 0.5 0.5 0.5\nNs 10\nNi 1.45\nd 1\n");
                let x = g as f32;
                s += &format!("v {x} 0 0\nv {x} 1 0\nv {x} 0 1\n");
            }
            for g in 0..groups {
                s += &format!("usemtl m{g}\nf {} {} {}\n", 3 * g + 1, 3 * g + 2, 3 * g + 3);
            }
            let (obj, mtl) = (
                ("m.obj".to_string(), s.into_bytes()),
                ("m.mtl".to_string(), lib.into_bytes()),
            );
            if case == "mtl" {
                Sized {
                    files: vec![mtl, obj],
                    materials: true,
                }
            } else {
                Sized {
                    files: vec![obj, mtl],
                    materials: false,
                }
            }
        }
        "ply ascii" => mesh("m.ply", ply_ascii(&p, &t)),
        "ply binary" => mesh("m.ply", ply_binary(&p, &t, true)),
        "stl ascii" => mesh("m.stl", stl_ascii(&p, &t).into_bytes()),
        "stl binary" => mesh("m.stl", stl_binary(&p, &t)),
        "gltf" => Sized {
            files: vec![("m.gltf".into(), json.into_bytes()), ("m.bin".into(), bin)],
            materials: false,
        },
        "glb" => {
            let (json, bin) = gltf_json(&p, &t, None, Vec3::ZERO);
            mesh("m.glb", glb(&json, &bin))
        }
        _ => unreachable!("a case of `sized`"),
    }
}

/// Seconds to read `input` in `dir` once (a scene of the mesh built, or
/// the materials file read).
fn time_once(dir: &Path, input: &Sized) -> f64 {
    let path = dir.join(&input.files[0].0);
    let start = Instant::now();
    if input.materials {
        material_file::load(&path).unwrap_or_else(|e| panic!("{e}"));
    } else {
        let text = format!("[[object]]\nmesh = \"{}\"\n", input.files[0].0);
        let mut scene = Scene::parse(&dir.join("s.toml"), &text).unwrap();
        quality::resolve(&mut scene).unwrap_or_else(|e| panic!("{e}"));
        mesh::build_all(&scene).unwrap_or_else(|e| panic!("{e}"));
    }
    start.elapsed().as_secs_f64()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Each reader's time (the scene's mesh built, ordered for the vertex
/// cache) for twice the input is at most 2.6 times its time for the input:
/// the median of five runs of each, interleaved. Once quadratic: one
/// n-gon's hub (the vertex-cache optimiser), `usemtl` groups (a search and
/// the whole file's normals per group).
#[test]
fn every_reader_takes_time_linear_in_its_input() {
    let dir = common::temp_dir("linear");
    for case in [
        "obj",
        "obj one n-gon",
        "ply one n-gon",
        "obj usemtl groups",
        "mtl",
        "ply ascii",
        "ply binary",
        "stl ascii",
        "stl binary",
        "gltf",
        "glb",
    ] {
        let inputs = [1, 2].map(|k| {
            let sub = dir.join(format!("{}-{k}", case.replace(' ', "-")));
            std::fs::create_dir_all(&sub).unwrap();
            let input = sized(case, k);
            for (name, bytes) in &input.files {
                write(&sub, name, bytes);
            }
            (sub, input)
        });
        // A machine busy with other work can slow one measurement: a
        // second is taken before a ratio is called too large.
        let mut ratio = f64::INFINITY;
        for _ in 0..2 {
            for (sub, input) in &inputs {
                time_once(sub, input); // warm: the files read once
            }
            let mut times = [Vec::new(), Vec::new()];
            for _ in 0..5 {
                for (k, (sub, input)) in inputs.iter().enumerate() {
                    times[k].push(time_once(sub, input));
                }
            }
            let [small, large] = times.map(median);
            ratio = ratio.min(large / small);
            if ratio <= 2.6 {
                break;
            }
        }
        assert!(
            ratio <= 2.6,
            "{case}: twice the input took {ratio:.2} times as long"
        );
    }
}
