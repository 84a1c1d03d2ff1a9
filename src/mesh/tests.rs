use glam::DVec3;

use super::*;

/// Every face of a closed convex primitive centred at the origin faces outwards.
fn assert_outward(g: &Geometry, what: &str) {
    for t in g.indices.chunks_exact(3) {
        let p = [0, 1, 2].map(|k| g.positions[t[k] as usize]);
        let centroid = (p[0] + p[1] + p[2]) / 3.0;
        assert!(
            face_normal(p[0], p[1], p[2]).dot(centroid) > 0.0,
            "{what}: inward face {t:?}"
        );
    }
}

#[test]
fn primitives_wind_counter_clockwise_from_outside() {
    assert_outward(&primitives::sphere(8), "sphere");
    assert_outward(&primitives::cube(), "cube");
    let plane = primitives::plane(3);
    for t in plane.indices.chunks_exact(3) {
        let p = [0, 1, 2].map(|k| plane.positions[t[k] as usize]);
        assert!(face_normal(p[0], p[1], p[2]).y > 0.0);
    }
    // The torus is not convex: compare with its exact normals instead.
    let torus = primitives::torus(12, false);
    let normals = torus.file_normals.as_ref().unwrap();
    for t in torus.indices.chunks_exact(3) {
        let p = [0, 1, 2].map(|k| torus.positions[t[k] as usize]);
        assert!(face_normal(p[0], p[1], p[2]).dot(normals[t[0] as usize]) > 0.0);
    }
}

#[test]
fn sphere_counts_and_shared_seam() {
    let s = primitives::sphere(64);
    assert_eq!(s.indices.len() / 3, 2 * 64 * 31);
    assert_eq!(s.positions.len(), 2 + 64 * 31);
    assert!(s.positions.iter().all(|p| (p.length() - 1.0).abs() < 1e-12));
}

#[test]
fn face_normal_is_the_lectures_cross_product() {
    let n = face_normal(
        DVec3::ZERO,
        DVec3::new(2.0, 0.0, 0.0),
        DVec3::new(0.0, 3.0, 0.0),
    );
    assert_eq!(n, DVec3::new(0.0, 0.0, 6.0));
}

#[test]
fn smooth_normals_sum_adjacent_faces_and_ignore_degenerate_ones() {
    // Two faces meeting at a 90 degree crease along the Y axis, plus a degenerate
    // triangle (repeated vertex) touching vertex 0.
    let positions = vec![
        DVec3::ZERO,
        DVec3::Y,
        DVec3::X,
        DVec3::Z,
        DVec3::new(5.0, 5.0, 5.0),
    ];
    // A = (0, 2, 1): (X - 0) x (Y - 0) = +Z. B = (0, 1, 3): Y x Z = +X.
    let indices = vec![0, 2, 1, 0, 1, 3, 0, 4, 4];
    let n = smooth_normals(&positions, &indices);
    let expected = DVec3::new(1.0, 0.0, 1.0).normalize();
    assert!((n[0] - expected).length() < 1e-15, "{:?}", n[0]);
    assert!((n[1] - expected).length() < 1e-15);
    assert_eq!(n[2], DVec3::Z);
    assert_eq!(n[3], DVec3::X);
    // Vertex 4 is only in the degenerate face: no direction at all, not NaN.
    assert_eq!(n[4], DVec3::ZERO);
}

#[test]
fn smooth_sphere_normals_approach_the_exact_ones() {
    let s = primitives::sphere(64);
    let n = smooth_normals(&s.positions, &s.indices);
    let worst = n
        .iter()
        .zip(&s.positions)
        .map(|(n, p)| n.dot(*p).clamp(-1.0, 1.0).acos().to_degrees())
        .fold(0.0, f64::max);
    assert!(worst < 1.0, "worst smooth-normal error {worst} degrees");
}

#[test]
fn flat_meshes_give_each_triangle_its_face_normal() {
    let m = flat(&primitives::cube());
    assert_eq!(m.positions.len(), 36);
    for t in m.triangles() {
        let n = face_normal(m.positions[t[0]], m.positions[t[1]], m.positions[t[2]]).normalize();
        for k in t {
            assert_eq!(m.normals[k], n);
        }
    }
}

#[test]
fn subdivision_quadruples_triangles_and_keeps_the_mesh_welded() {
    let plane = primitives::plane(1);
    let once = subdivide(&plane);
    assert_eq!(once.indices.len(), 4 * plane.indices.len());
    // 4 corners + 5 edge midpoints (the diagonal is shared).
    assert_eq!(once.positions.len(), 9);
    let twice = subdivide(&once);
    assert_eq!(twice.indices.len(), 16 * plane.indices.len());
    assert_eq!(twice.positions.len(), 25);
    // Midpoints stay on the face, and file normals stay unit.
    assert!(twice.positions.iter().all(|p| p.y == 0.0));
    assert!(twice.file_normals.unwrap().iter().all(|n| *n == DVec3::Y));
}

#[test]
fn sphere_bound_encloses_the_sphere_tightly() {
    let (g, radius) = primitives::sphere_bound();
    assert_eq!(g.indices.len() / 3, 80);
    let mut nearest = f64::INFINITY;
    for t in g.indices.chunks_exact(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| g.positions[i as usize]);
        let n = face_normal(a, b, c).normalize();
        // Outward, and no nearer the centre than the sphere's surface.
        assert!(n.dot(a + b + c) > 0.0);
        let distance = n.dot(a);
        assert!((1.0..1.02).contains(&distance), "face at {distance}");
        nearest = nearest.min(distance);
    }
    // The nearest faces touch the sphere.
    assert!(nearest < 1.0 + 1e-5, "nearest face at {nearest}");
    for p in &g.positions {
        assert!((p.length() - radius).abs() < 1e-12);
    }
    // Mean outline area over views is a quarter of the surface area (Cauchy):
    // how much more than the sphere's pi the fragment shader must visit.
    let area: f64 = g
        .indices
        .chunks_exact(3)
        .map(|t| {
            let [a, b, c] = [t[0], t[1], t[2]].map(|i| g.positions[i as usize]);
            face_normal(a, b, c).length() / 2.0
        })
        .sum();
    let overdraw = area / 4.0 / std::f64::consts::PI;
    println!("bound: circumradius {radius:.4}, mean outline {overdraw:.3} x the sphere's");
    assert!(overdraw < 1.1, "{overdraw}");
}

/// Vertex-cache order keeps every triangle (as its three positions, in its
/// winding) and shades fewer vertices per triangle through a small FIFO cache.
#[test]
fn vertex_cache_order_keeps_the_triangles_and_reuses_vertices() {
    let g = primitives::sphere(48);
    let mut mesh = Mesh {
        normals: g.file_normals.clone().unwrap(),
        positions: g.positions.clone(),
        indices: g.indices.clone(),
        closed: true,
        ..Mesh::default()
    };
    let triangles = |m: &Mesh| {
        let mut t: Vec<[[u64; 3]; 3]> = m
            .triangles()
            .map(|t| {
                let k = t.map(|i| m.positions[i].to_array().map(f64::to_bits));
                // Rotate so the smallest corner is first: same winding, one form.
                let r = (0..3).min_by_key(|&j| k[j]).unwrap();
                [k[r], k[(r + 1) % 3], k[(r + 2) % 3]]
            })
            .collect();
        t.sort();
        t
    };
    // Average vertices shaded per triangle with a 16-entry FIFO cache.
    let acmr = |m: &Mesh| {
        let mut cache = std::collections::VecDeque::new();
        let mut misses = 0;
        for &i in &m.indices {
            if !cache.contains(&i) {
                misses += 1;
                cache.push_back(i);
                if cache.len() > 16 {
                    cache.pop_front();
                }
            }
        }
        misses as f64 / m.triangle_count() as f64
    };
    let before = (triangles(&mesh), acmr(&mesh));
    order_for_vertex_cache(&mut mesh);
    assert_eq!(triangles(&mesh), before.0);
    let after = acmr(&mesh);
    assert!(after < before.1, "ACMR {} -> {after}", before.1);
    assert!(after < 0.8, "ACMR {after}");
}

/// `drawn` leaving out back faces only (`LeftOut::back_faces`): for a sphere in a perspective and an
/// orthographic view, a triangle is dropped only where the eye (or the view
/// direction) is clearly behind its plane, and every triangle facing the
/// eye is kept.
#[test]
fn drawn_drops_only_back_faces() {
    for camera in [
        "eye = [1.0, 2.0, 4.0]",
        "eye = [0.0, 0.0, 5.0]\nprojection = \"orthographic\"",
    ] {
        let text = format!(
            "[camera]\n{camera}\n[[object]]\nmesh = \"sphere\"\nsegments = 32\ntranslate = [0.3, -0.2, 0.0]\n"
        );
        let scene = Scene::parse(std::path::Path::new("facing.toml"), &text).unwrap();
        let object = &scene.objects[0];
        let mesh = build(object).unwrap();
        let t = scene.transforms(object);
        let back_faces = LeftOut {
            back_faces: true,
            coverless: None,
        };
        let kept = drawn(&mesh, &t.mvp, [0, 0, 256, 256], back_faces);
        let kept: std::collections::HashSet<&[u32]> = kept.chunks_exact(3).collect();
        let orthographic = camera.contains("orthographic");
        let (mut dropped, mut facing) = (0usize, 0);
        for tri in mesh.indices.chunks_exact(3) {
            let p = [0, 1, 2].map(|k| {
                t.model_view
                    .transform_point3(mesh.positions[tri[k] as usize])
            });
            let n = face_normal(p[0], p[1], p[2]);
            // Towards the eye: from the triangle to the origin of eye space,
            // or +z for the orthographic view.
            let to_eye = if orthographic { DVec3::Z } else { -p[0] };
            let cos = n.dot(to_eye.normalize());
            if kept.contains(tri) {
                assert!(cos > -0.2, "kept a clear back face (cos {cos})");
            } else {
                dropped += 1;
                assert!(cos < 0.0, "dropped a front face (cos {cos})");
            }
            facing += usize::from(cos > 0.0);
        }
        // Every clear back face (cos < -0.2) was dropped, above; the sphere
        // shows the eye about half its triangles.
        assert!(facing > 0 && kept.len() >= facing);
        assert!(
            dropped > mesh.triangle_count() / 3,
            "{camera}: dropped {dropped}"
        );
    }
}

/// `drawn` leaving out coverless triangles: a 256-segment sphere about 40
/// pixels across, in perspective, into an offset, non-square viewport, loses
/// many of its triangles; no triangle dropped comes near a pixel centre, by a
/// search independent of the code's: every centre near the triangle against
/// its barycentric coordinates, on a grid of points within the distance
/// snapping to the device's sub-pixel grid can move a corner (sqrt(2) *
/// 2^-bits), for Vulkan's coarsest 4 bits and lavapipe's 8; and a triangle
/// with a corner outside the clip volume is kept, however small.
#[test]
fn drawn_drops_only_triangles_that_cover_no_pixel_centre() {
    let text = "[camera]\neye = [0.0, 0.0, 5.0]\nfov_y = 30.0\n\
                [[object]]\nmesh = \"sphere\"\nsegments = 256\ntranslate = [0.2, -0.1, 0.0]\n";
    let scene = Scene::parse(std::path::Path::new("cover.toml"), text).unwrap();
    let object = &scene.objects[0];
    let mesh = build(object).unwrap();
    let t = scene.transforms(object);
    let viewport = [7, 3, 96, 80];
    let pixels = |m: &glam::DMat4, p: DVec3| {
        let c = *m * p.extend(1.0);
        let [x, y, w, h] = viewport.map(f64::from);
        glam::DVec2::new(
            x + (c.x / c.w + 1.0) * 0.5 * w,
            y + (c.y / c.w + 1.0) * 0.5 * h,
        )
    };
    for bits in [4, 8] {
        let coverless = LeftOut {
            back_faces: false,
            coverless: Some(bits),
        };
        let kept = drawn(&mesh, &t.mvp, viewport, coverless);
        let kept: std::collections::HashSet<&[u32]> = kept.chunks_exact(3).collect();
        let reach = std::f64::consts::SQRT_2 * 0.5f64.powi(bits as i32);
        let offsets: Vec<glam::DVec2> = (-8..=8)
            .flat_map(|i| (-8..=8).map(move |j| glam::DVec2::new(f64::from(i), f64::from(j))))
            .map(|o| o * reach / 8.0)
            .filter(|o| o.length() <= reach)
            .collect();
        let mut dropped = 0;
        for tri in mesh.indices.chunks_exact(3) {
            if kept.contains(tri) {
                continue;
            }
            dropped += 1;
            let [a, b, c] = [0, 1, 2].map(|k| pixels(&t.mvp, mesh.positions[tri[k] as usize]));
            let area = (b - a).perp_dot(c - a);
            assert!(area != 0.0, "a degenerate sphere triangle");
            // Centres farther than a pixel from the triangle's box are
            // farther than `reach` from the triangle.
            let (lo, hi) = (a.min(b).min(c).floor() - 1.0, a.max(b).max(c).ceil() + 1.0);
            for y in lo.y as i32..=hi.y as i32 {
                for x in lo.x as i32..=hi.x as i32 {
                    let centre = glam::DVec2::new(f64::from(x) + 0.5, f64::from(y) + 0.5);
                    for o in &offsets {
                        let p = centre + *o;
                        let u = (b - p).perp_dot(c - p) / area;
                        let v = (c - p).perp_dot(a - p) / area;
                        let w = 1.0 - u - v;
                        assert!(
                            u < 0.0 || v < 0.0 || w < 0.0,
                            "{bits} bits: dropped triangle {tri:?} reaches the centre ({x}, {y})"
                        );
                    }
                }
            }
        }
        // Tens of thousands of triangles over about 1,300 pixels.
        assert!(
            dropped > mesh.triangle_count() / 4,
            "{bits} bits: dropped {dropped} of {}",
            mesh.triangle_count()
        );
        // Moved beyond the far plane, or beyond the viewport's right edge,
        // every corner is outside the clip volume: nothing is dropped as
        // coverless, as the clipper decides there.
        for shift in [DVec3::Z * 10.0, DVec3::X * 10.0] {
            // Clip space c + shift * c.w: ndc moved by `shift`.
            let moved = glam::DMat4::from_translation(shift) * t.mvp;
            assert_eq!(
                drawn(&mesh, &moved, viewport, coverless).len(),
                mesh.indices.len(),
                "{bits} bits, clip space moved by {shift}"
            );
        }
    }
}

/// Vertex-cache order drops vertices no triangle uses (a simplified level
/// leaves many), keeping every triangle's corners.
#[test]
fn vertex_cache_order_drops_unused_vertices() {
    let s = primitives::sphere(16);
    let mut mesh = Mesh {
        normals: s.positions.clone(),
        positions: s.positions.clone(),
        // Every other triangle: some vertices become unused.
        indices: s
            .indices
            .chunks_exact(3)
            .step_by(2)
            .flatten()
            .copied()
            .collect(),
        closed: false,
        ..Mesh::default()
    };
    let before: Vec<[DVec3; 3]> = mesh
        .triangles()
        .map(|t| t.map(|i| mesh.positions[i]))
        .collect();
    order_for_vertex_cache(&mut mesh);
    assert!(mesh.positions.len() < s.positions.len());
    let mut after: Vec<[DVec3; 3]> = mesh
        .triangles()
        .map(|t| t.map(|i| mesh.positions[i]))
        .collect();
    assert_eq!(after.len(), before.len());
    let key = |t: &[DVec3; 3]| t.map(|p| p.to_array().map(f64::to_bits));
    let mut before = before;
    before.sort_by_key(key);
    after.sort_by_key(key);
    assert_eq!(before, after);
}

/// A level of detail applies to flat shading too: the faces are simplified
/// before they are split (split faces share no vertex to merge), each keeps
/// its face normal, and with no level the flat mesh is the whole one.
#[test]
fn flat_shading_draws_the_chosen_level() {
    let scene = Scene::parse(
        std::path::Path::new("flat.toml"),
        "[lighting]\nshading = \"flat\"\n[[object]]\nsegments = 64\n",
    )
    .unwrap();
    let mut object = scene.objects[0].clone();
    let full = build(&object).unwrap();
    assert_eq!(full.triangle_count(), 2 * 64 * 31);
    object.simplify = Some(full.triangle_count() / 8);
    let level = build(&object).unwrap();
    let t = level.triangle_count();
    assert!(t > 0 && t <= full.triangle_count() / 8 + 8, "{t} triangles");
    for tri in level.indices.chunks_exact(3) {
        let [a, b, c] = [0, 1, 2].map(|k| tri[k] as usize);
        let n = level.normals[a];
        assert!(
            n == level.normals[b] && n == level.normals[c],
            "one normal a face"
        );
        let p = [a, b, c].map(|k| level.positions[k]);
        let face = face_normal(p[0], p[1], p[2]).normalize_or_zero();
        assert!((n - face).length() < 1e-9, "the face's own normal");
    }
}

/// Triangles as sets of corners, each rotated to start at its least, sorted.
fn triangle_set(indices: &[u32]) -> Vec<[u32; 3]> {
    let mut set: Vec<[u32; 3]> = indices
        .chunks_exact(3)
        .map(|t| {
            let k = (0..3).min_by_key(|&k| t[k]).unwrap();
            [t[k], t[(k + 1) % 3], t[(k + 2) % 3]]
        })
        .collect();
    set.sort_unstable();
    set
}

/// A fan's hub has a triangle a corner: the vertex-cache optimiser, whose
/// time grows with the square of that, is given the hub as several
/// vertices; the triangles (and their winding) are the file's.
#[test]
fn vertex_cache_order_of_a_crowded_vertex_keeps_the_triangles() {
    let corners = 3 * MAX_CACHE_VALENCE + 7;
    let indices: Vec<u32> = (1..corners as u32 - 1)
        .flat_map(|k| [0, k, k + 1])
        .collect();
    let ordered = cache_order(&indices, corners);
    assert_eq!(triangle_set(&ordered), triangle_set(&indices));
    // Below the bound, meshoptimizer's order itself.
    let sphere = primitives::sphere(64);
    assert_eq!(
        cache_order(&sphere.indices, sphere.positions.len()),
        meshopt::optimize_vertex_cache(&sphere.indices, sphere.positions.len())
    );
}

/// A mesh with a vertex of more triangles than the simplifier can take in
/// linear time keeps its full level only.
#[test]
fn a_crowded_mesh_is_not_simplified() {
    let corners = lod::MAX_SIMPLIFY_VALENCE + 10;
    let positions: Vec<DVec3> = (0..corners)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / corners as f64;
            DVec3::new(a.cos(), a.sin(), 0.0)
        })
        .collect();
    let indices: Vec<u32> = (1..corners as u32 - 1)
        .flat_map(|k| [0, k, k + 1])
        .collect();
    let mesh = Mesh {
        normals: vec![DVec3::Z; corners],
        positions,
        indices,
        closed: false,
        ..Mesh::default()
    };
    let levels = lod::levels(&mesh, &[1, 2, 4]);
    assert_eq!(levels.levels.len(), 1);
    assert_eq!(lod::simplify(&mesh, 10), mesh);
}

/// A file's parts are made in one pass: each with the triangles of its
/// slot in file order and only the vertices they use, each once, however
/// the slots alternate.
#[test]
fn parts_are_split_in_one_pass_with_their_own_vertices() {
    let positions: Vec<DVec3> = (0..5).map(|k| DVec3::splat(k as f64)).collect();
    let mesh = Mesh {
        normals: positions.clone(),
        positions,
        indices: vec![0, 1, 2, 0, 2, 3, 0, 3, 4, 2, 1, 0],
        closed: true,
        ..Mesh::default()
    };
    let parts = split_parts(&mesh, &[1, 2, 1, 1]);
    assert_eq!(parts.len(), 3);
    assert!(parts[0].indices.is_empty());
    assert_eq!(parts[1].indices, [0, 1, 2, 0, 3, 4, 2, 1, 0]);
    assert_eq!(parts[1].positions.len(), 5);
    assert_eq!(parts[1].positions[3], DVec3::splat(3.0));
    assert_eq!(parts[2].indices, [0, 1, 2]);
    assert_eq!(parts[2].positions, [0.0, 2.0, 3.0].map(DVec3::splat));
    assert!(parts.iter().all(|p| p.closed && p.normals == p.positions));
}

/// An exported UV sphere duplicates its seam and pole vertices (closed by
/// position only): each level `quality = "auto"` may choose is closed too,
/// so it keeps back-face culling (a sweep found the 4,064-triangle level of
/// 256 segments open, its frame slower than the full mesh's).
#[test]
fn every_level_of_an_exported_sphere_keeps_it_closed() {
    let path = crate::testing::temp_file("levels-uv256.obj", &exported_uv_sphere(256));
    let object = crate::scene::Scene::parse(
        &path.with_file_name("levels.toml"),
        "[[object]]\nmesh = \"levels-uv256.obj\"\n",
    )
    .unwrap()
    .objects
    .remove(0);
    let full = build(&object).unwrap();
    assert!(full.closed);
    let levels = lod::levels(&full, &[1, 2, 4, 8, 16, 32, 64, 128]);
    assert!(levels.levels.len() >= 6, "{levels:?}");
    for level in &levels.levels[1..] {
        let simplified = lod::simplify(&full, level.target.unwrap());
        assert_eq!(simplified.triangle_count(), level.triangles);
        assert!(simplified.closed, "{} triangles", level.triangles);
    }
}
