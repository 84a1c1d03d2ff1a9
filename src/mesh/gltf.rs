//! glTF 2.0 meshes (`.gltf` with external or embedded buffers, `.glb`),
//! through the gltf crate's document: every triangle primitive of every
//! mesh a node of the default scene (or the first) places, in that node's
//! world transform, or a skinned mesh in its joints' rest pose; its
//! material is the primitive's (`materials`). Attributes are read by
//! `accessor` (quantized and sparse ones too), with morph targets at their
//! default weights. Point and line primitives draw no surface and are
//! left out.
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
//! The base colour texture is the material's diffuse map (`crate::texture`,
//! with the file's sampler), read with the texture coordinates it names,
//! and the emissive texture its emission map where it reads the same;
//! COLOR_0 gives vertex colours. The other textures (metallic-roughness,
//! normal, occlusion) are not used; `materials` lists them in a warning.

use std::path::Path;

use glam::{DMat3, DMat4, DVec3};

mod accessor;

use super::file::{FileMaterials, Part};
use super::Geometry;
use crate::error::{Error, FileLoc, Result};
use crate::material::Material;
use crate::texture::{Filter, Sampler, Source, TextureRef, Wrap};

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
    let gltf = match ::gltf::Gltf::from_slice_without_validation(&bytes) {
        Ok(gltf) => gltf,
        // A scene may leave out its nodes (glTF 2.0 makes `nodes` optional;
        // the gltf crate requires it): read as an empty scene.
        Err(::gltf::Error::Deserialize(e))
            if e.to_string().starts_with("missing field `nodes`") =>
        {
            with_scene_nodes(&bytes, is_glb)
                .ok_or_else(|| located(path, &bytes, ::gltf::Error::Deserialize(e)))?
        }
        Err(e) => {
            return Err(
                older_version(path, &bytes, is_glb).unwrap_or_else(|| located(path, &bytes, e))
            )
        }
    };
    // An extension the file requires changes what its data means: refused
    // by name before any accessor is read (Draco, meshopt compression and
    // quantized attributes among them).
    // KHR_mesh_quantization only widens the attributes' component types,
    // which `accessor` reads.
    let required: Vec<&str> = gltf
        .document
        .extensions_required()
        .filter(|e| *e != "KHR_mesh_quantization")
        .collect();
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
        &mut |p, e| {
            // The one extension a file may require (the others are refused
            // above), which the gltf crate does not know.
            let path = p();
            if !path.as_str().starts_with("extensionsRequired") {
                errors.push((path, e));
            }
        },
    );
    if !errors.is_empty() {
        return Err(located(path, &bytes, ::gltf::Error::Validation(errors)));
    }
    Ok(gltf)
}

/// The file's glTF with `"nodes": []` given to each scene without it
/// (`None` if it still does not read).
fn with_scene_nodes(bytes: &[u8], is_glb: bool) -> Option<::gltf::Gltf> {
    let (json, blob) = if is_glb {
        let glb = ::gltf::Glb::from_slice(bytes).ok()?;
        (
            glb.json.into_owned(),
            glb.bin.map(std::borrow::Cow::into_owned),
        )
    } else {
        (bytes.to_vec(), None)
    };
    let mut value: ::gltf::json::Value = ::gltf::json::deserialize::from_slice(&json).ok()?;
    for scene in value.get_mut("scenes")?.as_array_mut()? {
        if let Some(scene) = scene.as_object_mut() {
            scene
                .entry("nodes")
                .or_insert_with(|| ::gltf::json::Value::Array(Vec::new()));
        }
    }
    let root: ::gltf::json::Root = ::gltf::json::deserialize::from_value(value).ok()?;
    Some(::gltf::Gltf {
        document: ::gltf::Document::from_json_without_validation(root),
        blob,
    })
}

/// Every index the readers follow names an element that exists, and every
/// accessor lies within its buffer view, every view within its buffer.
fn check_ranges(root: &::gltf::json::Root) -> std::result::Result<(), String> {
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
                attribute_readable(root, &what, &name, a.value())?;
            }
            for (t, target) in p.targets.iter().flatten().enumerate() {
                for (name, a) in [("POSITION", &target.positions), ("NORMAL", &target.normals)] {
                    if let Some(a) = a {
                        let what = format!("{at}.targets[{t}].{name}");
                        within(what.clone(), a.value(), root.accessors.len())?;
                        attribute_readable(root, &what, "target", a.value())?;
                    }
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
    check_skins(root)?;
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

/// `index` names one of the `len` elements `what` may name.
fn within(what: String, index: usize, len: usize) -> std::result::Result<(), String> {
    if index < len {
        Ok(())
    } else {
        Err(format!("{what} names {index}, but there are {len}"))
    }
}

/// Every skin's joints are nodes and its inverse bind matrices MAT4 of
/// FLOAT, and every node's skin exists.
fn check_skins(root: &::gltf::json::Root) -> std::result::Result<(), String> {
    use ::gltf::json::accessor::{ComponentType, Type};
    for (k, skin) in root.skins.iter().enumerate() {
        for j in &skin.joints {
            within(format!("skins[{k}].joints"), j.value(), root.nodes.len())?;
        }
        if let Some(m) = &skin.inverse_bind_matrices {
            let what = format!("skins[{k}].inverseBindMatrices");
            within(what.clone(), m.value(), root.accessors.len())?;
            if !accessor::is(root, m.value(), &[Type::Mat4], &[ComponentType::F32]) {
                return Err(format!("{what} is not MAT4 of FLOAT"));
            }
            accessor::check(root, m.value())?;
        }
    }
    for (n, node) in root.nodes.iter().enumerate() {
        if let Some(s) = &node.skin {
            within(format!("nodes[{n}].skin"), s.value(), root.skins.len())?;
        }
    }
    Ok(())
}

/// An attribute (or a morph target's) of a type shadelab reads, as glTF
/// 2.0 and KHR_mesh_quantization allow them, its sparse storage in range.
/// Attributes shadelab does not use are not checked.
fn attribute_readable(
    root: &::gltf::json::Root,
    what: &str,
    name: &str,
    a: usize,
) -> std::result::Result<(), String> {
    use ::gltf::json::accessor::{ComponentType as C, Type as T};
    let (types, components): (&[T], &[C]) = match name {
        "POSITION" | "target" => (&[T::Vec3], &[C::F32, C::I8, C::U8, C::I16, C::U16]),
        "NORMAL" => (&[T::Vec3], &[C::F32, C::I8, C::I16]),
        n if n.starts_with("TEXCOORD_") => (&[T::Vec2], &[C::F32, C::I8, C::U8, C::I16, C::U16]),
        "COLOR_0" => (&[T::Vec3, T::Vec4], &[C::F32, C::U8, C::U16]),
        "JOINTS_0" => (&[T::Vec4], &[C::U8, C::U16]),
        "WEIGHTS_0" => (&[T::Vec4], &[C::F32, C::U8, C::U16]),
        _ => return Ok(()),
    };
    if !accessor::is(root, a, types, components) {
        return Err(format!(
            "{what} is accessors[{a}], of the wrong type (expected {types:?} of {components:?})"
        ));
    }
    accessor::check(root, a)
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
    for (t, target) in p.targets.iter().flatten().enumerate() {
        for a in [&target.positions, &target.normals].into_iter().flatten() {
            if count(a) != position {
                return Err(format!(
                    "{at}.targets[{t}] has an accessor of {} entries, its POSITION {position}: \
                     a morph target's attributes must have the mesh's count",
                    count(a)
                ));
            }
        }
    }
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
    let worlds = node_worlds(&gltf.document);
    let mut g = Geometry::default();
    let mut normals = Vec::new();
    let mut all_normals = true;
    // Texture coordinates and colours where any primitive has them (0, 0
    // and white at the vertices of those without).
    let (mut uvs, mut colors) = (Vec::new(), Vec::new());
    let (mut any_uvs, mut any_colors) = (false, false);
    for (node, world) in placed {
        let Some(mesh) = node.mesh() else { continue };
        for (k, primitive) in mesh.primitives().enumerate() {
            if !is_triangles(primitive.mode()) {
                continue;
            }
            let at = format!("mesh {} primitive {k}", mesh.index());
            let fail = |m: String| Error::input(FileLoc::file(path), format!("{at}{m}"));
            let v = vertices(
                &gltf.document,
                &buffers,
                &primitive,
                (&node, world),
                &worlds,
            )
            .map_err(|m| fail(format!(" {m}")))?;
            if let Some(p) = v
                .positions
                .iter()
                .find(|p| !p.is_finite() || p.abs().max_element() > f64::from(f32::MAX))
            {
                return Err(fail(format!(
                    ": vertex {p} is not finite in the GPU's 32-bit floats"
                )));
            }
            if let Some(t) = v
                .uvs
                .iter()
                .flatten()
                .find(|t| !t.is_finite() || t.abs().max_element() > f64::from(f32::MAX))
            {
                return Err(fail(format!(
                    ": texture coordinate {t} is not finite in the GPU's 32-bit floats"
                )));
            }
            let n = v.positions.len() as u32;
            let reader = primitive.reader(|b| buffers.get(b.index()).map(|d| &d[..]));
            let list: Vec<u32> = match reader.read_indices() {
                Some(i) => i.into_u32().collect(),
                None => (0..n).collect(),
            };
            if let Some(i) = list.iter().find(|&&i| i >= n) {
                return Err(fail(format!(": index {i} is out of range: {n} vertices")));
            }
            let triangles = triangulate(primitive.mode(), &list);
            let slot = primitive.material().index().map_or(0, |m| m as u32 + 1);
            let base = g.positions.len() as u32;
            for t in triangles {
                let t = if v.mirrored { [t[0], t[2], t[1]] } else { t };
                g.indices.extend(t.map(|i| base + i));
                g.parts.push(slot);
            }
            match v.normals {
                Some(ns) if all_normals => normals.extend(ns),
                _ => all_normals = false,
            }
            any_uvs |= v.uvs.is_some();
            uvs.resize(g.positions.len(), glam::DVec2::ZERO);
            uvs.extend(v.uvs.unwrap_or_default());
            any_colors |= v.colors.is_some();
            colors.resize(g.positions.len(), DVec3::ONE);
            colors.extend(v.colors.unwrap_or_default());
            g.positions.extend(v.positions);
        }
    }
    if g.indices.is_empty() {
        return Err(Error::input(
            FileLoc::file(path),
            "glTF file has no triangles in its scene",
        ));
    }
    g.file_normals = (all_normals && normals.len() == g.positions.len()).then_some(normals);
    if any_uvs {
        uvs.resize(g.positions.len(), glam::DVec2::ZERO);
        g.uvs = uvs;
    }
    if any_colors {
        colors.resize(g.positions.len(), DVec3::ONE);
        g.colors = colors;
    }
    Ok(g)
}

/// One primitive's vertices as a node places them, in world space.
struct Vertices {
    positions: Vec<DVec3>,
    normals: Option<Vec<DVec3>>,
    uvs: Option<Vec<glam::DVec2>>,
    colors: Option<Vec<DVec3>>,
    /// Its world transform mirrors: triangles are rewound.
    mirrored: bool,
}

/// Every node's world transform (a node in no scene too: a skin's joints
/// may be anywhere in the forest `check_ranges` made sure of).
fn node_worlds(document: &::gltf::Document) -> Vec<DMat4> {
    let local = |n: &::gltf::Node| {
        DMat4::from_cols_array_2d(&n.transform().matrix().map(|c| c.map(f64::from)))
    };
    let mut worlds = vec![DMat4::IDENTITY; document.nodes().len()];
    let mut parent = vec![None; worlds.len()];
    for n in document.nodes() {
        for c in n.children() {
            parent[c.index()] = Some(n.index());
        }
    }
    let nodes: Vec<::gltf::Node> = document.nodes().collect();
    for n in &nodes {
        // Up the tree to the root (a forest: no cycle).
        let mut m = local(n);
        let mut at = parent[n.index()];
        while let Some(p) = at {
            m = local(&nodes[p]) * m;
            at = parent[p];
        }
        worlds[n.index()] = m;
    }
    worlds
}

/// A primitive's vertices: its attributes read (any component type glTF
/// and KHR_mesh_quantization allow, sparse or not), its morph targets
/// added at their default weights, and then placed by its node: a skinned
/// mesh by its joints in their rest pose (each joint's world transform
/// times its inverse bind matrix, blended by the vertex's weights), any
/// other by the node's world transform.
fn vertices(
    document: &::gltf::Document,
    buffers: &[Vec<u8>],
    primitive: &::gltf::Primitive,
    (node, world): (&::gltf::Node, DMat4),
    worlds: &[DMat4],
) -> std::result::Result<Vertices, String> {
    use ::gltf::Semantic;
    let root = document.as_json();
    let attribute = |s: Semantic| {
        primitive
            .get(&s)
            .map(|a| accessor::read(root, buffers, a.index()))
    };
    let position = attribute(Semantic::Positions).ok_or("has no POSITION")?;
    let mut positions: Vec<DVec3> = (0..position.len())
        .map(|i| DVec3::from(position.get::<3>(i)))
        .collect();
    let mut normals: Option<Vec<DVec3>> = attribute(Semantic::Normals)
        .map(|n| (0..n.len()).map(|i| DVec3::from(n.get::<3>(i))).collect());
    // Morph targets at the node's weights, or the mesh's (none: 0).
    let weights = node
        .weights()
        .or_else(|| node.mesh().and_then(|m| m.weights()))
        .unwrap_or(&[]);
    for (target, &w) in primitive.morph_targets().zip(weights) {
        let w = f64::from(w);
        if let Some(a) = target.positions() {
            let d = accessor::read(root, buffers, a.index());
            for (i, p) in positions.iter_mut().enumerate() {
                *p += w * DVec3::from(d.get::<3>(i));
            }
        }
        if let (Some(a), Some(ns)) = (target.normals(), normals.as_mut()) {
            let d = accessor::read(root, buffers, a.index());
            for (i, n) in ns.iter_mut().enumerate() {
                *n += w * DVec3::from(d.get::<3>(i));
            }
        }
    }
    // The set the base colour texture reads (glTF's t grows down the
    // image, as Vulkan's does).
    let set = primitive
        .material()
        .pbr_metallic_roughness()
        .base_color_texture()
        .map_or(0, |t| t.tex_coord());
    let uvs = attribute(Semantic::TexCoords(set)).map(|t| {
        (0..t.len())
            .map(|i| glam::DVec2::from(t.get::<2>(i)))
            .collect()
    });
    let colors = attribute(Semantic::Colors(0)).map(|c| {
        (0..c.len())
            .map(|i| super::quantize_color(DVec3::from(c.get::<3>(i))))
            .collect()
    });
    // Each vertex's transform: the node's, or its joints' blend.
    let skin = node.skin();
    let joints = attribute(Semantic::Joints(0));
    let weights = attribute(Semantic::Weights(0));
    let skinned = match (&skin, &joints, &weights) {
        (Some(skin), Some(j), Some(w)) => {
            let matrices = joint_matrices(root, buffers, skin, worlds)?;
            Some(
                (0..positions.len())
                    .map(|i| {
                        let (j, w) = (j.get::<4>(i), w.get::<4>(i));
                        (0..4).fold(DMat4::ZERO, |m, k| {
                            let joint = matrices
                                .get(j[k] as usize)
                                .copied()
                                .unwrap_or(DMat4::IDENTITY);
                            m + joint * w[k]
                        })
                    })
                    .collect::<Vec<_>>(),
            )
        }
        _ => None,
    };
    let transform = |i: usize| skinned.as_ref().map_or(world, |m| m[i]);
    for (i, p) in positions.iter_mut().enumerate() {
        *p = transform(i).transform_point3(*p);
    }
    if let Some(ns) = normals.as_mut() {
        for (i, n) in ns.iter_mut().enumerate() {
            let normal_matrix = DMat3::from_mat4(transform(i)).inverse().transpose();
            *n = super::normalize_or_zero(normal_matrix.mul_vec3(*n));
        }
    }
    Ok(Vertices {
        positions,
        normals,
        uvs,
        colors,
        mirrored: DMat3::from_mat4(world).determinant() < 0.0 && skinned.is_none(),
    })
}

/// A skin's joint matrices in its rest pose: each joint's world transform
/// times its inverse bind matrix (identity where the skin gives none).
fn joint_matrices(
    root: &::gltf::json::Root,
    buffers: &[Vec<u8>],
    skin: &::gltf::Skin,
    worlds: &[DMat4],
) -> std::result::Result<Vec<DMat4>, String> {
    // Only the joints' matrices are read, however many the accessor has.
    let inverse = skin
        .inverse_bind_matrices()
        .map(|a| accessor::read_first(root, buffers, a.index(), skin.joints().len()));
    skin.joints()
        .enumerate()
        .map(|(k, joint)| {
            let ibm = match &inverse {
                Some(m) if k < m.len() => DMat4::from_cols_array(&m.get::<16>(k)),
                Some(_) => {
                    return Err(format!(
                        "uses skins[{}], whose inverseBindMatrices has fewer than its joints",
                        skin.index()
                    ))
                }
                None => DMat4::IDENTITY,
            };
            Ok(worlds[joint.index()] * ibm)
        })
        .collect()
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
        texture: None,
        specular_texture: None,
        emission_texture: None,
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
        let base_set = Some(pbr.base_color_texture().map_or(0, |t| t.tex_coord()));
        for (name, present) in [
            (
                "metallicRoughnessTexture",
                pbr.metallic_roughness_texture().is_some(),
            ),
            ("normalTexture", m.normal_texture().is_some()),
            ("occlusionTexture", m.occlusion_texture().is_some()),
            // Read with the base colour's coordinates only.
            (
                "emissiveTexture (its own texCoord)",
                m.emissive_texture()
                    .is_some_and(|t| Some(t.tex_coord()) != base_set),
            ),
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
            texture: pbr
                .base_color_texture()
                .map(|info| texture_ref(path, &info.texture()))
                .transpose()?,
            specular_texture: None,
            emission_texture: m
                .emissive_texture()
                .filter(|t| Some(t.tex_coord()) == base_set)
                .map(|info| texture_ref(path, &info.texture()))
                .transpose()?,
        });
    }
    let mut warnings = Vec::new();
    let (skins, animations) = (
        gltf.document.skins().len(),
        gltf.document.animations().len(),
    );
    if skins > 0 || animations > 0 {
        warnings.push(format!(
            "{}: {skins} skin(s) drawn in their rest pose, {animations} animation(s) not played \
             (shadelab draws one still frame)",
            path.display()
        ));
    }
    if not_surfaces > 0 {
        warnings.push(format!(
            "{}: {not_surfaces} point or line primitive(s) not drawn (they have no surface to light)",
            path.display()
        ));
    }
    if !textures.is_empty() {
        warnings.push(format!(
            "{}: not used (shadelab maps the base colour texture only): {}",
            path.display(),
            textures.into_iter().collect::<Vec<_>>().join(", ")
        ));
    }
    Ok(FileMaterials { parts, warnings })
}

/// A texture's image and sampler: a file beside the glTF's (a relative
/// URI), or an image inside it (a buffer view, or a data: URI).
fn texture_ref(path: &Path, t: &::gltf::Texture) -> Result<TextureRef> {
    use ::gltf::texture::{MagFilter, MinFilter, WrappingMode};
    let image = t.source();
    let source = match image.source() {
        ::gltf::image::Source::Uri { uri, .. } if !uri.starts_with("data:") => {
            match buffer_source(path, Some(uri))? {
                BufferSource::File(file) => Source::File(file),
                _ => unreachable!("a URI that is not data: names a file"),
            }
        }
        _ => Source::Embedded {
            file: path.to_owned(),
            image: image.index(),
        },
    };
    let s = t.sampler();
    let wrap = |w: WrappingMode| match w {
        WrappingMode::ClampToEdge => Wrap::Clamp,
        WrappingMode::MirroredRepeat => Wrap::Mirror,
        WrappingMode::Repeat => Wrap::Repeat,
    };
    let filter = |linear: bool| {
        if linear {
            Filter::Linear
        } else {
            Filter::Nearest
        }
    };
    let default = Sampler::default();
    let (min, mip) = match s.min_filter() {
        None => (default.min, default.mip),
        Some(MinFilter::Nearest) => (Filter::Nearest, None),
        Some(MinFilter::Linear) => (Filter::Linear, None),
        Some(MinFilter::NearestMipmapNearest) => (Filter::Nearest, Some(Filter::Nearest)),
        Some(MinFilter::LinearMipmapNearest) => (Filter::Linear, Some(Filter::Nearest)),
        Some(MinFilter::NearestMipmapLinear) => (Filter::Nearest, Some(Filter::Linear)),
        Some(MinFilter::LinearMipmapLinear) => (Filter::Linear, Some(Filter::Linear)),
    };
    Ok(TextureRef {
        source,
        sampler: Sampler {
            wrap: [wrap(s.wrap_s()), wrap(s.wrap_t())],
            mag: s
                .mag_filter()
                .map_or(default.mag, |m| filter(m == MagFilter::Linear)),
            min,
            mip,
        },
    })
}

/// The bytes of image `index` inside the glTF file at `path` (a buffer
/// view's, or a data: URI's).
pub fn image_bytes(path: &Path, index: usize) -> Result<Vec<u8>> {
    use base64::Engine as _;
    let gltf = open(path)?;
    let fail = |m: String| Error::input(FileLoc::file(path), m);
    let image = gltf
        .document
        .images()
        .nth(index)
        .ok_or_else(|| fail(format!("there is no images[{index}]")))?;
    match image.source() {
        ::gltf::image::Source::View { view, .. } => {
            let buffers = buffers(path, &gltf)?;
            let bytes = &buffers[view.buffer().index()];
            Ok(bytes[view.offset()..view.offset() + view.length()].to_vec())
        }
        ::gltf::image::Source::Uri { uri, .. } => {
            let (_, encoded) = uri
                .split_once(";base64,")
                .ok_or_else(|| fail(format!("images[{index}]: a data: URI must be base64")))?;
            base64::engine::general_purpose::STANDARD
                .decode(encoded)
                .map_err(|e| fail(format!("images[{index}]: bad base64: {e}")))
        }
    }
}
