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

use glam::{DMat4, DVec2, DVec4};

use crate::mesh::Mesh;

/// Which triangles `drawn` leaves out.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LeftOut {
    /// Back faces (Vulkan's clockwise in framebuffer coordinates): for an
    /// object whose back faces the GPU culls.
    pub back_faces: bool,
    /// Triangles that cover no pixel centre: for a single-sampled target,
    /// whose one sample is the pixel's centre.
    pub coverless: bool,
}

/// A centre this close to a triangle (pixels) counts as covered. Snapping
/// corners to the coarsest sub-pixel grid Vulkan allows (4 bits, 1/16 pixel)
/// moves each corner at most sqrt(2)/32 = 0.044 pixel, and the snapped
/// triangle lies within that distance of this one (each of its points is the
/// same convex combination of moved corners); f32 transforms add about 1e-4
/// pixel at 16384 pixels.
const COVER_MARGIN: f64 = 1.0 / 16.0;

/// Candidate centres beyond which a triangle is kept without looking: one
/// with a box this large covers some centre in all but sliver cases, and
/// the search is then bounded per triangle.
const MAX_CENTRES: f64 = 16.0;

/// The indices of `mesh`'s triangles that the rasteriser may draw under
/// `mvp` into the viewport `[x, y, width, height]`, in their order: all but
/// those `left_out` names.
///
/// A triangle is a back face when all three corners are in front of the eye
/// (w > 0) and its signed area in pixels, by the spec's formula, is below
/// minus a margin: 1/128 pixel times its perimeter, twice the most that
/// snapping corners to lavapipe's (or any GPU's) 1/256-pixel grid can change
/// the area, plus 1e-3 px² for f32 rounding. It is coverless when all three
/// corners are inside the clip volume (so no clipping is involved and the
/// triangle lies in its viewport) and every pixel centre near its box is more
/// than `COVER_MARGIN` from it. Everything else is kept.
pub fn drawn(mesh: &Mesh, mvp: &DMat4, viewport: [u32; 4], left_out: LeftOut) -> Vec<u32> {
    let [x, y, w, h] = viewport.map(f64::from);
    let to_pixels = |p: DVec4| -> Option<Corner> {
        (p.w > 0.0).then(|| Corner {
            at: DVec2::new(
                x + (p.x / p.w + 1.0) * 0.5 * w,
                y + (p.y / p.w + 1.0) * 0.5 * h,
            ),
            unclipped: p.x.abs() <= p.w && p.y.abs() <= p.w && p.z >= 0.0 && p.z <= p.w,
        })
    };
    let projected: Vec<Option<Corner>> = mesh
        .positions
        .iter()
        .map(|p| to_pixels(*mvp * p.extend(1.0)))
        .collect();
    let mut kept = Vec::with_capacity(mesh.indices.len());
    for t in mesh.indices.chunks_exact(3) {
        let corners = [0, 1, 2].map(|k| projected[t[k] as usize]);
        let dropped = match corners {
            [Some(a), Some(b), Some(c)] => {
                let at = [a.at, b.at, c.at];
                (left_out.back_faces && back_facing(at))
                    || (left_out.coverless
                        && a.unclipped
                        && b.unclipped
                        && c.unclipped
                        && covers_no_centre(at))
            }
            _ => false,
        };
        if !dropped {
            kept.extend_from_slice(t);
        }
    }
    kept
}

/// A corner in framebuffer pixels, and whether it is inside the clip volume.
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
/// `COVER_MARGIN` from the triangle; false for a box with more than
/// `MAX_CENTRES` centres, which is not searched.
fn covers_no_centre(corners: [DVec2; 3]) -> bool {
    let [a, b, c] = corners;
    let lo = a.min(b).min(c) - DVec2::splat(COVER_MARGIN);
    let hi = a.max(b).max(c) + DVec2::splat(COVER_MARGIN);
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
            if near(corners, DVec2::new(px + 0.5, py + 0.5)) {
                return false;
            }
            px += 1.0;
        }
        py += 1.0;
    }
    true
}

/// Whether `p` is in the (closed, solid) triangle or within `COVER_MARGIN`
/// of it. Outside, the nearest point of a triangle lies on an edge whose
/// line has `p` on its outer side (a vertex nearest is on two edges, and `p`
/// is outside at least one of them), so only those edges are measured; a
/// degenerate triangle is its segments, all measured.
fn near([a, b, c]: [DVec2; 3], p: DVec2) -> bool {
    let orientation = (b - a).perp_dot(c - a);
    let mut outside = false;
    for (u, v) in [(a, b), (b, c), (c, a)] {
        if orientation == 0.0 || (v - u).perp_dot(p - u) * orientation < 0.0 {
            outside = true;
            if to_segment_squared(u, v, p) <= COVER_MARGIN * COVER_MARGIN {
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
