//! Meshes: built-in primitives and mesh files (OBJ, PLY, STL, glTF) become indexed triangles in
//! object space, are subdivided on request, and get vertex normals as the
//! lecture derives them ("Vertex Normal Derivation"). Everything is f64 so the
//! CPU reference uses exactly the triangles the GPU draws; the renderer
//! converts to f32 vertices for upload next.

pub mod budget;
pub mod closed;
mod facing;
pub mod file;
mod gltf;
pub mod lod;
mod obj;
mod ply;
mod primitives;
mod stl;

use std::collections::HashMap;

use glam::{DVec2, DVec3};

use crate::error::{Error, Result};
pub use facing::{drawn, LeftOut};
pub use obj::exported_uv_sphere;

use crate::scene::{Cull, MeshFormat, MeshSource, Normals, Object, Scene, Shading, Surface};
use std::path::Path;

/// Indexed triangles with one normal per vertex, counter-clockwise seen from
/// the side the normals point to.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Mesh {
    pub positions: Vec<DVec3>,
    pub normals: Vec<DVec3>,
    pub indices: Vec<u32>,
    /// Texture coordinates, one per vertex (empty: none), with v down the
    /// image as Vulkan samples it.
    pub uvs: Vec<DVec2>,
    /// Vertex colours in 0..1, one per vertex (empty: none), quantised to
    /// the 8 bits a channel the GPU receives them in.
    pub colors: Vec<DVec3>,
    /// Closed and wound outward once welded by position (`closed`): back
    /// faces can never be seen, so `cull = "auto"` culls them.
    pub closed: bool,
}

/// Whether an object's back faces are culled: as its `cull` says, and for
/// `cull = "auto"` when its mesh is closed and wound outward.
pub fn culls_back(object: &Object, mesh: &Mesh) -> bool {
    match object.cull {
        Cull::Back => true,
        Cull::None => false,
        Cull::Auto => mesh.closed,
    }
}

/// Triangles before normals are chosen: positions, indices and, when the
/// source has them, its own normals (a file's, or a primitive's exact ones).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Geometry {
    pub positions: Vec<DVec3>,
    pub indices: Vec<u32>,
    pub file_normals: Option<Vec<DVec3>>,
    /// Each triangle's material slot in its file (`file::materials`);
    /// empty when every triangle is slot 0.
    pub parts: Vec<u32>,
    /// As `Mesh::uvs` and `Mesh::colors`: one per position, or empty.
    pub uvs: Vec<DVec2>,
    pub colors: Vec<DVec3>,
}

/// A vertex colour as the GPU receives it (8-bit UNORM): the mesh holds
/// the same value, so the CPU reference lights with it too.
/// (NaN reads as 0.)
pub fn quantize_color(c: DVec3) -> DVec3 {
    let q = |v: f64| {
        if v.is_nan() {
            0.0
        } else {
            (v.clamp(0.0, 1.0) * 255.0).round() / 255.0
        }
    };
    DVec3::new(q(c.x), q(c.y), q(c.z))
}

/// Copies vertex `v`'s texture coordinate and colour, where `from` has
/// them, onto the ends of `uvs` and `colors`.
fn push_attributes(
    (uvs, colors): (&mut Vec<DVec2>, &mut Vec<DVec3>),
    (from_uvs, from_colors): (&[DVec2], &[DVec3]),
    v: usize,
) {
    if let Some(&uv) = from_uvs.get(v) {
        uvs.push(uv);
    }
    if let Some(&c) = from_colors.get(v) {
        colors.push(c);
    }
}

impl Geometry {
    /// Whether its vertices carry texture coordinates or colours.
    pub fn has_attributes(&self) -> bool {
        !self.uvs.is_empty() || !self.colors.is_empty()
    }
}

impl Mesh {
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    pub fn triangles(&self) -> impl Iterator<Item = [usize; 3]> + '_ {
        self.indices
            .chunks_exact(3)
            .map(|t| [t[0] as usize, t[1] as usize, t[2] as usize])
    }
}

/// Reads a mesh file's triangles; `Geometry::parts` gives each triangle's
/// material slot in `materials`.
fn load_file(path: &Path) -> Result<Geometry> {
    match MeshFormat::of(path) {
        Some(MeshFormat::Obj) | None => obj::load(path),
        Some(MeshFormat::Ply) => ply::load(path),
        Some(MeshFormat::Stl) => stl::load(path),
        Some(MeshFormat::Gltf) => gltf::load(path),
    }
}

/// The materials a mesh file gives its faces (none for PLY and STL).
pub fn file_materials(path: &Path) -> Result<file::FileMaterials> {
    match MeshFormat::of(path) {
        Some(MeshFormat::Obj) | None => obj::materials(path),
        Some(MeshFormat::Gltf) => gltf::materials(path),
        Some(MeshFormat::Ply | MeshFormat::Stl) => Ok(file::FileMaterials::default()),
    }
}

/// Every file a scene reads: the scene file, its environment image, its
/// mesh files and what they read in turn (an OBJ's material libraries, a
/// glTF's buffers), each once, in order. A mesh file that cannot be read is listed alone (it
/// is what a watcher waits on, to be fixed).
pub fn inputs(scene: &Scene) -> Vec<std::path::PathBuf> {
    let mut out = vec![scene.path.clone()];
    if let Some(image) = &scene.environment_image {
        out.push(image.path.clone());
    }
    for o in &scene.objects {
        for t in [&o.texture, &o.specular_texture, &o.emission_texture] {
            if let Some(crate::texture::Source::File(p)) = t.as_ref().map(|t| &t.source) {
                if !out.contains(p) {
                    out.push(p.clone());
                }
            }
        }
    }
    for o in &scene.objects {
        let MeshSource::File { path, format, .. } = &o.mesh else {
            continue;
        };
        if out.contains(path) {
            continue;
        }
        out.push(path.clone());
        let more = match format {
            MeshFormat::Obj => obj::libraries(path),
            MeshFormat::Gltf => gltf::buffer_files(path),
            MeshFormat::Ply | MeshFormat::Stl => Ok(Vec::new()),
        };
        // The texture maps its materials name, in their own files.
        let textures = file_materials(path).map_or_else(
            |_| Vec::new(),
            |m| {
                m.parts
                    .into_iter()
                    .filter_map(|p| match p.texture?.source {
                        crate::texture::Source::File(f) => Some(f),
                        crate::texture::Source::Embedded { .. } => None,
                    })
                    .collect()
            },
        );
        for p in more.unwrap_or_default().into_iter().chain(textures) {
            if !out.contains(&p) {
                out.push(p);
            }
        }
    }
    out
}

/// Builds the mesh an object draws, in object space, within the work budget.
pub fn build(object: &Object) -> Result<Mesh> {
    build_cached(object, &mut BuildCache::default())
}

/// `build`, reading each mesh file and preparing each of its meshes once
/// for every object built with the same `cache` (the quality pass judges
/// each part of a file of thousands of `usemtl` groups).
pub fn build_cached(object: &Object, cache: &mut BuildCache) -> Result<Mesh> {
    build_within(object, 0, budget::triangle_limit(), cache)
}

/// Mesh files read once per scene, however many objects use them: the
/// geometry and whether it is closed and wound outward; and each file's
/// mesh as its objects prepare it (`prepare_key`), split by material part.
#[derive(Default)]
pub struct BuildCache {
    files: HashMap<std::path::PathBuf, (Geometry, bool)>,
    prepared: HashMap<String, Prepared>,
}

/// A file's mesh, welded, subdivided and given normals (zero ones when
/// flat faces are made later): whole, and each material slot's part.
struct Prepared {
    whole: Mesh,
    parts: Vec<Mesh>,
}

/// Builds an object's mesh when `used` triangles of the scene's `limit`
/// are already built; the count is checked before anything is allocated.
fn build_within(object: &Object, used: u64, limit: u64, cache: &mut BuildCache) -> Result<Mesh> {
    if let Some(t) = budget::source_triangles(object) {
        budget::check(object, budget::subdivided(t, object.subdivide), used, limit)?;
    }
    if object.surface == Surface::RayCast {
        let (g, _) = primitives::sphere_bound();
        return Ok(Mesh {
            normals: g.file_normals.unwrap_or_default(),
            positions: g.positions,
            indices: g.indices,
            closed: true,
            ..Mesh::default()
        });
    }
    // A texture needs seams: a sphere's and a torus's are doubled for it.
    let textured = object.texture.is_some();
    let geometry = match &object.mesh {
        MeshSource::Sphere { segments } if textured => primitives::textured_sphere(*segments),
        MeshSource::Sphere { segments } => primitives::sphere(*segments),
        MeshSource::Cube => primitives::cube(),
        MeshSource::Plane { subdivisions } => primitives::plane(*subdivisions),
        MeshSource::Torus { segments } => primitives::torus(*segments, textured),
        MeshSource::File { path, part, .. } => {
            if !cache.files.contains_key(path) {
                let g = load_file(path)?;
                let closed = closed::closed_and_outward(&g.positions, &g.indices);
                cache.files.insert(path.clone(), (g, closed));
            }
            let (g, closed) = &cache.files[path];
            let t = (g.indices.len() / 3) as u64;
            budget::check(object, budget::subdivided(t, object.subdivide), used, limit)?;
            let key = prepare_key(object);
            if !cache.prepared.contains_key(&key) {
                // A part of a closed file is drawn with the rest of it (its
                // objects share the transform), so its back faces are
                // hidden as well.
                let whole = prepare(object, g.clone(), *closed)?;
                let parts = split_parts(&whole.0, &whole.1);
                let prepared = Prepared {
                    whole: whole.0,
                    parts,
                };
                cache.prepared.insert(key.clone(), prepared);
            }
            let prepared = &cache.prepared[&key];
            let mesh = match part {
                None => prepared.whole.clone(),
                Some(p) => prepared.parts.get(*p as usize).cloned().unwrap_or(Mesh {
                    closed: prepared.whole.closed,
                    ..Mesh::default()
                }),
            };
            return Ok(finish(object, mesh));
        }
    };
    let closed = match &object.mesh {
        // Known, and tested in `closed`: no need to weld them again.
        MeshSource::Sphere { .. } | MeshSource::Cube | MeshSource::Torus { .. } => true,
        _ => false,
    };
    let (mesh, _) = prepare(object, geometry, closed)?;
    Ok(finish(object, mesh))
}

/// What makes two objects' prepared meshes the same (`prepare`): a file's
/// whole mesh, before its part is chosen and simplified.
fn prepare_key(o: &Object) -> String {
    let path = match &o.mesh {
        MeshSource::File { path, .. } => path.display().to_string(),
        _ => String::new(),
    };
    format!(
        "{path}|{}|{:?}|{:?}|{:?}|{}",
        o.subdivide,
        o.normals,
        o.weld,
        o.weld_tolerance.to_bits(),
        makes_flat_faces(o)
    )
}

/// Flat shading lights each face with its own normal: the provoking
/// (first) vertex of every triangle must carry it, so faces share no vertex.
fn makes_flat_faces(o: &Object) -> bool {
    o.shading == Shading::Flat || o.normals == Some(Normals::Flat)
}

/// An object's whole mesh before its part is chosen: welded (a file
/// without normals of its own, unless `weld = false`), subdivided, with
/// its normals (zero ones where flat faces are made later, from the part
/// and level chosen); and each triangle's material slot.
fn prepare(object: &Object, mut geometry: Geometry, closed: bool) -> Result<(Mesh, Vec<u32>)> {
    // Faces that share a corner by position share its normal: a teapot's
    // patch seams do not crease. Subdivision splits faces and keeps edges
    // shared, so it keeps `closed`.
    let is_file = matches!(object.mesh, MeshSource::File { .. });
    let welds = is_file
        && object.normals != Some(Normals::File)
        && object.weld.unwrap_or(geometry.file_normals.is_none());
    if welds {
        geometry = weld(geometry, object.weld_tolerance);
    }
    for _ in 0..object.subdivide {
        geometry = subdivide(&geometry);
    }
    let normals = match object.normals {
        Some(n) => n,
        None if geometry.file_normals.is_some() && is_file => Normals::File,
        None => Normals::Smooth,
    };
    let normals = if makes_flat_faces(object) {
        vec![DVec3::ZERO; geometry.positions.len()]
    } else {
        match (normals, geometry.file_normals.take()) {
            (Normals::File, Some(n)) => n,
            (Normals::File, None) => {
                return Err(crate::error::Error::input(
                    object.at.clone(),
                    format!(
                        "normals = \"file\", but {} has no normals of its own (give vn lines, or normals = \"smooth\")",
                        object.mesh.describe()
                    ),
                ))
            }
            // Normals come from the whole file, so parts meet without a
            // crease; and, where texture coordinates or colours keep a
            // welded corner's vertices apart, from the corner's faces.
            // (A cube's faces meet at creases: its corners stay apart.)
            _ if (welds || (!is_file && object.mesh != MeshSource::Cube))
                && geometry.has_attributes() =>
            {
                smooth_normals_by_position(&geometry.positions, &geometry.indices)
            }
            _ => smooth_normals(&geometry.positions, &geometry.indices),
        }
    };
    let mesh = Mesh {
        positions: geometry.positions,
        normals,
        indices: geometry.indices,
        closed,
        uvs: geometry.uvs,
        colors: geometry.colors,
    };
    Ok((mesh, geometry.parts))
}

/// A part's mesh as the object draws it: the level `quality = "auto"`
/// chose (the full mesh's normals at the vertices kept, so shading is as
/// close to the full mesh's as it can be), then, for flat shading, split
/// into faces of their own (after simplifying: split faces share no vertex
/// for the simplifier to merge).
fn finish(object: &Object, mesh: Mesh) -> Mesh {
    let mesh = match object.simplify {
        Some(target) if target < mesh.triangle_count() => lod::simplify(&mesh, target),
        _ => mesh,
    };
    if !makes_flat_faces(object) {
        return mesh;
    }
    let split = flat(&Geometry {
        positions: mesh.positions,
        indices: mesh.indices,
        uvs: mesh.uvs,
        colors: mesh.colors,
        ..Geometry::default()
    });
    Mesh {
        closed: mesh.closed,
        ..split
    }
}

/// Each material slot's triangles of `mesh` (`parts` gives each
/// triangle's slot; none: all slot 0), with only the vertices they use, in
/// one pass for all of them.
fn split_parts(mesh: &Mesh, parts: &[u32]) -> Vec<Mesh> {
    let slot = |t: usize| parts.get(t).copied().unwrap_or(0) as usize;
    let slots = parts.iter().max().map_or(1, |&m| m as usize + 1);
    let mut out: Vec<Mesh> = (0..slots)
        .map(|_| Mesh {
            closed: mesh.closed,
            ..Mesh::default()
        })
        .collect();
    // The triangles slot by slot, each slot's in file order (a counting
    // sort), so a vertex's number in the part being made is its last.
    let mut starts = vec![0usize; slots + 1];
    for t in 0..mesh.triangle_count() {
        starts[slot(t) + 1] += 1;
    }
    for s in 0..slots {
        starts[s + 1] += starts[s];
    }
    let mut order = vec![0u32; mesh.triangle_count()];
    for t in 0..mesh.triangle_count() {
        let s = slot(t);
        order[starts[s]] = t as u32;
        starts[s] += 1;
    }
    let mut last: Vec<(u32, u32)> = vec![(u32::MAX, 0); mesh.positions.len()];
    for t in order {
        let t = t as usize;
        let tri = [0, 1, 2].map(|k| mesh.indices[3 * t + k] as usize);
        let s = slot(t);
        let part = &mut out[s];
        for v in tri {
            if last[v].0 != s as u32 {
                last[v] = (s as u32, part.positions.len() as u32);
                part.positions.push(mesh.positions[v]);
                part.normals.push(mesh.normals[v]);
                push_attributes(
                    (&mut part.uvs, &mut part.colors),
                    (&mesh.uvs, &mesh.colors),
                    v,
                );
            }
            part.indices.push(last[v].1);
        }
    }
    out
}

/// A scene's objects that draw a mesh file with materials of its own and
/// name no `material`, each made one object per material the file's faces
/// use (`MeshSource::File::part`), that material theirs; the files'
/// warnings go to `scene.warnings`, once per file.
pub fn split_by_file_material(scene: &mut Scene) -> Result<()> {
    let mut read: HashMap<std::path::PathBuf, file::FileMaterials> = HashMap::new();
    let mut images: HashMap<crate::texture::Source, Option<std::sync::Arc<crate::texture::Image>>> =
        HashMap::new();
    let mut objects = Vec::with_capacity(scene.objects.len());
    for o in std::mem::take(&mut scene.objects) {
        let MeshSource::File {
            path,
            format,
            part: None,
        } = &o.mesh
        else {
            objects.push(o);
            continue;
        };
        if !read.contains_key(path) {
            let m = file_materials(path)?;
            scene.warnings.extend(m.warnings.iter().cloned());
            read.insert(path.clone(), m);
        }
        let materials = &read[path];
        if !o.file_materials || !materials.any() {
            objects.push(o);
            continue;
        }
        for (slot, p) in materials.parts.iter().enumerate() {
            if p.used {
                let mut material = p.material;
                let ray_cast = scene.lighting.reflection_method
                    == crate::scene::schema::ReflectionMethod::RayCast;
                if (material.reflect > 0.0 || material.refract > 0.0) && ray_cast {
                    // Rays are cast against built-in spheres and planes only
                    // (`crate::optics`): with that method asked for, a mesh
                    // file's reflecting material is drawn lit only, and said so.
                    scene.warnings.push(format!(
                        "{}: material \"{}\" reflects or refracts (illum 3, d, Tr); drawn without it: \
                         reflection_method = \"ray-cast\" traces built-in spheres and planes only",
                        path.display(),
                        p.name
                    ));
                    (material.reflect, material.refract) = (0.0, 0.0);
                }
                // Each map read once per file (a missing one said, once).
                let mut load = |r: &Option<crate::texture::TextureRef>| {
                    let r = r.as_ref()?;
                    let image =
                        images
                            .entry(r.source.clone())
                            .or_insert_with(|| match read_texture_image(&r.source) {
                                Ok(image) => Some(std::sync::Arc::new(image)),
                                Err(e) => {
                                    scene.warnings.push(format!(
                                        "{}: material \"{}\": {e}; drawn without its texture",
                                        path.display(),
                                        p.name
                                    ));
                                    None
                                }
                            });
                    image.clone().map(|image| crate::texture::Texture {
                        source: r.source.clone(),
                        sampler: r.sampler,
                        image,
                    })
                };
                // The scene's `texture`, where it names one, over the file's.
                let texture = o.texture.clone().or_else(|| load(&p.texture));
                let specular_texture = load(&p.specular_texture);
                let emission_texture = load(&p.emission_texture);
                objects.push(Object {
                    mesh: MeshSource::File {
                        path: path.clone(),
                        format: *format,
                        part: Some(slot as u32),
                    },
                    material,
                    texture,
                    specular_texture,
                    emission_texture,
                    ..o.clone()
                });
            }
        }
    }
    scene.objects = objects;
    Ok(())
}

/// A texture's image, from its own file or from inside a glTF file.
fn read_texture_image(source: &crate::texture::Source) -> Result<crate::texture::Image> {
    match source {
        crate::texture::Source::File(p) => crate::texture::Image::read(p),
        crate::texture::Source::Embedded { file, image } => {
            let bytes = gltf::image_bytes(file, *image)?;
            crate::texture::Image::decode(file, bytes)
        }
    }
}

/// Merges vertices whose positions are within `tolerance` of each other's
/// (0: identical positions; otherwise those in one cell of a grid of that
/// pitch), keeping the first of each group; the file's normals, if any,
/// are dropped, since merged corners have no one normal of their own.
/// Vertices of one position with different texture coordinates or colours
/// (a texture's seam) stay apart, at the group's one position.
pub fn weld(g: Geometry, tolerance: f64) -> Geometry {
    let key = |p: DVec3| -> [i64; 3] {
        let cell = (p / tolerance).round();
        // Grid cells while they count exactly (a tolerance too small for
        // the coordinates would saturate them and merge distinct points);
        // identical positions otherwise.
        if tolerance > 0.0 && cell.abs().max_element() < 1e15 {
            cell.to_array().map(|v| v as i64)
        } else {
            // +0.0 and -0.0 are one position.
            (p + DVec3::ZERO).to_array().map(|v| v.to_bits() as i64)
        }
    };
    // Each vertex's position group, numbered by first appearance.
    let mut group_of: HashMap<[i64; 3], u32> = HashMap::with_capacity(g.positions.len());
    let mut group_position = Vec::new();
    let groups: Vec<u32> = g
        .positions
        .iter()
        .map(|&p| {
            *group_of.entry(key(p)).or_insert_with(|| {
                group_position.push(p);
                group_position.len() as u32 - 1
            })
        })
        .collect();
    let bits = |v: usize| {
        let uv = g
            .uvs
            .get(v)
            .map_or([0; 2], |t| t.to_array().map(f64::to_bits));
        let c = g
            .colors
            .get(v)
            .map_or([0; 3], |c| c.to_array().map(f64::to_bits));
        [uv[0], uv[1], c[0], c[1], c[2]]
    };
    let mut first: HashMap<(u32, [u64; 5]), u32> = HashMap::with_capacity(g.positions.len());
    let mut out = Geometry {
        parts: g.parts.clone(),
        ..Geometry::default()
    };
    let remap: Vec<u32> = (0..g.positions.len())
        .map(|v| {
            *first.entry((groups[v], bits(v))).or_insert_with(|| {
                out.positions.push(group_position[groups[v] as usize]);
                push_attributes((&mut out.uvs, &mut out.colors), (&g.uvs, &g.colors), v);
                out.positions.len() as u32 - 1
            })
        })
        .collect();
    out.indices = g.indices.iter().map(|&i| remap[i as usize]).collect();
    out
}

/// What makes two objects' meshes the same, for a mesh file (a file is
/// read, welded, subdivided, given normals and simplified the same way for
/// every object that draws it so): `None` for built-in primitives, which
/// are cheap to build again.
pub fn build_key(o: &Object) -> Option<String> {
    match &o.mesh {
        MeshSource::File { path, part, .. } if o.surface == Surface::Mesh => Some(format!(
            "{}|{part:?}|{}|{:?}|{:?}|{:?}|{}|{:?}",
            path.display(),
            o.subdivide,
            o.normals,
            o.weld,
            o.weld_tolerance.to_bits(),
            o.shading == Shading::Flat,
            o.simplify
        )),
        _ => None,
    }
}

/// The order of a built mesh's triangles and vertices.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Order {
    /// As the primitive or the file gives them.
    AsBuilt,
    /// Optimised for the post-transform vertex cache (`order_for_vertex_cache`).
    VertexCache,
}

/// Reorders triangles for the GPU's post-transform vertex cache, then
/// vertices in the order the triangles first use them (meshoptimizer), so
/// each shared vertex is shaded about once. The same triangles, so the
/// same image; unused vertices are dropped.
pub fn order_for_vertex_cache(mesh: &mut Mesh) {
    let n = mesh.positions.len();
    if n == 0 || mesh.indices.is_empty() {
        return;
    }
    mesh.indices = cache_order(&mesh.indices, n);
    // remap[old] = new, in the order of first use, or u32::MAX for a vertex
    // no triangle uses. (What meshopt_optimizeVertexFetchRemap computes;
    // the meshopt crate's wrapper truncates its result to the used count,
    // so it cannot be indexed by old vertex when some are unused.)
    let mut remap = vec![u32::MAX; n];
    let mut used = 0;
    for &i in &mesh.indices {
        if remap[i as usize] == u32::MAX {
            remap[i as usize] = used as u32;
            used += 1;
        }
    }
    let mut positions = vec![DVec3::ZERO; used];
    let mut normals = vec![DVec3::ZERO; used];
    let mut uvs = vec![DVec2::ZERO; if mesh.uvs.is_empty() { 0 } else { used }];
    let mut colors = vec![DVec3::ZERO; if mesh.colors.is_empty() { 0 } else { used }];
    for (old, &new) in remap.iter().enumerate() {
        if new != u32::MAX {
            positions[new as usize] = mesh.positions[old];
            normals[new as usize] = mesh.normals[old];
            if let Some(uv) = uvs.get_mut(new as usize) {
                *uv = mesh.uvs[old];
            }
            if let Some(c) = colors.get_mut(new as usize) {
                *c = mesh.colors[old];
            }
        }
    }
    for i in &mut mesh.indices {
        *i = remap[*i as usize];
    }
    mesh.positions = positions;
    mesh.normals = normals;
    mesh.uvs = uvs;
    mesh.colors = colors;
}

/// The most triangles one vertex may have for the vertex-cache optimiser:
/// it rescores every triangle of a vertex in the cache each time one is
/// emitted, so its time grows with the square of a vertex's valence (a
/// 250,000-corner OBJ face, fanned, ran past 120 s). Ordinary meshes stay
/// far below it (a UV sphere's pole has one triangle a segment).
pub const MAX_CACHE_VALENCE: usize = 256;

/// meshoptimizer's vertex-cache order of `indices` (of `n` vertices). A
/// vertex with more than `MAX_CACHE_VALENCE` triangles is given to the
/// optimiser as several, each with at most that many (the same position:
/// the order is only a little less than ideal for it), and its triangles
/// keep the vertex itself, so time stays linear and the triangles are the
/// same.
fn cache_order(indices: &[u32], n: usize) -> Vec<u32> {
    let mut valence = vec![0u32; n];
    for &i in indices {
        valence[i as usize] += 1;
    }
    if valence.iter().all(|&v| v as usize <= MAX_CACHE_VALENCE) {
        return meshopt::optimize_vertex_cache(indices, n);
    }
    // The optimiser's vertices: a crowded vertex's first MAX_CACHE_VALENCE
    // corners keep its number, each later run of as many a new one;
    // `original` maps the new numbers back.
    let mut seen = vec![0u32; n];
    let mut current = vec![u32::MAX; n];
    let mut original: Vec<u32> = Vec::new();
    let split: Vec<u32> = indices
        .iter()
        .map(|&i| {
            let v = i as usize;
            let k = seen[v] as usize;
            seen[v] += 1;
            if k < MAX_CACHE_VALENCE {
                return i;
            }
            if k.is_multiple_of(MAX_CACHE_VALENCE) {
                current[v] = (n + original.len()) as u32;
                original.push(i);
            }
            current[v]
        })
        .collect();
    let ordered = meshopt::optimize_vertex_cache(&split, n + original.len());
    ordered
        .into_iter()
        .map(|i| match (i as usize).checked_sub(n) {
            Some(extra) => original[extra],
            None => i,
        })
        .collect()
}

/// Margin `fit_camera` leaves around the objects: a tenth of the frame's
/// half-size each side.
pub const FIT_MARGIN: f64 = 1.1;

/// A sphere holding every vertex of every object in world space (the
/// centre of their bounding box, and the farthest vertex from it); `None`
/// for a scene with no vertices.
pub fn world_bounds(scene: &Scene, meshes: &[Mesh]) -> Option<(DVec3, f64)> {
    let world = || {
        scene.objects.iter().zip(meshes).flat_map(|(o, m)| {
            m.positions
                .iter()
                .map(move |p| o.transform.transform_point3(*p))
        })
    };
    let (lo, hi) = world().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), p| {
        (lo.min(p), hi.max(p))
    });
    if !lo.is_finite() {
        return None;
    }
    let centre = (lo + hi) / 2.0;
    let radius = world().map(|p| p.distance(centre)).fold(0.0, f64::max);
    Some((centre, radius))
}

/// Each mesh's box in object space (lowest and highest corner); `None`
/// for a mesh with no vertices.
pub fn boxes(meshes: &[Mesh]) -> Vec<Option<(DVec3, DVec3)>> {
    meshes
        .iter()
        .map(|m| {
            let mut points = m.positions.iter();
            let first = *points.next()?;
            Some(points.fold((first, first), |(lo, hi), p| (lo.min(*p), hi.max(*p))))
        })
        .collect()
}

/// Refuses a scene, seen from its camera as it is (`camera_is` says
/// which), whose lights or objects (their meshes' `boxes`) reach farther
/// from the eye than `scene::MAX_EYE_REACH`, where the shaders' squared
/// distances would overflow, or whose values overflow the GPU's floats
/// (`Scene::check_view_fits_f32`).
pub fn check_eye_reach(
    scene: &Scene,
    boxes: &[Option<(DVec3, DVec3)>],
    camera_is: &str,
) -> Result<()> {
    check_reach_from(scene, &scene.camera, boxes, camera_is)
}

/// `check_eye_reach` for `scene` seen from `camera`.
pub fn check_reach_from(
    scene: &Scene,
    camera: &crate::scene::camera::Camera,
    boxes: &[Option<(DVec3, DVec3)>],
    camera_is: &str,
) -> Result<()> {
    scene.check_camera_fits_f32(camera, camera_is)?;
    let view = camera.view();
    let mut farthest = 0.0f64;
    for (object, bounds) in scene.objects.iter().zip(boxes) {
        let Some((lo, hi)) = bounds else { continue };
        let model_view = view * object.transform;
        let reach = (0..8)
            .map(|k| {
                let corner = DVec3::select(
                    glam::BVec3::new(k & 1 != 0, k & 2 != 0, k & 4 != 0),
                    *hi,
                    *lo,
                );
                model_view.transform_point3(corner).length()
            })
            .fold(0.0, f64::max);
        if !reach.is_finite() || reach > crate::scene::MAX_EYE_REACH {
            return Err(Error::input(
                object.at.clone(),
                format!(
                    "seen from {camera_is}, this object reaches {reach:.2e} units from the eye, \
                     beyond {:.0e}: the GPU squares eye-space distances in 32-bit floats; scale \
                     the scene down",
                    crate::scene::MAX_EYE_REACH
                ),
            ));
        }
        farthest = farthest.max(reach);
    }
    check_pixel_resolvable(scene, camera, farthest, camera_is)
}

/// The finest pixel 32-bit floats draw right, as a share of the distances
/// the GPU computes with: a point's eye-space coordinates are rounded to
/// 2^-24 of their size, so a pixel must be at least 2^-23 of them for the
/// rounding to stay within half a pixel.
pub const FINEST_PIXEL: f64 = 1.0 / (1u64 << 23) as f64;

/// Refuses a camera whose pixels are too fine for the GPU's floats (a
/// perspective `fov_y` of 1e-8 degrees, an orthographic `height` of 1e-9):
/// drawn, such a frame loses covered pixels to rounding, so it is refused
/// rather than drawn wrong. `farthest` is the objects' farthest reach from
/// the eye.
fn check_pixel_resolvable(
    scene: &Scene,
    camera: &crate::scene::camera::Camera,
    farthest: f64,
    camera_is: &str,
) -> Result<()> {
    use crate::scene::camera::Lens;
    // The finest pixels are those of the tallest viewport an object is
    // drawn in (the gallery draws each cell in its own).
    let (width, height) = (scene.output.width, scene.output.height);
    let rows = scene
        .objects
        .iter()
        .map(|o| o.viewport_in(width, height)[3])
        .max()
        .unwrap_or(height)
        .max(1);
    let rows = f64::from(rows);
    let (pixel, of, fix) = match camera.lens {
        // A pixel's angle: its footprint over the distance it is seen at.
        Lens::Perspective { fov_y } => (
            2.0 * (fov_y.to_radians() / 2.0).tan() / rows,
            "of the distance it is seen at".to_string(),
            format!(
                "widen fov_y to at least {:.3} degrees",
                2.0 * (FINEST_PIXEL * rows / 2.0).atan().to_degrees()
            ),
        ),
        // A pixel's size against the objects' farthest reach from the eye.
        Lens::Orthographic { height } if farthest > 0.0 => (
            height / rows / farthest,
            format!("of the objects' reach of {farthest:.3e} from the eye"),
            format!(
                "give the orthographic camera a height of at least {:.3e}",
                FINEST_PIXEL * farthest * rows
            ),
        ),
        Lens::Orthographic { .. } => return Ok(()),
    };
    if pixel >= FINEST_PIXEL {
        return Ok(());
    }
    Err(Error::Usage(format!(
        "{}: seen from {camera_is}, a pixel is {pixel:.2e} {of}; the GPU's 32-bit floats \
         resolve no finer than {FINEST_PIXEL:.2e}, so the frame would lose pixels: {fix}",
        scene.path.display()
    )))
}

/// `[camera] fit` or `--fit`: the camera moved along and across its viewing
/// direction so the objects' vertices fill the view, less `FIT_MARGIN`
/// (`Camera::fit`).
pub fn fit_camera(scene: &mut Scene, meshes: &[Mesh]) {
    let points = scene.objects.iter().zip(meshes).flat_map(|(o, m)| {
        m.positions
            .iter()
            .map(move |p| o.transform.transform_point3(*p))
    });
    scene.camera.fit(points, FIT_MARGIN);
}

/// The unit sphere a ray-cast sphere casts its shadow with: 256 segments,
/// whose outline is within 1e-4 of the circle's (built once).
pub fn shadow_sphere() -> &'static Mesh {
    static SPHERE: std::sync::OnceLock<Mesh> = std::sync::OnceLock::new();
    SPHERE.get_or_init(|| {
        let g = primitives::sphere(256);
        Mesh {
            normals: g.file_normals.unwrap_or_default(),
            positions: g.positions,
            indices: g.indices,
            closed: true,
            ..Mesh::default()
        }
    })
}

/// Bytes of a vertex as the GPU takes it: a position and a normal, three
/// 32-bit floats each; a texture coordinate, two; an 8-bit RGBA colour.
pub const GPU_VERTEX_BYTES: u64 = 36;

/// A sphere holding an object's mesh, of object-space `bounds` (its box,
/// `boxes`), in world space: about the box's centre, through its farthest
/// corner. Constant time, whatever the mesh.
pub fn world_sphere(object: &Object, bounds: Option<(DVec3, DVec3)>) -> (DVec3, f64) {
    let Some((lo, hi)) = bounds else {
        return (object.transform.transform_point3(DVec3::ZERO), 0.0);
    };
    let centre = object.transform.transform_point3((lo + hi) / 2.0);
    let radius = (0..8)
        .map(|k| {
            let corner =
                DVec3::select(glam::BVec3::new(k & 1 != 0, k & 2 != 0, k & 4 != 0), hi, lo);
            object.transform.transform_point3(corner).distance(centre)
        })
        .fold(0.0, f64::max);
    (centre, radius)
}

/// The circumradius of a ray-cast sphere's bounding polyhedron (unit sphere).
pub fn sphere_bound_radius() -> f64 {
    primitives::sphere_bound().1
}

/// Whether a sphere's bounding polyhedron lies wholly between the camera's
/// near and far planes (so the eye is outside it too). Where it does not,
/// clipping cuts its front faces, and a ray-cast sphere is drawn through its
/// back faces instead; `quality = "auto"` ray-casts only spheres that fit.
pub fn sphere_bound_within_depth_range(scene: &Scene, o: &Object) -> bool {
    let view = scene.camera.view() * o.transform;
    let scale = view
        .x_axis
        .truncate()
        .length()
        .max(view.y_axis.truncate().length())
        .max(view.z_axis.truncate().length());
    let radius = scale * sphere_bound_radius();
    let depth = -view.w_axis.z;
    depth - radius > scene.camera.near && depth + radius < scene.camera.far
}

/// The triangles of a ray-cast sphere's bounding polyhedron.
pub fn sphere_bound_triangles() -> f64 {
    (primitives::sphere_bound().0.indices.len() / 3) as f64
}

/// Builds every object's mesh, ordered for the vertex cache; the first bad
/// mesh file ends it, and so does the first object that takes the scene past
/// the work budget (the built-in objects' counts are all checked before any
/// is built).
pub fn build_all(scene: &Scene) -> Result<Vec<Mesh>> {
    build_all_as(scene, Order::VertexCache)
}

/// `build_all`, with the triangle order chosen (benchmarks compare them).
pub fn build_all_as(scene: &Scene, order: Order) -> Result<Vec<Mesh>> {
    let limit = budget::triangle_limit();
    let mut estimated = 0;
    for o in &scene.objects {
        if let Some(t) = budget::source_triangles(o) {
            let t = budget::subdivided(t, o.subdivide);
            budget::check(o, t, estimated, limit)?;
            estimated += t;
        }
    }
    let mut used = 0;
    let mut meshes: Vec<Mesh> = Vec::with_capacity(scene.objects.len());
    let mut cache = BuildCache::default();
    // A mesh file drawn by several objects the same way is built (and
    // simplified, and ordered) once; each object still counts its triangles.
    // (the first object's mesh, the file's own triangles, for the budget)
    let mut built: HashMap<String, (usize, u64)> = HashMap::new();
    for o in &scene.objects {
        let key = build_key(o);
        if let Some(&(first, source)) = key.as_ref().and_then(|k| built.get(k)) {
            budget::check(o, budget::subdivided(source, o.subdivide), used, limit)?;
            let mesh = meshes[first].clone();
            used += mesh.triangle_count() as u64;
            meshes.push(mesh);
            continue;
        }
        let mut mesh = build_within(o, used, limit, &mut cache)?;
        if order == Order::VertexCache {
            order_for_vertex_cache(&mut mesh);
        }
        used += mesh.triangle_count() as u64;
        if let (Some(k), MeshSource::File { path, .. }) = (key, &o.mesh) {
            let source = (cache.files[path].0.indices.len() / 3) as u64;
            built.insert(k, (meshes.len(), source));
        }
        meshes.push(mesh);
    }
    Ok(meshes)
}

/// The lecture's face normal N = (P2 - P1) x (P3 - P1), not normalised: its
/// length is twice the face's area, and zero for a degenerate face.
pub fn face_normal(p1: DVec3, p2: DVec3, p3: DVec3) -> DVec3 {
    (p2 - p1).cross(p3 - p1)
}

/// Normalises, mapping a zero-length vector to zero (a degenerate face or a
/// vertex whose faces cancel has no direction; the lighting then gives ambient only).
pub fn normalize_or_zero(v: DVec3) -> DVec3 {
    let len = v.length();
    if len > 1e-300 {
        v / len
    } else {
        DVec3::ZERO
    }
}

/// Smooth vertex normals: N = N_sum / |N_sum| over the faces sharing the vertex,
/// with the face normals as the lecture writes them (area-weighted), so a
/// degenerate face contributes nothing.
pub fn smooth_normals(positions: &[DVec3], indices: &[u32]) -> Vec<DVec3> {
    let mut sums = vec![DVec3::ZERO; positions.len()];
    for t in indices.chunks_exact(3) {
        let [a, b, c] = [t[0] as usize, t[1] as usize, t[2] as usize];
        let n = face_normal(positions[a], positions[b], positions[c]);
        sums[a] += n;
        sums[b] += n;
        sums[c] += n;
    }
    sums.into_iter().map(normalize_or_zero).collect()
}

/// `smooth_normals` over the faces that share each position: vertices that
/// share a position but not their texture coordinates or colours (a
/// texture's seam) get one normal, so the seam does not crease.
pub fn smooth_normals_by_position(positions: &[DVec3], indices: &[u32]) -> Vec<DVec3> {
    let mut first: HashMap<[u64; 3], u32> = HashMap::with_capacity(positions.len());
    let group: Vec<u32> = positions
        .iter()
        .enumerate()
        .map(|(v, p)| {
            let bits = (*p + DVec3::ZERO).to_array().map(f64::to_bits);
            *first.entry(bits).or_insert(v as u32)
        })
        .collect();
    let shared: Vec<u32> = indices.iter().map(|&i| group[i as usize]).collect();
    let normals = smooth_normals(positions, &shared);
    group.iter().map(|&g| normals[g as usize]).collect()
}

/// Every triangle gets three vertices of its own carrying its unit face
/// normal (and each corner's texture coordinate and colour).
pub fn flat(g: &Geometry) -> Mesh {
    let mut mesh = Mesh::default();
    for t in g.indices.chunks_exact(3) {
        let p = [0, 1, 2].map(|k| g.positions[t[k] as usize]);
        let n = normalize_or_zero(face_normal(p[0], p[1], p[2]));
        for (k, q) in p.into_iter().enumerate() {
            mesh.indices.push(mesh.positions.len() as u32);
            mesh.positions.push(q);
            mesh.normals.push(n);
            push_attributes(
                (&mut mesh.uvs, &mut mesh.colors),
                (&g.uvs, &g.colors),
                t[k] as usize,
            );
        }
    }
    mesh
}

/// One level of midpoint subdivision: each triangle becomes four, and edges
/// shared by two triangles share their midpoint, so the mesh stays welded.
/// Positions stay on the original flat faces (the lecture's "subdivide large
/// polygons into smaller polygons"); file normals are averaged at midpoints.
pub fn subdivide(g: &Geometry) -> Geometry {
    let mut out = Geometry {
        positions: g.positions.clone(),
        indices: Vec::with_capacity(g.indices.len() * 4),
        file_normals: g.file_normals.clone(),
        // Each triangle's four are its material's.
        parts: g.parts.iter().flat_map(|&p| [p; 4]).collect(),
        uvs: g.uvs.clone(),
        colors: g.colors.clone(),
    };
    let mut midpoints: HashMap<(u32, u32), u32> = HashMap::new();
    let mut midpoint = |a: u32, b: u32, out: &mut Geometry| -> u32 {
        let key = (a.min(b), a.max(b));
        *midpoints.entry(key).or_insert_with(|| {
            let (pa, pb) = (out.positions[a as usize], out.positions[b as usize]);
            out.positions.push((pa + pb) * 0.5);
            if let Some(n) = &mut out.file_normals {
                let m = normalize_or_zero(n[a as usize] + n[b as usize]);
                n.push(m);
            }
            if !out.uvs.is_empty() {
                let m = (out.uvs[a as usize] + out.uvs[b as usize]) * 0.5;
                out.uvs.push(m);
            }
            if !out.colors.is_empty() {
                let m = quantize_color((out.colors[a as usize] + out.colors[b as usize]) * 0.5);
                out.colors.push(m);
            }
            (out.positions.len() - 1) as u32
        })
    };
    for t in g.indices.chunks_exact(3) {
        let (a, b, c) = (t[0], t[1], t[2]);
        let ab = midpoint(a, b, &mut out);
        let bc = midpoint(b, c, &mut out);
        let ca = midpoint(c, a, &mut out);
        out.indices
            .extend_from_slice(&[a, ab, ca, ab, b, bc, ca, bc, c, ab, bc, ca]);
    }
    out
}

#[cfg(test)]
mod tests;
