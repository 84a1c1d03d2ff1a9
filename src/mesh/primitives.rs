//! Built-in primitives, in object space, counter-clockwise seen from outside.
//! Each carries its exact normals as `file_normals` (used with `normals = "file"`);
//! by default the lecture's smooth normals are derived from the faces instead.
//! Vertices are shared wherever the surface is smooth, so that derivation
//! averages across every face at a vertex (no seam on the sphere).

use std::f64::consts::{PI, TAU};

use glam::{DVec2, DVec3};

use super::Geometry;

/// A unit-radius UV sphere: `segments` slices around Y, `segments / 2` stacks.
/// Triangles: 2 * segments * (segments / 2 - 1).
pub fn sphere(segments: u32) -> Geometry {
    let slices = segments.max(3);
    let stacks = (segments / 2).max(2);
    let mut positions = vec![DVec3::Y];
    for j in 1..stacks {
        let theta = PI * f64::from(j) / f64::from(stacks);
        for i in 0..slices {
            let phi = TAU * f64::from(i) / f64::from(slices);
            positions.push(DVec3::new(
                theta.sin() * phi.cos(),
                theta.cos(),
                -theta.sin() * phi.sin(),
            ));
        }
    }
    positions.push(-DVec3::Y);
    let south = (positions.len() - 1) as u32;
    let ring = |j: u32, i: u32| 1 + (j - 1) * slices + i % slices;
    let mut indices = Vec::new();
    for i in 0..slices {
        indices.extend_from_slice(&[0, ring(1, i), ring(1, i + 1)]);
        indices.extend_from_slice(&[south, ring(stacks - 1, i + 1), ring(stacks - 1, i)]);
    }
    for j in 1..stacks - 1 {
        for i in 0..slices {
            let (a, b, c, d) = (
                ring(j, i),
                ring(j, i + 1),
                ring(j + 1, i),
                ring(j + 1, i + 1),
            );
            indices.extend_from_slice(&[a, c, d, a, d, b]);
        }
    }
    let normals = positions.clone();
    Geometry {
        positions,
        indices,
        file_normals: Some(normals),
        ..Geometry::default()
    }
}

/// `sphere` with texture coordinates: longitude as u (0 to 1 around Y from
/// +X, as `phi` turns), latitude as v (0 at the north pole), so the seam
/// column and each pole's corners are vertices of their own, at the same
/// positions (`smooth_normals_by_position` keeps them uncreased). The same
/// triangles as `sphere`.
pub fn textured_sphere(segments: u32) -> Geometry {
    let slices = segments.max(3);
    let stacks = (segments / 2).max(2);
    let plain = sphere(segments);
    let mut g = Geometry::default();
    let at = |j: u32, i: u32| j * (slices + 1) + i;
    for j in 0..=stacks {
        for i in 0..=slices {
            let p = match j {
                0 => DVec3::Y,
                j if j == stacks => -DVec3::Y,
                j => plain.positions[(1 + (j - 1) * slices + i % slices) as usize],
            };
            g.positions.push(p);
            // A pole's corner sits mid-slice, where its triangle's texels are.
            let u = match j {
                0 => f64::from(i) + 0.5,
                j if j == stacks => f64::from(i) + 0.5,
                _ => f64::from(i),
            } / f64::from(slices);
            g.uvs.push(DVec2::new(u, f64::from(j) / f64::from(stacks)));
        }
    }
    for i in 0..slices {
        g.indices
            .extend_from_slice(&[at(0, i), at(1, i), at(1, i + 1)]);
        g.indices
            .extend_from_slice(&[at(stacks, i), at(stacks - 1, i + 1), at(stacks - 1, i)]);
    }
    for j in 1..stacks - 1 {
        for i in 0..slices {
            let (a, b, c, d) = (at(j, i), at(j, i + 1), at(j + 1, i), at(j + 1, i + 1));
            g.indices.extend_from_slice(&[a, c, d, a, d, b]);
        }
    }
    g.file_normals = Some(g.positions.clone());
    g
}

/// The bounding polyhedron of a ray-cast unit sphere: an icosahedron split once
/// (80 faces), its vertices on the unit sphere, then scaled until every face
/// is at least tangent to the sphere, so it encloses it. Seen from any side its
/// outline covers the sphere's with about 5-10% to spare; the fragment shader
/// finds the sphere inside it. Returns the geometry and its circumradius.
pub fn sphere_bound() -> (Geometry, f64) {
    let phi = (1.0 + 5f64.sqrt()) / 2.0;
    let mut positions = Vec::new();
    for a in [-1.0, 1.0] {
        for b in [-phi, phi] {
            positions.push(DVec3::new(0.0, a, b));
            positions.push(DVec3::new(a, b, 0.0));
            positions.push(DVec3::new(b, 0.0, a));
        }
    }
    // The faces are the triples of vertices 2 apart (the edge length), turned
    // counter-clockwise seen from outside.
    let mut indices = Vec::new();
    let n = positions.len();
    let edge = |i: usize, j: usize| ((positions[i] - positions[j]).length() - 2.0).abs() < 1e-9;
    for i in 0..n {
        for j in i + 1..n {
            for k in j + 1..n {
                if edge(i, j) && edge(j, k) && edge(i, k) {
                    let (a, b, c) = (positions[i], positions[j], positions[k]);
                    let outward = (b - a).cross(c - a).dot(a + b + c) > 0.0;
                    let [i, j, k] = [i, j, k].map(|x| x as u32);
                    indices.extend_from_slice(&if outward { [i, j, k] } else { [i, k, j] });
                }
            }
        }
    }
    let mut g = super::subdivide(&Geometry {
        positions,
        indices,
        ..Geometry::default()
    });
    for p in &mut g.positions {
        *p = p.normalize();
    }
    let inradius = g
        .indices
        .chunks_exact(3)
        .map(|t| {
            let [a, b, c] = [t[0], t[1], t[2]].map(|i| g.positions[i as usize]);
            (b - a).cross(c - a).normalize().dot(a)
        })
        .fold(f64::INFINITY, f64::min);
    // A hair more than tangent, so rounding cannot put a face inside the sphere.
    let scale = (1.0 + 1e-6) / inradius;
    for p in &mut g.positions {
        *p *= scale;
    }
    g.file_normals = Some(g.positions.iter().map(|p| p.normalize()).collect());
    (g, scale)
}

/// A cube from -1 to 1; each face has its own four vertices (a cube's edges are creases).
pub fn cube() -> Geometry {
    let mut g = Geometry {
        file_normals: Some(Vec::new()),
        ..Default::default()
    };
    for axis in 0..3 {
        for sign in [1.0, -1.0] {
            let mut n = DVec3::ZERO;
            n[axis] = sign;
            // u, v span the face so that u x v = n.
            let mut u = DVec3::ZERO;
            u[(axis + 1) % 3] = 1.0;
            let v = n.cross(u);
            let base = g.positions.len() as u32;
            for (su, sv) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                g.positions.push(n + u * su + v * sv);
                g.file_normals.as_mut().unwrap().push(n);
                // Each face shows the whole texture, upright along +v.
                g.uvs.push(DVec2::new((su + 1.0) / 2.0, (1.0 - sv) / 2.0));
            }
            g.indices
                .extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
        }
    }
    g
}

/// The square -1..1 in the XZ plane facing +Y, as `subdivisions` x `subdivisions` quads.
pub fn plane(subdivisions: u32) -> Geometry {
    let n = subdivisions.max(1);
    let coord = |k: u32| -1.0 + 2.0 * f64::from(k) / f64::from(n);
    let mut positions = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            positions.push(DVec3::new(coord(i), 0.0, coord(j)));
        }
    }
    let at = |i: u32, j: u32| j * (n + 1) + i;
    let mut indices = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let (p00, p10, p01, p11) = (at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1));
            indices.extend_from_slice(&[p00, p01, p11, p00, p11, p10]);
        }
    }
    let normals = vec![DVec3::Y; positions.len()];
    // u along +X, v along +Z: seen from above with -Z up, the texture is upright.
    let uvs = positions
        .iter()
        .map(|p| DVec2::new((p.x + 1.0) / 2.0, (p.z + 1.0) / 2.0))
        .collect();
    Geometry {
        positions,
        indices,
        file_normals: Some(normals),
        uvs,
        ..Geometry::default()
    }
}

/// A torus about Y: major radius 1, minor radius 0.4; `segments` around the
/// ring, `segments / 2` around the tube.
///
/// `textured`: with texture coordinates, u around the ring and v around
/// the tube, each seam's vertices doubled (at the same positions).
pub fn torus(segments: u32, textured: bool) -> Geometry {
    let (major, minor) = (1.0, 0.4);
    let ring = segments.max(3);
    let tube = (segments / 2).max(3);
    let seam = u32::from(textured);
    let mut positions = Vec::new();
    let mut normals = Vec::new();
    let mut uvs = Vec::new();
    for i in 0..ring + seam {
        let phi = TAU * f64::from(i % ring) / f64::from(ring);
        let radial = DVec3::new(phi.cos(), 0.0, -phi.sin());
        for j in 0..tube + seam {
            let theta = TAU * f64::from(j % tube) / f64::from(tube);
            let n = radial * theta.cos() + DVec3::Y * theta.sin();
            positions.push(radial * major + n * minor);
            normals.push(n);
            if textured {
                uvs.push(DVec2::new(
                    f64::from(i) / f64::from(ring),
                    f64::from(j) / f64::from(tube),
                ));
            }
        }
    }
    let (rows, columns) = (ring + seam, tube + seam);
    let at = |i: u32, j: u32| (i % rows) * columns + j % columns;
    let mut indices = Vec::new();
    for i in 0..ring {
        for j in 0..tube {
            let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1));
            indices.extend_from_slice(&[a, b, d, a, d, c]);
        }
    }
    Geometry {
        positions,
        indices,
        file_normals: Some(normals),
        uvs,
        ..Geometry::default()
    }
}
