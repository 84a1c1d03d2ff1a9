//! Levels of detail for imported meshes (`quality = "auto"`): fewer
//! triangles through meshoptimizer's simplifier, and the two measures the
//! quality pass judges a level by: how far its surface moved, and how far
//! its normals turn along an edge (what interpolated shading's error grows
//! with, as the sphere calibration measures it by segments).

use glam::DVec3;

use crate::mesh::Mesh;

/// `mesh` simplified towards `target` triangles, keeping a subset of its
/// vertices with their normals; and the most any point moved, in object
/// units (meshoptimizer's absolute error). The vertex buffer is unchanged
/// (vertex-cache ordering drops the unused vertices).
pub fn simplify(mesh: &Mesh, target: usize) -> (Mesh, f64) {
    let positions: Vec<[f32; 3]> = mesh
        .positions
        .iter()
        .map(|p| p.as_vec3().to_array())
        .collect();
    let mut error = 0.0f32;
    let indices = meshopt::simplify_decoder(
        &mesh.indices,
        &positions,
        target * 3,
        f32::MAX,
        meshopt::SimplifyOptions::ErrorAbsolute,
        Some(&mut error),
    );
    let simplified = Mesh {
        positions: mesh.positions.clone(),
        normals: mesh.normals.clone(),
        indices,
        closed: false,
    };
    let closed =
        crate::mesh::closed::closed_and_outward(&simplified.positions, &simplified.indices);
    (
        Mesh {
            closed,
            ..simplified
        },
        f64::from(error),
    )
}

/// The 99th percentile, over the mesh's edges, of the angle in radians
/// between the normals at an edge's two ends. A UV sphere of N segments
/// turns 2 pi / N along every edge.
pub fn normal_turn_p99(mesh: &Mesh) -> f64 {
    let mut turns: Vec<f64> = mesh
        .indices
        .chunks_exact(3)
        .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
        .map(|(a, b)| angle(mesh.normals[a as usize], mesh.normals[b as usize]))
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
    normal_turn_p99(&Mesh {
        normals: g.file_normals.unwrap_or_else(|| g.positions.clone()),
        positions: g.positions,
        indices: g.indices,
        closed: true,
    })
}
