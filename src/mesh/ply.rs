//! PLY meshes, ASCII and binary (either byte order), through ply-rs-bw:
//! the `vertex` element's x, y, z (and nx, ny, nz when all three are
//! there), the `face` element's `vertex_indices` (or `vertex_index`) lists,
//! n-gons fanned into triangles. Errors give the line for ASCII files and
//! the byte offset for binary ones.

use std::io::Cursor;
use std::path::Path;

use glam::DVec3;
use ply_rs_bw::parser::{Parser, Reader};
use ply_rs_bw::ply::{DefaultElement, ElementDef, Encoding, Property, PropertyType, ScalarType};

use super::Geometry;
use crate::error::{Error, FileLoc, Result};

pub fn load(path: &Path) -> Result<Geometry> {
    let bytes = crate::input::read_bytes(path, "PLY mesh", crate::input::MAX_MESH_BYTES)?;
    let parser = Parser::<DefaultElement>::new();
    // A cursor reads no further ahead than the parser asks, so its position
    // at an error is where the error is.
    let mut reader = Reader::new(Cursor::new(bytes.as_slice()));
    let fail = |reader: &Reader<Cursor<&[u8]>>, binary: bool, e: &dyn std::fmt::Display| {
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
            Error::input(
                FileLoc {
                    file: path.to_owned(),
                    line_col: Some((reader.line().max(1), 1)),
                },
                message,
            )
        }
    };
    let header = parser
        .read_header(&mut reader)
        .map_err(|e| fail(&reader, false, &e))?;
    let binary = header.encoding != Encoding::Ascii;
    let header_at = |message: String| Error::input(FileLoc::file(path), message);
    // An element's place: its byte offset (binary) or line (ASCII).
    let located = |binary: bool, at: usize, message: String| {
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
    // Each face with where it is: its line (ASCII: one element a line) or
    // its byte offset (binary).
    let mut faces: Vec<(Vec<i64>, usize)> = Vec::new();
    let mut saw_vertex = false;
    // (the reader counts the line after the header as it ends it)
    let mut line = reader.line();
    for def in header.elements.values() {
        let start = reader.get_ref().position() as usize;
        let elements = parser
            .read_payload_for_element(&mut reader, def, &header)
            .map_err(|e| fail(&reader, binary, &e))?;
        match def.name.as_str() {
            "vertex" => {
                saw_vertex = true;
                for name in ["x", "y", "z"] {
                    if !def.properties.contains_key(name) {
                        return Err(header_at(format!(
                            "the vertex element has no property {name}"
                        )));
                    }
                }
                let has_normals = ["nx", "ny", "nz"]
                    .iter()
                    .all(|n| def.properties.contains_key(*n));
                let mut n = Vec::new();
                let mut offset = start;
                for (i, e) in elements.iter().enumerate() {
                    let get = |k: &str| scalar(&e[k]);
                    let p = DVec3::new(get("x"), get("y"), get("z"));
                    if let Some(v) = p
                        .to_array()
                        .into_iter()
                        .find(|v| !crate::scene::schema::fits_f32(*v))
                    {
                        let at = if binary { offset } else { line + i };
                        return Err(located(
                            binary,
                            at,
                            format!("vertex {i}: {v:e} is not finite in the GPU's 32-bit floats"),
                        ));
                    }
                    offset += binary_size(def, e);
                    g.positions.push(p);
                    if has_normals {
                        n.push(super::normalize_or_zero(DVec3::new(
                            get("nx"),
                            get("ny"),
                            get("nz"),
                        )));
                    }
                }
                normals = has_normals.then_some(n);
            }
            "face" => {
                let list = ["vertex_indices", "vertex_index"]
                    .into_iter()
                    .find(|k| def.properties.contains_key(*k))
                    .ok_or_else(|| {
                        header_at("the face element has no vertex_indices list".into())
                    })?;
                let mut offset = start;
                for (k, e) in elements.iter().enumerate() {
                    let face = indices(&e[list]).ok_or_else(|| {
                        header_at(format!(
                            "the face property {list} is not a list of integers"
                        ))
                    })?;
                    faces.push((face, if binary { offset } else { line + k }));
                    offset += binary_size(def, e);
                }
            }
            // Other elements (edges, materials, ...) are read past.
            _ => {}
        }
        line += elements.len();
    }
    if !saw_vertex {
        return Err(header_at("no vertex element".into()));
    }
    g.indices = fan(&faces, g.positions.len(), |at, m| located(binary, at, m))?;
    if g.indices.is_empty() {
        return Err(header_at("PLY file has no faces".into()));
    }
    g.file_normals = normals;
    Ok(g)
}

/// Faces (with where each is) fanned into triangles, each index checked
/// against the `count` vertices; `located` places an error at a face.
fn fan(
    faces: &[(Vec<i64>, usize)],
    count: usize,
    located: impl Fn(usize, String) -> Error,
) -> Result<Vec<u32>> {
    let mut indices = Vec::new();
    let count = count as i64;
    for (face, at) in faces {
        if face.len() < 3 {
            return Err(located(
                *at,
                format!(
                    "a face needs at least three vertices, this one has {}",
                    face.len()
                ),
            ));
        }
        if let Some(i) = face.iter().find(|&&i| i < 0 || i >= count) {
            return Err(located(
                *at,
                format!("face vertex index {i} is out of range: {count} vertices"),
            ));
        }
        for k in 1..face.len() - 1 {
            indices.extend([face[0], face[k], face[k + 1]].map(|i| i as u32));
        }
    }
    Ok(indices)
}

/// The bytes an element takes in a binary file.
fn binary_size(def: &ElementDef, e: &DefaultElement) -> usize {
    def.properties
        .values()
        .map(|p| match &p.data_type {
            PropertyType::Scalar(t) => scalar_size(t),
            PropertyType::List(count, item) => {
                let n = e.get(&p.name).map_or(0, list_len);
                scalar_size(count) + n * scalar_size(item)
            }
        })
        .sum()
}

fn list_len(p: &Property) -> usize {
    match p {
        Property::ListChar(v) => v.len(),
        Property::ListUChar(v) => v.len(),
        Property::ListShort(v) => v.len(),
        Property::ListUShort(v) => v.len(),
        Property::ListInt(v) => v.len(),
        Property::ListUInt(v) => v.len(),
        Property::ListFloat(v) => v.len(),
        Property::ListDouble(v) => v.len(),
        _ => 0,
    }
}

fn scalar_size(t: &ScalarType) -> usize {
    match t {
        ScalarType::Char | ScalarType::UChar => 1,
        ScalarType::Short | ScalarType::UShort => 2,
        ScalarType::Int | ScalarType::UInt | ScalarType::Float => 4,
        ScalarType::Double => 8,
    }
}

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

fn indices(p: &Property) -> Option<Vec<i64>> {
    Some(match p {
        Property::ListChar(v) => v.iter().map(|&i| i.into()).collect(),
        Property::ListUChar(v) => v.iter().map(|&i| i.into()).collect(),
        Property::ListShort(v) => v.iter().map(|&i| i.into()).collect(),
        Property::ListUShort(v) => v.iter().map(|&i| i.into()).collect(),
        Property::ListInt(v) => v.iter().map(|&i| i.into()).collect(),
        Property::ListUInt(v) => v.iter().map(|&i| i.into()).collect(),
        _ => return None,
    })
}
