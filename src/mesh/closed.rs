//! Whether a mesh may be back-face culled (`cull = "auto"`): it must be
//! closed and consistently wound outward once coincident vertices are
//! welded by position (an exported UV sphere duplicates its seam and pole
//! vertices, so it is closed only by position, not by index). Then no back
//! face can be seen from outside, and culling changes no pixel.

use std::collections::HashMap;

use glam::DVec3;

/// Closed (every edge used by exactly two faces, once in each direction,
/// after welding by position) with positive volume (counter-clockwise seen
/// from outside). Degenerate faces are left out: they cover nothing.
pub fn closed_and_outward(positions: &[DVec3], indices: &[u32]) -> bool {
    if indices.is_empty() {
        return false;
    }
    let mut ids: HashMap<[u64; 3], u32> = HashMap::with_capacity(positions.len());
    let welded: Vec<u32> = positions
        .iter()
        .map(|p| {
            // +0.0 and -0.0 are one position.
            let key = (*p + DVec3::ZERO).to_array().map(f64::to_bits);
            let next = ids.len() as u32;
            *ids.entry(key).or_insert(next)
        })
        .collect();
    let mut edges: HashMap<(u32, u32), i32> = HashMap::with_capacity(indices.len());
    let mut volume = 0.0;
    for t in indices.chunks_exact(3) {
        let [a, b, c] = [0, 1, 2].map(|k| welded[t[k] as usize]);
        if a == b || b == c || c == a {
            continue;
        }
        for (from, to) in [(a, b), (b, c), (c, a)] {
            *edges.entry((from, to)).or_insert(0) += 1;
        }
        let [p, q, r] = [0, 1, 2].map(|k| positions[t[k] as usize]);
        volume += p.dot(q.cross(r));
    }
    let paired = edges
        .iter()
        .all(|(&(from, to), &n)| n == 1 && edges.get(&(to, from)) == Some(&1));
    paired && volume > 0.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::primitives;

    #[test]
    fn closed_primitives_are_closed_and_outward() {
        for g in [
            primitives::sphere(16),
            primitives::cube(),
            primitives::torus(12, false),
            primitives::torus(12, true),
            primitives::textured_sphere(16),
        ] {
            assert!(closed_and_outward(&g.positions, &g.indices));
        }
        let plane = primitives::plane(2);
        assert!(
            !closed_and_outward(&plane.positions, &plane.indices),
            "open"
        );
    }

    #[test]
    fn inside_out_or_open_meshes_are_not() {
        let g = primitives::cube();
        let flipped: Vec<u32> = g
            .indices
            .chunks_exact(3)
            .flat_map(|t| [t[0], t[2], t[1]])
            .collect();
        assert!(!closed_and_outward(&g.positions, &flipped), "inside out");
        let open = &g.indices[3..];
        assert!(!closed_and_outward(&g.positions, open), "a face missing");
        // One face wound the wrong way: its edges are not paired.
        let mut mixed = g.indices.clone();
        mixed.swap(1, 2);
        assert!(!closed_and_outward(&g.positions, &mixed));
    }

    #[test]
    fn duplicated_seam_vertices_are_welded() {
        // The cube with every face's corners its own vertices (as an export
        // with per-face normals writes it): closed by position only.
        let g = primitives::cube();
        let mut positions = Vec::new();
        let mut indices = Vec::new();
        for &i in &g.indices {
            indices.push(positions.len() as u32);
            positions.push(g.positions[i as usize]);
        }
        assert!(closed_and_outward(&positions, &indices));
    }
}
