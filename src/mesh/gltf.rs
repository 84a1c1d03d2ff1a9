//! glTF 2.0 meshes (`.gltf` with external or embedded buffers, `.glb`),
//! through the gltf crate: every triangle primitive of every mesh a node of
//! the default scene (or the first) places, in that node's world transform;
//! its material is the primitive's (`materials`). Point and line primitives
//! draw no surface and are left out.
//!
//! glTF's metallic-roughness materials become the lecture's model so, with
//! F0 = 0.04 x (1 - metallic) + baseColor x metallic (the reflectance at
//! normal incidence of the metallic workflow) and a highlight share
//! s = 1 - 0.75 x roughness:
//! - exponent = 2 / a^2 - 2 with a = roughness^2, the Blinn-Phong exponent
//!   of the same highlight width, within 1 to 1000: never below 1, so even
//!   the roughest surface keeps a highlight that fades with angle (an
//!   exponent of 0 would light every pixel with the full specular colour);
//! - specular = s x F0: the highlight of a rough surface spreads so wide
//!   that little of it stays a highlight;
//! - diffuse = baseColor x (1 - metallic) + (1 - s) x baseColor x metallic:
//!   what a rough metal reflects away from the highlight, spread as a
//!   diffuse term of its colour, so rough metals are mostly diffuse and
//!   mirror-smooth ones (s = 1) have no diffuse term;
//! - ambient = 0.3 x baseColor, about the ratio of the lecture's table
//!   (ruby, emerald 0.28; gold 0.33);
//! - emission = emissiveFactor.
//!
//! Textures are not used; `materials` lists them in a warning.

use std::path::Path;

use glam::{DMat3, DMat4, DVec3};

use super::file::{FileMaterials, Part};
use super::Geometry;
use crate::error::{Error, FileLoc, Result};
use crate::material::Material;

/// The most specular exponent a glTF roughness maps to.
const MAX_EXPONENT: f64 = 1000.0;

/// The least: a highlight that fades with angle, whatever the roughness.
const MIN_EXPONENT: f64 = 1.0;

/// The lecture's material for glTF's metallic-roughness factors (the
/// module's documentation gives the rule).
fn lecture_material(base: DVec3, metallic: f64, roughness: f64, emission: DVec3) -> Material {
    let a = roughness * roughness;
    let shininess = if a > 0.0 {
        (2.0 / (a * a) - 2.0).clamp(MIN_EXPONENT, MAX_EXPONENT)
    } else {
        MAX_EXPONENT
    };
    let f0 = DVec3::splat(0.04 * (1.0 - metallic)) + base * metallic;
    let share = 1.0 - 0.75 * roughness;
    Material {
        ambient: 0.3 * base,
        diffuse: base * (1.0 - metallic) + base * (metallic * (1.0 - share)),
        specular: f0 * share,
        emission,
        shininess,
        ..Material::default()
    }
}

/// A .glb's framing: the 12-byte header (magic, version 2, total length)
/// and chunks that fit, the first JSON; the offset of the first fault.
fn check_glb(bytes: &[u8]) -> std::result::Result<(), (usize, String)> {
    let u32_at = |at: usize| {
        bytes
            .get(at..at + 4)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)
    };
    if !bytes.starts_with(b"glTF") {
        return Err((0, "not a binary glTF file (no \"glTF\" magic)".into()));
    }
    match (u32_at(4), u32_at(8)) {
        (Some(2), Some(n)) if n == bytes.len() => {}
        (Some(2), Some(n)) => {
            return Err((
                8,
                format!("the header's length is {n}, the file's {}", bytes.len()),
            ))
        }
        (Some(v), _) => return Err((4, format!("GLB version {v}; only 2 is read"))),
        (None, _) => {
            return Err((
                bytes.len(),
                "the file ends inside the 12-byte header".into(),
            ))
        }
    }
    let mut at = 12;
    let mut first = true;
    while at < bytes.len() {
        let (Some(len), Some(kind)) = (u32_at(at), u32_at(at + 4)) else {
            return Err((at, "the file ends inside a chunk header".into()));
        };
        if first && kind != 0x4E4F534A {
            return Err((at + 4, "the first chunk is not JSON".into()));
        }
        if at + 8 + len > bytes.len() {
            return Err((
                at,
                format!("a chunk of {len} bytes runs past the end of the file"),
            ));
        }
        at += 8 + len;
        first = false;
    }
    if first {
        return Err((12, "no JSON chunk".into()));
    }
    Ok(())
}

/// For a file the gltf crate cannot read: "glTF 1.0 is not read" where its
/// `asset.version` says 1.x (its JSON differs from 2.0's in shape, so the
/// crate's own error names a type, not the cause).
fn older_version(path: &Path, bytes: &[u8], is_glb: bool) -> Option<Error> {
    let json = if is_glb {
        let len = u32::from_le_bytes(bytes.get(12..16)?.try_into().ok()?) as usize;
        bytes.get(20..20 + len)?
    } else {
        bytes
    };
    let value: ::gltf::json::Value = ::gltf::json::deserialize::from_slice(json).ok()?;
    let version = value.get("asset")?.get("version")?.as_str()?;
    version.starts_with("1.").then(|| {
        Error::input(
            FileLoc::file(path),
            format!(
                "asset.version is \"{}\": glTF 1.0 is not read; convert the file to glTF 2.0",
                version.escape_debug()
            ),
        )
    })
}

fn open(path: &Path) -> Result<::gltf::Gltf> {
    let bytes = crate::input::read_bytes(path, "glTF mesh", crate::input::MAX_MESH_BYTES)?;
    // By content: a .glb holding JSON text is read as JSON.
    let is_glb = bytes.starts_with(b"glTF")
        || (path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("glb"))
            && bytes.trim_ascii_start().first() != Some(&b'{'));
    if is_glb {
        check_glb(&bytes)
            .map_err(|(at, m)| Error::input(FileLoc::file(path), format!("byte {at}: {m}")))?;
    }
    let gltf = ::gltf::Gltf::from_slice_without_validation(&bytes).map_err(|e| {
        older_version(path, &bytes, is_glb).unwrap_or_else(|| located(path, &bytes, e))
    })?;
    // An extension the file requires changes what its data means: refused
    // by name before any accessor is read (Draco, meshopt compression and
    // quantized attributes among them).
    let required: Vec<&str> = gltf.document.extensions_required().collect();
    if !required.is_empty() {
        return Err(Error::input(
            FileLoc::file(path),
            format!(
                "the file requires the glTF extension(s) {} (extensionsRequired), which shadelab \
                 does not read: export it without them",
                required.join(", ")
            ),
        ));
    }
    // gltf's own validation indexes some arrays before it checks the
    // index (an out-of-range POSITION accessor panics), and its readers
    // slice buffers by the file's ranges: both are checked first.
    let root = gltf.document.as_json();
    check_ranges(root)
        .map_err(|m| Error::input(FileLoc::file(path), format!("invalid glTF: {m}")))?;
    let mut errors = Vec::new();
    ::gltf::json::validation::Validate::validate(
        root,
        root,
        ::gltf::json::Path::new,
        &mut |p, e| errors.push((p(), e)),
    );
    if !errors.is_empty() {
        return Err(located(path, &bytes, ::gltf::Error::Validation(errors)));
    }
    Ok(gltf)
}

/// Every index the readers follow names an element that exists, and every
/// accessor lies within its buffer view, every view within its buffer.
fn check_ranges(root: &::gltf::json::Root) -> std::result::Result<(), String> {
    let within = |what: String, index: usize, len: usize| {
        if index < len {
            Ok(())
        } else {
            Err(format!("{what} names {index}, but there are {len}"))
        }
    };
    use ::gltf::json::accessor::{ComponentType, Type};
    use ::gltf::json::validation::Checked::Valid;
    // What the reader reads: the accessor must hold it in a buffer view.
    let readable = |what: &str, a: usize, types: &[Type], components: &[ComponentType]| {
        let accessor = &root.accessors[a];
        if accessor.sparse.is_some() || accessor.buffer_view.is_none() {
            return Err(format!(
                "{what} is accessors[{a}], which has no buffer view or is sparse; those are not read"
            ));
        }
        let ok = matches!(&accessor.type_, Valid(t) if types.contains(t))
            && matches!(&accessor.component_type, Valid(c) if components.contains(&c.0));
        if ok {
            Ok(())
        } else {
            Err(format!(
                "{what} is accessors[{a}], of the wrong type (expected {types:?} of {components:?})"
            ))
        }
    };
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (k, p) in mesh.primitives.iter().enumerate() {
            let at = format!("meshes[{m}].primitives[{k}]");
            for (semantic, a) in &p.attributes {
                let name = match semantic {
                    Valid(s) => s.to_string(),
                    _ => "an attribute".into(),
                };
                let what = format!("{at}.attributes.{name}");
                within(what.clone(), a.value(), root.accessors.len())?;
                if matches!(name.as_str(), "POSITION" | "NORMAL") {
                    readable(&what, a.value(), &[Type::Vec3], &[ComponentType::F32])?;
                }
            }
            equal_counts(root, &at, p)?;
            if let Some(i) = &p.indices {
                let what = format!("{at}.indices");
                within(what.clone(), i.value(), root.accessors.len())?;
                readable(
                    &what,
                    i.value(),
                    &[Type::Scalar],
                    &[ComponentType::U8, ComponentType::U16, ComponentType::U32],
                )?;
            }
            if let Some(i) = &p.material {
                within(format!("{at}.material"), i.value(), root.materials.len())?;
            }
        }
    }
    // The node graph must be a forest, as the spec requires: no node with
    // two parents, and no scene root with one (so no cycle is reachable).
    let mut parent: Vec<Option<usize>> = vec![None; root.nodes.len()];
    for (n, node) in root.nodes.iter().enumerate() {
        if let Some(m) = &node.mesh {
            within(format!("nodes[{n}].mesh"), m.value(), root.meshes.len())?;
        }
        for c in node.children.iter().flatten() {
            within(format!("nodes[{n}].children"), c.value(), root.nodes.len())?;
            if let Some(p) = parent[c.value()].replace(n) {
                return Err(format!(
                    "nodes[{}] is a child of both nodes[{p}] and nodes[{n}]; nodes form a tree",
                    c.value()
                ));
            }
        }
    }
    for (i, scene) in root.scenes.iter().enumerate() {
        for n in &scene.nodes {
            within(format!("scenes[{i}].nodes"), n.value(), root.nodes.len())?;
            if let Some(p) = parent[n.value()] {
                return Err(format!(
                    "scenes[{i}] has nodes[{}] as a root, but it is a child of nodes[{p}]",
                    n.value()
                ));
            }
        }
    }
    if let Some(s) = &root.scene {
        within("scene".into(), s.value(), root.scenes.len())?;
    }
    for (v, view) in root.buffer_views.iter().enumerate() {
        let b = view.buffer.value();
        within(format!("bufferViews[{v}].buffer"), b, root.buffers.len())?;
        let end = view
            .byte_offset
            .map_or(0, |o| o.0)
            .saturating_add(view.byte_length.0);
        if end > root.buffers[b].byte_length.0 {
            return Err(format!(
                "bufferViews[{v}] ends at byte {end}, past its buffer's {}",
                root.buffers[b].byte_length.0
            ));
        }
    }
    for (a, accessor) in root.accessors.iter().enumerate() {
        let Some(v) = &accessor.buffer_view else {
            continue;
        };
        within(
            format!("accessors[{a}].bufferView"),
            v.value(),
            root.buffer_views.len(),
        )?;
        let (
            ::gltf::json::validation::Checked::Valid(c),
            ::gltf::json::validation::Checked::Valid(t),
        ) = (&accessor.component_type, &accessor.type_)
        else {
            continue; // reported by validation
        };
        let element = (c.0.size() * t.multiplicity()) as u64;
        let view = &root.buffer_views[v.value()];
        let stride = view.byte_stride.map_or(element, |s| s.0 as u64);
        if stride < element {
            return Err(format!(
                "accessors[{a}]: its buffer view's byteStride {stride} is less than its {element}-byte element"
            ));
        }
        let count = accessor.count.0;
        let end = accessor.byte_offset.map_or(0, |o| o.0).saturating_add(
            count
                .saturating_sub(1)
                .saturating_mul(stride)
                .saturating_add(element),
        );
        if count > 0 && end > view.byte_length.0 {
            return Err(format!(
                "accessors[{a}] ends at byte {end} of its buffer view, past its {}",
                view.byte_length.0
            ));
        }
    }
    Ok(())
}

/// A primitive's attributes all have POSITION's count, as glTF 2.0
/// requires (3.7.2.1: "All attribute accessors for a given primitive MUST
/// have the same count"): a longer NORMAL would be read past its vertices,
/// once for every node that places the mesh. (The accessors exist.)
fn equal_counts(
    root: &::gltf::json::Root,
    at: &str,
    p: &::gltf::json::mesh::Primitive,
) -> std::result::Result<(), String> {
    use ::gltf::json::validation::Checked::Valid;
    let count = |a: &::gltf::json::Index<::gltf::json::Accessor>| root.accessors[a.value()].count.0;
    let position = p
        .attributes
        .iter()
        .find(|(s, _)| matches!(s, Valid(::gltf::Semantic::Positions)))
        .map(|(_, a)| count(a));
    let Some(position) = position else {
        return Ok(()); // reported when the primitive is read
    };
    for (semantic, a) in &p.attributes {
        if count(a) != position {
            let name = match semantic {
                Valid(s) => s.to_string(),
                _ => "an attribute".into(),
            };
            return Err(format!(
                "{at}.attributes.{name} has {} entries, its POSITION {position}: a primitive's \
                 attributes must have equal counts",
                count(a)
            ));
        }
    }
    Ok(())
}

/// Bounds what the scene's nodes place, over every instance, before any is
/// read: the vertices of the attributes read (POSITION, NORMAL; three a
/// triangle of the budget) and the triangles.
fn check_placed_counts(
    path: &Path,
    placed: &[(::gltf::Node<'_>, DMat4)],
    triangle_limit: u64,
) -> Result<()> {
    let vertex_limit = 3 * triangle_limit;
    let (mut vertices, mut triangles) = (0u64, 0u64);
    for (node, _) in placed {
        let Some(mesh) = node.mesh() else { continue };
        for primitive in mesh.primitives().filter(|p| is_triangles(p.mode())) {
            let count = |s: ::gltf::Semantic| primitive.get(&s).map_or(0, |a| a.count());
            let read = count(::gltf::Semantic::Positions).max(count(::gltf::Semantic::Normals));
            let corners = match primitive.indices() {
                Some(a) => a.count(),
                None => count(::gltf::Semantic::Positions),
            };
            vertices = vertices.saturating_add(read as u64);
            triangles = triangles.saturating_add(triangle_count(primitive.mode(), corners) as u64);
        }
    }
    let over = |what: &str, most: u64| {
        Error::input(
            FileLoc::file(path),
            format!("the scene's nodes place more than {most} {what}, over the budget"),
        )
    };
    if vertices > vertex_limit {
        return Err(over("vertices", vertex_limit));
    }
    if triangles > triangle_limit {
        return Err(over("triangles", triangle_limit));
    }
    Ok(())
}

/// A glTF error with its place: line and column of a JSON syntax error,
/// the JSON path of an invalid value.
fn located(path: &Path, bytes: &[u8], e: ::gltf::Error) -> Error {
    match e {
        ::gltf::Error::Deserialize(json) if json.line() > 0 => {
            let message = format!("invalid glTF JSON: {json}");
            let message = message
                .rsplit_once(" at line ")
                .map_or(message.clone(), |(m, _)| m.to_string());
            // serde_json's column is 0 at the very start of a line.
            let (line, column) = (json.line(), json.column().max(1));
            if bytes.starts_with(b"glTF") {
                // The JSON chunk starts at byte 20: its line and column as
                // a byte offset in the file.
                let chunk = &bytes[20.min(bytes.len())..];
                let line_start: usize = chunk
                    .split_inclusive(|&b| b == b'\n')
                    .take(line - 1)
                    .map(<[u8]>::len)
                    .sum();
                let at = 20 + line_start + column - 1;
                Error::input(FileLoc::file(path), format!("byte {at}: {message}"))
            } else {
                let loc = FileLoc {
                    file: path.to_owned(),
                    line_col: Some((line, column)),
                };
                Error::input(loc, message)
            }
        }
        ::gltf::Error::Validation(errors) => {
            let list: Vec<String> = errors
                .iter()
                .take(3)
                .map(|(p, e)| format!("{}: {e}", p.as_str()))
                .collect();
            Error::input(
                FileLoc::file(path),
                format!("invalid glTF: {}", list.join("; ")),
            )
        }
        other => Error::input(FileLoc::file(path), format!("cannot read glTF: {other}")),
    }
}

/// The nodes of the default scene (or the first), each with its world transform.
fn placed_nodes(document: &::gltf::Document) -> Vec<(::gltf::Node<'_>, DMat4)> {
    let mut out = Vec::new();
    let mut stack: Vec<(::gltf::Node, DMat4)> = document
        .default_scene()
        .or_else(|| document.scenes().next())
        .map(|s| s.nodes().map(|n| (n, DMat4::IDENTITY)).collect())
        // A file with no scene: its root nodes.
        .unwrap_or_else(|| {
            let children: std::collections::HashSet<usize> = document
                .nodes()
                .flat_map(|n| n.children().map(|c| c.index()).collect::<Vec<_>>())
                .collect();
            document
                .nodes()
                .filter(|n| !children.contains(&n.index()))
                .map(|n| (n, DMat4::IDENTITY))
                .collect()
        });
    // `check_ranges` has made sure the nodes form a forest; each is still
    // visited at most once.
    let mut seen = vec![false; document.nodes().len()];
    while let Some((node, parent)) = stack.pop() {
        if std::mem::replace(&mut seen[node.index()], true) {
            continue;
        }
        let local = DMat4::from_cols_array_2d(&node.transform().matrix().map(|c| c.map(f64::from)));
        let world = parent * local;
        for child in node.children() {
            stack.push((child, world));
        }
        out.push((node, world));
    }
    out.sort_by_key(|(n, _)| n.index());
    out
}

fn is_triangles(mode: ::gltf::mesh::Mode) -> bool {
    use ::gltf::mesh::Mode;
    matches!(
        mode,
        Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
    )
}

/// Where a buffer's bytes are: a .glb's own chunk, a `data:` URI, or a
/// file (a relative URI, percent-decoded).
enum BufferSource {
    Blob,
    Data(String),
    File(std::path::PathBuf),
}

fn buffer_source(path: &Path, uri: Option<&str>) -> Result<BufferSource> {
    let Some(uri) = uri else {
        return Ok(BufferSource::Blob);
    };
    if let Some(data) = uri.strip_prefix("data:") {
        return Ok(BufferSource::Data(data.to_string()));
    }
    let decoded = percent_encoding::percent_decode_str(uri)
        .decode_utf8()
        .map_err(|_| {
            Error::input(
                FileLoc::file(path),
                format!("buffer URI \"{uri}\" is not percent-encoded UTF-8"),
            )
        })?;
    let base = path.parent().unwrap_or(Path::new(""));
    Ok(BufferSource::File(base.join(decoded.as_ref())))
}

/// Every buffer's bytes, each at least its byteLength; files are read as
/// every input is (`input::read_bytes`: regular files, a size limit).
fn buffers(path: &Path, gltf: &::gltf::Gltf) -> Result<Vec<Vec<u8>>> {
    use base64::Engine as _;
    let fail = |m: String| Error::input(FileLoc::file(path), m);
    gltf.document
        .buffers()
        .map(|b| {
            let uri = match b.source() {
                ::gltf::buffer::Source::Bin => None,
                ::gltf::buffer::Source::Uri(u) => Some(u),
            };
            let bytes = match buffer_source(path, uri)? {
                BufferSource::Blob => gltf.blob.clone().ok_or_else(|| {
                    fail(format!(
                        "buffers[{}] is the GLB chunk, but there is none",
                        b.index()
                    ))
                })?,
                BufferSource::Data(data) => {
                    let (_, encoded) = data.split_once(";base64,").ok_or_else(|| {
                        fail(format!(
                            "buffers[{}]: a data: URI must be base64",
                            b.index()
                        ))
                    })?;
                    base64::engine::general_purpose::STANDARD
                        .decode(encoded)
                        .map_err(|e| fail(format!("buffers[{}]: bad base64: {e}", b.index())))?
                }
                BufferSource::File(file) => {
                    crate::input::read_bytes(&file, "glTF buffer", crate::input::MAX_MESH_BYTES)
                        .map_err(|e| match e {
                            // A missing or unreadable buffer is the glTF file's fault.
                            Error::Io { path: p, source } => {
                                fail(format!("glTF buffer {}: {source}", p.display()))
                            }
                            other => other,
                        })?
                }
            };
            if bytes.len() < b.length() {
                return Err(fail(format!(
                    "buffers[{}] has {} bytes, its byteLength says {}",
                    b.index(),
                    bytes.len(),
                    b.length()
                )));
            }
            Ok(bytes)
        })
        .collect()
}

pub fn load(path: &Path) -> Result<Geometry> {
    let gltf = open(path)?;
    let buffers = buffers(path, &gltf)?;
    // Instancing can multiply a small file's vertices and triangles: bound
    // both before they are made (the scene budget's triangles, and three
    // vertices a triangle).
    let placed = placed_nodes(&gltf.document);
    check_placed_counts(path, &placed, super::budget::triangle_limit())?;
    let mut g = Geometry::default();
    let mut normals = Vec::new();
    let mut all_normals = true;
    for (node, world) in placed {
        let Some(mesh) = node.mesh() else { continue };
        let normal_matrix = DMat3::from_mat4(world).inverse().transpose();
        let mirrored = DMat3::from_mat4(world).determinant() < 0.0;
        for (k, primitive) in mesh.primitives().enumerate() {
            if !is_triangles(primitive.mode()) {
                continue;
            }
            let at = format!("mesh {} primitive {k}", mesh.index());
            let reader = primitive.reader(|b| buffers.get(b.index()).map(|d| &d[..]));
            let positions: Vec<DVec3> = reader
                .read_positions()
                .ok_or_else(|| Error::input(FileLoc::file(path), format!("{at} has no POSITION")))?
                .map(|p| world.transform_point3(DVec3::from(p.map(f64::from))))
                .collect();
            if let Some(p) = positions
                .iter()
                .find(|p| !p.is_finite() || p.abs().max_element() > f64::from(f32::MAX))
            {
                return Err(Error::input(
                    FileLoc::file(path),
                    format!("{at}: vertex {p} is not finite in the GPU's 32-bit floats"),
                ));
            }
            let n = positions.len() as u32;
            let list: Vec<u32> = match reader.read_indices() {
                Some(i) => i.into_u32().collect(),
                None => (0..n).collect(),
            };
            if let Some(i) = list.iter().find(|&&i| i >= n) {
                return Err(Error::input(
                    FileLoc::file(path),
                    format!("{at}: index {i} is out of range: {n} vertices"),
                ));
            }
            let triangles = triangulate(primitive.mode(), &list);
            let slot = primitive.material().index().map_or(0, |m| m as u32 + 1);
            let base = g.positions.len() as u32;
            for t in triangles {
                let t = if mirrored { [t[0], t[2], t[1]] } else { t };
                g.indices.extend(t.map(|i| base + i));
                g.parts.push(slot);
            }
            match reader.read_normals() {
                Some(ns) if all_normals => normals.extend(ns.map(|v| {
                    super::normalize_or_zero(normal_matrix * DVec3::from(v.map(f64::from)))
                })),
                _ => all_normals = false,
            }
            g.positions.extend(positions);
        }
    }
    if g.indices.is_empty() {
        return Err(Error::input(
            FileLoc::file(path),
            "glTF file has no triangles in its scene",
        ));
    }
    g.file_normals = (all_normals && normals.len() == g.positions.len()).then_some(normals);
    Ok(g)
}

/// A material's factors are within 0 to 1, as glTF defines them (so no
/// reflectance above 1, nor an infinite emission, reaches the GPU).
fn check_factors(path: &Path, m: &::gltf::Material) -> Result<()> {
    let pbr = m.pbr_metallic_roughness();
    let index = m.index().unwrap_or(0);
    let factors: [(&str, Vec<f32>); 4] = [
        (
            "pbrMetallicRoughness.baseColorFactor",
            pbr.base_color_factor().to_vec(),
        ),
        (
            "pbrMetallicRoughness.metallicFactor",
            vec![pbr.metallic_factor()],
        ),
        (
            "pbrMetallicRoughness.roughnessFactor",
            vec![pbr.roughness_factor()],
        ),
        ("emissiveFactor", m.emissive_factor().to_vec()),
    ];
    for (name, values) in factors {
        if let Some(v) = values.iter().find(|v| !(0.0..=1.0).contains(*v)) {
            return Err(Error::input(
                FileLoc::file(path),
                format!("invalid glTF: materials[{index}].{name} has {v}, outside 0 to 1"),
            ));
        }
    }
    Ok(())
}

/// How many triangles `triangulate` makes of `corners` indices.
fn triangle_count(mode: ::gltf::mesh::Mode, corners: usize) -> usize {
    use ::gltf::mesh::Mode;
    match mode {
        Mode::TriangleStrip | Mode::TriangleFan => corners.saturating_sub(2),
        _ => corners / 3,
    }
}

/// A primitive's triangles, counter-clockwise as glTF winds them.
fn triangulate(mode: ::gltf::mesh::Mode, list: &[u32]) -> Vec<[u32; 3]> {
    use ::gltf::mesh::Mode;
    match mode {
        Mode::TriangleStrip => (2..list.len())
            .map(|k| {
                if k % 2 == 0 {
                    [list[k - 2], list[k - 1], list[k]]
                } else {
                    [list[k - 1], list[k - 2], list[k]]
                }
            })
            .collect(),
        Mode::TriangleFan => (2..list.len())
            .map(|k| [list[0], list[k - 1], list[k]])
            .collect(),
        _ => list.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect(),
    }
}

/// The files a glTF file's buffers are in (external URIs; embedded data
/// and a .glb's own chunk are not files).
pub fn buffer_files(path: &Path) -> Result<Vec<std::path::PathBuf>> {
    let gltf = open(path)?;
    let mut files = Vec::new();
    for b in gltf.document.buffers() {
        if let ::gltf::buffer::Source::Uri(uri) = b.source() {
            if let BufferSource::File(f) = buffer_source(path, Some(uri))? {
                files.push(f);
            }
        }
    }
    Ok(files)
}

/// The file's materials, slot 0 the default (a primitive with none): slot
/// `m + 1` is the file's material `m`.
pub fn materials(path: &Path) -> Result<FileMaterials> {
    let gltf = open(path)?;
    let mut used = vec![false; gltf.document.materials().len() + 1];
    let mut not_surfaces = 0;
    for (node, _) in placed_nodes(&gltf.document) {
        for p in node.mesh().iter().flat_map(|m| m.primitives()) {
            if is_triangles(p.mode()) {
                used[p.material().index().map_or(0, |m| m + 1)] = true;
            } else {
                not_surfaces += 1;
            }
        }
    }
    let mut parts = vec![Part {
        name: "(no material)".into(),
        material: Material::default(),
        used: used[0],
    }];
    let mut textures = std::collections::BTreeSet::new();
    for m in gltf.document.materials() {
        let pbr = m.pbr_metallic_roughness();
        check_factors(path, &m)?;
        let [r, g, b, _] = pbr.base_color_factor().map(f64::from);
        let base = DVec3::new(r, g, b);
        let metallic = f64::from(pbr.metallic_factor()).clamp(0.0, 1.0);
        let roughness = f64::from(pbr.roughness_factor()).clamp(0.0, 1.0);
        let emission = DVec3::from(m.emissive_factor().map(f64::from));
        let index = m.index().unwrap_or(0);
        for (name, present) in [
            ("baseColorTexture", pbr.base_color_texture().is_some()),
            (
                "metallicRoughnessTexture",
                pbr.metallic_roughness_texture().is_some(),
            ),
            ("normalTexture", m.normal_texture().is_some()),
            ("occlusionTexture", m.occlusion_texture().is_some()),
            ("emissiveTexture", m.emissive_texture().is_some()),
        ] {
            if present {
                textures.insert(name);
            }
        }
        parts.push(Part {
            name: m
                .name()
                .map_or_else(|| format!("material {index}"), str::to_string),
            material: lecture_material(base, metallic, roughness, emission),
            used: used[index + 1],
        });
    }
    let mut warnings = Vec::new();
    if not_surfaces > 0 {
        warnings.push(format!(
            "{}: {not_surfaces} point or line primitive(s) not drawn (they have no surface to light)",
            path.display()
        ));
    }
    if !textures.is_empty() {
        warnings.push(format!(
            "{}: not used (shadelab has no textures): {}",
            path.display(),
            textures.into_iter().collect::<Vec<_>>().join(", ")
        ));
    }
    Ok(FileMaterials { parts, warnings })
}
