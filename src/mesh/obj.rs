//! OBJ meshes through tobj (n-gons triangulated, one index per vertex). A
//! quick scan first checks every face index against the vertices defined so
//! far, so an index out of range is reported at its line and column (tobj
//! itself reports no position).

use std::path::Path;

use glam::DVec3;

use super::Geometry;
use crate::error::{Error, FileLoc, Result};

pub fn load(path: &Path) -> Result<Geometry> {
    let text = crate::input::read_text(path, "OBJ mesh", crate::input::MAX_MESH_BYTES)?;
    check_indices(path, &text)?;
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..Default::default()
    };
    let mut reader = std::io::BufReader::new(text.as_bytes());
    // Materials come from the scene, so MTL files are not read.
    let (models, _) = tobj::load_obj_buf(&mut reader, &options, |_| Ok(Default::default()))
        .map_err(|e| Error::input(FileLoc::file(path), format!("cannot read OBJ: {e}")))?;

    let mut g = Geometry::default();
    let mut normals = Vec::new();
    let mut all_have_normals = true;
    for model in &models {
        let m = &model.mesh;
        let base = g.positions.len() as u32;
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
    g.file_normals = all_have_normals.then_some(normals);
    Ok(g)
}

/// Checks each `f` line's indices (1-based, or negative counting back) against
/// the `v`, `vt` and `vn` lines before it.
fn check_indices(path: &Path, text: &str) -> Result<()> {
    let mut counts = [0i64; 3]; // v, vt, vn
    let mut offset = 0;
    for line in text.split_inclusive('\n') {
        let start = offset;
        offset += line.len();
        let body = line.split('#').next().unwrap_or("");
        let mut words = body.split_whitespace();
        match words.next() {
            Some("v") => counts[0] += 1,
            Some("vt") => counts[1] += 1,
            Some("vn") => counts[2] += 1,
            Some("f") => {
                let mut corners = 0;
                for word in words {
                    corners += 1;
                    let word_at = start + substr_offset(line, word);
                    for (slot, part) in word.split('/').enumerate().take(3) {
                        if part.is_empty() && slot > 0 {
                            continue;
                        }
                        let at = || FileLoc::at_offset(path, text, word_at);
                        let index: i64 = part.parse().map_err(|_| {
                            Error::input(at(), format!("bad face index \"{part}\" in \"{word}\""))
                        })?;
                        let count = counts[slot];
                        let ok = (index > 0 && index <= count) || (index < 0 && -index <= count);
                        if !ok {
                            let what = ["vertex", "texture coordinate", "normal"][slot];
                            return Err(Error::input(
                                at(),
                                format!("face {what} index {index} is out of range: {count} defined so far"),
                            ));
                        }
                    }
                }
                if corners < 3 {
                    return Err(Error::input(
                        FileLoc::at_offset(path, text, start),
                        "a face needs at least three vertices",
                    ));
                }
            }
            _ => {}
        }
    }
    Ok(())
}

fn substr_offset(haystack: &str, needle: &str) -> usize {
    needle.as_ptr() as usize - haystack.as_ptr() as usize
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
}
