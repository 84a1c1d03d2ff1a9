//! glTF 2.0 meshes (`.gltf` with external or embedded buffers, `.glb`),
//! through the gltf crate: every triangle primitive of every mesh a node of
//! the default scene (or the first) places, in that node's world transform;
//! its material is the primitive's (`materials`). Point and line primitives
//! draw no surface and are left out.
//!
//! glTF's metallic-roughness materials become the lecture's model so:
//! - diffuse = baseColor x (1 - metallic): a metal has no diffuse term;
//! - specular = 0.04 x (1 - metallic) + baseColor x metallic: the
//!   reflectance at normal incidence of the metallic workflow;
//! - ambient = 0.3 x baseColor, about the ratio of the lecture's table
//!   (ruby, emerald 0.28; gold 0.33);
//! - exponent = 2 / a^2 - 2 with a = roughness^2, the Blinn-Phong exponent
//!   of the same highlight width, at most 1000;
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

fn open(path: &Path) -> Result<::gltf::Gltf> {
    let bytes = crate::input::read_bytes(path, "glTF mesh", crate::input::MAX_MESH_BYTES)?;
    let gltf = ::gltf::Gltf::from_slice_without_validation(&bytes)
        .map_err(|e| located(path, &bytes, e))?;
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
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (k, p) in mesh.primitives.iter().enumerate() {
            let at = format!("meshes[{m}].primitives[{k}]");
            for (semantic, a) in &p.attributes {
                let name = match semantic {
                    ::gltf::json::validation::Checked::Valid(s) => s.to_string(),
                    _ => "an attribute".into(),
                };
                within(
                    format!("{at}.attributes.{name}"),
                    a.value(),
                    root.accessors.len(),
                )?;
            }
            if let Some(i) = &p.indices {
                within(format!("{at}.indices"), i.value(), root.accessors.len())?;
            }
            if let Some(i) = &p.material {
                within(format!("{at}.material"), i.value(), root.materials.len())?;
            }
        }
    }
    for (n, node) in root.nodes.iter().enumerate() {
        if let Some(m) = &node.mesh {
            within(format!("nodes[{n}].mesh"), m.value(), root.meshes.len())?;
        }
        for c in node.children.iter().flatten() {
            within(format!("nodes[{n}].children"), c.value(), root.nodes.len())?;
        }
    }
    for (i, scene) in root.scenes.iter().enumerate() {
        for n in &scene.nodes {
            within(format!("scenes[{i}].nodes"), n.value(), root.nodes.len())?;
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

/// A glTF error with its place: line and column of a JSON syntax error,
/// the JSON path of an invalid value.
fn located(path: &Path, bytes: &[u8], e: ::gltf::Error) -> Error {
    match e {
        ::gltf::Error::Deserialize(json) if json.line() > 0 => {
            // Binary glTF's JSON chunk starts at byte 20; its lines are the
            // chunk's.
            let loc = FileLoc {
                file: path.to_owned(),
                line_col: Some((json.line(), json.column())),
            };
            let is_glb = bytes.starts_with(b"glTF");
            let message = format!("invalid glTF JSON: {json}");
            let message = message
                .rsplit_once(" at line ")
                .map_or(message.clone(), |(m, _)| m.to_string());
            if is_glb {
                Error::input(
                    FileLoc::file(path),
                    format!("JSON chunk (from byte 20) line {}: {message}", json.line()),
                )
            } else {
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
    // Node graphs are trees by the spec; the depth bound guards a file that
    // is not.
    let mut visited = 0usize;
    while let Some((node, parent)) = stack.pop() {
        visited += 1;
        if visited > 1 << 20 {
            break;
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

pub fn load(path: &Path) -> Result<Geometry> {
    let gltf = open(path)?;
    let base = path.parent().unwrap_or(Path::new(""));
    let buffers = ::gltf::import_buffers(&gltf.document, Some(base), gltf.blob.clone())
        .map_err(|e| Error::input(FileLoc::file(path), format!("glTF buffer: {e}")))?;
    let mut g = Geometry::default();
    let mut normals = Vec::new();
    let mut all_normals = true;
    for (node, world) in placed_nodes(&gltf.document) {
        let Some(mesh) = node.mesh() else { continue };
        let normal_matrix = DMat3::from_mat4(world).inverse().transpose();
        let mirrored = DMat3::from_mat4(world).determinant() < 0.0;
        for (k, primitive) in mesh.primitives().enumerate() {
            if !is_triangles(primitive.mode()) {
                continue;
            }
            let at = format!("mesh {} primitive {k}", mesh.index());
            let reader = primitive.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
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
    let base = path.parent().unwrap_or(Path::new(""));
    Ok(gltf
        .document
        .buffers()
        .filter_map(|b| match b.source() {
            ::gltf::buffer::Source::Uri(uri) if !uri.starts_with("data:") => Some(base.join(uri)),
            _ => None,
        })
        .collect())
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
        let [r, g, b, _] = pbr.base_color_factor().map(f64::from);
        let base = DVec3::new(r, g, b);
        let metallic = f64::from(pbr.metallic_factor()).clamp(0.0, 1.0);
        let roughness = f64::from(pbr.roughness_factor()).clamp(0.0, 1.0);
        let a = roughness * roughness;
        let exponent = if a > 0.0 {
            (2.0 / (a * a) - 2.0).clamp(0.0, MAX_EXPONENT)
        } else {
            MAX_EXPONENT
        };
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
            material: Material {
                ambient: 0.3 * base,
                diffuse: base * (1.0 - metallic),
                specular: DVec3::splat(0.04 * (1.0 - metallic)) + base * metallic,
                emission: DVec3::from(m.emissive_factor().map(f64::from)),
                shininess: exponent,
            },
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
