//! OBJ meshes through tobj (n-gons triangulated, one index per vertex). A
//! quick scan first checks every face index against the vertices defined so
//! far, so an index out of range is reported at its line and column (tobj
//! itself reports no position). The `mtllib` files' materials, chosen by
//! `usemtl`, are each face's (`materials`).

use std::path::Path;

use crate::material_file::MapKind;
use crate::texture::{Sampler, Source, TextureRef, Wrap};

use glam::DVec3;

use super::file::{FileMaterials, Part};
use super::Geometry;
use crate::error::{Error, FileLoc, Result};
use crate::material::Material;

fn read(path: &Path) -> Result<String> {
    let text = crate::input::read_text(path, "OBJ mesh", crate::input::MAX_MESH_BYTES)?;
    // CR-only and CR LF line ends count as line ends, as editors show them.
    let text = crate::input::skip_bom(&text);
    Ok(text.replace("\r\n", "\n").replace('\r', "\n"))
}

pub fn load(path: &Path) -> Result<Geometry> {
    let text = read(path)?;
    check_triangle_budget(path, &text, super::budget::triangle_limit())?;
    let groups = groups(&text);
    let (_, slot_of) = resolve(path, &groups)?;
    let text = check(path, &text)?;
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        // Lines and points have no surface; tobj would add them to a
        // model's indices.
        ignore_lines: true,
        ignore_points: true,
    };
    let mut reader = std::io::BufReader::new(text.as_bytes());
    // Materials come from the scene, so MTL files are not read.
    let (models, _) = tobj::load_obj_buf(&mut reader, &options, |_| Ok(Default::default()))
        .map_err(|e| Error::input(FileLoc::file(path), format!("cannot read OBJ: {e}")))?;

    let mut g = Geometry::default();
    let mut normals = Vec::new();
    let mut all_have_normals = true;
    // Texture coordinates and colours where any model has them (0, 0 and
    // white at the vertices of those that have none).
    let any_uvs = models.iter().any(|m| !m.mesh.texcoords.is_empty());
    let any_colors = models.iter().any(|m| !m.mesh.vertex_color.is_empty());
    for model in &models {
        let m = &model.mesh;
        let base = g.positions.len() as u32;
        let count = m.positions.len() / 3;
        if any_uvs {
            // OBJ's v grows up the image; Vulkan's t grows down it.
            let uvs = m.texcoords.chunks_exact(2);
            let read = uvs.map(|t| glam::DVec2::new(f64::from(t[0]), 1.0 - f64::from(t[1])));
            let read: Vec<_> = read.collect();
            if read.len() == count {
                g.uvs.extend(read);
            } else {
                g.uvs.resize(g.uvs.len() + count, glam::DVec2::ZERO);
            }
        }
        if any_colors {
            if m.vertex_color.len() == m.positions.len() {
                g.colors.extend(m.vertex_color.chunks_exact(3).map(|c| {
                    let c = DVec3::new(f64::from(c[0]), f64::from(c[1]), f64::from(c[2]));
                    super::quantize_color(c)
                }));
            } else {
                g.colors.resize(g.colors.len() + count, DVec3::ONE);
            }
        }
        g.positions.extend(
            m.positions
                .chunks_exact(3)
                .map(|p| DVec3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]))),
        );
        if m.normals.len() == m.positions.len() {
            normals.extend(m.normals.chunks_exact(3).map(|n| {
                super::normalize_or_zero(DVec3::new(
                    f64::from(n[0]),
                    f64::from(n[1]),
                    f64::from(n[2]),
                ))
            }));
        } else {
            all_have_normals = false;
        }
        g.indices.extend(m.indices.iter().map(|i| base + i));
    }
    if g.indices.is_empty() {
        return Err(Error::input(FileLoc::file(path), "OBJ file has no faces"));
    }
    if let Some(p) = g.positions.iter().find(|p| !p.is_finite()) {
        return Err(Error::input(
            FileLoc::file(path),
            format!("OBJ vertex {p} is not finite"),
        ));
    }
    if let Some(t) = g
        .uvs
        .iter()
        .find(|t| !t.is_finite() || t.abs().max_element() > f64::from(f32::MAX))
    {
        return Err(Error::input(
            FileLoc::file(path),
            format!("OBJ texture coordinate {t} is not finite in the GPU's 32-bit floats"),
        ));
    }
    g.file_normals = all_have_normals.then_some(normals);
    // tobj keeps the file's face order and fans each n-gon into n - 2
    // triangles, so the scan's faces give each triangle's material.
    g.parts = groups
        .faces
        .iter()
        .flat_map(|&(name, corners)| {
            let slot = name.map_or(0, |n| slot_of[n as usize]);
            std::iter::repeat_n(slot, corners as usize - 2)
        })
        .collect();
    if g.parts.len() != g.indices.len() / 3 {
        return Err(Error::input(
            FileLoc::file(path),
            format!(
                "cannot match the file's {} faces to the {} triangles read",
                groups.faces.len(),
                g.indices.len() / 3
            ),
        ));
    }
    if g.parts.iter().all(|&s| s == 0) {
        g.parts.clear();
    }
    Ok(g)
}

/// The material statements of an OBJ file, in order.
struct Groups {
    /// `mtllib` files, relative to the OBJ's folder.
    libs: Vec<String>,
    /// Distinct `usemtl` names, in order of first use.
    names: Vec<String>,
    /// Each face: the index in `names` of the `usemtl` before it (`None`
    /// before any), and its corner count.
    faces: Vec<(Option<u32>, u32)>,
    /// `l` (polyline) and `p` (point) statements: no surface, not drawn.
    not_surfaces: usize,
}

fn groups(text: &str) -> Groups {
    let mut g = Groups {
        libs: Vec::new(),
        names: Vec::new(),
        faces: Vec::new(),
        not_surfaces: 0,
    };
    let mut current = None;
    // Each name's index in `names`: a file may have thousands of groups.
    let mut index: std::collections::HashMap<&str, u32> = std::collections::HashMap::new();
    for line in text.lines() {
        let body = line.split('#').next().unwrap_or("").trim();
        let (keyword, rest) = body.split_once(char::is_whitespace).unwrap_or((body, ""));
        let rest = rest.trim();
        match keyword {
            "f" => g
                .faces
                .push((current, rest.split_whitespace().count() as u32)),
            // A library name may hold spaces.
            "mtllib" if !rest.is_empty() => g.libs.push(rest.to_string()),
            "l" | "p" => g.not_surfaces += 1,
            "usemtl" => {
                current = Some(*index.entry(rest).or_insert_with(|| {
                    g.names.push(rest.to_string());
                    g.names.len() as u32 - 1
                }));
            }
            _ => {}
        }
    }
    g
}

/// The file's materials (slot 0 the default) and the slot of each `usemtl`
/// name: a name no library defines is the default, with a warning.
fn resolve(path: &Path, groups: &Groups) -> Result<(FileMaterials, Vec<u32>)> {
    let dir = path.parent().unwrap_or(Path::new(""));
    let mut out = FileMaterials {
        parts: vec![Part {
            name: "(no material)".into(),
            material: Material::default(),
            used: false,
            texture: None,
            specular_texture: None,
            emission_texture: None,
        }],
        warnings: Vec::new(),
    };
    if groups.not_surfaces > 0 {
        out.warnings.push(format!(
            "{}: {} line or point statement(s) (l, p) not drawn (they have no surface to light)",
            path.display(),
            groups.not_surfaces
        ));
    }
    let mut defined: Vec<(String, Material)> = Vec::new();
    // The first library's texture for a name, as its first definition is used.
    let mut textures: std::collections::HashMap<(String, MapKind), TextureRef> =
        std::collections::HashMap::new();
    for lib_path in library_paths(dir, &groups.libs) {
        if !lib_path.is_file() {
            let why = if lib_path.exists() {
                "is not a regular file"
            } else {
                "not found"
            };
            out.warnings.push(format!(
                "{}: mtllib {} {why}; its materials are the default",
                path.display(),
                lib_path.display()
            ));
            continue;
        }
        let mtl = crate::material_file::load_mtl(&lib_path, crate::material_file::AboveOne::Clamp)?;
        out.warnings.extend(crate::material_file::unused_warning(
            &lib_path,
            &mtl.ignored,
        ));
        out.warnings.extend(
            mtl.clamped
                .into_iter()
                .map(|c| format!("{c} (shadelab's colours are 0 to 1)")),
        );
        defined.extend(mtl.materials);
        let lib_dir = lib_path.parent().unwrap_or(Path::new(""));
        for (name, kind, t) in mtl.textures {
            let wrap = if t.clamp { Wrap::Clamp } else { Wrap::Repeat };
            textures.entry((name, kind)).or_insert(TextureRef {
                source: Source::File(lib_dir.join(&t.file)),
                sampler: Sampler {
                    wrap: [wrap; 2],
                    ..Sampler::default()
                },
            });
        }
    }
    // The first definition of a name is the one used.
    let mut by_name: std::collections::HashMap<&str, &Material> =
        std::collections::HashMap::with_capacity(defined.len());
    for (n, m) in &defined {
        by_name.entry(n.as_str()).or_insert(m);
    }
    let mut missing = Vec::new();
    let slot_of = groups
        .names
        .iter()
        .map(|name| match by_name.get(name.as_str()) {
            Some(&m) => {
                out.parts.push(Part {
                    name: name.clone(),
                    material: *m,
                    used: false,
                    texture: textures.get(&(name.clone(), MapKind::Diffuse)).cloned(),
                    specular_texture: textures.get(&(name.clone(), MapKind::Specular)).cloned(),
                    emission_texture: textures.get(&(name.clone(), MapKind::Emission)).cloned(),
                });
                out.parts.len() as u32 - 1
            }
            None => {
                missing.push(name.as_str());
                0
            }
        })
        .collect::<Vec<u32>>();
    if !missing.is_empty() {
        out.warnings.push(format!(
            "{}: usemtl names no material of its mtllib files, so the default: {}",
            path.display(),
            missing.join(", ")
        ));
    }
    for &(name, _) in &groups.faces {
        let slot = name.map_or(0, |n| slot_of[n as usize]);
        out.parts[slot as usize].used = true;
    }
    Ok((out, slot_of))
}

/// The material libraries an OBJ file names (`mtllib`), found or not.
pub fn libraries(path: &Path) -> Result<Vec<std::path::PathBuf>> {
    let dir = path.parent().unwrap_or(Path::new(""));
    Ok(library_paths(dir, &groups(&read(path)?).libs))
}

/// The files `mtllib` statements name: `mtllib a.mtl b.mtl` names two,
/// unless a file has the whole name (spaces and all). Each once, in order
/// of first mention, so each is read once however often it is named.
fn library_paths(dir: &Path, libs: &[String]) -> Vec<std::path::PathBuf> {
    let mut seen = std::collections::HashSet::new();
    libs.iter()
        .flat_map(|lib| {
            if dir.join(lib).exists() {
                vec![dir.join(lib)]
            } else {
                lib.split_whitespace().map(|l| dir.join(l)).collect()
            }
        })
        .filter(|p| seen.insert(p.clone()))
        .collect()
}

/// The materials an OBJ file's faces use, by its `mtllib` and `usemtl`.
pub fn materials(path: &Path) -> Result<FileMaterials> {
    let text = read(path)?;
    check_triangle_budget(path, &text, super::budget::triangle_limit())?;
    Ok(resolve(path, &groups(&text))?.0)
}

/// Counts the triangles the file's faces make (an n-gon makes n - 2) in
/// one pass that keeps nothing, and refuses the file at the face that
/// takes them past `limit`, before any face is parsed or stored.
fn check_triangle_budget(path: &Path, text: &str, limit: u64) -> Result<()> {
    let mut triangles = 0u64;
    for (n, line) in text.lines().enumerate() {
        let body = line.trim_start();
        let Some(corners) = body.strip_prefix('f') else {
            continue;
        };
        if !corners.starts_with(char::is_whitespace) {
            continue; // `fo`, not a face
        }
        let corners = corners.split('#').next().unwrap_or("");
        let count = corners.split_whitespace().count() as u64;
        triangles += count.max(3) - 2;
        if triangles > limit {
            let column = line[..line.len() - body.len()].chars().count() + 1;
            let at = FileLoc {
                file: path.to_owned(),
                line_col: Some((n + 1, column)),
            };
            return Err(Error::input(
                at,
                format!(
                    "the faces up to this one make more than {limit} triangles, over the budget \
                     a scene may build here"
                ),
            ));
        }
    }
    Ok(())
}

/// Checks every statement tobj will read, so each error has its line and
/// column (tobj reports none): vertex data must be numbers that fit the
/// GPU's 32-bit floats, and each face index (1-based, or negative counting
/// back) must name a `v`, `vt` or `vn` line before it. Returns the text with
/// comments removed, which is what tobj reads.
fn check(path: &Path, text: &str) -> Result<String> {
    let mut counts = [0i64; 3]; // v, vt, vn
    let mut clean = String::with_capacity(text.len());
    let mut offset = 0;
    // Vertices without a colour (where `clean` has each line), and whether
    // some vertex has one.
    let mut uncoloured: Vec<std::ops::Range<usize>> = Vec::new();
    let mut coloured = false;
    for line in text.split_inclusive('\n') {
        let start = offset;
        offset += line.len();
        let body = line.split('#').next().unwrap_or("");
        let at = |word: &str| FileLoc::at_offset(path, text, start + substr_offset(line, word));
        let mut words = body.split_whitespace();
        let keyword = words.next();
        // Materials are read by `groups`, not by tobj: their statements are
        // left out of what it reads (a blank line keeps the numbering); so
        // are polylines and points, which tobj would make faces of (an `l`
        // of three or more vertices is a polygon to it).
        if matches!(keyword, Some("mtllib" | "usemtl" | "l" | "p")) {
            clean.push('\n');
        } else {
            clean.push_str(body.trim_end_matches('\n'));
            clean.push('\n');
        }
        let Some(keyword) = keyword else {
            continue;
        };
        let args: Vec<&str> = words.collect();
        if matches!(keyword, "usemtl" | "mtllib") && args.is_empty() {
            return Err(Error::input(at(keyword), format!("{keyword} needs a name")));
        }
        let slot = match keyword {
            "v" => 0,
            "vt" => 1,
            "vn" => 2,
            "f" => {
                check_face(keyword, &args, &counts, at)?;
                continue;
            }
            _ => continue,
        };
        // v: x y z, optionally w or a colour (as tobj reads them); vt: u
        // [v [w]]; vn: x y z.
        let (counts_read, expected) = [
            (&[3, 4, 6][..], "3, 4 (x y z w) or 6 (x y z r g b)"),
            (&[1, 2, 3][..], "1 to 3"),
            (&[3][..], "3"),
        ][slot];
        if !counts_read.contains(&args.len()) {
            return Err(Error::input(
                at(keyword),
                format!("{keyword} takes {expected} numbers, found {}", args.len()),
            ));
        }
        if keyword == "vt" && args.len() == 1 {
            // v defaults to 0; tobj wants it written.
            clean.truncate(clean.len() - body.trim_end_matches('\n').len() - 1);
            clean.push_str(&format!("vt {} 0\n", args[0]));
        }
        for word in &args {
            match word.parse::<f64>() {
                Ok(v) if crate::scene::schema::fits_f32(v) => {}
                Ok(_) => {
                    return Err(Error::input(
                        at(word),
                        format!("{keyword}: {word} is not finite in the GPU's 32-bit floats"),
                    ))
                }
                Err(_) => {
                    return Err(Error::input(
                        at(word),
                        format!("{keyword}: \"{word}\" is not a number"),
                    ))
                }
            }
        }
        if keyword == "v" && args.len() == 4 {
            // tobj divides x, y and z by w, in f32.
            let w: f32 = args[3].parse().unwrap_or(0.0);
            let mut scaled = args[..3]
                .iter()
                .map(|a| a.parse::<f32>().unwrap_or(0.0) / w);
            if w == 0.0 || !scaled.all(f32::is_finite) {
                return Err(Error::input(
                    at(args[3]),
                    format!(
                        "v: w = {} makes x / w, y / w or z / w not finite in the GPU's 32-bit floats",
                        args[3]
                    ),
                ));
            }
        }
        if keyword == "v" {
            if args.len() == 6 {
                coloured = true;
            } else {
                let end = clean.len();
                uncoloured.push(end - body.trim_end_matches('\n').len() - 1..end);
            }
        }
        counts[slot] += 1;
    }
    Ok(if coloured && !uncoloured.is_empty() {
        with_white(&clean, &uncoloured)
    } else {
        clean
    })
}

/// `clean` with each of the `v` lines at `lines` given the colour white:
/// a file whose vertices have colours on some lines only (tobj refuses
/// it) has its other vertices white. A `v x y z w` is written as x / w,
/// y / w, z / w first.
fn with_white(clean: &str, lines: &[std::ops::Range<usize>]) -> String {
    let mut out = String::with_capacity(clean.len() + 8 * lines.len());
    let mut from = 0;
    for line in lines {
        out.push_str(&clean[from..line.start]);
        let args: Vec<f64> = clean[line.clone()]
            .split_whitespace()
            .skip(1)
            .map(|a| a.parse().unwrap_or(0.0))
            .collect();
        let w = args.get(3).copied().unwrap_or(1.0);
        // (`check` has made sure each quotient is finite.)
        out.push_str(&format!(
            "v {} {} {} 1 1 1\n",
            args[0] as f32 / w as f32,
            args[1] as f32 / w as f32,
            args[2] as f32 / w as f32
        ));
        from = line.end;
    }
    out.push_str(&clean[from..]);
    out
}

/// Checks one `f` statement's corners against what is defined so far.
fn check_face<'a>(
    keyword: &'a str,
    corners: &[&'a str],
    counts: &[i64; 3],
    at: impl Fn(&str) -> FileLoc,
) -> Result<()> {
    if corners.len() < 3 {
        return Err(Error::input(
            at(keyword),
            "a face needs at least three vertices",
        ));
    }
    for word in corners {
        let parts: Vec<&str> = word.split('/').collect();
        if parts.len() > 3 || parts[0].is_empty() {
            return Err(Error::input(
                at(word),
                format!("bad face corner \"{word}\": expected v, v/vt, v//vn or v/vt/vn"),
            ));
        }
        for (slot, part) in parts.iter().enumerate() {
            if part.is_empty() {
                continue;
            }
            let index: i64 = part.parse().map_err(|_| {
                Error::input(at(word), format!("bad face index \"{part}\" in \"{word}\""))
            })?;
            let count = counts[slot];
            // No negation: i64::MIN has no positive counterpart.
            let ok = (index > 0 && index <= count) || (index < 0 && index >= -count);
            if !ok {
                let what = ["vertex", "texture coordinate", "normal"][slot];
                return Err(Error::input(
                    at(word),
                    format!("face {what} index {index} is out of range: {count} defined so far"),
                ));
            }
        }
    }
    Ok(())
}

fn substr_offset(haystack: &str, needle: &str) -> usize {
    needle.as_ptr() as usize - haystack.as_ptr() as usize
}

/// A unit UV sphere as an exporter writes one, as OBJ text: `segments`
/// slices and `segments / 2` stacks, a seam column and a pole vertex per
/// slice of its own (so closed only once welded by position), positions and
/// normals at six decimals, `f a//a b//b c//c` faces counter-clockwise from
/// outside: 2 * segments * (segments / 2 - 1) triangles. The benchmarks'
/// and the study's imported mesh.
pub fn exported_uv_sphere(segments: u32) -> String {
    use std::f64::consts::{PI, TAU};
    use std::fmt::Write as _;
    let (slices, stacks) = (segments, segments / 2);
    let mut out = String::new();
    for j in 0..=stacks {
        let theta = PI * f64::from(j) / f64::from(stacks);
        for i in 0..=slices {
            let phi = TAU * f64::from(i) / f64::from(slices);
            let (x, y, z) = (
                theta.sin() * phi.cos(),
                theta.cos(),
                -theta.sin() * phi.sin(),
            );
            // Writing to a String cannot fail.
            let _ = writeln!(out, "v {x:.6} {y:.6} {z:.6}\nvn {x:.6} {y:.6} {z:.6}");
        }
    }
    let at = |i: u32, j: u32| j * (slices + 1) + i + 1;
    for j in 0..stacks {
        for i in 0..slices {
            let (a, b, c, d) = (at(i, j), at(i, j + 1), at(i + 1, j + 1), at(i + 1, j));
            if j > 0 {
                let _ = writeln!(out, "f {a}//{a} {b}//{b} {d}//{d}");
            }
            if j + 1 < stacks {
                let _ = writeln!(out, "f {b}//{b} {c}//{c} {d}//{d}");
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::testing::temp_file as write;

    #[test]
    fn quads_are_triangulated_and_normals_kept() {
        let p = write(
            "quad.obj",
            "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 2\nf 1//1 2//1 3//1 4//1\n",
        );
        let g = load(&p).unwrap();
        assert_eq!(g.indices.len(), 6);
        let n = g.file_normals.unwrap();
        assert!(n.iter().all(|n| *n == DVec3::Z));
    }

    /// Polylines (`l`, of any length) and points (`p`) have no surface:
    /// left out with a warning, the faces drawn (assimp's testmixed.obj
    /// was refused: tobj made a polygon of its `l 1 2 3`).
    #[test]
    fn polylines_and_points_are_left_out_with_a_warning() {
        let p = write(
            "mixed.obj",
            "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nl 1 2 3\nl 1 2\np 4\nf 1 2 3\n",
        );
        let g = load(&p).unwrap();
        assert_eq!(g.indices, [0, 1, 2]);
        let m = materials(&p).unwrap();
        assert!(
            m.warnings.iter().any(|w| w.ends_with(
                "3 line or point statement(s) (l, p) not drawn (they have no surface to light)"
            )),
            "{:?}",
            m.warnings
        );
    }

    #[test]
    fn an_index_out_of_range_names_line_and_column() {
        let p = write("bad.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\n\nf 1 2  7\n");
        let e = load(&p).unwrap_err().to_string();
        assert!(
            e.ends_with("bad.obj:5:8: face vertex index 7 is out of range: 3 defined so far"),
            "{e}"
        );
        let p = write("neg.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nf -1 -2 -4\n");
        let e = load(&p).unwrap_err().to_string();
        assert!(e.contains("neg.obj:4:9:"), "{e}");
    }

    /// Each malformed statement is reported at its own line and column.
    #[test]
    fn every_malformed_statement_is_located() {
        let tri = "v 0 0 0\nv 1 0 0\nv 1 1 0\n";
        for (name, text, expected) in [
            (
                "nan.obj",
                format!("{tri}v nan 0 0\nf 1 2 3\n"),
                ":4:3: v: nan is not finite",
            ),
            (
                "huge.obj",
                format!("{tri}v 1e39 0 0\nf 1 2 3\n"),
                ":4:3: v: 1e39 is not finite",
            ),
            (
                "short.obj",
                "v 0 0\n".to_string(),
                ":1:1: v takes 3, 4 (x y z w) or 6 (x y z r g b) numbers, found 2",
            ),
            (
                "five.obj",
                format!("{tri}v 0 0 0 1 1\nf 1 2 3\n"),
                ":4:1: v takes 3, 4 (x y z w) or 6 (x y z r g b) numbers, found 5",
            ),
            (
                "w0.obj",
                format!("{tri}v 1 1 1 0\nf 1 2 3\n"),
                ":4:9: v: w = 0 makes x / w",
            ),
            (
                "w-underflow.obj",
                format!("{tri}v 0 0 0 1e-50\nf 1 2 3\n"),
                ":4:9: v: w = 1e-50 makes x / w",
            ),
            (
                "w-tiny.obj",
                format!("{tri}v 1e38 1e38 1e38 1e-5\nf 1 2 3\n"),
                ":4:18: v: w = 1e-5 makes x / w",
            ),
            (
                "word.obj",
                format!("{tri}vn 0 x 1\n"),
                ":4:6: vn: \"x\" is not a number",
            ),
            (
                "corner.obj",
                format!("{tri}f 1 2 /3\n"),
                ":4:7: bad face corner \"/3\"",
            ),
            (
                "min.obj",
                format!("{tri}f 1 2 -9223372036854775808\n"),
                ":4:7: face vertex index -9223372036854775808",
            ),
            (
                "two.obj",
                format!("{tri}f 1 2\n"),
                ":4:1: a face needs at least three vertices",
            ),
            (
                "cr.obj",
                "v 0 0 0\rv 1 0 0\rv 1 1 0\rf 1 2 4\r".to_string(),
                ":4:7: face vertex index 4",
            ),
        ] {
            let p = write(name, &text);
            let e = load(&p).unwrap_err().to_string();
            assert!(e.contains(&format!("{name}{expected}")), "{e}");
        }
    }

    /// A sweep found the mark read as part of the first `v`, which was
    /// lost, and the face blamed for it.
    #[test]
    fn a_leading_byte_order_mark_is_skipped() {
        let p = write("bom.obj", "\u{feff}v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
        let g = load(&p).unwrap();
        assert_eq!((g.positions.len(), g.indices.len()), (3, 3));
        let p = write("bom-late.obj", "\u{feff}v 0 0 0\nv 1 0 0\nf 1 2 3\n");
        let e = load(&p).unwrap_err().to_string();
        assert!(e.contains("bom-late.obj:3:7: face vertex index 3"), "{e}");
    }

    /// The triangle budget is checked by counting the faces' corners,
    /// before a face is parsed: refused at the face that passes it.
    #[test]
    fn faces_over_the_budget_are_refused_at_the_face_that_passes_it() {
        let text =
            "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\nfo 1\n  f 1 2 3 4 # q\n\tf 1 2 3\n";
        let p = write("budget.obj", text);
        assert!(check_triangle_budget(&p, text, 5).is_ok());
        let e = check_triangle_budget(&p, text, 4).unwrap_err().to_string();
        assert!(
            e.ends_with("budget.obj:8:2: the faces up to this one make more than 4 triangles, over the budget a scene may build here"),
            "{e}"
        );
    }

    /// `mtllib` naming one library many times (a sweep named a 1.1 MB one
    /// 300 times) reads it once: one warning, one path.
    #[test]
    fn a_library_named_many_times_is_read_once() {
        let lib = write("once.mtl", "newmtl a\nKd 0.5 0.5 0.5\nbump a.png\n");
        let p = write(
            "once.obj",
            "mtllib once.mtl once.mtl\nmtllib once.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\n",
        );
        assert_eq!(libraries(&p).unwrap(), [lib]);
        let m = materials(&p).unwrap();
        assert_eq!(m.warnings.len(), 1, "{:?}", m.warnings);
        assert_eq!(m.parts.len(), 2);
    }

    #[test]
    fn comments_after_a_face_and_cr_line_ends_are_read() {
        let p = write(
            "comment.obj",
            "v 0 0 0\r\nv 1 0 0\rv 1 1 0\nf 1 2 3 # the face\n",
        );
        let g = load(&p).unwrap();
        assert_eq!(g.indices, [0, 1, 2]);
    }
}
