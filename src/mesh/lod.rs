//! Levels of detail for imported meshes (`quality = "auto"`): fewer
//! triangles through meshoptimizer's simplifier, and the two measures the
//! quality pass judges a level by: how far its surface moved, and how far
//! its normals turn along an edge (what interpolated shading's error grows
//! with, as the sphere calibration measures it by segments).

use glam::DVec3;

use crate::mesh::Mesh;

/// The indices of `mesh` simplified towards `target` triangles (a subset of
/// its vertices), and the most any point moved, in object units
/// (meshoptimizer's absolute error).
fn simplified(mesh: &Mesh, target: usize) -> (Vec<u32>, f64) {
    let positions: Vec<[f32; 3]> = mesh
        .positions
        .iter()
        .map(|p| p.as_vec3().to_array())
        .collect();
    let mut error = 0.0f32;
    let indices = meshopt::simplify_decoder(
        &shared_corners(mesh),
        &positions,
        target * 3,
        f32::MAX,
        // Border edges stay: an open mesh keeps its outline, and a mesh
        // file's material parts (`split_by_file_material`) still meet.
        meshopt::SimplifyOptions::ErrorAbsolute | meshopt::SimplifyOptions::LockBorder,
        Some(&mut error),
    );
    (indices, f64::from(error))
}

/// `mesh`'s indices with each vertex replaced by the first of those with
/// its position and normal: the same triangles, drawn the same, but joined
/// where an exporter duplicated vertices (a UV sphere's seam and poles, for
/// its texture coordinates). The simplifier then sees one surface, not
/// pieces whose borders it must keep apart (collapsing each side of a seam
/// on its own opened the mesh, and it lost back-face culling).
fn shared_corners(mesh: &Mesh) -> Vec<u32> {
    // A texture's seam keeps its sides apart: their texture coordinates
    // (or colours) differ, so the same corner is drawn differently.
    let key = |v: usize| {
        // +0.0 and -0.0 are one value.
        let (p, n) = (
            mesh.positions[v] + DVec3::ZERO,
            mesh.normals[v] + DVec3::ZERO,
        );
        let uv = mesh.uvs.get(v).copied().unwrap_or_default();
        let c = mesh.colors.get(v).copied().unwrap_or_default();
        [p.x, p.y, p.z, n.x, n.y, n.z, uv.x, uv.y, c.x, c.y, c.z].map(f64::to_bits)
    };
    let mut first: std::collections::HashMap<[u64; 11], u32> =
        std::collections::HashMap::with_capacity(mesh.positions.len());
    let remap: Vec<u32> = (0..mesh.positions.len())
        .map(|v| *first.entry(key(v)).or_insert(v as u32))
        .collect();
    mesh.indices.iter().map(|&i| remap[i as usize]).collect()
}

/// `mesh` simplified towards `target` triangles, keeping a subset of its
/// vertices with their normals. The vertex buffer is unchanged
/// (vertex-cache ordering drops the unused vertices).
pub fn simplify(mesh: &Mesh, target: usize) -> Mesh {
    if crowded(mesh) {
        return mesh.clone();
    }
    let (indices, _) = simplified(mesh, target);
    let closed = crate::mesh::closed::closed_and_outward(&mesh.positions, &indices);
    Mesh {
        positions: mesh.positions.clone(),
        normals: mesh.normals.clone(),
        indices,
        closed,
        uvs: mesh.uvs.clone(),
        colors: mesh.colors.clone(),
    }
}

/// One level of detail of a mesh, as the quality pass judges it.
#[derive(Debug, Clone, PartialEq)]
pub struct Level {
    /// The target it was simplified towards (`Object::simplify`); `None`
    /// for the full mesh.
    pub target: Option<usize>,
    pub triangles: usize,
    /// The most any point moved, in object units.
    pub shift: f64,
    /// `normal_turn_p99` of the level.
    pub turn: f64,
}

/// A mesh's levels: the full mesh, then simplified towards its triangles
/// divided by each of `divisors` (after the first, 1), until the simplifier
/// can go no further, less any level not closed where the full mesh is
/// (or closed where it is not); with the full mesh's triangles and bound
/// radius.
#[derive(Debug, Clone, PartialEq)]
pub struct Levels {
    pub full_triangles: usize,
    pub radius: f64,
    pub levels: Vec<Level>,
}

/// The most triangles one vertex may have for a mesh to be simplified:
/// the simplifier's time grows with the square of a vertex's valence (an
/// n-gon fanned from one corner), so such a mesh keeps its full level
/// only. Ordinary meshes are far below it.
pub const MAX_SIMPLIFY_VALENCE: usize = 1024;

/// Whether some vertex of `mesh` has more than `MAX_SIMPLIFY_VALENCE` triangles.
fn crowded(mesh: &Mesh) -> bool {
    let mut valence = vec![0u32; mesh.positions.len()];
    mesh.indices.iter().any(|&i| {
        let v = &mut valence[i as usize];
        *v += 1;
        *v as usize > MAX_SIMPLIFY_VALENCE
    })
}

pub fn levels(full: &Mesh, divisors: &[usize]) -> Levels {
    let full_triangles = full.triangle_count();
    let mut levels = Vec::new();
    let mut previous = usize::MAX;
    // A crowded mesh is not simplified: its full level only.
    let divisors = if crowded(full) {
        &divisors[..divisors.len().min(1)]
    } else {
        divisors
    };
    for &divisor in divisors {
        let target = (divisor > 1).then_some(full_triangles / divisor);
        let (indices, shift) = match target {
            None => (full.indices.clone(), 0.0),
            Some(t) => simplified(full, t),
        };
        let triangles = indices.len() / 3;
        if triangles == 0 || triangles >= previous {
            break; // the simplifier can go no further
        }
        previous = triangles;
        // A level must keep the culling its mesh had (`cull = "auto"`): one
        // the simplifier opened would draw back faces, and cost more than
        // the full mesh it stands for.
        if target.is_some()
            && crate::mesh::closed::closed_and_outward(&full.positions, &indices) != full.closed
        {
            continue;
        }
        levels.push(Level {
            target,
            triangles,
            shift,
            turn: normal_turn_p99(&full.normals, &indices),
        });
    }
    Levels {
        full_triangles,
        radius: bound_radius(full),
        levels,
    }
}

/// The 99th percentile, over the mesh's edges, of the angle in radians
/// between the normals at an edge's two ends. A UV sphere of N segments
/// turns 2 pi / N along every edge.
pub fn normal_turn_p99(normals: &[DVec3], indices: &[u32]) -> f64 {
    let mut turns: Vec<f64> = indices
        .chunks_exact(3)
        .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
        .map(|(a, b)| angle(normals[a as usize], normals[b as usize]))
        .collect();
    if turns.is_empty() {
        return 0.0;
    }
    turns.sort_by(f64::total_cmp);
    turns[(turns.len() - 1) * 99 / 100]
}

fn angle(a: DVec3, b: DVec3) -> f64 {
    let (a, b) = (a.normalize_or_zero(), b.normalize_or_zero());
    // atan2 of |a x b| and a.b: exact for small angles, where acos is not.
    a.cross(b).length().atan2(a.dot(b))
}

/// The radius, about the object-space origin, that holds every vertex.
pub fn bound_radius(mesh: &Mesh) -> f64 {
    mesh.positions
        .iter()
        .map(|p| p.length())
        .fold(0.0, f64::max)
}

/// `normal_turn_p99` of the built-in UV sphere of `segments` with its exact
/// normals: what the sphere calibration's meshes turn by (its diagonal
/// edges turn about sqrt 2 times 2 pi / N), to compare a level with.
pub fn sphere_turn_p99(segments: u32) -> f64 {
    let g = crate::mesh::primitives::sphere(segments);
    let normals = g.file_normals.unwrap_or_else(|| g.positions.clone());
    normal_turn_p99(&normals, &g.indices)
}
