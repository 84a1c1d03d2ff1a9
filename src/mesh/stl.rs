//! STL meshes, ASCII and binary. Read here rather than through a crate: the
//! STL crates report no position for an error, and both grammars are a few
//! lines. Facet normals are not used (exporters often leave them zero or
//! stale): corners are welded and smooth normals derived, as for any mesh
//! file without normals.
//!
//! A file is binary when its size is exactly 84 + 50 x its triangle count
//! (bytes 80..84); otherwise it is ASCII when it starts with `solid` (in
//! any case) and has no NUL byte in its first 512, and a binary file of the
//! wrong size if not. An ASCII file may hold several solids. Coordinates are
//! read as 32-bit floats, as every other format's are.

use std::path::Path;

use glam::DVec3;

use super::Geometry;
use crate::error::{Error, FileLoc, Result};

pub fn load(path: &Path) -> Result<Geometry> {
    let bytes = crate::input::read_bytes(path, "STL mesh", crate::input::MAX_MESH_BYTES)?;
    let binary_size = bytes
        .get(80..84)
        .map(|c| 84 + 50 * u64::from(u32::from_le_bytes([c[0], c[1], c[2], c[3]])));
    // A binary header may start with "solid" too; ASCII has no NUL bytes.
    let start = crate::input::skip_bom_bytes(&bytes).trim_ascii_start();
    let ascii_like = start.len() >= 5
        && start[..5].eq_ignore_ascii_case(b"solid")
        && !bytes[..bytes.len().min(512)].contains(&0);
    let g = if binary_size == Some(bytes.len() as u64) {
        let limit = super::budget::triangle_limit();
        let count = (bytes.len() as u64 - 84) / 50;
        if count > limit {
            return Err(Error::input(
                FileLoc::file(path),
                format!(
                    "byte 80: the header counts {count} triangles, over the budget of {limit} \
                     a scene may build here"
                ),
            ));
        }
        binary(path, &bytes)?
    } else if ascii_like {
        let text = String::from_utf8(bytes).map_err(|e| {
            let at = e.utf8_error().valid_up_to();
            let text = String::from_utf8_lossy(&e.into_bytes()[..at]).into_owned();
            Error::input(
                FileLoc::at_offset(path, &text, at),
                "an ASCII STL file must be UTF-8 text",
            )
        })?;
        ascii(path, crate::input::skip_bom(&text))?
    } else {
        return Err(match binary_size {
            None => Error::input(
                FileLoc::file(path),
                format!(
                    "byte {}: the file ends inside the 84-byte binary STL header",
                    bytes.len()
                ),
            ),
            Some(size) => Error::input(
                FileLoc::file(path),
                format!(
                    "byte {}: a binary STL whose header counts {} triangles has {size} bytes, this one {}",
                    bytes.len().min(size as usize),
                    (size - 84) / 50,
                    bytes.len()
                ),
            ),
        });
    };
    if g.indices.is_empty() {
        return Err(Error::input(FileLoc::file(path), "STL file has no facets"));
    }
    Ok(g)
}

fn binary(path: &Path, bytes: &[u8]) -> Result<Geometry> {
    let mut g = Geometry::default();
    for (t, record) in bytes[84..].chunks_exact(50).enumerate() {
        // 12 bytes of normal, then three corners of three f32 each.
        for corner in 0..3 {
            let at = 12 + 12 * corner;
            let f = |k: usize| {
                let b = &record[at + 4 * k..at + 4 * k + 4];
                f32::from_le_bytes([b[0], b[1], b[2], b[3]])
            };
            let p = [f(0), f(1), f(2)];
            if let Some(k) = p.iter().position(|v| !v.is_finite()) {
                return Err(Error::input(
                    FileLoc::file(path),
                    format!(
                        "byte {}: triangle {} has a coordinate that is not finite ({})",
                        84 + 50 * t + at + 4 * k,
                        t + 1,
                        p[k]
                    ),
                ));
            }
            g.indices.push(g.positions.len() as u32);
            g.positions.push(DVec3::from(p.map(f64::from)));
        }
    }
    Ok(g)
}

/// `solid`, then `facet normal x y z / outer loop / vertex x y z` (three) /
/// `endloop / endfacet` per triangle, then `endsolid`; keywords in any case.
fn ascii(path: &Path, text: &str) -> Result<Geometry> {
    let mut words = Words::new(text);
    let at = |offset: usize| FileLoc::at_offset(path, text, offset);
    let expect = |words: &mut Words, wanted: &str| -> Result<()> {
        match words.next() {
            Some((w, _)) if w.eq_ignore_ascii_case(wanted) => Ok(()),
            Some((w, offset)) => Err(Error::input(
                at(offset),
                format!("expected \"{wanted}\", found \"{w}\""),
            )),
            None => Err(Error::input(
                at(text.len()),
                format!("the file ends where \"{wanted}\" was expected"),
            )),
        }
    };
    let number = |words: &mut Words, what: &str| -> Result<f64> {
        match words.next() {
            // Read as the GPU's 32-bit floats, as OBJ coordinates are.
            Some((w, offset)) => match w.parse::<f32>() {
                Ok(v) if v.is_finite() => Ok(f64::from(v)),
                Ok(_) => Err(Error::input(
                    at(offset),
                    format!("{what}: {w} is not finite in the GPU's 32-bit floats"),
                )),
                Err(_) => Err(Error::input(
                    at(offset),
                    format!("{what}: \"{w}\" is not a number"),
                )),
            },
            None => Err(Error::input(
                at(text.len()),
                format!("the file ends inside a {what}"),
            )),
        }
    };
    let mut g = Geometry::default();
    // One or more solids, each `solid [name] facet... endsolid [name]`.
    expect(&mut words, "solid")?;
    words.skip_name();
    loop {
        match words.next() {
            Some((w, _)) if w.eq_ignore_ascii_case("endsolid") => {
                words.skip_name();
                match words.next() {
                    None => break,
                    Some((w, _)) if w.eq_ignore_ascii_case("solid") => {
                        words.skip_name();
                        continue;
                    }
                    Some((w, offset)) => {
                        return Err(Error::input(
                            at(offset),
                            format!("expected \"solid\" or the end of the file after \"endsolid\", found \"{w}\""),
                        ))
                    }
                }
            }
            Some((w, _)) if w.eq_ignore_ascii_case("facet") => {}
            Some((w, offset)) => {
                return Err(Error::input(
                    at(offset),
                    format!("expected \"facet\" or \"endsolid\", found \"{w}\""),
                ))
            }
            None => {
                return Err(Error::input(
                    at(text.len()),
                    "the file ends before \"endsolid\"",
                ))
            }
        }
        expect(&mut words, "normal")?;
        for _ in 0..3 {
            number(&mut words, "facet normal")?;
        }
        expect(&mut words, "outer")?;
        expect(&mut words, "loop")?;
        for _ in 0..3 {
            expect(&mut words, "vertex")?;
            let x = number(&mut words, "vertex")?;
            let y = number(&mut words, "vertex")?;
            let z = number(&mut words, "vertex")?;
            g.indices.push(g.positions.len() as u32);
            g.positions.push(DVec3::new(x, y, z));
        }
        expect(&mut words, "endloop")?;
        expect(&mut words, "endfacet")?;
    }
    Ok(g)
}

/// Whitespace-separated words with their byte offsets.
struct Words<'a> {
    text: &'a str,
    at: usize,
}

impl<'a> Words<'a> {
    fn new(text: &'a str) -> Self {
        Self { text, at: 0 }
    }

    fn next(&mut self) -> Option<(&'a str, usize)> {
        let rest = &self.text[self.at..];
        let start = self.at + (rest.len() - rest.trim_start().len());
        let len = self.text[start..]
            .find(char::is_whitespace)
            .unwrap_or(self.text.len() - start);
        self.at = start + len;
        (len > 0).then(|| (&self.text[start..start + len], start))
    }

    /// Skips a solid's name: the words up to the next keyword (`facet`,
    /// `endsolid`, `solid`) on its line, or the rest of the line.
    fn skip_name(&mut self) {
        let line_end = self.text[self.at..]
            .find('\n')
            .map_or(self.text.len(), |nl| self.at + nl);
        loop {
            let before = self.at;
            match self.next() {
                Some((w, offset))
                    if offset < line_end
                        && !["facet", "endsolid", "solid"]
                            .iter()
                            .any(|k| w.eq_ignore_ascii_case(k)) => {}
                _ => {
                    self.at = before;
                    return;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::testing::temp_file as write;

    const FACET: &str =
        "facet normal 0 0 1 outer loop vertex 0 0 0 vertex 1 0 0 vertex 0 1 0 endloop endfacet";

    #[test]
    fn a_leading_byte_order_mark_is_skipped() {
        let p = write(
            "bom.stl",
            &format!("\u{feff}solid a\n{FACET}\nendsolid a\n"),
        );
        assert_eq!(load(&p).unwrap().indices.len(), 3);
    }
}
