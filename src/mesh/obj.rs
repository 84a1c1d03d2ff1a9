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
    // CR-only and CR LF line ends count as line ends, as editors show them.
    let text = text.replace("\r\n", "\n").replace('\r', "\n");
    let text = check(path, &text)?;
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

/// Checks every statement tobj will read, so each error has its line and
/// column (tobj reports none): vertex data must be numbers that fit the
/// GPU's 32-bit floats, and each face index (1-based, or negative counting
/// back) must name a `v`, `vt` or `vn` line before it. Returns the text with
/// comments removed, which is what tobj reads.
fn check(path: &Path, text: &str) -> Result<String> {
    let mut counts = [0i64; 3]; // v, vt, vn
    let mut clean = String::with_capacity(text.len());
    let mut offset = 0;
    for line in text.split_inclusive('\n') {
        let start = offset;
        offset += line.len();
        let body = line.split('#').next().unwrap_or("");
        clean.push_str(body.trim_end_matches('\n'));
        clean.push('\n');
        let at = |word: &str| FileLoc::at_offset(path, text, start + substr_offset(line, word));
        let mut words = body.split_whitespace();
        let Some(keyword) = words.next() else {
            continue;
        };
        let args: Vec<&str> = words.collect();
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
        // v: x y z, optionally w or a colour; vt: u [v [w]]; vn: x y z.
        let (least, most) = [(3, 7), (1, 3), (3, 3)][slot];
        if args.len() < least || args.len() > most {
            return Err(Error::input(
                at(keyword),
                format!(
                    "{keyword} takes {least}{} numbers, found {}",
                    if most > least {
                        format!(" to {most}")
                    } else {
                        String::new()
                    },
                    args.len()
                ),
            ));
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
        counts[slot] += 1;
    }
    Ok(clean)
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
                ":1:1: v takes 3 to 7 numbers, found 2",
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
