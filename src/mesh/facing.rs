//! Triangles left out before the GPU sees them. A prepared scene's camera is
//! fixed, so the renderer can drop, once at prepare, every triangle the
//! rasteriser would draw nothing of: back faces of an object whose back faces
//! are culled, and triangles too small or thin to cover a pixel centre. Their
//! vertices are then never shaded and the triangles never set up (on
//! lavapipe, vertex shading, primitive assembly and binning run on one
//! thread, so this is a measured saving, not a theoretical one). The GPU
//! still culls what is left, so a triangle kept needlessly costs time, never
//! correctness; a triangle is dropped only by a margin no rounding of the
//! GPU's can overturn.

use glam::{DMat4, DVec2, DVec3, DVec4};

use crate::mesh::Mesh;

/// Which triangles `drawn` leaves out.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LeftOut {
    /// Back faces (Vulkan's clockwise in framebuffer coordinates): for an
    /// object whose back faces the GPU culls.
    pub back_faces: bool,
    /// Triangles that cover no pixel centre, given the device's sub-pixel
    /// precision in bits (`subPixelPrecisionBits`): for a single-sampled
    /// target whose one sample is at the pixel's centre
    /// (`standardSampleLocations`).
    pub coverless: Option<u32>,
}

/// How far (pixels) the GPU's f32 transform of a corner may stray from the
/// host's f64 one for the corner to count: a corner whose bound
/// (`f32_error`, the viewport transform's rounding included) is larger keeps
/// its triangles. `F32_SLACK`, in the margin, is twice that.
const F32_ERROR: f64 = 1.0 / 128.0;
const F32_SLACK: f64 = 1.0 / 64.0;

/// A centre this close to a triangle (pixels) counts as covered: however a
/// GPU with `bits` of sub-pixel precision snaps the corners (to nearest or
/// by truncation), each moves less than sqrt(2) * 2^-bits, and every point of
/// the snapped triangle, the same convex combination of moved corners, moves
/// no more; plus the f32 slack. 0.104 pixel at Vulkan's minimum of 4 bits,
/// 0.021 at lavapipe's 8.
fn cover_margin(bits: u32) -> f64 {
    std::f64::consts::SQRT_2 * 0.5f64.powi(bits.min(16) as i32) + F32_SLACK
}

/// Candidate centres beyond which a triangle is kept without looking: one
/// with a box this large covers some centre in all but sliver cases, and
/// the search is then bounded per triangle.
const MAX_CENTRES: f64 = 16.0;

/// The indices of `mesh`'s triangles that the rasteriser may draw under
/// `mvp` into the viewport `[x, y, width, height]`, in their order: all but
/// those `left_out` names. Corners are projected from the f32 values the
/// GPU is given (positions and matrix), in f64.
///
/// A triangle is a back face when all three corners are in front of the eye
/// (w > 0) and its signed area in pixels, by the spec's formula, is below
/// minus a margin: 1/128 pixel times its perimeter, twice the most that
/// snapping corners to lavapipe's (or any GPU's) 1/256-pixel grid can change
/// the area, plus 1e-3 px² for f32 rounding. It is coverless when all three
/// corners are inside the clip volume (so no clipping is involved and the
/// triangle lies in its viewport) with f32 error bounds under `F32_ERROR`,
/// and every pixel centre near its box is more than `cover_margin` from it.
/// Everything else is kept.
pub fn drawn(mesh: &Mesh, mvp: &DMat4, viewport: [u32; 4], left_out: LeftOut) -> Vec<u32> {
    let [x, y, w, h] = viewport.map(f64::from);
    let mvp = mvp.as_mat4().as_dmat4();
    let abs = mvp.abs();
    let margin = left_out.coverless.map(cover_margin);
    let to_pixels = |p: DVec3| -> Option<Corner> {
        let p = p.as_vec3().as_dvec3().extend(1.0);
        let c = mvp * p;
        (c.w > 0.0).then(|| {
            let ndc = DVec2::new(c.x / c.w, c.y / c.w);
            let at = DVec2::new(x + (ndc.x + 1.0) * 0.5 * w, y + (ndc.y + 1.0) * 0.5 * h);
            Corner {
                at,
                unclipped: margin.is_some()
                    && c.x.abs() <= c.w
                    && c.y.abs() <= c.w
                    && c.z >= 0.0
                    && c.z <= c.w
                    && f32_error(abs * p.abs(), ndc, c.w, at, [w, h]) <= F32_ERROR,
            }
        })
    };
    let projected: Vec<Option<Corner>> = mesh.positions.iter().map(|p| to_pixels(*p)).collect();
    let mut kept = Vec::with_capacity(mesh.indices.len());
    for t in mesh.indices.chunks_exact(3) {
        let corners = [0, 1, 2].map(|k| projected[t[k] as usize]);
        let dropped = match corners {
            [Some(a), Some(b), Some(c)] => {
                let at = [a.at, b.at, c.at];
                (left_out.back_faces && back_facing(at))
                    || margin.is_some_and(|m| {
                        a.unclipped && b.unclipped && c.unclipped && covers_no_centre(at, m)
                    })
            }
            _ => false,
        };
        if !dropped {
            kept.extend_from_slice(t);
        }
    }
    kept
}

/// A bound, in pixels along each axis summed, on how far the GPU's f32
/// `mvp * p`, divide and viewport transform put a corner (at pixel `at`)
/// from the exact projection of the same f32 inputs. Vulkan lets each f32
/// operation round either way unless a shader asks for round-to-nearest, so
/// the unit is 2^-23: each clip coordinate, a sum of four products, is off
/// by at most 4 units times the sum of the products' magnitudes
/// (`magnitudes`); the divide adds a unit and carries w's error; the
/// viewport's scale and offset add two units of the pixel coordinate.
fn f32_error(magnitudes: DVec4, ndc: DVec2, clip_w: f64, at: DVec2, [w, h]: [f64; 2]) -> f64 {
    let unit = 0.5f64.powi(23);
    let axis = |m: f64, n: f64, half: f64, pixel: f64| {
        half * ((4.0 * unit * (m + n.abs() * magnitudes.w)) / clip_w + unit * n.abs())
            + 2.0 * unit * pixel.abs()
    };
    axis(magnitudes.x, ndc.x, 0.5 * w, at.x) + axis(magnitudes.y, ndc.y, 0.5 * h, at.y)
}

/// A corner in framebuffer pixels, and whether it may decide a coverless
/// drop: inside the clip volume, with its f32 error bound under `F32_ERROR`
/// (not worked out where coverless triangles are kept).
#[derive(Clone, Copy)]
struct Corner {
    at: DVec2,
    unclipped: bool,
}

fn back_facing([a, b, c]: [DVec2; 3]) -> bool {
    // The spec's area: a = -1/2 * sum(x_i y_{i+1} - x_{i+1} y_i).
    let area = -0.5 * (b - a).perp_dot(c - a);
    let perimeter = a.distance(b) + b.distance(c) + c.distance(a);
    area < -(perimeter / 128.0 + 1e-3)
}

/// Whether every pixel centre (k + 0.5) near the triangle's box is more than
/// `margin` from the triangle; false for a box with more than `MAX_CENTRES`
/// centres, which is not searched.
fn covers_no_centre(corners: [DVec2; 3], margin: f64) -> bool {
    let [a, b, c] = corners;
    let lo = a.min(b).min(c) - DVec2::splat(margin);
    let hi = a.max(b).max(c) + DVec2::splat(margin);
    let (x0, x1) = ((lo.x - 0.5).ceil(), (hi.x - 0.5).floor());
    let (y0, y1) = ((lo.y - 0.5).ceil(), (hi.y - 0.5).floor());
    if x1 < x0 || y1 < y0 {
        return true;
    }
    if (x1 - x0 + 1.0) * (y1 - y0 + 1.0) > MAX_CENTRES {
        return false;
    }
    let mut py = y0;
    while py <= y1 {
        let mut px = x0;
        while px <= x1 {
            if near(corners, DVec2::new(px + 0.5, py + 0.5), margin) {
                return false;
            }
            px += 1.0;
        }
        py += 1.0;
    }
    true
}

/// Whether `p` is in the (closed, solid) triangle or within `margin` of it.
/// Outside, the nearest point of a triangle lies on an edge whose line has
/// `p` on its outer side (a vertex nearest is on two edges, and `p` is
/// outside at least one of them), so only those edges are measured; a
/// degenerate triangle is its segments, all measured.
fn near([a, b, c]: [DVec2; 3], p: DVec2, margin: f64) -> bool {
    let orientation = (b - a).perp_dot(c - a);
    let mut outside = false;
    for (u, v) in [(a, b), (b, c), (c, a)] {
        if orientation == 0.0 || (v - u).perp_dot(p - u) * orientation < 0.0 {
            outside = true;
            if to_segment_squared(u, v, p) <= margin * margin {
                return true;
            }
        }
    }
    !outside
}

/// The squared distance from `p` to the segment from `u` to `v`.
fn to_segment_squared(u: DVec2, v: DVec2, p: DVec2) -> f64 {
    let d = v - u;
    let length2 = d.length_squared();
    let t = if length2 > 0.0 {
        ((p - u).dot(d) / length2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    p.distance_squared(u + t * d)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sliver along the diagonal through the centre (0.5, 0.5), moved
    /// `d` pixels off it (either side) and 0.05 pixel thick away from it:
    /// its box holds the centre, its nearest point to it is |d| away.
    fn sliver(d: f64) -> [DVec2; 3] {
        let n = DVec2::new(1.0, -1.0).normalize();
        let away = d + 0.05 * if d < 0.0 { -1.0 } else { 1.0 };
        [
            DVec2::ZERO + d * n,
            DVec2::ONE + d * n,
            DVec2::ONE + away * n,
        ]
    }

    #[test]
    fn a_triangle_counts_as_covering_a_centre_within_the_margin() {
        for bits in [4, 8] {
            let m = cover_margin(bits);
            assert!(!covers_no_centre(sliver(0.0), m), "through the centre");
            assert!(
                !covers_no_centre(sliver(0.9 * m), m),
                "{bits} bits: 0.9 margin"
            );
            assert!(
                covers_no_centre(sliver(1.1 * m), m),
                "{bits} bits: 1.1 margin"
            );
            // On the other side of the centre, wound the other way.
            let [a, b, c] = sliver(-1.1 * m);
            assert!(covers_no_centre([a, c, b], m), "{bits} bits: -1.1 margin");
            // Degenerate: a segment through the centre, and one beside it.
            let [a, b, _] = sliver(0.0);
            assert!(!covers_no_centre([a, b, b], m));
            let [a, b, _] = sliver(1.5 * m);
            assert!(covers_no_centre([a, b, a], m));
        }
        // The margin covers what snapping can move a corner, at any
        // precision Vulkan allows, and more.
        assert!(cover_margin(4) > std::f64::consts::SQRT_2 / 16.0 + F32_SLACK - 1e-12);
        assert!((cover_margin(8) - (std::f64::consts::SQRT_2 / 256.0 + F32_SLACK)).abs() < 1e-12);
    }

    /// Corners whose f32 error bound is too large decide nothing: a dense
    /// sphere a million units from the origin, brought back by the matrix,
    /// projects to the same pixels, but keeps every triangle.
    #[test]
    fn corners_far_from_the_origin_keep_their_triangles() {
        let sphere = crate::mesh::primitives::sphere(128);
        let mesh = |offset: DVec3| Mesh {
            positions: sphere.positions.iter().map(|p| *p + offset).collect(),
            normals: sphere.positions.clone(),
            indices: sphere.indices.clone(),
            ..Mesh::default()
        };
        let mvp = DMat4::orthographic_rh(-4.0, 4.0, -4.0, 4.0, -4.0, 4.0);
        let coverless = LeftOut {
            back_faces: false,
            coverless: Some(8),
        };
        let viewport = [0, 0, 96, 96];
        let near = drawn(&mesh(DVec3::ZERO), &mvp, viewport, coverless);
        assert!(
            near.len() < sphere.indices.len() / 2,
            "{} kept",
            near.len() / 3
        );
        let offset = DVec3::new(1e6, 0.0, 0.0);
        let back = mvp * DMat4::from_translation(-offset);
        let far = drawn(&mesh(offset), &back, viewport, coverless);
        assert_eq!(far.len(), sphere.indices.len());
    }

    /// A large triangle's box is not searched (kept), and a tiny one with
    /// no centre in its box is dropped without a search.
    #[test]
    fn boxes_too_large_are_kept_and_empty_ones_dropped() {
        let m = cover_margin(8);
        // Along x - y = 0.5, halfway between centres: it covers none, but
        // its box holds hundreds.
        let far = [
            DVec2::new(0.5, 0.0),
            DVec2::new(30.5, 30.0),
            DVec2::new(30.51, 30.0),
        ];
        assert!(
            !covers_no_centre(far, m),
            "a 30-pixel sliver is kept unsearched"
        );
        let tiny = [
            DVec2::new(0.6, 0.6),
            DVec2::new(0.9, 0.6),
            DVec2::new(0.9, 0.9),
        ];
        assert!(covers_no_centre(tiny, m));
    }
}
