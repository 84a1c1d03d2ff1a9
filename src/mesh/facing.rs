//! Back faces left out before the GPU sees them. A prepared scene's camera
//! is fixed, so for an object whose back faces are culled the renderer can
//! drop, once at prepare, every triangle the rasteriser would cull anyway:
//! its vertices are then never shaded (on lavapipe, vertex shading and
//! primitive assembly run on one thread, so this is a measured saving, not a
//! theoretical one). The GPU still culls what is left, so a triangle kept
//! needlessly costs time, never correctness; a triangle is dropped only when
//! it is back-facing by a margin no rounding of the GPU's can overturn.

use glam::{DMat4, DVec2, DVec4};

use crate::mesh::Mesh;

/// The indices of `mesh`'s triangles that can be front-facing (Vulkan's
/// counter-clockwise, in framebuffer coordinates) under `mvp` into the
/// viewport `[x, y, width, height]`, in their order.
///
/// A triangle is dropped when all three corners are in front of the eye
/// (w > 0) and its signed area in pixels, by the spec's formula, is below
/// minus a margin: 1/128 pixel times its perimeter, twice the most that
/// snapping corners to lavapipe's (or any GPU's) 1/256-pixel grid can change
/// the area, plus 1e-3 px² for f32 rounding. Everything else is kept.
pub fn front_facing(mesh: &Mesh, mvp: &DMat4, viewport: [u32; 4]) -> Vec<u32> {
    let [x, y, w, h] = viewport.map(f64::from);
    let to_pixels = |p: DVec4| -> Option<DVec2> {
        (p.w > 0.0).then(|| {
            DVec2::new(
                x + (p.x / p.w + 1.0) * 0.5 * w,
                y + (p.y / p.w + 1.0) * 0.5 * h,
            )
        })
    };
    let projected: Vec<Option<DVec2>> = mesh
        .positions
        .iter()
        .map(|p| to_pixels(*mvp * p.extend(1.0)))
        .collect();
    let mut kept = Vec::with_capacity(mesh.indices.len());
    for t in mesh.indices.chunks_exact(3) {
        let corners = [0, 1, 2].map(|k| projected[t[k] as usize]);
        let back = match corners {
            [Some(a), Some(b), Some(c)] => {
                // The spec's area: a = -1/2 * sum(x_i y_{i+1} - x_{i+1} y_i).
                let area = -0.5 * (b - a).perp_dot(c - a);
                let perimeter = a.distance(b) + b.distance(c) + c.distance(a);
                area < -(perimeter / 128.0 + 1e-3)
            }
            _ => false,
        };
        if !back {
            kept.extend_from_slice(t);
        }
    }
    kept
}
