//! PLY meshes, ASCII and binary (either byte order), through ply-rs-bw:
//! the `vertex` element's x, y, z (and nx, ny, nz when all three are
//! there), the `face` element's `vertex_indices` (or `vertex_index`) lists,
//! n-gons fanned into triangles. Errors give the line for ASCII files and
//! the byte offset for binary ones.
//!
//! The header's counts are checked before any element is read: every
//! element has a property, its records fit in the bytes the file has left,
//! and the vertices and faces are within the triangle budget. Elements are
//! read into records of their own (`PlyVertex`, `PlyFace`), a few words
//! each, not into maps of named values.

use std::io::Cursor;
use std::path::Path;

use glam::DVec3;
use ply_rs_bw::parser::{Parser, Reader};
use ply_rs_bw::ply::{
    ElementDef, Encoding, Header, Property, PropertyAccess, PropertyType, ScalarType,
};

use super::Geometry;
use crate::error::{Error, FileLoc, Result};

/// The names a face's list of vertices goes by, preferred first.
const FACE_LISTS: [&str; 2] = ["vertex_indices", "vertex_index"];

/// A file whose header ends its lines with CR alone (old Mac tools write
/// them), with each lone CR made a line feed: in the header, and in an ASCII
/// file's body too (a binary body is left as it is). The same length, so
/// every offset keeps its place. `None` where there is no lone CR.
fn cr_line_ends(bytes: &[u8]) -> Option<Vec<u8>> {
    let lone = |b: &[u8], i: usize| b[i] == b'\r' && b.get(i + 1) != Some(&b'\n');
    let end = bytes
        .windows(10)
        .position(|w| w == b"end_header")
        .map_or(bytes.len(), |at| (at + 11).min(bytes.len()));
    if !(0..end).any(|i| lone(bytes, i)) {
        return None;
    }
    let ascii = bytes[..end].windows(12).any(|w| w == b"format ascii");
    let upto = if ascii { bytes.len() } else { end };
    let out = (0..bytes.len())
        .map(|i| {
            if i < upto && lone(bytes, i) {
                b'\n'
            } else {
                bytes[i]
            }
        })
        .collect();
    Some(out)
}

pub fn load(path: &Path) -> Result<Geometry> {
    let bytes = crate::input::read_bytes(path, "PLY mesh", crate::input::MAX_MESH_BYTES)?;
    // The header is text: a byte-order mark before it is no part of it.
    let bytes = crate::input::skip_bom_bytes(&bytes);
    let mended = cr_line_ends(bytes);
    let bytes = mended.as_deref().unwrap_or(bytes);
    // A cursor reads no further ahead than the parser asks, so its position
    // at an error is where the error is.
    let mut reader = Reader::new(Cursor::new(bytes));
    let fail = |reader: &Reader<Cursor<&[u8]>>, binary: bool, e: &dyn std::fmt::Display| {
        parse_error(path, reader, binary, e)
    };
    let header = Parser::<Skip>::new()
        .read_header(&mut reader)
        .map_err(|e| fail(&reader, false, &e))?;
    let binary = header.encoding != Encoding::Ascii;
    let payload = bytes.len() - reader.get_ref().position() as usize;
    check_header(
        path,
        bytes,
        &header,
        payload,
        super::budget::triangle_limit(),
    )?;
    // An element's place: its byte offset (binary) or line (ASCII).
    let located = |at: usize, message: String| {
        if binary {
            Error::input(FileLoc::file(path), format!("byte {at}: {message}"))
        } else {
            let loc = FileLoc {
                file: path.to_owned(),
                line_col: Some((at, 1)),
            };
            Error::input(loc, message)
        }
    };

    let mut g = Geometry::default();
    let mut normals: Option<Vec<DVec3>> = None;
    let mut faces: Vec<PlyFace> = Vec::new();
    let mut saw_vertex = false;
    // (the reader counts the line after the header as it ends it)
    let mut line = reader.line();
    for def in header.elements.values() {
        let start = reader.get_ref().position() as usize;
        // Each record's place: its line (ASCII: one a line) or its offset.
        let mut offset = start;
        let fixed = fixed_size(def);
        let mut place = |k: usize, list_bytes: usize| {
            let at = if binary { offset } else { line + k };
            offset += fixed + list_bytes;
            at
        };
        let count = match def.name.as_str() {
            "vertex" => {
                saw_vertex = true;
                header_has(path, bytes, def, &["x", "y", "z"])?;
                let vertices = Parser::<PlyVertex>::new()
                    .read_payload_for_element(&mut reader, def, &header)
                    .map_err(|e| fail(&reader, binary, &e))?;
                let has_normals = has_properties(def, 3, 3);
                let (has_uvs, has_colors) =
                    (has_properties(def, UV, 2), has_properties(def, RGB, 3));
                let mut n = Vec::with_capacity(if has_normals { vertices.len() } else { 0 });
                g.positions.reserve_exact(vertices.len());
                for (i, v) in vertices.iter().enumerate() {
                    let at = place(i, v.list_bytes as usize);
                    let p = DVec3::from_slice(&v.values[..3]);
                    if let Some(x) = v.values[..3]
                        .iter()
                        .find(|x| !crate::scene::schema::fits_f32(**x))
                    {
                        return Err(located(
                            at,
                            format!("vertex {i}: {x:e} is not finite in the GPU's 32-bit floats"),
                        ));
                    }
                    g.positions.push(p);
                    if has_normals {
                        n.push(super::normalize_or_zero(DVec3::from_slice(&v.values[3..6])));
                    }
                    if has_uvs {
                        // PLY's v grows up the image (as OBJ's); Vulkan's down it.
                        let (u, t) = (v.values[UV], 1.0 - v.values[UV + 1]);
                        if !(crate::scene::schema::fits_f32(u) && crate::scene::schema::fits_f32(t))
                        {
                            return Err(located(
                                at,
                                format!("vertex {i}: texture coordinate ({u}, {t}) is not finite in the GPU's 32-bit floats"),
                            ));
                        }
                        g.uvs.push(glam::DVec2::new(u, t));
                    }
                    if has_colors {
                        g.colors
                            .push(super::quantize_color(DVec3::from_slice(&v.values[RGB..])));
                    }
                }
                normals = has_normals.then_some(n);
                vertices.len()
            }
            "face" => {
                let list = FACE_LISTS
                    .into_iter()
                    .find(|k| def.properties.contains_key(*k))
                    .ok_or_else(|| {
                        header_error(path, bytes, def, "has no vertex_indices list".into())
                    })?;
                faces = Parser::<PlyFace>::new()
                    .read_payload_for_element(&mut reader, def, &header)
                    .map_err(|e| fail(&reader, binary, &e))?;
                for (k, face) in faces.iter_mut().enumerate() {
                    if face.not_integers {
                        return Err(header_error(
                            path,
                            bytes,
                            def,
                            format!("has {list}, but not as a list of integers"),
                        ));
                    }
                    face.at = place(k, face.list_bytes as usize);
                }
                faces.len()
            }
            // Other elements (edges, materials, ...) are read past.
            _ => Parser::<Skip>::new()
                .read_payload_for_element(&mut reader, def, &header)
                .map_err(|e| fail(&reader, binary, &e))?
                .len(),
        };
        line += count;
    }
    if !saw_vertex {
        return Err(Error::input(FileLoc::file(path), "no vertex element"));
    }
    let limit = super::budget::triangle_limit();
    g.indices = fan(&faces, g.positions.len(), limit).map_err(|e| match e {
        Fan::At(at, m) => located(at, m),
        Fan::Budget(m) => match header.elements.values().find(|d| d.name == "face") {
            Some(def) => header_error(path, bytes, def, m),
            None => Error::input(FileLoc::file(path), m),
        },
    })?;
    if g.indices.is_empty() {
        return Err(Error::input(FileLoc::file(path), "PLY file has no faces"));
    }
    g.file_normals = normals;
    Ok(g)
}

/// A ply-rs-bw error where the reader stopped: its byte offset (binary)
/// or line (ASCII).
fn parse_error(
    path: &Path,
    reader: &Reader<Cursor<&[u8]>>,
    binary: bool,
    e: &dyn std::fmt::Display,
) -> Error {
    // ply-rs-bw's messages add the offending line on later lines.
    let message = e.to_string();
    let message = message.lines().next().unwrap_or("").trim().to_string();
    let message = message
        .split_once(": ")
        .filter(|(head, _)| head.starts_with("Line "))
        .map_or(message.clone(), |(_, rest)| rest.to_string());
    if binary {
        Error::input(
            FileLoc::file(path),
            format!("byte {}: {message}", reader.get_ref().position()),
        )
    } else {
        let loc = FileLoc {
            file: path.to_owned(),
            line_col: Some((reader.line().max(1), 1)),
        };
        Error::input(loc, message)
    }
}

/// The header line that declares `def` (`element NAME COUNT`).
fn element_line(bytes: &[u8], def: &ElementDef) -> Option<usize> {
    let header = bytes
        .split(|&b| b == b'\n')
        .take_while(|l| l.trim_ascii() != b"end_header");
    for (n, l) in header.enumerate() {
        let mut words = l.split(u8::is_ascii_whitespace).filter(|w| !w.is_empty());
        if words.next() == Some(b"element") && words.next() == Some(def.name.as_bytes()) {
            return Some(n + 1);
        }
    }
    None
}

/// An error about an element, at the header line that declares it.
fn header_error(path: &Path, bytes: &[u8], def: &ElementDef, message: String) -> Error {
    let loc = FileLoc {
        file: path.to_owned(),
        line_col: element_line(bytes, def).map(|l| (l, 1)),
    };
    Error::input(loc, format!("element {}: {message}", def.name))
}

/// `def` has every one of `names` among its properties.
fn header_has(path: &Path, bytes: &[u8], def: &ElementDef, names: &[&str]) -> Result<()> {
    match names.iter().find(|n| !def.properties.contains_key(**n)) {
        Some(name) => Err(header_error(
            path,
            bytes,
            def,
            format!("has no property {name}"),
        )),
        None => Ok(()),
    }
}

/// The header's counts, before any element is read: an element has a
/// property (a record of none takes no bytes, so any count of them would
/// fit), its records fit in the `payload` bytes the elements before it
/// leave (each at least `record_minimum`), and the vertices (three a
/// triangle) and faces (a triangle or more each) are within `limit`.
fn check_header(
    path: &Path,
    bytes: &[u8],
    header: &Header,
    payload: usize,
    limit: u64,
) -> Result<()> {
    let binary = header.encoding != Encoding::Ascii;
    let mut left = payload as u64;
    for def in header.elements.values() {
        if def.properties.is_empty() {
            return Err(header_error(path, bytes, def, "has no properties".into()));
        }
        let count = def.count as u64;
        let bound = match def.name.as_str() {
            "vertex" => Some((3 * limit, "vertices")),
            "face" => Some((limit, "faces (a triangle or more each)")),
            _ => None,
        };
        if let Some((most, what)) = bound.filter(|&(most, _)| count > most) {
            return Err(header_error(
                path,
                bytes,
                def,
                format!(
                    "{count} {what} are over the budget of {most} a scene may build here \
                     ({limit} triangles)"
                ),
            ));
        }
        let each = record_minimum(def, binary);
        let need = count.saturating_mul(each);
        if need > left {
            return Err(header_error(
                path,
                bytes,
                def,
                format!(
                    "{count} records of at least {each} bytes need {need} bytes, but the file \
                     has {left} left for them"
                ),
            ));
        }
        left -= need;
    }
    Ok(())
}

/// The fewest bytes a record of `def` takes: binary, its scalars and its
/// lists' counts (a list may be empty); ASCII, a character and a space or
/// line end for each value.
fn record_minimum(def: &ElementDef, binary: bool) -> u64 {
    if binary {
        fixed_size(def) as u64
    } else {
        2 * def.properties.len() as u64
    }
}

/// Why the faces could not be fanned: a face's fault, at its place, or
/// too many triangles for the budget.
enum Fan {
    At(usize, String),
    Budget(String),
}

/// Faces (with where each is) fanned into triangles, each index checked
/// against the `count` vertices; the triangles they make are counted
/// against `limit` before any is made.
fn fan(faces: &[PlyFace], count: usize, limit: u64) -> std::result::Result<Vec<u32>, Fan> {
    let triangles: u64 = faces.iter().map(|f| f.len().saturating_sub(2) as u64).sum();
    if triangles > limit {
        return Err(Fan::Budget(format!(
            "the faces make {triangles} triangles, over the budget of {limit} a scene may build here"
        )));
    }
    let mut indices = Vec::with_capacity(3 * triangles as usize);
    let count = count as i64;
    for face in faces {
        let at = &face.at;
        let corners = face.corners();
        if face.len() < 3 {
            return Err(Fan::At(
                *at,
                format!(
                    "a face needs at least three vertices, this one has {}",
                    face.len()
                ),
            ));
        }
        if let Some(i) = corners.clone().find(|&i| i < 0 || i >= count) {
            return Err(Fan::At(
                *at,
                format!("face vertex index {i} is out of range: {count} vertices"),
            ));
        }
        let mut corners = corners.map(|i| i as u32);
        let (Some(first), Some(mut previous)) = (corners.next(), corners.next()) else {
            continue;
        };
        for next in corners {
            indices.extend([first, previous, next]);
            previous = next;
        }
    }
    Ok(indices)
}

/// The bytes of a binary record of `def` besides its lists' items: its
/// scalars and its lists' counts.
fn fixed_size(def: &ElementDef) -> usize {
    def.properties
        .values()
        .map(|p| match &p.data_type {
            PropertyType::Scalar(t) | PropertyType::List(t, _) => scalar_size(t),
        })
        .sum()
}

fn scalar_size(t: &ScalarType) -> usize {
    match t {
        ScalarType::Char | ScalarType::UChar => 1,
        ScalarType::Short | ScalarType::UShort => 2,
        ScalarType::Int | ScalarType::UInt | ScalarType::Float => 4,
        ScalarType::Double => 8,
    }
}

/// A scalar's value (NaN for a list, which the finite check refuses).
fn scalar(p: &Property) -> f64 {
    match *p {
        Property::Char(v) => v.into(),
        Property::UChar(v) => v.into(),
        Property::Short(v) => v.into(),
        Property::UShort(v) => v.into(),
        Property::Int(v) => v.into(),
        Property::UInt(v) => v.into(),
        Property::Float(v) => v.into(),
        Property::Double(v) => v,
        _ => f64::NAN,
    }
}

/// A list's items as integers (`None` for floats or a scalar), and the
/// bytes they take in a binary file.
fn integers(p: Property) -> (Option<Vec<i64>>, usize) {
    fn widen<T: Into<i64>>(v: Vec<T>, size: usize) -> (Option<Vec<i64>>, usize) {
        let bytes = v.len() * size;
        (Some(v.into_iter().map(Into::into).collect()), bytes)
    }
    match p {
        Property::ListChar(v) => widen(v, 1),
        Property::ListUChar(v) => widen(v, 1),
        Property::ListShort(v) => widen(v, 2),
        Property::ListUShort(v) => widen(v, 2),
        Property::ListInt(v) => widen(v, 4),
        Property::ListUInt(v) => widen(v, 4),
        Property::ListFloat(v) => (None, v.len() * 4),
        Property::ListDouble(v) => (None, v.len() * 8),
        _ => (None, 0),
    }
}

/// The bytes a list property's items take in a binary file (0 for a scalar).
fn list_bytes(p: &Property) -> usize {
    match p {
        Property::ListChar(v) => v.len(),
        Property::ListUChar(v) => v.len(),
        Property::ListShort(v) => 2 * v.len(),
        Property::ListUShort(v) => 2 * v.len(),
        Property::ListInt(v) => 4 * v.len(),
        Property::ListUInt(v) => 4 * v.len(),
        Property::ListFloat(v) => 4 * v.len(),
        Property::ListDouble(v) => 8 * v.len(),
        _ => 0,
    }
}

/// A vertex record: x, y, z, nx, ny, nz, the texture coordinate u, v and
/// the colour r, g, b in 0..1 (0 where absent), and the bytes its list
/// properties took (for the next record's offset).
struct PlyVertex {
    values: [f64; 11],
    list_bytes: u32,
}

/// Each of `PlyVertex::values`' names (the texture coordinate's and the
/// colour's as exporters spell them).
const VERTEX_PROPERTIES: [&[&str]; 11] = [
    &["x"],
    &["y"],
    &["z"],
    &["nx"],
    &["ny"],
    &["nz"],
    &["u", "s", "texture_u", "texture_s"],
    &["v", "t", "texture_v", "texture_t"],
    &["red", "diffuse_red"],
    &["green", "diffuse_green"],
    &["blue", "diffuse_blue"],
];

/// Where a vertex's texture coordinate and colour are in `values`.
const UV: usize = 6;
const RGB: usize = 8;

/// Whether `def` has the properties of `values[first..first + n]`.
fn has_properties(def: &ElementDef, first: usize, n: usize) -> bool {
    VERTEX_PROPERTIES[first..first + n]
        .iter()
        .all(|names| names.iter().any(|n| def.properties.contains_key(*n)))
}

impl PropertyAccess for PlyVertex {
    fn new() -> Self {
        PlyVertex {
            values: [0.0; 11],
            list_bytes: 0,
        }
    }

    fn set_property(&mut self, name: &str, p: Property) -> ply_rs_bw::ply::PropertyAccessResult {
        let slot = VERTEX_PROPERTIES
            .iter()
            .position(|names| names.contains(&name));
        match slot {
            // Colours as integers are 0..255 (16-bit ones 0..65535).
            Some(k) if k >= RGB => {
                self.values[k] = match p {
                    Property::UShort(v) => f64::from(v) / 65535.0,
                    Property::Float(_) | Property::Double(_) => scalar(&p),
                    _ => scalar(&p) / 255.0,
                }
            }
            Some(k) => self.values[k] = scalar(&p),
            None => self.list_bytes = self.list_bytes.saturating_add(list_bytes(&p) as u32),
        }
        ply_rs_bw::ply::PropertyAccessResult::Set
    }
}

/// A face record: its corners (the first three in place, any more beside),
/// whether its vertex list was not of integers, the bytes its lists took,
/// and its place (line or byte offset, once read).
struct PlyFace {
    first: [i64; 3],
    more: Vec<i64>,
    at: usize,
    len: u32,
    list_bytes: u32,
    /// Which of `FACE_LISTS` the corners came from (a later, preferred
    /// name replaces an earlier one).
    from: Option<u8>,
    not_integers: bool,
}

impl PlyFace {
    fn len(&self) -> usize {
        self.len as usize
    }

    fn corners(&self) -> impl Iterator<Item = i64> + Clone + '_ {
        let inline = self.len().min(3);
        self.first[..inline].iter().chain(&self.more).copied()
    }
}

impl PropertyAccess for PlyFace {
    fn new() -> Self {
        PlyFace {
            first: [0; 3],
            more: Vec::new(),
            at: 0,
            len: 0,
            from: None,
            not_integers: false,
            list_bytes: 0,
        }
    }

    fn set_property(&mut self, name: &str, p: Property) -> ply_rs_bw::ply::PropertyAccessResult {
        let which = FACE_LISTS.iter().position(|n| *n == name).map(|w| w as u8);
        let bytes = list_bytes(&p) as u32;
        self.list_bytes = self.list_bytes.saturating_add(bytes);
        if let Some(which) = which.filter(|&w| self.from.is_none_or(|f| w <= f)) {
            self.from = Some(which);
            let (list, _) = integers(p);
            match list {
                Some(list) => {
                    self.len = list.len() as u32;
                    let inline = list.len().min(3);
                    self.first[..inline].copy_from_slice(&list[..inline]);
                    self.more = list[inline..].to_vec();
                    self.not_integers = false;
                }
                None => self.not_integers = true,
            }
        }
        ply_rs_bw::ply::PropertyAccessResult::Set
    }
}

/// A record read past: it keeps nothing.
struct Skip;

impl PropertyAccess for Skip {
    fn new() -> Self {
        Skip
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::testing::temp_file as write;

    fn write_bytes(name: &str, bytes: &[u8]) -> std::path::PathBuf {
        let p = write(name, "");
        std::fs::write(&p, bytes).unwrap();
        p
    }

    /// Lines ended by CR alone are lines, in an ASCII file's header and
    /// body and in a binary file's header, as with LF and CR LF.
    #[test]
    fn cr_only_line_ends_are_read() {
        let header = |format: &str| {
            format!(
                "ply\rformat {format} 1.0\relement vertex 3\rproperty float x\rproperty float y\r\
                 property float z\relement face 1\rproperty list uchar int vertex_indices\rend_header\r"
            )
        };
        let ascii = format!("{}0 0 0\r1 0 0\r0 1 0\r3 0 1 2\r", header("ascii"));
        let g = load(&write_bytes("cr.ply", ascii.as_bytes())).unwrap();
        assert_eq!((g.positions.len(), g.indices.len()), (3, 3));
        let mut binary = header("binary_little_endian").into_bytes();
        for v in [[0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
            for c in v {
                binary.extend(c.to_le_bytes());
            }
        }
        binary.push(3);
        for i in [0i32, 1, 2] {
            binary.extend(i.to_le_bytes());
        }
        let g = load(&write_bytes("cr-binary.ply", &binary)).unwrap();
        assert_eq!(g.positions[1], DVec3::X);
        assert_eq!(g.indices.len(), 3);
    }

    /// A sweep's 75-byte file: an element of no properties, 10^11 of
    /// them, ran for 14 s to 7 GB; refused at its header line.
    #[test]
    fn an_element_with_no_properties_is_refused_at_its_line() {
        for format in ["binary_little_endian", "ascii"] {
            let text =
                format!("ply\nformat {format} 1.0\nelement vertex 100000000000\nend_header\n");
            let p = write(&format!("noprop-{format}.ply"), &text);
            let e = load(&p).unwrap_err().to_string();
            assert!(
                e.contains(&format!(
                    "noprop-{format}.ply:3:1: element vertex: has no properties"
                )),
                "{e}"
            );
        }
    }

    /// Counts the file's bytes cannot hold, or over the budget, are
    /// refused from the header before a record is read.
    #[test]
    fn header_counts_are_checked_against_the_bytes_and_the_budget() {
        let header = |format: &str, vertices: u64, faces: u64| {
            format!(
                "ply\nformat {format} 1.0\nelement vertex {vertices}\nproperty float x\nproperty float y\n\
                 property float z\nelement face {faces}\nproperty list uchar int vertex_indices\nend_header\n"
            )
        };
        let mut b = header("binary_little_endian", 3, 1).into_bytes();
        for v in [0f32, 0., 0., 1., 0., 0., 0., 1., 0.] {
            b.extend(v.to_le_bytes());
        }
        b.push(3);
        for i in [0i32, 1, 2] {
            b.extend(i.to_le_bytes());
        }
        let p = write_bytes("fits.ply", &b);
        assert_eq!(load(&p).unwrap().indices, [0, 1, 2]);
        let big = header("binary_little_endian", 3, 400_000_000).into_bytes();
        let mut big = [big, b[b.len() - 49..].to_vec()].concat();
        let p = write_bytes("many-faces.ply", &big);
        let e = load(&p).unwrap_err().to_string();
        assert!(
            e.contains("many-faces.ply:7:1: element face: 400000000 faces"),
            "{e}"
        );
        big = [
            header("binary_little_endian", 3, 20).into_bytes(),
            b[b.len() - 49..].to_vec(),
        ]
        .concat();
        let p = write_bytes("short-faces.ply", &big);
        let e = load(&p).unwrap_err().to_string();
        assert!(
            e.contains("short-faces.ply:7:1: element face: 20 records of at least 1 bytes need 20 bytes, but the file has 13 left"),
            "{e}"
        );
        let text = header("ascii", 1_000_000, 0);
        let p = write("ascii-short.ply", &format!("{text}0 0 0\n"));
        let e = load(&p).unwrap_err().to_string();
        assert!(
            e.contains("ascii-short.ply:3:1: element vertex: 1000000 records of at least 6 bytes"),
            "{e}"
        );
        let p = write(
            "bom.ply",
            &format!(
                "\u{feff}{}0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
                header("ascii", 3, 1)
            ),
        );
        assert_eq!(load(&p).unwrap().indices, [0, 1, 2]);
    }

    /// The triangles n-gons make are counted before any is made.
    #[test]
    fn fanned_triangles_are_counted_against_the_budget_first() {
        let face = |n: usize| PlyFace {
            len: n as u32,
            more: (3..n as i64).collect(),
            ..PlyFace {
                first: [0, 1, 2],
                ..PlyFace::new()
            }
        };
        let faces = [face(5), PlyFace { at: 1, ..face(4) }];
        assert_eq!(fan(&faces, 5, 5).ok().map(|i| i.len()), Some(15));
        assert!(matches!(fan(&faces, 5, 4), Err(Fan::Budget(_))));
        assert!(matches!(fan(&faces, 4, 5), Err(Fan::At(0, _))));
    }
}
